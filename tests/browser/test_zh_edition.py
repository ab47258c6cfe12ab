"""The Chinese edition in a real Chromium that has no CJK font of its own: no glyph may draw as a box.

Chromium here runs with a fontconfig that lists only DejaVu (the machine's own Noto CJK is hidden), so
the Chinese can only come from fogbook's packaged font: JupyterLab gets it through its custom CSS
(:func:`fogbook.book.i18n.install_lab_font`, see conftest), an offline page of ``fogbook reproduce``
embeds a subset of it (:func:`fogbook.book.gallery.cjk_font_css`). The check is screenshot-free: each
distinct Chinese character of the page is drawn on a canvas in the page's own font and compared with
the drawing of a code point no font has (U+10FFFD, which gives the missing-glyph box); a character
that draws the same is tofu. A control element restricted to DejaVu Sans must come out as tofu, so
the check is known to see boxes in this browser.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from fogbook.book import reproduce as R

from .conftest import CHROMIUM_ARGS, OUT, ROOT, TOKEN, Offline
from .test_notebooks_in_browser import shut_down_kernels

NOTEBOOK = "02-Allan-Variance"
DEJAVU = Path("/usr/share/fonts/truetype/dejavu")

_TOFU_CHECK = """async (selector) => {
  await document.fonts.ready;
  const els = [...document.querySelectorAll(selector)];
  const text = els.map(e => e.innerText).join("");
  const chars = [...new Set([...text].filter(c => /[\\u3400-\\u9fff]/.test(c)))];
  if (!els.length) return {n: 0, missing: [], family: ""};
  const family = getComputedStyle(els[0]).fontFamily;
  await document.fonts.load(`24px ${family}`, chars.join(""));
  const canvas = document.createElement("canvas");
  canvas.width = 40; canvas.height = 40;
  const ctx = canvas.getContext("2d", {willReadFrequently: true});
  const draw = (c) => { ctx.clearRect(0, 0, 40, 40); ctx.font = `24px ${family}`; ctx.fillText(c, 4, 30);
                        return Array.from(ctx.getImageData(0, 0, 40, 40).data).join(","); };
  const box = draw("\\u{10FFFD}");
  return {n: chars.length, missing: chars.filter(c => draw(c) === box), family, latin_differs: draw("A") !== box};
}"""


@pytest.fixture(scope="module")
def cjk_free_browser(chromium, playwright_session, tmp_path_factory):
    """A Chromium whose fontconfig knows DejaVu only: no system CJK font (launched from the session's one
    Playwright, beside the other tests' browser)."""
    if not DEJAVU.is_dir():
        pytest.skip(f"the fontconfig of this test lists {DEJAVU}, which this machine lacks")
    tmp = tmp_path_factory.mktemp("fontconfig")
    conf = tmp / "fonts.conf"
    conf.write_text(f'<?xml version="1.0"?>\n<fontconfig><dir>{DEJAVU}</dir><cachedir>{tmp / "cache"}</cachedir>'
                    "</fontconfig>\n", encoding="utf-8")
    b = playwright_session.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS,
                                           env={"FONTCONFIG_FILE": str(conf), "HOME": str(tmp)})
    try:
        yield b
    finally:
        b.close()


@pytest.fixture
def zh_page(cjk_free_browser):
    context = cjk_free_browser.new_context(viewport={"width": 1280, "height": 900})
    offline = Offline()
    context.route("**/*", offline)
    pg = context.new_page()
    pg.offline = offline
    try:
        yield pg
    finally:
        context.close()


def _assert_no_tofu(page, selector: str, where: str) -> dict:
    found = page.evaluate(_TOFU_CHECK, selector)
    assert found["latin_differs"], f"{where}: the missing-glyph reference draws like 'A'"
    assert found["n"] > 50, f"{where}: only {found['n']} Chinese characters rendered in {selector}"
    assert not found["missing"], f"{where}: {len(found['missing'])} of {found['n']} characters drawn as boxes " \
                                 f"(font {found['family']}): {''.join(found['missing'][:40])}"
    control = page.evaluate("""() => { const d = document.createElement('div');
        d.className = 'fogbook-tofu-control'; d.style.fontFamily = "'DejaVu Sans'";
        d.textContent = '光纤陀螺惯性导航零偏不稳定性角随机游走初始对准圆锥误差划船误差寻北仪渐消因子'.repeat(3);
        document.body.appendChild(d); }""")
    assert control is None
    boxes = page.evaluate(_TOFU_CHECK, ".fogbook-tofu-control")
    assert boxes["missing"], f"{where}: the DejaVu-only control drew Chinese: the system CJK font is not hidden"
    return found


def test_chinese_notebook_in_jupyterlab_draws_no_tofu(zh_page, lab):
    zh_page.set_default_timeout(60_000)
    zh_page.goto(f"{lab}/lab/tree/zh/{NOTEBOOK}.ipynb?reset&token={TOKEN}")
    zh_page.wait_for_selector(".jp-RenderedMarkdown h1")
    try:
        found = _assert_no_tofu(zh_page, ".jp-Notebook .jp-RenderedMarkdown", f"JupyterLab zh/{NOTEBOOK}")
        OUT.mkdir(parents=True, exist_ok=True)
        zh_page.screenshot(path=str(OUT / f"zh-{NOTEBOOK}.png"))
    finally:
        shut_down_kernels(lab)
    assert not zh_page.offline.blocked, zh_page.offline.blocked
    (OUT / "zh-tofu.json").write_text(json.dumps({"jupyterlab": found}, ensure_ascii=False), encoding="utf-8")


def test_chinese_offline_page_draws_no_tofu(zh_page, tmp_path):
    """The page reproduce writes for a Chinese notebook (here from the committed notebook, without a run)."""
    import nbformat  # lazy: the notebook stack, installed with the browser extra's test set-up

    source = ROOT / "notebooks" / "zh" / f"{NOTEBOOK}.ipynb"
    target = tmp_path / "html" / f"{NOTEBOOK}.html"
    target.parent.mkdir()
    R._write_html(nbformat.read(source, as_version=4), target, "", "zh", True)
    zh_page.goto(target.as_uri())
    zh_page.wait_for_selector(".jp-RenderedMarkdown h1")
    _assert_no_tofu(zh_page, ".jp-RenderedMarkdown", f"offline page {target.name}")
    assert zh_page.locator("a", has_text="English edition").count() == 1
