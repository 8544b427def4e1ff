r"""Alternating least squares for the minimum-state form with fixed poles (Tran et al. 2003, Appendix A).

With the poles R fixed, :math:`\hat A(s) = A_0 + sA_1 + s^2A_2 + sD(sI-R)^{-1}E` is
bilinear in (D, E). Appendix A alternates two linear problems:

(iii) D fixed: for each column j, the j-th columns of A1, A2 (and A0 if fitted) and of
E solve one least-squares problem coupling the elements i = 1..m of that column;

(iv) E fixed: for each row i, the i-th rows of A1, A2 (and A0) and of D.

Each half step cannot increase the cost J, which is iterated to convergence. The
paper draws the poles at random; the method can stall depending on them, which is
why it is the baseline the NLS of :mod:`rfa._minimum_state` has to beat.

The polynomial coefficients enter each element linearly and alone, so they are
eliminated once and for all by projecting every element's residual on the complement of
the weighted polynomial columns (:class:`rfa._ms_cost.MSCost`); steps (iii) and (iv)
are then m small normal-equation solves of n_p unknowns each, from Gram matrices of the
lag functions (the same minimisers as the paper's joint solves, about 40 times faster on
the 12-mode strip wing than the stacked least-squares problems).
"""

from __future__ import annotations

import logging

import numpy as np

from ._fitdata import lstsq
from ._ms_cost import MSCost, PoleLayout

__all__ = ["als_fit", "lag_values", "polish_polynomial"]

log = logging.getLogger(__name__)


def lag_values(data, poles, D, E, s=None):
    """s D (sI - R)^-1 E at s (default the table's i k) for real poles, shape (n, m, m)."""
    phi = data.lag_basis(poles, s)
    return np.einsum("il,nl,lj->nij", D, phi, E)


def polish_polynomial(data, poles, D, E):
    """Optimal polynomial coefficients for a given lag part (real poles); returns (poly (m, m, n_poly), J)."""
    y = np.moveaxis(data.target - lag_values(data, poles, D, E), 0, -1)
    coef, cost = lstsq(data.poly_basis()[None, None], y, np.moveaxis(data.scale, 0, -1), data.complex)
    return coef, float(np.sqrt(np.sum(cost)))


def _stacked(X, axis, complex_):
    return np.concatenate([X.real, X.imag], axis=axis) if complex_ else np.real(X)


def als_fit(data, poles, D0, *, max_iter=500, tol=1e-9):
    r"""Appendix-A alternating least squares with the poles fixed.

    Parameters
    ----------
    data : FitData
    poles : ndarray, shape (n_p,), < 0
    D0 : ndarray, shape (m, n_p)
        Starting D ("chosen arbitrarily" in the paper).
    max_iter : int
        Maximum number of (iii)+(iv) sweeps.
    tol : float
        Stop when J decreases by less than ``tol`` relative over one sweep.

    Returns
    -------
    dict
        ``poly`` (m, m, n_poly), ``D`` (m, n_p), ``E`` (n_p, m), ``J``, ``history``
        (J after each sweep), ``iterations``, ``converged``.
    """
    poles = np.asarray(poles, dtype=float)
    n = poles.size
    cost = MSCost(data, PoleLayout(n, 0, data.complex))
    bases = cost.bases(poles, 0)
    D = _stacked(np.asarray(D0), 1, data.complex)
    history = []
    converged = False
    J = np.inf
    for it in range(1, max_iter + 1):
        E = cost.best_E(poles, D, bases)  # (iii)
        D = cost.best_D(poles, E, bases)  # (iv)
        J_new = float(np.sqrt(cost.evaluate(poles, D, E, 0, bases)["f"] * cost.f0))
        history.append(J_new)
        log.debug("ALS sweep %d: J = %.6e", it, J_new)
        if np.isfinite(J) and J - J_new <= tol * max(J, np.finfo(float).tiny):
            converged = True
            break
        J = J_new
    if data.complex:
        D, E = D[:, :n] + 1j * D[:, n:], E[:n] + 1j * E[n:]
    poly, J_new = polish_polynomial(data, poles, D, E)
    return {"poly": poly, "D": D, "E": E, "J": J_new, "history": history, "iterations": len(history),
            "converged": converged}
