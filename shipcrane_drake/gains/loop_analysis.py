"""Linear analysis of the joint loops (Sec. 2.4.3-2.4.4) and the torque loops (Sec. 3.5.2).

The thesis tuned each joint's PID on the single-joint model of Eq. 2.13,
q_i / tau_i = 1 / (J_i s^2), with J_i the diagonal of the mass matrix at a
representative pose (Eq. 2.15; here ``CalcMassMatrix`` of the arm and payload
in Drake). This module rebuilds those models and measures what Sec. 2.4.3
and 3.5.2 speak of, per joint:

* the closed-loop poles of q_measured / q_desired and the damping ratio and
  natural frequency of the dominant pair (the complex pair nearest the
  origin; an all-real set of poles reports zeta = 1 and its slowest pole);
* the -3 dB bandwidth of the closed loop (Sec. 2.4.4's definition), rad/s;
* the gain and phase margins with the loop broken at the plant input::

      L(s) = T_torque(s) (Kp + KI/s + KD2 F(s)) / (J s^2)

  where F(s) = s (the derivative the thesis's margins imply, see below) or
  a s / (s + a) with a = 100 rad/s (Eq. 2.10), and T_torque is 1, or for
  joints 1-3 the torque loop of Eq. 3.14, (Kp' s + Ki') / ((Kp'+1) s + Ki')
  with Table B.4's gains. Gain margins come in two kinds here: the loop is
  conditionally stable (three integrators at low frequency), so the phase
  crosses -180 deg once at low frequency where |L| > 1. The *upper* gain
  margin (how much the gain may grow) is what the thesis calls infinite;
  the *lower* one (how much it may shrink, < 1) is reported too;
* the torque loop's bandwidth and its ratio to the joint loop's. Eq. 3.14's
  magnitude never falls below Kp'/(Kp'+1) (-3.5 dB for Kp' = 2), so its
  -3 dB bandwidth (99 rad/s) is far above its pole Ki'/(Kp'+1) = 33 rad/s;
  the pole is the corner of the friction rejection -s/((Kp'+1)s + Ki'),
  the loop's purpose, and is the "bandwidth" whose ratio to the joint loop's
  is the thesis's "approximately ten times" (both are reported).

What the thesis's figures show and this module checks (tests/test_gains.py):
Table B.1 at pose A with the heavy payload gives zeta 0.69-0.71 and phase
margins of 82-85 deg with F(s) = s, but 73-74 deg with the Eq. 2.10 filter
in the loop: the thesis's "80-120 deg" margins were evidently computed
without the filter. Both are reported.

The margins and bandwidths are python-control's
(``control.stability_margins``, ``control.bandwidth``); the closed-loop
poles are the roots of the characteristic polynomial.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional, Sequence

import numpy as np

from shipcrane_drake.gains.joint_gains import JointGains
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.model.parameters import NUM_JOINTS, controller_parameters, manipulator_parameters

__all__ = [
    "LoopVariant",
    "JointLoopAnalysis",
    "LoopAnalysis",
    "TORQUE_LOOP_JOINTS",
    "joint_loop_transfer_functions",
    "torque_loop_transfer_function",
    "torque_loop_bandwidths",
    "analyse_joint",
    "analyse_gains",
    "effective_inertia",
    "format_analysis",
]

TORQUE_LOOP_JOINTS = (0, 1, 2)  # joints 1-3 have the load-cell loops (Sec. 3.5)


def python_control():
    # python-control takes ~1.5 s to import; the diagram imports this module's
    # neighbours for every build, so load it only when a loop is analysed.
    import control

    return control


# --------------------------------------------------------------------------
# Transfer functions
# --------------------------------------------------------------------------
def _derivative(filter_pole_rad_s: Optional[float]):
    s = python_control().tf("s")
    if filter_pole_rad_s is None:
        return s
    a = float(filter_pole_rad_s)
    return a * s / (s + a)


def torque_loop_transfer_function(kp: float, ki: float):
    """Eq. 3.14: tau_measured / tau_desired = (Kp s + Ki) / ((Kp + 1) s + Ki)."""
    return python_control().tf([kp, ki], [kp + 1.0, ki])


def torque_loop_bandwidths(kp: float, ki: float) -> tuple[float, float]:
    """(pole Ki/(Kp+1), -3 dB bandwidth of Eq. 3.14), rad/s."""
    corner = ki / (kp + 1.0)
    return corner, float(python_control().bandwidth(torque_loop_transfer_function(kp, ki)))


def joint_loop_transfer_functions(inertia, kp, ki, kd1, kd2, filter_pole_rad_s=None, torque_loop=None):
    """(L, T) of one joint: loop broken at the plant input, and q_measured/q_desired.

    ``filter_pole_rad_s``: None for F(s) = s, else a of Eq. 2.10.
    ``torque_loop``: None, or (Kp', Ki') of Eq. 3.13 for joints 1-3: the
    torque loop of Eq. 3.14 then sits between the PID and the joint.
    """
    s = python_control().tf("s")
    derivative = _derivative(filter_pole_rad_s)
    plant = 1 / (inertia * s**2)
    if torque_loop is not None:
        plant = torque_loop_transfer_function(*torque_loop) * plant
    feedback = kp + ki / s + kd2 * derivative
    forward = kp + ki / s + kd1 * derivative
    loop = python_control().minreal(feedback * plant, verbose=False)
    closed = python_control().minreal(forward * plant / (1 + loop), verbose=False)
    return loop, closed


# --------------------------------------------------------------------------
# Measures
# --------------------------------------------------------------------------
@dataclasses.dataclass
class LoopVariant:
    """One loop model of one joint (e.g. with the Eq. 2.10 filter)."""

    name: str
    poles: np.ndarray  # closed-loop poles, rad/s
    zeta: float  # damping ratio of the dominant pair
    natural_frequency_rad_s: float  # of the dominant pair
    bandwidth_rad_s: float  # -3 dB of q_measured / q_desired
    gain_margin_upper: float  # factor the loop gain may grow by (inf: never unstable)
    gain_margin_lower: float  # factor it may shrink to (< 1; 0: none)
    phase_margin_deg: float
    crossover_rad_s: float  # gain crossover |L| = 1

    @property
    def stable(self) -> bool:
        return bool(np.all(self.poles.real < 0))


def dominant_pair(poles: Sequence[complex]) -> tuple[float, float]:
    """(zeta, natural frequency) of the complex pair nearest the origin.

    With no complex pair the response is overdamped: zeta = 1 and the
    slowest pole's frequency.
    """
    poles = np.asarray(poles, dtype=complex)
    complex_poles = poles[np.abs(poles.imag) > 1e-9 * np.maximum(1.0, np.abs(poles))]
    if complex_poles.size == 0:
        slowest = poles[np.argmin(np.abs(poles))]
        return 1.0, float(abs(slowest))
    pole = complex_poles[np.argmin(np.abs(complex_poles))]
    wn = float(abs(pole))
    return float(-pole.real / wn), wn


def _margins(loop) -> tuple[float, float, float, float]:
    """(upper GM, lower GM, PM deg, crossover rad/s) of a loop transfer function."""
    gm, pm, _, wpc, wgc, _ = python_control().stability_margins(loop, returnall=True)
    gm = np.atleast_1d(np.asarray(gm, dtype=float))
    pm = np.atleast_1d(np.asarray(pm, dtype=float))
    wgc = np.atleast_1d(np.asarray(wgc, dtype=float))
    upper = gm[gm > 1.0]
    lower = gm[gm < 1.0]
    gm_upper = float(upper.min()) if upper.size else math.inf
    gm_lower = float(lower.max()) if lower.size else 0.0
    if pm.size:
        k = int(np.argmin(pm))
        return gm_upper, gm_lower, float(pm[k]), float(wgc[k])
    return gm_upper, gm_lower, math.inf, math.nan


def loop_variant(name, inertia, gains, filter_pole_rad_s=None, torque_loop=None) -> LoopVariant:
    loop, closed = joint_loop_transfer_functions(inertia, *gains, filter_pole_rad_s, torque_loop)
    poles = np.sort_complex(closed.poles())
    zeta, wn = dominant_pair(poles)
    gm_upper, gm_lower, pm, wgc = _margins(loop)
    return LoopVariant(
        name=name,
        poles=poles,
        zeta=zeta,
        natural_frequency_rad_s=wn,
        bandwidth_rad_s=float(python_control().bandwidth(closed)),
        gain_margin_upper=gm_upper,
        gain_margin_lower=gm_lower,
        phase_margin_deg=pm,
        crossover_rad_s=wgc,
    )


@dataclasses.dataclass
class JointLoopAnalysis:
    """Sec. 2.4.3's measures for one joint, for each loop model.

    ``variants``: "no filter" (F = s), "filter" (Eq. 2.10) and, for joints
    1-3, "filter + torque loop" (Eq. 3.14 in the loop).
    """

    joint: int  # 1..6
    inertia: float  # J_i = M_ii, kg m^2 (kg for joint 3)
    gains: tuple  # (kp, ki, kd1, kd2) of Eq. 2.11 (JointGains.joint)
    integral_limit: float  # S of Eq. 2.12, N m (N for joint 3)
    variants: dict
    torque_loop_pole_rad_s: Optional[float] = None
    torque_loop_bandwidth_rad_s: Optional[float] = None
    filter_pole_rad_s: Optional[float] = None  # a of Eq. 2.10
    torque_loop: Optional[tuple] = None  # (Kp', Ki') of Table B.4, joints 1-3

    def transfer_functions(self, name: str):
        """(L, T) of the loop model ``name`` (a key of ``variants``)."""
        filter_pole = None if name == "no filter" else self.filter_pole_rad_s
        torque_loop = self.torque_loop if name == "filter + torque loop" else None
        return joint_loop_transfer_functions(self.inertia, *self.gains, filter_pole, torque_loop)

    @property
    def design(self) -> LoopVariant:
        """The thesis's design model (F = s, no torque loop)."""
        return self.variants["no filter"]

    @property
    def implemented(self) -> LoopVariant:
        """The loop as simulated: filter, and the torque loop on joints 1-3."""
        return self.variants.get("filter + torque loop", self.variants["filter"])

    @property
    def torque_loop_ratio(self) -> Optional[float]:
        """Torque-loop pole over the joint loop's -3 dB bandwidth (Sec. 3.5.2: ~10)."""
        if self.torque_loop_pole_rad_s is None:
            return None
        return self.torque_loop_pole_rad_s / self.design.bandwidth_rad_s


