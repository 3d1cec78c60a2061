"""``shipcrane sweep SPEC``: many runs of a spec on Dask, into a folder that survives anything.

    shipcrane sweep SPEC [--out DIR] [--workers N] [--scheduler ADDRESS]
                         [--resume] [--overwrite] [--dry-run]
    shipcrane sweep analyse DIR [--pair A:B ...] [--baseline OTHER]
                                     statistics, figures and DIR/sweep.md of a finished sweep

Exit codes: 0 every point ran (a missed target is a result, not an error),
1 some points failed (their errors are in the table), 2 a problem of the
spec, of a point's inputs, or of the options, 130 interrupted (the table
holds every finished point; ``--resume`` runs the rest).
"""

from __future__ import annotations

import sys
from pathlib import Path

from shipcrane_drake.cli.sweep_analyse import run_analyse
from shipcrane_drake.cli.arguments import add_cluster_arguments, local_workers
from shipcrane_drake.engine.cluster import open_client
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.sweeps.plan import check_points, plan_sweep
from shipcrane_drake.sweeps.spec import load_sweep_spec
from shipcrane_drake.sweeps.sweep import open_sweep_folder, run_sweep

ANALYSE = "analyse"  # `shipcrane sweep analyse DIR`
EXIT_FAILED_POINTS = 1
EXIT_INTERRUPTED = 130
DRY_RUN_SHOWN = 20  # points listed by --dry-run (all are checked)


def add_sweep_arguments(sweep) -> None:
    sweep.add_argument("spec", metavar="SPEC|analyse",
                       help="a sweep spec (.yaml) or a bundled spec's name; or `analyse DIR`")
    sweep.add_argument("directory", metavar="DIR", nargs="?", help="with `analyse`: the sweep's --out folder")
    sweep.add_argument("--out", help="output folder (default: out/sweeps/NAME)")
    add_cluster_arguments(sweep)
    sweep.add_argument("--resume", action="store_true", help="finish the sweep in --out: run only its missing points")
    sweep.add_argument("--overwrite", action="store_true", help="start again in a --out that holds files")
    sweep.add_argument("--dry-run", action="store_true",
                       help="list the points and check each one's inputs; simulate nothing")
    sweep.add_argument("--pair", action="append", metavar="A:B",
                       help="with `analyse`: compare run labels A and B draw by draw (repeatable), "
                            "e.g. thesis:model-based")
    sweep.add_argument("--baseline", metavar="OTHER",
                       help="with `analyse`: another sweep folder on the same draws (checked); --pair may name its "
                            "run labels, e.g. --baseline out/sweeps/model-based-robustness --pair thesis:thesis-apparent")


def _print_problems(bad: dict, total: int) -> None:
    print(f"shipcrane: error: {len(bad)} of {total} points have input problems:", file=sys.stderr)
    for point, problems in list(bad.items())[:DRY_RUN_SHOWN]:
        for problem in problems:
            print(f"  - point {point}: {problem}", file=sys.stderr)
    if len(bad) > DRY_RUN_SHOWN:
        print(f"  ... and {len(bad) - DRY_RUN_SHOWN} more points", file=sys.stderr)


def _check_progress(done: int, total: int) -> None:
    if done == total or done % 50 == 0:
        print(f"checked {done}/{total} points", file=sys.stderr)


def run_sweep_command(args) -> int:
    if args.spec == ANALYSE:
        if not args.directory:
            raise UserInputError("sweep analyse: give the sweep's folder: shipcrane sweep analyse DIR")
        return run_analyse(args)
    if args.directory:
        raise UserInputError(f"sweep {args.spec} {args.directory}: one spec at a time (the folder is --out DIR)")
    if args.pair or args.baseline:
        raise UserInputError("sweep: --pair and --baseline go with `shipcrane sweep analyse DIR`")
    workers = local_workers(args)
    spec, path, data = load_sweep_spec(args.spec)
    plan = plan_sweep(spec, path.name, data, path.parent)
    out_dir = Path(args.out or Path("out") / "sweeps" / spec.name)
    print(f"sweep {spec.name}: {len(plan.rows)} design points ({spec.design.kind}) x {len(plan.runs)} run(s) "
          f"= {len(plan.points)} points" + (" (departs from the thesis)" if plan.departs_from_thesis() else ""))
    if args.dry_run:
        names = spec.parameter_names()
        for document in plan.points[:DRY_RUN_SHOWN]:
            values = ", ".join(f"{n}={document['values'][n]!r}" for n in names)
            print(f"  point {document['point']:5d}  {document['run']}: {values}")
        if len(plan.points) > DRY_RUN_SHOWN:
            print(f"  ... {len(plan.points) - DRY_RUN_SHOWN} more")
    bad = check_points(plan, progress=_check_progress if len(plan.points) > 50 else None)
    if bad:
        _print_problems(bad, len(plan.points))
        return 2
    if args.dry_run:
        print(f"every point's inputs are valid; nothing was simulated (run without --dry-run into {out_dir})")
        return 0
    records = open_sweep_folder(out_dir, plan, args.resume, args.overwrite)
    if args.resume:
        print(f"resuming: {len(records)} of {len(plan.points)} points are done; running {len(plan.points) - len(records)}")
    where = f"the cluster at {args.scheduler}" if args.scheduler else f"{workers} local worker(s)"
    print(f"running on {where}; results in {out_dir}")
    with open_client(workers, args.scheduler) as client:
        summary = run_sweep(plan, out_dir, client, records)
    counts = ", ".join(f"{n} {s}" for s, n in sorted(summary.statuses.items()))
    print(f"sweep {spec.name}: {sum(summary.statuses.values())}/{summary.total} points finished ({counts}); "
          f"{summary.ran} ran in {summary.wall_time_s:.0f} s ({summary.runs_per_hour:.0f} runs/h), "
          f"peak worker memory {summary.peak_rss_mb:.0f} MB; table: {out_dir / 'results.csv'}")
    if summary.interrupted:
        print(f"shipcrane: interrupted: {summary.missing} points not run; `shipcrane sweep {args.spec} --out "
              f"{out_dir} --resume` runs them", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAILED_POINTS if summary.statuses.get("failed") else 0
