"""``shipcrane gains tune SPEC``: the spec read against its scenarios, the search run, the result validated and written.

1. **Tasks** (:func:`read_tasks`): each spec run's scenario read with the
   spec's overrides; its payload, the gains it selects (the base gains) and
   the targets that judge it. A run without a target, or whose gains' limits
   are not Table B.3's (a candidate runs as custom gains, which take them),
   is refused with its field and line.
2. **Floor** (:func:`margin_floors`): per payload, the loop margins no
   candidate may go below: the spec's numbers, or per joint the base gains'
   own (the thesis design's when the base is Table B.1/B.2).
3. **Search** (``tuning.search``) on the search draws, through
   ``tuning.stages`` (DIR/design, DIR/refine-N).
4. **Validation** on the held-out draws (DIR/held-out): the chosen
   candidate and, with ``validate_baseline``, the base gains, paired draw
   by draw. The search never sees these draws: they are drawn after the
   proposal is fixed, from another seed (the spec refuses the same one).
5. **Output**: DIR/tune.json, DIR/tune.md and one gain file per payload,
   DIR/gains/NAME-PAYLOAD.yaml (``gains: file``), holding the spec, the
   draws, P on each set and the margins. Nothing tuned becomes a default: a
   scenario selects a tuned file with ``gains: file`` and ``gain_file:``.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import math
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np
from scipy.stats import binomtest

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_folder_path, write_json, write_text
from shipcrane_drake.gains.files import tuned_gain_file_text
from shipcrane_drake.gains.joint_gains import JointGains, table_integral_limits
from shipcrane_drake.gains.selection import select_gains
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.gains.design import DESIGN_POSE
from shipcrane_drake.scenarios.scenario import parse_scenario
from shipcrane_drake.sweeps.plan import resolve_runs
from shipcrane_drake.sweeps.spec import SweepSpec, SweepSpecError
from shipcrane_drake.sweeps.statistics import wilson_interval
from shipcrane_drake.tuning.parametrisation import Margins, Parametrisation, build_parametrisation, loop_margins
from shipcrane_drake.tuning.search import Constraints, Evaluation, SearchResult, search
from shipcrane_drake.tuning.spec import TuneSpec, TuneSpecError
from shipcrane_drake.tuning.stages import Stages, TaskRun, candidate_overrides

__all__ = ["NO_FEASIBLE", "TuningProblem", "read_tasks", "margin_floors", "run_tuning", "tune"]

RESULT_FILE, REPORT_FILE, GAINS_DIR = "tune.json", "tune.md", "gains"
NO_FEASIBLE = "no candidate met every hard constraint"
MARGIN_TOLERANCE = 1e-6  # a margin equal to its floor (the base gains' own) passes


def _locate(spec, message: str) -> str:
    locate = getattr(spec, "locate", None)
    return locate(message) if locate else message


def read_tasks(spec: TuneSpec, spec_dir: Path) -> List[TaskRun]:
    """Each run's scenario, payload, base gains and targets (module docstring, 1); TuneSpecError naming runs[i]."""
    runs_only = SweepSpec(name=spec.name, runs=spec.runs, set=list(spec.set) + list(spec.draws.set))
    try:
        resolved = resolve_runs(runs_only, spec_dir)  # the sweep engine's own reading of a run
    except SweepSpecError as error:
        raise TuneSpecError(spec.name, [_locate(spec, p) for p in error.problems]) from None
    problems, tasks = [], []
    for i, (run, label) in enumerate(zip(resolved, spec.labels())):
        scenario, _, structural = parse_scenario(run.text, run.source, run.overrides, run.base_dir)
        if structural or scenario is None:
            problems += [f"runs[{i}].scenario: {p}" for p in structural]
            continue
        config = scenario.diagram_config(scenario.variant(run.variant))
        payload = config.payload_choice()
        spec_payload = resolve_payload(config.arm_model(), payload)
        try:
            base = select_gains(config.arm_model(), config.gains, spec_payload, config.custom_gains, config.gain_file,
                                config.setpoint_weight).gains
        except ValueError as error:
            problems.append(f"runs[{i}]: its gains do not read: {error}")
            continue
        if not run.target_names:
            problems.append(f"runs[{i}].scenario: {run.scenario} judges no target (segment_targets); a tuning holds "
                            "targets, so each task needs one")
        if not np.array_equal(np.asarray(base.integral_limits), table_integral_limits(config.arm_model())):
            problems.append(f"runs[{i}]: its gains' integral limits are not Table B.3's; a candidate runs as custom "
                            "gains, which take Table B.3's")
        tasks.append(TaskRun(label=label, scenario=run.scenario, variant=run.variant, set=list(spec.runs[i].set),
                             payload=payload, payload_name=spec_payload.name if spec_payload is not None else "none",
                             payload_mass_kg=0.0 if spec_payload is None else float(spec_payload.mass_kg),
                             base=base, targets=list(run.target_names), arm=config.arm_model()))
    by_payload: dict = {}
    for i, task in enumerate(tasks):
        first = by_payload.setdefault(task.payload_name, (i, task))
        if first[1] is not task and not _same(first[1].base, task.base):
            problems.append(f"runs[{i}]: it carries the {task.payload_name} payload as runs[{first[0]}] does, with "
                            "other gains: a gain schedule has one table per payload")
    if problems:
        raise TuneSpecError(spec.name, [_locate(spec, p) for p in problems])
    return tasks


