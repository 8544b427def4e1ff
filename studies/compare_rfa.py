"""Compare the registered rational approximations side by side on the same numbers, through flutter.

Every formulation of the registry (Roger, minimum state by NLS and by ALS, minimum state with
complex-conjugate pole pairs, the extended matrix-Padé form, and the peers: vector fitting
through scikit-rf and AAA through scipy when installed) is fitted at a few sizes on each
table: the typical section, the compressor row at phase numbers 0 and 1 (two-sided: both
travelling directions; incompressible strips, ``flutter study --mach 0``, blade modes 1F, 2F, 1T), the
12-mode Goland strip wing and the Nastran-like DLM wing (10 normal modes with rigid and
in-plane modes, Mach 0.5, the main job's ``wing`` case). For each fit the table gives the J of
Appendix A, the scale-free J_modal (modal normalisation, the same in any units: the DLM table
is in SI units, entries 1e-4 to 1 m^2), the largest relative element error, the auxiliary
states (minimal realization for the peers), the fit time (one BLAS thread) and the error of
the state-space flutter speed against double scanning (p-k) on the same table.

Each (table, formulation, size) is one task of :func:`flutter.parallel.run_tasks` (local Dask
processes by default, ``--scheduler serial`` or an address); a study interrupted and started
again with the same options resumes.

    python studies/compare_rfa.py --out compare_rfa_out [--quick] [--cases section,goland]
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import flutter
import rfa
from flutter.parallel import run_tasks
from flutter.study import formulation_task

#: sizes tried, by what the size counts (registry ``size_name``) and case; the peers' sizes are poles
SIZES = {
    "section": {"state": (2, 4, 6), "pole": (2, 4, 6), "lag": (1, 2, 3), "vf": (2, 3, 4), "aaa": (4, 6, 8)},
    "compressor n=0": {"state": (2, 4, 6, 8), "pole": (2, 4, 6, 8), "lag": (1, 2, 3), "vf": (2, 3, 4),
                       "aaa": (4, 6, 8)},
    "compressor n=1 (two-sided)": {"state": (2, 4, 6, 8), "pole": (2, 4, 6, 8), "lag": (1, 2, 3), "vf": (),
                                   "aaa": (4, 6, 8)},
    "Goland strip": {"state": (4, 8, 12), "pole": (4, 8, 12), "lag": (1, 2), "vf": (2, 4, 8), "aaa": (4, 8, 12)},
    "DLM wing": {"state": (2, 4, 6, 8), "pole": (2, 4, 6, 8), "lag": (1, 2), "vf": (2, 4, 8), "aaa": (4, 8, 12)},
}

#: options per formulation on the big tables (fit time: one NLS start, fewer ALS sweeps)
BIG_OPTIONS = {"ms": {"restarts": 1}, "ms-complex": {"restarts": 1}, "als": {"restarts": 2, "als_iterations": 200}}


def cases(names=None):
    """{name: dict(table, backward_table, system, speeds, V_pk, omega_pk, pk_time)}; p-k on each table.

    The section and DLM wing cases are the main job's (:mod:`flutter.study`), the compressor its
    incompressible variant (``mach=0``).
    """
    from flutter.cases import strip_wing
    from flutter.study import compressor_row_cases, dlm_wing_case, typical_section_case

    def entry(case, speeds=None):
        return dict(table=case.table, backward_table=case.backward_table, system=case.system,
                    speeds=case.velocities if speeds is None else speeds, title=case.title)

    out = {}
    want = set(SIZES) if names is None else set(names)
    if "section" in want:
        out["section"] = entry(typical_section_case(), np.linspace(1.5, 2.6, 45))
    rows = {"compressor n=0": 0, "compressor n=1 (two-sided)": 1}
    numbers = [n for name, n in rows.items() if name in want]
    if numbers:
        for name, case in zip([name for name in rows if name in want], compressor_row_cases(numbers, mach=0.0)):
            out[name] = entry(case, np.linspace(case.velocities[0], case.velocities[-1], 31))
    if "Goland strip" in want:
        wing = strip_wing()
        out["Goland strip"] = dict(table=wing.gaf(), backward_table=None, system=wing.system,
                                   speeds=np.linspace(100.0, 170.0, 36), title="Goland wing, Theodorsen strips")
    if "DLM wing" in want:
        out["DLM wing"] = entry(dlm_wing_case())
    for name, c in out.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # high modes leave the table at low speed
            t0 = time.perf_counter()
            point = flutter.pk(c["system"], c["table"], c["speeds"], backward_table=c["backward_table"]).flutter_point()
            c["pk_time"] = time.perf_counter() - t0
        c["V_pk"], c["omega_pk"] = (np.nan, np.nan) if point is None else point
    return out


def plan(case_dict, quick=False, formulations=None):
    """Tasks {(case, formulation, size): kwargs} and the pairs not run, with the reason."""
    tasks, skipped = {}, []
    for name, c in case_dict.items():
        for fname, form in rfa.formulations().items():
            if formulations is not None and fname not in formulations:
                continue
            if not form.available():
                skipped.append((name, fname, f"needs {', '.join(form.requires)} (extra {form.extra})"))
                continue
            if c["backward_table"] is not None and "backward_table" not in form.accepted_options():
                skipped.append((name, fname, "does not fit two travelling directions"))
                continue
            sizes = SIZES[name].get(fname, SIZES[name].get(form.size_name, ()))
            if quick:
                sizes = sizes[:1]
            options = BIG_OPTIONS.get(fname, {}) if c["table"].n_modes > 3 else {}
            for size in sizes:
                tasks[(name, fname, int(size))] = dict(case=name, formulation=fname, size=int(size), options=options)
    return tasks, skipped


def rows(case_dict, study):
    order = {name: i for i, name in enumerate(case_dict)}
    forms = {name: i for i, name in enumerate(rfa.formulations())}
    out = []
    for (name, fname, size), res in sorted(study.items(), key=lambda kv: (order[kv[0][0]], forms.get(kv[0][1], 99),
                                                                          kv[0][2])):
        c = case_dict[name]
        Vf, Vpk = res["flutter_velocity"], c["V_pk"]
        if np.isfinite(Vpk):
            err = 100 * (Vf / Vpk - 1) if np.isfinite(Vf) else np.nan
            verdict = "" if np.isfinite(Vf) else "model stable, p-k flutters"
        else:
            err = np.nan
            verdict = "both stable" if not np.isfinite(Vf) else f"model flutters at {Vf:.4g}, p-k stable"
        out.append(dict(table=name, formulation=rfa.get_formulation(fname).title, size=size,
                        states=res["n_states"], J=res["J"], J_modal=res["J_modal"],
                        max_rel_err=res["max_relative_error"],
                        fit_s=res["fit_time"], Vf_err_pct=err, note=verdict,
                        converged=res["converged"]))
    return out


def print_table(table, case_dict):
    head = (f"{'table':27s} {'formulation':27s} {'size':>4s} {'states':>6s} {'J':>10s} {'J_modal':>10s} "
            f"{'max rel':>9s} {'fit s':>8s} {'V_f err %':>10s}")
    print(head)
    print("-" * len(head))
    for r in table:
        err = f"{r['Vf_err_pct']:+10.4f}" if np.isfinite(r["Vf_err_pct"]) else f"{'-':>10s}"
        print(f"{r['table']:27s} {r['formulation']:27s} {r['size']:4d} {r['states']:6d} {r['J']:10.3e} "
              f"{r['J_modal']:10.3e} {r['max_rel_err']:9.2e} {r['fit_s']:8.2f} {err}  {r['note']}"
              f"{'' if r['converged'] else ' (not converged)'}")
    print()
    for name, c in case_dict.items():
        pk = "stable in the speed range" if not np.isfinite(c["V_pk"]) else \
            f"V_f = {c['V_pk']:.6g}, f_f = {c['omega_pk'] / (2 * np.pi):.4g} Hz"
        print(f"p-k on {name} ({c['title']}; {c['table'].n_modes} modes, {c['table'].n_k} k from {c['table'].k[0]:g} "
              f"to {c['table'].k[-1]:g}): {pk} ({c['pk_time']:.2f} s)")


def fewest_states(table, J_target):
    """{table: {formulation: fewest states with J_modal <= J_target}}."""
    best = {}
    for r in table:
        if r["J_modal"] <= J_target:
            d = best.setdefault(r["table"], {})
            d[r["formulation"]] = min(d.get(r["formulation"], 10**9), r["states"])
    return best


def plot(table, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    names = list(dict.fromkeys(r["table"] for r in table))
    forms = list(dict.fromkeys(r["formulation"] for r in table))
    markers = dict(zip(forms, "os^vD<>px*h"))
    colors = {form: f"C{i}" for i, form in enumerate(forms)}  # the same colour in every panel
    fig, axes = plt.subplots(3, len(names), figsize=(3.6 * len(names), 9.0), squeeze=False)
    for col, name in enumerate(names):
        for form in forms:
            sel = [(r["states"], r["J"], r["J_modal"], abs(r["Vf_err_pct"])) for r in table  # in the order of size
                   if r["table"] == name and r["formulation"] == form]
            if not sel:
                continue
            x, J, Jm, dv = (np.array(v, dtype=float) for v in zip(*sel))
            style = dict(marker=markers[form], color=colors[form], ms=4, label=form)
            axes[0, col].loglog(x, J, **style)
            axes[1, col].loglog(x, Jm, **style)
            ok = np.isfinite(dv)
            if ok.any():
                axes[2, col].loglog(x[ok], np.maximum(dv[ok], 1e-6), **style)
        axes[0, col].set_title(name, fontsize=9)
        axes[2, col].set_xlabel("auxiliary states")
        if not axes[2, col].lines:
            axes[2, col].text(0.5, 0.5, "no flutter in the speed range\n(p-k and every model)", ha="center",
                              va="center", transform=axes[2, col].transAxes, fontsize=8)
            axes[2, col].set_xscale("log")
            axes[2, col].set_yticks([])
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.3)
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
    axes[0, 0].set_ylabel("J (Appendix A)")
    axes[1, 0].set_ylabel("J_modal (scale-free)")
    axes[2, 0].set_ylabel("|V_f error| against p-k, % (floor 1e-6)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    for ax in axes[0, 1:]:
        h, lab = ax.get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            if ll not in labels:
                handles.append(hh)
                labels.append(ll)
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 7), fontsize=7)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(Path(out) / "compare_rfa.png", dpi=120)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="compare_rfa_out", help="output folder (created)")
    parser.add_argument("--cases", default=None, help=f"comma-separated subset of: {', '.join(SIZES)}")
    parser.add_argument("--quick", action="store_true", help="the smallest size of each formulation only")
    parser.add_argument("--formulations", default=None,
                        help=f"comma-separated subset of: {', '.join(rfa.formulations())} (default: all)")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, or 'serial'; default: a local cluster of processes")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = None if args.cases is None else [n.strip() for n in args.cases.split(",")]
    if names is not None and set(names) - set(SIZES):
        parser.error(f"unknown cases {sorted(set(names) - set(SIZES))}; known: {', '.join(SIZES)}")
    forms = None if args.formulations is None else [f.strip() for f in args.formulations.split(",")]
    if forms is not None and set(forms) - set(rfa.formulations()):
        parser.error(f"unknown formulations {sorted(set(forms) - set(rfa.formulations()))}; known: "
                     f"{', '.join(rfa.formulations())}")
    case_dict = cases(names)
    tasks, skipped = plan(case_dict, quick=args.quick, formulations=forms)
    shared = {"cases": {n: {k: c[k] for k in ("table", "backward_table", "system", "speeds")}
                        for n, c in case_dict.items()}}
    t0 = time.perf_counter()
    study = run_tasks(formulation_task, tasks, out / ("tasks_quick" if args.quick else "tasks"), shared=shared,
                      scheduler=args.scheduler, n_workers=args.workers)
    wall = time.perf_counter() - t0
    table = rows(case_dict, study)
    with open(out / "compare_rfa.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    print_table(table, case_dict)
    for name, fname, why in skipped:
        print(f"not run: {fname} on {name}: {why}")
    if "ms-complex" not in rfa.formulations() and forms is None:
        print("not run: minimum state with complex poles: this rfa's NLS core has no complex-pole option yet")
    for J in (1e-2, 1e-3, 1e-4):
        for name, best in fewest_states(table, J).items():
            print(f"fewest states for J_modal <= {J:g} on {name}: " + ", ".join(f"{f} {n}" for f, n in best.items()))
    plot(table, out)
    forms = sorted({r["formulation"] for r in table})
    print(f"\n{len(forms)} formulations on {len(case_dict)} tables, {len(table)} fits, {wall:.0f} s wall "
          f"(tasks computed {len(study.computed)}, reused {len(study.reused)})")
    print(f"written: {out / 'compare_rfa.csv'}, {out / 'compare_rfa.png'}")
    if study.failed:
        for key, rec in study.failed.items():
            print(f"task {key} failed: {rec.get('error_type', '')}: {rec.get('message', '')}")
        return 1
    return 0


if __name__ == "__main__":
    from flutter.cli import run_interruptible  # Ctrl-C: one line, exit status 130

    sys.exit(run_interruptible("compare_rfa.py", main))
