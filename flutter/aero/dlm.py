r"""Doublet lattice method (DLM) on DLR's ``panelaero``: lifting surfaces, modal downwash, GAF tables.

The aerodynamic kernel is that of ``panelaero`` (Voss 2020): the vortex lattice method
(:mod:`panelaero.VLM`) for the steady part and the doublet lattice method of Albano &
Rodden (1969) with Rodden's parabolic or quartic approximation of the kernel
(:mod:`panelaero.DLM`) for the oscillatory increment. This module builds the panels from
planforms, the downwash of the mode shapes and the modal projection.

Panels
------
Each lifting surface is cut into quadrilateral boxes with corners numbered as on Nastran's
CAERO1 card: 1 inboard leading edge, 2 inboard trailing edge, 3 outboard trailing edge,
4 outboard leading edge, x streamwise (downstream), y spanwise, z up. The doublet line of a
box lies on its quarter chord (point ``l`` at mid-span), the downwash is collocated at its
three-quarter chord (point ``j``), and the box normal :math:`n` is
:math:`(P_2 - P_1) \times (P_4 - P_1)` normalised (+z for a planar surface whose boxes
run from left to right, as ``panelaero`` requires).

Downwash and pressures
----------------------
``panelaero`` relates the normalwash :math:`w_j` (over the flight speed V) to the lifting
pressure coefficients :math:`\Delta c_p` (positive along n) by
:math:`\Delta c_p = Q_{jj}(M, \bar k)\, w_j`, :math:`Q_{jj} = -A_{jj}^{-1}`, with the
dimensional reduced frequency :math:`\bar k = \omega / V` (per unit length). A surface that
moves by :math:`h(x, y)\,e^{i\omega t}` along n (a mode shape) has, at the collocation points,

.. math:: w_j = -\Big(\frac{\partial h}{\partial x} + i\bar k\, h\Big)_j ,

so that a nose-up angle of attack :math:`\alpha` (:math:`\partial h/\partial x = -\alpha`)
gives :math:`w_j = \alpha` and lift along n.

Modal projection
----------------
The box force :math:`q_\infty S_j \Delta c_{p,j}` acts along n at the doublet point
:math:`l_j`. With :math:`\Phi_j`, :math:`\Phi'_j` the displacement and streamwise slope of
the m modes at the collocation points and :math:`\Phi_l` the displacement at the doublet
points (each shape (n, m)), the generalized aerodynamic force of the motion
:math:`q\,e^{i\omega t}` is :math:`q_\infty \Phi_l^T S\, Q_{jj} W q`, with
:math:`W = -(\Phi'_j + i\bar k\Phi_j)`. In the project's sign convention (generalized force
:math:`-\tfrac12\rho V^2 A(ik) q`, paper Eq. 31-32),

.. math::
    A(ik) = -\Phi_l^T S\, Q_{jj}(M, k/c)\, W = \Phi_l^T S\, A_{jj}^{-1} \big(\Phi'_j + i\tfrac{k}{c}\Phi_j\big),

with :math:`k = \omega c / V` the table's reduced frequency and c its reference length. The
built-in cases use the semichord, Nastran's convention (REFC/2), so that these tables
compare with Nastran's :math:`-Q_{hh}` at the same k. At k = 0 the DLM increment vanishes
and A(0) is the steady vortex lattice result.

Symmetry
--------
A half model (right wing, y >= 0, flight symmetric about the xz plane) is solved with its
mirror image: the boxes are mirrored (and renumbered so that they still run from left to
right), ``panelaero`` builds the full influence matrix of both halves, and the downwash on
the right half is :math:`w_R = -(A_{RR} \pm A_{RL})\,\Delta c_{p,R}` for symmetric (+) or
antisymmetric (-) motion. Forces and generalized forces are those of the right half.

Cost
----
``panelaero`` evaluates the kernel on every pair of boxes at each (M, k): its time grows as
(number of boxes)^2 per reduced frequency (doubled boxes with a mirror image). Two things
keep tables fast here:

- the steady matrix is computed once per Mach number; each k then takes one kernel
  evaluation and one LU solve with the m modal right-hand sides (no inverse);
- on a mesh of identical boxes on a lattice (a uniform rectangular or parallelogram surface,
  and its mirror image when unswept, without dihedral), the influence of a box on another
  depends only on their lattice offset. ``panelaero`` is then run on a sub-lattice whose
  offsets cover all offsets of the mesh (the product of two sparse rulers: about
  :math:`2\sqrt{D}` marks for D rows or strips), and the full matrix is gathered from it.
  This is exact (the same kernel values, to rounding; tested against the direct
  evaluation): on the Goland half wing with 96 and 240 boxes (192 and 480 with the image)
  panelaero runs on 45 and 72 boxes and a table is 14-18 and 40-43 times faster.

See ``studies/dlm_benchmark.py``.

References
----------
E. Albano, W. P. Rodden, "A doublet-lattice method for calculating lift distributions on
oscillating surfaces in subsonic flows", AIAA J. 7 (1969) 279-285.
W. P. Rodden, P. F. Taylor, S. C. McIntosh, "Further refinement of the subsonic
doublet-lattice method", J. Aircraft 35 (1998) 720-727.
A. Voss, "An implementation of the vortex lattice and the doublet lattice method",
DLR-IB-AE-GO-2020-137 (2020) (``panelaero``).
"""

