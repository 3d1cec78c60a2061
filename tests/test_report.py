"""`shipcrane report` and the run figures: files written, refusals, findings.

Kept fast: one quick report of the resolution study (two 8 s runs in two
worker processes) and one 4 s run for the figures.
"""

import json
import os
import re
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.findings import measure_findings
from shipcrane_drake.report.jobs import run_job
from shipcrane_drake.report.report import run_report
from shipcrane_drake.scenarios.scenario import load_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_png(path: Path):
    assert path.is_file(), path
    with open(path, "rb") as stream:
        assert stream.read(8) == PNG_MAGIC, path


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    old = os.umask(0o022)  # the workers inherit it; every file must then be readable by others
    try:
        code = run_report(out, jobs=2, quick=True, studies=["resolution"])
    finally:
        os.umask(old)
    return out, code


def test_quick_report_writes_report_summary_and_figures(quick_report):
    out, code = quick_report
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["quick"] is True
    assert [(j["scenario"], j["variant"], j["status"]) for j in summary["jobs"]] == [
        ("resolution", "compensated", "ok"),
        ("resolution", "no-friction-compensation", "ok"),
        ("resolution", "setpoint-weight-1", "ok"),  # beyond the thesis: KD1 = KD2, beside the thesis design
    ]
    for job in summary["jobs"]:
        assert job["metrics"]["sim_time_s"] == pytest.approx(8.0)  # quick: cut to 8 s
        assert (out / job["directory"] / "metrics.json").is_file()
        for figure in job["figures"]:
            assert_png(out / figure)
    assert_png(out / "resolution" / "compensated" / "square_wave.png")
    # One 3D replay per study: the main variant's, linked from the report.
    replays = [job["replay"] for job in summary["jobs"]]
    assert replays == ["resolution/compensated/replay.html", None, None]
    assert (out / replays[0]).stat().st_size > 1e6
    for name in ("comparison_translational_error.png", "comparison_square_wave.png"):
        assert_png(out / "resolution" / name)
    assert summary["summary_table"] and summary["findings"]
    assert {f["finding"] for f in summary["findings"]} >= {
        "resolution with compensation", "resolution without compensation"}

    main = (out / "report.md").read_text()
    assert "QUICK MODE" in main.splitlines()[0]
    assert "| study | measure | target | thesis result | ours | calibrated reading | pass | real-time factor |" in main
    markdown = (out / "study-resolution.md").read_text()  # the study's detail: its own page
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    assert images
    for image in images:
        assert not Path(image).is_absolute()
        assert_png(out / image)
    assert "(resolution/compensated/replay.html)" in markdown
    # the variants table: the compensated run's estimator loop gain, "-" where the estimators are off
    loop = summary["jobs"][0]["metrics"]["friedland_park_loop_gain"]["peak"]
    rows = [line for line in markdown.splitlines() if line.startswith(("| compensated |", "| no-friction-compensation |"))]
    assert f"| {loop:.2f} |" in rows[0] and "| - |" in rows[1]
    # what each design costs: the thesis design first, then KD1 = KD2; not the run without compensation
    costs = markdown[markdown.index("What each design costs"):]
    table = [line.split("|")[1].strip() for line in costs.splitlines()[2:6] if line.startswith("| ")]
    assert table[:3] == ["design", "compensated", "setpoint-weight-1"] or table[1:3] == [
        "compensated", "setpoint-weight-1"], table
    page = (out / "study-resolution.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "<table>" in page
    sources = re.findall(r'<img src="([^"]+)"', page)
    assert sources and all((out / s).is_file() for s in sources)


def test_quick_report_files_are_readable_by_others_with_umask_022(quick_report):
    """Issue 18, item 3: metrics.json, timeseries.npz, summary.json and report.html were -rw-------."""
    out, _ = quick_report
    files = [p for p in out.rglob("*") if p.is_file()]
    names = {p.name for p in files}
    assert {"metrics.json", "timeseries.npz", "summary.json", "report.md", "report.html", "replay.html",
            "run.log", "square_wave.png"} <= names
    unreadable = [f"{p.relative_to(out)} {oct(stat.S_IMODE(p.stat().st_mode))}" for p in files
                  if stat.S_IMODE(p.stat().st_mode) & 0o044 != 0o044]
    assert not unreadable


def test_quick_report_shows_the_segments_its_runs_cut_as_truncated(quick_report):
    """Issue 18, item 1: quick mode cuts the resolution runs at 8 s, inside a square-wave edge.
    That edge is truncated, not passed, in the summary and the per-segment table."""
    out, _ = quick_report
    summary = json.loads((out / "summary.json").read_text())
    metrics = summary["jobs"][0]["metrics"]
    assert metrics["complete"] is False and metrics["stop"] is None
    cut = [s for s in metrics["segments"] if s["truncated"]]
    assert len(cut) == 1 and cut[0]["end_s"] == pytest.approx(8.0) and cut[0]["scheduled_end_s"] > 8.0
    edges = [r for r in summary["summary_table"] if r["measure"] == "square-wave edges"]
    assert len(edges) == 1 and edges[0]["truncated"] is True and edges[0]["pass"] is None
    markdown = (out / "report.md").read_text()
    row = next(line for line in markdown.splitlines() if "| square-wave edges |" in line)
    assert row.split("|")[-3].strip() == "truncated"
    study = (out / "study-resolution.md").read_text()
    segment_row = next(line for line in study.splitlines() if line.startswith(f"| {cut[0]['name']} |"))
    assert "(cut; of " in segment_row and segment_row.split("|")[-2].strip() == "truncated"
    assert "truncated at 8.0 s" in study
    assert '<td class="truncated">truncated</td>' in (out / "report.html").read_text()  # neither pass nor fail colour


def test_fault_study_shows_a_truncated_target_as_such(quick_report):
    """Issue 18, item 1: the fault table says TRUNCATED (not 'holds') for a target a quick run cut."""
    from shipcrane_drake.report.fault_study import FaultRun, fault_markdown, fault_table
    from shipcrane_drake.report.jobs import Job
    from shipcrane_drake.scenarios.scenario import resolve_scenario_path

    out, _ = quick_report
    job = json.loads((out / "summary.json").read_text())["jobs"][0]
    path = resolve_scenario_path("resolution")
    runs = [FaultRun("none", "resolution", path, "compensated", out / job["directory"])]
    plan = [Job(0, str(path), "compensated", out / job["directory"])]
    table = fault_table(runs, plan, {0: {"status": "ok", "metrics": job["metrics"]}}, {"none": "no fault"},
                        ["resolution"])
    cell = table[0]["cells"]["resolution"]
    assert cell["status"] == "truncated" and cell["stop"] is None
    edges = next(t for t in cell["targets"] if t["measure"] == "square-wave edges")
    assert edges["truncated"] is True and edges["pass"] is None
    markdown = fault_markdown({"generated": "now", "quick": True, "interrupted": False, "studies": ["resolution"],
                               "table": table})
    row = next(line for line in markdown.splitlines() if line.startswith("| none |"))
    assert "TRUNCATED" in row and "holds" not in row and "STOPPED" not in row


def test_quick_report_outputs_are_all_known_to_overwrite(quick_report, tmp_path):
    """Issue 18, item 5: every file a report writes is one ``--overwrite`` removes."""
    from shipcrane_drake.report.outputs import remove_report_outputs
    from shipcrane_drake.scenarios.scenario import bundled_scenarios

    out, _ = quick_report
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "resolution" / "compensated" / "my_notes.txt").write_text("mine")
    remove_report_outputs(copy, bundled_scenarios())
    assert [p.relative_to(copy).as_posix() for p in copy.rglob("*") if p.is_file()] == [
        "resolution/compensated/my_notes.txt"]


