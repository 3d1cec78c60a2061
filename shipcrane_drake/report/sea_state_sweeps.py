"""The report's section on the committed sea-state sweeps: the design in irregular seas.

``sea-states`` (waves 30 deg off the bow) and ``sea-states-beam`` (beam seas,
the heading that rolls the vessel most) run the light-payload task
(compensated by Eq. 3.4 and not) and the heavy task on the generic 100 m
vessel in WMO sea states 3/4 to 8, 5 seeds each. Their committed results
(``data/sweeps/results/NAME/``) are read, analysed and linked here, never
run again. Per sea state and heading the section gives the deck's
significant roll and vertical acceleration (from the sea model itself),
P(target holds) with its Wilson interval, and the median and largest peak
error; then the operating limit: the highest sea state at which every seed
meets the target, and the first at which one does not.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from shipcrane_drake.model import sea_spectra
from shipcrane_drake.model.sea_state import sea_state_components
from shipcrane_drake.report.committed_sweeps import copy_and_analyse, not_committed_sentence
from shipcrane_drake.report.document import Document
from shipcrane_drake.model.parameters import DATA_DIR, physical_constants
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.sweeps.statistics import wilson_interval

SEA_STATE_SWEEPS = ("sea-states", "sea-states-beam")
_LABEL = re.compile(r"^(?:beam-)?sea-state-(\d)-(light|heavy)-(compensated|uncompensated)$")
# The run label's task -> the targets it is judged on (Tables 4.1 and 4.3).
TASK_TARGETS = {"light": ("light_all",), "heavy": ("heavy_a_to_e", "heavy_insertion")}
_EXAMPLE = DATA_DIR / "examples" / "light-payload-sea-state-4.yaml"


@dataclasses.dataclass
class SeaStateRow:
    """One (sweep, sea state, task, variant, target) of the sea-state sweeps."""

    sweep: str
    heading_deg: float
    code: int
    task: str
    variant: str
    target: str
    holds: int
    n: int
    low: float  # Wilson 95 % interval of P(holds)
    high: float
    median_peak_m: float
    max_peak_m: float
    roll_significant_deg: float = math.nan
    vertical_acceleration_significant_g: float = math.nan


def deck_motion(code: int, heading_deg: float) -> tuple:
    """(roll significant amplitude deg, vertical acceleration significant amplitude g) of the
    example sea state (data/examples/light-payload-sea-state-4.yaml) at WMO ``code`` and heading."""
    spec = load_scenario(str(_EXAMPLE)).sea_state
    spec = dataclasses.replace(spec, wave=dataclasses.replace(spec.wave, sea_state_code=code,
                                                               heading_deg=heading_deg))
    c = sea_state_components(spec)
    m0 = 0.5 * np.sum(c.amplitude**2, axis=1)
    m0_acceleration = 0.5 * np.sum((c.amplitude * c.frequency**2) ** 2, axis=1)
    roll = math.degrees(sea_spectra.significant_amplitude(float(m0[4])))
    g = physical_constants().gravity_m_s2
    vertical = sea_spectra.significant_amplitude(float(m0_acceleration[2])) / g
    return roll, vertical


def sea_state_rows(name: str, analysis) -> list:
    """The rows of one sea-state sweep's analysis (labels ``[beam-]sea-state-C-TASK-VARIANT``)."""
    heading = _heading(analysis.manifest)
    rows = []
    for run in analysis.run_labels:
        match = _LABEL.match(run)
        if not match:
            continue
        code, task, variant = int(match[1]), match[2], match[3]
        for target in TASK_TARGETS[task]:
            p = analysis.target_probabilities[run].get(f"targets_judged[{target}].meets_target")
            peaks = analysis.distributions[run].get(f"targets_judged[{target}].peak_translational_error_m")
            if p is None or peaks is None or p.n == 0:
                continue
            rows.append(SeaStateRow(name, heading, code, task, variant, target, p.holds, p.n, p.low, p.high,
                                    peaks.p50, peaks.max))
    return rows


def _heading(manifest: dict) -> float:
    """The sweep's wave heading: from its runs' overrides, else the example's 150 deg."""
    for run in manifest.get("runs") or []:
        for item in run.get("set") or []:
            match = re.search(r"heading_deg[=:]\s*([0-9.]+)", str(item))
            if match:
                return float(match[1])
    return 150.0


def operating_limits(rows: list) -> list:
    """Per (heading, task, variant, target): the last sea state where every seed held, the first where one did not.

    Returns dicts with ``heading_deg``, ``task``, ``variant``, ``target``,
    ``holds_up_to`` (a code, or None when the lowest state run already
    misses), ``first_miss`` (a code, or None when none within the states run)
    and ``first_miss_rate`` (holds / n there).
    """
    groups = {}
    for row in rows:
        groups.setdefault((row.heading_deg, row.task, row.variant, row.target), []).append(row)
    limits = []
    for (heading, task, variant, target), group in sorted(groups.items()):
        group.sort(key=lambda r: r.code)
        holds_up_to, first_miss = None, None
        for row in group:
            if row.holds == row.n and first_miss is None:
                holds_up_to = row.code
            elif row.holds < row.n and first_miss is None:
                first_miss = row
        limits.append({"heading_deg": heading, "task": task, "variant": variant, "target": target,
                       "states": [r.code for r in group], "holds_up_to": holds_up_to,
                       "first_miss": None if first_miss is None else first_miss.code,
                       "first_miss_rate": None if first_miss is None else f"{first_miss.holds}/{first_miss.n}"})
    return limits


