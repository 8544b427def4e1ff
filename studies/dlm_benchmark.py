"""Cost of doublet lattice tables (flutter.aero.dlm on panelaero) against boxes and reduced frequencies.

The 10 normal modes of the Nastran-like Goland wing (flutter.cases.nastran_like_wing) on
half-wing meshes from 32 to 800 boxes, solved with the mirror image (twice the boxes), at 15
reduced frequencies (Nastran's list, 0.001-10) and 40 (0.001-10, log-spaced), Mach 0.5. For
each mesh: the table time with the sub-lattice evaluation (uniform mesh: panelaero runs on a
few boxes, module notes of flutter.aero.dlm), with panelaero on every box (``lattice=False``),
their ratio in the same run, and a tapered wing of the same boxes (no lattice: the general
cost). Times are the best of ``--repeat`` runs, one BLAS thread.

    python studies/dlm_benchmark.py --out bench_out [--quick]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from flutter.aero.dlm import DoubletLattice, planform
from flutter.cases import dlm_wing
from flutter.cases.dlm_wing import NASTRAN_K

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the studies' shared helpers
from _timing import best_time  # noqa: E402

MESHES = [(4, 8), (8, 12), (12, 20), (16, 30), (20, 40)]
K_LISTS = {15: NASTRAN_K, 40: np.geomspace(1e-3, 10.0, 40)}
DIRECT_MAX = 240  # boxes: above, panelaero on every box takes minutes for a table


def table_time(mesh, modes, k, lattice, repeat, reference_length, mach=0.5):
    zj, sj, zl = modes

    def build():  # a fresh solver each time: nothing cached between runs
        dlm = DoubletLattice(mesh, symmetry="symmetric", lattice=lattice)
        dlm.gaf(k, mach, displacement=zj, slope=sj, force_displacement=zl, reference_length=reference_length)
        return dlm

    return best_time(build, repeat).wall, build().n_kernel_panels


def tapered_modes(wing, mesh):
    """The wing's mode shapes evaluated on another mesh of the same span (x measured from the local elastic axis)."""
    hj, tj = wing.shapes(mesh.point_j[:, 1])
    hl, tl = wing.shapes(mesh.point_l[:, 1])
    x_ea = wing.params["elastic_axis"] * wing.params["chord"]
    return hj - (mesh.point_j[:, :1] - x_ea) * tj, -tj, hl - (mesh.point_l[:, :1] - x_ea) * tl


def run(meshes=MESHES, k_lists=K_LISTS, repeat=3):
    rows = []
    for nc, ns in meshes:
        wing = dlm_wing(n_modes=6, free_free=True, fuselage_mass=435.3, fuselage_inertia=600.0, n_inplane=2,
                        EI_inplane=3 * 9.77e6, n_chord=nc, n_span=ns)
        modes = wing.panel_modes()
        taper = planform(wing.params["semi_span"], wing.params["chord"], 0.7 * wing.params["chord"], n_chord=nc,
                         n_span=ns)
        for nk, k in k_lists.items():
            n = wing.mesh.n_panels
            t_lat, n_lat = table_time(wing.mesh, modes, k, True, repeat, wing.reference_length)
            row = dict(boxes=n, mesh=f"{nc}x{ns}", n_k=nk, m=wing.n_modes, kernel_boxes_lattice=n_lat,
                       seconds_lattice=t_lat, seconds_per_k_lattice=t_lat / nk)
            if n <= DIRECT_MAX:
                t_dir, n_dir = table_time(wing.mesh, modes, k, False, max(1, repeat - 1), wing.reference_length)
                t_tap, _ = table_time(taper, tapered_modes(wing, taper), k, True, max(1, repeat - 1),
                                      wing.reference_length)
                row.update(kernel_boxes_direct=n_dir, seconds_direct=t_dir, direct_over_lattice=t_dir / t_lat,
                           seconds_tapered=t_tap)
            rows.append(row)
            print(_format(row), flush=True)
    return rows


COLUMNS = [("mesh", 6, "{}"), ("boxes", 5, "{}"), ("n_k", 4, "{}"), ("kernel_boxes_lattice", 7, "{}"),
           ("seconds_lattice", 10, "{:.2f}"), ("seconds_per_k_lattice", 8, "{:.3f}"),
           ("kernel_boxes_direct", 7, "{}"), ("seconds_direct", 9, "{:.2f}"), ("direct_over_lattice", 7, "{:.1f}"),
           ("seconds_tapered", 10, "{:.2f}")]
HEADER = ("  mesh boxes   nk  kernel  lattice s    s / k  kernel  direct s  ratio  tapered s\n"
          "                   (lat.)                     (dir.)           dir/lat (no lattice)")


def _format(row):
    return " ".join((fmt.format(row[key]) if key in row else "-").rjust(width) for key, width, fmt in COLUMNS)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench_out", help="folder of dlm_benchmark.csv")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="the three smallest meshes, 15 k")
    args = parser.parse_args(argv)
    meshes = MESHES[:3] if args.quick else MESHES
    k_lists = {15: K_LISTS[15]} if args.quick else K_LISTS
    print(HEADER)
    with threadpool_limits(1):
        rows = run(meshes, k_lists, args.repeat)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    keys = [key for key, _, _ in COLUMNS] + ["m"]
    with open(out / "dlm_benchmark.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
