"""Double scanning (p-k) on coarse tables: flutter point error against the number of tabulated k, per interpolant.

Cases: the typical section (a = -0.2, x_theta = 0.1, mu = 20, r2 = 0.24, sigma = 0.4; reference:
the exact flutter point of Theodorsen's aerodynamics, ``exact_roots``), the 12-mode Goland strip
wing and the compressor row at phase number 1 (complex modes, both travelling directions;
incompressible strips, ``mach=0``: the smooth aerodynamics this is about -- at the default
M = 0.5 the tables have acoustic cut-on cusps, see the README), each with tables of 6, 8, 12,
16, 24, 50 and 100 reduced frequencies, linearly and logarithmically spaced; and the Nastran-like
DLM wing (``nastran_like_wing``: rigid and uncoupled modes) at Mach 0 and 0.5 on its own 15 k
from 0.001 to 10. The references of the last three are p-k on dense tables of the same source
(400, 151 and 241 k); p-k with the spline on them agrees to 6e-9 or better (printed), so they
resolve errors far below the floor below. Each table is given to :func:`flutter.pk` with each
interpolation of A(ik) between the tabulated k:

* ``rational`` (the default): a rational model on common poles (vector-fitting pole relocation,
  number of poles by leave-one-out cross-validation) plus a cubic spline of its residuals;
* ``spline``: cubic splines of A' and A''/k (the project's scheme before);
* ``linear``: piecewise linear A' and A'' (DLR Loads Kernel's p-k).

Printed per case, spacing and number of k: the relative errors of the flutter speed and
frequency and the interpolation error that p-k reports with the result
(``info["interpolation_error"]``, one relative number for both), with the ratio of the estimate
to the true error max(|dV|/V, |dw|/w). The estimate brackets the error when the ratio is within
[1/3, 3], errors below :data:`FLOOR` (1e-5) counting as 1e-5 (:func:`brackets`; a ``*`` marks
the rows where it does not): the issue calls a table dense when p-k on it is within 5e-5 of the
exact point, a flutter speed is not known to 0.001 % from any aerodynamic model, and below that
the estimate's only job is to say that the interpolation does not matter -- which it does when
both are below it. The summary counts all tables and, apart, those where the error or the
estimate is above the floor, and lists the tables where the estimate is more than 3x over the
error (conservative: the compressor row's 6-k tables, where the two interpolated tables'
errors cancel in the flutter point, or the rate of the last pole is measured on 5-k refits; see
:mod:`flutter._interpolation_error`) and those where it is more than 3x under. A CSV of all
rows goes to ``--out``, with the estimate's part from each interpolated table (``terms``,
relative speed change). ``--cost`` instead times p-k
with and without the estimate (:func:`cost`).

    python studies/pk_interpolation.py [--cases section,goland,compressor,nastran] [--counts 6,8,16] [--out DIR]
    python studies/pk_interpolation.py --cost
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from threadpoolctl import threadpool_limits

import flutter
import rfa

COUNTS = (6, 8, 12, 16, 24, 50, 100)
METHODS = ("rational", "spline", "linear")
#: relative flutter-point error below which the interpolation does not matter (see the module notes)
FLOOR = 1e-5


def brackets(estimate, true, floor=FLOOR, factor=3.0):
    """The estimate is within ``factor`` of the true error, errors below ``floor`` counting as ``floor``."""
    r = max(estimate, floor) / max(true, floor)
    return bool(1 / factor <= r <= factor)


def _exact_section_point(case, bracket=(2.1, 2.3)):
    """Flutter speed and frequency of the section's exact roots: Re p of the pitch root through zero."""
    guess = {}

    def re_p(V):
        p = case.exact_roots(np.array([V]))[0]
        guess[V] = p
        return float(p[1].real)

    Vf = brentq(re_p, *bracket, xtol=1e-13, rtol=1e-14)
    return Vf, float(abs(case.exact_roots(np.array([Vf]))[0][1].imag))


