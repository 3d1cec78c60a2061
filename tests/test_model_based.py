"""The model-based feed-forward variant (issue 15): tau_ff, the rate gyros, the switch, the effect.

tau_ff is checked against an independent inverse dynamics (a free-floating
base instead of the block's BallRpyJoint); the tracking effect on shortened
runs of the heavy-payload task (the thesis's design against the model-based
variant on the same commands).
"""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces
from pydrake.multibody.tree import QuaternionFloatingJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import LogVectorOutput

from shipcrane_drake.config.commands import CommandSegment
from shipcrane_drake.config.faults import BaseSensorFault, FaultConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.ship_wiring import build_held_arm
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.model.manipulator import add_manipulator
from shipcrane_drake.model.parameters import manipulator_parameters
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.scenarios.scenario import Variant, load_scenario
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.systems.model_based_feedforward import ModelBasedFeedforward
from shipcrane_drake.systems.sensor_faults import GyroFaultBlock

H = 1e-3


def _feedforward_output(block, q, v_samples, w_samples, v_filtered=np.zeros(6)):
    """tau_ff after feeding the sampled q-dot_d and w, one per period (q_d held)."""
    context = block.CreateDefaultContext()
    simulator = Simulator(block, context)
    block.GetInputPort("q_desired").FixValue(context, q)
    block.GetInputPort("v_desired_filtered").FixValue(context, v_filtered)
    for k, (v, w) in enumerate(zip(v_samples, w_samples)):
        block.GetInputPort("v_desired").FixValue(context, v)
        block.GetInputPort("base_angular_velocity").FixValue(context, w)
        simulator.AdvanceTo(k * H)
    return block.GetOutputPort("tau_feedforward").Eval(context), block.GetOutputPort("q_ddot_desired").Eval(context)


def _free_base_inverse_dynamics(payload, q, v, vdot, w, alpha):
    """The arm's joint torques on a free-floating, gravity-free base turning at w, alpha (independent model)."""
    plant = MultibodyPlant(0.0)
    base = plant.AddRigidBody("base_body", SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidSphere(1.0)))
    plant.AddJoint(QuaternionFloatingJoint("free", plant.world_frame(), base.body_frame()))
    add_manipulator(plant, payload, base_parent_frame=base.body_frame())
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.concatenate([[1.0, 0, 0, 0], np.zeros(3), q]))
    plant.SetVelocities(context, np.concatenate([w, np.zeros(3), v]))
    tau = plant.CalcInverseDynamics(context, np.concatenate([alpha, np.zeros(3), vdot]), MultibodyForces(plant))
    return tau[6:]


@pytest.mark.parametrize("payload", ["heavy", "light"])
def test_tau_ff_is_the_inverse_dynamics_of_the_desired_motion(payload):
    """A q-dot_d ramp (known q-ddot) on a fixed base: tau_ff = M(q_d) q-ddot + C(q_d, q-dot_d) q-dot_d, to 1e-9."""
    q = manipulator_parameters().pose("A") + np.array([0.1, -0.05, 0.2, 0.3, -0.2, 0.4])
    qdd = np.array([0.3, -0.2, 0.05, 0.5, -0.4, 0.8])
    v0 = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06])
    samples = [v0 + qdd * H * k for k in range(5)]
    block = ModelBasedFeedforward(payload, H)
    tau, qdd_read = _feedforward_output(block, q, samples, [np.zeros(3)] * 5)
    np.testing.assert_allclose(qdd_read, qdd, rtol=1e-9)
    model = ControllerModel(payload)
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    model.plant.SetVelocities(context, samples[-1])
    expected = model.mass_matrix(q) @ qdd + model.plant.CalcBiasTerm(context)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)


