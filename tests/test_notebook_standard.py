"""Every notebook meets the opening-cell standard and keeps the claim ledger honest (static checks).

* The opening cell (../shared/NOTEBOOK_STANDARD.md) carries a bilingual title (CJK characters),
  "Learning objectives", "Prerequisites" and "Time".
* Every ``Claim(...)`` in a code cell is either ``kind="model-check"`` or, when it gives a
  ``book_value`` other than ``None``, says where in the book that value comes from (``book_ref``):
  a book value is the book's own number, never our input or fit.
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
#: position of book_value among Claim's positional parameters (section, statement, quantity, condition, book_value)
BOOK_VALUE_POSITION = 4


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


def claim_problems(i: int, call: ast.Call) -> list[str]:
    """What is wrong with one Claim(...) call, judged from its source."""
    kw = {k.arg: k.value for k in call.keywords if k.arg}
    kind = kw.get("kind")
    if isinstance(kind, ast.Constant) and kind.value == "model-check":
        return []
    book_value = kw.get("book_value", call.args[BOOK_VALUE_POSITION] if len(call.args) > BOOK_VALUE_POSITION
                     else None)
    if book_value is None or (isinstance(book_value, ast.Constant) and book_value.value is None):
        return []  # "stated without a number"
    ref = kw.get("book_ref")
    if ref is None or (isinstance(ref, ast.Constant) and not str(ref.value).strip()):
        return [f"cell {i}, line {call.lineno}: a book claim with a book_value but no book_ref "
                f"(say where the book gives it, or make it kind='model-check')"]
    return []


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
def test_every_book_value_is_the_books_or_the_claim_is_a_model_check(path):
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


def test_scanner_flags_an_unreferenced_book_value_and_literal_verdicts(tmp_path):
    path = _notebook(tmp_path,
                     "%matplotlib inline\nc = Claim('1.2', 's', 'q', 'c', 0.5)\nc.evaluate(0.5, 'holds')",
                     "c = Claim('1.2', 's', 'q', 'c', book_value=x, book_ref='')\nc.evaluate(1, verdict='holds')",
                     "c = Claim('1.2', 's', 'q', 'c', book_value=0.5, book_ref='eq. 1-6')\n"
                     "c.evaluate(1, within(1, rel=.1))",
                     "c = Claim('1.2', 's', 'q', 'c', kind='model-check')\nc.evaluate(1, 'holds' if ok else 'no')",
                     "c = Claim('1.2', 's', 'q', 'c', book_value=None)")
    problems = [p for i, call in claim_calls(path) for p in claim_problems(i, call)]
    assert len(problems) == 2 and problems[0].startswith("cell 1") and problems[1].startswith("cell 2")
    assert [v.split(",")[0] for v in literal_verdicts(path)] == ["cell 1", "cell 2", "cell 4"]
