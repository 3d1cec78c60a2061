"""Command-line options shared by several ``shipcrane`` commands."""

from shipcrane_drake.engine.cluster import check_scheduler_address, worker_count
from shipcrane_drake.errors import UserInputError


def add_cluster_arguments(parser) -> None:
    """``--workers`` and ``--scheduler`` of a command that runs its points on the engine (sweep, calibrate)."""
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask cluster at tcp://HOST:PORT instead of a local one")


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
    parser.add_argument("--out", default=out_default, help=f"output folder (default: {out_default})")
    parser.add_argument("--jobs", type=int, default=None,
                        help="worker processes of the local cluster (default: the number of cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on the Dask cluster at tcp://HOST:PORT (its workers must see --out)")
    parser.add_argument("--quick", action="store_true", help=quick_help)
    parser.add_argument("--overwrite", action="store_true",
                        help="allow writing into a non-empty --out; an earlier run's outputs there are removed first")
