"""``shipcrane report``: every study of Chapter 4, run in parallel, in one report.

``run_report(out_dir)`` runs every (bundled scenario, variant) as a job on the
engine (``report.jobs``: a local Dask cluster of one worker per core, or
``--scheduler``). A job gets only the scenario and variant NAMES; it loads
the scenario, simulates it (``run_study``), writes ``OUT/<scenario>/<variant>/``
(``metrics.json``, ``timeseries.npz``, the figures of ``save_run_figures`` and
``run.log``, the process's own output) and returns its metrics. The parent
shows ONE status line (runs done/total, elapsed time, ETA, each running run's
simulated time) and one line per finished run. A run that fails is recorded
and the others go on.

Then the parent draws each study's comparison figures, measures the thesis's
findings (``report.findings``) and writes the report as pages
(``report.pages``):

* ``OUT/report.md`` / ``report.html``: the main page. Its first screen is the
  verdict (``report.verdict``: how many targets hold and findings reproduce,
  one measured line per miss), then the summary and findings tables, the
  pages, and "How to read this";
* ``OUT/study-<scenario>.md`` / ``.html``: one per study
  (``report.study_page``); ``OUT/gains.md``: each gain set and its loop
  analysis, once (``report.gains_page``); ``OUT/beyond-<topic>.md``: the
  committed sweeps, read, not run (a whole report only);
* ``OUT/summary.json``: every run's status and metrics, the summary table and
  the findings with their numbers (``{quantity, value, unit, target,
  meets}``), the verdict; ``schema_version`` (docs/report.md).

``quick=True`` shortens every run for a smoke test (see
:data:`shipcrane_drake.studies.quick.QUICK_RULES`); the report says so in its
heading. Return value: 0 if every run ran (whether the targets are met is
reported, not an error: ``shipcrane report --fail-on-miss`` turns a miss into
exit 1), 1 if any failed, 130 if interrupted.
"""

from __future__ import annotations

import datetime
import json
import os
import sys
import time
import traceback
from dataclasses import dataclass
from importlib.metadata import version as dist_version
from pathlib import Path
from typing import Callable, Optional

import pydrake

from shipcrane_drake.engine.cluster import check_scheduler_address
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_out_dir, write_json
from shipcrane_drake.report.committed_sweeps import write_committed_sweep_section
from shipcrane_drake.report.document import Document, fmt_mm, fmt_pass
from shipcrane_drake.report.design_costs import design_costs
from shipcrane_drake.report.findings import gains_summary, measure_findings, model_based_comparison, summary_rows
from shipcrane_drake.report.gains_page import gain_sets, write_gains_page
from shipcrane_drake.report.jobs import plan, run_jobs, worker_count
from shipcrane_drake.report.model_based_section import write_model_based_section
from shipcrane_drake.report.outputs import remove_report_outputs
from shipcrane_drake.report.pages import GAINS_PAGE, MAIN_PAGE, new_page, study_page, write_page
from shipcrane_drake.report.progress import ReportProgress
from shipcrane_drake.report.repeatability_section import DEFAULT_DRAW_CAUSE, write_repeatability_draws_section
from shipcrane_drake.report.run_files import load_run
from shipcrane_drake.report.sea_state_sweeps import write_sea_state_section
from shipcrane_drake.report.tuning_section import write_tuning_section
from shipcrane_drake.report.study_page import ESTIMATOR_NOTE_HEADING, study_title, write_study_page
from shipcrane_drake.report.unknowns_section import (FINDING_QUANTITIES, SUMMARY_QUANTITIES, calibrated_text,
                                                     load_committed_calibration, write_unknowns_section)
from shipcrane_drake.report.verdict import UNKNOWNS_PAGE, compute_verdict, write_verdict
from shipcrane_drake.scenarios.scenario import bundled_scenarios, load_scenario
from shipcrane_drake.studies.quick import QUICK_RULES
from shipcrane_drake.version import __version__

# summary.json's layout (docs/report.md): 2 added the numbers beside the text and the verdict.
SUMMARY_SCHEMA_VERSION = 2
REPORT_TITLE = "shipcrane_drake: reproduction of Garretson (2005), Chapter 4"


