"""Flat-plate cascade vortex lattice against closed forms, Theodorsen and brute-force sums."""

import numpy as np
import pytest

from flutter.aero.cascade import FlatPlateCascade, cascade_coefficients, reduce_phase_angle
from flutter.aero.theodorsen import section_matrix, theodorsen


def theodorsen_coefficients(k, a):
    """Isolated plate in the cascade's convention (h up, lift and moment on the chord)."""
    A = section_matrix(1j * np.asarray(k, dtype=float), a, C=theodorsen(k))
    CL = np.stack([-np.pi * A[..., 0, 0], np.pi * A[..., 0, 1]], -1)
    CM = np.stack([0.5 * np.pi * A[..., 1, 0], -0.5 * np.pi * A[..., 1, 1]], -1)
    return np.stack([CL, CM], -2)


@pytest.mark.parametrize("sigma", [np.pi, 0.5 * np.pi, 0.0])
def test_large_gap_is_theodorsen(sigma):
    # s/c = 200: interference ~ (c/s)^2 and the neighbours' wakes ~ exp(-2 k s/c): negligible
    k = np.array([0.2, 0.5, 1.0, 2.0, 4.0])
    a = -0.4
    C = FlatPlateCascade(200.0, 0.0, wake_chords=120.0).coefficients(k, [sigma], pitch_axis=a)[:, 0]
    T = theodorsen_coefficients(k, a)
    rel = np.abs(C - T) / np.abs(T)
    assert rel.max() < 5e-3
    # and much better than the bound at the default 200 panels (Richardson extrapolated)
    assert rel.max() < 1e-3


def test_large_gap_staggered_steady_is_isolated():
    C = FlatPlateCascade(200.0, np.radians(50.0), wake_chords=200.0).coefficients([0.0, 0.3], [2.0])[:, 0]
    T = theodorsen_coefficients([0.0, 0.3], 0.0)
    assert np.abs(C - T).max() / np.abs(T).max() < 5e-3


@pytest.mark.parametrize("s_c", [0.5, 1.0, 2.0])
def test_steady_unstaggered_conformal_mapping(s_c):
    f = 2 * s_c / np.pi * np.tanh(np.pi / (2 * s_c))
    cas = FlatPlateCascade(s_c, 0.0)
    cl, cm = cas.steady_mean_flow(pitch_axis=-0.5)
    assert cl / (2 * np.pi * f) == pytest.approx(1.0, abs=5e-3)
    # the table's k -> 0 value at sigma = 0 refers the incidence to the inlet flow: the
    # bound row adds -Gamma/(2s) of normal velocity on the blade, Gamma = pi c U f (alpha - Gamma / (2 s U))
    C0 = cas.coefficients([0.0], [0.0])[0, 0]
    f_inlet = f / (1 + np.pi * f / (2 * s_c))
    assert C0[0, 1].real / (2 * np.pi * f_inlet) == pytest.approx(1.0, abs=5e-3)
    # and it is the limit of small k
    C1 = cas.coefficients([1e-4], [0.0])[0, 0]
    assert abs(C1[0, 1] - C0[0, 1]) < 2e-3 * abs(C0[0, 1])


