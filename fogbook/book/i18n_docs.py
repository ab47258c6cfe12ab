"""The Chinese edition of the reader-facing Markdown documents (``README.md``, ``notebooks/COURSE.md``).

A document is cut into *blocks* — paragraphs, headings, lists, tables, each fenced code block whole —
separated by blank lines. Its catalogue (``notebooks/zh/docs/<name>.json``) holds one entry per English
block, in order: the block's hash (``en_sha``, as :func:`fogbook.book.i18n.source_sha`), the English block
and its Chinese (``zh``). The same checks as for notebook cells apply to each block (formulas, code spans —
so a fenced command stays byte-identical —, link targets, numbers, equation and section references, glossary
terms), and the build writes the Chinese document by joining the Chinese blocks. When the English changes,
``skeleton`` keeps every block whose hash is unchanged, wherever it moved, and marks a block edited in place
``stale`` (its old English kept as ``en_before``), so only the changed blocks need a translator.

Command line::

    python -m fogbook.book.i18n_docs skeleton [README.md ...]     # default: every document
    python -m fogbook.book.i18n_docs check [README.md ...]
    python -m fogbook.book.i18n_docs build [README.md ...]
"""
from __future__ import annotations

import argparse
import difflib
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from .i18n import (LANGUAGE, GlossaryTerm, Problem, cell_problems, glossary_problems, glossary_terms,
                   load_catalogue, source_sha, write_catalogue)
from .paths import repo_root

__all__ = ["Document", "documents", "split_blocks", "doc_skeleton", "doc_problems", "build_document", "main"]

_FENCE = re.compile(r"^\s*(```|~~~)")


@dataclass(frozen=True)
class Document:
    """A Markdown document of the Chinese edition (paths relative to the repository root).

    Attributes
    ----------
    english : str
        The English source, e.g. ``README.md``.
    catalogue : str
        Its block catalogue, e.g. ``notebooks/zh/docs/README.json``.
    chinese : str
        The Chinese document the build writes, e.g. ``README.zh.md``.
    """

    english: str
    catalogue: str
    chinese: str


#: the reader-facing documents translated block by block
DOCUMENTS = (
    Document("README.md", "notebooks/zh/docs/README.json", "README.zh.md"),
    Document("notebooks/COURSE.md", "notebooks/zh/docs/COURSE.json", "notebooks/zh/COURSE.md"),
)


def documents(names: list[str] | None = None) -> list[Document]:
    """The translated documents named by their English path.

    Parameters
    ----------
    names : list of str, optional
        English paths relative to the repository root (``README.md``); ``None`` or empty: all documents.

    Returns
    -------
    list of Document
        The documents, in the order named.

    Raises
    ------
    ValueError
        If a name is not one of the translated documents.
    """
    if not names:
        return list(DOCUMENTS)
    known = {d.english: d for d in DOCUMENTS}
    unknown = [n for n in names if Path(n).as_posix() not in known]
    if unknown:
        raise ValueError(f"not a translated document: {unknown}; expected some of {sorted(known)}")
    return [known[Path(n).as_posix()] for n in names]


def split_blocks(text: str) -> list[str]:
    """The blocks of a Markdown text.

    Parameters
    ----------
    text : str
        The Markdown source.

    Returns
    -------
    list of str
        Runs of non-blank lines, a fenced code block kept whole even when it holds blank lines; the line
        ends inside a block are kept, the blank lines between blocks are not.
    """
    blocks, current, in_fence = [], [], False
    for line in text.splitlines():
        if _FENCE.match(line):
            in_fence = not in_fence
        if not line.strip() and not in_fence:
            if current:
                blocks.append("\n".join(current))
                current = []
            continue
        current.append(line)
    if current:
        blocks.append("\n".join(current))
    return blocks


def _entries(doc: Document, root: Path) -> list[dict]:
    path = root / doc.catalogue
    return load_catalogue(path)["cells"] if path.exists() else []


