"""The statistics of a finished sweep folder (`shipcrane sweep analyse`, docs/sweeps.md): numbers only, no plotting.

A sweep folder (``shipcrane sweep SPEC --out DIR``) holds ``sweep.json`` (the
manifest: parameters, design, runs, metrics, targets, points) and one row per
finished point in ``results.parquet`` (read first) or ``results.csv``. Every
statistic is computed per run label (one design row runs once per label):

* :func:`wilson_interval`: the Wilson score interval of a proportion;
* :func:`target_probability`: P(target holds) of each boolean target metric
  over the points that ran (``ok``, ``targets_missed``, ``stopped``; a stopped
  point does not hold whatever its partial metrics say; ``failed`` points are
  excluded and counted), with its Wilson 95 % interval;
* :func:`summarize_metric`: n, mean, std, min, p5, p50, p95, max;
* :func:`standardized_regression`: standardized regression coefficients
  SRC_j = b_j std(x_j) / std(y) of a linear least-squares fit with intercept,
  for any design, with its R^2 (SRCs explain a metric only when R^2 is near 1:
  below :data:`LOW_R2` the analysis says so). Log-uniform parameters are
  regressed on log10(x); choice parameters (and grid ``values`` that are not
  all numbers) are one-hot encoded, the first listed value the reference
  level, one column ``name=value`` per other level;
* :func:`sobol_indices` and :func:`morris_indices`: S1 and ST with their
  confidence intervals (``SALib.analyze.sobol``) and mu*, sigma
  (``SALib.analyze.morris``) when the design is SALib's, from the manifest's
  ``salib_problem`` and the points in sample order; when a point of the
  design failed, is missing or has no value, the indices are not computed
  and ``error`` says why;
* :func:`acting_factors`: which parameters can act on each run label: a
  parameter acts on a run when moving it across its range changes what that
  run simulates (its scenario loaded with the point's ``--set`` overrides,
  exactly as the points were, then resolved into the configuration the
  diagram is built from); no simulation. A parameter that cannot act on a run
  (a deck-motion amplitude on a fixed-base run) is left out of that run's
  regression, indices and rankings, and listed with the reason;
* :func:`analyse_sweep`: all of the above for every run label and metric, in
  one :class:`SweepAnalysis`.

A folder that is not a sweep folder, or has no results, is a
:class:`~shipcrane_drake.errors.UserInputError` (the CLI's exit 2).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
from scipy.stats import norm

from shipcrane_drake.errors import UserInputError
from shipcrane_drake.sweeps.results import read_sessions

MANIFEST_FILE = "sweep.json"
RESULTS_PARQUET = "results.parquet"
RESULTS_CSV = "results.csv"
STATUSES = ("ok", "targets_missed", "stopped", "failed")
RAN = ("ok", "targets_missed", "stopped")  # the points whose metrics count; "failed" ones have none
LOW_R2 = 0.7  # below this, a linear fit leaves too much of the metric unexplained for SRCs to rank factors
SALIB_DESIGNS = ("sobol", "morris")
CONFIDENCE = 0.95

# The unit of a metric from the end of its name (metrics.json's naming: ``peak_translational_error_m``).
_UNIT_SUFFIXES = (("_deg", "deg"), ("_rad", "rad"), ("_mm", "mm"), ("_cm", "cm"), ("_m", "m"), ("_s", "s"),
                  ("_kg", "kg"), ("_nm", "N m"), ("_n", "N"), ("_hz", "Hz"), ("_percent", "%"))


# --------------------------------------------------------------------------
# Small pure functions
# --------------------------------------------------------------------------
def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval (low, high) of a proportion ``successes / n``.

    ``(p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with z the
    two-sided normal quantile of ``confidence`` (1.96 at 95 %). With ``n = 0``
    nothing is known: the interval is the whole range, (0.0, 1.0).
    """
    if not 0 <= successes <= n:
        raise ValueError(f"successes {successes}: must be between 0 and n = {n}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence {confidence}: must be between 0 and 1")
    if n == 0:
        return 0.0, 1.0
    z = float(norm.ppf(0.5 + confidence / 2))
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def metric_unit(metric: str) -> str:
    """The unit of a metric from its name: "m" for ``peak_translational_error_m``,
    "deg" for ``segments[A-B].peak_orientation_error_deg``, "" when its name gives none."""
    last = metric.split(".")[-1].lower()
    return next((unit for suffix, unit in _UNIT_SUFFIXES if last.endswith(suffix)), "")


def metric_label(metric: str, boolean: bool = False) -> str:
    """``metric`` with its unit in parentheses for a title or an axis (``(1 = holds)`` for a target)."""
    unit = "1 = holds" if boolean else metric_unit(metric)
    return f"{metric} ({unit})" if unit else metric


def slug(text: str) -> str:
    """``text`` as a file-name part: runs of characters other than letters, digits, '-', '.' as one '_'."""
    return re.sub(r"[^A-Za-z0-9.-]+", "_", text).strip("_") or "metric"


# --------------------------------------------------------------------------
# Results per statistic
# --------------------------------------------------------------------------
@dataclasses.dataclass
class MetricSummary:
    """The distribution of one metric over the points that ran (finite values only)."""

    metric: str
    n: int
    mean: float
    std: float  # sample standard deviation (ddof = 1; NaN for n < 2)
    min: float
    p5: float
    p50: float
    p95: float
    max: float


