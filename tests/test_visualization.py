"""The 3D view, the replays and teleoperation (issue 7).

Short runs only: a 2 s replay, two teleop sessions of at most 3 s.
"""

import json
import os
import types

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from shipcrane_drake.viz.browser import coloured_fraction, find_chromium, screenshot
from shipcrane_drake.cli.main import main
from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.config.commands import MODE_CARTESIAN, MODE_JOINT
from shipcrane_drake.systems.live_joystick import LiveJoystickSource, OperatorCommand
from shipcrane_drake.viz.teleop import (
    LIMIT_LABEL,
    MAX_JOINT_RAD_S,
    MAX_TRANSLATION_M_S,
    REFUSAL_LABEL,
    IkStatusMonitor,
    TeleopPanel,
    gamepad_rates,
    run_teleop,
    teleop_config,
)
from shipcrane_drake.viz.arm_view import (
    ACTUAL_PATH,
    COMMANDED_PATH,
    REPLAY_LEGEND_ID,
    REPLAY_PUBLISH_PERIOD_S,
    REPLAY_TIME_ID,
    ArmView,
    replay_title,
)

# ``meshcat``: the Meshcat server of tests/conftest.py.

def _pad(axes=(0.0, 0.0, 0.0, 0.0), buttons=()):
    values = [0.0] * 17
    for i in buttons:
        values[i] = 1.0
    return types.SimpleNamespace(index=0, axes=list(axes), button_values=values)


# --------------------------------------------------------------------------
# The default diagram has no viewer
# --------------------------------------------------------------------------
def test_default_diagram_has_no_viewer_systems():
    diagram, handles = build_diagram(DiagramConfig(), logging=False)
    names = {system.get_name() for system in diagram.GetSystems()}
    assert "joystick" in names
    assert not names & {"PathTraceDrawer", "IkStatusMonitor", "LiveJoystickSource"}
    assert not any("Meshcat" in type(system).__name__ for system in diagram.GetSystems())
    assert "meshcat_visualizer" not in handles.systems


# --------------------------------------------------------------------------
# Replays
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def replay(meshcat, tmp_path_factory):
    scenario = load_scenario("heavy-payload")
    scenario.duration_s = 2.0
    view = ArmView(meshcat, publish_period_s=REPLAY_PUBLISH_PERIOD_S, record=True)
    run = run_study(scenario, visualization=view)
    path = view.write_replay(tmp_path_factory.mktemp("replay") / "replay.html", title=replay_title(run.metrics),
                             duration_s=run.metrics["sim_time_s"])
    return run, view, path


def test_replay_page_has_a_title_a_clock_and_a_legend(replay):
    """A reviewer's page: which study, variant and payload; the simulated time while it
    plays (Meshcat's animation clock); and what the blue and red paths are."""
    run, _, path = replay
    page = path.read_text()
    title = replay_title(run.metrics)
    assert title == "Sec. 4.3.1 heavy-payload [compensated]: heavy payload (1361 kg)"
    assert f"<title>{title}</title>" in page and f">{title}</div>" in page
    assert f'id="{REPLAY_TIME_ID}"' in page and "viewer.animator" in page and "/ 2.0 s" in page
    assert f'id="{REPLAY_LEGEND_ID}"' in page
    assert "commanded path" in page and "actual end-effector path" in page
    assert "background:rgb(26, 89, 242)" in page and "background:rgb(230, 38, 26)" in page  # blue, red
    assert page.index(f'id="{REPLAY_TIME_ID}"') < page.rindex("</body>")


def test_replay_is_a_self_contained_page_with_the_path_lines(replay, meshcat):
    run, view, path = replay
    page = path.read_text()
    assert page.lstrip().lower().startswith("<!doctype html") or page.lstrip().startswith("<html")
    assert '<script src="http' not in page and "<script src='http" not in page  # offline: nothing fetched
    assert path.stat().st_size > 1e6  # three.js and the scene are inside
    assert meshcat.HasPath(COMMANDED_PATH) and meshcat.HasPath(ACTUAL_PATH)
    # The drawn lines are the commanded path and FK of the measured joints, 10 Hz.
    assert view.tracer is None  # simulate() freed the diagram; the points stay
    commanded, actual = view.commanded_points, view.actual_points
    assert len(actual) == len(commanded) == pytest.approx(21, abs=1)
    t_log, x_ref = run.result.signals["x_reference"]
    i = np.searchsorted(t_log, 1.0 - 1e-9)
    np.testing.assert_allclose(commanded[10], x_ref[i, :3], atol=1e-3)
    q_state = run.result.signals["joint_state"][1][i, :6]
    expected = run.result.handles.controller_model.end_effector_pose(q_state).translation()
    np.testing.assert_allclose(actual[10], expected, atol=1e-3)
    # The commanded move A-B lowers the tool (Sec. 4.3.1): the trace goes down.
    assert commanded[-1][2] < commanded[0][2] - 0.02
    assert actual[-1][2] < actual[0][2] - 0.02


