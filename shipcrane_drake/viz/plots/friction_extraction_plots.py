"""Figs. 4.14-4.18 of Garretson (2005): the friction model extraction of Sec. 4.3.6.

Each figure adds one step of the procedure to the previous one, as the
thesis's captions do:

* Fig. 4.14 :func:`plot_true_friction` - magnitude of the simulated friction;
* Fig. 4.15 :func:`plot_raw_estimates` - + the raw Friedland-Park estimates;
* Fig. 4.16 :func:`plot_filtered_estimates` - + the filtered estimates the
  fit uses (kept samples in blue; those removed near zero velocity and in the
  learning transient in grey; the end of the learning transient dashed);
* Fig. 4.17 :func:`plot_curve_fit` - + the curve fit: the extracted Eq. 4.3
  at each kept sample's own (qdot, tau_motor), as slices at three levels of
  the other variable drawn only where kept samples have that level
  (:func:`slice_curves`; a slice over the whole axis would pass where the
  record never was), and over the kept samples in time;
* Fig. 4.18 :func:`plot_predicted_profile` - + the friction the extracted
  model predicts for every sample, with Eq. 4.4's mean error.

Every figure has three panels: friction magnitude against the joint speed
``qdot`` (signed, so the moves in both directions show), against the
commanded torque ``tau_motor`` (the two independent variables of Eq. 4.3;
a 3-D view over both is what the thesis's captions suggest, two projections
read better on paper), and against time. The arguments are the
:class:`~shipcrane_drake.analysis.friction_extraction.FrictionExtraction` and the
record it was computed from (``t, qdot, tau_motor, a_hat, true_friction``;
``true_friction`` may be None except for Fig. 4.14). Figures are built on
``matplotlib.figure.Figure`` directly (no pyplot, no display needed, safe
with the Agg backend); nothing is shown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from shipcrane_drake.model.friction import torque_dependent_magnitude

FIGURE_FILES = (
    "fig_4_14_true_friction.png",
    "fig_4_15_raw_estimates.png",
    "fig_4_16_filtered_estimates.png",
    "fig_4_17_curve_fit.png",
    "fig_4_18_predicted_profile.png",
)
TITLES = (
    "Fig. 4.14: magnitude of simulated friction",
    "Fig. 4.15: simulated friction w/ friction estimates",
    "Fig. 4.16: simulated friction w/ filtered friction estimates",
    "Fig. 4.17: w/ filtered friction estimates and curve-fit",
    "Fig. 4.18: w/ filtered estimates, curve-fit and predicted friction profile",
)
MAX_POINTS = 4000
"""Scatter series are thinned (by a stride) to at most this many points."""

_TRUE = "black"
_RAW = "tab:orange"
_KEPT = "tab:blue"
_REMOVED = "0.72"
_FIT = "tab:red"
_PREDICTED = "tab:green"


def _thin(index):
    index = np.asarray(index)
    if index.size <= MAX_POINTS:
        return index
    return index[:: int(np.ceil(index.size / MAX_POINTS))]


def _signals(t, qdot, tau_motor, a_hat, true_friction):
    arrays = [np.asarray(x, dtype=float).reshape(-1) for x in (t, qdot, tau_motor, a_hat)]
    true = None if true_friction is None else np.abs(np.asarray(true_friction, dtype=float).reshape(-1))
    return (*arrays, true)


def _scatter(axes, qdot, tau, values, index, **style):
    index = _thin(index)
    kwargs = dict(s=3, linewidths=0, rasterized=True)
    kwargs.update(style)
    axes[0].scatter(qdot[index], values[index], **kwargs)
    axes[1].scatter(tau[index], values[index], **kwargs)


SLICE_BAND = 0.05
"""A slice curve of Fig. 4.17 at |qdot| = v (or tau = T) is drawn where kept
samples have |qdot| within v +/- this share of the kept |qdot| span (tau: of
the kept tau span)..."""
SLICE_GAP = 0.02
"""... and only along the axis within this share of its span of such a sample."""


def _slice_support(level, slice_values, axis_values, grid, band_share=SLICE_BAND, gap_share=SLICE_GAP):
    """Where along ``grid`` a slice of the fit at ``level`` is backed by kept samples.

    ``slice_values``/``axis_values``: the kept samples' value of the held
    variable and of the plotted one. True at the grid points within
    ``gap_share`` of the axis span of a sample whose held value lies within
    ``band_share`` of its span of ``level``. The fit is a surface over
    (|qdot|, tau); a slice drawn over the whole axis passes where the record
    never was (the light task's joint 6 moves at 0.17 rad/s wherever
    tau_motor > 0; its slice at 0.07 rad/s lies 340 N m below those samples).
    """
    slice_values = np.asarray(slice_values, dtype=float)
    axis_values = np.asarray(axis_values, dtype=float)
    band = band_share * max(float(np.ptp(slice_values)), 1e-12)
    near = axis_values[np.abs(slice_values - level) <= band]
    if near.size == 0:
        return np.zeros(np.shape(grid), dtype=bool)
    gap = gap_share * max(float(np.ptp(axis_values)), 1e-12)
    near = np.sort(near)
    grid = np.asarray(grid, dtype=float)
    k = np.clip(np.searchsorted(near, grid), 1, max(near.size - 1, 1))
    nearest = np.minimum(np.abs(grid - near[k - 1]), np.abs(grid - near[np.minimum(k, near.size - 1)]))
    return nearest <= gap


def slice_curves(result, qdot, tau, points=200):
    """The slices of the fitted Eq. 4.3 that Figs. 4.17-4.18 draw, NaN where no kept sample backs them.

    Returns ``{"qdot": [(tau level, signed speeds, magnitude)], "tau": [(|qdot| level, torques,
    magnitude)]}``: three torque levels (the kept samples' 10th, 50th, 90th percentiles) against the
    signed joint speed, three speed levels against the torque (:func:`_slice_support`).
    """
    kept = np.asarray(result.kept, dtype=bool)
    qdot_k, tau_k = np.asarray(qdot, dtype=float)[kept], np.asarray(tau, dtype=float)[kept]
    speed_k = np.abs(qdot_k)
    v_max = float(np.max(speed_k))
    v = np.linspace(result.min_speed, v_max, points // 2)
    v_signed = np.concatenate([-v[::-1], v])
    tau_line = np.linspace(float(np.min(tau_k)), float(np.max(tau_k)), points)
    curves = {"qdot": [], "tau": []}
    for level in np.percentile(tau_k, [10, 50, 90]):
        f = torque_dependent_magnitude(v_signed, level, *result.fitted_sigma)
        backed = _slice_support(level, tau_k, qdot_k, v_signed)
        curves["qdot"].append((float(level), v_signed, np.where(backed, f, np.nan)))
    for level in np.percentile(speed_k, [10, 50, 90]):
        f = torque_dependent_magnitude(level, tau_line, *result.fitted_sigma)
        backed = _slice_support(level, speed_k, tau_k, tau_line)
        curves["tau"].append((float(level), tau_line, np.where(backed, f, np.nan)))
    return curves


def _fit_curves(axes, result, qdot, tau):
    """The fit in the two projections: at each kept sample's own (|qdot|, tau), and as slices
    at three levels of the other variable, drawn only where kept samples have that level."""
    kept = np.nonzero(result.kept)[0]
    _scatter(axes, qdot, tau, result.predicted_friction, kept, color=_FIT, s=1.0, alpha=0.5,
             label="curve fit at each kept sample's (qdot, tau)")
    curves = slice_curves(result, qdot, tau)
    for i, (level, x, f) in enumerate(curves["qdot"]):
        axes[0].plot(x, f, color=_FIT, lw=1.4, ls=("-", "--", ":")[i],
                     label=f"curve fit, tau = {level:.0f} N m")
    for i, (level, x, f) in enumerate(curves["tau"]):
        axes[1].plot(x, f, color=_FIT, lw=1.4, ls=("-", "--", ":")[i],
                     label=f"curve fit, |qdot| = {level:.3f} rad/s")
    for ax, held in zip(axes[:2], ("tau", "|qdot|")):
        ax.text(0.98, 0.30, f"fit slices at fixed {held}, drawn where kept\nsamples have that {held} "
                f"(+/- {100 * SLICE_BAND:.0f} % of its range)", transform=ax.transAxes, ha="right", va="bottom",
                fontsize=7, color=_FIT)


def _sigma_text(result):
    names = ("$\\sigma_1$", "$\\sigma_2$", "$\\sigma_3$", "$\\sigma_4$")
    return "\n".join(f"{n} = {s:.4g}" for n, s in zip(names, result.fitted_sigma))


def _figure(stage, result, t, qdot, tau_motor, a_hat, true_friction):
    t, qdot, tau, a_hat, true = _signals(t, qdot, tau_motor, a_hat, true_friction)
    if stage == 1 and true is None:
        raise ValueError("Fig. 4.14 needs true_friction (the simulated friction)")
    n = t.size
    if result.kept.size != n:
        raise ValueError(
            f"the result has {result.kept.size} samples, the record {n}: pass the "
            "record the extraction was computed from"
        )
    fig = Figure(figsize=(15.0, 5.6), layout="constrained")
    axes = fig.subplots(1, 3)
    fig.suptitle(TITLES[stage - 1] + " (joint friction model extraction, Sec. 4.3.6)")
    every = np.arange(n)
    moving = np.nonzero(result.moving)[0]

    if true is not None:
        _scatter(axes, qdot, tau, true, moving, color=_TRUE, s=2, label="simulated friction |tau_f|")
        axes[2].plot(t, true, color=_TRUE, lw=1.0, label="simulated friction |tau_f|")
    if stage >= 2:
        _scatter(axes, qdot, tau, a_hat, every, color=_RAW, alpha=0.5, label="raw estimates a_hat")
        axes[2].plot(t, a_hat, color=_RAW, lw=0.6, alpha=0.7, label="raw estimates a_hat")
    if stage >= 3:
        target = result.fit_target
        label = "filtered" + (" + lag-corrected" if result.lag_corrected else "") + " estimates"
        removed = np.nonzero(~result.kept & np.isfinite(target))[0]
        kept = np.nonzero(result.kept)[0]
        _scatter(axes, qdot, tau, target, removed, color=_REMOVED, label="removed (|qdot| small / learning)")
        _scatter(axes, qdot, tau, target, kept, color=_KEPT, label=label + " (kept)")
        axes[2].plot(t, np.where(result.kept, np.nan, target), color=_REMOVED, lw=1.0,
                     label="removed (|qdot| small / learning)")
        axes[2].plot(t, np.where(result.kept, target, np.nan), color=_KEPT, lw=1.2,
                     label=label + " (kept)")
        if np.isfinite(result.learning_end):
            axes[2].axvline(result.learning_end, color="0.3", ls="--", lw=0.8,
                            label=f"learning transient ends ({result.learning_end:.2f} s)")
    if stage >= 4:
        _fit_curves(axes, result, qdot, tau)
        axes[2].plot(t, np.where(result.kept, result.predicted_friction, np.nan),
                     color=_FIT, lw=1.0, label="curve fit (kept samples)")
        axes[0].text(0.02, 0.97, _sigma_text(result), transform=axes[0].transAxes,
                     va="top", ha="left", fontsize=8,
                     bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))
    if stage >= 5:
        _scatter(axes, qdot, tau, result.predicted_friction, moving, color=_PREDICTED, s=1.2,
                 alpha=0.6, label="predicted friction (moving samples)")
        axes[2].plot(t, result.predicted_friction, color=_PREDICTED, lw=0.9, ls="--",
                     label="predicted friction profile")
        if result.mean_percent_error is not None:
            axes[2].text(
                0.02, 0.97,
                f"Eq. 4.4 error (moving samples): mean {result.mean_percent_error:.3g} %, "
                f"std {result.std_percent_error:.3g} %",
                transform=axes[2].transAxes, va="top", ha="left", fontsize=8,
                bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9),
            )

    axes[0].set_xlabel("joint speed qdot (rad/s)")
    axes[1].set_xlabel("commanded motor torque tau_motor (N m)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.set_ylabel("friction magnitude (N m)")
        ax.grid(True, lw=0.3)
    for ax in axes[:2]:
        handles, labels = ax.get_legend_handles_labels()
        curves = [(h, lab) for h, lab in zip(handles, labels) if lab.startswith("curve fit")]
        if curves:
            ax.legend(*zip(*curves), loc="lower right", fontsize=7, markerscale=3)
    handles, labels = axes[2].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=8)
    return fig


def plot_true_friction(result, t, qdot, tau_motor, a_hat, true_friction) -> Figure:
    """Fig. 4.14: magnitude of the simulated friction (needs ``true_friction``)."""
    return _figure(1, result, t, qdot, tau_motor, a_hat, true_friction)


def plot_raw_estimates(result, t, qdot, tau_motor, a_hat, true_friction=None) -> Figure:
    """Fig. 4.15: + the raw friction estimates ``a_hat``."""
    return _figure(2, result, t, qdot, tau_motor, a_hat, true_friction)


def plot_filtered_estimates(result, t, qdot, tau_motor, a_hat, true_friction=None) -> Figure:
    """Fig. 4.16: + the filtered estimates, kept and removed."""
    return _figure(3, result, t, qdot, tau_motor, a_hat, true_friction)


def plot_curve_fit(result, t, qdot, tau_motor, a_hat, true_friction=None) -> Figure:
    """Fig. 4.17: + the curve fit of Eq. 4.3."""
    return _figure(4, result, t, qdot, tau_motor, a_hat, true_friction)


def plot_predicted_profile(result, t, qdot, tau_motor, a_hat, true_friction=None) -> Figure:
    """Fig. 4.18: + the friction profile the extracted model predicts."""
    return _figure(5, result, t, qdot, tau_motor, a_hat, true_friction)


PLOTTERS = (
    plot_true_friction,
    plot_raw_estimates,
    plot_filtered_estimates,
    plot_curve_fit,
    plot_predicted_profile,
)


def save_friction_extraction_figures(
    result, t, qdot, tau_motor, a_hat, true_friction=None, out_dir=".", dpi=110
) -> list[Path]:
    """Write Figs. 4.14-4.18 as PNGs (:data:`FIGURE_FILES`) in ``out_dir``.

    Returns the paths written, in figure order. Without ``true_friction``
    Fig. 4.14 (which shows only the simulated friction) is skipped.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, plotter in zip(FIGURE_FILES, PLOTTERS):
        if plotter is plot_true_friction and true_friction is None:
            continue
        fig = plotter(result, t, qdot, tau_motor, a_hat, true_friction)
        path = out / name
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written
