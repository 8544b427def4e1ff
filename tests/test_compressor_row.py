"""The built-in compressor row: flow conditions, tables per phase number, consistency with the structure."""

import numpy as np
import pytest

from flutter.aero.cascade import FlatPlateCascade
from flutter.aero.compressible_cascade import CompressibleCascade, cut_on_frequency
from flutter.cases.compressor_row import compressor_row, inlet_density


@pytest.fixture(scope="module")
def case():
    return compressor_row(n_panels=60)  # compressible strips at the paper's M = 0.5


def test_inlet_conditions_match_paper():
    # paper Case 2: Mach 0.5 from 288 K / 101325 Pa gives 166 m/s
    rho, V = inlet_density(0.5, 288.0, 101325.0)
    T = 288.0 / 1.05
    assert V == pytest.approx(0.5 * np.sqrt(1.4 * 287.05 * T), rel=1e-12)
    assert V == pytest.approx(166.0, abs=0.1)
    assert rho == pytest.approx(101325.0 / 1.05**3.5 / (287.05 * T), rel=1e-12)
    with pytest.raises(ValueError, match="total_pressure"):
        inlet_density(0.5, 288.0, -1.0)


def test_defaults(case):
    assert case.n_blades == 22 and case.nominal_speed == 166.0
    assert case.speed_range == (100.0, 250.0)
    assert case.density == pytest.approx(inlet_density()[0])
    assert case.reference_length == pytest.approx(np.interp(case.reference_radius, case.geometry.radius,
                                                            case.geometry.chord))
    assert case.phase_angle(11) == pytest.approx(np.pi)
    assert case.mach == 0.5


def test_default_k_covers_speed_range(case):
    for n in (0, 1, 11):
        k = case.default_k(n)
        om = case.frequencies(n)
        assert k[0] == 0.0 and np.all(np.diff(k) > 0)
        k_needed = om * case.reference_length / np.array(case.speed_range)[:, None]  # (2, m)
        assert k[1] < k_needed.min() and k[-1] > k_needed.max()


def test_table_and_system_consistent(case):
    n = 2
    tab = case.gaf(n)
    system = case.system(n)
    assert tab.n_modes == system.K.shape[0] == case.n_modes
    assert tab.reference_length == system.reference_length == case.reference_length
    assert system.density == case.density
    assert tab.meta["phase_number"] == n
    omega, _ = system.in_vacuo()
    assert np.allclose(omega, case.frequencies(n), rtol=1e-8)


def test_table_equals_direct_hermitian_strip_sum(case):
    # independent route: U^H F(U) summed strip by strip with complex shapes (no real basis)
    n, k = 3, np.array([0.0, 0.6, 1.8])
    tab = case.gaf(n, k)
    h, al = case.blade_motion(n)
    g = case.geometry
    A = np.zeros((k.size, case.n_modes, case.n_modes), dtype=complex)
    for i in range(g.n_strips):
        c, b = g.chord[i], 0.5 * g.chord[i]
        cas = CompressibleCascade(g.gap()[i] / c, g.stagger[i], 0.5, n_panels=60)
        C = cas.coefficients(k * b / case.reference_length, [2 * np.pi * n / 22], pitch_axis=g.elastic_axis[i])[:, 0]
        lift = c * (C[:, 0, 0, None] * h[i] / b + C[:, 0, 1, None] * al[i])  # (nk, m)
        moment = c**2 * (C[:, 1, 0, None] * h[i] / b + C[:, 1, 1, None] * al[i])
        A -= g.strip_width[i] * (np.conj(h[i])[None, :, None] * lift[:, None, :]
                                 + np.conj(al[i])[None, :, None] * moment[:, None, :])
    assert np.allclose(tab.A, A, rtol=1e-10, atol=1e-14 * np.abs(A).max())


def test_first_bending_mode_aerodynamically_damped(case):
    # a bending-dominated mode loses energy to the flow at every phase angle: Im A_11 > 0
    for n in (0, 5, 11, 17):
        tab = case.gaf(n, np.array([0.0, 0.3, 1.0, 2.0]))
        assert np.all(tab.A[1:, 0, 0].imag > 0)


def test_phase_numbers_n_and_minus_n_differ_with_stagger(case):
    # the row is staggered: forward and backward travelling waves load the blade differently
    a = case.gaf(2, np.array([0.5])).A
    b = case.gaf(20, np.array([0.5])).A
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()


def test_bad_input(case):
    with pytest.raises(ValueError, match="phase number"):
        case.gaf(22)
    with pytest.raises(ValueError, match="count"):
        case.system(0, count=0)
    with pytest.raises(ValueError, match="k must be"):
        case.gaf(0, np.array([-0.1, 0.2]))
    with pytest.raises(ValueError, match="density"):
        compressor_row(density=-1.0)
    with pytest.raises(ValueError, match="speed_range"):
        compressor_row(speed_range=(250.0, 100.0))


