r"""A built-in bladed-disk sector: one blade on a flexible disk segment, N sectors.

The model is a small 3-D frame (Euler-Bernoulli beams, 6 unknowns per node) meant to
behave like the paper's 22-blade compressor (Tran et al. 2003, section 6: 1F 97-102 Hz,
2F 204-213 Hz, 1T 449 Hz). With the default parameters at 4500 rpm and phase number
n = 11 (disk stiff) the model gives 1F 101.6 Hz, 2F 224 Hz and 1T 404 Hz, with the first
edgewise bending (287 Hz) in between; at n = 0 the flexible disk lowers 1F to 97 Hz and
adds disk-dominated modes. A beam's second flapwise mode cannot come much closer to
twice the first one when, as here, the first is dominated by centrifugal stiffening
(the ratio tends to the square root of the ratio of the Southwell coefficients; a search
over thickness, chord and length with t/c <= 0.25 found no ratio below 2.2).

Structure of the reference sector
---------------------------------
* **Blade**: a pretwisted, tapered radial beam from the hub radius to the tip radius on
  the sector's mid-plane (theta = 0), ``n_strips`` elements. Section properties of a
  solid biconvex airfoil of chord c and thickness t: area (2/3) c t, flapwise second
  moment (16/420) c t^3, edgewise (1/30) t c^3, torsion constant (64/420) c t^3, bending
  about the principal axes of the local chord (stagger). The torsion (shear) axis is at
  ``elastic_axis`` semichords behind mid-chord, the centre of mass at mid-chord.
* **Disk**: ``n_rings`` circumferential ring beams (web thickness ``disk_thickness``,
  rim ``rim_thickness``) from the bore (clamped) to the rim, three nodes per ring at
  theta = -beta/2 (left frontier), 0 and +beta/2 (right frontier), tied by radial
  spokes (the mid spoke carries half the sector's web width, the frontier spokes a
  quarter each, so that neighbouring sectors complete them). The spokes carry the web's
  mass, the rim ring its own; the inner rings only add circumferential stiffness.
* **Rotation** (about the engine axis x): centrifugal tension of the blade gives the
  geometric stiffness :math:`K_g` (bending and tension-torsion), and
  :math:`K_s` is the spin softening of the displacements normal to the axis, so
  :math:`K(\Omega) = K_e + \Omega^2 (K_g - K_s)`. The disk's own prestress and the
  Coriolis coupling (which needs radial blade motion) are not modelled.

Unknowns are cylindrical components at each node, ``[u_r, u_theta, u_x, psi_r, psi_theta,
psi_x]`` (rotations about those axes), so that the frontier condition of
:class:`flutter.cyclic.CyclicSector` holds component by component.

Conventions of the blade motion (shared with the cascade aerodynamics)
----------------------------------------------------------------------
* Sector k + 1 is sector k rotated by +beta = 2 pi / N about x (positive theta); for
  phase number n the motion of blade k is that of blade 0 times
  :math:`e^{ik\sigma_n}`, :math:`\sigma_n = 2\pi n/N` (Eq. 3): blade k + 1 leads blade
  k by the inter-blade phase angle sigma_n.
* Chord direction (leading to trailing edge) :math:`c = \cos\gamma\, e_x + \sin\gamma\, e_\theta`,
  gamma the stagger from the axis. The "up" normal of the cascade section is
  :math:`n = -\sin\gamma\, e_x + \cos\gamma\, e_\theta`: the neighbour blade k + 1 lies on
  that side, the suction side, and positive lift points along n.
* ``h`` is the displacement of the torsion axis along n [m]; ``alpha`` the torsion
  rotation [rad], positive nose up (leading edge towards n): a chord point x_c aft of
  the axis moves by h - x_c alpha along n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from rfa.checks import integer, positive

from ..cyclic import CyclicSector

__all__ = ["BladedDisk", "BladeGeometry", "bladed_disk"]

_NODE_DOFS = 6
# Gauss-Legendre points on [0, 1]: exact for the degree-6 products of cubic shape functions
_GX, _GW = np.polynomial.legendre.leggauss(4)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW
# Biconvex (parabolic-arc) airfoil of chord c and thickness t, t(x) = 4 t x (1 - x):
# area (2/3) c t, flapwise I = (16/420) c t^3, edgewise I = (1/30) t c^3, torsion constant
# J = (1/3) int t^3 = (64/420) c t^3 (thin-section formula).
_BICONVEX = (2.0 / 3.0, 16.0 / 420.0, 1.0 / 30.0, 64.0 / 420.0)


@dataclass(frozen=True)
class BladeGeometry:
    """Spanwise strips of the blade, for strip aerodynamics.

    Attributes
    ----------
    radius : ndarray, shape (ns,)
        Strip centre radii [m] (element mid-points).
    chord : ndarray, shape (ns,)
        Chord [m] at the strip centres.
    stagger : ndarray, shape (ns,)
        Stagger angle gamma [rad] from the engine axis towards +theta.
    elastic_axis : ndarray, shape (ns,)
        Torsion-axis position a, semichords behind mid-chord.
    n_blades : int
        Number of blades N; the gap at radius r is 2 pi r / N (:meth:`gap`).
    span_stations : ndarray, shape (ns + 1,)
        Radii of the strip edges (beam nodes), hub to tip [m].
    """

    radius: np.ndarray
    chord: np.ndarray
    stagger: np.ndarray
    elastic_axis: np.ndarray
    n_blades: int
    span_stations: np.ndarray

    @property
    def n_strips(self):
        return self.radius.size

    @property
    def strip_width(self):
        """Spanwise widths of the strips [m], shape (ns,)."""
        return np.diff(self.span_stations)

    def gap(self, radius=None):
        """Blade-to-blade gap 2 pi r / N [m] at the strip centres (or at ``radius``)."""
        r = self.radius if radius is None else np.asarray(radius, dtype=float)
        return 2.0 * np.pi * r / self.n_blades

    def solidity(self):
        """Chord over gap at the strip centres."""
        return self.chord / self.gap()


def _hermite(xi):
    """Hermite cubics and their first and second derivatives in xi, each shape (4,)."""
    H = np.array([1 - 3 * xi**2 + 2 * xi**3, xi - 2 * xi**2 + xi**3, 3 * xi**2 - 2 * xi**3, -(xi**2) + xi**3])
    dH = np.array([-6 * xi + 6 * xi**2, 1 - 4 * xi + 3 * xi**2, 6 * xi - 6 * xi**2, -2 * xi + 3 * xi**2])
    d2H = np.array([-6 + 12 * xi, -4 + 6 * xi, 6 - 12 * xi, -2 + 6 * xi])
    return H, dH, d2H


def _cylindrical_frame(theta):
    """Columns e_r, e_theta, e_x in Cartesian (X axial, Y, Z), shape (3, 3)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[0.0, 0.0, 1.0], [c, -s, 0.0], [s, c, 0.0]])


