"""Adds an arm and its payload to a Drake ``MultibodyPlant``.

``add_manipulator(plant, arm, payload)`` is the one entry point: it picks the
tool length from the payload's mass (Table A.1's rule for the thesis's arm),
parses the arm's URDF as ``model/urdf.py`` generates it from the arm file (the
thesis arm's text is the repository's ``urdf/``, tests/test_urdf.py), welds
``base`` to a parent frame (the world by default) and welds the payload body to
``end_effector``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Union

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Frame,
    ModelInstanceIndex,
    RotationalInertia,
    SpatialInertia,
)

from shipcrane_drake.model import urdf
from shipcrane_drake.errors import PayloadError
from shipcrane_drake.schema import instance_problems
from shipcrane_drake.model.parameters import MASS_TOLERANCE_KG, InertiaEntries, PayloadSpec, physical_constants

PayloadLike = Union[str, PayloadSpec, Mapping]
NO_PAYLOAD = "none"


def valid_payload_names(arm) -> list[str]:
    return arm.payload_names() + [NO_PAYLOAD]


def _payload_from_mapping(data: Mapping) -> PayloadSpec:
    allowed = {f.name for f in dataclasses.fields(PayloadSpec)}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise PayloadError(
            f"payload: unknown field(s) {unknown}; allowed fields are {sorted(allowed)}"
        )
    fields = dict(data)
    inertia = fields.get("inertia_kgm2", {})
    if isinstance(inertia, Mapping):
        allowed_i = {f.name for f in dataclasses.fields(InertiaEntries)}
        bad = sorted(set(inertia) - allowed_i)
        if bad:
            raise PayloadError(
                f"payload.inertia_kgm2: unknown entries {bad}; allowed are {sorted(allowed_i)}"
            )
        entries = {}
        for key, value in inertia.items():
            try:
                entries[key] = float(value)
            except (TypeError, ValueError):
                raise PayloadError(f"payload.inertia_kgm2.{key}: {value!r} is not a number (kg m^2)") from None
        fields["inertia_kgm2"] = InertiaEntries(**entries)
    return PayloadSpec(**fields)


def resolve_payload(arm, payload: PayloadLike) -> PayloadSpec | None:
    """Turns a payload name of ``arm``, a mapping or a spec into a checked spec (None: no payload).

    Raises:
        PayloadError: naming the bad field and what is allowed.
    """
    params = arm
    if isinstance(payload, str):
        if payload == NO_PAYLOAD:
            return None
        if payload in params.payload_names():
            spec = params.payload(payload)
        else:
            raise PayloadError(
                f"payload: unknown payload {payload!r}; valid payloads are "
                f"{valid_payload_names(arm)} or a payload specification "
                "(name, mass_kg, com_m, inertia_kgm2, tool)"
            )
    elif isinstance(payload, PayloadSpec):
        spec = payload
    elif isinstance(payload, Mapping):
        spec = _payload_from_mapping(payload)
    else:
        raise PayloadError(
            f"payload: expected a name {valid_payload_names(arm)}, a PayloadSpec or a "
            f"mapping, got {type(payload).__name__}"
        )
    validate_payload(arm, spec)
    return spec


def payload_spatial_inertia(spec: PayloadSpec) -> SpatialInertia:
    """M_PEe_Ee: the payload's spatial inertia about the end-effector origin."""
    I = spec.inertia_kgm2
    rot = RotationalInertia(I.ixx, I.iyy, I.izz, I.ixy, I.ixz, I.iyz)
    return SpatialInertia.MakeFromCentralInertia(spec.mass_kg, np.asarray(spec.com_m), rot)


