"""Runaway stops: each check ends a short, forced run with a record of when, where and
why, and the partial metrics and time series are written, marked incomplete."""

import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.cli.main import main
from shipcrane_drake.config.diagram_config import DiagramConfig, PidGains
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS, table_gains
from shipcrane_drake.report.run_files import load_run, write_run
from shipcrane_drake.analysis.holding_torques import workspace_holding_torques
from shipcrane_drake.config.faults import EncoderFault, FaultConfig, LoadCellFault
from shipcrane_drake.config.runaway import EXIT_INTERRUPTED, EXIT_RUNAWAY, RunawayLimits
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.diagram.simulate import run_diagram, simulate
from shipcrane_drake.systems import sensor_faults
from shipcrane_drake.systems.runaway_monitor import TRACKING_CHECK_PERIOD_S, event_due
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.config.commands import CommandSegment
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


def heavy_study(duration_s=0.6, **runaway):
    """heavy-payload cut to ``duration_s`` with the given runaway bounds."""
    scenario = load_scenario("heavy-payload")
    scenario.duration_s = duration_s
    scenario.variants = scenario.variants[:1]
    for key, value in runaway.items():
        setattr(scenario.diagram.runaway, key, value)
    return scenario


def assert_partial_results_written(run, tmp_path, stop_time):
    write_run(run, tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["meets_targets"] is False
    assert metrics["stop"]["reason"] == run.result.stop.reason
    assert metrics["stop"]["time_s"] == pytest.approx(stop_time)
    assert metrics["stop_reason"] == run.result.stop.message
    record = load_run(tmp_path)
    t, state = record.signal("joint_state")
    assert len(t) >= 1 and t[-1] <= stop_time + 1e-9 and t[-1] >= stop_time - 0.0101  # logged every 10 ms
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporary file
    return metrics


def test_torque_limit_stop_names_the_joint_and_writes_partial_results(tmp_path):
    limits = list(ARM.actuators.motor_torque_limits)
    limits[1] = 20.0  # joint 2 holds the heavy payload at pose A with 31.9 N m (motor side)
    run = run_study(heavy_study(motor_torque_limits=limits))
    stop = run.result.stop
    assert (stop.reason, stop.joint, stop.signal, stop.limit) == ("torque_limit", 2, "tau_motor", 20.0)
    assert stop.value == pytest.approx(31.87, abs=0.05)
    assert stop.time_s == pytest.approx(RunawayLimits().check_period_s)  # the first check
    assert "joint 2" in stop.message and not run.result.completed
    assert_partial_results_written(run, tmp_path, stop.time_s)


@pytest.mark.parametrize(
    "bounds, reason, joint",
    [
        (dict(tracking_error_limit_m=2e-4), "tracking_error", None),
        (dict(joint_error_limit_deg=0.002, tracking_error_limit_m=math.inf), "joint_tracking_error", "revolute"),
    ],
)
def test_tracking_bounds_stop_the_run(tmp_path, bounds, reason, joint):
    run = run_study(heavy_study(**bounds))
    stop = run.result.stop
    assert stop.reason == reason and 0 < stop.time_s < 0.6
    if joint is None:
        assert stop.joint is None and stop.where == "end-effector" and stop.value > 2e-4 and stop.unit == "m"
    else:
        assert stop.joint in (1, 2, 4, 5, 6) and abs(stop.value) > np.deg2rad(0.002)
    metrics = assert_partial_results_written(run, tmp_path, stop.time_s)
    assert metrics["sim_time_s"] == pytest.approx(stop.time_s)


def test_estimator_windup_stops_the_run(tmp_path):
    run = run_study(heavy_study(duration_s=1.5, estimator_limits=[1.0, 1.0, 1.0]))
    stop = run.result.stop
    assert stop.reason == "estimator_windup" and stop.joint in (4, 5, 6) and stop.signal == "friction_magnitude"
    assert abs(stop.value) > 1.0 and stop.limit == 1.0
    assert_partial_results_written(run, tmp_path, stop.time_s)


def test_joint_limit_stop():
    """Joint 4 driven from 100 deg towards its 105 deg end (Table A.1); a soft limit 2 deg inside."""
    params = ARM
    pose_a = params.pose("A")
    q0 = np.where(params.is_prismatic(), pose_a, np.rad2deg(pose_a))
    q0[3] = 100.0
    config = DiagramConfig(payload="light", start_q=q0.tolist(), commands=[
        CommandSegment(name="up", mode="joint", duration_s=1.0, joint_delta=[0, 0, 0, np.deg2rad(8.0), 0, 0])],
        allow_joint_limit_stops=True)  # the path runs into joint 4's stop: the point of the test
    config.runaway.joint_limit_tolerance_deg = -2.0
    result = simulate(config, duration_s=1.2)
    stop = result.stop
    assert (stop.reason, stop.joint, stop.signal) == ("joint_limit", 4, "joint_state")
    assert stop.limit == pytest.approx(np.deg2rad(103.0)) and stop.value > stop.limit
    assert 0.3 < stop.time_s < 1.0 and "upper limit 105 deg" in stop.message
    t, state = result.signals["joint_state"]
    assert t[-1] <= stop.time_s + 1e-9 and np.rad2deg(state[-1, 3]) > 103.0


def unstable_config(**runaway) -> DiagramConfig:
    """Light payload with K_P 1e8 times Table B.2's: diverges within 20 ms."""
    gains = table_gains(ARM, "light")
    custom = PidGains(**{k: (getattr(gains, k) * (1e8 if k == "kp" else 1.0)).tolist() for k in GAIN_FIELDS})
    config = DiagramConfig(payload="light", gains="custom", custom_gains=custom, commands=[
        CommandSegment(name="m", duration_s=0.5, translation_m=[0.0, 0.05, 0.0])])
    for key, value in dict(motor_torque_limits=[1e300] * 6, estimator_limits=[1e300] * 3,
                           tracking_error_limit_m=math.inf, joint_error_limit_deg=math.inf,
                           joint_error_limit_m=math.inf, joint_limit_tolerance_deg=math.inf,
                           joint_limit_tolerance_m=math.inf, **runaway).items():
        setattr(config.runaway, key, value)
    return config


def test_divergence_that_drake_catches_first_is_a_clean_solver_failure_stop():
    result = simulate(unstable_config(), duration_s=0.5)
    stop = result.stop
    assert stop.reason == "solver_failure" and stop.signal == "plant" and stop.time_s < 0.05
    assert "the simulation failed" in stop.message and not result.completed
    assert len(result.signals["joint_state"][0]) >= 1


def nan_from_50_ms(monkeypatch, block, calc: str, port: str, index: int):
    """Makes ``block``'s output ``calc`` read NaN at ``index`` from t = 0.05 s (its input ``port`` otherwise)."""

    def nan_after_50_ms(self, context, output):
        value = getattr(self, port).Eval(context).copy()
        if context.get_time() >= 0.05:
            value[index] = np.nan
        output.set_value(value)

    monkeypatch.setattr(block, calc, nan_after_50_ms)


def test_nan_in_a_controller_is_caught_before_the_plant_uses_it(monkeypatch):
    """A NaN in joint 2's load-cell reading (a software fault) from t = 0.05 s.

    The torque loop's command goes NaN at its 0.05 s update; the 1 ms check
    at 0.051 s stops the run before the plant's step uses it.
    """
    nan_from_50_ms(monkeypatch, sensor_faults.LoadCellFaultBlock, "_calc_force", "_force", 1)
    config = DiagramConfig(payload="light", faults=FaultConfig(load_cells=LoadCellFault()))
    config.runaway.check_period_s = 0.001
    result = simulate(config, duration_s=0.2)
    stop = result.stop
    assert stop.reason == "non_finite" and stop.joint == 2 and stop.signal == "tau_motor"
    assert stop.time_s == pytest.approx(0.051) and math.isnan(stop.value)
    assert np.all(np.isfinite(result.signals["joint_state"][1]))  # the plant never used it


def test_nan_reaching_the_controller_model_is_a_clean_stop(monkeypatch):
    """A NaN encoder reading reaches the controller model (which refuses it): still a stop record."""
    nan_from_50_ms(monkeypatch, sensor_faults.EncoderFaultBlock, "_calc", "_q", 4)
    result = simulate(DiagramConfig(payload="light", faults=FaultConfig(encoder=EncoderFault()),
                                    runaway=RunawayLimits(enabled=False)), duration_s=0.2)
    assert result.stop.reason == "solver_failure" and result.stop.time_s == pytest.approx(0.05)
    assert "joint positions are not finite" in result.stop.message


def test_the_monitor_reads_the_encoders_and_names_a_nan_reading(monkeypatch):
    """The monitor runs on the servo computer (diagram/halves.py): it sees the encoder reading, and a NaN
    there is its non-finite stop on joint_state, joint 5, before any model is asked to use it."""
    nan_from_50_ms(monkeypatch, sensor_faults.EncoderFaultBlock, "_calc", "_q", 4)
    result = simulate(DiagramConfig(payload="light", faults=FaultConfig(encoder=EncoderFault())), duration_s=0.2)
    stop = result.stop
    assert (stop.reason, stop.signal, stop.joint) == ("non_finite", "joint_state", 5), stop
    assert stop.time_s == pytest.approx(0.05) and math.isnan(stop.value)


def test_a_diagram_run_twice_gives_the_same_stop_and_logs():
    """Every run state (the monitor's stop, the IK's singular-value bounds, the
    controllers' states) lives in the Context: a second run of the same diagram,
    in a new context, needs no reset and repeats the first exactly."""
    stopping = heavy_study(motor_torque_limits=[26.0, 20.0, 12.5, 26000.0, 9000.0, 9000.0])
    moving = load_scenario("heavy-payload")
    for scenario, duration_s, reason in ((stopping, 0.3, "torque_limit"), (moving, 0.5, None)):
        config = scenario.diagram_config(scenario.variants[0])
        diagram, handles = build_diagram(config)
        runs = []
        for _ in range(2):
            simulator, stop, _ = run_diagram(diagram, handles, duration_s)
            runs.append((stop, handles.logs(simulator.get_context())))
        (stop_1, logs_1), (stop_2, logs_2) = runs
        assert stop_1 == stop_2 and (stop_1 is None) == (reason is None)
        assert reason is None or stop_1.reason == reason
        assert logs_1.keys() == logs_2.keys()
        for name in logs_1:
            np.testing.assert_array_equal(logs_1[name][0], logs_2[name][0])
            np.testing.assert_array_equal(logs_1[name][1], logs_2[name][1])
        handles.release()


def test_the_monitors_schedule_is_drakes():
    """RunawayMonitor.stop tells which checks are due at an instant as Drake schedules them."""

    class Clock(LeafSystem):
        def __init__(self, periods):
            super().__init__()
            self.times = {p: [] for p in periods}
            for p in periods:
                self.DeclarePeriodicPublishEvent(p, 0.0, lambda context, p=p: self.times[p].append(context.get_time()))

    periods = (RunawayLimits().check_period_s, TRACKING_CHECK_PERIOD_S, 0.001, 0.003)
    clock = Clock(periods)
    simulator = Simulator(clock)
    simulator.AdvanceTo(5.0)
    instants = sorted({t for times in clock.times.values() for t in times})
    for p in periods:
        assert [t for t in instants if event_due(t, p)] == clock.times[p]


def test_ctrl_c_gives_the_same_record(tmp_path):
    def interrupt(t, t_end, wall):  # called after each simulated second
        raise KeyboardInterrupt

    scenario = heavy_study(duration_s=2.0)
    run = run_study(scenario, progress=interrupt)
    stop = run.result.stop
    assert stop.reason == "interrupted" and stop.joint is None
    assert stop.time_s == pytest.approx(1.0) and "Ctrl-C" in stop.message
    assert_partial_results_written(run, tmp_path, stop.time_s)


def test_cli_exit_codes_and_existing_output_is_kept(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    args = ["run", "heavy-payload", "--no-plots", "--out", str(out), "--set", "duration_s=0.3",
            "--set", "diagram.runaway.motor_torque_limits=[26, 20, 12.5, 26000, 9000, 9000]"]
    assert main(args) == EXIT_RUNAWAY == 3
    assert "run stopped early" in capsys.readouterr().err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["stop"]["reason"] == "torque_limit"
    assert metrics["stop"]["joint"] == 2
    before = (out / "metrics.json").read_bytes()
    assert main(args) == 2  # the folder is not empty: refused, nothing overwritten
    assert "not empty" in capsys.readouterr().err and (out / "metrics.json").read_bytes() == before

    import shipcrane_drake.cli.run as cli_run

    class CtrlC:
        def __init__(self, label):
            pass

        def __call__(self, t, t_end, wall):
            raise KeyboardInterrupt

    monkeypatch.setattr(cli_run, "Progress", CtrlC)
    out2 = tmp_path / "interrupted"
    assert main(["run", "heavy-payload", "--no-plots", "--out", str(out2), "--set", "duration_s=2"]) == EXIT_INTERRUPTED
    metrics = json.loads((out2 / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["stop"]["reason"] == "interrupted"
    assert metrics["stop"]["time_s"] == pytest.approx(1.0)  # the first progress call, after 1 s


def test_actuator_limits_are_twice_the_workspace_holding_torques():
    """data/arms/garretson-2005.yaml (actuators): 2x the heavy payload's holding torque anywhere (tilt <= 13 deg)."""
    limits = np.asarray(ARM.actuators.motor_torque_limits)
    holding = workspace_holding_torques(ARM, "heavy", samples=400, seed=1)
    assert np.all(limits >= 2.0 * holding)
    assert np.all(limits <= 2.0 * np.array([12.84, 41.56, 6.25, 12889, 4424, 4476]) * 1.02)  # the 20000-sample maxima
