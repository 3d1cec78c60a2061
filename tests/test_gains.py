"""Joint gains, loop analysis and gain design (Sec. 2.4.2-2.4.4, 3.5.2; gains/).

Checks the joint-gains type (Tables B.1-B.3, Eq. 2.11-2.12), the thesis's
statements about Table B.1 at pose A with the heavy payload, the issue's hand
check of the margins, the design rule against Tables B.1 and B.2, the gain
schedule, gain files, the CLI and the 700 kg scenario on the light task
(Table 4.3).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from shipcrane_drake.scenarios.checks import scenario_problems

from shipcrane_drake.checks.config_checks import validate_config
from scipy.optimize import brentq

from shipcrane_drake.gains import design as gd
from shipcrane_drake.gains import files as gf
from shipcrane_drake.gains import loop_analysis as la
from shipcrane_drake.gains import schedule as gs
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS, JointGains, table_gains
from shipcrane_drake.cli.main import main
from shipcrane_drake.config.diagram_config import DiagramConfig, PidGains
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.model.parameters import NUM_JOINTS
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


@pytest.fixture(scope="module")
def pose_a():
    return ARM.pose("A")


@pytest.fixture(scope="module")
def heavy_b1(pose_a):
    return la.analyse_gains(ARM, "heavy", pose_a, table_gains(ARM, "heavy"), pose_label="A")


def _tuned(name):
    return next(p for p in gs.tuned_designs(ARM) if p[1] == name)


# --------------------------------------------------------------------------
# The joint-gains type: Tables B.1-B.3, custom gains and gain files into one type
# --------------------------------------------------------------------------
def test_tables_b1_b2_load_with_table_b3_limits():
    ctrl = ARM.controller
    for name, table in (("heavy", "Table B.1"), ("light", "Table B.2")):
        gains = table_gains(ARM, name)
        assert isinstance(gains, JointGains) and gains.source == f"{table} ({name})"
        for f in GAIN_FIELDS:
            np.testing.assert_array_equal(getattr(gains, f), getattr(ctrl.gain_set(name), f))
            assert getattr(gains, f).dtype == float and getattr(gains, f).shape == (NUM_JOINTS,)
        np.testing.assert_array_equal(gains.integral_limits, [3000, 3000, 1000, 500, 500, 100])  # Table B.3
    assert table_gains(ARM, "heavy").joint(2) == (66500.0, 66000.0, 13000.0, 34000.0)  # joint 3, Table B.1


def test_joint_gains_are_read_only_copies_of_six_values():
    kp = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    gains = JointGains(kp, kp, kp, kp, [math.inf] * 6)
    kp[0] = 99.0
    assert gains.kp[0] == 1.0 and gains.integral_limits[0] == math.inf
    with pytest.raises(ValueError):
        gains.kp[0] = 2.0
    with pytest.raises(ValueError, match="^kd2: expected 6 values"):
        JointGains(kp, kp, kp, kp[:5], kp)


def test_custom_gains_and_gain_files_convert_into_joint_gains(tmp_path):
    custom = PidGains(kp=[1.0] * 6, ki=[2.0] * 6, kd1=[3.0] * 6, kd2=[4.0] * 6)
    gains = custom.joint_gains(ARM)
    assert isinstance(gains, JointGains)
    np.testing.assert_array_equal(gains.kd2, [4.0] * 6)
    np.testing.assert_array_equal(gains.integral_limits, ARM.controller.integral_limits.values)
    path = tmp_path / "g.yaml"
    path.write_text("name: mine\nkp: [1, 1, 1, 1, 1, 1]\nki: [0, 0, 0, 0, 0, 0]\nkd1: [0, 0, 0, 0, 0, 0]\n"
                    "kd2: [1, 1, 1, 1, 1, 1]\nintegral_limits: [.inf, 1, 1, 1, 1, 1]\n")
    loaded = gf.load_gain_file(ARM, path)
    assert isinstance(loaded, JointGains) and loaded.source == "mine"
    np.testing.assert_array_equal(loaded.integral_limits, [math.inf, 1, 1, 1, 1, 1])
    assert custom.validate() == [] and PidGains(kp=[0.0] * 6, ki=[0.0] * 6, kd1=[0.0] * 6, kd2=[0.0] * 6
                                                ).validate() == ["custom_gains.kp: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0] "
                                                                 "must be > 0 for every joint"]


# --------------------------------------------------------------------------
# Table B.1 at pose A: the thesis's statements (Sec. 2.4.3, 3.5.2)
# --------------------------------------------------------------------------
def test_effective_inertias_at_pose_a_are_the_mass_matrix_diagonal(heavy_b1):
    inertia = [j.inertia for j in heavy_b1.joints]
    np.testing.assert_allclose(inertia, [6821, 5185, 2023, 1266, 1038, 208], rtol=2e-3)


def test_table_b1_damping_infinite_gain_margin_and_phase_margins(heavy_b1):
    """Sec. 2.4.3: zeta ~0.7, "infinite gain margin and phase margins of 80-120 degrees"."""
    for joint in heavy_b1.joints:
        for variant in joint.variants.values():
            assert variant.stable, (joint.joint, variant.name)
            assert 0.68 < variant.zeta < 0.72, (joint.joint, variant.name, variant.zeta)
            assert math.isinf(variant.gain_margin_upper), (joint.joint, variant.name)
        # The thesis's margins hold for F(s) = s (81.7-84.5 deg), not with the filter (73-74 deg).
        assert 81.0 < joint.variants["no filter"].phase_margin_deg < 85.0, joint.joint
        assert 80.0 <= joint.variants["no filter"].phase_margin_deg <= 120.0
        assert 72.5 < joint.variants["filter"].phase_margin_deg < 74.5, joint.joint
        # -3 dB bandwidth ~3.1 rad/s (docs/model.md, pose A)
        assert 3.0 < joint.design.bandwidth_rad_s < 3.3


def test_phase_margins_match_the_issues_hand_check(heavy_b1):
    """L = (Kp + KI/s + KD2 s F(s)/s) / (J s^2), crossover found here independently of python-control."""
    a = ARM.controller.derivative_filter_rad_s
    for joint in heavy_b1.joints:
        kp, ki, _, kd2 = joint.gains
        for name, derivative in (("no filter", lambda s: s), ("filter", lambda s: a * s / (s + a))):
            def loop(w):
                s = 1j * w
                return (kp + ki / s + kd2 * derivative(s)) / (joint.inertia * s**2)

            wc = brentq(lambda w: abs(loop(w)) - 1.0, 1.0, 1000.0)
            pm = 180.0 + math.degrees(np.angle(loop(wc)))
            assert pm == pytest.approx(joint.variants[name].phase_margin_deg, abs=0.05)
            assert wc == pytest.approx(joint.variants[name].crossover_rad_s, rel=1e-4)


def test_lower_gain_margin_is_where_the_conditionally_stable_loop_goes_unstable(heavy_b1):
    for joint in heavy_b1.joints:
        variant = joint.variants["no filter"]
        loop, _ = joint.transfer_functions("no filter")
        num = np.concatenate([[0.0], np.asarray(loop.num[0][0], dtype=float)])
        den = np.asarray(loop.den[0][0], dtype=float)
        g = variant.gain_margin_lower
        assert 0.03 < g < 0.1

        def stable(k):
            return np.all(np.roots(den + k * num).real < 0)

        assert stable(1.05 * g) and not stable(0.95 * g) and stable(50.0)


def test_closed_loop_poles_are_the_roots_of_the_characteristic_polynomial(heavy_b1):
    for joint in heavy_b1.joints:
        kp, ki, _, kd2 = joint.gains
        expected = np.sort_complex(np.roots([joint.inertia, kd2, kp, ki]))
        np.testing.assert_allclose(joint.design.poles, expected, rtol=1e-8)


def test_torque_loop_is_about_ten_times_faster(heavy_b1):
    """Sec. 3.5.2: the torque loops at ~10x the joint loops' bandwidth (Eq. 3.14, Table B.4)."""
    kp, ki = 2.0, 100.0
    gain = 10 ** (-3 / 10)  # |T|^2 at -3 dB
    minus_3db = math.sqrt(ki**2 * (1 - gain) / (gain * (kp + 1) ** 2 - kp**2))
    for joint in heavy_b1.joints[:3]:
        assert joint.torque_loop_pole_rad_s == pytest.approx(ki / (kp + 1))
        assert joint.torque_loop_bandwidth_rad_s == pytest.approx(minus_3db, rel=1e-4)  # 98.8 rad/s
        assert 9.0 < joint.torque_loop_ratio < 12.0
        # With the torque loop in the joint loop the dominant pair hardly moves.
        assert joint.implemented.zeta == pytest.approx(joint.variants["filter"].zeta, abs=0.01)
        assert joint.implemented.bandwidth_rad_s == pytest.approx(joint.design.bandwidth_rad_s, rel=0.03)
    assert all(j.torque_loop_ratio is None for j in heavy_b1.joints[3:])


