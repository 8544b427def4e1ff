r"""The extended modified matrix-Padé form: lags of their own for each column of A.

Roger's form shares its lags by all elements and pays m states per lag; Karpel's minimum
state shares n_p poles and pays one state per pole through the rank-one factors D, E.
The modified matrix Padé form (Vepa 1977; Edwards 1977) gives each column j of A (each
generalized coordinate q_j the force responds to) its own lags :math:`b_{jl}`, and the
extended form of Tiffany and Adams (1988, "EMMP", with the number of lags varying per
column) chooses them by nonlinear optimisation:

.. math::
    \hat A(s) = A_0 + s A_1 + s^2 A_2 + \sum_{j=1}^{m} \sum_{l=1}^{n_j}
                \frac{s}{s + b_{jl}}\, a_{jl}\, e_j^T,
    \qquad a_{jl} \in \mathbb{R}^m \ (\mathbb{C}^m \text{ for complex modes}),

with :math:`e_j` the j-th unit vector. Its realization (Eq. 48 of Tran et al. 2003) has one
state per lag, :math:`n_s = \sum_j n_j`: :math:`D = [\dots a_{jl} \dots]`,
:math:`R = \operatorname{diag}(-b_{jl})`, :math:`E` the rows :math:`e_j^T`.

The cost J of Appendix A separates by columns, :math:`J^2 = \sum_j J_j^2`, and for given
lags each column is a linear least-squares problem (the Roger inner fit restricted to that
column), so the lags of each column are found by variable projection
(:func:`rfa._roger_lags.optimize_lags`: SLSQP on :math:`\log b` with the exact gradient, consecutive
lags of a column kept apart by a ratio 1 + delta as Roger's). The states are given to
the columns greedily: each next lag goes to the column whose J_j^2 it lowers most.

References
----------
R. Vepa, Finite state modeling of aeroelastic systems, NASA CR-2779 (1977).
J. W. Edwards, Unsteady aerodynamic modeling and active aeroelastic control, SUDAAR 504,
Stanford University (1977).
S. H. Tiffany, W. M. Adams, Nonlinear programming extensions to rational function
approximation methods for unsteady aerodynamic forces, NASA TP-2776 (1988).
"""

from __future__ import annotations

import logging
import time
import warnings

import numpy as np

from .checks import integer
from ._fitdata import FitData, check_pole_bounds
from ._minimum_state import _useful_range
from ._model import RationalModel
from ._roger_lags import lag_cost, optimize_lags

__all__ = ["fit_matrix_pade"]

log = logging.getLogger(__name__)


class _Column:
    """Column j of the table: its linear least squares for given lags and the optimised lags per count."""

    def __init__(self, data, j, bounds, max_iter, separation):
        self.data, self.j, self.bounds, self.max_iter, self.separation = data, j, bounds, max_iter, separation
        self.y = data.target[:, :, j].T  # (m rows i, nk)
        self.w = data.scale[:, :, j].T
        self.best = {}  # n_lags -> (lags, J^2, success, lags held apart by the separation)

    def lstsq(self, lags):
        """Coefficients (m, n_poly + n_l) and J_j^2 of the column for given lags."""
        cost, _, coef = lag_cost(self.data, lags, self.y, self.w)
        return coef, cost

    def fit(self, n):
        """Optimised lags of this column with n lags (log-spaced start and continuation from n - 1)."""
        if n in self.best:
            return self.best[n]
        if n == 0:
            self.best[0] = (np.zeros(0), self.lstsq(np.zeros(0))[1], True, 0)
            return self.best[0]
        b_lo, b_hi = _useful_range(self.data, self.bounds)
        starts = [np.geomspace(b_lo, b_hi, n + 2)[1:-1] if n > 1 else np.array([np.sqrt(b_lo * b_hi)])]
        prev = self.best.get(n - 1)
        if prev is not None and prev[0].size:
            edges = np.log(np.concatenate([[b_lo], prev[0], [b_hi]]))
            g = int(np.argmax(np.diff(edges)))
            starts.append(np.sort(np.append(prev[0], np.exp(0.5 * (edges[g] + edges[g + 1])))))
        best = None
        for lags0 in starts:
            lags, J, res = optimize_lags(lambda b: lag_cost(self.data, b, self.y, self.w)[:2], lags0, self.bounds,
                                         self.max_iter, self.separation)
            if best is None or J**2 < best[1]:
                best = (lags, J**2, bool(res.success), res.n_separated)
        self.best[n] = best
        return best