def _rel(path: Path, out_dir: Path) -> str:
    return Path(os.path.relpath(path, out_dir)).as_posix()


def _software() -> str:
    version = getattr(pydrake, "__version__", None)
    if version is None:
        try:
            version = dist_version("drake")
        except Exception:
            version = None
    parts = [f"Python {sys.version.split()[0]}"] + ([f"Drake {version}"] if version else [])
    return ", ".join(parts + [f"shipcrane_drake {__version__}"])


def _pngs(directory: Path) -> list[str]:
    return sorted(p.name for p in Path(directory).glob("*.png"))


def run_report(out_dir, jobs: Optional[int] = None, quick: bool = False, overwrite: bool = False,
               studies: Optional[list[str]] = None, stream=None, replays: bool = True,
               scheduler: Optional[str] = None) -> int:
    """Runs every (bundled scenario, variant) and writes ``out_dir/report.md``.

    Args:
        out_dir: the report folder (refused if not empty, unless ``overwrite``;
            with it, an earlier report's outputs are removed first, and only
            those: :func:`~shipcrane_drake.report.outputs.remove_report_outputs`).
        jobs: worker processes of the local cluster (default ``os.cpu_count()``).
        scheduler: run on the Dask cluster at this address instead (its
            workers write the run folders: ``out_dir`` must be shared).
        quick: shortened runs (:data:`~shipcrane_drake.studies.quick.QUICK_RULES`), for a smoke test.
        studies: only these bundled scenarios (default: all).
        stream: where the progress goes (default stderr).
        replays: write a 3D replay (``replay.html``) of each study's main variant.
    Returns 0 if every job ran, 1 if any failed (130 if interrupted).
    """
    out_dir = Path(out_dir)
    check_out_dir(out_dir, overwrite)
    if scheduler:
        check_scheduler_address(scheduler)
    workers = worker_count(jobs)
    jobs_plan = plan(out_dir, studies, quick)
    if not jobs_plan:
        raise UserInputError("no studies to run")
    if overwrite:  # the inputs are checked: no file of an earlier report stays beside the new one
        remove_report_outputs(out_dir, bundled_scenarios())
    out_dir.mkdir(parents=True, exist_ok=True)
    display = ReportProgress(len(jobs_plan), stream, planned_s={j.id: j.estimate_s for j in jobs_plan})
    display.message(
        f"report: {len(jobs_plan)} runs of {len({j.scenario for j in jobs_plan})} studies on "
        + (f"the cluster at {scheduler}" if scheduler else f"{min(workers, len(jobs_plan))} worker processes")
        + f" into {out_dir}/" + (" (QUICK: shortened runs)" if quick else "")
    )
    started_at = datetime.datetime.now().astimezone()
    t0 = time.monotonic()
    interrupted = False
    try:
        results = run_jobs(jobs_plan, workers, quick, display, replays=replays, scheduler=scheduler)
    except KeyboardInterrupt:
        interrupted = True
        results = {}
        for job in jobs_plan:  # what finished before Ctrl-C is on disk
            if (job.directory / "metrics.json").exists():
                results[job.id] = {"status": "ok", "wall_time_s": float("nan"), "figures": _pngs(job.directory),
                                   "metrics": json.loads((job.directory / "metrics.json").read_text())}
            else:
                results[job.id] = {"status": "failed", "wall_time_s": 0.0, "error": "interrupted (Ctrl-C)"}
    display.close()
    wall = time.monotonic() - t0
    display.message(f"report: runs finished in {wall:.0f} s; comparisons and report ...")

    summary = {
        "schema_version": SUMMARY_SCHEMA_VERSION,
        "generated": started_at.isoformat(timespec="seconds"),
        "quick": quick,
        "quick_rules": QUICK_RULES if quick else None,
        "workers": min(workers, len(jobs_plan)),
        "wall_time_s": wall,
        "software": _software(),
        "interrupted": interrupted,
        "jobs": [],
        "summary_table": [],
        "findings": [],
        "comparison_figures": {},
        "comparison_errors": {},
        "gains": {},
        "gains_errors": {},
    }
    for job in jobs_plan:
        result = results.get(job.id, {"status": "failed", "error": "no result"})
        summary["jobs"].append({
            "scenario": job.scenario, "variant": job.variant, "directory": _rel(job.directory, out_dir),
            "status": result.get("status"), "error": result.get("error"), "traceback": result.get("traceback"),
            "wall_time_s": result.get("wall_time_s"), "quick_changes": result.get("quick_changes", []),
            "figures": [_rel(job.directory / f, out_dir) for f in result.get("figures", [])],
            "figure_error": result.get("figure_error"), "metrics": result.get("metrics"),
            "replay": _rel(job.directory / result["replay"], out_dir) if result.get("replay") else None,
            "replay_bytes": result.get("replay_bytes"), "replay_error": result.get("replay_error"),
        })

    sections = []
    for name in dict.fromkeys(job.scenario for job in jobs_plan):
        scenario = load_scenario(name)
        scenario_jobs = [(job, results.get(job.id, {})) for job in jobs_plan if job.scenario == name]
        ok = {job.variant: r for job, r in scenario_jobs if r.get("status") == "ok"}
        errors = {job.variant: r.get("error", "no result") for job, r in scenario_jobs if r.get("status") != "ok"}
        records, comparison, comparison_error = {}, [], None
        try:
            records = {variant: load_run(out_dir / name / variant) for variant in ok}
            # deferred: matplotlib loads only when a report is written (the CLI imports this module at start)
            from shipcrane_drake.viz.plots.comparison_figures import save_comparison_figures

            comparison = save_comparison_figures(records, scenario, out_dir / name)
        except Exception as error:
            comparison_error = f"{type(error).__name__}: {error}"
            traceback.print_exc()
        try:
            model_based = model_based_comparison(scenario, ok, records)
        except Exception as error:
            model_based = None
            comparison_error = (comparison_error or "") + f" model-based comparison: {type(error).__name__}: {error}"
            traceback.print_exc()
        try:
            costs = design_costs(scenario, ok, records)
        except Exception as error:
            costs = None
            comparison_error = (comparison_error + "; " if comparison_error else "") + f"design costs: {type(error).__name__}: {error}"
            traceback.print_exc()
        try:
            findings = measure_findings(scenario, ok, records)
        except Exception as error:
            findings = []
            comparison_error = (comparison_error + "; " if comparison_error else "") + f"findings: {type(error).__name__}: {error}"
            traceback.print_exc()
        records.clear()
        summary["gains"][scenario.name] = None
        try:
            summary["gains"][scenario.name] = gains_summary(scenario, ok)
        except Exception as error:
            summary["gains_errors"][scenario.name] = f"{type(error).__name__}: {error}"
            traceback.print_exc()
        rows = summary_rows(scenario, ok, errors)
        summary["summary_table"] += rows
        summary["findings"] += findings
        summary["comparison_figures"][name] = [_rel(p, out_dir) for p in comparison]
        if comparison_error:
            summary["comparison_errors"][name] = comparison_error
        sections.append((scenario, scenario_jobs, ok, errors, comparison, comparison_error, findings, model_based,
                         costs))

    failed = [j for j in summary["jobs"] if j["status"] != "ok"]
    committed = []
    if not studies:  # the whole report: the committed sweeps too (read, not run)
        # Read, not run, but their ~130 figures took ~2 min on one core of a slow machine: say so, page by page.
        display.message("report: the committed sweeps' pages (their analyses and figures) ...")
        committed = write_committed_pages(out_dir, display.message)
    summary["committed_sweeps"] = [page.summary for page in committed]
    write_pages(summary, sections, committed, out_dir, quick)
    display.message(
        f"wrote {out_dir / 'report.md'}, report.html, the study pages and summary.json: "
        f"{len(jobs_plan) - len(failed)}/{len(jobs_plan)} runs ok"
        + (f", {len(failed)} FAILED: " + ", ".join(f"{j['scenario']} [{j['variant']}]" for j in failed) if failed else "")
    )
    if interrupted:
        return 130
    return 1 if failed else 0


