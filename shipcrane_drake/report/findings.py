"""The thesis's findings, measured on our runs, and the summary table (Chapter 4).

:func:`measure_findings` judges the thesis's qualitative findings of one
study from its variants' metrics (friction compensation vs none and vs a
frictionless plant, Fig. 4.5; ship motion compensated and not vs none,
Fig. 4.13; repeatability with and without compensation, Table 4.5; the
square-wave response, Fig. 4.9; the extracted friction model, Table 4.8);
:func:`variant_roles` tells which variant plays which part from the
switches in its metrics. :func:`summary_rows` are the rows of the report's
summary table: each target of the study (Tables 4.1, 4.3; Sec. 4.3.3-4.3.6)
against the thesis's result and ours. :func:`gains_summary` is a study's
gains (metrics.json's "gains": the table that ran and its source) and their
loop analysis at the start pose (``gains/loop_analysis.py``, the figures of
``shipcrane gains analyse``). Every number comes from the runs' metrics,
:mod:`shipcrane_drake.studies.metrics` and the loop analysis, never from the
figures.

A run that ended before its commands did (quick mode's shortened runs, a
``duration_s`` override) has truncated segments (``truncated`` in their
metrics): a target over them is shown truncated (``"pass": None``,
``"truncated": True``), neither passed nor failed (:func:`truncation_note`).
"""

import math
import re
from typing import Optional

import numpy as np

from shipcrane_drake.gains.loop_analysis import analyse_gains
from shipcrane_drake.gains.selection import joint_gains_of_record
from shipcrane_drake.model.arm import arm_of_record
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.report.document import fmt_cm, fmt_deg, fmt_list, fmt_mm, fmt_ratio, is_finite
from shipcrane_drake.scenarios.scenario import SCENARIO_TARGET_SOURCE
from shipcrane_drake.studies.metrics import axis_track, step_response_fractions, unit


def _ratio(a, b):
    """a / b, or None where either is missing or not finite or b is 0."""
    if a is None or b is None or not is_finite(a) or not is_finite(b) or b == 0:
        return None
    return float(a) / float(b)


_SPAN = re.compile(r"^([A-Z])\s*-\s*([A-Z])")


def _span_of(segment_names: list[str]) -> Optional[str]:
    """'A-E' for segments A-B ... D-E raise."""
    first, last = _SPAN.match(segment_names[0] or ""), _SPAN.match(segment_names[-1] or "")
    return f"{first.group(1)}-{last.group(2)}" if first and last else None


def target_label(name, source) -> str:
    """How the report names a target: a thesis preset by its table, a scenario's own by its name."""
    return source if source != SCENARIO_TARGET_SOURCE else f"{name}: scenario"


def variant_roles(scenario, results_by_variant: dict) -> dict:
    """role -> variant name: base (the first), no_compensation, frictionless,
    ship_uncompensated, no_ship (from the variants' switches in the metrics)."""
    roles = {}
    base_name = scenario.variants[0].name
    base = results_by_variant.get(base_name)
    if base is None:
        return roles
    roles["base"] = base_name
    bm = base["metrics"]
    for name, result in results_by_variant.items():
        if name == base_name:
            continue
        m = result["metrics"]
        if m["plant_friction"] and not m["friction_compensation"] and bm["friction_compensation"]:
            roles.setdefault("no_compensation", name)
        elif not m["plant_friction"] and bm["plant_friction"]:
            roles.setdefault("frictionless", name)
        elif bm["ship_motion"] and not m["ship_motion"]:
            roles.setdefault("no_ship", name)
        elif bm["ship_motion"] and m["ship_motion"] and bm["ship_compensation"] and not m["ship_compensation"]:
            roles.setdefault("ship_uncompensated", name)
    return roles


def model_based_name(scenario, results_by_variant: dict) -> Optional[str]:
    """The variant that ran ``controller: model_based`` beside a thesis-design main variant, or None."""
    base = results_by_variant.get(scenario.variants[0].name)
    if base is None or base["metrics"].get("controller", "thesis") != "thesis":
        return None
    for name, result in results_by_variant.items():
        if result["metrics"].get("controller") == "model_based":
            return name
    return None


