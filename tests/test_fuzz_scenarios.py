"""Fuzz test (issue 6, part 4): malformed scenario documents get a clear answer.

A seeded generator (no extra dependency) mutates the bundled scenarios into
>= 500 malformed documents, 11 categories: deleted required keys, added and
renamed keys, wrong types, NaN/inf, huge or negative numbers, wrong list
lengths, broken YAML syntax, non-mapping documents, empty files and binary
junk. Every mutation is malformed by construction (a deletion removes a key
that the scenario needs; a number is made negative or huge only where that is
out of range; broken syntax is confirmed with PyYAML). Each goes through
``shipcrane validate`` in-process (``cli.main``) and through the loader
(``load_scenario``); a few through a real subprocess. Each must give exit
code 2, no traceback, and a message naming the mutated field, or the YAML
position. The counts per category are printed (``pytest -s``).
"""

import collections
import contextlib
import io
import math
import random
import subprocess
import sys
import typing

import pytest

from shipcrane_drake.scenarios.checks import scenario_problems
import yaml

from shipcrane_drake.cli.main import main
from shipcrane_drake.scenarios.scenario import Scenario, ScenarioError, bundled_scenarios, load_scenario
from shipcrane_drake.schema import _hints, _unwrap_optional

SEED = 20050408
PER_CATEGORY = 48  # x 11 categories = 528 documents
FIXED_LENGTHS = {"translation_m": 3, "rotation_rad": 3, "joint_delta": 6, "start_q": 6, "axis": 3,
                 "resolution_axis": 3, "com_m": 3, "kp": 6, "ki": 6, "kd1": 6, "kd2": 6}
# Fields where a negative or a huge value is out of range (ship periods may be long; phases anything).
POSITIVE_BOUNDED = {"duration_s", "settle_s", "log_period_s", "controller_period_s", "plant_time_step_s",
                    "amplitude_m", "frequency_hz", "transition_s", "count", "cycles", "mean_departure_m",
                    "peak_speed_m_s", "ramp_fraction", "mass_kg"}


def _leaves(data, tp, path=()):
    """(path, type) of every value in ``data`` with the schema type it must have."""
    inner, _ = _unwrap_optional(tp)
    yield path, inner
    origin = typing.get_origin(inner)
    if isinstance(data, dict) and hasattr(inner, "__dataclass_fields__"):
        hints = _hints(inner)
        for key, value in data.items():
            if key in hints:
                yield from _leaves(value, hints[key], path + (key,))
    elif isinstance(data, list) and origin in (list, typing.List):
        (item,) = typing.get_args(inner)
        for i, value in enumerate(data):
            yield from _leaves(value, item, path + (i,))


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def _set(data, path, value):
    _get(data, path[:-1])[path[-1]] = value


def _field(path) -> str:
    """The last named field of a path (list indices skipped)."""
    return next(str(p) for p in reversed(path) if isinstance(p, str))


def _mappings(data, tp, path=()):
    return [(p, t) for p, t in _leaves(data, tp) if hasattr(t, "__dataclass_fields__") and isinstance(_get(data, p), dict)]


