"""Offline computer labs: build a wheelhouse on a connected machine, install from it offline.

    python tools/wheelhouse.py requirements > requirements-lab.txt   # the full list, from pyproject.toml
    python tools/wheelhouse.py download wheelhouse/                  # pip download every wheel into it
    # copy wheelhouse/ and the repository to the lab machines, then on each:
    python -m pip install --no-index --find-links wheelhouse/ -e ".[notebooks,test]"

The list is read from ``pyproject.toml`` (dependencies plus the ``notebooks`` and ``test`` extras, or the
extras named with ``--extras notebooks,test,course``), so it cannot drift from what fogbook declares. Build the wheelhouse on the
same OS and Python version as the lab machines (wheels are platform-specific).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli where it is installed (pytest requires it), else pip's copy
    try:
        import tomli as tomllib
    except ModuleNotFoundError:
        from pip._vendor import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent


def requirements(extras: tuple[str, ...] = ("notebooks", "test"), pyproject: Path = ROOT / "pyproject.toml") -> list[str]:
    """Every requirement string fogbook declares: its dependencies plus ``extras``."""
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    optional = project.get("optional-dependencies", {})
    unknown = [e for e in extras if e not in optional]
    if unknown:
        raise ValueError(f"extras {unknown} are not defined in pyproject.toml (known: {sorted(optional)})")
    reqs = list(project["dependencies"])
    for extra in extras:
        reqs += optional[extra]
    return list(dict.fromkeys(reqs))


def download_command(target: Path, reqs: list[str]) -> list[str]:
    """The ``pip download`` command that fills ``target`` with wheels for ``reqs`` and their dependencies."""
    return [sys.executable, "-m", "pip", "download", "--only-binary=:all:", "-d", str(target), *reqs]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/wheelhouse.py", description=__doc__.splitlines()[0])
    parser.add_argument("--extras", default="notebooks,test", help="comma list of extras (default: notebooks,test)")
    sub = parser.add_subparsers(dest="cmd", required=True)
    sub.add_parser("requirements", help="print the requirement list")
    dl = sub.add_parser("download", help="pip download every wheel into a folder")
    dl.add_argument("target")
    args = parser.parse_args(argv)
    reqs = requirements(tuple(e for e in args.extras.split(",") if e))
    if args.cmd == "requirements":
        print("\n".join(reqs))
        return 0
    return subprocess.run(download_command(Path(args.target), reqs)).returncode


if __name__ == "__main__":
    sys.exit(main())
