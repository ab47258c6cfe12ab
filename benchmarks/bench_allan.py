"""Speed of fogbook.allan against allantools (Book §1.2): 1e7 samples (about 2.8 h of 1 kHz data),
the noise fit on the real record, and (``--long``) a 24 h, 1 kHz, three-axis record end to end.

BENCHMARKS and PEERS share keys, so ``python benchmarks/run.py --only allan`` prints the
speed ratio. Run this file directly for a quick comparison (best of 3). Both sides are
single-threaded (fogbook keeps each BLAS dot call below OpenBLAS's threading threshold:
a threaded dot stalled whenever the other core was busy), but memory-bound work still slows
down when another process shares the machine: compare ratios of paired runs, not single times.

``python benchmarks/bench_allan.py --long [--dir DIR]`` writes a 24 h x 1 kHz x 3-axis
record (8.64e7 samples per axis, 2.1 GB .npy) and measures, each in a fresh process so that
peak memory (VmHWM of the worker) is that of the run alone: ``fogbook analyse`` on the .npy (time per
axis, peak memory; targets <= 10 s per axis and <= 1.5 GB), allantools' oadev on one axis
of the same data (octave taus), and ``fogbook analyse`` on a 1 h CSV of the same data (the
CSV rate in rows per second gives the 24 h time by proportion; a 3.5 GB text file is not written).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

N = 10_000_000
FS = 1000.0
_DATA: dict[str, np.ndarray] = {}


def _data() -> np.ndarray:
    if "x" not in _DATA:
        _DATA["x"] = 1e-5 + np.random.default_rng(0).standard_normal(N) * 1e-4
    return _DATA["x"]


def SETUP() -> None:
    """Build the 1e7-sample record once (80 MB)."""
    _data()


def oadev_octave_1e7() -> None:
    from fogbook.allan import allan_deviation

    allan_deviation(_data(), FS, taus="octave")


def oadev_decade_1e7() -> None:
    from fogbook.allan import allan_deviation

    allan_deviation(_data(), FS, taus="decade")


def adev_octave_1e7() -> None:
    from fogbook.allan import allan_deviation

    allan_deviation(_data(), FS, taus="octave", overlapping=False)


def _peer_oadev(taus) -> None:
    import allantools

    allantools.oadev(_data(), rate=FS, data_type="freq", taus=taus)


def _peer_adev() -> None:
    import allantools

    allantools.adev(_data(), rate=FS, data_type="freq", taus="octave")


def fit_real_record_three_gyros() -> None:
    """The noise fit (term and tau-range selection) on the PSINS record's three gyros."""
    import warnings

    from fogbook.allan import FitWarning, allan_deviation, fit_noise_terms
    from fogbook.data import find_psins_file, read_psins_imu

    if "imu" not in _DATA:
        _DATA["imu"] = read_psins_imu(find_psins_file())
    imu = _DATA["imu"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        for res in allan_deviation(imu.rates, imu.fs, unit="rad/s"):
            fit_noise_terms(res)


BENCHMARKS = {
    "oadev_octave_1e7": oadev_octave_1e7,
    "oadev_decade_1e7": oadev_decade_1e7,
    "adev_octave_1e7": adev_octave_1e7,
    "fit_real_record_three_gyros": fit_real_record_three_gyros,
}
PEERS = {
    "oadev_octave_1e7": lambda: _peer_oadev("octave"),
    "oadev_decade_1e7": lambda: _peer_oadev("decade"),
    "adev_octave_1e7": _peer_adev,
}


def _best(fn, reps: int = 3) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


LONG_N = 86_400_000  # 24 h at 1 kHz
LONG_FS = 1000.0

#: peak memory of the worker process itself: VmHWM (reset by exec), not ru_maxrss, which a child
#: started by fork + exec inherits from its parent (here: the parent that wrote a 2 GB memory map)
_PEAK = """
def peak_memory():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return f"peak memory (VmHWM) {int(line.split()[1]) / 1024 ** 2:.2f} GB"
    import resource
    return f"peak memory (ru_maxrss) {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2:.2f} GB"
"""

_AXIS_WORKER = _PEAK + """
import sys, time
from fogbook.allan import analyse_axis
from fogbook.data import open_npy
cf = open_npy(sys.argv[1])
for i in range(cf.n_cols):
    t = time.perf_counter()
    col = cf.column(i)
    t_read = time.perf_counter() - t
    a = analyse_axis(f"col{i}", col, 1000.0, "deg/h", overwrite=True)
    del col
    print(f"axis {i}: {time.perf_counter() - t:.2f} s (read {t_read:.2f} s), {a.allan.taus.size} taus, "
          f"N = {a.fit['N'].value_datasheet:.4g} deg/sqrt(h)", flush=True)
print(peak_memory())
"""

_PEER_WORKER = _PEAK + """
import sys, time
import numpy as np, allantools
from fogbook.data import open_npy
col = open_npy(sys.argv[1]).column(0)
t = time.perf_counter()
allantools.oadev(col, rate=1000.0, data_type="freq", taus="octave")
print(f"allantools oadev, one axis: {time.perf_counter() - t:.2f} s")
print(peak_memory())
"""


_CLI_WORKER = _PEAK + """
import sys
from fogbook.book.cli import main
status = main(sys.argv[1:])
print(f"exit {status}, {peak_memory()}")
"""


def write_long_record(path: Path, n: int = LONG_N, block: int = 1 << 22) -> None:
    """(n, 3) float64 .npy of white rate noise plus a slow random walk (deg/h), written block by block."""
    rng = np.random.default_rng(0)
    out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n, 3))
    walk = np.zeros(3)
    for start in range(0, n, block):
        stop = min(start + block, n)
        steps = rng.standard_normal((stop - start, 3)) * 1e-4
        rw = walk + np.cumsum(steps, axis=0)
        walk = rw[-1]
        out[start:stop] = rng.standard_normal((stop - start, 3)) * 5.0 + rw
    out.flush()
    del out