def _same(a: JointGains, b: JointGains) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("kp", "ki", "kd1", "kd2"))


def payload_tasks(tasks: List[TaskRun]) -> dict:
    """payload name -> its first task (the gain schedule's entries)."""
    out = {}
    for task in tasks:
        out.setdefault(task.payload_name, task)
    return out


def margin_floors(spec: TuneSpec, tasks: List[TaskRun]) -> dict:
    """payload name -> (floor Margins, base Margins) (module docstring, 2)."""
    out = {}
    for name, task in payload_tasks(tasks).items():
        base = loop_margins(task.arm, task.payload, task.base)
        floor = spec.constraints.margin_floor
        phase = base.phase_deg if floor.phase_deg is None else np.full(len(base.phase_deg), floor.phase_deg)
        gain = base.gain if floor.gain_margin is None else np.full(len(base.gain), floor.gain_margin)
        out[name] = (Margins(phase, gain), base)
    return out


class TuningProblem:
    """The spec's search as ``tuning.search`` takes it: the parametrisation, the analytic check, the gains."""

    def __init__(self, spec: TuneSpec, tasks: List[TaskRun], floors: Optional[dict] = None):
        self.spec, self.tasks = spec, tasks
        self.parametrisation: Parametrisation = build_parametrisation(spec.gains.kind, spec.gains.parameters)
        self.floors = floors if floors is not None else margin_floors(spec, tasks)
        self._margins: dict = {}

    def start(self) -> dict:
        return self.parametrisation.start(self.tasks[0].base)

    def gains(self, values: dict) -> dict:
        """payload name -> the candidate's gains."""
        return {name: self.parametrisation.gains(values, t.base, t.payload, t.arm)
                for name, t in payload_tasks(self.tasks).items()}

    def margins(self, payload_name: str, gains: JointGains) -> Margins:
        # KD1 multiplies only q_desired: it moves no loop margin, so it is not part of the key
        key = (payload_name,) + tuple(tuple(np.round(getattr(gains, f), 12)) for f in ("kp", "ki", "kd2"))
        if key not in self._margins:
            task = payload_tasks(self.tasks)[payload_name]
            self._margins[key] = loop_margins(task.arm, task.payload, gains)
        return self._margins[key]

    def analytic(self, values: dict) -> list[str]:
        """The margin floor's problems of a candidate (checked before it is run)."""
        problems = []
        for name, gains in self.gains(values).items():
            m = self.margins(name, gains)
            floor = self.floors[name][0]
            for j in range(len(m.phase_deg)):
                if not (m.phase_deg[j] >= floor.phase_deg[j] - MARGIN_TOLERANCE):
                    problems.append(f"{name}: joint {j + 1} phase margin {m.phase_deg[j]:.1f} deg < floor "
                                    f"{floor.phase_deg[j]:.1f}")
                if not (m.gain[j] >= floor.gain[j] * (1 - MARGIN_TOLERANCE)):
                    problems.append(f"{name}: joint {j + 1} gain margin {m.gain[j]:.3g} < floor {floor.gain[j]:.3g}")
        return problems

    def overrides(self, values: dict) -> list:
        """Per task, the overrides that run the candidate."""
        gains = self.gains(values)
        return [candidate_overrides(gains[t.payload_name]) for t in self.tasks]

    def base_overrides(self) -> list:
        return [candidate_overrides(t.base) for t in self.tasks]

    def constraints(self) -> Constraints:
        c = self.spec.constraints
        return Constraints(actuator_peak_max=c.actuator_peak_max, loop_gain_below=c.loop_gain_below,
                           allow_runaway_stops=c.allow_runaway_stops)


