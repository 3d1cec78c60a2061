"""The model-based feed-forward variant (issue 15): tau_ff, the rate gyros, the switch, the effect.

tau_ff is checked against an independent inverse dynamics (a free-floating
base instead of the block's BallRpyJoint); the tracking effect on shortened
runs of the heavy-payload task (the thesis's design against the model-based
variant on the same commands). The controller models' errors (faults.payload_model, link_model) against
an independent Newton-Euler sum of the believed bodies; the deck-sensor lag against the true signals.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces
from pydrake.multibody.tree import JacobianWrtVariable, QuaternionFloatingJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import LogVectorOutput

from shipcrane_drake.config.commands import CommandSegment
from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.config.faults import BaseSensorFault, FaultConfig, LinkModelError, PayloadModelError
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.ship_wiring import build_held_arm
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.model.controller_model import ControllerModel, ModelError
from shipcrane_drake.model.manipulator import add_manipulator, resolve_payload
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.scenarios.checks import scenario_problems
from shipcrane_drake.scenarios.scenario import Variant, load_scenario, parse_scenario
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.sweeps.plan import plan_sweep
from shipcrane_drake.sweeps.spec import load_sweep_spec
from shipcrane_drake.systems.model_based_feedforward import ModelBasedFeedforward
from shipcrane_drake.systems.sensor_faults import GyroFaultBlock
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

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
    add_manipulator(plant, ARM, payload, base_parent_frame=base.body_frame())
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
    q = ARM.pose("A") + np.array([0.1, -0.05, 0.2, 0.3, -0.2, 0.4])
    qdd = np.array([0.3, -0.2, 0.05, 0.5, -0.4, 0.8])
    v0 = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06])
    samples = [v0 + qdd * H * k for k in range(5)]
    block = ModelBasedFeedforward(ARM, payload, H)
    tau, qdd_read = _feedforward_output(block, q, samples, [np.zeros(3)] * 5)
    np.testing.assert_allclose(qdd_read, qdd, rtol=1e-9)
    model = ControllerModel(ARM, payload)
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    model.plant.SetVelocities(context, samples[-1])
    expected = model.mass_matrix(q) @ qdd + model.plant.CalcBiasTerm(context)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)


def test_tau_ff_adds_the_decks_rotation_terms():
    """w and alpha of the base: tau_ff equals a free-floating base's inverse dynamics (1e-9), and they matter."""
    q = ARM.pose("A")
    v = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06])
    alpha = np.array([0.04, -0.03, 0.02])
    w0 = np.array([0.05, 0.08, -0.01])
    ws = [w0 + alpha * H * k for k in range(5)]
    tau, _ = _feedforward_output(ModelBasedFeedforward(ARM, "heavy", H), q, [v] * 5, ws)
    expected = _free_base_inverse_dynamics("heavy", q, v, np.zeros(6), ws[-1], alpha)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)
    fixed, _ = _feedforward_output(ModelBasedFeedforward(ARM, "heavy", H), q, [v] * 5, [np.zeros(3)] * 5)
    assert np.linalg.norm(tau - fixed) > 100.0  # N m: the deck's rotation is not negligible for 3000 lb


def test_velocity_feedforward_is_kd2_minus_kd1_times_the_filtered_desired_velocity():
    q = ARM.pose("A")
    gains = np.array([70000.0, 65000, 21000, 10300, 10800, 2200])
    vf = np.array([0.01, -0.02, 0.03, 0.04, -0.05, 0.06])
    zeros = [np.zeros(6)] * 3
    with_v, _ = _feedforward_output(ModelBasedFeedforward(ARM, "heavy", H, velocity_gains=gains), q, zeros,
                                    [np.zeros(3)] * 3, vf)
    without, _ = _feedforward_output(ModelBasedFeedforward(ARM, "heavy", H), q, zeros, [np.zeros(3)] * 3, vf)
    np.testing.assert_allclose(with_v - without, gains * vf, rtol=1e-12)


def test_rate_gyros_read_the_decks_angular_velocity_in_base_coordinates():
    rig = build_held_arm(ARM, thesis_ship_motion(), "light", H, arm_kp=1e8, arm_kd=1e6)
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

    gains = table_gains(ARM, "heavy")
    analysis = analyse_gains(ARM, "heavy", ARM.pose("A"), gains)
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


