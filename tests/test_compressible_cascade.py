"""Compressible flat-plate cascade: limits (M -> 0, Prandtl-Glauert, large gap), acoustic resonance, numerics."""

import numpy as np
import pytest

from _possio import dlm_strip, possio_plate
from flutter.aero.cascade import FlatPlateCascade
from flutter.aero.compressible_cascade import (CascadeTable, CompressibleCascade, _lerch,
                                               compressible_cascade_coefficients, cut_on_frequency, cut_on_modes,
                                               resonant_phase_angles)
from flutter.aero.theodorsen import section_matrix, theodorsen

CONFIGS = [  # (s/c, stagger deg, sigma)
    (1.0, 0.0, 1.0), (1.0, 40.0, 2.0), (0.8, -30.0, np.pi), (1.5, 30.0, 0.0), (1.0, 60.0, 0.05), (0.7, 50.0, 5.5),
]


def theodorsen_coefficients(k, a):
    A = section_matrix(1j * np.asarray(k, dtype=float), a, C=theodorsen(k))
    CL = np.stack([-np.pi * A[..., 0, 0], np.pi * A[..., 0, 1]], -1)
    CM = np.stack([0.5 * np.pi * A[..., 1, 0], -0.5 * np.pi * A[..., 1, 1]], -1)
    return np.stack([CL, CM], -2)


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


# ------------------------------------------------------------------ limits
@pytest.mark.parametrize("s_c, stagger_deg, sigma", CONFIGS)
def test_mach_zero_is_the_incompressible_lattice(s_c, stagger_deg, sigma):
    # another discretisation (lumped pressures with exact per-element wakes, duct modes) of
    # the flow of the vortex lattice: all four coefficients within 1e-3, k <= 2
    k = np.array([0.0, 0.1, 0.5, 1.0, 2.0])
    xi = np.radians(stagger_deg)
    ref = FlatPlateCascade(s_c, xi).coefficients(k, [sigma], pitch_axis=-0.3)[:, 0]
    for M in (0.0, 1e-3):
        C = CompressibleCascade(s_c, xi, M).coefficients(k, [sigma], pitch_axis=-0.3)[:, 0]
        assert rel(C, ref) < 1e-3, M


@pytest.mark.parametrize("M", [0.3, 0.5, 0.8])
@pytest.mark.parametrize("s_c, stagger_deg, sigma", [(1.0, 0.0, 1.0), (1.0, 40.0, 2.0), (0.8, -30.0, np.pi),
                                                     (1.5, 57.0, 5.0)])
def test_steady_prandtl_glauert(M, s_c, stagger_deg, sigma):
    # k = 0, sigma != 0: the cascade stretched by 1/beta along the flow in incompressible flow,
    # gap s B/beta, stagger tan(xi') = tan(xi)/beta, all loads divided by beta
    xi = np.radians(stagger_deg)
    beta, B = np.sqrt(1 - M * M), np.sqrt(1 - (M * np.cos(xi)) ** 2)
    C = CompressibleCascade(s_c, xi, M).coefficients([0.0], [sigma], pitch_axis=-0.2)[0, 0]
    ref = FlatPlateCascade(s_c * B, np.arctan(np.tan(xi) / beta)).coefficients([0.0], [sigma], pitch_axis=-0.2)[0, 0]
    assert rel(C, ref / beta) < 1e-3
    assert abs(C[0, 0]) < 1e-12  # no plunge force in steady flow


def test_possio_reference_reduces_to_theodorsen():
    # the independent isolated-plate solver of tests/_possio.py at M -> 0
    k = np.array([0.1, 0.5, 1.0, 2.0])
    P = np.array([possio_plate(kk, 1e-6, -0.3, n=48) for kk in k])
    assert rel(P, theodorsen_coefficients(k, -0.3)) < 1e-4


