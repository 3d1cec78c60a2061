"""Which scenario fields hold values the thesis fixes (never an unknown to sweep or fit).

The gains (Tables B.1-B.2), the stated trajectories (distances, turns and
durations of Tables 4.2 and 4.4, the square wave of Sec. 4.3.3, the 25 moves
of Sec. 4.3.4, their mean departure, peak speed and settling) are the thesis's; a sweep may vary them only when its spec
says ``allow_thesis_values: true``, and its results are then marked as
departing from the thesis (``sweeps.spec``). The tables of Appendices A-C
are not scenario fields at all: what the thesis leaves to us about them is
``plant_assumptions`` (docs/model.md), which a sweep may vary freely within
the checks' ranges.
"""

import re

# (field path pattern, "[*]" for any index) -> where the thesis fixes it
THESIS_FIXED_FIELDS = {
    "diagram.gains": "the gain tables and their schedule (Tables B.1-B.2, Sec. 2.4.2)",
    "diagram.commands[*].duration_s": "the trajectories' stated durations (Tables 4.2, 4.4)",
    "diagram.commands[*].translation_m": "the trajectories' stated distances (Tables 4.2, 4.4)",
    "diagram.commands[*].rotation_rad": "the trajectories' stated turns (Tables 4.2, 4.4)",
    "diagram.commands[*].rotation_deg": "the trajectories' stated turns (Tables 4.2, 4.4)",
    "diagram.commands[*].joint_delta": "the trajectories' stated joint moves (Tables 4.2, 4.4)",
    "diagram.commands[*].joint_delta_deg": "the trajectories' stated joint moves (Tables 4.2, 4.4)",
    "square_wave.amplitude_m": "the resolution test's 1 cm steps (Sec. 4.3.3)",
    "square_wave.frequency_hz": "the resolution test's 0.15 Hz (Sec. 4.3.3)",
    "repeatability.count": "the repeatability test's 25 moves (Sec. 4.3.4)",
    "repeatability.mean_departure_m": "the repeatability moves' mean departure of 8.6 cm (Sec. 4.3.4)",
    "repeatability.peak_speed_m_s": "the repeatability moves' peak speed of 5 cm/s (Sec. 4.3.4)",
    "repeatability.settle_s": "the repeatability test's 2 s of settling (Sec. 4.3.4)",
}


def thesis_source_of(path: str) -> str:
    """Where the thesis fixes the field at ``path`` (a ``--set`` path), or "" if it does not."""
    general = re.sub(r"\[\d+\]", "[*]", path.strip())
    for pattern, source in THESIS_FIXED_FIELDS.items():
        if general == pattern or general.startswith((pattern + "[", pattern + ".")):
            return source
    return ""
