"""The design rule of the joint PID gains for any payload (Sec. 2.4.3-2.4.4).

The thesis tuned each joint "empirically" on the model of Eq. 2.13,
q/tau = 1/(J s^2), targeting a damping ratio of ~0.7 and a closed-loop
bandwidth about a decade below the lowest structural resonance. It printed
only the results (Tables B.1, B.2). This module makes the procedure explicit,
by pole placement on the same model. Per joint, with J = M_ii at the pose:

* the closed loop q_measured/q_desired of Eq. 2.11 with F(s) = s has the
  characteristic polynomial J s^3 + KD2 s^2 + Kp s + KI. It is placed at
  J (s^2 + 2 zeta wn s + wn^2)(s + r wn): a dominant pair of damping
  ``zeta`` and a real pole ``pole_ratio`` r times further out::

      KD2 = J wn (r + 2 zeta),  Kp = J wn^2 (1 + 2 zeta r),  KI = J r wn^3

* KD1 = T_D1 Kp (``kd1_time_s``, capped at KD2): KD1 only shapes the
  response to the command (a zero of the closed loop), not its poles;
* wn is solved for so that the closed loop's -3 dB bandwidth (Sec. 2.4.4)
  equals ``bandwidth = 2 pi f_resonance / 10``;
* the integral limits of Eq. 2.12 are Table B.3's: the thesis uses one set
  "for all payloads", with both gain tables.

The defaults are what Tables B.1 and B.2 themselves show (measured by
``loop_analysis`` at pose A, docs/model.md "Gain design"): zeta 0.69-0.71 in
every joint of both tables; T_D1 = KD1/Kp = 0.19-0.22 s in both (default
0.2 s); the third pole r = 7.5-12.5 times the dominant pair's frequency in
Table B.1 (1, 3, 5, 6 at 9.8-10.1; default 10, "a decade").
``derivative_filter=True`` places the poles of the loop with the Eq. 2.10
filter instead (4th order: the fourth pole is what the filter's 100 rad/s
leaves, a - 2 zeta wn - r wn, which must be > 0).

Without a given resonance, the lowest mode for a payload of mass m comes
from f(m) = f0 / sqrt(1 + m / m0) (one spring carrying an arm-equivalent
mass m0 and the payload), fitted to the two resonances the Appendix B
bandwidths imply (10 x their mean -3 dB bandwidth at pose A): our model,
since the designer's resonance data are not in the thesis.

The result is a :class:`GainDesign` holding a ``JointGains`` (Eq. 2.11 gains
in N m/rad, N m/(rad s), N m s/rad, per metre for joint 3; Table B.3's
limits). The gain schedule built on this rule is ``gains/schedule.py``;
writing a design as a gain file is ``gains/files.py``.
"""


import dataclasses
import functools
import math
from typing import Optional

import numpy as np

from shipcrane_drake.gains.joint_gains import JointGains, table_gains, table_integral_limits
from shipcrane_drake.gains.loop_analysis import dominant_pair, joint_loop_transfer_functions, python_control
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.model.parameters import NUM_JOINTS, PayloadSpec

__all__ = [
    "DEFAULT_ZETA",
    "DEFAULT_POLE_RATIO",
    "DEFAULT_KD1_TIME_S",
    "DESIGN_POSE",
    "DesignParameters",
    "GainDesign",
    "gains_from_poles",
    "implied_design",
    "closed_loop_bandwidth",
    "design_joint",
    "design_payload",
    "payload_mass_kg",
    "tuned_tables",
    "resonance_model",
    "default_resonance_hz",
    "design_gains",
]

DEFAULT_ZETA = 0.7
DEFAULT_POLE_RATIO = 10.0
DEFAULT_KD1_TIME_S = 0.2
DESIGN_POSE = "A"  # the thesis's tuning pose (Sec. 2.4.3, 4.3.1)


# --------------------------------------------------------------------------
# One joint
# --------------------------------------------------------------------------
@dataclasses.dataclass
class DesignParameters:
    """The closed-loop shape of one joint: dominant pair, third pole, KD1 time."""

    zeta: float
    natural_frequency_rad_s: float
    pole_ratio: float
    kd1_time_s: float


