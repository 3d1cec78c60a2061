"""Every input is checked before a simulation starts (issue 6, part 1).

Three layers, each reporting every problem at once, naming the field, the
value and what is allowed:

1. structure (``schema_check``): YAML syntax, unknown or duplicate keys,
   wrong types, NaN/inf, with the YAML line (or the ``--set`` that gave it);
2. values (``Scenario.problems``, ``DiagramConfig.validate``, and the checks
   added here): ranges, durations, payload, gains, start pose, ship motion;
3. motion (``motion_checks``): a kinematic replay of the commands for joint
   speeds, singularities and joint ranges along the path.

Errors stop the run (CLI exit code 2). Warnings (beyond the thesis's design
data, joints stopped at a range limit) are printed and recorded in the run's
metrics (``input_warnings``). The thresholds are documented in docs/model.md
("Input checks"); the ones the thesis fixes come from data/*.yaml.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from shipcrane_drake.schema import DocumentCheck, build, check_document, instance_problems, translate_loader_error

# ---- thresholds of "absurd" input (errors); our choices, docs/model.md ------
MAX_SEGMENT_S = 3600.0  # one segment's motion or settling time
MAX_SIMULATED_S = 36000.0  # a scenario's duration_s (10 h)
MAX_SEGMENTS = 10000  # command segments after generation
MAX_GENERATED_MOVES = 1000  # repeatability.count, square_wave.cycles
MAX_TILT_ABSURD_DEG = 45.0  # ship roll/pitch amplitude: beyond it the ship has capsized
MAX_TRANSLATION_ABSURD_G = 1.0  # above 1 g of heave the deck falls faster than the payload
MIN_SHIP_PERIOD_S = 2.0  # ships of this size do not move faster (wave periods > ~3 s)
MAX_DEPARTURE_M = 1.0  # repeatability.mean_departure_m (the thesis's 8.6 cm; reach ~3 m)


@dataclasses.dataclass
class InputReport:
    """What the checks found: ``errors`` stop the run, ``warnings`` are recorded."""

    scenario: object
    errors: list
    warnings: list

    @property
    def ok(self) -> bool:
        return not self.errors


# --------------------------------------------------------------------------
# Ship motion: Tables 4.6-4.7 are the design data (warn), beyond is absurd (error)
# --------------------------------------------------------------------------
def _design_ship_motion() -> dict:
    """component -> (amplitude, period s) of Tables 4.6-4.7."""
    from shipcrane_drake.model.parameters import ship_motion_parameters

    p = ship_motion_parameters()
    return {
        "pitch": (p.pitch_amplitude_deg, p.pitch_period_s),
        "roll": (p.roll_amplitude_deg, p.roll_period_s),
        "surge": (p.longitudinal_amplitude_g, p.acceleration_period_s),
        "sway": (p.transverse_amplitude_g, p.acceleration_period_s),
        "heave": (p.vertical_amplitude_g, p.acceleration_period_s),
    }


def ship_motion_checks(spec, where: str = "ship_motion"):
    """(errors, warnings) of a ShipMotionSpec, every field."""
    from shipcrane_drake.model.ship_motion import MAX_TILT_AMPLITUDE_DEG, ROTATION_NAMES, ShipMotionError

    errors, warnings = [], []
    types = instance_problems(spec, path=where)
    if types:
        return types, []
    for name, (design_amp, design_period) in _design_ship_motion().items():
        unit = "deg" if name in ROTATION_NAMES else "g"
        amp_field = f"{where}.{name}_amplitude_{unit}"
        period_field = f"{where}.{name}_period_s"
        amp = getattr(spec, f"{name}_amplitude_{unit}")
        period = getattr(spec, f"{name}_period_s")
        absurd = min(MAX_TILT_ABSURD_DEG, MAX_TILT_AMPLITUDE_DEG) if unit == "deg" else MAX_TRANSLATION_ABSURD_G
        if amp < 0:
            errors.append(f"{amp_field}: {amp} must be >= 0 (use {name}_phase_deg = 180 to flip the sign)")
        elif amp > absurd:
            errors.append(
                f"{amp_field}: {amp} {unit} is not a ship motion: allowed is 0 to {absurd:g} {unit} "
                f"(the design data of Tables 4.6-4.7: {design_amp:g} {unit})"
            )
        elif amp > design_amp:
            warnings.append(
                f"{amp_field}: {amp} {unit} is beyond the sea-state design data of Tables 4.6-4.7 "
                f"({design_amp:g} {unit}); the thesis's targets were not designed for it"
            )
        if period < 0:
            errors.append(f"{period_field}: {period} must be > 0 (s)")
        elif amp > 0 and period == 0:
            errors.append(f"{period_field}: must be > 0 s when {name}_amplitude_{unit} is {amp}")
        elif amp > 0 and period < MIN_SHIP_PERIOD_S:
            errors.append(
                f"{period_field}: {period} s is not a ship motion: allowed is >= {MIN_SHIP_PERIOD_S:g} s "
                f"(Tables 4.6-4.7: {design_period:g} s)"
            )
        elif unit == "deg" and amp > 0 and 0 <= amp <= absurd:
            # A rotation's angular acceleration grows as 1 / period^2.
            peak = amp * (2 * math.pi / period) ** 2
            design_peak = design_amp * (2 * math.pi / design_period) ** 2
            if peak > design_peak * (1 + 1e-9):
                warnings.append(
                    f"{period_field}: {period:g} s with {amp:g} deg gives {peak:.2f} deg/s^2 of angular "
                    f"acceleration, beyond the design data of Table 4.6 ({design_amp:g} deg at "
                    f"{design_period:g} s: {design_peak:.2f} deg/s^2)"
                )
    if not errors:
        try:
            spec.validate(where)
        except ShipMotionError as error:
            errors.append(str(error))
    return errors, warnings


# --------------------------------------------------------------------------
# DiagramConfig (the API's build_diagram, simulate, run_study)
# --------------------------------------------------------------------------
def config_problems(config):
    """(errors, warnings) beyond DiagramConfig.validate's own field checks.

    Bounds of durations, bristle and gain signs, the start pose's
    singularity, and the kinematic replay of the commands (motion_checks).
    """
    from shipcrane_drake.model.manipulator import PayloadError, resolve_payload, tool_for_payload
    from shipcrane_drake.checks.motion import check_commands, start_singularity
    from shipcrane_drake.model.parameters import manipulator_parameters

    errors, warnings = [], []
    for name in ("bristle_stiffness_number", "bristle_damping_ratio"):
        value = getattr(config, name)
        if not value > 0:
            errors.append(f"{name}: {value} must be > 0 (friction.py: the bristle's stick loop needs it)")
    if len(config.commands) > MAX_SEGMENTS:
        errors.append(f"commands: {len(config.commands)} segments; allowed are at most {MAX_SEGMENTS}")
    for i, segment in enumerate(config.commands):
        for name in ("duration_s", "settle_s"):
            value = getattr(segment, name)
            if math.isfinite(value) and value > MAX_SEGMENT_S:
                errors.append(
                    f"commands[{i}].{name}: {value:g} s is longer than allowed ({MAX_SEGMENT_S:g} s per segment)"
                )
    if config.ship_motion is not None:
        ship_errors, ship_warnings = ship_motion_checks(config.ship_motion)
        errors += ship_errors
        warnings += ship_warnings
    try:
        tool = tool_for_payload(resolve_payload(config.payload_choice()))
        q0 = config.start_configuration()
    except (PayloadError, ValueError):
        return errors, warnings  # reported by validate()
    params = manipulator_parameters()
    if q0.shape != (6,) or not np.all(np.isfinite(q0)) or np.any(q0 < params.joint_lower_limits() - 1e-12) \
            or np.any(q0 > params.joint_upper_limits() + 1e-12):
        return errors, warnings  # start outside Table A.1: reported by validate(), nothing to replay from
    limit = config.singularity_condition_limit
    singular = start_singularity(q0, tool.a6_m, limit)
    if singular is not None:
        field_name = "start_q" if config.start_q else "start_pose"
        first = config.commands[0].mode if config.commands else None
        text = f"{field_name}: the start pose is in {singular[1]}"
        if first == "cartesian":
            errors.append(text + "; the first segment is Cartesian: start with joint 5 away from 0")
            return errors, warnings  # the replay would only repeat it, segment by segment
        else:
            warnings.append(text + "; only joint-mode segments can leave it")
    if any(segment.validate() for segment in config.commands):
        return errors, warnings  # bad segments: reported by validate(), not replayable
    path_errors, path_warnings = check_commands(q0, config.commands, tool.a6_m, limit)
    return errors + path_errors, warnings + path_warnings


def config_warnings(config) -> list:
    """The warnings of a valid DiagramConfig (cached replay: cheap after validate())."""
    return config_problems(config)[1]


# --------------------------------------------------------------------------
# Scenario (before its commands are generated)
# --------------------------------------------------------------------------
def generator_problems(scenario) -> list:
    """Problems that must be caught before the commands are generated (or the
    generation would hang or divide by zero)."""
    out = []
    sw = scenario.square_wave
    if sw is not None:
        if len(sw.axis) != 3 or not any(v != 0 for v in sw.axis):
            out.append(f"square_wave.axis: {sw.axis} must be 3 numbers, not all zero")
        if not 1 <= sw.cycles <= MAX_GENERATED_MOVES:
            out.append(f"square_wave.cycles: {sw.cycles} must be in [1, {MAX_GENERATED_MOVES}]")
        if not sw.frequency_hz > 0:
            out.append(f"square_wave.frequency_hz: {sw.frequency_hz} must be > 0 (Hz)")
        elif 0.5 / sw.frequency_hz > MAX_SEGMENT_S:
            out.append(f"square_wave.frequency_hz: {sw.frequency_hz} Hz: a half-period over {MAX_SEGMENT_S:g} s")
    rp = scenario.repeatability
    if rp is not None:
        if not 1 <= rp.count <= MAX_GENERATED_MOVES:
            out.append(f"repeatability.count: {rp.count} must be in [1, {MAX_GENERATED_MOVES}]")
        if not 0 < rp.mean_departure_m <= MAX_DEPARTURE_M:
            out.append(
                f"repeatability.mean_departure_m: {rp.mean_departure_m} must be in (0, {MAX_DEPARTURE_M:g}] m "
                "(the thesis: 0.086 m)"
            )
        if not rp.peak_speed_m_s > 0:
            out.append(f"repeatability.peak_speed_m_s: {rp.peak_speed_m_s} must be > 0 (m/s; the thesis: 0.05)")
        elif 0 < rp.mean_departure_m <= MAX_DEPARTURE_M and 1.5 * rp.mean_departure_m / rp.peak_speed_m_s / 0.75 > MAX_SEGMENT_S:
            out.append(f"repeatability.peak_speed_m_s: {rp.peak_speed_m_s} m/s makes moves longer than {MAX_SEGMENT_S:g} s")
        if rp.settle_s < 0 or rp.settle_s > MAX_SEGMENT_S:
            out.append(f"repeatability.settle_s: {rp.settle_s} must be in [0, {MAX_SEGMENT_S:g}] s")
        if rp.seed < 0:
            out.append(f"repeatability.seed: {rp.seed} must be >= 0")
    if len(scenario.resolution_axis) != 3 or not any(v != 0 for v in scenario.resolution_axis):
        out.append(f"resolution_axis: {scenario.resolution_axis} must be 3 numbers, not all zero")
    return out


def scenario_extra_problems(scenario) -> list:
    """The Scenario checks added by issue 6 (run by Scenario.problems)."""
    out = []
    if scenario.duration_s is not None and scenario.duration_s > MAX_SIMULATED_S:
        out.append(f"duration_s: {scenario.duration_s:g} s is longer than allowed ({MAX_SIMULATED_S:g} s)")
    if scenario.commands_from and scenario.diagram.commands:
        out.append(
            f"diagram.commands: {len(scenario.diagram.commands)} segment(s) that would be ignored: "
            f"commands_from ({scenario.commands_from!r}) gives the commands; give one or the other"
        )
    spec = scenario.ship_motion_spec
    variant = scenario.variants[0] if scenario.variants else None
    used = variant is not None and scenario.ship_motion_for(variant) is spec
    if spec is not None and not used:  # a used spec is checked with the diagram
        out += ship_motion_checks(spec, "ship_motion_spec")[0]
    return out


def scenario_warnings(scenario) -> list:
    """Warnings of a valid scenario: its ship motion and every variant's commands."""
    from shipcrane_drake.errors import ConfigError

    out = []
    if scenario.ship_motion_spec is not None:
        out += ship_motion_checks(scenario.ship_motion_spec, "ship_motion_spec")[1]
    seen = set()
    for variant in scenario.variants:
        try:
            config = scenario.diagram_config(variant)
            config.validate()
        except (ConfigError, ValueError, FileNotFoundError, RecursionError):
            continue
        for text in config_problems(config)[1]:
            if text.startswith("ship_motion."):
                continue  # reported above, as ship_motion_spec
            text = _segment_source(scenario, text)
            if text not in seen:
                seen.add(text)
                out.append(f"diagram.{text}" if text.startswith(("commands", "start_")) else text)
    return out


