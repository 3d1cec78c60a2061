"""Every number the tool judges, checked for EQUALITY against its own recomputation.

An upper bound against a target ("peak <= 2.5 cm") passes whenever a judged
number comes out too small: a peak taken as a mean, a ratio taken over the
wrong segment, a probability that forgets its stopped runs. Each test here
recomputes the judged number from first principles, from the run's logged time
series (or from the inputs of a pure function), and asserts it equal to what
the tool reports, so that it fails whichever way the number is wrong:

* the tracking errors and every segment's peaks, the run's peaks and mean,
  ``meets_target`` and ``meets_targets`` (``studies/metrics.py``,
  ``studies/run.py``), on three short runs (a 4.5 s tracking task, two
  out-and-back moves, one square-wave cycle); the end-effector's pose from
  Table A.1's DH chain in numpy (``model/kinematics.py``, not the Drake model
  the metrics use), the orientation error from scipy's rotation vector (not
  the trace formula the metrics use);
* an orientation (and a translational) spike of one sample above a segment's
  target fails that segment;
* the findings' ratios and verdicts (``report/findings.py``);
* P(target holds) and its Wilson interval (``sweeps/statistics.py``), the
  interval from the roots of its defining quadratic;
* the paired comparison's counts, interval, percentiles and fit
  (``sweeps/paired.py``), the fit from the normal equations.
"""

import json
import math
from statistics import NormalDist

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from shipcrane_drake.model.kinematics import DhKinematics
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.report.findings import _ratio as findings_ratio
from shipcrane_drake.report.findings import measure_findings, misses_a_target, step_fraction, summary_rows
from shipcrane_drake.report.run_files import load_run, write_run
from shipcrane_drake.scenarios.scenario import load_scenario, parse_scenario
from shipcrane_drake.studies.metrics import mark_truncated, peak_joint_error_deg, segment_metrics, segments_not_run
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.sweeps.paired import paired_comparison
from shipcrane_drake.sweeps.statistics import analyse_sweep, target_probability, wilson_interval
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

DEG = 180.0 / math.pi
EXACT = dict(rtol=1e-12, atol=0.0)  # the same samples, the same arithmetic up to rounding
# The orientation error by two formulas (arccos of the trace, the rotation vector's norm) differs by
# rounding of arccos near 0: ~1e-7 deg. Any defect worth the name moves a peak by far more.
ORIENTATION = dict(rtol=1e-6, atol=1e-6)
TRANSLATION = dict(rtol=1e-9, atol=1e-12)


def _scenario(text):
    scenario, _, problems = parse_scenario(text)
    assert problems == [], problems
    return scenario


# --------------------------------------------------------------------------
# Three short runs and the independent recomputation of their errors
# --------------------------------------------------------------------------
# Light payload (344 lb, below the standard tool's rating: Table A.1's a6 = 0.508 m), from pose A.
# Each segment's own target is chosen between the mean and the peak of one of its errors (measured on
# these runs: "turn" orientation mean 0.93 deg, peak 1.77 deg; "over" translational mean 6.3 mm,
# peak 11.6 mm), so that a peak taken as a mean would also turn its verdict.
TRACKING = """
name: judged-tracking
description: three short moves, each judged by its own target
analysis: tracking
diagram:
  payload: light
  gains: auto
  start_pose: A
  commands:
    - {name: up, mode: cartesian, duration_s: 1.0, settle_s: 0.5, translation_m: [0.0, 0.0, 0.1]}
    - {name: turn, mode: joint, duration_s: 1.0, settle_s: 0.5, joint_delta: [0.05, 0, 0, 0, 0, 0.15]}
    - {name: over, mode: cartesian, duration_s: 1.0, settle_s: 0.5, translation_m: [0.0, 0.05, 0.0]}
targets:
  - {name: loose, translational_m: 0.05, orientation_deg: 5.0}
  - {name: orientation_1_3, translational_m: 0.05, orientation_deg: 1.3}
  - {name: translation_9mm, translational_m: 0.009, orientation_deg: 5.0}
segment_targets:
  - {target: loose, segments: [up]}
  - {target: orientation_1_3, segments: [turn]}
  - {target: translation_9mm, segments: [over]}
"""
TRACKING_WINDOWS = [("up", 0.0, 1.5), ("turn", 1.5, 3.0), ("over", 3.0, 4.5)]  # motion + settling, from the YAML
TRACKING_TARGETS = {"up": (0.05, 5.0), "turn": (0.05, 1.3), "over": (0.009, 5.0)}

REPEATABILITY = """
name: judged-repeatability
description: two short out-and-back moves
analysis: repeatability
diagram:
  payload: light
  gains: auto
  start_pose: A
repeatability: {count: 2, mean_departure_m: 0.02, peak_speed_m_s: 0.05, settle_s: 0.5, seed: 7}
segment_targets: []
"""

RESOLUTION = """
name: judged-resolution
description: one cycle of a 1 cm square wave along Y
analysis: resolution
resolution_axis: [0.0, 1.0, 0.0]
diagram:
  payload: light
  gains: auto
  start_pose: A
square_wave: {axis: [0.0, 1.0, 0.0], amplitude_m: 0.01, frequency_hz: 0.5, cycles: 1, transition_s: 0.4}
segment_targets:
  - {target: resolution, segments: [edge-1, edge-2]}
"""


@pytest.fixture(scope="module")
def tracking():
    return run_study(_scenario(TRACKING))


@pytest.fixture(scope="module")
def repeatability():
    return run_study(_scenario(REPEATABILITY))


