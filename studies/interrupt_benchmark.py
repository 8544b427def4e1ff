"""Ctrl-C in a parallel study: time from SIGINT to the end of the process, what it prints, what it leaves.

Each run starts a study in a session of its own, waits for a moment of it, and sends SIGINT
either to the whole process group (what a terminal's Ctrl-C does: the study and its worker
processes) or to the study process alone. It records

- the wall time from the signal to the study's ``interrupted`` line on stderr and to the end of
  the study process (the target is 2 s),
- its exit status (130 expected) and the lines it printed on stderr but its progress bar (one
  expected),
- the processes of its session still alive when it has ended (``left``: none; Python's resource
  tracker, ending by itself just after, is not counted) and 2 s later (``later``: none),
- the hidden temporary files left (none),

and then whether the results stored before the signal are kept: a second run of a Dask study
must reuse them and compute only the rest; an interrupted ``flutter study`` must leave the
previous report folder as it was.

Scenarios (``--scenario``):

``tasks``
    a study of short sleeping tasks (this file's ``nap``) on a local Dask cluster of 2 workers,
    signalled while tasks run, or 0.3 s into the start of the cluster (``startup``);
``compare_rfa``
    ``studies/compare_rfa.py --quick --cases section``: CasADi, cvxpy and scipy fits in the Dask
    workers, signalled once the first fit is stored;
``serial``
    the ``tasks`` study with ``scheduler="serial"`` (in-process), for comparison;
``flutter_study``
    ``flutter study compressor --jobs 2`` (two forked processes, not Dask), signalled 1 s after
    its temporary report folder has its first file.

    python studies/interrupt_benchmark.py [--runs 3] [--scenario tasks compare_rfa serial flutter_study]

Linux only (``ps --sid``). The machine is shared: the load average is printed with each row.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENARIOS = ("tasks", "compare_rfa", "serial", "flutter_study")


def nap(x, sleep):
    """A task of the ``tasks`` study: sleep, return x**2."""
    time.sleep(sleep)
    return x * x


def _child(out, n_tasks, sleep, scheduler):
    sys.path.insert(0, str(HERE))
    import interrupt_benchmark  # the importable module, not __main__, so the workers can load ``nap``

    from flutter.parallel import run_tasks

    scheduler = None if scheduler == "local" else scheduler
    res = run_tasks(interrupt_benchmark.nap, {f"t{i:02d}": dict(x=i) for i in range(n_tasks)}, out,
                    shared=dict(sleep=sleep), scheduler=scheduler, n_workers=2 if scheduler is None else None,
                    progress=False)
    print(f"computed {len(res.computed)}, reused {len(res.reused)}")
    return 0


# ---------------------------------------------------------------------------- the parent side
def _session(sid):
    """Command lines of the live processes of session ``sid``.

    Not counted: zombies, and processes without a command line (``ps`` shows ``[name]``: exiting,
    their memory released; e.g. Python's resource tracker ending once the study is gone).
    """
    ps = subprocess.run(["ps", "--sid", str(sid), "-o", "stat=,args="], capture_output=True, text=True)
    rows = [line.strip().split(None, 1) for line in ps.stdout.splitlines() if line.strip()]
    return [row[1] for row in rows if len(row) == 2 and not row[0].startswith("Z")
            and not (row[1].startswith("[") and row[1].endswith("]"))]


def _stored(folder):
    """{name: bytes} of the finished results of a Dask study's task folder."""
    if not folder.is_dir():
        return {}
    return {p.name: p.read_bytes() for p in folder.glob("*.json") if not p.name.endswith(".failed.json")}


def _report(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()} if folder.is_dir() else {}


class _Scenario:
    """Command, moment to signal, and the check of what was kept, of one scenario."""

    def __init__(self, name, tmp):
        self.name, self.tmp = name, tmp
        if name == "compare_rfa":
            self.cmd = [sys.executable, str(HERE / "compare_rfa.py"), "--quick", "--cases", "section",
                        "--out", str(tmp / "out")]
            self.tasks = tmp / "out" / "tasks_quick" / "tasks"
        elif name == "flutter_study":
            old = tmp / "report"
            old.mkdir()
            (old / "report.md").write_text("previous report\n")
            (old / "results.json").write_text("[]\n")
            self.cmd = [sys.executable, "-m", "flutter.cli", "--quiet", "study", "compressor", "--out", str(old),
                        "--jobs", "2"]
            self.tasks = None
        else:
            scheduler = "serial" if name == "serial" else "local"
            self.cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(tmp / "study"), "24", "0.5",
                        scheduler]
            self.tasks = tmp / "study" / "tasks"
        self.before = None

    def ready(self, moment, sid):
        if moment == "startup":  # the resource tracker starts just before the cluster spawns its workers
            return any("resource_tracker" in c for c in _session(sid))
        if self.tasks is None:
            return any(p.name.startswith(".report.partial") and any(p.iterdir()) for p in self.tmp.iterdir())
        return len(_stored(self.tasks)) >= 1

    def snapshot(self):
        self.before = _stored(self.tasks) if self.tasks is not None else _report(self.tmp / "report")
        return len(self.before)

    def kept(self, env, timeout):
        """'yes' when what was stored before the signal is intact (and, for a Dask study, reused by a new run)."""
        if self.tasks is None:
            intact = _report(self.tmp / "report") == self.before
            stray = [p.name for p in self.tmp.iterdir() if p.name != "report"]
            return "yes" if intact and not stray else f"no {stray}"
        stored = _stored(self.tasks)
        if any(stored.get(name) != data for name, data in self.before.items()):
            return "changed"
        again = subprocess.run(self.cmd, capture_output=True, text=True, env=env, timeout=timeout)
        if again.returncode != 0:
            return f"rerun exit {again.returncode}"
        line = next((ln for ln in again.stdout.splitlines() if "reused" in ln), "")
        ok = f"reused {len(stored)}" in line
        return "yes" if ok else f"no: {line!r}"


