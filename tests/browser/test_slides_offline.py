"""`fogbook course slides` reads offline: every chapter notebook's slides, opened from the file system in
Chromium with every network request blocked, are styled by reveal.js from ``slides-assets/`` and hold one
slide per heading (the notebooks' ``slideshow`` metadata, added by tools/slide_tags.py).

All decks are built once into one folder (one copy of the assets, as a lecturer's ``slides/`` folder would
hold them); each is then opened in a fresh page. A deck must show as many top-level slides as its notebook
has cells tagged ``slide`` (more than one), be laid out by reveal.css, step to its second slide, and, where
its markdown holds TeX (``$``), have MathJax typeset it from the local copy — without one request leaving
the machine.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from fogbook.book import course, slideassets

ROOT = Path(__file__).resolve().parents[2]
CHAPTERS = sorted((ROOT / "notebooks").glob("[0-9][0-9]*.ipynb"))


def _tagged_slides(path: Path) -> int:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return sum(c["metadata"].get("slideshow", {}).get("slide_type") == "slide" for c in nb["cells"])


def _has_tex(path: Path) -> bool:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return any("$" in "".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


@pytest.fixture(scope="module")
def decks(tmp_path_factory):
    out = tmp_path_factory.mktemp("slides")
    try:
        slideassets.install(out)
    except RuntimeError as err:
        pytest.skip(f"reveal.js not available offline: {err}")
    return {p.stem: course.slides(p, out) for p in CHAPTERS}


def test_every_chapter_notebook_is_in_the_deck_set():
    assert len(CHAPTERS) >= 17 and all(_tagged_slides(p) > 1 for p in CHAPTERS), \
        {p.stem: _tagged_slides(p) for p in CHAPTERS}


@pytest.mark.parametrize("notebook", CHAPTERS, ids=[p.name.split("-", 1)[0] for p in CHAPTERS])
def test_slides_open_offline_with_one_slide_per_tagged_heading(page, decks, notebook):
    page.goto(decks[notebook.stem].as_uri())
    # reveal.js is loaded through require.js (an AMD module, no window.Reveal): wait for its "ready" class
    page.wait_for_function("() => document.querySelector('.reveal.ready') !== null", timeout=30_000)
    count = page.evaluate("document.querySelectorAll('.reveal .slides > section').length")
    assert count == _tagged_slides(notebook) > 1, f"{count} slide(s), {_tagged_slides(notebook)} tagged"
    # reveal.css is applied: the slides are laid out by reveal, not as one page-long column
    assert page.evaluate("getComputedStyle(document.querySelector('.reveal .slides')).position") == "absolute"
    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => document.querySelectorAll('.reveal .slides > section')[1]"
                           ".classList.contains('present')", timeout=5_000)
    if _has_tex(notebook):
        page.wait_for_function("() => window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 "
                               "&& document.querySelectorAll('.MathJax, .MathJax_CHTML').length > 0",
                               timeout=30_000)
    assert not page.offline.blocked, f"the slides tried to reach the network: {page.offline.blocked}"
