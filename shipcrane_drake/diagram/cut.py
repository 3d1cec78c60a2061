"""The cut between the controller half and the arm half of the diagram.

``build_diagram`` builds the thesis's system as two halves (diagram/halves.py):

- the **arm half**: the MultibodyPlant, the JointFrictionPlant (actuators,
  screws, friction), the deck or the fixed base, every sensor and every
  sensor fault;
- the **controller half**: the joystick, the resolved-rate IK, the joint PID,
  the torque loops, the Friedland-Park estimators, the feed-forward terms and
  the runaway monitor: everything a servo computer would run.

Two vectors cross the cut, once per controller period:

- the **status** (arm -> controller), ``STATUS_FIELDS`` in this order: what
  the controller reads of the arm, exactly as the sensor blocks give it
  (after their fault blocks);
- the **command** (controller -> arm), ``COMMAND_FIELDS``: the motor commands.

In one process the two are wired straight through (``arm_status`` ->
``received_status``, ``tau_motor_mux`` -> ``received_command``); over LCM they
become ``arm_status_t`` and ``arm_command_t`` (shipcrane_drake/lcmtypes/), and
each half runs in a process of its own (shipcrane_drake/hil/).

Timing. The discrete MultibodyPlant steps in Drake's unrestricted-update
phase, before the discrete updates of the controllers at the same instant.
So in the one-process diagram the controller's update at t_n reads the
plant's state of t_(n+1) (the step just taken with the command c_(n-1)) and
its command c_n acts from the plant's next step: a sample and a computation
that take no time. A servo computer cannot do that: it reads the sensors at
t_n, after the arm's step to t_n, and its command c_n acts from the arm's
step at t_(n+1). ``DiagramConfig.transport_delay_periods`` = k >= 1 gives
the one-process diagram that timing: a StatusSampler (``status_sample``)
takes the status at t_n, the controller reads it (k - 1 periods later, through
``transport_delay``). k = 1 is one period more than k = 0, and the lockstep
HIL run (shipcrane_drake/hil/) gives the same logs as k = 1.
"""

from typing import NamedTuple


class CutField(NamedTuple):
    name: str
    size: int
    unit: str
    description: str


STATUS_FIELDS = (
    CutField("joint_state", 12, "rad | m, rad/s | m/s", "encoder positions q (6) then velocities v (6)"),
    CutField("base_tilt", 2, "rad", "inclinometers [pitch, roll], Sec. 3.3"),
    CutField("base_acceleration", 3, "m/s^2", "base origin's acceleration, base coordinates, gravity excluded"),
    CutField("base_angular_velocity", 3, "rad/s", "rate gyros, base coordinates"),
    CutField("load_cell_force", 3, "N", "load cells of joints 1-3, Eq. 3.12"),
)
COMMAND_FIELDS = (
    CutField("tau_motor", 6, "N m", "motor torques: motor shaft (joints 1-3), joint (joints 4-6)"),
)

STATUS_SIZE = sum(field.size for field in STATUS_FIELDS)
COMMAND_SIZE = sum(field.size for field in COMMAND_FIELDS)

# The systems at the cut, by the names build_diagram gives them.
ARM_STATUS = "arm_status"  # Multiplexer of STATUS_FIELDS (arm half)
RECEIVED_STATUS = "received_status"  # Demultiplexer of STATUS_FIELDS (controller half)
COMMAND_OUT = "tau_motor_mux"  # the controller half's motor commands
RECEIVED_COMMAND = "received_command"  # PassThrough (arm half): what the drives apply
STATUS_SAMPLE = "status_sample"  # StatusSampler on the status path (transport_delay_periods >= 1)
TRANSPORT_DELAY = "transport_delay"  # DiscreteTimeDelay of the sample (transport_delay_periods >= 2)


def status_slices() -> dict:
    """Field name -> slice of the status vector."""
    slices, start = {}, 0
    for field in STATUS_FIELDS:
        slices[field.name] = slice(start, start + field.size)
        start += field.size
    return slices
