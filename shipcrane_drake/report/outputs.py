"""The files the tool writes, by name and pattern, and what ``--overwrite`` removes.

``--overwrite`` (``shipcrane run``, ``report``, ``faults``) removes the
outputs of an earlier run from the output folder before the new run writes
its own, so that no file of the earlier run (a PNG that the new run does not
draw, a replay it does not record) sits beside the new results. It removes
ONLY the files the tool writes, by the names and patterns listed here, in
the places it writes them; every other file (a user's notes, their own
figures) is kept, and so is every folder that still holds one. The removal
happens after the command's inputs are checked (a refused command removes
nothing), just before the new run starts.

Why not write into a new folder and swap it in? The swap would have to carry
the user's own files over into the new folder (or drop them), and an
interrupted run (Ctrl-C writes what was computed) would leave two folders;
removing the known names keeps one folder and never touches anything else.

This module imports nothing heavy: the job pool (``jobs.py``) uses it in a
worker before pydrake is loaded.
"""

from __future__ import annotations

import fnmatch
from pathlib import Path
from typing import Iterable

METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.npz"
RUN_LOG = "run.log"  # a report job's output (the worker's stdout and stderr)
REPLAY_FILE = "replay.html"  # a report job's 3D replay

# The PNGs of one run (viz/plots/run_figures.py, friction_extraction_plots.py).
RUN_FIGURES = (
    "path_3d.png",
    "translational_error.png",
    "orientation_error.png",
    "joint_positions.png",
    "joint_errors.png",
    "ship_motion.png",
    "square_wave.png",
    "repeatability_scatter.png",
    "repeatability_final_errors.png",
    "fig_4_1[4-8]_*.png",  # the friction extraction's Figs. 4.14-4.18
)
RUN_OUTPUTS = (METRICS_FILE, TIMESERIES_FILE, RUN_LOG, REPLAY_FILE) + RUN_FIGURES

# A report's own files (report/report.py) and each study's comparison figures
# (viz/plots/comparison_figures.py), in OUT/<scenario>/.
# Its pages other than report.md (report/pages.py): study-<scenario>, gains, beyond-<topic>, each .md and .html.
REPORT_FILES = ("report.md", "report.html", "summary.json", "study-*.md", "study-*.html", "gains.md", "gains.html",
                "beyond-*.md", "beyond-*.html")
COMPARISON_FIGURES = ("comparison_*.png",)
# The committed sweep results a report analyses (report/committed_sweeps.py):
# OUT/<sweep>/ with the copied manifest and table, sweep.md and figures/*.png.
REPORT_SWEEPS = ("chapter5-sensitivity", "sea-states", "sea-states-beam", "unknowns-sensitivity-quick",
                 "unknowns-sensitivity-repeatability", "model-based-robustness", "gyro-noise", "repeatability-draws")
SWEEP_FILES = ("sweep.json", "results.csv", "sessions.json", "sweep.md")
SWEEP_FIGURES = ("*.png",)
# The committed calibration a report copies (report/unknowns_section.py): OUT/calibration/<name>/.
REPORT_CALIBRATIONS = ("thesis-fit",)
CALIBRATION_FILES = ("calibration.json", "calibration.md")

# The fault study's own files (report/fault_study.py) and its scenario files,
# OUT/scenarios/<fault>--<study>.yaml.
FAULTS_MD = "faults.md"
FAULTS_JSON = "faults.json"
FAULT_FILES = (FAULTS_MD, FAULTS_JSON)
FAULT_SCENARIOS_DIR = "scenarios"


def _temporary(pattern: str) -> str:
    """The temporary file of an atomic write of ``pattern`` left by a crash (files.atomic_write)."""
    return f".{pattern}.*.tmp"


def _matches(name: str, patterns: Iterable[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, p) or fnmatch.fnmatchcase(name, _temporary(p)) for p in patterns)