def weinig_factor(s_c, stagger):
    """Steady lift of a flat-plate cascade over 2 pi sin(alpha_m), by Weinig's conformal mapping.

    Independent reference: the exterior of the unit circle maps onto one blade passage by
    z = (s/2pi)[e^{i xi} ln((a + zeta)/(a - zeta)) + e^{-i xi} ln((zeta + 1/a)/(zeta - 1/a))]
    (far upstream zeta = -a, downstream +a; the circle -> the plate on the real axis,
    gap i s e^{i xi}). The flow: uniform streams w1, w2 at +-a, their circle-theorem images
    and a vortex at the origin; circulation and Kutta condition at the trailing edge fix it.
    """
    from scipy.optimize import brentq

    s, alpha = 1.0, 1e-3
    th = np.linspace(0.0, 2 * np.pi, 20001)

    def plate(a):
        z = (s / np.pi) * np.real(np.exp(1j * stagger) * np.log((a + np.exp(1j * th)) / (a - np.exp(1j * th))))
        return z.max() - z.min(), th[np.argmax(z)]

    a = np.exp(brentq(lambda la: plate(np.exp(la))[0] - s / s_c, 1e-6, 20.0))
    dz = lambda z: (s / (2 * np.pi)) * (np.exp(1j * stagger) * (1 / (z + a) + 1 / (a - z))  # noqa: E731
                                      + np.exp(-1j * stagger) * (1 / (z + 1 / a) - 1 / (z - 1 / a)))
    t0 = plate(a)[1]
    t_te = brentq(lambda t: np.real(dz(np.exp(1j * t)) * 1j * np.exp(1j * t)), t0 - 1e-3, t0 + 1e-3, xtol=1e-15)
    z_te = np.exp(1j * t_te)
    wm = np.exp(-1j * alpha)
    tdir = np.conj(1j * np.exp(1j * stagger))
    circle = np.exp(1j * th[:-1])

    def residual(G, kappa):  # G: counter-clockwise blade circulation
        w1, w2 = wm - G / (2 * s) * tdir, wm + G / (2 * s) * tdir
        A, B = (s / (2 * np.pi)) * np.exp(1j * stagger) * w1, (s / (2 * np.pi)) * np.exp(1j * stagger) * w2
        dF = lambda z: (A / (z + a) - B / (z - a) + np.conj(A) / (z + 1 / a) - np.conj(B) / (z - 1 / a)  # noqa: E731
                        + (np.conj(B) - np.conj(A) + 1j * kappa) / z)
        circ = np.real(np.sum(dF(circle) * 1j * circle) * (2 * np.pi / circle.size))
        return np.array([circ - G, dF(z_te).real, dF(z_te).imag])

    r0 = residual(0.0, 0.0)
    M = np.column_stack([residual(1.0, 0.0) - r0, residual(0.0, 1.0) - r0])
    G = np.linalg.lstsq(M, -r0, rcond=None)[0][0]
    return -G / (np.pi * (s / s_c) * np.sin(alpha))


def test_weinig_reference_reduces_to_tanh():
    for s_c in (0.5, 2.0):
        assert weinig_factor(s_c, 0.0) == pytest.approx(2 * s_c / np.pi * np.tanh(np.pi / (2 * s_c)), rel=1e-9)


@pytest.mark.parametrize("s_c, stagger_deg", [(0.5, 30.0), (1.0, 45.0), (1.0, 60.0), (2.0, 75.0), (0.75, -40.0)])
def test_steady_staggered_against_weinig(s_c, stagger_deg):
    cl = FlatPlateCascade(s_c, np.radians(stagger_deg)).steady_mean_flow()[0]
    assert cl / (2 * np.pi) == pytest.approx(weinig_factor(s_c, np.radians(stagger_deg)), rel=5e-4)


def test_steady_staggered_trends():
    # Weinig's cascade factor (mean-flow reference) rises with the stagger at fixed s/c,
    # from the tanh value at zero stagger, and tends to 1 as s/c grows at any stagger
    s_c = 1.0
    f0 = 2 * s_c / np.pi * np.tanh(np.pi / (2 * s_c))
    vals = [FlatPlateCascade(s_c, np.radians(x)).steady_mean_flow()[0] / (2 * np.pi) for x in (0, 30, 60)]
    assert vals[0] == pytest.approx(f0, rel=1e-3)
    assert np.all(np.diff(vals) > 0)
    far = [FlatPlateCascade(x, np.radians(45.0)).steady_mean_flow()[0] / (2 * np.pi) for x in (2.0, 8.0, 32.0)]
    assert np.all(np.diff(np.abs(np.array(far) - 1.0)) < 0) and abs(far[-1] - 1.0) < 2e-3


def test_row_sum_closed_form_against_direct_sum():
    cas = FlatPlateCascade(1.0, 0.3, n_panels=10, extrapolate=False)
    u = np.array([0.3 + 0.2j, -0.7 - 0.4j, 1.2 + 0.05j, 0.4 - 1.5j])
    j = np.arange(-200000, 200001)
    for sigma in [np.pi, 1.0, 5.5]:
        direct = (np.exp(1j * j * sigma)[None, :] / (u[:, None] - j[None, :])).sum(axis=1)
        assert np.allclose(cas._row_sum(u, sigma), direct, atol=1e-4)
    direct0 = (1.0 / (u[:, None] - j[None, :])).sum(axis=1)  # symmetric sum
    assert np.allclose(cas._row_sum(u, 0.0), direct0, atol=1e-4)


