"""One analysis chain for any case: table -> MS fit with pole selection -> flutter -> time response.

The typical section and each phase number of the compressor row go through the same
:func:`run_case`; a case differs only by its :class:`StudyCase` description.
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

import rfa

from .._eigen import state_space_eigen
from .._fixed_point import fixed_point
from .._identify import identify
from .._newmark import initial_velocity, newmark, time_step
from .._pk import pk
from .._plots import flutter_diagram
from .._units import TYPICAL_SECTION, Units, units_for
from ..io import save_system
from . import _figures

__all__ = ["StudyCase", "DeferredCase", "FigureJob", "run_case", "compute_case"]

log = logging.getLogger("flutter.study")

_METHODS = {"pk": "double scanning (table)", "fixed_point": "fixed point (MS model)",
            "state_space": "state space (MS model)"}


@dataclass
class StudyCase:
    """What :func:`run_case` needs to know about a case.

    Attributes
    ----------
    name : str
        Short identifier, used for file names.
    title : str
        Heading of the report section.
    system : flutter.AeroelasticSystem
    table : rfa.GAFTable
    backward_table : rfa.GAFTable or None
        Complex systems (phase number 0 < n < N/2): the table of phase number N - n at the
        same k. Double scanning needs it for the backward travelling roots, and the
        minimum-state fit uses it to hold for both travelling directions.
    velocities : ndarray, shape (nV,)
        Speeds of the flutter diagrams, increasing.
    nominal_velocity : float or None
        Speed of the time simulation; None: ``nominal_fraction`` times the state-space
        flutter speed (or the last speed if there is no flutter in the range).
    nominal_fraction : float
    exact_roots : callable or None
        V -> exact roots p (m,) for the comparison table, when the case has them.
    max_states : int
        Largest number of auxiliary states tried by the pole selection.
    formulation : str
        Formulation of the pole selection (a name of :func:`rfa.formulations`): "ms"
        (minimum state, real poles) or "ms-complex" (minimum state with complex-conjugate
        pole pairs).
    tol : float or None
        Target fit error J of the pole selection (``fit="select"``; the flutter-aware fit has
        its own tolerances, on the flutter point and the damping: :func:`rfa.fit_for_flutter`).
        None: a state budget, the lowest J with at most ``max_states`` states (``tol`` of
        :func:`rfa.select_poles`), for tables on which no useful J target is within reach.
    fit : {"select", "flutter"}
        How the model is made: "select", the pole selection by J (:func:`rfa.select_poles`,
        ``tol``); "flutter", the flutter-aware fit (:func:`rfa.fit_for_flutter` at
        ``velocities``: k range, weights and size from the flutter roots of the table; the
        model's state-space flutter point and lightly damped roots then match p-k on the
        table). ``max_states`` bounds both.
    units : flutter._units.Units, optional
        How speeds, frequencies and times are written: SI (m/s, Hz, s) or the typical
        section's nondimensional units (b omega_theta, omega_theta, 1/omega_theta).
        Default from ``velocity_unit`` and ``frequency_unit``, else SI with Hz.
    velocity_unit, frequency_unit : str, optional
        The same as names ("m/s" with "Hz" or "rad/s"; "b omega_theta" with "omega_theta");
        set from ``units`` when not given.
    fit_options : dict
        Further options of the formulation's fit, for the pole selection and the
        flutter-aware fit alike (for example ``pair_damping`` of the compressible compressor
        row's complex pairs).
    restarts : int
        Starts per size of the pole selection (``restarts`` of :func:`rfa.fit_minimum_state`):
        1 runs the continuation from the previous size and log-spaced poles (real-pole
        fits; log-spaced only with complex pairs); random starts never won on the
        built-in cases and cost as much as both.
    steps_per_period : int
        Newmark steps per period of the highest aeroelastic mode (the paper used 60).
    periods : float
        Longest simulation, in periods of the lowest aeroelastic mode; shorter when every
        mode has decayed by 1e-4 before (at least a quarter of it).
    description : str
        Markdown paragraph for the report.
    second_abscissa : (str, callable) or None
        Label and function V -> value of a second abscissa of the flutter diagram (the
        paper plots the mass flow beside the upstream speed).
    """

    name: str
    title: str
    system: object
    table: rfa.GAFTable
    velocities: np.ndarray
    backward_table: rfa.GAFTable | None = None
    nominal_velocity: float | None = None
    nominal_fraction: float = 0.8
    exact_roots: Callable | None = None
    max_states: int = 8
    formulation: str = "ms"
    tol: float | None = 1e-2
    fit: str = "select"
    units: Units | None = None
    velocity_unit: str | None = None
    frequency_unit: str | None = None
    restarts: int = 1
    fit_options: dict = field(default_factory=dict)
    steps_per_period: int = 60
    periods: float = 40.0
    description: str = ""
    second_abscissa: tuple | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.fit not in ("select", "flutter"):
            raise ValueError(f"fit must be 'select' or 'flutter', got {self.fit!r}")
        own = sorted(set(self.fit_options) & {"restarts", "backward_table", "max_states", "tol", "formulation",
                                              "system", "speeds"})
        if own:
            raise ValueError(f"fit_options {own}: the case sets these itself (its attributes of those names)")
        if self.fit == "flutter" and self.backward_table is not None:
            raise ValueError("fit='flutter' handles real systems: a case with a backward_table needs fit='select'")
        if self.units is None:
            if self.velocity_unit in (None, "m/s"):
                self.units = units_for(frequency=self.frequency_unit or "Hz")
            elif self.velocity_unit == TYPICAL_SECTION.velocity and self.frequency_unit in (None, "omega_theta"):
                self.units = TYPICAL_SECTION
            else:
                raise ValueError(f"velocity_unit {self.velocity_unit!r} with frequency_unit {self.frequency_unit!r}: "
                                 "use 'm/s' with 'Hz' or 'rad/s', or 'b omega_theta' with 'omega_theta'")
        for name, value in (("velocity_unit", self.units.velocity), ("frequency_unit", self.units.frequency)):
            given = getattr(self, name)
            if given is not None and given != value:
                raise ValueError(f"{name} {given!r} contradicts units ({value!r})")
            setattr(self, name, value)

    @property
    def frequency_scale(self):
        """Factor from rad per unit time to :attr:`frequency_unit`."""
        return self.units.frequency_scale


@dataclass(frozen=True)
class DeferredCase:
    """A :class:`StudyCase` built where it runs: in the worker process of :func:`flutter.study.run_study`.

    Building a case computes its tables (the compressor row's cascade strips: about a
    second per phase number); deferred, the tables of the cases are computed in parallel
    by the workers instead of one after the other before the cases start.

    Attributes
    ----------
    name, title : str
        As the built case's (the report names a case whose build failed by them).
    build : callable
        () -> StudyCase.
    cost : float
        Relative run time, to start the longest cases first (any positive scale).
    """

    name: str
    title: str
    build: Callable = field(repr=False)
    cost: float = 1.0

    def resolve(self):
        """The built :class:`StudyCase`, checked to carry this case's name."""
        case = self.build()
        if not isinstance(case, StudyCase) or case.name != self.name:
            raise ValueError(f"deferred case {self.name!r}: build() must return a StudyCase named {self.name!r}, "
                             f"got {case!r:.80}")
        return case


def _flutter_summary(res, case):
    point = res.flutter_point()
    div = res.divergence_point()
    fs = case.frequency_scale
    out = {
        "flutter_velocity": None if point is None else float(point[0]),
        "flutter_frequency": None if point is None else float(point[1] * fs),
        "unconverged_roots": int((~res.converged).sum()),
        "out_of_table_roots": int((~res.in_range).sum()),
        # every crossing (onsets and recoveries) and hump, frequencies in the case's unit
        "crossings": [dict(velocity=float(c.velocity), frequency=float(c.frequency * fs), label=c.label,
                           onset=bool(c.onset)) for c in res.crossings()],
        "humps": [dict(velocity=float(h.velocity), damping=float(h.damping), label=h.label) for h in res.humps()],
    }
    if div is not None:
        out["divergence_velocity"] = float(div)
    if res.method == "pk":
        info = res.info.get("interpolation", {})
        onsets = res.info.get("interpolation_error") or []
        out["interpolation"] = info.get("method")
        out["interpolation_poles"] = [info[t]["n_poles"] for t in ("forward", "re", "im") if "n_poles" in info.get(t, {})]
        first = min(onsets, key=lambda e: e["velocity"]) if onsets else None
        out["interpolation_error"] = None if first is None else float(first["relative_error"])
    return out


def _row_at(res, V):
    """Branches of ``res`` at the speed nearest V: (frequency rad/s, damping, direction, canonical p).

    The canonical eigenvalue is p for the phase-n direction and conj(p) for the backward
    one, so that branches of the two directions are compared in the upper half plane.
    """
    i = int(np.argmin(np.abs(res.velocity - V)))
    p = res.eigenvalues[i]
    return res.frequency[i], res.damping[i], res.direction, np.where(res.direction > 0, p, np.conj(p))


def _damping(p):
    """a = -Re p / |Im p| (design-notes convention)."""
    return -np.real(p) / np.abs(np.imag(p))


def _simulation_steps(p, dt, periods, decay=1e-4, max_steps=40000):
    """Steps covering the decay of every oscillatory root by ``decay``, at most ``periods`` of the lowest one.

    At least a quarter of ``periods`` is simulated so that growing or lightly damped modes
    are seen over several cycles.
    """
    osc = np.abs(p.imag) > 0
    T_low = 2 * np.pi / np.abs(p.imag[osc]).min()
    rates = -p.real[osc]
    t_decay = np.log(1 / decay) / rates.min() if np.all(rates > 0) else np.inf
    duration = float(np.clip(t_decay, 0.25 * periods * T_low, periods * T_low))
    return int(min(max_steps, np.ceil(duration / dt)))


def _match_identified(ident, branch_freq):
    """For each branch (signed rad/s) the identified (frequency, damping) closest in frequency.

    Each coordinate's signal may hold several modes (paper Table 5); the mode is taken from
    the signal where its amplitude is largest.
    """
    f = np.atleast_2d(ident.frequency)
    a = np.atleast_2d(ident.damping)
    amp = np.atleast_2d(ident.amplitude)
    out = []
    for w in branch_freq:
        if w == 0:  # a real root (a free structure's zero root): nothing oscillates to identify
            out.append((np.nan, np.nan))
            continue
        rel = np.abs(f - w) / abs(w)
        cand = np.where(np.isfinite(rel) & (rel < 0.05), amp, -np.inf)
        if not np.isfinite(cand).any():
            out.append((np.nan, np.nan))
            continue
        idx = np.unravel_index(np.argmax(cand), cand.shape)
        out.append((float(abs(f[idx])), float(a[idx])))
    return out


def run_case(case, out_dir, *, progress=None):
    """Run the whole chain on ``case`` and write its figures into ``out_dir``.

    Steps: automatic minimum-state pole selection on the table, flutter diagrams by
    double scanning (table), the fixed point and the exact state-space eigenvalues (MS
    model), a Newmark response at the nominal speed with identified frequencies and
    damping, and the comparison table of methods at that speed (like the paper's
    Tables 3, 5, 7).

    Parameters
    ----------
    case : StudyCase
    out_dir : path-like
        Existing folder for the figures, the table and the model file.
    progress : callable or None
        Called with a short text after each step (progress bars).

    Returns
    -------
    dict
        JSON-serialisable results; figure paths are relative to ``out_dir``.
    """
    result, figures = compute_case(case, out_dir, progress=progress)
    for job in figures:
        job.render()
    return result


def compute_case(case, out_dir, *, progress=None):
    """:func:`run_case` without drawing its figures: (results, the :class:`FigureJob` that draw them).

    The figures take about a third of a case's time; :func:`flutter.study.run_study`
    draws them in whichever worker process is free.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result, figures = _run_case(case, Path(out_dir), progress or (lambda text: None))
    notes = []
    for w in caught:  # solver notes (flagged roots, tolerance not met, ...) go into the report
        text = f"{w.category.__name__}: {w.message}"
        if text not in notes:
            notes.append(text)
    result["warnings"] = notes
    return result, figures


@dataclass(frozen=True)
class FigureJob:
    """One figure of a case: ``function(*args, **kwargs)`` writes it (picklable, so any worker draws it)."""

    function: Callable
    args: tuple
    kwargs: dict = field(default_factory=dict)

    def render(self):
        """Draw and write the figure (matplotlib's warnings go to the log, not into the report)."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.function(*self.args, **self.kwargs)
        for w in caught:
            log.info("figure %s: %s", self.args[-1], w.message)


#: Elements of A drawn in a case's fit figure (the largest ones).
_FIT_ELEMENTS = 4

#: Samples per period of the highest aeroelastic root that the identification of the time response keeps.
_IDENT_SAMPLES_PER_PERIOD = 6


def _flutter_figure(results, path, **options):
    """:func:`flutter._plots.flutter_diagram` returning nothing (no Figure to send between processes)."""
    flutter_diagram(results, path, **options)


def _run_case(case, out_dir, step):
    figures = []
    name, fs, units = case.name, case.frequency_scale, case.units
    V = np.asarray(case.velocities, dtype=float)
    result = {"name": name, "title": case.title, "description": case.description, "velocity_unit": units.velocity,
              "frequency_unit": units.frequency, "time_unit": units.time, "nondimensional": units.nondimensional,
              "units": units.sentence(), "speed_range": [float(V[0]), float(V[-1])], "n_speeds": int(V.size),
              "speeds": V.tolist(),
              "figures": {}, "meta": case.meta}
    table, system, back = case.table, case.system, case.backward_table
    # the inputs beside the results, so that every sweep can be rerun with the command line
    table.save(out_dir / f"{name}_table.csv")
    save_system(system, out_dir / f"{name}_system.npz", units="nondimensional" if units.nondimensional else "SI")
    result["table"] = {"file": f"{name}_table.csv", "system_file": f"{name}_system.npz", "n_modes": table.n_modes,
                       "n_k": table.n_k, "k_range": list(table.k_range), "reference_length": table.reference_length,
                       "labels": list(table.labels)}
    if back is not None:
        back.save(out_dir / f"{name}_backward_table.csv")
        result["table"]["backward_file"] = f"{name}_backward_table.csv"

    # ------------------------------------------------------------- fit: pole selection by J, or flutter-aware
    t0 = time.perf_counter()
    form = rfa.get_formulation(case.formulation)
    if case.fit == "flutter":
        model, result["fit"] = _flutter_fit(case, form)
    else:
        model, result["fit"] = _selected_fit(case, form)
    fit_time = time.perf_counter() - t0
    err = rfa.fit_error(model, table, backward_table=back)
    model.save(out_dir / f"{name}_model.npz", table=table)
    result["fit"].update({
        "formulation": form.title, "method": form.name, "n_poles": model.n_states, "two_sided": back is not None,
        "poles": _pole_list(model.poles), "J": float(err.J), "J_modal": float(err.J_modal),
        "max_relative_error": float(err.max_relative_error), "worst": [int(x) for x in err.worst],
        "worst_k": float(err.worst_k), "tol": case.tol, "time_s": fit_time, "model_file": f"{name}_model.npz",
        "restarts": case.restarts, "options": dict(case.fit_options)})
    result["fit"].setdefault("tol_met", None if case.tol is None else bool(err.J <= case.tol))
    front = result["fit"]["front"]
    model_label = (f"MS {model.n_states} poles" if form.name == "ms" else
                   f"{form.name.upper()} {model.n_states} states")
    shown = _figures.largest_elements(table, _FIT_ELEMENTS)
    figures.append(FigureJob(_figures.plot_fit, (table, {model_label: model}, out_dir / f"{name}_fit.png"),
                             dict(count=_FIT_ELEMENTS, title=f"{case.title}: table and minimum-state fit",
                                  backward_table=back)))
    result["fit"]["elements_shown"] = [[table.labels[i], table.labels[j]] for i, j in shown]
    if case.fit == "flutter":
        figures.append(FigureJob(_figures.plot_flutter_fit,
                                 (result["fit"]["iterations"], {model_label: model}, table,
                                  out_dir / f"{name}_selection.png"),
                                 dict(tolerances=result["fit"]["tolerances"], kept=result["fit"]["kept"])))
    else:
        figures.append(FigureJob(_figures.plot_selection,
                                 (front, {model_label: model}, table, out_dir / f"{name}_selection.png"),
                                 dict(tol=case.tol, chosen=(model.n_states, err.J))))
    result["figures"].update(fit=f"{name}_fit.png", selection=f"{name}_selection.png")
    step("fit")

    # ------------------------------------------------------------- frequency domain
    if case.nominal_velocity is not None:
        V0 = float(case.nominal_velocity)
    else:
        ss_point = state_space_eigen(system, model, V).flutter_point()
        V0 = float(V[-1]) if ss_point is None else case.nominal_fraction * float(ss_point[0])
    Vs = np.union1d(V, [V0])  # the nominal speed is one of the solved speeds
    timings = {}
    results = {}
    solvers = {
        "pk": lambda: pk(system, table, Vs, backward_table=back),
        "fixed_point": lambda: fixed_point(system, model, Vs),
        "state_space": lambda: state_space_eigen(system, model, Vs),
    }
    for method, solve in solvers.items():
        t0 = time.perf_counter()
        results[method] = solve()
        timings[method] = time.perf_counter() - t0
    result["flutter"] = {m: {**_flutter_summary(r, case), "time_s": timings[m]} for m, r in results.items()}
    second = {}
    if case.second_abscissa is not None:
        label, func = case.second_abscissa
        second = {"second_abscissa": func(Vs), "second_label": label}
    figures.append(FigureJob(_flutter_figure, ({_METHODS[m]: r for m, r in results.items()},
                                               out_dir / f"{name}_flutter.png"),
                             dict(units=units, velocity_label=units.speed_label(), title=case.title, **second)))
    result["figures"]["flutter"] = f"{name}_flutter.png"
    step("flutter")

    # ------------------------------------------------------------- time domain at V0
    dt = time_step(system, case.steps_per_period, model=model, velocity=V0)
    f_ss, a_ss, direction, p_ss = _row_at(results["state_space"], V0)
    n_steps = _simulation_steps(p_ss, dt, case.periods)
    t0 = time.perf_counter()
    out = newmark(system, model, V0, dt, n_steps, v0=initial_velocity(system))
    sim_time = time.perf_counter() - t0
    # Identified on every stride-th sample, _IDENT_SAMPLES_PER_PERIOD per period of the highest root (dt
    # gives steps_per_period of them): the discrete exponentials z = e^{p dt} of Newmark's free response
    # become z^stride, the same p without aliasing, on a tenth of the samples (the QR of the Hankel matrix
    # costs ~ samples x pencil^2: 10x less CPU on the compressor row). The pencil's 120 columns then span ten
    # times as long a window: the Mach 0.5 compressor row's damping came closer to the state space's (phase
    # number 1, 1F: 0.01228 against 0.01223 at the full rate, exact 0.01228); the Mach 0 cases are unchanged
    # (6e-13 in frequency, 4e-11 in damping). Pencil 120 (default min(nt/3, 400)): a pencil well above the
    # model order (2m + n_p exponentials) gives the same poles (120 and 200 agree to 5e-7 on the built-in
    # cases); below ~80 the automatic order starts to differ (1e-5).
    stride = max(1, int(case.steps_per_period // _IDENT_SAMPLES_PER_PERIOD))
    ts, qs = out.t[::stride], out.q[::stride]
    ident = identify(ts, qs, system.n_modes, pencil=min(120, max(2, ts.size // 3)))
    figures.append(FigureJob(_figures.plot_time_response,
                             (out.t, out.q, list(system.labels), ident, out_dir / f"{name}_time.png"),
                             dict(title=f"{case.title}: Newmark at V = {V0:.4g} {units.velocity}",
                                  time_unit=units.time)))
    result["figures"]["time"] = f"{name}_time.png"
    result["time"] = {"velocity": V0, "dt": dt, "n_steps": n_steps, "steps_per_period": case.steps_per_period,
                      "identification_stride": stride,
                      "duration": float(n_steps * dt), "time_s": sim_time}
    step("time response")

    # ------------------------------------------------------------- comparison table
    identified = _match_identified(ident, f_ss * direction)  # identified frequencies are signed
    at_V0 = {method: _row_at(res, V0) for method, res in results.items()}
    rows = []
    for j in range(p_ss.size):
        row = {"mode": results["state_space"].labels[j], "direction": int(direction[j])}
        row["time"] = {"frequency": identified[j][0] * fs, "damping": identified[j][1]}
        for method, (f, a, d, p) in at_V0.items():
            # the same branch in every solver: the nearest root of the same travelling direction
            b = int(np.argmin(np.where(d == direction[j], np.abs(p - p_ss[j]), np.inf)))
            row[method] = {"frequency": float(f[b]) * fs, "damping": float(a[b])}
        rows.append(row)
    if case.exact_roots is not None:
        exact = np.atleast_1d(case.exact_roots(V0))
        for row, pj in zip(rows, _order_like(exact, p_ss)):
            row["exact"] = {"frequency": float(abs(pj.imag)) * fs, "damping": float(_damping(pj))}
    result["comparison"] = {"velocity": V0, "rows": rows}
    step("comparison")
    return result, figures


def _selected_fit(case, form):
    """The smallest model with J <= ``case.tol``, or the lowest J with ``tol`` None (:func:`rfa.select_poles`):
    (model, fit record)."""
    table, back = case.table, case.backward_table
    selection = rfa.select_poles(table, formulation=form.name, max_states=case.max_states, tol=case.tol,
                                 restarts=case.restarts, backward_table=back, **case.fit_options)
    model = selection.model
    if model is None:  # tolerance not met (select_poles warned): keep the best model, say so in the report
        model = min(selection.points, key=lambda pt: pt.J).model
    # J (Appendix A) decides the selection; J_modal is what the NLS minimises (rfa.fit_error has both)
    front = [(pt.n_states, pt.J, pt.max_relative_error,
              float(rfa.fit_error(pt.model, table, backward_table=back).J_modal)) for pt in selection.points]
    starts = []  # the starts the fits ran, in order of first use (continuation, log-spaced, ...)
    for pt in selection.points:
        for run in pt.model.fit_info.get("restarts", ()):
            if run.get("start") not in starts:
                starts.append(run.get("start"))
    # the largest size as select_poles counts it (poles; lags for Roger), for the command line that reruns the fit
    return model, {"criterion": "J", "front": front, "starts": [str(x) for x in starts],
                   "largest_size": selection.points[-1].n_poles}


def _flutter_fit(case, form):
    """The flutter-aware fit (:func:`rfa.fit_for_flutter` at the case's speeds): (model, fit record).

    ``iterations`` is the fit's own record (:meth:`rfa.FlutterFit.rows`), ``front`` each fit's
    states and J for the figure. Tolerances not met: its warning goes into the report's notes.
    """
    fit = rfa.fit_for_flutter(case.table, case.system, case.velocities, formulation=form.name,
                              max_states=case.max_states, restarts=case.restarts, **case.fit_options)
    ref = fit.reference.flutter
    m = case.table.n_modes
    most = int(max(it.n_states for it in fit.iterations) if case.max_states is None else case.max_states)
    record = {
        # the largest size as the command line's --poles counts it (lags for Roger: m states each)
        "largest_size": max([n for n in range(1, most + 1) if form.states(n, m)[1] <= most] or [1]),
        "criterion": "flutter", "status": fit.status, "max_states": most,
        "n_speeds": int(np.size(case.velocities)), "tol_met": fit.converged, "k_max": fit.k_max,
        "n_k_fit": int(fit.table.n_k), "tolerances": {k: float(v) for k, v in fit.tolerances.items()},
        "reference_flutter": None if ref is None else [float(ref[0]), float(ref[1])],
        "iterations": [[float(x) if isinstance(x, (float, np.floating)) else x for x in row] for row in fit.rows()],
        "kept": int(fit.index % len(fit.iterations)), "unverified": len(fit.kept.unverified),
        # each fit's states and J (Appendix A, unweighted, on the fitted k range)
        "front": [(it.n_states, float(it.J), float("nan"), float("nan")) for it in fit.iterations],
        "starts": [],
    }
    return fit.model, record


def _pole_list(poles):
    """Poles as JSON numbers: a real pole as a float, a complex one as [Re, Im]."""
    return [float(p.real) if p.imag == 0 else [float(p.real), float(p.imag)] for p in np.asarray(poles, dtype=complex)]


def _order_like(roots, reference):
    """Reorder ``roots`` to match ``reference`` by nearest value (both (m,) complex)."""
    order = [int(np.argmin(np.abs(roots - r))) for r in reference]
    return roots[order]
