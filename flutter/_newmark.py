r"""Newmark integration of the augmented aeroelastic system (paper Eq. 56).

The unknowns are the generalized coordinates q (m of them, with mass) and the
auxiliary aerodynamic states z (n_s of them, without mass). The matrices come from
:func:`flutter.augmented_system` only; this module adds the time scheme.

Scheme
------
Write Eq. 56 as :math:`K_x x + C_x \dot x + M_x \ddot x = [f + g(q, \dot q);\, 0]` for
x = [q; z], with the z block of :math:`M_x` zero. The q rows are second order and use
Newmark's updates with parameters (beta, gamma)

.. math::
    q_{n+1} = q_n + \Delta t\, v_n + \Delta t^2 \big[(\tfrac12 - \beta) a_n + \beta a_{n+1}\big], \qquad
    v_{n+1} = v_n + \Delta t \big[(1 - \gamma) a_n + \gamma a_{n+1}\big].

The z rows, :math:`\dot z = R_a z + E \dot q`, are first order. They are advanced by the
same gamma rule applied one derivative lower,

.. math:: z_{n+1} = z_n + \Delta t \big[(1 - \gamma) \dot z_n + \gamma \dot z_{n+1}\big],

so z never needs an acceleration (a massless coordinate has none: applying the
displacement update to z would add a spurious, undamped root at -1). Both sets of
equations are enforced at :math:`t_{n+1}` in one implicit solve for :math:`x_{n+1}`.

Accuracy and stability. With gamma = 1/2 the local error is :math:`O(\Delta t^3)` on q, v
and z, so the scheme is second order in dt for every unknown; gamma != 1/2 makes it first
order. For beta = 1/4, gamma = 1/2 (average acceleration, the default) the q update
reduces to :math:`q_{n+1} - q_n = \tfrac{\Delta t}{2}(v_n + v_{n+1})`, so the whole scheme
is the trapezoidal rule on the first-order form y = [q, qdot, z] of
:meth:`AugmentedSystem.first_order`: its one-step map is the Cayley transform
:math:`(I - \tfrac{\Delta t}{2}\mathcal A)^{-1}(I + \tfrac{\Delta t}{2}\mathcal A)`.
It is A-stable and conserves the energy of an undamped structure exactly. Its error
on a mode p = i omega (1 + i a) follows from :math:`z = e^{\tilde p\Delta t} =
(1 + p\Delta t/2)/(1 - p\Delta t/2)`: :math:`\tilde\omega \approx \omega(1 - (\omega\Delta t)^2/12)`
and :math:`\tilde a \approx a (1 - (\omega\Delta t)^2/6)`, i.e. -0.09 % in frequency and
-0.18 % in damping at 60 steps per period, and no amplitude error on undamped modes.

Implementation. Eliminating :math:`a_{n+1}, v_{n+1}, \dot z_{n+1}` leaves
:math:`K_\text{eff} x_{n+1} = f_{n+1} + h_n` with
:math:`K_\text{eff} = K_x + C_x \operatorname{diag}(\tfrac{\gamma}{\beta\Delta t} I_m,
\tfrac{1}{\gamma\Delta t} I_{n_s}) + \tfrac{1}{\beta \Delta t^2} M_x`, factorised once
(``scipy.linalg.lu_factor``). The step is then a fixed affine map of the state
s_n = [q, v, a, z, zdot] and of the generalized force at :math:`t_{n+1}`,
:math:`s_{n+1} = T s_n + G (f_{n+1} + g_{n+1})`; T and G are built once by applying
the step (one solve with the factors) to the columns of the identity, after which a
linear step costs one small mat-vec. A nonlinear force g(q, qdot) is found by Newton
iterations in each step on its m values alone: with :math:`q = q^\text{lin} + G_q g` and
:math:`\dot q = \dot q^\text{lin} + G_v g`, solve :math:`g = g(q, \dot q)` with the matrix
:math:`I - J_q G_q - J_v G_v` (J the user's Jacobians), the Schur complement of
:math:`K_\text{eff} - J` on all unknowns, so the iterates are those of Newton on the full
system. That small matrix is refactorised only when the Jacobian has changed (a
piecewise-linear free-play only when the gap is entered or left). Without a Jacobian
the iteration is the chord method on the linear factors.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from rfa.checks import integer, positive

from ._augmented import augmented_system
from ._results import DictMixin

__all__ = [
    "NewmarkResult",
    "NewtonConvergenceError",
    "newmark",
    "time_step",
    "initial_velocity",
]

log = logging.getLogger(__name__)

#: The (dimensionless) Newton matrix I - J_q G_q - J_v G_v is refactorised when it moved
#: by more than this. It only changes the cost: the converged step always satisfies
#: the full nonlinear residual.
_REFACTOR_RTOL = 1e-10


class NewtonConvergenceError(RuntimeError):
    """Newton iterations of a Newmark step did not converge.

    Attributes
    ----------
    step : int
        The step k that failed, the one advancing t_{k-1} -> t_k (k = 1 .. n_steps).
    time : float
        t_k.
    residual : float
        Relative residual after the last iteration.
    """

    def __init__(self, message, step, time, residual):
        super().__init__(message)
        self.step, self.time, self.residual = step, time, residual


@dataclass(frozen=True)
class NewmarkResult(DictMixin):
    """Time response of the augmented system.

    Attributes
    ----------
    t : ndarray, shape (nt,)
        Times t_n = n dt, nt = n_steps + 1.
    q, qdot, qddot : ndarray, shape (nt, m)
        Generalized coordinates, velocities and accelerations (complex for a complex
        system or complex initial conditions).
    z, zdot : ndarray, shape (nt, n_s)
        Auxiliary aerodynamic states and their rates.
    velocity : float
        Flow speed V.
    dt, beta, gamma : float
        Time step and Newmark parameters.
    newton_iterations : ndarray of int, shape (n_steps,)
        Newton iterations used by each step (zeros for a linear run).
    n_factorizations : int
        LU factorisations of the effective matrix (1 for a linear run).
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    z: np.ndarray
    zdot: np.ndarray
    velocity: float
    dt: float
    beta: float
    gamma: float
    newton_iterations: np.ndarray = field(repr=False)
    n_factorizations: int = 1

    @property
    def n_steps(self):
        return self.t.size - 1

    def __repr__(self):
        return (f"NewmarkResult(n_steps={self.n_steps}, dt={self.dt:g}, V={self.velocity:g}, "
                f"m={self.q.shape[1]}, n_s={self.z.shape[1]}, factorizations={self.n_factorizations})")