def _segment_means(record, segments) -> dict:
    """segment name -> mean translational error (m) over its window, from a run's stored errors."""
    if record is None or "error__translational_m" not in record.series:
        return {}
    t, e = record.series["error__t"], record.series["error__translational_m"]
    out = {}
    for s in segments:
        inside = (t >= s["start_s"]) & (t <= s["end_s"] + 1e-9)
        if inside.any():
            out[s["name"]] = float(e[inside].mean())
    return out


def model_based_comparison(scenario, results_by_variant: dict, records: dict) -> Optional[dict]:
    """Per segment, the thesis design (the main variant) beside the model-based variant.

    Returns None without both results; else {"base", "model_based", "rows"},
    each row {name, peak_m: (base, model-based), mean_m: (...), orientation_deg:
    (...)} (means from the stored error series; None where missing), then
    a row "all" of the whole runs.
    """
    other = model_based_name(scenario, results_by_variant)
    if other is None:
        return None
    base_name = scenario.variants[0].name
    base, mb = results_by_variant[base_name]["metrics"], results_by_variant[other]["metrics"]
    means = [_segment_means(records.get(name), m["segments"]) for name, m in ((base_name, base), (other, mb))]
    mb_segments = {s["name"]: s for s in mb["segments"]}
    rows = []
    for s in base["segments"]:
        t = mb_segments.get(s["name"])
        if t is None:
            continue
        rows.append({"name": s["name"], "window": (s["start_s"], s["end_s"]),
                     "peak_m": (s["peak_translational_error_m"], t["peak_translational_error_m"]),
                     "mean_m": (means[0].get(s["name"]), means[1].get(s["name"])),
                     "orientation_deg": (s["peak_orientation_error_deg"], t["peak_orientation_error_deg"])})
    worse = [w for w in (_where_worse(s, records.get(base_name), records.get(other)) for s in rows) if w]
    rows.append({"name": "all",
                 "peak_m": (base["peak_translational_error_m"], mb["peak_translational_error_m"]),
                 "mean_m": (base["mean_translational_error_m"], mb["mean_translational_error_m"]),
                 "orientation_deg": (base["peak_orientation_error_deg"], mb["peak_orientation_error_deg"])})
    return {"base": base_name, "model_based": other, "rows": rows, "worse": worse}


# A segment is explained when the model-based peak exceeds the thesis design's by this factor and by
# more than 1 mm: smaller differences are within the run-to-run spread of the estimators' hunting.
WORSE_RATIO, WORSE_MIN_M = 1.5, 1e-3


def _where_worse(row: dict, base_record, mb_record) -> Optional[dict]:
    """Where the model-based peak is clearly the higher, the joint that carries it, measured from both logs.

    Returns None unless the peak ratio is over WORSE_RATIO and the difference over WORSE_MIN_M; else
    {segment, peak_m: (base, mb), t_s (the model-based peak's time), joint (1-based), and per run
    (base, mb): error_at_peak_deg (q_desired - q at the model-based peak's time), error_before_deg
    (the mean of q_desired - q over the second before the segment starts: what the joint carries
    into it), sign_changes_per_s (of the joint's velocity over the segment: hunting between stick
    and slip)}. The joint is the revolute joint with the largest |q_desired - q| at that peak.
    """
    base_peak, mb_peak = row["peak_m"]
    if not base_peak or mb_peak is None or mb_peak < WORSE_RATIO * base_peak or mb_peak - base_peak < WORSE_MIN_M:
        return None
    series = [getattr(r, "series", None) for r in (base_record, mb_record)]
    if row.get("window") is None or any(
            s is None or not {"joint_state", "q_desired", "error__t"} <= set(s) for s in series):
        return None
    start, end = row["window"]
    te, et = series[1]["error__t"], series[1]["error__translational_m"]
    inside = (te >= start) & (te <= end + 1e-9)
    if not inside.any():
        return None
    t_peak = float(te[inside][np.argmax(et[inside])])
    revolute = np.flatnonzero(~np.asarray(arm_of_record(getattr(base_record, "metrics", None) or {}).is_prismatic()))

    def joint_error(s):  # rad, one column per joint
        return s["q_desired"] - s["joint_state"][:, :s["q_desired"].shape[1]]

    def at(s, t):
        return int(np.argmin(np.abs(s["joint_state__t"] - t)))

    joint = int(revolute[np.argmax(np.abs(joint_error(series[1])[at(series[1], t_peak), revolute]))])
    n = series[1]["q_desired"].shape[1]
    per_run = {"error_at_peak_deg": [], "error_before_deg": [], "sign_changes_per_s": []}
    for s in series:
        t, e = s["joint_state__t"], np.degrees(joint_error(s)[:, joint])
        before = (t >= start - 1.0) & (t < start)
        during = (t >= start) & (t <= end + 1e-9)
        velocity = s["joint_state"][during, n + joint]
        per_run["error_at_peak_deg"].append(float(e[at(s, t_peak)]))
        per_run["error_before_deg"].append(float(e[before].mean()) if before.any() else math.nan)
        per_run["sign_changes_per_s"].append(
            float(np.count_nonzero(np.diff(np.sign(velocity)) != 0) / max(end - start, 1e-9)))
    return {"segment": row["name"], "peak_m": (base_peak, mb_peak), "t_s": t_peak, "joint": joint + 1,
            **{k: tuple(v) for k, v in per_run.items()}}


