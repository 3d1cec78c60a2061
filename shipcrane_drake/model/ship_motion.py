"""Ship motion of Sec. 4.3.5: a PD-driven deck under the arm and its base sensors.

The thesis (Garretson 2005, Sec. 4.3.5, Tables 4.6-4.7, Eq. 4.1-4.2) moves the
manipulator's base with sinusoidal roll and pitch about the base origin
(Fig. 4.12) and adds sinusoidal translational accelerations to the gravity
field. Drake has neither a prescribed-motion joint (drake#20496) nor a
per-context gravity (drake#17245), so this module moves the base for real:
a separate model instance ``ship`` whose deck is driven by PD-controlled
actuators along a prescribed trajectory (SAP solver), and reads the base's
sensors (inclinometers, accelerometers) back from the plant.

Contents
--------
- :class:`ShipMotionSpec`: sinusoids (yaml-friendly plain floats, zero = off);
  :func:`thesis_ship_motion` builds Tables 4.6-4.7; :meth:`ShipMotionSpec.validate`.
- Pure functions of time: :func:`roll_motion`, :func:`pitch_motion`,
  :func:`base_translation`, :func:`translational_field_term`,
  :func:`deck_positions` / ``_velocities`` / ``_accelerations`` (scalar or
  array t); :func:`deck_desired_state`, :func:`base_tilt`,
  :func:`base_acceleration_in_base`, :func:`gravity_in_base` (scalar t);
  :func:`R_WB` / :func:`R_BW`, :func:`tilt_from_rotation`,
  :func:`field_from_sensors`.
- :func:`add_ship_deck` -> :class:`ShipDeck` (the model), :class:`ShipMotionDriver`
  (the LeafSystem), :func:`connect_ship_motion` (wiring helper),
  :class:`FixedBaseSensors` (same sensor ports, constant, for a welded base).

Frames and conventions
----------------------
W is the world, which here is the *level ship frame* L: the inertial frame in
which the ship's mean position is at rest, z up, x longitudinal (surge), y
transverse (sway); there is no yaw (Sec. 3.3: "yaw motions are neglected").
B is the manipulator's base frame (DH frame 0 of ``add_manipulator``, z up),
welded with the identity to the deck body, whose origin is the centre of
rotation (Fig. 4.12).

Deck chain (parent -> child), all axes in the parent's frame::

    world -x-> surge -y-> sway -z-> heave -pitch about y-> pitch -roll about x-> deck

so the base origin is at p_WB = [x, y, z] and its orientation is
``R_WB = Ry(pitch) Rx(roll)`` (standard right-handed, active rotation
matrices; positive roll lifts the base's +y side, positive pitch lowers its +x
side). Gravity in base coordinates is therefore::

    g_B = R_BW g_W = Rx(roll)^T Ry(pitch)^T [0, 0, -g]
        = -g [-sin(pitch), cos(pitch) sin(roll), cos(pitch) cos(roll)]

This is Eq. 4.1's ``R_x(theta_roll) R_y(theta_pitch) [0, 0, -9.81]`` with the
thesis's R_x, R_y read as the *coordinate transformations* "that transform the
inertial gravity vector into the manipulator's base coordinates" (Sec. 4.3.5),
i.e. R_x(theta) = Rx(theta)^T; same product order, pitch applied first. (Read
as active matrices instead, Eq. 4.1 would describe the base at angles
(-roll, -pitch): for sinusoids this is only a 180 deg phase shift of both.)
The inclinometer output ``base_tilt`` is [pitch, roll] recovered from the
measured base orientation: pitch = atan2(-R_WB[2,0], hypot(R_WB[2,1], R_WB[2,2])),
roll = atan2(R_WB[2,1], R_WB[2,2]) (the direction of world z in base
coordinates, so it is what a perfect static inclinometer reads).

Translational motion. The spec's amplitudes are those of Eq. 4.1's term
``[0.078, 0.144, 0.354] A(t)``: the *field* added to gravity (Table 4.7 in g,
phases in Eq. 4.2 all zero). By d'Alembert the base origin's inertial
acceleration is minus that field::

    a_i(t) = -amplitude_g_i * g * sin(2 pi t / period_i + phase_i)

and the commanded position and velocity are the zero-mean integrals::

    p_i(t) = amplitude_g_i * g / w_i^2 * sin(w_i t + phase_i),
    v_i(t) = amplitude_g_i * g / w_i   * cos(w_i t + phase_i).

The heave amplitude of 0.354 g at 20.8 s is 0.354 * 9.81 / (2 pi / 20.8)^2 =
38 m of displacement (and 11.5 m/s): unphysical for a ship, harmless for the
model (the arm only feels the acceleration).

DEPARTURE from Eq. 4.1 (deliberate): these sinusoids are applied along the
axes of the level frame (surge/sway/heave, as a ship's motions are defined),
not along the rolling base axes. The accelerometers in the base, which
measure in base coordinates, therefore read ``R_BW a_W`` (function
:func:`base_acceleration_in_base`): at 13 deg roll the vertical 0.354 g leaks
up to 0.354 g sin(13 deg) = 0.08 g into the base's y axis. Applying the
thesis's sinusoids exactly in base coordinates would need
``a_W = R_WB a_B``, whose mean is not zero with the thesis's phases (roll and
heave in phase give a steady 0.04 g sideways), so the deck would drift without
bound. The field a compensator sees, ``gravity_in_base`` (Eq. 3.4), is built
from the measured signals either way, so compensation is unaffected; the size
and period of every disturbance are the thesis's.

Sensor outputs of :class:`ShipMotionDriver` (measured from the plant, not the
commanded values):

- ``base_tilt`` (2): [pitch, roll], rad, as above.
- ``base_acceleration`` (3): the inertial translational acceleration of the
  base origin, expressed in base coordinates, m/s^2, gravity excluded (what
  Sec. 3.3 calls "the translational acceleration experienced due to the ship
  motions"). NOT the specific force a real accelerometer reads (that is
  ``base_acceleration - g_B``).
- ``gravity_in_base`` (3): Eq. 3.4's field for the compensator,
  ``R(pitch, roll) g + a_ship`` with R = Rx(roll)^T Ry(pitch)^T built from the
  measured tilt and ``a_ship = -base_acceleration`` (d'Alembert; Eq. 4.1's
  sign: the thesis adds the translational term to the field). At rest it is
  [0, 0, -g]. The compensator's holding torque is then ``-G'(q) gravity_in_base``
  with G' from a fixed-base model whose gravity is this field.

The plant's ``body_poses`` and ``body_spatial_accelerations`` outputs are sampled
for a discrete plant (they depend on its state only), so the driver's sensor
outputs close no algebraic loop; the desired-state output depends on time only.
Measured here (heavy payload at pose A, thesis motion, h = 1 ms, default
gains): the sampled acceleration the plant reports at t_n is the deck's
acceleration at t_n - h, to 2e-7 m/s^2 (one step of sensor latency: an error of
at most w h = 3e-4 of the amplitude at 20.8 s); the tilt has no lag (the
desired state is fed one step ahead) and tracks to 5e-7 rad.
"""


