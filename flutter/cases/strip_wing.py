r"""A uniform cantilever wing with bending and torsion modes and Theodorsen strip aerodynamics.

The structure is a straight uniform beam of semi-span L clamped at the root, with bending
stiffness EI, torsional stiffness GJ, mass m and pitch inertia :math:`I_\theta = m b^2 r^2`
per unit span about the elastic axis, and the centre of mass :math:`x_\theta` semichords
behind it. The generalized coordinates are the amplitudes of n_b clamped-free bending
eigenfunctions :math:`\phi_n` (plunge h, positive down, metres) and of n_t clamped-free
torsion eigenfunctions :math:`\psi_n = \sqrt2 \sin((2n-1)\pi\eta/2)` (radians),
:math:`\eta = y/L`, both normalised to :math:`\int_0^1 f^2 d\eta = 1`:

.. math::
    K = \operatorname{diag}\Big(\frac{EI \beta_n^4}{L^3}\Big) \oplus
        \operatorname{diag}\Big(\frac{GJ}{L}\big(\tfrac{(2n-1)\pi}{2}\big)^2\Big), \quad
    M = L\begin{bmatrix} m I & m b x_\theta \Pi \\ m b x_\theta \Pi^T & I_\theta I \end{bmatrix},
    \quad \Pi_{ij} = \int_0^1 \phi_i \psi_j\, d\eta,

with :math:`\cos\beta_n\cosh\beta_n = -1`. The aerodynamics is Theodorsen's section theory
on strips (no tip loss): with :math:`T(y)` mapping q to the section coordinates
:math:`[h/b, \theta]`,

.. math:: A(s) = \int_0^L T(y)^T\, 2\pi b^2 \hat A(s)\, T(y)\, dy

(:func:`flutter.aero.theodorsen.section_matrix`), integrated by Gauss-Legendre strips.
The tables' reference length is the semichord b (k = omega b / V).

The defaults are the Goland wing (Goland 1945): L = 6.096 m, chord 1.8288 m, elastic axis
at 33 % chord, centre of mass at 43 % chord, m = 35.71 kg/m, I_theta = 8.64 kg m,
EI = 9.77e6 N m^2, GJ = 0.987e6 N m^2, sea-level air. Its strip-theory flutter speed is
about 137 m/s at about 70 rad/s (a classical benchmark).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from rfa import GAFTable
from rfa.checks import integer

from .._system import AeroelasticSystem
from ..aero.theodorsen import section_matrix, theodorsen

__all__ = ["StripWing", "strip_wing", "bending_roots"]


def bending_roots(n):
    r"""The first n roots :math:`\beta_n` of :math:`\cos\beta\cosh\beta = -1` (clamped-free beam)."""
    f = lambda b: np.cos(b) + 1.0 / np.cosh(b)  # same roots, no overflow
    return np.array([brentq(f, (j - 1) * np.pi, j * np.pi, xtol=1e-14, rtol=1e-15) for j in range(1, n + 1)])


def _bending_shapes(beta, eta):
    r"""Clamped-free eigenfunctions :math:`\phi_n(\eta)`, shape (n_b, n_eta), in a cancellation-free form.

    :math:`\phi = \cosh x - \cos x - \sigma(\sinh x - \sin x)` with
    :math:`\sigma = (\cosh\beta + \cos\beta)/(\sinh\beta + \sin\beta)`, written with
    :math:`\cosh x - \sigma\sinh x = \tfrac12[(1-\sigma)e^x + (1+\sigma)e^{-x}]` and
    :math:`1 - \sigma = (\sin\beta - \cos\beta - e^{-\beta})/(\sinh\beta + \sin\beta)`.
    """
    b = beta[:, None]
    x = b * eta[None, :]
    den = np.sinh(b) + np.sin(b)
    one_minus = (np.sin(b) - np.cos(b) - np.exp(-b)) / den
    sigma = 1.0 - one_minus
    hyper = 0.5 * (one_minus * np.exp(x) + (1.0 + sigma) * np.exp(-x))
    return hyper - np.cos(x) + sigma * np.sin(x)


def _torsion_shapes(n, eta):
    """sqrt(2) sin((2j-1) pi eta / 2), shape (n_t, n_eta)."""
    lam = (2 * np.arange(1, n + 1) - 1) * np.pi / 2
    return np.sqrt(2.0) * np.sin(lam[:, None] * eta[None, :])


class StripWing:
    """A built-in case: cantilever wing structure and its strip-theory GAF tables.

    Build it with :func:`strip_wing`.

    Attributes
    ----------
    system : flutter.AeroelasticSystem
        Generalized K, M (no structural damping) of the n_b + n_t modes.
    params : dict
    labels : tuple of str
        ("w1", ..., "t1", ...): bending then torsion coordinates.
    beta : ndarray, shape (n_b,)
        Bending roots.
    """

    def __init__(self, semi_span, semichord, a, x_theta, mass, inertia, EI, GJ, n_bending, n_torsion,
                 density, n_strips):
        positive = dict(semi_span=semi_span, semichord=semichord, mass=mass, inertia=inertia, EI=EI, GJ=GJ,
                        density=density)
        for name, value in positive.items():
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        for name, value in (("a", a), ("x_theta", x_theta)):
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        for name, value, low in (("n_bending", n_bending, 0), ("n_torsion", n_torsion, 0), ("n_strips", n_strips, 8)):
            integer(name, value, low)
        if n_bending + n_torsion == 0:
            raise ValueError("n_bending + n_torsion must be >= 1")
        b, L = float(semichord), float(semi_span)
        r2 = inertia / (mass * b**2)
        if r2 <= x_theta**2:
            raise ValueError(f"inertia = {inertia:g} is below m (x_theta b)^2 = {mass * (x_theta * b)**2:g}: "
                             "the section mass matrix would not be positive definite")
        self.params = dict(semi_span=L, semichord=b, a=float(a), x_theta=float(x_theta), mass=float(mass),
                           inertia=float(inertia), EI=float(EI), GJ=float(GJ), n_bending=int(n_bending),
                           n_torsion=int(n_torsion), density=float(density), n_strips=int(n_strips))
        self.beta = bending_roots(n_bending)
        lam = (2 * np.arange(1, n_torsion + 1) - 1) * np.pi / 2
        eta, w = np.polynomial.legendre.leggauss(n_strips)
        self.eta, self.strip_weights = 0.5 * (eta + 1.0), 0.5 * w * L  # strip centres (y/L), widths (m)
        phi = _bending_shapes(self.beta, self.eta)
        psi = _torsion_shapes(n_torsion, self.eta)
        nb, nt = n_bending, n_torsion
        n = nb + nt
        # section coordinates [h/b, theta] per unit generalized coordinate: T (2, n, n_strips)
        T = np.zeros((2, n, self.eta.size))
        T[0, :nb] = phi / b
        T[1, nb:] = psi
        self._T = T
        M_sec = mass * b**2 * np.array([[1.0, x_theta], [x_theta, r2]])
        G = np.einsum("ais,bjs,s->abij", T, T, self.strip_weights)  # (2, 2, n, n)
        M = np.einsum("ab,abij->ij", M_sec, G)
        K = np.diag(np.concatenate([EI * self.beta**4 / L**3, GJ * lam**2 / L]))
        self._G = G
        self.labels = tuple(f"w{j + 1}" for j in range(nb)) + tuple(f"t{j + 1}" for j in range(nt))
        self.system = AeroelasticSystem(K, 0.5 * (M + M.T), reference_length=b, density=density, labels=self.labels)

    n_modes = property(lambda self: self.system.n_modes)

    def __repr__(self):
        p = self.params
        return (f"StripWing(n_bending={p['n_bending']}, n_torsion={p['n_torsion']}, semi_span={p['semi_span']:g}, "
                f"semichord={p['semichord']:g})")

    def _aero(self, s, C):
        hat = 2.0 * np.pi * self.params["semichord"] ** 2 * section_matrix(s, self.params["a"], C=C)  # (n, 2, 2)
        return np.einsum("nab,abij->nij", hat, self._G)

    def aero_matrix(self, s):
        """Exact strip-theory A(s) at complex s = p b / V (generalized Theodorsen), shape (n, m, m)."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        return self._aero(s, None)

    def gaf(self, k=None):
        """GAF table A(ik) of the strip model.

        Parameters
        ----------
        k : array_like, shape (nk,), optional
            Reduced frequencies (k = omega b / V), increasing, >= 0. Default 51 values:
            0 and 50 log-spaced from 0.02 to 5.

        Returns
        -------
        rfa.GAFTable
        """
        k = np.r_[0.0, np.geomspace(0.02, 5.0, 50)] if k is None else np.asarray(k, dtype=float)
        if k.ndim != 1 or k.size == 0:
            raise ValueError(f"k must be a non-empty 1-D array, got shape {k.shape}")
        if np.any(~np.isfinite(k)) or np.any(k < 0):
            raise ValueError("k must be finite and >= 0")
        A = self._aero(1j * k, theodorsen(k))
        return GAFTable(k, A, reference_length=self.params["semichord"], labels=self.labels,
                        meta={"source": "strip-theory cantilever wing (Theodorsen strips)", **self.params})


