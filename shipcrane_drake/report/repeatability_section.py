"""The report's section on the repeatability test over draws of its 25 moves (Sec. 4.3.4, Table 4.5).

The thesis gives the 25 random moves' statistics (8.6 cm mean departure,
5 cm/s peak speed, 2 s of settling), not the moves themselves, so the
bundled scenario's ``repeatability.seed`` picks one arbitrary draw of their
directions and distances (``scenarios/generators.py``). A single run's mean
final error is one sample of a distribution over draws. The committed sweep
``repeatability-draws`` (``data/sweeps/repeatability-draws.yaml``) runs the
test on a grid of seeds, with and without friction compensation, with the
default reading of every other unknown. This section reads it (never runs
it) and gives:

* the distribution of the mean final error over the draws (median, range),
  the share of draws meeting Table 4.5's target (mean < 3 mm) with its Wilson
  95 % interval, the same without compensation, and the ratio of the two
  per draw;
* where the default draw (the scenario's seed) falls in it, and why
  (:data:`DEFAULT_DRAW_CAUSE`, measured on the default run's logs);
* a strip figure of every draw's mean final error.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.report.committed_sweeps import copy_and_analyse, not_committed_sentence
from shipcrane_drake.report.document import Document
from shipcrane_drake.sweeps.statistics import RAN, wilson_interval
from shipcrane_drake.viz.plots.figure_parts import legend_outside, new_figure, save

SWEEP = "repeatability-draws"
COMPENSATED = "compensated"  # the sweep's run labels
UNCOMPENSATED = "no-compensation"
SEED = "p:repeatability_seed"
MEAN = "m:mean_final_error_m"
MAX = "m:max_final_error_m"
MEETS = "m:meets_repeatability_target"
FIGURE = "draws_mean_final_error.png"
# Measured on the default draw's run (``shipcrane run repeatability``; its metrics.json and timeseries.npz):
# why its mean final error sits where it does in the distribution. Kept as one sentence.
DEFAULT_DRAW_CAUSE = (
    "No single move makes it (its worst, move 20, the shortest at 4.6 cm, ends 4.44 mm off; without it the mean is "
    "3.31 mm): in every move the return overshoots the start by 7-11 mm and joints 1-3 are still moving (the "
    "end effector at 3-10 mm/s) when the 2 s of settling end; how far off they end is decided by the operator's "
    "ramp fraction, an unknown (docs/model.md): the same draw with `--set plant_assumptions.ramp_fraction=0.5` "
    "instead of the default 0.25 gives 1.43 mm.")


def default_seed() -> int:
    """The bundled repeatability scenario's seed: the draw that ``shipcrane run repeatability`` and the report run."""
    # deferred: loading a scenario loads pydrake (seconds); reading the committed tables does not need it
    from shipcrane_drake.scenarios.scenario import load_scenario

    return int(load_scenario("repeatability").repeatability.seed)


def draws(results: pd.DataFrame) -> pd.DataFrame:
    """One row per seed: mean and max final error with and without compensation (NaN: not run or failed),
    whether the compensated mean meets the target, and the ratio of the means (without / with)."""
    ran = results[results["status"].isin(RAN)]
    seeds = sorted({int(float(v)) for v in results[SEED]})
    table = pd.DataFrame(index=pd.Index(seeds, name="seed"))
    for label, prefix in ((COMPENSATED, "comp"), (UNCOMPENSATED, "nocomp")):
        rows = ran[ran["run"] == label]
        rows = rows.set_index(rows[SEED].map(lambda v: int(float(v))))
        table[f"{prefix}_mean_m"] = pd.to_numeric(rows[MEAN], errors="coerce").reindex(seeds).astype(float)
        table[f"{prefix}_max_m"] = pd.to_numeric(rows[MAX], errors="coerce").reindex(seeds).astype(float)
        meets = pd.to_numeric(rows[MEETS], errors="coerce").reindex(seeds)
        table[f"{prefix}_meets"] = (meets > 0.5).to_numpy(dtype=bool)
        table[f"{prefix}_stopped"] = (rows["status"] == "stopped").reindex(seeds).fillna(False).to_numpy(dtype=bool)
    table["ratio"] = table["nocomp_mean_m"] / table["comp_mean_m"]
    return table