@pytest.fixture(scope="module")
def resolution():
    return run_study(_scenario(RESOLUTION))


def _dh():
    params = ARM
    assert params.tool("standard").a6_m == 0.508
    return DhKinematics(ARM, params.tool("standard").a6_m)


def recomputed_errors(result):
    """(t, positions, translational m, orientation deg) from the logged joint state and reference."""
    t, state = result.signals["joint_state"]
    _, x_ref = result.signals["x_reference"]
    n = min(len(t), len(x_ref))
    dh = _dh()
    poses = np.array([dh.end_effector_pose(q) for q in state[:n, :6]])
    positions = poses[:, :3, 3]
    translational = np.sqrt(((positions - x_ref[:n, :3]) ** 2).sum(axis=1))
    R_ref = x_ref[:n, 3:12].reshape(-1, 3, 3)
    relative = np.einsum("nji,njk->nik", R_ref, poses[:, :3, :3])  # R_ref^T R
    orientation = Rotation.from_matrix(relative).magnitude() * DEG
    return t[:n], positions, translational, orientation


def window(t, start, end):
    """The samples of a segment's motion and settling: start <= t <= end, both ends included."""
    return (t >= start - 1e-9) & (t <= end + 1e-9)


def first_sample_at_or_after(t, time_s):
    later = np.nonzero(t >= time_s - 1e-9)[0]
    return int(later[0]) if later.size else len(t) - 1


@pytest.mark.xdist_group("test_judged_numbers.tracking")
def test_the_logged_errors_are_table_a1s_kinematics_against_the_reference(tracking):
    t, _, translational, orientation = recomputed_errors(tracking.result)
    assert len(t) == 451 and t[-1] == pytest.approx(4.5)  # 10 ms logging over 4.5 s
    np.testing.assert_allclose(tracking.errors["t"], t, **EXACT)
    np.testing.assert_allclose(tracking.errors["translational_m"], translational, **TRANSLATION)
    np.testing.assert_allclose(tracking.errors["orientation_deg"], orientation, **ORIENTATION)


@pytest.mark.xdist_group("test_judged_numbers.tracking")
def test_each_segments_peaks_and_verdict_are_its_windows_maxima(tracking):
    t, _, translational, orientation = recomputed_errors(tracking.result)
    rows = {row["name"]: row for row in tracking.metrics["segments"]}
    assert list(rows) == [name for name, _, _ in TRACKING_WINDOWS]
    verdicts = {}
    for name, start, end in TRACKING_WINDOWS:
        row, inside = rows[name], window(t, start, end)
        peak_t, peak_o = translational[inside].max(), orientation[inside].max()
        target_t, target_o = TRACKING_TARGETS[name]
        assert (row["start_s"], row["end_s"], row["truncated"]) == pytest.approx((start, end, False))
        np.testing.assert_allclose(row["peak_translational_error_m"], peak_t, **TRANSLATION, err_msg=name)
        np.testing.assert_allclose(row["peak_orientation_error_deg"], peak_o, **ORIENTATION, err_msg=name)
        assert (row["target_translational_m"], row["target_orientation_deg"]) == (target_t, target_o)
        verdicts[name] = bool(peak_t <= target_t and peak_o <= target_o)
        assert row["meets_target"] is verdicts[name], name
    # The targets sit between each error's mean and its peak (see TRACKING): a mean cannot pass for a peak.
    turn, over = window(t, 1.5, 3.0), window(t, 3.0, 4.5)
    assert orientation[turn].mean() < 1.3 < orientation[turn].max()
    assert translational[over].mean() < 0.009 < translational[over].max()
    assert verdicts == {"up": True, "turn": False, "over": False}


@pytest.mark.xdist_group("test_judged_numbers.tracking")
def test_the_runs_peaks_mean_joint_errors_and_verdict(tracking):
    m = tracking.metrics
    t, _, translational, orientation = recomputed_errors(tracking.result)
    np.testing.assert_allclose(m["peak_translational_error_m"], translational.max(), **TRANSLATION)
    np.testing.assert_allclose(m["mean_translational_error_m"], translational.sum() / len(translational),
                               **TRANSLATION)
    np.testing.assert_allclose(m["peak_orientation_error_deg"], orientation.max(), **ORIENTATION)
    _, q_desired = tracking.result.signals["q_desired"]
    _, state = tracking.result.signals["joint_state"]
    n = min(len(q_desired), len(state))
    worst = np.abs(q_desired[:n] - state[:n, :6]).max(axis=0)
    expected = [worst[j] if j == 2 else worst[j] * DEG for j in range(6)]  # joint 3 is prismatic: metres
    np.testing.assert_allclose(m["peak_joint_error_deg"], expected, **EXACT)
    assert m["complete"] is True and m["stop"] is None
    assert m["meets_targets"] is False  # "turn" and "over" miss theirs


# --------------------------------------------------------------------------
# Synthetic time series: a one-sample spike above a segment's target
# --------------------------------------------------------------------------
SPIKE = """
name: judged-spike
description: two segments of 1 s
analysis: tracking
diagram:
  payload: light
  gains: auto
  start_pose: A
  commands:
    - {name: first, mode: cartesian, duration_s: 0.8, settle_s: 0.2, translation_m: [0.0, 0.0, 0.01]}
    - {name: second, mode: cartesian, duration_s: 0.8, settle_s: 0.2, translation_m: [0.0, 0.0, -0.01]}
    - {name: third, mode: cartesian, duration_s: 0.8, settle_s: 0.2, translation_m: [0.0, 0.01, 0.0]}
targets:
  - {name: one_cm_one_deg, translational_m: 0.01, orientation_deg: 1.0}
segment_targets:
  - {target: one_cm_one_deg, segments: [first, second, third]}
"""


