"""Task functions of the parallel studies give what the direct calls give."""

import numpy as np
import pytest

import rfa
from flutter.cases import typical_section
from flutter.parallel import run_tasks
from flutter.study._tasks import selection_task


def test_selection_task_matches_select_poles(tmp_path):
    tab = typical_section().gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    tasks = {form: dict(table="section", formulation=form, max_states=4 if form == "roger" else 3)
             for form in ("ms", "roger")}
    study = run_tasks(selection_task, tasks, tmp_path / "s", shared={"tables": {"section": tab}},
                      scheduler="serial", progress=False)
    for form, res in study.items():
        with pytest.warns(RuntimeWarning) as caught:  # the sizes tried are below the target, as the task records
            direct = rfa.select_poles(tab, form, max_states=tasks[form]["max_states"], tol=1e-3, restarts=3,
                                      stop_at_tol=False)
        assert any("reaches J <= 0.001" in str(w.message) for w in caught)
        assert sorted({str(w.message) for w in caught}) == res["warnings"]
        np.testing.assert_array_equal(res["n_states"], [p.n_states for p in direct.points])
        np.testing.assert_allclose(res["J"], [p.J for p in direct.points], rtol=1e-6)
    # on the section, Roger with n lags and MS with n poles reach the same J
    # (the circulatory part is C(s) times a rank-one matrix, so every lag matrix is rank one): MS needs half the states
    assert study["roger"]["J"][0] == pytest.approx(study["ms"]["J"][0], rel=1e-3)


def test_formulation_task_matches_the_direct_calls(tmp_path):
    import flutter
    from flutter.study import formulation_task

    case = typical_section()
    tab = case.gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    V = np.linspace(1.8, 2.6, 17)
    cases = {"section": dict(table=tab, backward_table=None, system=case.system, speeds=V)}
    tasks = {("section", "als", 2): dict(case="section", formulation="als", size=2, options={"restarts": 1})}
    study = run_tasks(formulation_task, tasks, tmp_path / "f", shared={"cases": cases}, scheduler="serial",
                      progress=False)
    res = study[("section", "als", 2)]
    model = rfa.fit(tab, "als", 2, restarts=1)
    assert res["n_states"] == 2 and res["J"] == pytest.approx(rfa.fit_error(model, tab).J, rel=1e-9)
    V_f, omega_f = flutter.state_space_eigen(case.system, model, V).flutter_point()
    assert res["flutter_velocity"] == pytest.approx(V_f, rel=1e-9)
    assert res["flutter_frequency"] == pytest.approx(omega_f, rel=1e-9)


def test_phase_sweep_task_result_survives_the_store_and_pickling(tmp_path):
    """The task's FlutterResult comes back through the task store (JSON + npz) and pickle with the same
    flutter point, crossings and humps as the task computed, without the solver."""
    import pickle

    import flutter
    from flutter.parallel import sweep
    from flutter.study import phase_sweep_task

    speeds = np.linspace(120.0, 240.0, 13)
    opts = dict(n_panels=40)
    direct = phase_sweep_task(opts, 0, speeds)
    study = sweep(phase_sweep_task, {"phase_number": [0]}, tmp_path / "p",
                  shared={"row_options": opts, "speeds": speeds}, scheduler="serial", progress=False)
    stored = study.at(phase_number=0)
    for out in (stored, pickle.loads(pickle.dumps(direct))):
        res = flutter.FlutterResult.from_dict(out["result"])
        np.testing.assert_array_equal(res.eigenvalues, flutter.FlutterResult.from_dict(direct["result"]).eigenvalues)
        point = res.flutter_point()
        if np.isnan(direct["flutter_velocity"]):
            assert point is None
        else:
            assert point[0] == pytest.approx(direct["flutter_velocity"], rel=1e-12)
        assert [c.as_dict() for c in res.crossings()] == direct["result"]["crossings"]
        assert [h.as_dict() for h in res.humps()] == direct["result"]["humps"]
