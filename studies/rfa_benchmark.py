"""Speed and quality of the minimum-state fits by their defaults on big tables (issue 12), against the peers.

Tables:

* the typical section (a = -0.2, x_theta = 0.1, mu = 20, r2 = 0.24, sigma = 0.4) at k = 0 and
  15 values from 0.05 to 1.5;
* the 12-mode Goland strip wing, ``flutter.cases.strip_wing`` defaults (51 k: 0 and 50 from
  0.02 to 5), and the same wing on 51 k up to 2;
* the 10-mode Nastran-like DLM wing (``flutter.cases.nastran_like_wing``, Mach 0.5: rigid
  plunge and pitch, two in-plane modes with zero rows and columns, 15 k from 0.001 to 10,
  no k = 0), and the same table times 1e-3 (other units: the fit must not change).

For every fit the table gives the states, J of Appendix A and the modal J (scale-free,
the fits' default cost), the error of the state-space flutter speed against double
scanning (p-k) on the same table, the IPOPT iterations summed over the starts, the time
per iteration, the fit's wall and CPU time (one BLAS thread). scikit-rf vector fitting
(the registry's ``vf``: common poles, residues realized minimally, so its states are
counted honestly) is fitted on the same tables when installed. ``--baseline PATH`` also
fits with the rfa of another checkout (e.g. an older commit) in a subprocess, for ratios
measured in the same run.

    python studies/rfa_benchmark.py [--out rfa_benchmark_out] [--quick] [--baseline /path/to/checkout]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import flutter
import rfa

COLUMNS = ["table", "formulation", "poles", "states", "J", "J_modal", "flutter_err_pct", "iterations", "starts",
           "ms_per_iteration", "wall_s", "cpu_s", "note"]


# ------------------------------------------------------------------ tables
def tables(quick=False):
    """{name: (table, system, speeds for p-k)}."""
    from flutter.cases import nastran_like_wing, strip_wing, typical_section

    out = {}
    sec = typical_section(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
    out["section"] = (sec.gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)]), sec.system, np.linspace(1.5, 2.6, 45))
    wing = strip_wing()
    out["Goland k<=5"] = (wing.gaf(), wing.system, np.linspace(100.0, 170.0, 29))
    if not quick:
        out["Goland k<=2"] = (wing.gaf(np.r_[0.0, np.geomspace(0.02, 2.0, 50)]), wing.system,
                              np.linspace(100.0, 170.0, 29))
    dlm = nastran_like_wing()
    tab = dlm.gaf(mach=0.5)
    out["DLM 10 modes"] = (tab, dlm.system, np.linspace(120.0, 220.0, 41))
    if not quick:
        small = rfa.GAFTable(tab.k, 1e-3 * tab.A, tab.reference_length, labels=tab.labels)
        sys_small = flutter.AeroelasticSystem(dlm.system.K, dlm.system.M, dlm.system.C,
                                              reference_length=dlm.system.reference_length,
                                              density=1e3 * dlm.system.density)
        out["DLM x 1e-3"] = (small, sys_small, np.linspace(120.0, 220.0, 41))
    return out


def crossing(res, floor=1e-5):
    """Lowest speed where a branch's damping factor a goes from > 0 to <= 0 (linear interpolation), and its
    frequency; branches whose |a| stays below ``floor`` are left out: modes without aerodynamic coupling
    (zero rows and columns of A) have a damping of rounding noise that changes sign at random."""
    V, a, w = np.asarray(res.velocity), np.asarray(res.damping), np.asarray(res.frequency)
    best = (np.nan, np.nan)
    for j in range(a.shape[1]):
        aj = a[:, j]
        ok = np.isfinite(aj)
        if not np.any(ok) or np.nanmax(np.abs(aj[ok])) < floor:
            continue
        for i in np.flatnonzero(ok[:-1] & ok[1:] & (aj[:-1] > 0) & (aj[1:] <= 0)):
            t = aj[i] / (aj[i] - aj[i + 1])
            Vc = V[i] + t * (V[i + 1] - V[i])
            if not Vc >= best[0]:
                best = (Vc, w[i, j] + t * (w[i + 1, j] - w[i, j]))
    return best


def pk_flutter(system, table, speeds):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return crossing(flutter.pk(system, table, speeds))


def model_flutter(system, model, V_pk):
    """State-space flutter speed near the p-k one (0.8 to 1.2 of it), or nan."""
    if not np.isfinite(V_pk):
        return np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return crossing(flutter.state_space_eigen(system, model, np.linspace(0.8, 1.2, 41) * V_pk))[0]


# ------------------------------------------------------------------ fits
def _timed(fn):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # statuses are reported in the table
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        return out, time.perf_counter() - t0, time.process_time() - c0


def row(name, formulation, model, wall, cpu, table, system, V_pk, note=""):
    err = rfa.fit_error(model, table)
    info = model.fit_info
    runs = info.get("restarts", []) if isinstance(info.get("restarts"), list) else []
    its = sum(int(r.get("iterations", 0)) for r in runs) if formulation.startswith("MS-NLS") else None
    nls_time = sum(float(r.get("time", 0.0)) for r in runs)
    V = model_flutter(system, model, V_pk)
    return dict(table=name, formulation=formulation, poles=info.get("n_poles", len(np.atleast_1d(model.poles))),
                states=model.n_states, J=err.J, J_modal=err.J_modal,
                flutter_err_pct=100 * (V / V_pk - 1) if np.isfinite(V) else np.nan, iterations=its,
                starts=len(runs) if its is not None else None,
                ms_per_iteration=1e3 * nls_time / its if its else None, wall_s=wall, cpu_s=cpu, note=note)


def ms_rows(name, table, system, V_pk, sizes):
    rows = []
    for n in sizes:
        model, wall, cpu = _timed(lambda: rfa.fit_minimum_state(table, n))
        status = model.fit_info["status"]
        rows.append(row(name, "MS-NLS (defaults)", model, wall, cpu, table, system, V_pk,
                        note=status if status != "Solve_Succeeded" else ""))
        print(_line(rows[-1]), flush=True)
    return rows


def vf_rows(name, table, system, V_pk, sizes):
    if not rfa.get_formulation("vf").available():
        return [dict(table=name, formulation="vector fitting (scikit-rf)", note="scikit-rf not installed")]
    rows = []
    for n in sizes:
        try:
            model, wall, cpu = _timed(lambda: rfa.fit(table, "vf", n))
        except (ValueError, RuntimeError) as exc:
            rows.append(dict(table=name, formulation="vector fitting (scikit-rf)", poles=n, note=str(exc)[:60]))
            continue
        rows.append(row(name, "vector fitting (scikit-rf)", model, wall, cpu, table, system, V_pk,
                        note=f"{n} common poles, minimal realization"))
        print(_line(rows[-1]), flush=True)
    return rows


_BASELINE = """
import json, sys, time, warnings
import numpy as np, rfa
from threadpoolctl import threadpool_limits
tab = rfa.GAFTable.load(sys.argv[1])
with threadpool_limits(1), warnings.catch_warnings():
    warnings.simplefilter("ignore")
    t0, c0 = time.perf_counter(), time.process_time()
    model = rfa.fit_minimum_state(tab, int(sys.argv[2]))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
