"""The report's gains page: each distinct gain set and its loop analysis, printed once.

Several studies run the same gains at the same start pose with the same
payload (the light task, the friction extraction and the ship-motion study
all run Table B.2 from pose A): their loop analysis is the same numbers, so
the page prints each (gains, payload, start pose) once, names it "gain set
N", and each study page refers to it by that name
(:func:`gains_reference`).

The loop analysis is ``shipcrane gains analyse``'s (Sec. 2.4.3, Eq. 2.13;
``gains/loop_analysis.py``), from :func:`~shipcrane_drake.report.findings.gains_summary`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shipcrane_drake.report.document import Document, fmt_gain_margin, fmt_list, fmt_number
from shipcrane_drake.report.pages import GAINS_PAGE

LOOP_NOTE = (
    "How the loop analysis is computed: J = diag M(q) at the start pose; L = T_torque (Kp + KI/s + KD2 F) / (J s^2), "
    "broken at the plant input. The design model has F(s) = s (the model of the thesis's margins); the loop as "
    "simulated has the Eq. 2.10 filter and, on joints 1-3, the Eq. 3.14 torque loop. Bandwidth: -3 dB of "
    "q_measured / q_desired. GM+: the factor by which the loop gain may grow before instability; GM-: the factor to "
    "which it may shrink (the loop is conditionally stable: too little gain destabilises it too).")


@dataclass
class GainSet:
    number: int
    gains: dict  # gains_summary's dict of the first study that ran it
    scenarios: list = field(default_factory=list)

    @property
    def heading(self) -> str:
        g = self.gains
        return (f"Gain set {self.number}: {g['source']}, {g['payload']} ({g['payload_mass_kg']:g} kg) "
                f"at {g['pose']}")


def _key(gains: dict) -> tuple:
    table = tuple(tuple(round(float(v), 12) for v in gains["table"][k])
                  for k in ("kp", "ki", "kd1", "kd2", "integral_limits"))
    return (gains["source"], table, gains["payload"], tuple(round(v, 12) for v in gains["q"]))


def gain_sets(gains_by_scenario: dict) -> list[GainSet]:
    """The distinct gain sets, in the order the studies first ran them."""
    sets: dict = {}
    for scenario, gains in gains_by_scenario.items():
        if gains is None:
            continue
        key = _key(gains)
        if key not in sets:
            sets[key] = GainSet(len(sets) + 1, gains)
        sets[key].scenarios.append(scenario)
    return list(sets.values())


def set_of(sets: list[GainSet], scenario: str):
    return next((s for s in sets if scenario in s.scenarios), None)


def gains_reference(gain_set: GainSet, scenario: str) -> str:
    """The sentence a study page gives its gains: the set's name, linked, and what it is."""
    g = gain_set.gains
    text = (f"Gains: [{gain_set.heading.split(':')[0].lower()}](page:{GAINS_PAGE}#{gain_set.heading}) "
            f"(**{g['source']}**, `diagram.gains: {g['choice']}`; {g['description']}), with its loop analysis.")
    if g["others"]:
        text += f" **Other gains ran in:** {', '.join(g['others'])} (see their metrics.json)."
    return text


