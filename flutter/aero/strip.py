r"""Strip theory over a blade span with the flat-plate cascade: modal GAF tables per phase number.

The cascade is the incompressible vortex lattice (:mod:`flutter.aero.cascade`) or, with a
Mach number ``mach`` > 0, the compressible acoustic-mode lattice
(:mod:`flutter.aero.compressible_cascade`); both share the conventions below.

The blade is cut into strips at radii :math:`r_i`; strip i is a two-dimensional cascade of
flat plates (chord :math:`c_i`, stagger :math:`\xi_i`, gap :math:`s_i = 2\pi r_i / N_b`)
whose blades move in plunge :math:`h(r_i)` and pitch :math:`\alpha(r_i)` about the
elastic axis :math:`a_i`. A mode shape enters only through these two functions of r.

Sign convention (paper Eq. 31-32): the generalized aerodynamic force of the motion
:math:`q\,e^{i\omega t}` is :math:`-\tfrac12\rho V^2 A(ik)\,q`, with, for the real vectors
:math:`W_i = (h_i, \alpha_i)`,

.. math::
    A_{ij}(ik) = -\int \Big[ h_i\, c\,\big(C_{Lh}\tfrac{h_j}{b} + C_{L\alpha}\alpha_j\big)
                 + \alpha_i\, c^2 \big(C_{Mh}\tfrac{h_j}{b} + C_{M\alpha}\alpha_j\big) \Big]\, dr,

the cascade coefficients :math:`C_{..}` (:mod:`flutter.aero.cascade`) evaluated at the
strip's own reduced frequency. The integral is the virtual work of the lift (along h) and of
the nose-up moment (along alpha) per unit span; it uses trapezoidal weights over the
stations unless weights are given.

Reduced frequencies
-------------------
The tables use :math:`k = \omega c_{ref} / V` with a reference chord :math:`c_{ref}` (the
table's ``reference_length``); the cascade at strip i runs at its own
:math:`k_i = \omega b_i / V = k\, c_i / (2 c_{ref})` (semichord :math:`b_i = c_i/2`).
V is the inflow speed, used at all strips (no local relative velocity: the section speed
of a rotating blade row is not modelled).

Phase angle
-----------
``phase_angle`` is the cascade's sigma: the blade displaced by +g (on the side its lift
points to, see :mod:`flutter.aero.cascade`) moves like the reference blade times
:math:`e^{i\sigma}`. For a bladed disk whose sector k + 1 is that neighbour, the phase
number n gives :math:`\sigma = \sigma_n = 2\pi n / N` (Eq. 3, 27); if sector k + 1 is on
the other side, :math:`\sigma = -\sigma_n`.
"""

from __future__ import annotations

import numpy as np

from rfa import GAFTable

from ._checks import check_mach
from .cascade import FlatPlateCascade
from .compressible_cascade import CompressibleCascade, cut_on_frequency, cut_on_modes

__all__ = ["strip_real_basis_table", "strip_complex_mode_table", "strip_weights", "strip_cut_on"]


def strip_weights(radius):
    """Trapezoidal integration weights over the span stations, shape (ns,).

    Parameters
    ----------
    radius : array_like, shape (ns,)
        Strictly increasing radii, ns >= 2.
    """
    r = np.asarray(radius, dtype=float)
    if r.ndim != 1 or r.size < 2:
        raise ValueError(f"radius must be a 1-D array of at least 2 span stations, got shape {r.shape}")
    if not np.all(np.isfinite(r)) or np.any(r <= 0) or np.any(np.diff(r) <= 0):
        raise ValueError(f"radius must be finite, positive and strictly increasing, got {r.tolist()}")
    dr = np.diff(r)
    w = np.zeros_like(r)
    w[:-1] += 0.5 * dr
    w[1:] += 0.5 * dr
    return w


def _station_array(name, value, ns, positive=False):
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(ns, float(a))
    if a.shape != (ns,):
        raise ValueError(f"{name} must have one value per span station, shape ({ns},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values: {a.tolist()}")
    if positive and np.any(a <= 0):
        raise ValueError(f"{name} must be > 0 at every station, got {a.tolist()}")
    return a


def _shapes(name, value, ns, dtype):
    a = np.asarray(value)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != ns:
        raise ValueError(f"{name} must have shape ({ns}, n_vectors): one row per span station, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name} contains non-finite values (first at station {bad[0]}, vector {bad[1]})")
    if dtype is float and np.iscomplexobj(a):
        raise ValueError(f"{name} must be real for a real-basis table; use strip_complex_mode_table for complex modes")
    return a.astype(dtype)


def _cascade(gap_chord, stagger, mach, n_panels):
    """The cascade model of a strip: the incompressible lattice at M = 0, the compressible one above."""
    if mach == 0:
        return FlatPlateCascade(gap_chord, stagger, n_panels=n_panels)
    return CompressibleCascade(gap_chord, stagger, mach, n_panels=n_panels)


