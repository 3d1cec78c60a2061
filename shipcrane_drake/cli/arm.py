"""``shipcrane arm check NAME|FILE`` and ``shipcrane arm urdf NAME|FILE --out DIR`` (docs/arms.md).

check: reads and checks an arm file as scenarios are checked (every problem
    with its field and YAML line, exit 2), then prints its masses, reach,
    holding torques at the named poses, joint-range margins and where the IK
    will refuse to go (``analysis/arm_report.py``).
urdf:  writes the arm's URDF files (one per tool, one per payload, and a
    package.xml) as the simulator builds them (``model/urdf.py``).
"""

from __future__ import annotations

from pathlib import Path

from shipcrane_drake.cli.arguments import add_command, add_overwrite_argument, exit_codes
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_out_dir
from shipcrane_drake.model.arm import bundled_arms, load_arm
from shipcrane_drake.model.urdf import generated_files, write_urdf_dir

CHECK_EXIT_CODES = exit_codes(
    (0, "the arm is valid: its report printed"),
    (2, "bad input: the arm file's problems, each with its field and YAML line, or an unknown arm name"),
)
URDF_EXIT_CODES = exit_codes(
    (0, "the URDF files written"),
    (2, "bad input: an invalid arm (its problems listed) or a --out that holds files without --overwrite"),
)


def _arm(name_or_file: str):
    try:
        return load_arm(name_or_file)
    except UserInputError as error:
        raise UserInputError(str(error), getattr(error, "problems", None)) from None


def cmd_check(args) -> int:
    # deferred: the report builds Drake plants, which only `arm check` needs
    from shipcrane_drake.analysis.arm_report import arm_report

    if not args.condition_limit > 1.0 or args.condition_limit == float("inf"):
        raise UserInputError(f"--condition-limit {args.condition_limit:g}: must be a finite number > 1")
    arm = _arm(args.arm)
    print(arm_report(arm, condition_limit=args.condition_limit).text())
    return 0


def cmd_urdf(args) -> int:
    arm = _arm(args.arm)
    out = Path(args.out)
    check_out_dir(out, args.overwrite)
    names = set(generated_files(arm))
    for path in write_urdf_dir(arm, out):
        print(f"wrote {path}")
    print(f"{len(names)} files in {out}: the arm with each tool (shipcrane_TOOL_tool.urdf), each payload "
          "(payload_NAME.urdf, welded to the arm's end_effector frame) and package.xml")
    return 0


def add_arm_commands(commands) -> None:
    arm = add_command(commands, "arm", "check an arm file, or write its URDF (docs/arms.md)",
                      exit_codes((0, "done (`shipcrane arm check --help`, `arm urdf --help` list their own codes)"),
                                 (2, "bad input, or no subcommand given (this help is printed)")))
    sub = arm.add_subparsers(dest="arm_command", metavar="check|urdf")
    arm.set_defaults(func=lambda args: (arm.print_help(), 2)[1])
    names = ", ".join(sorted(bundled_arms()))

    check = add_command(sub, "check", "refuse a bad arm file by field and line; print masses, reach, holding torques, "
                                      "joint-range margins and singular configurations", CHECK_EXIT_CODES)
    check.add_argument("arm", metavar="NAME|FILE", help=f"a bundled arm ({names}) or an arm file")
    check.add_argument("--condition-limit", type=float, default=100.0, metavar="C",
                       help="the IK's bound on the Jacobian's condition number "
                            "(diagram.singularity_condition_limit; default 100)")
    check.set_defaults(func=cmd_check)

    urdf = add_command(sub, "urdf", "write the arm's URDF (one file per tool and per payload)", URDF_EXIT_CODES)
    urdf.add_argument("arm", metavar="NAME|FILE", help=f"a bundled arm ({names}) or an arm file")
    urdf.add_argument("--out", metavar="DIR", required=True, help="folder for the URDF files")
    add_overwrite_argument(urdf, "the URDF files there are replaced (other files are kept)")
    urdf.set_defaults(func=cmd_urdf)
