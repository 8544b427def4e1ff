"""Ctrl-C during a CasADi/IPOPT fit stops it at once with KeyboardInterrupt (rfa._ipopt)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from rfa import _ipopt

ROOT = Path(__file__).resolve().parents[1]

# fits that keep IPOPT busy for minutes: a 4-mode noisy table with 12 poles, restarted forever
_CHILD = textwrap.dedent("""
    import itertools, signal, sys
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as in an interactive run (a job started in
                                                              # the background of a shell ignores SIGINT)
    import numpy as np
    import rfa
    rng = np.random.default_rng(0)
    k = np.r_[0.0, np.geomspace(0.01, 3.0, 60)]
    s = 1j * k[:, None, None]
    m = 4
    A = rng.normal(size=(m, m)) + s * rng.normal(size=(m, m)) + sum(
        s / (s + b) * rng.normal(size=(m, m)) for b in (0.05, 0.2, 0.7, 2.0))
    A = A + 0.05 * (rng.normal(size=A.shape) + 1j * rng.normal(size=A.shape))
    tab = rfa.GAFTable(k, A, 1.0)
    print("fitting", flush=True)
    for seed in itertools.count():
        rfa.fit_minimum_state(tab, 12, restarts=3, seed=seed, tol=1e-30, max_iter=100000)
    print("result", flush=True)
""")


def _interrupted_child(delay):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-u", "-c", _CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "fitting"
        time.sleep(delay)  # the solver is built, starts and IPOPT runs
        assert proc.poll() is None, "the fit ended before it was interrupted"
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        return proc.returncode, out, err, time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_sigint_inside_ipopt_raises_keyboard_interrupt():
    for delay in (2.0, 4.0, 7.0):
        code, out, err, elapsed = _interrupted_child(delay)
        assert code in (-signal.SIGINT, 130), (code, err[-2000:])
        assert err.rstrip().endswith("KeyboardInterrupt"), err[-2000:]
        assert "result" not in out
        assert elapsed < 5.0, f"the fit took {elapsed:.1f} s to stop"
        if "KeyboardInterruptException" in out + err:  # CasADi's warning: the signal landed inside IPOPT
            return
    pytest.fail("the signal never landed inside IPOPT (CasADi printed no KeyboardInterruptException warning)")


def test_interruptible_reraises_what_the_handler_raised_and_restores_it(default_sigint):
    with pytest.raises(KeyboardInterrupt):
        with _ipopt.interruptible():
            try:  # what CasADi does: the handler raises inside its loop and the exception is swallowed
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_interruptible_raises_the_interrupt_that_cpp_code_wrapped(default_sigint):
    """CasADi turns a KeyboardInterrupt raised in a Python callback while it builds a solver into a RuntimeError
    (seen: Ctrl-C of flutter study during an ms-complex fit's nlpsol, reported as a failed case with exit 1)."""
    with pytest.raises(KeyboardInterrupt) as exc:
        with _ipopt.interruptible():
            try:
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                raise RuntimeError("Error in Call::ad_reverse for 'minimum_state_f': KeyboardInterrupt") from None
    assert isinstance(exc.value.__cause__, RuntimeError)
    with pytest.raises(RuntimeError, match="not an interrupt"):  # other errors pass through
        with _ipopt.interruptible():
            raise RuntimeError("not an interrupt")


def test_callback_nlp_builds_its_solver_interruptibly(default_sigint, monkeypatch):
    """A SIGINT while nlpsol builds the solver (CasADi calls the callbacks then) is a KeyboardInterrupt."""
    import casadi as ca

    def nlpsol(*args, **kwargs):  # what CasADi does with an interrupt in a callback while it builds
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            raise RuntimeError("Gradient generation failed: KeyboardInterrupt") from None

    monkeypatch.setattr(ca, "nlpsol", nlpsol)
    with pytest.raises(KeyboardInterrupt):
        _ipopt.callback_nlp("x", 1, lambda x, order: 0.0)


def test_interruptible_leaves_an_ignored_sigint_alone():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with _ipopt.interruptible():
            signal.raise_signal(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_interruptible_keeps_a_handler_that_does_not_raise():
    hits = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: hits.append(signum))
    try:
        with _ipopt.interruptible():
            signal.raise_signal(signal.SIGINT)
        assert hits == [signal.SIGINT]
    finally:
        signal.signal(signal.SIGINT, previous)


def test_callback_nlp_solves_with_python_derivatives_and_linear_constraints():
    """Rosenbrock with x0 + x1 <= 1.5: the constrained minimum lies on the line (KKT by hand)."""
    import numpy as np

    calls = [0, 0, 0]

    def oracle(x, order):
        calls[order] += 1
        a, b = x
        if order == 0:
            return (1 - a) ** 2 + 100 * (b - a * a) ** 2
        if order == 1:
            return np.array([-2 * (1 - a) - 400 * a * (b - a * a), 200 * (b - a * a)])
        return np.array([[2 - 400 * (b - 3 * a * a), -400 * a], [-400 * a, 200.0]])

    solver = _ipopt.callback_nlp("rosenbrock", 2, oracle, A=[[1.0, 1.0]], options={"ipopt.print_level": 0,
                                                                                  "ipopt.sb": "yes"})
    out, stats = _ipopt.solve(solver, x0=[-1.2, 1.0], lbg=-np.inf, ubg=1.5)
    x = np.asarray(out["x"]).ravel()
    assert stats["success"] and calls[2] > 0
    g = oracle(x, 1)
    assert x.sum() == pytest.approx(1.5, abs=1e-8)  # active constraint
    assert g[0] == pytest.approx(g[1], abs=1e-6)  # gradient parallel to (1, 1)
    out, stats = _ipopt.solve(solver, x0=[-1.2, 1.0], lbg=-np.inf, ubg=10.0)  # inactive: the unconstrained (1, 1)
    np.testing.assert_allclose(np.asarray(out["x"]).ravel(), [1.0, 1.0], atol=1e-8)
