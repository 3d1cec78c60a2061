"""Runs a scenario variant and measures it against the thesis's targets.

``run_study(scenario, variant)`` simulates one variant of a scenario and
returns a ``StudyRun``: the simulation result and its metrics (the
``metrics.json`` contract of the CLI). The error measures
(:mod:`shipcrane_drake.studies.metrics`):

* translational error: distance between the end-effector and the commanded
  Cartesian path (the integral of the operator's command, ``x_reference``);
* orientation error: the angle of the single rotation between the commanded
  and the actual end-effector orientation (angle of R_ref^T R), degrees;
* per command segment, the peaks over its motion and settling time, against
  the thesis target that covers it (Tables 4.1, 4.3; Sec. 4.3.3-4.3.4);
  a segment the run ended inside (a ``duration_s`` shorter than the commands,
  a runaway stop) is ``truncated`` and judged over what ran; ``complete`` is
  True only when every commanded segment ran to its end and the run was not
  stopped, and ``meets_targets`` needs a complete run;
* repeatability (Sec. 4.3.4): after each return and its settling time, the
  distance of the end-effector from the start point;
* resolution (Sec. 4.3.3): also the error along the square wave's axis;
* friction extraction (Sec. 4.3.6): Eq. 4.3 fitted to the joint's
  Friedland-Park record, Eq. 4.4's mean error;
* the gains that ran (``"gains"``): the Eq. 2.11 table and Eq. 2.12 limits
  per joint with units, their source (Table B.1/B.2, designed by the gain
  schedule, a gain file, custom) and for ``auto`` and gain files the design
  parameters (:func:`gains_record`, ``gains/selection.py``).
"""

import dataclasses
from typing import Callable, Optional

import numpy as np

from shipcrane_drake.analysis.feasibility import table_c2_variant
from shipcrane_drake.checks.config_checks import config_warnings, validate_config
from shipcrane_drake.config.diagram_config import DiagramConfig, effective_config
from shipcrane_drake.diagram.simulate import SimulationResult, simulate, tracking_errors
from shipcrane_drake.errors import ScenarioError
from shipcrane_drake.gains.selection import same_gains, select_gains
from shipcrane_drake.model.friction import torque_dependent_magnitude
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.model.arm import DEFAULT_ARM, arm_record
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.scenarios.checks import scenario_problems, scenario_warnings
from shipcrane_drake.scenarios.scenario import Scenario, Variant
from shipcrane_drake.schema import instance_problems
from shipcrane_drake.studies.metrics import (
    axis_error,
    estimator_loop_metrics,
    mark_truncated,
    peak,
    peak_joint_error_deg,
    repeatability_metrics,
    segment_metrics,
    segments_not_run,
)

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
    run_warnings: list = dataclasses.field(default_factory=list)  # from the run itself (also in input_warnings)


