r"""A built-in wing on the doublet lattice method: beam normal modes and DLM tables like a Nastran run's.

Structure
---------
A straight uniform wing of semi-span L and chord c (a half model: flight symmetric about the
root plane), beam properties per unit span as in :mod:`flutter.cases.strip_wing` (mass m,
pitch inertia :math:`I_\theta` about the elastic axis at :math:`x_{ea}`, centre of mass
:math:`d` aft of it, bending and torsional stiffness EI, GJ). z is up, x downstream, the
root leading edge at the origin; a point of the wing moves along z by

.. math:: z(x, y) = h(y) - (x - x_{ea})\,\theta(y)

(plunge h up, pitch :math:`\theta` nose up). The Ritz basis is n_b clamped-free bending
functions and n_t torsion functions of :mod:`flutter.cases.strip_wing` (``n_ritz`` of each;
:math:`K = \mathrm{diag}(EI\beta_n^4/L^3) \oplus \mathrm{diag}(GJ\lambda_n^2/L)`, section
mass :math:`\begin{bmatrix} m & -m d \\ -m d & I_\theta\end{bmatrix}` on (h, theta)).

- ``free_free=True`` adds the rigid plunge (z = 1) and the rigid pitch about the centre of
  mass of the whole half model (:math:`z = -(x - x_{cg})`) with zero stiffness, and half a
  fuselage: a point mass with pitch inertia at the root, at ``fuselage_x`` (chord fraction),
  so that the rigid pitch is statically stable (centre of mass ahead of the wing's
  aerodynamic centre). With a symmetric root (zero bending slope and free plunge and pitch
  at y = 0) the basis {1, clamped-free functions} is complete.
- ``n_inplane`` in-plane (chordwise) bending modes of stiffness ``EI_inplane`` (clamped-free,
  uncoupled from the vertical motion): they do not move the surface along its normal, so
  their rows and columns of A are exactly zero, like the in-plane modes of a real model.

The generalized coordinates are the **normal modes** of the structure, mass-normalised as
Nastran's are: M = I, K = diag(omega_i^2) (exactly 0 for the rigid modes), sorted by
frequency (rigid modes first, in-plane modes where their frequency falls). With SI units
the mode shapes are metres per unit coordinate (sqrt(kg) m), and A has entries from about
1e-4 to 1 m^2, like Nastran's QHH.

Aerodynamics
------------
:mod:`flutter.aero.dlm` (panelaero): ``n_chord`` x ``n_span`` boxes of equal size on the
half wing, solved with its mirror image (symmetric motion), at Mach numbers in [0, 1).
Displacement and slope (:math:`-\theta`) at the three-quarter-chord points, forces at the
quarter-chord points. The tables' reference length is the **semichord** b = c/2 (Nastran's
REFC/2): k = omega b / V. A(0) is the steady vortex lattice.

DLM against strips (Goland wing, cantilever, 6 modes, Mach 0, p-k): unlike strips the DLM
has tip loss (the lift falls to zero at the tip, and the whole span loses lift to the trailing
vortices), so its flutter speed is higher: 155.3 m/s at 11.11 Hz with the default 12 x 20
boxes against 136.9 m/s at 11.14 Hz with Theodorsen strips (+13 %, same frequency). At three
times the span (aspect ratio 20) the difference falls to +5 % (tested). With 4 x 8, 6 x 10,
8 x 12, 10 x 16, 12 x 20, 16 x 30 and 20 x 40 boxes the DLM flutter speed is 149.2, 152.1,
153.4, 154.6, 155.3, 156.2 and 156.7 m/s: the default is within 1 % of the finest mesh.

Presets
-------
:func:`dlm_wing` defaults to the Goland wing (cantilever, 6 normal modes). 
:func:`nastran_like_wing` is the table a Nastran SOL 145 user brings: 10 modes (rigid plunge
and pitch, 6 elastic, 2 in-plane modes with zero rows and columns), 15 reduced frequencies
0.001-10 (:data:`NASTRAN_K`), Mach 0 and 0.5, 12 x 20 boxes. Its p-k flutter point on the
Mach 0.5 table is bending-torsion flutter of the wing at about 170 m/s, 10.9 Hz (sea level:
Mach 0.5 is nearly the matched point), on the Mach 0 table 167 m/s, 11.5 Hz. The rigid
plunge has no frequency and the in-plane modes have exactly zero aerodynamic damping: a
solver must not read either as flutter.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from rfa import GAFTable
from rfa.checks import integer, positive

from .._system import AeroelasticSystem
from ..aero._checks import check_mach
from ..aero.dlm import DoubletLattice, planform
from .strip_wing import _bending_shapes, _torsion_shapes, bending_roots

__all__ = ["DLMWing", "dlm_wing", "nastran_like_wing", "NASTRAN_K", "DEFAULT_K"]

#: Reduced frequencies (k = omega b / V) of a typical Nastran MKAERO1 list: 15 values, 0.001 to 10.
NASTRAN_K = np.array([0.001, 0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.65, 0.8, 1.0, 1.5, 2.0, 5.0, 10.0])

#: Default reduced frequencies of :meth:`DLMWing.gaf`: k = 0, a first k of 0.01, up to 3.
DEFAULT_K = np.array([0.0, 0.01, 0.03, 0.06, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.65, 0.8, 1.0, 1.3, 1.6, 2.0, 3.0])

_NQ = 96  # Gauss points along the span for the Ritz integrals


class DLMWing:
    """A built-in case: beam normal modes of a wing and its doublet lattice GAF tables.

    Build it with :func:`dlm_wing` or :func:`nastran_like_wing`.

    Attributes
    ----------
    system : flutter.AeroelasticSystem
        M = I, K = diag(omega^2) of the kept normal modes, reference length b = c/2.
    frequencies : ndarray, shape (m,)
        Natural frequencies, rad/s (0 for rigid modes).
    labels : tuple of str
        "plunge", "pitch" (rigid), "w1", "w2", ... (wing modes), "ip1", ... (in-plane).
    rigid, uncoupled : ndarray of int
        Indices of the rigid-body modes and of the modes without aerodynamic coupling.
    ritz : ndarray, shape (2 n_ritz, m)
        Coefficients of the modes on the bending then torsion functions of
        :mod:`flutter.cases.strip_wing` (h up; rigid and in-plane parts excluded): the strip
        table of ``strip_wing(n_bending=n_ritz, n_torsion=n_ritz)``, whose bending coordinates
        are h down, projects onto these modes as ``ritz.T @ D @ A @ D @ ritz`` with D = -1 on
        bending, +1 on torsion.
    mesh : flutter.aero.dlm.PanelMesh
        The boxes of the half wing.
    dlm : flutter.aero.dlm.DoubletLattice
    machs : tuple of float
        Mach numbers of :meth:`tables` (the first is the default of :meth:`gaf`).
    default_k : ndarray
        Reduced frequencies of :meth:`gaf` when none are given.
    params : dict
    """

    def __init__(self, semi_span, chord, elastic_axis, mass_axis, mass, inertia, EI, GJ, n_modes, free_free,
                 fuselage_mass, fuselage_inertia, fuselage_x, n_inplane, EI_inplane, density, n_chord, n_span,
                 n_ritz, machs, k, method):
        L, c = positive("semi_span", semi_span), positive("chord", chord)
        m, I_ea = positive("mass", mass), positive("inertia", inertia)
        EI, GJ = positive("EI", EI), positive("GJ", GJ)
        rho = positive("density", density)
        for name, value in (("elastic_axis", elastic_axis), ("mass_axis", mass_axis), ("fuselage_x", fuselage_x)):
            if not np.isfinite(value):
                raise ValueError(f"{name} must be a finite chord fraction, got {value!r}")
        n_ritz = integer("n_ritz", n_ritz, 2)
        n_modes = integer("n_modes", n_modes, 1)
        n_inplane = integer("n_inplane", n_inplane, 0)
        if n_modes > 2 * n_ritz:
            raise ValueError(f"n_modes = {n_modes} exceeds the 2 * n_ritz = {2 * n_ritz} Ritz functions")
        x_ea, d = elastic_axis * c, (mass_axis - elastic_axis) * c
        if I_ea <= m * d**2:
            raise ValueError(f"inertia = {I_ea:g} is below m d^2 = {m * d**2:g} (d the mass-axis offset): "
                             "the section mass matrix would not be positive definite")
        if free_free:
            m_f = positive("fuselage_mass", fuselage_mass)
            I_f = positive("fuselage_inertia", fuselage_inertia)
        else:
            m_f = I_f = 0.0
        if n_inplane:
            EI_ip = positive("EI_inplane", EI_inplane)
        self.machs = tuple(check_mach(M, "the doublet lattice") for M in np.atleast_1d(machs).tolist())
        if not self.machs:
            raise ValueError(f"machs must be one Mach number or more, in [0, 1), got {machs!r}")
        self.default_k = np.asarray(k, dtype=float)
        self.params = dict(semi_span=L, chord=c, elastic_axis=float(elastic_axis), mass_axis=float(mass_axis),
                           mass=m, inertia=I_ea, EI=EI, GJ=GJ, n_modes=n_modes, free_free=bool(free_free),
                           fuselage_mass=m_f, fuselage_inertia=I_f, fuselage_x=float(fuselage_x),
                           n_inplane=n_inplane, EI_inplane=float(EI_inplane) if n_inplane else None, density=rho,
                           n_chord=n_chord, n_span=n_span, n_ritz=n_ritz, method=method)
        self.reference_length = 0.5 * c

        # ---------------------------------------------------------- Ritz basis (vertical motion)
        beta = bending_roots(n_ritz)
        lam = (2 * np.arange(1, n_ritz + 1) - 1) * np.pi / 2
        self._beta, self._n_ritz = beta, n_ritz
        eta, w = np.polynomial.legendre.leggauss(_NQ)
        eta, w = 0.5 * (eta + 1.0), 0.5 * w * L
        Hf, Tf = self._functions(eta)  # (nf, nq): h and theta of each Ritz function
        M_sec = np.array([[m, -m * d], [-m * d, I_ea]])
        F = np.stack([Hf, Tf])  # (2, nf, nq)
        M = np.einsum("ab,aiq,bjq,q->ij", M_sec, F, F, w)
        Kd = np.concatenate([EI * beta**4 / L**3, GJ * lam**2 / L])
        nf = 2 * n_ritz
        if free_free:
            x_f = fuselage_x * c
            self.x_cg = (m * L * (x_ea + d) + m_f * x_f) / (m * L + m_f)
            # rigid functions: plunge (h = 1) and pitch about x_cg (theta = 1, h = x_cg - x_ea), fuselage at y = 0
            R = np.array([[1.0, 0.0], [self.x_cg - x_ea, 1.0]])  # rows: (h, theta) of plunge, pitch
            Fr = np.broadcast_to(R[:, :, None], (2, 2, _NQ)).transpose(1, 0, 2)  # (2 [h, th], 2 funcs, nq)
            M_rr = np.einsum("ab,aiq,bjq,q->ij", M_sec, Fr, Fr, w)
            M_re = np.einsum("ab,aiq,bjq,q->ij", M_sec, Fr, F, w)
            zf = R[:, 0] - (x_f - x_ea) * R[:, 1]  # fuselage plunge at its centre of mass, per rigid function
            M_rr += m_f * np.outer(zf, zf) + I_f * np.outer(R[:, 1], R[:, 1])
            if abs(M_rr[0, 1]) > 1e-9 * np.sqrt(M_rr[0, 0] * M_rr[1, 1]):
                raise RuntimeError("rigid plunge and pitch about the centre of mass are not mass-orthogonal")
            # elastic modes M-orthogonal to the rigid ones: a = -M_rr^-1 M_re e
            G = -np.linalg.solve(M_rr, M_re)
            M_el = M - M_re.T @ np.linalg.solve(M_rr, M_re)
        else:
            self.x_cg = x_ea + d
            G = np.zeros((0, nf))
            M_el = M
        lam2, E = eigh(np.diag(Kd), M_el)
        E = E[:, :n_modes]
        E *= np.sign(E[np.argmax(np.abs(E), axis=0), np.arange(n_modes)])  # largest Ritz coefficient positive
        modes = [("w", np.sqrt(lam2[:n_modes]), np.vstack([G @ E, E]))]  # coefficients on [rigid, functions]
        if free_free:
            C = np.zeros((2 + nf, 2))
            C[0, 0], C[1, 1] = 1.0 / np.sqrt(M_rr[0, 0]), 1.0 / np.sqrt(M_rr[1, 1])
            modes.insert(0, ("rigid", np.zeros(2), C))
        self._R = R if free_free else np.zeros((0, 2))
        # in-plane modes: clamped-free bending in x, exact normal modes of the uniform beam
        ip_beta = bending_roots(n_inplane) if n_inplane else np.zeros(0)
        ip_omega = ip_beta**2 * np.sqrt(EI_ip / (m * L**4)) if n_inplane else np.zeros(0)
        self._ip_beta, self._ip_scale = ip_beta, 1.0 / np.sqrt(m * L)

        # ---------------------------------------------------------- kept modes, sorted by frequency
        nr = 2 if free_free else 0
        entries = []  # (omega, label, kind, coefficient vector or in-plane index)
        for kind, omega, coef in modes:
            for i in range(omega.size):
                label = ("plunge", "pitch")[i] if kind == "rigid" else f"w{i + 1}"
                entries.append((omega[i], label, kind, coef[:, i]))
        for i, om in enumerate(ip_omega):
            entries.append((om, f"ip{i + 1}", "inplane", i))
        entries.sort(key=lambda e: (e[2] != "rigid", e[0]))
        self.frequencies = np.array([e[0] for e in entries])
        self.labels = tuple(e[1] for e in entries)
        self.kinds = tuple(e[2] for e in entries)
        nm = len(entries)
        self._coef = np.zeros((nr + nf, nm))  # vertical coefficients on [rigid functions, Ritz functions]
        for j, e in enumerate(entries):
            if e[2] != "inplane":
                self._coef[:, j] = e[3]
        self._ip_index = {j: e[3] for j, e in enumerate(entries) if e[2] == "inplane"}
        self.rigid = np.array([j for j, e in enumerate(entries) if e[2] == "rigid"], dtype=int)
        self.uncoupled = np.array(sorted(self._ip_index), dtype=int)
        self.ritz = self._coef[nr:].copy()
        K = np.diag(self.frequencies**2)
        K[self.rigid, self.rigid] = 0.0
        self.system = AeroelasticSystem(K, np.eye(nm), reference_length=self.reference_length, density=rho,
                                        labels=self.labels)

        # ---------------------------------------------------------- aerodynamic boxes and mode shapes there
        self.mesh = planform(L, c, n_chord=n_chord, n_span=n_span)
        self.dlm = DoubletLattice(self.mesh, symmetry="symmetric", method=method)
        self._x_ea = x_ea
        self._tables = {}

    n_modes = property(lambda self: self.system.n_modes)

    def __repr__(self):
        p = self.params
        return (f"DLMWing(n_modes={self.n_modes}, free_free={p['free_free']}, n_inplane={p['n_inplane']}, "
                f"semi_span={p['semi_span']:g}, chord={p['chord']:g}, n_panels={self.mesh.n_panels})")

    def _functions(self, eta):
        """(h, theta) of the Ritz functions (bending then torsion) at eta = y / L: two arrays (2 n_ritz, n_eta)."""
        n = self._n_ritz
        phi = _bending_shapes(self._beta, eta)
        psi = _torsion_shapes(n, eta)
        H = np.concatenate([phi, np.zeros_like(psi)])
        T = np.concatenate([np.zeros_like(phi), psi])
        return H, T

    def shapes(self, y):
        """Plunge h (m, up) and pitch theta (rad, nose up) of the modes at the elastic axis.

        Parameters
        ----------
        y : array_like, shape (ny,)
            Spanwise stations, 0 <= y <= L.

        Returns
        -------
        h, theta : ndarray, shape (ny, m)
            Zero for the in-plane modes (their in-plane motion is :meth:`inplane_shapes`).
        """
        y = np.atleast_1d(np.asarray(y, dtype=float))
        L = self.params["semi_span"]
        if np.any(y < -1e-12 * L) or np.any(y > L * (1 + 1e-12)):
            raise ValueError(f"y must lie on the semi-span [0, {L:g}]")
        Hf, Tf = self._functions(y / L)
        nr = self._R.shape[0]
        Hr = np.repeat(self._R[:, 0:1], y.size, axis=1)
        Tr = np.repeat(self._R[:, 1:2], y.size, axis=1)
        H = np.vstack([Hr, Hf]).T @ self._coef
        T = np.vstack([Tr, Tf]).T @ self._coef
        assert nr + Hf.shape[0] == self._coef.shape[0]
        return H, T

    def inplane_shapes(self, y):
        """Chordwise (x) displacement of the modes at stations y, shape (ny, m) (zero but for in-plane modes)."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        U = np.zeros((y.size, self.n_modes))
        if self._ip_index:
            phi = _bending_shapes(self._ip_beta, y / self.params["semi_span"])
            for j, i in self._ip_index.items():
                U[:, j] = self._ip_scale * phi[i]
        return U

    def panel_modes(self):
        """Mode shapes at the boxes: (displacement at j, slope at j, displacement at l), each (n_panels, m)."""
        mesh = self.mesh
        hj, tj = self.shapes(mesh.point_j[:, 1])
        hl, tl = self.shapes(mesh.point_l[:, 1])
        zj = hj - (mesh.point_j[:, 0:1] - self._x_ea) * tj
        zl = hl - (mesh.point_l[:, 0:1] - self._x_ea) * tl
        return zj, -tj, zl

    def gaf(self, k=None, mach=None):
        """DLM GAF table at one Mach number (k = omega b / V, b = c/2).

        Parameters
        ----------
        k : array_like, shape (nk,), optional
            Reduced frequencies, increasing, >= 0; default :attr:`default_k`.
        mach : float, optional
            Default: the first of :attr:`machs`.

        Returns
        -------
        rfa.GAFTable
            Shape (nk, m, m); rows and columns of the in-plane modes are exactly zero.
            Tables already computed are kept (same k and Mach: no new DLM solve).
        """
        k = self.default_k if k is None else np.asarray(k, dtype=float)
        mach = self.machs[0] if mach is None else float(mach)
        key = (tuple(np.atleast_1d(k).tolist()), mach)
        if key not in self._tables:
            zj, sj, zl = self.panel_modes()
            self._tables[key] = self.dlm.gaf(
                k, mach, displacement=zj, slope=sj, force_displacement=zl, reference_length=self.reference_length,
                labels=self.labels,
                meta={"source": "flutter.cases.dlm_wing (panelaero DLM, beam normal modes)", "case": self.params,
                      "rigid": self.rigid.tolist(), "uncoupled": self.uncoupled.tolist(),
                      "frequencies_rad_s": self.frequencies.tolist()})
        tab = self._tables[key]
        return GAFTable(tab.k.copy(), tab.A.copy(), reference_length=tab.reference_length, labels=tab.labels,
                        meta=dict(tab.meta))

    def tables(self, k=None, machs=None):
        """{Mach: GAFTable} for each Mach number (default :attr:`machs`), like a Nastran run's QHH list."""
        machs = self.machs if machs is None else tuple(float(M) for M in np.atleast_1d(machs))
        return {M: self.gaf(k, M) for M in machs}


