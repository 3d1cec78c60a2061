"""The report's section on Table 4.5 over draws of the 25 moves (report/repeatability_section.py)."""

import csv
import math
import statistics

import numpy as np
import pandas as pd
import pytest

from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.repeatability_section import (
    SWEEP,
    default_seed,
    distribution,
    draws,
    figure_draws,
    rank_of,
    write_repeatability_draws_section,
)

TARGET_M = 0.003  # Sec. 4.3.4: "the mean position error is less than 3 mm"


def _wilson(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def _committed_rows():
    with open(committed_sweep_dir(SWEEP) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    doc = Document()
    summary = write_repeatability_draws_section(doc, tmp_path_factory.mktemp("report"), figures=False)
    return doc.markdown(), summary


def test_the_section_gives_the_committed_tables_distribution(section):
    text, summary = section
    rows = [r for r in _committed_rows() if r["status"] in ("ok", "targets_missed")]
    for label, key in (("compensated", "compensated"), ("no-compensation", "no_compensation")):
        means = [float(r["m:mean_final_error_m"]) for r in rows if r["run"] == label]
        got = summary[key]
        assert got["n"] == len(means) > 0
        assert got["median_m"] == pytest.approx(statistics.median(means), abs=1e-12)
        assert got["min_m"] == pytest.approx(min(means), abs=1e-12)
        assert got["max_m"] == pytest.approx(max(means), abs=1e-12)
        holds = sum(m <= TARGET_M for m in means)  # the target from the means, not from the table's own column
        assert got["holds"] == holds
        low, high = _wilson(holds, len(means))
        assert (got["low"], got["high"]) == (pytest.approx(low, abs=1e-12), pytest.approx(high, abs=1e-12))
        assert f"{holds}/{len(means)}, {100 * holds / len(means):.0f} % [{100 * low:.0f}, {100 * high:.0f}]" in text
        assert f"{1000 * statistics.median(means):.2f} mm" in text
    by_seed = {}
    for r in rows:
        by_seed.setdefault(int(float(r["p:repeatability_seed"])), {})[r["run"]] = float(r["m:mean_final_error_m"])
    ratios = [v["no-compensation"] / v["compensated"] for v in by_seed.values() if len(v) == 2]
    assert summary["ratio"]["n"] == len(ratios)
    assert summary["ratio"]["median"] == pytest.approx(statistics.median(ratios), rel=1e-12)
    assert summary["draws"] == len({r["p:repeatability_seed"] for r in _committed_rows()})
    assert f"[{SWEEP}/sweep.md]({SWEEP}/sweep.md)" in text


def test_the_default_draw_is_placed_among_the_others(section):
    text, summary = section
    seed = default_seed()
    assert seed == summary["default_seed"] == 4304  # the bundled scenario's draw, which the sweep includes
    comp = {int(float(r["p:repeatability_seed"])): float(r["m:mean_final_error_m"]) for r in _committed_rows()
            if r["run"] == "compensated" and r["status"] in ("ok", "targets_missed")}
    assert seed in comp
    value = comp[seed]
    assert summary["default_draw"]["mean_m"] == pytest.approx(value, abs=1e-12)
    assert summary["default_draw"]["larger_draws"] == sum(v > value for v in comp.values())
    others = [v for s, v in comp.items() if s != seed]
    if others:
        assert summary["default_draw"]["others_median_m"] == pytest.approx(statistics.median(others), abs=1e-12)
    assert f"(seed {seed}) gives {1000 * value:.2f} mm" in text


def _row(seed, run, status, mean, meets):
    return {"p:repeatability_seed": seed, "run": run, "status": status, "m:mean_final_error_m": mean,
            "m:max_final_error_m": None if mean is None else 2 * mean, "m:meets_repeatability_target": meets}


def test_a_stopped_run_misses_and_a_failed_one_is_left_out():
    table = pd.DataFrame([
        _row(1, "compensated", "ok", 0.002, 1.0), _row(1, "no-compensation", "targets_missed", 0.010, 0.0),
        _row(2, "compensated", "targets_missed", 0.004, 0.0), _row(2, "no-compensation", "targets_missed", 0.012, 0.0),
        _row(3, "compensated", "stopped", 0.001, 1.0), _row(3, "no-compensation", "failed", None, None),
        _row(4, "compensated", "failed", None, None), _row(4, "no-compensation", "targets_missed", 0.008, 0.0),
    ])
    t = draws(table)
    assert list(t.index) == [1, 2, 3, 4]
    assert t.loc[1, "ratio"] == pytest.approx(5.0) and t.loc[2, "ratio"] == pytest.approx(3.0)
    assert np.isnan(t.loc[3, "ratio"]) and np.isnan(t.loc[4, "ratio"])
    d = distribution(t["comp_mean_m"], t["comp_meets"], t["comp_stopped"])
    # seed 3 stopped: judged a miss and kept out of the median; seed 4 failed: not judged at all
    assert (d["holds"], d["n"]) == (1, 3)
    assert d["median_m"] == pytest.approx(0.003) and d["min_m"] == 0.002 and d["max_m"] == 0.004
    assert (d["low"], d["high"]) == (pytest.approx(_wilson(1, 3)[0]), pytest.approx(_wilson(1, 3)[1]))


def test_rank_of_counts_the_larger_draws():
    assert rank_of(3.0, [1.0, 3.0, 2.0, float("nan")]) == (0, 3)
    assert rank_of(1.0, [1.0, 3.0, 2.0]) == (2, 3)


def test_the_figure_marks_the_default_draw_and_the_target():
    table = draws(pd.DataFrame([_row(s, run, "targets_missed", m * (4 if run == "no-compensation" else 1), 0.0)
                                for s, m in ((1, 0.0031), (2, 0.0033), (4304, 0.0034))
                                for run in ("compensated", "no-compensation")]))
    fig = figure_draws(table, 4304, TARGET_M, {"comp": 0.0022, "nocomp": 0.0288})
    left, right = fig.axes[:2]
    dots, diamond = left.collections[:2]
    assert sorted(dots.get_offsets()[:, 0].tolist()) == pytest.approx([3.1, 3.3])
    assert diamond.get_offsets()[0, 0] == pytest.approx(3.4)
    lines = sorted(line.get_xdata()[0] for line in left.lines)
    assert lines == pytest.approx([2.2, 3.0])  # the thesis's mean and the target
    assert [line.get_xdata()[0] for line in right.lines] == pytest.approx([28.8])
