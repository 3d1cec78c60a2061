"""``shipcrane report``: every study of Chapter 4, run in parallel, in one report.

``run_report(out_dir)`` runs every (bundled scenario, variant) as a job in
its own fresh process (``ProcessPoolExecutor`` with the "spawn" start method
and one task per worker process; default workers: ``os.cpu_count()``). A job
gets only the scenario and variant NAMES; it loads the scenario, simulates it
(``run_study``), writes ``OUT/<scenario>/<variant>/`` (``metrics.json``,
``timeseries.npz``, the figures of ``save_run_figures`` and ``run.log``, the
process's own output) and returns its metrics. Jobs report simulated-time
progress through a ``multiprocessing`` queue; the parent shows ONE status
line (jobs done/total, elapsed time, each running job's simulated time) and
one line per finished job (its wall time, real-time factor, peak error). A
job that fails (an exception, or its process dying) is recorded and the
others go on.

Then the parent draws the comparison figures of each study
(``save_comparison_figures``), measures the thesis's qualitative findings
(friction compensation vs none and vs a frictionless plant, ship motion
compensated and not vs none, repeatability with and without compensation,
the square-wave response) and writes

* ``OUT/report.md`` and ``OUT/report.html`` (the same content, self-contained
  HTML with the PNGs referenced relatively);
* ``OUT/summary.json``: every job's status and metrics, the summary table and
  the findings.

The parts: the job pool (:mod:`shipcrane_drake.report.jobs`), the progress
display (:mod:`~shipcrane_drake.report.progress`), the document
(:mod:`~shipcrane_drake.report.document`), the findings and summary table
(:mod:`~shipcrane_drake.report.findings`) and the run files
(:mod:`~shipcrane_drake.report.run_files`); this module assembles them.

``quick=True`` shortens every run for a smoke test (see
:data:`shipcrane_drake.studies.quick.QUICK_RULES`);
the report says so in its heading. Return value: 0 if every job ran (whether
the targets are met is reported, not an error), 1 if any failed.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import re
import sys
import time
import traceback
from importlib.metadata import version as dist_version
from pathlib import Path
from typing import Optional

import pydrake

from shipcrane_drake.engine.cluster import check_scheduler_address
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.model.parameters import manipulator_parameters
from shipcrane_drake.report.committed_sweeps import write_committed_sweep_section
from shipcrane_drake.report.model_based_section import write_model_based_section
from shipcrane_drake.report.sea_state_sweeps import write_sea_state_section
from shipcrane_drake.report.unknowns_section import (FINDING_QUANTITIES, SUMMARY_QUANTITIES, calibrated_text,
                                                     load_committed_calibration, write_unknowns_section)
from shipcrane_drake.report.document import (
    Document,
    fmt_cm,
    fmt_deg,
    fmt_gain_margin,
    fmt_list,
    fmt_mm,
    fmt_number,
    fmt_pass,
)
from shipcrane_drake.report.findings import (
    gains_summary,
    is_truncated,
    measure_findings,
    model_based_comparison,
    summary_rows,
    target_label,
    truncation_note,
)
from shipcrane_drake.report.jobs import plan, run_jobs, worker_count
from shipcrane_drake.report.outputs import RUN_LOG, remove_report_outputs
from shipcrane_drake.report.progress import ReportProgress
from shipcrane_drake.files import check_out_dir, write_json, write_text
from shipcrane_drake.report.run_files import load_run
from shipcrane_drake.scenarios.scenario import bundled_scenarios, load_scenario
from shipcrane_drake.studies.quick import QUICK_RULES
from shipcrane_drake.version import __version__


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


# The caption of each figure (file stem); the thesis figure it stands for is
# appended (``thesis_figure``, kind = the stem, "path" for path_3d).
FIGURE_CAPTIONS = {
    "path_3d": "End-effector path in base coordinates, actual vs commanded",
    "translational_error": "Translational tracking error, per-segment targets dashed",
    "orientation_error": "Orientation tracking error",
    "joint_positions": "Joint positions, desired vs actual",
    "joint_errors": "Joint tracking errors",
    "ship_motion": "Ship motion measured by the base sensors",
    "square_wave": "Square-wave response along the axis and the error along it",
    "repeatability_scatter": "Position after each return and settling, relative to the start",
    "repeatability_final_errors": "Final error after each move",
    "comparison_translational_error": "Translational error of all variants",
    "comparison_orientation_error": "Orientation error of all variants",
    "comparison_square_wave": "Square-wave response with and without friction compensation",
    "comparison_repeatability_scatter": "Positions after each return, with and without friction compensation",
    "comparison_repeatability_final_errors": "Final errors per move, with and without friction compensation",
}


def _write_model_based(doc, comparison: dict) -> None:
    """The thesis design beside the model-based variant, per segment (issue 15; not a thesis result)."""
    def pair(values, fmt):
        return [fmt(v) if v is not None else "-" for v in values]

    def ratio(values):
        return "-" if not values[0] or values[1] is None else f"{values[1] / values[0]:.2f}"

    base, other = comparison["base"], comparison["model_based"]
    doc.para(f"Per segment, the thesis design (**{base}**) beside the model-based feed-forward (**{other}**; "
             "beyond the thesis, docs/model.md \"The model-based variant\"): peak and mean translational error, "
             "peak orientation error, and the ratio model-based / thesis of the peaks:")
    doc.table(
        ["segment", f"peak ({base})", f"peak ({other})", "ratio", f"mean ({base})", f"mean ({other})",
         f"orientation ({base})", f"orientation ({other})"],
        [[r["name"]] + pair(r["peak_m"], fmt_cm) + [ratio(r["peak_m"])] + pair(r["mean_m"], fmt_cm)
         + pair(r["orientation_deg"], fmt_deg) for r in comparison["rows"]],
    )


def _figure_caption(name: str, scenario: str, variant: Optional[str]) -> str:
    # deferred: matplotlib loads only when a report is written (the CLI imports this module at start)
    from shipcrane_drake.viz.plots.figure_parts import thesis_figure

    stem = Path(name).stem
    match = re.match(r"fig_4_(\d+)_", stem)
    if match:
        text = f"Thesis Fig. 4.{match.group(1)}: friction model extraction, " + stem.split("_", 3)[-1].replace("_", " ")
    elif stem in FIGURE_CAPTIONS:
        kind = "path" if stem == "path_3d" else stem
        text = f"{FIGURE_CAPTIONS[stem]} {thesis_figure(scenario, kind)}".strip()
    else:
        text = stem.replace("_", " ")
    return f"{scenario}" + (f" [{variant}]" if variant else "") + f": {text}"


# Figures of the main variant shown inline in the report, in this order (the
# others are linked).
_INLINE_FIGURES = ("path_3d", "translational_error", "orientation_error", "joint_positions", "square_wave",
                   "repeatability_scatter", "ship_motion")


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

    doc = Document()
    summary = {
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
        sections.append((scenario, scenario_jobs, ok, errors, comparison, comparison_error, findings, model_based))

    failed = [j for j in summary["jobs"] if j["status"] != "ok"]
    _write_document(doc, summary, sections, out_dir, quick)
    if not studies:  # the whole report: the committed sweeps too (read, not run)
        summary["committed_sweeps"] = []
        committed_sections = ((write_committed_sweep_section, "the Sec. 5.2 sensitivity sweep"),
                              (write_sea_state_section, "the sea-state sweeps"),
                              (write_model_based_section, "the model-based variant's robustness sweeps"),
                              (write_unknowns_section, "the unknowns' sweeps and the calibration"))
        # Read, not run, but their ~130 figures took ~2 min on one core of a slow machine: say so, section by section.
        display.message("report: the committed sweeps' sections (their analyses and figures) ...")
        for section, label in committed_sections:
            start = time.monotonic()
            try:
                summary["committed_sweeps"].append(section(doc, out_dir))
                display.message(f"report: {label}: done in {time.monotonic() - start:.0f} s")
            except Exception as error:  # the report's own runs stay good
                summary["committed_sweeps"].append({"error": f"{type(error).__name__}: {error}"})
                doc.para(f"**A committed sweep's section failed:** {type(error).__name__}: {error}")
                traceback.print_exc()
    write_json(out_dir / "summary.json", summary)
    write_text(out_dir / "report.md", doc.markdown())
    write_text(out_dir / "report.html", doc.html("shipcrane_drake: reproduction of Garretson (2005), Chapter 4"))
    display.message(
        f"wrote {out_dir / 'report.md'}, report.html and summary.json: {len(jobs_plan) - len(failed)}/{len(jobs_plan)} runs ok"
        + (f", {len(failed)} FAILED: " + ", ".join(f"{j['scenario']} [{j['variant']}]" for j in failed) if failed else "")
    )
    if interrupted:
        return 130
    return 1 if failed else 0


def _write_gains(doc: Document, gains: Optional[dict], error: Optional[str]) -> None:
    """A study's gains (source, table, design) and their loop analysis at the start pose."""
    if error:
        doc.para(f"**Gains and loop analysis failed:** {error}")
    if gains is None:
        return
    text = (f"Gains ({gains['variant']}): **{gains['source']}** (`diagram.gains: {gains['choice']}`; "
            f"{gains['description']}); integral limits of Eq. 2.12: "
            + ("the file's" if gains["integral_limits_source"] == gains["source"] else gains["integral_limits_source"])
            + ".")
    design = gains["design"] or {}
    if gains["choice"] == "auto" and design.get("tuned_table"):
        text += (f" The gain schedule's table for this payload ({design['payload']}, "
                 f"{design['payload_mass_kg']:g} kg), used as printed.")
    elif gains["choice"] == "auto":
        text += (f" Designed by the gain schedule (Sec. 2.4.2) for {design['payload']} "
                 f"({design['payload_mass_kg']:g} kg) at pose {design['pose']}: the tables' design parameters "
                 f"interpolated at weight {design['weight']:.3f} ({design['weight_meaning']}); per joint "
                 f"zeta {fmt_list(design['zeta'])}, wn {fmt_list(design['natural_frequency_rad_s'])} rad/s, "
                 f"pole ratio {fmt_list(design['pole_ratio'])}, KD1/Kp {fmt_list(design['kd1_time_s'])} s.")
    elif gains["choice"] == "file" and design:
        text += (f" The file's design: payload {design.get('payload') or '-'} "
                 f"({design.get('payload_mass_kg', 0):g} kg) at pose {design.get('pose') or '-'}"
                 + (f", zeta {design['zeta']:g}, resonance {fmt_list(design.get('resonance_hz'))} Hz, "
                    f"bandwidth {fmt_list(design.get('bandwidth_rad_s'))} rad/s" if "zeta" in design else "")
                 + ".")
    if gains["others"]:
        text += f" **Other gains ran in:** {', '.join(gains['others'])} (see their metrics.json)."
    doc.para(text)
    table, units = gains["table"], gains["units"]
    doc.table(
        ["joint", "Kp", "KI", "KD1", "KD2", "S (Eq. 2.12)"],
        [[str(j + 1)] + [fmt_number(table[k][j]) for k in ("kp", "ki", "kd1", "kd2", "integral_limits")]
         for j in range(len(table["kp"]))],
    )
    doc.para("Units: Kp " + units["kp"] + "; KI " + units["ki"] + "; KD1, KD2 " + units["kd1"] + "; S "
             + units["integral_limits"].split(";")[0] + ".")
    prismatic = manipulator_parameters().is_prismatic()
    q_text = ", ".join(f"{v:.3f} m" if prismatic[j] else f"{math.degrees(v):.1f} deg" for j, v in enumerate(gains["q"]))
    doc.para(f"Loop analysis of these gains at the start pose ({gains['pose']}: {q_text}) with the payload "
             f"{gains['payload']} ({gains['payload_mass_kg']:g} kg), as `shipcrane gains analyse` computes it:")
    rows = []
    for joint in gains["joints"]:
        for key, label in (("design", "design: F(s) = s"), ("implemented", joint["implemented_model"])):
            m = joint["models"][key]
            rows.append([str(joint["joint"]) if key == "design" else "", fmt_number(joint["inertia"]) if key == "design"
                         else "", label, f"{m['zeta']:.3f}", f"{m['bandwidth_rad_s']:.2f}",
                         fmt_gain_margin(m["gain_margin_upper"]), fmt_gain_margin(m["gain_margin_lower"]),
                         f"{m['phase_margin_deg']:.1f} deg"])
    doc.table(["joint", "J (kg m^2; joint 3: kg)", "loop model", "damping zeta", "-3 dB bandwidth (rad/s)",
               "GM+", "GM-", "phase margin"], rows)


