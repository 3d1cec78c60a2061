"""Re-executes the notebooks in full mode and stores their outputs in place.

The stored outputs are what a reader sees on a code host without running
anything, so they must come from the full runs (tests/test_notebooks.py
checks that no "Short mode" output is stored) and from today's code (a
notebook whose outputs were stored before a change of the report's text
shows the old text). Run after changing what a notebook shows:

    .venv/bin/python notebooks/refresh_outputs.py                 # every notebook
    .venv/bin/python notebooks/refresh_outputs.py 08 09           # the ones whose names start so

Each notebook's "What it costs" line gives its time; all of them take about
20 minutes on a slow 2-core machine. A notebook that raises is left as it
was, and the script exits 1 after the others have run.
"""

import argparse
import os
import sys
import time
from pathlib import Path

import nbclient
import nbformat

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("prefixes", nargs="*", help="only the notebooks whose file names start with these")
    args = parser.parse_args(argv)
    paths = sorted(p for p in HERE.glob("*.ipynb") if not args.prefixes or p.name.startswith(tuple(args.prefixes)))
    if not paths:
        print(f"no notebook in {HERE} starts with {args.prefixes}", file=sys.stderr)
        return 2
    env_short = os.environ.pop("SHIPCRANE_NOTEBOOK_SHORT", None)
    if env_short not in (None, "", "0"):
        print("refresh_outputs: SHIPCRANE_NOTEBOOK_SHORT ignored: stored outputs come from the full runs")
    os.environ.setdefault("MPLBACKEND", "Agg")
    failed = []
    for index, path in enumerate(paths, 1):
        start = time.monotonic()
        print(f"[{index}/{len(paths)}] {path.name} ...", flush=True)
        notebook = nbformat.read(path, as_version=4)
        client = nbclient.NotebookClient(notebook, timeout=3600, kernel_name="python3", record_timing=False,
                                         resources={"metadata": {"path": str(HERE)}})
        try:
            client.execute()
        except nbclient.exceptions.CellExecutionError as error:
            failed.append(path.name)
            print(f"  FAILED, left as it was: {str(error).splitlines()[-1] if str(error) else error}", flush=True)
            continue
        nbformat.write(notebook, path)
        print(f"  stored ({time.monotonic() - start:.0f} s, {path.stat().st_size / 1e6:.2f} MB)", flush=True)
    if failed:
        print(f"refresh_outputs: {len(failed)} notebook(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
