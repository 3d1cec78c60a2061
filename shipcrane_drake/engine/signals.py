"""SIGTERM handled as Ctrl-C while many runs go, so that stopping them keeps what they computed.

A job started in the background of a non-interactive shell (``cmd &``, ``nohup``)
has SIGINT ignored, so Ctrl-C or ``kill -INT`` cannot reach it; a batch
scheduler or ``timeout`` stops a job with SIGTERM, whose default action ends
the process at once. Inside :func:`sigterm_as_interrupt` SIGTERM raises
KeyboardInterrupt in the main thread instead, so the sweep's own Ctrl-C path
runs: the finished points' tables are rewritten from their records and the
session is written to ``sessions.json``.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["sigterm_as_interrupt"]


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum} (SIGTERM)")


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Within the block, SIGTERM raises KeyboardInterrupt; the previous handler is restored after.

    Only the main thread can install signal handlers; elsewhere (a notebook's
    worker thread, a test runner's) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
