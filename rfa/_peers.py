r"""The field's other fits as adapters: vector fitting (scikit-rf) and AAA (scipy), minimally realized.

Both give common poles with full residue matrices,

.. math:: \hat A(s) = A_0 + s A_1 + s^2 A_2 + s \sum_l \frac{\mathcal{R}_l}{s - p_l},

which become an :class:`rfa.RationalModel` through :func:`rfa.minimal_realization` (rank of
each residue by SVD; a state is dropped when it changes A(ik) by less than ``rank_tol``
times the table's largest entry, default 1e-8), so that their state count is the honest
one, comparable with the minimum-state form's.

* Vector fitting (Gustavsen and Semlyen, IEEE Trans. Power Delivery 14 (1999) 1052-1061),
  as implemented by ``skrf.vectorFitting.VectorFitting``: with k = 0 tabulated, the
  function :math:`G(s) = [A(s) - A(0)]/s = d + s e + \sum_l r_l/(s - p_l)` is fitted on
  the tabulated k > 0 (so :math:`A_0 = A(0)` exactly, :math:`A_1 = d`, :math:`A_2 = e`,
  :math:`\mathcal{R}_l = r_l`); without k = 0, A itself,
  :math:`A = d + s e + \sum_l r_l/(s - p_l)`, rewritten with
  :math:`r/(s-p) = -r/p + (r/p)\, s/(s-p)`. Poles and residues are scikit-rf's, fitted on
  its own (response-norm) weighting, then measured on the J of Appendix A like every fit.
  scikit-rf fits real (conjugate-symmetric) responses: real-mode tables only.
* AAA (Nakatsukasa, Sete and Trefethen, SIAM J. Sci. Comput. 40 (2018) A1494-A1522), as
  ``scipy.interpolate.AAA``: scalar, so it is run on one random combination
  :math:`\sum_{ij} c_{ij} [A_{ij}(ik) - A_{ij}(0)] / \sqrt{M_{ij}}` of the elements (which
  has the poles of all of them), on s = ik and, for real tables, on the conjugate points
  s = -ik (two-sided complex-mode tables give their backward points there). Unstable
  poles are reflected into the left half-plane, :math:`p \to -\bar p` (as vector fitting
  does), poles outside the pole bounds of the project's fits are dropped (both counted in
  ``fit_info``); the residues of the others are fitted on the J of Appendix A by linear
  least squares (:func:`rfa._residues.residue_lstsq`). AAA is an interpolant of that one
  combination: its poles after t support points are not those after t - 1 plus one, and
  dropping the unstable ones (as this adapter first did) could make the residue fit of a
  larger size far worse than that of a smaller one (Goland DLM wing: J 2e-6 with 10 poles,
  3e-3 with 12). So the poles of every AAA step up to the size are tried and the best J
  kept: the error is monotone in the size.

The adapters need the optional extra ``peers`` (``pip install 'rfa-flutter[peers]'``:
scikit-rf; AAA needs scipy >= 1.15).
"""

from __future__ import annotations

import importlib.util
import logging
import time
import warnings

import numpy as np

from .checks import integer
from ._fitdata import FitData, check_pole_bounds
from ._model import RationalModel
from ._realization import minimal_realization
from ._residues import conjugate_closed, residue_lstsq

__all__ = ["fit_vector_fitting", "fit_aaa", "has_scikit_rf", "has_aaa"]

log = logging.getLogger(__name__)


def has_scikit_rf():
    """True when scikit-rf (``skrf``) is installed."""
    return importlib.util.find_spec("skrf") is not None


def has_aaa():
    """True when ``scipy.interpolate.AAA`` exists (scipy >= 1.15)."""
    import scipy.interpolate

    return hasattr(scipy.interpolate, "AAA")


