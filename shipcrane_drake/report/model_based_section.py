"""The report's section on the model-based variant under model error: the committed sweeps, read.

Sec. 1.3 of the thesis weighs model-based control ("potentially far superior
... considerably more complexity") and keeps the decentralized PID. Two
committed sweeps answer what the complexity buys when the model is wrong:

* ``model-based-robustness``: both architectures on the same Monte Carlo
  draws of the controller's model errors, the plant's friction, the deck
  sensors' errors and lag. Per task and target the section gives P(target
  holds) of each architecture with its Wilson interval and the median peak,
  then the draw-by-draw comparison (``sweeps.paired``): on how many draws the
  model-based variant is better, by how much, and at what common magnitude of
  the errors it stops being better;
* ``gyro-noise``: the model-based variant's rate-gyro noise against the gyro
  filter (``diagram.gyro_filter_s``), a grid: per noise level and filter, the
  runs stopped and the largest peak.

Their committed results (``data/sweeps/results/NAME/``) are read and linked,
never run again (``report.committed_sweeps``).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from shipcrane_drake.report.committed_sweeps import copy_and_analyse, not_committed_sentence
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.sweep_report import paired_comparisons

ROBUSTNESS_SWEEP = "model-based-robustness"
GYRO_SWEEP = "gyro-noise"
# (thesis label, model-based label, target, what): the rows of the P(target holds) table.
ROBUSTNESS_ROWS = (
    ("thesis", "model-based", "heavy_a_to_e", "heavy task, fixed base: Table 4.1 A-E"),
    ("thesis", "model-based", "heavy_insertion", "heavy task, fixed base: Table 4.1 insertion"),
    ("thesis-deck", "model-based-deck", "light_all", "light task on the deck: Table 4.3"),
)
ROBUSTNESS_PAIRS = (("thesis", "model-based"), ("thesis-deck", "model-based-deck"))

# Why a little gyro noise gives a SMALLER peak than none: measured on single runs (docs/model.md,
# "The rate gyros' noise"), not by the grid.
GYRO_NOISE_EXPLAINED = (
    "Why a little noise gives a smaller error than none: the light task's peak is the learning transient of joint 6's "
    "Friedland-Park estimate at the start of B-C's 180 deg roll, and the estimators learn only while their joint "
    "moves (Eq. 3.22's rate k mu |v|^(mu-1)). Gyro noise becomes torque noise that jiggles the joints: with "
    "0.01 deg/s rms (one run, noise seed 16), over the 2 s before B-C joint 6 moves at 23 mrad/s rms instead of "
    "1.3, and its estimate has learnt 69.6 N m when the roll starts instead of 0.2 N m, so the peak falls from "
    "1.26 to 0.75 cm (docs/model.md, \"The rate gyros' noise\"). The benefit comes from noise, so it is no design; "
    "at 0.1 deg/s rms the same noise drives the estimators' feed-through loop past its limit and the run stops, "
    "unless the gyro filter is on.")


def _share(p) -> str:
    return f"{p.holds}/{p.n}, {100 * p.probability:.0f} % [{100 * p.low:.0f}, {100 * p.high:.0f}]"


def _cm(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{100 * value:.2f}"


def robustness_rows(analysis) -> list:
    """[what, thesis P, thesis median cm, model-based P, model-based median cm] per ROBUSTNESS_ROWS entry."""
    rows = []
    for a, b, target, what in ROBUSTNESS_ROWS:
        meets, peak = f"targets_judged[{target}].meets_target", f"targets_judged[{target}].peak_translational_error_m"
        if a not in analysis.run_labels or b not in analysis.run_labels:
            continue
        pa, pb = analysis.target_probabilities[a].get(meets), analysis.target_probabilities[b].get(meets)
        if pa is None or pb is None or not pa.n or not pb.n:
            continue
        rows.append([what, _share(pa), _cm(analysis.distributions[a][peak].p50), _share(pb),
                     _cm(analysis.distributions[b][peak].p50)])
    return rows


def robustness_comparisons(analysis) -> list:
    """The paired comparisons of each ROBUSTNESS_PAIRS entry on its targets' translational peaks."""
    pairs = [pair for pair in ROBUSTNESS_PAIRS if set(pair) <= set(analysis.run_labels)]
    return [c for c in paired_comparisons(analysis, pairs)
            if c.metric.startswith("targets_judged[") and c.metric.endswith("peak_translational_error_m")]


def _comparison_sentence(c) -> str:
    target = c.metric.split("[", 1)[1].split("]", 1)[0]
    crossing = ("it stays better at every magnitude the fit reaches" if not math.isfinite(c.common_crossing)
                else f"it stops being better with every error at {c.common_crossing:.2f} of the sweep's worst"
                + (" (beyond its bounds, extrapolated)" if c.common_crossing > 1 else ""))
    return (f"{c.a} vs {c.b}, `{target}`: the model-based variant is better on {c.b_wins} of {c.decided} draws "
            f"({100 * c.win_low:.0f}-{100 * c.win_high:.0f} %), by a median {100 * c.median_difference:+.2f} cm "
            f"[{100 * c.p5_difference:+.2f}, {100 * c.p95_difference:+.2f}]; runaway stops {c.a_stopped} / "
            f"{c.b_stopped} (both {c.both_stopped}); {crossing}")


