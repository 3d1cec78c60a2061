"""Quick mode: a study shortened for a smoke test (``shipcrane report --quick``,
``shipcrane faults --quick``, the notebooks' short mode).

:func:`apply_quick` cuts a scenario's run in place by :data:`QUICK_RULES`; the
numbers of a quick run are not comparable with the thesis's (Chapter 4), and
the report says so in its heading.
"""

import copy

QUICK_DURATION_S = 8.0
QUICK_EXTRACTION_DURATION_S = 16.0
QUICK_REPEATABILITY_MOVES = 3
QUICK_RULES = (
    f"every run is cut to at most {QUICK_DURATION_S:g} s of simulated time, except: "
    f"repeatability runs only its first {QUICK_REPEATABILITY_MOVES} moves (to the end of their settling), "
    f"and friction extraction runs {QUICK_EXTRACTION_DURATION_S:g} s (it needs joint 6 moving for longer "
    "than the estimator's learning transient)"
)


def planned_duration_s(scenario, variant, quick: bool = False) -> float:
    """The simulated seconds a run of ``variant`` will take (quick mode's if ``quick``).

    For ordering the jobs and for the progress display's ETA; the scenario is
    not changed. 0 when the scenario's commands cannot be generated.
    """
    if quick:
        scenario, variant = copy.deepcopy(scenario), copy.deepcopy(variant)
        apply_quick(scenario, variant)
    try:
        return float(scenario.duration_for(scenario.diagram_config(variant)))
    except (ValueError, FileNotFoundError, RecursionError):
        return 0.0


def apply_quick(scenario, variant, duration_s: float = QUICK_DURATION_S,
                repeatability_moves: int = QUICK_REPEATABILITY_MOVES) -> list[str]:
    """Shortens a scenario's run in place for quick mode; returns what changed.

    ``duration_s`` and ``repeatability_moves`` are quick mode's caps
    (:data:`QUICK_RULES`); the notebooks' short mode, which only checks that
    each notebook runs, passes smaller ones. Friction extraction keeps its
    :data:`QUICK_EXTRACTION_DURATION_S` whatever ``duration_s`` is.
    """
    changes = []
    if scenario.repeatability is not None:
        if scenario.repeatability.count > repeatability_moves:
            changes.append(f"repeatability.count {scenario.repeatability.count} -> {repeatability_moves}")
            scenario.repeatability.count = repeatability_moves
        if variant.max_segments is not None and variant.max_segments > repeatability_moves:
            changes.append(f"max_segments {variant.max_segments} -> {repeatability_moves}")
            variant.max_segments = repeatability_moves
        # a little past the last settling, so that its final sample is logged
        config = scenario.diagram_config(variant)
        scenario.duration_s = scenario.duration_for(config) + 2 * config.log_period_s
        return changes
    cap = QUICK_EXTRACTION_DURATION_S if scenario.analysis == "friction_extraction" else duration_s
    full = scenario.duration_for(scenario.diagram_config(variant))
    if full > cap:
        changes.append(f"duration_s {full:g} -> {cap:g}")
        scenario.duration_s = cap
    return changes