# --------------------------------------------------------------------------
# The committed sweeps' pages (read, not run)
# --------------------------------------------------------------------------
@dataclass
class CommittedPage:
    stem: str  # beyond-<topic>
    title: str
    line: str  # what the page answers, for the main page's list
    summary: dict  # the section's summary (summary.json "committed_sweeps")


# (page stem, page title, what it answers, the section writer)
COMMITTED_PAGES = (
    ("beyond-sec-5-2-sensitivity", "Beyond the thesis: Sec. 5.2's sensitivity",
     "Sec. 5.2's factors drawn together (sensor errors, payload model, friction drift, wind, deck motion): "
     "P(target holds) and the factors that decide it", write_committed_sweep_section),
    ("beyond-sea-states", "Beyond the thesis: irregular seas",
     "the design in WMO sea states 3-8, head and beam seas: the operating limit", write_sea_state_section),
    ("beyond-model-based", "Beyond the thesis: the model-based variant",
     "the model-based feed-forward against the thesis's design on the same 200 draws of model error, and its "
     "rate gyros' noise", write_model_based_section),
    ("beyond-gains-that-hold", "Beyond the thesis: gains that hold",
     "which gains hold every target under model error: the thesis design, KD1 = KD2, the model-based variant and "
     "tuned set-point weights on the same held-out draws", write_tuning_section),
    (UNKNOWNS_PAGE, "Which assumptions decide the numbers",
     "every value the thesis leaves unstated, within its plausible bounds, and a calibration to Tables 4.2 and 4.4",
     write_unknowns_section),
)


