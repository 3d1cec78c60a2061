"""Sweep specs: YAML read into dataclasses and checked like scenarios.

A spec names the runs (a base scenario and variant each), the parameters
(each a ``--set`` path into the scenario, with values or a distribution and
bounds), the design that draws the points, the ``metrics.json`` keys to
collect, and ``set`` overrides that apply to every run (e.g. to shorten
them). Every point runs once per run::

    name: payload-and-friction
    runs:
      - {scenario: light-payload, variant: compensated}
    set: ["duration_s=10.0"]
    parameters:
      - {name: mass_error, path: faults.payload_model.mass_error, distribution: uniform, low: -0.1, high: 0.1}
      - {name: drift, path: faults.friction_drift.final_scale, distribution: normal, mean: 1.0, std: 0.1}
    design: {kind: latin_hypercube, samples: 50, seed: 7}
    metrics: [peak_translational_error_m, "segments[A-B].peak_translational_error_m", meets_targets]

:func:`load_sweep_spec` reads one (a bundled name of ``data/sweeps/`` or a
file) and raises :class:`SweepSpecError` listing every problem with its
field and YAML line; the points themselves are checked with the scenario
checks in ``sweeps.plan``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import field
from pathlib import Path
from typing import List, Optional

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.scenarios.scenario import Scenario
from shipcrane_drake.scenarios.thesis_fixed import thesis_source_of
from shipcrane_drake.schema import build, check_document, field_type_at
from shipcrane_drake.scenarios.unknowns import unknown_parameters

SWEEP_DIR = DATA_DIR / "sweeps"
DISTRIBUTIONS = ("uniform", "log_uniform", "normal", "choice")
DESIGNS = ("grid", "latin_hypercube", "monte_carlo", "sobol", "morris")
SALIB_DESIGNS = ("sobol", "morris")  # SALib's samplers: uniform (or log-uniform) parameters only
MAX_POINTS = 100_000  # a spec beyond this is a typo, not a study
_METRIC_PART = re.compile(r"^([A-Za-z_]\w*)((?:\[[^\[\]]+\])*)$")


class SweepSpecError(UserInputError):
    """A sweep spec with problems (each names its field and YAML line)."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"sweep spec {source}: {len(self.problems)} problem(s):\n{lines}")


@dataclasses.dataclass
class SweepRun:
    """A base run of every point: a scenario (bundled name or file) and its variant.

    Attributes:
        label: the run's name in the results (default: scenario/variant).
        scenario: a bundled scenario name or a .yaml file (relative to the spec's folder).
        variant: one of the scenario's variants (default: its first).
        set: ``--set`` overrides of this run only (after the spec's ``set``).
    """

    label: str = ""
    scenario: str = ""
    variant: str = ""
    set: List[str] = field(default_factory=list)


@dataclasses.dataclass
class SweepParameter:
    """One swept quantity: a scenario field (``path``, or several ``paths`` set alike) and how it is drawn.

    Attributes:
        name: its column in the results (default: the path).
        path: a ``--set`` path, e.g. ``faults.payload_model.mass_error``.
        paths: several paths that take the same value (instead of ``path``).
        distribution: "uniform" (low, high), "log_uniform" (0 < low < high),
            "normal" (mean, std; optionally truncated to [low, high]) or
            "choice" (one of ``values`` or of ``choices``, equally likely).
        values: numbers: the choices, or the grid's levels.
        choices: words (e.g. profile names): the choices, or the grid's levels.
        levels: for a grid of a uniform/log-uniform parameter: this many
            levels from low to high (evenly, or evenly in log).
        unit: shown in the tables and plots.
        runs: the run labels it applies to (default: every run); the other
            runs keep their value (e.g. the square wave's edge time only on
            the resolution runs).
    """

    name: str = ""
    path: str = ""
    paths: List[str] = field(default_factory=list)
    distribution: str = "uniform"
    low: Optional[float] = None
    high: Optional[float] = None
    mean: Optional[float] = None
    std: Optional[float] = None
    values: List[float] = field(default_factory=list)
    choices: List[str] = field(default_factory=list)
    levels: int = 0
    unit: str = ""
    runs: List[str] = field(default_factory=list)

    def applies_to(self, label: str) -> bool:
        return not self.runs or label in self.runs

    def all_paths(self) -> list[str]:
        return list(self.paths) if self.paths else [self.path]

    def levels_of(self) -> list:
        """The grid's levels of this parameter (values, choices, or ``levels`` from low to high)."""
        if self.values:
            return list(self.values)
        if self.choices:
            return list(self.choices)
        if self.levels >= 2 and self.distribution == "log_uniform":
            ratio = (self.high / self.low) ** (1.0 / (self.levels - 1))
            return [self.low * ratio**i for i in range(self.levels - 1)] + [self.high]
        if self.levels >= 2:
            step = (self.high - self.low) / (self.levels - 1)
            return [self.low + step * i for i in range(self.levels - 1)] + [self.high]
        return []


