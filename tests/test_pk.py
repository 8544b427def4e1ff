"""Double scanning (p-k), Eq. 44-47: flutter point, closed-form roots, complex systems, flags, bad input."""

import numpy as np
import pytest
from scipy.optimize import fsolve

import flutter
import rfa
from flutter.cases import typical_section

K_GRID = np.linspace(0.0, 2.0, 81)


def k_method_root(case, guess=(2.2, 0.65)):
    """Independent flutter root: real (V, omega) with det[K - w^2 M + q_d A(i w b / V)] = 0."""
    sys = case.system

    def residual(x):
        V, w = x
        A = case.gaf([w * sys.reference_length / V]).A[0]
        d = np.linalg.det(sys.K - w**2 * sys.M + sys.dynamic_pressure(V) * A) / np.linalg.det(sys.K)
        return [d.real, d.imag]

    V, w = fsolve(residual, guess, xtol=1e-13)
    assert np.allclose(residual([V, w]), 0, atol=1e-10)
    return V, w


def linear_table(A0, A1, k, c=1.0):
    return rfa.GAFTable(k, A0[None] + 1j * k[:, None, None] * A1[None], reference_length=c)


def quadratic_roots(system, A0, A1, V):
    """Exact roots of K + q A0 + p (C + q c/V A1) + p^2 M (what p-k must give for A linear in s)."""
    m, q, c = system.n_modes, system.dynamic_pressure(V), system.reference_length
    Minv = np.linalg.inv(system.M)
    H = np.block([[np.zeros((m, m)), np.eye(m)],
                  [-Minv @ (system.K + q * A0), -Minv @ (system.C + q * c / V * A1)]])
    return np.linalg.eigvals(H)


def test_flutter_point_against_k_method_and_published_value():
    case = typical_section()
    res = flutter.pk(case.system, case.gaf(K_GRID), np.linspace(1.5, 2.6, 23))
    assert res.converged.all() and res.in_range.all()
    Vf, wf = res.flutter_point()
    Vk, wk = k_method_root(case)
    assert abs(Vf / Vk - 1) < 5e-4 and abs(wf / wk - 1) < 5e-4
    assert abs(Vf / 2.1839 - 1) < 5e-4 and abs(wf / 0.6490 - 1) < 5e-4
    # the interpolated damping curve (no re-solve) is close but not on the grid
    Vi, wi = res.flutter_point(refine=False)
    assert abs(Vi / Vf - 1) < 1e-3 and not np.any(np.isclose(Vi, res.velocity, rtol=1e-6))
    assert res.divergence_point() is None  # 2.828 is beyond the sweep
    assert abs(res.divergence_point(within_range=False) - case.divergence_speed()) < 1e-9


def test_roots_satisfy_the_approximate_flutter_equation():
    case = typical_section()
    tab = case.gaf(K_GRID)
    res = flutter.pk(case.system, tab, np.linspace(0.8, 2.4, 9), tol=1e-12)
    s = case.system
    for i, V in enumerate(res.velocity):
        for j, p in enumerate(res.p[i]):
            k = abs(p.imag) * s.reference_length / V
            Pk, Qk = tab.interpolate_parts([k], method=res.info["interpolation"]["method"])
            Z = s.K + p * s.C + p**2 * s.M + s.dynamic_pressure(V) * (Pk[0] + p * s.reference_length / V * Qk[0])
            assert abs(np.linalg.det(Z)) < 1e-9 * abs(np.linalg.det(s.K))
    np.testing.assert_allclose(res.reduced_frequency, res.info["reduced_frequency"], rtol=1e-12)


@pytest.mark.parametrize("m", [3, 12])  # 12: roots followed by Rayleigh-quotient iteration
def test_linear_aerodynamics_gives_the_exact_quadratic_roots(m):
    rng = np.random.default_rng(1)
    L = rng.normal(size=(m, m))
    K = L @ L.T + m * np.eye(m)
    M = np.diag(np.linspace(0.5, 2.0, m))
    A0, A1 = 0.3 * rng.normal(size=(m, m)), 0.3 * rng.normal(size=(m, m)) + np.eye(m)
    system = flutter.AeroelasticSystem(K, M, reference_length=0.5, density=1.2)
    V = np.linspace(0.5, 2.0, 31)  # strided continuation plus the stacked solve in between
    res = flutter.pk(system, linear_table(A0, A1, np.linspace(0, 40, 11), c=0.5), V, tol=1e-13)
    assert res.converged.all() and res.in_range.all()
    for i, v in enumerate(V):
        exact = quadratic_roots(system, A0, A1, v)
        exact = exact[exact.imag > 0]
        np.testing.assert_allclose(np.sort_complex(res.p[i]), np.sort_complex(exact), rtol=1e-9)
    assert np.all(res.p.imag > 0)