def remove_files(directory: Path, patterns: Iterable[str]) -> list[Path]:
    """Removes the files of ``directory`` (not its subfolders) whose names match
    ``patterns`` (or are their atomic writes' temporary files); returns them."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    patterns = tuple(patterns)
    removed = []
    for path in sorted(directory.iterdir()):
        if (path.is_file() or path.is_symlink()) and _matches(path.name, patterns):
            path.unlink()
            removed.append(path)
    return removed


def _remove_if_empty(directory: Path) -> None:
    try:
        directory.rmdir()
    except OSError:  # not empty (a user's file), or gone: keep it
        pass


def remove_run_outputs(directory: Path) -> list[Path]:
    """The outputs of a run in ``directory`` (:data:`RUN_OUTPUTS`): ``shipcrane run --overwrite``."""
    return remove_files(directory, RUN_OUTPUTS)


def _remove_run_folders(parent: Path, names: Iterable[str], extra=()) -> list[Path]:
    """For each known ``names`` folder of ``parent``: ``extra`` files in it, and
    each of its subfolders' run outputs; folders left empty are removed."""
    removed = []
    for name in names:
        folder = Path(parent) / name
        if not folder.is_dir() or folder.is_symlink():
            continue
        removed += remove_files(folder, extra)
        for run in sorted(p for p in folder.iterdir() if p.is_dir() and not p.is_symlink()):
            removed += remove_run_outputs(run)
            _remove_if_empty(run)
        _remove_if_empty(folder)
    return removed


def remove_report_outputs(out_dir: Path, scenarios: Iterable[str]) -> list[Path]:
    """A report's outputs in ``out_dir``: :data:`REPORT_FILES`, and for each
    ``scenarios`` name (the bundled ones) the comparison figures of
    ``OUT/<scenario>/`` and the run outputs of its per-run folders
    ``OUT/<scenario>/<variant>/``, and the committed sweeps' analyses
    ``OUT/<sweep>/`` (:data:`REPORT_SWEEPS`): ``shipcrane report --overwrite``."""
    out_dir = Path(out_dir)
    removed = remove_files(out_dir, REPORT_FILES) + _remove_run_folders(out_dir, scenarios, COMPARISON_FIGURES)
    for sweep in REPORT_SWEEPS:
        folder = out_dir / sweep
        if folder.is_dir() and not folder.is_symlink():
            removed += remove_files(folder / "figures", SWEEP_FIGURES) + remove_files(folder, SWEEP_FILES)
            _remove_if_empty(folder / "figures")
            _remove_if_empty(folder)
    for calibration in REPORT_CALIBRATIONS:
        folder = out_dir / "calibration" / calibration
        if folder.is_dir() and not folder.is_symlink():
            removed += remove_files(folder, CALIBRATION_FILES)
            _remove_if_empty(folder)
            _remove_if_empty(folder.parent)
    return removed


def remove_fault_outputs(out_dir: Path, faults: Iterable[str], studies: Iterable[str]) -> list[Path]:
    """The fault study's outputs in ``out_dir``: :data:`FAULT_FILES`, the scenario
    files ``scenarios/<fault>--<study>.yaml`` and the run folders
    ``<fault>/<study>/`` of the known ``faults`` and ``studies`` (data/faults.yaml):
    ``shipcrane faults --overwrite``."""
    out_dir = Path(out_dir)
    faults, studies = list(faults), list(studies)
    removed = remove_files(out_dir, FAULT_FILES)
    scenarios = out_dir / FAULT_SCENARIOS_DIR
    removed += remove_files(scenarios, [f"{f}--{s}.yaml" for f in faults for s in studies])
    if scenarios.is_dir():
        _remove_if_empty(scenarios)
    for fault in faults:
        folder = out_dir / fault
        if folder.is_dir() and not folder.is_symlink():
            for study in studies:
                run = folder / study
                if run.is_dir() and not run.is_symlink():
                    removed += remove_run_outputs(run)
                    _remove_if_empty(run)
            _remove_if_empty(folder)
    return removed