def _frame_element(p1, p2, th1, th2, y_axis, *, EA, EIy, EIz, GJ, mass=0.0, inertia=0.0, offset=(0.0, 0.0),
                   tension=None, polar2=0.0):
    r"""Matrices of one straight beam element in the nodes' cylindrical components.

    Local axes: x along p1 -> p2, y = ``y_axis`` (orthogonalised), z = x × y. Bending
    deflections v (along y, stiffness EIz) and w (along z, EIy) are Hermite cubics,
    axial u and torsion theta_x linear. The centre of mass sits at ``offset`` = (e_y, e_z)
    from the beam axis; ``inertia`` is the polar mass moment per length about it.
    ``tension(s)`` (per unit Omega^2) gives the geometric stiffness
    :math:`\int T (v'^2 + w'^2 + k^2\theta_x'^2)` with :math:`k^2` = ``polar2``.

    Returns K, M, Kg, Ks, each (12, 12).
    """
    d = p2 - p1
    L = float(np.linalg.norm(d))
    ex = d / L
    ey = y_axis - ex * (y_axis @ ex)
    ey = ey / np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    Lam = np.vstack([ex, ey, ez])  # local = Lam @ cartesian
    B = np.zeros((12, 12))
    for j, th in ((0, th1), (1, th2)):
        R = Lam @ _cylindrical_frame(th)  # local = R @ cylindrical
        B[6 * j:6 * j + 3, 6 * j:6 * j + 3] = R
        B[6 * j + 3:6 * j + 6, 6 * j + 3:6 * j + 6] = R
    ey_off, ez_off = offset
    Kl = np.zeros((12, 12))
    Ml = np.zeros((12, 12))
    Kgl = np.zeros((12, 12))
    Ksl = np.zeros((12, 12))
    for xi, wq in zip(_GX, _GW):
        H, dH, d2H = _hermite(xi)
        lin = np.array([1 - xi, xi])
        Nu, Nv, Nw, Nt = (np.zeros(12) for _ in range(4))
        Nu[[0, 6]] = lin
        Nt[[3, 9]] = lin
        Nv[[1, 5, 7, 11]] = H * np.array([1, L, 1, L])
        Nw[[2, 4, 8, 10]] = H * np.array([1, -L, 1, -L])
        dNu = np.zeros(12)
        dNu[[0, 6]] = [-1 / L, 1 / L]
        dNt = np.zeros(12)
        dNt[[3, 9]] = [-1 / L, 1 / L]
        dNv, dNw, d2Nv, d2Nw = (np.zeros(12) for _ in range(4))
        dNv[[1, 5, 7, 11]] = dH * np.array([1, L, 1, L]) / L
        dNw[[2, 4, 8, 10]] = dH * np.array([1, -L, 1, -L]) / L
        d2Nv[[1, 5, 7, 11]] = d2H * np.array([1, L, 1, L]) / L**2
        d2Nw[[2, 4, 8, 10]] = d2H * np.array([1, -L, 1, -L]) / L**2
        w = wq * L
        Kl += w * (EA * np.outer(dNu, dNu) + EIz * np.outer(d2Nv, d2Nv) + EIy * np.outer(d2Nw, d2Nw)
                   + GJ * np.outer(dNt, dNt))
        if mass:
            Ncg = np.vstack([Nu, Nv - ez_off * Nt, Nw + ey_off * Nt])  # local c.g. displacement
            Ml += w * (mass * Ncg.T @ Ncg + inertia * np.outer(Nt, Nt))
            # spin softening: components normal to the axis X (Cartesian Y, Z)
            Ncart = Lam.T @ Ncg
            Ksl += w * mass * (np.outer(Ncart[1], Ncart[1]) + np.outer(Ncart[2], Ncart[2]))
        if tension is not None:
            T = tension(xi)
            Kgl += w * T * (np.outer(dNv, dNv) + np.outer(dNw, dNw) + polar2 * np.outer(dNt, dNt))
    return tuple(B.T @ X @ B for X in (Kl, Ml, Kgl, Ksl))


