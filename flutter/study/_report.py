"""Markdown report of a study: one section per case, every number taken from the run."""

from __future__ import annotations

import json
import os
import platform
import time

import numpy as np

from rfa.io import atomic_write

__all__ = ["write_report", "write_json"]


def _stride_note(tm):
    """How the time response was sampled for the identification (results of older runs lack it)."""
    stride = tm.get("identification_stride", 1)
    if stride <= 1:
        return ""
    return (f" on one sample in {stride} ({tm['steps_per_period'] / stride:.3g} per period of the highest mode: "
            f"the same exponentials, without aliasing)")


def _fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def _pct(a, b, floor=0.0):
    """Signed deviation of a from b in % of max(|b|, floor)."""
    if a is None or b is None or not np.isfinite(a) or not np.isfinite(b) or max(abs(b), floor) == 0:
        return "-"
    return f"{100 * (a - b) / max(abs(b), floor):+.2f} %"


def _pole(r):
    """A reduced pole of the results: a float, or [Re, Im] of a complex-conjugate pair."""
    if isinstance(r, (list, tuple)):
        return f"{r[0]:.4g} {'+' if r[1] >= 0 else '-'} {abs(r[1]):.4g}i"
    return f"{r:.4g}"


_START_NAMES = {"continuation": "the previous size's fit plus one pole (continuation, from the second size on)",
                "log-spaced": "log-spaced poles over the tabulated k", "roger-svd": "a Roger-SVD guess",
                "relocated": "relocated poles (vector-fitting-like)", "random": "random poles",
                "initial_poles": "given poles"}


def _starts(fit):
    """'started from A and from B, the best kept' from the start names of the fits (fit_info restarts);
    the refits of split pole pairs ("split 2 pair(s)") in one clause after them."""
    starts = fit.get("starts", [])
    split = sorted(int(x.split()[1]) for x in starts if x.startswith("split "))
    names = [_START_NAMES.get(x, x) for x in starts if not x.startswith("split ")]
    if not names:
        text = "started as rfa.fit_minimum_state does"
    elif len(names) == 1:
        text = f"started from {names[0]}"
    else:
        text = f"started from {', from '.join(names[:-1])} and from {names[-1]}, the best kept"
    if split:
        count = f"{split[0]}" if split[0] == split[-1] else f"{split[0]} to {split[-1]}"
        text += (f", its overdamped pole pairs then refitted as two real poles each where that lowered J "
                 f"({count} pair{'s' if split[-1] > 1 else ''})")
    return text


#: Fit options the command line takes (``flutter fit``), by their flags, and the formulations it takes them for.
_FIT_FLAGS = {"pair_damping": ("--pair-damping", ("ms-complex",))}


def _rerun(res):
    """Command lines that redo the case's fit and sweeps from the files beside the report.

    A fit option the command line has no flag for is named in a comment line after them.
    """
    tab, fit = res["table"], res["fit"]
    back = f" --backward-table {tab['backward_file']}" if tab.get("backward_file") else ""
    V0, V1 = res["speed_range"]
    V = np.asarray(res.get("speeds", np.linspace(V0, V1, res["n_speeds"])), dtype=float)
    if V.size > 1 and np.allclose(V, np.linspace(V0, V1, V.size), rtol=1e-12, atol=0):
        speeds = f"{V0:.12g}:{V1:.12g}:{V.size}"
    else:  # speeds not evenly spaced: all of them
        speeds = ",".join(f"{v:.12g}" for v in V)
    units = " --units omega_theta" if res.get("nondimensional") else ""
    given, name = fit.get("options", {}), fit.get("method", "ms")
    method = "" if name == "ms" else f" --method {name}"
    flagged = {key for key in given if key in _FIT_FLAGS and name in _FIT_FLAGS[key][1]}
    options = "".join(f" {_FIT_FLAGS[key][0]} {value:g}" for key, value in given.items() if key in flagged)
    others = {key: value for key, value in given.items() if key not in flagged}
    if fit.get("criterion") == "flutter":
        refit = (f"flutter fit {tab['file']}{method} --system {tab['system_file']} --speeds {speeds} "
                 f"--poles {fit['largest_size']}{options} --restarts {fit.get('restarts', 1)} --out my_model.npz")
    else:
        rule = "--budget" if fit["tol"] is None else f"--tol {fit['tol']:g}"
        refit = (f"flutter fit {tab['file']}{method} --auto --poles {fit['largest_size']} {rule}{options} "
                 f"--restarts {fit.get('restarts', 1)}{back} --out my_model.npz")
    lines = [
        refit,
        f"flutter sweep {fit['model_file']} --system {tab['system_file']} --speeds {speeds}{units} --out ms.png",
        f"flutter sweep {tab['file']} --system {tab['system_file']} --speeds {speeds}{back}{units} --out pk.png",
    ]
    if others:
        lines.append("# the fit also had options the command line does not take: "
                     + ", ".join(f"{key}={' '.join(repr(value).split())}" for key, value in others.items()))
    return lines


