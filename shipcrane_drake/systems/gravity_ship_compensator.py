"""GravityShipCompensator: gravity and ship-motion feed-forward, Eq. 3.2-3.4.

Also :class:`FixedPoseHolding`, the same holding torque at one fixed pose (a rig).
"""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.model.manipulator import add_manipulator
from shipcrane_drake.model.ship_frames import R_BW


class GravityShipCompensator(LeafSystem):
    """Feed-forward tau = -G'(q) (R(pitch, roll) g + a_ship), Eq. 3.2-3.4.

    R(pitch, roll) maps level-frame vectors into base coordinates
    (``ship_frames.R_BW``; the conventions against Eq. 4.1 are in
    ship_frames' docstring). Quasi-static (Sec. 3.3): no rotational-acceleration, centripetal or
    Coriolis terms. G'(q) comes from the controller's own model of the arm and
    payload (which may differ from the simulated plant). a_ship is the field
    change that the base's translational acceleration a_base causes in base
    coordinates: a_ship = -a_base (d'Alembert; Eq. 4.1 adds it to gravity).
    With ``ship_compensation=False`` the tilt and acceleration inputs are
    ignored and the field is the upright g of Eq. 3.2.

    Input ports:
        q_measured (6): rad (m, joint 3).
        base_tilt (2): inclinometers [pitch, roll], rad.
        base_acceleration (3): the base origin's translational acceleration,
            base coordinates, gravity excluded, m/s^2.
    Output port (state, no feedthrough):
        tau_gravity (6): N m (N, joint 3).
    """

    def __init__(
        self,
        controller_model: ControllerModel,
        gravity_m_s2: float,
        period_s: float = 1e-3,
        ship_compensation: bool = True,
    ):
        super().__init__()
        if not np.isfinite(period_s) or period_s <= 0:
            raise ValueError(f"GravityShipCompensator: period_s = {period_s} must be > 0 (s)")
        self.model = controller_model
        self.g_world = np.array([0.0, 0.0, -float(gravity_m_s2)])
        self.ship_compensation = bool(ship_compensation)
        self._q = self.DeclareVectorInputPort("q_measured", 6)
        self._tilt = self.DeclareVectorInputPort("base_tilt", 2)
        self._accel = self.DeclareVectorInputPort("base_acceleration", 3)
        self._state = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self.DeclareStateOutputPort("tau_gravity", self._state)
        self._state_slot = int(self._state)  # a plain int for the update: no index conversion per call
        self._minus_g = float(self.g_world[2])
        # Memos of pure functions, keyed by their whole input, so valid for
        # any context (not state): the field of the last sensor reading
        # (tilt, acceleration), and the feed-forward of the last (q, field).
        # Holding still on a fixed base both repeat exactly and are not
        # recomputed. Each memo is one (key, value) tuple, read and replaced whole.
        self._field_memo = (None, None)
        self._tau_memo = (None, None)

    def field_in_base(self, tilt, acceleration) -> np.ndarray:
        """R(pitch, roll) g + a_ship (Eq. 3.4), m/s^2 in base coordinates."""
        if not self.ship_compensation:
            return self.g_world
        return R_BW(tilt[0], tilt[1]) @ self.g_world - np.asarray(acceleration)

    def feedforward(self, q, tilt=(0.0, 0.0), acceleration=(0.0, 0.0, 0.0)) -> np.ndarray:
        return -self._gravity_matrix(q) @ self.field_in_base(tilt, acceleration)

    def _gravity_matrix(self, q) -> np.ndarray:
        """G'(q) from the model's compiled chain (model/serial_chain.py; equal to Drake's to rounding)."""
        chain = self.model.chain
        chain.evaluate(q)
        return chain.gravity

    def set_initial_state(self, context, q0) -> None:
        """Starts with the upright-gravity feed-forward at q0 (no start-up jump)."""
        context.SetDiscreteState(self._state, self.feedforward(q0))

    def _field(self, tilt, acceleration):
        """``field_in_base`` of the sensor inputs (numpy arrays), memoised.

        R(pitch, roll) g with g = [0, 0, -g] is -g times the last column of
        R_BW, i.e. of the last row of R_WB = Ry(pitch) Rx(roll):
        [-sin(pitch), cos(pitch) sin(roll), cos(pitch) cos(roll)]; the zero
        terms of the matrix products add exactly nothing, so this equals
        ``R_BW(pitch, roll) @ g_world`` with four fewer numpy calls.
        """
        key = (tilt.tobytes(), acceleration.tobytes())
        memo = self._field_memo
        if memo[0] == key:
            return memo[1]
        pitch, roll = tilt.tolist()
        ax, ay, az = acceleration.tolist()
        cp = math.cos(pitch)
        minus_g = self._minus_g
        field = np.array([
            -math.sin(pitch) * minus_g - ax,
            cp * math.sin(roll) * minus_g - ay,
            cp * math.cos(roll) * minus_g - az,
        ])
        self._field_memo = (key, field)
        return field

    def _update(self, context, discrete_state):
        q = self._q.Eval(context)
        if self.ship_compensation:
            field = self._field(self._tilt.Eval(context), self._accel.Eval(context))
        else:
            field = self.g_world
        key = (q.tobytes(), field.tobytes())
        memo = self._tau_memo
        if memo[0] == key:
            tau = memo[1]
        else:
            tau = -self._gravity_matrix(q) @ field
            self._tau_memo = (key, tau)
        discrete_state.set_value(self._state_slot, tau)


class FixedPoseHolding(LeafSystem):
    """Eq. 3.4's holding torque at one fixed pose, fed through: tau = -G_f(q) field.

    G_f is linear in the field (the gravity vector in base coordinates), so
    its three columns are computed once, on a fixed-base copy of the arm and
    ``payload`` at ``q``. Not a thesis block: the rig that holds the arm still
    on the moving deck, so that the deck's motion and the base's sensors can
    be measured (``diagram.ship_wiring.build_held_arm``).

    Input port:
        gravity_in_base (3): the field in base coordinates, m/s^2.
    Output port (direct feedthrough):
        tau (6): N m (N, joint 3).
    """

    def __init__(self, arm, payload, q):
        super().__init__()
        plant = MultibodyPlant(0.0)
        add_manipulator(plant, arm, payload)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        columns = []
        for axis in np.eye(3):
            plant.mutable_gravity_field().set_gravity_vector(axis)
            columns.append(plant.CalcGravityGeneralizedForces(context))
        self._G = np.array(columns).T  # generalized force of gravity per unit field
        self._field = self.DeclareVectorInputPort("gravity_in_base", 3)
        self.DeclareVectorOutputPort("tau", 6, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(-self._G @ self._field.Eval(context))