model.save(sys.argv[3])
json.dump({"wall": wall, "cpu": cpu}, open(sys.argv[4], "w"))
"""


def baseline_rows(path, name, table, system, V_pk, sizes):
    """The same default fits by the rfa of another checkout (a subprocess with PYTHONPATH=path)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tab_file = os.path.join(tmp, "table.npz")
        table.save(tab_file)
        for n in sizes:
            mfile, tfile = os.path.join(tmp, f"m{n}.npz"), os.path.join(tmp, f"t{n}.json")
            env = {**os.environ, "PYTHONPATH": str(path), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
            subprocess.run([sys.executable, "-c", _BASELINE, tab_file, str(n), mfile, tfile], env=env, check=True,
                           cwd=tmp)  # not the current folder: python -c would import its rfa first
            model, _ = rfa.load_model(mfile)
            t = json.load(open(tfile))
            model.fit_info.setdefault("n_poles", n)
            rows.append(row(name, "MS-NLS (baseline)", model, t["wall"], t["cpu"], table, system, V_pk,
                            note=str(path)))
            rows[-1]["iterations"] = sum(int(r.get("iterations", 0)) for r in model.fit_info.get("restarts", []))
            print(_line(rows[-1]), flush=True)
    return rows


SIZES = {"section": (4,), "Goland k<=5": (8, 16), "Goland k<=2": (8, 16), "DLM 10 modes": (4, 8),
         "DLM x 1e-3": (8,)}
VF_SIZES = {"section": (2, 4), "Goland k<=5": (8,), "Goland k<=2": (8,), "DLM 10 modes": (8,), "DLM x 1e-3": ()}


# ------------------------------------------------------------------ output
def _fmt(c, v):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    if c in ("J", "J_modal"):
        return f"{v:.3e}"
    if c == "flutter_err_pct":
        return f"{v:+.3f}"
    if c in ("ms_per_iteration", "wall_s", "cpu_s"):
        return f"{v:.2f}"
    return str(v)


_WIDTHS = {"table": 13, "formulation": 27, "poles": 5, "states": 6, "J": 10, "J_modal": 10, "flutter_err_pct": 9,
           "iterations": 5, "starts": 6, "ms_per_iteration": 8, "wall_s": 8, "cpu_s": 8, "note": 0}
_HEAD = {"flutter_err_pct": "V_f err%", "iterations": "its", "ms_per_iteration": "ms/it", "wall_s": "wall s",
         "cpu_s": "cpu s"}


def _line(r):
    return "  ".join(f"{_fmt(c, r.get(c)):<{w}}" if w else _fmt(c, r.get(c)) for c, w in _WIDTHS.items())


def print_table(rows):
    print("  ".join(f"{_HEAD.get(c, c):<{w}}" if w else _HEAD.get(c, c) for c, w in _WIDTHS.items()))
    for r in rows:
        print(_line(r))


def write_csv(rows, path):
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows({c: r.get(c) for c in COLUMNS} for r in rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="rfa_benchmark_out", help="output folder (created)")
    parser.add_argument("--quick", action="store_true", help="section, Goland k <= 5 and the DLM table only")
    parser.add_argument("--baseline", default=None, help="checkout whose rfa also fits (a subprocess)")
    parser.add_argument("--tables", default=None, help="comma-separated table names (default all)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with threadpool_limits(1):
        for name, (table, system, speeds) in tables(args.quick).items():
            if args.tables and name not in args.tables.split(","):
                continue
            V_pk, omega_pk = pk_flutter(system, table, speeds)
            print(f"{name}: {table.n_modes} modes, {table.n_k} k in [{table.k[0]:g}, {table.k[-1]:g}], "
                  f"p-k flutter V = {V_pk:.4g}, omega = {omega_pk:.4g}", flush=True)
            rows += ms_rows(name, table, system, V_pk, SIZES[name])
            if args.baseline:
                rows += baseline_rows(args.baseline, name, table, system, V_pk, SIZES[name])
            rows += vf_rows(name, table, system, V_pk, VF_SIZES[name])
    print()
    print_table(rows)
    write_csv(rows, out / "rfa_benchmark.csv")
    print(f"\nwritten {out / 'rfa_benchmark.csv'}; machine load (1, 5, 15 min): {os.getloadavg()}")
    return rows


if __name__ == "__main__":
    main()
