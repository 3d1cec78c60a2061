"""A sweep's plan: its points (design rows x runs) as plain documents, and their checks.

Each point is a plain dict a worker can run anywhere (``sweeps.point``):
the base scenario's YAML text, the variant, and the ``--set`` overrides
(the spec's ``set``, the run's ``set``, then one per parameter path), so
the point loads through the one scenario load path (``parse_scenario``)
and its input checks, exactly as ``shipcrane run SCENARIO --set ...``
would. The manifest (``sweep.json``) records the spec, the design, the
parameters and every point, so a sweep folder explains itself and
``--resume`` can tell whether a folder holds the same sweep.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Optional

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.scenarios.checks import check_scenario_text
from shipcrane_drake.scenarios.scenario import SCENARIO_DIR, Scenario, load_scenario, resolve_scenario_path
from shipcrane_drake.scenarios.thesis_fixed import thesis_source_of
from shipcrane_drake.schema import field_type_at
from shipcrane_drake.sweeps.design import design_rows, design_size
from shipcrane_drake.sweeps.spec import MAX_POINTS, SweepSpec, SweepSpecError, metric_parts, run_label

MANIFEST_FORMAT = 1


@dataclasses.dataclass
class ResolvedRun:
    """A spec run with its scenario read: what every point of it starts from."""

    label: str
    scenario: str  # as the spec names it
    variant: str
    text: str  # the scenario file's YAML
    source: str  # its file name, for messages
    base_dir: Optional[str]  # its folder (relative gain files); None for a bundled one
    overrides: list  # the spec's then the run's ``set``
    segment_names: list
    target_names: list  # the targets that judge its segments (``targets_judged[NAME]``)


@dataclasses.dataclass
class SweepPlan:
    spec: SweepSpec
    spec_source: str
    spec_sha256: str
    runs: list  # ResolvedRun
    rows: list  # design rows: parameter name -> value
    salib_problem: Optional[dict]
    points: list  # plain documents (point_document)

    def manifest(self) -> dict:
        """The sweep.json document (the sweep folder contract: sweeps/README in docs/sweeps.md)."""
        departures = self.spec.thesis_departures()
        return {
            "format": MANIFEST_FORMAT,
            "spec_name": self.spec.name,
            "spec_source": self.spec_source,
            "spec_sha256": self.spec_sha256,
            "spec": dataclasses.asdict(self.spec),
            "design": {"kind": self.spec.design.kind, "seed": self.spec.design.seed, "samples": len(self.rows),
                       "levels": self.spec.design.levels if self.spec.design.kind == "morris" else None,
                       "trajectories": self.spec.design.samples if self.spec.design.kind == "morris" else None},
            "parameters": [
                {"name": name, "paths": p.all_paths(), "distribution": p.distribution, "low": p.low, "high": p.high,
                 "mean": p.mean, "std": p.std, "values": list(p.values or p.choices) or None,
                 "departs_from_thesis": name in departures, "thesis_source": departures.get(name, ""),
                 "unit": p.unit, **({"runs": list(p.runs)} if p.runs else {})}
                for name, p in zip(self.spec.parameter_names(), self.spec.parameters)
            ],
            "salib_problem": self.salib_problem,
            "runs": [{"label": r.label, "scenario": r.scenario, "variant": r.variant, "set": r.overrides}
                     for r in self.runs],
            "metrics": list(self.spec.metrics),
            "targets": self.spec.target_metrics(),
            "departs_from_thesis": self.departs_from_thesis(),
            "points": [{"point": d["point"], "sample": d["sample"], "run": d["run"], "values": d["values"]}
                       for d in self.points],
        }

    def departs_from_thesis(self) -> bool:
        """True when a parameter or a ``set`` override changes a value the thesis fixes."""
        if self.spec.thesis_departures():
            return True
        return any(thesis_source_of(o.split("=", 1)[0]) for run in self.runs for o in run.overrides)


def format_value(value) -> str:
    """A value as the text of a ``--set KEY=VALUE`` (floats exactly: repr round-trips)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(str(value))  # a quoted YAML string: never read as a number or a bool


def _integer_paths(spec: SweepSpec) -> set:
    return {path for p in spec.parameters for path in p.all_paths() if field_type_at(Scenario, path)[0] is int}


def _path_overrides(paths, value, integer_paths) -> list[str]:
    return [f"{path}={format_value(int(round(value)) if path in integer_paths else value)}" for path in paths]


def parameter_overrides(spec: SweepSpec, row: dict, integer_paths: set = frozenset(), label: str = "") -> list[str]:
    """The ``--set`` overrides of one design row (on the run ``label``: the parameters that apply to it)."""
    out = []
    for name, parameter in zip(spec.parameter_names(), spec.parameters):
        if label and not parameter.applies_to(label):
            continue
        out += _path_overrides(parameter.all_paths(), row[name], integer_paths)
    return out


def manifest_integer_paths(parameters: list) -> set:
    """The paths of sweep.json's ``parameters`` whose scenario field is an int (their values are rounded)."""
    return {path for p in parameters for path in p.get("paths") or [] if field_type_at(Scenario, path)[0] is int}


