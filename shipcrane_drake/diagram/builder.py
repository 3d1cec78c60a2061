"""build_diagram: the thesis's position-control system around the MultibodyPlant.

One ``DiagramBuilder`` holds the simulated arm (a discrete ``MultibodyPlant``
and its ``SceneGraph``, on a fixed base or on a PD-driven ship deck) and one
``LeafSystem`` per block of the thesis (Figs. 2.3, 2.4, 3.2, 3.5, 3.9):

    JoystickRateSource -> ResolvedRateIK -> JointPidController --+
                                      GravityShipCompensator ----+--> sum
                       FriedlandParkEstimator (joints 4-6) ------+     |
        joints 1-3: TorqueController (load cells) <---------------- tau_desired
        joints 4-6: direct drive                                      |
                     JointFrictionPlant (actuators, screws, friction) <+
                            -> MultibodyPlant actuation
    ShipMotionDriver: deck motion and base sensors (or constant sensors)

Signal routing (sums, splits) uses Drake's C++ primitives (Adder,
Demultiplexer, Multiplexer, MatrixGain): they cost a few microseconds a step,
a Python block ~7 us.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    DiscreteContactApproximation,
    MultibodyPlant,
)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
)

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.config.faults import FaultWiring
from shipcrane_drake.gains.files import load_gain_file
from shipcrane_drake.gains.joint_gains import JointGains, table_gains
from shipcrane_drake.gains.schedule import scheduled_gains
from shipcrane_drake.model.friction import apparent_inertia
from shipcrane_drake.model.manipulator import add_manipulator, resolve_payload
from shipcrane_drake.model.parameters import (
    NUM_JOINTS,
    controller_parameters,
    friction_parameters,
    manipulator_parameters,
)
from shipcrane_drake.config.runaway import attach_runaway_monitor
from shipcrane_drake.diagram.ship_wiring import connect_ship_motion
from shipcrane_drake.model.ship_deck import add_ship_deck
from shipcrane_drake.systems.contact_mode import ContactModeSchedule, FittedFrictionFeedforward
from shipcrane_drake.systems.friedland_park import FriedlandParkEstimator
from shipcrane_drake.systems.gravity_ship_compensator import GravityShipCompensator
from shipcrane_drake.systems.joint_friction_plant import JointFrictionPlant
from shipcrane_drake.systems.joint_pid import JointPidController
from shipcrane_drake.systems.joystick import JoystickRateSource
from shipcrane_drake.systems.resolved_rate_ik import ResolvedRateIK
from shipcrane_drake.systems.torque_controller import TorqueController

SCREW_JOINTS = slice(0, 3)  # joints 1-3: motors through screws, load cells
DIRECT_JOINTS = slice(3, 6)  # joints 4-6: direct drive, adaptive estimators

# name -> (system attribute in handles.systems, output port, unit, description)
LOGGED_SIGNALS = {
    "joint_state": ("plant_state", None, "rad | m, rad/s | m/s", "measured q (6) then v (6)"),
    "q_desired": ("ik", "q_desired", "rad | m", "desired joint positions"),
    "v_desired": ("ik", "v_desired", "rad/s | m/s", "desired joint velocities"),
    "x_reference": ("ik", "x_reference", "m, -", "commanded path: p (3) then R row-major (9)"),
    "ik_status": ("ik", "status", "0/1", "[singularity refused, joint limit] this step"),
    "segment_index": ("joystick", "segment_index", "-", "operator segment (-1 after the last)"),
    "tau_pid": ("pid", "tau_pid", "N m | N", "PID torque, Eq. 2.11"),
    "integral_torque": ("pid", "integral_torque", "N m | N", "K_I x integral, Eq. 2.12"),
    "tau_gravity": ("gravity", "tau_gravity", "N m | N", "gravity and ship feed-forward, Eq. 3.4"),
    "tau_desired": ("tau_sum", None, "N m | N", "joint effort the controller asks for"),
    "tau_motor": ("motor_mux", None, "N m", "motor torques: motor shaft (1-3), joint (4-6)"),
    "tau_joint": ("friction_plant", "tau_joint", "N m | N", "effort applied to the joints"),
    "tau_friction": ("friction_plant", "tau_friction", "N m | N", "true friction, joint side"),
    "tau_friction_motor": ("friction_plant", "tau_friction_motor", "N m", "true friction, motor side"),
    "load_cell_force": ("friction_plant", "load_cell_force", "N", "load cells of joints 1-3"),
    "tau_friction_measured": ("torque_controller", "tau_friction_measured", "N m", "friction seen by the load cells (motor side), Eq. 3.12"),
    "friction_magnitude": ("estimator", "friction_magnitude", "N m", "Friedland-Park a-hat, joints 4-6"),
    "friction_estimate": ("estimator", "friction_estimate", "N m", "a-hat sgn(q-dot), joints 4-6"),
    "base_tilt": ("base_sensors", "base_tilt", "rad", "inclinometers [pitch, roll]"),
    "base_acceleration": ("base_sensors", "base_acceleration", "m/s^2", "base translational acceleration, base coordinates"),
}


@dataclasses.dataclass
class DiagramHandles:
    """What `build_diagram` returns besides the diagram: systems, loggers, model.

    ``systems`` maps a role ("plant", "ik", "pid", ...) to the system;
    ``loggers`` maps a signal name of ``LOGGED_SIGNALS`` to its VectorLogSink.
    """

    config: DiagramConfig
    plant: MultibodyPlant
    scene_graph: object
    arm: object
    controller_model: ControllerModel
    q0: np.ndarray
    systems: dict
    loggers: dict
    deck: object = None
    gains: JointGains = None  # the joint PID's (Eq. 2.11-2.12)
    effective_inertia: np.ndarray = None
    discrete_solver: str = ""  # the plant's discrete contact approximation (e.g. "kSap")

    def initialize(self, diagram: Diagram, root_context) -> None:
        """Puts the plant at rest at q0 and the controllers in steady state there."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositions(plant_context, self.arm, self.q0)
        self.plant.SetVelocities(plant_context, self.arm, np.zeros(NUM_JOINTS))
        if self.deck is not None:
            self.deck.set_state(self.plant, plant_context, self.config.ship_motion, 0.0)
        for role in ("ik", "pid", "gravity"):
            system = self.systems[role]
            system.set_initial_state(system.GetMyMutableContextFromRoot(root_context), self.q0)
        tau_hold = self.systems["gravity"].feedforward(self.q0)
        torque_controller = self.systems["torque_controller"]
        torque_controller.set_initial_state(
            torque_controller.GetMyMutableContextFromRoot(root_context), tau_hold[SCREW_JOINTS]
        )

    def release(self) -> None:
        """Lets Python free the built diagram once it is no longer used.

        pydrake keeps a diagram and its systems alive together through
        reference cycles (sets in their ``__dict__``); the Python callbacks of
        our LeafSystems are held by their C++ side, which the garbage
        collector cannot see, so a finished diagram is never collected and
        each build leaks ~4 MB (drake#23930; ``benchmarks/memory_loop.py``).
        This empties those sets and drops the handles' references to the
        systems (``plant``, ``scene_graph``, ``arm``, ``deck``, ``systems``,
        ``loggers`` become None or empty), so that the diagram is freed when
        the caller drops it and its simulator. Call it only when nothing will
        use the diagram, its context or its systems again: a system kept
        elsewhere would outlive the C++ diagram that owns it. ``config``,
        ``controller_model`` (a separate plant), ``q0``, ``gains`` and
        ``effective_inertia`` stay usable.
        """
        roots = [self.plant, self.scene_graph, *self.systems.values(), *self.loggers.values()]
        seen, stack = set(), [r for r in roots if r is not None]
        while stack:
            obj = stack.pop()
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            peers = getattr(obj, "__dict__", {}).get(_REF_CYCLE_PEERS)
            if peers:
                stack.extend(peers)
                peers.clear()
        self.plant = self.scene_graph = self.arm = self.deck = None
        self.systems, self.loggers = {}, {}

    def logs(self, root_context) -> dict:
        """signal name -> (times (n,), values (n, width)) of every logged signal."""
        out = {}
        for name, logger in self.loggers.items():
            log = logger.FindLog(root_context)
            out[name] = (log.sample_times().copy(), log.data().T.copy())
        return out


