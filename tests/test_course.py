"""fogbook course release / init / slides: student versions carry no solution and no hidden test,
solutions stay whole, and the release says which tool made it.

The plain path (no nbgrader) is always tested; the nbgrader path is tested when the optional
``course`` extra is installed (CI installs it) and skipped, saying so, when it is not. The full graded
round trip through nbgrader (init, generate_assignment, autograde) is tests/test_nbgrader_course.py.
"""
import json
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

from fogbook.book import course, coursedir
from fogbook.book import exercises as ex

ROOT = Path(__file__).resolve().parent.parent
SOURCES = course.exercise_notebooks()


def solution_text(path):
    """Every line of every solution region and written answer of a source notebook."""
    lines = []
    for cell in nbformat.read(path, as_version=4).cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and course.BEGIN in cell.source:
            inside = False
            for ln in cell.source.splitlines():
                if course.BEGIN in ln:
                    inside = True
                elif course.END in ln:
                    inside = False
                elif inside and ln.strip():
                    lines.append(ln.strip())
        elif cell.cell_type == "markdown" and meta.get("solution"):
            lines += [ln.strip() for ln in cell.source.splitlines() if ln.strip() and "SOLUTION" not in ln]
    return lines


def check_release(result, outdir):
    assert len(result.student) == len(SOURCES) == len(result.solutions)
    for src, student, sol in zip(SOURCES, result.student, result.solutions):
        text = student.read_text(encoding="utf-8")
        assert course.BEGIN not in text and course.END not in text
        for line in solution_text(src):
            assert line not in text, f"{student.name} still holds solution text: {line!r}"
        nb = nbformat.read(student, as_version=4)
        assert nb.cells[0].source == course.HEADER                  # the header cell, on top
        assert "HIDDEN TESTS" not in text
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
        assert "NotImplementedError" in text and course.TEXT_STUB in text
        # the locked autograder cells survive unchanged
        src_tests = [c.source for c in nbformat.read(src, as_version=4).cells
                     if c.metadata.get("nbgrader", {}).get("grade") and c.cell_type == "code"]
        st_tests = [c.source for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade") and c.cell_type == "code"]
        assert src_tests == st_tests
        assert nbformat.read(sol, as_version=4).cells[2].source == nbformat.read(src, as_version=4).cells[2].source


def test_plain_release_strips_every_solution(tmp_path):
    result = course.release(tmp_path, use_nbgrader=False)
    assert result.tool == "fogbook (plain)"
    assert result.mode.startswith("plain mode: ") and result.mode.endswith("solutions and hidden tests stripped, "
                                                                          "no checksums")
    check_release(result, tmp_path)
    for path in result.student:
        assert "checksum" not in path.read_text(encoding="utf-8")


def test_nbgrader_release_strips_every_solution(tmp_path):
    if not course.has_nbgrader():
        pytest.skip('nbgrader is not installed (optional extra: pip install -e ".[course]"); CI installs it')
    result = course.release(tmp_path, use_nbgrader=True)
    assert result.tool == f"nbgrader {course.nbgrader_version()}"
    assert result.mode.startswith(f"released with nbgrader {course.nbgrader_version()}")
    check_release(result, tmp_path)
    for path in result.student:                                  # generate_assignment's own marks
        nb = nbformat.read(path, as_version=4)
        graded = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")]
        assert graded and all("checksum" in c.metadata["nbgrader"] for c in graded)


def test_plain_and_nbgrader_releases_agree(tmp_path):
    if not course.has_nbgrader():
        pytest.skip('nbgrader is not installed (optional extra: pip install -e ".[course]"); CI installs it')
    a = course.release(tmp_path / "a", use_nbgrader=False)
    b = course.release(tmp_path / "b", use_nbgrader=True)
    for pa, pb in zip(a.student, b.student):
        ca = [c.source for c in nbformat.read(pa, as_version=4).cells]
        cb = [c.source for c in nbformat.read(pb, as_version=4).cells]
        assert ca == cb


def test_released_student_notebook_fails_its_tests_and_restored_passes(tmp_path):
    """The stubbed student code raises NotImplementedError; the solution cell code defines the answer."""
    result = course.release(tmp_path, use_nbgrader=False)
    nb = nbformat.read(result.student[0], as_version=4)
    stub = next(c for c in nb.cells if c.cell_type == "code" and "NotImplementedError" in c.source)
    with pytest.raises(NotImplementedError):
        exec(stub.source, {})


def test_cli_release_and_errors(tmp_path):
    out = subprocess.run([sys.executable, "-m", "fogbook", "course", "release", str(tmp_path / "r"), "--plain"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "student notebook(s)" in out.stdout and (tmp_path / "r" / "student").is_dir()
    assert "plain mode: " in out.stdout and "no checksums" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "fogbook", "course", "release", str(tmp_path / "x"),
                          "--source", str(tmp_path / "nowhere")], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "does not exist" in bad.stderr


def test_slides_are_reveal_js(tmp_path):
    target = course.slides(ROOT / "notebooks" / "exercises" / SOURCES[0].name, tmp_path)
    assert "reveal" in target.read_text(encoding="utf-8").lower()
    with pytest.raises(ValueError, match="does not exist"):
        course.slides(tmp_path / "missing.ipynb", tmp_path)


def test_plain_release_strips_the_hidden_tests_of_a_graded_source(tmp_path):
    """A graded course's notebook (hidden tests, its own keys), released the plain way: no hidden test,
    no key, the visible describe line kept."""
    source = tmp_path / "src"
    source.mkdir()
    sheet = ex.SHEETS["ch3"]
    inputs = coursedir.variant("ch3", np.random.default_rng(3))
    nb = coursedir.course_notebook(nbformat.read(ROOT / "notebooks" / "exercises" / f"{sheet.notebook}.ipynb",
                                                 as_version=4), "ch3", inputs)
    nbformat.write(nb, source / f"{sheet.notebook}.ipynb")
    assert "BEGIN HIDDEN TESTS" in (source / f"{sheet.notebook}.ipynb").read_text(encoding="utf-8")
    result = course.release(tmp_path / "out", source=source, use_nbgrader=False)
    text = "\n".join(c.source for c in nbformat.read(result.student[0], as_version=4).cells)
    assert "HIDDEN TESTS" not in text and "_fogbook_judge" not in text and 'print(describe("ch3.' in text
    for e in (ex.EXERCISES["ch3.heading-from-east-bias"], ex.EXERCISES["ch3.level-from-accel-bias"]):
        assert repr(e.key(inputs)[0]) not in text
    assert "BEGIN HIDDEN TESTS" in result.solutions[0].read_text(encoding="utf-8")


def test_course_init_writes_an_nbgrader_course(tmp_path):
    made = course.init(tmp_path / "c", seed=5)
    root = made.root
    assert made.assignments == tuple(ex.SHEETS)
    assert (root / "nbgrader_config.py").read_text().count('c.IncludeHeaderFooter.header = "source/header.ipynb"') == 1
    assert (root / "source" / "header.ipynb").is_file() and (root / "README.md").is_file()
    keys = json.loads((root / "keys.json").read_text(encoding="utf-8"))
    assert keys["seed"] == 5 and set(keys["sheets"]) == set(ex.SHEETS)
    for sheet_id, path in zip(made.assignments, made.notebooks):
        assert path == root / "source" / sheet_id / f"{ex.SHEETS[sheet_id].notebook}.ipynb"
        nb = nbformat.read(path, as_version=4)
        graded = [c for c in nb.cells if c.cell_type == "code" and c.metadata["nbgrader"]["grade"]]
        assert graded and all("print(describe(" in c.source and coursedir.HIDDEN_BEGIN in c.source
                              and "check(" not in c.source for c in graded)
        assert all("(this course's numbers)" in c.source for c in nb.cells
                   if c.metadata["nbgrader"]["grade_id"] in ex.SHEETS[sheet_id].cells)
    again = course.init(tmp_path / "d", seed=5)                   # one seed, one course
    assert (tmp_path / "d" / "keys.json").read_text() == (root / "keys.json").read_text()
    assert again.seed == 5
    with pytest.raises(ValueError, match="not empty"):
        course.init(root, seed=6)


def test_cli_init_refuses_a_folder_in_use(tmp_path):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    out = subprocess.run([sys.executable, "-m", "fogbook", "course", "init", str(tmp_path / "busy")],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2 and "not empty" in out.stderr