def test_tau_ff_adds_the_decks_rotation_terms():
    """w and alpha of the base: tau_ff equals a free-floating base's inverse dynamics (1e-9), and they matter."""
    q = manipulator_parameters().pose("A")
    v = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06])
    alpha = np.array([0.04, -0.03, 0.02])
    w0 = np.array([0.05, 0.08, -0.01])
    ws = [w0 + alpha * H * k for k in range(5)]
    tau, _ = _feedforward_output(ModelBasedFeedforward("heavy", H), q, [v] * 5, ws)
    expected = _free_base_inverse_dynamics("heavy", q, v, np.zeros(6), ws[-1], alpha)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)
    fixed, _ = _feedforward_output(ModelBasedFeedforward("heavy", H), q, [v] * 5, [np.zeros(3)] * 5)
    assert np.linalg.norm(tau - fixed) > 100.0  # N m: the deck's rotation is not negligible for 3000 lb


def test_velocity_feedforward_is_kd2_minus_kd1_times_the_filtered_desired_velocity():
    q = manipulator_parameters().pose("A")
    gains = np.array([70000.0, 65000, 21000, 10300, 10800, 2200])
    vf = np.array([0.01, -0.02, 0.03, 0.04, -0.05, 0.06])
    zeros = [np.zeros(6)] * 3
    with_v, _ = _feedforward_output(ModelBasedFeedforward("heavy", H, velocity_gains=gains), q, zeros,
                                    [np.zeros(3)] * 3, vf)
    without, _ = _feedforward_output(ModelBasedFeedforward("heavy", H), q, zeros, [np.zeros(3)] * 3, vf)
    np.testing.assert_allclose(with_v - without, gains * vf, rtol=1e-12)


def test_rate_gyros_read_the_decks_angular_velocity_in_base_coordinates():
    rig = build_held_arm(thesis_ship_motion(), "light", H, arm_kp=1e8, arm_kd=1e6)
    gyro_log = LogVectorOutput(rig.driver.GetOutputPort("base_angular_velocity"), rig.builder, 0.05)
    diagram = rig.builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(3.0)
    context = diagram.GetSubsystemContext(rig.plant, simulator.get_context())
    deck = rig.plant.GetBodyByName("deck", rig.deck.model_instance)
    X_WB = deck.EvalPoseInWorld(context)
    w_B = X_WB.rotation().inverse() @ deck.EvalSpatialVelocityInWorld(context).rotational()
    read = gyro_log.FindLog(simulator.get_context()).data()[:, -1]
    assert np.linalg.norm(w_B) > 1e-3
    np.testing.assert_allclose(read, w_B, atol=1e-3 * np.linalg.norm(w_B))


