"""The report's first screen: how much of the thesis holds, and why each miss is missed.

:func:`compute_verdict` counts the judged targets of the summary table and
the judged findings, and gives every miss one line: what was missed, by how
much, and why, measured. The "why" comes from two places, both measured:

* the cause found by a run of this tool, written once here with the docs
  section that shows it (docs/model.md), and the numbers of this report's own
  runs where they show it (e.g. the model-based variant's peak on the same
  task, which removes the lag the thesis's design has);
* the committed sensitivity sweeps of the unknowns (the report's
  "Which assumptions decide the numbers" page): the range the result takes
  over every plausible reading of what the thesis leaves unstated, and how
  many of those readings reproduce it.

The closing sentence (:func:`plain_conclusion`) is what that evidence
supports about the thesis's numbers, as docs/model.md states it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

from shipcrane_drake.report.document import fmt_cm, fmt_deg, fmt_mm, is_finite
from shipcrane_drake.report.pages import study_page

UNKNOWNS_PAGE = "beyond-unknowns"
UNKNOWNS_HEADING = "Which assumptions decide the numbers"


@dataclass
class Miss:
    kind: str  # "target" or "finding"
    scenario: str
    what: str  # what was missed, with our number against the expected one
    why: str  # the measured reason
    link: str  # a page link ([text](page:...))


@dataclass
class Verdict:
    targets_judged: int
    targets_held: int
    findings_judged: int
    findings_reproduced: int
    findings_not_judged: int
    misses: list
    reproduced: list  # "study: finding" of each judged finding that reproduces

    def as_dict(self) -> dict:
        return {**{k: v for k, v in asdict(self).items() if k != "misses"},
                "misses": [asdict(m) for m in self.misses]}


def plain_conclusion() -> str:
    """What the committed sensitivity sweeps say about the thesis's numbers, as docs/model.md states it."""
    return (
        "No plausible reading of what the thesis leaves unstated (joints 1-3's transmission, the damaged Table C.2, "
        "the operator's velocity profile, the square wave's edge time, pose A's q3) reproduces all of its numbers at "
        "once: the heavy orientation peak stays above 1 deg, the arm never becomes \"virtually unresponsive\" without "
        "friction compensation, and the extracted friction model never reaches Table 4.8's 0.44 % (the committed "
        f"sweeps on the [unknowns' page](page:{UNKNOWNS_PAGE}#{UNKNOWNS_HEADING}); docs/model.md, \"Which "
        "assumptions decide the numbers: the sensitivity\").")


def _range(sensitivity: dict, quantity: str, fmt) -> str:
    """' Within the unknowns' bounds it ranges LOW-HIGH (K of N readings reproduce the thesis).' or ''."""
    row = (sensitivity or {}).get(quantity)
    if not isinstance(row, dict) or not row.get("n"):
        return ""
    low, high = row.get("low"), row.get("high")
    if low is None or high is None or not (math.isfinite(low) and math.isfinite(high)):
        return ""
    low_text, high_text = fmt(low), fmt(high)
    if low_text.split(" ")[1:] == high_text.split(" ")[1:]:  # one unit: "2.41-2.63 cm"
        low_text = low_text.split(" ")[0]
    return (f" The plausible readings of the unknowns give {low_text}-{high_text} "
            f"({row['reproducing']} of {row['n']} reproduce the thesis).")


def _value(entry: dict, quantity: str):
    return next((v["value"] for v in entry.get("values", []) if v["quantity"] == quantity), None)


def _model_based_peak(context: dict, scenario: str, name: str = "all"):
    comparison = (context.get("model_based") or {}).get(scenario)
    if not comparison:
        return None
    row = next((r for r in comparison["rows"] if r["name"] == name), None)
    return None if row is None else row


def _setpoint_weight_one(context: dict, scenario: str, quantity: str):
    """The KD1 = KD2 run's ``quantity`` (metrics.json key) in ``scenario``, or None without that run."""
    value = ((context.get("setpoint_weight") or {}).get(scenario) or {}).get(quantity)
    return value if is_finite(value) else None