def is_truncated(metrics: dict) -> bool:
    """The run ended before every commanded segment finished, and was not stopped (a shorter run)."""
    return not metrics.get("complete", True) and metrics.get("stop") is None


def truncation_note(metrics: dict) -> str:
    """'' for a complete or stopped run; else where the run ended, which segments it cut and which did not run."""
    if not is_truncated(metrics):
        return ""
    cut = [f"{s['name']} cut at {s['end_s']:.1f} s of {s['start_s']:.1f}-{s.get('scheduled_end_s', s['end_s']):.1f} s"
           for s in metrics.get("segments", []) if s.get("truncated")]
    not_run = metrics.get("segments_not_run", [])
    details = cut[:3] + ([f"{len(cut) - 3} more cut"] if len(cut) > 3 else [])
    details += [f"{len(not_run)} segment(s) not run"] if not_run else []
    text = f"truncated at {metrics['sim_time_s']:.1f} s"
    return text + (" (" + "; ".join(details) + ")" if details else "")


def misses_a_target(metrics: dict) -> bool:
    """The run missed a target: a segment judged over what ran missed its own, the
    run was stopped, or (a complete run) ``meets_targets`` is false."""
    if any(s.get("meets_target") is False for s in metrics.get("segments", [])):
        return True
    if metrics.get("stop") is not None:
        return True
    return not is_truncated(metrics) and not metrics["meets_targets"]


def _finding(study, name, thesis, ours, criterion, reproduced, numbers=None) -> dict:
    verdict = {True: "reproduced", False: "NOT reproduced", None: "not judged"}[reproduced]
    numbers = numbers or {}
    values = [value(key, number, _unit_of(key)) for key, number in numbers.items()
              if isinstance(number, (int, float)) and not isinstance(number, bool)]
    return {"study": study, "finding": name, "thesis": thesis, "ours": ours, "criterion": criterion,
            "reproduced": reproduced, "verdict": verdict, "numbers": numbers, "values": values}


def _unit_of(key: str) -> str:
    """The unit of a finding's number, from its name: *_m metres, *_deg degrees, *percent* %, else 1."""
    if key.endswith("_m"):
        return "m"
    if key.endswith("_deg"):
        return "deg"
    return "%" if "percent" in key else "1"


def _segment_ratio(base, other):
    """(largest per-segment ratio other/base of the peak translational errors, segment)."""
    peaks = {s["name"]: s["peak_translational_error_m"] for s in base["segments"]}
    best = (None, None)
    for s in other["segments"]:
        r = _ratio(s["peak_translational_error_m"], peaks.get(s["name"]))
        if r is not None and (best[0] is None or r > best[0]):
            best = (r, s["name"])
    return best


def step_fraction(record, axis) -> Optional[float]:
    """Resolution: the mean fraction of each commanded step a run travelled along
    ``axis`` (Fig. 4.9), from its folder (``load_run``); None without the axis error."""
    if "error__axis_error_m" not in record.series:
        return None
    t, x_ref = record.signal("x_reference")
    commanded, actual = axis_track(x_ref, unit(axis), record.series["error__axis_error_m"])
    values = [f for _, f in step_response_fractions(t[: len(commanded)], commanded, actual,
                                                      record.metrics.get("segments", []))]
    return sum(values) / len(values) if values else None