def test_steady_tables_of_n_and_minus_n_are_conjugate(case):
    # U_{N-n} = conj(U_n) and real steady loads: A_{N-n}(0) = conj(A_n(0))
    a = case.gaf(4, np.array([0.0, 1.0])).A[0]
    b = case.gaf(18, np.array([0.0, 1.0])).A[0]
    assert np.allclose(b, np.conj(a), rtol=1e-9, atol=1e-12 * np.abs(a).max())


def test_real_basis_table_gives_complex_table(case):
    from flutter.cyclic import complex_mode_table

    k = np.array([0.0, 0.9])
    real = case.real_basis_gaf(5, k)
    assert real.n_modes == 2 * case.n_modes
    assert np.allclose(complex_mode_table(real).A, case.gaf(5, k).A, rtol=1e-12, atol=1e-15)


def test_kept_modes_select_sector_modes():
    from flutter.cases import compressor_row

    full = compressor_row(n_modes=4)
    blade = compressor_row(modes=(0, 2, 3))
    for n in (0, 1):
        np.testing.assert_allclose(blade.frequencies(n), full.frequencies(n)[[0, 2, 3]], rtol=1e-8)
        system, table = blade.system(n), blade.gaf(n)
        assert system.labels == table.labels == (f"n{n}m1", f"n{n}m3", f"n{n}m4")
        np.testing.assert_allclose(np.sqrt(np.diag(system.K).real), blade.frequencies(n), rtol=1e-8)
    with pytest.raises(ValueError, match="count must be None or 3"):
        blade.system(0, count=2)


def test_system_refuses_another_rotation_speed():
    case = compressor_row()
    assert case.system(0, rotation_speed=case.rotation_speed).n_modes == case.n_modes
    with pytest.raises(ValueError, match="differs from the case's"):
        case.system(0, rotation_speed=0.0)  # the tables are projected on the modes at the case's speed


def test_mach_zero_is_the_incompressible_lattice():
    # mach=0 keeps the previous model: the same strip sum with the vortex lattice
    inc = compressor_row(n_panels=40, mach=0)
    n, k = 1, np.array([0.0, 0.7])
    tab = inc.gaf(n, k)
    h, al = inc.blade_motion(n)
    g = inc.geometry
    A = np.zeros((k.size, inc.n_modes, inc.n_modes), dtype=complex)
    for i in range(g.n_strips):
        c, b = g.chord[i], 0.5 * g.chord[i]
        C = FlatPlateCascade(g.gap()[i] / c, g.stagger[i], n_panels=40).coefficients(
            k * b / inc.reference_length, [2 * np.pi * n / 22], pitch_axis=g.elastic_axis[i])[:, 0]
        lift = c * (C[:, 0, 0, None] * h[i] / b + C[:, 0, 1, None] * al[i])
        moment = c**2 * (C[:, 1, 0, None] * h[i] / b + C[:, 1, 1, None] * al[i])
        A -= g.strip_width[i] * (np.conj(h[i])[None, :, None] * lift[:, None, :]
                                 + np.conj(al[i])[None, :, None] * moment[:, None, :])
    assert np.allclose(tab.A, A, rtol=1e-10, atol=1e-14 * np.abs(A).max())
    assert tab.meta["mach"] == 0.0 and "cut_on" not in tab.meta


def test_tables_list_the_duct_mode_cut_on_frequencies(case):
    # phase number 1: the first duct mode of every strip cuts on at a low k (Eq. 6 of the
    # compressible cascade, in the table's k = omega c_ref / V)
    tab = case.gaf(1)
    g = case.geometry
    cut = tab.meta["cut_on"]
    assert tab.meta["mach"] == 0.5 and cut == sorted(cut, key=lambda e: e["k"])
    first = {e["strip"]: e["k"] for e in cut if e["mode"] == 0}
    assert sorted(first) == list(range(g.n_strips))
    for i, kk in first.items():
        kb = cut_on_frequency(case.phase_angle(1), 0, g.gap()[i] / g.chord[i], g.stagger[i], 0.5)
        assert kk == pytest.approx(kb * 2 * case.reference_length / g.chord[i], rel=1e-12)
        assert 0 < kk < tab.k[-1]
    assert all(0 < e["k"] <= tab.k[-1] for e in cut)


def test_compressibility_changes_the_tables(case):
    # same modes, M = 0.5 against M = 0: the Prandtl-Glauert-like rise of the steady loads,
    # and different unsteady ones
    inc = compressor_row(n_panels=60, mach=0)
    k = np.array([0.0, 1.0])
    a, b = case.gaf(2, k).A, inc.gaf(2, k).A
    assert np.allclose(case.system(2).K, inc.system(2).K)
    assert np.abs(a[0]).max() > np.abs(b[0]).max()
    assert np.abs(a - b).max() > 0.05 * np.abs(b).max()


def test_bad_mach():
    for bad in (1.0, -0.1, np.nan, "0.5", True):
        with pytest.raises(ValueError, match="mach"):
            compressor_row(mach=bad)
    for bad in (200.0, 201, 0):
        with pytest.raises(ValueError, match="n_panels"):
            compressor_row(n_panels=bad)
