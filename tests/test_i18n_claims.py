"""The Chinese text catalogue of the claim ledger (``notebooks/zh/claims.json``, read by
fogbook.book.i18n.load_text_catalogue and checked by text_problems).

The fixture tests write a small catalogue in a temporary folder, its hashes computed here with hashlib
(independently of ``source_sha``), and plant one fault at a time: a changed number, a stale hash, an empty
translation, a malformed file. The repository tests check the committed catalogue has no problem and
translates every statement of the last ``reproduce`` (``build/claims.json``; skipped before one has run).
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from fogbook.book import i18n

REPO = Path(__file__).resolve().parents[1]
CATALOGUE = REPO / "notebooks" / "zh" / "claims.json"
CLAIMS = REPO / "build" / "claims.json"

EN = "the quantization noise Q of 3 records stays below 0.5 arcsec (`fit(x)`, $\\tau = 1$ s)"
ZH = "3 条记录的量化噪声 Q 均低于 0.5 arcsec（`fit(x)`，$\\tau = 1$ s）"
EN_SHORT = "holds at 10 deg"
ZH_SHORT = "在 10 deg 时成立"


def _sha(text: str) -> str:
    """The catalogue's hash, written out from its definition: the first 16 hex digits of SHA-256 of UTF-8."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _write(path: Path, texts: list[dict]) -> Path:
    path.write_text(json.dumps({"language": "zh-CN", "texts": texts}, ensure_ascii=False, indent=1),
                    encoding="utf-8")
    return path


@pytest.fixture
def entries() -> list[dict]:
    """A faithful two-entry catalogue."""
    return [{"en_sha": _sha(EN), "en": EN, "zh": ZH}, {"en_sha": _sha(EN_SHORT), "en": EN_SHORT, "zh": ZH_SHORT}]


def test_faithful_catalogue_loads_and_has_no_problems(tmp_path, entries):
    path = _write(tmp_path / "claims.json", entries)
    assert i18n.text_problems(path) == []
    assert i18n.load_text_catalogue(path) == {EN: ZH, EN_SHORT: ZH_SHORT}


def test_planted_changed_number_is_reported(tmp_path, entries):
    entries[0]["zh"] = ZH.replace("0.5 arcsec", "0.6 arcsec")
    problems = i18n.text_problems(_write(tmp_path / "claims.json", entries))
    assert [(p.cell, p.kind) for p in problems] == [(_sha(EN), "number")]
    assert "0.5" in problems[0].message and "0.6" in problems[0].message


def test_stale_hash_is_reported_and_not_loaded(tmp_path, entries):
    entries[1]["en_sha"] = _sha("holds at 1 deg")
    path = _write(tmp_path / "claims.json", entries)
    assert [(p.cell, p.kind) for p in i18n.text_problems(path)] == [(_sha("holds at 1 deg"), "stale")]
    assert i18n.load_text_catalogue(path) == {EN: ZH}


def test_empty_translation_is_reported_and_not_loaded(tmp_path, entries):
    entries[0]["zh"] = " "
    path = _write(tmp_path / "claims.json", entries)
    assert [(p.cell, p.kind) for p in i18n.text_problems(path)] == [(_sha(EN), "missing")]
    assert i18n.load_text_catalogue(path) == {EN_SHORT: ZH_SHORT}


@pytest.mark.parametrize("text", [
    "{not json",
    json.dumps({"language": "zh-CN", "cells": []}),
    json.dumps({"language": "en", "texts": []}),
    json.dumps({"language": "zh-CN", "texts": [{"en_sha": _sha(EN), "en": EN}]}),
    json.dumps({"language": "zh-CN", "texts": [{"en_sha": _sha(EN), "en": EN, "zh": None}]}),
    json.dumps({"language": "zh-CN", "texts": [{"en_sha": _sha(EN), "en": EN, "zh": ZH}] * 2}),
])
def test_malformed_catalogue_raises_value_error_naming_the_file(tmp_path, text):
    path = tmp_path / "claims.json"
    path.write_text(text, encoding="utf-8")
    for reader in (i18n.load_text_catalogue, i18n.text_problems):
        with pytest.raises(ValueError, match="claims.json"):
            reader(path)


def test_committed_claims_catalogue_has_no_problems():
    problems = i18n.text_problems(CATALOGUE)
    assert problems == [], "\n".join(map(str, problems[:20]))


def test_committed_claims_catalogue_translates_every_statement():
    if not CLAIMS.exists():
        pytest.skip("build/claims.json is written by `bash tools/run.sh reproduce`; none has run in this checkout")
    statements = {claim["statement"] for claim in json.loads(CLAIMS.read_text(encoding="utf-8"))}
    untranslated = sorted(statements - set(i18n.load_text_catalogue(CATALOGUE)))
    assert untranslated == [], f"{len(untranslated)} statement(s) lack Chinese, first: {untranslated[:3]}"
