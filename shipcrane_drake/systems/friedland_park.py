"""Friedland-Park adaptive friction estimation, joints 4-6 (Garretson 2005, Sec. 3.6)."""

from __future__ import annotations

import numpy as np
from numba import njit

from shipcrane_drake.systems._arguments import positive_scalar_argument, scalar_or_vector_argument, vector_argument
from shipcrane_drake.systems._discrete import DiscreteJointController

__all__ = ["FriedlandParkEstimator", "mean_slope_of_power"]


def mean_slope_of_power(v0, v1, mu):
    r"""(|v1|^mu - |v0|^mu) / (v1 - v0), elementwise; mu |v|^(mu-1) sgn(v) if v1 = v0.

    This is the mean of d|v|^mu/dv = mu |v|^(mu-1) sgn(v) over a linear sweep
    of v from v0 to v1 (so the integral of it over one period T is T times
    this value). Near v1 = v0 the difference quotient would cancel; there the
    derivative at the midpoint is used (relative error below 1e-11).
    """
    v0 = np.asarray(v0, dtype=float)
    v1 = np.asarray(v1, dtype=float)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), v0.shape)
    dv = v1 - v0
    scale = np.maximum(np.abs(v0), np.abs(v1))
    near = np.abs(dv) <= 1e-6 * scale
    vm = 0.5 * (v0 + v1)
    with np.errstate(divide="ignore", invalid="ignore"):
        quotient = (np.abs(v1) ** mu - np.abs(v0) ** mu) / np.where(near, 1.0, dv)
        derivative = np.where(vm == 0.0, 0.0,
                              mu * np.abs(vm) ** (mu - 1.0) * np.sign(vm))
    return np.where(near, derivative, quotient)


def _mean_slope_of_power_scalar(v0, v1, mu, power0, power1, power_mid):
    """:func:`mean_slope_of_power` for one joint, on Python floats.

    ``power0``, ``power1``, ``power_mid``: |v0|^mu, |v1|^mu and
    |(v0 + v1)/2|^(mu - 1), computed by the caller with numpy's power (so the
    result is bit for bit the vectorised function's).
    """
    dv = v1 - v0
    if abs(dv) <= 1e-6 * max(abs(v0), abs(v1)):
        vm = 0.5 * (v0 + v1)
        if vm == 0.0:
            return 0.0
        return mu * power_mid * (1.0 if vm > 0.0 else -1.0)
    return (power1 - power0) / dv


