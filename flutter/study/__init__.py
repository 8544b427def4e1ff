"""The main job: the embedded default study and its Markdown/PNG/JSON report.

``flutter study`` (or :func:`run_study`) runs, for each built-in case, the whole chain of
Tran et al. (2003): GAF table, minimum-state fit with automatic pole selection, flutter
diagrams by double scanning and by the fixed point on the fitted model (cross-checked by
the exact state-space eigenvalues), a Newmark response at a nominal speed with identified
frequencies and damping, and a table of frequencies and damping factors by method like the
paper's Tables 3, 5 and 7.

The report folder is written in a temporary folder beside it and moved into place at
the end: an interrupted run leaves the previous report whole, a finished one has no
stale files. Cases run in parallel processes (two by default).
"""

from __future__ import annotations

import functools

import numpy as np

from .._units import SI_HZ, TYPICAL_SECTION
from ._pipeline import DeferredCase, FigureJob, StudyCase, compute_case, run_case
from ._runner import run_study
from ._tasks import formulation_task, phase_sweep_task, selection_task

__all__ = ["StudyCase", "DeferredCase", "FigureJob", "run_case", "compute_case", "run_study", "typical_section_case", "compressor_row_cases", "dlm_wing_case",
           "default_cases", "COMPRESSOR_MACH",
           "CASES", "BLADE_MODES", "BLADE_MODE_NAMES", "selection_task", "formulation_task", "phase_sweep_task"]


def typical_section_case():
    """The classic typical section (a=-0.2, x_theta=0.1, mu=20, r2=0.24, sigma=0.4), speeds in b omega_theta."""
    from ..cases import typical_section

    case = typical_section()
    table = case.gaf(np.r_[0.0, np.linspace(0.05, 1.5, 15)])
    return StudyCase(
        name="section",
        title="Typical section (pitch-plunge, Theodorsen)",
        system=case.system,
        table=table,
        velocities=np.linspace(0.5, 2.6, 85),
        nominal_fraction=0.8,
        exact_roots=case.exact_roots,
        max_states=6,
        tol=1e-3,
        units=TYPICAL_SECTION,
        description=(
            "The classic pitch-plunge typical section (two degrees of freedom, q = [h/b, theta]): elastic axis "
            "a = -0.2, static unbalance x_theta = 0.1, mass ratio mu = 20, squared radius of gyration r2 = 0.24, "
            "frequency ratio sigma = omega_h / omega_theta = 0.4, in units where b = omega_theta = 1 "
            "(speeds in b omega_theta, frequencies in omega_theta, time in 1/omega_theta). "
            "Exact aerodynamics: Theodorsen's function from Hankel functions on the table, its continuation "
            "K1/(K0 + K1) off the imaginary axis for the exact damped roots."
        ),
    )


#: Names of :data:`BLADE_MODES` (blade first and second flap-wise bending, first torsion).
BLADE_MODE_NAMES = ("1F", "2F", "1T")

#: Sector modes of the study's compressor row: the blade's 1F, 2F and 1T at phase numbers 0 and 1
#: (the paper's projection basis); index 1 there is the blade's first edgewise mode, coupled with
#: the disk, which flat-plate strips hardly load. Valid for phase numbers 0 to 2 only: the mode
#: order changes above.
BLADE_MODES = (0, 2, 3)


#: Inlet Mach number of the main job's compressor row: the paper's Case 2 (0 runs the incompressible lattice).
COMPRESSOR_MACH = 0.5


