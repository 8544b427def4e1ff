"""flutter.aero.dlm: panels, symmetry, the sub-lattice evaluation, and the DLM against independent theories.

References: Prandtl's lifting line (Glauert's Fourier solution, here in the test) for the steady
lift slope, Goethert's rule for compressibility, Theodorsen's section theory for the unsteady lift.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from flutter.aero.dlm import DoubletLattice, PanelMesh, downwash, gaf_table, planform
from flutter.aero.theodorsen import section_matrix, theodorsen


def lifting_line_slope(aspect_ratio, n_terms=40, a0=2 * np.pi):
    """Lift slope (per rad) of a rectangular wing by Prandtl's lifting line, Glauert's Fourier series.

    Gamma = 4 s V sum A_n sin(n phi), y = -s cos(phi); collocation of the monoplane equation
    sum A_n sin(n phi) (sin phi + n mu) = mu alpha sin phi, mu = a0 c / (8 s), odd n (symmetric
    loading), on half the span; C_L = pi AR A_1.
    """
    n = 2 * np.arange(n_terms) + 1
    phi = (np.arange(1, n_terms + 1) - 0.5) * np.pi / (2 * n_terms)
    mu = a0 / (4 * aspect_ratio)  # chord 1, semi-span AR / 2
    M = np.sin(np.outer(phi, n)) * (np.sin(phi)[:, None] + n[None, :] * mu)
    A = np.linalg.solve(M, mu * np.sin(phi))
    return np.pi * aspect_ratio * A[0]


def lift_slope(mesh, mach):
    dlm = DoubletLattice(mesh, symmetry="symmetric")
    cp = dlm.pressure(np.ones((mesh.n_panels, 1)), mach, [0.0])  # w = alpha = 1 rad
    return float((mesh.area @ cp[0, :, 0]).real / mesh.area.sum())


# ------------------------------------------------------------------------------------- panels
def test_planform_geometry():
    mesh = planform(10.0, 2.0, 1.0, sweep_deg=30.0, dihedral_deg=5.0, n_chord=4, n_span=10, origin=(1.0, 0.0, 0.0))
    assert mesh.n_panels == 40
    assert mesh.area.sum() == pytest.approx(15.0, rel=1e-12)  # trapezoid in the plane of the surface
    g = np.radians(5.0)
    np.testing.assert_allclose(mesh.normal, np.tile([0.0, -np.sin(g), np.cos(g)], (40, 1)), atol=1e-14)
    tip = mesh.corners[-4:]  # last strip: its outboard leading edge
    y_tip = 10.0 * np.cos(g)
    assert tip[0, 3, 1] == pytest.approx(y_tip)
    # the quarter-chord line is swept by 30 degrees in the xy projection
    x_qc_tip = tip[0, 3, 0] + 0.25 * 1.0
    assert np.degrees(np.arctan((x_qc_tip - (1.0 + 0.25 * 2.0)) / y_tip)) == pytest.approx(30.0, abs=1e-10)
    # doublet and collocation points at 1/4 and 3/4 of each box
    P = mesh.corners[0]
    lm = 0.5 * (P[1] - P[0] + P[2] - P[3])  # mean chord vector of the box
    np.testing.assert_allclose(mesh.point_l[0], P[0] + 0.25 * lm + 0.5 * (P[3] - P[0]), atol=1e-14)
    np.testing.assert_allclose(mesh.point_j[0], P[0] + 0.75 * lm + 0.5 * (P[3] - P[0]), atol=1e-14)


def test_mirrored_mesh_runs_left_to_right():
    mesh = planform(4.0, 1.0, n_chord=2, n_span=3, dihedral_deg=10.0)
    image = mesh.mirrored()
    np.testing.assert_allclose(image.normal, mesh.normal * [1, -1, 1], atol=1e-15)
    assert np.all(image.corners[:, 3, 1] > image.corners[:, 0, 1])  # corner 4 outboard of corner 1 in +y
    np.testing.assert_allclose(image.point_j, mesh.point_j * [1, -1, 1], atol=1e-15)
    np.testing.assert_allclose(image.area, mesh.area)


@pytest.mark.parametrize("bad, match", [
    (dict(span=-1.0), "span"), (dict(root_chord=0.0), "root_chord"), (dict(n_chord=0), "n_chord"),
    (dict(n_span=[0.0, 0.6, 0.5, 1.0]), "n_span"), (dict(sweep_deg=85.0), "sweep_deg"),
    (dict(dihedral_deg=90.0), "dihedral_deg"), (dict(origin=(0.0, 1.0)), "origin"),
])
def test_planform_bad_input(bad, match):
    args = dict(span=4.0, root_chord=1.0, n_chord=2, n_span=2)
    args.update(bad)
    with pytest.raises(ValueError, match=match):
        planform(**args)


def test_bad_input_names_the_argument():
    mesh = planform(4.0, 1.0, n_chord=2, n_span=4)
    with pytest.raises(ValueError, match="mach"):
        gaf_table(mesh, [0.0], 1.0, displacement=np.ones(8), slope=np.zeros(8), reference_length=0.5)
    with pytest.raises(ValueError, match="displacement"):
        gaf_table(mesh, [0.0], 0.0, displacement=np.ones(7), slope=np.zeros(8), reference_length=0.5)
    with pytest.raises(ValueError, match="k must be strictly increasing"):
        gaf_table(mesh, [0.5, 0.1], 0.0, displacement=np.ones(8), slope=np.zeros(8), reference_length=0.5)
    with pytest.raises(ValueError, match="y >= 0"):
        DoubletLattice(planform(4.0, 1.0, n_chord=2, n_span=4, origin=(0, -1.0, 0)), symmetry="symmetric")
    with pytest.raises(ValueError, match="degenerate"):
        PanelMesh(np.zeros((1, 4, 3)))


def test_import_keeps_numpy_error_state():
    """panelaero sets np.seterr(all='ignore') at import; the project must not inherit it."""
    state = np.geterr()
    DoubletLattice(planform(2.0, 1.0, n_chord=2, n_span=2)).steady_matrix(0.0)
    assert np.geterr() == state


# ------------------------------------------------------------------------------------- evaluation
@pytest.mark.parametrize("symmetry", [None, "symmetric", "antisymmetric"])
def test_sub_lattice_equals_direct_evaluation(symmetry):
    mesh = planform(3.0, 1.0, n_chord=4, n_span=6)
    fast = DoubletLattice(mesh, symmetry=symmetry)
    direct = DoubletLattice(mesh, symmetry=symmetry, lattice=False)
    assert fast.n_kernel_panels < direct.n_kernel_panels
    for mach, kb in [(0.0, 0.0), (0.6, 0.0), (0.0, 0.8), (0.7, 3.0)]:
        A, B = fast.downwash_matrix(mach, kb), direct.downwash_matrix(mach, kb)
        assert np.abs(A - B).max() <= 1e-12 * np.abs(B).max()


@pytest.mark.parametrize("symmetry, sign", [("symmetric", 1.0), ("antisymmetric", -1.0)])
def test_symmetry_equals_full_span(symmetry, sign):
    """The half wing with its image gives the pressures of the full-span mesh under (anti)symmetric downwash."""
    half = planform(3.0, 1.0, n_chord=3, n_span=4)
    full = PanelMesh.concatenate([half, half.mirrored()])
    rng = np.random.default_rng(0)
    w = rng.standard_normal((half.n_panels, 2))
    for mach, kb in [(0.0, 0.0), (0.5, 1.2)]:
        cp_half = DoubletLattice(half, symmetry=symmetry).pressure(w, mach, [kb])[0]
        cp_full = DoubletLattice(full, lattice=False).pressure(np.vstack([w, sign * w]), mach, [kb])[0]
        np.testing.assert_allclose(cp_half, cp_full[:half.n_panels], rtol=1e-10, atol=1e-12 * np.abs(cp_full).max())
        np.testing.assert_allclose(sign * cp_half, cp_full[half.n_panels:], rtol=1e-10,
                                   atol=1e-12 * np.abs(cp_full).max())


def test_steady_lift_slope_against_lifting_line():
    """Rectangular wing of aspect ratio 20: VLM lift slope within 3 % of Prandtl's lifting line."""
    mesh = planform(10.0, 1.0, n_chord=8, n_span=40)
    cla = lift_slope(mesh, 0.0)
    ref = lifting_line_slope(20.0)  # 5.544 per rad
    assert abs(cla / ref - 1) < 0.03


