"""Appendix-A alternating least squares: monotone cost, exact recovery with the right poles."""

import numpy as np
import pytest

import rfa
from rfa._als import als_fit
from rfa._fitdata import FitData


def _known(m=2, n=2, seed=0, complex_=False):
    rng = np.random.default_rng(seed)
    c = (lambda *s: rng.normal(size=s) + 1j * rng.normal(size=s)) if complex_ else (lambda *s: rng.normal(size=s))
    poles = -np.geomspace(0.1, 1.0, n)
    true = rfa.MinimumStateModel(c(m, m), c(m, m), 0.1 * c(m, m), c(m, n), poles, c(n, m), 1.0)
    k = np.linspace(0.0, 2.0, 15)
    return rfa.GAFTable(k, true(1j * k), 1.0), true


def test_cost_never_increases():
    tab, _ = _known(m=3, n=3)
    data = FitData(tab)
    res = als_fit(data, np.array([-0.05, -0.4, -2.0]), np.random.default_rng(1).normal(size=(3, 3)), max_iter=40)
    h = np.array(res["history"])
    assert np.all(np.diff(h) <= 1e-12 * h[:-1])
    # the returned J is the cost of the returned matrices
    model = rfa.MinimumStateModel(data.A0, res["poly"][..., 0], res["poly"][..., 1], res["D"],
                                  [-0.05, -0.4, -2.0], res["E"], 1.0)
    assert rfa.fit_error(model, tab).J == pytest.approx(res["J"], rel=1e-9)


@pytest.mark.parametrize("complex_", [False, True])
def test_recovers_known_model_from_its_poles(complex_):
    tab, true = _known(complex_=complex_)
    model = rfa.fit_minimum_state(tab, 2, method="als", initial_poles=true.poles, restarts=1, als_iterations=2000)
    assert model.fit_info["method"] == "als"
    assert rfa.fit_error(model, tab).J < 1e-6
    np.testing.assert_allclose(model(0.7j), true(0.7j), atol=1e-5)


def test_random_poles_stay_fixed_and_best_restart_is_kept():
    tab, _ = _known(m=2, n=3, seed=2)
    model = rfa.fit_minimum_state(tab, 3, method="als", restarts=3, seed=4)
    runs = model.fit_info["restarts"]
    assert len(runs) == 3
    assert model.fit_info["J_modal"] == pytest.approx(min(r["J"] for r in runs), rel=1e-9)
    best = runs[int(np.argmin([r["J"] for r in runs]))]
    np.testing.assert_allclose(np.sort(model.poles), np.sort(best["poles"]))
    lo, hi = model.fit_info["pole_bounds"]
    assert np.all((model.poles >= lo) & (model.poles <= hi))


def test_non_convergence_is_reported():
    tab, _ = _known(m=2, n=3, seed=2)
    with pytest.warns(RuntimeWarning, match="ALS did not converge"):
        model = rfa.fit_minimum_state(tab, 3, method="als", restarts=1, als_iterations=2)
    assert model.fit_info["converged"] is False