def measure_findings(scenario, results_by_variant: dict, records: dict) -> list[dict]:
    """The thesis's qualitative findings of one study, measured on our runs."""
    study = scenario.name
    roles = variant_roles(scenario, results_by_variant)
    if "base" not in roles:
        return []
    base = results_by_variant[roles["base"]]["metrics"]
    findings = []
    thesis = thesis_results()
    mm = 1000.0

    if "no_compensation" in roles:
        other = results_by_variant[roles["no_compensation"]]["metrics"]
        peak_ratio = _ratio(other["peak_translational_error_m"], base["peak_translational_error_m"])
        mean_ratio = _ratio(other["mean_translational_error_m"], base["mean_translational_error_m"])
        seg_ratio, seg_name = _segment_ratio(base, other)
        exceeds = misses_a_target(other)  # a shortened (quick) run: over what ran
        numbers = {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio, "max_segment_ratio": seg_ratio,
                   "max_segment": seg_name, "no_compensation_exceeds_target": exceeds}
        ours = (
            f"without compensation peak {fmt_cm(other['peak_translational_error_m'])} vs "
            f"{fmt_cm(base['peak_translational_error_m'])} ({fmt_ratio(peak_ratio)}), mean ratio {fmt_ratio(mean_ratio)}; "
            f"largest per-segment ratio {fmt_ratio(seg_ratio)} ({seg_name}); "
            f"without compensation the targets are {'missed' if exceeds else 'still met'}"
        )
        if scenario.analysis == "repeatability":
            pass  # judged on the final errors below
        elif study == "heavy-payload" or scenario.thesis_result == "heavy-payload":
            ok = seg_ratio is not None and seg_ratio >= 5 and peak_ratio is not None and peak_ratio >= 2 and exceeds
            findings.append(_finding(
                study, "friction compensation vs none",
                "without compensation the error grows 'by nearly a factor of 10 in some parts' and exceeds the "
                "target (Fig. 4.5)", ours,
                "peak ratio >= 2 (several-fold), largest per-segment ratio >= 5 (nearly 10x in parts), "
                "uncompensated run misses its targets", ok, numbers))
        elif scenario.analysis == "resolution":
            pass  # judged on the step response below
        else:
            findings.append(_finding(
                study, "friction compensation vs none",
                "not run by the thesis for this task (Sec. 4.3.1 and 4.4: compensation is critical)", ours,
                "informational", None, numbers))

    if "frictionless" in roles:
        other = results_by_variant[roles["frictionless"]]["metrics"]
        peak_ratio = _ratio(base["peak_translational_error_m"], other["peak_translational_error_m"])
        mean_ratio = _ratio(base["mean_translational_error_m"], other["mean_translational_error_m"])
        ok = None
        if peak_ratio is not None and mean_ratio is not None:
            ok = 0.8 <= peak_ratio <= 1.25 and 0.8 <= mean_ratio <= 1.25
        findings.append(_finding(
            study, "compensated vs frictionless plant",
            "'the friction compensation allows the mechanical system to behave very nearly like a frictionless "
            "system' (Fig. 4.5): ratio ~1",
            f"compensated / frictionless: peak {fmt_cm(base['peak_translational_error_m'])} / "
            f"{fmt_cm(other['peak_translational_error_m'])} = {fmt_ratio(peak_ratio)}, mean ratio {fmt_ratio(mean_ratio)}",
            "peak and mean ratios within 0.8-1.25", ok, {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio}))

    if "no_ship" in roles:
        none = results_by_variant[roles["no_ship"]]["metrics"]
        if "ship_uncompensated" in roles:
            unc = results_by_variant[roles["ship_uncompensated"]]["metrics"]
            ratio = _ratio(unc["peak_translational_error_m"], none["peak_translational_error_m"])
            seg_ratio, seg_name = _segment_ratio(none, unc)
            findings.append(_finding(
                study, "uncompensated ship motion vs no ship motion",
                "'without compensation, the peak tracking error is nearly doubled' (Fig. 4.13): ratio ~2",
                f"peak {fmt_cm(unc['peak_translational_error_m'])} vs {fmt_cm(none['peak_translational_error_m'])}: "
                f"{fmt_ratio(ratio)} (mean ratio {fmt_ratio(_ratio(unc['mean_translational_error_m'], none['mean_translational_error_m']))}, "
                f"largest per-segment peak ratio {fmt_ratio(seg_ratio)} in {seg_name})",
                "peak ratio within 1.5-2.5", None if ratio is None else 1.5 <= ratio <= 2.5,
                {"peak_ratio": ratio, "max_segment_ratio": seg_ratio, "max_segment": seg_name}))
        peak_ratio = _ratio(base["peak_translational_error_m"], none["peak_translational_error_m"])
        mean_ratio = _ratio(base["mean_translational_error_m"], none["mean_translational_error_m"])
        # "virtually identical": within 2 % on the peak and 5 % on the mean. A 10 % band passed the deck's
        # pitch and roll swapped in the compensation (1.080 / 1.485 on the full run; tests/test_studies.py).
        ok = None if peak_ratio is None or mean_ratio is None else (
            0.98 <= peak_ratio <= 1.02 and 0.95 <= mean_ratio <= 1.05)
        findings.append(_finding(
            study, "compensated ship motion vs no ship motion",
            "'the peak and average tracking errors ... are virtually identical to those in the case with no ship "
            "motion' (Fig. 4.13): ratio ~1",
            f"peak {fmt_cm(base['peak_translational_error_m'])} vs {fmt_cm(none['peak_translational_error_m'])}: "
            f"{fmt_ratio(peak_ratio)}, mean ratio {fmt_ratio(mean_ratio)}",
            "peak ratio within 0.98-1.02 and mean ratio within 0.95-1.05", ok,
            {"peak_ratio": peak_ratio, "mean_ratio": mean_ratio}))

    if scenario.analysis == "repeatability":
        findings.append(_finding(
            study, "repeatability with compensation",
            f"max {mm * thesis.results['repeatability'].max_final_error_m:.1f} mm, mean "
            f"{mm * thesis.results['repeatability'].mean_final_error_m:.1f} mm (Table 4.5); target mean < "
            f"{mm * thesis.targets['repeatability_mean'].translational_m:g} mm",
            f"{len(base.get('final_errors_m', []))} moves: max {fmt_mm(base.get('max_final_error_m'))}, "
            f"mean {fmt_mm(base.get('mean_final_error_m'))}",
            f"mean final error < {mm * thesis.targets['repeatability_mean'].translational_m:g} mm",
            bool(base.get("meets_repeatability_target")),
            {"max_m": base.get("max_final_error_m"), "mean_m": base.get("mean_final_error_m")}))
        if "no_compensation" in roles:
            other = results_by_variant[roles["no_compensation"]]["metrics"]
            ratio = _ratio(other.get("mean_final_error_m"), base.get("mean_final_error_m"))
            target = thesis.targets["repeatability_mean"].translational_m
            ok = None if ratio is None else (ratio >= 5 and other.get("mean_final_error_m", 0) > target)
            findings.append(_finding(
                study, "repeatability without compensation",
                f"max {mm * thesis.results['repeatability'].max_final_error_uncompensated_m:.1f} mm, mean "
                f"{mm * thesis.results['repeatability'].mean_final_error_uncompensated_m:.1f} mm (Table 4.5): "
                f"~13x the compensated mean, above the {mm * target:g} mm target",
                f"{len(other.get('final_errors_m', []))} moves: max {fmt_mm(other.get('max_final_error_m'))}, "
                f"mean {fmt_mm(other.get('mean_final_error_m'))}; mean ratio to compensated {fmt_ratio(ratio)}",
                f"mean ratio >= 5 and uncompensated mean > {mm * target:g} mm", ok, {"mean_ratio": ratio}))

    if scenario.analysis == "resolution":
        fractions = {name: step_fraction(record, scenario.resolution_axis) for name, record in records.items()}
        base_fraction = fractions.get(roles["base"])
        base_peak = base.get("peak_axis_error_m")
        findings.append(_finding(
            study, "resolution with compensation",
            "tracks the 1 cm square wave with < 3 mm error (Fig. 4.9)",
            f"peak error along the axis {fmt_mm(base_peak)}, peak translational {fmt_mm(base['peak_translational_error_m'])}; "
            f"travels {'-' if base_fraction is None else f'{100 * base_fraction:.0f} %'} of each commanded step",
            f"peak error < {mm * thesis.targets['resolution'].translational_m:g} mm",
            None if base_peak is None else base["peak_translational_error_m"] < thesis.targets["resolution"].translational_m,
            {"step_fraction": base_fraction}))
        if "no_compensation" in roles:
            other = results_by_variant[roles["no_compensation"]]["metrics"]
            fraction = fractions.get(roles["no_compensation"])
            findings.append(_finding(
                study, "resolution without compensation",
                "'the control system is virtually unresponsive to a 1cm Cartesian trajectory at this frequency' (Fig. 4.9)",
                f"travels {'-' if fraction is None else f'{100 * fraction:.0f} %'} of each commanded step "
                f"(compensated: {'-' if base_fraction is None else f'{100 * base_fraction:.0f} %'}); "
                f"peak error along the axis {fmt_mm(other.get('peak_axis_error_m'))}",
                "mean fraction of each step travelled < 25 %", None if fraction is None else fraction < 0.25,
                {"step_fraction": fraction}))

    if scenario.analysis == "friction_extraction":
        value = base.get("mean_percent_error")
        target = base.get("target_percent_error")
        findings.append(_finding(
            study, "extracted friction model accuracy (Eq. 4.4)",
            f"mean error {thesis.results['friction-extraction'].mean_percent_error:g} % (Table 4.8): "
            "'better than 99% accuracy'",
            f"mean error {'-' if value is None else f'{value:.3g} %'}; fitted sigma "
            f"{fmt_list(base.get('fitted_sigma'))} vs true {fmt_list(base.get('true_sigma'))}",
            f"mean error < {target:g} %" if target else "informational",
            None if value is None or not target else value < target, {"mean_percent_error": value}))

    if scenario.analysis == "tracking" and study in ("heavy-payload", "light-payload"):
        if study == "heavy-payload":
            value = base["peak_orientation_error_deg"]
            findings.append(_finding(
                study, "orientation error", "'the peak angular tracking error is less than 1 deg' (Sec. 4.3.1)",
                f"peak orientation error {fmt_deg(value)}", "< 1 deg", value < 1.0, {"peak_deg": value}))
        else:
            joints = base.get("peak_joint_error_deg") or []  # deg, metres for the prismatic joint 3
            if joints:
                prismatic = arm_of_record(base).is_prismatic()
                value, joint = max((v, j + 1) for j, v in enumerate(joints) if not prismatic[j])
                per_joint = ", ".join(
                    f"q{j + 1} {1000 * v:.2f} mm" if prismatic[j] else f"q{j + 1} {v:.2f} deg"
                    for j, v in enumerate(joints))
                findings.append(_finding(
                    study, "peak joint error", "1.04 deg, in joint 6 during B-C (Sec. 4.3.2)",
                    f"{value:.2f} deg in joint {joint} ({per_joint})",
                    "informational", None, {"peak_deg": value, "joint": joint}))
    return findings


