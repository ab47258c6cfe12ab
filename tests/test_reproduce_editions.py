"""fogbook reproduce of both editions on a tiny notebook folder with a zh/ beside it: the kernels run in
their edition, the pages link to each other page by page, and a figure that draws a missing glyph fails."""
from __future__ import annotations

import contextlib
import io
import json
import re

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from fogbook.book import cli
from fogbook.book import gallery as G
from fogbook.book import reproduce as R

NAME = "01-Edition"
TOFU = "02-Tofu"


def _edition_notebook(title: str):
    return new_notebook(cells=[
        new_markdown_cell(f"# {title}"),
        new_code_cell("%matplotlib inline\nfrom fogbook.language import language\nprint(language())"),
        new_code_cell("from fogbook.viz.style import new_figure\nfig, ax = new_figure()\n_ = ax.set_xlabel('time (s)')"),
    ])


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("editions")
    nbs = root / "notebooks"
    (nbs / "zh").mkdir(parents=True)
    nbformat.write(_edition_notebook("An edition"), nbs / f"{NAME}.ipynb")
    nbformat.write(_edition_notebook("一个版本"), nbs / "zh" / f"{NAME}.ipynb")
    tofu = new_notebook(cells=[new_code_cell(
        "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\nfig, ax = plt.subplots()\n"
        "ax.set_title('陀螺', fontfamily='DejaVu Sans')\nfig.canvas.draw()")])
    nbformat.write(tofu, nbs / "zh" / f"{TOFU}.ipynb")
    return nbs, root / "build"


def _printed(nb_path) -> str:
    nb = json.loads(nb_path.read_text(encoding="utf-8"))
    return "".join("".join(o.get("text", "")) for o in nb["cells"][1]["outputs"])


def test_chinese_edition_runs_in_chinese_and_links_to_the_english_page(folders):
    nbs, build = folders
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        code = cli.main(["reproduce", "--lang", "zh", "--notebooks", str(nbs), "--build", str(build),
                         "--jobs", "1", "--timeout", "120"])
    assert code == 1                                    # the tofu notebook fails
    assert _printed(build / "zh" / "notebooks" / f"{NAME}.ipynb").strip() == "zh"
    result = json.loads((build / "zh" / "results" / f"{TOFU}.json").read_text(encoding="utf-8"))
    assert not result["ok"] and re.search(r"Glyph \d+ .* missing from (current )?font", result["error"])
    page = (build / "zh" / "html" / f"{NAME}.html").read_text(encoding="utf-8")
    assert f'href="../../html/{NAME}.html"' in page and "English edition" in page
    assert G.CJK_FONT_FAMILY in page                    # the page carries its own Chinese glyphs
    index = (build / "zh" / "index.html").read_text(encoding="utf-8")
    assert 'href="../index.html">English edition' in index
    assert not (build / "index.html").exists()          # --lang zh builds no English edition


def test_english_page_links_to_the_chinese_one_when_it_exists(folders):
    nbs, build = folders
    r = R.run_notebook(nbs / f"{NAME}.ipynb", build, timeout=120, edition="en")
    assert r.ok, r.error
    assert _printed(build / "notebooks" / f"{NAME}.ipynb").strip() == "en"
    page = (build / "html" / f"{NAME}.html").read_text(encoding="utf-8")
    assert f'href="../zh/html/{NAME}.html"' in page and "中文版" in page


def test_edition_links_and_names():
    assert G.edition_href("en", "html/a.html", depth=1) == "../zh/html/a.html"
    assert G.edition_href("zh", "html/a.html", depth=1) == "../../html/a.html"
    assert G.edition_href("en", "index.html") == "zh/index.html"
    with pytest.raises(ValueError, match="edition must be one of"):
        G.other_edition("fr")
    assert G.cjk_font_css("no Chinese here") == ""


def test_chinese_written_as_character_references_gets_the_font_too():
    """nbconvert 7.1 writes a notebook's Chinese as character references (&#38464;&#34746; for 陀螺): the page
    needs the font as much as when the characters stand as they are, subset to the same glyphs."""
    direct, escaped = G.cjk_font_css("<h1>陀螺</h1>"), G.cjk_font_css("<h1>&#38464;&#34746;</h1>")
    assert G.CJK_FONT_FAMILY in escaped and escaped == direct


def test_lang_option_is_checked(folders):
    nbs, build = folders
    with pytest.raises(ValueError, match="lang must be one of"):
        R.reproduce_editions(nbs, build, lang="fr")
    with pytest.raises(R.UnknownNotebookError, match="no notebook matches"):
        R.reproduce_editions(nbs, build, lang="zh", only=["nothing-like-this"])


def test_both_editions_share_one_pool(folders, tmp_path):
    """--lang all runs the two editions' notebooks as one queue (one count, each line tagged with its
    edition) and still writes each edition's own gallery and ledger."""
    nbs, _ = folders
    build = tmp_path / "both"
    buf = io.StringIO()
    with contextlib.redirect_stderr(io.StringIO()):
        reports = R.reproduce_editions(nbs, build, lang="all", jobs=2, timeout=120, out=buf)
    assert [r.edition for r in reports] == ["en", "zh"]
    progress = [ln for ln in buf.getvalue().splitlines() if ln.startswith("[")]
    assert sorted(ln.split("]")[0] for ln in progress) == ["[1/3", "[2/3", "[3/3"]
    assert sum(" en " in ln for ln in progress) == 1 and sum(" zh " in ln for ln in progress) == 2
    assert (build / "index.html").is_file() and (build / "zh" / "index.html").is_file()
    assert reports[1].failed == [TOFU] and reports[0].failed == []
