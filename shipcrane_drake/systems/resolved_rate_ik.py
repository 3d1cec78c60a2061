"""ResolvedRateIK: the operator's rate command turned into desired joint positions.

Sec. 2.3.1-2.3.3, Eq. 2.4-2.6: q-dot = J^-1 X-dot (Cartesian mode), or the
joint command itself (direct joint control), integrated to q_desired.
"""

import math

import numpy as np
from numba import njit
from numpy.linalg import _umath_linalg
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.systems._lapack import solve_into
from shipcrane_drake.config.commands import MODE_JOINT

# Status bits (output port `status`).
STATUS_SINGULARITY_REFUSED = 0
STATUS_JOINT_LIMIT = 1


def skew(w) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_exp(w) -> np.ndarray:
    """exp([w]x) by Rodrigues' formula."""
    angle = float(np.linalg.norm(w))
    K = skew(w)
    if angle < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(angle) / angle * K + (1 - np.cos(angle)) / angle**2 * (K @ K)


def orientation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (base coordinates) that turns R into R_ref, small-angle form."""
    E = R_ref @ R.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class ResolvedRateIK(LeafSystem):
    """Resolved-rate inverse kinematics, Sec. 2.3 (Eq. 2.6), digital.

    Every period h:

    * Cartesian mode: the commanded Cartesian path X_ref (the integral of the
      operator's command: p_ref += h v, R_ref = exp(h [w]) R_ref) advances, and
      q_desired += h J(q_d)^-1 (X-dot + K e), where e is the pose error of
      FK(q_desired) from X_ref. The thesis integrates J^-1 X-dot alone; the
      small correction K e (closed-loop inverse kinematics) only stops the
      Euler-integration drift, so FK(q_desired) stays on the commanded path.
    * Joint mode: q_desired += h q-dot_command, and X_ref = FK(q_desired).

    Singularity (Sec. 2.3.3): in Cartesian mode a step is refused (q_desired
    and X_ref held) when the 6x6 Jacobian's condition number at the new
    q_desired would exceed ``condition_limit``; the refusal shows on the
    `status` port. Joint mode may pass through the singularity, as the thesis
    prescribes. Joint limits (Table A.1): in Cartesian mode a step that would
    leave them is refused; in joint mode the joint stops at its limit. Both
    are reported on `status`.

    Input ports:
        cartesian_velocity (6): [angular rad/s; translational m/s], base coordinates.
        joint_velocity (6): rad/s (m/s, joint 3).
        mode (1): 0 Cartesian, 1 joint.
    Output ports (discrete state, no feedthrough):
        q_desired (6): rad (m, joint 3).
        v_desired (6): the rate actually integrated this step, rad/s (m/s).
        x_reference (12): commanded path: position (3, m), then R_ref row-major (9).
        status (2): [singularity refused, joint limit reached] this step (0/1).
    """

    def __init__(
        self,
        controller_model: ControllerModel,
        q_lower,
        q_upper,
        period_s: float = 1e-3,
        condition_limit: float = 100.0,
        path_correction_gain: float = 10.0,
    ):
        super().__init__()
        if not np.isfinite(period_s) or period_s <= 0:
            raise ValueError(f"ResolvedRateIK: period_s = {period_s} must be > 0 (s)")
        if not np.isfinite(condition_limit) or condition_limit <= 1:
            raise ValueError(f"ResolvedRateIK: condition_limit = {condition_limit} must be > 1")
        if not np.isfinite(path_correction_gain) or not 0 <= path_correction_gain * period_s < 1:
            raise ValueError(
                f"ResolvedRateIK: path_correction_gain = {path_correction_gain} 1/s must be in "
                f"[0, {1 / period_s:g}) for the period {period_s} s"
            )
        self.model = controller_model
        self.h = float(period_s)
        self.condition_limit = float(condition_limit)
        self.gain = float(path_correction_gain)
        self.q_lower = np.asarray(q_lower, dtype=float)
        self.q_upper = np.asarray(q_upper, dtype=float)
        self._cart = self.DeclareVectorInputPort("cartesian_velocity", 6)
        self._joint = self.DeclareVectorInputPort("joint_velocity", 6)
        self._mode = self.DeclareVectorInputPort("mode", 1)
        # Layout of `initial_state` (and of the outputs): q_d (6) | v_d (6) |
        # p_ref (3) | R_ref (9) | status (2). Each output is its own discrete
        # state group, so the four ports are Drake state output ports (no
        # Python call when they are read).
        self._slices = {
            "q_desired": slice(0, 6),
            "v_desired": slice(6, 12),
            "x_reference": slice(12, 24),
            "status": slice(24, 26),
        }
        self._groups = {
            name: self.DeclareDiscreteState(sl.stop - sl.start) for name, sl in self._slices.items()
        }
        # plain ints for the per-period code: pybind11 converts an index object on every call (~0.3 us)
        self._q_group = int(self._groups["q_desired"])
        self._v_group = int(self._groups["v_desired"])
        self._x_group = int(self._groups["x_reference"])
        self._status_group = int(self._groups["status"])
        # The singular-value bounds of the last Jacobian whose SVD or bound was
        # computed (see _condition_below_limit): [upper bound of sigma_max,
        # lower bound of sigma_min, the positions q (6) they hold at]. Run
        # history, so it is state; zero (no bound known) in a new context.
        self._bounds_group = int(self.DeclareDiscreteState(8))
        self.DeclarePeriodicDiscreteUpdateEvent(self.h, 0.0, self._update)
        for name, group in self._groups.items():
            self.DeclareStateOutputPort(name, group)
        self._lower_list = self.q_lower.tolist()
        self._upper_list = self.q_upper.tolist()
        # Memos of pure functions, keyed by their whole input, so valid for
        # any context (not state): the last update's (q_d, v_d, X_ref, status),
        # a function of (mode, command, q_d, X_ref) (holding still, the same
        # step repeats exactly and is not recomputed; the singular-value
        # bounds only decide whether an SVD is needed, not the outcome), and
        # the last Jacobian J(q) (the step's condition check at the new q_d
        # is the next step's J(q_d)). Each memo is one (key, value) tuple,
        # read and replaced whole.
        self._memo = (None, None)
        self._kinematics_memo = (None, None)

    def initial_state(self, q0) -> np.ndarray:
        """q_d | v_d | p_ref | R_ref | status (26) at rest at q0 with X_ref = FK(q0)."""
        q0 = np.asarray(q0, dtype=float)
        X, _ = self._kinematics_at(q0, q0.tobytes())
        state = np.zeros(26)
        state[0:6] = q0
        state[12:15] = X[:3, 3]
        state[15:24] = X[:3, :3].reshape(9)
        return state

    def set_initial_state(self, context, q0) -> None:
        """Starts at rest at q0 with X_ref = FK(q0). ``context`` is this system's."""
        state = self.initial_state(q0)
        for name, sl in self._slices.items():
            context.SetDiscreteState(self._groups[name], state[sl])
        context.SetDiscreteState(self._bounds_group, np.zeros(8))

    def condition_number(self, q) -> float:
        q = np.asarray(q, dtype=float)
        s = np.linalg.svd(self._kinematics_at(q, q.tobytes())[1], compute_uv=False)
        return np.inf if s[-1] == 0 else float(s[0] / s[-1])

    def _kinematics_at(self, q, key):
        """(X_base_ee as a 4x4 matrix, J(q)) from the model's compiled chain (model/serial_chain.py).

        Memoised on ``key`` (q's bytes): the step's condition check at the new
        q_d is the next step's FK and Jacobian. Copies, so the chain's buffers
        may be reused by the next query.
        """
        memo = self._kinematics_memo
        if memo[0] == key:
            return memo[1]
        chain = self.model.chain
        chain.evaluate(q, gravity=False)
        value = (chain.pose.copy(), chain.jacobian.copy())
        self._kinematics_memo = (key, value)
        return value

    def _update(self, context, discrete_state):
        # Drake fills the update buffer with the current state before the
        # update, so the state is read from it (one pybind11 call fewer); every
        # group is read before it is written.
        xd = discrete_state
        q = xd.value(self._q_group)
        x_ref = xd.value(self._x_group)
        joint_mode = self._mode.Eval(context)[0] == MODE_JOINT
        command = (self._joint if joint_mode else self._cart).Eval(context)
        key = (joint_mode, command.tobytes(), q.tobytes(), x_ref.tobytes())
        memo = self._memo
        if memo[0] == key:
            result = memo[1]
        else:
            result = self._step(joint_mode, command, q, key[2], x_ref, xd, discrete_state)
            self._memo = (key, result)
        q_new, v_new, x_new, status = result
        # The update buffer starts as a copy of the state: unchanged groups
        # need not be written.
        if q_new is not None:
            discrete_state.set_value(self._q_group, q_new)
        discrete_state.set_value(self._v_group, v_new)
        if x_new is not None:
            discrete_state.set_value(self._x_group, x_new)
        discrete_state.set_value(self._status_group, status)

    def _step(self, joint_mode, command, q, q_key, x_ref, xd, discrete_state):
        """(q_d, v_d, X_ref, status) after one period; None = unchanged.

        ``xd``, ``discrete_state``: the state and the update buffer, for the
        singular-value bounds (the only group written here).
        """
        h = self.h
        if joint_mode:
            qdot = command
            q_new = q + h * qdot
            status = _STATUS_CLEAR
            if any(
                (qi < lo and di < 0) or (qi > hi and di > 0)
                for qi, di, lo, hi in zip(q_new.tolist(), qdot.tolist(), self._lower_list, self._upper_list)
            ):
                status = _STATUS_LIMIT
                q_new = np.clip(q_new, self.q_lower, self.q_upper)
            X, _ = self._kinematics_at(q_new, q_new.tobytes())
            x_new = np.concatenate([X[:3, 3], X[:3, :3].reshape(9)])
            return q_new, (q_new - q) / h, x_new, status
        X, J = self._kinematics_at(q, q_key)
        qdot, q_new = np.empty(6), np.empty(6)
        # Eq. 2.6 with the path correction: J qdot = V + gain e (kernel below).
        step = _resolved_rate_step(command, x_ref, X, J, q, h, self.gain, self.q_lower, self.q_upper, qdot, q_new)
        if step == STEP_SINGULAR:  # as np.linalg.solve did (near-singular poses are refused below, by the bound)
            raise np.linalg.LinAlgError(f"ResolvedRateIK: the Jacobian is exactly singular at q = {q.tolist()}")
        if step == STEP_NOT_FINITE:
            raise np.linalg.LinAlgError(f"ResolvedRateIK: Eq. 2.6 gave a non-finite joint rate at q = {q.tolist()} "
                                        f"(command {command.tolist()})")
        if step == STEP_OUTSIDE_LIMITS:
            return None, _ZERO_RATE, None, _STATUS_LIMIT
        if not self._condition_below_limit(J, q_key, q_new, xd, discrete_state):
            return None, _ZERO_RATE, None, _STATUS_SINGULAR
        x_new = np.empty(12)
        _advance_path(command, x_ref, h, x_new)
        return q_new, qdot, x_new, _STATUS_CLEAR

    def _condition_below_limit(self, J, q_key, q_new, xd, discrete_state) -> bool:
        """condition_number(q_new) <= condition_limit, decided as the SVD decides it.

        The SVD is skipped when a rigorous bound settles the question: by
        Weyl's inequality each singular value moves by at most
        ||J(q_new) - J(q)||_2 <= ||.||_F from bounds known for J(q) (from its
        SVD, widened by 1e-12 sigma_max for the SVD's own rounding, or from
        such a bound one step earlier). When the bound leaves the condition
        number at least 1e-9 (relative) below the limit, the computed one is
        below it too (its relative rounding error is of order 1e-16 times the
        condition number); otherwise the SVD is computed and compared exactly
        as before. The decision, hence every output, is the same as with the
        SVD at every step. The bounds are kept in the state group
        ``_bounds_group`` (read from ``xd``, written to ``discrete_state``).
        """
        key = q_new.tobytes()
        J_new = self._kinematics_at(q_new, key)[1]
        bounds = xd.value(self._bounds_group)  # [upper, lower, q (6)]
        if bounds[2:].tobytes() == q_key:
            D = J_new - J
            change = math.sqrt(float(np.vdot(D, D))) * (1.0 + 1e-12)
            upper, lower = float(bounds[0]) + change, float(bounds[1]) - change
            if lower > 0.0 and upper < self.condition_limit * lower * (1.0 - 1e-9):
                discrete_state.set_value(self._bounds_group, np.array([upper, lower] + q_new.tolist()))
                return True
        s = _singular_values(J_new)
        margin = 1e-12 * float(s[0])
        discrete_state.set_value(self._bounds_group,
                                 np.array([float(s[0]) + margin, float(s[-1]) - margin] + q_new.tolist()))
        condition = np.inf if s[-1] == 0 else float(s[0] / s[-1])
        return not condition > self.condition_limit


def _singular_values(A):
    """np.linalg.svd(A, compute_uv=False) for one matrix, without its per-call Python wrapper.

    Calls the same LAPACK gufunc (so the result is bit for bit the same); a
    non-finite result goes through np.linalg.svd, which raises its
    LinAlgError as before.
    """
    s = _umath_linalg.svd(A, signature="d->d")
    if not math.isfinite(s.sum()):
        return np.linalg.svd(A, compute_uv=False)
    return s


# _resolved_rate_step's outcomes.
STEP_INSIDE, STEP_OUTSIDE_LIMITS, STEP_SINGULAR, STEP_NOT_FINITE = 0, 1, 2, 3
_STATUS_CLEAR = np.zeros(2)
_STATUS_SINGULAR = np.array([1.0, 0.0])  # index STATUS_SINGULARITY_REFUSED
_STATUS_LIMIT = np.array([0.0, 1.0])  # index STATUS_JOINT_LIMIT
_ZERO_RATE = np.zeros(6)
for _constant in (_STATUS_CLEAR, _STATUS_SINGULAR, _STATUS_LIMIT, _ZERO_RATE):
    _constant.flags.writeable = False


@njit(cache=True, error_model="numpy")
def _resolved_rate_step(V, x_ref, X, J, q, h, gain, lower, upper, qdot, q_new):  # pragma: no cover - compiled
    """One Cartesian-mode step of Eq. 2.6 with the path correction (class docstring).

    ``V``: the command [w; v]; ``x_ref``: the commanded path [p_ref; R_ref
    row-major]; ``X``, ``J``: FK (4x4) and the Jacobian at ``q``. Fills
    ``qdot`` = J^-1 (V + gain e), e = [orientation error of R from R_ref
    (small-angle form of ``orientation_error``); p_ref - p], and ``q_new`` =
    q + h qdot. Returns STEP_INSIDE, STEP_OUTSIDE_LIMITS if q_new leaves
    [lower, upper] (Table A.1), STEP_SINGULAR if J is exactly singular
    (LAPACK's dgesv, as np.linalg.solve: ``_lapack.solve_into``), or
    STEP_NOT_FINITE if qdot is not finite (a non-finite J, V or path).
    """
    rhs = np.empty(6)
    # E = R_ref R^T; the orientation error is its skew part.
    E = np.empty((3, 3))
    for i in range(3):
        for k in range(3):
            E[i, k] = x_ref[3 + 3 * i] * X[k, 0] + x_ref[4 + 3 * i] * X[k, 1] + x_ref[5 + 3 * i] * X[k, 2]
    rhs[0] = V[0] + gain * (0.5 * (E[2, 1] - E[1, 2]))
    rhs[1] = V[1] + gain * (0.5 * (E[0, 2] - E[2, 0]))
    rhs[2] = V[2] + gain * (0.5 * (E[1, 0] - E[0, 1]))
    for i in range(3):
        rhs[3 + i] = V[3 + i] + gain * (x_ref[i] - X[i, 3])
    # gain * h (< 1) of the present path error is removed per step.
    if solve_into(J, rhs, qdot) != 0:
        return STEP_SINGULAR
    status = STEP_INSIDE
    for j in range(6):
        if not np.isfinite(qdot[j]):  # np.linalg.solve refused non-finite input; LAPACK passes it through
            return STEP_NOT_FINITE
        q_new[j] = q[j] + h * qdot[j]
        if q_new[j] < lower[j] or q_new[j] > upper[j]:
            status = STEP_OUTSIDE_LIMITS
    return status


@njit(cache=True, error_model="numpy")
def _advance_path(V, x_ref, h, x_new):  # pragma: no cover - compiled
    """The commanded path one period on: p_ref += h v, R_ref = exp(h [w]x) R_ref (Rodrigues)."""
    for i in range(3):
        x_new[i] = x_ref[i] + h * V[3 + i]
    wx, wy, wz = h * V[0], h * V[1], h * V[2]
    angle = math.sqrt(wx * wx + wy * wy + wz * wz)
    if angle == 0.0:
        for i in range(9):
            x_new[3 + i] = x_ref[3 + i]
        return
    K = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    if angle < 1e-12:
        a, b = 1.0, 0.0
    else:
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / (angle * angle)
    # exp(h [w]x) = I + a K + b K^2 (``rotation_exp``), then times R_ref.
    M = np.empty((3, 3))
    for i in range(3):
        for k in range(3):
            KK = K[i, 0] * K[0, k] + K[i, 1] * K[1, k] + K[i, 2] * K[2, k]
            M[i, k] = (1.0 if i == k else 0.0) + a * K[i, k] + b * KK
    for i in range(3):
        for k in range(3):
            x_new[3 + 3 * i + k] = M[i, 0] * x_ref[3 + k] + M[i, 1] * x_ref[6 + k] + M[i, 2] * x_ref[9 + k]