def _timed_process(args: list[str]) -> tuple[float, str]:
    t = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        return time.perf_counter() - t, f"FAILED ({done.returncode}): {done.stderr.strip()[-400:]}"
    return time.perf_counter() - t, done.stdout.strip()


def long_record(folder: Path) -> None:
    """The 24 h x 1 kHz x 3-axis measurements described in the module docstring."""
    npy = folder / "long_24h_1khz.npy"
    if not npy.exists():
        t = time.perf_counter()
        write_long_record(npy)
        print(f"wrote {npy} ({npy.stat().st_size / 1e9:.2f} GB) in {time.perf_counter() - t:.0f} s")
    wall, out = _timed_process([sys.executable, "-c", _AXIS_WORKER, str(npy)])
    print(f"fogbook, .npy, per axis (fresh process, {wall:.1f} s in all):\n{out}")
    wall, out = _timed_process([sys.executable, "-c", _CLI_WORKER, "analyse", str(npy), "--fs", "1000",
                                "--units", "deg/h", "--out", str(folder / "long_out"), "--quiet"])
    print(f"fogbook analyse (CLI, .npy, 3 axes, figures): {wall:.1f} s; {out.splitlines()[-1]}")
    wall, out = _timed_process([sys.executable, "-c", _PEER_WORKER, str(npy)])
    print(f"allantools (fresh process, {wall:.1f} s with the read):\n{out}")
    csv = folder / "long_1h_1khz.csv"
    rows = 3_600_000
    if not csv.exists():
        data = np.load(npy, mmap_mode="r")
        with open(csv, "w") as fh:
            fh.write("gx,gy,gz\n")
            for start in range(0, rows, 1 << 18):
                np.savetxt(fh, data[start: min(start + (1 << 18), rows)], delimiter=",", fmt="%.9g")
    wall, out = _timed_process([sys.executable, "-c", _CLI_WORKER, "analyse", str(csv), "--fs", "1000",
                                "--units", "deg/h", "--out", str(folder / "csv_out"), "--quiet", "--no-figures"])
    print(f"fogbook analyse, 1 h CSV ({rows} rows x 3): {wall:.1f} s ({out.splitlines()[-1]}) -> 24 h by "
          f"proportion about {wall * LONG_N / rows / 60:.0f} min")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--long", action="store_true", help="the 24 h x 1 kHz x 3-axis record (2.1 GB on disk)")
    parser.add_argument("--dir", type=Path, default=None, help="folder for the long record (default: a temp dir)")
    opts = parser.parse_args()
    if opts.long:
        if opts.dir is None:
            with tempfile.TemporaryDirectory() as tmp:
                long_record(Path(tmp))
        else:
            opts.dir.mkdir(parents=True, exist_ok=True)
            long_record(opts.dir)
        sys.exit(0)
    _data()
    oadev_octave_1e7()  # warm imports
    for name, fn in BENCHMARKS.items():
        ours = _best(fn)
        if name not in PEERS:
            print(f"{name:28s} fogbook {ours:7.3f} s")
            continue
        peer = _best(PEERS[name])
        print(f"{name:28s} fogbook {ours:7.3f} s   allantools {peer:7.3f} s   ratio {peer / ours:5.1f}x")
