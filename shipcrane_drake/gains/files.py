"""Gain files: YAML files of the joint PID gains, read, resolved and written.

A gain file holds the Eq. 2.11 gains and Eq. 2.12 limits of joints 1-6
(units as Tables B.1-B.3) and what they were designed for; ``shipcrane gains
design`` writes one (:func:`write_gain_file`), a scenario names it with
``gains: file`` and ``gain_file: NAME`` (a path, or a file bundled in
shipcrane_drake/data/gains/), and :func:`load_gain_file` reads it into a
``JointGains``. The layout::

    name: medium-700kg
    source: shipcrane gains design
    payload: 'medium'
    payload_mass_kg: 700
    pose: 'A'
    q: [...]                       # rad (m for joint 3)
    kp: [...]                      # 6 values each (PidGainValues)
    ki: [...]
    kd1: [...]
    kd2: [...]
    integral_limits: [...]         # optional; empty: Table B.3
    design: {zeta: ..., ...}       # informative (GainFileDesign)
"""

import dataclasses
import json
import math
from dataclasses import field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Union

from pydrake.common.yaml import yaml_load_typed

from shipcrane_drake.gains.design import GainDesign
from shipcrane_drake.gains.joint_gains import JointGains
from shipcrane_drake.model.parameters import DATA_DIR, NUM_JOINTS, PidGainValues

__all__ = [
    "GAIN_FILE_DIR",
    "GainFile",
    "GainFileDesign",
    "GainFileTuning",
    "bundled_gain_files",
    "gain_file_text",
    "load_gain_file",
    "read_gain_file",
    "resolve_gain_file",
    "tuned_gain_file_text",
    "write_gain_file",
]

GAIN_FILE_DIR = DATA_DIR / "gains"


@dataclasses.dataclass
class GainFileDesign:
    """What a designed gain file was designed for (informative)."""

    zeta: float = 0.0
    resonance_hz: List[float] = field(default_factory=list)
    bandwidth_rad_s: List[float] = field(default_factory=list)
    pole_ratio: float = 0.0
    kd1_time_s: float = 0.0
    derivative_filter: bool = False
    inertia: List[float] = field(default_factory=list)


@dataclasses.dataclass
class GainFileTuning:
    """Where a tuned gain file comes from (``shipcrane gains tune``; informative): the spec, the draws, what held.

    ``p_search``/``p_held_out``: P(every target holds) on the search draws
    and on the held-out draws the search never saw, with 95 % Wilson
    intervals; the margins are per joint, the loop as simulated at pose A,
    beside the floor the search kept them above.
    """

    spec: str = ""
    spec_sha256: str = ""
    parametrisation: str = ""
    values: Dict[str, float] = field(default_factory=dict)
    objective: str = ""
    search_draws: str = ""
    held_out_draws: str = ""
    p_search: float = 0.0
    p_search_interval: List[float] = field(default_factory=list)
    p_held_out: float = 0.0
    p_held_out_interval: List[float] = field(default_factory=list)
    phase_margin_deg: List[float] = field(default_factory=list)
    gain_margin: List[float] = field(default_factory=list)
    floor_phase_margin_deg: List[float] = field(default_factory=list)
    floor_gain_margin: List[float] = field(default_factory=list)


@dataclasses.dataclass
class GainFile(PidGainValues):
    """A gain file (YAML): Eq. 2.11 gains and Eq. 2.12 limits for joints 1-6.

    ``kp``, ``ki``, ``kd1``, ``kd2``: lists of 6 (``PidGainValues``, whose
    checks :meth:`validate` extends). Units as Tables B.1-B.3: N m/rad,
    N m/(rad s), N m s/rad, limits N m; for the prismatic joint 3 per metre
    (N/m, N/(m s), N s/m) and N. ``integral_limits`` empty: Table B.3's.
    """

    name: str = ""
    source: str = ""
    payload: str = ""
    payload_mass_kg: float = 0.0
    pose: str = ""
    q: List[float] = field(default_factory=list)
    integral_limits: List[float] = field(default_factory=list)
    design: Optional[GainFileDesign] = None
    tuning: Optional[GainFileTuning] = None

    def validate(self, where: str = "gain_file") -> list[str]:
        """Problems naming ``where.field``: the gains' checks, and 6 limits >= 0 if given."""
        out = super().validate(where)
        if self.integral_limits:
            values = self.integral_limits
            if len(values) != NUM_JOINTS:
                out.append(f"{where}.integral_limits: {len(values)} values given, {NUM_JOINTS} needed (joints 1-6)")
            elif not all(v >= 0 and not math.isnan(v) for v in values):
                out.append(f"{where}.integral_limits: {values} must be >= 0 (inf: no limit)")
        return out

    def joint_gains(self, arm) -> JointGains:
        """The file's gains and limits (``arm``'s, Table B.3, if none), source: its name."""
        return JointGains.from_values(self, arm, self.integral_limits, source=self.name or self.source)


def resolve_gain_file(path: Union[str, Path]) -> Path:
    """``path`` as given (relative to the working directory), or a bundled gain file's name."""
    candidate = Path(path)
    if candidate.is_file():
        return candidate
    bundled = GAIN_FILE_DIR / candidate.name
    if candidate.parent == Path(".") and bundled.is_file():
        return bundled
    raise ValueError(f"gain_file: {str(path)!r} not found (a path, or one of {sorted(bundled_gain_files())})")


