"""Scenario files: the bundled ones are valid; broken ones are explained."""

import subprocess
import sys
import textwrap
import types

import pytest

from shipcrane_drake.scenarios.checks import scenario_problems

from shipcrane_drake.cli.run import check_file, validate_file
from shipcrane_drake.scenarios.scenario import bundled_scenarios, load_scenario, repeatability_commands, square_wave_commands

STUDIES = ["heavy-payload", "light-payload", "resolution", "repeatability", "ship-motion", "friction-extraction"]


def shipcrane(*args):
    """The command in its own process (its exit status as the shell sees it)."""
    return subprocess.run([sys.executable, "-m", "shipcrane_drake", *args], capture_output=True, text=True, timeout=600)


def shipcrane_here(capsys, *args):
    """The command's ``main`` in this process: the same exit code and texts, without a process's start-up
    (seconds on a slow machine); the real process is checked by the tests that call :func:`shipcrane`."""
    from shipcrane_drake.cli.main import main

    capsys.readouterr()
    code = main(list(args))
    out, err = capsys.readouterr()
    return types.SimpleNamespace(returncode=code, stdout=out, stderr=err)


def test_every_chapter_4_study_is_bundled_and_valid():
    assert set(STUDIES) <= set(bundled_scenarios())
    for name in bundled_scenarios():
        assert scenario_problems(load_scenario(name)) == [], name


def test_heavy_task_commands_follow_the_text():
    """Sec. 4.3.1: A-B 0.1 m down in 2 s ... E-F 25 mm up in 5 s + 4 s."""
    commands = {c.name: c for c in load_scenario("heavy-payload").expanded_commands()}
    assert commands["A-B"].translation_m == [0.0, 0.0, -0.1] and commands["A-B"].duration_s == 2.0
    assert abs(sum(v * v for v in commands["B-C"].translation_m) ** 0.5 - 0.6) < 1e-3
    assert commands["C-D"].mode == "joint" and abs(commands["C-D"].joint_delta[4] - 1.0471975511965976) < 1e-12
    assert commands["E-F"].translation_m[2] == 0.025 and commands["E-F"].settle_s == 4.0
    assert sum(c.total_s for c in commands.values()) == 41.0


def test_generated_commands():
    square = load_scenario("resolution").square_wave
    edges = square_wave_commands(square)
    assert len(edges) == 2 * square.cycles
    assert all(abs(e.total_s - 0.5 / square.frequency_hz) < 1e-12 for e in edges)
    assert sum(e.translation_m[1] for e in edges) == pytest.approx(0.0)
    rp = load_scenario("repeatability").repeatability
    moves = repeatability_commands(rp)
    assert len(moves) == 2 * rp.count
    out = [m for m in moves if m.name.startswith("out-")]
    mean = sum(sum(v * v for v in m.translation_m) ** 0.5 for m in out) / len(out)
    assert mean == pytest.approx(rp.mean_departure_m, rel=0.2)
    assert repeatability_commands(rp)[0].translation_m == moves[0].translation_m  # seeded


def test_ship_motion_study_uses_the_light_task_commands():
    ship = load_scenario("ship-motion").expanded_commands()
    light = load_scenario("light-payload").expanded_commands()
    assert ship == light


def test_repeatability_starts_near_point_d_of_the_heavy_task():
    from shipcrane_drake.scenarios.scenario import StartFrom, start_configuration_after

    scenario = load_scenario("repeatability")
    config = scenario.diagram_config(scenario.variants[0])
    at_c = start_configuration_after(StartFrom("heavy-payload", "B-C"))
    # C-D turns joint 5 by 60 deg and nothing else (Sec. 4.3.1).
    assert config.start_q[4] - at_c[4] == pytest.approx(60.0, abs=1e-6)
    assert config.start_q[:4] == pytest.approx(at_c[:4], abs=1e-9)


BROKEN = {
    "unknown key": ("name: x\nbogus_field: 3\n", "bogus_field"),
    "bad payload": ("name: x\ndiagram: {payload: anvil}\n", "anvil"),
    "negative duration": (
        "name: x\ndiagram:\n  commands:\n    - {name: a, mode: cartesian, duration_s: -2.0}\n",
        "commands[0].duration_s",
    ),
    "bad mode": ("name: x\ndiagram:\n  commands:\n    - {name: a, mode: sideways, duration_s: 2.0}\n", "commands[0].mode"),
    "start outside Table A.1": ("name: x\ndiagram: {start_q: [0, -90, 1.5, 90, 30, 0]}\n", "start_q[2]"),
    "unknown target": ("name: x\nsegment_targets:\n  - {target: table_9_9, segments: []}\n", "table_9_9"),
    "bad ship motion": ("name: x\nship_motion: stormy\n", "ship_motion"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_validate_names_the_broken_field(tmp_path, case, capsys):
    text, field = BROKEN[case]
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    problems = validate_file(str(path))
    assert problems and any(field in p for p in problems), problems
    result = shipcrane_here(capsys, "validate", str(path))
    assert result.returncode == 2
    assert field in result.stderr and "Traceback" not in result.stderr


def test_validate_accepts_a_bundled_scenario():
    result = shipcrane("validate", "heavy-payload")
    assert result.returncode == 0 and "valid" in result.stdout


def test_cli_run_rejects_bad_input_with_exit_code_2(tmp_path, capsys):
    result = shipcrane("run", "no-such-study")  # once in a real process: the status the shell sees
    assert result.returncode == 2 and "no-such-study" in result.stderr and "Traceback" not in result.stderr
    result = shipcrane_here(capsys, "run", "resolution", "--set", "diagram.payload=anvil", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "anvil" in result.stderr
    result = shipcrane_here(capsys, "run", "resolution", "--set", "diagram.colour=red", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "colour" in result.stderr


def test_set_override_checks_types():
    report = check_file("resolution", ["duration_s=4", "diagram.friction_compensation=false"])
    assert not report.errors
    assert report.scenario.duration_s == 4
    assert report.scenario.diagram.friction_compensation is False
    report = check_file("resolution", ["diagram.plant_friction=maybe"])
    assert report.scenario is None or report.errors
    assert any("diagram.plant_friction" in e and "true or false" in e for e in report.errors), report.errors

def test_a_user_scenario_file_runs(tmp_path):
    path = tmp_path / "crate.yaml"
    path.write_text(
        textwrap.dedent(
            """
            name: crate-move
            description: a 500 kg crate moved sideways
            diagram:
              custom_payload: {name: crate, mass_kg: 500.0, com_m: [0.0, 0.25, 0.0],
                               inertia_kgm2: {ixx: 60.0, iyy: 60.0, izz: 20.0}}
              commands:
                - {name: side, mode: cartesian, duration_s: 2.0, settle_s: 1.0, translation_m: [0.0, 0.05, 0.0]}
            segment_targets:
              - {target: light_all, segments: [side]}
            """
        )
    )
    out = tmp_path / "out"
    result = shipcrane("run", str(path), "--out", str(out), "--no-plots")
    assert result.returncode == 0, result.stderr
    import json

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["payload_kg"] == 500.0 and metrics["segments"][0]["name"] == "side"
    assert (out / "timeseries.npz").exists()