# ---- model errors of the controller's models (issue 15, item 3) ------------------------------------
LINK_ERRORS = [0.1, -0.08, 0.06, -0.1, 0.09, -0.05]
PAYLOAD_ERROR, COM_OFFSET = -0.1, [0.04, -0.03, 0.05]


def _believed_inertias(payload, links=LINK_ERRORS, payload_error=PAYLOAD_ERROR, offset=COM_OFFSET):
    """body name -> (mass, COM, rotational inertia about the body origin), body frame: the believed
    links (Table A.2 x (1 + e)) and payload (mass and central inertia x (1 + e), COM + d), from the
    plant's defaults and the payload's Table A.3 entries, in numpy."""
    model = ControllerModel(ARM, payload)
    believed = {}
    for i, error in enumerate(links, start=1):
        M = model.plant.GetBodyByName(f"link_{i}").default_spatial_inertia()
        believed[f"link_{i}"] = ((1 + error) * M.get_mass(), M.get_com(),
                                 (1 + error) * M.CalcRotationalInertia().CopyToFullMatrix3())
    spec = resolve_payload(ARM, payload)
    mass, com = (1 + payload_error) * spec.mass_kg, np.add(spec.com_m, offset)
    central = (1 + payload_error) * spec.inertia_kgm2.matrix()
    believed["payload"] = (mass, com, central + mass * (com @ com * np.eye(3) - np.outer(com, com)))
    return model, believed


def _newton_euler(payload, q, v, vdot, **errors):
    """sum_b J_b^T F_b of the believed bodies on the true arm's kinematics, fixed base, no gravity:
    F_b about the body origin o: [I_o alpha + m c x a_o + w x I_o w; m (a_o + alpha x c + w x (w x c))]."""
    model, believed = _believed_inertias(payload, **errors)
    plant, context, world = model.plant, model.plant.CreateDefaultContext(), model.plant.world_frame()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    tau = np.zeros(6)
    for name, (mass, com_B, inertia_B) in believed.items():
        frame = plant.GetBodyByName(name).body_frame()
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        bias = plant.CalcBiasSpatialAcceleration(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        A, V = J @ vdot + bias.get_coeffs(), J @ v
        R = frame.CalcRotationMatrixInWorld(context).matrix()
        c, inertia = R @ com_B, R @ inertia_B @ R.T
        alpha, a_o, w = A[:3], A[3:], V[:3]
        torque = inertia @ alpha + mass * np.cross(c, a_o) + np.cross(w, inertia @ w)
        force = mass * (a_o + np.cross(alpha, c) + np.cross(w, np.cross(w, c)))
        tau += J.T @ np.concatenate([torque, force])
    return tau


def _model_error():
    return ModelError(link_scales=tuple(1 + e for e in LINK_ERRORS), payload_mass_error=PAYLOAD_ERROR,
                      payload_com_offset_m=tuple(COM_OFFSET))


def test_the_independent_newton_euler_sum_is_the_exact_models_inverse_dynamics():
    """The test's own model checked: with no error it gives M q-ddot + C q-dot of the controller's plant."""
    q = ARM.pose("A") + np.array([0.1, -0.05, 0.2, 0.3, -0.2, 0.4])
    v, qdd = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06]), np.array([0.3, -0.2, 0.05, 0.5, -0.4, 0.8])
    tau = _newton_euler("light", q, v, qdd, links=[0.0] * 6, payload_error=0.0, offset=[0.0] * 3)
    model = ControllerModel(ARM, "light")
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    model.plant.SetVelocities(context, v)
    expected = model.mass_matrix(q) @ qdd + model.plant.CalcBiasTerm(context)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)


@pytest.mark.parametrize("payload", ["heavy", "light"])
def test_tau_ff_of_an_erroneous_model_is_that_models_inverse_dynamics(payload):
    """Links x (1 + e_i), payload mass x 0.9 and COM + d: tau_ff equals the believed bodies' Newton-Euler
    sum to 1e-9, and differs from the exact model's by more than 2 %."""
    q = ARM.pose("A") + np.array([0.1, -0.05, 0.2, 0.3, -0.2, 0.4])
    qdd = np.array([0.3, -0.2, 0.05, 0.5, -0.4, 0.8])
    v0 = np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.06])
    samples = [v0 + qdd * H * k for k in range(5)]
    tau, _ = _feedforward_output(ModelBasedFeedforward(ARM, payload, H, model_error=_model_error()), q, samples,
                                 [np.zeros(3)] * 5)
    expected = _newton_euler(payload, q, samples[-1], qdd)
    assert np.linalg.norm(tau - expected) <= 1e-9 * np.linalg.norm(expected)
    exact, _ = _feedforward_output(ModelBasedFeedforward(ARM, payload, H), q, samples, [np.zeros(3)] * 5)
    assert np.linalg.norm(tau - exact) > 0.02 * np.linalg.norm(exact)


