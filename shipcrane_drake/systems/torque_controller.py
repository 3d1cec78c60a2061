"""Load-cell torque control of joints 1-3 (Garretson 2005, Sec. 3.5, Table B.4)."""

from __future__ import annotations

import numpy as np
from numba import njit

from shipcrane_drake.systems._arguments import (
    bool_argument,
    positive_scalar_argument,
    scalar_or_vector_argument,
    vector_argument,
)
from shipcrane_drake.systems._discrete import DiscreteJointController

__all__ = ["TorqueController"]


class TorqueController(DiscreteJointController):
    r"""PI torque loops on the load cells of joints 1-3 (Eq. 3.11-3.14), digital.

    **The analogue loop (Fig. 3.5/3.6).** Per joint, at the motor shaft:
    the desired motor torque is tau_d / N (N = ``joint_ratio``, joint effort
    per motor torque); the load cell gives the delivered torque
    tau_meas = F_lc / rho (rho = ``screw_ratio`` = 2 pi r / L, Eq. 3.11), and
    Eq. 3.12 says tau_meas = tau_motor - tau_friction. The PI law Eq. 3.13,
    tau_motor = (Kp + Ki/s)(tau_d/N - tau_meas), closed around this gives
    Eq. 3.14, tau_meas/tau_d(motor side) = (Kp s + Ki)/((Kp+1) s + Ki), and
    rejects friction as -s/((Kp+1)s + Ki). In the analogue loop the load cell
    sits in an algebraic loop with the command.

    **Why not the naive digital PI.** Sampling the load cell and applying
    Eq. 3.13 to it puts a one-sample delay into that algebraic loop:
    tau[k] = Kp (tau_d - tau[k-1] + ...) has a pole at z = -Kp, unstable
    for the Kp = 2 of Table B.4.

    **The exact closed-loop digital form used here.** The controller knows
    the command it issued. From the latest load-cell sample F[k], which
    reflects the command issued ``load_cell_delay_samples`` = d periods
    earlier, it measures the friction (Eq. 3.12 solved for tau_friction)::

        f_hat[k] = tau_motor[k-d] - F[k] / rho                 (output port)

    (positive when friction takes torque away from a positive command: the
    negative of a signed friction torque added to the motor torque).

    It then predicts the torque the new command will deliver,
    tau_meas[k] = tau_motor[k] - f_hat[k], and solves Eq. 3.13 implicitly for
    the new command, discretised by backward Euler (s -> (1 - z^-1)/T),
    with I the integral term (motor N m)::

        dtau[k]  = tau_d[k]/N - tau_meas[k] = tau_d[k]/N + f_hat[k] - tau_motor[k]
        I[k]     = I[k-1] + Ki T dtau[k]
        tau_motor[k] = Kp dtau[k] + I[k]
        =>  tau_motor[k] = (G (tau_d[k]/N + f_hat[k]) + I[k-1]) / (1 + G),
            G = Kp + Ki T.

    Without friction f_hat = 0 and the loop is Eq. 3.14 discretised by
    backward Euler: tau_meas/tau_d = (Kp (1 - z^-1) + Ki T) /
    ((Kp + 1)(1 - z^-1) + Ki T), one real pole at (Kp+1)/(Kp+1+Ki T), inside
    (0, 1) for all Kp, Ki >= 0. A unit step gives
    1 - p^k / (1 + G) against the continuous 1 - exp(-Ki t/(Kp+1))/(Kp+1);
    the difference is first order in T (at most about Ki T/(Kp+1)^2, 1.1 %
    at 1 ms with Table B.4). A constant friction is rejected as the
    continuous loop's -s/((Kp+1)s + Ki), backward-Euler discretised, after
    the d-sample measurement delay.

    **Timing.** d = 1 (default) is right when the load-cell signal at t_k is
    computed from the command being applied at t_k (e.g. a feedthrough
    transmission/friction block between this controller and the plant).
    d = 2 fits a load cell that is a sampled output of a discrete plant
    updated at the same period (the force of the step t_{k-1} -> t_k, caused
    by the command issued at t_{k-2}). If d is set too small, the command
    changes of the last periods leak into f_hat (f_hat = f + tau[k-1] -
    tau[k-2] for d = 1 against a true delay of 2): the loop still converges
    (checked for true delays 2 and 3 with Table B.4 at 1 ms) but rings
    (unit step: peak 1.15 after 2 ms, oscillating for some 20 ms, instead
    of the smooth first-order Eq. 3.14). If d is set too LARGE the loop is unstable
    (d = 2 against a true delay of 1 diverges), so when in doubt use the
    smaller value. Until d commands have been issued (or
    :meth:`set_initial_state` was called) f_hat is taken as 0.

    **Friction compensation off** (``enabled=False``): tau_motor =
    tau_d / N, open loop, whatever the contact/feed-forward inputs; f_hat is
    still measured and output.

    **Feed-forward / contact mode (Sec. 3.7).** Input ``contact_mode``
    (optional, 1 value; >= 0.5 means contact, unconnected means 0). In
    contact mode the load-cell feedback is not used for the command:

        tau_motor[k] = tau_d[k]/N + ff[k] + b[k]

    with ff the optional ``friction_feedforward`` input (a fitted friction
    model, motor-side N m; unconnected means 0) and b an offset set on
    entering contact so that the friction compensation tau_motor - tau_d/N
    does not jump (b = (tau_motor - tau_d/N)[k-1] - ff[k]). With ff connected
    b then decays as exp(-t / ``handover_time_constant_s``), handing over to
    the model smoothly; with ff unconnected b is held, i.e. the last
    compensation is frozen. Meanwhile the PI integral is back-calculated
    every sample, I[k] = tau_motor[k] - Kp dtau[k] (the PI's own relation),
    so on leaving contact the PI resumes from the current command without a
    jump (bumpless both ways; needs Ki > 0, with Ki = 0 the P law has no
    memory and I is kept at 0).

    Input ports (n = len(kp); 3 for joints 1-3):
        tau_desired (n): desired joint effort, N m (joints 1-2), N (joint 3)
        load_cell_force (n): load-cell (screw) force, N
        friction_feedforward (n, optional): motor-side friction model, N m
        contact_mode (1, optional): >= 0.5 selects the feed-forward mode
    Output ports (state outputs, held between updates):
        tau_motor (n): motor-shaft torque command, N m
        tau_friction_measured (n): f_hat, the motor-side friction the load
            cells reveal (Eq. 3.12), N m

    Args:
        kp, ki: Table B.4 gains, n values, finite and >= 0 (dimensionless;
            1/s for ki).
        joint_ratio: N, joint effort per motor torque, n values > 0
            (``Arm.friction.transmission.joint_ratio()``).
        screw_ratio: rho = 2 pi r / L, screw force per motor torque, 1/m, n
            values > 0 (``...transmission.screw_ratio()``).
        period_s: sampling period T, s (> 0, finite).
        enabled: friction compensation on (True) or open loop (False).
        load_cell_delay_samples: d, an integer >= 1 (see Timing).
        handover_time_constant_s: decay time of the hand-over offset b, s,
            scalar or n values in (0, inf] (inf: hold); default (Kp+1)/Ki,
            the torque loop's own closed-loop time constant.
    """

    def __init__(
        self,
        kp,
        ki,
        joint_ratio,
        screw_ratio,
        period_s,
        enabled=True,
        *,
        load_cell_delay_samples=1,
        handover_time_constant_s=None,
    ):
        super().__init__()
        self._kp = vector_argument("kp", kp)
        n = self._kp.size
        self._ki = vector_argument("ki", ki, n, size_from="kp")
        self._joint_ratio = vector_argument(
            "joint_ratio", joint_ratio, n, size_from="kp", positive=True)
        self._screw_ratio = vector_argument(
            "screw_ratio", screw_ratio, n, size_from="kp", positive=True)
        period_s = positive_scalar_argument("period_s", period_s)
        self._enabled = bool_argument("enabled", enabled)
        if (isinstance(load_cell_delay_samples, bool)
                or not isinstance(load_cell_delay_samples, (int, np.integer))
                or load_cell_delay_samples < 1):
            raise ValueError(
                "load_cell_delay_samples: expected an integer >= 1, got "
                f"{load_cell_delay_samples!r}")
        self._delay = int(load_cell_delay_samples)
        if handover_time_constant_s is None:
            safe_ki = np.where(self._ki > 0, self._ki, 1.0)
            tau_b = np.where(self._ki > 0, (self._kp + 1.0) / safe_ki, np.inf)
        else:
            tau_b = scalar_or_vector_argument(
                "handover_time_constant_s", handover_time_constant_s, n,
                size_from="kp", allow_inf=True, positive=True)
        self._handover_decay = np.exp(-period_s / tau_b)
        self._gain = self._kp + self._ki * period_s  # G of the docstring

        d = self._delay
        # Discrete state: tau_motor (the output group, a Drake state output
        # port) and the internal group: friction (n) | integral (n) | command
        # history (n d, newest first) | previous tau_d / N (n) | hand-over
        # offset (n) | [number of valid history samples, contact mode at the
        # last update, started].
        (self._friction_slice, self._integral_slice, self._history_slice, self._tau_dm_prev_slice,
         self._offset_slice, self._flags_slice) = self._declare_state(n, period_s, [n, n, n * d, n, n], flags=3)

        self._tau_desired = self.DeclareVectorInputPort("tau_desired", n)
        self._load_cell = self.DeclareVectorInputPort("load_cell_force", n)
        self._declare_contact_mode_inputs()
        self.DeclareStateOutputPort("tau_motor", self._output_index)
        self._declare_internal_output("tau_friction_measured", self._friction_slice)
        self._declare_update()

        # Plain-float constants of the update (the numpy forms' values:
        # 1 + G, Ki T, hand-over decay; per joint).
        self._joint_ratio_list = self._joint_ratio.tolist()
        self._screw_ratio_list = self._screw_ratio.tolist()
        self._pi_constants = tuple(zip(
            self._gain.tolist(), (1.0 + self._gain).tolist(), (self._ki * self._period).tolist()))
        self._kp_list = self._kp.tolist()
        self._params = np.ascontiguousarray(np.vstack(
            [self._joint_ratio, self._screw_ratio, self._gain, 1.0 + self._gain, self._ki * self._period]))
        self._ki_positive = (self._ki > 0).tolist()
        self._decay_list = self._handover_decay.tolist()

    # ---- properties -------------------------------------------------------
    @property
    def enabled(self) -> bool:
        return self._enabled

    @property
    def load_cell_delay_samples(self) -> int:
        return self._delay

    def closed_loop_pole(self) -> np.ndarray:
        """z-plane pole of the digital loop, (Kp+1)/(Kp+1+Ki T), per joint."""
        return (self._kp + 1.0) / (self._kp + 1.0 + self._ki * self._period)

    # ---- state helpers ----------------------------------------------------
    def set_initial_state(self, context, tau_desired, tau_motor=None) -> None:
        """Start in steady state at the desired JOINT effort ``tau_desired``.

        ``tau_desired``: joint side, like the input port (N m for joints 1-2,
        N for joint 3). ``tau_motor``: the motor command to start from (motor
        N m), default tau_desired / N (no friction compensation yet). The
        command history is filled with tau_motor (so the first friction
        measurement is valid), the PI integral is set to the steady state that
        holds it (I = tau_motor for Ki > 0), and the previous desired motor
        torque to tau_desired / N. ``context``: this system's or a root
        context containing it.
        """
        n = self._n
        tau_dm = vector_argument("tau_desired", tau_desired, n,
                                 nonnegative=False) / self._joint_ratio
        tau = tau_dm if tau_motor is None else vector_argument(
            "tau_motor", tau_motor, n, nonnegative=False)
        context = self._own_context(context)
        context.SetDiscreteState(self._output_index, tau)
        context.SetDiscreteState(self._internal_index, np.concatenate([
            np.zeros(n),  # friction
            np.where(self._ki > 0, tau, 0.0),  # integral
            np.tile(tau, self._delay),  # history
            tau_dm,
            np.zeros(n),  # offset
            [float(self._delay), 0.0, 1.0],
        ]))

    # ---- the update ---------------------------------------------------------
    def _update(self, context, discrete_state):
        has_ff, ff, contact = self._read_contact_mode(context)
        if not contact:
            # The loop of every sample out of contact (or open loop): one kernel,
            # written in place into the update buffers.
            tau, internal = self._update_buffers(discrete_state)  # internal: pre-filled with the state
            _torque_step(
                self._tau_desired.Eval(context),
                self._load_cell.Eval(context),
                internal,
                self._params,
                self._delay,
                self._enabled,
                tau,
                internal,
            )
            return
        # Contact mode (Sec. 3.7): plain floats, the same operations in the
        # same order as the class docstring's equations.
        n, d = self._n, self._delay
        x = context.get_discrete_state(self._internal_slot).value().tolist()
        history = x[self._history_slice]
        tau_dm_prev = x[self._tau_dm_prev_slice]
        offset = x[self._offset_slice]
        valid, contact_prev, started = x[self._flags_slice]
        contact_prev = contact_prev > 0.5
        started = started > 0.5

        tau_dm = [t / ratio for t, ratio in zip(
            self._tau_desired.Eval(context).tolist(), self._joint_ratio_list)]
        load_cell = self._load_cell.Eval(context).tolist()
        if valid >= d:
            oldest = history[(d - 1) * n:]
            friction = [h - f / rho for h, f, rho in zip(oldest, load_cell, self._screw_ratio_list)]
        else:
            friction = self._zeros

        if not self._enabled:
            tau = tau_dm
            integral = x[self._integral_slice]
        else:
            if not contact_prev:
                if started:
                    tau_prev = context.get_discrete_state(self._output_slot).value().tolist()
                    offset = [(a - b) - f for a, b, f in zip(tau_prev, tau_dm_prev, ff)]
                else:
                    offset = self._zeros
            elif has_ff:
                offset = [b * decay for b, decay in zip(offset, self._decay_list)]
            tau = [t + f + b for t, f, b in zip(tau_dm, ff, offset)]
            # Back-calculation: the PI state that would give this command.
            integral = [
                (t - kp * (r + f - t)) if positive else 0.0
                for t, kp, r, f, positive in zip(tau, self._kp_list, tau_dm, friction, self._ki_positive)
            ]

        discrete_state.set_value(self._output_slot, np.array(tau))
        discrete_state.set_value(self._internal_slot, np.array(
            friction + integral + tau + history[: (d - 1) * n] + tau_dm + offset
            + [min(valid + 1.0, float(d)), float(contact), 1.0]))


