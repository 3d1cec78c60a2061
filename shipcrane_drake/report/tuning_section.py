"""The report's page "Beyond the thesis: gains that hold": the committed tuning and the committed sweeps, read.

Three committed results answer which gains hold every target under model
error:

* ``model-based-robustness``: the thesis design and the model-based variant
  on 200 Monte Carlo draws of the controller's model errors, the plant's
  friction and the deck sensors;
* ``setpoint-weight-robustness``: the thesis's gains with KD1 = KD2 on the
  same draws (sample k is sample k);
* the tuning ``setpoint-weights`` (``shipcrane gains tune``,
  docs/tuning.md): weights searched on other draws, validated on the first
  40 of the same 200.

On the held-out draws all four designs ran, draw by draw, the section gives
P(every target holds) per task and for both tasks together (Wilson 95 %), the
stops, and the paired counts of the tuned gains against each of the others
(McNemar's exact test). It then gives the tuned tables with their margins
against the thesis design's, and what the tuned gains give up. Nothing here
runs a search or a simulation: the files are read from
``shipcrane_drake/data/tunings/results/`` and ``data/sweeps/results/``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.document import Document
from shipcrane_drake.sweeps.results import RESULTS_CSV
from shipcrane_drake.sweeps.statistics import wilson_interval
from shipcrane_drake.tuning.tune import RESULT_FILE

TUNING_RESULTS_DIR = DATA_DIR / "tunings" / "results"
TUNING = "setpoint-weights"
HELD_OUT_STAGE = "held-out"
# design -> (committed sweep, heavy-task run label, deck-task run label)
DESIGNS = {
    "thesis design (KD1 < KD2, Tables B.1/B.2)": ("model-based-robustness", "thesis", "thesis-deck"),
    "model-based variant": ("model-based-robustness", "model-based", "model-based-deck"),
    "KD1 = KD2 (setpoint-weight-1)": ("setpoint-weight-robustness", "setpoint-weight-1", "setpoint-weight-1-deck"),
}
TASKS = (("heavy", "heavy task, fixed base (Table 4.1)"), ("deck", "light task on the deck (Table 4.3)"))
VALUE_TOLERANCE = 1e-9  # the same draw's parameter values in two committed tables (written with full precision)


def committed_tuning_dir(name: str = TUNING) -> Path:
    return TUNING_RESULTS_DIR / name


def _share(holds: int, n: int) -> str:
    if not n:
        return "-"
    lo, hi = wilson_interval(holds, n)
    return f"{holds}/{n}, {100 * holds / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"


def _per_draw(table: pd.DataFrame, label: str) -> pd.DataFrame:
    """sample -> (holds, stopped, parameter values) of one run label.

    A draw holds when the run finished (status ok or targets_missed, not
    stopped) and every target it judged held: the same rule for the tuning's
    tables and the sweeps' (each collected ``targets_judged[T].meets_target``).
    """
    rows = table[table["run"] == label].set_index("sample")
    judged = [c for c in rows.columns if c.startswith("m:targets_judged[") and c.endswith("].meets_target")
              and rows[c].notna().any()]
    meets = rows[judged].apply(pd.to_numeric, errors="coerce")
    finished = rows["status"].isin(["ok", "targets_missed"])
    holds = finished & (meets > 0.5).all(axis=1) & bool(judged)
    out = pd.DataFrame({"holds": holds, "stopped": rows["status"] == "stopped"})
    return out.join(rows[[c for c in rows.columns if c.startswith("p:")]])


def held_out_table(held: pd.DataFrame) -> tuple[dict, list[str]]:
    """design -> {task: per-draw frame} on the tuning's held-out samples (``held``: its held-out results.csv),
    and the problems met (a design whose draws are not the held-out draws is left out, said)."""
    tuned = {task: _per_draw(held, f"{task}@c0") for task, _ in TASKS}
    samples = sorted(set(tuned["heavy"].index) & set(tuned["deck"].index))
    designs, problems = {"tuned weights": tuned}, []
    for name, (sweep, heavy, deck) in DESIGNS.items():
        path = committed_sweep_dir(sweep) / RESULTS_CSV
        if not path.is_file():
            problems.append(f"{name}: no committed `{sweep}` results")
            continue
        table = pd.read_csv(path)
        frames = {"heavy": _per_draw(table, heavy), "deck": _per_draw(table, deck)}
        missing = [s for s in samples if any(s not in frames[t].index for t, _ in TASKS)]
        if missing:
            problems.append(f"{name}: `{sweep}` has not run held-out draws {missing[:5]}"
                            + (" ..." if len(missing) > 5 else ""))
            continue
        columns = [c for c in tuned["heavy"].columns if c.startswith("p:") and c in frames["heavy"].columns]
        ours = tuned["heavy"].loc[samples, columns].to_numpy(dtype=float)
        theirs = frames["heavy"].loc[samples, columns].to_numpy(dtype=float)
        if not columns or not np.allclose(ours, theirs, rtol=0, atol=VALUE_TOLERANCE):
            problems.append(f"{name}: `{sweep}`'s draws are not the tuning's held-out draws (their parameter values "
                            "differ): not compared")
            continue
        designs[name] = frames
    return {name: {t: f.loc[samples] for t, f in frames.items()} for name, frames in designs.items()}, problems


def _both(frames: dict) -> pd.Series:
    return frames["heavy"]["holds"] & frames["deck"]["holds"]


def _paired(a: pd.Series, b: pd.Series) -> tuple[int, int, float]:
    only_a, only_b = int((a & ~b).sum()), int((b & ~a).sum())
    p = float(binomtest(only_a, only_a + only_b, 0.5).pvalue) if only_a + only_b else 1.0
    return only_a, only_b, p


def write_tuning_section(doc: Document, out_dir: Path) -> dict:
    """Adds the page's section; returns its summary for summary.json."""
    doc.heading(2, "Beyond the thesis: gains that hold")
    directory = committed_tuning_dir()
    if not (directory / RESULT_FILE).is_file() or not (directory / HELD_OUT_STAGE / RESULTS_CSV).is_file():
        doc.para(f"No committed result of the `{TUNING}` tuning in this installation (`shipcrane gains tune {TUNING}` "
                 "runs it; docs/tuning.md).")
        return {"name": TUNING, "status": "not committed"}
    result = json.loads((directory / RESULT_FILE).read_text())
    p = result["provenance"]
    doc.para(
        "The thesis's gains miss Table 4.1 on the heavy task by a tracking lag that comes from Eq. 2.11's set-point "
        "weighting of the derivative (KD1 < KD2). With KD1 = KD2 the same tables meet every Table 4.1 target on the exact "
        "model (docs/model.md, \"Set-point weight 1\"). What that costs on the exact model (overshoot, actuator "
        "peaks and rates, a noisy joystick, the estimators' feed-through loop gain) is in each study page's table "
        "\"What each design costs\". This page asks which gains hold under model error. "
        f"`shipcrane gains tune {p['spec'].removesuffix('.yaml')}` searched Eq. 2.11's set-point weight b "
        "(KD1 = b KD2) for joints 1-3 and for joints 4-6 on "
        f"{p['search_draws']['samples']} search draws (seed {p['search_draws']['seed']}) of "
        f"`model-based-robustness`'s errors, with {p['runs']} runs on the engine. It then ran the result on "
        f"{p['held_out_draws']['samples']} held-out draws that the search never saw: seed "
        f"{p['held_out_draws']['seed']}'s first draws, the ones that the thesis design, the model-based variant "
        "and KD1 = KD2 ran in the committed sweeps. Spec: `shipcrane_drake/data/tunings/"
        f"{p['spec']}`; how the search works: docs/tuning.md.")
    summary = {"name": TUNING, "outcome": result["outcome"], "runs": p["runs"]}
    if result["outcome"] != "tuned":
        doc.para(f"**No candidate met every hard constraint**: see the committed `tune.md` "
                 f"(`shipcrane_drake/data/tunings/results/{TUNING}/tune.md`).")
        return summary
    table = pd.read_csv(directory / HELD_OUT_STAGE / RESULTS_CSV)
    designs, problems = held_out_table(table)
    n = len(next(iter(designs.values()))["heavy"])
    rows = []
    for name, frames in designs.items():
        both = _both(frames)
        stops = int((frames["heavy"]["stopped"] | frames["deck"]["stopped"]).sum())
        rows.append([name] + [_share(int(frames[t]["holds"].sum()), n) for t, _ in TASKS]
                    + [_share(int(both.sum()), n), str(stops)])
    doc.heading(3, f"P(every target holds) on the {n} held-out draws")
    doc.table(["design", TASKS[0][1], TASKS[1][1], "both tasks", "draws with a runaway stop"], rows)
    tuned_both = _both(designs["tuned weights"])
    lines = []
    for name, frames in designs.items():
        if name == "tuned weights":
            continue
        only_tuned, only_other, pvalue = _paired(tuned_both, _both(frames))
        lines.append(f"tuned weights against the {name}: only the tuned weights hold on {only_tuned} draws, only the "
                     f"{name} on {only_other} (McNemar's exact p = {pvalue:.3g})")
    doc.bullets(lines + [f"not compared: {x}" for x in problems])
    best = result["best"]
    search = best["search"]
    doc.para(f"The search's own P and the held-out P side by side: {_share(search['holding'], search['draws'])} on "
             f"the {search['draws']} search draws, {_share(int(tuned_both.sum()), n)} on the held-out ones. With so "
             "few search draws, the search's P is a coarse guide, and the held-out P is the one to quote.")
    doc.heading(3, "The tuned tables")
    values = ", ".join(f"`{k}` = {v:.3f}" for k, v in best["values"].items())
    doc.para(f"Tuned: {values} (the thesis's tables: b = KD1/KD2 = 0.36-0.39 in Table B.1 and 0.56-0.59 in Table "
             "B.2; KD1 = KD2 is b = 1). KD1 multiplies only q_desired, so every loop margin is the thesis "
             "design's own: the margin floor held by construction.")
    for entry in result["schedule"]:
        g, m, base = entry["gains"], entry["margins"], entry["base_margins"]
        doc.table([f"{entry['payload']} payload: joint", "Kp", "KI", "KD1 (tuned)", "KD1 (thesis)", "KD2",
                   "phase margin, deg (thesis)", "gain margin (thesis)"],
                  [[str(j + 1), f"{g['kp'][j]:.4g}", f"{g['ki'][j]:.4g}", f"{g['kd1'][j]:.4g}",
                    f"{entry['base_gains']['kd1'][j]:.4g}", f"{g['kd2'][j]:.4g}",
                    f"{m['phase_deg'][j]:.1f} ({base['phase_deg'][j]:.1f})",
                    f"{m['gain_margin'][j]} ({base['gain_margin'][j]})"] for j in range(len(g["kp"]))])
    held = result["held_out"]["tuned"]
    stops = table[table["status"] == "stopped"].sort_values("sample")
    why = "; ".join(f"draw {int(r['sample'])}, {str(r['run']).split('@')[0]} task: {r['error']}"
                    for _, r in stops.iterrows())
    doc.heading(3, "What the tuned gains give up")
    doc.bullets([
        f"runaway stops on the held-out draws: {held['runaway_stops']} of {held['draws']}"
        + (f" ({why})" if why else ""),
        f"largest actuator command on the held-out draws that ran to the end: {100 * held['actuator_peak']:.0f} % of "
        "its limit",
        f"largest Friedland-Park feed-through loop gain on those draws: {held['loop_gain_peak']:.2f} (the spec's "
        f"bound: {p['constraints']['loop_gain_below']:g}; 1 is where the loop grows)",
        "a larger b passes more of a noisy operator's command to the actuators (KD1 multiplies the desired "
        "velocity): the heavy study page's joystick-noise rows measure it for b = 1",
    ])
    summary.update({"held_out_draws": n, "designs": {r[0]: r[1:] for r in rows}, "values": best["values"],
                    "problems": problems})
    return summary

