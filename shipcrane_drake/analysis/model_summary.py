"""The model at a glance: masses, gravity torques and effective inertias.

At a named pose (default pose A, the thesis's tuning pose) and for each
payload, this computes with the Drake plant:

* the mass of every body and the total (Tables A.2, A.3);
* the holding torques -G(q) (Eq. 3.1), N m (N for joint 3);
* the effective joint inertias J_i = diag M(q) (Sec. 2.4.3, Eq. 2.15);
* for a PID gain set, Kp / J_i, the squared natural frequency (rad/s)^2 that
  the gains give the joint model 1/(J s^2) of Eq. 2.13.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from shipcrane_drake.gains.joint_gains import table_gains
from shipcrane_drake.model.manipulator import add_manipulator, arm_tool, resolve_payload
from shipcrane_drake.model.parameters import NUM_JOINTS, physical_constants


@dataclasses.dataclass
class ModelSummary:
    payload: str
    tool: str
    a6_m: float
    pose: str
    q: np.ndarray
    body_masses_kg: dict
    total_mass_kg: float
    holding_torque: np.ndarray  # -G(q), N m (N for joint 3)
    effective_inertia: np.ndarray  # diag M(q), kg m^2 (kg for joint 3)
    gain_set: str
    kp_over_inertia: np.ndarray  # (rad/s)^2


def _default_gain_set(arm, payload: str) -> str:
    """The gain table of ``arm`` (Appendix B) tuned for the payload nearest in mass (Sec. 2.4.2)."""
    params = arm
    spec = resolve_payload(params, payload)
    mass = 0.0 if spec is None else spec.mass_kg
    sets = arm.controller.gain_sets
    return min(sets, key=lambda g: abs(params.payload(g.payload).mass_kg - mass)).name


def summarize(arm, payload: str = "heavy", pose: str = "A", gain_set: str | None = None) -> ModelSummary:
    """Builds a plant of ``arm`` with ``payload`` and evaluates it at ``pose``."""
    params = arm
    plant = MultibodyPlant(0.0)
    add_manipulator(plant, params, payload)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    q = params.pose(pose)
    plant.SetPositions(context, q)
    masses = {}
    for index in range(1, plant.num_bodies()):  # body 0 is the world
        body = plant.get_body(BodyIndex(index))
        if body.default_mass() == 0:
            continue
        masses[body.name()] = body.default_mass()
    inertia = np.diag(plant.CalcMassMatrix(context)).copy()
    gain_set = gain_set or _default_gain_set(arm, payload)
    kp = table_gains(arm, gain_set).kp
    tool = arm_tool(params, payload)
    return ModelSummary(
        payload=payload,
        tool=tool.name,
        a6_m=tool.a6_m,
        pose=pose,
        q=q,
        body_masses_kg=masses,
        total_mass_kg=float(sum(masses.values())),
        holding_torque=-plant.CalcGravityGeneralizedForces(context),
        effective_inertia=inertia,
        gain_set=gain_set,
        kp_over_inertia=kp / inertia,
    )


def format_summary(arm, summaries: list[ModelSummary]) -> str:
    """A plain-text report of several summaries of ``arm`` (one per payload)."""
    params = arm
    lines = [f"shipcrane_drake model summary: arm {arm.name} ({arm.dh.source}, {arm.links.source}, {arm.payloads.source})", ""]
    q = summaries[0].q
    q_text = ", ".join(
        f"{v:.3f} m" if params.dh.rows[i].prismatic else f"{np.rad2deg(v):.1f} deg"
        for i, v in enumerate(q)
    )
    lines.append(f"Pose {summaries[0].pose}: q = [{q_text}]")
    for s in summaries:
        payload_mass = s.body_masses_kg.get("payload", 0.0)
        lines += [
            "",
            f"Payload '{s.payload}' ({payload_mass:.2f} kg = {payload_mass / physical_constants().lb_to_kg:.0f} lb), "
            f"tool '{s.tool}' (a6 = {s.a6_m} m), total moving mass {s.total_mass_kg:.1f} kg",
            "  bodies (kg): " + ", ".join(f"{k} {v:.3f}" for k, v in s.body_masses_kg.items()),
            f"  {'joint':>6} {'-G(q)':>12} {'J_i = M_ii':>12} {'Kp/J_i':>10}   (gains: {s.gain_set})",
        ]
        for i in range(NUM_JOINTS):
            unit_t, unit_j = ("N", "kg") if params.dh.rows[i].prismatic else ("N m", "kg m2")
            lines.append(
                f"  {i + 1:>6} {s.holding_torque[i]:>9.1f} {unit_t:<3}"
                f"{s.effective_inertia[i]:>9.1f} {unit_j:<5}{s.kp_over_inertia[i]:>8.1f}"
            )
    return "\n".join(lines)


def payloads_for_summary(arm) -> list[str]:
    return arm.payload_names() + ["none"]


