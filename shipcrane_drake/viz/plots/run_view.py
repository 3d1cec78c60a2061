"""A run as the figures read it: from a StudyRun in memory or a run folder.

:class:`RunView` holds what the figures of :mod:`shipcrane_drake.viz.plots.run_figures`,
:mod:`~shipcrane_drake.viz.plots.study_figures` and
:mod:`~shipcrane_drake.viz.plots.comparison_figures` need of a run, whichever
way it was obtained (:func:`view_of_run`, :func:`view_of_record`), and the
quantities they draw: the commanded and actual end-effector paths, the
square-wave response along its axis (Fig. 4.9) and the position after each
repeatability move (Fig. 4.11, Table 4.5). The numbers a figure states are
the run's metrics, picked by the rules of :mod:`shipcrane_drake.studies.metrics`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import numpy as np

from shipcrane_drake.diagram.simulate import end_effector_poses
from shipcrane_drake.model.kinematics import DhKinematics
from shipcrane_drake.model.arm import arm_of_record
from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.studies.metrics import axis_track, settled_sample, step_response_fractions, unit


@dataclasses.dataclass
class RunView:
    """What the figures need of a run, whichever way it was obtained."""

    metrics: dict
    signals: dict  # name -> (t, values)
    errors: dict  # t, translational_m, orientation_deg, (axis_error_m)
    positions: Callable  # q (n, 6) -> end-effector positions (n, 3), base coordinates
    axis: Optional[np.ndarray] = None  # resolution axis (unit), if known
    run: object = None  # the StudyRun, if any

    @property
    def scenario(self) -> str:
        return self.metrics.get("scenario", "")

    @property
    def variant(self) -> str:
        return self.metrics.get("variant", "")

    @property
    def label(self) -> str:
        return f"{self.scenario} [{self.variant}]"

    def signal(self, name):
        return self.signals.get(name)

    def segments(self) -> list:
        return list(self.metrics.get("segments", []))

    def final_errors_m(self) -> np.ndarray:
        """Repeatability: the metrics' final error of each move (m)."""
        return np.asarray(self.metrics.get("final_errors_m", []), dtype=float)

    def repeatability_text(self) -> str:
        """'N moves, max X mm, mean Y mm': the metrics' numbers (Table 4.5)."""
        m = self.metrics
        return (f"{len(self.final_errors_m())} moves, max {1000 * m.get('max_final_error_m', np.nan):.2f} mm, "
                f"mean {1000 * m.get('mean_final_error_m', np.nan):.2f} mm")


def view_of_run(run) -> RunView:
    """A RunView of a :class:`~shipcrane_drake.studies.run.StudyRun`."""
    handles = run.result.handles

    def positions(q):
        return end_effector_poses(handles, np.asarray(q))[0]

    axis = None
    if getattr(run.scenario, "analysis", "") == "resolution":
        axis = unit(run.scenario.resolution_axis)
    return RunView(run.metrics, dict(run.result.signals), dict(run.errors), positions, axis, run)


def view_of_record(record, axis=None) -> RunView:
    """A RunView of a run folder read back with ``load_run``.

    The end-effector positions are recomputed from the logged joint positions
    with the DH kinematics of Table A.1 (the tool the payload mass picks), the
    geometry the controller model is built from.
    """
    series = record.series
    signals = {}
    for key in series:
        if key.endswith("__t") and not key.startswith("error__") and key[:-3] in series:
            signals[key[:-3]] = (series[key], series[key[:-3]])
    errors = {}
    if "error__t" in series:
        errors["t"] = series["error__t"]
        for key in ("translational_m", "orientation_deg", "axis_error_m"):
            if f"error__{key}" in series:
                errors[key] = series[f"error__{key}"]
    arm = arm_of_record(record.metrics)
    tool = arm.tool_for_mass(float(record.metrics.get("payload_kg", 0.0)))
    kinematics = DhKinematics(arm, tool.a6_m)

    def positions(q):
        q = np.asarray(q, dtype=float)
        return np.array([kinematics.end_effector_pose(row)[:3, 3] for row in q]).reshape(-1, 3)

    if axis is None and record.metrics.get("analysis") == "resolution":
        axis = _resolution_axis_of(record.metrics.get("scenario", ""))
    return RunView(record.metrics, signals, errors, positions, None if axis is None else unit(axis))


def _resolution_axis_of(scenario_name: str):
    try:
        return load_scenario(scenario_name).resolution_axis
    except Exception:  # a user's scenario that is no longer there: the thesis's Y axis
        return [0.0, 1.0, 0.0]


def commanded_and_actual(view: RunView):
    """(t, commanded positions (n, 3), actual positions (n, 3)) in base coordinates."""
    t, state = view.signal("joint_state")
    _, x_ref = view.signal("x_reference")
    n = min(len(t), len(x_ref))
    return t[:n], x_ref[:n, :3], view.positions(state[:n, :6])


def final_offsets(view: RunView) -> tuple[list[str], np.ndarray]:
    """Repeatability: end-effector position after each return and its settling,
    relative to the start point (m). The moves are those of the run's metrics
    (``final_errors_m``), each at the sample the metrics took
    (:func:`~shipcrane_drake.studies.metrics.settled_sample`)."""
    t, state = view.signal("joint_state")
    start = view.positions(state[:1, :6])[0]
    moves = [seg for seg in view.segments() if seg["name"].startswith("back-")][: len(view.final_errors_m())]
    names, rows = [], []
    for seg in moves:
        i = settled_sample(t, seg["end_s"])
        names.append(seg["name"][5:])
        rows.append(view.positions(state[i : i + 1, :6])[0] - start)
    return names, np.array(rows).reshape(-1, 3)


def axis_positions(view: RunView):
    """Resolution: (t, commanded, actual) positions along the axis, relative to the start (m)."""
    axis = view.axis if view.axis is not None else np.array([0.0, 1.0, 0.0])
    t_ref, x_ref = view.signal("x_reference")
    if "axis_error_m" in view.errors:
        commanded, actual = axis_track(x_ref, axis, view.errors["axis_error_m"])
        return t_ref[: len(commanded)], commanded, actual
    t, cmd3, act3 = commanded_and_actual(view)
    commanded, actual = cmd3 @ axis, act3 @ axis
    origin = commanded[0]
    return t, commanded - origin, actual - origin


def step_fractions(view: RunView) -> list[float]:
    """Resolution: the fraction of each commanded step travelled
    (:func:`~shipcrane_drake.studies.metrics.step_response_fractions`)."""
    t, commanded, actual = axis_positions(view)
    return [f for _, f in step_response_fractions(t, commanded, actual, view.segments())]
