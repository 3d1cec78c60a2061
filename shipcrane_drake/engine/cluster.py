"""Where the runs go: an embedded Dask ``LocalCluster``, or a running cluster at ``--scheduler``.

The default is a ``LocalCluster`` of single-threaded worker processes, one
per core, with nothing to start: Python LeafSystems hold the GIL, so a
second thread in a worker would only wait. The same code runs on any
Dask cluster: ``dask scheduler`` on one host and ``dask worker ADDRESS
--nthreads 1`` on each of the others (or dask-jobqueue on SLURM/PBS), given
as ``--scheduler tcp://HOST:PORT``. Every worker must have the same
shipcrane_drake installed (checked: :func:`check_worker_versions`); the
runs of ``shipcrane report`` and ``faults`` also write their files from the
worker, so those need a folder every worker sees (a shared file system).

A worker that dies in the middle of a task (killed, out of memory) has the
task retried once on another worker, then marked failed
(``distributed.scheduler.allowed-failures`` = :data:`ALLOWED_FAILURES` on
the local cluster; a cluster of your own applies its scheduler's setting,
default 3).
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
from typing import Iterator, Optional

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.version import __version__

ALLOWED_FAILURES = 1  # a task whose worker died is run once more, then fails
CONNECT_TIMEOUT_S = 10.0
WORKER_WAIT_S = 30.0  # a remote cluster's first worker
_ADDRESS = re.compile(r"^(tcp|tls|ucx|inproc)://[^\s:/]+(:\d{1,5})?/?$")


def worker_count(workers: Optional[int], option: str = "--workers") -> int:
    """The local cluster's worker processes: ``workers``, default one per core; UserInputError below 1."""
    if workers is not None and workers < 1:
        raise UserInputError(f"{option} {workers}: must be >= 1 (worker processes of the local cluster)")
    return workers or os.cpu_count() or 1


def check_scheduler_address(address: str, option: str = "--scheduler") -> str:
    """``tcp://HOST:PORT`` (or tls://, ucx://): UserInputError naming the option otherwise."""
    if not _ADDRESS.match(address or ""):
        raise UserInputError(f"{option} {address!r}: expected a scheduler address like tcp://HOST:PORT "
                             "(as `dask scheduler` prints)")
    return address


def _quiet_dask_logs(level: int = logging.CRITICAL) -> None:
    """Dask's INFO/WARNING chatter (worker restarts, closed comms at shutdown) is not the user's business."""
    for name in ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.worker",
                 "distributed.core", "distributed.comm", "distributed.client", "tornado"):
        logging.getLogger(name).setLevel(level)


@contextlib.contextmanager
def open_client(workers: Optional[int] = None, scheduler: Optional[str] = None) -> Iterator:
    """A Dask ``Client``: on a new local cluster of ``workers`` processes, or on the cluster at ``scheduler``.

    The local cluster lives as long as the ``with`` block; a remote one is
    only connected to. UserInputError when the scheduler cannot be reached
    or its workers run another shipcrane_drake.
    """
    # deferred: Dask (and its event loop) loads only for the commands that run many runs
    import dask
    from distributed import Client, LocalCluster

    from shipcrane_drake.engine.worker_plugins import IgnoreInterrupts

    debug = bool(os.environ.get("SHIPCRANE_ENGINE_DEBUG"))  # runner.DEBUG_ENV
    _quiet_dask_logs(logging.WARNING if debug else logging.CRITICAL)
    if scheduler:
        check_scheduler_address(scheduler)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as error:
            raise UserInputError(f"--scheduler {scheduler}: cannot connect ({error}); start one with "
                                 "`dask scheduler` and its workers with `dask worker ADDRESS --nthreads 1`") from error
        try:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError as error:
                raise UserInputError(f"--scheduler {scheduler}: no worker joined in {WORKER_WAIT_S:.0f} s; start "
                                     "workers with `dask worker ADDRESS --nthreads 1`") from error
            check_worker_versions(client, scheduler)
            yield client
        finally:
            client.close()
        return
    count = worker_count(workers)
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
                          # one task per worker at a time: a recycled worker is idle when restarted
                          "distributed.scheduler.worker-saturation": 1.0,
                          # a worker's memory is pydrake's to manage; recycling (runner.py) bounds it
                          "distributed.worker.memory.terminate": False}):
        # No dashboard (it needs bokeh); the scheduler's small HTTP server on a free port, not 8787,
        # which another cluster (another shipcrane) may hold. Dask's own log lines stay quiet: every
        # task's outcome, a dead worker's included, is reported by the engine.
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                               silence_logs=logging.WARNING if debug else logging.CRITICAL, memory_limit=0)
        client = Client(cluster)
        try:
            client.register_plugin(IgnoreInterrupts(), name="shipcrane-ignore-interrupts")
            yield client
        finally:
            with contextlib.suppress(Exception):
                client.close()
            with contextlib.suppress(Exception):
                cluster.close()


def _worker_version() -> str:
    # deferred: imported on the worker, where it reports its own installation
    from shipcrane_drake.version import __version__ as version

    return version


def check_worker_versions(client, scheduler: str) -> None:
    """UserInputError if a worker of a remote cluster runs another shipcrane_drake (or none)."""
    try:
        versions = client.run(_worker_version)
    except Exception as error:  # noqa: BLE001 - a worker without the package cannot even import this
        raise UserInputError(f"--scheduler {scheduler}: a worker cannot run shipcrane_drake ({error}); "
                             "install the same shipcrane_drake on every worker") from error
    other = {address: version for address, version in versions.items() if version != __version__}
    if other:
        raise UserInputError(f"--scheduler {scheduler}: workers run other shipcrane_drake versions {other}; "
                             f"this is {__version__}")


def running_workers(client) -> dict:
    """address -> threads of the cluster's running workers now (not one starting, closing or recycled)."""
    workers = client.scheduler_info(n_workers=-1).get("workers", {})
    return {address: int(w.get("nthreads", 1)) for address, w in workers.items()
            if w.get("status", "running") == "running"}