def run_study(
    scenario: Scenario,
    variant: Optional[Variant] = None,
    config: Optional[DiagramConfig] = None,
    progress: Optional[Callable] = None,
    visualization=None,
    realtime_rate: float = 0.0,
    simulator: Optional[Callable] = None,
) -> StudyRun:
    """Simulates ``variant`` (default: the first) of ``scenario`` and measures it.

    ``config`` overrides the variant's DiagramConfig (e.g. CLI switches).
    Every input is checked first (ScenarioError lists the problems); the
    warnings go into ``metrics["input_warnings"]``. A run whose
    ``duration_s`` ended before every segment finished also gets a warning
    there (and in ``StudyRun.run_warnings``): which segments were truncated or
    not run (:func:`truncation_warning`).
    ``visualization`` and ``realtime_rate`` go to ``diagram.simulate.simulate``.
    ``simulator``: called as ``simulator(config, duration_s)`` in its place,
    returning a ``SimulationResult`` (the two-process run over LCM,
    hil/two_process.py); the run is measured the same way.
    """
    problems = instance_problems(scenario) or scenario_problems(scenario)
    if variant is not None:
        problems += instance_problems(variant, path="variant")
    if problems:
        raise ScenarioError(getattr(scenario, "name", "") or "scenario", problems)
    variant = variant or scenario.variants[0]
    config = effective_config(config or scenario.diagram_config(variant))
    validate_config(config)
    warnings = list(dict.fromkeys(scenario_warnings(scenario) + [f"diagram.{w}" for w in config_warnings(config)]))
    duration = scenario.duration_s if scenario.duration_s is not None else None
    if simulator is not None:
        result = simulator(config, duration)
    else:
        result = simulate(config, duration_s=duration, progress=progress, visualization=visualization,
                          realtime_rate=realtime_rate)
    t, translational, orientation = tracking_errors(result)
    errors = {"t": t, "translational_m": translational, "orientation_deg": orientation}
    segments = mark_truncated(segment_metrics(scenario, config, t, translational, orientation), result.sim_time_s)
    truncated = [s["name"] for s in segments if s["truncated"]]
    not_run = segments_not_run(config, result.sim_time_s)
    complete = bool(result.completed and not truncated and not not_run)
    run_warnings = []
    if result.completed and not complete:  # a stopped run says why in its "stop" record
        run_warnings.append(truncation_warning(result.sim_time_s, segments, not_run))
    warnings += run_warnings
    payload = config.payload_choice()
    spec = resolve_payload(config.arm_model(), payload)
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
        "gains": gains_record(config, spec, result.handles.gains),
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "realtime_factor": result.realtime_factor,
        "complete": complete,
        "truncated_segments": truncated,
        "segments_not_run": not_run,
        "stop_reason": result.stop_reason,
        "input_warnings": warnings,
        "stop": None if result.stop is None else result.stop.as_dict(),
        "peak_translational_error_m": peak(translational),
        "mean_translational_error_m": float(translational.mean()) if translational.size else float("nan"),
        "peak_orientation_error_deg": peak(orientation),
        "peak_joint_error_deg": peak_joint_error_deg(result, config.arm_model()),
        "segments": segments,
        "orientation_error_definition": "angle of R_ref^T R (the rotation between commanded and actual end-effector orientation), degrees",
        "translational_error_definition": "distance between the end-effector and the commanded Cartesian path (integral of the operator's command), metres",
    }
    if config.arm != DEFAULT_ARM:  # recorded only for another arm (a thesis run writes what it always did)
        metrics["arm"] = arm_record(config.arm_model())
    assumed = config.plant_assumptions.given() if config.plant_assumptions is not None else {}
    if assumed:  # only then: a run without plant_assumptions writes the metrics it always did
        metrics["plant_assumptions"] = assumed
    if scenario.reading:  # a reading overlay, not the documented reading: say which
        metrics["reading"] = scenario.reading
    if config.controller != "thesis":  # recorded only when not the default (default outputs unchanged)
        metrics["controller"] = config.controller
        metrics["velocity_feedforward"] = config.velocity_feedforward
        if config.gyro_filter_s:  # only a filter that ran (the default, none, writes what it always did)
            metrics["gyro_filter_s"] = config.gyro_filter_s
    if config.friedland_park_inertia != "diagonal":  # likewise: only a non-default reading is recorded
        metrics["friedland_park_inertia"] = config.friedland_park_inertia
    if config.friction_compensation:  # the estimators run
        metrics["friedland_park_loop_gain"] = estimator_loop_metrics(config, result)
    targeted = [s["meets_target"] for s in segments if s["meets_target"] is not None]
    meets = all(targeted) if targeted else True
    extraction = None
    if scenario.analysis == "repeatability":
        metrics.update(repeatability_metrics(config, result))
        meets = metrics["meets_repeatability_target"]
    elif scenario.analysis == "resolution":
        along = axis_error(result, scenario.resolution_axis)
        errors["axis_error_m"] = along
        metrics["peak_axis_error_m"] = peak(np.abs(along))
    elif scenario.analysis == "friction_extraction":
        target = thesis_results().results["friction-extraction"].target_percent_error
        metrics["true_sigma"] = extraction_true_sigma(scenario, config)
        metrics["target_percent_error"] = target
        try:
            extraction = _friction_extraction(scenario, result)
        except ExtractionNotPossible as error:
            # The run itself is a result (logs, tracking metrics): keep it, say why there is no fit.
            metrics["friction_extraction_error"] = str(error)
            run_warnings.append(str(error))
            warnings.append(str(error))
            meets = False
        else:
            metrics["fitted_sigma"] = [float(v) for v in extraction.fitted_sigma]
            metrics["mean_percent_error"] = float(extraction.mean_percent_error)
            meets = meets and metrics["mean_percent_error"] < target
    metrics["meets_targets"] = bool(meets and complete)
    return StudyRun(scenario, variant, config, result, metrics, errors, extraction, run_warnings)


