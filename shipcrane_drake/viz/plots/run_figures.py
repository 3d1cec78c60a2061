"""Figures of one run, and of the variants of a study side by side (Chapter 4).

``save_run_figures(run, out_dir)`` writes the PNGs a reviewer of the thesis
looks for, for one :class:`~shipcrane_drake.studies.run.StudyRun`:

* ``path_3d.png``: the end-effector path in base coordinates, actual and
  commanded, the segment end points labelled (Figs. 4.2, 4.6, 4.10);
* ``translational_error.png``: the translational error against time, each
  segment's target as a step line, the segments shaded and named
  (Figs. 4.3, 4.7);
* ``orientation_error.png``: the same for the orientation error;
* ``joint_positions.png`` and ``joint_errors.png``: desired and actual joint
  positions, and their difference (Figs. 4.4, 4.8; degrees, metres and
  millimetres for the prismatic joint 3);
* ``ship_motion.png`` (runs on a moving deck): the base tilt and acceleration
  the sensors measured (Tables 4.6-4.7, Eqs. 4.1-4.2);
* resolution: ``square_wave.png``, commanded and actual position along the
  square wave's axis and the error along it (Fig. 4.9);
* repeatability: ``repeatability_scatter.png``, the end-effector positions
  after each return and its settling time relative to the start, XY and XZ,
  with the 3 mm circle (Fig. 4.11), and ``repeatability_final_errors.png``
  (Table 4.5);
* friction extraction: Figs. 4.14-4.18 from
  :mod:`shipcrane_drake.viz.plots.friction_extraction_plots`.

``save_record_figures(record, out_dir)`` makes the same figures (except the
friction extraction ones, which need the fit) from a run folder read back with
:func:`shipcrane_drake.report.run_files.load_run`, and
``save_comparison_figures(records, scenario, out_dir)`` the comparisons of a
study's variants: the translational error of all variants on one axis
(Figs. 4.5, 4.13), the square-wave response with and without friction
compensation (Fig. 4.9) and the repeatability scatter with and without it
(Fig. 4.11).

Figures are built on ``matplotlib.figure.Figure`` directly: no pyplot state,
nothing shown, nothing to close, safe in worker processes without a display.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import sys
from pathlib import Path
from typing import Callable, Optional

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

DPI = 110

# Which thesis figure each of our figures stands in for, per bundled scenario.
THESIS_FIGURES = {
    "heavy-payload": {
        "path": "Fig. 4.2",
        "translational_error": "Fig. 4.3",
        "joint_positions": "Fig. 4.4: joint 5",
        "comparison_translational_error": "Fig. 4.5",
    },
    "light-payload": {
        "path": "Fig. 4.6",
        "translational_error": "Fig. 4.7",
        "joint_positions": "Fig. 4.8: joints 1, 5, 6",
    },
    "resolution": {"square_wave": "Fig. 4.9", "comparison_square_wave": "Fig. 4.9"},
    "repeatability": {
        "path": "Fig. 4.10",
        "repeatability_scatter": "Fig. 4.11",
        "repeatability_final_errors": "Table 4.5",
        "comparison_repeatability_scatter": "Fig. 4.11",
        "comparison_repeatability_final_errors": "Table 4.5",
    },
    "ship-motion": {
        "comparison_translational_error": "Fig. 4.13",
        "ship_motion": "Tables 4.6-4.7",
    },
}
# The analogous thesis figures of each kind (for scenarios without their own).
ANALOGOUS_FIGURES = {
    "path": "Figs. 4.2, 4.6, 4.10",
    "translational_error": "Figs. 4.3, 4.7",
    "orientation_error": "Sec. 4.3.1-4.3.2",
    "joint_positions": "Figs. 4.4, 4.8",
    "joint_errors": "Sec. 4.3.2: peak joint error 1.04 deg",
    "square_wave": "Fig. 4.9",
    "repeatability_scatter": "Fig. 4.11",
    "repeatability_final_errors": "Table 4.5",
    "ship_motion": "Tables 4.6-4.7",
    "comparison_translational_error": "Figs. 4.5, 4.13",
    "comparison_orientation_error": "Sec. 4.3",
    "comparison_square_wave": "Fig. 4.9",
    "comparison_repeatability_scatter": "Fig. 4.11",
    "comparison_repeatability_final_errors": "Table 4.5",
}
REPEATABILITY_CIRCLE_M = 0.003  # Sec. 4.3.4: "the mean position error is less than 3 mm"
MAX_SEGMENT_LABELS = 14
VARIANT_STYLES = ("-", "--", "-.", ":")
VARIANT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:cyan")  # crimson: targets


def thesis_figure(scenario: str, kind: str) -> str:
    """'(thesis Fig. 4.3)' or '(cf. thesis Figs. 4.3, 4.7)' for a figure's title."""
    exact = THESIS_FIGURES.get(scenario, {}).get(kind)
    if exact:
        return f"(thesis {exact})"
    analogous = ANALOGOUS_FIGURES.get(kind)
    return f"(cf. thesis {analogous})" if analogous else ""


