"""Runaway stops: a run that diverges ends cleanly, saying when, where and why.

A ``RunawayMonitor`` block (systems/runaway_monitor.py) looks at the arm every
``check_period_s`` of simulated time (a periodic publish event: nothing runs
between checks) and requests termination of the simulation when

* a logged quantity is NaN or infinite (``non_finite``),
* a joint is beyond its Table A.1 range by more than a tolerance
  (``joint_limit``),
* an actuator is commanded beyond its limit (``torque_limit``; the limits
  are ours, ``data/actuator_limits.yaml``),
* a Friedland-Park estimate |a-hat| of joints 4-6 exceeds a bound
  (``estimator_windup``; by default the joint's actuator limit: an estimate
  the motor cannot deliver has wound up, e.g. against a contact, Sec. 3.7),
* the end-effector is farther than a bound from the commanded path
  (``tracking_error``) or a joint farther than a bound from its desired
  position (``joint_tracking_error``).

``simulate`` turns the termination into a :class:`RunStop` record, also for
Ctrl-C (``interrupted``) and for a Drake error during the step
(``solver_failure``), and returns what was logged up to then; ``run_study``
writes it to metrics.json as ``"stop"`` with ``"complete": false``.
"""


import dataclasses
import functools
import math
from dataclasses import field
from typing import List, Optional

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from shipcrane_drake.model.parameters import DATA_DIR, NUM_JOINTS

ACTUATOR_LIMITS_FILE = DATA_DIR / "actuator_limits.yaml"
EXIT_RUNAWAY = 3  # CLI exit code of a run stopped by a runaway check
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)

STOP_REASONS = (
    "non_finite",
    "joint_limit",
    "torque_limit",
    "estimator_windup",
    "tracking_error",
    "joint_tracking_error",
    "solver_failure",
    "interrupted",
)


@dataclasses.dataclass
class ActuatorLimits:
    """data/actuator_limits.yaml (our choices; see that file and docs/model.md)."""

    motor_torque_limits: List[float] = field(default_factory=list)
    tracking_error_limit_m: float = 0.0
    joint_error_limit_deg: float = 0.0
    joint_error_limit_m: float = 0.0
    joint_limit_tolerance_deg: float = 0.0
    joint_limit_tolerance_m: float = 0.0


@functools.lru_cache(maxsize=None)
def actuator_limits() -> ActuatorLimits:
    return yaml_load_typed(schema=ActuatorLimits, filename=str(ACTUATOR_LIMITS_FILE))


