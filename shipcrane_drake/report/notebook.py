"""Small helpers the notebooks share (no study logic lives in a notebook).

``SHIPCRANE_NOTEBOOK_SHORT=1`` in the environment selects short mode, which
the test suite uses to execute every notebook: the runs are cut as in quick
mode (:mod:`shipcrane_drake.studies.quick`) to :data:`SHORT_DURATION_S` of
simulated time (repeatability: its first :data:`SHORT_REPEATABILITY_MOVES`
move), enough to run every cell, not to compare with the thesis.
"""

import io
import os
import tempfile
from pathlib import Path

from shipcrane_drake.report.findings import measure_findings, summary_rows
from shipcrane_drake.report.run_files import load_run, write_run
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.studies.quick import apply_quick, planned_duration_s
from shipcrane_drake.studies.run import run_study

NOTEBOOK_FIGURE_WIDTH_PX = 900  # stored outputs stay small enough to read on a code host
# Short mode checks that a notebook runs, not what it finds: shorter than the report's quick mode.
SHORT_DURATION_S = 1.5
SHORT_REPEATABILITY_MOVES = 1


def short_mode() -> bool:
    return os.environ.get("SHIPCRANE_NOTEBOOK_SHORT", "") not in ("", "0")


# Real-time factors of one run on one core: a fast 2-core machine's, and the slowest seen on a slow one (on a
# 2-core AMD EPYC VM on 2026-12-25 the notebooks' runs went at 0.8-1.1x, another notebook on the other core).
FAST_REALTIME_FACTOR = 3.5
SLOW_REALTIME_FACTOR = 0.7


def cost_sentence(name: str) -> str:
    """The "What it costs" line of the notebook of bundled scenario ``name``: its runs (every variant, as
    :func:`run_variants` runs them), their simulated seconds, and the wall time that gives at the fast and
    slow machines' real-time factors. tests/test_notebooks.py holds each notebook's line to it."""
    scenario = load_scenario(name)
    simulated = sum(planned_duration_s(scenario, variant) for variant in scenario.variants)
    fast_min = simulated / FAST_REALTIME_FACTOR / 60.0
    slow_min = simulated / SLOW_REALTIME_FACTOR / 60.0
    return (f"**What it costs:** {len(scenario.variants)} run(s), {simulated:.0f} simulated seconds in all: "
            f"about {fast_min:.1f} min on a fast 2-core machine ({FAST_REALTIME_FACTOR:g}x real time), "
            f"{slow_min:.0f} min on a slow one ({SLOW_REALTIME_FACTOR:g}x). `SHIPCRANE_NOTEBOOK_SHORT=1` runs the "
            "shortened versions the test suite uses (seconds).")


def load_study(name: str):
    """The bundled scenario ``name``, shortened in short mode."""
    scenario = load_scenario(name)
    if short_mode():
        for variant in scenario.variants:
            apply_quick(scenario, variant, duration_s=SHORT_DURATION_S,
                        repeatability_moves=SHORT_REPEATABILITY_MOVES)
    return scenario


def run_variants(name: str, variants=None) -> dict:
    """variant name -> StudyRun for the scenario's variants (or the named ones)."""
    scenario = load_study(name)
    chosen = [v for v in scenario.variants if variants is None or v.name in variants]
    return {v.name: run_study(scenario, v) for v in chosen}


def figure_folder(name: str) -> Path:
    """A folder for a notebook's figures (under the system temp dir)."""
    path = Path(tempfile.gettempdir()) / "shipcrane_notebooks" / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def show_images(paths, width_px: int = NOTEBOOK_FIGURE_WIDTH_PX) -> None:
    """Shows the PNGs of ``paths`` in the notebook, scaled down to ``width_px`` (kept small when stored)."""
    # deferred: IPython is there only inside a notebook; Pillow comes with matplotlib
    from IPython.display import Image, display
    from PIL import Image as PilImage

    for path in paths:
        if not str(path).endswith(".png"):
            continue
        picture = PilImage.open(path)
        if picture.width > width_px:
            picture = picture.resize((width_px, round(picture.height * width_px / picture.width)))
        buffer = io.BytesIO()
        picture.convert("RGB").save(buffer, format="PNG", optimize=True)
        display(Image(data=buffer.getvalue()))


def run_records(name: str, runs: dict) -> dict:
    """variant -> RunRecord: each run written under :func:`figure_folder` and read back (as the report does)."""
    records = {}
    for variant, run in runs.items():
        folder = figure_folder(name) / variant
        write_run(run, folder)
        records[variant] = load_run(folder)
    return records


def thesis_comparison(name: str, runs: dict, records: dict) -> str:
    """The report's table for this study (target, thesis, ours, pass) and its findings, as Markdown."""
    scenario = load_study(name)
    results = {variant: {"status": "ok", "metrics": run.metrics} for variant, run in runs.items()}
    lines = ["| measure | target | thesis | ours | pass |", "|---|---|---|---|---|"]
    for row in summary_rows(scenario, results, {}):
        passed = "truncated" if row.get("truncated") else {True: "pass", False: "**FAIL**", None: "-"}[row["pass"]]
        lines.append(f"| {row['measure']} | {row['target']} | {row['thesis']} | {row['ours']} | {passed} |")
    findings = measure_findings(scenario, results, records)
    if findings:
        lines += ["", "| the thesis's finding | thesis | ours | reproduced |", "|---|---|---|---|"]
        for finding in findings:
            reproduced = {True: "yes", False: "**no**", None: "-"}[finding["reproduced"]]
            lines.append(f"| {finding['finding']} | {finding['thesis']} | {finding['ours']} | {reproduced} |")
    if short_mode():
        lines += ["", "*Short mode (SHIPCRANE_NOTEBOOK_SHORT=1): shortened runs, not comparable with the thesis.*"]
    return "\n".join(lines)


def show_markdown(text: str) -> None:
    from IPython.display import Markdown, display  # deferred: IPython is there only inside a notebook

    display(Markdown(text))