def tune(problem: TuningProblem, evaluate_search: Callable, evaluate_held_out: Callable, log=print) -> dict:
    """The search on the search draws, then the validation on the held-out draws: the engine-free core.

    ``evaluate_search(candidates, stage)``: per candidate (a list of per-task
    overrides), its DrawOutcome per search draw. ``evaluate_held_out(candidates)``:
    the same on the held-out draws; it is called once, after the proposal is
    fixed (the search cannot see what it returns).
    """
    spec = problem.spec

    def on_search_draws(values_list, stage):
        return evaluate_search([problem.overrides(v) for v in values_list], stage)

    result = search(problem.parametrisation.parameters, problem.start(), on_search_draws, problem.analytic,
                    problem.constraints(), samples=spec.search.samples, refine=spec.search.refine,
                    seed=spec.search.seed, objective=spec.objective.kind, margin=spec.objective.margin, log=log)
    held = None
    if result.best is not None:
        candidates = [problem.overrides(result.best.values)] + ([problem.base_overrides()] if spec.validate_baseline else [])
        outcomes = evaluate_held_out(candidates)
        held = {"tuned": outcomes[0], "base": outcomes[1] if spec.validate_baseline else None}
    return {"search": result, "held_out": held}


# --------------------------------------------------------------------------
# On the engine, with the outputs
# --------------------------------------------------------------------------
def run_tuning(spec: TuneSpec, spec_path: Path, spec_bytes: bytes, out_dir: Path, client, resume: bool = False,
               workers: Optional[int] = None, log=print) -> dict:
    """The whole tuning on the engine (module docstring); writes the outputs and returns tune.json's document."""
    out_dir = check_folder_path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()) and not resume:
        raise UserInputError(f"--out {out_dir}: the folder holds files already; pass --resume to finish that "
                             "tuning, or choose another --out")
    tasks = read_tasks(spec, spec_path.parent)
    problem = TuningProblem(spec, tasks)
    out_dir.mkdir(parents=True, exist_ok=True)
    stages = Stages(spec, spec_path.parent, tasks, out_dir, client, resume, log)
    rows = {}

    def evaluate_search(candidates, stage):
        outcomes, rows["search"] = stages.run(stage, list(enumerate(candidates)), spec.draws.search)
        return outcomes

    def evaluate_held_out(candidates):
        outcomes, rows["held_out"] = stages.run("held-out", list(enumerate(candidates)), spec.draws.held_out)
        return outcomes

    started = datetime.datetime.now(datetime.timezone.utc)
    core = tune(problem, evaluate_search, evaluate_held_out, log=log)
    document = result_document(spec, spec_path, spec_bytes, problem, core, stages, workers, started)
    for entry in document["gain_files"]:
        (out_dir / GAINS_DIR).mkdir(exist_ok=True)
        write_text(out_dir / entry["file"], entry.pop("text"))
    write_json(out_dir / RESULT_FILE, document)
    write_text(out_dir / REPORT_FILE, tune_markdown(document))
    return document


def _interval(successes: int, n: int) -> list:
    return [float(v) for v in wilson_interval(successes, n)] if n else [math.nan, math.nan]


