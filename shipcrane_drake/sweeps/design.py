"""The points of a sweep design: each a value per parameter, the same for the same spec and seed.

* ``grid``: every combination of the parameters' levels (first parameter slowest).
* ``latin_hypercube``: scipy.stats.qmc's seeded Latin hypercube in the unit
  cube, mapped through each parameter's distribution (its inverse CDF).
* ``monte_carlo``: seeded independent uniform draws, mapped the same way.
* ``sobol``/``morris``: SALib's samplers (Saltelli's design for Sobol'
  indices without second order; Morris's trajectories). Log-uniform
  parameters are sampled in log10 space, so the analysis sees the space
  the design was drawn in (``salib_problem``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy import stats
from scipy.stats import qmc

from shipcrane_drake.sweeps.spec import SweepParameter, SweepSpec


def _from_unit(parameter: SweepParameter, u: np.ndarray) -> list:
    """Values of ``parameter`` at unit-interval quantiles ``u`` (its inverse CDF)."""
    kind = parameter.distribution
    if kind == "uniform":
        return (parameter.low + u * (parameter.high - parameter.low)).tolist()
    if kind == "log_uniform":
        lo, hi = math.log10(parameter.low), math.log10(parameter.high)
        return (10.0 ** (lo + u * (hi - lo))).tolist()
    if kind == "normal":
        if parameter.low is None and parameter.high is None:
            return stats.norm.ppf(u, loc=parameter.mean, scale=parameter.std).tolist()
        a = -math.inf if parameter.low is None else (parameter.low - parameter.mean) / parameter.std
        b = math.inf if parameter.high is None else (parameter.high - parameter.mean) / parameter.std
        return stats.truncnorm.ppf(u, a, b, loc=parameter.mean, scale=parameter.std).tolist()
    options = list(parameter.values) if parameter.values else list(parameter.choices)
    return [options[min(int(x * len(options)), len(options) - 1)] for x in u]


def salib_problem(spec: SweepSpec) -> dict:
    """The SALib problem of a sobol/morris design: bounds in the space it samples (log10 for log-uniform)."""
    bounds = []
    for parameter in spec.parameters:
        if parameter.distribution == "log_uniform":
            bounds.append([math.log10(parameter.low), math.log10(parameter.high)])
        else:
            bounds.append([float(parameter.low), float(parameter.high)])
    return {"num_vars": len(spec.parameters), "names": spec.parameter_names(), "bounds": bounds}


def design_rows(spec: SweepSpec) -> tuple[list[dict], dict | None]:
    """(rows, salib_problem): each row maps parameter name -> value; the problem only for SALib designs."""
    names = spec.parameter_names()
    kind, n, seed = spec.design.kind, spec.design.samples, spec.design.seed
    if kind == "grid":
        levels = [p.levels_of() for p in spec.parameters]
        return [dict(zip(names, combo)) for combo in itertools.product(*levels)], None
    if kind in ("sobol", "morris"):
        # deferred: SALib loads only for its own designs
        from SALib.sample import morris, sobol

        problem = salib_problem(spec)
        if kind == "sobol":
            matrix = sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
        else:
            matrix = morris.sample(problem, n, num_levels=spec.design.levels, seed=seed)
        rows = []
        for line in np.asarray(matrix, dtype=float):
            row = {}
            for name, parameter, x in zip(names, spec.parameters, line):
                row[name] = float(10.0**x) if parameter.distribution == "log_uniform" else float(x)
            rows.append(row)
        return rows, problem
    if kind == "latin_hypercube":
        unit = qmc.LatinHypercube(d=len(names), rng=np.random.default_rng(seed)).random(n)
    else:  # monte_carlo
        unit = np.random.default_rng(seed).random((n, len(names)))
    columns = [_from_unit(p, unit[:, j]) for j, p in enumerate(spec.parameters)]
    return [dict(zip(names, values)) for values in zip(*columns)], None


def design_size(spec: SweepSpec) -> int:
    """Rows of the design without drawing it (to refuse an absurd spec early)."""
    kind, n, k = spec.design.kind, spec.design.samples, len(spec.parameters)
    if kind == "grid":
        return math.prod(len(p.levels_of()) for p in spec.parameters)
    if kind == "sobol":
        return n * (k + 2)
    if kind == "morris":
        return n * (k + 1)
    return n
