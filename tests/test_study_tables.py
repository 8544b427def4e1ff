"""The shipped strip coefficients of the main job's compressor row (flutter/study/_tables.py) are those
the cascades give now, and the main job's tables take every strip from them."""

import numpy as np

import flutter.study as study
from flutter.aero import CoefficientStore
from flutter.study import _tables


def test_shipped_store_is_current_and_used():
    assert _tables.STORE_FILE.exists(), "regenerate it: python -m flutter.study._tables"
    fresh = _tables.build_store()  # every strip of the main job's tables solved again, Mach 0 and 0.5
    shipped = CoefficientStore(_tables.STORE_FILE)
    assert len(shipped) == len(fresh)
    for params, k, C in fresh.entries():
        key = CoefficientStore.key(*params.values())
        stored = shipped.lookup(key, k)
        assert stored is not None, f"not in the shipped store: {params} {k} (python -m flutter.study._tables)"
        assert np.abs(stored - C).max() <= 1e-6 * np.abs(C).max(), \
            f"shipped coefficients of {params} are out of date: python -m flutter.study._tables"
    for mach in _tables.STORE_MACHS:
        used = CoefficientStore(_tables.STORE_FILE)
        solved = study.compressor_row_cases((0, 1), mach, store=CoefficientStore())
        cases = study.compressor_row_cases((0, 1), mach, store=used)
        assert used.misses == 0 and used.hits == 30
        for a, b in zip(cases, solved):
            assert np.abs(a.table.A - b.table.A).max() <= 1e-6 * np.abs(b.table.A).max()
            if b.backward_table is not None:
                assert np.abs(a.backward_table.A - b.backward_table.A).max() <= 1e-6 * np.abs(b.backward_table.A).max()