def test_a_heavier_belief_than_3000_lb_is_possible():
    """+10 % of the 3000 lb payload: no plant of it could be built (validate_payload), the parameters can."""
    error = ModelError(payload_mass_error=0.1)
    model = ControllerModel(ARM, "heavy", error)
    assert model.total_mass_kg == pytest.approx(ControllerModel(ARM, "heavy").total_mass_kg
                                                + 0.1 * resolve_payload(ARM, "heavy").mass_kg, rel=1e-12)
    ModelBasedFeedforward(ARM, "heavy", H, model_error=error)  # builds


def test_faults_reach_the_gravity_model_and_the_feedforward_alike():
    """faults.payload_model and faults.link_model: the gravity compensator's G'(q) is the believed bodies'
    sum m_b J_b^T, the feed-forward's inverse dynamics the believed model's; the IK's model and the
    plant keep the truth."""
    faults = FaultConfig(payload_model=PayloadModelError(mass_error=PAYLOAD_ERROR, com_offset_m=COM_OFFSET),
                         link_model=LinkModelError(inertia_error=LINK_ERRORS))
    _, handles = build_diagram(DiagramConfig(payload="light", controller="model_based", faults=faults),
                               logging=False)
    q = handles.q0 + np.array([0.3, 0.2, 0.05, -0.4, 0.5, 0.7])
    model, believed = _believed_inertias("light")
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    field = np.array([0.0, 0.0, -9.81])
    expected = np.zeros(6)
    for name, (mass, com, _) in believed.items():
        J = model.plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, model.plant.GetBodyByName(name).body_frame(), com,
            model.plant.world_frame(), model.plant.world_frame())
        expected -= mass * J.T @ field
    compensator = handles.systems["GravityShipCompensator"]
    got = -compensator.model.gravity_matrix(q) @ field
    assert np.linalg.norm(got - expected) <= 1e-9 * np.linalg.norm(expected)
    assert np.linalg.norm(got + handles.controller_model.gravity_matrix(q) @ field) > 0.02 * np.linalg.norm(got)
    # The feed-forward inside the diagram holds the same belief (its inverse dynamics at rest, w = 0).
    inverse_dynamics = handles.systems["ModelBasedFeedforward"].GetSubsystemByName("inverse_dynamics")
    id_context = inverse_dynamics.CreateDefaultContext()
    qdd = np.array([0.3, -0.2, 0.05, 0.5, -0.4, 0.8])
    inverse_dynamics.get_input_port_estimated_state().FixValue(id_context, np.concatenate(
        [np.zeros(3), q, np.zeros(9)]))
    inverse_dynamics.get_input_port_desired_acceleration().FixValue(id_context, np.concatenate([np.zeros(3), qdd]))
    tau = inverse_dynamics.get_output_port_generalized_force().Eval(id_context)[3:]
    reference = _newton_euler("light", q, np.zeros(6), qdd)
    assert np.linalg.norm(tau - reference) <= 1e-9 * np.linalg.norm(reference)
    truth = ControllerModel(ARM, "light")
    assert handles.controller_model.total_mass_kg == truth.total_mass_kg
    assert handles.plant.CalcTotalMass(handles.plant.CreateDefaultContext()) == pytest.approx(truth.total_mass_kg)


def test_link_model_and_lag_ranges_are_checked():
    assert LinkModelError(inertia_error=[0.1] * 6).validate("faults.link_model") == []
    for bad in ([0.1] * 5, [0.0, 0.0, -0.95, 0.0, 0.0, 0.0], [1.5] + [0.0] * 5, [float("nan")] * 6):
        problems = LinkModelError(inertia_error=bad).validate("faults.link_model")
        assert problems and problems[0].startswith("faults.link_model.inertia_error")
    assert BaseSensorFault(lag_s=0.05).validate("faults.base_sensors") == []
    for bad in (-0.01, 0.2):
        assert BaseSensorFault(lag_s=bad).validate("faults.base_sensors")[0].startswith("faults.base_sensors.lag_s")
    scenario = load_scenario("heavy-payload", ["faults={link_model: {inertia_error: [0, 0, 0, 0, 0, 3]}}"])
    assert any(p.startswith("faults.link_model.inertia_error") for p in scenario_problems(scenario))


