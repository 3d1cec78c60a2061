"""``shipcrane report``: its arguments and exit code; the report itself is ``report/report.py``.

``run_report`` returns 0 when every run ran, whatever the targets say (a
target that FAILs is a result the report shows). ``--fail-on-miss`` is for
a CI that wants exit 1 then: once the report is written, the CLI reads
OUT/summary.json and exits 1 if any row of its ``summary_table`` has
``"pass": false`` (:func:`report_exit_code`). A row that is not judged
(``"pass": null``: no target, or a run that did not finish) is no miss.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from shipcrane_drake.cli.arguments import add_command, add_many_runs_arguments, exit_codes, local_workers
from shipcrane_drake.report.report import run_report

SUMMARY_JSON = "summary.json"  # one of report/outputs.py REPORT_FILES
EXIT_MISSED = 1

REPORT_EXIT_CODES = exit_codes(
    (0, "every run ran, even if targets FAIL (the Summary table and summary.json say which); "
        "with --fail-on-miss, every judged target holds too"),
    (1, "a run failed (its error is in the report), or with --fail-on-miss a judged target FAILs "
        "(each one is printed)"),
    (2, "bad input (an unknown --study, a bad --workers or --scheduler, a --out that holds files without "
        "--overwrite, ...): nothing is run or removed"),
    (130, "interrupted (Ctrl-C): the report of the runs that finished is written"),
)


def add_report_command(commands) -> None:
    """Registers ``shipcrane report`` on the CLI's subparsers."""
    report = add_command(commands, "report", "run every study and comparison; write DIR/report.md",
                         REPORT_EXIT_CODES)
    add_many_runs_arguments(report, "out/report", "shortened runs (for a smoke test), not the thesis's")
    report.add_argument("--study", action="append", help="only this scenario (repeatable)")
    report.add_argument("--no-replays", action="store_true", help="skip the 3D replay (replay.html) of each study")
    report.add_argument("--fail-on-miss", action="store_true",
                        help="exit 1 when a judged target FAILs (for a CI); without it a FAIL is a result, exit 0")
    report.set_defaults(func=run_report_command)


def missed_targets(summary: dict) -> list[dict]:
    """The rows of a report's ``summary_table`` whose judged target FAILs (``"pass": false``)."""
    return [row for row in summary.get("summary_table", []) if row.get("pass") is False]


def report_exit_code(code: int, summary: dict | None, fail_on_miss: bool) -> int:
    """The exit code of ``shipcrane report``: ``run_report``'s ``code`` (0 every run ran, 1 a run failed,
    130 interrupted), except that with ``fail_on_miss`` a 0 becomes 1 when ``summary`` (OUT/summary.json)
    has a target that FAILs."""
    if code != 0 or not fail_on_miss:
        return code
    return EXIT_MISSED if missed_targets(summary or {}) else 0


def _describe(row: dict) -> str:
    return f"{row.get('scenario', '?')}: {row.get('measure', '?')}: {row.get('ours', '?')} (target {row.get('target', '?')})"


def run_report_command(args) -> int:
    workers = local_workers(args)
    out = Path(args.out)
    code = run_report(out, jobs=workers, quick=args.quick, overwrite=args.overwrite, studies=args.study,
                      replays=not args.no_replays, scheduler=args.scheduler)
    summary = None
    if code == 0 and args.fail_on_miss:
        summary = json.loads((out / SUMMARY_JSON).read_text())
    final = report_exit_code(code, summary, args.fail_on_miss)
    if final != code:
        missed = missed_targets(summary)
        print(f"shipcrane: report --fail-on-miss: {len(missed)} judged target(s) FAIL:", file=sys.stderr)
        for row in missed:
            print(f"  - {_describe(row)}", file=sys.stderr)
    return final
