"""Two run labels of a sweep on the same draws, compared draw by draw (issue 15: is the model worth it?).

A sweep that runs two architectures on every draw (``model-based-robustness``:
``thesis`` and ``model-based``) answers more than two P(target holds): on
the same draw, which one is better, and how large must the model's errors
grow before the second stops being better. For a metric where lower is
better (a peak error):

- the draws where one of them was stopped by a runaway check (a stop
  loses: its metrics stop with it and are not compared);
- on the draws where both finished, the paired difference d = y_a - y_b
  (positive: ``b`` better), its median and 5-95 % range, and how many
  draws ``b`` wins (a stop of ``a`` alone counts as a win of ``b``, and the
  reverse), with a Wilson interval;
- each parameter's **magnitude** m in [0, 1]: |x - nominal| / (the largest
  |x - nominal| its bounds allow), the nominal being the exact model: 0 for
  an error whose bounds hold 0, 1 for a scale whose bounds hold 1, else 0
  (a lag);
- the linear fit d = d0 + sum_j s_j m_j: d0 is the advantage of ``b`` with
  the exact model (extrapolated), s_j how much error j eats of it across
  its bounds. Its crossings are where ``b`` **stops being better**: error j
  alone at magnitude -d0 / s_j, and every error together at the common
  magnitude t* = -d0 / sum_j s_j (> 1: beyond the sweep's bounds, an
  extrapolation of a linear fit, said so).

A sweep that reruns another's draws with one change (``estimator-inertia-robustness``
reruns ``model-based-robustness``'s heavy task with another reading) is paired
with it by :func:`with_baseline` (``--baseline DIR``): the other folder's run
labels join this one's, on the samples both ran, once every shared sample's
parameter values are checked equal; a mismatch is an error, never a silent
join of different draws.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from shipcrane_drake.sweeps.statistics import SweepAnalysis, wilson_interval



def nominal_of(parameter: dict) -> float:
    """The exact model's value of a fault parameter (see the module docstring)."""
    low, high = float(parameter.get("low", 0.0)), float(parameter.get("high", 0.0))
    if low <= 0.0 <= high:
        return 0.0
    if low < 1.0 < high:
        return 1.0
    return 0.0


def magnitudes(parameters: list, values: pd.DataFrame) -> pd.DataFrame:
    """Each numeric parameter's |x - nominal| over the largest its bounds allow (0: exact, 1: the worst)."""
    out = {}
    for p in parameters:
        if p.get("distribution") not in ("uniform", "log_uniform", "normal") or p.get("low") is None:
            continue
        nominal = nominal_of(p)
        reach = max(abs(float(p["low"]) - nominal), abs(float(p["high"]) - nominal))
        if reach > 0 and p["name"] in values:
            out[p["name"]] = (pd.to_numeric(values[p["name"]], errors="coerce") - nominal).abs() / reach
    return pd.DataFrame(out, index=values.index)


@dataclasses.dataclass
class PairedComparison:
    a: str
    b: str
    metric: str
    draws: int  # draws that ran both
    a_stopped: int  # draws where a (only) was stopped
    b_stopped: int
    both_stopped: int
    n: int  # draws where both finished with a value: the paired differences
    b_wins: int  # of the draws with a winner: b better, or a alone stopped
    decided: int
    win_low: float
    win_high: float
    median_difference: float  # a - b (positive: b better), the metric's unit
    p5_difference: float
    p95_difference: float
    intercept: float  # d0: d with every error at 0 (the fit's extrapolation)
    slopes: dict  # parameter -> s_j: change of d from its magnitude 0 to 1
    r2: float
    crossings: dict  # parameter -> the magnitude of it alone at which d = 0 (NaN: it does not close the gap)
    common_crossing: float  # t*: every error at this magnitude closes the gap (NaN: they do not)

    def strongest(self, count: int = 3) -> list:
        """The errors that eat most of b's advantage (most negative s_j)."""
        return [k for k, v in sorted(self.slopes.items(), key=lambda kv: kv[1]) if v < 0][:count]


