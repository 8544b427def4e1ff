"""select_poles: Pareto front, smallest adequate model, Roger lag optimisation."""

import warnings

import numpy as np
import pytest

import rfa
from flutter.cases import typical_section


@pytest.fixture(scope="module")
def section_table():
    return typical_section().gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])


def test_recovers_the_pole_count_of_known_data():
    rng = np.random.default_rng(2)
    m, poles = 2, np.array([-0.08, -0.5, -2.0])
    true = rfa.MinimumStateModel(rng.normal(size=(m, m)), rng.normal(size=(m, m)), 0.1 * rng.normal(size=(m, m)),
                                 rng.normal(size=(m, 3)), poles, rng.normal(size=(3, m)), 1.0)
    k = np.r_[0.0, np.linspace(0.02, 3.0, 25)]
    tab = rfa.GAFTable(k, true(1j * k), 1.0)
    sel = rfa.select_poles(tab, "ms", max_states=5, tol=1e-7)
    assert sel.model is not None and sel.model.n_states == 3
    assert [p.n_states for p in sel.points] == [1, 2, 3]
    assert sel.points[0].J > sel.points[1].J > 1e-7 >= sel.points[2].J
    np.testing.assert_allclose(np.sort(sel.model.poles), np.sort(poles), rtol=1e-5)


def test_front_is_monotone_and_no_tol_warns(section_table):
    with pytest.warns(RuntimeWarning, match="no ms model"):
        sel = rfa.select_poles(section_table, "ms", max_states=3, tol=1e-9, restarts=2)
    assert sel.model is None and len(sel.points) == 3
    Js = [p.J for p in sel.front]
    assert all(a > b for a, b in zip(Js, Js[1:]))
    for p in sel.points:
        assert p.J == pytest.approx(rfa.fit_error(p.model, section_table).J, rel=1e-12)


def test_no_target_is_a_state_budget(section_table, monkeypatch):
    """tol=None: every size up to max_states is fitted, the model is the one of lowest J (not the largest),
    and nothing is warned. The section's J falls from 0.08 to 5e-4 over 1-4 poles; the 4-pole fit's J as the
    selection sees it is raised 1000 times, so that the lowest J is the 3-pole fit's."""
    import dataclasses

    import rfa._selection as selection

    def worse_at_four(model, table, **kw):
        err = rfa.fit_error(model, table, **kw)
        return dataclasses.replace(err, J=1e3 * err.J) if model.n_states == 4 else err

    monkeypatch.setattr(selection, "fit_error", worse_at_four)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        sel = rfa.select_poles(section_table, "ms", max_states=4, tol=None, restarts=1)
    assert [p.n_states for p in sel.points] == [1, 2, 3, 4] and sel.tol is None
    assert sel.model is sel.points[2].model and sel.points[2].J < min(p.J for p in sel.points[:2] + sel.points[3:])
    assert "tol=None" in repr(sel)
    for bad in ("none", True, 0.0):  # a string, a bool (not the target 1.0), zero
        with pytest.raises(ValueError, match="a state budget"):
            rfa.select_poles(section_table, "ms", tol=bad)
    with pytest.raises(ValueError, match="tol=None .* flutter tolerances decide"):
        rfa.select_poles(section_table, "ms", tol=None, system=typical_section().system, speeds=[1.0, 2.0])


def test_optimised_roger_lags_equal_ms_poles_for_rank_one_lags(section_table):
    # the Theodorsen lag terms of the typical section have rank-one matrices, so Roger with
    # optimal lags and the minimum-state form with as many poles are the same function
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # tol is not reached on purpose
        roger = rfa.select_poles(section_table, "roger", max_states=4, tol=1e-12, stop_at_tol=False)
        ms = rfa.select_poles(section_table, "ms", max_states=2, tol=1e-12, stop_at_tol=False)
    for r, s in zip(roger.points, ms.points):
        assert r.n_states == 2 * s.n_states
        assert r.J == pytest.approx(s.J, rel=1e-5)
        np.testing.assert_allclose(np.sort(-r.model.lags), np.sort(s.model.poles), rtol=1e-4)
    # optimisation improves on log-spaced lags
    fixed = rfa.fit_roger(section_table, np.geomspace(0.05, 1.5, 4)[1:3])
    assert roger.points[1].J < rfa.fit_error(fixed, section_table).J


def test_bad_input(section_table):
    with pytest.raises(ValueError, match="formulation"):
        rfa.select_poles(section_table, "pade")
    with pytest.raises(ValueError, match="each lag costs m = 2 states"):
        rfa.select_poles(section_table, "roger", max_states=1)
    with pytest.raises(ValueError, match="not to formulation='roger'"):
        rfa.select_poles(section_table, "roger", max_states=4, pole_separation=0.2)
    with pytest.raises(ValueError, match="tol"):
        rfa.select_poles(section_table, "ms", tol=-1.0)
    with pytest.raises(ValueError, match="max_states"):
        rfa.select_poles(section_table, "ms", max_states=0)


def test_a_bad_option_is_raised_not_taken_for_too_few_data():
    tab = typical_section().gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    with pytest.raises(ValueError, match="separation"):  # too wide a spacing for 8 poles in the bounds
        rfa.select_poles(tab, "ms", max_states=8, tol=1e-12, pole_separation=4.0, stop_at_tol=False)
