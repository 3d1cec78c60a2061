"""The joint PID controller of Garretson (2005), Sec. 2.4.1, as a digital system.

The control law is Eq. 2.11, with the "low-pass derivative" of Eq. 2.10
applied to both the desired and the measured joint positions, and the
integral anti-windup of Eq. 2.12 (limits of Table B.3 on K_I * integral).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shipcrane_drake.systems._arguments import positive_scalar_argument, vector_argument
from shipcrane_drake.systems._discrete import DiscreteJointController

__all__ = ["JointPidController"]


class JointPidController(DiscreteJointController):
    r"""Modified PID of Eq. 2.11 with the Eq. 2.10 filter and Eq. 2.12 anti-windup.

    Continuous law (Laplace domain, per joint, e = q_desired - q_measured)::

        tau_PID = Kp e + KI (1/s) e + KD1 F(s) q_desired - KD2 F(s) q_measured
        F(s)    = a s / (s + a),  a = filter_pole_rad_s          (Eq. 2.10)

    which is Eq. 2.11 rearranged (KD1 F(s)(q_d - q_m) + (KD1 - KD2) F(s) q_m).
    The integral term obeys Eq. 2.12: with I = KI * integral(e), I is frozen
    when I = +S and e > 0 or I = -S and e < 0; it never leaves [-S, S].

    **Discretisation** (period T, samples q[k] = q(kT)). All of it is the
    exact discretisation for an input that is *linear between samples*
    (first-order / "triangle" hold, the interpolation ``scipy.signal.lsim``
    uses), so for ramps the samples equal the continuous response exactly:

    * derivative filter (ramp-invariant form of a s/(s+a)): the filtered
      velocity is a first-order lag of the slope, and the slope is constant
      over each interval, so with phi = exp(-a T)::

          v[k] = phi v[k-1] + (1 - phi) (q[k] - q[k-1]) / T

      (The zero-order-hold discretisation would instead read a ramp's
      velocity too high by a T / (1 - exp(-a T)), 5 % at 1 ms.) A sampled
      step is read as a ramp over the preceding period: v jumps to
      (1 - phi)/T per unit step instead of a, then decays as exp(-a t).
    * integral (trapezoidal rule, exact for e linear over the period), then
      Eq. 2.12 as a clamp::

          I[k] = clip(I[k-1] + KI T (e[k-1] + e[k]) / 2,  -S, +S)

      Clamping is Eq. 2.12's rule in discrete time: at +S a positive error
      leaves I at +S (frozen), a negative one unwinds it at once; an
      increment that would cross the limit stops at it, so a sustained
      error holds KI * integral at exactly S.
    * output: tau[k] = Kp e[k] + I[k] + KD1 vd[k] - KD2 vm[k].

    The update runs at t = kT (periodic discrete update, offset 0) on the
    inputs sampled at that instant; the outputs are the stored results
    (state outputs, no direct feedthrough), held until the next update.

    **Start.** On its first update the controller takes the sampled
    positions as the previous samples (zero filtered velocity, no integral
    step), so starting at rest gives no derivative kick even from a default
    context. :meth:`set_initial_state` sets the same explicitly (and any
    initial velocity or integral torque).

    Input ports (n = len(kp); n = 6 for the arm):
        q_desired  (n): desired joint positions, rad (m for the prismatic joint 3)
        q_measured (n): measured joint positions, rad (m)
    Output ports:
        tau_pid         (n): Eq. 2.11 effort, N m (N for joint 3)
        v_filtered      (n): Eq. 2.10 filtered velocity of q_measured, rad/s (m/s)
        integral_torque (n): KI * integral(e), the Eq. 2.12-limited term, N m (N)
        v_desired_filtered (n): Eq. 2.10 filtered velocity of q_desired, rad/s (m/s)

    Args:
        kp, ki, kd1, kd2: gains, n values each, finite and >= 0 (Tables B.1/B.2;
            N m/rad, N m/(rad s), N m s/rad; per metre for joint 3).
        integral_limit: S of Eq. 2.12, n values >= 0 (Table B.3); +inf means
            no limit.
        filter_pole_rad_s: a of Eq. 2.10 (> 0, finite), rad/s.
        period_s: sampling period T (> 0, finite), s.
    """

    def __init__(self, kp, ki, kd1, kd2, integral_limit, filter_pole_rad_s, period_s):
        super().__init__()
        self._kp = vector_argument("kp", kp)
        n = self._kp.size
        self._ki = vector_argument("ki", ki, n, size_from="kp")
        self._kd1 = vector_argument("kd1", kd1, n, size_from="kp")
        self._kd2 = vector_argument("kd2", kd2, n, size_from="kp")
        self._limit = vector_argument(
            "integral_limit", integral_limit, n, size_from="kp", allow_inf=True
        )
        self._pole = positive_scalar_argument("filter_pole_rad_s", filter_pole_rad_s)
        period_s = positive_scalar_argument("period_s", period_s)
        self._phi = math.exp(-self._pole * period_s)

        # Discrete state: tau_pid (the output group, a Drake state output
        # port) and the internal group (one read and two writes per update).
        # internal: vd (n) | vm (n) | qd_prev (n) | qm_prev (n) | integral (n) |
        # started (0: no sample taken yet).
        (self._vd_slice, self._vm_slice, self._qd_prev_slice, self._qm_prev_slice,
         self._integral_slice, started) = self._declare_state(n, period_s, [n] * 5, flags=1)
        self._started_offset = started.start

        self._q_desired = self.DeclareVectorInputPort("q_desired", n)
        self._q_measured = self.DeclareVectorInputPort("q_measured", n)
        self.DeclareStateOutputPort("tau_pid", self._output_index)
        self._declare_internal_output("v_filtered", self._vm_slice)
        self._declare_internal_output("integral_torque", self._integral_slice)
        self._declare_internal_output("v_desired_filtered", self._vd_slice)
        self._declare_update()

        # The update's constants, one row each (ki T / 2 evaluated as (ki * T) * 0.5).
        self._params = np.ascontiguousarray(np.vstack(
            [self._kp, (self._ki * self._period) * 0.5, self._kd1, self._kd2, self._limit]))

    def gains(self):
        """(kp, ki, kd1, kd2, integral_limit) as copies."""
        return (self._kp.copy(), self._ki.copy(), self._kd1.copy(), self._kd2.copy(),
                self._limit.copy())

    # ---- state helpers ----------------------------------------------------
    def set_initial_state(
        self,
        context,
        q_measured,
        q_desired=None,
        v_measured=None,
        v_desired=None,
        integral_torque=None,
    ) -> None:
        """The state just before the first update, for a start at these values.

        ``q_measured`` (and ``q_desired``, default equal) are the positions at
        t = 0, ``v_measured`` / ``v_desired`` the filtered velocities (default
        0: at rest, so no derivative kick). The previous samples are set to
        q - v T, as if the joint had been moving at v, so the update at t = 0
        keeps v. The integral term starts at ``integral_torque`` (default 0,
        clamped to +-S), and the stored output is made consistent
        (Kp e + I + KD1 vd - KD2 vm). ``context`` may be this system's context
        or a diagram context that contains it.
        """
        n = self._n
        qm = vector_argument("q_measured", q_measured, n, nonnegative=False)
        qd = qm if q_desired is None else vector_argument(
            "q_desired", q_desired, n, nonnegative=False)
        vm = np.zeros(n) if v_measured is None else vector_argument(
            "v_measured", v_measured, n, nonnegative=False)
        vd = np.zeros(n) if v_desired is None else vector_argument(
            "v_desired", v_desired, n, nonnegative=False)
        integral = np.zeros(n) if integral_torque is None else vector_argument(
            "integral_torque", integral_torque, n, nonnegative=False)
        integral = np.clip(integral, -self._limit, self._limit)
        context = self._own_context(context)
        internal = np.concatenate(
            [vd, vm, qd - vd * self._period, qm - vm * self._period, integral, [1.0]]
        )
        context.SetDiscreteState(self._internal_index, internal)
        context.SetDiscreteState(
            self._output_index, self._kp * (qd - qm) + integral + self._kd1 * vd - self._kd2 * vm
        )

    # ---- the update ----------------------------------------------------------
    def _update(self, context, discrete_state):
        # Read once, written in place: the kernel reads the internal state from
        # the update buffer (pre-filled with it) and overwrites it.
        tau, internal = self._update_buffers(discrete_state)
        _pid_step(
            self._q_desired.Eval(context),
            self._q_measured.Eval(context),
            internal,
            self._params,
            self._phi,
            self._period,
            tau,
            internal,
        )


@njit(cache=True, error_model="numpy")
def _pid_step(qd, qm, x, params, phi, T, tau, new):  # pragma: no cover - compiled
    """One period of Eq. 2.10-2.12 for n joints (the class docstring's discrete law).

    ``x`` / ``new``: internal state before / after (vd | vm | qd_prev | qm_prev
    | integral | started, n values each, then one flag); ``tau``: the new
    output. ``params`` rows: kp, ki T / 2, kd1, kd2, S (Eq. 2.12's limit).
    Scalar float64 arithmetic in the numpy form's order, so the result is
    bit for bit that of the docstring's equations evaluated in Python.
    """
    n = qd.shape[0]
    started = x[5 * n] > 0.5
    one_minus_phi = 1.0 - phi
    for j in range(n):
        kp, ki_half_T, kd1, kd2, limit = params[0, j], params[1, j], params[2, j], params[3, j], params[4, j]
        qdj, qmj = qd[j], qm[j]
        if started:
            qd_prev, qm_prev = x[2 * n + j], x[3 * n + j]
            e = qdj - qmj
            vd = phi * x[j] + one_minus_phi * (qdj - qd_prev) / T
            vm = phi * x[n + j] + one_minus_phi * (qmj - qm_prev) / T
            integral = x[4 * n + j] + ki_half_T * ((qd_prev - qm_prev) + e)
            if integral < -limit:
                integral = -limit
            elif integral > limit:
                integral = limit
            tau[j] = kp * e + integral + kd1 * vd - kd2 * vm
            new[j], new[n + j], new[4 * n + j] = vd, vm, integral
        else:
            # First sample: taken as the previous one (no derivative kick).
            tau[j] = kp * (qdj - qmj) + x[4 * n + j] + kd1 * x[j] - kd2 * x[n + j]
            new[j], new[n + j], new[4 * n + j] = x[j], x[n + j], x[4 * n + j]
        new[2 * n + j] = qdj
        new[3 * n + j] = qmj
    new[5 * n] = 1.0
