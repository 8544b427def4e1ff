"""Speed and quality of the minimum-state fits by their defaults on big tables (issue 12), against the peers.

Tables:

* ``section``: the typical section (a = -0.2, x_theta = 0.1, mu = 20, r2 = 0.24, sigma = 0.4)
  at k = 0 and 15 values from 0.05 to 1.5;
* ``Goland``: the 12-mode Goland strip wing, ``flutter.cases.strip_wing()`` defaults (51 k:
  0 and 50 from 0.02 to 5);
* ``DLM``: the 10-mode Nastran-like DLM wing (``flutter.cases.nastran_like_wing``, Mach 0.5:
  rigid plunge and pitch, two in-plane modes with zero rows and columns, 15 k from 0.001 to
  10, no k = 0), and ``DLM x 1e-3``, the same table times 1e-3 (other units) with the density
  times 1e3: the fit and the flutter point must not change (the note gives the largest
  relative difference of the poles from the ``DLM`` fit);
* ``compressor n0``, ``compressor n1``: the compressor row with incompressible strips
  (``flutter.study.compressor_row_cases(mach=0)``: 3 blade modes, 16 k, phase numbers 0 and 1;
  the complex phase number 1 fitted two-sided with its backward table);
* ``compressor M0.5 n0``, ``compressor M0.5 n1``: the main job's row, at the paper's inlet Mach
  number 0.5 (``compressor_row_cases()``, compressible cascade strips, acoustic cut-on cusps):
  their rows are the pole selection of ``flutter study compressor``
  (:func:`rfa.select_poles` with the case's formulation ``ms-complex``, a state budget of 8,
  one start per size, ``pair_damping`` 0.05), all sizes together: the chosen model's states and
  J, the IPOPT iterations and runs (starts and split refits) summed over the sizes.

For every fit the table gives the states, J of Appendix A and the modal J (scale-free, the
fits' default cost), the error of the state-space flutter speed against double scanning
(p-k) on the same table, the IPOPT iterations summed over the starts (screened ones
included), the time per iteration (wall time inside IPOPT, cost and derivatives included),
the fit's wall and CPU time. scikit-rf vector fitting (the
registry's ``vf``: common poles, residues realized minimally, so that its states are counted
honestly) is fitted on the same tables. ``--baseline PATH`` also fits with the rfa of another
checkout (e.g. ``git archive`` of an older commit) in a subprocess, for ratios measured in the
same run. One BLAS thread everywhere, CasADi's own OpenBLAS included (set through the
environment before it loads: threadpoolctl does not see it).

    python studies/rfa_benchmark.py [--out rfa_benchmark_out] [--tables section,Goland] [--baseline PATH]
"""

from __future__ import annotations

import inspect
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy and CasADi load their BLAS

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

import flutter  # noqa: E402
import rfa  # noqa: E402

COLUMNS = ["table", "formulation", "poles", "states", "J", "J_modal", "flutter_err_pct", "iterations", "starts",
           "ms_per_iteration", "wall_s", "cpu_s", "note"]


# ------------------------------------------------------------------ tables
def tables():
    """{name: dict(table, system, speeds, backward)} of the benchmark tables."""
    from flutter.cases import nastran_like_wing, strip_wing, typical_section
    from flutter.study import compressor_row_cases

    out = {}
    sec = typical_section(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
    out["section"] = dict(table=sec.gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)]), system=sec.system,
                          speeds=np.linspace(1.5, 2.6, 45))
    wing = strip_wing()
    out["Goland"] = dict(table=wing.gaf(), system=wing.system, speeds=np.linspace(100.0, 170.0, 29))
    dlm = nastran_like_wing()
    tab = dlm.gaf(mach=0.5)
    out["DLM"] = dict(table=tab, system=dlm.system, speeds=np.linspace(120.0, 220.0, 41))
    s = dlm.system
    out["DLM x 1e-3"] = dict(table=rfa.GAFTable(tab.k, 1e-3 * tab.A, tab.reference_length, labels=tab.labels),
                             system=flutter.AeroelasticSystem(s.K, s.M, s.C, reference_length=s.reference_length,
                                                              density=1e3 * s.density),
                             speeds=np.linspace(120.0, 220.0, 41))
    for case in compressor_row_cases(mach=0.0):
        n = case.meta["phase_number"]
        out[f"compressor n{n}"] = dict(table=case.table, system=case.system, speeds=case.velocities,
                                       backward=case.backward_table)
    for case in compressor_row_cases(mach=0.5):
        n = case.meta["phase_number"]
        out[f"compressor M0.5 n{n}"] = dict(table=case.table, system=case.system, speeds=case.velocities,
                                            backward=case.backward_table, selection=_selection_options(case))
    return out


