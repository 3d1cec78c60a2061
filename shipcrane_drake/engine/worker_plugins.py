"""Dask worker plugins of the local cluster (imported only where a cluster starts: it loads Dask)."""

import signal

from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreInterrupts(WorkerPlugin):
    """The local workers ignore Ctrl-C, which the terminal sends to them too.

    The command that owns the cluster handles it (the engine cancels the
    tasks in flight, keeps every finished one and closes the cluster); a
    worker that took it itself would end its task as an error instead.
    Set up on every worker, restarted (recycled) ones included.
    """

    def setup(self, worker) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
