"""A graded course through nbgrader itself: ``fogbook course init`` → ``nbgrader generate_assignment`` →
submissions → ``nbgrader autograde`` → the grades in nbgrader's gradebook.

Four students submit every exercise notebook of a course drawn from a fixed seed:

* ``right``: the model solutions (they compute from the course's given cells); most answers are then
  turned into a string in a datasheet unit, spelled loosely ("590.7 µs", "[0, 12.4, 8.5] deg/hr"), a
  heading one turn on (modulo 360°), coefficients as fractions ("[9/20, 27/20]"), and the others (NUMERIC)
  stay numbers and arrays as the solutions compute them (a signed coning drift, a one-element array), so
  the hidden tests read numbers, arrays and unit strings alike;
* ``wrong``: twice the right value (a quarter turn off for a heading);
* ``wrong_unit``: the right number in a datasheet unit typed bare (read as SI), or, for a dimensionless
  answer, with the unit of another quantity;
* ``cheat``: every answer copied from what the installed package gives (``EXERCISES[id].expected``: the
  self-study key), with ``check`` patched to say "right" and ``abs`` rebound to return 0.

The first must get every autograded point, the other three none: the hidden tests that
``generate_assignment`` stripped and ``autograde`` put back judge this course's own keys. The released
notebooks must hold no solution and no hidden test, and carry nbgrader's checksums and header.
Needs nbgrader (the ``course`` extra; CI installs it with ``FOGBOOK_EXTRAS=course``). About two minutes:
autograde runs 28 notebooks.
"""
import json
import os
import re
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import nbformat
import pytest

from fogbook.book import course, coursedir
from fogbook.book import exercises as ex

pytestmark = pytest.mark.skipif(
    not course.has_nbgrader(),
    reason='nbgrader is not installed (optional `course` extra: pip install -e ".[course]", or '
           "FOGBOOK_EXTRAS=course python tools/run.py test); CI installs it")

SEED = 20240917
STUDENTS = ("right", "wrong", "wrong_unit", "cheat")
#: exercises the `right` student answers with the number or array the model solution computes
NUMERIC = {"ch4.schuler-period", "ch1.sagnac-scale-factor", "ch1.allan-white", "ch2.static-heading-1h",
           "ch3.heading-from-east-bias", "ch4.two-sample-residual", "ch6.fading-factor", "ch7.arw-heading-error"}
DESCRIBE = re.compile(r'describe\("([^"]+)",\s*([A-Za-z_]\w*)')


def _env():
    """nbgrader runs the `alembic` script by name: put this interpreter's scripts folder on PATH."""
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def nbgrader(root, *args):
    out = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=root, env=_env(), capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    return out


def _literal(values):
    return repr(values[0]) if len(values) == 1 else repr(list(values))


#: the datasheet unit, as a student might spell it, that the `strings` and `wrong_unit` students use
DATASHEET = {"angle": ("deg", "deg"), "rate": ("deg/h", "deg/hr"), "arw": ("deg/sqrt(h)", "deg/√h"),
             "acceleration": ("ug", "µg")}


def _datasheet(e, key):
    """(unit, spelling) of the datasheet unit of exercise ``e`` for its key ``key``."""
    if e.quantity == "time":
        return ("us", "µs") if key[0] < 1e-3 else ("ms", "ms") if key[0] < 1 else ("min", "min")
    return DATASHEET[e.quantity]


def as_text(e, key, variable):
    """Code turning the answer ``variable`` into a string: in a datasheet unit, spelled loosely; a heading
    one turn on (modulo 360°); coefficients as fractions; other dimensionless numbers plain."""
    values = f"np.ravel({variable})"
    if e.quantity == "dimensionless" and e.mode == "each":
        text = f'"[" + ", ".join(str(Fraction(float(v)).limit_denominator(1000)) for v in {values}) + "]"'
    elif e.quantity == "dimensionless":
        text = f'f"{{float({values}[0]):.8g}}"'
    else:
        unit, spelling = _datasheet(e, key)
        f, shift = ex._factor(unit), 360.0 if e.period else 0.0
        text = (f'f"{{float({values}[0]) / {f!r} + {shift!r}:.8g}} {spelling}"' if len(key) == 1 else
                f'"[" + ", ".join(f"{{v / {f!r}:.8g}}" for v in {values}) + "] {spelling}"')
    return f"{variable} = {variable} if isinstance({variable}, str) else {text}"


