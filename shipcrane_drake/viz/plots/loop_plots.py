"""Figures of the joint-loop analysis (Sec. 2.4.3): Bode, step and root locus.

``save_loop_figures(analysis, out_dir)`` writes, for a
:class:`~shipcrane_drake.gains.loop_analysis.LoopAnalysis`:

* ``open_loop_bode.png``: |L| and phase of each joint's loop broken at the
  plant input, as simulated (Eq. 2.10 filter; Eq. 3.14 torque loop on
  joints 1-3), and the thesis's design model (F = s) dashed;
* ``closed_loop_bode.png``: |q_measured / q_desired| with the -3 dB line
  (Sec. 2.4.4's bandwidth);
* ``step.png``: the closed-loop step responses;
* ``root_locus.png``: per joint, the closed-loop poles as the loop gain is
  scaled by k (0.01 to 100), the nominal poles (k = 1) marked.

Built on ``matplotlib.figure.Figure`` (no pyplot state), like the other
figure modules.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from shipcrane_drake.viz.plots.figure_parts import plain_log_ticks

__all__ = ["save_loop_figures"]

_FREQUENCIES = np.logspace(-2, 3, 600)


def _model_names(joint):
    implemented = "filter + torque loop" if "filter + torque loop" in joint.variants else "filter"
    return implemented, "no filter"


def _title(analysis) -> str:
    return f"payload {analysis.payload} ({analysis.payload_mass_kg:.0f} kg), pose {analysis.pose or 'given'}, " \
           f"gains {analysis.gains_source}"


def _open_loop_bode(analysis, path: Path) -> Path:
    fig = Figure(figsize=(10, 7), constrained_layout=True)
    ax_mag, ax_phase = fig.subplots(2, 1, sharex=True)
    for joint in analysis.joints:
        implemented, design = _model_names(joint)
        for name, style in ((implemented, "-"), (design, "--")):
            loop, _ = joint.transfer_functions(name)
            response = loop(1j * _FREQUENCIES)
            line = ax_mag.semilogx(_FREQUENCIES, 20 * np.log10(np.abs(response)), style,
                                   label=f"joint {joint.joint}" if style == "-" else None)[0]
            if style == "--":
                line.set_color(ax_mag.lines[-2].get_color())
            phase = np.degrees(np.unwrap(np.angle(response)))
            phase -= 360 * np.round((phase[-1] + 180) / 360)  # high-frequency end near -180 / -90
            ax_phase.semilogx(_FREQUENCIES, phase, style, color=line.get_color())
    ax_mag.axhline(0, color="k", lw=0.8)
    ax_phase.axhline(-180, color="k", lw=0.8)
    ax_mag.set_ylabel("|L| (dB)")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("frequency (rad/s)")
    ax_mag.legend(ncol=3, fontsize=8)
    ax_mag.set_title("Open loop at the plant input: as simulated (solid), F = s (dashed)\n" + _title(analysis),
                     fontsize=9)
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_phase.grid(True, which="both", alpha=0.3)
    plain_log_ticks(ax_phase.xaxis, minor_labels=False)
    fig.savefig(path, dpi=110)
    return path


def _closed_loop_figure(analysis, path: Path, draw, *, reference: float, xlabel: str, ylabel: str,
                        title: str, grid_which: str = "major") -> Path:
    """One axes, a curve per joint of its closed loop as simulated (``draw(ax, joint, model, T)``)."""
    fig = Figure(figsize=(10, 5), constrained_layout=True)
    ax = fig.subplots()
    for joint in analysis.joints:
        implemented, _ = _model_names(joint)
        _, closed = joint.transfer_functions(implemented)
        draw(ax, joint, implemented, closed)
    ax.axhline(reference, color="k", lw=0.8, ls=":")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title + "\n" + _title(analysis), fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, which=grid_which, alpha=0.3)
    fig.savefig(path, dpi=110)
    return path


def _closed_loop_bode(analysis, path: Path) -> Path:
    def draw(ax, joint, implemented, closed):
        ax.semilogx(_FREQUENCIES, 20 * np.log10(np.abs(closed(1j * _FREQUENCIES))),
                    label=f"joint {joint.joint}: BW {joint.variants[implemented].bandwidth_rad_s:.2f} rad/s")
        ax.set_ylim(-60, 10)
        plain_log_ticks(ax.xaxis, minor_labels=False)

    return _closed_loop_figure(analysis, path, draw, reference=-3, xlabel="frequency (rad/s)",
                               ylabel="|q_measured / q_desired| (dB)",
                               title="Closed loop as simulated, -3 dB line (Sec. 2.4.4)", grid_which="both")


def _step(analysis, path: Path) -> Path:
    t = np.linspace(0.0, 6.0, 1200)

    def draw(ax, joint, implemented, closed):
        response = control.step_response(closed, t)
        ax.plot(response.time, np.squeeze(response.outputs), label=f"joint {joint.joint}")

    return _closed_loop_figure(analysis, path, draw, reference=1.0, xlabel="time (s)",
                               ylabel="q_measured / step size",
                               title="Closed-loop step responses as simulated (linear model, no limits)")


def _root_locus(analysis, path: Path) -> Path:
    fig = Figure(figsize=(12, 7), constrained_layout=True)
    axes = fig.subplots(2, 3).ravel()
    gains = np.logspace(-2, 2, 400)
    for ax, joint in zip(axes, analysis.joints):
        implemented, _ = _model_names(joint)
        loop, _ = joint.transfer_functions(implemented)
        num = np.asarray(loop.num[0][0], dtype=float)
        den = np.asarray(loop.den[0][0], dtype=float)
        num = np.concatenate([np.zeros(den.size - num.size), num])
        branches = np.array([np.sort_complex(np.roots(den + k * num)) for k in gains])
        ax.plot(branches.real, branches.imag, ".", ms=1.5, color="tab:blue")
        nominal = joint.variants[implemented].poles
        ax.plot(nominal.real, nominal.imag, "rx", ms=7, label="k = 1")
        open_poles = np.roots(den)
        ax.plot(open_poles.real, open_poles.imag, "k+", ms=7, label="open loop")
        slowest = max(abs(nominal).min() * 8.0, 5.0)
        ax.set_xlim(-slowest, 0.2 * slowest)
        ax.set_ylim(-slowest, slowest)
        ax.axvline(0, color="k", lw=0.6)
        zeta = joint.variants[implemented].zeta
        ax.set_title(f"joint {joint.joint}: zeta {zeta:.2f} ({implemented})", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("Re (rad/s)")
        ax.set_ylabel("Im (rad/s)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Root locus of 1 + k L(s), k = 0.01-100 (near the dominant poles)\n" + _title(analysis),
                 fontsize=9)
    fig.savefig(path, dpi=110)
    return path


def save_loop_figures(analysis, out_dir) -> list[Path]:
    """Writes the four PNGs of the module docstring into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        _open_loop_bode(analysis, out_dir / "open_loop_bode.png"),
        _closed_loop_bode(analysis, out_dir / "closed_loop_bode.png"),
        _step(analysis, out_dir / "step.png"),
        _root_locus(analysis, out_dir / "root_locus.png"),
    ]
