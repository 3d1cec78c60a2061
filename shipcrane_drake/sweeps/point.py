"""One point of a sweep, run on a worker: load the scenario with the point's overrides, simulate, measure.

:func:`run_point` takes the plain document of ``sweeps.plan`` (no Drake
object crosses a process) and returns plain data: the run's whole
``metrics.json`` dict, the collected metrics, and the point's status:

* ``ok``: every judged target met (or none judged);
* ``targets_missed``: a judged segment (or the study's own target) missed;
* ``stopped``: a runaway check stopped the run (its record is the error);
  it does not meet its targets, and its metrics cover what ran.

An input problem or a crash is raised, and the engine records it as ``failed``.
"""

from __future__ import annotations

import json

from shipcrane_drake.errors import ScenarioError
from shipcrane_drake.files import json_default
from shipcrane_drake.scenarios.scenario import parse_scenario
from shipcrane_drake.studies.run import run_study
from shipcrane_drake.sweeps.spec import metric_value


def point_status(metrics: dict) -> tuple[str, str]:
    """(status, error) of a finished run's metrics."""
    stop = metrics.get("stop")
    if stop:
        return "stopped", stop.get("message") or stop.get("reason", "stopped")
    judged = [s.get("meets_target") for s in metrics.get("segments", []) if not s.get("truncated")]
    missed = any(flag is False for flag in judged)
    if metrics.get("complete", True) and not metrics.get("meets_targets", True):
        missed = True
    return ("targets_missed" if missed else "ok"), ""


def collect(metrics: dict, keys: list[str]) -> dict:
    """key -> value of each collected metric (None when the run has no such key)."""
    return {key: metric_value(metrics, key) for key in keys}


def run_point(document: dict, progress=None) -> dict:
    """Simulates one point (see the module docstring); raises on an input problem or a crash."""
    scenario, _, problems = parse_scenario(document["scenario_text"], document["source"], document["overrides"],
                                           document["base_dir"])
    if problems or scenario is None:
        raise ScenarioError(document["source"], problems)
    variant = scenario.variant(document["variant"])
    run = run_study(scenario, variant, progress=progress)
    metrics = json.loads(json.dumps(run.metrics, default=json_default, allow_nan=True))
    status, error = point_status(metrics)
    return {"metrics_json": metrics, "collected": collect(metrics, document["metrics"]),
            "status": status, "error": error}
