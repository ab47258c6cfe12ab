"""Every notebook meets the opening-cell standard and keeps the claim ledger honest (static checks).

* The opening cell (../shared/NOTEBOOK_STANDARD.md) carries a bilingual title (CJK characters),
  "Learning objectives", "Prerequisites" and "Time".
* Every ``Claim(...)`` in a code cell names its ``source`` as a literal (``"book-text"``,
  ``"book-heading"`` or ``"fogbook"``; a book source with its ``location``), and a ``book_value`` is a
  literal number with its ``book_ref`` — never an expression computed by fogbook (the constructor also
  checks it against ``fogbook/book/book_values.csv``).
* No ``evaluate`` call passes a literal verdict (a string criterion or ``verdict=``).
* Notebook 00's text names only notebooks and fogbook paths that exist.
* An explorer that gives both a static figure and a widget shows the static figure first (the widget's
  first slider move would otherwise lay the figure out again: ``fogbook.viz.explorer``).

These are static scans of the notebook JSON (no kernel): the code cells are parsed with ``ast``
after dropping IPython magics.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CJK = re.compile(r"[\u3400-\u4dbf\u4e00-\u9fff]")
OPENING_PARTS = ("Learning objectives", "Prerequisites", "Time")
#: the sources a claim may name (fogbook.book.claims.SOURCES)
SOURCES = ("book-text", "book-heading", "fogbook")


def _cells(path: Path):
    return nbformat.read(path, as_version=4).cells


def _code_tree(source: str) -> ast.Module:
    lines = [("pass  # " + line) if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()]
    return ast.parse("\n".join(lines))


def _is_name(node, name: str) -> bool:
    return (isinstance(node, ast.Name) and node.id == name) or (isinstance(node, ast.Attribute) and node.attr == name)


def claim_calls(path: Path):
    """(cell index, ast.Call) of every ``Claim(...)`` in the notebook's code cells."""
    for i, cell in enumerate(_cells(path)):
        if cell.cell_type != "code":
            continue
        for node in ast.walk(_code_tree(cell.source)):
            if isinstance(node, ast.Call) and _is_name(node.func, "Claim"):
                yield i, node