# --------------------------------------------------------------------------
# A run, from a StudyRun or a RunRecord
# --------------------------------------------------------------------------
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


def view_of_run(run) -> RunView:
    """A RunView of a :class:`~shipcrane_drake.studies.run.StudyRun`."""
    from shipcrane_drake.diagram.simulate import end_effector_poses

    handles = run.result.handles

    def positions(q):
        return end_effector_poses(handles, np.asarray(q))[0]

    axis = None
    if getattr(run.scenario, "analysis", "") == "resolution":
        axis = _unit(run.scenario.resolution_axis)
    return RunView(run.metrics, dict(run.result.signals), dict(run.errors), positions, axis, run)


def view_of_record(record, axis=None) -> RunView:
    """A RunView of a run folder read back with ``load_run``.

    The end-effector positions are recomputed from the logged joint positions
    with the DH kinematics of Table A.1 (the tool the payload mass picks), the
    geometry the controller model is built from.
    """
    from shipcrane_drake.model.kinematics import DhKinematics
    from shipcrane_drake.model.parameters import manipulator_parameters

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
    tool = manipulator_parameters().tool_for_mass(float(record.metrics.get("payload_kg", 0.0)))
    kinematics = DhKinematics(tool.a6_m)

    def positions(q):
        q = np.asarray(q, dtype=float)
        return np.array([kinematics.end_effector_pose(row)[:3, 3] for row in q]).reshape(-1, 3)

    if axis is None and record.metrics.get("analysis") == "resolution":
        axis = _resolution_axis_of(record.metrics.get("scenario", ""))
    return RunView(record.metrics, signals, errors, positions, None if axis is None else _unit(axis))


def _resolution_axis_of(scenario_name: str):
    try:
        from shipcrane_drake.scenarios.scenario import load_scenario

        return load_scenario(scenario_name).resolution_axis
    except Exception:  # a user's scenario that is no longer there: the thesis's Y axis
        return [0.0, 1.0, 0.0]


def _unit(axis) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    return axis / np.linalg.norm(axis)


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------
_SEGMENT_NAME = re.compile(r"^([A-Z])\s*-\s*([A-Z])(.*)$")


def _end_label(name: str, index: int, count: int) -> Optional[str]:
    """Label of the point a segment ends at: 'B' for 'A-B', the move number for 'out-3'."""
    match = _SEGMENT_NAME.match(name)
    if match:
        return match.group(2) if not match.group(3).strip() else None
    if name.startswith("out-"):
        return name[4:]
    if count <= MAX_SEGMENT_LABELS:
        return name
    return None


def _start_label(segments) -> str:
    if segments:
        match = _SEGMENT_NAME.match(segments[0]["name"])
        if match:
            return match.group(1)
    return "start"


def _shade_segments(axes, segments, t_max, label_top=True):
    """Alternate grey bands for the segments, their names on top."""
    many = len(segments) > MAX_SEGMENT_LABELS
    for i, seg in enumerate(segments):
        start, end = seg["start_s"], min(seg["end_s"], t_max)
        if start >= t_max:
            break
        if (i % 2 == 0) if not many else (i % 4 in (0, 1)):
            axes.axvspan(start, end, color="0.9", zorder=0, lw=0)
        axes.axvline(start, color="0.75", lw=0.6, zorder=0)
        if label_top and (not many or _every_fifth_move(seg["name"])):
            text = seg["name"] if not many else seg["name"].replace("out-", "move ")
            axes.text(
                0.5 * (start + end), 1.0, text, transform=axes.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=7, rotation=0 if len(segments) <= 8 else 60,
            )


def _every_fifth_move(name: str) -> bool:
    """'out-1', 'out-5', 'out-10', ...: the moves named on a crowded time axis."""
    if not name.startswith("out-") or not name[4:].isdigit():
        return False
    k = int(name[4:])
    return k == 1 or k % 5 == 0


def _target_steps(axes, segments, key, scale, t_max, label):
    """The per-segment targets as a step line (segments without one: gap)."""
    drawn = False
    for seg in segments:
        value = seg.get(key)
        if value is None or seg["start_s"] >= t_max:
            continue
        end = min(seg["end_s"], t_max)
        axes.plot([seg["start_s"], end], [scale * value, scale * value], color="crimson", ls="--", lw=1.2,
                  label=label if not drawn else None)
        drawn = True
    return drawn


