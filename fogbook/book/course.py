"""Course tooling: release the exercise notebooks to students, and the lecturer's solutions.

The exercise notebooks in ``notebooks/exercises/`` are source versions, marked the nbgrader way:
solution code between ``### BEGIN SOLUTION`` and ``### END SOLUTION``, written-answer cells with
``nbgrader.solution = true``, locked *given* cells stating the inputs, and locked test cells whose
``check`` gives self-study feedback. :func:`release` writes

* ``OUTDIR/student/`` — solutions stripped (code regions replaced by ``# YOUR CODE HERE`` and
  ``raise NotImplementedError()``, written answers by ``YOUR ANSWER HERE``), hidden tests
  (``### BEGIN HIDDEN TESTS`` … ``### END HIDDEN TESTS``) removed, outputs cleared, a header cell added;
* ``OUTDIR/solutions/`` — the full notebooks with outputs cleared, for the lecturer.

When nbgrader is installed (``pip install -e ".[course]"``) the student versions are made by running
``nbgrader generate_assignment`` itself in a scratch course directory (header, cell checksums, locked
cells, all of its preprocessors); without it a plain implementation of the stripping rules is used
(no checksums), and :func:`release` says which ran. For a graded class, :func:`init` (``fogbook course
init DIR``, :mod:`fogbook.book.coursedir`) writes an nbgrader course with its own inputs and hidden
tests. Slides for lectures come from nbconvert's reveal.js exporter (:func:`slides`).
"""
from __future__ import annotations

import argparse
import contextlib
import copy
import importlib.util
import os
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from .._extras import require_modules
from . import slideassets
from .coursedir import HIDDEN_BEGIN, HIDDEN_END, init
from .paths import exercise_folder

# nbformat / nbconvert are imported where used (seconds of imports); their absence is told here, at once
require_modules("notebooks", "fogbook course (release and slides)", "nbformat", "nbconvert")

__all__ = ["BEGIN", "END", "HIDDEN_BEGIN", "HIDDEN_END", "CODE_STUB", "TEXT_STUB", "Release", "strip_solutions",
           "release", "slides", "exercise_notebooks", "has_nbgrader", "nbgrader_version", "init", "main"]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
CODE_STUB = "# YOUR CODE HERE\nraise NotImplementedError()"
TEXT_STUB = "YOUR ANSWER HERE"
_REGION = re.compile(rf"^([ \t]*){re.escape(BEGIN)}[^\n]*\n.*?^[ \t]*{re.escape(END)}[^\n]*$", re.S | re.M)
#: the header cell of a released student notebook (nbgrader's IncludeHeaderFooter puts it on top)
HEADER = ("**fogbook exercises · student copy.** Write your answers in the cells marked `YOUR CODE HERE` or "
          "`YOUR ANSWER HERE`; the locked cell after each answer checks it and says *right*, *close*, *sign*, "
          "*check-units*, *unreadable* or *wrong*, never the answer. Keep this notebook's name.")


@dataclass(frozen=True)
class Release:
    """What :func:`release` wrote: the student and solution notebooks, and which tool made them.

    Attributes
    ----------
    student : tuple of Path
        The student notebooks.
    solutions : tuple of Path
        The solution notebooks.
    tool : str
        What made the student versions: "nbgrader <version>" or "fogbook (plain)".
    mode : str
        A sentence saying which path ran and what it stripped (plain mode says why nbgrader was not used).
    """

    student: tuple[Path, ...]
    solutions: tuple[Path, ...]
    tool: str
    mode: str = ""

    def summary(self) -> str:
        """One line: how many student and solution notebooks, made with which tool.

        Returns
        -------
        str
            The line.
        """
        return (f"{len(self.student)} student notebook(s) and {len(self.solutions)} solution notebook(s), "
                f"made with {self.tool}")


def has_nbgrader() -> bool:
    """Whether nbgrader (the optional ``course`` extra) is importable.

    Returns
    -------
    bool
        True when it is.
    """
    return importlib.util.find_spec("nbgrader") is not None


def nbgrader_version() -> str:
    """The installed nbgrader's version.

    Returns
    -------
    str
        "0.9.6", or "" when it is not installed.
    """
    if not has_nbgrader():
        return ""
    return metadata.version("nbgrader")


def exercise_notebooks(folder: str | Path | None = None) -> list[Path]:
    """The exercise notebooks of ``folder``, sorted.

    Parameters
    ----------
    folder : path, optional
        Default ``notebooks/exercises``.

    Returns
    -------
    list of Path
        The ``*.ipynb`` files.

    Raises
    ------
    ValueError
        If the folder does not exist or holds no notebook.
    """
    folder = Path(folder) if folder is not None else exercise_folder()
    if not folder.is_dir():
        raise ValueError(f"exercise folder {folder} does not exist")
    paths = sorted(p for p in folder.glob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)
    if not paths:
        raise ValueError(f"no exercise notebooks (*.ipynb) in {folder}")
    return paths


def _clear_outputs(nb) -> None:
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None


