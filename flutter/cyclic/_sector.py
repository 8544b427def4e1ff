r"""Reference sector of a structure with cyclic symmetry (paper section 2, Eq. 3-16).

Frontier convention
-------------------
The N sectors :math:`S_0 \dots S_{N-1}` follow each other in the positive
circumferential direction: :math:`S_{k+1}` is :math:`S_k` rotated by
:math:`\beta = 2\pi/N`. The *right* frontier of :math:`S_k` is the *left* frontier
of :math:`S_{k+1}`. A travelling wave of phase number n satisfies the cyclic symmetry
equation (Eq. 3) :math:`u(S_k) = u(S_0)\, e^{i k \sigma_n}`, :math:`\sigma_n = n\beta`,
so on the reference sector

.. math:: u|_{\mathrm{right}} = u|_{\mathrm{left}}\; e^{i\sigma_n},

The paper writes the frontier condition (Eq. 4, 7, 12) as
:math:`u|_{L_l} = u|_{L_r} e^{i\sigma_n}`, which agrees with Eq. 3 when its left frontier
is the one shared with :math:`S_{k+1}`; here the names follow the sector order instead
(right frontier shared with :math:`S_{k+1}`), so the condition reads as above. Both give
the same travelling waves :math:`u(S_k) = U e^{ik\sigma_n}`, the property the
aerodynamics (inter-blade phase angle sigma_n, Eq. 27) rely on. Frontier degrees of
freedom must be expressed in the cylindrical (rotating with the sector) frame, as in
the paper.
"""

from __future__ import annotations

import logging
import numbers

import numpy as np
import scipy.sparse as sp

from rfa.checks import integer

from .._system import AeroelasticSystem
from ._eigen import check_symmetric, frequencies, lowest_modes

__all__ = ["CyclicSector"]

log = logging.getLogger(__name__)