def one_run(name, moment, to, timeout=300):
    """Start, wait for ``moment``, signal, measure; then check what was kept. Returns a dict."""
    tmp = Path(tempfile.mkdtemp(prefix="interrupt_benchmark-"))
    scenario = _Scenario(name, tmp)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    try:
        proc = subprocess.Popen(scenario.cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=tmp,
                                start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        chunks = []  # (time, bytes) of stderr as it comes
        reader = threading.Thread(target=lambda: chunks.extend((time.monotonic(), b) for b in iter(
            lambda: proc.stderr.read1(65536), b"")), daemon=True)
        reader.start()
        t0 = time.monotonic()
        while not scenario.ready(moment, proc.pid):
            if proc.poll() is not None or time.monotonic() - t0 > timeout:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                reader.join(5)
                tail = b"".join(b for _, b in chunks).decode(errors="replace")[-300:]
                return dict(error=f"the study ended or hung before the signal: {tail!r}")
            time.sleep(0.02)
        time.sleep({"startup": 0.3, "running": 1.0 if name == "flutter_study" else 0.0}[moment])
        load = os.getloadavg()[0]
        stored = scenario.snapshot()
        t_signal = time.monotonic()
        if to == "group":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        while proc.poll() is None and time.monotonic() - t_signal < 60:
            time.sleep(0.005)
        elapsed = time.monotonic() - t_signal
        left_at_exit = [c for c in _session(proc.pid) if "resource_tracker" not in c]
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        reader.join(5)
        time.sleep(2)
        left_later = _session(proc.pid)
        said = next((t - t_signal for t, b in chunks if t >= t_signal and b"interrupted" in b), float("nan"))
        text = b"".join(b for _, b in chunks).decode(errors="replace")
        lines = [ln for ln in text.split("\n") if ln and "\r" not in ln]  # a progress bar redraws after \r
        partial = [str(p.relative_to(tmp)) for p in tmp.rglob(".*.tmp")]
        kept = scenario.kept(env, timeout)
        return dict(elapsed=elapsed, said=said, code=proc.returncode, lines=lines, left=left_at_exit,
                    left_later=left_later,
                    partial=partial, stored=stored, load=load, kept=kept)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of each case (default: 3)")
    parser.add_argument("--scenario", nargs="+", default=list(SCENARIOS), choices=SCENARIOS,
                        help="scenarios (default: all)")
    parser.add_argument("--child", nargs=4, metavar=("OUT", "N", "SLEEP", "SCHEDULER"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        out, n, sleep, scheduler = args.child
        return _child(out, int(n), float(sleep), scheduler)
    if not sys.platform.startswith("linux"):
        parser.error("Linux only (ps --sid)")

    cases = []
    for name in args.scenario:
        moments = ["running", "startup"] if name == "tasks" else ["running"]
        tos = ["group"] if name == "serial" else ["group", "parent"]
        cases += [(name, m, t) for m in moments for t in tos]
    print(f"{os.cpu_count()} CPUs; {args.runs} runs per case; times from SIGINT (s): 'line' to the 'interrupted' "
          "line (median), 'end' to the end of the study process (median, max); 'kept': the results stored "
          "before the signal intact (and reused by a new run); load: 1-min load average at the signals\n")
    print(f"{'scenario':13s} {'moment':8s} {'SIGINT to':9s} {'line':>5s} {'end':>5s} {'max':>5s} {'exit':>5s} "
          f"{'lines':>5s} {'left':>4s} {'later':>5s} {'tmp':>3s} {'stored':>6s} {'kept':>5s} {'load':>9s}")
    for name, moment, to in cases:
        runs = [one_run(name, moment, to) for _ in range(args.runs)]
        for r in runs:
            if "error" in r:
                print(f"  {name} {moment} {to}: {r['error']}")
        runs = [r for r in runs if "error" not in r]
        if not runs:
            continue
        times = [r["elapsed"] for r in runs]
        codes = "/".join(map(str, sorted({r["code"] for r in runs})))
        nlines = "/".join(map(str, sorted({len(r["lines"]) for r in runs})))
        kept = sum(r["kept"] == "yes" for r in runs)
        loads = [r["load"] for r in runs]
        stored = "/".join(map(str, sorted({r["stored"] for r in runs})))
        print(f"{name:13s} {moment:8s} {to:9s} {statistics.median(r['said'] for r in runs):5.2f} "
              f"{statistics.median(times):5.2f} {max(times):5.2f} {codes:>5s} {nlines:>5s} "
              f"{max(len(r['left']) for r in runs):4d} {max(len(r['left_later']) for r in runs):5d} "
              f"{sum(len(r['partial']) for r in runs):3d} {stored:>6s} "
              f"{kept:>2d}/{len(runs):<2d} {min(loads):4.1f}-{max(loads):<4.1f}")
        for r in runs:
            if len(r["lines"]) != 1 or r["code"] != 130 or r["left"] or r["left_later"] or r["partial"] \
                    or r["kept"] != "yes":
                print(f"    stderr {r['lines'][-6:]}; left {r['left']}, later {r['left_later']}; tmp {r['partial']}; "
                      f"kept {r['kept']}")
    return 0


if __name__ == "__main__":
    from flutter.cli import run_interruptible  # Ctrl-C: one line, exit status 130

    sys.exit(run_interruptible("interrupt_benchmark.py", main))
