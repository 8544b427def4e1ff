"""Solvers on what real (Nastran, DLM) tables hold: rigid-body modes, modes without aerodynamic coupling,
entries of order 1e-3, k from 0.001 to 10, too few reduced frequencies."""

import pickle
import warnings

import numpy as np
import pytest

import flutter
import rfa
from flutter.cases import strip_wing

K_REAL = np.r_[0.001, 0.01, np.geomspace(0.03, 10.0, 40)]  # a Nastran-like list of reduced frequencies
SCALE = 1e-3  # QHH of order 1e-3: the table scaled down, the density up, the same physics
SPEEDS = np.linspace(100.0, 180.0, 33)


def wing():
    return strip_wing(n_bending=2, n_torsion=2, n_strips=16)


def embed(A, m_extra, rigid_damping):
    """(nk, m, m) -> (nk, m + m_extra, m + m_extra): zero rows and columns, plus one self-coupled rigid mode.

    Extra coordinates: [rigid without aerodynamics, rigid with A = ik alpha (a real root), 2 uncoupled modes].
    """
    nk, m, _ = A.shape
    out = np.zeros((nk, m + m_extra, m + m_extra), A.dtype)
    out[:, :m, :m] = A
    out[:, m + 1, m + 1] = rigid_damping
    return out


def augmented(w):
    """The strip wing with 2 rigid-body modes and 2 modes of no aerodynamic coupling, scaled like a Nastran table."""
    s = w.system
    m = s.n_modes
    K = np.zeros((m + 4, m + 4))
    M = np.zeros((m + 4, m + 4))
    K[:m, :m], M[:m, :m] = s.K, s.M
    omega_free = np.array([31.0, 410.0])  # between and above the wing's modes, never crossing them
    K[m + 2:, m + 2:] = np.diag(omega_free**2 * 2.0)
    M[m:, m:] = np.diag([5.0, 3.0, 2.0, 2.0])
    labels = s.labels + ("rigid 1", "rigid 2", "free 1", "free 2")
    system = flutter.AeroelasticSystem(K, M, reference_length=s.reference_length, density=s.density / SCALE,
                                       labels=labels)
    table = w.gaf(K_REAL)
    alpha = 0.3 * SCALE
    big = rfa.GAFTable(K_REAL, embed(SCALE * table.A, 4, 1j * K_REAL * alpha), reference_length=table.reference_length)
    return system, big, alpha


@pytest.fixture(scope="module")
def cases():
    w = wing()
    system, big, alpha = augmented(w)
    return w, system, big, alpha


def test_pk_gives_the_physical_flutter_point_with_rigid_and_uncoupled_modes(cases, recwarn):
    w, system, big, alpha = cases
    ref = flutter.pk(w.system, w.gaf(K_REAL), SPEEDS)
    res = flutter.pk(system, big, SPEEDS)
    Vf, wf = res.flutter_point()
    V0, w0 = ref.flutter_point()
    assert abs(Vf / V0 - 1) < 1e-9 and abs(wf / w0 - 1) < 1e-9
    m = w.n_modes
    # every crossing is one of the wing's: no neutral crossing anywhere
    assert [(round(c.velocity, 6), c.onset) for c in res.crossings()] == \
        [(round(c.velocity, 6), c.onset) for c in ref.crossings()]
    assert all(c.branch < m + 2 or c.label.startswith("mode") for c in res.crossings())
    labels = np.array(res.labels)
    assert set(labels[res.neutral]) == {lab for lab in labels if "free" in lab}
    coord = lambda lab: lab[lab.index("(") + 1:-1]  # noqa: E731  the dominant coordinate names the branch
    real = {coord(lab) for lab in labels[res.real_branches]}
    assert real == {"rigid 1", "rigid 2"} | {coord(lab) for lab in np.array(ref.labels)[ref.real_branches]}
    # the rigid roots: k = 0, inside the table (k_1 = 0.001), reported with their real part; one is p = 0, the
    # other the real root of the self-coupled mode, -q_d (c/V) alpha / m_r
    j1 = [j for j, lab in enumerate(res.labels) if "rigid 1" in lab][0]
    j2 = [j for j, lab in enumerate(res.labels) if "rigid 2" in lab][0]
    assert res.ok[:, [j1, j2]].all() and (res.frequency[:, [j1, j2]] == 0).all()
    assert np.abs(res.p[:, j1]).max() < 1e-9 * res.frequency_scale
    q = system.dynamic_pressure(SPEEDS)
    roots = res.p[:, j2].real
    expect = -q * system.reference_length / SPEEDS * alpha / 3.0
    assert np.allclose(roots, expect, rtol=1e-8) or np.allclose(roots, 0.0, atol=1e-9)
    assert np.all(np.isinf(res.damping[:, j2]) | (res.damping[:, j2] == 0))
    assert res.info["reduced_frequency"][:, [j1, j2]].max() == 0.0
    assert not [x for x in recwarn if "outside the table" in str(x.message)]
    text = res.summary()
    assert "neutral" in text and "real roots" in text and "KFREQ 0" in text and "-2a" in text


