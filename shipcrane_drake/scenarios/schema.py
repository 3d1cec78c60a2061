"""Scenario files: a study of Chapter 4 as data (YAML read into dataclasses).

In the style of Drake's ``examples/hardware_sim``: a ``Scenario`` holds the
``DiagramConfig`` to build (payload, gains, start pose, the operator's command
segments, switches), the ship motion, which thesis targets apply to which
segments, the thesis's result to compare with, and the variants (comparison
runs) of the study. ``load_scenario(name_or_path)`` reads one with
``pydrake.common.yaml.yaml_load_typed``; ``Scenario.validate()`` lists every
problem at once.

Generated command segments:

* ``square_wave`` (Sec. 4.3.3): a square wave of the end-effector position
  along an axis; each edge is a smooth raised-cosine move of
  ``transition_s`` (Sec. 4.2, assumption 3: commands are smooth).
* ``repeatability`` (Sec. 4.3.4): ``count`` random out-and-back moves from
  the start point, seeded; each goes a random distance (uniform between 0.5
  and 1.5 of the mean departure) in a random 3D direction and back along the
  same path, at the given peak speed (default trapezoid profile), then settles.
* ``start_from``: begin where another scenario's commands leave the arm
  after a given segment (e.g. "near point D" of the heavy task), found by
  integrating its commands through the resolved-rate IK alone (kinematics,
  no dynamics).
"""

import copy
import dataclasses
import functools
import math
from dataclasses import field
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from shipcrane_drake.errors import ScenarioError
from shipcrane_drake.config.diagram_config import ConfigError, DiagramConfig
from shipcrane_drake.config.faults import FaultConfig
from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.model.ship_motion import ShipMotionSpec, thesis_ship_motion
from shipcrane_drake.config.commands import CommandSegment, duration_for_peak_speed, peak_speed

SCENARIO_DIR = DATA_DIR / "scenarios"
ANALYSES = ("tracking", "resolution", "repeatability", "friction_extraction")
SHIP_MOTIONS = ("none", "thesis", "custom")


# --------------------------------------------------------------------------
# Thesis targets and results (data/thesis_results.yaml)
# --------------------------------------------------------------------------
@dataclasses.dataclass
class Target:
    source: str = ""
    translational_m: float = 0.0
    orientation_deg: float = 0.0


@dataclasses.dataclass
class ThesisResult:
    source: str = ""
    peak_translational_m: Optional[float] = None
    mean_translational_m: Optional[float] = None
    segment_peaks_m: Dict[str, float] = field(default_factory=dict)
    max_final_error_m: Optional[float] = None
    mean_final_error_m: Optional[float] = None
    max_final_error_uncompensated_m: Optional[float] = None
    mean_final_error_uncompensated_m: Optional[float] = None
    uncompensated_peak_ratio: Optional[float] = None
    mean_percent_error: Optional[float] = None
    target_percent_error: Optional[float] = None
    note: str = ""


@dataclasses.dataclass
class ThesisResults:
    targets: Dict[str, Target] = field(default_factory=dict)
    results: Dict[str, ThesisResult] = field(default_factory=dict)


@functools.lru_cache(maxsize=None)
def thesis_results() -> ThesisResults:
    """Chapter 4's targets (Tables 4.1, 4.3) and results (4.2, 4.4, 4.5, 4.8)."""
    return yaml_load_typed(schema=ThesisResults, filename=str(DATA_DIR / "thesis_results.yaml"))


# --------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------
@dataclasses.dataclass
class SegmentTarget:
    """A thesis target (key of thesis_results.yaml) and the segments it covers."""

    target: str = ""
    segments: List[str] = field(default_factory=list)


@dataclasses.dataclass
class Variant:
    """A comparison run: the scenario with some switches changed."""

    name: str = "compensated"
    description: str = ""
    friction_compensation: Optional[bool] = None
    plant_friction: Optional[bool] = None
    ship_motion: Optional[str] = None
    ship_compensation: Optional[bool] = None
    max_segments: Optional[int] = None  # run only the first N command segments


