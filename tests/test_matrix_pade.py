"""The extended modified matrix-Padé form: per-column lags recovered, honest states, the same J, bad input."""

import numpy as np
import pytest

import rfa

K = np.r_[0.0, np.linspace(0.04, 2.0, 30)]


def _column_lag_table(complex_modes=False):
    """Column 0 lags 0.2 and 1.5, column 1 lag 0.6, column 2 none: exactly the form with 3 states."""
    rng = np.random.default_rng(7)
    m = 3

    def mat(*shape):
        x = rng.normal(size=shape)
        return x + 1j * rng.normal(size=shape) if complex_modes else x

    s = 1j * K[:, None]
    A = mat(m, m)[None] + s[..., None] * mat(m, m)[None] + 0.1 * (s**2)[..., None] * mat(m, m)[None]
    A = np.array(A, dtype=complex)
    for j, lags in ((0, (0.2, 1.5)), (1, (0.6,))):
        for b in lags:
            A[:, :, j] += (s / (s + b)) * mat(m)[None, :]
    return rfa.GAFTable(K, A, 0.5)


@pytest.mark.parametrize("complex_modes", [False, True])
def test_recovers_the_lags_of_each_column(complex_modes):
    tab = _column_lag_table(complex_modes)
    model = rfa.fit_matrix_pade(tab, 3, complex_coefficients=complex_modes)
    assert model.n_states == 3 and model.fit_info["lags_per_column"] == [2, 1, 0]
    np.testing.assert_allclose(model.fit_info["lags"][0], [0.2, 1.5], rtol=1e-6)
    np.testing.assert_allclose(model.fit_info["lags"][1], [0.6], rtol=1e-6)
    assert rfa.fit_error(model, tab).J < 1e-7
    assert model.fit_info["J"] == pytest.approx(rfa.fit_error(model, tab).J, rel=1e-9, abs=1e-14)
    # the realization: one state per lag, E picks the column
    np.testing.assert_array_equal(np.abs(model.E).sum(axis=1), np.ones(3))
    assert model.is_complex == complex_modes


def test_fixed_allocation_and_the_greedy_one_agree_when_they_should():
    tab = _column_lag_table()
    fixed = rfa.fit_matrix_pade(tab, 3, lags_per_column=[2, 1, 0])
    assert rfa.fit_error(fixed, tab).J < 1e-7
    worse = rfa.fit_matrix_pade(tab, 3, lags_per_column=[1, 1, 1])
    assert rfa.fit_error(worse, tab).J > 1e3 * rfa.fit_error(fixed, tab).J


def test_bad_input():
    tab = _column_lag_table()
    with pytest.raises(ValueError, match="n_states"):
        rfa.fit_matrix_pade(tab, 0)
    with pytest.raises(ValueError, match="lags_per_column"):
        rfa.fit_matrix_pade(tab, 3, lags_per_column=[1, 1])
    with pytest.raises(ValueError, match="reduced frequencies"):
        rfa.fit_matrix_pade(rfa.GAFTable(K[:4], tab.A[:4], 0.5), 5, lags_per_column=[5, 0, 0])
    with pytest.raises(ValueError, match="not to formulation='extended'"):
        rfa.fit(tab, "extended", 2, restarts=3)


def test_lags_of_a_column_that_would_coalesce_are_kept_apart():
    """A complex pair in every column: the real lags of a column approach each other; the separation holds them."""
    k = np.linspace(0.0, 2.0, 30)
    s = 1j * k[:, None, None]
    p = -0.6 + 0.1j
    A = np.eye(2) + 0.1 * s + s * np.array([[1.0, 0.3], [0.2, 0.5]]) * (1 / (s - p) + 1 / (s - np.conj(p)))
    tab = rfa.GAFTable(k, A, 1.0)
    model = rfa.fit(tab, "extended", 6)
    info = model.fit_info
    assert info["converged"] and info["at_separation"] >= 1
    for lags in info["lags"]:
        assert np.all(np.diff(np.log(lags)) >= np.log(1.3) * (1 - 1e-9))
    assert info["J"] == pytest.approx(rfa.fit_error(model, tab).J, rel=1e-9)
    assert info["J"] < rfa.fit(tab, "extended", 2).fit_info["J"]
