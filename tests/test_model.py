"""Inertial model: Tables A.2-A.3 in the plant, gravity from first principles."""

import numpy as np
import pytest
from pydrake.multibody.tree import BodyIndex

from shipcrane_drake import PayloadError, add_manipulator
from shipcrane_drake.model.kinematics import DhKinematics
from shipcrane_drake.model.manipulator import arm_tool
from shipcrane_drake.model.parameters import NUM_JOINTS, physical_constants

from conftest import make_plant
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


@pytest.mark.parametrize("payload", ["heavy", "light", "none"])
def test_every_body_is_physically_valid(payload):
    plant, _, context = make_plant(payload)
    for index in range(1, plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        inertia = body.CalcSpatialInertiaInBodyFrame(context)
        assert inertia.IsPhysicallyValid(), body.name()


@pytest.mark.parametrize("payload", ["heavy", "light", "none"])
def test_total_mass_matches_tables_a2_a3(params, payload):
    plant, _, context = make_plant(payload)
    links = sum(row.mass_kg for row in params.links.rows)
    expected = links + (0.0 if payload == "none" else params.payload(payload).mass_kg)
    total = sum(plant.get_body(BodyIndex(i)).default_mass() for i in range(1, plant.num_bodies()))
    assert total == pytest.approx(expected, rel=1e-12)
    assert links == pytest.approx(746.52, abs=0.01)  # Table A.2 summed by hand


def first_principles_gravity_force(payload, q):
    """sum_b m_b J_com,b^T g, with the COMs and Jacobians of the DH chain.

    Table A.2 COMs are in DH frame i; payload COMs (Table A.3) in frame 6.
    """
    params = ARM
    tool = arm_tool(ARM, payload)
    dh = DhKinematics(ARM, tool.a6_m)
    g = np.array([0.0, 0.0, -physical_constants().gravity_m_s2])
    force = np.zeros(NUM_JOINTS)
    for row in params.links.rows:
        force += row.mass_kg * dh.point_jacobian(q, row.link, row.com_m).T @ g
    if payload != "none":
        spec = params.payload(payload)
        force += spec.mass_kg * dh.point_jacobian(q, 6, spec.com_m).T @ g
    return force


@pytest.mark.parametrize("payload", ["heavy", "light"])
def test_gravity_at_pose_a_equals_first_principles_sum(params, payload):
    plant, arm, context = make_plant(payload)
    q = params.pose("A")
    plant.SetPositions(context, arm, q)
    drake_force = plant.CalcGravityGeneralizedForces(context)
    np.testing.assert_allclose(drake_force, first_principles_gravity_force(payload, q), atol=1e-8, rtol=1e-10)
    # The seed-notes' reading check: joint 4 holds ~8.65 kN m with the heavy payload.
    if payload == "heavy":
        assert -drake_force[3] == pytest.approx(8650, rel=0.01)


def test_gravity_equals_first_principles_at_random_poses(rng):
    params = ARM
    plant, arm, context = make_plant("heavy")
    lower, upper = params.joint_lower_limits(), params.joint_upper_limits()
    for q in lower + (upper - lower) * rng.random((10, NUM_JOINTS)):
        plant.SetPositions(context, arm, q)
        np.testing.assert_allclose(
            plant.CalcGravityGeneralizedForces(context),
            first_principles_gravity_force("heavy", q),
            atol=1e-8,
            rtol=1e-10,
        )


def test_table_b1_gains_were_tuned_at_pose_a(params):
    """Kp/J_i of Table B.1 lies in 20..50 for every joint at pose A (heavy)."""
    plant, arm, context = make_plant("heavy")
    plant.SetPositions(context, arm, params.pose("A"))
    inertia = np.diag(plant.CalcMassMatrix(context))
    np.testing.assert_allclose(inertia, [6821, 5185, 2023, 1266, 1038, 208], rtol=2e-3)  # seed-notes, rounded
    ratio = np.asarray(ARM.controller.gain_set("heavy").kp) / inertia
    assert np.all((ratio > 20) & (ratio < 50)), ratio


def test_user_payload_is_welded_at_the_end_effector():
    from pydrake.multibody.plant import MultibodyPlant

    spec = {
        "name": "crate",
        "mass_kg": 500.0,
        "com_m": [0.1, 0.2, 0.0],
        "inertia_kgm2": {"ixx": 40.0, "iyy": 50.0, "izz": 60.0},
    }
    plant = MultibodyPlant(0.0)
    arm = add_manipulator(plant, ARM, spec)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    body = plant.GetBodyByName("payload")
    assert body.default_mass() == 500.0
    assert arm_tool(ARM, spec).name == "standard"  # 500 kg = 1102 lb <= 1500 lb (Table A.1)
    plant.SetPositions(context, arm, ARM.pose("A"))
    X_ee = plant.GetFrameByName("end_effector", arm).CalcPoseInWorld(context)
    X_payload = body.EvalPoseInWorld(context)
    assert X_ee.IsNearlyEqualTo(X_payload, 1e-12)


def test_tool_switches_above_1500_lb():
    params = ARM
    heavy_enough = 1500 * physical_constants().lb_to_kg + 1.0
    spec = {"name": "pallet", "mass_kg": heavy_enough, "inertia_kgm2": {"ixx": 1, "iyy": 1, "izz": 1}}
    assert arm_tool(ARM, spec).name == "heavy"
    assert arm_tool(ARM, "heavy").a6_m == params.tool("heavy").a6_m
    assert arm_tool(ARM, "none").name == "standard"


@pytest.mark.parametrize(
    "payload, field",
    [
        ("anvil", "unknown payload 'anvil'"),
        ({"name": "x", "mass_kg": -1.0}, "payload.mass_kg"),
        ({"name": "x", "mass_kg": 2000.0}, "payload.mass_kg"),
        ({"name": "x", "mass_kg": float("nan")}, "payload.mass_kg"),
        ({"name": "x", "mass_kg": 10.0, "com_m": [0, 0]}, "payload.com_m"),
        ({"name": "x", "mass_kg": 10.0, "inertia_kgm2": {"ixx": 1, "iyy": 1, "izz": 5}}, "not physically valid"),
        ({"name": "x", "mass_kg": 10.0, "inertia_kgm2": {"ixx": -1, "iyy": 1, "izz": 1}}, "not physically valid"),
        ({"name": "x", "mass_kg": 10.0, "colour": "red"}, "unknown field"),
        ({"name": "x", "mass_kg": 1000.0, "tool": "standard"}, "payload.tool"),
        (42, "expected a name"),
    ],
)
def test_bad_payloads_are_refused_with_the_field_named(payload, field):
    from pydrake.multibody.plant import MultibodyPlant

    with pytest.raises(PayloadError, match=field.replace("(", r"\(").replace(")", r"\)")) as info:
        add_manipulator(MultibodyPlant(0.0), ARM, payload)
    if isinstance(payload, str):
        assert "['heavy', 'light', 'none']" in str(info.value)
