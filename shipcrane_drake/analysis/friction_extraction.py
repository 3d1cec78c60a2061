"""Friction model extraction from recorded adaptive estimates (Sec. 3.7, 4.3.6).

Garretson (2005) switches the Friedland-Park estimators of joints 4-6 off
during contact (Sec. 3.7) and compensates friction feed-forward with a model
fitted to the estimates recorded before. Sec. 4.3.6 does this for joint 6 of
the light-payload task in five steps (Figs. 4.14-4.18) and scores the model
with Eq. 4.4 (Table 4.8: mean error 0.44 %). This module is that procedure as
pure functions on the recorded signals of ONE joint (numpy arrays over time,
all of the same length): the preparation of the record (steps 1-3) and
:func:`extract_friction_model`, which runs every step; the fit and its error
(steps 4-5) are :mod:`shipcrane_drake.analysis.friction_fit`.

* ``t`` (s), ``qdot`` (rad/s, measured joint speed), ``tau_motor`` (N m,
  commanded motor torque), ``a_hat`` (N m, the Friedland-Park estimate of the
  friction MAGNITUDE, Eq. 3.18, >= 0 once converged);
* optionally ``true_friction`` (N m, the simulated friction; its absolute value
  is used, so the signed Eq. 3.10 output works as well as the magnitude).

The steps (:func:`extract_friction_model` runs them all)
---------------------------------------------------------
1. True profile: ``|true_friction|`` (only for the figures and Eq. 4.4).
2. Estimates against ``qdot`` and ``tau_motor``: the raw ``a_hat``.
3. Data preparation (:func:`moving_mask`, :func:`learning_end_time`,
   :func:`filter_estimates`, :func:`kept_mask`):

   * near-zero speed removed: a sample is "moving" when
     ``|qdot| >= min_speed`` (default :data:`DEFAULT_MIN_SPEED` = 10 mrad/s,
     i.e. 3-10 % of the 0.1-0.3 rad/s peaks of the wrist joints).
     The Friedland-Park error decays at the rate ``k mu |qdot|^(mu-1)``
     (Eq. 3.22), which vanishes at rest: there the estimate is frozen or
     drifts, and ``sgn(qdot)`` of Eq. 3.15 is undefined. With the thesis's
     joint-6 gains (k = 400, mu = 2, Table B.5) the estimator's time constant
     ``1 / (k mu |qdot|)`` is 125 ms at 10 mrad/s and grows without bound
     below; the few samples of a move below 10 mrad/s (where it starts and
     stops) are the least converged ones;
   * learning transient removed: the estimator converges only while the
     joint moves, so the transient is measured in MOVING time. The samples
     before the cumulative moving time (time with ``|qdot| >= min_speed``)
     reaches ``learning_time_s`` (default :data:`DEFAULT_LEARNING_TIME_S` =
     3 s) are dropped. 3 s is many time constants of the thesis's joint-6
     estimator (k = 400, mu = 2: ``1 / (k mu |qdot|)`` = 12 ms at 0.1 rad/s)
     and >= 6 time constants of a 0.5 s lag; set it to >= 5 estimator time
     constants at the typical speed of the record. ``learning_end`` (an
     absolute time) overrides the rule;
   * filtering ("filtered friction estimates", Fig. 4.16): zero-phase, over
     the whole record (the removed samples are only masked, so the filter
     sees a continuous signal). Default (``filter_kind``) :data:`DEFAULT_FILTER` = "butter": a
     Butterworth low-pass of order ``filter_order`` (2) and cutoff
     ``cutoff_hz`` (:data:`DEFAULT_CUTOFF_HZ` = 2 Hz) run forward and backward
     with ``scipy.signal.filtfilt`` (effective order 4, no phase lag, gain
     ``|H|^2``: -6 dB at the cutoff). Crane moves last seconds, so the
     friction itself has its content well below 1 Hz. "median": a centred
     moving median of ``median_window_s`` (0.25 s), robust to spikes.
     "none": no filter. The Butterworth and median filters need a uniform
     sample time (checked to 1 %).

   * optional lag correction (NOT in the thesis; off by default): the
     Friedland-Park estimate is a first-order lag of the true magnitude
     with the rate ``lambda = k mu |qdot|^(mu-1)`` (Eq. 3.21-3.22 give
     ``d a_hat/dt = lambda (a - a_hat)``), so with the designer's gains known
     ``a ~ a_hat + (d a_hat/dt) / lambda`` (:func:`lag_corrected`, rate from
     :func:`friedland_park_rate` or any per-sample array). The derivative is
     taken of the filtered estimate (``numpy.gradient``). Without it the
     lag biases the fit (peaks cut, decelerations held high): sigma1 comes
     out low and sigma2 high, by an amount that grows with ``(omega / lambda)^2``
     for moves of angular frequency ``omega``.

   The kept samples are ``moving & (t >= learning_end) & finite`` (and a
   positive rate where the lag is corrected).
4. Fit (:func:`~shipcrane_drake.analysis.friction_fit.fit_sigmas`): Eq. 4.3's
   magnitude ``(1 + s1 |qdot|)(s2 + s3 |tau| + s4 tau^2)`` by bounded least
   squares (``sigma >= 0``) to the kept samples' fit target, from a guess of
   the data only (:func:`~shipcrane_drake.analysis.friction_fit.initial_guess_from_data`).
5. Prediction and error (:func:`~shipcrane_drake.analysis.friction_fit.percent_error`,
   Eq. 4.4): the model's magnitude at every sample; ``mean_percent_error`` /
   ``std_percent_error`` average over the MOVING samples (the thesis does not
   say over which samples Table 4.8 averages), ``mean_percent_error_kept``
   and ``mean_percent_error_all`` over the kept samples and every sample with
   a defined error.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Optional

import numpy as np
from scipy import signal

from shipcrane_drake.analysis.friction_fit import (
    ILL_CONDITIONED,
    NUM_SIGMAS,
    SigmaFit,
    fit_sigmas,
    initial_guess_from_data,
    percent_error,
)

DEFAULT_MIN_SPEED = 1e-2
"""rad/s: samples with ``|qdot|`` below this are "near zero velocity"."""

DEFAULT_LEARNING_TIME_S = 3.0
"""s of MOVING time discarded at the start as the learning transient."""

DEFAULT_FILTER = "butter"
FILTERS = ("butter", "median", "none")
DEFAULT_CUTOFF_HZ = 2.0
DEFAULT_FILTER_ORDER = 2
DEFAULT_MEDIAN_WINDOW_S = 0.25
DEFAULT_MIN_SAMPLES = 50
"""Fewest kept samples :func:`extract_friction_model` fits to."""

_UNIFORM_TOLERANCE = 0.01


class TooFewSamples(ValueError):
    """The record keeps fewer samples than the fit needs (:data:`DEFAULT_MIN_SAMPLES`)."""


# --------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------
@dataclasses.dataclass
class FrictionExtraction(SigmaFit):
    """Everything :func:`extract_friction_model` computed (arrays per sample): the
    fit of Eq. 4.3 (the fields of :class:`~shipcrane_drake.analysis.friction_fit.SigmaFit`)
    and the record preparation and Eq. 4.4 error around it."""

    initial_guess: np.ndarray
    """(4,) the start of the least-squares iteration."""
    initial_guess_rule: str
    """"grid-nnls" (from the data) or "user"."""
    kept: np.ndarray
    """bool per sample: used by the fit (moving, after learning, finite)."""
    moving: np.ndarray
    """bool per sample: ``|qdot| >= min_speed``."""
    filtered_estimate: np.ndarray
    """the filtered ``a_hat`` (N m), every sample."""
    fit_target: np.ndarray
    """what the fit matches (N m): ``filtered_estimate``, lag-corrected when
    ``estimator_rate`` was given (NaN where that rate is not > 0)."""
    lag_corrected: bool
    predicted_friction: np.ndarray
    """model magnitude (N m), every sample (sign it with ``-sgn(qdot)``)."""
    error_percent: Optional[np.ndarray]
    """Eq. 4.4 per sample (NaN where the true magnitude is 0 or missing);
    None without ``true_friction``."""
    evaluation_mask: Optional[np.ndarray]
    """samples averaged into ``mean_percent_error``: moving, error defined."""
    mean_percent_error: Optional[float]
    std_percent_error: Optional[float]
    mean_percent_error_kept: Optional[float]
    """Eq. 4.4 mean over the kept samples only."""
    mean_percent_error_all: Optional[float]
    """Eq. 4.4 mean over every sample where it is defined (rests included)."""
    min_speed: float
    learning_time_s: Optional[float]
    learning_end: float
    """absolute time (s) from which samples may be kept."""
    filter_kind: str
    cutoff_hz: Optional[float]
    filter_order: Optional[int]
    median_window_s: Optional[float]
    relative: bool
    n_samples: int
    n_moving: int
    n_kept: int


# --------------------------------------------------------------------------
# Steps 1-3: the record
# --------------------------------------------------------------------------
def _as_signals(t, qdot, tau_motor, a_hat, true_friction=None):
    arrays = [np.asarray(x, dtype=float).reshape(-1) for x in (t, qdot, tau_motor, a_hat)]
    if true_friction is not None:
        arrays.append(np.asarray(true_friction, dtype=float).reshape(-1))
    n = arrays[0].size
    names = ("t", "qdot", "tau_motor", "a_hat", "true_friction")
    for name, x in zip(names, arrays):
        if x.size != n:
            raise ValueError(
                f"signals must have the same length: t has {n} samples, {name} has {x.size}"
            )
    if n >= 2 and np.any(np.diff(arrays[0]) <= 0):
        raise ValueError("t must be strictly increasing")
    if true_friction is None:
        arrays.append(None)
    return arrays


def sample_period(t) -> float:
    """Uniform sample period of ``t`` (s); ValueError if it varies by > 1 %."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise ValueError("need at least 2 samples to find a sample period")
    dt = np.diff(t)
    h = float(np.median(dt))
    if np.max(np.abs(dt - h)) > _UNIFORM_TOLERANCE * h:
        raise ValueError(
            "the filters need a uniform sample time: dt varies from "
            f"{dt.min():.6g} s to {dt.max():.6g} s (median {h:.6g} s); resample the "
            "record or use filter_kind='none'"
        )
    return h


