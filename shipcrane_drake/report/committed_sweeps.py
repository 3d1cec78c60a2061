"""The report's section on a committed sweep result: read, analysed, linked; never run again.

A sweep of hundreds of runs (``chapter5-sensitivity``: the thesis's Sec. 5.2
factors) is too long for ``shipcrane report``. Its result, the manifest
and the results table of ``shipcrane sweep`` (and its invocations' log), is committed in
``shipcrane_drake/data/sweeps/results/NAME/``. The report copies those
files into ``OUT/NAME/``, writes their ``sweep.md`` and figures there
(``report.sweep_report``), and summarises P(target holds) and the leading
factors in one section. To refresh it: ``shipcrane sweep NAME --out DIR``,
then copy ``DIR/sweep.json``, ``DIR/results.csv`` and ``DIR/sessions.json`` back.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.sweep_report import inert_groups, ranking_sentence, write_sweep_report
from shipcrane_drake.sweeps.results import MANIFEST_FILE, RESULTS_CSV, SESSIONS_FILE
from shipcrane_drake.sweeps.statistics import analyse_sweep

COMMITTED_DIR = DATA_DIR / "sweeps" / "results"
SENSITIVITY_SWEEP = "chapter5-sensitivity"


def committed_sweep_dir(name: str) -> Path:
    return COMMITTED_DIR / name


def not_committed_sentence(name: str) -> str:
    return (f"No committed result of the `{name}` sweep in this installation "
            f"(`shipcrane sweep {name}` runs it; docs/sweeps.md).")


def copy_and_analyse(out_dir: Path, name: str, figures: bool = True, pairs=()):
    """Copies the committed sweep ``name`` into ``OUT/NAME/``, writes its sweep.md and figures there.

    Returns (its ``SweepAnalysis``, the sweep.md path), or None if this
    installation holds no committed result of it. ``figures=False``: the
    sweep.md without its figures (:func:`write_sweep_report`); ``pairs``: its
    paired comparisons, (A, B) run labels (``--pair A:B``).
    """
    source = committed_sweep_dir(name)
    if not (source / MANIFEST_FILE).is_file() or not (source / RESULTS_CSV).is_file():
        return None
    target = Path(out_dir) / name
    target.mkdir(parents=True, exist_ok=True)
    for file in (MANIFEST_FILE, RESULTS_CSV, SESSIONS_FILE):  # sessions.json: the sweep's own rate, if kept
        if (source / file).is_file():
            shutil.copyfile(source / file, target / file)
    analysis = analyse_sweep(target)
    return analysis, write_sweep_report(target, pairs, figures=figures, analysis=analysis)


def _percent(value: float) -> str:
    return "-" if value != value else f"{100 * value:.0f} %"


def write_committed_sweep_section(doc: Document, out_dir: Path, name: str = SENSITIVITY_SWEEP,
                                  figures: bool = True) -> dict:
    """Adds the section of the committed sweep ``name``; returns its summary for summary.json.

    ``figures=False``: its sweep.md without figures (:func:`copy_and_analyse`)."""
    doc.heading(2, "Beyond the thesis: sensitivity to the Sec. 5.2 factors (Monte Carlo)")
    copied = copy_and_analyse(out_dir, name, figures)
    if copied is None:
        doc.para(not_committed_sentence(name))
        return {"name": name, "status": "not committed"}
    analysis, document = copied
    total = len(analysis.results)
    doc.para(
        f"The thesis's Sec. 5.2 names the next questions: \"sensitivity to factors like sensor error, model parameter "
        f"uncertainty, uncompensated disturbances (wind, etc.), and un-modeled behavior in compensated disturbances "
        f"(friction and ship motions)\". The bundled sweep `{name}` draws them all at once "
        f"({analysis.manifest['design']['kind']}, seed {analysis.manifest['design']['seed']}, "
        f"{analysis.manifest['design']['samples']} draws x {len(analysis.run_labels)} runs = {total} runs; "
        f"`shipcrane_drake/data/sweeps/{name}.yaml` gives every range). This report reads its committed result and "
        f"does not run it again; the whole analysis is in [{name}/sweep.md]({name}/{document.name}).")
    rows, summary = [], {"name": name, "runs": total, "targets": {}}
    for run in analysis.run_labels:
        for target_name, p in analysis.target_probabilities.get(run, {}).items():
            if p.n == 0:
                continue
            rows.append([run, f"`{target_name}`", f"{p.holds} / {p.n}", _percent(p.probability),
                         f"{_percent(p.low)} - {_percent(p.high)}", str(p.stopped)])
            summary["targets"][f"{run}:{target_name}"] = {"holds": p.holds, "n": p.n, "low": p.low, "high": p.high}
    doc.table(["run", "target", "holds / runs", "P(target holds)", "95 % interval (Wilson)", "stopped"], rows)
    bullets = []
    for run in analysis.run_labels:
        for metric in analysis.metrics:
            if metric.endswith("peak_translational_error_m") and metric.startswith("targets_judged"):
                regression = analysis.regressions.get(run, {}).get(metric)
                if regression is not None and not regression.error:
                    bullets.append(f"{run}, `{metric}`: " + ranking_sentence(analysis, run, metric))
    if bullets:
        doc.para("Which factor matters most (the peak error of each target):")
        doc.bullets(bullets)
    inert = [f"on `{run}`, {', '.join(f'`{n}`' for n in names)}: {why}"
             for run in analysis.run_labels for why, names in inert_groups(analysis, run)]
    if inert:
        doc.para("Not ranked where they cannot act (moving them changes nothing the run simulates): "
                 + "; ".join(inert) + ".")
        summary["not_ranked"] = {run: sorted(analysis.inert_parameters(run)) for run in analysis.run_labels
                                 if analysis.inert_parameters(run)}
    return summary
