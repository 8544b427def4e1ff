"""The projected minimum-state cost and its exact derivatives (rfa._ms_cost) against independent references."""

import numpy as np
import pytest

import rfa
from rfa._fitdata import FitData, lstsq
from rfa._ms_cost import MSCost, PoleLayout

CASES = [(False, 3, 0), (False, 1, 1), (False, 0, 2), (True, 2, 0), (True, 1, 1)]


def _table(cplx, seed=0, m=3, nk=10):
    rng = np.random.default_rng(seed)
    c = (lambda *sh: rng.normal(size=sh) + 1j * rng.normal(size=sh)) if cplx else (lambda *sh: rng.normal(size=sh))
    k = np.r_[0.0, np.linspace(0.05, 2.0, nk)]
    s = 1j * k[:, None, None]
    A = c(m, m) + s * c(m, m) + 0.1 * s * s * c(m, m) + sum(s / (s + b) * c(m, m) for b in (0.1, 0.5, 1.3))
    return rfa.GAFTable(k, A, 1.0)


def _setup(cplx, nr, npair, seed=0):
    rng = np.random.default_rng(seed + 10)
    data = FitData(_table(cplx, seed), weights=rng.uniform(0.2, 2.0, (11, 3, 3)), complex_coefficients=cplx)
    layout = PoleLayout(nr, npair, cplx)
    theta = layout.theta_from(-np.geomspace(0.1, 1.0, nr), [-0.3 + 0.8j, -0.6 + 0.2j][:npair])
    return data, layout, MSCost(data, layout), theta, rng.normal(size=(3, layout.n_p)), rng.normal(size=(layout.n_p, 3))


def _complex(X, n, axis, cplx):
    if not cplx:
        return X
    return (X[:, :n] + 1j * X[:, n:]) if axis == 1 else (X[:n] + 1j * X[n:])


@pytest.mark.parametrize("cplx,nr,npair", CASES)
def test_cost_is_the_weighted_error_of_the_model_with_its_best_polynomial(cplx, nr, npair):
    data, layout, cost, theta, D, E = _setup(cplx, nr, npair)
    R = layout.state_matrix(theta)
    n = layout.n_states
    Dc, Ec = _complex(D, n, 1, cplx), _complex(E, n, 0, cplx)
    lag = np.stack([1j * k * Dc @ np.linalg.solve(1j * k * np.eye(n) - R, Ec) for k in data.k])  # dense solves
    _, c = lstsq(data.poly_basis()[None, None], np.moveaxis(data.target - lag, 0, -1), np.moveaxis(data.scale, 0, -1),
                 cplx)
    assert cost.full(theta, D, E, order=0)[0] * cost.f0 == pytest.approx(np.sum(c), rel=1e-11)


def _fd(fun, x, h=1e-6):
    """Central differences of fun(x) -> (value, gradient) for the gradient and the Hessian."""
    g = np.zeros_like(x)
    H = np.zeros((x.size, x.size))
    for a in range(x.size):
        dx = np.zeros_like(x)
        dx[a] = h
        (fp, gp), (fm, gm) = fun(x + dx), fun(x - dx)
        g[a], H[a] = (fp - fm) / (2 * h), (gp - gm) / (2 * h)
    return g, H


@pytest.mark.parametrize("cplx,nr,npair", CASES)
def test_exact_gradient_and_hessian_match_finite_differences(cplx, nr, npair):
    data, layout, cost, theta, D, E = _setup(cplx, nr, npair)
    nth, npp = layout.n_theta, layout.n_p

    def split(z):
        return z[:nth], z[nth:nth + 3 * npp].reshape(3, npp), z[nth + 3 * npp:].reshape(3, npp).T

    z = np.concatenate([theta, D.ravel(), E.T.ravel()])
    f, g, H = cost.full(*split(z))
    g_fd, H_fd = _fd(lambda x: cost.full(*split(x), order=1)[:2], z)
    np.testing.assert_allclose(g, g_fd, atol=1e-7 * np.abs(g).max())
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * np.abs(H).max())