def test_quick_report_names_each_studys_gains_and_their_loop_analysis(quick_report):
    """Issue 18 item 8: per study, the gains' source and their loop analysis at the start pose."""
    out, _ = quick_report
    summary = json.loads((out / "summary.json").read_text())
    gains = summary["gains"]["resolution"]
    assert gains["source"] == "Table B.2" and gains["choice"] == "auto" and gains["pose"] == "A"
    assert gains["table"]["kp"][0] == 215000.0 and len(gains["joints"]) == 6
    assert all(0.69 <= j["models"]["design"]["zeta"] <= 0.71 for j in gains["joints"])
    for job in summary["jobs"]:
        weight_one = job["variant"] == "setpoint-weight-1"
        assert job["metrics"]["gains"]["source"] == (
            "Table B.2, KD1 = KD2 (set-point weight 1; not the thesis)" if weight_one else "Table B.2")
        table = job["metrics"]["gains"]
        assert (table["kd1"] == table["kd2"]) is weight_one  # Table B.2's KD1 < KD2 on every joint
    study = (out / "study-resolution.md").read_text()
    assert "Gains: [gain set 1](gains.md#gain-set-1-table-b2-light" in study
    assert "(**Table B.2**, `diagram.gains: auto`; Table B.2 (light))" in study
    gains_page = (out / "gains.md").read_text()
    assert "## Gain set 1: Table B.2, light" in gains_page and "Used by: [Sec. 4.3.3 resolution" in gains_page
    assert "| joint | J (kg m^2; joint 3: kg) | loop model | damping zeta | -3 dB bandwidth (rad/s) | GM+ | GM- | phase margin |" in gains_page