def _selection_options(case):
    """The pole selection options of a study case (as flutter.study runs it)."""
    return dict(formulation=case.formulation, max_states=case.max_states, tol=case.tol, restarts=case.restarts,
                **case.fit_options)


SIZES = {"section": (4,), "Goland": (8, 16), "DLM": (4, 8), "DLM x 1e-3": (8,), "compressor n0": (4, 8),
         "compressor n1": (4, 8), "compressor M0.5 n0": (), "compressor M0.5 n1": ()}
VF_SIZES = {"section": (2, 4), "Goland": (8,), "DLM": (8,), "DLM x 1e-3": (), "compressor n0": (4,),
            "compressor n1": (), "compressor M0.5 n0": (), "compressor M0.5 n1": ()}  # vf: not two-sided


# ------------------------------------------------------------------ flutter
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


def pk_flutter(case):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return crossing(flutter.pk(case["system"], case["table"], case["speeds"], backward_table=case.get("backward")))


def model_flutter(case, model, V_pk):
    """State-space flutter speed near the p-k one (0.8 to 1.2 of it), or nan."""
    if not np.isfinite(V_pk):
        return np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return crossing(flutter.state_space_eigen(case["system"], model, np.linspace(0.8, 1.2, 41) * V_pk))[0]


def model_flutter_anywhere(case, model):
    """State-space flutter speed over the case's speeds (tables without a p-k flutter point), or nan."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return crossing(flutter.state_space_eigen(case["system"], model, case["speeds"]))[0]


# ------------------------------------------------------------------ fits
def _timed(fn):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # statuses are reported in the table
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        return out, time.perf_counter() - t0, time.process_time() - c0


def row(name, formulation, model, wall, cpu, case, V_pk, note=""):
    err = rfa.fit_error(model, case["table"], backward_table=case.get("backward"))
    info = model.fit_info
    runs = info.get("restarts", []) if isinstance(info.get("restarts"), list) else []
    nls = formulation.startswith("MS-NLS")
    its = sum(int(r.get("iterations", 0)) for r in runs) if nls else None
    nls_time = sum(float(r.get("ipopt_time", r.get("time", 0.0))) for r in runs)  # IPOPT's own time
    if np.isfinite(V_pk):
        V = model_flutter(case, model, V_pk)
        dV = 100 * (V / V_pk - 1) if np.isfinite(V) else np.nan
        if not np.isfinite(V):
            note = "; ".join(x for x in (note, "no state-space flutter within 0.8-1.2 V_f") if x)
    else:
        dV = np.nan
        V = model_flutter_anywhere(case, model)
        if np.isfinite(V):
            note = "; ".join(x for x in (note, f"state-space flutter at {V:.4g} where p-k has none") if x)
    return dict(table=name, formulation=formulation, poles=info.get("n_poles", len(np.atleast_1d(model.poles))),
                states=model.n_states, J=err.J, J_modal=err.J_modal, flutter_err_pct=dV, iterations=its,
                starts=len(runs) if nls else None, ms_per_iteration=1e3 * nls_time / its if its else None,
                wall_s=wall, cpu_s=cpu, note=note)


def ms_rows(name, case, V_pk, sizes, reference=None):
    rows, models = [], {}
    for n in sizes:
        model, wall, cpu = _timed(lambda: rfa.fit_minimum_state(case["table"], n, backward_table=case.get("backward")))
        status = model.fit_info["status"]
        note = "" if status in ("Solve_Succeeded", "Solved_To_Acceptable_Level") else status
        if reference is not None and n in reference:
            d = np.max(np.abs(np.sort(model.poles) / np.sort(reference[n].poles) - 1))
            note = "; ".join(x for x in (note, f"poles differ from the DLM fit by {d:.1e} (relative)") if x)
        rows.append(row(name, "MS-NLS (defaults)", model, wall, cpu, case, V_pk, note=note))
        models[n] = model
        print(_line(rows[-1]), flush=True)
    return rows, models


def vf_rows(name, case, V_pk, sizes):
    if not sizes:
        return []
    if not rfa.get_formulation("vf").available():
        return [dict(table=name, formulation="vector fitting (scikit-rf)", note="scikit-rf not installed")]
    rows = []
    for n in sizes:
        try:
            model, wall, cpu = _timed(lambda: rfa.fit(case["table"], "vf", n))
        except (ValueError, RuntimeError) as exc:
            rows.append(dict(table=name, formulation="vector fitting (scikit-rf)", poles=n, note=str(exc)[:60]))
            continue
        rows.append(row(name, "vector fitting (scikit-rf)", model, wall, cpu, case, V_pk,
                        note=f"{n} common poles, minimal realization"))
        print(_line(rows[-1]), flush=True)
    return rows


_BASELINE = """
import json, sys, time, warnings
import numpy as np, rfa
from threadpoolctl import threadpool_limits
tab = rfa.GAFTable.load(sys.argv[1])
back = rfa.GAFTable.load(sys.argv[5]) if len(sys.argv) > 5 else None
with threadpool_limits(1), warnings.catch_warnings():
    warnings.simplefilter("ignore")
    t0, c0 = time.perf_counter(), time.process_time()
    kw = {} if back is None else {"backward_table": back}
    model = rfa.fit_minimum_state(tab, int(sys.argv[2]), **kw)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
