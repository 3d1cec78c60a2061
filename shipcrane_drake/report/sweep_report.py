"""``shipcrane sweep analyse DIR``: the document of a finished sweep, ``DIR/sweep.md``, and its figures.

:func:`write_sweep_report` reads the sweep folder
(:func:`shipcrane_drake.sweeps.statistics.analyse_sweep`), writes the figures
into ``DIR/figures/`` (:mod:`shipcrane_drake.viz.plots.sweep`) and
``DIR/sweep.md`` (a :class:`~shipcrane_drake.report.document.Document`):

* what was swept: the spec, the design (kind, seed, rows), each parameter
  (scenario paths, distribution, bounds or values, unit, departs from the
  thesis), the run labels, the points by status and the runs per hour from
  the points' wall times, and the factors that cannot act on a run, with why
  (``SweepAnalysis.inert_parameters``: they are ranked for no such run);
* per run label: P(target holds) of each target with its Wilson 95 %
  interval (stopped points count as misses; failed ones are excluded and
  counted), and the distribution of every metric (n, mean, std, min, p5, p50,
  p95, max);
* per metric: the ranking of the factors in words (Sobol' ST / Morris mu*
  for SALib designs, else the standardized regression coefficients with the
  fit's R^2) and its three figures;
* with ``--pair A:B``: the two run labels compared draw by draw on their
  peak errors (``sweeps.paired``): wins, paired differences, the errors
  that eat B's advantage and where it stops being better; with
  ``--baseline OTHER``, A or B may be a run label of the sweep in OTHER that
  sampled the same draws (checked, ``sweeps.paired.with_baseline``);
* the failed and stopped points with their errors.

Written atomically (:func:`~shipcrane_drake.report.run_files.write_text`);
running it again replaces the document and the figures.
"""

from __future__ import annotations

from pathlib import Path

from shipcrane_drake.report.document import Document, is_finite
from shipcrane_drake.files import write_text
from shipcrane_drake.sweeps.paired import Baseline, PairedComparison, paired_comparison, with_baseline
from shipcrane_drake.sweeps.statistics import (
    LOW_R2,
    STATUSES,
    SweepAnalysis,
    analyse_sweep,
    is_categorical,
    metric_unit,
)
from shipcrane_drake.viz.plots.sweep import save_sweep_figures

SWEEP_MD = "sweep.md"
FIGURES_DIR = "figures"
TOP_FACTORS = 3  # the factors named in words per metric and run label
ERROR_CHARS = 300  # an error longer than this is cut in the table (the points' files have it whole)


def write_sweep_report(directory, pairs=(), figures: bool = True, analysis: SweepAnalysis | None = None,
                       baseline=None) -> Path:
    """Writes ``DIR/sweep.md`` and ``DIR/figures/*.png``; returns the document's path.

    ``pairs``: (A, B) run labels to compare draw by draw (``--pair A:B``);
    ValueError naming a label or metric the sweep does not have.
    ``baseline``: another sweep on the same draws (its folder or its
    :class:`SweepAnalysis`) whose run labels the pairs may name
    (``--baseline DIR``); ValueError when its draws differ.
    ``figures=False`` writes the document without its figures (a committed
    sweep's ~27 figures cost ~1 s each; a test of the tables needs none).
    ``analysis``: ``analyse_sweep(directory)`` if the caller has it already.
    """
    directory = Path(directory)
    analysis = analysis if analysis is not None else analyse_sweep(directory)
    if baseline is not None and not isinstance(baseline, SweepAnalysis):
        baseline = analyse_sweep(baseline)
    joined, record = (analysis, None) if baseline is None else with_baseline(analysis, baseline)
    if record is not None:  # name only the baseline's labels the pairs compare
        record.labels = [label for label in record.labels if any(label in pair for pair in pairs)]
    comparisons = paired_comparisons(joined, pairs)
    figures = save_sweep_figures(analysis, directory / FIGURES_DIR) if figures else {}
    path = directory / SWEEP_MD
    write_text(path, sweep_document(analysis, figures, comparisons, record).markdown())
    return path


PAIRED_METRICS = ("peak_translational_error_m", "peak_orientation_error_deg")