def test_complex_system_tracks_both_travelling_directions():
    rng = np.random.default_rng(7)
    m = 2
    B = rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m))
    K = B @ B.conj().T + 2 * np.eye(m)
    M = np.eye(m) + 0.1 * np.array([[0, 1j], [-1j, 0]])
    A0 = 0.2 * (rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m)))
    A1 = np.eye(m) + 0.2 * (rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m)))
    system = flutter.AeroelasticSystem(K, M, reference_length=1.0, density=1.0)
    k = np.linspace(0, 20, 11)
    fwd = linear_table(A0, A1, k)
    back = rfa.GAFTable(k, np.conj(A0[None] - 1j * k[:, None, None] * A1[None]), reference_length=1.0)
    V = np.linspace(0.5, 1.5, 6)
    res = flutter.pk(system, fwd, V, backward_table=back, tol=1e-13)
    assert res.n_branches == 2 * m and list(res.direction) == [1, 1, -1, -1]
    for i, v in enumerate(V):
        exact = quadratic_roots(system, A0, A1, v)
        assert not np.allclose(np.sort_complex(exact), np.sort_complex(exact.conj()))  # no conjugate pairs
        got = res.p[i]
        for p in exact:
            assert np.min(np.abs(got - p)) < 1e-9 * abs(p)
    assert np.all(res.p[:, :m].imag > 0) and np.all(res.p[:, m:].imag < 0)
    with pytest.raises(ValueError, match="needs backward_table"):
        flutter.pk(system, fwd, V)
    with pytest.raises(ValueError, match="same reduced frequencies"):
        flutter.pk(system, fwd, V, backward_table=linear_table(A0, A1, k[:-1]))


def test_reduced_frequency_outside_the_table_is_flagged():
    case = typical_section()
    tab = case.gaf(np.linspace(0.1, 1.0, 19))
    V = np.linspace(0.3, 2.0, 18)
    with pytest.warns(RuntimeWarning, match="outside the table"):
        res = flutter.pk(case.system, tab, V)
    k = res.frequency * case.system.reference_length / V[:, None]
    np.testing.assert_array_equal(res.in_range, (k >= 0.1) & (k <= 1.0))
    assert not res.in_range[0].any() and res.in_range[-1].all()
    assert not res.ok[0].any()


def test_nonconvergence_is_flagged_not_hidden():
    case = typical_section()
    with pytest.warns(RuntimeWarning, match="did not converge"):
        res = flutter.pk(case.system, case.gaf(K_GRID), np.linspace(1.0, 2.0, 5), max_iter=4)
    assert 0 < (~res.converged).sum() < res.converged.size
    assert (res.iterations <= 4).all()
    # no converged root at all: no result, not "no flutter"
    with pytest.warns(RuntimeWarning, match="did not converge"), pytest.raises(flutter.NoDataError, match="0 converged"):
        flutter.pk(case.system, case.gaf(K_GRID), np.linspace(1.0, 2.0, 5), max_iter=1)


def test_branches_are_continuous_through_coalescence_and_real_roots():
    case = typical_section()
    V = np.linspace(0.5, 3.2, 271)
    # beyond flutter the plunge root is so damped (a > 1) that its p-k solution folds away
    # and the root falls onto the real axis (k = 0): a jump that must be reported
    with pytest.warns(RuntimeWarning, match="mode 1 .h/b. jumped at V = 2.26"):
        res = flutter.pk(case.system, case.gaf(K_GRID), V)
    assert res.converged.all()
    assert res.info["jumps"] == [(pytest.approx(2.26), 0)]
    jumps = np.abs(np.diff(res.p, axis=0))
    assert jumps[:, 1].max() < 0.01 and jumps[:175, 0].max() < 0.03  # steps of 0.01 in V: no swaps
    assert (res.frequency[176:, 0] == 0).all() and (res.frequency[:, 1] > 0.5).all()
    assert res.labels == ("mode 1 (h/b)", "mode 2 (theta)")


@pytest.mark.parametrize(
    "velocities, message",
    [([1.0, 0.5], "strictly increasing"), ([-1.0, 1.0], "> 0"), ([[1.0]], "1-D"), ([], "non-empty"),
     ([1.0, np.nan], "finite")],
)
def test_bad_velocities(velocities, message):
    case = typical_section()
    with pytest.raises(ValueError, match=message):
        flutter.pk(case.system, case.gaf(K_GRID), velocities)


