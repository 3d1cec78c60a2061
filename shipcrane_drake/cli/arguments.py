"""Command-line options shared by several ``shipcrane`` commands, and the help's exit-code lists.

One name per option across the commands: ``--workers N`` is the number of
local worker processes everywhere (``--jobs`` is its deprecated alias),
``--overwrite`` goes with every ``--out``, and every ``--help`` ends with
the command's exit codes (:func:`exit_codes`).
"""

import argparse
import sys
import textwrap

from shipcrane_drake.engine.cluster import check_scheduler_address, worker_count
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.model.arm import DEFAULT_ARM, Arm, load_arm

EXIT_CODES_HEADING = "exit codes:"

# The exit codes every command can end with (cli/main.py's handlers), in the words of the help.
BAD_INPUT = (2, "bad input: the message names the option or field and what it allows (no traceback; "
                "--debug shows one)")
INTERNAL = (4, "internal error (a bug): a one-line message; --debug shows the traceback")
INTERRUPTED = (130, "interrupted (Ctrl-C)")


def exit_codes(*codes) -> str:
    """The help's epilog: ``exit codes:`` then one ``CODE  meaning`` line per (code, meaning), in order.

    :data:`BAD_INPUT` and :data:`INTERNAL` are added where missing (every
    command can end with them), and :data:`INTERRUPTED` unless a code 130 of
    the command's own words is given.
    """
    codes = list(codes)
    given = {code for code, _ in codes}
    for common in (BAD_INPUT, INTERNAL, INTERRUPTED):
        if common[0] not in given:
            codes.append(common)
    codes.sort(key=lambda item: item[0])
    return EXIT_CODES_HEADING + "\n" + "\n".join(f"  {code:<4} {meaning}" for code, meaning in codes)


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, except that the exit-code epilog keeps one code a line (each wrapped under itself)."""

    def _fill_text(self, text, width, indent):
        if not text.startswith(EXIT_CODES_HEADING):
            return super()._fill_text(text, width, indent)
        lines = text.splitlines()
        filled = [indent + lines[0]]
        for line in lines[1:]:
            filled.append(textwrap.fill(line, max(width, 40), initial_indent=indent,
                                        subsequent_indent=indent + " " * 7))
        return "\n".join(filled)


def add_command(commands, name: str, help: str, codes: str, **kwargs) -> argparse.ArgumentParser:
    """A subcommand whose ``--help`` shows ``help`` on top and ends with ``codes`` (:func:`exit_codes`)."""
    kwargs.setdefault("description", help[:1].upper() + help[1:] + ("" if help.endswith(".") else "."))
    return commands.add_parser(name, help=help, epilog=codes, formatter_class=HelpFormatter, **kwargs)


class DeprecatedAlias(argparse.Action):
    """An option's old name: stores into the new one's ``dest`` and warns on stderr that it is deprecated."""

    def __init__(self, option_strings, dest, replacement: str, **kwargs):
        self.replacement = replacement
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"shipcrane: warning: {option_string} is deprecated: use {self.replacement}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_workers_argument(parser) -> None:
    """``--workers N`` (local worker processes) and its deprecated alias ``--jobs N``."""
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--jobs", dest="workers", type=int, metavar="N", default=argparse.SUPPRESS,
                        action=DeprecatedAlias, replacement="--workers", help="deprecated: use --workers")


def add_arm_argument(parser) -> None:
    """``--arm NAME|FILE``: a bundled arm (``shipcrane list``) or an arm file (docs/arms.md)."""
    parser.add_argument("--arm", default=DEFAULT_ARM, metavar="NAME|FILE",
                        help=f"the arm: a bundled name (`shipcrane list`) or an arm file, docs/arms.md "
                             f"(default: {DEFAULT_ARM}, the thesis's)")


def arm_of(args) -> Arm:
    """The arm ``--arm`` names; a bad name or file is a UserInputError naming ``--arm``."""
    try:
        return load_arm(args.arm)
    except UserInputError as error:
        problems = getattr(error, "problems", None) or [str(error)]
        raise UserInputError(f"--arm {args.arm}: " + str(error).removeprefix("arm: "), problems) from None


def add_overwrite_argument(parser, what: str = "an earlier run's outputs there are removed first, and only those "
                                               "(other files are kept)") -> None:
    parser.add_argument("--overwrite", action="store_true", help=f"allow writing into a non-empty --out; {what}")


def add_cluster_arguments(parser, scheduler_help: str = "run on the Dask cluster at tcp://HOST:PORT instead of a "
                                                         "local one") -> None:
    """``--workers`` (``--jobs``) and ``--scheduler`` of a command that runs its points on the engine."""
    add_workers_argument(parser)
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None, help=scheduler_help)


def local_workers(args):
    """The local cluster's worker count, or None with ``--scheduler`` (UserInputError for both, or a bad value)."""
    if args.scheduler:
        check_scheduler_address(args.scheduler)
        if args.workers is not None:
            raise UserInputError("--workers: only for the local cluster; a --scheduler's cluster has its own workers")
        return None
    return worker_count(args.workers)


def add_many_runs_arguments(parser, out_default: str, quick_help: str) -> None:
    """The options of a command that runs many studies into one folder (report, faults)."""
    parser.add_argument("--out", default=out_default, metavar="DIR", help=f"output folder (default: {out_default})")
    add_cluster_arguments(parser, "run on the Dask cluster at tcp://HOST:PORT (its workers must see --out)")
    parser.add_argument("--quick", action="store_true", help=quick_help)
    add_overwrite_argument(parser)
