"""The version matrix: the test suite on the oldest supported Python with the lowest declared versions of the
core dependencies, and on the newest Python with the newest releases (issue 26, item 5).

    python tools/matrix.py [oldest|newest ...] [--python-oldest PATH] [--python-newest PATH] [--workers N]

Each leg creates (anew) a virtual environment in ``build/matrix/<leg>/``, installs fogbook into it (editable,
with the extras every checkout installs, and ``fastcsv``) and runs the unit tests and every notebook through
nbval; the real-browser tests are left out (``-m "not browser"``). The legs run one after the other.

* ``oldest``: the oldest Python ``requires-python`` allows, with each core dependency (``[project]
  dependencies``) and each requirement of the user-facing extras :data:`PINNED_EXTRAS` pinned to its
  declared lower bound through a constraints file (``pip install -c``, written to
  ``build/matrix/oldest-constraints.txt``); the test suite's own tools (the ``test`` extra) resolve to what
  suits those pins.
* ``newest``: the newest Python, every package at its newest release (``pip install --upgrade``).

The interpreters default to the pyenv paths of this machine's image; name others with ``--python-oldest`` /
``--python-newest``. Each leg prints the versions it ran (``pip freeze`` of the packages in :data:`REPORTED`)
and pytest's summary; the exit code is non-zero when any leg failed. Only the standard library (and, on Python
3.10, tomli or the copy of it pip vendors) is used, so any Python >= 3.10 runs the driver.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from run import BASE_EXTRAS, ROOT, venv_python
from wheelhouse import requirements

MATRIX_DIR = ROOT / "build" / "matrix"
#: the packages whose installed versions each leg reports
REPORTED = ("numpy", "scipy", "matplotlib", "filterpy", "control", "anyascii", "pandas", "ipywidgets",
            "jupyterlab", "nbclient", "nbformat", "nbconvert", "ipykernel", "jupyter-server-mathjax", "mistune",
            "sphinx", "numpydoc", "nbval", "pytest", "pytest-xdist")
#: the extras whose lower bounds the oldest leg pins too: what a user installs (the test tools are not a claim)
PINNED_EXTRAS = ("notebooks", "fastcsv")
#: the extras each leg installs: a checkout's, and pandas' engine so that both text readers are tested
INSTALLED_EXTRAS = (*BASE_EXTRAS, "fastcsv")
DEFAULT_PYTHONS = {"oldest": "/root/.pyenv/versions/3.10.13/bin/python",
                   "newest": "/root/.pyenv/versions/3.13.0/bin/python"}
_REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(.*)$")
_LOWER = re.compile(r"(?:>=|==|~=)\s*([0-9][^,;\s]*)")


@dataclass(frozen=True)
class Leg:
    """One leg of the matrix: its name, its interpreter and the pip arguments that choose the versions."""

    name: str
    python: str
    pip_args: tuple[str, ...]


def lower_bound_pins(dependencies: list[str]) -> list[str]:
    """``name==lowest`` for each requirement of ``dependencies`` (PEP 508 strings) that declares a lower bound
    (``>=``, ``==`` or ``~=``).

    Raises
    ------
    ValueError
        When a requirement names no lower bound: the oldest leg could not pin it.
    """
    pins = []
    for requirement in dependencies:
        match = _REQUIREMENT.match(requirement.split(";")[0])
        lower = _LOWER.search(match.group(2)) if match else None
        if lower is None:
            raise ValueError(f"dependency {requirement!r} declares no lower bound (>=, == or ~=) to pin")
        pins.append(f"{match.group(1)}=={lower.group(1)}")
    return pins


def declared_dependencies(pyproject: Path = ROOT / "pyproject.toml",
                          extras: tuple[str, ...] = PINNED_EXTRAS) -> list[str]:
    """The core dependencies ``[project] dependencies`` of ``pyproject`` and the requirements of its optional
    dependency groups ``extras`` (read as ``tools/wheelhouse.py`` lists them)."""
    return requirements(extras, pyproject)


def legs(pythons: dict[str, str]) -> dict[str, Leg]:
    """The two legs, with the interpreters ``pythons`` names; writes the oldest leg's constraints file."""
    MATRIX_DIR.mkdir(parents=True, exist_ok=True)
    constraints = MATRIX_DIR / "oldest-constraints.txt"
    constraints.write_text("\n".join(lower_bound_pins(declared_dependencies())) + "\n", encoding="utf-8")
    return {"oldest": Leg("oldest", pythons["oldest"], ("-c", str(constraints))),
            "newest": Leg("newest", pythons["newest"], ("--upgrade", "--upgrade-strategy", "eager"))}


def _run(cmd: list[str]) -> int:
    print("+", " ".join(cmd), flush=True)
    return subprocess.run(cmd, cwd=ROOT).returncode


def install(leg: Leg) -> Path:
    """A fresh virtual environment for ``leg`` with fogbook and the base extras installed; its python."""
    venv_dir = MATRIX_DIR / leg.name
    subprocess.run([leg.python, "-m", "venv", "--clear", str(venv_dir)], check=True)
    python = venv_python(venv_dir)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--upgrade", "pip"], check=True)
    extras = ",".join(INSTALLED_EXTRAS)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", *leg.pip_args, "-e", f".[{extras}]"],
                   check=True, cwd=ROOT)
    return python


def report_versions(python: Path) -> None:
    """Print the interpreter's version and the installed versions of :data:`REPORTED`."""
    freeze = subprocess.run([str(python), "-m", "pip", "freeze", "--all"], capture_output=True, text=True,
                            check=True).stdout.splitlines()
    wanted = {name.lower().replace("_", "-") for name in REPORTED}
    print(subprocess.run([str(python), "-V"], capture_output=True, text=True, check=True).stdout.strip())
    for line in freeze:
        if line.split("==")[0].lower().replace("_", "-") in wanted:
            print("  ", line)


def run_leg(leg: Leg, workers: int) -> int:
    """Install and test one leg; pytest's exit code."""
    print(f"== {leg.name}: {leg.python} {' '.join(leg.pip_args)}", flush=True)
    python = install(leg)
    report_versions(python)
    return _run([str(python), "-m", "pytest", "-n", str(workers), "-m", "not browser",
                 "-q", "-rfEs", "--tb=short", "--ignore=tests/browser"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("legs", nargs="*", choices=("oldest", "newest"), default=["oldest", "newest"])
    parser.add_argument("--python-oldest", default=DEFAULT_PYTHONS["oldest"])
    parser.add_argument("--python-newest", default=DEFAULT_PYTHONS["newest"])
    parser.add_argument("--workers", type=int, default=2, help="pytest-xdist workers (default 2)")
    args = parser.parse_args(argv)
    chosen = legs({"oldest": args.python_oldest, "newest": args.python_newest})
    codes = {name: run_leg(chosen[name], args.workers) for name in dict.fromkeys(args.legs)}
    print("== matrix:", ", ".join(f"{name} {'passed' if code == 0 else f'FAILED ({code})'}"
                                  for name, code in codes.items()), flush=True)
    return next((code for code in codes.values() if code != 0), 0)


if __name__ == "__main__":
    sys.exit(main())
