"""What each controller design costs, measured from its run's logs: the thesis design beside the variants beyond it.

A study that runs the thesis design (its main variant) beside ``model-based``
(``controller: model_based``) or ``setpoint-weight-1`` (``setpoint_weight:
one``, KD1 = KD2 in Eq. 2.11) gets one row per design on its page. Each
number comes from the logged time series, so a smaller tracking error is
shown with what it took:

- **overshoot at segment ends**: for every segment and every joint whose
  desired position moves (more than 0.05 deg, 0.05 mm for the prismatic
  joint 3), the largest distance the joint goes past where its desired
  position stops, from the time it stops to the segment's end:
  ``max sign(dq_d) (q - q_d,stop)``; the largest over the run, in deg
  (revolute joints) and mm (joint 3) separately;
- **actuator peaks**: ``max |tau_motor_j| / limit_j`` over the run and the
  joints (``data/arms/garretson-2005.yaml`` (``actuators``)'s ``motor_torque_limits``: motor-shaft
  N m for joints 1-3, joint N m for 4-6);
- **actuator rates**: ``max |d tau_motor_j / dt| / limit_j``, in full scales
  per second, and per joint its rms over the run (what a noisy joystick
  raises), from the logged samples (every ``log_period_s``, 10 ms by
  default: a lower bound of the 1 ms servo's own rate);
- the Friedland-Park feed-through loop gain's peak (Eq. 3.18; metrics.json).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from shipcrane_drake.model.arm import arm_of_record

__all__ = ["design_variants", "design_costs", "run_costs", "MOVE_THRESHOLD"]

# a joint whose desired position moves less than this in a segment has no overshoot to measure (rad, m)
MOVE_THRESHOLD = {"revolute": math.radians(0.05), "prismatic": 5e-5}


def design_variants(scenario) -> list[str]:
    """The scenario's main variant (the thesis design) and the variants that change only the controller design
    or add the operator's hand noise (what a design costs under a noisy joystick)."""
    names = [scenario.variants[0].name]
    for variant in scenario.variants[1:]:
        if variant.controller == "model_based" or variant.setpoint_weight == "one" or variant.joystick_noise is not None:
            names.append(variant.name)
    return names


def _overshoot(series, segments, prismatic: np.ndarray) -> dict:
    """The largest overshoot past the desired position's stop, revolute (rad) and prismatic (m), with where."""
    t = series["joint_state__t"]
    n = series["q_desired"].shape[1]
    q, qd = series["joint_state"][:, :n], series["q_desired"]
    best = {"revolute": (0.0, None, None), "prismatic": (0.0, None, None)}
    for segment in segments:
        inside = np.flatnonzero((t >= segment["start_s"]) & (t <= segment["end_s"] + 1e-9))
        if inside.size < 2:
            continue
        for j in range(n):
            kind = "prismatic" if prismatic[j] else "revolute"
            path = qd[inside, j]
            moved = path[-1] - path[0]
            if abs(moved) < MOVE_THRESHOLD[kind]:
                continue
            still = np.abs(path - path[-1]) <= 1e-12 * max(1.0, abs(path[-1]))
            # the first sample from which the desired position no longer changes
            stop = int(inside.size - np.argmin(still[::-1])) if not still.all() else 0
            if stop >= inside.size:
                continue
            past = np.sign(moved) * (q[inside[stop:], j] - path[-1])
            value = float(past.max())
            if value > best[kind][0]:
                best[kind] = (value, j + 1, segment["name"])
    return best


def run_costs(metrics: dict, series) -> Optional[dict]:
    """The costs of one run (module docstring), or None without the logs they need."""
    if series is None or not {"joint_state", "q_desired", "tau_motor"} <= set(series):
        return None
    params = arm_of_record(metrics)
    prismatic = np.asarray(params.is_prismatic())
    limits = np.asarray(params.actuators.motor_torque_limits, dtype=float)
    tau, t = series["tau_motor"], series["tau_motor__t"]
    share = np.abs(tau) / limits
    j_peak = int(np.argmax(share.max(axis=0)))
    rates = np.abs(np.diff(tau, axis=0)) / np.diff(t)[:, None] / limits if t.size > 1 else np.zeros((1, tau.shape[1]))
    j_rate = int(np.argmax(rates.max(axis=0)))
    overshoot = _overshoot(series, metrics.get("segments") or [], prismatic)
    loop = metrics.get("friedland_park_loop_gain")
    return {
        "overshoot_deg": (math.degrees(overshoot["revolute"][0]),) + overshoot["revolute"][1:],
        "overshoot_mm": (1000.0 * overshoot["prismatic"][0],) + overshoot["prismatic"][1:],
        "actuator_peak": (float(share[:, j_peak].max()), j_peak + 1),
        "actuator_rate_per_s": (float(rates[:, j_rate].max()), j_rate + 1),
        "actuator_rms_rate_per_s": [float(v) for v in np.sqrt((rates ** 2).mean(axis=0))],
        "log_period_s": float(np.median(np.diff(t))) if t.size > 1 else math.nan,
        "loop_gain_peak": None if loop is None else float(loop["peak"]),
    }


def design_costs(scenario, results_by_variant: dict, records: dict) -> Optional[dict]:
    """{"designs": [(variant, costs)], ...} for a study that runs the thesis design beside another design; else None."""
    names = [n for n in design_variants(scenario) if n in results_by_variant]
    if len(names) < 2 or names[0] != scenario.variants[0].name:
        return None
    rows = []
    for name in names:
        record = records.get(name)
        costs = run_costs(results_by_variant[name]["metrics"], getattr(record, "series", None))
        if costs is not None:
            rows.append((name, costs))
    return {"designs": rows} if len(rows) >= 2 else None