def cases(names):
    """{name: dict(system, tables(nk, spacing) -> (table, backward), speeds, reference (V, w), note)}."""
    from flutter.cases import compressor_row, strip_wing, typical_section

    out = {}
    if "section" in names:
        sec = typical_section(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
        out["section"] = dict(
            system=sec.system, speeds=np.linspace(1.5, 2.6, 45),
            tables=lambda nk, sp: (sec.gaf(_grid(0.01, 3.0, nk, sp)), None),
            reference=_exact_section_point(sec), note="k in [0.01, 3], reference: exact roots")
    if "goland" in names:
        wing = strip_wing()
        speeds = np.linspace(100.0, 170.0, 36)
        dense = wing.gaf(np.r_[0.0, np.geomspace(1e-3, 3.0, 399)])
        out["goland"] = dict(
            system=wing.system, speeds=speeds, tables=lambda nk, sp: (wing.gaf(_grid(0.01, 3.0, nk, sp)), None),
            reference=_reference(wing.system, dense, None, speeds),
            note="Goland strip wing, 12 modes, k in [0.01, 3], reference: p-k on 400 k (0 and log-spaced from 1e-3)")
    if "nastran" in names:
        from flutter.cases import nastran_like_wing

        nwing = nastran_like_wing()
        dense_k = np.r_[0.001, np.geomspace(0.002, 10.0, 240)]
        w = nwing.system.in_vacuo_frequencies()
        speeds = np.geomspace(1.0, 8.0, 60) * w[w > 1e-6 * w.max()].min() * nwing.reference_length / 2.0
        for mach in (0.0, 0.5):
            out[f"nastran M{mach:g}"] = dict(
                system=nwing.system, speeds=speeds, tables=lambda nk, sp, M=mach: (nwing.gaf(mach=M), None),
                reference=_reference(nwing.system, nwing.gaf(dense_k, mach=mach), None, speeds), fixed=True,
                note=f"Nastran-like DLM wing (10 modes: rigid, in-plane), Mach {mach:g}, its 15 k from 0.001 to 10 "
                     "(one table), reference: p-k on 241 k (0.001 and log-spaced from 0.002)")
    if "compressor" in names:
        row = compressor_row(mach=0.0)
        n, N = 1, row.n_blades
        kd = row.default_k(n)
        lo, hi = float(kd[1]), float(kd[-1])
        speeds = np.linspace(*row.speed_range, 31)

        def tables(nk, sp):
            k = np.r_[0.0, _grid(lo, hi, nk - 1, sp)]
            return row.gaf(n, k=k), row.gaf(N - n, k=k)

        kk = np.r_[0.0, np.geomspace(lo, hi, 150)]
        out["compressor"] = dict(
            system=row.system(n), speeds=speeds, tables=tables,
            reference=_reference(row.system(n), row.gaf(n, k=kk), row.gaf(N - n, k=kk), speeds),
            note=f"compressor row, phase number 1 (two-sided), k = 0 and k in [{lo:.3g}, {hi:.3g}], "
                 "reference: p-k on 151 k")
    return out


def _grid(lo, hi, nk, spacing):
    return np.linspace(lo, hi, nk) if spacing == "lin" else np.geomspace(lo, hi, nk)


def _point(system, table, backward, speeds, method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # high modes leave the table at low speed
        res = flutter.pk(system, table, speeds, backward_table=backward, interpolation=method)
    point = next((c for c in res.crossings() if c.onset), None)  # refined on the solver
    if point is None:
        return None
    est = [e for e in res.info["interpolation_error"] if e["branch"] == point.branch]
    est = min(est, key=lambda e: abs(e["velocity"] - point.velocity)) if est else {}
    # the estimate's part from each interpolated table (complex systems: even and odd), relative speed change
    terms = " ".join(f"{t['table']}:{t['velocity_change'] / point.velocity:+.2e}" for t in est.get("terms", []))
    return point.velocity, point.frequency, est.get("relative_error", np.nan), res.info["interpolation"], terms


def _reference(system, table, backward, speeds):
    """(V, w) of p-k on a dense table (rational interpolant); spline on it must agree (printed)."""
    V, w = _point(system, table, backward, speeds, "rational")[:2]
    Vs, ws = _point(system, table, backward, speeds, "spline")[:2]
    print(f"  dense-table reference: V = {V:.10g}, w = {w:.10g} (spline on it: {Vs / V - 1:+.1e}, {ws / w - 1:+.1e})")
    return V, w


def run(names, counts, spacings=("lin", "log")):
    rows = []
    for name, case in cases(names).items():
        Vr, wr = case["reference"]
        print(f"\n{name}: {case['note']}; V_f = {Vr:.8g}, omega_f = {wr:.8g}")
        head = f"{'spacing':>7} {'nk':>4} " + " ".join(f"| {m + ' dV':>15} {'dw':>9} {'est.':>8} {'ratio':>6}"
                                                       for m in METHODS)
        print(head)
        print("-" * len(head))
        grid = [("table", None)] if case.get("fixed") else [(sp, nk) for sp in spacings for nk in counts]
        for sp, nk in grid:
            table, backward = case["tables"](nk, sp)
            line = f"{sp:>7} {table.n_k:>4} "
            for method in METHODS:
                t0 = time.perf_counter()
                got = _point(case["system"], table, backward, case["speeds"], method)
                dt = time.perf_counter() - t0
                if got is None:
                    line += f"| {'no flutter':>15} {'':>9} {'':>8} {'':>6} "
                    rows.append(dict(case=name, spacing=sp, n_k=table.n_k, method=method, dV=np.nan, dw=np.nan,
                                     estimate=np.nan, ratio=np.nan, time=dt))
                    continue
                V, w, est, info, terms = got
                dV, dw = V / Vr - 1, w / wr - 1
                true = max(abs(dV), abs(dw))
                ratio = est / true if true > 0 else np.inf
                ok = brackets(est, true)
                line += f"| {dV:>+15.2e} {dw:>+9.2e} {est:>8.2e} {ratio:>6.2f}{' ' if ok else '*'}"
                poles = [info[t]["n_poles"] for t in ("forward", "re", "im") if t in info and "n_poles" in info[t]]
                rows.append(dict(case=name, spacing=sp, n_k=table.n_k, method=method, dV=dV, dw=dw, estimate=est,
                                 ratio=ratio, brackets=ok, poles=" ".join(map(str, poles)), terms=terms, time=dt))
            print(line, flush=True)
    return rows


def summary(rows, floor=FLOOR):
    """Per method: how often the estimate brackets the error within 3x (errors below ``floor`` as ``floor``).

    The tables where it does not are split into those where it is over the error (conservative:
    the interpolation matters less than said) and those where it is under (the dangerous side),
    each listed with its ratio.
    """
    lines = []
    for method in METHODS:
        ok = [r for r in rows if r["method"] == method and np.isfinite(r["estimate"])]
        big = [r for r in ok if max(abs(r["dV"]), abs(r["dw"])) >= floor or r["estimate"] >= floor]
        inside = [r for r in ok if r["brackets"]]
        inside_big = [r for r in big if r["brackets"]]
        ratios = [r["ratio"] for r in big]
        spread = f" (ratios {min(ratios):.2g} .. {max(ratios):.2g})" if ratios else ""
        lines.append(f"{method}: the estimate brackets the error within a factor 3 in {len(inside)} of {len(ok)} tables; "
                     f"{len(inside_big)} of the {len(big)} where the error or the estimate is >= {floor:g}{spread}")
        for side, sign in (("over (conservative)", 1), ("under", -1)):
            out = [r for r in ok if not r["brackets"] and sign * (r["ratio"] - 1) > 0]
            if out:
                lines.append(f"  {side} by more than 3x: " + ", ".join(
                    f"{r['case']} {r['spacing']} {r['n_k']} k ({r['ratio']:.3g}x)" for r in out))
    return lines


def cost(repeat=15):
    """Time p-k with and without the interpolation error estimate, the table's interpolant built.

    Section (16 k linearly spaced in [0.01, 3], 45 speeds) and the Nastran-like DLM wing (Mach 0.5,
    its 15 k, 60 speeds). The two calls alternate, so that a drift of the machine's speed hits both;
    printed: the smallest wall time of each (the least disturbed run) and the extra CPU time of the
    estimate, the median of the pairs' CPU ratios.
    """
    from flutter.cases import nastran_like_wing, typical_section

    sec = typical_section(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
    wing = nastran_like_wing()
    w = wing.system.in_vacuo_frequencies()
    v0 = w[w > 1e-6 * w.max()].min() * wing.reference_length / 2.0
    runs = {"section, 16 k": (sec.system, sec.gaf(np.linspace(0.01, 3.0, 16)), np.linspace(1.5, 2.6, 45)),
            "DLM wing M 0.5, 15 k": (wing.system, wing.gaf(mach=0.5), np.geomspace(1.0, 8.0, 60) * v0)}
    print(f"\n{'case':<22} {'interpolant s':>13} {'p-k s':>8} {'p-k + estimate s':>17} {'extra CPU':>10}")
    for name, (system, table, speeds) in runs.items():
        t0 = time.perf_counter()
        table.interpolant("rational")
        build = time.perf_counter() - t0
        wall, cpu = {False: [], True: []}, {False: [], True: []}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            for _ in range(repeat):
                for with_estimate in (False, True):
                    t0, c0 = time.perf_counter(), time.process_time()
                    flutter.pk(system, table, speeds, interpolation_error=with_estimate)
                    wall[with_estimate].append(time.perf_counter() - t0)
                    cpu[with_estimate].append(time.process_time() - c0)
        extra = np.median(np.array(cpu[True]) / np.array(cpu[False])) - 1
        print(f"{name:<22} {build:>13.3f} {min(wall[False]):>8.3f} {min(wall[True]):>17.3f} {100 * extra:>+9.1f}%")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="section,goland,compressor,nastran", help="comma-separated: section, goland, compressor, nastran")
    ap.add_argument("--counts", default=",".join(map(str, COUNTS)), help="numbers of tabulated k")
    ap.add_argument("--spacing", default="lin,log", help="lin, log or both")
    ap.add_argument("--out", type=Path, default=None, help="folder for pk_interpolation.csv")
    ap.add_argument("--cost", action="store_true", help="only time p-k with and without the error estimate")
    args = ap.parse_args(argv)
    names = [x.strip() for x in args.cases.split(",") if x.strip()]
    counts = [int(x) for x in args.counts.split(",")]
    t0 = time.perf_counter()
    if args.cost:
        with threadpool_limits(1):
            cost()
        return
    with threadpool_limits(1):
        rows = run(names, counts, tuple(x.strip() for x in args.spacing.split(",")))
    print()
    print("\n".join(summary(rows)))
    print(f"total time {time.perf_counter() - t0:.0f} s")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        with rfa.io.atomic_write(args.out / "pk_interpolation.csv", "w") as fh:
            writer = csv.DictWriter(fh, fieldnames=["case", "spacing", "n_k", "method", "dV", "dw", "estimate",
                                                    "ratio", "brackets", "poles", "terms", "time"])
            writer.writeheader()
            writer.writerows(rows)
        print(f"rows written to {args.out / 'pk_interpolation.csv'}")


if __name__ == "__main__":
    main()
