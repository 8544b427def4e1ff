"""fit_error: J, e_ij and relative errors of Appendix A against hand-written sums."""

import numpy as np
import pytest

import rfa


def _table_and_model(seed=0, m=2, nk=7):
    rng = np.random.default_rng(seed)
    k = np.linspace(0.0, 1.2, nk)
    model = rfa.MinimumStateModel(rng.normal(size=(m, m)), rng.normal(size=(m, m)), 0.1 * rng.normal(size=(m, m)),
                                  D=rng.normal(size=(m, 2)), poles=[-0.3, -0.9], E=rng.normal(size=(2, m)),
                                  reference_length=1.0)
    A = model(1j * k) + 0.05 * (rng.normal(size=(nk, m, m)) + 1j * rng.normal(size=(nk, m, m)))
    return rfa.GAFTable(k, A, 1.0), model


def test_exact_model_has_zero_error():
    tab, model = _table_and_model()
    exact = rfa.GAFTable(tab.k, model(1j * tab.k), 1.0)
    err = rfa.fit_error(model, exact)
    assert err.J == 0.0 and err.max_relative_error == 0.0
    assert float(err) == 0.0


def test_J_and_elements_match_the_appendix_formula():
    tab, model = _table_and_model()
    rng = np.random.default_rng(5)
    w = rng.uniform(0.2, 2.0, size=tab.A.shape)
    err = rfa.fit_error(model, tab, weights=w)
    m = tab.n_modes
    e = np.zeros((m, m))
    rel = np.zeros((m, m))
    for i in range(m):
        for j in range(m):
            Mij = max(1.0, max(abs(tab.A[n, i, j]) ** 2 for n in range(tab.n_k)))
            for n, kk in enumerate(tab.k):
                d = tab.A[n, i, j] - model(1j * kk)[0, i, j]
                e[i, j] += abs(w[n, i, j] * d) ** 2 / Mij
                rel[i, j] = max(rel[i, j], abs(d) / max(max(abs(tab.A[:, i, j])), 1e-3 * np.abs(tab.A).max()))
    np.testing.assert_allclose(err.e, e, rtol=1e-12)
    assert err.J == pytest.approx(np.sqrt(e.sum()), rel=1e-12)
    np.testing.assert_allclose(err.relative_error, rel, rtol=1e-12)
    assert err.max_relative_error == pytest.approx(rel.max(), rel=1e-12)
    n, i, j = err.worst
    assert abs(tab.A[n, i, j] - model(1j * tab.k[n])[0, i, j]) / max(abs(tab.A[:, i, j])) == pytest.approx(rel.max())
    assert err.as_dict()["n_states"] == 2


def test_per_frequency_and_per_element_weights_broadcast():
    tab, model = _table_and_model()
    wk = np.linspace(1.0, 2.0, tab.n_k)
    wij = np.array([[1.0, 0.0], [2.0, 3.0]])
    e_k = rfa.fit_error(model, tab, weights=wk).e
    e_full = rfa.fit_error(model, tab, weights=np.broadcast_to(wk[:, None, None], tab.A.shape)).e
    np.testing.assert_allclose(e_k, e_full, rtol=1e-14)
    e_ij = rfa.fit_error(model, tab, weights=wij).e
    np.testing.assert_allclose(e_ij, wij**2 * rfa.fit_error(model, tab).e, rtol=1e-12)


@pytest.mark.parametrize("weights, match", [
    (-np.ones(7), "negative"), (np.ones(5), "shape"), (np.zeros(7), "all zero"),
    (np.full(7, np.nan), "non-finite"),
])
def test_bad_weights(weights, match):
    tab, model = _table_and_model()
    with pytest.raises(ValueError, match=match):
        rfa.fit_error(model, tab, weights=weights)


def test_relative_error_floor_for_numerically_zero_elements():
    k = np.linspace(0.0, 1.0, 4)
    A = np.zeros((4, 2, 2), complex)
    A[:, 0, 0] = 2.0 + 1j * k
    A[:, 1, 0] = 1e-14  # a coupling that is zero up to round-off
    tab = rfa.GAFTable(k, A, 1.0)
    model = rfa.MinimumStateModel([[2.0, 0], [0, 0]], [[1.0, 0], [0, 0]], np.zeros((2, 2)), np.zeros((2, 0)), [],
                                  np.zeros((0, 2)), 1.0)
    err = rfa.fit_error(model, tab)
    assert err.relative_error[1, 0] == pytest.approx(1e-14 / (1e-3 * abs(2.0 + 1j)), rel=1e-9)
    assert rfa.fit_error(model, tab, floor=0.0).relative_error[1, 0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="floor"):
        rfa.fit_error(model, tab, floor=1.0)


