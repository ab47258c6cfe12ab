"""The ``fogbook reproduce`` pages read offline: loaded from the file system in Chromium with every
network request blocked, the maths renders (MathJax from build/mathjax), widget cells show a note
instead of a dead widget, the claim table links back to its notebook and fits an 800 px screen, and
the gallery's figure links open a figure page."""
from __future__ import annotations

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from fogbook.book import reproduce as R

NAME = "02-Offline-Example"


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    root = tmp_path_factory.mktemp("offline")
    nbs = root / "notebooks"
    nbs.mkdir()
    nb = new_notebook(cells=[
        new_markdown_cell("# Offline example · 离线示例\n\nThe Allan variance $\\sigma^2(\\tau) = N^2/\\tau$ (eq. 1-4)."),
        new_code_cell("%matplotlib inline\nimport matplotlib.pyplot as plt\nimport ipywidgets as w\n"
                      "from fogbook.book.claims import Claim, within"),
        new_code_cell("fig, ax = plt.subplots()\n_ = ax.plot([0, 1], [1, 0])\nplt.show()"),
        new_code_cell("w.FloatSlider(value=1.0, description='a slider with a long label (units)')"),
        new_code_cell("c = Claim('1.2', 'A claim with a rather long statement that must wrap on a narrow screen "
                      "instead of pushing the table sideways.', 'a quantity', 'a condition', source='book-text', "
                      "location='§1.2.2, eq. 1-4')\nprint(c.evaluate(4.0, within(4, rel=0.01, why='exact arithmetic')))"),
    ], metadata={"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}})
    nbformat.write(nb, nbs / f"{NAME}.ipynb")
    report = R.reproduce(nbs, root / "build", timeout=120, out=open(root / "log.txt", "w"))
    assert report.ok, (root / "log.txt").read_text()
    return root / "build"


def test_notebook_page_renders_maths_offline(page, build):
    page.goto((build / "html" / f"{NAME}.html").as_uri())
    page.wait_for_function("() => window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 "
                           "&& document.querySelectorAll('.MathJax_CHTML, .mjx-chtml, .MathJax').length > 0",
                           timeout=30_000)
    assert not page.offline.blocked, f"the page tried to reach the network: {page.offline.blocked}"
    text = page.inner_text("body")
    assert "interactive widget" in text and "Error displaying widget" not in text


def test_claims_page_links_and_fits_800px(page, build):
    page.set_viewport_size({"width": 800, "height": 900})
    page.goto((build / "claims.html").as_uri())
    assert not page.offline.blocked
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= 800, f"claims.html is {width} px wide at an 800 px window"
    href = page.get_attribute("table a[href*='html/']", "href")
    assert href and href.startswith(f"html/{NAME}.html")


def test_gallery_figure_links_open_a_figure_page(page, build):
    page.set_viewport_size({"width": 800, "height": 900})
    page.goto((build / "index.html").as_uri())
    assert page.evaluate("document.documentElement.scrollWidth") <= 800
    page.click(f"a[href='figures/{NAME}/index.html'] >> nth=0")
    assert page.url.endswith(f"figures/{NAME}/index.html")
    assert page.locator("figure img").count() >= 1
    assert not page.offline.blocked
