"""Speed of the Newmark integrator on the 2-DOF typical section with a 4-pole minimum-state model.

One run, several integrators of the same response (1e5 steps by default), timings as
ratios to the exact discrete-time propagation:

* ``exact``: the matrix exponential of the first-order system over one step, one small
  mat-vec per step (the limit for a fixed-step method);
* ``newmark``: :func:`flutter.newmark`, linear path (one LU factorisation; the step is an
  affine map built from the factors);
* ``newmark (nonlinear path)``: the same run with a zero ``nonlinear`` force, so every
  step pays what a nonlinear run pays: the affine step, then Newton iterations on the
  m force values (two user calls per step here, as the first correction converges);
* ``solve_ivp RK45`` and ``solve_ivp Radau`` on the first-order form, with the
  tolerance tightened until their error is at most Newmark's (equal accuracy).

The response is forced, f(t) = [sin(W t), 0] on the plunge, from rest plus an initial
velocity on all coordinates, at 0.8 V_f: the steady forced response keeps the signal
alive over the whole record, so accuracy is measured over all of it. The harmonic force
is generated exactly by an exosystem appended to the first-order state, which makes
the reference exact (up to round-off) at every step.

Run ``python studies/time_benchmark.py --out DIR [--steps N]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

import flutter
import rfa
from flutter.cases import typical_section

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the studies' shared helpers
from _timing import best_time  # noqa: E402

V_FLUTTER = 2.1839


def setup(n_poles=4, fraction=0.8, steps_per_period=60):
    """Case, model, speed, time step and forcing frequency of the benchmark."""
    case = typical_section()
    table = case.gaf(np.linspace(0.0, 2.0, 41))
    model = rfa.fit_minimum_state(table, n_poles)
    V = fraction * V_FLUTTER
    dt = flutter.time_step(case.system, steps_per_period, model=model, velocity=V)
    lam = np.linalg.eigvals(flutter.augmented_system(case.system, model, V).first_order())
    w = np.sort(np.abs(lam.imag[np.abs(lam.imag) > 1e-9]))
    W = 0.5 * (w[0] + w[-1])  # between the two aeroelastic modes
    return case, model, V, dt, W


def exact_propagation(A, B, y0, W, dt, n_steps):
    """y(t_n) for ydot = A y + B [sin W t, 0...], via an exosystem and expm(dt): (nt, N) array."""
    N, m = A.shape[0], B.shape[1]
    Aa = np.zeros((N + 2, N + 2))
    Aa[:N, :N] = A
    Aa[:N, N] = B[:, 0]  # force = first exosystem state s = sin(W t)
    Aa[N, N + 1], Aa[N + 1, N] = W, -W  # d/dt [s, c] = [W c, -W s]
    Phi = sla.expm(Aa * dt)
    Y = np.empty((n_steps + 1, N + 2))
    Y[0] = np.concatenate([y0, [0.0, 1.0]])
    for n in range(n_steps):
        np.dot(Phi, Y[n], out=Y[n + 1])
    return Y[:, :N]


def error(Y, ref, m):
    """Largest error on q over the record, relative to the largest |q|."""
    return float(np.abs(Y[:, :m] - ref[:, :m]).max() / np.abs(ref[:, :m]).max())


def timed(fn, repeat=1):
    """Smallest wall time of ``repeat`` calls and the last result."""
    wall, _, out = best_time(fn, repeat)
    return wall, out


def run(n_steps=100_000, n_poles=4, newton_path=True, log=print):
    case, model, V, dt, W = setup(n_poles)
    aug = flutter.augmented_system(case.system, model, V)
    A, B = aug.first_order(), aug.input_matrix()
    m = case.system.n_modes
    v0 = flutter.initial_velocity(case.system)
    y0 = np.concatenate([np.zeros(m), v0, np.zeros(aug.n_states)])
    t = dt * np.arange(n_steps + 1)
    F = np.zeros((n_steps + 1, m))
    F[:, 0] = np.sin(W * t)
    log(f"typical section, {n_poles}-pole MS model ({aug.n_states} states), V = {V:.4f}, dt = {dt:.5g}, "
        f"{n_steps} steps, force sin({W:.4f} t) on h/b")

    rows = []
    t_exact, ref = timed(lambda: exact_propagation(A, B, y0, W, dt, n_steps), repeat=2)
    rows.append(dict(method="exact (expm, mat-vec per step)", seconds=t_exact, error=0.0, nfev=n_steps))

    def nm():
        out = flutter.newmark(case.system, model, V, dt, n_steps, v0=v0, force=F)
        return np.hstack([out.q, out.qdot, out.z])

    t_nm, Y = timed(nm, repeat=2)
    e_nm = error(Y, ref, m)
    rows.append(dict(method="newmark (linear path)", seconds=t_nm, error=e_nm, nfev=n_steps))
    if newton_path:
        def nm_newton():
            out = flutter.newmark(case.system, model, V, dt, n_steps, v0=v0, force=F,
                                  nonlinear=lambda q, v: np.zeros(m))
            return np.hstack([out.q, out.qdot, out.z])

        t_nn, Yn = timed(nm_newton)
        rows.append(dict(method="newmark (nonlinear path, zero force)", seconds=t_nn, error=error(Yn, ref, m),
                         nfev=2 * n_steps))

    def rhs(tt, y):
        return A @ y + B[:, 0] * np.sin(W * tt)

    for name in ("RK45", "Radau"):
        kw = dict(jac=A) if name == "Radau" else {}
        for rtol in np.logspace(-2, -12, 21):  # loosest tolerance at Newmark's accuracy
            t_ivp, sol = timed(lambda: solve_ivp(rhs, (0.0, t[-1]), y0, method=name, t_eval=t, rtol=rtol,
                                                 atol=rtol * np.abs(y0).max(), **kw))
            e = error(sol.y.T, ref, m) if sol.success else np.inf
            log(f"  solve_ivp {name} rtol={rtol:.0e}: error {e:.2e}, {t_ivp:.2f} s, nfev {sol.nfev}")
            if e <= e_nm:
                break
        rows.append(dict(method=f"solve_ivp {name} (rtol {rtol:.0e})", seconds=t_ivp, error=e, nfev=int(sol.nfev)))
    for r in rows:
        r["ratio_to_exact"] = r["seconds"] / t_exact
    return rows


def format_table(rows):
    lines = [f"{'method':<44} {'time (s)':>9} {'/ exact':>8} {'error on q':>11} {'f evals':>9}", "-" * 85]
    for r in rows:
        lines.append(f"{r['method']:<44} {r['seconds']:9.3f} {r['ratio_to_exact']:8.2f} {r['error']:11.2e} {r['nfev']:9d}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="time_benchmark_out", help="output folder (created)")
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--no-newton-path", action="store_true", help="skip the nonlinear-path timing")
    args = ap.parse_args(argv)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    rows = run(args.steps, newton_path=not args.no_newton_path)
    text = format_table(rows)
    print(text)
    (outdir / "benchmark.txt").write_text(text + "\n")
    (outdir / "benchmark.json").write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
