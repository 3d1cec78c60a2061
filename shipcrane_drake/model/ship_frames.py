"""Ship motion of Sec. 4.3.5 as functions of time: the spec and the frames.

The thesis (Garretson 2005, Sec. 4.3.5, Tables 4.6-4.7, Eq. 4.1-4.2) moves the
manipulator's base with sinusoidal roll and pitch about the base origin
(Fig. 4.12) and adds sinusoidal translational accelerations to the gravity
field. This module holds the motion's specification and the pure functions of
time derived from it; the deck that carries the arm is ``model/ship_deck.py``,
the block that drives it and reads the base's sensors
``systems/ship_motion_driver.py``, their wiring ``diagram/ship_wiring.py``.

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
- :func:`deck_components`: the motion as sinusoid components per deck joint,
  the sinusoids' then an irregular sea's (``ShipMotionSpec.sea_state``,
  ``model/sea_state.py``, issue 16), which the pure functions above include.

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
"""


import dataclasses
import math
from typing import Optional, Sequence

import numpy as np

from shipcrane_drake.errors import ShipMotionError
from shipcrane_drake.model.parameters import physical_constants, ship_motion_parameters
from shipcrane_drake.model.sea_state import DeckComponents, SeaStateSpec, sea_state_components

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

    ``sea_state`` (issue 16, ``model/sea_state.py``): an irregular sea whose
    components ADD to the sinusoids (``ship_motion: sea_state`` in a scenario
    sets the sinusoids to zero); None: the sinusoids alone, computed exactly
    as before.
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
    sea_state: Optional[SeaStateSpec] = None

    def validate(self, prefix: str = "ship_motion") -> "ShipMotionSpec":
        """Raises ShipMotionError naming the first bad field; returns self."""
        for f in dataclasses.fields(self):
            if f.name == "sea_state":
                continue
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
        if self.sea_state is not None:
            self.sea_state.validate(f"{prefix}.sea_state")
        return self

    def is_zero(self) -> bool:
        """True when every amplitude is zero (the base does not move)."""
        if self.sea_state is not None and not self.sea_state.is_zero():
            return False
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
    return physical_constants().gravity_m_s2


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


def _with_sea(spec: ShipMotionSpec, rows, joints, t):
    """``rows`` (x, x', x'') of the sinusoids plus the sea state's, at deck joints ``joints``."""
    if spec.sea_state is None:
        return rows
    sea = sea_state_components(spec.sea_state)
    return tuple(r + sea.evaluate(t, d)[joints] for d, r in enumerate(rows))


def pitch_motion(spec: ShipMotionSpec, t):
    """(pitch rad, rate rad/s, acceleration rad/s^2) of the deck at time t."""
    return _with_sea(spec, _sinusoid(
        math.radians(spec.pitch_amplitude_deg),
        spec.pitch_period_s,
        math.radians(spec.pitch_phase_deg),
        t,
    ), 3, t)


def roll_motion(spec: ShipMotionSpec, t):
    """(roll rad, rate rad/s, acceleration rad/s^2) of the deck at time t."""
    return _with_sea(spec, _sinusoid(
        math.radians(spec.roll_amplitude_deg),
        spec.roll_period_s,
        math.radians(spec.roll_phase_deg),
        t,
    ), 4, t)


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
    return _with_sea(spec, (p, v, a), slice(0, 3), t)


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


def deck_sinusoids(spec: ShipMotionSpec):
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


def deck_components(spec: ShipMotionSpec) -> DeckComponents:
    """Every sinusoid of the deck joints: one per joint (:func:`deck_sinusoids`), then the sea state's.

    The one model of the motion: q_j(t) = sum_k A_jk sin(w_jk t + phi_jk)
    (``model/sea_state.py``); the driver commands the deck from it.
    """
    amp, w, phase = deck_sinusoids(spec)
    components = DeckComponents(amp[:, None], w[:, None], phase[:, None])
    if spec.sea_state is not None:
        components = components.concatenated(sea_state_components(spec.sea_state))
    return components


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

