"""The label table of the figures and sliders (fogbook.viz.labels) and its switch with the edition.

Checked against the viz sources themselves (every listed phrase is one a viz module writes) and the
glossary (a listed phrase that is a glossary term is rendered with the glossary's Chinese), and on a
real figure and a real explorer: English texts in the English edition, Chinese in the Chinese one.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fogbook import allan
from fogbook.book.i18n import glossary_terms
from fogbook.language import ENV_VAR
from fogbook.viz import allan as va
from fogbook.viz import labels as VL
from fogbook.viz import style as S

VIZ = Path(VL.__file__).parent
_CJK = re.compile(r"[\u4e00-\u9fff]")


def _viz_text() -> str:
    return "\n".join(p.read_text(encoding="utf-8") for p in VIZ.glob("*.py") if p.name != "labels.py")


def test_every_listed_phrase_is_written_by_a_viz_module_and_has_chinese():
    text = _viz_text()
    dead = [en for en in VL.LABELS if f'"{en}' not in text and f"'{en}" not in text]
    assert not dead, f"phrases no viz module writes (drop them): {dead}"
    assert all(_CJK.search(zh) for zh in VL.LABELS.values())


def test_listed_glossary_terms_use_the_glossary_chinese():
    terms = {t.phrase: t.chinese for t in glossary_terms()}
    wrong = {en: zh for en, zh in VL.LABELS.items()
             if en.lower() in terms and not any(c in zh.replace(" ", "") for c in terms[en.lower()])}
    assert not wrong, wrong


@pytest.mark.parametrize(("text", "zh"), [
    ("heading error (arcsec)", "航向误差 (arcsec)"),          # the leading phrase, units kept
    ("averaging time τ (s)", "averaging time τ (s)"),         # not a listed phrase: kept as written
    ("averaging time", "平均时间"),
    ("Allan variance · Allan 方差", "Allan 方差"),              # a bilingual text keeps its Chinese
    ("ARW: N√t, N = 0.01 °/√h", "角随机游走: N√t, N = 0.01 °/√h"),
    ("0.5", "0.5"), ("", ""),
])
def test_translate_rule(text, zh):
    assert VL.translate(text, "zh") == zh
    assert VL.translate(text, "en") == text


def test_translate_rejects_bad_input():
    with pytest.raises(TypeError, match="text must be a string"):
        VL.translate(None, "zh")
    with pytest.raises(ValueError, match="lang must be one of"):
        VL.translate("time", "de")


def _allan_figure():
    x = np.random.default_rng(4).standard_normal(4096) * 1e-5
    res = allan.allan_deviation(x, 10.0)
    return va.plot_allan(res)


def _texts(fig) -> list[str]:
    fig.canvas.draw()
    return [t.get_text() for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title)] + \
        [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_a_library_figure_follows_the_edition(monkeypatch):
    monkeypatch.setenv(ENV_VAR, "en")
    english = _texts(_allan_figure())
    assert any("Allan deviation" in t for t in english) and not any(_CJK.search(t) for t in english)
    monkeypatch.setenv(ENV_VAR, "zh")
    chinese = _texts(_allan_figure())
    assert any("Allan 标准差" in t for t in chinese)
    assert len(chinese) == len(english)


def test_new_figure_is_an_edition_figure():
    fig, _ = S.new_figure()
    assert isinstance(fig, S.EditionFigure)


def test_explorer_sliders_and_frames_follow_the_edition(monkeypatch):
    pytest.importorskip("ipywidgets")
    x = np.random.default_rng(5).standard_normal(8192) * 1e-5
    monkeypatch.setenv(ENV_VAR, "zh")
    explorer = va.AllanExplorer(x, 10.0)
    box = explorer.widget()
    specs = explorer.sliders()
    for name, slider in box.sliders.items():
        assert slider.description == VL.translate(specs[name].label or name, "zh")
    explorer.render_png()
    drawn = [t.get_text() for ax in explorer.fig.axes for t in (ax.xaxis.label, ax.yaxis.label)]
    assert any(_CJK.search(t) for t in drawn), drawn