def distribution(means: pd.Series, meets: pd.Series, stopped: pd.Series) -> dict:
    """Median, range and P(mean meets the target) with its Wilson 95 % interval, over the draws that ran.

    A stopped run counts as a draw that misses the target; its partial mean is left out of the median and range.
    """
    stopped = stopped.reindex(means.index, fill_value=False).astype(bool)
    meets = meets.reindex(means.index, fill_value=False).astype(bool)
    finite = means[np.isfinite(means) & ~stopped]
    judged = np.isfinite(means) | stopped
    holds = int((meets & ~stopped & judged).sum())
    n = int(judged.sum())
    low, high = wilson_interval(holds, n)
    return {"n": n, "median_m": float(np.median(finite)) if len(finite) else math.nan,
            "min_m": float(finite.min()) if len(finite) else math.nan,
            "max_m": float(finite.max()) if len(finite) else math.nan,
            "holds": holds, "probability": holds / n if n else math.nan, "low": low, "high": high}


def rank_of(value: float, values) -> tuple[int, int]:
    """(how many of ``values`` are larger than ``value``, how many values): 0 = the largest."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return int(np.sum(v > value)), int(v.size)


def _mm(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{1000 * value:.2f} mm"


def _share(d: dict) -> str:
    if not d["n"]:
        return "-"
    return f"{d['holds']}/{d['n']}, {100 * d['probability']:.0f} % [{100 * d['low']:.0f}, {100 * d['high']:.0f}]"


def _ordinal(k: int) -> str:
    return {0: "the largest", 1: "the second largest", 2: "the third largest"}.get(k, f"number {k + 1} from the top")


def figure_draws(table: pd.DataFrame, seed: int, target_m: float, thesis: dict):
    """Every draw's mean final error, with and without compensation, the default draw marked; the target and
    the thesis's means as lines."""
    fig = new_figure(9, 4.6)
    panels = fig.subplots(2, 1)
    for axes, prefix, title, thesis_m, colour in (
            (panels[0], "comp", "with friction compensation (25 moves)", thesis["comp"], "tab:blue"),
            (panels[1], "nocomp", "without (the first 15 moves)", thesis["nocomp"], "tab:orange")):
        values = table[f"{prefix}_mean_m"]
        values = values[np.isfinite(values)]
        others = values[values.index != seed]
        jitter = np.linspace(-0.15, 0.15, len(others)) if len(others) > 1 else np.zeros(len(others))
        axes.scatter(1000 * others.to_numpy(), jitter, color=colour, alpha=0.7, label="a draw of the moves")
        if seed in values.index:
            axes.scatter([1000 * values[seed]], [0.0], marker="D", s=70, facecolor="none", edgecolor="black",
                         linewidth=1.5, label=f"the default draw (seed {seed})")
        axes.axvline(1000 * thesis_m, color="0.3", ls="--", lw=1, label=f"thesis {1000 * thesis_m:.1f} mm")
        if prefix == "comp":
            axes.axvline(1000 * target_m, color="crimson", lw=1.2, label=f"target < {1000 * target_m:g} mm")
        axes.set_ylim(-0.6, 0.6)
        axes.set_yticks([])
        axes.set_xlabel("mean final error over the moves (mm)")
        axes.set_title(title, fontsize=10)
        legend_outside(axes, fontsize=7)
    fig.suptitle(f"Table 4.5 over {len(table)} draws of the random moves", fontsize=11)
    return fig


