r"""Roger's form with optimised lags: a fit of a given number of lags, for the registry and the pole selection.

:func:`rfa.fit_roger` fits the lag matrices for given lags b_j (a convex problem). Here the
lags themselves are chosen: J(b) of the linear inner fit is minimised over :math:`\log b_j`
(variable projection), from log-spaced lags over the tabulated k range and, in a sweep, from
the previous size's optimum plus a lag in its widest gap; the convex fit then gives the model.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ._fitdata import FitData, check_pole_bounds
from ._minimum_state import _useful_range
from ._roger import fit_roger, roger_lstsq

__all__ = ["optimize_lags", "optimize_roger_lags", "fit_roger_optimized"]


def optimize_lags(cost, lags0, bounds, max_iter=200):
    r"""Minimise ``cost(b)`` (a squared J) over :math:`\log b_j` inside the pole bounds (L-BFGS-B).

    The variable projection of every fit whose lags enter nonlinearly and whose
    coefficients solve a linear least-squares problem for given lags (Roger's form, the
    per-column lags of the matrix-Padé form). Coinciding lags cost 1e300.

    Parameters
    ----------
    cost : callable
        ``cost(b) -> float`` for lags b > 0, shape (n_l,).
    lags0 : ndarray, shape (n_l,), > 0
    bounds : (float, float)
        Pole bounds (lower, upper) < 0; the lags stay in [-upper, -lower].
    max_iter : int

    Returns
    -------
    lags : ndarray, shape (n_l,), ascending
    J : float
        sqrt of the optimal cost.
    result : scipy.optimize.OptimizeResult
    """
    lo, hi = np.log(-bounds[1]), np.log(-bounds[0])

    def f(theta):
        b = np.exp(theta)
        if np.unique(np.round(b, 12)).size < b.size:
            return 1e300
        return cost(b)

    theta0 = np.log(np.clip(np.sort(lags0), -bounds[1], -bounds[0]))
    res = minimize(f, theta0, method="L-BFGS-B", bounds=[(lo, hi)] * theta0.size,
                   options={"maxiter": max_iter, "ftol": 1e-14, "gtol": 1e-10})
    return np.sort(np.exp(res.x)), float(np.sqrt(res.fun)), res


def optimize_roger_lags(data, lags0, bounds, max_iter=200):
    r"""Optimise Roger's lags b_j around the linear inner fit (variable projection).

    Minimises :math:`J(b)` of the weighted least-squares Roger fit over
    :math:`\log b_j` inside the pole bounds (:func:`optimize_lags`; the inner fit is the
    batched closed-form least squares of :func:`roger_lstsq`).

    Returns
    -------
    lags : ndarray, shape (n_l,), ascending
    J : float
    result : scipy.optimize.OptimizeResult
    """
    return optimize_lags(lambda b: roger_lstsq(data, b)[1] ** 2, lags0, bounds, max_iter)


def fit_roger_optimized(table, n_lags, *, previous=None, pole_bounds=None, weights=None, match_steady=True,
                        backward_table=None, complex_coefficients=None, solver_options=None, max_iter=200):
    r"""Roger's form with ``n_lags`` lags whose values are optimised, then the convex fit.

    Parameters
    ----------
    table : rfa.GAFTable
    n_lags : int
        Number of lags n_l >= 1 (the model has m n_l auxiliary states).
    previous : rfa.RogerModel, optional
        A fit with fewer lags on the same table: its lags plus one in the widest
        logarithmic gap is a second start (continuation).
    pole_bounds : (float, float), optional
        Bounds (lower, upper) < 0 on the poles -b_j; default as the minimum-state fits.
    weights, match_steady, backward_table, complex_coefficients, solver_options
        As for :func:`rfa.fit_roger`.
    max_iter : int
        L-BFGS-B iterations of the lag optimisation.

    Returns
    -------
    rfa.RogerModel
        ``fit_info["lag_optimisation"]`` records the optimiser's outcome;
        ``fit_info["converged"]`` needs both the optimiser and Clarabel to succeed.

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 2.0, 12)
    >>> s = 1j * k
    >>> tab = rfa.GAFTable(k, (1.0 + s / (s + 0.4))[:, None, None], 1.0)
    >>> round(float(rfa.fit(tab, "roger", 1).lags[0]), 4)
    0.4
    """
    if isinstance(n_lags, bool) or not isinstance(n_lags, (int, np.integer)) or n_lags < 1:
        raise ValueError(f"n_lags must be an integer >= 1, got {n_lags!r}")
    data = FitData(table, weights=weights, match_steady=match_steady, complex_coefficients=complex_coefficients,
                   backward_table=backward_table)
    bounds = check_pole_bounds(pole_bounds, data)
    b_lo, b_hi = _useful_range(data, bounds)
    starts = [np.geomspace(b_lo, b_hi, n_lags + 2)[1:-1] if n_lags > 1 else np.array([np.sqrt(b_lo * b_hi)])]
    prev = getattr(previous, "lags", None)
    if prev is not None and prev.size == n_lags - 1:  # continuation: previous optimum plus a lag in the widest log gap
        edges = np.log(np.concatenate([[b_lo], prev, [b_hi]]))
        g = int(np.argmax(np.diff(edges)))
        starts.append(np.sort(np.append(prev, np.exp(0.5 * (edges[g] + edges[g + 1])))))
    best = None
    for lags0 in starts:
        lags, J, res = optimize_roger_lags(data, lags0, bounds, max_iter=max_iter)
        if best is None or J < best[1]:
            best = (lags, J, res)
    lags, _, res = best
    model = fit_roger(table, lags, weights=weights, match_steady=match_steady, backward_table=backward_table,
                      complex_coefficients=complex_coefficients, solver_options=solver_options,
                      normalisation="appendix-a")  # the normalisation its lags were optimised for
    model.fit_info.update(lag_optimisation={"success": bool(res.success), "message": str(res.message),
                                            "iterations": int(res.nit)},
                          converged=bool(res.success) and bool(model.fit_info["converged"]))
    return model
