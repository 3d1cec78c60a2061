"""The files a command writes (issue 18, items 3-5): their permissions, an
``--out`` that is a file, and what ``--overwrite`` removes (only the tool's own
outputs)."""

import json
import os
import stat
from contextlib import contextmanager
from pathlib import Path

import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.report.outputs import (
    RUN_OUTPUTS,
    remove_fault_outputs,
    remove_report_outputs,
    remove_run_outputs,
)
from shipcrane_drake.files import atomic_write, check_folder_path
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
        assert main(["run", "resolution", "--set", "duration_s=0.5", "--out", str(out)]) == 1  # shortened: incomplete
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


# --------------------------------------------------------------------------
# Item 5: --overwrite removes the earlier run's outputs, and only those
# --------------------------------------------------------------------------
USER_FILES = ("notes.txt", "my_figure.png", "metrics.json.bak", "mine/path_3d.png")


def add_user_files(folder: Path) -> None:
    for name in USER_FILES:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(f"the user's {name}\n")


def assert_user_files_kept(folder: Path) -> None:
    for name in USER_FILES:
        assert (folder / name).read_text() == f"the user's {name}\n", name


def test_run_overwrite_removes_the_earlier_runs_outputs_and_keeps_the_users_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "resolution", "--set", "duration_s=0.5", "--out", str(out)]) == 1  # shortened: incomplete
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert "path_3d.png" in pngs and "square_wave.png" in pngs
    add_user_files(out)
    (out / ".timeseries.npz.x1y2.tmp").write_bytes(b"a crashed write")  # the atomic write's leftover
    old = json.loads((out / "metrics.json").read_text())
    assert main(["run", "resolution", "--set", "duration_s=0.6", "--out", str(out), "--no-plots"]) == 2  # no --overwrite
    capsys.readouterr()
    assert main(["run", "resolution", "--set", "duration_s=0.6", "--out", str(out), "--no-plots", "--overwrite"]) == 1  # shortened: incomplete
    new = json.loads((out / "metrics.json").read_text())
    assert old["sim_time_s"] == pytest.approx(0.5) and new["sim_time_s"] == pytest.approx(0.6)
    assert not [p.name for p in out.glob("*.png") if p.name in pngs]  # the earlier run's figures are gone
    assert not list(out.glob(".*.tmp"))
    assert sorted(p.relative_to(out).as_posix() for p in files_under(out)) == sorted(
        ["metrics.json", "timeseries.npz", *USER_FILES])
    assert_user_files_kept(out)


def test_remove_run_outputs_knows_every_name_a_run_writes(tmp_path):
    from shipcrane_drake.viz.plots.friction_extraction_plots import FIGURE_FILES

    names = ["metrics.json", "timeseries.npz", "run.log", "replay.html", "path_3d.png", "translational_error.png",
             "orientation_error.png", "joint_positions.png", "joint_errors.png", "ship_motion.png",
             "square_wave.png", "repeatability_scatter.png", "repeatability_final_errors.png", *FIGURE_FILES,
             ".metrics.json.abc123.tmp"]
    for name in names:
        (tmp_path / name).write_text("x")
    add_user_files(tmp_path)
    removed = remove_run_outputs(tmp_path)
    assert sorted(p.name for p in removed) == sorted(names)
    assert_user_files_kept(tmp_path)
    assert len(RUN_OUTPUTS) >= 14


def test_remove_report_outputs_keeps_the_users_files(tmp_path):
    out = tmp_path / "report"
    for name in ("report.md", "report.html", "summary.json", "resolution/comparison_square_wave.png",
                 "resolution/compensated/metrics.json", "resolution/compensated/replay.html",
                 "resolution/compensated/path_3d.png", "resolution/compensated/run.log",
                 "heavy-payload/frictionless/timeseries.npz", "heavy-payload/frictionless/joint_errors.png"):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("x")
    add_user_files(out)
    add_user_files(out / "heavy-payload" / "frictionless")
    (out / "not-a-study").mkdir()
    (out / "not-a-study" / "report.md").write_text("the user's\n")
    remove_report_outputs(out, ["resolution", "heavy-payload", "light-payload"])
    assert not (out / "resolution").exists()  # emptied, so removed
    assert sorted(p.relative_to(out).as_posix() for p in files_under(out)) == sorted(
        [*USER_FILES, *(f"heavy-payload/frictionless/{n}" for n in USER_FILES), "not-a-study/report.md"])


