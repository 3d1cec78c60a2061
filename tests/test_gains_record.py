"""Which gains ran (issue 18, item 8): metrics.json's "gains" and the report's loop analysis.

``gains.selection.select_gains`` names the source of every gain choice
(Table B.1/B.2, the gain schedule's design, a gain file, custom) and gives
the gains the diagram builds its PID from; a run records the table that ran,
its units, source and design in metrics.json without loading python-control;
the report shows, per study, the source and the loop analysis of those gains
at the start pose (damping, -3 dB bandwidth, margins: ``gains analyse``'s).
"""

import json
import math
import subprocess
import sys
import textwrap

import pytest

from shipcrane_drake.config.diagram_config import DiagramConfig, PidGains
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS
from shipcrane_drake.gains.loop_analysis import analyse_gains
from shipcrane_drake.gains.selection import joint_gains_of_record, same_gains, select_gains
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.findings import gains_summary
from shipcrane_drake.report.gains_page import gain_sets, write_gain_set
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

MEDIUM = load_scenario("medium-payload").diagram.custom_payload  # 700 kg, heavy shape
CHOICES = {
    "table B.1": (dict(gains="heavy"), "Table B.1"),
    "table B.2": (dict(gains="light", payload="heavy"), "Table B.2"),
    "auto at the heavy payload": (dict(gains="auto", payload="heavy"), "Table B.1"),
    "auto at the light payload": (dict(gains="auto", payload="light"), "Table B.2"),
    "auto at 700 kg": (dict(gains="auto", custom_payload=MEDIUM), "designed (gains: auto)"),
    "bundled gain file": (dict(gains="file", gain_file="medium-700kg.yaml", custom_payload=MEDIUM),
                          "file: shipcrane_drake/data/gains/medium-700kg.yaml"),
    "custom": (dict(gains="custom", custom_gains=PidGains(kp=[1.0] * 6, ki=[2.0] * 6, kd1=[3.0] * 6, kd2=[4.0] * 6)),
               "custom"),
}


def _select(config: DiagramConfig):
    return select_gains(ARM, config.gains, resolve_payload(ARM, config.payload_choice()), config.custom_gains, config.gain_file)


@pytest.mark.parametrize("case", sorted(CHOICES))
def test_every_gain_choice_names_its_source_and_is_what_the_diagram_runs(case):
    fields, source = CHOICES[case]
    config = DiagramConfig(**fields)
    selection = _select(config)
    assert selection.source == source and selection.choice == config.gains
    _, handles = build_diagram(config, logging=False)
    assert same_gains(selection.gains, handles.gains)
    record = json.loads(json.dumps(selection.record(handles.gains)))  # what metrics.json holds
    for name in (*GAIN_FIELDS, "integral_limits"):
        assert record[name] == getattr(handles.gains, name).tolist() and len(record[name]) == 6
        assert record["units"][name]
    assert record["joints"] == [1, 2, 3, 4, 5, 6]
    assert same_gains(joint_gains_of_record(record), handles.gains)  # the report reads back what ran
    assert record["integral_limits_source"] == ("Table B.3" if config.gains != "file" else source)


def test_auto_records_the_schedules_design_parameters():
    record = _select(DiagramConfig(gains="auto", custom_payload=MEDIUM)).record()
    design = record["design"]
    assert design["payload"] == "medium" and design["payload_mass_kg"] == 700.0 and design["pose"] == "A"
    assert design["tuned_table"] is None and 0 < design["weight"] < 1
    assert "Table B.2" in design["weight_meaning"] and "Table B.1" in design["weight_meaning"]
    for name in ("inertia", "zeta", "natural_frequency_rad_s", "pole_ratio", "kd1_time_s"):
        assert len(design[name]) == 6 and name in design["units"]
    assert all(0.68 < z < 0.72 for z in design["zeta"])  # between the tables' (docs/model.md "Gain design")
    # At a tuned payload the schedule is the table itself; the parameters are the ones it implies.
    tuned = _select(DiagramConfig(gains="auto", payload="heavy")).record()["design"]
    assert tuned["tuned_table"] == "Table B.1" and tuned["weight"] == 1.0
    gain_file = _select(DiagramConfig(gains="file", gain_file="medium-700kg.yaml")).record()["design"]
    assert gain_file["resonance_hz"] == [7.5] * 6 and gain_file["zeta"] == 0.7 and gain_file["payload_mass_kg"] == 700


