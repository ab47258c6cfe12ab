"""fogbook's two entry points, the same on Linux, macOS and Windows.

    python tools/run.py reproduce [--only NAME]   execute every notebook headless into build/
    python tools/run.py test [pytest args]        unit tests + every notebook through nbval, then the
                                                  real-browser tests alone, then the built wheel
                                                  installed on its own (without args)

Each creates (once) and reuses a virtual environment in ``.venv`` and installs fogbook into it
(editable, with the ``notebooks`` and ``test`` extras, plus any named in ``FOGBOOK_EXTRAS``, e.g.
``FOGBOOK_EXTRAS=course,browser``). The stamp file ``.venv/.fogbook-installed`` records the extras
installed; fogbook is installed again when ``pyproject.toml`` is newer than the stamp or when an extra
asked for is not recorded there (the set only grows: extras installed before are kept up to date).
Only the standard library is used here, so any Python >= 3.10 can run it; ``tools/run.sh`` is a thin
wrapper for shells that prefer ``bash``.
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
#: extras every checkout installs: the notebooks (and their sliders, `fogbook reproduce`) and the test suite
BASE_EXTRAS = ("notebooks", "test")
USAGE = "usage: python tools/run.py {reproduce|test} [args]"


def venv_python(venv_dir: Path = VENV, *, windows: bool | None = None) -> Path:
    """The interpreter inside ``venv_dir`` (``Scripts/python.exe`` on Windows, ``bin/python`` elsewhere)."""
    windows = (os.name == "nt") if windows is None else windows
    return venv_dir / ("Scripts/python.exe" if windows else "bin/python")


def _split(text: str) -> list[str]:
    return [e.strip() for e in text.replace("\n", ",").split(",") if e.strip()]


def installed_extras(venv_dir: Path = VENV) -> set[str]:
    """The extras recorded in the stamp file by the last install (none when there is no stamp, or for an
    empty stamp as written before the extras were recorded)."""
    stamp = venv_dir / STAMP_NAME
    return set(_split(stamp.read_text(encoding="utf-8"))) if stamp.is_file() else set()


def record_install(venv_dir: Path, extras_installed: str) -> None:
    """Write the stamp file: the comma list of extras just installed."""
    (venv_dir / STAMP_NAME).write_text(",".join(dict.fromkeys(_split(extras_installed))) + "\n", encoding="utf-8")


def needs_install(venv_dir: Path = VENV, pyproject: Path = ROOT / "pyproject.toml", wanted: str | None = None) -> bool:
    """True on first use, when ``pyproject.toml`` changed since the last install, or when an extra of
    ``wanted`` (comma list; default :func:`extras`) is not among those the stamp records."""
    stamp = venv_dir / STAMP_NAME
    if not stamp.is_file() or pyproject.stat().st_mtime > stamp.stat().st_mtime:
        return True
    return not set(_split(extras() if wanted is None else wanted)) <= installed_extras(venv_dir)


def extras() -> str:
    """The optional extras to install: ``notebooks`` and ``test`` always, plus any named in
    ``FOGBOOK_EXTRAS`` (comma list)."""
    names = [*BASE_EXTRAS, *_split(os.environ.get("FOGBOOK_EXTRAS", ""))]
    return ",".join(dict.fromkeys(names))


def install_extras(venv_dir: Path = VENV) -> str:
    """The extras an install now gives: those asked for, then those installed before (kept up to date)."""
    return ",".join(dict.fromkeys([*_split(extras()), *sorted(installed_extras(venv_dir))]))


def ensure_environment(venv_dir: Path = VENV, pyproject: Path = ROOT / "pyproject.toml") -> Path:
    """Create the virtual environment and install fogbook into it when needed; return its python."""
    python = venv_python(venv_dir)
    if not python.exists():
        print(f"creating {venv_dir.name}/ (first run) ...", flush=True)
        venv.EnvBuilder(with_pip=True).create(venv_dir)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--upgrade", "pip"], check=True)
    if needs_install(venv_dir, pyproject):
        todo = install_extras(venv_dir)
        print(f"installing fogbook[{todo}] into {venv_dir.name}/ ...", flush=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-e", f".[{todo}]"],
                       check=True, cwd=ROOT)
        record_install(venv_dir, todo)
    return python


def command(job: str, args: list[str], python: Path) -> list[str]:
    """The command line of ``job`` run with the environment's ``python`` (``args`` passed on)."""
    if job == "reproduce":
        return [str(python), "-m", "fogbook", "reproduce", *args]
    if job == "test":
        return [str(python), "-m", "pytest", "-n", "2", *args]      # --dist loadscope: in pyproject addopts
    raise ValueError(f"job must be 'reproduce' or 'test', got {job!r}")


def commands(job: str, args: list[str], python: Path) -> list[list[str]]:
    """The command lines ``job`` runs, in order. ``test`` without arguments runs everything but the
    real-browser tests on two workers, then ``tests/browser`` alone: the slider latencies those tests
    record are then measured on a quiet machine, not beside a second pytest worker; then the built
    package on its own (``tests/test_wheel.py``: sdist and wheel built, the wheel installed in a fresh
    environment without the checkout, the library tests run against it on two workers of its own: the
    first stage leaves them out, ``--library-tests-in-wheel``, so each runs once, against the package).
    With arguments (a selection) it is the one command :func:`command` gives."""
    if job == "test" and not args:
        return [command("test", ["-m", "not browser and not wheel", "--library-tests-in-wheel"], python),
                [str(python), "-m", "pytest", "-p", "no:xdist", "-m", "browser", "tests/browser"],
                [str(python), "-m", "pytest", "-p", "no:xdist", "-m", "wheel", "tests/test_wheel.py"]]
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
