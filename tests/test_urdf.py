"""The committed urdf/ folder is the generator's output, and parses in Drake."""

from pathlib import Path

import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from shipcrane_drake.model.urdf import REPO_URDF_DIR, URDF_PACKAGE_NAME, generated_files
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


def test_committed_urdf_files_equal_the_generator_output():
    files = generated_files(ARM)
    stale = [name for name, text in files.items() if (REPO_URDF_DIR / name).read_text() != text]
    assert not stale, f"run `shipcrane generate-urdf`: stale files {stale}"
    extra = {p.name for p in REPO_URDF_DIR.iterdir()} - set(files)
    assert not extra, f"urdf/ holds files the generator does not make: {extra}"


@pytest.mark.parametrize("name", ["shipcrane_standard_tool.urdf", "shipcrane_heavy_tool.urdf"])
def test_package_uri_resolves(name):
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(REPO_URDF_DIR / "package.xml"))
    (arm,) = parser.AddModels(url=f"package://{URDF_PACKAGE_NAME}/{name}")
    for frame in ["base", "end_effector"] + [f"dh_frame_{i}" for i in range(7)]:
        assert plant.HasFrameNamed(frame, arm)
    for i in range(1, 7):
        assert plant.HasJointNamed(f"joint_{i}", arm)
        assert plant.HasBodyNamed(f"link_{i}", arm)
    assert plant.num_actuators() == 6


def test_every_link_has_visual_geometry():
    text = Path(REPO_URDF_DIR / "shipcrane_heavy_tool.urdf").read_text()
    for i in range(1, 7):
        link = text.split(f'<link name="link_{i}">')[1].split("</link>")[0]
        assert "<visual>" in link
