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
from shipcrane_drake.model.parameters import NUM_JOINTS

__all__ = [
    "LoopVariant",
    "JointLoopAnalysis",
    "LoopAnalysis",
    "joint_loop_transfer_functions",
    "torque_loop_transfer_function",
    "torque_loop_bandwidths",
    "analyse_joint",
    "analyse_gains",
    "effective_inertia",
    "format_analysis",
]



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


def analyse_joint(joint: int, inertia: float, gains: tuple, integral_limit: float,
                  filter_pole_rad_s: float, torque_loop=None) -> JointLoopAnalysis:
    """All loop models of joint ``joint`` (1..6); ``filter_pole_rad_s``: Eq. 2.10's a (the arm's
    ``controller.derivative_filter_rad_s``); ``torque_loop`` = (Kp', Ki') or None."""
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
def effective_inertia(arm, payload, q) -> np.ndarray:
    """J_i = diag M(q) of ``arm`` with ``payload`` (Eq. 2.15), from Drake's plant."""
    return ControllerModel(arm, payload).effective_inertia(q)


@dataclasses.dataclass
class LoopAnalysis:
    """Every joint's loop analysis for one payload, pose and gain set."""

    payload: str
    payload_mass_kg: float
    pose: str
    q: np.ndarray
    gains_source: str
    joints: list  # JointLoopAnalysis, joints 1..6
    prismatic: tuple = ()  # per joint: is it prismatic (its units per metre)


def analyse_gains(arm, payload, q, gains: JointGains, *, payload_label: str = "", pose_label: str = "") -> LoopAnalysis:
    """Analyses ``gains`` (Eq. 2.11, Eq. 2.12 limits) on ``arm`` with ``payload`` at joint positions ``q``.

    The joints of ``arm.structure.torque_loop_joints`` (the thesis's 1-3, Sec. 3.5) get their load-cell
    loop (Eq. 3.14, Table B.4)."""
    ctrl = arm.controller
    spec = resolve_payload(arm, payload)
    inertia = effective_inertia(arm, payload, q)
    torque_loops = {int(j): k for k, j in enumerate(arm.structure.torque_loop_index())}
    joints = []
    for i in range(NUM_JOINTS):
        torque_loop = None
        if i in torque_loops:
            k = torque_loops[i]
            torque_loop = (float(ctrl.torque_pi.kp[k]), float(ctrl.torque_pi.ki[k]))
        joints.append(analyse_joint(i + 1, inertia[i], gains.joint(i), gains.integral_limits[i],
                                    ctrl.derivative_filter_rad_s, torque_loop))
    return LoopAnalysis(
        payload=payload_label or (spec.name if spec is not None else "none"),
        payload_mass_kg=0.0 if spec is None else float(spec.mass_kg),
        pose=pose_label,
        q=np.asarray(q, dtype=float),
        gains_source=gains.source,
        joints=joints,
        prismatic=tuple(bool(p) for p in arm.is_prismatic()),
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
    q_text = ", ".join(
        f"{v:.3f} m" if analysis.prismatic[i] else f"{math.degrees(v):.1f} deg"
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


# --------------------------------------------------------------------------
# Tracking: what a feed-forward changes (issue 15, the model-based variant)
# --------------------------------------------------------------------------
# The feed-forward cases of ``tracking_error_transfer_function``: the thesis's
# design (Eq. 2.11 + Eq. 3.4 only), the rigid-body feed-forward J s^2 q_d and
# that plus the velocity feed-forward (KD2 - KD1) F(s) q_d (controller:
# model_based, systems/model_based_feedforward.py).
FEEDFORWARD_CASES = ("thesis", "rigid-body", "model-based")


def tracking_error_transfer_function(inertia, gains, case: str, filter_pole_rad_s=None, torque_loop=None,
                                     model_error: float = 0.0):
    r"""E(s) / q_d(s), E = q_d - q_measured, of one joint's loop with the feed-forward ``case``.

    The single-joint model of Eq. 2.13 (J s^2 q = T(s) tau) with Eq. 2.11
    rearranged, tau = D E - (KD2 - KD1) F q_d + tau_ff, D = Kp + KI/s + KD2 F
    (no Eq. 2.12 limit: a linear model)::

        E / q_d = (J s^2 - T tau_ff/q_d + T (KD2 - KD1) F) / (J s^2 + T D)

    with tau_ff / q_d = 0 ("thesis"), (1 + eps) J s^2 ("rigid-body"), or
    (1 + eps) (J s^2 + (KD2 - KD1) F) ("model-based"); eps = ``model_error``
    (the feed-forward's model off by a fraction). With eps = 0 and no torque
    loop (T = 1) the model-based numerator is exactly zero: no tracking error
    at all; with eps it is -eps (J s^2 + (KD2 - KD1) F) (times T), so the
    error scales as eps.
    """
    if case not in FEEDFORWARD_CASES:
        raise ValueError(f"case: {case!r} is not one of {list(FEEDFORWARD_CASES)}")
    control = python_control()
    s = control.tf("s")
    kp, ki, kd1, kd2 = (float(g) for g in gains)
    derivative = _derivative(filter_pole_rad_s)
    torque = 1 if torque_loop is None else torque_loop_transfer_function(*torque_loop)
    inertial = inertia * s**2
    mismatch = (kd2 - kd1) * derivative
    feedforward = {"thesis": 0 * s, "rigid-body": inertial, "model-based": inertial + mismatch}[case]
    numerator = inertial + torque * (mismatch - (1.0 + model_error) * feedforward)
    return control.minreal(numerator / (inertial + torque * (kp + ki / s + kd2 * derivative)), verbose=False)


def smooth_ramp_velocity(t, speed: float, ramp_s: float) -> np.ndarray:
    """The velocity of the commands' trapezoid profile (config/commands.py): a raised-cosine rise over
    ``ramp_s`` to ``speed``, then held."""
    t = np.asarray(t, dtype=float)
    rise = 0.5 * (1.0 - np.cos(np.pi * np.clip(t / ramp_s, 0.0, 1.0)))
    return speed * rise


@dataclasses.dataclass
class TrackingLag:
    """One joint's ramp-following error for one feed-forward case (linear model, then Eq. 2.12)."""

    joint: int  # 1..6
    case: str  # a FEEDFORWARD_CASES name
    model_error: float  # eps of the feed-forward's model
    speed: float  # peak speed of the ramp, rad/s (m/s joint 3)
    ramp_s: float  # its raised-cosine rise time
    peak_lag: float  # largest |E| of the linear loop following the ramp, rad (m)
    final_lag: float  # E at the end of the hold (the linear loop's steady lag: ~0, an integrator), rad (m)
    limited_lag: float  # steady lag once KI*integral sits at Table B.3's S (Eq. 2.12), rad (m)


def tracking_lags(joint: JointLoopAnalysis, speed: float, ramp_s: float, model_error: float = 0.0,
                  hold_s: float = 6.0, step_s: float = 2e-3) -> list:
    """TrackingLag of every FEEDFORWARD_CASES for ``joint`` following a smooth ramp to ``speed``.

    The loop is the implemented one (Eq. 2.10 filter; Eq. 3.14 torque loop
    on joints 1-3). ``limited_lag``: at constant speed v the derivative
    terms leave (KD2 - KD1) v (1 - r) against the motion (r = 1 + eps with
    the velocity feed-forward, 0 without); once the integral term is held
    at S (Eq. 2.12) the proportional term carries the rest:
    max(0, |(KD2 - KD1) v (1 - r)| - S) / Kp.
    """
    control = python_control()
    kp, _, kd1, kd2 = joint.gains
    t = np.arange(0.0, ramp_s + hold_s, step_s)
    v = smooth_ramp_velocity(t, speed, ramp_s)
    q_d = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * step_s)])  # trapezoidal integral
    out = []
    for case in FEEDFORWARD_CASES:
        error_tf = tracking_error_transfer_function(joint.inertia, joint.gains, case, joint.filter_pole_rad_s,
                                                    joint.torque_loop, model_error)
        error = np.asarray(control.forced_response(error_tf, t, q_d).outputs, dtype=float)
        share = (1.0 + model_error) if case == "model-based" else 0.0
        residual = abs((kd2 - kd1) * speed * (1.0 - share))
        out.append(TrackingLag(joint.joint, case, float(model_error), float(speed), float(ramp_s),
                               float(np.max(np.abs(error))), float(error[-1]),
                               max(0.0, residual - joint.integral_limit) / kp))
    return out