def test_bad_tables_and_options():
    case = typical_section()
    tab3 = rfa.GAFTable([0.0, 1.0], np.ones((2, 3, 3)), reference_length=1.0)
    with pytest.raises(ValueError, match="3 x 3 matrices but the system has 2"):
        flutter.pk(case.system, tab3, [1.0])
    tab_c = rfa.GAFTable(K_GRID, case.gaf(K_GRID).A, reference_length=2.0)
    with pytest.raises(ValueError, match="reference lengths differ"):
        flutter.pk(case.system, tab_c, [1.0])
    with pytest.raises(ValueError, match="GAFTable"):
        flutter.pk(case.system, np.ones((3, 2, 2)), [1.0])
    with pytest.raises(ValueError, match="tol"):
        flutter.pk(case.system, case.gaf(K_GRID), [1.0], tol=0.0)
    with pytest.raises(ValueError, match="max_iter"):
        flutter.pk(case.system, case.gaf(K_GRID), [1.0], max_iter=0)
    with pytest.raises(ValueError, match="backward_table is for complex systems"):
        flutter.pk(case.system, case.gaf(K_GRID), [1.0], backward_table=case.gaf(K_GRID))


def test_complex_divergence_uses_the_complex_steady_matrix():
    m = 2
    K = np.array([[2.0, 0.3j], [-0.3j, 3.0]])
    A0 = -np.array([[1.0, 0.4 + 0.5j], [0.4 - 0.5j, 0.8]])  # Hermitian, complex: divergence-prone
    A1 = np.eye(m)
    system = flutter.AeroelasticSystem(K, np.eye(m), reference_length=1.0, density=1.0)
    k = np.linspace(0, 20, 11)
    back = rfa.GAFTable(k, np.conj(A0[None] - 1j * k[:, None, None] * A1[None]), reference_length=1.0)
    res = flutter.pk(system, linear_table(A0, A1, k), np.linspace(0.5, 3.0, 11), backward_table=back)
    lam = np.linalg.eigvals(np.linalg.solve(-A0, K)).real  # K x = q_d (-A0) x
    V_div = np.sqrt(2 * lam[lam > 0].min() / system.density)
    assert res.divergence_point() == pytest.approx(V_div, rel=1e-9)


def test_no_flutter_point_from_roots_outside_the_table():
    case = typical_section()
    short = case.gaf(np.linspace(0.0, 0.25, 6))  # the flutter root (k = 0.30) lies outside
    with pytest.warns(RuntimeWarning, match="outside the table"):
        res = flutter.pk(case.system, short, np.linspace(1.5, 2.5, 21))
    assert not res.in_range.all()
    for point in res.crossings():  # any crossing left is between roots inside the table
        i = int(np.searchsorted(res.velocity, point.velocity))
        assert res.ok[i - 1:i + 1, point.branch].all()
    assert res.flutter_point() is None


def test_rigid_branches_start_on_the_zero_root_and_the_short_period(free_section):
    """Free plunge and pitch both start at p = 0: the plunge must take the zero root and the pitch the short
    period, also when the short period's vector is mostly plunge (pitch in other units) and 2m >= 16 (the
    local Newton path). References: the same section in its own units with only its two modes (eigenvalues
    do not depend on units), and the p-k equation at the root's own k with Theodorsen's function there."""
    import warnings

    system, table, (plain, table0) = free_section
    V = np.linspace(0.5, 2.0, 7)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "p-k: .* outside the table", RuntimeWarning)  # uncoupled modes, k > 2
        res = flutter.pk(system, table, V)
    ref = flutter.pk(plain, table0, V)
    assert res.converged[:, :2].all() and ref.converged.all()
    np.testing.assert_allclose(res.eigenvalues[:, :2], ref.eigenvalues, rtol=1e-7, atol=1e-12)
    plunge, pitch = ref.eigenvalues[:, 0], ref.eigenvalues[:, 1]
    assert np.all(plunge == 0) and np.all(pitch.real < 0) and np.all(pitch.imag > 0.1)
    case, s0 = typical_section(a=-0.8, x_theta=0.1), plain
    p, c = pitch[0], s0.reference_length
    k = p.imag * c / V[0]
    A, q = case.gaf([k]).A[0], s0.dynamic_pressure(V[0])
    T = p**2 * s0.M + q * A.real + p * q * c / V[0] * A.imag / k
    assert np.linalg.svd(T, compute_uv=False)[-1] < 1e-6 * np.linalg.norm(T)


def test_a_branch_unstable_from_the_first_speed_is_reported_not_hidden():
    """Speeds that begin above the flutter speed (2.1839): no crossing, so no flutter point, but the summary
    and unstable_from_start name the branch."""
    case = typical_section()
    res = flutter.pk(case.system, case.gaf(K_GRID), np.linspace(2.3, 2.6, 7))
    assert res.flutter_point() is None
    [(j, label, v, p)] = res.unstable_from_start()
    assert v == 2.3 and p.real > 0 and p == res.eigenvalues[0, j]
    assert f"unstable from the first valid speed: {label} at V = 2.3" in res.summary()
    assert flutter.pk(case.system, case.gaf(K_GRID), np.linspace(1.5, 2.6, 12)).unstable_from_start() == []