def _why_target(row: dict, context: dict) -> Optional[str]:
    key, sens = row.get("target_key"), context.get("sensitivity")
    if key == "heavy_a_to_e":
        peak = _value(row, "peak_translational_error")
        thesis = _value(row, "thesis_peak_translational_error")
        target = next((v["target"] for v in row["values"] if v["quantity"] == "peak_translational_error"), None)
        mb = _model_based_peak(context, row["scenario"])
        text = ("Eq. 2.11's set-point weighting of the derivative term (KD1 < KD2, the Eq. 2.12 integral limit "
                "binding) lags the ramps of joints 4-5 in B-C and C-D")
        if mb is not None and mb["peak_m"][1] is not None:
            text += f"; the model-based variant, which cancels that lag, peaks at {fmt_cm(mb['peak_m'][1])}"
        weight_one = _setpoint_weight_one(context, row["scenario"], "peak_translational_error_m")
        if weight_one is not None:
            text += (f", and the same gains with KD1 = KD2 (the `setpoint-weight-1` variant, not the thesis) at "
                     f"{fmt_cm(weight_one)}")
        text += " (docs/model.md, \"Where the thesis design's tracking error comes from\")."
        if None not in (peak, thesis, target):
            text += (f" Against the thesis's own {fmt_cm(thesis)} (Table 4.2) the number is within 20 %, which is why "
                     f"\"Which assumptions decide the numbers\" calls it reproduced: the thesis cleared the target by "
                     f"{fmt_cm(target - thesis)}, we miss it by {fmt_cm(peak - target)}.")
        return text + _range(sens, "heavy_peak", fmt_cm)
    if key == "repeatability_mean":
        text = _why_repeatability(context.get("repeatability_draws") or {}, sens)
        weight_one = _setpoint_weight_one(context, row.get("scenario", "repeatability"), "mean_final_error_m")
        if weight_one is not None:
            text += (f" On the default draw, the same gains with KD1 = KD2 (the `setpoint-weight-1` variant, not "
                     f"the thesis) give {fmt_mm(weight_one)}.")
        return text
    if key == "friction_extraction":
        return ("Joint 6 rings at 32 Hz during the record (the Friedland-Park estimator's velocity feed-through "
                "is most of its damping), and the fit is made on that record (docs/model.md, \"The Friedland-Park "
                "estimators' velocity feed-through\")." + _range(sens, "extraction_error", lambda v: f"{v:.2f} %"))
    return None


def _why_repeatability(draws: dict, sens: dict) -> str:
    """Is the repeatability miss the draw of the 25 moves, or the arm? The committed draws say."""
    comp = draws.get("compensated") or {}
    sweep = _range(sens, "repeatability_mean", fmt_mm)
    if not comp.get("n"):
        return ("Sec. 4.3.4 gives the 25 moves' statistics, not the moves, so one run is one draw of them." + sweep)
    spread = (f"Over {comp['n']} draws of the 25 moves with the default reading the mean is "
              f"{fmt_mm(comp['min_m']).split(' ')[0]}-{fmt_mm(comp['max_m'])} (median {fmt_mm(comp['median_m'])}), "
              f"{comp['holds']} of {comp['n']} under {fmt_mm(draws['target_m'])}")
    default = draws.get("default_draw")
    if default:
        spread += f"; the default draw gives {fmt_mm(default['mean_m'])}"
    if comp["holds"] <= comp["n"] / 2:
        text = spread + (". So the miss is not the draw: with this reading the arm misses on "
                         + ("every draw" if comp["holds"] == 0 else "most draws") + ". The unknowns' sweep reaches "
                         "lower means by reading the other unknowns differently, not by its draws of the moves.")
        if draws.get("cause"):
            text += " On the default draw: " + draws["cause"][0].lower() + draws["cause"][1:]
    else:
        text = spread + ". So the target holds over the draws; the default draw is the exception."
    return text + sweep