def write_committed_pages(out_dir: Path, message: Callable[[str], None] = lambda text: None) -> list[CommittedPage]:
    """Each committed sweep section on its own page; a failed section keeps the others and the runs."""
    pages = []
    for stem, title, line, writer in COMMITTED_PAGES:
        start = time.monotonic()
        doc = new_page(title)
        try:
            summary = writer(doc, out_dir)
            message(f"report: {title}: done in {time.monotonic() - start:.0f} s")
        except Exception as error:  # the report's own runs stay good
            summary = {"error": f"{type(error).__name__}: {error}"}
            doc.para(f"**This committed sweep's section failed:** {type(error).__name__}: {error}")
            traceback.print_exc()
        summary = {**summary, "page": f"{stem}.md"} if isinstance(summary, dict) else {"summary": summary,
                                                                                      "page": f"{stem}.md"}
        write_page(out_dir, stem, doc, title)
        pages.append(CommittedPage(stem, title, line, summary))
    return pages


# --------------------------------------------------------------------------
# The pages
# --------------------------------------------------------------------------
def _context(sections, committed: list[CommittedPage]) -> dict:
    """What the verdict's lines read: the committed sensitivity, this report's model-based and KD1 = KD2 runs."""
    sensitivity = {}
    for page in committed:
        if isinstance(page.summary.get("sensitivity"), dict):
            sensitivity.update(page.summary["sensitivity"])
    model_based = {section[0].name: section[7] for section in sections if section[7]}
    setpoint_weight = {}
    for section in sections:
        scenario, ok = section[0], section[2]
        name = next((v.name for v in scenario.variants if v.setpoint_weight == "one" and v.name in ok), None)
        if name is not None:
            setpoint_weight[scenario.name] = ok[name]["metrics"]
    return {"sensitivity": sensitivity, "model_based": model_based, "setpoint_weight": setpoint_weight}


def _draws_extra(out_dir: Path, found: dict):
    """The repeatability page's section on the committed draws of its 25 moves; its summary lands in ``found``."""
    def extra(doc: Document) -> None:
        try:
            found.update(write_repeatability_draws_section(doc, out_dir))
            found["cause"] = DEFAULT_DRAW_CAUSE
        except Exception as error:  # the report's own runs stay good
            found["error"] = f"{type(error).__name__}: {error}"
            doc.para(f"**The repeatability draws' section failed:** {found['error']}")
            traceback.print_exc()
    return extra