def test_possio_reference_against_panelaero_dlm():
    # two independent solutions of the isolated compressible plate: the real-space Possio
    # kernel with Gauss-Jacobi collocation, and panelaero's doublet lattice on a rectangular
    # wing of span 200 semichords (mid-span strip, 12 chordwise boxes). The DLM's own
    # discretisation error is about 1e-2 here (against Theodorsen at M = 0: 6e-3 at k = 0.5,
    # 1.5e-2 at k = 1; it decreases slowly with the boxes), hence the 2e-2 bound.
    k, M = 0.3, 0.5
    assert rel(dlm_strip(k, M, n_chord=12, width=0.25, growth=1.15, half_span=100.0), possio_plate(k, M)) < 2e-2


def sigma_mean(cas, k, n_gauss=6):
    """(1/2 pi) int C(sigma) d sigma: the reference blade's load with the other blades at rest.

    Gauss-Legendre between the two resonant angles, with the substitution that makes the
    square-root cusps there smooth.
    """
    edges = np.concatenate([[0.0], cas.resonant_phase_angles([k])[0], [2 * np.pi]])
    x, w = np.polynomial.legendre.leggauss(n_gauss)
    th, wth = (x + 1) * np.pi / 2, w * np.pi / 2
    sig, wt = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sig.append(a + (b - a) * (1 - np.cos(th)) / 2)
        wt.append(wth * (b - a) * np.sin(th) / 2)
    sig, wt = np.concatenate(sig), np.concatenate(wt)
    C = cas.coefficients([k], sig)[0]
    return np.einsum("s,sij->ij", wt, C) / (2 * np.pi)


@pytest.mark.parametrize("k, stagger_deg", [(0.2, 0.0), (0.5, 0.0), (1.0, 0.0), (0.5, 30.0)])
def test_large_gap_is_the_isolated_plate(k, stagger_deg):
    # In compressible flow the neighbours' acoustic field decays like r^-1/2 and resonances fill
    # the sigma axis as the gap grows: at a fixed sigma the interference falls off only like
    # (M k t / beta)^-1/2. The mean over sigma removes the neighbours' motion (blade 0 moves,
    # the others are at rest); what is left (their reflections) falls off like 1/gap, and at
    # s/c = 20 the cascade is the isolated plate within 1e-2.
    M = 0.5
    cas = CompressibleCascade(20.0, np.radians(stagger_deg), M, n_panels=100)
    assert rel(sigma_mean(cas, k), possio_plate(k, M)) < 1e-2


# ------------------------------------------------------------------ resonance
def test_cut_on_closed_form_against_dispersion_relation():
    # independent route: the roots mu of the dispersion quadratic (Eq. 2) become real (a
    # propagating pair) exactly between the closed-form resonant angles
    s_c, xi, M, k = 1.3, np.radians(35.0), 0.6, 1.7
    t, c, s = 2 * s_c, np.cos(xi), np.sin(xi)
    res = resonant_phase_angles([k], s_c, xi, M)[0]
    assert res.size == 2

    def propagating(sigma, m):
        q = (sigma + 2 * np.pi * m) / t
        om = k + q * s
        mu = np.roots([1 - (M * c) ** 2, -2 * M * M * c * om, q * q - M * M * om * om])
        return np.abs(mu.imag).max() < 1e-9 * np.abs(mu).max()

    grid = np.linspace(0.0, 2 * np.pi, 601)[:-1]
    for m in range(-3, 4):
        flags = np.array([propagating(x, m) for x in grid])
        flips = grid[1:][np.diff(flags.astype(int)) != 0]
        for f in flips:  # every change of state of every mode happens at a closed-form angle
            assert np.min(np.abs(np.angle(np.exp(1j * (f - res))))) < 2 * np.pi / 600 + 1e-12
        # and the closed-form cut-on frequency is where mode m starts to propagate at sigma = grid[7]
        kc = cut_on_frequency(grid[7], m, s_c, xi, M)
        q = (grid[7] + 2 * np.pi * m) / t
        for kk, expect in ((kc * (1 - 1e-6), False), (kc * (1 + 1e-6), True)):
            om = kk + q * s
            assert ((np.sqrt(1 - (M * c) ** 2) * q) ** 2 < (M * om) ** 2) == expect
    assert set(cut_on_modes(k, 0.4, s_c, xi, M)) == {m for m in range(-5, 6) if cut_on_frequency(0.4, m, s_c, xi, M) < k}


