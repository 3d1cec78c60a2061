"""Joint friction of Garretson (2005), Sec. 3.4: the thesis's curves and a
stick/slip element that simulates them.

Everything here is a pure, vectorised numpy function (arrays broadcast; no
parameters are stored here: read them from
an arm's ``friction`` tables, ``model.arm.Arm.friction``).

The thesis's models (steady-state curves, signed, ``sgn(0) = 0``)
-----------------------------------------------------------------
* Eq. 3.8, Stribeck shaping: ``S(qdot) = beta1 + beta2 exp(-beta3 |qdot|)``.
* Eq. 3.9, joints 1-3, written AT THE MOTOR SHAFT (qdot is the motor speed,
  the friction is a motor torque, F_load the axial screw load in N, of which
  the absolute value is used)::

      tau_f = -[(alpha2 + alpha1 |F_load|) S(qdot) + alpha3 |qdot|] sgn(qdot)

* Eq. 3.10, joints 4-6 (direct drive; tau_motor is the commanded motor
  torque)::

      tau_f = -(1 + sigma1 |qdot|)(sigma2 + sigma3 |tau| + sigma4 tau^2) sgn(qdot)

The ``*_magnitude`` helpers give the unsigned steady-state level at a speed;
the ``*_breakaway`` helpers give it at zero speed (S(0) = 1): the largest
friction the joint can hold while it sticks.

The stick/slip element (elasto-plastic model)
---------------------------------------------
A curve with ``sgn(qdot)`` cannot hold a load: at zero speed it gives no
force. We simulate it with the single-state elasto-plastic model of Dupont,
Hayward, Armstrong and Altpeter (2002), "Single state elastoplastic friction
models", IEEE TAC 47(5). A bristle of deflection ``z`` carries the friction

    tau_f = -(sigma0 z + sigma1 w)

(w: the bristle's elastic rate, see "Damping" below) and obeys
``dz/dt = v (1 - alpha(z, v) z / z_ss(v))``, ``z_ss(v) = sgn(v) f_ss(|v|) /
sigma0``. **The full steady-state magnitude f_ss of Eq. 3.9 or
3.10 (Coulomb, Stribeck and viscous parts) goes into the bristle level**; there
is no separate viscous term. At a constant slip speed the bristle settles at
``z = z_ss`` with ``dz/dt = 0``, so the friction equals the thesis's curve
exactly.

``alpha`` is written in the normalised deflection along the motion,
``p = z sgn(v) / |z_ss(v)|``, with the elastic ratio ``rho = z_ba / |z_ss|``
(default :data:`DEFAULT_ELASTIC_RATIO` = 0.9):

* ``p < rho`` (inside the elastic region, or deflected against the motion):
  ``alpha = 0``: the bristle is a pure spring, ``dz/dt = v``. A load below
  ``rho`` times breakaway is held with NO drift at all (true stick).
* ``rho <= p < 1``: the smooth transition ``alpha = s^2 / p`` with
  ``s = (p - rho)/(1 - rho)``: alpha rises from 0 with zero slope at
  ``p = rho`` to 1 at ``p = 1``, strictly increasing (for rho > 1/3);
  ``dz/dt = v (1 - s^2)``.
* ``p >= 1``: ``alpha = 1`` (slip), ``dz/dt = v (1 - p)``.

This ``alpha`` is Dupont's (0 in the elastic region and against the motion, 1
at and beyond steady state, in (0, 1) between) with one change: z_ba scales
with ``|z_ss(v)|``, because the Stribeck dip of Eq. 3.9 takes ``z_ss`` down to
beta1 (0.6) of its zero-speed value while the stick region must reach beyond
80 % of breakaway. At the tiny speeds of presliding, ``z_ss(v) = z_ss(0)``.
The transition shape is chosen because it makes the bristle equation
solvable in closed form.

Exact update (:func:`elastoplastic_update`). With v (and hence z_ss) held
over a step of length h, ``dp/dtau = g(p)`` with ``tau = |v| t / |z_ss|`` is
piecewise: ``g = 1`` (linear) below rho, ``1 - s^2`` (so ``s = tanh(...)``)
in the transition, ``1 - p`` (exponential) beyond 1. The update follows the
linear phase to ``p = rho`` if it gets there within the step and continues in
closed form; no region is ever crossed backwards for a constant v, so the
result is the exact solution of the ODE, for any ``|v| h / |z_ss|``. Repeated
steps at a constant v converge to ``z_ss`` exactly.

Damping (:func:`elastoplastic_elastic_rate`). Dupont's damping term is
``sigma1 dz/dt``. Here it acts on the ELASTIC part of the bristle motion only:
``w`` = (travel made with alpha = 0 during the last step) / h, which is v in
stick (so the presliding damping is Dupont's) and 0 in the transition and in
slip (where Dupont's dz/dt is 0 at steady state anyway). Two reasons, both
seen at 1 ms: (1) in slip, z_ss moves with Eq. 3.9's F_load (the load cell,
which itself carries the friction), and sigma1 dz/dt turns each step's change
of z_ss into a force (2 zeta / c) = 14 times larger: the sampled load-cell loop
then oscillates with period 2 steps; (2) when the bristle crosses its whole
elastic range within one step (speed above ~z_ss/h), the end-of-step rate
dz/dt = v held over a full step gives a damping force sigma1 v of many times
breakaway. With w the damping impulse over a step is sigma1 times the elastic
travel, as in continuous time.

Bristle stiffness and damping rule (:func:`bristle_parameters`)
----------------------------------------------------------------
The friction element is coupled explicitly to the plant: its output over a
step comes from its state before the step. For a joint of effective inertia J
(seen on the friction side: ``J / N^2`` at the motor shaft of joints 1-3) and
step h we choose

    sigma0 = J (c / h)^2,      sigma1 = 2 zeta c J / h,

i.e. ``sqrt(sigma0 / J) h = c`` and ``sigma1 h / J = 2 zeta c``, with the
defaults ``c = 0.1`` (:data:`DEFAULT_STIFFNESS_NUMBER`) and ``zeta = 0.7``
(:data:`DEFAULT_DAMPING_RATIO`). With ``V = h v``, ``a = c^2 m``,
``b = 2 zeta c m`` (m = given J / true inertia) the sampled stick loop is

* ``"post_step"`` (what Drake 1.51 does with a discrete MultibodyPlant: an
  update event at t_k reads the plant's state output AFTER the plant's step,
  measured): ``V[k+1] = V[k] - a z[k] - b V[k]``, ``z[k+1] = z[k] + V[k+1]``;
  spectral radius 0.927 per step at m = 1, stable for m < 13.8;
* ``"pre_step"`` (strictly simultaneous sampling, e.g. with a zero-order hold
  or a discrete filter between the plant and this element: one more step of
  delay): ``V[k+1] = V[k] - a z[k] - b V[k-1]``, ``z[k+1] = z[k] + V[k]``;
  spectral radius 0.920 at m = 1, stable for m < 6.6.

A presliding oscillation decays in ~13 steps. Stiffer bristles lose the
margin fast (c = 0.2: m < 6.7 / 3.1). The presliding deflection at breakaway
is ``f_s h^2 / (J c^2)`` on the joint side (e.g. 1.8e-4 rad for J = 208 kg m^2
at 378 N m, 1e-6 rad for joint 1).

Coupled arm: with one bristle per joint, the coupled stick modes of a mass
matrix M see ``m = lambda_max(S M^-1 S)``, ``S = diag(sqrt(J))``
(:func:`stick_coupling_factor`). With ``J = diag M`` this is 11.7 at pose A
with the heavy payload (and up to ~60 over the workspace): beyond the
pre-step margin. With the apparent inertias ``J = 1 / diag(M^-1)``
(:func:`apparent_inertia`, the inertia a joint shows when the others move
freely) it is 2.4 at pose A (heavy and light) and below 4 over random poses:
inside both margins. Use the apparent inertias for the arm.
:func:`bristle_loop_spectral_radius` evaluates the loop for other choices.
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_ELASTIC_RATIO = 0.9
"""z_ba / |z_ss|: loads below this fraction of breakaway stick without drift."""

DEFAULT_STIFFNESS_NUMBER = 0.1
"""c = sqrt(sigma0 / J) h of the bristle rule."""

DEFAULT_DAMPING_RATIO = 0.7
"""zeta = sigma1 / (2 sqrt(sigma0 J)) of the bristle rule."""


# --------------------------------------------------------------------------
# The thesis's curves
# --------------------------------------------------------------------------
def stribeck_shape(qdot, beta1, beta2, beta3):
    """Eq. 3.8: ``S = beta1 + beta2 exp(-beta3 |qdot|)`` (S(0) = beta1 + beta2 = 1)."""
    return beta1 + beta2 * np.exp(-beta3 * np.abs(qdot))


def load_dependent_breakaway(f_load, alpha1, alpha2):
    """Eq. 3.9 at zero speed: ``alpha2 + alpha1 |F_load|`` (motor-side N m)."""
    return alpha2 + alpha1 * np.abs(f_load)


def load_dependent_magnitude(qdot_motor, f_load, alpha1, alpha2, alpha3, beta1, beta2, beta3):
    """Unsigned Eq. 3.9 at motor speed ``qdot_motor`` (rad/s): N m at the motor."""
    speed = np.abs(qdot_motor)
    return (alpha2 + alpha1 * np.abs(f_load)) * stribeck_shape(
        speed, beta1, beta2, beta3
    ) + alpha3 * speed


def load_dependent_friction(qdot_motor, f_load, alpha1, alpha2, alpha3, beta1, beta2, beta3):
    """Eq. 3.9, signed motor-side friction torque (N m); zero at zero speed.

    ``qdot_motor``: motor speed (rad/s); ``f_load``: axial screw load (N, its
    absolute value is used); ``alpha*``, ``beta*``: Table C.1.
    """
    return -load_dependent_magnitude(
        qdot_motor, f_load, alpha1, alpha2, alpha3, beta1, beta2, beta3
    ) * np.sign(qdot_motor)


def torque_dependent_breakaway(tau_motor, sigma2, sigma3, sigma4):
    """Eq. 3.10 at zero speed: ``sigma2 + sigma3 |tau| + sigma4 tau^2`` (N m)."""
    tau = np.asarray(tau_motor, dtype=float)
    return sigma2 + sigma3 * np.abs(tau) + sigma4 * tau * tau


def torque_dependent_magnitude(qdot, tau_motor, sigma1, sigma2, sigma3, sigma4):
    """Unsigned Eq. 3.10 at joint speed ``qdot`` (rad/s): N m."""
    return (1.0 + sigma1 * np.abs(qdot)) * torque_dependent_breakaway(
        tau_motor, sigma2, sigma3, sigma4
    )


def torque_dependent_friction(qdot, tau_motor, sigma1, sigma2, sigma3, sigma4):
    """Eq. 3.10, signed friction torque (N m); zero at zero speed.

    ``qdot``: joint speed (rad/s); ``tau_motor``: commanded motor torque (N m);
    ``sigma*``: Table C.2 (a set of ``sigma_set(...)``).
    """
    return -torque_dependent_magnitude(
        qdot, tau_motor, sigma1, sigma2, sigma3, sigma4
    ) * np.sign(qdot)


# --------------------------------------------------------------------------
# Elasto-plastic stick/slip element
# --------------------------------------------------------------------------
def bristle_parameters(
    inertia,
    period_s,
    stiffness_number=DEFAULT_STIFFNESS_NUMBER,
    damping_ratio=DEFAULT_DAMPING_RATIO,
):
    """Bristle stiffness sigma0 and damping sigma1 for inertia J and step h.

    ``sigma0 = J (c/h)^2``, ``sigma1 = 2 zeta c J / h`` (module docstring).
    Units follow J: kg m^2 gives N m/rad and N m s/rad; kg gives N/m, N s/m.
    """
    inertia = np.asarray(inertia, dtype=float)
    c = float(stiffness_number)
    sigma0 = inertia * (c / period_s) ** 2
    sigma1 = 2.0 * float(damping_ratio) * c * inertia / period_s
    return sigma0, sigma1


SAMPLINGS = ("post_step", "pre_step")


def bristle_loop_spectral_radius(
    stiffness_number=DEFAULT_STIFFNESS_NUMBER,
    damping_ratio=DEFAULT_DAMPING_RATIO,
    inertia_ratio=1.0,
    sampling="post_step",
):
    """Spectral radius of the sampled stick loop (module docstring).

    ``inertia_ratio`` m = (J used for the rule) / (true inertia): 2 means the
    true inertia is half the one given. ``sampling``: "post_step" (Drake's
    discrete MultibodyPlant state output read by an update event) or
    "pre_step" (one more step of delay). Below 1: stable.
    """
    a = stiffness_number**2 * inertia_ratio
    b = 2.0 * damping_ratio * stiffness_number * inertia_ratio
    if sampling == "post_step":
        loop = np.array([[1.0 - b, -a], [1.0 - b, 1.0 - a]])
    elif sampling == "pre_step":
        loop = np.array([[1.0, -a, -b], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    else:
        raise ValueError(f"sampling: must be one of {list(SAMPLINGS)}, got {sampling!r}")
    return float(np.max(np.abs(np.linalg.eigvals(loop))))


def apparent_inertia(mass_matrix):
    """``1 / diag(M^-1)``: each joint's inertia with the other joints free."""
    return 1.0 / np.diag(np.linalg.inv(np.asarray(mass_matrix, dtype=float)))


