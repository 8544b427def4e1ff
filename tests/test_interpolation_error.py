"""p-k on coarse tables: the interpolation default meets issue 17's targets and reports its error."""

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

import flutter
import rfa
from flutter._interpolation_error import FlutterSensitivity
from flutter.cases import typical_section

SECTION = dict(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
#: flutter point of the section's exact roots (Theodorsen), see studies/pk_interpolation.py
V_EXACT, W_EXACT = 2.18391495927, 0.64898353681
SPEEDS = np.linspace(1.5, 2.6, 45)


def _pk(table, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the plunge root turns real beyond V = 2.25
        return flutter.pk(typical_section(**SECTION).system, table, SPEEDS, **options)


def _errors(res):
    Vf, wf = res.flutter_point()
    true = max(abs(Vf / V_EXACT - 1), abs(wf / W_EXACT - 1))
    est = res.info["interpolation_error"][0]
    assert np.isclose(est["velocity"], Vf, rtol=1e-3) and np.isclose(est["frequency"], wf, rtol=1e-3)
    return Vf / V_EXACT - 1, wf / W_EXACT - 1, true, est["relative_error"]


@pytest.mark.parametrize("nk, target", [(16, 1e-3), (8, 5e-3)])
def test_coarse_section_tables_meet_the_targets_and_the_estimate_brackets_the_error(nk, target):
    tab = typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, nk))
    res = _pk(tab)
    assert res.info["interpolation"]["method"] == "rational" and res.info["interpolation"]["forward"]["n_poles"] >= 4
    dV, dw, true, est = _errors(res)
    assert abs(dV) < target and abs(dw) < target
    assert true / 3 <= est <= 3 * true, (true, est)
    # Loads Kernel's linear interpolation on the same table, and the spline of A''/k: much worse, and said so
    for method, worst in (("linear", 0.08), ("spline", 0.2)):
        dV, dw, true, est = _errors(_pk(tab, interpolation=method))
        assert 3 * target < true < worst and true / 3 <= est <= 3 * true, (method, true, est)


def test_linear_interpolation_reproduces_the_loads_kernel_figure():
    dV, dw, true, est = _errors(_pk(typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 16)),
                                    interpolation="linear"))
    assert -0.0070 < dV < -0.0063  # -0.67 % in the design notes


def test_dense_tables_are_unchanged():
    tab = typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 100))
    points = {m: _pk(tab, interpolation=m).flutter_point() for m in ("rational", "spline")}
    for Vf, wf in points.values():
        assert abs(Vf / V_EXACT - 1) < 5e-5 and abs(wf / W_EXACT - 1) < 2e-4


def test_first_order_sensitivity_against_a_perturbed_table():
    """dA = B + i k C (B, C real) is exact for the spline of A' and A''/k: compare with p-k re-solved."""
    case = typical_section(**SECTION)
    k = np.linspace(0.0, 2.0, 81)
    tab = case.gaf(k)
    rng = np.random.default_rng(0)
    B, C = 1e-4 * rng.standard_normal((2, 2, 2)) * np.abs(tab.A).max()
    moved = rfa.GAFTable(k, tab.A + B[None] + 1j * k[:, None, None] * C[None], reference_length=1.0)
    V0, w0 = _pk(tab, interpolation="spline").flutter_point()
    V1, w1 = _pk(moved, interpolation="spline").flutter_point()
    sens = FlutterSensitivity(case.system, lambda kk: tab.interpolate_parts(kk, method="spline", bounds="extrapolate"),
                              V0, w0)
    assert sens.residual < 1e-9
    dV, dw = sens.delta(B + 1j * sens.k * C)
    assert abs(V1 - V0) > 1e-5
    np.testing.assert_allclose([dV, dw], [V1 - V0, w1 - w0], rtol=2e-3)
    # the backward root of a real system is the conjugate: same speed change, opposite frequency change
    back = FlutterSensitivity(case.system, lambda kk: tab.interpolate_parts(kk, method="spline", bounds="extrapolate"),
                              V0, -w0)
    np.testing.assert_allclose(back.delta(B - 1j * sens.k * C), [dV, -dw], rtol=1e-5)


