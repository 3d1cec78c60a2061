"""The progress display of many runs: one status line for all, one line per finished run.

On a terminal the status line (runs done/total, failed, running, elapsed
time, runs per hour, the ETA, each running run's simulated time) is redrawn
in place; otherwise it is printed every :data:`STATUS_INTERVAL_S`. The
caller writes each finished run's own line (``finished``).

The ETA schedules what is left at the rate each worker has got through
simulated seconds so far (start-up and figures included, so it holds on a
slow machine as on a fast one): each running run finishes its own simulated
seconds, and each waiting run starts on the first worker free (in the order
the runs were given), so the tail, where one long run is left on one worker
while the others idle, is in the estimate. Dividing the seconds left by the
whole pool's rate instead came out 24 % short after the first minute of the
report (benchmarks/README.md, issue 17).
"""

import heapq

import shutil
import sys
import threading
import time
from typing import Optional

STATUS_INTERVAL_S = 30.0  # non-interactive status lines
ETA_AFTER_S = 15.0  # no ETA before this much wall time: the first rate is all start-up


class RunProgress:
    """One status line for all runs, plus one line per finished run.

    ``total``: the runs to do; ``planned_s``: run id -> the simulated seconds
    it will run (for the ETA; without it, the ETA goes by runs per hour);
    ``title``: the status line's first word ("report", "sweep NAME").
    A run is anything with ``id``, ``scenario`` and ``variant`` attributes.
    """

    def __init__(self, total: int, stream=None, planned_s: Optional[dict] = None, title: str = "runs"):
        self.title = title
        self.stream = stream or sys.stderr
        self.planned_s = dict(planned_s or {})
        self.finished_s = 0.0  # planned simulated seconds of the finished jobs
        self.finished_ids = set()
        self.workers = 0  # the most runs seen running at once: the pool's width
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

    def started(self, job) -> None:
        with self._lock:
            self.running.setdefault(job.id, [f"{job.scenario}/{job.variant}", 0.0, float("nan")])
            self.workers = max(self.workers, len(self.running))

    def progress(self, job_id: int, t: float, t_end: float) -> None:
        with self._lock:
            if job_id in self.running:
                self.running[job_id][1:] = [t, t_end]

    def finished(self, job, line: str, ok: bool) -> None:
        with self._lock:
            self.running.pop(job.id, None)
            self.done += 1
            self.failed += 0 if ok else 1
            self.finished_s += self.planned_s.get(job.id, 0.0)
            self.finished_ids.add(job.id)
            eta = self.eta_s()
            suffix = f", ETA {_clock(eta)}" if eta is not None and self.done < self.total else ""
            self._write_line(f"[{self.done}/{self.total} {self.elapsed()}{suffix}] {line}")

    def eta_s(self, now: Optional[float] = None) -> Optional[float]:
        """Wall seconds until every job is done, or None while there is no rate to go by."""
        elapsed = (time.monotonic() if now is None else now) - self.start
        if not self.planned_s and elapsed >= ETA_AFTER_S and self.done:
            return max(self.total - self.done, 0) * elapsed / self.done
        progress = {i: min(t, self.planned_s.get(i, t)) for i, (_, t, _) in self.running.items()}
        done = self.finished_s + sum(progress.values())
        if not self.planned_s or elapsed < ETA_AFTER_S or done <= 0.0:
            return None
        workers = max(self.workers, 1)
        rate = done / (elapsed * workers)  # simulated s per wall s, per worker
        free = sorted(max(self.planned_s.get(i, 0.0) - t, 0.0) / rate for i, t in progress.items())
        free += [0.0] * (workers - len(free))  # idle workers
        heapq.heapify(free)
        waiting = [i for i in self.planned_s if i not in self.finished_ids and i not in self.running]
        for job in waiting:
            heapq.heappush(free, heapq.heappop(free) + self.planned_s[job] / rate)
        return max(free) if free else 0.0

    def runs_per_hour(self) -> Optional[float]:
        """Finished runs per wall hour so far (None before any has finished)."""
        elapsed = time.monotonic() - self.start
        if not self.done or elapsed <= 0:
            return None
        return 3600.0 * self.done / elapsed

    def message(self, line: str) -> None:
        with self._lock:
            self._write_line(line)

    def _status_text(self) -> str:
        parts = [f"{self.title}: {self.done}/{self.total} done" + (f" ({self.failed} failed)" if self.failed else ""),
                 f"{len(self.running)} running", f"elapsed {self.elapsed()}"]
        rate = self.runs_per_hour()
        if rate is not None:
            parts.append(f"{rate:.0f} runs/h")
        eta = self.eta_s()
        if eta is not None:
            parts.append(f"ETA {_clock(eta)}")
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


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60:d}:{seconds % 60:02d}"