def sqrt_law(C, C0, delta):
    """|C(x0 + delta) - C(x0)| / sqrt(delta), relative to |C(x0)|."""
    return np.abs(C - C0).max(axis=(-2, -1)) / np.sqrt(delta) / np.abs(C0).max()


def test_loads_finite_and_continuous_at_resonance_in_sigma():
    # at a closed-form resonant angle the loads are finite and have a square-root branch
    # point: |C(sigma_r +- delta) - C(sigma_r)| / sqrt(delta) tends to a finite constant; at
    # an ordinary angle the change is linear in delta
    s_c, xi, M, k = 1.0, np.radians(30.0), 0.5, 1.2
    cas = CompressibleCascade(s_c, xi, M, n_panels=100)
    deltas = np.array([1e-10, 1e-8, 1e-6])
    for sig_r in cas.resonant_phase_angles([k])[0]:
        C = cas.coefficients([k], np.concatenate([[sig_r], sig_r - deltas, sig_r + deltas]))[0]
        assert np.all(np.isfinite(C))
        for side in (C[1:4], C[4:]):
            law = sqrt_law(side, C[0], deltas)
            assert 1e-3 < law.min() and law.max() < 1.05 * law.min()  # a genuine, finite sqrt cusp
    ordinary = 0.5 * sum(cas.resonant_phase_angles([k])[0])
    C = cas.coefficients([k], ordinary + np.array([0.0, 1e-6, 1e-4]))[0]
    ratio = np.abs(C[2] - C[0]).max() / np.abs(C[1] - C[0]).max()
    assert 90.0 < ratio < 110.0


def test_loads_finite_and_continuous_at_cut_on_in_k():
    cas = CompressibleCascade(1.2, np.radians(45.0), 0.6, n_panels=80)
    sigma = 2.0
    kc = cas.cut_on_frequency(sigma, 0)
    deltas = np.array([1e-10, 1e-8, 1e-6])
    C = cas.coefficients(kc + np.concatenate([[0.0], -deltas, deltas]), [sigma])[:, 0]
    assert np.all(np.isfinite(C))
    for side in (C[1:4], C[4:]):
        law = sqrt_law(side, C[0], deltas)
        assert 1e-3 < law.min() and law.max() < 1.05 * law.min()
    # the Woodbury split (resonant mode solved apart) and the plain solve agree off resonance
    plain = CompressibleCascade(1.2, np.radians(45.0), 0.6, n_panels=80, resonance_width=1e-12)
    k = kc + np.array([-1e-4, 1e-4, 1e-2])
    assert np.allclose(plain.coefficients(k, [sigma]), cas.coefficients(k, [sigma]), rtol=1e-10, atol=1e-12)


def test_resonant_mode_decouples_from_the_blade_loading():
    # at cut-on the lumped lifts become orthogonal to the resonant mode, whose amplitude stays finite
    s_c, xi, M, k = 1.0, 0.0, 0.5, 1.0
    cas = CompressibleCascade(s_c, xi, M, n_panels=80, extrapolate=False)
    sig_r = cas.resonant_phase_angles([k])[0][0]
    modes = cas.duct_modes([k], sig_r, np.arange(-3, 4))
    m = int(np.argmin(np.abs(modes.gamma[0])))
    assert abs(modes.gamma[0, m]) < 1e-6
    q = modes.q[m]
    kx0 = (q * np.sin(xi) + k * M * M * np.cos(xi) ** 2) / (1 - (M * np.cos(xi)) ** 2)
    loads = cas.loads([k], sig_r)[0]
    proj = np.abs(loads @ np.exp(-1j * kx0 * cas.x_load)) / np.abs(loads).sum(axis=1)
    off = cas.loads([k], sig_r + 0.2)[0]
    proj_off = np.abs(off @ np.exp(-1j * kx0 * cas.x_load)) / np.abs(off).sum(axis=1)
    assert proj.max() < 1e-5 < proj_off.min()