def _design_text(gains: dict) -> str:
    text = ("Integral limits of Eq. 2.12: "
            + ("the file's" if gains["integral_limits_source"] == gains["source"] else gains["integral_limits_source"])
            + ".")
    design = gains["design"] or {}
    if gains["choice"] == "auto" and design.get("tuned_table"):
        text += (f" The gain schedule's table for this payload ({design['payload']}, "
                 f"{design['payload_mass_kg']:g} kg), used as printed.")
    elif gains["choice"] == "auto":
        text += (f" Designed by the gain schedule (Sec. 2.4.2) for {design['payload']} "
                 f"({design['payload_mass_kg']:g} kg) at pose {design['pose']}: the tables' design parameters "
                 f"interpolated at weight {design['weight']:.3f} ({design['weight_meaning']}); per joint "
                 f"zeta {fmt_list(design['zeta'])}, wn {fmt_list(design['natural_frequency_rad_s'])} rad/s, "
                 f"pole ratio {fmt_list(design['pole_ratio'])}, KD1/Kp {fmt_list(design['kd1_time_s'])} s.")
    elif gains["choice"] == "file" and design:
        text += (f" The file's design: payload {design.get('payload') or '-'} "
                 f"({design.get('payload_mass_kg', 0):g} kg) at pose {design.get('pose') or '-'}"
                 + (f", zeta {design['zeta']:g}, resonance {fmt_list(design.get('resonance_hz'))} Hz, "
                    f"bandwidth {fmt_list(design.get('bandwidth_rad_s'))} rad/s" if "zeta" in design else "")
                 + ".")
    return text


def write_gain_set(doc: Document, gain_set: GainSet, titles: dict) -> None:
    """One gain set: its table (Eq. 2.11, Eq. 2.12 limits), units, and loop analysis at its start pose."""
    gains = gain_set.gains
    doc.heading(2, gain_set.heading)
    used = ", ".join(f"[{titles.get(s, s)}](page:study-{s})" for s in gain_set.scenarios)
    doc.para(f"**{gains['source']}** (`diagram.gains: {gains['choice']}`; {gains['description']}). Used by: {used}. "
             + _design_text(gains))
    table, units = gains["table"], gains["units"]
    doc.table(
        ["joint", "Kp", "KI", "KD1", "KD2", "S (Eq. 2.12)"],
        [[str(j + 1)] + [fmt_number(table[k][j]) for k in ("kp", "ki", "kd1", "kd2", "integral_limits")]
         for j in range(len(table["kp"]))],
    )
    doc.para("Units: Kp " + units["kp"] + "; KI " + units["ki"] + "; KD1, KD2 " + units["kd1"] + "; S "
             + units["integral_limits"].split(";")[0] + ".")
    prismatic = gains["prismatic"]
    q_text = ", ".join(f"{v:.3f} m" if prismatic[j] else f"{math.degrees(v):.1f} deg" for j, v in enumerate(gains["q"]))
    doc.para(f"Loop analysis at the start pose ({gains['pose']}: {q_text}) with the payload "
             f"{gains['payload']} ({gains['payload_mass_kg']:g} kg), as `shipcrane gains analyse` computes it:")
    rows = []
    for joint in gains["joints"]:
        for key, label in (("design", "design: F(s) = s"), ("implemented", joint["implemented_model"])):
            m = joint["models"][key]
            rows.append([str(joint["joint"]) if key == "design" else "", fmt_number(joint["inertia"]) if key == "design"
                         else "", label, f"{m['zeta']:.3f}", f"{m['bandwidth_rad_s']:.2f}",
                         fmt_gain_margin(m["gain_margin_upper"]), fmt_gain_margin(m["gain_margin_lower"]),
                         f"{m['phase_margin_deg']:.1f} deg"])
    doc.table(["joint", "J (kg m^2; joint 3: kg)", "loop model", "damping zeta", "-3 dB bandwidth (rad/s)",
               "GM+", "GM-", "phase margin"], rows)


def write_gains_page(doc: Document, sets: list[GainSet], titles: dict, errors: dict) -> None:
    """The gains page: every set once, then how to read the loop analysis."""
    doc.para("Each study names the gains that ran (its main variant's metrics.json, `gains`: the Eq. 2.11 table and "
             "the Eq. 2.12 limits, their source and design). Studies that ran the same gains from the same start "
             "pose with the same payload share one set below.")
    for scenario, error in errors.items():
        doc.para(f"**Gains and loop analysis of {scenario} failed:** {error}")
    for gain_set in sets:
        write_gain_set(doc, gain_set, titles)
    doc.heading(2, "How to read the loop analysis")
    doc.para(LOOP_NOTE)
