"""Figures of the study report: table against fitted model, pole selection, time histories.

Figures are built on :class:`matplotlib.figure.Figure` (no pyplot state) with fixed
margins instead of ``tight_layout`` (which draws every figure twice): rendering is a good
part of the study's run time.
"""

from __future__ import annotations

import numpy as np

__all__ = ["largest_elements", "plot_fit", "plot_poles", "plot_pareto", "plot_selection", "plot_flutter_fit",
           "plot_time_response"]

_DPI = 100


def _figure(width, height):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height))


def _save(fig, path):
    fig.savefig(path, dpi=_DPI)


def largest_elements(table, count=4):
    """Indices (i, j) of the ``count`` elements of A with the largest max_k |A_ij(ik)|, descending."""
    peak = np.abs(table.A).max(axis=0)
    order = np.argsort(peak, axis=None)[::-1][:count]
    return [tuple(int(x) for x in np.unravel_index(o, peak.shape)) for o in order]


def plot_fit(table, models, path, *, count=4, title=None, backward_table=None):
    """Tabulated A_ij(ik) against each model, real and imaginary parts vs k and the complex plane.

    Parameters
    ----------
    table : rfa.GAFTable
    models : dict of str -> rfa.RationalModel
        Legend name -> model.
    path : path-like
        PNG file written.
    count : int
        Number of elements shown (the largest ones, by max_k |A_ij|).
    backward_table : rfa.GAFTable, optional
        Complex modes fitted on both travelling directions: the table of phase number
        N - n, drawn as :math:`\\overline{A_{N-n}(ik)} = A_n(-ik)` against the models at
        s = -ik (the backward direction of the fit).

    Returns
    -------
    list of (int, int)
        The elements shown, (i, j) 0-based.
    """
    elements = largest_elements(table, count)
    kf = np.linspace(table.k[0], table.k[-1], 200)
    fig = _figure(12, 1.0 + 2.4 * len(elements))
    axes = fig.subplots(len(elements), 3, squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, top=1 - 0.95 / fig.get_figheight(), bottom=0.55 / fig.get_figheight(),
                        wspace=0.25, hspace=0.3)
    values = {label: model(1j * kf) for label, model in models.items()}
    backward = {}
    if backward_table is not None:
        back = np.conj(backward_table.A)  # A_n(-ik) = conj(A_{N-n}(ik))
        backward = {label: model(-1j * kf) for label, model in models.items()}
    for row, (i, j) in zip(axes, elements):
        a = table.A[:, i, j]
        row[0].plot(table.k, a.real, "ko", ms=4, label="table A(ik)")
        row[1].plot(table.k, a.imag, "ko", ms=4)
        row[2].plot(a.real, a.imag, "ko", ms=4)
        for n, (label, f) in enumerate(values.items()):
            color = f"C{n}"
            row[0].plot(kf, f[:, i, j].real, color=color, label=f"{label} at s = ik")
            row[1].plot(kf, f[:, i, j].imag, color=color)
            row[2].plot(f[:, i, j].real, f[:, i, j].imag, color=color)
        if backward:
            b = back[:, i, j]
            row[0].plot(backward_table.k, b.real, "s", mfc="none", mec="0.45", ms=4,
                        label="backward table A(-ik) (phase N - n)")
            row[1].plot(backward_table.k, b.imag, "s", mfc="none", mec="0.45", ms=4)
            row[2].plot(b.real, b.imag, "s", mfc="none", mec="0.45", ms=4)
            for n, (label, f) in enumerate(backward.items()):
                color = f"C{n}"
                row[0].plot(kf, f[:, i, j].real, "--", color=color, label=f"{label} at s = -ik")
                row[1].plot(kf, f[:, i, j].imag, "--", color=color)
                row[2].plot(f[:, i, j].real, f[:, i, j].imag, "--", color=color)
        row[0].set_ylabel(f"A[{table.labels[i]}, {table.labels[j]}]")
        for ax in row:
            ax.grid(True, alpha=0.3)
            # at most ~5 ticks per axis on these narrow panels: readable, and each tick is a good part of
            # the drawing time (the figure draws 20-25 % faster than with the default 9)
            ax.locator_params(nbins=5)
    axes[0, 0].set_title("real part")
    axes[0, 1].set_title("imaginary part")
    axes[0, 2].set_title("complex plane")
    axes[-1, 0].set_xlabel("reduced frequency k")
    axes[-1, 1].set_xlabel("reduced frequency k")
    axes[-1, 2].set_xlabel("Re A")
    handles, labels = axes[0, 0].get_legend_handles_labels()  # in the top margin, off the data
    fig.legend(handles, labels, loc="upper right", ncol=2, fontsize=7, frameon=False)
    m = table.n_modes
    shown = (f"all {m * m} elements" if len(elements) == m * m else
             f"the {len(elements)} largest of the {m * m} elements (by max over k of |A_ij|)")
    fig.suptitle(f"{title}\n{shown}" if title else shown, fontsize=10, x=0.05, ha="left")
    _save(fig, path)
    return elements


