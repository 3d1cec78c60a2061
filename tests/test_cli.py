"""The `shipcrane` command: help, version, the model summary, exit codes, and one vocabulary.

One vocabulary across the subcommands: ``--workers N`` (``--jobs`` its deprecated alias),
``sweep run SPEC`` / ``sweep analyse DIR`` (a bare ``sweep SPEC`` still runs), ``--overwrite``
with every ``--out``, every ``--help`` ending with its exit codes, and ``report --fail-on-miss``.
"""

import argparse
import contextlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from shipcrane_drake import __version__
from shipcrane_drake.cli import calibrate as cli_calibrate
from shipcrane_drake.cli import report as cli_report
from shipcrane_drake.cli.arguments import EXIT_CODES_HEADING
from shipcrane_drake.cli.gains import check_new_file
from shipcrane_drake.cli.main import _sweep_parser, build_parser, main
from shipcrane_drake.cli.sweep import bare_sweep_as_run, value_options
from shipcrane_drake.cli.sweep_analyse import run_analyse


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shipcrane_drake", *args], capture_output=True, text=True, timeout=300
    )


def test_version_and_help():
    result = run("--version")
    assert result.returncode == 0 and __version__ in result.stdout
    result = run("--help")
    assert result.returncode == 0 and "summary" in result.stdout
    assert _listed_codes(result.stdout) == EXPECTED_CODES["shipcrane"]  # the top-level help ends with them


def test_summary_prints_pose_a_numbers(capsys):
    assert main(["summary", "--payload", "heavy"]) == 0
    out = capsys.readouterr().out
    assert "6821.4" in out  # J_1 at pose A, heavy payload
    assert "8651.6" in out  # joint-4 holding torque


def test_bad_input_exits_2_without_traceback(capsys):
    result = run("summary", "--payload", "anvil")  # once in a real process: the status the shell sees
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "anvil" in result.stderr and "heavy" in result.stderr
    assert main(["summary", "--pose", "Z"]) == 2
    err = capsys.readouterr().err
    assert "pose" in err and "Traceback" not in err


# --------------------------------------------------------------------------
# A shortened run says what it cut
# --------------------------------------------------------------------------
def _light_run_for(tmp_path, capsys, *how):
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


# --------------------------------------------------------------------------
# One vocabulary: the parsers themselves
# --------------------------------------------------------------------------
def _parsers(parser=None, prog="shipcrane"):
    """(prog, parser) of ``shipcrane`` and of every subcommand under it, each parser once (an alias shares it)."""
    parser = parser or build_parser()
    seen = set()

    def walk(p, name):
        if id(p) in seen:
            return
        seen.add(id(p))
        yield name, p
        for action in p._actions:  # argparse keeps its subcommands only here
            if isinstance(action, argparse._SubParsersAction):
                for sub_name, sub in action.choices.items():
                    yield from walk(sub, f"{name} {sub_name}")

    return list(walk(parser, prog))


def _options(parser) -> dict:
    return {option: action for action in parser._actions for option in action.option_strings}


def _listed_codes(help_text: str) -> list[int]:
    block = help_text[help_text.rindex(EXIT_CODES_HEADING):]
    return [int(m.group(1)) for m in re.finditer(r"^\s{2}(\d+)\s", block, re.MULTILINE)]