def test_size_mismatch_and_wrong_types():
    tab, _ = _table_and_model()
    other = rfa.MinimumStateModel(np.eye(3), np.eye(3), np.eye(3), np.zeros((3, 0)), [], np.zeros((0, 3)), 1.0)
    with pytest.raises(ValueError, match="coordinates"):
        rfa.fit_error(other, tab)
    with pytest.raises(ValueError, match="rational model"):
        rfa.fit_error("model", tab)
    with pytest.raises(ValueError, match="GAFTable"):
        rfa.fit_error(other, np.zeros((3, 3, 3)))


def test_modal_weights():
    w = rfa.modal_weights([2.0, 1.0, 0.0], right=[0.0, 4.0, 4.0], floor=0.1)
    np.testing.assert_allclose(w, [[0.1, 1.0, 1.0], [0.1, 0.5, 0.5], [0.1, 0.1, 0.1]])
    with pytest.raises(ValueError, match="all zero"):
        rfa.modal_weights([0.0, 0.0])
    with pytest.raises(ValueError, match="floor"):
        rfa.modal_weights([1.0], floor=2.0)
    with pytest.raises(ValueError, match="right has 1 entries"):
        rfa.modal_weights([1.0, 1.0], right=[1.0])


def test_frequency_weights():
    k = np.array([0.0, 0.25, 0.5, 1.0])
    w = rfa.frequency_weights(k, 0.5, gain=3.0, width=0.7)
    expected = [1.0] + [1.0 + 3.0 * np.exp(-np.log(kk / 0.5) ** 2 / (2 * 0.49)) for kk in k[1:]]
    np.testing.assert_allclose(w, expected, rtol=1e-14)
    assert w[1] == pytest.approx(w[3])  # symmetric in log k
    with pytest.raises(ValueError, match="k_focus"):
        rfa.frequency_weights(k, 0.0)
    with pytest.raises(ValueError, match="width"):
        rfa.frequency_weights(k, 0.5, width=-1.0)


def test_worst_point_of_a_two_sided_error():
    k = np.linspace(0.0, 1.0, 6)
    fwd = rfa.GAFTable(k, (1.0 + 0.5j + 1j * k)[:, None, None], 1.0)
    back = rfa.GAFTable(k, np.conj(1.0 + 0.5j - 1j * k)[:, None, None], 1.0)
    bump = np.zeros(k.size)
    bump[3] = 0.3  # k = 0.6 of the backward table, i.e. s = -0.6 i
    wrong = rfa.GAFTable(k, back.A + bump[:, None, None], 1.0)
    model = rfa.MinimumStateModel([[1.0 + 0.5j]], [[1.0]], [[0.0]], np.zeros((1, 0)), [], np.zeros((0, 1)), 1.0)
    assert rfa.fit_error(model, fwd, backward_table=back).J < 1e-14
    err = rfa.fit_error(model, fwd, backward_table=wrong)
    assert err.worst == (3, 0, 0) and err.worst_k == pytest.approx(-0.6)


def test_modal_J_does_not_change_with_units_or_modal_scaling():
    rng = np.random.default_rng(3)
    k = np.linspace(0.0, 2.0, 9)
    s = 1j * k[:, None, None]
    A = rng.normal(size=(3, 3)) + s * rng.normal(size=(3, 3)) + s / (s + 0.4) * rng.normal(size=(3, 3))
    tab = rfa.GAFTable(k, A, 1.0)
    model = rfa.fit_roger(tab, [0.3])
    err = rfa.fit_error(model, tab)
    L = np.diag([1e-3, 2.0, 40.0])
    scaled = rfa.GAFTable(k, 1e-2 * (L @ A @ L), 1.0)
    smodel = rfa.RogerModel(1e-2 * L @ model.A0 @ L, 1e-2 * L @ model.A1 @ L, 1e-2 * L @ model.A2 @ L, model.lags,
                            1e-2 * (L @ model.lag_matrices @ L), 1.0)
    serr = rfa.fit_error(smodel, scaled)
    assert serr.J_modal == pytest.approx(err.J_modal, rel=1e-10)
    assert abs(serr.J / err.J - 1) > 0.1  # Appendix A's J is not scale-free
    # the modal normalisation by hand: M_ij = max(P_ij^2, 1e-4 P_ii P_jj)
    P = np.abs(A).max(axis=0)
    M = np.maximum(P**2, 1e-4 * np.outer(np.diag(P), np.diag(P)))
    assert err.J_modal == pytest.approx(np.sqrt(np.sum(np.abs(A - model(1j * k)) ** 2 / M)), rel=1e-12)


def test_modal_scales_of_uncoupled_and_zero_diagonal_modes():
    from rfa._fitdata import modal_scales

    P = np.zeros((1, 4, 4))
    P[0, 0, 0], P[0, 1, 1], P[0, 0, 2], P[0, 2, 0] = 4.0, 9.0, 6.0, 6.0  # mode 2: couplings, no diagonal
    n, coupled = modal_scales(P)
    assert coupled.tolist() == [True, True, True, False]
    np.testing.assert_allclose(n, [4.0, 9.0, 9.0, (4.0 * 9.0 * 9.0) ** (1 / 3)])  # 6^2 / 4; geometric mean
