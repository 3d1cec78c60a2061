"""Issue 14's sensitivity table (sweeps/unknowns_analysis.py) on a synthetic sweep with known effects."""

import math
import types

import numpy as np
import pandas as pd
import pytest

from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.sweeps import unknowns_analysis as ua
from shipcrane_drake.sweeps.calibration import reproduced

SEEDS = [4304, 1, 2, 3, 4, 5, 6, 7, 8, 9]
PARAMETERS = [
    {"name": "gear_ratio_r", "distribution": "log_uniform", "low": 2.5, "high": 10.0, "runs": ["heavy", "repeatability"]},
    {"name": "ramp_fraction", "distribution": "uniform", "low": 0.1, "high": 0.5, "runs": ["heavy", "repeatability"]},
    {"name": "profile", "distribution": "choice", "choices": ["trapezoid", "cosine"], "runs": ["heavy", "repeatability"]},
    {"name": "repeatability_seed", "distribution": "choice", "values": SEEDS, "runs": ["repeatability"]},
]


def _heavy_peak(r, profile):
    return 0.02 + 0.005 * math.log10(r / 2.5) / math.log10(4.0) + 0.003 * (profile == "cosine")


def _synthetic(n=40, stopped_sample=7):
    rng = np.random.default_rng(5)
    rows = []
    for sample in range(n):
        r = 2.5 * 4.0 ** rng.uniform()
        ramp = rng.uniform(0.1, 0.5)
        profile = ["trapezoid", "cosine"][sample % 2]
        seed = SEEDS[sample % 10]
        common = {"sample": sample, "p:gear_ratio_r": r, "p:ramp_fraction": ramp, "p:profile": profile}
        rows.append({**common, "run": "heavy", "status": "stopped" if sample == stopped_sample else "ok",
                     "m:peak_translational_error_m": _heavy_peak(r, profile), "m:peak_orientation_error_deg": 2.0,
                     "m:mean_final_error_m": np.nan})
        rows.append({**common, "run": "repeatability", "p:repeatability_seed": seed, "status": "targets_missed",
                     "m:peak_translational_error_m": 0.01, "m:peak_orientation_error_deg": 1.0,
                     "m:mean_final_error_m": 0.003 + 0.001 * (seed == 3)})
    table = pd.DataFrame(rows)
    return types.SimpleNamespace(results=table, parameters=PARAMETERS, run_labels=["heavy", "repeatability"],
                                 metrics=["peak_translational_error_m", "peak_orientation_error_deg", "mean_final_error_m"])


def _row(rows, name):
    return next(r for r in rows if r.result.name == name)


def test_the_effect_across_the_bounds_is_the_slope_times_the_bounds_and_a_stopped_point_counts_apart():
    analysis = _synthetic()
    rows = ua.sensitivity_table(analysis)
    assert {r.result.name for r in rows} == {"heavy_peak", "heavy_orientation", "repeatability_mean"}
    heavy = _row(rows, "heavy_peak")
    assert heavy.n == 39 and heavy.stopped == 1
    assert heavy.effects["gear_ratio_r"] == pytest.approx(0.005, rel=1e-9)
    assert heavy.effects["profile"] == pytest.approx(0.003, rel=1e-9)
    assert abs(heavy.effects["ramp_fraction"]) < 1e-12
    assert heavy.r2 == pytest.approx(1.0) and heavy.strongest == "gear_ratio_r"
    assert "repeatability_seed" not in heavy.effects  # it cannot move the heavy run
    # the range and the count of points within 20 % of the thesis's 2.28 cm
    values = [_heavy_peak(r, p) for s, r, p in analysis.results[analysis.results["run"] == "heavy"][
        ["sample", "p:gear_ratio_r", "p:profile"]].itertuples(index=False) if s != 7]
    assert heavy.low == pytest.approx(min(values)) and heavy.high == pytest.approx(max(values))
    thesis = thesis_results().results["heavy-payload"].peak_translational_m
    assert heavy.reproducing == sum(reproduced("number", v, thesis) for v in values) and 0 < heavy.reproducing < 39


