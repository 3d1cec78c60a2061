"""Command-line options shared by several ``shipcrane`` commands."""


def add_many_runs_arguments(parser, out_default: str, quick_help: str) -> None:
    """The options of a command that runs many studies into one folder (report, faults)."""
    parser.add_argument("--out", default=out_default, help=f"output folder (default: {out_default})")
    parser.add_argument("--jobs", type=int, default=None,
                        help="worker processes of the local cluster (default: the number of cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on the Dask cluster at tcp://HOST:PORT (its workers must see --out)")
    parser.add_argument("--quick", action="store_true", help=quick_help)
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty --out; an earlier run's outputs there are removed first")
