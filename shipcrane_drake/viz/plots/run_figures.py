"""Figures of one run (Chapter 4).

``save_run_figures(run, out_dir)`` writes the PNGs a reviewer of the thesis
looks for, for one :class:`~shipcrane_drake.studies.run.StudyRun`:

* ``path_3d.png``: the end-effector path in base coordinates, commanded and
  actual, the segment end points labelled (Figs. 4.2, 4.6, 4.10). The
  centimetre errors would not show on the metres of the path, so the actual
  path is drawn with its error vector (actual - commanded) magnified by a
  stated factor (:func:`error_magnification`) and coloured by the run's
  translational error in cm (:func:`path_error`), its peak marked;
* ``translational_error.png``: the translational error against time, each
  segment's target as a step line, the segments shaded and named
  (Figs. 4.3, 4.7);
* ``orientation_error.png``: the same for the orientation error;
* ``joint_positions.png`` and ``joint_errors.png``: desired and actual joint
  positions, and their difference (Figs. 4.4, 4.8; degrees, metres and
  millimetres for the prismatic joint 3);
* ``ship_motion.png`` (runs on a moving deck): the base tilt and acceleration
  the sensors measured (Tables 4.6-4.7, Eqs. 4.1-4.2);
* resolution and repeatability: the figures of
  :mod:`shipcrane_drake.viz.plots.study_figures` (Figs. 4.9, 4.11, Table 4.5);
* friction extraction: Figs. 4.14-4.18 from
  :mod:`shipcrane_drake.viz.plots.friction_extraction_plots`.

``save_record_figures(record, out_dir)`` makes the same figures (except the
friction extraction ones, which need the fit) from a run folder read back with
:func:`shipcrane_drake.report.run_files.load_run`. The comparisons of a
study's variants are in :mod:`shipcrane_drake.viz.plots.comparison_figures`.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Optional

import numpy as np
from matplotlib.figure import Figure

from shipcrane_drake.model.parameters import physical_constants
from shipcrane_drake.studies.metrics import settled_sample
from shipcrane_drake.studies.run import extraction_arrays
from shipcrane_drake.viz.plots.figure_parts import (
    MAX_SEGMENT_LABELS,
    finish_time_axes,
    joint_units,
    legend_outside,
    new_figure,
    prismatic_joints,
    save,
    shade_segments,
    target_steps,
    thesis_figure,
    titled,
)
from shipcrane_drake.viz.plots.friction_extraction_plots import save_friction_extraction_figures
from shipcrane_drake.viz.plots.run_view import RunView, commanded_and_actual, view_of_record, view_of_run
from shipcrane_drake.viz.plots.study_figures import (
    figure_repeatability_final_errors,
    figure_repeatability_scatter,
    figure_square_wave,
)


_SEGMENT_NAME = re.compile(r"^([A-Z])\s*-\s*([A-Z])(.*)$")


def _end_label(name: str, next_name: Optional[str], count: int) -> Optional[str]:
    """Label of the point a segment ends at: 'B' for 'A-B', the move number for 'out-3'.

    A move split into parts ('D-E lateral', 'D-E raise') ends at E after its
    last part: the part followed by a segment of another move gets the label.
    """
    match = _SEGMENT_NAME.match(name)
    if match:
        if not match.group(3).strip():
            return match.group(2)
        following = _SEGMENT_NAME.match(next_name or "")
        same_move = following is not None and following.group(1, 2) == match.group(1, 2)
        return None if same_move else match.group(2)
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


def _set_equal_3d(axes, points):
    low, high = points.min(axis=0), points.max(axis=0)
    center, half = 0.5 * (low + high), 0.5 * max(float((high - low).max()), 1e-3) * 1.08
    axes.set_xlim(center[0] - half, center[0] + half)
    axes.set_ylim(center[1] - half, center[1] + half)
    axes.set_zlim(center[2] - half, center[2] + half)
    axes.set_box_aspect((1, 1, 1))


def path_point_labels(t, commanded, segments) -> list:
    """The labelled points of the 3D path: [(point, [labels], small)], the start first.

    Each segment's end point on the commanded path (at the sample of its end,
    motion and settling) that the run reached (not one it cut: ``truncated``),
    named by :func:`_end_label`;
    end points that coincide (within 2 % of the path's extent) share one label.
    """
    points = [[commanded[0], [_start_label(segments)], False]]
    extent = max(float(np.ptp(commanded, axis=0).max()), 1e-6)
    for i, seg in enumerate(segments):
        following = segments[i + 1]["name"] if i + 1 < len(segments) else None
        label = _end_label(seg["name"], following, len(segments))
        if label is None or seg.get("truncated") or seg["end_s"] > t[-1] + 1e-6:  # a cut segment has no end point
            continue
        p = commanded[settled_sample(t, seg["end_s"])]
        small = seg["name"].startswith("out-") or len(segments) > MAX_SEGMENT_LABELS
        for entry in points[1:]:
            if np.linalg.norm(entry[0] - p) < 0.02 * extent:
                entry[1].append(label)
                break
        else:
            points.append([p, [label], small])
    return [tuple(entry) for entry in points]


MAX_PATH_POINTS = 4000
"""The coloured path of ``path_3d.png`` is drawn at most at this many samples (a stride; the peak kept)."""
MAGNIFIED_SHARE = 0.25
"""The magnified peak error is about this share of the path's extent."""


def error_magnification(extent_m: float, peak_error_m: float, share: float = MAGNIFIED_SHARE) -> float:
    """The factor the path's error is drawn magnified by: the largest of 1, 2, 5 x 10^k (>= 1) that
    makes the peak error at most ``share`` of the path's extent; 1 when the error needs none."""
    if not (peak_error_m > 0 and np.isfinite(peak_error_m)) or share * extent_m <= peak_error_m:
        return 1.0
    wanted = share * extent_m / peak_error_m
    decade = 10.0 ** np.floor(np.log10(wanted))
    return float(max(step * decade for step in (1.0, 2.0, 5.0) if step * decade <= wanted * (1 + 1e-12)))


def path_error(view: RunView):
    """(t, commanded (n, 3), actual (n, 3), translational error (n,), m) of the 3D path.

    The error is the run's translational error series (``view.errors``, the
    one the error figure and the metrics use), on the path's samples; the
    distance between the two paths where a view has none.
    """
    t, commanded, actual = commanded_and_actual(view)
    if "translational_m" in view.errors and "t" in view.errors:
        t_e, e = np.asarray(view.errors["t"], dtype=float), np.asarray(view.errors["translational_m"], dtype=float)
        same = t_e.size >= t.size and np.array_equal(t_e[: t.size], t)
        error = e[: t.size] if same else np.interp(t, t_e, e)
    else:
        error = np.linalg.norm(actual - commanded, axis=1)
    return t, commanded, actual, error


def path_samples(n: int, peak: int, max_points: int = MAX_PATH_POINTS) -> np.ndarray:
    """The sample indices the coloured path is drawn at: every one up to ``max_points``, else a stride,
    with the last sample and the ``peak`` one always in."""
    if n <= max_points:
        return np.arange(n)
    index = np.arange(0, n, int(np.ceil(n / max_points)))
    return np.union1d(index, [peak, n - 1])


def figure_path_3d(view: RunView) -> Figure:
    t, commanded, actual, error = path_error(view)
    fig = new_figure(7.5, 7.0)
    axes = fig.add_subplot(projection="3d")
    extent = max(float(np.ptp(commanded, axis=0).max()), 1e-6)
    peak = int(np.argmax(error)) if error.size else 0
    factor = error_magnification(extent, float(error[peak]) if error.size else 0.0)
    shown = commanded + factor * (actual - commanded)
    times = "" if factor == 1 else f", error x {factor:g}"
    axes.plot(*commanded.T, color="0.3", ls="--", lw=1.2, label="commanded")
    axes.plot(*shown.T, color="0.55", lw=0.5)
    index = path_samples(len(t), peak)
    points = axes.scatter(*shown[index].T, c=100.0 * error[index], cmap="plasma", s=4, lw=0, depthshade=False,
                          vmin=0.0, label=f"actual{times}, coloured by the error (cm)")
    axes.scatter(*shown[peak], s=60, facecolors="none", edgecolors="crimson", lw=1.2,
                 label=f"peak error {100 * float(error[peak]):.2f} cm at {t[peak]:.1f} s")
    fig.colorbar(points, ax=axes, shrink=0.6, pad=0.08, label="translational error (cm)")
    placed = []
    for k, (p, labels, small) in enumerate(path_point_labels(t, commanded, view.segments())):
        axes.scatter(*p, color="k", s=25 if k == 0 else (8 if small else 20))
        # near an earlier label (E and F are 2.5 cm apart): this one on the left, so both read
        crowded = any(np.linalg.norm(p - q) < 0.08 * extent for q in placed)
        text = ", ".join(labels)
        axes.text(*p, f"{text}  " if crowded else f" {text}", ha="right" if crowded else "left",
                  fontsize=6 if small else 9, weight="normal" if small else "bold")
        placed.append(p)
    _set_equal_3d(axes, np.vstack([commanded, shown]))
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    # outside: a legend in the 3D box hides the path
    fig.legend(loc="outside lower center", ncols=3, fontsize=8, markerscale=2)
    scale = f"error (actual - commanded) drawn x {factor:g}" if factor != 1 else "error to scale"
    fig.suptitle(
        f"End-effector path in base coordinates: {view.label} {thesis_figure(view.scenario, 'path')}\n"
        f"{scale}, coloured by the translational error",
        fontsize=10,
    )
    return fig


def _error_figure(view: RunView, key: str, scale: float, color: str, label: str):
    """A tracking error against time over the shaded segments: (figure, axes, t, error, segments)."""
    t, error = view.errors["t"], view.errors[key]
    fig = new_figure()
    axes = fig.add_subplot()
    segments = view.segments()
    shade_segments(axes, segments, t[-1])
    axes.plot(t, scale * error, color=color, lw=1.0, label=label)
    return fig, axes, t, error, segments


def figure_translational_error(view: RunView) -> Figure:
    fig, axes, t, error, segments = _error_figure(view, "translational_m", 100, "tab:blue", "translational error")
    target_steps(axes, segments, "target_translational_m", 100, t[-1], "target (per segment)")
    finish_time_axes(axes, t[0], t[-1], "translational error (cm)")
    peak = 100 * float(error.max())
    return titled(fig, f"Translational end-effector tracking error: {view.label}, peak {peak:.2f} cm, "
                  f"mean {100 * float(error.mean()):.2f} cm", view.scenario, "translational_error")


def figure_orientation_error(view: RunView) -> Figure:
    fig, axes, t, error, segments = _error_figure(view, "orientation_deg", 1.0, "tab:purple",
                                                  "orientation error (angle of R_ref^T R)")
    if max(error.max(), 1e-9) > 0.2 * min(
        [s["target_orientation_deg"] for s in segments if s.get("target_orientation_deg")] or [np.inf]
    ):
        target_steps(axes, segments, "target_orientation_deg", 1.0, t[-1], "target (per segment)")
    else:  # the targets (1-5 deg) would squash the curve: say them instead
        targets = sorted({s["target_orientation_deg"] for s in segments if s.get("target_orientation_deg")})
        if targets:
            axes.text(0.01, 0.97, "targets: " + ", ".join(f"{v:g} deg" for v in targets) + " (off scale)",
                      transform=axes.transAxes, va="top", fontsize=8, color="crimson")
    finish_time_axes(axes, t[0], t[-1], "orientation error (deg)")
    return titled(fig, f"End-effector orientation error: {view.label}, peak {float(error.max()):.2f} deg",
                  view.scenario, "orientation_error")


def _joint_panels(view: RunView, height: float):
    """One panel per joint, segments shaded: (t, actual q, desired q, prismatic, figure, panels)."""
    t, state = view.signal("joint_state")
    t_d, q_desired = view.signal("q_desired")
    n = min(len(t), len(t_d))
    fig = new_figure(11, height)
    grid = fig.subplots(3, 2, sharex=True)
    for j, axes in enumerate(grid.flat):
        shade_segments(axes, view.segments(), t[n - 1], label_top=j < 2)
        axes.set_xlim(t[0], t[n - 1])
    for axes in grid[-1]:
        axes.set_xlabel("time (s)")
    return t[:n], state[:n, :6], q_desired[:n], prismatic_joints(view.metrics), fig, list(grid.flat)


def figure_joint_positions(view: RunView) -> Figure:
    t, q, q_desired, prismatic, fig, panels = _joint_panels(view, 7.5)
    actual = joint_units(q, prismatic)
    desired = joint_units(q_desired, prismatic)
    for j, axes in enumerate(panels):
        axes.plot(t, desired[:, j], color="0.3", ls="--", lw=1.2, label="desired")
        axes.plot(t, actual[:, j], color="tab:blue", lw=1.0, label="actual")
        axes.set_ylabel(f"q{j + 1} ({'m' if prismatic[j] else 'deg'})")
        span = np.ptp(desired[:, j])
        if span < (1e-3 if prismatic[j] else 0.05):  # a still joint: show a readable band
            middle = float(np.mean(desired[:, j]))
            pad = max(np.abs(actual[:, j] - middle).max(), 1e-3 if prismatic[j] else 0.05) * 1.5
            axes.set_ylim(middle - pad, middle + pad)
    fig.legend(*panels[0].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=8)
    return titled(fig, f"Joint positions, desired vs actual: {view.label}", view.scenario, "joint_positions")


def figure_joint_errors(view: RunView) -> Figure:
    t, q, q_desired, prismatic, fig, panels = _joint_panels(view, 6.5)
    error = joint_units(q_desired - q, prismatic, metres_scale=1000.0)
    for j, axes in enumerate(panels):
        axes.plot(t, error[:, j], color="tab:red", lw=0.9)
        unit = "mm" if prismatic[j] else "deg"
        k = int(np.argmax(np.abs(error[:, j])))
        axes.set_ylabel(f"q{j + 1} error ({unit})")
        axes.set_title(f"joint {j + 1}: peak |error| {abs(error[k, j]):.3g} {unit} at {t[k]:.1f} s", fontsize=8)
    return titled(fig, f"Joint tracking error (desired - actual): {view.label}", view.scenario, "joint_errors")


def figure_ship_motion(view: RunView) -> Figure:
    fig = new_figure(9, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    t, tilt = view.signal("base_tilt")
    for k, name in enumerate(("pitch", "roll")):
        top.plot(t, np.rad2deg(tilt[:, k]), label=name)
    top.set_ylabel("base tilt (deg)")
    legend_outside(top)
    t, acceleration = view.signal("base_acceleration")
    g = physical_constants().gravity_m_s2
    for k, name in enumerate(("x (longitudinal)", "y (transverse)", "z (vertical)")):
        bottom.plot(t, acceleration[:, k] / g, label=name)
    bottom.set_ylabel("base acceleration (g)")
    bottom.set_xlabel("time (s)")
    legend_outside(bottom)
    return titled(fig, f"Ship motion measured by the base sensors: {view.label}", view.scenario, "ship_motion")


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
        written.append(save(make(view), out_dir, name))
    return written


def save_friction_extraction_figures_of(run, out_dir: Path) -> list[Path]:
    """Figs. 4.14-4.18 of a friction-extraction StudyRun, via
    :mod:`shipcrane_drake.viz.plots.friction_extraction_plots` (skipped, with a
    message on stderr, without the fit)."""
    if getattr(run, "extraction", None) is None:
        print(f"{run.metrics.get('scenario')}: no friction extraction result; Figs. 4.14-4.18 skipped", file=sys.stderr)
        return []
    arrays = extraction_arrays(run.scenario, run.result)
    return [Path(p) for p in save_friction_extraction_figures(run.extraction, **arrays, out_dir=Path(out_dir))]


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
