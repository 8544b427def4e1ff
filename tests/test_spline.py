"""rfa._spline.PiecewiseCubics against scipy's interpolating splines (the independent reference)."""

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from rfa._spline import PiecewiseCubics


def _reference(x, y, q):
    """scipy's not-a-knot spline; above x[-1] its end value and slope, below x[0] its end cubic."""
    s = make_interp_spline(x, y, k=min(3, x.size - 1), axis=0)
    out = s(np.minimum(q, x[-1]))
    above = q > x[-1]
    if above.any() and x.size > 1:
        out[above] += (q[above] - x[-1])[:, None, None] * s.derivative()(x[-1])[None]
    return out


@pytest.mark.parametrize("n", [2, 3, 4, 9])
def test_equals_scipy_inside_and_outside(n):
    rng = np.random.default_rng(n)
    x = np.sort(rng.uniform(0.0, 3.0, n))
    x[0] = 0.0
    y = rng.normal(size=(n, 3, 2))
    x2 = x[1:] if n > 2 else x  # a second table on its own abscissae (a subset, as A''/k on k > 0)
    y2 = rng.normal(size=(x2.size, 2, 2))
    q = np.concatenate([rng.uniform(-0.2, 4.0, 200), x, x2])  # unsorted, at and between the breakpoints
    a, b = PiecewiseCubics([(x, y), (x2, y2)])(q)
    np.testing.assert_allclose(a, _reference(x, y, q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, _reference(x2, y2, q), rtol=1e-12, atol=1e-12)
    s = np.sort(q)  # the sorted path gives the same numbers
    np.testing.assert_allclose(PiecewiseCubics([(x, y)])(s)[0], _reference(x, y, s), rtol=1e-12, atol=1e-12)


def test_one_point_is_constant():
    (out,) = PiecewiseCubics([(np.array([0.5]), np.array([[2.0]]))])(np.array([0.0, 0.5, 3.0]))
    np.testing.assert_array_equal(out, [[2.0], [2.0], [2.0]])