def stick_coupling_factor(mass_matrix, joint_inertia):
    """Worst inertia ratio m of the coupled stick modes: ``lambda_max(S M^-1 S)``.

    ``S = diag(sqrt(joint_inertia))``; compare with the margins of
    :func:`bristle_loop_spectral_radius` (module docstring, "Coupled arm").
    """
    root = np.sqrt(np.asarray(joint_inertia, dtype=float))
    scaled = root[:, None] * np.linalg.inv(np.asarray(mass_matrix, dtype=float)) * root[None, :]
    return float(np.max(np.linalg.eigvalsh(0.5 * (scaled + scaled.T))))


def elastoplastic_alpha(z, v, z_ss, elastic_ratio=DEFAULT_ELASTIC_RATIO):
    """Dupont's alpha(z, v) in this module's form; ``z_ss`` is the magnitude > 0."""
    p = np.asarray(z, dtype=float) * np.sign(v) / z_ss
    rho = elastic_ratio
    s = (p - rho) / (1.0 - rho)
    with np.errstate(divide="ignore", invalid="ignore"):
        transition = s * s / p
    return np.where(p < rho, 0.0, np.where(p < 1.0, transition, 1.0))


def elastoplastic_rate(z, v, z_ss, elastic_ratio=DEFAULT_ELASTIC_RATIO):
    """dz/dt = v (1 - alpha(z, v) z sgn(v) / |z_ss|)."""
    z = np.asarray(z, dtype=float)
    alpha = elastoplastic_alpha(z, v, z_ss, elastic_ratio)
    return v * (1.0 - alpha * z * np.sign(v) / z_ss)