def _segment_source(scenario, text: str) -> str:
    """'commands[k] ...' of a generated segment -> named after its generator."""
    if not text.startswith("commands["):
        return text
    try:
        k = int(text[len("commands["):text.index("]")])
    except ValueError:
        return text
    base = len(scenario.diagram.commands)
    if scenario.commands_from:
        return f"commands_from ({scenario.commands_from}): " + text
    if k < base:
        return text
    rest = text[text.index("]") + 1:]
    if scenario.square_wave is not None:
        source = "square_wave (generated edge {}, from amplitude_m, frequency_hz and transition_s)"
    else:
        source = "repeatability (generated move {}, from mean_departure_m and peak_speed_m_s)"
    return source.format(k - base) + rest


def rename_generated(scenario, problems: list) -> list:
    """Scenario.problems' 'diagram.commands[k]' of generated segments named by their generator."""
    out = []
    for text in problems:
        if text.startswith("diagram.commands["):
            renamed = _segment_source(scenario, text[len("diagram."):])
            text = renamed if not renamed.startswith("commands[") else "diagram." + renamed
        elif text.startswith("diagram.ship_motion."):
            text = "ship_motion_spec." + text[len("diagram.ship_motion."):]
        out.append(text)
    return out


# --------------------------------------------------------------------------
# Scenario files and --set overrides
# --------------------------------------------------------------------------
def check_scenario_source(name_or_path: str, overrides=()) -> InputReport:
    """Loads and checks a scenario (bundled name or file) with ``--set`` overrides."""
    from shipcrane_drake.scenarios.schema import resolve_scenario_path

    try:
        path = resolve_scenario_path(name_or_path)
    except FileNotFoundError as error:
        return InputReport(None, [str(error)], [])
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        return InputReport(None, [f"{path}: cannot be read: {error.strerror}"], [])
    return check_scenario_text(data, source=Path(path).name, overrides=overrides,
                               base_dir=Path(path).resolve().parent)


