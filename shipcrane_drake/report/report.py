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

``quick=True`` shortens every run for a smoke test (see :data:`QUICK_RULES`);
the report says so in its heading. Return value: 0 if every job ran (whether
the targets are met is reported, not an error), 1 if any failed.
"""

from __future__ import annotations

import concurrent.futures as cf
from concurrent.futures.process import BrokenProcessPool
import dataclasses
import datetime
import html
import json
import math
import multiprocessing
import os
import queue as queue_module
import re
import shutil
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Optional

from shipcrane_drake.errors import UserInputError

QUICK_DURATION_S = 8.0
QUICK_EXTRACTION_DURATION_S = 16.0
QUICK_REPEATABILITY_MOVES = 3
QUICK_RULES = (
    f"every run is cut to at most {QUICK_DURATION_S:g} s of simulated time, except: "
    f"repeatability runs only its first {QUICK_REPEATABILITY_MOVES} moves (to the end of their settling), "
    f"and friction extraction runs {QUICK_EXTRACTION_DURATION_S:g} s (it needs joint 6 moving for longer "
    "than the estimator's learning transient)"
)
PROGRESS_INTERVAL_S = 0.5  # wall time between a worker's progress messages
STATUS_INTERVAL_S = 30.0  # non-interactive status lines
RUN_LOG = "run.log"
REPLAY_FILE = "replay.html"


# --------------------------------------------------------------------------
# Jobs (run in the worker processes)
# --------------------------------------------------------------------------
@dataclasses.dataclass
class Job:
    id: int
    scenario: str
    variant: str
    directory: Path
    estimate_s: float = 0.0  # simulated time expected (for ordering)
    attempts: int = 0


_QUEUE = None


def _init_worker(progress_queue) -> None:
    global _QUEUE
    _QUEUE = progress_queue


def _send(message) -> None:
    if _QUEUE is not None:
        try:
            _QUEUE.put_nowait(message)
        except Exception:  # progress is best effort
            pass


def apply_quick(scenario, variant) -> list[str]:
    """Shortens a scenario's run in place for quick mode; returns what changed."""
    changes = []
    if scenario.repeatability is not None:
        if scenario.repeatability.count > QUICK_REPEATABILITY_MOVES:
            changes.append(f"repeatability.count {scenario.repeatability.count} -> {QUICK_REPEATABILITY_MOVES}")
            scenario.repeatability.count = QUICK_REPEATABILITY_MOVES
        if variant.max_segments is not None and variant.max_segments > QUICK_REPEATABILITY_MOVES:
            changes.append(f"max_segments {variant.max_segments} -> {QUICK_REPEATABILITY_MOVES}")
            variant.max_segments = QUICK_REPEATABILITY_MOVES
        # a little past the last settling, so that its final sample is logged
        config = scenario.diagram_config(variant)
        scenario.duration_s = scenario.duration_for(config) + 2 * config.log_period_s
        return changes
    cap = QUICK_EXTRACTION_DURATION_S if scenario.analysis == "friction_extraction" else QUICK_DURATION_S
    full = scenario.duration_for(scenario.diagram_config(variant))
    if full > cap:
        changes.append(f"duration_s {full:g} -> {cap:g}")
        scenario.duration_s = cap
    return changes


def _redirect_output(path: Path) -> None:
    """The worker's stdout and stderr (Python and C++) into ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(handle, 1)
    os.dup2(handle, 2)
    os.close(handle)


def run_job(job_id: int, scenario_name: str, variant_name: str, directory: str, quick: bool,
            redirect: bool = True, replays: bool = True) -> dict:
    """One (scenario, variant): simulate, write, plot (and, for a scenario's
    main variant when ``replays``, its 3D replay). Never raises."""
    start = time.monotonic()
    directory = Path(directory)
    out = {"id": job_id, "scenario": scenario_name, "variant": variant_name, "status": "failed",
           "quick_changes": [], "figures": [], "figure_error": None, "error": None, "traceback": None}
    try:
        directory.mkdir(parents=True, exist_ok=True)
        for stale in ("metrics.json", "timeseries.npz", REPLAY_FILE):  # never report an earlier run's files
            (directory / stale).unlink(missing_ok=True)
        if redirect:
            _redirect_output(directory / RUN_LOG)
        _send(("start", job_id, os.getpid(), time.time()))
        import matplotlib

        matplotlib.use("Agg")
        from shipcrane_drake.report.run_files import write_run
        from shipcrane_drake.scenarios.checks import scenario_problems
        from shipcrane_drake.scenarios.scenario import load_scenario
        from shipcrane_drake.studies.run import run_study

        scenario = load_scenario(scenario_name)
        variant = scenario.variant(variant_name)
        if quick:
            out["quick_changes"] = apply_quick(scenario, variant)
        problems = scenario_problems(scenario)
        if problems:
            raise ValueError(f"scenario {scenario_name!r} is not valid: " + "; ".join(problems))
        last = [0.0]

        def progress(t, t_end, wall):
            now = time.monotonic()
            if now - last[0] >= PROGRESS_INTERVAL_S or t >= t_end:
                last[0] = now
                _send(("progress", job_id, t, t_end, wall))

        view = _replay_view() if replays and variant_name == scenario.variants[0].name else None
        run = run_study(scenario, variant, progress=progress, visualization=view)
        write_run(run, directory)
        if view is not None:
            _write_replay(view, directory, out)
        out["metrics"] = run.metrics
        out["status"] = "ok"
        try:
            from shipcrane_drake.viz.plots.run_figures import save_run_figures

            out["figures"] = [str(Path(p).relative_to(directory)) for p in save_run_figures(run, directory)]
        except Exception as error:  # the run is still good
            out["figure_error"] = f"{type(error).__name__}: {error}"
            traceback.print_exc()
    except BaseException as error:  # KeyboardInterrupt included: report, don't hang the pool
        out["error"] = f"{type(error).__name__}: {error}"
        out["traceback"] = traceback.format_exc()
        traceback.print_exc()
    out["wall_time_s"] = time.monotonic() - start
    sys.stdout.flush()
    sys.stderr.flush()
    return out


def _replay_view():
    from shipcrane_drake.viz.arm_view import REPLAY_PUBLISH_PERIOD_S, ArmView, start_meshcat

    return ArmView(start_meshcat(), publish_period_s=REPLAY_PUBLISH_PERIOD_S, record=True)


def _write_replay(view, directory: Path, out: dict) -> None:
    """The main variant's 3D replay (visualization.ArmView); a failure leaves the run good."""
    try:
        start = time.monotonic()
        path = view.write_replay(directory / REPLAY_FILE)
        out.update(replay=REPLAY_FILE, replay_bytes=path.stat().st_size, replay_write_s=time.monotonic() - start)
    except Exception as error:
        out["replay_error"] = f"{type(error).__name__}: {error}"
        traceback.print_exc()


