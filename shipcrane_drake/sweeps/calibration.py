"""``shipcrane calibrate``: the unknowns fitted to a declared fit set of thesis numbers, tested on held-out ones.

A calibration spec (YAML, ``data/calibrations/``) names the unknowns to fit
(``data/unknowns.yaml``, their bounds), the **fit set** and the **held-out
set** (names of :data:`QUANTITIES`: each a thesis number of
``data/thesis_results.yaml`` and the run metric that measures it), a
space-filling design and the number of refinement runs. Every run goes
through the sweep engine (``sweeps.plan``, ``sweeps.sweep``), each stage
into its own sweep folder under ``--out``:

1. ``design/``: the design over the unknowns, on the fit set's runs;
2. ``refine-N/``: a surrogate (``sweeps.surrogate``: RBF models of each fit
   quantity) proposes the loss's minimum within the bounds; it is run for
   real and the surrogate refitted, ``refine`` times;
3. ``default/``: the documented default reading (no override), on the fit
   and held-out runs;
4. ``calibrated/``: the best real point (lowest real loss), on the held-out runs.

The fit loss is the mean of the fit quantities' squared normalised errors
((ours - thesis) / thesis; a "below"/"at least" finding only when it is
missed). It reads the fit set only: a held-out number cannot change the fit.
The result, ``calibration.md``/``.json``, and ``reading.yaml``: a reading
overlay (``scenarios/readings.py``) a user selects with ``--reading FILE``
or a scenario's ``reading:``; it never replaces the documented default. The
committed ``thesis-fit`` result is the bundled reading ``calibrated``.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
from dataclasses import field
from pathlib import Path
from typing import Callable, List

import numpy as np
import yaml

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.files import check_folder_path, write_json, write_text
from shipcrane_drake.model.parameters import DATA_DIR, thesis_results
from shipcrane_drake.schema import build, check_document
from shipcrane_drake.sweeps.plan import check_points, plan_sweep
from shipcrane_drake.sweeps.results import MANIFEST_FILE, finished_points
from shipcrane_drake.sweeps.spec import SweepDesign, SweepParameter, SweepRun, SweepSpec, SweepSpecError
from shipcrane_drake.sweeps.surrogate import UnitBox, fit_surrogate, minimise
from shipcrane_drake.sweeps.sweep import open_sweep_folder, run_sweep
from shipcrane_drake.scenarios.readings import reading_yaml
from shipcrane_drake.scenarios.unknowns import ALL, unknowns_by_name

CALIBRATION_DIR = DATA_DIR / "calibrations"
REPRODUCED_TOLERANCE = 0.2  # a thesis number is reproduced within 20 % of it (ours)
UNRESPONSIVE_FRACTION = 0.8  # "virtually unresponsive": the axis error reaches 80 % of the 1 cm step (ours)
RESOLUTION_STEP_M = 0.01  # Sec. 4.3.3's square wave amplitude
READING_FILE = "reading.yaml"  # the calibrated reading, as an overlay (scenarios/readings.py)
DESIGN_KINDS = ("latin_hypercube", "monte_carlo")  # the designs that take choice unknowns

# run label -> (bundled scenario, variant)
RUNS = {
    "heavy": ("heavy-payload", "compensated"),
    "heavy-uncompensated": ("heavy-payload", "no-friction-compensation"),
    "light": ("light-payload", "compensated"),
    "repeatability": ("repeatability", "compensated"),
    "repeatability-uncompensated": ("repeatability", "no-friction-compensation"),
    "extraction": ("friction-extraction", "compensated"),
    "resolution-uncompensated": ("resolution", "no-friction-compensation"),
}


def _segment(metrics: dict, name: str):
    return next((s["peak_translational_error_m"] for s in metrics.get("segments", []) if s.get("name") == name), None)


def _segment_ratio(base: dict, other: dict):
    """The largest per-segment ratio of peak errors other / base (Fig. 4.5's "in some parts")."""
    ratios = [_segment(other, s["name"]) / s["peak_translational_error_m"] for s in base.get("segments", [])
              if s.get("peak_translational_error_m") and _segment(other, s["name"]) is not None]
    return max(ratios) if ratios else None


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A thesis number and how a run measures it.

    ``kind``: "number" (matched), "below" (a finding: ours must not exceed
    it) or "at_least" (ours must reach it). ``measure(metrics_by_run)`` and
    ``thesis(ThesisResults)`` give the two numbers.
    """

    name: str
    text: str
    source: str
    runs: tuple
    kind: str
    measure: Callable
    thesis: Callable
    unit: str


def _results(name):
    return lambda t: t.results[name]


QUANTITIES = {q.name: q for q in (
    Quantity("heavy_peak", "heavy task, peak error", "Table 4.2", ("heavy",), "number",
             lambda m: m["heavy"]["peak_translational_error_m"],
             lambda t: _results("heavy-payload")(t).peak_translational_m, "m"),
    Quantity("heavy_mean", "heavy task, mean error", "Table 4.2", ("heavy",), "number",
             lambda m: m["heavy"]["mean_translational_error_m"],
             lambda t: _results("heavy-payload")(t).mean_translational_m, "m"),
    Quantity("heavy_insertion", "heavy task, insertion E-F peak", "Table 4.2", ("heavy",), "number",
             lambda m: _segment(m["heavy"], "E-F"),
             lambda t: _results("heavy-payload")(t).segment_peaks_m["E-F"], "m"),
    Quantity("light_peak", "light task, peak error", "Table 4.4", ("light",), "number",
             lambda m: m["light"]["peak_translational_error_m"],
             lambda t: _results("light-payload")(t).peak_translational_m, "m"),
    Quantity("light_mean", "light task, mean error", "Table 4.4", ("light",), "number",
             lambda m: m["light"]["mean_translational_error_m"],
             lambda t: _results("light-payload")(t).mean_translational_m, "m"),
    Quantity("repeatability_mean", "repeatability, mean final error", "Table 4.5", ("repeatability",), "number",
             lambda m: m["repeatability"]["mean_final_error_m"],
             lambda t: _results("repeatability")(t).mean_final_error_m, "m"),
    Quantity("repeatability_max", "repeatability, max final error", "Table 4.5", ("repeatability",), "number",
             lambda m: m["repeatability"]["max_final_error_m"],
             lambda t: _results("repeatability")(t).max_final_error_m, "m"),
    Quantity("repeatability_mean_uncompensated", "repeatability without compensation, mean", "Table 4.5",
             ("repeatability-uncompensated",), "number",
             lambda m: m["repeatability-uncompensated"]["mean_final_error_m"],
             lambda t: _results("repeatability")(t).mean_final_error_uncompensated_m, "m"),
    Quantity("repeatability_max_uncompensated", "repeatability without compensation, max", "Table 4.5",
             ("repeatability-uncompensated",), "number",
             lambda m: m["repeatability-uncompensated"]["max_final_error_m"],
             lambda t: _results("repeatability")(t).max_final_error_uncompensated_m, "m"),
    Quantity("extraction_error", "extracted friction model, mean error", "Table 4.8", ("extraction",), "number",
             lambda m: m["extraction"]["mean_percent_error"],
             lambda t: _results("friction-extraction")(t).mean_percent_error, "%"),
    Quantity("resolution_unresponsive", "square wave without compensation: axis error (unresponsive at >= 8 mm)",
             "Sec. 4.3.3", ("resolution-uncompensated",), "at_least",
             lambda m: m["resolution-uncompensated"]["peak_axis_error_m"],
             lambda t: UNRESPONSIVE_FRACTION * RESOLUTION_STEP_M if _results("resolution")(t).uncompensated_unresponsive
             else None, "m"),
    Quantity("heavy_orientation", "heavy task, peak orientation error (< 1 deg)", "Sec. 4.3.1", ("heavy",), "below",
             lambda m: m["heavy"]["peak_orientation_error_deg"],
             lambda t: _results("heavy-payload")(t).peak_orientation_below_deg, "deg"),
    Quantity("light_joint6_peak", "light task, joint 6 peak error", "Sec. 4.3.2", ("light",), "number",
             lambda m: m["light"]["peak_joint_error_deg"][5],
             lambda t: _results("light-payload")(t).joint6_peak_error_deg, "deg"),
    Quantity("heavy_uncompensated_ratio", "heavy task without / with compensation, largest segment ratio",
             "Fig. 4.5", ("heavy", "heavy-uncompensated"), "at_least",
             lambda m: _segment_ratio(m["heavy"], m["heavy-uncompensated"]),
             lambda t: _results("heavy-payload")(t).uncompensated_segment_ratio, "-"),
)}
DEFAULT_FIT = ["heavy_peak", "heavy_mean", "heavy_insertion", "light_peak", "light_mean"]


@dataclasses.dataclass
class CalibrationSpec:
    """A calibration: which unknowns, fitted to which thesis numbers, tested on which.

    Attributes:
        name, description: identification.
        unknowns: names of data/unknowns.yaml, or [all]: every unknown that
            moves a run of the fit set.
        fit: the fit set (names of ``QUANTITIES``; default Tables 4.2 and 4.4).
        held_out: the held-out set (default: every other quantity).
        design: the space-filling design (latin_hypercube or monte_carlo).
        refine: real runs at the surrogate's proposed optimum (each refits it).
        set: ``--set`` overrides of every run (e.g. to shorten them in a test).
        recycle_after: as in a sweep spec.
    """

    name: str = ""
    description: str = ""
    unknowns: List[str] = field(default_factory=lambda: [ALL])
    fit: List[str] = field(default_factory=lambda: list(DEFAULT_FIT))
    held_out: List[str] = field(default_factory=list)
    design: SweepDesign = field(default_factory=lambda: SweepDesign(kind="latin_hypercube", samples=40, seed=14))
    refine: int = 3
    set: List[str] = field(default_factory=list)
    recycle_after: int = 0

    def held_out_names(self) -> list[str]:
        return list(self.held_out) or [q for q in QUANTITIES if q not in self.fit]

    def fit_runs(self) -> list[str]:
        return _runs_of(self.fit)

    def held_out_runs(self) -> list[str]:
        return _runs_of(self.held_out_names())

    def fitted_unknowns(self) -> list:
        """The unknowns to fit (``all``: those that move a fit run)."""
        table = unknowns_by_name()
        studies = {RUNS[r][0] for r in self.fit_runs()}
        names = list(table) if self.unknowns == [ALL] else self.unknowns
        return [table[n] for n in names if n in table and (self.unknowns != [ALL] or set(table[n].studies) & studies)]


def _runs_of(names) -> list[str]:
    out = []
    for name in names:
        for run in QUANTITIES[name].runs:
            if run not in out:
                out.append(run)
    return out


def calibration_problems(spec: CalibrationSpec) -> list[str]:
    problems = []
    table = unknowns_by_name()
    fit_studies = {RUNS[r][0] for r in _runs_of([n for n in spec.fit if n in QUANTITIES])}
    if spec.unknowns != [ALL]:
        for i, name in enumerate(spec.unknowns):
            if name not in table:
                problems.append(f"unknowns[{i}]: {name!r} is not an unknown; they are {sorted(table)} (or [all])")
            elif not set(table[name].studies) & fit_studies:
                problems.append(f"unknowns[{i}]: {name!r} moves none of the fit set's runs ({sorted(fit_studies)}): "
                                "the fit cannot see it")
    for key, names in (("fit", spec.fit), ("held_out", spec.held_out)):
        for i, name in enumerate(names):
            if name not in QUANTITIES:
                problems.append(f"{key}[{i}]: {name!r} is not a thesis quantity; they are {sorted(QUANTITIES)}")
    if not spec.fit:
        problems.append("fit: at least one thesis quantity is needed")
    overlap = sorted(set(spec.fit) & set(spec.held_out))
    if overlap:
        problems.append(f"held_out: {overlap} are in the fit set too: a held-out number must not be seen by the fit")
    if not problems and not spec.fitted_unknowns():
        problems.append("unknowns: none of them moves a run of the fit set")
    if spec.design.kind not in DESIGN_KINDS:
        problems.append(f"design.kind: {spec.design.kind!r} must be one of {list(DESIGN_KINDS)}")
    if spec.design.samples < 2:
        problems.append(f"design.samples: {spec.design.samples} must be >= 2")
    if spec.refine < 0:
        problems.append(f"refine: {spec.refine} must be >= 0")
    return problems


def load_calibration_spec(name_or_path: str) -> tuple[CalibrationSpec, Path, bytes]:
    path = Path(name_or_path)
    if not path.is_file():
        bundled = {p.stem: p for p in sorted(CALIBRATION_DIR.glob("*.yaml"))}
        if name_or_path not in bundled:
            raise UserInputError(f"calibration spec {name_or_path!r}: not a file and not a bundled spec; bundled are "
                                 f"{sorted(bundled)}")
        path = bundled[name_or_path]
    data = path.read_bytes()
    check = check_document(data, CalibrationSpec, path.name)
    problems = list(check.problems)
    spec = build(CalibrationSpec, check.data) if check.data is not None and not problems else None
    if spec is not None:
        problems = [check.locate(p) for p in calibration_problems(spec)]
    if problems:
        lines = "\n".join(f"  - {p}" for p in problems)
        raise UserInputError(f"calibration spec {path.name}: {len(problems)} problem(s):\n{lines}")
    spec.name = spec.name or path.stem
    return spec, path, data


# --------------------------------------------------------------------------
# The objective (the fit set only) and the comparison
# --------------------------------------------------------------------------
def residual(kind: str, ours, thesis) -> float:
    """Normalised error of one quantity: (ours - thesis) / thesis; a finding only when missed (NaN: unmeasured)."""
    if ours is None or thesis is None or not math.isfinite(float(ours)):
        return math.nan
    r = (float(ours) - float(thesis)) / abs(float(thesis))
    if kind == "below":
        return max(r, 0.0)
    if kind == "at_least":
        return min(r, 0.0)
    return r


def reproduced(kind: str, ours, thesis) -> bool:
    r = residual(kind, ours, thesis)
    return math.isfinite(r) and (abs(r) <= REPRODUCED_TOLERANCE if kind == "number" else r == 0.0)


def fit_loss(values: dict, fit: list[str], thesis=None) -> float:
    """Mean squared normalised error of the fit set; ``values``: quantity name -> ours (only the fit set is read)."""
    thesis = thesis or thesis_results()
    errors = [residual(QUANTITIES[n].kind, values.get(n), QUANTITIES[n].thesis(thesis)) for n in fit]
    return float(np.mean(np.square(errors))) if errors else math.nan


def measure(names: list[str], metrics_by_run: dict) -> dict:
    """quantity name -> ours, from the runs' metrics.json (None where a run or key is missing)."""
    out = {}
    for name in names:
        q = QUANTITIES[name]
        try:
            value = q.measure(metrics_by_run) if all(metrics_by_run.get(r) for r in q.runs) else None
        except (KeyError, IndexError, TypeError, ZeroDivisionError):
            value = None
        out[name] = None if value is None else float(value)
    return out


STOP_PENALTY = 10.0  # added to the surrogate loss where the stop model says a fit run stops (losses are ~0.01-2)


def propose(box: UnitBox, samples: list[tuple[dict, dict]], fit: list[str], seed: int = 0, thesis=None):
    """(values, predicted loss): the surrogate's minimum of the fit loss within the box.

    ``samples``: (unknown values, fit quantity -> ours) of the real runs so far;
    a sample missing a fit quantity is a point where a fit run was stopped
    (a runaway check) or failed. Those points teach a second model, of the
    stop (1) against a finished run (0): the loss is penalised by
    ``STOP_PENALTY`` x its prediction, so the proposal keeps away from the
    part of the box where the arm cannot do the task, which the quantities'
    models, fitted on finished runs only, cannot see.
    """
    thesis = thesis or thesis_results()
    usable = [(v, y) for v, y in samples if all(y.get(n) is not None for n in fit)]
    if len(usable) < 2:
        raise UserInputError(f"calibrate: only {len(usable)} design point(s) measured every fit quantity; "
                             "the surrogate needs at least 2 (see the design's failed or stopped points)")
    X = np.array([box.encode(v) for v, _ in usable])
    Y = np.array([[y[n] for n in fit] for _, y in usable])
    surrogate = fit_surrogate(X, Y)
    stops = [1.0 if any(y.get(n) is None for n in fit) else 0.0 for _, y in samples]
    stop_model = fit_surrogate(np.array([box.encode(v) for v, _ in samples]), np.array(stops)) if any(stops) else None
    targets = [QUANTITIES[n].thesis(thesis) for n in fit]
    kinds = [QUANTITIES[n].kind for n in fit]

    def loss(x):
        predicted = surrogate.predict(x)[0]
        value = float(np.mean([residual(k, p, t) ** 2 for k, p, t in zip(kinds, predicted, targets)]))
        if stop_model is not None:
            value += STOP_PENALTY * float(np.clip(stop_model.predict(x)[0, 0], 0.0, 1.0))
        return value

    x, value = minimise(loss, box, seed)
    return box.decode(x), value


def plant_assumptions_snippet(values: dict, unknowns) -> dict:
    """The ``plant_assumptions:`` mapping of the fitted unknowns that live there (the reading a user may apply)."""
    prefix = "plant_assumptions."
    return {u.path[len(prefix):]: values[u.name] for u in unknowns if u.path.startswith(prefix) and u.name in values}


# --------------------------------------------------------------------------
# Running the stages through the sweep engine
# --------------------------------------------------------------------------
def _stage_spec(spec: CalibrationSpec, stage: str, runs: list[str], parameters: list, design: SweepDesign) -> SweepSpec:
    return SweepSpec(name=f"{spec.name}-{stage}", description=f"calibration {spec.name}: {stage}",
                     runs=[SweepRun(label=r, scenario=RUNS[r][0], variant=RUNS[r][1]) for r in runs],
                     parameters=parameters, design=design, metrics=["peak_translational_error_m"],
                     set=list(spec.set), recycle_after=spec.recycle_after)


def _design_parameters(unknowns, runs: list[str]) -> list:
    out = []
    for u in unknowns:
        labels = [r for r in runs if RUNS[r][0] in u.studies]
        if labels:
            out.append(build(SweepParameter, u.parameter(labels)))
    return out


def _point_parameters(unknowns, values: dict, runs: list[str]) -> list:
    out = []
    for u in unknowns:
        labels = [r for r in runs if RUNS[r][0] in u.studies]
        if labels:
            value = values[u.name]
            words = isinstance(value, str)
            out.append(SweepParameter(name=u.name, path=u.path, distribution="choice", unit=u.unit, runs=labels,
                                      values=[] if words else [value], choices=[value] if words else []))
    return out


class _Stages:
    """Runs each stage as a sweep in DIR/STAGE on one client; returns metrics by sample and run."""

    def __init__(self, spec, out_dir: Path, client, resume: bool, log):
        self.spec, self.out_dir, self.client, self.resume, self.log = spec, out_dir, client, resume, log
        self.runs_done = 0  # this session
        self.runs_total = 0  # every stage's finished runs, this session's and earlier ones (--resume)

    def run(self, stage: str, runs: list[str], parameters: list, design: SweepDesign) -> list[tuple[dict, dict]]:
        sweep_spec = _stage_spec(self.spec, stage, runs, parameters, design)
        text = yaml.safe_dump(dataclasses.asdict(sweep_spec), sort_keys=True).encode()
        plan = plan_sweep(sweep_spec, f"{self.spec.name}/{stage}", text, Path("."))
        bad = check_points(plan)
        if bad:
            problems = [f"{stage} point {p}: {m}" for p, ms in bad.items() for m in ms]
            raise SweepSpecError(self.spec.name, problems)
        folder = self.out_dir / stage
        resume = self.resume and (folder / MANIFEST_FILE).is_file()
        records = open_sweep_folder(folder, plan, resume, overwrite=False)
        self.log(f"{stage}: {len(plan.points)} run(s) ({len(records)} done before)")
        summary = run_sweep(plan, folder, self.client, records)
        if summary.interrupted:
            raise KeyboardInterrupt
        self.runs_done += summary.ran
        self.runs_total += len(finished_points(folder))
        by_sample: dict = {}
        for record in finished_points(folder).values():
            entry = by_sample.setdefault(record["sample"], ({k: v for k, v in record["values"].items()}, {}))
            if record["status"] in ("ok", "targets_missed") and record.get("metrics_json"):
                entry[1][record["run"]] = record["metrics_json"]
        return [by_sample[k] for k in sorted(by_sample)]


def run_calibration(spec: CalibrationSpec, spec_path: Path, spec_bytes: bytes, out_dir: Path, client,
                    resume: bool = False, log=print) -> dict:
    """Every stage (module docstring); writes DIR/calibration.md, .json and reading.yaml; returns the json."""
    out_dir = check_folder_path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()) and not resume:
        raise UserInputError(f"--out {out_dir}: the folder holds files already; pass --resume to finish that "
                             "calibration, or choose another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    unknowns = spec.fitted_unknowns()
    box = UnitBox(unknowns)
    fit, held = list(spec.fit), spec.held_out_names()
    fit_runs, held_runs = spec.fit_runs(), spec.held_out_runs()
    stages = _Stages(spec, out_dir, client, resume, log)
    evaluated = []  # (values of the unknowns, fit quantities, loss, stage)
    for values, metrics in stages.run("design", fit_runs, _design_parameters(unknowns, fit_runs), spec.design):
        y = measure(fit, metrics)
        evaluated.append((values, y, fit_loss(y, fit), "design"))
    proposals = []
    for i in range(1, spec.refine + 1):
        values, predicted = propose(box, [(v, y) for v, y, _, _ in evaluated], fit, seed=spec.design.seed + i)
        [(_, metrics)] = stages.run(f"refine-{i}", fit_runs, _point_parameters(unknowns, values, fit_runs),
                                    SweepDesign(kind="grid"))
        y = measure(fit, metrics)
        evaluated.append((values, y, fit_loss(y, fit), f"refine-{i}"))
        proposals.append({"stage": f"refine-{i}", "values": values, "predicted_loss": predicted,
                          "loss": evaluated[-1][2]})
        log(f"refine-{i}: surrogate loss {predicted:.4g}, real {evaluated[-1][2]:.4g}")
    finite = [e for e in evaluated if math.isfinite(e[2])]
    if not finite:
        raise UserInputError("calibrate: no run measured every fit quantity (see the stages' results.csv)")
    best_values, best_fit, best_loss, best_stage = min(finite, key=lambda e: e[2])
    [(_, default_metrics)] = stages.run("default", _runs_of(fit + held), [], SweepDesign(kind="grid"))
    [(_, calibrated_metrics)] = stages.run("calibrated", held_runs, _point_parameters(unknowns, best_values, held_runs),
                                           SweepDesign(kind="grid"))
    default_values = measure(fit + held, default_metrics)
    calibrated_values = {**best_fit, **measure(held, calibrated_metrics)}
    result = _result(spec, spec_path, spec_bytes, unknowns, best_values, best_stage, best_loss, evaluated,
                     proposals, default_values, calibrated_values, stages.runs_total, stages.runs_done)
    write_json(out_dir / "calibration.json", result)
    write_text(out_dir / "calibration.md", calibration_markdown(result))
    write_text(out_dir / READING_FILE, reading_text(result))
    return result


def _row(name: str, default, calibrated, thesis) -> dict:
    q = QUANTITIES[name]
    t = q.thesis(thesis)
    r_def, r_cal = residual(q.kind, default, t), residual(q.kind, calibrated, t)
    if not (math.isfinite(r_def) and math.isfinite(r_cal)):
        move = "not measured"
    elif abs(r_cal) < abs(r_def) - 1e-12:
        move = "toward"
    elif abs(r_cal) > abs(r_def) + 1e-12:
        move = "away"
    else:
        move = "unchanged"
    return {"name": name, "text": q.text, "source": q.source, "kind": q.kind, "unit": q.unit, "thesis": t,
            "default": default, "calibrated": calibrated, "residual_default": r_def, "residual_calibrated": r_cal,
            "reproduced_default": reproduced(q.kind, default, t), "reproduced_calibrated": reproduced(q.kind, calibrated, t),
            "moves": move}


def _result(spec, spec_path, spec_bytes, unknowns, best, best_stage, best_loss, evaluated, proposals,
            default_values, calibrated_values, runs_total, runs_done) -> dict:
    import hashlib  # deferred: only the provenance needs it

    thesis = thesis_results()
    fit_rows = [_row(n, default_values.get(n), calibrated_values.get(n), thesis) for n in spec.fit]
    held_rows = [_row(n, default_values.get(n), calibrated_values.get(n), thesis) for n in spec.held_out_names()]
    return {
        "provenance": {"spec": spec_path.name, "spec_sha256": hashlib.sha256(spec_bytes).hexdigest(),
                       "seed": spec.design.seed, "design": dataclasses.asdict(spec.design), "refine": spec.refine,
                       "set": list(spec.set), "fit_set": list(spec.fit), "held_out_set": spec.held_out_names(),
                       "objective": "mean over the fit set of ((ours - thesis) / thesis)^2 (findings: only when missed)",
                       "runs": runs_total, "runs_this_session": runs_done, "points_evaluated": len(evaluated),
                       "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")},
        "unknowns": [{"name": u.name, "path": u.path, "low": u.low, "high": u.high, "options": u.options() or None,
                      "default": u.default, "calibrated": best[u.name]} for u in unknowns],
        "best_stage": best_stage,
        "loss": {"default": fit_loss(default_values, spec.fit), "calibrated": best_loss},
        "proposals": proposals,
        "fit": fit_rows,
        "held_out": held_rows,
        "held_out_reproduced": {"default": sum(r["reproduced_default"] for r in held_rows),
                                "calibrated": sum(r["reproduced_calibrated"] for r in held_rows),
                                "of": len(held_rows)},
        "plant_assumptions": plant_assumptions_snippet(best, unknowns),
        "set": [f"{u.path}={json.dumps(best[u.name])}" for u in unknowns],
    }


