"""The bilingual glossary (``data/glossary.csv``): Chinese term, English term, symbol, units, where taught.

Columns: ``chinese, english, symbol, si_unit, quoted_unit, notebook, book_section``. Rendered as
``notebooks/Appendix-A-Glossary.ipynb`` and in the gallery; a test checks that every Chinese term in
a notebook heading is in it and that every row's notebook exists.
"""
from __future__ import annotations

import csv
import html
import re
from dataclasses import dataclass
from pathlib import Path

from .paths import resource

__all__ = ["COLUMNS", "Term", "glossary_path", "load_glossary", "markdown_table", "html_table", "heading_terms"]

COLUMNS = ("chinese", "english", "symbol", "si_unit", "quoted_unit", "notebook", "book_section")
_CJK = re.compile(r"[\u3400-\u9fff]")


@dataclass(frozen=True)
class Term:
    """One glossary row.

    Attributes
    ----------
    chinese : str
        The Chinese term, as the book writes it.
    english : str
        Its English rendering.
    symbol : str
        Its symbol in the notebooks ("" when none).
    si_unit : str
        Its SI unit ("" when none).
    quoted_unit : str
        The unit it is usually quoted in (a datasheet unit such as deg/sqrt(h); "" when none).
    notebook : str
        The notebook (file stem) that teaches it ("" when none).
    book_section : str
        The book section it belongs to ("1.2.4"; "" when none).
    """

    chinese: str
    english: str
    symbol: str
    si_unit: str
    quoted_unit: str
    notebook: str
    book_section: str


def glossary_path() -> Path:
    """Where the glossary is: the installed package's copy of ``data/glossary.csv``, else the checkout's.

    Returns
    -------
    pathlib.Path
        The CSV file.

    Raises
    ------
    FileNotFoundError
        If neither holds it (see :func:`fogbook.data.resource`).
    """
    return resource("data/glossary.csv")


def load_glossary(path: str | Path | None = None) -> list[Term]:
    """Read and check the glossary.

    Parameters
    ----------
    path : path, optional
        The CSV file; default ``data/glossary.csv``.

    Returns
    -------
    list of Term
        The rows in file order.

    Raises
    ------
    ValueError
        For a malformed row, naming its line: a wrong header or number of columns, a row without a Chinese
        and an English term, or a duplicate term.
    """
    path = Path(path) if path is not None else glossary_path()
    with path.open(encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != COLUMNS:
            raise ValueError(f"{path} line 1: header must be {','.join(COLUMNS)}, got {header}")
        terms, seen = [], set()
        for lineno, row in enumerate(reader, start=2):
            if not any(cell.strip() for cell in row):
                continue
            if len(row) != len(COLUMNS):
                raise ValueError(f"{path} line {lineno}: expected {len(COLUMNS)} columns, got {len(row)}")
            term = Term(*(cell.strip() for cell in row))
            if not _CJK.search(term.chinese) or not term.english:
                raise ValueError(f"{path} line {lineno}: needs a Chinese and an English term, got {row[:2]}")
            if term.chinese in seen:
                raise ValueError(f"{path} line {lineno}: duplicate term {term.chinese!r}")
            seen.add(term.chinese)
            terms.append(term)
    return terms


def _cells(t: Term) -> list[str]:
    section = f"§{t.book_section}" if t.book_section else ""
    return [t.chinese, t.english, t.symbol, t.si_unit, t.quoted_unit, t.notebook, section]


_HEAD = ["中文", "English", "symbol", "SI unit", "unit quoted", "notebook", "book"]


def markdown_table(terms: list[Term]) -> str:
    """The glossary as a Markdown table (notebook name linked to the notebook).

    Parameters
    ----------
    terms : list of Term
        The rows (:func:`load_glossary`).

    Returns
    -------
    str
        The table, header row first.
    """
    rows = ["| " + " | ".join(_HEAD) + " |", "|" + "---|" * len(_HEAD)]
    for t in terms:
        cells = _cells(t)
        cells[5] = f"[{t.notebook}]({t.notebook}.ipynb)"
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


def html_table(terms: list[Term], *, link=lambda nb: f"notebooks/{nb}.html") -> str:
    """The glossary as an HTML table fragment (notebook names linked with ``link``).

    Parameters
    ----------
    terms : list of Term
        The rows (:func:`load_glossary`).
    link : callable
        Notebook name → the URL its cell links to.

    Returns
    -------
    str
        A ``<table>`` element.
    """
    head = "".join(f"<th>{html.escape(h)}</th>" for h in _HEAD)
    body = []
    for t in terms:
        cells = [html.escape(c) for c in _cells(t)]
        cells[5] = f'<a href="{html.escape(link(t.notebook))}">{cells[5]}</a>'
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    return f"<table class='glossary'><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def heading_terms(markdown: str) -> list[str]:
    """The Chinese parts of the Markdown headings in ``markdown`` (text after '·' or any CJK run).

    Parameters
    ----------
    markdown : str
        Markdown text (a notebook's cells joined).

    Returns
    -------
    list of str
        The Chinese terms of its headings, in order.
    """
    parts = []
    for line in markdown.splitlines():
        if not line.lstrip().startswith("#"):
            continue
        for run in re.findall(r"[\u3400-\u9fff][\u3400-\u9fff0-9A-Za-z()（）、，,/\- ]*", line):
            run = run.strip(" -,/，、")
            if run:
                parts.append(run)
    return parts
