r"""Common poles of a tabulated matrix function by vector fitting's pole relocation.

The project's own implementation of the linear iteration of Gustavsen and Semlyen (1999),
written for GAF tables: every element :math:`f_e(s)` of the table (weight :math:`w_e`) is
approximated with the same poles :math:`a_l`,

.. math:: f_e(s) \approx \sum_{b=0}^{2} c_{e,b}\, s^b + \sum_l \frac{r_{e,l}}{s - a_l},

the polynomial part being the :math:`A_0 + sA_1 + s^2A_2` of the paper's forms (Eq. 48; a
partial fraction :math:`r/(s-a) = -r/a + (r/a)\,s/(s-a)` is a lag term of Roger's form plus
a constant). One iteration solves, for the poles :math:`a_l` of the previous one, the
linear least-squares problem (Sanathanan-Koerner linearisation)

.. math::
    \sum_b c_{e,b}\, s^b + \sum_l \frac{r_{e,l}}{s - a_l} - f_e(s) \sum_l \frac{\tilde r_l}{s - a_l}
    \approx f_e(s) \quad \text{at } s = ik_1 .. ik_{n_k}, \text{ all } e,

whose shared unknowns :math:`\tilde r_l` define :math:`\sigma(s) = 1 + \sum_l \tilde r_l/(s - a_l)`;
the zeros of :math:`\sigma` are the next poles (eigenvalues of
:math:`\operatorname{diag}(a) - \mathbf{1}\tilde r^T`, in real form for conjugate pairs), and
unstable ones are reflected into the left half-plane. The unknowns of each element are
eliminated by projecting on the orthogonal complement of the shared basis (one QR for all
elements), so an iteration costs one least-squares problem in the :math:`n_p` shared
unknowns: milliseconds for a 40-mode table.

Real-mode tables (:math:`A(-ik) = \overline{A(ik)}`) have real coefficients and poles that
are real or come in conjugate pairs; complex-mode tables (phase numbers 0 < n < N/2) have
complex coefficients and complex poles, fitted on k >= 0 only.

References
----------
B. Gustavsen and A. Semlyen, "Rational approximation of frequency domain responses by
vector fitting", IEEE Trans. Power Delivery 14 (1999) 1052-1061.
"""

from __future__ import annotations

import logging

import numpy as np

from ._fitdata import realify, stack

__all__ = ["relocate_poles", "partial_fraction_basis", "fit_coefficients", "log_spaced_poles"]

log = logging.getLogger(__name__)


def _split(poles, real_type):
    """Real-mode tables: (real poles, upper poles of the pairs); complex-mode: (none, all poles)."""
    p = np.asarray(poles, dtype=complex).ravel()
    if not real_type:
        return np.zeros(0), p
    mag = np.maximum(np.abs(p), np.finfo(float).tiny)
    is_real = np.abs(p.imag) <= 1e-9 * mag
    return np.sort(p[is_real].real), p[~is_real & (p.imag > 0)]


def _join(real, upper, real_type):
    """Poles as one complex array: real ones, then each pair as (a, conj a)."""
    if not real_type:
        return np.asarray(upper, dtype=complex)
    pairs = np.ravel(np.column_stack([upper, np.conj(upper)])) if len(upper) else np.zeros(0, complex)
    return np.concatenate([np.asarray(real, dtype=complex), pairs])


def partial_fraction_basis(s, poles, *, real_type=True, derivative=False):
    r"""The basis of the polynomial and partial-fraction terms at ``s``.

    Parameters
    ----------
    s : ndarray, shape (n,), complex
    poles : array_like, complex
        Real-mode tables: real poles and conjugate pairs (either or both members of a pair;
        its upper one is used). Complex-mode tables: any complex poles.
    real_type : bool
        Real coefficients (real-mode tables): a pair :math:`a, \bar a` contributes the two
        columns :math:`1/(s-a) + 1/(s-\bar a)` and :math:`i/(s-a) - i/(s-\bar a)`.
    derivative : bool
        The derivative in s of each column instead.

    Returns
    -------
    ndarray, shape (n, 3 + n_p), complex
        Columns 1, s, s^2, then one per pole (real poles, pairs' first columns, pairs'
        second columns).
    """
    s = np.asarray(s, dtype=complex)[:, None]
    real, upper = _split(poles, real_type)
    if derivative:
        poly = [np.zeros_like(s), np.ones_like(s), 2 * s]
        frac = lambda a: -1.0 / (s - a) ** 2  # noqa: E731
    else:
        poly = [np.ones_like(s), s, s**2]
        frac = lambda a: 1.0 / (s - a)  # noqa: E731
    cols = poly
    if real_type:
        cols += [frac(real[None, :])]
        if upper.size:
            a = upper[None, :]
            cols += [frac(a) + frac(np.conj(a)), 1j * (frac(a) - frac(np.conj(a)))]
    else:
        cols += [frac(upper[None, :])]
    return np.concatenate(cols, axis=1)


