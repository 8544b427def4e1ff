"""Compressible flat-plate cascade: aerodynamic damping against phase angle, fits near resonance, timing.

Three parts (``--part damping|poles|bench|all``):

1. **damping**: the aerodynamic damping coefficients of pitch about mid-chord,
   :math:`\\Xi_\\alpha = -\\mathrm{Im}\\,C_{M\\alpha}`, and of plunge, :math:`\\Xi_h = -\\mathrm{Im}\\,C_{Lh}`
   (work per cycle of the fluid on the blade :math:`\\pi\\,\\mathrm{Im}\\,C\\,|q|^2`: a negative
   damping is single-degree flutter at that phase angle), against the inter-blade phase
   angle at M = 0, 0.3, 0.5, 0.7, one panel per reduced frequency, with the acoustic
   resonance angles (closed form) marked. Figure ``damping.png`` and ``damping.csv``.
2. **poles**: automatic pole selection (:func:`rfa.select_poles`) with every formulation of
   the registry (:func:`rfa.formulations`) on the 2x2 section table q = [h/b, alpha] of a
   compressible cascade whose first duct mode cuts on inside the table's k range, on the
   same cascade at a phase angle with no cut-on below k_max (the reference), and on the
   incompressible one (M = 0). ``poles.csv``, ``poles.png`` (J against states).
3. **bench**: time of a 16 k x 22 sigma table at M = 0.5 (the compressor row's grid: 22 blades,
   k = omega b / U from 0 to 2.3) against the incompressible lattice on the same grid, and the
   same table with every duct mode summed exactly for each k (what the series in k/q and the
   Lerch transcendent save). One BLAS thread, wall and CPU seconds in one run.

    python studies/compressible_cascade.py [--part all] [--out compressible_cascade_out]
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import rfa
from flutter.aero.cascade import FlatPlateCascade
from flutter.aero.compressible_cascade import CompressibleCascade, cut_on_frequency

MACHS = (0.0, 0.3, 0.5, 0.7)
KS = (0.1, 0.5, 1.0)
GAP_CHORD, STAGGER_DEG = 1.0, 45.0


def damping_map(mach, k=KS, sigma=None, gap_chord=GAP_CHORD, stagger=np.radians(STAGGER_DEG), pitch_axis=0.0,
                n_panels=200):
    """Damping coefficients against phase angle, with the resonance angles of each k.

    Parameters
    ----------
    mach : float
    k : sequence of float
        Reduced frequencies omega b / U.
    sigma : array_like, optional
        Phase angles (rad); default -180..180 deg by 2.5 deg plus, at each k, the resonance
        angles and points 1e-3 rad on each side (so that the cusps are drawn).

    Returns
    -------
    sigma : ndarray (nsig,)  (sorted, in (-pi, pi])
    pitch, plunge : ndarray (nk, nsig)
    resonances : list of ndarray, one per k (in (-pi, pi])
    """
    cas = CompressibleCascade(gap_chord, stagger, mach, n_panels=n_panels)
    res = [np.angle(np.exp(1j * r)) for r in cas.resonant_phase_angles(k)]
    if sigma is None:
        extra = np.concatenate([r + d for r in res for d in (-1e-3, 0.0, 1e-3)]) if res else np.zeros(0)
        sigma = np.unique(np.angle(np.exp(1j * np.concatenate([np.radians(np.arange(-180.0, 180.1, 2.5)), extra]))))
    sigma = np.asarray(sigma, dtype=float)
    C = cas.coefficients(k, sigma, pitch_axis)
    return sigma, -C[:, :, 1, 1].imag, -C[:, :, 0, 0].imag, res


def part_damping(out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, len(KS), figsize=(4.2 * len(KS), 7), sharex=True)
    rows = []
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    print(f"\nDamping against phase angle, s/c = {GAP_CHORD}, stagger {STAGGER_DEG} deg, pitch about mid-chord")
    print(f"{'M':>4} {'k':>5}  {'min pitch damping':>18} {'at sigma (deg)':>15}  {'min plunge':>11}  resonances (deg)")
    for im, M in enumerate(MACHS):
        t0 = time.perf_counter()
        sig, pitch, plunge, res = damping_map(M)
        for j, k in enumerate(KS):
            deg = np.degrees(sig)
            ax[0, j].plot(deg, pitch[j], color=colours[im], label=f"M = {M:g}")
            ax[1, j].plot(deg, plunge[j], color=colours[im])
            for r in res[j]:
                for a in ax[:, j]:
                    a.axvline(np.degrees(r), color=colours[im], lw=0.6, ls=":")
            i = int(np.argmin(pitch[j]))
            print(f"{M:4.1f} {k:5.2f}  {pitch[j, i]:18.4f} {deg[i]:15.1f}  {plunge[j].min():11.4f}  "
                  f"{', '.join(f'{np.degrees(r):.1f}' for r in res[j]) or '-'}")
            rows += [dict(mach=M, k=k, sigma_deg=float(d), pitch_damping=float(p), plunge_damping=float(h),
                          resonance=bool(np.any(np.abs(d - np.degrees(res[j])) < 1e-6)))
                     for d, p, h in zip(deg, pitch[j], plunge[j])]
        print(f"     (M = {M:g}: {time.perf_counter() - t0:.1f} s)")
    for j, k in enumerate(KS):
        ax[0, j].set_title(f"k = {k:g}")
        ax[1, j].set_xlabel("inter-blade phase angle sigma (deg)")
        for a in ax[:, j]:
            a.axhline(0.0, color="k", lw=0.5)
            a.grid(alpha=0.3)
    ax[0, 0].set_ylabel("pitch damping -Im C_Malpha")
    ax[1, 0].set_ylabel("plunge damping -Im C_Lh")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle(f"Flat-plate cascade s/c = {GAP_CHORD:g}, stagger {STAGGER_DEG:g} deg: damping against phase angle "
                 "(dotted: acoustic resonances)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "damping.png", dpi=120)
    plt.close(fig)
    _write_csv(out / "damping.csv", rows)


def section_table(mach, sigma, k, gap_chord=GAP_CHORD, stagger=np.radians(STAGGER_DEG), pitch_axis=-0.2,
                  n_panels=200):
    """GAF table of the cascade section, q = [h/b, alpha], semichord reference, paper sign convention.

    The generalized forces per unit span conjugate to h/b and alpha are L b and M, so
    :math:`A = -[[2 C_{Lh}, 2 C_{L\\alpha}], [4 C_{Mh}, 4 C_{M\\alpha}]]` (c = 2b, b = 1).
    """
    C = CompressibleCascade(gap_chord, stagger, mach, n_panels=n_panels).coefficients(k, [sigma], pitch_axis)[:, 0]
    A = -C * np.array([[2.0, 2.0], [4.0, 4.0]])
    return rfa.GAFTable(k, A, reference_length=1.0, labels=["h/b", "alpha"],
                        meta={"source": "compressible flat-plate cascade", "mach": mach, "sigma": sigma,
                              "gap_chord": gap_chord, "stagger": float(stagger)})


def part_poles(out, *, max_states=8, tol=1e-3, mach=0.5, k_max=2.0, n_k=24):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stagger = np.radians(STAGGER_DEG)
    # near resonance: the phase angle whose duct mode 0 cuts on at k = 0.4 k_max (Eq. 6 inverted
    # on a fine grid), the reference: sigma = pi - 0.3, where nothing cuts on below k_max
    grid = np.linspace(0.05, np.pi, 20000)
    kc = cut_on_frequency(grid, 0, GAP_CHORD, stagger, mach)
    sig_res = float(grid[np.argmin(np.abs(kc - 0.4 * k_max))])
    k_cut = float(cut_on_frequency(sig_res, 0, GAP_CHORD, stagger, mach))
    # reference: the phase angle whose first cut-on is the highest (nothing cuts on below k_max)
    both = np.linspace(-np.pi, np.pi, 40001)
    first = np.min([cut_on_frequency(both, m, GAP_CHORD, stagger, mach) for m in range(-3, 4)], axis=0)
    sig_ref = float(both[np.argmax(first)])
    first_ref = float(first.max())
    if first_ref <= k_max:
        raise ValueError(f"no phase angle of this cascade is free of cut-on up to k_max = {k_max}")
    k = np.linspace(0.0, k_max, n_k)
    tables = {"near resonance": section_table(mach, sig_res, k), "reference": section_table(mach, sig_ref, k),
              "M = 0": section_table(0.0, sig_res, k)}
    print(f"\nPole selection, cascade section s/c = {GAP_CHORD}, stagger {STAGGER_DEG} deg, M = {mach}, "
          f"{n_k} k in [0, {k_max}]")
    print(f"  near resonance: sigma = {np.degrees(sig_res):.2f} deg, duct mode 0 cuts on at k = {k_cut:.4f}")
    print(f"  reference:      sigma = {np.degrees(sig_ref):.2f} deg, first cut-on at k = {first_ref:.3f} > k_max")
    print(f"  M = 0:          sigma = {np.degrees(sig_res):.2f} deg, incompressible (no duct mode cuts on)")
    rows = []
    fig, ax = plt.subplots(1, len(tables), figsize=(5.5 * len(tables), 4), sharey=True)
    for ia, (tname, tab) in enumerate(tables.items()):
        for name, form in rfa.formulations(available=True).items():
            t0 = time.perf_counter()
            try:
                sel = rfa.select_poles(tab, name, max_states=max_states, tol=tol, stop_at_tol=False)
            except Exception as exc:  # a formulation that cannot fit this table is reported, not hidden
                print(f"  {tname:15s} {form.title:28s} failed: {type(exc).__name__}: {exc}")
                rows.append(dict(table=tname, formulation=name, n_states="", J="", max_rel_err="", converged="",
                                 fit_s="", note=f"{type(exc).__name__}: {exc}"))
                continue
            dt = time.perf_counter() - t0
            pts = sel.points
            ax[ia].semilogy([p.n_states for p in pts], [p.J for p in pts], "o-", label=form.title)
            chosen = None if sel.model is None else sel.model.n_states
            best = min(pts, key=lambda p: p.J)
            print(f"  {tname:15s} {form.title:28s} states {[p.n_states for p in pts]}  J {', '.join(f'{p.J:.1e}' for p in pts)}"
                  f"  best J {best.J:.2e} (max rel. err. {best.max_relative_error:.1%})  chosen {chosen}  {dt:.1f} s")
            rows += [dict(table=tname, formulation=name, n_states=p.n_states, J=p.J, max_rel_err=p.max_relative_error,
                          converged=p.converged, fit_s=p.time, note="") for p in pts]
        ax[ia].axhline(tol, color="k", lw=0.6, ls="--")
        ax[ia].set_title(f"{tname} (sigma = {np.degrees(tab.meta['sigma']):.1f} deg)")
        ax[ia].set_xlabel("auxiliary states")
        ax[ia].grid(alpha=0.3)
    ax[0].set_ylabel("J (Appendix A)")
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "poles.png", dpi=120)
    plt.close(fig)
    _write_csv(out / "poles.csv", rows)


def part_bench(out, *, repeats=3):
    nb = 22
    sigma = 2 * np.pi * np.arange(nb) / nb
    k = np.concatenate([[0.0], np.geomspace(0.02, 2.3, 15)])
    geometry = (1.3, np.radians(45.0))

    def timed(make, runs):
        best = None
        for _ in range(runs):
            w, c = time.perf_counter(), time.process_time()
            make().coefficients(k, sigma)
            w, c = time.perf_counter() - w, time.process_time() - c
            best = (w, c) if best is None or c < best[1] else best
        return best

    def exact():
        cas = CompressibleCascade(*geometry, 0.5)
        cas._series = cas._coarse._series = False  # every duct mode summed for each k
        return cas

    print(f"\nTable of {k.size} k x {sigma.size} sigma, s/c = {geometry[0]}, stagger 45 deg, 200 panels "
          f"(Richardson with 100), one BLAS thread, best of {repeats} runs by CPU time (exact sums: 1 run)")
    rows = []
    for name, make, runs in [("compressible M = 0.5", lambda: CompressibleCascade(*geometry, 0.5), repeats),
                             ("incompressible lattice", lambda: FlatPlateCascade(*geometry), repeats),
                             ("compressible, exact mode sums", exact, 1)]:
        w, c = timed(make, runs)
        rows.append(dict(table=name, wall_s=w, cpu_s=c, runs=runs))
    base = rows[0]["cpu_s"]
    for r in rows:
        print(f"  {r['table']:32s} wall {r['wall_s']:7.2f} s   CPU {r['cpu_s']:7.2f} s   CPU / compressible {r['cpu_s'] / base:5.2f}")
    _write_csv(out / "bench.csv", rows)


def _write_csv(path, rows):
    if not rows:
        return
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="compressible_cascade_out", help="output folder")
    p.add_argument("--part", choices=("damping", "poles", "bench", "all"), default="all")
    p.add_argument("--max-states", type=int, default=8, help="largest model of the pole selection")
    p.add_argument("--tol", type=float, default=1e-3, help="target J of the pole selection")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with threadpool_limits(1):
        if args.part in ("damping", "all"):
            part_damping(out)
        if args.part in ("poles", "all"):
            part_poles(out, max_states=args.max_states, tol=args.tol)
        if args.part in ("bench", "all"):
            part_bench(out)
    print(f"\nwrote {out}/")


if __name__ == "__main__":
    main()