# What each command can end with, read from its code (cli/*.py, report/report.py
# run_report, report/fault_study.py run_fault_study, sweeps): 2 (UserInputError or
# argparse), 4 (an unexpected exception) and 130 (Ctrl-C) come from cli/main.py's handlers.
EXPECTED_CODES = {
    "shipcrane": [0, 1, 2, 3, 4, 130],
    "shipcrane summary": [0, 2, 4, 130],
    "shipcrane list": [0, 2, 4, 130],
    "shipcrane run": [0, 1, 2, 3, 4, 130],
    "shipcrane teleop": [0, 2, 4, 130],
    "shipcrane report": [0, 1, 2, 4, 130],
    "shipcrane validate": [0, 2, 4, 130],
    "shipcrane generate-urdf": [0, 2, 4, 130],
    "shipcrane diagram": [0, 2, 4, 130],
    "shipcrane feasibility": [0, 2, 4, 130],
    "shipcrane gains": [0, 2, 4, 130],
    "shipcrane gains analyse": [0, 2, 4, 130],
    "shipcrane gains design": [0, 2, 4, 130],
    "shipcrane gains tune": [0, 2, 3, 4, 130],
    "shipcrane faults": [0, 1, 2, 4, 130],
    "shipcrane sweep": [0, 1, 2, 4, 130],
    "shipcrane sweep run": [0, 1, 2, 4, 130],
    "shipcrane sweep analyse": [0, 2, 4, 130],
    "shipcrane calibrate": [0, 2, 4, 130],
    "shipcrane hil": [0, 2, 4, 130],
    "shipcrane hil controller": [0, 2, 3, 4, 130],
    "shipcrane hil arm": [0, 2, 3, 4, 130],
    "shipcrane hil run": [0, 1, 2, 3, 4, 130],
    "shipcrane arm": [0, 2, 4, 130],
    "shipcrane arm check": [0, 2, 4, 130],
    "shipcrane arm urdf": [0, 2, 4, 130],
}
INTERNAL_WORDS = re.compile(r"\bissues?\s?#?\d+|\bsessions?\b|\bso\s+far\b", re.IGNORECASE)