# --------------------------------------------------------------------------
# The design rule against Tables B.1 and B.2
# --------------------------------------------------------------------------
def _implied_bandwidths(name):
    _, _, inertia, _ = _tuned(name)
    gains = table_gains(ARM, name)
    return [gd.closed_loop_bandwidth(inertia[i], gains.joint(i)) for i in range(NUM_JOINTS)]


def _percent(designed, table):
    return {f: 100 * (getattr(designed, f) / getattr(table, f) - 1) for f in GAIN_FIELDS}


@pytest.fixture(scope="module")
def designed_heavy():
    return gd.design_gains(ARM, "heavy", bandwidth_rad_s=_implied_bandwidths("heavy"))


@pytest.fixture(scope="module")
def designed_light():
    return gd.design_gains(ARM, "light", bandwidth_rad_s=_implied_bandwidths("light"))


def test_design_meets_its_targets(designed_heavy, pose_a):
    analysis = la.analyse_gains(ARM, "heavy", pose_a, designed_heavy.gains)
    for joint, bandwidth in zip(analysis.joints, designed_heavy.bandwidth_rad_s):
        assert joint.design.zeta == pytest.approx(gd.DEFAULT_ZETA, abs=1e-6)
        assert joint.design.bandwidth_rad_s == pytest.approx(bandwidth, rel=1e-6)
        real = joint.design.poles[np.abs(joint.design.poles.imag) < 1e-9]
        assert -real[0].real == pytest.approx(gd.DEFAULT_POLE_RATIO * joint.design.natural_frequency_rad_s)


