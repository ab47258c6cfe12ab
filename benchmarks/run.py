"""Time fogbook's named workloads and compare them with peer libraries; write the figures to a results file.

Usage::

    python benchmarks/run.py                 # every benchmarks/bench_*.py
    python benchmarks/run.py --only allan    # workloads whose module or name contains "allan"
    python benchmarks/run.py --repeat 7 --json timings.json

A benchmark module ``benchmarks/bench_<topic>.py`` defines

* ``BENCHMARKS = {name: callable}``: fogbook workloads, each called with no argument;
* optionally ``PEERS = {name: callable}``: the same workload done by a peer library,
  under the same name (import the peer inside the callable, so a missing peer only
  skips its column);
* optionally ``SETUP()``: called once before the module's workloads (build data);
* optionally ``DESCRIPTIONS = {name: text}``: what a timed call does (cycles, outputs), copied into
  the results file next to its figures;
* optionally ``FIXED_NUMBER = {name: n}``: call that workload exactly ``n`` times per repeat, after one
  warm-up call, instead of growing the loop count (for calls that must not repeat, such as a slider
  move to a value never drawn before).

Each callable gets one warm-up call, then ``--repeat`` timed repeats; a repeat calls
it ``number`` times in a row, with ``number`` grown (1, 2, 5, 10, ...) until a repeat
lasts at least ``--min-time`` seconds, so fast workloads are not dominated by timer
resolution. A workload with a peer is timed in alternation with it (fogbook, peer,
fogbook, peer, ...), and its ratio is the median of the per-pair ratios, so that a machine
whose speed drifts (other work on it) moves both sides of a pair alike. The table shows the
median time per call and the ratio fogbook / peer (below 1: fogbook is faster).

Every run writes ``benchmarks/results/<topic>.json`` for each module it timed (``<topic>.runner.json``
when a benchmark that times whole processes keeps its own ``<topic>.json`` there; ``--results DIR``
elsewhere, ``--no-results`` not at all): per workload the date, the machine (CPU, cores, load,
Python, numpy and peer versions), repeats, loop count, every repeat's time, the medians and the
paired ratios. Workloads not run this time keep their earlier entries (each carries its own
date). Speed figures quoted in the documentation cite these files rather than being typed.
This is not part of the test suite.
"""
from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
#: distributions whose versions are recorded with the machine (those installed)
_VERSIONS = ("numpy", "scipy", "pandas", "numba", "python-ins", "allantools", "statsmodels", "matplotlib")


@dataclass
class Timing:
    """Median seconds per call (None when skipped or failed) and why it is missing."""

    median: float | None
    number: int = 0
    repeats: int = 0
    problem: str = ""
    samples: list = field(default_factory=list)
    cpu_samples: list = field(default_factory=list)   # process CPU seconds per call, same repeats

    @property
    def cpu_median(self) -> float | None:
        return statistics.median(self.cpu_samples) if self.cpu_samples else None


@dataclass
class Row:
    module: str
    name: str
    ours: Timing
    peer: Timing | None
    pair_ratios: list = field(default_factory=list)
    cpu_pair_ratios: list = field(default_factory=list)
    description: str = ""

    @property
    def ratio(self) -> float | None:
        """fogbook / peer: the median of the per-pair ratios when the two were timed in alternation."""
        if self.pair_ratios:
            return statistics.median(self.pair_ratios)
        if self.peer is None or self.ours.median is None or not self.peer.median:
            return None
        return self.ours.median / self.peer.median


def use_source_checkout(root: Path = HERE.parent) -> None:
    """Import ``fogbook`` from the checkout next to this runner (first on ``sys.path``), so that
    ``python benchmarks/run.py`` times this tree's code even where fogbook is not installed."""
    if (root / "fogbook" / "__init__.py").is_file() and str(root) not in sys.path:
        sys.path.insert(0, str(root))


def discover(folder: Path = HERE) -> list[Path]:
    """The benchmark modules ``bench_*.py`` in ``folder``, sorted."""
    return sorted(folder.glob("bench_*.py"))