class Generator:
    def __init__(self, seed):
        self.rng = random.Random(seed)
        self.bases = {name: path.read_text() for name, path in bundled_scenarios().items()}

    def base(self):
        name = self.rng.choice(sorted(self.bases))
        return name, yaml.safe_load(self.bases[name])

    def dump(self, data) -> str:
        return yaml.safe_dump(data, sort_keys=False)

    # Each returns (document, words one of which the answer must contain).
    def deleted_key(self):
        name, data = self.base()
        choices = [("name",)]
        if "friction_extraction" in data:
            choices.append(("friction_extraction",))
        if data.get("square_wave"):
            choices.append(("square_wave",))
        targeted = {s for g in data.get("segment_targets", []) for s in g["segments"]}
        for i, command in enumerate(data.get("diagram", {}).get("commands", [])):
            if command["name"] in targeted:
                choices.append(("diagram", "commands", i, "name"))
        path = self.rng.choice(choices)
        del _get(data, path[:-1])[path[-1]]
        expect = {"name": ["name"], "friction_extraction": ["friction_extraction"],
                  "square_wave": ["segment_targets"]}.get(path[0], ["segment_targets", "name"])
        return self.dump(data), expect

    def added_key(self):
        _, data = self.base()
        path, _ = self.rng.choice(_mappings(data, Scenario))
        key = self.rng.choice(["colour", "bogus", "extra_gain", "x", "durations", "payload_kg", "speed"])
        key += str(self.rng.randrange(100))
        _get(data, path)[key] = self.rng.choice([1, "a", [1, 2], {"k": 3}, None])
        return self.dump(data), [key]

    def renamed_key(self):
        _, data = self.base()
        candidates = [(p, t) for p, t in _mappings(data, Scenario) if _get(data, p)]
        path, tp = self.rng.choice(candidates)
        mapping = _get(data, path)
        old = self.rng.choice(list(mapping))
        fields = set(_hints(tp))
        for _ in range(20):
            how = self.rng.randrange(3)
            if how == 0 and len(old) > 1:
                i = self.rng.randrange(len(old))
                new = old[:i] + old[i + 1:]
            elif how == 1:
                new = old.upper()
            else:
                new = old + self.rng.choice(["s", "_", "2"])
            if new not in fields and new not in mapping:
                break
        mapping[new] = mapping.pop(old)
        return self.dump(data), [new]

    def wrong_type(self):
        _, data = self.base()
        path, tp = self.rng.choice([(p, t) for p, t in _leaves(data, Scenario) if p])
        origin = typing.get_origin(tp)
        if tp is float or tp is int:
            value = self.rng.choice(["abc", [1.0, 2.0], {"v": 1}, True, "1.0.0"])
        elif tp is str:
            value = self.rng.choice([[1, 2], {"a": 1}, 42, 3.5, True])
        elif tp is bool:
            value = self.rng.choice(["maybe", 3, [True], 0.5])
        elif origin in (list, typing.List):
            value = self.rng.choice(["abc", 7, {"a": 1}])
        else:  # a group of fields
            value = self.rng.choice([[1, 2], "text", 5])
        _set(data, path, value)
        return self.dump(data), [_field(path)]

    def nan_inf(self):
        _, data = self.base()
        floats = [p for p, t in _leaves(data, Scenario) if t is float and isinstance(_get(data, p), (int, float))]
        path = self.rng.choice(floats or [("duration_s",)])
        _set(data, path, self.rng.choice([math.nan, math.inf, -math.inf, "1e400", "-1e999"]))
        text = self.dump(data).replace("'1e400'", "1e400").replace("'-1e999'", "-1e999")
        return text, [_field(path)]

    def huge_negative(self):
        _, data = self.base()
        numbers = [p for p, t in _leaves(data, Scenario)
                   if t in (float, int) and p and _field(p) in POSITIVE_BOUNDED and not isinstance(p[-1], int)]
        if not numbers:  # a scenario without such fields: give it a duration
            data["duration_s"] = 10.0
            numbers = [("duration_s",)]
        path = self.rng.choice(numbers)
        tp = dict(_leaves(data, Scenario))[path]
        value = self.rng.choice([-1, -1e300, 10**12, 1e300]) if tp is float else self.rng.choice([-1, 10**12, -10**30])
        _set(data, path, value if tp is int else float(value))
        return self.dump(data), [_field(path), "repeatability", "square_wave"]

    def wrong_length(self):
        _, data = self.base()
        lists = [p for p, t in _leaves(data, Scenario)
                 if p and isinstance(p[-1], str) and p[-1] in FIXED_LENGTHS and isinstance(_get(data, p), list)]
        if not lists or self.rng.random() < 0.2:
            data["variants"] = []
            return self.dump(data), ["variants"]
        path = self.rng.choice(lists)
        values = _get(data, path)
        if values and self.rng.random() < 0.5:
            values.pop()
        else:
            values += [0.0] * self.rng.randint(1, 3)
        return self.dump(data), [_field(path)]

    def broken_syntax(self):
        name, _ = self.base()
        lines = self.bases[name].splitlines()
        for _ in range(50):
            candidate = list(lines)
            i = self.rng.randrange(len(candidate))
            how = self.rng.randrange(5)
            if how == 0:
                candidate.insert(i, "  bad: [1, 2")
            elif how == 1:
                candidate[i] = candidate[i] + " : : {"
            elif how == 2:
                candidate.insert(i, "\tname: tabbed")
            elif how == 3:
                candidate[i] = '"' + candidate[i]
            else:
                candidate.insert(i, "key: value: other")
            text = "\n".join(candidate) + "\n"
            try:
                yaml.compose(text)
            except yaml.YAMLError:
                return text, ["YAML syntax error", "line"]
        raise AssertionError("could not break the syntax")

    def non_mapping(self):
        return self.rng.choice(["- a\n- b\n", "42\n", "just a sentence\n", "[1, 2, 3]\n", "true\n",
                                "- name: x\n  diagram: {}\n", "'quoted'\n", "!!binary aGVsbG8=\n"]), ["not a mapping"]

    def empty(self):
        return self.rng.choice(["", "\n", "   \n\n", "# only a comment\n", "---\n", "--- \n...\n"]), ["empty"]

    def binary_junk(self):
        junk = bytes(self.rng.randrange(256) for _ in range(self.rng.randint(1, 200)))
        if self.rng.random() < 0.5:
            junk = b"\x00\x01" + junk
        return junk, ["not a UTF-8", "not YAML text", "not a mapping", "YAML syntax error", "empty"]