class BladedDisk:
    """The built-in bladed-disk case; build it with :func:`bladed_disk`.

    Attributes
    ----------
    sector : flutter.cyclic.CyclicSector
        Reference sector with K_e, M, K_g, K_s.
    geometry : BladeGeometry
        Strips of the blade (hub to tip) for the aerodynamic strip model.
    rotation_speed : float
        Default Omega (rad/s) used when a method gets ``rotation_speed=None``.
    n_sectors : int
    blade_nodes : ndarray of int, shape (ns + 1,)
        Node numbers of the blade, root (on the rim) to tip; unknown j of node i is
        sector DOF 6 i + j, j in (u_r, u_theta, u_x, psi_r, psi_theta, psi_x).
    params : dict
        The construction parameters.
    """

    def __init__(self, sector, geometry, rotation_speed, blade_nodes, params):
        self.sector = sector
        self.geometry = geometry
        self.rotation_speed = float(rotation_speed)
        self.blade_nodes = np.asarray(blade_nodes)
        self.params = params
        self.n_sectors = sector.n_sectors

    def __repr__(self):
        return (f"BladedDisk(n_sectors={self.n_sectors}, n_dofs={self.sector.n_dofs}, "
                f"n_strips={self.geometry.n_strips}, rpm={self.rotation_speed * 30 / np.pi:.0f})")

    def _omega(self, rotation_speed):
        return self.rotation_speed if rotation_speed is None else float(rotation_speed)

    def modes(self, n, count, rotation_speed=None, select=None):
        """In-vacuo frequencies (rad/s, ascending) and full-sector complex modes of phase number n.

        Parameters
        ----------
        n : int
            Phase number, 0 <= n < N.
        count : int
            Number of lowest modes.
        rotation_speed : float, optional
            Omega in rad/s; default the case's :attr:`rotation_speed` (0 = at rest).
        select : sequence of int, optional
            Keep only these mode indices among the first ``count`` (e.g. [0, 1, 3] to skip
            an edgewise mode); ``count`` may then be None.

        Returns
        -------
        omega : ndarray, shape (count,)
        U : ndarray, shape (d, count), complex
            Mass-normalised (U^H M U = I) on all sector unknowns.
        """
        idx, count = self.sector.selection(select, count)
        omega, U = self.sector.modes(n, count, rotation_speed=self._omega(rotation_speed))
        if idx is not None:
            omega, U = omega[idx], U[:, idx]
        return omega, U.astype(complex)

    def blade_shapes(self, U):
        """Blade motion (h, alpha) at the strip centres of sector shapes U, shape (d, m) -> (ns, m) each.

        Any shapes: modes, travelling waves of :meth:`CyclicSector.expand`, or the 2m real
        vectors ``flutter.cyclic.real_basis(U)`` on which an aerodynamic table for complex
        modes is computed (Eq. 34, then :func:`flutter.cyclic.complex_mode_table`).
        Conventions as in :meth:`blade_motion`.
        """
        U = np.asarray(U)
        squeeze = U.ndim == 1
        U = U.reshape(U.shape[0], -1)
        gamma = self.geometry.stagger
        L = self.geometry.strip_width
        nodes = self.blade_nodes
        d = np.stack([U[6 * nodes + j] for j in range(6)], axis=1)  # (ns + 1, 6, m)
        cg, sg = np.cos(gamma)[:, None], np.sin(gamma)[:, None]
        # h = n . u at both ends of each strip, slope dh/dr = z_l . psi with z_l = c
        h_end = [-sg * d[i:i + len(L), 2] + cg * d[i:i + len(L), 1] for i in (0, 1)]
        slope = [sg * d[i:i + len(L), 4] + cg * d[i:i + len(L), 5] for i in (0, 1)]
        h = 0.5 * (h_end[0] + h_end[1]) + (L[:, None] / 8.0) * (slope[0] - slope[1])
        alpha = 0.5 * (d[:-1, 3] + d[1:, 3])
        if squeeze:
            return h[:, 0], alpha[:, 0]
        return h, alpha

    def blade_motion(self, n, count, rotation_speed=None, select=None):
        r"""Spanwise shapes of the first ``count`` complex modes of phase number n on the blade.

        Parameters
        ----------
        n : int
            Phase number 0 <= n < N (inter-blade phase angle 2 pi n / N).
        count : int
            Number of modes.
        rotation_speed : float, optional
            Omega (rad/s); default the case's.
        select : sequence of int, optional
            As in :meth:`modes`.

        Returns
        -------
        h : ndarray, shape (ns, count), complex
            Displacement [m] of the torsion axis at the strip centres along the cascade
            "up" normal n (towards the suction side, the direction of positive lift).
        alpha : ndarray, shape (ns, count), complex
            Torsion rotation [rad], positive nose up (leading edge towards n).

        Notes
        -----
        The modes are mass-normalised on the whole sector (:math:`U^H M U = I`). With strip
        lift :math:`L_s` per unit span (along n) and nose-up moment :math:`M_s` about the
        torsion axis, the generalized force on mode i is
        :math:`\sum_s \Delta r_s\,(\bar h_{si} L_s + \bar\alpha_{si} M_s)` (Eq. 28-30 with
        the Hermitian projection of complex modes). Blade k moves as
        :math:`e^{ik\sigma_n}` times these shapes.
        Values are interpolated at the strip centres with the beam's Hermite cubics.
        """
        _, U = self.modes(n, count, rotation_speed, select)
        h, alpha = self.blade_shapes(U)
        return h.astype(complex), alpha.astype(complex)

    def system(self, n, count, rotation_speed=None, *, reference_length, density, select=None, labels=None):
        """AeroelasticSystem of the first ``count`` modes of phase number n (Eq. 16).

        Kg = diag(omega^2) at the given rotation speed, Mg = I, no damping (the model has
        no Coriolis term). ``reference_length`` and ``density`` are those of the
        aerodynamic tables to be used with it; ``select`` as in :meth:`modes`.
        """
        return self.sector.system(n, count, rotation_speed=self._omega(rotation_speed),
                                  reference_length=reference_length, density=density, select=select,
                                  labels=labels)


