r"""The minimum-state least-squares cost with its exact first and second derivatives.

The minimum-state NLS (:mod:`rfa._minimum_state`) minimises, over the poles and the
factors D, E of the lag part,

.. math::
    f = \sum_{e=(i,j)} c_e^2\, \big\| P_g\, w_g \odot \big(y_e - \tilde\Phi(\theta)\, u_e(D, E)\big) \big\|^2,

the J^2 of Appendix A with the polynomial part projected out: :math:`y_e` is element e of
the table (real parts, then imaginary parts, minus A0 when it is matched), :math:`c_e w_g`
its residual scale (factor c_e times the profile w_g over k of its weight group g),
:math:`P_g = I - Q_gQ_g^T` removes the best polynomial :math:`[1,] s, s^2` (the optimal A0,
A1, A2 of each element for the given lags), :math:`\tilde\Phi` are the lag functions of
the poles and :math:`u_e` their coefficients, bilinear in D (row i) and E (column j).

Poles (:class:`PoleLayout`): n_real real poles r < 0, one state each, lag function
:math:`s/(s - r)`; and n_pairs complex-conjugate pairs :math:`\sigma \pm i\omega`, two
states with the real block :math:`[[\sigma, \omega], [-\omega, \sigma]]` of R, whose lag
part :math:`s\,[d_a, d_b]\,(sI - R_b)^{-1}\,[e_a; e_b]` is
:math:`\phi_a (d_a e_a^T + d_b e_b^T) + \phi_b (d_a e_b^T - d_b e_a^T)` with
:math:`\phi_a = s(s-\sigma)/\Delta`, :math:`\phi_b = s\omega/\Delta`,
:math:`\Delta = (s-\sigma)^2 + \omega^2`. Both kinds are one list of basis functions and
one bilinear map :math:`u_{e,t} = \sum \pm D_{ip}E_{qj}` (:attr:`PoleLayout.terms`), so one
code serves real poles, pairs and their mixtures, real or complex coefficients.

Derivatives (why they are written out): with
:math:`r_e = B_g u_e - \tilde y_e`, :math:`B_g = P_g \operatorname{diag}(w_g)\tilde\Phi`,
the gradient and the exact Hessian need only the Gram matrix of the basis functions and
of their first derivatives in :math:`\theta`, and the projections :math:`B^T r_e` of the
residuals on the basis and on its first and second derivatives. Per element the Hessian
is a small dense block over (poles, row i of D, column j of E),
:math:`2c_e^2 M_e^T G M_e` (Gauss-Newton part, :math:`M_e` the Jacobian of the residual in
the Gram basis) plus the second-order terms of the residual (bilinear D-E term, second
pole derivatives, mixed pole-factor terms). The whole Hessian costs
:math:`O(m^2 (n_\theta + 2n_p)^2 n_b)` flops; differentiating the cost graph twice by
automatic differentiation needs one sweep per unknown, about 50 times more on the
12-mode Goland table with 8 poles (measured: 12.5 ms against 0.2 ms per Hessian).

Variable projection of E (:meth:`MSCost.reduced`): for fixed poles and D the cost is
quadratic in E with the block-diagonal Hessian :math:`H_{EE}` (one block per column j),
so E is eliminated exactly; the reduced cost has the gradient of the full cost at the
optimal E and the Hessian :math:`H_{xx} - H_{xE} H_{EE}^{+} H_{Ex}` (Schur complement), with
x = (poles, D): IPOPT then works on n_theta + m n_p unknowns instead of n_theta + 2 m n_p,
and every iterate has the best E for its poles and D.
"""

from __future__ import annotations

import numpy as np

from ._fitdata import realify

__all__ = ["PoleLayout", "MSCost", "weight_groups"]


