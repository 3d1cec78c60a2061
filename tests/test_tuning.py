"""``shipcrane gains tune``: the search finds a known optimum, honours binding constraints, never sees the
held-out draws, refuses bad specs by field and line, and writes gain files that read back."""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest

from shipcrane_drake.gains.files import read_gain_file, tuned_gain_file_text
from shipcrane_drake.gains.joint_gains import table_gains
from shipcrane_drake.tuning.search import Constraints, DrawOutcome, TuneParameter, search
from shipcrane_drake.tuning.spec import TuneSpecError, load_tune_spec, parse_tune_spec
from shipcrane_drake.tuning.stages import candidate_overrides, draw_outcomes
from shipcrane_drake.tuning.tune import TuningProblem, read_tasks, tune
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

# --------------------------------------------------------------------------
# A one-joint plant with a known optimum
# --------------------------------------------------------------------------
# J q'' + c q' = u, u = Kp (q_d - q) + KD2 (b q_d' - q') (Eq. 2.11 without KI, F(s) = s), stepped at 1 ms.
# On a ramp q_d' = r the steady error is e = r (c - KD2 (b - 1)) / Kp: zero at b* = 1 + c / KD2. Over draws
# of c symmetric about c0, the mean margin 1 - |e| / tol peaks at the median draw: b* = 1 + c0 / KD2.
J, KP, KD2, C0, SPEED, TOL = 1.0, 400.0, 40.0, 10.0, 0.5, 0.01
B_OPTIMUM = 1.0 + C0 / KD2  # 1.25
DRAWS = C0 * (1.0 + 0.4 * np.array([-1.0, -0.5, 0.0, 0.5, 1.0]))  # the viscous friction the plant meets
DT, T_END, RAMP_S = 1e-3, 2.2, 0.2


def one_joint_peak_error(b: float, c: np.ndarray, kp: float = KP) -> np.ndarray:
    """Peak |q_d - q| over the steady ramp (1.5-2.2 s), one value per draw of c (vectorised over the draws)."""
    q = np.zeros_like(c)
    v = np.zeros_like(c)
    qd = 0.0
    peak = np.zeros_like(c)
    for k in range(int(round(T_END / DT))):
        t = k * DT
        vd = SPEED * min(1.0, t / RAMP_S)  # a ramp that starts smoothly enough for the loop
        u = kp * (qd - q) + KD2 * (b * vd - v)
        v = v + DT * (u - c * v) / J
        q = q + DT * v
        qd = qd + DT * vd
        if t >= 1.5:
            peak = np.maximum(peak, np.abs(qd - q))
    return peak


def outcomes_of(peaks: np.ndarray, loop_gain=math.nan) -> list[DrawOutcome]:
    return [DrawOutcome(holds=bool(p <= TOL), margin=float(1.0 - p / TOL), loop_gain_peak=loop_gain) for p in peaks]


def test_the_one_joint_plant_has_the_stated_optimum():
    """The plant itself: at b* every draw's error is r (c - c0) / Kp; at b = 1 the c0 draw misses the target."""
    peaks = one_joint_peak_error(B_OPTIMUM, DRAWS)
    np.testing.assert_allclose(peaks, SPEED * np.abs(DRAWS - C0) / KP, atol=2e-6)
    assert one_joint_peak_error(1.0, np.array([C0]))[0] > TOL


def test_the_search_finds_the_one_joint_optimum_within_0_03():
    calls = []

    def evaluate(candidates, stage):
        calls.append(stage)
        return [outcomes_of(one_joint_peak_error(v["b"], DRAWS)) for v in candidates]

    result = search([TuneParameter("b", 0.0, 2.0)], {"b": 0.36}, evaluate, lambda v: [], Constraints(),
                    samples=8, refine=6, seed=3, log=lambda *_: None)
    assert result.best is not None and result.best.probability(0.0) == 1.0
    assert abs(result.best.values["b"] - B_OPTIMUM) < 0.03, result.best.values
    # the start (the thesis-like weight 0.36) misses on every draw: the search moved away from it
    assert result.evaluations[0].probability(0.0) == 0.0
    assert calls[0] == "design" and calls[1:] == [f"refine-{i}" for i in range(1, 7)]


def test_a_binding_loop_gain_bound_is_honoured():
    """The feed-through loop gain stands in as b / 1.0: with the bound 1.2 the optimum 1.25 is out of reach."""

    def evaluate(candidates, stage):
        return [outcomes_of(one_joint_peak_error(v["b"], DRAWS), loop_gain=v["b"]) for v in candidates]

    result = search([TuneParameter("b", 0.0, 2.0)], {"b": 0.36}, evaluate, lambda v: [],
                    Constraints(loop_gain_below=1.2), samples=8, refine=6, seed=3, log=lambda *_: None)
    assert result.best is not None and result.best.values["b"] < 1.2
    assert any(e.violations and e.values["b"] >= 1.2 for e in result.evaluations)  # it did bind
    assert result.best.values["b"] > 1.1  # and the search still went as far as the bound allows


