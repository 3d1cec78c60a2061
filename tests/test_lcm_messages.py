"""The LCM messages of the controller/arm split (shipcrane_drake/lcmtypes, shipcrane_drake/hil/messages.py):
the committed Python is what lcm-gen makes of the .lcm files today, the messages round-trip bit for bit for any
number of joints, and Drake's LCM systems carry them from one diagram to another."""

import struct

import numpy as np
import pytest

from shipcrane_drake.hil import messages
from shipcrane_drake.lcmtypes import arm_command_t, arm_status_t


def test_the_committed_python_is_what_lcm_gen_makes_of_the_definitions():
    """Edit a .lcm file without regenerating (python -m shipcrane_drake.hil.messages) and this fails."""
    assert [p.name for p in messages.message_definitions()] == ["arm_command_t.lcm", "arm_status_t.lcm"]
    generated = messages.generate()
    assert sorted(generated) == ["__init__.py", "arm_command_t.py", "arm_status_t.py"]
    assert messages.committed() == generated


def _status(rng, joints=6, load_cells=3):
    status = arm_status_t()
    status.utime, status.seq = 41_000_000, 41_001
    status.num_joints, status.num_load_cells = joints, load_cells
    status.q, status.v = rng.standard_normal(joints).tolist(), rng.standard_normal(joints).tolist()
    status.load_cell_force = (1e4 * rng.standard_normal(load_cells)).tolist()
    status.load_cell_valid = [i < load_cells - 1 for i in range(load_cells)]  # the last one invalid
    status.base_tilt = rng.standard_normal(2).tolist()
    status.base_angular_velocity, status.base_acceleration = rng.standard_normal(3).tolist(), rng.standard_normal(3).tolist()
    return status


def test_a_status_and_a_command_round_trip_bit_for_bit_for_any_number_of_joints(rng):
    for joints, load_cells in ((6, 3), (7, 0), (1, 1)):  # the thesis arm, a 7-joint arm with no load cells, one joint
        status = _status(rng, joints, load_cells)
        back = arm_status_t.decode(status.encode())
        for name in arm_status_t.__slots__:
            value = getattr(back, name)  # arrays decode as tuples; doubles survive exactly
            assert (list(value) if isinstance(value, tuple) else value) == getattr(status, name), name
    command = arm_command_t()
    command.utime, command.status_seq, command.num_joints = 41_000_000, 41_001, 6
    command.tau_motor = rng.standard_normal(6).tolist()
    command.mode = arm_command_t.BRAKE
    back = arm_command_t.decode(command.encode())
    assert (back.status_seq, list(back.tau_motor), back.mode) == (41_001, command.tau_motor, 2)
    assert (arm_command_t.RUN, arm_command_t.HOLD, arm_command_t.BRAKE) == (0, 1, 2)


def test_a_message_of_the_other_type_or_a_wrong_length_is_refused(rng):
    status = _status(rng)
    with pytest.raises(ValueError, match="Decode error"):
        arm_command_t.decode(status.encode())
    status.q = status.q[:5]  # num_joints says 6: refused, not padded or cut
    with pytest.raises(struct.error):
        status.encode()


def test_drakes_lcm_systems_carry_the_status_between_two_diagrams(rng):
    """The transport the halves use: an LcmPublisherSystem in one diagram, an LcmSubscriberSystem in another,
    on one DrakeLcm (memq://: in this process). The subscriber's output is the published message."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
    from pydrake.systems.primitives import ConstantValueSource
    from pydrake.common.value import Value

    lcm = DrakeLcm("memq://")
    status = _status(rng)
    sender = DiagramBuilder()
    source = sender.AddSystem(ConstantValueSource(Value[object](status)))
    publisher = sender.AddSystem(LcmPublisherSystem.Make("SHIPCRANE_STATUS", arm_status_t, lcm, publish_period=1e-3))
    sender.Connect(source.get_output_port(0), publisher.get_input_port(0))
    receiver = DiagramBuilder()
    receiver.AddSystem(LcmInterfaceSystem(lcm))
    subscriber = receiver.AddSystem(LcmSubscriberSystem.Make("SHIPCRANE_STATUS", arm_status_t, lcm))
    receiving = receiver.Build()
    sending = Simulator(sender.Build())
    listening = Simulator(receiving)
    sending.AdvanceTo(1e-3)
    listening.AdvanceTo(1e-3)
    got = subscriber.get_output_port(0).Eval(subscriber.GetMyContextFromRoot(listening.get_context()))
    assert got.encode() == status.encode()
    np.testing.assert_array_equal(got.q, status.q)