model.save(sys.argv[3])
json.dump({"wall": wall, "cpu": cpu}, open(sys.argv[4], "w"))
"""


def baseline_rows(path, name, case, V_pk, sizes):
    """The same default fits by the rfa of another checkout (a subprocess with PYTHONPATH=path)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tab_file = os.path.join(tmp, "table.npz")
        case["table"].save(tab_file)
        extra = []
        if case.get("backward") is not None:
            extra = [os.path.join(tmp, "backward.npz")]
            case["backward"].save(extra[0])
        for n in sizes:
            mfile, tfile = os.path.join(tmp, f"m{n}.npz"), os.path.join(tmp, f"t{n}.json")
            env = {**os.environ, "PYTHONPATH": str(path), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
            subprocess.run([sys.executable, "-c", _BASELINE, tab_file, str(n), mfile, tfile, *extra], env=env,
                           check=True, cwd=tmp)  # not the current folder: python -c would import its rfa first
            model, _ = rfa.load_model(mfile)
            t = json.load(open(tfile))
            model.fit_info.setdefault("n_poles", n)
            rows.append(row(name, "MS-NLS (baseline)", model, t["wall"], t["cpu"], case, V_pk, note=str(path)))
            print(_line(rows[-1]), flush=True)
    return rows


# ------------------------------------------------------------------ pole selections (the Mach 0.5 compressor)
def _selection(table, backward, options):
    """select_poles as the study runs it: (chosen model or the lowest J, totals over the sizes)."""
    options = dict(options)
    sel = rfa.select_poles(table, formulation=options.pop("formulation"), backward_table=backward, **options)
    model = sel.model if sel.model is not None else min(sel.points, key=lambda pt: pt.J).model
    return model, _totals(_runs(sel))


def _runs(sel):
    """What the totals need of a selection: its IPOPT runs (iterations, start, time) and its sizes."""
    runs = [dict(iterations=int(r.get("iterations", 0)), start=str(r.get("start", "")),
                 time=float(r.get("ipopt_time", r.get("time", 0.0))))
            for pt in sel.points for r in pt.model.fit_info.get("restarts", [])]
    return dict(runs=runs, sizes=len(sel.points), not_converged=[int(pt.n_states) for pt in sel.points
                                                                 if not pt.converged])


def _totals(record):
    runs = record["runs"]
    return dict(iterations=sum(r["iterations"] for r in runs), runs=len(runs),
                splits=sum(r["start"].startswith("split") for r in runs), ipopt_time=sum(r["time"] for r in runs),
                sizes=record["sizes"], not_converged=record["not_converged"])


def _selection_row(name, label, model, totals, wall, cpu, case, V_pk, extra=""):
    r = row(name, label, model, wall, cpu, case, V_pk)
    its = totals["iterations"]
    nc = totals["not_converged"]
    note = (f"{totals['sizes']} sizes, {totals['runs']} IPOPT runs ({totals['splits']} split refits)"
            + (f"; not converged: {nc} states" if nc else "") + (f"; {extra}" if extra else ""))
    r.update(poles=model.n_states, iterations=its, starts=totals["runs"],
             ms_per_iteration=1e3 * totals["ipopt_time"] / its if its else None,
             note="; ".join(x for x in (note, r["note"]) if x))
    return r


def selection_rows(name, case, V_pk, baseline=None):
    """The study's pole selection on ``case`` by this checkout, and by ``baseline`` (a subprocess) after it."""
    opts = case["selection"]
    label = f"selection {opts['formulation']} <= {opts['max_states']}"
    (model, totals), wall, cpu = _timed(lambda: _selection(case["table"], case.get("backward"), opts))
    rows = [_selection_row(name, label, model, totals, wall, cpu, case, V_pk)]
    print(_line(rows[-1]), flush=True)
    if baseline:
        with tempfile.TemporaryDirectory() as tmp:
            files = [os.path.join(tmp, "table.npz"), os.path.join(tmp, "backward.npz")]
            case["table"].save(files[0])
            if case.get("backward") is not None:
                case["backward"].save(files[1])
            out = [os.path.join(tmp, "model.npz"), os.path.join(tmp, "totals.json")]
            env = {**os.environ, "PYTHONPATH": str(baseline), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
            script = inspect.getsource(_runs) + _BASELINE_SELECTION  # this script's _runs on the baseline's selection
            subprocess.run([sys.executable, "-c", script, *files, json.dumps(opts), *out], env=env, check=True,
                           cwd=tmp)
            model, _ = rfa.load_model(out[0])
            t = json.load(open(out[1]))
            rows.append(_selection_row(name, label + " (baseline)", model, _totals(t["record"]), t["wall"], t["cpu"], case,
                                       V_pk, extra=str(baseline)))
            print(_line(rows[-1]), flush=True)
    return rows


_BASELINE_SELECTION = """
import json, os, sys, time, warnings
import numpy as np, rfa
from threadpoolctl import threadpool_limits
tab = rfa.GAFTable.load(sys.argv[1])
back = rfa.GAFTable.load(sys.argv[2]) if os.path.exists(sys.argv[2]) else None
opts = json.loads(sys.argv[3])
if opts.get("tol", 1.0) is None:  # a state budget, which older checkouts do not take: every size, the lowest J
    opts.update(tol=1e-300, stop_at_tol=False)
with threadpool_limits(1), warnings.catch_warnings():
    warnings.simplefilter("ignore")
    t0, c0 = time.perf_counter(), time.process_time()
    sel = rfa.select_poles(tab, formulation=opts.pop("formulation"), backward_table=back, **opts)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
model = sel.model if sel.model is not None else min(sel.points, key=lambda pt: pt.J).model
model.save(sys.argv[4])
json.dump({"wall": wall, "cpu": cpu, "record": _runs(sel)}, open(sys.argv[5], "w"))
"""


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


_WIDTHS = {"table": 13, "formulation": 26, "poles": 5, "states": 6, "J": 9, "J_modal": 9, "flutter_err_pct": 8,
           "iterations": 5, "starts": 6, "ms_per_iteration": 6, "wall_s": 6, "cpu_s": 6, "note": 0}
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
    parser.add_argument("--baseline", default=None, help="checkout whose rfa also fits (a subprocess)")
    parser.add_argument("--tables", default=None, help=f"comma-separated names among {', '.join(SIZES)} (default all)")
    args = parser.parse_args(argv)
    wanted = None if args.tables is None else [t.strip() for t in args.tables.split(",")]
    if wanted is not None and not set(wanted) <= set(SIZES):
        parser.error(f"--tables: unknown {sorted(set(wanted) - set(SIZES))}; expected names among {list(SIZES)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, fitted = [], {}
    load0 = os.getloadavg()
    with threadpool_limits(1):
        for name, case in tables().items():
            if wanted is not None and name not in wanted:
                continue
            table = case["table"]
            V_pk, omega_pk = pk_flutter(case)
            print(f"{name}: {table.n_modes} modes, {table.n_k} k in [{table.k[0]:g}, {table.k[-1]:g}], "
                  + (f"p-k flutter V = {V_pk:.4g}, omega = {omega_pk:.4g}" if np.isfinite(V_pk) else
                     f"no p-k flutter in {case['speeds'][0]:g}-{case['speeds'][-1]:g}"), flush=True)
            new, models = ms_rows(name, case, V_pk, SIZES[name], reference=fitted.get("DLM") if "1e-3" in name else None)
            fitted[name] = models
            rows += new
            if args.baseline:
                rows += baseline_rows(args.baseline, name, case, V_pk, SIZES[name])
            if "selection" in case:
                rows += selection_rows(name, case, V_pk, baseline=args.baseline)
            rows += vf_rows(name, case, V_pk, VF_SIZES[name])
    print()
    print_table(rows)
    write_csv(rows, out / "rfa_benchmark.csv")
    print(f"\nwritten {out / 'rfa_benchmark.csv'}; machine load (1, 5, 15 min) at the start {load0}, "
          f"at the end {os.getloadavg()}")
    return rows


if __name__ == "__main__":
    main()
