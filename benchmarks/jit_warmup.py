"""What a fresh install's first run pays for the compiled kernels (issue 17), and what a cached one pays.

The blocks' per-step maths are numba kernels (``@njit(cache=True)``). The
first run on a machine compiles them; later runs load them from numba's
cache. This script runs, each in a fresh process (so nothing is compiled or
imported already):

* ``cold``: the user command ``shipcrane run SCENARIO --set duration_s=0.01
  --no-plots`` with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new
  empty folder);
* ``warm``: the same again with that cache now filled.

``cold - warm`` is the JIT warm-up a new user pays once. The ``cold`` run
also records numba's compile events: the kernels that took longest to
compile (a kernel's time includes the numba functions it calls for the first
time, so the rows overlap). Heavy payload by default: its A-B segment is a
Cartesian move, so the IK's kernel compiles too.

Where the cache goes on an installed package: numba writes next to the
module (``__pycache__``) when that folder is writable, else to a user-wide
folder (``~/.cache/numba``). Checked 2026-12-18 with the wheel installed in
a venv whose package folder was a read-only bind mount: the first run wrote
9 index files to ``~/.cache/numba``, and the next run used them.

Usage: .venv/bin/python benchmarks/jit_warmup.py [--scenario heavy-payload] [--repeats 2]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from numba.core import event
with event.install_recorder("numba:compile") as recorder:
    from shipcrane_drake.cli.main import main
    t1 = time.perf_counter()
    code = main(["run", sys.argv[1], "--set", "duration_s=0.01", "--no-plots", "--out", sys.argv[2]])
    t2 = time.perf_counter()
starts, compiles = {}, []
for stamp, ev in recorder.buffer:
    dispatcher = (ev.data or {}).get("dispatcher")
    key = dispatcher.py_func.__qualname__ if dispatcher is not None else "?"
    if ev.is_start:
        starts[key] = stamp
    elif key in starts:
        compiles.append([stamp - starts.pop(key), key])
print(json.dumps({"import_s": t1 - t0, "run_s": t2 - t1, "exit_code": code, "compiles": compiles}))
"""


def one_run(scenario: str, cache_dir: Path, work: Path, label: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), MPLBACKEND="Agg")
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-c", CHILD, scenario, str(work / label)], env=env,
                            capture_output=True, text=True)
    wall = time.perf_counter() - start
    lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    if not lines:
        raise SystemExit(f"jit_warmup: the {label} run printed no result (exit {result.returncode}):\n"
                         + result.stderr[-2000:])
    out = json.loads(lines[-1])
    out["process_s"] = wall
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="heavy-payload")
    parser.add_argument("--repeats", type=int, default=2, help="cold/warm pairs, each with a new empty cache [2]")
    args = parser.parse_args(argv)
    print(f"JIT warm-up of `shipcrane run {args.scenario}` (10 steps), each run a fresh process")
    pairs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            cache, work = Path(tmp) / f"cache{k}", Path(tmp) / f"work{k}"
            cache.mkdir()
            work.mkdir()
            cold = one_run(args.scenario, cache, work, "cold")
            warm = one_run(args.scenario, cache, work, "warm")
            pairs.append((cold, warm))
            print(f"  pair {k + 1}: cold {cold['process_s']:.2f} s (import {cold['import_s']:.2f}, build + run "
                  f"{cold['run_s']:.2f}), warm {warm['process_s']:.2f} s (import {warm['import_s']:.2f}, build + "
                  f"run {warm['run_s']:.2f}); JIT = cold - warm = {cold['process_s'] - warm['process_s']:.2f} s; "
                  f"kernels cached: {len(list(cache.rglob('*.nbi')))}")
    jit = min(c["process_s"] - w["process_s"] for c, w in pairs)
    print(f"JIT warm-up (best of {len(pairs)}): {jit:.2f} s once per machine; goal < 3 s")
    cold = min((c for c, _ in pairs), key=lambda c: c["process_s"])
    print("longest compiles in the cold run (each includes the numba functions it compiled first):")
    for seconds, name in sorted(cold["compiles"], reverse=True)[:12]:
        print(f"  {seconds:6.2f} s  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
