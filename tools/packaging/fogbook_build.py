"""fogbook's build backend: setuptools', whose ``build_py`` also puts the repository files the library and
the CLI read at run time into the wheel.

The files stay in one place in the repository (``data/``, ``notebooks/exercises/``); a wheel (or a
non-editable ``pip install .``) carries copies under ``fogbook/_packaged/`` at their repository paths, where
``fogbook.data.resource`` looks first. An editable install copies nothing: it reads the checkout's files.
``pyproject.toml`` names this module (``[build-system] backend-path``, ``[tool.setuptools.cmdclass]``);
``MANIFEST.in`` puts the same files into the sdist, so a wheel built from the sdist has them too.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from setuptools.build_meta import *  # noqa: F401,F403  (the PEP 517 hooks, unchanged)
from setuptools.command.build_py import build_py

#: the repository root (this file is tools/packaging/fogbook_build.py)
ROOT = Path(__file__).resolve().parents[2]
#: what the installed package carries, as globs relative to the root (at least one file each)
SHIPPED = (
    "data/README.md",               # what each data file is
    "data/glossary.csv",            # fogbook.book.glossary
    "data/examples/*",              # Appendix B and `fogbook analyse` examples, and the script that made them
    "data/psins/*",                 # the real PSINS record (2.6 MB) with its license notice (README.md)
    "notebooks/exercises/*.ipynb",  # `fogbook course release` / `course init`
)
#: where the copies go inside the package
PACKAGED = Path("fogbook") / "_packaged"


def shipped_files(root: Path = ROOT) -> list[Path]:
    """The files :data:`SHIPPED` names, relative to ``root`` (byte-code caches left out).

    Raises ``FileNotFoundError`` for a glob that matches no file: a wheel missing one would fail at run
    time, far from the build that lost it.
    """
    files = []
    for pattern in SHIPPED:
        found = sorted(p for p in root.glob(pattern) if p.is_file() and p.suffix not in (".pyc", ".pyo"))
        if not found:
            raise FileNotFoundError(f"fogbook build: {pattern} matches no file under {root}")
        files += [p.relative_to(root) for p in found]
    return files


class BuildPy(build_py):
    """``build_py`` that also copies :func:`shipped_files` to ``fogbook/_packaged/`` in the build folder."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:       # an editable install reads the checkout's files where they are
            return
        for rel in shipped_files():
            target = Path(self.build_lib) / PACKAGED / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(ROOT / rel, target)
