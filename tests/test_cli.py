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
