"""The fast path of fogbook's text-table readers (``fogbook.data.read_imu_csv``, ``text_to_columns``).

``fogbook.data`` finds a table's header, separator and first data row; from that row on, the numbers are
parsed here by numpy's C parser, :func:`numpy.loadtxt` (numpy >= 1.23): over the whole file at once
(:func:`read_rows`, as fast as ``np.loadtxt`` itself), or block by block for a record too long to hold as
text (:func:`iter_rows`: memory is one block of a few MB).

The readers' contract is kept exactly. Whatever numpy does not take as it stands — a parse error, a wrong
column count, NaN or inf, a ``#`` comment line among the data, a text column (such as ISO times) that is not
read, a decimal comma, a number such as ``1_000`` that Python reads and numpy does not, a space or a longer
string as separator — goes to the line-by-line reader the caller passes in (``parse_rows``, in
``fogbook.data``), which names the first bad line with its hint, or returns the rows the fast path was too
strict for. :func:`iter_rows` does so block by block; :func:`read_rows` falls back to :func:`iter_rows`. Lines
are split and skipped as ``fogbook.data`` does (universal newlines; blank lines and lines starting with
``#``), so a line has the same number on both paths. ``benchmarks/bench_data.py`` measures it against
``np.loadtxt`` and pandas on the same file.

When pandas is installed (the optional ``fastcsv`` extra; the test suite has it through statsmodels), its C
reader does the same work several times faster than ``np.loadtxt`` (the figures for the benchmark's 69 MB
file are in ``benchmarks/results/data.json``): it is used for texts of :data:`PANDAS_BYTES` or more (below
that, importing pandas costs more than it saves) or when pandas is imported already. It is held to the same
contract (quotes, comments and missing values are not interpreted: a value Python's ``float`` would not
read is not read, and goes line by line). :data:`ENGINE` chooses: "auto", "numpy" or "pandas".
"""
from __future__ import annotations

import csv
import io
import os
import re
import sys
import warnings
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

__all__ = ["read_rows", "iter_rows", "BLOCK_CHARS", "ENGINE", "PANDAS_BYTES"]

#: characters per block of :func:`iter_rows` (about 60 000 rows of a 7-column IMU table)
BLOCK_CHARS = 1 << 22
#: "auto" (pandas for large texts when it is installed, else numpy), "numpy" or "pandas"
ENGINE = "auto"
#: a text at least this long is parsed by pandas when ENGINE is "auto" (and pandas is installed)
PANDAS_BYTES = 48 << 20

#: parse_rows(lines, line_numbers) -> the rows' columns ``want`` as a float array, or a ValueError naming a line
ParseRows = Callable[[list, list], np.ndarray]


def _fast_delimiter(delimiter: str | None) -> bool:
    """Separators numpy's parser splits exactly as ``str.split`` does: runs of whitespace (None), or one
    character that is not a space, a line end, a quote or ``#`` (anything else goes line by line)."""
    return delimiter is None or (len(delimiter) == 1 and delimiter not in " \r\n\"#.")


def _data(raw: str) -> bool:
    """A data line: neither blank nor a ``#`` comment (the rule of ``fogbook.data``'s readers)."""
    return bool(raw.strip()) and not raw.lstrip().startswith("#")


def _first_data_line(path: Path, first_row: str) -> int:
    """Line number of the first data row ``first_row``: the first data line, or the second when the first is
    the header (two equal lines are never header and row: a header has a text cell that the row has not)."""
    seen = 0
    with path.open("r", encoding="utf-8", errors="strict") as fh:   # universal newlines, as fogbook.data
        for lineno, raw in enumerate(fh, 1):
            if _data(raw):
                if raw == first_row:
                    return lineno
                seen += 1
                if seen == 2:
                    break
    raise ValueError(f"{path.name}: its first data row is not where it was a moment ago (was the file changed "
                     "while being read?)")


def _pandas(size: int):
    """The pandas module when it should parse a text of ``size`` characters (see :data:`ENGINE`), else None."""
    if ENGINE == "numpy" or (ENGINE == "auto" and size < PANDAS_BYTES and "pandas" not in sys.modules):
        return None
    try:
        import pandas  # lazy: optional (the `fastcsv` extra), 0.5 s import, only for large texts
    except ImportError:
        if ENGINE == "pandas":
            raise
        return None
    return pandas


def _exact_float_option(pd) -> dict:
    """The ``read_csv`` option that makes pandas round every number as Python's ``float`` (and ``np.loadtxt``)
    does: before pandas 3.1 the default parser is off by an ulp for some numbers, and ``float_precision=
    "round_trip"`` is needed; from 3.1 on the default is exact and the option is deprecated."""
    major, minor = (int(part) for part in re.match(r"(\d+)\.(\d+)", pd.__version__).groups())   # "3.1.0rc1" too
    return {"float_precision": "round_trip"} if (major, minor) < (3, 1) else {}


def _read_csv(pd, source, delimiter: str | None) -> np.ndarray | None:
    """pandas' C reader on ``source`` with nothing interpreted (quotes, comments, missing values), or None."""
    try:
        frame = pd.read_csv(source, header=None, sep=r"\s+" if delimiter is None else delimiter, engine="c",
                            dtype=np.float64, quoting=csv.QUOTE_NONE, na_filter=False, comment=None,
                            skip_blank_lines=True, **_exact_float_option(pd))
    except ValueError:              # a value that is not a number, a row of other length, no data (all ValueErrors)
        return None
    return frame.to_numpy(dtype=np.float64)


