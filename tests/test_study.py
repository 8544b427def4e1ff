"""The main job on the typical section: report folder, and its numbers against independent references."""

import json
import warnings

import numpy as np
import pytest

from flutter.study import run_study, typical_section_case
from flutter.study._pipeline import _match_identified, _simulation_steps

# V_f / (b omega_theta) and omega_f / omega_theta of the exact Theodorsen section (k-method root, issue 6)
V_F, OMEGA_F = 2.1839, 0.6490


@pytest.fixture(scope="module")
def section_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    # a previous report of another case: its files must not survive the new run
    (out / "report.md").write_text("old report\n")
    (out / "compressor_n0_fit.png").write_bytes(b"stale")
    results = run_study([typical_section_case()], out, progress=False)
    return out, results[0]


def test_no_stale_files_and_ordinary_permissions(section_report):
    import os

    out, res = section_report
    names = sorted(p.name for p in out.iterdir())
    assert "compressor_n0_fit.png" not in names and "old report" not in (out / "report.md").read_text()
    assert not [n for n in names if n.startswith(".")]
    mask = os.umask(0)
    os.umask(mask)
    for p in out.iterdir():  # report.md, results.json, .csv, .npz as the PNGs: 0o666 less the umask
        assert p.stat().st_mode & 0o777 == 0o666 & ~mask, p.name
    assert out.stat().st_mode & 0o777 == 0o777 & ~mask


def test_a_folder_that_is_not_a_report_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="holds files but no report"):
        run_study([typical_section_case()], tmp_path, progress=False)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_report_is_self_contained(section_report):
    """Units stated once and used, definitions of J and of the relative error, the speed range, the files."""
    out, res = section_report
    text = (out / "report.md").read_text()
    assert "J = sqrt(sum_ij e_ij)" in text and "M_ij = max(1, P_ij^2), P_ij = max_k |A_ij(ik_k)|" in text
    # both J are defined, and which one the selection's target is on
    assert "J_modal: the same sum with the modal normalisation M_ij = max(P_ij^2, 1e-4 P_ii P_jj)" in text
    assert "The pole selection's target (J <= tol) is on this J." in text
    assert "the NLS minimises J_modal, the selection stops on J of Appendix A" in text
    assert "| states | J (Appendix A) | J_modal | largest relative error |" in text
    # the starts named as the fits ran them
    assert "continuation" in text and "log-spaced poles" in text and "Roger-SVD" not in text
    assert "Largest relative error: max over elements and k" in text
    assert "Speeds examined: V = 0.5 .. 2.6 b omega_theta (85 speeds)" in text
    assert "Nondimensional case: speeds in b omega_theta, frequencies in omega_theta" in text
    assert "rad/s" not in text and "Hz" not in text
    assert " (s)" not in text.replace("compute time (s)", "")  # seconds only for the computing times
    assert "flutter frequency (omega_theta)" in text
    assert "of simulated time, computed in" in text  # not "N steps in 0.03 s"
    assert "all 4 elements" in text
    assert "wall clock" in text and "s CPU" in text and "load average" in text
    assert f"{res['fit']['time_s']:.2f} s" in text
    # the system file beside the table reruns the sweep with the command line
    import flutter
    from flutter.cli import main

    assert flutter.io.system_units(out / res["table"]["system_file"]) == "nondimensional"
    assert main(["--quiet", "sweep", str(out / res["table"]["file"]), "--system", str(out / res["table"]["system_file"]),
                 "--speeds", "2.0:2.4:9", "--method", "pk", "--out", str(out.parent / "rerun.png")]) == 0


def test_report_folder(section_report):
    out, res = section_report
    for name in ["report.md", "results.json", "section_table.csv", "section_model.npz"]:
        assert (out / name).exists(), name
    for fig in res["figures"].values():
        assert (out / fig).stat().st_size > 5_000, fig
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk[0]["flutter"]["state_space"]["flutter_velocity"] == pytest.approx(
        res["flutter"]["state_space"]["flutter_velocity"])
    text = (out / "report.md").read_text()
    assert "## Typical section" in text and "time domain (Newmark)" in text
    assert f"{res['flutter']['pk']['flutter_velocity']:.5g}" in text


