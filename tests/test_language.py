"""Which edition runs (fogbook.language), and the exercise checker's feedback in Chinese under it.

The feedback tests use exercises whose key the checker computes (``Exercise.expected``) and compare the
Chinese message with the English one: the same status, the same numbers and units as given, and the
Chinese template of book.answers.MESSAGES — never a message copied from an earlier run.
"""
from __future__ import annotations

import re

import pytest

from fogbook import language as L
from fogbook.book import answers
from fogbook.book import exercises as ex


@pytest.fixture
def no_lang(monkeypatch, tmp_path):
    """No FOGBOOK_LANG, and a working directory without a marker."""
    monkeypatch.delenv(L.ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_default_is_english(no_lang):
    assert L.language() == "en"


def test_marker_in_the_working_directory_selects_chinese(no_lang):
    (no_lang / L.MARKER).write_text("zh\n", encoding="utf-8")
    assert L.language() == "zh"
    assert L.language(no_lang.parent) == "en"          # the marker of a folder counts only in that folder


def test_environment_overrides_the_marker(no_lang, monkeypatch):
    (no_lang / L.MARKER).write_text("zh\n", encoding="utf-8")
    monkeypatch.setenv(L.ENV_VAR, " EN ")
    assert L.language() == "en"


def test_bad_language_names_its_source(no_lang, monkeypatch):
    monkeypatch.setenv(L.ENV_VAR, "fr")
    with pytest.raises(ValueError, match="FOGBOOK_LANG must be one of"):
        L.language()
    monkeypatch.delenv(L.ENV_VAR)
    (no_lang / L.MARKER).write_text("klingon\n", encoding="utf-8")
    with pytest.raises(ValueError, match=re.escape(L.MARKER)):
        L.language()
    with pytest.raises(TypeError, match="lang must be a string"):
        L.check_language(3)


def test_every_message_has_both_languages_with_the_same_fields():
    fields = re.compile(r"{(\w+)")
    for key, texts in answers.MESSAGES.items():
        assert set(texts) == {"en", "zh"}, key
        assert sorted(fields.findall(texts["en"])) == sorted(fields.findall(texts["zh"])), key
        assert re.search(r"[\u4e00-\u9fff]", texts["zh"]) or texts["zh"] == texts["en"], key
    with pytest.raises(ValueError, match="key must be one of"):
        answers.feedback_text("nope")
    with pytest.raises(ValueError, match="lang must be"):
        answers.feedback_text("wrong", "fr", given="1", hint="")


def _both(monkeypatch, exercise_id: str, answer):
    monkeypatch.setenv(L.ENV_VAR, "en")
    en = ex.check(exercise_id, answer)
    monkeypatch.setenv(L.ENV_VAR, "zh")
    return en, ex.check(exercise_id, answer)


def test_right_answer_feedback_in_chinese(monkeypatch):
    en, zh = _both(monkeypatch, "ch1.read-arw", ex.EXERCISES["ch1.read-arw"].expected)
    assert en.status == zh.status == "right"
    assert "right (within 15 %)" in en.message and "正确（相对误差 15 % 以内）" in zh.message


def test_wrong_close_and_unit_feedback_in_chinese(monkeypatch):
    key = ex.EXERCISES["ch1.allan-white"].expected
    en, zh = _both(monkeypatch, "ch1.allan-white", 3 * key)
    assert en.status == zh.status == "wrong" and "不正确" in zh.message
    en, zh = _both(monkeypatch, "ch1.allan-white", 1.04 * key)      # 4 %: outside 2 %, inside 3 times it
    assert en.status == zh.status == "close" and "接近，但超出容差" in zh.message
    en, zh = _both(monkeypatch, "ch1.allan-white", "banana")
    assert en.status == zh.status == "unreadable"
    assert zh.message == "无法读取这个答案：" + en.message
    assert not re.search(r"[\u4e00-\u9fff]", en.message)


def test_sign_feedback_in_chinese(monkeypatch):
    en, zh = _both(monkeypatch, "ch2.angle-walk-1h", -ex.EXERCISES["ch2.angle-walk-1h"].expected)
    assert en.status == zh.status == "sign"
    assert "大小正确，但符号不对" in zh.message