def phase_margin_deg(kp: float, delay_s: float = 0.01) -> float:
    """Phase margin of L = (KD2 s + kp) e^(-s T) / (J s^2 + C0 s) (a servo delay T), on a dense grid."""
    w = np.logspace(-1, 4, 200_000)
    s = 1j * w
    loop = (KD2 * s + kp) * np.exp(-s * delay_s) / (J * s**2 + C0 * s)
    k = int(np.argmin(np.abs(np.abs(loop) - 1.0)))
    return float(180.0 + np.degrees(np.angle(loop[k])))


def test_a_binding_margin_floor_is_honoured():
    """Kp x scale: a larger Kp shrinks the ramp error but, with the delay, the phase margin: the floor binds."""
    floor = 40.0

    def analytic(values):
        pm = phase_margin_deg(KP * values["kp_scale"])
        return [] if pm >= floor else [f"phase margin {pm:.1f} deg < floor {floor}"]

    def evaluate(candidates, stage):
        return [outcomes_of(one_joint_peak_error(v["b"], DRAWS, kp=KP * v["kp_scale"])) for v in candidates]

    result = search([TuneParameter("b", 0.0, 2.0), TuneParameter("kp_scale", 0.5, 4.0)], {"b": 1.0, "kp_scale": 1.0},
                    evaluate, analytic, Constraints(), samples=10, refine=5, seed=5, log=lambda *_: None)
    assert any(e.analytic_problems for e in result.evaluations)  # the floor bound a part of the box
    assert not any(e.ran for e in result.evaluations if e.analytic_problems)  # refused before any run
    assert result.best is not None and phase_margin_deg(KP * result.best.values["kp_scale"]) >= floor


def test_no_candidate_is_returned_when_every_one_breaks_a_hard_constraint():
    def evaluate(candidates, stage):
        return [[DrawOutcome(holds=True, margin=0.5, actuator_peak=1.5)] for _ in candidates]

    result = search([TuneParameter("b", 0.0, 2.0)], {"b": 1.0}, evaluate, lambda v: [], Constraints(),
                    samples=3, refine=1, seed=1, log=lambda *_: None)
    assert result.best is None
    assert all("actuator peak" in e.violations[0] for e in result.evaluations if e.ran)


# --------------------------------------------------------------------------
# The held-out draws never reach the search
# --------------------------------------------------------------------------
@dataclasses.dataclass
class _Spec:
    search: object
    objective: object
    validate_baseline: bool = True


class _OneJointProblem:
    """The one-joint plant as ``tune`` takes a problem (its ``overrides`` are the values themselves)."""

    def __init__(self):
        self.parametrisation = type("P", (), {"parameters": (TuneParameter("b", 0.0, 2.0),)})()
        self.spec = _Spec(search=type("S", (), {"samples": 6, "refine": 3, "seed": 2})(),
                          objective=type("O", (), {"kind": "probability", "margin": 0.0})())

    def start(self):
        return {"b": 0.36}

    def overrides(self, values):
        return dict(values)

    def base_overrides(self):
        return {"b": 0.36}

    def analytic(self, values):
        return []

    def constraints(self):
        return Constraints()


@pytest.mark.parametrize("held_out_seed", [11, 12])
def test_the_held_out_draws_never_reach_the_search(held_out_seed):
    seen = []

    def evaluate_search(candidates, stage):
        seen.append(("search", stage))
        return [outcomes_of(one_joint_peak_error(c["b"], DRAWS)) for c in candidates]

    def evaluate_held_out(candidates):
        seen.append(("held-out", None))
        held = np.random.default_rng(held_out_seed).uniform(0.6 * C0, 1.4 * C0, 8)
        return [outcomes_of(one_joint_peak_error(c["b"], held)) for c in candidates]

    core = tune(_OneJointProblem(), evaluate_search, evaluate_held_out, log=lambda *_: None)
    assert seen[-1] == ("held-out", None) and [s for s in seen if s[0] == "held-out"] == [("held-out", None)]
    test_the_held_out_draws_never_reach_the_search.proposals[held_out_seed] = core["search"].best.values
    assert len(core["held_out"]["tuned"]) == 8 and len(core["held_out"]["base"]) == 8
    proposals = test_the_held_out_draws_never_reach_the_search.proposals
    if len(proposals) == 2:  # changing the held-out draws leaves the proposal unchanged
        assert proposals[11] == proposals[12]


