"""Structural checks of input against the dataclass schemas, before loading.

``pydrake.common.yaml.yaml_load_typed`` stops at the first problem and does
not say where it is ("The fields ['x'] were unknown to the schema", "could
not convert string to float: 'abc'", or a bare TypeError). So a document is
first composed with PyYAML (which keeps the line of every node) and walked
against the schema's type hints: every unknown key, wrong type, duplicate
key, NaN or infinity is reported at once, with its field path and line.
What is well-formed is kept (``DocumentCheck.data``) so that the semantic
checks can still run on the rest of the document.

``--set KEY=VALUE`` overrides are applied to the composed document (so the
same walk checks them; their problems say "--set KEY" instead of a line).

``instance_problems(obj)`` does the same walk over Python objects: the
arguments of the API (a ``DiagramConfig`` built in code).
"""

from __future__ import annotations

import dataclasses
import difflib
import io
import math
import re
import typing
from typing import Any, Optional

import numpy as np
import yaml
from yaml.constructor import SafeConstructor

MAX_SHOWN = 60  # characters of a value shown in a message
# libyaml's composer when PyYAML has it (8x faster; the same nodes and marks).
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Missing:
    pass


MISSING = _Missing()  # a field whose value was rejected (the default is used)


def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


def _unwrap_optional(tp):
    """(inner type, optional?)"""
    if typing.get_origin(tp) is typing.Union:
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def describe_type(tp) -> str:
    inner, optional = _unwrap_optional(tp)
    origin = typing.get_origin(inner)
    if origin in (list, typing.List):
        (item,) = typing.get_args(inner) or (Any,)
        text = f"a list of {describe_type(item).removeprefix('a ').removeprefix('an ')}s"
    elif origin in (dict, typing.Dict):
        text = "a mapping"
    elif dataclasses.is_dataclass(inner):
        text = f"a mapping of {inner.__name__} fields"
    elif inner is float:
        text = "a finite number"
    elif inner is int:
        text = "an integer"
    elif inner is bool:
        text = "true or false"
    elif inner is str:
        text = "a string"
    else:
        text = getattr(inner, "__name__", str(inner))
    return text + (" or null" if optional else "")