def analyse_joint(joint: int, inertia: float, gains: tuple, integral_limit: float = math.inf,
                  filter_pole_rad_s: Optional[float] = None, torque_loop=None) -> JointLoopAnalysis:
    """All loop models of joint ``joint`` (1..6); ``torque_loop`` = (Kp', Ki') or None."""
    if filter_pole_rad_s is None:
        filter_pole_rad_s = controller_parameters().derivative_filter_rad_s
    variants = {
        "no filter": loop_variant("no filter", inertia, gains),
        "filter": loop_variant("filter", inertia, gains, filter_pole_rad_s),
    }
    pole = bandwidth = None
    if torque_loop is not None:
        variants["filter + torque loop"] = loop_variant(
            "filter + torque loop", inertia, gains, filter_pole_rad_s, torque_loop)
        pole, bandwidth = torque_loop_bandwidths(*torque_loop)
    return JointLoopAnalysis(joint, float(inertia), tuple(float(g) for g in gains), float(integral_limit),
                             variants, pole, bandwidth, float(filter_pole_rad_s), torque_loop)


# --------------------------------------------------------------------------
# The arm
# --------------------------------------------------------------------------
def effective_inertia(payload, q) -> np.ndarray:
    """J_i = diag M(q) of the arm with ``payload`` (Eq. 2.15), from Drake's plant."""
    return ControllerModel(payload).effective_inertia(q)


