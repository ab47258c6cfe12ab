"""The gallery pages of the Chinese edition: Chinese navigation and page language, the one API reference
linked from both editions, and the claims page showing the claims' texts from ``notebooks/zh/claims.json``."""
from __future__ import annotations

import pytest

from fogbook.book import gallery
from fogbook.book.i18n import load_text_catalogue
from fogbook.book.paths import repo_root


def test_chinese_page_has_chinese_navigation_and_the_shared_api_reference():
    text = gallery.page("标题", "<p>正文</p>", edition="zh")
    assert '<html lang="zh-CN">' in text
    assert ">论断台账</a>" in text and ">课程安排</a>" in text
    # build/zh/index.html → build/api/index.html: one level up
    assert 'href="../api/index.html"' in text
    english = gallery.page("Title", "<p>body</p>")
    assert '<html lang="en">' in english and 'href="api/index.html"' in english


def test_a_page_two_folders_down_in_the_chinese_edition_reaches_the_api_three_up():
    assert 'href="../../../api/index.html"' in gallery.page("图", "", depth=2, edition="zh")


def test_unknown_edition_is_refused():
    with pytest.raises(ValueError, match="edition"):
        gallery.page("x", "", edition="fr")


def _record(statement: str) -> dict:
    return {"notebook": "00-Getting-Started", "section": "4.3", "statement": statement, "quantity": "q",
            "source": "fogbook", "kind": "model-check", "group": "model-check", "verdict": "holds",
            "criterion": "within 0.01 relative of 0.5", "ours_text": "0.5"}


def test_chinese_claims_page_translates_known_texts_and_keeps_unknown_ones():
    catalogue = load_text_catalogue(repo_root() / gallery.CLAIMS_CATALOGUE)
    english, chinese = next(iter(catalogue.items()))
    unknown = "A statement no catalogue translates"
    page = gallery.claims_page([_record(english), _record(unknown)], "zh")
    assert chinese in page and unknown in page
    assert gallery.html.escape(english) not in page
    assert "论断台账" in page and "判据、理由与附注" in page
    assert gallery.html.escape(english) in gallery.claims_page([_record(english)])