def _new_figure(width=9.0, height=4.8) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def _save(fig: Figure, out_dir: Path, name: str) -> Path:
    path = Path(out_dir) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def _prismatic() -> np.ndarray:
    from shipcrane_drake.model.parameters import manipulator_parameters

    return manipulator_parameters().is_prismatic()


def _joint_units(values: np.ndarray, prismatic: np.ndarray, metres_scale=1.0):
    """Joint values in degrees (revolute) or metres x ``metres_scale`` (prismatic)."""
    out = np.array(values, dtype=float, copy=True)
    for j, p in enumerate(prismatic):
        out[:, j] = out[:, j] * metres_scale if p else np.rad2deg(out[:, j])
    return out


def _commanded_and_actual(view: RunView):
    """(t, commanded positions (n, 3), actual positions (n, 3)) in base coordinates."""
    t, state = view.signal("joint_state")
    _, x_ref = view.signal("x_reference")
    n = min(len(t), len(x_ref))
    return t[:n], x_ref[:n, :3], view.positions(state[:n, :6])


def _index_at(t, time_s) -> int:
    return int(min(np.searchsorted(t, time_s - 1e-9), len(t) - 1))


def final_offsets(view: RunView) -> tuple[list[str], np.ndarray]:
    """Repeatability: end-effector position after each return and its settling,
    relative to the start point (m), as in ``studies._repeatability_metrics``."""
    t, state = view.signal("joint_state")
    start = view.positions(state[:1, :6])[0]
    names, rows = [], []
    for seg in view.segments():
        if not seg["name"].startswith("back-"):
            continue
        i = _index_at(t, seg["end_s"])
        if t[i] + 1e-6 < seg["end_s"] - 1e-3 and i == len(t) - 1:
            break  # the run stopped before this move settled
        names.append(seg["name"][5:])
        rows.append(view.positions(state[i : i + 1, :6])[0] - start)
    return names, np.array(rows).reshape(-1, 3)


def axis_positions(view: RunView):
    """Resolution: (t, commanded, actual) positions along the axis, relative to the start (m)."""
    axis = view.axis if view.axis is not None else np.array([0.0, 1.0, 0.0])
    t_ref, x_ref = view.signal("x_reference")
    commanded = x_ref[:, :3] @ axis
    if "axis_error_m" in view.errors:
        error = view.errors["axis_error_m"]
        n = min(len(commanded), len(error))
        t, commanded, actual = t_ref[:n], commanded[:n], commanded[:n] + error[:n]
    else:
        t, cmd3, act3 = _commanded_and_actual(view)
        commanded, actual = cmd3 @ axis, act3 @ axis
    origin = commanded[0]
    return t, commanded - origin, actual - origin


def step_response_fractions(view: RunView) -> list[tuple[str, float]]:
    """Resolution: per square-wave edge, the fraction of the commanded step the
    end-effector travelled along the axis by the end of the edge's window
    (motion and settling): 1 = the full step, 0 = did not move."""
    t, commanded, actual = axis_positions(view)
    out = []
    for seg in view.segments():
        if not seg["name"].startswith("edge-") or seg["end_s"] > t[-1] + 1e-6:
            continue
        i0, i1 = _index_at(t, seg["start_s"]), _index_at(t, seg["end_s"])
        step = commanded[i1] - commanded[i0]
        if abs(step) > 1e-9:
            out.append((seg["name"], float((actual[i1] - actual[i0]) / step)))
    return out


# --------------------------------------------------------------------------
# Figures of one run
# --------------------------------------------------------------------------
def _set_equal_3d(axes, points):
    low, high = points.min(axis=0), points.max(axis=0)
    center, half = 0.5 * (low + high), 0.5 * max(float((high - low).max()), 1e-3) * 1.08
    axes.set_xlim(center[0] - half, center[0] + half)
    axes.set_ylim(center[1] - half, center[1] + half)
    axes.set_zlim(center[2] - half, center[2] + half)
    axes.set_box_aspect((1, 1, 1))


