"""fit_roger: convex fit against exact Roger data and an independent per-element lstsq."""

import numpy as np
import pytest

import rfa

LAGS = np.array([0.15, 0.6])


def _roger_table(seed=0, m=2, noise=0.0, complex_=False, k=None):
    rng = np.random.default_rng(seed)
    k = np.linspace(0.0, 1.5, 12) if k is None else k
    c = (lambda *s: rng.normal(size=s) + 1j * rng.normal(size=s)) if complex_ else (lambda *s: rng.normal(size=s))
    true = rfa.RogerModel(c(m, m), c(m, m), 0.1 * c(m, m), LAGS, c(2, m, m), reference_length=0.5)
    A = true(1j * k) + noise * (rng.normal(size=(k.size, m, m)) + 1j * rng.normal(size=(k.size, m, m)))
    if not complex_:
        A[0] = A[0].real  # a real-mode table has a real steady matrix
    return rfa.GAFTable(k, A, 0.5), true


def test_recovers_exact_roger_data():
    tab, true = _roger_table()
    model = rfa.fit_roger(tab, LAGS)
    assert isinstance(model, rfa.RogerModel) and model.n_states == 4
    for name in ("A0", "A1", "A2", "lag_matrices"):
        np.testing.assert_allclose(getattr(model, name), getattr(true, name), atol=1e-6)
    assert rfa.fit_error(model, tab).J < 1e-6
    assert model.fit_info["status"] == "optimal" and model.fit_info["converged"]


def _independent_lstsq(tab, lags, w):
    """Per-element weighted least squares with A0 = A(0), written out with numpy.linalg.lstsq."""
    k = tab.k[1:]
    s = 1j * k
    cols = [s, s**2] + [s / (s + b) for b in lags]
    Phi = np.stack(cols, axis=1)
    m = tab.n_modes
    out = np.zeros((m, m, Phi.shape[1]))
    for i in range(m):
        for j in range(m):
            y = tab.A[1:, i, j] - tab.A[0, i, j].real
            sw = w[1:, i, j]
            Bw = np.vstack([sw[:, None] * Phi.real, sw[:, None] * Phi.imag])
            out[i, j] = np.linalg.lstsq(Bw, np.concatenate([sw * y.real, sw * y.imag]), rcond=None)[0]
    return out


def test_matches_independent_weighted_least_squares_and_steady():
    tab, _ = _roger_table(noise=0.05)
    w = np.random.default_rng(3).uniform(0.5, 2.0, tab.A.shape)
    model = rfa.fit_roger(tab, LAGS, weights=w)
    ref = _independent_lstsq(tab, LAGS, w)
    np.testing.assert_allclose(model.A1, ref[..., 0], atol=1e-6)
    np.testing.assert_allclose(model.A2, ref[..., 1], atol=1e-6)
    np.testing.assert_allclose(np.moveaxis(model.lag_matrices, 0, -1), ref[..., 2:], atol=1e-6)
    np.testing.assert_array_equal(model(0.0)[0], tab.A[0].real)  # exact steady match
    assert model.fit_info["J"] == pytest.approx(rfa.fit_error(model, tab, weights=w).J, rel=1e-12)


def test_zero_weights_ignore_corrupted_points():
    k = np.linspace(0.0, 1.5, 12)
    tab, true = _roger_table(k=k)
    A = np.array(tab.A)
    A[5] += 10.0
    w = np.ones(k.size)
    w[5] = 0.0
    model = rfa.fit_roger(rfa.GAFTable(k, A, 0.5), LAGS, weights=w)
    np.testing.assert_allclose(model(1j * k), true(1j * k), atol=1e-6)


def test_match_k_and_free_steady():
    tab, _ = _roger_table(noise=0.1)
    kc = [tab.k[4], 0.93]
    model = rfa.fit_roger(tab, LAGS, match_k=kc, match_steady=False)
    np.testing.assert_allclose(model(1j * np.asarray(kc)), tab.interpolate(kc), atol=1e-7)
    assert not model.fit_info["steady_matched"]
    free = rfa.fit_roger(tab, LAGS, match_steady=False)
    assert np.abs(free(0.0)[0] - tab.A[0]).max() > 1e-4  # A0 really fitted
    assert rfa.fit_error(free, tab).J <= rfa.fit_error(model, tab).J


def test_complex_mode_table():
    tab, true = _roger_table(complex_=True)
    model = rfa.fit_roger(tab, LAGS)
    assert model.is_complex and model.fit_info["complex_coefficients"]
    np.testing.assert_allclose(model.lag_matrices, true.lag_matrices, atol=1e-6)
    np.testing.assert_allclose(model(0.0)[0], tab.A[0], atol=1e-14)


def test_bad_input():
    tab, _ = _roger_table()
    with pytest.raises(ValueError, match="b_j > 0"):
        rfa.fit_roger(tab, [-0.2, 0.5])
    with pytest.raises(ValueError, match="distinct"):
        rfa.fit_roger(tab, [0.5, 0.5])
    with pytest.raises(ValueError, match="at least 6 reduced frequencies"):
        rfa.fit_roger(rfa.GAFTable(tab.k[:4], tab.A[:4], 0.5), np.geomspace(0.1, 1, 8))
    with pytest.raises(ValueError, match="outside"):
        rfa.fit_roger(tab, LAGS, match_k=[3.0])
    with pytest.raises(ValueError, match="weights"):
        rfa.fit_roger(tab, LAGS, weights=np.ones(3))
    with pytest.raises(RuntimeError, match="no solution"):
        rfa.fit_roger(tab, LAGS, match_k=np.linspace(0.1, 1.4, 8))


def test_a_lag_below_the_data_is_said():
    # first nonzero k 0.1: the default bounds allow lags down to 0.5 * min(0.1, 1.5 / 100) = 0.0075
    tab, _ = _roger_table(k=np.r_[0.0, np.linspace(0.1, 1.5, 12)])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        model = rfa.fit_roger(tab, [0.05, 0.6])  # below k_1 but within the default bounds: recorded only
    assert model.fit_info["poles_below_data"] == [pytest.approx(0.05)]
    with pytest.warns(RuntimeWarning, match=r"Roger fit: 1 pole\(s\) of magnitude \[0.001\] below the default"):
        model = rfa.fit_roger(tab, [1e-3, 0.6])
    assert model.fit_info["poles_below_data"] == [pytest.approx(1e-3)]
