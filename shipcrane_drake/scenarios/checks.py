"""The checks of a scenario (issue 6, part 1): every problem at once, before a run.

Three layers, each naming the field, the value and what is allowed:

1. structure (``schema.py``): YAML syntax, unknown or duplicate keys, wrong
   types, NaN/inf, with the YAML line (or the ``--set`` that gave it);
2. values (``scenario_problems`` here; ``DiagramConfig.problems`` and
   ``checks.config_checks.validate_config`` for the diagram): ranges,
   durations, payload, gains, start pose, ship motion;
3. motion (``checks/motion.py``): a kinematic replay of the commands for
   joint speeds, singularities and joint ranges along the path.

Errors stop the run (CLI exit code 2). Warnings are printed and recorded in
the run's metrics (``input_warnings``). The thresholds are documented in
docs/model.md ("Input checks").
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from pathlib import Path

from shipcrane_drake.checks.config_checks import MAX_SIMULATED_S, config_problems, ship_motion_checks, validate_config
from shipcrane_drake.errors import ConfigError, ScenarioError
from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.config.diagram_config import CONTROLLER_CHOICES, SETPOINT_WEIGHT_CHOICES
from shipcrane_drake.scenarios.generators import generator_problems
from shipcrane_drake.scenarios.scenario import (
    ANALYSES,
    SHIP_MOTIONS,
    Variant,
    load_scenario,
    parse_scenario,
    resolve_scenario_path,
    thesis_target_presets,
)
from shipcrane_drake.schema import DocumentCheck, instance_problems


def scenario_problems(scenario) -> list[str]:
    """Every problem of a scenario's values, each naming its field."""
    out = instance_problems(scenario)
    if out:  # wrong types: the checks below would not get far
        return out
    out = generator_problems(scenario) + scenario_extra_problems(scenario)
    if len(scenario.resolution_axis) != 3 or not any(v != 0 for v in scenario.resolution_axis):
        out.append(f"resolution_axis: {scenario.resolution_axis} must be 3 numbers, not all zero")
    if not scenario.name:
        out.append("name: must be a non-empty string")
    if scenario.analysis not in ANALYSES:
        out.append(f"analysis: {scenario.analysis!r} is not one of {list(ANALYSES)}")
    if scenario.ship_motion not in SHIP_MOTIONS:
        out.append(f"ship_motion: {scenario.ship_motion!r} is not one of {list(SHIP_MOTIONS)}")
    if scenario.ship_motion == "custom" and scenario.ship_motion_spec is None:
        out.append("ship_motion_spec: required when ship_motion is 'custom'")
    if scenario.duration_s is not None and (not math.isfinite(scenario.duration_s) or scenario.duration_s <= 0):
        out.append(f"duration_s: {scenario.duration_s} must be a finite number > 0 (s)")
    out += target_problems(scenario)
    if scenario.thesis_result and scenario.thesis_result not in thesis_results().results:
        out.append(f"thesis_result: {scenario.thesis_result!r} is not one of {sorted(thesis_results().results)}")
    if not scenario.variants:
        out.append("variants: at least one variant is needed")
    for i, variant in enumerate(scenario.variants):
        if variant.ship_motion is not None and variant.ship_motion not in SHIP_MOTIONS:
            out.append(f"variants[{i}].ship_motion: {variant.ship_motion!r} is not one of {list(SHIP_MOTIONS)}")
        if variant.controller is not None and variant.controller not in CONTROLLER_CHOICES:
            out.append(f"variants[{i}].controller: {variant.controller!r} is not one of {list(CONTROLLER_CHOICES)}")
        if variant.setpoint_weight is not None and variant.setpoint_weight not in SETPOINT_WEIGHT_CHOICES:
            out.append(f"variants[{i}].setpoint_weight: {variant.setpoint_weight!r} is not one of "
                       f"{list(SETPOINT_WEIGHT_CHOICES)}")
        if variant.joystick_noise is not None:
            out += variant.joystick_noise.validate(f"variants[{i}].joystick_noise")
        if variant.max_segments is not None and variant.max_segments < 1:
            out.append(f"variants[{i}].max_segments: {variant.max_segments} must be >= 1")
    if scenario.square_wave is not None:
        sw = scenario.square_wave
        if not sw.amplitude_m > 0 or not sw.frequency_hz > 0 or sw.cycles < 1:
            out.append("square_wave: amplitude_m and frequency_hz must be > 0 and cycles >= 1")
        elif not 0 < sw.transition_s < 0.5 / sw.frequency_hz:
            out.append(
                f"square_wave.transition_s: {sw.transition_s} must be in (0, {0.5 / sw.frequency_hz:.3f}) s "
                "(half a period)"
            )
    if scenario.repeatability is not None:
        rp = scenario.repeatability
        if rp.count < 1 or not rp.mean_departure_m > 0 or not rp.peak_speed_m_s > 0 or rp.settle_s < 0:
            out.append("repeatability: count >= 1, mean_departure_m > 0, peak_speed_m_s > 0, settle_s >= 0")
    if scenario.commands_from:
        try:
            load_scenario(scenario.commands_from).expanded_commands()
        except (FileNotFoundError, ScenarioError) as error:
            out.append(f"commands_from: {error}")
        except RecursionError:
            out.append(f"commands_from: {scenario.commands_from!r} refers back to itself")
    if scenario.start_from is not None:
        try:
            other = load_scenario(scenario.start_from.scenario)
            if scenario.start_from.through_segment not in {c.name for c in other.expanded_commands()}:
                out.append(
                    f"start_from.through_segment: {scenario.start_from.through_segment!r} is not a segment of "
                    f"{scenario.start_from.scenario!r}"
                )
        except (FileNotFoundError, ScenarioError) as error:
            out.append(f"start_from.scenario: {error}")
        except RecursionError:
            out.append(f"start_from.scenario: {scenario.start_from.scenario!r} refers back to itself")
    if scenario.analysis == "friction_extraction" and scenario.friction_extraction is None:
        out.append("friction_extraction: required when analysis is 'friction_extraction'")
    if scenario.friction_extraction is not None and scenario.friction_extraction.joint not in (4, 5, 6):
        out.append(f"friction_extraction.joint: {scenario.friction_extraction.joint} must be 4, 5 or 6")
    try:
        config = scenario.diagram_config(scenario.variants[0] if scenario.variants else Variant())
    except (FileNotFoundError, ScenarioError, RecursionError, ValueError):
        config = None  # a broken start_from: reported above
    try:
        if config is not None:
            validate_config(config)
    except ConfigError as error:
        # a top-level faults: or plant_assumptions: section is named as the user wrote it
        top = tuple(f"{name}." for name in ("faults", "plant_assumptions") if getattr(scenario, name) is not None)
        out += [p if top and p.startswith(top) else f"diagram.{p}" for p in error.problems]
    return out


