"""The --out folder of a command whose runs are staged sweeps (``calibrate``, ``gains tune``): its check and its
``--overwrite``.

Such a command writes a few files in DIR and one sweep folder per stage,
DIR/<stage>/ (the manifest, the tables, points/NNNNN.json; sweep.md and
figures/*.png if `shipcrane sweep analyse` was run on it). ``--overwrite``
removes those, and only those: a user's own file keeps its folder.
"""

from __future__ import annotations

import re
from pathlib import Path

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_out_dir
from shipcrane_drake.report.outputs import SWEEP_FIGURES, SWEEP_FILES, remove_files
from shipcrane_drake.sweeps.results import MANIFEST_FILE, POINTS_DIR, RESULTS_CSV, RESULTS_PARQUET, SESSIONS_FILE

STAGE_FILES = (MANIFEST_FILE, RESULTS_CSV, RESULTS_PARQUET, SESSIONS_FILE) + SWEEP_FILES
POINT_RECORDS = ("[0-9][0-9][0-9][0-9][0-9]*.json",)


def remove_if_empty(folder: Path) -> None:
    try:
        folder.rmdir()
    except OSError:  # not empty (a user's file), or gone: keep it
        pass


def remove_staged_outputs(out_dir: Path, files, stage_folder: re.Pattern, sub_folders=()) -> list[Path]:
    """``files`` in ``out_dir``, each ``(folder, patterns)`` of ``sub_folders``, and in every stage folder (a name
    ``stage_folder`` matches) its sweep files, point records and analysis figures; folders left empty are
    removed. Returns the removed files."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return []
    removed = remove_files(out_dir, files)
    for name, patterns in sub_folders:
        if (out_dir / name).is_dir() and not (out_dir / name).is_symlink():
            removed += remove_files(out_dir / name, patterns)
            remove_if_empty(out_dir / name)
    for folder in sorted(out_dir.iterdir()):
        if not folder.is_dir() or folder.is_symlink() or not stage_folder.fullmatch(folder.name):
            continue
        removed += remove_files(folder, STAGE_FILES)
        for sub, patterns in ((POINTS_DIR, POINT_RECORDS), ("figures", SWEEP_FIGURES)):
            if (folder / sub).is_dir() and not (folder / sub).is_symlink():
                removed += remove_files(folder / sub, patterns)
                remove_if_empty(folder / sub)
        remove_if_empty(folder)
    return removed


def check_staged_out(out_dir: Path, resume: bool, overwrite: bool, what: str) -> None:
    """``--out`` of a ``what`` (calibration, tuning): refused (UserInputError) if it holds files, unless
    ``--resume`` or ``--overwrite``."""
    if resume and overwrite:
        raise UserInputError(f"--resume and --overwrite: --resume finishes the {what} in --out, --overwrite "
                             "starts it again; give one")
    try:
        check_out_dir(out_dir, overwrite or resume)
    except UserInputError:
        if not out_dir.is_dir():
            raise  # a file, or inside one: check_out_dir's own message
        raise UserInputError(f"--out {out_dir}: the folder holds files already; pass --resume to finish that "
                             f"{what}, --overwrite to start again, or choose another --out") from None
