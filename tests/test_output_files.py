"""The files a command writes (issue 18, items 3-4): their permissions, an
``--out`` that is a file."""

import os
import stat
from contextlib import contextmanager
from pathlib import Path

import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.report.run_files import atomic_write, check_folder_path
from shipcrane_drake.errors import UserInputError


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


# --------------------------------------------------------------------------
# Item 4: --out naming a file (or a path inside one) is an input mistake
# --------------------------------------------------------------------------
@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "results.txt"
    path.write_text("a user's file\n")
    return path


def _exit_2_plainly(capsys, argv, flag="--out"):
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert err.startswith(f"shipcrane: error: {flag} "), err
    assert "internal error" not in err and "NotADirectoryError" not in err and "Traceback" not in err
    return err


@pytest.mark.parametrize("command", [
    ["run", "resolution", "--no-plots"],
    ["report", "--quick", "--study", "resolution"],
    ["faults", "--quick", "--fault", "none", "--study", "resolution"],
    ["gains", "analyse", "--payload", "heavy"],
])
def test_out_naming_a_file_exits_2_with_a_plain_message(a_file, capsys, command):
    err = _exit_2_plainly(capsys, command + ["--out", str(a_file)])
    assert "is a file, not a folder" in err
    err = _exit_2_plainly(capsys, command + ["--out", str(a_file / "sub")])
    assert f"cannot be created: {a_file} is a file, not a folder" in err
    assert a_file.read_text() == "a user's file\n"


def test_replay_or_gain_file_inside_a_file_exits_2(a_file, tmp_path, capsys):
    err = _exit_2_plainly(capsys, ["run", "resolution", "--no-plots", "--out", str(tmp_path / "run"),
                                   "--replay", str(a_file / "replay.html")], flag="--replay")
    assert f"cannot be written: {a_file} is a file, not a folder" in err
    err = _exit_2_plainly(capsys, ["gains", "design", "--payload", "heavy", "--out", str(a_file / "g.yaml")])
    assert f"{a_file} is a file, not a folder" in err


def test_check_folder_path(tmp_path, a_file):
    assert check_folder_path(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    with pytest.raises(UserInputError, match="--out .*cannot be created: .* is a file"):
        check_folder_path(a_file / "a" / "b")
