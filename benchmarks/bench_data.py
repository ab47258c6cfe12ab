"""Reading a text IMU record (issue 22): a 69 MB CSV of 10^6 rows, a time column and six channels, with a
header row, into float64.

Equal work on every side: the same file, every one of its seven columns parsed and checked, float64 out.

* ``read_imu_csv`` — ``fogbook.data.read_imu_csv`` (the whole table in memory, parsed by
  ``fogbook._textread``: pandas' C reader when pandas is installed, as here, else ``np.loadtxt``), against
  ``np.loadtxt`` and pandas' C reader (``pd.read_csv(...).to_numpy()``) as PEERS; ``..._numpy_engine`` the
  same with ``_textread.ENGINE = "numpy"``, what a core install without pandas runs;
* ``text_to_columns`` — the streaming reader ``fogbook analyse`` uses (memory: one block of a few MB, the
  table written to a raw float64 file), against ``np.loadtxt`` (which holds the whole file);
* ``line_by_line`` — the line-by-line reader a malformed file falls back to (what every file went through
  before issue 22), against ``np.loadtxt``.

``python benchmarks/run.py --only data`` times them with the rest (wall time). Run this file directly for the
figures the README quotes: each workload ``--runs`` times (default 5), round-robin, median wall and CPU time
of this process, written to ``benchmarks/results/data.json``.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

N_ROWS = 1_000_000
FS = 100.0
_CACHE: dict[str, Path] = {}


def _dir() -> Path:
    if "dir" not in _CACHE:
        _CACHE["dir"] = Path(tempfile.mkdtemp(prefix="fogbook-bench-data-"))
    return _CACHE["dir"]


def _csv() -> Path:
    """The record: t (s, 2 decimals), 3 gyros (deg/s) and 3 accelerometers (g), 6 decimals; 69 MB."""
    path = _dir() / "imu_1e6x7.csv"
    if not path.exists():
        rng = np.random.default_rng(0)
        t = np.arange(N_ROWS) / FS
        x = rng.standard_normal((N_ROWS, 6)) * np.array([1e-3] * 3 + [1e-2] * 3) + np.array([0, 0, 0, 0, 0, 9.8])
        with open(path, "w", encoding="utf-8") as fh:
            fh.write("t,gx,gy,gz,ax,ay,az\n")
            np.savetxt(fh, np.column_stack([t, x]), fmt=["%.2f"] + ["%.6f"] * 6, delimiter=",")
    return path


def SETUP() -> None:
    _csv()


def _engine(name: str):
    from fogbook import _textread

    _textread.ENGINE = name


def read_imu_csv(engine: str = "auto") -> None:
    from fogbook.data import read_imu_csv as read

    _engine(engine)
    read(_csv(), fs=FS)
    _engine("auto")


def text_to_columns(engine: str = "auto") -> None:
    from fogbook.data import text_to_columns as stream

    _engine(engine)
    stream(_csv(), _dir() / "columns.f64", delimiter=",")
    _engine("auto")


def line_by_line() -> None:
    """fogbook.data's line-by-line reader over the whole file (private helpers: the path of a malformed file)."""
    from fogbook import data

    blocks = data._iter_blocks(_csv(), ",", 1 << 16)
    names, delim, _ = next(blocks)
    np.concatenate([data._parse_rows(lines, linenos, len(names), delim, "bench") for linenos, lines in blocks])


def _loadtxt() -> None:
    np.loadtxt(_csv(), delimiter=",", skiprows=1, dtype=np.float64)


def _pandas() -> None:
    import pandas as pd

    pd.read_csv(_csv(), dtype=np.float64).to_numpy(dtype=np.float64)


BENCHMARKS = {"read_imu_csv": read_imu_csv, "read_imu_csv_vs_pandas": read_imu_csv,
              "read_imu_csv_numpy_engine": lambda: read_imu_csv("numpy"),
              "text_to_columns": text_to_columns, "text_to_columns_numpy_engine": lambda: text_to_columns("numpy"),
              "line_by_line": line_by_line}
PEERS = {"read_imu_csv": _loadtxt, "read_imu_csv_vs_pandas": _pandas, "read_imu_csv_numpy_engine": _loadtxt,
         "text_to_columns": _loadtxt, "text_to_columns_numpy_engine": _loadtxt, "line_by_line": _loadtxt}


def main(argv: list[str] | None = None) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))      # this checkout's fogbook
    from _results import machine, summary, write

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args(argv)
    path = _csv()
    workloads = {"fogbook read_imu_csv, numpy engine": lambda: read_imu_csv("numpy"),
                 "fogbook text_to_columns (streaming), numpy engine": lambda: text_to_columns("numpy"),
                 "fogbook line-by-line reader": line_by_line, "np.loadtxt": _loadtxt}
    try:
        import pandas  # noqa: F401
        workloads |= {"fogbook read_imu_csv, pandas engine": lambda: read_imu_csv("pandas"),
                      "fogbook text_to_columns (streaming), pandas engine": lambda: text_to_columns("pandas"),
                      "pandas read_csv (C engine)": _pandas}
    except ImportError:
        pass
    before = machine()
    walls = {n: [] for n in workloads}
    cpus = {n: [] for n in workloads}
    for f in workloads.values():           # warm-up: imports, the file in the page cache
        f()
    for _ in range(args.runs):
        for name, f in workloads.items():
            c0, t0 = time.process_time(), time.perf_counter()
            f()
            walls[name].append(time.perf_counter() - t0)
            cpus[name].append(time.process_time() - c0)
    ref = sorted(cpus["np.loadtxt"])[len(cpus["np.loadtxt"]) // 2]
    results = {"file": {"rows": N_ROWS, "columns": 7, "megabytes": round(path.stat().st_size / 1e6, 1)}}
    for n in workloads:
        cpu = summary(cpus[n])
        results[n] = {"wall": summary(walls[n]), "cpu": cpu, "cpu_vs_np_loadtxt": round(cpu["median_s"] / ref, 2)}
        print(f"{n:52s} wall {results[n]['wall']['median_s']:6.2f} s   cpu {cpu['median_s']:6.2f} s   "
              f"cpu / np.loadtxt {results[n]['cpu_vs_np_loadtxt']:.2f}")
    out = write("data", "reading a 69 MB CSV (1e6 rows x 7 columns) into float64: same file, all columns",
                results, before)
    print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
