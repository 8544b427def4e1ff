"""Roger's form with optimised lags: exact variable-projection gradient, lags kept apart, honest convergence flag."""

import numpy as np
import pytest

import rfa
from rfa._fitdata import FitData
from rfa._roger import roger_lstsq
from rfa._roger_lags import lag_cost

K = np.linspace(0.0, 2.0, 30)


def _resonant_table(p=-0.6 + 0.1j):
    """A(s) = I + 0.1 s + s R [1/(s - p) + 1/(s - conj p)]: a complex pair, which real lags can only approach."""
    s = 1j * K[:, None, None]
    R = np.array([[1.0, 0.3], [0.2, 0.5]])
    return rfa.GAFTable(K, np.eye(2) + 0.1 * s + s * R * (1 / (s - p) + 1 / (s - np.conj(p))), 1.0)


@pytest.mark.parametrize("complex_modes", [False, True])
def test_gradient_of_the_reduced_cost_matches_central_differences(complex_modes):
    rng = np.random.default_rng(3)
    tab = _resonant_table()
    A = tab.A + (0.05j * rng.normal(size=tab.A.shape) if complex_modes else 0)
    data = FitData(rfa.GAFTable(K, A, 1.0), complex_coefficients=complex_modes)
    y, w = np.moveaxis(data.target, 0, -1), np.moveaxis(data.scale, 0, -1)
    b = np.array([0.15, 0.7, 1.9])
    cost, grad, coef = lag_cost(data, b, y, w)
    assert cost == pytest.approx(roger_lstsq(data, b)[1] ** 2, rel=1e-12)
    h = 1e-6 * b
    fd = [(lag_cost(data, b + hj * e, y, w)[0] - lag_cost(data, b - hj * e, y, w)[0]) / (2 * hj)
          for hj, e in zip(h, np.eye(3))]
    np.testing.assert_allclose(grad, fd, rtol=1e-6)
    # one column alone (the matrix-Padé inner problem) with the same function
    cost1, grad1, _ = lag_cost(data, b, y[:, 1], w[:, 1])
    fd1 = [(lag_cost(data, b + hj * e, y[:, 1], w[:, 1])[0] - lag_cost(data, b - hj * e, y[:, 1], w[:, 1])[0])
           / (2 * hj) for hj, e in zip(h, np.eye(3))]
    np.testing.assert_allclose(grad1, fd1, rtol=1e-6)


def test_lags_that_would_coalesce_are_kept_apart_and_the_fit_converges():
    tab = _resonant_table()
    model = rfa.fit(tab, "roger", 3)
    info = model.fit_info
    assert info["converged"] and info["lag_optimisation"]["success"]
    assert info["lag_optimisation"]["at_separation"] >= 1
    assert np.all(model.lags[1:] / model.lags[:-1] >= 1.3 * (1 - 1e-9))
    # the convex fit reproduces the least squares the lags were optimised on (a well-posed basis)
    assert info["J"] == pytest.approx(info["lag_optimisation"]["J"], rel=1e-6)
    J_lstsq = roger_lstsq(FitData(tab, normalisation="appendix-a"), model.lags)[1]
    assert info["J"] == pytest.approx(J_lstsq, rel=1e-6)
    # the constrained optimum: no feasible neighbour is better (local check along each free direction)
    data = FitData(tab, normalisation="appendix-a")
    y, w = np.moveaxis(data.target, 0, -1), np.moveaxis(data.scale, 0, -1)
    for scale in (0.999, 1.001):
        assert lag_cost(data, model.lags * scale, y, w)[0] >= J_lstsq**2 * (1 - 1e-9)


def test_well_separated_lags_are_recovered():
    s = 1j * K[:, None, None]
    A = np.eye(2) + s * np.array([[2.0, 0.0], [1.0, 1.0]]) / (s + 0.3) + s * np.array([[0.5, 1.0], [0.0, 3.0]]) / (s + 1.4)
    model = rfa.fit(rfa.GAFTable(K, A, 1.0), "roger", 2)
    np.testing.assert_allclose(model.lags, [0.3, 1.4], rtol=1e-6)
    assert model.fit_info["converged"] and model.fit_info["lag_optimisation"]["at_separation"] == 0


def test_bad_separation_is_refused():
    tab = _resonant_table()
    with pytest.raises(ValueError, match="lag_separation"):
        rfa.fit(tab, "roger", 2, lag_separation=-0.1)
    with pytest.raises(ValueError, match="do not fit in the pole bounds"):
        rfa.fit(tab, "roger", 3, lag_separation=10.0, pole_bounds=(-2.0, -0.1))