def _why_finding(finding: dict, context: dict) -> Optional[str]:
    name, sens = finding["finding"], context.get("sensitivity")
    if name == "orientation error":
        mb = _model_based_peak(context, finding["study"])
        text = ("Eq. 2.11's ramp lag of joint 5: at C-D's 10 deg/s its steady lag with the Eq. 2.12 limit binding "
                "is 2.33 deg (`shipcrane gains analyse`'s tracking table)")
        if mb is not None and mb["orientation_deg"][1] is not None:
            text += f"; the model-based variant, which cancels it, peaks at {fmt_deg(mb['orientation_deg'][1])}"
        weight_one = _setpoint_weight_one(context, finding["study"], "peak_orientation_error_deg")
        if weight_one is not None:
            text += f", and with KD1 = KD2 (`setpoint-weight-1`) at {fmt_deg(weight_one)}"
        return text + "." + _range(sens, "heavy_orientation", fmt_deg)
    if name == "resolution without compensation":
        return ("Our joints 1-3 lose too little to friction for a 1 cm step to stick: the thesis gives no "
                "transmission data for them, and no plausible one makes the arm unresponsive."
                + _range(sens, "resolution_unresponsive", fmt_mm))
    if name == "repeatability without compensation":
        return ("The same shortfall of uncompensated friction on joints 1-3 as in the square wave: without "
                "compensation our arm stops nearer its goals than the thesis's."
                + _range(sens, "repeatability_mean_uncompensated", fmt_mm))
    if name == "repeatability with compensation":
        return _why_target({"target_key": "repeatability_mean", "values": []}, context)
    if name == "extracted friction model accuracy (Eq. 4.4)":
        return _why_target({"target_key": "friction_extraction", "values": []}, context)
    return None


def _target_text(row: dict) -> str:
    return f"{row['study']}, {row['measure']}: ours {row['ours']} against {row['target']}"


def compute_verdict(summary_table: list, findings: list, context: dict) -> Verdict:
    """The counts and one line per miss. ``context``: ``sensitivity`` (quantity -> the unknowns
    section's summary), ``model_based`` (scenario -> the per-segment comparison),
    ``repeatability_draws`` (the draws' section summary, with its ``why``)."""
    judged = [r for r in summary_table if r["pass"] is not None]
    judged_findings = [f for f in findings if f["reproduced"] is not None]
    misses = []
    for row in judged:
        if not row["pass"]:
            why = _why_target(row, context) or "No measured cause is recorded for this miss."
            misses.append(Miss("target", row["scenario"], _target_text(row), why,
                               f"[the study's page](page:{study_page(row['scenario'])})"))
    for f in judged_findings:
        if f["reproduced"] is False:
            why = _why_finding(f, context) or "No measured cause is recorded for this miss."
            ours = f["ours"].split("; ")[0]
            same = next((m for m in misses if m.why == why and m.scenario == f["study"]), None)
            if same is not None:  # a finding missed for the same measured reason as a target: one line
                same.what += f"; so is the finding \"{f['finding']}\""
                continue
            misses.append(Miss("finding", f["study"], f"{f['study']}, {f['finding']}: ours {ours}", why,
                               f"[the study's page](page:{study_page(f['study'])}#Findings)"))
    reproduced = [f"{f['study']}: {f['finding']}" for f in judged_findings if f["reproduced"]]
    return Verdict(len(judged), sum(1 for r in judged if r["pass"]), len(judged_findings), len(reproduced),
                   len(findings) - len(judged_findings), misses, reproduced)


def write_verdict(doc, verdict: Verdict, conclusion: bool = True) -> None:
    """The verdict block: the counts, one line per miss, and (``conclusion``: a whole report, with the
    unknowns' page) what the committed sweeps say about the thesis's numbers."""
    doc.heading(2, "Verdict")
    doc.para(f"**{verdict.targets_held} of {verdict.targets_judged} targets hold; {verdict.findings_reproduced} of "
             f"{verdict.findings_judged} judged findings of the thesis reproduce** ({verdict.findings_not_judged} "
             "more are measured but not judged: the thesis states them without a number to hold).")
    if verdict.reproduced:
        doc.para("Reproduced: " + "; ".join(verdict.reproduced) + ".")
    if verdict.misses:
        doc.para("What is missed, and why (measured):")
        doc.bullets([f"**{m.what}.** {m.why} ({m.link})" for m in verdict.misses])
    if conclusion:
        doc.para(plain_conclusion())