CATEGORIES = ["deleted_key", "added_key", "renamed_key", "wrong_type", "nan_inf", "huge_negative",
              "wrong_length", "broken_syntax", "non_mapping", "empty", "binary_junk"]


def documents():
    generator = Generator(SEED)
    for category in CATEGORIES:
        for _ in range(PER_CATEGORY):
            document, expect = getattr(generator, category)()
            yield category, document, expect


def _validate_in_process(path):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(["validate", str(path)])
    return code, err.getvalue()


def test_fuzzed_scenarios_get_exit_code_2_and_a_clear_message(tmp_path):
    counts = collections.Counter()
    failures = []
    samples = {}
    for n, (category, document, expect) in enumerate(documents()):
        path = tmp_path / f"fuzz-{n}.yaml"
        path.write_bytes(document if isinstance(document, bytes) else document.encode())
        code, err = _validate_in_process(path)
        counts[category] += 1
        named = any(word in err for word in expect)
        if code != 2 or "Traceback" not in err and not named or "Traceback" in err or "internal error" in err:
            failures.append((category, code, expect, err[:500], document[:300]))
        samples.setdefault(category, err.splitlines()[1] if len(err.splitlines()) > 1 else err.strip())
        # The loader: a structural problem is a ScenarioError; otherwise problems() lists it.
        try:
            scenario = load_scenario(str(path))
        except ScenarioError as error:
            assert error.problems
        else:
            assert scenario_problems(scenario) or category in ("deleted_key", "wrong_length", "huge_negative")
    print("\nfuzzed documents per category (all answered with exit code 2):")
    for category in CATEGORIES:
        print(f"  {category:<14} {counts[category]:>4}   e.g. {samples[category][:150]}")
    print(f"  {'total':<14} {sum(counts.values()):>4}")
    assert not failures, [(f[0], f[1], f[2], f[3][:300], f[4][-300:]) for f in failures[:4]]
    assert sum(counts.values()) >= 500 and set(counts) == set(CATEGORIES)


@pytest.mark.parametrize("category", ["wrong_type", "broken_syntax", "binary_junk"])
def test_a_real_subprocess_answers_the_same(tmp_path, category):
    generator = Generator(SEED + 1)
    document, expect = getattr(generator, category)()
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(document if isinstance(document, bytes) else document.encode())
    result = subprocess.run([sys.executable, "-m", "shipcrane_drake", "validate", str(path)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert any(word in result.stderr for word in expect), result.stderr