def paired_comparisons(analysis: SweepAnalysis, pairs) -> list[PairedComparison]:
    """Every pair on each of the sweep's peak-error metrics that both its labels measured."""
    out = []
    for a, b in pairs:
        for metric in analysis.metrics:
            if not metric.endswith(PAIRED_METRICS):
                continue
            comparison = paired_comparison(analysis, a, b, metric)
            if comparison.n:
                out.append(comparison)
    return out


def _in_unit(metric: str, value: float) -> str:
    if not is_finite(value):
        return "-"
    return f"{100 * value:+.2f} cm" if metric.endswith("_m") else f"{value:+.2f} deg"


def _crossing(c: PairedComparison, value: float) -> str:
    if not is_finite(c.intercept) or c.intercept <= 0:
        return "no crossing: the fit gives B no advantage at the exact model"
    if not is_finite(value):
        return "never: the errors do not shrink B's advantage"
    return f"{value:.2f}" + (" (beyond the bounds: extrapolated)" if value > 1 else "")


def _paired(doc: Document, comparisons: list[PairedComparison], baseline: Baseline | None = None) -> None:
    if not comparisons:
        return
    doc.heading(2, "Paired comparisons (the same draws)")
    if baseline is not None:
        doc.para(f"Run labels {', '.join(f'`{label}`' for label in baseline.labels)} are the sweep "
                 f"`{baseline.name}` (`{baseline.directory}`), on the {baseline.shared_samples} samples both sweeps "
                 "ran; every parameter value of those samples was checked equal in the two folders.")
    doc.para(
        "d = A - B per draw (positive: B better), on the draws where both finished; a runaway stop loses (a stop of A "
        "alone is a win of B). Magnitude of an error: |x - exact| over the largest its bounds allow (0: the exact "
        "model, 1: the sweep's worst). Fit: d = d0 + sum s_j m_j; s_j is how much of B's advantage error j takes "
        "across its bounds, and B stops being better at m_j = -d0 / s_j (that error alone) or at t* = -d0 / sum s_j "
        "(every error at the same magnitude). A linear fit extrapolated past 1 is a hint, not a measurement, and one "
        "with fewer than about three draws per error is loose: its d0 may even contradict the exact-model runs.")
    rows = []
    for c in comparisons:
        rows.append([f"{c.a} vs {c.b}", f"`{c.metric}`", f"{c.b_wins} / {c.decided}",
                     f"{100 * c.win_low:.0f}-{100 * c.win_high:.0f} %",
                     f"{c.a_stopped} / {c.b_stopped} / {c.both_stopped}",
                     f"{_in_unit(c.metric, c.median_difference)} [{_in_unit(c.metric, c.p5_difference)}, "
                     f"{_in_unit(c.metric, c.p95_difference)}]",
                     _in_unit(c.metric, c.intercept), "-" if not is_finite(c.r2) else f"{c.r2:.2f}",
                     _crossing(c, c.common_crossing)])
    doc.table(["A vs B", "metric", "B better / draws", "95 % interval", "stopped: A / B / both",
               "median d [p5, p95]", "fit d0", "fit R^2", "t*: every error together"], rows)
    bullets = []
    for c in comparisons:
        eaten = c.strongest()
        if eaten:
            bullets.append(f"{c.a} vs {c.b}, `{c.metric}`: the errors that take most of B's advantage: " + "; ".join(
                f"`{name}` ({_in_unit(c.metric, c.slopes[name])} across its bounds; B stops being better with it "
                f"alone at magnitude: {_crossing(c, c.crossings[name])})" for name in eaten) + ".")
    if bullets:
        doc.bullets(bullets)