def _spike_case():
    scenario = _scenario(SPIKE)
    config = scenario.diagram_config(scenario.variants[0])
    t = np.round(np.arange(0.0, 3.0 + 1e-9, 0.01), 10)
    translational = np.full(t.shape, 0.002)  # 2 mm throughout: well inside 1 cm
    orientation = np.full(t.shape, 0.2)  # 0.2 deg throughout: well inside 1 deg
    return scenario, config, t, translational, orientation


def test_an_orientation_spike_above_its_target_fails_the_segment():
    scenario, config, t, translational, orientation = _spike_case()
    orientation[np.isclose(t, 0.37)] = 1.6  # one sample of "first" above its 1 deg
    orientation[np.isclose(t, 2.0)] = 1.4  # "third"'s first sample (also "second"'s last: windows share it)
    rows = {r["name"]: r for r in segment_metrics(scenario, config, t, translational, orientation)}
    assert rows["first"]["meets_target"] is False, rows["first"]
    assert rows["first"]["peak_orientation_error_deg"] == 1.6
    assert rows["second"]["peak_orientation_error_deg"] == 1.4 and rows["second"]["meets_target"] is False
    assert rows["third"]["peak_orientation_error_deg"] == 1.4 and rows["third"]["meets_target"] is False
    for row in rows.values():
        assert row["peak_translational_error_m"] == 0.002
    orientation[np.isclose(t, 2.0)] = 0.2
    rows = {r["name"]: r for r in segment_metrics(scenario, config, t, translational, orientation)}
    assert [rows[n]["meets_target"] for n in ("first", "second", "third")] == [False, True, True]
    assert rows["second"]["peak_orientation_error_deg"] == 0.2


def test_a_translational_spike_above_its_target_fails_the_segment():
    scenario, config, t, translational, orientation = _spike_case()
    translational[np.isclose(t, 1.55)] = 0.0125
    rows = {r["name"]: r for r in segment_metrics(scenario, config, t, translational, orientation)}
    assert [rows[n]["meets_target"] for n in ("first", "second", "third")] == [True, False, True]
    assert rows["second"]["peak_translational_error_m"] == 0.0125
    assert rows["second"]["peak_orientation_error_deg"] == 0.2


def test_a_peak_exactly_at_its_target_meets_it():
    """A segment's target is a bound its peak may reach (studies/metrics.py judges peak <= target): a
    peak equal to its target holds, on either quantity; the next float above it does not."""
    scenario, config, t, translational, orientation = _spike_case()
    orientation[np.isclose(t, 0.37)] = 1.0  # "first": exactly its 1 deg
    translational[np.isclose(t, 1.55)] = 0.01  # "second": exactly its 1 cm
    rows = {r["name"]: r for r in segment_metrics(scenario, config, t, translational, orientation)}
    assert rows["first"]["peak_orientation_error_deg"] == 1.0 and rows["first"]["meets_target"] is True
    assert rows["second"]["peak_translational_error_m"] == 0.01 and rows["second"]["meets_target"] is True
    orientation[np.isclose(t, 0.37)] = np.nextafter(1.0, 2.0)
    rows = {r["name"]: r for r in segment_metrics(scenario, config, t, translational, orientation)}
    assert rows["first"]["meets_target"] is False


def test_a_run_stopped_before_its_first_sample_has_nan_joint_errors():
    class Stopped:  # a run's logs with no sample in them
        signals = {"q_desired": (np.zeros(0), np.zeros((0, 6))), "joint_state": (np.zeros(0), np.zeros((0, 12)))}

    errors = peak_joint_error_deg(Stopped(), ARM)
    assert len(errors) == 6 and all(math.isnan(e) for e in errors)


def test_a_truncated_segment_is_judged_over_what_ran_spike_included():
    scenario, config, t, translational, orientation = _spike_case()
    ran = t <= 1.5 + 1e-9  # the run ended at 1.5 s, inside "second"
    orientation[np.isclose(t, 1.45)] = 1.2
    rows = mark_truncated(segment_metrics(scenario, config, t[ran], translational[ran], orientation[ran]), 1.5)
    assert [r["name"] for r in rows] == ["first", "second"]
    first, second = rows
    assert first["truncated"] is False and first["meets_target"] is True
    assert (second["truncated"], second["end_s"], second["scheduled_end_s"]) == (True, 1.5, 2.0)
    assert second["peak_orientation_error_deg"] == 1.2 and second["meets_target"] is False
    assert segments_not_run(config, 1.5) == ["third"]


