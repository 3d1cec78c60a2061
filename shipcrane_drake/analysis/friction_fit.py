"""The Eq. 4.3 fit of a friction model and its Eq. 4.4 error (Sec. 4.3.6, steps 4-5).

Steps 4 and 5 of the friction model extraction
(:func:`shipcrane_drake.analysis.friction_extraction.extract_friction_model`),
on the kept samples of one joint's record (steps 1-3 pick them):

4. Fit (:func:`fit_sigmas`): ``scipy.optimize.least_squares`` ("trf",
   bounds ``sigma >= 0``) of the magnitude of Eq. 4.3,
   ``(1 + s1 |qdot|)(s2 + s3 |tau| + s4 tau^2)``, to the filtered estimates
   of the kept samples (absolute residuals in N m by default; ``relative=True``
   divides them by the estimate, which is what Eq. 4.4 scores). The
   parameters are scaled from the data so that each term is of the order of
   the estimates at the largest speed and torque of the record.
   Initial guess (:func:`initial_guess_from_data`), from the data only (never
   the true values): for each ``s1`` on a log grid (plus 0) the model is
   linear in ``s2..s4``, solved by non-negative least squares
   (``scipy.optimize.nnls``); the best grid point is the guess ("variable
   projection" on a grid). A user ``initial_guess`` replaces it.
5. Prediction and error (:func:`percent_error`): the model's magnitude at
   every sample; ``Error(t) = 100 |model - true| / true`` (Eq. 4.4) where the
   true magnitude is finite and > 0 (NaN elsewhere). The thesis does not say
   over which samples Table 4.8 averages; we report the mean and standard
   deviation over the MOVING samples (``|qdot| >= min_speed``: where the
   signed friction is non-zero and the estimator runs) as
   ``mean_percent_error`` / ``std_percent_error``, and also over the kept
   samples and over all samples with a defined error.

Identifiability
---------------
For a fixed ``s1`` the model is linear in ``s2..s4``, and it separates the
velocity factor from the torque polynomial only if the record excites both:

* ``|qdot|`` (nearly) constant over the kept samples: ``s1`` cannot be told
  from a common scale of ``s2..s4`` (the Jacobian's ``s1`` column is a
  combination of the others; condition number ~1e15). The fit still
  reproduces the friction AT THAT SPEED, but ``s1`` is arbitrary and the
  model extrapolates wrongly to other speeds;
* ``tau_motor`` (nearly) constant: ``s2, s3, s4`` are not separable, only
  their sum ``s2 + s3 |tau| + s4 tau^2`` at that torque is;
* ``tau_motor`` over a range well away from 0 (the usual case: gravity
  loads): ``|tau|`` and ``tau^2`` are strongly correlated, so ``s3`` and
  ``s4`` are individually poorly determined (correlation near -1) while the
  polynomial over the recorded range is well determined.

The result reports the condition number of the column-normalised Jacobian at
the solution (``jacobian_condition``), the parameter standard errors
``sqrt(diag(s^2 (J^T J)^-1))`` with ``s^2 = sum(r^2) / (m - 4)``
(``sigma_std_error``) and their correlation matrix. The residuals of filtered,
lag-dominated estimates are strongly correlated in time, so these standard
errors are OPTIMISTIC (lower bounds); read them relatively. A
``RuntimeWarning`` is issued when the condition number exceeds
:data:`ILL_CONDITIONED` (1e8: numerically rank deficient). Parameters at
their bound 0 are flagged in ``active_bounds``; their standard errors are
not meaningful.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import optimize

from shipcrane_drake.model.friction import torque_dependent_magnitude

ILL_CONDITIONED = 1e8
"""Jacobian condition number above which a RuntimeWarning is issued."""

NUM_SIGMAS = 4
SIGMA_NAMES = ("sigma1", "sigma2", "sigma3", "sigma4")
_GRID_POINTS = 41  # s1 grid of the initial guess (plus s1 = 0)


def _data_scale(speed, tau, estimate):
    """Parameter scales making each term ~ the estimate level at full range."""
    level = float(np.median(np.abs(estimate)))
    if not np.isfinite(level) or level <= 0.0:
        level = 1.0
    v_max = float(np.max(speed)) if speed.size else 1.0
    t_max = float(np.max(np.abs(tau))) if tau.size else 1.0
    v_max = v_max if v_max > 0 else 1.0
    t_max = t_max if t_max > 0 else 1.0
    return np.array([1.0 / v_max, level, level / t_max, level / t_max**2])


def initial_guess_from_data(qdot, tau_motor, estimate, scale=None):
    """Step 4 start: grid over sigma1, NNLS for sigma2..4 (data only).

    ``sigma1`` takes 0 and ``_GRID_POINTS`` log-spaced values from 0.01 to
    100 times ``1 / max|qdot|`` (so the velocity factor at the top speed
    spans 1.01 to 101); for each, ``estimate / (1 + sigma1 |qdot|)`` is fitted
    by non-negative least squares with the columns ``1, |tau|, tau^2``
    (each normalised by ``scale``). Returns the (4,) guess of the smallest
    residual.
    """
    speed = np.abs(np.asarray(qdot, dtype=float))
    tau = np.asarray(tau_motor, dtype=float)
    y = np.asarray(estimate, dtype=float)
    if scale is None:
        scale = _data_scale(speed, tau, y)
    basis = np.column_stack([np.ones_like(tau), np.abs(tau), tau * tau]) * scale[1:]
    grid = np.concatenate([[0.0], np.logspace(-2, 2, _GRID_POINTS) * scale[0]])
    best = None
    for s1 in grid:
        factor = 1.0 + s1 * speed
        # NNLS on the QR-reduced system: same minimiser as the tall one, 3 x 3.
        q, r = np.linalg.qr(basis * factor[:, None])
        qty = q.T @ y
        coeffs, _ = optimize.nnls(r, qty)
        residual = float(np.sum((basis @ coeffs * factor - y) ** 2))
        if best is None or residual < best[0]:
            best = (residual, s1, coeffs)
    _, s1, coeffs = best
    return np.concatenate([[s1], coeffs * scale[1:]])


@dataclasses.dataclass
class SigmaFit:
    """Output of :func:`fit_sigmas`: Eq. 4.3's parameters and how well they are determined."""

    fitted_sigma: np.ndarray
    """(4,) sigma1..sigma4 of Eq. 4.3 (sigma1 in s/rad, sigma2 in N m,
    sigma3 dimensionless, sigma4 in 1/(N m))."""
    cost: float
    """least_squares cost: 0.5 sum(residual^2) (N m^2, or 1 if relative)."""
    status: int
    """least_squares status (> 0: converged)."""
    message: str
    nfev: int
    residual_rms: float
    """RMS of (model - fitted estimate) over the fitted samples (N m)."""
    sigma_std_error: np.ndarray
    """(4,) standard errors from the Jacobian (optimistic: see module doc)."""
    sigma_correlation: np.ndarray
    """(4, 4) correlation matrix of the estimates."""
    jacobian_condition: float
    """condition number of the column-normalised Jacobian at the solution."""
    active_bounds: np.ndarray
    """(4,) bool: parameter at its bound sigma = 0."""

    def predict(self, qdot, tau_motor):
        """Magnitude of the fitted Eq. 4.3 at ``(qdot, tau_motor)`` (N m)."""
        return torque_dependent_magnitude(qdot, tau_motor, *self.fitted_sigma)

    def sigma_dict(self) -> dict:
        return dict(zip(SIGMA_NAMES, (float(s) for s in self.fitted_sigma)))

    def fit_fields(self) -> dict:
        """This fit's fields by name (to build a result that extends it)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(SigmaFit)}


def _model_and_jacobian(sigma, speed, tau):
    s1, s2, s3, s4 = sigma
    abs_tau = np.abs(tau)
    poly = s2 + s3 * abs_tau + s4 * tau * tau
    factor = 1.0 + s1 * speed
    jac = np.column_stack([speed * poly, factor, factor * abs_tau, factor * tau * tau])
    return factor * poly, jac


def fit_sigmas(
    qdot, tau_motor, estimate, initial_guess, relative=False, loss="linear", f_scale=1.0
) -> SigmaFit:
    """Step 4: bounded (sigma >= 0) nonlinear least squares of Eq. 4.3's magnitude.

    Residuals ``model - estimate`` (N m), or divided by ``|estimate|`` when
    ``relative``. ``loss``/``f_scale`` go to ``scipy.optimize.least_squares``
    (e.g. "soft_l1" against outliers). The parameters are iterated in units
    of the data scales (module docstring); the reported standard errors,
    correlations and condition number are those of the physical parameters
    (the condition number of the column-normalised Jacobian does not depend
    on the units).
    """
    speed = np.abs(np.asarray(qdot, dtype=float))
    tau = np.asarray(tau_motor, dtype=float)
    y = np.asarray(estimate, dtype=float)
    m = y.size
    scale = _data_scale(speed, tau, y)
    if relative:
        weight = 1.0 / np.maximum(np.abs(y), 1e-12 * max(float(np.max(np.abs(y))), 1.0))
    else:
        weight = np.ones_like(y)

    def residuals(p):
        model, _ = _model_and_jacobian(p * scale, speed, tau)
        return (model - y) * weight

    def jacobian(p):
        _, jac = _model_and_jacobian(p * scale, speed, tau)
        return jac * scale * weight[:, None]

    p0 = np.maximum(np.asarray(initial_guess, dtype=float), 0.0) / scale
    sol = optimize.least_squares(
        residuals,
        p0,
        jac=jacobian,
        bounds=(0.0, np.inf),
        method="trf",
        loss=loss,
        f_scale=f_scale,
        x_scale=1.0,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=2000,
    )
    sigma = sol.x * scale
    model, jac = _model_and_jacobian(sigma, speed, tau)
    raw_residual = model - y
    weighted_jac = jac * weight[:, None]
    weighted_res = raw_residual * weight
    norms = np.linalg.norm(weighted_jac, axis=0)
    norms[norms == 0] = 1.0
    singular = np.linalg.svd(weighted_jac / norms, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else float("inf")
    dof = max(m - NUM_SIGMAS, 1)
    s2 = float(np.sum(weighted_res**2)) / dof
    cov = s2 * np.linalg.pinv(weighted_jac.T @ weighted_jac)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(std, std)
    return SigmaFit(
        fitted_sigma=sigma,
        cost=float(sol.cost),
        status=int(sol.status),
        message=str(sol.message),
        nfev=int(sol.nfev),
        residual_rms=float(np.sqrt(np.mean(raw_residual**2))) if m else float("nan"),
        sigma_std_error=std,
        sigma_correlation=corr,
        jacobian_condition=condition,
        active_bounds=np.asarray(sol.active_mask != 0),
    )


def percent_error(predicted, true_friction):
    """Eq. 4.4: ``100 |predicted - |true|| / |true|``; NaN where |true| is 0 or not finite."""
    true = np.abs(np.asarray(true_friction, dtype=float))
    predicted = np.asarray(predicted, dtype=float)
    defined = np.isfinite(true) & (true > 0) & np.isfinite(predicted)
    out = np.full(true.shape, np.nan)
    out[defined] = 100.0 * np.abs(predicted[defined] - true[defined]) / true[defined]
    return out