def _vector(name, value, size, what):
    if value is None:
        return np.zeros(size)
    arr = np.asarray(value)
    if not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f"{name} must be numeric, got dtype {arr.dtype}")
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},) (one value per {what}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr.astype(complex if np.iscomplexobj(arr) else float)


def _forces(force, t, m):
    """External forces at every t_n, shape (nt, m), or None."""
    if force is None:
        return None
    if callable(force):
        F = np.empty((t.size, m), dtype=complex)
        for n, tn in enumerate(t):
            fn = np.asarray(force(tn))
            if fn.shape != (m,):
                raise ValueError(f"force(t) must return shape ({m},), got {fn.shape} at t = {tn:g}")
            F[n] = fn
        if not np.any(F.imag):
            F = F.real.copy()
    else:
        F = np.asarray(force)
        if F.shape != (t.size, m):
            raise ValueError(
                f"force must be a callable force(t) or an array of shape (n_steps + 1, m) = {(t.size, m)}, got {F.shape}"
            )
        F = F.astype(complex if np.iscomplexobj(F) else float)
    bad = ~np.all(np.isfinite(F), axis=1)
    if bad.any():
        n = int(np.argmax(bad))
        raise ValueError(f"force is not finite at step {n} (t = {t[n]:g})")
    return F


def _call_nonlinear(nonlinear, q, v, m, step, time):
    """Evaluate the user force; returns (g, J_q, J_v) with the Jacobians None if not given."""
    out = nonlinear(q, v)
    if isinstance(out, tuple):
        if len(out) != 3:
            raise ValueError("nonlinear(q, qdot) must return g or a tuple (g, dg_dq, dg_dqdot)")
        g, Jq, Jv = (np.asarray(x) for x in out)
        if Jq.shape != (m, m) or Jv.shape != (m, m):
            raise ValueError(
                f"nonlinear Jacobians must have shape ({m}, {m}), got {Jq.shape} and {Jv.shape}"
            )
    else:
        g, Jq, Jv = np.asarray(out), None, None
    if g.shape != (m,):
        raise ValueError(f"nonlinear(q, qdot) must return a force of shape ({m},), got {g.shape}")
    for name, x in (("force", g), ("Jacobian dg/dq", Jq), ("Jacobian dg/dqdot", Jv)):
        if x is not None and not np.all(np.isfinite(x)):
            raise ValueError(f"nonlinear {name} is not finite at step {step} (t = {time:g})")
    return g, Jq, Jv


def newmark(system, model, V, dt, n_steps, *, q0=None, v0=None, z0=None, force=None, nonlinear=None,
            beta=0.25, gamma=0.5, tol=1e-10, max_iter=30):
    r"""Integrate the augmented aeroelastic system (Eq. 56) with the Newmark scheme.

    Solves, for the generalized coordinates q and the auxiliary aerodynamic states z,

    .. math::
        M^* \ddot q + C^* \dot q + K^* q + q_d D z = f(t) + g(q, \dot q), \qquad
        \dot z = \tfrac{V}{c} R z + E \dot q,

    with the matrices of :func:`flutter.augmented_system` (Eq. 49-56).

    Parameters
    ----------
    system : flutter.AeroelasticSystem
    model : rfa.AeroModel
        Any fitted model (see :func:`rfa.as_model`): minimum state with real or complex
        poles, Roger, the matrix-Padé form, the peers' minimal realizations.
    V : float
        Flow speed, > 0.
    dt : float
        Time step, > 0 (see :func:`time_step`).
    n_steps : int
        Number of steps, >= 1.
    q0, v0 : array_like, shape (m,), optional
        Initial coordinates and velocities (default zero; see :func:`initial_velocity`).
    z0 : array_like, shape (n_s,), optional
        Initial aerodynamic states (default zero: the flow starts at rest).
    force : callable or array_like, optional
        External generalized force: ``force(t)`` -> shape (m,), or the values at every
        t_n as an array of shape (n_steps + 1, m).
    nonlinear : callable, optional
        ``nonlinear(q, qdot)`` returns a nonlinear generalized force g, shape (m,),
        acting like ``force`` (a friction damper returns ``-mu N tanh(qdot/eps)``), or the
        tuple ``(g, dg_dq, dg_dqdot)`` with the two (m, m) Jacobians for Newton's method.
    beta, gamma : float
        Newmark parameters. The default (1/4, 1/2), average acceleration, is
        unconditionally stable and second order; gamma != 1/2 is only first order.
    tol : float
        Newton tolerance on the residual, relative to the largest term of the balance.
    max_iter : int
        Newton iterations per step before :class:`NewtonConvergenceError`.

    Returns
    -------
    NewmarkResult
        ``t`` (nt,), ``q``, ``qdot``, ``qddot`` (nt, m), ``z``, ``zdot`` (nt, n_s).

    Raises
    ------
    ValueError
        Bad arguments, or a nonlinear force or Jacobian that is not finite (the
        message names the step and time).
    NewtonConvergenceError
        Newton iterations of a step did not converge (carries the step and time).

    Notes
    -----
    See the module documentation for the scheme: Newmark on q, the gamma rule on the
    massless z (so gamma = 1/2 gives second order for q and z alike), one LU
    factorisation of the effective matrix, the step as an affine map built from it
    (one mat-vec per linear step), Newton iterations on the nonlinear force with the
    small Newton matrix refactorised only when the Jacobian changes. The initial
    accelerations are those of the equations of motion at t = 0. ``n_factorizations``
    counts the effective-matrix factorisation plus the Newton-matrix ones.

    Examples
    --------
    >>> import numpy as np, flutter, rfa
    >>> system = flutter.AeroelasticSystem(np.eye(1), np.eye(1), reference_length=1.0, density=1.0)
    >>> still_air = rfa.RationalModel(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
    ...                               np.zeros((1, 0)), [], np.zeros((0, 1)), reference_length=1.0)
    >>> out = flutter.newmark(system, still_air, 1.0, dt=np.pi / 30, n_steps=60, v0=[1.0])
    >>> out.q.shape, round(float(out.q[15, 0]), 3)   # quarter period: sin(pi/2)
    ((61, 1), 1.0)
    """
    dt = positive("dt", dt)
    integer("n_steps", n_steps)
    n_steps = int(n_steps)
    beta = positive("beta", beta)
    gamma = positive("gamma", gamma)
    tol = positive("tol", tol)
    integer("max_iter", max_iter)
    if nonlinear is not None and not callable(nonlinear):
        raise ValueError(f"nonlinear must be a callable nonlinear(q, qdot), got {type(nonlinear).__name__}")

    aug = augmented_system(system, model, V)
    Kx, Cx, Mx = aug.second_order()
    m, ns = aug.n_modes, aug.n_states
    q0 = _vector("q0", q0, m, "generalized coordinate")
    v0 = _vector("v0", v0, m, "generalized coordinate")
    z0 = _vector("z0", z0, ns, "auxiliary aerodynamic state")
    t = dt * np.arange(n_steps + 1)
    F = _forces(force, t, m)

    dtype = np.result_type(Kx, Cx, Mx, q0, v0, z0, float, *(() if F is None else (F,)))
    c0, c1, cz = 1.0 / (beta * dt**2), gamma / (beta * dt), 1.0 / (gamma * dt)
    cvec = np.concatenate([np.full(m, c1), np.full(ns, cz)])
    Keff = (Kx + Cx * cvec[None, :] + c0 * Mx).astype(dtype)
    lu = sla.lu_factor(Keff, check_finite=False)

    # Initial accelerations from the equations of motion at t = 0.
    f0 = np.zeros(m, dtype) if F is None else F[0]
    g0 = 0.0
    if nonlinear is not None:
        g0 = _call_nonlinear(nonlinear, q0, v0, m, 0, 0.0)[0]
    a0 = np.linalg.solve(aug.M_star, f0 + g0 - aug.C_star @ v0 - aug.K_star @ q0 - aug.D_a @ z0)
    zd0 = aug.R_a @ z0 + aug.E @ v0

    def history(q, v, a, z, zd):
        """Predictors x~, v~ and the right-hand side h of K_eff x_{n+1} = f + g + h (columns allowed)."""
        q_t = q + dt * v + dt**2 * (0.5 - beta) * a
        v_t = v + dt * (1.0 - gamma) * a
        z_t = z + dt * (1.0 - gamma) * zd
        x_t = np.concatenate([q_t, z_t])
        vel_hist = cvec.reshape((-1,) + (1,) * (x_t.ndim - 1)) * x_t
        vel_hist[:m] -= v_t
        return q_t, v_t, z_t, Cx @ vel_hist + c0 * (Mx @ x_t)

    def finish(x, q_t, v_t, z_t):
        """Rates at t_{n+1} from the solved x_{n+1}."""
        q, z = x[:m], x[m:]
        a = c0 * (q - q_t)
        return q, v_t + gamma * dt * a, a, z, cz * (z - z_t)

    S = np.zeros((n_steps + 1, 3 * m + 2 * ns), dtype)
    S[0] = np.concatenate([q0, v0, a0, z0, zd0])
    blocks = np.cumsum([0, m, m, m, ns, ns])
    sl = [slice(blocks[i], blocks[i + 1]) for i in range(5)]
    iterations = np.zeros(n_steps, dtype=int)
    n_fact = 1

    # The step is affine: s_{n+1} = T s_n + G (f_{n+1} + g_{n+1}). Build T and G once by
    # applying the step (one solve with the factors) to the columns of the identity.
    nst = S.shape[1]
    I = np.eye(nst, dtype=dtype)
    q_t, v_t, z_t, h = history(*(I[s] for s in sl))
    T = np.vstack(finish(sla.lu_solve(lu, h, check_finite=False), q_t, v_t, z_t))
    Zn, Zm = np.zeros((ns, m), dtype), np.zeros((m, m), dtype)
    unit_force = np.vstack([np.eye(m, dtype=dtype), Zn])
    G = np.vstack(finish(sla.lu_solve(lu, unit_force, check_finite=False), Zm, Zm, Zn))

    if nonlinear is None:
        if F is None:
            for n in range(n_steps):
                np.dot(T, S[n], out=S[n + 1])
        else:
            # One mat-vec per step on [s_n; G f_{n+1}] with [T I]: no separate addition.
            X = np.empty((n_steps + 1, 2 * nst), dtype)
            X[0, :nst] = S[0]
            X[:-1, nst:] = F[1:] @ G.T
            X[-1, nst:] = 0.0
            TI = np.hstack([T, I])
            for n in range(n_steps):
                np.dot(TI, X[n], out=X[n + 1, :nst])
            S = X[:, :nst]
    else:
        S, iterations, n_fact = _newton_steps(S, T, G, F, nonlinear, g0, t, sl, aug, tol, max_iter)
        log.info("newmark: %d steps, %d Newton iterations, %d factorisations",
                 n_steps, int(iterations.sum()), n_fact)

    return NewmarkResult(
        t=t, q=S[:, sl[0]], qdot=S[:, sl[1]], qddot=S[:, sl[2]], z=S[:, sl[3]], zdot=S[:, sl[4]],
        velocity=aug.velocity, dt=dt, beta=beta, gamma=gamma, newton_iterations=iterations,
        n_factorizations=n_fact,
    )


def _newton_steps(S, T, G, F, nonlinear, g, t, sl, aug, tol, max_iter):
    r"""Nonlinear steps: Newton on the nonlinear force g_{n+1}, the linear part eliminated.

    With the affine step :math:`s_{n+1} = s^\text{lin}_{n+1} + G g`, the unknowns of step
    n+1 are the m values of g, which must equal :math:`g(q(g), \dot q(g))` with
    :math:`q = q^\text{lin} + G_q g`, :math:`\dot q = \dot q^\text{lin} + G_v g`. Newton's
    matrix :math:`I - J_q G_q - J_v G_v` is the Schur complement of the full iteration
    matrix :math:`K_\text{eff} - J` (same iterates as Newton on all unknowns); it is
    refactorised when it changes, and without a Jacobian the iteration is the chord
    method on the linear factors (g <- g(q, qdot)).
    """
    n_steps = t.size - 1
    m = G.shape[1]
    Gq, Gv = G[sl[0]], G[sl[1]]
    GF = None if F is None else F @ G.T
    iterations = np.zeros(n_steps, dtype=int)
    n_fact = 1
    K_norm = np.abs(aug.K_star).sum(axis=1).max()
    C_norm = np.abs(aug.C_star).sum(axis=1).max()
    tiny = np.finfo(float).tiny
    debug = log.isEnabledFor(logging.DEBUG)
    g = np.asarray(g, dtype=S.dtype) * np.ones(m, S.dtype)  # warm start: the force of the previous step
    J_fact, lu, getrs = None, None, None
    for n in range(n_steps):
        tn = t[n + 1]
        s_lin = T @ S[n]
        if GF is not None:
            s_lin += GF[n + 1]
        q_lin, v_lin = s_lin[sl[0]], s_lin[sl[1]]
        f_scale = 0.0 if F is None else np.abs(F[n + 1]).max()
        for it in range(1, max_iter + 1):
            q = q_lin + Gq @ g
            v = v_lin + Gv @ g
            g_new, Jq, Jv = _call_nonlinear(nonlinear, q, v, m, n + 1, tn)
            r = g_new - g
            scale = max(np.abs(g_new).max(), np.abs(g).max(), f_scale,
                        K_norm * np.abs(q).max(), C_norm * np.abs(v).max(), tiny)
            res = np.abs(r).max() / scale
            if res <= tol:
                break
            if Jq is None:
                g = g_new  # chord method on the linear factors
            else:
                J = Jq @ Gq + Jv @ Gv  # dimensionless
                if J_fact is None or np.abs(J - J_fact).max() > _REFACTOR_RTOL:
                    lu = sla.lu_factor(np.eye(m) - J, check_finite=False)
                    getrs = sla.get_lapack_funcs("getrs", (lu[0],))
                    J_fact = J
                    n_fact += 1
                dg, _ = getrs(lu[0], lu[1], r.astype(lu[0].dtype, copy=False))
                g = g + dg
            if debug:
                log.debug("newmark step %d (t=%g): iteration %d, residual %.3e", n + 1, tn, it, res)
        else:
            raise NewtonConvergenceError(
                f"Newton iterations did not converge at step {n + 1} (t = {tn:g}): relative residual "
                f"{res:.3e} > tol = {tol:g} after {max_iter} iterations; reduce dt or give the Jacobian",
                step=n + 1, time=float(tn), residual=float(res))
        iterations[n] = it - 1
        S[n + 1] = s_lin + G @ g
    return S, iterations, n_fact


def time_step(system, steps_per_period=60, *, model=None, velocity=None):
    r"""Time step giving ``steps_per_period`` steps per period of the highest retained mode.

    Parameters
    ----------
    system : flutter.AeroelasticSystem
    steps_per_period : float
        Steps per period of the highest mode; the paper used 60.
    model : rfa.AeroModel, optional
    velocity : float, optional
        With both ``model`` and ``velocity``, the highest aeroelastic frequency
        (largest |Im| of the eigenvalues of the augmented first-order system at that
        speed) is used instead of the highest in-vacuo frequency.

    Returns
    -------
    float
        :math:`\Delta t = 2\pi / (\omega_\max\, n_\text{steps})`.

    Examples
    --------
    >>> import numpy as np, flutter
    >>> system = flutter.AeroelasticSystem(np.diag([1.0, 4.0]), np.eye(2), reference_length=1.0, density=1.0)
    >>> round(flutter.time_step(system, 60), 6) == round(2 * np.pi / (2.0 * 60), 6)
    True
    """
    n = positive("steps_per_period", steps_per_period)
    if (model is None) != (velocity is None):
        raise ValueError("give both model and velocity (aeroelastic frequencies) or neither (in-vacuo frequencies)")
    if model is None:
        omega = np.abs(system.in_vacuo()[0]).max()
    else:
        lam = np.linalg.eigvals(augmented_system(system, model, velocity).first_order())
        omega = np.abs(lam.imag).max()
    if not omega > 0:
        raise ValueError("the system has no oscillatory mode: choose dt directly")
    return float(2.0 * np.pi / (omega * n))


def initial_velocity(system, amplitude=1.0, *, basis="coordinates"):
    """Initial velocities exciting every generalized coordinate or every in-vacuo mode.

    Parameters
    ----------
    system : flutter.AeroelasticSystem
    amplitude : float
        Velocity given to each coordinate (or modal velocity of each mode), nonzero.
    basis : {"coordinates", "modes"}
        ``"coordinates"``: the same velocity on all generalized coordinates, as in the
        paper (whose coordinates are modal). ``"modes"``: the sum of the M-normalised
        in-vacuo modes times ``amplitude``, so that every mode starts with the same
        kinetic energy amplitude^2 / 2.

    Returns
    -------
    ndarray, shape (m,)
    """
    try:
        amp = complex(amplitude)
    except (TypeError, ValueError):
        raise ValueError(f"amplitude must be a nonzero number, got {amplitude!r}") from None
    if not np.isfinite(amp) or amp == 0:
        raise ValueError(f"amplitude must be a nonzero finite number, got {amplitude!r}")
    amp = amp.real if amp.imag == 0 else amp
    m = system.n_modes
    if basis == "coordinates":
        return amp * np.ones(m)
    if basis == "modes":
        return amp * system.in_vacuo()[1].sum(axis=1)
    raise ValueError(f"basis must be 'coordinates' or 'modes', got {basis!r}")