def gains_from_poles(inertia: float, zeta: float, wn: float, pole_ratio: float, kd1_time_s: float,
                     filter_pole_rad_s: Optional[float] = None) -> tuple:
    """(Kp, KI, KD1, KD2) placing the closed-loop poles (see the module docstring)."""
    J, r = float(inertia), float(pole_ratio)
    if filter_pole_rad_s is None:
        kd2 = J * wn * (r + 2 * zeta)
        kp = J * wn**2 * (1 + 2 * zeta * r)
        ki = J * r * wn**3
    else:
        # J s^4 + J a s^3 + (Kp + KD2 a) s^2 + (Kp a + KI) s + KI a
        #   = J (s^2 + 2 zeta wn s + wn^2)(s^2 + b s + c), b = a - 2 zeta wn, c = p3 p4
        a = float(filter_pole_rad_s)
        p3 = r * wn
        p4 = a - 2 * zeta * wn - p3
        if p4 <= 0:
            raise ValueError(
                f"bandwidth: wn = {wn:.2f} rad/s with pole_ratio {r} leaves no room under the "
                f"{a:g} rad/s derivative filter (need (pole_ratio + 2 zeta) wn < {a:g})")
        b, c = a - 2 * zeta * wn, p3 * p4
        ki = J * wn**2 * c / a
        kp = (J * (2 * zeta * wn * c + wn**2 * b) - ki) / a
        kd2 = (J * (c + 2 * zeta * wn * b + wn**2) - kp) / a
    kd1 = min(kd1_time_s * kp, kd2)
    return kp, ki, kd1, kd2


def implied_design(inertia: float, gains: tuple) -> DesignParameters:
    """The parameters that give ``gains`` = (Kp, KI, KD1, KD2) on J (F = s).

    Inverse of :func:`gains_from_poles` (for a complex dominant pair).
    """
    kp, ki, kd1, kd2 = gains
    poles = np.roots([inertia, kd2, kp, ki])
    zeta, wn = dominant_pair(poles)
    real = poles[np.abs(poles.imag) <= 1e-9 * np.abs(poles)]
    if real.size != 1 or zeta >= 1.0:
        raise ValueError("gains: the closed loop has no complex dominant pair; no pole-placement reading")
    return DesignParameters(zeta, wn, float(-real[0].real) / wn, kd1 / kp)


def closed_loop_bandwidth(inertia, gains, filter_pole_rad_s=None) -> float:
    _, closed = joint_loop_transfer_functions(inertia, *gains, filter_pole_rad_s)
    return float(python_control().bandwidth(closed))


def design_joint(inertia: float, bandwidth_rad_s: float, zeta: float = DEFAULT_ZETA,
                 pole_ratio: float = DEFAULT_POLE_RATIO, kd1_time_s: float = DEFAULT_KD1_TIME_S,
                 filter_pole_rad_s: Optional[float] = None) -> tuple:
    """(Kp, KI, KD1, KD2) with damping ``zeta`` and -3 dB bandwidth ``bandwidth_rad_s``."""
    from scipy.optimize import brentq  # ~0.6 s to import; not needed by the schedule

    def excess(wn):
        gains = gains_from_poles(inertia, zeta, wn, pole_ratio, kd1_time_s, filter_pole_rad_s)
        return closed_loop_bandwidth(inertia, gains, filter_pole_rad_s) - bandwidth_rad_s

    low, high = bandwidth_rad_s / 50.0, bandwidth_rad_s * 2.0
    if filter_pole_rad_s is not None:
        high = min(high, 0.999 * filter_pole_rad_s / (pole_ratio + 2 * zeta))
    try:
        f_low, f_high = excess(low), excess(high)
    except ValueError as error:
        raise ValueError(f"bandwidth: {bandwidth_rad_s:.3g} rad/s: {error}") from None
    if not f_low < 0 < f_high:
        raise ValueError(
            f"bandwidth: {bandwidth_rad_s:.3g} rad/s cannot be reached with zeta {zeta}, pole_ratio "
            f"{pole_ratio}, kd1_time_s {kd1_time_s}"
            + (" under the derivative filter" if filter_pole_rad_s is not None else ""))
    wn = brentq(excess, low, high, xtol=1e-10, rtol=1e-10)
    return gains_from_poles(inertia, zeta, wn, pole_ratio, kd1_time_s, filter_pole_rad_s)


