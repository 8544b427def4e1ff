"""The resumable task runner: Dask LocalCluster, serial fallback, interruption, failures, mismatches.

Task functions live in tests/_parallel_tasks.py so Dask worker processes can import them;
each execution leaves a marker file, which is how executions are counted.
"""

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import _parallel_tasks as T
from flutter.parallel import MANIFEST, StudyError, TaskFailureWarning, run_tasks

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.WARNING) as cl:
        yield cl


@pytest.fixture(scope="module")
def client(cluster):
    from distributed import Client

    with Client(cluster) as c:
        yield c


def _assert_same(a, b):
    """Exact equality of nested results, including types and dtypes."""
    assert type(a) is type(b), (a, b)
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _assert_same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b)
    else:
        assert a == b


def _system_tasks():
    # n = 3: arrays of 9 elements (stored in JSON); n = 12: 144 elements (stored in .npz)
    return {(seed, n): dict(seed=seed, n=n) for seed in (1, 2, 3) for n in (3, 12)}


def test_local_cluster_runs_tasks_and_writes_files(tmp_path):
    tasks = _system_tasks()
    res = run_tasks(T.random_system, tasks, tmp_path / "dask", n_workers=2, progress=False)
    assert res.ok and sorted(res.computed) == sorted(tasks) and res.reused == []
    assert list(res) == list(tasks)
    workers = {res.records[k]["worker"] for k in tasks}
    assert all(not w.endswith(f":{os.getpid()}") for w in workers), "tasks must run in worker processes"
    for key, kwargs in tasks.items():
        direct = T.random_system(**kwargs)
        np.testing.assert_array_equal(res[key]["A"], direct["A"])
        np.testing.assert_array_equal(res[key]["eig"], direct["eig"])
        assert res[key]["trace"] == direct["trace"] and res[key]["shape"] == (kwargs["n"],) * 2
        stem = Path(res.records[key]["file"]).with_suffix("")
        assert stem.with_suffix(".json").is_file()
        assert stem.with_suffix(".npz").is_file() == (kwargs["n"] == 12)
    manifest = json.loads((tmp_path / "dask" / MANIFEST).read_text())
    assert manifest["n_tasks"] == 6 and manifest["study_hash"] == res.study_hash
    assert manifest["function"].endswith("random_system")

    serial = run_tasks(T.random_system, tasks, tmp_path / "serial", scheduler="serial", progress=False)
    assert serial.study_hash == res.study_hash
    for key in tasks:
        _assert_same(serial[key], res[key])


def _wait_for(predicate, timeout, proc):
    t0 = time.monotonic()
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"the study process ended early: {proc.communicate()}")
        if time.monotonic() - t0 > timeout:
            raise AssertionError("the study produced no results in time")
        time.sleep(0.05)


def _start(argv):
    """``python ARGV`` in a session of its own (the test signals its process group), stderr as bytes."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE.parent), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen(
        [sys.executable, *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
        start_new_session=True,
        # Python's own SIGINT handler, even when the suite runs with SIGINT ignored (a shell's background job)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def _start_study(out, markers, n_tasks, sleep, scheduler="dask", gate=None):
    """tests/_parallel_tasks.py as a study script (``square`` tasks, or ``gated_square`` with ``gate``)."""
    return _start([HERE / "_parallel_tasks.py", out, markers, n_tasks, sleep, scheduler] + ([gate] if gate else []))


def _lines(stderr):
    """The lines of ``stderr`` (bytes) but a progress bar's (redrawn after a carriage return)."""
    return [ln for ln in stderr.decode(errors="replace").split("\n") if ln and "\r" not in ln]


def _finished(task_dir):
    return {p.name: p.read_bytes() for p in task_dir.glob("*.json")}