def _finite_positive(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


@dataclasses.dataclass
class RunawayLimits:
    """The runaway checks of a run (``DiagramConfig.runaway``).

    Every bound left at None (or an empty list) takes the value of
    ``data/actuator_limits.yaml``.

    Attributes:
        enabled: check at all (off: no monitor block in the diagram).
        check_period_s: simulated time between checks, s.
        motor_torque_limits: 6 limits on ``tau_motor`` (motor-shaft N m for
            joints 1-3, joint N m for 4-6).
        estimator_limits: 3 bounds on |a-hat| of joints 4-6, N m (default:
            their motor torque limits). Checked only with friction
            compensation on (off, the estimates are not applied).
        tracking_error_limit_m: end-effector distance from the commanded path.
        joint_error_limit_deg, joint_error_limit_m: |q_desired - q| of the
            revolute joints, of joint 3.
        joint_limit_tolerance_deg, joint_limit_tolerance_m: how far beyond
            its Table A.1 range a joint may go.
    """

    enabled: bool = True
    check_period_s: float = 0.02
    motor_torque_limits: List[float] = field(default_factory=list)
    estimator_limits: List[float] = field(default_factory=list)
    tracking_error_limit_m: Optional[float] = None
    joint_error_limit_deg: Optional[float] = None
    joint_error_limit_m: Optional[float] = None
    joint_limit_tolerance_deg: Optional[float] = None
    joint_limit_tolerance_m: Optional[float] = None

    def validate(self, where: str = "runaway") -> list[str]:
        problems = []
        if not isinstance(self.enabled, bool):
            problems.append(f"{where}.enabled: {self.enabled!r} must be true or false")
        if not _finite_positive(self.check_period_s) or self.check_period_s > 1.0:
            problems.append(f"{where}.check_period_s: {self.check_period_s} must be in (0, 1] s")
        for name, size in (("motor_torque_limits", NUM_JOINTS), ("estimator_limits", 3)):
            values = getattr(self, name)
            if values and (len(values) != size or not all(_finite_positive(v) for v in values)):
                problems.append(f"{where}.{name}: {values} must be empty (the defaults) or {size} numbers > 0")
        for name in ("tracking_error_limit_m", "joint_error_limit_deg", "joint_error_limit_m"):
            value = getattr(self, name)
            if value is not None and not (_finite_positive(value) or value == math.inf):
                problems.append(f"{name if not where else where + '.' + name}: {value} must be > 0 (.inf: no bound)")
        for name in ("joint_limit_tolerance_deg", "joint_limit_tolerance_m"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and not math.isnan(value)
                                          and value != -math.inf):
                problems.append(f"{where}.{name}: {value} must be a number (negative: stop before the limit)")
        return problems

    def resolved(self):
        """The bounds in SI units (rad, m), defaults filled in."""
        from shipcrane_drake.model.parameters import manipulator_parameters

        defaults = actuator_limits()
        prismatic = manipulator_parameters().is_prismatic()

        def pick(value, default):
            return default if value is None else value

        torque = np.asarray(self.motor_torque_limits or defaults.motor_torque_limits, dtype=float)
        estimator = np.asarray(self.estimator_limits or torque[3:6], dtype=float)
        joint_error = np.where(
            prismatic,
            pick(self.joint_error_limit_m, defaults.joint_error_limit_m),
            np.deg2rad(pick(self.joint_error_limit_deg, defaults.joint_error_limit_deg)),
        )
        tolerance = np.where(
            prismatic,
            pick(self.joint_limit_tolerance_m, defaults.joint_limit_tolerance_m),
            np.deg2rad(pick(self.joint_limit_tolerance_deg, defaults.joint_limit_tolerance_deg)),
        )
        return ResolvedLimits(
            motor_torque=torque,
            estimator=estimator,
            tracking_error_m=float(pick(self.tracking_error_limit_m, defaults.tracking_error_limit_m)),
            joint_error=joint_error,
            joint_limit_tolerance=tolerance,
        )


@dataclasses.dataclass
class ResolvedLimits:
    motor_torque: np.ndarray  # (6,)
    estimator: np.ndarray  # (3,) joints 4-6
    tracking_error_m: float
    joint_error: np.ndarray  # (6,) rad, m for joint 3
    joint_limit_tolerance: np.ndarray  # (6,) rad, m for joint 3


@dataclasses.dataclass
class RunStop:
    """Why a run ended before its end time.

    Attributes:
        reason: one of :data:`STOP_REASONS`.
        time_s: simulated time of the check that found it (the crossing was
            within one ``check_period_s`` before), or of the interruption.
        joint: the joint (1-6) concerned, None for the end-effector or none.
        signal: the logged signal checked (e.g. "tau_motor"), or "".
        value, limit, unit: the offending value and its bound (signed value;
            the bound is on its magnitude, or a range end for joint_limit).
        message: one human-readable line.
    """

    reason: str
    time_s: float
    joint: Optional[int] = None
    signal: str = ""
    value: Optional[float] = None
    limit: Optional[float] = None
    unit: str = ""
    message: str = ""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def where(self) -> str:
        if self.joint is not None:
            return f"joint {self.joint}"
        return "end-effector" if self.reason == "tracking_error" else (self.signal or "-")


def interrupted_stop(time_s: float) -> RunStop:
    return RunStop("interrupted", float(time_s), message=f"interrupted (Ctrl-C) at t = {time_s:.3f} s")


def solver_failure_stop(time_s: float, error: Exception) -> RunStop:
    text = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return RunStop(
        "solver_failure", float(time_s), signal="plant",
        message=f"the simulation failed at t = {time_s:.3f} s: {text}",
    )


def workspace_holding_torques(payload="heavy", tilt_deg: Optional[float] = None, samples: int = 20000,
                              seed: int = 0):
    """Largest |torque| (tau_motor units) holding ``payload`` still in the joint ranges.

    Seeded random poses within Table A.1's ranges, on a level base and on a
    base tilted by up to ``tilt_deg`` in pitch and roll (default: the larger
    of Table 4.6's roll and pitch amplitudes, 13 deg); gravity only (Eq. 3.2,
    3.4 without accelerations). Motor side for joints 1-3 (joint effort / N).
    """
    from shipcrane_drake.model.controller_model import ControllerModel
    from shipcrane_drake.model.parameters import friction_parameters, manipulator_parameters
    from shipcrane_drake.model.ship_frames import R_BW, thesis_ship_motion

    if tilt_deg is None:
        sea = thesis_ship_motion()
        tilt_deg = max(sea.roll_amplitude_deg, sea.pitch_amplitude_deg)
    params = manipulator_parameters()
    ratio = np.concatenate([friction_parameters().transmission.joint_ratio(), np.ones(3)])
    lower, upper = params.joint_lower_limits(), params.joint_upper_limits()
    model = ControllerModel(payload)
    g = np.array([0.0, 0.0, -params.gravity_m_s2])
    rng = np.random.default_rng(seed)
    largest = np.zeros(NUM_JOINTS)
    tilt_max = np.deg2rad(tilt_deg)
    for _ in range(samples):
        G = model.gravity_matrix(rng.uniform(lower, upper))
        tilted = R_BW(*(tilt_max * rng.uniform(-1.0, 1.0, 2))) @ g
        largest = np.maximum(largest, np.maximum(np.abs(G @ g), np.abs(G @ tilted)))
    return largest / ratio


def attach_runaway_monitor(builder, config, systems: dict, arm, controller_model):
    """Adds a RunawayMonitor to ``builder`` when ``config.runaway.enabled``.

    ``systems``: build_diagram's roles ("plant", "ik", "motor_mux",
    "estimator", optional "contact_schedule"). Returns the monitor or None.
    """
    limits = config.runaway
    if limits is None or not limits.enabled:
        return None
    from shipcrane_drake.model.parameters import manipulator_parameters
    from shipcrane_drake.systems.runaway_monitor import RunawayMonitor

    params = manipulator_parameters()
    schedule = systems.get("contact_schedule")
    monitor = RunawayMonitor(
        limits.resolved(),
        lower=params.joint_lower_limits(),
        upper=params.joint_upper_limits(),
        prismatic=params.is_prismatic(),
        controller_model=controller_model,
        check_period_s=limits.check_period_s,
        check_estimator=config.friction_compensation,
        in_contact=None if schedule is None else schedule.in_contact,
    )
    monitor.set_name("RunawayMonitor")
    builder.AddSystem(monitor)
    plant, ik = systems["plant"], systems["ik"]
    builder.Connect(plant.get_state_output_port(arm), monitor.GetInputPort("joint_state"))
    builder.Connect(ik.GetOutputPort("q_desired"), monitor.GetInputPort("q_desired"))
    builder.Connect(ik.GetOutputPort("x_reference"), monitor.GetInputPort("x_reference"))
    builder.Connect(systems["motor_mux"].get_output_port(0), monitor.GetInputPort("tau_motor"))
    builder.Connect(
        systems["estimator"].GetOutputPort("friction_magnitude"), monitor.GetInputPort("friction_magnitude"))
    return monitor
