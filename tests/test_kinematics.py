"""The Drake plant's kinematics equal Table A.1's standard DH chain."""

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from shipcrane_drake.model.kinematics import DhKinematics
from shipcrane_drake.model.parameters import NUM_JOINTS

from conftest import make_plant
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

TOLERANCE_M = 1e-9
TOLERANCE_RAD = 1e-9

# Payloads whose tool lengths cover both rows of Table A.1 for link 6.
TOOL_CASES = [("light", "standard"), ("heavy", "heavy")]


def random_configurations(rng, count):
    params = ARM
    lower, upper = params.joint_lower_limits(), params.joint_upper_limits()
    return lower + (upper - lower) * rng.random((count, NUM_JOINTS))


def rotation_angle_between(R1, R2):
    return RotationMatrix(R1.T @ R2).ToAngleAxis().angle()


@pytest.mark.parametrize("payload, tool_name", TOOL_CASES)
def test_fk_matches_dh_table_at_random_configurations(payload, tool_name, rng):
    params = ARM
    plant, arm, context = make_plant(payload)
    dh = DhKinematics(ARM, params.tool(tool_name).a6_m)
    frames = [plant.GetFrameByName(f"dh_frame_{i}", arm) for i in range(NUM_JOINTS + 1)]
    end_effector = plant.GetFrameByName("end_effector", arm)
    worst_p, worst_r = 0.0, 0.0
    for q in random_configurations(rng, 120):
        plant.SetPositions(context, arm, q)
        expected = dh.frames(q)
        for i, frame in enumerate(frames + [end_effector]):
            X = frame.CalcPoseInWorld(context).GetAsMatrix4()
            X_dh = expected[min(i, NUM_JOINTS)]
            worst_p = max(worst_p, np.linalg.norm(X[:3, 3] - X_dh[:3, 3]))
            worst_r = max(worst_r, rotation_angle_between(X[:3, :3], X_dh[:3, :3]))
    assert worst_p < TOLERANCE_M, worst_p
    assert worst_r < TOLERANCE_RAD, worst_r


def test_tool_length_follows_payload_mass(params):
    for payload, tool_name in TOOL_CASES:
        plant, arm, context = make_plant(payload)
        plant.SetPositions(context, arm, np.zeros(NUM_JOINTS))
        X_56 = plant.CalcRelativeTransform(
            context,
            plant.GetFrameByName("dh_frame_5", arm),
            plant.GetFrameByName("end_effector", arm),
        )
        # At q6 = 0, frame 6 is a6 along x5 (Table A.1 row 6: alpha6 = 0, d6 = 0).
        np.testing.assert_allclose(
            X_56.translation(), [params.tool(tool_name).a6_m, 0, 0], atol=1e-12
        )


def test_joint_types_and_limits_match_table_a1(params):
    plant, arm, _ = make_plant("light")
    for i, row in enumerate(params.dh.rows):
        joint = plant.GetJointByName(f"joint_{i + 1}", arm)
        assert joint.type_name() == ("prismatic" if row.prismatic else "revolute")
        np.testing.assert_allclose(joint.position_lower_limits(), params.joint_lower_limits()[i])
        np.testing.assert_allclose(joint.position_upper_limits(), params.joint_upper_limits()[i])
    # Spot-check the unit conversion against the printed table (Table A.1).
    assert np.isclose(params.joint_lower_limits()[1], np.deg2rad(-95))
    assert np.isclose(params.joint_upper_limits()[2], 1.327)


def test_jacobian_matches_dh_geometric_jacobian(rng):
    from pydrake.multibody.tree import JacobianWrtVariable

    params = ARM
    plant, arm, context = make_plant("light")
    dh = DhKinematics(ARM, params.tool("standard").a6_m)
    ee = plant.GetFrameByName("end_effector", arm)
    for q in random_configurations(rng, 20):
        plant.SetPositions(context, arm, q)
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, ee, np.zeros(3), plant.world_frame(), plant.world_frame()
        )
        np.testing.assert_allclose(J, dh.geometric_jacobian(q), atol=1e-9)


def test_pose_a_is_the_thesis_description(params):
    """Pose A: boom horizontal, joint 5 at 30 deg (Sec. 4.3.1)."""
    q = params.pose("A")
    assert np.isclose(np.rad2deg(q[4]), 30.0)
    X = DhKinematics(ARM, params.tool("heavy").a6_m).frames(q)
    boom_axis = X[2][:3, 2]  # joint 3 slides along z2
    assert abs(boom_axis[2]) < 1e-12  # horizontal
    wrist_yaw_axis = X[4][:3, 2]  # joint 5 turns about z4
    assert np.isclose(abs(wrist_yaw_axis[2]), 1.0)  # vertical


def test_dh_kinematics_rejects_bad_shape():
    with pytest.raises(ValueError, match="6 entries"):
        DhKinematics(ARM, 0.5).frames(np.zeros(5))


def test_dh_rotations_are_orthonormal(rng):
    dh = DhKinematics(ARM, 0.508)
    for X in dh.frames(random_configurations(rng, 1)[0]):
        np.testing.assert_allclose(X[:3, :3].T @ X[:3, :3], np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(X[:3, :3]), 1.0)
