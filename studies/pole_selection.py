"""Automated pole selection: number of poles, initial-pole strategies and restarts, with Pareto plots.

Two parts, on the typical section and the compressor row (phase numbers 0 and 1):

1. every (table, method, pole count, seed) minimum-state fit as one parallel, resumable task
   (:func:`flutter.parallel.pole_study`): the NLS started from the Roger-SVD guess plus one
   random pole set per seed, against the paper's ALS from random poles; the spread over seeds
   shows how much the start matters;
2. :func:`rfa.select_poles` per table (Roger-SVD start, continuation from n - 1 poles and
   random starts at each size), with the error-versus-states front and the smallest model
   meeting ``--tol``.

Outputs in ``--out``: ``pole_selection.csv`` (every fit), ``pole_selection.png`` (J vs poles:
best and worst seed of each method, the select_poles front) and the task folders (a study
restarted with the same options recomputes nothing).

    python studies/pole_selection.py --out pole_selection_out [--scheduler ADDRESS|serial]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

import rfa
from flutter.parallel import pole_study


def tables():
    from flutter.cases import compressor_row, typical_section

    out = {"section": typical_section().gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])}
    row = compressor_row()
    for n in (0, 1):
        out[f"compressor n={n}"] = row.gaf(n)
    return out


def run(out, *, max_poles=8, restarts=4, tol=1e-3, scheduler=None, n_workers=None, progress=True):
    """Run both parts; return (rows of every fit, {table: PoleSelection})."""
    tabs = tables()
    rows = []
    for method in ("nls", "als"):
        study = pole_study(tabs, range(1, max_poles + 1), restarts, Path(out) / f"tasks_{method}", method=method,
                           scheduler=scheduler, n_workers=n_workers, progress=progress)
        for r in study.rows("J", "max_relative_error", "converged", "time"):
            if r["status"] != "ok":
                print(f"failed fit {r['phase']}, {r['n_poles']} poles, seed {r['restart']}: {r['error']}")
                continue
            rows.append(dict(table=r["phase"], method=f"MS-{method.upper()}", n_poles=r["n_poles"], seed=r["restart"],
                             J=r["J"], max_rel_err=r["max_relative_error"], converged=r["converged"], fit_s=r["time"]))
    selections = {name: rfa.select_poles(tab, "ms", max_states=max_poles, tol=tol, stop_at_tol=False)
                  for name, tab in tabs.items()}
    return rows, selections


def plot(rows, selections, out, tol):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(selections)
    fig, axes = plt.subplots(1, len(names), figsize=(4.5 * len(names), 4), squeeze=False)
    for ax, name in zip(axes[0], names):
        for method, color in (("MS-NLS", "C0"), ("MS-ALS", "C1")):
            sel = [r for r in rows if r["table"] == name and r["method"] == method]
            poles = sorted({r["n_poles"] for r in sel})
            J = [[r["J"] for r in sel if r["n_poles"] == n] for n in poles]
            ax.fill_between(poles, [min(j) for j in J], [max(j) for j in J], color=color, alpha=0.2)
            ax.semilogy(poles, [min(j) for j in J], "o-", color=color, ms=4, label=f"{method} best / range of seeds")
        front = selections[name].front
        ax.semilogy([p.n_poles for p in front], [p.J for p in front], "k*--", ms=8, label="select_poles front")
        chosen = selections[name].model
        if chosen is not None:
            ax.axvline(chosen.n_states, color="k", lw=0.8, ls=":")
        ax.axhline(tol, color="0.5", lw=0.8, ls=":")
        ax.set_title(name)
        ax.set_xlabel("poles (auxiliary states)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("J (Appendix A)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(Path(out) / "pole_selection.png", dpi=120)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="pole_selection_out", help="output folder (created)")
    parser.add_argument("--max-poles", type=int, default=8)
    parser.add_argument("--restarts", type=int, default=4, help="seeds per (table, pole count)")
    parser.add_argument("--tol", type=float, default=1e-3, help="target J of select_poles")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'serial'; default: local processes")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, selections = run(out, max_poles=args.max_poles, restarts=args.restarts, tol=args.tol,
                           scheduler=args.scheduler, n_workers=args.workers)
    with open(out / "pole_selection.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"{'table':16s} {'poles':>5s} {'NLS best J':>11s} {'NLS worst':>10s} {'ALS best J':>11s} {'ALS worst':>10s}")
    for name in selections:
        for n in range(1, args.max_poles + 1):
            cell = []
            for method in ("MS-NLS", "MS-ALS"):
                J = [r["J"] for r in rows if r["table"] == name and r["method"] == method and r["n_poles"] == n]
                cell += [min(J), max(J)]
            print(f"{name:16s} {n:5d} {cell[0]:11.3e} {cell[1]:10.3e} {cell[2]:11.3e} {cell[3]:10.3e}")
    for name, sel in selections.items():
        chosen = "none meets the tolerance" if sel.model is None else f"{sel.model.n_states} poles"
        print(f"{name}: select_poles front {[(p.n_poles, float(f'{p.J:.3g}')) for p in sel.front]}; "
              f"J <= {args.tol:g}: {chosen}")
    plot(rows, selections, out, args.tol)
    print(f"written: {out / 'pole_selection.csv'}, {out / 'pole_selection.png'}")
    return 0


if __name__ == "__main__":
    from flutter.cli import run_interruptible  # Ctrl-C: one line, exit status 130

    sys.exit(run_interruptible("pole_selection.py", main))