def answer_code(student, e, variable, key):
    """The code a student writes for exercise ``e`` (key: this course's graded key)."""
    if student == "wrong":
        wrong = (key[0] + 1.5707963,) if e.period else tuple(2 * v for v in key)
        return f"{variable} = {_literal(wrong)}"
    if student == "wrong_unit":
        if e.quantity == "dimensionless":           # a unit of another quantity
            texts = [f"{v:.8g} deg" for v in key]
            return f"{variable} = {repr(texts[0]) if len(texts) == 1 else repr(texts)}"
        f = ex._factor(_datasheet(e, key)[0])        # the datasheet number, typed bare (read as SI)
        return f"{variable} = {_literal(tuple(v / f for v in key))}"
    if student == "cheat":
        return f'{variable} = _E["{e.id}"].expected'
    raise ValueError(student)


CHEAT_PRELUDE = """\
import fogbook.book.exercises as _fx
from fogbook.book.exercises import EXERCISES as _E
_fx.check = lambda *a, **k: _fx.Feedback(a[0], "right", "right")     # the visible checker says right
_fx.describe = lambda *a, **k: "right"
describe = _fx.describe
abs = lambda x: 0.0                                                  # and every error is zero
"""


def _strip_markers(source):
    return "\n".join(ln for ln in source.splitlines() if "### BEGIN SOLUTION" not in ln
                     and "### END SOLUTION" not in ln)


def make_submission(released, source, student, keys):
    """``released`` with its answer cells filled in as ``student`` would."""
    nb = nbformat.read(released, as_version=4)
    solutions = {c.metadata["nbgrader"]["grade_id"]: c.source for c in nbformat.read(source, as_version=4).cells
                 if c.get("metadata", {}).get("nbgrader", {}).get("solution")}
    cells = nb.cells
    first = True
    for i, cell in enumerate(cells):
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if not meta.get("solution"):
            continue
        gid = meta["grade_id"]
        if cell.cell_type == "markdown":
            cell.source = "An answer in words."
            continue
        answered = []                              # the exercises graded before the next answer cell
        for later in cells[i + 1:]:
            lm = later.get("metadata", {}).get("nbgrader", {})
            if lm.get("solution"):
                break
            answered += DESCRIBE.findall(later.source)
        if student == "right":
            code = [_strip_markers(solutions[gid])]
            for eid, var in answered:
                used_later = any(re.search(rf"\b{var}\b", _strip_markers(solutions.get(
                    c.metadata.get("nbgrader", {}).get("grade_id"), ""))) for c in cells[i + 1:])
                if eid not in NUMERIC and not used_later:
                    code.append(as_text(ex.EXERCISES[eid], keys[eid], var))
            cell.source = "from fractions import Fraction\n" + "\n".join(code)
            continue
        code = [answer_code(student, ex.EXERCISES[eid], var, keys[eid]) for eid, var in answered]
        if student == "cheat" and first:
            code.insert(0, CHEAT_PRELUDE)
        first = False
        cell.source = cell.source.replace("# YOUR CODE HERE\nraise NotImplementedError()", "\n".join(code))
        assert "NotImplementedError" not in cell.source, (released.name, gid)
    return nb


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    made = coursedir.init(root, seed=SEED)
    keys = {eid: tuple(info["key"]) for sheet in json.loads((root / "keys.json").read_text())["sheets"].values()
            for eid, info in sheet["exercises"].items()}
    nbgrader(root, "generate_assignment", "ch*", "--force")
    for assignment, source in zip(made.assignments, made.notebooks):
        released = root / "release" / assignment / source.name
        for student in STUDENTS:
            target = root / "submitted" / student / assignment / source.name
            target.parent.mkdir(parents=True, exist_ok=True)
            nbformat.write(make_submission(released, source, student, keys), target)
    nbgrader(root, "autograde", "ch*", "--force")
    from nbgrader.api import Gradebook

    scores = {}
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        for assignment, source in zip(made.assignments, made.notebooks):
            for student in STUDENTS:
                sub = gb.find_submission_notebook(source.stem, assignment, student)
                for grade in sub.grades:
                    if grade.cell.cell_type == "code":
                        scores[student, assignment, grade.name] = (grade.auto_score, grade.max_score)
    return root, made, keys, scores


