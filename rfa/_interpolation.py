r"""Interpolation of a GAF table between its reduced frequencies (the A(ik) that p-k evaluates).

The double scanning method (paper Eq. 42-47) needs A(ik) at reduced frequencies between the
tabulated ones, through its two parts :math:`A'(k)` and :math:`A''(k)/k`. Three interpolants:

``"rational"``
    A rational model of the table plus a cubic spline of what it leaves,
    :math:`A(ik) \approx \hat A(ik) + S(k)`, with :math:`\hat A(s) = C_0 + sC_1 + s^2C_2 +
    \sum_l R_l/(s - a_l)` on :math:`n_p` common poles placed by vector-fitting pole relocation
    (:mod:`rfa._pole_relocation`) and S the cubic spline through the residuals
    :math:`A(ik_j) - \hat A(ik_j)` (so the tabulated values are reproduced exactly). The number
    of poles is chosen by leave-one-out cross-validation: for each candidate :math:`n_p` the
    interpolant is rebuilt without one interior node at a time (poles relocated again) and
    the error of its prediction of the left-out matrix is measured; the candidate with the
    smallest error is kept (0 poles is a candidate: a quadratic polynomial plus the spline).
``"spline"``
    Cubic splines of :math:`A'(k)` and of :math:`[A''(k) - A''(0)]/k` (the project's scheme
    until issue 17).
``"linear"``
    Piecewise linear :math:`A'(k)` and :math:`A''(k)`, as DLR's Loads Kernel p-k does.

Why a rational model (the default of :func:`flutter.pk`): unsteady aerodynamics of
attached flow are analytic in the right half-plane of s with a branch point at s = 0 --
Theodorsen's function has :math:`\operatorname{Im}C(k) \sim k\ln k` -- which a few real
poles reproduce, and which local polynomials between sparse points do not: the spline of
:math:`A''/k` is log-singular as k -> 0, and linear interpolation has an O(h^2) error with
a large constant. Measured on the typical section with 16 k linearly spaced in [0.01, 3]
(``studies/pk_interpolation.py``, flutter speed / frequency error): -1.25 / +3.7 % (spline),
-0.66 / -0.35 % (linear), +0.0001 / -0.0002 % (rational); 8 k: +0.27 / -13 %, -5.4 / +2.9 %,
+0.005 / -0.004 %. On dense tables the three agree. Not for tables with non-smooth
aerodynamics: across the acoustic cut-on cusps of a compressible cascade every interpolant
is off by the same 0.2-0.4 % on 8-24 k, and the error estimate of :func:`flutter.pk` does not
see it (README, issue 17).

Cost: the cross-validation refits the rational part about 10 times per candidate; a table's
interpolant takes 0.1-2 s to build (more candidates for tables that need more poles) and is
built once per table object (:meth:`rfa.GAFTable.interpolant`).

Outside the table: the rational part is evaluated as it is (it has the right limits), the
residual spline is continued below the first tabulated k with an even real part (quadratic
in k^2 through the first two nodes, as the spline of the table) and an imaginary part
proportional to k, and linearly above the last; the spline and linear schemes as
described in :class:`rfa.GAFTable`.

References
----------
B. Gustavsen and A. Semlyen, IEEE Trans. Power Delivery 14 (1999) 1052-1061 (pole relocation).
"""

from __future__ import annotations

import logging
import time

import numpy as np
from scipy.interpolate import make_interp_spline

from ._pole_relocation import fit_coefficients, log_spaced_poles, partial_fraction_basis, relocate_poles

__all__ = ["METHODS", "make_interpolant", "SplineInterpolant", "LinearInterpolant", "RationalInterpolant"]

log = logging.getLogger(__name__)

#: interpolation methods of :meth:`rfa.GAFTable.interpolate` and :func:`flutter.pk`
METHODS = ("rational", "spline", "linear")
#: the largest number of poles the cross-validation tries
MAX_POLES = 12
#: interior nodes left out, at most, by the cross-validation (evenly spread over the table)
MAX_LOO_NODES = 8
#: cross-validation error at which more poles are not tried (weighted, relative to the diagonal)
CV_TOL = 1e-5
#: pole relocation iterations of a leave-one-out refit (from the poles of the whole table)
LOO_ITERATIONS = 3
#: candidates tried after the best without improving on it before the search stops
CV_PATIENCE = 3