def _selection_lines(fit):
    """The pole selection by J: how it chose, the model, the error against states."""
    sizes, rule = ((f"every size up to {fit['front'][-1][0]} states", "keeps the lowest J of Appendix A (a state budget: "
                    "no J target)") if fit["tol"] is None else
                   (f"sizes 1, 2, ... states until J <= {fit['tol']:g}", "stops on J of Appendix A"))
    lines = [
        f"Automatic pole selection ({fit.get('formulation', 'minimum state')}, {sizes}; each fit {_starts(fit)}; "
        f"the NLS minimises J_modal, the selection {rule}, both defined above) chose "
        f"**{fit['n_poles']} {'poles' if fit.get('method', 'ms') == 'ms' else 'states'}**: J = {_fmt(fit['J'])}"
        + (f" (J_modal = {_fmt(fit['J_modal'])})" if fit.get("J_modal") is not None else "")
        + f", largest relative error {_fmt(100 * fit['max_relative_error'], 3)} %, "
        f"fitted in {fit['time_s']:.2f} s (all sizes). Poles (reduced, s = p c / V): "
        f"{', '.join(_pole(r) for r in fit['poles'])}. Model file: `{fit['model_file']}`."
        + (" Complex modes: the model is fitted on both travelling directions (the tables of phase numbers "
           "n and N - n, i.e. A(ik) and A(-ik)), and J counts both." if fit.get("two_sided") else "")
        + ("" if fit["tol_met"] in (True, None) else f" **The target J was not reached within {fit['front'][-1][0]} states: "
           "the best model is used.**"),
        "",
        "| states | J (Appendix A) | J_modal | largest relative error |",
        "| ---: | ---: | ---: | ---: |",
    ]
    lines += [f"| {int(row[0])} | {_fmt(row[1])} | {_fmt(row[3] if len(row) > 3 else None)} | "
              f"{_fmt(100 * row[2], 3)} % |" for row in fit["front"]]
    return lines


