"""Writing files safely: atomically, with the user's umask, into folders checked first.

Files are written atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees half a file, with the mode a plain
``open(path, "w")`` gives (0o666 less the umask). :func:`check_out_dir`
refuses an output folder that would mix old and new results, or that is a
file or lies inside one (:func:`check_folder_path`). Every layer may use
these (the foundation, with ``errors`` and ``schema``).
"""

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from shipcrane_drake.errors import UserInputError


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


def json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_json(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=2, default=json_default, allow_nan=True)
    write_text(path, text)


def write_text(path: Path, text: str) -> None:
    atomic_write(Path(path), lambda stream: stream.write(text.encode()))