def _g(value, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if is_finite(value) else "-"


def _percent(value) -> str:
    return f"{100 * value:.1f} %" if is_finite(value) else "-"


def _bounds(parameter: dict) -> str:
    kind = parameter.get("distribution")
    if kind in ("choice", "values"):
        return ", ".join(str(v) for v in parameter.get("values") or [])
    if kind == "normal":
        text = f"mean {_g(parameter.get('mean'))}, std {_g(parameter.get('std'))}"
        if parameter.get("low") is not None or parameter.get("high") is not None:
            text += f", truncated to [{_g(parameter.get('low'))}, {_g(parameter.get('high'))}]"
        return text
    return f"[{_g(parameter.get('low'))}, {_g(parameter.get('high'))}]"


def _design_text(analysis: SweepAnalysis) -> str:
    design = analysis.design
    kind = design.get("kind", "?")
    text = f"design **{kind}**, seed {design.get('seed', '-')}, {design.get('samples', '-')} design rows"
    if kind == "morris":
        text += f" ({design.get('trajectories', '-')} trajectories, {design.get('levels', '-')} levels)"
    return (text + f" x {len(analysis.run_labels)} run label(s) = {len(analysis.manifest.get('points') or [])} "
            "points planned")


def _what_was_swept(doc: Document, analysis: SweepAnalysis) -> None:
    doc.heading(2, "What was swept")
    manifest = analysis.manifest
    doc.para(f"Spec `{manifest.get('spec_name', '?')}` (sha256 `{str(manifest.get('spec_sha256', '-'))[:12]}`), "
             f"{_design_text(analysis)}. Results read from `{analysis.results_file}`.")
    doc.table(["parameter", "scenario paths", "distribution", "bounds / values", "unit", "departs from the thesis"],
              [[f"`{p['name']}`", ", ".join(f"`{x}`" for x in p.get("paths") or []), p.get("distribution", "-"),
                _bounds(p), p.get("unit") or "-", "yes" if p.get("departs_from_thesis") else "no"]
               for p in analysis.parameters])
    doc.table(["run label", "scenario", "variant"],
              [[r.get("label", "-"), r.get("scenario", "-"), r.get("variant", "-")]
               for r in manifest.get("runs") or []])
    statuses = list(STATUSES) + ["missing"]
    rows = [[run] + [str(analysis.status_counts[run][s]) for s in statuses] for run in analysis.run_labels]
    total = [sum(analysis.status_counts[run][s] for run in analysis.run_labels) for s in statuses]
    doc.table(["run label"] + statuses, rows + [["all"] + [str(t) for t in total]])
    rate = analysis.throughput
    if rate.points:
        text = (f"Wall time of the {rate.points} points that ran: {rate.total_wall_s / 3600:.2f} worker-hours, "
                f"{rate.mean_wall_s:.1f} s per point on average: **{rate.runs_per_worker_hour:.0f} runs per hour "
                "per worker**.")
        if rate.sessions:
            sessions = "; ".join(
                f"{int(s.get('points_ran', 0))} points in {float(s.get('elapsed_s', 0.0)):.0f} s on "
                f"{int(s.get('worker_threads', 0))} worker thread(s)" + (" (interrupted)" if s.get("interrupted") else "")
                for s in rate.sessions)
            text += (f" The sweep itself ({len(rate.sessions)} invocation(s) of `shipcrane sweep`: {sessions}): "
                     f"**{rate.runs_per_hour:.0f} runs per hour**, scheduling and idle workers included.")
        else:
            text += " (No `sessions.json`: the sweep's own elapsed time was not recorded.)"
        doc.para(text + " `missing`: planned points with no row (an interrupted sweep; `--resume` runs them).")
    _cannot_act(doc, analysis)


def inert_groups(analysis: SweepAnalysis, run: str) -> list[tuple[str, list]]:
    """(why, [parameter names]) of the parameters that cannot act on ``run``, one entry per reason."""
    groups: dict = {}
    for name, why in analysis.inert_parameters(run).items():
        groups.setdefault(why, []).append(name)
    return list(groups.items())


def _cannot_act(doc: Document, analysis: SweepAnalysis) -> None:
    """The parameters that cannot act on a run, once, with the reason (they are ranked for no run they cannot act on)."""
    rows = [[run, ", ".join(f"`{name}`" for name in names), why]
            for run in analysis.run_labels for why, names in inert_groups(analysis, run)]
    if rows:
        doc.para("Factors that cannot act on a run: moving one from its low to its high bound changes nothing "
                 "that run simulates (its scenario loaded with the points' `--set` overrides and resolved into the "
                 "configuration its diagram is built from; no simulation). They are not ranked for that run: its "
                 "regression, indices and rankings below leave them out.")
        doc.table(["run label", "cannot act on it", "why"], rows)
    unchecked = [(run, check.error) for run, check in analysis.acting.items()
                 if check.error and analysis.parameters and run in analysis.run_labels]
    if unchecked:
        doc.para("Not checked for which factors can act (every factor is ranked): "
                 + "; ".join(f"`{run}`, {error}" for run, error in unchecked) + ".")


def _targets(doc: Document, analysis: SweepAnalysis, run: str) -> None:
    probabilities = analysis.target_probabilities[run]
    if not probabilities:
        return
    doc.heading(3, f"{run}: P(target holds)")
    doc.table(["target", "holds / judged", "P(holds)", "95 % interval (Wilson)", "stopped (misses)",
               "failed (excluded)", "not judged"],
              [[f"`{t.target}`", f"{t.holds} / {t.n}", _percent(t.probability),
                f"[{_percent(t.low)}, {_percent(t.high)}]", str(t.stopped), str(t.failed), str(t.not_judged)]
               for t in probabilities.values()])


def _distributions(doc: Document, analysis: SweepAnalysis, run: str) -> None:
    doc.heading(3, f"{run}: distributions")
    doc.table(["metric", "unit", "n", "mean", "std", "min", "p5", "p50", "p95", "max"],
              [[f"`{s.metric}`", "1 = holds" if s.metric in analysis.targets else (metric_unit(s.metric) or "-"),
                str(s.n)] + [_g(getattr(s, k)) for k in ("mean", "std", "min", "p5", "p50", "p95", "max")]
               for s in analysis.distributions[run].values()])


def ranking_sentence(analysis: SweepAnalysis, run: str, metric: str) -> str:
    """The top factors of ``metric`` on ``run`` in words, with the measure and its caveats."""
    indices = analysis.indices.get(run, {}).get(metric)
    regression = analysis.regressions[run][metric]
    parts = []
    if indices is not None and indices.error:
        parts.append(f"{indices.error}.")
    if indices is not None and not indices.error:
        v = indices.values
        order = sorted(range(len(indices.names)), key=lambda j: -v[indices.measure][j])[:TOP_FACTORS]
        if indices.method == "sobol":
            factors = [f"`{indices.names[j]}` (ST {v['ST'][j]:.2f} +/- {v['ST_conf'][j]:.2f}, "
                       f"S1 {v['S1'][j]:.2f} +/- {v['S1_conf'][j]:.2f})" for j in order]
            parts.append("Sobol' total indices rank " + ", then ".join(factors) + ".")
            interaction = sum(v["ST"]) - sum(v["S1"])
            if interaction > 0.1:
                parts.append(f"ST sums {interaction:.2f} above S1: interactions matter.")
        else:
            factors = [f"`{indices.names[j]}` (mu* {v['mu_star'][j]:.3g} +/- {v['mu_star_conf'][j]:.2g}, "
                       f"sigma {v['sigma'][j]:.3g})" for j in order]
            parts.append("Morris mu* ranks " + ", then ".join(factors) + " (mu*: the mean |change| of the metric, "
                         "in its unit, for a step scaled to the parameter's whole range; log10 range for "
                         "log-uniform ones).")
    if regression.error:
        parts.append(f"No regression: {regression.error}.")
        return " ".join(parts)
    ranked = sorted(regression.coefficients.items(), key=lambda item: -abs(item[1]))[:TOP_FACTORS]
    factors = [f"`{column}` (SRC {value:+.2f})" for column, value in ranked]
    name = "SRCs" if parts else "Standardized regression coefficients"
    parts.append(f"{name} (R^2 {regression.r2:.2f}, {regression.n} points) rank " + ", then ".join(factors) + ".")
    if not regression.explains:
        parts.append(f"R^2 is below {LOW_R2}: a linear model explains only {_percent(max(regression.r2, 0))} of "
                     "the metric's variance, so the SRCs do not explain it (a non-linear or interacting effect).")
    if regression.skipped:
        parts.append("Not in the fit: " + "; ".join(f"`{name}` ({why})" for name, why in regression.skipped) + ".")
    return " ".join(parts)


def _sensitivities(doc: Document, analysis: SweepAnalysis, figures: dict) -> None:
    doc.heading(2, "Sensitivity of each metric")
    categorical = [p["name"] for p in analysis.parameters if is_categorical(p)]
    doc.para("For every design: standardized regression coefficients, SRC_j = b_j std(x_j) / std(y) of a linear "
             "least-squares fit over the points that ran (stopped ones included with their partial metrics), "
             "log-uniform parameters on log10(x)"
             + (f", the categorical ones ({', '.join(f'`{n}`' for n in categorical)}) one-hot: one coefficient "
                "per level against the first listed value" if categorical else "")
             + ". SRCs rank factors only when the fit's R^2 is near 1. "
             + ("Each run label ranks only the factors that can act on it (What was swept). "
                if any(analysis.inert_parameters(run) for run in analysis.run_labels) else "")
             + ("Sobol' S1/ST (95 % intervals) from SALib, on the design's own sample order. "
                if analysis.design.get("kind") == "sobol" else "")
             + ("Morris mu*/sigma from SALib, on the design's trajectories. "
                if analysis.design.get("kind") == "morris" else ""))
    for metric in analysis.metrics:
        doc.heading(3, f"`{metric}`")
        doc.bullets([f"{run}: {ranking_sentence(analysis, run, metric)}" for run in analysis.run_labels])
        for kind, caption in (("hist", "distribution"), ("sensitivity", "sensitivities"),
                              ("scatter", "against the two strongest parameters")):
            if kind in figures.get(metric, {}):
                doc.image(f"{FIGURES_DIR}/{figures[metric][kind].name}", f"{metric}: {caption}")


def _failed(doc: Document, analysis: SweepAnalysis) -> None:
    doc.heading(2, "Failed and stopped points")
    rows = analysis.failed
    if rows.empty:
        doc.para("None: every point that has a row ran to its end.")
        return
    doc.para("Failed points (a software error, or a worker that died twice) have no metrics and are in no "
             "statistic; stopped ones (a runaway check) count as missing every target.")
    doc.table(["point", "sample", "run", "status", "error"],
              [[str(r.point), str(r.sample), r.run, r.status, _cut(r.error)] for r in rows.itertuples()])


def _cut(text: str) -> str:
    text = " ".join(str(text).split()) or "-"
    return text if len(text) <= ERROR_CHARS else text[:ERROR_CHARS] + " ..."


def sweep_document(analysis: SweepAnalysis, figures: dict, comparisons=(), baseline: Baseline | None = None) -> Document:
    """The document of ``analysis``; ``figures``: metric -> {kind: PNG path} (:func:`save_sweep_figures`);
    ``comparisons``: the paired comparisons (:func:`paired_comparisons`), some of whose labels may be
    ``baseline``'s (:func:`~shipcrane_drake.sweeps.paired.with_baseline`)."""
    doc = Document()
    doc.heading(1, f"Sweep `{analysis.manifest.get('spec_name', analysis.directory.name)}`")
    ran = sum(analysis.status_counts[r][s] for r in analysis.run_labels for s in ("ok", "targets_missed", "stopped"))
    failed = sum(analysis.status_counts[r]["failed"] for r in analysis.run_labels)
    doc.para(f"{ran} points ran, {failed} failed. Statistics per run label over the points that ran "
             "(`ok`, `targets_missed`, `stopped`); `failed` points are excluded and counted.")
    doc.toc()
    _what_was_swept(doc, analysis)
    doc.heading(2, "Targets and distributions")
    if analysis.targets:
        doc.para("P(target holds) = holds / judged over the points that ran; a stopped point counts as not holding "
                 "whatever its partial metrics say; the interval is Wilson's score interval at 95 %.")
    for run in analysis.run_labels:
        _targets(doc, analysis, run)
        _distributions(doc, analysis, run)
    _sensitivities(doc, analysis, figures)
    _paired(doc, list(comparisons), baseline)
    _failed(doc, analysis)
    return doc


__all__ = ["write_sweep_report", "sweep_document", "ranking_sentence", "inert_groups", "SWEEP_MD", "FIGURES_DIR"]
