"""``shipcrane faults``: its arguments; the study itself is ``report/fault_study.py``."""

from pathlib import Path

from shipcrane_drake.report.fault_study import run_fault_study


def add_faults_command(commands) -> None:
    """Registers ``shipcrane faults`` on the CLI's subparsers."""
    faults = commands.add_parser(
        "faults", help="the Chapter 4 studies under each sensor/model fault; DIR/faults.md")
    faults.add_argument("--out", default="out/faults", help="output folder (default: out/faults)")
    faults.add_argument("--jobs", type=int, default=None, help="parallel processes (default: the number of cores)")
    faults.add_argument("--quick", action="store_true", help="shortened runs (as report --quick)")
    faults.add_argument("--overwrite", action="store_true", help="allow writing into a non-empty --out")
    faults.add_argument("--fault", action="append", help="only this fault of data/faults.yaml (repeatable)")
    faults.add_argument("--study", action="append", help="only this study (repeatable)")
    faults.set_defaults(func=_cmd_faults)


def _cmd_faults(args) -> int:
    return run_fault_study(Path(args.out), jobs=args.jobs, quick=args.quick, overwrite=args.overwrite,
                           faults=args.fault, studies=args.study)
