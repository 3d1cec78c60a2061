"""build_diagram: the thesis's position-control system around the MultibodyPlant.

One ``DiagramBuilder`` holds the two halves of diagram/halves.py, wired to
each other at the cut (diagram/cut.py):

- the arm half: the simulated arm (a discrete ``MultibodyPlant`` and its
  ``SceneGraph``, on a fixed base or on a PD-driven ship deck), the
  JointFrictionPlant, the base's motion and sensors, the sensor faults;
- the controller half: one ``LeafSystem`` per block of the thesis
  (Figs. 2.3, 2.4, 3.2, 3.5, 3.9): joystick, resolved-rate IK, joint PID,
  torque loops, Friedland-Park estimators, gravity and ship-motion
  feed-forward, and the runaway monitor.

The arm's status (encoders, deck sensors, load cells) goes straight to the
controller or, with ``transport_delay_periods`` = k >= 1, through a
StatusSampler and k - 1 periods of DiscreteTimeDelay (diagram/cut.py); the
motor commands go straight to the arm. The HIL processes (shipcrane_drake/hil/) build the same halves with
the same functions, each alone, with LCM at the cut.
"""

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeDelay

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig, effective_config
from shipcrane_drake.diagram.cut import STATUS_SAMPLE, STATUS_SIZE, TRANSPORT_DELAY
from shipcrane_drake.diagram.fault_wiring import FaultWiring
from shipcrane_drake.diagram.halves import (
    DiagramParts,
    add_arm_half,
    add_controller_half,
    bundle_status,
    unbundle_status,
)
from shipcrane_drake.diagram.handles import DiagramHandles
from shipcrane_drake.diagram.logged_signals import LOGGED_SIGNALS, add_loggers
from shipcrane_drake.systems.status_sampler import StatusSampler

__all__ = ["build_diagram", "DiagramHandles", "LOGGED_SIGNALS"]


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
    parts = DiagramParts.of(config)

    builder = DiagramBuilder()
    faults = FaultWiring(builder, config)  # inserts only the enabled faults' blocks
    arm = add_arm_half(builder, parts, faults)
    status = arm.status
    if config.transport_delay_periods > 0:
        # The controller reads a sample of the status taken at t_n (and held
        # k - 1 periods more), as over a servo link (systems/status_sampler.py).
        sampler = builder.AddNamedSystem(STATUS_SAMPLE, StatusSampler(STATUS_SIZE, config.controller_period_s))
        builder.Connect(bundle_status(builder, status), sampler.get_input_port())
        sample = sampler.get_output_port()
        if config.transport_delay_periods > 1:
            delay = builder.AddNamedSystem(TRANSPORT_DELAY, DiscreteTimeDelay(
                config.controller_period_s, config.transport_delay_periods - 1, STATUS_SIZE))
            builder.Connect(sample, delay.get_input_port())
            sample = delay.get_output_port()
        status = unbundle_status(builder, sample)
    controller = add_controller_half(builder, parts, faults, status, command_source)
    builder.Connect(controller.command, arm.command)

    if visualization is not None:
        visualization.add_to_builder(builder, arm.plant, arm.scene_graph, arm.arm, parts.controller_model,
                                     {system.get_name(): system for system in builder.GetSystems()},
                                     ship=arm.deck is not None)

    loggers = {}
    if logging:
        loggers = add_loggers(builder, config.log_period_s)
        loggers.update(faults.add_loggers())
    systems = {system.get_name(): system for system in builder.GetSystems()}

    diagram = builder.Build()
    diagram.set_name("shipcrane_position_control")
    handles = DiagramHandles(
        config=config,
        plant=arm.plant,
        scene_graph=arm.scene_graph,
        arm=arm.arm,
        controller_model=parts.controller_model,
        q0=parts.q0,
        systems=systems,
        loggers=loggers,
        deck=arm.deck,
        gains=parts.gains,
        effective_inertia=parts.effective_inertia,
        discrete_solver=str(arm.plant.get_discrete_contact_approximation()).split(".")[-1],
    )
    return diagram, handles
