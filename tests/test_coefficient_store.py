"""flutter.aero.CoefficientStore: the strip tables' cascade coefficients kept between tables."""

import numpy as np
import pytest

from flutter.aero import CoefficientStore, strip_complex_mode_table, strip_real_basis_table

R = np.linspace(0.30, 0.50, 4)
K = np.array([0.0, 0.3, 1.0])


def _table(store, mach=0.0, k=K, sigma=2 * np.pi / 24):
    h = np.outer((R - 0.3) / 0.2, [1.0 + 0.4j, 0.2 - 0.1j])
    alpha = np.outer(((R - 0.3) / 0.2) ** 2, [0.05, 0.3 + 0.1j])
    return strip_complex_mode_table(R, 0.08, 0.6, 0.1, h, alpha, 24, k, sigma, reference_chord=0.08,
                                    n_panels=20, mach=mach, store=store)


@pytest.mark.parametrize("mach", [0.0, 0.5])
def test_tables_from_the_store_equal_the_solved_ones(mach, tmp_path):
    plain = _table(None, mach)
    store = CoefficientStore()
    first = _table(store, mach)
    assert np.array_equal(first.A, plain.A)
    assert (len(store), store.hits, store.misses) == (R.size, 0, R.size)
    path = tmp_path / "c.npz"
    store.save(path)
    again = CoefficientStore(path)
    assert len(again) == R.size
    second = _table(again, mach)
    assert (again.hits, again.misses) == (R.size, 0)
    assert np.array_equal(second.A, plain.A)
    assert second.meta == plain.meta  # the cut-on data of the compressible strips too


def test_other_inputs_are_solved_not_taken():
    store = CoefficientStore()
    _table(store)
    for kw in (dict(k=K * (1 + 1e-6)), dict(sigma=2 * np.pi / 25), dict(mach=0.3), dict(k=K[:2])):
        before = store.misses
        tab = _table(store, **kw)
        assert store.misses == before + R.size, kw
        assert np.allclose(tab.A, _table(None, **kw).A, rtol=0, atol=1e-14), kw
    # within the match tolerance (two machines' rounding of the k grid): taken
    hits = store.hits
    _table(store, k=K * (1 + 1e-9))
    assert store.hits == hits + R.size


def test_real_basis_table_uses_it_too():
    h = np.outer((R - 0.3) / 0.2, [1.0, 0.5])
    args = (R, 0.08, 0.6, 0.1, h, 0.1 * h, 24, K, 0.4)
    store = CoefficientStore()
    a = strip_real_basis_table(*args, reference_chord=0.08, n_panels=20, store=store)
    b = strip_real_basis_table(*args, reference_chord=0.08, n_panels=20, store=store)
    assert store.hits == R.size and np.array_equal(a.A, b.A)
    [(params, k, C)] = list(store.entries())[:1]
    assert params["n_panels"] == 20 and params["compressible"] is False and k.shape == (3,) and C.shape == (3, 2, 2)


def test_bad_input(tmp_path):
    store = CoefficientStore()
    with pytest.raises(ValueError, match=r"C must have shape \(3, 2, 2\)"):
        store.add(store.key(False, 1.0, 0.5, 0.0, 20, 0.1, 0.0), K, np.zeros((2, 2, 2)))
    with pytest.raises(FileNotFoundError):
        CoefficientStore(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", A=np.zeros(3))
    with pytest.raises(ValueError, match="cascade coefficient store"):
        CoefficientStore(tmp_path / "other.npz")
    np.savez(tmp_path / "bad.npz", fields=np.array(["compressible", "gap_chord", "stagger", "mach", "n_panels",
                                                     "phase_angle", "pitch_axis"]),
             params=np.zeros((2, 7)), n_k=np.array([3, 3]), k=np.zeros(5), C=np.zeros((5, 2, 2), complex))
    with pytest.raises(ValueError, match="inconsistent"):
        CoefficientStore(tmp_path / "bad.npz")
