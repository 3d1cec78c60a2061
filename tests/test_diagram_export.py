"""diagrams/ holds the current Graphviz export of the control diagram."""

import shutil

import pytest

from shipcrane_drake.diagram.export import (
    DIAGRAM_NAME,
    REPO_DIAGRAM_DIR,
    dot_sha256,
    graphviz_source,
    render_svg,
    svg_source_hash,
)


@pytest.fixture(scope="module")
def dot():
    return graphviz_source()


def test_committed_dot_is_current(dot):
    committed = (REPO_DIAGRAM_DIR / f"{DIAGRAM_NAME}.dot").read_text()
    assert committed == dot, "run `shipcrane diagram` and commit diagrams/"


def test_committed_svg_was_rendered_from_the_current_dot(dot):
    svg = (REPO_DIAGRAM_DIR / f"{DIAGRAM_NAME}.svg").read_text()
    assert svg_source_hash(svg) == dot_sha256(dot), "run `shipcrane diagram` and commit diagrams/"


def test_every_block_is_drawn(dot):
    for block in [
        "joystick", "ResolvedRateIK", "JointPidController", "GravityShipCompensator",
        "TorqueController", "FriedlandParkEstimator", "JointFrictionPlant", "base_motion",
    ]:
        assert f"name={block}" in dot


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` not installed (apt-get install graphviz)")
def test_svg_renders(dot):
    svg = render_svg(dot)
    assert "<svg" in svg and svg_source_hash(svg) == dot_sha256(dot)