@dataclasses.dataclass
class SweepDesign:
    """How the points are drawn.

    Attributes:
        kind: "grid" (every combination of the parameters' levels),
            "latin_hypercube" (seeded, scipy.stats.qmc), "monte_carlo"
            (seeded independent draws), "sobol" (SALib's Saltelli design for
            Sobol' indices) or "morris" (SALib's elementary-effects design).
        samples: points of a Latin hypercube or Monte Carlo design; for
            "sobol" the base sample N (N (k + 2) points for k parameters; a
            power of 2); for "morris" the trajectories r (r (k + 1) points).
        seed: of every random draw: the same spec and seed give the same points.
        levels: Morris's grid levels (even, >= 2).
    """

    kind: str = "latin_hypercube"
    samples: int = 0
    seed: int = 0
    levels: int = 4


@dataclasses.dataclass
class SweepSpec:
    """A sweep: runs x points of a design over parameters, and the metrics to collect.

    Attributes:
        name, description: identification.
        runs: the base runs; every point runs once on each.
        parameters: the swept quantities.
        unknowns: names of ``data/unknowns.yaml`` (or ``[all]``): each becomes
            a parameter with the file's bounds, on the runs of the studies
            it can move (``scenarios.unknowns``), after ``parameters``.
        design: how the points are drawn.
        metrics: ``metrics.json`` keys to collect: a top-level key
            (``peak_translational_error_m``), an entry of a list
            (``peak_joint_error_deg[4]``), a segment by name
            (``segments[A-B].meets_target``), or a target by name
            (``targets_judged[heavy_a_to_e].meets_target``: every segment it
            judges met it; ``sweeps.point.targets_judged``).
        set: ``--set`` overrides of every run (e.g. ``duration_s=10`` to shorten them).
        allow_thesis_values: let a parameter vary a value the thesis fixes
            (``scenarios.thesis_fixed``); the results are then marked as
            departing from the thesis.
        recycle_after: a worker process is replaced after this many points
            (a bound on pydrake's per-build memory, ~0.4 MB a run); 0 (the
            default): never. Off by default because a Dask nanny's restart
            now and then fails to bring its worker back (seen about once in
            15-20 restarts on this 2-core machine, with and without the
            kernels of issue 17), which leaves the sweep a worker short.
    """

    name: str = ""
    description: str = ""
    runs: List[SweepRun] = field(default_factory=list)
    parameters: List[SweepParameter] = field(default_factory=list)
    unknowns: List[str] = field(default_factory=list)
    design: SweepDesign = field(default_factory=SweepDesign)
    metrics: List[str] = field(default_factory=list)
    set: List[str] = field(default_factory=list)
    allow_thesis_values: bool = False
    recycle_after: int = 0

    def parameter_names(self) -> list[str]:
        return [p.name or p.path for p in self.parameters]

    def thesis_departures(self) -> dict:
        """parameter name -> where the thesis fixes the value it varies (empty: none does)."""
        out = {}
        for name, parameter in zip(self.parameter_names(), self.parameters):
            sources = [thesis_source_of(path) for path in parameter.all_paths()]
            if any(sources):
                out[name] = next(s for s in sources if s)
        return out

    def target_metrics(self) -> list[str]:
        """The collected metrics that say whether a target holds (true/false)."""
        return [key for key in self.metrics if metric_leaf(key).startswith("meets_")]


# --------------------------------------------------------------------------
# Metric keys
# --------------------------------------------------------------------------
def metric_parts(key: str):
    """'segments[A-B].meets_target' -> [('segments', ['A-B']), ('meets_target', [])] (None if malformed)."""
    parts = []
    for piece in (key or "").split("."):
        match = _METRIC_PART.match(piece)
        if not match:
            return None
        parts.append((match.group(1), re.findall(r"\[([^\[\]]+)\]", match.group(2))))
    return parts


def metric_leaf(key: str) -> str:
    parts = metric_parts(key)
    return parts[-1][0] if parts else ""