# --------------------------------------------------------------------------
# Repeatability: the final offsets (Sec. 4.3.4)
# --------------------------------------------------------------------------
@pytest.mark.xdist_group("test_judged_numbers.repeatability")
def test_final_offsets_are_the_distances_from_the_start_after_each_settled_return(repeatability):
    m, result = repeatability.metrics, repeatability.result
    t, state = result.signals["joint_state"]
    commands = repeatability.config.commands
    assert [c.name for c in commands] == ["out-1", "back-1", "out-2", "back-2"]
    ends = np.cumsum([c.duration_s + c.settle_s for c in commands])
    dh = _dh()
    start = dh.end_effector_pose(state[0, :6])[:3, 3]  # the first logged sample: the start pose
    np.testing.assert_allclose(state[0, :6], result.handles.q0, **EXACT)
    finals = []
    for command, end in zip(commands, ends):
        if command.name.startswith("back-"):
            i = first_sample_at_or_after(t, end)
            assert t[i] - end < 0.01 + 1e-9 and t[i] >= end - 0.01  # within one log period of its end
            finals.append(float(np.linalg.norm(dh.end_effector_pose(state[i, :6])[:3, 3] - start)))
    target = thesis_results().targets["repeatability_mean"].translational_m
    assert target == 0.003  # Sec. 4.3.4: "the mean position error is less than 3 mm"
    np.testing.assert_allclose(m["final_errors_m"], finals, **TRANSLATION)
    np.testing.assert_allclose(m["max_final_error_m"], max(finals), **TRANSLATION)
    np.testing.assert_allclose(m["mean_final_error_m"], sum(finals) / len(finals), **TRANSLATION)
    assert m["meets_repeatability_target"] is (sum(finals) / len(finals) <= target)
    assert m["meets_targets"] is m["meets_repeatability_target"]
    assert min(finals) > 1e-5  # each return leaves an offset: a sample taken at the start would show 0


# --------------------------------------------------------------------------
# Resolution: the error along the axis and the fraction of each step (Sec. 4.3.3, Fig. 4.9)
# --------------------------------------------------------------------------
@pytest.mark.xdist_group("test_judged_numbers.resolution")
def test_resolution_peaks_and_step_fractions(resolution, tmp_path):
    m = resolution.metrics
    t, positions, translational, orientation = recomputed_errors(resolution.result)
    _, x_ref = resolution.result.signals["x_reference"]
    axis = np.array([0.0, 1.0, 0.0])
    along = (positions - x_ref[: len(t), :3]) @ axis
    np.testing.assert_allclose(resolution.errors["axis_error_m"], along, **TRANSLATION)
    np.testing.assert_allclose(m["peak_axis_error_m"], np.abs(along).max(), **TRANSLATION)
    target = thesis_results().targets["resolution"]
    rows = {r["name"]: r for r in m["segments"]}
    assert list(rows) == ["edge-1", "edge-2"]
    fractions = []
    commanded, actual = x_ref[: len(t), :3] @ axis, positions @ axis
    for name, start, end in (("edge-1", 0.0, 1.0), ("edge-2", 1.0, 2.0)):  # half a period each at 0.5 Hz
        row, inside = rows[name], window(t, start, end)
        np.testing.assert_allclose(row["peak_translational_error_m"], translational[inside].max(), **TRANSLATION)
        np.testing.assert_allclose(row["peak_orientation_error_deg"], orientation[inside].max(), **ORIENTATION)
        assert row["meets_target"] is bool(translational[inside].max() <= target.translational_m
                                           and orientation[inside].max() <= target.orientation_deg)
        i0, i1 = first_sample_at_or_after(t, start), first_sample_at_or_after(t, end)
        fractions.append((actual[i1] - actual[i0]) / (commanded[i1] - commanded[i0]))
    assert abs(commanded[first_sample_at_or_after(t, 1.0)] - commanded[0]) == pytest.approx(0.01)  # the 1 cm step
    write_run(resolution, tmp_path)
    record = load_run(tmp_path)
    np.testing.assert_allclose(step_fraction(record, axis), sum(fractions) / len(fractions), rtol=1e-9)
    # The finding reads the same fraction, and judges the run's translational peak against 3 mm.
    scenario = _scenario(RESOLUTION)
    (finding,) = measure_findings(scenario, {scenario.variants[0].name: {"metrics": record.metrics}},
                                  {scenario.variants[0].name: record})
    np.testing.assert_allclose(finding["numbers"]["step_fraction"], sum(fractions) / len(fractions), rtol=1e-9)
    assert finding["reproduced"] is bool(translational.max() < target.translational_m)


# --------------------------------------------------------------------------
# The findings' ratios (report/findings.py), from metrics with known numbers
# --------------------------------------------------------------------------
def _metrics(peak, mean, segments, friction=True, compensation=True, ship=False, ship_compensation=True,
             meets=None, **extra):
    """A run's metrics as measure_findings reads them; ``segments``: {name: peak m}."""
    meets = {} if meets is None else meets
    rows = [{"name": n, "peak_translational_error_m": p, "peak_orientation_error_deg": 0.5,
             "meets_target": meets.get(n, True), "truncated": False} for n, p in segments.items()]
    return {"metrics": {"plant_friction": friction, "friction_compensation": compensation, "ship_motion": ship,
                        "ship_compensation": ship_compensation, "peak_translational_error_m": peak,
                        "mean_translational_error_m": mean, "segments": rows, "stop": None, "complete": True,
                        "peak_orientation_error_deg": max([r["peak_orientation_error_deg"] for r in rows], default=0.5),
                        "meets_targets": all(r["meets_target"] for r in rows), **extra}}


def _by_finding(findings):
    return {f["finding"]: f for f in findings}


HEAVY_SEGMENTS = ("A-B", "B-C", "C-D", "D-E lateral", "D-E raise", "E-F")