from __future__ import annotations

import logging
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla

from rfa import GAFTable
from rfa.checks import positive

from ._checks import check_mach, check_reduced_frequencies

__all__ = ["PanelMesh", "planform", "DoubletLattice", "downwash", "gaf_table"]

log = logging.getLogger("flutter.aero.dlm")

_METHODS = ("parabolic", "quartic")
_SYMMETRIES = (None, "symmetric", "antisymmetric")


def _panelaero():
    """panelaero's DLM and VLM modules, imported without keeping their global ``np.seterr(all='ignore')``."""
    state = np.geterr()
    try:
        from panelaero import DLM, VLM
    finally:
        np.seterr(**state)
    return DLM, VLM


# ---------------------------------------------------------------------------------------- panels
class PanelMesh:
    """Quadrilateral boxes of one or several lifting surfaces.

    Parameters
    ----------
    corners : array_like, shape (n, 4, 3)
        Corner coordinates of each box, numbered as on CAERO1 (module notes): inboard
        leading edge, inboard trailing edge, outboard trailing edge, outboard leading edge.
    strip : array_like of int, shape (n,), optional
        Spanwise strip of each box (for section loads); default: each box its own strip.

    Attributes
    ----------
    corners : ndarray, shape (n, 4, 3)
    n_panels : int
    chord : ndarray, shape (n,)
        Streamwise box length (mean of the inboard and outboard edges), used by the kernel.
    area : ndarray, shape (n,)
    normal : ndarray, shape (n, 3)
        Unit normals.
    point_l, point_k, point_j : ndarray, shape (n, 3)
        Quarter-chord (doublet, force), mid-chord and three-quarter-chord (collocation)
        points at mid-span of each box.
    strip : ndarray of int, shape (n,)
    """

    def __init__(self, corners, strip=None):
        P = np.asarray(corners, dtype=float)
        if P.ndim != 3 or P.shape[1:] != (4, 3) or P.shape[0] == 0:
            raise ValueError(f"corners must have shape (n_panels, 4, 3), got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("corners contain non-finite coordinates")
        self.corners = P
        l1, l2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 3]  # inboard and outboard chord vectors
        b1 = P[:, 3] - P[:, 0]
        lm, bm = 0.5 * (l1 + l2), 0.5 * (b1 + P[:, 2] - P[:, 1])
        nrm = np.cross(l1, b1)
        size = np.linalg.norm(nrm, axis=1)
        bad = np.flatnonzero(~(size > 1e-12 * np.maximum(1.0, np.abs(P).max())) | ~(lm[:, 0] > 0))
        if bad.size:
            raise ValueError(f"panel {bad[0]} is degenerate or not oriented downstream (corners 1->2 must point "
                             f"along +x): corners {P[bad[0]].tolist()}")
        self.normal = nrm / size[:, None]
        self.chord = lm[:, 0]
        self.area = np.linalg.norm(np.cross(lm, bm), axis=1)
        self.point_l = P[:, 0] + 0.25 * lm + 0.5 * b1
        self.point_k = P[:, 0] + 0.50 * lm + 0.5 * b1
        self.point_j = P[:, 0] + 0.75 * lm + 0.5 * b1
        self._P1 = P[:, 0] + 0.25 * l1  # ends of the doublet (quarter-chord) line
        self._P3 = P[:, 3] + 0.25 * l2
        n = P.shape[0]
        self.strip = np.arange(n) if strip is None else np.asarray(strip, dtype=int).reshape(n)

    n_panels = property(lambda self: self.corners.shape[0])

    def __repr__(self):
        return f"PanelMesh(n_panels={self.n_panels}, area={self.area.sum():.4g})"

    def aerogrid(self):
        """The ``panelaero`` aerogrid dict of these boxes (fresh arrays: panelaero scales some in place)."""
        return {"n": self.n_panels, "l": self.chord.copy(), "A": self.area.copy(), "N": self.normal.copy(),
                "offset_l": self.point_l.copy(), "offset_k": self.point_k.copy(), "offset_j": self.point_j.copy(),
                "offset_P1": self._P1.copy(), "offset_P3": self._P3.copy()}

    def mirrored(self):
        """The image in the xz plane (y -> -y), box i the image of box i, still numbered left to right."""
        P = self.corners * np.array([1.0, -1.0, 1.0])
        return PanelMesh(P[:, [3, 2, 1, 0]], strip=self.strip)

    @classmethod
    def concatenate(cls, meshes):
        """One mesh of several surfaces (strips renumbered so that they stay distinct)."""
        meshes = list(meshes)
        if not meshes:
            raise ValueError("concatenate needs at least one PanelMesh")
        strips, offset = [], 0
        for mesh in meshes:
            strips.append(mesh.strip + offset)
            offset += int(mesh.strip.max()) + 1
        return cls(np.concatenate([m.corners for m in meshes]), strip=np.concatenate(strips))