def _model(data, poly, poles, residues, rank_tol, info):
    """RationalModel of the pole-residue fit, minimally realized; J and the state count in ``info``."""
    A0, A1, A2 = data.split_poly(poly)
    R, D, E, ranks = minimal_realization(poles, residues, rtol=rank_tol, scale=float(np.max(np.abs(data.A))))
    info.update(rank_tol=rank_tol, ranks={f"{complex(p):.6g}": int(r) for p, r in ranks.items()},
                poles=[[float(np.real(p)), float(np.imag(p))] for p in poles],
                full_rank_states=int(data.m * len(poles)), two_sided=data.backward_table is not None)
    model = RationalModel(A0, A1, A2, D, R, E, data.table.reference_length, labels=data.table.labels,
                          fit_info=info)
    model.fit_info["J"] = data.cost(model(data.s))
    return model


def fit_vector_fitting(table, n_poles, *, complex_pairs=0, rank_tol=1e-8, max_iterations=100, weights=None,
                       match_steady=True):
    r"""Vector fitting of the table by scikit-rf with ``n_poles`` common poles, minimally realized.

    Parameters
    ----------
    table : rfa.GAFTable
        Real-mode table (A(-ik) = conj A(ik)), shape (nk, m, m).
    n_poles : int
        Number of common poles (a complex pair counts two).
    complex_pairs : int
        How many of them start as complex-conjugate pairs (resonant tables); the rest
        start real (log-spaced over the tabulated k).
    rank_tol : float
        Relative tolerance of the rank of each residue (:func:`rfa.minimal_realization`).
    max_iterations : int
        Pole relocation iterations of scikit-rf.
    weights : None
        Not supported (scikit-rf weights the responses by their norms); a ValueError otherwise.
    match_steady : bool
        Must be True when k = 0 is tabulated (A0 = A(0)); the fit is of A itself otherwise.

    Returns
    -------
    rfa.RationalModel
        ``fit_info``: method ``"vector_fitting"``, poles, ranks, ``full_rank_states``
        (what the residues would cost unreduced), converged, time, J.

    Raises
    ------
    ValueError
        scikit-rf missing, a complex-mode table, weights, bad sizes.
    RuntimeError
        When scikit-rf returns an unstable pole.

    Warns
    -----
    RuntimeWarning
        When the pole relocation did not converge (``fit_info["converged"]`` False).
    """
    if not has_scikit_rf():
        raise ValueError("vector fitting needs scikit-rf: pip install 'rfa-flutter[peers]'")
    import skrf
    from skrf.vectorFitting import VectorFitting

    n_poles = integer("n_poles", n_poles)
    if isinstance(complex_pairs, bool) or not isinstance(complex_pairs, (int, np.integer)) or \
            not 0 <= 2 * complex_pairs <= n_poles:
        raise ValueError(f"complex_pairs must be an integer with 0 <= 2 complex_pairs <= n_poles, got {complex_pairs!r}")
    if weights is not None:
        raise ValueError("vector fitting (scikit-rf) takes no weights: it weights each response by its norm")
    data = FitData(table, match_steady=match_steady)
    if data.complex:
        raise ValueError("vector fitting through scikit-rf fits real (conjugate-symmetric) responses: "
                         "complex-mode tables are not supported")
    if table.has_steady and not data.match_steady:
        raise ValueError("vector fitting with k = 0 tabulated matches A(0) exactly (match_steady=True)")
    m = data.m
    pos = table.k > 0
    k = table.k[pos]
    if k.size < 2:
        raise ValueError("vector fitting needs at least two reduced frequencies k > 0")
    s = 1j * k
    A = table.A[pos]
    G = (A - data.A0[None]) / s[:, None, None] if data.match_steady else A
    net = skrf.Network(frequency=skrf.Frequency.from_f(k / (2 * np.pi), unit="hz"), s=G)
    vf = VectorFitting(net)
    vf.max_iterations = int(max_iterations)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        vf.vector_fit(n_poles_real=n_poles - 2 * complex_pairs, n_poles_cmplx=complex_pairs, init_pole_spacing="log",
                      fit_constant=True, fit_proportional=True, enforce_dc=False)
    elapsed = time.perf_counter() - t0
    not_converged = [str(w.message) for w in caught if "converge" in str(w.message).lower()]
    poles = np.asarray(vf.poles, dtype=complex)
    if np.any(poles.real >= 0):
        raise RuntimeError(f"vector fitting returned unstable poles {poles[poles.real >= 0].tolist()}")
    res = np.asarray(vf.residues, dtype=complex).reshape(m, m, -1)  # responses row-major (i, j)
    d = np.real(vf.constant_coeff).reshape(m, m)
    e = np.real(vf.proportional_coeff).reshape(m, m)
    # scikit-rf lists one pole per pair (Im > 0); the conjugate carries the conjugate residue
    full_poles, full_res = [], []
    for l, p in enumerate(poles):
        r_l = res[..., l]
        if abs(p.imag) <= 1e-12 * abs(p):
            full_poles.append(p.real)
            full_res.append(r_l.real)
        else:
            full_poles += [p, np.conj(p)]
            full_res += [r_l, np.conj(r_l)]
    full_poles = np.array(full_poles, dtype=complex)
    full_res = np.array(full_res, dtype=complex)
    if data.match_steady:
        poly = np.stack([d, e], axis=-1)
    else:  # A = d + s e + sum r/(s - p): A0 = d - sum r/p, A1 = e, lag residues r/p
        A0 = d - np.real(np.sum(full_res / full_poles[:, None, None], axis=0))
        poly = np.stack([A0, e, np.zeros((m, m))], axis=-1)
        full_res = full_res / full_poles[:, None, None]
    info = {"method": "vector_fitting", "solver": f"scikit-rf {skrf.__version__}", "n_poles": n_poles,
            "complex_pairs": int(complex_pairs), "time": elapsed, "converged": not not_converged,
            "status": "converged" if not not_converged else "max_iterations", "steady_matched": data.match_steady}
    if not_converged:
        warnings.warn(f"vector fitting did not converge in {max_iterations} pole relocations: {not_converged[0]}",
                      RuntimeWarning, stacklevel=2)
    return _model(data, poly, full_poles, full_res, rank_tol, info)


