"""The controller's own model of the arm (Sec. 3.2: "full knowledge of the
manipulator's kinematics, link masses (including payload)").

The controllers do not read the simulated plant: they own a separate,
fixed-base ``MultibodyPlant`` of the arm and the payload they were told about
(Sec. 2.4.2: the operator identifies the payload). It may differ from the
simulated one (e.g. a payload-mass error in robustness studies). Its world
frame is the base coordinate system (DH frame 0).

Evaluations cost ~10 us each (Drake C++ behind one Python call).
"""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from .model import PayloadLike, add_manipulator


class ControllerModel:
    """Jacobian, end-effector pose and gravity matrix of the arm + payload.

    Args:
        payload: as for ``add_manipulator``.
    """

    def __init__(self, payload: PayloadLike):
        self.plant = MultibodyPlant(0.0)
        self.arm = add_manipulator(self.plant, payload)
        self.plant.Finalize()
        self._context = self.plant.CreateDefaultContext()
        self._ee = self.plant.GetFrameByName("end_effector", self.arm)
        self._world = self.plant.world_frame()
        self._zero = np.zeros(3)
        self.total_mass_kg = self.plant.CalcTotalMass(self._context)

    def _set(self, q) -> None:
        self.plant.SetPositions(self._context, q)

    def jacobian(self, q) -> np.ndarray:
        """6x6 end-effector Jacobian in base coordinates, rows [angular; translational]."""
        self._set(q)
        return self.plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self._ee, self._zero, self._world, self._world
        )

    def end_effector_pose(self, q):
        """X_base_ee as a RigidTransform."""
        self._set(q)
        return self._ee.CalcPoseInWorld(self._context)

    def gravity_matrix(self, q) -> np.ndarray:
        """G'(q) of Eq. 3.2 (6x3): the generalized force of a unit field g is G'(q) g.

        sum_b m_b J_b^T = m_total J_com^T, with J_com the system's COM Jacobian.
        """
        self._set(q)
        J_com = self.plant.CalcJacobianCenterOfMassTranslationalVelocity(
            self._context, JacobianWrtVariable.kV, self._world, self._world
        )
        return self.total_mass_kg * J_com.T

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of Eq. 2.14 (6x6)."""
        self._set(q)
        return self.plant.CalcMassMatrix(self._context)

    def effective_inertia(self, q) -> np.ndarray:
        """diag M(q) (Sec. 2.4.3): kg m^2, kg for joint 3."""
        self._set(q)
        return np.diag(self.plant.CalcMassMatrix(self._context)).copy()