def _divisions(name, value):
    """Box edges in [0, 1]: ``value`` boxes of equal size, or the given increasing fractions."""
    if np.ndim(value) == 0:
        if isinstance(value, bool) or int(value) != value or value < 1:
            raise ValueError(f"{name} must be a positive number of boxes or increasing fractions from 0 to 1, "
                             f"got {value!r}")
        return np.linspace(0.0, 1.0, int(value) + 1)
    f = np.array(value, dtype=float)
    if (f.ndim != 1 or f.size < 2 or not np.all(np.isfinite(f)) or abs(f[0]) > 1e-12 or abs(f[-1] - 1.0) > 1e-12
            or np.any(np.diff(f) <= 0)):
        raise ValueError(f"{name} fractions must increase strictly from 0 to 1, got {f.tolist()}")
    f[0], f[-1] = 0.0, 1.0
    return f


def planform(span, root_chord, tip_chord=None, *, sweep_deg=0.0, dihedral_deg=0.0, n_chord=8, n_span=12,
             sweep_line=0.25, origin=(0.0, 0.0, 0.0)):
    r"""Boxes of a trapezoidal lifting surface (one CAERO1-like panel).

    Parameters
    ----------
    span : float
        Length of the surface from root to tip, measured in its plane (with dihedral
        :math:`\Gamma` the tip is at :math:`y = s\cos\Gamma`, :math:`z = s\sin\Gamma` from the root).
    root_chord : float
    tip_chord : float, optional
        Default: ``root_chord`` (rectangular).
    sweep_deg : float
        Sweep angle of the line at ``sweep_line`` of the chord, degrees (in the xy projection).
    dihedral_deg : float
        Dihedral angle, degrees, in (-90, 90).
    n_chord, n_span : int or array_like
        Number of boxes of equal size chordwise and spanwise, or the box edges as increasing
        fractions from 0 to 1 (like Nastran's AEFACT lists).
    sweep_line : float
        Chord fraction of the swept line (0.25: quarter-chord sweep; 0: leading-edge sweep).
    origin : array_like, shape (3,)
        Root leading edge (x, y, z).

    Returns
    -------
    PanelMesh
        Boxes strip by strip from root to tip, each strip from leading to trailing edge
        (box ``i * n_chord + j``: strip i, row j); ``strip`` holds the strip index.

    Examples
    --------
    >>> from flutter.aero.dlm import planform
    >>> mesh = planform(10.0, 2.0, 1.0, sweep_deg=30.0, n_chord=4, n_span=10)
    >>> mesh.n_panels, round(float(mesh.area.sum()), 6)
    (40, 15.0)
    """
    s = positive("span", span)
    cr = positive("root_chord", root_chord)
    ct = cr if tip_chord is None else positive("tip_chord", tip_chord)
    sweep, dihedral = float(sweep_deg), float(dihedral_deg)
    if not (np.isfinite(sweep) and abs(sweep) < 80.0):
        raise ValueError(f"sweep_deg must be within (-80, 80) degrees, got {sweep_deg!r}")
    if not (np.isfinite(dihedral) and abs(dihedral) < 90.0):
        raise ValueError(f"dihedral_deg must be within (-90, 90) degrees, got {dihedral_deg!r}")
    if not (np.isfinite(sweep_line) and 0.0 <= sweep_line <= 1.0):
        raise ValueError(f"sweep_line must be a chord fraction in [0, 1], got {sweep_line!r}")
    o = np.asarray(origin, dtype=float)
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise ValueError(f"origin must be 3 finite coordinates, got {origin!r}")
    xi = _divisions("n_chord", n_chord)
    eta = _divisions("n_span", n_span)
    g = np.radians(dihedral)
    y = eta * s * np.cos(g)
    z = eta * s * np.sin(g)
    c = cr + (ct - cr) * eta
    x_le = sweep_line * cr + y * np.tan(np.radians(sweep)) - sweep_line * c
    # grid of corner points (n_span + 1, n_chord + 1, 3)
    G = np.empty((eta.size, xi.size, 3))
    G[..., 0] = x_le[:, None] + c[:, None] * xi[None, :]
    G[..., 1] = y[:, None]
    G[..., 2] = z[:, None]
    G += o
    P = np.stack([G[:-1, :-1], G[:-1, 1:], G[1:, 1:], G[1:, :-1]], axis=2)  # (ns, nc, 4, 3)
    ns, nc = eta.size - 1, xi.size - 1
    return PanelMesh(P.reshape(ns * nc, 4, 3), strip=np.repeat(np.arange(ns), nc))


