"""A sweep ranks, for each run, only the factors that can act on it (``sweeps.statistics.acting_factors``).

The rule: a parameter acts on a run when moving it across its range changes what
that run simulates, the run's scenario loaded with the points' ``--set`` overrides
and resolved into the configuration its diagram is built from (no simulation).
Checked on the committed ``chapter5-sensitivity`` result (its fixed-base heavy run
cannot feel the deck motion's amplitudes and phases; its light run on the deck
can), on small manifests whose answer is known, and against an independent
least-squares fit on the acting parameters alone.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.sweep_report import ranking_sentence, sweep_document
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.sweeps.statistics import RAN, acting_factors, analyse_sweep, simulated_configuration

TABLES_4_6_4_7 = ("ship_motion_spec={pitch_amplitude_deg: 2.0, pitch_period_s: 10.5, roll_amplitude_deg: 13.0, "
                  "roll_period_s: 20.8, surge_amplitude_g: 0.078, surge_period_s: 20.8, sway_amplitude_g: 0.144, "
                  "sway_period_s: 20.8, heave_amplitude_g: 0.354, heave_period_s: 20.8}")
DECK_FACTORS = {"pitch_amplitude_deg", "roll_amplitude_deg", "heave_amplitude_g", "sway_amplitude_g",
                "pitch_phase_deg", "roll_phase_deg", "heave_phase_deg"}


@pytest.fixture(scope="module")
def chapter5():
    """The committed Monte Carlo of the thesis's Sec. 5.2 factors, analysed (read only: no file is written)."""
    return analyse_sweep(committed_sweep_dir("chapter5-sensitivity"))


# --------------------------------------------------------------------------- the committed sweep

def test_the_fixed_base_run_ranks_no_deck_motion_factor(chapter5):
    manifest_deck = {p["name"] for p in chapter5.parameters if p["paths"][0].startswith("ship_motion_spec.")}
    assert manifest_deck == DECK_FACTORS  # the spec's seven deck-motion factors
    assert set(chapter5.inert_parameters("heavy-fixed")) == DECK_FACTORS
    assert all("fixed base" in why for why in chapter5.inert_parameters("heavy-fixed").values())
    for metric in chapter5.metrics:
        regression = chapter5.regressions["heavy-fixed"][metric]
        if regression.error:
            continue
        assert not DECK_FACTORS & set(regression.column_parameter.values()), metric
        assert not DECK_FACTORS & set(chapter5.sensitivity("heavy-fixed", metric)[1]), metric
        assert not any(f"`{name}`" in ranking_sentence(chapter5, "heavy-fixed", metric) for name in DECK_FACTORS)
    # a metric only the heavy run measures: no deck factor among all its strongest parameters
    heavy_only = "targets_judged[heavy_a_to_e].peak_translational_error_m"
    assert not DECK_FACTORS & set(chapter5.strongest_parameters(heavy_only, count=len(chapter5.parameters)))


def test_the_deck_run_still_ranks_them(chapter5):
    assert chapter5.inert_parameters("light-deck") == {}
    metric = "targets_judged[light_all].peak_translational_error_m"
    regression = chapter5.regressions["light-deck"][metric]
    assert DECK_FACTORS <= set(regression.coefficients)
    assert len(regression.coefficients) == len(chapter5.parameters) == 28
    # the light task's target is decided by the deck motion: its strongest factors are deck factors
    assert set(chapter5.strongest_parameters("targets_judged[light_all].meets_target", 2)) <= DECK_FACTORS


def test_the_document_lists_them_once_for_the_run_they_cannot_act_on(chapter5):
    text = sweep_document(chapter5, figures={}).markdown()
    rows = [line for line in text.splitlines() if line.startswith("| heavy-fixed |") and "fixed base" in line]
    assert len(rows) == 1
    assert all(f"`{name}`" in rows[0] for name in DECK_FACTORS)
    assert not any(line.startswith("| light-deck |") and "cannot" in line for line in text.splitlines())


def test_the_reports_section_names_them_once_and_ranks_them_nowhere_on_the_fixed_base(tmp_path):
    from shipcrane_drake.report.committed_sweeps import write_committed_sweep_section
    from shipcrane_drake.report.document import Document

    doc = Document()
    summary = write_committed_sweep_section(doc, tmp_path, figures=False)
    assert summary["not_ranked"] == {"heavy-fixed": sorted(DECK_FACTORS)}
    lines = doc.markdown().splitlines()
    ranked = [line for line in lines if line.startswith("- heavy-fixed,")]
    assert len(ranked) == 2 and not any(f"`{name}`" in line for line in ranked for name in DECK_FACTORS)
    named = [line for line in lines if "`heave_phase_deg`" in line]
    assert len(named) == 1 and "on `heavy-fixed`" in named[0] and "fixed base" in named[0]