@pytest.mark.parametrize("uncompensated, reproduced", [
    # per-segment ratios 4.5, 2.4, 11, 3, 2, 1.5: the largest (11) in C-D, not the first nor the smallest
    ((0.09, 0.06, 0.11, 0.03, 0.02, 0.006), True),
    # the same but C-D only 4.8x: no segment reaches 5x
    ((0.09, 0.06, 0.048, 0.03, 0.02, 0.006), False),
])
def test_friction_compensation_vs_none_ratios(uncompensated, reproduced):
    scenario = load_scenario("heavy-payload")
    base_peaks = dict(zip(HEAVY_SEGMENTS, (0.02, 0.025, 0.01, 0.01, 0.01, 0.004)))
    other_peaks = dict(zip(HEAVY_SEGMENTS, uncompensated))
    base = _metrics(0.025, 0.007, base_peaks)
    other = _metrics(max(uncompensated), 0.03, other_peaks, compensation=False, meets={"C-D": False})
    findings = _by_finding(measure_findings(scenario, {"compensated": base, "no-friction-compensation": other}, {}))
    numbers = findings["friction compensation vs none"]["numbers"]
    ratios = {n: other_peaks[n] / base_peaks[n] for n in HEAVY_SEGMENTS}
    worst = max(ratios, key=ratios.get)
    np.testing.assert_allclose(numbers["peak_ratio"], max(uncompensated) / 0.025, **EXACT)
    np.testing.assert_allclose(numbers["mean_ratio"], 0.03 / 0.007, **EXACT)
    np.testing.assert_allclose(numbers["max_segment_ratio"], ratios[worst], **EXACT)
    assert numbers["max_segment"] == worst and numbers["no_compensation_exceeds_target"] is True
    expected = ratios[worst] >= 5 and max(uncompensated) / 0.025 >= 2
    assert expected is reproduced
    assert findings["friction compensation vs none"]["reproduced"] is reproduced


@pytest.mark.parametrize("frictionless_peak, frictionless_mean", [(0.024, 0.0065), (0.020, 0.0065), (0.024, 0.0090)])
def test_compensated_vs_frictionless_ratios(frictionless_peak, frictionless_mean):
    scenario = load_scenario("heavy-payload")
    base = _metrics(0.026, 0.007, {"A-B": 0.026})
    other = _metrics(frictionless_peak, frictionless_mean, {"A-B": frictionless_peak}, friction=False)
    finding = _by_finding(measure_findings(scenario, {"compensated": base, "frictionless": other}, {}))[
        "compensated vs frictionless plant"]
    peak_ratio, mean_ratio = 0.026 / frictionless_peak, 0.007 / frictionless_mean
    np.testing.assert_allclose(finding["numbers"]["peak_ratio"], peak_ratio, **EXACT)
    np.testing.assert_allclose(finding["numbers"]["mean_ratio"], mean_ratio, **EXACT)
    assert finding["reproduced"] is (0.8 <= peak_ratio <= 1.25 and 0.8 <= mean_ratio <= 1.25)


@pytest.mark.parametrize("uncompensated_peak, compensated_peak, compensated_mean", [
    (0.05, 0.027, 0.0075), (0.07, 0.027, 0.0075), (0.05, 0.027, 0.0080),
    (0.05, 0.0262, 0.0071), (0.05, 0.0266, 0.0071), (0.05, 0.0262, 0.0074)])  # each band's both sides
def test_ship_motion_ratios(uncompensated_peak, compensated_peak, compensated_mean):
    scenario = load_scenario("ship-motion")
    segments = {"A-B": 0.01, "B-C": 0.026}
    runs = {"compensated": _metrics(compensated_peak, compensated_mean, {"A-B": 0.012, "B-C": compensated_peak},
                                    ship=True),
            "uncompensated": _metrics(uncompensated_peak, 0.012, {"A-B": 0.03, "B-C": uncompensated_peak},
                                      ship=True, ship_compensation=False),
            "no-ship-motion": _metrics(0.026, 0.007, segments)}
    findings = _by_finding(measure_findings(scenario, runs, {}))
    unc = findings["uncompensated ship motion vs no ship motion"]["numbers"]
    np.testing.assert_allclose(unc["peak_ratio"], uncompensated_peak / 0.026, **EXACT)
    seg = {"A-B": 0.03 / 0.01, "B-C": uncompensated_peak / 0.026}  # A-B's 3x is the largest
    np.testing.assert_allclose(unc["max_segment_ratio"], max(seg.values()), **EXACT)
    assert unc["max_segment"] == max(seg, key=seg.get) == "A-B"
    assert findings["uncompensated ship motion vs no ship motion"]["reproduced"] is (
        1.5 <= uncompensated_peak / 0.026 <= 2.5)
    comp = findings["compensated ship motion vs no ship motion"]
    peak_ratio, mean_ratio = compensated_peak / 0.026, compensated_mean / 0.007
    np.testing.assert_allclose(comp["numbers"]["peak_ratio"], peak_ratio, **EXACT)
    np.testing.assert_allclose(comp["numbers"]["mean_ratio"], mean_ratio, **EXACT)
    # "virtually identical" (Fig. 4.13): 2 % on the peak, 5 % on the mean
    assert comp["reproduced"] is (0.98 <= peak_ratio <= 1.02 and 0.95 <= mean_ratio <= 1.05)


@pytest.mark.parametrize("uncompensated_mean, reproduced", [(0.030, True), (0.010, False), (0.0029, False)])
def test_repeatability_ratio(uncompensated_mean, reproduced):
    scenario = load_scenario("repeatability")
    base = _metrics(0.01, 0.004, {}, final_errors_m=[0.001, 0.002, 0.0035], max_final_error_m=0.0035,
                    mean_final_error_m=0.0022, meets_repeatability_target=True)
    other = _metrics(0.05, 0.02, {}, compensation=False, final_errors_m=[uncompensated_mean] * 3,
                     max_final_error_m=uncompensated_mean, mean_final_error_m=uncompensated_mean,
                     meets_repeatability_target=False)
    findings = _by_finding(measure_findings(scenario, {"compensated": base, "no-friction-compensation": other}, {}))
    ratio = uncompensated_mean / 0.0022
    finding = findings["repeatability without compensation"]
    np.testing.assert_allclose(finding["numbers"]["mean_ratio"], ratio, **EXACT)
    assert finding["reproduced"] is (ratio >= 5 and uncompensated_mean > 0.003) is reproduced
    assert findings["repeatability with compensation"]["numbers"] == {"max_m": 0.0035, "mean_m": 0.0022}


