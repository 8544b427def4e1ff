r"""Oscillating flat-plate cascade: frequency-domain vortex lattice with a periodic kernel.

Linearised, incompressible, unsteady potential flow through an infinite two-dimensional
cascade of flat plates at zero mean incidence, every blade oscillating harmonically in
plunge and pitch with the same amplitude and a constant inter-blade phase angle sigma.

Conventions
-----------
* Chord-aligned coordinates of the reference blade (blade 0): x along the chord from the
  leading edge ``x = -b`` to the trailing edge ``x = +b`` (semichord b), the uniform flow U
  along +x, y the blade normal. Everything below is made dimensionless with b, U and the
  time b/U, so the reduced frequency is **k = omega b / U**.
* Blade number j sits at j times the gap vector :math:`\mathbf g = s(\sin\xi, \cos\xi)`
  (gap s, stagger xi, the angle between the chord and the normal to the cascade front,
  i.e. between the chord and the axial direction): blade +1 lies on the +y side of blade 0
  (the side its lift points to), shifted by :math:`s\sin\xi` downstream along the chord.
  The cascade front is the line through the leading edges, along :math:`\mathbf g`.
* Motion of blade j: :math:`\mathrm{Re}\{(h, \alpha)\, e^{i j \sigma} e^{i\omega t}\}`,
  plunge h of the pitch axis along +y (the direction of positive lift), pitch alpha nose
  up about the pitch axis :math:`x = a b` (a in semichords behind mid-chord). Blade +1
  leads blade 0 by sigma: the phase :math:`\omega t + j\sigma` is constant along
  :math:`j = -\omega t/\sigma`, so for 0 < sigma < pi the wave travels towards decreasing
  j (along -g); sigma and sigma + 2 pi are the same motion.
* Loads on blade 0, lift L along +y and moment M nose up about the pitch axis, as
  coefficients on the chord c = 2b:
  :math:`L = \tfrac12\rho U^2 c\,(C_{Lh}\, h/b + C_{L\alpha}\, \alpha)`,
  :math:`M = \tfrac12\rho U^2 c^2\,(C_{Mh}\, h/b + C_{M\alpha}\, \alpha)`.
  The isolated-plate limits are Theodorsen's (e.g. :math:`C_{L\alpha} \to 2\pi` as k -> 0).

Method
------
The reference blade carries n lumped (clockwise-positive) vortices at the quarter points
of n equal panels, the no-penetration condition is applied at the three-quarter points
(the classical 1/4-3/4 rule, exact for a steady isolated plate). The shed wake continues
the blade lattice downstream with the same spacing: Kelvin's theorem gives the wake
vortex that left the trailing edge between m and m + 1 steps ago
:math:`\Gamma_{w,m} = -\Gamma_b (1 - e^{-ik\Delta}) e^{-ikm\Delta}`, with :math:`\Gamma_b`
the total bound circulation and :math:`\Delta = 2/n`. The loads converge like 1/n and are
Richardson-extrapolated from n and n/2 panels (errors about 1e-4 at n = 200, k <= 4).

Each vortex stands for the whole row of its phase-shifted images
:math:`\Gamma e^{ij\sigma}` at :math:`j\mathbf g`. Their induced normal velocity is
summed in closed form (Mittag-Leffler):

.. math::
    S_\sigma(u) = \sum_{j=-\infty}^{\infty} \frac{e^{ij\sigma}}{u - j}
    = \frac{\pi\, e^{i(\sigma - \pi) u}}{\sin \pi u}, \quad 0 < \sigma < 2\pi, \qquad
    S_0(u) = \pi \cot \pi u,

(the symmetric sum at sigma = 0), and for a row through the point at chordwise distance
:math:`\zeta` from the field point, with g the gap vector as a complex number,

.. math::
    v = -\frac{\Gamma}{4\pi}\left[\frac{S_\sigma(\zeta/g)}{g}
        + \frac{S_\sigma(\zeta/\bar g)}{\bar g}\right].

Only real geometric quantities are conjugated, never the phase factor (the two imaginary
units, time and plane, must not mix). Far from the row the sum is a series of
exponentials :math:`e^{i\lambda u}`, :math:`\lambda = \sigma + 2\pi n` on one side and
:math:`\sigma - 2\pi n` on the other, so the wake beyond the first ``n_wake`` directly
summed vortices is a geometric series per exponential and is summed exactly: the wake is
infinite, truncated nowhere (``far_wake=False`` drops that tail, for convergence studies).

The case sigma = 0
------------------
At sigma = 0 the row of in-phase vortices has a non-decaying far field, the uniform
velocity :math:`\pm\Gamma/(2s)` along the row, and the series of wake contributions only
converges in the Abel (causal) sense, :math:`\sum_m \Gamma_{w,m} = -\Gamma_b` for every
k > 0. This constant term is handled explicitly (it is the lambda = 0 exponential, split
half and half between the two sides of the row). Consequences:

* for k > 0 the coefficients are continuous in sigma at sigma = 0: for sigma -> 0 the
  phase-shifted sum differs from the symmetric one by a constant, which multiplies the
  total circulation of blade plus infinite wake, zero by Kelvin;
* at k = 0 (the value stored is the limit k -> 0+, so the tables are continuous in k)
  the sigma = 0 solution sees the starting vortex at infinity: the upstream flow is U at
  angle zero and the blade incidence is measured from the *inlet* flow. For sigma != 0
  the disturbance dies out both ways and no such term exists, so the limit
  sigma -> 0 of the steady coefficients is not the sigma = 0 value: the double limit
  (k, sigma) -> 0 is not uniform. :meth:`FlatPlateCascade.steady_mean_flow` gives the
  classical steady cascade lift referred to the vector-mean flow instead.

Validation (tests/test_cascade.py)
----------------------------------
Theodorsen's isolated plate at s/c = 200 (all four coefficients, k <= 4, within 1e-3);
the steady in-phase lift against the conformal-mapping solutions, the tanh law at zero
stagger and Weinig's mapping for staggered cascades (within 5e-4); the closed-form row sums
against brute-force image sums; the truncated wake against the exact tail; symmetry
sigma <-> -sigma at zero stagger; reality of the steady loads.

Mapping to a bladed disk
------------------------
In :mod:`flutter.cases.bladed_disk` sector k + 1 lies on the lift side of sector k and
the stagger gamma from the engine axis is this xi: the cascade's sigma is the phase
angle :math:`\sigma_n = 2\pi n/N` of Eq. 3 and 27 with no sign change.

Examples
--------
>>> import numpy as np
>>> from flutter.aero.cascade import FlatPlateCascade
>>> cas = FlatPlateCascade(gap_chord=1.0, stagger=np.radians(30.0))
>>> C = cas.coefficients([0.0, 0.5], [0.0, np.pi / 2])
>>> C.shape
(2, 2, 2, 2)
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve, matmul_toeplitz, solve_toeplitz

from rfa.checks import integer

from ._checks import check_reduced_frequencies

__all__ = ["FlatPlateCascade", "cascade_coefficients", "reduce_phase_angle"]

log = logging.getLogger(__name__)

_TWO_PI = 2.0 * np.pi


def reduce_phase_angle(sigma):
    """Inter-blade phase angle(s) reduced to [0, 2 pi) (rad), exactly 0 kept as 0.

    Parameters
    ----------
    sigma : array_like
        Angles in radians, finite.

    Returns
    -------
    ndarray of float, shape of ``sigma``
    """
    sigma = np.asarray(sigma, dtype=float)
    if not np.all(np.isfinite(sigma)):
        raise ValueError(f"sigma must be finite inter-blade phase angles in radians, got {sigma!r}")
    out = np.mod(sigma, _TWO_PI)
    # angles within rounding of a multiple of 2 pi are the in-phase case
    in_phase = np.isclose(out, 0.0, rtol=0.0, atol=1e-12) | np.isclose(out, _TWO_PI, rtol=0.0, atol=1e-12)
    return np.where(in_phase, 0.0, out)


def _check_geometry(gap_chord, stagger):
    """(s/c, stagger) as floats, or a ValueError naming the bad one."""
    try:
        s_c = float(gap_chord)
    except (TypeError, ValueError):
        raise ValueError(f"gap_chord must be a positive number (s/c), got {gap_chord!r}") from None
    if not (np.isfinite(s_c) and s_c > 0):
        raise ValueError(f"gap_chord must be a positive finite gap-to-chord ratio s/c, got {gap_chord!r}")
    try:
        xi = float(stagger)
    except (TypeError, ValueError):
        raise ValueError(f"stagger must be an angle in radians, got {stagger!r}") from None
    if not (np.isfinite(xi) and abs(xi) < 0.5 * np.pi):
        raise ValueError(
            f"stagger must lie strictly between -pi/2 and pi/2 rad (-90 and 90 degrees), got {stagger!r} rad"
        )
    return s_c, xi


def _check_axis(a):
    try:
        a = float(a)
    except (TypeError, ValueError):
        raise ValueError(f"pitch_axis must be a finite number of semichords, got {a!r}") from None
    if not np.isfinite(a):
        raise ValueError(f"pitch_axis must be finite (semichords behind mid-chord), got {a!r}")
    return a


@dataclass(frozen=True)
class _RowKernel:
    """Per-sigma data: LU of the bound matrix and wake influence pieces."""

    toeplitz: tuple  # (first column, first row) of the bound matrix
    wake_direct: np.ndarray  # (n, n_wake) kernel of the directly summed wake vortices
    tail_amp: np.ndarray  # (n, n_modes) amplitude of each exponential at the collocation points
    tail_ratio: np.ndarray  # (n_modes,) factor exp(-i lambda Delta / g) per wake step


def _solve(data, rhs):
    """Solve the bound (Toeplitz) system of ``data`` (a _RowKernel); see :func:`_solve_toeplitz`."""
    return _solve_toeplitz(data.toeplitz, rhs)


def _solve_toeplitz(toeplitz, rhs):
    """Solve a Toeplitz system: Levinson recursion, checked, LU as a fallback.

    ``toeplitz`` is (first column, first row). Equal panels make the lattice matrices
    Toeplitz, so Levinson's O(n^2) recursion applies; it avoids dense LAPACK, whose
    threaded small-matrix calls are very slow on a loaded machine. Its result is checked
    by an FFT product and redone by LU if inaccurate.
    """
    x = solve_toeplitz(toeplitz, rhs)
    res = matmul_toeplitz(toeplitz, x) - rhs
    scale = np.abs(rhs).max() + 1e-300
    if not np.all(np.isfinite(x)) or np.abs(res).max() > 1e-10 * scale:
        log.debug("Levinson residual %.2e: falling back to LU", float(np.abs(res).max() / scale))
        col, row = toeplitz
        n = col.size
        idx = np.arange(n)[:, None] - np.arange(n)[None, :]
        B = np.where(idx >= 0, col[np.abs(idx)], row[np.abs(idx)])
        x = lu_solve(lu_factor(B), rhs)
    return x


class FlatPlateCascade:
    r"""Vortex lattice of an oscillating flat-plate cascade (see the module notes).

    Parameters
    ----------
    gap_chord : float
        Gap-to-chord ratio s/c > 0 (s measured along the cascade front).
    stagger : float
        Stagger angle xi in radians, -pi/2 < xi < pi/2 (sign: blade +1 sits
        s sin xi downstream of blade 0).
    n_panels : int, optional
        Panels on the reference blade (default 200).
    wake_chords : float, optional
        Length of the directly summed wake, in chords. Default: the larger of one chord
        and 0.6 gap / cos(xi), so that the exponential series of the far wake converges
        fast. With ``far_wake=True`` (default) the result does not depend on it beyond
        rounding; it matters only with ``far_wake=False``.
    far_wake : bool, optional
        Sum the wake beyond ``wake_chords`` exactly (geometric series of the row's
        exponentials). False truncates the wake there (for convergence studies).
    extrapolate : bool, optional
        Richardson extrapolation 2 C(n) - C(n/2) of :meth:`coefficients` (default True;
        n_panels must be even). The lumped-vortex loads of an unsteady motion converge
        like 1/n; the extrapolated ones like 1/n^2 (steady flat-plate loads are exact at
        any n). See ``studies/cascade_convergence.py``.
    tol : float, optional
        Truncation tolerance of the exponential series (default 1e-13).

    Attributes
    ----------
    gap_chord, stagger, n_panels, n_wake : parameters (n_wake = wake vortices summed directly)
    x_vortex : ndarray, shape (n_panels,)
        Bound vortex positions in semichords (-1 leading edge, +1 trailing edge).
    x_colloc : ndarray, shape (n_panels,)
        Collocation points.
    """

    def __init__(self, gap_chord, stagger, *, n_panels=200, wake_chords=None, far_wake=True, extrapolate=True,
                 tol=1e-13):
        s_c, xi = _check_geometry(gap_chord, stagger)
        n = integer("n_panels", n_panels, 2)
        if not (0 < tol < 1e-3):
            raise ValueError(f"tol must be in (0, 1e-3), got {tol!r}")
        self.gap_chord, self.stagger, self.n_panels, self.far_wake, self.tol = s_c, xi, n, bool(far_wake), float(tol)
        self._s = 2.0 * s_c  # gap in semichords
        self._g = self._s * complex(np.sin(xi), np.cos(xi))  # gap vector as a complex number
        self._d = 2.0 / n  # panel length in semichords
        if wake_chords is None:
            wake_chords = max(1.0, 0.6 * s_c / np.cos(xi))
        if not (np.isfinite(wake_chords) and wake_chords > 0):
            raise ValueError(f"wake_chords must be a positive length in chords, got {wake_chords!r}")
        self.wake_chords = float(wake_chords)
        self.n_wake = max(1, int(math.ceil(2.0 * wake_chords / self._d)))
        idx = np.arange(n)
        self.x_vortex = -1.0 + (idx + 0.25) * self._d
        self.x_colloc = -1.0 + (idx + 0.75) * self._d
        # chordwise offsets collocation - vortex are (p + 1/2) d, p = i - l (bound) or i - n - m (wake)
        self._p = np.arange(-(n + self.n_wake - 1), n)
        # distance, in gaps normal to the cascade front, from the last collocation point to
        # the first vortex of the far wake: the far-wake exponentials decay like exp(-lambda D)
        x_far = 1.0 + (self.n_wake + 0.25) * self._d
        self._D = (x_far - self.x_colloc[-1]) * np.cos(xi) / self._s
        self._cache = {}
        self.extrapolate = bool(extrapolate)
        self._coarse = None
        if self.extrapolate:
            if n % 2:
                raise ValueError(f"n_panels must be even with extrapolate=True (the coarse lattice has n_panels/2), got {n}")
            self._coarse = FlatPlateCascade(s_c, xi, n_panels=n // 2, wake_chords=self.wake_chords,
                                            far_wake=far_wake, extrapolate=False, tol=tol)

    def __repr__(self):
        return (f"FlatPlateCascade(gap_chord={self.gap_chord:g}, stagger={self.stagger:g}, "
                f"n_panels={self.n_panels}, n_wake={self.n_wake}, far_wake={self.far_wake}, extrapolate={self.extrapolate})")

    # ------------------------------------------------------------------ kernel
    def _row_sum(self, u, sigma):
        """S_sigma(u) in a form that neither overflows nor cancels (sigma in [0, 2 pi))."""
        out = np.empty(u.shape, dtype=complex)
        up = u.imag > 0
        lo = ~up
        uu, ul = u[up], u[lo]
        if sigma == 0.0:
            eu = np.exp(2j * np.pi * uu)
            out[up] = -1j * np.pi * (1.0 + eu) / (-np.expm1(2j * np.pi * uu))
            el = np.exp(-2j * np.pi * ul)
            out[lo] = 1j * np.pi * (1.0 + el) / (-np.expm1(-2j * np.pi * ul))
        else:
            out[up] = -2j * np.pi * np.exp(1j * sigma * uu) / (-np.expm1(2j * np.pi * uu))
            out[lo] = 2j * np.pi * np.exp(1j * (sigma - _TWO_PI) * ul) / (-np.expm1(-2j * np.pi * ul))
        return out

    def _kernel(self, zeta, sigma):
        """Normal velocity at chordwise offset zeta from a unit clockwise vortex row."""
        g, gb = self._g, np.conj(self._g)
        return -(self._row_sum(zeta / g, sigma) / g + self._row_sum(zeta / gb, sigma) / gb) / (4.0 * np.pi)

    def _tail_modes(self, sigma):
        r"""Exponentials of the row sum on both sides: (lambda, amplitude, which of g / g-bar).

        For a wake vortex (zeta < 0), u = zeta / g has Im u > 0 and u = zeta / g-bar has
        Im u < 0. Im u > 0: S = -2 pi i sum_{n>=0} e^{i (sigma + 2 pi n) u};
        Im u < 0: S = 2 pi i sum_{n>=1} e^{i (sigma - 2 pi n) u}. At sigma = 0 the lambda = 0
        term is split: -i pi on the first side, +i pi (n = 0) on the second.
        """
        n_modes = int(math.ceil(-math.log(self.tol) / (_TWO_PI * max(self._D, 1e-3)))) + 1
        n = np.arange(n_modes)
        lam_up = sigma + _TWO_PI * n
        amp_up = np.full(n_modes, -2j * np.pi)
        if sigma == 0.0:
            lam_lo = -_TWO_PI * n
            amp_lo = np.full(n_modes, 2j * np.pi)
            amp_up[0] = -1j * np.pi
            amp_lo[0] = 1j * np.pi
        else:
            lam_lo = sigma - _TWO_PI * (n + 1)
            amp_lo = np.full(n_modes, 2j * np.pi)
        return lam_up, amp_up, lam_lo, amp_lo

    def _prepare(self, sigma):
        if sigma in self._cache:
            return self._cache[sigma]
        n, nw, d = self.n_panels, self.n_wake, self._d
        kv = self._kernel((self._p + 0.5) * d, sigma)
        off = n + nw - 1  # index of p = 0 in kv
        i = np.arange(n)[:, None]
        B = kv[off + i - np.arange(n)[None, :]]
        Wd = kv[off + i - n - np.arange(nw)[None, :]]
        if not np.all(np.isfinite(B)):
            raise FloatingPointError(f"non-finite row kernel for sigma = {sigma!r}")
        toeplitz = (B[:, 0].copy(), B[0, :].copy())
        g, gb = self._g, np.conj(self._g)
        if self.far_wake:
            x_far = 1.0 + (nw + 0.25) * d
            zeta = (self.x_colloc - x_far)[:, None]
            lam_up, amp_up, lam_lo, amp_lo = self._tail_modes(sigma)
            amp = np.hstack([
                -amp_up[None, :] * np.exp(1j * lam_up[None, :] * zeta / g) / (4 * np.pi * g),
                -amp_lo[None, :] * np.exp(1j * lam_lo[None, :] * zeta / gb) / (4 * np.pi * gb),
            ])
            ratio = np.concatenate([np.exp(-1j * lam_up * d / g), np.exp(-1j * lam_lo * d / gb)])
        else:
            amp = np.zeros((n, 0), dtype=complex)
            ratio = np.zeros(0, dtype=complex)
        data = _RowKernel(toeplitz=toeplitz, wake_direct=Wd, tail_amp=amp, tail_ratio=ratio)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[sigma] = data
        return data

    def _wake_influence(self, data, k):
        """w_i(k): normal velocity at collocation i per unit total bound circulation, (n, nk)."""
        d, nw = self._d, self.n_wake
        shed = -np.expm1(-1j * k * d)  # 1 - e^{-ik d}
        m = np.arange(nw)
        rho = -shed[None, :] * np.exp(-1j * np.outer(m, k) * d)  # (nw, nk)
        w = data.wake_direct @ rho
        if data.tail_ratio.size:
            # sum_{m >= nw} Gamma_m e^{i lam (zeta_i - (m - nw) d)/g} / Gamma_b
            #   = -(1 - e^{-ikd}) e^{-ik nw d} / (1 - e^{-ikd} r),  r = e^{-i lam d / g}
            r = data.tail_ratio[:, None]
            e = np.exp(-1j * k * d)[None, :]
            denom = 1.0 - e * r
            unit = np.isclose(r, 1.0, rtol=0, atol=1e-15)  # lambda = 0 (sigma = 0): Abel sum
            fac = np.where(unit, 1.0 + 0j, shed[None, :] / np.where(unit, 1.0, denom))
            fac = -fac * np.exp(-1j * k * nw * d)[None, :]
            w = w + data.tail_amp @ fac
        return w

    # ------------------------------------------------------------------ public
    def circulation(self, k, sigma, pitch_axis=0.0):
        """Bound vortex strengths per unit plunge h/b and pitch, in units of U b.

        Parameters
        ----------
        k : array_like, shape (nk,)
            Reduced frequencies omega b / U, >= 0.
        sigma : float
            Inter-blade phase angle, rad.
        pitch_axis : float
            Pitch axis a, semichords behind mid-chord.

        Returns
        -------
        ndarray, complex, shape (nk, 2, n_panels)
            ``[:, 0]`` for unit h/b, ``[:, 1]`` for unit pitch (this lattice only, not
            extrapolated).
        """
        k = check_reduced_frequencies(k)
        sig = float(reduce_phase_angle(sigma))
        a = self._check_axis(pitch_axis)
        data = self._prepare(sig)
        xc = self.x_colloc
        w = self._wake_influence(data, k)  # (n, nk)
        # right-hand sides: v = ik h - alpha (1 + ik (x - a))
        base = np.column_stack([np.ones_like(xc), xc, w])
        sol = _solve(data, base)
        s1, sx, sw = sol[:, 0], sol[:, 1], sol[:, 2:]
        ik = 1j * k
        g_h = ik[None, :] * s1[:, None]
        g_a = -(1.0 - ik * a)[None, :] * s1[:, None] - ik[None, :] * sx[:, None]
        # Sherman-Morrison for the rank-one wake term (B + w 1^T)
        denom = 1.0 + sw.sum(axis=0)
        if np.any(np.abs(denom) < 1e-12):
            raise FloatingPointError("singular cascade system (wake term cancels the bound matrix)")
        g_h = g_h - sw * (g_h.sum(axis=0) / denom)[None, :]
        g_a = g_a - sw * (g_a.sum(axis=0) / denom)[None, :]
        return np.stack([g_h.T, g_a.T], axis=1)

    def coefficients(self, k, sigma, pitch_axis=0.0):
        r"""Lift and moment coefficients per unit motion.

        Parameters
        ----------
        k : array_like, shape (nk,)
            Reduced frequencies k = omega b / U (semichord b), >= 0. k = 0 gives the limit
            k -> 0+ (see the module notes for sigma = 0).
        sigma : array_like, shape (nsig,)
            Inter-blade phase angles, rad (any real value; reduced modulo 2 pi).
        pitch_axis : float, optional
            Pitch axis (and moment reference) a, semichords behind mid-chord.

        Returns
        -------
        ndarray, complex, shape (nk, nsig, 2, 2)
            ``[[C_Lh, C_Lalpha], [C_Mh, C_Malpha]]`` for q = [h/b, alpha], h along the
            lift, alpha nose up, lift and moment on the chord c = 2b (module notes).

        Notes
        -----
        Lift and moment come from the linearised Bernoulli equation,
        :math:`\Delta p = \rho(U\gamma + \partial_t \int_{-b}^{x}\gamma)`, integrated exactly
        for the lumped vortices: :math:`L/(\rho U^2 b) = \sum_l \Gamma_l + ik\sum_l \Gamma_l (1 - x_l)`
        and :math:`M/(\rho U^2 b^2) = -\sum_l \Gamma_l (x_l - a) - \tfrac{ik}{2}\sum_l \Gamma_l
        [(1 - a)^2 - (x_l - a)^2]`.
        """
        k = check_reduced_frequencies(k)
        sig = np.atleast_1d(reduce_phase_angle(sigma))
        if sig.ndim != 1:
            raise ValueError(f"sigma must be a scalar or 1-D array, got shape {sig.shape}")
        a = self._check_axis(pitch_axis)
        out = self._coefficients(k, sig, a)
        if self._coarse is not None:
            out = 2.0 * out - self._coarse._coefficients(k, sig, a)
        return out

    def _coefficients(self, k, sig, a):
        xl = self.x_vortex
        wl = np.vstack([np.ones_like(xl), 1.0 - xl, -(xl - a), -0.5 * ((1.0 - a) ** 2 - (xl - a) ** 2)])
        out = np.empty((k.size, sig.size, 2, 2), dtype=complex)
        for j, s in enumerate(sig):
            G = self.circulation(k, s, a)  # (nk, 2, n)
            P = G @ wl.T  # (nk, 2, 4)
            ik = 1j * k[:, None]
            CL = P[..., 0] + ik * P[..., 1]
            CM = 0.5 * (P[..., 2] + ik * P[..., 3])
            out[:, j, 0, :] = CL
            out[:, j, 1, :] = CM
        return out

    def steady_mean_flow(self, pitch_axis=0.0):
        """Steady in-phase lift and moment of unit incidence to the vector-mean flow.

        The classical steady cascade problem: all blades in phase, incidence alpha measured
        from the vector mean of the inlet and outlet velocities (symmetric row sum, no
        starting vortex). Its lift slope over 2 pi is Weinig's cascade factor; for zero
        stagger it is :math:`(2s/\\pi c)\\tanh(\\pi c/2s)`.

        Returns
        -------
        (float, float)
            C_Lalpha and C_Malpha (moment about ``pitch_axis``, nose up).
        """
        a = self._check_axis(pitch_axis)
        data = self._prepare(0.0)
        gam = _solve(data, -np.ones(self.n_panels)).real
        xl = self.x_vortex
        out = np.array([gam.sum(), -0.5 * (gam * (xl - a)).sum()])
        if self._coarse is not None:
            out = 2.0 * out - np.array(self._coarse.steady_mean_flow(a))
        return float(out[0]), float(out[1])

    _check_axis = staticmethod(_check_axis)


def cascade_coefficients(k, sigma, gap_chord, stagger, pitch_axis=0.0, *, n_panels=200, **options):
    """Lift and moment coefficients of an oscillating flat-plate cascade (one call).

    Parameters
    ----------
    k : array_like, shape (nk,)
        Reduced frequencies omega b / U, >= 0.
    sigma : array_like, shape (nsig,)
        Inter-blade phase angles, rad.
    gap_chord : float
        s/c > 0.
    stagger : float
        Stagger angle, rad, in (-pi/2, pi/2).
    pitch_axis : float, optional
        Semichords behind mid-chord.
    n_panels : int, optional
        Panels on the blade.
    **options
        Passed to :class:`FlatPlateCascade`.

    Returns
    -------
    ndarray, complex, shape (nk, nsig, 2, 2)
        See :meth:`FlatPlateCascade.coefficients`.

    Examples
    --------
    >>> import numpy as np
    >>> from flutter.aero.cascade import cascade_coefficients
    >>> C = cascade_coefficients(0.0, np.pi, gap_chord=1.0, stagger=0.0)
    >>> bool(C[0, 0, 0, 1].real > 2 * np.pi)   # alternating blades: more lift than isolated
    True
    """
    return FlatPlateCascade(gap_chord, stagger, n_panels=n_panels, **options).coefficients(k, sigma, pitch_axis)
