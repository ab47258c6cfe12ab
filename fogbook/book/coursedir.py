"""A graded nbgrader course of the exercises, with its own inputs and hidden tests: ``fogbook course init DIR``.

The exercise notebooks in ``notebooks/exercises/`` are for self-study: their check cells give
formative feedback against keys that anyone can compute (``fogbook.book.exercises``). A graded class
needs keys that a student cannot import, so :func:`init` writes an nbgrader course directory::

    DIR/nbgrader_config.py
    DIR/source/header.ipynb              the header nbgrader puts on every released notebook
    DIR/source/<sheet>/<notebook>.ipynb  one assignment per exercise notebook (ch0, ch1, ch2, ...)
    DIR/keys.json                        the inputs and graded keys, for the lecturer only
    DIR/README.md                        what to run next

Each sheet gets inputs of its own, drawn from a seed (:func:`variant`): the *given* cells state them,
and every graded key differs from its self-study key by more than three times its tolerance, so an
answer copied from ``EXERCISES[...].expected``, ``READOFF_GYRO`` or ``NF_HEADING_DEG`` scores nothing.
Every graded test cell shows how the answer was read (``describe``) and holds a hidden test between
``### BEGIN HIDDEN TESTS`` and ``### END HIDDEN TESTS``: the key as a literal, and the reader and judge
of :mod:`fogbook.book.answers` copied in as source text, so the test imports nothing (no fogbook, no
numpy). ``nbgrader generate_assignment`` strips the hidden tests from the students' copies and
``nbgrader autograde`` puts them back from its database. The model solutions in the source notebooks
compute from the given cells, so they are right for this course's inputs.

What this does not stop: code that hooks the kernel a submission runs in (an IPython input
transformer, ``sys.settrace``) can defeat any test that runs in that kernel — nbgrader's own limit; a
lecturer reads the code of a surprising submission in nbgrader's formgrader.
"""
from __future__ import annotations

import copy
import inspect
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import answers
from .exercises import EXERCISES, SHEETS, Exercise, Sheet
from .paths import exercise_folder

__all__ = ["HIDDEN_BEGIN", "HIDDEN_END", "CourseDir", "variant", "hidden_test", "course_notebook", "init",
           "GRADED_HOWTO", "CHECK_CALL"]

HIDDEN_BEGIN = "### BEGIN HIDDEN TESTS"
HIDDEN_END = "### END HIDDEN TESTS"
#: a self-study check cell's call: check("<exercise id>", <answer variable>)
CHECK_CALL = re.compile(r'check\("([^"]+)",\s*([A-Za-z_]\w*)\)')

#: the "How to use" paragraph of a graded course's notebooks
GRADED_HOWTO = (
    "**How to use this notebook.** Each exercise states its inputs in a locked *given* cell — the numbers "
    "of this course — then has a cell for your answer (replace `raise NotImplementedError()`) and a locked "
    "test cell. The test cell shows how your answer was read (its value in SI and its unit); it is graded "
    "when you submit, by tests you do not see, and its points are in the cell's header. Give an answer as a "
    "number in SI (rad, s, rad/s, rad/√s …), as a string with a unit (`\"0.01 deg/sqrt(h)\"`, `\"590 us\"`, "
    "`\"12.4 deg/hr\"`, `\"2/3\"`), or, where the answer is a vector, as a list or array (`[1.5e-5, 0, -2e-5]` "
    "in SI, or `\"[1.5, 0, -2] deg/h\"`); `show(x, \"deg/h\")` prints any of these in the unit you name. "
    "Before you submit, run *Kernel → Restart & Run All* and check that every cell runs.")

_HEADER = ("**fogbook exercises · graded.** Write your answers in the cells marked `YOUR CODE HERE` or "
           "`YOUR ANSWER HERE` and leave the other cells as they are: they are locked, and put back as they "
           "were when your notebook is graded. The *given* cells hold this course's own inputs. Do not "
           "rename this notebook.")

_CONFIG = '''\
# nbgrader configuration of a fogbook course, written by `fogbook course init` (seed {seed}).
# Run nbgrader from this folder:
#   nbgrader generate_assignment ch1      # release/ch1: solutions and hidden tests stripped, checksums, header
#   nbgrader autograde ch1                # grades submitted/<student>/ch1 with the hidden tests put back
#   nbgrader generate_feedback ch1 && nbgrader export
c = get_config()  # noqa: F821  (nbgrader defines get_config)

c.CourseDirectory.course_id = "fogbook"
c.IncludeHeaderFooter.header = "source/header.ipynb"
c.Execute.timeout = 300                   # seconds a cell may run when autograding
# On a shared JupyterHub, nbgrader's exchange hands the assignments out and collects them:
# c.Exchange.root = "/srv/nbgrader/exchange"
'''

