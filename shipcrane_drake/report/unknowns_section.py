"""The report's section "Which assumptions decide the numbers", read from committed results.

Two committed results, never run again by ``shipcrane report``:

- the sweeps ``unknowns-sensitivity-quick`` and
  ``unknowns-sensitivity-repeatability`` (``data/sweeps/results/``): every
  unknown of data/unknowns.yaml within its bounds, on the runs behind each
  missed result; ``sweeps.unknowns_analysis`` gives each result's effect per
  unknown across the bounds and whether any point reproduces the thesis;
- the calibration ``thesis-fit`` (``data/calibrations/results/thesis-fit/``,
  ``shipcrane calibrate``): the unknowns fitted to Tables 4.2 and 4.4, and
  the held-out results with the default and the calibrated reading. Its
  reading is the bundled overlay ``calibrated`` (``--reading calibrated``).

The same calibration gives the column "calibrated reading" of the report's
summary and findings tables (:func:`calibrated_text`).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Optional

from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.report.committed_sweeps import copy_and_analyse, not_committed_sentence
from shipcrane_drake.report.document import Document, fmt_cm, fmt_deg, fmt_mm, is_finite
from shipcrane_drake.sweeps.calibration import QUANTITIES, REPRODUCED_TOLERANCE
from shipcrane_drake.sweeps.unknowns_analysis import ResultSensitivity, sensitivity_table

UNKNOWNS_SWEEPS = ("unknowns-sensitivity-quick", "unknowns-sensitivity-repeatability")
CALIBRATION = "thesis-fit"
CALIBRATION_DIR = DATA_DIR / "calibrations" / "results"

# How each quantity reads in a table (its unit as the report writes it).
_MM = {"repeatability_mean", "repeatability_max", "repeatability_mean_uncompensated",
       "repeatability_max_uncompensated", "resolution_unresponsive", "heavy_insertion"}


def fmt_quantity(name: str, unit: str, value) -> str:
    if value is None or not is_finite(value):
        return "-"
    if unit == "m":
        return fmt_mm(value) if name in _MM else fmt_cm(value)
    if unit == "deg":
        return fmt_deg(value)
    if unit == "%":
        return f"{value:.3g} %"
    return f"{value:.2f}x"


def _effect(name: str, unit: str, value: float) -> str:
    """A signed change in the result's unit (cm, mm, deg, %, x)."""
    if not math.isfinite(value):
        return "-"
    if unit == "m":
        scale, suffix = (1000, " mm") if name in _MM else (100, " cm")
        return f"{scale * value:+.2f}{suffix}"
    return f"{value:+.2f}" + {"deg": " deg", "%": " %"}.get(unit, "x")


def load_committed_calibration(name: str = CALIBRATION) -> Optional[dict]:
    """The committed calibration.json of ``name``, or None if this installation holds none."""
    path = CALIBRATION_DIR / name / "calibration.json"
    return json.loads(path.read_text()) if path.is_file() else None


def calibrated_values(calibration: Optional[dict]) -> dict:
    """quantity -> (default, calibrated) of a calibration's fit and held-out rows."""
    if not calibration:
        return {}
    return {r["name"]: (r["default"], r["calibrated"]) for r in calibration["fit"] + calibration["held_out"]}


# The summary table's rows and the findings that a calibration quantity measures.
SUMMARY_QUANTITIES = {  # (scenario, measure) -> quantities, in the order the row's "ours" writes them
    ("heavy-payload", "all motions: peak / mean"): ("heavy_peak", "heavy_mean"),
    ("light-payload", "all motions: peak / mean"): ("light_peak", "light_mean"),
    ("repeatability", "final error after each move: max / mean"): ("repeatability_max", "repeatability_mean"),
    ("friction-extraction", "Eq. 4.4 mean error of the extracted model"): ("extraction_error",),
}
FINDING_QUANTITIES = {  # (scenario, finding) -> quantity
    ("heavy-payload", "friction compensation vs none"): "heavy_uncompensated_ratio",
    ("heavy-payload", "orientation error"): "heavy_orientation",
    ("light-payload", "peak joint error"): "light_joint6_peak",
    ("repeatability", "repeatability with compensation"): "repeatability_mean",
    ("repeatability", "repeatability without compensation"): "repeatability_mean_uncompensated",
    ("resolution", "resolution without compensation"): "resolution_unresponsive",
    ("friction-extraction", "extracted friction model accuracy (Eq. 4.4)"): "extraction_error",
}
_UNITS = {name: q.unit for name, q in QUANTITIES.items()}  # each quantity's unit, as sweeps.calibration gives it


