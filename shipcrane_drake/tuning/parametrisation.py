"""What ``shipcrane gains tune`` searches: three parametrisations of the Eq. 2.11 gains, and the margins they keep.

Each maps the searched values onto a run's **base gains** (the table its
scenario selects: Table B.1 for the heavy payload, B.2 for the light one, or
a gain file), so one set of values gives a gain table per payload: a gain
schedule across the spec's payloads.

* ``setpoint_weight``: per group of joints, the derivative set-point weight
  b of Eq. 2.11, KD1 = b KD2 (the thesis's tables have b = 0.13-0.64;
  ``setpoint_weight: one`` is b = 1). KD1 multiplies only q_desired, so no
  loop gain, pole or margin changes: only the response to the command.
* ``design``: the pole-placement parameters of ``shipcrane gains design``
  (``gains/design.py``): ``zeta``, ``pole_ratio``, ``kd1_time_s`` and
  ``bandwidth_scale`` (x the design's bandwidth, a decade below the payload's
  resonance). The base table is not used: the design rule makes each
  payload's table (at pose A, as ``gains design``).
* ``table``: per entry (a gain of Eq. 2.11 on a group of joints), a factor
  on the base table within bounds.

Where a parametrisation leaves something unsaid it keeps the base table's
value, and its start point is the base gains (``design``: the design rule's
defaults, which reproduce Tables B.1/B.2 to 3-27 %, docs/model.md).

:func:`loop_margins` measures what the analytic constraint reads: per
joint, the phase margin and the upper gain margin of the loop as simulated
(Eq. 2.10's filter, and the Table B.4 torque loop on joints 1-3;
``gains.loop_analysis``) at the design pose.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from shipcrane_drake.gains.design import (
    DEFAULT_KD1_TIME_S,
    DEFAULT_POLE_RATIO,
    DEFAULT_ZETA,
    DESIGN_POSE,
    default_resonance_hz,
    design_gains,
    design_payload,
    payload_mass_kg,
)
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS, JointGains
from shipcrane_drake.gains.loop_analysis import analyse_gains
from shipcrane_drake.tuning.search import TuneParameter

__all__ = ["KINDS", "DESIGN_PARAMETERS", "Parametrisation", "loop_margins", "Margins"]

KINDS = ("setpoint_weight", "design", "table")
# name -> (start, allowed open interval) of the design rule's parameters (gains/design.py)
DESIGN_PARAMETERS = {
    "zeta": (DEFAULT_ZETA, (0.0, 1.0)),
    "pole_ratio": (DEFAULT_POLE_RATIO, (0.0, math.inf)),
    "kd1_time_s": (DEFAULT_KD1_TIME_S, (0.0, math.inf)),
    "bandwidth_scale": (1.0, (0.0, math.inf)),
}


@dataclasses.dataclass(frozen=True)
class Margins:
    """Per joint (index 0 is joint 1): phase margin, deg, and the factor the loop gain may grow by (inf: never)."""

    phase_deg: np.ndarray
    gain: np.ndarray

    def as_dict(self) -> dict:
        return {"phase_deg": [float(v) for v in self.phase_deg],
                "gain_margin": [float(v) if math.isfinite(v) else "inf" for v in self.gain]}


def loop_margins(arm, payload, gains: JointGains, q=None) -> Margins:
    """The margins of the loop as simulated (filter, torque loops) on ``arm`` at ``q`` (default pose A)."""
    q = arm.pose(DESIGN_POSE) if q is None else q
    analysis = analyse_gains(arm, payload, q, gains)
    return Margins(np.array([j.implemented.phase_margin_deg for j in analysis.joints]),
                   np.array([j.implemented.gain_margin_upper for j in analysis.joints]))


@dataclasses.dataclass(frozen=True)
class Parametrisation:
    """A parametrisation (module docstring): its kind and, per parameter, the joints and gain it acts on.

    ``joints[i]``: the 1-based joints parameter i sets; ``gain[i]``: the
    Eq. 2.11 gain it scales (``table`` only).
    """

    kind: str
    parameters: tuple  # TuneParameter
    joints: tuple = ()  # tuple of tuples of 1-based joints, one per parameter
    gain: tuple = ()  # one of GAIN_FIELDS per parameter (table)

    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def start(self, base: JointGains) -> dict:
        """The values that give ``base`` back (``design``: the design rule's defaults)."""
        if self.kind == "design":
            return {p.name: float(DESIGN_PARAMETERS[p.name][0]) for p in self.parameters}
        if self.kind == "table":
            return {p.name: 1.0 for p in self.parameters}
        out = {}
        for p, joints in zip(self.parameters, self.joints):
            index = [j - 1 for j in joints]
            weight = float(np.mean(np.asarray(base.kd1)[index] / np.asarray(base.kd2)[index]))
            out[p.name] = float(np.clip(weight, p.low, p.high))
        return out

    def gains(self, values: dict, base: JointGains, payload, arm) -> JointGains:
        """The gains these values give on ``base`` (``payload``, ``arm``: the run's, for ``design``)."""
        if self.kind == "design":
            settings = {name: start for name, (start, _) in DESIGN_PARAMETERS.items()}
            settings.update({name: float(values[name]) for name in self.names()})
            spec = design_payload(arm, payload)
            bandwidth = settings["bandwidth_scale"] * 2 * math.pi * default_resonance_hz(arm, payload_mass_kg(spec)) / 10
            designed = design_gains(arm, payload, zeta=settings["zeta"], pole_ratio=settings["pole_ratio"],
                                    kd1_time_s=settings["kd1_time_s"], bandwidth_rad_s=bandwidth).gains
            return dataclasses.replace(designed, integral_limits=np.array(base.integral_limits),
                                       source=f"tuned design ({_text(values)})")
        arrays = {name: np.array(getattr(base, name), dtype=float) for name in GAIN_FIELDS}
        for p, joints, gain in zip(self.parameters, self.joints, self.gain or (None,) * len(self.parameters)):
            index = [j - 1 for j in joints]
            if self.kind == "setpoint_weight":
                arrays["kd1"][index] = float(values[p.name]) * arrays["kd2"][index]
            else:
                arrays[gain][index] = float(values[p.name]) * np.asarray(getattr(base, gain))[index]
        return JointGains(**arrays, integral_limits=np.array(base.integral_limits),
                          source=f"tuned {self.kind.replace('_', '-')} ({_text(values)})")


def _text(values: dict) -> str:
    return ", ".join(f"{k} {v:.4g}" for k, v in values.items())


def build_parametrisation(kind: str, entries: Sequence) -> Parametrisation:
    """From the spec's entries (``tuning.spec.TuneVariable``), already checked."""
    parameters, joints, gain = [], [], []
    for entry in entries:
        if kind == "design":
            parameters.append(TuneParameter(entry.name, float(entry.low), float(entry.high), entry.unit or "-"))
            continue
        name = entry.name or (f"{entry.gain}_{'_'.join(map(str, entry.joints))}" if kind == "table"
                              else f"weight_{'_'.join(map(str, entry.joints))}")
        parameters.append(TuneParameter(name, float(entry.low), float(entry.high), "-"))
        joints.append(tuple(int(j) for j in entry.joints))
        gain.append(entry.gain if kind == "table" else None)
    return Parametrisation(kind, tuple(parameters), tuple(joints), tuple(gain) if kind == "table" else ())

