"""The controller's own model of the arm (Sec. 3.2: "full knowledge of the
manipulator's kinematics, link masses (including payload)").

The controllers do not read the simulated plant: they own a separate,
fixed-base ``MultibodyPlant`` of the arm and the payload they were told about
(Sec. 2.4.2: the operator identifies the payload). It may differ from the
simulated one: a :class:`ModelError` (robustness studies) writes the
believed masses and inertias of the links and the payload into the model's
contexts (Drake's mass parameters), so no plant is built from them and a
belief above the 3000 lb a real payload is checked against is possible. Its
world frame is the base coordinate system (DH frame 0).

Evaluations cost ~10 us each (Drake C++ behind one Python call). The model
keeps a few contexts, each remembering the positions last set in it, so a
query at positions just used (the IK's condition check at the new q_d is the
next step's FK and Jacobian) reuses Drake's cached kinematics; the
gravity compensator's queries at the measured q use another context and do
not evict them.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BallRpyJoint, JacobianWrtVariable, SpatialInertia, UnitInertia

from shipcrane_drake.model.manipulator import PayloadLike, add_manipulator
from shipcrane_drake.model.parameters import NUM_JOINTS
from shipcrane_drake.model.serial_chain import SerialChain

_NUM_CONTEXTS = 3


@dataclasses.dataclass(frozen=True)
class ModelError:
    """How the controller's model of the arm and payload differs from the truth (the plant).

    Attributes:
        link_scales: 6 factors 1 + e_i: link i's mass and rotational inertia
            (Table A.2) x (1 + e_i), its COM unchanged.
        payload_mass_error: e: the payload's mass and its rotational inertia
            about its COM x (1 + e) (the same body, denser or lighter).
        payload_com_offset_m: d: the payload's COM at the true one + d,
            link-6 frame (the payload body's frame), m.
    """

    link_scales: tuple = (1.0,) * NUM_JOINTS
    payload_mass_error: float = 0.0
    payload_com_offset_m: tuple = (0.0, 0.0, 0.0)

    def is_exact(self) -> bool:
        return (all(s == 1.0 for s in self.link_scales) and self.payload_mass_error == 0.0
                and not any(self.payload_com_offset_m))


def apply_model_error(plant: MultibodyPlant, context, error: ModelError) -> None:
    """Writes the believed spatial inertias of ``error`` into ``context`` (a context of ``plant``).

    ``plant`` holds one arm (bodies ``link_1``-``link_6``) and at most one
    body ``payload``; without a payload its error is ignored. Bodies whose
    belief is exact keep their default parameters.
    """
    for i, scale in enumerate(error.link_scales, start=1):
        if scale != 1.0:
            body = plant.GetBodyByName(f"link_{i}")
            M = body.default_spatial_inertia()
            body.SetSpatialInertiaInBodyFrame(
                context, SpatialInertia(scale * M.get_mass(), M.get_com(), M.get_unit_inertia()))
    offset = np.asarray(error.payload_com_offset_m, dtype=float)
    if plant.HasBodyNamed("payload") and (error.payload_mass_error != 0.0 or np.any(offset)):
        body = plant.GetBodyByName("payload")
        M = body.default_spatial_inertia()
        com = M.get_com()
        central = M.Shift(com).get_unit_inertia()  # unchanged by a uniform density factor
        believed = SpatialInertia((1.0 + error.payload_mass_error) * M.get_mass(), np.zeros(3), central)
        body.SetSpatialInertiaInBodyFrame(context, believed.Shift(-(com + offset)))


class ControllerModel:
    """Jacobian, end-effector pose and gravity matrix of the arm + payload.

    Args:
        arm: the arm (``model.arm.Arm``).
        payload: as for ``add_manipulator``.
        model_error: a :class:`ModelError` the model believes (its masses
            and inertias; kinematics are unchanged), or None: the truth.
    """

    def __init__(self, arm, payload: PayloadLike, model_error: ModelError | None = None):
        self.arm_description = arm
        self.payload = payload
        self.model_error = model_error
        self.plant = MultibodyPlant(0.0)
        self.arm = add_manipulator(self.plant, arm, payload)
        self.plant.Finalize()
        self._context = self.plant.CreateDefaultContext()
        self._ee = self.plant.GetFrameByName("end_effector", self.arm)
        self._world = self.plant.world_frame()
        self._zero = np.zeros(3)
        # Most recently used first: [positions as bytes, context].
        self._contexts = [[None, self.plant.CreateDefaultContext()] for _ in range(_NUM_CONTEXTS)]
        if model_error is not None:
            for context in [self._context] + [entry[1] for entry in self._contexts]:
                apply_model_error(self.plant, context, model_error)
        self.total_mass_kg = self.plant.CalcTotalMass(self._context)
        # The same kinematics and G'(q) as one compiled pass (model/serial_chain.py),
        # for the blocks that query them every period.
        self.chain = SerialChain(self.plant, self._context, self._ee)

    def _set(self, q):
        """A context of this model at positions q (most recently used first)."""
        q = np.asarray(q, dtype=float)
        key = q.tobytes()
        contexts = self._contexts
        entry = contexts[0]
        if entry[0] == key:
            return entry[1]
        for i in range(1, len(contexts)):
            if contexts[i][0] == key:
                entry = contexts.pop(i)
                contexts.insert(0, entry)
                return entry[1]
        entry = contexts.pop()
        self.plant.SetPositions(entry[1], q)
        entry[0] = key
        contexts.insert(0, entry)
        return entry[1]

    def jacobian(self, q) -> np.ndarray:
        """6x6 end-effector Jacobian in base coordinates, rows [angular; translational]."""
        return self.plant.CalcJacobianSpatialVelocity(
            self._set(q), JacobianWrtVariable.kV, self._ee, self._zero, self._world, self._world
        )

    def end_effector_pose(self, q):
        """X_base_ee as a RigidTransform."""
        return self._ee.CalcPoseInWorld(self._set(q))

    def gravity_matrix(self, q) -> np.ndarray:
        """G'(q) of Eq. 3.2 (6x3): the generalized force of a unit field g is G'(q) g.

        sum_b m_b J_b^T = m_total J_com^T, with J_com the system's COM Jacobian.
        """
        J_com = self.plant.CalcJacobianCenterOfMassTranslationalVelocity(
            self._set(q), JacobianWrtVariable.kV, self._world, self._world
        )
        return self.total_mass_kg * J_com.T

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of Eq. 2.14 (6x6)."""
        return self.plant.CalcMassMatrix(self._set(q))

    def effective_inertia(self, q) -> np.ndarray:
        """diag M(q) (Sec. 2.4.3): kg m^2, kg for joint 3."""
        return np.diag(self.plant.CalcMassMatrix(self._set(q))).copy()


# The rotating base of :func:`rotating_base_plant`: its mass does not enter
# the arm's joint torques (only its own three, which are not used).
_BASE_MASS_KG = 1.0
BASE_ROTATION_JOINT = "base_rotation"


def rotating_base_plant(arm, payload: PayloadLike) -> MultibodyPlant:
    """The controller's arm + ``payload`` on a base that turns, without gravity (model-based feed-forward).

    A finalized, continuous ``MultibodyPlant``: a body ``base_body`` on a
    ``BallRpyJoint`` ``base_rotation`` to the world (positions 0-2,
    velocities 0-2), the arm's ``base`` welded to it, the arm's six joints
    next (positions and velocities 3-8), gravity zero. At zero base angles
    the base joint's velocities are the base's angular velocity in base
    coordinates and their time derivatives its angular acceleration (a
    ``BallRpyJoint``'s generalized velocities are w_FM expressed in F, and
    the bias acceleration is zero at zero angles), so the inverse dynamics
    of this plant at base angles 0, base rates w and base accelerations
    alpha gives the arm joints' M(q) q-ddot + C(q, q-dot) q-dot plus the
    torques a turning base adds (Coriolis, centrifugal and Euler terms),
    with no gravity: Eq. 3.4's compensator gives gravity and the base's
    translational acceleration, which act as one uniform field.
    """
    plant = MultibodyPlant(0.0)
    base = plant.AddRigidBody(
        "base_body", SpatialInertia(_BASE_MASS_KG, np.zeros(3), UnitInertia.SolidSphere(1.0)))
    plant.AddJoint(BallRpyJoint(BASE_ROTATION_JOINT, plant.world_frame(), base.body_frame()))
    add_manipulator(plant, arm, payload, base_parent_frame=base.body_frame())
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    return plant