# The attribute in which pydrake keeps the objects a system's lifetime is tied to.
_REF_CYCLE_PEERS = "_pydrake_internal_ref_cycle_peers"


def _named(builder, system, name):
    system.set_name(name)
    return builder.AddSystem(system)


def _gains(config: DiagramConfig, payload_spec) -> JointGains:
    """The joint PID's gains and Eq. 2.12 limits that ``config.gains`` selects."""
    if config.gains == "custom":
        return config.custom_gains.joint_gains()
    if config.gains == "file":
        return load_gain_file(config.gain_file)
    if config.gains == "auto":
        return scheduled_gains(payload_spec)
    return table_gains(config.gains)


def build_diagram(
    config: DiagramConfig, logging: bool = True, visualization=None, command_source=None
) -> tuple[Diagram, DiagramHandles]:
    """Builds the full simulation diagram of ``config`` (validated first).

    ``logging=False`` leaves out the signal loggers (for the Graphviz export).
    ``visualization``: an object with ``add_to_builder`` (e.g.
    ``visualization.ArmView``) that adds a 3D view; None (default) adds nothing.
    ``command_source``: a LeafSystem with JoystickRateSource's output ports
    used in its place (e.g. ``systems.live_joystick.LiveJoystickSource`` for
    teleoperation); None: ``JoystickRateSource(config.commands)``.

    Returns:
        (diagram, handles). Call ``handles.initialize(diagram, context)`` on a
        new context before simulating.

    Raises:
        ConfigError: listing every problem of the configuration.
    """
    validate_config(config)
    params = manipulator_parameters()
    ctrl = controller_parameters()
    fric = friction_parameters()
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
    inertia = controller_model.effective_inertia(q0)
    gains = _gains(config, payload_spec)
    systems = {"plant": plant}
    faults = FaultWiring(builder, config)  # inserts only the enabled faults' blocks

    if command_source is None:
        joystick = _named(builder, JoystickRateSource(config.commands), "JoystickRateSource")
    else:
        joystick = builder.AddSystem(command_source)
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
            inertia=inertia[DIRECT_JOINTS],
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
            joint_inertia=apparent_inertia(controller_model.mass_matrix(q0)),
            friction_enabled=config.plant_friction,
            sigma_set=config.friction_table,
            stiffness_number=config.bristle_stiffness_number,
            damping_ratio=config.bristle_damping_ratio,
            drift=faults.friction_drift(),
        ),
        "JointFrictionPlant",
    )
    systems.update(
        joystick=joystick,
        ik=ik,
        pid=pid,
        gravity=gravity,
        torque_controller=torque_controller,
        estimator=estimator,
        friction_plant=friction_plant,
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
    systems["plant_state"] = plant

    # Base sensors: the deck's, or an upright fixed base.
    if deck is not None:
        base_sensors = connect_ship_motion(builder, plant, deck, config.ship_motion, name="ShipMotionDriver")
        tilt, accel = base_sensors.GetOutputPort("base_tilt"), base_sensors.GetOutputPort("base_acceleration")
    else:
        tilt_source = _named(builder, ConstantVectorSource(np.zeros(2)), "fixed_base_tilt")
        accel_source = _named(builder, ConstantVectorSource(np.zeros(3)), "fixed_base_acceleration")
        tilt, accel = tilt_source.get_output_port(), accel_source.get_output_port()
        base_sensors = None
    tilt_read, accel_read = faults.base_sensors(tilt, accel)
    builder.Connect(tilt_read, gravity.GetInputPort("base_tilt"))
    builder.Connect(accel_read, gravity.GetInputPort("base_acceleration"))

    # Friedland-Park on joints 4-6: v and tau_pid of those joints.
    v_split = _named(builder, Demultiplexer([3, 3]), "split_v")
    builder.Connect(v_measured, v_split.get_input_port(0))
    builder.Connect(v_split.get_output_port(1), estimator.GetInputPort("v_measured"))
    pid_split = _named(builder, Demultiplexer([3, 3]), "split_tau_pid")
    builder.Connect(pid.GetOutputPort("tau_pid"), pid_split.get_input_port(0))
    builder.Connect(pid_split.get_output_port(1), estimator.GetInputPort("tau_pid"))

    # tau_desired = tau_pid + tau_gravity (+ a-hat sgn(q-dot) on joints 4-6).
    num_terms = 3 if config.friction_compensation else 2
    tau_sum = _named(builder, Adder(num_terms, NUM_JOINTS), "tau_desired_sum")
    builder.Connect(pid.GetOutputPort("tau_pid"), tau_sum.get_input_port(0))
    builder.Connect(gravity.GetOutputPort("tau_gravity"), tau_sum.get_input_port(1))
    if config.friction_compensation:
        pad = np.zeros((NUM_JOINTS, 3))
        pad[3:6, :] = np.eye(3)
        to_six = _named(builder, MatrixGain(pad), "friction_estimate_to_joints")
        builder.Connect(estimator.GetOutputPort("friction_estimate"), to_six.get_input_port())
        builder.Connect(to_six.get_output_port(), tau_sum.get_input_port(2))
    systems["tau_sum"] = tau_sum

    # Joints 1-3 through the torque loops, joints 4-6 direct to their motors.
    desired_split = _named(builder, Demultiplexer([3, 3]), "split_tau_desired")
    builder.Connect(tau_sum.get_output_port(), desired_split.get_input_port(0))
    builder.Connect(desired_split.get_output_port(0), torque_controller.GetInputPort("tau_desired"))
    motor_mux = _named(builder, Multiplexer([3, 3]), "tau_motor_mux")
    builder.Connect(torque_controller.GetOutputPort("tau_motor"), motor_mux.get_input_port(0))
    builder.Connect(desired_split.get_output_port(1), motor_mux.get_input_port(1))
    systems["motor_mux"] = motor_mux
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
        systems["contact_schedule"] = schedule
    monitor = attach_runaway_monitor(builder, config, systems, arm, controller_model)
    if monitor is not None:
        systems["runaway_monitor"] = monitor

    if visualization is not None:
        systems.update(visualization.add_to_builder(
            builder, plant, scene_graph, arm, controller_model, systems, ship=deck is not None))

    # Logging.
    loggers = {}
    for name, (role, port_name, _, _) in (LOGGED_SIGNALS.items() if logging else ()):
        if role == "base_sensors":
            port = tilt if name == "base_tilt" else accel
        elif role == "plant_state":
            port = plant.get_state_output_port(arm)
        elif port_name is None:
            port = systems[role].get_output_port(0)
        else:
            port = systems[role].GetOutputPort(port_name)
        logger = LogVectorOutput(port, builder, config.log_period_s)
        logger.set_name(f"log_{name}")
        loggers[name] = logger
    if logging:
        loggers.update(faults.add_loggers())
    systems.update(faults.systems)
    if base_sensors is not None:
        systems["ship_motion"] = base_sensors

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
