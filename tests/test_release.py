"""A finished simulation frees its diagram (DiagramHandles.release, drake#23930)."""

import gc
import weakref

from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.simulate import simulate


def _alive_after(monkeypatch, keep: bool):
    """Runs simulate() and says whether its diagram and plant are still alive."""
    import shipcrane_drake.diagram.simulate as simulation

    captured = {}

    def spy(config, **kwargs):
        diagram, handles = build_diagram(config, **kwargs)
        captured["diagram"] = weakref.ref(diagram)
        captured["plant"] = weakref.ref(handles.plant)
        return diagram, handles

    monkeypatch.setattr(simulation, "build_diagram", spy)
    result = simulate(DiagramConfig(payload="light"), 0.05, release_diagram=not keep)
    gc.collect()
    return result, captured["diagram"]() is not None, captured["plant"]() is not None


def test_simulate_frees_the_diagram_and_keeps_what_the_results_need(monkeypatch):
    result, diagram_alive, plant_alive = _alive_after(monkeypatch, keep=False)
    assert not diagram_alive and not plant_alive
    assert result.handles.plant is None and result.handles.systems == {}
    # What the metrics and figures use after the run is still there.
    q = result.signals["joint_state"][1][-1, :6]
    assert result.handles.controller_model.end_effector_pose(q).translation().shape == (3,)
    assert result.handles.discrete_solver


def test_without_release_the_diagram_leaks_which_is_why_release_exists(monkeypatch):
    # If pydrake fixes drake#23930 this fails: then release() can go.
    result, diagram_alive, _ = _alive_after(monkeypatch, keep=True)
    assert diagram_alive
    result.handles.release()


def test_release_of_a_built_diagram_lets_it_go():
    diagram, handles = build_diagram(DiagramConfig(payload="none"))
    ref = weakref.ref(diagram)
    handles.release()
    del diagram
    gc.collect()
    assert ref() is None