class PoleLayout:
    """Real poles and complex-conjugate pairs of a minimum-state lag part: parameters, states, basis.

    Parameters
    ----------
    n_real : int
        Real poles r_l < 0 (one state each), stored first.
    n_pairs : int
        Complex-conjugate pairs :math:`\\sigma \\pm i\\omega` (two states each), after the real poles.
    complex_coefficients : bool
        Complex D and E (complex-mode tables): twice the real unknowns per state.

    Attributes
    ----------
    n_theta : int
        Pole parameters: r_l, then (sigma_k, omega_k) per pair.
    n_states : int
        n_real + 2 n_pairs.
    n_t : int
        Real basis columns (n_states, doubled for complex coefficients).
    n_p : int
        Real unknowns per row of D and per column of E (n_states, doubled for complex coefficients).
    terms : ndarray, shape (n_terms, 4), int
        (t, p, q, sign): :math:`u_t \\mathrel{+}= \\text{sign}\\, D_p E_q` of the real stacked unknowns.
    """

    def __init__(self, n_real, n_pairs=0, complex_coefficients=False):
        self.n_real, self.n_pairs = int(n_real), int(n_pairs)
        self.complex = bool(complex_coefficients)
        self.n_theta = self.n_states = self.n_real + 2 * self.n_pairs
        c = 2 if self.complex else 1
        self.n_t = self.n_p = c * self.n_states
        terms = [(l, l, l, 1) for l in range(self.n_real)]
        for k in range(self.n_pairs):
            a = self.n_real + 2 * k
            b = a + 1
            terms += [(a, a, a, 1), (a, b, b, 1), (b, a, b, 1), (b, b, a, -1)]
        if self.complex:  # u' = T(D', E') - T(D'', E''), u'' = T(D', E'') + T(D'', E')
            n = self.n_states
            terms = sum(([(t, p, q, s), (t, p + n, q + n, -s), (t + n, p, q + n, s), (t + n, p + n, q, s)]
                         for t, p, q, s in terms), [])
        self.terms = np.array(terms, dtype=int).reshape(-1, 4)
        # first derivative columns kappa: (theta index, basis column); second: (a, b, column), a <= b
        d1, d2 = [], []
        for l in range(self.n_real):
            d1.append((l, l))
            d2.append((l, l, l))
        for k in range(self.n_pairs):
            sig, om = self.n_real + 2 * k, self.n_real + 2 * k + 1
            for t in (sig, om):  # basis columns a, b share the indices of (sigma, omega)
                d1 += [(sig, t), (om, t)]
                d2 += [(sig, sig, t), (sig, om, t), (om, om, t)]
        if self.complex:
            n = self.n_states
            d1 += [(a, t + n) for a, t in d1]
            d2 += [(a, b, t + n) for a, b, t in d2]
        self.d1 = np.array(d1, dtype=int).reshape(-1, 2)
        self.d2 = np.array(d2, dtype=int).reshape(-1, 3)

    def __repr__(self):
        return f"PoleLayout(n_real={self.n_real}, n_pairs={self.n_pairs}, complex_coefficients={self.complex})"

    # ------------------------------------------------------------------ poles
    def state_matrix(self, theta):
        """R (n_states, n_states): diag(r) then the blocks [[sigma, omega], [-omega, sigma]]."""
        theta = np.asarray(theta, dtype=float)
        R = np.zeros((self.n_states, self.n_states))
        nr = self.n_real
        R[np.arange(nr), np.arange(nr)] = theta[:nr]
        for k in range(self.n_pairs):
            j = nr + 2 * k
            sig, om = theta[j], theta[j + 1]
            R[j:j + 2, j:j + 2] = [[sig, om], [-om, sig]]
        return R

    def theta_from(self, real_poles=(), pairs=()):
        """Parameter vector from real poles and pairs sigma + i omega (omega > 0)."""
        pairs = np.asarray(pairs, dtype=complex).ravel()
        return np.concatenate([np.asarray(real_poles, dtype=float).ravel(),
                               np.stack([pairs.real, np.abs(pairs.imag)], axis=1).ravel()])

    # ------------------------------------------------------------------ basis
    def basis(self, s, theta, order=2):
        """Complex lag functions at s and their derivatives in theta.

        Returns
        -------
        phi : ndarray, shape (n, n_states), complex
        dphi : ndarray, shape (n, n_d1), complex, or None for ``order`` 0
            Column kappa is d phi_{t} / d theta_a for (a, t) = ``d1[kappa]`` (complex columns only).
        ddphi : ndarray, shape (n, n_d2), complex, or None for ``order`` < 2
            d^2 phi_t / d theta_a d theta_b for (a, b, t) = ``d2[.]``.
        """
        s = np.asarray(s, dtype=complex)[:, None]
        theta = np.asarray(theta, dtype=float)
        nr, npair = self.n_real, self.n_pairs
        r = theta[:nr][None]
        x = 1.0 / (s - r)
        phi = [s * x]
        if npair:
            lam = (theta[nr::2] + 1j * theta[nr + 1::2])[None]
            y, yb = 1.0 / (s - lam), 1.0 / (s - np.conj(lam))
            g, gb = s * y, s * yb
            pa, pb = 0.5 * (g + gb), -0.5j * (g - gb)
            phi.append(np.stack([pa, pb], axis=-1).reshape(s.shape[0], -1))
        if not order:
            return np.concatenate(phi, axis=1), None, None
        d1 = [s * x**2]
        if npair:
            g1, gb1 = g * y, gb * yb
            # per pair, columns in the order of d1: (sig, a), (om, a), (sig, b), (om, b)
            da = [0.5 * (g1 + gb1), 0.5j * (g1 - gb1)]
            db = [-0.5j * (g1 - gb1), 0.5 * (g1 + gb1)]
            d1.append(np.stack(da + db, axis=-1).reshape(s.shape[0], -1))
        if order < 2:
            return np.concatenate(phi, axis=1), np.concatenate(d1, axis=1), None
        d2 = [2.0 * s * x**3]
        if npair:
            g2, gb2 = 2 * g1 * y, 2 * gb1 * yb
            # (sig sig, sig om, om om) for a, then for b
            dda = [0.5 * (g2 + gb2), 0.5j * (g2 - gb2), -0.5 * (g2 + gb2)]
            ddb = [-0.5j * (g2 - gb2), 0.5 * (g2 + gb2), 0.5j * (g2 - gb2)]
            d2.append(np.stack(dda + ddb, axis=-1).reshape(s.shape[0], -1))
        phi, d1, d2 = (np.concatenate(v, axis=1) for v in (phi, d1, d2))
        return phi, d1, d2

    def column_groups(self):
        """Indices of the columns of the real stacked D (rows of E) of each real pole and each pair,
        real and imaginary parts together: the sets whose scale the reduced cost leaves free."""
        n, nr = self.n_states, self.n_real
        groups = [[l] for l in range(nr)] + [[nr + 2 * k, nr + 2 * k + 1] for k in range(self.n_pairs)]
        return [g + [c + n for c in g] if self.complex else g for g in groups]

    def real_columns(self, z):
        """Complex columns (n, c) -> real stacked columns: (2n, c), or (2n, 2c) for complex coefficients."""
        z = np.asarray(z, dtype=complex)
        top = np.concatenate([z.real, z.imag], axis=0)
        if not self.complex:
            return top
        return np.concatenate([top, np.concatenate([-z.imag, z.real], axis=0)], axis=1)