def test_every_help_ends_with_its_exit_codes(monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    parsers = _parsers()
    assert sorted(prog for prog, _ in parsers) == sorted(EXPECTED_CODES)  # every subcommand is checked
    for prog, parser in parsers:
        text = parser.format_help()
        assert "exit codes" in text, prog
        block = text[text.rindex(EXIT_CODES_HEADING):]
        assert text.rstrip().endswith(block.rstrip()), f"{prog}: the exit codes are not the help's end"
        assert _listed_codes(text) == EXPECTED_CODES[prog], prog
        assert not INTERNAL_WORDS.search(text), f"{prog}: {INTERNAL_WORDS.search(text).group()}"


def test_the_help_says_what_run_and_report_exit_with_when_targets_fail(monkeypatch):
    monkeypatch.setenv("COLUMNS", "2000")  # one line per code
    helps = dict(_parsers())
    lines = {prog: {int(m.group(1)): m.group(2) for m in re.finditer(r"^\s{2}(\d+)\s+(.*)$",
                                                                       helps[prog].format_help(), re.MULTILINE)}
             for prog in ("shipcrane run", "shipcrane report")}
    assert "target was missed" in lines["shipcrane run"][1]
    assert "even if targets FAIL" in lines["shipcrane report"][0]
    assert "--fail-on-miss a judged target FAILs" in lines["shipcrane report"][1]


# --------------------------------------------------------------------------
# --workers everywhere; --jobs its deprecated alias
# --------------------------------------------------------------------------
MANY_RUNS = {"report": [], "faults": [], "sweep run": ["spec.yaml"], "calibrate": ["spec.yaml"], "gains tune": ["spec.yaml"]}


def test_workers_is_the_one_name_and_jobs_is_its_deprecated_alias(capsys):
    parsers = dict(_parsers())
    for prog, parser in parsers.items():
        options = _options(parser)
        if "--jobs" in options:
            assert "--workers" in options, prog
            assert options["--jobs"].dest == options["--workers"].dest == "workers", prog
            assert options["--jobs"].help == "deprecated: use --workers", prog
            assert "deprecated: use --workers" in parser.format_help(), prog
    assert {prog for prog, p in parsers.items() if "--workers" in _options(p)} == {f"shipcrane {c}" for c in MANY_RUNS}
    parser = build_parser()
    for command, positional in MANY_RUNS.items():
        words = command.split() + positional
        assert parser.parse_args(words + ["--workers", "3"]).workers == 3
        capsys.readouterr()
        assert parser.parse_args(words + ["--jobs", "3"]).workers == 3, command
        assert "shipcrane: warning: --jobs is deprecated: use --workers" in capsys.readouterr().err
        assert parser.parse_args(words).workers is None


@pytest.mark.parametrize("command", ["report", "faults"])
def test_jobs_still_reaches_the_workers_check(tmp_path, capsys, command):
    out = tmp_path / "out"
    assert main([command, "--out", str(out), "--jobs", "0"]) == 2
    err = capsys.readouterr().err
    assert "--jobs is deprecated" in err and "--workers 0: must be >= 1" in err
    assert main([command, "--out", str(out), "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert "--workers: only for the local cluster" in capsys.readouterr().err
    assert not out.exists()  # refused before anything is written


# --------------------------------------------------------------------------
# sweep run SPEC, sweep analyse DIR, and the bare sweep SPEC
# --------------------------------------------------------------------------
def test_a_bare_sweep_spec_is_translated_to_sweep_run():
    takes_value = value_options(_sweep_parser(build_parser()))
    assert {"--out", "--workers", "--jobs", "--scheduler", "--pair", "--baseline"} <= takes_value
    assert "--dry-run" not in takes_value and "--resume" not in takes_value
    cases = [
        (["sweep", "s.yaml"], ["sweep", "run", "s.yaml"]),
        (["sweep", "s.yaml", "--dry-run"], ["sweep", "run", "s.yaml", "--dry-run"]),
        (["--debug", "sweep", "--out", "o", "--workers", "2", "s.yaml"],
         ["--debug", "sweep", "run", "--out", "o", "--workers", "2", "s.yaml"]),
        (["sweep", "--out", "analyse", "s.yaml"], ["sweep", "run", "--out", "analyse", "s.yaml"]),  # a value
        (["sweep", "--pair", "a:b", "analyse", "D"], ["sweep", "analyse", "--pair", "a:b", "D"]),
        (["sweep", "--dry-run", "run", "s.yaml"], ["sweep", "run", "--dry-run", "s.yaml"]),
    ]
    unchanged = [["sweep", "run", "s.yaml"], ["sweep", "analyse", "D", "--pair", "a:b"], ["sweep", "analyze", "D"],
                 ["sweep", "run", "run"], ["sweep"], ["sweep", "--help"], ["run", "sweep"], ["--help"], []]
    for argv, expected in cases + [(u, u) for u in unchanged]:
        assert bare_sweep_as_run(argv, takes_value) == expected, argv


def _sweep_spec(tmp_path) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(
        "name: cli-sweep\nruns:\n  - {scenario: light-payload, variant: compensated}\nset: [\"duration_s=1.0\"]\n"
        "parameters:\n  - {name: mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1}\n"
        "design: {kind: latin_hypercube, samples: 3, seed: 5}\nmetrics: [peak_translational_error_m]\n")
    return path


def test_sweep_spec_and_sweep_run_spec_plan_the_same_points(tmp_path, capsys):
    spec = str(_sweep_spec(tmp_path))
    outputs = []
    for argv in (["sweep", spec, "--dry-run"], ["sweep", "run", spec, "--dry-run"], ["sweep", "--dry-run", spec]):
        assert main(argv) == 0, argv
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1] == outputs[2]
    points = [line for line in outputs[0].splitlines() if line.strip().startswith("point ")]
    assert len(points) == 3 and "3 design points (latin_hypercube) x 1 run(s) = 3 points" in outputs[0]
    values = {float(line.rsplit("=", 1)[1]) for line in points}
    assert len(values) == 3 and all(-0.1 <= v <= 0.1 for v in values)  # three distinct draws in the bounds


def test_sweep_analyse_keeps_its_flags_in_both_forms(tmp_path, capsys):
    parser = build_parser()
    takes_value = value_options(_sweep_parser(parser))
    for argv in (["sweep", "analyse", "D", "--pair", "a:b", "--baseline", "B"],
                 ["sweep", "--pair", "a:b", "analyse", "D", "--baseline", "B"],
                 ["sweep", "analyze", "D", "--pair", "a:b", "--baseline", "B"]):
        args = parser.parse_args(bare_sweep_as_run(argv, takes_value))
        assert (args.func, args.directory, args.pair, args.baseline) == (run_analyse, "D", ["a:b"], "B"), argv
    assert main(["sweep", "analyse", str(tmp_path / "nowhere")]) == 2
    capsys.readouterr()
    assert main(["sweep"]) == 2  # no subcommand: the help, as `gains` does
    assert "run|analyse" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_info:  # --pair belongs to analyse: argparse refuses it with run
        main(["sweep", "run", "s.yaml", "--pair", "a:b"])
    assert exit_info.value.code == 2


def test_sweep_resume_and_overwrite_together_exit_2(tmp_path, capsys):
    assert main(["sweep", "run", str(_sweep_spec(tmp_path)), "--out", str(tmp_path / "o"), "--resume",
                 "--overwrite"]) == 2
    assert "--resume and --overwrite" in capsys.readouterr().err


# --------------------------------------------------------------------------
# --overwrite wherever --out is
# --------------------------------------------------------------------------
def test_every_out_has_an_overwrite():
    with_out = [(prog, _options(p)) for prog, p in _parsers() if "--out" in _options(p)]
    assert len(with_out) == 12  # run report faults generate-urdf diagram gains analyse/design/tune sweep run calibrate
    # arm urdf
    # hil run
    for prog, options in with_out:
        assert "--overwrite" in options, prog


@pytest.mark.parametrize("command", ["generate-urdf", "diagram"])
def test_source_folder_commands_refuse_a_used_out_unless_overwrite(tmp_path, capsys, command):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("the user's\n")
    stale = out / "position_control.svg"
    stale.write_text("<svg>an earlier export</svg>")
    assert main([command, "--out", str(out)]) == 2
    assert "pass --overwrite" in capsys.readouterr().err
    assert stale.read_text() == "<svg>an earlier export</svg>"  # refused: nothing touched
    assert main([command, "--out", str(out), "--overwrite"]) == 0
    assert (out / "notes.txt").read_text() == "the user's\n"
    if command == "diagram":  # the earlier .svg is removed or rewritten, never left beside a new .dot
        assert (out / "position_control.dot").is_file()
        assert not stale.exists() or stale.read_text() != "<svg>an earlier export</svg>"
    else:
        assert (out / "package.xml").is_file()
        assert stale.exists()  # not a file generate-urdf writes: kept


def test_gains_refuse_a_used_out_unless_overwrite(tmp_path, capsys):
    existing = tmp_path / "g.yaml"
    existing.write_text("a user's gain file\n")
    assert main(["gains", "design", "--payload", "heavy", "--out", str(existing)]) == 2
    assert "the file exists; pass --overwrite" in capsys.readouterr().err
    assert existing.read_text() == "a user's gain file\n"
    assert check_new_file(existing, overwrite=True) == existing
    assert check_new_file(tmp_path / "new.yaml", overwrite=False) == tmp_path / "new.yaml"
    assert main(["gains", "analyse", "--out", str(tmp_path)]) == 2
    assert "pass --overwrite" in capsys.readouterr().err


CALIBRATION_TOOL_FILES = (
    "calibration.json", "calibration.md", "reading.yaml", ".calibration.json.x1.tmp",
    "design/sweep.json", "design/results.csv", "design/results.parquet", "design/sessions.json",
    "design/points/00000.json", "design/points/00001.json", "design/points/.00002.json.ab.tmp",
    "design/sweep.md", "design/figures/histogram.png",
    "refine-1/sweep.json", "refine-1/points/00000.json", "refine-12/sweep.json",
    "default/sweep.json", "calibrated/results.csv",
)
CALIBRATION_USER_FILES = (
    "notes.txt", "calibration.json.bak", "design/my_notes.txt", "design/points/mine.txt",
    "other/sweep.json", "refine-x/sweep.json", "design/figures/keep.pdf",
)


def _calibration_folder(out: Path) -> None:
    for name in CALIBRATION_TOOL_FILES + CALIBRATION_USER_FILES:
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(name)


def test_remove_calibration_outputs_removes_only_what_a_calibration_writes(tmp_path):
    out = tmp_path / "cal"
    _calibration_folder(out)
    removed = cli_calibrate.remove_calibration_outputs(out)
    assert sorted(p.relative_to(out).as_posix() for p in removed) == sorted(CALIBRATION_TOOL_FILES)
    for name in CALIBRATION_USER_FILES:
        assert (out / name).read_text() == name, name
    for emptied in ("refine-1", "refine-12", "default", "calibrated"):
        assert not (out / emptied).exists(), emptied
    assert (out / "design" / "points").is_dir() and (out / "design" / "figures").is_dir()  # a user's file in each
    assert cli_calibrate.remove_calibration_outputs(tmp_path / "nowhere") == []


def test_calibrate_overwrite_clears_the_earlier_outputs_then_runs(tmp_path, capsys, monkeypatch):
    calls = []

    def fake_run_calibration(spec, path, data, out_dir, client, resume=False, log=print):
        calls.append({"out": out_dir, "resume": resume, "files": sorted(
            p.relative_to(out_dir).as_posix() for p in out_dir.rglob("*") if p.is_file())})
        return {"loss": {"default": 2.0, "calibrated": 1.0},
                "held_out_reproduced": {"default": 0, "calibrated": 1, "of": 2}}

    monkeypatch.setattr(cli_calibrate, "run_calibration", fake_run_calibration)
    monkeypatch.setattr(cli_calibrate, "open_client", lambda workers, scheduler: contextlib.nullcontext())
    out = tmp_path / "cal"
    _calibration_folder(out)
    base = ["calibrate", "thesis-fit", "--out", str(out), "--workers", "1"]
    assert main(base) == 2  # a used folder: refused, naming both ways on
    err = capsys.readouterr().err
    assert "pass --resume to finish that calibration, --overwrite to start again" in err
    assert main(base + ["--resume", "--overwrite"]) == 2
    assert main(["calibrate", "thesis-fit", "--out", str(out), "--workers", "0", "--overwrite"]) == 2
    assert not calls and (out / "calibration.json").is_file()  # refused commands removed nothing
    assert main(base + ["--overwrite"]) == 0
    [call] = calls
    assert call["resume"] is True  # every stage starts afresh: no stage manifest is left
    assert call["files"] == sorted(CALIBRATION_USER_FILES)
    assert "held-out reproduced: default 0/2, calibrated 1/2" in capsys.readouterr().out


# --------------------------------------------------------------------------
# report: its exit code and --fail-on-miss
# --------------------------------------------------------------------------
def _summary(*passes) -> dict:
    return {"summary_table": [{"scenario": f"s{i}", "measure": "peak", "ours": "1 cm", "target": "2 cm", "pass": p}
                              for i, p in enumerate(passes)]}


def test_fail_on_miss_decision():
    decide = cli_report.report_exit_code
    assert decide(0, _summary(True, None, True), fail_on_miss=True) == 0  # not judged is no miss
    assert decide(0, _summary(True, False, None), fail_on_miss=True) == 1
    assert decide(0, _summary(True, False), fail_on_miss=False) == 0  # a FAIL is a result by default
    assert decide(0, {"summary_table": []}, fail_on_miss=True) == 0
    assert decide(1, _summary(True), fail_on_miss=True) == 1  # a failed run stays 1
    assert decide(130, _summary(False), fail_on_miss=True) == 130  # interrupted stays 130
    assert [r["scenario"] for r in cli_report.missed_targets(_summary(False, True, None, False))] == ["s0", "s3"]


def test_report_fail_on_miss_reads_the_written_summary(tmp_path, capsys, monkeypatch):
    written = []

    def fake_run_report(out_dir, jobs=None, quick=False, overwrite=False, studies=None, replays=True,
                        scheduler=None):
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "summary.json").write_text(json.dumps(_summary(True, False, None)))
        written.append(jobs)
        return 0

    monkeypatch.setattr(cli_report, "run_report", fake_run_report)
    assert main(["report", "--out", str(tmp_path / "a"), "--workers", "1"]) == 0
    assert main(["report", "--out", str(tmp_path / "b"), "--workers", "1", "--fail-on-miss"]) == 1
    err = capsys.readouterr().err
    assert "1 judged target(s) FAIL" in err and "s1: peak: 1 cm (target 2 cm)" in err and "s0" not in err
    assert written == [1, 1]