# --------------------------------------------------------------------------
# Payloads, tables and the resonance model
# --------------------------------------------------------------------------
def design_payload(arm, payload) -> Optional[PayloadSpec]:
    """A payload spec of ``arm`` from a payload name (Table A.3), "none", a mass (kg), a spec or mapping.

    A bare mass is the Table A.3 payload nearest in mass, scaled to that mass
    (same COM, inertia proportional to mass: the same shape, denser).
    """
    if payload is None:
        return None
    if isinstance(payload, bool):
        raise ValueError(f"payload: expected a name, a mass in kg or a specification, got {payload!r}")
    params = arm
    if isinstance(payload, (int, float, np.floating, np.integer)):
        mass = float(payload)
        if not math.isfinite(mass) or mass < 0:
            raise ValueError(f"payload: mass must be finite and >= 0 kg, got {payload!r}")
        if mass == 0:
            return None
        nearest = min((params.payload(n) for n in params.payload_names()), key=lambda p: abs(p.mass_kg - mass))
        scale = mass / nearest.mass_kg
        inertia = dataclasses.replace(
            nearest.inertia_kgm2, **{k: v * scale for k, v in dataclasses.asdict(nearest.inertia_kgm2).items()})
        spec = dataclasses.replace(nearest, name=f"{nearest.name}_scaled_{mass:.0f}kg", mass_kg=mass,
                                   inertia_kgm2=inertia, tool="")
        return resolve_payload(params, spec)
    return resolve_payload(params, payload)


def payload_mass_kg(spec: Optional[PayloadSpec]) -> float:
    """The mass of a :func:`design_payload` result, kg (0 for no payload)."""
    return 0.0 if spec is None else float(spec.mass_kg)


@functools.lru_cache(maxsize=None)
def tuned_tables(arm) -> tuple:
    """((mass kg, gain-set name, J at pose A), ...) of ``arm``'s gain tables (B.2 and B.1), lightest first.

    J = diag M(q) of the arm with the payload the set was tuned for (Eq. 2.15),
    kg m^2 (kg for joint 3).
    """
    params = arm
    q = params.pose(DESIGN_POSE)
    points = []
    for gain_set in arm.controller.gain_sets:
        spec = params.payload(gain_set.payload)
        inertia = ControllerModel(params, spec).effective_inertia(q)
        points.append((float(spec.mass_kg), gain_set.name, inertia))
    return tuple(sorted(points, key=lambda p: p[0]))


@functools.lru_cache(maxsize=None)
def _implied_bandwidths(arm) -> tuple:
    """((mass, mean -3 dB bandwidth of the table at pose A, rad/s), ...) of ``arm``'s gain tables."""
    out = []
    for mass, name, inertia in tuned_tables(arm):
        gains = table_gains(arm, name)
        bw = [closed_loop_bandwidth(inertia[i], gains.joint(i)) for i in range(NUM_JOINTS)]
        out.append((mass, float(np.mean(bw))))
    return tuple(out)


def resonance_model(arm) -> tuple[float, float]:
    """(f0 Hz, m0 kg) of f(m) = f0 / sqrt(1 + m/m0), fitted to ``arm``'s gain tables' bandwidths (Appendix B)."""
    (m_l, bw_l), (m_h, bw_h) = _implied_bandwidths(arm)[0], _implied_bandwidths(arm)[-1]
    f_l, f_h = 10 * bw_l / (2 * math.pi), 10 * bw_h / (2 * math.pi)
    rho = (f_l / f_h) ** 2
    m0 = (m_h - rho * m_l) / (rho - 1)
    return f_l * math.sqrt(1 + m_l / m0), m0


