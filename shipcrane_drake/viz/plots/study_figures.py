"""Figures of the resolution and repeatability studies: one run, and the
variants side by side (Sec. 4.3.3-4.3.4).

* resolution: the commanded and actual position along the square wave's
  axis and the error along it (Fig. 4.9), for one run
  (:func:`figure_square_wave`) and with and without friction compensation
  (:func:`figure_comparison_square_wave`);
* repeatability: the end-effector position after each return and its
  settling time relative to the start, XY and XZ, with the 3 mm circle
  (Fig. 4.11), and the final error of each move (Table 4.5), for one run and
  per variant. The moves, their final errors and the numbers in the titles
  and legends are the run's metrics (``final_errors_m``, ``max_final_error_m``,
  ``mean_final_error_m``: :func:`shipcrane_drake.studies.metrics.repeatability_metrics`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from matplotlib.patches import Circle

from shipcrane_drake.viz.plots.figure_parts import (
    REPEATABILITY_CIRCLE_M,
    legend_outside,
    new_figure,
    plain_log_ticks,
    shade_segments,
    styles,
    thesis_figure,
    titled,
)
from shipcrane_drake.viz.plots.run_view import RunView, axis_positions, final_offsets, step_fractions


# --------------------------------------------------------------------------
# Resolution (Fig. 4.9)
# --------------------------------------------------------------------------
def _resolution_target(segments):
    values = [s["target_translational_m"] for s in segments if s.get("target_translational_m")]
    return min(values) if values else None


def _square_wave_axes(fig: Figure, segments, t_max):
    """Position (top) and error (bottom) along the axis, over the shaded segments."""
    top, bottom = fig.subplots(2, 1, sharex=True)
    shade_segments(top, segments, t_max)
    shade_segments(bottom, segments, t_max, label_top=False)
    return top, bottom


def _finish_square_wave(top, bottom, segments, t_min, t_max):
    """The +/- target band, the labels and legends of both axes."""
    target = _resolution_target(segments)
    if target:
        for sign in (1, -1):
            bottom.axhline(sign * 1000 * target, color="crimson", ls="--", lw=1.0,
                           label=f"target +/-{1000 * target:g} mm" if sign > 0 else None)
    top.set_ylabel("position along the axis (mm)")
    legend_outside(top)
    bottom.set_ylabel("error along the axis (mm)")
    bottom.set_xlabel("time (s)")
    bottom.set_xlim(t_min, t_max)
    legend_outside(bottom)


def figure_square_wave(view: RunView) -> Figure:
    t, commanded, actual = axis_positions(view)
    fig = new_figure(9, 6)
    top, bottom = _square_wave_axes(fig, view.segments(), t[-1])
    top.plot(t, 1000 * commanded, color="0.3", ls="--", lw=1.2, label="commanded")
    top.plot(t, 1000 * actual, color="tab:blue", lw=1.0, label="actual")
    bottom.plot(t, 1000 * (actual - commanded), color="tab:red", lw=1.0, label="error along the axis")
    _finish_square_wave(top, bottom, view.segments(), t[0], t[-1])
    axis = view.axis if view.axis is not None else np.array([0.0, 1.0, 0.0])
    return titled(fig, f"End-effector tracking a square wave along {np.round(axis, 3).tolist()}: {view.label}, "
                  f"peak axis error {1000 * np.abs(actual - commanded).max():.2f} mm", view.scenario, "square_wave")


def figure_comparison_square_wave(views, scenario_name) -> Figure:
    fig = new_figure(10, 6.5)
    t_max = max(float(v.signal("x_reference")[0][-1]) for _, v in views)
    top, bottom = _square_wave_axes(fig, views[0][1].segments(), t_max)
    drawn_command = False
    for k, (name, view) in enumerate(views):
        color, style = styles(k)
        t, commanded, actual = axis_positions(view)
        if not drawn_command:
            top.plot(t, 1000 * commanded, color="0.3", ls="--", lw=1.3, label="commanded")
            drawn_command = True
        fractions = step_fractions(view)
        mean_fraction = f", {100 * np.mean(fractions):.0f}% of each step" if fractions else ""
        top.plot(t, 1000 * actual, color=color, ls=style, lw=1.1, label=f"{name}{mean_fraction}")
        error = actual - commanded
        bottom.plot(t, 1000 * error, color=color, ls=style, lw=1.1,
                    label=f"{name}: peak {1000 * np.abs(error).max():.2f} mm")
    _finish_square_wave(top, bottom, views[0][1].segments(), 0, t_max)
    return titled(fig, f"End-effector tracking a square wave with and without friction compensation: {scenario_name}",
                  scenario_name, "comparison_square_wave")


# --------------------------------------------------------------------------
# Repeatability (Fig. 4.11, Table 4.5)
# --------------------------------------------------------------------------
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
    fig = new_figure(11, 5.2)
    _scatter_panels(
        fig, [(view.variant, names, offsets, "tab:blue", "o")],
        f"End-effector position after each return and settling, relative to the start: {view.label}\n"
        f"{view.repeatability_text()} {thesis_figure(view.scenario, 'repeatability_scatter')}",
    )
    return fig


def _final_error_bars(axes, sets):
    """Bars of the metrics' final error of each move; ``sets`` = [(label, view, color)]."""
    width = 0.8 / max(len(sets), 1)
    for k, (label, view, color) in enumerate(sets):
        errors_mm = 1000 * view.final_errors_m()
        x = np.arange(1, len(errors_mm) + 1) + (k - 0.5 * (len(sets) - 1)) * width
        mean = f"{label} (mean {1000 * view.metrics['mean_final_error_m']:.2f} mm)" if len(errors_mm) else label
        axes.bar(x, errors_mm, width=width, color=color, label=mean)
    axes.axhline(1000 * REPEATABILITY_CIRCLE_M, color="crimson", ls="--", lw=1.0, label="3 mm (target for the mean)")
    axes.set_xlabel("move")
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))  # moves 1, 2, 3, not 0.5, 1.0
    axes.set_ylabel("final error |p - p_start| (mm)")
    legend_outside(axes)


def figure_repeatability_final_errors(view: RunView) -> Figure:
    fig = new_figure(9, 4.5)
    axes = fig.add_subplot()
    _final_error_bars(axes, [(view.variant, view, "tab:blue")])
    return titled(fig, f"Final error after each out-and-back move and settling: {view.label}",
                  view.scenario, "repeatability_final_errors")


def figure_comparison_repeatability(views, scenario_name) -> Figure:
    fig = new_figure(11, 5.4)
    sets, stats = [], []
    markers = ("o", "s", "^", "D")
    for k, (name, view) in enumerate(views):
        names, offsets = final_offsets(view)
        color, _ = styles(k)
        sets.append((name, names, offsets, color, markers[k % len(markers)]))
        if len(offsets):
            stats.append(f"{name}: {view.repeatability_text()}")
    _scatter_panels(
        fig, sets,
        "End-effector positions after each random motion and settling, with and without friction compensation: "
        f"{scenario_name} {thesis_figure(scenario_name, 'comparison_repeatability_scatter')}\n" + "; ".join(stats),
    )
    return fig


def figure_comparison_final_errors(views, scenario_name) -> Figure:
    fig = new_figure(10, 4.8)
    axes = fig.add_subplot()
    _final_error_bars(axes, [(name, view, styles(k)[0]) for k, (name, view) in enumerate(views)])
    axes.set_yscale("log")
    plain_log_ticks(axes.yaxis)
    return titled(fig, f"Final error after each move and settling, per variant: {scenario_name}",
                  scenario_name, "comparison_repeatability_final_errors")