def elastoplastic_update(z, v, z_ss, period_s, elastic_ratio=DEFAULT_ELASTIC_RATIO):
    """Exact bristle deflection after ``period_s`` with v and z_ss held.

    ``z``: deflection(s) at the start; ``v``: velocity over the step;
    ``z_ss``: steady-state deflection MAGNITUDE ``f_ss(|v|)/sigma0`` (> 0).
    Returns the new deflection (same units as z). Exact for any step.
    """
    z = np.asarray(z, dtype=float)
    v = np.asarray(v, dtype=float)
    rho = elastic_ratio
    direction = np.sign(v)
    p0 = z * direction / z_ss
    tau = np.abs(v) * period_s / z_ss  # normalised travel over the step
    # Linear (elastic) phase up to p = rho, if the deflection starts below it.
    p_lin = p0 + tau
    tau_left = np.maximum(p_lin - rho, 0.0)  # travel left after reaching rho
    # Transition phase: s = tanh(atanh(s0) + tau/(1-rho)), by the addition law.
    s0 = np.clip((p0 - rho) / (1.0 - rho), 0.0, 1.0)
    s0 = np.where(p0 < rho, 0.0, s0)
    tau_transition = np.where(p0 < rho, tau_left, tau)
    t = np.tanh(tau_transition / (1.0 - rho))
    s = (s0 + t) / (1.0 + s0 * t)
    p_transition = rho + (1.0 - rho) * s
    # Slip beyond steady state: exponential approach to p = 1 from above.
    p_slip = 1.0 + (p0 - 1.0) * np.exp(-tau)
    p = np.where(
        p0 >= 1.0,
        p_slip,
        np.where((p0 < rho) & (p_lin <= rho), p_lin, p_transition),
    )
    return np.where(direction == 0.0, z, p * z_ss * direction)


