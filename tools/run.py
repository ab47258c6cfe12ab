"""fogbook's two entry points, the same on Linux, macOS and Windows.

    python tools/run.py reproduce [--only NAME]   execute every notebook headless into build/
    python tools/run.py test [pytest args]        unit tests + every notebook through nbval, then the
                                                  real-browser tests alone (without args)

Each creates (once) and reuses a virtual environment in ``.venv`` and installs fogbook into it
(editable, with the ``test`` extra), reinstalling only when ``pyproject.toml`` is newer than the
stamp file ``.venv/.fogbook-installed``. Only the standard library is used here, so any Python
>= 3.10 can run it; ``tools/run.sh`` is a thin wrapper for shells that prefer ``bash``.
"""
from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
STAMP_NAME = ".fogbook-installed"
USAGE = "usage: python tools/run.py {reproduce|test} [args]"


def venv_python(venv_dir: Path = VENV, *, windows: bool | None = None) -> Path:
    """The interpreter inside ``venv_dir`` (``Scripts/python.exe`` on Windows, ``bin/python`` elsewhere)."""
    windows = (os.name == "nt") if windows is None else windows
    return venv_dir / ("Scripts/python.exe" if windows else "bin/python")


def needs_install(venv_dir: Path = VENV, pyproject: Path = ROOT / "pyproject.toml") -> bool:
    """True on first use or when ``pyproject.toml`` changed since the last install."""
    stamp = venv_dir / STAMP_NAME
    return not stamp.is_file() or pyproject.stat().st_mtime > stamp.stat().st_mtime


def extras() -> str:
    """The optional extras to install: ``test`` always, plus any named in ``FOGBOOK_EXTRAS`` (comma list)."""
    names = ["test"] + [e.strip() for e in os.environ.get("FOGBOOK_EXTRAS", "").split(",") if e.strip()]
    return ",".join(dict.fromkeys(names))


def ensure_environment(venv_dir: Path = VENV) -> Path:
    """Create the virtual environment and install fogbook into it when needed; return its python."""
    python = venv_python(venv_dir)
    if not python.exists():
        print(f"creating {venv_dir.name}/ (first run) ...", flush=True)
        venv.EnvBuilder(with_pip=True).create(venv_dir)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--upgrade", "pip"], check=True)
    if needs_install(venv_dir):
        print("installing fogbook and its dependencies into .venv/ ...", flush=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-e", f".[{extras()}]"],
                       check=True, cwd=ROOT)
        (venv_dir / STAMP_NAME).touch()
    return python


def command(job: str, args: list[str], python: Path) -> list[str]:
    """The command line of ``job`` run with the environment's ``python`` (``args`` passed on)."""
    if job == "reproduce":
        return [str(python), "-m", "fogbook", "reproduce", *args]
    if job == "test":
        return [str(python), "-m", "pytest", "-n", "2", "--dist", "loadscope", *args]
    raise ValueError(f"job must be 'reproduce' or 'test', got {job!r}")


def commands(job: str, args: list[str], python: Path) -> list[list[str]]:
    """The command lines ``job`` runs, in order. ``test`` without arguments runs everything but the
    real-browser tests on two workers, then ``tests/browser`` alone: the slider latencies those tests
    record are then measured on a quiet machine, not beside a second pytest worker. With arguments
    (a selection) it is the one command :func:`command` gives."""
    if job == "test" and not args:
        return [command("test", ["-m", "not browser"], python),
                [str(python), "-m", "pytest", "-p", "no:xdist", "-m", "browser", "tests/browser"]]
    return [command(job, args, python)]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in ("reproduce", "test"):
        print(USAGE, file=sys.stderr)
        return 2
    python = ensure_environment()
    env = dict(os.environ, MPLBACKEND="Agg")
    codes = [subprocess.run(cmd, cwd=ROOT, env=env).returncode for cmd in commands(argv[0], argv[1:], python)]
    return next((c for c in codes if c != 0), 0)


if __name__ == "__main__":
    sys.exit(main())