def _strip_table(radius, chord, stagger, elastic_axis, h, alpha, n_blades, k, phase_angle,
                 reference_chord, weights, n_panels, dtype, mach=0.0, store=None):
    r = np.asarray(radius, dtype=float)
    w = strip_weights(r) if weights is None else None
    ns = r.size
    if weights is not None:
        w = _station_array("weights", weights, ns)
        if np.any(w < 0):
            raise ValueError("weights must be >= 0 (span lengths of the strips)")
        if r.ndim != 1 or not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise ValueError(f"radius must be a 1-D array of finite positive radii, got {r.tolist()}")
    c = _station_array("chord", chord, ns, positive=True)
    xi = _station_array("stagger", stagger, ns)
    ea = _station_array("elastic_axis", elastic_axis, ns)
    if isinstance(n_blades, bool) or int(n_blades) != n_blades or n_blades < 1:
        raise ValueError(f"n_blades must be a positive integer, got {n_blades!r}")
    H = _shapes("h", h, ns, dtype)
    Al = _shapes("alpha", alpha, ns, dtype)
    if H.shape != Al.shape:
        raise ValueError(f"h and alpha must have the same shape, got {H.shape} and {Al.shape}")
    k = np.asarray(k, dtype=float)
    if k.ndim != 1 or k.size == 0 or not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ValueError(f"k must be a non-empty 1-D array of finite reduced frequencies >= 0, got {k!r}")
    sigma = float(phase_angle)
    if not np.isfinite(sigma):
        raise ValueError(f"phase_angle must be a finite angle in radians, got {phase_angle!r}")
    c_ref = float(reference_chord)
    if not (np.isfinite(c_ref) and c_ref > 0):
        raise ValueError(f"reference_chord must be a positive length, got {reference_chord!r}")
    mach = check_mach(mach, "strip theory")
    nv = H.shape[1]
    A = np.zeros((k.size, nv, nv), dtype=complex)
    for i in range(ns):
        if w[i] == 0:
            continue
        gap = 2.0 * np.pi * r[i] / int(n_blades)
        b = 0.5 * c[i]
        ks = k * b / c_ref
        key = None if store is None else store.key(mach > 0, gap / c[i], xi[i], mach, n_panels, sigma, ea[i])
        C = None if store is None else store.lookup(key, ks)
        if C is None:
            C = _cascade(gap / c[i], xi[i], mach, n_panels).coefficients(ks, [sigma], pitch_axis=ea[i])[:, 0]
            if store is not None:
                store.add(key, ks, C)  # (nk, 2, 2)
        # force per unit span of motion j: (lift, moment) = [c (C_L.), c^2 (C_M.)] @ [h_j / b, alpha_j]
        motion = np.stack([H[i] / b, Al[i]])  # (2, nv)
        load = np.einsum("kab,bj->kaj", C, motion) * np.array([c[i], c[i] ** 2])[None, :, None]
        proj = np.stack([H[i], Al[i]])  # (2, nv) real vectors: no conjugation (Eq. 34)
        A -= w[i] * np.einsum("ai,kaj->kij", proj, load)
    return k, A


def strip_real_basis_table(radius, chord, stagger, elastic_axis, h, alpha, n_blades, k, phase_angle, *,
                           reference_chord, weights=None, labels=None, n_panels=200, meta=None, mach=0.0,
                           store=None):
    r"""GAF table on real blade vectors by cascade strip theory (paper Eq. 28-32, 34).

    Parameters
    ----------
    radius : array_like, shape (ns,)
        Span stations, m, increasing.
    chord : array_like, shape (ns,)
        Blade chord at each station, m.
    stagger : array_like, shape (ns,)
        Stagger angle, rad, in (-pi/2, pi/2) (sign convention of :mod:`flutter.aero.cascade`).
    elastic_axis : array_like, shape (ns,)
        Torsion axis, semichords behind mid-chord.
    h, alpha : array_like, shape (ns, nv), real
        Plunge of the torsion axis along the lift [m] and nose-up torsion [rad] of each of the
        nv real vectors (for complex modes U: ``[Re U, Im U]``, nv = 2m).
    n_blades : int
        Number of blades; gap 2 pi r / n_blades.
    k : array_like, shape (nk,)
        Reduced frequencies omega c_ref / V, >= 0 (include 0 for the steady terms).
    phase_angle : float
        Cascade inter-blade phase angle sigma, rad (module notes for the mapping to n).
    reference_chord : float
        c_ref, m: the table's reference length.
    weights : array_like, shape (ns,), optional
        Span integration weights, m; default :func:`strip_weights` (trapezoidal).
    labels : sequence of str, optional
        Names of the nv vectors.
    n_panels : int, optional
        Vortex-lattice panels per strip.
    meta : dict, optional
        Added to the table's meta.
    mach : float, optional
        Mach number of the flow at every strip: 0 (default) uses the incompressible vortex
        lattice (:class:`flutter.aero.cascade.FlatPlateCascade`), 0 < M < 1 the compressible
        cascade (:class:`flutter.aero.compressible_cascade.CompressibleCascade`), and the
        table's meta then lists the duct-mode cut-on frequencies inside the table's k range
        (``meta["cut_on"]``: strip, duct mode m, k in the table's units).
    store : flutter.aero.CoefficientStore, optional
        Strip coefficients computed before are taken from it, and the others added to it
        (the projection on h and alpha is always recomputed).

    Returns
    -------
    rfa.GAFTable
        Shape (nk, nv, nv); entry (i, j) is the generalized force on vector i of the motion of
        vector j, in the paper sign convention (module notes).
    """
    k, A = _strip_table(radius, chord, stagger, elastic_axis, h, alpha, n_blades, k, phase_angle,
                        reference_chord, weights, n_panels, float, mach, store)
    info = {"source": "flat-plate cascade strip theory", "phase_angle": float(phase_angle),
            "n_blades": int(n_blades), "n_panels": int(n_panels), "reference_chord": float(reference_chord),
            "mach": float(mach)}
    if mach > 0:
        info["cut_on"] = strip_cut_on(radius, chord, stagger, n_blades, k, phase_angle, mach,
                                      reference_chord=reference_chord)
    info.update(meta or {})
    return GAFTable(k, A, reference_length=float(reference_chord), labels=labels, meta=info)