# ---------------------------------------------------------------------------------------- downwash
def downwash(displacement, slope, k_bar):
    r"""Normalwash over V of harmonic motions at the collocation points: :math:`w = -(h' + i\bar k h)`.

    Parameters
    ----------
    displacement, slope : array_like, shape (n, m)
        Displacement along the box normals and its streamwise derivative at the
        collocation points, for m motions (mode shapes).
    k_bar : array_like, shape (nk,)
        :math:`\omega / V` (per unit length).

    Returns
    -------
    ndarray, complex, shape (nk, n, m)
    """
    h = np.asarray(displacement, dtype=float)
    d = np.asarray(slope, dtype=float)
    kb = np.atleast_1d(np.asarray(k_bar, dtype=float))
    return -(d[None] + 1j * kb[:, None, None] * h[None])


def _ruler(D):
    """Marks in [0, D] whose pairwise differences cover every distance 0..D (a sparse ruler of ~2 sqrt(D) marks)."""
    if D <= 3:
        return np.arange(D + 1)
    a = max(1, int(round(np.sqrt(D))))
    marks = np.unique(np.r_[np.arange(a), np.arange(a - 1, D + 1, a), D])
    assert set(range(D + 1)) <= set(np.abs(marks[:, None] - marks[None, :]).ravel().tolist())
    return marks