def test_non_empty_out_dir_is_refused_without_overwrite(tmp_path):
    (tmp_path / "old.txt").write_text("keep me")
    with pytest.raises(UserInputError, match="not empty.*--overwrite"):
        run_report(tmp_path, quick=True, studies=["resolution"])
    assert (tmp_path / "old.txt").read_text() == "keep me"
    with pytest.raises(UserInputError, match="not a bundled scenario"):
        run_report(tmp_path / "new", quick=True, studies=["no-such-study"])


def test_a_failing_job_is_reported_not_raised(tmp_path):
    result = run_job(0, "resolution", "no-such-variant", str(tmp_path / "job"), quick=True, redirect=False)
    assert result["status"] == "failed" and "no-such-variant" in result["error"]
    assert "Traceback" in result["traceback"]


def test_save_run_figures_of_a_short_run(tmp_path):
    from shipcrane_drake.report.run_files import load_run, write_run
    from shipcrane_drake.viz.plots.run_figures import save_record_figures, save_run_figures
    from shipcrane_drake.studies.run import run_study

    scenario = load_scenario("resolution")
    scenario.duration_s = 4.0
    run = run_study(scenario)
    paths = save_run_figures(run, tmp_path)
    names = {p.name for p in paths}
    assert names == {"path_3d.png", "translational_error.png", "orientation_error.png", "joint_positions.png",
                     "joint_errors.png", "square_wave.png"}
    for path in paths:
        assert_png(path)
    # the same figures from the folder read back
    write_run(run, tmp_path / "run")
    again = save_record_figures(load_run(tmp_path / "run"))
    assert {p.name for p in again} == names


def test_repeatability_figures_plot_the_metrics_numbers(tmp_path):
    """The repeatability figures show metrics.json's moves and numbers (Table 4.5).

    Two moves: the run ends at the end of the last settling, whose sample is
    logged just before it (within one log period). The metrics count that
    move; the figures once had their own cut-off, dropped it and showed other
    numbers (24 moves and 3.40 mm where metrics.json had 25 and 3.36 mm).
    """
    from shipcrane_drake.report.run_files import load_run, write_run
    from shipcrane_drake.studies.run import run_study
    from shipcrane_drake.viz.plots.run_view import final_offsets, view_of_record, view_of_run
    from shipcrane_drake.viz.plots.study_figures import (
        figure_comparison_final_errors,
        figure_repeatability_final_errors,
        figure_repeatability_scatter,
    )

    scenario = load_scenario("repeatability")
    scenario.repeatability.count = 2
    run = run_study(scenario)
    write_run(run, tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    finals = metrics["final_errors_m"]
    assert len(finals) == 2
    numbers = (f"{len(finals)} moves, max {1000 * metrics['max_final_error_m']:.2f} mm, "
               f"mean {1000 * metrics['mean_final_error_m']:.2f} mm")
    for view in (view_of_run(run), view_of_record(load_run(tmp_path))):
        names, offsets = final_offsets(view)
        assert names == ["1", "2"]
        np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), finals, rtol=1e-9)
        assert numbers in figure_repeatability_scatter(view)._suptitle.get_text()
        for figure in (figure_repeatability_final_errors(view), figure_comparison_final_errors([("a", view)], "s")):
            axes = figure.axes[0]
            assert [bar.get_height() for bar in axes.patches] == [1000 * f for f in finals]
            mean = f"mean {1000 * metrics['mean_final_error_m']:.2f} mm"
            assert any(mean in text.get_text() for text in axes.get_legend().get_texts())


def _metrics(variant, peak, mean, **switches):
    m = {"variant": variant, "peak_translational_error_m": peak, "mean_translational_error_m": mean,
         "peak_orientation_error_deg": 0.5, "friction_compensation": True, "plant_friction": True,
         "ship_motion": True, "ship_compensation": True, "meets_targets": peak < 0.025, "segments": []}
    m.update(switches)
    return {"metrics": m}