def metric_value(metrics: dict, key: str):
    """The value at ``key`` in a metrics.json dict (None when absent); a segment is found by name."""
    node = metrics
    for name, indices in metric_parts(key) or []:
        if not isinstance(node, dict) or name not in node:
            return None
        node = node[name]
        for index in indices:
            if isinstance(node, list) and index.lstrip("-").isdigit():
                position = int(index)
                node = node[position] if -len(node) <= position < len(node) else None
            elif isinstance(node, list):
                node = next((item for item in node if isinstance(item, dict) and item.get("name") == index), None)
            elif isinstance(node, dict):
                node = node.get(index)
            else:
                return None
            if node is None:
                return None
    return node


# --------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------
def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def parameter_problems(parameter: SweepParameter, where: str, design: str, allow_thesis: bool) -> list[str]:
    """The problems of one parameter, each naming its field and the allowed values."""
    problems = []
    if parameter.path and parameter.paths:
        problems.append(f"{where}.paths: give `path` or `paths`, not both")
    if not parameter.path and not parameter.paths:
        problems.append(f"{where}.path: missing: a scenario field path, e.g. faults.payload_model.mass_error")
    for i, path in enumerate(parameter.all_paths() if (parameter.path or parameter.paths) else []):
        label = f"{where}.path" if parameter.path else f"{where}.paths[{i}]"
        tp, problem = field_type_at(Scenario, path)
        if tp is None:
            problems.append(f"{label}: {problem}")
            continue
        if tp not in (float, int, str, bool):
            problems.append(f"{label}: {path!r} is not a single value (a number or a word): give a path down to one")
        elif tp is int and not (parameter.values and all(float(v).is_integer() for v in parameter.values)
                                and (parameter.distribution == "choice" or design == "grid")):
            problems.append(f"{label}: {path!r} is an integer field: give integer `values` "
                            "(distribution: choice, or the levels of a grid)")
        elif tp in (str, bool) and not parameter.choices and not (tp is bool and parameter.values):
            problems.append(f"{label}: {path!r} is a {'word' if tp is str else 'true/false'} field: give `choices`")
        source = thesis_source_of(path)
        if source and not allow_thesis:
            problems.append(f"{label}: {path!r} is a value the thesis fixes ({source}); it is not an unknown. "
                            "Set `allow_thesis_values: true` to vary it anyway (the results are marked as "
                            "departing from the thesis)")
    distribution = parameter.distribution
    if distribution not in DISTRIBUTIONS:
        problems.append(f"{where}.distribution: {distribution!r} is not one of {list(DISTRIBUTIONS)}")
        return problems
    if parameter.values and parameter.choices:
        problems.append(f"{where}.choices: give `values` (numbers) or `choices` (words), not both")
    if distribution == "choice":
        if not parameter.values and not parameter.choices:
            problems.append(f"{where}.values: a choice needs at least one of `values` or `choices`")
    elif distribution in ("uniform", "log_uniform"):
        low, high = parameter.low, parameter.high
        if design != "grid" or not (parameter.values or parameter.choices):
            if low is None or high is None:
                problems.append(f"{where}.low: a {distribution} parameter needs `low` and `high`")
            elif not low < high:
                problems.append(f"{where}.low: low {low} must be below high {high}")
            elif distribution == "log_uniform" and low <= 0:
                problems.append(f"{where}.low: {low} must be > 0 for a log_uniform parameter")
    elif distribution == "normal":
        if parameter.mean is None or not _finite(parameter.mean):
            problems.append(f"{where}.mean: a normal parameter needs a finite `mean`")
        if parameter.std is None or not parameter.std > 0:
            problems.append(f"{where}.std: {parameter.std} must be > 0 for a normal parameter")
        if parameter.low is not None and parameter.high is not None and not parameter.low < parameter.high:
            problems.append(f"{where}.low: low {parameter.low} must be below high {parameter.high} (the truncation)")
    if design == "grid":
        if parameter.levels and parameter.levels < 2:
            problems.append(f"{where}.levels: {parameter.levels} must be >= 2 (or give `values`)")
        if not parameter.values and not parameter.choices and not parameter.levels:
            problems.append(f"{where}.levels: a grid needs each parameter's `values`, `choices` or `levels` (>= 2)")
        if distribution == "normal" and not parameter.values:
            problems.append(f"{where}.values: a grid of a normal parameter needs its `values`")
    elif parameter.levels:
        problems.append(f"{where}.levels: only a grid design uses `levels`")
    if design in SALIB_DESIGNS and distribution not in ("uniform", "log_uniform"):
        problems.append(f"{where}.distribution: a {design} design (SALib) takes uniform or log_uniform "
                        f"parameters, not {distribution!r}")
    return problems