# --------------------------------------------------------------------------
# The progress display (parent)
# --------------------------------------------------------------------------
class ReportProgress:
    """One status line for all jobs, plus one line per finished job."""

    def __init__(self, total: int, stream=None):
        self.stream = stream or sys.stderr
        self.interactive = self.stream.isatty()
        self.total = total
        self.done = 0
        self.failed = 0
        self.running = {}  # job id -> [label, t, t_end]
        self.start = time.monotonic()
        self._last_status = 0.0
        self._closed = False
        self._lock = threading.Lock()

    def elapsed(self) -> str:
        seconds = int(time.monotonic() - self.start)
        return f"{seconds // 60:d}:{seconds % 60:02d}"

    def started(self, job: Job) -> None:
        with self._lock:
            self.running.setdefault(job.id, [f"{job.scenario}/{job.variant}", 0.0, float("nan")])

    def progress(self, job_id: int, t: float, t_end: float) -> None:
        with self._lock:
            if job_id in self.running:
                self.running[job_id][1:] = [t, t_end]

    def finished(self, job: Job, line: str, ok: bool) -> None:
        with self._lock:
            self.running.pop(job.id, None)
            self.done += 1
            self.failed += 0 if ok else 1
            self._write_line(f"[{self.done}/{self.total} {self.elapsed()}] {line}")

    def message(self, line: str) -> None:
        with self._lock:
            self._write_line(line)

    def _status_text(self) -> str:
        parts = [f"report: {self.done}/{self.total} done" + (f" ({self.failed} failed)" if self.failed else ""),
                 f"{len(self.running)} running", f"elapsed {self.elapsed()}"]
        jobs = []
        for label, t, t_end in self.running.values():
            jobs.append(f"{label} {t:.0f}/{t_end:.0f} s" if t_end == t_end else f"{label} starting")
        return ", ".join(parts) + (" | " + "; ".join(jobs) if jobs else "")

    def _write_line(self, line: str) -> None:
        if self.interactive:
            self.stream.write("\r\033[K" + line + "\n")
            if not self._closed:
                self._draw()
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def _draw(self) -> None:
        width = shutil.get_terminal_size((120, 20)).columns
        text = self._status_text()
        if len(text) > width - 1:
            text = text[: width - 4] + "..."
        self.stream.write("\r\033[K" + text)
        self.stream.flush()

    def refresh(self) -> None:
        with self._lock:
            now = time.monotonic()
            if self.interactive:
                self._draw()
            elif now - self._last_status >= STATUS_INTERVAL_S:
                self._last_status = now
                self.stream.write(self._status_text() + "\n")
                self.stream.flush()

    def close(self) -> None:
        self._closed = True
        if self.interactive:
            self.stream.write("\r\033[K")
            self.stream.flush()


def _finished_line(job: Job, result: dict) -> str:
    if result.get("status") != "ok":
        return f"{job.scenario} [{job.variant}] FAILED after {result.get('wall_time_s', 0):.1f} s: {result.get('error')}"
    m = result["metrics"]
    extra = ""
    if "mean_final_error_m" in m:
        extra = f", mean final error {1000 * m['mean_final_error_m']:.2f} mm"
    if "mean_percent_error" in m:
        extra = f", Eq. 4.4 error {m['mean_percent_error']:.2f} %"
    return (
        f"{job.scenario} [{job.variant}]: {result['wall_time_s']:.1f} s wall, {m['sim_time_s']:.1f} s simulated "
        f"({m['realtime_factor']:.2f}x real time), peak {100 * m['peak_translational_error_m']:.2f} cm{extra}, "
        f"targets {'met' if m['meets_targets'] else 'MISSED'}"
        + ("" if not result.get("figure_error") else f" (figures failed: {result['figure_error']})")
    )


# --------------------------------------------------------------------------
# Running the jobs (parent)
# --------------------------------------------------------------------------
def _plan(out_dir: Path, studies: Optional[list[str]]) -> list[Job]:
    from shipcrane_drake.scenarios.scenario import bundled_scenarios, load_scenario

    bundled = bundled_scenarios()
    names = list(bundled)
    if studies:
        unknown = [s for s in studies if s not in bundled]
        if unknown:
            raise UserInputError(f"--study {', '.join(unknown)}: not a bundled scenario; bundled are {sorted(bundled)}")
        names = [n for n in names if n in set(studies)]
    scenarios = sorted(((name, load_scenario(name)) for name in names), key=lambda p: (_section_key(p[1].study), p[0]))
    jobs = []
    for name, scenario in scenarios:
        for variant in scenario.variants:
            try:
                estimate = sum(c.total_s for c in scenario.diagram_config(variant).commands)
            except Exception:
                estimate = 0.0
            jobs.append(Job(len(jobs), name, variant.name, out_dir / name / variant.name, estimate))
    return jobs


def _section_key(study: str) -> tuple:
    """'Sec. 4.3.10' -> (4, 3, 10): thesis order; unnumbered last."""
    numbers = re.findall(r"\d+", study or "")
    return tuple(int(n) for n in numbers) if numbers else (float("inf"),)


def _drain(progress_queue, display: ReportProgress, jobs_by_id: dict, started: set) -> None:
    while True:
        try:
            message = progress_queue.get_nowait()
        except (queue_module.Empty, OSError, EOFError, ValueError):
            return
        kind, job_id = message[0], message[1]
        if kind == "start":
            started.add(job_id)
            display.started(jobs_by_id[job_id])
        elif kind == "progress":
            display.progress(job_id, message[2], message[3])


