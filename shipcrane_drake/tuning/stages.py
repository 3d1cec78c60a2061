"""The runs of a tuning, on the one engine: each stage a sweep folder, every candidate on the same draws.

A stage (``design``, ``refine-N``, ``held-out``) is a sweep
(``sweeps.plan``/``sweeps.sweep``) in DIR/STAGE whose runs are the spec's
runs once per candidate (label ``LABEL@cN``, the candidate's gains as
``diagram.gains: custom`` overrides) and whose design is the draw set's: the
same parameters, kind, size and seed in every stage, so each candidate meets
the same draws. A stage folder is kill-safe and resumable as a sweep is; its
points are plain documents any Dask worker runs.

:func:`draw_outcomes` judges a candidate's runs on one draw together
(``tuning.search.DrawOutcome``) from the collected metrics only, so a
resumed stage whose point records were rebuilt from ``results.csv``
judges the same.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import List

import yaml

from shipcrane_drake.gains.joint_gains import JointGains
from shipcrane_drake.sweeps.plan import check_points, plan_sweep
from shipcrane_drake.sweeps.results import MANIFEST_FILE, finished_points, read_sessions
from shipcrane_drake.sweeps.spec import SweepDesign, SweepRun, SweepSpec, SweepSpecError
from shipcrane_drake.sweeps.sweep import open_sweep_folder, run_sweep
from shipcrane_drake.tuning.search import DrawOutcome

__all__ = ["TaskRun", "Stages", "candidate_overrides", "draw_outcomes", "task_metrics"]

TARGET_FIELDS = ("meets_target", "peak_translational_error_m", "peak_orientation_error_deg",
                 "target_translational_m", "target_orientation_deg")
LOOP_GAIN = "friedland_park_loop_gain.peak"
ACTUATOR_PEAK = "actuators.peak_share"


@dataclasses.dataclass
class TaskRun:
    """A spec run, read: its scenario and variant, payload, base gains and the targets that judge it."""

    label: str
    scenario: str
    variant: str
    set: list
    payload: object  # the config's payload choice (what design_gains and analyse_gains take)
    payload_name: str
    payload_mass_kg: float
    base: JointGains
    targets: List[str]
    arm: object  # the run's arm (model.arm.Arm)


def _numbers(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def candidate_overrides(gains: JointGains) -> list[str]:
    """The ``--set`` overrides that run ``gains`` (custom gains: Table B.3's limits, which the spec's runs share)."""
    table = ", ".join(f"{name}: {_numbers(getattr(gains, name))}" for name in ("kp", "ki", "kd1", "kd2"))
    return ["diagram.gains=custom", "diagram.setpoint_weight=thesis", f"diagram.custom_gains={{{table}}}"]


def task_metrics(tasks: List[TaskRun]) -> list[str]:
    keys = [f"targets_judged[{t}].{f}" for task in tasks for t in task.targets for f in TARGET_FIELDS]
    return list(dict.fromkeys(keys + [LOOP_GAIN, ACTUATOR_PEAK, "complete"]))


def _finite(value) -> bool:
    return value is not None and isinstance(value, (int, float)) and math.isfinite(value)


def draw_outcomes(records: list[dict], tasks: List[TaskRun]) -> DrawOutcome:
    """One candidate's runs on one draw (a record per task, in any order), judged together."""
    by_task = {r["run"].split("@", 1)[0]: r for r in records}
    if any(t.label not in by_task or by_task[t.label]["status"] == "failed" for t in tasks):
        return DrawOutcome(holds=False, margin=math.nan, failed=True)
    stopped = any(r["status"] == "stopped" for r in by_task.values())
    holds, margins, judged, peaks, loops = True, [], 0, [], []
    for task in tasks:
        c = by_task[task.label]["collected"]
        for target in task.targets:
            key = f"targets_judged[{target}]"
            meets = c.get(f"{key}.meets_target")
            if meets is None:
                continue
            judged += 1
            holds = holds and bool(meets)
            for peak, limit in ((c.get(f"{key}.peak_translational_error_m"), c.get(f"{key}.target_translational_m")),
                                (c.get(f"{key}.peak_orientation_error_deg"), c.get(f"{key}.target_orientation_deg"))):
                if _finite(peak) and _finite(limit) and limit > 0:
                    margins.append(1.0 - peak / limit)
        if _finite(c.get(ACTUATOR_PEAK)):
            peaks.append(c[ACTUATOR_PEAK])
        if _finite(c.get(LOOP_GAIN)):
            loops.append(c[LOOP_GAIN])
    margin = -1.0 if stopped else (min(margins) if margins else math.nan)
    return DrawOutcome(holds=bool(holds and judged and not stopped), margin=margin, stopped=stopped,
                       failed=not judged and not stopped,
                       actuator_peak=max(peaks) if peaks else math.nan, loop_gain_peak=max(loops) if loops else math.nan)


