"""Readable claim ledgers for the terminal and for pasting: ``fogbook claims`` (Book, all chapters).

:func:`filter_records` keeps the claims of some notebooks, verdicts or groups (verdicts on the book,
fogbook's own conclusions, model checks);
:func:`format_wrapped` prints each claim as a block with its quantity, condition, book
and our values, criterion and note, wrapped (never cut) to the terminal width;
:func:`format_markdown` gives a Markdown table for pasting into an issue or a report.
The records are those of :func:`fogbook.book.claims.load_records`.
"""
from __future__ import annotations

import textwrap
from typing import Any, Sequence

from .claims import GROUPS, VERDICTS, group_of, tally

__all__ = ["filter_records", "format_wrapped", "format_markdown"]

_FIELDS = (("reading", "reading"), ("quantity", "quantity"), ("condition", "condition"), ("book_text", "book"), ("ours_text", "ours"),
           ("runs", "runs"), ("criterion", "criterion"), ("why", "why"), ("note", "note"))
_GROUP_TITLES = {"book": "Verdicts on the book (source: book text or a section heading)",
                 "fogbook": "fogbook's own conclusions (not the book's)",
                 "model-check": "Model checks (hold by construction; they judge fogbook's model)"}


def filter_records(records: Sequence[dict[str, Any]], *, notebooks: Sequence[str] = (),
                   verdicts: Sequence[str] = (), groups: Sequence[str] = ()) -> list[dict[str, Any]]:
    """The claims whose notebook, verdict and group are among those asked for.

    An empty selection does not filter.

    Parameters
    ----------
    records : sequence of dict
        Claim records of the ledger.
    notebooks : sequence of str
        Parts of notebook names (case-insensitive, e.g. "08").
    verdicts : sequence of str
        Verdicts to keep (one of :data:`VERDICTS` each).
    groups : sequence of str
        Groups to keep: ``"book"``, ``"fogbook"``, ``"model-check"``.

    Returns
    -------
    list of dict
        The records kept, in their order.

    Raises
    ------
    ValueError
        For an unknown verdict or group.
    """
    for v in verdicts:
        if v not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {v!r}")
    for g in groups:
        if g not in GROUPS:
            raise ValueError(f"group must be one of {GROUPS}, got {g!r}")
    keys = [n.lower() for n in notebooks]
    out = []
    for rec in records:
        name = str(rec.get("notebook") or "").lower()
        if keys and not any(k in name for k in keys):
            continue
        if verdicts and rec.get("verdict") not in verdicts:
            continue
        if groups and group_of(rec) not in groups:
            continue
        out.append(rec)
    return out


def _text(value: Any) -> str:
    return "" if value in (None, "") else str(value)


def _source(rec: dict[str, Any]) -> str:
    src = _text(rec.get("source")) or "no source"
    return src if src == "fogbook" or not rec.get("location") else f"{src}: {rec['location']}"


def _runs(rec: dict[str, Any]) -> str:
    ens = rec.get("ensembles") or {}
    return "; ".join(f"{k + ' ' if k else ''}n = {e['n']}, mean {e['mean']:.4g} ± {e['se']:.2g} (SE), "
                     f"seeds {e['seeds'][0]}-{e['seeds'][-1]}" for k, e in ens.items())


def _block(rec: dict[str, Any], width: int) -> str:
    kind = "model check" if rec.get("kind") == "model-check" else "claim"
    head = (f"[{_text(rec.get('verdict')) or 'not evaluated'}] {_text(rec.get('notebook')) or '-'} "
            f"§{_text(rec.get('section'))} {kind} ({_source(rec)}): {_text(rec.get('statement'))}")
    lines = textwrap.wrap(head, width, subsequent_indent="    ")
    for key, label in _FIELDS:
        value = _runs(rec) if key == "runs" else _text(rec.get(key))
        if value:
            lines += textwrap.wrap(value, width, initial_indent=f"  {label:10s}: ", subsequent_indent=" " * 14)
    return "\n".join(lines)


def format_wrapped(records: Sequence[dict[str, Any]], *, width: int = 100) -> str:
    """Each claim as a wrapped block, in three groups with their tallies.

    The groups are verdicts on the book, fogbook's own conclusions and model checks; each block gives the
    verdict, notebook, section, source, statement, then its fields.

    Parameters
    ----------
    records : sequence of dict
        Claim records of the ledger.
    width : int
        Line width to wrap to.

    Returns
    -------
    str
        The text, blocks separated by blank lines.
    """
    if not records:
        return "no claims recorded"
    width = max(int(width), 40)
    parts = []
    for group in GROUPS:
        members = [r for r in records if group_of(r) == group]
        if members:
            title = "\n".join(textwrap.wrap(f"== {_GROUP_TITLES[group]}: {tally(members)}", width,
                                             subsequent_indent="   "))
            parts.append(title + "\n\n" + "\n\n".join(_block(r, width) for r in members))
    return "\n\n".join(parts)


def _md(value: Any) -> str:
    return _text(value).replace("|", "\\|").replace("\n", " ")


def format_markdown(records: Sequence[dict[str, Any]]) -> str:
    """A Markdown table (notebook, section, claim, quantity, condition, book, ours, verdict, note).

    Parameters
    ----------
    records : sequence of dict
        Claim records of the ledger.

    Returns
    -------
    str
        The table, header row first.
    """
    cols = (("notebook", "notebook"), ("section", "§"), ("statement", "claim"), ("source", "source"),
            ("location", "location"), ("quantity", "quantity"),
            ("condition", "condition"), ("book_text", "book"), ("ours_text", "ours"), ("verdict", "verdict"),
            ("why", "why"), ("note", "note"))
    lines = ["| " + " | ".join(t for _, t in cols) + " |", "|" + "---|" * len(cols)]
    for rec in records:
        lines.append("| " + " | ".join(_md(rec.get(k)) for k, _ in cols) + " |")
    return "\n".join(lines)