def test_gyro_faults_are_validated_and_applied():
    fault = BaseSensorFault(gyro_bias_deg_s=[1.0, 0.0, -2.0])
    assert fault.validate("faults.base_sensors") == [] and fault.has_gyro_fault()
    assert not BaseSensorFault(tilt_noise_deg=0.1).has_gyro_fault()
    problems = BaseSensorFault(gyro_noise_deg_s=-1.0, gyro_bias_deg_s=[1.0]).validate("faults.base_sensors")
    assert any("gyro_noise_deg_s" in p for p in problems) and any("gyro_bias_deg_s" in p for p in problems)
    block = GyroFaultBlock(fault, H, seed=(0, 5))
    context = block.CreateDefaultContext()
    block.get_input_port().FixValue(context, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(block.get_output_port().Eval(context), np.array([0.1, 0.2, 0.3]) + np.deg2rad([1, 0, -2]))


def _short_heavy(commands=None, **switches):
    scenario = load_scenario("heavy-payload")
    variant = Variant(name="probe", max_segments=1)
    config = scenario.diagram_config(variant)
    if commands is not None:
        config.commands = commands
    for name, value in switches.items():
        setattr(config, name, value)
    return scenario, variant, config


def test_the_switch_defaults_to_the_thesis_and_adds_nothing():
    scenario, variant, config = _short_heavy()
    assert config.controller == "thesis"
    _, thesis = build_diagram(config, logging=False)
    _, model_based = build_diagram(dataclasses.replace(config, controller="model_based"), logging=False)
    assert "ModelBasedFeedforward" not in thesis.systems and "ModelBasedFeedforward" in model_based.systems
    assert set(model_based.systems) - set(thesis.systems) == {"ModelBasedFeedforward", "tau_pid_plus_feedforward"}
    with pytest.raises(ConfigError, match="controller"):
        build_diagram(dataclasses.replace(config, controller="computed_torque"), logging=False)
    assert load_scenario("heavy-payload", overrides=["diagram.controller=model_based"]).diagram.controller == "model_based"
    assert scenario.diagram_config(Variant(controller="model_based")).controller == "model_based"


def test_thesis_controller_logs_are_unchanged_by_the_new_fields():
    """controller: thesis ignores velocity_feedforward and the gyro faults: the same logs bit for bit."""
    segment = CommandSegment(name="A-B", duration_s=0.5, translation_m=[0.0, 0.0, -0.02])
    _, _, config = _short_heavy([segment])
    scenario, variant, _ = _short_heavy()
    first = run_study(scenario, variant, config).result.signals
    changed = dataclasses.replace(config, velocity_feedforward=False,
                                  faults=FaultConfig(base_sensors=BaseSensorFault(gyro_noise_deg_s=1.0)))
    second = run_study(scenario, variant, changed).result.signals
    for name in first:
        if name in second:
            assert np.array_equal(first[name][1], second[name][1]), name


def test_exact_model_on_a_frictionless_plant_cuts_the_tracking_error_5x():
    """Heavy A-B (0.1 m lowering in 2 s), frictionless plant, no friction compensation, perfect sensors."""
    peaks = {}
    for controller in ("thesis", "model_based"):
        scenario, variant, config = _short_heavy(plant_friction=False, friction_compensation=False,
                                                 controller=controller)
        peaks[controller] = run_study(scenario, variant, config).metrics["peak_translational_error_m"]
    assert peaks["model_based"] * 5 <= peaks["thesis"], peaks


def test_model_based_halves_the_heavy_b_to_c_miss():
    """A-B then B-C's first 2.5 s (where the thesis's 2.64 cm A-E peak is, 1.85 s into B-C): <= 1.32 cm,
    and B-C's own peak at least halved."""
    scenario = load_scenario("heavy-payload")
    scenario.duration_s = 4.5
    runs = {c: run_study(scenario, Variant(name=c, controller=c, max_segments=2)).metrics
            for c in ("thesis", "model_based")}
    b_to_c = {c: next(s for s in m["segments"] if s["name"] == "B-C")["peak_translational_error_m"]
              for c, m in runs.items()}
    assert runs["thesis"]["peak_translational_error_m"] > 0.0132  # the lag the variant must remove
    assert runs["model_based"]["peak_translational_error_m"] <= 0.0132
    assert b_to_c["model_based"] * 2 <= b_to_c["thesis"], b_to_c


def test_model_based_brings_a_joint_5_turn_under_one_degree():
    """C-D's joint-5 ramp at its peak speed (30 deg in 4 s, as 60 deg in 8 s): the orientation lag."""
    turn = CommandSegment(name="C-D", mode="joint", duration_s=4.0,
                          joint_delta_deg=[0, 0, 0, 0, 30.0, 0])
    peaks = {}
    for controller in ("thesis", "model_based"):
        scenario, variant, config = _short_heavy([turn], controller=controller)
        peaks[controller] = run_study(scenario, variant, config).metrics["peak_orientation_error_deg"]
    assert peaks["thesis"] > 1.0 and peaks["model_based"] < 1.0, peaks


def test_the_report_puts_the_model_based_variant_beside_the_thesis_design_per_segment():
    from shipcrane_drake.report.findings import model_based_comparison  # deferred: the report layer, one test

    scenario = load_scenario("heavy-payload")
    assert [v.controller for v in scenario.variants].count("model_based") == 1
    assert scenario.variants[0].controller is None  # the thesis's design stays the main variant

    def result(controller, peaks):
        segments = [{"name": n, "start_s": float(i), "end_s": i + 1.0, "peak_translational_error_m": p,
                     "peak_orientation_error_deg": 10 * p} for i, (n, p) in enumerate(peaks)]
        metrics = {"segments": segments, "peak_translational_error_m": max(p for _, p in peaks),
                   "mean_translational_error_m": 0.001, "peak_orientation_error_deg": 10 * max(p for _, p in peaks)}
        if controller:
            metrics["controller"] = controller
        return {"metrics": metrics}

    results = {"compensated": result(None, [("A-B", 0.02), ("B-C", 0.03)]),
               "model-based": result("model_based", [("A-B", 0.01), ("B-C", 0.005)]),
               "frictionless": result(None, [("A-B", 0.02), ("B-C", 0.02)])}
    table = model_based_comparison(scenario, results, {})
    assert (table["base"], table["model_based"]) == ("compensated", "model-based")
    assert [r["name"] for r in table["rows"]] == ["A-B", "B-C", "all"]
    assert table["rows"][1]["peak_m"] == (0.03, 0.005) and table["rows"][2]["peak_m"] == (0.03, 0.01)
    assert model_based_comparison(scenario, {"compensated": results["compensated"]}, {}) is None


def test_loop_analysis_the_exact_feedforward_removes_the_ramp_lag_and_an_error_scales_it():
    from shipcrane_drake.gains.joint_gains import table_gains
    from shipcrane_drake.gains.loop_analysis import analyse_gains, tracking_lags

    gains = table_gains("heavy")
    analysis = analyse_gains("heavy", manipulator_parameters().pose("A"), gains)
    joint5 = analysis.joints[4]  # direct drive: no torque loop, so the exact numerator is zero
    speed = np.deg2rad(10.0)  # C-D: 60 deg in 8 s, trapezoid
    exact = {lag.case: lag for lag in tracking_lags(joint5, speed, 2.0, 0.0)}
    off = {lag.case: lag for lag in tracking_lags(joint5, speed, 2.0, 0.1)}
    off2 = {lag.case: lag for lag in tracking_lags(joint5, speed, 2.0, 0.2)}
    kp, kd1, kd2, limit = gains.kp[4], gains.kd1[4], gains.kd2[4], gains.integral_limits[4]
    # Eq. 2.12's limit binds: the steady lag of the thesis's design, the heavy orientation peak's origin.
    assert exact["thesis"].limited_lag == pytest.approx(((kd2 - kd1) * speed - limit) / kp, rel=1e-12)
    assert np.degrees(exact["thesis"].limited_lag) > 2.0
    assert exact["model-based"].peak_lag < 1e-9 * exact["thesis"].peak_lag
    assert exact["model-based"].limited_lag == 0.0 and off["model-based"].limited_lag == 0.0
    assert off2["model-based"].peak_lag == pytest.approx(2 * off["model-based"].peak_lag, rel=1e-6)
    assert off["model-based"].peak_lag == pytest.approx(0.1 * exact["thesis"].peak_lag, rel=0.05)
    assert exact["rigid-body"].peak_lag > 0.9 * exact["thesis"].peak_lag  # the acceleration part is small


def test_on_the_deck_the_feedforward_reads_the_faulted_gyros():
    scenario = load_scenario("ship-motion")
    scenario.duration_s = 0.2
    variant = Variant(name="probe", controller="model_based", max_segments=1)
    config = scenario.diagram_config(variant)
    config.faults = FaultConfig(base_sensors=BaseSensorFault(gyro_bias_deg_s=[0.5, 0.0, 0.0]))
    run = run_study(scenario, variant, config)
    assert run.metrics["controller"] == "model_based"
    _, gyros = run.result.signals["base_angular_velocity_measured"]
    # The reading is the deck's roll rate (13 deg, 20.8 s: 2 pi 13 / 20.8 deg/s at t = 0) plus the bias.
    assert gyros[0, 0] == pytest.approx(np.deg2rad(0.5 + 2 * np.pi * 13.0 / 20.8), rel=1e-3)