def figure_path_3d(view: RunView) -> Figure:
    t, commanded, actual = _commanded_and_actual(view)
    fig = _new_figure(7.5, 6.5)
    axes = fig.add_subplot(projection="3d")
    axes.plot(*commanded.T, color="0.3", ls="--", lw=1.2, label="commanded")
    axes.plot(*actual.T, color="tab:blue", lw=1.0, label="actual")
    segments = view.segments()
    axes.scatter(*commanded[0], color="k", s=25)
    axes.text(*commanded[0], f" {_start_label(segments)}", fontsize=9, weight="bold")
    extent = max(float(np.ptp(commanded, axis=0).max()), 1e-6)
    points = []  # [point, [labels], small]: end points that coincide share one label
    for i, seg in enumerate(segments):
        label = _end_label(seg["name"], i, len(segments))
        if label is None or seg["end_s"] > t[-1] + 1e-6:
            continue
        p = commanded[_index_at(t, seg["end_s"])]
        small = seg["name"].startswith("out-") or len(segments) > MAX_SEGMENT_LABELS
        for entry in points:
            if np.linalg.norm(entry[0] - p) < 0.02 * extent:
                entry[1].append(label)
                break
        else:
            points.append([p, [label], small])
    for p, labels, small in points:
        axes.scatter(*p, color="k", s=8 if small else 20)
        axes.text(*p, " " + ", ".join(labels), fontsize=6 if small else 9, weight="normal" if small else "bold")
    _set_equal_3d(axes, np.vstack([commanded, actual]))
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    axes.legend(loc="upper left", fontsize=8)
    axes.set_title(
        f"End-effector path in base coordinates: {view.label}\n{thesis_figure(view.scenario, 'path')}",
        fontsize=10,
    )
    return fig


def figure_translational_error(view: RunView) -> Figure:
    t, error = view.errors["t"], view.errors["translational_m"]
    fig = _new_figure()
    axes = fig.add_subplot()
    segments = view.segments()
    _shade_segments(axes, segments, t[-1])
    axes.plot(t, 100 * error, color="tab:blue", lw=1.0, label="translational error")
    _target_steps(axes, segments, "target_translational_m", 100, t[-1], "target (per segment)")
    axes.set_xlim(t[0], t[-1])
    axes.set_ylim(bottom=0)
    axes.set_xlabel("time (s)")
    axes.set_ylabel("translational error (cm)")
    axes.legend(loc="upper right", fontsize=8)
    peak = 100 * float(error.max())
    fig.suptitle(
        f"Translational end-effector tracking error: {view.label}, peak {peak:.2f} cm, "
        f"mean {100 * float(error.mean()):.2f} cm {thesis_figure(view.scenario, 'translational_error')}",
        fontsize=10,
    )
    return fig


def figure_orientation_error(view: RunView) -> Figure:
    t, error = view.errors["t"], view.errors["orientation_deg"]
    fig = _new_figure()
    axes = fig.add_subplot()
    segments = view.segments()
    _shade_segments(axes, segments, t[-1])
    axes.plot(t, error, color="tab:purple", lw=1.0, label="orientation error (angle of R_ref^T R)")
    if max(error.max(), 1e-9) > 0.2 * min(
        [s["target_orientation_deg"] for s in segments if s.get("target_orientation_deg")] or [np.inf]
    ):
        _target_steps(axes, segments, "target_orientation_deg", 1.0, t[-1], "target (per segment)")
    else:  # the targets (1-5 deg) would squash the curve: say them instead
        targets = sorted({s["target_orientation_deg"] for s in segments if s.get("target_orientation_deg")})
        if targets:
            axes.text(0.01, 0.97, "targets: " + ", ".join(f"{v:g} deg" for v in targets) + " (off scale)",
                      transform=axes.transAxes, va="top", fontsize=8, color="crimson")
    axes.set_xlim(t[0], t[-1])
    axes.set_ylim(bottom=0)
    axes.set_xlabel("time (s)")
    axes.set_ylabel("orientation error (deg)")
    axes.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        f"End-effector orientation error: {view.label}, peak {float(error.max()):.2f} deg "
        f"{thesis_figure(view.scenario, 'orientation_error')}",
        fontsize=10,
    )
    return fig


def figure_joint_positions(view: RunView) -> Figure:
    t, state = view.signal("joint_state")
    t_d, q_desired = view.signal("q_desired")
    n = min(len(t), len(t_d))
    prismatic = _prismatic()
    actual = _joint_units(state[:n, :6], prismatic)
    desired = _joint_units(q_desired[:n], prismatic)
    fig = _new_figure(11, 7.5)
    grid = fig.subplots(3, 2, sharex=True)
    for j, axes in enumerate(grid.flat):
        _shade_segments(axes, view.segments(), t[n - 1], label_top=j < 2)
        axes.plot(t[:n], desired[:, j], color="0.3", ls="--", lw=1.2, label="desired")
        axes.plot(t[:n], actual[:, j], color="tab:blue", lw=1.0, label="actual")
        unit = "m" if prismatic[j] else "deg"
        axes.set_ylabel(f"q{j + 1} ({unit})")
        axes.set_xlim(t[0], t[n - 1])
        span = np.ptp(desired[:, j])
        if span < (1e-3 if prismatic[j] else 0.05):  # a still joint: show a readable band
            middle = float(np.mean(desired[:, j]))
            pad = max(np.abs(actual[:, j] - middle).max(), 1e-3 if prismatic[j] else 0.05) * 1.5
            axes.set_ylim(middle - pad, middle + pad)
        if j == 0:
            axes.legend(loc="best", fontsize=8)
    for axes in grid[-1]:
        axes.set_xlabel("time (s)")
    fig.suptitle(
        f"Joint positions, desired vs actual: {view.label} {thesis_figure(view.scenario, 'joint_positions')}",
        fontsize=10,
    )
    return fig


