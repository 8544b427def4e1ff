"""Argument checks shared by both packages (public: ``flutter`` and user scripts use them)."""

from __future__ import annotations

from numbers import Integral

import numpy as np

__all__ = ["positive", "integer"]


def positive(name, value):
    """``value`` as a float, or ``ValueError`` naming ``name`` unless it is a finite number > 0 (not a bool)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def integer(name, value, minimum=1):
    """``value`` as an int, or ``ValueError`` naming ``name`` unless it is an integer >= ``minimum``.

    Integers of any kind (Python, numpy) are accepted; booleans and floats are not, even
    2.0: a count given as a float is usually a mistake upstream.

    Examples
    --------
    >>> integer("n_poles", 4), integer("n_lags", np.int64(2))
    (4, 2)
    >>> integer("n_strips", 1, 2)
    Traceback (most recent call last):
    ...
    ValueError: n_strips must be an integer >= 2, got 1
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
