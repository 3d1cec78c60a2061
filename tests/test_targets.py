"""A scenario's own targets beside the thesis's presets (issue 18, item 7).

``targets: [{name, translational_m, orientation_deg}]`` declares a target,
``segment_targets`` names it like a preset (Tables 4.1, 4.3); the checks name
the field and line of every problem; metrics.json records which target judged
each segment, its limits and its source ("Table 4.1" ... or "scenario").
"""

import json
import subprocess
import sys
import textwrap

import pytest

from shipcrane_drake.scenarios.checks import check_scenario_text
from shipcrane_drake.scenarios.scenario import load_scenario

# The light-payload task's first move (Sec. 4.3.2) and a short slow shift,
# judged by the user's own 1 cm / 1 deg target: A-B peaks at ~1.9 cm (fails),
# the shift at ~0.1 cm (passes). 12 s simulated.
LIGHT_1CM = textwrap.dedent("""\
    name: light-1cm
    description: "the light task's raise and a slow 2 cm shift against our own 1 cm target"
    diagram:
      payload: light
      gains: auto
      start_pose: A
      commands:
        - {name: A-B, mode: cartesian, duration_s: 5.0, settle_s: 2.0, translation_m: [0.0, 0.0, 0.75]}
        - {name: shift, mode: cartesian, duration_s: 4.0, settle_s: 1.0, translation_m: [0.0, 0.02, 0.0]}
    targets:
      - {name: my_1cm, translational_m: 0.01, orientation_deg: 1.0}
    segment_targets:
      - {target: my_1cm, segments: [A-B, shift]}
    """)


def shipcrane(*args):
    return subprocess.run([sys.executable, "-m", "shipcrane_drake", *args], capture_output=True, text=True,
                          timeout=600)


def check(text: str):
    return check_scenario_text(textwrap.dedent(text), source="t.yaml")


def test_a_scenarios_own_target_is_valid_and_judges_its_segments():
    report = check(LIGHT_1CM)
    assert report.errors == [] and report.warnings == []
    judged = report.scenario.segment_target_of()
    assert {name: (t.name, t.translational_m, t.orientation_deg, t.source) for name, t in judged.items()} == {
        "A-B": ("my_1cm", 0.01, 1.0, "scenario"), "shift": ("my_1cm", 0.01, 1.0, "scenario")}


def test_the_thesis_presets_stay_available_unchanged():
    heavy = load_scenario("heavy-payload").segment_target_of()
    assert (heavy["B-C"].name, heavy["B-C"].translational_m, heavy["B-C"].orientation_deg, heavy["B-C"].source) == (
        "heavy_a_to_e", 0.025, 5.0, "Table 4.1")
    assert (heavy["E-F"].name, heavy["E-F"].translational_m, heavy["E-F"].source) == (
        "heavy_insertion", 0.010, "Table 4.1")
    light = load_scenario("light-payload").segment_target_of()
    assert {t.source for t in light.values()} == {"Table 4.3"}


BASE = textwrap.dedent("""\
    name: x
    diagram:
      payload: light
      commands:
        - {name: up, mode: cartesian, duration_s: 2.0, settle_s: 1.0, translation_m: [0.0, 0.0, 0.05]}
        - {name: side, mode: cartesian, duration_s: 2.0, settle_s: 1.0, translation_m: [0.0, 0.05, 0.0]}
    """)  # 6 lines: a targets: key is on line 7, its first entry on line 8

BROKEN_TARGETS = {
    "zero limit": ("targets:\n  - {name: t, translational_m: 0.0, orientation_deg: 1.0}\n"
                   "segment_targets:\n  - {target: t, segments: [up]}\n",
                   "targets[0].translational_m (line 8): 0.0 must be a finite number > 0 (m)"),
    "negative orientation": ("targets:\n  - {name: t, translational_m: 0.01, orientation_deg: -1.0}\n",
                             "targets[0].orientation_deg (line 8): -1.0 must be in (0, 180] (deg)"),
    "orientation past 180 deg": ("targets:\n  - {name: t, translational_m: 0.01, orientation_deg: 270}\n",
                                 "targets[0].orientation_deg (line 8): 270.0 must be in (0, 180] (deg)"),
    "not finite": ("targets:\n  - {name: t, translational_m: .inf, orientation_deg: 1.0}\n",
                   "targets[0].translational_m (line 8): .inf is not finite"),
    "missing limit": ("targets:\n  - {name: t, translational_m: 0.01}\n",
                      "targets[0].orientation_deg (line 8): 0.0 must be in (0, 180] (deg)"),
    "empty name": ("targets:\n  - {name: '', translational_m: 0.01, orientation_deg: 1.0}\n",
                   "targets[0].name (line 8): must be a non-empty name"),
    "shadows a preset": ("targets:\n  - {name: light_all, translational_m: 0.01, orientation_deg: 1.0}\n",
                         "targets[0].name (line 8): 'light_all' is a thesis preset (Table 4.3: 0.025 m, 5 deg)"),
    "declared twice": ("targets:\n  - {name: t, translational_m: 0.01, orientation_deg: 1.0}\n"
                       "  - {name: t, translational_m: 0.02, orientation_deg: 1.0}\n",
                       "targets[1].name (line 9): 't' is also targets[0]; give each target once"),
    "unknown name": ("targets:\n  - {name: my_1cm, translational_m: 0.01, orientation_deg: 1.0}\n"
                     "segment_targets:\n  - {target: my_1m, segments: [up]}\n",
                     "segment_targets[0].target (line 10): 'my_1m' is not a target (did you mean 'my_1cm'?)"),
    "unknown preset": ("segment_targets:\n  - {target: light_al, segments: [up]}\n",
                       "segment_targets[0].target (line 8): 'light_al' is not a target (did you mean 'light_all'?)"),
    "a segment judged twice": ("segment_targets:\n  - {target: light_all, segments: [up, side]}\n"
                               "  - {target: heavy_insertion, segments: [side]}\n",
                               "segment_targets[1].segments (line 9): 'side' is already judged by "
                               "segment_targets[0] ('light_all')"),
    "unknown field": ("targets:\n  - {name: t, translational_mm: 10, orientation_deg: 1.0}\n",
                      "targets[0].translational_mm (line 8): unknown field (did you mean 'translational_m'?)"),
}


