"""ResolvedRateIK: the operator's rate command turned into desired joint positions.

Sec. 2.3.1-2.3.3, Eq. 2.4-2.6: q-dot = J^-1 X-dot (Cartesian mode), or the
joint command itself (direct joint control), integrated to q_desired.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..controller_model import ControllerModel
from .joystick import MODE_JOINT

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
    Output ports (state, no feedthrough):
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
        # State layout: q_d (6) | v_d (6) | p_ref (3) | R_ref (9) | status (2)
        self._slices = {
            "q_desired": slice(0, 6),
            "v_desired": slice(6, 12),
            "x_reference": slice(12, 24),
            "status": slice(24, 26),
        }
        self._state = self.DeclareDiscreteState(26)
        self.DeclarePeriodicDiscreteUpdateEvent(self.h, 0.0, self._update)
        for name, sl in self._slices.items():
            self.DeclareVectorOutputPort(
                name,
                sl.stop - sl.start,
                self._make_output(sl),
                prerequisites_of_calc={self.discrete_state_ticket(self._state)},
            )

    def _make_output(self, sl):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._state).value()[sl])

        return calc

    def initial_state(self, q0) -> np.ndarray:
        q0 = np.asarray(q0, dtype=float)
        X = self.model.end_effector_pose(q0)
        state = np.zeros(26)
        state[0:6] = q0
        state[12:15] = X.translation()
        state[15:24] = X.rotation().matrix().reshape(9)
        return state

    def set_initial_state(self, context, q0) -> None:
        """Starts at rest at q0 with X_ref = FK(q0). ``context`` is this system's."""
        context.SetDiscreteState(self._state, self.initial_state(q0))

    def condition_number(self, q) -> float:
        s = np.linalg.svd(self.model.jacobian(q), compute_uv=False)
        return np.inf if s[-1] == 0 else float(s[0] / s[-1])

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._state).value()
        q = x[0:6]
        p_ref = x[12:15]
        R_ref = x[15:24].reshape(3, 3)
        new = x.copy()
        new[24:26] = 0.0
        h = self.h
        if self._mode.Eval(context)[0] == MODE_JOINT:
            qdot = self._joint.Eval(context)
            q_new = q + h * qdot
            hit = ((q_new < self.q_lower) & (qdot < 0)) | ((q_new > self.q_upper) & (qdot > 0))
            if np.any(hit):
                new[25] = 1.0
                q_new = np.clip(q_new, self.q_lower, self.q_upper)
            X = self.model.end_effector_pose(q_new)
            new[0:6] = q_new
            new[6:12] = (q_new - q) / h
            new[12:15] = X.translation()
            new[15:24] = X.rotation().matrix().reshape(9)
        else:
            V = self._cart.Eval(context)
            p_next = p_ref + h * V[3:6]
            R_next = rotation_exp(h * V[0:3]) @ R_ref
            X = self.model.end_effector_pose(q)
            error = np.concatenate(
                [orientation_error(R_ref, X.rotation().matrix()), p_ref - X.translation()]
            )
            J = self.model.jacobian(q)
            # gain * h (< 1) of the present path error is removed per step.
            qdot = np.linalg.solve(J, V + self.gain * error)
            q_new = q + h * qdot
            if np.any(q_new < self.q_lower) or np.any(q_new > self.q_upper):
                new[25] = 1.0
                new[6:12] = 0.0
            elif self.condition_number(q_new) > self.condition_limit:
                new[24] = 1.0
                new[6:12] = 0.0
            else:
                new[0:6] = q_new
                new[6:12] = qdot
                new[12:15] = p_next
                new[15:24] = R_next.reshape(9)
        discrete_state.get_mutable_vector(self._state).SetFromVector(new)
