"""build_diagram: the thesis's position-control system around the MultibodyPlant.

One ``DiagramBuilder`` holds the simulated arm (a discrete ``MultibodyPlant``
and its ``SceneGraph``, on a fixed base or on a PD-driven ship deck) and one
``LeafSystem`` per block of the thesis (Figs. 2.3, 2.4, 3.2, 3.5, 3.9):

    joystick -> ResolvedRateIK -> JointPidController ------------+
                                      GravityShipCompensator ----+--> sum
                       FriedlandParkEstimator (joints 4-6) ------+     |
        joints 1-3: TorqueController (load cells) <---------------- tau_desired
        joints 4-6: direct drive                                      |
                     JointFrictionPlant (actuators, screws, friction) <+
                            -> MultibodyPlant actuation
    base_motion: the ShipMotionDriver (deck motion, base sensors) or a FixedBase

With ``controller: model_based`` a ModelBasedFeedforward (q_d, q-dot_d from
the IK, the base's rate gyros) adds its tau_ff to the sum, where Eq. 3.4's
term enters, and the Friedland-Park estimators read tau_pid + tau_ff.

Each system is added under a name (its class's, or its role's where the class
varies: ``joystick``, ``base_motion``); the logged signals
(``logged_signals.py``), the runaway guard and ``DiagramHandles.systems`` find
them by that name. Signal routing (sums, splits) uses Drake's C++ primitives
(Adder, Demultiplexer, Multiplexer, MatrixGain): they cost a few microseconds
a step, a Python block ~7 us.
"""

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Demultiplexer, MatrixGain, Multiplexer

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig, effective_config
from shipcrane_drake.diagram.fault_wiring import FaultWiring
from shipcrane_drake.diagram.handles import DiagramHandles
from shipcrane_drake.diagram.logged_signals import BASE_MOTION, JOYSTICK, LOGGED_SIGNALS, add_loggers
from shipcrane_drake.diagram.runaway_guard import attach_runaway_monitor
from shipcrane_drake.diagram.ship_wiring import connect_ship_motion
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.gains.estimator_loop import estimator_inertia
from shipcrane_drake.gains.files import load_gain_file
from shipcrane_drake.gains.joint_gains import JointGains, table_gains, with_setpoint_weight
from shipcrane_drake.gains.schedule import scheduled_gains
from shipcrane_drake.model.friction import apparent_inertia
from shipcrane_drake.model.manipulator import add_manipulator, resolve_payload
from shipcrane_drake.model.parameters import NUM_JOINTS, controller_parameters, manipulator_parameters
from shipcrane_drake.model.ship_deck import add_ship_deck
from shipcrane_drake.systems.contact_mode import ContactModeSchedule, FittedFrictionFeedforward
from shipcrane_drake.systems.friedland_park import FriedlandParkEstimator
from shipcrane_drake.systems.gravity_ship_compensator import GravityShipCompensator
from shipcrane_drake.systems.joint_friction_plant import JointFrictionPlant
from shipcrane_drake.systems.joint_pid import JointPidController
from shipcrane_drake.systems.joystick import JoystickRateSource
from shipcrane_drake.systems.model_based_feedforward import ModelBasedFeedforward
from shipcrane_drake.systems.resolved_rate_ik import ResolvedRateIK
from shipcrane_drake.systems.ship_motion_driver import FixedBase
from shipcrane_drake.systems.torque_controller import TorqueController

__all__ = ["build_diagram", "DiagramHandles", "LOGGED_SIGNALS"]

SCREW_JOINTS = slice(0, 3)  # joints 1-3: motors through screws, load cells
DIRECT_JOINTS = slice(3, 6)  # joints 4-6: direct drive, adaptive estimators


def _named(builder, system, name):
    system.set_name(name)
    return builder.AddSystem(system)


def _gains(config: DiagramConfig, payload_spec) -> JointGains:
    """The joint PID's gains and Eq. 2.12 limits that ``config.gains`` selects, with ``config.setpoint_weight``."""
    if config.gains == "custom":
        gains = config.custom_gains.joint_gains()
    elif config.gains == "file":
        gains = load_gain_file(config.gain_file)
    elif config.gains == "auto":
        gains = scheduled_gains(payload_spec)
    else:
        gains = table_gains(config.gains)
    return with_setpoint_weight(gains, config.setpoint_weight)


