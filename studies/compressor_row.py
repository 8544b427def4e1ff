"""The paper-style study of the built-in 22-blade compressor row (Tran et al. 2003, Case 2).

1. The whole chain for the chosen phase numbers (default 0 and 1, like the paper): cascade
   strip tables, minimum-state fit with automatic pole selection, flutter diagrams by double
   scanning and by the minimum-state fixed point and state space (speed and mass flow), and
   the Newmark response at the nominal 166 m/s with identified frequencies and damping,
   compared with the frequency-domain roots like the paper's Tables 5 and 7
   (``report.md`` in ``--out``).
2. A stability map over every phase number 0 .. N/2: double scanning on each phase number's
   table over the speed range, one parallel, resumable task per phase number
   (:func:`flutter.parallel.sweep`; local Dask processes by default, ``--scheduler ADDRESS``
   for a cluster, ``serial`` in-process): least damping factor per phase number and speed
   (``stability_map.png``, ``stability_map.csv``).

    python studies/compressor_row.py --out compressor_out
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from flutter.parallel import sweep
from flutter.study import compressor_row_cases, run_study
from flutter.study import phase_sweep_task


def stability_map(out, *, speeds, phase_numbers=None, scheduler=None, n_workers=None, progress=True, rpm=4516.8):
    """Least damping factor of every phase number over ``speeds`` by double scanning (parallel tasks).

    Returns
    -------
    phase_numbers : list of int
    results : SweepResults
        One :func:`flutter.study._tasks.phase_sweep_task` result per phase number.
    """
    phase_numbers = list(range(0, 12)) if phase_numbers is None else list(phase_numbers)
    res = sweep(phase_sweep_task, {"phase_number": phase_numbers}, Path(out) / "tasks_phase",
                shared={"row_options": {"rpm": rpm}, "speeds": np.asarray(speeds, dtype=float)},
                scheduler=scheduler, n_workers=n_workers, progress=progress)
    return phase_numbers, res


def plot_map(phase_numbers, res, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for n in phase_numbers:
        r = res.at(phase_number=n)
        a = np.where(r["converged"] & r["in_range"], r["damping"], np.nan)
        ax.plot(r["velocity"], np.nanmin(a, axis=1), label=f"n = {n} ({r['phase_angle_deg']:.0f} deg)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("upstream speed V (m/s)")
    ax.set_ylabel("least damping factor a (double scanning)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="compressor_out", help="output folder (created)")
    parser.add_argument("--phase-numbers", type=int, nargs="+", default=[0, 1],
                        help="phase numbers of the full chain (default 0 1)")
    parser.add_argument("--map-speeds", default="100:250:31", help="speeds of the stability map, start:stop:count")
    parser.add_argument("--skip-map", action="store_true", help="only the full chain")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'serial'; default: local processes")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(compressor_row_cases(args.phase_numbers), out, title="Compressor row (22 blades, Case 2)")
    for res in results:
        for row in res["comparison"]["rows"]:
            t, s, p = row["time"], row["state_space"], row["pk"]
            print(f"{res['name']} {row['mode']:>16s}: time {t['frequency']:8.3f} Hz a={t['damping']:.5f} | "
                  f"state space {s['frequency']:8.3f} Hz a={s['damping']:.5f} | "
                  f"double scanning {p['frequency']:8.3f} Hz a={p['damping']:.5f}")
    print(f"report: {out / 'report.md'}")
    if args.skip_map:
        return 0
    start, stop, count = args.map_speeds.split(":")
    speeds = np.linspace(float(start), float(stop), int(count))
    phases, res = stability_map(out, speeds=speeds, scheduler=args.scheduler, n_workers=args.workers)
    with open(out / "stability_map.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["phase_number", "phase_angle_deg", "flutter_velocity", "flutter_frequency_hz", "least_damping"])
        for n in phases:
            r = res.at(phase_number=n)
            a = np.where(r["converged"] & r["in_range"], r["damping"], np.nan)
            writer.writerow([n, r["phase_angle_deg"], r["flutter_velocity"], r["flutter_frequency"], np.nanmin(a)])
            vf = r["flutter_velocity"]
            flutter_text = "none in the range" if np.isnan(vf) else f"at {vf:.1f} m/s, {r['flutter_frequency']:.1f} Hz"
            print(f"n = {n:2d} ({r['phase_angle_deg']:6.1f} deg): least a = {np.nanmin(a):+.5f}, flutter {flutter_text}")
    plot_map(phases, res, out / "stability_map.png")
    print(f"written: {out / 'stability_map.png'}, {out / 'stability_map.csv'}")
    return 0


if __name__ == "__main__":
    from flutter.cli import run_interruptible  # Ctrl-C: one line, exit status 130

    sys.exit(run_interruptible("compressor_row.py", main))