def figure_joint_errors(view: RunView) -> Figure:
    t, state = view.signal("joint_state")
    t_d, q_desired = view.signal("q_desired")
    n = min(len(t), len(t_d))
    prismatic = _prismatic()
    error = _joint_units(q_desired[:n] - state[:n, :6], prismatic, metres_scale=1000.0)
    fig = _new_figure(11, 6.5)
    grid = fig.subplots(3, 2, sharex=True)
    for j, axes in enumerate(grid.flat):
        _shade_segments(axes, view.segments(), t[n - 1], label_top=j < 2)
        axes.plot(t[:n], error[:, j], color="tab:red", lw=0.9)
        unit = "mm" if prismatic[j] else "deg"
        k = int(np.argmax(np.abs(error[:, j])))
        axes.set_ylabel(f"q{j + 1} error ({unit})")
        axes.set_title(f"joint {j + 1}: peak |error| {abs(error[k, j]):.3g} {unit} at {t[k]:.1f} s", fontsize=8)
        axes.set_xlim(t[0], t[n - 1])
    for axes in grid[-1]:
        axes.set_xlabel("time (s)")
    fig.suptitle(
        f"Joint tracking error (desired - actual): {view.label} {thesis_figure(view.scenario, 'joint_errors')}",
        fontsize=10,
    )
    return fig


def figure_ship_motion(view: RunView) -> Figure:
    fig = _new_figure(9, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    t, tilt = view.signal("base_tilt")
    for k, name in enumerate(("pitch", "roll")):
        top.plot(t, np.rad2deg(tilt[:, k]), label=name)
    top.set_ylabel("base tilt (deg)")
    top.legend(loc="upper right", fontsize=8)
    t, acceleration = view.signal("base_acceleration")
    from shipcrane_drake.model.parameters import manipulator_parameters

    g = manipulator_parameters().gravity_m_s2
    for k, name in enumerate(("x (longitudinal)", "y (transverse)", "z (vertical)")):
        bottom.plot(t, acceleration[:, k] / g, label=name)
    bottom.set_ylabel("base acceleration (g)")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        f"Ship motion measured by the base sensors: {view.label} {thesis_figure(view.scenario, 'ship_motion')}",
        fontsize=10,
    )
    return fig


def figure_square_wave(view: RunView) -> Figure:
    t, commanded, actual = axis_positions(view)
    fig = _new_figure(9, 6)
    top, bottom = fig.subplots(2, 1, sharex=True)
    _shade_segments(top, view.segments(), t[-1])
    top.plot(t, 1000 * commanded, color="0.3", ls="--", lw=1.2, label="commanded")
    top.plot(t, 1000 * actual, color="tab:blue", lw=1.0, label="actual")
    top.set_ylabel("position along the axis (mm)")
    top.legend(loc="upper right", fontsize=8)
    _shade_segments(bottom, view.segments(), t[-1], label_top=False)
    bottom.plot(t, 1000 * (actual - commanded), color="tab:red", lw=1.0, label="error along the axis")
    target = _resolution_target(view.segments())
    if target:
        for sign in (1, -1):
            bottom.axhline(sign * 1000 * target, color="crimson", ls="--", lw=1.0,
                           label=f"target +/-{1000 * target:g} mm" if sign > 0 else None)
    bottom.set_ylabel("error along the axis (mm)")
    bottom.set_xlabel("time (s)")
    bottom.set_xlim(t[0], t[-1])
    bottom.legend(loc="upper right", fontsize=8)
    axis = view.axis if view.axis is not None else np.array([0.0, 1.0, 0.0])
    fig.suptitle(
        f"End-effector tracking a square wave along {np.round(axis, 3).tolist()}: {view.label}, "
        f"peak axis error {1000 * np.abs(actual - commanded).max():.2f} mm {thesis_figure(view.scenario, 'square_wave')}",
        fontsize=10,
    )
    return fig


def _resolution_target(segments):
    values = [s["target_translational_m"] for s in segments if s.get("target_translational_m")]
    return min(values) if values else None