def _strip_hidden(source: str) -> str:
    """nbgrader's ClearHiddenTests rule: drop the lines from BEGIN HIDDEN TESTS to END HIDDEN TESTS."""
    lines, inside = [], False
    for line in source.split("\n"):
        if HIDDEN_BEGIN[4:] in line:
            inside = True
        elif HIDDEN_END[4:] in line:
            inside = False
        elif not inside:
            lines.append(line)
    return "\n".join(lines)


def _strip_plain(nb) -> None:
    """nbgrader's ClearSolutions and ClearHiddenTests rules, for machines without nbgrader."""
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        cell.source = _strip_hidden(cell.source)
        if cell.cell_type == "code":
            if BEGIN in cell.source:
                cell.source = _REGION.sub(lambda m: "\n".join(m.group(1) + ln for ln in CODE_STUB.splitlines()),
                                          cell.source)
            elif meta.get("solution"):
                cell.source = CODE_STUB
        elif cell.cell_type == "markdown" and meta.get("solution"):
            cell.source = TEXT_STUB


def _strip_nbgrader(nb) -> None:
    from nbgrader.preprocessors import ClearHiddenTests, ClearOutput, ClearSolutions  # lazy: optional `course` extra

    resources = {"language": nb.metadata.get("kernelspec", {}).get("language", "python")}
    nb, resources = ClearSolutions(enforce_metadata=False).preprocess(nb, resources)
    nb, resources = ClearHiddenTests(enforce_metadata=False).preprocess(nb, resources)
    ClearOutput().preprocess(nb, resources)
    return nb


def strip_solutions(nb, *, use_nbgrader: bool | None = None):
    """A student copy of notebook ``nb``: solutions replaced by stubs, hidden tests removed, outputs cleared.

    nbgrader's preprocessors or the plain rules; no header, no checksums (:func:`release` adds those).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The solution notebook (not modified).
    use_nbgrader : bool, optional
        Use nbgrader's preprocessors; None uses them when nbgrader is installed.

    Returns
    -------
    nbformat.NotebookNode
        The student copy.
    """
    use_nbgrader = has_nbgrader() if use_nbgrader is None else use_nbgrader
    student = copy.deepcopy(nb)
    if use_nbgrader:
        student = _strip_nbgrader(student)
    else:
        _strip_plain(student)
    _clear_outputs(student)
    return student


def _header_notebook():
    from nbformat.v4 import new_markdown_cell, new_notebook  # lazy: 2 s import, only for the course commands

    return new_notebook(cells=[new_markdown_cell(HEADER)])


@contextlib.contextmanager
def _interpreter_on_path():
    """This interpreter's scripts folder first on PATH: nbgrader's gradebook runs the `alembic` script by
    name, which is not found when fogbook runs as `.venv/bin/python -m fogbook` from an unactivated venv."""
    old = os.environ.get("PATH", "")
    os.environ["PATH"] = str(Path(sys.executable).parent) + os.pathsep + old
    try:
        yield
    finally:
        os.environ["PATH"] = old


def _generate_assignment(paths: list[Path], student_dir: Path) -> None:
    """Run nbgrader's generate_assignment on ``paths`` in a scratch course directory; copy the released
    notebooks into ``student_dir``."""
    import nbformat  # lazy: 2 s import (jsonschema), only for the course commands
    from nbgrader.apps import NbGraderAPI  # lazy: optional `course` extra
    from traitlets.config import Config  # lazy: comes with nbgrader

    with tempfile.TemporaryDirectory(prefix="fogbook-release-") as tmp:
        tmp = Path(tmp)
        (tmp / "source" / "exercises").mkdir(parents=True)
        for path in paths:
            shutil.copy(path, tmp / "source" / "exercises" / path.name)
        nbformat.write(_header_notebook(), tmp / "header.ipynb")
        config = Config()
        config.CourseDirectory.root = str(tmp)
        config.CourseDirectory.course_id = "fogbook"
        config.IncludeHeaderFooter.header = str(tmp / "header.ipynb")
        with _interpreter_on_path():
            result = NbGraderAPI(config=config).generate_assignment("exercises", force=True, create=True)
        if not result.get("success"):
            raise RuntimeError("nbgrader generate_assignment failed:\n" + (result.get("error") or result.get("log", "")))
        for path in paths:
            shutil.copy(tmp / "release" / "exercises" / path.name, student_dir / path.name)