def spec_problems(spec: SweepSpec) -> list[str]:
    """Every problem of the spec's own fields (the points are checked by ``sweeps.plan``)."""
    problems = []
    if not spec.runs:
        problems.append("runs: at least one run is needed, e.g. [{scenario: light-payload, variant: compensated}]")
    for i, run in enumerate(spec.runs):
        if not run.scenario:
            problems.append(f"runs[{i}].scenario: missing: a bundled scenario name or a .yaml file")
    labels = [run.label or run_label(run) for run in spec.runs]
    for label in sorted({x for x in labels if labels.count(x) > 1}):
        problems.append(f"runs: the label {label!r} is used twice: give each run its own `label`")
    if not spec.parameters:
        problems.append("parameters: at least one parameter (or an entry of `unknowns`) is needed")
    design = spec.design.kind
    if design not in DESIGNS:
        problems.append(f"design.kind: {design!r} is not one of {list(DESIGNS)}")
    for i, parameter in enumerate(spec.parameters):
        problems += parameter_problems(parameter, f"parameters[{i}]", design, spec.allow_thesis_values)
        for label in parameter.runs:
            if label not in labels:
                problems.append(f"parameters[{i}].runs: {label!r} is not a run label; they are {labels}")
    names = spec.parameter_names()
    for name in sorted({n for n in names if names.count(n) > 1}):
        problems.append(f"parameters: the name {name!r} is used twice: give each parameter its own `name`")
    if design != "grid":
        if spec.design.samples < 1:
            problems.append(f"design.samples: {spec.design.samples} must be >= 1 (points of a {design} design)")
    if spec.design.seed < 0:
        problems.append(f"design.seed: {spec.design.seed} must be >= 0")
    if design == "morris" and (spec.design.levels < 2 or spec.design.levels % 2):
        problems.append(f"design.levels: {spec.design.levels} must be an even number >= 2 (Morris grid levels)")
    if not spec.metrics:
        problems.append("metrics: at least one metrics.json key, e.g. peak_translational_error_m")
    for i, key in enumerate(spec.metrics):
        if metric_parts(key) is None:
            problems.append(f"metrics[{i}]: {key!r} is not a metrics.json key "
                            "(e.g. peak_translational_error_m, segments[A-B].meets_target, peak_joint_error_deg[4])")
    if spec.recycle_after < 0:
        problems.append(f"recycle_after: {spec.recycle_after} must be >= 0 (points per worker process; 0: never)")
    return problems


def run_label(run: SweepRun) -> str:
    stem = Path(run.scenario).stem if run.scenario.endswith((".yaml", ".yml")) else run.scenario
    return f"{stem}/{run.variant}" if run.variant else stem


# --------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------
def bundled_sweeps() -> dict[str, Path]:
    """name -> path of the sweep specs shipped with the package."""
    return {path.stem: path for path in sorted(SWEEP_DIR.glob("*.yaml"))}


def resolve_spec_path(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise UserInputError(f"sweep spec {name_or_path!r}: no such file")
        return path
    bundled = bundled_sweeps()
    if name_or_path not in bundled:
        raise UserInputError(f"sweep spec {name_or_path!r}: not a file and not a bundled spec; bundled are "
                             f"{sorted(bundled)}")
    return bundled[name_or_path]


def parse_sweep_spec(text, source: str = "sweep spec") -> SweepSpec:
    """A spec from YAML text; SweepSpecError lists every problem with its field and line."""
    check = check_document(text, SweepSpec, source)
    problems = list(check.problems)
    if check.data is None:
        raise SweepSpecError(source, problems)
    try:
        spec = build(SweepSpec, check.data)
    except Exception as error:  # noqa: BLE001 - reported as a problem of the document
        raise SweepSpecError(source, problems + [f"{source}: cannot be read into the schema: {error}"]) from error
    if not problems and spec.unknowns:
        runs = [(run.label or run_label(run), run.scenario) for run in spec.runs]
        expanded, unknown_problems = unknown_parameters(spec.unknowns, runs)
        spec.parameters += [build(SweepParameter, p) for p in expanded]
        problems = [check.locate(p) for p in unknown_problems]
    if not problems:
        problems = [check.locate(p) for p in spec_problems(spec)]
    if problems:
        raise SweepSpecError(source, problems)
    return spec


def load_sweep_spec(name_or_path: str) -> tuple[SweepSpec, Path, bytes]:
    """(spec, its file, its bytes) of a bundled name or a file; SweepSpecError on any problem."""
    path = resolve_spec_path(name_or_path)
    data = path.read_bytes()
    spec = parse_sweep_spec(data, path.name)
    if not spec.name:
        spec.name = path.stem
    return spec, path, data
