"""Prove that a refactor changes no logged value: run every bundled scenario
from a given source tree, then compare two sets of outputs bit for bit.

Usage (from anywhere; stdlib + numpy only, shipcrane_drake is never imported
by this script itself):

    # a frozen copy of the code before the refactor, in a temp folder
    base=$(mktemp -d); git worktree add --detach "$base/tree" HEAD
    .venv/bin/python benchmarks/compare_runs.py run --tree "$base/tree" --out "$base/runs" --jobs 2
    # after the refactor: this checkout
    .venv/bin/python benchmarks/compare_runs.py run --tree . --out "$base/new_runs" --jobs 2
    .venv/bin/python benchmarks/compare_runs.py compare "$base/runs" "$base/new_runs"

``run --tree DIR --out OUT [--jobs 2] [--only SCENARIO ...] [--duration S]``
    Reads the scenarios and their variants from ``python -m shipcrane_drake
    list`` and runs ``python -m shipcrane_drake run NAME --variant V --out
    OUT/NAME/V --no-plots --overwrite`` for each, at most ``--jobs`` at a time,
    with the interpreter running this script (sys.executable). Every child runs
    with ``PYTHONPATH=DIR`` and its working directory set to DIR, so that the
    code of DIR is imported and not the venv's editable install (the
    venv's setuptools editable finder sits after the PYTHONPATH entries on
    sys.path/meta_path, but ``python -m``/``-c`` also put the working
    directory first on sys.path, which would win if it were the checkout).
    Before running, the script checks that ``python -c 'import
    shipcrane_drake; print(shipcrane_drake.__file__)'`` in that environment
    prints a path inside DIR (DIR/shipcrane_drake/__init__.py) and stops if not.
    The children also get OMP_NUM_THREADS / OPENBLAS_NUM_THREADS /
    MKL_NUM_THREADS = 1 and PYTHONHASHSEED = 0 unless already set (the same
    settings on both sides of a comparison; 2-core machine).
    Exit codes of ``shipcrane run``: 0 targets met, 1 targets missed, 3 stopped
    by a runaway check -- all three are normal results; anything else is a
    failure and is reported (this script then exits 1). Each child's
    stdout+stderr goes to OUT/_logs/NAME.V.log; OUT/_runs.json records the
    tree, its git commit, the exit codes and wall times.

``compare A B``
    For every run folder (one holding timeseries.npz or metrics.json) in
    either A or B: the same npz keys, and for each array the same shape, the
    same dtype and bit-identical values (``np.array_equal(a, b,
    equal_nan=True)`` on the raw arrays, and their raw bytes via
    ``.view(np.uint8)``, so -0.0 vs 0.0 or different NaN payloads count as
    differences); and metrics.json equal field by field (exact: the JSON text
    of each leaf) after dropping EXCLUDED_METRICS_KEYS, which legitimately
    differ from run to run. Prints, per run, the number of arrays, values
    compared and differing values, then the totals. Exit 1 if anything
    differs or a run/file/key is missing on one side, else 0.

``compare A B --ignore-new-keys KEY[,KEY ...]``
    The same, except that a metrics.json field present in B only (a key the
    newer code adds) is not a difference when its path names one of the KEYs
    (any component, list indices aside: ``gains`` matches ``gains.kp[0]``,
    ``target`` matches ``segments[3].target``). Such fields are counted and
    listed ("new, ignored"); a field in A only, or in both with other
    values, still differs.
"""

import argparse
import concurrent.futures
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

TIMESERIES_FILE = "timeseries.npz"
METRICS_FILE = "metrics.json"
LOG_DIR = "_logs"
SUMMARY_FILE = "_runs.json"

# metrics.json keys (at any depth) that differ between two runs of the same
# code: wall-clock measurements. studies.run_study writes no timestamp, host
# or path into metrics.json (checked on today's outputs of all 15 runs).
EXCLUDED_METRICS_KEYS = ("wall_time_s", "realtime_factor")

NORMAL_EXIT = {0: "targets met", 1: "targets missed", 3: "stopped by runaway check"}
THREAD_DEFAULTS = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                   "PYTHONHASHSEED": "0"}
VARIANTS_RE = re.compile(r"\[variants:\s*(.*?)\]\s*$")


# ---------------------------------------------------------------- run