def _sign(v: float) -> float:
    """np.sign on a float: 1, -1, 0 (+0.0 for -0.0 too), NaN stays NaN."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else (0.0 if v == 0.0 else v))


class FriedlandParkEstimator(DiscreteJointController):
    r"""Friedland-Park estimator of the Coulomb friction magnitude (Eq. 3.15-3.22).

    Model (Fig. 3.8): J q-ddot = tau_applied - a sgn(q-dot), with the applied
    torque tau_applied = tau_PID + a_hat sgn(q-dot) (Eq. 3.16-3.17). The
    estimate is (per joint, gains k >= 0, mu > 0 of Table B.5, J the effective
    joint inertia)::

        a_hat = z - J k |q-dot|^mu                                  (Eq. 3.18)
        z-dot = k mu |q-dot|^(mu-1) tau_PID sgn(q-dot)              (Eq. 3.20)

    so that e = a - a_hat obeys e-dot = a-dot - k mu |q-dot|^(mu-1) e
    (Eq. 3.22): for a constant a the error decays while the joint moves.

    **Discretisation** (period T). At each update t_k the block samples
    v[k] = v_measured and tau[k] = tau_pid. It integrates Eq. 3.20 over the
    past period [t_{k-1}, t_k] assuming, as in a sampled-data loop, that the
    torque read at t_{k-1} was held over that period (zero-order hold) and
    that v moved linearly between its samples (constant net torque)::

        z[k] = z[k-1] + tau[k-1] k T (|v[k]|^mu - |v[k-1]|^mu) / (v[k] - v[k-1])

    (:func:`mean_slope_of_power`; it becomes k mu |v|^(mu-1) sgn(v) T when
    v[k] = v[k-1]). For the joint model above, with the torques held over the
    period and sgn(v) constant in it, the velocity is indeed linear and this
    is the exact integral, for any mu; a_hat[k] = z[k] - J k |v[k]|^mu then
    changes over the period by exactly h[k] e_applied, where
    h[k] = k T |(|v[k]|^mu - |v[k-1]|^mu)/(v[k] - v[k-1])| (= k mu |v|^(mu-1) T
    for a steady v) and e_applied = a - a_hat is the error of the estimate
    that was applied during the period: Eq. 3.22's decay term integrated
    exactly. In a loop the estimate applied over a period is one or two
    samples old (e[k+1] = e[k] - h e[k-1] or e[k-2]), so h must stay well
    below 1/4 for the decay to follow Eq. 3.22 (the one-sample-old loop turns
    oscillatory at h = 1/4 and is unstable above h = 1, the two-samples-old
    one above h = 0.62); with Table B.5 (k <= 500, mu = 2) and T = 1 ms,
    h = 1/4 is |v| = 0.25 rad/s. For smaller h the digital decay is faster
    than Eq. 3.22's by about 1.5 h^2 per sample in the exponent.

    **On the coupled arm** the same loop runs through the arm's inertia: the
    torque of joint j moves it by (M^-1)_jj, not 1/J, so each joint's h is
    multiplied by r_j = J_j (M^-1)_jj, and the joints couple
    (``gains/estimator_loop.py``: the loop grows once the largest eigenvalue
    of T (M^-1)_EE diag(J k mu |v|^(mu-1)) passes 1). With J = diag M,
    r_4 = 7-15 on the heavy task, which puts joint 4's limit at
    0.07-0.14 rad/s; ``inertia`` = 1/diag(M^-1) makes r = 1 at the pose it
    is computed for (``DiagramConfig.friedland_park_inertia``).

    At rest, sgn(v) of a tiny velocity still applies the full +-a_hat
    (Eq. 3.17 as written; no deadband is applied).

    The exactness needs ``v_measured`` to be the velocity the torques act on
    and ``tau_pid`` the torque held over the following period (true when the
    torque source and the plant are discrete at this period, e.g. a discrete
    MultibodyPlant). A lagged velocity (such as the Eq. 2.10 filter output)
    or a torque read one period late adds an O(T) or O(lag) error.

    **Start.** The first update takes its samples as the previous ones and
    sets z = a_hat0 + J k |v|^mu (a_hat0 = 0, or the value of
    :meth:`set_initial_estimate`), so the estimate starts at a_hat0 whatever
    the initial velocity.

    **Contact mode (Sec. 3.7).** Input ``contact_mode`` (optional, 1 value,
    >= 0.5 means contact; unconnected means 0) deactivates the adaptation:
    a_hat is frozen (z is not integrated). With the optional input
    ``friction_feedforward`` (a fitted friction model, signed, N m)
    connected, the ``friction_estimate`` output becomes ff + b, where b is
    set on entry so that the output does not jump (b = previous output - ff)
    and then decays as exp(-t / ``handover_time_constant_s``); without it the
    output stays a_hat_frozen sgn(v). On leaving contact the adaptation
    resumes from the value being output (a_hat = (ff + b) sgn(v) if a
    feed-forward was used and v != 0, else the frozen a_hat) by resetting
    z = a_hat + J k |v|^mu, so neither switch makes a jump.
    ``friction_magnitude`` shows the frozen a_hat during contact.

    Input ports (n = len(k); 3 for joints 4-6):
        v_measured (n): joint velocity, rad/s
        tau_pid (n): the PID torque of Eq. 3.20 (without the friction
            compensation, gravity or ship-motion feed-forward), N m
        friction_feedforward (n, optional): fitted friction model, N m
        contact_mode (1, optional): >= 0.5 freezes the adaptation
    Output ports (state outputs, held between updates):
        friction_magnitude (n): a_hat, N m
        friction_estimate (n): a_hat sgn(v), the Eq. 3.17 compensation to add
            to the commanded torque, N m

    Args:
        k: Table B.5 gain, n values, finite and >= 0 (k = 0: no adaptation).
        mu: Table B.5 exponent, n values, finite and > 0.
        inertia: effective joint inertia J, n values > 0, kg m^2 (the
            diagram passes diag M(q0), or 1/diag(M^-1(q0)) with
            ``friedland_park_inertia: apparent``).
        period: sampling period T, s (> 0, finite).
        handover_time_constant_s: decay time of the contact-mode hand-over
            offset, s, scalar or n values in (0, inf] (inf: hold). The
            default, 0.1 s, is this module's choice (not the thesis's).
    """

    def __init__(self, k, mu, inertia, period, *, handover_time_constant_s=0.1):
        super().__init__()
        self._k = vector_argument("k", k)
        n = self._k.size
        self._mu = vector_argument("mu", mu, n, size_from="k", positive=True)
        self._inertia = vector_argument("inertia", inertia, n, size_from="k", positive=True)
        period = positive_scalar_argument("period", period)
        tau_b = scalar_or_vector_argument("handover_time_constant_s",
                                          handover_time_constant_s, n, size_from="k",
                                          allow_inf=True, positive=True)
        self._handover_decay = np.exp(-period / tau_b)

        # Discrete state: friction_estimate (the output group, a Drake state
        # output port) and the internal group: a_hat (n) | z (n) | v_prev (n)
        # | tau_prev (n) | offset (n) | [started, contact at the last update].
        (self._a_hat_slice, self._z_slice, self._v_prev_slice, self._tau_prev_slice,
         self._offset_slice, _) = self._declare_state(n, period, [n] * 5, flags=2)

        self._v = self.DeclareVectorInputPort("v_measured", n)
        self._tau = self.DeclareVectorInputPort("tau_pid", n)
        self._declare_contact_mode_inputs()
        self._declare_internal_output("friction_magnitude", self._a_hat_slice)
        self.DeclareStateOutputPort("friction_estimate", self._output_index)
        self._declare_update()

        # Plain-float constants of the update, per joint: (J k, k, mu) and the
        # hand-over decay.
        self._joint_constants = tuple(zip(
            (self._inertia * self._k).tolist(), self._k.tolist(), self._mu.tolist()))
        self._decay_list = self._handover_decay.tolist()
        self._params = np.ascontiguousarray(np.vstack([self._inertia * self._k, self._k, self._mu]))
        self._zeros_array = np.zeros(n)

    @property
    def inertia(self) -> np.ndarray:
        """The J of Eq. 3.18, per joint, kg m^2 (a copy)."""
        return self._inertia.copy()

    def _w(self, v):
        """J k |v|^mu, the Eq. 3.18 term."""
        return self._inertia * self._k * np.abs(v) ** self._mu

    def set_initial_estimate(self, context, a_hat, v=None) -> None:
        """Start the estimate at ``a_hat`` (N m); z follows at the first update.

        ``v``: the initial joint velocity (rad/s), if known; the
        ``friction_estimate`` output before the first update is then
        a_hat sgn(v) (else 0). ``context``: this system's or a root context
        containing it.
        """
        a_hat = vector_argument("a_hat", a_hat, self._n, nonnegative=False)
        sign = np.zeros(self._n) if v is None else np.sign(
            vector_argument("v", v, self._n, nonnegative=False))
        context = self._own_context(context)
        internal = context.get_discrete_state(self._internal_index).value().copy()
        internal[self._a_hat_slice] = a_hat
        internal[5 * self._n:] = [0.0, 0.0]
        context.SetDiscreteState(self._internal_index, internal)
        context.SetDiscreteState(self._output_index, a_hat * sign)

    # ---- the update ---------------------------------------------------------
    def _update(self, context, discrete_state):
        n = self._n
        has_ff, ff, contact = self._read_contact_mode(context)
        v = self._v.Eval(context)
        if not contact:
            # Adapting (Eq. 3.18-3.20): one kernel, reading the internal state
            # from the update buffer (pre-filled with it) and overwriting it.
            estimate, internal = self._update_buffers(discrete_state)
            _friedland_park_step(
                v, self._tau.Eval(context), internal, self._params, self._period, has_ff,
                np.asarray(ff, dtype=float) if has_ff else self._zeros_array,
                estimate, internal,
            )
            return
        # Contact mode (Sec. 3.7), plain floats.
        x = self._internal_state(context).tolist()
        a_hat = x[self._a_hat_slice]
        z = x[self._z_slice]
        offset = x[self._offset_slice]
        started, contact_prev = x[5 * n] > 0.5, x[5 * n + 1] > 0.5
        v = v.tolist()
        tau = self._tau.Eval(context).tolist()
        sign = [_sign(vj) for vj in v]
        # a_hat frozen; z is recomputed from it on leaving contact.
        if has_ff:
            if not contact_prev:
                if started:
                    estimate_prev = context.get_discrete_state(self._output_slot).value().tolist()
                else:
                    estimate_prev = self._zeros
                offset = [e - f for e, f in zip(estimate_prev, ff)]
            else:
                offset = [b * decay for b, decay in zip(offset, self._decay_list)]
            estimate = [f + b for f, b in zip(ff, offset)]
        else:
            estimate = [a * s for a, s in zip(a_hat, sign)]

        discrete_state.set_value(self._output_slot, np.array(estimate))
        discrete_state.set_value(self._internal_slot, np.array(
            a_hat + z + v + tau + offset + [1.0, float(contact)]))


@njit(cache=True, error_model="numpy")
def _friedland_park_step(v, tau, x, params, T, has_ff, ff, estimate, new):  # pragma: no cover - compiled
    """One adapting period of Eq. 3.18-3.20 (the class docstring's discrete form).

    ``x`` / ``new``: internal state before / after (a_hat | z | v_prev |
    tau_prev | offset | [started, contact at the last update]); ``estimate``:
    the new a_hat sgn(v) (Eq. 3.17). ``params`` rows: J k, k, mu.
    ``has_ff``, ``ff``: a friction feed-forward is connected, its values
    (read only on leaving contact, to resume from the compensation being
    output). Scalar float64 arithmetic in the Python form's order. The powers
    |v|^mu are the C library's pow (numba's ``**`` on floats): numpy's power
    equals it bit for bit on x86-64 without AVX-512 (tests/test_fast_paths.py
    checks the kernel against ``math.pow``); where numpy uses its AVX-512
    SVML pow the two may differ in the last bit, which the mean slope's
    difference quotient amplifies, and this kernel keeps the C library's.
    """
    n = v.shape[0]
    started = x[5 * n] > 0.5
    contact_prev = x[5 * n + 1] > 0.5
    for j in range(n):
        vj = v[j]
        sign = 1.0 if vj > 0.0 else (-1.0 if vj < 0.0 else (0.0 if vj == 0.0 else vj))
        mu = params[2, j]
        power = abs(vj) ** mu
        w = params[0, j] * power
        if not started:
            zj = x[j] + w
        elif contact_prev:
            # Leaving contact: resume from the compensation being output.
            if has_ff and sign != 0.0:
                a = (ff[j] + x[4 * n + j]) * sign
            else:
                a = x[j]
            zj = a + w
        else:
            v0 = x[2 * n + j]
            dv = vj - v0
            if abs(dv) <= 1e-6 * max(abs(v0), abs(vj)):
                vm = 0.5 * (v0 + vj)
                if vm == 0.0:
                    slope = 0.0
                else:
                    slope = mu * abs(vm) ** (mu - 1.0) * (1.0 if vm > 0.0 else -1.0)
            else:
                slope = (power - abs(v0) ** mu) / dv
            zj = x[n + j] + x[3 * n + j] * params[1, j] * T * slope
        a_hat = zj - w
        estimate[j] = a_hat * sign
        new[j] = a_hat
        new[n + j] = zj
        new[2 * n + j] = vj
        new[3 * n + j] = tau[j]
        new[4 * n + j] = x[4 * n + j]
    new[5 * n] = 1.0
    new[5 * n + 1] = 0.0