def test_rational_solvers_give_the_physical_flutter_point(cases, roger_lstsq):
    w, system, big, alpha = cases
    m = w.n_modes
    small = roger_lstsq(w.gaf(K_REAL), [0.1, 0.5, 1.5])
    pad = lambda X: np.pad(X, [(0, 0)] * (X.ndim - 2) + [(0, 4), (0, 4)])  # noqa: E731
    A1 = pad(SCALE * small.A1)
    A1[m + 1, m + 1] = alpha
    model = rfa.RogerModel(pad(SCALE * small.A0), A1, pad(SCALE * small.A2), small.lags,
                           pad(SCALE * small.lag_matrices), small.reference_length)
    for solver in (flutter.fixed_point, flutter.state_space_eigen):
        ref = solver(w.system, small, SPEEDS)
        res = solver(system, model, SPEEDS)
        Vf, wf = res.flutter_point()
        V0, w0 = ref.flutter_point()
        assert abs(Vf / V0 - 1) < 1e-8 and abs(wf / w0 - 1) < 1e-8, solver.__name__
        assert [round(c.velocity, 5) for c in res.crossings()] == [round(c.velocity, 5) for c in ref.crossings()]
        labels = np.array(res.labels)
        assert set(labels[res.neutral]) == {lab for lab in labels if "free" in lab}
        coord = lambda lab: lab[lab.index("(") + 1:-1]  # noqa: E731
        assert {coord(lab) for lab in labels[res.real_branches]} == \
            {"rigid 1", "rigid 2"} | {coord(lab) for lab in np.array(ref.labels)[ref.real_branches]}


@pytest.mark.parametrize("k", [[0.5], [0.0], [0.0, 0.4]])
def test_too_few_reduced_frequencies_is_an_error_not_no_flutter(k):
    w = wing()
    table = w.gaf(np.array(k))
    with pytest.raises(flutter.NoDataError, match="two or more reduced frequencies k > 0"):
        flutter.pk(w.system, table, SPEEDS)


def test_every_root_outside_the_table_is_an_error():
    w = wing()
    table = w.gaf(np.linspace(5.0, 8.0, 7))  # far above the roots' k
    with pytest.raises(flutter.NoDataError, match="every root lies outside"):
        flutter.pk(w.system, table, SPEEDS)


