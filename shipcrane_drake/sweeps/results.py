"""A sweep folder's results: one record per finished point, kept so that nothing is lost.

* ``points/NNNNN.json``: a point's record, written atomically the moment
  its outcome arrives (before the next one is handled);
* ``results.csv`` and ``results.parquet``: one row per finished point
  (:func:`record_row`), rewritten atomically after each point, so an
  interrupted sweep's table holds every finished point;
* ``sweep.json``: the manifest (``sweeps.plan.SweepPlan.manifest``).

``--resume`` reads the records back (:func:`finished_points`) and runs
only the points that have none. A committed result keeps only the manifest
and the table; :func:`records_from_table` rebuilds the records from it
(every table column; not the runs' whole metrics), so such a folder
resumes too.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

from shipcrane_drake.files import atomic_write, write_json

MANIFEST_FILE = "sweep.json"
POINTS_DIR = "points"
SESSIONS_FILE = "sessions.json"  # one entry per `shipcrane sweep` session that ran points (--resume adds one)
RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"
STATUSES = ("ok", "targets_missed", "stopped", "failed")


def point_file(directory: Path, point: int) -> Path:
    return Path(directory) / POINTS_DIR / f"{point:05d}.json"


def write_point(directory: Path, record: dict) -> Path:
    path = point_file(directory, record["point"])
    write_json(path, record)
    return path


def finished_points(directory: Path) -> dict:
    """point id -> record of every point with a readable record (a torn or foreign file is skipped)."""
    out = {}
    for path in sorted((Path(directory) / POINTS_DIR).glob("*.json")):
        try:
            record = json.loads(path.read_text())
            out[int(record["point"])] = record
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return out


TABLE_FIELDS = ("status", "error", "wall_time_s", "worker", "attempts", "peak_rss_mb")


def records_from_table(directory: Path, manifest: dict) -> dict:
    """point id -> a record rebuilt from ``results.csv`` (for a folder that kept no ``points/``).

    Its parameter values are the manifest's (exact), its metrics the table's
    columns (written with 17 digits, so :func:`record_row` gives the same
    row back); ``metrics_json``, the run's whole metrics, is gone.
    """
    # deferred: pandas loads only where a table is read
    import pandas as pd

    path = Path(directory) / RESULTS_CSV
    if not path.is_file():
        return {}
    planned = {int(p["point"]): p for p in manifest.get("points") or []}
    out = {}
    for row in pd.read_csv(path, keep_default_na=False, na_values=[""]).to_dict("records"):
        point = int(row["point"])
        if point not in planned:
            continue
        plan = planned[point]
        record = {"point": point, "sample": plan["sample"], "run": plan["run"], "scenario": row["scenario"],
                  "variant": row["variant"], "values": dict(plan["values"]), "overrides": plan.get("overrides", []),
                  "collected": {k: (None if pd.isna(row.get(f"m:{k}")) else row[f"m:{k}"])
                                for k in manifest["metrics"]},
                  "metrics_json": None, "from_table": True}
        for key in TABLE_FIELDS:
            value = row.get(key)
            record[key] = "" if key in ("error", "worker") and pd.isna(value) else value
        record["attempts"] = int(record["attempts"])
        out[point] = record
    return out


def _number(value) -> float:
    if isinstance(value, bool):
        return 1.0 if value else 0.0
    if isinstance(value, (int, float)):
        return float(value)
    return math.nan


def record_row(record: dict, manifest: dict) -> dict:
    """The results-table row of a point record: parameters ``p:NAME``, metrics ``m:KEY``, then its status."""
    row = {"point": record["point"], "sample": record["sample"], "run": record["run"],
           "scenario": record["scenario"], "variant": record["variant"]}
    for parameter in manifest["parameters"]:
        row[f"p:{parameter['name']}"] = record["values"].get(parameter["name"])
    collected = record.get("collected") or {}
    for key in manifest["metrics"]:
        row[f"m:{key}"] = _number(collected.get(key))
    row.update(status=record["status"], error=record.get("error") or "", wall_time_s=record.get("wall_time_s", 0.0),
               worker=record.get("worker", ""), attempts=record.get("attempts", 1),
               peak_rss_mb=record.get("peak_rss_mb", math.nan),
               departs_from_thesis=bool(manifest.get("departs_from_thesis", False)))
    return row


def write_tables(directory: Path, records: dict, manifest: dict) -> None:
    """results.csv and results.parquet of every record, in point order (each written atomically)."""
    # deferred: pandas loads only where a table is written
    import pandas as pd

    rows = [record_row(records[p], manifest) for p in sorted(records)]
    columns = (["point", "sample", "run", "scenario", "variant"]
               + [f"p:{p['name']}" for p in manifest["parameters"]] + [f"m:{k}" for k in manifest["metrics"]]
               + ["status", "error", "wall_time_s", "worker", "attempts", "peak_rss_mb", "departs_from_thesis"])
    frame = pd.DataFrame(rows, columns=columns)
    directory = Path(directory)
    text = frame.to_csv(index=False, float_format="%.17g")
    atomic_write(directory / RESULTS_CSV, lambda stream: stream.write(text.encode()))
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    atomic_write(directory / RESULTS_PARQUET, lambda stream: stream.write(buffer.getvalue()))


def read_results(directory: Path):
    """The results table (parquet, else csv) as a pandas DataFrame."""
    # deferred: pandas loads only where a table is read
    import pandas as pd

    directory = Path(directory)
    if (directory / RESULTS_PARQUET).is_file():
        return pd.read_parquet(directory / RESULTS_PARQUET)
    return pd.read_csv(directory / RESULTS_CSV)


def read_sessions(directory: Path) -> list:
    """The sessions of ``directory``'s ``sessions.json`` (oldest first); [] if there is none or it is unreadable."""
    path = Path(directory) / SESSIONS_FILE
    try:
        sessions = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    return [s for s in sessions if isinstance(s, dict)] if isinstance(sessions, list) else []


def append_session(directory: Path, session: dict) -> None:
    """Adds one session (elapsed time, workers, points run) to ``sessions.json``, written atomically."""
    write_json(Path(directory) / SESSIONS_FILE, read_sessions(directory) + [session])