def fit_coefficients(s, F, poles, *, real_type=True, rcond=1e-12):
    """Least-squares coefficients of every element on the basis of :func:`partial_fraction_basis`.

    The basis is shared and each element has one weight, so all elements are one
    least-squares problem with many right-hand sides (their weights do not change it).

    Parameters
    ----------
    s : ndarray, shape (n,), complex
    F : ndarray, shape (n, E), complex
    poles : array_like
    real_type : bool

    Returns
    -------
    ndarray, shape (3 + n_p, E), real if ``real_type`` else complex
    """
    B = realify(partial_fraction_basis(s, poles, real_type=real_type), not real_type)
    col = np.linalg.norm(B, axis=0)
    col[col == 0] = 1.0
    x = np.linalg.lstsq(B / col, stack(F.T).T, rcond=rcond)[0] / col[:, None]
    if real_type:
        return x
    p = x.shape[0] // 2
    return x[:p] + 1j * x[p:]


def log_spaced_poles(k, n):
    """``n`` real starting poles -a, log-spaced over the positive tabulated k (k_max/1000 at least)."""
    k = np.asarray(k, dtype=float)
    kp = k[k > 0]
    if n == 0:
        return np.zeros(0, complex)
    hi = kp[-1]
    lo = max(kp[0], hi * 1e-3)
    return -np.geomspace(lo, hi, n).astype(complex) if n > 1 else np.array([-np.sqrt(lo * hi)], complex)


def relocate_poles(s, F, poles, *, weights=None, real_type=True, max_iterations=30, tol=1e-8):
    r"""Common poles of the columns of ``F`` by vector-fitting pole relocation.

    Parameters
    ----------
    s : ndarray, shape (n,), complex
        Sample points i k (k >= 0; for real-mode tables their conjugates are implied).
    F : ndarray, shape (n, E), complex
        Samples of E functions (table elements).
    poles : array_like, complex
        Starting poles, Re < 0 (for example :func:`log_spaced_poles`); their number is kept.
    weights : ndarray, shape (E,), optional
        Weight of each element in the relocation (default 1).
    real_type : bool
        Real coefficients and conjugate-closed poles (real-mode tables), else complex ones.
    max_iterations : int
    tol : float
        Stop when no pole moves by more than ``tol`` times the largest pole magnitude.

    Returns
    -------
    poles : ndarray, complex
        Stable poles (Re < 0), as :func:`partial_fraction_basis` takes them.
    iterations : int
    converged : bool
    """
    s = np.asarray(s, dtype=complex)
    F = np.asarray(F, dtype=complex)
    E = F.shape[1]
    w = np.ones(E) if weights is None else np.asarray(weights, dtype=float)
    F = _compress(F * w[None, :], real_type)
    w = np.ones(F.shape[1])
    real, upper = _split(poles, real_type)
    n_p = real.size + (2 * upper.size if real_type else upper.size)
    if n_p == 0:
        return np.zeros(0, complex), 0, True
    scale = max(float(np.max(np.abs(s.imag))), np.finfo(float).tiny)
    floor, ceiling = 1e-6 * scale, 1e3 * scale
    converged = False
    w2 = w[:, None]
    y0 = stack(F.T)  # (E, 2n)
    current = _join(real, upper, real_type)
    for it in range(1, max_iterations + 1):
        phi = partial_fraction_basis(s, current, real_type=real_type)
        Q, _ = np.linalg.qr(realify(phi, not real_type))  # the shared basis of all elements, (2n, n_b)
        # sigma columns -f_e * phi_l, realified (sigma unknowns real, or complex), projected off the shared basis
        G = realify(-F.T[:, :, None] * phi[None, :, 3:], not real_type)  # (E, 2n, n_p or 2 n_p)
        G -= Q @ (Q.T @ G)
        y = y0 - (y0 @ Q) @ Q.T
        rows = (G * w2[:, :, None]).reshape(-1, G.shape[-1])
        col = np.linalg.norm(rows, axis=0)
        col[col == 0] = 1.0
        x = _tall_lstsq(rows / col, (y * w2).ravel()) / col
        new = _sigma_zeros(real, upper, x, real_type)
        new = np.where(new.real > 0, -new.real + 1j * new.imag, new)  # reflect unstable zeros
        mag = np.abs(new)
        new = np.where(mag > ceiling, new * (ceiling / np.maximum(mag, np.finfo(float).tiny)), new)
        new = np.where(-new.real < floor, -floor + 1j * new.imag, new)
        r2, u2 = _split(new, real_type)
        if real_type and r2.size + 2 * u2.size != n_p:  # a pair split off-axis by rounding: keep the count
            r2, u2 = _split(np.where(np.abs(new.imag) < 1e-6 * np.abs(new), new.real, new), real_type)
        cur = _join(r2, u2, real_type)
        a, b = np.sort_complex(current), np.sort_complex(cur)
        change = np.max(np.abs(b - a)) / max(np.max(np.abs(b)), floor) if a.size == b.size else np.inf
        real, upper, current = r2, u2, cur
        log.debug("pole relocation %d: change %.2e, poles %s", it, change, cur)
        if change <= tol:
            converged = True
            break
    return _join(real, upper, real_type), it, converged


