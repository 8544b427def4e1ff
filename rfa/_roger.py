r"""Roger's rational approximation as a convex least-squares problem (cvxpy + Clarabel).

.. math:: \hat A(s) = A_0 + s A_1 + s^2 A_2 + \sum_{j=1}^{n_l} \frac{s}{s + b_j} A_{2+j}

For fixed lags b_j the model is linear in the coefficient matrices, so the weighted fit
of Appendix A is a convex quadratic programme; exact steady matching and exact matching
at chosen reduced frequencies (in the spirit of Karpel and Strul) are linear equality
constraints.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ._fitdata import FitData, lstsq, realify, slow_poles
from ._model import RogerModel

__all__ = ["fit_roger"]


def _check_lags(lags):
    b = np.asarray(lags, dtype=float)
    if b.ndim == 0:
        b = b.reshape(1)
    if b.ndim != 1 or b.size == 0:
        raise ValueError(f"lags must be a non-empty 1-D array of Roger lags b_j > 0, got shape {b.shape}")
    if not np.all(np.isfinite(b)) or np.any(b <= 0):
        raise ValueError(
            f"lags must be Roger lags b_j > 0 (the model's poles are -b_j), got {b.tolist()}"
        )
    if np.unique(b).size != b.size:
        raise ValueError(f"lags must be distinct, got {b.tolist()}")
    return b


def _basis(data, lags, s=None):
    """Columns [1,] s, s^2, s/(s+b_1) ... at s (default the table's i k), shape (n, n_poly + n_l)."""
    return np.concatenate([data.poly_basis(s), data.lag_basis(-lags, s)], axis=-1)


def _model_from_coefficients(data, lags, coef, fit_info):
    """coef (m, m, n_poly + n_l) -> RogerModel."""
    A0, A1, A2 = data.split_poly(coef)
    lag_matrices = np.moveaxis(coef[..., data.n_poly:], -1, 0)
    fit_info = {**fit_info, "two_sided": data.backward_table is not None}
    return RogerModel(A0, A1, A2, lags, lag_matrices, data.table.reference_length,
                      labels=data.table.labels, fit_info=fit_info)


def roger_lstsq(data, lags):
    """Unconstrained weighted Roger fit by batched linear least squares (no cvxpy).

    The inner problem of the lag optimisation in :func:`rfa.select_poles`, and an
    independent check of the convex solve.

    Parameters
    ----------
    data : FitData
    lags : ndarray, shape (n_l,), > 0

    Returns
    -------
    coef : ndarray, shape (m, m, n_poly + n_l)
    J : float
    """
    phi = _basis(data, lags)
    coef, cost = lstsq(phi[None, None], np.moveaxis(data.target, 0, -1), np.moveaxis(data.scale, 0, -1), data.complex)
    return coef, float(np.sqrt(np.sum(cost)))


def fit_roger(table, lags=None, *, weights=None, match_steady=True, match_k=None, complex_coefficients=None,
              solver_options=None, backward_table=None, normalisation="modal", poles=None):
    r"""Fit Roger's form with the given lags by convex least squares (cvxpy, Clarabel).

    Parameters
    ----------
    table : rfa.GAFTable
        Tabulated A(ik), shape (nk, m, m).
    lags : array_like, shape (n_l,)
        Lag roots b_j > 0 (reduced); the model's poles are -b_j. (Given positionally
        as before; the keyword ``poles=`` still works but is deprecated: these are lags,
        the model's poles are their negatives.)
    weights : array_like, optional
        :math:`w_{ijk}` of Appendix A, shape (nk,), (m, m) or (nk, m, m), >= 0.
    match_steady : bool
        Fix A0 = A(0) when k = 0 is tabulated (otherwise A0 is fitted).
    match_k : array_like, optional
        Reduced frequencies (inside the table's range) where the model must equal the
        table exactly (the table is interpolated there); linear equality constraints.
    complex_coefficients : bool, optional
        Complex coefficient matrices, default for complex-mode tables (A(0) complex).
    solver_options : dict, optional
        Passed to Clarabel through ``cvxpy.Problem.solve``.
    backward_table : rfa.GAFTable, optional
        Complex-mode tables (phase number 0 < n < N/2): the table of phase number N - n
        on the same k. The fit then also matches :math:`A_n(-ik) = \overline{A_{N-n}(ik)}`,
        so that the model holds for the waves travelling both ways (the roots with
        Im p < 0 of a complex system); without it those roots rest on the model's
        extrapolation to negative k. Needs complex coefficients.
    normalisation : {"modal", "appendix-a"}
        The element normalisation M_ij of the cost (:mod:`rfa._fitdata`): "modal" (the
        default) does not change with the units of the table or the scaling of its
        modes; "appendix-a" is the paper's :math:`\max(1, \max_k |A_{ij}|^2)`.

    Returns
    -------
    rfa.RogerModel
        ``fit_info`` holds method, solver status, J (Appendix A, as :func:`rfa.fit_error`),
        J_modal, normalisation, solve time, lags, constraints, poles_below_data (lags below
        the smallest tabulated nonzero k).

    Raises
    ------
    ValueError
        Bad lags, weights, ``match_k`` outside the table, or more unknowns than data.

    Warns
    -----
    RuntimeWarning
        When Clarabel does not report an optimum, and for lags below half the smallest
        tabulated nonzero k (and below k_max / 200): the table hardly determines them.
    RuntimeError
        If Clarabel reports the problem infeasible (e.g. too many ``match_k``) or fails.

    Notes
    -----
    Per element (i, j) the unknowns are :math:`A_{0,ij}` (unless matched), :math:`A_{1,ij}`,
    :math:`A_{2,ij}` and :math:`A_{2+l,ij}`; with the design :math:`\Phi_{kq}` of the basis
    functions :math:`[1,] s, s^2, s/(s+b_l)` at :math:`s = ik_k` and the residual scale
    :math:`w_{ijk}/\sqrt{M_{ij}}`, the cost :math:`J^2 = \sum_{ijk} |w_{ijk}(A_{ij} - \Phi
    x_{ij})_k|^2 / M_{ij}` is minimised over all elements at once (one cvxpy problem,
    real and imaginary parts stacked). The realization has m states per lag.

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 1.0, 6)
    >>> s = 1j * k
    >>> A = (2.0 + s + s / (s + 0.3))[:, None, None]
    >>> model = rfa.fit_roger(rfa.GAFTable(k, A, 1.0), [0.3])
    >>> round(float(model.lag_matrices[0, 0, 0]), 6), model.n_states
    (1.0, 1)
    """
    import cvxpy as cp

    if poles is not None:
        if lags is not None:
            raise ValueError("give the Roger lags once: fit_roger(table, lags), not also poles=")
        warnings.warn("fit_roger(table, poles=...) is deprecated: the argument holds the lags b_j > 0 (the "
                      "model's poles are -b_j); call fit_roger(table, lags)", DeprecationWarning, stacklevel=2)
        lags = poles
    if lags is None:
        raise ValueError("fit_roger needs the lags b_j > 0: fit_roger(table, lags)")
    lags = _check_lags(lags)
    data = FitData(table, weights=weights, match_steady=match_steady, complex_coefficients=complex_coefficients,
                   backward_table=backward_table, normalisation=normalisation)
    m, p = data.m, data.n_poly + lags.size
    n_real = p * (2 if data.complex else 1)
    data.check_unknowns(n_real, 2, f"a Roger fit with {lags.size} lag(s) (per element)")
    t0 = time.perf_counter()
    B = realify(_basis(data, lags), data.complex)  # (2nk, n_real)
    E = m * m
    Y = np.concatenate([data.target.real, data.target.imag], axis=0).reshape(2 * data.nk, E)
    S = np.concatenate([data.scale, data.scale], axis=0).reshape(2 * data.nk, E)
    X = cp.Variable((n_real, E))
    objective = cp.Minimize(cp.sum_squares(cp.multiply(S, Y - B @ X)))
    constraints = []
    kc = None
    if match_k is not None:
        kc = np.atleast_1d(np.asarray(match_k, dtype=float))
        if kc.ndim != 1 or not np.all(np.isfinite(kc)):
            raise ValueError(f"match_k must be a 1-D array of finite reduced frequencies, got {match_k!r}")
        if not np.all(table.in_range(kc)):
            lo, hi = table.k_range
            raise ValueError(f"match_k values {kc[~table.in_range(kc)].tolist()} are outside the table's range [{lo:g}, {hi:g}]")
        target_c = table.interpolate(kc)
        if data.match_steady:
            target_c = target_c - data.A0[None]
            kc_eff = kc[kc > 0]
            target_c = target_c[kc > 0]
        else:
            kc_eff = kc
        if kc_eff.size:
            Bc = realify(_basis(data, lags, 1j * kc_eff), data.complex)
            Yc = np.concatenate([target_c.real, target_c.imag], axis=0).reshape(2 * kc_eff.size, E)
            # rows of identically zero basis (imaginary part at k = 0) carry no constraint
            keep = np.any(Bc != 0, axis=1)
            constraints.append(Bc[keep] @ X == Yc[keep])
    problem = cp.Problem(objective, constraints)
    try:
        problem.solve(solver=cp.CLARABEL, **(solver_options or {}))
    except cp.error.SolverError as exc:
        raise RuntimeError(f"Clarabel failed on the Roger fit: {exc}") from None
    status = problem.status
    if status in (cp.INFEASIBLE, cp.UNBOUNDED, cp.INFEASIBLE_INACCURATE, cp.UNBOUNDED_INACCURATE) or X.value is None:
        raise RuntimeError(
            f"the Roger fit has no solution (Clarabel status {status!r})"
            + ("; the match_k constraints may be too many for the number of unknowns" if kc is not None else "")
        )
    elapsed = time.perf_counter() - t0
    x = X.value.T.reshape(m, m, n_real)
    coef = x[..., :p] + 1j * x[..., p:] if data.complex else x
    values = _basis(data, lags) @ coef.reshape(E, p).T  # (nk, E)
    values = values.reshape(data.nk, m, m) + (data.A0[None] if data.match_steady else 0.0)
    J = FitData(table, weights=weights, match_steady=False, complex_coefficients=data.complex,
                backward_table=backward_table).cost(values)  # Appendix A, as fit_error reports it
    J_modal = FitData(table, weights=weights, match_steady=False, complex_coefficients=data.complex,
                      backward_table=backward_table, normalisation="modal").cost(values)
    info = {
        "method": "roger", "solver": "clarabel", "status": status, "converged": status == cp.OPTIMAL,
        "J": J, "J_modal": J_modal, "normalisation": normalisation, "time": elapsed, "lags": lags.tolist(),
        "steady_matched": data.match_steady,
        "match_k": None if kc is None else kc.tolist(), "complex_coefficients": data.complex,
        "weighted": weights is not None,
    }
    if status != cp.OPTIMAL:
        warnings.warn(f"Roger fit: Clarabel status {status!r} (J = {J:.4g}); the result may be inaccurate",
                      RuntimeWarning, stacklevel=2)
    info["poles_below_data"] = slow_poles(data, lags, "Roger fit", stacklevel=2)
    return _model_from_coefficients(data, lags, coef, info)
