"""``shipcrane sweep run SPEC`` and ``sweep analyse DIR``: many runs of a spec on Dask, and their statistics.

    shipcrane sweep run SPEC [--out DIR] [--workers N] [--scheduler ADDRESS]
                             [--resume] [--overwrite] [--dry-run]
        many runs into a folder that survives anything (``shipcrane sweep
        SPEC`` is the same command: :func:`bare_sweep_as_run`)
    shipcrane sweep analyse DIR [--pair A:B ...] [--baseline OTHER]
        statistics, figures and DIR/sweep.md of a finished sweep (cli/sweep_analyse.py)

Exit codes of ``run``: 0 every point ran (a missed target is a result, not
an error), 1 some points failed (their errors are in the table), 2 a
problem of the spec, of a point's inputs, or of the options, 130
interrupted (the table holds every finished point; ``--resume`` runs the
rest). ``analyse``: 0 written, 2 not a sweep folder, no results, or a bad
``--pair``/``--baseline``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shipcrane_drake.cli.arguments import (
    add_cluster_arguments,
    add_command,
    add_overwrite_argument,
    exit_codes,
    local_workers,
)
from shipcrane_drake.cli.sweep_analyse import run_analyse
from shipcrane_drake.engine.cluster import open_client
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.sweeps.plan import check_points, plan_sweep
from shipcrane_drake.sweeps.spec import load_sweep_spec
from shipcrane_drake.sweeps.sweep import open_sweep_folder, run_sweep

RUN, ANALYSE = "run", "analyse"  # `shipcrane sweep run SPEC`, `shipcrane sweep analyse DIR`
SUBCOMMANDS = (RUN, ANALYSE, "analyze")
EXIT_FAILED_POINTS = 1
EXIT_INTERRUPTED = 130
DRY_RUN_SHOWN = 20  # points listed by --dry-run (all are checked)

RUN_EXIT_CODES = exit_codes(
    (0, "every point ran (a point that misses a target is a result, not an error); with --dry-run, every "
        "point's inputs are valid"),
    (1, "some points failed: their errors are in DIR/results.csv"),
    (2, "bad input: a problem of the spec (its field and line named), of a point's inputs (each listed) or of "
        "the options; nothing is run"),
    (130, "interrupted (Ctrl-C or SIGTERM): DIR/results.csv holds every finished point; --resume runs the rest"),
)
ANALYSE_EXIT_CODES = exit_codes(
    (0, "DIR/sweep.md and DIR/figures/ written"),
    (2, "bad input: DIR is not a sweep folder or holds no results, or a bad --pair or --baseline"),
)


def add_sweep_command(commands):
    """Registers ``sweep run`` and ``sweep analyse`` (alias ``analyze``); returns the ``sweep`` parser."""
    sweep = add_command(
        commands, "sweep", "many runs of a sweep spec on Dask (local or --scheduler), and the statistics of a "
                           "finished sweep",
        exit_codes((0, "done (`shipcrane sweep run --help` and `sweep analyse --help` list their own codes)"),
                   (1, "sweep run: some points failed"),
                   (2, "bad input, or no subcommand given (this help is printed)")),
        description="Many runs of a sweep spec on Dask (local or --scheduler), and the statistics of a finished "
                    "sweep. `shipcrane sweep SPEC ...` is `shipcrane sweep run SPEC ...`.")
    sub = sweep.add_subparsers(dest="sweep_command", metavar="run|analyse")
    sweep.set_defaults(func=lambda args: (sweep.print_help(), 2)[1])

    run = add_command(sub, RUN, "run every point of a sweep spec; DIR/results.csv (also: shipcrane sweep SPEC)",
                      RUN_EXIT_CODES)
    add_sweep_run_arguments(run)
    run.set_defaults(func=run_sweep_command)

    analyse = add_command(sub, ANALYSE, "statistics, figures and DIR/sweep.md of a finished sweep folder",
                          ANALYSE_EXIT_CODES, aliases=["analyze"])
    add_sweep_analyse_arguments(analyse)
    analyse.set_defaults(func=run_analyse)
    return sweep


def add_sweep_run_arguments(run) -> None:
    run.add_argument("spec", metavar="SPEC", help="a sweep spec (.yaml) or a bundled spec's name")
    run.add_argument("--out", metavar="DIR", help="output folder (default: out/sweeps/NAME)")
    add_cluster_arguments(run)
    run.add_argument("--resume", action="store_true", help="finish the sweep in --out: run only its missing points")
    add_overwrite_argument(run, "the earlier sweep's manifest, tables and point records there are removed first")
    run.add_argument("--dry-run", action="store_true",
                     help="list the points and check each one's inputs; simulate nothing")


def add_sweep_analyse_arguments(analyse) -> None:
    analyse.add_argument("directory", metavar="DIR", help="the sweep's folder (its --out)")
    analyse.add_argument("--pair", action="append", metavar="A:B",
                         help="compare run labels A and B draw by draw (repeatable), e.g. thesis:model-based")
    analyse.add_argument("--baseline", metavar="OTHER",
                         help="another sweep folder on the same draws (checked); --pair may name its run labels, "
                              "e.g. --baseline out/sweeps/model-based-robustness --pair thesis:thesis-apparent")


def value_options(sweep_parser) -> set[str]:
    """The option strings of ``sweep run`` and ``sweep analyse`` that take a value (``--out DIR``)."""
    options = set()
    for action in sweep_parser._actions:  # argparse keeps its subcommands only here
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                for option in sub._actions:
                    if option.option_strings and option.nargs != 0:
                        options.update(option.option_strings)
    return options


def bare_sweep_as_run(argv: list[str], takes_value) -> list[str]:
    """``sweep [OPTIONS] SPEC ...`` -> ``sweep run [OPTIONS] SPEC ...``; every other command line unchanged.

    The older forms keep working: ``sweep SPEC`` (the subcommand ``run`` is
    inserted after ``sweep``) and ``sweep [OPTIONS] analyse DIR`` (the
    subcommand is moved before the options). ``takes_value``: the options
    whose value is the next word (:func:`value_options`), skipped when the
    first word that is not an option is looked for. ``shipcrane``'s own
    options before the command take no value.
    """
    argv = list(argv)
    command = next((i for i, word in enumerate(argv) if not word.startswith("-")), None)
    if command is None or argv[command] != "sweep":
        return argv
    head, rest = argv[:command + 1], argv[command + 1:]
    if not rest or rest[0] in ("-h", "--help"):
        return argv
    i = 0
    while i < len(rest):
        word = rest[i]
        if word == "--":
            break
        if word.startswith("-"):
            i += 2 if word in takes_value else 1
            continue
        if word in SUBCOMMANDS:
            return head + [word] + rest[:i] + rest[i + 1:]
        break
    return head + [RUN] + rest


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
    """``shipcrane sweep run SPEC``: the exit code of :data:`RUN_EXIT_CODES`."""
    if args.resume and args.overwrite:
        raise UserInputError("--resume and --overwrite: --resume finishes the sweep in --out, --overwrite starts "
                             "it again; give one")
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
        print(f"shipcrane: interrupted: {summary.missing} points not run; `shipcrane sweep run {args.spec} --out "
              f"{out_dir} --resume` runs them", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAILED_POINTS if summary.statuses.get("failed") else 0