def _literal(node) -> bool:
    """A number or string literal (a negative number included), not an expression."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        node = node.operand
    return isinstance(node, ast.Constant)


def claim_problems(i: int, call: ast.Call) -> list[str]:
    """What is wrong with one Claim(...) call, judged from its source."""
    where = f"cell {i}, line {call.lineno}"
    kw = {k.arg: k.value for k in call.keywords if k.arg}
    problems = []
    if len(call.args) > 4:
        problems.append(f"{where}: pass source, location, book_value ... by keyword, not by position")
    source = kw.get("source")
    if not (isinstance(source, ast.Constant) and source.value in SOURCES):
        problems.append(f"{where}: source= must be one of {SOURCES} as a literal")
    elif source.value != "fogbook" and "location" not in kw:
        problems.append(f"{where}: a {source.value} claim needs location= (where in the book)")
    book_value = kw.get("book_value")
    if book_value is not None and not (isinstance(book_value, ast.Constant) and book_value.value is None):
        if not _literal(book_value):
            problems.append(f"{where}: book_value must be the number printed in the book, written as a literal "
                            "(never computed by fogbook)")
        ref = kw.get("book_ref")
        if ref is None or (isinstance(ref, ast.Constant) and not str(ref.value).strip()):
            problems.append(f"{where}: a book_value needs book_ref (where the book prints it)")
    return problems


def literal_verdicts(path: Path) -> list[str]:
    found = []
    for i, cell in enumerate(_cells(path)):
        if cell.cell_type != "code":
            continue
        for node in ast.walk(_code_tree(cell.source)):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "evaluate"):
                continue
            kw = {k.arg: k.value for k in node.keywords if k.arg}
            criterion = kw.get("criterion", node.args[1] if len(node.args) > 1 else None)
            if "verdict" in kw or (isinstance(criterion, (ast.Constant, ast.JoinedStr, ast.IfExp))
                                   and not (isinstance(criterion, ast.Constant) and criterion.value is None)):
                found.append(f"cell {i}, line {node.lineno}: evaluate() with a literal verdict")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_opening_cell_has_bilingual_title_objectives_prerequisites_time(path):
    first = _cells(path)[0]
    assert first.cell_type == "markdown", "the opening cell must be markdown"
    title = next((line for line in first.source.splitlines() if line.startswith("#")), "")
    assert CJK.search(title), f"title {title!r} has no Chinese (bilingual title)"
    missing = [part for part in OPENING_PARTS if part not in first.source]
    assert not missing, f"opening cell lacks {missing}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_claim_names_its_source_and_only_printed_book_values(path):
    problems = [p for i, call in claim_calls(path) for p in claim_problems(i, call)]
    assert problems == []


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_literal_verdicts(path):
    assert literal_verdicts(path) == []


def _explorer_calls(path: Path, method: str) -> dict[str, int]:
    """Name -> index of the first code cell calling ``name.<method>(...)``."""
    found: dict[str, int] = {}
    for i, cell in enumerate(_cells(path)):
        if cell.cell_type != "code":
            continue
        for node in ast.walk(_code_tree(cell.source)):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == method
                    and isinstance(node.func.value, ast.Name)):
                found.setdefault(node.func.value.id, i)
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_static_figure_comes_before_the_widget_of_the_same_explorer(path):
    static, live = _explorer_calls(path, "static_figure"), _explorer_calls(path, "widget")
    late = {name: (static[name], live[name]) for name in static.keys() & live.keys() if static[name] > live[name]}
    assert not late, f"{path.name}: static_figure() after widget() (cells) for {late}"


def test_notebook_00_names_only_existing_notebooks_and_paths():
    nb00 = ROOT / "notebooks" / "00-Getting-Started.ipynb"
    text = "\n".join(c.source for c in _cells(nb00) if c.cell_type == "markdown")
    stems = {p.stem for p in NOTEBOOKS}
    named = set(re.findall(r"\b(\d\d[a-z]?-[A-Z][A-Za-z0-9-]*[A-Za-z0-9])\b", text))
    assert named <= stems, f"notebook 00 names notebooks that do not exist: {sorted(named - stems)}"
    paths = set(re.findall(r"`(fogbook/[\w/.]*)`", text))
    assert paths, "notebook 00 should map the package"
    for p in paths:
        assert (ROOT / p).exists(), f"notebook 00 names {p}, which does not exist"
    for bare in re.findall(r"`fogbook/[\w/]*`, ((?:`[\w.]+\.py`, )*`[\w.]+\.py`)", text):
        for module in re.findall(r"`([\w.]+\.py)`", bare):
            assert (ROOT / "fogbook" / module).exists(), f"notebook 00 names fogbook/{module}, which does not exist"


# ------------------------------------------------------------------ the scanners themselves
def _notebook(tmp_path, *sources):
    opening = nbformat.v4.new_markdown_cell("# t · 标题\nLearning objectives Prerequisites Time")
    nb = nbformat.v4.new_notebook(cells=[opening] + [nbformat.v4.new_code_cell(s) for s in sources])
    path = tmp_path / "99-Test.ipynb"
    nbformat.write(nb, path)
    return path


def test_scanner_flags_missing_sources_computed_book_values_and_literal_verdicts(tmp_path):
    path = _notebook(tmp_path,
                     "%matplotlib inline\nc = Claim('1.2', 's', 'q', 'c', 'fogbook')\nc.evaluate(0.5, 'holds')",
                     "c = Claim('1.2', 's', 'q', 'c', source='book-text', book_value=x, book_ref='')\n"
                     "c.evaluate(1, verdict='holds')",
                     "c = Claim('1.2', 's', 'q', 'c', source='book-text', location='eq. 1-6', book_value=-0.5, "
                     "book_ref='eq. 1-6')\nc.evaluate(1, within(1, rel=.1, why='w'))",
                     "c = Claim('1.2', 's', 'q', 'c', source='fogbook', kind='model-check')\n"
                     "c.evaluate(1, 'holds' if ok else 'no')",
                     "c = Claim('1.2', 's', 'q', 'c', source='guess', book_value=None)")
    problems = [p for i, call in claim_calls(path) for p in claim_problems(i, call)]
    assert [p.split(",")[0] for p in problems] == ["cell 1", "cell 1", "cell 2", "cell 2", "cell 2", "cell 5"]
    assert "by keyword" in problems[0] and "needs location" in problems[2] and "literal" in problems[3]
    assert "book_ref" in problems[4] and "source= must be" in problems[5]
    assert [v.split(",")[0] for v in literal_verdicts(path)] == ["cell 1", "cell 2", "cell 4"]