"""The gain schedule of the joint PIDs by payload (Sec. 2.4.2; ``gains: auto``).

The thesis: "Prior to operation with any payload, the manipulator's operator
must identify the intended payload to the control system. The control system
will then consult a database of predetermined PID gains and select the set of
gains appropriate for that payload." The database is Tables B.1 (heavy) and
B.2 (light) with Table B.3's limits (``joint_gains.table_gains``).

Each table is the design of ``gains/design.py`` with its own parameters
(zeta, wn, r, T_D1 per joint, read back from its closed-loop poles at pose
A; the map is one-to-one). For another payload those parameters are
interpolated linearly in payload mass between the two tables (the lightest
table's below 156 kg; nothing is above the 3000 lb rating) and the gains are
designed at the payload's own J at pose A. The tuned payloads get their
tables exactly; a payload in between gets damping and bandwidth between the
tables' and gains scaled to its own inertias, instead of a blend of two
tables tuned for other inertias.

:func:`scheduled_gains` returns a ``JointGains`` (N m/rad, N m/(rad s),
N m s/rad; per metre for joint 3) with Table B.3's integral limits of Eq. 2.12.
"""

import dataclasses
import functools

import numpy as np

from shipcrane_drake.gains.design import (
    DESIGN_POSE,
    DesignParameters,
    design_payload,
    gains_from_poles,
    implied_design,
    payload_mass_kg,
    tuned_tables,
)
from shipcrane_drake.gains.joint_gains import JointGains, table_gains, table_integral_limits
from shipcrane_drake.model.controller_model import ControllerModel
from shipcrane_drake.model.parameters import NUM_JOINTS

__all__ = ["ScheduledDesign", "schedule_design", "scheduled_gains", "tuned_designs"]


@functools.lru_cache(maxsize=None)
def tuned_designs(arm) -> tuple:
    """((mass, set name, J at pose A, [DesignParameters per joint]), ...) of ``arm``'s tables, lightest first.

    The design parameters each table implies at pose A (``design.implied_design``).
    """
    points = []
    for mass, name, inertia in tuned_tables(arm):
        gains = table_gains(arm, name)
        implied = [implied_design(inertia[i], gains.joint(i)) for i in range(NUM_JOINTS)]
        points.append((mass, name, inertia, implied))
    return tuple(points)


# eq=False: ``inertia`` is an array (no single truth value of ==)
@dataclasses.dataclass(frozen=True, eq=False)
class ScheduledDesign:
    """What the gain schedule designed for one payload (``gains: auto``).

    Attributes:
        payload: the payload's name ("none" without one).
        payload_mass_kg: its mass, kg.
        pose: the design pose (Sec. 2.4.3: A).
        inertia: J_i = diag M(q) at the pose, kg m^2 (kg for joint 3).
        table: "heavy"/"light" when the payload is the one Table B.1/B.2 was
            tuned for (the table is used as printed), else "".
        weight: where the payload's mass sits between the tuned payloads,
            0 (Table B.2's design parameters) to 1 (Table B.1's), clipped.
        joints: per joint, the DesignParameters the gains place (zeta, wn,
            pole_ratio, kd1_time_s): the table's own at a tuned payload, the
            interpolation elsewhere.
    """

    payload: str
    payload_mass_kg: float
    pose: str
    inertia: np.ndarray
    table: str
    weight: float
    joints: tuple


def _tuned_table(arm, spec) -> str:
    """The gain set of ``arm`` ("heavy"/"light") tuned for exactly this payload spec, else ""."""
    params = arm
    for gain_set in arm.controller.gain_sets:
        if spec == params.payload(gain_set.payload):
            return gain_set.name
    return ""


def schedule_design(arm, payload) -> ScheduledDesign:
    """The gain schedule's design of ``arm`` for ``payload`` (what ``design.design_payload`` takes)."""
    spec = design_payload(arm, payload)
    params = arm
    points = tuned_designs(arm)
    mass = payload_mass_kg(spec)
    masses = [p[0] for p in points]
    span = masses[-1] - masses[0]
    w = float(np.clip((mass - masses[0]) / span, 0.0, 1.0)) if span > 0 else 0.0
    label = "none" if spec is None else spec.name
    table = _tuned_table(arm, spec)
    if table:
        _, _, inertia, implied = next(p for p in points if p[1] == table)
        return ScheduledDesign(label, mass, DESIGN_POSE, inertia, table, w, tuple(implied))
    inertia = ControllerModel(params, spec if spec is not None else "none").effective_inertia(params.pose(DESIGN_POSE))
    joints = []
    for i in range(NUM_JOINTS):
        low, high = points[0][3][i], points[-1][3][i]
        joints.append(DesignParameters(**{f.name: (1 - w) * getattr(low, f.name) + w * getattr(high, f.name)
                                          for f in dataclasses.fields(DesignParameters)}))
    return ScheduledDesign(label, mass, DESIGN_POSE, inertia, "", w, tuple(joints))


def scheduled_gains(arm, payload) -> JointGains:
    """``arm``'s gain schedule (module docstring): tables at the tuned payloads, designs elsewhere.

    ``payload``: what ``design.design_payload`` takes. Integral limits:
    Table B.3 ("all payloads"). The design behind it: :func:`schedule_design`.
    """
    table = _tuned_table(arm, design_payload(arm, payload))
    if table:
        return table_gains(arm, table)
    design = schedule_design(arm, payload)
    rows = [gains_from_poles(design.inertia[i], p.zeta, p.natural_frequency_rad_s, p.pole_ratio, p.kd1_time_s)
            for i, p in enumerate(design.joints)]
    kp, ki, kd1, kd2 = (np.array(column) for column in zip(*rows))
    return JointGains(kp, ki, kd1, kd2, table_integral_limits(arm),
                      source=f"gain schedule for {design.payload_mass_kg:g} kg "
                             "(designs interpolated between Tables B.2 and B.1)")
