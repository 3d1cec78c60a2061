"""Issue 14: the unknowns' bounds (one file), the specs that name them, and ``shipcrane calibrate``.

The surrogate and the optimizer are tested on synthetic losses with a known
minimum (no simulation); one tiny calibration runs the whole command on
shortened runs.
"""

import copy
import json
import math

import numpy as np
import pytest

from shipcrane_drake.analysis.feasibility import friction_feasibility
from shipcrane_drake.cli.main import main
from shipcrane_drake.config.plant_assumptions import PlantAssumptions
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.scenarios.thesis_fixed import thesis_source_of
from shipcrane_drake.sweeps import calibration as cal
from shipcrane_drake.sweeps.spec import SweepSpecError, load_sweep_spec, parse_sweep_spec
from shipcrane_drake.sweeps.surrogate import UnitBox, fit_surrogate, minimise
from shipcrane_drake.scenarios.readings import load_reading
from shipcrane_drake.scenarios.unknowns import load_unknowns, unknowns_by_name
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


def test_no_unknown_is_a_value_the_thesis_fixes_and_each_default_is_inside_its_bounds():
    unknowns = load_unknowns()
    assert {u.name for u in unknowns} >= {"gear_ratio_r", "lever_arm_m", "table_c2_sigma3_toward_printed",
                                          "table_c2_sigma4_toward_printed", "profile", "ramp_fraction",
                                          "transition_s", "repeatability_seed", "pose_a_q3_m"}
    for u in unknowns:
        assert thesis_source_of(u.path) == "", u.name
        assert u.contains(u.default), u.name
    # the repeatability moves' stated statistics are the thesis's (Sec. 4.3.4)
    for path in ("repeatability.mean_departure_m", "repeatability.peak_speed_m_s", "repeatability.settle_s"):
        assert "Sec. 4.3.4" in thesis_source_of(path)


def test_the_table_c2_box_holds_the_heavy_payload_at_pose_a_and_its_edges_are_where_the_check_says():
    u = unknowns_by_name()
    q = ARM.pose("A")

    def margin(s3, s4):  # joint 4 (the binding one): largest net torque / holding torque - 1
        fp = PlantAssumptions(table_c2_sigma3_toward_printed=s3, table_c2_sigma4_toward_printed=s4).friction_parameters(ARM)
        report = friction_feasibility(ARM, "heavy", q, parameters=fp)
        return report.net_max["reading"][0] / report.required[3] - 1.0

    s3, s4 = u["table_c2_sigma3_toward_printed"].high, u["table_c2_sigma4_toward_printed"].high
    assert margin(s3, s4) > 0.0  # the worst corner holds it still
    assert margin(0.72, 0.0) > 0 > margin(0.73, 0.0)  # docs: s3 alone up to 0.724
    assert margin(0.0, 0.525) > 0 > margin(0.0, 0.535)  # docs: s4 alone up to 0.530


def test_the_table_c2_box_is_where_the_committed_grid_does_the_heavy_task_and_its_edge_is_where_it_stops():
    import pandas as pd

    from shipcrane_drake.report.committed_sweeps import committed_sweep_dir

    table = pd.read_csv(committed_sweep_dir("table-c2-task-feasibility") / "results.csv")
    u = unknowns_by_name()
    s3, s4 = u["table_c2_sigma3_toward_printed"].high, u["table_c2_sigma4_toward_printed"].high
    s3_col, s4_col = table["p:table_c2_sigma3_toward_printed"], table["p:table_c2_sigma4_toward_printed"]
    inside = table[(s3_col <= s3 + 1e-12) & (s4_col <= s4 + 1e-12)]
    assert len(inside) >= 12 and set(inside["status"]) <= {"ok", "targets_missed"}  # every run finished
    # one grid step beyond either bound, joint 4 passes its motor limit
    for a, b in ((s3 + 0.1, s4), (s3, s4 + 0.04)):
        beyond = table[((s3_col - a).abs() < 1e-9) & ((s4_col - b).abs() < 1e-9)]
        assert len(beyond) and (beyond["status"] == "stopped").any(), (a, b)
        assert beyond.loc[beyond["status"] == "stopped", "error"].str.contains("joint 4 actuator command").all()