def _scatter_panels(fig, sets, title):
    """XY and XZ scatter (mm) of final offsets; ``sets`` = [(label, names, offsets, color, marker)]."""
    left, right = fig.subplots(1, 2)
    extent = 1000 * REPEATABILITY_CIRCLE_M * 1.3  # the same scale in both panels
    for _, _, offsets, _, _ in sets:
        if len(offsets):
            extent = max(extent, 1000 * float(np.abs(offsets).max()) * 1.15)
    for axes, (i, j), names in ((left, (0, 1), ("x", "y")), (right, (0, 2), ("x", "z"))):
        axes.add_patch(Circle((0, 0), 1000 * REPEATABILITY_CIRCLE_M, fill=False, color="crimson", ls="--",
                              label=f"{1000 * REPEATABILITY_CIRCLE_M:g} mm"))
        axes.plot([0], [0], "k+", ms=10, label="start point")
        for label, move_names, offsets, color, marker in sets:
            if len(offsets) == 0:
                continue
            axes.scatter(1000 * offsets[:, i], 1000 * offsets[:, j], color=color, marker=marker, s=22, label=label)
            if len(sets) == 1:  # numbers only where they stay readable
                for name, p in zip(move_names, offsets):
                    axes.annotate(name, (1000 * p[i], 1000 * p[j]), fontsize=6, xytext=(2, 2),
                                  textcoords="offset points", color=color)
        axes.set_xlim(-extent, extent)
        axes.set_ylim(-extent, extent)
        axes.set_aspect("equal")
        axes.set_xlabel(f"{names[0]} - {names[0]}_start (mm)")
        axes.set_ylabel(f"{names[1]} - {names[1]}_start (mm)")
        axes.grid(True, lw=0.4, alpha=0.5)
    left.legend(loc="upper left", fontsize=7)
    fig.suptitle(title, fontsize=10)


def figure_repeatability_scatter(view: RunView) -> Figure:
    names, offsets = final_offsets(view)
    norms = np.linalg.norm(offsets, axis=1) if len(offsets) else np.array([np.nan])
    fig = _new_figure(11, 5.2)
    _scatter_panels(
        fig, [(view.variant, names, offsets, "tab:blue", "o")],
        f"End-effector position after each return and settling, relative to the start: {view.label}\n"
        f"{len(offsets)} moves, max {1000 * np.nanmax(norms):.2f} mm, mean {1000 * np.nanmean(norms):.2f} mm "
        f"{thesis_figure(view.scenario, 'repeatability_scatter')}",
    )
    return fig


def _final_error_bars(axes, sets):
    width = 0.8 / max(len(sets), 1)
    for k, (label, names, offsets, color) in enumerate(sets):
        norms = 1000 * np.linalg.norm(offsets, axis=1)
        x = np.arange(1, len(norms) + 1) + (k - 0.5 * (len(sets) - 1)) * width
        axes.bar(x, norms, width=width, color=color, label=f"{label} (mean {np.mean(norms):.2f} mm)" if len(norms) else label)
    axes.axhline(1000 * REPEATABILITY_CIRCLE_M, color="crimson", ls="--", lw=1.0, label="3 mm (target for the mean)")
    axes.set_xlabel("move")
    axes.set_ylabel("final error |p - p_start| (mm)")
    axes.legend(loc="upper right", fontsize=8)


def figure_repeatability_final_errors(view: RunView) -> Figure:
    names, offsets = final_offsets(view)
    fig = _new_figure(9, 4.5)
    axes = fig.add_subplot()
    _final_error_bars(axes, [(view.variant, names, offsets, "tab:blue")])
    fig.suptitle(
        f"Final error after each out-and-back move and settling: {view.label} "
        f"{thesis_figure(view.scenario, 'repeatability_final_errors')}",
        fontsize=10,
    )
    return fig


def _has(view: RunView, *names) -> bool:
    return all(view.signal(name) is not None for name in names)


def _view_figures(view: RunView, out_dir: Path) -> list[Path]:
    """The figures of one run that need only the logged signals."""
    out_dir = Path(out_dir)
    written = []
    makers = []
    if _has(view, "joint_state", "x_reference"):
        makers.append(("path_3d.png", figure_path_3d))
    if "translational_m" in view.errors:
        makers.append(("translational_error.png", figure_translational_error))
    if "orientation_deg" in view.errors:
        makers.append(("orientation_error.png", figure_orientation_error))
    if _has(view, "joint_state", "q_desired"):
        makers += [("joint_positions.png", figure_joint_positions), ("joint_errors.png", figure_joint_errors)]
    if view.metrics.get("ship_motion") and _has(view, "base_tilt", "base_acceleration"):
        makers.append(("ship_motion.png", figure_ship_motion))
    analysis = view.metrics.get("analysis")
    if analysis == "resolution" and _has(view, "x_reference"):
        makers.append(("square_wave.png", figure_square_wave))
    if analysis == "repeatability" and _has(view, "joint_state"):
        makers += [
            ("repeatability_scatter.png", figure_repeatability_scatter),
            ("repeatability_final_errors.png", figure_repeatability_final_errors),
        ]
    for name, make in makers:
        written.append(_save(make(view), out_dir, name))
    return written


