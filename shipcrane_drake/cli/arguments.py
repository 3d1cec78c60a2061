"""Command-line options shared by several ``shipcrane`` commands."""


def add_many_runs_arguments(parser, out_default: str, quick_help: str) -> None:
    """The options of a command that runs many studies into one folder (report, faults)."""
    parser.add_argument("--out", default=out_default, help=f"output folder (default: {out_default})")
    parser.add_argument("--jobs", type=int, default=None, help="parallel processes (default: the number of cores)")
    parser.add_argument("--quick", action="store_true", help=quick_help)
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty --out; an earlier run's outputs there are removed first")