def test_table_carries_the_resonance_data():
    cas = CompressibleCascade(1.0, np.radians(20.0), 0.5, n_panels=40)
    k = np.array([0.0, 0.5, 1.0, 2.0])
    sig = np.array([0.3, np.pi])
    tab = cas.table(k, sig)
    assert isinstance(tab, CascadeTable)
    assert np.array_equal(tab.C, cas.coefficients(k, sig))
    for i, kk in enumerate(k):
        for j, s in enumerate(sig):
            assert tab.n_cut_on[i, j] == cut_on_modes(kk, s, 1.0, np.radians(20.0), 0.5).size
        assert np.allclose(tab.resonant_sigma[i], resonant_phase_angles([kk], 1.0, np.radians(20.0), 0.5)[0])
    for j, s in enumerate(sig):
        ks = tab.cut_on_k[j]
        assert np.all(np.diff(ks) >= 0) and np.all(ks <= k.max())
        for kk in ks:
            m = cut_on_modes(kk * 1.001, s, 1.0, np.radians(20.0), 0.5)
            assert any(abs(cut_on_frequency(s, mm, 1.0, np.radians(20.0), 0.5) - kk) < 1e-12 for mm in m)
    assert tab.n_cut_on[0].sum() == 0 and tab.n_cut_on[-1].max() >= 1


def test_in_phase_plane_wave():
    # sigma = 0: the plane duct mode propagates at every k > 0; its amplitude stays finite as
    # k -> 0+ (the table's k = 0 value is that limit), and with M -> 0 it disappears
    cas = CompressibleCascade(1.0, np.radians(40.0), 0.5, n_panels=80)
    C = cas.coefficients([0.0, 1e-7, 1e-3], [0.0])[:, 0]
    assert np.all(np.isfinite(C))
    assert rel(C[1], C[0]) < 1e-5
    assert cas.duct_modes([1e-3], 0.0, [0]).cut_on[0, 0]


# ------------------------------------------------------------------ properties
def test_zero_stagger_symmetry_and_steady_reality():
    cas = CompressibleCascade(0.9, 0.0, 0.6, n_panels=60)
    sig = np.radians([20.0, 75.0, 140.0, 180.0])
    k = [0.0, 0.3, 1.4]
    assert np.allclose(cas.coefficients(k, sig), cas.coefficients(k, -sig), rtol=1e-9, atol=1e-11)
    st = CompressibleCascade(0.9, np.radians(50.0), 0.6, n_panels=60)
    assert np.allclose(st.coefficients([0.0], -sig), np.conj(st.coefficients([0.0], sig)), atol=1e-11)
    assert np.abs(st.coefficients([0.3], sig) - st.coefficients([0.3], -sig)).max() > 0.1


def test_plunge_always_damped():
    # pure bending: the flow absorbs energy (-Im C_Lh > 0) at every phase angle, also where
    # duct modes radiate
    sig = np.radians(np.arange(-180.0, 180.0, 15.0))
    cas = CompressibleCascade(1.0, np.radians(30.0), 0.7, n_panels=60)
    C = cas.coefficients([0.1, 0.5, 2.0], sig)
    assert np.all(-C[:, :, 0, 0].imag > 0)


