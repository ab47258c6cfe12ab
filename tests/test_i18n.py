"""The Chinese edition (fogbook.book.i18n): drift checks on planted faults, the build, and the repository's
catalogues and committed Chinese notebooks.

The fixture tests build a small English notebook and its catalogue in a temporary folder and plant one
fault at a time (a stale translation, a changed number, formula, equation reference, code span, link,
a glossary term translated otherwise); each must be reported, and the faithful translation must not.
The repository tests fail for every English notebook whose catalogue is missing or incomplete (that is
the to-do list of the translation) and for a committed Chinese notebook that differs from a fresh build.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fogbook.book import i18n
from fogbook.language import MARKER
from fogbook.viz.style import CJK_FONT_FAMILY, CJK_FONT_FILE

REPO = Path(__file__).resolve().parents[1]
ENGLISH = i18n.english_notebooks(REPO / "notebooks")

EN_CELL = ("## Allan variance\n\nThe angle random walk $N$ reads off at $\\tau = 1$ s (eq. 1-6, §4.9):\n\n"
           "$$\\sigma^2(\\tau) = \\frac{N^2}{\\tau}$$\n\nRun `allan.fit(x)` on 3 records; see [the guide](guide.md).")
ZH_CELL = ("## Allan 方差\n\n角随机游走 $N$ 在 $\\tau = 1$ s 处读出（式 (1-6)，§4.9）：\n\n"
           "$$\\sigma^2(\\tau) = \\frac{N^2}{\\tau}$$\n\n对 3 条记录运行 `allan.fit(x)`；见[指南](guide.md)。")
GLOSSARY = ("chinese,english,symbol,si_unit,quoted_unit,notebook,book_section\n"
            "角随机游走,angle random walk (ARW),N,,,,\n"
            "Allan方差,Allan variance,,,,,\n"
            "阿伦方差,Allan variance (transliterated form),,,,,\n"
            "零偏,bias,,,,,\n"
            "卡尔曼滤波,Kalman filter,,,,,\n")


def _notebook(markdown: list[str]) -> dict:
    code = {"cell_type": "code", "id": "code-1", "execution_count": None,
            "metadata": {"tags": ["nbval-check-output"]}, "source": ["print(1 + 1)\n"],
            "outputs": [{"output_type": "stream", "name": "stdout", "text": ["2\n"]}]}
    cells = [{"cell_type": "markdown", "id": f"md-{i}", "metadata": {}, "source": text.splitlines(keepends=True)}
             for i, text in enumerate(markdown)]
    return {"cells": cells[:1] + [code] + cells[1:], "metadata": {"kernelspec": {"name": "python3"}},
            "nbformat": 4, "nbformat_minor": 5}


@pytest.fixture
def book(tmp_path):
    """A notebook folder with one English notebook, its faithful catalogue and a small glossary."""
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    english = notebooks / "01-Test.ipynb"
    english.write_text(json.dumps(_notebook([EN_CELL, "Closing remark."])), encoding="utf-8")
    catalogue = i18n.skeleton(english)
    catalogue["cells"][0]["zh"] = ZH_CELL
    catalogue["cells"][1]["zh"] = "结束语。"
    i18n.write_catalogue(i18n.catalogue_path(english), catalogue)
    glossary = tmp_path / "glossary.csv"
    glossary.write_text(GLOSSARY, encoding="utf-8")
    return english, i18n.glossary_terms(glossary)


def _problems(english: Path, terms, zh: str | None = None, en: str | None = None) -> list[i18n.Problem]:
    """The check's problems after (optionally) replacing the first cell's Chinese or English."""
    catalogue = i18n.load_catalogue(i18n.catalogue_path(english))
    if zh is not None:
        catalogue["cells"][0]["zh"] = zh
    if en is not None:
        nb = json.loads(english.read_text(encoding="utf-8"))
        nb["cells"][0]["source"] = en.splitlines(keepends=True)
        english.write_text(json.dumps(nb), encoding="utf-8")
    return i18n.catalogue_problems(english, catalogue, terms)


def _kinds(problems) -> set[str]:
    return {p.kind for p in problems}


# ---------------------------------------------------------------- drift checks on planted faults
def test_a_faithful_translation_has_no_problem(book):
    assert _problems(*book) == []


def test_a_stale_translation_is_caught(book):
    problems = _problems(*book, en=EN_CELL.replace("3 records", "4 records"))
    assert [(p.cell, p.kind) for p in problems] == [("md-0", "stale")]


def test_a_changed_number_is_caught(book):
    problems = _problems(*book, zh=ZH_CELL.replace("对 3 条", "对 5 条"))
    assert _kinds(problems) == {"number"}
    assert "'3'" in problems[0].message and "'5'" in problems[0].message


def test_a_changed_formula_is_caught(book):
    problems = _problems(*book, zh=ZH_CELL.replace("\\frac{N^2}{\\tau}", "\\frac{N}{\\tau}"))
    assert _kinds(problems) == {"formula"}


def test_a_changed_inline_formula_is_caught(book):
    assert _kinds(_problems(*book, zh=ZH_CELL.replace("$\\tau = 1$", "$\\tau=1$"))) == {"formula"}


def test_a_changed_equation_reference_is_caught(book):
    # 1-7 also changes the numbers 1 and 7 of the prose; the equation reference is named on its own
    assert "equation" in _kinds(_problems(*book, zh=ZH_CELL.replace("式 (1-6)", "式 (1-7)")))


def test_a_lost_section_reference_is_caught(book):
    assert "section" in _kinds(_problems(*book, zh=ZH_CELL.replace("，§4.9", "")))


def test_a_changed_code_span_is_caught(book):
    assert _kinds(_problems(*book, zh=ZH_CELL.replace("`allan.fit(x)`", "`allan.fit(y)`"))) == {"code"}


def test_a_changed_link_target_is_caught_but_its_text_may_be_translated(book):
    assert _kinds(_problems(*book, zh=ZH_CELL.replace("(guide.md)", "(guide-zh.md)"))) == {"link"}
    assert _problems(*book, zh=ZH_CELL.replace("[指南]", "[使用指南]")) == []


def test_full_width_digits_are_refused(book):
    assert _kinds(_problems(*book, zh=ZH_CELL.replace("对 3 条", "对 ３ 条"))) == {"digits"}


def test_a_glossary_term_translated_otherwise_is_caught(book):
    problems = _problems(*book, zh=ZH_CELL.replace("角随机游走", "角度随机游动"))
    assert [(p.kind, "angle random walk" in p.message) for p in problems] == [("glossary", True)]


def test_glossary_rule_accepts_either_form_of_a_shared_phrase_and_ignores_spaces(book):
    english, terms = book
    assert _problems(english, terms, zh=ZH_CELL.replace("Allan 方差", "阿伦方差")) == []
    assert _problems(english, terms, zh=ZH_CELL.replace("Allan 方差", "Allan方差")) == []


def test_glossary_rule_matches_whole_words_plurals_and_skips_short_words(tmp_path):
    (tmp_path / "glossary.csv").write_text(GLOSSARY, encoding="utf-8")
    terms = {t.phrase: t for t in i18n.glossary_terms(tmp_path / "glossary.csv")}
    assert "bias" not in terms            # a single word under 8 letters is too general to demand one form
    kalman = terms["kalman filter"]
    assert kalman.pattern.search("two Kalman filters run") and kalman.pattern.search("a Kalman\nfilter")
    assert not kalman.pattern.search("a Kalman filtered signal")
    found = i18n.glossary_problems("c", "the Kalman filter ($K$, `kalman_filter`)", "滤波器", list(terms.values()))
    assert [p.kind for p in found] == ["glossary"]
    assert i18n.glossary_problems("c", "see `Kalman filter`", "见 `Kalman filter`", list(terms.values())) == []


def test_missing_and_orphan_entries_are_reported(book):
    english, terms = book
    catalogue = i18n.load_catalogue(i18n.catalogue_path(english))
    catalogue["cells"][1]["zh"] = ""
    catalogue["cells"].append({"id": "gone", "en_sha": "0" * 16, "en": "old", "zh": "旧"})
    assert {(p.cell, p.kind) for p in i18n.catalogue_problems(english, catalogue, terms)} == \
        {("md-1", "missing"), ("gone", "orphan")}


def test_skeleton_keeps_translations_and_marks_changed_cells_stale(book):
    english, _ = book
    _problems(*book, en=EN_CELL + "\n\nOne more line.")
    refreshed = i18n.skeleton(english, i18n.load_catalogue(i18n.catalogue_path(english)))
    first, second = refreshed["cells"]
    assert first["stale"] is True and first["zh"] == ZH_CELL and first["en_before"] == EN_CELL
    assert "stale" not in second and second["zh"] == "结束语。"


# ---------------------------------------------------------------- the build
def test_build_keeps_code_cells_and_writes_the_marker(book):
    english, _ = book
    [target] = i18n.build([english])
    built, source = json.loads(target.read_text(encoding="utf-8")), json.loads(english.read_text(encoding="utf-8"))
    assert target == english.parent / "zh" / "01-Test.ipynb"
    assert [c for c in built["cells"] if c["cell_type"] == "code"] == \
        [c for c in source["cells"] if c["cell_type"] == "code"]          # source, outputs, metadata, tags
    assert "".join(built["cells"][0]["source"]) == ZH_CELL
    assert [c["id"] for c in built["cells"]] == [c["id"] for c in source["cells"]]
    assert built["metadata"]["language_edition"] == i18n.LANGUAGE
    assert (target.parent / MARKER).read_text(encoding="utf-8").strip() == "zh"


def test_build_refuses_a_stale_catalogue(book):
    english, _ = book
    _problems(*book, en=EN_CELL.replace("3 records", "4 records"))
    with pytest.raises(ValueError, match="stale"):
        i18n.build([english])
    assert i18n.build(notebooks_dir=english.parent) == []          # default: complete catalogues only


def test_cli_builds_every_complete_catalogue_and_check_exits_1_on_a_problem(book, monkeypatch, capsys):
    english, _ = book
    monkeypatch.setattr(i18n, "repo_root", lambda: english.parent.parent)
    assert i18n.main(["build"]) == 0
    assert (english.parent / "zh" / "01-Test.ipynb").exists()
    catalogue = i18n.load_catalogue(i18n.catalogue_path(english))
    catalogue["cells"][0]["zh"] = ZH_CELL.replace("对 3 条", "对 5 条")
    i18n.write_catalogue(i18n.catalogue_path(english), catalogue)
    assert i18n.main(["check", str(i18n.catalogue_path(english))]) == 1
    assert "numbers differ" in capsys.readouterr().out


# ---------------------------------------------------------------- the repository's Chinese edition
def _rel(p: Path) -> str:
    return p.relative_to(REPO / "notebooks").as_posix()


@pytest.mark.parametrize("english", ENGLISH, ids=_rel)
def test_every_english_notebook_has_a_complete_faithful_catalogue(english):
    """Fails until the notebook is translated: no catalogue, an untranslated or stale cell, or a cell whose
    formulas, numbers, references, code, links or glossary terms differ from the English."""
    target = i18n.catalogue_path(english)
    assert target.exists(), f"no Chinese catalogue {target.relative_to(REPO)} (python -m fogbook.book.i18n skeleton)"
    problems = i18n.catalogue_problems(english, i18n.load_catalogue(target))
    assert not problems, f"{target.relative_to(REPO)}: {len(problems)} problem(s):\n" + "\n".join(map(str, problems))


@pytest.mark.parametrize("english", ENGLISH, ids=_rel)
def test_committed_chinese_notebook_equals_a_fresh_build(english, tmp_path):
    target = i18n.catalogue_path(english).with_suffix(".ipynb")
    assert target.exists(), f"no Chinese notebook {target.relative_to(REPO)} (python -m fogbook.book.i18n build)"
    fresh = i18n.notebook_text(i18n.build_notebook(english, i18n.load_catalogue(i18n.catalogue_path(english))))
    assert target.read_text(encoding="utf-8") == fresh, \
        f"{target.relative_to(REPO)} differs from its build: run python -m fogbook.book.i18n build"
    assert (target.parent / MARKER).read_text(encoding="utf-8").strip() == "zh"


def test_no_chinese_notebook_without_an_english_one():
    built = sorted((REPO / "notebooks" / "zh").rglob("*.ipynb"))
    orphans = [p for p in built if not i18n.english_notebook(p.with_suffix(".json")).exists()]
    assert not orphans, orphans


def test_chinese_check_outputs_equal_the_english_ones():
    """The stored check outputs (what nbval compares) are copied, so both editions print the same numbers."""
    for target in sorted((REPO / "notebooks" / "zh").rglob("*.ipynb")):
        english = i18n.english_notebook(target.with_suffix(".json"))
        zh_code = [c for c in json.loads(target.read_text(encoding="utf-8"))["cells"] if c["cell_type"] == "code"]
        en_code = [c for c in json.loads(english.read_text(encoding="utf-8"))["cells"] if c["cell_type"] == "code"]
        assert zh_code == en_code, f"{target.relative_to(REPO)}: code cells differ from {english.name}"


def test_lab_font_css_is_written_once_beside_the_font(tmp_path):
    custom = tmp_path / "custom"
    custom.mkdir()
    (custom / "custom.css").write_text("/* mine */", encoding="utf-8")
    css = i18n.install_lab_font(tmp_path)
    i18n.install_lab_font(tmp_path)
    text = css.read_text(encoding="utf-8")
    assert text.startswith("/* mine */") and text.count("@font-face") == 1
    font = re.search(r"url\('([^']+)'\)", text).group(1)
    assert (custom / font).read_bytes() == CJK_FONT_FILE.read_bytes()
    assert f"'{CJK_FONT_FAMILY}'" in text
