"""Sensor and model faults as scenario options (the ``faults:`` section).

Each fault is off unless its group is given; an enabled fault adds its own
named block to the diagram (``diagram/fault_wiring.py``), between the sensor
and the controllers, so the default diagram is unchanged. Random faults draw from
``numpy.random.default_rng([seed, k])`` (k fixed per block), reseeded at every
``Simulator.Initialize()``: a run is reproducible from its scenario file.

* ``encoder``: joint encoders (Sec. 2.2, item 1): quantisation, noise, bias
  of the measured positions the PID and the gravity model use.
* ``load_cells``: the screw load cells of joints 1-3 (Sec. 3.5.1): noise,
  bias, dropout; a lost cell is replaced (``fallback``) by the friction model
  of Table C.1 (the Sec. 3.7 fall-back, see ``LoadCellFallback``).
* ``base_sensors``: inclinometers and accelerometer (Sec. 3.3): noise, bias;
  and the rate gyros the model-based feed-forward reads (``gyro_*``; they
  act only with ``controller: model_based``); a lag of all of them
  (``lag_s``: they read the deck as it was lag_s ago).
* ``payload_model``: the controller's models of the payload (the gravity
  model of Eq. 3.2-3.4 and the model-based feed-forward's) have its mass
  wrong by a fraction and/or its COM offset; the plant keeps the true payload.
* ``link_model``: the same models have the mass and rotational inertia of
  links 1-6 wrong by a fraction each; the plant keeps the truth.
* ``wind``: a drag force of a gusty wind on the payload (Sec. 1.2.3).
* ``friction_drift``: the plant's friction magnitudes drift during the run
  (Sec. 1.2.1: temperature, wear, rain), a ramp of a scale factor (or a
  step: ``start_s == end_s``, e.g. 0 and 0 for a constant scale).

The magnitudes used in ``shipcrane faults`` are in ``data/faults.yaml``;
docs/model.md ("Sensor and model faults") explains them.
"""


import dataclasses
import math
from dataclasses import field
from typing import List, Optional

from shipcrane_drake.model.parameters import DATA_DIR, NUM_JOINTS

FAULTS_FILE = DATA_DIR / "faults.yaml"  # the faults and studies of ``shipcrane faults``

# name -> (unit, description) of the signals logged when a fault is enabled.
FAULT_SIGNALS = {
    "q_encoder": ("rad | m", "encoder reading the controllers use (with its faults)"),
    "load_cell_measured": ("N", "load-cell reading with its faults (before the fall-back)"),
    "load_cell_valid": ("0/1", "load cell healthy (0: lost and detected)"),
    "load_cell_used": ("N", "load-cell signal the torque loops use (after the fall-back)"),
    "base_tilt_measured": ("rad", "inclinometer reading with its faults [pitch, roll]"),
    "base_acceleration_measured": ("m/s^2", "accelerometer reading with its faults"),
    "base_angular_velocity_measured": ("rad/s", "rate-gyro reading with its faults (model-based feed-forward)"),
    "wind_force": ("N", "wind force on the payload, world coordinates"),
}


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _nonnegative(problems, where, name, value, unit):
    if not _number(value) or value < 0:
        problems.append(f"{where}.{name}: {value} must be a finite number >= 0 ({unit})")


def _vector(problems, where, name, values, size, unit):
    if values and (len(values) != size or not all(_number(v) for v in values)):
        problems.append(f"{where}.{name}: {values} must be empty or {size} finite numbers ({unit})")


@dataclasses.dataclass
class EncoderFault:
    """Joint encoders: q_read = Q(q + bias + noise), Q rounding to the resolution.

    Attributes:
        resolution_deg: quantum of the revolute joints (0: none).
        resolution_m: quantum of the prismatic joint 3 (0: none).
        noise_deg, noise_m: rms white noise before the quantiser, per sample.
        bias: 6 offsets, deg (m for joint 3); empty: none.
    """

    resolution_deg: float = 0.0
    resolution_m: float = 0.0
    noise_deg: float = 0.0
    noise_m: float = 0.0
    bias: List[float] = field(default_factory=list)

    def validate(self, where) -> list[str]:
        problems = []
        for name, unit in (("resolution_deg", "deg"), ("resolution_m", "m"), ("noise_deg", "deg"), ("noise_m", "m")):
            _nonnegative(problems, where, name, getattr(self, name), unit)
        _vector(problems, where, "bias", self.bias, NUM_JOINTS, "deg, m for joint 3")
        return problems