def test_remove_fault_outputs_keeps_the_users_files(tmp_path):
    out = tmp_path / "faults"
    for name in ("faults.md", "faults.json", "scenarios/none--resolution.yaml", "scenarios/wind--heavy-payload.yaml",
                 "none/resolution/metrics.json", "none/resolution/square_wave.png", "wind/heavy-payload/run.log"):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("x")
    (out / "scenarios" / "my-own.yaml").write_text("the user's\n")
    add_user_files(out)
    remove_fault_outputs(out, ["none", "wind"], ["resolution", "heavy-payload"])
    assert sorted(p.relative_to(out).as_posix() for p in files_under(out)) == sorted(
        [*USER_FILES, "scenarios/my-own.yaml"])


def write_stale(out: Path, names: list) -> list:
    """An earlier run's files (``names``, each holding "STALE") and the user's own, in ``out``."""
    for name in names:
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("STALE")
    add_user_files(out)
    return names


def no_runs(jobs, workers, quick, display, replays=True, scheduler=None):
    """``run_jobs`` that runs nothing: every job failed (the outputs' handling is what is tested)."""
    return {job.id: {"status": "failed", "error": "not run in this test", "wall_time_s": 0.0} for job in jobs}


def test_report_overwrite_removes_an_earlier_reports_files(tmp_path, monkeypatch):
    """``report --overwrite`` clears a stale report (its per-run folders too) before its runs;
    a refused one (a bad --study) removes nothing."""
    import shipcrane_drake.report.report as report_module

    out = tmp_path / "report"
    stale = write_stale(out, ["report.md", "summary.json", "light-payload/comparison_translational_error.png",
                              "light-payload/compensated/path_3d.png", "light-payload/compensated/metrics.json"])
    with pytest.raises(UserInputError, match="not a bundled scenario"):
        report_module.run_report(out, overwrite=True, studies=["no-such-study"])
    assert all((out / name).exists() for name in stale)
    monkeypatch.setattr(report_module, "run_jobs", no_runs)
    assert report_module.run_report(out, overwrite=True, studies=["resolution"], replays=False) == 1
    assert not (out / "light-payload").exists()
    names = {p.relative_to(out).as_posix() for p in files_under(out)}
    # the new report's own: its main page, the study's page and summary.json (no gains page: no run ran)
    assert names == {*USER_FILES, "report.md", "report.html", "summary.json", "study-resolution.md",
                     "study-resolution.html"}
    assert "STALE" not in (out / "report.md").read_text()
    assert_user_files_kept(out)


def test_faults_overwrite_removes_an_earlier_studys_files(tmp_path, monkeypatch):
    """``faults --overwrite``: the earlier study's runs, scenario files and tables go; a user's files stay."""
    import shipcrane_drake.report.fault_study as fault_study

    out = tmp_path / "faults"
    stale = write_stale(out, ["faults.md", "faults.json", "scenarios/wind--heavy-payload.yaml",
                              "wind/heavy-payload/metrics.json", "wind/heavy-payload/path_3d.png",
                              "none/resolution/square_wave.png"])
    with pytest.raises(UserInputError, match="--fault no-such-fault"):
        fault_study.run_fault_study(out, overwrite=True, faults=["no-such-fault"])
    assert all((out / name).exists() for name in stale)
    monkeypatch.setattr(fault_study, "run_jobs", no_runs)
    assert fault_study.run_fault_study(out, overwrite=True, faults=["none"], studies=["resolution"]) == 1
    names = {p.relative_to(out).as_posix() for p in files_under(out)}
    assert names == {*USER_FILES, "faults.md", "faults.json", "scenarios/none--resolution.yaml"}
    assert "STALE" not in (out / "faults.md").read_text()
    assert_user_files_kept(out)
