"""The report's section on the model-based variant under model error (report/model_based_section.py, issue 15)."""

import types

import pandas as pd
import pytest

from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.model_based_section import gyro_rows, write_model_based_section


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    doc = Document()
    summary = write_model_based_section(doc, tmp_path_factory.mktemp("report"), figures=False)
    return doc.markdown(), summary


def _holds(table, run, target):
    rows = table[(table["run"] == run) & (table["status"] != "failed")]
    meets = pd.to_numeric(rows[f"m:targets_judged[{target}].meets_target"], errors="coerce")
    stopped = rows["status"] == "stopped"  # a stop is judged a miss, whatever its partial record says
    return int(((meets > 0.5) & ~stopped).sum()), int((meets.notna() | stopped).sum())


def test_the_section_counts_what_the_committed_table_holds(section):
    text, summary = section
    table = pd.read_csv(committed_sweep_dir("model-based-robustness") / "results.csv")
    assert summary["draws"] == table["sample"].nunique()
    for (what, thesis, _, model_based, _), target, (a, b) in zip(
            summary["targets"], ("heavy_a_to_e", "heavy_insertion", "light_all"),
            (("thesis", "model-based"), ("thesis", "model-based"), ("thesis-deck", "model-based-deck"))):
        for share, run in ((thesis, a), (model_based, b)):
            holds, n = _holds(table, run, target)
            assert share.startswith(f"{holds}/{n}, "), (what, run)
    assert "[model-based-robustness/sweep.md](model-based-robustness/sweep.md)" in text
    heavy = next(p for p in summary["paired"] if p["metric"] == "targets_judged[heavy_a_to_e].peak_translational_error_m")
    assert heavy["a"] == "thesis" and heavy["b"] == "model-based" and 0 < heavy["b_wins"] <= heavy["decided"]


def test_the_gyro_grid_counts_stops_holds_and_the_largest_finished_peak():
    rows = []
    for noise, tau, status, meets, peak in ((0.1, 0.0, "stopped", 0.0, 0.0326), (0.1, 0.0, "stopped", 0.0, 0.03),
                                            (0.1, 0.1, "ok", 1.0, 0.0127), (0.1, 0.1, "targets_missed", 0.0, 0.031),
                                            (0.0, 0.0, "ok", 1.0, 0.0126), (0.0, 0.0, "failed", None, None)):
        rows.append({"p:gyro_noise_deg_s": noise, "p:gyro_filter_s": tau, "status": status,
                     "m:targets_judged[light_all].meets_target": meets,
                     "m:targets_judged[light_all].peak_translational_error_m": peak})
    grid = gyro_rows(types.SimpleNamespace(results=pd.DataFrame(rows)))
    assert grid == [["0", "none", "1", "0", "1/1", "1.26"],
                    ["0.1", "none", "2", "2", "0/2", "-"],
                    ["0.1", "0.1", "2", "0", "1/2", "3.10"]]
