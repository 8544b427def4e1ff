"""Shared fixtures of the test suite (add fixtures; never remove one)."""

import signal

import numpy as np
import pytest

import rfa


def _roger_lstsq(table, lags):
    """Roger model of ``table`` with the given lags by plain linear least squares (test helper only).

    A(ik) ~ A0 + ik A1 - k^2 A2 + sum_j ik/(ik + b_j) A_{2+j}, real coefficients, real and
    imaginary parts stacked; all elements share the design matrix.
    """
    s = 1j * table.k
    X = np.stack([np.ones_like(s), s, s**2] + [s / (s + b) for b in lags], axis=1)
    Xr = np.concatenate([X.real, X.imag])
    m = table.n_modes
    Y = table.A.reshape(table.n_k, m * m)
    coef, *_ = np.linalg.lstsq(Xr, np.concatenate([Y.real, Y.imag]), rcond=None)
    coef = coef.reshape(-1, m, m)
    return rfa.RogerModel(coef[0], coef[1], coef[2], lags, coef[3:], table.reference_length)


@pytest.fixture
def roger_lstsq():
    """Factory ``roger_lstsq(table, lags) -> rfa.RogerModel`` (least squares, lags fixed)."""
    return _roger_lstsq


@pytest.fixture(autouse=True, scope="session")
def _single_threaded_blas():
    """Run BLAS/LAPACK on one thread: the suite's matrices are small, and on a loaded 2-core
    machine threaded OpenBLAS made a matrix-pencil QR 40x slower (22 s against 0.5 s)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield


@pytest.fixture(scope="session")
def nastran_like():
    """``flutter.cases.nastran_like_wing()`` (a DLM wing as a Nastran user's table; its tables are cached)."""
    from flutter.cases import nastran_like_wing

    return nastran_like_wing()


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler for the test (pytest run in a shell's background inherits SIG_IGN)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session")
def free_section():
    """A free-flying typical section (K = 0: rigid plunge and pitch; a = -0.8, x_theta = 0.1, so the
    centre of gravity lies ahead of the aerodynamic centre and the short period is stable), its pitch
    coordinate in other units (theta = 0.01 theta': the short period's vector is then mostly plunge,
    as on a wing in modal units), and 8 structural modes without aerodynamic coupling (2m = 20, the
    solvers' local Newton path). Returns (system, table, the same without the change of units)."""
    import flutter
    from scipy.linalg import block_diag
    from flutter.cases import typical_section

    case = typical_section(a=-0.8, x_theta=0.1)
    s0, tab0 = case.system, case.gaf(np.linspace(0.0, 2.0, 41))
    T, n = np.diag([1.0, 0.01]), 8
    K = block_diag(np.zeros((2, 2)), np.diag((3.0 * np.arange(1, n + 1)) ** 2))
    system = flutter.AeroelasticSystem(K, block_diag(T @ s0.M @ T, np.eye(n)), reference_length=s0.reference_length,
                                       density=s0.density)
    A = np.zeros((tab0.n_k, n + 2, n + 2), complex)
    A[:, :2, :2] = T @ tab0.A @ T
    plain = flutter.AeroelasticSystem(np.zeros((2, 2)), s0.M, reference_length=s0.reference_length, density=s0.density)
    return system, rfa.GAFTable(tab0.k, A, reference_length=tab0.reference_length), (plain, tab0)


@pytest.fixture(scope="session")
def free_section_ms4(free_section):
    """The free section in its own units (two rigid modes) with a 4-pole MS fit, whose slowest lag is slower
    than the rigid roots, and seven speeds: (system, model, V)."""
    _, _, (system, table) = free_section
    return system, rfa.fit_minimum_state(table, 4), np.linspace(0.5, 2.0, 7)


@pytest.fixture(autouse=True, scope="session")
def _flutter_analysis_for_rfa():
    """rfa.fit_for_flutter finds flutter's analysis through the entry point of pyproject.toml once the
    package is installed (pip install -e .); a source tree run before that gets it registered explicitly."""
    import rfa

    try:
        rfa.flutter_analysis()
    except LookupError:
        import flutter

        rfa.register_flutter_analysis(flutter.FitAnalysis(), name="flutter")
    yield
