"""Cascade coefficients computed once and kept: the strips of a blade row reuse them.

The compressible cascade costs about 0.1 s per strip and phase angle on 16 reduced
frequencies, a blade row's table ten strips of it; a parameter study or a report that rebuilds
the same row pays that every time. A :class:`CoefficientStore` keeps the coefficients of each
(lattice, geometry, Mach, phase angle, pitch axis, k) it has seen, in memory and in an ``.npz``
file, and :func:`flutter.aero.strip_real_basis_table` (``store=``) looks them up before solving
a cascade. Only the strips' aerodynamics are kept: the table's projection on the blade's mode
shapes is always recomputed, so a table built from the store is the table of the modes at hand.

A lookup matches the scalar parameters and every reduced frequency to a relative
:data:`MATCH_RTOL` (1e-7): the k of a row's table come from its in-vacuo frequencies, which
differ between BLAS builds and thread counts by more than rounding (7e-10 relative on the
built-in bladed disk at phase number 1, one thread against two), and the coefficients at a k
that close differ by a relative ~1e-7 at most, 500 times less than the lattices' own
discretisation error (5e-5 at Mach 0, 3.5e-4 at Mach 0.5 with 200 panels against 400). A
lookup that does not match computes (and adds) the coefficients.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

__all__ = ["CoefficientStore"]

log = logging.getLogger("flutter.aero")

#: Relative tolerance of a lookup on the scalar parameters and the reduced frequencies (module notes).
MATCH_RTOL = 1e-7

#: Names of a stored entry's scalar parameters, in file order.
_FIELDS = ("compressible", "gap_chord", "stagger", "mach", "n_panels", "phase_angle", "pitch_axis")


class CoefficientStore:
    """Cascade coefficients by their inputs (see the module notes).

    Parameters
    ----------
    path : path-like, optional
        ``.npz`` file written by :meth:`save`, read at once (a missing file is an error:
        start with ``CoefficientStore()`` and save it).

    Attributes
    ----------
    hits, misses : int
        Lookups answered from the store, and not.

    Examples
    --------
    >>> import numpy as np
    >>> from flutter.aero import CoefficientStore, strip_real_basis_table
    >>> r = np.linspace(0.3, 0.5, 3)
    >>> h, alpha = np.ones((3, 1)), np.zeros((3, 1))
    >>> store = CoefficientStore()
    >>> args = (r, 0.1, 0.5, 0.0, h, alpha, 30, [0.0, 1.0], 2 * np.pi / 30)
    >>> a = strip_real_basis_table(*args, reference_chord=0.1, n_panels=40, store=store)
    >>> b = strip_real_basis_table(*args, reference_chord=0.1, n_panels=40, store=store)
    >>> len(store), store.hits, store.misses, bool(np.array_equal(a.A, b.A))
    (3, 3, 3, True)
    """

    def __init__(self, path=None):
        self._params = []  # (7,) float rows, _FIELDS
        self._k = []  # (nk,) arrays
        self._C = []  # (nk, 2, 2) complex arrays
        self.hits = 0
        self.misses = 0
        if path is not None:
            self._read(Path(path))

    def __len__(self):
        return len(self._params)

    def __repr__(self):
        return f"CoefficientStore({len(self)} entries, {self.hits} hits, {self.misses} misses)"

    @staticmethod
    def key(compressible, gap_chord, stagger, mach, n_panels, phase_angle, pitch_axis):
        """The scalar parameters of an entry as one float row, shape (7,)."""
        return np.array([float(bool(compressible)), gap_chord, stagger, mach, n_panels, phase_angle, pitch_axis],
                        dtype=float)

    def lookup(self, key, k):
        """Stored coefficients, shape (nk, 2, 2), of ``key`` (:meth:`key`) at ``k``, or None."""
        k = np.asarray(k, dtype=float)
        for p, kk, C in zip(self._params, self._k, self._C):
            if kk.shape == k.shape and _close(p, key) and _close(kk, k):
                self.hits += 1
                return C.copy()
        self.misses += 1
        return None

    def add(self, key, k, C):
        """Keep ``C`` (nk, 2, 2) as the coefficients of ``key`` at ``k`` (nk,)."""
        k = np.array(k, dtype=float)
        C = np.array(C, dtype=complex)
        if C.shape != (k.size, 2, 2):
            raise ValueError(f"C must have shape ({k.size}, 2, 2) for {k.size} reduced frequencies, got {C.shape}")
        self._params.append(np.asarray(key, dtype=float).copy())
        self._k.append(k)
        self._C.append(C)

    def entries(self):
        """Every entry as (dict of the scalar parameters, k, C), in the order added."""
        for p, k, C in zip(self._params, self._k, self._C):
            yield dict(zip(_FIELDS, (bool(p[0]), *p[1:4], int(p[4]), *p[5:]))), k.copy(), C.copy()

    def save(self, path):
        """Write the store to ``path`` (``.npz``; written in full or not at all)."""
        from rfa.io import atomic_write

        arrays = {"fields": np.array(_FIELDS), "params": np.array(self._params, dtype=float).reshape(-1, len(_FIELDS)),
                  "n_k": np.array([k.size for k in self._k], dtype=int),
                  "k": np.concatenate(self._k) if self._k else np.zeros(0),
                  "C": np.concatenate(self._C) if self._C else np.zeros((0, 2, 2), complex)}
        with atomic_write(path, "wb") as f:
            np.savez_compressed(f, **arrays)

    def _read(self, path):
        from rfa.io import read_npz

        data = read_npz(path, ("fields", "params", "n_k", "k", "C"), "cascade coefficient store")
        if tuple(str(x) for x in data["fields"]) != _FIELDS:
            raise ValueError(f"{path}: not a cascade coefficient store of this version (fields "
                             f"{[str(x) for x in data['fields']]}, expected {list(_FIELDS)})")
        ends = np.cumsum(data["n_k"])
        if data["params"].shape != (ends.size, len(_FIELDS)) or (ends.size and ends[-1] != data["k"].size) \
                or data["C"].shape != (data["k"].size, 2, 2):
            raise ValueError(f"{path}: inconsistent cascade coefficient store (params {data['params'].shape}, "
                             f"{data['k'].size} k, C {data['C'].shape})")
        for p, lo, hi in zip(data["params"], ends - data["n_k"], ends):
            self.add(p, data["k"][lo:hi], data["C"][lo:hi])


def _close(a, b):
    return bool(np.all(np.abs(a - b) <= MATCH_RTOL * np.maximum(np.abs(a), np.abs(b))))