def _names(names: list[str], most: int = 6) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def truncation_warning(end_s: float, segments: list[dict], not_run: list[str]) -> str:
    """What a run whose ``duration_s`` ended before its commands did not finish."""
    parts = [f"{s['name']} ({s['start_s']:g}-{s['scheduled_end_s']:g} s, cut at {end_s:g} s)"
             for s in segments if s["truncated"]]
    text = f"duration_s: the run ended at {end_s:g} s, before every command segment finished (motion and settling)"
    if parts:
        text += f"; truncated: {_names(parts)}, judged only over what ran"
    if not_run:
        text += f"; not run: {_names(not_run)}"
    return text + "; the run is not complete and its targets are not judged in full (meets_targets false)"


def gains_record(config: DiagramConfig, payload_spec, gains) -> dict:
    """metrics.json's "gains": the table that ran (``gains``, the diagram's), its source and design.

    The source comes from the configuration (``gains.selection.select_gains``,
    the choice ``build_diagram`` made); a selection that differs from the
    gains that ran is an internal error, never a wrong record.
    """
    selection = select_gains(config.arm_model(), config.gains, payload_spec, config.custom_gains, config.gain_file,
                             config.setpoint_weight)
    if not same_gains(selection.gains, gains):
        raise RuntimeError(f"internal: the gains recorded as {selection.source!r} are not the gains that ran "
                           f"({gains.source!r})")
    return selection.record(gains)


def extraction_true_sigma(scenario, config) -> list:
    """sigma1..sigma4 of Eq. 3.10 (Table C.2, the config's friction table) of the studied joint."""
    j = scenario.friction_extraction.joint - 4
    return [float(s[j]) for s in table_c2_variant(config.friction_table, config.friction_parameters())]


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


class ExtractionNotPossible(ValueError):
    """The record holds too few usable samples for Eq. 4.3 (a run cut short, or a joint that barely moved)."""


def _friction_extraction(scenario, result):
    """Sec. 4.3.6: Eq. 4.3 fitted to the studied joint's Friedland-Park record (Table B.5 gains);
    ExtractionNotPossible when the record is too short for the fit."""
    # deferred: scipy (optimize, signal) is loaded only by a friction-extraction study
    from shipcrane_drake.analysis.friction_extraction import TooFewSamples, extract_friction_model

    arrays = extraction_arrays(scenario, result)
    fp = result.handles.config.arm_model().controller.friedland_park
    joint = scenario.friction_extraction.joint
    try:
        return extract_friction_model(**arrays, estimator_gains=(fp.k[joint - 4], fp.mu[joint - 4]))
    except TooFewSamples as error:
        raise ExtractionNotPossible(
            f"friction_extraction: joint {joint} not fitted, the run ended at {result.sim_time_s:g} s: {error}; "
            "run the scenario's full duration_s (or longer) so the joint moves past the estimator's learning "
            "transient") from None