def test_the_regression_without_the_inert_factors_is_an_independent_fit_on_the_acting_ones(chapter5):
    """SRCs = the least-squares coefficients of the standardized metric on the standardized acting columns."""
    acting = [p["name"] for p in chapter5.acting_parameters("heavy-fixed")]
    assert len(acting) == 21 and not DECK_FACTORS & set(acting)
    table = chapter5.results
    for metric in ("targets_judged[heavy_a_to_e].peak_translational_error_m", "peak_translational_error_m"):
        rows = table[(table["run"] == "heavy-fixed") & table["status"].isin(RAN)]
        y = rows[f"m:{metric}"].to_numpy(dtype=float)
        keep = np.isfinite(y)
        X = rows[[f"p:{name}" for name in acting]].to_numpy(dtype=float)[keep]
        y = y[keep]
        Z = (X - X.mean(axis=0)) / X.std(axis=0, ddof=1)
        z = (y - y.mean()) / y.std(ddof=1)
        beta, *_ = np.linalg.lstsq(Z, z, rcond=None)
        r2 = 1.0 - float(np.sum((z - Z @ beta) ** 2)) / float(np.sum(z ** 2))
        regression = chapter5.regressions["heavy-fixed"][metric]
        assert list(regression.coefficients) == acting
        np.testing.assert_allclose([regression.coefficients[n] for n in acting], beta, rtol=1e-6, atol=1e-8)
        assert regression.r2 == pytest.approx(r2, rel=1e-8)
        assert regression.n == int(keep.sum())
        # with the 7 columns it leaves out, the fit is another one (the test could tell them apart)
        full = np.column_stack([Z, (lambda W: (W - W.mean(0)) / W.std(0, ddof=1))(
            rows[[f"p:{n}" for n in sorted(DECK_FACTORS)]].to_numpy(dtype=float)[keep])])
        beta_full, *_ = np.linalg.lstsq(full, z, rcond=None)
        assert np.max(np.abs(beta_full[:len(acting)] - beta)) > 1e-3


# --------------------------------------------------------------------------- the rule

def _manifest(runs, parameters, points_per_run=2, spec_runs=None):
    """A sweep.json with ``points_per_run`` points per run, values from each parameter's [low, high]."""
    points = []
    for run in runs:
        for sample in range(points_per_run):
            values = {}
            for p in parameters:
                options = p.get("values")
                values[p["name"]] = (options[sample % len(options)] if options else
                                     p["low"] + (p["high"] - p["low"]) * (sample + 1) / (points_per_run + 1))
            points.append({"point": len(points), "sample": sample, "run": run["label"], "values": values})
    return {"spec_name": "synthetic", "spec_source": "synthetic.yaml", "spec": {"runs": spec_runs or []},
            "design": {"kind": "monte_carlo", "seed": 1, "samples": points_per_run}, "parameters": parameters,
            "runs": runs, "metrics": ["peak_translational_error_m"], "points": points}


def _parameter(name, path, low=0.0, high=1.0, values=None, runs=None):
    out = {"name": name, "paths": [path], "distribution": "choice" if values else "uniform",
           "low": None if values else low, "high": None if values else high, "values": values}
    if runs:
        out["runs"] = runs
    return out


def test_a_field_the_run_does_not_read_is_inert_and_one_it_reads_acts():
    roll = _parameter("roll", "ship_motion_spec.roll_amplitude_deg", 10.0, 16.0)
    wind = _parameter("wind", "faults.wind.mean_speed_m_s", 0.0, 12.0)
    duration = _parameter("duration", "duration_s", 20.0, 30.0)  # a scenario field outside the diagram: acts
    gust = _parameter("gust", "faults.wind.gust_std_m_s", 0.0, 2.0, runs=["deck"])  # not applied to "fixed"
    runs = [{"label": "fixed", "scenario": "heavy-payload", "variant": "compensated", "set": [TABLES_4_6_4_7]},
            {"label": "deck", "scenario": "ship-motion", "variant": "compensated",
             "set": [TABLES_4_6_4_7, "ship_motion=custom"]},
            {"label": "thesis-deck", "scenario": "ship-motion", "variant": "compensated",
             "set": [TABLES_4_6_4_7, "ship_motion=thesis"]}]
    result = acting_factors(_manifest(runs, [roll, wind, duration, gust]))
    assert result["fixed"].error == "" and set(result["fixed"].inert) == {"roll", "gust"}
    assert "fixed base" in result["fixed"].inert["roll"]
    assert "only to `deck`" in result["fixed"].inert["gust"]
    assert result["deck"].inert == {} and result["deck"].acting == ["roll", "wind", "duration", "gust"]
    # the deck moves as Tables 4.6-4.7 print it, not as ship_motion_spec says: roll cannot act there either
    assert set(result["thesis-deck"].inert) == {"roll", "gust"} and "ship_motion: thesis" in result["thesis-deck"].inert["roll"]