def test_prandtl_glauert_trend():
    """M = 0.5 over M = 0 against Goethert's rule: the wing of aspect ratio beta AR, over beta (within 2 %)."""
    mesh = planform(10.0, 1.0, n_chord=8, n_span=40)
    beta = np.sqrt(1 - 0.5**2)
    ratio = lift_slope(mesh, 0.5) / lift_slope(mesh, 0.0)
    ref = lifting_line_slope(20.0 * beta) / beta / lifting_line_slope(20.0)  # 1.137
    assert abs(ratio / ref - 1) < 0.02


def test_dlm_tends_to_vlm_as_k_goes_to_zero():
    """A(ik) -> A(0) (steady VLM) as k -> 0, the difference shrinking with k."""
    mesh = planform(4.0, 1.0, n_chord=4, n_span=8)
    xj, xl = mesh.point_j[:, 0], mesh.point_l[:, 0]
    H = np.stack([np.ones_like(xj), -(xj - 0.3)], axis=1)
    D = np.stack([0 * xj, -np.ones_like(xj)], axis=1)
    HL = np.stack([np.ones_like(xl), -(xl - 0.3)], axis=1)
    tab = gaf_table(mesh, [0.0, 1e-4, 1e-3], 0.4, displacement=H, slope=D, force_displacement=HL,
                    reference_length=0.5, symmetry="symmetric")
    A0 = tab.A[0]
    scale = np.abs(A0).max()
    d4, d3 = np.abs(tab.A[1] - A0).max() / scale, np.abs(tab.A[2] - A0).max() / scale
    assert d4 < 1e-3
    assert d3 / d4 > 5  # the difference vanishes with k (first order: the damping terms)


