"""The report as pages: the verdict first, each gain set once, links that resolve, numbers beside the text."""

from pathlib import Path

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


def test_a_finding_missed_for_a_targets_reason_shares_its_line():
    rows = [_row("repeatability", "repeatability_mean", False)]
    findings = [_finding("repeatability", "repeatability with compensation", False)]
    verdict = compute_verdict(rows, findings, {})
    (miss,) = verdict.misses
    assert miss.kind == "target" and 'so is the finding "repeatability with compensation"' in miss.what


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
    assert "cleared the target by 0.22 cm, we miss it by 0.14 cm" in heavy.why
    assert "peaks at 1.29 cm" in heavy.why and "give 2.41-2.63 cm (24 of 24 reproduce" in heavy.why
    assert "No measured cause" in unknown.why  # never a made-up reason
    assert "peaks at 0.92 deg" in orientation.why and "give 1.93-3.78 deg (0 of 24" in orientation.why
    assert orientation.what == "heavy-payload, orientation error: ours peak 2.34 deg"
    assert "(page:study-heavy-payload#Findings)" in orientation.link


def test_overwrite_removes_the_pages_it_wrote_and_keeps_a_users_file(tmp_path):
    from shipcrane_drake.report.outputs import remove_report_outputs

    for name in ("report.md", "study-heavy-payload.md", "study-heavy-payload.html", "gains.html",
                 "beyond-model-based.md", "my-notes.md"):
        (tmp_path / name).write_text("x")
    removed = {p.name for p in remove_report_outputs(tmp_path, [])}
    assert removed == {"report.md", "study-heavy-payload.md", "study-heavy-payload.html", "gains.html",
                       "beyond-model-based.md"}
    assert [p.name for p in Path(tmp_path).iterdir()] == ["my-notes.md"]
