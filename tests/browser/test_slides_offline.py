"""`fogbook course slides` reads offline: a chapter notebook's slides, opened from the file system in
Chromium with every network request blocked, are styled by reveal.js from ``slides-assets/`` and hold one
slide per heading (the notebooks' ``slideshow`` metadata, added by tools/slide_tags.py)."""
from __future__ import annotations

from pathlib import Path

import pytest

from fogbook.book import course, slideassets

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def slides_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("slides")
    try:
        slideassets.install(out)
    except RuntimeError as err:
        pytest.skip(f"reveal.js not available offline: {err}")
    return course.slides(ROOT / "notebooks" / "02-Allan-Variance.ipynb", out)


def test_slides_open_offline_with_more_than_one_slide(page, slides_file):
    page.goto(slides_file.as_uri())
    # reveal.js is loaded through require.js (an AMD module, no window.Reveal): wait for its "ready" class
    page.wait_for_function("() => document.querySelector('.reveal.ready') !== null", timeout=30_000)
    count = page.evaluate("document.querySelectorAll('.reveal .slides > section').length")
    assert count > 1, f"{count} slide(s)"
    # reveal.css is applied: the slides are laid out by reveal, not as one page-long column
    assert page.evaluate("getComputedStyle(document.querySelector('.reveal .slides')).position") == "absolute"
    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => document.querySelectorAll('.reveal .slides > section')[1]"
                           ".classList.contains('present')", timeout=5_000)
    page.wait_for_function("() => window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 "
                           "&& document.querySelectorAll('.MathJax, .MathJax_CHTML').length > 0", timeout=30_000)
    assert not page.offline.blocked, f"the slides tried to reach the network: {page.offline.blocked}"