import dataclasses
import math
from typing import List, Optional, Sequence

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    JointActuator,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    ConstantVectorSource,
    MatrixGain,
    Multiplexer,
    PassThrough,
    Sine,
)

from shipcrane_drake.errors import ShipMotionError
from shipcrane_drake.model.parameters import manipulator_parameters, ship_motion_parameters

# --------------------------------------------------------------------------
# Specification
# --------------------------------------------------------------------------
ROTATION_NAMES = ("pitch", "roll")
TRANSLATION_NAMES = ("surge", "sway", "heave")  # level-frame x, y, z
# The tilt parametrisation R_WB = Ry(pitch) Rx(roll) is singular at 90 deg pitch.
MAX_TILT_AMPLITUDE_DEG = 60.0


@dataclasses.dataclass
class ShipMotionSpec:
    """Sinusoidal ship motions; every field defaults to zero (= no motion).

    Rotations (Table 4.6): ``theta(t) = amplitude * sin(2 pi t / period + phase)``,
    the physical deck angles (see the module docstring for axes and signs).

    Translations (Table 4.7, Eq. 4.1-4.2): amplitudes in g of the term Eq. 4.1
    ADDS to the gravity field; the base origin's inertial acceleration along
    the level-frame axis is ``-amplitude * g * sin(2 pi t / period + phase)``
    (surge x, sway y, heave z).

    A component with zero amplitude is off and its period may be zero.
    Phases are in degrees.
    """

    pitch_amplitude_deg: float = 0.0
    pitch_period_s: float = 0.0
    pitch_phase_deg: float = 0.0
    roll_amplitude_deg: float = 0.0
    roll_period_s: float = 0.0
    roll_phase_deg: float = 0.0
    surge_amplitude_g: float = 0.0
    surge_period_s: float = 0.0
    surge_phase_deg: float = 0.0
    sway_amplitude_g: float = 0.0
    sway_period_s: float = 0.0
    sway_phase_deg: float = 0.0
    heave_amplitude_g: float = 0.0
    heave_period_s: float = 0.0
    heave_phase_deg: float = 0.0

    def validate(self, prefix: str = "ship_motion") -> "ShipMotionSpec":
        """Raises ShipMotionError naming the first bad field; returns self."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ShipMotionError(
                    f"{prefix}.{f.name}: {value!r} must be a number"
                )
            if not math.isfinite(value):
                raise ShipMotionError(f"{prefix}.{f.name}: {value!r} must be finite")
        for name in ROTATION_NAMES + TRANSLATION_NAMES:
            unit = "deg" if name in ROTATION_NAMES else "g"
            amp = getattr(self, f"{name}_amplitude_{unit}")
            period = getattr(self, f"{name}_period_s")
            if amp < 0:
                raise ShipMotionError(
                    f"{prefix}.{name}_amplitude_{unit}: {amp} must be >= 0 "
                    f"(use {name}_phase_deg = 180 to flip the sign)"
                )
            if period < 0:
                raise ShipMotionError(f"{prefix}.{name}_period_s: {period} must be > 0")
            if amp > 0 and period == 0:
                raise ShipMotionError(
                    f"{prefix}.{name}_period_s: must be > 0 when "
                    f"{name}_amplitude_{unit} is {amp}"
                )
            if unit == "deg" and amp >= MAX_TILT_AMPLITUDE_DEG:
                raise ShipMotionError(
                    f"{prefix}.{name}_amplitude_deg: {amp} must be below "
                    f"{MAX_TILT_AMPLITUDE_DEG:g} deg"
                )
        return self

    def is_zero(self) -> bool:
        """True when every amplitude is zero (the base does not move)."""
        return all(
            getattr(self, f"{n}_amplitude_{'deg' if n in ROTATION_NAMES else 'g'}") == 0
            for n in ROTATION_NAMES + TRANSLATION_NAMES
        )


def thesis_ship_motion() -> ShipMotionSpec:
    """Tables 4.6-4.7 with Eq. 4.2's zero phases."""
    p = ship_motion_parameters()
    return ShipMotionSpec(
        pitch_amplitude_deg=p.pitch_amplitude_deg,
        pitch_period_s=p.pitch_period_s,
        roll_amplitude_deg=p.roll_amplitude_deg,
        roll_period_s=p.roll_period_s,
        surge_amplitude_g=p.longitudinal_amplitude_g,
        surge_period_s=p.acceleration_period_s,
        sway_amplitude_g=p.transverse_amplitude_g,
        sway_period_s=p.acceleration_period_s,
        heave_amplitude_g=p.vertical_amplitude_g,
        heave_period_s=p.acceleration_period_s,
    ).validate()