def _is_real_type(k, A):
    """Real-mode table (A(-ik) = conj A(ik)): A(0) real, or k = 0 absent (same rule as the fits)."""
    if k[0] != 0.0:
        return True
    return not bool(np.max(np.abs(A[0].imag)) > 1e-6 * max(float(np.max(np.abs(A))), np.finfo(float).tiny))


def _quotient(imag, slope0, k):
    """Im v(k) / k, with the limit ``slope0`` (d Im v / dk at 0) where k = 0 and Im v(0) = 0."""
    kk = k[:, None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        q = imag / kk
    zero = k == 0
    if zero.any():
        q[zero] = np.where(imag[zero] == 0, slope0[zero], q[zero])
    return q


class _Interpolant:
    """Common part: ``values(k)`` -> A(ik) (n, m, m) and ``parts(k)`` -> (A', A''/k), k checked by the table."""

    method = None

    def __init__(self, k, A):
        self.k = np.asarray(k, dtype=float)
        self.A = np.asarray(A, dtype=complex)
        self.info = {"method": self.method}

    def values(self, k):
        raise NotImplementedError

    def parts(self, k):
        raise NotImplementedError


class SplineInterpolant:
    r"""The table's own cubic splines of :math:`A'` and :math:`[A'' - A''(0)]/k` (Eq. 42-43).

    A view of :meth:`rfa.GAFTable.interpolate` (``method="spline"``, continued outside the
    table as described there), with the interface of the other interpolants.
    """

    method = "spline"

    def __init__(self, table):
        self.table = table
        self.k, self.A = table.k, table.A
        self.info = {"method": self.method}

    def values(self, k):
        return self.table.interpolate(k, bounds="extrapolate")

    def parts(self, k):
        return self.table.interpolate_parts(k, bounds="extrapolate")


class LinearInterpolant(_Interpolant):
    r"""Piecewise linear :math:`A'(k)` and :math:`A''(k)` (DLR Loads Kernel's p-k).

    :math:`A''/k` is the interpolated :math:`A''` over k; below the first tabulated k > 0
    (without k = 0 in the table) :math:`A''` is taken proportional to k, and above the last
    both parts continue with the slope of the last interval.
    """

    method = "linear"

    def _linear(self, k):
        x, y = self.k, self.A
        if x.size == 1:
            return np.repeat(y[:1], k.size, axis=0)
        i = np.clip(np.searchsorted(x, k, side="right") - 1, 0, x.size - 2)
        t = ((k - x[i]) / (x[i + 1] - x[i]))[:, None, None]
        out = (1 - t) * y[i] + t * y[i + 1]
        below = k < x[0]
        if below.any():  # real part held, imaginary part proportional to k
            out[below] = y[0].real[None] + 1j * (k[below] / x[0])[:, None, None] * y[0].imag[None]
        return out

    def values(self, k):
        return self._linear(k)

    def parts(self, k):
        v = self._linear(k)
        slope0 = np.broadcast_to(self.A[0].imag / self.k[0] if self.k[0] > 0 else
                                 ((self.A[1].imag - self.A[0].imag) / (self.k[1] - self.k[0]) if self.k.size > 1 else
                                  np.zeros(self.A.shape[1:])), v.shape)
        return v.real, _quotient(v.imag, slope0, k)


class _ResidualSpline:
    r"""Cubic spline of a complex residual r(k_j), continued outside the nodes.

    Below :math:`k_1`: the real part as an even function of k, :math:`\Re r(k_1) + \beta(k^2 -
    k_1^2)` through the first two nodes (a real-mode table's A' is even in k: continuing it
    with odd terms gives A'(0) wrong, which makes the rigid plunge of a table starting at
    k = 0.001 a growing root, see :class:`rfa.GAFTable`), the imaginary part proportional to
    k. Above the last node: linear with the end slope.
    """

    def __init__(self, k, r):
        self.k = k
        deg = min(3, k.size - 1)
        self.re = make_interp_spline(k, r.real, k=deg, axis=0) if k.size > 1 else None
        self.im = make_interp_spline(k, r.imag, k=deg, axis=0) if k.size > 1 else None
        self.r0 = r[0]
        self.beta = (r[1].real - r[0].real) / (k[1] ** 2 - k[0] ** 2) if k.size > 1 else 0.0 * r[0].real

    def values(self, k, derivative=False):
        """r(k), or dr/dk with ``derivative``, shape (n, m, m) complex."""
        lo, hi = self.k[0], self.k[-1]
        n = k.size
        if self.re is None:
            base = np.zeros((n,) + self.r0.shape, complex) if derivative else np.repeat(self.r0[None], n, axis=0)
            return base
        kc = np.clip(k, lo, hi)
        nu = 1 if derivative else 0
        out = self.re(kc, nu) + 1j * self.im(kc, nu)
        above = k > hi
        if above.any() and not derivative:
            out[above] += (k[above] - hi)[:, None, None] * (self.re(hi, 1) + 1j * self.im(hi, 1))[None]
        below = k < lo
        if below.any():
            kb = k[below][:, None, None]
            if derivative:
                out[below] = 2 * kb * self.beta[None] + 1j * (self.r0.imag / lo)[None]
            else:
                out[below] = self.r0.real[None] + (kb**2 - lo**2) * self.beta[None] + 1j * (kb / lo) * self.r0.imag[None]
        return out


def _element_weights(A):
    r"""Weight of each element: :math:`1/\max(\sqrt{D_iD_j}, \max_k|A_{ij}|)`, :math:`D_i = \max_k|A_{ii}|`.

    Invariant to the scaling of the modes (mass-normalised or not); elements that are zero
    (uncoupled modes) or at rounding level (below 1e-10 of the largest entry) get 0.
    """
    mx = np.max(np.abs(A), axis=0)
    d = np.diag(mx)
    w = 1.0 / np.maximum(np.maximum(np.sqrt(np.outer(d, d)), mx), np.finfo(float).tiny)
    w[mx <= 1e-10 * max(float(mx.max()), np.finfo(float).tiny)] = 0.0
    return w


class RationalInterpolant(_Interpolant):
    r"""Rational model of the table on common poles plus a cubic spline of its residuals.

    Parameters
    ----------
    k : ndarray, shape (nk,)
        Tabulated reduced frequencies, increasing, >= 0.
    A : ndarray, shape (nk, m, m), complex
    n_poles : int, optional
        Number of poles; default: chosen by leave-one-out cross-validation among 0 ..
        :data:`MAX_POLES` (fewer when the table is short: see Notes).
    start_poles : ndarray, optional
        Starting poles of the relocation (default ``n_poles`` real poles log-spaced over k).
    max_iterations : int
        Pole relocation iterations at most.

    Attributes
    ----------
    poles : ndarray, complex
        The common poles :math:`a_l` (Re < 0; reduced, like k).
    n_poles : int
    cv_converged : bool
        The cross-validation error of the kept candidate reached :data:`CV_TOL` (False when it
        was kept because more poles did no better, or when ``n_poles`` was given).
    info : dict
        method, n_poles, poles, cross-validation errors per candidate (``cv``), cv_converged,
        relocation iterations, fit time.

    Notes
    -----
    Element weights (relocation and cross-validation):
    :math:`w_{ij} = 1/\max(\sqrt{D_iD_j}, \max_k|A_{ij}|)` with :math:`D_i = \max_k |A_{ii}|`,
    so that coupling terms count relative to the diagonal and the modes' scaling does not
    matter; zero rows and columns (uncoupled modes) are left out. The cross-validation error
    of a candidate is :math:`\big(\operatorname{mean}_j \sum_{ij} w_{ij}^2
    |\tilde A^{(-j)}_{ij}(ik_j) - A_{ij}(ik_j)|^2\big)^{1/2}` over at most
    :data:`MAX_LOO_NODES` interior nodes j. A candidate needs, per element and without one
    node, at least two more real data than real unknowns: :math:`3 + n_p \le 2(n_k - 1) - 2`
    (minus one for a real A(0)); complex-mode tables (complex coefficients, k >= 0 only):
    :math:`2(3 + n_p) \le 2(n_k - 1) - 2`. The search stops after two candidates without
    improvement.
    """

    method = "rational"

    def __init__(self, k, A, n_poles=None, *, start_poles=None, max_iterations=30):
        super().__init__(k, A)
        t0 = time.perf_counter()
        k, A = self.k, self.A
        self.real_type = _is_real_type(k, A)
        self.weights = _element_weights(A)
        cv, fits = {}, {}
        self.loo_nodes, self.loo_errors = np.zeros(0, int), {}
        if n_poles is None:
            n_poles, cv, fits = self._cross_validate()
        if int(n_poles) in fits:
            self.__dict__.update(fits[int(n_poles)])
        else:
            self._fit(int(n_poles), start_poles, max_iterations)
        self.cv = cv
        self._candidates = fits
        self.info.update(n_poles=self.n_poles, poles=[[float(p.real), float(p.imag)] for p in self.poles],
                         cv={int(n): float(e) for n, e in cv.items()}, cv_converged=self.cv_converged,
                         iterations=self._iterations,
                         relocation_converged=self._converged, time=time.perf_counter() - t0)
        log.info("rational interpolant: %d poles (cross-validation %s), %.3f s", self.n_poles, cv,
                 self.info["time"])

    # ------------------------------------------------------------------ fit
    def max_poles(self, n_k=None):
        """Largest number of poles the cross-validation tries on ``n_k`` points (default the table's)."""
        n_k = self.k.size if n_k is None else n_k
        data = 2 * (n_k - 1) - (1 if self.k[0] == 0.0 and self.real_type else 0) - 2
        n = data - 3 if self.real_type else data // 2 - 3
        return int(max(0, min(MAX_POLES, n)))

    def _fit(self, n_poles, start_poles=None, max_iterations=30):
        k, A = self.k, self.A
        m = A.shape[1]
        s = 1j * k
        F = A.reshape(k.size, m * m)
        w = self.weights.ravel()
        start = log_spaced_poles(k, n_poles) if start_poles is None else start_poles
        self.poles, self._iterations, self._converged = relocate_poles(
            s, F[:, w > 0], start, weights=w[w > 0], real_type=self.real_type, max_iterations=max_iterations)
        self.n_poles = n_poles
        self.coef = fit_coefficients(s, F, self.poles, real_type=self.real_type).reshape(-1, m, m)
        self.residual = _ResidualSpline(k, A - self.rational_part(k))

    _STATE = ("poles", "n_poles", "coef", "residual", "_iterations", "_converged")

    @property
    def cv_converged(self):
        """The cross-validation error of this candidate reached :data:`CV_TOL` (False if it was not measured)."""
        return bool(self.cv) and self.cv.get(self.n_poles, np.inf) <= CV_TOL

    def _state(self):
        return {name: getattr(self, name) for name in self._STATE}

    def variant(self, n_poles):
        """The same table's interpolant with ``n_poles`` poles (the cross-validation's fit when it made one)."""
        if n_poles == self.n_poles:
            return self
        if n_poles in self._candidates:
            other = object.__new__(RationalInterpolant)
            other.__dict__.update({k: v for k, v in self.__dict__.items() if k not in self._STATE})
            other.__dict__.update(self._candidates[n_poles])
            other.info = dict(self.info, n_poles=n_poles, poles=[[float(p.real), float(p.imag)] for p in other.poles])
            return other
        return RationalInterpolant(self.k, self.A, n_poles)

    def alternative(self):
        r"""The next candidate down and how much of the change to it is this interpolant's error.

        Returns
        -------
        other : RationalInterpolant or None
            One pole less (one more when this one has none); None if there is no other candidate.
        factor : float
            The rate :math:`\rho` at which the cross-validation error fell with the last poles:
            the geometric mean of :math:`\epsilon(j)/\epsilon(j-1)` for the (up to) three last
            candidates j <= n_p, at most 1 (for no poles: :math:`\epsilon(0)/\epsilon(1)`). If
            the error falls geometrically with the number of poles, as for attached-flow
            aerodynamics, the change between this interpolant and ``other`` is the error of
            ``other``, and times :math:`\rho` this one's. 1 when the errors are not known (a
            number of poles given by the caller).
        """
        n = self.n_poles
        other = n - 1 if n >= 1 else (n + 1 if n + 1 <= self.max_poles() else None)
        if other is None:
            return None, 1.0
        cv = self.cv
        pairs = [(j, j - 1) for j in range(max(1, n - 2), n + 1)] if n >= 1 else [(0, 1)]
        ratios = [cv[a] / cv[b] for a, b in pairs if cv.get(a) is not None and cv.get(b)]
        factor = float(np.exp(np.mean(np.log(ratios)))) if ratios and all(r > 0 for r in ratios) else 1.0
        return self.variant(other), min(factor, 1.0)

    def rational_part(self, k, derivative=False):
        r"""The rational model :math:`\hat A(ik)` (or :math:`d\hat A/ds`), shape (n, m, m)."""
        phi = partial_fraction_basis(1j * np.asarray(k, dtype=float), self.poles, real_type=self.real_type,
                                     derivative=derivative)
        return np.einsum("nb,bij->nij", phi, self.coef)

    def _cross_validate(self):
        nk = self.k.size
        n_max = self.max_poles(nk)
        interior = np.arange(1, nk - 1)
        self.loo_nodes, self.loo_errors = interior[:0], {}
        if interior.size == 0:
            return 0, {}, {}
        if interior.size > MAX_LOO_NODES:
            interior = interior[np.round(np.linspace(0, interior.size - 1, MAX_LOO_NODES)).astype(int)]
        self.loo_nodes = interior
        cv, fits, best, stall = {}, {}, None, 0
        for n in range(n_max + 1):
            self._fit(n)
            fits[n] = self._state()
            err = [self.leave_one_out(j) for j in interior]
            self.loo_errors[n] = np.array(err)
            cv[n] = float(np.sqrt(np.mean([np.sum((self.weights * np.abs(e)) ** 2) for e in err])))
            if best is None or cv[n] < cv[best]:
                best, stall = n, 0
            else:
                stall += 1
            if stall >= CV_PATIENCE or cv[best] <= CV_TOL:
                break
        return best, cv, fits

    def leave_one_out(self, j):
        r"""Error at node j of the interpolant rebuilt without it: :math:`\tilde A^{(-j)}(ik_j) - A(ik_j)`, (m, m).

        Same number of poles, relocated again on the other nodes (:data:`LOO_ITERATIONS`
        iterations from this interpolant's poles, same element weights), coefficients and
        residual spline refitted. The spline's value at :math:`k_j` is a fixed combination of
        the residuals at the other nodes (:meth:`_spline_row`), so no spline is built.
        """
        keep = np.arange(self.k.size) != j
        k, A = self.k[keep], self.A[keep]
        m = A.shape[1]
        s = 1j * k
        F = A.reshape(k.size, m * m)
        w = self.weights.ravel()
        poles = relocate_poles(s, F[:, w > 0], self.poles, weights=w[w > 0], real_type=self.real_type,
                               max_iterations=LOO_ITERATIONS)[0]
        coef = fit_coefficients(s, F, poles, real_type=self.real_type)
        basis = partial_fraction_basis(np.r_[s, 1j * self.k[j]], poles, real_type=self.real_type)
        residual = F - basis[:-1] @ coef
        predicted = basis[-1] @ coef + self._spline_row(j) @ residual
        return predicted.reshape(m, m) - self.A[j]

    def _spline_row(self, j):
        """Weights c (nk - 1,) with S(k_j) = c . r for the residual spline S through the nodes other than j."""
        rows = self.__dict__.setdefault("_spline_rows", {})
        if j not in rows:
            keep = np.arange(self.k.size) != j
            x = self.k[keep]
            rows[j] = make_interp_spline(x, np.eye(x.size), k=min(3, x.size - 1), axis=0)(self.k[j])
        return rows[j]

    # ------------------------------------------------------------------ evaluation
    def values(self, k):
        k = np.asarray(k, dtype=float)
        return self.rational_part(k) + self.residual.values(k)

    def parts(self, k):
        k = np.asarray(k, dtype=float)
        v = self.values(k)
        # d Im v / dk at k = 0: Im(i dA/ds) = Re(dA/ds) of the rational part, plus the residual's slope
        zero = k == 0
        slope0 = np.zeros(v.shape)
        if zero.any():
            kz = k[zero]
            slope0[zero] = self.rational_part(kz, derivative=True).real + self.residual.values(kz, True).imag
        return v.real, _quotient(v.imag, slope0, k)


def make_interpolant(method, table):
    """The interpolant ``method`` of :data:`METHODS` of ``table`` (an :class:`rfa.GAFTable`)."""
    if method == "rational":
        return RationalInterpolant(table.k, table.A)
    if method == "spline":
        return SplineInterpolant(table)
    if method == "linear":
        return LinearInterpolant(table.k, table.A)
    raise ValueError(f"interpolation method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