class _LatticePlan:
    """How to build the influence matrix of a lattice mesh from a sub-lattice (module notes, Cost).

    Attributes: ``subset`` (box indices of the sub-lattice), ``pair`` (lattice offset index of
    each (receiver, sender) pair of the subset, flattened) and ``gather`` (offset index of each
    pair of the full mesh, shape (n, n)).
    """

    def __init__(self, subset, pair, gather, n_offsets):
        self.subset, self.pair, self.gather, self.n_offsets = subset, pair, gather, n_offsets

    @classmethod
    def of(cls, mesh, rows=None):
        """The plan for ``mesh`` (receivers: its first ``rows`` boxes), or None unless its boxes are translates
        of one box filling a lattice rectangle."""
        P = mesh.corners
        n = P.shape[0]
        scale = max(1.0, float(np.abs(P).max()))
        tol = 1e-10 * scale
        shape = P - P[:, :1]
        if n < 16 or np.abs(shape - shape[0]).max() > tol:
            return None
        a, b = P[0, 1] - P[0, 0], P[0, 3] - P[0, 0]  # chordwise and spanwise steps of a box
        basis = np.stack([a, b], axis=1)  # (3, 2)
        coef, *_ = np.linalg.lstsq(basis, (P[:, 0] - P[0, 0]).T, rcond=None)
        ij = np.rint(coef).astype(int)
        if np.abs(basis @ ij - (P[:, 0] - P[0, 0]).T).max() > tol:
            return None
        ij -= ij.min(axis=1, keepdims=True)
        I, J = ij.max(axis=1)
        if (I + 1) * (J + 1) != n:
            return None
        index = np.full((I + 1, J + 1), -1)
        index[ij[0], ij[1]] = np.arange(n)
        if np.any(index < 0):
            return None  # a lattice with holes or repeated boxes
        ri, rj = _ruler(I), _ruler(J)
        subset = index[np.ix_(ri, rj)].ravel()
        if subset.size >= n:
            return None

        def offset(r, s):  # offset index of (receiver r, sender s)
            return (ij[0][s] - ij[0][r] + I) * (2 * J + 1) + (ij[1][s] - ij[1][r] + J)

        pair = offset(subset[:, None], subset[None, :]).ravel()
        gather = offset(np.arange(n if rows is None else rows)[:, None], np.arange(n)[None, :])
        if np.unique(pair).size != (2 * I + 1) * (2 * J + 1):
            raise RuntimeError("sub-lattice offsets do not cover the mesh's offsets")
        return cls(subset, pair, gather, (2 * I + 1) * (2 * J + 1))

    def expand(self, A_sub):
        """Influence matrix (receiver rows of the plan, every sender) from the sub-lattice's."""
        f = np.empty(self.n_offsets, dtype=A_sub.dtype)
        f[self.pair] = A_sub.ravel()
        return f[self.gather]


