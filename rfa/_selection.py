r"""Automated choice of the number of poles: error versus states, Pareto front, smallest adequate model.

The number of auxiliary states is what a time simulation or a state-space flutter
analysis pays for: n_p for the minimum-state form, m per lag for Roger's form. The sweep
fits each size with restarts and several initial-pole strategies (log-spaced over the
tabulated k range, random as in the paper, continuation from the n - 1 pole fit) and,
for Roger, optimises the lag values themselves around the convex inner fit.
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .checks import integer, positive
from ._error import fit_error
from ._fitdata import FitData, TooFewDataError, check_pole_bounds
from ._for_flutter import _criterion, _fit_normalisation, _fit_size, _sizes
from ._minimum_state import _TIE
from ._registry import get_formulation
from ._roger_lags import optimize_roger_lags  # noqa: F401  (its former home)

__all__ = ["PoleSelection", "SelectionPoint", "select_poles"]

log = logging.getLogger(__name__)

#: J of two sizes both below this (exact to rounding) are a tie, as are J closer than the fits' own _TIE
#: (relative): the smaller model wins (tol=None)
_EXACT_J = 1e-12


@dataclass(frozen=True)
class SelectionPoint:
    """One fitted size of a sweep.

    Attributes
    ----------
    n_poles : int
        Poles (minimum state) or lags (Roger).
    n_states : int
        Auxiliary states of the model.
    J, max_relative_error : float
        From :func:`rfa.fit_error` (with the sweep's weights; with the flutter criterion on the
        fitted k range, with the physical weights of the kept fit).
    converged : bool
        Whether the solver reported convergence for the kept fit.
    time : float
        Fitting time of this size, s.
    model : rfa.RationalModel
    flutter : (float, float) or None
        With ``system`` and ``speeds``: (V_f, omega_f) of the model's state space.
    speed_error, frequency_error, damping_error : float or None
        With ``system`` and ``speeds``: the flutter errors of :class:`rfa.FitIteration`.
    meets_flutter : bool or None
        With ``system`` and ``speeds``: whether the model meets the flutter tolerances.
    """

    n_poles: int
    n_states: int
    J: float
    max_relative_error: float
    converged: bool
    time: float
    model: object = field(repr=False)
    flutter: tuple | None = None
    speed_error: float | None = None
    frequency_error: float | None = None
    damping_error: float | None = None
    meets_flutter: bool | None = None


@dataclass(frozen=True)
class PoleSelection:
    """Result of :func:`rfa.select_poles`.

    Attributes
    ----------
    formulation : str
    tol : float or None
        The target J; None: a state budget (the lowest J of the sizes fitted).
    points : list of SelectionPoint
        Every size fitted, by increasing number of states.
    front : list of SelectionPoint
        The Pareto front: the points with a lower J than every smaller model.
    model : rfa.RationalModel or None
        The smallest model with J <= tol (``criterion`` "J"; with ``tol`` None the model of
        lowest J), or meeting the flutter tolerances (``criterion`` "flutter"); None if no
        size did (a warning is then issued).
    criterion : str
        "J", or "flutter" when ``system`` and ``speeds`` were given.
    """

    formulation: str
    tol: float
    points: list
    front: list
    model: object
    criterion: str = "J"

    def table(self):
        """Rows (n_poles, n_states, J, max_relative_error, converged, time) of all points."""
        return [(p.n_poles, p.n_states, p.J, p.max_relative_error, p.converged, p.time) for p in self.points]

    def __repr__(self):
        chosen = None if self.model is None else self.model.n_states
        return (f"PoleSelection(formulation={self.formulation!r}, tol={self.tol!r}, sizes={len(self.points)}, "
                f"front_states={[p.n_states for p in self.front]}, chosen_states={chosen})")


def _pareto(points):
    front, best = [], np.inf
    for p in sorted(points, key=lambda p: p.n_states):
        if p.J < best:
            front.append(p)
            best = p.J
    return front


def select_poles(table, formulation="ms", *, max_states=8, tol=1e-3, restarts=3, seed=0, weights=None,
                 match_steady=True, pole_bounds=None, stop_at_tol=True, backward_table=None, system=None, speeds=None,
                 flutter_tol=0.005, damping_tol=0.1, analysis=None, **fit_options):
    r"""Sweep the number of poles and return the error-versus-states front and the smallest adequate model.

    Adequate means J <= ``tol`` (``tol`` None: the lowest J within ``max_states``) or, given ``system`` and ``speeds``, a flutter behaviour that
    matches the table's: the criterion of :func:`rfa.fit_for_flutter` (state-space flutter
    speed and frequency within ``flutter_tol`` of p-k on the table, damping of the lightly
    damped roots within ``damping_tol``, no unstable root the table does not have), each size
    fitted on the k range the speeds need with the physical weights (reweighted while it
    helps) unless ``weights`` are given.

    Parameters
    ----------
    table : rfa.GAFTable
    formulation : str
        A name of the registry (:func:`rfa.formulations`), e.g. ``"ms"``: minimum state
        by NLS (:func:`rfa.fit_minimum_state`), each size started from a Roger-SVD guess,
        continuation from the previous size and seeded random poles; ``"als"``: the
        Appendix-A baseline from random poles; ``"roger"``: Roger's form with the lags
        optimised (outer L-BFGS-B on log b around the convex fit), started log-spaced and
        by continuation.
    max_states : int
        Largest number of auxiliary states tried (Roger: lags up to max_states // m); a
        size whose fit has more states ends the sweep.
    tol : float or None
        Target J (Appendix A, with ``weights``). None: no target but a state budget, for
        tables on which no useful J is reachable with ``max_states`` (the compressible
        compressor row, whose acoustic cut-on cusps leave J = 0.05-0.4 at 8 states): every
        size up to ``max_states`` is fitted and the model is the one of lowest J, the
        smaller one on a tie (J within 1e-8 relative, or both below 1e-12: exact to
        rounding); no warning about a target; ``stop_at_tol`` does not apply. Not with the
        flutter criterion.
    restarts, seed : int
        Starts per size for the minimum-state fits and their seed.
    weights : array_like, optional
        :math:`w_{ijk}` used in the fits and in the reported J.
    match_steady : bool
    pole_bounds : (float, float), optional
    stop_at_tol : bool
        Stop the sweep at the first size meeting ``tol`` (default); False fits every size.
    **fit_options
        Options of the formulation's fit (e.g. ``pole_separation``, ``max_iter`` of the
        minimum-state NLS); an option it does not take is a ``ValueError``.
    backward_table : rfa.GAFTable, optional
        Complex-mode tables (phase number 0 < n < N/2): the table of phase number N - n
        on the same k. The fit then also matches :math:`A_n(-ik) = \overline{A_{N-n}(ik)}`,
        so that the model holds for the waves travelling both ways (the roots with
        Im p < 0 of a complex system); without it those roots rest on the model's
        extrapolation to negative k. Needs complex coefficients.
    system : object, optional
        The structure (K, M, C, reference_length, density, as :class:`flutter.AeroelasticSystem`):
        with ``speeds``, the choice is by flutter behaviour instead of J (``tol`` is then
        only reported). Real systems only.
    speeds : array_like, shape (nV,), optional
        Flow speeds of interest, increasing.
    flutter_tol, damping_tol : float
        The tolerances of :func:`rfa.fit_for_flutter` (``tol`` and ``damping_tol`` there).
    analysis : rfa.FlutterAnalysis, optional
        Default :func:`rfa.flutter_analysis`.

    Returns
    -------
    PoleSelection

    Warns
    -----
    RuntimeWarning
        When no size reaches ``tol``, or a fit did not converge (see ``points[i].converged``).

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 2.0, 12)
    >>> s = 1j * k
    >>> tab = rfa.GAFTable(k, (1.0 + s / (s + 0.3) + s / (s + 1.5))[:, None, None], 1.0)
    >>> sel = rfa.select_poles(tab, "ms", max_states=4, tol=1e-8)
    >>> sel.model.n_states
    2

    A state budget: every size up to ``max_states``, the lowest J kept.

    >>> budget = rfa.select_poles(tab, "ms", max_states=3, tol=None)
    >>> [p.n_states for p in budget.points], budget.model.n_states
    ([1, 2, 3], 2)
    """
    form = get_formulation(formulation)
    formulation = form.name
    max_states = integer("max_states", max_states, 1)
    restarts = integer("restarts", restarts, 1)
    if tol is not None:
        tol = positive("tol (the target J; None: a state budget)", tol)
    form.check_options(fit_options)
    if (system is None) != (speeds is None):
        raise ValueError("system and speeds go together: give both for the flutter criterion, or neither")
    if system is not None:
        if tol is None:
            raise ValueError("tol=None (a state budget) is a J criterion: with system and speeds the flutter "
                             "tolerances decide (flutter_tol, damping_tol)")
        if backward_table is not None:
            raise ValueError("the flutter criterion handles real systems: backward_table is not supported with system")
        return _select_for_flutter(table, form, system, speeds, max_states=max_states, tol=tol, restarts=restarts,
                                   seed=seed, weights=weights, match_steady=match_steady, pole_bounds=pole_bounds,
                                   stop_at_tol=stop_at_tol, flutter_tol=flutter_tol, damping_tol=damping_tol,
                                   analysis=analysis, fit_options=fit_options)
    data = FitData(table, weights=weights, match_steady=match_steady, backward_table=backward_table)
    check_pole_bounds(pole_bounds, data)  # bad bounds fail before any fit
    m = data.m
    fewest = form.states(1, m)[0]
    if fewest > max_states:
        raise ValueError(f"max_states = {max_states} allows no {form.title} model: each {form.size_name} costs "
                         f"{'m = ' if fewest == m else ''}{fewest} states")
    sizes = [n for n in range(1, max_states + 1) if form.states(n, m)[0] <= max_states]
    points, previous, chosen = [], None, None
    for n in sizes:
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            try:
                options = form.sweep_options(restarts=restarts, seed=seed + n, pole_bounds=pole_bounds,
                                             weights=weights, match_steady=match_steady, backward_table=backward_table)
                model = form.fit(table, n, previous=previous, **options, **fit_options)
                converged = bool(model.fit_info.get("converged", False))
                previous = model
            except TooFewDataError as exc:  # more unknowns than data: the sweep ends here
                log.info("select_poles: size %d not fitted: %s", n, exc)
                if not points:
                    raise
                break
        if model.n_states > max_states:
            if not points:
                raise ValueError(f"max_states = {max_states} allows no {form.title} model: its smallest fit has "
                                 f"{model.n_states} states")
            log.info("select_poles: size %d has %d states > max_states = %d: the sweep ends", n, model.n_states,
                     max_states)
            break
        elapsed = time.perf_counter() - t0
        err = fit_error(model, table, weights=weights, backward_table=backward_table)
        point = SelectionPoint(n, model.n_states, err.J, err.max_relative_error, converged and not caught,
                               elapsed, model)
        points.append(point)
        log.info("select_poles %s: %d poles, %d states, J = %.4e (%.2f s)", formulation, n, model.n_states,
                 err.J, elapsed)
        if chosen is None and tol is not None and err.J <= tol:
            chosen = model
            if stop_at_tol:
                break
    not_converged = [p.n_poles for p in points if not p.converged]
    if not_converged:
        warnings.warn(f"select_poles: the fits with {not_converged} poles/lags did not converge (see points)",
                      RuntimeWarning, stacklevel=2)
    finite = [p for p in points if np.isfinite(p.J)]
    if tol is None and finite:  # a state budget: the lowest J, the smaller model where J differs only by rounding
        low = min(p.J for p in finite)
        chosen = next(p.model for p in finite if p.J <= max(low * (1 + _TIE), _EXACT_J))
    elif tol is None:
        warnings.warn(f"select_poles: no {formulation} fit with at most {max_states} states has a finite J",
                      RuntimeWarning, stacklevel=2)
    elif chosen is None:
        warnings.warn(f"select_poles: no {formulation} model with at most {max_states} states reaches J <= {tol:g} "
                      f"(best J = {min(p.J for p in points):.4g})", RuntimeWarning, stacklevel=2)
    return PoleSelection(formulation, tol, points, _pareto(points), chosen)


def _select_for_flutter(table, form, system, speeds, *, max_states, tol, restarts, seed, weights, match_steady,
                        pole_bounds, stop_at_tol, flutter_tol, damping_tol, analysis, fit_options):
    """The sweep of :func:`select_poles` with the flutter criterion of :func:`rfa.fit_for_flutter`."""
    normalisation, fit_options = _fit_normalisation(form, fit_options)
    crit = _criterion(table, system, speeds, tol=flutter_tol, damping_tol=damping_tol, analysis=analysis,
                      normalisation=normalisation)
    sizes = _sizes(form, table.n_modes, 1, max_states)
    # weights given for the whole table, restricted to the k range of the fit
    user_weights = None if weights is None else FitData(table, weights=weights).weights[:crit.fit_table.n_k]
    options = dict(fit_options, restarts=restarts, seed=seed, match_steady=match_steady, pole_bounds=pole_bounds)
    gain = np.ones(crit.k_r.size)
    points, chosen, size = [], None, None
    for n in sizes:
        t0 = time.perf_counter()
        try:
            size, gain = _fit_size(crit, form, n, gain, weights=user_weights,
                                   max_reweights=2 if user_weights is None else 0, options=options,
                                   start=None if size is None else size.model)
        except TooFewDataError as exc:
            log.info("select_poles: size %d not fitted: %s", n, exc)
            if not points:
                raise
            break
        model, check = size.model, size.check
        err = fit_error(model, crit.fit_table, weights=size.weights)
        meets = size.outcome == "converged"
        points.append(SelectionPoint(n, model.n_states, err.J, err.max_relative_error,
                                     bool(model.fit_info.get("converged", True)), time.perf_counter() - t0, model,
                                     check["roots"].flutter, float(check["speed_error"]),
                                     float(check["frequency_error"]), float(check["damping_error"]), meets))
        log.info("select_poles %s (flutter): %d states, V_f %s, damping %.3f -> %s", form.name, model.n_states,
                 check["roots"].flutter, check["damping_error"], size.outcome)
        if meets and chosen is None:
            chosen = model
        if stop_at_tol and (meets or size.outcome == "reference_limited"):
            break
    if chosen is None:
        last = points[-1]
        why = ("the deviations left are p-k's own (harmonic approximation), which no fit removes"
               if size.outcome == "reference_limited" else f"up to {max_states} states")
        warnings.warn(f"select_poles: no {form.name} model meets the flutter tolerances ({flutter_tol:g} on the "
                      f"flutter speed, {damping_tol:g} on the damping; last: {100 * last.speed_error:+.3g} %, "
                      f"{last.damping_error:.3g}): {why}", RuntimeWarning, stacklevel=3)
    return PoleSelection(form.name, float(tol), points, _pareto(points), chosen, criterion="flutter")