def compressor_row_cases(phase_numbers=(0, 1), mach=COMPRESSOR_MACH, *, deferred=False, formulation=None,
                         max_states=8, tol="default", store=None):
    """The built-in 22-blade compressor row, one case per phase number (like the paper's Case 2).

    The blade's first two bending modes and first torsion mode per phase number
    (:data:`BLADE_MODES`), cascade strip tables at the case's default reduced frequencies,
    flutter diagrams over the case's speed range and the time response at the nominal
    inflow speed (166 m/s).

    Parameters
    ----------
    phase_numbers : sequence of int
    mach : float
        Mach number of the strip cascades (:func:`flutter.cases.compressor_row`): the
        paper's 0.5 (:data:`COMPRESSOR_MACH`, the main job's) or 0, the incompressible
        lattice (``flutter study --mach 0``).
    deferred : bool
        Return :class:`DeferredCase` objects, built (their tables computed) by the worker
        that runs them.
    formulation : str, optional
        Of the pole selection; default "ms" (real poles) at Mach 0 and "ms-complex"
        (complex-conjugate pole pairs, which the acoustic resonances call for) above.
    max_states : int
        Largest model of the pole selection (the paper's Case 2: 6 and 8 poles).
    tol : float or None or "default"
        Target J of the pole selection; None: a state budget, the lowest J with at most
        ``max_states`` states; "default": 0.01 at Mach 0, a state budget above (see Notes).
    store : flutter.aero.CoefficientStore, optional
        Of the strips' cascade coefficients; default the shipped one (:mod:`flutter.study._tables`:
        the strips of these cases at Mach 0 and 0.5, the others are solved).

    Returns
    -------
    list of StudyCase (or DeferredCase)

    Notes
    -----
    The main job runs the paper's inlet Mach number 0.5, measured (2026-12-16) on the cases'
    default tables of 16 k up to 4.55: the strips' duct modes cut on inside the k band of
    the blade's roots (k = 0.30-3.03 over 100-250 m/s). At phase number 0 only the modes +-1
    do, from k = 2.95 (the tip strip) to 4.38, above every root but the 1T's below 103 m/s.
    At phase number 1 the forward mode 0 cuts on at k = 0.13-0.44 and the backward one (phase
    number N - 1) at k = 0.35-0.87, right across the 1F roots (k = 0.45 at the nominal
    166 m/s), and again from k = 2.8: ten strips put twenty square-root cusps there. A rational
    fit draws a nearly undamped pair onto such a cusp (k = 2.78, damping ratio 0.028 with 10
    states), whose state-space root meets the 1T near 108 m/s and takes its branch over
    (615 Hz at 166 m/s instead of 399 Hz); the pairs of the compressible cases' fits therefore
    keep a damping ratio of at least :data:`PAIR_DAMPING` (``pair_damping`` of
    :func:`rfa.fit_minimum_state`).

    No J target is within reach of the cusps: J = 0.046 (phase number 0) and 0.37 (phase
    number 1) with 8 states, 0.027 and 0.20 with 10. The selection is therefore a state
    budget (``tol`` None: the lowest J with at most 8 states), the paper's sizes for its Case 2
    (6 poles at phase number 0, 8 at 1). With 8 states the state space, the fixed point and the
    time response agree with double scanning at 166 m/s to 0.1 % in frequency and 2.9 % in
    damping at phase number 0, 6.9 % at phase number 1 (the forward 1T; 10 states: 1.1 % and
    4.5 %, for twice the fitting time); along the speed range the damping is up to 22 % off
    where a root crosses a cut-on k (1T near 112 m/s, backward 1F near 205 m/s). ``flutter
    study`` takes 16.3-17.1 s wall, 28.0-28.2 s CPU (medians of 4 and 3 runs at load 0.5-1.9),
    1.06-1.15 times the CPU of ``flutter study --mach 0`` (the incompressible lattice: real
    poles, J <= 0.01 with 4 and 8 poles) in the same runs.
    """
    import rfa

    phase_numbers = [int(n) for n in phase_numbers]
    formulation = formulation or ("ms" if mach == 0 else "ms-complex")
    max_states = rfa.checks.integer("max_states", max_states)
    if isinstance(tol, str) and tol == "default":
        tol = 1e-2 if mach == 0 else None
    elif tol is not None:
        tol = rfa.checks.positive("tol (the target J; None: a state budget)", tol)
    if deferred:
        return [DeferredCase(
            name=f"compressor_n{n}", title=_compressor_title(n),
            build=functools.partial(_one_compressor_case, n, mach, formulation, max_states, tol),
            # the phase numbers with complex modes fit both travelling directions: twice the data
            cost=max_states ** 2 * (1 if n == 0 else 2) * 9 * 16) for n in phase_numbers]
    from ..cases import compressor_row

    if store is None:
        from ._tables import shipped_store

        store = shipped_store()
    row = compressor_row(_N_BLADES, modes=BLADE_MODES, mach=mach, store=store)
    span = row.geometry.span_stations
    annulus = np.pi * (span[-1] ** 2 - span[0] ** 2)  # m^2, axial inflow through the blade row
    cases = []
    names = BLADE_MODE_NAMES
    for n in phase_numbers:
        system, table = row.system(n), row.gaf(n)
        sector = ", ".join(f"{x} = {lab}" for x, lab in zip(names, system.labels))
        system = type(system)(system.K, system.M, system.C, reference_length=system.reference_length,
                              density=system.density, labels=names)
        table = _relabel(table, names)
        back = _relabel(row.gaf(row.n_blades - n, k=table.k), names) if system.is_complex else None
        f = row.frequencies(n) / (2 * np.pi)
        cases.append(StudyCase(
            name=f"compressor_n{n}",
            title=_compressor_title(n),
            system=system,
            table=table,
            backward_table=back,
            velocities=np.linspace(row.speed_range[0], row.speed_range[1], 61),
            nominal_velocity=row.nominal_speed,
            max_states=max_states,
            formulation=formulation,
            # the pairs a cusp of an acoustic cut-on draws would be nearly undamped lag roots that take over
            # the 1T branch of the state space where their frequencies meet (phase number 1, near 108 m/s)
            fit_options={"pair_damping": PAIR_DAMPING} if formulation == "ms-complex" else {},
            tol=tol,
            units=SI_HZ,
            description=(
                f"One sector of a {row.n_blades}-blade bladed disk (beam blades on an elastic disk) at "
                f"{row.rotation_speed * 30 / np.pi:.1f} rpm, reduced by cyclic symmetry to phase number {n} "
                f"(inter-blade phase angle {np.degrees(row.phase_angle(n)):.4g} deg; "
                f"{'real' if n in (0, row.n_blades / 2) else 'complex'} modes). Retained: the blade's first two "
                f"bending modes and first torsion mode, {', '.join(f'{x} {fx:.1f} Hz' for x, fx in zip(names, f))} "
                f"in vacuo (sector modes {sector}). Flat-plate cascade strip aerodynamics "
                f"({_aerodynamics_text(mach, tol, max_states)}), density {row.density:.4g} kg/m^3, reference chord {row.reference_length:.4g} m, "
                f"nominal inflow {row.nominal_speed:g} m/s (mass flow {row.density * annulus * row.nominal_speed:.0f} kg/s "
                f"through the {annulus:.3g} m^2 annulus)."
            ),
            second_abscissa=("mass flow rho A V (kg/s)", lambda V: row.density * annulus * V),
            meta={"phase_number": n, "phase_angle_deg": float(np.degrees(row.phase_angle(n))),
                  "annulus_area_m2": float(annulus)},
        ))
    return cases


