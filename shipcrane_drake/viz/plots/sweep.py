"""Figures of a finished sweep, from a :class:`~shipcrane_drake.sweeps.statistics.SweepAnalysis`.

``save_sweep_figures(analysis, out_dir)`` writes, for every metric of the sweep:

* ``hist_<metric>.png``: its distribution over the points that ran. A metric
  of a few values (:func:`discrete_levels`: a target's 0/1, booleans, up to
  :data:`MAX_LEVELS` integers) is a bar chart of the count of each value per
  run label, each bar labelled with its value ("holds"/"misses" for a 0/1),
  count and percentage (:func:`figure_counts`; a target counts a stopped
  point as a miss, as sweep.md's P(holds) does); any other metric is one
  histogram per run label on shared bins, the p5/p50/p95 marked;
* ``sensitivity_<metric>.png``: its sensitivity to each parameter, one panel
  per run label that has one (no figure if none has): Sobol' S1 and ST with
  their confidence-interval bars, or Morris mu* (with its interval) and
  sigma, when the design is SALib's and the indices could be computed; else
  the standardized regression coefficients, titled with the fit's R^2;
* ``scatter_<metric>.png`` (if any point has values to plot): the metric
  against the two strongest parameters
  (:meth:`SweepAnalysis.strongest_parameters`), coloured by run label; a
  log-uniform parameter on a log axis, a choice parameter at its level's index.

Titles and axes carry the metric's unit from its name (``_m`` metres,
``_deg`` degrees, a target "1 = holds"). Built on ``matplotlib.figure.Figure``
(no pyplot state; PNG through Agg), like the other figure modules.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from shipcrane_drake.sweeps.statistics import RAN, SweepAnalysis, level_text, metric_label, slug
from shipcrane_drake.viz.plots.figure_parts import VARIANT_COLORS, legend_outside, new_figure, save

__all__ = ["save_sweep_figures", "figure_names", "discrete_levels", "distribution_kind", "figure_counts",
           "figure_distribution"]

_BINS = 30
MAX_LEVELS = 8
"""A metric whose values are at most this many integers is drawn as bars of counts, not a histogram."""
_LEVEL_COLORS = {1.0: "tab:green", 0.0: "tab:red"}


def figure_names(metric: str) -> dict:
    """kind ("hist", "sensitivity", "scatter") -> the PNG file name of ``metric``'s figure."""
    return {kind: f"{kind}_{slug(metric)}.png" for kind in ("hist", "sensitivity", "scatter")}


def _color(k: int) -> str:
    return VARIANT_COLORS[k % len(VARIANT_COLORS)]


def _ran(analysis: SweepAnalysis, run: str):
    table = analysis.results
    return table[(table["run"] == run) & table["status"].isin(RAN)]


def _label(analysis: SweepAnalysis, metric: str) -> str:
    return metric_label(metric, boolean=metric in analysis.targets)