@dataclasses.dataclass
class TargetProbability:
    """P(target holds) over the points that ran, with its Wilson interval."""

    target: str
    holds: int
    n: int  # points judged: ok, targets_missed and stopped with a value (stopped: always "does not hold")
    probability: float  # NaN when n = 0
    low: float
    high: float
    stopped: int  # counted in n as "does not hold"
    failed: int  # excluded
    not_judged: int  # ran to the end but the metric is absent (NaN): excluded


@dataclasses.dataclass
class Regression:
    """Standardized regression coefficients of one metric on the parameters."""

    metric: str
    n: int
    r2: float
    coefficients: dict  # column ("name" or "name=value" of a one-hot level) -> SRC
    column_parameter: dict  # column -> its parameter name
    skipped: list  # (parameter, why) not in the fit: constant over the points, or no numbers
    error: Optional[str] = None  # why there is no fit (too few points, constant metric)

    @property
    def explains(self) -> bool:
        """The linear fit explains the metric well enough (R^2 >= LOW_R2) for the SRCs to rank factors."""
        return self.error is None and self.r2 >= LOW_R2

    def importance(self) -> dict:
        """parameter -> |SRC| (a one-hot parameter: the largest |SRC| of its levels)."""
        out = {}
        for column, value in self.coefficients.items():
            name = self.column_parameter[column]
            out[name] = max(out.get(name, 0.0), abs(value))
        return out


@dataclasses.dataclass
class Indices:
    """Sobol' (S1, S1_conf, ST, ST_conf) or Morris (mu_star, mu_star_conf, sigma, mu) indices of one metric."""

    metric: str
    method: str  # "sobol" or "morris"
    names: list
    values: dict  # index name -> list of floats, one per parameter (empty when error)
    error: Optional[str] = None  # why the indices cannot be computed

    @property
    def measure(self) -> str:
        """The index that ranks the factors: ST (Sobol') or mu* (Morris)."""
        return "ST" if self.method == "sobol" else "mu_star"

    def importance(self) -> dict:
        if self.error:
            return {}
        return dict(zip(self.names, (float(v) for v in self.values[self.measure])))


@dataclasses.dataclass
class Throughput:
    """How fast the points ran: their own wall times, and the sweep sessions' elapsed times.

    ``sessions`` are the entries of the folder's ``sessions.json`` (one per
    ``shipcrane sweep`` session that ran points: ``elapsed_s``,
    ``worker_threads``, ``points_ran``); a folder written before that file
    existed has none, and then only the per-worker rate is known.
    """

    points: int
    total_wall_s: float
    mean_wall_s: float
    runs_per_worker_hour: float  # 3600 / mean wall time of a point
    sessions: list = dataclasses.field(default_factory=list)

    @property
    def session_points(self) -> int:
        return sum(int(s.get("points_ran", 0)) for s in self.sessions)

    @property
    def session_elapsed_s(self) -> float:
        return sum(float(s.get("elapsed_s", 0.0)) for s in self.sessions)

    @property
    def runs_per_hour(self) -> float:
        """The sweep's own rate over its sessions (points per elapsed hour); NaN without sessions."""
        elapsed = self.session_elapsed_s
        return 3600.0 * self.session_points / elapsed if elapsed > 0 else math.nan


@dataclasses.dataclass
class ActingFactors:
    """Which parameters can act on one run label (:func:`acting_factors`)."""

    run: str
    acting: list  # parameter names, in the manifest's order
    inert: dict  # parameter name -> why it cannot act on this run
    error: str = ""  # why the check could not be made; then every parameter counts as acting

    def acts(self, name: str) -> bool:
        return name not in self.inert


@dataclasses.dataclass
class SweepAnalysis:
    """Everything :func:`analyse_sweep` computes for one sweep folder; dicts keyed by run label, then metric."""

    directory: Path
    manifest: dict
    results: pd.DataFrame
    results_file: str
    run_labels: list
    metrics: list
    targets: list
    status_counts: dict  # run label -> {status: count, "missing": planned points without a row}
    throughput: Throughput
    distributions: dict  # run -> metric -> MetricSummary
    target_probabilities: dict  # run -> target -> TargetProbability
    regressions: dict  # run -> metric -> Regression
    indices: dict  # run -> metric -> Indices (Sobol'/Morris designs only; else empty)
    failed: pd.DataFrame  # the failed and stopped rows: point, sample, run, status, error
    acting: dict = dataclasses.field(default_factory=dict)  # run -> ActingFactors (none: every parameter acts)

    @property
    def design(self) -> dict:
        return self.manifest.get("design") or {}

    @property
    def parameters(self) -> list:
        return self.manifest.get("parameters") or []

    def inert_parameters(self, run: str) -> dict:
        """parameter name -> why it cannot act on ``run`` (none when every parameter can)."""
        check = self.acting.get(run)
        return dict(check.inert) if check is not None else {}

    def acting_parameters(self, run: str) -> list:
        """The parameters (manifest entries) that can act on ``run``: the ones its rankings rank."""
        inert = self.inert_parameters(run)
        return [p for p in self.parameters if p["name"] not in inert]

    def sensitivity(self, run: str, metric: str) -> tuple[str, dict]:
        """(measure, parameter -> importance) of ``metric`` on ``run``: ST or mu* when
        SALib's indices were computed, else |SRC|. Sorted, largest first; only the
        parameters that can act on ``run``."""
        indices = self.indices.get(run, {}).get(metric)
        if indices is not None and not indices.error:
            measure, scores = indices.measure, indices.importance()
        else:
            regression = self.regressions[run][metric]
            measure, scores = "|SRC|", regression.importance()
        inert = self.inert_parameters(run)
        scores = {name: score for name, score in scores.items() if name not in inert}
        ordered = sorted(scores.items(), key=lambda item: -item[1] if np.isfinite(item[1]) else math.inf)
        return measure, dict(ordered)

    def strongest_parameters(self, metric: str, count: int = 2) -> list:
        """The ``count`` parameters that matter most for ``metric``: the largest importance on any run label
        (each run label's importance of the parameters that can act on it)."""
        best = {}
        for run in self.run_labels:
            for name, score in self.sensitivity(run, metric)[1].items():
                if np.isfinite(score):
                    best[name] = max(best.get(name, 0.0), score)
        return [name for name, _ in sorted(best.items(), key=lambda item: -item[1])][:count]


