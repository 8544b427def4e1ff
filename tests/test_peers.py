"""Peers as adapters: scikit-rf vector fitting and scipy AAA, residues fitted on J, minimal realization."""

import numpy as np
import pytest

import rfa
from rfa._fitdata import FitData
from rfa._residues import conjugate_closed, residue_lstsq

K = np.r_[0.0, np.linspace(0.02, 2.0, 60)]
POLES = np.array([-0.1, -0.8, -0.15 + 0.6j, -0.15 - 0.6j])


def _exact(poly=True, seed=1):
    """A(s) = A0 [+ s A1 + s^2 A2] + s sum_l R_l / (s - p_l): ranks 1, 2 and 1 (the pair: 2 states), 5 states."""
    rng = np.random.default_rng(seed)
    m = 3
    u = rng.normal(size=(m, 2))
    v = rng.normal(size=(2, m))
    R1 = np.outer(u[:, 0], v[0])
    R2 = u @ v
    w = rng.normal(size=m) + 1j * rng.normal(size=m)
    Rc = np.outer(w, rng.normal(size=m) + 1j * rng.normal(size=m))
    res = np.array([R1, R2, Rc, np.conj(Rc)])
    A0, A1, A2 = rng.normal(size=(m, m)), rng.normal(size=(m, m)), 0.1 * rng.normal(size=(m, m))
    s = 1j * K[:, None, None]
    A = A0 + (s * A1 + s**2 * A2 if poly else 0) + s * sum(r / (s - p) for p, r in zip(POLES, res))
    return rfa.GAFTable(K, A, 1.0), res


def test_residue_least_squares_recovers_known_residues():
    tab, res = _exact()
    poly, poles, fitted, J = residue_lstsq(FitData(tab), POLES[:3])
    assert J < 1e-10
    order = [int(np.argmin(np.abs(poles - p))) for p in POLES]
    np.testing.assert_allclose(fitted[order], res, atol=1e-8)
    real, upper = conjugate_closed([-0.3, -0.2 + 0.5j, -0.2 - 0.5j, -0.1 + 1e-12j])
    np.testing.assert_allclose(real, [-0.3, -0.1])
    np.testing.assert_allclose(upper, [-0.2 + 0.5j])


def test_minimal_realization_counts_the_ranks():
    _, res = _exact()
    R, D, E, ranks = rfa.minimal_realization(POLES, res)
    assert R.shape == (5, 5) and np.isrealobj(D) and np.isrealobj(E)
    assert ranks == {-0.1 + 0j: 1, -0.8 + 0j: 2, (-0.15 + 0.6j): 1}
    z = np.zeros((3, 3))
    model = rfa.RationalModel(z, z, z, D, R, E, 1.0)
    s = np.array([0.3j, 1.1j, -0.05 + 0.2j])
    expected = np.einsum("lij,nl->nij", res, s[:, None] / (s[:, None] - POLES[None]))
    np.testing.assert_allclose(model(s), expected, rtol=1e-10, atol=1e-12)
    # a triplet below the tolerance costs no state; a lone complex pole still needs its 2 x 2 block
    R, _, _, ranks = rfa.minimal_realization([-0.5, -0.2 + 1.0j], [np.diag([1.0, 1e-12, 0.0]), res[2]])
    assert ranks == {-0.5 + 0j: 1, (-0.2 + 1.0j): 1} and R.shape == (3, 3)
    with pytest.raises(ValueError, match="unstable"):
        rfa.minimal_realization([0.1], [np.eye(2)])


def test_vector_fitting_recovers_poles_and_ranks():
    pytest.importorskip("skrf")
    tab, _ = _exact()
    model = rfa.fit(tab, "vf", 4, complex_pairs=1)
    assert model.fit_info["method"] == "vector_fitting" and model.fit_info["converged"]
    np.testing.assert_allclose(np.sort_complex(model.poles), np.sort_complex(POLES), rtol=1e-8)
    assert model.n_states == 5 and model.fit_info["full_rank_states"] == 12
    assert rfa.fit_error(model, tab).J < 1e-9
    with pytest.raises(ValueError, match="weights"):
        rfa.fit(tab, "vf", 2, weights=np.ones(K.size))


def test_aaa_recovers_the_poles_of_a_proper_rational_table():
    if not rfa.get_formulation("aaa").available():
        pytest.skip("scipy without AAA")
    tab, _ = _exact(poly=False)
    model = rfa.fit(tab, "aaa", 4)
    assert model.fit_info["reflected_unstable"] == 0 and model.fit_info["dropped_outside_bounds"] == 0
    np.testing.assert_allclose(np.sort_complex(model.poles), np.sort_complex(POLES), rtol=1e-8)
    assert model.n_states == 5 and rfa.fit_error(model, tab).J < 1e-9


def test_aaa_error_does_not_grow_with_the_size():
    """AAA's pole sets are not nested: the adapter keeps the best of its steps, unstable poles reflected."""
    if not rfa.get_formulation("aaa").available():
        pytest.skip("scipy without AAA")
    from flutter.cases import typical_section

    tab = typical_section().gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    models = {n: rfa.fit(tab, "aaa", n) for n in range(2, 11)}
    J = np.array([rfa.fit_error(m, tab).J for m in models.values()])
    assert np.all(np.diff(J) <= 1e-12 * J[:-1])
    assert J[-1] < 1e-6
    info = models[4].fit_info
    assert info["reflected_unstable"] >= 1 and info["support_points"] <= 5
    assert info["J_by_support_points"][info["support_points"]] == pytest.approx(info["J"], rel=1e-8)
    assert min(info["J_by_support_points"].values()) == pytest.approx(info["J"], rel=1e-8)
    assert np.all(np.real(models[10].poles) < 0)


def test_a_missing_extra_is_a_clear_error():
    form = rfa.Formulation("nowhere", "needs a missing module", lambda table, n: None, "pole",
                           lambda n, m: (n, n), requires=("no_such_module_for_rfa",), extra="peers")
    assert not form.available()
    with pytest.raises(ValueError, match=r"pip install 'rfa-flutter\[peers\]'"):
        form.fit(None, 1)
    assert "vf" in rfa.formulations() and "aaa" in rfa.formulations()


def test_peers_refuse_what_they_cannot_fit():
    pytest.importorskip("skrf")
    rng = np.random.default_rng(0)
    A = rng.normal(size=(K.size, 2, 2)) + 1j * rng.normal(size=(K.size, 2, 2))
    with pytest.raises(ValueError, match="complex-mode tables are not supported"):
        rfa.fit(rfa.GAFTable(K, A, 1.0), "vf", 2)
