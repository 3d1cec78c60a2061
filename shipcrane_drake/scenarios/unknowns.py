"""The unknowns of issue 14 (``data/unknowns.yaml``): what the thesis leaves to us, with plausible bounds.

One file holds every unknown's bounds and reasoning (docs/model.md,
"Unknowns and their bounds"). A sweep spec names them (``unknowns:
[...]``, or ``[all]``) instead of copying their bounds: each becomes a
parameter that applies to the spec's runs of the studies it can move
(:func:`unknown_parameters`); ``shipcrane calibrate`` fits within the
same bounds (``sweeps.calibration``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import field
from pathlib import Path
from typing import List, Optional

import yaml

from shipcrane_drake.errors import ConfigError
from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.scenarios.thesis_fixed import thesis_source_of

UNKNOWNS_FILE = DATA_DIR / "unknowns.yaml"
ALL = "all"  # ``unknowns: [all]``: every unknown that moves one of the spec's runs


@dataclasses.dataclass
class Unknown:
    """One unknown: a scenario field (``path``), its bounds and the studies it can move.

    Attributes:
        name: its name in specs, tables and the calibration.
        path: the ``--set`` path it sets.
        distribution: "uniform", "log_uniform" (low, high) or "choice"
            (``values`` numbers or ``choices`` words).
        default: the documented value, what a run uses without an override.
        studies: the bundled scenarios whose numbers it can move.
        reason, source: why these bounds (docs/model.md).
    """

    name: str
    path: str
    distribution: str
    default: object
    studies: List[str]
    reason: str
    source: str
    low: Optional[float] = None
    high: Optional[float] = None
    values: List[float] = field(default_factory=list)
    choices: List[str] = field(default_factory=list)
    unit: str = ""

    def options(self) -> list:
        """The choices of a choice unknown (numbers or words)."""
        return list(self.values) if self.values else list(self.choices)

    def contains(self, value) -> bool:
        """``value`` is within the bounds (a choice: one of the options)."""
        if self.distribution == "choice":
            return value in self.options()
        return isinstance(value, (int, float)) and self.low <= float(value) <= self.high

    def parameter(self, runs: list[str]) -> dict:
        """The sweep parameter (``SweepParameter`` fields) of this unknown, on the run labels ``runs``."""
        return {"name": self.name, "path": self.path, "distribution": self.distribution,
                "low": self.low, "high": self.high, "values": list(self.values), "choices": list(self.choices),
                "unit": self.unit, "runs": list(runs)}


def _problems(entry: dict, i: int) -> list[str]:
    where = f"{UNKNOWNS_FILE.name}: unknowns[{i}] ({entry.get('name', '?')})"
    problems = []
    for key in ("name", "path", "distribution", "studies", "reason", "source"):
        if not entry.get(key):
            problems.append(f"{where}.{key}: missing")
    if thesis_source_of(str(entry.get("path", ""))):
        problems.append(f"{where}.path: {entry.get('path')!r} is a value the thesis fixes "
                        f"({thesis_source_of(str(entry['path']))}); it is not an unknown")
    kind = entry.get("distribution")
    if kind in ("uniform", "log_uniform"):
        low, high = entry.get("low"), entry.get("high")
        if low is None or high is None or not low < high or (kind == "log_uniform" and low <= 0):
            problems.append(f"{where}: needs 0 {'<' if kind == 'log_uniform' else '<='} low < high")
        elif not low <= entry.get("default", low - 1) <= high:
            problems.append(f"{where}.default: {entry.get('default')} is outside [{low}, {high}]")
    elif kind == "choice":
        if entry.get("default") not in (entry.get("values") or entry.get("choices") or []):
            problems.append(f"{where}.default: {entry.get('default')!r} is not one of its values/choices")
    else:
        problems.append(f"{where}.distribution: {kind!r} is not uniform, log_uniform or choice")
    return problems


@functools.lru_cache(maxsize=None)
def load_unknowns(path: Path = UNKNOWNS_FILE) -> tuple:
    """The unknowns of ``data/unknowns.yaml`` (ConfigError naming the entry and field of any problem)."""
    document = yaml.safe_load(Path(path).read_text()) or {}
    entries = document.get("unknowns") or []
    problems = [p for i, entry in enumerate(entries) for p in _problems(entry, i)]
    names = [e.get("name") for e in entries]
    problems += [f"{Path(path).name}: the name {n!r} is used twice" for n in sorted({n for n in names if names.count(n) > 1})]
    if problems:
        raise ConfigError(problems)
    known = {f.name for f in dataclasses.fields(Unknown)}
    return tuple(Unknown(**{k: v for k, v in entry.items() if k in known}) for entry in entries)


def unknowns_by_name() -> dict:
    return {u.name: u for u in load_unknowns()}


def study_of(scenario: str) -> str:
    """The bundled scenario a spec run names (a file's stem for a .yaml path)."""
    return Path(scenario).stem if scenario.endswith((".yaml", ".yml")) else scenario


def unknown_parameters(names: list[str], runs: list[tuple[str, str]]) -> tuple[list[dict], list[str]]:
    """(parameters, problems): the sweep parameters of the unknowns ``names`` on ``runs`` ((label, scenario) pairs).

    Each applies only to the runs of the studies it can move; ``all`` is
    every unknown that moves at least one of the runs. A name that is not
    an unknown, or an unknown that moves none of the runs, is a problem.
    """
    table = unknowns_by_name()
    wanted = list(table) if list(names) == [ALL] else list(names)
    parameters, problems = [], []
    for i, name in enumerate(wanted):
        unknown = table.get(name)
        if unknown is None:
            problems.append(f"unknowns[{i}]: {name!r} is not an unknown of {UNKNOWNS_FILE.name}; they are "
                            f"{sorted(table)} (or [all])")
            continue
        labels = [label for label, scenario in runs if study_of(scenario) in unknown.studies]
        if labels:
            parameters.append(unknown.parameter(labels))
        elif list(names) != [ALL]:
            problems.append(f"unknowns[{i}]: {name!r} moves none of the runs (it moves {unknown.studies})")
    return parameters, problems