def _gravity() -> float:
    return manipulator_parameters().gravity_m_s2


# --------------------------------------------------------------------------
# Pure functions of time
# --------------------------------------------------------------------------
def _sinusoid(amplitude: float, period: float, phase_rad: float, t):
    """(x, x', x'') of amplitude * sin(2 pi t / period + phase); zero when off."""
    t = np.asarray(t, dtype=float)
    if amplitude == 0.0 or period == 0.0:
        z = np.zeros_like(t)
        return z, z.copy(), z.copy()
    w = 2.0 * np.pi / period
    s = np.sin(w * t + phase_rad)
    c = np.cos(w * t + phase_rad)
    return amplitude * s, amplitude * w * c, -amplitude * w * w * s


def pitch_motion(spec: ShipMotionSpec, t):
    """(pitch rad, rate rad/s, acceleration rad/s^2) of the deck at time t."""
    return _sinusoid(
        math.radians(spec.pitch_amplitude_deg),
        spec.pitch_period_s,
        math.radians(spec.pitch_phase_deg),
        t,
    )


def roll_motion(spec: ShipMotionSpec, t):
    """(roll rad, rate rad/s, acceleration rad/s^2) of the deck at time t."""
    return _sinusoid(
        math.radians(spec.roll_amplitude_deg),
        spec.roll_period_s,
        math.radians(spec.roll_phase_deg),
        t,
    )


def base_translation(spec: ShipMotionSpec, t):
    """(p_W, v_W, a_W) of the base origin in the level frame, each shape (3, ...).

    a_W = -amplitude_g * g * sin(w t + phase) per axis (d'Alembert on Eq. 4.1's
    field term), p_W and v_W its zero-mean integrals.
    """
    g = _gravity()
    rows = []
    for name in TRANSLATION_NAMES:
        amp = getattr(spec, f"{name}_amplitude_g")
        period = getattr(spec, f"{name}_period_s")
        phase = math.radians(getattr(spec, f"{name}_phase_deg"))
        # Position of the sinusoid whose acceleration is -amp*g*sin: +amp*g/w^2 sin.
        if amp == 0.0 or period == 0.0:
            rows.append(_sinusoid(0.0, 0.0, 0.0, t))
        else:
            w = 2.0 * np.pi / period
            rows.append(_sinusoid(amp * g / (w * w), period, phase, t))
    p = np.array([r[0] for r in rows])
    v = np.array([r[1] for r in rows])
    a = np.array([r[2] for r in rows])
    return p, v, a