def weight_groups(data, complex_coefficients):
    """Group the elements by weight profile over k; orthonormal weighted polynomial bases.

    Returns
    -------
    list of (idx, Q, w, c)
        Flat element indices i * m + j, Q (2 nk, rank) with orthonormal columns spanning
        the weighted polynomial columns, the profile w (2 nk,) and the element factors
        c (len(idx),) with :math:`c_e w = ` the residual scale of element e. Elements with
        zero weight everywhere are left out (they do not enter J).
    """
    S = data.scale.reshape(data.nk, -1)  # (nk, m^2)
    peak = S.max(axis=0)
    live = np.flatnonzero(peak > 0)
    prof = np.round(S[:, live] / peak[live], 12)
    uniq, inverse = np.unique(prof.T, axis=0, return_inverse=True)
    B = realify(data.poly_basis(), complex_coefficients)
    groups = []
    for g, w in enumerate(uniq):
        w2 = np.concatenate([w, w])
        U, sv, _ = np.linalg.svd(w2[:, None] * B, full_matrices=False)
        Q = U[:, sv > 1e-13 * sv.max()] if sv.size and sv.max() > 0 else U[:, :0]
        idx = live[np.asarray(inverse).ravel() == g]
        groups.append((idx, Q, w2, peak[idx]))
    return groups


def _pinv_solve(H, b, rcond=1e-13, inverse=True):
    """Minimum-norm solutions of the symmetric positive semi-definite systems H x = b, batched.

    H (..., n, n), b (..., n, k) -> x (..., n, k), and the pseudo-inverse (..., n, n) (None
    unless ``inverse``).
    """
    try:  # positive definite blocks (the rule): Cholesky
        L = np.linalg.cholesky(H)
        d = np.diagonal(L, axis1=-2, axis2=-1)
        if np.all(d > np.sqrt(rcond) * np.max(d, axis=-1, keepdims=True)):
            if not inverse:
                return np.linalg.solve(H, b), None
            Li = np.linalg.inv(L)
            Hp = np.swapaxes(Li, -1, -2) @ Li
            return Hp @ b, Hp
    except np.linalg.LinAlgError:
        pass
    lam, V = np.linalg.eigh(H)
    cut = rcond * np.maximum(lam[..., -1:], np.finfo(float).tiny)
    inv = np.where(lam > cut, 1.0 / np.where(lam > cut, lam, 1.0), 0.0)
    Hp = (V * inv[..., None, :]) @ np.swapaxes(V, -1, -2)
    return Hp @ b, Hp