@dataclasses.dataclass
class LoopAnalysis:
    """Every joint's loop analysis for one payload, pose and gain set."""

    payload: str
    payload_mass_kg: float
    pose: str
    q: np.ndarray
    gains_source: str
    joints: list  # JointLoopAnalysis, joints 1..6


def analyse_gains(payload, q, gains: JointGains, *, payload_label: str = "", pose_label: str = "") -> LoopAnalysis:
    """Analyses ``gains`` (Eq. 2.11, Eq. 2.12 limits) on the arm with ``payload`` at joint positions ``q``."""
    ctrl = controller_parameters()
    spec = resolve_payload(payload)
    inertia = effective_inertia(payload, q)
    joints = []
    for i in range(NUM_JOINTS):
        torque_loop = None
        if i in TORQUE_LOOP_JOINTS:
            torque_loop = (float(ctrl.torque_pi.kp[i]), float(ctrl.torque_pi.ki[i]))
        joints.append(analyse_joint(i + 1, inertia[i], gains.joint(i), gains.integral_limits[i],
                                    ctrl.derivative_filter_rad_s, torque_loop))
    return LoopAnalysis(
        payload=payload_label or (spec.name if spec is not None else "none"),
        payload_mass_kg=0.0 if spec is None else float(spec.mass_kg),
        pose=pose_label,
        q=np.asarray(q, dtype=float),
        gains_source=gains.source,
        joints=joints,
    )


