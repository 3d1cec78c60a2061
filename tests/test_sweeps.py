"""Sweeps on Dask: specs checked like scenarios, designs that repeat, results that survive anything.

The engine tests run real sweeps of shortened light-payload runs: on the
local cluster, on a real ``dask scheduler`` with two ``dask worker``
processes on 127.0.0.1, with a worker killed by SIGKILL in the middle of a
point, and interrupted (Ctrl-C to the process group) then resumed.
"""

import json
import math
import os
import signal
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.sweeps.design import design_rows
from shipcrane_drake.sweeps.plan import plan_sweep
from shipcrane_drake.sweeps.results import finished_points, read_results, read_sessions
from shipcrane_drake.sweeps.spec import SweepSpecError, metric_value, parse_sweep_spec

SHIPCRANE = [sys.executable, "-m", "shipcrane_drake"]


def _spec_text(samples=4, duration_s=1.0, extra="", parameters=None, design="latin_hypercube"):
    parameters = parameters or (
        "  - {name: mass_error, path: faults.payload_model.mass_error, distribution: uniform, low: -0.1, high: 0.1}\n"
        "  - {name: ramp, path: 'diagram.commands[0].ramp_fraction', distribution: uniform, low: 0.1, high: 0.5}\n")
    return (
        "name: test-sweep\n"
        "runs:\n  - {scenario: light-payload, variant: compensated}\n"
        f"set: [\"duration_s={duration_s}\"]\n"
        f"parameters:\n{parameters}"
        f"design: {{kind: {design}, samples: {samples}, seed: 5}}\n"
        "metrics: [peak_translational_error_m, \"segments[A-B].peak_translational_error_m\", meets_targets]\n"
        + extra
    )