def test_lagged_deck_sensors_read_the_deck_as_it_was_lag_s_ago():
    """On the moving deck: the inclinometers, the accelerometer and the gyros the controllers read are the
    deck's true signals lag_s earlier (before t = lag_s: the deck as at t = 0)."""
    scenario = load_scenario("ship-motion")
    config = scenario.diagram_config(Variant(name="probe", controller="model_based", max_segments=1))
    lag = 0.02
    config.faults = FaultConfig(base_sensors=BaseSensorFault(lag_s=lag))
    diagram, handles = build_diagram(config, logging=False)
    simulator = Simulator(diagram)
    root = simulator.get_context()
    handles.initialize(diagram, root)
    base, gravity = handles.systems["base_motion"], handles.systems["GravityShipCompensator"]
    feedforward = handles.systems["ModelBasedFeedforward"]
    ports = {"base_tilt": gravity.GetInputPort("base_tilt"),
             "base_acceleration": gravity.GetInputPort("base_acceleration"),
             "base_angular_velocity": feedforward.GetInputPort("base_angular_velocity")}
    # The deck at t = 0 (the plant's sampled outputs then show its first step from k = 0 on).
    initial = {name: base.GetOutputPort(name).Eval(base.GetMyContextFromRoot(root)).copy() for name in ports}
    true, read = {name: [] for name in ports}, {name: [] for name in ports}
    for k in range(60):
        simulator.AdvanceTo(k * H)
        for name, port in ports.items():
            true[name].append(base.GetOutputPort(name).Eval(base.GetMyContextFromRoot(root)).copy())
            read[name].append(port.Eval(port.get_system().GetMyContextFromRoot(root)).copy())
    steps = round(lag / H)
    for name in ports:
        t, r = np.array(true[name]), np.array(read[name])
        assert np.ptp(t, axis=0).max() > 1e-6, name  # the deck moves
        np.testing.assert_array_equal(r[steps + 1:], t[1:-steps], err_msg=name)
        np.testing.assert_array_equal(r[:steps + 1], np.tile(initial[name], (steps + 1, 1)), err_msg=name)


def test_exact_model_errors_and_no_lag_change_nothing_bit_for_bit():
    """Zero errors and lag_s = 0 give the no-fault model-based run's logs bit for bit and add no block."""
    segment = CommandSegment(name="A-B", duration_s=0.3, translation_m=[0.0, 0.0, -0.02])
    _, _, config = _short_heavy([segment], controller="model_based")
    scenario, variant, _ = _short_heavy()
    first = run_study(scenario, variant, config).result.signals
    zero = dataclasses.replace(config, faults=FaultConfig(
        payload_model=PayloadModelError(mass_error=0.0, com_offset_m=[0.0, 0.0, 0.0]),
        link_model=LinkModelError(inertia_error=[0.0] * 6), base_sensors=BaseSensorFault(lag_s=0.0)))
    _, handles = build_diagram(zero, logging=False)
    assert not any(name.endswith("Lag") for name in handles.systems)
    assert handles.systems["GravityShipCompensator"].model is handles.controller_model
    second = run_study(scenario, variant, zero).result.signals
    assert set(first) <= set(second)
    for name in first:
        assert np.array_equal(first[name][1], second[name][1]), name