def _fmt(value, unit: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if unit == "m":
        return f"{1000 * value:.2f} mm"
    return f"{value:.3g} {unit}".rstrip(" -")


def calibration_markdown(result: dict) -> str:
    p = result["provenance"]
    counts = result["held_out_reproduced"]
    better = counts["calibrated"] > counts["default"]
    lines = [f"# Calibration `{p['spec']}`", "",
             f"Fit set: {', '.join(p['fit_set'])}. Held out (not seen by the fit): {', '.join(p['held_out_set'])}.",
             f"Objective: {p['objective']}. Design {p['design']['kind']} of {p['design']['samples']} points "
             f"(seed {p['seed']}), {p['refine']} refinement run(s); {p['points_evaluated']} points evaluated, "
             f"{p['runs']} runs ({p.get('runs_this_session', p['runs'])} of them by the latest `shipcrane calibrate`). "
             f"Best point: {result['best_stage']}.", "",
             "## Unknowns", "", "| unknown | bounds | default | calibrated |", "|---|---|---|---|"]
    for u in result["unknowns"]:
        bounds = f"{u['options']}" if u["options"] else f"[{u['low']:g}, {u['high']:g}]"
        cal = u["calibrated"] if isinstance(u["calibrated"], str) else f"{u['calibrated']:.4g}"
        lines.append(f"| `{u['name']}` | {bounds} | {u['default']} | {cal} |")
    for title, rows in (("Fit set", result["fit"]), ("Held-out set", result["held_out"])):
        lines += ["", f"## {title}", "", "| result | thesis | default reading | calibrated reading | moves |",
                  "|---|---|---|---|---|"]
        for r in rows:
            mark = {True: " (reproduced)", False: ""}
            lines.append(f"| {r['text']} ({r['source']}) | {_fmt(r['thesis'], r['unit'])} | "
                         f"{_fmt(r['default'], r['unit'])}{mark[r['reproduced_default']]} | "
                         f"{_fmt(r['calibrated'], r['unit'])}{mark[r['reproduced_calibrated']]} | {r['moves']} |")
    lines += ["", f"Fit loss: default {result['loss']['default']:.4g}, calibrated {result['loss']['calibrated']:.4g}.",
              f"Held-out results reproduced (numbers within {REPRODUCED_TOLERANCE:.0%}, findings held): "
              f"default {counts['default']} of {counts['of']}, calibrated {counts['calibrated']} of {counts['of']}.", "",
              "The documented default reading stays the default"
              + (" (the calibrated reading is better on the held-out set: a candidate to discuss, not a replacement)."
                 if better else " (the calibrated reading is not better on the held-out set)."),
              f"To run a study with the calibrated reading: `shipcrane run SCENARIO --reading {READING_FILE}` "
              "(the overlay in this folder), or `reading: FILE` in a scenario; the same values as overrides:", "",
              "```", " ".join(f"--set {s}" for s in result["set"]), "```", ""]
    return "\n".join(lines)


def reading_text(result: dict) -> str:
    """The calibrated reading as an overlay file (scenarios/readings.py): the fitted values and their provenance.

    Only the unknowns of data/unknowns.yaml, within their bounds (the
    overlay's own check); never the default: a scenario's ``reading:`` or
    ``--reading`` selects it.
    """
    p = result["provenance"]
    provenance = {key: p[key] for key in ("spec", "spec_sha256", "seed", "design", "refine", "set", "fit_set",
                                          "held_out_set", "objective", "runs", "runs_this_session",
                                          "points_evaluated", "written")}
    provenance["best_stage"] = result["best_stage"]
    provenance["loss"] = result["loss"]
    provenance["held_out_reproduced"] = result["held_out_reproduced"]
    header = (f"A calibrated reading: shipcrane calibrate {p['spec']} (seed {p['seed']}, {p['points_evaluated']} "
              f"points, {p['runs']} runs).\nFit set: {', '.join(p['fit_set'])}. NOT the default reading: select it "
              "with `reading: NAME` in a scenario or `--reading FILE`.")
    return reading_yaml(provenance, result["plant_assumptions"], header)