def translational_field_term(spec: ShipMotionSpec, t) -> np.ndarray:
    """Eq. 4.1's added term [0.078, 0.144, 0.354] A(t) (level axes), m/s^2: -a_W."""
    return -base_translation(spec, t)[2]


# Deck joint order (= actuator order = desired-state order).
DECK_JOINT_NAMES = ("ship_surge_x", "ship_sway_y", "ship_heave_z", "ship_pitch", "ship_roll")


def deck_positions(spec: ShipMotionSpec, t) -> np.ndarray:
    """The deck joints' commanded positions [x, y, z, pitch, roll] (m, rad)."""
    p, _, _ = base_translation(spec, t)
    return np.concatenate([p, [pitch_motion(spec, t)[0]], [roll_motion(spec, t)[0]]])


def deck_velocities(spec: ShipMotionSpec, t) -> np.ndarray:
    _, v, _ = base_translation(spec, t)
    return np.concatenate([v, [pitch_motion(spec, t)[1]], [roll_motion(spec, t)[1]]])


def deck_accelerations(spec: ShipMotionSpec, t) -> np.ndarray:
    _, _, a = base_translation(spec, t)
    return np.concatenate([a, [pitch_motion(spec, t)[2]], [roll_motion(spec, t)[2]]])


def _deck_sinusoids(spec: ShipMotionSpec):
    """Per deck joint: (position amplitude, w rad/s, phase rad); zero when off."""
    g = _gravity()
    amp, w, phase = np.zeros(5), np.zeros(5), np.zeros(5)
    for i, name in enumerate(TRANSLATION_NAMES + ROTATION_NAMES):
        rot = name in ROTATION_NAMES
        a = getattr(spec, f"{name}_amplitude_{'deg' if rot else 'g'}")
        period = getattr(spec, f"{name}_period_s")
        if a == 0.0 or period == 0.0:
            continue
        w[i] = 2.0 * np.pi / period
        amp[i] = math.radians(a) if rot else a * g / (w[i] * w[i])
        phase[i] = math.radians(getattr(spec, f"{name}_phase_deg"))
    return amp, w, phase


def deck_desired_state(spec: ShipMotionSpec, t: float) -> np.ndarray:
    """[q; v] of the deck joints at time t (scalar t), in DECK_JOINT_NAMES order."""
    return np.concatenate([deck_positions(spec, t), deck_velocities(spec, t)])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def R_WB(pitch: float, roll: float) -> np.ndarray:
    """Orientation of the base in the level frame: Ry(pitch) Rx(roll)."""
    return _ry(pitch) @ _rx(roll)


def R_BW(pitch: float, roll: float) -> np.ndarray:
    """Eq. 3.3's R(theta_pitch, theta_roll): level-frame vectors to base coordinates."""
    return R_WB(pitch, roll).T


def tilt_from_rotation(R_WB_: np.ndarray) -> np.ndarray:
    """[pitch, roll] (rad) that an ideal inclinometer reads for orientation R_WB."""
    zx, zy, zz = R_WB_[2, 0], R_WB_[2, 1], R_WB_[2, 2]
    return np.array([math.atan2(-zx, math.hypot(zy, zz)), math.atan2(zy, zz)])


def base_tilt(spec: ShipMotionSpec, t: float) -> np.ndarray:
    """Commanded [pitch, roll] at time t (scalar)."""
    return np.array([float(pitch_motion(spec, t)[0]), float(roll_motion(spec, t)[0])])


def base_acceleration_in_base(spec: ShipMotionSpec, t: float) -> np.ndarray:
    """Commanded base-origin acceleration in base coordinates, R_BW a_W (scalar t)."""
    pitch, roll = base_tilt(spec, t)
    return R_BW(pitch, roll) @ base_translation(spec, t)[2]


def gravity_in_base(spec: ShipMotionSpec, t: float) -> np.ndarray:
    """Commanded Eq. 3.4 field R(pitch, roll) g + a_ship, a_ship = -a_B (scalar t)."""
    pitch, roll = base_tilt(spec, t)
    g_W = np.array([0.0, 0.0, -_gravity()])
    return R_BW(pitch, roll) @ g_W - base_acceleration_in_base(spec, t)


def field_from_sensors(tilt: Sequence[float], base_acceleration: Sequence[float]) -> np.ndarray:
    """Eq. 3.4's R(pitch, roll) g - base_acceleration from measured signals."""
    pitch, roll = float(tilt[0]), float(tilt[1])
    g_W = np.array([0.0, 0.0, -_gravity()])
    return R_BW(pitch, roll) @ g_W - np.asarray(base_acceleration, dtype=float)