def strip_wing(semi_span=6.096, chord=1.8288, elastic_axis=0.33, mass_axis=0.43, mass=35.71, inertia=8.64,
               EI=9.77e6, GJ=0.987e6, n_bending=6, n_torsion=6, density=1.225, n_strips=40):
    """Build a uniform cantilever wing with Theodorsen strip aerodynamics (defaults: Goland wing, 12 modes).

    Parameters
    ----------
    semi_span : float
        L, m.
    chord : float
        Chord, m (the tables use the semichord b = chord / 2).
    elastic_axis, mass_axis : float
        Chordwise positions of the elastic axis and of the centre of mass, fractions of
        the chord from the leading edge.
    mass : float
        Mass per unit span, kg/m.
    inertia : float
        Pitch inertia per unit span about the elastic axis, kg m.
    EI, GJ : float
        Bending and torsional stiffness, N m^2.
    n_bending, n_torsion : int
        Number of bending and torsion modes (default 6 + 6 = 12).
    density : float
        Air density, kg/m^3.
    n_strips : int
        Gauss-Legendre strips along the span (>= 8).

    Returns
    -------
    StripWing

    Examples
    --------
    >>> from flutter.cases import strip_wing
    >>> wing = strip_wing(n_bending=2, n_torsion=1)
    >>> wing.gaf([0.0, 0.5]).A.shape
    (2, 3, 3)
    """
    b = 0.5 * chord
    a = (elastic_axis - 0.5) * chord / b
    x_theta = (mass_axis - elastic_axis) * chord / b
    return StripWing(semi_span, b, a, x_theta, mass, inertia, EI, GJ, n_bending, n_torsion, density, n_strips)
