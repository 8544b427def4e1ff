"""Resumable runner of independent tasks (parameter studies) on Dask or in-process.

Each task is a call ``func(**shared, **kwargs)``. Its result is written to its own file the
moment it arrives, so a study stopped at any point (Ctrl-C, a killed job, a lost node) and
started again with the same arguments computes only what is missing.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import logging
import os
import queue
import re
import socket
import time
import traceback
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from rfa.checks import integer
from rfa.io import atomic_write

from . import _store
from ._fingerprint import callable_name, canonical, digest
from ._local import LocalStudyCluster, quiet_logs, sigint_deferred

__all__ = ["run_tasks", "StudyResults", "TaskFailure", "StudyError", "TaskFailureWarning", "MANIFEST"]

log = logging.getLogger("flutter.parallel")

MANIFEST = "manifest.json"
"""Name of the file describing a study inside its output folder."""

_FORMAT = "flutter.parallel study"
_TASKS = "tasks"
_KEY_ATOMS = (str, int, float, bool, type(None))


class StudyError(RuntimeError):
    """Raised by :meth:`StudyResults.raise_failures` when some tasks of a study failed."""


class TaskFailureWarning(RuntimeWarning):
    """Issued at the end of :func:`run_tasks` when some tasks failed."""


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised on every attempt.

    Attributes
    ----------
    key : hashable
        The task's key.
    error_type : str
        Qualified name of the exception class.
    message : str
    traceback : str
        Formatted traceback from the process that ran the task.
    attempts : int
    file : pathlib.Path
        The ``.failed.json`` record.
    """

    key: object
    error_type: str
    message: str
    traceback: str
    attempts: int
    file: Path

    def __str__(self):
        return f"task {self.key!r}: {self.error_type}: {self.message}"


class StudyResults(Mapping):
    """Results of a study, keyed like the tasks; a read-only mapping over the successful tasks.

    Attributes
    ----------
    failed : dict
        key -> :class:`TaskFailure` for the tasks that failed in this run.
    computed : list
        Keys of the tasks computed (successfully) in this run.
    reused : list
        Keys of the tasks whose results were already on disk.
    records : dict
        key -> the stored metadata of each result (``elapsed`` seconds, ``attempts``,
        ``worker``, ``finished`` time, ``file``).
    out_dir : pathlib.Path
    study_hash : str
        Fingerprint of the function name and all task parameters.
    keys_in_order : list
        All task keys, in the order they were given.
    """

    def __init__(self, results, failed, computed, reused, records, out_dir, study_hash, keys):
        self._results = results
        self.failed = failed
        self.computed = computed
        self.reused = reused
        self.records = records
        self.out_dir = Path(out_dir)
        self.study_hash = study_hash
        self.keys_in_order = keys

    def __getitem__(self, key):
        try:
            return self._results[key]
        except KeyError:
            if key in self.failed:
                raise KeyError(f"{self.failed[key]} (see {self.failed[key].file})") from None
            raise

    def __iter__(self):
        return (k for k in self.keys_in_order if k in self._results)

    def __len__(self):
        return len(self._results)

    @property
    def ok(self):
        """True when every task has a result."""
        return not self.failed

    def raise_failures(self):
        """Raise :class:`StudyError` listing the failed tasks, if any."""
        if self.failed:
            lines = [str(f) for f in self.failed.values()]
            raise StudyError(f"{len(lines)} of {len(self.keys_in_order)} tasks failed:\n  " + "\n  ".join(lines))

    def __repr__(self):
        return (f"{type(self).__name__}({len(self)} results, {len(self.failed)} failed, {len(self.computed)} computed, "
                f"{len(self.reused)} reused, out_dir={str(self.out_dir)!r})")


# ----------------------------------------------------------------------------- the task itself
def _execute(func, kwargs, shared, retries):
    """Run one task (in a worker process or in-process) and return a picklable outcome."""
    where = f"{socket.gethostname()}:{os.getpid()}"
    t0 = time.perf_counter()
    for attempt in range(1, retries + 2):
        try:
            value = func(**shared, **kwargs)
        except Exception as exc:  # reported in the study, not fatal for the others
            tb = traceback.format_exc()
            log.info("attempt %d of %d failed on %s: %s: %s", attempt, retries + 1, where, type(exc).__name__, exc)
            if attempt <= retries:
                continue
            return dict(ok=False, error_type=f"{type(exc).__module__}.{type(exc).__qualname__}", message=str(exc),
                        traceback=tb, attempts=attempt, elapsed=time.perf_counter() - t0, worker=where)
        return dict(ok=True, value=value, attempts=attempt, elapsed=time.perf_counter() - t0, worker=where)