def release(outdir: str | Path, *, source: str | Path | None = None, use_nbgrader: bool | None = None) -> Release:
    """Write student and solution versions of every exercise notebook into ``outdir``.

    With nbgrader the student versions are nbgrader's ``generate_assignment`` output; otherwise the plain
    rules strip solutions and hidden tests and add the header, without checksums. :attr:`Release.mode` says
    which ran.

    Parameters
    ----------
    outdir : path
        The output folder.
    source : path, optional
        Folder of the exercise notebooks; default ``notebooks/exercises``.
    use_nbgrader : bool, optional
        Use nbgrader; None uses it when installed.

    Returns
    -------
    Release
        What was written.

    Raises
    ------
    ValueError
        If ``use_nbgrader=True`` and nbgrader is not installed, or the exercise folder is missing or empty.
    """
    installed = has_nbgrader()
    use_nbgrader = installed if use_nbgrader is None else use_nbgrader
    if use_nbgrader and not installed:
        raise ValueError('use_nbgrader=True needs nbgrader: pip install -e ".[course]"')
    import nbformat  # lazy: 2 s import (jsonschema), only for the course commands

    outdir = Path(outdir)
    paths = exercise_notebooks(source)
    (outdir / "student").mkdir(parents=True, exist_ok=True)
    (outdir / "solutions").mkdir(parents=True, exist_ok=True)
    if use_nbgrader:
        _generate_assignment(paths, outdir / "student")
    students, solutions = [], []
    for path in paths:
        nb = nbformat.read(path, as_version=4)
        if not use_nbgrader:
            student = strip_solutions(nb, use_nbgrader=False)
            student.cells = _header_notebook().cells + student.cells
            nbformat.write(student, outdir / "student" / path.name)
        students.append(outdir / "student" / path.name)
        full = copy.deepcopy(nb)
        _clear_outputs(full)
        nbformat.write(full, outdir / "solutions" / path.name)
        solutions.append(outdir / "solutions" / path.name)
    if use_nbgrader:
        version = nbgrader_version()
        tool = f"nbgrader {version}"
        mode = (f"released with nbgrader {version}: generate_assignment stripped solutions and hidden tests, "
                "added the header and cell checksums")
    else:
        tool = "fogbook (plain)"
        why = "nbgrader not installed" if not installed else "--plain asked for"
        mode = f"plain mode: {why} — solutions and hidden tests stripped, no checksums"
    return Release(tuple(students), tuple(solutions), tool, mode)


def slides(notebook: str | Path, outdir: str | Path, *, offline: bool = True) -> Path:
    """reveal.js slides of ``notebook`` (cells tagged by their ``slideshow`` metadata) in ``outdir``.

    Parameters
    ----------
    notebook : path
        The notebook.
    outdir : path
        The output folder.
    offline : bool
        Copy reveal.js, require.js, jQuery and MathJax into ``outdir/slides-assets/``
        (:mod:`fogbook.book.slideassets`) and load them from there, so the page opens with no network; when
        they cannot be had (no npm and no cache) it warns and falls back to the CDNs.

    Returns
    -------
    Path
        The slides' HTML file.

    Raises
    ------
    ValueError
        If ``notebook`` does not exist.
    """
    import nbformat  # lazy: 2 s import (jsonschema), only for the course commands
    from nbconvert import SlidesExporter  # lazy: 1 s import, only for slides

    notebook = Path(notebook)
    if not notebook.is_file():
        raise ValueError(f"notebook {notebook} does not exist")
    settings = {}
    if offline:
        try:
            slideassets.install(outdir)
            settings = slideassets.urls()
        except RuntimeError as err:
            print(f"fogbook course slides: {err}; the slides load reveal.js and MathJax from CDNs",
                  file=sys.stderr)
    body, _ = SlidesExporter(**settings).from_notebook_node(nbformat.read(notebook, as_version=4))
    target = Path(outdir) / f"{notebook.stem}.slides.html"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(body, encoding="utf-8")
    return target


def main(argv: list[str] | None = None) -> int:
    """``fogbook course release OUTDIR`` / ``fogbook course init DIR`` / ``fogbook course slides NOTEBOOK OUTDIR``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``course``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(prog="fogbook course", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    rel = sub.add_parser("release", help="write student and solution versions of the exercises")
    rel.add_argument("outdir")
    rel.add_argument("--source", help="exercise folder (default notebooks/exercises)")
    rel.add_argument("--plain", action="store_true", help="do not use nbgrader even when installed")
    ini = sub.add_parser("init", help="write a graded nbgrader course: own inputs, hidden tests, keys")
    ini.add_argument("dir")
    ini.add_argument("--seed", type=int, help="seed of the course's inputs (default: a fresh one, recorded)")
    ini.add_argument("--source", help="exercise folder (default notebooks/exercises)")
    ini.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")
    sl = sub.add_parser("slides", help="reveal.js slides of a notebook")
    sl.add_argument("notebook")
    sl.add_argument("outdir")
    sl.add_argument("--cdn", action="store_true", help="load reveal.js and MathJax from CDNs (no local copies)")
    args = parser.parse_args(argv)
    try:
        if args.cmd == "release":
            result = release(args.outdir, source=args.source, use_nbgrader=False if args.plain else None)
            print(result.mode)
            print(result.summary())
            print(f"student versions: {Path(args.outdir) / 'student'}")
            print(f"solutions:        {Path(args.outdir) / 'solutions'}")
        elif args.cmd == "init":
            made = init(args.dir, seed=args.seed, source=args.source, force=args.force)
            print(made.summary())
            print(f"next: cd {made.root} && nbgrader generate_assignment ch1   (see {made.root / 'README.md'})")
        else:
            print(slides(args.notebook, args.outdir, offline=not args.cdn))
    except (ValueError, FileNotFoundError) as err:      # FileNotFoundError: no exercise folder installed
        parser.exit(2, f"fogbook course: error: {err}\n")
    return 0
