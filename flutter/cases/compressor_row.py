r"""The built-in compressor blade row: bladed-disk sector + cascade strip aerodynamics.

A stand-in for the paper's 22-blade compressor, Case 2 (Tran et al. 2003, section 6.2):
the structure is :func:`flutter.cases.bladed_disk` at 4516.8 rpm, the aerodynamics are
flat-plate cascade strips (:mod:`flutter.aero.strip`) moved by the blade shapes of the
complex modes of each phase number.

Nominal flow (paper Case 2): inlet Mach number 0.5 from total conditions 288 K and
101 325 Pa, i.e. static temperature 274.3 K, static pressure 85.4 kPa, density
**1.085 kg/m^3** and speed of sound 332 m/s, inflow **V = 166 m/s**; the speed range of the
flutter diagrams is 100-250 m/s. The strips are compressible flat-plate cascades
(:mod:`flutter.aero.compressible_cascade`) at the inlet Mach number ``mach`` (0.5 like the
paper), or the incompressible vortex lattice (:mod:`flutter.aero.cascade`) with
``mach=0``; both use the inflow speed V at every strip (no local relative velocity).

The Mach number is that of the tables: like the paper's, they are computed once at the
nominal flow and used over the whole speed range of a flutter diagram, so only the nominal
point V = 166 m/s is aerodynamically consistent (at other speeds the table's Mach number is
not V / a). Within the table's k range some duct modes of some strips cut on (acoustic
resonances): ``table.meta["cut_on"]`` lists them (strip, duct mode, table k); the table is
continuous there with a square-root cusp (:mod:`flutter.aero.compressible_cascade`).

Reduced frequency
-----------------
Tables use the reference length :math:`c_{ref}` = the blade chord at the mid-span radius
(``case.reference_length``) and :math:`k = \omega c_{ref} / V`; each strip runs its cascade
at :math:`k_i = \omega b_i / V = k\,c_i/(2 c_{ref})`.

Phase angle mapping
-------------------
In the bladed disk, sector k + 1 is sector k turned by +2 pi / N and lies on the side
the blade's lift points to; blade k moves like blade 0 times :math:`e^{ik\sigma_n}`
(Eq. 3, 27). The cascade of :mod:`flutter.aero.cascade` puts blade j = +1 on that same
side, at the gap vector :math:`s(\sin\gamma, \cos\gamma)` in chord axes (gamma the
bladed disk's stagger from the engine axis, which is the cascade stagger xi), moving
like blade 0 times :math:`e^{i\sigma}`. Hence :math:`\sigma = \sigma_n = 2\pi n/N` with
no sign change, and phase numbers n > N/2 are the negative angles :math:`\sigma_n - 2\pi`.
"""

from __future__ import annotations

import numpy as np

from rfa import GAFTable
from rfa.checks import integer

from ..aero._checks import check_mach
from ..aero.strip import strip_complex_mode_table, strip_real_basis_table
from .bladed_disk import bladed_disk

__all__ = ["CompressorRow", "compressor_row", "inlet_density"]

_R_AIR = 287.05
_GAMMA = 1.4