def target_problems(scenario) -> list[str]:
    """The scenario's own ``targets`` and what ``segment_targets`` names (item 7 of issue 18).

    A target's name is not empty, not a thesis preset's (a preset keeps the
    meaning its table gives it, in every scenario's metrics) and given once;
    its limits are finite and > 0 (orientation at most 180 deg). Each
    ``segment_targets`` entry names a preset or one of ``targets`` ("did you
    mean"), and covers command segments, each judged by one target only.
    """
    out = []
    presets = thesis_target_presets()
    seen = {}
    for i, spec in enumerate(scenario.targets):
        where = f"targets[{i}]"
        if not spec.name.strip():
            out.append(f"{where}.name: must be a non-empty name (what segment_targets[].target gives)")
        elif spec.name in presets:
            preset = presets[spec.name]
            out.append(
                f"{where}.name: {spec.name!r} is a thesis preset ({preset.source}: {preset.translational_m:g} m, "
                f"{preset.orientation_deg:g} deg); give your own target another name, or use the preset as it is "
                "in segment_targets")
        elif spec.name in seen:
            out.append(f"{where}.name: {spec.name!r} is also targets[{seen[spec.name]}]; give each target once")
        else:
            seen[spec.name] = i
        if not (math.isfinite(spec.translational_m) and spec.translational_m > 0):
            out.append(f"{where}.translational_m: {spec.translational_m} must be a finite number > 0 (m)")
        if not (math.isfinite(spec.orientation_deg) and 0 < spec.orientation_deg <= 180):
            out.append(f"{where}.orientation_deg: {spec.orientation_deg} must be in (0, 180] (deg)")
    known = list(presets) + [name for name in seen]
    names = {c.name for c in scenario.expanded_commands_or_empty()}
    judged = {}
    for i, group in enumerate(scenario.segment_targets):
        if group.target not in known:
            close = difflib.get_close_matches(group.target, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            own = f"; this scenario's targets: {sorted(seen)}" if seen else "; declare your own under targets:"
            out.append(f"segment_targets[{i}].target: {group.target!r} is not a target{hint}; "
                       f"the thesis presets are {sorted(presets)}{own}")
        for seg in group.segments:
            if seg not in names:
                out.append(f"segment_targets[{i}].segments: {seg!r} is not a command segment name")
            elif seg in judged:
                j = judged[seg]
                out.append(f"segment_targets[{i}].segments: {seg!r} is already judged by segment_targets[{j}] "
                           f"({scenario.segment_targets[j].target!r}); give each segment one target")
            else:
                judged[seg] = i
    return out


def target_warnings(scenario) -> list[str]:
    """A declared target that no ``segment_targets`` entry names judges nothing."""
    used = {group.target for group in scenario.segment_targets}
    return [f"targets[{i}]: {spec.name!r} is declared but no segment_targets entry names it; it judges nothing"
            for i, spec in enumerate(scenario.targets) if spec.name and spec.name not in used]


def validate_scenario(scenario):
    """The scenario itself; raises ScenarioError listing every problem."""
    problems = scenario_problems(scenario)
    if problems:
        raise ScenarioError(scenario.name or "scenario", problems)
    return scenario


@dataclasses.dataclass
class InputReport:
    """What the checks found: ``errors`` stop the run, ``warnings`` are recorded."""

    scenario: object
    errors: list
    warnings: list

    @property
    def ok(self) -> bool:
        return not self.errors


def scenario_extra_problems(scenario) -> list:
    """The bounds of a scenario's durations, commands and unused ship motion (issue 6)."""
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
    sea_used = variant is not None and (variant.ship_motion or scenario.ship_motion) == "sea_state"
    if scenario.sea_state is not None and not sea_used:
        out += scenario.sea_state.problems("sea_state")
    return out


def scenario_warnings(scenario) -> list:
    """Warnings of a valid scenario: its ship motion and every variant's commands."""
    out = target_warnings(scenario)
    if scenario.ship_motion_spec is not None:
        out += ship_motion_checks(scenario.ship_motion_spec, "ship_motion_spec")[1]
    seen = set()
    for variant in scenario.variants:
        try:
            config = scenario.diagram_config(variant)
            validate_config(config)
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
    """scenario_problems' 'diagram.commands[k]' of generated segments named by their generator."""
    out = []
    for text in problems:
        if text.startswith("diagram.commands["):
            renamed = _segment_source(scenario, text[len("diagram."):])
            text = renamed if not renamed.startswith("commands[") else "diagram." + renamed
        elif text.startswith("diagram.ship_motion.sea_state.") and scenario.ship_motion == "sea_state":
            text = text[len("diagram.ship_motion."):]  # the scenario's own sea_state: section
        elif text.startswith("diagram.ship_motion."):
            text = "ship_motion_spec." + text[len("diagram.ship_motion."):]
        out.append(text)
    return out


def check_scenario_source(name_or_path: str, overrides=()) -> InputReport:
    """Loads and checks a scenario (bundled name or file) with ``--set`` overrides."""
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
    """Every problem of a scenario document (text or bytes) with ``--set`` overrides.

    ``base_dir``: the scenario file's folder, against which its relative file
    names (``diagram.gain_file``) are also looked up.
    """
    scenario, check, structural = parse_scenario(text, source, overrides, base_dir)
    if scenario is None:
        return InputReport(None, structural, [])
    errors = structural + [check.locate(p) for p in _semantic(scenario, check)]
    warnings = [] if errors else [check.locate(w) for w in scenario_warnings(scenario)]
    return InputReport(scenario, errors, warnings)


_TARGET_ENTRY = re.compile(r"^targets\[\d+\]")
COMMAND_SOURCES = {"diagram", "square_wave", "repeatability", "commands_from", "start_from", ""}


def _top(path: str) -> str:
    return re.split(r"[.\[ (]", path, maxsplit=1)[0]


def _semantic(scenario, check: DocumentCheck) -> list:
    """scenario_problems without the ones whose field was already rejected."""
    problems = list(dict.fromkeys(rename_generated(scenario, scenario_problems(scenario))))
    if not check.bad_paths:
        return problems

    # A rejected field's default stands in for it: drop what follows from that
    # (a problem in the same top-level group, or a segment name no longer there).
    bad_groups = {_top(bad) for bad in check.bad_paths}
    commands_bad = bool(bad_groups & COMMAND_SOURCES)
    # targets: entries stand alone: a rejected one hides only its own problems
    bad_targets = {m.group(0) for m in (_TARGET_ENTRY.match(bad) for bad in check.bad_paths) if m}
    if bad_targets and all(_TARGET_ENTRY.match(bad) for bad in check.bad_paths if _top(bad) == "targets"):
        bad_groups.discard("targets")

    def rejected(text):
        head = text.partition(":")[0].strip()
        top = _top(head)
        if top == "targets" and any(head == e or head.startswith(e + ".") for e in bad_targets):
            return True
        # a rejected targets: entry is not there to be named (segment_targets[i].target)
        unnamed = bool(bad_targets) and top == "segment_targets" and head.endswith(".target")
        return top in bad_groups or (commands_bad and top == "segment_targets") or unnamed

    return [p for p in problems if not rejected(p)]
