"""The API reference (``fogbook.book.apidoc``): grouped by the architecture's layers, every public object on its
module's page, book sections linked to existing notebook pages, and nothing loaded from the network.

One Sphinx build into a temporary folder serves every page check (module-scoped fixture); the grouping and the
section look-up are checked without Sphinx against independent sources: the layer rule of
``tests/test_architecture.py`` (its own hand-kept module list, not ``ARCHITECTURE.md`` that apidoc parses) and
rows of ``data/glossary.csv`` read here with ``csv``.
"""
from __future__ import annotations

import csv
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from fogbook.book import apidoc
from fogbook.book.reproduce import install_mathjax
from test_architecture import LAYERS, layer_of

ROOT = Path(__file__).resolve().parents[1]


class _Assets(HTMLParser):
    """Every script ``src``, stylesheet ``href`` and element ``id`` of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.scripts: list[str] = []
        self.styles: list[str] = []
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "script" and attrs.get("src"):
            self.scripts.append(attrs["src"])
        if tag == "link" and "stylesheet" in (attrs.get("rel") or ""):
            self.styles.append(attrs["href"])
        if tag == "a" and attrs.get("href"):
            self.links.append(attrs["href"])


def _parse(page: Path) -> _Assets:
    parser = _Assets()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser


@pytest.fixture(scope="module")
def api(tmp_path_factory):
    build = tmp_path_factory.mktemp("build")
    result = apidoc.build_api(build / "api", install_mathjax(build))
    return build, result


def test_layers_follow_the_architecture() -> None:
    """apidoc reads ARCHITECTURE.md; the house test keeps its own list: both put every module in the same layer."""
    layers = apidoc.module_layers()
    assert list(layers) == list(LAYERS)
    for layer, modules in layers.items():
        for name in modules:
            inner = name.split(".", 1)[1] if "." in name else "__init__"
            assert layer_of(inner) == layer, name


def test_sections_map_to_the_glossary_notebooks() -> None:
    """Each glossary row's section finds its notebook; a deeper section falls back to its glossary parent; a
    section the glossary lacks falls back to its chapter's notebooks in the gallery table."""
    with (ROOT / "data" / "glossary.csv").open(encoding="utf-8", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["book_section"] and r["notebook"]]
    table = apidoc.section_notebooks()
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    for row in rows:
        assert row["notebook"] in apidoc.notebooks_for(row["book_section"], table, notebooks)
    assert apidoc.notebooks_for("1.2.4.9", table, notebooks) == apidoc.notebooks_for("1.2.4", table, notebooks)
    assert "1.9" not in table and "1" not in table          # so the next line exercises the chapter fallback
    assert apidoc.notebooks_for("1.9", table, notebooks) == [nb for nb in notebooks if nb[:2] in ("01", "02", "03",
                                                                                                "04")]


def test_warnings_are_counted_one_per_message() -> None:
    """A docutils message that quotes the offending text over several lines is one warning (planted stream)."""
    stream = ("\x1b[91m/x/a.py:docstring of a.f:3: WARNING: Title underline too short.\x1b[39;49;00m\n"
              "Title\n---\n"
              "/x/b.py:docstring of b:20: ERROR: Malformed table.\nText in column margin in table line 10.\n")
    entries = apidoc._warning_entries(stream)
    assert len(entries) == 2
    assert entries[0].startswith("/x/a.py") and "\x1b" not in entries[0] and entries[1].endswith("line 10.")


def test_every_public_object_has_its_entry(api) -> None:
    build, result = api
    assert result.index.is_file()
    missing = []
    for module in result.modules:
        page = build / "api" / f"{module}.html"
        ids = _parse(page).ids if page.is_file() else set()
        missing += [f"{module}.{name}" for name, _ in apidoc.public_objects(module) if f"{module}.{name}" not in ids]
    assert not missing, f"{len(missing)} public objects missing from build/api: {missing}"
    assert set(result.modules) == set(apidoc.public_modules())


def test_pages_load_nothing_from_the_network(api) -> None:
    """No script or stylesheet over http(s); every local one exists (MathJax included, on the page with maths)."""
    build, _ = api
    remote, absent = [], []
    for page in sorted((build / "api").glob("*.html")):
        assets = _parse(page)
        for url in assets.scripts + assets.styles:
            if re.match(r"(https?:)?//", url):
                remote.append(f"{page.name}: {url}")
            elif not (page.parent / url.split("?")[0]).is_file():
                absent.append(f"{page.name}: {url}")
    assert not remote and not absent, (remote, absent)
    allan = _parse(build / "api" / "fogbook.allan.html")
    assert any(src.split("?")[0].endswith("mathjax/MathJax.js") for src in allan.scripts)


def test_book_sections_link_to_notebook_pages(api) -> None:
    """The allan page links Book §1.2 to notebook 02's page, and every notebook link names an existing notebook."""
    build, _ = api
    notebooks = {p.stem for p in (ROOT / "notebooks").glob("*.ipynb")}
    bad = []
    for page in (build / "api").glob("*.html"):
        for href in _parse(page).links:
            match = re.fullmatch(r"\.\./html/(.+)\.html", href)
            if match and match.group(1) not in notebooks:
                bad.append(f"{page.name}: {href}")
    assert not bad, bad
    assert "../html/02-Allan-Variance.html" in _parse(build / "api" / "fogbook.allan.html").links