_README = '''\
# A graded fogbook course

Written by `fogbook course init` (seed {seed}); `keys.json` holds every sheet's inputs and graded keys
(keep it, and this folder, away from students). Assignments: {assignments}.

```bash
cd {root}
nbgrader generate_assignment ch1     # release/ch1/: the students' copy (no solutions, no hidden tests)
# hand release/ch1/ to the students (nbgrader release_assignment, your LMS, a repository of releases);
# put their notebooks in submitted/<student>/ch1/ (nbgrader collect does it with the exchange), then
nbgrader autograde ch1
nbgrader generate_feedback ch1
nbgrader export                      # grades.csv
```

Run nbgrader with its environment's scripts folder on PATH (activate the venv, e.g. `source .venv/bin/activate`):
nbgrader's gradebook runs the `alembic` script by name. The written answers (markdown cells with points) are
graded by hand in nbgrader's formgrader.
'''


@dataclass(frozen=True)
class CourseDir:
    """What :func:`init` wrote.

    Attributes
    ----------
    root : Path
        The nbgrader course directory.
    seed : int
        The seed the graded inputs were drawn from (recorded in ``keys.json``).
    assignments : tuple of str
        The assignment names, one per exercise sheet.
    notebooks : tuple of Path
        The graded source notebooks written.
    """

    root: Path
    seed: int
    assignments: tuple[str, ...]
    notebooks: tuple[Path, ...]

    def summary(self) -> str:
        """One line: where the course is, its seed, its assignments and where the keys are.

        Returns
        -------
        str
            The line.
        """
        return (f"nbgrader course in {self.root} (seed {self.seed}): assignments {', '.join(self.assignments)}; "
                f"keys in {self.root / 'keys.json'}")


def _exercises_of(sheet: Sheet) -> list[Exercise]:
    return [e for e in EXERCISES.values() if e.sheet == sheet.id]


def variant(sheet_id: str, rng: np.random.Generator, *, attempts: int = 200) -> dict:
    """A graded course's inputs for sheet ``sheet_id``.

    Inputs are drawn by the sheet until every exercise's self-study key, given as the answer, is judged
    "wrong" against the drawn inputs (not right, close or right but for the sign).

    Parameters
    ----------
    sheet_id : str
        The exercise sheet.
    rng : numpy.random.Generator
        Source of the draws.
    attempts : int
        Draws tried before giving up.

    Returns
    -------
    dict
        The sheet's inputs, by name.
    """
    sheet = SHEETS[sheet_id]
    for _ in range(attempts):
        inputs = sheet.draw(rng)
        ok = True
        for ex in _exercises_of(sheet):
            try:
                mine = ex.key(inputs)
            except (RuntimeError, ValueError):
                ok = False
                break
            own = ex.key()
            if len(own) != len(mine):
                continue                         # another number of values: a copy cannot be read at all
            if ex.verdict(own, inputs) != "wrong":
                ok = False
                break
        if ok:
            return inputs
    raise RuntimeError(f"sheet {sheet_id}: no draw of {attempts} moved every key beyond three tolerances")


def _function_source(func, name: str) -> str:
    src = inspect.getsource(func)
    return src.replace(f"def {func.__name__}(", f"def {name}(", 1)


def hidden_test(ex: Exercise, inputs: dict, variable: str) -> str:
    """The hidden test of exercise ``ex`` for ``inputs``, judging the notebook variable ``variable``.

    The key and tolerance are written as literals, the reader and judge of :mod:`fogbook.book.answers` as
    source, so the test runs without fogbook.

    Parameters
    ----------
    ex : fogbook.book.exercises.Exercise
        The exercise.
    inputs : dict
        The sheet's graded inputs (:func:`variant`).
    variable : str
        The notebook variable holding the student's answer.

    Returns
    -------
    str
        Python source of the test cell.
    """
    key = ex.key(inputs)
    verdicts = {"sign": f"graded: the size is right but the sign is not ({ex.sign_note or 'check the sign'})",
                "close": f"graded: close, but outside the tolerance ({ex.tolerance_text()})",
                "wrong": "graded: not right for this course's inputs"}
    return "\n".join([
        HIDDEN_BEGIN,
        f"# graded: {ex.id}, against this course's key; the reader and the judge are copied from",
        "# fogbook.book.answers, so this test trusts nothing a student could import or change.",
        _function_source(answers.read_answer, "_fogbook_read").rstrip(),
        f"_fogbook_values = _fogbook_read({variable}, {ex.unit_factors!r}, {len(key)}, {ex.names!r})[0]",
        "del _fogbook_read",
        _function_source(answers.judge, "_fogbook_judge").rstrip(),
        f"_fogbook_verdict = _fogbook_judge(_fogbook_values, {key!r}, {ex.rel_tol!r}, {ex.abs_tol!r}, "
        f"{ex.period!r}, {ex.sign!r}, {ex.mode!r})",
        "del _fogbook_judge",
        f'assert _fogbook_verdict == "right", {verdicts!r}.get(_fogbook_verdict, "graded: not right")',
        HIDDEN_END,
    ])


