"""``shipcrane faults``: the Chapter 4 studies under each sensor and model fault.

For every fault of ``data/faults.yaml`` (the first, "none", is the reference)
and every listed study (heavy-payload, light-payload, resolution,
repeatability, ship-motion: the thesis's targets), writes a scenario file
``OUT/scenarios/<fault>--<study>.yaml`` (the bundled scenario, its main
variant only, with the fault's ``faults:`` section: each can be rerun with
``shipcrane run``), runs them all in parallel through the report's job pool
(:func:`shipcrane_drake.report.jobs.run_jobs`, through the engine: one fresh process per run,
progress, failures recorded), each into ``OUT/<fault>/<study>/``, then writes

* ``OUT/faults.md``: the table faults x studies, which Chapter 4 targets still
  hold (with the numbers), and the runs stopped by a runaway check;
* ``OUT/faults.json``: the same, with every run's metrics.

``quick=True`` shortens the runs as ``shipcrane report --quick`` does
(:func:`shipcrane_drake.studies.quick.apply_quick`); a target whose segments
a shortened run cut is shown TRUNCATED, not held or missed.
``overwrite=True`` removes an earlier study's outputs first, and only those
(:func:`shipcrane_drake.report.outputs.remove_fault_outputs`).
"""

import dataclasses
import datetime
import json
import time
from pathlib import Path
from typing import Optional

import yaml

from shipcrane_drake.config.faults import FAULTS_FILE
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.report.findings import is_truncated, summary_rows
from shipcrane_drake.report.jobs import Job, run_jobs, worker_count
from shipcrane_drake.report.outputs import FAULT_SCENARIOS_DIR, FAULTS_JSON, FAULTS_MD, remove_fault_outputs
from shipcrane_drake.report.progress import ReportProgress
from shipcrane_drake.engine.cluster import check_scheduler_address
from shipcrane_drake.files import check_out_dir, write_json, write_text
from shipcrane_drake.scenarios.scenario import load_scenario, resolve_scenario_path
from shipcrane_drake.studies.quick import planned_duration_s

RESULTS_JSON = FAULTS_JSON
RESULTS_MD = FAULTS_MD


@dataclasses.dataclass
class FaultRun:
    fault: str
    study: str
    scenario_file: Path
    variant: str
    directory: Path


def _faults_file() -> dict:
    """data/faults.yaml: the faults and the studies run under each."""
    return yaml.safe_load(FAULTS_FILE.read_text())


def _chosen(data: dict, faults: Optional[list], studies: Optional[list]):
    """(fault entries, study names) that ``--fault`` and ``--study`` choose (UserInputError for unknown ones)."""
    entries = data["faults"]
    names = [entry["name"] for entry in entries]
    for label, wanted, known in (("--fault", faults, names), ("--study", studies, data["studies"])):
        unknown = [w for w in wanted or [] if w not in known]
        if unknown:
            raise UserInputError(f"{label} {', '.join(unknown)}: not one of {known}")
    return ([entry for entry in entries if not faults or entry["name"] in faults],
            [s for s in data["studies"] if not studies or s in studies])


def write_scenarios(out_dir: Path, faults: Optional[list] = None, studies: Optional[list] = None) -> list:
    """The scenario files of the study (one per fault and study); returns FaultRuns."""
    chosen, study_names = _chosen(_faults_file(), faults, studies)
    runs = []
    folder = out_dir / FAULT_SCENARIOS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    for entry in chosen:
        for study in study_names:
            document = yaml.safe_load(resolve_scenario_path(study).read_text())
            document["variants"] = (document.get("variants") or [{"name": "compensated"}])[:1]
            document["faults"] = entry.get("faults") or {}
            document["description"] = f"{document.get('description', '')} -- fault: {entry['description']}"
            path = folder / f"{entry['name']}--{study}.yaml"
            write_text(path, yaml.safe_dump(document, sort_keys=False))
            runs.append(FaultRun(entry["name"], study, path, document["variants"][0]["name"],
                                 out_dir / entry["name"] / study))
    return runs, {entry["name"]: entry["description"] for entry in chosen}, study_names


