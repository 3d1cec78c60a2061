"""Ship motion (Sec. 4.3.5, Tables 4.6-4.7, Eq. 4.1-4.2): spec, deck, sensors.

The closed-loop check drives the PD deck with ``thesis_ship_motion()`` for one
roll period at 1 ms with the heavy-payload arm welded on it and held still at
pose A (stiff PD-controlled arm actuators plus the Eq. 3.4 holding torque
computed from the driver's ``gravity_in_base``: that feedback also proves the
wiring has no algebraic loop), and compares what the base's sensors MEASURE
with what was commanded.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from shipcrane_drake.diagram.ship_wiring import build_held_arm, connect_ship_motion
from shipcrane_drake.errors import ShipMotionError
from shipcrane_drake.model import ship_frames as frames
from shipcrane_drake.model.ship_deck import add_ship_deck, default_deck_gains
from shipcrane_drake.model.parameters import physical_constants, ship_motion_parameters
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm
from shipcrane_drake.systems.ship_motion_driver import ShipMotionDriver

TIME_STEP = 1e-3
ARM_KP = 1e8  # N m/rad (N/m for joint 3): a test fixture to keep the arm still
ARM_KD = 1e6
TOLERANCE = 0.01  # of the amplitude


def g():
    return physical_constants().gravity_m_s2


# --------------------------------------------------------------------------
# Spec and pure functions
# --------------------------------------------------------------------------
def test_thesis_spec_is_tables_4_6_and_4_7():
    p = ship_motion_parameters()
    spec = frames.thesis_ship_motion()
    assert spec.roll_amplitude_deg == p.roll_amplitude_deg
    assert spec.roll_period_s == p.roll_period_s
    assert spec.pitch_amplitude_deg == p.pitch_amplitude_deg
    assert spec.pitch_period_s == p.pitch_period_s
    assert (spec.surge_amplitude_g, spec.sway_amplitude_g, spec.heave_amplitude_g) == (
        p.longitudinal_amplitude_g,
        p.transverse_amplitude_g,
        p.vertical_amplitude_g,
    )
    for name in frames.TRANSLATION_NAMES:
        assert getattr(spec, f"{name}_period_s") == p.acceleration_period_s
    # Eq. 4.2: A(t) = g sin(2 pi t / T), all phases zero.
    assert all(getattr(spec, f.name) == 0 for f in dataclasses.fields(spec) if "phase" in f.name)
    assert not spec.is_zero() and frames.ShipMotionSpec().is_zero()


def test_translation_is_the_d_alembert_of_eq_4_1_with_zero_mean_motion():
    spec = frames.thesis_ship_motion()
    period = spec.heave_period_s
    t = np.linspace(0.0, period, 20001)
    p, v, a = frames.base_translation(spec, t)
    amps = np.array([spec.surge_amplitude_g, spec.sway_amplitude_g, spec.heave_amplitude_g])
    A = g() * np.sin(2 * np.pi * t / period)  # Eq. 4.2
    np.testing.assert_allclose(frames.translational_field_term(spec, t), np.outer(amps, A), atol=1e-12)
    np.testing.assert_allclose(a, -np.outer(amps, A), atol=1e-12)
    # Zero-mean velocity and position over a period; derivatives consistent.
    dt = t[1] - t[0]
    assert np.abs(np.trapezoid(v, t, axis=1)).max() < 1e-9
    assert np.abs(np.trapezoid(p, t, axis=1)).max() < 1e-9
    np.testing.assert_allclose(np.gradient(p, dt, axis=1)[:, 1:-1], v[:, 1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(v, dt, axis=1)[:, 1:-1], a[:, 1:-1], atol=1e-5)
    # The heave displacement the docs mention: amplitude * g / w^2, ~38 m.
    w = 2 * np.pi / period
    assert np.abs(p[2]).max() == pytest.approx(spec.heave_amplitude_g * g() / w**2, rel=1e-6)
    assert 37.0 < np.abs(p[2]).max() < 39.0


def test_rotations_follow_the_spec_and_eq_4_1():
    spec = frames.thesis_ship_motion()
    t = np.linspace(0.0, 21.0, 4001)
    roll, roll_rate, roll_acc = frames.roll_motion(spec, t)
    pitch, _, _ = frames.pitch_motion(spec, t)
    np.testing.assert_allclose(
        roll, np.radians(spec.roll_amplitude_deg) * np.sin(2 * np.pi * t / spec.roll_period_s),
        atol=1e-15,
    )
    np.testing.assert_allclose(
        pitch, np.radians(spec.pitch_amplitude_deg) * np.sin(2 * np.pi * t / spec.pitch_period_s),
        atol=1e-15,
    )
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(roll, dt)[1:-1], roll_rate[1:-1], atol=1e-6)
    np.testing.assert_allclose(np.gradient(roll_rate, dt)[1:-1], roll_acc[1:-1], atol=1e-6)
    # Eq. 4.1 with R_x, R_y the coordinate transformations (transposes of the
    # active rotations): g_B = Rx(roll)^T Ry(pitch)^T [0, 0, -g] + field term,
    # with the field term rotated into base axes (level-frame translation).
    for ti in (0.0, 3.1, 7.7, 15.2):
        p_, r_ = frames.base_tilt(spec, ti)
        cr, sr, cp, sp = math.cos(r_), math.sin(r_), math.cos(p_), math.sin(p_)
        Rx_T = np.array([[1, 0, 0], [0, cr, sr], [0, -sr, cr]])
        Ry_T = np.array([[cp, 0, -sp], [0, 1, 0], [sp, 0, cp]])
        expected = Rx_T @ Ry_T @ (np.array([0, 0, -g()]) + frames.translational_field_term(spec, ti))
        np.testing.assert_allclose(frames.gravity_in_base(spec, ti), expected, atol=1e-12)
        np.testing.assert_allclose(frames.tilt_from_rotation(frames.R_WB(p_, r_)), [p_, r_], atol=1e-14)
        np.testing.assert_allclose(
            frames.field_from_sensors([p_, r_], frames.base_acceleration_in_base(spec, ti)),
            frames.gravity_in_base(spec, ti),
            atol=1e-12,
        )
    # Positive roll lifts the base's +y side: gravity gets a -y component.
    field = frames.field_from_sensors([0.0, math.radians(10.0)], np.zeros(3))
    assert field[1] < 0 and field[2] < 0
    # Positive pitch (about +y) lowers the +x side: gravity gets a +x component.
    field = frames.field_from_sensors([math.radians(10.0), 0.0], np.zeros(3))
    assert field[0] > 0


def test_deck_frame_is_the_rotation_about_the_base_origin():
    plant = MultibodyPlant(TIME_STEP)
    deck = add_ship_deck(plant, load_arm(DEFAULT_ARM))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    spec = frames.thesis_ship_motion()
    for t in (1.3, 4.0, 12.9):
        deck.set_state(plant, context, spec, t)
        X_WB = deck.deck_body.EvalPoseInWorld(context)
        pitch, roll = frames.base_tilt(spec, t)
        np.testing.assert_allclose(X_WB.rotation().matrix(), frames.R_WB(pitch, roll), atol=1e-14)
        np.testing.assert_allclose(X_WB.translation(), frames.base_translation(spec, t)[0], atol=1e-12)
        np.testing.assert_allclose(deck.joint_velocities(plant, context), frames.deck_velocities(spec, t))
    names = [plant.get_joint_actuator(JointActuatorIndex(i)).joint().name()
             for i in range(plant.num_actuators())]
    assert tuple(names) == frames.DECK_JOINT_NAMES  # desired-state order
    assert all(a.has_controller() for a in deck.actuators)


def test_add_ship_deck_needs_a_discrete_plant():
    with pytest.raises(ValueError, match="discrete"):
        add_ship_deck(MultibodyPlant(0.0), load_arm(DEFAULT_ARM))


BAD_SPECS = [
    ("roll_period_s", -20.8, "roll_period_s"),
    ("heave_amplitude_g", float("nan"), "heave_amplitude_g"),
    ("pitch_phase_deg", float("inf"), "pitch_phase_deg"),
    ("sway_amplitude_g", -0.1, "sway_amplitude_g"),
    ("surge_period_s", 0.0, "surge_period_s"),  # amplitude > 0 needs a period
    ("roll_amplitude_deg", 75.0, "roll_amplitude_deg"),
    ("pitch_period_s", "10.5", "pitch_period_s"),
]


@pytest.mark.parametrize("field,value,named", BAD_SPECS)
def test_validate_names_the_bad_field(field, value, named):
    spec = dataclasses.replace(frames.thesis_ship_motion(), **{field: value})
    with pytest.raises(ShipMotionError, match=rf"ship_motion\.{named}"):
        spec.validate()
    with pytest.raises(ShipMotionError, match=named):
        ShipMotionDriver(spec, TIME_STEP)


def test_validate_accepts_zero_and_off_components():
    """A component of amplitude 0 needs no period and is off: the deck does not move on its axis."""
    t = np.linspace(0.0, 16.0, 65)
    for still in (frames.ShipMotionSpec(), frames.ShipMotionSpec(roll_amplitude_deg=0.0, roll_period_s=0.0)):
        assert still.validate() is still and still.is_zero()
        np.testing.assert_array_equal(frames.deck_positions(still, t), np.zeros((5, len(t))))
        np.testing.assert_array_equal(frames.deck_accelerations(still, t), np.zeros((5, len(t))))
    heave = frames.ShipMotionSpec(heave_amplitude_g=0.1, heave_period_s=8.0, heave_phase_deg=-90)
    assert heave.validate() is heave and not heave.is_zero()
    # Eq. 4.1's field term 0.1 g sin(w t - 90 deg) is the deck's acceleration -0.1 g sin(w t - 90 deg)
    # = 0.1 g cos(w t): heave alone, every other axis still.
    a = frames.deck_accelerations(heave, t)
    np.testing.assert_allclose(a[2], 0.1 * g() * np.cos(2.0 * math.pi * t / 8.0), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a[[0, 1, 3, 4]], np.zeros((4, len(t))))
    assert ShipMotionDriver(heave, TIME_STEP).spec == heave
    # the tilt bound is strict: just below 60 deg is accepted (75 deg is refused in BAD_SPECS)
    steep = frames.ShipMotionSpec(roll_amplitude_deg=59.9, roll_period_s=10.0)
    assert steep.validate() is steep
    with pytest.raises(ShipMotionError, match="roll_amplitude_deg: 60.0 must be below 60 deg"):
        frames.ShipMotionSpec(roll_amplitude_deg=60.0, roll_period_s=10.0).validate()


# --------------------------------------------------------------------------
# Closed loop: the arm on the moving deck
# --------------------------------------------------------------------------
def build_arm_on_deck(spec, payload="heavy", time_step=TIME_STEP):
    rig = build_held_arm(load_arm(DEFAULT_ARM), spec, payload, time_step, arm_kp=ARM_KP, arm_kd=ARM_KD)
    builder, plant, deck, arm, driver = rig.builder, rig.plant, rig.deck, rig.arm, rig.driver
    logs = {
        name: LogVectorOutput(driver.GetOutputPort(name), builder, time_step)
        for name in ("base_tilt", "base_acceleration", "gravity_in_base")
    }
    logs["deck"] = LogVectorOutput(plant.get_state_output_port(deck.model_instance), builder, time_step)
    logs["arm"] = LogVectorOutput(plant.get_state_output_port(arm), builder, time_step)
    diagram = builder.Build()  # no algebraic loop: plant -> driver -> holding torque -> plant
    return diagram, plant, deck, arm, driver, logs, rig.q


@pytest.fixture(scope="module")
def one_roll_period():
    spec = frames.thesis_ship_motion()
    diagram, plant, deck, arm, driver, logs, q_A = build_arm_on_deck(spec)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, arm, q_A)
    deck.set_state(plant, plant_context, spec, 0.0)
    simulator.Initialize()
    simulator.AdvanceTo(spec.roll_period_s)
    data = {name: log.FindLog(context) for name, log in logs.items()}
    return spec, data, q_A, driver, diagram, context


def test_driver_feeds_the_desired_state_one_step_ahead(one_roll_period):
    spec, _, _, driver, diagram, context = one_roll_period
    driver_context = driver.GetMyContextFromRoot(context)
    t = context.get_time()
    np.testing.assert_allclose(
        driver.GetOutputPort("deck_desired_state").Eval(driver_context),
        frames.deck_desired_state(spec, t + TIME_STEP),
    )


def test_deck_tracks_the_commanded_motion(one_roll_period):
    spec, data, _, _, _, _ = one_roll_period
    log = data["deck"]
    t = log.sample_times()
    q = log.data()[:5]
    q_cmd = np.array([frames.deck_positions(spec, ti) for ti in t]).T
    error = np.abs(q - q_cmd).max(axis=1)
    print("\ndeck tracking error max: x %.2e m, y %.2e m, z %.2e m, pitch %.2e rad, roll %.2e rad"
          % tuple(error))
    assert error[:3].max() < 1e-5  # m (10 um of a 38 m heave)
    assert error[3:].max() < 1e-5  # rad (0.6 mdeg)


def test_measured_tilt_is_the_commanded_within_one_percent(one_roll_period):
    spec, data, _, _, _, _ = one_roll_period
    log = data["base_tilt"]
    t = log.sample_times()
    measured = log.data()
    commanded = np.array([frames.base_tilt(spec, ti) for ti in t]).T
    amplitude = np.radians([spec.pitch_amplitude_deg, spec.roll_amplitude_deg])
    relative = np.abs(measured - commanded).max(axis=1) / amplitude
    print("\ntilt error / amplitude: pitch %.2e, roll %.2e" % tuple(relative))
    assert relative.max() < TOLERANCE
    # Over the whole record, the measured amplitudes are the thesis's.
    np.testing.assert_allclose(np.abs(measured).max(axis=1), amplitude, rtol=TOLERANCE)


def test_measured_base_acceleration_is_the_commanded_within_one_percent(one_roll_period):
    spec, data, _, _, _, _ = one_roll_period
    t = data["base_acceleration"].sample_times()
    a_B = data["base_acceleration"].data()
    tilt = data["base_tilt"].data()
    amplitude = g() * np.array([spec.surge_amplitude_g, spec.sway_amplitude_g, spec.heave_amplitude_g])
    # (1) In base coordinates, against the commanded R_BW a_W.
    commanded_B = np.array([frames.base_acceleration_in_base(spec, ti) for ti in t]).T
    relative_B = np.abs(a_B - commanded_B).max(axis=1) / amplitude
    # (2) Rotated back to the level frame with the MEASURED tilt, against the
    # commanded sinusoids -amplitude g sin(w t) themselves.
    a_W = np.array([frames.R_WB(p, r) @ a for p, r, a in zip(tilt[0], tilt[1], a_B.T)]).T
    sinusoids = frames.base_translation(spec, t)[2]
    relative_W = np.abs(a_W - sinusoids).max(axis=1) / amplitude
    print("\nbase acceleration error / amplitude, base axes: x %.2e y %.2e z %.2e" % tuple(relative_B))
    print("base acceleration error / amplitude, level axes: x %.2e y %.2e z %.2e" % tuple(relative_W))
    assert relative_B.max() < TOLERANCE
    assert relative_W.max() < TOLERANCE
    np.testing.assert_allclose(np.abs(a_W).max(axis=1), amplitude, rtol=TOLERANCE)
    # The departure from Eq. 4.1 (level-frame translation): in base axes the
    # reading is not the bare sinusoid; report how far it is.
    departure = np.abs(a_B - sinusoids).max(axis=1) / g()
    print("base-axes reading minus bare sinusoid (g): x %.3f y %.3f z %.3f" % tuple(departure))


def test_measured_gravity_in_base_is_the_eq_3_4_field(one_roll_period):
    spec, data, _, _, _, _ = one_roll_period
    t = data["gravity_in_base"].sample_times()
    measured = data["gravity_in_base"].data()
    commanded = np.array([frames.gravity_in_base(spec, ti) for ti in t]).T
    error = np.abs(measured - commanded).max(axis=1)
    print("\ngravity_in_base error (m/s^2): %.2e %.2e %.2e" % tuple(error))
    # 1 % of the smallest translational amplitude (surge, 0.078 g).
    assert error.max() < TOLERANCE * g() * spec.surge_amplitude_g


def test_arm_stays_still_on_the_moving_deck(one_roll_period):
    _, data, q_A, _, _, _ = one_roll_period
    q = data["arm"].data()[:6]
    deviation = np.abs(q - q_A[:, None]).max(axis=1)
    print("\narm joint deviation max:", np.array2string(deviation, precision=2))
    assert deviation.max() < 1e-3


def test_sensors_read_the_plant_not_the_command():
    """With a deliberately soft deck the sensors follow the plant's real deck."""
    spec = frames.thesis_ship_motion()
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(TIME_STEP))
    arm = load_arm(DEFAULT_ARM)
    deck = add_ship_deck(plant, arm, gains=default_deck_gains(arm, natural_frequency_hz=0.5))
    plant.Finalize()
    driver = connect_ship_motion(builder, plant, deck, spec, weight_feedforward=False)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    deck.set_state(plant, plant_context, spec, 0.0)
    simulator.AdvanceTo(2.0)
    driver_context = driver.GetMyContextFromRoot(context)
    q = deck.joint_positions(plant, plant_context)
    commanded = frames.deck_positions(spec, 2.0)
    assert abs(q[2] - commanded[2]) > 0.1  # the soft deck sags under its weight
    np.testing.assert_allclose(driver.GetOutputPort("base_tilt").Eval(driver_context), q[3:], atol=1e-12)
    a_W = plant.get_generalized_acceleration_output_port(deck.model_instance).Eval(plant_context)[:3]
    R_BW = frames.R_BW(q[3], q[4])
    np.testing.assert_allclose(
        driver.GetOutputPort("base_acceleration").Eval(driver_context), R_BW @ a_W, atol=1e-9
    )


def test_spec_loads_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    spec = yaml_load_typed(schema=frames.ShipMotionSpec, data="roll_amplitude_deg: 13.0\nroll_period_s: 20.8\n")
    assert spec.validate().roll_period_s == 20.8 and spec.heave_amplitude_g == 0.0