def _set_summary(outcomes, margin: float) -> dict:
    """P, its interval and the stops on a set of draws; the actuator and loop-gain peaks over the draws that ran
    to the end (a stopped run's are the runaway the monitor stopped)."""
    holding = sum(o.holds_with(margin) for o in outcomes)
    finished = [o for o in outcomes if not o.stopped]
    return {"draws": len(outcomes), "holding": holding, "p": holding / len(outcomes) if outcomes else math.nan,
            "interval": _interval(holding, len(outcomes)), "runaway_stops": sum(o.stopped for o in outcomes),
            "failed": sum(o.failed for o in outcomes),
            "worst_margin": min((o.margin for o in outcomes if math.isfinite(o.margin)), default=math.nan),
            "actuator_peak": max((o.actuator_peak for o in finished if math.isfinite(o.actuator_peak)), default=math.nan),
            "loop_gain_peak": max((o.loop_gain_peak for o in finished if math.isfinite(o.loop_gain_peak)),
                                  default=math.nan)}


def paired(tuned, base, margin: float) -> dict:
    """Draw by draw on the held-out set: both hold, only the tuned gains, only the base gains, neither; McNemar's
    exact p (the discordant draws, binomial at 1/2)."""
    a = [o.holds_with(margin) for o in tuned]
    b = [o.holds_with(margin) for o in base]
    only_tuned = sum(x and not y for x, y in zip(a, b))
    only_base = sum(y and not x for x, y in zip(a, b))
    discordant = only_tuned + only_base
    p = float(binomtest(only_tuned, discordant, 0.5).pvalue) if discordant else 1.0
    return {"both": sum(x and y for x, y in zip(a, b)), "only_tuned": only_tuned, "only_base": only_base,
            "neither": sum(not x and not y for x, y in zip(a, b)), "mcnemar_p": p}


def _candidate_row(e: Evaluation, margin: float) -> dict:
    return {"index": e.index, "stage": e.stage, "values": e.values, "ran": e.ran, "feasible": e.feasible,
            "analytic_problems": e.analytic_problems, "violations": e.violations,
            "predicted_score": e.predicted_score, **({"search": _set_summary(e.outcomes, margin),
                                                      "mean_margin": e.mean_margin()} if e.ran else {})}


