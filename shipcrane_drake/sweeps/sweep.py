"""Running a sweep: its points through the engine into a folder that survives anything.

:func:`open_sweep_folder` prepares ``--out`` (a new sweep, ``--resume`` of
the same spec, or ``--overwrite``) and writes the manifest;
:func:`run_sweep` runs the points that have no record yet on a Dask client
(``engine.cluster.open_client``), writing each point's record and the
tables as its outcome arrives (``sweeps.results``). After Ctrl-C the
table holds every finished point and ``--resume`` runs only the others;
a point whose worker died is retried once, then recorded as ``failed``,
and the sweep goes on.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import datetime
import time
from collections import Counter
from pathlib import Path

from shipcrane_drake.engine.cluster import running_workers
from shipcrane_drake.engine.progress import RunProgress
from shipcrane_drake.engine.runner import Task, run_tasks
from shipcrane_drake.engine.signals import sigterm_as_interrupt
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_folder_path, write_json
from shipcrane_drake.scenarios.scenario import parse_scenario
from shipcrane_drake.studies.quick import planned_duration_s
from shipcrane_drake.sweeps.plan import SweepPlan
from shipcrane_drake.sweeps.point import run_point
from shipcrane_drake.sweeps.results import (
    MANIFEST_FILE,
    POINTS_DIR,
    RESULTS_CSV,
    RESULTS_PARQUET,
    SESSIONS_FILE,
    append_session,
    finished_points,
    records_from_table,
    write_point,
    write_tables,
)


@dataclasses.dataclass
class SweepSummary:
    """What a sweep session did (the tables hold the results)."""

    out_dir: Path
    total: int  # points of the sweep
    done_before: int  # finished in an earlier session (--resume)
    ran: int = 0  # finished in this session
    statuses: Counter = dataclasses.field(default_factory=Counter)  # of every finished point
    wall_time_s: float = 0.0
    interrupted: bool = False
    peak_rss_mb: float = 0.0  # the largest worker peak seen this session
    worker_threads: int = 0  # the cluster's worker threads when the session started (tasks run at once)

    @property
    def runs_per_hour(self) -> float:
        return 3600.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    @property
    def missing(self) -> int:
        return self.total - sum(self.statuses.values())


def open_sweep_folder(out_dir: Path, plan: SweepPlan, resume: bool, overwrite: bool) -> dict:
    """Prepares ``out_dir`` for ``plan``; returns the records of the points already finished there.

    UserInputError: a folder holding another sweep (or any other files)
    without ``--overwrite``; ``--resume`` of a folder holding no sweep or
    a sweep of another spec.
    """
    out_dir = check_folder_path(out_dir)
    manifest_path = out_dir / MANIFEST_FILE
    manifest = plan.manifest()
    if resume:
        if not manifest_path.is_file():
            raise UserInputError(f"--resume: {out_dir} holds no sweep ({MANIFEST_FILE} is missing); "
                                 "drop --resume to start one there")
        try:
            earlier = _read_json(manifest_path)
        except ValueError as error:
            raise UserInputError(f"--resume: {manifest_path} cannot be read ({error})") from error
        same = earlier.get("spec_sha256") == manifest["spec_sha256"] and earlier.get("points") == manifest["points"]
        if not same and not grows(earlier, manifest):
            raise UserInputError(f"--resume: {out_dir} holds a sweep of another spec ({earlier.get('spec_name')!r}, "
                                 "or the spec file changed); resume with the spec it was started with, or give "
                                 "another --out")
        if not same:  # the design grew: the earlier points are the first ones of the new plan, as they were run
            write_json(manifest_path, manifest)
        records = finished_points(out_dir)
        if not records:  # a committed result keeps its table, not its points/: rebuild them from it
            records = records_from_table(out_dir, manifest)
            for record in records.values():
                write_point(out_dir, record)
        return records
    if out_dir.exists() and any(out_dir.iterdir()):
        if not overwrite:
            held = "a sweep" if manifest_path.is_file() else "files"
            raise UserInputError(f"--out {out_dir}: the folder holds {held} already; pass --resume to finish that "
                                 "sweep, --overwrite to start again, or choose another --out")
        for name in (MANIFEST_FILE, RESULTS_CSV, RESULTS_PARQUET, SESSIONS_FILE):
            (out_dir / name).unlink(missing_ok=True)
        shutil.rmtree(out_dir / POINTS_DIR, ignore_errors=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(manifest_path, manifest)
    return {}


def grows(earlier: dict, manifest: dict) -> bool:
    """The new manifest is the earlier sweep with more samples, its points the earlier ones first.

    Only ``design.samples`` may differ (and the spec file's text, e.g. its
    comments), and every earlier point must be the new plan's point of the
    same index, value for value: true of a Monte Carlo design (its draws are
    a stream, so more samples only append), not of a Latin hypercube (which
    restratifies) or a Sobol' or Morris design.
    """
    def without_samples(spec: dict) -> dict:
        spec = json.loads(json.dumps(spec))
        (spec.get("design") or {}).pop("samples", None)
        return spec

    old_points, new_points = earlier.get("points") or [], manifest.get("points") or []
    return (len(new_points) > len(old_points) and new_points[:len(old_points)] == old_points
            and without_samples(earlier.get("spec") or {}) == without_samples(manifest.get("spec") or {}))


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def _planned_s(plan: SweepPlan) -> dict:
    """run label -> simulated seconds of one of its points (for the ETA)."""
    out = {}
    for run in plan.runs:
        scenario, _, problems = parse_scenario(run.text, run.source, run.overrides, run.base_dir)
        out[run.label] = 0.0 if problems or scenario is None else planned_duration_s(scenario, scenario.variant(run.variant))
    return out


def point_record(document: dict, outcome) -> dict:
    """The record of a finished point (a results row plus the run's whole metrics)."""
    record = {key: document[key] for key in ("point", "sample", "run", "scenario", "variant", "values")}
    record["overrides"] = document["overrides"]
    if outcome.ok:
        value = outcome.value
        record.update(status=value["status"], error=value["error"], collected=value["collected"],
                      metrics_json=value["metrics_json"])
    else:
        record.update(status="failed", error=outcome.error, collected={}, metrics_json=None,
                      traceback=outcome.traceback)
    record.update(wall_time_s=outcome.wall_time_s, worker=outcome.worker, attempts=outcome.attempts,
                  peak_rss_mb=outcome.peak_rss_mb)
    return record


def _line(record: dict, first_metric: str) -> str:
    text = f"point {record['point']} [{record['run']}]: {record['status']} in {record['wall_time_s']:.1f} s"
    value = (record.get("collected") or {}).get(first_metric)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        text += f", {first_metric} = {value:.4g}"
    if record["status"] in ("failed", "stopped") and record.get("error"):
        text += f": {record['error']}"
    if record.get("attempts", 1) > 1:
        text += f" (attempt {record['attempts']})"
    return text


def run_sweep(plan: SweepPlan, out_dir: Path, client, records: dict, stream=None) -> SweepSummary:
    """Runs the points of ``plan`` that have no record in ``records`` on ``client``, into ``out_dir``."""
    out_dir = Path(out_dir)
    manifest = plan.manifest()
    records = dict(records)
    todo = [d for d in plan.points if d["point"] not in records]
    summary = SweepSummary(out_dir, len(plan.points), len(records), statuses=Counter(r["status"] for r in records.values()))
    planned = _planned_s(plan)
    tasks = [Task(d["point"], run_point, (d,), scenario=f"point {d['point']}", variant=d["run"],
                  planned_s=planned.get(d["run"], 0.0)) for d in todo]
    by_id = {d["point"]: d for d in todo}
    progress = RunProgress(len(tasks), stream=stream, planned_s={t.id: t.planned_s for t in tasks if t.planned_s},
                           title=f"sweep {plan.spec.name}")
    first_metric = plan.spec.metrics[0]

    def on_outcome(outcome):
        record = point_record(by_id[outcome.task.id], outcome)
        write_point(out_dir, record)
        records[record["point"]] = record
        write_tables(out_dir, records, manifest)
        summary.ran += 1
        summary.statuses[record["status"]] += 1
        if record["peak_rss_mb"] == record["peak_rss_mb"]:
            summary.peak_rss_mb = max(summary.peak_rss_mb, record["peak_rss_mb"])
        return _line(record, first_metric), record["status"] != "failed"

    started_utc = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    summary.worker_threads = sum(running_workers(client).values()) if tasks else 0
    start = time.monotonic()
    try:
        if not tasks and records:
            write_tables(out_dir, records, manifest)
        with sigterm_as_interrupt():  # `kill` (SIGTERM) stops the sweep as Ctrl-C does
            run_tasks(client, tasks, on_outcome, progress=progress, recycle_after=plan.spec.recycle_after or None)
    except KeyboardInterrupt:
        summary.interrupted = True
        # Ctrl-C may land between a point's record and the tables' rewrite:
        # the records on disk are the truth, so the tables are made from them.
        on_disk = finished_points(out_dir)
        write_tables(out_dir, on_disk, manifest)
        summary.statuses = Counter(r["status"] for r in on_disk.values())
        summary.ran = len(on_disk) - summary.done_before
    finally:
        summary.wall_time_s = time.monotonic() - start
        progress.close()
        if summary.ran:
            # The sweep's own rate (elapsed time, workers busy or not), which the
            # points' wall times alone cannot give: `sweep analyse` reports it.
            append_session(out_dir, {
                "started_utc": started_utc, "elapsed_s": round(summary.wall_time_s, 3),
                "worker_threads": summary.worker_threads, "points_ran": summary.ran,
                "runs_per_hour": round(summary.runs_per_hour, 2), "interrupted": summary.interrupted,
                "peak_worker_rss_mb": round(summary.peak_rss_mb, 1)})
    return summary