def _write(tmp_path, text, name="spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _problems(text) -> str:
    with pytest.raises(SweepSpecError) as info:
        parse_sweep_spec(text, "spec.yaml")
    return "\n".join(info.value.problems)


# --------------------------------------------------------------------------
# Bad specs: exit 2, the field named
# --------------------------------------------------------------------------
@pytest.mark.parametrize("parameter, expected", [
    ("{name: x, path: diagram.no_such_field, low: 0, high: 1}", "parameters[0].path"),
    ("{name: x, path: faults.payload_model.mass_error, low: 0.1, high: -0.1}", "low 0.1 must be below high -0.1"),
    ("{name: x, path: faults.payload_model.mass_error, low: .nan, high: 0.1}", "parameters[0].low (line"),
    ("{name: x, path: faults.payload_model.mass_error, distribution: gamma, low: 0, high: 1}",
     "parameters[0].distribution (line 6): 'gamma' is not one of"),
    ("{name: x, path: 'diagram.commands[0].duration_s', low: 5, high: 9}", "a value the thesis fixes"),
    ("{name: x, path: diagram.gains, choices: [heavy, light], distribution: choice}", "Tables B.1-B.2"),
])
def test_a_bad_parameter_is_named_with_its_field(parameter, expected):
    text = _spec_text(parameters=f"  - {parameter}\n")
    assert expected in _problems(text)


def test_zero_samples_and_an_unknown_design_are_named():
    assert "design.samples (line 8): 0 must be >= 1" in _problems(_spec_text(samples=0))
    assert "design.kind (line 8): 'halton' is not one of" in _problems(_spec_text(design="halton"))


def test_a_bad_spec_exits_2_from_the_cli_naming_the_field(tmp_path, capsys):
    spec = _write(tmp_path, _spec_text(parameters="  - {name: x, path: diagram.bogus, low: 0, high: 1}\n"))
    assert main(["sweep", str(spec), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "parameters[0].path (line 6)" in err and "'diagram.bogus' is not a field" in err


def test_a_thesis_value_is_allowed_only_when_asked_and_then_marked(tmp_path, capsys):
    parameter = "  - {name: ab_time, path: 'diagram.commands[0].duration_s', low: 6.5, high: 7.5}\n"
    spec_path = _write(tmp_path, _spec_text(parameters=parameter, extra="allow_thesis_values: true\n"))
    spec = parse_sweep_spec(spec_path.read_bytes(), "spec.yaml")
    plan = plan_sweep(spec, "spec.yaml", spec_path.read_bytes(), tmp_path)
    manifest = plan.manifest()
    assert manifest["departs_from_thesis"] is True
    assert manifest["parameters"][0]["departs_from_thesis"] is True
    assert main(["sweep", str(spec_path), "--dry-run"]) == 0
    assert "(departs from the thesis)" in capsys.readouterr().out


def test_a_point_whose_inputs_fail_the_scenario_checks_stops_the_sweep_before_any_run(tmp_path, capsys):
    # ramp_fraction must be in (0, 0.5]: the spec's bounds let points out of it
    parameter = "  - {name: ramp, path: 'diagram.commands[0].ramp_fraction', low: 0.3, high: 0.9}\n"
    spec = _write(tmp_path, _spec_text(parameters=parameter))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "ramp_fraction" in err and "points have input problems" in err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------
# Designs and metric keys
# --------------------------------------------------------------------------
def test_the_same_spec_and_seed_give_the_same_points_and_a_latin_hypercube_stratifies():
    spec = parse_sweep_spec(_spec_text(samples=10), "spec.yaml")
    rows_a, _ = design_rows(spec)
    rows_b, _ = design_rows(parse_sweep_spec(_spec_text(samples=10), "spec.yaml"))
    assert rows_a == rows_b
    masses = np.array([r["mass_error"] for r in rows_a])
    bins = np.floor((masses + 0.1) / 0.2 * 10).astype(int)
    assert sorted(bins.tolist()) == list(range(10))  # one point in each tenth of the range


def test_grid_sobol_and_morris_sizes_and_log_uniform_bounds():
    grid = parse_sweep_spec(_spec_text(design="grid", parameters=(
        "  - {name: a, path: faults.payload_model.mass_error, values: [-0.1, 0.0, 0.1]}\n"
        "  - {name: p, path: 'diagram.commands[0].profile', distribution: choice, choices: [trapezoid, cosine]}\n")),
        "g.yaml")
    rows, _ = design_rows(grid)
    assert len(rows) == 6 and {(r["a"], r["p"]) for r in rows} >= {(-0.1, "cosine"), (0.1, "trapezoid")}
    log_parameter = "  - {name: s, path: diagram.bristle_stiffness_number, distribution: log_uniform, low: 2, high: 20}\n"
    sobol = parse_sweep_spec(_spec_text(design="sobol", samples=8, parameters=log_parameter), "s.yaml")
    rows, problem = design_rows(sobol)
    assert len(rows) == 8 * (1 + 2) and problem["bounds"] == [[math.log10(2), math.log10(20)]]
    assert all(2 <= r["s"] <= 20 for r in rows)
    morris = parse_sweep_spec(_spec_text(design="morris", samples=3), "m.yaml")
    assert len(design_rows(morris)[0]) == 3 * (2 + 1)


def test_metric_keys_reach_segments_by_name_and_lists_by_index():
    metrics = {"peak_joint_error_deg": [1.0, 2.0, 3.0],
               "segments": [{"name": "A-B", "meets_target": True}, {"name": "B-C", "meets_target": False}]}
    assert metric_value(metrics, "segments[B-C].meets_target") is False
    assert metric_value(metrics, "peak_joint_error_deg[2]") == 3.0
    assert metric_value(metrics, "segments[X-Y].meets_target") is None
    assert metric_value(metrics, "no_such_key") is None


def test_a_point_whose_extraction_could_not_be_fitted_keeps_its_reason():
    from shipcrane_drake.sweeps.point import point_status

    reason = "friction_extraction: joint 6 not fitted, the run ended at 1 s: too few samples to fit Eq. 4.3"
    assert point_status({"segments": [], "meets_targets": False, "friction_extraction_error": reason}) == (
        "targets_missed", reason)
    assert point_status({"segments": [{"meets_target": True}], "meets_targets": True}) == ("ok", "")


# --------------------------------------------------------------------------
# The engine, for real
# --------------------------------------------------------------------------
SIMULATED = [c for c in ("p:mass_error", "p:ramp", "m:peak_translational_error_m",
                         "m:segments[A-B].peak_translational_error_m", "m:meets_targets", "status")]


def _run_cli(args, **kwargs):
    return subprocess.run(SHIPCRANE + args, capture_output=True, text=True, timeout=600, **kwargs)


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    """A 4-point shortened sweep on 2 local workers (the reference of the cluster test)."""
    folder = tmp_path_factory.mktemp("local-sweep")
    spec = _write(folder, _spec_text(samples=4, duration_s=1.0))
    result = _run_cli(["sweep", str(spec), "--out", str(folder / "out"), "--workers", "2"])
    assert result.returncode == 0, result.stderr
    return spec, folder / "out", result


def test_a_local_sweep_writes_every_point_its_table_and_its_manifest(local_sweep):
    _, out, result = local_sweep
    table = read_results(out)
    assert list(table["point"]) == [0, 1, 2, 3]
    assert set(table["status"]) <= {"ok", "targets_missed"}
    assert (table["m:peak_translational_error_m"] > 0).all()
    assert (table["peak_rss_mb"] < 1024).all()  # pydrake's worker stays under 1 GB
    assert len(finished_points(out)) == 4
    manifest = json.loads((out / "sweep.json").read_text())
    assert [p["point"] for p in manifest["points"]] == [0, 1, 2, 3]
    assert "4/4 points finished" in result.stdout
    (session,) = json.loads((out / "sessions.json").read_text())
    assert (session["points_ran"], session["worker_threads"], session["interrupted"]) == (4, 2, False)
    assert session["runs_per_hour"] == pytest.approx(3600 * 4 / session["elapsed_s"], rel=1e-3)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_workers(address: str, count: int, timeout_s: float = 120.0) -> None:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(count, timeout=timeout_s)


def test_a_real_cluster_gives_the_local_results_bit_for_bit(local_sweep, tmp_path):
    spec, local_out, _ = local_sweep
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    processes = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port",
                                   str(port), "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            processes.append(subprocess.Popen(
                [sys.executable, "-m", "dask", "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--host", "127.0.0.1", "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        _wait_for_workers(address, 2)
        result = _run_cli(["sweep", str(spec), "--out", str(tmp_path / "cluster"), "--scheduler", address])
        assert result.returncode == 0, result.stderr
        assert f"running on the cluster at {address}" in result.stdout
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
    local, cluster = read_results(local_out), read_results(tmp_path / "cluster")
    for column in SIMULATED:
        assert local[column].tolist() == cluster[column].tolist(), column  # floats compared exactly
    assert set(cluster["worker"]) != set(local["worker"])  # it did run elsewhere


def _children(pid: int) -> list[int]:
    """Worker processes (multiprocessing spawn children) of ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        if parent == pid and "spawn_main" in cmdline:
            out.append(int(entry.name))
    return out


def _wait_for_records(out: Path, count: int, process, timeout_s: float = 300.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if len(finished_points(out)) >= count:
            return
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    raise AssertionError(f"no {count} finished points in {timeout_s} s")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the worker processes in /proc")
def test_a_worker_killed_in_the_middle_of_a_point_loses_nothing(tmp_path):
    spec = _write(tmp_path, _spec_text(samples=5, duration_s=3.0))
    out = tmp_path / "out"
    process = subprocess.Popen(SHIPCRANE + ["sweep", str(spec), "--out", str(out), "--workers", "2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_records(out, 1, process)
    time.sleep(1.0)  # the worker that finished the first point has its next one by now (a point takes seconds)
    workers = _children(process.pid)
    assert workers, "no worker process found"
    os.kill(workers[0], signal.SIGKILL)  # it is in the middle of a point: both workers are busy
    stdout, stderr = process.communicate(timeout=600)
    assert process.returncode == 0, stderr
    records = finished_points(out)
    assert sorted(records) == [0, 1, 2, 3, 4]
    assert all(r["status"] != "failed" for r in records.values())
    assert max(r["attempts"] for r in records.values()) == 2  # the killed point ran again


def test_an_interrupted_sweep_keeps_every_finished_point_and_resume_runs_only_the_rest(tmp_path):
    spec = _write(tmp_path, _spec_text(samples=8, duration_s=3.0))  # 4 rounds of 2 points: time to interrupt
    out = tmp_path / "out"
    process = subprocess.Popen(SHIPCRANE + ["sweep", str(spec), "--out", str(out), "--workers", "2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _wait_for_records(out, 2, process)
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C at a terminal: the whole process group
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "--resume" in stderr and "Traceback" not in stderr
    first = finished_points(out)
    assert 2 <= len(first) < 8
    assert all(r["status"] != "failed" for r in first.values())  # nothing was recorded as failed by the interrupt
    assert sorted(read_results(out)["point"]) == sorted(first)  # the table holds every finished point
    result = _run_cli(["sweep", str(spec), "--out", str(out), "--resume", "--workers", "2"])
    assert result.returncode == 0, result.stderr
    assert f"resuming: {len(first)} of 8 points are done; running {8 - len(first)}" in result.stdout
    final = finished_points(out)
    assert sorted(final) == list(range(8))
    for point, record in first.items():  # the finished points were not run again
        assert final[point]["wall_time_s"] == record["wall_time_s"] and final[point]["worker"] == record["worker"]


def test_sigterm_stops_a_background_sweep_as_ctrl_c_does(tmp_path):
    """A sweep started in the background (SIGINT ignored, as `cmd &` leaves it) and stopped by `kill PID`.

    SIGTERM takes the Ctrl-C path (engine/signals.py): exit 130, every
    finished point in the table, the session recorded as interrupted.
    """
    spec = _write(tmp_path, _spec_text(samples=8, duration_s=3.0))
    out = tmp_path / "out"
    process = subprocess.Popen(SHIPCRANE + ["sweep", str(spec), "--out", str(out), "--workers", "2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    _wait_for_records(out, 2, process)
    process.send_signal(signal.SIGTERM)  # the main process only, as `kill PID`
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "--resume" in stderr and "Traceback" not in stderr
    finished = finished_points(out)
    assert 2 <= len(finished) < 8
    assert sorted(read_results(out)["point"]) == sorted(finished)
    session = read_sessions(out)[-1]
    assert session["interrupted"] is True and session["points_ran"] == len(finished)


def test_resume_refuses_a_folder_of_another_spec_and_a_new_sweep_refuses_a_used_folder(local_sweep, tmp_path, capsys):
    _, out, _ = local_sweep
    other = _write(tmp_path, _spec_text(samples=3))
    assert main(["sweep", str(other), "--out", str(out), "--resume"]) == 2
    assert "holds a sweep of another spec" in capsys.readouterr().err
    assert main(["sweep", str(other), "--out", str(out)]) == 2
    assert "pass --resume to finish that sweep, --overwrite to start again" in capsys.readouterr().err


def test_resume_grows_a_monte_carlo_sweep_and_runs_only_the_new_draws(local_sweep, tmp_path, capsys):
    spec = _write(tmp_path, _spec_text(samples=2, design="monte_carlo"))
    out = tmp_path / "grow"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 0
    first = finished_points(out)
    table_before = (out / "results.csv").read_text()
    shutil.rmtree(out / "points")  # a committed result keeps the manifest and the table only
    spec.write_text("# more draws\n" + _spec_text(samples=3, design="monte_carlo"))
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume"]) == 0
    assert "resuming: 2 of 3 points are done; running 1" in capsys.readouterr().out
    final = finished_points(out)
    assert sorted(final) == [0, 1, 2]
    for point, record in first.items():  # the earlier draws are kept as they ran, rebuilt from the table
        assert final[point]["wall_time_s"] == record["wall_time_s"] and final[point]["values"] == record["values"]
        assert {k: float(v) for k, v in final[point]["collected"].items()} == pytest.approx(
            {k: float(v) for k, v in record["collected"].items()}, nan_ok=True)  # a boolean comes back as 0/1
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[:3] == table_before.splitlines()[:3]  # header and both earlier rows, digit for digit
    # a Latin hypercube restratifies when it grows: its points change, so it is another sweep
    _, lhs_out, _ = local_sweep
    assert main(["sweep", str(_write(tmp_path, _spec_text(samples=5), "lhs.yaml")), "--out", str(lhs_out), "--resume"]) == 2
    assert "holds a sweep of another spec" in capsys.readouterr().err


def test_the_report_reads_a_committed_sweep_and_overwrite_removes_its_analysis(local_sweep, tmp_path, monkeypatch):
    import shutil

    from shipcrane_drake.report import committed_sweeps
    from shipcrane_drake.report.document import Document
    from shipcrane_drake.report.outputs import remove_report_outputs

    _, out, _ = local_sweep
    committed = tmp_path / "committed" / "chapter5-sensitivity"
    committed.mkdir(parents=True)
    for name in ("sweep.json", "results.csv"):
        shutil.copyfile(out / name, committed / name)
    monkeypatch.setattr(committed_sweeps, "COMMITTED_DIR", tmp_path / "committed")
    report = tmp_path / "report"
    doc = Document()
    summary = committed_sweeps.write_committed_sweep_section(doc, report)
    text = doc.markdown()
    assert "[chapter5-sensitivity/sweep.md](chapter5-sensitivity/sweep.md)" in text
    assert "P(target holds)" in text and "`meets_targets`" in text
    assert summary["runs"] == 4 and (report / "chapter5-sensitivity" / "sweep.md").is_file()
    (report / "chapter5-sensitivity" / "mine.txt").write_text("keep")
    remove_report_outputs(report, [])
    assert [p.relative_to(report).as_posix() for p in report.rglob("*") if p.is_file()] == ["chapter5-sensitivity/mine.txt"]