def _loadtxt(source, n_cols: int, delimiter: str | None, want: Sequence[int], *, pd=None,
             **kw) -> np.ndarray | None:
    """Columns ``want`` of ``np.loadtxt(source)`` (or pandas' reader: ``pd``) when every row has ``n_cols``
    finite numbers, else None."""
    if pd is not None:
        data = _read_csv(pd, source, delimiter)
        if data is None:
            return None
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)          # "input contained no data"
                data = np.loadtxt(source, dtype=np.float64, delimiter=delimiter, comments=None, ndmin=2,
                                  encoding="utf-8", **kw)
        except ValueError:
            return None
    if data.shape[0] == 0:
        return np.empty((0, len(want)))
    if data.shape[1] != n_cols:
        return None
    if len(want) != n_cols or list(want) != list(range(n_cols)):
        data = data[:, list(want)]
    return data if np.isfinite(data).all() else None


def _count_lines(text: str) -> int:
    """Lines in ``text`` as universal newlines count them (``\\n``, ``\\r\\n``, a lone ``\\r``)."""
    n = text.count("\n") + text.count("\r") - text.count("\r\n")
    return n + (1 if text and text[-1] not in "\r\n" else 0)


def _block(text: str, first_lineno: int, n_cols: int, delimiter: str | None, want: Sequence[int], decimal: str,
           parse_rows: ParseRows, pd=None) -> np.ndarray:
    """The data rows of ``text`` (whole lines): numpy's parser when it takes the text as it stands, else the
    caller's line-by-line reader (which names a malformed line)."""
    if not text.strip():
        return np.empty((0, len(want)))
    if _fast_delimiter(delimiter) and "#" not in text and (decimal == "." or delimiter != ","):
        fast = text if decimal == "." else text.replace(decimal, ".")
        data = _loadtxt(io.StringIO(fast, newline=None), n_cols, delimiter, want, pd=pd)
        if data is not None:
            return data
    lines, linenos = [], []
    for k, raw in enumerate(io.StringIO(text, newline=None)):
        if _data(raw):
            lines.append(raw)
            linenos.append(first_lineno + k)
    return parse_rows(lines, linenos) if lines else np.empty((0, len(want)))


def iter_rows(path: str | os.PathLike, first_row: str, n_cols: int, delimiter: str | None, want: Sequence[int],
              decimal: str, parse_rows: ParseRows, *, block_chars: int = BLOCK_CHARS) -> Iterator:
    """``(rows, n_chars)`` per block of the table from its first data row ``first_row`` on: the float64 rows
    (columns ``want``) of the block's data lines, and how many characters of the file the block covered.

    ``n_cols`` is the table's column count, ``delimiter`` its resolved separator (None: whitespace),
    ``decimal`` "." or ","; ``parse_rows(lines, line_numbers)`` is the line-by-line reader.
    """
    p = Path(path)
    want = list(want)
    if not first_row:
        return
    start = _first_data_line(p, first_row)
    pd = _pandas(p.stat().st_size)
    with p.open("r", encoding="utf-8", errors="strict", newline="") as fh:
        for _ in range(start - 1):
            fh.readline()
        pending = ""
        while True:
            chunk = fh.read(block_chars)
            text = pending + chunk
            if chunk:
                # whole lines only: cut after the last line end (a final "\r" may be half of "\r\n": kept back)
                cut = max(text.rfind("\n"), text.rfind("\r", 0, len(text) - 1)) + 1
                if cut == 0:                        # one line longer than a block: read on
                    pending = text
                    continue
                text, pending = text[:cut], text[cut:]
            if text:
                yield _block(text, start, n_cols, delimiter, want, decimal, parse_rows, pd), len(text)
                start += _count_lines(text)
            if not chunk:
                return


def read_rows(path: str | os.PathLike, first_row: str, n_cols: int, delimiter: str | None, want: Sequence[int],
              decimal: str, parse_rows: ParseRows) -> np.ndarray:
    """Every data row (columns ``want``, float64) of a table held whole in memory; arguments as :func:`iter_rows`.

    One ``np.loadtxt`` call over the file after the header; a file it does not take as it stands is read
    again by :func:`iter_rows`, fast where it can be and line by line where it cannot.
    """
    p = Path(path)
    want = list(want)
    if not first_row:
        return np.empty((0, len(want)))
    start = _first_data_line(p, first_row)
    if decimal == "." and _fast_delimiter(delimiter):
        pd = _pandas(p.stat().st_size)
        if pd is None:
            data = _loadtxt(os.fspath(p), n_cols, delimiter, want, skiprows=start - 1)
        else:
            with p.open("r", encoding="utf-8", errors="strict") as fh:     # universal newlines, as counted
                for _ in range(start - 1):
                    fh.readline()
                data = _loadtxt(fh, n_cols, delimiter, want, pd=pd)
        if data is not None:
            return data
    parts = [rows for rows, _ in iter_rows(p, first_row, n_cols, delimiter, want, decimal, parse_rows)]
    return np.concatenate(parts) if parts else np.empty((0, len(want)))