def run_fault_study(out_dir, jobs: Optional[int] = None, quick: bool = False, overwrite: bool = False,
                    faults: Optional[list] = None, studies: Optional[list] = None, stream=None,
                    scheduler: Optional[str] = None) -> int:
    """Runs every (fault, study); writes faults.md and faults.json. Returns 0, 1 if a run failed, 130.

    ``scheduler``: run on that Dask cluster instead of ``jobs`` local workers
    (its workers read the scenario files and write the runs: ``out_dir`` must be shared).
    """
    out_dir = Path(out_dir)
    check_out_dir(out_dir, overwrite)
    if scheduler:
        check_scheduler_address(scheduler)
    workers = worker_count(jobs)
    data = _faults_file()
    _chosen(data, faults, studies)  # the inputs are checked before anything is removed
    if overwrite:  # no file of an earlier study stays beside the new one
        remove_fault_outputs(out_dir, [entry["name"] for entry in data["faults"]], data["studies"])
    runs, descriptions, study_names = write_scenarios(out_dir, faults, studies)
    plan = []
    for run in runs:
        scenario = load_scenario(str(run.scenario_file))
        estimate = planned_duration_s(scenario, scenario.variants[0], quick)
        plan.append(Job(len(plan), str(run.scenario_file), run.variant, run.directory, estimate))
    display = ReportProgress(len(plan), stream, planned_s={j.id: j.estimate_s for j in plan}, title="faults")
    display.message(f"faults: {len(plan)} runs ({len(descriptions)} faults x {len(study_names)} studies) on "
                    + (f"the cluster at {scheduler}" if scheduler else f"{min(workers, len(plan))} worker processes")
                    + f" into {out_dir}/" + (" (QUICK)" if quick else ""))
    started = datetime.datetime.now().astimezone()
    t0 = time.monotonic()
    interrupted = False
    try:
        results = run_jobs(plan, workers, quick, display, scheduler=scheduler)
    except KeyboardInterrupt:
        interrupted, results = True, {}
    display.close()
    table = fault_table(runs, plan, results, descriptions, study_names)
    summary = {
        "generated": started.isoformat(timespec="seconds"),
        "quick": quick,
        "interrupted": interrupted,
        "wall_time_s": time.monotonic() - t0,
        "studies": study_names,
        "faults": descriptions,
        "table": table,
    }
    write_json(out_dir / RESULTS_JSON, summary)
    write_text(out_dir / RESULTS_MD, fault_markdown(summary))
    failed = [row for row in table for cell in row["cells"].values() if cell["status"] == "failed"]
    display.message(f"wrote {out_dir / RESULTS_MD} and {RESULTS_JSON}" + (f"; {len(failed)} runs FAILED" if failed else ""))
    if interrupted:
        return 130
    return 1 if failed else 0


def _cell(run: FaultRun, result: dict) -> dict:
    """What one run says: each target's pass/fail and numbers, and a stop if any."""
    if result.get("status") != "ok":
        return {"status": "failed", "error": result.get("error"), "targets": [], "stop": None}
    metrics = result["metrics"]
    scenario = load_scenario(str(run.scenario_file))
    rows = summary_rows(scenario, {run.variant: result}, {})
    targets = [{"measure": r["measure"], "target": r["target"], "ours": r["ours"], "pass": r["pass"],
                "truncated": r.get("truncated", False)}
               for r in rows if r["pass"] is not None or r.get("truncated")]
    return {
        "status": "stopped" if metrics.get("stop") else ("truncated" if is_truncated(metrics) else "ok"),
        "stop": metrics.get("stop"),
        "meets_targets": metrics.get("meets_targets"),
        "peak_translational_error_m": metrics.get("peak_translational_error_m"),
        "mean_final_error_m": metrics.get("mean_final_error_m"),
        "peak_axis_error_m": metrics.get("peak_axis_error_m"),
        "sim_time_s": metrics.get("sim_time_s"),
        "targets": targets,
        "metrics": metrics,
    }