def _poles_axes(ax, models, table):
    for n, (label, model) in enumerate(models.items()):
        r = np.asarray(model.poles)
        pair = np.abs(r.imag) > 0  # complex-conjugate pairs: their real part, as circles
        ax.plot(r.real[~pair], np.full(int((~pair).sum()), n), "x", ms=9, mew=2, label=label)
        if pair.any():
            ax.plot(r.real[pair], np.full(int(pair.sum()), n), "o", ms=8, mfc="none", label=f"{label} (Re, pairs)")
    kpos = table.k[table.k > 0]
    ax.axvspan(-table.k[-1], -(kpos.min() if kpos.size else 0.0), color="0.9", label="-(tabulated k range)")
    # one model (the selection's, the flutter fit's): named by the legend; its tick label ran into the next panel
    ax.set_yticks(range(len(models)), list(models) if len(models) > 1 else [""])
    if len(models) == 1:
        ax.tick_params(axis="y", length=0)
    ax.set_xlabel("reduced pole r (s = p c / V)")
    ax.set_ylim(-0.8, len(models) - 0.2)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")


def _pareto_axes(ax, front, tol, chosen):
    front = np.asarray(front, dtype=float)
    ax.semilogy(front[:, 0], front[:, 1], "o-", label="J (Appendix A)")
    ax.semilogy(front[:, 0], front[:, 2], "s--", label="largest relative error")
    if tol is not None:
        ax.axhline(tol, color="0.5", ls=":", label=f"target J = {tol:g}")
    if chosen is not None:
        ax.semilogy([chosen[0]], [chosen[1]], "r*", ms=14, label="chosen")
    ax.set_xlabel("auxiliary states")
    ax.set_ylabel("error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def plot_poles(models, table, path):
    """Reduced poles of each model on the negative real axis, with the tabulated k range."""
    fig = _figure(8, 1.2 + 0.5 * len(models))
    _poles_axes(fig.add_subplot(), models, table)
    fig.subplots_adjust(left=0.15, right=0.97, bottom=0.35, top=0.95)
    _save(fig, path)


def plot_pareto(front, path, *, tol=None, chosen=None):
    """Fit error J against the number of auxiliary states.

    Parameters
    ----------
    front : sequence of (n_states, J, max_relative_error)
    """
    fig = _figure(6, 4)
    _pareto_axes(fig.add_subplot(), front, tol, chosen)
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.13, top=0.96)
    _save(fig, path)


def plot_selection(front, models, table, path, *, tol=None, chosen=None):
    """The pole selection in one figure: error against states (left), the chosen poles (right)."""
    fig = _figure(11, 3.8)
    ax_front, ax_poles = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.3]})
    _pareto_axes(ax_front, front, tol, chosen)
    _poles_axes(ax_poles, models, table)
    ax_front.set_title("error against states")
    ax_poles.set_title("poles of the chosen model")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.92, wspace=0.3)
    _save(fig, path)


