"""Interpolants of a GAF table between its k: rational (common poles + residual spline), spline, linear."""

import numpy as np
import pytest

import rfa
from rfa._interpolation import RationalInterpolant
from flutter.cases import typical_section

SECTION = dict(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)


def _rational_table(k, scale=1.0, m=3, seed=0):
    """A(s) = A0 + s A1 + s^2 A2 + sum_j s/(s + b_j) R_j (two lags): a table the rational interpolant can reproduce."""
    rng = np.random.default_rng(seed)
    A0, A1, A2 = (rng.standard_normal((m, m)) for _ in range(3))
    R = rng.standard_normal((2, m, m))
    b = np.array([0.08, 0.9])

    def A(kk):
        s = 1j * np.asarray(kk, float)[:, None, None]
        return scale * (A0 + s * A1 + 0.01 * s**2 * A2 + sum(s / (s + bj) * Rj for bj, Rj in zip(b, R)))

    return rfa.GAFTable(k, A(k), reference_length=1.0), A


@pytest.mark.parametrize("method", rfa.INTERPOLATIONS)
def test_every_method_reproduces_the_tabulated_matrices(method):
    tab = typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 9))
    np.testing.assert_allclose(tab.interpolate(tab.k, method=method), tab.A, rtol=1e-10, atol=1e-12)
    re, q = tab.interpolate_parts(tab.k, method=method)
    np.testing.assert_allclose(re + 1j * tab.k[:, None, None] * q, tab.A, rtol=1e-10, atol=1e-12)


def test_rational_interpolant_is_exact_for_a_rational_table_and_chooses_its_poles():
    tab, A = _rational_table(np.linspace(0.02, 2.0, 10))
    interp = tab.interpolant("rational")
    assert interp.n_poles >= 2 and interp.cv_converged  # the table is rational: leave-one-out errors reach CV_TOL
    assert interp.info["cv_converged"] and min(interp.cv.values()) <= 1e-5
    kq = np.linspace(0.02, 2.0, 37)
    np.testing.assert_allclose(tab.interpolate(kq, method="rational"), A(kq), atol=1e-8)
    # the spline is not: the table's lag at b = 0.08 is sharp on this grid
    assert np.abs(tab.interpolate(kq) - A(kq)).max() > 1e-3


def test_rational_interpolant_of_theodorsen_tables_between_sparse_points():
    case = typical_section(**SECTION)
    kq = np.linspace(0.02, 2.9, 41)
    exact = case.gaf(kq).A
    for nk, tol in ((8, 1.5e-3), (16, 6e-4)):
        tab = case.gaf(np.linspace(0.01, 3.0, nk))
        err = {m: np.abs(tab.interpolate(kq, method=m) - exact).max() / np.abs(exact).max()
               for m in rfa.INTERPOLATIONS}
        assert err["rational"] < tol, err
        assert err["rational"] < 0.05 * min(err["spline"], err["linear"]), err


def test_scaling_zero_rows_and_columns_and_the_cached_interpolant():
    # QHH-like entries (1e-3) and an uncoupled mode (zero row and column): same poles, zero stays zero
    tab, _ = _rational_table(np.linspace(0.02, 2.0, 12), m=2, seed=4)
    A = np.zeros((tab.n_k, 3, 3), complex)
    A[:, :2, :2] = 1e-3 * tab.A
    small = rfa.GAFTable(tab.k, A, reference_length=1.0)
    a, b = tab.interpolant("rational"), small.interpolant("rational")
    assert small.interpolant("rational") is b  # built once per table
    assert a.n_poles == b.n_poles
    np.testing.assert_allclose(np.sort_complex(a.poles), np.sort_complex(b.poles), rtol=1e-6)
    kq = np.linspace(0.0, 2.5, 11)
    v = small.interpolate(kq, method="rational", bounds="extrapolate")
    assert np.all(v[:, 2, :] == 0) and np.all(v[:, :, 2] == 0)
    np.testing.assert_allclose(v[:, :2, :2], 1e-3 * tab.interpolate(kq, method="rational", bounds="extrapolate"),
                               rtol=1e-6, atol=1e-12)


