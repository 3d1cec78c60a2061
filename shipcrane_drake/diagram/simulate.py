"""Runs a built diagram with Drake's Simulator and collects what it logged.

``simulate(config)`` builds, initializes and advances the diagram in chunks
(so a progress callback can show simulated time and ETA, and Ctrl-C stops
cleanly with what was computed so far), then returns a ``SimulationResult``
whose ``signals`` map each logged signal to (times, values). A run stopped
early (the RunawayMonitor's checks, Ctrl-C, a Drake error in a step) has
``completed`` False and a ``stop`` record (systems.runaway_monitor.RunStop).
``run_diagram`` does the advancing for a diagram already built; every run
state lives in the Simulator's new Context, so a diagram may be run again.
"""

import dataclasses
import math
import time
from typing import Callable, Optional

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus

from shipcrane_drake.checks.config_checks import MAX_SIMULATED_S
from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import build_diagram
from shipcrane_drake.diagram.handles import DiagramHandles
from shipcrane_drake.diagram.logged_signals import LOGGED_SIGNALS
from shipcrane_drake.diagram.runaway_guard import MONITOR_NAME
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.systems.runaway_monitor import RunStop, interrupted_stop, solver_failure_stop

ProgressCallback = Callable[[float, float, float], None]  # (sim time, end time, wall s)


@dataclasses.dataclass
class SimulationResult:
    config: DiagramConfig
    handles: DiagramHandles
    signals: dict  # name -> (t (n,), values (n, width))
    sim_time_s: float
    wall_time_s: float
    completed: bool
    stop_reason: str = ""
    stop: Optional[RunStop] = None

    @property
    def realtime_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def signal(self, name: str):
        """(t, values) of one logged signal."""
        return self.signals[name]

    def units(self) -> dict:
        return {name: spec[2] for name, spec in LOGGED_SIGNALS.items()}


def end_time(config: DiagramConfig, duration_s: Optional[float]) -> float:
    if duration_s is not None:
        return float(duration_s)
    total = sum(segment.total_s for segment in config.commands)
    return total if total > 0 else 1.0


def simulate(
    config: DiagramConfig,
    duration_s: Optional[float] = None,
    progress: Optional[ProgressCallback] = None,
    chunk_s: float = 1.0,
    release_diagram: bool = True,
    visualization=None,
    realtime_rate: float = 0.0,
) -> SimulationResult:
    """Builds the diagram of ``config`` and simulates it to ``duration_s``.

    Args:
        duration_s: simulated time; default: the end of the operator's commands.
        progress: called after each chunk with (t, t_end, wall seconds so far).
        chunk_s: simulated seconds between progress calls.
        release_diagram: once the logs are copied out, let Python free the
            diagram (``DiagramHandles.release``: the result's ``handles``
            then keep the config, the controller model, q0 and the gains,
            not the systems). Without it every call leaks the whole diagram
            (~4 MB, drake#23930). False keeps the systems in ``handles``.
        visualization: a 3D view for ``build_diagram`` (``visualization.ArmView``).
        realtime_rate: the Simulator's target real-time rate (0: as fast as it can).
    """
    for name, value in (("duration_s", duration_s), ("chunk_s", chunk_s)):
        if value is None and name == "duration_s":
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or not 0 < value <= MAX_SIMULATED_S:
            raise ConfigError([f"{name}: {value!r} must be a number in (0, {MAX_SIMULATED_S:g}] s"])
    diagram, handles = build_diagram(config, visualization=visualization)
    simulator, stop, wall = run_diagram(diagram, handles, end_time(config, duration_s), progress=progress,
                                        chunk_s=chunk_s, realtime_rate=realtime_rate)
    context = simulator.get_context()
    completed, reason = stop is None, "" if stop is None else stop.message
    result = SimulationResult(
        config=config,
        handles=handles,
        signals=handles.logs(context),
        sim_time_s=context.get_time(),
        wall_time_s=wall,
        completed=completed,
        stop_reason=reason,
        stop=stop,
    )
    if visualization is not None:
        visualization.finish()  # the recording, while the visualizer still exists
    if release_diagram:
        if visualization is not None:
            visualization.detach()
        handles.release()
    return result


def run_diagram(diagram, handles: DiagramHandles, t_end: float, progress: Optional[ProgressCallback] = None,
                chunk_s: float = 1.0, realtime_rate: float = 0.0):
    """Simulates a built diagram from a new context to ``t_end``: (simulator, stop or None, wall s).

    The context (``simulator.get_context()``, holding the logs) is initialized
    by ``handles.initialize``; the stop is the RunawayMonitor's (computed from
    the context it stopped the run at), Ctrl-C's or a Drake error's, None for
    a run that reached ``t_end``.
    """
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    handles.initialize(diagram, context)
    monitor = handles.systems.get(MONITOR_NAME)
    simulator.Initialize()
    stop = None
    start = time.perf_counter()
    try:
        t = 0.0
        while t < t_end - 1e-12:
            t = min(t + chunk_s, t_end)
            status = simulator.AdvanceTo(t)
            if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                recorded = None if monitor is None else monitor.stop(context)
                stop = recorded if recorded is not None else RunStop(
                    "solver_failure", context.get_time(), message=status.FormatMessage())
                break
            if progress is not None:
                progress(t, t_end, time.perf_counter() - start)
    except KeyboardInterrupt:
        stop = interrupted_stop(context.get_time())
    except (RuntimeError, SystemExit) as error:
        # Drake's own failures: a diverged contact solve (RuntimeError), a
        # non-finite position reaching a model (its DRAKE_DEMAND: SystemExit).
        stop = solver_failure_stop(context.get_time(), error)
    return simulator, stop, time.perf_counter() - start


def end_effector_poses(handles: DiagramHandles, q_samples: np.ndarray):
    """(positions (n, 3), rotations (n, 3, 3)) of the end-effector in base coordinates.

    Uses the controller's model, which equals the plant's geometry (kinematic
    parameters are exact, Sec. 4.2 assumption 1).
    """
    positions = np.empty((len(q_samples), 3))
    rotations = np.empty((len(q_samples), 3, 3))
    for i, q in enumerate(q_samples):
        X = handles.controller_model.end_effector_pose(q)
        positions[i] = X.translation()
        rotations[i] = X.rotation().matrix()
    return positions, rotations


def tracking_errors(result: SimulationResult):
    """(t, translational error m, orientation error deg) against the commanded path.

    Translational error: distance between the end-effector and the commanded
    Cartesian path (the integral of the operator's command, `x_reference`).
    Orientation error: the angle of R_ref^T R (the single rotation between the
    commanded and the actual end-effector orientation), in degrees.
    """
    t, state = result.signals["joint_state"]
    _, x_ref = result.signals["x_reference"]
    n = min(len(t), len(x_ref))
    positions, rotations = end_effector_poses(result.handles, state[:n, :6])
    p_ref = x_ref[:n, 0:3]
    R_ref = x_ref[:n, 3:12].reshape(-1, 3, 3)
    translational = np.linalg.norm(positions - p_ref, axis=1)
    relative = np.einsum("nji,njk->nik", R_ref, rotations)
    cos_angle = np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return t[:n], translational, np.rad2deg(np.arccos(cos_angle))