def validate_payload(arm, spec: PayloadSpec) -> None:
    """Checks mass, COM and inertia of a payload for ``arm``; raises PayloadError listing every problem."""
    types = instance_problems(spec, path="payload")
    if types:  # wrong types (API arguments): the checks below would not get far
        error = PayloadError("; ".join(types))
        error.problems = types
        raise error
    params = arm
    lb_to_kg = physical_constants().lb_to_kg
    max_kg = params.max_payload_kg()
    problems = []
    if not spec.name or not spec.name.replace("_", "").replace("-", "").isalnum():
        problems.append(
            f"payload.name: {spec.name!r} must be a non-empty identifier (letters, digits, _ or -)"
        )
    mass_ok = math.isfinite(spec.mass_kg) and 0.0 < spec.mass_kg <= max_kg + MASS_TOLERANCE_KG
    if not mass_ok:
        problems.append(
            f"payload.mass_kg: {spec.mass_kg} is outside the allowed range "
            f"(0, {max_kg:.2f}] kg (0-{params.payloads.max_payload_lb:g} lb, {params.payloads.max_payload_source or 'the arm file'})"
        )
    com = np.asarray(spec.com_m, dtype=float)
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        problems.append(f"payload.com_m: {spec.com_m} must be 3 finite numbers (m)")
    elif np.linalg.norm(com) > 5.0:
        problems.append(
            f"payload.com_m: {spec.com_m} puts the COM {np.linalg.norm(com):.2f} m from "
            "the end-effector; allowed is at most 5 m"
        )
    I = spec.inertia_kgm2
    entries = np.array([I.ixx, I.iyy, I.izz, I.ixy, I.iyz, I.ixz])
    if not np.all(np.isfinite(entries)):
        problems.append(f"payload.inertia_kgm2: {I} has non-finite entries")
    else:
        eig = np.linalg.eigvalsh(I.matrix())
        triangle = eig.sum() - 2 * eig.max()
        if eig.min() < 0 or triangle < -1e-9 * max(1.0, eig.max()):
            shown = ", ".join(f"{k}: {getattr(I, k):g}" for k in ("ixx", "iyy", "izz", "ixy", "iyz", "ixz"))
            problems.append(
                f"payload.inertia_kgm2: {{{shown}}} is not physically valid (principal moments "
                f"{np.round(eig, 6).tolist()} kg m^2 must be >= 0, i.e. the matrix positive "
                "semi-definite, and satisfy the triangle inequality: each <= the sum of the other two)"
            )
    if spec.tool:
        try:
            tool = params.tool(spec.tool)
        except ValueError as error:
            problems.append(str(error).replace("tool:", "payload.tool:", 1))
        else:
            if mass_ok and spec.mass_kg > tool.max_payload_lb * lb_to_kg + MASS_TOLERANCE_KG:
                problems.append(
                    f"payload.tool: tool {tool.name!r} carries at most {tool.max_payload_lb:g} lb; "
                    f"the payload is {spec.mass_kg / lb_to_kg:.0f} lb"
                )
    if problems:
        error = PayloadError("; ".join(problems))
        error.problems = problems
        raise error


def tool_for_payload(arm, spec: PayloadSpec | None):
    """The tool that carries ``spec`` (Table A.1: a6 = 0.508 m up to 1500 lb, 0.381 m from 1500 to 3000 lb)."""
    params = arm
    if spec is None:
        return params.tool_for_mass(0.0)
    if spec.tool:
        return params.tool(spec.tool)
    return params.tool_for_mass(spec.mass_kg)


def add_manipulator(
    plant: MultibodyPlant,
    arm,
    payload: PayloadLike = "heavy",
    *,
    base_parent_frame: Frame | None = None,
    X_parent_base: RigidTransform | None = None,
    model_name: str | None = None,
) -> ModelInstanceIndex:
    """Adds the arm, with the tool length for ``payload``, and the payload.

    Args:
        plant: a MultibodyPlant not yet finalized.
        arm: the arm (``model.arm.Arm``, from ``model.arm.load_arm``).
        payload: one of the arm's payloads (the thesis's: "heavy", "light", Table A.3), "none", a ``PayloadSpec`` or a
            mapping with its fields (mass_kg, com_m, inertia_kgm2 in link-6
            coordinates about the COM, optional name and tool).
        base_parent_frame: where ``base`` is welded (default: the world frame);
            pass a ship-deck body's frame for a moving base.
        X_parent_base: pose of ``base`` in that frame (default: identity).
        model_name: rename the arm's model instance (default "shipcrane").

    Returns:
        The arm's model instance. The payload, if any, is a separate model
        instance named ``payload_<name>`` with one body, ``payload``.

    Raises:
        PayloadError: for an unknown payload name or an invalid payload.
    """
    spec = resolve_payload(arm, payload)
    tool = tool_for_payload(arm, spec)
    text = urdf.generate_arm_urdf(arm, tool.name)
    parser = Parser(plant)
    if model_name is not None:
        parser.SetAutoRenaming(False)
        text = text.replace(
            f'<robot name="{urdf.ARM_MODEL_NAME}"', f'<robot name="{model_name}"', 1
        )
    (arm,) = parser.AddModelsFromString(text, "urdf")
    parent = base_parent_frame if base_parent_frame is not None else plant.world_frame()
    plant.WeldFrames(
        parent,
        plant.GetFrameByName("base", arm),
        X_parent_base if X_parent_base is not None else RigidTransform(),
    )
    if spec is not None:
        (payload_instance,) = parser.AddModelsFromString(
            urdf.generate_payload_urdf(spec), "urdf"
        )
        plant.WeldFrames(
            plant.GetFrameByName("end_effector", arm),
            plant.GetBodyByName("payload", payload_instance).body_frame(),
            RigidTransform(),
        )
    return arm


def arm_tool(arm, payload: PayloadLike):
    """The tool (name, a6) that ``add_manipulator`` picks for a payload."""
    return tool_for_payload(arm, resolve_payload(arm, payload))
