r"""Calling CasADi's IPOPT so that Ctrl-C stops the fit.

CasADi polls Python's signal handlers while IPOPT iterates: a SIGINT then raises
``KeyboardInterrupt`` inside CasADi's C++ code, which catches it, prints a warning and ends
the solve with a status (``User_Requested_Stop`` or ``NonIpopt_Exception_Thrown``, depending
on where IPOPT was). The solver returns normally and the caller would go on with the next
start, or return the interrupted iterate as a result. :func:`solve` is the one way rfa calls
an IPOPT solver: it records the interrupt while the solver runs and raises it again as soon as
the solver returns, so a fit stops at once with ``KeyboardInterrupt`` (the command line turns
it into exit status 130). Building a solver calls the Python callbacks too (CasADi derives the
gradient through them); an interrupt there comes out of CasADi as a ``RuntimeError`` that
ends in "KeyboardInterrupt" (a Ctrl-C of the main job was reported as a failed case, exit 1):
:func:`callback_nlp` builds under :func:`interruptible`, which raises the interrupt instead.
"""

from __future__ import annotations

import contextlib
import signal
import threading

import numpy as np

__all__ = ["interruptible", "solve", "callback_nlp"]


@contextlib.contextmanager
def interruptible():
    """Re-raise, on exit, an interrupt that C++ code (CasADi) caught and swallowed inside the block.

    While the block runs, SIGINT goes through a handler that calls the previous Python handler
    (``signal.default_int_handler`` raises ``KeyboardInterrupt``) and keeps the exception it
    raised; after the block that exception is raised again, also in place of an error the block
    raised after it (C++ code that wrapped the interrupt into its own). Previous handlers that do not raise
    (a handler asking for a graceful stop) keep their meaning. Outside the main thread, or when
    SIGINT is ignored or left to the operating system, nothing is installed (the signal does not
    reach Python code there).

    Examples
    --------
    >>> with interruptible():
    ...     x = 1 + 1
    >>> x
    2
    """
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or not callable(previous):
        yield
        return
    caught = []

    def handler(signum, frame):
        try:
            previous(signum, frame)
        except BaseException as exc:  # noqa: B036 -- whatever the previous handler raised is the interrupt
            caught.append(exc)
            raise

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    except Exception as exc:
        if caught:  # the interrupt, wrapped by the C++ code it went through (CasADi: RuntimeError)
            raise caught[0] from exc
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise caught[0]


def solve(solver, **arguments):
    """``solver(**arguments)`` and ``solver.stats()`` under :func:`interruptible`.

    Parameters
    ----------
    solver : casadi.Function
        An ``nlpsol`` solver.
    **arguments
        x0, lbx, ubx, lbg, ubg, p, ... as for the solver.

    Returns
    -------
    out : dict
        The solver's outputs (x, f, g, lam_x, ...).
    stats : dict
        ``solver.stats()`` of this call (return_status, success, iter_count, ...).

    Raises
    ------
    KeyboardInterrupt
        If SIGINT arrived while IPOPT ran (CasADi's own handling only ends the solve).
    """
    with interruptible():
        out = solver(**arguments)
        stats = solver.stats()
    return out, stats