def test_flutter_speeds_against_theodorsen(section_report):
    _, res = section_report
    assert res["fit"]["J"] <= 1e-3
    f = res["flutter"]
    assert f["pk"]["flutter_velocity"] == pytest.approx(V_F, rel=5e-4)
    for method in ("fixed_point", "state_space"):
        assert f[method]["flutter_velocity"] == pytest.approx(V_F, rel=3e-3)
        assert f[method]["flutter_frequency"] == pytest.approx(OMEGA_F, rel=3e-3)  # rad/s, omega_theta = 1


def test_time_domain_against_state_space_and_exact_roots(section_report):
    _, res = section_report
    cmp_ = res["comparison"]
    assert cmp_["velocity"] == pytest.approx(0.8 * V_F, rel=3e-3)
    for row in cmp_["rows"]:  # both modes, the heavily damped plunge (a ~ 0.22) included
        t, s, e = row["time"], row["state_space"], row["exact"]
        assert t["frequency"] == pytest.approx(s["frequency"], rel=2e-3)
        assert t["damping"] == pytest.approx(s["damping"], rel=2e-2)
        assert t["frequency"] == pytest.approx(e["frequency"], rel=3e-3)
        assert t["damping"] == pytest.approx(e["damping"], rel=3e-2)


def test_simulation_length():
    p = np.array([-0.1 + 1.0j, -0.01 + 2.0j])
    dt = 0.01
    n = _simulation_steps(p, dt, periods=40)
    assert n * dt == pytest.approx(np.log(1e4) / 0.01, rel=1e-3) or n * dt == pytest.approx(40 * 2 * np.pi, rel=1e-3)
    growing = np.array([0.05 + 1.0j])
    assert _simulation_steps(growing, dt, periods=10) == int(np.ceil(10 * 2 * np.pi / dt))


def test_identified_modes_are_matched_by_frequency():
    class Ident:
        frequency = np.array([[1.0, 2.0], [1.01, np.nan]])
        damping = np.array([[0.1, 0.2], [0.3, np.nan]])
        amplitude = np.array([[1.0, 5.0], [2.0, np.nan]])

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a zero root (rigid plunge) divides by nothing
        matched = _match_identified(Ident, np.array([1.0, 2.0, 7.0, 0.0]))
    assert matched[0] == (1.01, 0.3)  # the larger amplitude of the two signals
    assert matched[1] == (2.0, 0.2)
    assert np.isnan(matched[2][0]) and np.isnan(matched[3][0])


def test_a_failing_case_is_reported_and_the_others_kept(tmp_path):
    import flutter
    from flutter.study import StudyCase

    good = typical_section_case()
    wrong = flutter.AeroelasticSystem(np.eye(3), np.eye(3), reference_length=1.0, density=1.0)
    bad = StudyCase(name="bad", title="Mismatched case", system=wrong, table=good.table,
                    velocities=np.linspace(1.0, 2.0, 5), max_states=2, tol=0.5)
    results = run_study([bad], tmp_path, progress=False)
    assert results[0]["error"].startswith("ValueError") and "2 generalized coordinates" in results[0]["error"]
    assert "**This case failed:**" in (tmp_path / "report.md").read_text()
    assert json.loads((tmp_path / "results.json").read_text())[0]["name"] == "bad"


