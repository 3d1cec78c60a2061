"""Does building and running a scenario many times in one process leak memory?

pydrake Python systems have had reference-cycle leaks (drake#23930, #24162):
without ``DiagramHandles.release()``, which ``simulate()`` calls once the logs
are copied out, every build leaked the whole diagram (~4.2 MB). This builds and simulates the same short scenario N times in one process and
prints the resident set size (RSS) after each block of runs, and the growth
from the first block to the last. Run on demand:

    .venv/bin/python benchmarks/memory_loop.py [--runs 100] [--seconds 0.5]
"""

import argparse
import gc
import time


def rss_mb() -> float:
    """Current resident set size, MB (Linux /proc)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seconds", type=float, default=0.5, help="simulated seconds per run")
    parser.add_argument("--scenario", default="heavy-payload")
    args = parser.parse_args()

    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.studies.run import run_study

    start = time.perf_counter()
    samples = []
    for k in range(1, args.runs + 1):
        scenario = load_scenario(args.scenario)
        scenario.duration_s = args.seconds
        run = run_study(scenario)
        del run
        gc.collect()
        if k == 1 or k % 10 == 0 or k == args.runs:
            samples.append((k, rss_mb()))
            print(f"run {k:4d}: RSS {samples[-1][1]:8.1f} MB  ({time.perf_counter() - start:6.1f} s)", flush=True)
    growth = samples[-1][1] - samples[0][1]
    print(f"\n{args.runs} builds+runs of {args.scenario} ({args.seconds} s each): RSS grew {growth:+.1f} MB "
          f"from run 1 to run {args.runs} (goal: <= 100 MB)")


if __name__ == "__main__":
    main()