def fault_table(runs, plan, results, descriptions, study_names) -> list:
    rows = {}
    for run, job in zip(runs, plan):
        row = rows.setdefault(run.fault, {"fault": run.fault, "description": descriptions[run.fault], "cells": {}})
        row["cells"][run.study] = _cell(run, results.get(job.id, {"status": "failed", "error": "no result"}))
    return list(rows.values())


def _short(cell: dict) -> str:
    if cell["status"] == "failed":
        return f"FAILED ({cell.get('error')})"
    parts = []
    for target in cell["targets"]:
        parts.append(f"{target['measure']}: {target['ours']} {_mark(target)}")
    text = "; ".join(parts) if parts else "-"
    if cell["status"] == "stopped" and cell.get("stop"):
        stop = cell["stop"]
        where = f"joint {stop['joint']}" if stop.get("joint") else (stop.get("signal") or "-")
        text = f"STOPPED at {stop['time_s']:.2f} s ({stop['reason']}, {where}); " + text
    return text


def _mark(target: dict) -> str:
    """holds / MISSED, or TRUNCATED: the run (a quick one) ended before the target's segments did."""
    if target.get("truncated"):
        return "TRUNCATED"
    return "holds" if target["pass"] else "MISSED"


def _verdict(cell: dict) -> str:
    """The table cell: each target, held or missed, with our number; or the stop."""
    if cell["status"] == "failed":
        return "FAILED"
    marks = [f"{_mark(t)} {t['ours'].split(' (')[0].split(', ')[0]}" for t in cell["targets"]]
    text = "; ".join(marks) if marks else "-"
    stop = cell.get("stop")
    if cell["status"] == "stopped" and stop:
        where = f"joint {stop['joint']}" if stop.get("joint") else (stop.get("signal") or "-")
        return f"STOPPED {stop['time_s']:.2f} s, {stop['reason']}, {where}"
    return text


def fault_markdown(summary: dict) -> str:
    studies = summary["studies"]
    lines = [
        "# Chapter 4 targets under sensor and model faults",
        "",
        f"Generated {summary['generated']}" + (" -- QUICK mode: shortened runs, not the thesis's" if summary["quick"]
                                               else "") + (" -- INTERRUPTED" if summary["interrupted"] else ""),
        "",
        "Each cell: each target of that study (heavy-payload: Table 4.1, A-E 2.5 cm and E-F 1 cm; light-payload: "
        "Table 4.3, 2.5 cm; resolution: < 3 mm, Sec. 4.3.3; repeatability: mean final error < 3 mm, Sec. 4.3.4; "
        "ship-motion: the light task on the moving deck, compensated, Table 4.3, 2.5 cm, Sec. 4.3.5), "
        "whether it holds under the fault, and our peak (repeatability: max / mean final error); a run stopped "
        "by a runaway check says when, where and why; TRUNCATED: the run (a quick one) ended before the target's "
        "segments did, so it is neither held nor missed. Fault magnitudes: `shipcrane_drake/data/faults.yaml`, "
        "docs/model.md (\"Sensor and model faults\").",
        "",
        "| fault | " + " | ".join(studies) + " |",
        "|---|" + "---|" * len(studies),
    ]
    for row in summary["table"]:
        cells = []
        for study in studies:
            cell = row["cells"].get(study)
            if cell is None:
                cells.append("-")
                continue
            cells.append(_verdict(cell))
        lines.append(f"| {row['fault']} | " + " | ".join(cells) + " |")
    lines += ["", "## Details", ""]
    for row in summary["table"]:
        lines.append(f"### {row['fault']}: {row['description']}")
        lines.append("")
        for study in studies:
            if study in row["cells"]:
                lines.append(f"- {study}: {_short(row['cells'][study])}")
        lines.append("")
    return "\n".join(lines)


def load_results(out_dir) -> dict:
    return json.loads((Path(out_dir) / RESULTS_JSON).read_text())
