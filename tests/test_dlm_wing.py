"""flutter.cases.dlm_wing: beam normal modes, features of real tables, Goland wing on DLM against strips."""

import warnings

import numpy as np
import pytest

import flutter
import rfa
from flutter.cases import dlm_wing, nastran_like_wing, strip_wing
from flutter.cases.dlm_wing import NASTRAN_K


@pytest.fixture(scope="module")
def nastran():
    wing = nastran_like_wing()
    return wing, wing.tables()


def _mass_matrix_of_shapes(wing, n=400):
    """Generalized mass of the mode shapes integrated on the span (Gauss) plus the fuselage at the root."""
    p = wing.params
    L, c = p["semi_span"], p["chord"]
    y, w = np.polynomial.legendre.leggauss(n)
    y, w = 0.5 * L * (y + 1), 0.5 * L * w
    h, th = wing.shapes(y)
    u = wing.inplane_shapes(y)
    m, d = p["mass"], (p["mass_axis"] - p["elastic_axis"]) * c
    M = (np.einsum("q,qi,qj->ij", w * m, h, h) - np.einsum("q,qi,qj->ij", w * m * d, h, th)
         - np.einsum("q,qi,qj->ij", w * m * d, th, h) + np.einsum("q,qi,qj->ij", w * p["inertia"], th, th)
         + np.einsum("q,qi,qj->ij", w * m, u, u))
    if p["free_free"]:
        h0, t0 = wing.shapes([0.0])
        z = h0[0] - (p["fuselage_x"] - p["elastic_axis"]) * c * t0[0]
        M += p["fuselage_mass"] * np.outer(z, z) + p["fuselage_inertia"] * np.outer(t0[0], t0[0])
    return M


def test_frequencies_are_those_of_the_strip_wing_beam():
    """Same Ritz functions as strip_wing (an independent assembly, h down): same natural frequencies."""
    wing = dlm_wing(n_ritz=6, n_modes=12, n_chord=2, n_span=2)
    strip = strip_wing(n_bending=6, n_torsion=6)
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(strip.system.M, strip.system.K)).real)
    np.testing.assert_allclose(wing.frequencies, np.sqrt(omega2), rtol=1e-10)
    np.testing.assert_array_equal(wing.system.M, np.eye(12))
    np.testing.assert_allclose(np.diag(wing.system.K), wing.frequencies**2)


def test_shapes_are_mass_normalised(nastran):
    wing, _ = nastran
    np.testing.assert_allclose(_mass_matrix_of_shapes(wing), np.eye(wing.n_modes), atol=1e-9)


def test_rigid_modes(nastran):
    wing, tables = nastran
    p = wing.params
    assert [wing.labels[i] for i in wing.rigid] == ["plunge", "pitch"]
    np.testing.assert_array_equal(wing.system.K[np.ix_(wing.rigid, wing.rigid)], 0.0)
    h, th = wing.shapes(np.linspace(0, p["semi_span"], 7))
    total = p["mass"] * p["semi_span"] + p["fuselage_mass"]
    np.testing.assert_allclose(h[:, 0], 1 / np.sqrt(total), rtol=1e-12)  # plunge: uniform, unit generalized mass
    np.testing.assert_array_equal(th[:, 0], 0.0)
    assert np.ptp(th[:, 1]) < 1e-14 * abs(th[0, 1])  # rigid pitch
    # steady plunge has no downwash: the plunge column of A(0) is zero; unsteady plunge is damped
    for tab in tables.values():
        assert np.abs(tab.A[0, :, 0]).max() < 1e-3 * np.abs(tab.A[0]).max()
        assert tab.A[5, 0, 0].imag > 0


def test_uncoupled_modes_have_zero_rows_and_columns(nastran):
    wing, tables = nastran
    assert [wing.labels[i] for i in wing.uncoupled] == ["ip1", "ip2"]
    assert 0 < wing.uncoupled[0] < wing.uncoupled[1] < wing.n_modes - 1  # interleaved, as in a real model
    for tab in tables.values():
        np.testing.assert_array_equal(tab.A[:, wing.uncoupled, :], 0.0)
        np.testing.assert_array_equal(tab.A[:, :, wing.uncoupled], 0.0)


