"""``shipcrane sweep analyse DIR``: its arguments; the document itself is ``report/sweep_report.py``."""

from pathlib import Path

from shipcrane_drake.errors import UserInputError


def parse_pair(text: str) -> tuple[str, str]:
    """``A:B`` -> (A, B): two run labels of the sweep."""
    a, sep, b = text.partition(":")
    if not sep or not a or not b or ":" in b:
        raise UserInputError(f"--pair {text!r}: give two run labels as A:B (e.g. thesis:model-based)")
    return a, b


def run_analyse(args) -> int:
    """Writes DIR/sweep.md and DIR/figures/*.png; 0. A folder that is not a sweep folder or has no
    results is a UserInputError: the CLI prints it and exits 2."""
    # deferred: pandas, SALib and matplotlib are loaded only by this command, not at every CLI start
    from shipcrane_drake.report.sweep_report import write_sweep_report
    from shipcrane_drake.sweeps.statistics import analyse_sweep

    pairs = [parse_pair(text) for text in getattr(args, "pair", None) or []]
    other = getattr(args, "baseline", None)
    if other and not pairs:
        raise UserInputError("sweep analyse --baseline: give the labels to compare with --pair A:B "
                             "(one of them may be the baseline's)")
    analysis = analyse_sweep(Path(args.directory))  # a folder that is no sweep's: its own UserInputError
    try:
        baseline = analyse_sweep(Path(other)) if other else None
    except UserInputError as error:
        raise UserInputError(f"sweep analyse --baseline: {error}") from None
    try:
        path = write_sweep_report(Path(args.directory), pairs, analysis=analysis, baseline=baseline)
    except ValueError as error:
        raise UserInputError(f"sweep analyse --pair: {error}") from None
    print(f"wrote {path} and its figures in {path.parent / 'figures'}/")
    return 0
