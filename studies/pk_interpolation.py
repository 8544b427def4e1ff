"""Double scanning (p-k) on coarse tables: flutter point error against the number of tabulated k, per interpolant.

For three cases -- the typical section (a = -0.2, x_theta = 0.1, mu = 20, r2 = 0.24, sigma = 0.4;
reference: the exact flutter point of Theodorsen's aerodynamics, ``exact_roots``), the 12-mode
Goland strip wing and the compressor row at phase number 1 (complex modes, both travelling
directions; incompressible strips, ``mach=0``: the smooth aerodynamics this is about -- at the
default M = 0.5 the tables have acoustic cut-on cusps, see the README; for these two the
reference is p-k on a dense table: 400 resp. 151 k) -- tables with
6, 8, 12, 16, 24, 50 and 100 reduced frequencies, linearly and logarithmically spaced, are given
to :func:`flutter.pk` with each interpolation of A(ik) between the tabulated k:

* ``rational`` (the default): a rational model on common poles (vector-fitting pole relocation,
  number of poles by leave-one-out cross-validation) plus a cubic spline of its residuals;
* ``spline``: cubic splines of A' and A''/k (the project's scheme before);
* ``linear``: piecewise linear A' and A'' (DLR Loads Kernel's p-k).

Printed per case, spacing and number of k: the errors of the flutter speed and frequency (%)
and the interpolation error that p-k reports with the result (``info["interpolation_error"]``,
one relative number for both), with the ratio of the estimate to the true error
max(|dV|/V, |dw|/w); a ratio within [1/3, 3] means the estimate brackets the error within a
factor 3. True errors below 1e-7 are near the resolution of the references and of the refined
flutter point; the summary counts them apart. A CSV of all rows goes to ``--out``.

    python studies/pk_interpolation.py [--cases section,goland,compressor] [--counts 6,8,16] [--out DIR]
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
#: true errors below this are near the resolution of the references (counted apart in the summary)
RESOLUTION = 1e-7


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
    est = min(est, key=lambda e: abs(e["velocity"] - point.velocity))["relative_error"] if est else np.nan
    return point.velocity, point.frequency, est, res.info["interpolation"]


def _reference(system, table, backward, speeds):
    """(V, w) of p-k on a dense table (rational interpolant); spline on it must agree (printed)."""
    V, w, _, _ = _point(system, table, backward, speeds, "rational")
    Vs, ws, _, _ = _point(system, table, backward, speeds, "spline")
    print(f"  dense-table reference: V = {V:.10g}, w = {w:.10g} (spline on it: {Vs / V - 1:+.1e}, {ws / w - 1:+.1e})")
    return V, w


def run(names, counts, spacings=("lin", "log")):
    rows = []
    for name, case in cases(names).items():
        Vr, wr = case["reference"]
        print(f"\n{name}: {case['note']}; V_f = {Vr:.8g}, omega_f = {wr:.8g}")
        head = f"{'spacing':>7} {'nk':>4} " + " ".join(f"| {m + ' dV%':>14} {'dw%':>9} {'est%':>9} {'ratio':>6}"
                                                       for m in METHODS)
        print(head)
        print("-" * len(head))
        for sp in spacings:
            for nk in counts:
                table, backward = case["tables"](nk, sp)
                line = f"{sp:>7} {nk:>4} "
                for method in METHODS:
                    t0 = time.perf_counter()
                    got = _point(case["system"], table, backward, case["speeds"], method)
                    dt = time.perf_counter() - t0
                    if got is None:
                        line += f"| {'no flutter':>14} {'':>9} {'':>9} {'':>6} "
                        rows.append(dict(case=name, spacing=sp, n_k=nk, method=method, dV=np.nan, dw=np.nan,
                                         estimate=np.nan, ratio=np.nan, time=dt))
                        continue
                    V, w, est, info = got
                    dV, dw = V / Vr - 1, w / wr - 1
                    true = max(abs(dV), abs(dw))
                    ratio = est / true if true > 0 else np.inf
                    line += f"| {100 * dV:>+14.5f} {100 * dw:>+9.5f} {100 * est:>9.5f} {ratio:>6.2f} "
                    poles = [info[t]["n_poles"] for t in ("forward", "re", "im") if t in info and "n_poles" in info[t]]
                    rows.append(dict(case=name, spacing=sp, n_k=nk, method=method, dV=dV, dw=dw, estimate=est,
                                     ratio=ratio, poles=" ".join(map(str, poles)), time=dt))
                print(line, flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="section,goland,compressor", help="comma-separated: section, goland, compressor")
    ap.add_argument("--counts", default=",".join(map(str, COUNTS)), help="numbers of tabulated k")
    ap.add_argument("--spacing", default="lin,log", help="lin, log or both")
    ap.add_argument("--out", type=Path, default=None, help="folder for pk_interpolation.csv")
    args = ap.parse_args(argv)
    names = [x.strip() for x in args.cases.split(",") if x.strip()]
    counts = [int(x) for x in args.counts.split(",")]
    t0 = time.perf_counter()
    with threadpool_limits(1):
        rows = run(names, counts, tuple(x.strip() for x in args.spacing.split(",")))
    print()
    for method in METHODS:
        ok = [r for r in rows if r["method"] == method and np.isfinite(r["ratio"])]
        big = [r for r in ok if max(abs(r["dV"]), abs(r["dw"])) >= RESOLUTION]
        inside = [r for r in ok if 1 / 3 <= r["ratio"] <= 3]
        inside_big = [r for r in big if 1 / 3 <= r["ratio"] <= 3]
        ratios = [r["ratio"] for r in big]
        spread = f", ratios {min(ratios):.2g} .. {max(ratios):.2g}" if ratios else ""
        print(f"{method}: the estimate is within a factor 3 of the error in {len(inside)} of {len(ok)} tables, "
              f"in {len(inside_big)} of {len(big)} with an error >= {RESOLUTION:g}{spread}")
    print(f"total time {time.perf_counter() - t0:.0f} s")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        with rfa.io.atomic_write(args.out / "pk_interpolation.csv", "w") as fh:
            writer = csv.DictWriter(fh, fieldnames=["case", "spacing", "n_k", "method", "dV", "dw", "estimate",
                                                    "ratio", "poles", "time"])
            writer.writeheader()
            writer.writerows(rows)
        print(f"rows written to {args.out / 'pk_interpolation.csv'}")


if __name__ == "__main__":
    main()
