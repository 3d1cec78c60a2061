"""The assembled position-control diagram: structure, closed loop, switches."""

import numpy as np
import pytest

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig, PidGains
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.gains.joint_gains import JointGains
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.logged_signals import BASE_MOTION, JOYSTICK, LOGGED_SIGNALS
from shipcrane_drake.model.kinematics import DhKinematics
from shipcrane_drake.model.manipulator import arm_tool
from shipcrane_drake.diagram.simulate import simulate, tracking_errors
from shipcrane_drake.config.commands import CommandSegment
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.systems.joystick import JoystickRateSource
from shipcrane_drake.systems.ship_motion_driver import FixedBase, ShipMotionDriver
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

BLOCKS = [
    JOYSTICK,
    "ResolvedRateIK",
    "JointPidController",
    "GravityShipCompensator",
    "TorqueController",
    "FriedlandParkEstimator",
    "JointFrictionPlant",
]


def system_names(diagram):
    return {system.get_name() for system in diagram.GetSystems()}


def test_every_thesis_block_is_a_named_system():
    diagram, handles = build_diagram(DiagramConfig())
    names = system_names(diagram)
    for block in BLOCKS:
        assert block in names
    assert isinstance(handles.systems[JOYSTICK], JoystickRateSource)
    assert isinstance(handles.systems[BASE_MOTION], FixedBase)  # fixed base: no deck, no driver
    assert handles.deck is None


def test_every_logged_signal_names_a_system_and_its_port():
    for config in (DiagramConfig(), DiagramConfig(ship_motion=thesis_ship_motion())):
        _, handles = build_diagram(config)
        for name, signal in LOGGED_SIGNALS.items():
            port = handles.systems[signal.system].GetOutputPort(signal.port)
            assert handles.loggers[name].get_input_port().size() == port.size()
        assert set(handles.systems) == {system.get_name() for system in handles.systems.values()}


def test_ship_motion_adds_the_deck_and_its_driver():
    diagram, handles = build_diagram(DiagramConfig(ship_motion=thesis_ship_motion()))
    assert isinstance(handles.systems[BASE_MOTION], ShipMotionDriver)
    assert handles.deck is not None


def hold(config: DiagramConfig, seconds: float):
    result = simulate(config, duration_s=seconds)
    t, translational, orientation = tracking_errors(result)
    return result, t, translational, orientation


def test_holds_pose_a_with_the_heavy_payload():
    """Compensation on: the end-effector drifts < 0.5 mm in 10 s."""
    result, t, translational, orientation = hold(DiagramConfig(payload="heavy"), 10.0)
    assert result.completed
    assert translational.max() < 0.5e-3, translational.max()
    assert orientation.max() < 0.05, orientation.max()


def test_short_cartesian_move_tracks_the_commanded_path():
    move = CommandSegment(name="up", mode="cartesian", duration_s=3.0, settle_s=2.0, translation_m=[0.0, 0.05, 0.1])
    result = simulate(DiagramConfig(payload="light", commands=[move]))
    t, translational, orientation = tracking_errors(result)
    # The end of the commanded path is where the operator's command integrates to.
    _, x_ref = result.signals["x_reference"]
    start = x_ref[0, :3]
    np.testing.assert_allclose(x_ref[-1, :3] - start, [0.0, 0.05, 0.1], atol=1e-4)
    # Light-task target of Table 4.3 holds with a wide margin on such a short move.
    assert translational.max() < 0.025
    assert translational[-1] < 1e-3  # settled after 2 s


def test_ik_jacobian_matches_finite_differences_of_the_fk(rng):
    _, handles = build_diagram(DiagramConfig(payload="light"))
    dh = DhKinematics(ARM, arm_tool(ARM, "light").a6_m)
    model = handles.controller_model
    q = handles.q0 + 0.05 * rng.standard_normal(6)
    J = model.jacobian(q)
    step = 1e-6
    X0 = dh.end_effector_pose(q)
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = step
        X1 = dh.end_effector_pose(q + dq)
        linear = (X1[:3, 3] - X0[:3, 3]) / step
        dR = (X1[:3, :3] - X0[:3, :3]) / step @ X0[:3, :3].T
        angular = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        np.testing.assert_allclose(J[3:, j], linear, atol=1e-5)
        np.testing.assert_allclose(J[:3, j], angular, atol=1e-5)


def test_every_logged_signal_is_returned_with_its_width():
    result = simulate(DiagramConfig(payload="light"), duration_s=0.2)
    assert set(result.signals) == set(LOGGED_SIGNALS)
    t, state = result.signals["joint_state"]
    assert state.shape == (len(t), 12)
    assert result.signals["load_cell_force"][1].shape[1] == 3
    assert result.signals["friction_estimate"][1].shape[1] == 3


@pytest.mark.parametrize(
    "config, field",
    [
        (DiagramConfig(payload="anvil"), "unknown payload 'anvil'"),
        (DiagramConfig(controller_period_s=-1e-3), "controller_period_s"),
        (DiagramConfig(plant_time_step_s=0.0), "plant_time_step_s"),
        (DiagramConfig(gains="medium"), "gains"),
        (DiagramConfig(gains="custom", custom_gains=PidGains(kp=[1.0] * 5, ki=[1.0] * 6, kd1=[1.0] * 6, kd2=[1.0] * 6)), "custom_gains.kp"),
        (DiagramConfig(gains="custom", custom_gains=PidGains(kp=[1.0] * 6, ki=[-1.0] * 6, kd1=[1.0] * 6, kd2=[1.0] * 6)), "custom_gains.ki"),
        (DiagramConfig(start_q=[0, -90, 2.0, 90, 30, 0]), "start_q[2]"),
        (DiagramConfig(start_pose="Q"), "start_pose"),
        (DiagramConfig(friction_table="printed"), "friction_table"),
        (DiagramConfig(commands=[CommandSegment(duration_s=-1.0)]), "commands[0].duration_s"),
    ],
)
def test_builder_refuses_bad_configuration_naming_the_field(config, field):
    with pytest.raises(ConfigError) as info:
        build_diagram(config)
    assert field in str(info.value)