def test_panel_convergence():
    k, sig = [0.5, 2.0], [1.0]
    C = [CompressibleCascade(1.0, 0.3, 0.5, n_panels=n).coefficients(k, sig, pitch_axis=-0.2) for n in (50, 100, 200)]
    d = [np.abs(C[i + 1] - C[i]).max() for i in range(2)]
    assert d[1] < 0.4 * d[0]  # second order after Richardson extrapolation
    assert d[1] / np.abs(C[-1]).max() < 2e-3


@pytest.mark.parametrize("s_c, stagger_deg, M, sigma, kmax", [
    (1.0, 0.0, 0.5, 1.0, 2.0), (2.3, 59.0, 0.5, 2 * np.pi / 22, 2.3), (0.8, 36.0, 0.5, 0.0, 2.3),
    (1.5, 29.0, 0.9, 1.0, 1.0), (1.0, 69.0, 0.7, 3.0, 3.0), (5.0, 17.0, 0.3, 1.0, 1.0)])
def test_series_tail_matches_the_exact_mode_sums(s_c, stagger_deg, M, sigma, kmax):
    # the k-independent series in u = k/q with the Lerch transcendent against every duct mode
    # summed exactly for each k
    k = np.linspace(0.0, kmax, 7)
    fast = CompressibleCascade(s_c, np.radians(stagger_deg), M, n_panels=100, extrapolate=False)
    exact = CompressibleCascade(s_c, np.radians(stagger_deg), M, n_panels=100, extrapolate=False)
    exact._series = False
    Kf, Ke = fast._kernel(k, sigma)[0], exact._kernel(k, sigma)[0]
    assert np.abs(Kf - Ke).max() < 1e-8 * np.abs(Ke).max()


def test_lerch_transcendent_against_direct_sums():
    z = np.array([np.exp(-0.005 + 0.003j), np.exp(-0.5 + 2.9j), np.exp(-1.2 - 3.1j), np.exp(-3 + 1j), 0.2 + 0.1j,
                  np.exp(-0.05 + 3.6j)])
    n = np.arange(20000)  # |z|^n < e^-80
    zn = z[:, None] ** n[None, :]
    for a in (0.5, 1.0, 1.49):
        got = _lerch(z, 9, a)
        for s in (0, 1, 2, 5, 9):
            assert np.allclose(got[s], zn @ (n + a) ** -float(s), rtol=1e-10, atol=1e-12)


def test_function_matches_class_and_bad_input():
    C = compressible_cascade_coefficients([0.4], [1.0], 1.2, 0.2, 0.4, pitch_axis=0.1, n_panels=40)
    D = CompressibleCascade(1.2, 0.2, 0.4, n_panels=40).coefficients([0.4], [1.0], pitch_axis=0.1)
    assert np.array_equal(C, D)
    for kwargs, match in [(dict(mach=1.0), "mach"), (dict(mach=-0.1), "mach"), (dict(mach="x"), "mach"),
                          (dict(mach=0.5, gap_chord=0.0), "gap_chord"), (dict(mach=0.5, stagger=2.0), "stagger"),
                          (dict(mach=0.5, n_panels=41), "n_panels"),
                          (dict(mach=0.5, n_panels=40.0), "n_panels must be an integer"), (dict(mach=True), "mach")]:
        args = dict(gap_chord=1.0, stagger=0.0) | kwargs
        with pytest.raises(ValueError, match=match):
            CompressibleCascade(**args)
    cas = CompressibleCascade(1.0, 0.0, 0.5, n_panels=20)
    with pytest.raises(ValueError, match="k must be"):
        cas.coefficients([-0.1], [0.0])
    with pytest.raises(ValueError, match="sigma"):
        cas.coefficients([0.1], [np.nan])
    with pytest.raises(ValueError, match="pitch_axis"):
        cas.coefficients([0.1], [0.0], pitch_axis=np.inf)
    with pytest.raises(ValueError, match="modes"):
        cas.duct_modes([0.1], 0.0, [0.5])