def value(quantity: str, number, unit: str, target=None, meets=None) -> dict:
    """One result as numbers (summary.json, schema 2): lengths in m, angles in deg, errors of
    Eq. 4.4 in %; ``target`` the bound it is judged against (None: not judged), ``meets`` the
    verdict (None: not judged, e.g. a shortened run)."""
    finite = number is not None and is_finite(number)
    return {"quantity": quantity, "value": float(number) if finite else None, "unit": unit,
            "target": None if target is None else float(target), "meets": meets}


def summary_rows(scenario, results_by_variant: dict, errors: dict) -> list[dict]:
    """Rows of the summary table for one study (its main variant).

    Each row has the text the report prints ("target", "thesis", "ours", "pass")
    and its numbers, ``values`` (:func:`value`: {quantity, value, unit,
    target, meets}); ``target_key`` names the target a judged row is judged on
    (data/thesis_results.yaml ``targets``, or the scenario's own)."""
    data = thesis_results()
    thesis = data.results.get(scenario.thesis_result)
    base_name = scenario.variants[0].name
    base = results_by_variant.get(base_name)
    rows = []
    source = thesis.source if thesis else "-"

    def row(measure, target, thesis_text, ours, passed, truncated=False, key=None, values=()):
        rtf = None if base is None else base["metrics"]["realtime_factor"]
        rows.append({"study": f"{scenario.study} {scenario.name}", "scenario": scenario.name, "measure": measure,
                     "target": target,
                     "thesis": thesis_text, "ours": ours, "pass": None if truncated else passed,
                     "truncated": truncated, "realtime_factor": rtf, "target_key": key,
                     "values": [dict(v) for v in values]})

    if base is None:
        row("(all)", "-", "-", f"FAILED: {errors.get(base_name, 'not run')}", None)
        return rows
    m = base["metrics"]
    segments = {s["name"]: s for s in m["segments"]}
    single = len(scenario.segment_targets) == 1
    stopped = m.get("stop") is not None
    shortened = is_truncated(m)  # the run ended before its commands (not stopped)
    not_run = set(m.get("segments_not_run", []))
    targets = scenario.target_table()
    for group in scenario.segment_targets:
        target = targets[group.target]
        present = [segments[n] for n in group.segments if n in segments]
        span = _span_of(group.segments) if group.segments else None
        label = f"motions {span}" if span and len(group.segments) > 1 else ", ".join(group.segments[:3]) + (
            " ..." if len(group.segments) > 3 else "")
        if scenario.analysis == "resolution":
            label = "square-wave edges"
        thesis_text, thesis_peak = "-", None
        if thesis is not None:
            if span and span in thesis.segment_peaks_m:
                thesis_peak = thesis.segment_peaks_m[span]
                thesis_text = f"{fmt_cm(thesis_peak)} peak ({thesis.source})"
            elif single and thesis.peak_translational_m is not None:
                thesis_peak = thesis.peak_translational_m
                thesis_text = f"{fmt_cm(thesis_peak)} peak ({thesis.source})"
                if scenario.analysis == "resolution":
                    thesis_text = f"< {fmt_mm(thesis.peak_translational_m)} ({thesis.source})"
        if not present:
            row(label, f"{fmt_cm(target.translational_m)}, {target.orientation_deg:g} deg ({target_label(target.name, target.source)})",
                thesis_text, "not reached in this run", None)
            continue
        peak_t = max(s["peak_translational_error_m"] for s in present)
        peak_o = max(s["peak_orientation_error_deg"] for s in present)
        passed = all(s["meets_target"] for s in present) and not stopped
        partial = "" if len(present) == len(group.segments) else f" ({len(present)}/{len(group.segments)} segments run)"
        cut = [s["name"] for s in present if s.get("truncated")]
        truncated = not stopped and bool(cut or not_run.intersection(group.segments))
        if cut:
            partial += f" ({', '.join(cut[:3])}{' ...' if len(cut) > 3 else ''} cut at {m['sim_time_s']:.1f} s)"
        row(label, f"{fmt_cm(target.translational_m)}, {target.orientation_deg:g} deg "
            f"({target_label(target.name, target.source)})", thesis_text,
            f"{fmt_cm(peak_t)}, {fmt_deg(peak_o)}{partial}", passed, truncated, key=group.target,
            values=(value("peak_translational_error", peak_t, "m", target.translational_m,
                          None if truncated else all(s["peak_translational_error_m"] <= target.translational_m
                                                     for s in present) and not stopped),
                    value("peak_orientation_error", peak_o, "deg", target.orientation_deg,
                          None if truncated else all(s["peak_orientation_error_deg"] <= target.orientation_deg
                                                     for s in present) and not stopped),
                    value("thesis_peak_translational_error", thesis_peak, "m")))
    if thesis is not None and thesis.mean_translational_m is not None:
        row("all motions: peak / mean", "-",
            f"{fmt_cm(thesis.peak_translational_m)} / {fmt_cm(thesis.mean_translational_m)} ({source})",
            f"{fmt_cm(m['peak_translational_error_m'])} / {fmt_cm(m['mean_translational_error_m'])}", None,
            values=(value("peak_translational_error", m["peak_translational_error_m"], "m"),
                    value("mean_translational_error", m["mean_translational_error_m"], "m"),
                    value("thesis_peak_translational_error", thesis.peak_translational_m, "m"),
                    value("thesis_mean_translational_error", thesis.mean_translational_m, "m")))
    if scenario.analysis == "repeatability":
        target = data.targets["repeatability_mean"]
        meets = bool(m.get("meets_repeatability_target"))
        row("final error after each move: max / mean", f"mean < {fmt_mm(target.translational_m)} ({target.source})",
            f"{fmt_mm(thesis.max_final_error_m)} / {fmt_mm(thesis.mean_final_error_m)} ({source})" if thesis else "-",
            f"{fmt_mm(m.get('max_final_error_m'))} / {fmt_mm(m.get('mean_final_error_m'))} "
            f"({len(m.get('final_errors_m', []))} moves)", meets, shortened, key="repeatability_mean",
            values=(value("max_final_error", m.get("max_final_error_m"), "m"),
                    value("mean_final_error", m.get("mean_final_error_m"), "m", target.translational_m,
                          None if shortened else meets)))
    if scenario.analysis == "resolution" and "peak_axis_error_m" in m:
        row("peak error along the axis", "-", "-", fmt_mm(m["peak_axis_error_m"]), None,
            values=(value("peak_axis_error", m["peak_axis_error_m"], "m"),))
    if scenario.analysis == "friction_extraction":
        error, target = m.get("mean_percent_error"), m.get("target_percent_error")
        meets = None if error is None or not target else error < target
        row("Eq. 4.4 mean error of the extracted model", f"< {target:g} % (Sec. 4.3.6)" if target else "-",
            f"{thesis.mean_percent_error:g} % ({source})" if thesis and thesis.mean_percent_error is not None else "-",
            "-" if error is None else f"{error:.3g} %", meets, shortened, key="friction_extraction",
            values=(value("eq_4_4_mean_error", error, "%", target, None if shortened else meets),))
    if scenario.analysis == "tracking" and m.get("ship_motion") and thesis is not None and thesis.note:
        row("vs no ship motion", "-", f"{thesis.note} ({source})", "see the findings below", None)
    return rows