def test_bad_interpolation_name_is_refused():
    with pytest.raises(ValueError, match="interpolation must be one of 'rational', 'spline', 'linear'"):
        _pk(typical_section(**SECTION).gaf(np.linspace(0.01, 3.0, 8)), interpolation="cubic")


@pytest.mark.parametrize("nk, floor", [(7, 0.0), (9, 1e-5)])
def test_estimate_brackets_the_error_of_a_table_the_study_does_not_use(nk, floor):
    """Tables from k = 0 to 2 (the study's start at k = 0.01 and end at 3): error against the exact flutter point.

    7 k: the error (1.4e-5) is above the study's floor and the estimate within 3x of it; 9 k: both
    are below the floor (1e-5), where the study counts them as agreeing (studies/pk_interpolation.py).
    """
    res = _pk(typical_section(**SECTION).gaf(np.linspace(0.0, 2.0, nk)))
    dV, dw, true, est = _errors(res)
    assert (true > 1e-5) == (floor == 0.0)
    r = max(est, floor) / max(true, floor)
    assert 1 / 3 <= r <= 3, (true, est)
    term = res.info["interpolation_error"][0]["terms"][0]
    assert 0 < term["factor"] <= 1 and term["compared_with"].startswith("rational")


def test_a_complex_root_sees_the_even_and_odd_tables_added_with_their_signs():
    """What the estimate adds for a complex system is the change of A_n(ik) (forward root), of A_n(-ik) (backward).

    Checked on the solver's own even/odd split of two random tables: a change of the "re" and "im"
    tables equal to those tables themselves must be seen as A_n(ik), resp. conj(A_-n(ik)) = A_n(-ik).
    """
    from flutter._interpolation_error import _as_seen
    from flutter._pk import _even_odd_split

    rng = np.random.default_rng(1)
    k = np.linspace(0.0, 1.0, 4)
    A_n, A_m = rng.standard_normal((2, 4, 3, 3)) + 1j * rng.standard_normal((2, 4, 3, 3))
    A_n[0] = A_m[0].conj()  # a steady state: A_n(0) = conj(A_-n(0))
    split = _even_odd_split(rfa.GAFTable(k, A_n, 1.0), rfa.GAFTable(k, A_m, 1.0))
    np.testing.assert_allclose(_as_seen(split["re"].A, "re", 1) + _as_seen(split["im"].A, "im", 1), A_n)
    np.testing.assert_allclose(_as_seen(split["re"].A, "re", -1) + _as_seen(split["im"].A, "im", -1), A_m.conj())


@pytest.mark.slow
def test_study_estimates_bracket_the_errors_of_the_section_and_the_goland_wing():
    """studies/pk_interpolation.py on its two real-mode cases (both spacings, 6-24 k): every table brackets."""
    path = Path(__file__).resolve().parents[1] / "studies" / "pk_interpolation.py"
    spec = importlib.util.spec_from_file_location("pk_interpolation_study", path)
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    rows = study.run(["section", "goland"], [6, 8, 12, 16, 24])
    rational = [r for r in rows if r["method"] == "rational"]
    assert len(rational) == 20 and all(r["brackets"] for r in rational), [
        (r["case"], r["spacing"], r["n_k"], r["ratio"]) for r in rational if not r["brackets"]]
    assert max(max(abs(r["dV"]), abs(r["dw"])) for r in rational if r["n_k"] >= 12) < 1e-5


