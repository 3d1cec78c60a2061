"""``shipcrane calibrate SPEC``: the unknowns fitted to a fit set of thesis numbers, tested on held-out ones.

    shipcrane calibrate SPEC [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume]

Every run goes through the sweep engine (``sweeps.calibration``); the
result is DIR/calibration.md, calibration.json and reading.yaml, a reading
overlay the user may select with ``--reading DIR/reading.yaml``: never the default. Exit codes:
0 done, 2 a problem of the spec or the options, 130 interrupted
(``--resume`` finishes it).
"""

from __future__ import annotations

from pathlib import Path

from shipcrane_drake.cli.arguments import add_cluster_arguments, local_workers
from shipcrane_drake.engine.cluster import open_client
from shipcrane_drake.sweeps.calibration import READING_FILE, load_calibration_spec, run_calibration

EXIT_INTERRUPTED = 130


def add_calibrate_command(commands) -> None:
    calibrate = commands.add_parser("calibrate", help="fit the unknowns to thesis numbers (through the sweep engine); "
                                                      "test on held-out ones; DIR/calibration.md")
    calibrate.add_argument("spec", metavar="SPEC", help="a calibration spec (.yaml) or a bundled one's name (thesis-fit)")
    calibrate.add_argument("--out", help="output folder (default: out/calibrations/NAME)")
    add_cluster_arguments(calibrate)
    calibrate.add_argument("--resume", action="store_true", help="finish the calibration in --out")
    calibrate.set_defaults(func=run_calibrate_command)


def run_calibrate_command(args) -> int:
    workers = local_workers(args)
    spec, path, data = load_calibration_spec(args.spec)
    out_dir = Path(args.out or Path("out") / "calibrations" / spec.name)
    print(f"calibrate {spec.name}: {len(spec.fitted_unknowns())} unknowns, fit set {spec.fit}; results in {out_dir}")
    try:
        with open_client(workers, args.scheduler) as client:
            result = run_calibration(spec, path, data, out_dir, client, resume=args.resume)
    except KeyboardInterrupt:
        print(f"shipcrane: interrupted; `shipcrane calibrate {args.spec} --out {out_dir} --resume` finishes it")
        return EXIT_INTERRUPTED
    counts = result["held_out_reproduced"]
    print(f"fit loss: default {result['loss']['default']:.4g}, calibrated {result['loss']['calibrated']:.4g}; "
          f"held-out reproduced: default {counts['default']}/{counts['of']}, calibrated {counts['calibrated']}/{counts['of']}")
    print(f"wrote {out_dir / 'calibration.md'} (the calibrated reading: {out_dir / READING_FILE}, selected with "
          f"--reading {out_dir / READING_FILE}; the default reading is unchanged)")
    return 0
