"""Runs many tasks on a Dask cluster, never losing a finished one.

A :class:`Task` is a module-level function and plain arguments (Drake
objects never cross processes: the function builds its diagram inside the
worker). :func:`run_tasks` keeps at most one task per worker slot in
flight, hands each finished task's :class:`Outcome` to the caller at once
(to be written to disk before the next one finishes), and shows progress:
the worker-side wrapper :func:`_execute` sends a start event and the
simulated-time progress of its task through Dask's event log.

* A task's own exception is its outcome (``error``), not a Dask failure,
  so it is not retried: the same input would fail again.
* A worker that dies in the middle of a task has the task retried by the
  scheduler (``cluster.ALLOWED_FAILURES`` times on the local cluster), then
  its outcome is an error naming the lost worker; the other tasks go on.
* ``recycle_after``: a worker that has run this many tasks is restarted
  (a fresh process) before it gets another, so pydrake's per-build memory
  cannot pile up.
* Ctrl-C cancels the tasks in flight and re-raises ``KeyboardInterrupt``;
  every outcome already handed over stays the caller's.
"""

from __future__ import annotations

import collections
import dataclasses
import os
import resource
import sys
import time
import traceback
import uuid
from typing import Any, Callable, Optional

from shipcrane_drake.engine.cluster import ALLOWED_FAILURES, running_workers

EVENT_TOPIC = "shipcrane-engine"
PROGRESS_INTERVAL_S = 0.5  # wall time between a task's progress events
POLL_S = 0.25  # wall time between looks at the tasks in flight
NO_WORKER_S = 300.0  # tasks left but no running worker for this long: the cluster is gone
DEBUG_ENV = "SHIPCRANE_ENGINE_DEBUG"  # set: Dask warnings and each restart's outcome on stderr
RESTART_TIMEOUT_S = 60.0  # a recycled worker's new process must join within this


@dataclasses.dataclass
class Task:
    """One run: ``function(*arguments, progress=callback)``, importable on the workers, returning plain data.

    ``progress(t, t_end)`` reports simulated seconds; ``scenario``/``variant``
    label the task in the progress display; ``planned_s`` is its simulated
    time, for the ETA (0: go by runs per hour).
    """

    id: int
    function: Callable
    arguments: tuple = ()
    scenario: str = ""
    variant: str = ""
    planned_s: float = 0.0


@dataclasses.dataclass
class Outcome:
    """A finished task: its value, or the error that ended it, and where and how long it ran."""

    task: Task
    value: Any = None
    error: Optional[str] = None
    traceback: Optional[str] = None
    worker: str = ""
    pid: int = 0
    attempts: int = 1
    wall_time_s: float = 0.0
    peak_rss_mb: float = float("nan")  # the worker process's peak resident memory when the task ended

    @property
    def ok(self) -> bool:
        return self.error is None


# --------------------------------------------------------------------------
# On the worker
# --------------------------------------------------------------------------
def _log_event(message: dict) -> None:
    try:
        # deferred: only a Dask worker has one to report to
        from distributed import get_worker

        get_worker().log_event(EVENT_TOPIC, message)
    except Exception:  # noqa: BLE001 - progress is best effort (and absent outside a worker)
        pass


def _execute(run_token: str, task_id: int, function: Callable, arguments: tuple) -> dict:
    """Runs one task on a worker; never raises (a task's error is its result)."""
    start = time.monotonic()
    _log_event({"kind": "start", "run": run_token, "task": task_id, "pid": os.getpid()})
    last = [0.0]

    def progress(t: float, t_end: float, *_):
        now = time.monotonic()
        if now - last[0] >= PROGRESS_INTERVAL_S or t >= t_end:
            last[0] = now
            _log_event({"kind": "progress", "run": run_token, "task": task_id, "t": float(t), "t_end": float(t_end)})

    out = {"value": None, "error": None, "traceback": None, "pid": os.getpid()}
    try:
        out["value"] = function(*arguments, progress=progress)
    except BaseException as error:  # noqa: BLE001 - KeyboardInterrupt too: the task's outcome, not the worker's end
        out["error"] = f"{type(error).__name__}: {error}"
        out["traceback"] = traceback.format_exc()
    sys.stdout.flush()
    sys.stderr.flush()
    out["wall_time_s"] = time.monotonic() - start
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux
    return out