def _aerodynamics_text(mach, tol, max_states):
    """The report's words on the strips' flow and, with a state budget, why the fit has one."""
    if mach == 0:
        return ("incompressible vortex lattice, `flutter study --mach 0`; the main job runs the paper's inlet Mach "
                f"number {COMPRESSOR_MACH:g}")
    paper = ", the paper's inlet" if mach == COMPRESSOR_MACH else ""
    text = (f"compressible, Mach number {mach:g}{paper}: the strips' acoustic duct modes cut on in the k band of "
            "the blade's roots or above it, square-root cusps of A(ik)")
    if tol is None:
        text += (f"; the pole selection keeps the lowest J with at most {max_states} states (a state budget, no J "
                 "target: at Mach 0.5 the cusps keep J above 0.01 with 10 states; the paper fitted its Case 2 with 6 "
                 "and 8 poles), and the comparison of the methods shows what that model gives")
    return text


#: Smallest damping ratio of the complex pole pairs of the compressible compressor row's fits.
PAIR_DAMPING = 0.05

#: Blades of the study's compressor row (the paper's 22).
_N_BLADES = 22


def _compressor_title(n):
    return f"Compressor row, phase number {n} (sigma = {360.0 * n / _N_BLADES:.4g} deg)"


def _one_compressor_case(n, mach, formulation, max_states, tol):
    """The compressor case of phase number n (what a :class:`DeferredCase` of it builds)."""
    return compressor_row_cases([n], mach, formulation=formulation, max_states=max_states, tol=tol)[0]


def _relabel(table, names):
    """``table`` with its coordinates named ``names`` (1F, 2F, 1T)."""
    import rfa

    return rfa.GAFTable(table.k, table.A, table.reference_length, labels=names, meta=table.meta)


_WING_TITLE = "DLM wing (Goland, free-free, Nastran-like table), Mach {mach:g}"