def test_cli_sweep_of_a_one_k_table_exits_1(tmp_path, capsys):
    from flutter.cli import main

    w = wing()
    w.gaf(np.array([0.5])).save(tmp_path / "one.npz")
    flutter.io.save_system(w.system, tmp_path / "system.npz")
    code = main(["sweep", str(tmp_path / "one.npz"), "--system", str(tmp_path / "system.npz"),
                 "--speeds", "100:180:5", "--method", "pk", "--out", str(tmp_path / "f.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and "two or more reduced frequencies" in err[0]


def test_results_of_real_tables_pickle(cases):
    w, system, big, alpha = cases
    res = flutter.pk(system, big, SPEEDS[:9])
    back = pickle.loads(pickle.dumps(res))
    assert back.flutter_point() == res.flutter_point()
    np.testing.assert_array_equal(back.neutral, res.neutral)


@pytest.mark.slow
def test_nastran_like_dlm_table_gives_the_physical_flutter_point():
    """10 modes (rigid plunge and pitch, 2 in-plane modes with zero rows and columns), k 0.001..10: no
    neutral or rigid crossing; the flutter point is the wing's bending-torsion one (167 m/s, 11.5 Hz)."""
    from flutter.cases import nastran_like_wing

    w = nastran_like_wing()
    with pytest.warns(RuntimeWarning, match="outside the table"):  # the low speeds, k > 10: one line
        res = flutter.pk(w.system, w.gaf(), np.linspace(20.0, 250.0, 231))
    Vf, wf = res.flutter_point()
    assert abs(Vf - 167.35) < 0.05 and abs(wf / (2 * np.pi) - 11.51) < 0.01
    labels = np.array(res.labels)
    assert {lab for lab in labels[res.neutral]} == {lab for lab in labels if "ip" in lab}
    assert "mode 1 (plunge)" in labels[res.real_branches]
    assert all("ip" not in c.label and "plunge" not in c.label for c in res.crossings())


def test_rigid_plunge_is_a_zero_root_on_a_table_from_k_0001(nastran_like):
    """The DLM gives A(0) = 0 in the plunge column (a steady translation normal to the wing has no lift), so
    the rigid plunge's real root is p = 0 at every speed. The table starts at k = 0.001: with A' continued
    below it as an even function of k the root stays within 1e-4 of the pitch frequency of zero and does not
    grow (the end cubic made it p = +0.014 /s at 250 m/s, 8e-4 of it: a spurious divergence), and the flutter point is that of the table
    with the DLM's own k = 0."""
    w = nastran_like
    table = w.gaf()
    assert table.k[0] == 0.001
    with_zero = w.gaf(np.concatenate([[0.0], table.k]))
    np.testing.assert_array_equal(with_zero.A[0][:, 0], 0.0)  # the independent reference: DLM at k = 0
    V = np.linspace(100.0, 250.0, 16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res, ref = flutter.pk(w.system, table, V), flutter.pk(w.system, with_zero, V)
    j = list(res.labels).index("mode 1 (plunge)")
    scale = np.abs(res.eigenvalues[:, 1]).max()
    p = res.eigenvalues[:, j]
    assert res.real_branches[j] and np.all(np.abs(p) < 1e-4 * scale) and np.all(p.real <= 0.0)
    np.testing.assert_array_equal(ref.eigenvalues[:, j], 0.0)
    assert res.flutter_point()[0] == pytest.approx(ref.flutter_point()[0], rel=1e-7)


@pytest.mark.parametrize("mach", [0.0, 0.5])
def test_rigid_plunge_and_pitch_follow_the_zero_root_and_the_short_period(nastran_like, mach):
    """Both rigid branches start at p = 0 in vacuo. The plunge follows the zero root; the pitch must follow
    the short period (not a second near-zero root, nor the plunge's root): its p-k root is checked against
    the DLM evaluated at the root's own reduced frequency, a k that is not in the table."""
    w = nastran_like
    s, c = w.system, w.reference_length
    V = np.linspace(120.0, 220.0, 6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no branch collapsing on another, none unconverged
        warnings.filterwarnings("ignore", "p-k: .* outside the table", RuntimeWarning)  # the zero root, k < 0.001
        res = flutter.pk(s, w.gaf(mach=mach), V)
    labels = list(res.labels)
    plunge, pitch = res.eigenvalues[:, labels.index("mode 1 (plunge)")], res.eigenvalues[:, labels.index("mode 2 (pitch)")]
    assert np.all(np.abs(plunge) * c / V < 1e-4)
    assert res.unstable_from_start() == []  # the plunge's zero root (Re p up to +0.004 at Mach 0.5) is noise
    assert np.all(np.abs(pitch) * c / V > 0.02) and np.all(pitch.real < 0)  # a damped short period
    p = pitch[0]
    assert p.imag > 0.1 * abs(p)  # oscillating at the first speed: the p-k equation at its own k
    k = p.imag * c / V[0]
    A = w.gaf(np.array([k]), mach=mach).A[0]
    m, q, Minv = s.n_modes, s.dynamic_pressure(V[0]), np.linalg.inv(s.M)
    H = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ (s.K + q * A.real), -Minv @ (q * c / V[0] * A.imag / k)]])
    assert np.abs(np.linalg.eigvals(H) - p).min() < 1e-4 * abs(p)