def _matrix(name, X, n=None):
    """Validate a real square matrix (dense ndarray or scipy.sparse)."""
    if sp.issparse(X):
        X = sp.csr_matrix(X)
        if not np.issubdtype(X.dtype, np.number) or np.iscomplexobj(X):
            raise ValueError(f"{name} must be a real matrix, got dtype {X.dtype}")
        X = X.astype(float)
        if X.nnz and not np.all(np.isfinite(X.data)):
            raise ValueError(f"{name} contains non-finite values")
    else:
        if np.iscomplexobj(X):
            raise ValueError(f"{name} must be a real matrix (the sector's own matrices are real), got complex values")
        try:
            X = np.array(X, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a real numeric square matrix: {exc}") from None
        if not np.all(np.isfinite(X)):
            raise ValueError(f"{name} contains non-finite values")
    if X.ndim != 2 or X.shape[0] != X.shape[1] or X.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty square matrix, got shape {X.shape}")
    if n is not None and X.shape[0] != n:
        raise ValueError(f"{name} has shape {X.shape}, expected ({n}, {n}) like K")
    return X


def _indices(name, idx, n):
    try:
        arr = np.asarray(idx)
    except Exception as exc:  # pragma: no cover - exotic input
        raise ValueError(f"{name} must be a list of degree-of-freedom indices: {exc}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D list of degree-of-freedom indices, got shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name} must hold integer indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        bad = arr[(arr < 0) | (arr >= n)]
        raise ValueError(f"{name} has indices out of range 0..{n - 1}: {bad[:5].tolist()}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} lists some degrees of freedom more than once")
    return arr


class CyclicSector:
    r"""Reference sector of a cyclic structure, solved per phase number.

    Parameters
    ----------
    K, M : array_like or scipy.sparse matrix, shape (d, d)
        Real symmetric stiffness (at rest, K_e) and mass of the reference sector,
        frontier degrees of freedom included once per frontier.
    left, right : sequence of int, length f
        Indices of the left and right frontier degrees of freedom, in matching order:
        ``right[j]`` of sector k is the same physical unknown as ``left[j]`` of sector
        k + 1 (see the module notes). Disjoint; may be empty (disconnected sectors).
    n_sectors : int
        N >= 1, the number of sectors of the full structure.
    C : array_like or sparse, shape (d, d), optional
        Structural damping at rest (any real matrix).
    K_geometric, K_spin : array_like or sparse, shape (d, d), optional
        Centrifugal stress stiffening and spin softening per unit :math:`\Omega^2`
        (symmetric): :math:`K(\Omega) = K_e + \Omega^2 (K_g - K_s)`.
    gyroscopic : array_like or sparse, shape (d, d), optional
        Gyroscopic (Coriolis) matrix per unit :math:`\Omega` (skew-symmetric):
        :math:`C(\Omega) = C + \Omega G`.

    Attributes
    ----------
    n_dofs : int
        d.
    n_sectors : int
    left, right : ndarray of int
    independent : ndarray of int, shape (d - f,)
        The kept unknowns: all degrees of freedom but the right frontier, ascending.
    is_sparse : bool

    Notes
    -----
    For phase number n the constraint is applied by the transformation
    :math:`u = T_n x`, x the unknowns of :attr:`independent` and
    :math:`u|_\mathrm{right} = e^{i\sigma_n} x|_\mathrm{left}`; the reduced matrices
    :math:`K_n = T_n^H K T_n`, :math:`M_n = T_n^H M T_n` are Hermitian, and real for
    n = 0 and n = N/2. The frontier reactions (Eq. 11) drop out. Modes of
    n and N - n are complex conjugate (Eq. 13): only n <= N/2 is solved, the others
    are returned conjugated. Sparse sectors beyond a few thousand unknowns use
    shift-invert Lanczos for the first ``count`` modes.

    Examples
    --------
    A ring of 6 unit masses joined by unit springs, one mass per sector, grounded by a
    spring of stiffness 1: :math:`\omega_n^2 = 1 + 2(1 - \cos\sigma_n)`.

    >>> import numpy as np
    >>> from flutter.cyclic import CyclicSector
    >>> K = np.array([[2.0, -1.0], [-1.0, 1.0]])   # dof 0: the mass (+ ground), dof 1: next mass
    >>> M = np.diag([1.0, 0.0])                    # dof 1 is eliminated by the frontier condition
    >>> ring = CyclicSector(K, M, left=[0], right=[1], n_sectors=6)
    >>> omega, U = ring.modes(2)
    >>> round(float(omega[0] ** 2), 12)
    4.0
    """

    def __init__(self, K, M, *, left, right, n_sectors, C=None, K_geometric=None, K_spin=None, gyroscopic=None):
        self.K = _matrix("K", K)
        d = self.K.shape[0]
        self.M = _matrix("M", M, d)
        self.is_sparse = sp.issparse(self.K) or sp.issparse(self.M)
        check_symmetric("K", self.K)
        check_symmetric("M", self.M)
        self.C = None if C is None else _matrix("C", C, d)
        self.K_geometric = None if K_geometric is None else _matrix("K_geometric", K_geometric, d)
        self.K_spin = None if K_spin is None else _matrix("K_spin", K_spin, d)
        self.gyroscopic = None if gyroscopic is None else _matrix("gyroscopic", gyroscopic, d)
        for name in ("K_geometric", "K_spin"):
            if getattr(self, name) is not None:
                check_symmetric(name, getattr(self, name))
        if self.gyroscopic is not None:
            G = self.gyroscopic
            err = abs(G + G.T).max() if sp.issparse(G) else np.abs(G + G.T).max()
            scale = abs(G).max() if sp.issparse(G) else np.abs(G).max()
            if err > 1e-9 * max(scale, np.finfo(float).tiny):
                raise ValueError(f"gyroscopic must be skew-symmetric: largest G + G^T entry {err:.3g} "
                                 f"against largest entry {scale:.3g}")
        integer("n_sectors", n_sectors)
        self.n_sectors = int(n_sectors)
        self.left = _indices("left", left, d)
        self.right = _indices("right", right, d)
        if self.left.size != self.right.size:
            raise ValueError(f"left and right frontiers must have the same length (matching DOFs), "
                             f"got {self.left.size} and {self.right.size}")
        common = np.intersect1d(self.left, self.right)
        if common.size:
            raise ValueError(f"left and right frontiers overlap: DOFs {common[:5].tolist()} are in both")
        mask = np.ones(d, bool)
        mask[self.right] = False
        self.independent = np.flatnonzero(mask)
        pos = np.full(d, -1)
        pos[self.independent] = np.arange(self.independent.size)
        self._pos_left = pos[self.left]  # position of left DOFs among the independent ones
        self._cache = {}

    n_dofs = property(lambda self: self.K.shape[0])
    n_independent = property(lambda self: self.independent.size)

    def __repr__(self):
        return (f"CyclicSector(n_dofs={self.n_dofs}, frontier={self.left.size}, n_sectors={self.n_sectors}, "
                f"sparse={self.is_sparse}, rotating={self.K_geometric is not None or self.K_spin is not None})")

    # ------------------------------------------------------------------ helpers
    def check_phase_number(self, n):
        """Return n as int after checking 0 <= n < N."""
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or not 0 <= n < self.n_sectors:
            raise ValueError(f"phase number n must be an integer in 0..{self.n_sectors - 1} (N = "
                             f"{self.n_sectors} sectors), got {n!r}")
        return int(n)

    def phase_angle(self, n):
        r"""Inter-sector phase angle :math:`\sigma_n = 2\pi n / N` (rad)."""
        return 2.0 * np.pi * self.check_phase_number(n) / self.n_sectors

    def _phase_factor(self, n):
        """exp(i sigma_n), exactly +-1 for n = 0 and N/2."""
        if n == 0:
            return 1.0
        if 2 * n == self.n_sectors:
            return -1.0
        return np.exp(1j * 2.0 * np.pi * n / self.n_sectors)

    def is_real_phase(self, n):
        """True for n = 0 and n = N/2 (real reduced matrices, real modes, single frequencies)."""
        n = self.check_phase_number(n)
        return n == 0 or 2 * n == self.n_sectors

    def transformation(self, n):
        r"""Sparse :math:`T_n`, shape (d, d - f): u = T_n x with the frontier condition built in."""
        n = self.check_phase_number(n)
        d, ni = self.n_dofs, self.n_independent
        z = self._phase_factor(n)
        rows = np.concatenate([self.independent, self.right])
        cols = np.concatenate([np.arange(ni), self._pos_left])
        vals = np.concatenate([np.ones(ni), np.full(self.right.size, z)])
        dtype = float if np.isrealobj(z) else complex
        return sp.csr_matrix((vals.astype(dtype), (rows, cols)), shape=(d, ni))

    def stiffness(self, rotation_speed=None):
        r"""Sector stiffness :math:`K_e + \Omega^2 (K_g - K_s)` at ``rotation_speed`` (rad/s)."""
        K = self.K
        if rotation_speed:
            W2 = float(rotation_speed) ** 2
            if self.K_geometric is None and self.K_spin is None:
                raise ValueError("rotation_speed given but the sector has no K_geometric or K_spin matrix")
            if self.K_geometric is not None:
                K = K + W2 * self.K_geometric
            if self.K_spin is not None:
                K = K - W2 * self.K_spin
        return K

    def damping(self, rotation_speed=None):
        r"""Sector damping :math:`C + \Omega G`, or None if both are absent."""
        C = self.C
        if rotation_speed and self.gyroscopic is not None:
            G = float(rotation_speed) * self.gyroscopic
            C = G if C is None else C + G
        return C

    def reduced(self, n, rotation_speed=None):
        r"""Hermitian :math:`(K_n, M_n)` on the independent unknowns (sparse if the sector is)."""
        T = self.transformation(n)
        out = []
        for X in (self.stiffness(rotation_speed), self.M):
            Xn = T.conj().T @ (X @ T)
            out.append(sp.csr_matrix(Xn) if self.is_sparse else np.asarray(Xn))
        return tuple(out)

    # ------------------------------------------------------------------ modes
    def modes(self, n, count=None, *, rotation_speed=None, shift=None, method="auto"):
        r"""In-vacuo frequencies and complex modes of phase number n (Eq. 11-13).

        Parameters
        ----------
        n : int
            Phase number, 0 <= n < N. For n > N/2 the modes of N - n are conjugated.
        count : int, optional
            Number of lowest modes; default all (dense). Required for large sparse sectors.
        rotation_speed : float, optional
            Omega in rad/s: the modes of :math:`K_e + \Omega^2 (K_g - K_s)` (damping and
            gyroscopic effects neglected, as in the paper).
        shift : float, optional
            Shift (rad^2/s^2) of the sparse shift-invert solver.
        method : {"auto", "dense", "sparse"}

        Returns
        -------
        omega : ndarray, shape (count,)
            Frequencies in rad/s, ascending (negative for a statically unstable mode).
        U : ndarray, shape (d, count)
            Modes on all sector unknowns, frontier condition satisfied,
            :math:`U^H M U = I`. Real for n = 0 and N/2, complex otherwise.
        """
        n = self.check_phase_number(n)
        conj = 2 * n > self.n_sectors
        m = self.n_sectors - n if conj else n
        key = (m, count, float(rotation_speed or 0.0), shift, method)
        if key not in self._cache:
            Kn, Mn = self.reduced(m, rotation_speed)
            lam, X = lowest_modes(Kn, Mn, count, shift=shift, method=method,
                                  what=f"reduced sector of phase number {m}")
            U = self.transformation(m) @ X
            self._cache[key] = (frequencies(lam), U)
            log.debug("phase number %d: %d modes, omega = %s", m, U.shape[1], frequencies(lam)[:6])
        omega, U = self._cache[key]
        return omega.copy(), (U.conj() if conj else U.copy())

    def project(self, U, rotation_speed=None):
        r"""Generalized matrices :math:`(U^H K U, U^H C U, U^H M U)` of a basis U (Eq. 16, 26).

        Parameters
        ----------
        U : ndarray, shape (d, m)
            Basis on all sector unknowns (modes or a Craig-Bampton basis).
        rotation_speed : float, optional
            Omega (rad/s) for :math:`K(\Omega)` and :math:`C(\Omega) = C + \Omega G`.

        Returns
        -------
        Kg, Cg, Mg : ndarray, shape (m, m)
            Hermitian Kg and Mg (symmetrised), Cg as computed (zero if no damping).
        """
        U = np.asarray(U)
        if U.ndim != 2 or U.shape[0] != self.n_dofs:
            raise ValueError(f"U must have shape ({self.n_dofs}, m), got {U.shape}")
        UH = U.conj().T

        def proj(X):
            return UH @ np.asarray(X @ U)

        Kg = proj(self.stiffness(rotation_speed))
        Mg = proj(self.M)
        C = self.damping(rotation_speed)
        Cg = np.zeros_like(Mg) if C is None else proj(C)
        herm = lambda X: 0.5 * (X + X.conj().T)  # noqa: E731
        Kg, Mg = herm(Kg), herm(Mg)
        if np.isrealobj(U):
            Kg, Mg, Cg = Kg.real, Mg.real, Cg.real
        return Kg, Cg, Mg

    def system(self, n, count=None, *, reference_length, density, rotation_speed=None, select=None, labels=None,
               **kw):
        r"""AeroelasticSystem of the modes of phase number n (Eq. 16).

        Parameters
        ----------
        n, count, rotation_speed :
            As in :meth:`modes` (extra keywords are passed to it).
        reference_length, density : float
            Of the aerodynamic tables that will be used with the system.
        select : sequence of int, optional
            Indices (0-based, ascending frequency) of the modes to keep among the first
            ``count``; default all of them. ``count`` defaults to ``max(select) + 1``.
        labels : sequence of str, optional
            Default ``"n{n}m{j}"`` with j the 1-based mode number.

        Returns
        -------
        flutter.AeroelasticSystem
            Kg = diag(omega^2), Mg = I (up to round-off), Cg from damping and gyroscopic
            matrices (complex for 0 < n < N/2).
        """
        n = self.check_phase_number(n)
        idx, count = self.selection(select, count)
        _, U = self.modes(n, count, rotation_speed=rotation_speed, **kw)
        idx = np.arange(U.shape[1]) if idx is None else idx
        U = U[:, idx]
        Kg, Cg, Mg = self.project(U, rotation_speed)
        if labels is None:
            labels = [f"n{n}m{j + 1}" for j in idx]
        return AeroelasticSystem(Kg, Mg, Cg, reference_length=reference_length, density=density, labels=labels)

    @staticmethod
    def selection(select, count):
        """Check a mode selection; returns (indices or None, count to solve for)."""
        if select is None:
            return None, count
        idx = np.asarray(select)
        if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(f"select must be a non-empty list of mode indices, got {select!r}")
        if idx.min() < 0 or np.unique(idx).size != idx.size:
            raise ValueError(f"select must hold distinct indices >= 0, got {select!r}")
        if count is None:
            count = int(idx.max()) + 1
        elif idx.max() >= count:
            raise ValueError(f"select asks for mode index {int(idx.max())} but only count = {count} modes are solved")
        return idx.astype(int), count

    def craig_bampton(self, n, held, count=None, **kw):
        """Craig-Bampton basis of phase number n (Eq. 23-26); see :func:`flutter.cyclic.craig_bampton`."""
        from ._craig_bampton import craig_bampton

        return craig_bampton(self, n, held, count, **kw)

    # ------------------------------------------------------------------ physical shapes
    def _sectors(self, sectors):
        if sectors is None:
            return np.arange(self.n_sectors)
        k = np.atleast_1d(np.asarray(sectors))
        if not np.issubdtype(k.dtype, np.integer) or k.ndim != 1:
            raise ValueError(f"sectors must be integer sector numbers, got {sectors!r}")
        return k.astype(int)

    def expand(self, n, U, sectors=None):
        r"""Travelling-wave shapes on sectors k (Eq. 3): :math:`U e^{i k \sigma_n}`.

        The physical motion of a travelling wave is :math:`\mathrm{Re}(U e^{ik\sigma_n} e^{i\omega t})`.

        Parameters
        ----------
        n : int
            Phase number of U.
        U : ndarray, shape (d,) or (d, m)
        sectors : sequence of int, optional
            Sector numbers k (any integers, taken modulo N); default 0..N-1.

        Returns
        -------
        ndarray, shape (len(sectors), d[, m]), complex
        """
        sigma = self.phase_angle(n)
        k = self._sectors(sectors)
        U = np.asarray(U)
        ph = np.exp(1j * k * sigma).reshape((-1,) + (1,) * U.ndim)
        return ph * U[None]

    def standing_modes(self, n, U, sectors=None, phase=0.0):
        r"""Real standing-wave shapes of the double modes on sectors k (Eq. 14).

        .. math:: \Phi(S_k) = 2\,\mathrm{Re}\left(e^{i\varphi} U e^{ik\sigma_n}\right)
                  = 2[\mathrm{Re}(zU)\cos k\sigma_n - \mathrm{Im}(zU)\sin k\sigma_n],\ z = e^{i\varphi}.

        ``phase = 0`` gives the first physical mode, ``phase = pi/2`` (U -> iU) the second;
        for 0 < n < N/2 the second is the first turned by :math:`\pi/(2n)` about the axis
        in the direction of increasing sector number (an exact shift by N/(4n) sectors when
        that is an integer). For n = 0 and N/2 the modes are real and the shape is
        2 cos(phase) U e^{ik sigma_n}: phase only scales it.

        Parameters
        ----------
        n : int
        U : ndarray, shape (d,) or (d, m)
            Modes of phase number n.
        sectors : sequence of int, optional
            Default all 0..N-1.
        phase : float
            :math:`\varphi` in rad.

        Returns
        -------
        ndarray, shape (len(sectors), d[, m]), real
        """
        return 2.0 * np.real(np.exp(1j * float(phase)) * self.expand(n, U, sectors))

    # ------------------------------------------------------------------ full structure
    def full_dof_map(self):
        """Global numbering of the assembled N-sector structure.

        Returns
        -------
        ndarray of int, shape (N, d)
            ``map[k, j]`` is the global unknown of sector DOF j of sector k; the right
            frontier of k maps onto the left frontier of k + 1 (mod N).
        """
        N, ni = self.n_sectors, self.n_independent
        gmap = np.empty((N, self.n_dofs), dtype=np.int64)
        for k in range(N):
            gmap[k, self.independent] = k * ni + np.arange(ni)
        for k in range(N):
            gmap[k, self.right] = gmap[(k + 1) % N, self.left]
        return gmap

    def assemble(self, rotation_speed=None):
        """Stiffness and mass of the complete N-sector structure (sparse), for checks.

        Returns
        -------
        K, M : scipy.sparse.csr_matrix, shape (N (d - f), N (d - f))
            Numbered by :meth:`full_dof_map`.
        """
        gmap = self.full_dof_map()
        size = self.n_sectors * self.n_independent
        out = []
        for X in (self.stiffness(rotation_speed), self.M):
            Xc = sp.coo_matrix(X)
            rows = gmap[:, Xc.row].ravel()
            cols = gmap[:, Xc.col].ravel()
            vals = np.tile(Xc.data, self.n_sectors)
            out.append(sp.csr_matrix((vals, (rows, cols)), shape=(size, size)))
        return tuple(out)