def test_findings_are_measured_from_the_numbers():
    scenario = load_scenario("ship-motion")
    results = {
        "compensated": _metrics("compensated", 0.015, 0.004),
        "uncompensated": _metrics("uncompensated", 0.045, 0.010, ship_compensation=False),
        "no-ship-motion": _metrics("no-ship-motion", 0.015, 0.004, ship_motion=False),
    }
    findings = {f["finding"]: f for f in measure_findings(scenario, results, {})}
    unc = findings["uncompensated ship motion vs no ship motion"]
    assert unc["numbers"]["peak_ratio"] == pytest.approx(3.0)
    assert unc["reproduced"] is False  # 3x is not "nearly doubled": said so, with the number
    assert "3.00x" in unc["ours"]
    assert findings["compensated ship motion vs no ship motion"]["reproduced"] is True


def test_document_renders_markdown_and_escaped_html():
    doc = Document()
    doc.heading(1, "Title <x>")
    doc.table(["a", "b"], [["1 | 2", "**bold**"]])
    doc.image("s/v/fig.png", "caption")
    assert "| 1 \\| 2 | **bold** |" in doc.markdown()
    page = doc.html("t")
    assert "Title &lt;x&gt;" in page and "<strong>bold</strong>" in page and 'src="s/v/fig.png"' in page


def test_the_eta_is_the_simulated_time_left_at_the_rate_so_far():
    import io

    from shipcrane_drake.report.jobs import Job
    from shipcrane_drake.engine.progress import ETA_AFTER_S
    from shipcrane_drake.report.progress import ReportProgress

    jobs = [Job(i, "s", f"v{i}", Path("."), estimate_s=s) for i, s in enumerate((100.0, 100.0, 50.0))]
    display = ReportProgress(len(jobs), io.StringIO(), planned_s={j.id: j.estimate_s for j in jobs})
    start = display.start
    assert display.eta_s(now=start + ETA_AFTER_S / 2) is None  # no rate yet
    display.started(jobs[0])
    display.started(jobs[1])
    display.progress(0, 100.0, 100.0)
    display.progress(1, 25.0, 100.0)
    display.finished(jobs[0], "done", True)  # 100 s done, 25 s of job 1 running: 125 of 250 s
    # 2 workers at 125 / (50 x 2) = 1.25 simulated s per s each: job 1's 75 s take 60 s, job 2 (50 s)
    # runs meanwhile on the free worker in 40 s; the whole pool's rate would say 50 s
    assert display.eta_s(now=start + 50.0) == pytest.approx(60.0)


def test_the_eta_counts_the_tail_where_one_long_run_is_left_on_one_worker():
    import io

    from shipcrane_drake.report.jobs import Job
    from shipcrane_drake.report.progress import ReportProgress

    jobs = [Job(i, "s", f"v{i}", Path("."), estimate_s=s) for i, s in enumerate((100.0, 10.0))]
    display = ReportProgress(len(jobs), io.StringIO(), planned_s={j.id: j.estimate_s for j in jobs})
    display.started(jobs[0])
    display.started(jobs[1])
    display.progress(0, 10.0, 100.0)
    display.finished(jobs[1], "done", True)
    # 20 simulated s in 20 s on 2 workers: 0.5 s per s each, so job 0's last 90 s take 180 s on its worker
    # while the other idles; the pool's rate (1 s per s) would say 90 s
    assert display.eta_s(now=display.start + 20.0) == pytest.approx(180.0)


def test_list_shows_each_study_s_simulated_time():
    from shipcrane_drake.cli.run import list_scenarios

    lines = {line.split()[0]: line for line in list_scenarios().splitlines()}
    # Sec. 4.3.1: 2 + (8 + 2) + (8 + 2) + 4 + (4 + 2) + (5 + 4) s; Sec. 4.3.2: 7 + 26 + 10 + 6 + 7 s.
    assert " 41 s " in lines["heavy-payload"] and " 56 s " in lines["light-payload"]
    # The uncompensated repeatability run repeats the first 15 of the 25 moves (Sec. 4.3.4).
    assert "no-friction-compensation 99 s" in lines["repeatability"]


# --------------------------------------------------------------------------
# The report reads like a paper (issue 18, item 11)
# --------------------------------------------------------------------------
THESIS_ORDER = ["heavy-payload", "light-payload", "resolution", "repeatability", "ship-motion",
                "friction-extraction", "medium-payload"]


