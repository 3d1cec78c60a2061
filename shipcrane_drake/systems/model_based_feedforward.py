"""ModelBasedFeedforward: the commanded motion's own dynamics fed forward (beyond the thesis).

Sec. 1.3 of the thesis: "model-based controllers can potentially provide
performance far superior to what is achievable with decentralized linear
control, but they also require considerably more complexity"; the thesis
then keeps the decentralized PID and the quasi-static Eq. 3.4, which leaves
out the deck's rotation rate and rotational acceleration (Sec. 3.2.2). This
block adds, to Eq. 3.4's gravity/ship term, the torque of the desired joint
trajectory itself (docs/model.md, "The model-based variant").
"""

import math

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    DiscreteDerivative,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    PassThrough,
)

from shipcrane_drake.model.controller_model import apply_model_error, rotating_base_plant
from shipcrane_drake.model.parameters import NUM_JOINTS
from shipcrane_drake.systems._arguments import positive_scalar_argument, vector_argument

__all__ = ["ModelBasedFeedforward"]

_BASE_DOFS = 3  # the rotating base's BallRpyJoint (rotating_base_plant)


class ModelBasedFeedforward(Diagram):
    r"""tau_ff = M(q_d) q-ddot_d + C(q_d, q-dot_d) q-dot_d + deck rotation terms (+ velocity feed-forward).

    Not a thesis block (Sec. 1.3 names model-based control and does not
    build it). Drake C++ systems only, so the per-step cost is C++:

    * ``joint_acceleration``: a ``DiscreteDerivative`` of the IK's
      ``v_desired`` (period T): q-ddot_d[k] = (q-dot_d[k] - q-dot_d[k-1]) / T,
      zero for the first two samples. The commands are smooth (zero
      velocity and acceleration at both ends of every motion, Sec. 4.2), so
      the difference has no kicks; it lags the true acceleration by T.
    * ``base_angular_acceleration``: a ``DiscreteDerivative`` of the rate
      gyros' base angular velocity w (base coordinates).
    * ``gyro_filter`` (only with ``gyro_filter_s`` tau > 0): a first-order
      discrete low-pass on the gyro reading, w_f[k] = a w_f[k-1] + (1 - a)
      w[k] with a = exp(-T / tau) (a Drake ``LinearSystem`` with period T),
      feeding both w and its derivative. White gyro noise of sigma per
      sample reaches the differentiated alpha as sqrt(2) sigma / T without
      it, and as (1 - a) sigma sqrt(2 / (1 + a)) / T, about sigma / tau,
      with it. Its state starts at the first reading
      (:meth:`set_initial_state`), so the deck's rate at t = 0 is no step.
    * ``inverse_dynamics``: Drake's ``InverseDynamics`` (kInverseDynamics) on
      :func:`~shipcrane_drake.model.controller_model.rotating_base_plant`
      of the controller's payload, at the state [0, q_d; w, q-dot_d] and the
      accelerations [alpha, q-ddot_d]. That plant has **no gravity**, so the
      result is M q-ddot_d + C q-dot_d plus the torques of the base's
      rotation (Coriolis and centrifugal of w, Euler of alpha), and gravity
      stays with Eq. 3.4 alone (no double counting; Eq. 3.4 also carries the
      base's translational acceleration, which acts as a uniform field).
      With a ``model_error`` the plant's context carries the believed
      masses and inertias (``apply_model_error``): the feed-forward's model
      is then wrong as the gravity model is.
    * ``velocity_feedforward``: (KD2 - KD1) F(s) q_d, with F(s) q_d the
      PID's own Eq. 2.10-filtered desired velocity. At perfect tracking
      Eq. 2.11's derivative terms then cancel (KD1 vd - KD2 vm + (KD2 - KD1)
      vd = 0), so the PID no longer needs an error to push against its own
      damping. Zero gains (``velocity_gains=None``) leave it out.

    Input ports:
        q_desired (6): rad (m, joint 3), from ResolvedRateIK.
        v_desired (6): rad/s (m/s), from ResolvedRateIK.
        v_desired_filtered (6): rad/s (m/s), JointPidController's Eq. 2.10
            filtered desired velocity.
        base_angular_velocity (3): rate gyros, rad/s, base coordinates.
    Output ports:
        tau_feedforward (6): N m (N, joint 3).
        q_ddot_desired (6): rad/s^2 (m/s^2), the differentiated command.
        base_angular_acceleration (3): rad/s^2, base coordinates.

    Args:
        arm: the arm (``model.arm.Arm``).
        payload: the payload the controller was told (as for add_manipulator).
        period_s: the controller period T, s.
        velocity_gains: KD2 - KD1 per joint (Tables B.1/B.2), or None.
        model_error: a ``ModelError`` the inverse dynamics believes, or None.
        gyro_filter_s: tau of ``gyro_filter``, s; 0: no filter.
    """

    def __init__(self, arm, payload, period_s: float, velocity_gains=None, model_error=None, gyro_filter_s: float = 0.0):
        super().__init__()
        period_s = positive_scalar_argument("period_s", period_s)
        if not (math.isfinite(gyro_filter_s) and gyro_filter_s >= 0.0):
            raise ValueError(f"ModelBasedFeedforward: gyro_filter_s = {gyro_filter_s} must be >= 0 (s)")
        n, b = NUM_JOINTS, _BASE_DOFS
        self._plant = rotating_base_plant(arm, payload)  # outlives the InverseDynamics (held here)
        plant_context = None  # the plant's default context: the exact model
        if model_error is not None:
            plant_context = self._plant.CreateDefaultContext()
            apply_model_error(self._plant, plant_context, model_error)
        builder = DiagramBuilder()
        q_d = builder.AddNamedSystem("q_desired", PassThrough(n))
        v_d = builder.AddNamedSystem("v_desired", PassThrough(n))
        joint_acceleration = builder.AddNamedSystem("joint_acceleration", DiscreteDerivative(n, period_s))
        gyro_input = builder.AddNamedSystem("base_angular_velocity", PassThrough(b))
        gyros = gyro_input
        self._gyro_filter = None
        if gyro_filter_s > 0.0:
            a = math.exp(-period_s / gyro_filter_s)
            eye = np.eye(b)
            # y[k] = a y[k-1] + (1 - a) u[k]: state x[k] = y[k-1], y = C x + D u
            self._gyro_filter = builder.AddNamedSystem(
                "gyro_filter", LinearSystem(a * eye, (1.0 - a) * eye, a * eye, (1.0 - a) * eye, period_s))
            builder.Connect(gyro_input.get_output_port(), self._gyro_filter.get_input_port())
            gyros = self._gyro_filter
        base_acceleration = builder.AddNamedSystem("base_angular_acceleration", DiscreteDerivative(b, period_s))
        base_angles = builder.AddNamedSystem("base_angles", ConstantVectorSource(np.zeros(b)))
        state = builder.AddNamedSystem("estimated_state", Multiplexer([b, n, b, n]))
        acceleration = builder.AddNamedSystem("desired_acceleration", Multiplexer([b, n]))
        inverse_dynamics = builder.AddNamedSystem(
            "inverse_dynamics", InverseDynamics(self._plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics,
                                                plant_context=plant_context))
        select = np.hstack([np.zeros((n, b)), np.eye(n)])
        arm_torques = builder.AddNamedSystem("arm_joint_torques", MatrixGain(select))

        builder.Connect(v_d.get_output_port(), joint_acceleration.get_input_port())
        builder.Connect(gyros.get_output_port(), base_acceleration.get_input_port())
        builder.Connect(base_angles.get_output_port(), state.get_input_port(0))
        builder.Connect(q_d.get_output_port(), state.get_input_port(1))
        builder.Connect(gyros.get_output_port(), state.get_input_port(2))
        builder.Connect(v_d.get_output_port(), state.get_input_port(3))
        builder.Connect(base_acceleration.get_output_port(), acceleration.get_input_port(0))
        builder.Connect(joint_acceleration.get_output_port(), acceleration.get_input_port(1))
        builder.Connect(state.get_output_port(), inverse_dynamics.get_input_port_estimated_state())
        builder.Connect(acceleration.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration())
        builder.Connect(inverse_dynamics.get_output_port_generalized_force(), arm_torques.get_input_port())

        builder.ExportInput(q_d.get_input_port(), "q_desired")
        builder.ExportInput(v_d.get_input_port(), "v_desired")
        if velocity_gains is None:
            filtered = builder.AddNamedSystem("v_desired_filtered", PassThrough(n))
            builder.ExportInput(filtered.get_input_port(), "v_desired_filtered")
            builder.ExportOutput(arm_torques.get_output_port(), "tau_feedforward")
        else:
            gains = vector_argument("velocity_gains", velocity_gains, n, nonnegative=False)
            velocity = builder.AddNamedSystem("velocity_feedforward", MatrixGain(np.diag(gains)))
            total = builder.AddNamedSystem("tau_feedforward", Adder(2, n))
            builder.Connect(arm_torques.get_output_port(), total.get_input_port(0))
            builder.Connect(velocity.get_output_port(), total.get_input_port(1))
            builder.ExportInput(velocity.get_input_port(), "v_desired_filtered")
            builder.ExportOutput(total.get_output_port(), "tau_feedforward")
        builder.ExportInput(gyro_input.get_input_port(), "base_angular_velocity")
        builder.ExportOutput(joint_acceleration.get_output_port(), "q_ddot_desired")
        builder.ExportOutput(base_acceleration.get_output_port(), "base_angular_acceleration")
        builder.BuildInto(self)

    def set_initial_state(self, root_context) -> None:
        """Starts ``gyro_filter`` (if any) at the gyros' reading now; ``root_context``: the whole diagram's.

        Call after the deck's initial state and the sensor lags are set
        (``DiagramHandles.initialize``)."""
        if self._gyro_filter is None:
            return
        filter_context = self._gyro_filter.GetMyMutableContextFromRoot(root_context)
        reading = self._gyro_filter.get_input_port().Eval(filter_context)
        filter_context.SetDiscreteState(reading)

    @property
    def plant(self):
        """The gravity-free, rotating-base controller plant the inverse dynamics uses."""
        return self._plant