# --------------------------------------------------------------------------
# The gains that ran and their loop analysis
# --------------------------------------------------------------------------
LOOP_MODELS = {"no filter": "design: F(s) = s", "filter": "as simulated: Eq. 2.10 filter",
               "filter + torque loop": "as simulated: Eq. 2.10 filter, Eq. 3.14 torque loop"}


def _loop_numbers(variant) -> dict:
    return {"zeta": variant.zeta, "natural_frequency_rad_s": variant.natural_frequency_rad_s,
            "bandwidth_rad_s": variant.bandwidth_rad_s, "gain_margin_upper": variant.gain_margin_upper,
            "gain_margin_lower": variant.gain_margin_lower, "phase_margin_deg": variant.phase_margin_deg,
            "crossover_rad_s": variant.crossover_rad_s}


def gains_summary(scenario, results_by_variant: dict) -> Optional[dict]:
    """A study's gains (its main variant's metrics.json "gains") and their loop analysis at the start pose.

    Per joint, for the design model (F(s) = s, as the thesis tuned) and the
    loop as simulated (the Eq. 2.10 filter, and the Eq. 3.14 torque loop on
    joints 1-3): damping, -3 dB bandwidth, gain and phase margins
    (``loop_analysis.analyse_gains``; loads python-control). ``others``: the
    variants that ran other gains (none in the bundled studies). None
    without a main-variant result that records its gains.
    """
    base_name = scenario.variants[0].name
    base = results_by_variant.get(base_name)
    record = None if base is None else base["metrics"].get("gains")
    if record is None:
        return None
    config = scenario.diagram_config(scenario.variants[0])
    q0 = config.start_configuration()
    if scenario.start_from is not None:
        pose = f"where {scenario.start_from.scenario} leaves the arm after {scenario.start_from.through_segment}"
    else:
        pose = "start_q" if config.start_q else config.start_pose
    analysis = analyse_gains(config.arm_model(), config.payload_choice(), q0, joint_gains_of_record(record), pose_label=pose)
    joints = []
    for joint in analysis.joints:
        models = {"design": _loop_numbers(joint.design), "implemented": _loop_numbers(joint.implemented)}
        joints.append({"joint": joint.joint, "inertia": joint.inertia, "models": models,
                       "implemented_model": LOOP_MODELS[joint.implemented.name]})
    table = {k: record[k] for k in ("kp", "ki", "kd1", "kd2", "integral_limits")}
    others = [name for name, result in results_by_variant.items() if name != base_name
              and {k: result["metrics"].get("gains", {}).get(k) for k in ("source", *table)}
              != {"source": record["source"], **table}]
    return {"variant": base_name, "choice": record["choice"], "source": record["source"],
            "description": record["description"], "integral_limits_source": record["integral_limits_source"],
            "table": table, "units": record["units"], "design": record["design"],
            "payload": analysis.payload, "payload_mass_kg": analysis.payload_mass_kg, "pose": pose,
            "q": [float(v) for v in q0], "prismatic": list(analysis.prismatic), "joints": joints, "others": others}