# --------------------------------------------------------------------------
# On the client
# --------------------------------------------------------------------------
def run_tasks(client, tasks: list[Task], on_outcome: Callable[[Outcome], Optional[tuple]],
              progress=None, recycle_after: Optional[int] = None) -> list[Outcome]:
    """Runs ``tasks`` (in the given order) on ``client``'s cluster; returns their outcomes as they finished.

    ``on_outcome(outcome)`` is called in this thread as each task ends; it
    may return ``(line, ok)`` for the progress display's finished line.
    ``progress``: an :class:`~shipcrane_drake.engine.progress.RunProgress`.
    """
    # deferred: Dask loads only for the commands that run many runs
    from distributed import KilledWorker

    token = uuid.uuid4().hex[:12]
    by_id = {task.id: task for task in tasks}
    starts: collections.Counter = collections.Counter()
    workers_of: dict = {}

    def on_event(event) -> None:  # Dask's event thread
        message = event[1] if isinstance(event, tuple) else event
        if not isinstance(message, dict) or message.get("run") != token or message.get("task") not in by_id:
            return
        task = by_id[message["task"]]
        if message.get("kind") == "start":
            starts[task.id] += 1
            workers_of[task.id] = message.get("worker", "")
            if progress is not None:
                progress.started(task)
        elif message.get("kind") == "progress" and progress is not None:
            progress.progress(task.id, message["t"], message["t_end"])

    client.subscribe_topic(EVENT_TOPIC, on_event)
    pending = collections.deque(tasks)
    in_flight: dict = {}
    ran_on: collections.Counter = collections.Counter()
    outcomes: list[Outcome] = []

    placed: dict = {}  # future -> the worker it was given to

    def top_up() -> None:
        # Each task goes to a worker that has a free thread now (a loose restriction: should that
        # worker die, the task may run on another). Left to itself, the scheduler would queue it and
        # hand it to whichever worker frees first, possibly one about to be recycled.
        given = collections.Counter(placed.values())
        for worker, threads in running_workers(client).items():
            for _ in range(threads - given[worker]):
                if not pending:
                    return
                task = pending.popleft()
                future = client.submit(_execute, token, task.id, task.function, task.arguments,
                                       key=f"shipcrane-{token}-{task.id}", pure=False,
                                       workers=[worker], allow_other_workers=True)
                in_flight[future] = task
                placed[future] = worker

    idle_since = time.monotonic()
    try:
        top_up()
        while in_flight or pending:
            done = [future for future in in_flight if future.done()]
            if not done:
                time.sleep(POLL_S)
                if pending:  # a worker may have joined (or come back from recycling)
                    top_up()
                if in_flight:
                    idle_since = time.monotonic()
                elif time.monotonic() - idle_since > NO_WORKER_S:
                    raise RuntimeError(f"no worker took a task for {NO_WORKER_S:.0f} s: the cluster has no "
                                       f"running worker ({len(pending)} tasks not run)")
                if progress is not None:
                    progress.refresh()
                continue
            for future in done:
                task = in_flight.pop(future)
                placed.pop(future, None)
                outcome = _outcome(task, future, starts[task.id], workers_of.get(task.id, ""), KilledWorker)
                # The result lives on its worker while a future holds it: were it still held when
                # that worker is recycled, the scheduler would run the task again to restore it.
                future.release()
                outcomes.append(outcome)
                shown = on_outcome(outcome)
                if progress is not None and shown is not None:
                    progress.finished(task, *shown)
                if recycle_after and outcome.worker:
                    ran_on[outcome.worker] += 1
                    if ran_on[outcome.worker] >= recycle_after and pending:  # none left: no new process needed
                        _restart(client, outcome.worker)
                        ran_on.pop(outcome.worker, None)
            top_up()
            if progress is not None:
                progress.refresh()
    except KeyboardInterrupt:
        client.cancel(list(in_flight))
        raise
    finally:
        try:
            client.unsubscribe_topic(EVENT_TOPIC)
        except Exception:  # noqa: BLE001 - the client may already be closing
            pass
    return outcomes


def _outcome(task: Task, future, starts: int, worker: str, killed_worker) -> Outcome:
    try:
        result = future.result()
    except killed_worker as error:
        return Outcome(task, error=f"the worker running it died {max(starts, ALLOWED_FAILURES + 1)} time(s) "
                                   f"(killed, or out of memory): {error}",
                       worker=worker, attempts=max(starts, ALLOWED_FAILURES + 1))
    except Exception as error:  # noqa: BLE001 - a lost or cancelled task is its outcome
        return Outcome(task, error=f"{type(error).__name__}: {error}", worker=worker, attempts=max(starts, 1))
    return Outcome(task, value=result["value"], error=result["error"], traceback=result["traceback"],
                   worker=worker, pid=result["pid"], attempts=max(starts, 1), wall_time_s=result["wall_time_s"],
                   peak_rss_mb=result["peak_rss_mb"])


def _restart(client, worker: str) -> None:
    """A fresh process for ``worker`` (its nanny restarts it); a worker already gone is left alone.

    Called only when the worker is idle (the runner gives each task to a
    worker with a free thread, and gives none before this returns, once the
    new process has joined), so no task is lost to it.
    """
    if worker not in client.nthreads():
        return
    t0 = time.monotonic()
    try:
        result = client.restart_workers([worker], timeout=RESTART_TIMEOUT_S, raise_for_error=False)
    except Exception as error:  # noqa: BLE001 - recycling is a memory bound, not a result
        result = repr(error)
    if os.environ.get(DEBUG_ENV):  # the restarts' outcomes, for a lost worker's post-mortem
        print(f"[engine] restart {worker}: {result} in {time.monotonic() - t0:.1f} s; now {running_workers(client)}",
              file=sys.stderr, flush=True)