@dataclasses.dataclass
class LoadCellFault:
    """Load cells of joints 1-3: F_read = F + bias + noise; a lost cell reads 0.

    Attributes:
        noise_n: rms white noise, N per sample.
        bias_n: 3 offsets, N; empty: none.
        dropout_joints: joints (1, 2, 3) whose cell is lost at ``dropout_s``.
        dropout_s: [start, end] of the loss, s (end may be .inf).
        detection_delay_s: time until the loss is detected (valid -> 0).
        fallback: on detection, feed the torque loop the Table C.1 model's
            reading instead (Sec. 3.7 fall-back); off: it keeps the 0 N.
    """

    noise_n: float = 0.0
    bias_n: List[float] = field(default_factory=list)
    dropout_joints: List[int] = field(default_factory=list)
    dropout_s: List[float] = field(default_factory=lambda: [0.0, math.inf])
    detection_delay_s: float = 0.005
    fallback: bool = True

    def validate(self, where) -> list[str]:
        problems = []
        _nonnegative(problems, where, "noise_n", self.noise_n, "N")
        _vector(problems, where, "bias_n", self.bias_n, 3, "N")
        if any(j not in (1, 2, 3) for j in self.dropout_joints) or len(set(self.dropout_joints)) != len(self.dropout_joints):
            problems.append(f"{where}.dropout_joints: {self.dropout_joints} must be distinct joints among 1, 2, 3")
        pair = self.dropout_s
        if (len(pair) != 2 or not all(isinstance(v, (int, float)) for v in pair) or not _number(pair[0])
                or pair[0] < 0 or not pair[1] > pair[0]):
            problems.append(f"{where}.dropout_s: {pair} must be [start, end] with 0 <= start < end (s; end may be .inf)")
        _nonnegative(problems, where, "detection_delay_s", self.detection_delay_s, "s")
        if not isinstance(self.fallback, bool):
            problems.append(f"{where}.fallback: {self.fallback!r} must be true or false")
        return problems


MAX_SENSOR_LAG_S = 0.1  # ours: a deck sensor 100 ms late is a broken sensor, not a slow one


@dataclasses.dataclass
class BaseSensorFault:
    """Inclinometers [pitch, roll] and the base accelerometer: reading + bias + noise.

    Attributes:
        tilt_noise_deg: rms per sample, each inclinometer.
        tilt_bias_deg: [pitch, roll] offsets; empty: none.
        acceleration_noise_m_s2: rms per sample, each axis.
        acceleration_bias_m_s2: 3 offsets (base coordinates); empty: none.
        gyro_noise_deg_s: rms per sample of each rate gyro (base angular
            velocity, read by the model-based feed-forward only), deg/s.
        gyro_bias_deg_s: 3 gyro offsets (base coordinates), deg/s; empty: none.
        lag_s: every one of these sensors reads the deck as it was ``lag_s``
            ago (a delay line at the controller period T; rounded to a whole
            number of periods), s, in [0, MAX_SENSOR_LAG_S]; 0: none.
    """

    tilt_noise_deg: float = 0.0
    tilt_bias_deg: List[float] = field(default_factory=list)
    acceleration_noise_m_s2: float = 0.0
    acceleration_bias_m_s2: List[float] = field(default_factory=list)
    gyro_noise_deg_s: float = 0.0
    gyro_bias_deg_s: List[float] = field(default_factory=list)
    lag_s: float = 0.0

    def has_gyro_fault(self) -> bool:
        return self.gyro_noise_deg_s > 0 or any(v != 0 for v in self.gyro_bias_deg_s)

    def validate(self, where) -> list[str]:
        problems = []
        _nonnegative(problems, where, "tilt_noise_deg", self.tilt_noise_deg, "deg")
        _nonnegative(problems, where, "acceleration_noise_m_s2", self.acceleration_noise_m_s2, "m/s^2")
        _vector(problems, where, "tilt_bias_deg", self.tilt_bias_deg, 2, "deg")
        _vector(problems, where, "acceleration_bias_m_s2", self.acceleration_bias_m_s2, 3, "m/s^2")
        _nonnegative(problems, where, "gyro_noise_deg_s", self.gyro_noise_deg_s, "deg/s")
        _vector(problems, where, "gyro_bias_deg_s", self.gyro_bias_deg_s, 3, "deg/s")
        if not _number(self.lag_s) or not 0.0 <= self.lag_s <= MAX_SENSOR_LAG_S:
            problems.append(f"{where}.lag_s: {self.lag_s} must be in [0, {MAX_SENSOR_LAG_S:g}] (s)")
        return problems