class DoubletLattice:
    """Influence matrices of a mesh by ``panelaero`` (VLM at k = 0, DLM increment at k > 0).

    Parameters
    ----------
    mesh : PanelMesh
    symmetry : {None, "symmetric", "antisymmetric"}
        None: the mesh alone. Otherwise the mesh is a right half (y >= 0) solved with its
        mirror image for motions symmetric or antisymmetric about the xz plane (module notes).
    method : {"parabolic", "quartic"}
        Spanwise approximation of the kernel across a box: parabolic (Rodden et al. 1971) or
        quartic (Rodden et al. 1998, better on boxes of large aspect ratio; five kernel
        evaluations per pair instead of three).
    cache_size : int
        Number of LU factorisations kept, keyed by (Mach, k-bar), so that tables on new mode
        shapes at the same reduced frequencies cost one solve each.
    lattice : bool
        Use the sub-lattice evaluation on lattice meshes (module notes, Cost); False: always
        run ``panelaero`` on every box (for checks and benchmarks). Same result to rounding.

    Examples
    --------
    >>> import numpy as np
    >>> from flutter.aero.dlm import DoubletLattice, planform
    >>> mesh = planform(10.0, 1.0, n_chord=4, n_span=10)
    >>> dlm = DoubletLattice(mesh, symmetry="symmetric")
    >>> cp = dlm.pressure(np.ones((mesh.n_panels, 1)), mach=0.0, k_bar=[0.0])   # unit angle of attack
    >>> CL = float((mesh.area @ cp[0].real)[0] / mesh.area.sum())
    >>> 5.0 < CL < 2 * np.pi                   # lift slope of an aspect ratio 20 wing, per rad
    True
    """

    def __init__(self, mesh, *, symmetry=None, method="parabolic", cache_size=64, lattice=True):
        if not isinstance(mesh, PanelMesh):
            raise ValueError(f"mesh must be a PanelMesh, got {type(mesh).__name__}")
        if symmetry not in _SYMMETRIES:
            raise ValueError(f"symmetry must be one of {_SYMMETRIES}, got {symmetry!r}")
        if method not in _METHODS:
            raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
        if symmetry is not None and np.any(mesh.corners[..., 1] < -1e-12 * max(1.0, np.abs(mesh.corners).max())):
            raise ValueError("a mesh solved with its mirror image (symmetry given) must lie in y >= 0")
        self.mesh, self.symmetry, self.method = mesh, symmetry, method
        self._full = mesh if symmetry is None else PanelMesh.concatenate([mesh, mesh.mirrored()])
        self._plan = _LatticePlan.of(self._full, rows=mesh.n_panels) if lattice else None
        if self._plan is not None:
            self._grid = PanelMesh(self._full.corners[self._plan.subset])
            log.debug("lattice mesh: panelaero runs on %d of %d boxes", self._grid.n_panels, self._full.n_panels)
        else:
            self._grid = self._full
        self._steady = {}
        self._lu = OrderedDict()
        self._cache_size = int(cache_size)

    n_panels = property(lambda self: self.mesh.n_panels)

    @property
    def n_kernel_panels(self):
        """Boxes on which ``panelaero`` runs (all boxes with the image, or the sub-lattice)."""
        return self._grid.n_panels

    def _influence(self, func):
        """``func(aerogrid)`` on the kernel grid -> rows of the mesh's receivers, all senders: (n, n_full)."""
        with np.errstate(all="ignore"):  # singular terms on the boxes' own lines are set to 0 by panelaero
            A = func(self._grid.aerogrid())
        return A[:self.n_panels] if self._plan is None else self._plan.expand(A)

    def __repr__(self):
        return f"DoubletLattice({self.mesh!r}, symmetry={self.symmetry!r}, method={self.method!r})"

    def _reduce(self, Ajj):
        """Influence of the mesh's pressures (and their image's) on its downwash: (n, n_full) -> (n, n)."""
        if self.symmetry is None:
            return Ajj
        n = self.mesh.n_panels
        sign = 1.0 if self.symmetry == "symmetric" else -1.0
        return Ajj[:, :n] + sign * Ajj[:, n:]

    def steady_matrix(self, mach):
        r"""The VLM downwash matrix :math:`A_{jj}(M)`, reduced by the symmetry (real, (n, n)), cached per Mach."""
        key = check_mach(mach, "the doublet lattice")
        if key not in self._steady:
            _, VLM = _panelaero()
            Ajj = self._influence(lambda grid: VLM.calc_Ajj(aerogrid=grid, Ma=key)[0])
            self._check("VLM", Ajj, key, 0.0)
            self._steady[key] = self._reduce(Ajj)
        return self._steady[key]

    def _check(self, what, Ajj, mach, k_bar):
        if not np.all(np.isfinite(Ajj)):
            raise ValueError(f"panelaero's {what} influence matrix at M = {mach:g}, k_bar = {k_bar:g} has non-finite "
                             "entries: overlapping or coincident boxes in the mesh?")

    def downwash_matrix(self, mach, k_bar):
        r"""The downwash matrix :math:`A_{jj}(M, \bar k)` (VLM + DLM increment), reduced by the symmetry: (n, n)."""
        mach = check_mach(mach, "the doublet lattice")
        kb = float(k_bar)
        steady = self.steady_matrix(mach)
        if kb == 0:
            return steady.astype(complex)
        DLM, _ = _panelaero()
        inc = self._influence(lambda grid: DLM.calc_Ajj(aerogrid=grid, Ma=mach, k=kb, method=self.method))
        self._check("DLM", inc, mach, kb)
        return steady + self._reduce(inc)

    def _factor(self, mach, kb):
        key = (float(mach), float(kb))
        lu = self._lu.get(key)
        if lu is None:
            lu = sla.lu_factor(self.downwash_matrix(mach, kb), check_finite=False)
            self._lu[key] = lu
            if len(self._lu) > self._cache_size:
                self._lu.popitem(last=False)
        else:
            self._lu.move_to_end(key)
        return lu

    def aic(self, mach, k_bar):
        r"""The AIC :math:`Q_{jj} = -A_{jj}^{-1}` (pressures from downwash), shape (n, n) complex."""
        return -sla.lu_solve(self._factor(mach, k_bar), np.eye(self.n_panels), check_finite=False)

    def pressure(self, w, mach, k_bar):
        r"""Lifting pressure coefficients :math:`\Delta c_p = Q_{jj} w` (positive along the box normals).

        Parameters
        ----------
        w : array_like, shape (n, m) or (nk, n, m)
            Normalwash over V at the collocation points (the same for every k if 2-D).
        mach : float
            Mach number in [0, 1).
        k_bar : array_like, shape (nk,)
            :math:`\omega / V` per unit length, >= 0.

        Returns
        -------
        ndarray, complex, shape (nk, n, m)
        """
        kb = check_reduced_frequencies(k_bar, "k_bar")
        w = np.asarray(w)
        n = self.n_panels
        if w.ndim == 2:
            w = np.broadcast_to(w, (kb.size,) + w.shape)
        if w.ndim != 3 or w.shape[:2] != (kb.size, n):
            raise ValueError(f"w must have shape ({n}, m) or ({kb.size}, {n}, m), got {np.shape(w)}")
        out = np.empty(w.shape, dtype=complex)
        for i, k in enumerate(kb):
            out[i] = -sla.lu_solve(self._factor(mach, k), w[i].astype(complex), check_finite=False)
        return out

    def gaf(self, k, mach, *, displacement, slope, force_displacement=None, reference_length, labels=None,
            meta=None):
        r"""GAF table :math:`A(ik) = -\Phi_l^T S\, Q_{jj}(M, k/c)\, W` of m mode shapes (module notes).

        Parameters
        ----------
        k : array_like, shape (nk,)
            Reduced frequencies :math:`\omega c / V`, increasing, >= 0 (k = 0 is the VLM).
        mach : float
        displacement, slope : array_like, shape (n, m)
            Mode shapes at the collocation points (``mesh.point_j``): displacement along the
            normals and its streamwise derivative.
        force_displacement : array_like, shape (n, m), optional
            Displacement along the normals at the doublet points (``mesh.point_l``), where the
            box forces act. Default: ``displacement`` (boxes taken as points).
        reference_length : float
            c: the table's reference length (k = omega c / V).
        labels : sequence of str, optional
        meta : dict, optional
            Added to the table's meta.

        Returns
        -------
        rfa.GAFTable
            Shape (nk, m, m), reference length c.
        """
        c = positive("reference_length", reference_length)
        k = check_reduced_frequencies(k)
        if np.any(np.diff(k) <= 0):
            raise ValueError(f"k must be strictly increasing, got {k.tolist()}")
        mach = check_mach(mach, "the doublet lattice")
        n = self.n_panels
        h = _modal("displacement", displacement, n)
        d = _modal("slope", slope, n)
        hl = h if force_displacement is None else _modal("force_displacement", force_displacement, n)
        if not (h.shape == d.shape == hl.shape):
            raise ValueError(f"displacement, slope and force_displacement must have the same shape, got "
                             f"{h.shape}, {d.shape}, {hl.shape}")
        kb = k / c
        cp = self.pressure(downwash(h, d, kb), mach, kb)  # (nk, n, m)
        A = -np.einsum("ni,knj->kij", hl * self.mesh.area[:, None], cp)
        info = {"source": "doublet lattice (panelaero)", "mach": mach, "method": self.method,
                "symmetry": self.symmetry, "n_panels": int(n), "reference_length": c}
        info.update(meta or {})
        return GAFTable(k, A, reference_length=c, labels=labels, meta=info)


