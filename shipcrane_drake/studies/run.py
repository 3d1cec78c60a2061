"""Runs a scenario variant and measures it against the thesis's targets.

``run_study(scenario, variant)`` simulates one variant of a scenario and
returns a ``StudyRun``: the simulation result and its metrics (the
``metrics.json`` contract of the CLI). The error measures:

* translational error: distance between the end-effector and the commanded
  Cartesian path (the integral of the operator's command, ``x_reference``);
* orientation error: the angle of the single rotation between the commanded
  and the actual end-effector orientation (angle of R_ref^T R), degrees;
* per command segment, the peaks over its motion and settling time, against
  the thesis target that covers it (Tables 4.1, 4.3; Sec. 4.3.3-4.3.4);
* repeatability (Sec. 4.3.4): after each return and its settling time, the
  distance of the end-effector from the start point;
* resolution (Sec. 4.3.3): also the error along the square wave's axis;
* friction extraction (Sec. 4.3.6): Eq. 4.3 fitted to the joint's
  Friedland-Park record, Eq. 4.4's mean error.
"""

import dataclasses
from typing import Callable, Optional

import numpy as np

from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.scenarios.scenario import Scenario, Variant
from shipcrane_drake.diagram.simulate import SimulationResult, simulate, tracking_errors

LB_PER_KG = 1.0 / 0.45359237


@dataclasses.dataclass
class StudyRun:
    scenario: Scenario
    variant: Variant
    config: DiagramConfig
    result: SimulationResult
    metrics: dict
    errors: dict  # t, translational_m, orientation_deg, (axis_error_m)
    extraction: object = None  # FrictionExtraction for that analysis


def segment_windows(config: DiagramConfig):
    """[(name, start s, end s)] of each command segment incl. its settling."""
    windows, t = [], 0.0
    for segment in config.commands:
        windows.append((segment.name, t, t + segment.total_s))
        t += segment.total_s
    return windows


def _segment_metrics(scenario: Scenario, config: DiagramConfig, t, translational, orientation):
    targets = thesis_results().targets
    target_of = {}
    for group in scenario.segment_targets:
        for name in group.segments:
            target_of[name] = targets[group.target]
    rows = []
    for name, start, end in segment_windows(config):
        inside = (t >= start) & (t <= end + 1e-9)
        if not np.any(inside):
            continue
        target = target_of.get(name)
        peak_t = float(translational[inside].max())
        peak_o = float(orientation[inside].max())
        rows.append(
            {
                "name": name,
                "start_s": start,
                "end_s": end,
                "peak_translational_error_m": peak_t,
                "peak_orientation_error_deg": peak_o,
                "target_translational_m": None if target is None else target.translational_m,
                "target_orientation_deg": None if target is None else target.orientation_deg,
                "target_source": None if target is None else target.source,
                "meets_target": None
                if target is None
                else bool(peak_t <= target.translational_m and peak_o <= target.orientation_deg),
            }
        )
    return rows


def _repeatability_metrics(scenario, config, result):
    """Final errors after each out-and-back move (Sec. 4.3.4, Table 4.5)."""
    t, state = result.signals["joint_state"]
    model = result.handles.controller_model
    start = model.end_effector_pose(result.handles.q0).translation()
    finals = []
    for name, _, end in segment_windows(config):
        if not name.startswith("back-"):
            continue
        # The sample at (or just before, within one log period) the end of settling.
        i = min(np.searchsorted(t, end - 1e-9), len(t) - 1)
        if t[i] < end - config.log_period_s - 1e-9:
            break  # the run stopped before this move settled
        finals.append(float(np.linalg.norm(model.end_effector_pose(state[i, :6]).translation() - start)))
    target = thesis_results().targets["repeatability_mean"]
    mean = float(np.mean(finals)) if finals else float("nan")
    return {
        "final_errors_m": finals,
        "max_final_error_m": float(np.max(finals)) if finals else float("nan"),
        "mean_final_error_m": mean,
        "target_mean_final_error_m": target.translational_m,
        "meets_repeatability_target": bool(finals) and mean <= target.translational_m,
    }


def _axis_error(result, axis):
    from shipcrane_drake.diagram.simulate import end_effector_poses

    t, state = result.signals["joint_state"]
    _, x_ref = result.signals["x_reference"]
    n = min(len(t), len(x_ref))
    positions, _ = end_effector_poses(result.handles, state[:n, :6])
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return (positions - x_ref[:n, :3]) @ axis