test_the_held_out_draws_never_reach_the_search.proposals = {}


def test_the_bundled_spec_reads_and_its_draws_are_the_robustness_sweeps():
    """The held-out draws are model-based-robustness's (the same parameters and seed: its committed rows pair)."""
    from shipcrane_drake.sweeps.design import design_rows
    from shipcrane_drake.sweeps.spec import SweepDesign, load_sweep_spec

    spec, path, _ = load_tune_spec("setpoint-weights")
    robustness, _, _ = load_sweep_spec("model-based-robustness")
    assert [p.path for p in spec.draws.parameters] == [p.path for p in robustness.parameters]
    held = dataclasses.replace(robustness, design=SweepDesign(kind=spec.draws.held_out.kind,
                                                              samples=spec.draws.held_out.samples,
                                                              seed=spec.draws.held_out.seed))
    rows, _ = design_rows(held)
    all_rows, _ = design_rows(robustness)
    assert rows == all_rows[: len(rows)]
    tasks = read_tasks(spec, path.parent)
    assert [t.payload_name for t in tasks] == ["heavy", "light"]
    problem = TuningProblem(spec, tasks)
    # KD1 moves no loop margin: the start passes the floor of the thesis design's own margins
    assert problem.analytic(problem.start()) == []


# --------------------------------------------------------------------------
# Specs refused by field and line
# --------------------------------------------------------------------------
GOOD = textwrap.dedent("""\
    name: tiny
    runs:
      - {label: heavy, scenario: heavy-payload, variant: compensated}
    gains:
      kind: setpoint_weight
      parameters:
        - {joints: [1, 2, 3], low: 0.0, high: 1.2}
    draws:
      parameters:
        - {name: mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1}
      search: {samples: 2, seed: 1}
      held_out: {samples: 2, seed: 2}
    search: {samples: 2, refine: 1, seed: 3}
    """)


@pytest.mark.parametrize("old, new, field, line", [
    ("joints: [1, 2, 3]", "joints: [1, 2, 9]", "gains.parameters[0].joints", 7),
    ("low: 0.0, high: 1.2", "low: 1.5, high: 1.2", "gains.parameters[0]", 7),
    ("kind: setpoint_weight", "kind: everything", "gains.kind", 5),
    ("held_out: {samples: 2, seed: 2}", "held_out: {samples: 2, seed: 1}", "draws.held_out.seed", 12),
    ("search: {samples: 2, refine: 1, seed: 3}", "search: {samples: 0, refine: 1, seed: 3}", "search.samples", 13),
    ("path: faults.payload_model.mass_error, low: -0.1", "path: faults.payload_model.mass_error, low: 0.3",
     "draws.parameters[0].low", 10),
])
def test_a_bad_spec_is_refused_with_field_and_line(old, new, field, line):
    assert old in GOOD
    parse_tune_spec(GOOD, "tiny.yaml")  # the unmutated spec reads
    with pytest.raises(TuneSpecError) as error:
        parse_tune_spec(GOOD.replace(old, new), "tiny.yaml")
    assert f"{field} (line {line})" in str(error.value), str(error.value)


def test_a_run_without_targets_is_refused_naming_it(tmp_path):
    spec = parse_tune_spec(GOOD.replace("scenario: heavy-payload, variant: compensated",
                                        "scenario: repeatability"), "tiny.yaml")
    with pytest.raises(TuneSpecError, match=r"runs\[0\]\.scenario \(line 3\).*judges no target"):
        read_tasks(spec, tmp_path)


# --------------------------------------------------------------------------
# The runs' judgement and the gain file
# --------------------------------------------------------------------------
def _record(run, status, meets=1.0, peak=0.01, target=0.02, loop=0.5, share=0.3):
    key = "targets_judged[t]"
    return {"run": run, "status": status, "collected": {
        f"{key}.meets_target": meets, f"{key}.peak_translational_error_m": peak, f"{key}.target_translational_m": target,
        f"{key}.peak_orientation_error_deg": 0.1, f"{key}.target_orientation_deg": 1.0,
        "friedland_park_loop_gain.peak": loop, "actuators.peak_share": share}}