def dlm_wing(semi_span=6.096, chord=1.8288, elastic_axis=0.33, mass_axis=0.43, mass=35.71, inertia=8.64,
             EI=9.77e6, GJ=0.987e6, *, n_modes=6, free_free=False, fuselage_mass=None, fuselage_inertia=None,
             fuselage_x=0.1, n_inplane=0, EI_inplane=None, density=1.225, n_chord=12, n_span=20, n_ritz=10,
             machs=(0.0,), k=None, method="parabolic"):
    """Build a uniform wing with beam normal modes and doublet lattice tables (defaults: Goland wing, cantilever).

    Parameters
    ----------
    semi_span, chord : float
        L and c, m.
    elastic_axis, mass_axis : float
        Chord fractions from the leading edge.
    mass, inertia : float
        Per unit span: kg/m, and kg m about the elastic axis.
    EI, GJ : float
        Vertical bending and torsional stiffness, N m^2.
    n_modes : int
        Number of (coupled bending-torsion) wing modes kept.
    free_free : bool
        Add the rigid plunge and pitch (zero stiffness) and half a fuselage at the root.
    fuselage_mass, fuselage_inertia : float
        Half fuselage: kg, and kg m^2 pitch inertia about its centre of mass (``free_free`` only).
    fuselage_x : float
        Chord fraction of the fuselage's centre of mass (``free_free`` only; ahead of the
        wing's aerodynamic centre for a statically stable rigid pitch).
    n_inplane : int
        In-plane bending modes (no aerodynamic coupling), of stiffness ``EI_inplane`` (N m^2).
    density : float
        Air density of the system, kg/m^3.
    n_chord, n_span : int or array_like
        DLM boxes on the half wing (:func:`flutter.aero.dlm.planform`).
    n_ritz : int
        Bending and torsion Ritz functions each.
    machs : sequence of float
        Mach numbers of :meth:`DLMWing.tables`; the first is the default of :meth:`DLMWing.gaf`.
    k : array_like, optional
        Default reduced frequencies of :meth:`DLMWing.gaf` (default :data:`DEFAULT_K`).
    method : {"parabolic", "quartic"}
        DLM kernel approximation.

    Returns
    -------
    DLMWing

    Examples
    --------
    >>> from flutter.cases import dlm_wing
    >>> wing = dlm_wing(n_modes=2, n_chord=4, n_span=6)
    >>> wing.labels, [round(float(f), 1) for f in wing.frequencies / (2 * 3.141592653589793)]
    (('w1', 'w2'), [7.7, 15.2])
    >>> wing.gaf([0.0, 0.5]).A.shape
    (2, 2, 2)
    """
    return DLMWing(semi_span, chord, elastic_axis, mass_axis, mass, inertia, EI, GJ, n_modes, free_free,
                   fuselage_mass, fuselage_inertia, fuselage_x, n_inplane, EI_inplane, density, n_chord, n_span,
                   n_ritz, machs, DEFAULT_K if k is None else k, method)


def nastran_like_wing(**overrides):
    """The Goland wing as a Nastran user's table: 10 modes (2 rigid, 6 wing, 2 in-plane), 15 k from 0.001 to 10.

    Free-free half model with half a fuselage of 435.4 kg (twice the half wing) and 600 kg m^2 at
    10 % chord, in-plane stiffness 3 EI (two in-plane modes among the ten), Mach 0 and 0.5,
    12 x 20 boxes, sea-level density. Keyword arguments override :func:`dlm_wing`'s.

    Returns
    -------
    DLMWing
        ``gaf()`` gives the Mach 0 table at :data:`NASTRAN_K`, ``gaf(mach=0.5)`` the Mach 0.5
        table, ``tables()`` both.
    """
    opts = dict(n_modes=6, free_free=True, fuselage_mass=2 * 35.71 * 6.096, fuselage_inertia=600.0, fuselage_x=0.1,
                n_inplane=2, EI_inplane=3 * 9.77e6, machs=(0.0, 0.5), k=NASTRAN_K)
    opts.update(overrides)
    return dlm_wing(**opts)
