"""Graphviz export of the control diagram for design review (``diagrams/``).

``shipcrane diagram`` writes ``diagrams/position_control.dot`` (always) and
``diagrams/position_control.svg`` (when Graphviz's ``dot`` is installed) for
the full diagram of the ship-motion configuration, which holds every block.
Drake names Graphviz nodes after system ids, a process-wide counter; they are
renumbered by first appearance so the committed file changes only when the
diagram does. The SVG carries
the SHA-256 of the .dot it was rendered from, so a test can tell it is current
without needing Graphviz.
"""

import hashlib
import re
import shutil
import subprocess
from pathlib import Path

from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.model.ship_frames import thesis_ship_motion

REPO_DIAGRAM_DIR = Path(__file__).resolve().parents[2] / "diagrams"
DIAGRAM_NAME = "position_control"
SOURCE_HASH_PREFIX = "<!-- shipcrane_drake dot sha256: "


def review_config() -> DiagramConfig:
    """The configuration drawn: heavy payload, ship motion and every switch on."""
    return DiagramConfig(payload="heavy", ship_motion=thesis_ship_motion())


_GRAPHVIZ_ID = re.compile(r"\b(s|cluster|_)(\d+)(?=(?:in|out|diagram|subsystems)?\b)")


def _stable_ids(dot: str) -> str:
    """Renumbers Drake's system ids (a process-wide counter) by first appearance."""
    ids = {}

    def rename(match):
        number = ids.setdefault(match.group(2), str(len(ids)))
        return match.group(1) + number

    lines = _GRAPHVIZ_ID.sub(rename, dot).split("\n")
    # Drake lists the edges in an unspecified order: sort them in place.
    edge_rows = [i for i, line in enumerate(lines) if "->" in line]
    for i, line in zip(edge_rows, sorted(lines[i] for i in edge_rows)):
        lines[i] = line
    return "\n".join(lines)


def graphviz_source(max_depth: int = 1) -> str:
    diagram, _ = build_diagram(review_config(), logging=False)
    dot = diagram.GetGraphvizString(max_depth=max_depth, options={"plant/split": "I/O"})
    return _stable_ids(dot)


def dot_sha256(dot: str) -> str:
    return hashlib.sha256(dot.encode()).hexdigest()


def render_svg(dot: str) -> str | None:
    """SVG text rendered by Graphviz, or None when ``dot`` is not installed."""
    executable = shutil.which("dot")
    if executable is None:
        return None
    svg = subprocess.run([executable, "-Tsvg"], input=dot, capture_output=True, text=True, check=True).stdout
    stamp = f"{SOURCE_HASH_PREFIX}{dot_sha256(dot)} -->\n"
    head, sep, rest = svg.partition("<svg")
    return head + stamp + sep + rest


def write_diagrams(directory: Path = REPO_DIAGRAM_DIR) -> list[Path]:
    """Writes the .dot (and the .svg if Graphviz is present); returns the paths."""
    directory.mkdir(parents=True, exist_ok=True)
    dot = graphviz_source()
    written = [directory / f"{DIAGRAM_NAME}.dot"]
    written[0].write_text(dot)
    svg = render_svg(dot)
    if svg is not None:
        path = directory / f"{DIAGRAM_NAME}.svg"
        path.write_text(svg)
        written.append(path)
    return written


def svg_source_hash(svg_text: str) -> str | None:
    match = re.search(re.escape(SOURCE_HASH_PREFIX) + r"([0-9a-f]{64})", svg_text)
    return match.group(1) if match else None
