r"""Frequencies and damping factors identified from free-decay signals.

A free response of a linear system is a sum of damped exponentials,
:math:`y(t) = \sum_j R_j e^{p_j t}`, so :math:`\omega_j = \operatorname{Im} p_j` (signed for
complex signals: negative for a backward rotating mode) and the damping factor of the
design notes is :math:`a_j = -\operatorname{Re} p_j / |\operatorname{Im} p_j|` (a < 0: the
signal grows, in either direction).
A signal holds several modes (paper Table 5: q3 shows all three); the aerodynamic
lag states add real poles, which are not oscillatory modes and are left out.

Two estimators:

``"pencil"`` (default, accurate): the matrix pencil method of Hua & Sarkar (1990).
The Hankel matrix of the samples has rank equal to the number of exponentials; its
dominant right singular vectors span a shift-invariant subspace whose shift operator
has eigenvalues :math:`z_j = e^{p_j \Delta t}`. The model order is the largest gap of
the singular values (noise floor) unless given; amplitudes follow by linear least
squares, and the ``n_modes`` oscillatory poles carrying the most energy are returned.
It is exact (to round-off) on noise-free sums of exponentials, whatever the record
length and damping, and near the Cramer-Rao bound with noise.

``"fourier"`` (like the paper's Fourier analysis): the peaks of the zero-padded
discrete Fourier transform locate the modes. A peak counts as a mode only if it falls
monotonically to half power on both sides (not a side lobe, not a ripple on the flank
of a stronger peak, not merged with a neighbour), so a heavily damped mode next to a
strong one may be reported missing (NaN, with a warning). Around each peak the
spectrum is fitted by one pole plus a constant background: the DFT of the samples
:math:`R\zeta^n`, :math:`\zeta = e^{p\Delta t}`, is :math:`X = \Delta t R u / (u - \zeta)`,
:math:`u = e^{i\omega\Delta t}`, so :math:`X u = \zeta X + c u + d` is linear in
:math:`(\zeta, c, d)` (a refined half-power reading: exact for one fully decayed mode).
A record that has not decayed is first multiplied by an exponential window
:math:`e^{-\eta t}` (the usual remedy in modal testing) so that it ends at
:math:`e^{-3}` of its start, and :math:`\eta` is added back to the fitted decay rates;
the window's error on :math:`\sigma` grows with :math:`\eta / \sigma`, so lightly damped
modes on short records are biased by several percent. Use it as a cross-check.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass
from numbers import Integral

import numpy as np

from rfa.checks import integer

from ._results import DictMixin

__all__ = ["IdentificationResult", "identify"]

log = logging.getLogger(__name__)

#: Fourier: the exponential window brings the record down to exp(-_WINDOW_DECAY) at its end.
_WINDOW_DECAY = 3.0


@dataclass(frozen=True)
class IdentificationResult(DictMixin):
    """Modes identified in one or several signals.

    Arrays have shape (n_signals, n) for a 2-D ``signal`` and (n,) for a 1-D one,
    n = the largest requested ``n_modes``; missing modes (fewer requested or found)
    are NaN. Modes are sorted by ascending frequency within each signal.

    Attributes
    ----------
    frequency : ndarray
        omega_j in rad/s (signed for complex signals: negative = backward rotation).
    damping : ndarray
        Damping factors a_j = -Re p_j / |Im p_j| (positive: decaying).
    amplitude : ndarray
        Initial amplitude of each mode in the signal (|R_j|, doubled for a real
        signal whose mode is a conjugate pair).
    poles : ndarray, complex
        p_j = -a_j |omega_j| + i omega_j.
    method : str
    order : ndarray of int
        Number of exponentials in the pencil model per signal (0 for ``"fourier"``).
    """

    frequency: np.ndarray
    damping: np.ndarray
    amplitude: np.ndarray
    poles: np.ndarray
    method: str
    order: np.ndarray

    @property
    def frequency_hz(self):
        """Frequencies in Hz."""
        return self.frequency / (2.0 * np.pi)


def _sampling(t):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be a 1-D array of at least 2 times, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t contains non-finite values")
    steps = np.diff(t)
    dt = steps.mean()
    if not dt > 0 or np.abs(steps - dt).max() > 1e-6 * dt:
        raise ValueError("t must be uniformly sampled and increasing (constant time step)")
    return dt


def _pencil(y, dt, n_min, order, pencil, real):
    """All exponentials of one signal: (poles p, complex amplitudes R, model order)."""
    N = y.size
    L = min(N // 2, pencil) if pencil else min(N // 3, 400)
    L = max(L, 1)
    # Right singular vectors of the tall Hankel matrix Y[i, j] = y[i + j] from those of
    # its triangular factor, accumulated over row blocks (memory O(L^2) for long records).
    rows = N - L
    cols = np.arange(L + 1)[None, :]
    Rf = np.zeros((0, L + 1), y.dtype)
    for start in range(0, rows, 4096):
        block = y[np.arange(start, min(start + 4096, rows))[:, None] + cols]
        Rf = np.linalg.qr(np.vstack([Rf, block]), mode="r")
    _, s, Vh = np.linalg.svd(Rf)
    if order is None:
        jmax = min(L, max(3 * n_min, n_min + 12), s.size - 1)
        if jmax <= n_min:
            M = min(n_min, L)
        else:
            tiny = np.finfo(float).tiny + s[0] * 1e-300
            logs = np.log(s[: jmax + 1] + tiny)
            gaps = logs[n_min - 1: jmax] - logs[n_min: jmax + 1]  # gap after keeping j values
            M = n_min + int(np.argmax(gaps))
    else:
        M = min(order, L)
    # never beyond the numerical rank: round-off directions give spurious poles
    rank = int(np.count_nonzero(s > s[0] * 10 * rows * np.finfo(float).eps))
    M = max(1, min(M, rank))
    W = Vh[:M].T  # spans the signal's shift-invariant subspace (conjugate right vectors)
    Phi = np.linalg.lstsq(W[:-1], W[1:], rcond=None)[0]
    z = np.linalg.eigvals(Phi)
    z = z[np.abs(z) > 0]
    Z = z[None, :] ** np.arange(N)[:, None]
    R = np.linalg.lstsq(Z, y.astype(complex), rcond=None)[0]
    p = np.log(z) / dt
    return p, R, z, M


def _select(p, R, z, N, n_modes, dt, real):
    """Keep the n_modes oscillatory poles that carry the most energy."""
    # Oscillatory: at least a quarter cycle over the record and below Nyquist.
    omega_min = 0.5 * np.pi / (N * dt)
    if real:
        keep = p.imag > omega_min
        amp = 2.0 * np.abs(R)
    else:
        keep = np.abs(p.imag) > omega_min
        amp = np.abs(R)
    mag2 = np.abs(z) ** 2
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        energy = np.where(np.isclose(mag2, 1.0), N, (mag2**N - 1.0) / (mag2 - 1.0)) * amp**2
    cand = np.flatnonzero(keep)
    cand = cand[np.argsort(-energy[cand])][:n_modes]
    cand = cand[np.argsort(p[cand].imag)]
    return p[cand], amp[cand]


def _fourier(y, dt, n_modes, real):
    """Peaks of the zero-padded DFT: (poles, amplitudes)."""
    N = y.size
    T = (N - 1) * dt
    # Exponential window e^{-eta t}: the record must have decayed by e^-3 at its end, or
    # the truncation leaks into side lobes; eta is added to every sigma and removed below.
    tenth = max(N // 10, 1)
    r = np.sqrt(np.mean(np.abs(y[-tenth:]) ** 2) / max(np.mean(np.abs(y[:tenth]) ** 2), np.finfo(float).tiny))
    eta = max(0.0, (_WINDOW_DECAY + np.log(max(r, np.finfo(float).tiny))) / (0.9 * T))
    y = y * np.exp(-eta * dt * np.arange(N))
    nfft = 1 << int(np.ceil(np.log2(32 * N)))
    if real:
        X = np.fft.rfft(y, nfft) * dt
        w = 2 * np.pi * np.fft.rfftfreq(nfft, dt)
    else:
        X = np.fft.fftshift(np.fft.fft(y, nfft)) * dt
        w = 2 * np.pi * np.fft.fftshift(np.fft.fftfreq(nfft, dt))
    P = np.abs(X) ** 2
    from scipy.signal import find_peaks  # here: scipy.signal (and scipy.stats) cost ~0.4 s to import

    peaks, props = find_peaks(P, prominence=0)
    peaks = peaks[np.abs(w[peaks]) > 0]
    dw = w[1] - w[0]
    poles, amps = [], []
    for i in peaks[np.argsort(-P[peaks])]:  # strongest first
        if len(poles) == n_modes:
            break
        half = 0.5 * P[i]
        lo = i
        while lo > 0 and P[lo] > half:
            lo -= 1
        hi = i
        while hi < P.size - 1 and P[hi] > half:
            hi += 1
        # A mode's peak falls monotonically to half power on both sides; a side lobe or a
        # ripple on the flank of a stronger peak does not (and merged peaks neither).
        if P[lo] > half or P[hi] > half or np.any(np.diff(P[lo: i + 1]) < 0) or np.any(np.diff(P[i: hi + 1]) > 0):
            log.debug("fourier: peak at %g rad/s skipped (no half-power bandwidth)", w[i])
            continue
        # Local single-pole fit of the spectrum around the peak. The DFT of a sampled
        # exponential R zeta^n (zeta = e^{p dt}) is X = dt R u / (u - zeta), u = e^{i w dt};
        # with a constant background B from the other modes, X u = zeta X + c u + d is
        # linear in (zeta, c, d). Points: out to twice the half-power width, not past the
        # neighbouring minima.
        half_width = max(hi - lo, 2)
        a_lo, a_hi = max(i - 2 * half_width, 0), min(i + 2 * half_width, P.size - 1)
        left = np.flatnonzero(np.diff(P[a_lo: i + 1]) < 0)
        right = np.flatnonzero(np.diff(P[i: a_hi + 1]) > 0)
        a_lo = a_lo + left[-1] + 1 if left.size else a_lo
        a_hi = i + right[0] if right.size else a_hi
        sel = slice(a_lo, a_hi + 1)
        u = np.exp(1j * w[sel] * dt)
        Xs = X[sel]
        coef = np.linalg.lstsq(np.column_stack([Xs, u, np.ones_like(u)]), Xs * u, rcond=None)[0]
        p = np.log(coef[0]) / dt + eta  # undo the exponential window
        poles.append(p)
        # c = dt R + B and d = -B zeta give the residue R without the background B
        R = np.abs(coef[1] + coef[2] / coef[0]) / dt
        amps.append((2.0 if real else 1.0) * R)
    poles = np.array(poles, dtype=complex)
    amps = np.array(amps)
    o = np.argsort(poles.imag)
    return poles[o], amps[o]


def identify(t, signal, n_modes, *, method="pencil", order=None, pencil=None):
    r"""Identify frequencies and damping factors from free-decay (or growing) signals.

    Parameters
    ----------
    t : array_like, shape (nt,)
        Uniformly spaced times.
    signal : array_like, shape (nt,) or (nt, n_signals)
        Real or complex samples, e.g. ``out.q`` of :func:`flutter.newmark`. Each column
        is analysed on its own.
    n_modes : int or sequence of int
        Oscillatory modes to extract from each signal (one number for all, or one per
        column as in the paper's Table 5).
    method : {"pencil", "fourier"}
        Matrix pencil (accurate, default) or Fourier peaks with a local one-pole fit.
    order : int, optional
        Number of exponentials of the pencil model; default from the largest gap of
        the Hankel singular values (at least 2 n_modes for a real signal, n_modes for
        a complex one).
    pencil : int, optional
        Pencil parameter L (columns of the Hankel matrix minus one); default
        min(nt/3, 400).

    Returns
    -------
    IdentificationResult
        ``frequency`` (rad/s), ``damping`` (a), ``amplitude``, ``poles``.

    Notes
    -----
    With :math:`z_j = e^{p_j\Delta t}` the pencil poles give
    :math:`p_j = \log z_j / \Delta t`, hence :math:`\omega_j = \operatorname{Im} p_j` and
    :math:`a_j = -\operatorname{Re} p_j / |\operatorname{Im} p_j|`. Frequencies are only
    identifiable below the Nyquist frequency :math:`\pi / \Delta t`. Modes that are
    requested but not found are NaN, with a warning.

    Examples
    --------
    >>> import numpy as np, flutter
    >>> t = np.linspace(0.0, 60.0, 1201)
    >>> y = np.exp(-0.02 * t) * np.cos(2.0 * t) + 0.5 * np.exp(-0.3 * t) * np.sin(3.0 * t)
    >>> res = flutter.identify(t, y, 2)
    >>> np.round(res.frequency, 6), np.round(res.damping, 6)
    (array([2., 3.]), array([0.01, 0.1 ]))
    """
    dt = _sampling(t)
    y = np.asarray(signal)
    if not np.issubdtype(y.dtype, np.number):
        raise ValueError(f"signal must be numeric, got dtype {y.dtype}")
    one = y.ndim == 1
    if one:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != np.size(t):
        raise ValueError(f"signal must have shape (nt,) or (nt, n_signals) with nt = {np.size(t)}, got {np.shape(signal)}")
    if not np.all(np.isfinite(y)):
        raise ValueError("signal contains non-finite values")
    nt, nsig = y.shape
    if isinstance(n_modes, Integral) and not isinstance(n_modes, bool):
        counts = [int(n_modes)] * nsig
    else:
        counts = list(np.atleast_1d(n_modes))
        if len(counts) != nsig or not all(isinstance(c, Integral | np.integer) for c in counts):
            raise ValueError(f"n_modes must be an int or {nsig} ints (one per signal), got {n_modes!r}")
        counts = [int(c) for c in counts]
    if min(counts) < 1:
        raise ValueError(f"n_modes must be >= 1, got {n_modes!r}")
    if method not in ("pencil", "fourier"):
        raise ValueError(f"method must be 'pencil' or 'fourier', got {method!r}")
    if order is not None:
        integer("order", order)
    if pencil is not None:
        integer("pencil", pencil, 2)
    real = not np.iscomplexobj(y) or not np.any(y.imag)
    if real:
        y = y.real.astype(float)
    per = 2 if real else 1
    if nt < 4 * per * max(counts):
        raise ValueError(f"signal has {nt} samples: too short for {max(counts)} modes (need >= {4 * per * max(counts)})")

    nmax = max(counts)
    freq = np.full((nsig, nmax), np.nan)
    damp = np.full((nsig, nmax), np.nan)
    ampl = np.full((nsig, nmax), np.nan)
    poles = np.full((nsig, nmax), np.nan, dtype=complex)
    orders = np.zeros(nsig, dtype=int)
    for j in range(nsig):
        yj, nj = y[:, j], counts[j]
        if not np.any(yj):
            warnings.warn(f"signal {j} is identically zero: no mode identified", RuntimeWarning, stacklevel=2)
            continue
        if method == "pencil":
            p, R, z, M = _pencil(yj, dt, per * nj, order, pencil, real)
            orders[j] = M
            p, amp = _select(p, R, z, nt, nj, dt, real)
            log.debug("identify signal %d: order %d, poles %s", j, M, p)
        else:
            p, amp = _fourier(yj, dt, nj, real)
        k = p.size
        if k < nj:
            warnings.warn(f"signal {j}: only {k} of {nj} oscillatory modes found", RuntimeWarning, stacklevel=2)
        freq[j, :k] = p.imag
        damp[j, :k] = -p.real / np.abs(p.imag)
        ampl[j, :k] = amp
        poles[j, :k] = p
    if one:
        freq, damp, ampl, poles = freq[0], damp[0], ampl[0], poles[0]
    return IdentificationResult(frequency=freq, damping=damp, amplitude=ampl, poles=poles, method=method,
                                order=orders)
