"""The figure of a run on an irregular deck: the sea, and what it does to the error.

:func:`figure_sea_state` takes a finished run's timeseries (the mapping of
``timeseries.npz``: ``base_tilt``, ``base_tilt__t``, ``error__t``,
``error__translational_m``) and the run's sea state, and draws:

1. the deck's measured roll and pitch against time (deg);
2. the measured roll's spectrum (Welch) against the target spectrum the
   sea state discretises (``model/sea_state.target_spectrum``), and the
   spectrum of a long realisation of the motion function (the run is short,
   so its estimate is coarse);
3. the translational error against time, with the deck's roll beside it
   (right axis).

:func:`save_sea_state_figure` writes it as ``sea_state.png`` (for a report).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np
from matplotlib.figure import Figure
from scipy.signal import welch

from shipcrane_drake.model.sea_state import sea_state_components, target_spectrum
from shipcrane_drake.viz.plots.figure_parts import new_figure, save

ROLL, PITCH = 4, 3  # deck joints (model/ship_frames.DECK_JOINT_NAMES)
LONG_REALISATION_S = 4000.0


def _welch_per_rad(t, x, nperseg):
    fs = 1.0 / float(np.median(np.diff(t)))
    f, p = welch(x - np.mean(x), fs=fs, nperseg=min(len(x), nperseg))
    return 2 * math.pi * f, p / (2 * math.pi)


def figure_sea_state(timeseries: Mapping, sea, label: str = "") -> Figure:
    """The three panels above; ``sea``: the run's SeaStateSpec (or a ShipMotionSpec holding one)."""
    sea = getattr(sea, "sea_state", None) or sea
    t_tilt = np.asarray(timeseries["base_tilt__t"])
    tilt = np.degrees(np.asarray(timeseries["base_tilt"]))
    t_err = np.asarray(timeseries["error__t"])
    err_mm = 1e3 * np.asarray(timeseries["error__translational_m"])
    fig = new_figure(9.0, 9.0)
    history, spectrum, error = fig.subplots(3, 1)

    history.plot(t_tilt, tilt[:, 1], label="roll")
    history.plot(t_tilt, tilt[:, 0], label="pitch")
    history.set(xlabel="time (s)", ylabel="deck angle (deg)", title="Deck motion measured by the inclinometers")
    history.legend(loc="upper right")
    history.grid(True, alpha=0.3)

    components = sea_state_components(sea)
    w_grid = components.frequency[ROLL]
    w = np.linspace(max(1e-3, 0.8 * w_grid.min()), 1.05 * w_grid.max(), 2000)
    spectrum.plot(w, target_spectrum(sea, ROLL, w) * (180 / math.pi) ** 2, "k-", lw=2, label="target spectrum")
    t_long = np.arange(0.0, LONG_REALISATION_S, 0.5)
    w_long, s_long = _welch_per_rad(t_long, np.degrees(components.evaluate(t_long)[ROLL]), 1024)
    spectrum.plot(w_long, s_long, "C2--", label=f"motion function, {LONG_REALISATION_S:g} s (Welch)")
    if len(t_tilt) > 64:
        w_run, s_run = _welch_per_rad(t_tilt, tilt[:, 1], len(t_tilt) // 2)
        spectrum.plot(w_run, s_run, "C0.-", label=f"this run's roll, {t_tilt[-1] - t_tilt[0]:.0f} s (Welch)")
    spectrum.set(xlim=(w[0], w[-1]), xlabel="frequency (rad/s)", ylabel="roll spectrum (deg$^2$ s/rad)",
                 title="Roll spectrum against the target")
    spectrum.legend(loc="upper right")
    spectrum.grid(True, alpha=0.3)

    error.plot(t_err, err_mm, "C3", label="translational error")
    error.set(xlabel="time (s)", ylabel="translational error (mm)", title="Error with the deck's roll beside it")
    roll_axis = error.twinx()
    roll_axis.plot(t_tilt, tilt[:, 1], "C0", alpha=0.5, label="deck roll")
    roll_axis.set_ylabel("deck roll (deg)")
    lines = error.get_lines() + roll_axis.get_lines()
    error.legend(lines, [line.get_label() for line in lines], loc="upper right")
    error.grid(True, alpha=0.3)
    fig.suptitle(f"Irregular sea: {label}" if label else "Irregular sea")
    return fig


def save_sea_state_figure(timeseries: Mapping, sea, out_dir, label: str = "", name: str = "sea_state.png") -> Path:
    """Writes :func:`figure_sea_state` into ``out_dir``; returns the path."""
    return save(figure_sea_state(timeseries, sea, label), Path(out_dir), name)
