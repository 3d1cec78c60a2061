"""The joint PID's gains and integral limits, and Tables B.1-B.3 as such.

:class:`JointGains` is the one type of the gains of Eq. 2.11 and the
limits of Eq. 2.12: the tables (:func:`table_gains`), the gain schedule
(``gains/schedule.py``), the design rule (``gains/design.py``), gain files
(``gains/files.py``) and the scenario's custom gains all produce it; the
loop analysis takes it and ``build_diagram`` builds the ``JointPidController``
from it.

YAML writes the four gains as ``model.parameters.PidGainValues`` (lists, with
their field checks); :meth:`JointGains.from_values` is the one conversion.
It lives here, not in ``model/arm.py``: the arm loader reads
the arm file's controller as the file is laid out (Tables B.1/B.2 rows without limits,
Table B.3 once for all payloads), and joining a row with Table B.3 into a
complete set is this layer's job, done once here.
"""

import dataclasses
from typing import Optional, Sequence

import numpy as np

from shipcrane_drake.model.parameters import NUM_JOINTS, PidGainValues

__all__ = ["GAIN_FIELDS", "JointGains", "table_gains", "table_integral_limits"]

GAIN_FIELDS = ("kp", "ki", "kd1", "kd2")


def _joint_array(name: str, value) -> np.ndarray:
    array = np.array(value, dtype=float)  # a copy, made read-only below
    if array.shape != (NUM_JOINTS,):
        raise ValueError(f"{name}: expected {NUM_JOINTS} values (joints 1-6), got shape {array.shape}")
    array.setflags(write=False)
    return array


# eq=False: a field-by-field == of arrays has no single truth value; compare the arrays.
@dataclasses.dataclass(frozen=True, eq=False)
class JointGains:
    """Gains of Eq. 2.11 and limits of Eq. 2.12 for joints 1-6 (read-only arrays of 6).

    Per joint i, with e = q_desired - q_measured and F(s) of Eq. 2.10::

        tau_i = Kp e + KI (1/s) e + KD1 F(s) q_desired - KD2 F(s) q_measured,
        |KI integral(e)| <= S_i

    Fields (index 0 is joint 1; joint 3 is prismatic, its units per metre):
        kp: proportional gain, N m/rad (N/m for joint 3).
        ki: integral gain, N m/(rad s) (N/(m s)).
        kd1: derivative gain on q_desired, N m s/rad (N s/m).
        kd2: derivative gain on q_measured, N m s/rad (N s/m).
        integral_limits: S_i of Eq. 2.12, the limit on KI * integral(e),
            N m (N for joint 3), >= 0; +inf: no limit.
        source: where the values come from (e.g. "Table B.1 (heavy)").

    Tables B.1 (heavy payload) and B.2 (light) give kp..kd2, Table B.3 the
    limits for all payloads (:func:`table_gains`).
    """

    kp: np.ndarray
    ki: np.ndarray
    kd1: np.ndarray
    kd2: np.ndarray
    integral_limits: np.ndarray
    source: str = ""

    def __post_init__(self):
        for name in (*GAIN_FIELDS, "integral_limits"):
            object.__setattr__(self, name, _joint_array(name, getattr(self, name)))

    def joint(self, i: int) -> tuple:
        """(Kp, KI, KD1, KD2) of joint i + 1 (0-based ``i``), as floats."""
        return float(self.kp[i]), float(self.ki[i]), float(self.kd1[i]), float(self.kd2[i])

    @classmethod
    def from_values(cls, values: PidGainValues, arm, integral_limits: Optional[Sequence[float]] = None,
                    source: str = "") -> "JointGains":
        """The gains of YAML ``values`` (checked by ``values.validate``), with ``integral_limits``.

        ``integral_limits`` None or empty: ``arm``'s (Table B.3 for the thesis's arm).
        """
        limits = (table_integral_limits(arm) if integral_limits is None or len(integral_limits) == 0
                  else integral_limits)
        return cls(*(getattr(values, name) for name in GAIN_FIELDS), integral_limits=limits, source=source)


def table_integral_limits(arm) -> np.ndarray:
    """``arm``'s S_i of Eq. 2.12 for all payloads (Table B.3), N m (N for a prismatic joint)."""
    return np.asarray(arm.controller.integral_limits.values, dtype=float)


def table_gains(arm, name: str) -> JointGains:
    """One of ``arm``'s gain tables (Table B.1 "heavy" or B.2 "light") with its integral limits (Table B.3)."""
    gain_set = arm.controller.gain_set(name)
    return JointGains.from_values(gain_set, arm, source=f"{gain_set.source} ({gain_set.name})")


def with_setpoint_weight(gains: JointGains, weight: str) -> JointGains:
    """``gains`` with Eq. 2.11's derivative set-point weight ``weight`` ("thesis": as they are; "one": KD1 = KD2).

    With KD1 = KD2 the derivative term is KD2 F(s) (q_desired - q_measured): the
    (KD2 - KD1) F(s) q_desired damping against a ramp (the thesis design's lag)
    is gone, and no loop gain changes (KD1 multiplies only q_desired).
    """
    if weight == "thesis":
        return gains
    if weight != "one":
        raise ValueError(f"setpoint_weight: {weight!r} is not one of ['thesis', 'one']")
    return dataclasses.replace(gains, kd1=np.array(gains.kd2), source=f"{gains.source}, KD1 = KD2 (set-point weight 1)")

