"""Vector-fitting pole relocation: poles of known rational functions are found from their samples."""

import numpy as np
import pytest

from rfa._pole_relocation import fit_coefficients, log_spaced_poles, partial_fraction_basis, relocate_poles


def _samples(k, poles, rng, m=3, real=True):
    """E = m^2 functions c0 + c1 s + c2 s^2 + sum r/(s - a) with common poles, at s = ik; and the coefficients."""
    s = 1j * k
    phi = partial_fraction_basis(s, poles, real_type=real)
    coef = rng.standard_normal((phi.shape[1], m * m))
    if not real:
        coef = coef + 1j * rng.standard_normal(coef.shape)
    return phi @ coef, coef


def test_real_poles_and_a_pair_are_recovered():
    rng = np.random.default_rng(1)
    true = np.array([-0.05, -0.4, -1.2 + 0.8j, -1.2 - 0.8j])
    k = np.geomspace(0.01, 3.0, 30)
    F, _ = _samples(k, true, rng)
    found, its, converged = relocate_poles(1j * k, F, log_spaced_poles(k, 4))
    assert converged and its < 30
    np.testing.assert_allclose(np.sort_complex(found), np.sort_complex(true), rtol=1e-8)
    # the coefficients on the found poles reproduce the samples
    c = fit_coefficients(1j * k, F, found)
    np.testing.assert_allclose(partial_fraction_basis(1j * k, found) @ c, F, atol=1e-9 * np.abs(F).max())


def test_complex_coefficients_and_poles_of_a_complex_mode_table():
    rng = np.random.default_rng(2)
    true = np.array([-0.1 + 0.3j, -0.7 - 0.2j])  # no conjugate symmetry: complex-mode tables
    k = np.linspace(0.0, 2.0, 25)
    F, coef = _samples(k, true, rng, m=2, real=False)
    found, _, converged = relocate_poles(1j * k, F, log_spaced_poles(k, 2), real_type=False)
    assert converged
    np.testing.assert_allclose(np.sort_complex(found), np.sort_complex(true), rtol=1e-8)
    c = fit_coefficients(1j * k, F, found, real_type=False)
    assert np.iscomplexobj(c)
    np.testing.assert_allclose(partial_fraction_basis(1j * k, found, real_type=False) @ c, F, atol=1e-9)


def test_poles_are_stable_and_weights_keep_a_zero_element_out():
    rng = np.random.default_rng(3)
    k = np.linspace(0.05, 2.0, 20)
    F, _ = _samples(k, np.array([-0.3, -1.0]), rng, m=2)
    F[:, 1] = 0.0  # an uncoupled element
    F += 1e-6 * rng.standard_normal(F.shape)  # noise: relocation must not place unstable poles
    found, _, _ = relocate_poles(1j * k, F, log_spaced_poles(k, 3), weights=np.array([1.0, 0.0, 1.0, 1.0]))
    assert found.size == 3 and np.all(found.real < 0)


@pytest.mark.parametrize("n", [0, 1, 5])
def test_basis_columns_and_derivative(n):
    k = np.linspace(0.0, 1.0, 7)
    poles = log_spaced_poles(np.array([0.1, 1.0]), n)
    phi = partial_fraction_basis(1j * k, poles)
    assert phi.shape == (7, 3 + n)
    h = 1e-6
    d = partial_fraction_basis(1j * k, poles, derivative=True)
    fd = (partial_fraction_basis(1j * k + h, poles) - partial_fraction_basis(1j * k - h, poles)) / (2 * h)
    np.testing.assert_allclose(d, fd, rtol=1e-6, atol=1e-8)
