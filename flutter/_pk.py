r"""Double scanning (p-k) on a tabulated aerodynamic matrix (Tran et al. 2003, Eq. 37-47).

For a small damping factor the aerodynamic matrix at :math:`s = pc/V` is replaced by its
harmonic value split into a stiffness and a damping part (Eq. 41-43),

.. math::
    K^*(ik) = K + q_d A'(k), \qquad C^*(ik) = C + q_d \frac{c}{V}\,\frac{A''(k)}{k},
    \qquad q_d = \tfrac12\rho V^2,

with :math:`A(ik) = A'(k) + iA''(k)` (element-wise real and imaginary parts), so that the
flutter equation becomes the eigenproblem of dimension 2m (Eq. 44-46)

.. math::
    H(ik)\,x = p\,x, \quad
    H = \begin{bmatrix} 0 & I \\ -M^{-1}K^*(ik) & -M^{-1}C^*(ik)\end{bmatrix}, \quad
    x = \begin{bmatrix} q \\ pq \end{bmatrix}, \quad k = |\operatorname{Im}p|\,c/V ,

that is :math:`T(p)\,q = [K^*(ik) + pC^*(ik) + p^2M]\,q = 0` with k tied to the root.

Two ways of solving it at one speed, for the same roots:

- *full* (2m < ``LOCAL_MIN_SIZE``, and the fallback): the reduced frequency is iterated to
  consistency (Eq. 47) by a secant step on :math:`g(k) = |\operatorname{Im}p(k)|c/V - k`
  after a first plain fixed-point step, each iterate taking all 2m eigenvalues of H(ik) and
  choosing by eigenvector continuity (:mod:`flutter._tracking`);
- *local* (2m >= ``LOCAL_MIN_SIZE``): Newton's method on (p, q) with the consistency
  condition built in, :math:`T(p, k(p))\,q = 0`, :math:`u^Hq = 1`; the derivative of the
  tables in k is a forward difference of the interpolation. A step costs one m x m LU.
  After each step the error of p is estimated from the residual and an approximate left
  eigenvector y (:math:`\delta p \approx y^H T q / y^H T' q`), so that a root predicted well
  is accepted after a single step; roots the Newton step cannot follow (eigenvector far from
  the previous one, wrong travelling direction, no convergence) are solved again by the
  full method.

Real roots (zero-stiffness modes, the zero-frequency roots of free structures, divergence):
a root with :math:`|\operatorname{Im}p| \le` ``REAL_RTOL`` s (s the largest in-vacuo
frequency) is solved with the aerodynamics at k = 0 and reported with k = 0, as Nastran's
PK does (KFREQ 0). It counts as inside the table when the table reaches k = 0 within its
first interval (:math:`k_1 \le k_2 - k_1`). Rigid-body branches start from the quasi-steady
roots at the first speed, one per root (:func:`flutter._tracking.start_rigid_branches`): the
plunge on the zero root, the pitch on the short period.

The speed continuation (predictions, strided sweep, jumps) is :mod:`flutter._continuation`.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np

from rfa import GAFTable

from ._continuation import Refiner, flag_duplicates, sweep
from ._interpolation_error import INTERPOLATIONS, interpolation_errors, interpolation_info
from ._results import REAL_RTOL, FlutterResult, NoDataError
from ._tracking import (ZERO_K, check_velocities, direction_mask, select, start_rigid_branches, unit_columns,
                        vacuum_branches)

__all__ = ["pk"]

log = logging.getLogger("flutter.pk")

#: state size 2m from which roots are followed by Newton steps, not full eigen-decompositions
LOCAL_MIN_SIZE = 16
#: Newton steps per root before the full method takes over
_LOCAL_STEPS = 8
#: relative step in k of the forward differences of the tables (the Newton step's dT/dk)
_SLOPE_STEP = 1e-6
#: a root predicted within this relative error keeps the table slopes of the nearby solved root
_SLOPE_KEEP = 1e-7


def _check_table(system, table, name):
    if not isinstance(table, GAFTable):
        raise ValueError(f"{name} must be an rfa.GAFTable, got {type(table).__name__}")
    if table.n_modes != system.n_modes:
        raise ValueError(
            f"{name} has {table.n_modes} x {table.n_modes} matrices but the system has {system.n_modes} coordinates"
        )
    c_t, c_s = table.reference_length, system.reference_length
    if abs(c_t - c_s) > 1e-12 * max(c_t, c_s):
        raise ValueError(f"reference lengths differ: {name} c = {c_t:g}, system c = {c_s:g}")


def _check_table_data(table, name):
    """The double scanning interpolates A''(k)/k over k > 0: it needs two such reduced frequencies."""
    k = table.k
    if np.count_nonzero(k > 0) < 2:
        raise NoDataError(
            f"p-k needs {name} at two or more reduced frequencies k > 0 (A''(k)/k, the aerodynamic damping, is "
            f"interpolated over k > 0), got k = {np.array2string(k, threshold=6)}: no result without such data"
        )


def _covers_zero(table):
    """Whether real roots (k = 0) count as inside ``table``: k_1 <= k_2 - k_1 (k = 0 within the first interval)."""
    k = table.k
    return bool(k[0] == 0.0 or (k.size > 1 and k[0] <= k[1] - k[0]))


class _DoubleScanning:
    r"""The p-k equations of one system and table(s) as a speed problem of :mod:`flutter._continuation`.

    Stored vectors (rows of ``X``), length 6m: the unit state vector [q; pq] (2m, the
    tracking part), an approximate left eigenvector y of T (m), the q at which y was
    computed (m), and the slopes :math:`F_k\hat q`, :math:`G_k\hat q` of the tables in k
    times the unit q of the root (m each, the Newton step's k-derivative term, see
    :meth:`_slope_term`); zero when unknown.
    """

    joint = False
    max_bisections = 0
    method_name = "p-k"

    def __init__(self, system, tables, direction, labels, p0, q0, tol, max_iter, interpolation="rational"):
        self.interpolation = interpolation
        self.m = m = system.n_modes
        self.K, self.C, self.M = system.K, system.C, system.M
        Minv = np.linalg.inv(system.M)
        self.MK, self.MC, self.Minv = Minv @ system.K, Minv @ system.C, Minv
        self.c, self.rho = system.reference_length, system.density
        self.tables = tables  # {1: forward table, -1: backward table, "re"/"im": even-odd tables}
        self.direction, self.labels = direction, labels
        self.n_branches = direction.size
        self.judged = np.ones(direction.size, bool)
        self.tol, self.max_iter = tol, max_iter
        self.k_floor = 1e-3 * tables[1].k_range[1]
        scale = float(np.abs(p0).max())
        self.scale = scale if scale > 0 else 1.0
        self.real_tol = REAL_RTOL * self.scale if not system.is_complex else 0.0
        self.p0, self.q0 = p0, q0
        self.eye = np.eye(m)
        self.row_size = 6 * m * m
        self.predicted_size = 2 * m
        self.local = 2 * m >= LOCAL_MIN_SIZE
        diag = [np.diag(np.diag(X)) for X in (system.K, system.C, system.M)]
        self.diagonal = all(np.array_equal(X, D) for X, D in zip((system.K, system.C, system.M), diag))
        self.Kd, self.Cd, self.Md = (np.diag(X) for X in (system.K, system.C, system.M))

    # ------------------------------------------------------------------ the table seam
    def parts(self, k):
        """Stiffness and damping parts F(k), G(k) of A (Eq. 42-43), each (n, m, m).

        The single place where p-k reads the table. Real system: F = A', G = A''/k (real
        and imaginary parts). Complex system: the even and odd parts in k of A_n(ik),
        F = [A_n(ik) + A_n(-ik)]/2 and G = [A_n(ik) - A_n(-ik)]/(2ik), interpolated through
        the two real-coefficient tables (Re F + ik Re G) and (Im F + ik Im G) built in
        :func:`_even_odd_tables`.
        """
        how = dict(bounds="extrapolate", method=self.interpolation)
        if -1 not in self.tables:
            return self.tables[1].interpolate_parts(k, **how)
        P1, Q1 = self.tables["re"].interpolate_parts(k, **how)
        P2, Q2 = self.tables["im"].interpolate_parts(k, **how)
        return P1 + 1j * P2, Q1 + 1j * Q2

    # ------------------------------------------------------------ speed-problem protocol
    def start(self, V0):
        """In-vacuo roots and vectors; the rigid-body branches start on the roots of H(0) at V0.

        H(0) is Eq. 45 at k = 0, the quasi-steady flutter equation; see
        :func:`flutter._tracking.start_rigid_branches`.
        """
        p, q = self.p0, self.q0
        x2 = unit_columns(np.concatenate([q, p[None, :] * q], axis=0), axis=0).T
        H = self.companion(*self.matrices(np.array([float(V0)]), np.zeros(1)))[0] if (p == 0).any() else None
        if H is not None and np.isfinite(H).all():  # not for complex-mode tables: A''(0) != 0 makes A''/k infinite
            w, X = np.linalg.eig(H)
            p, x2 = start_rigid_branches(p, x2, self.direction, self.scale, w, unit_columns(X, axis=0),
                                         np.abs(w) * self.c / V0 <= ZERO_K)
            log.debug("rigid-body branches start at %s (quasi-steady, V = %g)", p[self.p0 == 0], V0)
        return p.copy(), np.concatenate([x2, np.zeros((x2.shape[0], 4 * self.m), complex)], axis=1)

    def modes(self, X):
        return unit_columns(np.transpose(X[:, :, :self.m], (0, 2, 1)), axis=1)

    def reduced_frequency(self, V, p, direction):
        """k = |Im p| c / V of roots, 0 for the real roots (|Im p| <= real_tol)."""
        w = direction * p.imag
        return np.where(np.abs(p.imag) <= self.real_tol, 0.0, np.maximum(w, 0.0) * self.c / V)

    def in_range(self, V, P):
        k = self.reduced_frequency(V[:, None], P, self.direction[None, :])
        out = np.empty(P.shape, bool)
        for d in (1, -1):
            if d not in self.tables:
                continue
            cols = self.direction == d
            table = self.tables[d]
            out[:, cols] = table.in_range(k[:, cols]) | ((k[:, cols] == 0.0) & _covers_zero(table))
        return out

    def solve(self, V, branches, pred, xref):
        """Roots of rows (speed V[r], branch branches[r]) from predictions; see the module notes."""
        if not self.local:
            p, x2, its, conv = self._solve_full(V, branches, pred, xref[:, :2 * self.m])
            return _roots(self, p, x2, its, conv, None, None, None)
        # rows in the order of their reduced frequencies: the table is then read piece by piece
        V = np.broadcast_to(np.asarray(V, dtype=float), branches.shape)
        order = np.argsort(self.reduced_frequency(V, pred, self.direction[branches]), kind="stable")
        back = np.empty_like(order)
        back[order] = np.arange(order.size)
        p, x2, y, qy, slope, its, conv, doubt = (out[back] for out in self._solve_local(
            V[order], branches[order], pred[order], xref[order]))
        if doubt.any():
            log.debug("%d root(s) re-solved with the full eigen-decomposition", doubt.sum())
            sub = np.flatnonzero(doubt)
            ps, xs, its_s, conv[sub] = self._solve_full(V[sub], branches[sub], pred[sub], xref[sub, :2 * self.m])
            p[sub], x2[sub] = ps, xs
            y[sub], qy[sub], slope[sub] = 0.0, 0.0, 0.0
            its[sub] += its_s
        return _roots(self, p, x2, its, conv, y, qy, slope)

    # ------------------------------------------------------------------- full method
    def matrices(self, V, k):
        """Stacked :math:`M^{-1}K^*(ik)` and :math:`M^{-1}C^*(ik)` (Eq. 42-43), each (n, m, m)."""
        V = np.broadcast_to(V, k.shape)[:, None, None]
        qd = 0.5 * self.rho * V**2
        P, Q = self.parts(k)
        return self.MK + qd * (self.Minv @ P), self.MC + (qd * self.c / V) * (self.Minv @ Q)

    def companion(self, Kk, Ck):
        """H(ik) of Eq. 45 from the stacked matrices of :meth:`matrices`, shape (n, 2m, 2m)."""
        m = self.m
        H = np.zeros((Kk.shape[0], 2 * m, 2 * m), np.result_type(Kk, Ck))
        H[:, :m, m:] = self.eye
        H[:, m:, :m] = -Kk
        H[:, m:, m:] = -Ck
        return H

    def _solve_full(self, V, branches, pred, xref):
        """Eq. 47 with all 2m eigenvalues of H(ik) per iterate. Returns p, x (n, 2m), iterations, converged."""
        nb = len(branches)
        direction = self.direction[branches]
        c = self.c
        V = np.broadcast_to(np.asarray(V, dtype=float), (nb,))
        pred = np.asarray(pred, complex)
        k = self.reduced_frequency(V, pred, direction)
        p = pred.copy()
        x = np.asarray(xref, complex).copy()
        its = np.zeros(nb, dtype=int)
        conv = np.zeros(nb, dtype=bool)
        k_prev = np.full(nb, np.nan)
        g_prev = np.full(nb, np.nan)
        act = np.arange(nb)
        for it in range(1, self.max_iter + 1):
            ka = k[act]
            Kk, Ck = self.matrices(V[act], ka)
            w, X = np.linalg.eig(self.companion(Kk, Ck))
            idx, _ = select(xref[act], pred[act], X, w, self.scale, direction_mask(w, direction[act]))
            rows = np.arange(act.size)
            p[act] = w[rows, idx]
            x[act] = X[rows, :, idx]
            its[act] = it
            k_new = self.reduced_frequency(V[act], p[act], direction[act])
            g = k_new - ka
            done = np.abs(g) <= self.tol * np.maximum(k_new, self.k_floor)
            conv[act[done]] = True
            # next k: secant on g where two iterates exist, else a plain fixed-point step
            dk = ka - k_prev[act]
            with np.errstate(divide="ignore", invalid="ignore"):
                slope = (g - g_prev[act]) / dk
                k_sec = ka - g / slope
            use_sec = np.isfinite(k_sec) & (slope < -0.05) & (k_sec >= 0)
            k_next = np.where(use_sec, k_sec, k_new)
            k_prev[act], g_prev[act] = ka, g
            k[act] = k_next
            act = act[~done]
            if act.size == 0:
                break
        return p, x, its, conv

    # ------------------------------------------------------------------ local method
    def _tables_at(self, V, p, direction):
        """k of the roots and the tables F(k), G(k) there."""
        k = self.reduced_frequency(V, p, direction)
        F, G = self.parts(k)
        return k, F, G

    def _table_slopes(self, k, q, Fq, Gq):
        """F_k q and G_k q, (n, m) each: forward differences of the tables in k (step ``_SLOPE_STEP`` k)."""
        h = _SLOPE_STEP * np.maximum(k, self.k_floor)
        Fh, Gh = self.parts(k + h)
        return (_rmatvec(Fh, q) - Fq) / h[:, None], (_rmatvec(Gh, q) - Gq) / h[:, None]

    def _slope_term(self, V, p, direction, k, dFq, dGq):
        r"""b = (dk/dIm p)(dT/dk) q from the table slopes ``dFq`` = F_k q, ``dGq`` = G_k q; zero for real roots.

        With :math:`k = \pm\operatorname{Im}p\,c/V`, :math:`b = \pm (c/V) q_d (F_k + p (c/V) G_k) q`.
        It only enters the Newton step and the error estimate (the residual uses the tables
        at the root's own k), so a slope taken at a nearby k -- from a root solved at a nearby
        speed, or a secant of the Newton step -- changes only how fast Newton converges
        (its error enters the step in proportion to |b| / |T'q|), not the root.
        """
        qd = 0.5 * self.rho * V**2
        cv = self.c / V
        coef = np.where(k > 0, direction * cv * qd, 0.0)[:, None]
        return coef * (dFq + (p * cv)[:, None] * dGq)

    def _static_part(self, p):
        """K + pC + p^2 M for each root: (n, m, m), or its diagonal (n, m) when K, C, M are diagonal."""
        s = p[:, None]
        if self.diagonal:
            return self.Kd + s * self.Cd + (s * s) * self.Md
        s = s[:, :, None]
        return self.K + s * self.C + (s * s) * self.M

    def _assemble(self, V, p, F, G):
        """T(p) = K* + p C* + p^2 M (Eq. 42-43), stacked (n, m, m) complex."""
        qd = 0.5 * self.rho * V**2
        T = G * (p * qd * self.c / V)[:, None, None]
        T += F * qd[:, None, None]
        S = self._static_part(p)
        if self.diagonal:
            d = np.arange(self.m)
            T[:, d, d] += S
        else:
            T += S
        return T

    def _products(self, V, p, q, Fq, Gq):
        """Tq and T'q (T' = C* + 2pM, the holomorphic derivative) from F q and G q."""
        qd = 0.5 * self.rho * V**2
        cv = self.c / V
        if self.diagonal:
            Kq, Cq, Mq = q * self.Kd, q * self.Cd, q * self.Md
        else:
            Kq, Cq, Mq = q @ self.K.T, q @ self.C.T, q @ self.M.T
        s = p[:, None]
        Ckq = Cq + (qd * cv)[:, None] * Gq
        return Kq + qd[:, None] * Fq + s * Ckq + (s * s) * Mq, Ckq + 2.0 * s * Mq

    def _correction(self, w0, w1, w2, real):
        """(alpha, beta) real with w0 + alpha w1 + beta w2 = 0, as alpha + i beta; real roots: dp = -w0/w1."""
        det = w1.real * w2.imag - w2.real * w1.imag
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = (-w0.real * w2.imag + w2.real * w0.imag) / det
            beta = (-w1.real * w0.imag + w0.real * w1.imag) / det
            dp_real = -w0 / w1
        return np.where(real, dp_real, alpha + 1j * beta)

    def _estimate(self, y, r, a, b, real):
        """First-order error of p from the residual r = Tq and a left vector y (the Newton correction projected on y)."""
        yc = y.conj()
        return self._correction(*(np.einsum("bi,bi->b", yc, v) for v in (r, a, 1j * a + b)), real)

    def _solve_local(self, V, branches, pred, xref):
        """Newton's method on T(p, k(p)) q = 0, u^H q = 1 (rows independent); see the module notes."""
        m, n = self.m, len(branches)
        direction = self.direction[branches]
        V = np.broadcast_to(np.asarray(V, dtype=float), (n,))
        p = np.asarray(pred, complex).copy()
        x2ref = xref[:, :2 * m]
        q = unit_columns(xref[:, :m], axis=-1)
        y = xref[:, 2 * m:3 * m].copy()
        qy = xref[:, 3 * m:4 * m].copy()
        dFq, dGq = xref[:, 4 * m:5 * m].copy(), xref[:, 5 * m:].copy()
        # the left vector is trusted while the right one has turned little since it was computed
        fresh = np.abs(np.einsum("bi,bi->b", qy.conj(), q)) >= 1 - 1e-3
        its = np.zeros(n, dtype=int)
        conv = np.zeros(n, dtype=bool)
        fail = np.zeros(n, dtype=bool)
        ref = np.maximum(np.abs(p), self.k_floor * V / self.c)
        k, F, G = self._tables_at(V, p, direction)
        Fq, Gq = _rmatvec(F, q), _rmatvec(G, q)
        r, a = self._products(V, p, q, Fq, Gq)
        # the table slopes of a nearby solved root; forward differences here where they are unknown, or where
        # the prediction is far enough from the root for the slope's change to slow Newton down
        b = self._slope_term(V, p, direction, k, dFq, dGq)
        with np.errstate(invalid="ignore"):
            est = np.abs(self._estimate(y, r, a, b, k == 0.0))
        known = np.any(dFq != 0, axis=1) | np.any(dGq != 0, axis=1)
        new = np.flatnonzero((~known | ~(est <= _SLOPE_KEEP * ref)) & (k > 0))
        if new.size:
            dFq[new], dGq[new] = self._table_slopes(k[new], q[new], Fq[new], Gq[new])
            b[new] = self._slope_term(V[new], p[new], direction[new], k[new], dFq[new], dGq[new])
            with np.errstate(invalid="ignore"):
                est[new] = np.abs(self._estimate(y[new], r[new], a[new], b[new], False))
        # a prediction whose estimated error already meets the tolerance is the root (no LU)
        done = fresh & (est <= self.tol * ref)
        conv[done] = True
        act = np.flatnonzero(~done)
        if done.any():
            F, G, r, a, b = (X[act] for X in (F, G, r, a, b))
        # per-iteration state of the active rows only (compressed; most rows finish after one step)
        Va, pa, qa, da, ka, refa = V[act], p[act], q[act], direction[act], k[act], ref[act]
        ua = qa.copy()
        dFa, dGa = dFq[act], dGq[act]
        for it in range(1, _LOCAL_STEPS + 1):
            if act.size == 0:
                break
            real = ka == 0.0
            T = self._assemble(Va, pa, F, G)
            Z = _solve(T, np.stack([r, a, 1j * a + b], axis=2), self.scale)
            w = np.einsum("bi,bij->bj", ua.conj(), Z)
            dp = self._correction(w[:, 0], w[:, 1], w[:, 2], real)
            coef1 = np.where(real, dp, dp.real)
            coef2 = np.where(real, 0.0, dp.imag)
            dq = -(Z[:, :, 0] + coef1[:, None] * Z[:, :, 1] + coef2[:, None] * Z[:, :, 2])
            bad = ~np.isfinite(dp) | ~np.all(np.isfinite(dq), axis=1)
            pa = np.where(bad, pa, pa + dp)
            qa = np.where(bad[:, None], qa, qa + dq)
            p[act], q[act], its[act] = pa, qa, it
            # the tables at the new roots, and the error estimate of p from the residual and the left vector
            k0, F0, G0 = ka, F, G
            ka, F, G = self._tables_at(Va, pa, da)
            need = ~fresh[act]
            if need.any():  # a left vector for these rows: inverse iteration from the new root
                sub = np.flatnonzero(need)
                T1 = self._assemble(Va[sub], pa[sub], F[sub], G[sub])
                yl = _solve(np.conj(np.transpose(T1, (0, 2, 1))), ua[sub][..., None], self.scale)[..., 0]
                y[act[sub]] = unit_columns(yl, axis=-1)
                qy[act[sub]] = unit_columns(qa[sub], axis=-1)
                fresh[act[sub]] = True
            Fq, Gq = _rmatvec(F, qa), _rmatvec(G, qa)
            r, a = self._products(Va, pa, qa, Fq, Gq)
            # the table slopes from the secant of the step (the tables at both ends are known), where the
            # step in k is large enough for it not to be rounding
            dk = ka - k0
            sec = np.flatnonzero((np.abs(dk) > 1e-7 * np.maximum(ka, self.k_floor)) & (ka > 0) & (k0 > 0))
            if sec.size:
                inv = (1.0 / dk[sec])[:, None]
                dFa[sec] = (Fq[sec] - _rmatvec(F0[sec], qa[sec])) * inv
                dGa[sec] = (Gq[sec] - _rmatvec(G0[sec], qa[sec])) * inv
                dFq[act[sec]], dGq[act[sec]] = dFa[sec], dGa[sec]
            b = self._slope_term(Va, pa, da, ka, dFa, dGa)
            est = self._estimate(y[act], r, a, b, ka == 0.0)
            with np.errstate(invalid="ignore"):
                done = ((np.abs(est) <= self.tol * refa) | (np.abs(dp) <= self.tol * refa)) & ~bad
            fail[act[bad]] = True
            conv[act[done]] = True
            keep = ~done & ~bad
            if not keep.any():
                break
            act = act[keep]
            Va, pa, qa, ua, da, ka, refa = Va[keep], pa[keep], qa[keep], ua[keep], da[keep], ka[keep], refa[keep]
            F, G, r, a, b, dFa, dGa = (X[keep] for X in (F, G, r, a, b, dFa, dGa))
        x2 = unit_columns(np.concatenate([q, p[:, None] * q], axis=1), axis=-1)
        corr = np.abs(np.einsum("bd,bd->b", x2ref.conj(), x2))
        wrong_way = ~direction_mask(p[:, None], direction)[:, 0]
        doubt = ~conv | fail | (corr < 0.5) | wrong_way
        # stored for the unit q (the one the next solve starts from)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = 1.0 / np.linalg.norm(q, axis=1)[:, None]
        slope = np.concatenate([dFq, dGq], axis=1) * np.where(np.isfinite(scale), scale, 0.0)
        return p, x2, y, qy, slope, its, conv, doubt


def _roots(problem, p, x2, its, conv, y, qy, slope):
    from ._continuation import Roots

    n, m = p.size, problem.m
    if y is None:
        y = np.zeros((n, m), complex)
        qy = np.zeros((n, m), complex)
        slope = np.zeros((n, 2 * m), complex)
    return Roots(p, np.concatenate([x2, y, qy, slope], axis=1), its, conv, None)


def _matvec(A, v):
    """Stacked A @ v: (n, m, m) x (n, m) -> (n, m)."""
    return np.matmul(A, v[..., None])[..., 0]


def _rmatvec(A, v):
    """Stacked A @ v for a real or complex A and a complex v, without converting a real A to complex."""
    if np.iscomplexobj(A):
        return _matvec(A, v)
    # the complex v as (n, m, 2) real pairs (a view): one real product gives both parts
    v = np.ascontiguousarray(v, dtype=complex)
    out = np.matmul(A, v.view(float).reshape(v.shape + (2,)))
    return out.reshape(v.shape[:-1] + (2 * v.shape[-1],)).view(complex)


def _solve(A, B, scale):
    """Stacked solve of A X = B; a matrix singular to working precision (a root predicted exactly) is nudged."""
    try:
        return np.linalg.solve(A, B)
    except np.linalg.LinAlgError:
        out = np.empty(np.broadcast_shapes(A.shape[:-1] + (1,), B.shape), np.result_type(A, B))
        for i in range(A.shape[0]):
            try:
                out[i] = np.linalg.solve(A[i], B[i])
            except np.linalg.LinAlgError:
                nudge = 1e-13 * max(np.abs(A[i]).max(), 1e-300) * np.eye(A.shape[-1])
                out[i] = np.linalg.solve(A[i] + nudge, B[i])
        return out


def pk(system, table, velocities, *, tol=1e-9, max_iter=50, backward_table=None, interpolation="rational",
       interpolation_error=True):
    r"""Flutter roots by the double scanning (p-k) method on a GAF table (Eq. 44-47).

    Parameters
    ----------
    system : flutter.AeroelasticSystem
        K, C, M (m coordinates, real or complex), reference length c and density rho.
    table : rfa.GAFTable
        A(ik) with m x m matrices and the same reference length as ``system``, at two or
        more reduced frequencies k > 0; :math:`A'(k)` and :math:`A''(k)/k` are
        interpolated between them by ``interpolation``.
    velocities : array_like, shape (nV,)
        Flow speeds, > 0 and strictly increasing (the sweep is a continuation).
    tol : float
        Relative tolerance on the reduced frequency and the root: a root is converged when
        its change (full method: of :math:`k`) or its estimated error (Newton steps) is at
        most ``tol`` :math:`\max(|p|, 10^{-3} k_{max} V/c)`.
    max_iter : int
        Iterations per root and speed; roots that do not converge are flagged in
        ``result.converged`` (and a ``RuntimeWarning`` is issued).
    backward_table : rfa.GAFTable, optional
        Complex systems only: the table of the opposite phase number -n (= N - n).
        The roots with Im p < 0 (the wave travelling the other way) need
        :math:`A_n(-ik) = \overline{A_{-n}(ik)}`, which the phase-n table does not
        contain. With it, 2m branches are computed and the split of Eq. 42-43 uses the
        even and odd parts in k, :math:`F = [A_n(ik) + A_n(-ik)]/2`,
        :math:`G = [A_n(ik) - A_n(-ik)]/(2ik)`: the complex-coordinate form of the real
        2m-dimensional p-k of the paper (Eq. 34), exact for an A linear in s. It is
        required for a complex system and must share ``table.k``.
    interpolation : {"rational", "spline", "linear"}
        How A(ik) is interpolated between the tabulated k (:meth:`rfa.GAFTable.interpolate`):
        ``"rational"`` (default) a rational model of the table on common poles (vector-fitting
        pole relocation, number of poles by cross-validation, fitted once per table and cached)
        plus a cubic spline of its residuals, accurate on coarse tables of smooth aerodynamics;
        ``"spline"`` cubic splines of A' and A''/k; ``"linear"`` piecewise linear (DLR Loads
        Kernel's choice). ``studies/pk_interpolation.py`` compares them against the number of
        tabulated k.
    interpolation_error : bool
        Estimate the interpolation error of every flutter onset (default; for ``"spline"``
        and ``"linear"`` that builds the rational interpolant too). False skips it
        (``info["interpolation_error"]`` is None): for callers that run p-k on many tables of
        their own and do not read it.

    Returns
    -------
    FlutterResult
        ``method = "pk"``; ``in_range`` is False where a root's reduced frequency
        lies outside the table (then the table is continued linearly and a
        ``RuntimeWarning`` says so: the double scanning is not valid there, typically
        at low speed where k = omega c / V is large). Real roots have k = 0.
        ``info["interpolation"]`` describes the interpolant (method; rational: poles and
        cross-validation errors), and ``info["interpolation_error"]`` estimates, for every
        flutter onset, how much the point owes to the interpolation between the tabulated k
        (``relative_error``, ``velocity_error``, ``frequency_error``; see
        :mod:`flutter._interpolation_error`).

    Raises
    ------
    NoDataError
        If the table has fewer than two reduced frequencies k > 0, or if no root of the
        sweep is both converged and inside the table: there is no result, which is not
        the same as "no flutter".

    Notes
    -----
    Branches: a real system has one branch per mode (the root with Im p >= 0; its
    conjugate is implied). Each branch chooses, at every iteration, the eigenvalue of
    the right travelling direction whose eigenvector is closest to the branch's vector
    at the previous speed (plus an eigenvalue-distance tie-breaker), see
    :mod:`flutter._tracking`. The flutter point is then found by root finding on the
    damping crossing, re-solving the p-k equations at intermediate speeds
    (:meth:`FlutterResult.flutter_point`). At a flutter point the root is harmonic and
    p-k is exact; away from it the damping is only a first-order approximation, which
    :func:`flutter.state_space_eigen` on a minimum-state model does not need.

    Examples
    --------
    >>> import numpy as np, flutter
    >>> from flutter.cases import typical_section
    >>> case = typical_section()
    >>> res = flutter.pk(case.system, case.gaf(np.linspace(0, 2, 41)), np.linspace(1.5, 2.5, 21))
    >>> Vf, wf = res.flutter_point()
    >>> round(Vf, 3), round(wf, 3)
    (2.184, 0.649)
    """
    V = check_velocities(velocities)
    _check_table(system, table, "table")
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        raise ValueError(f"tol must be a positive number, got {tol!r}") from None
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"tol must be in (0, 1), got {tol!r}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    tables = {1: table}
    if backward_table is not None:
        if not system.is_complex:
            raise ValueError(
                "backward_table is for complex systems (phase number 0 < n < N/2); a real system's "
                "roots with Im p < 0 are the conjugates of those with Im p > 0"
            )
        _check_table(system, backward_table, "backward_table")
        tables[-1] = backward_table
        if not np.array_equal(backward_table.k, table.k):
            raise ValueError("backward_table must be tabulated at the same reduced frequencies as table")
        tables.update(_even_odd_tables(table, backward_table))
    elif system.is_complex:
        raise ValueError(
            "a complex system (phase number 0 < n < N/2) needs backward_table, the table of phase number -n: "
            "the p-k split of A and the roots travelling in the -n direction need A_n(-ik) = conj(A_{-n}(ik))"
        )
    _check_table_data(table, "table")
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {', '.join(map(repr, INTERPOLATIONS))}, got {interpolation!r}")

    direction, p0, q0, labels = vacuum_branches(system, both_directions=-1 in tables)
    problem = _DoubleScanning(system, tables, direction, labels, p0, q0, tol, int(max_iter), interpolation)
    sw = sweep(problem, V)
    P, X, its, conv = sw.P, sw.X, sw.iterations, sw.converged
    for i, j in sw.jumps[:3]:
        warnings.warn(
            f"p-k: the root of {labels[j]} jumped at V = {V[i]:g} (from {P[i - 1, j]:.4g} to {P[i, j]:.4g}): no "
            "consistent p-k root is left near the previous one, which happens to strongly damped modes (p-k "
            "assumes harmonic motion); use state_space_eigen on a rational model there",
            RuntimeWarning, stacklevel=2,
        )
    kk = problem.reduced_frequency(V[:, None], P, direction[None, :])
    in_range = problem.in_range(V, P)
    flag_duplicates(P, direction, conv, labels, V, "p-k", X[:, :, :2 * problem.m])
    real = np.abs(P.imag) <= problem.real_tol
    if (~conv).any():
        bad = np.argwhere(~conv)
        warnings.warn(
            f"p-k: {bad.shape[0]} root(s) did not converge in {max_iter} iterations (first: V = {V[bad[0, 0]]:g}, "
            f"{labels[bad[0, 1]]}); they are flagged False in result.converged",
            RuntimeWarning, stacklevel=2,
        )
    if not (conv & in_range).any():
        lo, hi = table.k_range
        why = (f"every root lies outside the table [{lo:g}, {hi:g}] (reduced frequencies {kk.min():.4g} to "
               f"{kk.max():.4g}): extend the table or change the speeds" if not in_range.any() else
               f"no root is both converged and inside the table [{lo:g}, {hi:g}] ({int(conv.sum())} converged, "
               f"{int(in_range.sum())} inside)")
        raise NoDataError(f"p-k: no result for V = {V[0]:g}..{V[-1]:g}: {why}")
    osc_out = ~in_range & ~real
    if osc_out.any():
        out = np.argwhere(osc_out)
        lo, hi = table.k_range
        ks = kk[osc_out]
        how = [text for cond, text in (
            ((ks < lo).any(), "below its first k down to k = 0 (A' even in k; near-zero roots of free structures)"),
            ((ks > hi).any(), "beyond its last k linearly (low speed, large k)")) if cond]
        warnings.warn(
            f"p-k: {out.shape[0]} root(s) have reduced frequencies outside the table [{lo:g}, {hi:g}] (first: "
            f"V = {V[out[0, 0]]:g}, k = {kk[out[0, 0], out[0, 1]]:.4g}, {labels[out[0, 1]]}); the double scanning "
            f"is not valid there: the table was continued {' and '.join(how)}, and those roots are flagged False "
            "in result.in_range",
            RuntimeWarning, stacklevel=2,
        )
    if real.any():
        names = [labels[j] for j in np.flatnonzero(real.any(axis=0))]
        log.info("p-k: real roots (zero frequency, k = 0) on %s", ", ".join(names))

    A0 = table.A[0] if table.has_steady else table.interpolate(np.array([0.0]), bounds="extrapolate",
                                                               method=interpolation)[0]
    result = FlutterResult(
        velocity=V, eigenvalues=P, converged=conv, iterations=its, in_range=in_range,
        direction=direction, labels=labels, method="pk", eigenvectors=problem.modes(X),
        static=(system.K, A0, system.density),
        info=dict(reference_length=system.reference_length, tol=tol, max_iter=int(max_iter),
                  k_range=table.k_range, reduced_frequency=kk, scale=problem.scale,
                  jumps=[(float(V[i]), int(j)) for i, j in sw.jumps]),
        refine=Refiner(problem, V, P, X),
    )
    result.info["interpolation"] = interpolation_info(tables, interpolation)
    result.info["interpolation_error"] = (interpolation_errors(system, problem.parts, tables, interpolation, result)
                                          if interpolation_error else None)
    return result


#: the even/odd tables of the last few (forward, backward) pairs, so that their interpolants are fitted once
_EVEN_ODD = []


def _even_odd_tables(forward, backward):
    """Real-coefficient tables (Re F + ik Re G) and (Im F + ik Im G) of a complex system.

    With F = [A_n(ik) + A_n(-ik)]/2 and ikG = [A_n(ik) - A_n(-ik)]/2, A_n(-ik) = conj(A_{-n}(ik)),
    so that the tables' element-wise real part and imaginary part over k interpolate the
    smooth, even functions Re F, Im F, Re G, Im G. The pair of the same two table objects
    is reused (tables are immutable), with the interpolants already fitted on it.
    """
    for f, b, tables in _EVEN_ODD:
        if f is forward and b is backward:
            return tables
    tables = _even_odd_split(forward, backward)
    _EVEN_ODD.insert(0, (forward, backward, tables))
    del _EVEN_ODD[8:]
    return tables


def _even_odd_split(forward, backward):
    A_minus = np.conj(backward.A)
    F = 0.5 * (forward.A + A_minus)
    ikG = 0.5 * (forward.A - A_minus)
    c = forward.reference_length
    return {"re": GAFTable(forward.k, F.real + 1j * ikG.imag, c),
            "im": GAFTable(forward.k, F.imag - 1j * ikG.real, c)}