def _gm_text(value: float) -> str:
    return "inf" if math.isinf(value) else f"{20 * math.log10(value):.1f} dB"


def _poles_text(poles) -> str:
    parts = []
    for p in poles:
        if p.imag < -1e-9:
            continue
        if abs(p.imag) > 1e-9:
            parts.append(f"{p.real:.2f}±{p.imag:.2f}j")
        else:
            parts.append(f"{p.real:.2f}")
    return ", ".join(parts)


def format_analysis(analysis: LoopAnalysis) -> str:
    """A readable table of ``analysis`` (one block of rows per joint)."""
    params = manipulator_parameters()
    q_text = ", ".join(
        f"{v:.3f} m" if params.dh.rows[i].prismatic else f"{math.degrees(v):.1f} deg"
        for i, v in enumerate(analysis.q)
    )
    lines = [
        f"Joint-loop analysis (Sec. 2.4.3, Eq. 2.13): payload {analysis.payload} "
        f"({analysis.payload_mass_kg:.2f} kg), pose {analysis.pose or 'given'} [{q_text}], "
        f"gains {analysis.gains_source}",
        "L = T_torque (Kp + KI/s + KD2 F) / (J s^2), loop broken at the plant input; "
        "F = s ('no filter') or 100 s/(s+100) (Eq. 2.10); T_torque = Eq. 3.14 on joints 1-3.",
        "GM+: factor the loop gain may grow by; GM-: the factor it may shrink to "
        "(the loop is conditionally stable).",
        "",
        f"{'joint':>5} {'J':>9} {'model':<21} {'closed-loop poles (rad/s)':<44} {'zeta':>5} "
        f"{'wn':>5} {'BW':>6} {'GM+':>5} {'GM-':>9} {'PM':>6} {'wc':>6}",
    ]
    for joint in analysis.joints:
        for k, variant in enumerate(joint.variants.values()):
            head = f"{joint.joint:>5} {joint.inertia:>9.1f}" if k == 0 else " " * 15
            lines.append(
                f"{head} {variant.name:<21} {_poles_text(variant.poles):<44} {variant.zeta:>5.3f} "
                f"{variant.natural_frequency_rad_s:>5.2f} {variant.bandwidth_rad_s:>6.2f} "
                f"{_gm_text(variant.gain_margin_upper):>5} {_gm_text(variant.gain_margin_lower):>9} "
                f"{variant.phase_margin_deg:>5.1f}° {variant.crossover_rad_s:>6.2f}"
            )
    lines += ["", "Torque loops (Eq. 3.14, Table B.4) against the joint loops (no-filter bandwidth):",
              f"{'joint':>5} {'pole Ki/(Kp+1)':>15} {'-3 dB BW':>9} {'joint BW':>9} {'pole/BW':>8} {'-3dB/BW':>8}"]
    for joint in analysis.joints:
        if joint.torque_loop_pole_rad_s is None:
            continue
        bw = joint.design.bandwidth_rad_s
        lines.append(
            f"{joint.joint:>5} {joint.torque_loop_pole_rad_s:>15.2f} {joint.torque_loop_bandwidth_rad_s:>9.2f} "
            f"{bw:>9.2f} {joint.torque_loop_ratio:>8.1f} {joint.torque_loop_bandwidth_rad_s / bw:>8.1f}"
        )
    lines.append("J: kg m^2 (kg for joint 3); poles, wn, BW (-3 dB), wc (gain crossover): rad/s.")
    return "\n".join(lines)
