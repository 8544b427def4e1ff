"""Running the cases of a study: a temporary report folder moved into place, cases in parallel processes.

The report folder is built in a hidden folder beside ``out`` and renamed onto it when
every case has run: a run stopped part-way (Ctrl-C, a kill) leaves the previous report
untouched and only removes its own temporary folder; a finished run leaves exactly the
files of this run (no stale figures of cases no longer run).

Cases are independent; on a multi-core machine they run in worker processes (fork, so
the workers start at once with the modules already imported), the longest first, each
building its own tables (:class:`DeferredCase`); a case's figures are drawn as separate
tasks by whichever worker is free once the case is computed. The
workers ignore SIGINT: on Ctrl-C the parent terminates them, so the command stops at
once instead of waiting for a fit to finish.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np

from ._pipeline import DeferredCase, compute_case, run_case
from ._report import write_json, write_report

__all__ = ["run_study"]

#: Files that mark a folder as a report of this program (only such a folder is replaced).
_MARKERS = ("report.md", "results.json")
_SOLVER_ERRORS = (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError)


def _check_out(out):
    """Refuse an ``out`` that is a file, or a non-empty folder that is not a previous report."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"output folder {str(out)!r} exists and is not a folder")
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise ValueError(f"output folder {str(out)!r}: {str(parent)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not any((out / m).exists() for m in _MARKERS):
        raise ValueError(f"output folder {str(out)!r} holds files but no report (no report.md): it would be "
                         "replaced as a whole; choose a new or empty folder")


def _new_folder(parent, out):
    """A fresh hidden folder beside ``out`` with the permissions of an ordinary new folder (umask).

    Errors (a read-only parent, say) name ``out``, not the hidden folder.
    """
    while True:
        path = parent / f".{out.name or 'report'}.partial-{os.getpid()}-{secrets.token_hex(3)}"
        try:
            path.mkdir(mode=0o777)
            return path
        except FileExistsError:
            continue
        except OSError as exc:
            raise type(exc)(exc.errno, f"cannot write the report folder {str(out)!r}: {exc.strerror}") from None


def _move_into_place(tmp, out):
    """Rename ``tmp`` onto ``out`` (the previous ``out`` is removed after the rename)."""
    old = None
    try:
        if out.exists():
            old = out.parent / f".{out.name}.old-{os.getpid()}-{secrets.token_hex(3)}"
            os.rename(out, old)
        try:
            os.rename(tmp, out)
        except BaseException:
            if old is not None:
                os.rename(old, out)
            raise
    except OSError as exc:
        raise type(exc)(exc.errno, f"cannot replace the report folder {str(out)!r}: {exc.strerror}") from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _cost(case):
    """A rough ordering key of the cases' run times (largest first)."""
    if isinstance(case, DeferredCase):
        return case.cost
    two_sided = 2 if case.backward_table is not None else 1
    return case.max_states ** 2 * two_sided * case.table.n_modes ** 2 * case.table.n_k


# ------------------------------------------------------------------ worker side
_QUEUE = None
_CASES = ()  # set before the workers are forked: cases hold closures (no pickling)


def _worker_init(queue):
    global _QUEUE
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and terminates the workers
    _QUEUE = queue


def _error(case, exc):
    return {"name": case.name, "title": case.title, "error": f"{type(exc).__name__}: {exc}"}


def _run_one(case, out_dir, progress, *, draw=True):
    """Build ``case`` if it is deferred and run it: the result, and (``draw=False``) its figure jobs.

    A solver error becomes the case's error entry (and no figures).
    """
    try:
        if isinstance(case, DeferredCase):
            case = case.resolve()
        if draw:
            return run_case(case, out_dir, progress=progress), []
        return compute_case(case, out_dir, progress=progress)
    except _SOLVER_ERRORS as exc:
        return _error(case, exc), []


def _worker_run(index, out_dir):
    def progress(text):
        _QUEUE.put((index, text))

    return _run_one(_CASES[index], out_dir, progress, draw=False)


def _worker_draw(index, job):
    """Draw one figure of case ``index``; a solver-type error is returned (the case then reports it)."""
    try:
        job.render()
    except _SOLVER_ERRORS as exc:
        return _error(_CASES[index], exc)
    return None


# ------------------------------------------------------------------ parent side
def _run_serial(cases, tmp, advance, results):
    for n, case in enumerate(cases):  # a failing case is reported, the others still run
        results[n] = _run_one(case, tmp, lambda text, _n=n: advance(_n, text))[0]
        write_json([r for r in results if r is not None], tmp / "results.json")


def _run_parallel(cases, tmp, advance, results, jobs):
    """Cases in ``jobs`` forked workers, the longest first; each case's figures are drawn as separate
    tasks once it is computed, by whichever worker is free (they are a third of a case's time)."""
    import multiprocessing as mp

    global _CASES
    _CASES = tuple(cases)
    # matplotlib's import (~1 s) once here rather than in each worker: the forked workers share it
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401

    ctx = mp.get_context("fork")
    messages = ctx.SimpleQueue()
    order = sorted(range(len(cases)), key=lambda n: -_cost(cases[n]))
    pool = ctx.Pool(jobs, initializer=_worker_init, initargs=(messages,))
    try:
        pending = {("case", n): pool.apply_async(_worker_run, (n, tmp)) for n in order}
        drawing = 0
        while pending:
            while not messages.empty():
                advance(*messages.get())
            for key in [key for key, job in pending.items() if job.ready()]:
                kind, n = key[0], key[1]
                out = pending.pop(key).get()  # a non-solver error is re-raised here
                if kind == "case":
                    results[n], figures = out
                    for job in figures:
                        pending[("figure", n, drawing)] = pool.apply_async(_worker_draw, (n, job))
                        drawing += 1
                elif out is not None:  # a figure failed: the case reports the error
                    results[n] = out
                if not any(k[1] == n for k in pending):
                    write_json([r for r in results if r is not None], tmp / "results.json")
            time.sleep(0.02)
        while not messages.empty():
            advance(*messages.get())
        pool.close()
    except BaseException:
        pool.terminate()  # Ctrl-C or an error: stop the fits now
        raise
    finally:
        pool.join()
        _CASES = ()


def _keep_unreported(tmp, out, exc):
    """What a run whose report (or results.json) could not be written computed, kept: its folder without the
    report goes to ``out`` if that is free, else beside it (a previous, complete report stays); ``exc`` gets a
    note saying where."""
    with contextlib.suppress(FileNotFoundError):
        (tmp / "report.md").unlink()
    keep = out
    if out.exists():
        keep = out.parent / f"{out.name}.unreported-{time.strftime('%Y%m%d-%H%M%S')}-{secrets.token_hex(2)}"
    os.rename(tmp, keep)
    exc.add_note(f"the report was not written; what the run computed is kept in {str(keep)!r} (the figures, "
                 "tables, systems and models, and results.json if it was written)")


def _cpu_seconds():
    """User + system CPU seconds of this process and of its terminated (waited-for) children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def run_study(cases=None, out="report", *, progress=True, title="Flutter study", jobs=None, started=None):
    """Run ``cases`` (default :func:`flutter.study.default_cases`) and write the report folder ``out``.

    Parameters
    ----------
    cases : sequence of StudyCase or DeferredCase, optional
        Deferred cases are built in the worker that runs them (their tables computed in
        parallel).
    out : path-like
        Output folder. It receives ``report.md``, ``results.json``, PNG figures, the GAF
        tables (CSV), the system files and the fitted models (``.npz``). It is built
        in a temporary folder beside it and moved into place at the end; an existing
        report folder is replaced as a whole (a non-empty folder without ``report.md``
        is refused).
    progress : bool
        Show progress bars (tqdm) on the steps.
    jobs : int, optional
        Worker processes (default: min(2, CPUs, cases)); 1 runs in this process.
    started : float, optional
        ``time.perf_counter()`` at the start of the run to report (the command line passes
        the start of its process, so that the report's time includes the imports); default
        the call of this function.

    Returns
    -------
    list of dict
        The results of :func:`run_case`, as written to ``results.json``. A case whose
        solver failed holds only ``name``, ``title`` and ``error`` (the message), and the
        report says so; the other cases are unaffected. Should writing ``results.json`` or
        ``report.md`` fail, the run's folder is kept without the report, as ``out`` or, when
        ``out`` holds a previous report, beside it, and the error is raised with a note
        saying where.
    """
    from . import default_cases

    out = Path(out)
    _check_out(out)
    start = time.perf_counter() if started is None else float(started)
    cpu0 = _cpu_seconds()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    cases = default_cases() if cases is None else list(cases)
    if jobs is None:
        jobs = min(2, os.cpu_count() or 1, len(cases))
    jobs = max(1, min(int(jobs), len(cases)))
    if jobs > 1 and sys.platform == "win32":
        jobs = 1
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_folder(out.parent, out)
    results = [None] * len(cases)
    try:
        from tqdm import tqdm

        tqdm.monitor_interval = 0  # no monitor thread: the workers are forked from this process
        with tqdm(total=4 * len(cases), disable=not progress, unit="step") as bar:
            def advance(n, text):
                bar.set_description(f"{cases[n].name}: {text}")
                bar.update(1)

            if jobs == 1:
                _run_serial(cases, tmp, advance, results)
            else:
                _run_parallel(cases, tmp, advance, results, jobs)
        # the CPU time of this process since the start (its imports included when ``started`` is given) and
        # of the workers, reaped by now
        cpu = _cpu_seconds() - (0.0 if started is not None else cpu0)
        try:
            write_json(results, tmp / "results.json")
            write_report(results, tmp / "report.md", title=title, elapsed=time.perf_counter() - start, jobs=jobs,
                         cpu=cpu, load=load)
        except Exception as exc:
            _keep_unreported(tmp, out, exc)
            raise
        _move_into_place(tmp, out)
    finally:
        with contextlib.suppress(FileNotFoundError):
            shutil.rmtree(tmp)
    return results