def _fit(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    A = np.column_stack([np.ones(len(y)), x])
    b, *_ = np.linalg.lstsq(A, y, rcond=None)
    residual = y - A @ b
    total = float(((y - y.mean()) ** 2).sum())
    return b, (1.0 - float(residual @ residual) / total) if total > 0 else math.nan


FINISHED = ("ok", "targets_missed")
SAME_DRAW_RTOL = 1e-12  # the two folders' CSV/parquet round trips of one draw agree far closer than this
ROUND_OFF = 1e-9  # relative to the differences' size: a fitted slope below it across the bounds is zero


@dataclasses.dataclass
class Baseline:
    """The other sweep folder whose run labels :func:`with_baseline` joined."""

    name: str  # its spec's name
    directory: str
    labels: list  # the run labels taken from it
    shared_samples: int  # samples both folders ran (their parameter values checked equal)


def _same_values(here: pd.Series, there: pd.Series) -> pd.Series:
    a, b = pd.to_numeric(here, errors="coerce"), pd.to_numeric(there, errors="coerce")
    numeric = a.notna() & b.notna()
    close = pd.Series(np.isclose(a.fillna(0.0), b.fillna(0.0), rtol=SAME_DRAW_RTOL, atol=0.0), index=here.index)
    return (numeric & close) | (~numeric & (here.astype(str) == there.astype(str)))


def _plain(value):
    return value.item() if hasattr(value, "item") else value


def _draws(table: pd.DataFrame, columns: list) -> pd.DataFrame:
    """One row per sample: its parameter values (every run label of a sweep shares a sample's draw)."""
    return table.drop_duplicates("sample").set_index("sample")[columns]


def with_baseline(analysis: SweepAnalysis, baseline: SweepAnalysis) -> tuple[SweepAnalysis, Baseline]:
    """``analysis`` with ``baseline``'s run labels added to its results table, for :func:`paired_comparison`
    across two folders; ValueError when the two did not sample the same draws or share a run label.

    Only the results table grows: the statistics per run label (``run_labels``,
    distributions, targets) stay this sweep's own; the baseline's are in its own
    sweep.md."""
    here = [p["name"] for p in analysis.parameters]
    there = [p["name"] for p in baseline.parameters]
    if set(here) != set(there):
        raise ValueError(f"--baseline {baseline.directory}: its parameters differ from this sweep's "
                         f"(only here: {sorted(set(here) - set(there))}, only there: {sorted(set(there) - set(here))}); "
                         "a paired comparison needs the same draws")
    shared = sorted(set(analysis.run_labels) & set(baseline.run_labels))
    if shared:
        raise ValueError(f"--baseline {baseline.directory}: run label(s) {shared} are in both sweeps; "
                         "a paired comparison needs each label to name one set of runs")
    columns = [f"p:{name}" for name in here]
    mine, theirs = _draws(analysis.results, columns), _draws(baseline.results, columns)
    samples = mine.index.intersection(theirs.index)
    if not len(samples):
        raise ValueError(f"--baseline {baseline.directory}: the two sweeps ran no sample in common")
    for column in columns:
        same = _same_values(mine.loc[samples, column], theirs.loc[samples, column])
        if not same.all():
            sample = same.index[~same.to_numpy()][0]
            raise ValueError(
                f"--baseline {baseline.directory}: sample {sample}'s {column[2:]} is {_plain(mine.loc[sample, column])!r} "
                f"here and {_plain(theirs.loc[sample, column])!r} there; the two sweeps did not sample the same draws "
                "(same parameters, design, samples and seed)")
    joined = pd.concat([analysis.results, baseline.results[baseline.results["sample"].isin(samples)]],
                       ignore_index=True, sort=False)
    record = Baseline(baseline.manifest.get("spec_name", baseline.directory.name), str(baseline.directory),
                      list(baseline.run_labels), int(len(samples)))
    return dataclasses.replace(analysis, results=joined), record


def paired_comparison(analysis: SweepAnalysis, a: str, b: str, metric: str) -> PairedComparison:
    """``b`` against ``a`` on ``metric`` (lower is better), draw by draw; ValueError naming an unknown label."""
    table = analysis.results
    for label in (a, b):
        if label not in set(table["run"]):
            raise ValueError(f"{label!r} is not a run label of this sweep (they are {sorted(set(table['run']))})")
    column = f"m:{metric}"
    if column not in table:
        raise ValueError(f"{metric!r} is not a metric of this sweep (they are {analysis.metrics})")
    ra = table[table["run"] == a].set_index("sample")
    rb = table[table["run"] == b].set_index("sample")
    common = ra.index.intersection(rb.index)
    status_a, status_b = ra.loc[common, "status"], rb.loc[common, "status"]
    a_stop, b_stop = status_a == "stopped", status_b == "stopped"
    finished = status_a.isin(FINISHED) & status_b.isin(FINISHED)
    ya = pd.to_numeric(ra.loc[common, column], errors="coerce")
    yb = pd.to_numeric(rb.loc[common, column], errors="coerce")
    d = (ya - yb)[finished]
    d = d[np.isfinite(d.to_numpy(dtype=float))]
    y = d.to_numpy(dtype=float)
    n = len(y)
    only_a = int((a_stop & status_b.isin(FINISHED)).sum())
    only_b = int((b_stop & status_a.isin(FINISHED)).sum())
    wins, decided = int((y > 0).sum()) + only_a, int((y != 0).sum()) + only_a + only_b
    low, high = wilson_interval(wins, decided) if decided else (math.nan, math.nan)
    values = pd.DataFrame({p["name"]: ra.loc[d.index, f"p:{p['name']}"] for p in analysis.parameters
                           if f"p:{p['name']}" in ra}, index=d.index)
    mags = magnitudes(analysis.parameters, values)
    d0, slopes, r2, crossings, common_crossing = math.nan, {}, math.nan, {}, math.nan
    if mags.shape[1] and n >= mags.shape[1] + 2:
        coef, r2 = _fit(mags.to_numpy(dtype=float), y)
        d0 = float(coef[0])
        slopes = {name: float(c) for name, c in zip(mags.columns, coef[1:])}
        # a slope that moves d by less than round-off across the whole bounds is no slope: its
        # "crossing" would be -d0 / 1e-18, a number that only says the fit's last bit was not zero
        eats = -ROUND_OFF * max(float(np.abs(y).max()), abs(d0))
        crossings = {name: (-d0 / s if s < eats and 0 < d0 else math.nan) for name, s in slopes.items()}
        total = sum(slopes.values())
        common_crossing = -d0 / total if total < eats and 0 < d0 else math.nan
    return PairedComparison(
        a, b, metric, len(common), only_a, only_b, int((a_stop & b_stop).sum()), n, wins, decided, low, high,
        float(np.median(y)) if n else math.nan, float(np.percentile(y, 5)) if n else math.nan,
        float(np.percentile(y, 95)) if n else math.nan, d0, slopes, r2, crossings, common_crossing)