def write_repeatability_draws_section(doc: Document, out_dir: Path, figures: bool = True) -> dict:
    """Adds the section; returns its summary for summary.json. ``figures=False``: no figures (the sweep's
    sweep.md without its figures, and no strip figure)."""
    doc.heading(2, "Repeatability over draws of the 25 moves (Table 4.5)")
    copied = copy_and_analyse(out_dir, SWEEP, figures)
    if copied is None:
        doc.para(not_committed_sentence(SWEEP))
        return {"name": SWEEP, "status": "not committed"}
    analysis, document = copied
    data = thesis_results()
    target_m = data.targets["repeatability_mean"].translational_m
    thesis = data.results["repeatability"]
    table = draws(analysis.results)
    seed = default_seed()
    comp = distribution(table["comp_mean_m"], table["comp_meets"], table["comp_stopped"])
    nocomp = distribution(table["nocomp_mean_m"], table["nocomp_meets"], table["nocomp_stopped"])
    ratios = table["ratio"][np.isfinite(table["ratio"]) & ~table["comp_stopped"] & ~table["nocomp_stopped"]]
    ratio = {"n": int(ratios.size), "median": float(np.median(ratios)) if ratios.size else math.nan,
             "min": float(ratios.min()) if ratios.size else math.nan,
             "max": float(ratios.max()) if ratios.size else math.nan}
    doc.para(
        "Sec. 4.3.4 gives the 25 random moves' statistics (8.6 cm mean departure, 5 cm/s peak speed, 2 s of "
        "settling), not the moves, so one run's mean final error depends on an arbitrary draw of their "
        f"directions and distances (`repeatability.seed`, {seed} in the bundled scenario). The committed sweep "
        f"`{SWEEP}` runs Table 4.5's test on {len(table)} draws, with and without friction compensation, with the "
        "default reading of every other unknown (`shipcrane_drake/data/sweeps/repeatability-draws.yaml`); the "
        f"target is judged on the distribution. Full analysis: [{SWEEP}/sweep.md]({SWEEP}/{document.name}).")
    doc.table(
        ["result (Table 4.5)", "thesis", "median over the draws", "range", "draws with mean < 3 mm (Wilson 95 %)"],
        [["mean final error, with compensation", _mm(thesis.mean_final_error_m), _mm(comp["median_m"]),
          f"{_mm(comp['min_m'])} - {_mm(comp['max_m'])}", _share(comp)],
         ["mean final error, without (15 moves)", _mm(thesis.mean_final_error_uncompensated_m),
          _mm(nocomp["median_m"]), f"{_mm(nocomp['min_m'])} - {_mm(nocomp['max_m'])}", _share(nocomp)],
         ["without / with compensation, per draw",
          f"{thesis.mean_final_error_uncompensated_m / thesis.mean_final_error_m:.0f}x",
          "-" if not ratio["n"] else f"{ratio['median']:.1f}x",
          "-" if not ratio["n"] else f"{ratio['min']:.1f}x - {ratio['max']:.1f}x", "-"]])
    summary = {"name": SWEEP, "draws": int(len(table)), "default_seed": seed, "target_m": target_m,
               "compensated": comp, "no_compensation": nocomp, "ratio": ratio}
    if seed in table.index and math.isfinite(table.loc[seed, "comp_mean_m"]):
        value = float(table.loc[seed, "comp_mean_m"])
        above, n = rank_of(value, table["comp_mean_m"])
        others = table["comp_mean_m"].drop(index=seed)
        others = others[np.isfinite(others)]
        summary["default_draw"] = {"mean_m": value, "larger_draws": above, "of": n,
                                   "others_median_m": float(np.median(others)) if others.size else math.nan}
        doc.para(
            f"The default draw (seed {seed}) gives {_mm(value)}, {_ordinal(above)} of the {n} draws (the median of "
            f"the others: {_mm(summary['default_draw']['others_median_m'])})"
            + (f". {DEFAULT_DRAW_CAUSE}" if DEFAULT_DRAW_CAUSE else "."))
    if figures:
        path = save(figure_draws(table, seed, target_m, {"comp": thesis.mean_final_error_m,
                                                         "nocomp": thesis.mean_final_error_uncompensated_m}),
                    Path(out_dir) / SWEEP / "figures", FIGURE)
        doc.image(f"{SWEEP}/figures/{path.name}",
                  "Each draw's mean final error (a dot), the default draw (a diamond), Table 4.5's target and the "
                  "thesis's means")
    return summary
