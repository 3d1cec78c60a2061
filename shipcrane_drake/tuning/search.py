"""The robust search of ``shipcrane gains tune``: gains that hold every target over a fixed set of model-error draws.

This module knows nothing of Drake or of the sweep engine. It searches a box
of gain parameters (:class:`TuneParameter`, the unit cube of
``sweeps.surrogate.UnitBox``) with two callables:

* ``analytic(values) -> [problem, ...]``: the hard constraints that need no
  run (the loop margins against their floor, ``gains.loop_analysis``). A
  candidate with a problem is recorded and never run.
* ``evaluate(candidates, stage) -> [[DrawOutcome, ...], ...]``: each
  candidate run on every **search draw** (the same draws for every candidate:
  common random numbers, so two candidates differ by their gains only).

The search: a seeded Latin hypercube of ``samples`` candidates plus the
starting point (the base gains, so the result is never worse on the search
draws than where it started), then ``refine`` rounds in which a surrogate of
the score (RBF, ``sweeps.surrogate``) proposes the next candidate, run for
real. A second surrogate learns where a hard constraint failed after a run (a
runaway stop, an actuator above its limit, the estimator loop gain at or
above its bound) and keeps proposals away from there.

The best candidate is the feasible one (no analytic problem, no post-run
violation on any search draw) with the highest objective, ties broken by
the mean margin. The held-out draws are not an input of this module: a
caller validates the chosen candidate on them after :func:`search` returns.

Per draw, a candidate's **margin** is the smallest of ``1 - peak / target``
over every judged target of every run (translational and orientation): > 0
holds with room, 0 on the target, < 0 misses. A stopped run's margin is -1.
It **holds with margin m** when every judged target holds and margin >= m.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Callable, List, Optional, Sequence

import numpy as np
from scipy.stats import qmc

from shipcrane_drake.sweeps.statistics import wilson_interval
from shipcrane_drake.sweeps.surrogate import UnitBox, fit_surrogate, minimise

__all__ = [
    "OBJECTIVES",
    "Constraints",
    "DrawOutcome",
    "Evaluation",
    "SearchResult",
    "TuneParameter",
    "search",
]

OBJECTIVES = ("probability", "worst_margin")
MARGIN_CLIP = 1.0  # a draw's margin counts in the smooth score within [-1, 1] (a stop is -1)
MARGIN_WEIGHT = 0.5  # the smooth score: objective + this x mean clipped margin (ties and the surrogate's slope)
VIOLATION_PENALTY = 10.0  # the surrogate's score is penalised by this x the predicted chance of a post-run violation
POOL = 2048  # candidates ranked by the surrogate when its optimum fails the analytic check
POOL_CHECKED = 64  # of which at most this many, best first, are checked (a check costs a loop analysis)
SAME_POINT = 1e-3  # a proposal this close (unit cube, max norm) to a point already run is not run again


@dataclasses.dataclass(frozen=True)
class TuneParameter:
    """One searched quantity and its bounds (what ``UnitBox`` reads: name, distribution, low, high)."""

    name: str
    low: float
    high: float
    unit: str = "-"
    distribution: str = "uniform"

    def options(self) -> list:
        return []


@dataclasses.dataclass(frozen=True)
class DrawOutcome:
    """One candidate on one draw: every run of the draw, judged together.

    ``margin``: the smallest ``1 - peak / target`` over the judged targets of
    every run (-1 if a run stopped; NaN if a run failed or judged nothing);
    ``holds``: every judged target held; ``actuator_peak``: the largest
    |command| / limit over the runs (``data/arms/garretson-2005.yaml`` (``actuators``));
    ``loop_gain_peak``: the largest Friedland-Park feed-through loop gain
    (Eq. 3.18; NaN where no estimator runs).
    """

    holds: bool
    margin: float
    stopped: bool = False
    failed: bool = False
    actuator_peak: float = math.nan
    loop_gain_peak: float = math.nan

    def holds_with(self, margin: float) -> bool:
        return bool(self.holds and not self.stopped and not self.failed and math.isfinite(self.margin)
                    and self.margin >= margin - 1e-12)


@dataclasses.dataclass(frozen=True)
class Constraints:
    """The hard constraints checked after the runs (the analytic ones are the ``analytic`` callable's).

    ``actuator_peak_max``: the largest |command| / limit allowed (1: the
    limits themselves); ``loop_gain_below``: the Friedland-Park feed-through
    loop gain must stay below this; ``runaway_stops``: whether a stop on a
    search draw is allowed (false: a candidate with one is infeasible).
    """

    actuator_peak_max: float = 1.0
    loop_gain_below: float = 1.0
    allow_runaway_stops: bool = False

    def violations(self, outcomes: Sequence[DrawOutcome]) -> list[str]:
        """What the outcomes break. Where stops are allowed, a stopped draw is a draw that fails (its margin -1),
        and its actuator peak and loop gain, which are the runaway the monitor stopped, are not read."""
        out = []
        stops = sum(o.stopped for o in outcomes)
        failed = sum(o.failed for o in outcomes)
        if failed:
            out.append(f"{failed} run(s) failed")
        if stops and not self.allow_runaway_stops:
            out.append(f"{stops} runaway stop(s)")
        if self.allow_runaway_stops:
            outcomes = [o for o in outcomes if not o.stopped]
        peaks = [o.actuator_peak for o in outcomes if math.isfinite(o.actuator_peak)]
        if peaks and max(peaks) > self.actuator_peak_max:
            out.append(f"actuator peak {max(peaks):.3g} of its limit > {self.actuator_peak_max:g}")
        gains = [o.loop_gain_peak for o in outcomes if math.isfinite(o.loop_gain_peak)]
        if gains and max(gains) >= self.loop_gain_below:
            out.append(f"estimator loop gain {max(gains):.3g} >= {self.loop_gain_below:g}")
        return out


@dataclasses.dataclass
class Evaluation:
    """A candidate: its parameter values, where it came from, and what its runs gave."""

    index: int
    values: dict
    stage: str
    analytic_problems: List[str]
    outcomes: List[DrawOutcome] = dataclasses.field(default_factory=list)
    violations: List[str] = dataclasses.field(default_factory=list)
    predicted_score: Optional[float] = None

    @property
    def ran(self) -> bool:
        return bool(self.outcomes)

    @property
    def feasible(self) -> bool:
        return self.ran and not self.analytic_problems and not self.violations

    def holding(self, margin: float) -> int:
        return sum(o.holds_with(margin) for o in self.outcomes)

    def probability(self, margin: float) -> float:
        return self.holding(margin) / len(self.outcomes) if self.outcomes else math.nan

    def interval(self, margin: float) -> tuple[float, float]:
        return wilson_interval(self.holding(margin), len(self.outcomes))

    def margins(self) -> np.ndarray:
        return np.array([-MARGIN_CLIP if o.stopped else (o.margin if math.isfinite(o.margin) else -MARGIN_CLIP)
                         for o in self.outcomes])

    def worst_margin(self) -> float:
        return float(self.margins().min()) if self.outcomes else math.nan

    def mean_margin(self) -> float:
        return float(np.clip(self.margins(), -MARGIN_CLIP, MARGIN_CLIP).mean()) if self.outcomes else math.nan

    def objective(self, kind: str, margin: float) -> float:
        return self.probability(margin) if kind == "probability" else self.worst_margin()

    def score(self, kind: str, margin: float) -> float:
        """The objective plus :data:`MARGIN_WEIGHT` x the mean clipped margin: what the surrogate models."""
        return self.objective(kind, margin) + MARGIN_WEIGHT * self.mean_margin()


@dataclasses.dataclass
class SearchResult:
    evaluations: List[Evaluation]
    best: Optional[Evaluation]
    objective: str
    margin: float

    def runs(self) -> int:
        return sum(len(e.outcomes) for e in self.evaluations)


def _rank(e: Evaluation, kind: str, margin: float) -> tuple:
    return (e.objective(kind, margin), e.mean_margin(), -e.index)


def best_of(evaluations: Sequence[Evaluation], kind: str, margin: float) -> Optional[Evaluation]:
    """The feasible candidate with the highest objective (then mean margin; then the earliest)."""
    feasible = [e for e in evaluations if e.feasible]
    return max(feasible, key=lambda e: _rank(e, kind, margin)) if feasible else None


def _propose(box: UnitBox, evaluations: list[Evaluation], analytic, kind: str, margin: float,
             seed: int) -> tuple[Optional[dict], Optional[float]]:
    """(values, predicted score) of the surrogate's best point that passes the analytic check and was not run."""
    ran = [e for e in evaluations if e.ran]
    if len(ran) < 2:
        return None, None
    X = np.array([box.encode(e.values) for e in ran])
    bad = np.array([1.0 if e.violations else 0.0 for e in ran])
    with warnings.catch_warnings():
        # With fewer points than the box's dimensions + 2 the surrogate drops its linear tail (sweeps/surrogate.py);
        # scipy warns that the interpolant may then not be unique: a proposal from few points is a guess, said here.
        warnings.filterwarnings("ignore", message=".*degree.*should not be below", category=UserWarning)
        score_model = fit_surrogate(X, np.array([e.score(kind, margin) for e in ran]))
        violation_model = fit_surrogate(X, bad) if bad.any() else None

    def loss(x):
        value = -float(score_model.predict(x)[0, 0])
        if violation_model is not None:
            value += VIOLATION_PENALTY * float(np.clip(violation_model.predict(x)[0, 0], 0.0, 1.0))
        return value

    tried = np.array([box.encode(e.values) for e in evaluations])

    def usable(x) -> bool:
        if tried.size and np.min(np.max(np.abs(tried - x), axis=1)) < SAME_POINT:
            return False
        return not analytic(box.decode(x))

    x, value = minimise(loss, box, seed)
    if x is not None and usable(x):
        return box.decode(x), -value
    pool = qmc.LatinHypercube(d=len(box.unknowns), rng=np.random.default_rng(seed + 7919)).random(POOL)
    for i in np.argsort([loss(p) for p in pool])[:POOL_CHECKED]:
        if usable(pool[i]):
            return box.decode(pool[i]), -loss(pool[i])
    return None, None


def search(parameters: Sequence[TuneParameter], start: dict, evaluate: Callable, analytic: Callable,
           constraints: Constraints, *, samples: int, refine: int, seed: int,
           objective: str = "probability", margin: float = 0.0, log=print) -> SearchResult:
    """The design then the refinement rounds (module docstring); returns every candidate and the best.

    ``start``: the base gains' parameter values (run first, as candidate 0).
    ``evaluate(list of values, stage)`` returns, per candidate, its outcome on
    every search draw, in the draws' order; ``analytic(values)`` its problems.
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective: {objective!r} is not one of {list(OBJECTIVES)}")
    box = UnitBox(parameters)
    unit = qmc.LatinHypercube(d=len(parameters), rng=np.random.default_rng(seed)).random(samples) if samples else []
    design = [dict(start)] + [box.decode(x) for x in unit]
    evaluations = [Evaluation(i, v, "design", list(analytic(v))) for i, v in enumerate(design)]
    _run(evaluations, evaluate, constraints, "design")
    log(f"design: {sum(e.ran for e in evaluations)} of {len(evaluations)} candidate(s) run "
        f"({sum(bool(e.analytic_problems) for e in evaluations)} refused by the analytic constraints)")
    for i in range(1, refine + 1):
        values, predicted = _propose(box, evaluations, analytic, objective, margin, seed + i)
        if values is None:
            log(f"refine-{i}: no new candidate passes the analytic constraints; the search stops")
            break
        candidate = Evaluation(len(evaluations), values, f"refine-{i}", [], predicted_score=predicted)
        evaluations.append(candidate)
        _run([candidate], evaluate, constraints, f"refine-{i}")
        log(f"refine-{i}: predicted score {predicted:.3f}, real {candidate.score(objective, margin):.3f} "
            f"(P {candidate.probability(margin):.2f}{'; ' + '; '.join(candidate.violations) if candidate.violations else ''})")
    return SearchResult(evaluations, best_of(evaluations, objective, margin), objective, margin)


def _run(evaluations: list[Evaluation], evaluate, constraints: Constraints, stage: str) -> None:
    runnable = [e for e in evaluations if not e.analytic_problems]
    if not runnable:
        return
    results = evaluate([e.values for e in runnable], stage)
    if len(results) != len(runnable):
        raise RuntimeError(f"internal: {stage}: {len(results)} results for {len(runnable)} candidates")
    for e, outcomes in zip(runnable, results):
        e.outcomes = list(outcomes)
        e.violations = constraints.violations(e.outcomes)
