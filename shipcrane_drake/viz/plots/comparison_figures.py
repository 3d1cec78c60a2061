"""Comparison figures of a study's variants, read back from their run folders.

``save_comparison_figures(records, scenario, out_dir)``: the translational
(and orientation) error of all variants on one axis (Figs. 4.5, 4.13), the
square-wave response with and without friction compensation (Fig. 4.9) and
the repeatability scatter and final errors with and without it (Fig. 4.11,
Table 4.5; :mod:`shipcrane_drake.viz.plots.study_figures`).
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from shipcrane_drake.viz.plots.figure_parts import (
    finish_time_axes,
    new_figure,
    save,
    shade_segments,
    styles,
    target_steps,
    titled,
)
from shipcrane_drake.viz.plots.run_view import view_of_record
from shipcrane_drake.viz.plots.study_figures import (
    figure_comparison_final_errors,
    figure_comparison_repeatability,
    figure_comparison_square_wave,
)


def _ordered(records: dict, scenario) -> list:
    """(name, record) in the scenario's variant order, then any others."""
    order = [v.name for v in getattr(scenario, "variants", [])]
    names = [n for n in order if n in records] + [n for n in records if n not in order]
    return [(n, records[n]) for n in names]


def _scenario_name(scenario, views) -> str:
    name = getattr(scenario, "name", None) or (scenario if isinstance(scenario, str) else "")
    return name or (views[0][1].scenario if views else "")


def figure_comparison_error(views, scenario_name, key="translational_m") -> Figure:
    fig = new_figure(10, 5)
    axes = fig.add_subplot()
    scale, unit, target_key = (100, "cm", "target_translational_m") if key == "translational_m" else (
        1.0, "deg", "target_orientation_deg")
    t_max = max(float(v.errors["t"][-1]) for _, v in views)
    shade_segments(axes, views[0][1].segments(), t_max)
    for k, (name, view) in enumerate(views):
        color, style = styles(k)
        values = view.errors[key]
        axes.plot(view.errors["t"], scale * values, color=color, ls=style, lw=1.1,
                  label=f"{name}: peak {scale * values.max():.2f} {unit}, mean {scale * values.mean():.2f} {unit}")
    if key == "translational_m":
        target_steps(axes, views[0][1].segments(), target_key, scale, t_max, "target (per segment)")
    what = "Translational" if key == "translational_m" else "Orientation"
    finish_time_axes(axes, 0, t_max, f"{what.lower()} error ({unit})")
    kind = "comparison_translational_error" if key == "translational_m" else "comparison_orientation_error"
    return titled(fig, f"{what} tracking error of the variants: {scenario_name}", scenario_name, kind)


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
        written.append(save(figure_comparison_error(views, name), out_dir, "comparison_translational_error.png"))
    if all("orientation_deg" in v.errors for _, v in views):
        written.append(save(figure_comparison_error(views, name, key="orientation_deg"), out_dir,
                             "comparison_orientation_error.png"))
    if analysis == "resolution":
        written.append(save(figure_comparison_square_wave(views, name), out_dir, "comparison_square_wave.png"))
    if analysis == "repeatability":
        written.append(save(figure_comparison_repeatability(views, name), out_dir,
                             "comparison_repeatability_scatter.png"))
        written.append(save(figure_comparison_final_errors(views, name), out_dir,
                             "comparison_repeatability_final_errors.png"))
    return written