DEFAULT_MIN_EXCITATION = 5.0


def moving_mask(qdot, min_speed=DEFAULT_MIN_SPEED):
    """Step 3a: True where ``|qdot| >= min_speed`` (and finite)."""
    speed = np.abs(np.asarray(qdot, dtype=float))
    return np.isfinite(speed) & (speed >= min_speed)


def learning_end_time(t, moving, learning_time_s=DEFAULT_LEARNING_TIME_S) -> float:
    """Step 3b: time at which the cumulative MOVING time reaches ``learning_time_s``.

    Each sample contributes its interval to the next sample (the last one the
    previous interval) when it is moving. Returns ``inf`` if the record never
    moves that long, ``t[0]`` if ``learning_time_s <= 0``.
    """
    t = np.asarray(t, dtype=float)
    moving = np.asarray(moving, dtype=bool)
    if learning_time_s is None or learning_time_s <= 0 or t.size == 0:
        return float(t[0]) if t.size else 0.0
    if t.size < 2:
        return float("inf")
    dt = np.diff(t)
    dt = np.append(dt, dt[-1])
    moving_time = np.cumsum(np.where(moving, dt, 0.0))
    reached = np.nonzero(moving_time >= learning_time_s)[0]
    if reached.size == 0:
        return float("inf")
    # The sample after the one that completes the learning time is the first kept.
    i = reached[0] + 1
    return float(t[i]) if i < t.size else float("inf")


