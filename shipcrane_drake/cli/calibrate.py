"""``shipcrane calibrate SPEC``: the unknowns fitted to a fit set of thesis numbers, tested on held-out ones.

    shipcrane calibrate SPEC [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume | --overwrite]

Every run goes through the sweep engine (``sweeps.calibration``); the
result is DIR/calibration.md, calibration.json and reading.yaml, a reading
overlay the user may select with ``--reading DIR/reading.yaml``: never the
default. Each stage is a sweep folder DIR/STAGE (design, refine-N, default,
calibrated). Exit codes: :data:`CALIBRATE_EXIT_CODES`.

``--overwrite`` removes an earlier calibration's outputs from DIR once the
inputs are checked, and only those (:func:`remove_calibration_outputs`);
the folder's other files are kept.
"""

from __future__ import annotations

import re
from pathlib import Path

from shipcrane_drake.cli.arguments import (
    add_cluster_arguments,
    add_command,
    add_overwrite_argument,
    exit_codes,
    local_workers,
)
from shipcrane_drake.cli.staged_outputs import check_staged_out, remove_staged_outputs
from shipcrane_drake.engine.cluster import open_client
from shipcrane_drake.sweeps.calibration import READING_FILE, load_calibration_spec, run_calibration

EXIT_INTERRUPTED = 130

# What a calibration writes (sweeps/calibration.py): its three files in DIR, and one
# sweep folder per stage, DIR/<stage>/ (cli/staged_outputs.py).
CALIBRATION_OUTPUTS = ("calibration.json", "calibration.md", READING_FILE)
STAGE_FOLDER = re.compile(r"(design|default|calibrated|refine-[0-9]+)")

CALIBRATE_EXIT_CODES = exit_codes(
    (0, "done: DIR/calibration.md, calibration.json and reading.yaml written (a stage's failed point is "
        "recorded in its results.csv)"),
    (2, "bad input: a problem of the spec (its field and line named) or of the options, a --out that holds "
        "files (without --resume or --overwrite), or no run measured every fit quantity"),
    (130, "interrupted (Ctrl-C): every finished run is kept; --resume finishes the calibration"),
)


def add_calibrate_command(commands) -> None:
    calibrate = add_command(commands, "calibrate", "fit the unknowns to thesis numbers (through the sweep engine); "
                                                   "test on held-out ones; DIR/calibration.md", CALIBRATE_EXIT_CODES)
    calibrate.add_argument("spec", metavar="SPEC", help="a calibration spec (.yaml) or a bundled one's name (thesis-fit)")
    calibrate.add_argument("--out", metavar="DIR", help="output folder (default: out/calibrations/NAME)")
    add_cluster_arguments(calibrate)
    calibrate.add_argument("--resume", action="store_true", help="finish the calibration in --out")
    add_overwrite_argument(calibrate, "an earlier calibration's outputs there (its three files and stage folders) "
                                      "are removed first, and only those (other files are kept)")
    calibrate.set_defaults(func=run_calibrate_command)


def remove_calibration_outputs(out_dir: Path) -> list[Path]:
    """An earlier calibration's outputs in ``out_dir``, and only those: :data:`CALIBRATION_OUTPUTS`, and in
    each stage folder (:data:`STAGE_FOLDER`) its sweep files, point records and analysis figures. Folders left
    empty are removed; a user's file keeps its folder. Returns the removed files."""
    return remove_staged_outputs(out_dir, CALIBRATION_OUTPUTS, STAGE_FOLDER)


def check_calibration_out(out_dir: Path, resume: bool, overwrite: bool) -> None:
    """``--out`` of a calibration: refused (UserInputError) if it holds files, unless ``--resume`` or ``--overwrite``."""
    check_staged_out(out_dir, resume, overwrite, "calibration")


def run_calibrate_command(args) -> int:
    workers = local_workers(args)
    spec, path, data = load_calibration_spec(args.spec)
    out_dir = Path(args.out or Path("out") / "calibrations" / spec.name)
    check_calibration_out(out_dir, args.resume, args.overwrite)
    if args.overwrite:  # the inputs are checked: no output of an earlier calibration stays beside the new one
        remove_calibration_outputs(out_dir)
    print(f"calibrate {spec.name}: {len(spec.fitted_unknowns())} unknowns, fit set {spec.fit}; results in {out_dir}")
    try:
        with open_client(workers, args.scheduler) as client:
            # After --overwrite the folder holds at most the user's own files: run_calibration refuses a
            # non-empty folder unless resuming, and resuming a folder without stage manifests starts every stage.
            result = run_calibration(spec, path, data, out_dir, client, resume=args.resume or args.overwrite)
    except KeyboardInterrupt:
        print(f"shipcrane: interrupted; `shipcrane calibrate {args.spec} --out {out_dir} --resume` finishes it")
        return EXIT_INTERRUPTED
    counts = result["held_out_reproduced"]
    print(f"fit loss: default {result['loss']['default']:.4g}, calibrated {result['loss']['calibrated']:.4g}; "
          f"held-out reproduced: default {counts['default']}/{counts['of']}, calibrated {counts['calibrated']}/{counts['of']}")
    print(f"wrote {out_dir / 'calibration.md'} (the calibrated reading: {out_dir / READING_FILE}, selected with "
          f"--reading {out_dir / READING_FILE}; the default reading is unchanged)")
    return 0
