"""The report as pages: the verdict first, each gain set once, links that resolve, numbers beside the text."""

import json
import re
from pathlib import Path

import pytest

from shipcrane_drake.report.document import Document, github_anchor, html_anchor
from shipcrane_drake.report.verdict import compute_verdict


def test_page_links_point_within_each_rendering():
    doc = Document()
    doc.para("see [the findings](page:study-heavy-payload#Findings) and [the gains](page:gains)")
    assert "(study-heavy-payload.md#findings)" in doc.markdown() and "(gains.md)" in doc.markdown()
    page = doc.html("t")
    assert 'href="study-heavy-payload.html#findings"' in page and 'href="gains.html"' in page
    heading = "Gain set 1: Table B.1, heavy (1361 kg) at pose A"
    doc = Document()
    doc.para(f"[set](page:gains#{heading})")
    assert f"gains.md#{github_anchor(heading)}" in doc.markdown()
    assert f'gains.html#{html_anchor(heading)}"' in doc.html("t")


def test_details_fold_a_long_table_in_html_only():
    doc = Document()
    doc.details("Per move: 3 moves", ["move", "error"], [["1", "a"], ["2", "b"], ["3", "c"]])
    assert "Per move: 3 moves:\n\n| move | error |" in doc.markdown()
    page = doc.html("t")
    assert "<details><summary>Per move: 3 moves</summary><table>" in page and page.count("<tr>") == 4


def _row(scenario, key, passed, value=None, target=None, thesis=None):
    values = [] if value is None else [
        {"quantity": "peak_translational_error", "value": value, "unit": "m", "target": target, "meets": passed},
        {"quantity": "thesis_peak_translational_error", "value": thesis, "unit": "m", "target": None, "meets": None}]
    return {"study": f"Sec. x {scenario}", "scenario": scenario, "measure": "motions A-E", "target": "2.50 cm",
            "ours": "2.64 cm, 2.34 deg", "pass": passed, "target_key": key, "values": values}


def _finding(study, name, reproduced, ours="peak 2.34 deg; more"):
    return {"study": study, "finding": name, "thesis": "t", "ours": ours, "criterion": "c",
            "reproduced": reproduced, "verdict": "v", "numbers": {}, "values": []}


def test_the_verdict_counts_and_explains_each_miss():
    rows = [_row("heavy-payload", "heavy_a_to_e", False, 0.0264, 0.025, 0.0228),
            _row("heavy-payload", "heavy_insertion", True), _row("light-payload", None, None),
            _row("resolution", "unknown_target", False)]
    findings = [_finding("heavy-payload", "orientation error", False), _finding("a", "b", True),
                _finding("c", "d", None), _finding("e", "f", True)]
    context = {"sensitivity": {"heavy_peak": {"low": 0.0241, "high": 0.0263, "reproducing": 24, "n": 24},
                               "heavy_orientation": {"low": 1.93, "high": 3.78, "reproducing": 0, "n": 24}},
               "model_based": {"heavy-payload": {"rows": [{"name": "all", "peak_m": (0.0264, 0.0129),
                                                           "orientation_deg": (2.34, 0.92)}]}}}
    verdict = compute_verdict(rows, findings, context)
    assert (verdict.targets_judged, verdict.targets_held) == (3, 1)
    assert (verdict.findings_judged, verdict.findings_reproduced, verdict.findings_not_judged) == (3, 2, 1)
    assert [m.kind for m in verdict.misses] == ["target", "target", "finding"]
    heavy, unknown, orientation = verdict.misses
    # the heavy peak's two verdicts, explained with its own numbers: 2.50 - 2.28 and 2.64 - 2.50
    assert "cleared the 2.50 cm target by 0.22 cm, we miss it by 0.14 cm" in heavy.why
    assert "peaks at 1.29 cm" in heavy.why and "2.41 cm-2.63 cm (24 of 24 readings" in heavy.why
    assert "No measured cause" in unknown.why  # never a made-up reason
    assert "peaks at 0.92 deg" in orientation.why and "1.93 deg-3.78 deg (0 of 24" in orientation.why
    assert orientation.what == "heavy-payload, orientation error: ours peak 2.34 deg"
    assert "(page:study-heavy-payload#Findings)" in orientation.link


@pytest.fixture(scope="module")
def quick_pages(tmp_path_factory):
    from shipcrane_drake.report.report import run_report

    out = tmp_path_factory.mktemp("pages")
    assert run_report(out, jobs=2, quick=True, studies=["resolution"], replays=False) == 0
    return out


def _local_links(markdown: str) -> list[str]:
    return [link for link in re.findall(r"\]\(([^)\s]+)\)", markdown) if "://" not in link]


def test_quick_report_pages(quick_pages):
    out = quick_pages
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
    assert "Gain set 1" in pages["study-resolution.md"] and "| joint | Kp |" not in pages["study-resolution.md"]
    html = (out / "study-resolution.html").read_text()
    assert '<nav class="toc"' in html and 'href="report.html"' in html


def test_summary_values_equal_the_runs_metrics(quick_pages):
    """Each judged row's numbers, recomputed from the run's own segments: the peak over the
    segments the target judges, and meets = every one of them within it."""
    summary = json.loads((quick_pages / "summary.json").read_text())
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


def test_overwrite_removes_the_pages_it_wrote_and_keeps_a_users_file(tmp_path):
    from shipcrane_drake.report.outputs import remove_report_outputs

    for name in ("report.md", "study-heavy-payload.md", "study-heavy-payload.html", "gains.html",
                 "beyond-model-based.md", "my-notes.md"):
        (tmp_path / name).write_text("x")
    removed = {p.name for p in remove_report_outputs(tmp_path, [])}
    assert removed == {"report.md", "study-heavy-payload.md", "study-heavy-payload.html", "gains.html",
                       "beyond-model-based.md"}
    assert [p.name for p in Path(tmp_path).iterdir()] == ["my-notes.md"]
