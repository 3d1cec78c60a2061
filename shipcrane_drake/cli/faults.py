"""``shipcrane faults``: its arguments; the study itself is ``report/fault_study.py``."""

from pathlib import Path

from shipcrane_drake.cli.arguments import add_command, add_many_runs_arguments, exit_codes, local_workers
from shipcrane_drake.report.fault_study import run_fault_study

FAULTS_EXIT_CODES = exit_codes(
    (0, "every run ran (a fault that breaks a target is a result: faults.md says which)"),
    (1, "a run failed: its error is in faults.md"),
    (2, "bad input (an unknown --fault or --study, a --out that holds files without --overwrite, ...): "
        "nothing is run or removed"),
    (130, "interrupted (Ctrl-C): faults.md and faults.json are written, marked interrupted"),
)


def add_faults_command(commands) -> None:
    """Registers ``shipcrane faults`` on the CLI's subparsers."""
    faults = add_command(commands, "faults", "the Chapter 4 studies under each sensor/model fault; DIR/faults.md",
                         FAULTS_EXIT_CODES)
    add_many_runs_arguments(faults, "out/faults", "shortened runs (as report --quick)")
    faults.add_argument("--fault", action="append", help="only this fault of data/faults.yaml (repeatable)")
    faults.add_argument("--study", action="append", help="only this study (repeatable)")
    faults.set_defaults(func=_cmd_faults)


def _cmd_faults(args) -> int:
    workers = local_workers(args)
    return run_fault_study(Path(args.out), jobs=workers, quick=args.quick, overwrite=args.overwrite,
                           faults=args.fault, studies=args.study, scheduler=args.scheduler)