def test_design_with_the_filter_places_the_filtered_loop(pose_a):
    design = gd.design_gains(ARM, "heavy", resonance_hz=5.0, derivative_filter=True)
    analysis = la.analyse_gains(ARM, "heavy", pose_a, design.gains)
    for joint in analysis.joints:
        assert joint.variants["filter"].zeta == pytest.approx(0.7, abs=1e-6)
        assert joint.variants["filter"].bandwidth_rad_s == pytest.approx(math.pi, rel=1e-6)


def test_design_reproduces_table_b1(designed_heavy):
    """Joints 1, 3, 5, 6 within 15 % (within 6 %); joints 2 and 4 differ only by their third pole."""
    table = table_gains(ARM, "heavy")
    error = _percent(designed_heavy.gains, table)
    for i in (0, 2, 4, 5):
        for f in GAIN_FIELDS:
            assert abs(error[f][i]) < 15.0, (f, i + 1, error[f][i])
    # Table B.1 puts joint 2's third pole at 12.5 wn and joint 4's at 7.5 wn (not 10):
    # -21 % and +33 % with the default; with the table's own ratio, exact.
    _, _, inertia, implied = _tuned("heavy")
    for i, ratio in ((1, 12.5), (3, 7.5)):
        assert implied[i].pole_ratio == pytest.approx(ratio, abs=0.1)
        assert max(abs(error[f][i]) for f in GAIN_FIELDS) > 15.0
        own = gd.design_joint(inertia[i], designed_heavy.bandwidth_rad_s[i], 0.7, implied[i].pole_ratio,
                              implied[i].kd1_time_s)
        np.testing.assert_allclose(own, table.joint(i), rtol=0.03)