# ----------------------------------------------------------------------------- checks
def _check_key(key, i):
    atoms = key if isinstance(key, tuple) else (key,)
    if not atoms or not all(isinstance(a, _KEY_ATOMS) for a in atoms):
        raise ValueError(
            f"tasks: key {key!r} (entry {i}) must be a str, int, float, bool or a non-empty tuple of those"
        )
    return key


def _normalize_tasks(tasks):
    if isinstance(tasks, Mapping):
        items = [(_check_key(k, i), v) for i, (k, v) in enumerate(tasks.items())]
    elif isinstance(tasks, Sequence) and not isinstance(tasks, (str, bytes)):
        items = list(enumerate(tasks))
    else:
        raise ValueError(f"tasks must be a dict key -> kwargs or a list of kwargs dicts, got {type(tasks).__name__}")
    if not items:
        raise ValueError("tasks is empty: a study needs at least one task")
    for key, kwargs in items:
        if not isinstance(kwargs, Mapping) or not all(isinstance(n, str) for n in kwargs):
            raise ValueError(f"tasks[{key!r}] must be a dict of keyword arguments (str -> value), "
                             f"got {type(kwargs).__name__}")
    return [(key, dict(kwargs)) for key, kwargs in items]


def _stem(key, key_token):
    atoms = key if isinstance(key, tuple) else (key,)
    slug = re.sub(r"[^A-Za-z0-9._+-]+", "-", "_".join(str(a) for a in atoms)).strip("-.")[:60] or "task"
    return f"{slug}-{digest(key_token)[:10]}"


def _json_key(key):
    return list(key) if isinstance(key, tuple) else key


def _describe(value):
    """Short human-readable form of a parameter for the manifest."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value if not isinstance(value, float) or value == value and abs(value) != float("inf") else repr(value)
    if isinstance(value, (list, tuple)) and len(value) <= 16 and all(isinstance(v, (bool, int, float, str)) for v in value):
        return list(value)
    shape = getattr(value, "shape", None)
    if shape is not None:
        return f"<{type(value).__name__} shape {tuple(shape)} dtype {getattr(value, 'dtype', '?')}>"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


# ----------------------------------------------------------------------------- manifest
def _read_manifest(path):
    try:
        with open(path, encoding="utf-8") as fh:
            manifest = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{str(path)!r} is not a readable study manifest: {exc}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        raise ValueError(f"{str(path)!r} is not a study manifest (format {_FORMAT!r} expected); "
                         "choose another out_dir")
    return manifest


def _mismatch_message(out_dir, manifest, func_name, function_hash, shared_hash, entries):
    old = {json.dumps(t["key"]): t.get("params_hash") for t in manifest.get("tasks", [])}
    new = {json.dumps(e["key"]): e["params_hash"] for e in entries}
    parts = []
    if manifest.get("function") != func_name:
        parts.append(f"function {manifest.get('function')!r} there, {func_name!r} now")
    elif manifest.get("function_hash") != function_hash:
        parts.append(f"function {func_name!r} is another object of the same name")
    if manifest.get("shared_hash") != shared_hash:
        parts.append(f"shared arguments differ ({', '.join(manifest.get('shared', {})) or 'none'} there)")
    added = [k for k in new if k not in old]
    removed = [k for k in old if k not in new]
    changed = [k for k in new if k in old and old[k] != new[k]]
    for label, keys in (("new tasks", added), ("missing tasks", removed), ("tasks with other parameters", changed)):
        if keys:
            shown = ", ".join(keys[:5]) + (", ..." if len(keys) > 5 else "")
            parts.append(f"{len(keys)} {label} ({shown})")
    if not parts:
        parts.append("parameters differ")
    return (f"out_dir {str(out_dir)!r} holds results of a different study: " + "; ".join(parts)
            + ". Use another out_dir for this study, or delete that folder to start afresh.")


def _write_manifest(path, manifest):
    with atomic_write(path, "w") as fh:
        json.dump(manifest, fh, indent=1)
        fh.write("\n")


def _now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


# ----------------------------------------------------------------------------- executors
def _run_serial(func, pending, shared, retries, record):
    for key, kwargs in pending:
        record(key, _execute(func, kwargs, shared, retries))


def _close_quietly(client):
    """Close a client of this call's own (an interrupt, a lost scheduler: nothing more to report)."""
    with sigint_deferred(), quiet_logs(), contextlib.suppress(Exception):
        client.close(timeout=2)