def result_document(spec, spec_path, spec_bytes, problem: TuningProblem, core: dict, stages, workers, started) -> dict:
    result: SearchResult = core["search"]
    margin = spec.objective.margin
    best = result.best
    sha = hashlib.sha256(spec_bytes).hexdigest()
    draws = spec.draws
    provenance = {
        "spec": spec_path.name, "spec_sha256": sha, "name": spec.name,
        "parametrisation": spec.gains.kind, "parameters": [dataclasses.asdict(p) for p in problem.parametrisation.parameters],
        "objective": {"kind": spec.objective.kind, "margin": margin},
        "constraints": dataclasses.asdict(spec.constraints),
        "search_draws": dataclasses.asdict(draws.search), "held_out_draws": dataclasses.asdict(draws.held_out),
        "draw_parameters": [p.name or p.path for p in draws.parameters],
        "search": dataclasses.asdict(spec.search), "set": list(spec.set),
        "tasks": [{"label": t.label, "scenario": t.scenario, "variant": t.variant, "payload": t.payload_name,
                   "targets": t.targets, "base_gains": t.base.source} for t in problem.tasks],
        "runs": stages.runs_total, "runs_this_invocation": stages.runs_done,
        "wall_time_s_this_invocation": stages.wall_time_s, "wall_time_s": stages.total_wall_time_s,
        "workers": workers,
        "started": started.isoformat(timespec="seconds"),
        "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    document = {"provenance": provenance, "candidates": [_candidate_row(e, margin) for e in result.evaluations],
                "start": result.evaluations[0].values if result.evaluations else None,
                "best": None, "held_out": None, "schedule": [], "gain_files": []}
    if best is None:
        document["outcome"] = NO_FEASIBLE
        return document
    document["outcome"] = "tuned"
    document["best"] = {"index": best.index, "stage": best.stage, "values": best.values,
                        "search": _set_summary(best.outcomes, margin)}
    held = core["held_out"]
    document["held_out"] = {"tuned": _set_summary(held["tuned"], margin),
                            "base": None if held["base"] is None else _set_summary(held["base"], margin),
                            "paired": None if held["base"] is None else paired(held["tuned"], held["base"], margin)}
    start = result.evaluations[0]
    document["start_search"] = _set_summary(start.outcomes, margin) if start.ran else None
    document["start_is_base"] = all(_same(g, payload_tasks(problem.tasks)[name].base)
                                    for name, g in problem.gains(start.values).items())
    pose_q = problem.tasks[0].arm.pose(DESIGN_POSE)
    for name, gains in problem.gains(best.values).items():
        task = payload_tasks(problem.tasks)[name]
        floor, base_margins = problem.floors[name]
        tuned = problem.margins(name, gains)
        entry = {"payload": name, "payload_mass_kg": task.payload_mass_kg,
                 "gains": {f: [float(v) for v in getattr(gains, f)] for f in ("kp", "ki", "kd1", "kd2")},
                 "base_gains": {f: [float(v) for v in getattr(task.base, f)] for f in ("kp", "ki", "kd1", "kd2")},
                 "base_source": task.base.source,
                 "margins": tuned.as_dict(), "base_margins": base_margins.as_dict(), "floor": floor.as_dict()}
        document["schedule"].append(entry)
        file = f"{GAINS_DIR}/{spec.name}-{name}.yaml"
        tuning = {"spec": spec_path.name, "spec_sha256": sha, "parametrisation": spec.gains.kind,
                  "values": best.values, "objective": f"{spec.objective.kind}, margin {margin:g}",
                  "search_draws": _draws_text(draws.search), "held_out_draws": _draws_text(draws.held_out),
                  "p_search": document["best"]["search"]["p"], "p_search_interval": document["best"]["search"]["interval"],
                  "p_held_out": document["held_out"]["tuned"]["p"],
                  "p_held_out_interval": document["held_out"]["tuned"]["interval"],
                  "phase_margin_deg": [float(v) for v in tuned.phase_deg], "gain_margin": [float(v) for v in tuned.gain],
                  "floor_phase_margin_deg": [float(v) for v in floor.phase_deg],
                  "floor_gain_margin": [float(v) for v in floor.gain]}
        text = tuned_gain_file_text(gains, f"{spec.name}-{name}", name, task.payload_mass_kg, DESIGN_POSE, pose_q, tuning)
        document["gain_files"].append({"payload": name, "file": file, "text": text})
    return document


def _draws_text(d) -> str:
    return f"{d.kind}, {d.samples} draws, seed {d.seed}"


def _pct(summary: Optional[dict]) -> str:
    if not summary:
        return "-"
    lo, hi = summary["interval"]
    return f"{summary['holding']}/{summary['draws']} ({100 * summary['p']:.0f} %, 95 % [{100 * lo:.0f}, {100 * hi:.0f}])"


def _num(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)) or v == "inf":
        return "inf" if v == "inf" or (isinstance(v, float) and v == math.inf) else "-"
    return f"{v:.{digits}g}"


