import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from shipcrane_drake import add_manipulator
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


def make_plant(payload="heavy", time_step=0.0):
    """A finalized plant with the arm and ``payload``, and a default context."""
    plant = MultibodyPlant(time_step)
    arm = add_manipulator(plant, ARM, payload)
    plant.Finalize()
    return plant, arm, plant.CreateDefaultContext()


@pytest.fixture
def params():
    return ARM


@pytest.fixture
def rng():
    return np.random.default_rng(20050408)  # the thesis's signature date


@pytest.fixture(scope="session")
def meshcat():
    """One Meshcat server (localhost) for every test that draws."""
    from shipcrane_drake.viz.arm_view import start_meshcat  # deferred: only the drawing tests start a server

    return start_meshcat()


# Module fixtures that run whole studies, rigs, a wheel install or a report.
# Under pytest-xdist (`--dist loadgroup`, pyproject.toml) the tests that share
# one run on one worker, so the fixture is computed once, not once per worker.
SHARED_EXPENSIVE_FIXTURES = (
    "heavy", "light", "quick_report", "installed", "constant_stick", "oscillating_stick", "local_sweep",
    "one_roll_period", "replay", "sea_state_section",
)


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        for name in SHARED_EXPENSIVE_FIXTURES:
            if name in item.fixturenames:
                item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}.{name}"))
                break