def _aaa_candidates(data, poles, bounds):
    """Poles of one AAA step as the adapter uses them: unstable ones reflected, out-of-bounds ones dropped.

    Returns the conjugate-closed set (real poles, then one representative per pair) and the
    numbers reflected and dropped.
    """
    lo, hi = bounds
    poles = np.asarray(poles, dtype=complex)
    unstable = poles.real >= 0
    poles = np.where(unstable, -np.conj(poles), poles)  # reflection p -> -conj(p)
    poles = poles[poles.real < 0]  # poles on the imaginary axis have no reflection
    inside = (np.abs(poles) >= -hi) & (np.abs(poles) <= -lo)
    if data.complex:
        kept, order = [], np.argsort(np.abs(poles[inside]))
        for q in poles[inside][order]:  # a reflected pole may fall on another: keep one
            if not any(abs(q - r) <= 1e-8 * abs(q) for r in kept):
                kept.append(q)
        kept = np.array(kept, dtype=complex)
    else:
        real, upper = conjugate_closed(poles[inside])
        real = real[np.r_[True, np.diff(real) > 1e-8 * np.abs(real[1:])]] if real.size else real
        kept = np.concatenate([real.astype(complex), upper])
    return kept, int(np.sum(unstable)), int(np.sum(~inside))