def dlm_wing_case(mach=0.5, velocities=None):
    """The Nastran-like DLM wing (:func:`flutter.cases.nastran_like_wing`) at one Mach number.

    10 mass-normalised modes (rigid plunge and pitch, 6 wing modes, 2 in-plane modes with
    zero rows and columns), the table at Nastran's 15 reduced frequencies 0.001-10, speeds
    120-200 m/s at sea level, the model by the flutter-aware fit (:func:`rfa.fit_for_flutter`:
    it chooses its k range, weights and size from the p-k roots at these speeds).

    Notes
    -----
    Measured with the J-driven pole selection the case had before (6 poles at most, J <= 0.05,
    the table cut at k = 5, 120-240 m/s): it stopped at J = 0.54 and the model's state space
    gave flutter at 230.6 m/s, 4.85 Hz against p-k's 170.1 m/s, 10.94 Hz, with a growing rigid
    plunge root at the Newmark speed. Above 200 m/s p-k has a second onset (233.7 m/s, the w1
    branch at 5.4 Hz, k = 0.13, with the rigid pitch) whose damping (abs(a) ~ 0.002) a model
    meets only with 16-19 states (three minutes of fitting): the range stops at 200 m/s
    (1.18 V_f). With the table cut at k = 5 the w5 root at 120 m/s (k = 3.4) lies where p-k
    interpolates between k = 2 and 5, and p-k's own error there (10 %) leaves the fit
    reference-limited at 8 states; the whole table gives 5.
    """
    import rfa
    from ..cases import nastran_like_wing

    wing = nastran_like_wing(machs=(mach,))
    V = np.linspace(120.0, 200.0, 41) if velocities is None else np.asarray(velocities, dtype=float)
    full = wing.gaf()
    table = rfa.GAFTable(full.k, full.A, reference_length=full.reference_length, labels=full.labels, meta=full.meta)
    k_need = wing.frequencies.max() * wing.reference_length / V.min()
    f = wing.frequencies / (2 * np.pi)
    modes = ", ".join(f"{lab} {fi:.1f}" for lab, fi in zip(wing.labels, f))
    return StudyCase(
        name="wing",
        title=_WING_TITLE.format(mach=mach),
        system=wing.system,
        table=table,
        velocities=V,
        max_states=12,
        fit="flutter",
        units=SI_HZ,
        description=(
            f"Goland wing as a half model with half a fuselage: {wing.n_modes} normal modes, mass-normalised "
            f"(M = I, K = diag(omega^2)): {modes} Hz; rigid plunge and pitch have zero stiffness, the in-plane "
            f"modes {', '.join(wing.labels[i] for i in wing.uncoupled)} have no aerodynamic coupling (zero rows and "
            f"columns of A: their aerodynamic damping is exactly zero, which is not flutter). Doublet lattice "
            f"(panelaero), {wing.mesh.n_panels} boxes with the mirror image, Mach {mach:g}, "
            f"k = omega b / V with b = {wing.reference_length:.4g} m (Nastran's REFC/2), the table's "
            f"{table.n_k} k from {table.k[0]:g} to {table.k[-1]:g} (omega_max b / V_min = {k_need:.2f}), "
            f"sea-level density {wing.system.density:g} kg/m^3. Reference: p-k on the coupled modes "
            f"(in-plane modes removed) gives bending-torsion flutter near 170 m/s, 10.9 Hz at Mach 0.5. The model "
            f"is the flutter-aware fit (rfa.fit_for_flutter) at the speeds examined; above them (from 234 m/s) "
            f"p-k has a second, low-frequency onset of the w1 branch with the rigid pitch, left out of the range: "
            f"its damping needs 16-19 states."
        ),
        meta={"mach": float(mach), "n_panels": int(wing.mesh.n_panels), "rigid": wing.rigid.tolist(),
              "uncoupled": wing.uncoupled.tolist()},
    )


def _section_cases(deferred=False):
    return [typical_section_case()]  # cheap to build (Theodorsen's function on 16 k): never deferred


def _wing_cases(deferred=False):
    if deferred:
        return [DeferredCase("wing", _WING_TITLE.format(mach=0.5), dlm_wing_case, cost=6**2 * 100 * 20)]
    return [dlm_wing_case()]


#: The built-in cases of ``flutter study NAME``: NAME -> function(deferred=False) -> list of cases.
CASES = {
    "section": _section_cases,
    "compressor": compressor_row_cases,
    "wing": _wing_cases,
}


def default_cases(deferred=False, mach=COMPRESSOR_MACH):
    """The embedded default: the compressor row (phase numbers 0 and 1) and the typical section.

    ``deferred``: the compressor cases as :class:`DeferredCase` (built by the workers of
    :func:`run_study`); ``mach``: of the compressor row's strips (see :func:`compressor_row_cases`).
    """
    return compressor_row_cases(mach=mach, deferred=deferred) + [typical_section_case()]