def doc_skeleton(doc: Document, root: Path | None = None) -> dict:
    """The catalogue of ``doc`` for its current English.

    A block whose hash is known keeps its Chinese, wherever it moved; a block edited in place (the
    English diff, block by block, replaces old blocks by new ones there) inherits the Chinese of the old
    block at its place, marked ``stale`` (its old English kept as ``en_before``); an inserted block has an
    empty ``zh``.

    Parameters
    ----------
    doc : Document
        The document.
    root : Path, optional
        The repository root (default: this checkout's).

    Returns
    -------
    dict
        The catalogue: ``document``, ``language`` and the list ``cells`` of block entries.
    """
    root = repo_root() if root is None else root
    old = _entries(doc, root)
    blocks = split_blocks((root / doc.english).read_text(encoding="utf-8"))
    shas = [source_sha(b) for b in blocks]
    cells = [{"id": f"b{i:03d}", "en_sha": sha, "en": block, "zh": ""} for i, (block, sha) in enumerate(zip(blocks, shas))]
    by_sha = {e["en_sha"]: e for e in old}
    matcher = difflib.SequenceMatcher(a=[e["en_sha"] for e in old], b=shas, autojunk=False)
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        if tag == "replace":            # blocks edited in place: the old ones at the same place, in order
            for prev, entry in zip(old[i1:i2], cells[j1:j2]):
                entry.update(zh=prev["zh"], stale=True, en_before=prev["en"])
    for entry in cells:                 # unchanged blocks, wherever they moved
        if entry["en_sha"] in by_sha:
            entry["zh"] = by_sha[entry["en_sha"]]["zh"]
            entry.pop("stale", None)
            entry.pop("en_before", None)
    return {"document": doc.english, "language": LANGUAGE, "cells": cells}


def doc_problems(doc: Document, root: Path | None = None, terms: list[GlossaryTerm] | None = None) -> list[Problem]:
    """Every problem of ``doc``'s catalogue against its English.

    Parameters
    ----------
    doc : Document
        The document.
    root : Path, optional
        The repository root (default: this checkout's).
    terms : list of GlossaryTerm, optional
        The glossary terms to enforce (default: those of ``data/glossary.csv``).

    Returns
    -------
    list of Problem
        Missing, stale and orphan blocks, and each translated block's invariant parts and glossary terms
        (the rules of :func:`fogbook.book.i18n.catalogue_problems`).
    """
    root = repo_root() if root is None else root
    terms = glossary_terms() if terms is None else terms
    entries = _entries(doc, root)
    blocks = split_blocks((root / doc.english).read_text(encoding="utf-8"))
    problems = []
    if len(entries) != len(blocks):
        problems.append(Problem(doc.english, "orphan", f"the catalogue has {len(entries)} blocks, the English "
                                                       f"{len(blocks)}: run skeleton"))
    for i, block in enumerate(blocks):
        entry = entries[i] if i < len(entries) else None
        bid = f"{doc.english}#b{i:03d}"
        if entry is None or not entry["zh"].strip():
            problems.append(Problem(bid, "missing", "no Chinese translation"))
        elif entry["en_sha"] != source_sha(block) or entry.get("stale"):
            problems.append(Problem(bid, "stale", "the English block changed after its translation"))
        else:
            problems += cell_problems(bid, block, entry["zh"]) + glossary_problems(bid, block, entry["zh"], terms)
    return problems


def build_document(doc: Document, root: Path | None = None) -> str:
    """The Chinese text of ``doc``.

    Parameters
    ----------
    doc : Document
        The document.
    root : Path, optional
        The repository root (default: this checkout's).

    Returns
    -------
    str
        Its Chinese blocks joined by blank lines, after a comment naming the catalogue to edit.

    Raises
    ------
    ValueError
        If a block is missing, stale or orphaned: the build never mixes languages silently.
    """
    root = repo_root() if root is None else root
    bad = [p for p in doc_problems(doc, root) if p.kind in ("missing", "stale", "orphan")]
    if bad:
        raise ValueError(f"{doc.english}: cannot build the Chinese edition: " + "; ".join(map(str, bad[:5])))
    head = (f"<!-- 由 {doc.catalogue} 生成（python -m fogbook.book.i18n_docs build）；"
            f"请修改该文件而非本文件。English: {doc.english} -->")
    return "\n\n".join([head, *(e["zh"] for e in _entries(doc, root))]) + "\n"


def main(argv: list[str] | None = None) -> int:
    """The command line: ``skeleton|check|build [DOCUMENT ...]`` on the translated Markdown documents.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 1 when ``check`` found a problem, else 0.
    """
    parser = argparse.ArgumentParser(prog="python -m fogbook.book.i18n_docs", description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("skeleton", "check", "build"))
    parser.add_argument("documents", nargs="*")
    args = parser.parse_args(argv)
    root, bad = repo_root(), 0
    for doc in documents(args.documents):
        if args.command == "skeleton":
            write_catalogue(root / doc.catalogue, doc_skeleton(doc, root))
            print(f"wrote {doc.catalogue}")
        elif args.command == "check":
            problems = doc_problems(doc, root)
            bad += len(problems)
            print(f"{doc.english}: {len(problems)} problem(s)")
            for p in problems:
                print(f"  {p}")
        else:
            (root / doc.chinese).write_text(build_document(doc, root), encoding="utf-8")
            print(f"wrote {doc.chinese}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