def _meta(cell) -> dict:
    return cell.get("metadata", {}).get("nbgrader", {})


def course_notebook(nb, sheet_id: str, inputs: dict):
    """The graded source version of self-study notebook ``nb``.

    Given cells for ``inputs``, every check cell turned into ``describe`` plus a hidden test, the how-to
    paragraph for a graded course.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The self-study exercise notebook.
    sheet_id : str
        Its exercise sheet.
    inputs : dict
        The sheet's graded inputs (:func:`variant`).

    Returns
    -------
    nbformat.NotebookNode
        The graded source notebook.

    Raises
    ------
    ValueError
        If a graded cell calls no ``check("<id>", <answer>)``.
    """
    sheet = SHEETS[sheet_id]
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        gid = _meta(cell).get("grade_id", "")
        if cell.cell_type == "markdown" and gid == "intro":
            head, _, _ = cell.source.partition("**How to use this notebook.**")
            cell.source = head + GRADED_HOWTO
        elif cell.cell_type == "code" and gid == "setup":
            cell.source = cell.source.replace("import check, show", "import check, describe, show")
        elif cell.cell_type == "code" and gid in sheet.cells:
            cell.source = sheet.given_source(gid, inputs, course=True)
        elif cell.cell_type == "code" and _meta(cell).get("grade"):
            found = CHECK_CALL.search(cell.source)
            if not found:
                raise ValueError(f"{sheet.notebook}: graded cell {gid} calls no check(\"<id>\", <answer>)")
            ex_id, variable = found.groups()
            ex = EXERCISES[ex_id]
            cell.source = (f'print(describe("{ex_id}", {variable}, size={ex.n_values(inputs)}))   # how your '
                           "answer is read; graded when you submit\n" + hidden_test(ex, inputs, variable))
    return nb


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def init(root: str | Path, *, seed: int | None = None, source: str | Path | None = None,
         force: bool = False) -> CourseDir:
    """Write an nbgrader course directory at ``root`` (see the module docstring).

    Parameters
    ----------
    root : path
        The course directory to write.
    seed : int, optional
        Seed of the graded inputs; a fresh random seed when None (it is recorded in ``keys.json``).
    source : path, optional
        Folder of the self-study exercise notebooks; default ``notebooks/exercises``.
    force : bool
        Write into an existing non-empty ``root``.

    Returns
    -------
    CourseDir
        What was written.

    Raises
    ------
    ValueError
        If ``root`` exists and is not empty without ``force``, or an exercise notebook is missing.
    """
    import nbformat  # lazy: 2 s import (jsonschema), only for the course commands
    from nbformat.v4 import new_markdown_cell, new_notebook  # lazy: as above

    root = Path(root)
    if root.exists() and any(root.iterdir()) and not force:
        raise ValueError(f"{root} exists and is not empty (pass force=True / --force to write into it)")
    if seed is None:
        seed = int(np.random.SeedSequence().entropy % 2**32)
    folder = Path(source) if source is not None else exercise_folder()
    by_name = {s.notebook: s for s in SHEETS.values()}
    rng = np.random.default_rng(seed)
    keys, notebooks, assignments = {"seed": seed, "sheets": {}}, [], []
    for sheet_id in SHEETS:                       # a fixed order, so one seed gives one course
        sheet = SHEETS[sheet_id]
        path = folder / f"{sheet.notebook}.ipynb"
        if not path.is_file():
            raise ValueError(f"exercise notebook {path} does not exist")
        inputs = variant(sheet_id, rng)
        nb = course_notebook(nbformat.read(path, as_version=4), sheet_id, inputs)
        target = root / "source" / sheet_id / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, target)
        notebooks.append(target)
        assignments.append(sheet_id)
        keys["sheets"][sheet_id] = {
            "notebook": path.name, "inputs": _jsonable(inputs),
            "exercises": {e.id: {"question": e.question, "answer": e.answer, "quantity": e.quantity,
                                 "si_unit": e.units[0], "key": list(e.key(inputs)),
                                 "self_study_key": list(e.key()), "tolerance": e.tolerance_text(),
                                 "sign": e.sign} for e in _exercises_of(sheet)}}
    header = new_notebook(cells=[new_markdown_cell(_HEADER)], metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}})
    nbformat.write(header, root / "source" / "header.ipynb")
    (root / "keys.json").write_text(json.dumps(keys, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    (root / "nbgrader_config.py").write_text(_CONFIG.format(seed=seed), encoding="utf-8")
    (root / "README.md").write_text(_README.format(seed=seed, root=root, assignments=", ".join(assignments)),
                                    encoding="utf-8")
    return CourseDir(root, seed, tuple(assignments), tuple(notebooks))