def tune_markdown(d: dict) -> str:
    """tune.md: what was searched, what holds on the held-out draws, and the gain tables with their margins."""
    p = d["provenance"]
    margin = p["objective"]["margin"]
    lines = [f"# Tuning `{p['name']}` ({p['spec']})", "",
             f"Parametrisation: **{p['parametrisation']}** over "
             + ", ".join(f"`{q['name']}` [{q['low']:g}, {q['high']:g}]" for q in p["parameters"]) + ".",
             f"Objective: {p['objective']['kind']} of every judged target holding"
             + (f" with {100 * margin:.0f} % to spare" if margin else "") + f", on {p['search_draws']['samples']} "
             f"search draws ({p['search_draws']['kind']}, seed {p['search_draws']['seed']}) of "
             f"{len(p['draw_parameters'])} model-error, sensor and sea parameters; validated on "
             f"{p['held_out_draws']['samples']} held-out draws (seed {p['held_out_draws']['seed']}) the search never saw.",
             f"Tasks: " + "; ".join(f"{t['label']} ({t['scenario']}/{t['variant']}, {t['payload']} payload, targets "
                                    f"{', '.join(t['targets'])})" for t in p["tasks"]) + ".",
             f"Runs: {p['runs']} on the engine in {p.get('wall_time_s', 0.0) / 3600:.2f} h of wall time in all "
             f"({p['runs_this_invocation']} runs and {p['wall_time_s_this_invocation'] / 60:.1f} min by the latest "
             "invocation, on " + (f"{p['workers']} local workers" if p['workers'] else "the cluster's workers") + ").",
             ""]
    if d["outcome"] != "tuned":
        lines += [f"**{NO_FEASIBLE.capitalize()}**: no gain file is written. The candidates and why each was refused:", ""]
    else:
        b, h = d["best"], d["held_out"]
        lines += ["## What holds", "", "| gains | search draws | held-out draws | runaway stops (held-out) |",
                  "|---|---|---|---|",
                  f"| tuned (candidate {b['index']}, {b['stage']}) | {_pct(b['search'])} | {_pct(h['tuned'])} | "
                  f"{h['tuned']['runaway_stops']} |"]
        start_text = ", ".join(f"{v:.4g}" for v in d["start"].values())
        base_search = _pct(d.get("start_search")) if d.get("start_is_base") else "-"
        if not d.get("start_is_base"):
            lines.append(f"| start (candidate 0: {start_text}) | {_pct(d.get('start_search'))} | - | - |")
        if h["base"] is not None:
            lines.append(f"| base (the runs' own gains) | {base_search} | {_pct(h['base'])} | "
                         f"{h['base']['runaway_stops']} |")
            pr = h["paired"]
            lines += ["", f"Paired on the held-out draws: both hold on {pr['both']}, only the tuned gains on "
                          f"{pr['only_tuned']}, only the base gains on {pr['only_base']}, neither on {pr['neither']} "
                          f"(McNemar's exact p = {pr['mcnemar_p']:.3g})."]
        lines += ["", "Tuned values: " + ", ".join(f"`{k}` = {v:.4g}" for k, v in b["values"].items())
                  + f"; the start: {start_text}"
                  + (" (the runs' own gains)." if d.get("start_is_base") else
                     " (the first task's base gains, mapped onto the parametrisation; not every task's own).")
                  + "", ""]
        for s in d["schedule"]:
            lines += [f"## Gains for the {s['payload']} payload ({s['payload_mass_kg']:g} kg)", "",
                      f"Base: {s['base_source']}.", "",
                      "| joint | Kp | KI | KD1 | KD2 | base KD1 | phase margin, deg (base; floor) | gain margin (base; floor) |",
                      "|---|---|---|---|---|---|---|---|"]
            g, m, bm, fl = s["gains"], s["margins"], s["base_margins"], s["floor"]
            for j in range(len(g["kp"])):
                lines.append(f"| {j + 1} | {g['kp'][j]:.4g} | {g['ki'][j]:.4g} | {g['kd1'][j]:.4g} | {g['kd2'][j]:.4g} | "
                             f"{s['base_gains']['kd1'][j]:.4g} | {m['phase_deg'][j]:.1f} ({bm['phase_deg'][j]:.1f}; "
                             f"{fl['phase_deg'][j]:.1f}) | {_num(m['gain_margin'][j])} ({_num(bm['gain_margin'][j])}; "
                             f"{_num(fl['gain_margin'][j])}) |")
            lines.append("")
        lines += ["Gain files: " + ", ".join(f"`{e['file']}`" for e in d["gain_files"])
                  + ". Run one with `--set diagram.gains=file --set diagram.gain_file=FILE`; no default changes.", ""]
    lines += ["## Every candidate", "", "| # | stage | values | P (search) | worst margin | refused or infeasible |",
              "|---|---|---|---|---|---|"]
    for c in d["candidates"]:
        values = ", ".join(f"{v:.3g}" for v in c["values"].values())
        why = "; ".join(c["analytic_problems"][:2] + c["violations"]) or "-"
        lines.append(f"| {c['index']} | {c['stage']} | {values} | {_pct(c.get('search')) if c['ran'] else 'not run'} | "
                     f"{_num(c['search']['worst_margin']) if c['ran'] else '-'} | {why} |")
    return "\n".join(lines) + "\n"