def _limit_sentence(limit: dict) -> str:
    what = (f"{limit['task']} task, {limit['variant']}, `{limit['target']}`, waves at "
            f"{limit['heading_deg']:g} deg")
    low, high = min(limit["states"]), max(limit["states"])
    if limit["holds_up_to"] is None:
        return f"{what}: misses already at sea state {low} (the lowest run), {limit['first_miss_rate']} seeds hold."
    if limit["first_miss"] is None:
        return (f"{what}: every seed holds up to sea state {high}, the highest run: no operating limit "
                f"within states {low}-{high}.")
    return (f"{what}: every seed holds up to sea state {limit['holds_up_to']}; at {limit['first_miss']} "
            f"{limit['first_miss_rate']} hold: **the operating limit is sea state {limit['holds_up_to']}**.")


def write_sea_state_section(doc: Document, out_dir: Path, figures: bool = True) -> dict:
    """Adds the section; returns its summary for summary.json. ``figures=False``: the sweeps' sweep.md
    without figures (:func:`~shipcrane_drake.report.committed_sweeps.copy_and_analyse`)."""
    doc.heading(2, "Beyond the thesis: irregular seas (WMO sea states)")
    rows, missing, links = [], [], []
    for name in SEA_STATE_SWEEPS:
        copied = copy_and_analyse(out_dir, name, figures)
        if copied is None:
            missing.append(name)
            continue
        analysis, document = copied
        rows += sea_state_rows(name, analysis)
        links.append(f"[{name}/sweep.md]({name}/{document.name})")
    for name in missing:
        doc.para(not_committed_sentence(name))
    if not rows:
        return {"status": "not committed", "missing": missing}
    motion = {}
    for row in rows:
        key = (row.code, row.heading_deg)
        if key not in motion:
            motion[key] = deck_motion(*key)
        row.roll_significant_deg, row.vertical_acceleration_significant_g = motion[key]
    doc.para(
        "Tables 4.6-4.7 move the deck with one sinusoid per axis (roll 13 deg, vertical 0.354 g). Here the deck "
        "moves as a generic 100 m vessel does in WMO sea states (JONSWAP wave spectrum x the vessel's RAOs, "
        "`data/rao/generic-100m-vessel.csv`, an analytic approximation; docs/model.md, \"Irregular seas\"), "
        "5 random-phase seeds per sea state, the light-payload task compensated (Eq. 3.4) and not, the heavy task "
        "compensated. The heavy A-E target is missed on the fixed base too (2.64 cm against 2.5 cm), so its rows "
        "say nothing about the sea. Full analyses: " + ", ".join(links) + ".")
    table = []
    for row in sorted(rows, key=lambda r: (r.heading_deg, r.task, r.target, r.variant, r.code)):
        wmo = sea_spectra.sea_state_code(row.code)
        table.append([
            f"{row.heading_deg:g}", str(row.code), f"{wmo.hs_m:g} / {wmo.tp_s:g}",
            f"{row.roll_significant_deg:.1f}", f"{row.vertical_acceleration_significant_g:.3f}",
            f"{row.task}, {row.variant}", f"`{row.target}`", f"{row.holds} / {row.n}",
            f"{100 * row.low:.0f}-{100 * row.high:.0f} %",
            f"{100 * row.median_peak_m:.2f}", f"{100 * row.max_peak_m:.2f}"])
    doc.table(["waves (deg)", "sea state", "Hs (m) / Tp (s)", "roll A_s (deg)", "vertical accel. A_s (g)",
               "task", "target", "holds / seeds", "95 % interval", "median peak (cm)", "max peak (cm)"], table)
    limits = operating_limits(rows)
    seeds = max(row.n for row in rows)
    needed = next(n for n in range(1, 10_000) if 1.0 - wilson_interval(n, n)[0] < 0.05)
    doc.para(f"Operating limits (the highest sea state at which every seed meets the target). {seeds} seeds per "
             f"state bound a miss rate only loosely: {seeds} of {seeds} holding leaves P(miss) up to "
             f"{100 * (1.0 - wilson_interval(seeds, seeds)[0]):.0f} % (Wilson, 95 %); showing P(miss) < 5 % "
             f"that way takes {needed} seeds without a miss.")
    doc.bullets([_limit_sentence(limit) for limit in limits if limit["target"] != "heavy_a_to_e"])
    return {"rows": [dataclasses.asdict(r) for r in rows], "operating_limits": limits, "missing": missing}