def gyro_rows(analysis) -> list:
    """[noise deg/s, filter s, runs, stopped, Table 4.3 holds, largest peak cm] per grid cell of ``gyro-noise``."""
    table = analysis.results
    ran = table[table["status"] != "failed"]
    peak = pd.to_numeric(ran.get("m:targets_judged[light_all].peak_translational_error_m"), errors="coerce")
    meets = pd.to_numeric(ran.get("m:targets_judged[light_all].meets_target"), errors="coerce")
    rows = []
    for (noise, tau), group in ran.groupby(["p:gyro_noise_deg_s", "p:gyro_filter_s"], sort=True):
        stopped = int((group["status"] == "stopped").sum())
        holds = int(((meets.loc[group.index] > 0.5) & (group["status"] != "stopped")).sum())
        finished = peak.loc[group.index][group["status"] != "stopped"]
        largest = float(finished.max()) if finished.notna().any() else math.nan
        rows.append([f"{float(noise):g}", "none" if float(tau) == 0 else f"{float(tau):g}", str(len(group)),
                     str(stopped), f"{holds}/{len(group)}", _cm(largest)])
    return rows


def write_model_based_section(doc: Document, out_dir: Path, figures: bool = True) -> dict:
    """Adds the section; returns its summary for summary.json. ``figures=False``: the sweeps' sweep.md
    without figures (:func:`~shipcrane_drake.report.committed_sweeps.copy_and_analyse`)."""
    doc.heading(2, "Beyond the thesis: the model-based feed-forward under model error")
    summary = {"name": ROBUSTNESS_SWEEP}
    copied = copy_and_analyse(out_dir, ROBUSTNESS_SWEEP, figures, pairs=ROBUSTNESS_PAIRS)
    if copied is None:
        doc.para(not_committed_sentence(ROBUSTNESS_SWEEP))
        return {"name": ROBUSTNESS_SWEEP, "status": "not committed"}
    analysis, document = copied
    samples = int(analysis.results["sample"].nunique())
    doc.para(
        "Sec. 1.3 weighs model-based control (\"potentially ... far superior ... considerably more complexity\") "
        "and keeps the decentralized PID with Eq. 3.4. The model-based variant adds M(q_d) q-ddot_d + C q-dot_d, "
        "the deck's rotation terms and (KD2 - KD1) F(s) q_d (docs/model.md, \"The model-based variant\"); with the "
        "exact model it halves the heavy A-E peak (the heavy task's model-based run). Here both architectures run on the same "
        f"{samples} Monte Carlo draws of the errors a real controller has: its payload (mass +-10 %, COM +-5 cm) "
        "and links (+-10 %) wrong in both controller models, the plant's friction x 0.7-1.3, the deck sensors' "
        "errors and a 20-50 ms lag (`shipcrane_drake/data/sweeps/model-based-robustness.yaml`). A runaway stop "
        f"counts as a miss. Full analysis: [{ROBUSTNESS_SWEEP}/sweep.md]({ROBUSTNESS_SWEEP}/{document.name}).")
    rows = robustness_rows(analysis)
    doc.table(["task and target", "thesis design: holds (Wilson 95 %)", "median peak (cm)",
               "model-based: holds (Wilson 95 %)", "median peak (cm)"], rows)
    comparisons = robustness_comparisons(analysis)
    doc.bullets([_comparison_sentence(c) for c in comparisons])
    summary.update({"draws": samples, "targets": rows,
                    "paired": [{"a": c.a, "b": c.b, "metric": c.metric, "b_wins": c.b_wins, "decided": c.decided,
                                "median_difference_m": c.median_difference, "common_crossing": c.common_crossing}
                               for c in comparisons]})
    gyro = copy_and_analyse(out_dir, GYRO_SWEEP, figures)
    if gyro is None:
        doc.para(not_committed_sentence(GYRO_SWEEP))
        summary["gyro_noise"] = "not committed"
        return summary
    gyro_analysis, gyro_document = gyro
    doc.para(
        "The variant differentiates its rate gyros' reading for the deck's rotational acceleration, so white gyro "
        "noise of sigma per 1 ms sample reaches it as sqrt(2) sigma / T (docs/model.md, \"The rate gyros' noise\"). "
        "The grid `gyro-noise` runs the light task on the deck against the noise and the gyro filter "
        f"(`diagram.gyro_filter_s`, default none). Full analysis: [{GYRO_SWEEP}/sweep.md]({GYRO_SWEEP}/"
        f"{gyro_document.name}).")
    grid = gyro_rows(gyro_analysis)
    doc.table(["gyro noise (deg/s rms)", "filter tau (s)", "runs", "stopped", "Table 4.3 holds",
               "largest peak of the finished runs (cm)"], grid)
    doc.para(GYRO_NOISE_EXPLAINED)
    summary["gyro_noise"] = grid
    return summary