# --------------------------------------------------------------------------
# The statistics
# --------------------------------------------------------------------------
def summarize_metric(metric: str, values) -> MetricSummary:
    """n, mean, std, min, p5, p50, p95, max of the finite ``values`` (all NaN for none)."""
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if data.size == 0:
        return MetricSummary(metric, 0, *([math.nan] * 7))
    p5, p50, p95 = np.percentile(data, [5, 50, 95])
    return MetricSummary(metric, int(data.size), float(data.mean()),
                         float(data.std(ddof=1)) if data.size > 1 else math.nan,
                         float(data.min()), float(p5), float(p50), float(p95), float(data.max()))


def target_probability(target: str, values, statuses, confidence: float = CONFIDENCE) -> TargetProbability:
    """P(``target`` holds) from one value (1.0 holds, 0.0 does not, NaN absent) and one status per point.

    ``stopped`` points count as "does not hold" (a runaway stop met no target)
    when the target applies to these points at all (some point has a value for
    it: a heavy task's run is not judged by the light task's target);
    ``failed`` points are excluded and counted; a point that ran to the end
    without the metric is excluded as not judged.
    """
    values = np.asarray(values, dtype=float)
    statuses = np.asarray(statuses, dtype=object)
    stopped = (statuses == "stopped") & bool(np.isfinite(values).any())
    finished = np.isin(statuses, ("ok", "targets_missed"))
    judged = finished & np.isfinite(values)
    holds = int(np.sum(judged & (values > 0.5)))
    n = int(np.sum(judged) + np.sum(stopped))
    low, high = wilson_interval(holds, n, confidence)
    return TargetProbability(target, holds, n, holds / n if n else math.nan, low, high, int(np.sum(stopped)),
                             int(np.sum(statuses == "failed")), int(np.sum(finished & ~np.isfinite(values))))


def is_categorical(parameter: dict) -> bool:
    """A choice parameter, or grid ``values`` that are not all numbers: one-hot in the regression."""
    if parameter.get("distribution") == "choice":
        return True
    if parameter.get("distribution") == "values":
        return not all(_is_number(v) for v in parameter.get("values") or [])
    return False


def level_text(value) -> str:
    """A categorical level as text, the same for 4304, 4304.0 and "4304".

    The manifest stores a choice's values as YAML numbers (floats after a round
    trip through JSON) and the points' CSV as written (ints), so comparing
    ``str(v)`` would match no point and drop the parameter from the regression.
    """
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value
    elif _is_number(value):
        number = float(value)
    else:
        return str(value)
    if math.isfinite(number) and number == int(number):
        return str(int(number))
    return repr(number)


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def design_columns(parameters: list, values: pd.DataFrame) -> tuple[pd.DataFrame, dict, list]:
    """The regressors of :func:`standardized_regression` from the parameter values (one column per parameter).

    Returns (regressor columns, column -> parameter name, [(parameter, why skipped)]):
    log-uniform parameters as log10(x); categorical ones one-hot, the first
    listed value the reference level; constant columns skipped.
    """
    columns, owner, skipped = {}, {}, []
    for parameter in parameters:
        name = parameter["name"]
        column = values[name]
        if is_categorical(parameter):
            text = column.map(level_text)
            levels = list(dict.fromkeys(level_text(v) for v in parameter.get("values") or [])) or sorted(text.unique())
            for level in levels[1:]:
                dummy = (text == level).astype(float)
                if dummy.nunique() > 1:
                    columns[f"{name}={level}"] = dummy
                    owner[f"{name}={level}"] = name
            if not any(o == name for o in owner.values()):
                skipped.append((name, "one value only over these points"))
            continue
        numbers = pd.to_numeric(column, errors="coerce").astype(float)
        if parameter.get("distribution") == "log_uniform":
            numbers = np.log10(numbers.where(numbers > 0))
        if not np.all(np.isfinite(numbers)):
            skipped.append((name, "values that are not positive finite numbers"
                            if parameter.get("distribution") == "log_uniform" else "values that are not numbers"))
        elif numbers.nunique() < 2:
            skipped.append((name, "constant over these points"))
        else:
            columns[name] = numbers
            owner[name] = name
    return pd.DataFrame(columns, index=values.index), owner, skipped


