"""The compiled chain kernel (model/serial_chain.py) against Drake's own kinematics."""

import numpy as np
import pytest

from shipcrane_drake.model.controller_model import ControllerModel, ModelError
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

MODELS = {
    "heavy": lambda: ControllerModel(ARM, "heavy"),
    "light": lambda: ControllerModel(ARM, "light"),
    "none": lambda: ControllerModel(ARM, "none"),
    "believed": lambda: ControllerModel(ARM, "heavy", ModelError(link_scales=(1.1, 0.9, 1.05, 0.95, 1.02, 0.97),
                                                            payload_mass_error=0.08,
                                                            payload_com_offset_m=(0.03, -0.04, 0.05))),
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_pose_jacobian_and_gravity_matrix_equal_drakes_to_1e_12(name):
    model = MODELS[name]()
    chain = model.chain
    limits = ARM
    rng = np.random.default_rng(17)
    lower, upper = limits.joint_lower_limits(), limits.joint_upper_limits()
    for _ in range(50):
        q = rng.uniform(lower, upper)
        chain.evaluate(q)
        X = model.end_effector_pose(q).GetAsMatrix4()
        J = model.jacobian(q)
        G = model.gravity_matrix(q)
        assert np.abs(chain.pose - X).max() <= 1e-12 * max(1.0, np.abs(X).max())
        assert np.abs(chain.jacobian - J).max() <= 1e-12 * np.abs(J).max()
        assert np.abs(chain.gravity - G).max() <= 1e-12 * np.abs(G).max()
