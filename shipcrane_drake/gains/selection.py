"""Which joint gains a choice of ``diagram.gains`` selects, and where they come from.

:func:`select_gains` turns the choice ("heavy", "light", "auto", "file",
"custom") into the ``JointGains`` the joint PID gets (what ``build_diagram``
builds it from) and a :class:`GainSelection`: the source of the gains
("Table B.1", "Table B.2", "designed (gains: auto)", "file: PATH",
"custom") and, for ``auto`` and gain files, what they were designed for.
``GainSelection.record`` is the ``"gains"`` entry of a run's metrics.json
(``studies/run.py``): the gain table that ran, per joint with units, its
source and the design parameters; :func:`joint_gains_of_record` reads the
table back (the report's loop analysis).

Loads no python-control: a run records its gains without it; the loop
analysis of the record (damping, bandwidth, margins) is the report's.
"""

import dataclasses
from pathlib import Path
from typing import Optional

import numpy as np

from shipcrane_drake.gains.files import GAIN_FILE_DIR, read_gain_file, resolve_gain_file
from shipcrane_drake.gains.joint_gains import GAIN_FIELDS, JointGains, table_gains, with_setpoint_weight
from shipcrane_drake.gains.schedule import schedule_design, scheduled_gains, tuned_designs
from shipcrane_drake.model.parameters import NUM_JOINTS

__all__ = ["GAIN_UNITS", "GainSelection", "select_gains", "same_gains", "joint_gains_of_record"]

# Units of the record's per-joint lists (joint 1 first); joint 3 is prismatic.
GAIN_UNITS = {
    "kp": "N m/rad (joint 3: N/m)",
    "ki": "N m/(rad s) (joint 3: N/(m s))",
    "kd1": "N m s/rad (joint 3: N s/m)",
    "kd2": "N m s/rad (joint 3: N s/m)",
    "integral_limits": "N m (joint 3: N); the limit S of Eq. 2.12 on KI * integral(e)",
}
DESIGNED_AUTO = "designed (gains: auto)"
CUSTOM = "custom"


@dataclasses.dataclass(frozen=True, eq=False)
class GainSelection:
    """The gains a choice selects and where they come from.

    Attributes:
        gains: the Eq. 2.11 gains and Eq. 2.12 limits (``JointGains``).
        choice: the ``diagram.gains`` value.
        source: "Table B.1", "Table B.2", "designed (gains: auto)",
            "file: PATH" (a bundled file's path within the package) or "custom".
        integral_limits_source: "Table B.3" or "file: PATH".
        design: what the gains were designed for (``auto``: the schedule's
            parameters; a gain file: its payload and design block), or None.
    """

    gains: JointGains
    choice: str
    source: str
    integral_limits_source: str = "Table B.3"
    design: Optional[dict] = None

    def record(self, gains: Optional[JointGains] = None) -> dict:
        """JSON-ready: the table of ``gains`` (default: the selection's), units, source, design."""
        gains = self.gains if gains is None else gains
        out = {"choice": self.choice, "source": self.source, "description": gains.source,
               "joints": list(range(1, NUM_JOINTS + 1))}
        for name in (*GAIN_FIELDS, "integral_limits"):
            out[name] = [float(v) for v in getattr(gains, name)]
        out["integral_limits_source"] = self.integral_limits_source
        out["units"] = dict(GAIN_UNITS)
        out["design"] = self.design
        return out


def same_gains(a: JointGains, b: JointGains) -> bool:
    """The same gains and limits, value for value."""
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in (*GAIN_FIELDS, "integral_limits"))


def joint_gains_of_record(record: dict) -> JointGains:
    """The ``JointGains`` of a :meth:`GainSelection.record` (e.g. metrics.json's "gains")."""
    return JointGains(*(record[f] for f in GAIN_FIELDS), integral_limits=record["integral_limits"],
                      source=record.get("description", ""))


def _table_source(arm, name: str) -> str:
    return arm.controller.gain_set(name).source