def standardized_regression(metric: str, parameters: list, values: pd.DataFrame, y) -> Regression:
    """SRCs of ``y`` on the parameters (``values``: one column per parameter name, one row per point).

    Least squares with an intercept on the points with a finite ``y``;
    SRC_j = b_j std(x_j) / std(y), R^2 = 1 - SS_res / SS_tot.
    """
    y = pd.Series(np.asarray(y, dtype=float), index=values.index)
    keep = np.isfinite(y.to_numpy())
    X, owner, skipped = design_columns(parameters, values[keep])
    y = y[keep].to_numpy()
    n = int(y.size)
    if n < X.shape[1] + 2:
        return Regression(metric, n, math.nan, {}, owner, skipped,
                          f"{n} points with a value for {X.shape[1]} regressors: too few to fit")
    if np.std(y) == 0:
        return Regression(metric, n, math.nan, {}, owner, skipped, "the metric is constant over the points")
    if X.shape[1] == 0:
        return Regression(metric, n, math.nan, {}, owner, skipped, "no parameter varies over the points")
    x = X.to_numpy(dtype=float)
    A = np.column_stack([np.ones(n), x])
    b, *_ = np.linalg.lstsq(A, y, rcond=None)
    residual = y - A @ b
    r2 = 1.0 - float(residual @ residual) / float(((y - y.mean()) ** 2).sum())
    src = b[1:] * x.std(axis=0, ddof=1) / y.std(ddof=1)
    return Regression(metric, n, r2, dict(zip(X.columns, (float(s) for s in src))), owner, skipped)


def salib_problem(manifest: dict) -> dict:
    """The manifest's SALib problem (num_vars, names, bounds) as SALib wants it."""
    problem = manifest.get("salib_problem")
    if not problem:
        raise UserInputError(f"{MANIFEST_FILE}: design {manifest.get('design', {}).get('kind')!r} "
                             "has no salib_problem")
    return {"num_vars": int(problem["num_vars"]), "names": list(problem["names"]),
            "bounds": [list(map(float, b)) for b in problem["bounds"]]}


