"""Slides: tools/slide_tags.py adds only slide metadata to heading cells, the chapter notebooks carry it, and
`fogbook course slides` loads reveal.js, jQuery, require.js and MathJax from copies beside the slides
(tests/browser/test_slides_offline.py opens them offline in Chromium)."""
import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


tags = _load("slide_tags")


def test_tagging_adds_only_slide_metadata_to_heading_cells():
    nb = {"cells": [{"cell_type": "markdown", "metadata": {}, "source": ["# Title\n", "text"]},
                    {"cell_type": "markdown", "metadata": {}, "source": "plain text"},
                    {"cell_type": "code", "metadata": {"tags": ["x"]}, "source": "# a comment", "outputs": [1],
                     "execution_count": 3},
                    {"cell_type": "markdown", "metadata": {"slideshow": {"slide_type": "skip"}}, "source": "## kept"}],
          "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    before = json.loads(json.dumps(nb))
    assert tags.tag(nb) == 1 and tags.tag(nb) == 0          # idempotent
    assert nb["cells"][0]["metadata"] == {"slideshow": {"slide_type": "slide"}}
    nb["cells"][0]["metadata"] = {}
    assert nb == before


def test_chapter_notebooks_have_a_slide_type_at_every_heading():
    skip = set(tags.DEFAULT_SKIP.split(","))
    for path in tags.chapter_notebooks(ROOT / "notebooks", skip):
        nb = json.loads(path.read_text(encoding="utf-8"))
        assert not tags.untagged_headings(nb), f"{path.name}: run python tools/slide_tags.py"


def test_slides_use_the_local_copies(tmp_path):
    from fogbook.book import course, slideassets

    try:
        slideassets.install(tmp_path)
    except RuntimeError as err:
        pytest.skip(f"reveal.js not available: {err}")
    for folder in ("reveal.js", "jquery", "requirejs"):
        assert (tmp_path / "slides-assets" / folder / "package.json").is_file()
    assert (tmp_path / "slides-assets" / "reveal.js" / "LICENSE").is_file()
    assert (tmp_path / "slides-assets" / "jquery" / "LICENSE.txt").is_file()
    html = course.slides(ROOT / "notebooks" / "02-Allan-Variance.ipynb", tmp_path).read_text(encoding="utf-8")
    urls = slideassets.urls()
    for key in ("jquery_url", "require_js_url", "mathjax_url"):
        path = urls[key].split("?")[0]
        assert path in html and (tmp_path / path).is_file(), path
    for part in ("dist/reveal.js", "dist/reveal.css", "dist/theme/white.css", "plugin/notes/notes.js"):
        assert f"{urls['reveal_url_prefix']}/{part}" in html and (tmp_path / urls["reveal_url_prefix"] / part).is_file()
    assert not re.search(r'(src|href)="https?://[^"]*(reveal|jquery|require|mathjax)', html, re.I)
    assert "unpkg.com" not in html and "cdnjs" not in html and "cdn.jsdelivr" not in html
    assert html.count('<section') > 2                        # more than one slide (the sections nest)