def write_pages(summary: dict, sections, committed: list[CommittedPage], out_dir: Path, quick: bool) -> Document:
    """The study pages, the gains page, the main page and summary.json; returns the main page.

    A whole report (``committed`` pages) also reads the committed draws of the repeatability test's
    moves: its study page shows their distribution, and the summary judges Table 4.5's target on it."""
    titles = {section[0].name: study_title(section[0]) for section in sections}
    sets = gain_sets(summary.get("gains", {}))
    draws: dict = {}
    for section in sections:
        title = titles[section[0].name]
        doc = new_page(title)
        extra = (_draws_extra(out_dir, draws) if committed and section[0].analysis == "repeatability"
                 and not draws else None)
        write_study_page(doc, section, sets, summary.get("gains_errors", {}), out_dir, extra=extra)
        write_page(out_dir, study_page(section[0].name), doc, title)
    if draws.get("compensated"):
        summary["repeatability_draws"] = draws
        judge_repeatability_on_draws(summary["summary_table"], draws)
    if sets or summary.get("gains_errors"):
        doc = new_page("The gains and their loop analysis")
        write_gains_page(doc, sets, titles, summary.get("gains_errors", {}))
        write_page(out_dir, GAINS_PAGE, doc, "The gains and their loop analysis")
    context = _context(sections, committed)
    context["repeatability_draws"] = draws
    verdict = compute_verdict(summary["summary_table"], summary["findings"], context)
    summary["verdict"] = verdict.as_dict()
    main = Document()
    write_main_page(main, summary, sections, committed, verdict, quick, gains=bool(sets))
    write_json(out_dir / "summary.json", summary)
    write_page(out_dir, MAIN_PAGE, main, REPORT_TITLE)
    return main


def judge_repeatability_on_draws(summary_table: list, draws: dict) -> None:
    """Table 4.5's target judged on the distribution over draws of the 25 moves (the median of the per-draw
    means), not on the one arbitrary draw the report ran; the row says both."""
    comp = draws["compensated"]
    for row in summary_table:
        if row.get("target_key") != "repeatability_mean" or not comp.get("n"):
            continue
        target = draws["target_m"]
        median = comp["median_m"]
        row["ours"] += (f"; over {comp['n']} draws of the moves: median {fmt_mm(median)}, "
                        f"{comp['holds']} of {comp['n']} under {fmt_mm(target)}")
        row["measure"] = "mean final error after each move, over draws of the moves"
        if row["pass"] is not None:
            row["pass"] = bool(median < target)
        row["values"].append({"quantity": "median_over_draws_of_mean_final_error", "value": median, "unit": "m",
                              "target": target, "meets": row["pass"]})
        row["values"].append({"quantity": "share_of_draws_meeting_the_target", "value": comp["probability"],
                              "unit": "1", "target": None, "meets": None})