def bladed_disk(n_sectors=22, *, rpm=4500.0, n_strips=10, n_rings=3, hub_radius=0.30, tip_radius=1.0,
                bore_radius=0.12, chord=(0.12, 0.12), thickness=(0.032, 0.0075), stagger_deg=(35.0, 60.0),
                elastic_axis=-0.1, disk_thickness=0.035, rim_thickness=0.08, young=110e9, shear=42e9,
                density=4430.0):
    r"""Build the built-in bladed-disk sector (see the module notes for the model).

    Parameters
    ----------
    n_sectors : int
        Number of blades/sectors N (the paper's compressor: 22).
    rpm : float
        Default rotation speed in rev/min (>= 0); stored as rad/s in ``case.rotation_speed``.
    n_strips : int
        Blade beam elements = aerodynamic strips (>= 2).
    n_rings : int
        Disk rings from bore to rim, bore excluded (>= 1).
    hub_radius, tip_radius, bore_radius : float
        Blade root (disk rim), blade tip and disk bore radii [m], bore < hub < tip.
    chord, thickness, stagger_deg : pair of float
        Hub and tip values (linear along the span; the thickness decreases
        quadratically: t = t_tip + (t_hub - t_tip)(1 - eta)^2).
    elastic_axis : float
        Torsion axis, semichords behind mid-chord (the centre of mass is at mid-chord).
    disk_thickness, rim_thickness : float
        Axial thickness of the disk web and of the rim ring [m].
    young, shear, density : float
        Material (titanium by default) [Pa, Pa, kg/m^3].

    Returns
    -------
    BladedDisk

    Examples
    --------
    >>> from flutter.cases import bladed_disk
    >>> case = bladed_disk()
    >>> case.geometry.n_blades, case.geometry.n_strips
    (22, 10)
    >>> h, alpha = case.blade_motion(11, 3)
    >>> h.shape
    (10, 3)
    """
    integer("n_sectors", n_sectors, 2)
    integer("n_strips", n_strips, 2)
    integer("n_rings", n_rings, 1)
    rpm = float(rpm)
    if not (np.isfinite(rpm) and rpm >= 0):
        raise ValueError(f"rpm must be a finite number >= 0, got {rpm!r}")
    rb, rh, rt = (positive(k, v) for k, v in (("bore_radius", bore_radius), ("hub_radius", hub_radius),
                                               ("tip_radius", tip_radius)))
    if not rb < rh < rt:
        raise ValueError(f"radii must satisfy bore_radius < hub_radius < tip_radius, got {rb}, {rh}, {rt}")
    pairs = {}
    for name, value in (("chord", chord), ("thickness", thickness)):
        v = np.asarray(value, dtype=float)
        if v.shape != (2,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise ValueError(f"{name} must be a pair (hub, tip) of positive numbers, got {value!r}")
        pairs[name] = v
    st = np.asarray(stagger_deg, dtype=float)
    if st.shape != (2,) or not np.all(np.abs(st) < 90):
        raise ValueError(f"stagger_deg must be a pair (hub, tip) of angles in (-90, 90) degrees, got {stagger_deg!r}")
    E, G, rho = (positive(k, v) for k, v in (("young", young), ("shear", shear), ("density", density)))
    td, tr = positive("disk_thickness", disk_thickness), positive("rim_thickness", rim_thickness)
    a = float(elastic_axis)
    if not -1 < a < 1:
        raise ValueError(f"elastic_axis must lie inside the chord (-1 < a < 1 semichords), got {elastic_axis!r}")

    N = int(n_sectors)
    beta = 2 * np.pi / N
    # ---------------------------------------------------------------- nodes
    ring_r = np.linspace(rb, rh, n_rings + 1)  # ring 0 = bore, clamped (no unknowns)
    nodes = []  # (r, theta)
    ring_nodes = {}
    for j in range(1, n_rings + 1):
        for side, th in (("left", -beta / 2), ("mid", 0.0), ("right", beta / 2)):
            ring_nodes[j, side] = len(nodes)
            nodes.append((ring_r[j], th))
    span = np.linspace(rh, rt, n_strips + 1)
    blade_nodes = [ring_nodes[n_rings, "mid"]]
    for r in span[1:]:
        blade_nodes.append(len(nodes))
        nodes.append((r, 0.0))
    nn = len(nodes)
    d = _NODE_DOFS * nn

    def pos(node):
        if node is None:
            return None
        r, th = nodes[node]
        return np.array([0.0, r * np.cos(th), r * np.sin(th)])

    mats = {k: sp.lil_matrix((d, d)) for k in ("K", "M", "Kg", "Ks")}

    def add(n1, n2, p1, p2, th1, th2, **props):
        Ke = _frame_element(p1, p2, th1, th2, **props)
        dofs = []
        keep = []
        for j, nd in enumerate((n1, n2)):
            if nd is not None:
                dofs.extend(range(6 * nd, 6 * nd + 6))
                keep.extend(range(6 * j, 6 * j + 6))
        keep = np.array(keep)
        for name, X in zip(("K", "M", "Kg", "Ks"), Ke):
            if np.any(X):
                mats[name][np.ix_(dofs, dofs)] += X[np.ix_(keep, keep)]

    ex = np.array([1.0, 0.0, 0.0])

    def rect(b_, h_):  # section (width b_ along y, height h_ along z): A, I_z (bending along y), I_y, J
        A = b_ * h_
        Iz = h_ * b_**3 / 12.0
        Iy = b_ * h_**3 / 12.0
        lo, hi = min(b_, h_), max(b_, h_)
        J = hi * lo**3 / 3.0 * (1.0 - 0.63 * lo / hi)
        return A, Iz, Iy, J

    # ---------------------------------------------------------------- disk
    dr = np.diff(ring_r)
    for j in range(1, n_rings + 1):
        r = ring_r[j]
        # ring band: axial thickness (web, or rim for the outer ring) x the radial step below it
        A, Iz, Iy, J = rect(tr if j == n_rings else td, dr[j - 1])  # y = axial, z = radial
        for s1, s2 in (("left", "mid"), ("mid", "right")):
            n1, n2 = ring_nodes[j, s1], ring_nodes[j, s2]
            props = dict(EA=E * A, EIz=E * Iz, EIy=E * Iy, GJ=G * J)
            if j == n_rings:  # rim ring carries its own mass
                props.update(mass=rho * A, inertia=rho * (Iz + Iy))
            add(n1, n2, pos(n1), pos(n2), nodes[n1][1], nodes[n2][1], y_axis=ex, **props)
        for side, share in (("left", 0.25), ("mid", 0.5), ("right", 0.25)):
            th = nodes[ring_nodes[j, side]][1]
            inner = ring_nodes[j - 1, side] if j > 1 else None
            p_in = np.array([0.0, ring_r[j - 1] * np.cos(th), ring_r[j - 1] * np.sin(th)])
            width = share * beta * 0.5 * (ring_r[j - 1] + r)
            A, Iz, Iy, J = rect(td, width)  # y = axial (thickness), z = circumferential
            add(inner, ring_nodes[j, side], p_in, pos(ring_nodes[j, side]), th, th, y_axis=ex,
                EA=E * A, EIz=E * Iz, EIy=E * Iy, GJ=G * J, mass=rho * A, inertia=rho * (Iz + Iy))

    # ---------------------------------------------------------------- blade
    def section(r):
        eta = (r - rh) / (rt - rh)
        c = pairs["chord"][0] + eta * (pairs["chord"][1] - pairs["chord"][0])
        t = pairs["thickness"][1] + (pairs["thickness"][0] - pairs["thickness"][1]) * (1 - eta) ** 2
        gam = np.deg2rad(st[0] + eta * (st[1] - st[0]))
        return c, t, gam

    def mass_per_length(r):
        c, t, _ = section(r)
        return rho * _BICONVEX[0] * c * t

    # centrifugal tension per unit Omega^2: T(r) = int_r^tip m(r') r' dr'
    fine = np.linspace(rh, rt, 2001)
    q = mass_per_length(fine) * fine
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(fine))])
    tension_at = lambda r: np.interp(r, fine, cum[-1] - cum)  # noqa: E731

    mid_r = 0.5 * (span[:-1] + span[1:])
    for e in range(n_strips):
        r1, r2 = span[e], span[e + 1]
        c, t, gam = section(mid_r[e])
        b = 0.5 * c
        A, I_flap, I_edge, J = _BICONVEX[0] * c * t, _BICONVEX[1] * c * t**3, _BICONVEX[2] * t * c**3, \
            _BICONVEX[3] * c * t**3
        n_vec = np.array([-np.sin(gam), 0.0, np.cos(gam)])  # at theta = 0: e_theta = Z, e_x = X
        x_cg = (0.0 - a) * b  # centre of mass aft of the torsion axis
        p1 = np.array([0.0, r1, 0.0])
        p2 = np.array([0.0, r2, 0.0])
        add(blade_nodes[e], blade_nodes[e + 1], p1, p2, 0.0, 0.0, y_axis=n_vec,
            EA=E * A, EIz=E * I_flap, EIy=E * I_edge, GJ=G * J, mass=rho * A, inertia=rho * (I_flap + I_edge),
            offset=(0.0, x_cg), tension=lambda xi, r1=r1, r2=r2: tension_at(r1 + xi * (r2 - r1)),
            polar2=(I_flap + I_edge) / A)

    K, M, Kg, Ks = (sp.csr_matrix(mats[k]) for k in ("K", "M", "Kg", "Ks"))
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    left = np.concatenate([np.arange(6 * ring_nodes[j, "left"], 6 * ring_nodes[j, "left"] + 6)
                           for j in range(1, n_rings + 1)])
    right = np.concatenate([np.arange(6 * ring_nodes[j, "right"], 6 * ring_nodes[j, "right"] + 6)
                            for j in range(1, n_rings + 1)])
    sector = CyclicSector(sym(K), sym(M), left=left, right=right, n_sectors=N, K_geometric=sym(Kg),
                          K_spin=sym(Ks))
    cs = [section(r) for r in mid_r]
    geometry = BladeGeometry(radius=mid_r, chord=np.array([c for c, _, _ in cs]),
                             stagger=np.array([g for _, _, g in cs]), elastic_axis=np.full(n_strips, a),
                             n_blades=N, span_stations=span)
    params = dict(n_sectors=N, rpm=rpm, n_strips=int(n_strips), n_rings=int(n_rings), hub_radius=rh,
                  tip_radius=rt, bore_radius=rb, chord=tuple(pairs["chord"]), thickness=tuple(pairs["thickness"]),
                  stagger_deg=tuple(st), elastic_axis=a, disk_thickness=td, rim_thickness=tr, young=E,
                  shear=G, density=rho)
    return BladedDisk(sector, geometry, rpm * np.pi / 30.0, blade_nodes, params)