class Stages:
    """Runs each stage as a sweep in DIR/STAGE on one client (module docstring)."""

    def __init__(self, spec, spec_dir: Path, tasks: List[TaskRun], out_dir: Path, client, resume: bool, log):
        self.spec, self.spec_dir, self.tasks = spec, Path(spec_dir), tasks
        self.out_dir, self.client, self.resume, self.log = out_dir, client, resume, log
        self.runs_done = 0  # this invocation
        self.runs_total = 0  # every stage's finished runs, earlier invocations' too (--resume)
        self.wall_time_s = 0.0  # this invocation's
        self.total_wall_time_s = 0.0  # every invocation's, from the stages' sessions.json

    def sweep_spec(self, stage: str, candidates: List[list], draws) -> SweepSpec:
        """``candidates``: per candidate, per task, its gains' overrides."""
        runs, labels = [], {}
        for index, per_task in candidates:
            for task, overrides in zip(self.tasks, per_task):
                label = f"{task.label}@c{index}"
                labels.setdefault(task.label, []).append(label)
                runs.append(SweepRun(label=label, scenario=task.scenario, variant=task.variant,
                                     set=list(task.set) + list(overrides)))
        parameters = [dataclasses.replace(p, runs=[x for label in p.runs for x in labels.get(label, [])])
                      for p in self.spec.draws.parameters]
        return SweepSpec(name=f"{self.spec.name}-{stage}", description=f"tuning {self.spec.name}: {stage}",
                         runs=runs, parameters=parameters,
                         design=SweepDesign(kind=draws.kind, samples=draws.samples, seed=draws.seed),
                         metrics=task_metrics(self.tasks), set=list(self.spec.set) + list(self.spec.draws.set),
                         recycle_after=self.spec.recycle_after)

    def run(self, stage: str, candidates: list, draws) -> tuple[list, dict]:
        """(per candidate, its DrawOutcome per draw; the draws' rows by sample) of ``candidates``: (index, overrides)."""
        sweep_spec = self.sweep_spec(stage, candidates, draws)
        text = yaml.safe_dump(dataclasses.asdict(sweep_spec), sort_keys=True).encode()
        plan = plan_sweep(sweep_spec, f"{self.spec.name}/{stage}", text, self.spec_dir)
        bad = check_points(plan)
        if bad:
            raise SweepSpecError(self.spec.name, [f"{stage} point {p}: {m}" for p, ms in bad.items() for m in ms])
        folder = self.out_dir / stage
        resume = self.resume and (folder / MANIFEST_FILE).is_file()
        records = open_sweep_folder(folder, plan, resume, overwrite=False)
        self.log(f"{stage}: {len(candidates)} candidate(s) x {draws.samples} draw(s) x {len(self.tasks)} task(s) = "
                 f"{len(plan.points)} run(s) ({len(records)} done before)")
        summary = run_sweep(plan, folder, self.client, records)
        if summary.interrupted:
            raise KeyboardInterrupt
        self.runs_done += summary.ran
        self.wall_time_s += summary.wall_time_s
        self.total_wall_time_s += sum(float(x.get("elapsed_s", 0.0)) for x in read_sessions(folder))
        finished = finished_points(folder)
        self.runs_total += len(finished)
        by_key: dict = {}
        for record in finished.values():
            index = int(record["run"].rsplit("@c", 1)[1])
            by_key.setdefault((index, record["sample"]), []).append(record)
        outcomes = [[draw_outcomes(by_key.get((index, s), []), self.tasks) for s in range(len(plan.rows))]
                    for index, _ in candidates]
        return outcomes, dict(enumerate(plan.rows))
