r"""The Friedland-Park estimator's velocity feed-through loop on the coupled arm (Eq. 3.17-3.18).

Eq. 3.18, a_hat = z - J k |q-dot|^mu, makes the estimate depend on the
measured velocity at once, and so does the compensation a_hat sgn(q-dot) it
adds to the motor torque (Eq. 3.17). For a velocity perturbation dv of joint j
the compensation changes by

    d(a_hat sgn v) = -b_j dv,    b_j = J_j k_j mu_j |v_j|^(mu_j - 1)   (N m per rad/s)

a velocity feedback inside the estimator. On the single joint of Fig. 3.8
(inertia J) it is what cancels J q-ddot in the derivation of Eq. 3.22. On the
arm, a torque on joint j accelerates every joint through M^-1 (M the plant's
mass matrix), and the servo is sampled: the estimator reads v[k] at t_k and
its output (a state output port) acts on the plant's step from t_{k+1}, one
period T later. Over the joints E the estimators run on (4-6), a small
perturbation of the velocities then obeys

    dv[k+1] = dv[k] - G dv[k-1],    G = T (M^-1)_EE diag(b)

(:func:`feedthrough_gain_matrix`). G = (M^-1)_EE B is similar to the symmetric
B^(1/2) (M^-1)_EE B^(1/2), so its eigenvalues g are real and >= 0, and each
mode has z^2 - z + g = 0: a ringing mode for g > 1/4 (period 6 samples at
g = 1), growing for g > 1 (|z| = sqrt(g)). The loop gain is rho = max g
(:func:`feedthrough_loop_gain`); the other loops of the arm (the PID, the
bristles' damping) add to or take from it, so rho = 1 is the estimator's own
margin, not an exact bound for the whole diagram.

**Which J.** Eq. 3.18 calls J_i "the effective joint inertia". For one joint
alone (its row of M^-1 only) g_j = h_j r_j with h_j = k_j mu_j |v_j|^(mu_j-1) T
(the FriedlandParkEstimator docstring's h) and r_j = J_j (M^-1)_jj
(:func:`inertia_ratios`): J_j = 1/(M^-1)_jj, the inertia joint j's torque moves
with the others free ("apparent"), gives r_j = 1; J_j = diag M, the inertia
with the others held ("diagonal", the documented reading), gives r_j >= 1,
because the other joints yield. On this arm at pose A with the heavy payload
r_4 = 7.1: joint 4's torque, with joint 6 free, turns little more than link 5,
the payload staying nearly still. The heavy task's motions raise r_4 to ~15,
so the diagonal reading's joint-4 loop crosses g = 1 at |v_4| ~ 0.07-0.14 rad/s,
speeds the heavy task reaches (docs/model.md, "Robustness under model error").
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from shipcrane_drake.model.friction import apparent_inertia

__all__ = [
    "ESTIMATED_JOINTS",
    "EstimatorLoop",
    "estimator_inertia",
    "estimator_loop",
    "feedthrough_gain_matrix",
    "feedthrough_growth_per_period",
    "feedthrough_loop_gain",
    "format_estimator_loop",
    "inertia_ratios",
    "loop_gain_along",
    "unit_gain_speeds",
]

ESTIMATED_JOINTS = (3, 4, 5)  # 0-based: joints 4-6 carry the Friedland-Park estimators (Sec. 3.6)


def estimator_inertia(choice: str, mass_matrix) -> np.ndarray:
    """J_i of Eq. 3.18 for every joint (6): "diagonal" diag M, or "apparent" 1/diag(M^-1), kg m^2."""
    mass_matrix = np.asarray(mass_matrix, dtype=float)
    if choice == "diagonal":
        return np.diag(mass_matrix).copy()
    if choice == "apparent":
        return apparent_inertia(mass_matrix)
    raise ValueError(f"friedland_park_inertia: {choice!r} is not one of ['diagonal', 'apparent']")


def _block(mass_matrix, joints) -> np.ndarray:
    """(M^-1)_EE: the rows and columns of M^-1 for ``joints`` (M^-1 of the whole arm; a stack of M too)."""
    inverse = np.linalg.inv(np.asarray(mass_matrix, dtype=float))
    index = np.asarray(joints)
    return inverse[..., index[:, None], index[None, :]]


def inertia_ratios(mass_matrix, inertia, joints: Sequence[int] = ESTIMATED_JOINTS) -> np.ndarray:
    """r_j = J_j (M^-1)_jj: the estimator's J over the inertia the joint's torque moves (>= 1 for diag M).

    ``inertia``: the estimators' J, one value per joint of ``joints``.
    """
    return np.asarray(inertia, dtype=float) * np.diagonal(_block(mass_matrix, joints), axis1=-2, axis2=-1)


def _feedback_gains(inertia, k, mu, v) -> np.ndarray:
    """b_j = J_j k_j mu_j |v_j|^(mu_j - 1), N m per rad/s (module docstring)."""
    mu = np.asarray(mu, dtype=float)
    return (np.asarray(inertia, dtype=float) * np.asarray(k, dtype=float) * mu
            * np.abs(np.asarray(v, dtype=float)) ** (mu - 1.0))


def feedthrough_gain_matrix(mass_matrix, inertia, k, mu, v, period_s,
                            joints: Sequence[int] = ESTIMATED_JOINTS) -> np.ndarray:
    """G = T (M^-1)_EE diag(J k mu |v|^(mu-1)) (module docstring); one row per joint of ``joints``.

    ``inertia``, ``k``, ``mu``, ``v``: per joint of ``joints`` (kg m^2, Table
    B.5's gain and exponent, rad/s); ``period_s``: the servo period T.
    """
    return period_s * _block(mass_matrix, joints) * _feedback_gains(inertia, k, mu, v)[None, :]


def _eigenvalues(mass_matrix, inertia, k, mu, v, period_s, joints) -> np.ndarray:
    """G's eigenvalues (ascending, clipped at 0), from the similar symmetric T B^(1/2) (M^-1)_EE B^(1/2).

    A stack of mass matrices with one row of ``v`` each gives a stack of eigenvalues.
    """
    root = np.sqrt(_feedback_gains(inertia, k, mu, v))
    symmetric = period_s * root[..., :, None] * _block(mass_matrix, joints) * root[..., None, :]
    return np.maximum(np.linalg.eigvalsh(0.5 * (symmetric + np.swapaxes(symmetric, -1, -2))), 0.0)


def feedthrough_loop_gain(mass_matrix, inertia, k, mu, v, period_s,
                          joints: Sequence[int] = ESTIMATED_JOINTS) -> float:
    """rho: the largest eigenvalue of :func:`feedthrough_gain_matrix` (real, >= 0); above 1 the loop grows."""
    return float(_eigenvalues(mass_matrix, inertia, k, mu, v, period_s, joints)[-1])


def feedthrough_growth_per_period(mass_matrix, inertia, k, mu, v, period_s,
                                  joints: Sequence[int] = ESTIMATED_JOINTS) -> float:
    """The largest |z| of z^2 - z + g = 0 over G's eigenvalues g: a perturbation's growth per period.

    Above 1 the loop grows (exactly when rho > 1). For g > 1/4, |z| = sqrt(g);
    for small g the slow real root (1 + sqrt(1 - 4 g)) / 2 ~ 1 - g leads, so
    a nearly idle joint's mode decays slowly while a fast one rings.
    """
    return float(max(np.sqrt(g) if g > 0.25 else 0.5 * (1.0 + np.sqrt(1.0 - 4.0 * g))
                     for g in _eigenvalues(mass_matrix, inertia, k, mu, v, period_s, joints)))


def loop_gain_along(mass_matrix_of, q, v, inertia, k, mu, period_s,
                    joints: Sequence[int] = ESTIMATED_JOINTS) -> np.ndarray:
    """rho at each sample of a run: ``q``, ``v`` (samples x 6, rad, m for joint 3; rad/s, m/s).

    ``mass_matrix_of(q)``: the arm's M(q) (the plant's, not the controller's
    belief); ``inertia``: the estimators' J (joints of ``joints``). The
    samples' eigenvalue problems are solved as one stack.
    """
    q = np.asarray(q, dtype=float)
    if q.shape[0] == 0:
        return np.zeros(0)
    masses = np.array([mass_matrix_of(qi) for qi in q])
    speeds = np.asarray(v, dtype=float)[:, list(joints)]
    return _eigenvalues(masses, inertia, k, mu, speeds, period_s, joints)[:, -1]


def unit_gain_speeds(mass_matrix, inertia, k, mu, period_s, joints: Sequence[int] = ESTIMATED_JOINTS) -> np.ndarray:
    """Per joint, the speed |v_j| at which that joint's estimator alone reaches g = 1 (rad/s; inf if k = 0).

    Solves k mu |v|^(mu-1) T J (M^-1)_jj = 1 with the other joints at rest;
    for mu = 1 the gain does not depend on the speed (inf below 1, 0 from 1 on).
    """
    mu = np.asarray(mu, dtype=float)
    gain_at_unit_speed = np.asarray(k, dtype=float) * mu * period_s * inertia_ratios(mass_matrix, inertia, joints)
    out = np.full(gain_at_unit_speed.shape, np.inf)
    for j, (c, m) in enumerate(zip(gain_at_unit_speed, mu)):
        if c <= 0.0:
            continue
        if m == 1.0:
            out[j] = np.inf if c < 1.0 else 0.0
        else:
            out[j] = (1.0 / c) ** (1.0 / (m - 1.0))
    return out


@dataclasses.dataclass
class EstimatorLoop:
    """The estimator loop at one pose, for each reading of J (``gains analyse``'s table).

    ``ratios``, ``unit_speeds`` and ``loop_gains``: dicts keyed by the
    reading ("diagonal", "apparent"); ``loop_gains`` at ``speeds`` (rad/s,
    joints 4-6 moving at once).
    """

    joints: tuple
    diagonal: np.ndarray  # diag M, kg m^2
    apparent: np.ndarray  # 1/diag(M^-1), kg m^2
    ratios: dict
    unit_speeds: dict
    speeds: np.ndarray
    loop_gains: dict


def estimator_loop(mass_matrix, k, mu, period_s, speeds, joints: Sequence[int] = ESTIMATED_JOINTS) -> EstimatorLoop:
    """:class:`EstimatorLoop` of a pose's mass matrix, Table B.5's ``k``, ``mu`` and the speeds ``speeds``."""
    index = list(joints)
    inertias = {choice: estimator_inertia(choice, mass_matrix)[index] for choice in ("diagonal", "apparent")}
    speeds = np.abs(np.asarray(speeds, dtype=float))
    return EstimatorLoop(
        joints=tuple(j + 1 for j in index),
        diagonal=inertias["diagonal"],
        apparent=inertias["apparent"],
        ratios={c: inertia_ratios(mass_matrix, J, joints) for c, J in inertias.items()},
        unit_speeds={c: unit_gain_speeds(mass_matrix, J, k, mu, period_s, joints) for c, J in inertias.items()},
        speeds=speeds,
        loop_gains={c: feedthrough_loop_gain(mass_matrix, J, k, mu, speeds, period_s, joints)
                    for c, J in inertias.items()},
    )


def format_estimator_loop(loop: EstimatorLoop, source: str = "") -> str:
    """The estimator-loop table of ``shipcrane gains analyse``."""
    lines = [
        "",
        "Friedland-Park velocity feed-through (Eq. 3.18; gains/estimator_loop.py): the estimate's -J k |v|^mu",
        "term is a velocity feedback applied one period late; loop gain rho = max eig(T (M^-1)_EE diag(J k mu |v|^(mu-1))),",
        "ringing above 1/4, growing above 1. J: 'diagonal' diag M (the default reading), 'apparent' 1/diag(M^-1);",
        "r = J (M^-1)_jj; |v| at g = 1: the joint's speed at which its own loop reaches 1 (others at rest).",
        f"{'joint':>5} {'diag M':>10} {'1/diag(M^-1)':>13} {'r diagonal':>11} {'|v| at g=1 diagonal':>20} "
        f"{'|v| at g=1 apparent':>20} {'speed':>11}",
    ]
    for i, joint in enumerate(loop.joints):
        lines.append(
            f"{joint:>5} {loop.diagonal[i]:>10.1f} {loop.apparent[i]:>13.1f} {loop.ratios['diagonal'][i]:>11.2f} "
            f"{np.degrees(loop.unit_speeds['diagonal'][i]):>14.2f} deg/s "
            f"{np.degrees(loop.unit_speeds['apparent'][i]):>14.2f} deg/s "
            f"{np.degrees(loop.speeds[i]):>5.2f} deg/s"
        )
    lines.append(
        f"rho at these speeds" + (f" ({source})" if source else "") + ": "
        f"diagonal {loop.loop_gains['diagonal']:.3f}, apparent {loop.loop_gains['apparent']:.3f}"
    )
    return "\n".join(lines)