def fit_matrix_pade(table, n_states, *, lags_per_column=None, pole_bounds=None, weights=None, match_steady=True,
                    backward_table=None, complex_coefficients=None, max_iter=200, lag_separation=0.3):
    r"""Fit the extended modified matrix-Padé form (lags per column) with ``n_states`` auxiliary states.

    Parameters
    ----------
    table : rfa.GAFTable
        Tabulated A(ik), shape (nk, m, m).
    n_states : int
        Total number of lags :math:`\sum_j n_j` (= auxiliary states), >= 1.
    lags_per_column : sequence of int, optional
        :math:`n_j` of each column (summing to ``n_states``); default: given greedily.
    pole_bounds : (float, float), optional
        Bounds (lower, upper) < 0 on the poles -b; default as the minimum-state fits.
    weights, match_steady, backward_table, complex_coefficients
        As for :func:`rfa.fit_roger` (the same cost J of Appendix A).
    max_iter : int
        SLSQP iterations per lag optimisation.
    lag_separation : float
        :math:`\delta`: consecutive lags of a column keep :math:`b_{l+1}/b_l \ge 1 + \delta`
        (default 0.3, as Roger's); without it lags that the data pull together coalesce and
        the optimisation cannot converge (:func:`rfa._roger_lags.optimize_lags`).

    Returns
    -------
    rfa.RationalModel
        ``fit_info``: method ``"matrix_pade"``, ``lags`` (one list per column),
        ``converged`` (every lag optimisation succeeded), ``at_separation`` (pairs of lags
        held apart by the separation), J, time.

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 2.0, 16)
    >>> s = 1j * k[:, None, None]
    >>> A = np.eye(2) + s * np.array([[2.0, 0.0], [1.0, 0.0]]) / (s + 0.3) \
    ...     + s * np.array([[0.0, 1.0], [0.0, 3.0]]) / (s + 1.2)
    >>> model = rfa.fit(rfa.GAFTable(k, A, 1.0), "extended", 2)
    >>> [np.round(b, 4).tolist() for b in model.fit_info["lags"]], model.n_states
    ([[0.3], [1.2]], 2)
    """
    integer("n_states", n_states)
    data = FitData(table, weights=weights, match_steady=match_steady, complex_coefficients=complex_coefficients,
                   backward_table=backward_table)
    if not np.any(data.k > 0):
        raise ValueError("the table has only k = 0: lags cannot be fitted")
    bounds = check_pole_bounds(pole_bounds, data)
    m = data.m
    t0 = time.perf_counter()
    cols = [_Column(data, j, bounds, max_iter, lag_separation) for j in range(m)]
    counts = None
    if lags_per_column is not None:
        counts = np.asarray(lags_per_column)
        if counts.shape != (m,) or not np.issubdtype(counts.dtype, np.integer) or np.any(counts < 0) \
                or counts.sum() != n_states:
            raise ValueError(f"lags_per_column must be {m} integers >= 0 summing to n_states = {n_states}, "
                             f"got {lags_per_column!r}")
        counts = counts.astype(int)
    c = 2 if data.complex else 1
    most = 2 * data.n_effective_k // c - data.n_poly  # lags a column's elements can carry (real data per element)
    if lag_separation > 0:  # and that fit apart inside the pole bounds
        most = min(most, 1 + int(np.log(bounds[0] / bounds[1]) / np.log1p(lag_separation)))
    if lags_per_column is None:
        if n_states > m * most:
            data.check_unknowns(c * (data.n_poly + -(-n_states // m)), 2,
                                f"a matrix-Padé fit with {n_states} lags over {m} columns (per element)")
        counts = np.zeros(m, dtype=int)
        for _ in range(n_states):  # the next lag where it lowers J^2 most
            gain = [col.fit(n)[1] - col.fit(n + 1)[1] if n < most else -np.inf for col, n in zip(cols, counts)]
            counts[int(np.argmax(gain))] += 1
    data.check_unknowns(c * (data.n_poly + int(counts.max())), 2,
                        f"a matrix-Padé fit with {int(counts.max())} lag(s) in one column (per element)")
    A_poly = np.zeros((m, m, data.n_poly), dtype=complex if data.complex else float)
    D_cols, E_rows, poles, lags, success, at_separation = [], [], [], [], True, 0
    for j, (col, n) in enumerate(zip(cols, counts)):
        b, _, ok, held = col.fit(int(n))
        at_separation += held
        coef, _ = col.lstsq(b)
        A_poly[:, j] = coef[:, :data.n_poly]
        for l in range(b.size):
            D_cols.append(coef[:, data.n_poly + l])
            e = np.zeros(m)
            e[j] = 1.0
            E_rows.append(e)
            poles.append(-b[l])
        lags.append(b.tolist())
        success &= ok
        log.info("matrix Pade column %d: lags %s", j, np.round(b, 6).tolist())
    A0, A1, A2 = data.split_poly(A_poly)
    D = np.stack(D_cols, axis=1)
    E = np.stack(E_rows, axis=0)
    info = {"method": "matrix_pade", "n_states": int(n_states), "lags": lags, "lags_per_column": counts.tolist(),
            "converged": bool(success), "status": "converged" if success else "lag optimisation not converged",
            "lag_separation": float(lag_separation), "at_separation": int(at_separation),
            "time": time.perf_counter() - t0, "pole_bounds": list(bounds), "steady_matched": data.match_steady,
            "weighted": weights is not None, "two_sided": backward_table is not None}
    model = RationalModel(A0, A1, A2, D, np.array(poles), E, table.reference_length, labels=table.labels,
                          fit_info=info)
    model.fit_info["J"] = data.cost(model(data.s))
    if not success:
        warnings.warn(f"matrix-Padé fit with {n_states} states: a lag optimisation did not converge "
                      f"(J = {model.fit_info['J']:.4g})", RuntimeWarning, stacklevel=2)
    return model