def calibrated_text(quantities, calibration: Optional[dict]) -> str:
    """The "calibrated reading" cell of a row measuring ``quantities`` ("-" when none is calibrated)."""
    values = calibrated_values(calibration)
    if not quantities or not values or any(q not in values for q in quantities):
        return "-"
    return " / ".join(fmt_quantity(q, _UNITS[q], values[q][1]) for q in quantities)


# --------------------------------------------------------------------------
# The section
# --------------------------------------------------------------------------
def _sensitivity_rows(rows: list[ResultSensitivity], unknowns: list[str]) -> list[list[str]]:
    out = []
    for row in rows:
        r = row.result
        strongest = row.strongest
        cells = []
        for name in unknowns:
            if name not in row.effects:
                cells.append("")  # the unknown cannot move this result's runs
                continue
            text = _effect(r.name, r.unit, row.effects[name])
            cells.append(f"**{text}**" if name == strongest else text)
        thesis = ("< " if r.kind == "below" else ">= " if r.kind == "at_least" else "") + fmt_quantity(r.name, r.unit, row.thesis)
        out.append([f"{r.text} ({r.source})", thesis,
                    f"{fmt_quantity(r.name, r.unit, row.low)} - {fmt_quantity(r.name, r.unit, row.high)}",
                    f"{row.reproducing} / {row.n}" + (f" ({row.stopped} stopped)" if row.stopped else ""),
                    "-" if not math.isfinite(row.r2) else f"{row.r2:.2f}"] + cells)
    return out


def _never_sentences(rows: list[ResultSensitivity]) -> list[str]:
    sentences = []
    for row in rows:
        r = row.result
        if row.n == 0 or row.reproducing:
            continue
        what = {"number": f"the thesis's {fmt_quantity(r.name, r.unit, row.thesis)} (within {REPRODUCED_TOLERANCE:.0%})",
                "below": f"the thesis's finding (below {fmt_quantity(r.name, r.unit, row.thesis)})",
                "at_least": f"the thesis's finding (at least {fmt_quantity(r.name, r.unit, row.thesis)})"}[r.kind]
        sentences.append(
            f"**No point within the bounds reproduces {r.text} ({r.source})**: over {row.n} points it ranges "
            f"{fmt_quantity(r.name, r.unit, row.low)} - {fmt_quantity(r.name, r.unit, row.high)} (median "
            f"{fmt_quantity(r.name, r.unit, row.median)}), against {what}"
            + (f"; the strongest unknown, `{row.strongest}`, moves it by "
               f"{_effect(r.name, r.unit, row.effects[row.strongest])} across its bounds." if row.strongest else "."))
    return sentences


def _write_calibration(doc: Document, out_dir: Path, calibration: dict) -> dict:
    p = calibration["provenance"]
    source = CALIBRATION_DIR / CALIBRATION
    target = Path(out_dir) / "calibration" / CALIBRATION
    target.mkdir(parents=True, exist_ok=True)
    for file in ("calibration.json", "calibration.md"):
        if (source / file).is_file():
            shutil.copyfile(source / file, target / file)
    counts = calibration["held_out_reproduced"]
    doc.para(
        f"The calibration `{p['spec']}` (`shipcrane calibrate {CALIBRATION}`; seed {p['seed']}, "
        f"{p['points_evaluated']} points, {p['runs']} runs through the sweep engine) fits the unknowns that move the "
        f"heavy and light tasks to the fit set ({', '.join(p['fit_set'])}) and then runs every other result, held "
        f"out of the fit, with the default and the calibrated reading. Objective: {p['objective']}. Full result: "
        f"[calibration.md](calibration/{CALIBRATION}/calibration.md).")
    rows = []
    for u in calibration["unknowns"]:
        bounds = ", ".join(str(o) for o in u["options"]) if u["options"] else f"[{u['low']:g}, {u['high']:g}]"
        value = u["calibrated"] if isinstance(u["calibrated"], str) else f"{u['calibrated']:.4g}"
        rows.append([f"`{u['name']}`", bounds, str(u["default"]), value])
    doc.table(["unknown", "bounds", "default", "calibrated"], rows)
    rows = []
    for title, entries in (("fit", calibration["fit"]), ("held out", calibration["held_out"])):
        for r in entries:
            mark = lambda ok: " (reproduced)" if ok else ""  # noqa: E731
            bound = {"below": "< ", "at_least": ">= "}.get(r["kind"], "")
            rows.append([title, f"{r['text']} ({r['source']})", bound + fmt_quantity(r["name"], r["unit"], r["thesis"]),
                         fmt_quantity(r["name"], r["unit"], r["default"]) + mark(r["reproduced_default"]),
                         fmt_quantity(r["name"], r["unit"], r["calibrated"]) + mark(r["reproduced_calibrated"])])
    doc.table(["set", "result", "thesis", "default reading", "calibrated reading"], rows)
    better = counts["calibrated"] > counts["default"]
    doc.para(
        f"Held-out results reproduced: **default {counts['default']} of {counts['of']}, calibrated "
        f"{counts['calibrated']} of {counts['of']}**. Fit loss: default {calibration['loss']['default']:.3g}, "
        f"calibrated {calibration['loss']['calibrated']:.3g}. "
        + ("The calibrated reading is better on the held-out set, so it is a candidate reading; the documented "
           "default stays the default until it is discussed (docs/model.md)." if better else
           "The calibrated reading is not better on the held-out set, so **the documented default stays**: fitting "
           "Tables 4.2 and 4.4 does not bring the other results with it.")
        + " Select it with `--reading calibrated` (`data/readings/calibrated.yaml`).")
    return {"spec": p["spec"], "held_out_reproduced": counts, "loss": calibration["loss"]}


