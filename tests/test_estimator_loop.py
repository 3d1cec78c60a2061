"""The Friedland-Park estimator's velocity feed-through loop (gains/estimator_loop.py).

The analysis says a velocity perturbation obeys dv[k+1] = dv[k] - G dv[k-1],
G = T (M^-1)_EE diag(J k mu |v|^(mu-1)), so it grows by sqrt(rho) per period
once rho = max eig G passes 1. These tests put the real FriedlandParkEstimator
block in a Drake loop with the arm's own coupling (the joints 4-6 block of
M^-1 for the heavy payload at pose A) and check the measured growth against
that prediction, on both sides of rho = 1, and for both readings of J.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.gains.estimator_loop import (
    ESTIMATED_JOINTS, estimator_inertia, estimator_loop, feedthrough_gain_matrix, feedthrough_growth_per_period,
    feedthrough_loop_gain, format_estimator_loop, inertia_ratios, unit_gain_speeds,
)
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.systems.friedland_park import FriedlandParkEstimator
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

T = 1e-3
E = list(ESTIMATED_JOINTS)


@pytest.fixture(scope="module")
def heavy_pose_a_mass_matrix():
    return ControllerModel(ARM, "heavy").mass_matrix(ARM.pose("A"))


def fp_gains():
    fp = ARM.controller.friedland_park
    return np.array(fp.k, dtype=float), np.array(fp.mu, dtype=float)


class CoupledJoints(LeafSystem):
    """v[k+1] = v[k] + T A tau[k]: joints 4-6 of the arm, A = (M^-1)_EE, no friction, no gravity."""

    def __init__(self, coupling, v0):
        super().__init__()
        self._A = np.asarray(coupling, dtype=float)
        self._tau = self.DeclareVectorInputPort("tau", 3)
        index = self.DeclareDiscreteState(np.asarray(v0, dtype=float))
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.DeclareStateOutputPort("v", index)

    def _update(self, context, state):
        v = context.get_discrete_state(0).CopyToVector()
        state.get_mutable_vector(0).SetFromVector(v + T * self._A @ self._tau.Eval(context))


def perturbation_growth(mass_matrix, inertia, v0, kick=1e-13, early=(20, 60), late=(80, 120)):
    """Per-period growth of a small velocity kick in the estimator + coupled-joints loop.

    tau_pid = 0, so z stays where the first update put it and v0 is the
    loop's equilibrium (a_hat = 0 there); the kick is added to the joints'
    velocities after 5 periods. The growth is measured between the largest
    |dv| in the periods ``early`` and ``late`` after the kick (the leading
    mode must lead by then). Returns (growth per period, largest |dv|).
    """
    k, mu = fp_gains()
    builder = DiagramBuilder()
    estimator = builder.AddSystem(FriedlandParkEstimator(k, mu, inertia, T))
    coupling = np.linalg.inv(mass_matrix)[np.ix_(E, E)]
    joints = builder.AddSystem(CoupledJoints(coupling, v0))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(joints.get_output_port(), estimator.GetInputPort("v_measured"))
    builder.Connect(zero.get_output_port(), estimator.GetInputPort("tau_pid"))
    builder.Connect(estimator.GetOutputPort("friction_estimate"), joints.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(5 * T)
    joint_context = joints.GetMyMutableContextFromRoot(context)
    state = joint_context.get_discrete_state(0).CopyToVector()
    joint_context.SetDiscreteState(0, state + kick * np.abs(v0) * np.array([1.0, -0.7, 0.4]))
    dv = []
    for i in range(late[1]):
        simulator.AdvanceTo((6 + i) * T)
        dv.append(joints.GetMyContextFromRoot(context).get_discrete_state(0).CopyToVector() - v0)
    envelope = np.max(np.abs(np.array(dv)), axis=1)
    ratio = envelope[slice(*late)].max() / envelope[slice(*early)].max()
    return ratio ** (1.0 / (late[0] - early[0])), float(envelope.max())


def speeds_for(mass_matrix, inertia, target_rho, direction=(1.0, 0.6, 0.8)):
    """Joint speeds along ``direction`` at which the loop gain is ``target_rho`` (rho is linear in |v| for mu = 2)."""
    k, mu = fp_gains()
    assert np.all(mu == 2.0)
    direction = -np.asarray(direction) * 0.05  # negative: the sign does not matter
    rho = feedthrough_loop_gain(mass_matrix, inertia, k, mu, direction, T)
    return direction * target_rho / rho


@pytest.mark.parametrize("target_rho", [0.6, 0.9, 1.15, 1.4])
def test_kick_grows_as_the_analysis_predicts(heavy_pose_a_mass_matrix, target_rho):
    """The real block, the arm's coupling, J = diag M: the growth per period is the predicted one (1 %)."""
    M = heavy_pose_a_mass_matrix
    k, mu = fp_gains()
    inertia = np.diag(M)[E]
    v0 = speeds_for(M, inertia, target_rho)
    growth, largest = perturbation_growth(M, inertia, v0)
    assert largest < 1e-3 * np.max(np.abs(v0))  # still a small perturbation: the linear analysis applies
    predicted = feedthrough_growth_per_period(M, inertia, k, mu, v0, T)
    np.testing.assert_allclose(growth, predicted, rtol=0.01)
    assert (growth > 1.0) == (target_rho > 1.0)
    if target_rho > 1.0:  # the ringing mode of the largest g leads: sqrt(rho)
        np.testing.assert_allclose(predicted, np.sqrt(target_rho), rtol=1e-12)


