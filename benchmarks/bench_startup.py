"""Start-up of the ``fogbook`` command (issue 22): ``python -m fogbook --help`` and ``fogbook analyse --help``
as a fresh process each, beside the interpreter alone and ``import numpy`` (which every fogbook import pays),
and the modules the CLI imported before parsing an argument until issue 22 (a stand-in for the old start-up).

``python benchmarks/run.py --only startup`` times them with the other workloads. Run this file directly for
the figures the README quotes: every command ``--runs`` times (default 15), round-robin so that a burst of
load hits all alike, the median wall time and the median CPU time (user + system of the child, which load
from other processes inflates much less), written to ``benchmarks/results/startup.json``.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: name -> arguments of the interpreter
COMMANDS = {
    "python_bare": ["-c", "pass"],
    "import_numpy": ["-c", "import numpy"],
    "fogbook_help": ["-m", "fogbook", "--help"],
    "fogbook_analyse_help": ["-m", "fogbook", "analyse", "--help"],
    # what `fogbook --help` imported before it parsed an argument, until issue 22 (analyse pulled in
    # fogbook.allan, scipy.integrate and matplotlib.pyplot; reproduce the notebook tooling)
    "eager_imports_before_22": ["-c", "import scipy.special, fogbook.book.analyse, fogbook.book.claims, "
                                      "fogbook.book.report, fogbook.book.reproduce, fogbook.book.course"],
}


def _env() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    return env


def run_once(args: list[str]) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the child) of one ``python ARGS`` run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=ROOT, env=_env(), check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


BENCHMARKS = {name: (lambda a=args: run_once(a)) for name, args in COMMANDS.items()}


def main(argv: list[str] | None = None) -> int:
    from _results import machine, summary, write

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args(argv)
    before = machine()
    walls = {n: [] for n in COMMANDS}
    cpus = {n: [] for n in COMMANDS}
    for name, cmd in COMMANDS.items():     # warm the file cache once
        run_once(cmd)
    for _ in range(args.runs):
        for name, cmd in COMMANDS.items():
            w, c = run_once(cmd)
            walls[name].append(w)
            cpus[name].append(c)
    results = {n: {"wall": summary(walls[n]), "cpu": summary(cpus[n]), "command": ["python", *COMMANDS[n]]}
               for n in COMMANDS}
    for n, r in results.items():
        print(f"{n:26s} wall {1e3 * r['wall']['median_s']:7.0f} ms   cpu {1e3 * r['cpu']['median_s']:7.0f} ms")
    path = write("startup", "start-up of fresh interpreter processes (median of round-robin runs)", results, before)
    print(f"written: {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
