"""Reading overlays: another plausible reading of the unknowns, selected by name, never the default.

A reading overlay (``data/readings/NAME.yaml``, or any file) holds values for
some of the unknowns of ``data/unknowns.yaml`` that live in
``plant_assumptions`` (the transmission, Table C.2's scale, the operator's
profile, pose A's q3), and where they came from::

    provenance: {spec: thesis-fit.yaml, seed: 14, fit_set: [...], objective: ..., runs: 192}
    plant_assumptions: {gear_ratio_r: 4.1, ramp_fraction: 0.31, ...}

``shipcrane calibrate`` writes one (``DIR/reading.yaml``); the bundled
``calibrated`` is the committed result of the ``thesis-fit`` calibration
(issue 14). A scenario selects one with ``reading: calibrated`` (or the CLI
with ``--reading calibrated``, the same field); without it a run uses the
documented reading (docs/model.md), which no overlay ever replaces.

Rules, checked when the overlay is read (:func:`overlay_problems`): every
value is an unknown's (``data/unknowns.yaml``), within that unknown's bounds;
nothing the thesis fixes can appear (no unknown is such a value). A scenario
that sets one of the overlay's fields itself is refused: which one wins
would otherwise be silent.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import yaml

from shipcrane_drake.config.plant_assumptions import PlantAssumptions
from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.scenarios.unknowns import UNKNOWNS_FILE, load_unknowns

READINGS_DIR = DATA_DIR / "readings"
PREFIX = "plant_assumptions."
SECTIONS = ("provenance", "plant_assumptions")


@dataclasses.dataclass
class ReadingOverlay:
    """One reading overlay: its name, file, provenance and ``plant_assumptions`` values."""

    name: str
    path: Path
    provenance: dict
    plant_assumptions: dict

    def describe(self) -> str:
        """One line for a run's metrics and the report: the name, the file and what made it."""
        p = self.provenance
        made = f"{p.get('spec', '?')}, seed {p.get('seed', '?')}, {p.get('runs', '?')} runs" if p else "no provenance"
        return f"{self.name} ({made})"


def bundled_readings() -> dict:
    """name -> file of the readings bundled in data/readings/."""
    return {p.stem: p for p in sorted(READINGS_DIR.glob("*.yaml"))}


def resolve_reading_path(name_or_path: str, base_dir=None) -> Path:
    """The file of a bundled reading's name or of a path (relative to ``base_dir`` first); ValueError if neither."""
    bundled = bundled_readings()
    if name_or_path in bundled:
        return bundled[name_or_path]
    candidates = [Path(name_or_path)]
    if base_dir is not None and not Path(name_or_path).is_absolute():
        candidates.insert(0, Path(base_dir) / name_or_path)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    names = ", ".join(bundled) or "none"
    raise ValueError(f"{name_or_path!r} is neither a bundled reading ({names}) nor a reading file")


def overlay_problems(document, source: str) -> list[str]:
    """Every problem of an overlay document: its sections, unknown fields, values outside their bounds."""
    if not isinstance(document, dict):
        return [f"{source}: a reading is a mapping with the sections {list(SECTIONS)}"]
    problems = [f"{source}: {key!r} is not a section of a reading (they are {list(SECTIONS)})"
                for key in document if key not in SECTIONS]
    values = document.get("plant_assumptions")
    if not isinstance(values, dict) or not values:
        return problems + [f"{source}: plant_assumptions: needs at least one unknown's value"]
    if not isinstance(document.get("provenance", {}), dict):
        problems.append(f"{source}: provenance: must be a mapping (spec, seed, fit_set, objective, runs)")
    unknowns = {u.path[len(PREFIX):]: u for u in load_unknowns() if u.path.startswith(PREFIX)}
    for key, value in values.items():
        unknown = unknowns.get(key)
        if unknown is None:
            problems.append(f"{source}: plant_assumptions.{key}: not an unknown of {UNKNOWNS_FILE.name}; a reading "
                            f"may set only {sorted(unknowns)}")
        elif not unknown.contains(value):
            allowed = unknown.options() if unknown.distribution == "choice" else f"[{unknown.low:g}, {unknown.high:g}]"
            problems.append(f"{source}: plant_assumptions.{key}: {value!r} is outside its bounds {allowed} "
                            f"({UNKNOWNS_FILE.name}, docs/model.md \"Unknowns and their bounds\")")
    return problems


def load_reading(name_or_path: str, base_dir=None) -> ReadingOverlay:
    """The overlay of a bundled name or a file; ValueError listing every problem."""
    path = resolve_reading_path(name_or_path, base_dir)
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"{path.name}: cannot be read as YAML: {error}") from None
    problems = overlay_problems(document, path.name)
    if problems:
        raise ValueError("; ".join(problems))
    return ReadingOverlay(name=path.stem, path=path, provenance=dict(document.get("provenance") or {}),
                          plant_assumptions=dict(document["plant_assumptions"]))


def with_reading(assumptions: PlantAssumptions, overlay: ReadingOverlay) -> tuple[PlantAssumptions, list[str]]:
    """(the assumptions with the overlay's values, problems): a field set both here and in the overlay is a problem."""
    given = assumptions.given()
    clashes = [f"plant_assumptions.{key}: set to {given[key]!r} by the scenario and to {value!r} by the reading "
               f"{overlay.name!r}; keep one" for key, value in overlay.plant_assumptions.items()
               if key in given and given[key] != value]
    return dataclasses.replace(assumptions, **overlay.plant_assumptions), clashes


def reading_yaml(provenance: dict, plant_assumptions: dict, header: str = "") -> str:
    """The text of an overlay file (what ``shipcrane calibrate`` writes), checked before it is returned."""
    document = {"provenance": provenance, "plant_assumptions": plant_assumptions}
    problems = overlay_problems(document, "reading")
    if problems:
        raise ValueError("; ".join(problems))
    comment = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return comment + yaml.safe_dump(document, sort_keys=False)