def plot_flutter_fit(iterations, models, table, path, *, tolerances, kept=None):
    """The flutter-aware fit in one figure: each fit's errors over their tolerances (left), the poles (right).

    Parameters
    ----------
    iterations : sequence of rows of :meth:`rfa.FlutterFit.rows`
        (n_states, J, J_weighted, V_f, speed error, frequency error, damping error, ...).
    tolerances : dict
        ``tol`` (flutter speed and frequency) and ``damping_tol``.
    kept : int, optional
        Index of the kept fit.
    """
    fig = _figure(11, 3.8)
    ax, ax_poles = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.3]})
    rows = np.asarray([r[:7] for r in iterations], dtype=float)
    fits = np.arange(1, rows.shape[0] + 1)
    flutter_err = np.maximum(np.abs(rows[:, 4]), np.abs(rows[:, 5])) / tolerances["tol"]
    ax.semilogy(fits, rows[:, 6] / tolerances["damping_tol"], "o-", label="damping deviation / tolerance")
    # the flutter root is placed on p-k's (errors of 1e-10): drawn at the axis floor, 1e-3 of the tolerance
    ax.semilogy(fits, np.maximum(flutter_err, 1e-3), "s--", label="flutter speed, frequency error / tolerance")
    ax.set_xticks(fits)
    ax.axhline(1.0, color="0.5", ls=":", label="tolerance")
    if kept is not None:
        ax.semilogy([fits[kept]], [rows[kept, 6] / tolerances["damping_tol"]], "r*", ms=14, label="kept")
    for f, n in zip(fits, rows[:, 0]):
        ax.annotate(f"{int(n)}", (f, rows[f - 1, 6] / tolerances["damping_tol"]), textcoords="offset points",
                    xytext=(0, 6), ha="center", fontsize=7)
    ax.set_xlabel("fit (labels: auxiliary states)")
    ax.set_ylabel("error / tolerance")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("each fit against p-k on the table")
    _poles_axes(ax_poles, models, table)
    ax_poles.set_title("poles of the kept model")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.92, wspace=0.3)
    _save(fig, path)


def plot_time_response(t, q, labels, identified, path, *, title=None, time_unit="s"):
    """Time histories of the generalized coordinates with the envelope of the identified modes.

    Parameters
    ----------
    t : ndarray, shape (nt,)
    q : ndarray, shape (nt, m)
        Real parts are plotted.
    identified : flutter identification result for the columns of ``q``
        ``poles`` and ``amplitude`` of shape (m, n_modes).
    time_unit : str
        Unit of ``t`` for the axis label ("s", or "1/omega_theta" for a nondimensional case).
    """
    m = q.shape[1]
    fig = _figure(9, 0.9 + 1.9 * m)
    axes = fig.subplots(m, 1, sharex=True, squeeze=False)
    fig.subplots_adjust(left=0.1, right=0.98, top=1 - 0.55 / fig.get_figheight(), bottom=0.5 / fig.get_figheight(),
                        hspace=0.15)
    poles = np.atleast_2d(identified.poles)
    amps = np.atleast_2d(identified.amplitude)
    # at most ~4000 points per line: the figure is ~900 px wide, more only costs rendering
    stride = max(1, t.size // 4000)
    ts = t[::stride]
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(ts, q[::stride, j].real, lw=0.8, label=labels[j])
        ok = np.isfinite(poles[j]) & np.isfinite(amps[j])
        if ok.any():
            env = np.abs(np.exp(np.outer(ts, poles[j, ok].real)) @ amps[j, ok])
            ax.plot(ts, env, "r--", lw=0.8, label="identified envelope")
            ax.plot(ts, -env, "r--", lw=0.8)
        ax.set_ylabel(labels[j])
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel(f"time ({time_unit})")
    if title:
        fig.suptitle(title, fontsize=10)
    _save(fig, path)
