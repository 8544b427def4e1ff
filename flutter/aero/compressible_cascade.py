r"""Oscillating flat-plate cascade in linearised subsonic compressible flow (acoustic-mode kernel).

The compressible counterpart of :mod:`flutter.aero.cascade`: an infinite two-dimensional
cascade of flat plates at zero mean incidence in a uniform subsonic stream of Mach number
M = U/a (0 <= M < 1; validated for 0 <= M <= 0.9), every blade oscillating in plunge and
pitch with the inter-blade phase angle sigma.

Conventions
-----------
Exactly those of :mod:`flutter.aero.cascade` (read them there): semichord b = 1, U = 1,
rho = 1, reduced frequency k = omega b / U, chord-aligned axes (x along the flow from the
leading edge -1 to the trailing edge +1, y the blade normal), blade j at j times the gap
vector :math:`s(\sin\xi, \cos\xi)`, motion :math:`(h, \alpha) e^{ij\sigma}e^{i\omega t}`,
plunge h/b along the lift, pitch alpha nose up about x = a, coefficients
``[[C_Lh, C_Lalpha], [C_Mh, C_Malpha]]`` on the chord c = 2b with
:math:`L = \tfrac12\rho U^2 c\,(C_{Lh} h/b + C_{L\alpha}\alpha)` and
:math:`M = \tfrac12\rho U^2 c^2 (C_{Mh} h/b + C_{M\alpha}\alpha)`. Below t = 2 s/c is the gap
in semichords, :math:`c_\xi = \cos\xi`, :math:`s_\xi = \sin\xi`,
:math:`\beta^2 = 1 - M^2` and :math:`B^2 = 1 - M^2 c_\xi^2`.

Method: acoustic modes of the blade row, doublet lattice on the blade
----------------------------------------------------------------------
The acceleration-potential (pressure) formulation of Possio (1938), written for the blade
row in duct modes as in Kaji & Okazaki (1970) and Smith (1972) (the method of Whitehead's
LINSUB). A blade element carrying the lift l (per unit span) at a point pushes the fluid
with the force -l y-hat; the perturbation pressure of the whole row of such elements, phase
shifted by sigma from blade to blade, satisfies the convected Helmholtz equation

.. math::
    \nabla^2 p - M^2 (ik + \partial_x)^2 p = \nabla\cdot\mathbf f.          \tag{1}

In row axes (zeta along the axial direction, normal to the cascade front; eta along the
front) the row is periodic in eta with the phase sigma, so p is a sum of duct modes
:math:`e^{iq_m\eta + i\mu\zeta}`, :math:`q_m = (\sigma + 2\pi m)/t`, whose axial wavenumbers
solve the dispersion relation of (1),

.. math::
    B^2\mu^2 - 2M^2 c_\xi\,\omega_m\,\mu - (M^2\omega_m^2 - q_m^2) = 0, \quad
    \omega_m = k + q_m s_\xi, \quad
    \mu_m^\pm = \frac{M^2 c_\xi\omega_m \pm i\gamma_m}{B^2}, \quad
    \gamma_m^2 = D_m = B^2 q_m^2 - M^2\omega_m^2,                                 \tag{2}

:math:`\mu^+` downstream of the source line, :math:`\mu^-` upstream. A mode with
D_m > 0 decays away from the row (cut off); with D_m < 0 it propagates (cut on), and the
radiation condition (causality, :math:`k \to k - i0`) selects
:math:`\gamma_m = i\,\mathrm{sgn}(\omega_m)\sqrt{-D_m}`. The normal velocity follows from
the y-momentum equation :math:`(ik + \partial_x) v = -\partial_y p + f_y` integrated along
the blade line from far upstream. On the chord line of a source, at the chordwise distance
X, the upwash per unit lumped lift of every blade of the row is

.. math::
    K(X) = \sum_m \kappa_m^\pm e^{ik_{x,m}^\pm X} + H(X)\,W e^{-ikX}, \qquad
    \kappa_m^\pm = \frac{-i\,(k_{y,m}^\pm)^2}{2\gamma_m t\,\Omega_m^\pm},          \tag{3}

with the wavenumbers of the mode along and across the chord and its frequency relative to
the convected fluid

.. math::
    k_x^\pm = \frac{q s_\xi + k M^2 c_\xi^2 \pm i c_\xi\gamma}{B^2}, \quad
    k_y^\pm = c_\xi q - s_\xi\mu^\pm, \quad
    \Omega^\pm = k + k_x^\pm = \frac{\omega \pm i c_\xi\gamma}{B^2},             \tag{4}

(+ for X > 0, - for X < 0). The last term of (3) is the vorticity shed by the element and
convected with the flow; summed over the modes (the force's own delta function cancels the
pressure jump's) its amplitude does not depend on the Mach number and is summed in closed
form,

.. math::
    W = \sum_m \Big(\kappa_m^- - \kappa_m^+ - \frac{c_\xi\beta^2}{B^2 t}\Big)
      = -\frac{c_\xi k^2}{t}\sum_m \frac{1}{(q_m + k s_\xi)^2 + k^2 c_\xi^2}
      = -\frac{k}{2}\,\frac{\sinh(k c_\xi t)}{\cosh(k c_\xi t) - \cos(\sigma + k s_\xi t)}.  \tag{5}

The mode sums of (3) converge exponentially, :math:`|e^{ik_x X}| \approx
e^{-2\pi |m| c_\xi\beta |X|/(t B^2)}`, but slowly at the smallest offsets (they hold the
:math:`-\beta/(2\pi X)` and :math:`(ik/2\pi\beta)\log|X|` singularities of Possio's kernel).
The modes with :math:`|q| < q_a = 8 k_{max}/\rho` (rho the radius of convergence below) are
summed exactly for each k, each at the offsets where it has not decayed below ``tol``.
Beyond, every quantity of (2)-(4) divided by q is a function of :math:`u = k/q` alone,
analytic for :math:`|u| < \rho = \min(1, B/M - |s_\xi|)`, so that

.. math::
    \kappa_m e^{ik_x X} = e^{iq_m g_0 X}\, e^{ik g_1 X}
        \sum_{j,l} C_{jl}\,\Big(\frac{k}{q_m}\Big)^j (kX)^l                  \tag{7}

(Taylor coefficients by FFT on a circle), and the sum over all the far modes is, order by
order, :math:`\sum_{n} e^{iq_n g_0 X} q_n^{-j}`, a Lerch transcendent
:math:`\Phi(z, j, a)` in closed form for the low orders (the ones that converge slowly),
summed directly for the high ones: the tail costs no per-k work and no long mode sums. The
series and the exact mode sums agree to about 1e-10 (tests); the kernel of a 16-k table
costs about as much as 50 exactly summed modes.

The blade is the lattice of :mod:`flutter.aero.cascade` in its pressure form, the 2-D
doublet lattice (Albano & Rodden 1969): lumped lifts :math:`\ell_l` at the quarter points
of n equal panels, the no-penetration condition
:math:`\sum_l K(x_i - \xi_l)\ell_l = ik\,h - \alpha(1 + ik(x_i - a))` at the
three-quarter points (a Toeplitz system, Levinson's recursion), lift
:math:`C_L = \sum_l \ell_l` and moment :math:`C_M = -\tfrac12\sum_l \ell_l(\xi_l - a)`.
Each element's wake is continuous and exact (the vortical term of (3)), so no wake vortices
appear; the unsteady loads converge like 1/n and are Richardson-extrapolated from n and n/2
panels as in the incompressible lattice (errors about 1e-4 at n = 200).

Acoustic resonance
------------------
Duct mode m is cut on when :math:`D_m < 0`. In closed form (:func:`cut_on_frequency`,
:func:`resonant_phase_angles`): at a given phase angle mode m cuts on at the reduced
frequency

.. math::
    k_m = \frac{B\,|q_m|}{M} - q_m s_\xi,                                         \tag{6}

and at a given k the cut-on modes are those with :math:`q_- < q_m < q_+`,
:math:`q_\pm = M k (M s_\xi \pm B)/\beta^2`, i.e. the resonant phase angles are
:math:`\sigma = t\,q_\pm \bmod 2\pi`. At the resonance itself :math:`\gamma_m = 0`: the mode's
term in (3) is :math:`h_m e^{ik_{x,m}^0 X}/\gamma_m` plus a part regular in gamma, a rank-one
matrix over 1/gamma. The lattice system is solved with that part split off (Woodbury's
identity, exact for every gamma including 0), for every mode closer to cut-on than a
fraction of the mode spacing.

**What the model gives there**: at and near a resonance the loads are finite and continuous
in k and sigma; at the cut-on point they have a square-root branch point (infinite slope),
because gamma is the square root of a function that changes sign there,
:math:`C \approx C_r + A\sqrt{|\delta|}` on each side of it, and A can be large: the loads
change by O(1) within :math:`\delta k` or :math:`\delta\sigma` of 1e-4-1e-3, and the
damping against sigma shows the narrow spikes and notches of the classical compressible
cascade curves (``studies/compressible_cascade.py``; the plunge damping dips to nearly
zero exactly at some resonances). The blade loading becomes orthogonal to the resonant
mode (its lumped lifts satisfy :math:`\sum_l \ell_l e^{-ik_x^0\xi_l} = O(\gamma)`), so the
pressure amplitude of that mode stays finite, and it carries no energy axially (its axial
group velocity is zero). The value at the exact cut-on point is the common limit from both
sides; no NaN or infinity is returned. This is linear inviscid theory: a real blade row's
acoustic response there is limited by nonlinearity, viscosity and the finite duct. For
rational fits such tables are hard: the cusps lie on the imaginary axis of s.

The in-phase case (sigma = 0, mode m = 0) is a plane wave, cut on at every k > 0; its
amplitude is finite (:math:`k_y \propto k`) and its k -> 0+ limit is what the tables store
at k = 0, as the incompressible lattice does: the incidence is referred to the inlet flow
and the double limit (k, sigma) -> 0 is not uniform (see :mod:`flutter.aero.cascade`).

Limits (tests/test_compressible_cascade.py)
-------------------------------------------
* M -> 0: the incompressible vortex lattice (another discretisation of the same flow:
  per-element continuous wakes instead of lumped wake vortices), within 1e-3.
* Steady, sigma != 0: Prandtl-Glauert, :math:`C(M; s/c, \xi) = C_0(B\,s/c, \xi')/\beta`,
  :math:`\tan\xi' = \tan\xi/\beta` (the stretched cascade in incompressible flow).
* Large gap: the isolated plate (Possio's integral equation), checked against an
  independent real-space solution and against panelaero's doublet-lattice method. In
  compressible flow the approach is not uniform: the neighbours' acoustic field decays
  like :math:`r^{-1/2}`, the duct modes crowd as t grows and resonances fill the sigma axis,
  so the interference at a fixed sigma falls off only like :math:`(M k t/\beta)^{-1/2}`
  (5e-2 at s/c = 80, M = k = 0.5, and not monotonically). The mean over sigma, the
  reference blade's load with the other blades at rest, tends to the isolated plate like
  1/gap (the neighbours only reflect): within 1e-2 at s/c = 20 for k <= 1.

References
----------
C. Possio, "L'azione aerodinamica sul profilo oscillante in un fluido compressibile a
velocita iposonora", L'Aerotecnica 18 (1938) 441-458.
S. Kaji, T. Okazaki, "Propagation of sound waves through a blade row, II: analysis based on
the acceleration potential method", J. Sound Vib. 11 (1970) 355-375.
S. N. Smith, "Discrete frequency sound generation in axial flow turbomachines",
Aeronautical Research Council R&M 3709 (1972).
D. S. Whitehead, "Classical two-dimensional methods", ch. 3 of AGARD Manual on Aeroelasticity
in Axial-Flow Turbomachines, vol. 1, AGARD-AG-298 (1987) (the LINSUB program).
E. Albano, W. P. Rodden, "A doublet-lattice method for calculating lift distributions on
oscillating surfaces in subsonic flows", AIAA J. 7 (1969) 279-285.

Examples
--------
>>> import numpy as np
>>> from flutter.aero.compressible_cascade import CompressibleCascade
>>> cas = CompressibleCascade(gap_chord=1.0, stagger=np.radians(30.0), mach=0.5, n_panels=40)
>>> cas.coefficients([0.0, 0.5], [0.0, np.pi / 2]).shape
(2, 2, 2, 2)
>>> k_cut = cas.cut_on_frequency(np.pi / 2, 0)       # first duct mode of sigma = 90 deg
>>> bool(cas.duct_modes(k_cut * 1.01, np.pi / 2, modes=[0]).cut_on[0, 0])
True
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import bernoulli, comb, digamma, zeta

from rfa.checks import integer

from ._checks import check_mach, check_reduced_frequencies
from .cascade import _check_axis, _check_geometry, _solve_toeplitz, reduce_phase_angle

__all__ = ["CompressibleCascade", "CascadeTable", "DuctModes", "compressible_cascade_coefficients",
           "cut_on_frequency", "cut_on_modes", "resonant_phase_angles"]

log = logging.getLogger(__name__)

_TWO_PI = 2.0 * np.pi


def cut_on_frequency(sigma, m, gap_chord, stagger, mach):
    r"""Reduced frequency k = omega b / U at which duct mode m of phase angle sigma cuts on (Eq. 6).

    Parameters
    ----------
    sigma : array_like
        Inter-blade phase angle(s), rad (reduced to [0, 2 pi)).
    m : array_like of int
        Duct mode numbers, broadcast against ``sigma``.
    gap_chord, stagger, mach : float
        s/c, stagger (rad), Mach number.

    Returns
    -------
    ndarray of float
        :math:`k_m = B|q_m|/M - q_m\sin\xi`, :math:`q_m = (\sigma + 2\pi m)/t`: the mode
        propagates for k > k_m and decays for k < k_m. ``inf`` at M = 0 (nothing cuts on in
        incompressible flow), 0 for the plane wave sigma = 0, m = 0.

    Examples
    --------
    >>> import numpy as np
    >>> k = cut_on_frequency(np.pi, [0, -1], gap_chord=1.0, stagger=0.0, mach=0.5)
    >>> bool(np.allclose(k, np.pi / 2 * np.sqrt(3)))     # unstaggered: both halves of sigma = pi
    True
    """
    s_c, xi = _check_geometry(gap_chord, stagger)
    M = check_mach(mach, "the compressible cascade")
    t = 2.0 * s_c
    q = (reduce_phase_angle(sigma) + _TWO_PI * np.asarray(m)) / t
    B = math.sqrt(1.0 - (M * math.cos(xi)) ** 2)
    if M == 0.0:
        return np.where(q == 0, 0.0, np.inf)
    return B * np.abs(q) / M - q * math.sin(xi)


def cut_on_modes(k, sigma, gap_chord, stagger, mach):
    r"""Duct modes m propagating (cut on, :math:`D_m < 0`) at the reduced frequency k and phase angle sigma.

    Parameters
    ----------
    k : float
        omega b / U >= 0.
    sigma : float
        rad.
    gap_chord, stagger, mach : float

    Returns
    -------
    ndarray of int
        Ascending; the modes with :math:`q_- < q_m < q_+` (Eq. 6 and the notes), the plane
        wave m = 0 of sigma = 0 included for k > 0 and M > 0. Mode m cuts on at
        :func:`cut_on_frequency` < k.

    Examples
    --------
    >>> cut_on_modes(5.0, 1.0, gap_chord=1.0, stagger=0.0, mach=0.5).tolist()
    [-1, 0]
    """
    s_c, xi = _check_geometry(gap_chord, stagger)
    M = check_mach(mach, "the compressible cascade")
    k = float(check_reduced_frequencies(k)[0])
    sig = float(reduce_phase_angle(sigma))
    if M == 0.0 or k == 0.0:
        return np.zeros(0, dtype=int)
    t = 2.0 * s_c
    B = math.sqrt(1.0 - (M * math.cos(xi)) ** 2)
    b2 = 1.0 - M * M
    lo, hi = (M * k * (M * math.sin(xi) + sgn * B) / b2 for sgn in (-1.0, 1.0))
    m = np.arange(math.floor((lo * t - sig) / _TWO_PI), math.ceil((hi * t - sig) / _TWO_PI) + 1)
    q = (sig + _TWO_PI * m) / t
    om = k + q * math.sin(xi)
    D = (B * q - M * om) * (B * q + M * om)
    return m[D < 0]


def resonant_phase_angles(k, gap_chord, stagger, mach):
    r"""Inter-blade phase angles at which a duct mode is exactly cut on, at each reduced frequency.

    Parameters
    ----------
    k : array_like, shape (nk,)
        Reduced frequencies omega b / U >= 0.
    gap_chord, stagger, mach : float

    Returns
    -------
    list of ndarray
        For each k, the sorted angles in [0, 2 pi) where :math:`D_m = 0` for some m:
        :math:`\sigma = t q_\pm \bmod 2\pi`, :math:`q_\pm = M k (M\sin\xi \pm B)/\beta^2`
        (the two ends of the cut-on band in q; they bound, for every m, the angles at
        which mode m propagates). Empty at k = 0 or M = 0.

    Examples
    --------
    >>> import numpy as np
    >>> sig = resonant_phase_angles([1.0], gap_chord=1.0, stagger=0.0, mach=0.5)[0]
    >>> bool(np.allclose(sig, [2 / np.sqrt(3), 2 * np.pi - 2 / np.sqrt(3)]))
    True
    """
    s_c, xi = _check_geometry(gap_chord, stagger)
    M = check_mach(mach, "the compressible cascade")
    k = check_reduced_frequencies(k)
    t = 2.0 * s_c
    out = []
    if M == 0.0:
        return [np.zeros(0) for _ in k]
    B = math.sqrt(1.0 - (M * math.cos(xi)) ** 2)
    b2 = 1.0 - M * M
    for kk in k:
        if kk == 0.0:
            out.append(np.zeros(0))
            continue
        ends = [M * kk * (M * math.sin(xi) + sgn * B) / b2 for sgn in (1.0, -1.0)]
        # every mode m with q_m = q_end: sigma = t q_end - 2 pi m, reduced to [0, 2 pi)
        out.append(np.sort(np.mod(np.array(ends) * t, _TWO_PI)))
    return out


_LERCH_TERMS = 40
_NB = 2 * _LERCH_TERMS + 2
_BERNOULLI = bernoulli(_NB)
_BINOM = comb(np.arange(_NB + 1)[:, None], np.arange(_NB + 1)[None, :])


def _lerch(z, s_max, a):
    r"""Lerch transcendent :math:`\Phi(z, s, a) = \sum_{n \ge 0} z^n (n + a)^{-s}` for s = 0..s_max.

    Parameters
    ----------
    z : ndarray, complex, shape (nz,)
        |z| < 1.
    s_max : int
    a : float
        0 < a <= 2.

    Returns
    -------
    ndarray, complex, shape (s_max + 1, nz)

    Notes
    -----
    For s >= 1, by the expansion in :math:`L = \log z` (valid for |L| < 2 pi; used for
    |L| < 4; Erdelyi et al., Higher Transcendental Functions I, 1.11)

    .. math::
        \Phi = z^{-a}\Big[\frac{L^{s-1}}{(s-1)!}\big(\psi(s) - \psi(a) - \log(-L)\big)
                + \sum_{k \ne s-1} \zeta(s - k, a)\frac{L^k}{k!}\Big],

    with the Hurwitz zeta at integers :math:`x \le 0` from the Bernoulli polynomials,
    :math:`\zeta(-n, a) = -B_{n+1}(a)/(n+1)`; by the series itself where |L| >= 4 (there
    |z| is small or the terms decay fast enough). s = 0 is the geometric series.
    """
    z = np.asarray(z, dtype=complex)
    out = np.empty((s_max + 1, z.size), dtype=complex)
    out[0] = 1.0 / (1.0 - z)
    if s_max == 0:
        return out
    K = _LERCH_TERMS
    L = np.log(z)
    near = np.abs(L) < 4.0
    if near.any():
        Ln = L[near]
        # Hurwitz zeta(x, a) for x = s - k: x >= 2 from scipy, x <= 0 from Bernoulli polynomials
        npoly = s_max + K + 1
        ii = np.arange(npoly + 1)
        Bpoly = (_BINOM[:npoly + 1, :npoly + 1] * _BERNOULLI[None, :npoly + 1]
                 * np.tril(a ** (ii[:, None] - ii[None, :]).clip(0))).sum(axis=1)  # B_n(a)
        kk = np.arange(K + 1)
        fact = np.array([math.factorial(x) for x in kk], dtype=float)
        Lp = Ln[None, :] ** kk[:, None]  # (K + 1, nn)
        logterm = np.log(-Ln)
        for sv in range(1, s_max + 1):
            x = sv - kk
            zc = np.empty(K + 1)
            big = x >= 2
            zc[big] = zeta(x[big], a)
            nneg = 1 - x[x <= 0]  # zeta(x, a) = -B_{1-x}(a) / (1 - x)
            zc[x <= 0] = -Bpoly[nneg] / nneg
            zc[x == 1] = 0.0
            tot = (zc / fact) @ Lp
            tot = tot + Lp[sv - 1] / fact[sv - 1] * (digamma(sv) - digamma(a) - logterm)
            out[sv, near] = tot * np.exp(-a * Ln)
    far = ~near
    if far.any():  # |log z| >= 4 with |z| < 1: |z| small or fast oscillation; sum directly
        zf = z[far]
        r = max(1e-3, float(-np.log(np.abs(zf)).min()))
        n = np.arange(int(40.0 / r) + 2)
        zn = zf[None, :] ** n[:, None]
        for sv in range(1, s_max + 1):
            out[sv, far] = ((n + a) ** -float(sv)) @ zn
    return out


def _powers(w, J):
    """w**j for j = 0..J-1 along a new last axis (|w| <= 1), by products instead of exponentials."""
    L = min(16, J)
    base = np.empty(w.shape + (L,), dtype=complex)
    base[..., 0] = 1.0
    base[..., 1:] = w[..., None]
    np.cumprod(base, axis=-1, out=base)
    nb = -(-J // L)
    steps = np.empty(w.shape + (nb,), dtype=complex)
    steps[..., 0] = 1.0
    if nb > 1:
        steps[..., 1:] = (base[..., -1] * w)[..., None]
        np.cumprod(steps, axis=-1, out=steps)
    return (steps[..., :, None] * base[..., None, :]).reshape(w.shape + (nb * L,))[..., :J]


@dataclass(frozen=True)
class DuctModes:
    """Duct modes of one phase angle at a set of reduced frequencies (see :meth:`CompressibleCascade.duct_modes`).

    Attributes
    ----------
    k : ndarray, shape (nk,)
    sigma : float
    m : ndarray of int, shape (nm,)
    q : ndarray, shape (nm,)
        Wavenumber along the cascade front, per semichord.
    D : ndarray, shape (nk, nm)
        Cut-on discriminant :math:`B^2 q^2 - M^2\\omega^2` (Eq. 2): negative = propagating.
    gamma : ndarray, complex, shape (nk, nm)
        :math:`\\gamma_m` with the radiation-condition branch.
    mu_down, mu_up : ndarray, complex, shape (nk, nm)
        Axial wavenumbers downstream and upstream of the row (per semichord).
    cut_on : ndarray of bool, shape (nk, nm)
        D < 0.
    k_cut_on : ndarray, shape (nm,)
        Cut-on reduced frequency of each mode (Eq. 6).
    """

    k: np.ndarray
    sigma: float
    m: np.ndarray
    q: np.ndarray
    D: np.ndarray
    gamma: np.ndarray
    mu_down: np.ndarray
    mu_up: np.ndarray
    cut_on: np.ndarray
    k_cut_on: np.ndarray


@dataclass(frozen=True)
class CascadeTable:
    """Coefficients of a compressible cascade with the acoustic-resonance data of the same grid.

    Attributes
    ----------
    k : ndarray, shape (nk,)
        Reduced frequencies omega b / U.
    sigma : ndarray, shape (nsig,)
        Inter-blade phase angles, rad, as given.
    C : ndarray, complex, shape (nk, nsig, 2, 2)
        ``[[C_Lh, C_Lalpha], [C_Mh, C_Malpha]]`` (conventions of the module).
    mach, gap_chord, stagger, pitch_axis : float
    n_cut_on : ndarray of int, shape (nk, nsig)
        Number of propagating duct modes at each point (they propagate both ways).
    resonant_sigma : list of ndarray
        Per k, the phase angles in [0, 2 pi) of exact cut-on (:func:`resonant_phase_angles`).
    cut_on_k : list of ndarray
        Per sigma, the cut-on reduced frequencies (Eq. 6) that lie in [0, max k], ascending.
    """

    k: np.ndarray
    sigma: np.ndarray
    C: np.ndarray
    mach: float
    gap_chord: float
    stagger: float
    pitch_axis: float
    n_cut_on: np.ndarray
    resonant_sigma: list = field(repr=False)
    cut_on_k: list = field(repr=False)


class CompressibleCascade:
    r"""Oscillating flat-plate cascade in subsonic compressible flow (see the module notes).

    Parameters
    ----------
    gap_chord : float
        Gap-to-chord ratio s/c > 0.
    stagger : float
        Stagger angle xi, rad, in (-pi/2, pi/2) (convention of :mod:`flutter.aero.cascade`).
    mach : float
        Mach number of the uniform flow, 0 <= M < 1 (validated up to 0.9).
    n_panels : int, optional
        Panels on the blade (default 200; even with ``extrapolate``).
    extrapolate : bool, optional
        Richardson extrapolation 2 C(n) - C(n/2) (default True).
    tol : float, optional
        Truncation of the duct-mode sums (default 1e-10, relative to the kernel).
    resonance_width : float, optional
        Modes with :math:`|\gamma_m| t <` this are split off and solved by Woodbury's identity
        (default 0.5; any value gives the same loads up to rounding, it only chooses where
        the rank-one treatment starts).

    Attributes
    ----------
    gap_chord, stagger, mach, n_panels
    x_load : ndarray, shape (n_panels,)
        Lumped-lift positions (quarter points), semichords.
    x_colloc : ndarray, shape (n_panels,)
        Collocation points (three-quarter points).
    """

    def __init__(self, gap_chord, stagger, mach, *, n_panels=200, extrapolate=True, tol=1e-10, resonance_width=0.5):
        s_c, xi = _check_geometry(gap_chord, stagger)
        M = check_mach(mach, "the compressible cascade")
        n = integer("n_panels", n_panels, 2)
        if not (0 < tol < 1e-3):
            raise ValueError(f"tol must be in (0, 1e-3), got {tol!r}")
        if not (np.isfinite(resonance_width) and resonance_width > 0):
            raise ValueError(f"resonance_width must be a positive number, got {resonance_width!r}")
        self.gap_chord, self.stagger, self.mach, self.n_panels = s_c, xi, M, n
        self.tol, self.resonance_width = float(tol), float(resonance_width)
        self._t = 2.0 * s_c
        self._c, self._s = math.cos(xi), math.sin(xi)
        self._B2 = 1.0 - (M * self._c) ** 2
        self._b2 = 1.0 - M * M
        self._d = 2.0 / n
        idx = np.arange(n)
        self.x_load = -1.0 + (idx + 0.25) * self._d
        self.x_colloc = -1.0 + (idx + 0.75) * self._d
        # chordwise offsets collocation - load: (p + 1/2) d, p = i - l in [-(n-1), n-1]
        self._X = (np.arange(-(n - 1), n) + 0.5) * self._d
        self._series = True  # False: every duct mode exact for each k (the reference of the tail series)
        self.extrapolate = bool(extrapolate)
        self._coarse = None
        if self.extrapolate:
            if n % 2:
                raise ValueError(f"n_panels must be even with extrapolate=True (the coarse lattice has n_panels/2), got {n}")
            self._coarse = CompressibleCascade(s_c, xi, M, n_panels=n // 2, extrapolate=False, tol=tol,
                                               resonance_width=resonance_width)

    def __repr__(self):
        return (f"CompressibleCascade(gap_chord={self.gap_chord:g}, stagger={self.stagger:g}, mach={self.mach:g}, "
                f"n_panels={self.n_panels}, extrapolate={self.extrapolate})")

    # ------------------------------------------------------------------ modes
    def _n_modes(self):
        """Largest |m| needed at the smallest offset d/2 for the truncation tolerance."""
        rate = _TWO_PI * self._c * math.sqrt(self._b2) / (self._t * self._B2)  # decay per mode and unit X
        return int(math.ceil(self._decay_budget() / (rate * 0.5 * self._d))) + 2

    def _decay_budget(self):
        """Decay (nepers) after which a mode is dropped: the terms are ~ 1/(2 t B) against a kernel
        ~ 1/(2 pi beta X), and their tail beyond the last kept mode ~ exp(-budget) / cos(xi)."""
        return -math.log(self.tol) + math.log(1.0 / self._c) + 2.0

    def _mode_data(self, k, sigma, m):
        """Per (k, mode): q, omega, D, gamma, and the +/- quantities of Eq. 3-4."""
        M, c, s, B2, t = self.mach, self._c, self._s, self._B2, self._t
        q = (sigma + _TWO_PI * m) / t  # (nm,)
        om = k[:, None] + s * q[None, :]  # (nk, nm)
        B = math.sqrt(B2)
        D = (B * q[None, :] - M * om) * (B * q[None, :] + M * om)
        root = np.sqrt(np.abs(D))
        gamma = np.where(D >= 0, root + 0j, 1j * np.sign(om) * root)
        return q, om, D, gamma

    def _plus_minus(self, k, q, om, gamma, sign):
        """kappa and k_x on one side (sign +1: X > 0, -1: X < 0); gamma = 0 entries give inf."""
        M, c, s, B2, t = self.mach, self._c, self._s, self._B2, self._t
        g = sign * gamma
        mu = (M * M * c * om + 1j * g) / B2
        kx = c * mu + s * q[None, :]
        Om = (om + 1j * c * g) / B2
        ky = c * q[None, :] - s * mu
        with np.errstate(divide="ignore", invalid="ignore"):
            kap = -1j * ky**2 / (2.0 * gamma * t * Om)
        return kap, kx

    def _plane_wave(self, k, sign):
        """sigma = 0, m = 0: kappa and k_x of the plane wave (finite for every k >= 0, M >= 0)."""
        M, c, s, t = self.mach, self._c, self._s, self._t
        kap = -s * s * M / (2.0 * t * (1.0 + sign * M * c))
        kx = -sign * c * M * k / (1.0 + sign * M * c)
        return np.full(k.shape, kap + 0j), kx + 0j

    def duct_modes(self, k, sigma, modes=None):
        """Duct modes of phase angle sigma: wavenumbers and cut-on state (Eq. 2, 6).

        Parameters
        ----------
        k : array_like, shape (nk,)
        sigma : float
        modes : array_like of int, optional
            Mode numbers m (default -3..3).

        Returns
        -------
        DuctModes
        """
        k = check_reduced_frequencies(k)
        sig = float(reduce_phase_angle(sigma))
        m = np.arange(-3, 4) if modes is None else np.atleast_1d(np.asarray(modes))
        if m.ndim != 1 or not np.all(m == np.round(m)):
            raise ValueError(f"modes must be a 1-D array of integers, got {modes!r}")
        m = m.astype(int)
        q, om, D, gamma = self._mode_data(k, sig, m)
        M, c, B2 = self.mach, self._c, self._B2
        mu_d = (M * M * c * om + 1j * gamma) / B2
        mu_u = (M * M * c * om - 1j * gamma) / B2
        cut = D < 0
        if sig == 0.0:
            zero = m == 0
            cut[:, zero] = (k > 0)[:, None] if M > 0 else False
        return DuctModes(k=k, sigma=sig, m=m, q=q, D=D, gamma=gamma, mu_down=mu_d, mu_up=mu_u, cut_on=cut,
                         k_cut_on=cut_on_frequency(sig, m, self.gap_chord, self.stagger, M))

    def cut_on_frequency(self, sigma, m):
        """Cut-on reduced frequency of duct mode m at phase angle sigma (:func:`cut_on_frequency`)."""
        return cut_on_frequency(sigma, m, self.gap_chord, self.stagger, self.mach)

    def resonant_phase_angles(self, k):
        """Exact cut-on phase angles at each k (:func:`resonant_phase_angles`)."""
        return resonant_phase_angles(k, self.gap_chord, self.stagger, self.mach)

    # ------------------------------------------------------------------ kernel
    def _wake(self, k, sigma):
        """W of Eq. 5, shape (nk,), in a form that neither overflows nor cancels."""
        c, s, t = self._c, self._s, self._t
        y = k * c * t
        x = sigma + k * s * t
        e = np.exp(-y)
        denom = np.expm1(-y) ** 2 + 4.0 * e * np.sin(0.5 * x) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            W = -0.5 * k * (-np.expm1(-2.0 * y)) / denom
        return np.where(k == 0, -c / t if sigma == 0.0 else 0.0, W)

    def _series_radius(self):
        """Distance from u = k/q = 0 to the nearest singularity of the mode terms as functions of u.

        The cut-on points u = +-B/M - sin(xi) (where gamma = 0) and |u| = 1 (where Omega = 0).
        """
        M = self.mach
        if M == 0.0:
            return 1.0
        B = math.sqrt(self._B2)
        return min(1.0, B / M - abs(self._s), B / M + abs(self._s))

    def _tail_series(self, sq, side, order):
        r"""Taylor coefficients in u = k/q of one branch (sign of q, side of X) of the mode terms.

        For |q| >> k every quantity of Eq. 2-4 over q is a function of u alone:
        :math:`\kappa = \tilde\kappa(u)`, :math:`k_x = q\,g(u)`. Writing
        :math:`q g(u) X = q g_0 X + k g_1 X + kX\,H(u)`, :math:`H = (g - g_0 - g_1 u)/u`,
        a mode term is :math:`e^{iqg_0X} e^{ikg_1X} \sum_{j,l} C_{jl}\,u^j (kX)^l` with
        :math:`C_{jl} = (i^l/l!)\,[u^j]\,\tilde\kappa H^l`. Coefficients from an FFT on the
        circle of half the radius of convergence.

        Returns
        -------
        g0, g1 : complex
        C : ndarray, complex, shape (order + 1, order + 1)
        """
        M, c, s, B2, t = self.mach, self._c, self._s, self._B2, self._t
        beta = math.sqrt(self._b2)
        nf = 64
        rho = 0.5 * self._series_radius()
        u = rho * np.exp(_TWO_PI * 1j * np.arange(nf) / nf)
        Gam = beta * np.sqrt(1.0 - M * M * u * (2.0 * s + u) / self._b2)
        mu = (M * M * c * (s + u) + 1j * side * sq * Gam) / B2
        g = c * mu + s
        h = c - s * mu
        kap = -1j * sq * h**2 / (2.0 * t * Gam * (u + g))
        nc = max(order + 1, 2)
        scale = rho ** -np.arange(nc)
        gc = (np.fft.fft(g) / nf)[:nc] * scale
        kc = (np.fft.fft(kap) / nf)[:order + 1] * scale[:order + 1]
        H = np.zeros(order + 1, dtype=complex)
        H[1:order] = gc[2:order + 1] if order > 1 else 0.0
        C = np.zeros((order + 1, order + 1), dtype=complex)
        P = kc.copy()
        for l in range(order + 1):
            C[:, l] = (1j**l / math.factorial(l)) * P
            P = np.convolve(P, H)[:order + 1]
        return gc[0], gc[1], C

    def _kernel(self, k, sigma):
        """Toeplitz data of the lattice: K at the offsets (nk, 2n-1), and the split-off resonant modes.

        Modes with |q| < q_a are summed exactly for each k; beyond, the k-independent series
        of :meth:`_tail_series` (|u| <= 1/8 of the radius of convergence) gives all k at once.

        Returns
        -------
        K : ndarray, complex, shape (nk, 2n - 1)
            Regular kernel at ``self._X`` (offsets (p + 1/2) d, p = -(n-1) .. n-1).
        resonant : list of (ik, h0, kx0, gamma)
            One entry per split-off (k, mode): the singular part is h0 exp(i kx0 X) / gamma.
        """
        n, d, X = self.n_panels, self._d, self._X
        nk = k.size
        K = np.zeros((nk, X.size), dtype=complex)
        pos = X > 0
        K[:, pos] += self._wake(k, sigma)[:, None] * np.exp(-1j * np.outer(k, X[pos]))
        # the two sides by distance: X = +(j + 1/2) d (j = 0..n-1), X = -(j + 1/2) d (j = 0..n-2)
        side_K = {1.0: np.zeros((nk, n), dtype=complex), -1.0: np.zeros((nk, n - 1), dtype=complex)}
        N = self._n_modes()
        m = np.arange(-N, N + 1)
        m = m[np.argsort(np.abs(m + sigma / _TWO_PI), kind="stable")]  # by |q|: slowest decay first
        q_all = (sigma + _TWO_PI * m) / self._t
        budget = self._decay_budget()
        rho = self._series_radius()
        kmax = float(k.max())
        q_a = max(8.0 * kmax / rho, 1.5 * _TWO_PI / self._t) if self._series else np.inf
        head = np.abs(q_all) < q_a
        resonant = self._exact_modes(k, sigma, m[head], side_K, budget)
        if not head.all():
            self._series_modes(k, sigma, q_a, side_K, budget)
        K[:, n - 1:] += side_K[1.0]
        K[:, :n - 1] += side_K[-1.0][:, ::-1]
        for ik, h0, kx0, g, reg in resonant:
            K[ik] += reg
        if not np.all(np.isfinite(K)):
            raise FloatingPointError(f"non-finite cascade kernel at sigma = {sigma!r}")
        return K, [r[:4] for r in resonant]

    def _exact_modes(self, k, sigma, m, side_K, budget):
        """Add the modes m (sorted by |q|), exact for each k, to side_K; return the split-off ones."""
        d, X = self._d, self._X
        B = math.sqrt(self._B2)
        resonant = []
        start, size = 0, 8
        while start < m.size:
            mb = m[start:start + size]
            q, om, D, gamma = self._mode_data(k, sigma, mb)
            plane = (mb == 0) if sigma == 0.0 else np.zeros(mb.size, dtype=bool)
            # near cut-on: gamma small against the mode spacing and against B|q| (then |omega| is
            # bounded away from 0 and the singular part h0/gamma is well defined)
            ag = np.abs(gamma)
            near = (ag * self._t < self.resonance_width) & (ag < 0.5 * B * np.abs(q)[None, :]) & ~plane[None, :]
            for sign, acc in side_K.items():
                kap, kx = self._plus_minus(k, q, om, gamma, sign)
                if plane.any():
                    kap[:, plane], kx[:, plane] = (v[:, None] for v in self._plane_wave(k, sign))
                kap = np.where(near, 0.0, kap)
                kx = np.where(near, 0.0, kx)
                rate = np.where(near, np.inf, np.abs(kx.imag)).min()
                J = acc.shape[1] if rate == 0 else min(acc.shape[1], int(budget / (rate * d) + 1.5))
                if J > 0:  # exp(i kx X) at |X| = (j + 1/2) d: the half step goes with kappa
                    amp = kap * np.exp(0.5j * sign * d * kx)
                    acc[:, :J] += (amp[:, None, :] @ _powers(np.exp(1j * sign * d * kx), J))[:, 0]
            for ik, jm in zip(*np.nonzero(near)):
                h0, kx0, reg = self._resonant_split(k[ik], q[jm], om[ik, jm], gamma[ik, jm], X)
                resonant.append((ik, h0, kx0, gamma[ik, jm], reg))
            start, size = start + size, 2 * size
        return resonant

    def _series_modes(self, k, sigma, q_a, side_K, budget):
        r"""Add every mode with |q| >= q_a, for all k at once, by the series in u = k/q.

        Per branch (sign of q, side of X) the modes are :math:`|q| = \Delta(n + a)`,
        :math:`\Delta = 2\pi/t`, n >= 0, 1/2 <= a < 3/2, and the tail n >= n_0 (|q| >= q_a)
        contributes :math:`e^{ikg_1X}\sum_{j,l} C_{jl} k^j (kX)^l S_j(X)` with
        :math:`S_j = \sum_{n \ge n_0} q_n^{-j} e^{iq_n g_0 X}` (:meth:`_tail_series`). For the low
        orders :math:`S_j = (\pm\Delta)^{-j} e^{\pm i\Delta a g_0 X}[\Phi(z, j, a) -
        \sum_{n < n_0} z^n (n + a)^{-j}]`, :math:`z = e^{\pm i\Delta g_0 X}`, with the Lerch
        transcendent in closed form (:func:`_lerch`): the infinite sum of the slowly decaying
        modes (the 1/X and log X singularities of the kernel) costs no mode sum. The high
        orders, whose sums converge like :math:`n^{1-j}`, are summed directly.
        """
        d, c, B2, t = self._d, self._c, self._B2, self._t
        beta = math.sqrt(self._b2)
        kmax = float(k.max())
        Dl = _TWO_PI / t
        v = sigma / _TWO_PI
        u_max = kmax / q_a
        ratio = u_max / (0.5 * self._series_radius())  # <= 1/4: the series converge like ratio^j
        order = 0 if u_max == 0 else max(1, int(math.ceil(math.log(self.tol) / math.log(ratio))))
        jj = np.arange(order + 1)
        eps = np.finfo(float).eps
        for sign, acc in side_K.items():
            nx = acc.shape[1]
            Xs = sign * (np.arange(nx) + 0.5) * d
            y = np.outer(k, Xs)
            for sq in (1.0, -1.0):
                a = v if sq > 0 else 1.0 - v
                if a < 0.5:
                    a += 1.0  # the mode below is head (|q| < 1.5 Delta <= q_a)
                n0 = max(0, int(math.ceil(q_a / Dl - a - 1e-12)))
                g0, g1, C = self._tail_series(sq, sign, order)
                size = np.abs(C) @ (2.0 * kmax) ** jj  # bound of sum_l |C_jl| (kX)^l, per j
                # low orders by the Lerch transcendent while its rounding (sum ~ (2 kmax/Delta)^j) is harmless
                low = eps * size * (2.0 * kmax / Dl) ** jj <= 0.1 * self.tol  # the kernel is >~ 0.1
                low[0] = True
                j_lerch = int(np.flatnonzero(~low)[0]) - 1 if not low.all() else order
                S = np.zeros((order + 1, nx), dtype=complex)
                z = np.exp(1j * sq * Dl * g0 * Xs)
                ph = np.exp(1j * sq * Dl * a * g0 * Xs)
                head = np.arange(n0)
                zh = z[None, :] ** head[:, None] if n0 else None
                Phi = _lerch(z, j_lerch, a)
                for j in range(j_lerch + 1):
                    Sj = Phi[j] - ((head + a) ** -float(j)) @ zh if n0 else Phi[j]
                    S[j] = (sq * Dl) ** -float(j) * ph * Sj
                if j_lerch < order:
                    # orders above: direct sums over n0 <= n < N_j, N_j from sum_n>=N n^-j < tol
                    rem = size[j_lerch + 1:] * (kmax / Dl) ** jj[j_lerch + 1:]
                    N_hi = int(max((rem / (self.tol * (jj[j_lerch + 1:] - 1))) ** (1.0 / (jj[j_lerch + 1:] - 1))))
                    N_hi = min(max(N_hi, n0 + 1), self._n_modes() + 2)
                    log.debug("series: order %d, Lerch to %d, direct to %d modes (n0 %d)", order, j_lerch, N_hi, n0)
                    n = np.arange(n0, N_hi)
                    qn = sq * Dl * (n + a)
                    start, bs = 0, 8
                    hi = jj[j_lerch + 1:]
                    while start < n.size:
                        qb = qn[start:start + bs]
                        rate = c * beta * abs(qb[0]) / B2
                        J = min(nx, int(budget / (rate * d) + 0.5))
                        if J == 0:
                            break
                        w = qb * g0 * sign * d
                        amp = np.abs(qb)[None, :] ** -hi[:, None].astype(float) * np.sign(qb)[None, :] ** hi[:, None]
                        amp = amp * np.exp(0.5j * w)[None, :]
                        S[j_lerch + 1:, :J] += amp @ _powers(np.exp(1j * w), J)
                        start, bs = start + bs, 2 * bs
                # sum_j,l C_jl k^j (kX)^l S_j(X), times e^{i k g1 X}
                kj = k[:, None] ** jj[None, :]
                tot = np.zeros((k.size, nx), dtype=complex)
                for l in range(order, -1, -1):  # Horner in y = kX
                    tot = tot * y + (kj * C[None, :, l]) @ S
                acc += np.exp(1j * g1 * y) * tot

    def _resonant_split(self, k, q, om, gamma, X):
        r"""Mode term = h0 e^{i kx0 X}/gamma + regular part (returned at the offsets X).

        With :math:`F(g, X) = h(g) e^{-c g X / B^2}`, :math:`h(g) = -i k_y(g)^2 / (2 t \Omega(g))`
        (Eq. 3-4 with gamma -> g), the term is :math:`e^{ik_x^0 X} F(\pm\gamma, X)/\gamma` for
        :math:`X \gtrless 0`; the regular part is :math:`\pm e^{ik_x^0 X}[F(\pm\gamma) - F(0)]/\gamma`,
        by a third-order Taylor series in g where the difference would cancel.
        """
        M, c, s, B2, t = self.mach, self._c, self._s, self._B2, self._t
        ky0 = c * q - s * M * M * c * om / B2
        kx0 = (q * s + k * M * M * c * c) / B2
        a1 = -1j * s / B2  # k_y(g) = ky0 + a1 g
        pre = -1j * B2 / (2.0 * t)

        def h(g):
            return pre * (ky0 + a1 * g) ** 2 / (om + 1j * c * g)

        h0 = h(0.0)
        sgn = np.where(X > 0, 1.0, -1.0)
        g = sgn * gamma
        if abs(gamma) > 1e-4 * abs(om):
            Q = (h(g) * np.exp(-c * g * X / B2) - h0) / g
        else:
            # Taylor coefficients of h(g) = pre (ky0 + a1 g)^2 / (om (1 + i c g / om)) and of exp(-c X g / B2)
            r = -1j * c / om
            num = np.array([ky0**2, 2 * ky0 * a1, a1**2, 0.0])
            geo = np.array([1.0, r, r**2, r**3])
            hc = pre / om * np.array([sum(num[i] * geo[j - i] for i in range(j + 1)) for j in range(4)])
            e = -c * X / B2
            ec = np.stack([np.ones_like(X), e, e**2 / 2, e**3 / 6])
            Fc = [sum(hc[i] * ec[j - i] for i in range(j + 1)) for j in range(4)]
            Q = Fc[1] + Fc[2] * g + Fc[3] * g**2
        return h0, kx0, sgn * np.exp(1j * kx0 * X) * Q

    # ------------------------------------------------------------------ public
    def loads(self, k, sigma, pitch_axis=0.0):
        """Lumped lifts per unit plunge h/b and pitch, in units of rho U^2 b (this lattice, not extrapolated).

        Parameters
        ----------
        k : array_like, shape (nk,)
        sigma : float
        pitch_axis : float

        Returns
        -------
        ndarray, complex, shape (nk, 2, n_panels)
            ``[:, 0]`` for unit h/b, ``[:, 1]`` for unit pitch, at :attr:`x_load`.
        """
        k = check_reduced_frequencies(k)
        sig = float(reduce_phase_angle(sigma))
        a = _check_axis(pitch_axis)
        return self._loads(k, sig, a)

    def _loads(self, k, sig, a):
        n = self.n_panels
        xc, xl = self.x_colloc, self.x_load
        K, resonant = self._kernel(k, sig)
        by_k = {}
        for ik, h0, kx0, g in resonant:
            by_k.setdefault(ik, []).append((h0, kx0, g))
        nres = max((len(v) for v in by_k.values()), default=0)
        # right-hand sides [1, x] and the resonant modes' columns e^{i kx0 x} (zero where unused)
        rhs = np.zeros((k.size, n, 2 + nres), dtype=complex)
        rhs[:, :, 0] = 1.0
        rhs[:, :, 1] = xc
        for j, res in by_k.items():
            for r, (_, kx0, _) in enumerate(res):
                rhs[j, :, 2 + r] = np.exp(1j * kx0 * xc)
        sol = np.empty_like(rhs)
        for j in range(k.size):
            cols = 2 + len(by_k.get(j, ()))
            sol[j, :, :cols] = _solve_toeplitz((K[j, n - 1:], K[j, n - 1::-1]), rhs[j, :, :cols])
        s1, sx = sol[:, :, 0], sol[:, :, 1]
        ik = 1j * k[:, None]
        out = np.stack([ik * s1, -(1.0 - ik * a) * s1 - ik * sx], axis=1)  # (nk, 2, n)
        for j, res in by_k.items():
            # Woodbury: (K + U diag(1/g) V^T)^-1 b = y - Z (diag(g) + V^T Z)^-1 V^T y
            Z = sol[j, :, 2:2 + len(res)]
            V = np.column_stack([h0 * np.exp(-1j * kx0 * xl) for h0, kx0, _ in res])
            G = np.diag([g for _, _, g in res]) + V.T @ Z
            y = out[j].T
            out[j] = (y - Z @ np.linalg.solve(G, V.T @ y)).T
        return out

    def coefficients(self, k, sigma, pitch_axis=0.0):
        r"""Lift and moment coefficients per unit motion, shape (nk, nsig, 2, 2).

        Parameters
        ----------
        k : array_like, shape (nk,)
            Reduced frequencies omega b / U >= 0 (k = 0: the limit k -> 0+).
        sigma : array_like, shape (nsig,)
            Inter-blade phase angles, rad.
        pitch_axis : float, optional
            Semichords behind mid-chord.

        Returns
        -------
        ndarray, complex, shape (nk, nsig, 2, 2)
            ``[[C_Lh, C_Lalpha], [C_Mh, C_Malpha]]``, as :meth:`FlatPlateCascade.coefficients
            <flutter.aero.cascade.FlatPlateCascade.coefficients>`.
        """
        k = check_reduced_frequencies(k)
        sig = np.atleast_1d(reduce_phase_angle(sigma))
        if sig.ndim != 1:
            raise ValueError(f"sigma must be a scalar or 1-D array, got shape {sig.shape}")
        a = _check_axis(pitch_axis)
        out = self._coefficients(k, sig, a)
        if self._coarse is not None:
            out = 2.0 * out - self._coarse._coefficients(k, sig, a)
        return out

    def _coefficients(self, k, sig, a):
        w = np.vstack([np.ones(self.n_panels), -0.5 * (self.x_load - a)])  # (2, n): lift, moment
        out = np.empty((k.size, sig.size, 2, 2), dtype=complex)
        for j, s in enumerate(sig):
            G = self._loads(k, float(s), a)  # (nk, 2 motions, n)
            out[:, j] = np.einsum("ml,kql->kmq", w, G)
        return out

    def table(self, k, sigma, pitch_axis=0.0):
        """Coefficients with the acoustic-resonance data of the grid (:class:`CascadeTable`)."""
        k = check_reduced_frequencies(k)
        sig_in = np.atleast_1d(np.asarray(sigma, dtype=float))
        C = self.coefficients(k, sig_in, pitch_axis)
        N = self._n_cut_on_bound(k)
        n_cut = np.zeros((k.size, sig_in.size), dtype=int)
        cut_k = []
        for j, s in enumerate(sig_in):
            modes = self.duct_modes(k, s, np.arange(-N, N + 1))
            n_cut[:, j] = modes.cut_on.sum(axis=1)
            kc = modes.k_cut_on[np.isfinite(modes.k_cut_on) & (modes.k_cut_on <= k.max())]
            cut_k.append(np.sort(kc))
        return CascadeTable(k=k, sigma=sig_in, C=C, mach=self.mach, gap_chord=self.gap_chord, stagger=self.stagger,
                            pitch_axis=float(pitch_axis), n_cut_on=n_cut,
                            resonant_sigma=self.resonant_phase_angles(k), cut_on_k=cut_k)

    def _n_cut_on_bound(self, k):
        """|m| bound of the modes that can be cut on at k <= max(k) (the cut-on band of q)."""
        M = self.mach
        if M == 0:
            return 1
        qmax = M * k.max() * (M * abs(self._s) + math.sqrt(self._B2)) / self._b2
        return int(math.ceil(qmax * self._t / _TWO_PI)) + 1


def compressible_cascade_coefficients(k, sigma, gap_chord, stagger, mach, pitch_axis=0.0, *, n_panels=200,
                                      **options):
    """Lift and moment coefficients of the compressible flat-plate cascade (one call).

    Parameters are those of :class:`CompressibleCascade` and :meth:`CompressibleCascade.coefficients`.

    Returns
    -------
    ndarray, complex, shape (nk, nsig, 2, 2)

    Examples
    --------
    >>> import numpy as np
    >>> C0 = compressible_cascade_coefficients(0.0, 1.0, 1.0, 0.0, mach=0.0, n_panels=40)
    >>> C5 = compressible_cascade_coefficients(0.0, 1.0, 1.0, 0.0, mach=0.5, n_panels=40)
    >>> bool(C5[0, 0, 0, 1].real > C0[0, 0, 0, 1].real)    # compressibility raises the lift slope
    True
    """
    return CompressibleCascade(gap_chord, stagger, mach, n_panels=n_panels, **options).coefficients(k, sigma, pitch_axis)