def tree_env(tree: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    for key, value in THREAD_DEFAULTS.items():
        env.setdefault(key, value)
    return env


def check_import(tree: Path, env: dict) -> Path:
    out = subprocess.run(
        [sys.executable, "-c", "import shipcrane_drake; print(shipcrane_drake.__file__)"],
        env=env, cwd=tree, capture_output=True, text=True, check=True,
    )
    path = Path(out.stdout.strip().splitlines()[-1]).resolve()
    if tree.resolve() not in path.parents:
        sys.exit(f"compare_runs: with PYTHONPATH={tree} shipcrane_drake is imported from {path}, not from the tree")
    return path


def list_runs(tree: Path, env: dict) -> list:
    out = subprocess.run([sys.executable, "-m", "shipcrane_drake", "list"],
                         env=env, cwd=tree, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"compare_runs: 'shipcrane list' failed ({out.returncode}):\n{out.stderr}")
    runs = []
    for line in out.stdout.splitlines():
        if line.startswith("arms"):  # the arms follow the scenarios (shipcrane list)
            break
        if not line.strip():
            continue
        match = VARIANTS_RE.search(line)
        if match is None:
            sys.exit(f"compare_runs: cannot read the variants of the list line {line!r}")
        name = line.split()[0]
        # an entry is "variant" or "variant 99 s" (a variant with its own simulated time)
        runs += [(name, v.split()[0]) for v in match.group(1).split(",") if v.strip()]
    return runs


def git_commit(tree: Path) -> str:
    try:
        out = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(["git", "-C", str(tree), "status", "--porcelain"], capture_output=True, text=True)
        return out.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")
    except OSError:
        return "unknown"


def run_one(tree: Path, out: Path, env: dict, name: str, variant: str, duration_s=None) -> dict:
    target = out / name / variant
    log = out / LOG_DIR / f"{name}.{variant}.log"
    command = [sys.executable, "-m", "shipcrane_drake", "run", name, "--variant", variant,
               "--out", str(target), "--no-plots", "--overwrite"]
    if duration_s is not None:
        command += ["--duration", str(duration_s)]
    t0 = time.monotonic()
    with open(log, "w") as stream:
        code = subprocess.run(command, env=env, cwd=tree, stdout=stream, stderr=subprocess.STDOUT,
                              stdin=subprocess.DEVNULL).returncode
    return {"scenario": name, "variant": variant, "exit_code": code, "wall_s": round(time.monotonic() - t0, 1),
            "result": NORMAL_EXIT.get(code, "FAILURE"), "log": str(log)}


def command_run(args) -> int:
    tree = Path(args.tree).resolve()
    out = Path(args.out).resolve()
    if not (tree / "shipcrane_drake" / "__init__.py").is_file():
        sys.exit(f"compare_runs: {tree} holds no shipcrane_drake package")
    env = tree_env(tree)
    imported = check_import(tree, env)
    print(f"tree {tree} (commit {git_commit(tree)}): shipcrane_drake from {imported}")
    runs = list_runs(tree, env)
    if args.only:
        known = {name for name, _ in runs}
        unknown = sorted(set(args.only) - known)
        if unknown:
            sys.exit(f"compare_runs: unknown scenario(s) {unknown}; known: {sorted(known)}")
        runs = [(n, v) for n, v in runs if n in args.only]
    (out / LOG_DIR).mkdir(parents=True, exist_ok=True)
    print(f"{len(runs)} runs, {args.jobs} at a time, into {out}", flush=True)
    t0 = time.monotonic()
    results = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_one, tree, out, env, n, v, args.duration) for n, v in runs]
        for future in concurrent.futures.as_completed(futures):
            r = future.result()
            results.append(r)
            print(f"[{len(results):2d}/{len(runs)}] {r['scenario']}/{r['variant']}: exit {r['exit_code']} "
                  f"({r['result']}), {r['wall_s']:.1f} s wall", flush=True)
    order = {run: i for i, run in enumerate(runs)}
    results.sort(key=lambda r: order[(r["scenario"], r["variant"])])
    failures = [r for r in results if r["exit_code"] not in NORMAL_EXIT]
    summary = {"tree": str(tree), "commit": git_commit(tree), "python": sys.executable,
               "environment": {k: env[k] for k in ["PYTHONPATH", *THREAD_DEFAULTS]},
               "total_wall_s": round(time.monotonic() - t0, 1), "runs": results}
    (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n")
    print(f"done in {summary['total_wall_s']:.0f} s; {len(failures)} failure(s)")
    for r in failures:
        print(f"FAILED: {r['scenario']}/{r['variant']} exit {r['exit_code']}; see {r['log']}")
    return 1 if failures else 0


# ---------------------------------------------------------------- compare


def run_folders(root: Path) -> set:
    return {p.parent.relative_to(root).as_posix() for p in root.rglob("*")
            if p.name in (TIMESERIES_FILE, METRICS_FILE) and p.is_file()}


def _bytes(a: np.ndarray) -> np.ndarray:
    """(size, itemsize) raw bytes of each element."""
    flat = np.ascontiguousarray(a).reshape(-1)
    return flat.view(np.uint8).reshape(flat.size, a.dtype.itemsize)


def compare_arrays(a: np.ndarray, b: np.ndarray):
    """(values compared, differing values, problem text or None)."""
    if a.shape != b.shape or a.dtype != b.dtype:
        return max(a.size, b.size), max(a.size, b.size), f"shape/dtype {a.shape} {a.dtype} vs {b.shape} {b.dtype}"
    numeric = a.dtype.kind in "biufc"
    equal = np.array_equal(a, b, equal_nan=a.dtype.kind in "fc") if numeric else np.array_equal(a, b)
    if a.size == 0 or a.dtype.itemsize == 0:
        return a.size, 0 if equal else a.size, None if equal else "values differ"
    differing = int(np.any(_bytes(a) != _bytes(b), axis=1).sum())
    if not equal and differing == 0:  # cannot happen for same bytes; kept as a guard
        differing = a.size
    problem = None
    if differing:
        problem = f"{differing} value(s) differ"
        if numeric and a.dtype.kind != "b":
            with np.errstate(all="ignore"):
                delta = np.abs(a.astype(np.complex128 if a.dtype.kind == "c" else np.float64)
                               - b.astype(np.complex128 if a.dtype.kind == "c" else np.float64))
            if np.isfinite(delta).any():
                problem += f", max |a-b| = {np.nanmax(delta[np.isfinite(delta)]):.3g}"
    return a.size, differing, problem


def compare_npz(a_path: Path, b_path: Path):
    """(arrays, values compared, differing values, problems)."""
    problems = []
    with np.load(a_path, allow_pickle=False) as a, np.load(b_path, allow_pickle=False) as b:
        keys_a, keys_b = set(a.files), set(b.files)
        for key in sorted(keys_a ^ keys_b):
            problems.append(f"array {key} only in {'A' if key in keys_a else 'B'}")
        values = differing = 0
        for key in sorted(keys_a & keys_b):
            n, d, problem = compare_arrays(a[key], b[key])
            values += n
            differing += d
            if problem:
                problems.append(f"array {key}: {problem}")
        missing = sum((a if k in keys_a else b)[k].size for k in keys_a ^ keys_b)
    return len(keys_a | keys_b), values + missing, differing + missing, problems


def _leaves(value, path=""):
    """{path: JSON text} of every leaf, without EXCLUDED_METRICS_KEYS."""
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            if key not in EXCLUDED_METRICS_KEYS:
                out.update(_leaves(item, f"{path}.{key}" if path else key))
        return out or {path: "{}"}
    if isinstance(value, list):
        out = {}
        for i, item in enumerate(value):
            out.update(_leaves(item, f"{path}[{i}]"))
        return out or {path: "[]"}
    return {path: json.dumps(value)}


def _names(path: str) -> set:
    """The field names of a leaf path ('segments[3].target' -> {'segments', 'target'})."""
    return {part for part in re.sub(r"\[\d+\]", "", path).split(".") if part}


def _pattern(path: str) -> str:
    """A leaf path with its list indices collapsed ('segments[3].target' -> 'segments[].target')."""
    return re.sub(r"\[\d+\]", "[]", path)


def compare_metrics(a_path: Path, b_path: Path, ignore_new=frozenset()):
    """(fields compared, differing fields, problems, new fields ignored as {pattern: count})."""
    a = _leaves(json.loads(a_path.read_text()))
    b = _leaves(json.loads(b_path.read_text()))
    problems = []
    differing = 0
    added = {}
    for key in sorted(set(a) | set(b), key=str):
        if key not in a and _names(key) & ignore_new:
            added[_pattern(key)] = added.get(_pattern(key), 0) + 1
            continue
        if a.get(key) != b.get(key):
            differing += 1
            problems.append(f"metrics {key}: {a.get(key, '(missing)')} vs {b.get(key, '(missing)')}")
    return len(set(a) | set(b)) - sum(added.values()), differing, problems, added


def command_compare(args) -> int:
    roots = Path(args.a).resolve(), Path(args.b).resolve()
    for root in roots:
        if not root.is_dir():
            sys.exit(f"compare_runs: {root} is not a folder")
    folders_a, folders_b = run_folders(roots[0]), run_folders(roots[1])
    totals = {"runs": 0, "arrays": 0, "values": 0, "differences": 0, "metrics": 0, "metric_differences": 0}
    ignore_new = frozenset(k.strip() for item in (args.ignore_new_keys or []) for k in item.split(",") if k.strip())
    new_fields = {}  # pattern -> count, over every run
    bad_runs = []
    for run in sorted(folders_a | folders_b):
        if run not in folders_a or run not in folders_b:
            print(f"{run}: MISSING in {'B' if run in folders_a else 'A'}")
            bad_runs.append(run)
            continue
        problems = []
        arrays = values = differing = fields = field_diffs = 0
        added = {}
        for name in (TIMESERIES_FILE, METRICS_FILE):
            pa, pb = roots[0] / run / name, roots[1] / run / name
            if pa.is_file() != pb.is_file():
                problems.append(f"{name} only in {'A' if pa.is_file() else 'B'}")
                continue
            if not pa.is_file():
                continue
            if name == TIMESERIES_FILE:
                arrays, values, differing, found = compare_npz(pa, pb)
            else:
                fields, field_diffs, found, added = compare_metrics(pa, pb, ignore_new)
                for pattern, count in added.items():
                    new_fields[pattern] = new_fields.get(pattern, 0) + count
            problems += found
        totals["runs"] += 1
        totals["arrays"] += arrays
        totals["values"] += values
        totals["differences"] += differing
        totals["metrics"] += fields
        totals["metric_differences"] += field_diffs
        status = "identical" if not problems else "DIFFERENT"
        print(f"{run}: {arrays} arrays, {values} values compared, {differing} differing; "
              f"metrics: {fields} fields, {field_diffs} differing"
              + (f", {sum(added.values())} new (ignored)" if added else "") + f" -> {status}")
        for problem in problems[:20]:
            print(f"    {problem}")
        if len(problems) > 20:
            print(f"    ... and {len(problems) - 20} more")
        if problems:
            bad_runs.append(run)
    print(f"total: {totals['runs']} runs compared, {totals['values']} values compared "
          f"({totals['arrays']} arrays), {totals['differences']} differences; "
          f"{totals['metrics']} metrics fields, {totals['metric_differences']} differences "
          f"(excluded keys: {', '.join(EXCLUDED_METRICS_KEYS)})")
    if ignore_new:
        print(f"new metrics fields in B only, ignored (--ignore-new-keys {','.join(sorted(ignore_new))}): "
              f"{sum(new_fields.values())} fields in {len(new_fields)} patterns"
              + "".join(f"\n    {pattern}: {count}" for pattern, count in sorted(new_fields.items())))
    if bad_runs:
        print(f"NOT IDENTICAL: {len(bad_runs)} run(s) differ or are missing: {', '.join(bad_runs)}")
        return 1
    print("IDENTICAL")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run every bundled scenario/variant from a source tree")
    run.add_argument("--tree", required=True, help="source tree whose shipcrane_drake is imported")
    run.add_argument("--out", required=True, help="output folder: OUT/SCENARIO/VARIANT")
    run.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2; the machine has 2 cores)")
    run.add_argument("--only", nargs="+", metavar="SCENARIO", help="only these scenarios (all their variants)")
    run.add_argument("--duration", type=float, metavar="S",
                     help="only the first S simulated seconds of each run (shipcrane run --duration)")
    compare = sub.add_parser("compare", help="compare two output folders bit for bit")
    compare.add_argument("a")
    compare.add_argument("b")
    compare.add_argument("--ignore-new-keys", action="append", metavar="KEY[,KEY]",
                         help="metrics.json fields only in B whose path names KEY are listed, not differences")
    args = parser.parse_args(argv)
    if args.command == "run":
        if args.jobs < 1:
            parser.error("--jobs must be >= 1")
        return command_run(args)
    return command_compare(args)


if __name__ == "__main__":
    sys.exit(main())
