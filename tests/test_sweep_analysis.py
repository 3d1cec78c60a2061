"""``shipcrane sweep analyse``: the statistics of a sweep folder, on synthetic folders (no simulation).

Each folder is written as the sweep engine writes one (sweep.json, results.parquet
and results.csv with the contract's columns), from a known function of the
parameters, so every statistic has a known answer.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.sweeps.statistics import (
    analyse_sweep,
    metric_unit,
    sobol_second_order,
    standardized_regression,
    target_probability,
    wilson_interval,
)


def _parameter(name, distribution="uniform", low=0.0, high=1.0, values=None, unit="-"):
    return {"name": name, "paths": [f"plant_assumptions.{name}"], "distribution": distribution,
            "low": low, "high": high, "mean": None, "std": None, "values": values,
            "departs_from_thesis": False, "unit": unit}


def write_sweep(directory, parameters, rows, metrics, kind="monte_carlo", runs=("light-deck",), targets=(),
                salib_problem=None, design=None, statuses=None, csv_only=False):
    """A sweep folder: ``rows`` one dict of parameter values per design row (sample order);
    ``metrics(values, run) -> {metric: value}``; ``statuses(point) -> status`` (default "ok")."""
    directory.mkdir(parents=True, exist_ok=True)
    points, table = [], []
    for r, run in enumerate(runs):
        for sample, values in enumerate(rows):
            point = r * len(rows) + sample
            points.append({"point": point, "sample": sample, "run": run, "values": values})
            status = statuses(point) if statuses else "ok"
            row = {"point": point, "sample": sample, "run": run, "scenario": "light-payload", "variant": "compensated"}
            row.update({f"p:{k}": v for k, v in values.items()})
            measured = metrics(values, run) if status != "failed" else {}
            row.update({f"m:{m}": float(measured.get(m, math.nan)) for m in measured_names(metrics, rows, runs)})
            row.update({"status": status, "error": "RuntimeError: boom" if status == "failed" else "",
                        "wall_time_s": 30.0, "worker": f"w{point % 2}", "attempts": 1, "departs_from_thesis": False})
            table.append(row)
    manifest = {
        "format": 1, "spec_name": "synthetic", "spec_sha256": "0" * 64, "spec": {},
        "design": {"kind": kind, "seed": 7, "samples": len(rows), **(design or {})},
        "parameters": parameters, "salib_problem": salib_problem,
        "runs": [{"label": run, "scenario": "light-payload", "variant": "compensated"} for run in runs],
        "metrics": measured_names(metrics, rows, runs), "targets": list(targets), "points": points,
    }
    (directory / "sweep.json").write_text(json.dumps(manifest))
    frame = pd.DataFrame(table)
    frame.to_csv(directory / "results.csv", index=False)
    if not csv_only:
        frame.to_parquet(directory / "results.parquet", index=False)
    return directory


def measured_names(metrics, rows, runs):
    return list(metrics(rows[0], runs[0]))


# --------------------------------------------------------------------------
def test_wilson_interval_known_values():
    assert wilson_interval(8, 10) == pytest.approx((0.4902, 0.9433), abs=5e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=5e-4)
    low, high = wilson_interval(0, 20)
    assert low == 0.0 and high == pytest.approx(0.1611, abs=5e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_metric_units_from_names():
    assert metric_unit("peak_translational_error_m") == "m"
    assert metric_unit("segments[A-B].peak_orientation_error_deg") == "deg"
    assert metric_unit("meets_targets") == ""


def test_src_recovers_a_linear_model_and_ranks_it():
    rng = np.random.default_rng(3)
    n = 3000
    x = {"a": rng.uniform(-1, 1, n), "b": rng.uniform(0, 10, n), "c": rng.uniform(-2, 2, n),
         "k": 10 ** rng.uniform(0, 2, n), "mode": rng.choice(["low", "mid", "high"], n)}
    effect = {"low": 0.0, "mid": 1.5, "high": -1.0}
    y = (3 * x["a"] - 0.2 * x["b"] + 0.1 * x["c"] + 0.8 * np.log10(x["k"])
         + np.array([effect[m] for m in x["mode"]]) + rng.normal(0, 0.3, n))
    parameters = [_parameter("a", low=-1), _parameter("b", high=10), _parameter("c", low=-2, high=2),
                  _parameter("k", "log_uniform", 1, 100), _parameter("mode", "choice", values=["low", "mid", "high"])]
    regression = standardized_regression("y", parameters, pd.DataFrame(x), y)
    std_y = np.std(y, ddof=1)
    expected = {"a": 3 * np.std(x["a"], ddof=1) / std_y, "b": -0.2 * np.std(x["b"], ddof=1) / std_y,
                "c": 0.1 * np.std(x["c"], ddof=1) / std_y, "k": 0.8 * np.std(np.log10(x["k"]), ddof=1) / std_y}
    for name, value in expected.items():
        assert regression.coefficients[name] == pytest.approx(value, abs=0.02)
    assert regression.coefficients["mode=mid"] > 0.3 and regression.coefficients["mode=high"] < -0.2
    assert "mode=low" not in regression.coefficients  # the reference level
    noise_share = 0.3 ** 2 / std_y ** 2
    assert regression.r2 == pytest.approx(1 - noise_share, abs=0.01) and regression.explains
    ranking = sorted(regression.importance().items(), key=lambda item: -item[1])
    # |SRC|: a 1.73 sd(a)/sd(y), mode=mid 1.5 x 0.47, b 0.2 x 2.89, k 0.8 x 0.58, c 0.1 x 1.15 (all / sd(y))
    assert [name for name, _ in ranking] == ["a", "mode", "b", "k", "c"]


def test_src_says_a_nonlinear_metric_is_not_explained():
    rng = np.random.default_rng(4)
    x = rng.uniform(-1, 1, 500)
    regression = standardized_regression("y", [_parameter("x", low=-1)], pd.DataFrame({"x": x}), x ** 2)
    assert regression.r2 < 0.1 and not regression.explains


def _ishigami(values, _run):
    x1, x2, x3 = values["x1"], values["x2"], values["x3"]
    return {"y_m": math.sin(x1) + 7 * math.sin(x2) ** 2 + 0.1 * x3 ** 4 * math.sin(x1)}


def _ishigami_folder(tmp_path, statuses=None):
    from SALib.sample import sobol as sobol_sample

    names = ["x1", "x2", "x3"]
    problem = {"num_vars": 3, "names": names, "bounds": [[-math.pi, math.pi]] * 3}
    X = sobol_sample.sample(problem, 1024, calc_second_order=True, seed=7)
    rows = [dict(zip(names, map(float, x))) for x in X]
    parameters = [_parameter(n, low=-math.pi, high=math.pi) for n in names]
    return write_sweep(tmp_path / "ishigami", parameters, rows, _ishigami, kind="sobol", salib_problem=problem,
                       statuses=statuses)


def test_sobol_on_ishigami_gives_the_known_indices(tmp_path):
    analysis = analyse_sweep(_ishigami_folder(tmp_path))
    indices = analysis.indices["light-deck"]["y_m"]
    assert indices.error is None
    # SALib's own test of the Ishigami function: S1 = (0.31, 0.44, 0.00) within atol 5e-2, rtol 1e-1
    np.testing.assert_allclose(indices.values["S1"], [0.31, 0.44, 0.00], atol=5e-2, rtol=1e-1)
    np.testing.assert_allclose(indices.values["ST"], [0.56, 0.44, 0.24], atol=5e-2, rtol=1e-1)
    assert all(c > 0 for c in indices.values["S1_conf"])
    assert list(analysis.sensitivity("light-deck", "y_m")[1])[0] == "x1"  # largest ST


def test_sobol_with_failed_points_says_it_cannot_compute(tmp_path):
    folder = _ishigami_folder(tmp_path, statuses=lambda point: "failed" if point in (5, 900) else "ok")
    analysis = analyse_sweep(folder)
    indices = analysis.indices["light-deck"]["y_m"]
    assert indices.values == {}
    assert "cannot be computed" in indices.error and "2 failed" in indices.error
    assert analysis.status_counts["light-deck"]["failed"] == 2
    assert not analysis.regressions["light-deck"]["y_m"].error  # the SRCs still use the points that ran
    assert analysis.sensitivity("light-deck", "y_m")[0] == "|SRC|"


def test_sobol_second_order_from_the_row_count():
    assert sobol_second_order({}, 1024 * 8, 3) is True
    assert sobol_second_order({}, 1024 * 5, 3) is False
    assert sobol_second_order({"calc_second_order": False}, 1024 * 8, 3) is False


def test_morris_ranks_the_dominant_parameter_first(tmp_path):
    from SALib.sample import morris as morris_sample

    names = ["gain", "lead", "drift"]
    problem = {"num_vars": 3, "names": names, "bounds": [[0.0, 1.0], [0.0, 1.0], [-1.0, 1.0]]}  # drift: log10
    X = morris_sample.sample(problem, 12, num_levels=4, seed=7)
    rows = [{"gain": float(x[0]), "lead": float(x[1]), "drift": float(10 ** x[2])} for x in X]
    parameters = [_parameter("gain"), _parameter("lead"), _parameter("drift", "log_uniform", 0.1, 10.0)]

    def metric(values, _run):
        return {"peak_error_m": 10 * values["gain"] + 0.5 * values["lead"] + 2 * math.log10(values["drift"])}

    folder = write_sweep(tmp_path / "morris", parameters, rows, metric, kind="morris", salib_problem=problem,
                         design={"levels": 4, "trajectories": 12})
    analysis = analyse_sweep(folder)
    indices = analysis.indices["light-deck"]["peak_error_m"]
    assert indices.error is None
    assert list(analysis.sensitivity("light-deck", "peak_error_m")[1]) == ["gain", "drift", "lead"]
    # a linear model: each elementary effect is its slope times the parameter's range in SALib's
    # sample space (SALib normalizes the steps to the unit cube): drift 2 per decade x 2 decades
    np.testing.assert_allclose(indices.values["mu_star"], [10.0, 0.5, 4.0], rtol=1e-9)
    np.testing.assert_allclose(indices.values["sigma"], [0.0, 0.0, 0.0], atol=1e-9)
    for name in ("results.parquet", "results.csv"):  # an interrupted sweep: a design point never finished
        path = folder / name
        table = pd.read_parquet(path) if name.endswith("parquet") else pd.read_csv(path)
        table = table[table["point"] != 7]
        table.to_parquet(path, index=False) if name.endswith("parquet") else table.to_csv(path, index=False)
    analysis = analyse_sweep(folder)
    assert "1 missing" in analysis.indices["light-deck"]["peak_error_m"].error
    assert analysis.status_counts["light-deck"]["missing"] == 1


def test_p_holds_counts_stopped_as_misses_and_excludes_failed():
    values = [1, 1, 1, 1, 1, 1, 0, 1, 1, np.nan, np.nan]
    statuses = ["ok"] * 6 + ["targets_missed", "stopped", "stopped", "failed", "ok"]
    result = target_probability("meets_targets", values, statuses)
    assert (result.holds, result.n, result.stopped, result.failed, result.not_judged) == (6, 9, 2, 1, 1)
    assert result.probability == pytest.approx(6 / 9)
    assert (result.low, result.high) == pytest.approx(wilson_interval(6, 9))


def _monte_carlo_folder(directory, csv_only=False):
    rng = np.random.default_rng(11)
    rows = [{"mass_error": float(rng.uniform(-0.1, 0.1)), "wind": float(rng.uniform(0, 20)),
             "reading": str(rng.choice(["ours", "printed"]))} for _ in range(40)]
    parameters = [_parameter("mass_error", low=-0.1, high=0.1), _parameter("wind", high=20, unit="m/s"),
                  _parameter("reading", "choice", values=["ours", "printed"])]

    def metric(values, run):
        peak = 0.02 + 0.1 * abs(values["mass_error"]) + 0.0005 * values["wind"] + (0.003 if run == "heavy" else 0)
        return {"peak_translational_error_m": peak, "meets_targets": float(peak < 0.025),
                "segments[A-B].peak_orientation_error_deg": 2 * peak}

    statuses = {3: "stopped", 17: "failed", 50: "targets_missed"}
    return write_sweep(directory, parameters, rows, metric, runs=("light-deck", "heavy"),
                       targets=("meets_targets",), statuses=lambda p: statuses.get(p, "ok"), csv_only=csv_only)


def test_analyse_monte_carlo_folder_per_run_label(tmp_path):
    analysis = analyse_sweep(_monte_carlo_folder(tmp_path / "mc"))
    assert analysis.run_labels == ["light-deck", "heavy"]
    assert analysis.indices == {}
    assert analysis.status_counts["light-deck"] == {"ok": 38, "targets_missed": 0, "stopped": 1, "failed": 1,
                                                    "missing": 0}
    table = analysis.results
    for run in analysis.run_labels:
        rows = table[(table["run"] == run) & (table["status"] != "failed")]
        holds = int(((rows["m:meets_targets"] > 0.5) & (rows["status"] != "stopped")).sum())
        probability = analysis.target_probabilities[run]["meets_targets"]
        assert (probability.holds, probability.n) == (holds, len(rows))
        summary = analysis.distributions[run]["peak_translational_error_m"]
        values = rows["m:peak_translational_error_m"]
        assert summary.n == len(rows) and summary.p95 == pytest.approx(np.percentile(values, 95))
        assert summary.max == pytest.approx(values.max())
    heavy = analysis.distributions["heavy"]["peak_translational_error_m"].mean
    light = analysis.distributions["light-deck"]["peak_translational_error_m"].mean
    assert heavy - light == pytest.approx(0.003, abs=0.002)
    assert analysis.throughput.runs_per_worker_hour == pytest.approx(120.0)
    assert analysis.throughput.sessions == [] and math.isnan(analysis.throughput.runs_per_hour)
    assert set(analysis.failed["status"]) == {"failed", "stopped"}
    csv = analyse_sweep(_monte_carlo_folder(tmp_path / "csv", csv_only=True))
    assert csv.results_file == "results.csv"
    assert csv.target_probabilities["heavy"]["meets_targets"] == analysis.target_probabilities["heavy"]["meets_targets"]


def test_cli_writes_the_document_and_figures(tmp_path, capsys):
    folder = _monte_carlo_folder(tmp_path / "mc")
    assert main(["sweep", "analyse", str(folder)]) == 0
    text = (folder / "sweep.md").read_text()
    for needle in ("## What was swept", "P(target holds)", "95 % interval", "`wind`", "Failed and stopped points",
                   "RuntimeError: boom", "runs per hour", "figures/hist_peak_translational_error_m.png"):
        assert needle in text
    pngs = sorted(p.name for p in (folder / "figures").glob("*.png"))
    assert len(pngs) == 3 * 3  # three metrics, three figures each
    for name in pngs:
        assert f"figures/{name}" in text
        assert (folder / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_sweeps_own_rate_comes_from_its_sessions_not_its_worker_names(tmp_path):
    folder = _monte_carlo_folder(tmp_path / "mc")
    sessions = [{"elapsed_s": 1800.0, "worker_threads": 2, "points_ran": 50, "interrupted": True},
                {"elapsed_s": 900.0, "worker_threads": 2, "points_ran": 30, "interrupted": False}]
    (folder / "sessions.json").write_text(json.dumps(sessions))
    rate = analyse_sweep(folder).throughput
    assert rate.runs_per_hour == pytest.approx(3600.0 * 80 / 2700.0)
    assert main(["sweep", "analyse", str(folder)]) == 0
    text = (folder / "sweep.md").read_text()
    assert "**107 runs per hour**" in text and "50 points in 1800 s on 2 worker thread(s) (interrupted)" in text


def test_cli_report_of_a_sobol_folder_with_failures(tmp_path):
    folder = _ishigami_folder(tmp_path, statuses=lambda point: "failed" if point == 5 else "ok")
    assert main(["sweep", "analyse", str(folder)]) == 0
    assert "Sobol' indices cannot be computed: 1 failed" in (folder / "sweep.md").read_text()


def test_cli_refuses_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    assert main(["sweep", "analyse", str(tmp_path)]) == 2
    assert "not a sweep folder" in capsys.readouterr().err
    folder = _monte_carlo_folder(tmp_path / "empty")
    (folder / "results.parquet").unlink()
    (folder / "results.csv").unlink()
    assert main(["sweep", "analyse", str(folder)]) == 2
    assert "no results yet" in capsys.readouterr().err
    assert main(["sweep", "analyse", str(tmp_path / "nowhere")]) == 2


def test_a_stopped_point_is_no_miss_of_a_target_its_run_is_not_judged_by():
    """A heavy task's stopped run does not count against the light task's target (all NaN on heavy runs)."""
    nan = float("nan")
    result = target_probability("targets_judged[light_all].meets_target", [nan, nan, nan],
                                ["ok", "stopped", "targets_missed"])
    assert (result.holds, result.n, result.stopped) == (0, 0, 0)
    applies = target_probability("targets_judged[heavy_a_to_e].meets_target", [1.0, nan, 0.0],
                                 ["ok", "stopped", "targets_missed"])
    assert (applies.holds, applies.n, applies.stopped) == (1, 3, 1)


def test_a_choice_parameter_is_plotted_at_its_level_whatever_the_number_format():
    """The spec lists seeds as 1.0, 2.0; the table reads 1, 2: both are the same level (the sea-state
    sweeps' scatter figures were empty before)."""
    from types import SimpleNamespace

    from shipcrane_drake.viz.plots.sweep import _parameter_axis

    analysis = SimpleNamespace(parameters=[{"name": "seed", "distribution": "choice", "values": [1.0, 2.0, 3.0]},
                                           {"name": "profile", "distribution": "choice",
                                            "values": ["trapezoid", "cosine"]}])
    x, levels, log = _parameter_axis(analysis, "seed", [3, 1, 2, 7])
    np.testing.assert_array_equal(x[:3], [2.0, 0.0, 1.0])
    assert math.isnan(x[3]) and levels == ["1.0", "2.0", "3.0"] and not log
    x, levels, _ = _parameter_axis(analysis, "profile", ["cosine", "trapezoid"])
    np.testing.assert_array_equal(x, [1.0, 0.0])


def test_an_integer_choice_stays_in_the_regression_when_its_levels_are_listed_as_floats():
    """The manifest lists the seeds as 4304.0, 17.0, 99.0 (a JSON round trip); the points' table reads
    4304, 17, 99. The seed must still be a regressor: before, no dummy matched a point and the seed was
    dropped as "one value only", so a metric decided by the draw was reported as unexplained."""
    seed = _parameter("seed", distribution="choice", values=[4304.0, 17.0, 99.0])
    rng = np.random.default_rng(3)
    seeds = np.tile([4304, 17, 99], 10)
    values = pd.DataFrame({"seed": seeds})
    y = np.where(seeds == 17, 1.0, 0.0) + np.where(seeds == 99, 2.0, 0.0) + 0.01 * rng.standard_normal(seeds.size)
    regression = standardized_regression("final_mm", [seed], values, y)
    assert set(regression.coefficients) == {"seed=17", "seed=99"}
    assert not regression.skipped
    assert regression.r2 > 0.99


def test_a_figure_that_would_show_nothing_is_not_drawn():
    """No run label with indices or a regression: no sensitivity figure (sweep.md says why per label)."""
    from types import SimpleNamespace

    from shipcrane_drake.viz.plots.sweep import figure_sensitivity

    failed = SimpleNamespace(error="no parameter varies over the points")
    fitted = SimpleNamespace(error="", coefficients={"gain": 0.8, "lag": -0.2}, explains=True, r2=0.9)
    analysis = SimpleNamespace(run_labels=["a", "b"], indices={}, targets={},
                               parameters=[{"name": "gain"}, {"name": "lag"}],
                               regressions={"a": {"y_m": failed}, "b": {"y_m": failed}})
    assert figure_sensitivity(analysis, "y_m") is None
    analysis.regressions["b"]["y_m"] = fitted
    fig = figure_sensitivity(analysis, "y_m")
    assert fig is not None and len(fig.axes) == 1 and fig.axes[0].get_title().startswith("b:")


def test_a_salib_design_without_its_problem_is_named_not_ranked(tmp_path):
    """A Morris folder whose sweep.json lost its ``salib_problem``: its indices say why they are missing and
    rank nothing; asking for the problem itself names the design."""
    from shipcrane_drake.errors import UserInputError
    from shipcrane_drake.sweeps.statistics import salib_problem

    rows = [{"gain": g} for g in np.linspace(0.0, 1.0, 8)]
    folder = write_sweep(tmp_path / "morris", [_parameter("gain")], rows,
                         lambda values, _run: {"peak_error_m": values["gain"]}, kind="morris")
    indices = analyse_sweep(folder).indices["light-deck"]["peak_error_m"]
    assert indices.error == "Morris indices cannot be computed: sweep.json has no salib_problem"
    assert (indices.measure, indices.importance()) == ("mu_star", {})
    with pytest.raises(UserInputError, match=r"^sweep.json: design 'morris' has no salib_problem$"):
        salib_problem(json.loads((folder / "sweep.json").read_text()))


def test_a_spec_run_without_a_label_is_named_by_its_scenario_and_variant():
    """``parameters[].runs`` names runs as the spec did: its label, else ``scenario/variant`` (a file's stem)."""
    from shipcrane_drake.sweeps.statistics import _spec_labels

    manifest = {"spec": {"runs": [{"scenario": "heavy-payload", "variant": "thesis"},
                                  {"scenario": "my/light.yaml", "variant": ""},
                                  {"label": "deck", "scenario": "ship-motion", "variant": "compensated"}]},
                "runs": [{"label": "r0"}, {"label": "r1"}, {"label": "r2"}, {"label": "r3"}]}
    assert _spec_labels(manifest) == ["heavy-payload/thesis", "light", "deck", "r3"]


def test_the_resolved_configuration_is_plain_data_without_descriptive_texts():
    """Two points simulate the same run exactly when their resolved configurations' texts are equal, so the
    text holds the values only: nested dataclasses as mappings, no ``source`` text (a table's provenance),
    no Python repr of an object standing in for its fields."""
    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.sweeps.statistics import simulated_configuration

    scenario = load_scenario("ship-motion")
    data = json.loads(simulated_configuration(scenario, scenario.variants[0]))

    def walk(value, where):
        if isinstance(value, dict):
            assert "source" not in value, where
            for key, item in value.items():
                walk(item, f"{where}.{key}")
        elif isinstance(value, list):
            for index, item in enumerate(value):
                walk(item, f"{where}[{index}]")
        else:
            assert not (isinstance(value, str) and "source=" in value), where

    walk(data, "configuration")
    friction = data["simulated"]["friction_parameters"]
    assert isinstance(friction, dict) and friction  # a table of values, read field by field