def strip_complex_mode_table(radius, chord, stagger, elastic_axis, h, alpha, n_blades, k, phase_angle, *,
                             reference_chord, weights=None, labels=None, n_panels=200, meta=None, mach=0.0,
                             store=None):
    r"""Complex-mode GAF table (Eq. 33) by way of the real-basis table of Eq. 34.

    Parameters are those of :func:`strip_real_basis_table`, except

    h, alpha : array_like, shape (ns, m), complex
        Plunge and torsion of the m complex modes of the phase number.
    labels : sequence of str, optional
        Names of the m complex modes.

    Returns
    -------
    rfa.GAFTable
        Shape (nk, m, m): :math:`U^H F(U)` assembled by
        :func:`flutter.cyclic.complex_mode_table` from the 2m x 2m table on
        ``[Re U, Im U]``.

    Examples
    --------
    >>> import numpy as np
    >>> from flutter.aero.strip import strip_complex_mode_table
    >>> r = np.linspace(0.3, 0.5, 5)
    >>> h = np.outer((r - 0.3) / 0.2, [1.0 + 0.5j])
    >>> tab = strip_complex_mode_table(r, 0.1, 0.5, 0.0, h, 0 * h, 30, [0.0, 1.0], 2 * np.pi / 30,
    ...                                reference_chord=0.1, n_panels=40)
    >>> tab.A.shape
    (2, 1, 1)
    """
    from ..cyclic import complex_mode_table  # the one implementation of Eq. 33

    H = _shapes("h", h, np.asarray(radius).size, complex)
    Al = _shapes("alpha", alpha, np.asarray(radius).size, complex)
    m = H.shape[1]
    names = [f"U{i + 1}" for i in range(m)] if labels is None else [str(x) for x in labels]
    if len(names) != m:
        raise ValueError(f"labels has {len(names)} names for {m} complex modes")
    real = strip_real_basis_table(
        radius, chord, stagger, elastic_axis, np.hstack([H.real, H.imag]), np.hstack([Al.real, Al.imag]),
        n_blades, k, phase_angle, reference_chord=reference_chord, weights=weights,
        labels=[f"Re {x}" for x in names] + [f"Im {x}" for x in names], n_panels=n_panels, meta=meta, mach=mach,
        store=store)
    return complex_mode_table(real, labels=names)


def strip_cut_on(radius, chord, stagger, n_blades, k, phase_angle, mach, *, reference_chord):
    """Duct modes of each strip's cascade that cut on inside the range of a table's k (Eq. 6 of
    :mod:`flutter.aero.compressible_cascade`).

    Parameters
    ----------
    radius, chord, stagger : array_like, shape (ns,)
    n_blades : int
    k : array_like, shape (nk,)
        Table reduced frequencies omega c_ref / V.
    phase_angle : float
    mach : float
    reference_chord : float

    Returns
    -------
    list of dict
        ``{"strip": i, "mode": m, "k": k_m}`` for every duct mode m of strip i whose cut-on
        frequency, in the table's units (:math:`k = 2 c_{ref} k_b / c_i`), lies in
        (0, max k]; ascending in k. Empty at M = 0.
    """
    r = np.asarray(radius, dtype=float)
    ns = r.size
    c = _station_array("chord", chord, ns, positive=True)
    xi = _station_array("stagger", stagger, ns)
    k = np.asarray(k, dtype=float)
    out = []
    if mach == 0 or k.size == 0:
        return out
    for i in range(ns):
        gap_chord = 2.0 * np.pi * r[i] / int(n_blades) / c[i]
        kb_max = float(k.max()) * 0.5 * c[i] / float(reference_chord)
        m = cut_on_modes(kb_max, phase_angle, gap_chord, xi[i], mach)
        kc = cut_on_frequency(phase_angle, m, gap_chord, xi[i], mach) * 2.0 * float(reference_chord) / c[i]
        for mm, kk in zip(m, kc):
            if 0 < kk <= k.max():
                out.append({"strip": i, "mode": int(mm), "k": float(kk)})
    return sorted(out, key=lambda e: e["k"])