# ---------------------------------------------------------------------- NLPs on Python derivatives
def _callback_classes():
    import casadi as ca

    class Level(ca.Callback):
        """f (level 0), its gradient row (level 1) or its Hessian (level 2) from an oracle, via buffers.

        Level l takes the inputs CasADi gives a Jacobian of level l - 1: x, then the nominal
        outputs of the lower levels; only x is read.
        """

        def __init__(self, name, oracle, n, level=0):
            ca.Callback.__init__(self)
            self.oracle, self.n, self.level = oracle, n, level
            self.child = None
            self.construct(name, {})

        def get_n_in(self):
            return 1 + self.level

        def get_n_out(self):
            return 2 if self.level == 2 else 1

        def get_sparsity_in(self, i):
            return [ca.Sparsity.dense(self.n, 1), ca.Sparsity.dense(1, 1), ca.Sparsity.dense(1, self.n)][i]

        def get_sparsity_out(self, i):
            if self.level == 0:
                return ca.Sparsity.dense(1, 1)
            if self.level == 1:
                return ca.Sparsity.dense(1, self.n)
            return ca.Sparsity.dense(self.n, self.n) if i == 0 else ca.Sparsity(self.n, 1)

        def has_eval_buffer(self):
            return True

        def eval_buffer(self, arg, res):
            x = np.frombuffer(arg[0], dtype=float)
            out = np.frombuffer(res[0], dtype=float)
            out[:] = np.ravel(self.oracle(x, self.level))  # the Hessian is symmetric: either order
            return 0

        def has_jacobian(self):
            return self.level < 2

        def get_jacobian(self, name, inames, onames, opts):
            self.child = Level(name, self.oracle, self.n, self.level + 1)
            return self.child

    class LagrangianHessian(ca.Callback):
        """IPOPT's Hessian of the Lagrangian, upper triangle, for linear constraints: lam_f times the oracle's."""

        def __init__(self, name, oracle, n, n_g):
            ca.Callback.__init__(self)
            self.oracle, self.n, self.n_g = oracle, n, n_g
            self.lower = np.tril_indices(n)  # row-major lower = column-major upper of a symmetric matrix
            self.construct(name, {})

        def get_n_in(self):
            return 4

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return [ca.Sparsity.dense(self.n, 1), ca.Sparsity.dense(0, 1), ca.Sparsity.dense(1, 1),
                    ca.Sparsity.dense(self.n_g, 1)][i]

        def get_sparsity_out(self, i):
            return ca.Sparsity.upper(self.n)

        def has_eval_buffer(self):
            return True

        def eval_buffer(self, arg, res):
            x = np.frombuffer(arg[0], dtype=float)
            lam_f = float(np.frombuffer(arg[2], dtype=float)[0]) if arg[2] is not None else 1.0
            np.frombuffer(res[0], dtype=float)[:] = lam_f * np.asarray(self.oracle(x, 2))[self.lower]
            return 0

    class Monitor(ca.Callback):
        """IPOPT's intermediate callback: ``monitor(f)`` once per iteration, a true value stops the solve."""

        def __init__(self, name, monitor, n, n_g):
            ca.Callback.__init__(self)
            self.monitor, self.n, self.n_g = monitor, n, n_g
            self.construct(name, {})

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "ret"

        def get_sparsity_in(self, i):
            size = {"x": self.n, "lam_x": self.n, "f": 1, "g": self.n_g, "lam_g": self.n_g}.get(ca.nlpsol_out(i))
            return ca.Sparsity(0, 0) if size is None else ca.Sparsity.dense(size, 1)

        def eval(self, arg):
            return [1 if self.monitor(float(arg[ca.nlpsol_out().index("f")])) else 0]

    return Level, LagrangianHessian, Monitor


def callback_nlp(name, n, oracle, A=None, options=None, monitor=None):
    r"""An IPOPT solver of :math:`\min f(x)` s.t. linear constraints :math:`A x \in [lbg, ubg]`, bounds on x.

    f, its gradient and its exact Hessian come from Python (``oracle``) through CasADi
    callbacks that read and write CasADi's buffers directly (converting a dense 200 x 200
    Hessian to a CasADi matrix element by element costs more than computing it), and the
    Hessian of the Lagrangian is given to IPOPT directly (letting CasADi derive it from the
    callbacks took 1.4 s per solver with 208 unknowns).

    Parameters
    ----------
    name : str
    n : int
        Number of unknowns.
    oracle : callable
        ``oracle(x, order)`` with x (n,): order 0 the cost (float), 1 the gradient (n,),
        2 the Hessian (n, n). IPOPT asks for the three at the same x in turn: cache.
    A : ndarray, shape (n_g, n), optional
        Linear constraint matrix (the constraints add nothing to the Hessian).
    options : dict, optional
        Options of ``casadi.nlpsol`` (``ipopt.*`` keys included).
    monitor : callable, optional
        ``monitor(f)``, called by IPOPT once per iteration (iteration 0 included) with the
        objective; a true value stops the solve (status ``User_Requested_Stop``: the monitor
        has to remember that it asked, a Ctrl-C ends with that status too).

    Returns
    -------
    solver
        Callable like an ``nlpsol`` (call it through :func:`solve`); it keeps the callbacks alive.
    """
    import casadi as ca

    Level, LagrangianHessian, Monitor = _callback_classes()
    f = Level(f"{name}_f", oracle, n)
    A = np.zeros((0, n)) if A is None else np.asarray(A, dtype=float).reshape(-1, n)
    hess = LagrangianHessian(f"{name}_hess", oracle, n, A.shape[0])
    x = ca.MX.sym("x", n)
    g = ca.mtimes(ca.sparsify(ca.DM(A)), x) if A.shape[0] else ca.MX.zeros(0, 1)
    extra = {}
    if monitor is not None:
        extra["iteration_callback"] = Monitor(f"{name}_monitor", monitor, n, A.shape[0])
    with interruptible():  # building runs the callbacks (the gradient is derived through them)
        solver = ca.nlpsol(name, "ipopt", {"x": x, "f": f(x), "g": g},
                           {"print_time": False, "hess_lag": hess, **extra, **(options or {})})
    return _Solver(solver, (f, hess, *extra.values()))


class _Solver:
    """An nlpsol and the callbacks it calls (CasADi holds them by reference only)."""

    def __init__(self, solver, callback):
        self.solver, self.callback = solver, callback

    def __call__(self, **arguments):
        return self.solver(**arguments)

    def stats(self):
        return self.solver.stats()