def build_diagram(
    config: DiagramConfig, logging: bool = True, visualization=None, command_source=None
) -> tuple[Diagram, DiagramHandles]:
    """Builds the full simulation diagram of ``config`` (validated first).

    ``logging=False`` leaves out the signal loggers (for the Graphviz export).
    ``visualization``: an object with ``add_to_builder`` (e.g.
    ``visualization.ArmView``) that adds a 3D view; None (default) adds nothing.
    ``command_source``: a LeafSystem with JoystickRateSource's output ports
    used in its place (e.g. ``systems.live_joystick.LiveJoystickSource`` for
    teleoperation); None: ``JoystickRateSource(config.commands)``. Either is
    named ``joystick``.

    Returns:
        (diagram, handles). Call ``handles.initialize(diagram, context)`` on a
        new context before simulating.

    ``config.plant_assumptions`` are resolved first (``effective_config``);
    the handles keep the resolved configuration.

    Raises:
        ConfigError: listing every problem of the configuration.
    """
    config = effective_config(config)
    validate_config(config)
    params = manipulator_parameters()
    ctrl = controller_parameters()
    fric = config.friction_parameters()
    h_ctrl = config.controller_period_s
    payload = config.payload_choice()
    payload_spec = resolve_payload(payload)
    q0 = config.start_configuration()

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, config.plant_time_step_s)
    plant.set_name("plant")
    deck = None
    if config.ship_motion is not None:
        deck = add_ship_deck(plant)
        arm = add_manipulator(plant, payload, base_parent_frame=deck.base_frame)
        # TAMSI silently ignores PD-controlled actuators; the deck needs SAP.
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    else:
        arm = add_manipulator(plant, payload)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -params.gravity_m_s2])
    plant.Finalize()

    controller_model = ControllerModel(payload)
    mass_matrix_q0 = controller_model.mass_matrix(q0)  # M(q0): the estimators' J, the bristles' inertia
    inertia = controller_model.effective_inertia(q0)
    gains = _gains(config, payload_spec)
    faults = FaultWiring(builder, config)  # inserts only the enabled faults' blocks

    if command_source is None:
        command_source = JoystickRateSource(config.commands, config.joystick_noise, h_ctrl)
    joystick = _named(builder, command_source, JOYSTICK)
    ik = _named(
        builder,
        ResolvedRateIK(
            controller_model,
            params.joint_lower_limits(),
            params.joint_upper_limits(),
            period_s=h_ctrl,
            condition_limit=config.singularity_condition_limit,
            path_correction_gain=config.ik_path_correction_gain,
        ),
        "ResolvedRateIK",
    )
    pid = _named(
        builder,
        JointPidController(
            kp=gains.kp, ki=gains.ki, kd1=gains.kd1, kd2=gains.kd2,
            integral_limit=gains.integral_limits,
            filter_pole_rad_s=ctrl.derivative_filter_rad_s,
            period_s=h_ctrl,
        ),
        "JointPidController",
    )
    gravity = _named(
        builder,
        GravityShipCompensator(
            faults.gravity_model(controller_model),
            params.gravity_m_s2,
            period_s=h_ctrl,
            ship_compensation=config.ship_compensation,
        ),
        "GravityShipCompensator",
    )
    torque_controller = _named(
        builder,
        TorqueController(
            kp=ctrl.torque_pi.kp,
            ki=ctrl.torque_pi.ki,
            joint_ratio=fric.transmission.joint_ratio(),
            screw_ratio=fric.transmission.screw_ratio(),
            period_s=h_ctrl,
            enabled=config.friction_compensation,
        ),
        "TorqueController",
    )
    estimator = _named(
        builder,
        FriedlandParkEstimator(
            k=ctrl.friedland_park.k,
            mu=ctrl.friedland_park.mu,
            inertia=estimator_inertia(config.friedland_park_inertia, mass_matrix_q0)[DIRECT_JOINTS],
            period=h_ctrl,
        ),
        "FriedlandParkEstimator",
    )
    friction_plant = _named(
        builder,
        JointFrictionPlant(
            period_s=config.plant_time_step_s,
            # The bristles' stiffness rule needs the inertia each joint shows
            # with the others free, 1/diag(M^-1), not diag M (friction.py).
            joint_inertia=apparent_inertia(mass_matrix_q0),
            friction_enabled=config.plant_friction,
            sigma_set=config.friction_table,
            stiffness_number=config.bristle_stiffness_number,
            damping_ratio=config.bristle_damping_ratio,
            parameters=fric,
            drift=faults.friction_drift(),
        ),
        "JointFrictionPlant",
    )

    # Operator -> IK -> PID.
    for port in ("cartesian_velocity", "joint_velocity", "mode"):
        builder.Connect(joystick.GetOutputPort(port), ik.GetInputPort(port))
    builder.Connect(ik.GetOutputPort("q_desired"), pid.GetInputPort("q_desired"))

    # Measurements: q (encoders) and v from the plant's (sampled) state.
    state_split = _named(builder, Demultiplexer([NUM_JOINTS, NUM_JOINTS]), "split_state")
    builder.Connect(plant.get_state_output_port(arm), state_split.get_input_port(0))
    q_measured, v_measured = faults.encoder(state_split.get_output_port(0)), state_split.get_output_port(1)
    builder.Connect(q_measured, pid.GetInputPort("q_measured"))
    builder.Connect(q_measured, gravity.GetInputPort("q_measured"))
    builder.Connect(plant.get_state_output_port(arm), friction_plant.GetInputPort("joint_state"))

    # Base sensors: the deck's, or those of an upright fixed base.
    if deck is not None:
        base = connect_ship_motion(builder, plant, deck, config.ship_motion, name=BASE_MOTION)
    else:
        base = _named(builder, FixedBase(), BASE_MOTION)
    tilt_read, accel_read = faults.base_sensors(base.GetOutputPort("base_tilt"), base.GetOutputPort("base_acceleration"))
    builder.Connect(tilt_read, gravity.GetInputPort("base_tilt"))
    builder.Connect(accel_read, gravity.GetInputPort("base_acceleration"))

    # Model-based feed-forward (not the thesis's): the desired motion's dynamics.
    feedforward = None
    if config.controller == "model_based":
        feedforward = _named(
            builder,
            ModelBasedFeedforward(
                controller_model.payload, h_ctrl,
                velocity_gains=gains.kd2 - gains.kd1 if config.velocity_feedforward else None,
                model_error=faults.model_error(), gyro_filter_s=config.gyro_filter_s),
            "ModelBasedFeedforward",
        )
        builder.Connect(ik.GetOutputPort("q_desired"), feedforward.GetInputPort("q_desired"))
        builder.Connect(ik.GetOutputPort("v_desired"), feedforward.GetInputPort("v_desired"))
        builder.Connect(pid.GetOutputPort("v_desired_filtered"), feedforward.GetInputPort("v_desired_filtered"))
        builder.Connect(faults.gyros(base.GetOutputPort("base_angular_velocity")),
                        feedforward.GetInputPort("base_angular_velocity"))

    # Friedland-Park on joints 4-6: v and the torque that accelerates those
    # joints besides friction (Eq. 3.16): tau_pid, plus tau_ff when fed forward.
    v_split = _named(builder, Demultiplexer([3, 3]), "split_v")
    builder.Connect(v_measured, v_split.get_input_port(0))
    builder.Connect(v_split.get_output_port(1), estimator.GetInputPort("v_measured"))
    pid_split = _named(builder, Demultiplexer([3, 3]), "split_tau_pid")
    if feedforward is None:
        builder.Connect(pid.GetOutputPort("tau_pid"), pid_split.get_input_port(0))
    else:
        applied = _named(builder, Adder(2, NUM_JOINTS), "tau_pid_plus_feedforward")
        builder.Connect(pid.GetOutputPort("tau_pid"), applied.get_input_port(0))
        builder.Connect(feedforward.GetOutputPort("tau_feedforward"), applied.get_input_port(1))
        builder.Connect(applied.get_output_port(), pid_split.get_input_port(0))
    builder.Connect(pid_split.get_output_port(1), estimator.GetInputPort("tau_pid"))

    # tau_desired = tau_pid + tau_gravity (+ a-hat sgn(q-dot) on joints 4-6) (+ tau_ff).
    num_terms = 3 if config.friction_compensation else 2
    tau_sum = _named(builder, Adder(num_terms + (feedforward is not None), NUM_JOINTS), "tau_desired_sum")
    builder.Connect(pid.GetOutputPort("tau_pid"), tau_sum.get_input_port(0))
    builder.Connect(gravity.GetOutputPort("tau_gravity"), tau_sum.get_input_port(1))
    if feedforward is not None:
        builder.Connect(feedforward.GetOutputPort("tau_feedforward"), tau_sum.get_input_port(num_terms))
    if config.friction_compensation:
        pad = np.zeros((NUM_JOINTS, 3))
        pad[3:6, :] = np.eye(3)
        to_six = _named(builder, MatrixGain(pad), "friction_estimate_to_joints")
        builder.Connect(estimator.GetOutputPort("friction_estimate"), to_six.get_input_port())
        builder.Connect(to_six.get_output_port(), tau_sum.get_input_port(2))

    # Joints 1-3 through the torque loops, joints 4-6 direct to their motors.
    desired_split = _named(builder, Demultiplexer([3, 3]), "split_tau_desired")
    builder.Connect(tau_sum.get_output_port(), desired_split.get_input_port(0))
    builder.Connect(desired_split.get_output_port(0), torque_controller.GetInputPort("tau_desired"))
    motor_mux = _named(builder, Multiplexer([3, 3]), "tau_motor_mux")
    builder.Connect(torque_controller.GetOutputPort("tau_motor"), motor_mux.get_input_port(0))
    builder.Connect(desired_split.get_output_port(1), motor_mux.get_input_port(1))
    builder.Connect(motor_mux.get_output_port(), friction_plant.GetInputPort("tau_motor"))
    load_cells = faults.load_cells(
        friction_plant.GetOutputPort("load_cell_force"), torque_controller.GetOutputPort("tau_motor"),
        plant.get_state_output_port(arm), fric,
    )
    builder.Connect(load_cells, torque_controller.GetInputPort("load_cell_force"))
    faults.wind(plant, arm)
    builder.Connect(friction_plant.GetOutputPort("tau_joint"), plant.get_actuation_input_port(arm))

    # Contact mode (Sec. 3.7): freeze the estimators, feed a fitted model forward.
    if config.contact is not None and config.contact.intervals_s:
        schedule = _named(builder, ContactModeSchedule(config.contact.intervals_s), "ContactModeSchedule")
        builder.Connect(schedule.get_output_port(), estimator.GetInputPort("contact_mode"))
        if config.contact.include_torque_loops:
            builder.Connect(schedule.get_output_port(), torque_controller.GetInputPort("contact_mode"))
        if config.contact.fitted_sigma:
            fitted = _named(builder, FittedFrictionFeedforward(config.contact.fitted_sigma), "FittedFrictionFeedforward")
            builder.Connect(v_split.get_output_port(1), fitted.GetInputPort("v_measured"))
            builder.Connect(desired_split.get_output_port(1), fitted.GetInputPort("tau_motor"))
            builder.Connect(fitted.get_output_port(), estimator.GetInputPort("friction_feedforward"))
    attach_runaway_monitor(builder, config, arm, controller_model, fric)

    if visualization is not None:
        visualization.add_to_builder(builder, plant, scene_graph, arm, controller_model,
                                     {system.get_name(): system for system in builder.GetSystems()},
                                     ship=deck is not None)

    loggers = {}
    if logging:
        loggers = add_loggers(builder, config.log_period_s)
        loggers.update(faults.add_loggers())
    systems = {system.get_name(): system for system in builder.GetSystems()}

    diagram = builder.Build()
    diagram.set_name("shipcrane_position_control")
    handles = DiagramHandles(
        config=config,
        plant=plant,
        scene_graph=scene_graph,
        arm=arm,
        controller_model=controller_model,
        q0=q0,
        systems=systems,
        loggers=loggers,
        deck=deck,
        gains=gains,
        effective_inertia=inertia,
        discrete_solver=str(plant.get_discrete_contact_approximation()).split(".")[-1],
    )
    return diagram, handles
