"""The files a command writes (issue 18, item 3): their permissions."""

import os
import stat
from contextlib import contextmanager
from pathlib import Path

import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.report.run_files import atomic_write


@contextmanager
def umask(mask):
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def files_under(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


# --------------------------------------------------------------------------
# Item 3: permissions follow the umask, as open(path, "w")
# --------------------------------------------------------------------------
@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077, 0o002])
def test_atomic_write_gives_the_mode_of_a_plain_open(tmp_path, mask):
    with umask(mask):
        atomic_write(tmp_path / "atomic.json", lambda stream: stream.write(b"{}"))
        with open(tmp_path / "plain.json", "w") as stream:
            stream.write("{}")
    assert mode(tmp_path / "atomic.json") == mode(tmp_path / "plain.json") == 0o666 & ~mask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["atomic.json", "plain.json"]  # no temporary left


def test_every_file_of_a_run_is_readable_by_others_with_umask_022(tmp_path, capsys):
    out = tmp_path / "run"
    with umask(0o022):
        assert main(["run", "resolution", "--set", "duration_s=0.5", "--out", str(out)]) in (0, 1)
    written = files_under(out)
    assert {"metrics.json", "timeseries.npz", "path_3d.png"} <= {p.name for p in written}
    for path in written:
        assert mode(path) & 0o044 == 0o044, f"{path.name}: {oct(mode(path))}"