def converged_mask(t, qdot, k, mu, min_speed=DEFAULT_MIN_SPEED, min_excitation=DEFAULT_MIN_EXCITATION):
    """Step 3c: True where the estimator has converged since the joint last rested.

    By Eq. 3.22 an estimate error decays as exp(-E), E the running integral of
    k mu |qdot|^(mu-1) dt. E restarts whenever |qdot| < ``min_speed`` (near
    rest the estimator learns nothing, while the friction it tracks changes),
    and a sample is kept once E >= ``min_excitation`` (5: any earlier error
    is down to e^-5 = 0.7 %). This removes the learning transient of every
    motion, not only the first.
    """
    t = np.asarray(t, dtype=float)
    speed = np.abs(np.asarray(qdot, dtype=float))
    rate = float(k) * float(mu) * np.power(np.maximum(speed, 1e-300), float(mu) - 1.0)
    dt = np.diff(t, prepend=t[0])
    excitation = np.zeros_like(t)
    total = 0.0
    for i in range(t.size):
        total = 0.0 if speed[i] < min_speed else total + rate[i] * dt[i]
        excitation[i] = total
    return excitation >= min_excitation


def filter_estimates(
    t,
    a_hat,
    kind=DEFAULT_FILTER,
    cutoff_hz=DEFAULT_CUTOFF_HZ,
    order=DEFAULT_FILTER_ORDER,
    median_window_s=DEFAULT_MEDIAN_WINDOW_S,
):
    """Step 3c: zero-phase filtering of the estimates over the whole record.

    ``kind``: "butter" (Butterworth low-pass ``order``/``cutoff_hz`` through
    ``scipy.signal.filtfilt``), "median" (centred moving median of
    ``median_window_s``, odd number of samples, edges reflected) or "none".
    Non-finite estimates are filled by linear interpolation before filtering
    (they are never kept by :func:`kept_mask`).
    """
    a = np.asarray(a_hat, dtype=float).copy()
    if kind not in FILTERS:
        raise ValueError(f"filter_kind: must be one of {list(FILTERS)}, got {kind!r}")
    if kind == "none":
        return a
    h = sample_period(t)
    finite = np.isfinite(a)
    if not finite.any():
        return a
    if not finite.all():
        idx = np.arange(a.size)
        a[~finite] = np.interp(idx[~finite], idx[finite], a[finite])
    if kind == "butter":
        nyquist = 0.5 / h
        if not 0.0 < cutoff_hz < nyquist:
            raise ValueError(
                f"cutoff_hz must lie in (0, {nyquist:.6g}) Hz (the Nyquist frequency of "
                f"the {h:.6g} s samples), got {cutoff_hz}"
            )
        b, den = signal.butter(int(order), cutoff_hz / nyquist)
        padlen = 3 * max(len(b), len(den))
        if a.size <= padlen:
            raise ValueError(
                f"filtfilt needs more than {padlen} samples, the record has {a.size}"
            )
        return signal.filtfilt(b, den, a)
    window = max(1, int(round(median_window_s / h)))
    if window % 2 == 0:
        window += 1
    half = window // 2
    if half == 0:
        return a
    padded = np.pad(a, half, mode="reflect" if a.size > half else "edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, window)
    return np.median(windows, axis=1)


def friedland_park_rate(qdot, k, mu):
    """Convergence rate ``k mu |qdot|^(mu - 1)`` (1/s) of Eq. 3.22 per sample."""
    speed = np.abs(np.asarray(qdot, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = k * mu * speed ** (mu - 1.0)
    return np.where(speed > 0, rate, 0.0 if mu > 1 else np.inf)


def lag_corrected(t, estimate, rate):
    """Undo the estimator's first-order lag: ``estimate + (d estimate/dt) / rate``.

    ``rate`` (1/s): scalar or per sample (e.g. :func:`friedland_park_rate`).
    NaN where the rate is not finite and > 0. Use on a filtered estimate.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(estimate, dtype=float)
    rate = np.broadcast_to(np.asarray(rate, dtype=float), y.shape)
    if y.size < 2:
        raise ValueError("lag correction needs at least 2 samples")
    slope = np.gradient(y, t)
    good = np.isfinite(rate) & (rate > 0)
    out = np.full(y.shape, np.nan)
    out[good] = y[good] + slope[good] / rate[good]
    return out


def kept_mask(t, qdot, filtered_estimate, tau_motor, min_speed, learning_end):
    """Step 3 together: moving, at or after ``learning_end``, all signals finite.

    ``filtered_estimate``: the fit target (filtered, maybe lag-corrected).
    """
    t = np.asarray(t, dtype=float)
    finite = (
        np.isfinite(np.asarray(filtered_estimate, dtype=float))
        & np.isfinite(np.asarray(tau_motor, dtype=float))
        & np.isfinite(t)
    )
    return moving_mask(qdot, min_speed) & (t >= learning_end) & finite


def _mean_std(values, mask):
    picked = values[mask]
    if picked.size == 0:
        return float("nan"), float("nan")
    return float(np.mean(picked)), float(np.std(picked))


# --------------------------------------------------------------------------
# The whole procedure
# --------------------------------------------------------------------------
def extract_friction_model(
    t,
    qdot,
    tau_motor,
    a_hat,
    true_friction=None,
    *,
    min_speed=DEFAULT_MIN_SPEED,
    learning_time_s=DEFAULT_LEARNING_TIME_S,
    learning_end=None,
    filter_kind=DEFAULT_FILTER,
    cutoff_hz=DEFAULT_CUTOFF_HZ,
    filter_order=DEFAULT_FILTER_ORDER,
    median_window_s=DEFAULT_MEDIAN_WINDOW_S,
    estimator_rate=None,
    initial_guess=None,
    relative=False,
    loss="linear",
    f_scale=1.0,
    min_samples=DEFAULT_MIN_SAMPLES,
    estimator_gains=None,
    min_excitation=None,
) -> FrictionExtraction:
    """Sec. 4.3.6, steps 1-5, on one joint's record (module docstring).

    ``learning_end`` (absolute time, s) overrides the moving-time rule of
    ``learning_time_s``. ``initial_guess`` (4,) replaces the data-driven
    guess. ``estimator_rate`` (1/s, scalar or per sample, e.g.
    ``friedland_park_rate(qdot, k, mu)``) switches the lag correction on.
    ``estimator_gains`` = (k, mu) of the joint's Friedland-Park estimator
    (Table B.5) adds :func:`converged_mask` (``min_excitation``, default 5)
    to step 3. Raises ValueError when fewer than ``min_samples`` (>= 4)
    samples are kept.
    """
    t, qdot, tau_motor, a_hat, true = _as_signals(t, qdot, tau_motor, a_hat, true_friction)
    min_samples = max(int(min_samples), NUM_SIGMAS)
    moving = moving_mask(qdot, min_speed)
    if learning_end is None:
        learn_end = learning_end_time(t, moving, learning_time_s)
    else:
        learn_end = float(learning_end)
        learning_time_s = None
    filtered = filter_estimates(t, a_hat, filter_kind, cutoff_hz, filter_order, median_window_s)
    if estimator_rate is None:
        target = filtered
    else:
        target = lag_corrected(t, filtered, estimator_rate)
    kept = kept_mask(t, qdot, target, tau_motor, min_speed, learn_end)
    if estimator_gains is not None:
        excitation = DEFAULT_MIN_EXCITATION if min_excitation is None else float(min_excitation)
        kept &= converged_mask(t, qdot, estimator_gains[0], estimator_gains[1], min_speed, excitation)
    n_kept = int(kept.sum())
    if n_kept < min_samples:
        rule = (
            f"t >= {learn_end:.6g} s (given learning_end)"
            if learning_time_s is None
            else f"after {learning_time_s:g} s of moving time (learning transient; "
            f"ends at t = {learn_end:.6g} s)"
        )
        raise TooFewSamples(
            f"too few samples to fit Eq. 4.3: need at least {min_samples} kept samples "
            f"(|qdot| >= {min_speed:g} rad/s, {rule}), found {n_kept} "
            f"(of {t.size} samples, {int(moving.sum())} moving)"
        )

    speed_k, tau_k, y_k = np.abs(qdot[kept]), tau_motor[kept], target[kept]
    if initial_guess is None:
        guess = initial_guess_from_data(speed_k, tau_k, y_k)
        guess_rule = "grid-nnls"
    else:
        guess = np.asarray(initial_guess, dtype=float).reshape(-1)
        if guess.size != NUM_SIGMAS:
            raise ValueError(f"initial_guess: need {NUM_SIGMAS} values, got {guess.size}")
        guess_rule = "user"
    fit = fit_sigmas(speed_k, tau_k, y_k, guess, relative=relative, loss=loss, f_scale=f_scale)
    if fit.jacobian_condition > ILL_CONDITIONED:
        warnings.warn(
            f"friction extraction: the Jacobian is ill-conditioned (condition "
            f"{fit.jacobian_condition:.3g}): the record does not excite both |qdot| and "
            "tau_motor enough to separate sigma1 from sigma2..sigma4 (or sigma2..sigma4 "
            "from each other); the fit reproduces the recorded friction but its "
            "parameters are not unique",
            RuntimeWarning,
            stacklevel=2,
        )

    predicted = fit.predict(qdot, tau_motor)
    if true is not None:
        error = percent_error(predicted, true)
        defined = np.isfinite(error)
        evaluation = moving & defined
        mean_err, std_err = _mean_std(error, evaluation)
        mean_kept, _ = _mean_std(error, kept & defined)
        mean_all, _ = _mean_std(error, defined)
    else:
        error = evaluation = None
        mean_err = std_err = mean_kept = mean_all = None

    return FrictionExtraction(
        **fit.fit_fields(),
        initial_guess=guess,
        initial_guess_rule=guess_rule,
        kept=kept,
        moving=moving,
        filtered_estimate=filtered,
        fit_target=target,
        lag_corrected=estimator_rate is not None,
        predicted_friction=predicted,
        error_percent=error,
        evaluation_mask=evaluation,
        mean_percent_error=mean_err,
        std_percent_error=std_err,
        mean_percent_error_kept=mean_kept,
        mean_percent_error_all=mean_all,
        min_speed=float(min_speed),
        learning_time_s=None if learning_time_s is None else float(learning_time_s),
        learning_end=learn_end,
        filter_kind=filter_kind,
        cutoff_hz=float(cutoff_hz) if filter_kind == "butter" else None,
        filter_order=int(filter_order) if filter_kind == "butter" else None,
        median_window_s=float(median_window_s) if filter_kind == "median" else None,
        relative=bool(relative),
        n_samples=int(t.size),
        n_moving=int(moving.sum()),
        n_kept=n_kept,
    )