def inlet_density(mach=0.5, total_temperature=288.0, total_pressure=101325.0):
    """Static density (kg/m^3) and speed (m/s) of an isentropic inlet at the given Mach number.

    Parameters
    ----------
    mach : float
        Inlet Mach number, >= 0.
    total_temperature, total_pressure : float
        K and Pa, > 0.

    Returns
    -------
    (float, float)
        Density and flow speed.

    Examples
    --------
    >>> rho, V = inlet_density()
    >>> round(rho, 3), round(V, 1)
    (1.085, 166.0)
    """
    for name, v in (("total_temperature", total_temperature), ("total_pressure", total_pressure)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    if not (np.isfinite(mach) and mach >= 0):
        raise ValueError(f"mach must be a finite number >= 0, got {mach!r}")
    ratio = 1.0 + 0.5 * (_GAMMA - 1.0) * mach**2
    T = total_temperature / ratio
    p = total_pressure / ratio ** (_GAMMA / (_GAMMA - 1.0))
    return float(p / (_R_AIR * T)), float(mach * np.sqrt(_GAMMA * _R_AIR * T))


class CompressorRow:
    """The compressor-row case; build it with :func:`compressor_row`.

    Attributes
    ----------
    disk : flutter.cases.bladed_disk.BladedDisk
        The structure (sector, geometry, blade shapes).
    geometry : BladeGeometry
        Strips: radius, chord, stagger, elastic_axis, n_blades, span widths.
    n_blades : int
    density : float
        Air density at the inlet, kg/m^3 (the tables' and the systems' density).
    nominal_speed : float
        Inflow speed of the paper's Case 2, m/s.
    speed_range : (float, float)
        Speeds of the flutter diagrams, m/s.
    reference_length : float
        Chord at the reference radius, m (k = omega c_ref / V).
    reference_radius : float
        Radius where the reference chord is taken (mid-span), m.
    n_modes : int
        Default number of modes per phase number.
    modes : tuple of int or None
        Sector modes kept at every phase number (indices in ascending frequency), or
        None for the lowest ``n_modes``.
    rotation_speed : float
        rad/s.
    mach : float
        Mach number of the cascade tables (0: incompressible lattice).
    store : flutter.aero.CoefficientStore or None
        Strip cascade coefficients the tables reuse and extend (None: every table solves its
        strips' cascades).
    """

    def __init__(self, disk, density, nominal_speed, speed_range, n_modes, n_panels, modes=None, mach=0.5,
                 store=None):
        self.disk = disk
        self.mach = float(mach)
        self.geometry = disk.geometry
        self.n_blades = int(self.geometry.n_blades)
        self.density = float(density)
        self.nominal_speed = float(nominal_speed)
        self.speed_range = (float(speed_range[0]), float(speed_range[1]))
        self.modes = None if modes is None else tuple(int(i) for i in modes)
        self.n_modes = int(n_modes) if modes is None else len(self.modes)
        self.n_panels = int(n_panels)
        self.rotation_speed = disk.rotation_speed
        span = self.geometry.span_stations
        self.reference_radius = float(0.5 * (span[0] + span[-1]))
        self.reference_length = float(np.interp(self.reference_radius, self.geometry.radius, self.geometry.chord))
        self.store = store
        self._modes = {}

    def __repr__(self):
        return (f"CompressorRow(n_blades={self.n_blades}, rpm={self.rotation_speed * 30 / np.pi:.1f}, "
                f"V={self.nominal_speed:g} m/s, rho={self.density:.4g} kg/m^3, M={self.mach:g}, "
                f"c_ref={self.reference_length:g} m)")

    # ------------------------------------------------------------------ helpers
    def _check_n(self, n):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n < self.n_blades:
            raise ValueError(f"phase number n must be an integer in [0, {self.n_blades - 1}], got {n!r}")
        return int(n)

    def _count(self, count):
        if self.modes is not None and count is not None and count != len(self.modes):
            raise ValueError(f"this case keeps the sector modes {list(self.modes)}: count must be None or "
                             f"{len(self.modes)}, got {count!r}")
        count = self.n_modes if count is None else count
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ValueError(f"count must be a positive integer number of modes, got {count!r}")
        return int(count)

    def _shapes(self, n, count):
        key = (n, count)
        if key not in self._modes:
            kept, select = self._selection(count)
            omega, U = self.disk.modes(n, kept, select=select)
            h, alpha = self.disk.blade_shapes(U)
            self._modes[key] = (omega, h, alpha)
        return self._modes[key]

    def _selection(self, count):
        """(count, select) arguments of the bladed disk for ``count`` kept modes."""
        return (count, None) if self.modes is None else (None, list(self.modes))

    def _labels(self, n, count):
        """Coordinate names n<phase>m<sector mode number>, as in the systems of :meth:`system`."""
        kept = range(count) if self.modes is None else self.modes
        return [f"n{n}m{j + 1}" for j in kept]

    def phase_angle(self, n):
        """Inter-blade phase angle sigma_n = 2 pi n / N (rad) of phase number n."""
        return 2.0 * np.pi * self._check_n(n) / self.n_blades

    def frequencies(self, n, count=None):
        """In-vacuo frequencies (rad/s, ascending) of the first ``count`` modes of phase number n."""
        return self._shapes(self._check_n(n), self._count(count))[0].copy()

    def blade_motion(self, n, count=None):
        """(h, alpha), each (ns, count) complex: blade shapes of the complex modes (see bladed_disk)."""
        _, h, alpha = self._shapes(self._check_n(n), self._count(count))
        return h.copy(), alpha.copy()

    def default_k(self, n, count=None, n_k=16):
        """Reduced-frequency grid covering the modes over the speed range.

        k = 0, then ``n_k - 1`` points geometrically spaced from half of omega_1 c / V_max
        to 1.5 omega_m c / V_min (omega_1, omega_m the lowest and highest in-vacuo
        frequencies of the first ``count`` modes of phase number n).

        Returns
        -------
        ndarray, shape (n_k,)
        """
        if isinstance(n_k, bool) or int(n_k) != n_k or n_k < 3:
            raise ValueError(f"n_k must be an integer >= 3, got {n_k!r}")
        omega = self.frequencies(n, count)
        c = self.reference_length
        lo = 0.5 * omega[0] * c / self.speed_range[1]
        hi = 1.5 * omega[-1] * c / self.speed_range[0]
        return np.concatenate([[0.0], np.geomspace(lo, hi, int(n_k) - 1)])

    # ------------------------------------------------------------------ public
    def system(self, n, count=None, rotation_speed=None):
        """AeroelasticSystem of phase number n (Eq. 16), with the tables' c_ref and the inlet density.

        Parameters
        ----------
        n : int
            Phase number, 0 <= n < N.
        count : int, optional
            Number of modes, default :attr:`n_modes`.
        rotation_speed : float, optional
            rad/s; only the case's own (the default) is accepted: the tables of :meth:`gaf`
            are projected on the modes at that speed, and a system on the modes of another
            speed would not share their coordinates. Build ``compressor_row(rpm=...)`` for
            another rotation speed.
        """
        n, count = self._check_n(n), self._count(count)
        if rotation_speed is not None and not np.isclose(rotation_speed, self.rotation_speed, rtol=1e-12, atol=0):
            raise ValueError(
                f"rotation_speed {rotation_speed!r} rad/s differs from the case's {self.rotation_speed:.6g} rad/s, "
                "on whose modes the GAF tables are computed; build compressor_row(rpm=...) for another speed")
        count, select = self._selection(count)
        return self.disk.system(n, count, reference_length=self.reference_length, density=self.density,
                                select=select)

    def real_basis_gaf(self, n, k=None, count=None):
        """The 2m x 2m table of Eq. 34 on the real vectors [Re U, Im U] of phase number n.

        Same arguments as :meth:`gaf`; :func:`flutter.cyclic.complex_mode_table` of it is
        :meth:`gaf`.
        """
        n, count = self._check_n(n), self._count(count)
        k = self.default_k(n, count) if k is None else np.asarray(k, dtype=float)
        _, h, alpha = self._shapes(n, count)
        g = self.geometry
        names = self._labels(n, count)
        return strip_real_basis_table(
            g.radius, g.chord, g.stagger, g.elastic_axis, np.hstack([h.real, h.imag]),
            np.hstack([alpha.real, alpha.imag]), self.n_blades, k, self.phase_angle(n),
            reference_chord=self.reference_length, weights=g.strip_width,
            labels=[f"Re {x}" for x in names] + [f"Im {x}" for x in names], n_panels=self.n_panels,
            meta={"case": "compressor_row", "phase_number": n, "density": self.density}, mach=self.mach,
            store=self.store)

    def gaf(self, n, k=None, count=None):
        r"""Complex-mode GAF table of phase number n by cascade strip theory (Eq. 33-34).

        Parameters
        ----------
        n : int
            Phase number, 0 <= n < N; inter-blade phase angle 2 pi n / N.
        k : array_like, optional
            Reduced frequencies omega c_ref / V (>= 0, increasing); default :meth:`default_k`.
        count : int, optional
            Number of modes, default :attr:`n_modes`.

        Returns
        -------
        rfa.GAFTable
            (nk, count, count), reference length :attr:`reference_length`, paper sign
            convention (force :math:`-\tfrac12\rho V^2 A q`), Hermitian projection on the
            mass-normalised modes of :meth:`system`; ``meta["mach"]`` and, for M > 0,
            ``meta["cut_on"]`` (:func:`flutter.aero.strip.strip_cut_on`).
        """
        n, count = self._check_n(n), self._count(count)
        k = self.default_k(n, count) if k is None else np.asarray(k, dtype=float)
        _, h, alpha = self._shapes(n, count)
        g = self.geometry
        tab = strip_complex_mode_table(
            g.radius, g.chord, g.stagger, g.elastic_axis, h, alpha, self.n_blades, k, self.phase_angle(n),
            reference_chord=self.reference_length, weights=g.strip_width,
            labels=self._labels(n, count), n_panels=self.n_panels,
            meta={"case": "compressor_row", "phase_number": n, "density": self.density,
                  "nominal_speed": self.nominal_speed, "rpm": self.rotation_speed * 30 / np.pi}, mach=self.mach,
            store=self.store)
        return tab


def compressor_row(n_blades=22, *, rpm=4516.8, inflow_speed=166.0, density=None, speed_range=(100.0, 250.0),
                   n_modes=3, n_panels=200, modes=None, mach=0.5, store=None, **disk_options):
    """Build the compressor blade-row case (paper Case 2 conditions by default).

    Parameters
    ----------
    n_blades : int
        Blades/sectors N (22).
    rpm : float
        Rotation speed, rev/min (Case 2: 4516.8).
    inflow_speed : float
        Nominal inflow speed, m/s (the paper's 166 m/s, the Mach 0.5 inlet speed).
    density : float, optional
        Air density, kg/m^3; default the inlet static density (1.085).
    speed_range : (float, float)
        Speeds of the flutter diagrams, m/s, 0 < V_min < V_max.
    n_modes : int
        Default modes per phase number: the lowest ``n_modes`` sector modes.
    modes : sequence of int, optional
        Instead, the indices (in ascending frequency, from 0) of the sector modes kept at
        every phase number, e.g. ``(0, 2, 3)`` for the blade's 1F, 2F and 1T of the
        default disk at phase numbers 0 and 1 (the paper's basis), skipping the blade's
        first edgewise mode, coupled with the disk, that lies between 1F and 2F there and
        that flat-plate strips hardly load. The order of the modes changes with the
        phase number (from n = 3 the edgewise mode lies above 2F): check the kept modes
        with :meth:`CompressorRow.frequencies` for other phase numbers.
    n_panels : int
        Lattice panels per strip.
    mach : float
        Mach number of the strip cascades, 0 <= mach < 1: 0.5 (default) is the paper's inlet
        Mach number, 0 selects the incompressible vortex lattice (the previous model). It
        selects the aerodynamics only: density and inflow speed are their own arguments.
    store : flutter.aero.CoefficientStore, optional
        Strip cascade coefficients computed before (:attr:`CompressorRow.store`): the tables
        take the strips they hold from it and add the others.
    **disk_options
        Passed to :func:`flutter.cases.bladed_disk` (n_strips, chord, stagger_deg, ...).

    Returns
    -------
    CompressorRow

    Examples
    --------
    >>> from flutter.cases.compressor_row import compressor_row
    >>> case = compressor_row()
    >>> round(case.density, 3), case.nominal_speed, case.reference_length, case.mach
    (1.085, 166.0, 0.12, 0.5)
    """
    density = inlet_density()[0] if density is None else density
    for name, v in (("density", density), ("inflow_speed", inflow_speed)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    lo, hi = (float(x) for x in speed_range)
    if not (0 < lo < hi and np.isfinite(hi)):
        raise ValueError(f"speed_range must be (V_min, V_max) with 0 < V_min < V_max, got {speed_range!r}")
    integer("n_modes", n_modes)
    if integer("n_panels", n_panels, 2) % 2:
        raise ValueError(f"n_panels must be even (the lattice is extrapolated from n_panels/2), got {n_panels!r}")
    check_mach(mach, "the cascade strip theory")
    disk = bladed_disk(n_blades, rpm=rpm, **disk_options)
    return CompressorRow(disk, density, inflow_speed, (lo, hi), n_modes, n_panels, modes=modes, mach=mach,
                         store=store)