def test_table_b2_shape_follows_the_rule_but_not_its_scale(designed_light):
    """Table B.2: zeta 0.70, KD1 = 0.2 s Kp as the rule; KD2/J is not one ratio at pose A.

    Its third poles lie 15-32 times wn (joint 5: 32), so no single pole ratio
    gives every joint within 15 %; Table B.2 is Table B.1 reshaped (KD2 x0.72-0.79
    in every joint), while the light payload's inertias are 0.19-0.41 of the heavy's.
    """
    _, _, inertia_light, implied = _tuned("light")
    assert all(0.69 < d.zeta < 0.71 for d in implied)
    assert all(0.19 < d.kd1_time_s < 0.22 for d in implied)
    spread = [d.pole_ratio + 2 * d.zeta for d in implied]
    assert max(spread) / min(spread) > 1.15 / 0.85
    error = _percent(designed_light.gains, table_gains(ARM, "light"))
    assert all(-70 < e < -25 for e in error["kd2"])  # the rule's r = 10 is too small for every joint
    heavy, light = table_gains(ARM, "heavy"), table_gains(ARM, "light")
    kd2_ratio = light.kd2 / heavy.kd2
    assert kd2_ratio.min() > 0.7 and kd2_ratio.max() < 0.8
    inertia_ratio = inertia_light / _tuned("heavy")[2]
    assert inertia_ratio.min() < 0.2 and inertia_ratio.max() > 0.4


def test_resonance_model_passes_through_both_tables():
    f0, m0 = gd.resonance_model(ARM)
    for mass, bandwidth in gd._implied_bandwidths(ARM):
        assert gd.default_resonance_hz(ARM, mass) == pytest.approx(10 * bandwidth / (2 * math.pi), rel=1e-9)
    assert 4.5 < gd.default_resonance_hz(ARM, 1360.78) < gd.default_resonance_hz(ARM, 700.0) < gd.default_resonance_hz(ARM, 156.0)
    assert f0 > 0 and m0 > 0


# --------------------------------------------------------------------------
# Gain schedule
# --------------------------------------------------------------------------
def test_schedule_is_exact_at_the_tuned_payloads_and_designed_between(pose_a):
    for name in ("heavy", "light"):
        scheduled, table = gs.scheduled_gains(ARM, name), table_gains(ARM, name)
        for f in GAIN_FIELDS:
            np.testing.assert_array_equal(getattr(scheduled, f), getattr(table, f))
    heavy = la.analyse_gains(ARM, "heavy", pose_a, table_gains(ARM, "heavy"))
    light = la.analyse_gains(ARM, "light", pose_a, table_gains(ARM, "light"))
    for mass in (0.0, 400.0, 700.0, 1200.0):
        payload = gd.design_payload(ARM, mass)
        analysis = la.analyse_gains(ARM, payload if payload is not None else "none", pose_a, gs.scheduled_gains(ARM, mass))
        for j, h, lt in zip(analysis.joints, heavy.joints, light.joints):
            low, high = sorted((h.design.zeta, lt.design.zeta))
            assert low - 1e-9 <= j.design.zeta <= high + 1e-9, (mass, j.joint)
            assert h.design.bandwidth_rad_s * 0.97 < j.design.bandwidth_rad_s < lt.design.bandwidth_rad_s * 1.03
            assert math.isinf(j.design.gain_margin_upper) and j.implemented.stable
    # Below the light payload: the light table's shape at the payload's own (smaller) inertias.
    assert np.all(gs.scheduled_gains(ARM, 0.0).kd2 < table_gains(ARM, "light").kd2)


# --------------------------------------------------------------------------
# Gain files and the configuration
# --------------------------------------------------------------------------
def test_gain_file_round_trip(tmp_path):
    design = gd.design_gains(ARM, 700.0, resonance_hz=[6.0, 6.0, 6.5, 7.0, 7.0, 7.0])
    path = gf.write_gain_file(design, tmp_path / "g.yaml")
    loaded = gf.load_gain_file(ARM, path)
    for f in (*GAIN_FIELDS, "integral_limits"):
        np.testing.assert_allclose(getattr(loaded, f), getattr(design.gains, f), rtol=1e-5)
    assert gf.read_gain_file(path).design.resonance_hz == [6.0, 6.0, 6.5, 7.0, 7.0, 7.0]


