"""Small helpers the notebooks share (no study logic lives in a notebook).

``SHIPCRANE_NOTEBOOK_SHORT=1`` in the environment selects quick mode
(:mod:`shipcrane_drake.studies.quick`: shortened runs), which the test suite
uses to execute every notebook.
"""

import io
import os
import tempfile
from pathlib import Path

from shipcrane_drake.report.findings import measure_findings, summary_rows
from shipcrane_drake.report.run_files import load_run, write_run
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.studies.quick import apply_quick
from shipcrane_drake.studies.run import run_study

NOTEBOOK_FIGURE_WIDTH_PX = 900  # stored outputs stay small enough to read on a code host


def short_mode() -> bool:
    return os.environ.get("SHIPCRANE_NOTEBOOK_SHORT", "") not in ("", "0")


def load_study(name: str):
    """The bundled scenario ``name``, shortened in short mode."""
    scenario = load_scenario(name)
    if short_mode():
        for variant in scenario.variants:
            apply_quick(scenario, variant)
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