@pytest.mark.parametrize("case", sorted(BROKEN_TARGETS))
def test_a_broken_target_is_named_with_its_field_and_line(case):
    extra, expected = BROKEN_TARGETS[case]
    errors = check(BASE + extra).errors
    assert any(expected in e for e in errors), errors


def test_every_target_problem_at_once():
    errors = check(BASE + (
        "targets:\n"
        "  - {name: light_all, translational_m: 0.01, orientation_deg: 1.0}\n"
        "  - {name: t, translational_m: -1, orientation_deg: 1.0}\n"
        "  - {name: u, translational_m: .nan, orientation_deg: 1.0}\n"
        "segment_targets:\n  - {target: tt, segments: [up, nowhere]}\n")).errors
    fields = [e.split(" (line")[0] for e in errors]
    assert fields == ["targets[2].translational_m", "targets[0].name", "targets[1].translational_m",
                      "segment_targets[0].segments"], errors
    # the unknown 'tt' is not reported while a rejected entry (targets[2]) may be the one it names
    assert not any("'tt'" in e for e in errors)


def test_a_declared_target_that_judges_nothing_is_a_warning():
    report = check(BASE + "targets:\n  - {name: spare, translational_m: 0.01, orientation_deg: 1.0}\n")
    assert report.errors == []
    assert report.warnings == ["targets[0] (line 8): 'spare' is declared but no segment_targets entry names it; "
                               "it judges nothing"]


def test_a_user_scenario_runs_and_its_metrics_judge_its_own_target(tmp_path):
    """The 1 cm target fails A-B (~1.9 cm) and passes the shift; 3 cm passes both (exit 1, then 0)."""
    path = tmp_path / "light-1cm.yaml"
    path.write_text(LIGHT_1CM)
    out = tmp_path / "tight"
    result = shipcrane("run", str(path), "--out", str(out), "--no-plots")
    assert result.returncode == 1, result.stderr  # ran, missed a target
    metrics = json.loads((out / "metrics.json").read_text())
    by_name = {s["name"]: s for s in metrics["segments"]}
    for name in ("A-B", "shift"):
        assert (by_name[name]["target"], by_name[name]["target_translational_m"],
                by_name[name]["target_orientation_deg"], by_name[name]["target_source"]) == (
            "my_1cm", 0.01, 1.0, "scenario")
    assert by_name["A-B"]["peak_translational_error_m"] > 0.01 and by_name["A-B"]["meets_target"] is False
    assert by_name["shift"]["peak_translational_error_m"] < 0.01 and by_name["shift"]["meets_target"] is True
    assert metrics["meets_targets"] is False

    out = tmp_path / "loose"
    result = shipcrane("run", str(path), "--out", str(out), "--no-plots",
                       "--set", "targets[0].translational_m=0.03")
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert [(s["target"], s["target_translational_m"], s["meets_target"]) for s in metrics["segments"]] == [
        ("my_1cm", 0.03, True), ("my_1cm", 0.03, True)]
    assert metrics["meets_targets"] is True


def test_the_cli_refuses_an_unknown_target_with_exit_2(tmp_path, capsys):
    from shipcrane_drake.cli.main import main

    path = tmp_path / "typo.yaml"
    path.write_text(LIGHT_1CM.replace("{target: my_1cm", "{target: my_1c"))
    assert main(["validate", str(path)]) == 2
    stderr = capsys.readouterr().err
    assert "Traceback" not in stderr
    assert "segment_targets[0].target (line 13): 'my_1c' is not a target (did you mean 'my_1cm'?)" in stderr
