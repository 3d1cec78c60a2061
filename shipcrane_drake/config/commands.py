"""The operator's commands: segments and their velocity profiles (Sec. 2.3.1, 4.2).

A ``CommandSegment`` is one motion of the operator (Cartesian or joint) and its
settling time; ``profile_scale`` is the shape of the joystick deflection over a
motion. Plain data and pure functions: ``systems/joystick.py`` plays them as a
Drake system, the checks replay them, the scenario generators make them.
"""

import dataclasses
import math
from dataclasses import field
from typing import List

import numpy as np

MODE_CARTESIAN = 0.0
MODE_JOINT = 1.0
MODES = {"cartesian": MODE_CARTESIAN, "joint": MODE_JOINT}


@dataclasses.dataclass
class CommandSegment:
    """One motion of the operator, followed by a settling time at rest.

    ``mode`` "cartesian": move the end-effector by ``translation_m`` (base
    coordinates) and turn it by the rotation vector ``rotation_rad`` (axis x
    angle, base coordinates) in ``duration_s``. ``mode`` "joint": move the
    joints by ``joint_delta`` (rad, m for joint 3) in ``duration_s``.

    ``profile`` "trapezoid" (default): how an operator moves a joystick —
    deflect, hold, release: constant speed with raised-cosine ramps of
    ``ramp_fraction`` of the motion time at each end; peak speed
    D / ((1 - ramp_fraction) T). ``profile`` "cosine": a raised cosine over the
    whole motion, v(t) = D (1 - cos(2 pi t / T)) / T, peak 2 D / T. Both have
    zero velocity and acceleration at both ends (Sec. 4.2, assumption 3:
    smooth commands). The thesis does not give the profile (docs/studies.md).
    """

    name: str = ""
    mode: str = "cartesian"
    duration_s: float = 1.0
    settle_s: float = 0.0
    translation_m: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation_rad: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    joint_delta: List[float] = field(default_factory=lambda: [0.0] * 6)
    profile: str = "trapezoid"
    ramp_fraction: float = 0.25

    def validate(self, where: str = "segment") -> list[str]:
        """Problems with this segment, each naming the field (empty if none)."""
        problems = []
        if self.profile not in PROFILES:
            problems.append(f"{where}.profile: {self.profile!r} is not one of {list(PROFILES)}")
        if not np.isfinite(self.ramp_fraction) or not 0.0 < self.ramp_fraction <= 0.5:
            problems.append(f"{where}.ramp_fraction: {self.ramp_fraction} must be in (0, 0.5]")
        if self.mode not in MODES:
            problems.append(f"{where}.mode: {self.mode!r} is not one of {sorted(MODES)}")
        for name in ("duration_s", "settle_s"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                problems.append(f"{where}.{name}: {value} must be a finite number >= 0 (s)")
        if np.isfinite(self.duration_s) and self.duration_s <= 0:
            problems.append(f"{where}.duration_s: {self.duration_s} must be > 0 (s)")
        for name, length in (("translation_m", 3), ("rotation_rad", 3), ("joint_delta", 6)):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (length,) or not np.all(np.isfinite(value)):
                problems.append(f"{where}.{name}: {getattr(self, name)} must be {length} finite numbers")
        return problems

    @property
    def total_s(self) -> float:
        return self.duration_s + self.settle_s


PROFILES = ("trapezoid", "cosine")


def peak_speed(distance: float, duration_s: float, profile: str = "trapezoid", ramp_fraction: float = 0.25) -> float:
    """Peak speed of a move of ``distance`` in ``duration_s`` with the given profile."""
    if profile == "cosine":
        return 2.0 * distance / duration_s
    return distance / ((1.0 - ramp_fraction) * duration_s)


def duration_for_peak_speed(distance: float, speed: float, profile: str = "trapezoid", ramp_fraction: float = 0.25) -> float:
    """The motion time that gives ``speed`` as the peak (inverse of peak_speed)."""
    return distance / speed / (1.0 - ramp_fraction) if profile == "trapezoid" else 2.0 * distance / speed


def profile_scale(tau: float, T: float, profile: str, ramp_fraction: float) -> float:
    """v(tau) / D (1/s) at time tau into a motion of length T (integrates to 1)."""
    if tau < 0.0 or tau >= T:
        return 0.0
    if profile == "cosine":
        return (1.0 - math.cos(2.0 * math.pi * tau / T)) / T
    ramp = ramp_fraction * T
    level = 1.0 / (T - ramp)
    if tau < ramp:
        return level * 0.5 * (1.0 - math.cos(math.pi * tau / ramp))
    if tau > T - ramp:
        return level * 0.5 * (1.0 - math.cos(math.pi * (T - tau) / ramp))
    return level
