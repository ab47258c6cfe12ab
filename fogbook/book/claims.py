"""Claim ledger: state a conclusion, say where it comes from, compute it, record a verdict.

A notebook states a conclusion as a :class:`Claim`: the section, the statement in our own words, the
quantity that tests it, the condition, and its **source**:

``"book-text"``
    the statement is in what we have of the book (TOC, preface, chapter 1): ``location`` gives the place,
    e.g. ``"§1.2.3, eq. 1-9"`` or ``"preface ¶4 (chapter 4 summary)"``;
``"book-heading"``
    only a section title says it: ``location`` quotes the title and ``reading`` says what fogbook reads
    into it;
``"fogbook"``
    our own conclusion, not the book's.

Only ``book-text`` and ``book-heading`` claims are verdicts on the book. A check that holds by
construction (the simulator's input read back, a law built into the model) is ``kind="model-check"``
with source ``"fogbook"``. ``book_value`` is only ever a number printed in the book: it must be listed,
with its place, in ``book_values.csv`` beside this module, and a claim that names any other value is
refused.

The notebook computes the quantity with fogbook and records a verdict with :meth:`Claim.evaluate` and a
criterion from :mod:`fogbook.book.criteria` (``within``, ``at_most``, ``below``, ``ranking``,
``by_metric`` ...), each with ``why=``: the reason for its tolerance, fixed before the result. A random
result is an :class:`~fogbook.book.ensemble.Ensemble` over stated seeds (:func:`seed_set`), judged by its
confidence interval: ``holds``, ``does-not-hold``, or ``undecided`` when the interval straddles the
boundary (with the number of runs that would decide it).

``print(claim)`` gives a fixed-format block (numbers at a fixed number of significant digits) meant for a
cell tagged ``nbval-check-output``::

    claim §1.2.3 [does-not-hold] (book-text: §1.2.3, eq. 1-9): The relative error ...
      quantity : ...
      book     : stated without a number
      ours     : 0.221 ± 0.0032
      runs     : n = 40, seeds 0-39 (mean ± standard error; 95% t-interval judged)
      criterion: within 0.3 relative of 0.183
      why      : ...

When the environment variable ``FOGBOOK_CLAIMS_FILE`` names a file, every evaluation appends one JSON
object per line to it (with the notebook name from ``FOGBOOK_NOTEBOOK``): the measured value(s), the
criterion's parameters, seeds and source, so that :func:`recheck` (``fogbook claims --recheck``)
recomputes every verdict from the stored record. ``fogbook reproduce`` sets both variables and collects the
ledger of all notebooks into ``build/claims.json`` and ``build/claims.html``.
"""
from __future__ import annotations

import csv
import json
import math
import numbers
import os
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..validate import check_choice, check_int
from .criteria import (VERDICTS, Criterion, Judgement, above, at_least, at_most, below, between, by_metric,
                       criterion_from_spec, decode_value, encode_value, equals, predicate, ranking, within)
from .ensemble import SEED_BASE_ENV, Ensemble, describe_seeds, seed_set

__all__ = [
    "VERDICTS", "KINDS", "SOURCES", "BOOK_SOURCES", "Criterion", "Judgement", "Ensemble", "seed_set",
    "within", "at_most", "at_least", "below", "above", "between", "ranking", "equals", "predicate", "by_metric",
    "CLAIMS_FILE_ENV", "NOTEBOOK_ENV", "SEED_BASE_ENV", "Claim", "format_value", "agrees", "book_values",
    "load_records", "latest_records", "recheck", "format_table", "tally", "group_of", "GROUPS",
]

#: what a claim is: a conclusion (the book's or fogbook's), or a check of fogbook's own model
KINDS = ("claim", "model-check")
#: where a claim comes from
SOURCES = ("book-text", "book-heading", "fogbook")
#: the sources whose claims are verdicts on the book
BOOK_SOURCES = ("book-text", "book-heading")
#: the ledger's three groups, in the order pages show them
GROUPS = ("book", "fogbook", "model-check")
#: environment variable naming the JSON-lines ledger file
CLAIMS_FILE_ENV = "FOGBOOK_CLAIMS_FILE"
#: environment variable naming the notebook that is running
NOTEBOOK_ENV = "FOGBOOK_NOTEBOOK"

