"""Screenshots of HTML pages (replays) with headless Chromium, when installed.

Used by the tests (a replay must render, not be blank) and to make the
screenshots in ``docs/images/``. Chromium is Debian's ``chromium`` package;
:func:`find_chromium` returns None without it.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path
from typing import Optional

import numpy as np

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
# Meshcat's page loads three.js and decodes the scene before it draws; with
# less virtual time the screenshot can catch the empty background.
VIRTUAL_TIME_BUDGET_MS = 15000


def find_chromium() -> Optional[str]:
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(page: Path, png: Path, width: int = 1280, height: int = 800,
               budget_ms: int = VIRTUAL_TIME_BUDGET_MS, timeout_s: float = 60.0, fragment: str = "") -> Path:
    """Renders ``page`` (a local file; ``fragment``: its URL's ``#...``, e.g. a
    replay's ``t=12``) to ``png`` in headless Chromium.

    First with ``--virtual-time-budget`` (the page's timers run ahead of the
    clock); on this machine some Meshcat replays (the moving deck's, whose
    animation has more tracks) never use the budget up, so after
    ``timeout_s`` it tries once more with the wall-clock ``--timeout``.

    Raises:
        FileNotFoundError: no Chromium on PATH.
        RuntimeError: Chromium wrote no screenshot (its output in the message).
    """
    chromium = find_chromium()
    if chromium is None:
        raise FileNotFoundError("no Chromium on PATH (Debian: apt-get install chromium)")
    page, png = Path(page).resolve(), Path(png).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    problems = []
    for wait in (f"--virtual-time-budget={budget_ms}", f"--timeout={budget_ms}"):
        png.unlink(missing_ok=True)
        problem = _run_chromium(chromium, page, png, width, height, wait, timeout_s, fragment)
        if problem is None and png.is_file():
            return png
        problems.append(f"{wait}: {problem or 'no screenshot written'}")
    raise RuntimeError("chromium wrote no screenshot of " + str(page) + ": " + "; ".join(problems))


def _run_chromium(chromium, page, png, width, height, wait, timeout_s, fragment=""):
    """None when Chromium ran to its end, else what went wrong."""
    with tempfile.TemporaryDirectory(prefix="shipcrane-chromium-", ignore_cleanup_errors=True) as profile:
        command = [
            chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
            f"--screenshot={png}", f"--window-size={width},{height}", wait, page.as_uri() + (f"#{fragment}" if fragment else ""),
        ]
        # Its own process group, so that a timeout ends its helper processes
        # too (left running, they can stall the next Chromium).
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   start_new_session=True)
        try:
            _, stderr = process.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            return f"did not finish within {timeout_s:g} s"
    return None if process.returncode == 0 else f"exit {process.returncode}: {stderr[-1000:]}"


def coloured_fraction(png: Path, saturation_threshold: int = 100) -> float:
    """Fraction of the pixels with a clear colour (HSV saturation above the threshold).

    Meshcat's empty scene is a grey gradient (saturation ~0): a blank replay
    scores 0 although its pixel variance is not; the arm (orange, blue), the
    payload (green) and the path lines score.
    """
    from PIL import Image  # deferred: Pillow comes with matplotlib; only screenshots need it

    hsv = np.asarray(Image.open(png).convert("HSV"))
    return float((hsv[..., 1] > saturation_threshold).mean())