def _pngs(directory: Path) -> list[str]:
    return sorted(p.name for p in Path(directory).glob("*.png"))


def _write_document(doc: Document, summary: dict, sections, out_dir: Path, quick: bool) -> None:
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
    doc.para(
        "Errors as in the thesis: translational error = distance between the end-effector and the commanded "
        "Cartesian path; orientation error = angle of the rotation between the commanded and the actual "
        "end-effector orientation. Each segment's peak is taken over its motion and settling time."
    )
    doc.para(
        "Each study names the gains that ran (metrics.json, `gains`: the Eq. 2.11 table and Eq. 2.12 limits, their "
        "source and design) and their loop analysis at the start pose, the figures of `shipcrane gains analyse` "
        "(Sec. 2.4.3, Eq. 2.13; `gains/loop_analysis.py`): J = diag M(q); L = T_torque (Kp + KI/s + KD2 F) / (J s^2), "
        "broken at the plant input; the design model has F(s) = s (the model of the thesis's margins), the loop as "
        "simulated has the Eq. 2.10 filter and, on joints 1-3, the Eq. 3.14 torque loop. Bandwidth: -3 dB of "
        "q_measured / q_desired. GM+: the factor the loop gain may grow by; GM-: the factor it may shrink to (the loop "
        "is conditionally stable)."
    )
    doc.toc()
    if failed:
        doc.heading(2, "Failed runs")
        doc.bullets([f"{j['scenario']} [{j['variant']}]: {j['error']} (see `{j['directory']}/{RUN_LOG}`)" for j in failed])

    calibration = load_committed_calibration()  # issue 14: the calibrated reading's column, when committed
    calibrated = ["calibrated reading"] if calibration else []
    doc.heading(2, "Summary")
    doc.table(
        ["study", "measure", "target", "thesis result", "ours"] + calibrated + ["pass", "real-time factor"],
        [[r["study"], r["measure"], r["target"], r["thesis"], r["ours"]]
         + ([calibrated_text(SUMMARY_QUANTITIES.get((r.get("scenario"), r["measure"])), calibration)] if calibration else [])
         + [fmt_pass(r["pass"], r.get("truncated")),
            "-" if r["realtime_factor"] is None else f"{r['realtime_factor']:.2f}x"] for r in summary["summary_table"]],
    )
    if calibration:
        doc.para("\"Calibrated reading\": the same result with the unknowns fitted to Tables 4.2 and 4.4 "
                 "(`--reading calibrated`; from the committed calibration, not run by this report; see \"Which "
                 "assumptions decide the numbers\"). \"Ours\" is the documented default reading.")
    findings = summary["findings"]
    if findings:
        doc.heading(2, "The thesis's findings, measured")
        doc.table(
            ["study", "finding", "thesis", "ours"] + calibrated + ["criterion", "verdict"],
            [[f["study"], f["finding"], f["thesis"], f["ours"]]
             + ([calibrated_text([FINDING_QUANTITIES[(f["study"], f["finding"])]]
                                 if (f["study"], f["finding"]) in FINDING_QUANTITIES else None, calibration)]
                if calibration else [])
             + [f["criterion"], f["verdict"] if f["reproduced"] is not False else f"**{f['verdict']}**"]
             for f in findings],
        )
        not_reproduced = [f for f in findings if f["reproduced"] is False]
        if not_reproduced:
            doc.para("**Not reproduced:** " + " ".join(
                f"{f['study']}, {f['finding']}: thesis {f['thesis']}; ours {f['ours']}." for f in not_reproduced))
        else:
            doc.para("Every judged finding reproduced (criteria in the table).")

    for scenario, scenario_jobs, ok, errors, comparison, comparison_error, study_findings, model_based in sections:
        doc.heading(2, f"{scenario.study} {scenario.name}: {scenario.description}")
        what = []
        for job, result in scenario_jobs:
            variant = scenario.variant(job.variant)
            m = result.get("metrics")
            if m:
                text = (f"**{job.variant}**: {variant.description or '-'}; payload {m['payload']} "
                        f"({m['payload_kg']:.0f} kg, {m['payload_lb']:.0f} lb); {m['sim_time_s']:.1f} s simulated in "
                        f"{m['wall_time_s']:.1f} s ({m['realtime_factor']:.2f}x real time)"
                        + (f"; stopped early: {m['stop_reason']}" if m.get("stop") else "")
                        + (f"; **{truncation_note(m)}**" if is_truncated(m) else ""))
            else:
                text = f"**{job.variant}**: {variant.description or '-'}; **FAILED**: {result.get('error', 'no result')}"
            if result.get("quick_changes"):
                text += "; quick: " + ", ".join(result["quick_changes"])
            text += f" ([folder]({_rel(job.directory, out_dir)}/))"
            what.append(text)
        doc.para("What was run:")
        doc.bullets(what)
        _write_gains(doc, summary.get("gains", {}).get(scenario.name), summary.get("gains_errors", {}).get(scenario.name))

        base = ok.get(scenario.variants[0].name)
        if base is not None:
            m = base["metrics"]
            doc.para(f"Per segment ({scenario.variants[0].name}):")
            doc.table(
                ["segment", "time (s)", "peak translational", "target", "peak orientation", "target", "pass"],
                [[s["name"], f"{s['start_s']:.1f}-{s['end_s']:.1f}"
                  + (f" (cut; of {s['scheduled_end_s']:.1f})" if s.get("truncated") else ""),
                  fmt_cm(s["peak_translational_error_m"]),
                  fmt_cm(s["target_translational_m"])
                  + (f" ({target_label(s.get('target'), s['target_source'])})" if s.get("target_source") else ""),
                  fmt_deg(s["peak_orientation_error_deg"]), fmt_deg(s["target_orientation_deg"]),
                  fmt_pass(s["meets_target"], s.get("truncated") and s["meets_target"] is not None)]
                 for s in m["segments"]],
            )
        if ok:
            header = ["variant", "peak translational", "mean translational", "peak orientation"]
            analysis = scenario.analysis
            if analysis == "repeatability":
                header += ["moves", "max final error", "mean final error"]
            if analysis == "resolution":
                header += ["peak error along the axis"]
            if analysis == "friction_extraction":
                header += ["Eq. 4.4 mean error", "fitted sigma", "true sigma"]
            header += ["estimator loop gain", "meets targets", "real-time factor"]
            rows = []
            for job, result in scenario_jobs:
                m = (result or {}).get("metrics")
                if not m:
                    rows.append([job.variant, "FAILED"] + ["-"] * (len(header) - 2))
                    continue
                row = [job.variant, fmt_cm(m["peak_translational_error_m"]), fmt_cm(m["mean_translational_error_m"]),
                       fmt_deg(m["peak_orientation_error_deg"])]
                if analysis == "repeatability":
                    row += [str(len(m.get("final_errors_m", []))), fmt_mm(m.get("max_final_error_m")),
                            fmt_mm(m.get("mean_final_error_m"))]
                if analysis == "resolution":
                    row += [fmt_mm(m.get("peak_axis_error_m"))]
                if analysis == "friction_extraction":
                    value = m.get("mean_percent_error")
                    row += ["-" if value is None else f"{value:.3g} %", fmt_list(m.get("fitted_sigma")),
                            fmt_list(m.get("true_sigma"))]
                loop = m.get("friedland_park_loop_gain")  # absent without the estimators
                row += ["-" if loop is None else f"{loop['peak']:.2f}",
                        "truncated" if is_truncated(m) else ("yes" if m["meets_targets"] else "**no**"),
                        f"{m['realtime_factor']:.2f}x"]
                rows.append(row)
            doc.para("Variants compared:")
            doc.table(header, rows)
            doc.para("Estimator loop gain: the peak over the run of the Friedland-Park estimators' velocity "
                     "feed-through loop gain (Eq. 3.18); that loop grows above 1 (docs/model.md, "
                     "\"The Friedland-Park estimators' velocity feed-through\"); - : estimators off.")
        if model_based:
            _write_model_based(doc, model_based)
        if study_findings:
            doc.para("Findings measured:")
            doc.bullets([f"{f['finding']}: thesis {f['thesis']}; ours {f['ours']} -> "
                         + (f"**{f['verdict']}**" if f["reproduced"] is False else f["verdict"])
                         + f" (criterion: {f['criterion']})" for f in study_findings])
        if comparison_error:
            doc.para(f"**Comparison figures/findings failed:** {comparison_error}")
        for path in comparison:
            doc.image(_rel(path, out_dir), _figure_caption(Path(path).name, scenario.name, None))
        if base is not None:
            job = next(j for j, _ in scenario_jobs if j.variant == scenario.variants[0].name)
            figures = base.get("figures", [])
            stems = {Path(f).stem: f for f in figures}
            inline = [stems[s] for s in _INLINE_FIGURES if s in stems]
            inline += [f for f in figures if Path(f).stem.startswith("fig_4_")]
            for f in inline:
                doc.image(_rel(job.directory / f, out_dir), _figure_caption(f, scenario.name, job.variant))
            if base.get("figure_error"):
                doc.para(f"**Figures of {job.variant} failed:** {base['figure_error']}")
            if base.get("replay"):
                doc.para(f"3D replay of {job.variant}: [{base['replay']}]({_rel(job.directory / base['replay'], out_dir)}) "
                         f"({base.get('replay_bytes', 0) / 1e6:.1f} MB, self-contained: opens offline in a browser; "
                         "blue: commanded path, red: end-effector trace)")
            if base.get("replay_error"):
                doc.para(f"**3D replay of {job.variant} failed:** {base['replay_error']}")
        others = []
        for job, result in scenario_jobs:
            for f in result.get("figures", []) if result else []:
                shown = job.variant == scenario.variants[0].name and (
                    Path(f).stem in _INLINE_FIGURES or Path(f).stem.startswith("fig_4_"))
                if not shown:
                    others.append(f"[{job.variant}/{f}]({_rel(job.directory / f, out_dir)})")
        if others:
            doc.para("More figures: " + ", ".join(others))