def test_apparent_inertia_keeps_the_loop_stable_where_diag_m_does_not(heavy_pose_a_mass_matrix):
    """At speeds where diag M's loop grows (rho 1.4), 1/diag(M^-1)'s decays, at its predicted rate."""
    M = heavy_pose_a_mass_matrix
    k, mu = fp_gains()
    diagonal = estimator_inertia("diagonal", M)[E]
    apparent = estimator_inertia("apparent", M)[E]
    v0 = speeds_for(M, diagonal, 1.4)
    assert feedthrough_loop_gain(M, apparent, k, mu, v0, T) < 0.5
    # Its leading modes are slow real roots close together: measured later, from a larger kick.
    growth, _ = perturbation_growth(M, apparent, v0, kick=1e-4, early=(150, 200), late=(350, 400))
    assert growth < 1.0
    np.testing.assert_allclose(growth, feedthrough_growth_per_period(M, apparent, k, mu, v0, T), rtol=0.01)


def test_loop_gain_matrix_and_ratios(heavy_pose_a_mass_matrix):
    """G's eigenvalues are real and >= 0, rho is the largest; r = J (M^-1)_jj; unit-gain speeds solve g_j = 1."""
    M = heavy_pose_a_mass_matrix
    k, mu = fp_gains()
    diagonal = np.diag(M)[E]
    v = np.array([-0.11, -0.045, 0.08])
    G = feedthrough_gain_matrix(M, diagonal, k, mu, v, T)
    eig = np.linalg.eigvals(G)
    assert np.max(np.abs(eig.imag)) < 1e-9 * np.max(np.abs(eig))
    assert np.min(eig.real) > -1e-12
    np.testing.assert_allclose(feedthrough_loop_gain(M, diagonal, k, mu, v, T), np.max(eig.real), rtol=1e-12)
    ratios = inertia_ratios(M, diagonal)
    np.testing.assert_allclose(ratios, np.diag(M)[E] * np.diag(np.linalg.inv(M))[E], rtol=1e-14)
    assert np.all(ratios >= 1.0)
    # joint 4 is the weak one at pose A: its torque, with joint 6 free, moves far less than diag M
    assert ratios[0] > 5.0
    np.testing.assert_allclose(inertia_ratios(M, estimator_inertia("apparent", M)[E]), 1.0, rtol=1e-12)
    speeds = unit_gain_speeds(M, diagonal, k, mu, T)
    for j in range(3):
        alone = np.zeros(3)
        alone[j] = speeds[j]
        np.testing.assert_allclose(np.diag(feedthrough_gain_matrix(M, diagonal, k, mu, alone, T))[j], 1.0,
                                   rtol=1e-12)
    assert np.all(unit_gain_speeds(M, diagonal, np.zeros(3), mu, T) == np.inf)
    with pytest.raises(ValueError, match="friedland_park_inertia"):
        estimator_inertia("lumped", M)


def test_estimator_loop_table(heavy_pose_a_mass_matrix):
    k, mu = fp_gains()
    loop = estimator_loop(heavy_pose_a_mass_matrix, k, mu, T, [0.064, 0.17, 0.0])
    assert loop.joints == (4, 5, 6)
    assert loop.loop_gains["apparent"] < loop.loop_gains["diagonal"]
    text = format_estimator_loop(loop, source="test")
    assert "rho at these speeds (test): diagonal" in text
    assert f"{loop.ratios['diagonal'][0]:.2f}" in text


def test_configuration_choice_is_checked_and_reaches_the_estimator(heavy_pose_a_mass_matrix):
    assert DiagramConfig().friedland_park_inertia == "diagonal"
    problems = DiagramConfig(friedland_park_inertia="lumped").problems()
    assert any(p.startswith("friedland_park_inertia: 'lumped' is not one of ['diagonal', 'apparent']")
               for p in problems)
    M = heavy_pose_a_mass_matrix
    for choice, expected in (("diagonal", np.diag(M)[E]), ("apparent", 1.0 / np.diag(np.linalg.inv(M))[E])):
        diagram, _ = build_diagram(DiagramConfig(friedland_park_inertia=choice), logging=False)
        np.testing.assert_allclose(diagram.GetSubsystemByName("FriedlandParkEstimator").inertia, expected,
                                   rtol=1e-12)


def test_the_estimator_inertia_sweep_draws_the_robustness_sweeps_errors():
    """estimator-inertia-robustness's sample k is model-based-robustness's sample k (its baseline rows)."""
    from shipcrane_drake.sweeps.plan import plan_sweep
    from shipcrane_drake.sweeps.spec import load_sweep_spec

    plans = {}
    for name in ("model-based-robustness", "estimator-inertia-robustness"):
        spec, path, data = load_sweep_spec(name)
        plans[name] = plan_sweep(spec, path.name, data, path.parent)
    base, apparent = plans["model-based-robustness"], plans["estimator-inertia-robustness"]
    assert [run.label for run in apparent.runs] == ["thesis-apparent", "model-based-apparent"]
    by_sample = {p["sample"]: p for p in base.points if p["run"] == "thesis"}
    assert len(apparent.points) == 400
    for point in apparent.points:
        twin = by_sample[point["sample"]]
        assert point["values"] == twin["values"]
        assert point["scenario_text"] == twin["scenario_text"]
        assert "diagram.friedland_park_inertia=apparent" in point["overrides"]