def test_bundled_medium_gain_file_is_the_design_of_its_scenario():
    """Regenerate with the command in scenarios/medium-payload.yaml when the design changes."""
    from shipcrane_drake.scenarios.scenario import load_scenario

    scenario = load_scenario("medium-payload")
    design = gd.design_gains(ARM, scenario.diagram.custom_payload, resonance_hz=7.5)
    bundled = gf.load_gain_file(ARM, scenario.diagram.gain_file)
    for f in (*GAIN_FIELDS, "integral_limits"):
        np.testing.assert_allclose(getattr(bundled, f), getattr(design.gains, f), rtol=1e-5)


@pytest.mark.parametrize("text, message", [
    ("kp: [1, 2, 3]\nki: [1, 1, 1, 1, 1, 1]\nkd1: [1, 1, 1, 1, 1, 1]\nkd2: [1, 1, 1, 1, 1, 1]\n",
     "gain_file.kp: 3 values given"),
    ("kp: [1, 1, 1, 1, 1, 1]\nki: [1, 1, 1, 1, 1, 1]\nkd1: [1, 1, 1, 1, 1, 1]\nkd2: [1, 1, 1, 1, 1, -1]\n",
     "gain_file.kd2"),
    ("kp: [1, 1, 1, 1, 1, 1]\ncolour: red\n", "gain_file: "),
])
def test_bad_gain_files_are_explained(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=f"^{message}" if message.startswith("gain_file:") else message):
        gf.read_gain_file(path)
    with pytest.raises(ConfigError, match="gain_file"):
        validate_config(DiagramConfig(gains="file", gain_file=str(path)))


def test_config_gain_file_fields():
    with pytest.raises(ConfigError, match="gain_file: required when gains is 'file'"):
        validate_config(DiagramConfig(gains="file"))
    with pytest.raises(ConfigError, match="set gains: file"):
        validate_config(DiagramConfig(gains="auto", gain_file="medium-700kg.yaml"))
    with pytest.raises(ConfigError, match="gain_file: 'nowhere.yaml' not found"):
        validate_config(DiagramConfig(gains="file", gain_file="nowhere.yaml"))
    validate_config(DiagramConfig(gains="file", gain_file="medium-700kg.yaml"))


def test_design_argument_errors_name_the_field():
    for kwargs, field in (({"zeta": 1.5}, "zeta"), ({"resonance_hz": [1.0, 2.0]}, "resonance_hz"),
                          ({"resonance_hz": -1.0}, "resonance_hz"), ({"pole_ratio": 0}, "pole_ratio"),
                          ({"resonance_hz": 500.0, "derivative_filter": True}, "resonance_hz")):
        with pytest.raises(ValueError, match=f"^{field}: "):
            gd.design_gains(ARM, "heavy", **kwargs)
    with pytest.raises(ValueError, match="^payload"):
        gd.design_gains(ARM, -3.0)


