"""Reading overlays (issue 14): another plausible reading, selected by name, never the default."""

import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.scenarios.readings import bundled_readings, load_reading, overlay_problems, reading_yaml
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.scenarios.unknowns import load_unknowns

PREFIX = "plant_assumptions."


def _overlay(tmp_path, text: str, name: str = "mine.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_bundled_reading_holds_only_the_unknowns_within_their_bounds():
    readings = bundled_readings()
    assert "calibrated" in readings  # the committed thesis-fit result (issue 14)
    unknowns = {u.path[len(PREFIX):]: u for u in load_unknowns() if u.path.startswith(PREFIX)}
    for name in readings:
        overlay = load_reading(name)
        assert overlay.plant_assumptions, name
        for key, value in overlay.plant_assumptions.items():
            assert key in unknowns, f"{name}: {key} is not an unknown"
            assert unknowns[key].contains(value), f"{name}: {key} = {value!r} outside its bounds"
        for key in ("spec", "seed", "fit_set", "objective", "runs"):
            assert key in overlay.provenance, f"{name}: provenance lacks {key}"


def test_an_overlay_outside_the_unknowns_or_their_bounds_is_refused_with_the_field():
    # bristle_stiffness_number is a plant assumption but a numerical choice, not an unknown
    assert "plant_assumptions.bristle_stiffness_number: not an unknown" in \
        " ".join(overlay_problems({"plant_assumptions": {"bristle_stiffness_number": 0.2}}, "r.yaml"))
    problems = overlay_problems({"plant_assumptions": {"gear_ratio_r": 40.0, "profile": "step"}}, "r.yaml")
    assert any("gear_ratio_r: 40.0 is outside its bounds [2.5, 10]" in p for p in problems)
    assert any("profile: 'step' is outside its bounds ['trapezoid', 'cosine']" in p for p in problems)
    assert "'gains' is not a section" in " ".join(overlay_problems({"gains": {}, "plant_assumptions": {"ramp_fraction": 0.3}}, "r"))
    assert overlay_problems({"plant_assumptions": {}}, "r") == ["r: plant_assumptions: needs at least one unknown's value"]
    with pytest.raises(ValueError, match="outside its bounds"):
        reading_yaml({}, {"ramp_fraction": 0.9})


def test_a_reading_changes_only_its_fields_and_the_default_stays_the_documented_reading(tmp_path):
    path = _overlay(tmp_path, "provenance: {spec: test}\nplant_assumptions: {ramp_fraction: 0.4, gear_ratio_r: 7.5}\n")
    default = load_scenario("light-payload")
    assert default.reading == "" and default.assumptions().given() == {}
    read = load_scenario("light-payload", [f"reading={path}"])
    assert read.assumptions().given() == {"ramp_fraction": 0.4, "gear_ratio_r": 7.5}
    config = read.diagram_config(read.variants[0])
    assert config.plant_assumptions.gear_ratio_r == 7.5
    # the generated commands take the reading's profile too (repeatability's random moves)
    moves = load_scenario("repeatability", [f"reading={path}"]).expanded_commands()
    assert moves[-1].ramp_fraction == 0.4


def test_a_field_set_by_both_the_scenario_and_the_reading_is_refused(tmp_path, capsys):
    path = _overlay(tmp_path, "plant_assumptions: {ramp_fraction: 0.4}\n")
    code = main(["validate", "light-payload", "--reading", str(path), "--set", "plant_assumptions.ramp_fraction=0.2"])
    assert code == 2
    assert ("plant_assumptions.ramp_fraction (--set plant_assumptions.ramp_fraction): set to 0.2 by the scenario "
            "and to 0.4 by the reading 'mine'") in capsys.readouterr().err
    # the same value twice is not a clash
    assert main(["validate", "light-payload", "--reading", str(path), "--set", "plant_assumptions.ramp_fraction=0.4"]) == 0


def test_an_unknown_reading_names_the_bundled_ones(capsys):
    assert main(["validate", "light-payload", "--reading", "nope"]) == 2
    err = capsys.readouterr().err
    assert "reading" in err and "'nope' is neither a bundled reading (calibrated" in err


def test_a_run_with_a_reading_records_it_and_its_values(tmp_path):
    import json

    path = _overlay(tmp_path, "provenance: {spec: test}\nplant_assumptions: {ramp_fraction: 0.4}\n")
    out = tmp_path / "run"
    code = main(["run", "light-payload", "--reading", str(path), "--duration", "0.3", "--no-plots", "--out", str(out)])
    assert code == 1  # 0.3 s of the task: not complete, so its targets are missed (exit 1), not stopped (3)
    metrics = json.loads((out / "metrics.json").read_text())
    assert (metrics["complete"], metrics["stop"], metrics["meets_targets"]) == (False, None, False)
    assert metrics["reading"] == str(path) and metrics["plant_assumptions"] == {"ramp_fraction": 0.4}
