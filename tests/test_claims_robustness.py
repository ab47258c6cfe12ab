"""Ensemble verdicts survive a disjoint seed set (issue 21, item 5).

Every notebook that judges an :class:`~fogbook.book.ensemble.Ensemble` takes its seeds from
``seed_set``, which adds ``FOGBOOK_SEED_BASE``. This test runs each such notebook once more with the
base moved far beyond every seed set used (a disjoint set of runs), collects its ledger, and compares each
claim's verdict with the one printed in the notebook's committed check-output cells (the seed-0 run, which
nbval keeps in step with the code). A verdict may move between ``holds`` and ``undecided``, or between
``undecided`` and ``does-not-hold`` — that is what an interval near its boundary does — but never between
a pass (``holds`` / ``holds-under-metric``) and ``does-not-hold``: that would mean the ensemble is too small
for the margin its criterion has. The re-run's ledger must also re-check (``claims.recheck``).
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fogbook.book import claims as C
from fogbook.book.nbtools import execute_notebook

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: far beyond any seed set a notebook uses (they start at 0 and use at most a few thousand seeds)
DISJOINT_BASE = 1_000_000
PASS = {"holds", "holds-under-metric"}
_HEAD = re.compile(r"^(?:claim|model check) §(\S+) \[([^\]]*)\](?: \([^)]*(?:\([^)]*\)[^)]*)*\))?: (.*)$", re.M)


def uses_seed_sets(path: Path) -> bool:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return any(c["cell_type"] == "code" and "seed_set(" in "".join(c["source"]) for c in cells)


def printed_verdicts(path: Path) -> dict[tuple[str, str], str]:
    """(section, statement) -> verdict from the claim blocks in the committed notebook's stored outputs."""
    found = {}
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        for out in cell.get("outputs", []):
            text = "".join(out.get("text", "")) if out.get("output_type") == "stream" else ""
            for section, verdict, statement in _HEAD.findall(text):
                found[(section, statement.strip())] = verdict
    return found


def flips(before: dict[tuple[str, str], str], after: dict[tuple[str, str], str]) -> list[str]:
    """Claims whose verdict moves between a pass and does-not-hold."""
    out = []
    for key, old in before.items():
        new = after.get(key)
        if new is None:
            continue
        if (old in PASS and new == "does-not-hold") or (old == "does-not-hold" and new in PASS):
            out.append(f"§{key[0]} {key[1][:70]}: {old} with seeds from 0, {new} with seeds from {DISJOINT_BASE}")
    return out


ENSEMBLE_NOTEBOOKS = [p for p in NOTEBOOKS if uses_seed_sets(p)]


def test_flip_detector_on_planted_verdicts():
    before = {("1", "a"): "holds", ("2", "b"): "undecided", ("3", "c"): "does-not-hold", ("4", "d"): "holds"}
    after = {("1", "a"): "does-not-hold", ("2", "b"): "holds", ("3", "c"): "holds-under-metric",
             ("4", "d"): "undecided"}
    assert [f.split(":")[0] for f in flips(before, after)] == ["§1 a", "§3 c"]


def test_printed_verdicts_read_the_claim_headers(tmp_path):
    nb = {"cells": [{"cell_type": "code", "source": [], "outputs": [{"output_type": "stream", "name": "stdout",
          "text": ["claim §4.9 [undecided] (book-text: preface ¶7 (chapter 4)): The limit is 3.\n",
                   "  quantity : x\n", "model check §2.4 [holds] (fogbook): Arithmetic.\n"]}]}]}
    path = tmp_path / "x.ipynb"
    path.write_text(json.dumps(nb))
    assert printed_verdicts(path) == {("4.9", "The limit is 3."): "undecided", ("2.4", "Arithmetic."): "holds"}


@pytest.mark.parametrize("path", ENSEMBLE_NOTEBOOKS, ids=[p.stem for p in ENSEMBLE_NOTEBOOKS])
def test_no_verdict_flips_on_a_disjoint_seed_set(path, tmp_path, monkeypatch):
    before = printed_verdicts(path)
    assert before, f"{path.name} uses seed sets but its committed check cells print no claim"
    ledger = tmp_path / "claims.jsonl"
    monkeypatch.setenv(C.CLAIMS_FILE_ENV, str(ledger))
    monkeypatch.setenv(C.NOTEBOOK_ENV, path.stem)
    monkeypatch.setenv(C.SEED_BASE_ENV, str(DISJOINT_BASE))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    execute_notebook(path, timeout=600)
    records = C.latest_records(C.load_records(ledger))
    assert C.recheck(records) == []
    moved = [r for r in records if any(e["seeds"][0] >= DISJOINT_BASE for e in (r.get("ensembles") or {}).values())]
    assert moved, f"{path.name}: no ensemble took its seeds from seed_set"
    after = {(r["section"], r["statement"]): r["verdict"] for r in records}
    assert flips(before, after) == []