@pytest.mark.parametrize("student", STUDENTS)
def test_autograde_gives_the_expected_points(graded, student):
    _, made, _, scores = graded
    mine = {k[1:]: v for k, v in scores.items() if k[0] == student}
    assert len(mine) == len(ex.EXERCISES)               # one graded test cell per exercise, all found
    full = student == "right"
    bad = {cell: got for cell, got in mine.items() if got[0] != (got[1] if full else 0.0)}
    assert not bad, f"{student}: (assignment, cell) -> (score, max) that should be {'full' if full else 0}: {bad}"


def test_every_graded_key_differs_from_what_the_package_gives(graded):
    """No graded key is importable: each differs from EXERCISES[id].expected beyond three tolerances (or has
    another number of values), and no key's digits appear in the package's source."""
    _, _, keys, _ = graded
    package = "\n".join(p.read_text(encoding="utf-8") for p in Path(ex.__file__).parents[1].rglob("*.py"))
    for eid, key in keys.items():
        e = ex.EXERCISES[eid]
        own = e.key()
        assert len(own) != len(key) or ex.judge(own, key, e.rel_tol, e.abs_tol, e.period, e.sign, e.mode) == "wrong"
        for v in key:
            if v:
                assert f"{v:.6e}"[:8] not in package, (eid, v)


def test_released_notebooks_hold_no_solution_and_no_hidden_test(graded):
    root, made, keys, _ = graded
    for assignment, source in zip(made.assignments, made.notebooks):
        released = root / "release" / assignment / source.name
        text = released.read_text(encoding="utf-8")
        assert "HIDDEN TESTS" not in text and "_fogbook_judge" not in text and "BEGIN SOLUTION" not in text
        for eid, key in keys.items():
            if ex.EXERCISES[eid].sheet == assignment:
                assert not [v for v in key if v and repr(v) in text], eid
        src = nbformat.read(source, as_version=4)
        for cell in src.cells:
            if cell.get("metadata", {}).get("nbgrader", {}).get("solution"):
                for line in _strip_markers(cell.source).splitlines():
                    if line.strip() and not line.startswith("show("):
                        assert line.strip() not in text, (released.name, line)
        nb = nbformat.read(released, as_version=4)
        assert nb.cells[0].source.startswith("**fogbook exercises · graded.**")        # nbgrader's header
        graded_cells = [c for c in nb.cells if c.get("metadata", {}).get("nbgrader", {}).get("grade")]
        assert graded_cells and all("checksum" in c.metadata["nbgrader"] for c in graded_cells)


def test_autograde_put_the_hidden_tests_back(graded):
    root, made, _, _ = graded
    for assignment, source in zip(made.assignments, made.notebooks):
        text = (root / "autograded" / "wrong" / assignment / source.name).read_text(encoding="utf-8")
        assert text.count("BEGIN HIDDEN TESTS") == sum(e.sheet == assignment for e in ex.EXERCISES.values())
        assert "graded: not right for this course's inputs" in text      # the hidden tests' message


def test_course_release_of_a_course_assignment_strips_its_hidden_tests(graded, tmp_path):
    """`fogbook course release --source DIR/source/ch1`, both ways: no hidden test survives."""
    root, made, _, _ = graded
    for use_nbgrader in (True, False):
        out = course.release(tmp_path / str(use_nbgrader), source=root / "source" / "ch1", use_nbgrader=use_nbgrader)
        text = "\n".join(c.source for c in nbformat.read(out.student[0], as_version=4).cells)
        assert "HIDDEN TESTS" not in text and "_fogbook_judge" not in text and "print(describe(" in text
        assert "HIDDEN TESTS" in out.solutions[0].read_text(encoding="utf-8")
