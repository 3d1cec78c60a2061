"""Sweep throughput: the engine on N local workers against one plain process, in one sitting.

Runs the same points (a seeded Latin hypercube over the light-payload task's
payload-model mass error, shortened to its first segment by default) twice:

1. one after the other in THIS process, through ``sweeps.point.run_point``
   (no Dask at all): the single-process rate;
2. through ``shipcrane sweep`` machinery (a LocalCluster of ``--workers``
   single-threaded workers, the progress events, the records and tables
   written after every point).

It prints both rates in runs per hour, their ratio against ``workers`` x the
single-process rate, the per-point scheduling overhead (the sweep's wall
time x workers, less the points' own wall times, per point) and the peak RSS
of a worker. No assertion: a benchmark, run on demand.

Usage:
    .venv/bin/python benchmarks/sweep_throughput.py               # 40 points, 2 workers
    .venv/bin/python benchmarks/sweep_throughput.py --points 10 --segments 0   # full runs
"""

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path


def _spec_text(points: int, segments: int, recycle_after: int) -> str:
    shorten = f'set: ["variants[0].max_segments={segments}"]\n' if segments else ""
    return (
        "name: throughput\n"
        "runs:\n  - {scenario: light-payload, variant: compensated}\n"
        + shorten
        + "parameters:\n"
        "  - {name: mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1}\n"
        f"design: {{kind: latin_hypercube, samples: {points}, seed: 1}}\n"
        "metrics: [peak_translational_error_m]\n"
        f"recycle_after: {recycle_after}\n"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=40)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--segments", type=int, default=1, help="run the first N segments (0: the whole task)")
    parser.add_argument("--recycle-after", type=int, default=10, help="points per worker process (the spec default)")
    args = parser.parse_args()

    from shipcrane_drake.engine.cluster import open_client
    from shipcrane_drake.sweeps.plan import plan_sweep
    from shipcrane_drake.sweeps.point import run_point
    from shipcrane_drake.sweeps.results import finished_points
    from shipcrane_drake.sweeps.spec import parse_sweep_spec
    from shipcrane_drake.sweeps.sweep import open_sweep_folder, run_sweep

    text = _spec_text(args.points, args.segments, args.recycle_after)
    spec = parse_sweep_spec(text, "throughput.yaml")
    plan = plan_sweep(spec, "throughput.yaml", text.encode(), Path("."))

    print(f"{len(plan.points)} points of the light-payload task "
          f"({'first %d segment(s)' % args.segments if args.segments else 'whole task'})", flush=True)
    start = time.monotonic()
    single = []
    for document in plan.points:
        t0 = time.monotonic()
        run_point(document)
        single.append(time.monotonic() - t0)
    single_wall = time.monotonic() - start
    single_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    single_rate = 3600.0 * len(single) / single_wall
    print(f"one process, no Dask:  {single_wall:7.1f} s  {single_rate:7.0f} runs/h  "
          f"({single_wall / len(single):.2f} s per point, peak RSS {single_rss:.0f} MB)", flush=True)

    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "sweep"
        records = open_sweep_folder(out, plan, resume=False, overwrite=False)
        start = time.monotonic()
        with open_client(args.workers) as client:
            ready = time.monotonic()
            summary = run_sweep(plan, out, client, records, stream=open("/dev/null", "w"))
        total = time.monotonic() - start
        points = finished_points(out).values()
        point_wall = sum(r["wall_time_s"] for r in points)
        peak = max(r["peak_rss_mb"] for r in points)
    sweep_rate = 3600.0 * summary.ran / summary.wall_time_s
    overhead = (summary.wall_time_s * args.workers - point_wall) / summary.ran
    print(f"sweep, {args.workers} workers:     {summary.wall_time_s:7.1f} s  {sweep_rate:7.0f} runs/h  "
          f"(cluster start {ready - start:.1f} s, close {total - summary.wall_time_s - (ready - start):.1f} s, "
          f"not counted)")
    print(f"ratio: {sweep_rate / (args.workers * single_rate):.2f} of {args.workers} x the single-process rate")
    print(f"scheduling overhead: {overhead:.2f} s per point (workers x wall - the points' own wall times); "
          f"a point's own wall time {point_wall / summary.ran:.2f} s on a worker vs {single_wall / len(single):.2f} s "
          "in one process")
    print(f"peak RSS of a worker: {peak:.0f} MB (recycled every {spec.recycle_after} points)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
