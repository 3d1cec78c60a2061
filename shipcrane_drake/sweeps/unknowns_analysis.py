"""Which unknowns decide each missed thesis result (issue 14): the sensitivity table of an unknowns sweep.

Reads an ``unknowns-sensitivity`` sweep (its manifest and results table,
``sweeps.statistics``) and, for each result of issue 14's table
(:data:`RESULTS`: a thesis number or finding and how the sweep's runs
measure it), gives:

- the **effect across the bounds** of each unknown: the change of the result
  that a least-squares fit on all the unknowns predicts when that unknown
  goes from its low to its high bound (log-uniform ones on log10, as the
  design draws them); for a two-option choice (the profile), the second
  option minus the first; for a many-option choice (the repeatability draw)
  the spread (largest minus smallest) of the per-option means of the fit's
  residuals, since 10 options are too many regressors for a few dozen
  points;
- the strongest unknown (largest absolute effect) and the fit's R^2;
- the range the result reaches over the points, and how many points
  reproduce the thesis (``sweeps.calibration.reproduced``: a number within
  20 %, a finding held).

Only the points whose runs ran to the end count (ok or targets missed); a
point stopped by a runaway check is counted apart, since its metrics stop
with it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Optional

import numpy as np
import pandas as pd

from shipcrane_drake.model.parameters import thesis_results
from shipcrane_drake.sweeps.calibration import QUANTITIES, reproduced
from shipcrane_drake.sweeps.statistics import SweepAnalysis, design_columns

FINISHED = ("ok", "targets_missed")
MANY_OPTIONS = 3  # a choice with this many options or more: residual spread, not regressors


@dataclasses.dataclass(frozen=True)
class Result:
    """A result of issue 14's table: its thesis value, kind and how a point's runs measure it."""

    name: str
    text: str
    source: str
    runs: tuple
    kind: str  # "number", "below" or "at_least" (sweeps.calibration)
    unit: str
    measure: Callable  # {run: {metric: value}} -> value
    thesis: Callable  # ThesisResults -> value


def _quantity(name: str, run: str, metric: str) -> Result:
    q = QUANTITIES[name]
    return Result(name, q.text, q.source, (run,), q.kind, q.unit, lambda m: m[run][metric], q.thesis)


def _repeatability_ratio_thesis(t) -> float:
    r = t.results["repeatability"]
    return r.mean_final_error_uncompensated_m / r.mean_final_error_m


RESULTS = (
    _quantity("heavy_peak", "heavy", "peak_translational_error_m"),
    _quantity("heavy_orientation", "heavy", "peak_orientation_error_deg"),
    _quantity("light_peak", "light", "peak_translational_error_m"),
    _quantity("light_joint6_peak", "light", "peak_joint_error_deg[5]"),
    _quantity("repeatability_mean", "repeatability", "mean_final_error_m"),
    _quantity("repeatability_mean_uncompensated", "repeatability-uncompensated", "mean_final_error_m"),
    Result("repeatability_ratio", "repeatability, without / with compensation (mean final error)", "Table 4.5",
           ("repeatability", "repeatability-uncompensated"), "at_least", "-",
           lambda m: m["repeatability-uncompensated"]["mean_final_error_m"] / m["repeatability"]["mean_final_error_m"],
           _repeatability_ratio_thesis),
    _quantity("extraction_error", "extraction", "mean_percent_error"),
    _quantity("resolution_unresponsive", "resolution-uncompensated", "peak_axis_error_m"),
)


@dataclasses.dataclass
class ResultSensitivity:
    """One row of the sensitivity table."""

    result: Result
    thesis: Optional[float]
    n: int  # points with a value (their runs finished)
    stopped: int  # points where one of its runs was stopped or failed
    low: float
    high: float
    median: float
    reproducing: int  # points that reproduce the thesis
    r2: float
    effects: dict  # unknown -> effect across its bounds (result's unit); NaN: not in the fit
    how: dict  # unknown -> "fit" | "residual spread" | why it is not there
    error: str = ""

    @property
    def strongest(self) -> str:
        finite = {k: abs(v) for k, v in self.effects.items() if math.isfinite(v)}
        return max(finite, key=finite.get) if finite else ""


def point_table(analysis: SweepAnalysis) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(unknowns by sample, the results table)."""
    table = analysis.results
    names = [p["name"] for p in analysis.parameters]
    values = {}
    for sample, rows in table.groupby("sample"):
        values[sample] = {n: next((v for v in rows.get(f"p:{n}", []) if not pd.isna(v)), np.nan) for n in names}
    return pd.DataFrame.from_dict(values, orient="index"), table