# --------------------------------------------------------------------------
# The deck model
# --------------------------------------------------------------------------
SHIP_MODEL_NAME = "ship"
DECK_BODY_NAMES = ("ship_surge", "ship_sway", "ship_heave", "ship_pitch_body", "deck")
# Each deck body: a 1 t block (not a thesis number: the deck is a device to
# impose the motion), comparable to the 0.75 t arm and its 1.36 t payload so
# that neither dominates the deck joints' inertia.
DECK_BODY_MASS_KG = 1000.0
DECK_BODY_RADIUS_OF_GYRATION_M = 1.0
# Upper bounds of what the deck carries, for the PD gains: the whole chain
# (5 deck bodies + arm + largest payload) and, for the rotations, its inertia
# about the base origin with everything at REACH_BOUND_M.
REACH_BOUND_M = 5.0
# PD design: natural frequency and damping of each deck joint with the bound
# above. 200 Hz at a 1 ms step is far beyond the 0.05-0.1 Hz ship motions (the
# quasi-static tracking error is a/wn^2, 6e-7 m per m/s^2) and SAP treats the
# PD terms implicitly, so wn*h > 1 is stable.
DECK_NATURAL_FREQUENCY_HZ = 200.0
DECK_DAMPING_RATIO = 1.0


@dataclasses.dataclass
class DeckGains:
    translational_kp_N_per_m: float
    translational_kd_N_s_per_m: float
    rotational_kp_N_m_per_rad: float
    rotational_kd_N_m_s_per_rad: float
    carried_mass_kg: float
    carried_inertia_kg_m2: float


def default_deck_gains(
    natural_frequency_hz: float = DECK_NATURAL_FREQUENCY_HZ,
    damping_ratio: float = DECK_DAMPING_RATIO,
) -> DeckGains:
    """Kp = M wn^2, Kd = 2 zeta wn M with the carried-mass bounds above."""
    params = manipulator_parameters()
    arm_mass = sum(row.mass_kg for row in params.links.rows)
    mass = len(DECK_BODY_NAMES) * DECK_BODY_MASS_KG + arm_mass + params.max_payload_kg()
    inertia = (
        len(DECK_BODY_NAMES) * DECK_BODY_MASS_KG * DECK_BODY_RADIUS_OF_GYRATION_M**2
        + (arm_mass + params.max_payload_kg()) * REACH_BOUND_M**2
    )
    wn = 2.0 * math.pi * natural_frequency_hz
    return DeckGains(
        translational_kp_N_per_m=mass * wn * wn,
        translational_kd_N_s_per_m=2.0 * damping_ratio * wn * mass,
        rotational_kp_N_m_per_rad=inertia * wn * wn,
        rotational_kd_N_m_s_per_rad=2.0 * damping_ratio * wn * inertia,
        carried_mass_kg=mass,
        carried_inertia_kg_m2=inertia,
    )


@dataclasses.dataclass
class ShipDeck:
    """What :func:`add_ship_deck` added."""

    model_instance: ModelInstanceIndex
    base_frame: object  # Frame: weld the arm's ``base`` here (identity = rotation centre)
    deck_body: RigidBody
    joints: List[object]  # [surge x, sway y, heave z, pitch, roll]
    actuators: List[JointActuator]
    gains: DeckGains

    @property
    def base_body_index(self) -> BodyIndex:
        return self.deck_body.index()

    def set_state(self, plant: MultibodyPlant, plant_context, spec: ShipMotionSpec, t: float = 0.0):
        """Sets the deck joints to the commanded positions and velocities at t."""
        q = deck_positions(spec, t)
        v = deck_velocities(spec, t)
        for joint, qi, vi in zip(self.joints, q, v):
            if isinstance(joint, PrismaticJoint):
                joint.set_translation(plant_context, qi)
                joint.set_translation_rate(plant_context, vi)
            else:
                joint.set_angle(plant_context, qi)
                joint.set_angular_rate(plant_context, vi)

    def weight_feedforward(self, plant: MultibodyPlant) -> np.ndarray:
        """Actuation feed-forward [0, 0, W, 0, 0]: the weight the heave joint carries.

        W = -g_z * (default mass of every body outboard of the heave joint: the
        deck bodies, the arm and its payload). Fed to the ship's actuation
        input it removes the static sag (W / Kp) of the heave PD, and with it a
        start-up transient of the measured acceleration. Needs a finalized plant.
        """
        heave = self.joints[2]
        bodies = plant.GetBodiesKinematicallyAffectedBy([heave.index()])
        mass = sum(plant.get_body(b).default_mass() for b in bodies)
        g_z = plant.gravity_field().gravity_vector()[2]
        u = np.zeros(len(self.joints))
        u[2] = -g_z * mass
        return u

    def joint_positions(self, plant: MultibodyPlant, plant_context) -> np.ndarray:
        return np.array([j.GetOnePosition(plant_context) for j in self.joints])

    def joint_velocities(self, plant: MultibodyPlant, plant_context) -> np.ndarray:
        return np.array([j.GetOneVelocity(plant_context) for j in self.joints])


