"""The cascade coefficients of the main job's compressor row, shipped with the package.

The compressor row's tables are strip sums of cascade solutions (:mod:`flutter.aero.strip`):
at Mach 0.5 its three tables (phase number 0; 1 and its backward partner N - 1) take about 4 s
of CPU, a tenth of the main job. The coefficients of those strips are kept in
``data/cascade_coefficients.npz`` (:class:`flutter.aero.CoefficientStore`, Mach 0 and 0.5),
which the main job reads; the tables are still assembled on the modes of the run, and any strip
the file lacks is solved. ``tests/test_study_tables.py`` solves every strip again and compares;
after a change of the cascades, the row or the study's k grids, regenerate the file with::

    python -m flutter.study._tables
"""

from __future__ import annotations

import functools
import logging
from pathlib import Path

from ..aero import CoefficientStore

__all__ = ["STORE_FILE", "STORE_MACHS", "shipped_store", "build_store"]

log = logging.getLogger("flutter.study")

#: The shipped store of the main job's strip coefficients.
STORE_FILE = Path(__file__).with_name("data") / "cascade_coefficients.npz"

#: Mach numbers of the compressor row the shipped store covers (``flutter study --mach``: 0 and 0.5).
STORE_MACHS = (0.0, 0.5)


@functools.lru_cache(maxsize=1)
def _read_shipped():
    return CoefficientStore(STORE_FILE) if STORE_FILE.exists() else CoefficientStore()


def shipped_store():
    """The shipped coefficients, as a store of this process (read once; lookups may add to it)."""
    return _read_shipped()


def build_store(machs=STORE_MACHS, phase_numbers=(0, 1)):
    """A store filled by solving the strips of the main job's compressor tables afresh.

    Parameters
    ----------
    machs : sequence of float
    phase_numbers : sequence of int
        Each with its backward partner N - n where the modes are complex, as the main job.

    Returns
    -------
    flutter.aero.CoefficientStore
    """
    from . import compressor_row_cases

    store = CoefficientStore()
    for mach in machs:
        compressor_row_cases(phase_numbers, mach, store=store)
    return store


def main():
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # as the command line runs (the k grids come from the disk's eigenvalues)
    store = build_store()
    STORE_FILE.parent.mkdir(exist_ok=True)
    store.save(STORE_FILE)
    print(f"{STORE_FILE}: {len(store)} strip coefficient sets (Mach {', '.join(f'{m:g}' for m in STORE_MACHS)})")


if __name__ == "__main__":
    main()