def _metrics_of(table: pd.DataFrame, sample, runs, metrics) -> Optional[dict]:
    out = {}
    for run in runs:
        rows = table[(table["sample"] == sample) & (table["run"] == run)]
        if rows.empty or rows.iloc[0]["status"] not in FINISHED:
            return None
        out[run] = {m: float(rows.iloc[0][f"m:{m}"]) if f"m:{m}" in rows else math.nan for m in metrics}
    return out


def _bounds_span(parameter: dict) -> float:
    if parameter.get("distribution") == "log_uniform":
        return math.log10(parameter["high"] / parameter["low"])
    return float(parameter["high"]) - float(parameter["low"])


def _options(parameter: dict) -> list:
    return [str(v) for v in (parameter.get("values") or parameter.get("choices") or [])]


def result_sensitivity(analysis: SweepAnalysis, result: Result, thesis=None) -> ResultSensitivity:
    thesis = thesis or thesis_results()
    target = result.thesis(thesis)
    unknowns, table = point_table(analysis)
    metrics = [m for m in analysis.metrics]
    y = {}
    stopped = 0
    for sample in unknowns.index:
        m = _metrics_of(table, sample, result.runs, metrics)
        if m is None:
            stopped += 1
            continue
        try:
            value = float(result.measure(m))
        except (KeyError, ZeroDivisionError):
            value = math.nan
        if math.isfinite(value):
            y[sample] = value
    parameters = [p for p in analysis.parameters if set(p.get("runs") or result.runs) & set(result.runs)]
    effects = {p["name"]: math.nan for p in parameters}
    how = {p["name"]: "" for p in parameters}
    values = np.array(list(y.values()))
    base = dict(result=result, thesis=target, n=len(y), stopped=stopped,
                low=float(values.min()) if len(y) else math.nan, high=float(values.max()) if len(y) else math.nan,
                median=float(np.median(values)) if len(y) else math.nan,
                reproducing=sum(bool(target is not None and reproduced(result.kind, v, target)) for v in values))
    fitted = [p for p in parameters if len(_options(p)) < MANY_OPTIONS]
    spread = [p for p in parameters if len(_options(p)) >= MANY_OPTIONS]
    x_values = unknowns.loc[list(y)]
    X, owner, skipped = design_columns(fitted, x_values)
    for name, why in skipped:
        how[name] = why
    n = len(y)
    if n < X.shape[1] + 2:
        return ResultSensitivity(**base, r2=math.nan, effects=effects, how=how,
                                 error=f"{n} points with a value for {X.shape[1]} unknowns: too few to fit")
    A = np.column_stack([np.ones(n), X.to_numpy(dtype=float)])
    b, *_ = np.linalg.lstsq(A, values, rcond=None)
    residual = values - A @ b
    total = float(((values - values.mean()) ** 2).sum())
    r2 = 1.0 - float(residual @ residual) / total if total > 0 else math.nan
    coefficient = dict(zip(X.columns, b[1:]))
    for p in fitted:
        name = p["name"]
        if name in coefficient:
            effects[name], how[name] = float(coefficient[name]) * _bounds_span(p), "fit"
        else:
            levels = [c for c in coefficient if owner.get(c) == name]
            if levels:  # a two-option choice: its second option minus its first, whichever the fit's reference
                options = _options(p)
                sign = -1.0 if options and levels[0] == f"{name}={options[0]}" else 1.0
                effects[name], how[name] = sign * float(coefficient[levels[0]]), "fit"
    for p in spread:
        name = p["name"]
        groups = pd.Series(residual, index=list(y)).groupby(x_values[name].astype(str)).mean()
        if len(groups) >= 2:
            effects[name], how[name] = float(groups.max() - groups.min()), "residual spread"
        else:
            how[name] = "one option only over these points"
    return ResultSensitivity(**base, r2=r2, effects=effects, how=how)


def sensitivity_table(analysis: SweepAnalysis, thesis=None) -> list[ResultSensitivity]:
    """The rows of issue 14's table that this sweep's runs measure."""
    labels = set(analysis.run_labels)
    return [result_sensitivity(analysis, r, thesis) for r in RESULTS if set(r.runs) <= labels]
