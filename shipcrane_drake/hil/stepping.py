"""Each half of the diagram advanced one controller period at a time, its cut read and set between steps.

With T the controller period and t_n = n T, the one-process diagram with
``transport_delay_periods`` = 1 (diagram/cut.py) has this timing at the cut:

- the arm's step at t_n, its logs at t_n and its status at t_n (the load
  cells depend on the motor command) all use the command c_(n-1);
- the controller's update at t_n reads s_n, the status sampled at t_n
  before any update there, and gives c_n; its logs and runaway checks at
  t_(n+1) read s_n too.

A Drake ``Simulator.AdvanceTo(t)`` ends after the publish events at t and
before the updates at t. So:

- :class:`ArmStepper` goes to t_n (:meth:`~ArmStepper.advance_to_sample`:
  its logs of t_n, with c_(n-1) set), reads s_n there (:meth:`~ArmStepper.status`),
  goes on to t_n + T/2 (:meth:`~ArmStepper.advance_past_sample`: its step at
  t_n, still with c_(n-1)), where c_n is set;
- :class:`ControllerStepper`, at t_n, takes s_n and advances to t_(n+1)
  (:meth:`~ControllerStepper.step`: its updates at t_n, its logs and checks
  at t_(n+1)), where its output is c_n.

Stepped in lockstep, the two give the one-process diagram's logs (bit for
bit; tests/test_hil_stepping.py). ``hil/processes.py`` runs each in its own
process, with LCM between them.
"""

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus

from shipcrane_drake.diagram.cut import COMMAND_SIZE, STATUS_SIZE
from shipcrane_drake.diagram.runaway_guard import MONITOR_NAME
from shipcrane_drake.hil.half_diagram import ARM, COMMAND_PORT, CONTROLLER, STATUS_PORT, build_half
from shipcrane_drake.systems.runaway_monitor import RunStop, solver_failure_stop


class _HalfStepper:
    side = ""

    def __init__(self, config):
        self.diagram, self.handles = build_half(config, self.side)
        self.period_s = self.handles.config.controller_period_s
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.stop = None  # a RunStop once the half stopped
        self.steps = 0  # sample times handled: t_0 ... t_(steps-1)

    def _advance(self, t: float) -> bool:
        """AdvanceTo(t); False (and ``stop`` set) if the half stopped."""
        try:
            status = self.simulator.AdvanceTo(t)
        except (RuntimeError, SystemExit) as error:
            self.stop = solver_failure_stop(self.context.get_time(), error)
            return False
        if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
            monitor = self.handles.systems.get(MONITOR_NAME)
            recorded = None if monitor is None else monitor.stop(self.context)
            self.stop = recorded if recorded is not None else RunStop(
                "solver_failure", self.context.get_time(), message=status.FormatMessage())
            return False
        return True

    def _fixed_input(self, port, size: int, name: str):
        """A setter of ``port``'s value: the port is fixed once and its vector written in place after that
        (a new ``FixValue`` each period allocates a value and costs ~50 us on a slow machine)."""
        fixed = port.FixValue(self.context, np.zeros(size))

        def set_value(values) -> None:
            values = np.asarray(values, dtype=float)
            if values.shape != (size,):
                raise ValueError(f"{name}: shape {values.shape}, expected ({size},)")
            fixed.GetMutableData().get_mutable_value().SetFromVector(values)

        return set_value

    def sample_time(self, n: int) -> float:
        return n * self.period_s

    def logs(self) -> dict:
        return self.handles.logs(self.context)


class ArmStepper(_HalfStepper):
    """The arm half, stepped as the module docstring says."""

    side = ARM

    def __init__(self, config):
        super().__init__(config)
        self._status = self.diagram.GetOutputPort(STATUS_PORT)
        self.handles.initialize(self.diagram, self.context)
        self.set_command = self._fixed_input(self.diagram.GetInputPort(COMMAND_PORT), COMMAND_SIZE, "command")

    def hello_status(self) -> np.ndarray:
        """The sensors at t_0 before any command (the load cells read a zero command): what the controller
        is initialized from, before :meth:`start`."""
        return self.status()

    def start(self, first_command) -> None:
        """Sets the controller's first command and initializes (the logs of t_0 are taken with it)."""
        self.set_command(first_command)
        self.simulator.Initialize()

    def status(self) -> np.ndarray:
        """The status vector at the present sample time (after :meth:`advance_to_sample`)."""
        return self._status.Eval(self.context).copy()

    def advance_to_sample(self) -> bool:
        """From t_(n-1) + T/2 (or t_0 at the start) to t_n; n = ``steps``. False if it stopped."""
        if self.steps == 0:
            self.steps = 1
            return True
        ok = self._advance(self.sample_time(self.steps))
        self.steps += ok
        return ok

    def advance_past_sample(self) -> bool:
        """From t_n to t_n + T/2: the arm's updates at t_n, with the command set now."""
        return self._advance(self.sample_time(self.steps - 1) + 0.5 * self.period_s)


class ControllerStepper(_HalfStepper):
    """The controller half, stepped as the module docstring says."""

    side = CONTROLLER

    def __init__(self, config, first_status):
        super().__init__(config)
        self._command = self.diagram.GetOutputPort(COMMAND_PORT)
        self._set_status = self._fixed_input(self.diagram.GetInputPort(STATUS_PORT), STATUS_SIZE, "status")
        self._set_status(first_status)
        self.handles.initialize(self.diagram, self.context)  # the gyro filter, if any, reads the status
        self.simulator.Initialize()

    def command(self) -> np.ndarray:
        """The controller's output now: before any step, the first command (the arm holds on it)."""
        return self._command.Eval(self.context).copy()

    def step(self, status) -> bool:
        """Takes s_n (n = ``steps``) and advances to t_(n+1); False if it stopped (its runaway monitor)."""
        self._set_status(status)
        ok = self._advance(self.sample_time(self.steps + 1))
        self.steps += 1
        return ok


def lockstep_in_one_process(config, t_end: float):
    """Both steppers in this process, each status answered before the arm goes on: (logs, stop or None).

    What the two-process lockstep run does, without a transport: the
    reference it is held to, and the proof that the halves and their timing
    are the one-process diagram's (``transport_delay_periods`` = 1).
    ``logs``: signal name -> (t, values), both halves' signals.
    """
    arm = ArmStepper(config)
    controller = ControllerStepper(config, arm.hello_status())
    arm.start(controller.command())
    steps = round(t_end / arm.period_s)
    stop = None
    for n in range(steps + 1):
        if not arm.advance_to_sample():
            stop = arm.stop
            break
        if n == steps:
            break
        status = arm.status()
        if not arm.advance_past_sample():
            stop = arm.stop
            break
        if not controller.step(status):
            stop = controller.stop
            break
        arm.set_command(controller.command())
    return {**arm.logs(), **controller.logs()}, stop