def test_a_spec_naming_unknowns_gets_their_bounds_on_the_runs_they_move():
    spec, _, _ = load_sweep_spec("unknowns-sensitivity")
    by_name = {p.name: p for p in spec.parameters}
    assert set(by_name) == set(unknowns_by_name())
    assert by_name["transition_s"].runs == ["resolution", "resolution-uncompensated"]
    assert by_name["repeatability_seed"].runs == ["repeatability", "repeatability-uncompensated"]
    assert by_name["gear_ratio_r"].low == unknowns_by_name()["gear_ratio_r"].low
    assert spec.design.samples >= 200
    quick, _, _ = load_sweep_spec("unknowns-sensitivity-quick")
    repeat, _, _ = load_sweep_spec("unknowns-sensitivity-repeatability")
    # between them, every row of issue 14's table and every unknown
    assert {r.scenario for r in quick.runs + repeat.runs} >= {"heavy-payload", "light-payload", "repeatability",
                                                               "friction-extraction", "resolution"}
    assert {p.name for p in quick.parameters} | {p.name for p in repeat.parameters} == set(unknowns_by_name())
    assert "transition_s" not in {p.name for p in repeat.parameters}
    with pytest.raises(SweepSpecError, match="moves none of the runs"):
        parse_sweep_spec("runs: [{scenario: light-payload}]\nunknowns: [transition_s]\n"
                         "design: {kind: latin_hypercube, samples: 2}\nmetrics: [peak_translational_error_m]\n")


def test_the_plan_sets_a_scoped_unknown_only_on_its_runs():
    from shipcrane_drake.sweeps.plan import plan_sweep  # deferred: only this test plans

    spec = parse_sweep_spec(
        "runs: [{label: res, scenario: resolution, variant: compensated}, {label: light, scenario: light-payload}]\n"
        "unknowns: [transition_s, ramp_fraction]\ndesign: {kind: latin_hypercube, samples: 2, seed: 1}\n"
        "metrics: [peak_translational_error_m]\n")
    plan = plan_sweep(spec, "t", b"t", cal.DATA_DIR)
    for point in plan.points:
        paths = [o.split("=")[0] for o in point["overrides"]]
        assert ("square_wave.transition_s" in paths) == (point["run"] == "res")
        assert "plant_assumptions.ramp_fraction" in paths


def _box():
    u = unknowns_by_name()
    return UnitBox([u["ramp_fraction"], u["gear_ratio_r"], u["profile"]])


def test_the_unit_box_round_trips_log_linear_and_choice_unknowns():
    box = _box()
    values = {"ramp_fraction": 0.3, "gear_ratio_r": 5.0, "profile": "cosine"}
    x = box.encode(values)
    assert x == pytest.approx([0.5, 0.5, 1.0])  # 5 is the geometric middle of [2.5, 10]
    back = box.decode(x)
    assert back["profile"] == "cosine" and back["ramp_fraction"] == pytest.approx(0.3)
    assert back["gear_ratio_r"] == pytest.approx(5.0)


def test_the_optimizer_finds_a_known_minimum_of_a_synthetic_loss_and_its_choice():
    box = _box()
    target = np.array([0.3, 0.7])

    def loss(x):
        return float(np.sum((x[:2] - target) ** 2) + (0.0 if x[2] == 1.0 else 0.5))

    x, value = minimise(loss, box, seed=1)
    assert x[:2] == pytest.approx(target, abs=1e-4) and x[2] == 1.0 and value < 1e-7