class MSCost:
    """The projected minimum-state cost on one table for one pole layout (see the module notes).

    Parameters
    ----------
    data : rfa._fitdata.FitData
    layout : PoleLayout

    Attributes
    ----------
    f0 : float
        The cost without lags: the returned costs are f / f0 (1 for a model without lags).
    """

    def __init__(self, data, layout):
        self.data, self.layout = data, layout
        m = data.m
        self.m = m
        if layout.complex != data.complex:
            raise ValueError("the pole layout and the table disagree on complex coefficients")
        Y = np.concatenate([data.target.real, data.target.imag], axis=0).reshape(2 * data.nk, m * m)
        self.groups = []
        self.Yt = np.zeros_like(Y)  # projected, weighted targets per element (columns i * m + j)
        self.c2 = np.zeros(m * m)
        self.gid = np.zeros(m * m, dtype=int)
        groups = weight_groups(data, data.complex) or [(np.zeros(0, dtype=int), np.zeros((2 * data.nk, 0)),
                                                         np.zeros(2 * data.nk), np.zeros(0))]
        # the groups stacked (the rank of Q padded with zero columns) for batched products
        self.Qs = np.zeros((len(groups), 2 * data.nk, max(Q.shape[1] for _, Q, _, _ in groups)))
        self.Ws = np.zeros((len(groups), 2 * data.nk))
        for g, (idx, Q, w, c) in enumerate(groups):
            Yg = w[:, None] * Y[:, idx]
            self.Yt[:, idx] = Yg - Q @ (Q.T @ Yg)
            self.c2[idx] = c**2
            self.gid[idx] = g
            self.groups.append((idx, Q, w))
            self.Qs[g, :, :Q.shape[1]] = Q
            self.Ws[g] = w
        self.n_groups = len(groups)
        self.f0 = max(float(np.sum(self.c2 * np.sum(self.Yt**2, axis=0))), np.finfo(float).tiny)
        self.w2 = 2.0 * self.c2 / self.f0
        self.live = np.flatnonzero(self.c2 > 0)
        self.ii, self.jj = np.divmod(np.arange(m * m), m)
        # term maps: tau -> basis column t, D column p, E row q
        lay = layout
        t, p, q, sgn = lay.terms.T
        nT = t.size
        self.Pt = np.zeros((nT, lay.n_t))
        self.Pt[np.arange(nT), t] = 1.0
        self.Pp = np.zeros((nT, lay.n_p))
        self.Pp[np.arange(nT), p] = 1.0
        self.Pq = np.zeros((nT, lay.n_p))
        self.Pq[np.arange(nT), q] = 1.0
        self.sel = np.zeros((lay.n_theta, len(lay.d1)))
        self.sel[lay.d1[:, 0], np.arange(len(lay.d1))] = 1.0
        self.same_t = (lay.d1[:, 1][:, None] == t[None, :]).astype(float)  # (n1, nT)
        self._gauge_cache = self._outer_cache = None
        # scatter of the term values into M[t, q] (D fixed) and N[t, p] (E fixed) of _factor_system
        self._scatter_E = np.zeros((nT, lay.n_t * lay.n_p))
        self._scatter_E[np.arange(nT), t * lay.n_p + q] = 1.0
        self._scatter_D = np.zeros((nT, lay.n_t * lay.n_p))
        self._scatter_D[np.arange(nT), t * lay.n_p + p] = 1.0
        self.diagonal_terms = bool(np.array_equal(t, np.arange(nT)) and np.array_equal(p, t) and np.array_equal(q, t))

    # ------------------------------------------------------------------ pieces
    def bases(self, theta, order=2):
        """Projected real bases of all groups: a list of B (n_groups, 2nk, n_t) and, up to ``order``,
        the first and second derivative columns (n_groups, 2nk, n_d1), (n_groups, 2nk, n_d2)."""
        lay = self.layout
        cols = [lay.real_columns(X) for X in lay.basis(self.data.s, theta, order)[:order + 1]]
        Qt = np.swapaxes(self.Qs, 1, 2)
        out = []
        for X in cols:
            Xw = self.Ws[:, :, None] * X[None]
            out.append(Xw - self.Qs @ (Qt @ Xw))
        return out

    def _apply(self, B, U):
        """Columns e of B[g(e)] @ U[:, e]: B (n_groups, r, c), U (c, m^2) -> (r, m^2)."""
        if B.shape[0] == 1:
            return B[0] @ U
        return (B[self.gid] @ U.T[:, :, None])[:, :, 0].T

    def _apply_t(self, B, R):
        """Columns e of B[g(e)].T @ R[:, e]: B (n_groups, r, c), R (r, m^2) -> (c, m^2)."""
        if B.shape[0] == 1:
            return B[0].T @ R
        return (R.T[:, None, :] @ B[self.gid])[:, 0, :].T

    def _gathered(self, G):
        """Per-group array (n_groups, ...) -> per element (m^2, ...), or (1, ...) for one group (broadcasts)."""
        return G if G.shape[0] == 1 else G[self.gid]

    def _term_values(self, D, E):
        """eF[e, tau] = sign D-free factor of du/dD (E_qj), eK[e, tau] = sign D_ip (du/dE), shape (m^2, n_terms)."""
        t, p, q, sgn = self.layout.terms.T
        return sgn * E[q][:, self.jj].T, sgn * D[self.ii][:, p]

    def coefficients(self, D, E):
        """u_e (n_t, m^2): coefficients of the basis columns per element from the real stacked D (m, n_p), E (n_p, m)."""
        eF, _ = self._term_values(D, E)
        p = self.layout.terms[:, 1]
        return ((eF * D[self.ii][:, p]) @ self.Pt).T

    def _term_gram(self, B0):
        """G[t_tau, t_tau'] of the basis at the terms, per element: (m^2, nT, nT) or (1, nT, nT)."""
        t = self.layout.terms[:, 0]
        G0 = np.swapaxes(B0, 1, 2) @ B0
        return self._gathered(G0[:, t][:, :, t])

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, theta, D, E, order=2, bases=None, exact=True):
        """Cost f / f0 and, with ``order`` >= 1, its gradient and (``order`` = 2) its Hessian.

        Parameters
        ----------
        theta : ndarray, shape (n_theta,)
            Pole parameters.
        D : ndarray, shape (m, n_p)
        E : ndarray, shape (n_p, m)
            Real stacked factors ([Re, Im] for complex coefficients).
        order : {0, 1, 2}
        bases : list, optional
            :meth:`bases` at theta with at least that order (order 1 for the Gauss-Newton
            Hessian, ``exact=False``).

        Returns
        -------
        dict
            ``f``; ``g_theta`` (n_theta,), ``g_D`` (m, n_p), ``g_E`` (n_p, m); ``H`` the
            Hessian as a dict of blocks ``tt`` (n_theta, n_theta), ``tD`` (n_theta, m, n_p),
            ``tE`` (n_theta, m, n_p), ``DD`` (m, n_p, n_p), ``EE`` (m, n_p, n_p), ``DE``
            (m, n_p, m, n_p) (indexed [i, p, j, q]; D-D and E-E couple only one row of D or
            one column of E).
        """
        lay, m = self.layout, self.m
        bases = self.bases(theta, order) if bases is None else bases
        U = self.coefficients(D, E)
        R = self._apply(bases[0], U) - self.Yt
        if order:  # projections of the residual on the basis and its derivatives (second: exact Hessian)
            S0, S1, S2 = (self._apply_t(B, R) for B in bases[:3]) if order == 2 and exact else \
                (*(self._apply_t(B, R) for B in bases[:2]), None)
        live = self.live
        f = float(self.c2[live] @ np.sum(R[:, live] ** 2, axis=0)) / self.f0
        out = {"f": f}
        if not order:
            return out
        t, p, q, sgn = lay.terms.T
        a1, t1 = lay.d1.T
        w2 = self.w2
        eF, eK = self._term_values(D, E)
        gu = (w2[None] * S0).T[:, t]  # df/du at each term, (m^2, nT)
        g_theta = self.sel @ np.sum(w2[None] * S1 * U[t1], axis=1)
        gD = ((gu * eF) @ self.Pp).reshape(m, m, lay.n_p).sum(axis=1)
        gE = ((gu * eK) @ self.Pq).reshape(m, m, lay.n_p).sum(axis=0).T
        out.update(g_theta=g_theta, g_D=gD, g_E=gE)
        if order < 2:
            return out
        out["H"] = self._hessian(bases, U, eF, eK, S0, S1, S2, exact)
        return out

    def _hessian(self, bases, U, eF, eK, S0, S1, S2, exact=True):
        lay, m = self.layout, self.m
        npp, nth = lay.n_p, lay.n_theta
        t, p, q, sgn = lay.terms.T
        a1, t1 = lay.d1.T
        a2, b2, t2 = lay.d2.T
        w2 = self.w2
        B0, B1 = bases[0], bases[1]
        B1t = np.swapaxes(B1, 1, 2)
        GT = self._term_gram(B0)  # (m^2 or 1, nT, nT)
        G1T = self._gathered((B1t @ B0)[:, :, t])  # (m^2 or 1, n1, nT)
        G11 = B1t @ B1  # (n_groups, n1, n1)
        nT = t.size
        # Gauss-Newton blocks in D and E (terms tau, tau' of the same element)
        wF = w2[:, None] * eF
        wK = w2[:, None] * eK
        if GT.shape[0] == 1:  # one weight group: sums over j (i) of the outer products by matrix products
            sF = GT * (np.swapaxes(wF.reshape(m, m, nT), 1, 2) @ eF.reshape(m, m, nT))
            sK = GT * (np.swapaxes(wK.reshape(m, m, nT), 0, 1).transpose(0, 2, 1)
                       @ np.swapaxes(eK.reshape(m, m, nT), 0, 1))
        else:
            sF = (GT * (wF[:, :, None] * eF[:, None, :])).reshape(m, m, nT, nT).sum(axis=1)
            sK = (GT * (wK[:, :, None] * eK[:, None, :])).reshape(m, m, nT, nT).sum(axis=0)
        DE = wF[:, :, None] * eK[:, None, :] * GT  # (m^2, nT, nT)
        if self.diagonal_terms:
            DD, EE = sF, sK
        else:
            DD = self.Pp.T @ sF @ self.Pp
            EE = self.Pq.T @ sK @ self.Pq
            DE = self.Pp.T @ DE @ self.Pq  # (m^2, npp, npp)
        if exact:  # bilinear second-order term: sum over terms with (p, q) of w2 sign S0[t]
            np.add.at(DE, (slice(None), p, q), (w2[None] * sgn[:, None] * S0[t]).T)
        # poles
        V = U[t1].T  # (m^2, n1) coefficient of each first-derivative column
        wV = w2[:, None] * V
        if G11.shape[0] == 1:
            inner = G11[0] * (wV.T @ V)
        else:  # sum over the groups of G11_g times the weighted outer products of their elements
            onehot = np.zeros((self.n_groups, V.shape[0]))
            onehot[self.gid, np.arange(V.shape[0])] = 1.0
            outer = np.einsum("ga,ab,ac->gbc", onehot, wV, V)
            inner = np.sum(G11 * outer, axis=0)
        Htt = self.sel @ inner @ self.sel.T
        if exact:
            tt2 = np.sum(w2[None] * S2 * U[t2], axis=1)
            np.add.at(Htt, (a2, b2), tt2)
            off = a2 != b2
            np.add.at(Htt, (b2[off], a2[off]), tt2[off])
        # pole-factor blocks: Gauss-Newton (G1t) and second-order (residual on the derivative columns)
        n1 = len(a1)
        if G1T.shape[0] == 1:  # one weight group: the sums over j (over i) as products of the element rows
            wV3 = wV.reshape(m, m, n1)
            eF3, eK3 = eF.reshape(m, m, nT), eK.reshape(m, m, nT)
            yD = G1T * (np.swapaxes(wV3, 1, 2) @ eF3)  # (m_i, n1, nT)
            yE = G1T * (np.swapaxes(wV3, 0, 1).transpose(0, 2, 1) @ np.swapaxes(eK3, 0, 1))  # (m_j, n1, nT)
            if exact:
                wS3 = (w2[None] * S1).T.reshape(m, m, n1)
                yD += self.same_t * (np.swapaxes(wS3, 1, 2) @ eF3)
                yE += self.same_t * (np.swapaxes(wS3, 0, 1).transpose(0, 2, 1) @ np.swapaxes(eK3, 0, 1))
        else:
            br = wV[:, :, None] * G1T  # (m^2, n1, nT)
            if exact:
                br = br + (w2[None] * S1).T[:, :, None] * self.same_t[None]
            yD = (br * eF[:, None, :]).reshape(m, m, n1, nT).sum(axis=1)  # (m_i, n1, nT)
            yE = (br * eK[:, None, :]).reshape(m, m, n1, nT).sum(axis=0)  # (m_j, n1, nT)
        tD = (self.sel @ yD @ self.Pp).transpose(1, 0, 2)
        tE = (self.sel @ yE @ self.Pq).transpose(1, 0, 2)
        return {"tt": Htt, "tD": tD, "tE": tE, "DD": DD, "EE": EE,
                "DE": DE.reshape(m, m, npp, npp).transpose(0, 2, 1, 3)}

    # ------------------------------------------------------------------ full and reduced forms
    def full(self, theta, D, E, order=2):
        """Cost over z = [theta, vec D, vec E^T]: (f, gradient (n,), dense Hessian (n, n))."""
        out = self.evaluate(theta, D, E, order)
        if not order:
            return out["f"], None, None
        g = np.concatenate([out["g_theta"], out["g_D"].ravel(), out["g_E"].T.ravel()])
        if order < 2:
            return out["f"], g, None
        Hb, m, npp, nth = out["H"], self.m, self.layout.n_p, self.layout.n_theta
        n = nth + 2 * m * npp
        H = np.zeros((n, n))
        oD, oE = nth, nth + m * npp
        H[:nth, :nth] = Hb["tt"]
        H[:nth, oD:oE] = Hb["tD"].reshape(nth, -1)
        H[:nth, oE:] = Hb["tE"].reshape(nth, -1)
        H[oD:oE, oE:] = Hb["DE"].reshape(m * npp, m * npp)
        for i in range(m):
            H[oD + i * npp:oD + (i + 1) * npp, oD + i * npp:oD + (i + 1) * npp] = Hb["DD"][i]
            H[oE + i * npp:oE + (i + 1) * npp, oE + i * npp:oE + (i + 1) * npp] = Hb["EE"][i]
        H = np.triu(H) + np.triu(H, 1).T
        return out["f"], g, H

    def _factor_system(self, fixed, bases, solve_for="E"):
        r"""Normal equations of one factor with the other fixed: the cost is quadratic in it.

        With D fixed the coefficients of element (i, j) are :math:`u_{ij} = M_i E_{:,j}`,
        :math:`M_i[t, q] = \sum_{\tau: t_\tau = t, q_\tau = q} \text{sign}_\tau D_{i p_\tau}`
        (with E fixed, :math:`u_{ij} = N_j D_{i,:}^T` likewise), so that the block of column j
        is :math:`\sum_i w_{ij} M_i^T G_{g(ij)} M_i` with the Gram matrix :math:`G = B^T B` of
        the projected basis, and the gradient at zero :math:`-\sum_i w_{ij} M_i^T B^T y_{ij}`.

        Returns the Hessian blocks (m, n_p, n_p) (one per column j of E, or per row i of D)
        and the gradient at zero, (m, n_p).
        """
        m, lay = self.m, self.layout
        if self.diagonal_terms and self.n_groups == 1:
            return self._factor_system_diagonal(fixed, bases[0][0], solve_for)
        t, p, q, sgn = lay.terms.T
        B = bases[0]
        if solve_for == "E":  # M_i from the rows of D; sums over i
            M = ((sgn * fixed[:, p]) @ self._scatter_E).reshape(m, lay.n_t, lay.n_p)
        else:  # N_j from the columns of E; sums over j
            M = ((sgn * fixed[q].T) @ self._scatter_D).reshape(m, lay.n_t, lay.n_p)
        W = self.w2.reshape(m, m)  # (i, j)
        G = np.swapaxes(B, 1, 2) @ B  # (n_groups, n_t, n_t)
        Mt = np.swapaxes(M, 1, 2)
        if self.n_groups == 1:
            K = (Mt @ (G[0] @ M)).reshape(m, -1)  # (m, n_p^2): M^T G M of each row (column)
            H = (W.T @ K if solve_for == "E" else W @ K).reshape(m, lay.n_p, lay.n_p)
        else:  # the Gram matrix of each element's group
            own = self.ii if solve_for == "E" else self.jj
            K = Mt[own] @ (G[self.gid] @ M[own])  # (m^2, n_p, n_p)
            H = (self.w2[:, None, None] * K).reshape(m, m, lay.n_p, lay.n_p).sum(axis=0 if solve_for == "E" else 1)
        BY = self._apply_t(B, self.Yt).reshape(lay.n_t, m, m)  # [t, i, j]
        if solve_for == "E":
            g = -np.einsum("ij,itp,tij->jp", W, M, BY)
        else:
            g = -np.einsum("ij,jtp,tij->ip", W, M, BY)
        return H, g

    def _factor_system_diagonal(self, fixed, B, solve_for):
        """:meth:`_factor_system` for one weight group and one term per state (real poles, real
        coefficients): the sums over the elements of a row or column as matrix products."""
        m, n = self.m, self.layout.n_p
        W = self.w2.reshape(m, m)  # (i, j)
        if solve_for == "D":  # the other factor's values per element are E[l, j]: sums over j
            W, F = W.T, fixed.T  # (j, i), (j, l)
        else:
            F = fixed  # D[i, l]: sums over i
        G = B.T @ B
        H = (W.T @ (F[:, :, None] * F[:, None, :]).reshape(m, n * n)).reshape(m, n, n) * G
        BY = (B.T @ self.Yt).reshape(n, m, m)  # [l, i, j]
        if solve_for == "D":
            BY = np.swapaxes(BY, 1, 2)
        g = -np.einsum("ab,al,lab->bl", W, F, BY, optimize=False)
        return H, g

    def best_E(self, theta, D, bases=None):
        """The optimal E (n_p, m) for given poles and D (a linear least-squares problem per column)."""
        H, g = self._factor_system(D, self.bases(theta, 0) if bases is None else bases, "E")
        E, _ = _pinv_solve(H, -g[:, :, None], inverse=False)
        return E[:, :, 0].T

    def best_D(self, theta, E, bases=None):
        """The optimal D (m, n_p) for given poles and E (a linear least-squares problem per row)."""
        H, g = self._factor_system(E, self.bases(theta, 0) if bases is None else bases, "D")
        D, _ = _pinv_solve(H, -g[:, :, None], inverse=False)
        return D[:, :, 0]

    def sweeps(self, theta, D, n):
        """n alternating least-squares sweeps (Appendix A with the poles fixed): E, then D; returns (D, E, f)."""
        bases = self.bases(theta, 0)
        E = self.best_E(theta, D, bases)
        for _ in range(n):
            D = self.best_D(theta, E, bases)
            E = self.best_E(theta, D, bases)
        return D, E, self.evaluate(theta, D, E, 0, bases)["f"]

    def gauge(self, D, order=2):
        r"""Penalty fixing the invariance of the reduced cost (value, gradient (m n_p,), Hessian).

        The reduced cost does not change when the complex modal column d of a pole is
        multiplied by a number (its row of E takes the inverse): a real scale for a real
        pole with real coefficients, a complex one otherwise (the column
        :math:`d = D' + i D''` of complex coefficients, :math:`d = d_a + i d_b` of a pair,
        and the two columns :math:`d_\pm = d_a \pm i d_b` of a pair with complex
        coefficients); the Hessian is singular along those directions. The penalty
        :math:`\sum |d^T d - 1|^2` (transpose, not conjugate) is zero on one point of every
        such orbit (two, d and -d), so adding it changes no minimum.
        """
        m, npp = self.m, self.layout.n_p
        if self.layout.n_pairs == 0 and not self.layout.complex:
            return self._gauge_real(D, order)
        Ca, Cb = self._gauge_maps()  # d_g = D (Ca[g] + i Cb[g])
        X, Y = D @ Ca.T, D @ Cb.T  # (m, n_g)
        re = np.sum(X**2, axis=0) - np.sum(Y**2, axis=0) - 1.0
        im = 2.0 * np.sum(X * Y, axis=0)
        val = float(np.sum(re**2 + im**2))
        if order == 0:
            return val, None, None
        gX, gY = 4 * (re * X + im * Y), 4 * (-re * Y + im * X)
        g = gX @ Ca + gY @ Cb
        if order == 1:
            return val, g.ravel(), None
        I = np.eye(m)[None]
        jr = np.concatenate([2 * X, -2 * Y], axis=0).T  # (n_g, 2m): d re / d [X; Y]
        ji = np.concatenate([2 * Y, 2 * X], axis=0).T
        blk = 2 * (jr[:, :, None] * jr[:, None, :] + ji[:, :, None] * ji[:, None, :])  # (n_g, 2m, 2m)
        blk[:, :m, :m] += 4 * re[:, None, None] * I
        blk[:, m:, m:] -= 4 * re[:, None, None] * I
        blk[:, :m, m:] += 4 * im[:, None, None] * I
        blk[:, m:, :m] += 4 * im[:, None, None] * I
        # H[(i, a), (j, b)] = sum over g and the parts u, v of C_u[g, a] C_v[g, b] blk[g, u i, v j]
        blocks = blk.reshape(-1, 2, m, 2, m).transpose(1, 3, 0, 2, 4).reshape(4 * Ca.shape[0], m * m)
        H = (self._gauge_outer().T @ blocks).reshape(npp, npp, m, m)
        return val, g.ravel(), H.transpose(2, 0, 3, 1).reshape(m * npp, m * npp)

    def _gauge_real(self, D, order):
        """:meth:`gauge` of real poles with real coefficients: :math:`\\sum_l (|d_l|^2 - 1)^2`, one block per column."""
        m, n = D.shape
        re = np.sum(D**2, axis=0) - 1.0
        val = float(re @ re)
        if order == 0:
            return val, None, None
        g = 4.0 * D * re
        if order == 1:
            return val, g.ravel(), None
        H = np.zeros((m, n, m, n))
        ar = np.arange(n)
        H[:, ar, :, ar] = 8.0 * D.T[:, :, None] * D.T[:, None, :] + 4.0 * re[:, None, None] * np.eye(m)
        return val, g.ravel(), H.reshape(m * n, m * n)

    def _gauge_outer(self):
        """(4 n_g, n_p^2): the outer products C_u[g] C_v[g]^T of the gauge maps, (u, v) in (a, b)^2, stacked."""
        if self._outer_cache is None:
            Ca, Cb = self._gauge_maps()
            self._outer_cache = np.concatenate([(Cu[:, :, None] * Cv[:, None, :]).reshape(Cu.shape[0], -1)
                                                for Cu in (Ca, Cb) for Cv in (Ca, Cb)], axis=0)
        return self._outer_cache

    def _gauge_maps(self):
        """(Ca, Cb) (n_g, n_p): the complex modal columns d_g = D (Ca[g] + i Cb[g]) whose scale is free."""
        if self._gauge_cache is None:
            self._gauge_cache = self._build_gauge_maps()
        return self._gauge_cache

    def _build_gauge_maps(self):
        lay = self.layout
        n, nr = lay.n_states, lay.n_real
        rows = []
        for l in range(nr):
            a, b = np.zeros(lay.n_p), np.zeros(lay.n_p)
            a[l] = 1.0
            if lay.complex:
                b[l + n] = 1.0
            rows.append((a, b))
        for k in range(lay.n_pairs):
            ja, jb = nr + 2 * k, nr + 2 * k + 1
            if not lay.complex:  # d = d_a + i d_b
                a, b = np.zeros(lay.n_p), np.zeros(lay.n_p)
                a[ja], b[jb] = 1.0, 1.0
                rows.append((a, b))
                continue
            for sign in (1.0, -1.0):  # d_+- = d_a +- i d_b = (D'_a -+ D''_b) + i (D''_a +- D'_b)
                a, b = np.zeros(lay.n_p), np.zeros(lay.n_p)
                a[ja], a[jb + n] = 1.0, -sign
                b[ja + n], b[jb] = 1.0, sign
                rows.append((a, b))
        if not rows:
            return np.zeros((0, lay.n_p)), np.zeros((0, lay.n_p))
        return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])

    def reduced(self, theta, D, order=2, gauge_weight=0.0, exact=True):
        """Variable projection: E eliminated; cost, gradient and Hessian over x = [theta, vec D].

        Parameters
        ----------
        theta, D : as in :meth:`evaluate`
        order : {0, 1, 2}
        gauge_weight : float
            Weight of the :meth:`gauge` penalty added to the cost.
        exact : bool
            False: the Gauss-Newton part of the Hessian only (positive semi-definite).

        Returns
        -------
        f, g (n_x,) or None, H (n_x, n_x) or None, E (n_p, m)
        """
        m, npp, nth = self.m, self.layout.n_p, self.layout.n_theta
        bases = self.bases(theta, order if exact else min(order, 1))  # Gauss-Newton: no second derivatives
        HEE, gE = self._factor_system(D, bases, "E")
        E, HEEp = _pinv_solve(HEE, -gE[:, :, None], inverse=order == 2)
        E = E[:, :, 0].T
        out = self.evaluate(theta, D, E, order=order, bases=bases, exact=exact)
        if gauge_weight:
            pv, pg, pH = self.gauge(D, order)
            out["f"] += gauge_weight * pv
        if not order:
            return out["f"], None, None, E
        g = np.concatenate([out["g_theta"], out["g_D"].ravel()])
        if gauge_weight:
            g[nth:] += gauge_weight * pg
        if order < 2:
            return out["f"], g, None, E
        Hb = out["H"]
        nx = nth + m * npp
        Hxx = np.zeros((nx, nx))
        Hxx[:nth, :nth] = Hb["tt"]
        Hxx[:nth, nth:] = Hb["tD"].reshape(nth, -1)
        Hxx[nth:, :nth] = Hxx[:nth, nth:].T
        for i in range(m):
            Hxx[nth + i * npp:nth + (i + 1) * npp, nth + i * npp:nth + (i + 1) * npp] = Hb["DD"][i]
        # H_xE per column j of E: (nx, m_j, npp)
        HxE = np.concatenate([Hb["tE"], Hb["DE"].reshape(m * npp, m, npp)], axis=0)
        X = np.swapaxes(HxE, 0, 1) @ HEEp  # (m_j, nx, npp)
        Hxx -= np.swapaxes(X, 0, 1).reshape(nx, -1) @ HxE.reshape(nx, -1).T
        if gauge_weight:
            Hxx[nth:, nth:] += gauge_weight * pH
        return out["f"], g, 0.5 * (Hxx + Hxx.T), E
