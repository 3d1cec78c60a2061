"""The `shipcrane` command: help, version, the model summary, exit codes."""

import subprocess
import sys

from shipcrane_drake import __version__
from shipcrane_drake.cli.main import main


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shipcrane_drake", *args], capture_output=True, text=True, timeout=300
    )


def test_version_and_help():
    result = run("--version")
    assert result.returncode == 0 and __version__ in result.stdout
    result = run("--help")
    assert result.returncode == 0 and "summary" in result.stdout


def test_summary_prints_pose_a_numbers(capsys):
    assert main(["summary", "--payload", "heavy"]) == 0
    out = capsys.readouterr().out
    assert "6821.4" in out  # J_1 at pose A, heavy payload
    assert "8651.6" in out  # joint-4 holding torque


def test_bad_input_exits_2_without_traceback():
    result = run("summary", "--payload", "anvil")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "anvil" in result.stderr and "heavy" in result.stderr
    result = run("summary", "--pose", "Z")
    assert result.returncode == 2 and "pose" in result.stderr


# --------------------------------------------------------------------------
# Issue 18, item 1: a shortened run says what it cut
# --------------------------------------------------------------------------
def _light_run_for(tmp_path, capsys, *how):
    import json

    out = tmp_path / "run"
    code = main(["run", "light-payload", "--no-plots", "--out", str(out), *how])
    captured = capsys.readouterr()
    return code, captured, json.loads((out / "metrics.json").read_text())


def test_a_run_cut_by_duration_is_flagged_in_the_table_the_metrics_and_a_warning(tmp_path, capsys):
    """light-payload's B-C runs 7-33 s: ``--duration 8`` and ``--set duration_s=8`` cut it at 8 s."""
    for how in (["--duration", "8"], ["--set", "duration_s=8"]):
        code, captured, metrics = _light_run_for(tmp_path / how[0].strip("-"), capsys, *how)
        assert code == 1  # not complete: its targets are not judged in full
        rows = {line.split()[0]: line for line in captured.out.splitlines() if line[:3] in ("A-B", "B-C")}
        assert rows["A-B"].rstrip().endswith("yes")
        assert "TRUNCATED" in rows["B-C"]
        assert "TRUNCATED: B-C ran 7-8 s of its 7-33 s" in captured.out
        assert "not run: C-D, D-E, E-F" in captured.out
        assert "meets targets: NO (the run ended at 8 s, before its commands: not complete)" in captured.out
        assert "shipcrane: warning: duration_s: the run ended at 8 s" in captured.err
        cut = metrics["segments"][1]
        assert (cut["name"], cut["truncated"], cut["end_s"], cut["scheduled_end_s"]) == ("B-C", True, 8.0, 33.0)
        assert metrics["complete"] is False and metrics["meets_targets"] is False
        assert any(w.startswith("duration_s: the run ended at 8 s") for w in metrics["input_warnings"])


def test_run_duration_is_checked(tmp_path, capsys):
    from shipcrane_drake.checks.config_checks import MAX_SIMULATED_S

    for value in ("0", "-1", "nan", "inf", "abc", str(2 * MAX_SIMULATED_S)):
        assert main(["run", "light-payload", "--no-plots", "--out", str(tmp_path / "x"), "--duration", value]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"shipcrane: error: --duration {value}: must be a number of simulated seconds, > 0 "
                              f"and <= {MAX_SIMULATED_S:g} s"), err
    args = ["run", "light-payload", "--no-plots", "--out", str(tmp_path / "x"), "--duration", "2",
            "--set", "duration_s=3"]
    assert main(args) == 2
    assert "--duration and --set duration_s" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