def test_the_surrogate_interpolates_its_points_and_its_minimum_is_near_the_true_one():
    rng = np.random.default_rng(0)
    X = rng.random((40, 2))

    def f(X):
        return (X[:, 0] - 0.35) ** 2 + 2 * (X[:, 1] - 0.6) ** 2

    s = fit_surrogate(X, f(X))
    assert s.predict(X)[:, 0] == pytest.approx(f(X), abs=1e-4)
    u = unknowns_by_name()
    box = UnitBox([u["ramp_fraction"], u["pose_a_q3_m"]])
    x, _ = minimise(lambda x: float(s.predict(x)[0, 0]), box, seed=2)
    assert x == pytest.approx([0.35, 0.6], abs=0.03)


def _synthetic_samples(box, n=60, seed=4):
    """Fit quantities as known functions of the unknowns: the thesis's at ramp 0.4, r = 7."""
    rng = np.random.default_rng(seed)
    thesis = thesis_results()
    samples = []
    for x in rng.random((n, len(box.unknowns))):
        v = box.decode(x)
        shift = (v["ramp_fraction"] - 0.4) ** 2 + (math.log(v["gear_ratio_r"] / 7.0)) ** 2
        y = {n: cal.QUANTITIES[n].thesis(thesis) * (1 + shift + (0.0 if v["profile"] == "cosine" else 0.3))
             for n in cal.DEFAULT_FIT}
        samples.append((v, y))
    return samples


def test_propose_reads_only_the_fit_set_and_its_reading_holds_only_the_unknowns_within_bounds():
    box = _box()
    samples = _synthetic_samples(box)
    values, predicted = cal.propose(box, samples, cal.DEFAULT_FIT, seed=3)
    assert values["profile"] == "cosine"
    assert values["ramp_fraction"] == pytest.approx(0.4, abs=0.05)
    assert values["gear_ratio_r"] == pytest.approx(7.0, rel=0.15)
    # a changed held-out thesis number changes nothing
    changed = copy.deepcopy(thesis_results())
    changed.results["repeatability"].mean_final_error_m *= 3
    changed.results["friction-extraction"].mean_percent_error = 50.0
    assert cal.propose(box, samples, cal.DEFAULT_FIT, seed=3, thesis=changed) == (values, predicted)
    # ... a changed fit number does
    changed.results["light-payload"].mean_translational_m *= 2
    assert cal.propose(box, samples, cal.DEFAULT_FIT, seed=3, thesis=changed) != (values, predicted)
    snippet = cal.plant_assumptions_snippet(values, box.unknowns)
    by_field = {u.path.split(".", 1)[1]: u for u in box.unknowns}
    assert set(snippet) <= set(by_field)
    assert all(by_field[k].contains(v) for k, v in snippet.items())


def test_propose_keeps_away_from_the_part_of_the_box_where_the_fit_runs_stop():
    # the loss's minimum (ramp 0.4) lies in a band where every run was stopped: no fit quantity there
    box = _box()

    def stops(v):
        return 0.35 < v["ramp_fraction"] < 0.45

    samples = [(v, {n: None for n in y} if stops(v) else y) for v, y in _synthetic_samples(box, n=80)]
    assert sum(1 for v, _ in samples if stops(v)) > 5
    finished = [(v, y) for v, y in samples if not stops(v)]
    blind, _ = cal.propose(box, finished, cal.DEFAULT_FIT, seed=3)
    assert stops(blind)  # the quantities' models alone interpolate across the band, into it
    values, _ = cal.propose(box, samples, cal.DEFAULT_FIT, seed=3)
    assert not stops(values) and values["profile"] == "cosine"
    assert values["gear_ratio_r"] == pytest.approx(7.0, rel=0.15)  # the rest of the minimum is kept


def test_residuals_of_numbers_and_findings():
    assert cal.residual("number", 0.011, 0.01) == pytest.approx(0.1)
    assert cal.residual("below", 0.9, 1.0) == 0.0 and cal.residual("below", 2.0, 1.0) == pytest.approx(1.0)
    assert cal.residual("at_least", 12.0, 10.0) == 0.0 and cal.reproduced("at_least", 10.0, 10.0)
    assert not cal.reproduced("number", 0.028, 0.0228) and cal.reproduced("number", 0.025, 0.0228)
    assert cal.fit_loss({"heavy_peak": 0.0228 * 1.5}, ["heavy_peak"]) == pytest.approx(0.25)


