"""Every registered formulation: fitted through the registry, its model through every solver, Newmark and export.

One parametrised test over the registry (the peers when installed). The references are
independent of each formulation: the fixed point and the state-space eigenvalues solve the
same flutter equation by two routes; Newmark (1/4, 1/2) is the trapezoidal rule on the
exported first-order matrix; the frequency response through ``model(ik)`` is the exported
transfer matrix; the flutter speed of a small model lies within 3 % of p-k on the table.
"""

import warnings

import numpy as np
import pytest

import flutter
import rfa
from flutter.cases import compressor_row, typical_section

SIZES = {"roger": 1, "ms": 2, "als": 2, "extended": 2, "vf": 2, "aaa": 6, "ms-complex": 2}
NAMES = list(rfa.formulations())


@pytest.fixture(scope="module")
def section():
    case = typical_section()
    table = case.gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    V = np.linspace(1.6, 2.6, 21)
    return case.system, table, None, V, flutter.pk(case.system, table, V).flutter_point()


@pytest.fixture(scope="module")
def compressor():
    row = compressor_row(mach=0.0)  # incompressible strips: the complex-mode path without acoustic resonances
    table = row.gaf(1)
    return row.system(1), table, row.gaf(row.n_blades - 1, k=table.k), np.linspace(*row.speed_range, 11), None


def _fit(name, table, back):
    form = rfa.get_formulation(name)
    if not form.available():
        pytest.skip(f"{name} needs {form.requires} (extra {form.extra})")
    options = {"backward_table": back} if back is not None else {}
    if back is not None and "backward_table" not in form.accepted_options():
        pytest.skip(f"{name} does not fit two travelling directions")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return form.fit(table, SIZES.get(name, 2), **options)


def _through_every_solver(system, model, V, tmp_path):
    ss = flutter.state_space_eigen(system, model, V)
    fp = flutter.fixed_point(system, model, V, eps2=1e-13)
    assert fp.converged.all()
    np.testing.assert_allclose(fp.eigenvalues, ss.eigenvalues, rtol=1e-7)
    v = float(V[len(V) // 2])
    A, B, C, _ = flutter.to_state_space(system, model, v)
    assert A.shape[0] == 2 * system.n_modes + model.n_states
    assert flutter.to_scipy(system, model, v).A.shape == A.shape
    dt = flutter.time_step(system, 60, model=model, velocity=v)
    v0 = flutter.initial_velocity(system)
    out = flutter.newmark(system, model, v, dt, 30, v0=v0)
    step = np.linalg.solve(np.eye(A.shape[0]) - 0.5 * dt * A, np.eye(A.shape[0]) + 0.5 * dt * A)
    y = np.concatenate([np.zeros(system.n_modes), v0, np.zeros(model.n_states)])
    y = np.linalg.matrix_power(step, 30) @ y
    np.testing.assert_allclose(np.concatenate([out.q[-1], out.qdot[-1], out.z[-1]]), y, rtol=1e-8,
                               atol=1e-10 * np.abs(y).max())
    omegas = np.abs(ss.eigenvalues[len(V) // 2].imag[:2])
    force = np.ones(system.n_modes)
    q = flutter.frequency_response(system, model, v, omegas, force)
    for w, qw in zip(omegas, q):
        np.testing.assert_allclose(qw, C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B @ force), rtol=1e-8)
    model.save(tmp_path / "model.npz")
    back, _ = rfa.load_model(tmp_path / "model.npz")
    np.testing.assert_array_equal(back(np.array([0.3j, 1.0j])), model(np.array([0.3j, 1.0j])))
    assert back.two_sided == model.two_sided and type(back) is type(model)
    return ss


@pytest.mark.parametrize("name", NAMES)
def test_every_formulation_through_every_solver_on_the_section(name, section, tmp_path):
    system, table, _, V, (V_pk, _) = section
    model = _fit(name, table, None)
    assert isinstance(model, rfa.AeroModel) and model.n_states >= 1
    assert model.fit_info["J"] == pytest.approx(rfa.fit_error(model, table).J, rel=1e-6)
    ss = _through_every_solver(system, model, V, tmp_path)
    V_f, _ = ss.flutter_point()
    assert abs(V_f / V_pk - 1) < 0.03


@pytest.mark.parametrize("name", NAMES)
def test_every_two_sided_formulation_through_every_solver_on_complex_modes(name, compressor, tmp_path):
    system, table, back, V, _ = compressor
    model = _fit(name, table, back)
    assert model.is_complex and model.two_sided is True
    _through_every_solver(system, model, V, tmp_path)


def _resonant_table():
    """A 2 x 2 table with a lightly damped resonance: real pole -0.3 and the pair -0.04 +- 0.7 i, rank-one factors."""
    rng = np.random.default_rng(21)
    m = 2
    R = np.zeros((3, 3))
    R[0, 0] = -0.3
    R[1:, 1:] = [[-0.04, 0.7], [-0.7, -0.04]]
    true = rfa.MinimumStateModel(rng.normal(size=(m, m)), rng.normal(size=(m, m)), 0.1 * rng.normal(size=(m, m)),
                                 rng.normal(size=(m, 3)), R, rng.normal(size=(3, m)), 1.0)
    k = np.r_[0.0, np.linspace(0.02, 1.6, 50)]
    return rfa.GAFTable(k, true(1j * k), 1.0), true


def test_vector_fitting_of_a_resonant_table_recovers_the_pole_pair():
    tab, true = _resonant_table()
    if not rfa.get_formulation("vf").available():
        pytest.skip("scikit-rf not installed")
    model = rfa.fit(tab, "vf", 3, complex_pairs=1)
    np.testing.assert_allclose(np.sort_complex(model.poles), np.sort_complex(true.poles), rtol=1e-8)
    assert model.n_states == 3 and model.has_complex_poles


def test_complex_pole_minimum_state_recovers_the_pole_pair():
    """Acceptance of issue 15: the complex-pole NLS (the "ms-complex" formulation) on a resonant table."""
    if "ms-complex" not in rfa.formulations():
        pytest.skip("the minimum-state NLS has no complex_pairs option yet (formulation 'ms-complex')")
    tab, true = _resonant_table()
    model = rfa.fit(tab, "ms-complex", 3, complex_pairs=1)
    assert model.n_states == 3 and model.has_complex_poles
    np.testing.assert_allclose(np.sort_complex(model.poles), np.sort_complex(true.poles), rtol=1e-8)
    assert rfa.fit_error(model, tab).J < 1e-8
