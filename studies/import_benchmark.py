"""Cost of reading a Nastran run: a 100-mode, 40-k OP4 (80 complex 100 x 100 QHH matrices: two Mach
numbers) and its bulk data.

Times, in one process and one BLAS thread, the best of ``--repeat`` reads of

- the OP4 formatted with 17 significant digits (``1P,3E23.16``) and with Nastran's default
  DIGITS = 9 (``1P,5E16.9``), and binary (little and big endian);
- the bulk data (MKAERO1 cards for 2 Mach numbers x 40 k, AERO, FLUTTER/FLFACT);
- ``rfa.io.read_nastran_tables`` on the formatted OP4 and the bulk data (both files, the tables built);
- for scale, a plain reader of the same formatted file that converts the values one by one in a
  Python loop (``float()`` per field) -- what the vectorised reader replaces.

Prints a table (seconds, million values per second, ratio to the plain loop) and writes it as
CSV into ``--out``.

    python studies/import_benchmark.py --out bench_out
"""

from __future__ import annotations

import argparse
import csv
import tempfile
import sys
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import rfa

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the studies' shared helpers
from _timing import best_time  # noqa: E402

N_MODES, N_K, MACHS = 100, 40, (0.0, 0.8)


def write_run(folder):
    """The OP4 files and the bulk data of a 100-mode, 2 Mach x 40 k run; returns their paths."""
    rng = np.random.default_rng(0)
    k = np.r_[0.001, np.geomspace(0.005, 10.0, N_K - 1)]
    Q = [1e-3 * (rng.standard_normal((N_MODES, N_MODES)) + 1j * rng.standard_normal((N_MODES, N_MODES)))
         for _ in range(len(MACHS) * N_K)]
    paths = {"text16": folder / "qhh16.op4", "text9": folder / "qhh9.op4", "binary": folder / "qhh.bin.op4",
             "binary_big": folder / "qhh.big.op4", "bdf": folder / "run.bdf"}
    rfa.io.write_op4(paths["text16"], {"QHH": Q}, digits=16)
    rfa.io.write_op4(paths["text9"], {"QHH": Q}, digits=9)
    rfa.io.write_op4(paths["binary"], {"QHH": Q}, binary=True)
    rfa.io.write_op4(paths["binary_big"], {"QHH": Q}, binary=True, byteorder="big")
    cards = ["SOL 145", "CEND", "BEGIN BULK", "AERO,,,1.8288,1.225"]
    for mach in MACHS:
        for n in range(0, N_K, 8):
            cards += [f"MKAERO1,{mach!r}", "," + ",".join(f"{x:.6g}" for x in k[n:n + 8])]
    cards += ["FLUTTER,1,PK,1,2,3", "FLFACT,1,1.", "FLFACT,2,0.", "FLFACT,3,50.,THRU,300.,51", "ENDDATA"]
    paths["bdf"].write_text("\n".join(cards) + "\n")
    return paths, Q


def plain_loop_read(path):
    """Formatted OP4 values parsed one by one (float() per 23-character field), dense columns only."""
    mats, A = [], None
    with open(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        ncol, nrow = int(lines[i][0:8]), int(lines[i][8:16])
        A = np.zeros((abs(nrow), ncol), dtype=complex)
        i += 1
        while True:
            icol, irow, nw = int(lines[i][0:8]), int(lines[i][8:16]), int(lines[i][16:24])
            i += 1
            nlines = -(-nw // 3)
            vals = [float(line[j:j + 23]) for line in lines[i:i + nlines] for j in range(0, len(line), 23)]
            i += nlines
            if icol > ncol:
                break
            A[irow - 1:irow - 1 + nw // 2, icol - 1] = np.array(vals[0::2]) + 1j * np.array(vals[1::2])
        mats.append(A)
    return mats


def run(repeat=3):
    rows = []
    with tempfile.TemporaryDirectory() as tmp, threadpool_limits(limits=1):
        paths, Q = write_run(Path(tmp))
        n_values = 2 * sum(q.size for q in Q)
        got = rfa.io.read_op4(paths["text16"])["QHH"]
        assert all(np.array_equal(a, b) for a, b in zip(got, Q)), "formatted OP4 round trip is not exact"
        assert all(np.array_equal(a, b) for a, b in zip(rfa.io.read_op4(paths["binary_big"])["QHH"], Q))
        assert all(np.array_equal(a, b) for a, b in zip(plain_loop_read(paths["text16"]), Q))
        tables = rfa.io.read_nastran_tables(paths["text16"], paths["bdf"])
        assert [t.n_k for t in tables.values()] == [N_K] * len(MACHS)
        baseline = best_time(lambda: plain_loop_read(paths["text16"]), repeat).wall
        cases = [
            ("OP4 formatted 1P,3E23.16, plain Python loop", lambda: plain_loop_read(paths["text16"]), paths["text16"]),
            ("OP4 formatted 1P,3E23.16", lambda: rfa.io.read_op4(paths["text16"]), paths["text16"]),
            ("OP4 formatted 1P,5E16.9", lambda: rfa.io.read_op4(paths["text9"]), paths["text9"]),
            ("OP4 binary, little endian", lambda: rfa.io.read_op4(paths["binary"]), paths["binary"]),
            ("OP4 binary, big endian", lambda: rfa.io.read_op4(paths["binary_big"]), paths["binary_big"]),
            ("bulk data (MKAERO1 x 10, AERO, FLUTTER)", lambda: rfa.io.read_bdf(paths["bdf"]).mach_k(), paths["bdf"]),
            ("read_nastran_tables (formatted OP4 + bulk data)",
             lambda: rfa.io.read_nastran_tables(paths["text16"], paths["bdf"]), paths["text16"]),
        ]
        for name, fn, path in cases:
            seconds = baseline if "plain" in name else best_time(fn, repeat).wall
            values = 0 if name.startswith("bulk") else n_values
            rows.append(dict(what=name, megabytes=path.stat().st_size / 1e6, seconds=seconds,
                             mvalues_per_s=values / seconds / 1e6 if values else float("nan"),
                             ratio_to_plain_loop=seconds / baseline))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="import_benchmark_out", help="folder for the CSV table")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    rows = run(args.repeat)
    print(f"{N_MODES} modes, {len(MACHS)} Mach x {N_K} k = {len(MACHS) * N_K} complex QHH matrices "
          f"({2 * len(MACHS) * N_K * N_MODES**2 / 1e6:.1f} million values); best of {args.repeat}, one thread")
    print(f"{'what':<50s}{'MB':>8s}{'seconds':>10s}{'Mvalues/s':>11s}{'vs loop':>9s}")
    for r in rows:
        print(f"{r['what']:<50s}{r['megabytes']:8.1f}{r['seconds']:10.3f}{r['mvalues_per_s']:11.2f}"
              f"{r['ratio_to_plain_loop']:9.3f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "import_benchmark.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"table written to {out / 'import_benchmark.csv'}")


if __name__ == "__main__":
    main()