_MISSING = "n/a"


def format_value(value: Any, digits: int = 3) -> str:
    """Format a claim value for stable printing.

    Real numbers get ``digits`` significant digits in ``%g`` style (``0.00498``,
    ``1.23e+05``; negative zero prints as ``0``); integers print exactly; booleans as
    ``yes``/``no``; strings as they are; sequences and arrays as ``[a, b, c]``;
    ``None`` as ``n/a``; an :class:`Ensemble` as ``mean ± standard error``.

    Parameters
    ----------
    value : object
        The value.
    digits : int
        Significant digits of real numbers.

    Returns
    -------
    str
        The printed form.

    Raises
    ------
    TypeError
        If ``value`` is not a number, string, sequence, Ensemble or None.
    """
    digits = check_int(digits, "digits", minimum=1)
    if isinstance(value, Ensemble):
        return value.text(digits)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if value is None:
        return _MISSING
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = f"{v:.{digits}g}"
        return "0" if float(text) == 0.0 else text
    if isinstance(value, (Sequence, np.ndarray)):
        arr = np.asarray(value, dtype=object).ravel().tolist()
        return "[" + ", ".join(format_value(v, digits) for v in arr) + "]"
    raise TypeError(f"claim values must be numbers, strings, sequences or None, got {type(value).__name__}")


def _jsonable(value: Any) -> Any:
    """Plain-JSON copy of a printed claim value (as :func:`encode_value`, non-finite numbers as text)."""
    return encode_value(value, nonfinite="text")


def _check_value(value: Any, name: str) -> Any:
    try:
        format_value(value)
    except TypeError:
        raise TypeError(
            f"{name} must be a number, string, sequence of numbers or None, got {type(value).__name__}"
        ) from None
    return value


def _check_text(value: Any, name: str, *, required: bool) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, got {type(value).__name__}")
    if required and not value.strip():
        raise ValueError(f"{name} must not be empty")
    return value.strip()


def agrees(ours, expected, *, rtol: float = 0.0, atol: float = 0.0) -> bool:
    """True when every element satisfies ``|ours - expected| <= atol + rtol*|expected|``.

    Parameters
    ----------
    ours, expected : array_like
        The values compared (broadcast).
    rtol, atol : float
        Relative and absolute tolerance, finite and >= 0.

    Returns
    -------
    bool
        Whether all agree.

    Raises
    ------
    ValueError
        If a tolerance is negative or not finite, or a value is not finite.
    """
    if rtol < 0 or atol < 0 or not (math.isfinite(rtol) and math.isfinite(atol)):
        raise ValueError(f"rtol and atol must be finite and >= 0, got rtol={rtol}, atol={atol}")
    a = np.asarray(ours, dtype=float)
    b = np.asarray(expected, dtype=float)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("ours and expected must be finite")
    return bool(np.all(np.abs(a - b) <= atol + rtol * np.abs(b)))