def test_where_the_tables_errors_cancel_the_estimate_is_their_size_and_bounds_the_point():
    """Compressor row (phase number 1, Mach 0), k = 0 and 5 k linearly spaced: the study's row where the estimate is 46x over.

    Per interpolated table (even "re" and odd "im"), the error of the interpolant against the exact
    aerodynamics at the flutter k, seen by the flutter root through the first-order sensitivity, is
    of the size of the estimate (2.9e-3 each); the two cancel in the flutter point (4.5e-5 against
    p-k on a dense table), which no estimate from the table can know: it is then an upper bound.
    """
    from flutter._interpolation_error import _as_seen
    from flutter._pk import _even_odd_tables
    from flutter.cases import compressor_row

    row = compressor_row(mach=0.0)
    n, N = 1, row.n_blades
    lo, hi = float(row.default_k(n)[1]), float(row.default_k(n)[-1])
    k = np.r_[0.0, np.linspace(lo, hi, 5)]
    forward, backward = row.gaf(n, k=k), row.gaf(N - n, k=k)
    system = row.system(n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = flutter.pk(system, forward, np.linspace(*row.speed_range, 31), backward_table=backward)
        Vf, wf = res.flutter_point()
        kd = np.r_[0.0, np.geomspace(lo, hi, 41)]
        Vd, wd = flutter.pk(system, row.gaf(n, k=kd), np.linspace(155.0, 175.0, 5), backward_table=row.gaf(N - n, k=kd),
                            interpolation="spline", interpolation_error=False).flutter_point()
    true = max(abs(Vf / Vd - 1), abs(wf / wd - 1))
    est = res.info["interpolation_error"][0]
    direction = int(res.direction[est["branch"]])
    tables = _even_odd_tables(forward, backward)
    interp = {name: tables[name].interpolant("rational") for name in ("re", "im")}

    def parts(kk):
        (a, b), (c, d) = interp["re"].parts(kk), interp["im"].parts(kk)
        return a + 1j * c, b + 1j * d

    sens = FlutterSensitivity(system, parts, Vf, direction * wf)
    kf = np.array([sens.k])
    exact = _even_odd_tables(row.gaf(n, k=kf), row.gaf(N - n, k=kf))
    per_table = [sens.delta(_as_seen(exact[name].A[0] - interp[name].values(kf)[0], name, direction))[0] / Vf
                 for name in ("re", "im")]
    e = est["relative_error"]
    assert 2e-3 < abs(per_table[0]) < 4e-3 and 2e-3 < abs(per_table[1]) < 4e-3 and per_table[0] * per_table[1] < 0
    assert all(e / 3 <= abs(x) <= 3 * e for x in per_table), (per_table, e)
    assert true < e / 20, (true, e)  # the point is far more accurate than estimated ...
    assert abs(sum(per_table) + (Vf / Vd - 1)) < 0.3 * true  # ... because the tables' errors cancel in it (exact - interpolated)


def test_no_pole_kept_without_convergence_compares_with_the_spline(nastran_like):
    """Nastran-like DLM wing, Mach 0, its 15 k: the cross-validation keeps no pole (the irregular end k = 5-10
    dominates it) and the candidates agree near the flutter k; the estimate compares with the spline and is
    within 3x of the error against p-k on a dense table around the flutter k (it was 15x under)."""
    wing = nastran_like
    table = wing.gaf(mach=0.0)
    interp = table.interpolant("rational")
    assert interp.n_poles == 0 and not interp.cv_converged
    speeds = np.linspace(160.0, 175.0, 7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the other modes' roots leave the dense table
        res = flutter.pk(wing.system, table, speeds)
        Vf, wf = res.flutter_point()
        est = [e for e in res.info["interpolation_error"] if abs(e["velocity"] - Vf) < 5.0][0]
        dense = wing.gaf(np.linspace(0.9, 1.1, 13) * est["reduced_frequency"], mach=0.0)
        ref = flutter.pk(wing.system, dense, speeds, interpolation="spline", interpolation_error=False)
        point = min((c for c in ref.crossings() if c.onset), key=lambda c: abs(c.velocity - Vf))
    Vd, wd = point.velocity, point.frequency
    true = max(abs(Vf / Vd - 1), abs(wf / wd - 1))
    assert est["terms"][0]["compared_with"].startswith("spline")
    assert 1e-7 < true < 1e-5 and true / 3 <= est["relative_error"] <= 3 * true, (true, est["relative_error"])