def write_main_page(doc: Document, summary: dict, sections, committed: list[CommittedPage], verdict,
                    quick: bool, gains: bool = True) -> None:
    """The main page: the verdict first, then the tables, the pages, and how to read them."""
    doc.heading(1, "Reproduction of Garretson (2005), Chapter 4: simulation studies" + (" (QUICK MODE)" if quick else ""))
    if quick:
        doc.para(
            "**QUICK MODE: these are shortened smoke-test runs, NOT the thesis's studies; the numbers below are not "
            f"comparable with the thesis.** Rules: {QUICK_RULES}."
        )
    jobs = summary["jobs"]
    failed = [j for j in jobs if j["status"] != "ok"]
    doc.para(
        f"Generated {summary['generated']} by `shipcrane report` ({summary['software']}): {len(jobs)} runs, "
        f"{len(jobs) - len(failed)} ok" + (f", **{len(failed)} failed**" if failed else "")
        + f", on {summary['workers']} worker processes in {summary['wall_time_s']:.0f} s."
        + (" **Interrupted (Ctrl-C): the report covers what finished.**" if summary["interrupted"] else "")
    )
    write_verdict(doc, verdict, conclusion=any(page.stem == UNKNOWNS_PAGE for page in committed))
    doc.toc()
    if failed:
        doc.heading(2, "Failed runs")
        doc.bullets([f"{j['scenario']} [{j['variant']}]: {j['error']} ([its page](page:{study_page(j['scenario'])}))"
                     for j in failed])

    calibration = load_committed_calibration()  # the calibrated reading's column, when committed
    calibrated = ["calibrated reading"] if calibration else []
    doc.heading(2, "Summary")
    doc.table(
        ["study", "measure", "target", "thesis result", "ours"] + calibrated + ["pass", "real-time factor"],
        [[f"[{r['study']}](page:{study_page(r['scenario'])})", r["measure"], r["target"], r["thesis"], r["ours"]]
         + ([calibrated_text(SUMMARY_QUANTITIES.get((r.get("scenario"), r["measure"])), calibration)] if calibration else [])
         + [fmt_pass(r["pass"], r.get("truncated")),
            "-" if r["realtime_factor"] is None else f"{r['realtime_factor']:.2f}x"] for r in summary["summary_table"]],
    )
    findings = summary["findings"]
    if findings:
        doc.heading(2, "The thesis's findings, measured")
        doc.table(
            ["study", "finding", "thesis", "ours"] + calibrated + ["verdict"],
            [[f"[{f['study']}](page:{study_page(f['study'])}#Findings)", f["finding"], f["thesis"],
              f["ours"].split("; ")[0]]
             + ([calibrated_text([FINDING_QUANTITIES[(f["study"], f["finding"])]]
                                 if (f["study"], f["finding"]) in FINDING_QUANTITIES else None, calibration)]
                if calibration else [])
             + [f["verdict"] if f["reproduced"] is not False else f"**{f['verdict']}**"]
             for f in findings],
        )
        doc.para("Each finding's criterion and its full measurement are on its study's page.")

    doc.heading(2, "The studies")
    doc.bullets([f"[{study_title(section[0])}](page:{study_page(section[0].name)})" for section in sections]
                + ([f"[The gains and their loop analysis](page:{GAINS_PAGE}): each gain set once"] if gains else []))
    if committed:
        doc.heading(2, "Beyond the thesis")
        doc.para("Committed sweeps, read by this report, not run again (docs/sweeps.md says how to run them):")
        doc.bullets([f"[{page.title}](page:{page.stem}): {page.line}"
                     + (" (**failed**: see the page)" if "error" in page.summary else "") for page in committed])

    doc.heading(2, ESTIMATOR_NOTE_HEADING)
    notes = [
        "Errors as in the thesis: translational error = the distance between the end-effector and the commanded "
        "Cartesian path; orientation error = the angle of the rotation between the commanded and the actual "
        "end-effector orientation. Each segment's peak is taken over its motion and settling time.",
        "A target (Tables 4.1, 4.3; Sec. 4.3.3-4.3.4; Sec. 4.3.6) holds when every segment it judges is within it; a "
        "finding is a statement of the thesis with a number or a comparison, judged by the criterion on its study's "
        "page. \"Reproduced\" compares with the thesis's own result; \"pass\" with its target: one number can miss "
        "the target and still be near the thesis's result (the heavy task's peak).",
        "\"Estimator loop gain\" (study pages): the peak over the run of the Friedland-Park estimators' velocity "
        "feed-through loop gain (Eq. 3.18); above 1 that loop amplifies (docs/model.md, \"The Friedland-Park "
        "estimators' velocity feed-through\").",
        "\"Truncated\": a shortened run ended inside a segment; its target is neither passed nor failed.",
        "Every reading and assumption where the thesis is silent or damaged: docs/model.md. The lost trajectories, "
        "rebuilt from the text: docs/studies.md.",
    ]
    if calibration:
        notes.append("\"Calibrated reading\": the same result with the unknowns fitted to Tables 4.2 and 4.4 "
                     "(`--reading calibrated`; from the committed calibration, not run by this report; see "
                     + (f"[Which assumptions decide the numbers](page:{UNKNOWNS_PAGE})" if any(
                         page.stem == UNKNOWNS_PAGE for page in committed) else
                        "docs/model.md, \"Which assumptions decide the numbers: the calibration\"")
                     + "). \"Ours\" is the documented default reading.")
    doc.bullets(notes)
