"""Argument checks shared by the controller blocks of ``shipcrane_drake.systems``.

Each returns the checked value (a float array, a float, a bool) or raises a
ValueError that names the argument, so a block's constructor reads as one
line per argument.
"""

import math
from typing import Optional

import numpy as np

def vector_argument(
    name: str,
    value,
    size: Optional[int] = None,
    *,
    size_from: str = "",
    allow_inf: bool = False,
    positive: bool = False,
    nonnegative: bool = True,
) -> np.ndarray:
    """``value`` as a 1-D float array, or a ValueError naming ``name``.

    ``size``: the required length (None: any length >= 1; ``size_from`` names
    the argument the length comes from, for the message). Entries must be
    finite (``allow_inf``: +inf allowed), and >= 0 (``nonnegative``) or > 0
    (``positive``).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a vector of numbers, got {value!r}") from None
    if array.ndim == 0:
        raise ValueError(
            f"{name}: expected a vector"
            + (f" of {size} values" if size is not None else "")
            + f", got the scalar {value!r}"
        )
    if array.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D vector, got shape {array.shape}")
    if size is None and array.size == 0:
        raise ValueError(f"{name}: expected at least one value, got an empty vector")
    if size is not None and array.size != size:
        origin = f" (the length of {size_from})" if size_from else ""
        raise ValueError(f"{name}: expected {size} values{origin}, got {array.size}: {value!r}")
    if np.any(np.isnan(array)):
        raise ValueError(f"{name}: NaN is not allowed, got {value!r}")
    if allow_inf:
        if np.any(array == -np.inf):
            raise ValueError(f"{name}: -inf is not allowed, got {value!r}")
    elif not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: values must be finite, got {value!r}")
    if positive and np.any(array <= 0):
        raise ValueError(f"{name}: values must be > 0, got {value!r}")
    if nonnegative and np.any(array < 0):
        raise ValueError(f"{name}: values must be >= 0, got {value!r}")
    return array.copy()


def positive_scalar_argument(name: str, value, *, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``), or a ValueError."""
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number > 0, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number > 0, got {value!r}") from None
    if math.isnan(number) or not number > 0 or (math.isinf(number) and not allow_inf):
        allowed = "(0, inf]" if allow_inf else "(0, inf), finite"
        raise ValueError(f"{name}: must be in {allowed}, got {value!r}")
    return number


def scalar_or_vector_argument(name: str, value, size: int, *, size_from: str = "",
                              allow_inf: bool = False, positive: bool = False) -> np.ndarray:
    """A scalar (broadcast to ``size``) or a vector of ``size``, checked as above."""
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number or a vector, got {value!r}")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number or a vector, got {value!r}") from None
    if array.ndim == 0:
        array = np.full(size, float(array))
    return vector_argument(name, array, size, size_from=size_from, allow_inf=allow_inf, positive=positive)


def bool_argument(name: str, value) -> bool:
    """``value`` as a bool (Python or numpy), or a ValueError."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def own_context(system, context):
    """The ``context`` argument of a block's state helpers: ``system``'s own
    context, given it or a root (diagram) context holding it."""
    try:
        system.ValidateContext(context)
        return context
    except RuntimeError:
        return system.GetMyMutableContextFromRoot(context)