def _modal(name, value, n):
    a = np.asarray(value, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n:
        raise ValueError(f"{name} must have shape ({n}, n_modes): one row per box, got shape {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values")
    return a


def gaf_table(mesh, k, mach, *, displacement, slope, force_displacement=None, reference_length, symmetry=None,
              method="parabolic", labels=None, meta=None):
    """GAF table of mode shapes on a mesh: :meth:`DoubletLattice.gaf` in one call.

    Parameters are those of :class:`DoubletLattice` and :meth:`DoubletLattice.gaf`.

    Returns
    -------
    rfa.GAFTable

    Examples
    --------
    Plunge (h = 1) and pitch about the quarter chord of a rectangular wing:

    >>> import numpy as np
    >>> from flutter.aero.dlm import gaf_table, planform
    >>> mesh = planform(4.0, 1.0, n_chord=4, n_span=8)
    >>> xj, xl = mesh.point_j[:, 0], mesh.point_l[:, 0]
    >>> H = np.stack([np.ones_like(xj), -(xj - 0.25)], axis=1)
    >>> D = np.stack([0 * xj, -np.ones_like(xj)], axis=1)
    >>> HL = np.stack([np.ones_like(xl), -(xl - 0.25)], axis=1)
    >>> tab = gaf_table(mesh, [0.0, 0.5], 0.3, displacement=H, slope=D, force_displacement=HL,
    ...                 reference_length=0.5, symmetry="symmetric")
    >>> tab.A.shape
    (2, 2, 2)
    >>> bool(tab.A[0, 0, 1].real < 0)          # pitch up: lift up, generalized force -q A q > 0
    True
    """
    dlm = DoubletLattice(mesh, symmetry=symmetry, method=method)
    return dlm.gaf(k, mach, displacement=displacement, slope=slope, force_displacement=force_displacement,
                   reference_length=reference_length, labels=labels, meta=meta)
