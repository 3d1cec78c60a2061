"""``shipcrane sweep analyse DIR``: its arguments; the document itself is ``report/sweep_report.py``."""

from pathlib import Path


def run_analyse(args) -> int:
    """Writes DIR/sweep.md and DIR/figures/*.png; 0. A folder that is not a sweep folder or has no
    results is a UserInputError: the CLI prints it and exits 2."""
    # deferred: pandas, SALib and matplotlib are loaded only by this command, not at every CLI start
    from shipcrane_drake.report.sweep_report import write_sweep_report

    path = write_sweep_report(Path(args.directory))
    print(f"wrote {path} and its figures in {path.parent / 'figures'}/")
    return 0