def format_tracking(analysis: LoopAnalysis, speeds, ramps_s, model_errors=(0.0, 0.1), source: str = "") -> str:
    """The tracking table: per joint and feed-forward case, the ramp lags at ``speeds`` (SI, per joint)."""
    lines = [
        "",
        "Tracking a smooth ramp (the commands' raised-cosine rise to the peak speed, then held), per feed-forward:",
        "thesis: Eq. 2.11 + Eq. 3.4; rigid-body: + J s^2 q_d; model-based: + J s^2 q_d + (KD2 - KD1) F q_d",
        "(controller: model_based). E/q_d = (J s^2 - T ff + T (KD2-KD1) F) / (J s^2 + T (Kp + KI/s + KD2 F)),",
        "ff scaled by (1 + eps), eps the feed-forward model's error; implemented loop (filter, torque loop 1-3).",
        "peak: largest linear lag; final: after the hold (integrator: ~0); with S: steady lag once Eq. 2.12's",
        "limit binds, max(0, (KD2-KD1) v (1 - r) - S)/Kp, r = 1 + eps with the velocity feed-forward, else 0."
        + (f" Speeds: {source}." if source else ""),
        f"{'joint':>5} {'speed':>11} {'ramp':>6} {'eps':>5} " + " ".join(
            f"{c + ' peak':>17} {c + ' with S':>19}" for c in FEEDFORWARD_CASES),
    ]
    for joint, speed, ramp in zip(analysis.joints, speeds, ramps_s):
        if speed < 1e-4:  # the joint does not move in the task (rad/s, m/s)
            continue
        prismatic = analysis.prismatic[joint.joint - 1]
        scale, unit = (1000.0, "mm") if prismatic else (180.0 / math.pi, "deg")
        speed_text = f"{speed:.3f} m/s" if prismatic else f"{math.degrees(speed):.2f} deg/s"
        for eps in model_errors:
            lags = tracking_lags(joint, speed, ramp, eps)
            cells = " ".join(f"{lag.peak_lag * scale:>13.4f} {unit:<3} {lag.limited_lag * scale:>15.4f} {unit:<3}"
                             for lag in lags)
            lines.append(f"{joint.joint:>5} {speed_text:>11} {ramp:>5.1f}s {eps:>5.2f} {cells}")
    return "\n".join(lines)