def test_row_sum_far_field_does_not_overflow():
    cas = FlatPlateCascade(1.0, 0.0, n_panels=10, extrapolate=False)
    u = np.array([0.2 + 400j, 0.2 - 400j])
    out = cas._row_sum(u, 1.0)
    assert np.all(np.isfinite(out)) and np.abs(out).max() < 1e-100
    assert np.allclose(cas._row_sum(u, 0.0), [-1j * np.pi, 1j * np.pi])


def test_zero_stagger_symmetry_in_sigma():
    sig = np.radians([20.0, 75.0, 140.0, 180.0])
    cas = FlatPlateCascade(0.8, 0.0, n_panels=100)
    k = [0.0, 0.2, 1.5]
    assert np.allclose(cas.coefficients(k, sig), cas.coefficients(k, -sig), rtol=1e-10, atol=1e-12)
    # with stagger the symmetry is broken (travelling-wave direction matters)
    cs = FlatPlateCascade(0.8, np.radians(40.0), n_panels=100)
    assert np.abs(cs.coefficients([0.2], sig) - cs.coefficients([0.2], -sig)).max() > 0.1


def test_phase_angle_periodic():
    cas = FlatPlateCascade(1.0, 0.4, n_panels=60)
    assert np.allclose(cas.coefficients([0.7], [0.5]), cas.coefficients([0.7], [0.5 + 4 * np.pi]))
    assert reduce_phase_angle(2 * np.pi) == 0.0