@pytest.mark.parametrize("cplx,nr,npair", CASES)
def test_reduced_cost_eliminates_E_exactly_with_its_gauge(cplx, nr, npair):
    data, layout, cost, theta, D, _ = _setup(cplx, nr, npair, seed=3)
    nth = layout.n_theta
    f, g, H, E = cost.reduced(theta, D, gauge_weight=0.3)
    # E is the least-squares optimum: the full gradient in E vanishes there
    assert np.abs(cost.evaluate(theta, D, E, 1)["g_E"]).max() < 1e-9 * np.abs(g).max()
    x = np.concatenate([theta, D.ravel()])
    g_fd, H_fd = _fd(lambda y: cost.reduced(y[:nth], y[nth:].reshape(3, -1), 1, gauge_weight=0.3)[:2], x)
    np.testing.assert_allclose(g, g_fd, atol=1e-7 * np.abs(g).max())
    np.testing.assert_allclose(H, H_fd, atol=2e-6 * np.abs(H).max())
    # the reduced cost does not see the scale of a state's column of D (nor the complex factor of a
    # pair): its Hessian vanishes along that direction; the gauge penalty gives it curvature there
    col = layout.n_real  # a real pole's column, or the first column of a pair
    cols = [col] if col < layout.n_real else [col, col + 1]
    if cplx:
        cols += [c + layout.n_states for c in cols]
    if nr:
        cols = [0] + ([layout.n_states] if cplx else [])
    v = np.zeros_like(D)
    v[:, cols] = D[:, cols]
    v = np.concatenate([np.zeros(nth), v.ravel()])
    _, _, H0, _ = cost.reduced(theta, D, gauge_weight=0.0)
    assert abs(v @ H0 @ v) < 1e-9 * np.abs(H0).max() * (v @ v)
    assert v @ H @ v > 1e-2 * (v @ v)
    Dn = D * 1.7
    assert cost.reduced(theta, Dn, 0)[0] == pytest.approx(cost.reduced(theta, D, 0)[0], rel=1e-12)


def test_gauss_newton_hessian_is_the_exact_one_at_zero_residual():
    data, layout, cost, theta, D, E = _setup(False, 2, 1)
    R = layout.state_matrix(theta)
    model = rfa.MinimumStateModel(np.zeros((3, 3)), np.ones((3, 3)), np.zeros((3, 3)), D, R, E, 1.0)
    exact = rfa.GAFTable(data.k, model(data.s), 1.0)
    c = MSCost(FitData(exact), layout)
    gn = c.evaluate(theta, D, E, exact=False)["H"]
    ex = c.evaluate(theta, D, E, exact=True)["H"]
    assert c.evaluate(theta, D, E, 0)["f"] < 1e-25
    for key in gn:
        np.testing.assert_allclose(gn[key], ex[key], atol=1e-9 * max(np.abs(ex[key]).max(), 1e-300))


def test_sweeps_never_increase_the_cost():
    data, layout, cost, theta, D, _ = _setup(False, 3, 0, seed=5)
    f = [cost.sweeps(theta, D, n)[2] for n in range(6)]
    assert np.all(np.diff(f) <= 1e-12 * f[0])


@pytest.mark.parametrize("weights", [None, "per-frequency"])
def test_one_weight_group_of_real_poles_solves_and_derives_like_the_general_path(weights):
    """Real poles, real coefficients and one weight profile over k (the default fits) take matrix
    products over the rows and columns of the table: the optimal factors, the reduced gradient and
    Hessian and the gauge are checked against the stationarity of the full cost and finite differences."""
    rng = np.random.default_rng(7)
    w = None if weights is None else rng.uniform(0.2, 2.0, 11)
    data = FitData(_table(False, seed=2), weights=w)
    layout = PoleLayout(3)
    cost = MSCost(data, layout)
    assert cost.n_groups == 1 and cost.diagonal_terms
    theta = -np.geomspace(0.1, 1.0, 3)
    D = rng.normal(size=(3, 3))
    E = cost.best_E(theta, D)
    assert np.abs(cost.evaluate(theta, D, E, 1)["g_E"]).max() < 1e-12 * np.abs(E).max()
    D2 = cost.best_D(theta, E)
    assert np.abs(cost.evaluate(theta, D2, E, 1)["g_D"]).max() < 1e-12 * np.abs(D2).max()
    f, g, H, _ = cost.reduced(theta, D, gauge_weight=0.3, exact=True)
    x = np.concatenate([theta, D.ravel()])
    g_fd, H_fd = _fd(lambda y: cost.reduced(y[:3], y[3:].reshape(3, -1), 1, gauge_weight=0.3)[:2], x)
    np.testing.assert_allclose(g, g_fd, atol=1e-7 * np.abs(g).max())
    np.testing.assert_allclose(H, H_fd, atol=2e-6 * np.abs(H).max())
    val, gg, Hg = cost.gauge(D)
    assert val == pytest.approx(np.sum((np.sum(D**2, axis=0) - 1.0) ** 2), rel=1e-14)
    g_fd, H_fd = _fd(lambda y: cost.gauge(y.reshape(3, 3), 1)[:2], D.ravel())
    np.testing.assert_allclose(gg, g_fd, atol=1e-8 * np.abs(gg).max())
    np.testing.assert_allclose(Hg, H_fd, atol=1e-7 * np.abs(Hg).max())
