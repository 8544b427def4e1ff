"""Task functions for tests/test_parallel.py, importable by Dask worker processes.

Each execution leaves a marker file ``<marker_dir>/<tag>-<uuid>.run`` so the tests count
how many times every task really ran, across processes and restarts.

Run as a script it is a small study to be killed or interrupted on purpose::

    python tests/_parallel_tasks.py OUT_DIR MARKER_DIR N_TASKS SLEEP SCHEDULER [GATE]

(``square`` tasks; with GATE, ``gated_square`` tasks held by the file GATE.)
"""

import os
import sys
import time
import uuid
from pathlib import Path

import numpy as np


def _mark(marker_dir, tag):
    if marker_dir is not None:
        Path(marker_dir, f"{tag}-{uuid.uuid4().hex}.run").touch()


def count_runs(marker_dir, tag):
    """Number of executions recorded for ``tag``."""
    return len(list(Path(marker_dir).glob(f"{tag}-*.run")))


def random_system(seed, n, marker_dir=None, sleep=0.0):
    """Seeded random matrix and derived quantities: real/complex arrays, scalars, strings, tuples."""
    _mark(marker_dir, f"seed{seed}")
    time.sleep(sleep)
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    eig = np.linalg.eigvals(A)
    return {
        "A": A,
        "eig": eig[np.lexsort((eig.imag, eig.real))],
        "trace": float(np.trace(A)),
        "spectral_abscissa": float(eig.real.max()),
        "n": n,
        "label": f"seed {seed}",
        "shape": A.shape,
        "finite": bool(np.isfinite(A).all()),
        "first": complex(eig[0]),
        "missing": np.nan,
    }


def square(x, marker_dir=None, sleep=0.0):
    """x**2, slowly if asked."""
    _mark(marker_dir, f"x{x}")
    time.sleep(sleep)
    return x * x


def gated_square(x, marker_dir, gate, free=2):
    """x**2; the tasks with x >= ``free`` first wait while the file ``gate`` exists (at most 120 s)."""
    _mark(marker_dir, f"x{x}")
    deadline = time.monotonic() + 120
    while x >= free and Path(gate).exists():
        if time.monotonic() > deadline:
            raise TimeoutError(f"the gate {gate} was not opened in 120 s")
        time.sleep(0.02)
    return x * x


def fail_on(x, bad, marker_dir=None):
    """x + 1, except ValueError when x == bad."""
    _mark(marker_dir, f"x{x}")
    if x == bad:
        raise ValueError(f"x = {x} is the bad input")
    return x + 1


def flaky(x, marker_dir):
    """Raise on the first execution for this x, succeed afterwards (for retries)."""
    first = count_runs(marker_dir, f"x{x}") == 0
    _mark(marker_dir, f"x{x}")
    if first:
        raise RuntimeError(f"transient failure for x = {x}")
    return -x


def unstorable(x):
    """Return a value the runner cannot store."""
    return {"value": object()}


def with_table(table, scale, marker_dir=None):
    """Use a shared argument (an array) sent once to each worker."""
    _mark(marker_dir, f"scale{scale}")
    return {"sum": float(np.sum(table) * scale)}


def grid_point(phase, n_poles, restart, speed, fail_at=None):
    """Stand-in for a fit + flutter solve: closed-form 'error' and a small vector per point."""
    if fail_at is not None and (phase, n_poles, restart) == tuple(fail_at):
        raise RuntimeError(f"fit did not converge for phase {phase}, {n_poles} poles, restart {restart}")
    return {
        "error": (restart - 1) ** 2 + n_poles + 10 * phase + speed,
        "roots": np.array([speed + 1j * n_poles, speed - 1j * n_poles]),
        "method": "stand-in",
    }


def study_tasks(n_tasks):
    return {f"t{i:02d}": dict(x=i) for i in range(n_tasks)}


def main(argv):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _parallel_tasks  # the importable module, not __main__, so workers can load the function
    from flutter.parallel import run_tasks

    out_dir, marker_dir, n_tasks, sleep, scheduler, *gate = argv
    scheduler = None if scheduler == "dask" else scheduler
    if gate:
        func, shared = _parallel_tasks.gated_square, dict(marker_dir=marker_dir, gate=gate[0])
    else:
        func, shared = _parallel_tasks.square, dict(marker_dir=marker_dir, sleep=float(sleep))
    run_tasks(func, study_tasks(int(n_tasks)), out_dir, shared=shared, scheduler=scheduler,
              n_workers=2 if scheduler is None else None, progress=False)
    print("finished", os.getpid())


if __name__ == "__main__":
    import faulthandler
    import signal

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # a test that finds the study hanging asks where
    from flutter.cli import run_interruptible

    sys.exit(run_interruptible("_parallel_tasks.py", main, sys.argv[1:]))
