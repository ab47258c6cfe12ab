"""The Chinese edition of README.md and COURSE.md: complete, in step with the English, and built from its
catalogue; the block checks catch a stale block, a changed number and a changed formula."""
from __future__ import annotations

from pathlib import Path

import pytest

from fogbook.book.i18n import write_catalogue
from fogbook.book.i18n_docs import (DOCUMENTS, Document, build_document, doc_problems, doc_skeleton, documents,
                                    split_blocks)
from fogbook.book.paths import repo_root

ROOT = repo_root()


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda d: d.english)
def test_document_translation_is_complete_and_current(doc):
    problems = doc_problems(doc, ROOT)
    assert not problems, "\n".join(map(str, problems))


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda d: d.english)
def test_committed_chinese_document_equals_a_fresh_build(doc):
    committed = (ROOT / doc.chinese).read_text(encoding="utf-8")
    assert committed == build_document(doc, ROOT), f"{doc.chinese} is out of date: python -m fogbook.book.i18n_docs build"


def test_split_blocks_keeps_a_fence_with_blank_lines_whole():
    text = "# Title\n\npara one\nstill one\n\n```bash\ncmd a\n\ncmd b\n```\n\n| a | b |\n|---|---|\n"
    assert split_blocks(text) == ["# Title", "para one\nstill one", "```bash\ncmd a\n\ncmd b\n```",
                                  "| a | b |\n|---|---|"]


def test_unknown_document_is_refused():
    with pytest.raises(ValueError, match="not a translated document"):
        documents(["LICENSE"])


@pytest.fixture
def tiny(tmp_path: Path) -> Document:
    """A two-block document with a complete, correct catalogue in a scratch root."""
    doc = Document("doc.md", "zh/doc.json", "doc.zh.md")
    (tmp_path / "doc.md").write_text("# Noise\n\nThe gain is $K = 2$ after 30 s, see `run()`.\n", encoding="utf-8")
    cat = doc_skeleton(doc, tmp_path)
    cat["cells"][0]["zh"] = "# 噪声"
    cat["cells"][1]["zh"] = "30 s 之后增益为 $K = 2$，见 `run()`。"
    write_catalogue(tmp_path / doc.catalogue, cat)
    return doc


def _set_zh(root: Path, doc: Document, index: int, zh: str) -> None:
    cat = doc_skeleton(doc, root)
    cat["cells"][index]["zh"] = zh
    write_catalogue(root / doc.catalogue, cat)


def test_planted_fixture_is_clean(tiny, tmp_path):
    assert doc_problems(tiny, tmp_path, terms=[]) == []
    assert "30 s 之后增益为" in build_document(tiny, tmp_path)


def test_changed_english_block_is_stale_and_blocks_the_build(tiny, tmp_path):
    (tmp_path / "doc.md").write_text("# Noise\n\nThe gain is $K = 2$ after 40 s, see `run()`.\n", encoding="utf-8")
    write_catalogue(tmp_path / tiny.catalogue, doc_skeleton(tiny, tmp_path))
    kinds = [p.kind for p in doc_problems(tiny, tmp_path, terms=[])]
    assert kinds == ["stale"]
    with pytest.raises(ValueError, match="stale"):
        build_document(tiny, tmp_path)


def test_changed_number_in_translation_is_caught(tiny, tmp_path):
    _set_zh(tmp_path, tiny, 1, "40 s 之后增益为 $K = 2$，见 `run()`。")
    assert [p.kind for p in doc_problems(tiny, tmp_path, terms=[])] == ["number"]


def test_changed_formula_in_translation_is_caught(tiny, tmp_path):
    _set_zh(tmp_path, tiny, 1, "30 s 之后增益为 $K = 3$，见 `run()`。")
    assert "formula" in [p.kind for p in doc_problems(tiny, tmp_path, terms=[])]


def test_moved_block_keeps_its_translation(tiny, tmp_path):
    (tmp_path / "doc.md").write_text("A new opening line.\n\n# Noise\n\nThe gain is $K = 2$ after 30 s, see `run()`.\n",
                                     encoding="utf-8")
    cat = doc_skeleton(tiny, tmp_path)
    assert [c["zh"] for c in cat["cells"]] == ["", "# 噪声", "30 s 之后增益为 $K = 2$，见 `run()`。"]


def test_an_inserted_block_does_not_take_the_translation_of_an_edited_one(tiny, tmp_path):
    """A block inserted above and a block edited further down: the edited block inherits its own old Chinese
    (marked stale, old English kept), the inserted one starts empty."""
    (tmp_path / "doc.md").write_text("A new opening line.\n\n# Noise\n\nThe gain is $K = 2$ after 40 s, see `run()`.\n",
                                     encoding="utf-8")
    cells = doc_skeleton(tiny, tmp_path)["cells"]
    assert cells[0]["zh"] == "" and "stale" not in cells[0]
    assert cells[1]["zh"] == "# 噪声" and "stale" not in cells[1]
    assert cells[2]["stale"] and cells[2]["zh"].startswith("30 s") and "30 s" in cells[2]["en_before"]