def discrete_levels(values, max_levels: int = MAX_LEVELS):
    """The values a metric takes, sorted, if it is drawn as bars of counts; else None.

    Bars for booleans and for at most ``max_levels`` distinct integers (a
    histogram of a 0/1 variable is two spikes at the ends of 30 empty bins).
    A 0/1 subset ({0}, {1}) gives both levels 0 and 1, so a target that every
    point meets still shows its 0 misses. NaN values are ignored; None when
    no value is left or any value is not an integer.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    v = v[np.isfinite(v)]
    if not v.size or np.any(v != np.round(v)):
        return None
    levels = np.unique(v)
    if levels.size > max_levels:
        return None
    if set(levels.tolist()) <= {0.0, 1.0}:
        return [0.0, 1.0]
    return [float(level) for level in levels]


def distribution_kind(values, boolean: bool = False) -> str:
    """"bars" (counts of each value, :func:`figure_counts`) or "histogram" for a metric's values;
    ``boolean`` (a target, 1 = holds) is always "bars"."""
    return "bars" if boolean or discrete_levels(values) is not None else "histogram"


def level_name(value: float, boolean: bool) -> str:
    """A bar's name: "holds"/"misses" for a target's 1/0, else the integer."""
    if boolean and value in (0.0, 1.0):
        return "holds" if value == 1.0 else "misses"
    return f"{value:g}"


def level_counts(analysis: SweepAnalysis, run: str, metric: str, levels) -> tuple[list, int, int]:
    """(count per level, points counted, stopped points counted as misses) of ``metric`` on ``run``.

    A target counts as sweep.md's P(holds) does
    (:func:`~shipcrane_drake.sweeps.statistics.target_probability`): the points
    judged, a stopped one as a miss. Any other metric counts its finite values.
    """
    probability = analysis.target_probabilities.get(run, {}).get(metric)
    levels = [float(level) for level in levels]
    if probability is not None and sorted(levels) == [0.0, 1.0]:
        counts = {1.0: probability.holds, 0.0: probability.n - probability.holds}
        return [counts[level] for level in levels], probability.n, probability.stopped
    v = _ran(analysis, run)[f"m:{metric}"].to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    return [int(np.sum(v == level)) for level in levels], int(v.size), 0


def figure_counts(analysis: SweepAnalysis, metric: str, levels=None) -> Figure:
    """A metric of a few values as bars of counts: one horizontal bar per run label that has a value
    (a target: that it judges), split into one segment per value, labelled on its right
    "holds 51 (25.5 %) | misses 149 (74.5 %)" of the points counted (:func:`level_counts`);
    ``levels`` default :func:`discrete_levels` of every run's values (a target's: holds, misses)."""
    boolean = _is_boolean(analysis, metric)
    column = f"m:{metric}"
    if levels is None:
        every = np.concatenate([_ran(analysis, run)[column].to_numpy(dtype=float) for run in analysis.run_labels]
                               or [np.zeros(0)])
        levels = discrete_levels(every) or ([0.0, 1.0] if boolean else [])
    levels = [float(level) for level in levels]
    if set(levels) <= {0.0, 1.0}:
        levels = sorted(levels, reverse=True)  # holds (1) first
    rows = []
    for run in analysis.run_labels:
        counts, n, stopped = level_counts(analysis, run, metric, levels)
        if n:
            rows.append((run, counts, n, stopped))
    fig = new_figure(10, 1.5 + 0.42 * max(len(rows), 1))
    axes = fig.add_subplot()
    names = [level_name(level, boolean) for level in levels]
    colors = [_LEVEL_COLORS.get(level, _color(k)) if set(levels) <= {0.0, 1.0} else _color(k)
              for k, level in enumerate(levels)]
    for r, (run, counts, n, stopped) in enumerate(rows):
        left = 0
        for k, count in enumerate(counts):
            axes.barh(r, count, left=left, height=0.7, color=colors[k], edgecolor="white", lw=0.5,
                      label=names[k] if r == 0 else None)
            left += count
        text = " | ".join(f"{name} {count} ({100 * count / n:.1f} %"
                          + (f", {stopped} stopped" if stopped and name == "misses" else "") + ")"
                          for name, count in zip(names, counts))
        axes.text(n, r, f"  {text}", va="center", ha="left", fontsize=8)
    if rows:
        axes.set_yticks(range(len(rows)), [row[0] for row in rows], fontsize=8)
        axes.set_ylim(len(rows) - 0.5, -0.5)
        axes.set_xlim(0, max(row[2] for row in rows) * 2.0)  # room for the labels right of the bars
        fig.legend(loc="outside lower center", ncols=len(levels), fontsize=8)
    else:
        axes.text(0.5, 0.5, "no point has a value", ha="center", va="center", transform=axes.transAxes)
        axes.set_yticks([])
    axes.set_xlabel("points")
    judged = len(rows) < len(analysis.run_labels)
    note = (" (run labels it does not judge left out)" if boolean else " (run labels without a value left out)") \
        if judged else ""
    if boolean and any(row[3] for row in rows):
        note += "; a stopped point counts as a miss"
    fig.suptitle(f"{_label(analysis, metric)}: points per value{note}", fontsize=10)
    return fig


def _is_boolean(analysis: SweepAnalysis, metric: str) -> bool:
    """A target of the sweep, or a metric named like one (``meets_targets``, ``...meets_target``): 1 = holds."""
    return metric in analysis.targets or metric.split(".")[-1].startswith("meets")


def figure_distribution(analysis: SweepAnalysis, metric: str) -> Figure:
    """``metric``'s distribution figure: bars of counts for a few values (:func:`distribution_kind`), else
    the histogram."""
    values = np.concatenate([_ran(analysis, run)[f"m:{metric}"].to_numpy(dtype=float)
                             for run in analysis.run_labels] or [np.zeros(0)])
    if distribution_kind(values, boolean=_is_boolean(analysis, metric)) == "bars":
        return figure_counts(analysis, metric)
    return figure_histogram(analysis, metric)


def figure_histogram(analysis: SweepAnalysis, metric: str) -> Figure:
    fig = new_figure(9, 4.8)
    axes = fig.add_subplot()
    column = f"m:{metric}"
    values = {run: _ran(analysis, run)[column].to_numpy(dtype=float) for run in analysis.run_labels}
    values = {run: v[np.isfinite(v)] for run, v in values.items()}
    every = np.concatenate([v for v in values.values()] or [np.zeros(0)])
    if every.size:
        low, high = float(every.min()), float(every.max())
        bins = np.linspace(low, high if high > low else low + 1.0, _BINS + 1)
        for k, (run, data) in enumerate(values.items()):
            if not data.size:
                continue
            summary = analysis.distributions[run][metric]
            axes.hist(data, bins=bins, histtype="stepfilled", alpha=0.35, color=_color(k),
                      label=f"{run}: n {summary.n}, median {summary.p50:.4g}, p95 {summary.p95:.4g}")
            axes.hist(data, bins=bins, histtype="step", color=_color(k), lw=1.2)
            for value, style in ((summary.p5, ":"), (summary.p50, "--"), (summary.p95, ":")):
                axes.axvline(value, color=_color(k), ls=style, lw=1.0)
        legend_outside(axes)
    else:
        axes.text(0.5, 0.5, "no point has a value", ha="center", va="center", transform=axes.transAxes)
    axes.set_xlabel(_label(analysis, metric))
    axes.set_ylabel("points")
    fig.suptitle(f"Distribution of {_label(analysis, metric)} (dashed: median; dotted: p5, p95)", fontsize=10)
    return fig


def _bars(axes, names, series, colors):
    """Grouped horizontal bars: series = [(label, values, errors or None)]."""
    y = np.arange(len(names))
    height = 0.8 / max(len(series), 1)
    for k, (label, values, errors) in enumerate(series):
        offsets = y - 0.4 + height * (k + 0.5)
        axes.barh(offsets, values, height=height, color=colors[k], label=label,
                  xerr=errors, error_kw={"ecolor": "0.2", "capsize": 2, "lw": 0.8})
    axes.set_yticks(y, names, fontsize=8)
    axes.invert_yaxis()
    axes.axvline(0, color="0.3", lw=0.8)


def _sensitivity_panel(axes, analysis: SweepAnalysis, run: str, metric: str) -> None:
    indices = analysis.indices.get(run, {}).get(metric)
    if indices is not None and not indices.error:
        v = indices.values
        if indices.method == "sobol":
            series = [("S1 (first order)", v["S1"], v["S1_conf"]), ("ST (total)", v["ST"], v["ST_conf"])]
            title = f"{run}: Sobol' indices, {int(100 * 0.95)} % intervals"
        else:
            series = [("mu* (mean |effect|)", v["mu_star"], v["mu_star_conf"]), ("sigma (interaction, non-linearity)",
                                                                              v["sigma"], None)]
            title = f"{run}: Morris elementary effects"
        _bars(axes, indices.names, series, ("tab:blue", "tab:orange"))
        axes.set_xlabel("index (share of the variance)" if indices.method == "sobol" else
                        f"{metric_label(metric)} per step across a parameter's range")
    else:
        regression = analysis.regressions[run][metric]
        if regression.error:
            axes.text(0.5, 0.5, regression.error, ha="center", va="center", wrap=True, fontsize=8,
                      transform=axes.transAxes)
            axes.set_yticks([])
            title = f"{run}: no regression"
        else:
            names = sorted(regression.coefficients, key=lambda c: -abs(regression.coefficients[c]))
            _bars(axes, names, [("SRC", [regression.coefficients[c] for c in names], None)], ("tab:blue",))
            axes.set_xlabel("SRC = b std(x) / std(y)")
            quality = "" if regression.explains else ": a linear fit does not explain it"
            title = f"{run}: standardized regression coefficients, R^2 {regression.r2:.2f}{quality}"
        if indices is not None:
            title += " (SALib indices: see sweep.md)"
    axes.set_title(title, fontsize=9)
    if axes.get_legend_handles_labels()[0]:
        legend_outside(axes)


def _has_sensitivity(analysis: SweepAnalysis, run: str, metric: str) -> bool:
    """Run label ``run`` has indices or a regression of ``metric`` to draw (sweep.md gives the reason if not)."""
    indices = analysis.indices.get(run, {}).get(metric)
    regression = analysis.regressions.get(run, {}).get(metric)
    return (indices is not None and not indices.error) or (regression is not None and not regression.error)


def figure_sensitivity(analysis: SweepAnalysis, metric: str) -> Figure | None:
    """One panel per run label that has something to show; None if none has (e.g. a sweep of seeds only)."""
    runs = [run for run in analysis.run_labels if _has_sensitivity(analysis, run, metric)]
    if not runs:
        return None
    fig = new_figure(10, 1.2 + 0.35 * max(len(analysis.parameters), 2) * len(runs) + 0.6 * len(runs))
    for k, run in enumerate(runs):
        _sensitivity_panel(fig.add_subplot(len(runs), 1, k + 1), analysis, run, metric)
    fig.suptitle(f"Sensitivity of {_label(analysis, metric)} to the parameters", fontsize=10)
    return fig


def _parameter_axis(analysis: SweepAnalysis, name: str, values):
    """(x values to plot, tick labels or None, log axis) of parameter ``name``."""
    parameter = next((p for p in analysis.parameters if p["name"] == name), {})
    numbers = np.asarray([_number(v) for v in values], dtype=float)
    if parameter.get("distribution") == "choice" or not np.all(np.isfinite(numbers)):
        listed = parameter.get("values") or sorted({str(v) for v in values})
        # a level is matched by value: the table reads 1 where the spec's list says 1.0
        index = {level_text(level): k for k, level in enumerate(listed)}
        x = np.asarray([index.get(level_text(v), np.nan) for v in values], dtype=float)
        return x, [str(level) for level in listed], False
    return numbers, None, parameter.get("distribution") == "log_uniform"


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def figure_scatter(analysis: SweepAnalysis, metric: str) -> Figure | None:
    """None if no point has both the metric and a parameter value to plot."""
    names = analysis.strongest_parameters(metric, 2) or [p["name"] for p in analysis.parameters[:2]]
    fig = new_figure(10, 4.6)
    plotted = False
    panels = fig.subplots(1, max(len(names), 1), squeeze=False)[0]
    for axes, name in zip(panels, names):
        parameter = next((p for p in analysis.parameters if p["name"] == name), {})
        levels, log = None, False
        for k, run in enumerate(analysis.run_labels):
            if name in analysis.inert_parameters(run):  # it cannot act on this run: no dots against it
                continue
            rows = _ran(analysis, run)
            x, levels, log = _parameter_axis(analysis, name, rows[f"p:{name}"].tolist())
            y = rows[f"m:{metric}"].to_numpy(dtype=float)
            stopped = (rows["status"] == "stopped").to_numpy()
            plotted = plotted or bool(np.any(np.isfinite(x) & np.isfinite(y)))
            axes.scatter(x[~stopped], y[~stopped], s=10, alpha=0.6, color=_color(k), label=run)
            if stopped.any():
                axes.scatter(x[stopped], y[stopped], s=22, marker="x", color=_color(k), label=f"{run}: stopped")
        if levels is not None:
            axes.set_xticks(range(len(levels)), levels, fontsize=8)
        if log:
            axes.set_xscale("log")
        unit = parameter.get("unit")
        axes.set_xlabel(f"{name} ({unit})" if unit and unit != "-" else name)
        axes.set_ylabel(_label(analysis, metric))
    if not plotted:
        return None
    # one legend for every panel: a run left out of the last panel (a factor that cannot act on it) is still named
    entries = {}
    for axes in panels:
        for handle, label in zip(*axes.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    if entries:
        legend_outside(panels[-1], handles=list(entries.values()), labels=list(entries))
    fig.suptitle(f"{_label(analysis, metric)} against its strongest parameters", fontsize=10)
    return fig


def save_sweep_figures(analysis: SweepAnalysis, out_dir: Path, metrics=None) -> dict:
    """Writes the figures of every metric (or only of ``metrics``) into ``out_dir``; returns metric -> {kind: path}.

    A figure that would show nothing is not drawn: the sensitivity figure
    when no run label has indices or a regression (sweep.md says why, label
    by label), the scatter when no point has a value to plot. A name in
    ``metrics`` that the sweep did not record raises ValueError naming it.
    """
    if metrics is not None:
        unknown = [m for m in metrics if m not in analysis.metrics]
        if unknown:
            raise ValueError(f"metrics: {unknown} not recorded by this sweep (it recorded {analysis.metrics})")
    written = {}
    for metric in analysis.metrics if metrics is None else list(metrics):
        names = figure_names(metric)
        written[metric] = {"hist": save(figure_distribution(analysis, metric), out_dir, names["hist"])}
        figures = {"sensitivity": figure_sensitivity(analysis, metric),
                   "scatter": figure_scatter(analysis, metric) if analysis.parameters else None}
        for kind, fig in figures.items():
            if fig is not None:
                written[metric][kind] = save(fig, out_dir, names[kind])
    return written
