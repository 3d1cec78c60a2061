"""Figs. 4.14-4.18 of Garretson (2005): the friction model extraction of Sec. 4.3.6.

Each figure adds one step of the procedure to the previous one, as the
thesis's captions do:

* Fig. 4.14 :func:`plot_true_friction` - magnitude of the simulated friction;
* Fig. 4.15 :func:`plot_raw_estimates` - + the raw Friedland-Park estimates;
* Fig. 4.16 :func:`plot_filtered_estimates` - + the filtered estimates the
  fit uses (kept samples in blue; those removed near zero velocity and in the
  learning transient in grey; the end of the learning transient dashed);
* Fig. 4.17 :func:`plot_curve_fit` - + the curve fit (the extracted Eq. 4.3
  as curves over the recorded range and over the kept samples in time);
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


def _fit_curves(axes, result, qdot, tau):
    kept = result.kept
    speed_k = np.abs(qdot[kept])
    tau_k = tau[kept]
    v_max = float(np.max(speed_k))
    v = np.linspace(result.min_speed, v_max, 100)
    v_signed = np.concatenate([-v[::-1], [np.nan], v])
    for i, level in enumerate(np.percentile(tau_k, [10, 50, 90])):
        f = torque_dependent_magnitude(v_signed, level, *result.fitted_sigma)
        axes[0].plot(
            v_signed, f, color=_FIT, lw=1.4, ls=("-", "--", ":")[i],
            label=f"curve fit, tau = {level:.0f} N m",
        )
    tau_line = np.linspace(float(np.min(tau_k)), float(np.max(tau_k)), 100)
    for i, level in enumerate(np.percentile(speed_k, [10, 50, 90])):
        f = torque_dependent_magnitude(level, tau_line, *result.fitted_sigma)
        axes[1].plot(
            tau_line, f, color=_FIT, lw=1.4, ls=("-", "--", ":")[i],
            label=f"curve fit, |qdot| = {level:.3f} rad/s",
        )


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
            ax.legend(*zip(*curves), loc="lower right", fontsize=7)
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