def test_a_many_option_unknown_gets_the_spread_of_its_residual_means():
    rows = ua.sensitivity_table(_synthetic())
    repeat = _row(rows, "repeatability_mean")
    assert repeat.how["repeatability_seed"] == "residual spread"
    assert repeat.effects["repeatability_seed"] == pytest.approx(0.001, rel=0.25)
    assert repeat.strongest == "repeatability_seed"


def test_a_finding_no_point_holds_is_counted_as_never_reproduced():
    rows = ua.sensitivity_table(_synthetic())
    orientation = _row(rows, "heavy_orientation")  # 2 deg everywhere against "< 1 deg"
    assert orientation.reproducing == 0 and orientation.low == orientation.high == 2.0
    assert not math.isfinite(orientation.r2)  # a constant result: no fit to speak of


def test_the_calibrated_column_maps_rows_and_findings_the_report_writes():
    """Each (scenario, measure) and (scenario, finding) the column maps is a name the report writes."""
    import inspect

    from shipcrane_drake.report import findings
    from shipcrane_drake.report.unknowns_section import (FINDING_QUANTITIES, SUMMARY_QUANTITIES, _UNITS,
                                                         calibrated_text)
    from shipcrane_drake.sweeps.calibration import QUANTITIES

    source = inspect.getsource(findings)
    for (scenario, measure), quantities in SUMMARY_QUANTITIES.items():
        assert f'"{measure}"' in source, measure
        assert all(q in QUANTITIES and q in _UNITS for q in quantities)
    for (scenario, finding), quantity in FINDING_QUANTITIES.items():
        assert f'"{finding}"' in source, finding
        assert quantity in QUANTITIES and QUANTITIES[quantity].unit == _UNITS[quantity]
    calibration = {"fit": [{"name": "heavy_peak", "default": 0.0264, "calibrated": 0.0231},
                           {"name": "heavy_mean", "default": 0.007, "calibrated": 0.0065}],
                   "held_out": [{"name": "repeatability_mean", "default": 0.00336, "calibrated": 0.0021}]}
    assert calibrated_text(("heavy_peak", "heavy_mean"), calibration) == "2.31 cm / 0.65 cm"
    assert calibrated_text(("repeatability_mean",), calibration) == "2.10 mm"
    assert calibrated_text(("extraction_error",), calibration) == "-"  # not in this calibration
    assert calibrated_text(None, calibration) == "-" and calibrated_text(("heavy_peak",), None) == "-"


def test_the_report_section_reads_the_committed_sensitivity_and_calibration(tmp_path):
    """The committed results are package data: the section finds them, and its numbers are theirs."""
    import json

    from shipcrane_drake.report.document import Document
    from shipcrane_drake.report.outputs import remove_report_outputs
    from shipcrane_drake.report.unknowns_section import CALIBRATION_DIR, write_unknowns_section

    doc = Document()
    summary = write_unknowns_section(doc, tmp_path, figures=False)  # the tables are the point here
    text = doc.markdown()
    assert isinstance(summary["sensitivity"], dict) and isinstance(summary["calibration"], dict)
    # every row of issue 14's table is measured by one of the two sweeps, on most of its points
    assert set(summary["sensitivity"]) == {r.name for r in ua.RESULTS}
    for name, row in summary["sensitivity"].items():
        assert row["n"] >= 6 and row["low"] <= row["high"], name
    calibration = json.loads((CALIBRATION_DIR / "thesis-fit" / "calibration.json").read_text())
    counts = calibration["held_out_reproduced"]
    assert f"default {counts['default']} of {counts['of']}, calibrated {counts['calibrated']} of {counts['of']}" in text
    assert [r["name"] for r in calibration["fit"]] == ["heavy_peak", "heavy_mean", "heavy_insertion", "light_peak",
                                                      "light_mean"]
    assert (tmp_path / "calibration" / "thesis-fit" / "calibration.md").is_file()
    # the calibrated values are the overlay's, and the overlay holds only fitted unknowns
    from shipcrane_drake.scenarios.readings import load_reading

    assert load_reading("calibrated").plant_assumptions == calibration["plant_assumptions"]
    remove_report_outputs(tmp_path, [])
    assert not any(p.is_file() for p in tmp_path.rglob("*"))