def save_friction_extraction_figures_of(run, out_dir: Path) -> list[Path]:
    """Figs. 4.14-4.18 of a friction-extraction StudyRun, via
    :mod:`shipcrane_drake.viz.plots.friction_extraction_plots` (skipped, with a
    message on stderr, if that module or the fit is missing)."""
    if getattr(run, "extraction", None) is None:
        print(f"{run.metrics.get('scenario')}: no friction extraction result; Figs. 4.14-4.18 skipped", file=sys.stderr)
        return []
    try:
        from shipcrane_drake.viz.plots.friction_extraction_plots import save_friction_extraction_figures
    except ImportError as error:
        print(
            f"Figs. 4.14-4.18 skipped: shipcrane_drake.viz.plots.friction_extraction_plots is not available ({error})",
            file=sys.stderr,
        )
        return []
    from shipcrane_drake.studies.run import extraction_arrays

    arrays = extraction_arrays(run.scenario, run.result)
    available = dict(arrays, result=run.extraction, extraction=run.extraction, run=run, out_dir=Path(out_dir))
    parameters = inspect.signature(save_friction_extraction_figures).parameters
    kwargs, missing = {}, []
    for name, parameter in parameters.items():
        if name in available:
            kwargs[name] = available[name]
        elif parameter.default is inspect.Parameter.empty and parameter.kind not in (
            inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD
        ):
            missing.append(name)
    if missing:
        print(f"Figs. 4.14-4.18 skipped: save_friction_extraction_figures needs {missing}, unknown here", file=sys.stderr)
        return []
    written = save_friction_extraction_figures(**kwargs)
    return [Path(p) for p in (written or [])]


def save_run_figures(run, out_dir: Path) -> list[Path]:
    """Writes the PNG figures of one StudyRun into ``out_dir``; returns their paths."""
    view = view_of_run(run)
    written = _view_figures(view, out_dir)
    if view.metrics.get("analysis") == "friction_extraction":
        written += save_friction_extraction_figures_of(run, out_dir)
    return written


def save_record_figures(record, out_dir: Optional[Path] = None) -> list[Path]:
    """The figures of ``save_run_figures`` from a run folder (``load_run``),
    except Figs. 4.14-4.18 (they need the fit); default into the run's folder."""
    return _view_figures(view_of_record(record), Path(out_dir) if out_dir else record.directory)


# --------------------------------------------------------------------------
# Comparisons of variants
# --------------------------------------------------------------------------
def _styles(k):
    return VARIANT_COLORS[k % len(VARIANT_COLORS)], VARIANT_STYLES[k % len(VARIANT_STYLES)]


def _ordered(records: dict, scenario) -> list:
    """(name, record) in the scenario's variant order, then any others."""
    order = [v.name for v in getattr(scenario, "variants", [])]
    names = [n for n in order if n in records] + [n for n in records if n not in order]
    return [(n, records[n]) for n in names]


def _scenario_name(scenario, views) -> str:
    name = getattr(scenario, "name", None) or (scenario if isinstance(scenario, str) else "")
    return name or (views[0][1].scenario if views else "")


def figure_comparison_error(views, scenario_name, key="translational_m") -> Figure:
    fig = _new_figure(10, 5)
    axes = fig.add_subplot()
    scale, unit, target_key = (100, "cm", "target_translational_m") if key == "translational_m" else (
        1.0, "deg", "target_orientation_deg")
    t_max = max(float(v.errors["t"][-1]) for _, v in views)
    _shade_segments(axes, views[0][1].segments(), t_max)
    for k, (name, view) in enumerate(views):
        color, style = _styles(k)
        values = view.errors[key]
        axes.plot(view.errors["t"], scale * values, color=color, ls=style, lw=1.1,
                  label=f"{name}: peak {scale * values.max():.2f} {unit}, mean {scale * values.mean():.2f} {unit}")
    if key == "translational_m":
        _target_steps(axes, views[0][1].segments(), target_key, scale, t_max, "target (per segment)")
    axes.set_xlim(0, t_max)
    axes.set_ylim(bottom=0)
    axes.set_xlabel("time (s)")
    what = "Translational" if key == "translational_m" else "Orientation"
    axes.set_ylabel(f"{what.lower()} error ({unit})")
    axes.legend(loc="upper right", fontsize=8)
    kind = "comparison_translational_error" if key == "translational_m" else "comparison_orientation_error"
    fig.suptitle(f"{what} tracking error of the variants: {scenario_name} {thesis_figure(scenario_name, kind)}",
                 fontsize=10)
    return fig


