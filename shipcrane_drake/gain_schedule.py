"""Gain scheduling of the joint PID controllers by payload (Sec. 2.4.2).

The thesis: "Prior to operation with any payload, the manipulator's operator
must identify the intended payload to the control system. The control system
will then consult a database of predetermined PID gains and select the set of
gains appropriate for that payload." The database here is the list of gain
sets in ``data/controller.yaml`` (Table B.1, tuned for the heavy payload, and
Table B.2, for the light one); each set names the Table A.3 payload it was
tuned for, whose mass places it on the payload-mass axis.

Rule of :func:`gains_for_payload` (a payload given by its mass, kg):

* at the mass of a tuned payload (156 kg light, 1360.78 kg heavy, read from
  ``manipulator_parameters()``) it returns that table exactly;
* between two tuned masses, every gain (kp, ki, kd1, kd2, each joint) is
  interpolated linearly in payload mass between the two tables;
* below the lightest or above the heaviest tuned mass it returns the nearest
  table unchanged (clamped; no extrapolation). Whether a mass is within the
  arm's rating (3000 lb, Sec. 2.2) is checked elsewhere
  (``ManipulatorParameters.tool_for_mass``), not here.

The interpolation is this project's extension: the thesis only selects among
tuned sets and does not say what is used between them. Both tables were tuned
at the same pose for a damping ratio of about 0.7 (Sec. 2.4.3), and the
effective inertias grow monotonically with payload mass, so blending the gains
is a natural reading; it is not a stability proof for intermediate payloads.

The control diagram's ``gains: auto`` no longer uses this mass-only blend:
it uses :func:`shipcrane_drake.gains.design.scheduled_gains`, which designs
the gains at the payload's own inertias (exact tables at the tuned payloads;
docs/model.md "Gain design and loop analysis"). This function remains for
callers that know only a mass.

A name selects a table directly: ``gains_for_payload("heavy")`` is Table
B.1 and ``gains_for_payload("light")`` Table B.2 (the gain-set names of
``controller.yaml``).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Union

import numpy as np

from shipcrane_drake.model.parameters import controller_parameters, manipulator_parameters

__all__ = ["PidGains", "gains_for_payload", "scheduled_payload_masses"]


class PidGains(NamedTuple):
    """PID gains of Eq. 2.11, one value per joint (N m/rad...; N/m for joint 3)."""

    kp: np.ndarray
    ki: np.ndarray
    kd1: np.ndarray
    kd2: np.ndarray


def _gains_of_set(gain_set) -> PidGains:
    return PidGains(*(np.asarray(getattr(gain_set, name), dtype=float).copy()
                      for name in PidGains._fields))


def scheduled_payload_masses():
    """[(mass_kg, gain_set_name)] of the tuned gain sets, lightest first."""
    manipulator = manipulator_parameters()
    points = []
    for gain_set in controller_parameters().gain_sets:
        try:
            mass = manipulator.payload(gain_set.payload).mass_kg
        except KeyError:
            raise ValueError(
                f"controller.yaml: gain set {gain_set.name!r} names payload "
                f"{gain_set.payload!r}, which is not in Table A.3 "
                f"({manipulator.payload_names()})"
            ) from None
        points.append((float(mass), gain_set.name))
    points.sort()
    return points


def gains_for_payload(payload: Union[float, str]) -> PidGains:
    """The scheduled PID gains for a payload mass (kg) or a gain-set name.

    See the module docstring for the rule (Sec. 2.4.2; exact tables at the
    tuned masses, linear interpolation in mass between them, the nearest table
    outside). Returns a :class:`PidGains` (kp, ki, kd1, kd2 arrays of 6).

    Raises ValueError for an unknown name or a mass that is negative or not
    finite.
    """
    params = controller_parameters()
    if isinstance(payload, str):
        names = [g.name for g in params.gain_sets]
        if payload not in names:
            raise ValueError(
                f"payload: unknown gain set {payload!r}; valid names are {names}, "
                "or give the payload mass in kg"
            )
        return _gains_of_set(params.gain_set(payload))
    if isinstance(payload, bool):
        raise ValueError(f"payload: expected a mass in kg or a name, got {payload!r}")
    try:
        mass = float(payload)
    except (TypeError, ValueError):
        raise ValueError(
            f"payload: expected a mass in kg or a gain-set name, got {payload!r}"
        ) from None
    if not math.isfinite(mass) or mass < 0:
        raise ValueError(f"payload: mass must be finite and >= 0 kg, got {payload!r}")

    points = scheduled_payload_masses()
    masses = [m for m, _ in points]
    if mass <= masses[0]:
        return _gains_of_set(params.gain_set(points[0][1]))
    if mass >= masses[-1]:
        return _gains_of_set(params.gain_set(points[-1][1]))
    upper = int(np.searchsorted(masses, mass, side="right"))
    (m0, name0), (m1, name1) = points[upper - 1], points[upper]
    g0 = _gains_of_set(params.gain_set(name0))
    if mass == m0:
        return g0
    g1 = _gains_of_set(params.gain_set(name1))
    w = (mass - m0) / (m1 - m0)
    return PidGains(*((1.0 - w) * a + w * b for a, b in zip(g0, g1)))