def _geometric(n, first, total):
    r = brentq(lambda r: first * (r**n - 1) / (r - 1) - total, 1.0001, 3.0)
    return np.r_[0.0, np.cumsum(first * r ** np.arange(n)) / total]


@pytest.mark.parametrize("method", ["parabolic", "quartic"])
def test_section_lift_against_theodorsen(method):
    """Mid-span lift of an aspect ratio 40 wing at M = 0 within 5 % of Theodorsen at k = 0.1-1 (b = 0.5).

    Measured: parabolic 0.5-2.0 %, quartic 0.2-3.3 % (boxes of aspect ratio 2 at mid-span; with
    boxes of aspect ratio 8 the parabolic kernel is 6.6 % off at k = 1, the quartic 2.2 %)."""
    b, k = 0.5, np.array([0.1, 0.3, 0.6, 1.0])
    mesh = planform(20.0, 2 * b, n_chord=8, n_span=_geometric(10, 0.25, 20.0))  # narrow strips at mid-span
    dlm = DoubletLattice(mesh, symmetry="symmetric", method=method)
    xj = mesh.point_j[:, 0]
    # plunge up by b (h/b = -1 in Theodorsen's h-down convention) and pitch about mid-chord (a = 0)
    H = np.stack([np.full_like(xj, b), -(xj - b)], axis=1)
    D = np.stack([0 * xj, -np.ones_like(xj)], axis=1)
    cp = dlm.pressure(downwash(H, D, k / b), 0.0, k / b)
    mid = mesh.strip == 0
    width = mesh.corners[mid][0, 3, 1] - mesh.corners[mid][0, 0, 1]
    cl = (mesh.area[mid] @ cp[:, mid, :]) / (width * 2 * b)  # (nk, 2): section lift coefficients
    hat = section_matrix(1j * k, 0.0, C=theodorsen(k))
    ref = np.stack([-np.pi * hat[:, 0, 0], np.pi * hat[:, 0, 1]], axis=1)  # C_l = pi (A_hat q)_1
    err = np.abs(cl - ref) / np.abs(ref)
    assert err.max() < 0.05, err


# ------------------------------------------------------------------------------------- modal projection
def test_rigid_modes_generalized_forces_are_integrated_lift_and_moment():
    """A of rigid plunge and pitch = minus the lift and the moment integrated from the box pressures."""
    c, x_ref, k, mach = 1.5, 0.0, np.array([0.0, 0.4]), 0.3  # pitch about the root leading edge
    mesh = planform(5.0, c, 0.8, sweep_deg=20.0, n_chord=5, n_span=8)
    xj, xl = mesh.point_j[:, 0], mesh.point_l[:, 0]
    H = np.stack([np.ones_like(xj), -(xj - x_ref)], axis=1)
    D = np.stack([0 * xj, -np.ones_like(xj)], axis=1)
    HL = np.stack([np.ones_like(xl), -(xl - x_ref)], axis=1)
    tab = gaf_table(mesh, k, mach, displacement=H, slope=D, force_displacement=HL, reference_length=c / 2,
                    symmetry="symmetric")
    dlm = DoubletLattice(mesh, symmetry="symmetric")
    for i, kk in enumerate(k):
        kb = kk / (c / 2)
        for j in range(2):  # motion: plunge, pitch
            w = -(D[:, j] + 1j * kb * H[:, j])
            cp = dlm.pressure(w[:, None], mach, [kb])[0, :, 0]
            force = mesh.area * cp  # per dynamic pressure, along z (planar)
            lift = force.sum()
            moment = (-(mesh.point_l[:, 0] - x_ref) * force).sum()  # nose up about x_ref
            # generalized force -q A q: on plunge the lift, on pitch the nose-up moment
            assert tab.A[i, 0, j] == pytest.approx(-lift, rel=1e-12, abs=1e-14)
            assert tab.A[i, 1, j] == pytest.approx(-moment, rel=1e-12, abs=1e-14)
    # physics: steady plunge has no downwash; pitch up lifts, aft of the leading edge (nose-down moment)
    np.testing.assert_array_equal(tab.A[0, :, 0], 0.0)
    assert tab.A[0, 0, 1].real < 0 and tab.A[0, 1, 1].real > 0
    assert tab.A[1, 0, 0].imag > 0  # plunge damping (positive aerodynamic damping of heave)