def test_studies_follow_the_thesis_order_with_the_medium_payload_after_chapter_4(tmp_path):
    """Sec. 4.3.1 ... 4.3.6, then the medium payload (Sec. 2.4.2: ours, after Chapter 4), in
    the job plan and so in the main page's list of study pages, each page written."""
    from shipcrane_drake.report.jobs import plan
    from shipcrane_drake.report.report import write_pages

    jobs = plan(tmp_path, None)
    names = list(dict.fromkeys(job.scenario for job in jobs))
    assert names == THESIS_ORDER
    assert [load_scenario(n).study for n in names] == [
        "Sec. 4.3.1", "Sec. 4.3.2", "Sec. 4.3.3", "Sec. 4.3.4", "Sec. 4.3.5", "Sec. 4.3.6", "Sec. 2.4.2"]
    summary = {"generated": "now", "software": "-", "jobs": [], "workers": 1, "wall_time_s": 0.0,
               "interrupted": False, "summary_table": [], "findings": []}
    sections = [(load_scenario(n), [], {}, {}, [], None, [], None, None) for n in names]  # as run_report, in order
    markdown = write_pages(summary, sections, [], tmp_path, quick=False).markdown()
    positions = [markdown.index(f"- [{load_scenario(n).study} {n}:") for n in names]
    assert positions == sorted(positions)
    for n in names:
        page = (tmp_path / f"study-{n}.md").read_text()
        assert page.startswith(f"# {load_scenario(n).study} {n}:")
        assert f"(study-{n}.md)" in markdown


def test_the_report_has_contents_linked_to_every_study_section(quick_report):
    out, _ = quick_report
    page = (out / "report.html").read_text()
    nav = re.search(r'<nav class="toc"[^>]*>(.*?)</nav>', page, re.S)
    assert nav, "no table of contents"
    links = re.findall(r'<a href="#([^"]+)">', nav.group(1))
    sections = [a for a in re.findall(r'<h2 id="([^"]+)">', page) if a != "contents"]  # not the nav's own
    assert sections and links == sections
    assert page.index('<h2 id="verdict">') < page.index("<nav") < page.index('<h2 id="summary">')
    study = (out / "study-resolution.html").read_text()
    assert '<a href="study-resolution.html">' in page and re.search(r'<nav class="toc"', study)
    markdown = (out / "report.md").read_text()
    assert "## Contents" in markdown
    headings = re.findall(r"^## (.+)$", markdown, re.M)
    for heading in headings:
        if heading != "Contents":
            assert f"- [{heading}](#" in markdown, heading


def test_pass_and_fail_are_words_and_coloured_in_html(quick_report):
    from shipcrane_drake.report.document import fmt_pass

    doc = Document()
    doc.table(["segment", "pass"], [["A-B", fmt_pass(True)], ["B-C", fmt_pass(False)], ["C-D", fmt_pass(None)]])
    doc.para("finding -> **NOT reproduced**")
    markdown, page = doc.markdown(), doc.html("t")
    assert "| A-B | pass |" in markdown and "| B-C | **FAIL** |" in markdown  # words, for print
    assert '<td class="pass">pass</td>' in page
    assert '<td class="fail"><strong class="fail">FAIL</strong></td>' in page
    assert "<td>-</td>" in page and '<strong class="fail">NOT reproduced</strong>' in page
    assert "td.pass" in page and "td.fail" in page  # their colours
    out, _ = quick_report
    report = (out / "report.html").read_text()
    assert re.search(r'<td class="(pass|fail)">', report)


def test_every_point_of_the_heavy_path_is_labelled():
    """A to F on the heavy task's 3D path (Fig. 4.2), E too: the move D-E is two segments
    ('D-E lateral', 'D-E raise'), and E ends the second. The data the figure draws."""
    from shipcrane_drake.studies.metrics import segment_windows
    from shipcrane_drake.viz.plots.run_figures import path_point_labels

    scenario = load_scenario("heavy-payload")
    windows = segment_windows(scenario.diagram_config(scenario.variants[0]))
    assert [w[0] for w in windows] == ["A-B", "B-C", "C-D", "D-E lateral", "D-E raise", "E-F"]
    segments = [{"name": name, "start_s": start, "end_s": end} for name, start, end in windows]
    t = np.linspace(0.0, windows[-1][2], 2001)
    commanded = np.c_[t, np.sin(t), 0.1 * t]  # distinct points: none merge
    labels = [", ".join(names) for _, names, _ in path_point_labels(t, commanded, segments)]
    assert labels == ["A", "B", "C", "D", "E", "F"]


