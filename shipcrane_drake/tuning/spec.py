"""Tuning specs (``shipcrane gains tune SPEC``): YAML read into dataclasses and checked as sweep specs are.

A spec names the tasks the gains must hold (runs: scenario and variant,
whose targets judge them), what is searched (``gains``: a parametrisation
of ``tuning.parametrisation`` and its bounds), the objective, the hard
constraints, the model errors, sensor noise and sea states to hold under
(``draws``: sweep parameters, drawn twice: the **search** draws the search
sees and the **held-out** draws it never sees), and the search's own size::

    name: setpoint-weights
    runs:
      - {label: heavy, scenario: heavy-payload, variant: compensated}
    gains:
      kind: setpoint_weight
      parameters:
        - {joints: [1, 2, 3], low: 0.0, high: 1.2}
        - {joints: [4, 5, 6], low: 0.0, high: 1.2}
    objective: {kind: probability, margin: 0.0}
    constraints: {actuator_peak_max: 1.0, loop_gain_below: 1.0}
    draws:
      parameters:
        - {name: payload_mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1}
      search: {samples: 8, seed: 2801}
      held_out: {samples: 40, seed: 1503}
    search: {samples: 8, refine: 4, seed: 2802}

:func:`load_tune_spec` reads a bundled name (``data/tunings/``) or a file
and raises :class:`TuneSpecError` listing every problem with its field and
YAML line; the scenarios themselves are checked when the tuning is planned
(``tuning.tune``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from pathlib import Path
from typing import List, Optional

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS
from shipcrane_drake.model.parameters import DATA_DIR, NUM_JOINTS
from shipcrane_drake.schema import build, check_document
from shipcrane_drake.sweeps.spec import SweepParameter, SweepRun, parameter_problems, run_label
from shipcrane_drake.tuning.parametrisation import DESIGN_PARAMETERS, KINDS
from shipcrane_drake.tuning.search import OBJECTIVES

__all__ = ["TUNING_DIR", "TuneSpec", "TuneSpecError", "load_tune_spec", "parse_tune_spec", "bundled_tunings"]

TUNING_DIR = DATA_DIR / "tunings"
DRAW_KINDS = ("monte_carlo", "latin_hypercube")
MAX_CANDIDATES = 200  # design samples + refinement rounds beyond this are a typo, not a search


class TuneSpecError(UserInputError):
    """A tuning spec with problems (each names its field and YAML line)."""

    def __init__(self, source: str, problems: list[str]):
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"tuning spec {source}: {len(self.problems)} problem(s):\n{lines}")


@dataclasses.dataclass
class TuneVariable:
    """One searched quantity.

    Attributes:
        name: its name in the results (default: made from the joints, or the
            design parameter's own name, which ``design`` requires).
        joints: the joints (1-6) it acts on (``setpoint_weight``, ``table``).
        gain: the Eq. 2.11 gain it scales: kp, ki, kd1 or kd2 (``table``).
        low, high: its bounds (a weight; a factor on the base table; or the
            design parameter's value).
        unit: shown in the tables.
    """

    name: str = ""
    joints: List[int] = field(default_factory=list)
    gain: str = ""
    low: Optional[float] = None
    high: Optional[float] = None
    unit: str = ""


@dataclasses.dataclass
class TuneGains:
    """The parametrisation: ``kind`` (setpoint_weight, design or table) and its variables."""

    kind: str = "setpoint_weight"
    parameters: List[TuneVariable] = field(default_factory=list)


@dataclasses.dataclass
class TuneObjective:
    """``kind``: "probability" (P(every target holds with ``margin``) over the search draws) or
    "worst_margin" (the smallest margin over them); ``margin``: the room asked below each target, a fraction
    (0.1: peak <= 0.9 x target), in [0, 1)."""

    kind: str = "probability"
    margin: float = 0.0


@dataclasses.dataclass
class MarginFloor:
    """The loop margins no candidate may go below (per joint, the loop as simulated at pose A).

    Attributes:
        phase_deg: the phase margin floor, deg; null: each joint's margin with
            the base gains (the thesis design's, as ``shipcrane gains analyse``
            prints them).
        gain_margin: the floor of the factor the loop gain may grow by; null:
            the base gains' per joint.
    """

    phase_deg: Optional[float] = None
    gain_margin: Optional[float] = None


@dataclasses.dataclass
class TuneConstraints:
    """The hard constraints: a candidate that breaks one is never returned.

    Attributes:
        margin_floor: the loop margins (checked before a candidate is run).
        actuator_peak_max: the largest |command| / limit on any search draw
            (``data/arms/garretson-2005.yaml`` (``actuators``); 1: the limits).
        loop_gain_below: the Friedland-Park feed-through loop gain bound
            (Eq. 3.18; gains/estimator_loop.py): must stay below it.
        allow_runaway_stops: false (default): a runaway stop on a search draw
            makes the candidate infeasible.
    """

    margin_floor: MarginFloor = field(default_factory=MarginFloor)
    actuator_peak_max: float = 1.0
    loop_gain_below: float = 1.0
    allow_runaway_stops: bool = False


@dataclasses.dataclass
class DrawSet:
    """One set of draws: ``kind`` monte_carlo or latin_hypercube, ``samples``, ``seed``."""

    kind: str = "monte_carlo"
    samples: int = 0
    seed: int = 0


@dataclasses.dataclass
class TuneDraws:
    """What the gains must hold under: sweep parameters (``sweeps.spec.SweepParameter``), drawn twice.

    Attributes:
        parameters: the model errors, sensor noise and sea states (paths into the scenario).
        set: ``--set`` overrides every run of a draw takes (e.g. the lists the paths index).
        search: the draws the search sees (every candidate on the same ones).
        held_out: the draws it never sees, for validation (another seed).
    """

    parameters: List[SweepParameter] = field(default_factory=list)
    set: List[str] = field(default_factory=list)
    search: DrawSet = field(default_factory=lambda: DrawSet(samples=8, seed=1))
    held_out: DrawSet = field(default_factory=lambda: DrawSet(samples=40, seed=2))


@dataclasses.dataclass
class TuneSearch:
    """The search's size: ``samples`` Latin-hypercube candidates (besides the start), ``refine`` surrogate rounds."""

    samples: int = 8
    refine: int = 4
    seed: int = 0


@dataclasses.dataclass
class TuneSpec:
    """A tuning (module docstring).

    Attributes:
        name, description: identification.
        runs: the tasks (a scenario with targets, and its variant); a draw
            holds when every judged target of every run holds.
        gains: what is searched.
        objective: what is maximised over the search draws.
        constraints: what no returned candidate may break.
        draws: the model errors and the two sets of draws.
        search: the search's size and seed.
        validate_baseline: also run the base gains on the held-out draws (paired).
        set: ``--set`` overrides of every run (e.g. ``duration_s=10`` in a test).
        recycle_after: as in a sweep spec.
    """

    name: str = ""
    description: str = ""
    runs: List[SweepRun] = field(default_factory=list)
    gains: TuneGains = field(default_factory=TuneGains)
    objective: TuneObjective = field(default_factory=TuneObjective)
    constraints: TuneConstraints = field(default_factory=TuneConstraints)
    draws: TuneDraws = field(default_factory=TuneDraws)
    search: TuneSearch = field(default_factory=TuneSearch)
    validate_baseline: bool = True
    set: List[str] = field(default_factory=list)
    recycle_after: int = 0

    def labels(self) -> list[str]:
        return [run.label or run_label(run) for run in self.runs]


def _finite(value) -> bool:
    return value is not None and isinstance(value, (int, float)) and math.isfinite(value)


def _variable_problems(kind: str, variables: list, where: str) -> list[str]:
    problems = []
    if not variables:
        problems.append(f"{where}: at least one variable is needed")
    seen_joints, names = {}, []
    for i, v in enumerate(variables):
        at = f"{where}[{i}]"
        if not (_finite(v.low) and _finite(v.high)) or v.low >= v.high:
            problems.append(f"{at}: low and high must be finite numbers with low < high (got {v.low}, {v.high})")
        if kind == "design":
            if v.name not in DESIGN_PARAMETERS:
                problems.append(f"{at}.name: {v.name!r} is not a design parameter; they are {list(DESIGN_PARAMETERS)}")
            else:
                lo, hi = DESIGN_PARAMETERS[v.name][1]
                if _finite(v.low) and _finite(v.high) and not (lo < v.low and v.high < hi):
                    problems.append(f"{at}: {v.name} must lie in ({lo:g}, {hi:g}) (got [{v.low}, {v.high}])")
            if v.joints or v.gain:
                problems.append(f"{at}: a design parameter acts on every joint; joints and gain are not taken")
            names.append(v.name)
            continue
        if not v.joints:
            problems.append(f"{at}.joints: the joints (1-{NUM_JOINTS}) it acts on are needed")
        for j in v.joints:
            if not (isinstance(j, int) and 1 <= j <= NUM_JOINTS):
                problems.append(f"{at}.joints: {j!r} is not a joint (1-{NUM_JOINTS})")
        if kind == "table":
            if v.gain not in GAIN_FIELDS:
                problems.append(f"{at}.gain: {v.gain!r} is not one of {list(GAIN_FIELDS)}")
            if _finite(v.low) and v.low <= 0:
                problems.append(f"{at}.low: {v.low} must be > 0 (a factor on the base table)")
        else:
            if v.gain:
                problems.append(f"{at}.gain: a set-point weight acts on KD1 only; gain is not taken")
            if _finite(v.low) and v.low < 0:
                problems.append(f"{at}.low: {v.low} must be >= 0 (KD1 = weight x KD2)")
        for j in v.joints:
            key = (v.gain if kind == "table" else "kd1", j)
            if key in seen_joints:
                problems.append(f"{at}.joints: joint {j} is already set by {where}[{seen_joints[key]}]")
            seen_joints[key] = i
        names.append(v.name)
    named = [n for n in names if n]
    for n in sorted({n for n in named if named.count(n) > 1}):
        problems.append(f"{where}: the name {n!r} is used twice")
    return problems


def tune_spec_problems(spec: TuneSpec) -> list[str]:
    """Every problem of the spec's own fields."""
    problems = []
    if not spec.runs:
        problems.append("runs: at least one task is needed, e.g. [{scenario: heavy-payload, variant: compensated}]")
    for i, run in enumerate(spec.runs):
        if not run.scenario:
            problems.append(f"runs[{i}].scenario: missing: a bundled scenario name or a .yaml file")
    labels = spec.labels()
    for label in sorted({x for x in labels if labels.count(x) > 1}):
        problems.append(f"runs: the label {label!r} is used twice: give each run its own `label`")
    for i, label in enumerate(labels):
        if "@" in label:
            problems.append(f"runs[{i}].label: {label!r}: '@' is reserved (the candidate's runs are LABEL@cN)")
    if spec.gains.kind not in KINDS:
        problems.append(f"gains.kind: {spec.gains.kind!r} is not one of {list(KINDS)}")
    else:
        problems += _variable_problems(spec.gains.kind, spec.gains.parameters, "gains.parameters")
    if spec.objective.kind not in OBJECTIVES:
        problems.append(f"objective.kind: {spec.objective.kind!r} is not one of {list(OBJECTIVES)}")
    if not (_finite(spec.objective.margin) and 0.0 <= spec.objective.margin < 1.0):
        problems.append(f"objective.margin: {spec.objective.margin} must be in [0, 1) (a fraction below each target)")
    c = spec.constraints
    for name in ("phase_deg", "gain_margin"):
        value = getattr(c.margin_floor, name)
        if value is not None and not (_finite(value) and value >= 0):
            problems.append(f"constraints.margin_floor.{name}: {value} must be a number >= 0, or null (the base "
                            "gains' margin per joint)")
    if not (_finite(c.actuator_peak_max) and c.actuator_peak_max > 0):
        problems.append(f"constraints.actuator_peak_max: {c.actuator_peak_max} must be > 0 (1: the limits)")
    if not (_finite(c.loop_gain_below) and c.loop_gain_below > 0):
        problems.append(f"constraints.loop_gain_below: {c.loop_gain_below} must be > 0 (1: the loop's growth bound)")
    if not spec.draws.parameters:
        problems.append("draws.parameters: at least one model error, sensor noise or sea-state parameter is needed")
    names = []
    for i, parameter in enumerate(spec.draws.parameters):
        where = f"draws.parameters[{i}]"
        problems += parameter_problems(parameter, where, spec.draws.search.kind, False)
        for label in parameter.runs:
            if label not in labels:
                problems.append(f"{where}.runs: {label!r} is not a run label; they are {labels}")
        names.append(parameter.name or parameter.path)
    for n in sorted({n for n in names if names.count(n) > 1}):
        problems.append(f"draws.parameters: the name {n!r} is used twice: give each parameter its own `name`")
    for key in ("search", "held_out"):
        draws = getattr(spec.draws, key)
        if draws.kind not in DRAW_KINDS:
            problems.append(f"draws.{key}.kind: {draws.kind!r} is not one of {list(DRAW_KINDS)}")
        if draws.samples < 1:
            problems.append(f"draws.{key}.samples: {draws.samples} must be >= 1")
        if draws.seed < 0:
            problems.append(f"draws.{key}.seed: {draws.seed} must be >= 0")
    if (spec.draws.search.kind, spec.draws.search.seed) == (spec.draws.held_out.kind, spec.draws.held_out.seed):
        problems.append(f"draws.held_out.seed: {spec.draws.held_out.seed} is the search draws' seed: the held-out "
                        "draws would repeat the search's; give them another seed")
    s = spec.search
    if s.samples < 1:
        problems.append(f"search.samples: {s.samples} must be >= 1 (Latin-hypercube candidates besides the start)")
    if s.refine < 0:
        problems.append(f"search.refine: {s.refine} must be >= 0")
    if s.samples + s.refine > MAX_CANDIDATES:
        problems.append(f"search: {s.samples} samples + {s.refine} refine is more than {MAX_CANDIDATES} candidates")
    if s.seed < 0:
        problems.append(f"search.seed: {s.seed} must be >= 0")
    if spec.recycle_after < 0:
        problems.append(f"recycle_after: {spec.recycle_after} must be >= 0")
    return problems


def bundled_tunings() -> dict[str, Path]:
    return {path.stem: path for path in sorted(TUNING_DIR.glob("*.yaml"))}


def parse_tune_spec(text, source: str = "tuning spec") -> TuneSpec:
    """A spec from YAML text; TuneSpecError lists every problem with its field and line."""
    check = check_document(text, TuneSpec, source)
    problems = list(check.problems)
    if check.data is None or problems:
        raise TuneSpecError(source, problems or [f"{source}: not a YAML mapping"])
    spec = build(TuneSpec, check.data)
    problems = [check.locate(p) for p in tune_spec_problems(spec)]
    if problems:
        raise TuneSpecError(source, problems)
    spec.locate = check.locate  # the later checks (the runs' scenarios) name their line too
    return spec


def load_tune_spec(name_or_path: str) -> tuple[TuneSpec, Path, bytes]:
    """(spec, its file, its bytes) of a bundled name or a file; TuneSpecError on any problem."""
    path = Path(name_or_path)
    if not path.is_file():
        bundled = bundled_tunings()
        if path.suffix in (".yaml", ".yml") or name_or_path not in bundled:
            raise UserInputError(f"tuning spec {name_or_path!r}: not a file and not a bundled spec; bundled are "
                                 f"{sorted(bundled)}")
        path = bundled[name_or_path]
    data = path.read_bytes()
    spec = parse_tune_spec(data, path.name)
    spec.name = spec.name or path.stem
    return spec, path, data
