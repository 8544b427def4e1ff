r"""Interpolating splines of tabulated matrices, evaluated together as piecewise cubics.

The double scanning (:func:`flutter.pk`) evaluates the splines of a GAF table (:math:`A'(k)`
and :math:`A''(k)/k`, each m x m) at thousands of reduced frequencies per sweep; besides
the LU of the flutter matrix, that is where its time goes. Here the not-a-knot cubic
splines of several tables (each over its own abscissae) are rewritten once as cubic
polynomials on the union of their breakpoints,

.. math:: S(x) = \sum_{j=0}^{3} C_{ij}\,(x - x_i)^j, \qquad x_i \le x < x_{i+1},

with the coefficients :math:`C_{ij}` of all tables side by side, so that the points of one
interval are evaluated by one small matrix product, (points, 4) times (4, entries): the
coefficients are read once per interval, not once per point, and every table comes out of
the same product. That is several times faster than the point-by-point evaluation of
:class:`scipy.interpolate.BSpline` on such wide outputs, and equal to it to rounding.

Outside the abscissae of a spline: below its first point its end cubic is continued (the
short gap down to k = 0 of a table that starts at k > 0), or, for a table declared *even*,
the even quadratic through its first two points,
:math:`S(x) = y_1 + \beta (x^2 - x_1^2)`, :math:`\beta = (y_2 - y_1)/(x_2^2 - x_1^2)`, a
function of :math:`x^2` as an even function is near 0 (the end cubic has odd terms, so its
value at 0 can be off by more than the table's first value: see :class:`rfa.GAFTable`);
above its last point, its end value and slope, :math:`S(x_n) + (x - x_n)S'(x_n)` (the growth
of a cubic would be meaningless there). All are pieces of the same representation (the
last piece is linear, an even first piece starts at 0).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

__all__ = ["PiecewiseCubics"]


class PiecewiseCubics:
    """Not-a-knot cubic interpolating splines of several tables, evaluated together.

    Each spline has degree min(3, nx - 1): linear through two points, constant for one.

    Parameters
    ----------
    tables : sequence of (x, y)
        ``x`` (nx,) increasing abscissae, ``y`` (nx, ...) real values; each table may have
        its own abscissae and trailing shape.
    even : sequence of bool, optional
        Per table: continue it below ``x[0] > 0`` down to 0 as an even function (see the
        module notes; default False, the end cubic).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0.0, 1.0, 5)
    >>> s = PiecewiseCubics([(x, x**3), (x[1:], np.stack([x[1:], 1 - x[1:]], axis=1))])
    >>> cube, lines = s(np.array([0.5, 2.0]))  # exact inside; the end value and slope above x = 1
    >>> cube
    array([0.125, 4.   ])
    >>> lines
    array([[ 0.5,  0.5],
           [ 2. , -1. ]])
    """

    def __init__(self, tables, even=None):
        tables = [(np.asarray(x, dtype=float), np.asarray(y, dtype=float)) for x, y in tables]
        even = [False] * len(tables) if even is None else [bool(e) for e in even]
        if len(even) != len(tables):
            raise ValueError(f"even must have one entry per table ({len(tables)}), got {len(even)}")
        even = [e and x.size > 1 and x[0] > 0 for e, (x, _) in zip(even, tables)]
        self.shapes = [y.shape[1:] for _, y in tables]
        self.sizes = [int(np.prod(s, dtype=int)) for s in self.shapes]
        # the union of the abscissae (and 0, where an even continuation starts)
        self.breaks = np.unique(np.concatenate([x for x, _ in tables] + [[0.0]] * any(even)))
        left = self.breaks
        blocks = []
        for (x, y), e in zip(tables, even):
            c = self._taylor(x, y.reshape(x.size, -1), left)
            if e:  # the pieces below x[0]: y_1 + beta (x^2 - x_1^2), in powers of (x - left)
                y2 = y.reshape(x.size, -1)
                beta = (y2[1] - y2[0]) / (x[1] ** 2 - x[0] ** 2)
                for i in np.flatnonzero(left < x[0]):
                    a = left[i]
                    c[i] = 0.0
                    c[i, 0] = y2[0] + beta * (a * a - x[0] ** 2)
                    c[i, 1] = 2.0 * a * beta
                    c[i, 2] = beta
            blocks.append(c)
        # per table (pieces, 4, entries): the piece from the last breakpoint on is linear (see _taylor)
        self.coef = [np.ascontiguousarray(c) for c in blocks]

    @staticmethod
    def _taylor(x, y, left):
        """Power-basis coefficients (len(left), 4, P) of the spline of (x, y) at the points ``left``.

        Piece i starts at left[i]; the last piece is the linear continuation beyond x[-1]
        (for every piece starting at or beyond x[-1]).
        """
        out = np.zeros((left.size, 4, y.shape[1]))
        if x.size == 1:
            out[:, 0] = y[0]
            return out
        deg = min(3, x.size - 1)
        spline = make_interp_spline(x, y, k=deg, axis=0)
        hi = x[-1]
        inside = left < hi
        for j in range(deg + 1):  # the j-th derivative from the right at the piece's start, / j!
            d = spline if j == 0 else spline.derivative(j)
            out[inside, j] = d(left[inside]) / float(np.prod(np.arange(1, j + 1)))
        beyond = ~inside
        if beyond.any():
            value, slope = spline(hi), spline.derivative(1)(hi)
            out[beyond, 0] = value[None] + (left[beyond] - hi)[:, None] * slope[None]
            out[beyond, 1] = slope[None]
        return out

    def __call__(self, x):
        """The splines at ``x`` (n,): a list of arrays, one per table, each (n, ...).

        Points are taken in runs of the same piece, each run one product per table written
        in place: in the given order when it has few runs (sorted or nearly sorted input),
        else after sorting by piece.
        """
        x = np.asarray(x, dtype=float)
        n = x.size
        piece = np.searchsorted(self.breaks, x, side="right") - 1  # at most the last piece
        np.maximum(piece, 0, out=piece)  # below the first breakpoint: the first piece continued
        t = x - self.breaks[piece]
        powers = np.empty((n, 4))  # 1, t, t^2, t^3
        powers[:, 0] = 1.0
        powers[:, 1] = t
        np.multiply(t, t, out=powers[:, 2])
        np.multiply(powers[:, 2], t, out=powers[:, 3])
        outs = [np.empty((n, c.shape[2])) for c in self.coef]
        starts = np.concatenate(([0], np.flatnonzero(piece[1:] != piece[:-1]) + 1)) if n else np.zeros(0, int)
        if n == 0 or starts.size <= 2 * np.count_nonzero(np.bincount(piece)) + 8:  # few runs: in the given order
            ends = np.append(starts[1:], n)
            for a, b in zip(starts.tolist(), ends.tolist()):
                i = piece[a]
                for c, out in zip(self.coef, outs):
                    np.matmul(powers[a:b], c[i], out=out[a:b])
        else:
            order = np.argsort(piece, kind="stable")
            ps, w = piece[order], powers[order]
            starts = np.concatenate(([0], np.flatnonzero(ps[1:] != ps[:-1]) + 1))
            ends = np.append(starts[1:], n)
            for c, out in zip(self.coef, outs):
                buf = np.empty_like(out)
                for a, b in zip(starts, ends):
                    np.matmul(w[a:b], c[ps[a]], out=buf[a:b])
                out[order] = buf
        return [out.reshape((n,) + shape) for out, shape in zip(outs, self.shapes)]
