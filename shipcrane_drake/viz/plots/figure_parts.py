"""What the figures of a run and of a study share (Chapter 4).

Which thesis figure each of ours stands in for (:func:`thesis_figure`), the
variant styles, and the drawing pieces: the command segments shaded and
named on a time axis, the per-segment targets as a step line, joint values in
degrees or metres, log axes with plain-number ticks, legends outside the
axes (a target line along the top or a curve is never under one), and a new
figure and its saving.

Figures are built on ``matplotlib.figure.Figure`` directly: no pyplot state,
nothing shown, nothing to close, safe in worker processes without a display.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from shipcrane_drake.model.arm import arm_of_record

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


def titled(fig: Figure, text: str, scenario: str, kind: str) -> Figure:
    """``fig`` titled ``text`` and the thesis figure it stands for (:func:`thesis_figure`)."""
    fig.suptitle(f"{text} {thesis_figure(scenario, kind)}", fontsize=10)
    return fig


def styles(k):
    """(colour, line style) of the k-th variant of a comparison."""
    return VARIANT_COLORS[k % len(VARIANT_COLORS)], VARIANT_STYLES[k % len(VARIANT_STYLES)]


def shade_segments(axes, segments, t_max, label_top=True):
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


def target_steps(axes, segments, key, scale, t_max, label):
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


def finish_time_axes(axes, t_min, t_max, ylabel):
    """An error-against-time axis: its time range, errors from 0, labels, legend."""
    axes.set_xlim(t_min, t_max)
    axes.set_ylim(bottom=0)
    axes.set_xlabel("time (s)")
    axes.set_ylabel(ylabel)
    legend_outside(axes)


def legend_outside(axes, **kwargs):
    """The legend of ``axes`` to the right of it, outside the plot: it covers no
    curve and no target line (``loc="best"`` still covers a target along the top)."""
    return axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                       fontsize=kwargs.pop("fontsize", 8), **kwargs)


def plain_number(value, _position=None) -> str:
    """A tick label as a plain number: 0.01, 0.5, 2, 100 (not 10^-2)."""
    return f"{value:g}"


def plain_log_ticks(axis, minor_labels: bool = True) -> None:
    """A log ``axis`` (``axes.xaxis``/``axes.yaxis``) ticked with plain numbers:
    1, 10, 100 and, with ``minor_labels``, 2, 3 and 5 of each decade (an axis
    spanning less than a decade still gets a few labels)."""
    axis.set_major_formatter(FuncFormatter(plain_number))
    axis.set_minor_locator(LogLocator(subs=(2.0, 3.0, 5.0) if minor_labels else "auto"))
    axis.set_minor_formatter(FuncFormatter(plain_number) if minor_labels else NullFormatter())


def new_figure(width=9.0, height=4.8) -> Figure:
    """A figure of ``width`` x ``height`` inches with a constrained layout."""
    return Figure(figsize=(width, height), layout="constrained")


def save(fig: Figure, out_dir: Path, name: str) -> Path:
    """Writes ``fig`` as ``out_dir/name`` (PNG, :data:`DPI`); returns the path."""
    path = Path(out_dir) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def prismatic_joints(metrics: dict) -> np.ndarray:
    """bool per joint of the run's arm (metrics.json): prismatic (the thesis's joint 3, Table A.1)."""
    return arm_of_record(metrics).is_prismatic()


def joint_units(values: np.ndarray, prismatic: np.ndarray, metres_scale=1.0):
    """Joint values in degrees (revolute) or metres x ``metres_scale`` (prismatic)."""
    out = np.array(values, dtype=float, copy=True)
    for j, p in enumerate(prismatic):
        out[:, j] = out[:, j] * metres_scale if p else np.rad2deg(out[:, j])
    return out
