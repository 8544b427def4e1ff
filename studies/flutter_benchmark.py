"""Cost of the frequency-domain flutter solvers against the number of modes: p-k, fixed point, state space.

Prints a table (m = 10, 20, 40, 80 modes, 200 speeds; the typical section for reference; the
compressible compressor row of ``flutter study compressor`` (Mach 0.5) at phase number 1, its
model fitted as the study does (8 states; 10 when the README's row was measured), its 62 speeds:
the case where the fixed point's plain
Appendix-B iteration did not converge) and writes it as CSV into ``--out``: the smallest wall time and the smallest CPU time of the
process over the repeats (on a loaded shared machine the wall time is stretched, the CPU
time much less), and the machine's load average. Every solver runs on one BLAS thread (as
the command line does). The issue's target: p-k with m = 40 and 200 speeds in at most 2 s on the project's
2-core machine (9.7 s before the shared continuation and Newton steps).

The "not conv." column counts the roots flagged not converged.

    python studies/flutter_benchmark.py --out bench_out
    python studies/flutter_benchmark.py --modes 40 --repeat 3 --no-compressor
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import flutter
import rfa
from flutter.cases import typical_section

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the studies' shared helpers
from _timing import best_time  # noqa: E402


def synthetic_case(m, seed=0):
    """m-mode system with well separated modes and a smooth, weakly coupled rational A(ik) table.

    Returns the system, its 121-point table (k from 0 to 1.5 times the highest frequency) and the
    3-pole minimum-state model the table was sampled from (so the three solvers share the roots).
    """
    rng = np.random.default_rng(seed)
    omega = np.linspace(1.0, 1.0 + 0.25 * (m - 1), m)
    system = flutter.AeroelasticSystem(np.diag(omega**2), np.eye(m), reference_length=1.0, density=1.0)
    A0 = 0.02 * rng.normal(size=(m, m))
    A1 = 0.05 * np.eye(m) + 0.01 * rng.normal(size=(m, m))
    D, E = 0.02 * rng.normal(size=(m, 3)), rng.normal(size=(3, m))
    model = rfa.MinimumStateModel(A0, A1, np.zeros((m, m)), D, [-0.2, -0.6, -1.5], E, 1.0)
    k = np.linspace(0.0, 1.5 * omega[-1], 121)
    return system, rfa.GAFTable(k, model(1j * k), reference_length=1.0), model


def compressor_case(mach=0.5, phase_number=1):
    """The study's compressor row case (system, tables, speeds) and its model fitted as the study fits it.

    Returns
    -------
    case : flutter.study.StudyCase
    model : rfa.AeroModel
    velocities : ndarray
        The study's speeds with the nominal one.
    """
    from flutter.study import compressor_row_cases

    case = compressor_row_cases([phase_number], mach)[0]
    sel = rfa.select_poles(case.table, formulation=case.formulation, max_states=case.max_states, tol=case.tol,
                           restarts=case.restarts, backward_table=case.backward_table, **case.fit_options)
    model = sel.model if sel.model is not None else min(sel.points, key=lambda pt: pt.J).model
    return case, model, np.union1d(case.velocities, [case.nominal_velocity])


def run(modes=(10, 20, 40, 80), n_speeds=200, repeat=3, compressor=True):
    rows = []

    def row(case, solver, m, res, times):
        point = res.flutter_point()
        seconds, cpu = times
        rows.append(dict(case=case, solver=solver, m=m, nV=res.velocity.size, seconds=seconds, cpu_seconds=cpu,
                         iterations=float(res.iterations.mean()), not_converged=int((~res.converged).sum()),
                         flutter_velocity=np.nan if point is None else point[0]))

    case = typical_section()
    tab = case.gaf(np.linspace(0.0, 2.0, 41))
    V = np.linspace(0.5, 2.6, n_speeds)
    fit = rfa.fit_minimum_state(tab, 4)
    with threadpool_limits(1):
        for name, fn in (("pk", lambda: flutter.pk(case.system, tab, V)),
                         ("fixed_point", lambda: flutter.fixed_point(case.system, fit, V)),
                         ("state_space_eigen", lambda: flutter.state_space_eigen(case.system, fit, V))):
            res = fn()
            row("typical section", name, 2, res, best_time(fn, repeat)[:2])
        if compressor:
            cc, model, V = compressor_case()
            for name, fn in (("pk", lambda: flutter.pk(cc.system, cc.table, V, backward_table=cc.backward_table)),
                             ("fixed_point", lambda: flutter.fixed_point(cc.system, model, V)),
                             ("state_space_eigen", lambda: flutter.state_space_eigen(cc.system, model, V))):
                wall, cpu, res = best_time(fn, repeat)
                row("compressor M0.5 n1", name, cc.system.n_modes, res, (wall, cpu))
        for m in modes:
            system, table, model = synthetic_case(m)
            V = np.linspace(2.0, 6.0, n_speeds)
            reps = repeat if m <= 40 else 1
            for name, fn in (("pk", lambda: flutter.pk(system, table, V)),
                             ("fixed_point", lambda: flutter.fixed_point(system, model, V)),
                             ("state_space_eigen", lambda: flutter.state_space_eigen(system, model, V))):
                wall, cpu, res = best_time(fn, reps)
                row(f"synthetic m={m}", name, m, res, (wall, cpu))
    return rows


def main(argv=None):
    warnings.simplefilter("ignore", RuntimeWarning)  # expected p-k notes (jumps of the section's plunge root)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="flutter_benchmark_out", help="output folder (created)")
    parser.add_argument("--modes", type=int, nargs="+", default=[10, 20, 40, 80])
    parser.add_argument("--speeds", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-compressor", dest="compressor", action="store_false",
                        help="skip the compressible compressor row (its fit takes about 30 s)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = run(tuple(args.modes), args.speeds, args.repeat, args.compressor)
    print(f"load average before: {load:.1f} (2 cores)")
    print(f"{'case':18s} {'solver':18s} {'m':>3s} {'nV':>4s} {'wall (s)':>9s} {'CPU (s)':>8s} {'ms/speed':>9s} "
          f"{'iter/root':>9s} {'not conv.':>9s} {'V_f':>14s}")
    for r in rows:
        print(f"{r['case']:18s} {r['solver']:18s} {r['m']:3d} {r['nV']:4d} {r['seconds']:9.3f} {r['cpu_seconds']:8.3f} "
              f"{1e3 * r['seconds'] / r['nV']:9.2f} {r['iterations']:9.2f} {r['not_converged']:9d} "
              f"{r['flutter_velocity']:14.10g}")
    if hasattr(os, "getloadavg"):
        print(f"load average after: {os.getloadavg()[0]:.1f}")
    with open(out / "flutter_benchmark.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