def figure_comparison_square_wave(views, scenario_name) -> Figure:
    fig = _new_figure(10, 6.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    t_max = max(float(v.signal("x_reference")[0][-1]) for _, v in views)
    _shade_segments(top, views[0][1].segments(), t_max)
    _shade_segments(bottom, views[0][1].segments(), t_max, label_top=False)
    drawn_command = False
    for k, (name, view) in enumerate(views):
        color, style = _styles(k)
        t, commanded, actual = axis_positions(view)
        if not drawn_command:
            top.plot(t, 1000 * commanded, color="0.3", ls="--", lw=1.3, label="commanded")
            drawn_command = True
        fractions = [f for _, f in step_response_fractions(view)]
        mean_fraction = f", {100 * np.mean(fractions):.0f}% of each step" if fractions else ""
        top.plot(t, 1000 * actual, color=color, ls=style, lw=1.1, label=f"{name}{mean_fraction}")
        error = actual - commanded
        bottom.plot(t, 1000 * error, color=color, ls=style, lw=1.1,
                    label=f"{name}: peak {1000 * np.abs(error).max():.2f} mm")
    target = _resolution_target(views[0][1].segments())
    if target:
        for sign in (1, -1):
            bottom.axhline(sign * 1000 * target, color="crimson", ls="--", lw=1.0,
                           label=f"target +/-{1000 * target:g} mm" if sign > 0 else None)
    top.set_ylabel("position along the axis (mm)")
    top.legend(loc="upper right", fontsize=8)
    bottom.set_ylabel("error along the axis (mm)")
    bottom.set_xlabel("time (s)")
    bottom.set_xlim(0, t_max)
    bottom.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        f"End-effector tracking a square wave with and without friction compensation: {scenario_name} "
        f"{thesis_figure(scenario_name, 'comparison_square_wave')}",
        fontsize=10,
    )
    return fig


def figure_comparison_repeatability(views, scenario_name) -> Figure:
    fig = _new_figure(11, 5.4)
    sets, stats = [], []
    markers = ("o", "s", "^", "D")
    for k, (name, view) in enumerate(views):
        names, offsets = final_offsets(view)
        color, _ = _styles(k)
        sets.append((name, names, offsets, color, markers[k % len(markers)]))
        if len(offsets):
            norms = 1000 * np.linalg.norm(offsets, axis=1)
            stats.append(f"{name}: {len(norms)} moves, max {norms.max():.2f} mm, mean {norms.mean():.2f} mm")
    _scatter_panels(
        fig, sets,
        "End-effector positions after each random motion and settling, with and without friction compensation: "
        f"{scenario_name} {thesis_figure(scenario_name, 'comparison_repeatability_scatter')}\n" + "; ".join(stats),
    )
    return fig


def figure_comparison_final_errors(views, scenario_name) -> Figure:
    fig = _new_figure(10, 4.8)
    axes = fig.add_subplot()
    sets = []
    for k, (name, view) in enumerate(views):
        names, offsets = final_offsets(view)
        sets.append((name, names, offsets, _styles(k)[0]))
    _final_error_bars(axes, sets)
    axes.set_yscale("log")
    fig.suptitle(
        f"Final error after each move and settling, per variant: {scenario_name} "
        f"{thesis_figure(scenario_name, 'comparison_repeatability_final_errors')}",
        fontsize=10,
    )
    return fig


def save_comparison_figures(records: dict, scenario, out_dir: Path) -> list[Path]:
    """Comparison figures of a study's variants.

    Args:
        records: variant name -> RunRecord (``load_run`` of its folder).
        scenario: the Scenario (or its name): variant order, resolution axis.
        out_dir: folder for ``comparison_*.png``.
    Returns the paths written (none with fewer than two variants).
    """
    axis = getattr(scenario, "resolution_axis", None)
    views = [(name, view_of_record(record, axis=axis)) for name, record in _ordered(records, scenario)]
    if len(views) < 2:
        return []
    name = _scenario_name(scenario, views)
    analysis = views[0][1].metrics.get("analysis")
    written = []
    if all("translational_m" in v.errors for _, v in views):
        written.append(_save(figure_comparison_error(views, name), out_dir, "comparison_translational_error.png"))
    if all("orientation_deg" in v.errors for _, v in views):
        written.append(_save(figure_comparison_error(views, name, key="orientation_deg"), out_dir,
                             "comparison_orientation_error.png"))
    if analysis == "resolution":
        written.append(_save(figure_comparison_square_wave(views, name), out_dir, "comparison_square_wave.png"))
    if analysis == "repeatability":
        written.append(_save(figure_comparison_repeatability(views, name), out_dir,
                             "comparison_repeatability_scatter.png"))
        written.append(_save(figure_comparison_final_errors(views, name), out_dir,
                             "comparison_repeatability_final_errors.png"))
    return written