def manifest_point_overrides(run: dict, parameters: list, values: dict, integer_paths: set = frozenset(),
                             labels=()) -> list[str]:
    """The ``--set`` overrides of a point rebuilt from sweep.json, as :func:`plan_sweep` wrote them.

    ``run``: an entry of its ``runs`` (its ``set``: the spec's then the run's);
    ``parameters``: its ``parameters``; ``values``: parameter name -> value;
    ``labels``: the names the run goes by (a parameter with ``runs`` applies
    only to the runs it names).
    """
    out = list(run.get("set") or [])
    for parameter in parameters:
        applies_to = parameter.get("runs") or []
        if applies_to and not any(label in applies_to for label in labels):
            continue
        out += _path_overrides(parameter.get("paths") or [], values[parameter["name"]], integer_paths)
    return out


def scenario_name_in(name: str, spec_dir: Optional[Path]) -> str:
    """A run's ``scenario`` as ``resolve_scenario_path`` takes it: a .yaml file relative to the spec's folder
    when it is one there, else as given (a bundled name or a path)."""
    if spec_dir is not None and name.endswith((".yaml", ".yml")) and not Path(name).is_absolute() \
            and (Path(spec_dir) / name).is_file():
        return str(Path(spec_dir) / name)
    return name


def resolve_runs(spec: SweepSpec, spec_dir: Path) -> list[ResolvedRun]:
    """Reads each run's scenario; SweepSpecError naming ``runs[i]`` for a missing scenario or variant."""
    problems, runs = [], []
    for i, run in enumerate(spec.runs):
        name = scenario_name_in(run.scenario, spec_dir)
        try:
            path = resolve_scenario_path(name)
            scenario = load_scenario(name)
        except (FileNotFoundError, UserInputError) as error:
            problems.append(f"runs[{i}].scenario: {error}")
            continue
        variants = [v.name for v in scenario.variants]
        variant = run.variant or variants[0]
        if variant not in variants:
            problems.append(f"runs[{i}].variant: {variant!r} is not a variant of {run.scenario}; it has {variants}")
            continue
        bundled = path.parent.resolve() == SCENARIO_DIR.resolve()
        runs.append(ResolvedRun(
            label=run.label or run_label(dataclasses.replace(run, variant=variant)), scenario=run.scenario,
            variant=variant, text=path.read_text(), source=path.name,
            base_dir=None if bundled else str(path.resolve().parent),
            overrides=list(spec.set) + list(run.set),
            segment_names=[c.name for c in scenario.expanded_commands_or_empty()],
            target_names=[g.target for g in scenario.segment_targets]))
    if problems:
        raise SweepSpecError(spec.name or "sweep spec", problems)
    return runs


def _segment_problems(spec: SweepSpec, runs: list[ResolvedRun]) -> list[str]:
    """A metric naming a segment or target that no run has (a typo would give an empty column)."""
    problems = []
    known = {"segments": {name for run in runs for name in run.segment_names},
             "targets_judged": {name for run in runs for name in run.target_names}}
    for i, key in enumerate(spec.metrics):
        for name, indices in metric_parts(key) or []:
            if name in known:
                for index in indices:
                    if not index.lstrip("-").isdigit() and index not in known[name]:
                        what = "segment" if name == "segments" else "target"
                        problems.append(f"metrics[{i}]: {key!r}: no run has a {what} {index!r}; "
                                        f"theirs are {sorted(known[name])}")
    return problems


def plan_sweep(spec: SweepSpec, spec_source: str, spec_bytes: bytes, spec_dir: Path) -> SweepPlan:
    """The points of ``spec``; SweepSpecError for a problem found before any point is checked."""
    size = design_size(spec) * len(spec.runs)
    if size > MAX_POINTS:
        raise SweepSpecError(spec_source, [f"design: {size} points (design rows x runs) is more than {MAX_POINTS}; "
                                           "lower design.samples or the grid's levels"])
    runs = resolve_runs(spec, spec_dir)
    problems = _segment_problems(spec, runs)
    if problems:
        raise SweepSpecError(spec_source, problems)
    rows, problem = design_rows(spec)
    integer_paths = _integer_paths(spec)
    points = []
    spec_labels = [r.label or run_label(r) for r in spec.runs]  # the labels `parameters[].runs` names
    for sample, row in enumerate(rows):
        for run, spec_label in zip(runs, spec_labels):
            overrides = parameter_overrides(spec, row, integer_paths, spec_label)
            points.append({
                "point": len(points), "sample": sample, "run": run.label, "variant": run.variant,
                "scenario": run.scenario, "scenario_text": run.text, "source": run.source, "base_dir": run.base_dir,
                "overrides": run.overrides + overrides, "metrics": list(spec.metrics), "values": dict(row),
            })
    sha = hashlib.sha256(spec_bytes).hexdigest()
    return SweepPlan(spec, spec_source, sha, runs, rows, problem, points)


def point_problems(document: dict) -> list[str]:
    """The input checks of one point (structure, values, commands), without simulating it."""
    report = check_scenario_text(document["scenario_text"], document["source"], document["overrides"],
                                 document["base_dir"])
    return list(report.errors)


def check_points(plan: SweepPlan, progress=None) -> dict:
    """point id -> its problems, for every point that has any (``progress(done, total)`` as it goes)."""
    bad = {}
    for done, document in enumerate(plan.points, start=1):
        problems = point_problems(document)
        if problems:
            bad[document["point"]] = problems
        if progress is not None:
            progress(done, len(plan.points))
    return bad
