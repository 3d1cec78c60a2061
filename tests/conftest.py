import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from shipcrane_drake import add_manipulator
from shipcrane_drake.model.parameters import manipulator_parameters


def make_plant(payload="heavy", time_step=0.0):
    """A finalized plant with the arm and ``payload``, and a default context."""
    plant = MultibodyPlant(time_step)
    arm = add_manipulator(plant, payload)
    plant.Finalize()
    return plant, arm, plant.CreateDefaultContext()


@pytest.fixture
def params():
    return manipulator_parameters()


@pytest.fixture
def rng():
    return np.random.default_rng(20050408)  # the thesis's signature date


@pytest.fixture(scope="session")
def meshcat():
    """One Meshcat server (localhost) for every test that draws."""
    from shipcrane_drake.viz.arm_view import start_meshcat  # deferred: only the drawing tests start a server

    return start_meshcat()