@pytest.mark.parametrize("peak_deg", [0.8, 1.2])
def test_the_heavy_tasks_orientation_finding_reads_the_runs_peak(peak_deg):
    scenario = load_scenario("heavy-payload")
    base = _metrics(0.026, 0.007, {"A-B": 0.02, "B-C": 0.026})
    base["metrics"]["segments"][1]["peak_orientation_error_deg"] = peak_deg
    base["metrics"]["peak_orientation_error_deg"] = peak_deg
    finding = _by_finding(measure_findings(scenario, {"compensated": base}, {}))["orientation error"]
    assert finding["numbers"] == {"peak_deg": peak_deg} and finding["reproduced"] is (peak_deg < 1.0)


def test_the_light_tasks_peak_joint_error_is_the_largest_revolute_one():
    scenario = load_scenario("light-payload")
    base = _metrics(0.02, 0.006, {"A-B": 0.02})
    base["metrics"]["peak_joint_error_deg"] = [0.3, 0.7, 2.5, 0.9, 0.2, 1.04]  # joint 3: 2.5 m is no angle
    finding = _by_finding(measure_findings(scenario, {"compensated": base}, {}))["peak joint error"]
    assert finding["numbers"] == {"peak_deg": 1.04, "joint": 6}


def test_the_summary_row_shows_the_groups_largest_peaks_and_fails_on_one_miss():
    scenario = load_scenario("heavy-payload")
    peaks = dict(zip(HEAVY_SEGMENTS, (0.020, 0.0264, 0.012, 0.018, 0.015, 0.006)))
    base = _metrics(0.0264, 0.007, peaks, meets={"B-C": False})
    for row, o in zip(base["metrics"]["segments"], (0.4, 0.9, 2.2, 0.3, 0.5, 0.2)):
        row["peak_orientation_error_deg"] = o
    base["metrics"]["realtime_factor"] = 1.0
    rows = {r["measure"]: r for r in summary_rows(scenario, {"compensated": base}, {})}
    a_to_e = rows["motions A-E"]
    assert a_to_e["ours"].startswith("2.64 cm, 2.2") and a_to_e["pass"] is False  # B-C's miss; C-D's 2.2 deg
    insertion = [r for m, r in rows.items() if m.startswith("E-F")][0]
    assert insertion["ours"].startswith("0.60 cm, 0.2") and insertion["pass"] is True
    # summary.json's numbers: each peak with its target and whether every segment of the group is within it
    for row, peak_m, peak_deg in ((a_to_e, 0.0264, 2.2), (insertion, 0.006, 0.2)):
        values = {v["quantity"]: v for v in row["values"]}
        t, o = values["peak_translational_error"], values["peak_orientation_error"]
        assert (t["value"], o["value"]) == (peak_m, peak_deg)
        assert t["meets"] is (peak_m <= t["target"]) and o["meets"] is (peak_deg <= o["target"]), row["values"]
    assert {v["quantity"]: v["meets"] for v in a_to_e["values"]}["peak_translational_error"] is False  # 2.64 > 2.5 cm


def test_a_findings_ratio_is_none_only_where_it_cannot_be_formed():
    assert findings_ratio(2.0, 1.0) == 2.0 and findings_ratio(3.0, 0.5) == 6.0
    assert findings_ratio(2.0, 0.0) is None and findings_ratio(None, 1.0) is None
    assert findings_ratio(float("nan"), 1.0) is None and findings_ratio(1.0, float("inf")) is None


def test_a_run_misses_a_target_on_any_segment_a_stop_or_its_verdict():
    run = _metrics(0.02, 0.005, {"A-B": 0.02, "B-C": 0.01})["metrics"]
    assert misses_a_target(run) is False
    assert misses_a_target({**run, "segments": [{**run["segments"][0], "meets_target": False}]}) is True
    assert misses_a_target({**run, "stop": {"reason": "runaway"}}) is True
    assert misses_a_target({**run, "meets_targets": False}) is True  # complete: its own verdict
    # truncated (not complete, not stopped) with every segment that ran inside its target: not a miss
    assert misses_a_target({**run, "complete": False, "meets_targets": False}) is False


# --------------------------------------------------------------------------
# P(target holds) and its Wilson interval (sweeps/statistics.py)
# --------------------------------------------------------------------------
def wilson_from_its_definition(successes, n, confidence=0.95):
    """The p with |p_hat - p| = z sqrt(p (1 - p) / n): the roots of
    (1 + z^2/n) p^2 - (2 p_hat + z^2/n) p + p_hat^2 = 0."""
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p_hat = successes / n
    a, b, c = 1 + z * z / n, -(2 * p_hat + z * z / n), p_hat * p_hat
    root = math.sqrt(b * b - 4 * a * c)
    return (-b - root) / (2 * a), (-b + root) / (2 * a)