def _run_dask(func, pending, shared, retries, record, scheduler, n_workers, study_hash):
    """Run ``pending`` on Dask, ``record`` each outcome as it arrives (in this thread).

    A Ctrl-C while the tasks run is noted, not raised where it lands (see
    :func:`~flutter.parallel._local.sigint_deferred`): the loop waits for the next finished
    task at most 0.1 s at a time and raises ``KeyboardInterrupt`` between two results, so a
    result received is stored whole and the interrupt is never lost inside Dask.
    """
    from distributed import Client

    with contextlib.ExitStack() as stack:
        # starting or connecting: Dask's own handling of an interrupt (its waits end on it)
        if scheduler is None:
            n = n_workers or max(1, min(os.cpu_count() or 1, len(pending)))
            client = stack.enter_context(LocalStudyCluster(n))
        elif isinstance(scheduler, str):
            log.info("connecting to the Dask scheduler at %s", scheduler)
            try:
                client = Client(scheduler, timeout="30s", set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"scheduler: cannot connect to the Dask scheduler at {scheduler!r}: {exc}") from None
            stack.callback(_close_quietly, client)
        else:
            client = scheduler
        futures, finished = {}, queue.SimpleQueue()
        with sigint_deferred() as interrupt:
            try:
                shared_arg = client.scatter(shared, broadcast=True) if shared else {}
                name = callable_name(func).rsplit(".", 1)[-1]
                for i, (key, kwargs) in enumerate(pending):
                    interrupt.check()
                    fut = client.submit(_execute, func, kwargs, shared_arg, retries, pure=False,
                                        key=f"{name}-{study_hash[:8]}-{i}-{time.monotonic_ns()}")
                    futures[fut] = key
                    fut.add_done_callback(finished.put)  # called in a thread of Dask's
                while futures:
                    interrupt.check()
                    try:
                        fut = finished.get(timeout=0.1)
                    except queue.Empty:
                        continue
                    key = futures.pop(fut)
                    try:
                        outcome = fut.result()
                    except Exception as exc:  # the worker died or the task could not be shipped
                        outcome = dict(ok=False, error_type=f"{type(exc).__module__}.{type(exc).__qualname__}",
                                       message=str(exc), traceback=traceback.format_exc(), attempts=1,
                                       elapsed=float("nan"), worker="?")
                    record(key, outcome)
            finally:
                # interrupted or failed: drop the tasks not finished from the caller's client, in one message
                # (a client of this call's own drops them as it closes; its local workers are killed)
                if futures and client is scheduler:
                    with contextlib.suppress(Exception):
                        client.cancel(list(futures))


