"""One half of the control diagram alone, its side of the cut exported: what a HIL process runs.

``build_half(config, ARM)`` holds what ``add_arm_half`` adds, with the
``command`` input (cut.COMMAND_FIELDS) and the ``status`` output
(cut.STATUS_FIELDS) exported; ``build_half(config, CONTROLLER)`` holds what
``add_controller_half`` adds, with the ``status`` input and the ``command``
output exported. They are the same functions ``build_diagram`` calls, so
the wiring of each half exists once. Each half logs the signals of
``LOGGED_SIGNALS`` (and the faults') whose systems it holds.
"""

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import PassThrough

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig, effective_config
from shipcrane_drake.diagram.cut import STATUS_SIZE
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
from shipcrane_drake.errors import ConfigError

ARM, CONTROLLER = "arm", "controller"
STATUS_PORT, COMMAND_PORT = "status", "command"


def hil_problems(config: DiagramConfig) -> list[str]:
    """What the two-process run cannot do with ``config`` (empty: it can)."""
    problems = []
    if config.plant_time_step_s != config.controller_period_s:
        # The arm applies one command per controller period; with a finer
        # plant step the one-process diagram changes the command after the
        # first plant step of a period, which the lockstep protocol does not.
        problems.append(f"plant_time_step_s: {config.plant_time_step_s:g} s must equal controller_period_s "
                        f"({config.controller_period_s:g} s) for a run over LCM")
    return problems


def build_half(config: DiagramConfig, side: str, logging: bool = True):
    """(diagram, handles) of one half of ``config``'s diagram (validated first).

    The handles' ``plant``, ``scene_graph``, ``arm`` and ``deck`` are None
    for the controller half; ``handles.initialize`` initializes the half it
    finds.
    """
    if side not in (ARM, CONTROLLER):
        raise ValueError(f"side: {side!r} is not one of {[ARM, CONTROLLER]}")
    config = effective_config(config)
    validate_config(config)
    problems = hil_problems(config)
    if problems:
        raise ConfigError(problems)
    parts = DiagramParts.of(config)
    builder = DiagramBuilder()
    faults = FaultWiring(builder, config)
    arm = None
    if side == ARM:
        arm = add_arm_half(builder, parts, faults)
        builder.ExportInput(arm.command, COMMAND_PORT)
        builder.ExportOutput(bundle_status(builder, arm.status), STATUS_PORT)
    else:
        received = builder.AddNamedSystem("status_in", PassThrough(STATUS_SIZE))
        controller = add_controller_half(builder, parts, faults, unbundle_status(builder, received.get_output_port()))
        builder.ExportInput(received.get_input_port(), STATUS_PORT)
        builder.ExportOutput(controller.command, COMMAND_PORT)
    loggers = {}
    if logging:
        present = {name: signal for name, signal in LOGGED_SIGNALS.items() if builder.HasSubsystemNamed(signal.system)}
        loggers = add_loggers(builder, config.log_period_s, present)
        loggers.update(faults.add_loggers())
    systems = {system.get_name(): system for system in builder.GetSystems()}
    diagram = builder.Build()
    diagram.set_name(f"shipcrane_{side}_half")
    handles = DiagramHandles(
        config=config,
        plant=None if arm is None else arm.plant,
        scene_graph=None if arm is None else arm.scene_graph,
        arm=None if arm is None else arm.arm,
        controller_model=parts.controller_model,
        q0=parts.q0,
        systems=systems,
        loggers=loggers,
        deck=None if arm is None else arm.deck,
        gains=parts.gains,
        effective_inertia=parts.effective_inertia,
        discrete_solver="" if arm is None else str(arm.plant.get_discrete_contact_approximation()).split(".")[-1],
    )
    return diagram, handles