@pytest.mark.parametrize("successes, n", [(0, 5), (5, 5), (3, 5), (1, 37), (36, 37), (50, 100), (199, 200)])
def test_wilson_interval_is_its_defining_quadratics_roots(successes, n):
    np.testing.assert_allclose(wilson_interval(successes, n), wilson_from_its_definition(successes, n),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(wilson_interval(successes, n, 0.8), wilson_from_its_definition(successes, n, 0.8),
                               rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("confidence", [0.0, 1.0, 1.5, -0.2])
def test_a_wilson_confidence_outside_0_to_1_is_refused(confidence):
    with pytest.raises(ValueError, match=rf"confidence {confidence}: must be between 0 and 1"):
        wilson_interval(3, 5, confidence)


def test_target_probability_counts_each_point_once_by_its_status():
    rng = np.random.default_rng(29)
    statuses = rng.choice(["ok", "targets_missed", "stopped", "failed"], size=120, p=[0.5, 0.25, 0.15, 0.1])
    values = np.where(rng.random(120) < 0.6, 1.0, 0.0)
    values[rng.random(120) < 0.08] = np.nan  # ran without the metric
    values[statuses == "failed"] = np.nan
    holds = n = stopped = failed = not_judged = 0
    for value, status in zip(values, statuses):
        if status == "failed":
            failed += 1
        elif status == "stopped":  # a stop holds no target (this target applies: some point has a value)
            stopped += 1
            n += 1
        elif math.isnan(value):
            not_judged += 1
        else:
            n += 1
            holds += value == 1.0
    result = target_probability("meets_targets", values, statuses)
    assert (result.holds, result.n, result.stopped, result.failed, result.not_judged) == (
        holds, n, stopped, failed, not_judged)
    assert stopped > 0 and not_judged > 0 and failed > 0 and 0 < holds < n  # every branch is exercised
    np.testing.assert_allclose(result.probability, holds / n, **EXACT)
    np.testing.assert_allclose((result.low, result.high), wilson_from_its_definition(holds, n), rtol=1e-12)


def test_a_sweep_folders_probabilities_are_its_rows_counts(tmp_path):
    """analyse_sweep reads each run label's rows once, as target_probability counts them."""
    parameters = [{"name": "mass_error", "paths": ["plant_assumptions.mass_error"], "distribution": "uniform",
                   "low": -0.1, "high": 0.1, "mean": None, "std": None, "values": None,
                   "departs_from_thesis": False, "unit": "-"}]
    statuses = ["ok", "ok", "targets_missed", "stopped", "failed", "ok", "ok", "targets_missed", "ok", "stopped"]
    holds = [1.0, 1.0, 0.0, 0.0, math.nan, 1.0, 0.0, 0.0, 1.0, 1.0]  # a stopped point's 1.0 does not count
    rows, points = [], []
    for r, run in enumerate(("a", "b")):
        for sample, (status, value) in enumerate(zip(statuses[r::2], holds[r::2])):
            point = 5 * r + sample
            points.append({"point": point, "sample": sample, "run": run, "values": {"mass_error": 0.01 * sample}})
            rows.append({"point": point, "sample": sample, "run": run, "scenario": "light-payload",
                         "variant": "compensated", "p:mass_error": 0.01 * sample, "m:meets_targets": value,
                         "status": status, "error": "", "wall_time_s": 30.0})
    manifest = {"format": 1, "spec_name": "judged", "spec_sha256": "0" * 64, "spec": {},
                "design": {"kind": "monte_carlo", "seed": 7, "samples": 5}, "parameters": parameters,
                "salib_problem": None, "runs": [{"label": "a"}, {"label": "b"}], "metrics": ["meets_targets"],
                "targets": ["meets_targets"], "points": points}
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    pd.DataFrame(rows).to_csv(tmp_path / "results.csv", index=False)
    analysis = analyse_sweep(tmp_path)
    for r, run in enumerate(("a", "b")):
        mine = [(s, v) for s, v in zip(statuses[r::2], holds[r::2]) if s != "failed"]
        held = sum(1 for s, v in mine if s != "stopped" and v == 1.0)
        p = analysis.target_probabilities[run]["meets_targets"]
        assert (p.holds, p.n) == (held, len(mine)), run
        np.testing.assert_allclose((p.probability, p.low, p.high),
                                   (held / len(mine), *wilson_from_its_definition(held, len(mine))), rtol=1e-12)


# --------------------------------------------------------------------------
# The paired comparison (sweeps/paired.py)
# --------------------------------------------------------------------------
PAIRED_PARAMETERS = [
    {"name": "mass_error", "distribution": "uniform", "low": -0.1, "high": 0.2},  # nominal 0, reach 0.2
    {"name": "friction_scale", "distribution": "uniform", "low": 0.7, "high": 1.2},  # nominal 1, reach 0.3
]


def percentile(values, q):
    """The q-th percentile by linear interpolation between the closest ranks (numpy's default)."""
    x = sorted(values)
    h = (len(x) - 1) * q / 100.0
    low = math.floor(h)
    return x[low] + (h - low) * (x[min(low + 1, len(x) - 1)] - x[low])


def test_the_paired_comparisons_every_number():
    rng = np.random.default_rng(15)
    n = 30
    mass, friction = rng.uniform(-0.1, 0.2, n), rng.uniform(0.7, 1.2, n)
    noise = rng.normal(0, 0.0005, n)
    ya = np.full(n, 0.026) + noise
    yb = 0.015 + 0.02 * np.abs(mass) / 0.2 + 0.006 * np.abs(friction - 1) / 0.3
    yb[4] = ya[4]  # a tie: no winner
    status_a = ["ok"] * n
    status_b = ["targets_missed"] * n
    status_a[2] = "stopped"  # a alone stopped: b's win
    status_b[7] = status_b[8] = "stopped"  # b alone stopped: a's wins
    status_a[11] = status_b[11] = "stopped"  # both: nobody's
    status_b[13] = "failed"  # not finished, not stopped: left out of everything but the draw count
    rows = []
    for s in range(n):
        p = {"p:mass_error": mass[s], "p:friction_scale": friction[s]}
        rows.append({"sample": s, "run": "a", "status": status_a[s], "m:peak_m": ya[s], **p})
        rows.append({"sample": s, "run": "b", "status": status_b[s], "m:peak_m": yb[s], **p})
    analysis = type("Analysis", (), {"results": pd.DataFrame(rows), "parameters": PAIRED_PARAMETERS,
                                     "metrics": ["peak_m"]})()
    c = paired_comparison(analysis, "a", "b", "peak_m")

    finished = {"ok", "targets_missed"}
    both = [s for s in range(n) if status_a[s] in finished and status_b[s] in finished]
    d = [ya[s] - yb[s] for s in both]
    only_a = sum(status_a[s] == "stopped" and status_b[s] in finished for s in range(n))
    only_b = sum(status_b[s] == "stopped" and status_a[s] in finished for s in range(n))
    wins = sum(x > 0 for x in d) + only_a
    decided = sum(x != 0 for x in d) + only_a + only_b
    assert (c.draws, c.a_stopped, c.b_stopped, c.both_stopped, c.n) == (n, 1, 2, 1, len(both))
    assert (c.b_wins, c.decided) == (wins, decided) and decided == len(both) - 1 + 3
    np.testing.assert_allclose((c.win_low, c.win_high), wilson_from_its_definition(wins, decided), rtol=1e-12)
    np.testing.assert_allclose([c.median_difference, c.p5_difference, c.p95_difference],
                               [percentile(d, 50), percentile(d, 5), percentile(d, 95)], **EXACT)
    # d = d0 + s_m m_mass + s_f m_friction by the normal equations, m = |x - nominal| / reach
    M = np.column_stack([np.ones(len(both)), np.abs(mass[both]) / 0.2, np.abs(friction[both] - 1.0) / 0.3])
    y = np.array(d)
    beta = np.linalg.solve(M.T @ M, M.T @ y)
    r2 = 1 - ((y - M @ beta) ** 2).sum() / ((y - y.mean()) ** 2).sum()
    np.testing.assert_allclose(c.intercept, beta[0], rtol=1e-9)
    np.testing.assert_allclose([c.slopes["mass_error"], c.slopes["friction_scale"]], beta[1:], rtol=1e-9)
    np.testing.assert_allclose(c.r2, r2, rtol=1e-9)
    assert beta[0] > 0 and beta[1] < 0 and beta[2] < 0  # b's advantage, eaten by both errors
    np.testing.assert_allclose([c.crossings["mass_error"], c.crossings["friction_scale"]], -beta[0] / beta[1:],
                               rtol=1e-9)
    np.testing.assert_allclose(c.common_crossing, -beta[0] / (beta[1] + beta[2]), rtol=1e-9)


def test_where_the_model_based_peak_is_higher_the_joint_and_its_numbers_come_from_the_logs():
    """findings._where_worse: the joint with the largest error at the model-based peak, its error there, what
    it carried into the segment, and its velocity's sign changes per second, each equal to a hand count."""
    from types import SimpleNamespace

    from shipcrane_drake.report.findings import _where_worse

    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.01), 10)
    n = 6

    def record(error_j4, flips_per_s, peak_t, peak_m):
        q_desired = np.zeros((t.size, n))
        state = np.zeros((t.size, 2 * n))
        state[:, 3] = -error_j4(t)  # q = q_desired - error
        state[:, 1] = -0.5 * error_j4(t)  # joint 2 smaller: not the one named
        period = 1.0 / flips_per_s  # one sign change per period
        state[:, n + 3] = np.where(np.floor(t / period) % 2 == 0, 1.0, -1.0)
        e = np.where(np.isclose(t, peak_t), peak_m, 1e-4)
        return SimpleNamespace(series={"joint_state": state, "joint_state__t": t, "q_desired": q_desired,
                                       "error__t": t, "error__translational_m": e})

    base = record(lambda s: np.where(s < 5.0, np.radians(0.3), np.radians(0.05)), 10.0, 6.0, 0.002)
    mb = record(lambda s: np.where(s < 5.0, np.radians(0.1), np.where(s < 7.5, np.radians(0.5), 0.0)), 40.0,
                7.0, 0.005)
    row = {"name": "E-F", "window": (5.0, 10.0), "peak_m": (0.002, 0.005)}
    w = _where_worse(row, base, mb)
    assert w["segment"] == "E-F" and w["joint"] == 4 and w["t_s"] == pytest.approx(7.0)
    assert w["error_at_peak_deg"] == pytest.approx((0.05, 0.5))
    assert w["error_before_deg"] == pytest.approx((0.3, 0.1))
    # sign changes inside [5, 10]: every 1/10 s -> 50 in 5 s; every 1/40 s -> 200 in 5 s
    assert w["sign_changes_per_s"] == pytest.approx((10.0, 40.0), rel=0.03)
    # a model-based peak under 1.5x the thesis design's, or within 1 mm of it, is not explained
    assert _where_worse({**row, "peak_m": (0.002, 0.0029)}, base, mb) is None
    assert _where_worse({**row, "peak_m": (0.0005, 0.0014)}, base, mb) is None
