"""One point of a sweep, run on a worker: load the scenario with the point's overrides, simulate, measure.

:func:`run_point` takes the plain document of ``sweeps.plan`` (no Drake
object crosses a process) and returns plain data: the run's whole
``metrics.json`` dict, the collected metrics, and the point's status:

* ``ok``: every judged target met (or none judged);
* ``targets_missed``: a judged segment (or the study's own target) missed,
  or a friction extraction whose record was too short to fit (its error);
* ``stopped``: a runaway check stopped the run (its record is the error);
  it does not meet its targets, and its metrics cover what ran.

An input problem or a crash is raised, and the engine records it as ``failed``.
"""

from __future__ import annotations

import json

import numpy as np

from shipcrane_drake.errors import ScenarioError
from shipcrane_drake.files import json_default
from shipcrane_drake.scenarios.scenario import parse_scenario
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.sweeps.spec import metric_value


def point_status(metrics: dict) -> tuple[str, str]:
    """(status, error) of a finished run's metrics."""
    stop = metrics.get("stop")
    if stop:
        return "stopped", stop.get("message") or stop.get("reason", "stopped")
    judged = [s.get("meets_target") for s in metrics.get("segments", []) if not s.get("truncated")]
    missed = any(flag is False for flag in judged)
    if metrics.get("complete", True) and not metrics.get("meets_targets", True):
        missed = True
    unfitted = metrics.get("friction_extraction_error")  # the run is kept; its Eq. 4.3 fit could not be made
    if unfitted:
        return "targets_missed", unfitted
    return ("targets_missed" if missed else "ok"), ""


def targets_judged(metrics: dict) -> list[dict]:
    """Per target that judges segments (a Table 4.1/4.3 preset or the scenario's own): its peaks and whether it holds.

    ``meets_target``: every segment it judges, that the run finished, met it
    (None when the run finished none of them). A sweep collects it as
    ``targets_judged[heavy_a_to_e].meets_target``.
    """
    groups: dict = {}
    for segment in metrics.get("segments", []):
        if segment.get("target") is None:
            continue
        group = groups.setdefault(segment["target"], {
            "name": segment["target"], "source": segment.get("target_source"), "segments": [],
            "target_translational_m": segment.get("target_translational_m"),
            "target_orientation_deg": segment.get("target_orientation_deg"),
            "peak_translational_error_m": 0.0, "peak_orientation_error_deg": 0.0, "judged": []})
        group["segments"].append(segment["name"])
        group["peak_translational_error_m"] = max(group["peak_translational_error_m"],
                                                  segment["peak_translational_error_m"])
        group["peak_orientation_error_deg"] = max(group["peak_orientation_error_deg"],
                                                  segment["peak_orientation_error_deg"])
        if not segment.get("truncated"):
            group["judged"].append(bool(segment.get("meets_target")))
    out = []
    for group in groups.values():
        judged = group.pop("judged")
        group["meets_target"] = all(judged) if judged else None
        out.append(group)
    return out


def actuator_use(signals: dict, arm) -> dict:
    """The largest |tau_motor| / limit over the run (``arm.actuators.motor_torque_limits``; the logged
    samples), and its joint (1-6): what a tuning's actuator constraint reads (``actuators.peak_share``)."""
    if "tau_motor" not in signals or len(signals["tau_motor"][1]) == 0:
        return {"peak_share": None, "joint": None}
    share = np.abs(np.asarray(signals["tau_motor"][1], dtype=float)) / np.asarray(
        arm.actuators.motor_torque_limits, dtype=float)
    peaks = share.max(axis=0)
    j = int(np.argmax(peaks))
    return {"peak_share": float(peaks[j]), "joint": j + 1,
            "definition": "max over the logged samples and joints of |tau_motor| / motor_torque_limits"}


def collect(metrics: dict, keys: list[str]) -> dict:
    """key -> value of each collected metric (None when the run has no such key)."""
    return {key: metric_value(metrics, key) for key in keys}


def run_point(document: dict, progress=None) -> dict:
    """Simulates one point (see the module docstring); raises on an input problem or a crash."""
    scenario, _, problems = parse_scenario(document["scenario_text"], document["source"], document["overrides"],
                                           document["base_dir"])
    if problems or scenario is None:
        raise ScenarioError(document["source"], problems)
    variant = scenario.variant(document["variant"])
    run = run_study(scenario, variant, progress=progress)
    metrics = json.loads(json.dumps(run.metrics, default=json_default, allow_nan=True))
    metrics["targets_judged"] = targets_judged(metrics)
    metrics["actuators"] = actuator_use(run.result.signals, run.result.handles.config.arm_model())
    status, error = point_status(metrics)
    return {"metrics_json": metrics, "collected": collect(metrics, document["metrics"]),
            "status": status, "error": error}