def elastoplastic_friction(z, elastic_rate, sigma0, sigma1):
    """Signed friction of the bristle: ``-(sigma0 z + sigma1 elastic_rate)``."""
    return -(sigma0 * z + sigma1 * elastic_rate)


def elastoplastic_elastic_rate(z, v, z_ss, period_s, elastic_ratio=DEFAULT_ELASTIC_RATIO):
    """Mean rate of the ELASTIC part of the bristle motion over a step.

    The part of the travel spent with alpha = 0 (``p < rho``), divided by the
    step: ``v`` in stick, 0 in the transition and in slip, the share of the
    step before ``p`` reaches ``rho`` in between. The bristle damping acts on
    this rate (module docstring, "Damping").
    """
    z = np.asarray(z, dtype=float)
    v = np.asarray(v, dtype=float)
    direction = np.sign(v)
    p0 = z * direction / z_ss
    travel = np.abs(v) * period_s / z_ss
    elastic_travel = np.clip(elastic_ratio - p0, 0.0, None)
    elastic_travel = np.minimum(travel, elastic_travel)
    return direction * elastic_travel * z_ss / period_s


def elastoplastic_update_scalar(z, v, z_ss, period_s, elastic_ratio=DEFAULT_ELASTIC_RATIO):
    """One joint's step on Python floats (fast path for the simulation).

    Returns ``(z_new, elastic_rate)``: :func:`elastoplastic_update` and
    :func:`elastoplastic_elastic_rate` in one pass, written with ``math`` so
    that a step costs well under a microsecond per joint;
    ``tests/test_friction.py`` checks it against the vectorised functions.
    """
    if v == 0.0:
        return z, 0.0
    direction = 1.0 if v > 0.0 else -1.0
    rho = elastic_ratio
    p0 = z * direction / z_ss
    tau = abs(v) * period_s / z_ss
    if p0 >= 1.0:
        return (1.0 + (p0 - 1.0) * math.exp(-tau)) * z_ss * direction, 0.0
    if p0 < rho:
        p = p0 + tau
        if p <= rho:
            return p * z_ss * direction, v
        elastic_rate = (rho - p0) * z_ss * direction / period_s
        tau = p - rho
        s0 = 0.0
    else:
        elastic_rate = 0.0
        s0 = (p0 - rho) / (1.0 - rho)
    t = math.tanh(tau / (1.0 - rho))
    s = (s0 + t) / (1.0 + s0 * t)
    return (rho + (1.0 - rho) * s) * z_ss * direction, elastic_rate
