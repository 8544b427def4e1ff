r"""The speed continuation shared by the frequency-domain flutter solvers.

:func:`flutter.pk`, :func:`flutter.fixed_point` and :func:`flutter.state_space_eigen` differ
only in the equation they solve at one speed; following the roots over the speed sweep is
done here, once, by :func:`sweep`. A solver is a *speed problem*: an object with

``n_branches``, ``direction`` (n,), ``labels`` (n,), ``scale``
    the tracked branches (in-vacuo modes, see :func:`flutter._tracking.vacuum_branches`)
    and the problem's frequency scale (rad/s, for the tracking cost and tolerances);
``joint``
    True when the roots of one speed are solved together (all branches in every call:
    one eigen-decomposition for all, or eliminations between branches), False when each
    root is solved on its own;
``max_bisections``
    how many times a doubtful step between two consecutive speeds is halved (sub-grid
    speeds solved only to carry the continuation, then dropped);
``judged`` (n,) bool
    the branches whose continuity decides whether a step is doubtful;
``start(V0) -> (p, x)``
    predictions and reference vectors for the first speed (in vacuo, or a homotopy);
``solve(V, branches, pred, xref) -> Roots``
    the roots of rows (one speed per row, as many rows as wanted), each from its predicted
    eigenvalue ``pred`` and the reference vector ``xref`` of its branch at a nearby speed;
``in_range(V, P) -> (nV, n) bool``
    whether the solver's assumptions hold at each root (p-k: the reduced frequency lies in
    the table);
``modes(X) -> (nV, m, n)``
    the generalized-coordinate part of the stored vectors;
``predicted_size`` (optional, int)
    how many leading entries of the stored vectors vary smoothly with the speed (p-k and
    the fixed point: the state vector [q; pq]); those are predicted like the eigenvalues
    (below), the rest of a vector is taken from the nearest solved speed. Without it the
    vectors of the nearest solved speed are the references.

Continuation (Tran et al. 2003, Eq. 47 and Appendix B): the first speed starts from
``start``, the second from the first, the third from a linear extrapolation of the first
two, later speeds from the quadratic through the three previous ones, and so are the
leading ``predicted_size`` entries of the vectors (after aligning their phases, which are
arbitrary). A Newton step started from both converges
quadratically; started from the previous speed's vector it converges only linearly, its
error after one step being about the product of the vector's and the eigenvalue's errors.
To save time, the sequential continuation runs on every ``STRIDE``-th speed
only; the speeds in between are then solved all together (one stacked call) from a cubic
interpolation of the continued speeds, and every interval holding a doubtful root (not
converged, farther from its prediction than the interval's change allows, or nearer to
another branch's prediction than to its own) is marched speed by speed instead. A step
over skipped speeds whose roots land far from their extrapolation is redone speed by speed
as well. A *jump* is a root that moved far from the linear prediction of the two previous
speeds (a continuation that found no nearby root: strongly damped p-k roots do that); the
jumps are listed in the result.

:class:`Refiner` is the picklable re-solve at one speed that
:meth:`flutter.FlutterResult.flutter_point` root-finds on.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["Roots", "Sweep", "sweep", "step", "predict_vectors", "Refiner", "jumps", "flag_duplicates", "STRIDE"]

log = logging.getLogger("flutter.continuation")

#: every STRIDE-th speed is continued sequentially; the speeds in between are solved together
STRIDE = 4
#: speed problems solved in chunks of about this many matrix entries (memory-bound beyond)
CHUNK_ENTRIES = 1 << 22


@dataclass
class Roots:
    """Roots of a set of rows (speed, branch) returned by a speed problem's ``solve``.

    Attributes
    ----------
    p : ndarray, shape (n,), complex
    x : ndarray, shape (n, d), complex
        The problem's vectors (unit in their tracking part).
    iterations : ndarray of int, shape (n,)
    converged : ndarray of bool, shape (n,)
    doubt : ndarray of bool, shape (n,), or None
        The problem's own doubt about the continuation (e.g. a poor eigenvector match).
    """

    p: np.ndarray
    x: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    doubt: np.ndarray | None = None

    def take(self, index):
        return Roots(self.p[index], self.x[index], self.iterations[index], self.converged[index],
                     None if self.doubt is None else self.doubt[index])


@dataclass
class Sweep:
    """Roots of all branches over the speed grid (the raw output of :func:`sweep`).

    Attributes
    ----------
    P : ndarray, shape (nV, n), complex
    X : ndarray, shape (nV, n, d), complex
    iterations : ndarray of int, shape (nV, n)
    converged : ndarray of bool, shape (nV, n)
        False where a root did not converge or stayed doubtful after step halving.
    jumps : list of (int, int)
        (speed index, branch) of roots far from their linear prediction.
    """

    P: np.ndarray
    X: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    jumps: list


def _solve_rows(problem, V, branches, pred, xref):
    """``problem.solve`` in chunks (stacked solves are memory-bound beyond ``CHUNK_ENTRIES``)."""
    n = V.size
    size = getattr(problem, "row_size", 1)
    chunk = max(1, CHUNK_ENTRIES // max(size, 1))
    if problem.joint:  # keep the rows of one speed together
        chunk = max(problem.n_branches, chunk - chunk % problem.n_branches)
    if n <= chunk:
        return problem.solve(V, branches, pred, xref)
    parts = [problem.solve(V[a:a + chunk], branches[a:a + chunk], pred[a:a + chunk], xref[a:a + chunk])
             for a in range(0, n, chunk)]
    doubt = None if any(r.doubt is None for r in parts) else np.concatenate([r.doubt for r in parts])
    return Roots(*(np.concatenate([getattr(r, f) for r in parts]) for f in ("p", "x", "iterations", "converged")),
                 doubt)


def predict_vectors(problem, W, Xn, ref):
    """Vectors predicted at new speeds from those of solved speeds (see the module notes).

    Parameters
    ----------
    problem : speed problem
    W : ndarray, shape (nq, nn)
        Interpolation or extrapolation weights of the ``nn`` solved speeds for ``nq`` new ones.
    Xn : ndarray, shape (nn, n, d)
        Vectors of the branches at the solved speeds.
    ref : int
        The solved speed (index into ``Xn``) whose vectors give the phase and the entries
        beyond ``problem.predicted_size``.

    Returns
    -------
    ndarray, shape (nq, n, d)
        The predicted part unit-normalised.
    """
    size = getattr(problem, "predicted_size", 0)
    out = np.repeat(Xn[ref][None], W.shape[0], axis=0)
    if size and Xn.shape[0] > 1:
        part = Xn[:, :, :size]
        phase = np.einsum("bd,nbd->nb", part[ref].conj(), part)
        part = part * np.exp(-1j * np.angle(phase))[:, :, None]  # each solved vector in phase with the reference
        pred = np.einsum("qn,nbd->qbd", W, part)
        norm = np.linalg.norm(pred, axis=2, keepdims=True)
        ok = norm[..., 0] > 0.5  # vectors that turned too much to be predicted keep the reference
        out[:, :, :size] = np.where(ok[..., None], pred / np.where(norm > 0, norm, 1.0), out[:, :, :size])
    return out


def step(problem, Va, Pa, Xa, Vb, pred, depth=0, xpred=None):
    """Roots of all branches at speed ``Vb`` continued from the solved speed ``Va``.

    A step whose judged roots are doubtful is halved, up to ``problem.max_bisections``
    times (the intermediate speed is solved to carry the continuation only). ``xpred``
    (n, d): the predicted vectors at ``Vb`` (default ``Xa``) that the solve starts from.

    Returns
    -------
    Roots
        For all branches; ``doubt`` True where the match stayed doubtful after halving.
    """
    nb = problem.n_branches
    rows = np.arange(nb)
    r = _solve_rows(problem, np.full(nb, float(Vb)), rows, pred, Xa if xpred is None else xpred)
    doubt = np.zeros(nb, bool) if r.doubt is None else r.doubt.copy()
    if (doubt & problem.judged).any() and depth < problem.max_bisections:
        Vm = 0.5 * (Va + Vb)
        rm = step(problem, Va, Pa, Xa, Vm, Pa + 0.5 * (pred - Pa), depth + 1)
        r2 = step(problem, Vm, rm.p, rm.x, Vb, rm.p + (rm.p - Pa), depth + 1)
        its = r2.iterations + rm.iterations
        return Roots(r2.p, r2.x, its, r2.converged & rm.converged, r2.doubt | rm.doubt)
    r.doubt = doubt
    return r


def _cubic_weights(Vq, nodes):
    """Lagrange weights (len(Vq), len(nodes)) of the polynomial through ``nodes`` at ``Vq``."""
    W = np.ones((Vq.size, nodes.size))
    for a in range(nodes.size):
        for b in range(nodes.size):
            if a != b:
                W[:, a] *= (Vq - nodes[b]) / (nodes[a] - nodes[b])
    return W


def sweep(problem, V, *, stride=STRIDE):
    """Follow all branches of ``problem`` over the speeds ``V`` (see the module notes).

    Parameters
    ----------
    problem : speed problem
    V : ndarray, shape (nV,)
        Checked speeds, increasing.
    stride : int
        Every ``stride``-th speed is continued sequentially (1: every speed).

    Returns
    -------
    Sweep
    """
    nV, nb = V.size, problem.n_branches
    p0, x0 = problem.start(V[0])
    d = x0.shape[1]
    P = np.empty((nV, nb), complex)
    X = np.zeros((nV, nb, d), complex)
    its = np.zeros((nV, nb), dtype=int)
    conv = np.zeros((nV, nb), dtype=bool)
    judged = problem.judged
    branches = np.arange(nb)
    marched = set()  # coarse intervals already solved speed by speed

    def record(i, r):
        P[i], X[i], its[i] = r.p, r.x, r.iterations
        conv[i] = r.converged & ~(r.doubt & judged if r.doubt is not None else False)

    def march(chain, n_known):
        """Solve the speeds ``chain[n_known:]`` one after the other (Eq. 47 warm starts)."""
        for n in range(n_known, len(chain)):
            i = chain[n]
            if n == 0:
                r = step(problem, V[0], p0, x0, V[0], p0, depth=problem.max_bisections)
                record(i, r)
                continue
            b = chain[n - 1]
            if n == 1:
                pred, xpred = P[b], X[b]
            else:
                a = chain[n - 2]
                nodes = [b, a] if n == 2 else [b, a, chain[n - 3]]
                Wx = _cubic_weights(V[i:i + 1], V[nodes])
                pred = (Wx @ P[nodes])[0]
                xpred = predict_vectors(problem, Wx, X[nodes], 0)[0]
            if i - b > 1:  # a step over skipped speeds: redo speed by speed if it looks wrong
                r = step(problem, V[b], P[b], X[b], V[i], pred, depth=problem.max_bisections, xpred=xpred)
                far = np.abs(r.p - pred) > 0.25 * np.abs(P[b]) + (4 * np.abs(P[b] - P[chain[n - 2]]) if n >= 2 else 0)
                bad = (far | ~r.converged | r.doubt) & judged
                if bad.any():
                    marched.add(b)
                    march(list(range(b, i + 1)), 1)
                    continue
            else:
                r = step(problem, V[b], P[b], X[b], V[i], pred, xpred=xpred)
            record(i, r)
            log.debug("V = %g: p = %s, iterations %s", V[i], r.p, r.iterations)

    coarse = list(range(0, nV, stride)) + ([nV - 1] if (nV - 1) % stride else [])
    march(coarse, 0)
    intervals = [(lo, hi) for lo, hi in zip(coarse[:-1], coarse[1:]) if hi - lo > 1 and lo not in marched]
    if intervals:
        _between(problem, V, coarse, intervals, P, X, its, conv, march, record)
    found_jumps = jumps(P, V, judged)
    return Sweep(P, X, its, conv, found_jumps)


def _between(problem, V, coarse, intervals, P, X, its, conv, march, record):
    """Solve the speeds inside the coarse ``intervals`` together; march the doubtful intervals."""
    nb = problem.n_branches
    branches = np.arange(nb)
    cpos = {c: n for n, c in enumerate(coarse)}
    rows_i, lo_i, pred_rows, xpred_rows = [], [], [], []
    for lo, hi in intervals:
        inner = np.arange(lo + 1, hi)
        n = cpos[lo]
        nodes = [c for c in coarse[max(0, n - 1):n + 3]]  # up to 4 continued speeds around the interval
        Vn = V[nodes]
        W = _cubic_weights(V[inner], Vn)
        pred_rows.append(W @ P[nodes])
        xpred_rows.append(predict_vectors(problem, W, X[nodes], nodes.index(lo)))
        rows_i.append(inner)
        lo_i.append(np.full(inner.size, lo))
    rows_i, lo_i = np.concatenate(rows_i), np.concatenate(lo_i)
    hi_i = np.array([coarse[cpos[lo] + 1] for lo in lo_i])
    pred = np.concatenate(pred_rows)
    nr = rows_i.size
    r = _solve_rows(problem, np.repeat(V[rows_i], nb), np.tile(branches, nr), pred.ravel(),
                    np.concatenate(xpred_rows).reshape(nr * nb, -1))
    p = r.p.reshape(nr, nb)
    P[rows_i], X[rows_i], its[rows_i] = p, r.x.reshape(nr, nb, -1), r.iterations.reshape(nr, nb)
    cv = r.converged.reshape(nr, nb)
    conv[rows_i] = cv
    # doubtful: not converged, or farther from its prediction than the interval's change
    # allows, or nearer to another branch's prediction than to its own
    span = np.abs(P[hi_i] - P[lo_i])
    dist = np.abs(p[:, :, None] - pred[:, None, :])  # (rows, own branch, other branch)
    own = dist[:, branches, branches]
    same_dir = problem.direction[:, None] == problem.direction[None, :]
    rival = np.where(same_dir & ~np.eye(nb, dtype=bool), dist, np.inf).min(axis=2)
    doubt = ~cv | (own > 0.5 * span + 1e-6 * np.abs(pred)) | (own >= rival)
    if r.doubt is not None:
        doubt |= r.doubt.reshape(nr, nb)
    doubt &= problem.judged[None, :]
    redo = sorted({int(lo_i[k]) for k in np.flatnonzero(doubt.any(axis=1))})
    for lo in redo:
        hi = coarse[cpos[lo] + 1]
        log.debug("speeds %g..%g marched sequentially", V[lo], V[hi])
        march(list(range(lo, hi)), 1)


def jumps(P, V, judged=None, rtol=0.25):
    """(speed index, branch) where a root moved far from the linear prediction of the two previous speeds."""
    out = []
    for i in range(2, V.size):
        t = (V[i] - V[i - 1]) / (V[i - 1] - V[i - 2])
        pred = P[i - 1] + t * (P[i - 1] - P[i - 2])
        bad = np.abs(P[i] - pred) > rtol * np.abs(P[i - 1]) + 4 * np.abs(P[i - 1] - P[i - 2])
        if judged is not None:
            bad &= judged
        out += [(i, int(j)) for j in np.flatnonzero(bad)]
    return out


def flag_duplicates(P, direction, conv, labels, V, method, X=None, rtol=1e-7):
    """Flag (in place) roots that two branches converged to: a tracking failure, never silent.

    With the branches' vectors ``X`` (nV, n, d), two branches at one eigenvalue with different
    vectors (a multiple eigenvalue, such as p = 0 of two rigid-body modes) are not flagged.
    """
    nb = P.shape[1]
    for a in range(nb):
        for b in range(a + 1, nb):
            if direction[a] != direction[b]:
                continue
            same = np.abs(P[:, a] - P[:, b]) <= rtol * np.maximum(np.abs(P[:, a]), 1e-300)
            same &= conv[:, a] & conv[:, b]
            if X is not None and same.any():
                xa, xb = X[:, a], X[:, b]
                corr = np.abs(np.einsum("vd,vd->v", xa.conj(), xb)) / np.maximum(
                    np.linalg.norm(xa, axis=1) * np.linalg.norm(xb, axis=1), 1e-300)
                same &= corr > 0.9
            if same.any():
                conv[same, b] = False
                i = int(np.argmax(same))
                warnings.warn(
                    f"{method}: branches {labels[a]!r} and {labels[b]!r} converged to the same root at "
                    f"{int(same.sum())} speed(s) (first V = {V[i]:g}); the second is flagged not converged",
                    RuntimeWarning, stacklevel=3,
                )


class Refiner:
    """The solver re-run at one speed for one branch, warm-started from the sweep (picklable).

    ``Refiner(problem, V, P, X)(v, j)`` returns the root p of branch ``j`` at speed ``v``
    (between the sweep's first and last speeds): predicted by linear interpolation of the
    sweep, solved by the problem (all branches together for a joint problem), and
    ``RuntimeError`` if it does not converge. It holds only the problem and arrays, so a
    result that carries it can be pickled (Dask, multiprocessing).

    Parameters
    ----------
    problem : speed problem
    V : ndarray, shape (nV,)
    P : ndarray, shape (nV, n), complex
    X : ndarray, shape (nV, n, d), complex
    """

    def __init__(self, problem, V, P, X):
        self.problem, self.V, self.P, self.X = problem, V, P, X

    def __call__(self, v, j):
        V, P, X, problem = self.V, self.P, self.X, self.problem
        nV = V.size
        i = int(np.clip(np.searchsorted(V, v) - 1, 0, max(nV - 2, 0)))
        t = (v - V[i]) / (V[i + 1] - V[i]) if nV > 1 else 0.0
        pred = P[i] + t * (P[min(i + 1, nV - 1)] - P[i])
        if problem.joint:
            r = step(problem, V[i], P[i], X[i], v, pred, depth=0)
            p, ok = r.p[j], r.converged[j] and not (r.doubt is not None and r.doubt[j])
        else:
            r = _solve_rows(problem, np.array([float(v)]), np.array([j]), pred[j:j + 1], X[i, j][None, :])
            p, ok = r.p[0], r.converged[0]
        if not ok:
            raise RuntimeError(f"{problem.method_name} did not converge at V = {v:g}")
        return complex(p)