MAX_COM_OFFSET_M = 2.0  # ours: a COM belief further off than this per axis is not an error of a held payload


@dataclasses.dataclass
class PayloadModelError:
    """The controller's payload: mass x (1 + mass_error), COM at the true one + com_offset_m.

    Both controller models that hold the payload's mass believe it: the
    gravity model (Eq. 3.2-3.4) and the model-based feed-forward's inverse
    dynamics (whose payload's rotational inertia about its COM is also
    x (1 + mass_error): the same body, denser or lighter).

    Attributes:
        mass_error: fraction, in [-1, 1] (0.1: the model's payload is 10 % heavier).
        com_offset_m: [x, y, z] of the model's payload COM from the true one,
            link-6 frame (Table A.3's frame), m; empty: the true COM.
    """

    mass_error: float = 0.0
    com_offset_m: List[float] = field(default_factory=list)

    def validate(self, where) -> list[str]:
        problems = []
        if not _number(self.mass_error) or not -1.0 <= self.mass_error <= 1.0:
            problems.append(f"{where}.mass_error: {self.mass_error} must be a fraction in [-1, 1] "
                            "(e.g. 0.1: 10 % heavier)")
        _vector(problems, where, "com_offset_m", self.com_offset_m, 3, "m, link-6 frame")
        if not problems and self.com_offset_m and max(abs(v) for v in self.com_offset_m) > MAX_COM_OFFSET_M:
            problems.append(f"{where}.com_offset_m: {self.com_offset_m} must be within +-{MAX_COM_OFFSET_M:g} m "
                            "per axis (m, link-6 frame)")
        return problems

    def changes_model(self) -> bool:
        """True if the controller's payload differs from the true one."""
        return self.mass_error != 0.0 or any(v != 0.0 for v in self.com_offset_m)


LINK_ERROR_RANGE = (-0.9, 1.0)  # ours: a link believed at least 10 % and at most twice its mass


@dataclasses.dataclass
class LinkModelError:
    """The controller's links 1-6: mass and rotational inertia (Table A.2) x (1 + inertia_error[i]).

    The COM of each link stays where Table A.2 puts it. Both controller
    models believe it, the gravity model (Eq. 3.2-3.4) and the model-based
    feed-forward; the plant keeps Table A.2.

    Attributes:
        inertia_error: 6 fractions, links 1-6, each in LINK_ERROR_RANGE
            (0.1: link 10 % heavier, its inertia too); empty: none.
    """

    inertia_error: List[float] = field(default_factory=list)

    def validate(self, where) -> list[str]:
        problems = []
        _vector(problems, where, "inertia_error", self.inertia_error, NUM_JOINTS, "fractions, links 1-6")
        low, high = LINK_ERROR_RANGE
        if not problems and not all(low <= v <= high for v in self.inertia_error):
            problems.append(f"{where}.inertia_error: {self.inertia_error} must be fractions in "
                            f"[{low:g}, {high:g}] (links 1-6; 0.1: 10 % heavier)")
        return problems

    def changes_model(self) -> bool:
        """True if the controller's links differ from Table A.2."""
        return any(v != 0.0 for v in self.inertia_error)