# The deck's look in the viewer (visual only, no collision; the thesis gives
# no ship): a steel deck plate under the arm's pedestal (whose foot is 0.7 m
# below the base frame, urdf_generator), bulwarks along both sides and a hatch
# cover ahead of the arm, so the motion of Table 4.7 reads as a ship's.
DECK_TOP_Z_M = -0.7
DECK_SIZE_M = (9.0, 6.0, 0.15)
DECK_VISUALS = (
    # name, size (m), centre in the deck frame (m), rgba
    ("deck_plate", DECK_SIZE_M, (1.5, 0.0, DECK_TOP_Z_M - DECK_SIZE_M[2] / 2), (0.42, 0.44, 0.48, 1.0)),
    ("bulwark_port", (9.0, 0.1, 0.8), (1.5, 3.0, DECK_TOP_Z_M + 0.4), (0.70, 0.20, 0.15, 1.0)),
    ("bulwark_starboard", (9.0, 0.1, 0.8), (1.5, -3.0, DECK_TOP_Z_M + 0.4), (0.70, 0.20, 0.15, 1.0)),
    ("hatch_cover", (2.0, 3.0, 0.3), (4.5, 0.0, DECK_TOP_Z_M + 0.15), (0.25, 0.35, 0.55, 1.0)),
)


def _register_deck_visuals(plant: MultibodyPlant, deck) -> None:
    for name, size, centre, rgba in DECK_VISUALS:
        plant.RegisterVisualGeometry(deck, RigidTransform(list(centre)), Box(*size), name, np.array(rgba))


def add_ship_deck(
    plant: MultibodyPlant,
    *,
    gains: Optional[DeckGains] = None,
    model_name: str = SHIP_MODEL_NAME,
) -> ShipDeck:
    """Adds the PD-driven deck (model instance ``ship``) to an unfinalized plant.

    Chain: world -prismatic x-> -prismatic y-> -prismatic z-> -revolute pitch
    (about y)-> -revolute roll (about x)-> ``deck``; the deck frame is the base
    origin and centre of rotation. One actuator per joint, with PD gains
    ``gains`` (default :func:`default_deck_gains`), so the plant must be
    discrete and use SAP; this function sets the SAP approximation (TAMSI
    silently ignores PD gains and the deck falls).

    Feed :class:`ShipMotionDriver`'s ``deck_desired_state`` to
    ``plant.get_desired_state_input_port(deck.model_instance)`` and set the
    initial deck state with :meth:`ShipDeck.set_state` (:func:`connect_ship_motion`
    does the wiring). The ship's actuation input is a feed-forward added to the
    PD terms; unconnected it is zero, and the heave joint then sags by W / Kp
    (~5 um with the default gains), which shows as a ~20 ms start-up transient
    of the measured acceleration; ``connect_ship_motion`` feeds the weight.
    """
    from pydrake.multibody.plant import DiscreteContactApproximation

    if not plant.time_step() > 0:
        raise ValueError(
            "add_ship_deck: the plant must be discrete (time_step > 0): the deck is "
            "driven by PD-controlled actuators, which need the SAP solver"
        )
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    gains = gains or default_deck_gains()
    instance = plant.AddModelInstance(model_name)
    inertia = SpatialInertia(
        DECK_BODY_MASS_KG,
        np.zeros(3),
        UnitInertia.SolidSphere(DECK_BODY_RADIUS_OF_GYRATION_M * math.sqrt(2.5)),
    )
    bodies = [plant.AddRigidBody(name, instance, inertia) for name in DECK_BODY_NAMES]
    parents = [plant.world_frame()] + [b.body_frame() for b in bodies[:-1]]
    children = [b.body_frame() for b in bodies]
    axes = np.eye(3)
    joints = []
    for i in range(3):
        joints.append(
            plant.AddJoint(
                PrismaticJoint(DECK_JOINT_NAMES[i], parents[i], children[i], axes[i])
            )
        )
    joints.append(plant.AddJoint(RevoluteJoint(DECK_JOINT_NAMES[3], parents[3], children[3], axes[1])))
    joints.append(plant.AddJoint(RevoluteJoint(DECK_JOINT_NAMES[4], parents[4], children[4], axes[0])))
    actuators = []
    for i, joint in enumerate(joints):
        actuator = plant.AddJointActuator(f"{joint.name()}_drive", joint)
        if i < 3:
            kp, kd = gains.translational_kp_N_per_m, gains.translational_kd_N_s_per_m
        else:
            kp, kd = gains.rotational_kp_N_m_per_rad, gains.rotational_kd_N_m_s_per_rad
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
        actuators.append(actuator)
    deck = bodies[-1]
    if plant.geometry_source_is_registered():
        _register_deck_visuals(plant, deck)
    return ShipDeck(
        model_instance=instance,
        base_frame=deck.body_frame(),
        deck_body=deck,
        joints=joints,
        actuators=actuators,
        gains=gains,
    )