def test_a_choice_that_decides_what_another_reaches_is_tried_at_each_level():
    """With ``ship_motion`` drawn (none or custom), the amplitude acts: at custom it moves the deck."""
    choice = _parameter("motion", "ship_motion", values=["none", "custom"])
    roll = _parameter("roll", "ship_motion_spec.roll_amplitude_deg", 10.0, 16.0)
    runs = [{"label": "deck", "scenario": "ship-motion", "variant": "compensated", "set": [TABLES_4_6_4_7]}]
    result = acting_factors(_manifest(runs, [choice, roll]))["deck"]
    assert result.inert == {} and result.acting == ["motion", "roll"]
    only_none = _manifest(runs, [_parameter("motion", "ship_motion", values=["none", "none"]), roll])
    assert set(acting_factors(only_none)["deck"].inert) == {"motion", "roll"}


def test_the_resolved_configuration_ignores_what_the_run_does_not_simulate():
    fixed = [TABLES_4_6_4_7]
    base = load_scenario("heavy-payload", fixed)
    other = load_scenario("heavy-payload", fixed + ["ship_motion_spec.heave_amplitude_g=0.2"])
    assert base.ship_motion_spec != other.ship_motion_spec  # the scenario carries the field ...
    assert simulated_configuration(base, base.variants[0]) == simulated_configuration(other, other.variants[0])
    deck = load_scenario("ship-motion", fixed + ["ship_motion=custom"])
    moved = load_scenario("ship-motion", fixed + ["ship_motion=custom", "ship_motion_spec.heave_amplitude_g=0.2"])
    assert simulated_configuration(deck, deck.variants[0]) != simulated_configuration(moved, moved.variants[0])
    payload = load_scenario("heavy-payload", fixed + ["faults={payload_model: {mass_error: 0.05}}"])
    assert simulated_configuration(payload, payload.variants[0]) != simulated_configuration(base, base.variants[0])


def test_a_run_that_cannot_be_resolved_ranks_every_factor():
    runs = [{"label": "gone", "scenario": "no-such-scenario", "variant": "compensated"},
            {"label": "typo", "scenario": "heavy-payload", "variant": "compensated"}]
    result = acting_factors(_manifest(runs, [_parameter("x", "plant_assumptions.no_such_field")]))
    for label in ("gone", "typo"):
        assert result[label].error and result[label].inert == {} and result[label].acting == ["x"]


def test_sobol_indices_drop_the_factors_that_cannot_act(tmp_path):
    """A Sobol' design over an inert and an acting factor: the fixed run's indices and ranking name only the acting one."""
    from SALib.sample import sobol

    problem = {"num_vars": 2, "names": ["roll", "wind"], "bounds": [[10.0, 16.0], [0.0, 12.0]]}
    matrix = sobol.sample(problem, 16, calc_second_order=False, scramble=True, seed=3)
    parameters = [_parameter("roll", "ship_motion_spec.roll_amplitude_deg", 10.0, 16.0),
                  _parameter("wind", "faults.wind.mean_speed_m_s", 0.0, 12.0)]
    runs = [{"label": "fixed", "scenario": "heavy-payload", "variant": "compensated", "set": [TABLES_4_6_4_7]}]
    points, rows = [], []
    for sample, (roll, wind) in enumerate(matrix):
        values = {"roll": float(roll), "wind": float(wind)}
        points.append({"point": sample, "sample": sample, "run": "fixed", "values": values})
        rows.append({"point": sample, "sample": sample, "run": "fixed", "p:roll": roll, "p:wind": wind,
                     "m:error_m": 0.01 + 0.001 * wind + 0.0001 * wind ** 2, "status": "ok", "error": "",
                     "wall_time_s": 1.0})
    manifest = {"format": 1, "spec_name": "synthetic", "spec_source": "synthetic.yaml", "spec": {},
                "design": {"kind": "sobol", "seed": 3, "samples": len(points), "calc_second_order": False},
                "parameters": parameters, "salib_problem": problem, "runs": runs, "metrics": ["error_m"],
                "targets": [], "points": points}
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    pd.DataFrame(rows).to_csv(tmp_path / "results.csv", index=False)
    analysis = analyse_sweep(tmp_path)
    indices = analysis.indices["fixed"]["error_m"]
    assert indices.error is None and indices.names == ["wind"] and len(indices.values["ST"]) == 1
    assert indices.values["ST"][0] == pytest.approx(1.0, abs=0.15)
    assert list(analysis.regressions["fixed"]["error_m"].coefficients) == ["wind"]
    assert analysis.sensitivity("fixed", "error_m")[0] == "ST"
    assert list(analysis.sensitivity("fixed", "error_m")[1]) == ["wind"]
    assert "`roll`" not in ranking_sentence(analysis, "fixed", "error_m")
    assert not math.isnan(analysis.regressions["fixed"]["error_m"].r2)
