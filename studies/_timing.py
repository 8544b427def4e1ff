"""Timing shared by the benchmark scripts of ``studies/``.

The machine the studies run on is shared and noisy: a call is repeated and the smallest wall
time kept (the run least disturbed by the other jobs), with the smallest CPU time of this process
beside it (what the call itself costs when the load stretches the wall time). Speeds are compared
as ratios within one run, never against fixed seconds.

The scripts import this module by its file name, so they run as ``python studies/NAME.py`` and
load with ``importlib`` from the tests alike (each puts its own folder on ``sys.path``).
"""

from __future__ import annotations

import time
from typing import NamedTuple

__all__ = ["Timing", "best_time"]


class Timing(NamedTuple):
    """Smallest wall and CPU seconds of the repeated calls, and the last call's result."""

    wall: float
    cpu: float
    result: object


def best_time(fn, repeat=3):
    """Call ``fn()`` ``repeat`` times; return the smallest wall and CPU times and the last result.

    Parameters
    ----------
    fn : callable
        Called without arguments.
    repeat : int, optional
        Number of calls, at least 1.

    Returns
    -------
    Timing
        ``(wall, cpu, result)``: seconds (``time.perf_counter``, ``time.process_time``).

    Examples
    --------
    >>> t = best_time(lambda: sum(range(1000)), repeat=2)
    >>> t.result, t.wall >= 0.0, t.cpu >= 0.0
    (499500, True, True)
    """
    if int(repeat) != repeat or repeat < 1:
        raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
    wall = cpu = float("inf")
    result = None
    for _ in range(int(repeat)):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return Timing(wall, cpu, result)
