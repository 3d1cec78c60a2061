"""The two halves of the diagram, stepped apart, against the one-process diagram (diagram/cut.py, hil/stepping.py).

The cut must change nothing: stepped in lockstep, each with its own
Simulator, the arm half and the controller half give the logs of the
one-process diagram with ``transport_delay_periods`` = 1, bit for bit. And
that delay is real: 0, 1 and 2 periods give three different runs.
"""

import numpy as np
import pytest

from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.cut import STATUS_FIELDS, STATUS_SAMPLE, STATUS_SIZE, TRANSPORT_DELAY, status_slices
from shipcrane_drake.diagram.simulate import simulate
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.hil.half_diagram import ARM, CONTROLLER, build_half
from shipcrane_drake.hil.stepping import lockstep_in_one_process
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.scenarios.scenario import load_scenario

DURATION_S = 0.6


def _config(scenario: str, variant: str) -> DiagramConfig:
    loaded = load_scenario(scenario)
    config = loaded.diagram_config(loaded.variant(variant))
    config.log_period_s = config.controller_period_s  # every step compared
    return config


@pytest.mark.parametrize("scenario, variant", [("heavy-payload", "compensated"), ("ship-motion", "compensated")])
def test_lockstep_halves_equal_the_one_process_diagram_with_one_period_of_delay(scenario, variant):
    config = _config(scenario, variant)
    logs, stop = lockstep_in_one_process(config, DURATION_S)
    assert stop is None
    config.transport_delay_periods = 1
    reference = simulate(config, duration_s=DURATION_S)
    assert sorted(logs) == sorted(reference.signals)
    for name, (t, values) in reference.signals.items():
        t_split, values_split = logs[name]
        np.testing.assert_array_equal(t_split, t, err_msg=name)
        np.testing.assert_array_equal(values_split, values, err_msg=name)
    moved = reference.signals["joint_state"][1][-1, :6] - reference.signals["joint_state"][1][0, :6]
    assert np.abs(moved).max() > 1e-3  # the arm moved: the comparison saw a motion, not a rest


def test_each_period_of_transport_delay_changes_the_run():
    config = _config("heavy-payload", "compensated")
    finals = []
    for k in (0, 1, 2):
        config.transport_delay_periods = k
        diagram, handles = build_diagram(config, logging=False)
        assert (STATUS_SAMPLE in handles.systems) == (k >= 1) and (TRANSPORT_DELAY in handles.systems) == (k >= 2)
        handles.release()
        finals.append(simulate(config, duration_s=0.3).signals["tau_motor"][1][-1])
    assert not np.array_equal(finals[0], finals[1]) and not np.array_equal(finals[1], finals[2])


def test_the_halves_export_the_cut_and_hold_only_their_own_systems():
    config = DiagramConfig(payload="light", ship_motion=thesis_ship_motion())
    arm, arm_handles = build_half(config, ARM)
    controller, controller_handles = build_half(config, CONTROLLER)
    assert arm.GetInputPort("command").size() == 6 and arm.GetOutputPort("status").size() == STATUS_SIZE
    assert controller.GetInputPort("status").size() == STATUS_SIZE and controller.GetOutputPort("command").size() == 6
    assert "plant" in arm_handles.systems and "ResolvedRateIK" not in arm_handles.systems
    assert "ResolvedRateIK" in controller_handles.systems and "plant" not in controller_handles.systems
    assert "RunawayMonitor" in controller_handles.systems
    assert set(arm_handles.loggers) & set(controller_handles.loggers) == set()
    assert sum(field.size for field in STATUS_FIELDS) == STATUS_SIZE
    assert status_slices()["load_cell_force"] == slice(STATUS_SIZE - 3, STATUS_SIZE)


def test_a_finer_plant_step_is_refused_for_a_split_run():
    with pytest.raises(ConfigError, match="plant_time_step_s: 0.0005 s must equal controller_period_s"):
        build_half(DiagramConfig(payload="light", plant_time_step_s=5e-4), ARM)


@pytest.mark.parametrize("value, says", [(-1, r"-1 must be an integer in \[0, 100\] controller periods"),
                                         (101, r"101 must be an integer in \[0, 100\]"),
                                         (1.5, "1.5 is not an integer"), (True, "True")])
def test_transport_delay_periods_out_of_range_is_refused_by_name(value, says):
    with pytest.raises(ConfigError, match=f"transport_delay_periods: {says}"):
        build_diagram(DiagramConfig(payload="light", transport_delay_periods=value))