# ----------------------------------------------------------------------------- the runner
def run_tasks(func, tasks, out_dir, *, shared=None, scheduler=None, n_workers=None, progress=True, retries=0):
    """Run independent tasks ``func(**shared, **kwargs)``, one result file per task, resumably.

    Parameters
    ----------
    func : callable
        Task function, importable by the workers (defined in a module, not in ``__main__``
        or a notebook, when a Dask cluster is used). It returns numbers, strings, numpy
        arrays, or lists/tuples/dicts (string keys) of them.
    tasks : dict or list
        key -> dict of keyword arguments, or a list of dicts (keys are then 0, 1, ...).
        Keys are str, int, float, bool or tuples of those, e.g. ``(phase, n_poles, restart)``.
    out_dir : str or os.PathLike
        Study folder, created if needed: ``manifest.json`` and ``tasks/`` (one ``.json``
        per finished task, an ``.npz`` beside it for arrays of more than 64 elements, and a
        ``.failed.json`` with the traceback of a failed task).
    shared : dict, optional
        Keyword arguments common to all tasks (a GAF table, a system...): part of the study
        fingerprint, sent once to each worker rather than with every task.
    scheduler : None, "serial", str or distributed.Client
        None: a :class:`distributed.LocalCluster` of ``n_workers`` local processes, started
        and closed by this call. ``"serial"``: run in this process, in order (same files,
        same results; for tests, debugging and small studies). Another string: the address
        of a running Dask scheduler (``"tcp://host:8786"``). A ``distributed.Client``: use it.
    n_workers : int, optional
        Processes of the local cluster (``scheduler=None`` only); default the number of
        CPUs, at most the number of pending tasks.
    progress : bool
        Show a tqdm progress bar of finished tasks.
    retries : int
        Attempts after the first for a task that raises, before it is recorded as failed.

    Returns
    -------
    StudyResults
        Mapping key -> result (as read back from its file, so a resumed study gives the same
        objects as an uninterrupted one), with ``failed``, ``computed``, ``reused`` and
        ``records``.

    Raises
    ------
    ValueError
        Bad arguments; ``out_dir`` holding the results of a different study (another
        function, other tasks or other parameters); a parameter without a stable
        fingerprint; an unreachable scheduler.

    Warns
    -----
    TaskFailureWarning
        When some tasks failed; they are in ``result.failed`` with their tracebacks and in
        their ``.failed.json`` files, and are attempted again by the next run.

    Notes
    -----
    The study fingerprint is a SHA-256 of the function's dotted name and of the canonical
    form of every task's key and parameters (exact floats, array contents), plus ``shared``.
    It is stored in the manifest at the first run; a later run in the same folder must have
    the same fingerprint, so results are never mixed between studies. Each result file
    also carries its own task fingerprint and is ignored (recomputed) if it does not match.

    Dask starts its worker processes with ``spawn``: a script that calls this function with
    a Dask scheduler must do so under ``if __name__ == "__main__":`` (or in a ``main()``
    called from there), and ``func`` must live in an importable module.

    Results are written by the calling process as tasks finish (workers need no shared
    file system). The result files are the study's state: a run killed at any moment
    loses at most the tasks that were executing, and the next run recomputes only those.

    Ctrl-C raises ``KeyboardInterrupt`` within about 0.1 s, between two stored results
    (a result received is written whole). The worker processes of the local cluster do
    not receive the terminal's Ctrl-C; on the interrupt they are killed at once, with
    their running tasks, and the cluster is stopped without a word from Dask. With a
    scheduler of the caller's, the tasks not finished are cancelled. A script ending with
    ``sys.exit(flutter.cli.run_interruptible(NAME, main))`` then stops with one line and
    exit status 130.

    Examples
    --------
    >>> import tempfile
    >>> from flutter.parallel import run_tasks
    >>> out = tempfile.mkdtemp()
    >>> tasks = {"a": dict(real=3.0, imag=4.0), "b": dict(real=5.0, imag=-12.0)}
    >>> res = run_tasks(complex, tasks, out, scheduler="serial", progress=False)
    >>> res["a"], res["b"]
    ((3+4j), (5-12j))
    >>> again = run_tasks(complex, tasks, out, scheduler="serial", progress=False)
    >>> again.reused, again.computed
    (['a', 'b'], [])
    """
    if not callable(func):
        raise ValueError(f"func must be callable, got {type(func).__name__}")
    items = _normalize_tasks(tasks)
    shared = {} if shared is None else shared
    if not isinstance(shared, Mapping) or not all(isinstance(n, str) for n in shared):
        raise ValueError(f"shared must be a dict of keyword arguments (str -> value), got {type(shared).__name__}")
    shared = dict(shared)
    integer("retries", retries, 0)
    if n_workers is not None:
        if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
            raise ValueError(f"n_workers must be a positive integer, got {n_workers!r}")
        if scheduler is not None:
            raise ValueError(f"n_workers applies to the local Dask cluster (scheduler=None) only, "
                             f"not to scheduler={scheduler!r}")
    if scheduler is not None and not isinstance(scheduler, str):
        from distributed import Client

        if not isinstance(scheduler, Client):
            raise ValueError(f"scheduler must be None, 'serial', a scheduler address or a distributed.Client, "
                             f"got {type(scheduler).__name__}")
    if isinstance(scheduler, str) and not scheduler.strip():
        raise ValueError("scheduler must not be an empty string")

    func_name = callable_name(func)
    func_token = canonical(func, where="func")
    shared_token = canonical(shared, where="shared")
    entries, by_key = [], {}
    for key, kwargs in items:
        clash = sorted(set(kwargs) & set(shared))
        if clash:
            raise ValueError(f"tasks[{key!r}] repeats the shared argument(s) {', '.join(clash)}")
        key_token = canonical(key, where=f"task key {key!r}")
        kw_token = canonical(kwargs, where=f"tasks[{key!r}]")
        entry = dict(key=_json_key(key), file=_stem(key, key_token),
                     hash=digest(func_name, func_token, shared_token, key_token, kw_token),
                     params_hash=digest(key_token, kw_token),
                     params={n: _describe(v) for n, v in kwargs.items()})
        if entry["file"] in by_key:
            raise ValueError(f"tasks: keys {by_key[entry['file']]!r} and {key!r} are the same key")
        by_key[entry["file"]] = key
        entries.append(entry)
    study_hash = digest(func_name, func_token, shared_token, [e["hash"] for e in entries])
    function_hash, shared_hash = digest(func_name, func_token), digest(shared_token)

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {str(out_dir)!r} exists and is not a folder")
    manifest_path, task_dir = out_dir / MANIFEST, out_dir / _TASKS
    if manifest_path.exists():
        manifest = _read_manifest(manifest_path)
        if manifest.get("study_hash") != study_hash:
            raise ValueError(_mismatch_message(out_dir, manifest, func_name, function_hash, shared_hash, entries))
    else:
        if task_dir.is_dir() and any(task_dir.iterdir()):
            raise ValueError(f"out_dir {str(out_dir)!r} has a {_TASKS}/ folder but no {MANIFEST}: it does not "
                             "belong to this study; use another out_dir")
        manifest = dict(format=_FORMAT, version=1, function=func_name, study_hash=study_hash, created=_now(),
                        function_hash=function_hash, shared_hash=shared_hash, n_tasks=len(entries),
                        shared={n: _describe(v) for n, v in shared.items()}, tasks=entries)
    task_dir.mkdir(parents=True, exist_ok=True)
    if not manifest_path.exists():
        _write_manifest(manifest_path, manifest)

    keys = [key for key, _ in items]
    results, records, failed, computed, reused, pending = {}, {}, {}, [], [], []
    entry_of = {}
    for (key, kwargs), entry in zip(items, entries):
        entry_of[key] = entry
        found = _store.read_result(task_dir, entry["file"], entry["hash"])
        if found is None:
            pending.append((key, kwargs))
        else:
            records[key], results[key] = found
            records[key]["file"] = str(task_dir / f"{entry['file']}.json")
            reused.append(key)
    log.info("study %s (%s) in %s: %d tasks, %d already done, %d to compute", study_hash[:10], func_name,
             out_dir, len(items), len(reused), len(pending))

    from tqdm.auto import tqdm

    bar = tqdm(total=len(items), initial=len(reused), desc=func_name.rsplit(".", 1)[-1], unit="task",
               disable=not progress or not pending, dynamic_ncols=True)

    def record(key, outcome):
        with sigint_deferred():  # a result received is written whole before a Ctrl-C stops the study
            _record(key, outcome)

    def _record(key, outcome):
        entry = entry_of[key]
        stem = entry["file"]
        meta = dict(key=entry["key"], task_hash=entry["hash"], function=func_name, attempts=outcome["attempts"],
                    elapsed=outcome["elapsed"], worker=outcome["worker"], finished=_now())
        if outcome["ok"]:
            try:
                _store.write_result(task_dir, stem, meta, outcome["value"], where=f"task {key!r}")
            except ValueError as exc:
                outcome = dict(outcome, ok=False, error_type="ValueError", message=str(exc),
                               traceback=traceback.format_exc())
        if outcome["ok"]:
            _store.remove_failure(task_dir, stem)
            records[key], results[key] = _store.read_result(task_dir, stem, entry["hash"])
            records[key]["file"] = str(task_dir / f"{stem}.json")
            computed.append(key)
        else:
            meta.update(error_type=outcome["error_type"], message=outcome["message"], traceback=outcome["traceback"])
            _store.write_failure(task_dir, stem, meta)
            failed[key] = TaskFailure(key, outcome["error_type"], outcome["message"], outcome["traceback"],
                                      outcome["attempts"], task_dir / f"{stem}.failed.json")
            log.warning("task %r failed after %d attempt(s): %s: %s", key, outcome["attempts"],
                        outcome["error_type"], outcome["message"])
            bar.set_postfix(failed=len(failed))
        bar.update(1)

    try:
        if pending:
            if scheduler == "serial":
                _run_serial(func, pending, shared, retries, record)
            else:
                _run_dask(func, pending, shared, retries, record, scheduler, n_workers, study_hash)
    finally:
        bar.close()

    if failed:
        first = next(iter(failed.values()))
        warnings.warn(f"{len(failed)} of {len(items)} tasks failed (first: {first}); tracebacks in "
                      f"result.failed and in {task_dir}/*.failed.json; a new run retries them",
                      TaskFailureWarning, stacklevel=2)
    return StudyResults(results, failed, computed, reused, records, out_dir, study_hash, keys)