@lru_cache(maxsize=1)
def book_values() -> tuple[dict[str, str], ...]:
    """The numbers printed in the book that a claim may quote as ``book_value``.

    Read from ``book_values.csv`` beside this module: one row per number with ``location`` (where the book
    prints it, e.g. ``"§1.1.2 text"``), ``value``, ``unit`` and ``what`` it is.
    """
    text = resources.files(__package__).joinpath("book_values.csv").read_text(encoding="utf-8")
    rows = tuple(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    for row in rows:
        if not (row.get("location") or "").strip() or not (row.get("value") or "").strip():
            raise ValueError(f"book_values.csv: every row needs a location and a value, got {row}")
    return rows


def _listed_book_value(value: Any, ref: str) -> bool:
    """True when (``ref``, ``value``) is a row of :func:`book_values` (numbers compared exactly)."""
    for row in book_values():
        if row["location"].strip() != ref:
            continue
        listed = row["value"].strip()
        try:
            if isinstance(value, numbers.Real) and not isinstance(value, bool) and float(listed) == float(value):
                return True
        except ValueError:
            pass
        if isinstance(value, str) and listed == value.strip():
            return True
    return False


@dataclass
class Claim:
    """One conclusion, stated for checking, with where it comes from.

    Parameters
    ----------
    section : str
        Book section, e.g. ``"4.9"`` or ``"1.2.4"`` (printed as ``§4.9``).
    statement : str
        The claim in our own words.
    quantity : str
        What is computed to test it.
    condition : str
        Under which condition it should hold (record length, sampling, model ...).
    source : {"book-text", "book-heading", "fogbook"}
        Where the claim comes from (required): a statement in what we have of the book's text, only a
        section heading, or fogbook's own conclusion.
    location : str
        For ``book-text``: the place in the book (``"§1.2.3, eq. 1-9"``, ``"preface ¶4"``); for
        ``book-heading``: the heading quoted (``'§2.5.4 "..."'``). Required for both.
    reading : str
        For ``book-heading`` (required): what fogbook reads into the heading.
    book_value : number, str or None
        A number printed in the book, listed with its place in ``book_values.csv``; ``None`` prints as
        "stated without a number".
    book_ref : str
        Where the book prints ``book_value`` (the ``location`` of its row in ``book_values.csv``).
    unit : str
        Unit of ``book_value`` and ``ours`` as printed (free text, e.g. ``"deg/h"``).
    digits : int
        Significant digits used when printing numbers (default 3). Choose it coarse enough that the
        printed line is identical on every run and platform.
    kind : {"claim", "model-check"}
        ``"model-check"``: a check of fogbook's own model that holds by construction (source
        ``"fogbook"``, no book value).

    Raises
    ------
    ValueError
        On a missing source or location, a model check with a book source or value, or a ``book_value``
        that is not listed as printed in the book.

    After :meth:`evaluate`: ``ours``, ``verdict``, ``note``, ``criterion`` and ``judgement`` hold the result.

    Attributes
    ----------
    ours : object
        Our computed value as printed (set by :meth:`evaluate`).
    verdict : str or None
        The computed verdict (:data:`VERDICTS`).
    note : str
        Context for the reader.
    criterion : Criterion or None
        The rule that decided the verdict.
    judgement : Judgement or None
        The criterion's full judgement (verdict, reason, the numbers compared).
    measured : object
        The value the criterion judged, stored for the re-check.
    """

    section: str
    statement: str
    quantity: str
    condition: str
    source: str = ""
    location: str = ""
    reading: str = ""
    book_value: Any = None
    book_ref: str = ""
    unit: str = ""
    digits: int = 3
    kind: str = "claim"
    ours: Any = field(default=None, init=False)
    verdict: str | None = field(default=None, init=False)
    note: str = field(default="", init=False)
    criterion: Criterion | None = field(default=None, init=False)
    judgement: Judgement | None = field(default=None, init=False)
    measured: Any = field(default=None, init=False)

    def __post_init__(self) -> None:
        self.section = _check_text(self.section, "section", required=True).lstrip("§")
        self.statement = _check_text(self.statement, "statement", required=True)
        self.quantity = _check_text(self.quantity, "quantity", required=True)
        self.condition = _check_text(self.condition, "condition", required=False)
        check_choice(self.source, "source", SOURCES)
        self.location = _check_text(self.location, "location", required=self.source in BOOK_SOURCES)
        self.reading = _check_text(self.reading, "reading", required=self.source == "book-heading")
        self.unit = _check_text(self.unit, "unit", required=False)
        self.digits = check_int(self.digits, "digits", minimum=1)
        check_choice(self.kind, "kind", KINDS)
        self.book_ref = _check_text(self.book_ref, "book_ref", required=False)
        _check_value(self.book_value, "book_value")
        if self.kind == "model-check" and self.source != "fogbook":
            raise ValueError("a model-check claim checks fogbook's own model: its source is 'fogbook'")
        if self.book_value is not None:
            if self.kind == "model-check":
                raise ValueError("a model-check claim has no book_value (it checks fogbook's own model)")
            if not _listed_book_value(self.book_value, self.book_ref):
                raise ValueError(
                    f"book_value {self.book_value!r} at book_ref {self.book_ref!r} is not a number printed in the "
                    "book: list it with its place in fogbook/book/book_values.csv, or put our own value in 'ours'")

    @property
    def group(self) -> str:
        """``"book"`` (a verdict on the book), ``"fogbook"`` (our own conclusion) or ``"model-check"``."""
        return group_of({"kind": self.kind, "source": self.source})

    def evaluate(self, ours, criterion: Criterion, note: str = "", *, measured: Any = None) -> "Claim":
        """Record our computed value and the verdict that ``criterion`` computes; return ``self``.

        Parameters
        ----------
        ours : number, str, sequence, dict or Ensemble
            Our computed value as printed (same unit as ``book_value``). A dict prints as
            ``key value, key value``; an Ensemble as ``mean ± standard error``.
        criterion : Criterion
            The rule that decides the verdict, with its reason (``why=``). A verdict string is
            rejected: verdicts are computed, never typed.
        note : str
            Context for the reader (why, what metric, what fails).
        measured : optional
            The value the criterion judges when it differs from what is printed (e.g. the raw
            numbers behind a labelled string); default ``ours``. Stored in the record for the re-check.

        Raises
        ------
        TypeError
            When ``criterion`` is not a Criterion (a literal verdict included) or a value cannot be stored.
        ValueError
            When ``ours`` is None, the criterion has no ``why``, or a value is not finite.

        The evaluation is appended to the ledger file named by ``FOGBOOK_CLAIMS_FILE`` when that
        variable is set.

        Returns
        -------
        Claim
            ``self``, with the result filled in.
        """
        if ours is None:
            raise ValueError("ours must be the computed value, got None")
        if isinstance(criterion, str):
            raise TypeError(f"criterion must be a Criterion (within, at_most, ranking, ...), not the literal "
                            f"verdict {criterion!r}: verdicts are computed from a stated criterion")
        if not isinstance(criterion, Criterion):
            raise TypeError(f"criterion must be a Criterion, got {type(criterion).__name__}")
        if not criterion.why:
            raise ValueError("the criterion needs why=: the reason for its limit or tolerance (the book's precision, "
                             "a physical bound or the measurement's uncertainty), stated before the result")
        printed = ", ".join(f"{k} {format_value(v, self.digits)}" for k, v in ours.items()) \
            if isinstance(ours, dict) else ours
        _check_value(printed, "ours")
        note = _check_text(note, "note", required=False)
        judged = ours if measured is None else measured
        stored = encode_value(judged)
        judgement = criterion.judge(judged)
        again = criterion_from_spec(json.loads(json.dumps(criterion.spec))).judge(
            decode_value(json.loads(json.dumps(stored))))
        if again.verdict != judgement.verdict:      # the ledger must be able to re-check what it records
            raise ValueError(f"the verdict {judgement.verdict!r} cannot be re-checked from the stored record "
                             f"(it gives {again.verdict!r}): judge plain numbers, lists, dicts or Ensembles")
        if judgement.verdict in ("holds-under-metric", "undecided") and judgement.detail:
            prefix = "undecided: " if judgement.verdict == "undecided" else ""
            note = prefix + judgement.detail + (f"; {note}" if note else "")
        self.ours, self.verdict, self.note = printed, judgement.verdict, note
        self.criterion, self.judgement, self.measured = criterion, judgement, stored
        self._record()
        return self

    @property
    def evaluated(self) -> bool:
        """True once :meth:`evaluate` has been called."""
        return self.verdict is not None

    def _book_text(self) -> str:
        if self.book_value is None:
            return "model check (no book value)" if self.kind == "model-check" else "stated without a number"
        return self._with_unit(self.book_value)

    def _with_unit(self, value) -> str:
        text = format_value(value, self.digits)
        return f"{text} {self.unit}" if self.unit and value is not None else text

    def ensembles(self) -> dict[str, Ensemble]:
        """The ensembles behind the judged value (``""`` for a single one, metric names for a dict).

        Returns
        -------
        dict of str to Ensemble
            Empty when the value holds no ensemble.
        """
        value = decode_value(self.measured) if self.measured is not None else None
        if isinstance(value, Ensemble):
            return {"": value}
        if isinstance(value, dict):
            return {k: v for k, v in value.items() if isinstance(v, Ensemble)}
        return {}

    def _source_text(self) -> str:
        if self.source == "fogbook":
            return "fogbook"
        return f"{self.source}: {self.location}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record: what was judged, by which criterion, from which source, with its verdict.

        Returns
        -------
        dict
            The ledger record.
        """
        ens = self.ensembles()
        return {
            "notebook": os.environ.get(NOTEBOOK_ENV) or None,
            "section": self.section,
            "statement": self.statement,
            "quantity": self.quantity,
            "condition": self.condition,
            "source": self.source,
            "location": self.location,
            "reading": self.reading,
            "kind": self.kind,
            "group": self.group,
            "unit": self.unit,
            "book_value": _jsonable(self.book_value),
            "book_ref": self.book_ref,
            "ours": _jsonable(self.ours),
            "measured": self.measured,
            "book_text": self._book_text(),
            "ours_text": self._with_unit(self.ours),
            "verdict": self.verdict,
            "note": self.note,
            "criterion": str(self.criterion) if self.criterion else "",
            "criterion_spec": self.criterion.spec if self.criterion else None,
            "why": self.criterion.why if self.criterion else "",
            "ensembles": {k: e.summary() for k, e in ens.items()},
            "runs_to_decide": self.judgement.runs_to_decide if self.judgement else None,
        }

    def _record(self) -> None:
        target = os.environ.get(CLAIMS_FILE_ENV)
        if not target:
            return
        path = Path(target)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(self.to_dict(), ensure_ascii=False) + "\n")

    def _runs_line(self) -> str | None:
        ens = self.ensembles()
        if not ens:
            return None
        sizes = {(e.n, e.seeds, e.confidence) for e in ens.values()}
        if len(sizes) == 1:
            n, seeds, conf = sizes.pop()
            return (f"  runs     : n = {n}, seeds {describe_seeds(seeds)} (mean ± standard error; "
                    f"{conf:.0%} t-interval judged)")
        return "  runs     : " + "; ".join(f"{k} n = {e.n}, seeds {describe_seeds(e.seeds)}" for k, e in ens.items())

    def __str__(self) -> str:
        verdict = self.verdict or "not evaluated"
        head = "model check" if self.kind == "model-check" else "claim"
        lines = [f"{head} §{self.section} [{verdict}] ({self._source_text()}): {self.statement}"]
        if self.reading:
            lines.append(f"  reading  : {self.reading}")
        lines.append(f"  quantity : {self.quantity}")
        if self.condition:
            lines.append(f"  condition: {self.condition}")
        book = self._book_text()
        if self.book_ref and self.book_value is not None:
            book += f" ({self.book_ref})"
        lines.append(f"  book     : {book}")
        lines.append(f"  ours     : {self._with_unit(self.ours)}")
        runs = self._runs_line()
        if runs:
            lines.append(runs)
        if self.criterion:
            lines.append(f"  criterion: {self.criterion}")
            lines.append(f"  why      : {self.criterion.why}")
        if self.note:
            lines.append(f"  note     : {self.note}")
        return "\n".join(lines)


def group_of(record: dict[str, Any]) -> str:
    """The ledger group of a record: ``"book"``, ``"fogbook"`` or ``"model-check"``.

    Parameters
    ----------
    record : dict
        A ledger record.

    Returns
    -------
    str
        Its group.
    """
    if record.get("kind") == "model-check":
        return "model-check"
    return "book" if record.get("source") in BOOK_SOURCES else "fogbook"


# --------------------------------------------------------------------------- ledger files

def load_records(path: str | Path) -> list[dict[str, Any]]:
    """Read a ledger: a JSON-lines file (one claim per line) or a JSON list (``claims.json``).

    Parameters
    ----------
    path : path
        The ledger file.

    Returns
    -------
    list of dict
        The records in file order.

    Raises
    ------
    ValueError
        If the file does not hold JSON objects.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    stripped = text.lstrip()
    if stripped.startswith("["):
        records = json.loads(stripped)
    else:
        records = [json.loads(line) for line in text.splitlines() if line.strip()]
    if not all(isinstance(r, dict) for r in records):
        raise ValueError(f"{path} is not a claims ledger (expected JSON objects)")
    return records


def latest_records(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Keep the last evaluation of each (notebook, section, statement), in first-seen order.

    A notebook cell that is run twice appends its claim twice; the ledger shows it once.

    Parameters
    ----------
    records : iterable of dict
        Ledger records in the order appended.

    Returns
    -------
    list of dict
        One record per claim.
    """
    latest: dict[tuple, dict[str, Any]] = {}
    for rec in records:
        key = (rec.get("notebook"), rec.get("section"), rec.get("statement"))
        latest[key] = rec  # a dict keeps the first-seen position and the last value
    return list(latest.values())


def recheck(records: Iterable[dict[str, Any]]) -> list[str]:
    """Recompute every verdict from its stored record.

    Each record's criterion is rebuilt from ``criterion_spec`` and judges the stored ``measured`` value; a
    record without them, with an unknown source, or whose recomputed verdict differs, is reported.

    Parameters
    ----------
    records : iterable of dict
        Ledger records.

    Returns
    -------
    list of str
        One line per disagreement; empty when all agree.
    """
    problems = []
    for rec in records:
        name = f"{rec.get('notebook') or '?'} §{rec.get('section')}: {str(rec.get('statement', ''))[:60]}"
        if rec.get("source") not in SOURCES:
            problems.append(f"{name}: no valid source ({rec.get('source')!r})")
            continue
        spec, measured = rec.get("criterion_spec"), rec.get("measured")
        if spec is None or measured is None:
            problems.append(f"{name}: the record holds no criterion or measured value to re-check")
            continue
        try:
            again = criterion_from_spec(spec).judge(decode_value(measured)).verdict
        except (TypeError, ValueError, KeyError) as exc:
            problems.append(f"{name}: cannot re-check ({exc})")
            continue
        if again != rec.get("verdict"):
            problems.append(f"{name}: stored verdict {rec.get('verdict')!r}, recomputed {again!r}")
    return problems


_COLUMNS = (("notebook", "notebook"), ("section", "§"), ("statement", "claim"), ("source", "source"),
            ("book_text", "book"), ("ours_text", "ours"), ("verdict", "verdict"))
_GROUP_TITLES = {"book": "verdicts on the book", "fogbook": "fogbook's own conclusions",
                 "model-check": "model checks"}


def _cell(rec: dict[str, Any], key: str) -> str:
    value = rec.get(key)
    if key == "section" and value:
        return f"§{value}"
    return _MISSING if value in (None, "") else str(value)


def _count(n: int) -> str:
    return f"{n} claim" if n == 1 else f"{n} claims"


def tally(records: Sequence[dict[str, Any]]) -> str:
    """``"12 claims: 5 holds, 0 holds-under-metric, 4 does-not-hold, 3 undecided"``.

    Parameters
    ----------
    records : sequence of dict
        Ledger records.

    Returns
    -------
    str
        The tally line.
    """
    counts = {v: sum(r.get("verdict") == v for r in records) for v in VERDICTS}
    return f"{_count(len(records))}: " + ", ".join(f"{n} {v}" for v, n in counts.items())


def format_table(records: Sequence[dict[str, Any]], *, max_statement: int = 60) -> str:
    """Plain-text table of claims, then a tally of each group.

    Columns: notebook, section, claim, source, book, ours, verdict; groups: verdicts on the book, fogbook's own
    conclusions, model checks.

    Parameters
    ----------
    records : sequence of dict
        Ledger records.
    max_statement : int
        Characters of a statement shown before it is cut.

    Returns
    -------
    str
        The table and the tallies.
    """
    if not records:
        return "no claims recorded"
    rows = []
    for rec in records:
        row = [_cell(rec, key) for key, _ in _COLUMNS]
        if len(row[2]) > max_statement:
            row[2] = row[2][: max_statement - 3] + "..."
        rows.append(row)
    header = [title for _, title in _COLUMNS]
    widths = [max(len(r[i]) for r in rows + [header]) for i in range(len(header))]

    def fmt(row):
        return "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip()

    lines = [fmt(header), fmt(["-" * w for w in widths])] + [fmt(r) for r in rows]
    lines.append("")
    for group in GROUPS:
        members = [r for r in records if group_of(r) == group]
        lines.append(f"{_GROUP_TITLES[group]}: {tally(members)}")
    return "\n".join(lines)