def _flutter_fit_lines(fit, vu):
    """The flutter-aware fit: what it does, the model, each fit against p-k on the table."""
    tol = fit["tolerances"]
    ref = fit.get("reference_flutter")
    outcome = {"converged": "met the tolerances",
               "reference_limited": "stopped with the deviations left that are p-k's own (harmonic approximation)",
               "max_states": f"did not meet the tolerances within {fit['max_states']} states: the best model is used"}
    lines = [
        f"Flutter-aware automatic fit (rfa.fit_for_flutter, {fit.get('formulation', 'minimum state')}): p-k on the "
        f"table at the {fit.get('n_speeds', 'examined')} speeds gives the lightly damped roots (abs(a) < "
        f"{tol['valid_damping']:g}); the fit uses k <= {fit['k_max']:g} ({fit['n_k_fit']} k), weights from "
        "those roots' sensitivities, the flutter root placed on p-k's (harmonic there), and is judged by its exact "
        f"state-space roots: flutter speed and frequency within {100 * tol['tol']:g} % of p-k's, damping of the "
        f"compared roots within {100 * tol['damping_tol']:g} % (relative to max(abs(a), {tol['damping_floor']:g})); "
        f"reweighted, then states added, until they are. It **{outcome.get(fit['status'], fit['status'])}** with "
        f"**{fit['n_poles']} {'poles' if fit.get('method', 'ms') == 'ms' else 'states'}**, fitted in "
        f"{fit['time_s']:.2f} s (all fits): on the whole table J = {_fmt(fit['J'])} (J_modal = {_fmt(fit['J_modal'])}), "
        f"largest relative error {_fmt(100 * fit['max_relative_error'], 3)} % (the weights leave the elements that do "
        "not move the roots loose). Poles (reduced, s = p c / V): "
        f"{', '.join(_pole(r) for r in fit['poles'])}. Model file: `{fit['model_file']}`."
        + (f" Reference flutter point (p-k on the table): {ref[0]:.5g} {vu}, {ref[1] / (2 * np.pi):.5g} Hz." if ref
           else ""),
        "",
        f"| states | J (fitted k) | state-space V_f ({vu}) | speed error | frequency error | damping deviation "
        "| action |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for i, (n, J, _Jw, Vf, ev, ew, ed, _ef, _ns, _t, action) in enumerate(fit["iterations"]):
        mark = " (kept)" if i == fit.get("kept") else ""
        lines.append(f"| {int(n)} | {_fmt(J)} | {_fmt(Vf, 5)} | {100 * ev:+.3f} % | {100 * ew:+.3f} % | "
                     f"{_fmt(100 * ed, 3)} % | {action}{mark} |")
    if fit.get("unverified"):
        lines += ["", f"The kept model has {fit['unverified']} growing root(s) at reduced frequencies below the "
                      "compared roots' (rigid-body dynamics), where p-k is no reference: not judged."]
    return lines


def _case_section(res):
    lines = [f"## {res['title']}", ""]
    if "error" in res:
        return lines + [f"**This case failed:** {res['error']}", ""]
    vu, fu, tu = res["velocity_unit"], res["frequency_unit"], res.get("time_unit", "s")
    if res.get("description"):
        lines += [res["description"], ""]
    if res.get("units"):
        lines += [f"*Units:* {res['units']}", ""]
    tab, fit = res["table"], res["fit"]
    V0, V1 = res["speed_range"]
    files = f"table `{tab['file']}`, system `{tab['system_file']}`"
    if tab.get("backward_file"):
        files += f", backward table (phase number N - n) `{tab['backward_file']}`"
    lines += [
        f"Table: {tab['n_modes']} generalized coordinates ({', '.join(tab.get('labels', []))}), {tab['n_k']} reduced "
        f"frequencies k = {tab['k_range'][0]:g} .. {tab['k_range'][1]:g}, reference length {tab['reference_length']:g}"
        f"{' m' if not res.get('nondimensional') else ' (b)'}. Files: {files}. "
        f"Speeds examined: V = {V0:.4g} .. {V1:.4g} {vu} ({res['n_speeds']} speeds).",
        "",
        "To redo the fit and the sweeps from these files:",
        "",
        "```",
        *_rerun(res),
        "```",
        "",
        "### Rational approximation",
        "",
    ]
    if fit.get("criterion") == "flutter":
        lines += _flutter_fit_lines(fit, vu)
    else:
        lines += _selection_lines(fit)
    figs = res["figures"]
    shown = ", ".join(f"A[{i}, {j}]" for i, j in fit.get("elements_shown", []))
    m2 = tab["n_modes"] ** 2
    count = len(fit.get("elements_shown", []))
    which = f"all {m2} elements" if count == m2 else f"the {count} largest of the {m2} elements (by max over k of |A_ij|)"
    caption = (f"The fit figure shows {which}: {shown}; real part, imaginary part and complex plane, the table as dots, "
               "the model as lines")
    if fit.get("two_sided"):
        caption += ("; the backward direction as squares (A(-ik), from the table of phase number N - n) against "
                    "the model at s = -ik (dashed)")
    second = "flutter-aware fit" if fit.get("criterion") == "flutter" else "pole selection"
    lines += ["", caption + ".", "", f"![fit]({figs['fit']})", "", f"![{second}]({figs['selection']})", ""]
    lines += ["### Flutter", "",
              f"| method | flutter speed ({vu}) | flutter frequency ({fu}) | unconverged roots | roots outside the table | compute time (s) |",
              "| --- | ---: | ---: | ---: | ---: | ---: |"]
    names = {"pk": "double scanning (table)", "fixed_point": "fixed point (MS model)", "state_space": "state space (MS model)"}
    for key, label in names.items():
        f = res["flutter"][key]
        lines.append(f"| {label} | {_fmt(f['flutter_velocity'], 5)} | {_fmt(f['flutter_frequency'], 5)} | "
                     f"{f['unconverged_roots']} | {f['out_of_table_roots']} | {f['time_s']:.3f} |")
    pk_err = res["flutter"]["pk"].get("interpolation_error")
    if pk_err is not None:
        poles = res["flutter"]["pk"].get("interpolation_poles") or []
        how = res["flutter"]["pk"].get("interpolation") + (f", {'/'.join(map(str, poles))} poles" if poles else "")
        lines += ["", f"Double scanning interpolates the table between its reduced frequencies ({how}); the "
                      f"estimated interpolation error of its flutter point is {100 * pk_err:.2g} % (speed and frequency)."]
    lines += ["", "Damping factor a = -Re p / |Im p| (a < 0 grows); Nastran's PK damping g = 2 Re p / |Im p| = -2a."]
    for key, label in names.items():
        f = res["flutter"][key]
        cross = f.get("crossings", [])
        more = [c for c in cross if not c["onset"]] + [c for c in cross if c["onset"]][1:]
        text = [f"{'onset' if c['onset'] else 'recovery'} at {c['velocity']:.5g} {vu} ({c['label']}, "
                f"{c['frequency']:.4g} {fu})" for c in sorted(more, key=lambda c: c["velocity"])]
        text += [f"hump (least damping without crossing) a = {h['damping']:.3g} at {h['velocity']:.5g} {vu} "
                 f"({h['label']})" for h in f.get("humps", [])]
        if text:
            lines += ["", f"{label}: " + "; ".join(text) + "."]
    if res["flutter"]["pk"]["out_of_table_roots"]:
        lines += ["", "Double scanning is not valid where a root's reduced frequency lies outside the table "
                  "(low speeds): those roots are flagged (crosses in the diagram), not extrapolated silently."]
    none = [names[k] for k, f in res["flutter"].items() if f["flutter_velocity"] is None]
    if none:
        lines += ["", f"No flutter between V = {V0:.4g} and {V1:.4g} {vu} ({res['n_speeds']} speeds) for: "
                      f"{', '.join(none)}: every mode is damped (a > 0) over that range."]
    lines += ["", "In the diagram the colours are the modes, the line styles the methods; crosses are roots that did "
                  "not converge or lie outside the table, dots roots that are not oscillatory (real p) and are not "
                  "part of a mode's line.", "", f"![flutter diagram]({figs['flutter']})", ""]
    cmp_, tm = res["comparison"], res["time"]
    lines += [
        f"### Time response and comparison at V = {_fmt(cmp_['velocity'], 5)} {vu}",
        "",
        f"Newmark (average acceleration) on the augmented system (Eq. 56), {tm['steps_per_period']} steps per period "
        f"of the highest mode: {tm['n_steps']} time steps of dt = {tm['dt']:.4g} {tu} "
        f"({tm.get('duration', tm['n_steps'] * tm['dt']):.4g} {tu} of simulated time, computed in "
        f"{tm['time_s']:.2f} s), initial velocity on all coordinates; frequencies and damping identified by the "
        f"matrix pencil{_stride_note(tm)}.",
        "",
    ]
    methods = [("time", "time domain (Newmark)"), ("state_space", "state space"), ("fixed_point", "fixed point"),
               ("pk", "double scanning")]
    if "exact" in cmp_["rows"][0]:
        methods.append(("exact", "exact roots"))
    head = "| mode | " + " | ".join(f"{label} f ({fu}) | a" for _, label in methods) + " | time vs state space (f, a) | time vs double scanning (f, a) |"
    lines += [head, "| --- |" + " ---: | ---: |" * len(methods) + " ---: | ---: |"]
    for row in cmp_["rows"]:
        cells = []
        for key, _ in methods:
            cells += [_fmt(row[key]["frequency"], 6), _fmt(row[key]["damping"], 4)]
        t, s, p = row["time"], row["state_space"], row["pk"]
        cells.append(f"{_pct(t['frequency'], s['frequency'])}, {_pct(t['damping'], s['damping'], 1e-3)}")
        cells.append(f"{_pct(t['frequency'], p['frequency'])}, {_pct(t['damping'], p['damping'], 1e-3)}")
        mode = row["mode"] + (" (backward)" if row.get("direction", 1) < 0 and "(-n)" not in row["mode"] else "")
        lines.append(f"| {mode} | " + " | ".join(cells) + " |")
    lines += ["", f"![time response]({figs['time']})", ""]
    if res.get("warnings"):
        lines += ["### Solver notes", ""] + [f"- {w}" for w in res["warnings"]] + [""]
    return lines


def _max_deviation(rows, a, b, field, max_damping=np.inf, floor=1e-3):
    """Largest |x_a - x_b| / max(|x_b|, floor) over the comparison rows, in % (None if none).

    Only rows where both values are finite and |damping of b| < ``max_damping`` count; the
    floor keeps a nearly zero damping factor from turning a negligible difference into a
    huge ratio.
    """
    dev = [abs(r[a][field] - r[b][field]) / max(abs(r[b][field]), floor) for r in rows
           if np.isfinite(r[a][field]) and np.isfinite(r[b][field]) and abs(r[b]["damping"]) < max_damping]
    return 100 * max(dev) if dev else None


def _pct_or_dash(x):
    return "-" if x is None else f"{x:.2g} %"


def _summary(results):
    lines = ["## Summary", "",
             "| case | MS states | J | flutter speed: double scanning / fixed point / state space | "
             "time vs state space: largest deviation f, a | time vs double scanning (modes with abs(a) < 0.03) |",
             "| --- | ---: | ---: | --- | --- | --- |"]
    for res in results:
        if "error" in res:
            lines.append(f"| {res['title']} | - | - | failed: {res['error']} | - | - |")
            continue
        speeds = " / ".join(_fmt(res["flutter"][m]["flutter_velocity"], 5) for m in ("pk", "fixed_point", "state_space"))
        rows = res["comparison"]["rows"]
        dev = [", ".join(_pct_or_dash(_max_deviation(rows, "time", ref, f, lim)) for f in ("frequency", "damping"))
               for ref, lim in (("state_space", np.inf), ("pk", 0.03))]
        V0, V1 = res["speed_range"]
        lines.append(f"| {res['title']} | {res['fit']['n_poles']} | {_fmt(res['fit']['J'], 3)} | "
                     f"{speeds} {res['velocity_unit']} (range {V0:.4g} .. {V1:.4g}) | {dev[0]} | {dev[1]} |")
    return lines + ["", "A dash: no flutter in the speed range examined (or no mode to compare). Double scanning assumes "
                    "harmonic motion: it is compared only on lightly damped modes. Damping deviations are relative to "
                    "max(abs(a), 0.001).", ""]


_DEFINITIONS = [
    "## Definitions",
    "",
    "- Reduced frequency k = omega c / V (c the table's reference length), reduced Laplace variable s = p c / V; "
    "generalized aerodynamic force -(1/2) rho V^2 A(s) q, so that the flutter equation is "
    "[K + p C + p^2 M + (1/2) rho V^2 A(p c / V)] q = 0.",
    "- Eigenvalue p = i omega (1 + i a): omega the aeroelastic frequency, a = -Re p / |Im p| the damping factor; "
    "a > 0 is damped, a < 0 is flutter. The flutter speed is where a branch's a crosses zero. Nastran's PK "
    "damping is g = 2 Re p / |Im p| = -2a (a structural-damping-like g; its sign is the opposite of a).",
    "- Minimum-state model (Karpel): A(s) ~ A0 + s A1 + s^2 A2 + s D (s I - R)^-1 E, R = diag(r_j), r_j < 0; "
    "each pole is one auxiliary state.",
    "- Fit error J (Appendix A of the paper): e_ij = (1/M_ij) sum_k |A_ij(ik_k) - Ahat_ij(ik_k)|^2 with "
    "M_ij = max(1, P_ij^2), P_ij = max_k |A_ij(ik_k)|, J = sqrt(sum_ij e_ij), over the m x m elements and the "
    "tabulated k (and the points s = -ik of the backward table for complex modes). The pole selection's target "
    "(J <= tol) is on this J.",
    "- J_modal: the same sum with the modal normalisation M_ij = max(P_ij^2, 1e-4 P_ii P_jj), which does not "
    "change with the units of the table or the scaling of its modes; it is what the minimum-state NLS minimises "
    "(rfa.fit_minimum_state's default). On tables whose elements reach 1 or more (the built-in cases) the two "
    "are close; on tables below 1 (Nastran's QHH, 1e-3) J measures absolute errors and J_modal relative ones.",
    "- Largest relative error: max over elements and k of |A_ij(ik) - Ahat_ij(ik)| / max(max_k |A_ij|, "
    "0.001 max_ijk |A|) (elements below 0.1 % of the largest are measured against that floor).",
    "- Methods: double scanning = p-k on the interpolated table (Eq. 44-47); fixed point = Appendix B on the "
    "minimum-state model (Eq. 49-50); state space = exact eigenvalues of the model's augmented state space; "
    "time domain = Newmark on the augmented second-order system (Eq. 56), frequencies and damping identified "
    "from the signals. Deviations are signed, in % of the reference value (damping: of max(|a|, 0.001)).",
    "",
]


def write_report(results, path, *, title="Flutter study", elapsed=None, jobs=1, cpu=None, load=None):
    """Write the Markdown report of ``results`` (list of :func:`run_case` dicts) to ``path``.

    ``elapsed`` (s, wall clock of the study), ``cpu`` (s, CPU time of the study's
    processes), ``jobs`` (worker processes) and ``load`` (the machine's 1-minute load
    average when the study started) are stated at the top.
    """
    ran = ""
    if elapsed:
        procs = f"{jobs} process{'es' if jobs > 1 else ''}"
        ran = f" in {elapsed:.1f} s wall clock" + (f", {cpu:.1f} s CPU" if cpu is not None else "") + f" ({procs}"
        ran += (f"; load average {load:.1f} on {os.cpu_count()} CPUs when it started)" if load is not None else ")")
    lines = [f"# {title}", "",
             f"Generated {time.strftime('%Y-%m-%d %H:%M')} on {platform.node()} "
             f"(Python {platform.python_version()}){ran}. "
             "Method: Tran, Liauzun & Labaste, J. Fluids Struct. 17 (2003) 1161-1180. Each case section says "
             "what the case is, its units, its files and how to rerun it with the `flutter` command line.", ""]
    lines += _summary(results)
    lines += _DEFINITIONS
    for res in results:
        lines += _case_section(res)
    with atomic_write(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(type(obj).__name__)


def write_json(results, path):
    """Write ``results`` as JSON (NaN written as null)."""
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if isinstance(x, float) and not np.isfinite(x):
            return None
        return x
    with atomic_write(path, "w") as fh:
        json.dump(clean(json.loads(json.dumps(results, default=_default))), fh, indent=2)