def test_log_axes_are_ticked_with_plain_numbers():
    from shipcrane_drake.viz.plots.figure_parts import new_figure, plain_log_ticks

    axes = new_figure().add_subplot()
    axes.set_yscale("log")
    plain_log_ticks(axes.yaxis)
    major, minor = axes.yaxis.get_major_formatter(), axes.yaxis.get_minor_formatter()
    assert [major(v) for v in (0.01, 0.1, 1.0, 10.0, 100.0)] == ["0.01", "0.1", "1", "10", "100"]
    assert [minor(v) for v in (0.2, 5.0)] == ["0.2", "5"]


def test_error_figure_legends_sit_outside_the_axes():
    """The legend of the error figures is right of the axes: the target line along the top
    of the translational error figure is never under it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from shipcrane_drake.viz.plots.figure_parts import finish_time_axes, new_figure

    fig = new_figure()
    axes = fig.add_subplot()
    axes.plot([0, 1], [1, 1], label="target")
    finish_time_axes(axes, 0, 1, "error")
    FigureCanvasAgg(fig).draw()
    legend_box = axes.get_legend().get_window_extent()
    assert legend_box.x0 >= axes.get_window_extent().x1


# --------------------------------------------------------------------------
# The pages (tests/test_report_pages.py has the rest), on the same quick report
# --------------------------------------------------------------------------
def _local_links(markdown: str) -> list[str]:
    return [link for link in re.findall(r"\]\(([^)\s]+)\)", markdown) if "://" not in link]


def test_quick_report_pages(quick_report):
    out, _ = quick_report
    main = (out / "report.md").read_text()
    assert main.index("## Verdict") < main.index("## Summary") < main.index("## How to read this")
    assert len(main.splitlines()) < 250
    summary = json.loads((out / "summary.json").read_text())
    assert summary["schema_version"] == 2
    judged = [r for r in summary["summary_table"] if r["pass"] is not None]
    verdict = summary["verdict"]
    assert verdict["targets_judged"] == len(judged)
    assert verdict["targets_held"] == sum(bool(r["pass"]) for r in judged)
    assert f"**{verdict['targets_held']} of {verdict['targets_judged']} targets hold" in main
    for page in ["report.md", "study-resolution.md", "gains.md"]:
        text = (out / page).read_text()
        for link in _local_links(text):
            target = link.split("#")[0]
            assert (out / target).exists(), f"{page}: {link}"
    # each gain set and its loop analysis once, on the gains page
    pages = {p.name: p.read_text() for p in out.glob("*.md")}
    assert sum(text.count("| joint | J (kg m^2; joint 3: kg) |") for text in pages.values()) == 1
    assert "[gain set 1](gains.md#gain-set-1" in pages["study-resolution.md"]
    assert "| joint | Kp |" not in pages["study-resolution.md"]
    html = (out / "study-resolution.html").read_text()
    assert '<nav class="toc"' in html and 'href="report.html"' in html


def test_summary_values_equal_the_runs_metrics(quick_report):
    """Each judged row's numbers, recomputed from the run's own segments: the peak over the
    segments the target judges, and meets = every one of them within it."""
    summary = json.loads((quick_report[0] / "summary.json").read_text())
    metrics = {(j["scenario"], j["variant"]): j["metrics"] for j in summary["jobs"]}
    from shipcrane_drake.scenarios.scenario import load_scenario

    checked = 0
    for row in summary["summary_table"]:
        if not row["target_key"] or row["target_key"] in ("repeatability_mean", "friction_extraction"):
            continue
        scenario = load_scenario(row["scenario"])
        m = metrics[(row["scenario"], scenario.variants[0].name)]
        group = next(g for g in scenario.segment_targets if g.target == row["target_key"])
        segments = [s for s in m["segments"] if s["name"] in group.segments]
        value = {v["quantity"]: v for v in row["values"]}
        translational = value["peak_translational_error"]
        assert translational["value"] == max(s["peak_translational_error_m"] for s in segments)
        assert translational["unit"] == "m"
        assert value["peak_orientation_error"]["value"] == max(s["peak_orientation_error_deg"] for s in segments)
        if row["pass"] is not None:
            assert translational["meets"] == all(s["peak_translational_error_m"] <= translational["target"]
                                                 for s in segments)
        checked += 1
    assert checked