def default_resonance_hz(arm, mass_kg: float) -> float:
    f0, m0 = resonance_model(arm)
    return f0 / math.sqrt(1 + mass_kg / m0)


# --------------------------------------------------------------------------
# A whole arm
# --------------------------------------------------------------------------
@dataclasses.dataclass
class GainDesign:
    """Designed gains and what they were designed for."""

    gains: JointGains  # Table B.3 limits
    payload: str
    payload_mass_kg: float
    pose: str
    q: np.ndarray
    inertia: np.ndarray
    zeta: float
    resonance_hz: np.ndarray
    bandwidth_rad_s: np.ndarray
    pole_ratio: float
    kd1_time_s: float
    derivative_filter: bool


def _per_joint(name: str, value, *, positive=True) -> np.ndarray:
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.ndim != 1 or array.size not in (1, NUM_JOINTS):
        raise ValueError(f"{name}: give one value or {NUM_JOINTS} (joints 1-6), got {array.size}")
    if not np.all(np.isfinite(array)) or (positive and np.any(array <= 0)):
        raise ValueError(f"{name}: values must be finite and > 0, got {array.tolist()}")
    return np.broadcast_to(array, (NUM_JOINTS,)).copy()


def design_gains(arm, payload="heavy", q=None, *, pose: str = DESIGN_POSE, zeta: float = DEFAULT_ZETA,
                 resonance_hz=None, bandwidth_rad_s=None, pole_ratio: float = DEFAULT_POLE_RATIO,
                 kd1_time_s: float = DEFAULT_KD1_TIME_S, derivative_filter: bool = False) -> GainDesign:
    """Gains of the thesis's structure for ``arm`` with ``payload`` at ``q`` (default: ``pose``).

    ``resonance_hz``: the lowest structural resonance, one value or one per
    joint (default: :func:`resonance_model` at the payload's mass); the
    bandwidth target is a decade below it unless ``bandwidth_rad_s`` is given.
    Raises ValueError naming the bad argument.
    """
    if isinstance(zeta, bool) or not (isinstance(zeta, (int, float)) and 0 < zeta < 1):
        raise ValueError(f"zeta: must be in (0, 1), got {zeta!r}")
    for name, value in (("pole_ratio", pole_ratio), ("kd1_time_s", kd1_time_s)):
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    spec = design_payload(arm, payload)
    mass = payload_mass_kg(spec)
    params = arm
    pose_label = pose if q is None else ""
    q = params.pose(pose) if q is None else np.asarray(q, dtype=float)
    inertia = ControllerModel(params, spec if spec is not None else "none").effective_inertia(q)
    if bandwidth_rad_s is not None:
        bandwidth = _per_joint("bandwidth_rad_s", bandwidth_rad_s)
        resonance = 10 * bandwidth / (2 * math.pi)
    else:
        resonance = _per_joint("resonance_hz", default_resonance_hz(arm, mass) if resonance_hz is None else resonance_hz)
        bandwidth = 2 * math.pi * resonance / 10
    a = arm.controller.derivative_filter_rad_s if derivative_filter else None
    rows = []
    for i in range(NUM_JOINTS):
        try:
            rows.append(design_joint(inertia[i], bandwidth[i], zeta, pole_ratio, kd1_time_s, a))
        except ValueError as error:
            field_name = "bandwidth_rad_s" if bandwidth_rad_s is not None else "resonance_hz"
            raise ValueError(f"{field_name}: joint {i + 1}: {str(error).split(': ', 1)[-1]}") from None
    kp, ki, kd1, kd2 = (np.array(column) for column in zip(*rows))
    label = "none" if spec is None else spec.name
    gains = JointGains(kp, ki, kd1, kd2, integral_limits=table_integral_limits(arm),
                       source=f"designed for {label} (zeta {zeta}, bandwidth {np.round(bandwidth, 2).tolist()} rad/s)")
    return GainDesign(gains, label, mass, pose_label, q, inertia, float(zeta),
                      resonance, bandwidth, float(pole_ratio), float(kd1_time_s), bool(derivative_filter))