def shown(value) -> str:
    text = repr(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= MAX_SHOWN else text[: MAX_SHOWN - 3] + "..."


# Fields whose value may be +infinity (YAML .inf): a load-cell loss "until the
# end of the run", a runaway bound "none" (runaway.RunawayLimits).
INFINITY_ALLOWED_FIELDS = frozenset({
    "dropout_s", "tracking_error_limit_m", "joint_error_limit_deg", "joint_error_limit_m",
    "joint_limit_tolerance_deg", "joint_limit_tolerance_m",
})


def _infinity_allowed(path: str, number: float) -> bool:
    field = re.sub(r"\[\d+\]", "", path).rsplit(".", 1)[-1]
    return number == math.inf and field in INFINITY_ALLOWED_FIELDS


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


# --------------------------------------------------------------------------
# YAML documents
# --------------------------------------------------------------------------
@dataclasses.dataclass
class DocumentCheck:
    """Result of checking a YAML document against a schema.

    Attributes:
        data: the well-formed part as plain Python data (None: nothing usable).
        problems: each "path (line N): what is wrong; what is allowed".
        locations: field path -> "line N" (or "--set KEY") of every node seen.
        bad_paths: field paths already reported (their semantic checks are
            skipped: the default stands in for the rejected value).
    """

    data: Optional[dict]
    problems: list
    locations: dict
    bad_paths: set

    def locate(self, message: str) -> str:
        """Adds "(line N)" after the field path that starts ``message``."""
        match = _PATH.match(message)
        head, sep, rest = message.partition(":")
        if not match or not sep or "(line" in head or "--set" in head:
            return message
        where = location_of(self.locations, match.group(0))
        return f"{head} ({where}){sep}{rest}" if where else message


_PATH = re.compile(r"[A-Za-z_][\w.\[\]]*")


def location_of(locations: dict, path: str) -> str:
    """The location of ``path`` or of its nearest ancestor that has one."""
    while path:
        if path in locations:
            return locations[path]
        cut = max(path.rfind("."), path.rfind("["))
        if cut <= 0:
            break
        path = path[:cut]
    return locations.get(path, "")


class _Walker:
    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []
        self.locations: dict[str, str] = {}
        self.bad: set[str] = set()
        self._constructor = SafeConstructor()

    def where(self, node) -> str:
        mark = node.start_mark
        if mark.name.startswith("--set"):
            return mark.name
        return f"line {mark.line + 1}"

    def report(self, path, node, text) -> None:
        where = self.where(node) if node is not None else ""
        label = path or "document"
        self.problems.append(f"{label} ({where}): {text}" if where else f"{label}: {text}")
        self.bad.add(path)

    def scalar(self, node):
        try:
            return self._constructor.construct_object(node, deep=True)
        except Exception:  # a malformed tagged scalar (!!timestamp, !!binary ...)
            return MISSING

    def walk(self, node, tp, path):
        """The plain value of ``node`` checked against ``tp`` (MISSING if bad)."""
        self.locations.setdefault(path, self.where(node))
        inner, optional = _unwrap_optional(tp)
        if isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null":
            if optional:
                return None
            self.report(path, node, f"null is not allowed: expected {describe_type(tp)}")
            return MISSING
        origin = typing.get_origin(inner)
        if dataclasses.is_dataclass(inner):
            return self.mapping(node, inner, path)
        if origin in (list, typing.List):
            (item,) = typing.get_args(inner)
            if not isinstance(node, yaml.SequenceNode):
                self.report(path, node, f"{self._kind(node)} given: expected {describe_type(tp)}")
                return MISSING
            values = [self.walk(child, item, _join(path, i)) for i, child in enumerate(node.value)]
            return MISSING if any(v is MISSING for v in values) else values
        if origin in (dict, typing.Dict):
            key_tp, value_tp = typing.get_args(inner)
            if not isinstance(node, yaml.MappingNode):
                self.report(path, node, f"{self._kind(node)} given: expected {describe_type(tp)}")
                return MISSING
            out = {}
            for key_node, value_node in node.value:
                key = self.walk(key_node, key_tp, path)
                value = self.walk(value_node, value_tp, _join(path, str(key)))
                if key is not MISSING and value is not MISSING:
                    out[key] = value
            return out
        if not isinstance(node, yaml.ScalarNode):
            self.report(path, node, f"{self._kind(node)} given: expected {describe_type(tp)}")
            return MISSING
        return self.leaf(node, inner, path, describe_type(tp))

    @staticmethod
    def _kind(node) -> str:
        if isinstance(node, yaml.MappingNode):
            return "a mapping"
        if isinstance(node, yaml.SequenceNode):
            return "a list"
        return f"the value {shown(node.value)}"

    def leaf(self, node, tp, path, expected):
        value = self.scalar(node)
        text = node.value
        if value is MISSING:
            self.report(path, node, f"{shown(text)} cannot be read: expected {expected}")
            return MISSING
        if tp is float:
            number = _as_float(value, node)
            if number is None:
                self.report(path, node, f"{shown(text)} is not a number: expected {expected}")
                return MISSING
            if not math.isfinite(number) and not _infinity_allowed(path, number):
                self.report(path, node, f"{text} is not finite: expected {expected} (no NaN or infinity)")
                return MISSING
            return number
        if tp is int:
            if isinstance(value, bool) or not isinstance(value, int):
                self.report(path, node, f"{shown(text)} is not an integer: expected {expected}")
                return MISSING
            return value
        if tp is bool:
            if not isinstance(value, bool):
                self.report(path, node, f"{shown(text)} is not true or false: expected {expected}")
                return MISSING
            return value
        if tp is str:
            if not isinstance(value, str):
                self.report(
                    path, node, f"{shown(text)} is not a string: expected {expected} (quote it: \"{text}\")"
                )
                return MISSING
            return value
        return value

    def mapping(self, node, cls, path):
        if not isinstance(node, yaml.MappingNode):
            self.report(path, node, f"{self._kind(node)} given: expected {describe_type(cls)}")
            return MISSING
        hints = _hints(cls)
        names = [f.name for f in dataclasses.fields(cls)]
        out, seen = {}, {}
        for key_node, value_node in node.value:
            key = self.scalar(key_node) if isinstance(key_node, yaml.ScalarNode) else MISSING
            if not isinstance(key, str):
                self.report(path, key_node, f"the key {shown(getattr(key_node, 'value', '?'))} is not a field name")
                continue
            child = _join(path, key)
            if key in seen:
                self.report(child, key_node, f"given twice (also on {seen[key]}); give each field once")
                continue
            seen[key] = self.where(key_node)
            self.locations[child] = self.where(key_node)
            if key not in hints:
                close = difflib.get_close_matches(key, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.report(
                    child, key_node, f"unknown field{hint}; the fields of {path or 'the document'} are {names}"
                )
                continue
            value = self.walk(value_node, hints[key], child)
            if value is not MISSING:
                out[key] = value
        return out


def _as_float(value, node) -> Optional[float]:
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:  # an integer beyond the float range
            return math.inf
    # PyYAML (YAML 1.1) reads 1e-3 as a string; Drake's loader reads it as a
    # number. Accept plain (unquoted) scalars that Python reads as a float.
    if isinstance(value, str) and not node.style:  # None (PyYAML) or "" (libyaml): plain
        try:
            return float(value)
        except ValueError:
            return None
    return None


def syntax_problem(error: yaml.YAMLError, source: str) -> str:
    mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
    problem = getattr(error, "problem", None) or str(error).splitlines()[0]
    context = getattr(error, "context", None)
    what = f"{problem} ({context})" if context else problem
    if isinstance(error, yaml.reader.ReaderError):
        return f"{source} (position {error.position}): not YAML text: {error.reason}"
    if mark is not None:
        return f"{source} (line {mark.line + 1}, column {mark.column + 1}): YAML syntax error: {what}"
    return f"{source}: YAML syntax error: {what}"


class _NamedText(io.StringIO):
    def __init__(self, text: str, name: str):
        super().__init__(text)
        self.name = name


_INDEX = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def _override_parts(key: str):
    """'diagram.commands[0].duration_s' -> ['diagram', 'commands', 0, 'duration_s'] (None if malformed)."""
    parts = []
    for piece in key.split("."):
        match = _INDEX.match(piece)
        if not match:
            return None
        parts.append(match.group(1))
        parts += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return parts


def apply_overrides(root, overrides, problems: list):
    """Puts each ``KEY=VALUE`` of ``overrides`` into the composed document ``root``."""
    for assignment in overrides:
        if "=" not in assignment:
            problems.append(f"--set {assignment!r}: expected KEY=VALUE, e.g. diagram.payload=light")
            continue
        key, text = assignment.split("=", 1)
        key = key.strip()
        label = f"--set {key}"
        parts = _override_parts(key)
        if not parts:
            problems.append(f"{label}: {key!r} is not a field path (e.g. diagram.commands[0].duration_s)")
            continue
        try:
            value = yaml.compose(_NamedText(text, label), Loader=_LOADER)
        except yaml.YAMLError as error:
            problems.append(f"{label}: cannot read the value {text!r}: {syntax_problem(error, 'value')}")
            continue
        if value is None:
            value = yaml.compose(_NamedText("null", label), Loader=_LOADER)
        node = root
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(str(p) for p in parts[:depth]) or "the scenario"
            if isinstance(part, int):
                if not isinstance(node, yaml.SequenceNode) or part >= len(node.value):
                    size = len(node.value) if isinstance(node, yaml.SequenceNode) else 0
                    problems.append(f"{label}: {where} has {size} entries; index {part} does not exist")
                    break
                if last:
                    node.value[part] = value
                else:
                    node = node.value[part]
                continue
            if not isinstance(node, yaml.MappingNode):
                problems.append(f"{label}: {where} is not a group of fields")
                break
            entry = next((pair for pair in node.value if getattr(pair[0], "value", None) == part), None)
            if last:
                if entry is None:
                    node.value.append((yaml.ScalarNode("tag:yaml.org,2002:str", part, value.start_mark), value))
                else:
                    node.value[node.value.index(entry)] = (entry[0], value)
            else:
                if entry is None or (isinstance(entry[1], yaml.ScalarNode) and entry[1].tag.endswith("null")):
                    child = yaml.MappingNode("tag:yaml.org,2002:map", [], value.start_mark)
                    if entry is None:
                        node.value.append((yaml.ScalarNode("tag:yaml.org,2002:str", part, value.start_mark), child))
                    else:
                        node.value[node.value.index(entry)] = (entry[0], child)
                    node = child
                else:
                    node = entry[1]


def check_document(text, schema, source: str, overrides=()) -> DocumentCheck:
    """Checks a YAML document (text or bytes) against the dataclass ``schema``."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as error:
            return DocumentCheck(
                None,
                [f"{source} (byte {error.start}): not a UTF-8 text file; a scenario is a YAML text file"],
                {},
                {""},
            )
    try:
        root = yaml.compose(_NamedText(text, source), Loader=_LOADER)
    except yaml.YAMLError as error:
        return DocumentCheck(None, [syntax_problem(error, source)], {}, {""})
    problems: list[str] = []
    if root is None or (isinstance(root, yaml.ScalarNode) and root.tag == "tag:yaml.org,2002:null"):
        return DocumentCheck(
            None,
            [f"{source}: the document is empty; a scenario is a mapping of fields (at least `name: ...`)"],
            {},
            {""},
        )
    if not isinstance(root, yaml.MappingNode):
        walker = _Walker(source)
        return DocumentCheck(
            None,
            [
                f"{source} (line {root.start_mark.line + 1}): the document is {_Walker._kind(root)}, "
                f"not a mapping of fields; a scenario starts with e.g. `name: my-study`"
            ],
            walker.locations,
            {""},
        )
    apply_overrides(root, overrides, problems)
    walker = _Walker(source)
    data = walker.mapping(root, schema, "")
    return DocumentCheck(data, problems + walker.problems, walker.locations, walker.bad)


def build(cls, data: dict):
    """A ``cls`` instance from checked plain data (missing fields keep their defaults)."""
    hints = _hints(cls)
    kwargs = {}
    for name, value in data.items():
        kwargs[name] = _build_value(hints[name], value)
    return cls(**kwargs)


def _build_value(tp, value):
    inner, _ = _unwrap_optional(tp)
    if value is None:
        return None
    if dataclasses.is_dataclass(inner):
        return build(inner, value)
    origin = typing.get_origin(inner)
    if origin in (list, typing.List):
        (item,) = typing.get_args(inner)
        return [_build_value(item, v) for v in value]
    if origin in (dict, typing.Dict):
        _, value_tp = typing.get_args(inner)
        return {k: _build_value(value_tp, v) for k, v in value.items()}
    if inner is float:
        return float(value)
    return value


_UNKNOWN = re.compile(r"The fields \[(.*)\] were unknown to the schema")
_EXPECTED = re.compile(r"Expected a .* value for '([^']+)'")


def translate_loader_error(error: Exception, check: DocumentCheck, source: str) -> list[str]:
    """yaml_load_typed's message, with the field path and line where they can be found."""
    message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    names = []
    match = _UNKNOWN.search(message)
    if match:
        names = [n.strip().strip("'\"") for n in match.group(1).split(",")]
    match = _EXPECTED.search(message)
    if match:
        names = [match.group(1)]
    out = []
    for name in names:
        for path, where in check.locations.items():
            if path == name or path.endswith("." + name):
                out.append(f"{path} ({where}): {message}")
    return out or [f"{source}: cannot be read into the schema: {message}"]


# --------------------------------------------------------------------------
# Python objects (API arguments)
# --------------------------------------------------------------------------
def instance_problems(obj, tp=None, path: str = "") -> list[str]:
    """Type problems of a dataclass instance tree (wrong types, NaN/inf), by field path."""
    problems: list[str] = []
    _check_instance(obj, tp if tp is not None else type(obj), path, problems)
    return problems


def _check_instance(value, tp, path, problems) -> None:
    inner, optional = _unwrap_optional(tp)
    label = path or "value"
    if value is None:
        if not optional:
            problems.append(f"{label}: None is not allowed: expected {describe_type(tp)}")
        return
    if dataclasses.is_dataclass(inner):
        if getattr(inner, "accepts_mapping", False) and isinstance(value, typing.Mapping):
            return  # a mapping form the type's own resolver checks (e.g. add_manipulator's payload)
        if not isinstance(value, inner):
            problems.append(f"{label}: {type(value).__name__} given: expected a {inner.__name__}")
            return
        for name, hint in _hints(inner).items():
            _check_instance(getattr(value, name), hint, _join(path, name), problems)
        return
    origin = typing.get_origin(inner)
    if origin in (list, typing.List):
        if not isinstance(value, (list, tuple)):
            extra = " (use .tolist())" if isinstance(value, np.ndarray) else ""
            problems.append(f"{label}: {type(value).__name__} given: expected {describe_type(tp)}{extra}")
            return
        (item,) = typing.get_args(inner)
        for i, element in enumerate(value):
            _check_instance(element, item, _join(path, i), problems)
        return
    if origin in (dict, typing.Dict):
        if not isinstance(value, typing.Mapping):
            problems.append(f"{label}: {type(value).__name__} given: expected a mapping")
        return
    if inner is float:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            problems.append(f"{label}: {shown(value)} is not a number: expected {describe_type(tp)}")
        elif not math.isfinite(float(value)) and not _infinity_allowed(path, float(value)):
            problems.append(f"{label}: {value} is not finite: expected {describe_type(tp)} (no NaN or infinity)")
        return
    if inner is int:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            problems.append(f"{label}: {shown(value)} is not an integer")
        return
    if inner is bool:
        if not isinstance(value, (bool, np.bool_)):
            problems.append(f"{label}: {shown(value)} is not true or false")
        return
    if inner is str and not isinstance(value, str):
        problems.append(f"{label}: {shown(value)} is not a string")


def field_type_at(schema, key: str):
    """(type, problem) of the field at the ``--set``-style path ``key`` of the dataclass ``schema``.

    ``type`` is the field's type with Optional removed (``float``, ``str``,
    a dataclass, ``List[...]``) or None with ``problem`` saying which part of
    the path is not a field (and which fields are there).
    """
    parts = _override_parts(key or "")
    if not parts:
        return None, f"{key!r} is not a field path (e.g. diagram.commands[0].duration_s)"
    tp = schema
    walked = ""
    for part in parts:
        inner, _ = _unwrap_optional(tp)
        if isinstance(part, int):
            if typing.get_origin(inner) not in (list, typing.List):
                return None, f"{walked or 'the document'} is not a list; [{part}] does not apply"
            (tp,) = typing.get_args(inner)
            walked = _join(walked, part)
            continue
        if not dataclasses.is_dataclass(inner):
            return None, f"{walked or 'the document'} has no fields; .{part} does not apply"
        hints = _hints(inner)
        if part not in hints:
            names = ", ".join(f.name for f in dataclasses.fields(inner))
            return None, f"{_join(walked, part)!r} is not a field; {walked or 'the document'} has: {names}"
        tp = hints[part]
        walked = _join(walked, part)
    return _unwrap_optional(tp)[0], ""
