"""Mode tracking shared by the solvers (flutter._tracking): the rigid-body starts."""

import numpy as np

from flutter._tracking import start_rigid_branches


def test_rigid_branches_take_one_zero_root_and_the_short_period():
    """Two rigid branches (p0 = 0) and one flexible: the zero roots (two, noise apart) count once, so the
    second rigid branch takes the short period, not the other zero root; the flexible branch is untouched."""
    e = np.eye(4, dtype=complex)
    p0 = np.array([0.0, 0.0, 5j])
    x0 = e[[0, 1, 2]]  # plunge, pitch, a flexible mode (unit vectors in a 4-d state space)
    vals = np.array([2e-6, -1e-6, -1.0 + 1.0j, 5.1j])
    vecs = np.stack([e[0], e[0] + 1e-3 * e[3], (e[0] + 0.05 * e[1] + e[3]) / np.sqrt(2.0025), e[2]], axis=1)
    zero = np.abs(vals) < 1e-3
    p, x = start_rigid_branches(p0, x0, np.ones(3, int), 6.0, vals, vecs, zero)
    assert p[0] == -1e-6 and p[1] == -1.0 + 1.0j and p[2] == 5j  # the smallest zero root, the short period
    np.testing.assert_array_equal(x[1], vecs[:, 2])
    np.testing.assert_array_equal(x[2], x0[2])
    p_none, _ = start_rigid_branches(np.array([5j]), x0[[2]], np.ones(1, int), 6.0, vals, vecs, zero)
    assert p_none[0] == 5j