def test_wake_converges_to_exact_tail():
    # far_wake=True sums the infinite wake: independent of where the direct sum stops;
    # a truncated wake converges to it as its length grows
    k, sig = [0.3], [0.4]
    ref = FlatPlateCascade(1.0, 0.5, n_panels=100, wake_chords=1.0).coefficients(k, sig)
    alt = FlatPlateCascade(1.0, 0.5, n_panels=100, wake_chords=7.0).coefficients(k, sig)
    assert np.abs(alt - ref).max() < 1e-10 * np.abs(ref).max()
    errs = [np.abs(FlatPlateCascade(1.0, 0.5, n_panels=100, wake_chords=L, far_wake=False)
                   .coefficients(k, sig) - ref).max() for L in (2.0, 8.0, 32.0)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-3 * np.abs(ref).max()


def test_panel_convergence_second_order():
    k, sig = [0.5, 2.0], [1.0]
    C = [FlatPlateCascade(1.0, 0.3, n_panels=n).coefficients(k, sig, pitch_axis=-0.2) for n in (50, 100, 200, 400)]
    d = [np.abs(C[i + 1] - C[i]).max() for i in range(3)]
    assert d[2] < 0.3 * d[1] < 0.3**2 * d[0] * 1.5
    assert d[2] / np.abs(C[-1]).max() < 1e-3


def test_sigma_zero_limit():
    cas = FlatPlateCascade(1.0, 0.6, n_panels=100)
    # k > 0: continuous at sigma = 0 from both sides (Kelvin: zero total circulation)
    C = cas.coefficients([0.3], [0.0, 1e-6, -1e-6])[0]
    assert np.abs(C[1:] - C[0]).max() < 1e-4
    # k = 0: the limit sigma -> 0 is not the sigma = 0 value (starting vortex at infinity)
    C0 = cas.coefficients([0.0], [0.0, 1e-6])[0]
    assert abs(C0[1, 0, 1] - C0[0, 0, 1]) > 0.1 * abs(C0[0, 0, 1])
    # plunge at k = 0 produces nothing (no motion-induced incidence)
    assert np.abs(C0[:, :, 0]).max() < 1e-12


def test_pitch_damping_sign_change():
    # torsional flutter of a lightly loaded staggered cascade pitching about mid-chord: the
    # aerodynamic damping -Im(C_Malpha) is negative for a band of phase angles at low k,
    # positive for all of them at higher k, and never negative for the isolated plate
    sig = np.radians(np.arange(-180.0, 180.0, 10.0))
    cas = FlatPlateCascade(1.0, np.radians(45.0), n_panels=100)
    low = -cas.coefficients([0.1], sig)[0, :, 1, 1].imag
    high = -cas.coefficients([1.0], sig)[0, :, 1, 1].imag
    assert low.min() < -0.1 and low.max() > 0.1
    unstable = sig[low < 0]
    assert np.all(unstable > 0)  # the band is on one side of sigma = 0 (one wave direction)
    assert high.min() > 0.1
    iso = -theodorsen_coefficients([0.1, 1.0], 0.0)[:, 1, 1].imag
    assert np.all(iso > 0)


def test_plunge_damping_positive():
    # pure bending: the fluid always absorbs energy, work ~ -Im(C_Lh) < 0 for every sigma
    sig = np.radians(np.arange(-180.0, 180.0, 15.0))
    cas = FlatPlateCascade(1.0, np.radians(30.0), n_panels=100)
    C = cas.coefficients([0.1, 0.5, 2.0], sig)
    assert np.all(-C[:, :, 0, 0].imag > 0)


def test_speed_one_point():
    import time

    cas = FlatPlateCascade(1.0, 0.5)
    cas.coefficients([0.5], [1.0])  # warm-up only; timings belong to studies
    t = time.perf_counter()
    cas.coefficients([0.7], [1.3])
    assert time.perf_counter() - t < 5.0  # loose sanity guard, the target is in the study


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(gap_chord=0.0, stagger=0.0), "gap_chord"),
        (dict(gap_chord=-1.0, stagger=0.0), "gap_chord"),
        (dict(gap_chord=np.inf, stagger=0.0), "gap_chord"),
        (dict(gap_chord=1.0, stagger=np.pi / 2), "stagger"),
        (dict(gap_chord=1.0, stagger=-2.0), "stagger"),
        (dict(gap_chord=1.0, stagger=0.0, n_panels=1), "n_panels"),
        (dict(gap_chord=1.0, stagger=0.0, n_panels=51), "n_panels"),
        (dict(gap_chord=1.0, stagger=0.0, n_panels=50.0), "n_panels must be an integer"),
    ],
)
def test_bad_geometry(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FlatPlateCascade(**kwargs)


def test_bad_frequency_and_phase():
    cas = FlatPlateCascade(1.0, 0.0, n_panels=20)
    with pytest.raises(ValueError, match="k must be"):
        cas.coefficients([-0.1], [0.0])
    with pytest.raises(ValueError, match="k must be"):
        cas.coefficients([np.nan], [0.0])
    with pytest.raises(ValueError, match="sigma"):
        cas.coefficients([0.1], [np.inf])
    with pytest.raises(ValueError, match="pitch_axis"):
        cas.coefficients([0.1], [0.0], pitch_axis=np.nan)


def test_function_matches_class():
    C = cascade_coefficients([0.4], [1.0], gap_chord=1.2, stagger=0.2, pitch_axis=0.1, n_panels=40)
    D = FlatPlateCascade(1.2, 0.2, n_panels=40).coefficients([0.4], [1.0], pitch_axis=0.1)
    assert np.array_equal(C, D)


def test_steady_reality_condition():
    # a real motion has real loads: C(0, -sigma) = conj C(0, sigma), for any stagger
    sig = np.array([0.3, 1.7, 2.9])
    cas = FlatPlateCascade(0.9, np.radians(50.0), n_panels=80)
    assert np.allclose(cas.coefficients([0.0], -sig), np.conj(cas.coefficients([0.0], sig)), atol=1e-12)


def test_lu_fallback_when_levinson_fails(monkeypatch):
    import flutter.aero.cascade as mod

    ref = FlatPlateCascade(1.0, 0.4, n_panels=40).coefficients([0.0, 0.6], [1.0])
    monkeypatch.setattr(mod, "solve_toeplitz", lambda t, b: np.full(np.shape(b), np.nan, dtype=complex))
    alt = FlatPlateCascade(1.0, 0.4, n_panels=40).coefficients([0.0, 0.6], [1.0])
    assert np.allclose(alt, ref, rtol=1e-10, atol=1e-13)


def test_small_phase_angles_are_not_snapped_to_the_in_phase_case():
    # only angles within rounding of 2 pi m are sigma = 0; -1e-5 is 2 pi - 1e-5, not 0
    assert reduce_phase_angle(-1e-5) == pytest.approx(2 * np.pi - 1e-5, rel=1e-15)
    assert reduce_phase_angle(-1e-14) == 0.0
    cas = FlatPlateCascade(1.0, np.radians(30.0), n_panels=60)
    sig = np.array([1e-5])
    assert np.allclose(cas.coefficients([0.0], -sig), np.conj(cas.coefficients([0.0], sig)), atol=1e-9)