@dataclasses.dataclass
class WindFault:
    """Drag of a gusty horizontal wind on the payload, F = 1/2 rho Cd A |u| u.

    u = mean_speed + gust along ``direction_deg`` (from world +x towards +y);
    the gust is a first-order (Ornstein-Uhlenbeck) process with rms
    ``gust_std_m_s`` and correlation time ``gust_time_constant_s``, updated
    every ``update_period_s``. Applied at the payload's COM (link 6's origin
    without a payload).
    """

    mean_speed_m_s: float = 0.0
    gust_std_m_s: float = 0.0
    gust_time_constant_s: float = 3.0
    direction_deg: float = 90.0
    area_m2: float = 1.0
    drag_coefficient: float = 1.05
    air_density_kg_m3: float = 1.225
    update_period_s: float = 0.01

    def validate(self, where) -> list[str]:
        problems = []
        for name, unit in (("mean_speed_m_s", "m/s"), ("gust_std_m_s", "m/s"), ("area_m2", "m^2"),
                           ("drag_coefficient", "-"), ("air_density_kg_m3", "kg/m^3")):
            _nonnegative(problems, where, name, getattr(self, name), unit)
        for name in ("gust_time_constant_s", "update_period_s"):
            value = getattr(self, name)
            if not _number(value) or value <= 0:
                problems.append(f"{where}.{name}: {value} must be a finite number > 0 (s)")
        if not _number(self.direction_deg):
            problems.append(f"{where}.direction_deg: {self.direction_deg} must be a finite number (deg)")
        return problems


@dataclasses.dataclass
class FrictionDrift:
    """Plant friction magnitudes x s(t): 1 before start_s, a ramp to final_scale at end_s, then held.

    Scales Eq. 3.9 (joints 1-3) and Eq. 3.10 (joints 4-6) as a whole, i.e.
    alpha1-3 and sigma2-4 together; the controllers' models are not told.
    ``start_s == end_s`` is a step to final_scale at that time; 0 and 0 a
    constant scale from the first step (a friction-parameter error).
    """

    final_scale: float = 1.0
    start_s: float = 0.0
    end_s: float = 30.0

    def validate(self, where) -> list[str]:
        problems = []
        if not _number(self.final_scale) or not 0 < self.final_scale <= 10:
            problems.append(f"{where}.final_scale: {self.final_scale} must be in (0, 10]")
        if not (_number(self.start_s) and _number(self.end_s)) or self.start_s < 0 or self.end_s < self.start_s:
            problems.append(f"{where}.start_s, end_s: ({self.start_s}, {self.end_s}) must satisfy "
                            "0 <= start_s <= end_s (s; equal: a step)")
        return problems

    def scale(self, t: float) -> float:
        if t < self.start_s:
            return 1.0
        if t >= self.end_s:
            return self.final_scale
        return 1.0 + (self.final_scale - 1.0) * (t - self.start_s) / (self.end_s - self.start_s)


@dataclasses.dataclass
class FaultConfig:
    """The ``faults:`` section of a scenario (each group optional, off when absent)."""

    seed: int = 0
    encoder: Optional[EncoderFault] = None
    load_cells: Optional[LoadCellFault] = None
    base_sensors: Optional[BaseSensorFault] = None
    payload_model: Optional[PayloadModelError] = None
    link_model: Optional[LinkModelError] = None
    wind: Optional[WindFault] = None
    friction_drift: Optional[FrictionDrift] = None

    GROUPS = ("encoder", "load_cells", "base_sensors", "payload_model", "link_model", "wind", "friction_drift")

    def validate(self, where: str = "faults") -> list[str]:
        problems = []
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            problems.append(f"{where}.seed: {self.seed!r} must be an integer >= 0")
        for name in self.GROUPS:
            group = getattr(self, name)
            if group is not None:
                problems += group.validate(f"{where}.{name}")
        return problems

    def enabled(self) -> list[str]:
        return [name for name in self.GROUPS if getattr(self, name) is not None]