def test_a_draw_is_judged_over_every_task_together():
    from shipcrane_drake.tuning.stages import TaskRun

    tasks = [TaskRun("a", "s", "v", [], "heavy", "heavy", 0.0, table_gains(ARM, "heavy"), ["t"], ARM),
             TaskRun("b", "s", "v", [], "heavy", "heavy", 0.0, table_gains(ARM, "heavy"), ["t"], ARM)]
    ok = draw_outcomes([_record("a@c0", "ok"), _record("b@c0", "ok", peak=0.015, loop=0.9, share=0.7)], tasks)
    assert ok.holds and ok.margin == pytest.approx(0.25) and ok.loop_gain_peak == 0.9 and ok.actuator_peak == 0.7
    missed = draw_outcomes([_record("a@c0", "ok"), _record("b@c0", "targets_missed", meets=0.0, peak=0.03)], tasks)
    assert not missed.holds and missed.margin == pytest.approx(-0.5)
    stopped = draw_outcomes([_record("a@c0", "ok"), _record("b@c0", "stopped")], tasks)
    assert stopped.stopped and not stopped.holds and stopped.margin == -1.0
    assert draw_outcomes([_record("a@c0", "ok")], tasks).failed  # a task's run missing


def test_a_tuned_gain_file_reads_back_with_its_provenance(tmp_path):
    gains = table_gains(ARM, "heavy")
    text = tuned_gain_file_text(gains, "w-heavy", "heavy", 1360.8, "A", np.zeros(6),
                                {"spec": "w.yaml", "values": {"weight_1": 0.9}, "p_held_out": 0.55,
                                 "p_held_out_interval": [0.4, 0.7], "gain_margin": [math.inf] * 6})
    path = tmp_path / "w-heavy.yaml"
    path.write_text(text)
    read = read_gain_file(path)
    for name in ("kp", "ki", "kd1", "kd2"):
        np.testing.assert_array_equal(getattr(read.joint_gains(ARM), name), getattr(gains, name))
    assert read.tuning.values == {"weight_1": 0.9} and read.tuning.p_held_out == 0.55
    assert read.tuning.gain_margin == [math.inf] * 6


def test_the_candidate_overrides_run_exactly_its_gains():
    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.gains.selection import select_gains

    gains = dataclasses.replace(table_gains(ARM, "heavy"), kd1=np.array(table_gains(ARM, "heavy").kd2) * 0.812345678901)
    scenario = load_scenario("heavy-payload", candidate_overrides(gains))
    config = scenario.diagram_config(scenario.variant("compensated"))
    ran = select_gains(ARM, config.gains, None, config.custom_gains, config.gain_file, config.setpoint_weight).gains
    for name in ("kp", "ki", "kd1", "kd2", "integral_limits"):
        np.testing.assert_array_equal(getattr(ran, name), getattr(gains, name))


# --------------------------------------------------------------------------
# On the engine, through the CLI
# --------------------------------------------------------------------------
# GOOD with a second weight (joints 4-6) and runs cut to segment A-B (2 s), which Table 4.1's A-E target
# judges; the rest of the task is not run
TINY = GOOD.replace("    - {joints: [1, 2, 3], low: 0.0, high: 1.2}\n",
                    "    - {joints: [1, 2, 3], low: 0.0, high: 1.2}\n    - {joints: [4, 5, 6], low: 0.0, high: 1.2}\n"
                    ) + 'set: ["duration_s=2.5"]\n'


def test_a_tuning_runs_on_the_engine_resumes_and_writes_a_gain_file_that_runs(tmp_path):
    import json

    from shipcrane_drake.cli.main import main

    assert "joints: [4, 5, 6]" in TINY
    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    out = tmp_path / "out"
    assert main(["gains", "tune", str(spec), "--out", str(out), "--workers", "2"]) == 0
    document = json.loads((out / "tune.json").read_text())
    assert document["outcome"] == "tuned" and document["provenance"]["runs"] == 4 * 2 + 2 * 2
    # every candidate met the same draws: one design, the search draws' seed; the held-out stage another
    rows = {stage: json.loads((out / stage / "sweep.json").read_text())["design"] for stage in ("design", "held-out")}
    assert rows["design"]["seed"] == 1 and rows["held-out"]["seed"] == 2
    gain_file = out / document["gain_files"][0]["file"]
    tuned = read_gain_file(gain_file)
    assert tuned.tuning.values == document["best"]["values"]
    best = document["schedule"][0]["gains"]
    np.testing.assert_array_equal(tuned.kd1, best["kd1"])
    assert "What holds" in (out / "tune.md").read_text()
    # --resume on a finished tuning runs nothing and gives the same proposal
    assert main(["gains", "tune", str(spec), "--out", str(out), "--resume", "--workers", "2"]) == 0
    again = json.loads((out / "tune.json").read_text())
    assert again["provenance"]["runs_this_invocation"] == 0 and again["best"]["values"] == document["best"]["values"]
    # a folder with files is refused without --resume or --overwrite, naming --out
    assert main(["gains", "tune", str(spec), "--out", str(out)]) == 2