# --------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------
def test_cli_analyse_prints_the_table_and_writes_pngs(tmp_path, capsys):
    assert main(["gains", "analyse", "--payload", "heavy", "--gains", "heavy", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Table B.1" in out and "filter + torque loop" in out and "inf" in out
    # The tracking table (issue 15): joint 5 at C-D's 10 deg/s, the thesis's Eq. 2.12-limited lag 2.33 deg.
    assert "Tracking a smooth ramp" in out and "heavy-payload" in out
    row = next(line for line in out.splitlines() if line.split()[:2] == ["5", "10.00"])
    assert row.split()[7] == "2.3339"
    # The Friedland-Park feed-through table: joint 4's diag M is 7.07x its apparent inertia at pose A.
    assert "Friedland-Park velocity feed-through" in out
    row = next(line for line in out.splitlines() if line.split()[:3] == ["4", "1266.1", "179.0"])
    assert row.split()[3] == "7.07"
    for name in ("open_loop_bode", "closed_loop_bode", "step", "root_locus"):
        with open(tmp_path / f"{name}.png", "rb") as stream:
            assert stream.read(8) == b"\x89PNG\r\n\x1a\n", name


def test_cli_design_writes_a_gain_file_a_scenario_can_name(tmp_path, capsys):
    out_file = tmp_path / "g.yaml"
    assert main(["gains", "design", "--payload", "500", "--resonance-hz", "7", "--zeta", "0.65",
                 "--out", str(out_file)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert gf.read_gain_file(out_file).design.zeta == 0.65
    validate_config(DiagramConfig(gains="file", gain_file=str(out_file)))
    assert main(["gains", "analyse", "--payload", "500", "--pose", "0", "-90", "1.1", "90", "30", "0",
                 "--gains", str(out_file)]) == 0


def test_a_scenarios_gain_file_is_found_beside_it_from_any_working_directory(tmp_path, monkeypatch, capsys):
    from shipcrane_drake.scenarios.scenario import load_scenario

    folder = tmp_path / "study"
    folder.mkdir()
    assert main(["gains", "design", "--payload", "700", "--resonance-hz", "7.5",
                 "--out", str(folder / "mine.yaml")]) == 0
    (folder / "s.yaml").write_text(
        "name: s\ndiagram:\n  payload: light\n  gains: file\n  gain_file: mine.yaml\n"
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    scenario = load_scenario(str(folder / "s.yaml"))
    assert scenario.diagram.gain_file == str((folder / "mine.yaml").resolve())
    assert scenario_problems(scenario) == []
    capsys.readouterr()
    assert main(["validate", str(folder / "s.yaml")]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("argv, option", [
    (["gains", "analyse", "--payload", "-5"], "--payload"),
    (["gains", "analyse", "--payload", "crate"], "--payload"),
    (["gains", "analyse", "--pose", "B"], "--pose"),
    (["gains", "analyse", "--pose", "0", "0", "9", "0", "0", "0"], "--pose"),
    (["gains", "analyse", "--gains", "missing.yaml"], "--gains"),
    (["gains", "design", "--payload", "heavy", "--zeta", "1.5"], "--zeta"),
    (["gains", "design", "--payload", "heavy", "--resonance-hz", "5", "6"], "--resonance-hz"),
])
def test_cli_input_errors_exit_2_naming_the_option(argv, option, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("shipcrane: error: " + option), err
    assert "Traceback" not in err


# --------------------------------------------------------------------------
# A 700 kg payload with designed gains on the light task (Table 4.3)
# --------------------------------------------------------------------------
def test_medium_payload_with_designed_gains_meets_the_light_task_targets():
    from shipcrane_drake.model.parameters import thesis_results
    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.studies.run import run_study

    run = run_study(load_scenario("medium-payload"))
    metrics = run.metrics
    target = thesis_results().targets["light_all"]
    print(f"\n700 kg, designed gains, light task: peak {100 * metrics['peak_translational_error_m']:.2f} cm, "
          f"mean {100 * metrics['mean_translational_error_m']:.2f} cm, "
          f"orientation {metrics['peak_orientation_error_deg']:.2f} deg")
    assert metrics["payload_kg"] == pytest.approx(700.0)
    assert metrics["peak_translational_error_m"] <= target.translational_m
    assert metrics["peak_orientation_error_deg"] <= target.orientation_deg
    assert metrics["meets_targets"]


def test_the_design_hint_names_a_gain_file_any_scenario_finds(tmp_path):
    """The printed gain_file resolves from a scenario in another folder (absolute) and beside it (name)."""
    import re
    import subprocess
    import sys

    work = tmp_path / "work"
    (work / "gains").mkdir(parents=True)
    result = subprocess.run([sys.executable, "-m", "shipcrane_drake", "gains", "design", "--payload", "700",
                             "--out", "gains/g700.yaml"], cwd=work, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    absolute, name = re.search(r"gain_file: (\S+)` \(or `gain_file: (\S+)` in a scenario file in", result.stdout).groups()
    assert Path(absolute).is_absolute() and Path(absolute).is_file() and name == "g700.yaml"
    scenario = "name: mine\ndiagram: {{payload: none, gains: file, gain_file: {}}}\n"
    elsewhere = tmp_path / "elsewhere.yaml"
    elsewhere.write_text(scenario.format(absolute))
    beside = work / "gains" / "beside.yaml"
    beside.write_text(scenario.format(name))
    from shipcrane_drake.scenarios.checks import check_scenario_source

    for path in (elsewhere, beside):
        assert check_scenario_source(str(path)).errors == [], path