@pytest.mark.skipif(find_chromium() is None, reason="headless Chromium is not installed (Debian: apt-get install chromium)")
def test_replay_renders_in_headless_chromium(replay, tmp_path):
    _, _, path = replay
    png = screenshot(path, tmp_path / "replay.png", width=960, height=600)
    # Not blank: Meshcat's empty page is a grey gradient (no coloured pixel);
    # the orange arm, blue wrist and green payload fill a few percent.
    assert coloured_fraction(png) > 0.005


def test_run_replay_alone_does_not_announce_a_meshcat_server(tmp_path):
    """--replay records into a file: no "listening for connections" URL to open (that is
    --meshcat's); the page is titled with the run. A fresh process, as a user runs it:
    Drake logs through Python's logging, which pytest would capture."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]

    def shipcrane_run(*flags, out):
        done = subprocess.run(
            [sys.executable, "-m", "shipcrane_drake", "run", "heavy-payload", "--set", "duration_s=0.2",
             "--no-plots", "--out", str(tmp_path / out), *flags],
            capture_output=True, text=True, timeout=300, cwd=tmp_path, stdin=subprocess.DEVNULL,
            env={**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH")]))},
        )
        # 0.2 s of the heavy task: the run ends inside A-B (2 s), is not complete, and misses (exit 1; a runaway
        # stop would be 3)
        assert done.returncode == 1, done.stderr
        metrics = json.loads((tmp_path / out / "metrics.json").read_text())
        assert (metrics["complete"], metrics["stop"], metrics["truncated_segments"]) == (False, None, ["A-B"])
        return done.stdout + done.stderr

    replay = tmp_path / "replay.html"
    output = shipcrane_run("--replay", str(replay), out="quiet")
    assert "listening for connections" not in output and "http://localhost" not in output
    assert f"replay: wrote {replay}" in output
    assert "heavy-payload [compensated]: heavy payload" in replay.read_text()
    live = shipcrane_run("--meshcat", out="live")  # live: the URL is the point
    assert "Meshcat listening for connections at http://localhost:" in live


def test_run_replay_flag_refuses_a_non_html_file(tmp_path, capsys):
    code = main(["run", "heavy-payload", "--out", str(tmp_path / "o"), "--replay", str(tmp_path / "r.txt")])
    assert code == 2
    assert "--replay" in capsys.readouterr().err


# --------------------------------------------------------------------------
# The live source and the panel
# --------------------------------------------------------------------------
def test_live_source_filters_toward_the_command_and_restarts_on_a_mode_switch():
    commands = {"now": OperatorCommand(np.array([0, 0, 0, 0.1, 0, 0.0]), np.zeros(6), MODE_CARTESIAN)}
    source = LiveJoystickSource(lambda t: commands["now"], poll_period_s=0.02, smoothing_s=0.1)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.001)  # one update (at t = 0)
    alpha = 1 - np.exp(-0.02 / 0.1)
    np.testing.assert_allclose(source.GetOutputPort("cartesian_velocity").Eval(context)[3], alpha * 0.1)
    simulator.AdvanceTo(1.0)
    np.testing.assert_allclose(source.GetOutputPort("cartesian_velocity").Eval(context)[3], 0.1, rtol=1e-3)
    commands["now"] = OperatorCommand(np.array([0, 0, 0, 0.1, 0, 0.0]), np.full(6, 0.05), MODE_JOINT)
    simulator.AdvanceTo(1.01)
    assert source.GetOutputPort("mode").Eval(context)[0] == MODE_JOINT
    np.testing.assert_array_equal(source.GetOutputPort("cartesian_velocity").Eval(context), np.zeros(6))
    np.testing.assert_allclose(source.GetOutputPort("joint_velocity").Eval(context), alpha * 0.05)
    assert source.GetOutputPort("segment_index").Eval(context)[0] == 1


def test_gamepad_mapping_follows_the_standard_layout():
    # Left stick pushed up (axis 1 negative): +x; right stick up: +z; RB: +roll.
    cartesian, joint = gamepad_rates([0.0, -1.0, 0.0, -1.0], [0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0])
    np.testing.assert_allclose(cartesian, [1.0, 0, 0, 1.0, 0, 1.0])
    np.testing.assert_allclose(joint, [0, 1.0, 1.0, 0, 1.0, 0])
    cartesian, _ = gamepad_rates([0.05, 0.05, 0.0, 0.0], [])  # inside the dead zone
    np.testing.assert_array_equal(cartesian, np.zeros(6))


def test_singularity_refusal_is_shown_on_the_panel(meshcat):
    meshcat.DeleteAddedControls()
    panel = TeleopPanel(meshcat, read_gamepad=lambda t: None)
    monitor = IkStatusMonitor(panel)
    context = monitor.CreateDefaultContext()
    monitor.GetInputPort("ik_status").FixValue(context, [1.0, 0.0])
    monitor.ForcedPublish(context)
    assert REFUSAL_LABEL in meshcat.GetButtonNames() and LIMIT_LABEL not in meshcat.GetButtonNames()
    monitor.GetInputPort("ik_status").FixValue(context, [0.0, 0.0])
    monitor.ForcedPublish(context)
    assert REFUSAL_LABEL not in meshcat.GetButtonNames()
    assert monitor.refused_samples == 1


# --------------------------------------------------------------------------
# Teleoperation loop, headless, scripted input
# --------------------------------------------------------------------------
def test_teleop_cartesian_moves_the_end_effector_as_commanded(meshcat):
    """Stick up (+x, gamepad) and the z slider (+z) for 3 s in real time."""
    stick = 0.55  # (0.55 - 0.1) / 0.9 = half deflection after the dead zone
    result = run_teleop(
        teleop_config("heavy", "none"), meshcat, duration_s=3.0, realtime_rate=1.0,
        read_gamepad=lambda t: _pad(axes=(0.0, -stick, 0.0, 0.0)),
        on_start=lambda panel: meshcat.SetSliderValue("z rate (m/s)", 0.04),
    )
    assert result.stop_reason == "duration reached"
    assert result.sim_time_s == pytest.approx(3.0)
    moved = result.end_position_m - result.start_position_m
    vx = 0.5 * MAX_TRANSLATION_M_S
    # Commanded: x at 0.05 m/s, z at 0.04 m/s, after the 0.15 s smoothing lag.
    assert moved[0] == pytest.approx(vx * (3.0 - 0.15), abs=0.03)
    assert moved[2] == pytest.approx(0.04 * (3.0 - 0.15), abs=0.03)
    assert abs(moved[1]) < 0.01
    assert result.refused_samples == 0


def test_teleop_gamepad_switches_to_joint_mode_and_stops(meshcat):
    """A pressed at 0.2 s (joint mode), left stick right (joint 1), Start at 1.5 s."""

    def pad(t):
        buttons = [0] if 0.2 <= t < 0.3 else [9] if t >= 1.5 else []
        return _pad(axes=(1.0 if t >= 0.3 else 0.0, 0.0, 0.0, 0.0), buttons=buttons)

    result = run_teleop(teleop_config("light", "none"), meshcat, duration_s=5.0, realtime_rate=0.0,
                        read_gamepad=pad)
    assert result.stop_reason == "stopped by the operator"
    assert result.sim_time_s < 1.7
    delta = result.end_q - result.start_q
    # Joint 1 at MAX_JOINT_RAD_S from 0.3 s (stick pushed after the switch)
    # to the stop, after the 0.15 s smoothing lag; the other joints hold.
    assert delta[0] == pytest.approx(MAX_JOINT_RAD_S * (result.sim_time_s - 0.3 - 0.15), abs=0.02)
    assert np.all(np.abs(delta[3:]) < 0.01)


def test_cli_run_with_live_view_and_replay(tmp_path, capsys):
    replay = tmp_path / "replay.html"
    code = main(["run", "heavy-payload", "--set", "duration_s=0.5", "--meshcat", "--replay", str(replay),
                 "--no-plots", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1  # ran 0.5 s of the task, not complete: its targets are missed (exit 1), not stopped (3)
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert (metrics["complete"], metrics["stop"], metrics["sim_time_s"]) == (False, None, pytest.approx(0.5))
    assert "http://localhost:" in err  # the live view's URL, bound to localhost
    assert replay.stat().st_size > 1e6 and f"replay: wrote {replay}" in err


def test_cli_teleop_bounded_run_reports_its_real_time_rate(capsys):
    assert main(["teleop", "--payload", "light", "--duration", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "duration reached; 0.3 s simulated" in out and "x real time (target 1.0)" in out


def test_cli_teleop_refuses_bad_input(capsys):
    assert main(["teleop", "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err
    assert main(["teleop", "--payload", "anvil"]) == 2
    assert "payload" in capsys.readouterr().err