def bundled_gain_files() -> list[str]:
    """The names of the gain files in shipcrane_drake/data/gains/."""
    return [p.name for p in sorted(GAIN_FILE_DIR.glob("*.yaml"))]


def read_gain_file(path: Union[str, Path]) -> GainFile:
    """Reads and checks a gain file; ValueError naming the file and the fields."""
    resolved = resolve_gain_file(path)
    try:
        data = yaml_load_typed(schema=GainFile, filename=str(resolved))
    except Exception as error:  # yaml_load_typed raises RuntimeError with the YAML's own message
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ValueError(f"gain_file: {resolved}: {message}") from None
    problems = data.validate()
    if problems:
        raise ValueError(f"gain_file: {resolved}: " + "; ".join(problems))
    return data


def load_gain_file(arm, path: Union[str, Path]) -> JointGains:
    """The gains of a gain file (:func:`read_gain_file`) for ``arm``, source: its name."""
    return read_gain_file(path).joint_gains(arm)


def _yaml_list(values: Sequence[float], digits: int = 6) -> str:
    return "[" + ", ".join(f"{float(v):.{digits}g}" for v in values) + "]"


def gain_file_text(design: GainDesign, name: str) -> str:
    """The YAML text of a gain file holding ``design``, named ``name``."""
    g = design.gains
    lines = [
        "# Joint PID gains of Eq. 2.11 (Kp, KI, KD1, KD2) and Eq. 2.12 limits, joints 1-6;",
        "# units as Tables B.1-B.3 (N m/rad ...; per metre for joint 3).",
        "# Written by `shipcrane gains design` (shipcrane_drake/gains/design.py): pole placement on",
        "# J s^2 (Eq. 2.13) at the pose's J = diag M(q); see docs/model.md \"Gain design\".",
        f"name: {name}",
        "source: shipcrane gains design",
        f"payload: {design.payload!r}",
        f"payload_mass_kg: {design.payload_mass_kg:.6g}",
        f"pose: {design.pose!r}",
        f"q: {_yaml_list(design.q, 10)}",
        f"kp: {_yaml_list(g.kp)}",
        f"ki: {_yaml_list(g.ki)}",
        f"kd1: {_yaml_list(g.kd1)}",
        f"kd2: {_yaml_list(g.kd2)}",
        f"integral_limits: {_yaml_list(g.integral_limits)}",
        "design:",
        f"  zeta: {design.zeta:g}",
        f"  resonance_hz: {_yaml_list(design.resonance_hz, 4)}",
        f"  bandwidth_rad_s: {_yaml_list(design.bandwidth_rad_s, 4)}",
        f"  pole_ratio: {design.pole_ratio:g}",
        f"  kd1_time_s: {design.kd1_time_s:g}",
        f"  derivative_filter: {str(design.derivative_filter).lower()}",
        f"  inertia: {_yaml_list(design.inertia)}",
    ]
    return "\n".join(lines) + "\n"


def _yaml_number(value: float) -> str:
    value = float(value)
    if math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    return ".nan" if math.isnan(value) else repr(value)


def _yaml_numbers(values: Sequence[float]) -> str:
    return "[" + ", ".join(_yaml_number(v) for v in values) + "]"


def tuned_gain_file_text(gains: JointGains, name: str, payload: str, payload_mass_kg: float, pose: str, q,
                         tuning: dict) -> str:
    """The YAML text of a gain file holding tuned ``gains`` (full precision) and their ``tuning`` provenance
    (the fields of :class:`GainFileTuning`)."""
    lines = [
        "# Joint PID gains of Eq. 2.11 (Kp, KI, KD1, KD2) and Eq. 2.12 limits, joints 1-6;",
        "# units as Tables B.1-B.3 (N m/rad ...; per metre for joint 3).",
        "# Written by `shipcrane gains tune` (shipcrane_drake/tuning/): NOT the thesis's gains and no default;",
        "# a scenario runs them with `gains: file` and `gain_file:`. `tuning:` says what they were tuned on.",
        f"name: {name}",
        "source: shipcrane gains tune",
        f"payload: {payload!r}",
        f"payload_mass_kg: {payload_mass_kg:.6g}",
        f"pose: {pose!r}",
        f"q: {_yaml_list(q, 10)}",
        f"kp: {_yaml_numbers(gains.kp)}",
        f"ki: {_yaml_numbers(gains.ki)}",
        f"kd1: {_yaml_numbers(gains.kd1)}",
        f"kd2: {_yaml_numbers(gains.kd2)}",
        f"integral_limits: {_yaml_numbers(gains.integral_limits)}",
        "tuning:",
    ]
    defaults = GainFileTuning()
    for key in (f.name for f in dataclasses.fields(GainFileTuning)):
        value = tuning.get(key, getattr(defaults, key))
        if key == "values":
            text = "{" + ", ".join(f"{k}: {_yaml_number(v)}" for k, v in (value or {}).items()) + "}"
        elif isinstance(value, (list, tuple)):
            text = _yaml_numbers(value)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            text = _yaml_number(value)
        else:
            text = json.dumps(str(value or ""))
        lines.append(f"  {key}: {text}")
    return "\n".join(lines) + "\n"


def write_gain_file(design: GainDesign, path: Union[str, Path], name: str = "") -> Path:
    """Writes :func:`gain_file_text` to ``path`` (name: ``name`` or the file's stem)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(gain_file_text(design, name or path.stem))
    return path
