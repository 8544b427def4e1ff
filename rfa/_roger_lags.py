r"""Roger's form with optimised lags: a fit of a given number of lags, for the registry and the pole selection.

:func:`rfa.fit_roger` fits the lag matrices for given lags b_j (a convex problem). Here the
lags themselves are chosen: J(b) of the linear inner fit is minimised over :math:`\log b_j`
(variable projection, with its exact gradient), from log-spaced lags over the tabulated k
range and, in a sweep, from the previous size's optimum plus a lag in its widest gap; the
convex fit then gives the model.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.optimize import minimize

from .checks import integer
from ._fitdata import FitData, check_pole_bounds, lstsq
from ._minimum_state import _useful_range
from ._roger import fit_roger

__all__ = ["lag_cost", "optimize_lags", "optimize_roger_lags", "fit_roger_optimized"]


def lag_cost(data, lags, target, scale):
    r"""Cost of the linear fit for given lags and its exact gradient (variable projection).

    Each element (the leading axes of ``target``) is fitted by weighted linear least
    squares on the basis :math:`\phi = [1,\ s,\ s^2,\ s/(s + b_1), \dots]` at the table's
    :math:`s = ik` (A0 dropped when A(0) is matched), as Roger's inner fit.

    Parameters
    ----------
    data : FitData
    lags : array_like, shape (n_l,), > 0
    target : ndarray, shape (..., nk), complex
        Tabulated values to fit (``data.target`` with k last, or a part of it).
    scale : ndarray, shape (..., nk)
        Residual weights :math:`w_{ijk}/\sqrt{M_{ij}}`.

    Returns
    -------
    cost : float
        :math:`J^2 = \sum |\mathrm{scale}\,(y - \phi c)|^2` at the optimal coefficients c.
    gradient : ndarray, shape (n_l,)
        :math:`\partial J^2/\partial b_j`.
    coef : ndarray, shape (..., n_poly + n_l)

    Notes
    -----
    At the optimal coefficients the derivative of the cost with respect to them vanishes, so
    the gradient of the reduced cost is the partial derivative with c held fixed (Golub and
    Pereyra, SIAM J. Numer. Anal. 10 (1973) 413-432; Kaufman's approximation is exact for
    the gradient):

    .. math:: \frac{\partial J^2}{\partial b_j} = 2\,\Re \sum |\mathrm{scale}|^2\,\bar r\,
              \frac{s}{(s + b_j)^2}\, c_{n_{poly} + j}, \qquad r = y - \phi c.

    With an exact gradient L-BFGS-B stops on its gradient test; from finite differences its
    line search fails near the minimum ("ABNORMAL"), which read as "not converged".
    """
    b = np.asarray(lags, dtype=float)
    phi = np.concatenate([data.poly_basis(), data.lag_basis(-b)], axis=-1)  # (nk, p)
    lead = (None,) * (np.ndim(target) - 1)
    coef, cost = lstsq(phi[lead], target, scale, data.complex)
    r = target - coef @ phi.T
    dphi = data.s[:, None] / (data.s[:, None] + b[None, :]) ** 2  # -d phi_lag / d b, (nk, n_l)
    wr = (scale**2 * np.conj(r)).reshape(-1, r.shape[-1])  # elements flattened, (n_el, nk)
    c_lag = coef[..., data.n_poly:].reshape(wr.shape[0], b.size)
    grad = 2.0 * np.real(np.einsum("ek,kj,ej->j", wr, dphi, c_lag))
    return float(np.sum(cost)), grad, coef


def optimize_lags(cost, lags0, bounds, max_iter=200, separation=0.0):
    r"""Minimise ``cost(b)`` (a squared J with its gradient) over :math:`\log b_j`, lags kept apart.

    The variable projection of every fit whose lags enter nonlinearly and whose
    coefficients solve a linear least-squares problem for given lags (Roger's form, the
    per-column lags of the matrix-Padé form).

    Parameters
    ----------
    cost : callable
        ``cost(b) -> (J^2, dJ^2/db)`` for lags b > 0, shape (n_l,) (:func:`lag_cost`).
    lags0 : ndarray, shape (n_l,), > 0
        Start (sorted, clipped to the bounds and moved apart as far as needed).
    bounds : (float, float)
        Pole bounds (lower, upper) < 0; the lags stay in [-upper, -lower].
    max_iter : int
    separation : float
        :math:`\delta \ge 0`: consecutive lags keep :math:`b_{j+1}/b_j \ge 1 + \delta`.

    Returns
    -------
    lags : ndarray, shape (n_l,), ascending
    J : float
        sqrt of the optimal cost.
    result : scipy.optimize.OptimizeResult
        SLSQP's; ``result.n_separated`` counts the separation constraints active at the
        optimum (within 1e-6 in log b).

    Notes
    -----
    SLSQP on :math:`\log J^2(\theta)`, :math:`\theta = \log b` (scale-free: the stopping
    test is a relative change of J^2), with the linear constraints
    :math:`\theta_{j+1} - \theta_j \ge \log(1 + \delta)`. Without them the optimum of a
    table that calls for a multiple or a complex pole is not attained: lags coalesce, the
    lag matrices grow without bound with opposite signs, the optimiser stops without
    converging and the convex fit cannot reproduce the least-squares one (the same
    reason as the minimum-state poles' ``pole_separation``).
    """
    lo, hi = np.log(-bounds[1]), np.log(-bounds[0])
    n = int(np.size(lags0))
    if not (np.isfinite(separation) and separation >= 0):
        raise ValueError(f"lag_separation must be a number >= 0, got {separation!r}")
    gap = np.log1p(separation)
    if n > 1 and (n - 1) * gap > hi - lo:
        raise ValueError(f"{n} lags with lag_separation = {separation:g} (ratio {1 + separation:g} between "
                         f"consecutive lags) do not fit in the pole bounds {bounds}: lower lag_separation or use "
                         f"fewer lags")
    theta0 = np.log(np.clip(np.sort(np.asarray(lags0, dtype=float)), -bounds[1], -bounds[0]))
    for j in range(1, n):  # a feasible start: push apart upwards, then back down from the upper bound
        theta0[j] = max(theta0[j], theta0[j - 1] + gap)
    theta0[-1:] = np.minimum(theta0[-1:], hi)
    for j in range(n - 2, -1, -1):
        theta0[j] = min(theta0[j], theta0[j + 1] - gap)
    tiny = np.finfo(float).tiny

    def f(theta):
        b = np.exp(theta)
        value, grad = cost(b)
        value = max(float(value), tiny)
        return np.log(value), grad * b / value  # d log J^2 / d log b

    constraints = []
    if n > 1:
        G = np.diff(np.eye(n), axis=0)  # (n - 1, n): theta_{j+1} - theta_j
        constraints = [{"type": "ineq", "fun": lambda t: G @ t - gap, "jac": lambda t: G}]
    with np.errstate(over="ignore", invalid="ignore"):
        res = minimize(f, theta0, method="SLSQP", jac=True, bounds=[(lo, hi)] * n, constraints=constraints,
                       options={"maxiter": max_iter, "ftol": 1e-12})
    theta = np.sort(res.x)
    res.n_separated = int(np.sum(np.diff(theta) <= gap + 1e-6)) if n > 1 else 0
    return np.exp(theta), float(np.sqrt(np.exp(res.fun))), res


def optimize_roger_lags(data, lags0, bounds, max_iter=200, separation=0.0):
    r"""Optimise Roger's lags b_j around the linear inner fit (variable projection).

    Minimises :math:`J(b)` of the weighted least-squares Roger fit over
    :math:`\log b_j` inside the pole bounds (:func:`optimize_lags`; the inner fit and the
    exact gradient by :func:`lag_cost`, the same least squares as
    :func:`rfa._roger.roger_lstsq`).

    Returns
    -------
    lags : ndarray, shape (n_l,), ascending
    J : float
    result : scipy.optimize.OptimizeResult
    """
    target, scale = np.moveaxis(data.target, 0, -1), np.moveaxis(data.scale, 0, -1)
    return optimize_lags(lambda b: lag_cost(data, b, target, scale)[:2], lags0, bounds, max_iter, separation)


def fit_roger_optimized(table, n_lags, *, previous=None, pole_bounds=None, weights=None, match_steady=True,
                        backward_table=None, complex_coefficients=None, solver_options=None, max_iter=200,
                        lag_separation=0.3):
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
        SLSQP iterations of the lag optimisation.
    lag_separation : float
        :math:`\delta`: consecutive lags keep :math:`b_{j+1}/b_j \ge 1 + \delta` (default 0.3, as
        the minimum-state poles' ``pole_separation``); 0 lets them coalesce.

    Returns
    -------
    rfa.RogerModel
        ``fit_info["lag_optimisation"]`` records the optimiser's outcome (success, message,
        iterations, J of the least squares it optimised, ``at_separation``: how many pairs
        of consecutive lags the separation holds apart); ``fit_info["converged"]`` needs both
        the optimiser and Clarabel to succeed.

    Notes
    -----
    On some tables J keeps decreasing as lags approach each other (a multiple pole, or a
    complex pair the form cannot have): the minimum is not attained, the lag matrices grow
    with opposite signs and the optimiser cannot converge. The separation makes it a
    constrained minimum, reached and reported as converged; ``at_separation`` > 0 says
    that the table asks for poles Roger's form does not have (try ``"ms-complex"``).

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 2.0, 12)
    >>> s = 1j * k
    >>> tab = rfa.GAFTable(k, (1.0 + s / (s + 0.4))[:, None, None], 1.0)
    >>> round(float(rfa.fit(tab, "roger", 1).lags[0]), 4)
    0.4
    """
    integer("n_lags", n_lags)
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
        lags, J, res = optimize_roger_lags(data, lags0, bounds, max_iter=max_iter, separation=lag_separation)
        if best is None or J < best[1]:
            best = (lags, J, res)
    lags, J_lstsq, res = best
    model = fit_roger(table, lags, weights=weights, match_steady=match_steady, backward_table=backward_table,
                      complex_coefficients=complex_coefficients, solver_options=solver_options,
                      normalisation="appendix-a")  # the normalisation its lags were optimised for
    model.fit_info.update(lag_optimisation={"success": bool(res.success), "message": str(res.message),
                                            "iterations": int(res.nit), "J": J_lstsq,
                                            "at_separation": res.n_separated},
                          lag_separation=float(lag_separation),
                          converged=bool(res.success) and bool(model.fit_info["converged"]))
    if not res.success:
        warnings.warn(f"Roger fit with {n_lags} optimised lags: the lag optimisation did not converge "
                      f"({res.message}; J = {J_lstsq:.4g})", RuntimeWarning, stacklevel=2)
    return model