@dataclasses.dataclass
class SquareWave:
    axis: List[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    amplitude_m: float = 0.0
    frequency_hz: float = 0.0
    cycles: int = 0
    transition_s: float = 0.0


@dataclasses.dataclass
class Repeatability:
    count: int = 0
    mean_departure_m: float = 0.0
    peak_speed_m_s: float = 0.0
    settle_s: float = 0.0
    seed: int = 0


@dataclasses.dataclass
class StartFrom:
    scenario: str = ""
    through_segment: str = ""


@dataclasses.dataclass
class FrictionExtractionSpec:
    """Sec. 4.3.6: which joint's estimator record to fit (Eq. 4.3)."""

    joint: int = 6


@dataclasses.dataclass
class Scenario:
    """One study of Chapter 4 (or a user's own), ready to run.

    Attributes:
        name, description, study: identification (study: thesis section).
        analysis: "tracking", "resolution", "repeatability" or
            "friction_extraction": what the metrics look at.
        diagram: the DiagramConfig (payload, gains, start, commands, switches).
        ship_motion: "none", "thesis" (Tables 4.6-4.7) or "custom"
            (``ship_motion_spec``).
        duration_s: simulated time; default the end of the commands.
        segment_targets: thesis targets per segment group.
        thesis_result: key of thesis_results.yaml to compare with.
        variants: the comparison runs (the first is the main one).
        resolution_axis: for "resolution", the axis whose error is reported.
        commands_from: take the command segments of another (bundled)
            scenario, e.g. the light-payload task for the ship-motion study.
        faults: sensor and model faults of every variant (faults.py); it
            replaces ``diagram.faults``.
    """

    name: str = ""
    description: str = ""
    study: str = ""
    analysis: str = "tracking"
    diagram: DiagramConfig = field(default_factory=DiagramConfig)
    ship_motion: str = "none"
    ship_motion_spec: Optional[ShipMotionSpec] = None
    duration_s: Optional[float] = None
    segment_targets: List[SegmentTarget] = field(default_factory=list)
    thesis_result: str = ""
    variants: List[Variant] = field(default_factory=lambda: [Variant()])
    square_wave: Optional[SquareWave] = None
    repeatability: Optional[Repeatability] = None
    start_from: Optional[StartFrom] = None
    friction_extraction: Optional[FrictionExtractionSpec] = None
    resolution_axis: List[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    commands_from: str = ""
    faults: Optional[FaultConfig] = None

    # ---- checks --------------------------------------------------------
    def problems(self) -> list[str]:
        """Every problem of this scenario, each naming its field."""
        from shipcrane_drake.checks.config_checks import generator_problems, scenario_extra_problems
        from shipcrane_drake.schema import instance_problems

        out = instance_problems(self)
        if out:  # wrong types: the checks below would not get far
            return out
        out = generator_problems(self) + scenario_extra_problems(self)
        if not self.name:
            out.append("name: must be a non-empty string")
        if self.analysis not in ANALYSES:
            out.append(f"analysis: {self.analysis!r} is not one of {list(ANALYSES)}")
        if self.ship_motion not in SHIP_MOTIONS:
            out.append(f"ship_motion: {self.ship_motion!r} is not one of {list(SHIP_MOTIONS)}")
        if self.ship_motion == "custom" and self.ship_motion_spec is None:
            out.append("ship_motion_spec: required when ship_motion is 'custom'")
        if self.duration_s is not None and (not math.isfinite(self.duration_s) or self.duration_s <= 0):
            out.append(f"duration_s: {self.duration_s} must be a finite number > 0 (s)")
        targets = thesis_results().targets
        names = {c.name for c in self.expanded_commands_or_empty()}
        for i, group in enumerate(self.segment_targets):
            if group.target not in targets:
                out.append(f"segment_targets[{i}].target: {group.target!r} is not one of {sorted(targets)}")
            for seg in group.segments:
                if seg not in names:
                    out.append(f"segment_targets[{i}].segments: {seg!r} is not a command segment name")
        if self.thesis_result and self.thesis_result not in thesis_results().results:
            out.append(f"thesis_result: {self.thesis_result!r} is not one of {sorted(thesis_results().results)}")
        if not self.variants:
            out.append("variants: at least one variant is needed")
        for i, variant in enumerate(self.variants):
            if variant.ship_motion is not None and variant.ship_motion not in SHIP_MOTIONS:
                out.append(f"variants[{i}].ship_motion: {variant.ship_motion!r} is not one of {list(SHIP_MOTIONS)}")
            if variant.max_segments is not None and variant.max_segments < 1:
                out.append(f"variants[{i}].max_segments: {variant.max_segments} must be >= 1")
        if self.square_wave is not None:
            sw = self.square_wave
            if not sw.amplitude_m > 0 or not sw.frequency_hz > 0 or sw.cycles < 1:
                out.append("square_wave: amplitude_m and frequency_hz must be > 0 and cycles >= 1")
            elif not 0 < sw.transition_s < 0.5 / sw.frequency_hz:
                out.append(
                    f"square_wave.transition_s: {sw.transition_s} must be in (0, {0.5 / sw.frequency_hz:.3f}) s "
                    "(half a period)"
                )
        if self.repeatability is not None:
            rp = self.repeatability
            if rp.count < 1 or not rp.mean_departure_m > 0 or not rp.peak_speed_m_s > 0 or rp.settle_s < 0:
                out.append("repeatability: count >= 1, mean_departure_m > 0, peak_speed_m_s > 0, settle_s >= 0")
        if self.commands_from:
            try:
                load_scenario(self.commands_from).expanded_commands()
            except (FileNotFoundError, ScenarioError) as error:
                out.append(f"commands_from: {error}")
            except RecursionError:
                out.append(f"commands_from: {self.commands_from!r} refers back to itself")
        if self.start_from is not None:
            try:
                other = load_scenario(self.start_from.scenario)
                if self.start_from.through_segment not in {c.name for c in other.expanded_commands()}:
                    out.append(
                        f"start_from.through_segment: {self.start_from.through_segment!r} is not a segment of "
                        f"{self.start_from.scenario!r}"
                    )
            except (FileNotFoundError, ScenarioError) as error:
                out.append(f"start_from.scenario: {error}")
            except RecursionError:
                out.append(f"start_from.scenario: {self.start_from.scenario!r} refers back to itself")
        if self.analysis == "friction_extraction" and self.friction_extraction is None:
            out.append("friction_extraction: required when analysis is 'friction_extraction'")
        if self.friction_extraction is not None and self.friction_extraction.joint not in (4, 5, 6):
            out.append(f"friction_extraction.joint: {self.friction_extraction.joint} must be 4, 5 or 6")
        try:
            config = self.diagram_config(self.variants[0] if self.variants else Variant())
        except (FileNotFoundError, ScenarioError, RecursionError, ValueError):
            config = None  # a broken start_from: reported above
        try:
            if config is not None:
                config.validate()
        except ConfigError as error:
            # a top-level faults: section is named as the user wrote it
            top_faults = self.faults is not None
            out += [p if top_faults and p.startswith("faults.") else f"diagram.{p}" for p in error.problems]
        return out

    def validate(self) -> "Scenario":
        problems = self.problems()
        if problems:
            raise ScenarioError(self.name or "scenario", problems)
        return self

    # ---- commands ------------------------------------------------------
    def expanded_commands(self) -> list[CommandSegment]:
        """The diagram's commands followed by the generated ones."""
        if self.commands_from:
            commands = load_scenario(self.commands_from).expanded_commands()
        else:
            commands = list(self.diagram.commands)
        if self.square_wave is not None:
            commands += square_wave_commands(self.square_wave)
        if self.repeatability is not None:
            commands += repeatability_commands(self.repeatability)
        return commands

    def expanded_commands_or_empty(self) -> list[CommandSegment]:
        from shipcrane_drake.checks.config_checks import generator_problems

        if generator_problems(self):  # generating would fail or never end
            return []
        try:
            return self.expanded_commands()
        except (ValueError, ZeroDivisionError, FileNotFoundError, RecursionError):
            return []

    def ship_motion_for(self, variant: Variant) -> Optional[ShipMotionSpec]:
        choice = variant.ship_motion or self.ship_motion
        if choice == "thesis":
            return thesis_ship_motion()
        if choice == "custom":
            return self.ship_motion_spec
        return None

    def diagram_config(self, variant: Variant) -> DiagramConfig:
        """The DiagramConfig of one variant of this scenario."""
        config = copy.deepcopy(self.diagram)
        config.commands = self.expanded_commands_or_empty()
        if variant.max_segments is not None:
            keep = _first_moves(
                variant.max_segments, generated=self.repeatability is not None, base=len(self.diagram.commands)
            )
            config.commands = config.commands[:keep]
        for name in ("friction_compensation", "plant_friction", "ship_compensation"):
            value = getattr(variant, name)
            if value is not None:
                setattr(config, name, value)
        config.ship_motion = self.ship_motion_for(variant)
        if self.faults is not None:
            config.faults = copy.deepcopy(self.faults)
        if self.start_from is not None:
            config.start_q = start_configuration_after(self.start_from)
        return config

    def variant(self, name: str) -> Variant:
        for variant in self.variants:
            if variant.name == name:
                return variant
        raise ScenarioError(self.name, [f"variant: {name!r} is not one of {[v.name for v in self.variants]}"])

    def duration_for(self, config: DiagramConfig) -> float:
        if self.duration_s is not None:
            return self.duration_s
        return sum(c.total_s for c in config.commands) or 1.0


def _first_moves(count, generated, base) -> int:
    """Number of command segments covering the first ``count`` moves.

    For generated out-and-back moves (repeatability) a move is two segments.
    """
    if generated:
        return base + 2 * count
    return count


# --------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------
def square_wave_commands(sw: SquareWave) -> list[CommandSegment]:
    """Edges of a square wave: +A, then alternately -A, +A ... (2 per cycle)."""
    axis = np.asarray(sw.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    half = 0.5 / sw.frequency_hz
    commands = []
    for k in range(2 * sw.cycles):
        sign = 1.0 if k % 2 == 0 else -1.0
        commands.append(
            CommandSegment(
                name=f"edge-{k + 1}",
                mode="cartesian",
                duration_s=sw.transition_s,
                settle_s=half - sw.transition_s,
                translation_m=(sign * sw.amplitude_m * axis).tolist(),
            )
        )
    return commands


def repeatability_commands(rp: Repeatability) -> list[CommandSegment]:
    """Seeded random out-and-back moves (Sec. 4.3.4)."""
    rng = np.random.default_rng(rp.seed)
    commands = []
    for k in range(rp.count):
        direction = rng.standard_normal(3)
        direction /= np.linalg.norm(direction)
        distance = rp.mean_departure_m * rng.uniform(0.5, 1.5)
        duration = duration_for_peak_speed(distance, rp.peak_speed_m_s)
        assert math.isclose(peak_speed(distance, duration), rp.peak_speed_m_s)
        out = (distance * direction).tolist()
        back = (-distance * direction).tolist()
        commands.append(CommandSegment(name=f"out-{k + 1}", mode="cartesian", duration_s=duration, translation_m=out))
        commands.append(
            CommandSegment(name=f"back-{k + 1}", mode="cartesian", duration_s=duration, settle_s=rp.settle_s, translation_m=back)
        )
    return commands


@functools.lru_cache(maxsize=None)
def _start_configuration_cached(scenario: str, through_segment: str) -> tuple:
    from shipcrane_drake.checks.replay import replay_commands

    other = load_scenario(scenario)
    commands = other.expanded_commands()
    names = [c.name for c in commands]
    keep = names.index(through_segment) + 1
    config = other.diagram_config(other.variants[0])
    q = replay_commands(config, commands[:keep])
    return tuple(q.tolist())


def start_configuration_after(start: StartFrom) -> list[float]:
    """start_q (deg, m for joint 3) where ``start`` says the arm is."""
    from shipcrane_drake.model.parameters import manipulator_parameters

    q = np.asarray(_start_configuration_cached(start.scenario, start.through_segment))
    prismatic = manipulator_parameters().is_prismatic()
    return np.where(prismatic, q, np.rad2deg(q)).tolist()


# --------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------
def bundled_scenarios() -> dict[str, Path]:
    """name -> path of the scenario files shipped with the package."""
    return {path.stem: path for path in sorted(SCENARIO_DIR.glob("*.yaml"))}


def resolve_scenario_path(name_or_path: str) -> Path:
    if not name_or_path:
        raise FileNotFoundError(f"no scenario named: give a bundled name {sorted(bundled_scenarios())} or a .yaml file")
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.exists():
            raise FileNotFoundError(f"scenario file {str(path)!r} does not exist")
        if not path.is_file():
            raise FileNotFoundError(f"{str(path)!r} is a folder, not a scenario file")
        return path
    bundled = bundled_scenarios()
    if name_or_path not in bundled:
        raise FileNotFoundError(
            f"no bundled scenario {name_or_path!r}; bundled are {sorted(bundled)} (or give a .yaml file)"
        )
    return bundled[name_or_path]


def load_scenario(name_or_path: str) -> Scenario:
    """Reads a scenario by bundled name or file path.

    Raises ScenarioError listing every structural problem (unknown keys,
    wrong types, NaN/inf, YAML syntax) with its line; the values are checked
    by ``Scenario.problems()``.
    """
    path = resolve_scenario_path(name_or_path)
    # Scenarios refer to each other (commands_from, start_from): read each file once.
    return copy.deepcopy(_load_scenario_file(str(path.resolve()), path.stat().st_mtime_ns))


@functools.lru_cache(maxsize=32)
def _load_scenario_file(filename: str, mtime_ns: int) -> Scenario:
    from shipcrane_drake.schema import check_document, translate_loader_error

    path = Path(filename)
    data = path.read_bytes()
    # yaml_load_typed names neither the field nor the line of a problem (and
    # raises on the first): check the document's structure first.
    check = check_document(data, Scenario, path.name)
    if check.problems:
        raise ScenarioError(path.stem, check.problems)
    try:
        scenario = yaml_load_typed(schema=Scenario, data=data.decode("utf-8"))
    except Exception as error:  # noqa: BLE001 - translated into a field and line
        raise ScenarioError(path.stem, translate_loader_error(error, check, path.name)) from error
    return resolve_relative_files(scenario, path.parent)


def resolve_relative_files(scenario: Scenario, base_dir) -> Scenario:
    """Makes a relative ``diagram.gain_file`` that lies beside the scenario file absolute.

    A scenario's own file names are relative to its folder, so it runs from
    any working directory; a name found relative to the working directory,
    or a bundled gain file's bare name, is left as it is (as before).
    """
    gain_file = scenario.diagram.gain_file
    if gain_file and not Path(gain_file).is_absolute() and not Path(gain_file).is_file():
        beside = Path(base_dir) / gain_file
        if beside.is_file():
            scenario.diagram.gain_file = str(beside.resolve())
    return scenario
