"""Argument checks shared by the aerodynamic sources (cascades, doublet lattice)."""

from __future__ import annotations

import numpy as np

__all__ = ["check_mach", "check_reduced_frequencies"]


def check_mach(mach, source):
    """``mach`` as a float in [0, 1), or ``ValueError`` naming it and the ``source`` that needs it.

    Every aerodynamic source of the package is subsonic (linearised potential flow).
    """
    if isinstance(mach, (bool, str, bytes)):  # float() would take "0.5" and True
        raise ValueError(f"mach must be a number in [0, 1), got {mach!r}")
    try:
        M = float(mach)
    except (TypeError, ValueError):
        raise ValueError(f"mach must be a number in [0, 1), got {mach!r}") from None
    if not (np.isfinite(M) and 0.0 <= M < 1.0):
        raise ValueError(f"mach must be in [0, 1) ({source} is subsonic), got {mach!r}")
    return M


def check_reduced_frequencies(k, name="k"):
    """Reduced frequencies as a non-empty 1-D float array of finite values >= 0, shape (n_k,)."""
    k = np.atleast_1d(np.asarray(k, dtype=float))
    if k.ndim != 1 or k.size == 0:
        raise ValueError(f"{name} must be a scalar or a non-empty 1-D array of reduced frequencies, "
                         f"got shape {k.shape}")
    if not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ValueError(f"{name} must be finite and >= 0 (reduced frequencies), got {k.tolist()}")
    return k
