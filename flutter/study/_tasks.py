"""Task functions of the parallel studies (importable, so that Dask workers can run them).

Each takes plain arguments and returns a dict of numbers and arrays that
:func:`flutter.parallel.run_tasks` stores as one result file.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

import rfa

__all__ = ["selection_task", "formulation_task", "phase_sweep_task"]


def selection_task(tables, table, formulation, max_states, tol=1e-3, restarts=3, seed=0):
    """Error versus states of one formulation on one table: :func:`rfa.select_poles` over every size.

    Parameters
    ----------
    tables : dict of str -> rfa.GAFTable
        Shared tables; ``tables[table]`` is fitted.
    table : str
    formulation : str
        A registered formulation (:func:`rfa.formulations`).
    max_states : int
    tol : float
        Target J (only reported: every size is fitted).
    restarts, seed : int
        Starts per size of the minimum-state fits.

    Returns
    -------
    dict
        ``n_states``, ``n_poles``, ``J``, ``max_relative_error``, ``time`` (s per size),
        ``converged`` (arrays over the sizes), ``total_time`` and the solver ``warnings``.
    """
    tab = tables[table]
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sel = rfa.select_poles(tab, formulation, max_states=max_states, tol=tol, restarts=restarts,
                               seed=seed, stop_at_tol=False)
    rows = np.array(sel.table(), dtype=float)
    return dict(
        n_poles=rows[:, 0].astype(int), n_states=rows[:, 1].astype(int), J=rows[:, 2],
        max_relative_error=rows[:, 3], converged=rows[:, 4].astype(bool), time=rows[:, 5],
        total_time=time.perf_counter() - t0,
        warnings=sorted({str(w.message) for w in caught}),
    )


def formulation_task(cases, case, formulation, size, options=None):
    """One registered formulation at one size on one case: fit, error, flutter point of its state space.

    Parameters
    ----------
    cases : dict of str -> dict
        Shared cases: ``table`` (rfa.GAFTable), ``backward_table`` (or None), ``system``
        (flutter.AeroelasticSystem) and ``speeds`` (nV,) of the flutter sweep.
    case : str
    formulation : str
        A name of :func:`rfa.formulations`.
    size : int
        Poles, lags or states, as the registry counts them.
    options : dict, optional
        Options of the formulation.

    Returns
    -------
    dict
        ``n_states``, ``J``, ``J_modal``, ``max_relative_error`` (from :func:`rfa.fit_error`, both travelling
        directions for a two-sided case), ``fit_time`` (s, one BLAS thread), ``converged``,
        ``flutter_velocity``, ``flutter_frequency`` (rad/s; NaN when stable over the speeds),
        ``solve_time`` (s, :func:`flutter.state_space_eigen` over the speeds), ``poles`` (as
        [Re, Im] pairs) and the ``warnings`` raised.
    """
    from threadpoolctl import threadpool_limits

    from .._eigen import state_space_eigen

    c = cases[case]
    back = c.get("backward_table")
    form = rfa.get_formulation(formulation)
    opts = dict(options or {})
    if back is not None:
        opts["backward_table"] = back
    with threadpool_limits(1), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        model = form.fit(c["table"], int(size), **opts)
        fit_time = time.perf_counter() - t0
        err = rfa.fit_error(model, c["table"], backward_table=back)
        t0 = time.perf_counter()
        res = state_space_eigen(c["system"], model, np.asarray(c["speeds"], dtype=float))
        solve_time = time.perf_counter() - t0
    point = res.flutter_point()
    poles = np.atleast_1d(model.poles).astype(complex)
    return dict(
        n_states=int(model.n_states), J=float(err.J), J_modal=float(err.J_modal),
        max_relative_error=float(err.max_relative_error),
        fit_time=fit_time, converged=bool(model.fit_info.get("converged", False)),
        flutter_velocity=np.nan if point is None else float(point[0]),
        flutter_frequency=np.nan if point is None else float(point[1]), solve_time=solve_time,
        poles=np.stack([poles.real, poles.imag], axis=1), warnings=sorted({str(w.message) for w in caught}),
    )


def phase_sweep_task(row_options, phase_number, speeds, n_modes=3):
    """Double-scanning flutter diagram of one phase number of the compressor row.

    Parameters
    ----------
    row_options : dict
        Keyword arguments of :func:`flutter.cases.compressor_row`.
    phase_number : int
    speeds : array_like, shape (nV,)
    n_modes : int

    Returns
    -------
    dict
        ``velocity`` (nV,), ``frequency`` (nV, nb) Hz, ``damping`` (nV, nb), ``direction``
        (nb,), ``converged``, ``in_range`` and the flutter point (NaN when stable);
        ``result``: the whole :class:`flutter.FlutterResult` as plain data
        (:meth:`~flutter.FlutterResult.as_dict`: crossings, humps, neutral and real roots),
        which the task store keeps and :meth:`~flutter.FlutterResult.from_dict` rebuilds
        without the solver.
    """
    from .._pk import pk
    from ..cases import compressor_row

    row = compressor_row(n_modes=n_modes, **row_options)
    n = int(phase_number)
    system = row.system(n)
    table = row.gaf(n)
    back = row.gaf(row.n_blades - n, k=table.k) if system.is_complex else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = pk(system, table, np.asarray(speeds, dtype=float), backward_table=back)
    point = res.flutter_point()
    return dict(
        velocity=res.velocity, frequency=res.frequency_hz, damping=res.damping, direction=res.direction,
        converged=res.converged, in_range=res.in_range,
        flutter_velocity=np.nan if point is None else float(point[0]),
        flutter_frequency=np.nan if point is None else float(point[1] / (2 * np.pi)),
        phase_angle_deg=float(np.degrees(row.phase_angle(n))),
        warnings=sorted({str(w.message) for w in caught}),
        result=res.as_dict(),
    )