@njit(cache=True, error_model="numpy")
def _torque_step(tau_desired, load_cell, x, params, d, enabled, tau, new):  # pragma: no cover - compiled
    """One period out of contact: Eq. 3.12's friction measurement, then the PI
    law of Eq. 3.13 solved for the new command (the class docstring's form).

    ``x`` / ``new``: internal state before / after (friction | integral |
    command history, d x n newest first | tau_d / N | hand-over offset |
    [valid samples, contact, started]); ``tau``: the new motor command.
    ``params`` rows: N (joint_ratio), rho (screw_ratio), G, 1 + G, Ki T.
    Scalar float64 arithmetic in the Python form's order (bit for bit).
    """
    n = tau_desired.shape[0]
    history = 2 * n
    tau_dm_prev = history + n * d
    offset = tau_dm_prev + n
    flags = offset + n
    valid = x[flags]
    for j in range(n):
        tau_dm = tau_desired[j] / params[0, j]
        if valid >= d:
            friction = x[history + (d - 1) * n + j] - load_cell[j] / params[1, j]
        else:
            friction = 0.0
        integral = x[n + j]
        if enabled:
            reference = tau_dm + friction
            tau_j = (params[2, j] * reference + integral) / params[3, j]
            integral = integral + params[4, j] * (reference - tau_j)
        else:
            tau_j = tau_dm
        tau[j] = tau_j
        new[j] = friction
        new[n + j] = integral
        new[tau_dm_prev + j] = tau_dm
        new[offset + j] = x[offset + j]
    # The history shifts by one command, newest first.
    for i in range(n * d - 1, n - 1, -1):
        new[history + i] = x[history + i - n]
    for j in range(n):
        new[history + j] = tau[j]
    new[flags] = min(valid + 1.0, float(d))
    new[flags + 1] = 0.0
    new[flags + 2] = 1.0