def test_a_user_gain_file_is_recorded_by_its_absolute_path(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\n" + "".join(f"{k}: [1, 1, 1, 1, 1, 1]\n" for k in GAIN_FIELDS))
    selection = select_gains(ARM, "file", gain_file=str(path))
    assert selection.source == f"file: {path.resolve()}"
    assert selection.integral_limits_source == "Table B.3" and selection.design["name"] == "mine"


SHORT = textwrap.dedent("""\
    name: short-700kg
    diagram:
      custom_payload: {name: crate, mass_kg: 700.0, com_m: [0.0, 0.2, 0.0], inertia_kgm2: {ixx: 60.0, iyy: 60.0, izz: 20.0}}
      gains: auto
      commands:
        - {name: side, mode: cartesian, duration_s: 1.0, settle_s: 0.5, translation_m: [0.0, 0.02, 0.0]}
    segment_targets:
      - {target: light_all, segments: [side]}
    """)


def test_metrics_json_records_the_gains_that_ran_without_python_control(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    out = tmp_path / "out"
    code = textwrap.dedent(f"""\
        import sys
        from shipcrane_drake.cli.main import main
        code = main(["run", {str(path)!r}, "--out", {str(out)!r}, "--no-plots"])
        print("python-control loaded:", "control" in sys.modules)
        sys.exit(code)
        """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert "python-control loaded: False" in result.stdout
    assert "gains: designed (gains: auto) (diagram.gains: auto; metrics.json 'gains')" in result.stdout
    gains = json.loads((out / "metrics.json").read_text())["gains"]
    assert gains["source"] == "designed (gains: auto)" and gains["choice"] == "auto"
    assert gains["design"]["payload"] == "crate" and gains["design"]["payload_mass_kg"] == 700.0
    assert gains["description"].startswith("gain schedule for 700 kg")


def test_the_report_shows_the_gains_and_their_loop_analysis_at_the_start_pose():
    scenario = load_scenario("heavy-payload")
    config = scenario.diagram_config(scenario.variants[0])
    record = _select(config).record()
    results = {v.name: {"metrics": {"gains": record}} for v in scenario.variants}
    summary = gains_summary(scenario, results)
    assert summary["source"] == "Table B.1" and summary["pose"] == "A" and summary["others"] == []
    expected = analyse_gains(ARM, "heavy", ARM.pose("A"), joint_gains_of_record(record))
    for row, joint in zip(summary["joints"], expected.joints):
        for key, variant in (("design", joint.design), ("implemented", joint.implemented)):
            assert row["models"][key]["zeta"] == variant.zeta
            assert row["models"][key]["bandwidth_rad_s"] == variant.bandwidth_rad_s
            assert row["models"][key]["phase_margin_deg"] == variant.phase_margin_deg
            assert row["models"][key]["gain_margin_lower"] == variant.gain_margin_lower
    # Table B.1 at pose A (tests/test_gains.py, docs/model.md): zeta 0.69-0.71, margins 82-85 deg with F = s.
    assert all(0.69 <= j["models"]["design"]["zeta"] <= 0.71 for j in summary["joints"])
    assert all(81 <= j["models"]["design"]["phase_margin_deg"] <= 86 for j in summary["joints"])
    assert all(math.isinf(j["models"]["design"]["gain_margin_upper"]) for j in summary["joints"])

    doc = Document()
    (gain_set,) = gain_sets({"heavy-payload": summary, "repeat": summary})  # the same gains: one set
    assert gain_set.scenarios == ["heavy-payload", "repeat"]
    write_gain_set(doc, gain_set, {"heavy-payload": "Sec. 4.3.1 heavy-payload"})
    markdown = doc.markdown()
    assert "## Gain set 1: Table B.1, heavy" in markdown
    assert "**Table B.1** (`diagram.gains: auto`; Table B.1 (heavy)). Used by: [Sec. 4.3.1 heavy-payload]" in markdown
    assert "| joint | Kp | KI | KD1 | KD2 | S (Eq. 2.12) |" in markdown and "| 1 | 210000 | 200000 | 40000 | 110000 | 3000 |" in markdown
    assert "| joint | J (kg m^2; joint 3: kg) | loop model | damping zeta | -3 dB bandwidth (rad/s) | GM+ | GM- | phase margin |" in markdown
    first = summary["joints"][0]["models"]["design"]
    assert f"| {first['zeta']:.3f} | {first['bandwidth_rad_s']:.2f} | inf |" in markdown

    # A variant that ran other gains is named.
    other = dict(record, kp=[1.0] * 6)
    results["frictionless"] = {"metrics": {"gains": other}}
    assert gains_summary(scenario, results)["others"] == ["frictionless"]