def run_study(
    scenario: Scenario,
    variant: Optional[Variant] = None,
    config: Optional[DiagramConfig] = None,
    progress: Optional[Callable] = None,
    visualization=None,
    realtime_rate: float = 0.0,
) -> StudyRun:
    """Simulates ``variant`` (default: the first) of ``scenario`` and measures it.

    ``config`` overrides the variant's DiagramConfig (e.g. CLI switches).
    Every input is checked first (ScenarioError lists the problems); the
    warnings go into ``metrics["input_warnings"]``.
    ``visualization`` and ``realtime_rate`` go to ``simulation.simulate``.
    """
    from shipcrane_drake.checks.config_checks import config_warnings, validate_config
    from shipcrane_drake.errors import ScenarioError
    from shipcrane_drake.scenarios.checks import scenario_problems, scenario_warnings
    from shipcrane_drake.schema import instance_problems

    problems = instance_problems(scenario) or scenario_problems(scenario)
    if variant is not None:
        problems += instance_problems(variant, path="variant")
    if problems:
        raise ScenarioError(getattr(scenario, "name", "") or "scenario", problems)
    variant = variant or scenario.variants[0]
    config = config or scenario.diagram_config(variant)
    validate_config(config)
    warnings = list(dict.fromkeys(scenario_warnings(scenario) + [f"diagram.{w}" for w in config_warnings(config)]))
    duration = scenario.duration_s if scenario.duration_s is not None else None
    result = simulate(config, duration_s=duration, progress=progress, visualization=visualization,
                      realtime_rate=realtime_rate)
    t, translational, orientation = tracking_errors(result)
    errors = {"t": t, "translational_m": translational, "orientation_deg": orientation}
    segments = _segment_metrics(scenario, config, t, translational, orientation)
    payload = config.payload_choice()
    from shipcrane_drake.model.manipulator import resolve_payload

    spec = resolve_payload(payload)
    metrics = {
        "scenario": scenario.name,
        "variant": variant.name,
        "study": scenario.study,
        "analysis": scenario.analysis,
        "payload": spec.name if spec is not None else "none",
        "payload_kg": 0.0 if spec is None else spec.mass_kg,
        "payload_lb": 0.0 if spec is None else spec.mass_kg * LB_PER_KG,
        "friction_compensation": config.friction_compensation,
        "plant_friction": config.plant_friction,
        "ship_motion": config.ship_motion is not None,
        "ship_compensation": config.ship_compensation,
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "realtime_factor": result.realtime_factor,
        "complete": result.completed,
        "stop_reason": result.stop_reason,
        "input_warnings": warnings,
        "stop": None if result.stop is None else result.stop.as_dict(),
        "peak_translational_error_m": _peak(translational),
        "mean_translational_error_m": float(translational.mean()) if translational.size else float("nan"),
        "peak_orientation_error_deg": _peak(orientation),
        "peak_joint_error_deg": _peak_joint_error_deg(result),
        "segments": segments,
        "orientation_error_definition": "angle of R_ref^T R (the rotation between commanded and actual end-effector orientation), degrees",
        "translational_error_definition": "distance between the end-effector and the commanded Cartesian path (integral of the operator's command), metres",
    }
    targeted = [s["meets_target"] for s in segments if s["meets_target"] is not None]
    meets = all(targeted) if targeted else True
    extraction = None
    if scenario.analysis == "repeatability":
        metrics.update(_repeatability_metrics(scenario, config, result))
        meets = metrics["meets_repeatability_target"]
    elif scenario.analysis == "resolution":
        axis_error = _axis_error(result, scenario.resolution_axis)
        errors["axis_error_m"] = axis_error
        metrics["peak_axis_error_m"] = _peak(np.abs(axis_error))
    elif scenario.analysis == "friction_extraction":
        extraction = _friction_extraction(scenario, result)
        metrics["fitted_sigma"] = [float(v) for v in extraction.fitted_sigma]
        metrics["true_sigma"] = extraction_true_sigma(scenario, config)
        metrics["mean_percent_error"] = float(extraction.mean_percent_error)
        target = thesis_results().results["friction-extraction"].target_percent_error
        metrics["target_percent_error"] = target
        meets = meets and metrics["mean_percent_error"] < target
    metrics["meets_targets"] = bool(meets and result.completed)
    return StudyRun(scenario, variant, config, result, metrics, errors, extraction)


def _peak(values) -> float:
    """max (NaN for a run stopped before its first sample)."""
    return float(values.max()) if values.size else float("nan")


def _peak_joint_error_deg(result) -> list:
    from shipcrane_drake.model.parameters import manipulator_parameters

    _, q_desired = result.signals["q_desired"]
    _, state = result.signals["joint_state"]
    n = min(len(q_desired), len(state))
    if n == 0:
        return [float("nan")] * 6
    error = np.abs(q_desired[:n] - state[:n, :6]).max(axis=0)
    prismatic = manipulator_parameters().is_prismatic()
    return [float(e) if p else float(np.rad2deg(e)) for e, p in zip(error, prismatic)]


def extraction_true_sigma(scenario, config) -> list:
    from shipcrane_drake.analysis.feasibility import table_c2_variant

    j = scenario.friction_extraction.joint - 4
    return [float(s[j]) for s in table_c2_variant(config.friction_table)]


def extraction_arrays(scenario, result):
    """t, qdot, tau_motor, a_hat and true friction magnitude of the studied joint."""
    j = scenario.friction_extraction.joint - 1
    t, state = result.signals["joint_state"]
    _, tau_motor = result.signals["tau_motor"]
    _, a_hat = result.signals["friction_magnitude"]
    n = min(len(t), len(tau_motor), len(a_hat))
    qdot, tau = state[:n, 6 + j], tau_motor[:n, j]
    # The "simulated friction profile" of Sec. 4.3.6: Eq. 3.10 at the recorded
    # speed and motor torque (the plant's steady-state curve).
    sigma = extraction_true_sigma(scenario, result.config)
    return {
        "t": t[:n],
        "qdot": qdot,
        "tau_motor": tau,
        "a_hat": a_hat[:n, j - 3],
        "true_friction": torque_dependent_magnitude(qdot, tau, *sigma),
    }


def torque_dependent_magnitude(qdot, tau, *sigma):
    from shipcrane_drake.model.friction import torque_dependent_magnitude as magnitude

    return magnitude(qdot, tau, *sigma)


def _friction_extraction(scenario, result):
    from shipcrane_drake.analysis.friction_extraction import extract_friction_model

    from shipcrane_drake.model.parameters import controller_parameters

    arrays = extraction_arrays(scenario, result)
    fp = controller_parameters().friedland_park
    j = scenario.friction_extraction.joint - 4
    return extract_friction_model(**arrays, estimator_gains=(fp.k[j], fp.mu[j]))