def fit_aaa(table, n_poles, *, rank_tol=1e-8, seed=0, pole_bounds=None, weights=None, match_steady=True,
            backward_table=None):
    r"""AAA (scipy) poles of the table, residues by least squares on J, minimally realized.

    Parameters
    ----------
    table : rfa.GAFTable
    n_poles : int
        Largest number of poles: AAA runs with at most ``n_poles + 1`` support points, and
        the poles of each of its steps (2 to ``n_poles + 1`` support points) are tried.
    rank_tol : float
        Relative tolerance of the rank of each residue (:func:`rfa.minimal_realization`).
    seed : int
        Seed of the random combination of the elements that AAA approximates.
    pole_bounds : (float, float), optional
        (lower, upper) < 0: poles are kept when :math:`-\text{upper} \le |p| \le
        -\text{lower}`, the bounds every fit of the project uses (default those of
        :func:`rfa.fit_minimum_state`, 0.5 min(k_1, k_max/100) to 10 k_max). AAA's poles far
        outside the tabulated range carry large residues that cancel the polynomial terms.
    weights : array_like, optional
        :math:`w_{ijk}` of the residue fit (and the combination), as in the other fits.
    match_steady : bool
    backward_table : rfa.GAFTable, optional
        Complex-mode tables: the table of phase number N - n (both travelling directions).

    Returns
    -------
    rfa.RationalModel
        ``fit_info``: method ``"aaa"``, the AAA step kept (``support_points``) and the J of
        each step tried (``J_by_support_points``), poles kept, ``reflected_unstable``,
        ``dropped_outside_bounds`` (of the step kept), ranks, time, J.

    Raises
    ------
    ValueError
        scipy without AAA, bad sizes; ``RuntimeError`` when no AAA step gives a pole
        inside the pole bounds.

    Notes
    -----
    The least-squares residues of a pole set that contains the poles of a smaller one fit
    at least as well, but AAA's pole sets are not nested; the best of the steps is the
    fit with at most ``n_poles`` AAA poles. Ties go to the fewer support points.
    """
    if not has_aaa():
        raise ValueError("AAA needs scipy >= 1.15 (scipy.interpolate.AAA)")
    from scipy.interpolate import AAA

    n_poles = integer("n_poles", n_poles)
    data = FitData(table, weights=weights, match_steady=match_steady, backward_table=backward_table)
    rng = np.random.default_rng(seed)
    m = data.m
    c = rng.standard_normal((m, m))
    f = np.einsum("kij,ij->k", data.scale * data.target, c)
    z = data.s
    if not data.complex:  # conjugate points: AAA sees the symmetry of a real table
        pos = data.k > 0
        z, f = np.concatenate([np.conj(z[pos][::-1]), z]), np.concatenate([np.conj(f[pos][::-1]), f])
    bounds = check_pole_bounds(pole_bounds, data)
    t0 = time.perf_counter()
    best, tried = None, {}
    for terms in range(2, n_poles + 2):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            approx = AAA(z, f, max_terms=terms, rtol=1e-13)
        kept, reflected, outside = _aaa_candidates(data, approx.poles(), bounds)
        if kept.size:
            poly, full_poles, full_res, J = residue_lstsq(data, kept)
            tried[terms] = J
            log.info("AAA with %d support points: %d poles (%d reflected, %d outside dropped), J = %.4e",
                     terms, full_poles.size, reflected, outside, J)
            if best is None or J < best[0] * (1 - 1e-9):
                best = (J, terms, poly, full_poles, full_res, reflected, outside)
        if np.size(approx.support_points) < terms:  # AAA met its tolerance: more terms change nothing
            break
    if best is None:
        raise RuntimeError(f"AAA with up to {n_poles} poles gave no pole inside the pole bounds {list(bounds)}")
    J, terms, poly, full_poles, full_res, reflected, outside = best
    elapsed = time.perf_counter() - t0
    info = {"method": "aaa", "solver": "scipy.interpolate.AAA", "n_poles": n_poles, "seed": seed,
            "support_points": int(terms), "J_by_support_points": {int(t): float(v) for t, v in tried.items()},
            "reflected_unstable": reflected, "dropped_outside_bounds": outside, "pole_bounds": list(bounds),
            "time": elapsed, "converged": True, "status": "ok", "steady_matched": data.match_steady,
            "weighted": weights is not None}
    return _model(data, poly, full_poles, full_res, rank_tol, info)