def test_parts_are_finite_at_k_zero_and_outside_the_table():
    case = typical_section(**SECTION)
    for k in (np.linspace(0.0, 3.0, 12), np.linspace(0.05, 3.0, 12)):
        tab = case.gaf(k)
        re, q = tab.interpolate_parts([0.0, 0.01, 3.5, 6.0], bounds="extrapolate", method="rational")
        assert np.all(np.isfinite(re)) and np.all(np.isfinite(q))
    # the limit of A''/k at k = 0 is the slope of the interpolant
    tab = case.gaf(np.linspace(0.0, 3.0, 12))
    _, q = tab.interpolate_parts([0.0, 1e-7], method="rational")
    np.testing.assert_allclose(q[0], q[1], rtol=1e-4, atol=1e-9)


def test_complex_mode_table_keeps_its_steady_imaginary_part():
    k = np.linspace(0.0, 2.0, 12)
    A0 = np.array([[1.0 + 0.3j, 0.2j], [-0.1j, 0.5 + 0.0j]])
    A1 = np.array([[0.4 + 0.1j, 0.0], [0.2, 0.3 - 0.2j]])
    R = np.array([[0.3, 0.1 - 0.2j], [0.05j, -0.2]])

    def f(kk):
        s = 1j * np.asarray(kk, float)[:, None, None]
        return A0 + s * A1 + s / (s + 0.3 - 0.1j) * R  # a pole off the real axis without its conjugate

    tab = rfa.GAFTable(k, f(k), reference_length=1.0)
    interp = tab.interpolant("rational")
    assert not interp.real_type
    kq = np.linspace(0.0, 2.0, 23)
    np.testing.assert_allclose(tab.interpolate(kq, method="rational"), f(kq), atol=1e-8)
    _, q = tab.interpolate_parts([0.0], method="rational")
    assert np.all(np.isinf(q[0][A0.imag != 0]))  # A''(0)/k, as for the spline


def test_linear_interpolation_is_piecewise_linear():
    tab = typical_section(**SECTION).gaf(np.linspace(0.1, 1.0, 4))
    kq = np.array([0.25, 0.55, 0.9])
    want = np.empty((kq.size, 2, 2), complex)
    for i in range(2):
        for j in range(2):
            want[:, i, j] = np.interp(kq, tab.k, tab.A[:, i, j].real) + 1j * np.interp(kq, tab.k, tab.A[:, i, j].imag)
    np.testing.assert_allclose(tab.interpolate(kq, method="linear"), want, rtol=1e-13)
    # below the first k: real part held, imaginary part proportional to k (A''/k constant)
    re, q = tab.interpolate_parts([0.05, 0.1], method="linear", bounds="extrapolate")
    np.testing.assert_allclose(re[0], re[1])
    np.testing.assert_allclose(q[0], q[1])


def test_cross_validation_record_and_fixed_pole_count():
    tab = typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 8))
    interp = tab.interpolant("rational")
    cv = interp.info["cv"]
    assert interp.n_poles == min(cv, key=cv.get) and set(cv) == set(range(len(cv)))
    alt, factor = interp.alternative()
    assert alt.n_poles == interp.n_poles - 1 and 0 < factor <= 1
    fixed = RationalInterpolant(tab.k, tab.A, 2)
    assert fixed.n_poles == 2 and fixed.info["cv"] == {}
    np.testing.assert_allclose(fixed.values(tab.k), tab.A, atol=1e-12)


def test_leave_one_out_is_the_interpolant_rebuilt_without_the_node():
    tab = typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 10))
    interp = tab.interpolant("rational")
    for j in (1, 4, 8):
        keep = np.arange(tab.n_k) != j
        rebuilt = RationalInterpolant(tab.k[keep], tab.A[keep], interp.n_poles, start_poles=interp.poles,
                                      max_iterations=3)
        want = rebuilt.values(tab.k[j:j + 1])[0] - tab.A[j]
        np.testing.assert_allclose(interp.leave_one_out(j), want, rtol=1e-7, atol=1e-12 * np.abs(tab.A).max())


def test_unknown_method_is_refused_with_the_choices():
    tab = typical_section(**SECTION).gaf(np.linspace(0.1, 1.0, 4))
    with pytest.raises(ValueError, match="interpolation method must be one of 'rational', 'spline', 'linear'"):
        tab.interpolate([0.5], method="cubic")