def test_the_bundled_calibration_fits_tables_4_2_and_4_4_and_holds_the_rest_out():
    spec, _, _ = cal.load_calibration_spec("thesis-fit")
    assert spec.fit == cal.DEFAULT_FIT
    assert set(spec.held_out_names()) == set(cal.QUANTITIES) - set(cal.DEFAULT_FIT)
    assert spec.fit_runs() == ["heavy", "light"]
    fitted = {u.name for u in spec.fitted_unknowns()}
    assert fitted == {n for n, u in unknowns_by_name().items() if "heavy-payload" in u.studies}
    assert "transition_s" not in fitted and "repeatability_seed" not in fitted  # the fit runs cannot see them


def test_a_bad_calibration_spec_names_its_field(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("fit: [heavy_peak, nope]\nheld_out: [heavy_peak]\n")
    assert main(["calibrate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    path.write_text("unknowns: [transition_s]\n")
    assert main(["calibrate", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "'transition_s' moves none of the fit set's runs" in capsys.readouterr().err
    assert "calibration spec bad.yaml" in err and "fit[1] (line 1): 'nope' is not a thesis quantity" in err
    assert "held_out (line 2): ['heavy_peak'] are in the fit set too" in err


def test_a_tiny_calibration_runs_every_stage_through_the_engine(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text("name: tiny\nunknowns: [ramp_fraction]\nfit: [light_peak, light_mean]\n"
                    "held_out: [heavy_orientation]\ndesign: {kind: latin_hypercube, samples: 3, seed: 3}\n"
                    "refine: 1\nset: ['duration_s=1.0']\n")
    out = tmp_path / "out"
    assert main(["calibrate", str(spec), "--out", str(out), "--workers", "1"]) == 0
    result = json.loads((out / "calibration.json").read_text())
    assert [r["name"] for r in result["fit"]] == ["light_peak", "light_mean"]
    assert [r["name"] for r in result["held_out"]] == ["heavy_orientation"]
    assert result["provenance"]["points_evaluated"] == 4 and result["provenance"]["fit_set"] == ["light_peak", "light_mean"]
    # 3 design + 1 refinement runs (light), the default (light, heavy) and the calibrated held-out run (heavy)
    assert result["provenance"]["runs"] == result["provenance"]["runs_this_session"] == 7
    assert set(result["plant_assumptions"]) == {"ramp_fraction"} and 0.1 <= result["plant_assumptions"]["ramp_fraction"] <= 0.5
    assert result["loss"]["calibrated"] <= min(p["loss"] for p in result["proposals"]) + 1e-12
    for stage in ("design", "refine-1", "default", "calibrated"):
        assert (out / stage / "results.csv").is_file()
    reading = load_reading(str(out / "reading.yaml"))
    assert reading.plant_assumptions == result["plant_assumptions"]
    assert reading.provenance["fit_set"] == ["light_peak", "light_mean"] and reading.provenance["runs"] == result["provenance"]["runs"]
    assert main(["validate", "light-payload", "--reading", str(out / "reading.yaml")]) == 0
    assert "stays the default" in (out / "calibration.md").read_text()
    # a used folder is refused; --resume finds every stage done and runs nothing again
    assert main(["calibrate", str(spec), "--out", str(out), "--workers", "1"]) == 2
    assert main(["calibrate", str(spec), "--out", str(out), "--workers", "1", "--resume"]) == 0
    again = json.loads((out / "calibration.json").read_text())
    assert again["provenance"]["runs_this_session"] == 0 and again["provenance"]["runs"] == 7
    assert again["unknowns"] == result["unknowns"]