def _run_jobs(jobs: list[Job], workers: int, quick: bool, display: ReportProgress, replays: bool = True) -> dict:
    """Runs the jobs in a process pool; returns job id -> result dict."""
    results = {}
    jobs_by_id = {job.id: job for job in jobs}
    pending = sorted(jobs, key=lambda j: -j.estimate_s)  # longest first: less idle time at the end
    context = multiprocessing.get_context("spawn")
    while pending:
        progress_queue = context.Queue()
        started: set = set()
        with cf.ProcessPoolExecutor(
            max_workers=max(1, min(workers, len(pending))), mp_context=context, max_tasks_per_child=1,
            initializer=_init_worker, initargs=(progress_queue,),
        ) as pool:
            futures = {}
            for job in pending:
                job.attempts += 1
                futures[pool.submit(run_job, job.id, job.scenario, job.variant, str(job.directory), quick,
                                    replays=replays)] = job
            pending = []
            try:
                while futures:
                    done, _ = cf.wait(futures, timeout=0.25, return_when=cf.FIRST_COMPLETED)
                    _drain(progress_queue, display, jobs_by_id, started)
                    for future in done:
                        job = futures.pop(future)
                        try:
                            result = future.result()
                        except BrokenProcessPool as error:
                            if job.id in started or job.attempts >= 2:
                                result = {"status": "failed", "wall_time_s": 0.0,
                                          "error": f"the worker process died ({error}); see {job.directory / RUN_LOG}"}
                            else:  # never started: the pool broke under it, run it again
                                pending.append(job)
                                continue
                        except Exception as error:
                            result = {"status": "failed", "wall_time_s": 0.0, "error": f"{type(error).__name__}: {error}"}
                        results[job.id] = result
                        display.finished(job, _finished_line(job, result), result.get("status") == "ok")
                    display.refresh()
            except KeyboardInterrupt:
                for future, job in futures.items():
                    future.cancel()
                    results.setdefault(job.id, {"status": "failed", "wall_time_s": 0.0, "error": "interrupted (Ctrl-C)"})
                pool.shutdown(wait=False, cancel_futures=True)
                raise
        progress_queue.close()
    return results


# --------------------------------------------------------------------------
# The document: blocks rendered to Markdown and HTML
# --------------------------------------------------------------------------
class Document:
    """A list of blocks, rendered to Markdown and to self-contained HTML."""

    def __init__(self):
        self.blocks = []

    def heading(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def para(self, text: str):
        self.blocks.append(("p", text))

    def bullets(self, items: list[str]):
        if items:
            self.blocks.append(("ul", list(items)))

    def table(self, header: list[str], rows: list[list[str]]):
        if rows:
            self.blocks.append(("table", header, rows))

    def image(self, path: str, caption: str):
        self.blocks.append(("img", path, caption))

    def code(self, text: str):
        self.blocks.append(("pre", text))

    # ---- Markdown -------------------------------------------------------
    def markdown(self) -> str:
        out = []
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                out.append("#" * block[1] + " " + block[2])
            elif kind == "p":
                out.append(block[1])
            elif kind == "ul":
                out.append("\n".join(f"- {item}" for item in block[1]))
            elif kind == "table":
                header, rows = block[1], block[2]
                cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa: E731
                lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
                lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
                out.append("\n".join(lines))
            elif kind == "img":
                alt = block[2].replace("[", "(").replace("]", ")")
                out.append(f"![{alt}]({block[1]})\n\n*{block[2]}*")
            elif kind == "pre":
                out.append("```\n" + block[1] + "\n```")
        return "\n\n".join(out) + "\n"

    # ---- HTML -----------------------------------------------------------
    @staticmethod
    def _inline(text: str) -> str:
        text = html.escape(str(text), quote=False)
        text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
        text = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", text)
        text = re.sub(r"(?<![\w*])\*([^*]+)\*(?![\w*])", r"<em>\1</em>", text)
        text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', text)
        return text

    def html(self, title: str) -> str:
        body = []
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                level = block[1]
                anchor = re.sub(r"[^a-z0-9]+", "-", block[2].lower()).strip("-")
                body.append(f'<h{level} id="{anchor}">{self._inline(block[2])}</h{level}>')
            elif kind == "p":
                body.append(f"<p>{self._inline(block[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{self._inline(i)}</li>" for i in block[1]) + "</ul>")
            elif kind == "table":
                header, rows = block[1], block[2]
                head = "".join(f"<th>{self._inline(h)}</th>" for h in header)
                lines = "".join("<tr>" + "".join(f"<td>{self._inline(c)}</td>" for c in row) + "</tr>" for row in rows)
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{lines}</tbody></table>")
            elif kind == "img":
                src = html.escape(block[1], quote=True)
                body.append(
                    f'<figure><a href="{src}"><img src="{src}" alt="{html.escape(block[2], quote=True)}"></a>'
                    f"<figcaption>{self._inline(block[2])}</figcaption></figure>"
                )
            elif kind == "pre":
                body.append(f"<pre>{html.escape(block[1])}</pre>")
        style = (
            "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}"
            "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
            "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left;vertical-align:top}"
            "th{background:#eee}tr:nth-child(even) td{background:#fafafa}"
            "img{max-width:100%;border:1px solid #ddd}figure{margin:1.2em 0}figcaption{font-size:0.85em;color:#555}"
            "code,pre{background:#f4f4f4;font-size:0.9em}pre{padding:0.6em;overflow-x:auto}"
        )
        return (
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{style}</style>\n</head>\n<body>\n"
            + "\n".join(body)
            + "\n</body>\n</html>\n"
        )


# --------------------------------------------------------------------------
# Numbers and findings
# --------------------------------------------------------------------------
def _cm(value) -> str:
    return "-" if value is None or not _finite(value) else f"{100 * value:.2f} cm"


def _mm(value) -> str:
    return "-" if value is None or not _finite(value) else f"{1000 * value:.2f} mm"