@pytest.mark.parametrize("mach", [0.5, 0.0])
def test_compressor_row_phase_one_time_and_frequency_domains_agree(tmp_path, mach, monkeypatch, capsys):
    """Issue acceptance: time-domain and frequency-domain frequencies within 1 %, damping within 10 %.

    Phase number 1 has complex modes: both travelling directions are fitted (tables of n
    and N - n) and compared; double scanning only on lightly damped modes (|a| < 0.03). At
    the main job's Mach 0.5 (acoustic cut-on cusps, complex pole pairs) the selection is a
    state budget: the lowest J of 1-8 states, no target and no warning about one; at Mach 0
    (real poles) J <= 0.01 is met.
    """
    from flutter.study import compressor_row_cases

    res = run_study(compressor_row_cases([1], mach), tmp_path, progress=False)[0]
    fit = res["fit"]
    assert fit["two_sided"]
    if mach:
        assert fit["method"] == "ms-complex" and fit["tol"] is None and fit["tol_met"] is None
        assert [row[0] for row in fit["front"]] == list(range(1, 9))
        assert fit["J"] == min(row[1] for row in fit["front"]) and not res["warnings"]
        assert "the selection keeps the lowest J of Appendix A (a state budget: no J target)" in (
            tmp_path / "report.md").read_text()
    else:
        assert fit["method"] == "ms" and fit["J"] <= 1e-2 and fit["tol_met"]
    # the report's command line redoes the fit from the files beside it: the same model
    import shlex

    from flutter.cli import main

    [line] = [x for x in (tmp_path / "report.md").read_text().splitlines() if x.startswith("flutter fit ")]
    assert ("--auto --poles 8 --budget --pair-damping 0.05" if mach else "--auto --poles 8 --tol 0.01") in line
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(["--quiet"] + shlex.split(line)[1:] + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["J"] == pytest.approx(fit["J"], rel=1e-9)
    assert res["table"]["labels"] == ["1F", "2F", "1T"]  # blade mode names, not sector mode numbers
    for key in ("file", "system_file", "backward_file"):
        assert (tmp_path / res["table"][key]).exists(), key
    text = (tmp_path / "report.md").read_text()
    assert "No flutter between V = 100 and 250 m/s" in text or res["flutter"]["state_space"]["flutter_velocity"]
    assert "the backward direction as squares" in text
    modes = [row["mode"] for row in res["comparison"]["rows"]]
    assert all(any(f"({name}" in mode for mode in modes) for name in ("1F", "2F", "1T")), modes
    rows = res["comparison"]["rows"]
    assert {row["direction"] for row in rows} == {1, -1}
    for row in rows:
        t, s, p = row["time"], row["state_space"], row["pk"]
        assert t["frequency"] == pytest.approx(s["frequency"], rel=2e-3)
        assert t["damping"] == pytest.approx(s["damping"], rel=2e-2, abs=2e-5)
        if abs(p["damping"]) < 0.03:
            assert t["frequency"] == pytest.approx(p["frequency"], rel=1e-2)
            assert abs(t["damping"] - p["damping"]) <= 0.1 * max(abs(p["damping"]), 1e-3)
    V_ss, V_pk = (res["flutter"][m]["flutter_velocity"] for m in ("state_space", "pk"))
    assert (V_ss is None and V_pk is None) or V_ss == pytest.approx(V_pk, rel=1e-2)  # same verdict on stability


def test_a_failing_report_keeps_what_was_computed(tmp_path, monkeypatch):
    """An error while writing report.md (a formatting bug, say) leaves the run's results, figures and files in
    place, and the error says where they are."""
    import flutter.study._runner as runner

    def broken(*args, **kwargs):
        raise TypeError("unsupported format string")

    out = tmp_path / "report"
    run_study([typical_section_case()], out, progress=False, jobs=1)  # a previous, complete report
    before = (out / "report.md").read_text()
    monkeypatch.setattr(runner, "write_report", broken)
    for target in (out, tmp_path / "fresh"):  # where a previous report is (kept: the run goes beside it), a free one
        with pytest.raises(TypeError, match="unsupported format string") as exc:
            run_study([typical_section_case()], target, progress=False, jobs=1)
        [note] = exc.value.__notes__
        beside = [p for p in tmp_path.iterdir() if p.name.startswith("report.unreported-")]
        kept = beside[0] if target == out else target
        assert len(beside) == 1 and "what the run computed is kept in" in note and str(kept) in note
        names = sorted(p.name for p in kept.iterdir())
        assert "report.md" not in names and "results.json" in names and "section_fit.png" in names
        assert json.loads((kept / "results.json").read_text())[0]["name"] == "section"
    assert (out / "report.md").read_text() == before  # the previous report is untouched
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left


def test_permission_errors_name_the_report_folder(tmp_path, monkeypatch):
    from pathlib import Path

    real_mkdir = Path.mkdir

    def refuse(self, *args, **kwargs):
        if ".partial-" in self.name:
            raise PermissionError(13, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse)
    with pytest.raises(PermissionError) as exc:
        run_study([typical_section_case()], tmp_path / "report", progress=False)
    assert "report" in str(exc.value) and ".partial" not in str(exc.value)


def test_case_units_from_names_or_units():
    from flutter._units import SI_RAD, TYPICAL_SECTION
    from flutter.study import StudyCase

    base = typical_section_case()
    kw = dict(name="x", title="x", system=base.system, table=base.table, velocities=base.velocities)
    assert StudyCase(**kw, velocity_unit="m/s", frequency_unit="rad/s").units == SI_RAD
    assert StudyCase(**kw).frequency_unit == "Hz" and StudyCase(**kw).frequency_scale == pytest.approx(1 / (2 * np.pi))
    case = StudyCase(**kw, units=TYPICAL_SECTION)
    assert (case.velocity_unit, case.frequency_unit) == ("b omega_theta", "omega_theta")
    with pytest.raises(ValueError, match="contradicts"):
        StudyCase(**kw, units=TYPICAL_SECTION, frequency_unit="Hz")
    with pytest.raises(ValueError, match=r"fit_options \['restarts'\]: the case sets these itself"):
        StudyCase(**kw, fit_options={"restarts": 3, "pair_damping": 0.1})


def test_the_reported_time_starts_at_started(tmp_path):
    """The command line passes the start of its process: the report's wall time counts from there."""
    import re
    import time

    run_study([typical_section_case()], tmp_path, progress=False, started=time.perf_counter() - 100.0)
    wall = float(re.search(r"in ([0-9.]+) s wall clock", (tmp_path / "report.md").read_text()).group(1))
    assert 100.0 <= wall < 400.0


def test_deferred_cases_are_built_by_the_workers(tmp_path, monkeypatch):
    """Deferred cases are built in the worker that runs them; their figures are drawn by any worker."""
    import os

    from flutter.study import DeferredCase, StudyCase

    parent = os.getpid()
    built = []

    def build(name):
        built.append(os.getpid())  # in the worker: not seen by this process
        case = typical_section_case()
        case.name, case.max_states = name, 2
        case.tol = 0.5
        return case

    import functools

    cases = [DeferredCase(f"s{i}", f"Section {i}", functools.partial(build, f"s{i}"), cost=i) for i in (1, 2)]
    results = run_study(cases, tmp_path, progress=False, jobs=2)
    assert built == []  # nothing was built in this process
    assert [r["name"] for r in results] == ["s1", "s2"] and all("error" not in r for r in results)
    for res in results:
        for fig in res["figures"].values():
            assert (tmp_path / fig).stat().st_size > 5_000, fig
    assert os.getpid() == parent


def test_a_deferred_case_that_fails_to_build_is_reported(tmp_path):
    from flutter.study import DeferredCase

    def broken():
        raise ValueError("no table today")

    def misnamed():
        return typical_section_case()  # named "section", not "other"

    cases = [DeferredCase("broken", "Broken case", broken), DeferredCase("other", "Other case", misnamed)]
    for jobs in (1, 2):
        results = run_study(cases, tmp_path / f"r{jobs}", progress=False, jobs=jobs)
        assert results[0] == {"name": "broken", "title": "Broken case", "error": "ValueError: no table today"}
        assert results[1]["error"].startswith("ValueError: deferred case 'other': build() must return a StudyCase "
                                              "named 'other'")


def test_figure_jobs_are_picklable_and_draw_the_figures(tmp_path):
    """compute_case leaves the figures to FigureJob objects that another process can draw."""
    import pickle

    from flutter.study import compute_case

    case = typical_section_case()
    case.max_states, case.tol = 2, 0.5
    res, jobs = compute_case(case, tmp_path)
    assert sorted(p.name for p in tmp_path.glob("*.png")) == []
    assert len(jobs) == len(res["figures"]) == 4
    for job in pickle.loads(pickle.dumps(jobs)):
        job.render()
    for fig in res["figures"].values():
        assert (tmp_path / fig).stat().st_size > 5_000, fig


def test_complex_pole_pairs_in_the_results_and_report(tmp_path):
    """A case fitted with complex-conjugate pairs (ms-complex): poles as [Re, Im] in JSON, a +- bi in the report."""
    import rfa

    case = typical_section_case()
    # a lightly damped resonance (-0.08 +- 0.7i) on the section's table: one real pole gives J = 2.4, so the
    # selection goes on to two states, the pair at the resonance (ms-complex splits the overdamped pairs
    # that the smooth Theodorsen table alone would give into real poles)
    tab, s = case.table, 1j * case.table.k
    resonance = s * 0.2 / ((s + 0.08) ** 2 + 0.49)
    case.table = rfa.GAFTable(tab.k, tab.A + resonance[:, None, None] * np.abs(tab.A).max(axis=0), tab.reference_length,
                              labels=tab.labels)
    case.formulation, case.max_states, case.tol = "ms-complex", 2, 0.05
    case.fit_options = {"pair_damping": 0.2}  # the case's fit options reach the fits: the pair's zeta 0.11 -> 0.2
    res = run_study([case], tmp_path, progress=False)[0]
    fit = res["fit"]
    assert fit["method"] == "ms-complex" and fit["formulation"] == "MS-NLS complex poles"
    assert fit["n_poles"] == 2 and [row[0] for row in fit["front"]] == [1, 2]
    model = rfa.load_model(tmp_path / fit["model_file"])[0]  # (model, table)
    assert model.n_states == 2 and model.has_complex_poles
    on_disk = json.loads((tmp_path / "results.json").read_text())[0]["fit"]["poles"]
    assert all(isinstance(p, list) for p in on_disk)
    got = np.sort_complex(np.array([complex(*p) for p in on_disk]))
    np.testing.assert_allclose(got, np.sort_complex(np.asarray(model.poles, dtype=complex)), rtol=1e-12)
    assert got[0] == pytest.approx(np.conj(got[1]))
    assert -got[0].real / abs(got[0]) == pytest.approx(0.2, rel=1e-6)
    text = (tmp_path / "report.md").read_text()
    re_, im = on_disk[0]
    assert f"{re_:.4g} {'+' if im >= 0 else '-'} {abs(im):.4g}i" in text
    assert "**2 states**" in text and "MS-COMPLEX 2 states" not in text  # the legend is in the figures only


def test_deferred_compressor_cases_build_the_direct_ones():
    """A deferred compressor case builds the same case (title, table, options) as the direct call."""
    from flutter.study import compressor_row_cases

    [deferred] = compressor_row_cases([0], deferred=True)
    [direct] = compressor_row_cases([0])
    built = deferred.resolve()
    assert (deferred.name, deferred.title) == (built.name, built.title) == (direct.name, direct.title)
    np.testing.assert_array_equal(built.table.A, direct.table.A)
    # the main job's compressor is compressible (the paper's inlet), fitted with pole pairs on a state budget,
    # and its description says why
    assert (built.formulation, built.max_states, built.tol) == ("ms-complex", 8, None)
    assert built.fit_options == {"pair_damping": 0.05}
    assert "compressible, Mach number 0.5, the paper's inlet:" in built.description
    assert "the pole selection keeps the lowest J with at most 8 states" in built.description
    # the incompressible variant: real poles and a target J
    [lattice] = compressor_row_cases([1], mach=0.0, deferred=True)
    assert lattice.build.args == (1, 0.0, "ms", 8, 1e-2)
    assert lattice.cost == 2 * deferred.cost  # phase number 1 fits both travelling directions: twice the data
    assert "incompressible vortex lattice" in lattice.resolve().description


def test_a_flutter_aware_fit_case(tmp_path):
    """fit="flutter": the model by rfa.fit_for_flutter, its record and rerun command in the report, its
    state-space flutter point on double scanning's (both from the study's own sweeps)."""
    import dataclasses

    from flutter.study import StudyCase

    case = dataclasses.replace(typical_section_case(), fit="flutter", velocities=np.linspace(1.2, 2.6, 29),
                               max_states=2)
    res = run_study([case], tmp_path, progress=False)[0]
    fit = res["fit"]
    assert fit["criterion"] == "flutter" and fit["status"] in ("converged", "reference_limited")
    assert fit["iterations"] and fit["n_poles"] <= 2
    pk, ss = res["flutter"]["pk"], res["flutter"]["state_space"]
    assert ss["flutter_velocity"] == pytest.approx(pk["flutter_velocity"], rel=5e-3)
    assert ss["flutter_frequency"] == pytest.approx(pk["flutter_frequency"], rel=5e-3)
    text = (tmp_path / "report.md").read_text()
    assert "Flutter-aware automatic fit (rfa.fit_for_flutter" in text
    assert "| states | J (fitted k) | state-space V_f" in text
    assert "flutter fit section_table.csv --system section_system.npz --speeds 1.2:2.6:29 --poles 2" in text
    with pytest.raises(ValueError, match="fit must be"):
        dataclasses.replace(case, fit="best")
    with pytest.raises(ValueError, match="backward_table"):
        StudyCase(name="x", title="x", system=case.system, table=case.table, velocities=case.velocities,
                  backward_table=case.table, fit="flutter")


def test_rerun_lines_name_only_what_the_command_line_takes():
    """The report's fit command line: the CLI's flags for the options it has (for the formulation that takes them),
    the others in a comment line; speeds not evenly spaced listed one by one."""
    from flutter.study._report import _rerun

    fit = {"criterion": "J", "method": "ms", "tol": 0.01, "largest_size": 4, "model_file": "m.npz",
           "options": {"pair_damping": 0.1, "pole_bounds": (-5.0, -0.01)}}
    res = {"table": {"file": "t.csv", "system_file": "s.npz"}, "speed_range": [1.0, 2.0], "n_speeds": 3,
           "speeds": [1.0, 1.5, 2.0], "fit": fit}
    lines = _rerun(res)
    assert lines[0] == "flutter fit t.csv --auto --poles 4 --tol 0.01 --restarts 1 --out my_model.npz"
    assert lines[1].startswith("flutter sweep m.npz --system s.npz --speeds 1:2:3 ")
    assert lines[-1] == ("# the fit also had options the command line does not take: pair_damping=0.1, "
                         "pole_bounds=(-5.0, -0.01)")
    fit.update(method="ms-complex", tol=None)
    res["speeds"] = [1.0, 1.2, 2.0]
    lines = _rerun(res)
    assert lines[0] == ("flutter fit t.csv --method ms-complex --auto --poles 4 --budget --pair-damping 0.1 "
                        "--restarts 1 --out my_model.npz")
    assert "--speeds 1,1.2,2 " in lines[1] and lines[-1].endswith(": pole_bounds=(-5.0, -0.01)")