@pytest.mark.parametrize("gains, extra, source", [
    ("heavy", {}, "Table B.1 (heavy)"),
    ("auto", {"payload": "light"}, "Table B.2 (light)"),
    ("file", {"gain_file": "medium-700kg.yaml"}, "medium-700kg"),
    ("custom", {"custom_gains": PidGains(kp=[1.0] * 6, ki=[2.0] * 6, kd1=[3.0] * 6, kd2=[4.0] * 6)}, "custom gains"),
])
def test_the_pid_is_built_from_the_selected_joint_gains(gains, extra, source):
    """Every gain choice reaches the JointPidController as one JointGains (Eq. 2.11-2.12)."""
    _, handles = build_diagram(DiagramConfig(gains=gains, **extra), logging=False)
    assert isinstance(handles.gains, JointGains) and handles.gains.source == source
    if gains != "file":
        np.testing.assert_array_equal(handles.gains.integral_limits, [3000, 3000, 1000, 500, 500, 100])  # Table B.3
    pid = handles.systems["JointPidController"]
    context = pid.CreateDefaultContext()
    pid.set_initial_state(context, handles.q0, q_desired=handles.q0 + 1e-3)
    np.testing.assert_allclose(pid.GetOutputPort("tau_pid").Eval(context), handles.gains.kp * 1e-3, rtol=1e-12)


def test_all_problems_are_reported_at_once():
    config = DiagramConfig(payload="anvil", gains="medium", log_period_s=0.0)
    with pytest.raises(ConfigError) as info:
        validate_config(config)
    assert len(info.value.problems) == 3


def test_ship_motion_compensation_reduces_the_drift_of_a_held_pose():
    drift = {}
    for compensate in (True, False):
        config = DiagramConfig(payload="light", ship_motion=thesis_ship_motion(), ship_compensation=compensate)
        _, _, translational, _ = hold(config, 8.0)
        drift[compensate] = translational.max()
    assert drift[True] < 0.5 * drift[False], drift


def test_contact_mode_switches_without_a_torque_jump():
    from shipcrane_drake.config.diagram_config import ContactConfig
    from shipcrane_drake.analysis.feasibility import table_c2_variant

    sigma = np.array(table_c2_variant("reading", ARM.friction)).T.tolist()  # rows: joints 4-6
    move = CommandSegment(name="turn", mode="joint", duration_s=3.0, joint_delta=[0, 0, 0, 0.05, 0.1, 0.2])
    config = DiagramConfig(
        payload="light",
        commands=[move],
        log_period_s=1e-3,
        contact=ContactConfig(intervals_s=[[1.0, 2.0]], fitted_sigma=sigma),
    )
    result = simulate(config)
    t, tau_motor = result.signals["tau_motor"]
    steps = np.abs(np.diff(tau_motor[:, 3:6], axis=0))  # per 1 ms sample, joints 4-6
    for switch in (1.0, 2.0):
        i = np.searchsorted(t, switch)
        around = steps[i - 3 : i + 3].max(axis=0)
        # No jump: around each switch the motor torque moves per sample at most twice as much as the same
        # motion made it move in the 100 ms before (measured: at most half of that). The handover is
        # bumpless (friedland_park.py: the offset b keeps the output continuous); one that kept only 90 %
        # of b steps 1-4 N m at 1.0 s, about 4x the steps before it on joints 5 and 6, and fails here.
        before = steps[i - 103 : i - 3].max(axis=0)
        assert np.all(around <= 2.0 * before), (switch, around, before)
    # Frozen during contact: the estimator's a-hat does not adapt.
    _, magnitude = result.signals["friction_magnitude"]
    inside = (t > 1.05) & (t < 1.95)
    assert np.ptp(magnitude[inside], axis=0).max() < 1e-9


def test_feasibility_check_reports_which_table_c2_reading_can_do_the_task():
    from shipcrane_drake.analysis.feasibility import largest_net_torque, pose_feasibility, table_c2_variant
    from shipcrane_drake.model.friction import torque_dependent_magnitude

    report = pose_feasibility(ARM, "heavy", "A")
    assert report.required[3] == pytest.approx(8652, rel=1e-3)
    assert report.feasible["reading"].all()
    assert not report.feasible["as_printed"].any()  # sigma3 = 1.66: nothing moves
    assert not report.feasible["sigma4_as_printed"][0]  # joint 4 cannot hold the heavy payload
    assert report.net_max["sigma4_as_printed"][0] == pytest.approx(2600, rel=0.01)  # seed-notes
    # The closed form equals a brute-force search over Eq. 3.10 at breakaway.
    s1, s2, s3, s4 = table_c2_variant("sigma4_as_printed", ARM.friction)
    tau = np.linspace(0, 50000, 200001)
    for j in range(3):
        brute = np.max(tau - torque_dependent_magnitude(1e-12, tau, s1[j], s2[j], s3[j], s4[j]))
        assert largest_net_torque(s2, s3, s4)[j] == pytest.approx(brute, rel=1e-6)