def _assert_resumes(out, markers, done, func, tasks, shared, scheduler):
    """A new run reuses the results ``done`` before the stop (files untouched) and runs each other task once."""
    runs_before = {key: T.count_runs(markers, f"x{kw['x']}") for key, kw in tasks.items()}
    res = run_tasks(func, tasks, out, shared=shared, scheduler=scheduler, progress=False)
    assert res.ok and sorted(res) == sorted(tasks)
    task_dir = out / "tasks"
    for key, kw in tasks.items():
        assert res[key] == kw["x"] ** 2
        runs_after = T.count_runs(markers, f"x{kw['x']}")
        file = Path(res.records[key]["file"]).name
        if file in done:  # finished before the stop: not run again, file untouched
            assert key in res.reused and runs_after == runs_before[key] == 1
            assert (task_dir / file).read_bytes() == done[file]
        else:  # unfinished (maybe started) before the stop: run exactly once more
            assert key in res.computed and runs_after == runs_before[key] + 1
    assert len(res.reused) == len(done)

    again = run_tasks(func, tasks, out, shared=shared, scheduler="serial", progress=False)
    assert again.computed == [] and len(again.reused) == len(tasks)


def test_interrupted_study_resumes_without_recomputing(tmp_path, client):
    out, markers = tmp_path / "study", tmp_path / "markers"
    markers.mkdir()
    n_tasks, sleep = 12, 0.4
    proc = _start_study(out, markers, n_tasks, sleep)
    task_dir = out / "tasks"
    try:
        _wait_for(lambda: task_dir.is_dir() and len(list(task_dir.glob("t*.json"))) >= 3, 90, proc)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the study, its scheduler and its worker processes
        proc.communicate()
    done = _finished(task_dir)
    assert 3 <= len(done) < n_tasks, "the study must be killed half-way"
    _assert_resumes(out, markers, done, T.square, T.study_tasks(n_tasks),
                    dict(marker_dir=str(markers), sleep=sleep), client)