def _deg(value) -> str:
    return "-" if value is None or not _finite(value) else f"{value:.2f} deg"


def _finite(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _ratio(a, b):
    if a is None or b is None or not _finite(a) or not _finite(b) or b == 0:
        return None
    return float(a) / float(b)


def _x(value) -> str:
    return "-" if value is None else f"{value:.2f}x"


def _yes_no(value) -> str:
    return "-" if value is None else ("pass" if value else "**FAIL**")


_SPAN = re.compile(r"^([A-Z])\s*-\s*([A-Z])")


def _span_of(segment_names: list[str]) -> Optional[str]:
    """'A-E' for segments A-B ... D-E raise."""
    first, last = _SPAN.match(segment_names[0] or ""), _SPAN.match(segment_names[-1] or "")
    return f"{first.group(1)}-{last.group(2)}" if first and last else None


def _variant_roles(scenario, results_by_variant: dict) -> dict:
    """role -> variant name: base (the first), no_compensation, frictionless,
    ship_uncompensated, no_ship (from the variants' switches in the metrics)."""
    roles = {}
    base_name = scenario.variants[0].name
    base = results_by_variant.get(base_name)
    if base is None:
        return roles
    roles["base"] = base_name
    bm = base["metrics"]
    for name, result in results_by_variant.items():
        if name == base_name:
            continue
        m = result["metrics"]
        if m["plant_friction"] and not m["friction_compensation"] and bm["friction_compensation"]:
            roles.setdefault("no_compensation", name)
        elif not m["plant_friction"] and bm["plant_friction"]:
            roles.setdefault("frictionless", name)
        elif bm["ship_motion"] and not m["ship_motion"]:
            roles.setdefault("no_ship", name)
        elif bm["ship_motion"] and m["ship_motion"] and bm["ship_compensation"] and not m["ship_compensation"]:
            roles.setdefault("ship_uncompensated", name)
    return roles


def _finding(study, name, thesis, ours, criterion, reproduced, numbers=None) -> dict:
    verdict = {True: "reproduced", False: "NOT reproduced", None: "not judged"}[reproduced]
    return {"study": study, "finding": name, "thesis": thesis, "ours": ours, "criterion": criterion,
            "reproduced": reproduced, "verdict": verdict, "numbers": numbers or {}}


def _segment_ratio(base, other):
    """(largest per-segment ratio other/base of the peak translational errors, segment)."""
    peaks = {s["name"]: s["peak_translational_error_m"] for s in base["segments"]}
    best = (None, None)
    for s in other["segments"]:
        r = _ratio(s["peak_translational_error_m"], peaks.get(s["name"]))
        if r is not None and (best[0] is None or r > best[0]):
            best = (r, s["name"])
    return best


def measure_findings(scenario, results_by_variant: dict, records: dict) -> list[dict]:
    """The thesis's qualitative findings of one study, measured on our runs."""
    study = scenario.name
    roles = _variant_roles(scenario, results_by_variant)
    if "base" not in roles:
        return []
    base = results_by_variant[roles["base"]]["metrics"]
    findings = []
    from shipcrane_drake.model.parameters import thesis_results

    thesis = thesis_results()
    mm = 1000.0

    if "no_compensation" in roles:
        other = results_by_variant[roles["no_compensation"]]["metrics"]
        peak_ratio = _ratio(other["peak_translational_error_m"], base["peak_translational_error_m"])
        mean_ratio = _ratio(other["mean_translational_error_m"], base["mean_translational_error_m"])
        seg_ratio, seg_name = _segment_ratio(base, other)
        exceeds = not other["meets_targets"]
        numbers = {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio, "max_segment_ratio": seg_ratio,
                   "max_segment": seg_name, "no_compensation_exceeds_target": exceeds}
        ours = (
            f"without compensation peak {_cm(other['peak_translational_error_m'])} vs "
            f"{_cm(base['peak_translational_error_m'])} ({_x(peak_ratio)}), mean ratio {_x(mean_ratio)}; "
            f"largest per-segment ratio {_x(seg_ratio)} ({seg_name}); "
            f"without compensation the targets are {'missed' if exceeds else 'still met'}"
        )
        if scenario.analysis == "repeatability":
            pass  # judged on the final errors below
        elif study == "heavy-payload" or scenario.thesis_result == "heavy-payload":
            ok = seg_ratio is not None and seg_ratio >= 5 and peak_ratio is not None and peak_ratio >= 2 and exceeds
            findings.append(_finding(
                study, "friction compensation vs none",
                "without compensation the error grows 'by nearly a factor of 10 in some parts' and exceeds the "
                "target (Fig. 4.5)", ours,
                "peak ratio >= 2 (several-fold), largest per-segment ratio >= 5 (nearly 10x in parts), "
                "uncompensated run misses its targets", ok, numbers))
        elif scenario.analysis == "resolution":
            pass  # judged on the step response below
        else:
            findings.append(_finding(
                study, "friction compensation vs none",
                "not run by the thesis for this task (Sec. 4.3.1 and 4.4: compensation is critical)", ours,
                "informational", None, numbers))

    if "frictionless" in roles:
        other = results_by_variant[roles["frictionless"]]["metrics"]
        peak_ratio = _ratio(base["peak_translational_error_m"], other["peak_translational_error_m"])
        mean_ratio = _ratio(base["mean_translational_error_m"], other["mean_translational_error_m"])
        ok = None
        if peak_ratio is not None and mean_ratio is not None:
            ok = 0.8 <= peak_ratio <= 1.25 and 0.8 <= mean_ratio <= 1.25
        findings.append(_finding(
            study, "compensated vs frictionless plant",
            "'the friction compensation allows the mechanical system to behave very nearly like a frictionless "
            "system' (Fig. 4.5): ratio ~1",
            f"compensated / frictionless: peak {_cm(base['peak_translational_error_m'])} / "
            f"{_cm(other['peak_translational_error_m'])} = {_x(peak_ratio)}, mean ratio {_x(mean_ratio)}",
            "peak and mean ratios within 0.8-1.25", ok, {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio}))

    if "no_ship" in roles:
        none = results_by_variant[roles["no_ship"]]["metrics"]
        if "ship_uncompensated" in roles:
            unc = results_by_variant[roles["ship_uncompensated"]]["metrics"]
            ratio = _ratio(unc["peak_translational_error_m"], none["peak_translational_error_m"])
            seg_ratio, seg_name = _segment_ratio(none, unc)
            findings.append(_finding(
                study, "uncompensated ship motion vs no ship motion",
                "'without compensation, the peak tracking error is nearly doubled' (Fig. 4.13): ratio ~2",
                f"peak {_cm(unc['peak_translational_error_m'])} vs {_cm(none['peak_translational_error_m'])}: "
                f"{_x(ratio)} (mean ratio {_x(_ratio(unc['mean_translational_error_m'], none['mean_translational_error_m']))}, "
                f"largest per-segment peak ratio {_x(seg_ratio)} in {seg_name})",
                "peak ratio within 1.5-2.5", None if ratio is None else 1.5 <= ratio <= 2.5,
                {"peak_ratio": ratio, "max_segment_ratio": seg_ratio, "max_segment": seg_name}))
        peak_ratio = _ratio(base["peak_translational_error_m"], none["peak_translational_error_m"])
        mean_ratio = _ratio(base["mean_translational_error_m"], none["mean_translational_error_m"])
        ok = None if peak_ratio is None or mean_ratio is None else (
            0.9 <= peak_ratio <= 1.1 and 0.9 <= mean_ratio <= 1.1)
        findings.append(_finding(
            study, "compensated ship motion vs no ship motion",
            "'the peak and average tracking errors ... are virtually identical to those in the case with no ship "
            "motion' (Fig. 4.13): ratio ~1",
            f"peak {_cm(base['peak_translational_error_m'])} vs {_cm(none['peak_translational_error_m'])}: "
            f"{_x(peak_ratio)}, mean ratio {_x(mean_ratio)}",
            "peak and mean ratios within 0.9-1.1", ok, {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio}))

    if scenario.analysis == "repeatability":
        findings.append(_finding(
            study, "repeatability with compensation",
            f"max {mm * thesis.results['repeatability'].max_final_error_m:.1f} mm, mean "
            f"{mm * thesis.results['repeatability'].mean_final_error_m:.1f} mm (Table 4.5); target mean < "
            f"{mm * thesis.targets['repeatability_mean'].translational_m:g} mm",
            f"{len(base.get('final_errors_m', []))} moves: max {_mm(base.get('max_final_error_m'))}, "
            f"mean {_mm(base.get('mean_final_error_m'))}",
            f"mean final error < {mm * thesis.targets['repeatability_mean'].translational_m:g} mm",
            bool(base.get("meets_repeatability_target")),
            {"max_m": base.get("max_final_error_m"), "mean_m": base.get("mean_final_error_m")}))
        if "no_compensation" in roles:
            other = results_by_variant[roles["no_compensation"]]["metrics"]
            ratio = _ratio(other.get("mean_final_error_m"), base.get("mean_final_error_m"))
            target = thesis.targets["repeatability_mean"].translational_m
            ok = None if ratio is None else (ratio >= 5 and other.get("mean_final_error_m", 0) > target)
            findings.append(_finding(
                study, "repeatability without compensation",
                f"max {mm * thesis.results['repeatability'].max_final_error_uncompensated_m:.1f} mm, mean "
                f"{mm * thesis.results['repeatability'].mean_final_error_uncompensated_m:.1f} mm (Table 4.5): "
                f"~13x the compensated mean, above the {mm * target:g} mm target",
                f"{len(other.get('final_errors_m', []))} moves: max {_mm(other.get('max_final_error_m'))}, "
                f"mean {_mm(other.get('mean_final_error_m'))}; mean ratio to compensated {_x(ratio)}",
                f"mean ratio >= 5 and uncompensated mean > {mm * target:g} mm", ok, {"mean_ratio": ratio}))

    if scenario.analysis == "resolution":
        from shipcrane_drake.viz.plots.run_view import step_fractions, view_of_record

        fractions = {}
        for name, record in records.items():
            values = step_fractions(view_of_record(record, axis=scenario.resolution_axis))
            fractions[name] = sum(values) / len(values) if values else None
        base_fraction = fractions.get(roles["base"])
        base_peak = base.get("peak_axis_error_m")
        findings.append(_finding(
            study, "resolution with compensation",
            "tracks the 1 cm square wave with < 3 mm error (Fig. 4.9)",
            f"peak error along the axis {_mm(base_peak)}, peak translational {_mm(base['peak_translational_error_m'])}; "
            f"travels {'-' if base_fraction is None else f'{100 * base_fraction:.0f} %'} of each commanded step",
            f"peak error < {mm * thesis.targets['resolution'].translational_m:g} mm",
            None if base_peak is None else base["peak_translational_error_m"] < thesis.targets["resolution"].translational_m,
            {"step_fraction": base_fraction}))
        if "no_compensation" in roles:
            other = results_by_variant[roles["no_compensation"]]["metrics"]
            fraction = fractions.get(roles["no_compensation"])
            findings.append(_finding(
                study, "resolution without compensation",
                "'the control system is virtually unresponsive to a 1cm Cartesian trajectory at this frequency' (Fig. 4.9)",
                f"travels {'-' if fraction is None else f'{100 * fraction:.0f} %'} of each commanded step "
                f"(compensated: {'-' if base_fraction is None else f'{100 * base_fraction:.0f} %'}); "
                f"peak error along the axis {_mm(other.get('peak_axis_error_m'))}",
                "mean fraction of each step travelled < 25 %", None if fraction is None else fraction < 0.25,
                {"step_fraction": fraction}))

    if scenario.analysis == "friction_extraction":
        value = base.get("mean_percent_error")
        target = base.get("target_percent_error")
        findings.append(_finding(
            study, "extracted friction model accuracy (Eq. 4.4)",
            f"mean error {thesis.results['friction-extraction'].mean_percent_error:g} % (Table 4.8): "
            "'better than 99% accuracy'",
            f"mean error {'-' if value is None else f'{value:.3g} %'}; fitted sigma "
            f"{_fmt_list(base.get('fitted_sigma'))} vs true {_fmt_list(base.get('true_sigma'))}",
            f"mean error < {target:g} %" if target else "informational",
            None if value is None or not target else value < target, {"mean_percent_error": value}))

    if scenario.analysis == "tracking" and study in ("heavy-payload", "light-payload"):
        if study == "heavy-payload":
            value = base["peak_orientation_error_deg"]
            findings.append(_finding(
                study, "orientation error", "'the peak angular tracking error is less than 1 deg' (Sec. 4.3.1)",
                f"peak orientation error {_deg(value)}", "< 1 deg", value < 1.0, {"peak_deg": value}))
        else:
            joints = base.get("peak_joint_error_deg") or []  # deg, metres for the prismatic joint 3
            if joints:
                from shipcrane_drake.model.parameters import manipulator_parameters

                prismatic = manipulator_parameters().is_prismatic()
                value, joint = max((v, j + 1) for j, v in enumerate(joints) if not prismatic[j])
                per_joint = ", ".join(
                    f"q{j + 1} {1000 * v:.2f} mm" if prismatic[j] else f"q{j + 1} {v:.2f} deg"
                    for j, v in enumerate(joints))
                findings.append(_finding(
                    study, "peak joint error", "1.04 deg, in joint 6 during B-C (Sec. 4.3.2)",
                    f"{value:.2f} deg in joint {joint} ({per_joint})",
                    "informational", None, {"peak_deg": value, "joint": joint}))
    return findings


def _fmt_list(values) -> str:
    if not values:
        return "-"
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def summary_rows(scenario, results_by_variant: dict, errors: dict) -> list[dict]:
    """Rows of the summary table for one study (its main variant)."""
    from shipcrane_drake.model.parameters import thesis_results

    data = thesis_results()
    thesis = data.results.get(scenario.thesis_result)
    base_name = scenario.variants[0].name
    base = results_by_variant.get(base_name)
    rows = []
    source = thesis.source if thesis else "-"

    def row(measure, target, thesis_text, ours, passed):
        rtf = None if base is None else base["metrics"]["realtime_factor"]
        rows.append({"study": f"{scenario.study} {scenario.name}", "measure": measure, "target": target,
                     "thesis": thesis_text, "ours": ours, "pass": passed, "realtime_factor": rtf})

    if base is None:
        row("(all)", "-", "-", f"FAILED: {errors.get(base_name, 'not run')}", None)
        return rows
    m = base["metrics"]
    segments = {s["name"]: s for s in m["segments"]}
    single = len(scenario.segment_targets) == 1
    for group in scenario.segment_targets:
        target = data.targets[group.target]
        present = [segments[n] for n in group.segments if n in segments]
        span = _span_of(group.segments) if group.segments else None
        label = f"motions {span}" if span and len(group.segments) > 1 else ", ".join(group.segments[:3]) + (
            " ..." if len(group.segments) > 3 else "")
        if scenario.analysis == "resolution":
            label = "square-wave edges"
        thesis_text = "-"
        if thesis is not None:
            if span and span in thesis.segment_peaks_m:
                thesis_text = f"{_cm(thesis.segment_peaks_m[span])} peak ({thesis.source})"
            elif single and thesis.peak_translational_m is not None:
                thesis_text = f"{_cm(thesis.peak_translational_m)} peak ({thesis.source})"
                if scenario.analysis == "resolution":
                    thesis_text = f"< {_mm(thesis.peak_translational_m)} ({thesis.source})"
        if not present:
            row(label, f"{_cm(target.translational_m)}, {target.orientation_deg:g} deg ({target.source})",
                thesis_text, "not reached in this run", None)
            continue
        peak_t = max(s["peak_translational_error_m"] for s in present)
        peak_o = max(s["peak_orientation_error_deg"] for s in present)
        passed = all(s["meets_target"] for s in present) and m["complete"]
        partial = "" if len(present) == len(group.segments) else f" ({len(present)}/{len(group.segments)} segments run)"
        row(label, f"{_cm(target.translational_m)}, {target.orientation_deg:g} deg ({target.source})", thesis_text,
            f"{_cm(peak_t)}, {_deg(peak_o)}{partial}", passed)
    if thesis is not None and thesis.mean_translational_m is not None:
        row("all motions: peak / mean", "-",
            f"{_cm(thesis.peak_translational_m)} / {_cm(thesis.mean_translational_m)} ({source})",
            f"{_cm(m['peak_translational_error_m'])} / {_cm(m['mean_translational_error_m'])}", None)
    if scenario.analysis == "repeatability":
        target = data.targets["repeatability_mean"]
        row("final error after each move: max / mean", f"mean < {_mm(target.translational_m)} ({target.source})",
            f"{_mm(thesis.max_final_error_m)} / {_mm(thesis.mean_final_error_m)} ({source})" if thesis else "-",
            f"{_mm(m.get('max_final_error_m'))} / {_mm(m.get('mean_final_error_m'))} "
            f"({len(m.get('final_errors_m', []))} moves)", bool(m.get("meets_repeatability_target")))
    if scenario.analysis == "resolution" and "peak_axis_error_m" in m:
        row("peak error along the axis", "-", "-", _mm(m["peak_axis_error_m"]), None)
    if scenario.analysis == "friction_extraction":
        value, target = m.get("mean_percent_error"), m.get("target_percent_error")
        row("Eq. 4.4 mean error of the extracted model", f"< {target:g} % (Sec. 4.3.6)" if target else "-",
            f"{thesis.mean_percent_error:g} % ({source})" if thesis and thesis.mean_percent_error is not None else "-",
            "-" if value is None else f"{value:.3g} %", None if value is None or not target else value < target)
    if scenario.analysis == "tracking" and m.get("ship_motion") and thesis is not None and thesis.note:
        row("vs no ship motion", "-", f"{thesis.note} ({source})", "see the findings below", None)
    return rows


# --------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------
def _check_out_dir(out_dir: Path, overwrite: bool) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise UserInputError(f"--out {out_dir}: exists and is not a folder")
    if out_dir.exists() and any(out_dir.iterdir()) and not overwrite:
        raise UserInputError(f"--out {out_dir}: the folder exists and is not empty; pass --overwrite or choose another")


def _rel(path: Path, out_dir: Path) -> str:
    return Path(os.path.relpath(path, out_dir)).as_posix()


def _software() -> str:
    parts = [f"Python {sys.version.split()[0]}"]
    try:
        import pydrake

        version = getattr(pydrake, "__version__", None)
        if version is None:
            from importlib.metadata import version as dist_version

            version = dist_version("drake")
        parts.append(f"Drake {version}")
    except Exception:
        pass
    try:
        from shipcrane_drake.version import __version__

        parts.append(f"shipcrane_drake {__version__}")
    except Exception:
        pass
    return ", ".join(parts)


def _figure_caption(name: str, scenario: str, variant: Optional[str]) -> str:
    from shipcrane_drake.viz.plots.figure_parts import thesis_figure

    stem = Path(name).stem
    kinds = {
        "path_3d": ("End-effector path in base coordinates, actual vs commanded", "path"),
        "translational_error": ("Translational tracking error, per-segment targets dashed", "translational_error"),
        "orientation_error": ("Orientation tracking error", "orientation_error"),
        "joint_positions": ("Joint positions, desired vs actual", "joint_positions"),
        "joint_errors": ("Joint tracking errors", "joint_errors"),
        "ship_motion": ("Ship motion measured by the base sensors", "ship_motion"),
        "square_wave": ("Square-wave response along the axis and the error along it", "square_wave"),
        "repeatability_scatter": ("Position after each return and settling, relative to the start",
                                  "repeatability_scatter"),
        "repeatability_final_errors": ("Final error after each move", "repeatability_final_errors"),
        "comparison_translational_error": ("Translational error of all variants", "comparison_translational_error"),
        "comparison_orientation_error": ("Orientation error of all variants", "comparison_orientation_error"),
        "comparison_square_wave": ("Square-wave response with and without friction compensation",
                                   "comparison_square_wave"),
        "comparison_repeatability_scatter": ("Positions after each return, with and without friction compensation",
                                             "comparison_repeatability_scatter"),
        "comparison_repeatability_final_errors": ("Final errors per move, with and without friction compensation",
                                                  "comparison_repeatability_final_errors"),
    }
    match = re.match(r"fig_4_(\d+)_", stem)
    if match:
        text = f"Thesis Fig. 4.{match.group(1)}: friction model extraction, " + stem.split("_", 3)[-1].replace("_", " ")
    elif stem in kinds:
        label, kind = kinds[stem]
        text = f"{label} {thesis_figure(scenario, kind)}".strip()
    else:
        text = stem.replace("_", " ")
    return f"{scenario}" + (f" [{variant}]" if variant else "") + f": {text}"


# Figures of the main variant shown inline in the report, in this order (the
# others are linked).
_INLINE_FIGURES = ("path_3d", "translational_error", "orientation_error", "joint_positions", "square_wave",
                   "repeatability_scatter", "ship_motion")


def run_report(out_dir, jobs: Optional[int] = None, quick: bool = False, overwrite: bool = False,
               studies: Optional[list[str]] = None, stream=None, replays: bool = True) -> int:
    """Runs every (bundled scenario, variant) and writes ``out_dir/report.md``.

    Args:
        out_dir: the report folder (refused if not empty, unless ``overwrite``).
        jobs: parallel worker processes (default ``os.cpu_count()``).
        quick: shortened runs (:data:`QUICK_RULES`), for a smoke test.
        studies: only these bundled scenarios (default: all).
        stream: where the progress goes (default stderr).
        replays: write a 3D replay (``replay.html``) of each study's main variant.
    Returns 0 if every job ran, 1 if any failed (130 if interrupted).
    """
    from shipcrane_drake.scenarios.scenario import load_scenario

    out_dir = Path(out_dir)
    _check_out_dir(out_dir, overwrite)
    if jobs is not None and jobs < 1:
        raise UserInputError(f"--jobs {jobs}: must be >= 1")
    plan = _plan(out_dir, studies)
    if not plan:
        raise UserInputError("no studies to run")
    out_dir.mkdir(parents=True, exist_ok=True)
    workers = jobs or os.cpu_count() or 1
    display = ReportProgress(len(plan), stream)
    display.message(
        f"report: {len(plan)} runs of {len({j.scenario for j in plan})} studies on {min(workers, len(plan))} "
        f"worker processes into {out_dir}/" + (" (QUICK: shortened runs)" if quick else "")
    )
    started_at = datetime.datetime.now().astimezone()
    t0 = time.monotonic()
    interrupted = False
    try:
        results = _run_jobs(plan, workers, quick, display, replays=replays)
    except KeyboardInterrupt:
        interrupted = True
        results = {}
        for job in plan:  # what finished before Ctrl-C is on disk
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
        "workers": min(workers, len(plan)),
        "wall_time_s": wall,
        "software": _software(),
        "interrupted": interrupted,
        "jobs": [],
        "summary_table": [],
        "findings": [],
        "comparison_figures": {},
        "comparison_errors": {},
    }
    for job in plan:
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
    for name in dict.fromkeys(job.scenario for job in plan):
        scenario = load_scenario(name)
        scenario_jobs = [(job, results.get(job.id, {})) for job in plan if job.scenario == name]
        ok = {job.variant: r for job, r in scenario_jobs if r.get("status") == "ok"}
        errors = {job.variant: r.get("error", "no result") for job, r in scenario_jobs if r.get("status") != "ok"}
        records, comparison, comparison_error = {}, [], None
        try:
            from shipcrane_drake.report.run_files import load_run

            records = {variant: load_run(out_dir / name / variant) for variant in ok}
            from shipcrane_drake.viz.plots.comparison_figures import save_comparison_figures

            comparison = save_comparison_figures(records, scenario, out_dir / name)
        except Exception as error:
            comparison_error = f"{type(error).__name__}: {error}"
            traceback.print_exc()
        try:
            findings = measure_findings(scenario, ok, records)
        except Exception as error:
            findings = []
            comparison_error = (comparison_error + "; " if comparison_error else "") + f"findings: {type(error).__name__}: {error}"
            traceback.print_exc()
        records.clear()
        rows = summary_rows(scenario, ok, errors)
        summary["summary_table"] += rows
        summary["findings"] += findings
        summary["comparison_figures"][name] = [_rel(p, out_dir) for p in comparison]
        if comparison_error:
            summary["comparison_errors"][name] = comparison_error
        sections.append((scenario, scenario_jobs, ok, errors, comparison, comparison_error, findings))

    failed = [j for j in summary["jobs"] if j["status"] != "ok"]
    _write_document(doc, summary, sections, out_dir, quick)
    from shipcrane_drake.report.run_files import write_json

    write_json(out_dir / "summary.json", summary)
    _atomic_text(out_dir / "report.md", doc.markdown())
    _atomic_text(out_dir / "report.html", doc.html("shipcrane_drake: reproduction of Garretson (2005), Chapter 4"))
    display.message(
        f"wrote {out_dir / 'report.md'}, report.html and summary.json: {len(plan) - len(failed)}/{len(plan)} runs ok"
        + (f", {len(failed)} FAILED: " + ", ".join(f"{j['scenario']} [{j['variant']}]" for j in failed) if failed else "")
    )
    if interrupted:
        return 130
    return 1 if failed else 0