# --------------------------------------------------------------------------
# Systems
# --------------------------------------------------------------------------
class ShipMotionDriver(Diagram):
    """Commands the deck and reads the base's sensors back from the plant.

    A small diagram, so that what runs every step is C++ where it can be:

    * ``deck_command`` (Drake ``Sine``, C++) and a ``Multiplexer``: the
      deck's desired [q; v] at t + h, q_i = A_i sin(w_i (t + h) + phi_i). The
      discrete plant's step from t_n reaches q(t_{n+1}), which removes the
      one-step lag.
    * ``inclinometers`` (``MatrixGain``, C++): the tilt is the deck's pitch
      and roll joint angles (R_WB = Ry(pitch) Rx(roll), the chain of
      :func:`add_ship_deck`), the reading of an ideal inclinometer.
    * ``accelerometers`` (:class:`BaseAccelerometers`, Python): the base
      origin's acceleration in base coordinates and Eq. 3.4's field.

    Args:
        spec: the motion (validated here).
        period_s: the plant's time step h.

    Input ports (vector, from the plant; sampled for a discrete plant):
        ``deck_state`` (10): the ship instance's [q; v]
            (``plant.get_state_output_port(deck.model_instance)``), in
            DECK_JOINT_NAMES order, m and rad.
        ``deck_acceleration`` (5): its generalized accelerations
            (``plant.get_generalized_acceleration_output_port(...)``).

    Output ports:
        ``deck_desired_state`` (10): depends on time only.
        ``base_tilt`` (2): measured [pitch, roll], rad.
        ``base_acceleration`` (3): measured base-origin acceleration, base
            coordinates, m/s^2, gravity excluded.
        ``gravity_in_base`` (3): Eq. 3.4's R(pitch, roll) g + a_ship, a_ship =
            -base_acceleration, from the measured tilt and acceleration.
    """

    def __init__(self, spec: ShipMotionSpec, period_s: float):
        super().__init__()
        if not (isinstance(period_s, (int, float)) and math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"ShipMotionDriver.period_s: {period_s!r} must be > 0")
        self._spec = dataclasses.replace(spec).validate()
        n = len(DECK_JOINT_NAMES)
        amp, w, phase = _deck_sinusoids(self._spec)
        builder = DiagramBuilder()
        command = builder.AddNamedSystem(
            "deck_command", Sine(amp, w, phase + w * float(period_s), is_time_based=True)
        )
        desired = builder.AddNamedSystem("deck_desired_state", Multiplexer([n, n]))
        builder.Connect(command.get_output_port(0), desired.get_input_port(0))
        builder.Connect(command.get_output_port(1), desired.get_input_port(1))
        select_tilt = np.zeros((2, 2 * n))
        select_tilt[0, 3] = 1.0  # pitch
        select_tilt[1, 4] = 1.0  # roll
        inclinometers = builder.AddNamedSystem("inclinometers", MatrixGain(select_tilt))
        accelerometers = builder.AddNamedSystem("accelerometers", BaseAccelerometers())
        state_in = builder.AddNamedSystem("deck_state", PassThrough(2 * n))
        builder.Connect(state_in.get_output_port(), inclinometers.get_input_port())
        builder.Connect(state_in.get_output_port(), accelerometers.GetInputPort("deck_state"))
        builder.ExportInput(state_in.get_input_port(), "deck_state")
        builder.ExportInput(accelerometers.GetInputPort("deck_acceleration"), "deck_acceleration")
        builder.ExportOutput(desired.get_output_port(), "deck_desired_state")
        builder.ExportOutput(inclinometers.get_output_port(), "base_tilt")
        builder.ExportOutput(accelerometers.GetOutputPort("base_acceleration"), "base_acceleration")
        builder.ExportOutput(accelerometers.GetOutputPort("gravity_in_base"), "gravity_in_base")
        builder.BuildInto(self)

    @property
    def spec(self) -> ShipMotionSpec:
        return self._spec