def _schedule_record(arm, payload) -> tuple[str, dict]:
    design = schedule_design(arm, payload)
    masses = {name: mass for mass, name, _, _ in tuned_designs(arm)}
    low, high = tuned_designs(arm)[0][1], tuned_designs(arm)[-1][1]
    source = _table_source(arm, design.table) if design.table else DESIGNED_AUTO
    record = {
        "rule": "gain schedule (Sec. 2.4.2; gains/schedule.py): the table at the payload it was tuned for, "
                "else pole placement (gains/design.py) at the payload's own J, with the tables' design "
                "parameters interpolated in payload mass",
        "payload": design.payload,
        "payload_mass_kg": design.payload_mass_kg,
        "pose": design.pose,
        "tuned_table": _table_source(arm, design.table) if design.table else None,
        "weight": design.weight,
        "weight_meaning": f"0: {_table_source(arm, low)}'s design parameters ({masses[low]:g} kg), "
                          f"1: {_table_source(arm, high)}'s ({masses[high]:g} kg)",
        "inertia": [float(v) for v in design.inertia],
    }
    for field in dataclasses.fields(type(design.joints[0])):
        record[field.name] = [float(getattr(p, field.name)) for p in design.joints]
    record["units"] = {
        "inertia": "kg m^2 (joint 3: kg); J = diag M(q) at the pose (Eq. 2.15)",
        "zeta": "damping ratio of the dominant closed-loop pair (F(s) = s)",
        "natural_frequency_rad_s": "rad/s, of the dominant pair",
        "pole_ratio": "the third pole over the dominant pair's frequency",
        "kd1_time_s": "s, KD1 / Kp",
    }
    return source, record


def _file_label(path) -> str:
    """A bundled gain file by its path within the package, another by its absolute path."""
    resolved = Path(path).resolve()
    if resolved.parent == GAIN_FILE_DIR.resolve():
        return f"shipcrane_drake/data/gains/{resolved.name}"
    return str(resolved)


def _file_record(arm, path) -> tuple:
    """(JointGains, source, integral limits' source, design record) of a gain file for ``arm``."""
    data = read_gain_file(path)
    label = f"file: {_file_label(resolve_gain_file(path))}"
    record = {"name": data.name, "written_by": data.source, "payload": data.payload,
              "payload_mass_kg": data.payload_mass_kg, "pose": data.pose, "q": list(data.q)}
    if data.design is not None:
        record.update(dataclasses.asdict(data.design))
    limits_source = label if data.integral_limits else arm.controller.integral_limits.source
    return data.joint_gains(arm), label, limits_source, record


def select_gains(arm, choice: str, payload=None, custom_gains=None, gain_file: str = "",
                 setpoint_weight: str = "thesis") -> GainSelection:
    """The gains ``choice`` selects for ``arm`` (those ``build_diagram`` gives the PID), with their source.

    ``payload``: the payload (``gains: auto``; what ``design.design_payload``
    takes); ``custom_gains``: PidGainValues (``gains: custom``); ``gain_file``:
    a path or a bundled file's name (``gains: file``); ``setpoint_weight``:
    ``diagram.setpoint_weight`` ("one": KD1 = KD2, said in the source). Raises
    ValueError for an unknown table or a gain file that does not read.
    """
    selection = _select(arm, choice, payload, custom_gains, gain_file)
    if setpoint_weight == "thesis":
        return selection
    return dataclasses.replace(selection, gains=with_setpoint_weight(selection.gains, setpoint_weight),
                               source=f"{selection.source}, KD1 = KD2 (set-point weight 1; not the thesis)")


def _select(arm, choice: str, payload, custom_gains, gain_file: str) -> GainSelection:
    if choice == "custom":
        return GainSelection(JointGains.from_values(custom_gains, arm, source="custom gains"), choice, CUSTOM,
                             arm.controller.integral_limits.source)
    if choice == "file":
        gains, source, limits_source, record = _file_record(arm, gain_file)
        return GainSelection(gains, choice, source, limits_source, record)
    if choice == "auto":
        source, record = _schedule_record(arm, payload)
        return GainSelection(scheduled_gains(arm, payload), choice, source, arm.controller.integral_limits.source,
                             design=record)
    return GainSelection(table_gains(arm, choice), choice, _table_source(arm, choice),
                         arm.controller.integral_limits.source)
