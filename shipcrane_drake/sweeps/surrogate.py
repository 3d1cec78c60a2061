"""The calibration's surrogate: radial-basis models of the fit quantities over the unknowns' box, and their optimum.

The unknowns are mapped to the unit cube (:class:`UnitBox`: linear for a
uniform unknown, log for a log-uniform one, a choice to its index spread
over [0, 1]). :func:`fit_surrogate` interpolates each fit quantity with
scipy's ``RBFInterpolator`` (thin-plate spline, linear tail, a little
smoothing: the points are noiseless but not exactly smooth); the fit loss
is computed from the predicted quantities, which are smoother than the
loss itself. :func:`minimise` finds the loss's minimum within the box: a
seeded Latin hypercube of candidates, then L-BFGS-B from the best few over
the continuous unknowns, for each combination of the choices.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.optimize import minimize
from scipy.stats import qmc

SMOOTHING = 1e-6  # RBF smoothing in the unit cube's (normalised) output units
CANDIDATES = 2048  # Latin-hypercube candidates of the surrogate's minimum
STARTS = 5  # L-BFGS-B starts from the best candidates


class UnitBox:
    """The unknowns' box as the unit cube: ``encode`` values -> [0, 1]^k, ``decode`` back (a choice snapped)."""

    def __init__(self, unknowns):
        self.unknowns = list(unknowns)

    @property
    def names(self) -> list[str]:
        return [u.name for u in self.unknowns]

    def categorical(self) -> list[int]:
        return [i for i, u in enumerate(self.unknowns) if u.distribution == "choice"]

    def levels(self, i: int) -> list[float]:
        n = len(self.unknowns[i].options())
        return [0.5] if n == 1 else [k / (n - 1) for k in range(n)]

    def encode(self, values: dict) -> np.ndarray:
        out = []
        for u in self.unknowns:
            v = values[u.name]
            if u.distribution == "choice":
                options = u.options()
                out.append(0.5 if len(options) == 1 else options.index(v) / (len(options) - 1))
            elif u.distribution == "log_uniform":
                out.append((math.log(v) - math.log(u.low)) / (math.log(u.high) - math.log(u.low)))
            else:
                out.append((float(v) - u.low) / (u.high - u.low))
        return np.asarray(out, dtype=float)

    def decode(self, x) -> dict:
        out = {}
        for u, xi in zip(self.unknowns, np.clip(np.asarray(x, dtype=float), 0.0, 1.0)):
            if u.distribution == "choice":
                options = u.options()
                out[u.name] = options[int(round(xi * (len(options) - 1)))]
            elif u.distribution == "log_uniform":
                out[u.name] = float(math.exp(math.log(u.low) + xi * (math.log(u.high) - math.log(u.low))))
            else:
                out[u.name] = float(u.low + xi * (u.high - u.low))
        return out


class Surrogate:
    """RBF models of each output column over the unit cube; ``predict(X)`` -> (n, outputs)."""

    def __init__(self, X, Y):
        X, Y = np.atleast_2d(np.asarray(X, dtype=float)), np.asarray(Y, dtype=float)
        Y = Y.reshape(len(X), -1)
        self.scale = np.where(np.ptp(Y, axis=0) > 0, np.ptp(Y, axis=0), 1.0)
        self.offset = Y.mean(axis=0)
        degree = 1 if len(X) > X.shape[1] + 1 else 0
        self.model = RBFInterpolator(X, (Y - self.offset) / self.scale, kernel="thin_plate_spline",
                                     smoothing=SMOOTHING, degree=degree)

    def predict(self, X) -> np.ndarray:
        return self.model(np.atleast_2d(np.asarray(X, dtype=float))) * self.scale + self.offset


def fit_surrogate(X, Y) -> Surrogate:
    return Surrogate(X, Y)


def minimise(loss, box: UnitBox, seed: int = 0) -> tuple[np.ndarray, float]:
    """(x, loss(x)): the minimum of ``loss`` (a function of one unit-cube point) within the box."""
    k = len(box.unknowns)
    categorical = box.categorical()
    continuous = [i for i in range(k) if i not in categorical]
    candidates = qmc.LatinHypercube(d=k, rng=np.random.default_rng(seed)).random(CANDIDATES)
    best_x, best = None, math.inf
    for combo in itertools.product(*[box.levels(i) for i in categorical]):
        trial = candidates.copy()
        trial[:, categorical] = combo
        values = np.array([loss(x) for x in trial])
        for start in trial[np.argsort(values)[:STARTS]]:
            x = start.copy()
            if continuous:
                def objective(z, x=x):
                    x[continuous] = z
                    return loss(x)
                result = minimize(objective, start[continuous], method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(continuous))
                x[continuous] = np.clip(result.x, 0.0, 1.0)
            value = float(loss(x))
            if value < best:
                best_x, best = x.copy(), value
    return best_x, best
