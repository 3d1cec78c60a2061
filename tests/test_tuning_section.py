"""The report's "gains that hold" page reads a committed tuning against the committed sweeps, draw by draw:
the counts are the tables' own, and draws that are not the same draws are refused, said."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from shipcrane_drake.report import tuning_section
from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.document import Document

HELD = 12  # held-out draws of the fabricated tuning (the committed sweeps have run more)


def _fabricated_tuning(folder, perturb: bool = False):
    """A committed tuning whose held-out runs are the robustness sweep's draws 0..HELD-1: its parameter values,
    with the tuned runs holding where the thesis design's heavy run missed (so the paired counts are known)."""
    robustness = pd.read_csv(committed_sweep_dir("model-based-robustness") / "results.csv")
    rows = []
    for task, label in (("heavy", "thesis"), ("deck", "thesis-deck")):
        source = robustness[(robustness["run"] == label) & (robustness["sample"] < HELD)].copy()
        source["run"] = f"{task}@c0"
        judged = [c for c in source.columns if c.startswith("m:targets_judged[") and c.endswith("meets_target")
                  and source[c].notna().any()]
        for c in judged:
            source[c] = 1.0
        source["status"] = "ok"
        rows.append(source)
    table = pd.concat(rows)
    if perturb:
        table.loc[table["sample"] == 3, "p:friction_scale"] += 1e-3
    (folder / "held-out").mkdir(parents=True)
    table.to_csv(folder / "held-out" / "results.csv", index=False)
    document = {
        "outcome": "tuned",
        "provenance": {"spec": "setpoint-weights.yaml", "runs": 10, "search_draws": {"samples": 4, "seed": 2801},
                       "held_out_draws": {"samples": HELD, "seed": 1503}, "constraints": {"loop_gain_below": 1.3}},
        "best": {"values": {"weight_joints_1_3": 0.9, "weight_joints_4_6": 0.8},
                 "search": {"holding": 3, "draws": 4}},
        "held_out": {"tuned": {"runaway_stops": 0, "draws": HELD, "actuator_peak": 0.5, "loop_gain_peak": 1.1}},
        "schedule": [],
    }
    (folder / "tune.json").write_text(json.dumps(document))


def _held_in(label: str, sweep: str = "model-based-robustness") -> pd.Series:
    table = pd.read_csv(committed_sweep_dir(sweep) / "results.csv")
    rows = table[(table["run"] == label) & (table["sample"] < HELD)].set_index("sample").sort_index()
    judged = [c for c in rows.columns if c.endswith("meets_target") and rows[c].notna().any()]
    return (rows["status"].isin(["ok", "targets_missed"]) & (rows[judged] > 0.5).all(axis=1))


def test_the_page_counts_each_design_on_the_held_out_draws_and_pairs_them(tmp_path, monkeypatch):
    _fabricated_tuning(tmp_path / "setpoint-weights")
    monkeypatch.setattr(tuning_section, "TUNING_RESULTS_DIR", tmp_path)
    doc = Document()
    summary = tuning_section.write_tuning_section(doc, tmp_path)
    text = doc.markdown()
    assert summary["held_out_draws"] == HELD and summary["problems"] == []
    heavy = int(_held_in("thesis").sum())
    both = int((_held_in("thesis") & _held_in("thesis-deck")).sum())
    row = summary["designs"]["thesis design (KD1 < KD2, Tables B.1/B.2)"]
    assert row[0].startswith(f"{heavy}/{HELD},") and row[2].startswith(f"{both}/{HELD},")
    assert summary["designs"]["tuned weights"][2].startswith(f"{HELD}/{HELD},")
    assert f"only the tuned weights hold on {HELD - both} draws, only the thesis design" in text


def test_draws_that_are_not_the_held_out_draws_are_not_compared(tmp_path, monkeypatch):
    _fabricated_tuning(tmp_path / "setpoint-weights", perturb=True)
    monkeypatch.setattr(tuning_section, "TUNING_RESULTS_DIR", tmp_path)
    doc = Document()
    summary = tuning_section.write_tuning_section(doc, tmp_path)
    assert set(summary["designs"]) == {"tuned weights"}
    assert any("parameter values differ" in p for p in summary["problems"])
    assert "not compared" in doc.markdown()


def test_without_a_committed_tuning_the_page_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr(tuning_section, "TUNING_RESULTS_DIR", tmp_path)
    doc = Document()
    assert tuning_section.write_tuning_section(doc, tmp_path)["status"] == "not committed"
    assert "shipcrane gains tune setpoint-weights" in doc.markdown()


@pytest.mark.parametrize("label", ["setpoint-weight-1", "setpoint-weight-1-deck"])
def test_the_weight_sweep_has_run_the_held_out_draws_it_is_compared_on(label):
    assert _held_in(label, "setpoint-weight-robustness").size == HELD