def _group(pgid):
    """{pid: (state, command line)} of the processes of a process group (Linux /proc)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:  # ended meanwhile
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # state, ppid, pgrp, ...
        if int(fields[2]) == pgid:
            found[int(entry.name)] = (fields[0], cmdline)
    return found


def _alive(pgid, but=()):
    """The live processes of a group, except those whose command line holds a string of ``but``.

    Not alive: a zombie, and a process whose command line is empty (it is exiting: its memory
    is released; e.g. Python's resource tracker ending when it sees the study gone).
    """
    return {pid: cmd for pid, (state, cmd) in _group(pgid).items()
            if state != "Z" and cmd and not any(b in cmd for b in but)}


def _interrupt(proc, to):
    """SIGINT as a terminal's Ctrl-C sends it (``"group"``: the study and its workers) or to the study alone;
    returns (seconds to the end of the study process, its stderr)."""
    t0 = time.monotonic()
    if to == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # seen once in a full suite at load 9: say where it hangs
        proc.send_signal(signal.SIGUSR1)  # faulthandler's tracebacks of all the study's threads (stderr)
        time.sleep(2.0)
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        raise AssertionError("the study did not end within 60 s of Ctrl-C; its threads then:\n"
                             + err.decode(errors="replace")[-8000:]) from None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    return time.monotonic() - t0, err


def _assert_nothing_left(pgid, workers):
    """The worker processes were killed and reaped by the study; Python's resource tracker ends just after it."""
    assert _alive(pgid, but=["resource_tracker"]) == {}
    assert not any(pid in _group(pgid) for pid in workers)
    deadline = time.monotonic() + 30  # the tracker ends once it sees the study gone
    while _alive(pgid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _alive(pgid) == {}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("to", ["group", pytest.param("parent", marks=pytest.mark.slow)])
def test_ctrl_c_stops_a_dask_study_in_one_line_and_it_resumes(tmp_path, to):
    """Ctrl-C while two tasks run on the local cluster and two results are stored.

    The two running tasks are held by a gate file for up to 120 s, so a study that waited for
    them could not end in time. Exit status 130, one line on stderr (no Dask traceback or
    log), the worker processes gone, the stored results kept (files untouched, no partial
    file), and a new run computes only the four tasks not stored. The bound on the time is
    loose (loaded machine); the 2 s target is measured by studies/interrupt_benchmark.py.
    """
    out, markers, gate = tmp_path / "study", tmp_path / "markers", tmp_path / "gate"
    markers.mkdir()
    gate.touch()
    n_tasks = 6  # x = 0, 1 free; x = 2 .. 5 held
    proc = _start_study(out, markers, n_tasks, 0, gate=gate)
    task_dir = out / "tasks"
    held = lambda: sum(T.count_runs(markers, f"x{x}") for x in range(2, n_tasks))  # noqa: E731
    try:
        _wait_for(lambda: task_dir.is_dir() and len(_finished(task_dir)) == 2 and held() == 2, 120, proc)
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    done = _finished(task_dir)
    workers = [pid for pid, cmd in _alive(proc.pid).items() if "spawn_main" in cmd]
    assert len(workers) == 2, _group(proc.pid)
    elapsed, err = _interrupt(proc, to)
    assert proc.returncode == 130, err
    assert _lines(err) == ["_parallel_tasks.py: interrupted"], err
    assert elapsed < 10, "the study waited for its running tasks"
    _assert_nothing_left(proc.pid, workers)
    assert _finished(task_dir) == done and sorted(done) == sorted(p.name for p in task_dir.iterdir())
    assert not list(out.glob(".*.tmp"))
    gate.unlink()
    _assert_resumes(out, markers, done, T.gated_square, T.study_tasks(n_tasks),
                    dict(marker_dir=str(markers), gate=str(gate)), "serial")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_while_the_cluster_starts(tmp_path):
    """SIGINT to the group while the local cluster starts its workers: one line, exit 130, nothing left."""
    out, markers = tmp_path / "study", tmp_path / "markers"
    markers.mkdir()
    proc = _start_study(out, markers, 4, 0.4)
    try:
        # the resource tracker is started just before the cluster, which spawns its workers next
        _wait_for(lambda: any("resource_tracker" in cmd for cmd in _alive(proc.pid).values()), 120, proc)
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    time.sleep(0.3)
    _, err = _interrupt(proc, "group")
    assert proc.returncode == 130, err
    assert _lines(err) == ["_parallel_tasks.py: interrupted"], err
    _assert_nothing_left(proc.pid, [])


@pytest.mark.slow  # 10-40 s (imports, a local cluster, a first fit): a study script as users run it
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_stops_a_study_script(tmp_path):
    """studies/compare_rfa.py (fits on a local cluster, Ctrl-C by the shared handler of flutter.cli) stopped
    by a Ctrl-C once its first fit is stored: exit 130, its one line (beside its progress bar), no worker left,
    the stored fit kept."""
    out = tmp_path / "out"
    proc = _start([HERE.parent / "studies" / "compare_rfa.py", "--quick", "--cases", "section", "--out", out])
    task_dir = out / "tasks_quick" / "tasks"
    try:
        _wait_for(lambda: task_dir.is_dir() and _finished(task_dir), 180, proc)
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    time.sleep(0.2)  # the next fits under way
    done = _finished(task_dir)
    workers = [pid for pid, cmd in _alive(proc.pid).items() if "spawn_main" in cmd]
    elapsed, err = _interrupt(proc, "group")
    assert proc.returncode == 130, err
    assert _lines(err) == ["compare_rfa.py: interrupted"], err
    assert elapsed < 10
    _assert_nothing_left(proc.pid, workers)
    assert len(done) >= 1 and {n: b for n, b in _finished(task_dir).items() if n in done} == done
    assert all(json.loads(b)["task_hash"] for b in done.values())
    assert not list(out.rglob(".*.tmp"))


def test_mismatched_study_is_refused(tmp_path):
    out = tmp_path / "study"
    tasks = {i: dict(x=i) for i in range(4)}
    run_tasks(T.square, tasks, out, scheduler="serial", progress=False)
    with pytest.raises(ValueError, match=r"different study.*function"):
        run_tasks(T.fail_on, {i: dict(x=i, bad=9) for i in range(4)}, out, scheduler="serial", progress=False)
    with pytest.raises(ValueError, match=r"different study.*1 tasks with other parameters \(2\)"):
        run_tasks(T.square, {**tasks, 2: dict(x=2.0)}, out, scheduler="serial", progress=False)
    with pytest.raises(ValueError, match=r"different study.*1 new tasks \(4\)"):
        run_tasks(T.square, {**tasks, 4: dict(x=4)}, out, scheduler="serial", progress=False)
    with pytest.raises(ValueError, match=r"different study.*shared"):
        run_tasks(T.square, tasks, out, shared=dict(sleep=0.0), scheduler="serial", progress=False)
    # the original study is still there and complete
    assert run_tasks(T.square, tasks, out, scheduler="serial", progress=False).computed == []

    foreign = tmp_path / "foreign"
    (foreign / "tasks").mkdir(parents=True)
    (foreign / "tasks" / "x.json").write_text("{}")
    with pytest.raises(ValueError, match="no manifest.json"):
        run_tasks(T.square, tasks, foreign, scheduler="serial", progress=False)
    (foreign / MANIFEST).write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a study manifest"):
        run_tasks(T.square, tasks, foreign, scheduler="serial", progress=False)


@pytest.mark.parametrize("where", ["serial", "dask"])
def test_failing_task_is_reported_and_the_rest_complete(tmp_path, where, request):
    scheduler = "serial" if where == "serial" else request.getfixturevalue("client")
    markers = tmp_path / "markers"
    markers.mkdir()
    tasks = {i: dict(x=i) for i in range(5)}
    shared = dict(bad=3, marker_dir=str(markers))
    with pytest.warns(TaskFailureWarning, match=r"1 of 5 tasks failed.*x = 3 is the bad input"):
        res = run_tasks(T.fail_on, tasks, tmp_path / "s", shared=shared, scheduler=scheduler, progress=False)
    assert not res.ok and list(res.failed) == [3]
    assert {k: res[k] for k in res} == {0: 1, 1: 2, 2: 3, 4: 5}
    failure = res.failed[3]
    assert failure.error_type == "builtins.ValueError" and failure.message == "x = 3 is the bad input"
    assert "in fail_on" in failure.traceback and "raise ValueError" in failure.traceback
    record = json.loads(failure.file.read_text())
    assert record["traceback"] == failure.traceback and record["key"] == 3
    with pytest.raises(KeyError, match="bad input"):
        res[3]
    with pytest.raises(StudyError, match="1 of 5 tasks failed"):
        res.raise_failures()
    # a new run retries the failed task only
    with pytest.warns(TaskFailureWarning):
        again = run_tasks(T.fail_on, tasks, tmp_path / "s", shared=shared, scheduler="serial", progress=False)
    assert sorted(again.reused) == [0, 1, 2, 4] and list(again.failed) == [3]
    assert [T.count_runs(markers, f"x{i}") for i in range(5)] == [1, 1, 1, 2, 1]


def test_retries_and_recovery_of_a_failed_task(tmp_path):
    markers = tmp_path / "markers"
    markers.mkdir()
    res = run_tasks(T.flaky, {"a": dict(x=1)}, tmp_path / "r", shared=dict(marker_dir=str(markers)),
                    scheduler="serial", progress=False, retries=1)
    assert res.ok and res["a"] == -1 and res.records["a"]["attempts"] == 2

    with pytest.warns(TaskFailureWarning, match="transient failure"):
        res = run_tasks(T.flaky, {"b": dict(x=2)}, tmp_path / "f", shared=dict(marker_dir=str(markers)),
                        scheduler="serial", progress=False)
    failed_file = res.failed["b"].file
    assert failed_file.exists()
    res = run_tasks(T.flaky, {"b": dict(x=2)}, tmp_path / "f", shared=dict(marker_dir=str(markers)),
                    scheduler="serial", progress=False)
    assert res.ok and res["b"] == -2 and not failed_file.exists()


def test_unstorable_result_is_a_failure(tmp_path):
    with pytest.warns(TaskFailureWarning, match="cannot be stored"):
        res = run_tasks(T.unstorable, [dict(x=1)], tmp_path, scheduler="serial", progress=False)
    assert res.failed[0].error_type == "ValueError" and "result['value']" in res.failed[0].message
    files = sorted(p.name for p in (tmp_path / "tasks").iterdir())
    assert len(files) == 1 and files[0].endswith(".failed.json"), files


def test_shared_arguments_through_a_scheduler_address(tmp_path, cluster):
    table = np.arange(1000.0)
    tasks = {s: dict(scale=s) for s in (1, 2, 3)}
    res = run_tasks(T.with_table, tasks, tmp_path, shared=dict(table=table), scheduler=cluster.scheduler_address,
                    progress=False)
    assert {k: res[k]["sum"] for k in res} == {s: 499500.0 * s for s in (1, 2, 3)}
    with pytest.raises(ValueError, match="different study"):  # the shared array is part of the fingerprint
        run_tasks(T.with_table, tasks, tmp_path, shared=dict(table=table + 1), scheduler="serial", progress=False)


def test_unreadable_result_is_computed_again(tmp_path, caplog):
    tasks = {i: dict(x=i) for i in range(3)}
    res = run_tasks(T.square, tasks, tmp_path, scheduler="serial", progress=False)
    Path(res.records[1]["file"]).write_text("{ truncated")
    with caplog.at_level(logging.WARNING, logger="flutter.parallel"):
        again = run_tasks(T.square, tasks, tmp_path, scheduler="serial", progress=False)
    assert again.computed == [1] and again[1] == 1 and "cannot read the result" in caplog.text


def test_list_of_tasks_and_tuple_keys(tmp_path):
    res = run_tasks(T.square, [dict(x=2), dict(x=3)], tmp_path / "l", scheduler="serial", progress=False)
    assert dict(res) == {0: 4, 1: 9}
    keys = {("phase", 0, 1.5): dict(x=1.5), ("phase", 1, 1.5): dict(x=2.5)}
    res = run_tasks(T.square, keys, tmp_path / "t", scheduler="serial", progress=False)
    assert dict(res) == {("phase", 0, 1.5): 2.25, ("phase", 1, 1.5): 6.25}
    assert all(Path(r["file"]).name.startswith("phase_") for r in res.records.values())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(func=3), "func must be callable"),
        (dict(tasks={}), "tasks is empty"),
        (dict(tasks="abc"), "tasks must be"),
        (dict(tasks=[dict(x=1), 5]), r"tasks\[1\] must be a dict"),
        (dict(tasks={(): dict(x=1)}), "key"),
        (dict(tasks={1j: dict(x=1)}), "key"),
        (dict(tasks={("a", None, 1.5, object): dict(x=1)}), "key"),
        (dict(tasks={0: dict(x=1, sleep=1)}, shared=dict(sleep=0)), "repeats the shared argument"),
        (dict(retries=-1), "retries must be an integer"),
        (dict(n_workers=0, scheduler=None), "n_workers must be a positive integer"),
        (dict(n_workers=2), "n_workers applies to the local Dask cluster"),
        (dict(scheduler=42), "scheduler must be"),
        (dict(tasks={0: dict(x=(i for i in range(3)))}), "no stable content description"),
    ],
)
def test_bad_arguments(tmp_path, kwargs, match):
    args = dict(func=T.square, tasks={0: dict(x=1)}, out_dir=tmp_path, scheduler="serial", progress=False)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        run_tasks(args.pop("func"), args.pop("tasks"), args.pop("out_dir"), **args)


def test_out_dir_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        run_tasks(T.square, {0: dict(x=1)}, f, scheduler="serial", progress=False)