def check_scenario_text(text, source: str = "scenario", overrides=(), base_dir=None) -> InputReport:
    """Every problem of a scenario document (text or bytes).

    ``base_dir``: the scenario file's folder, against which its relative file
    names (``diagram.gain_file``) are also looked up.
    """
    from pydrake.common.yaml import yaml_load_typed

    from shipcrane_drake.scenarios.schema import Scenario, resolve_relative_files

    check = check_document(text, Scenario, source, overrides)
    if check.data is None:
        return InputReport(None, check.problems, [])
    structural = list(check.problems)
    scenario = None
    if not structural and not overrides:
        try:
            scenario = yaml_load_typed(schema=Scenario, data=_text(text))
        except Exception as error:  # noqa: BLE001 - translated into a message
            structural += translate_loader_error(error, check, source)
    if scenario is None:
        try:
            scenario = build(Scenario, check.data)
        except Exception as error:  # noqa: BLE001
            return InputReport(None, structural + [f"{source}: cannot be read into the schema: {error}"], [])
    if base_dir is not None:
        resolve_relative_files(scenario, base_dir)
    errors = structural + [check.locate(p) for p in _semantic(scenario, check)]
    warnings = [] if errors else [check.locate(w) for w in scenario_warnings(scenario)]
    return InputReport(scenario, errors, warnings)


COMMAND_SOURCES = {"diagram", "square_wave", "repeatability", "commands_from", "start_from", ""}


def _top(path: str) -> str:
    return re.split(r"[.\[ (]", path, maxsplit=1)[0]


def _text(text) -> str:
    return text.decode("utf-8") if isinstance(text, bytes) else text


def _semantic(scenario, check: DocumentCheck) -> list:
    """Scenario.problems without the ones whose field was already rejected."""
    problems = list(dict.fromkeys(rename_generated(scenario, scenario.problems())))
    if not check.bad_paths:
        return problems

    # A rejected field's default stands in for it: drop what follows from that
    # (a problem in the same top-level group, or a segment name no longer there).
    bad_groups = {_top(bad) for bad in check.bad_paths}
    commands_bad = bool(bad_groups & COMMAND_SOURCES)

    def rejected(text):
        top = _top(text.partition(":")[0].strip())
        return top in bad_groups or (commands_bad and top == "segment_targets")

    return [p for p in problems if not rejected(p)]
