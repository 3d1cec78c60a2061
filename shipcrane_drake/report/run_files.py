"""Writing and reading a run's results: metrics.json and timeseries.npz.

Files are written atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees half a file, with the mode a plain
``open(path, "w")`` gives (0o666 less the umask); :func:`write_json` and
:func:`write_text` do the same for the report's and the fault study's own
files. :func:`check_out_dir` refuses an output folder that would mix old and
new results, or that is a file or lies inside one (:func:`check_folder_path`);
``--overwrite`` clears an earlier run's outputs (:mod:`~shipcrane_drake.report.outputs`).

``timeseries.npz`` holds, for every logged signal NAME, the arrays
``NAME`` (samples x width) and ``NAME__t`` (sample times, s), plus the
derived errors (``error__t``, ``error__translational_m``,
``error__orientation_deg`` and, for resolution studies,
``error__axis_error_m``), and ``__units__``/``__descriptions__`` (JSON text).
"""

import dataclasses
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from shipcrane_drake.config.faults import FAULT_SIGNALS
from shipcrane_drake.diagram.builder import LOGGED_SIGNALS
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.report.outputs import METRICS_FILE, TIMESERIES_FILE



def check_folder_path(path, flag: str = "--out") -> Path:
    """``flag PATH`` names a folder to write into (created if missing): PATH,
    if it exists, and its nearest existing parent must be folders.

    UserInputError (the CLI's exit 2) otherwise, instead of the
    NotADirectoryError or FileExistsError that creating it would raise.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserInputError(f"{flag} {path}: is a file, not a folder; give a folder (created if missing)")
    return _under_a_folder(path, flag, "created")


def check_file_path(path, flag: str) -> Path:
    """``flag FILE`` names a file to write: not a folder, and its nearest existing
    parent a folder (UserInputError otherwise, the CLI's exit 2)."""
    path = Path(path)
    if path.is_dir():
        raise UserInputError(f"{flag} {path}: is a folder; give a file name")
    return _under_a_folder(path, flag, "written")


def _under_a_folder(path: Path, flag: str, verb: str) -> Path:
    """``path`` itself if its nearest existing parent is a folder, else UserInputError."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise UserInputError(f"{flag} {path}: cannot be {verb}: {parent} is a file, not a folder")
            break
    return path


def check_out_dir(out_dir: Path, overwrite: bool, flag: str = "--out") -> None:
    """``--out``: a folder (or one that can be created), empty unless ``overwrite`` (UserInputError otherwise)."""
    out_dir = check_folder_path(out_dir, flag)
    if out_dir.exists() and any(out_dir.iterdir()) and not overwrite:
        raise UserInputError(f"{flag} {out_dir}: the folder exists and is not empty; pass --overwrite or choose another")


def _umask() -> int:
    """The process's umask (read without changing it where Linux shows it)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore
    os.umask(mask)
    return mask


def atomic_write(path: Path, write) -> None:
    """Calls ``write(binary stream)`` on a temporary file beside ``path``, then moves it to ``path``.

    The file gets the mode ``open(path, "w")`` would give it, 0o666 less the
    umask (``mkstemp`` makes its temporary file 0o600, readable by its owner only).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(handle, 0o666 & ~_umask())
        with os.fdopen(handle, "wb") as stream:
            write(stream)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_json(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=2, default=_json_default, allow_nan=True)
    write_text(path, text)


def write_text(path: Path, text: str) -> None:
    atomic_write(Path(path), lambda stream: stream.write(text.encode()))


def write_run(run, out_dir: Path) -> list[Path]:
    """Writes metrics.json and timeseries.npz of a StudyRun into ``out_dir``."""
    out_dir = Path(out_dir)
    arrays = {}
    for name, (t, values) in run.result.signals.items():
        arrays[name] = values
        arrays[f"{name}__t"] = t
    for key, values in run.errors.items():
        arrays["error__t" if key == "t" else f"error__{key}"] = values
    if run.extraction is not None:
        for key in ("kept", "filtered_estimate", "predicted_friction", "error_percent"):
            if hasattr(run.extraction, key):
                arrays[f"extraction__{key}"] = np.asarray(getattr(run.extraction, key))
    units = {name: spec[2] for name, spec in LOGGED_SIGNALS.items()}
    descriptions = {name: spec[3] for name, spec in LOGGED_SIGNALS.items()}
    units.update(error__translational_m="m", error__orientation_deg="deg", error__axis_error_m="m")
    units.update({name: spec[0] for name, spec in FAULT_SIGNALS.items()})
    descriptions.update({name: spec[1] for name, spec in FAULT_SIGNALS.items()})
    arrays["__units__"] = np.array(json.dumps(units))
    arrays["__descriptions__"] = np.array(json.dumps(descriptions))
    timeseries = out_dir / TIMESERIES_FILE
    atomic_write(timeseries, lambda stream: np.savez_compressed(stream, **arrays))
    metrics = out_dir / METRICS_FILE
    write_json(metrics, run.metrics)
    return [metrics, timeseries]


@dataclasses.dataclass
class RunRecord:
    """A run read back from its folder."""

    directory: Path
    metrics: dict
    series: dict
    units: dict

    def signal(self, name: str):
        return self.series[f"{name}__t"], self.series[name]


def load_run(directory: Path) -> RunRecord:
    directory = Path(directory)
    metrics = json.loads((directory / METRICS_FILE).read_text())
    with np.load(directory / TIMESERIES_FILE) as data:
        series = {key: data[key] for key in data.files if not key.startswith("__")}
        units = json.loads(str(data["__units__"]))
    return RunRecord(directory, metrics, series, units)