def load(path: Path):
    """Import a benchmark module from its file."""
    spec = importlib.util.spec_from_file_location(f"fogbook_bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _next_number(n: int) -> int:
    """1, 2, 5, 10, 20, 50, ...: the next loop count."""
    return n * 5 // 2 if str(n)[0] == "2" else n * 2


_CPU: list = []     # process CPU seconds per call of the last _loop


def _loop(func: Callable[[], object], number: int) -> float:
    """Seconds per call of ``number`` calls in a row (wall clock; the process CPU time goes to _CPU)."""
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(number):
        func()
    t1, c1 = time.perf_counter(), time.process_time()
    _CPU[:] = [(c1 - c0) / number]
    return (t1 - t0) / number


def _calibrate(func: Callable[[], object], min_time: float) -> tuple[int, float]:
    """Warm-up call, then the loop count whose repeat lasts at least ``min_time``, and that repeat's time."""
    func()  # warm-up: imports, caches, first-call allocation, JIT compilation of a peer
    number = 1
    while True:
        per_call = _loop(func, number)
        if per_call * number >= min_time or number >= 10**6:
            return number, per_call
        number = _next_number(number)


def _failed(exc: Exception) -> Timing:
    if isinstance(exc, ImportError):
        return Timing(None, problem=f"not installed ({exc.name or exc})")
    return Timing(None, problem=f"error: {type(exc).__name__}: {exc}")


def time_callable(func: Callable[[], object], repeat: int, min_time: float, number: int | None = None) -> Timing:
    """Median seconds per call of ``func`` over ``repeat`` repeats after one warm-up call (``number``
    calls per repeat when given, else the loop count that makes a repeat last ``min_time``)."""
    try:
        if number is None:
            number, first = _calibrate(func, min_time)
            samples, cpu = [first], list(_CPU)
        else:
            func()
            samples, cpu = [], []
        while len(samples) < repeat:
            samples.append(_loop(func, number))
            cpu += _CPU
    except Exception as exc:  # report and go on with the other workloads
        return _failed(exc)
    return Timing(statistics.median(samples), number=number, repeats=len(samples), samples=samples,
                  cpu_samples=cpu)


def time_pair(ours: Callable[[], object], peer: Callable[[], object], repeat: int,
              min_time: float) -> tuple[Timing, Timing, list, list]:
    """fogbook and the peer timed in alternation (ours, peer, ours, peer, ...): both timings and the
    per-pair ratios ours / peer of wall-clock and of process CPU time. A peer that cannot run leaves
    ours timed alone."""
    try:
        n_ours, _ = _calibrate(ours, min_time)
    except Exception as exc:
        return _failed(exc), time_callable(peer, repeat, min_time), [], []
    try:
        n_peer, _ = _calibrate(peer, min_time)
    except Exception as exc:
        return time_callable(ours, repeat, min_time), _failed(exc), [], []
    a, b, ca, cb = [], [], [], []
    try:
        for _ in range(repeat):
            a.append(_loop(ours, n_ours))
            ca += _CPU
            b.append(_loop(peer, n_peer))
            cb += _CPU
    except Exception as exc:
        return _failed(exc), Timing(None, problem="pair interrupted"), [], []
    return (Timing(statistics.median(a), n_ours, repeat, samples=a, cpu_samples=ca),
            Timing(statistics.median(b), n_peer, repeat, samples=b, cpu_samples=cb),
            [x / y for x, y in zip(a, b)], [x / y for x, y in zip(ca, cb) if y > 0])


def fmt_time(seconds: float | None) -> str:
    """Seconds with an engineering unit: 12.3 ms, 450 us, 2.10 s."""
    if seconds is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if seconds >= scale or unit == "ns":
            value = seconds / scale
            return f"{value:.3g} {unit}" if value < 100 else f"{value:.0f} {unit}"
    return "-"


def run(paths: list[Path], only: list[str], repeat: int, min_time: float, out=sys.stdout) -> list[Row]:
    """Time every selected workload of the given modules; print a line per workload as it finishes."""
    rows: list[Row] = []
    for path in paths:
        try:
            module = load(path)
        except ImportError as exc:
            print(f"{path.stem}: skipped, cannot import ({exc})", file=out)
            continue
        benchmarks = dict(getattr(module, "BENCHMARKS", {}))
        peers = dict(getattr(module, "PEERS", {}))
        descriptions = dict(getattr(module, "DESCRIPTIONS", {}))
        fixed = dict(getattr(module, "FIXED_NUMBER", {}))
        unknown = sorted(set(peers) - set(benchmarks))
        if unknown:
            print(f"{path.stem}: PEERS without a matching BENCHMARKS entry ignored: {', '.join(unknown)}",
                  file=out)
        names = [n for n in benchmarks
                 if not only or any(o.lower() in f"{path.stem}:{n}".lower() for o in only)]
        if not names:
            continue
        setup = getattr(module, "SETUP", None)
        if callable(setup):
            try:
                setup()
            except Exception:
                print(f"{path.stem}: SETUP failed, module skipped\n{traceback.format_exc()}", file=out)
                continue
        for name in names:
            ratios: list = []
            cpu_ratios: list = []
            if name in peers:
                ours, peer, ratios, cpu_ratios = time_pair(benchmarks[name], peers[name], repeat, min_time)
            else:
                ours, peer = time_callable(benchmarks[name], repeat, min_time, fixed.get(name)), None
            row = Row(path.stem.removeprefix("bench_"), name, ours, peer, ratios, cpu_ratios,
                      descriptions.get(name, ""))
            rows.append(row)
            print(f"  timed {row.module}:{name}", file=sys.stderr, flush=True)
    return rows


def table(rows: list[Row]) -> str:
    """The results as an aligned text table."""
    header = ["workload", "fogbook", "peer", "ratio", "cpu ratio", "notes"]
    body = []
    for r in rows:
        notes = "; ".join(p for p in (r.ours.problem, f"peer {r.peer.problem}" if r.peer and r.peer.problem
                                      else "", "paired" if r.pair_ratios else "") if p)
        ratio = "-" if r.ratio is None else f"{r.ratio:.2f}"
        cpu = f"{statistics.median(r.cpu_pair_ratios):.2f}" if r.cpu_pair_ratios else "-"
        body.append([f"{r.module}:{r.name}", fmt_time(r.ours.median),
                     "-" if r.peer is None else fmt_time(r.peer.median), ratio, cpu, notes])
    widths = [max(len(x[i]) for x in body + [header]) for i in range(len(header))]
    align = ["<", ">", ">", ">", ">", "<"]

    def line(cells):
        return "  ".join(f"{c:{a}{w}}" for c, a, w in zip(cells, align, widths)).rstrip()

    return "\n".join([line(header), line(["-" * w for w in widths])] + [line(b) for b in body])


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """What the figures were measured on: CPU, cores, load average, OS, Python and library versions."""
    versions = {}
    for dist in _VERSIONS:
        try:
            versions[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "load_average_1_5_15min": load,
            "platform": platform.platform(), "python": platform.python_version(), "versions": versions}


def _rounded(x):
    """Floats (also inside lists and dicts) to 6 significant digits: the results files stay small."""
    if isinstance(x, float):
        return float(f"{x:.6g}")
    if isinstance(x, list):
        return [_rounded(v) for v in x]
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    return x


def _entry(row: Row, when: str, where: dict, repeat: int, min_time: float) -> dict:
    def timing(t: Timing) -> dict:
        return asdict(t) | {"cpu_median": t.cpu_median}

    entry = {"date": when, "machine": where, "description": row.description, "repeats": row.ours.repeats or repeat,
             "min_time_s": min_time, "fogbook": timing(row.ours)}
    if row.peer is not None:
        entry["peer"] = timing(row.peer)
    if row.ratio is not None:
        entry["ratio_fogbook_over_peer"] = row.ratio
        entry["speedup_peer_over_fogbook"] = 1.0 / row.ratio
        entry["paired"] = bool(row.pair_ratios)
        if row.pair_ratios:
            entry["pair_ratios"] = row.pair_ratios
            entry["pair_ratio_min_max"] = [min(row.pair_ratios), max(row.pair_ratios)]
        if row.cpu_pair_ratios:
            cpu = statistics.median(row.cpu_pair_ratios)
            entry["cpu_ratio_fogbook_over_peer"] = cpu
            entry["cpu_speedup_peer_over_fogbook"] = 1.0 / cpu
            entry["cpu_pair_ratios"] = row.cpu_pair_ratios
    return _rounded(entry)


WRITTEN_BY = "python benchmarks/run.py"


def results_path(module: str, folder: Path = RESULTS) -> Path:
    """``folder/<module>.json``, or ``folder/<module>.runner.json`` when the former was written by something
    else (a benchmark that times whole processes and keeps its own file there): never overwrite it."""
    path = folder / f"{module}.json"
    try:
        if json.loads(path.read_text(encoding="utf-8")).get("written_by") != WRITTEN_BY:
            return folder / f"{module}.runner.json"
    except (OSError, ValueError, AttributeError):
        pass
    return path


def write_results(rows: list[Row], repeat: int, min_time: float, folder: Path = RESULTS,
                  before: dict | None = None) -> list[Path]:
    """Merge this run's rows into ``folder/<module>.json`` (one file per module, see :func:`results_path`);
    returns the files."""
    folder.mkdir(parents=True, exist_ok=True)
    when = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()
    where = machine() if before is None else before | {
        "load_average_after": machine()["load_average_1_5_15min"]}   # before: machine() taken before the runs
    written = []
    for module in dict.fromkeys(r.module for r in rows):
        path = results_path(module, folder)
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
            workloads = dict(old.get("workloads", {}))
        except (OSError, ValueError):
            workloads = {}
        for r in rows:
            if r.module == module:
                workloads[r.name] = _entry(r, when, where, repeat, min_time)
        doc = {"module": f"benchmarks/bench_{module}.py", "written_by": WRITTEN_BY,
               "updated": when,
               "units": ("seconds per call (wall clock; cpu_*: this process's CPU time); ratio = fogbook / peer "
                         "(< 1: fogbook faster), the median of alternating pairs when paired"),
               "workloads": workloads}
        path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks/run.py", description=__doc__.split("\n")[0])
    parser.add_argument("--only", action="extend", nargs="+", default=[], metavar="NAME",
                        help="run workloads whose 'module:name' contains NAME (case-insensitive)")
    parser.add_argument("--repeat", type=int, default=5, help="timed repeats per workload (default 5)")
    parser.add_argument("--min-time", type=float, default=0.05,
                        help="minimum seconds per repeat; fast workloads are looped (default 0.05)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--results", type=Path, default=RESULTS, metavar="DIR",
                        help="folder of the per-module results files (default benchmarks/results)")
    parser.add_argument("--no-results", action="store_true", help="do not write the results files")
    parser.add_argument("--dir", type=Path, default=HERE, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")
    if args.min_time < 0:
        parser.error("--min-time must be >= 0")
    use_source_checkout()
    paths = discover(args.dir)
    if not paths:
        print(f"no bench_*.py modules in {args.dir}", file=sys.stderr)
        return 2
    before = machine()
    rows = run(paths, args.only, args.repeat, args.min_time)
    if not rows:
        why = f"--only {' '.join(args.only)} matched nothing, or " if args.only else ""
        print(f"no workload ran ({why}every module was skipped: see above)", file=sys.stderr)
        return 2
    print(f"\nmedian time per call over {args.repeat} repeats; ratio = fogbook / peer (< 1: fogbook faster; "
          "paired: median of alternating pairs)\n")
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps([asdict(r) | {"ratio": r.ratio} for r in rows], indent=1))
    if not args.no_results:
        for path in write_results(rows, args.repeat, args.min_time, args.results, before):
            print(f"results: {path}")
    return 1 if any(r.ours.median is None and r.ours.problem.startswith("error") for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