def test_nastran_like_tables(nastran):
    wing, tables = nastran
    assert sorted(tables) == [0.0, 0.5]
    for M, tab in tables.items():
        assert tab.A.shape == (15, 10, 10)
        np.testing.assert_array_equal(tab.k, NASTRAN_K)
        assert tab.reference_length == pytest.approx(0.5 * 1.8288)  # REFC / 2
        assert tab.meta["mach"] == M
        nonzero = np.abs(tab.A[tab.A != 0])
        assert nonzero.max() / nonzero.min() > 1e5  # entries far from 1, over many decades
    # compressibility raises the steady lift (pitch column on plunge): by about 1/beta at high aspect ratio
    ratio = tables[0.5].A[0, 0, 1].real / tables[0.0].A[0, 0, 1].real
    assert 1.05 < ratio < 1 / np.sqrt(1 - 0.25)


def test_gaf_defaults_and_cache():
    wing = dlm_wing(n_modes=3, n_chord=4, n_span=6, machs=(0.3, 0.6))
    tab = wing.gaf()
    assert tab.k[0] == 0 and 0 < tab.k[1] <= 0.05 and tab.k[-1] >= 2
    assert tab.meta["mach"] == 0.3
    assert wing.gaf() == tab  # kept: no new DLM solve
    assert wing.gaf(mach=0.6).meta["mach"] == 0.6
    with pytest.raises(ValueError, match="mach"):
        wing.gaf(mach=1.2)
    with pytest.raises(ValueError, match="n_modes"):
        dlm_wing(n_modes=0)
    with pytest.raises(ValueError, match="fuselage_mass"):
        dlm_wing(free_free=True)


def _strip_table_on_modes(wing, k):
    """The strip-theory table of the same structure projected onto the DLM wing's normal modes."""
    n = wing.params["n_ritz"]
    strip = strip_wing(semi_span=wing.params["semi_span"], n_bending=n, n_torsion=n)
    D = np.diag(np.r_[-np.ones(n), np.ones(n)])  # strip_wing's h is down, the DLM wing's up
    A = np.einsum("ai,kab,bj->kij", wing.ritz, D @ strip.gaf(k).A @ D, wing.ritz)
    return rfa.GAFTable(k, A, reference_length=wing.reference_length)


def test_goland_dlm_against_strip_theory():
    """Tip loss: the DLM flutter speed of the Goland wing is above strip theory's (+13 % with 12 x 20 boxes),
    at the same frequency; at three times the span (aspect ratio 20) the difference shrinks (+5 %)."""
    k = np.r_[0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5, 2.0]
    ratios = []
    for L, V, boxes in [(6.096, np.linspace(100, 220, 121), dict(n_chord=12, n_span=20)),
                        (3 * 6.096, np.linspace(5, 100, 96), dict(n_chord=8, n_span=36))]:
        wing = dlm_wing(semi_span=L, n_ritz=6, n_modes=4, **boxes)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # low-speed roots beyond the table's k range
            Vd, wd = flutter.pk(wing.system, wing.gaf(k), V).flutter_point()
            Vs, ws = flutter.pk(wing.system, _strip_table_on_modes(wing, k), V).flutter_point()
        assert wd == pytest.approx(ws, rel=0.03)
        ratios.append(Vd / Vs)
    assert 1.08 < ratios[0] < 1.2
    assert 1.0 < ratios[1] < 1 + 0.6 * (ratios[0] - 1)


def test_wing_study_case():
    """`flutter study wing`: the Nastran-like table, the flutter-aware fit (it chooses its own k range)."""
    from flutter import study

    assert "wing" in study.CASES
    case = study.dlm_wing_case()
    tab = case.table
    assert case.system.n_modes == tab.n_modes == 10
    assert case.fit == "flutter" and case.velocities[0] == 120.0 and case.velocities[-1] == 200.0
    np.testing.assert_array_equal(tab.k, NASTRAN_K)
    assert not tab.A[:, case.meta["uncoupled"]].any()
