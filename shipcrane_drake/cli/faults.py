"""``shipcrane faults``: its arguments; the study itself is ``report/fault_study.py``."""

from pathlib import Path

from shipcrane_drake.cli.arguments import add_many_runs_arguments
from shipcrane_drake.report.fault_study import run_fault_study


def add_faults_command(commands) -> None:
    """Registers ``shipcrane faults`` on the CLI's subparsers."""
    faults = commands.add_parser(
        "faults", help="the Chapter 4 studies under each sensor/model fault; DIR/faults.md")
    add_many_runs_arguments(faults, "out/faults", "shortened runs (as report --quick)")
    faults.add_argument("--fault", action="append", help="only this fault of data/faults.yaml (repeatable)")
    faults.add_argument("--study", action="append", help="only this study (repeatable)")
    faults.set_defaults(func=_cmd_faults)


def _cmd_faults(args) -> int:
    return run_fault_study(Path(args.out), jobs=args.jobs, quick=args.quick, overwrite=args.overwrite,
                           faults=args.fault, studies=args.study, scheduler=args.scheduler)