def sobol_second_order(design: dict, rows: int, num_vars: int) -> bool:
    """Whether a Sobol' design of ``rows`` rows was drawn with second-order indices.

    The design's own ``calc_second_order`` when the manifest gives it; else
    from the row count: N (2D + 2) rows with second order, N (D + 2) without
    (SALib's sampler wants N a power of two: that decides a count both fit;
    second order, SALib's default, when neither does).
    """
    if "calc_second_order" in design:
        return bool(design["calc_second_order"])
    fits = {order: rows % (2 * num_vars + 2 if order else num_vars + 2) == 0 for order in (True, False)}
    if fits[True] != fits[False]:
        return fits[True]
    if fits[True]:
        power = {order: _power_of_two(rows // (2 * num_vars + 2 if order else num_vars + 2)) for order in fits}
        if power[True] != power[False]:
            return power[True]
    return True


def _power_of_two(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0


def _design_output(metric: str, ordered: pd.DataFrame, samples: int, method: str) -> tuple[Optional[np.ndarray], str]:
    """Y in sample order for SALib, or (None, why it cannot be used)."""
    present = ordered[ordered["sample"].between(0, samples - 1)]
    missing = samples - present["sample"].nunique()
    failed = int((present["status"] == "failed").sum())
    y = np.full(samples, np.nan)
    values = present[f"m:{metric}"].to_numpy(dtype=float, copy=True)
    values[(present["status"] == "failed").to_numpy()] = np.nan  # a failed point has no metrics
    y[present["sample"].to_numpy(dtype=int)] = values
    absent = max(int(np.sum(~np.isfinite(y))) - missing - failed, 0)
    if missing or failed or absent:
        reasons = [f"{count} {what}" for count, what in ((failed, "failed"), (missing, "missing (never finished)"),
                                                          (absent, "without a value (NaN)")) if count]
        return None, (f"{method} indices cannot be computed: {', '.join(reasons)} of the {samples} design points; "
                      "SALib's estimators need every point of the design")
    if np.std(y) == 0:
        return None, f"{method} indices cannot be computed: the metric is constant over the design"
    return y, ""


def sobol_indices(metric: str, manifest: dict, rows: pd.DataFrame, seed=None) -> Indices:
    """S1, S1_conf, ST, ST_conf of ``metric`` from one run label's ``rows`` (``SALib.analyze.sobol``)."""
    from SALib.analyze import sobol  # deferred: SALib is imported only for SALib designs

    problem = manifest.get("salib_problem")
    if not problem:
        return Indices(metric, "sobol", [], {}, "Sobol' indices cannot be computed: sweep.json has no salib_problem")
    problem = salib_problem(manifest)
    samples = int(manifest["design"].get("samples") or len(manifest_points(manifest, rows["run"].iloc[0])))
    y, why = _design_output(metric, rows, samples, "Sobol'")
    if y is None:
        return Indices(metric, "sobol", problem["names"], {}, why)
    second = sobol_second_order(manifest["design"], samples, problem["num_vars"])
    try:
        result = sobol.analyze(problem, y, calc_second_order=second, conf_level=CONFIDENCE, seed=seed)
    except (RuntimeError, ValueError) as error:  # SALib's message for a wrong sample count
        return Indices(metric, "sobol", problem["names"], {}, f"Sobol' indices cannot be computed: {error}")
    keys = ("S1", "S1_conf", "ST", "ST_conf")
    return Indices(metric, "sobol", problem["names"], {k: [float(v) for v in result[k]] for k in keys})


def morris_matrix(manifest: dict, run: str) -> np.ndarray:
    """The Morris design X in SALib's sample space, rows in sample order, from the manifest's points.

    Log-uniform parameters back in log10 (SALib drew them there); a
    categorical parameter as the index of its value in its ``values``.
    """
    problem = salib_problem(manifest)
    by_name = {p["name"]: p for p in manifest.get("parameters") or []}
    points = sorted(manifest_points(manifest, run), key=lambda p: p["sample"])
    X = np.empty((len(points), problem["num_vars"]))
    for j, name in enumerate(problem["names"]):
        parameter = by_name.get(name, {})
        for i, point in enumerate(points):
            value = point["values"][name]
            if is_categorical(parameter):
                value = [str(v) for v in parameter["values"]].index(str(value))
            elif parameter.get("distribution") == "log_uniform":
                value = math.log10(value)
            X[i, j] = value
    return X


def morris_indices(metric: str, manifest: dict, rows: pd.DataFrame, seed=None) -> Indices:
    """mu*, mu*_conf, sigma, mu of ``metric`` from one run label's ``rows`` (``SALib.analyze.morris``)."""
    from SALib.analyze import morris  # deferred: SALib is imported only for SALib designs

    if not manifest.get("salib_problem"):
        return Indices(metric, "morris", [], {}, "Morris indices cannot be computed: sweep.json has no salib_problem")
    problem = salib_problem(manifest)
    try:
        X = morris_matrix(manifest, rows["run"].iloc[0])
    except (KeyError, ValueError) as error:  # a point without a parameter's value, or a value not in its list
        return Indices(metric, "morris", problem["names"], {},
                       f"Morris indices cannot be computed: the design cannot be rebuilt from sweep.json's points "
                       f"({type(error).__name__}: {error})")
    y, why = _design_output(metric, rows, X.shape[0], "Morris")
    if y is None:
        return Indices(metric, "morris", problem["names"], {}, why)
    levels = int(manifest["design"].get("levels") or 4)
    try:
        result = morris.analyze(problem, X, y, conf_level=CONFIDENCE, num_levels=levels, seed=seed)
    except (RuntimeError, ValueError) as error:  # SALib's message for a design that is not trajectories
        return Indices(metric, "morris", problem["names"], {}, f"Morris indices cannot be computed: {error}")
    keys = ("mu_star", "mu_star_conf", "sigma", "mu")
    return Indices(metric, "morris", problem["names"], {k: [float(v) for v in result[k]] for k in keys})


# --------------------------------------------------------------------------
# The folder
# --------------------------------------------------------------------------
def manifest_points(manifest: dict, run: str) -> list:
    return [p for p in manifest.get("points") or [] if p.get("run") == run]


def read_manifest(directory: Path) -> dict:
    """``DIR/sweep.json``; UserInputError when the folder is not a sweep folder."""
    directory = Path(directory)
    path = directory / MANIFEST_FILE
    if not directory.is_dir():
        raise UserInputError(f"{directory}: not a folder; give the --out folder of a `shipcrane sweep`")
    if not path.is_file():
        raise UserInputError(f"{directory}: not a sweep folder (no {MANIFEST_FILE}); "
                             "give the --out folder of a `shipcrane sweep`")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise UserInputError(f"{path}: not a readable sweep manifest: {error}") from error
    missing = [key for key in ("design", "parameters", "runs", "metrics", "points") if key not in manifest]
    if not isinstance(manifest, dict) or missing:
        raise UserInputError(f"{path}: not a sweep manifest (missing {', '.join(missing) or 'everything'})")
    return manifest


def read_results(directory: Path) -> tuple[pd.DataFrame, str]:
    """(results table, its file name): results.parquet, else results.csv; UserInputError when neither has rows."""
    directory = Path(directory)
    table, name = None, None
    if (directory / RESULTS_PARQUET).is_file():
        try:
            table, name = pd.read_parquet(directory / RESULTS_PARQUET), RESULTS_PARQUET
        except (OSError, ValueError, ImportError):  # a half-written or unreadable parquet: the CSV has the same rows
            table = None
    if table is None and (directory / RESULTS_CSV).is_file():
        table, name = pd.read_csv(directory / RESULTS_CSV, keep_default_na=True), RESULTS_CSV
    if table is None or table.empty:
        raise UserInputError(f"{directory}: no results yet (no rows in {RESULTS_PARQUET} or {RESULTS_CSV}); "
                             "run or --resume the sweep first")
    missing = [c for c in ("point", "sample", "run", "status") if c not in table.columns]
    if missing:
        raise UserInputError(f"{directory / name}: not a sweep results table (no column {', '.join(missing)})")
    table = table.copy()
    table["error"] = table["error"].astype(object).fillna("").astype(str) if "error" in table.columns else ""
    table["status"] = table["status"].astype(str)
    return table.sort_values(["run", "sample"], kind="stable").reset_index(drop=True), name


def _throughput(table: pd.DataFrame, sessions: list) -> Throughput:
    ran = table[table["status"].isin(RAN)]
    wall = pd.to_numeric(ran.get("wall_time_s", pd.Series(dtype=float)), errors="coerce").dropna()
    mean = float(wall.mean()) if len(wall) else math.nan
    return Throughput(int(len(wall)), float(wall.sum()), mean, 3600.0 / mean if mean > 0 else math.nan,
                      list(sessions))


def _parameter_values(parameters: list, rows: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({p["name"]: rows[f"p:{p['name']}"] for p in parameters if f"p:{p['name']}" in rows},
                        index=rows.index)


# --------------------------------------------------------------------------
# Which parameters can act on a run
# --------------------------------------------------------------------------
# The Scenario fields that reach a run only through ``Scenario.diagram_config`` (the DiagramConfig that
# ``build_diagram`` receives): the rule compares that resolved configuration in their place, so a field
# the resolution does not read (``ship_motion_spec`` when the base is fixed) changes nothing. Every other
# field of the scenario (duration, analysis, targets, ...) is compared as it is.
CONFIG_SOURCE_FIELDS = frozenset({"diagram", "ship_motion", "ship_motion_spec", "sea_state", "variants", "faults",
                                  "plant_assumptions", "start_from", "square_wave", "repeatability", "commands_from",
                                  "reading"})
DECK_MOTION_FIELDS = ("ship_motion_spec", "sea_state")  # read only by the deck motions that use them
_ACTING_CACHE: dict = {}


class _Unresolved(Exception):
    """A point's scenario that cannot be loaded and resolved (its problems)."""


def _plain(value):
    """``value`` as JSON-able data: dataclasses as dicts, arrays as lists, descriptive ``source`` texts dropped."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items() if k != "source"}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    return value


def simulated_configuration(scenario, variant) -> str:
    """What one variant of a loaded scenario simulates and measures, as canonical JSON text.

    The DiagramConfig of ``Scenario.diagram_config`` (the deck motion as the
    ship driver gets it: none for a fixed base, whatever ``ship_motion_spec``
    says; the commands as generated; the faults that replace the diagram's),
    with ``plant_assumptions`` replaced by what they resolve to (the start
    configuration and the friction tables and transmission; ``effective_config``
    has put the rest into the configuration's own fields), and the scenario's
    other fields (:data:`CONFIG_SOURCE_FIELDS` aside). A start taken from
    another scenario's end (``start_from``: a kinematic replay of its commands)
    is named by what the replay is given (that scenario, its last segment,
    pose A's q3) instead of being replayed. Two points simulate the same run
    exactly when their texts are equal.
    """
    start_from = scenario.start_from
    if start_from is not None:  # its start is a kinematic replay of another scenario: named by its inputs, not run
        scenario = copy.copy(scenario)
        scenario.start_from = None
    config = scenario.diagram_config(variant)
    simulated = _plain(config)
    simulated.pop("plant_assumptions", None)
    simulated["start_configuration"] = _plain(config.start_configuration())
    simulated["friction_parameters"] = _plain(config.friction_parameters())
    if start_from is not None:
        simulated["start_q"] = {"replay_of": _plain(start_from), "pose_a_q3_m": scenario.assumptions().pose_a_q3_m}
    measured = {f.name: _plain(getattr(scenario, f.name)) for f in dataclasses.fields(scenario)
                if f.name not in CONFIG_SOURCE_FIELDS}
    return json.dumps({"simulated": simulated, "measured": measured}, sort_keys=True, default=repr)


def _spec_labels(manifest: dict) -> list:
    """The name each run had in its spec (``parameters[].runs`` names runs by it), in the manifest's order."""
    # deferred: the spec and scenario modules load pydrake (seconds); reading a sweep's tables needs neither
    from shipcrane_drake.sweeps.spec import SweepRun, run_label

    spec_runs = (manifest.get("spec") or {}).get("runs") or []
    out = []
    for index, run in enumerate(manifest.get("runs") or []):
        spec_run = spec_runs[index] if index < len(spec_runs) and isinstance(spec_runs[index], dict) else {}
        out.append(spec_run.get("label") or run_label(SweepRun(scenario=str(spec_run.get("scenario", "")),
                                                               variant=str(spec_run.get("variant", ""))))
                   if spec_run else run.get("label", ""))
    return out


def _scenario_of(manifest: dict, run: dict):
    """(YAML text, file name, base_dir) of a run's scenario as ``plan.resolve_runs`` reads it; a file named
    relative to the spec's folder is looked for beside the spec the manifest names (a bundled spec's folder,
    or its path) and then as given. FileNotFoundError or UserInputError when it is not there."""
    # deferred: the scenario and spec modules load pydrake (seconds); reading a sweep's tables needs neither
    from shipcrane_drake.scenarios.scenario import SCENARIO_DIR, resolve_scenario_path
    from shipcrane_drake.sweeps.plan import scenario_name_in
    from shipcrane_drake.sweeps.spec import SWEEP_DIR, bundled_sweeps

    source = Path(str(manifest.get("spec_source") or ""))
    spec_dirs = []
    bundled = bundled_sweeps().get(str(manifest.get("spec_name") or ""))
    if bundled is not None and bundled.name == source.name:
        spec_dirs.append(SWEEP_DIR)
    if str(source) and source.parent != Path("."):
        spec_dirs.append(source.parent)
    name = str(run.get("scenario") or "")
    for spec_dir in spec_dirs:
        if scenario_name_in(name, spec_dir) != name:
            name = scenario_name_in(name, spec_dir)
            break
    path = resolve_scenario_path(name)
    bundled_scenario = path.parent.resolve() == SCENARIO_DIR.resolve()
    return path.read_text(), path.name, None if bundled_scenario else str(path.resolve().parent)


def _settings(parameter: dict, values: list) -> list:
    """The values a parameter is moved to: each level of a categorical or grid one, else its low and its high
    bound (the smallest and largest value the run drew when the spec gives no bound, e.g. an untruncated normal)."""
    if is_categorical(parameter) or parameter.get("distribution") in ("choice", "values"):
        levels = list(parameter.get("values") or [])
        return levels or list(dict.fromkeys(values))
    numbers = [v for v in values if _is_number(v)]
    low = parameter.get("low") if _is_number(parameter.get("low")) else (min(numbers) if numbers else None)
    high = parameter.get("high") if _is_number(parameter.get("high")) else (max(numbers) if numbers else None)
    return [v for v in (low, high) if v is not None]


def _inert_reason(parameter: dict, applies: bool, scenario, variant, labels: list) -> str:
    """Why a parameter whose every setting leaves ``scenario``'s run unchanged cannot act on it, in words."""
    if not applies:
        return f"the spec applies it only to {', '.join(f'`{r}`' for r in parameter.get('runs') or [])}"
    paths = parameter.get("paths") or []
    roots = {path.split(".")[0].split("[")[0] for path in paths}
    if roots and roots <= set(DECK_MOTION_FIELDS):
        choice = (getattr(variant, "ship_motion", None) or getattr(scenario, "ship_motion", "none")) or "none"
        if choice == "none":
            return "fixed base: `ship_motion` is `none`, so the run simulates no deck motion and never reads " \
                   + ", ".join(f"`{root}`" for root in sorted(roots))
        return f"the run's deck motion is `ship_motion: {choice}`, which does not read " \
               + ", ".join(f"`{root}`" for root in sorted(roots))
    return "the configuration the run simulates is the same whatever its value (" \
           + ", ".join(f"`{path}`" for path in paths) + " not used by this run)"


def acting_factors(manifest: dict) -> dict:
    """run label -> :class:`ActingFactors`: which parameters can act on each run of a sweep manifest.

    The rule: a parameter acts on a run when changing it changes what that run
    simulates. For each run, its scenario is loaded with the overrides of a
    point (``plan.manifest_point_overrides``: the run's ``set``, then every
    parameter that applies to the run, through the one load path,
    ``parse_scenario``) and resolved (:func:`simulated_configuration`). The
    reference point is the run's first design point; each parameter in turn is
    moved to its low and to its high bound (each level, for a categorical one),
    the others kept at the reference's values. When no setting changes the
    resolved configuration, the parameter cannot act on the run. A categorical
    parameter may decide what another one reaches (a deck motion choice and its
    amplitudes), so the check is repeated from the first point with each of its
    levels before a parameter is called inert. A run whose scenario cannot be
    read or resolved today has every parameter acting, and ``error`` says why.
    No simulation: a few dozen scenario loads per run (about 15 ms each).
    """
    # deferred: the scenario loaders load pydrake (seconds), which only this check of an analysis needs
    from shipcrane_drake.scenarios.scenario import parse_scenario
    from shipcrane_drake.sweeps.plan import manifest_integer_paths, manifest_point_overrides

    parameters = list(manifest.get("parameters") or [])
    names = [p["name"] for p in parameters]
    out = {}
    try:
        integer_paths = manifest_integer_paths(parameters)
    except Exception:  # noqa: BLE001 - a manifest whose paths the schema cannot walk: checked per point below
        integer_paths = set()
    for run, spec_label in zip(manifest.get("runs") or [], _spec_labels(manifest)):
        label = run.get("label", "")
        points = sorted(manifest_points(manifest, label), key=lambda p: p.get("sample", 0))
        labels = [label, spec_label]
        try:
            text, source, base_dir = _scenario_of(manifest, run)
        except (OSError, UserInputError) as error:
            out[label] = ActingFactors(label, names, {}, f"its scenario cannot be read today: {error}")
            continue
        if not points or not parameters:
            out[label] = ActingFactors(label, names, {}, "" if parameters else "no parameters")
            continue
        key = json.dumps([run, parameters, points[0].get("values"), text, source, base_dir,
                          [p.get("values") for p in points]], sort_keys=True, default=repr)
        if key not in _ACTING_CACHE:
            _ACTING_CACHE[key] = _acting_on_run(label, labels, run, parameters, points, text, source, base_dir,
                                                integer_paths, parse_scenario, manifest_point_overrides)
        out[label] = _ACTING_CACHE[key]
    return out


def _acting_on_run(label, labels, run, parameters, points, text, source, base_dir, integer_paths,
                   parse_scenario, point_overrides) -> ActingFactors:
    names = [p["name"] for p in parameters]
    resolved: dict = {}
    loaded = {}

    def configuration(values: dict) -> str:
        key = json.dumps(values, sort_keys=True, default=repr)
        if key not in resolved:
            overrides = point_overrides(run, parameters, values, integer_paths, labels)
            scenario, _, problems = parse_scenario(text, source, overrides, base_dir)
            if problems or scenario is None:
                raise _Unresolved("; ".join(problems[:3]) or "it cannot be read")
            try:
                variant = scenario.variant(run.get("variant") or scenario.variants[0].name)
                resolved[key] = simulated_configuration(scenario, variant)
            except Exception as error:  # noqa: BLE001 - any problem resolving it: this point cannot be compared
                raise _Unresolved(f"{type(error).__name__}: {error}") from error
            loaded.setdefault("first", (scenario, variant))
        return resolved[key]

    first = dict(points[0].get("values") or {})
    try:
        configuration(first)
    except (_Unresolved, KeyError) as error:
        return ActingFactors(label, names, {}, f"its first point cannot be resolved today: {error}")
    references = [first]
    for parameter in parameters:  # one reference per level of a categorical parameter (the first point with it)
        if is_categorical(parameter) or parameter.get("distribution") == "choice":
            for level in _settings(parameter, [p["values"].get(parameter["name"]) for p in points]):
                here = next((p["values"] for p in points if str(p["values"].get(parameter["name"])) == str(level)),
                            None)
                if here is not None and here not in references:
                    references.append(dict(here))
    inert = {}
    for parameter in parameters:
        name = parameter["name"]
        settings = _settings(parameter, [p["values"].get(name) for p in points])
        acts = False
        for reference in references:
            try:
                base = configuration(reference)
            except (_Unresolved, KeyError):
                continue
            for value in settings:
                try:
                    moved = configuration({**reference, name: value})
                except (_Unresolved, KeyError):
                    acts = True  # a setting that cannot be resolved is not shown to leave the run unchanged
                    break
                if moved != base:
                    acts = True
                    break
            if acts:
                break
        if not acts:
            applies = not parameter.get("runs") or any(x in (parameter.get("runs") or []) for x in labels)
            scenario, variant = loaded["first"]
            inert[name] = _inert_reason(parameter, applies, scenario, variant, labels)
    return ActingFactors(label, [n for n in names if n not in inert], inert)


def _without(indices: Indices, inert: dict) -> Indices:
    """``indices`` without the parameters in ``inert`` (SALib computes them over the whole design)."""
    if indices.error or not inert:
        return indices
    keep = [j for j, name in enumerate(indices.names) if name not in inert]
    return Indices(indices.metric, indices.method, [indices.names[j] for j in keep],
                   {k: [v[j] for j in keep] for k, v in indices.values.items()})


def analyse_sweep(directory) -> SweepAnalysis:
    """Reads ``DIR/sweep.json`` and its results and computes every statistic, per run label."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    table, results_file = read_results(directory)
    metrics = list(manifest["metrics"])
    targets = [t for t in manifest.get("targets") or [] if t in metrics]
    for metric in metrics:
        if f"m:{metric}" not in table.columns:
            table[f"m:{metric}"] = math.nan
    parameters = [p for p in manifest["parameters"] if f"p:{p['name']}" in table.columns]
    labels = [r["label"] for r in manifest["runs"]]
    labels += [r for r in table["run"].unique() if r not in labels]
    kind = (manifest.get("design") or {}).get("kind")
    seed = (manifest.get("design") or {}).get("seed")
    acting = acting_factors(manifest)
    counts, distributions, probabilities, regressions, indices = {}, {}, {}, {}, {}
    for run in labels:
        inert = acting[run].inert if run in acting else {}
        run_parameters = [p for p in parameters if p["name"] not in inert]
        rows = table[table["run"] == run]
        ran = rows[rows["status"].isin(RAN)]
        planned = len(manifest_points(manifest, run))
        counts[run] = {status: int((rows["status"] == status).sum()) for status in STATUSES}
        counts[run]["missing"] = max(planned - rows["sample"].nunique(), 0)
        distributions[run] = {m: summarize_metric(m, ran[f"m:{m}"]) for m in metrics}
        probabilities[run] = {t: target_probability(t, rows[f"m:{t}"], rows["status"]) for t in targets}
        values = _parameter_values(run_parameters, ran)
        regressions[run] = {m: standardized_regression(m, run_parameters, values, ran[f"m:{m}"]) for m in metrics}
        if kind in SALIB_DESIGNS and len(rows):
            compute = sobol_indices if kind == "sobol" else morris_indices
            indices[run] = {m: _without(compute(m, manifest, rows, seed=seed), inert) for m in metrics}
    failed = table[table["status"].isin(("failed", "stopped"))][["point", "sample", "run", "status", "error"]]
    return SweepAnalysis(directory, manifest, table, results_file, labels, metrics, targets, counts,
                         _throughput(table, read_sessions(directory)), distributions, probabilities, regressions, indices,
                         failed.reset_index(drop=True), acting)