def _pngs(directory: Path) -> list[str]:
    return sorted(p.name for p in Path(directory).glob("*.png"))


def _atomic_text(path: Path, text: str) -> None:
    from shipcrane_drake.report.run_files import _atomic_write

    _atomic_write(path, lambda stream: stream.write(text.encode()))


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
    if failed:
        doc.heading(2, "Failed runs")
        doc.bullets([f"{j['scenario']} [{j['variant']}]: {j['error']} (see `{j['directory']}/{RUN_LOG}`)" for j in failed])

    doc.heading(2, "Summary")
    doc.table(
        ["study", "measure", "target", "thesis result", "ours", "pass", "real-time factor"],
        [[r["study"], r["measure"], r["target"], r["thesis"], r["ours"], _yes_no(r["pass"]),
          "-" if r["realtime_factor"] is None else f"{r['realtime_factor']:.2f}x"] for r in summary["summary_table"]],
    )
    findings = summary["findings"]
    if findings:
        doc.heading(2, "The thesis's findings, measured")
        doc.table(
            ["study", "finding", "thesis", "ours", "criterion", "verdict"],
            [[f["study"], f["finding"], f["thesis"], f["ours"], f["criterion"],
              f["verdict"] if f["reproduced"] is not False else f"**{f['verdict']}**"] for f in findings],
        )
        not_reproduced = [f for f in findings if f["reproduced"] is False]
        if not_reproduced:
            doc.para("**Not reproduced:** " + " ".join(
                f"{f['study']}, {f['finding']}: thesis {f['thesis']}; ours {f['ours']}." for f in not_reproduced))
        else:
            doc.para("Every judged finding reproduced (criteria in the table).")

    for scenario, scenario_jobs, ok, errors, comparison, comparison_error, study_findings in sections:
        doc.heading(2, f"{scenario.study} {scenario.name}: {scenario.description}")
        what = []
        for job, result in scenario_jobs:
            variant = scenario.variant(job.variant)
            m = result.get("metrics")
            if m:
                text = (f"**{job.variant}**: {variant.description or '-'}; payload {m['payload']} "
                        f"({m['payload_kg']:.0f} kg, {m['payload_lb']:.0f} lb); {m['sim_time_s']:.1f} s simulated in "
                        f"{m['wall_time_s']:.1f} s ({m['realtime_factor']:.2f}x real time)"
                        + ("" if m["complete"] else f"; stopped early: {m['stop_reason']}"))
            else:
                text = f"**{job.variant}**: {variant.description or '-'}; **FAILED**: {result.get('error', 'no result')}"
            if result.get("quick_changes"):
                text += "; quick: " + ", ".join(result["quick_changes"])
            text += f" ([folder]({_rel(job.directory, out_dir)}/))"
            what.append(text)
        doc.para("What was run:")
        doc.bullets(what)

        base = ok.get(scenario.variants[0].name)
        if base is not None:
            m = base["metrics"]
            doc.para(f"Per segment ({scenario.variants[0].name}):")
            doc.table(
                ["segment", "time (s)", "peak translational", "target", "peak orientation", "target", "pass"],
                [[s["name"], f"{s['start_s']:.1f}-{s['end_s']:.1f}", _cm(s["peak_translational_error_m"]),
                  _cm(s["target_translational_m"]) + (f" ({s.get('target_source')})" if s.get("target_source") else ""),
                  _deg(s["peak_orientation_error_deg"]), _deg(s["target_orientation_deg"]), _yes_no(s["meets_target"])]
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
            header += ["meets targets", "real-time factor"]
            rows = []
            for job, result in scenario_jobs:
                m = (result or {}).get("metrics")
                if not m:
                    rows.append([job.variant, "FAILED"] + ["-"] * (len(header) - 2))
                    continue
                row = [job.variant, _cm(m["peak_translational_error_m"]), _cm(m["mean_translational_error_m"]),
                       _deg(m["peak_orientation_error_deg"])]
                if analysis == "repeatability":
                    row += [str(len(m.get("final_errors_m", []))), _mm(m.get("max_final_error_m")),
                            _mm(m.get("mean_final_error_m"))]
                if analysis == "resolution":
                    row += [_mm(m.get("peak_axis_error_m"))]
                if analysis == "friction_extraction":
                    value = m.get("mean_percent_error")
                    row += ["-" if value is None else f"{value:.3g} %", _fmt_list(m.get("fitted_sigma")),
                            _fmt_list(m.get("true_sigma"))]
                row += ["yes" if m["meets_targets"] else "**no**", f"{m['realtime_factor']:.2f}x"]
                rows.append(row)
            doc.para("Variants compared:")
            doc.table(header, rows)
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