def test_the_robustness_sweep_gives_both_architectures_the_same_erroneous_models():
    """model-based-robustness: 40 draws x 4 runs; a draw's thesis and model-based points read the same
    errors, and each built diagram believes them (gravity model's mass; the lag lines; the feed-forward)."""
    spec, path, data = load_sweep_spec("model-based-robustness")
    plan = plan_sweep(spec, path.name, data, path.parent)
    assert len(plan.points) == 800 and [run.label for run in plan.runs] == [
        "thesis", "model-based", "thesis-deck", "model-based-deck"]
    first = plan.points[:4]
    assert len({tuple(p["overrides"][-len(spec.parameters):]) for p in first}) == 1
    values = first[0]["values"]
    links = [values[f"link_{i}_inertia_error"] for i in range(1, 7)]
    truth = {payload: ControllerModel(ARM, payload) for payload in ("heavy", "light")}
    for point in first:
        scenario, _, problems = parse_scenario(point["scenario_text"], point["source"], point["overrides"],
                                               point["base_dir"])
        assert problems == []
        config = scenario.diagram_config(scenario.variant(point["variant"]))
        _, handles = build_diagram(config, logging=False)
        model = truth[config.payload]
        link_masses = [model.plant.GetBodyByName(f"link_{i}").default_mass() for i in range(1, 7)]
        expected = (model.total_mass_kg + values["payload_mass_error"] * resolve_payload(ARM, config.payload).mass_kg
                    + np.dot(links, link_masses))
        assert handles.systems["GravityShipCompensator"].model.total_mass_kg == pytest.approx(expected, rel=1e-12)
        assert ("ModelBasedFeedforward" in handles.systems) == point["variant"].startswith("model-based")
        assert ("BaseAngularVelocityLag" in handles.systems) == point["variant"].startswith("model-based")
        delay = handles.systems["BaseTiltLag"]
        lag_steps = round(values["sensor_lag_s"] / config.controller_period_s)
        assert delay.CreateDefaultContext().get_discrete_state_vector().size() == 2 * (lag_steps + 1)
        assert config.faults.friction_drift.scale(0.0) == values["friction_scale"]


# ---- the rate gyros' noise and the optional filter (docs/model.md, "The rate gyros' noise") ----------
def _alpha_of_white_gyro_noise(gyro_filter_s, sigma=0.01, steps=20000):
    """rms of the feed-forward's base_angular_acceleration for white gyro noise of sigma (rad/s) per period."""
    from pydrake.common import RandomDistribution
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Gain, RandomSource

    builder = DiagramBuilder()
    feedforward = builder.AddSystem(ModelBasedFeedforward(ARM, "light", H, gyro_filter_s=gyro_filter_s))
    noise = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, 3, sampling_interval_sec=H))
    scale = builder.AddSystem(Gain(sigma, 3))
    builder.Connect(noise.get_output_port(), scale.get_input_port())
    builder.Connect(scale.get_output_port(), feedforward.GetInputPort("base_angular_velocity"))
    alpha = LogVectorOutput(feedforward.GetOutputPort("base_angular_acceleration"), builder, H)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    for name in ("q_desired", "v_desired", "v_desired_filtered"):
        feedforward.GetInputPort(name).FixValue(feedforward.GetMyMutableContextFromRoot(context), np.zeros(6))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(steps * H)
    samples = alpha.FindLog(context).data()[:, 10:]  # past the derivative's two start-up samples
    return float(np.sqrt(np.mean(samples ** 2)))


def test_the_gyro_filter_brings_the_derivatives_noise_from_sqrt2_over_t_to_about_one_over_tau():
    sigma, tau = 0.01, 0.05
    a = np.exp(-H / tau)
    assert _alpha_of_white_gyro_noise(0.0, sigma) == pytest.approx(np.sqrt(2) * sigma / H, rel=0.03)
    filtered = _alpha_of_white_gyro_noise(tau, sigma)
    assert filtered == pytest.approx((1 - a) * sigma * np.sqrt(2 / (1 + a)) / H, rel=0.05)
    assert filtered == pytest.approx(sigma / tau, rel=0.05)


def test_the_gyro_filter_starts_at_the_first_reading_and_is_validated():
    from shipcrane_drake.checks.config_checks import validate_config

    scenario = load_scenario("ship-motion")
    variant = Variant(name="probe", controller="model_based", max_segments=1)
    config = dataclasses.replace(scenario.diagram_config(variant), gyro_filter_s=0.1)
    diagram, handles = build_diagram(config, logging=False)
    simulator = Simulator(diagram)
    handles.initialize(diagram, simulator.get_mutable_context())
    simulator.AdvanceTo(0.005)
    feedforward = handles.systems["ModelBasedFeedforward"]
    alpha = feedforward.GetOutputPort("base_angular_acceleration").Eval(
        feedforward.GetMyContextFromRoot(simulator.get_context()))
    # The deck's true alpha is ~0.02 rad/s^2; a filter started at zero would climb to the 0.068 rad/s
    # roll rate at about 0.068 / 0.1 = 0.7 rad/s^2.
    assert np.max(np.abs(alpha)) < 0.05
    assert handles.systems["ModelBasedFeedforward"].GetSubsystemByName("gyro_filter") is not None
    with pytest.raises(ConfigError, match=r"gyro_filter_s: -0.1 must be in \[0, 1\] s"):
        validate_config(dataclasses.replace(config, gyro_filter_s=-0.1))
