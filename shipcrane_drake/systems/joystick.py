"""JoystickRateSource: the operator's rate commands, segment by segment.

Sec. 2.3.1 (resolved-rate control: the operator commands a velocity) and
Sec. 4.2 (the studies feed the time-derivative of a desired path, assumption 3:
smooth commands).
"""

import dataclasses
from dataclasses import field
from typing import List

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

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

    The velocity profile is a raised cosine, v(t) = D (1 - cos(2 pi t / T)) / T:
    zero velocity and acceleration at both ends, peak 2 D / T at mid-motion.
    """

    name: str = ""
    mode: str = "cartesian"
    duration_s: float = 1.0
    settle_s: float = 0.0
    translation_m: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation_rad: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    joint_delta: List[float] = field(default_factory=lambda: [0.0] * 6)

    def validate(self, where: str = "segment") -> list[str]:
        """Problems with this segment, each naming the field (empty if none)."""
        problems = []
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


def peak_speed(distance: float, duration_s: float) -> float:
    """Peak speed of the raised-cosine profile over a move of ``distance``."""
    return 2.0 * distance / duration_s


class JoystickRateSource(LeafSystem):
    """The operator's joystick: velocity commands over time (Sec. 2.3.1, 4.2).

    A pure function of time (no inputs, no state): segment k starts when
    segment k-1's motion and settling time end.

    Output ports:
        cartesian_velocity (6): commanded end-effector spatial velocity in base
            coordinates, [angular rad/s; translational m/s] (Drake's order).
        joint_velocity (6): commanded joint velocities, rad/s (m/s, joint 3).
        mode (1): 0 = Cartesian (resolved-rate), 1 = direct joint control.
        segment_index (1): index of the current segment (-1 after the last).
    """

    def __init__(self, segments: list[CommandSegment]):
        super().__init__()
        problems = []
        for i, segment in enumerate(segments):
            problems += segment.validate(f"commands[{i}]")
        if problems:
            raise ValueError("JoystickRateSource: " + "; ".join(problems))
        self.segments = list(segments)
        self._starts = np.concatenate([[0.0], np.cumsum([s.total_s for s in segments])])
        self._mode = np.array([MODES[s.mode] for s in segments] + [MODE_CARTESIAN])
        self._cartesian = np.array(
            [np.concatenate([s.rotation_rad, s.translation_m]) if s.mode == "cartesian" else np.zeros(6) for s in segments]
            + [np.zeros(6)]
        )
        self._joint = np.array(
            [np.asarray(s.joint_delta, float) if s.mode == "joint" else np.zeros(6) for s in segments]
            + [np.zeros(6)]
        )
        self._durations = np.array([s.duration_s for s in segments] + [1.0])
        self.DeclareVectorOutputPort("cartesian_velocity", 6, self._calc_cartesian)
        self.DeclareVectorOutputPort("joint_velocity", 6, self._calc_joint)
        self.DeclareVectorOutputPort("mode", 1, self._calc_mode)
        self.DeclareVectorOutputPort("segment_index", 1, self._calc_index)

    @property
    def end_time_s(self) -> float:
        return float(self._starts[-1])

    def segment_start_times(self) -> np.ndarray:
        return self._starts[:-1].copy()

    def _locate(self, t: float):
        """(segment index, profile scale 1/s) at time t."""
        k = int(np.searchsorted(self._starts, t, side="right")) - 1
        if k >= len(self.segments) or k < 0:
            return len(self.segments), 0.0
        tau = t - self._starts[k]
        T = self._durations[k]
        if tau >= T:
            return k, 0.0
        return k, (1.0 - np.cos(2.0 * np.pi * tau / T)) / T

    def velocity_at(self, t: float):
        """(cartesian_velocity, joint_velocity, mode) at time t (numpy)."""
        k, scale = self._locate(t)
        return self._cartesian[k] * scale, self._joint[k] * scale, self._mode[k]

    def _calc_cartesian(self, context, output: BasicVector):
        k, scale = self._locate(context.get_time())
        output.SetFromVector(self._cartesian[k] * scale)

    def _calc_joint(self, context, output: BasicVector):
        k, scale = self._locate(context.get_time())
        output.SetFromVector(self._joint[k] * scale)

    def _calc_mode(self, context, output: BasicVector):
        k, _ = self._locate(context.get_time())
        output.SetAtIndex(0, self._mode[k])

    def _calc_index(self, context, output: BasicVector):
        k, _ = self._locate(context.get_time())
        output.SetAtIndex(0, -1.0 if k >= len(self.segments) else float(k))
