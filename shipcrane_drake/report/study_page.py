"""A study's page of the report: what ran, its gains by name, its numbers, findings and figures.

The main page (``report.md``) carries the verdict and the summary; each study's
detail is here, in ``OUT/study-<scenario>.md`` (and ``.html``), beside the main
page so that the run folders' figures keep their relative paths.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Callable, Optional

from shipcrane_drake.report.document import Document, fmt_cm, fmt_deg, fmt_list, fmt_mm, fmt_pass
from shipcrane_drake.report.findings import is_truncated, target_label, truncation_note
from shipcrane_drake.report.gains_page import gains_reference, set_of
from shipcrane_drake.report.outputs import RUN_LOG  # noqa: F401  (the run folders' log, linked from failures)
from shipcrane_drake.report.pages import MAIN_PAGE

# Per-segment tables longer than this are folded (the repeatability test's 50 moves and returns).
FOLD_ROWS = 20

# The caption of each figure (file stem); the thesis figure it stands for is
# appended (``thesis_figure``, kind = the stem, "path" for path_3d).
FIGURE_CAPTIONS = {
    "path_3d": "End-effector path in base coordinates: commanded, and the error magnified and coloured by its size",
    "translational_error": "Translational tracking error, per-segment targets dashed",
    "orientation_error": "Orientation tracking error",
    "joint_positions": "Joint positions, desired vs actual",
    "joint_errors": "Joint tracking errors",
    "ship_motion": "Ship motion measured by the base sensors",
    "square_wave": "Square-wave response along the axis and the error along it",
    "repeatability_scatter": "Position after each return and settling, relative to the start",
    "repeatability_final_errors": "Final error after each move",
    "comparison_translational_error": "Translational error of all variants",
    "comparison_orientation_error": "Orientation error of all variants",
    "comparison_square_wave": "Square-wave response with and without friction compensation",
    "comparison_repeatability_scatter": "Positions after each return, with and without friction compensation",
    "comparison_repeatability_final_errors": "Final errors per move, with and without friction compensation",
}

# Figures of the main variant shown inline, in this order (the others are linked).
INLINE_FIGURES = ("path_3d", "translational_error", "orientation_error", "joint_positions", "square_wave",
                  "repeatability_scatter", "ship_motion")

ESTIMATOR_NOTE_HEADING = "How to read this"


def rel(path: Path, out_dir: Path) -> str:
    return Path(os.path.relpath(path, out_dir)).as_posix()


def study_title(scenario) -> str:
    return f"{scenario.study} {scenario.name}: {scenario.description}"


def figure_caption(name: str, scenario: str, variant: Optional[str]) -> str:
    # deferred: matplotlib loads only when a report is written (the CLI imports this module at start)
    from shipcrane_drake.viz.plots.figure_parts import thesis_figure

    stem = Path(name).stem
    match = re.match(r"fig_4_(\d+)_", stem)
    if match:
        text = f"Thesis Fig. 4.{match.group(1)}: friction model extraction, " + stem.split("_", 3)[-1].replace("_", " ")
    elif stem in FIGURE_CAPTIONS:
        kind = "path" if stem == "path_3d" else stem
        text = f"{FIGURE_CAPTIONS[stem]} {thesis_figure(scenario, kind)}".strip()
    else:
        text = stem.replace("_", " ")
    return f"{scenario}" + (f" [{variant}]" if variant else "") + f": {text}"


def _what_ran(scenario, scenario_jobs, out_dir: Path) -> list[str]:
    what = []
    for job, result in scenario_jobs:
        variant = scenario.variant(job.variant)
        m = result.get("metrics")
        if m:
            text = (f"**{job.variant}**: {variant.description or '-'}; payload {m['payload']} "
                    f"({m['payload_kg']:.0f} kg, {m['payload_lb']:.0f} lb); {m['sim_time_s']:.1f} s simulated in "
                    f"{m['wall_time_s']:.1f} s ({m['realtime_factor']:.2f}x real time)"
                    + (f"; stopped early: {m['stop_reason']}" if m.get("stop") else "")
                    + (f"; **{truncation_note(m)}**" if is_truncated(m) else ""))
        else:
            text = (f"**{job.variant}**: {variant.description or '-'}; **FAILED**: {result.get('error', 'no result')} "
                    f"(see `{rel(job.directory, out_dir)}/{RUN_LOG}`)")
        if result.get("quick_changes"):
            text += "; quick: " + ", ".join(result["quick_changes"])
        text += f" ([folder]({rel(job.directory, out_dir)}/))"
        what.append(text)
    return what


def _segment_table(doc: Document, variant: str, m: dict) -> None:
    """Per segment of the main variant; target columns only where a segment has a target."""
    segments = m["segments"]
    judged = any(s.get("target_translational_m") is not None for s in segments)
    header = ["segment", "time (s)", "peak translational"] + (["target"] if judged else []) + ["peak orientation"]
    header += ["target", "pass"] if judged else []
    rows = []
    for s in segments:
        row = [s["name"], f"{s['start_s']:.1f}-{s['end_s']:.1f}"
               + (f" (cut; of {s['scheduled_end_s']:.1f})" if s.get("truncated") else ""),
               fmt_cm(s["peak_translational_error_m"])]
        if judged:
            row.append(fmt_cm(s["target_translational_m"])
                       + (f" ({target_label(s.get('target'), s['target_source'])})" if s.get("target_source") else ""))
        row.append(fmt_deg(s["peak_orientation_error_deg"]))
        if judged:
            row += [fmt_deg(s["target_orientation_deg"]),
                    fmt_pass(s["meets_target"], s.get("truncated") and s["meets_target"] is not None)]
        rows.append(row)
    title = f"Per segment ({variant})"
    if not judged:
        title += "; no segment has a target of its own (the study is judged on the numbers below)"
    if len(rows) > FOLD_ROWS:
        doc.details(f"{title}: {len(rows)} segments", header, rows)
    else:
        doc.para(title + ":")
        doc.table(header, rows)


def _variants_table(doc: Document, scenario, scenario_jobs) -> None:
    header = ["variant", "peak translational", "mean translational", "peak orientation"]
    analysis = scenario.analysis
    if analysis == "repeatability":
        header += ["moves", "max final error", "mean final error"]
    if analysis == "resolution":
        header += ["peak error along the axis"]
    if analysis == "friction_extraction":
        header += ["Eq. 4.4 mean error", "fitted sigma", "true sigma"]
    estimators = any(((r or {}).get("metrics") or {}).get("friedland_park_loop_gain") for _, r in scenario_jobs)
    header += (["estimator loop gain"] if estimators else []) + ["meets targets", "real-time factor"]
    rows = []
    for job, result in scenario_jobs:
        m = (result or {}).get("metrics")
        if not m:
            rows.append([job.variant, "FAILED"] + ["-"] * (len(header) - 2))
            continue
        row = [job.variant, fmt_cm(m["peak_translational_error_m"]), fmt_cm(m["mean_translational_error_m"]),
               fmt_deg(m["peak_orientation_error_deg"])]
        if analysis == "repeatability":
            row += [str(len(m.get("final_errors_m", []))), fmt_mm(m.get("max_final_error_m")),
                    fmt_mm(m.get("mean_final_error_m"))]
        if analysis == "resolution":
            row += [fmt_mm(m.get("peak_axis_error_m"))]
        if analysis == "friction_extraction":
            value = m.get("mean_percent_error")
            row += ["-" if value is None else f"{value:.3g} %", fmt_list(m.get("fitted_sigma")),
                    fmt_list(m.get("true_sigma"))]
        if estimators:
            loop = m.get("friedland_park_loop_gain")  # absent without the estimators
            row += ["-" if loop is None else f"{loop['peak']:.2f}"]
        row += ["truncated" if is_truncated(m) else ("yes" if m["meets_targets"] else "**no**"),
                f"{m['realtime_factor']:.2f}x"]
        rows.append(row)
    doc.para("Variants compared:")
    doc.table(header, rows)
    if estimators:
        doc.para(f"Estimator loop gain: the peak over the run of the Friedland-Park estimators' velocity feed-through "
                 f"loop gain (Eq. 3.18), read in [the main page's note](page:{MAIN_PAGE}#{ESTIMATOR_NOTE_HEADING}); "
                 "- : estimators off.")


# A joint whose velocity changes sign this many times as often as the thesis design's hunts.
HUNTING_RATIO = 1.5


def _model_based_table(doc: Document, comparison: dict) -> None:
    """The thesis design beside the model-based variant, per segment (beyond the thesis)."""
    def pair(values, fmt):
        return [fmt(v) if v is not None else "-" for v in values]

    def ratio(values):
        return "-" if not values[0] or values[1] is None else f"{values[1] / values[0]:.2f}"

    base, other = comparison["base"], comparison["model_based"]
    doc.para(f"Per segment, the thesis design (**{base}**) beside the model-based feed-forward (**{other}**; "
             "beyond the thesis, docs/model.md \"The model-based variant\"): peak and mean translational error, "
             "peak orientation error, and the ratio model-based / thesis of the peaks:")
    doc.table(
        ["segment", f"peak ({base})", f"peak ({other})", "ratio", f"mean ({base})", f"mean ({other})",
         f"orientation ({base})", f"orientation ({other})"],
        [[r["name"]] + pair(r["peak_m"], fmt_cm) + [ratio(r["peak_m"])] + pair(r["mean_m"], fmt_cm)
         + pair(r["orientation_deg"], fmt_deg) for r in comparison["rows"]],
    )
    for w in comparison.get("worse") or []:
        base_value, mb_value = w["peak_m"]
        doc.para(
            f"**Where the model-based peak is the higher: {w['segment']}, {fmt_cm(mb_value)} against "
            f"{fmt_cm(base_value)}** (measured from both runs' logs). At that peak ({w['t_s']:.2f} s) joint "
            f"{w['joint']} is {w['error_at_peak_deg'][1]:+.2f} deg from its desired position ({base}: "
            f"{w['error_at_peak_deg'][0]:+.2f} deg). Over the second before the segment it carried "
            f"{w['error_before_deg'][1]:+.2f} deg into it ({base}: {w['error_before_deg'][0]:+.2f} deg), and "
            f"over the segment its velocity changes sign {w['sign_changes_per_s'][1]:.0f} times a second "
            f"({base}: {w['sign_changes_per_s'][0]:.0f})"
            + (": the joint hunts between stick and slip instead of following"
               if w["sign_changes_per_s"][1] > HUNTING_RATIO * w["sign_changes_per_s"][0] else "")
            + ". docs/model.md (\"The model-based variant\") gives the mechanism.")


def _design_costs_table(doc: Document, costs: dict) -> None:
    """What each design costs (report/design_costs.py), the thesis design first."""
    def where(value, joint, segment, fmt):
        return "-" if joint is None else f"{fmt(value)} (joint {joint}, {segment})"

    rows = []
    for name, c in costs["designs"]:
        rows.append([
            name,
            where(*c["overshoot_deg"], lambda v: f"{v:.2f} deg"),
            where(*c["overshoot_mm"], lambda v: f"{v:.2f} mm"),
            f"{100 * c['actuator_peak'][0]:.0f} % (joint {c['actuator_peak'][1]})"
            + (" **over the limit**" if c["actuator_peak"][0] > 1.0 else ""),
            f"{c['actuator_rate_per_s'][0]:.1f} /s (joint {c['actuator_rate_per_s'][1]})",
            ", ".join(f"{v:.2f}" for v in c["actuator_rms_rate_per_s"]),
            "-" if c["loop_gain_peak"] is None else f"{c['loop_gain_peak']:.2f}",
        ])
    doc.para("What each design costs, from its run's logs (report/design_costs.py; the variants other than the "
             "first depart from the thesis): the largest overshoot of a joint past where its desired position "
             "stops at a segment's end; the largest actuator command as a share of its limit "
             "(data/arms/garretson-2005.yaml (actuators)); the largest rate of an actuator command in full scales per second, and "
             "each joint's rms rate, "
             f"from samples {1000 * costs['designs'][0][1]['log_period_s']:.0f} ms apart (a lower bound of the "
             "1 ms servo's own rate); the estimators' peak feed-through loop gain (Eq. 3.18).")
    doc.table(["design", "overshoot, revolute", "overshoot, joint 3", "peak actuator command / limit",
               "peak actuator rate / limit", "rms actuator rate / limit, joints 1-6 (/s)", "estimator loop gain"], rows)


def write_study_page(doc: Document, section: tuple, gain_sets: list, gains_errors: dict, out_dir: Path,
                     extra: Optional[Callable[[Document], None]] = None) -> None:
    """The body of one study's page (after its title and contents)."""
    scenario, scenario_jobs, ok, errors, comparison, comparison_error, study_findings, model_based, costs = section
    doc.heading(2, "What was run")
    doc.bullets(_what_ran(scenario, scenario_jobs, out_dir))
    gain_set = set_of(gain_sets, scenario.name)
    if gain_set is not None:
        doc.para(gains_reference(gain_set, scenario.name))
    if scenario.name in gains_errors:
        doc.para(f"**Gains and loop analysis failed:** {gains_errors[scenario.name]}")

    doc.heading(2, "Results")
    base = ok.get(scenario.variants[0].name)
    if base is not None:
        _segment_table(doc, scenario.variants[0].name, base["metrics"])
    if ok:
        _variants_table(doc, scenario, scenario_jobs)
    if model_based:
        _model_based_table(doc, model_based)
    if costs:
        _design_costs_table(doc, costs)
    if study_findings:
        doc.heading(2, "Findings")
        doc.bullets([f"{f['finding']}: thesis {f['thesis']}; ours {f['ours']} -> "
                     + (f"**{f['verdict']}**" if f["reproduced"] is False else f["verdict"])
                     + f" (criterion: {f['criterion']})" for f in study_findings])
    if extra is not None:
        extra(doc)

    doc.heading(2, "Figures")
    if comparison_error:
        doc.para(f"**Comparison figures/findings failed:** {comparison_error}")
    for path in comparison:
        doc.image(rel(path, out_dir), figure_caption(Path(path).name, scenario.name, None))
    if base is not None:
        job = next(j for j, _ in scenario_jobs if j.variant == scenario.variants[0].name)
        figures = base.get("figures", [])
        stems = {Path(f).stem: f for f in figures}
        inline = [stems[s] for s in INLINE_FIGURES if s in stems]
        inline += [f for f in figures if Path(f).stem.startswith("fig_4_")]
        for f in inline:
            doc.image(rel(job.directory / f, out_dir), figure_caption(f, scenario.name, job.variant))
        if base.get("figure_error"):
            doc.para(f"**Figures of {job.variant} failed:** {base['figure_error']}")
        if base.get("replay"):
            doc.para(f"3D replay of {job.variant}: [{base['replay']}]({rel(job.directory / base['replay'], out_dir)}) "
                     f"({base.get('replay_bytes', 0) / 1e6:.1f} MB, self-contained: opens offline in a browser; "
                     "blue: commanded path, red: end-effector trace)")
        if base.get("replay_error"):
            doc.para(f"**3D replay of {job.variant} failed:** {base['replay_error']}")
    others = []
    for job, result in scenario_jobs:
        for f in result.get("figures", []) if result else []:
            shown = job.variant == scenario.variants[0].name and (
                Path(f).stem in INLINE_FIGURES or Path(f).stem.startswith("fig_4_"))
            if not shown:
                others.append(f"[{job.variant}/{f}]({rel(job.directory / f, out_dir)})")
    if others:
        doc.para("More figures: " + ", ".join(others))