class BaseAccelerometers(LeafSystem):
    """Base-origin acceleration in base coordinates, and Eq. 3.4's field.

    The deck chain of :func:`add_ship_deck` puts the base origin at the end
    of the three prismatic joints (the revolute joints turn about it), so its
    acceleration in the level frame is the prismatic joints' accelerations
    a_W; in base coordinates a_B = R_BW a_W, R_WB = Ry(pitch) Rx(roll) from
    the deck's joint angles. Gravity excluded (the accelerometer of Sec. 3.3
    as the thesis uses it, not a specific-force reading).

    Input ports:
        ``deck_state`` (10): the ship instance's [q; v], m and rad.
        ``deck_acceleration`` (5): its generalized accelerations.
    Output ports:
        ``base_acceleration`` (3): a_B, m/s^2.
        ``gravity_in_base`` (3): R(pitch, roll) g - a_B, m/s^2 (Eq. 3.4).
    """

    def __init__(self):
        super().__init__()
        n = len(DECK_JOINT_NAMES)
        self._g = _gravity()
        self._state = self.DeclareVectorInputPort("deck_state", 2 * n)
        self._accel = self.DeclareVectorInputPort("deck_acceleration", n)
        # Separate calculations: the feed-forward pulls base_acceleration every
        # step, gravity_in_base is for whoever wants Eq. 3.4's field itself.
        self.DeclareVectorOutputPort(
            "base_acceleration", 3,
            lambda context, output: output.SetFromVector(self._base_acceleration(context)),
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self.DeclareVectorOutputPort(
            "gravity_in_base", 3, self._calc_field,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    def _base_acceleration(self, context) -> np.ndarray:
        """a_B = R_BW a_W = Rx(roll)^T Ry(pitch)^T a_W, written out (it runs every step)."""
        q = self._state.Eval(context)
        pitch, roll = float(q[3]), float(q[4])
        ax, ay, az = self._accel.Eval(context)[:3].tolist()
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        bx, bz = cp * ax - sp * az, sp * ax + cp * az
        return np.array([bx, cr * ay + sr * bz, cr * bz - sr * ay])

    def _calc_field(self, context, output) -> None:
        q = self._state.Eval(context)
        pitch, roll = float(q[3]), float(q[4])
        # R(pitch, roll) g = Rx(roll)^T Ry(pitch)^T [0, 0, -g].
        cp = math.cos(pitch)
        g_B = -self._g * np.array([-math.sin(pitch), cp * math.sin(roll), cp * math.cos(roll)])
        output.SetFromVector(g_B - self._base_acceleration(context))


class FixedBaseSensors(LeafSystem):
    """The sensor ports of :class:`ShipMotionDriver` for a base welded to the world.

    ``base_tilt`` = 0, ``base_acceleration`` = 0, ``gravity_in_base`` = [0, 0, -g].
    No inputs. Use when the scenario has no ship motion (no deck is added).
    """

    def __init__(self):
        super().__init__()
        field = np.array([0.0, 0.0, -_gravity()])
        self.DeclareVectorOutputPort(
            "base_tilt", 2, lambda c, o: o.SetFromVector(np.zeros(2)),
            prerequisites_of_calc={self.nothing_ticket()},
        )
        self.DeclareVectorOutputPort(
            "base_acceleration", 3, lambda c, o: o.SetFromVector(np.zeros(3)),
            prerequisites_of_calc={self.nothing_ticket()},
        )
        self.DeclareVectorOutputPort(
            "gravity_in_base", 3, lambda c, o: o.SetFromVector(field),
            prerequisites_of_calc={self.nothing_ticket()},
        )


def connect_ship_motion(
    builder,
    plant: MultibodyPlant,
    deck: ShipDeck,
    spec: ShipMotionSpec,
    *,
    name: str = "ship_motion",
    weight_feedforward: bool = True,
) -> ShipMotionDriver:
    """Adds a ShipMotionDriver and wires it to the finalized ``plant``.

    Connects ``deck_desired_state`` to the ship's desired-state input, the
    deck joints' state and accelerations to the driver's sensors and, with
    ``weight_feedforward``, a constant :meth:`ShipDeck.weight_feedforward` to the
    ship's actuation input (leave that port to this function). The sensors
    read the deck's joints: weld the arm's ``base`` to ``deck.base_frame``
    with the identity, so the deck frame is the base frame.
    """
    driver = builder.AddSystem(ShipMotionDriver(spec, plant.time_step()))
    driver.set_name(name)
    builder.Connect(
        driver.GetOutputPort("deck_desired_state"),
        plant.get_desired_state_input_port(deck.model_instance),
    )
    builder.Connect(
        plant.get_state_output_port(deck.model_instance), driver.GetInputPort("deck_state")
    )
    builder.Connect(
        plant.get_generalized_acceleration_output_port(deck.model_instance),
        driver.GetInputPort("deck_acceleration"),
    )
    if weight_feedforward:
        source = builder.AddSystem(ConstantVectorSource(deck.weight_feedforward(plant)))
        source.set_name(f"{name}_weight_feedforward")
        builder.Connect(
            source.get_output_port(), plant.get_actuation_input_port(deck.model_instance)
        )
    return driver