def write_unknowns_section(doc: Document, out_dir: Path, figures: bool = True) -> dict:
    """Adds the section; returns its summary for summary.json. ``figures=False``: the sweeps' sweep.md
    without figures (:func:`~shipcrane_drake.report.committed_sweeps.copy_and_analyse`)."""
    doc.heading(2, "Which assumptions decide the numbers")
    doc.para(
        "Several of the thesis's numbers are missed (the [report's verdict](page:report#Verdict)). Each rests on values the thesis "
        "leaves to us: the transmission of joints 1-3, the Table C.2 reading, the operator's velocity profile, the "
        "square wave's edge time, the repeatability moves, pose A's q3. Their plausible bounds and the reasons are "
        "in docs/model.md, \"Unknowns and their bounds\" (`data/unknowns.yaml`); nothing the thesis fixes (gains, "
        "tables as read, targets, stated distances and durations) is among them.")
    summary = {"sensitivity": {}}
    rows, unknowns, described = [], [], []
    for name in UNKNOWNS_SWEEPS:
        copied = copy_and_analyse(out_dir, name, figures)
        if copied is None:
            doc.para(not_committed_sentence(name))
            continue
        analysis, document = copied
        rows += sensitivity_table(analysis)
        unknowns += [p["name"] for p in analysis.parameters if p["name"] not in unknowns]
        design = analysis.design
        described.append(f"`{name}` ({design.get('kind')}, {design.get('samples')} points, seed {design.get('seed')}, "
                         f"{len(analysis.results)} runs; [its analysis]({name}/{document.name}))")
    if rows:
        doc.para(
            "Sensitivity: the sweeps " + " and ".join(described) + ". Each cell is the change of the result across "
            "that unknown's bounds, from a least-squares fit on all of them (log-uniform ones on log10; the profile: "
            "cosine minus trapezoid; the repeatability draw: the spread of the per-draw means of the fit's "
            "residuals); the strongest is in bold, an empty cell an unknown that cannot move the result's runs. "
            f"\"Reproduce\": points whose value is within {REPRODUCED_TOLERANCE:.0%} of the thesis's number, or that "
            "hold its finding. A low R^2 says the effects interact or the result is noisy; the range column stands "
            "regardless.")
        doc.table(["result", "thesis", "range within the bounds", "points that reproduce", "R^2"]
                  + [f"`{u}`" for u in unknowns], _sensitivity_rows(rows, unknowns))
        never = _never_sentences(rows)
        if never:
            doc.bullets(never)
    summary["sensitivity"] = {
        row.result.name: {"low": row.low, "high": row.high, "reproducing": row.reproducing, "n": row.n,
                          "stopped": row.stopped, "r2": row.r2, "strongest": row.strongest,
                          "effects": row.effects} for row in rows} or "not committed"
    calibration = load_committed_calibration()
    if calibration is None:
        doc.para(f"No committed result of the calibration `{CALIBRATION}` in this installation "
                 f"(`shipcrane calibrate {CALIBRATION}` runs it; docs/sweeps.md).")
        summary["calibration"] = "not committed"
    else:
        summary["calibration"] = _write_calibration(doc, out_dir, calibration)
    return summary