def _compress(F, real_type, rtol=1e-10):
    r"""The columns' dominant combinations: :math:`F V_r` with the right singular vectors of singular value > rtol.

    The relocation's least-squares cost is a sum over columns of terms linear in each column,
    so an orthogonal change of the column basis leaves it unchanged; dropping the directions
    of negligible singular value makes a 40-mode table (1600 elements) as cheap as a few dozen
    functions. Real combinations for real-mode tables (their columns stay conjugate symmetric).
    """
    if F.shape[1] <= 2 * F.shape[0]:
        return F
    if real_type:
        _, sv, Vh = np.linalg.svd(stack(F.T).T, full_matrices=False)
    else:
        _, sv, Vh = np.linalg.svd(F, full_matrices=False)
    r = max(1, int(np.sum(sv > rtol * sv[0]))) if sv.size and sv[0] > 0 else 1
    return F @ Vh[:r].conj().T


def _tall_lstsq(B, y, rcond=1e-13):
    """Least squares of a tall, thin system by QR of [B, y] (no Q formed; an SVD would be far slower)."""
    n = B.shape[1]
    R = np.linalg.qr(np.column_stack([B, y]), mode="r")
    Rb, qy = R[:n, :n], R[:n, n]
    d = np.abs(np.diag(Rb))
    if d.size and d.min() > rcond * d.max():
        return np.linalg.solve(Rb, qy)
    return np.linalg.lstsq(Rb, qy, rcond=rcond)[0]  # rank deficient: minimum-norm solution


def _sigma_zeros(real, upper, x, real_type):
    r"""Zeros of :math:`\sigma(s) = 1 + \sum_l \tilde r_l \phi_l(s)`: eigenvalues of :math:`\Lambda - b\,\tilde r^T`."""
    if not real_type:
        n = upper.size
        rt = x[:n] + 1j * x[n:]
        return np.linalg.eigvals(np.diag(upper) - np.ones((n, 1)) * rt[None, :])
    nr, nc = real.size, upper.size
    n = nr + 2 * nc
    lam = np.zeros((n, n))
    b = np.zeros(n)
    lam[:nr, :nr] = np.diag(real)
    b[:nr] = 1.0
    for j, a in enumerate(upper):  # columns phi_1 = 1/(s-a) + 1/(s-conj a), phi_2 = i/(s-a) - i/(s-conj a)
        i1, i2 = nr + j, nr + nc + j
        lam[i1, i1] = lam[i2, i2] = a.real
        lam[i1, i2], lam[i2, i1] = a.imag, -a.imag
        b[i1] = 2.0
    return np.linalg.eigvals(lam - np.outer(b, x))
