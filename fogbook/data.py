"""Readers for real IMU records: the PSINS text format and plain CSV (Book §1.2.4, §1.3.3).

The book identifies FOG error models from static records of the gyro output. To
run the same analysis on real data, :func:`read_psins_imu` loads the PSINS
toolbox's text IMU format (used by the ring-laser-gyro sample record shipped in
``data/psins``) and :func:`read_imu_csv` a CSV or whitespace table of rates or increments,
converted to SI through :mod:`fogbook.units` when its ``unit`` is given (the record then
carries its SI unit). Long records (24-72 h at 1-2 kHz) are read one column at a time:
:func:`open_npy`, :func:`open_raw` and :func:`text_to_columns` (text streamed once into a raw
file) give a :class:`ColumnFile` whose :meth:`ColumnFile.column` holds one axis in memory.
Every reader's error for a malformed file names the line (with a hint when the line looks like another
separator, a decimal comma or a text column). A time column (t, t_s, time, timestamp, Time (ms) ..., or a
regularly increasing first column) is read into the record's ``t``, never taken for a sensor axis; gyro and
accelerometer columns carry their own units (``units={"gyro": "deg/s", "accel": "g"}`` or per column, in
the spellings of :data:`fogbook.units.UNIT_ALIASES`). :func:`check_record` (from :mod:`fogbook.recordcheck`)
checks a record before its noise analysis: time stamps, gaps, saturation, knocks, spikes, steps, dead
channels and the plausibility of each unit.

PSINS text format: lines starting with ``%`` are comments; then three header lines

    1: pitch0 roll0 yaw0 (deg)  VE0 VN0 VU0 (m/s)
    2: lat0 lon0 (deg)  h0 (m)  t0 (s)  sampling interval (ms)  g (m/s^2)
    3: gyro scale (arcsec/count) x3,  accelerometer scale (ug*s/count) x3

a blank line, and one line per sample with six integer counts: angle increments
x, y, z and velocity increments x, y, z. So dtheta = counts * gf * arcsec and
dv = counts * af * 1e-6 * g (the "ug" is of the g given in line 2).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from . import _textread
from .recordcheck import Channel, Finding, RecordCheck, RecordError, check_columns, check_record
from .records import IncrementSeries, RateSeries
from .units import UNITS, canonical_unit, to_si
from .validate import check_choice, check_int, check_positive

__all__ = ["ImuRecord", "CsvRecord", "resource", "find_psins_file", "read_psins_imu", "read_imu_csv", "si_unit_of",
           "ColumnFile", "open_npy", "open_raw", "text_to_columns", "sniff_format", "check_record",
           "check_columns", "Finding", "RecordCheck", "RecordError", "Channel", "time_column", "column_kind",
           "resolve_units", "table_header", "time_scale"]

#: rate units by quantity, and the SI unit each converts to
_SI_OF = {"rad/s": "rad/s", "deg/s": "rad/s", "deg/h": "rad/s", "m/s^2": "m/s^2", "g": "m/s^2", "mg": "m/s^2",
          "ug": "m/s^2"}

_PSINS_NAME = "lasergyro.imu"


@dataclass(frozen=True)
class ImuRecord(IncrementSeries):
    """A strapdown IMU record in SI units.

    dtheta (n,3) rad and dv (n,3) m/s are body-frame increments per interval dt (s);
    lat, lon (rad) and h (m) the site; euler0 the header's initial [pitch, roll, yaw]
    (rad; PSINS yaw is counter-clockwise from north like fogbook's); vel0 (3,) m/s
    ENU; g the header's local gravity (m/s^2); t0 the start time (s). ``n``, ``fs``,
    ``rates`` (dtheta/dt) and ``specific_force`` (dv/dt) come from :class:`IncrementSeries`.

    Attributes
    ----------
    dtheta, dv : numpy.ndarray
        Angle (rad) and velocity (m/s) increments, (n, 3).
    dt : float
        Sample interval, s.
    lat, lon : float
        Site latitude and longitude, rad.
    h : float
        Site height, m.
    euler0 : numpy.ndarray
        Initial [pitch, roll, yaw], rad.
    vel0 : numpy.ndarray
        Initial ENU velocity, m/s.
    g : float
        Local gravity of the header, m/s^2.
    t0 : float
        Start time, s.
    path : pathlib.Path or None
        The file read.
    """

    dtheta: np.ndarray
    dv: np.ndarray
    dt: float
    lat: float
    lon: float
    h: float
    euler0: np.ndarray
    vel0: np.ndarray
    g: float
    t0: float
    path: Path | None = None


@dataclass(frozen=True)
class CsvRecord(RateSeries):
    """Columns of a CSV record as rates, per second, in SI when read with a ``unit``.

    ``rates`` (n, k); ``fs`` (Hz); ``names`` of the columns; ``unit`` the SI unit of
    ``rates`` ("rad/s" for gyro columns, "m/s^2" for accelerometer columns), or None when
    the file was read with a bare ``scale`` and no unit, or its columns have different units.
    ``t`` the time column in seconds (None when the file has none), ``time_name`` its name;
    per column, ``units`` the SI unit, ``kinds`` "gyro", "accel", "time" (a time column asked for
    by name stays a column, unconverted) or None, ``declared_units`` the unit the file was read
    in; ``fs_declared`` the sampling rate the caller gave (None when ``fs`` came from ``t``).

    Attributes
    ----------
    rates : numpy.ndarray
        (n, k) rates.
    fs : float
        Sampling rate, Hz.
    names : tuple of str
        Column names.
    unit : str or None
        SI unit of ``rates``, or None.
    t : numpy.ndarray or None
        Time column, s.
    units, kinds, declared_units : tuple
        Per column: SI unit, kind, unit as read.
    time_name : str or None
        Name of the time column.
    fs_declared : float or None
        The sampling rate the caller gave.
    """

    rates: np.ndarray
    fs: float
    names: tuple[str, ...]
    unit: str | None = None
    t: np.ndarray | None = None
    units: tuple = ()
    kinds: tuple = ()
    declared_units: tuple = ()
    time_name: str | None = None
    fs_declared: float | None = None


#: an installed fogbook's copies of the repository files it reads at run time, under their repository paths
#: (``_packaged/data/glossary.csv``); the build writes them into the wheel (``tools/packaging/fogbook_build.py``)
PACKAGED_DIR = Path(__file__).resolve().parent / "_packaged"
#: the repository root when fogbook runs from a source checkout (an editable install)
CHECKOUT_DIR = Path(__file__).resolve().parent.parent
#: the commands that get a checkout, for the messages of what needs one
CHECKOUT_COMMAND = "git clone https://github.com/OWNER/fogbook && cd fogbook && bash tools/run.sh reproduce"


def resource(name: str) -> Path:
    """A file or folder fogbook reads at run time, by its path in the repository.

    The installed copy (an installed wheel carries ``data/`` and ``notebooks/exercises/``) when there is
    one, else the file of the source checkout fogbook runs from.

    Parameters
    ----------
    name : str
        The path relative to the repository root, with ``/`` separators (``"data/glossary.csv"``,
        ``"notebooks/exercises"``).

    Returns
    -------
    pathlib.Path
        The existing file or folder.

    Raises
    ------
    TypeError
        If ``name`` is not a string.
    ValueError
        If ``name`` is absolute or climbs out of the repository (``..``).
    FileNotFoundError
        If neither the installed package nor a checkout holds it; the message names the command that
        gets a checkout.
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a repository path as a str, got {type(name).__name__}")
    rel = Path(name)
    if not name or rel.is_absolute() or ".." in rel.parts:
        raise ValueError(f"name must be a relative path inside the repository, got {name!r}")
    for base in (PACKAGED_DIR, CHECKOUT_DIR):
        if (base / rel).exists():
            return base / rel
    raise FileNotFoundError(f"{name} is neither in the installed fogbook ({PACKAGED_DIR}) nor in a source "
                            f"checkout ({CHECKOUT_DIR / rel}); get a checkout: {CHECKOUT_COMMAND}")


def _data_dir() -> Path:
    try:
        return resource("data")
    except FileNotFoundError:
        return CHECKOUT_DIR / "data"      # neither: what needs a file from it raises, naming the file


#: the data folder (shipped records; see data/README.md): the installed copy, else the checkout's ``data/``
DATA_DIR = _data_dir()


def find_psins_file(path: str | os.PathLike | None = None) -> Path | None:
    """Locate the PSINS sample record; return its Path or None when absent.

    Looks at ``path`` if given (a file, or a folder holding ``lasergyro.imu``), else the copy fogbook
    ships in ``data/psins/lasergyro.imu`` (inside the installed package, or in the checkout; see
    :data:`DATA_DIR`), else the env var ``FOGBOOK_PSINS`` (a record kept elsewhere).

    Parameters
    ----------
    path : str or os.PathLike, optional
        A PSINS file, or a folder holding ``lasergyro.imu``.

    Returns
    -------
    pathlib.Path or None
        The file, or None when no candidate exists.
    """
    candidates = []
    if path is not None:
        candidates.append(Path(path))
    else:
        candidates.append(DATA_DIR / "psins" / _PSINS_NAME)
        if os.environ.get("FOGBOOK_PSINS"):
            candidates.append(Path(os.environ["FOGBOOK_PSINS"]))
    for c in candidates:
        if c.is_dir():
            c = c / _PSINS_NAME
        if c.is_file():
            return c
    return None


def _header_numbers(line: str, lineno: int, count: int, what: str) -> list[float]:
    parts = line.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"PSINS file line {lineno}: header ({what}) must be numbers, got {line.strip()!r}") from None
    if len(values) != count:
        raise ValueError(f"PSINS file line {lineno}: header ({what}) needs {count} numbers, got {len(values)}")
    return values


def _parse_counts(lines: list[str], first_lineno: int) -> np.ndarray:
    """Six integer columns per line; on failure, scan for the first bad line."""
    try:
        flat = np.array(" ".join(lines).split(), dtype=np.int64)
        if flat.size == 6 * len(lines) and all(len(ln.split()) == 6 for ln in lines[:1] + lines[-1:]):
            counts = flat.reshape(-1, 6)
            return counts
    except ValueError:
        pass
    for i, ln in enumerate(lines):
        parts = ln.split()
        if len(parts) != 6:
            raise ValueError(f"PSINS file line {first_lineno + i}: expected 6 integer columns, got {len(parts)}")
        try:
            [int(p) for p in parts]
        except ValueError:
            raise ValueError(f"PSINS file line {first_lineno + i}: non-integer count in {ln.strip()!r}") from None
    raise ValueError("PSINS file: inconsistent column counts")  # only reachable if the fast path misjudged


def read_psins_imu(path: str | os.PathLike | None = None) -> ImuRecord:
    """Read a PSINS text IMU file (format in the module docstring) into SI units.

    With no ``path``, the shipped sample record (:func:`find_psins_file`). Raises
    ``ValueError`` naming the line for a malformed header or data line,
    ``FileNotFoundError`` if the file does not exist.

    Parameters
    ----------
    path : str or os.PathLike, optional
        The PSINS file; default the shipped sample record.

    Returns
    -------
    ImuRecord
        The record in SI units, with the header's site and initial state.

    Raises
    ------
    ValueError
        For a malformed header or data line (naming the line).
    FileNotFoundError
        If the file does not exist, or with no ``path`` the sample record is not found (the message says how
        to point at it or get a checkout).
    """
    if path is None:
        path = find_psins_file()
        if path is None:
            raise FileNotFoundError(f"the PSINS sample record is not in {DATA_DIR / 'psins'}: set FOGBOOK_PSINS to "
                                    f"a copy of {_PSINS_NAME}, or get a checkout: {CHECKOUT_COMMAND}")
    p = Path(path)
    text = p.read_text(encoding="ascii", errors="strict").splitlines()
    i = 0
    while i < len(text) and text[i].lstrip().startswith("%"):
        i += 1
    header = []
    while i < len(text) and len(header) < 3:
        if text[i].strip():
            header.append((i + 1, text[i]))
        i += 1
    if len(header) < 3:
        raise ValueError(f"PSINS file {p.name}: needs 3 header lines after the comments, found {len(header)}")
    att = _header_numbers(header[0][1], header[0][0], 6, "pitch roll yaw VE VN VU")
    site = _header_numbers(header[1][1], header[1][0], 6, "lat lon h t0 interval_ms g")
    scale = _header_numbers(header[2][1], header[2][0], 6, "gyro and accel scale factors")
    if abs(site[0]) > 90:
        raise ValueError(f"PSINS file line {header[1][0]}: latitude {site[0]} deg out of range")
    if site[4] <= 0 or site[5] <= 0 or any(s <= 0 for s in scale):
        raise ValueError(f"PSINS file lines {header[1][0]}-{header[2][0]}: interval, g and scale factors must be > 0")
    data_lines, first = [], None
    for j in range(i, len(text)):
        if text[j].strip() and not text[j].lstrip().startswith("%"):
            if first is None:
                first = j + 1
            data_lines.append(text[j])
    if not data_lines:
        raise ValueError(f"PSINS file {p.name}: no data lines")
    counts = _parse_counts(data_lines, first)
    gf = np.array(scale[:3]) * to_si(1.0, "arcsec")
    af = np.array(scale[3:]) * 1e-6 * site[5]  # ug*s of the local g per count
    return ImuRecord(
        dtheta=counts[:, :3] * gf, dv=counts[:, 3:] * af, dt=site[4] * 1e-3,
        lat=to_si(site[0], "deg"), lon=to_si(site[1], "deg"), h=site[2],
        euler0=to_si(np.array(att[:3]), "deg"), vel0=np.array(att[3:]), g=site[5], t0=site[3], path=p,
    )


def si_unit_of(unit: str) -> str:
    """SI unit of a rate unit: "rad/s" for "deg/h", "m/s^2" for "ug" ...; other units are an error.

    Parameters
    ----------
    unit : str
        A rate unit (any spelling :func:`fogbook.units.canonical_unit` knows).

    Returns
    -------
    str
        "rad/s" or "m/s^2".

    Raises
    ------
    ValueError
        If ``unit`` is no rate unit.
    """
    if unit not in _SI_OF:
        raise ValueError(f"unit must be a rate of turn or specific force unit {tuple(_SI_OF)}, got {unit!r}")
    return _SI_OF[unit]


def _split(line: str, delimiter: str | None) -> list[str]:
    return [c.strip() for c in (line.split(delimiter) if delimiter else line.split())]


def _number(cell: str, decimal: str = ".") -> bool:
    try:
        float(cell.replace(decimal, ".") if decimal != "." else cell)
        return True
    except ValueError:
        return False


def _header(first: str, delimiter: str | None, second: str | None = None,
            decimal: str = ".") -> tuple[tuple[str, ...], int]:
    """Column names and the number of header rows (0 or 1) from the first line.

    A first line with a cell that is not a number is a header, unless every such cell sits in a column
    that is text in the second line too (a data row with a text column, such as ISO times)."""
    cells = _split(first, delimiter)
    text = [k for k, c in enumerate(cells) if not _number(c, decimal)]
    if not text:
        return tuple(f"col{k}" for k in range(len(cells))), 0
    if second is not None:
        nxt = _split(second, delimiter)
        if len(nxt) == len(cells) and all(not (_number(nxt[k], decimal) or _number(nxt[k], ",")) for k in text):
            return tuple(f"col{k}" for k in range(len(cells))), 0
    return tuple(cells), 1


def _guess_delimiter(line: str, decimal: str) -> str | None:
    """The separator of a data line: tab, ';', ',' (unless it is the decimal mark), else whitespace."""
    for d in ("\t", ";", ","):
        if d in line and d != decimal:
            return d
    return None


def _hint(line: str, delimiter: str | None, decimal: str, names, idx) -> str:
    """Why a line may not parse: the separator or decimal mark it seems to use, or a text column."""
    hints = []
    stripped = line.strip()
    if delimiter is not None and delimiter not in stripped and len(stripped.split()) > 1:
        hints.append(f"the line has no {delimiter!r} but is whitespace-separated: read it with delimiter=None "
                     "(or 'auto'; --delimiter ' ' in fogbook analyse)")
    if ";" in stripped and delimiter != ";":
        hints.append("it has ';' separators: delimiter=';'")
    if re.search(r"\d,\d", stripped) and decimal != "," and delimiter != ",":
        hints.append("it has decimal commas: decimal=',' (--decimal ,)")
    if delimiter == "," and ";" in stripped and "," in stripped:
        hints.append("';'-separated with decimal commas? delimiter=';', decimal=','")
    cells = _split(line, delimiter)
    if not hints and len(cells) == len(names):
        bad = [names[k] for k in idx if k < len(cells) and not _number(cells[k], decimal)]
        if bad:
            hints.append(f"column(s) {', '.join(repr(b) for b in bad)} hold text ({cells[names.index(bad[0])]!r}): "
                         "leave them out with columns=[...] (--columns)")
    return ("; hint: " + "; ".join(hints)) if hints else ""


def _every_row_has(lines: list[str], n_cols: int, delimiter: str | None) -> bool:
    """True when every line has ``n_cols`` cells (a surplus on one row and a shortfall on another would
    otherwise cancel in the token count and shift the data silently)."""
    if delimiter:
        return all(ln.count(delimiter) == n_cols - 1 for ln in lines)
    return all(len(ln.split()) == n_cols for ln in lines)


def _parse_rows(lines: list[str], linenos: list[int], n_cols: int, delimiter: str | None, name: str,
                idx: Sequence[int] | None = None, decimal: str = ".", names: Sequence[str] = ()) -> np.ndarray:
    """Rows of ``n_cols`` cells, columns ``idx`` (default all) as numbers; a malformed line raises
    ValueError naming its line number (with a hint at the separator, decimal mark or a text column)."""
    idx = list(range(n_cols)) if idx is None else list(idx)
    names = tuple(names) or tuple(f"col{k}" for k in range(n_cols))
    text = " ".join(lines) if delimiter is None else delimiter.join(ln.rstrip("\r\n") for ln in lines)
    if decimal != ".":
        text = text.replace(decimal, ".")
    tokens = text.split(delimiter) if delimiter else text.split()
    try:
        values = np.array(tokens, dtype=float)
    except ValueError:
        values = None
    if values is not None and values.size == n_cols * len(lines) and _every_row_has(lines, n_cols, delimiter):
        data = values.reshape(len(lines), n_cols)[:, idx]
        if np.all(np.isfinite(data)):
            return data
    rows = []
    for lineno, ln in zip(linenos, lines):
        cells = _split(ln, delimiter)
        if len(cells) != n_cols:
            raise ValueError(f"{name} line {lineno}: expected {n_cols} columns, got {len(cells)}"
                             + _hint(ln, delimiter, decimal, names, idx))
        try:
            row = [float(cells[k].replace(decimal, ".") if decimal != "." else cells[k]) for k in idx]
        except ValueError:
            raise ValueError(f"{name} line {lineno}: not a number in {ln.strip()!r}"
                             + _hint(ln, delimiter, decimal, names, idx)) from None
        if not all(np.isfinite(row)):
            raise ValueError(f"{name} line {lineno}: NaN or inf value")
        rows.append(row)
    return np.array(rows, dtype=float).reshape(len(rows), len(idx))


def _select(names: tuple[str, ...], columns) -> list[int]:
    if columns is None:
        return list(range(len(names)))
    idx = []
    for c in columns:
        if isinstance(c, str) and not c.lstrip("-").isdigit():
            if c not in names:
                raise ValueError(f"columns: no column named {c!r}; the file has {list(names)}")
            idx.append(names.index(c))
        else:
            k = int(c)
            if not 0 <= k < len(names):
                raise ValueError(f"columns: index {k} out of range for {len(names)} columns")
            idx.append(k)
    return idx


def _iter_blocks(path: Path, delimiter: str | None, block: int, decimal: str = "."):
    """The column names and the separator, then (line numbers, lines) blocks of data lines (blank and #
    lines skipped). ``delimiter="auto"`` takes the separator from the first data line (tab, ';', ',',
    else whitespace)."""
    if decimal not in (".", ","):
        raise ValueError(f"decimal must be '.' or ',', got {decimal!r}")
    if delimiter is not None and delimiter != "auto" and delimiter == decimal:
        raise ValueError(f"delimiter and decimal are both {decimal!r}: a decimal comma needs another separator, "
                         "e.g. delimiter=';'")
    with path.open("r", encoding="utf-8", errors="strict") as fh:
        lineno, head = 0, []
        for raw in fh:
            lineno += 1
            if raw.strip() and not raw.lstrip().startswith("#"):
                head.append((lineno, raw))
                if len(head) == 2:
                    break
        if not head:
            raise ValueError(f"{path.name}: no data lines")
        first = head[0][1]
        second = head[1][1] if len(head) > 1 else None
        if delimiter == "auto":
            delimiter = _guess_delimiter(second if second is not None else first, decimal)
        names, skip = _header(first, delimiter, second, decimal)
        pending = head[skip:]
        yield names, delimiter, (pending[0][1] if pending else "")
        lines, linenos = [ln for _, ln in pending], [k for k, _ in pending]
        for raw in fh:
            lineno += 1
            if not raw.strip() or raw.lstrip().startswith("#"):
                continue
            lines.append(raw)
            linenos.append(lineno)
            if len(lines) >= block:
                yield linenos, lines
                lines, linenos = [], []
        if lines:
            yield linenos, lines


_TIME_NAME = re.compile(r"^(t|time|times|timestamp|timestamps|tow|gps_?time|sec|secs|seconds|elapsed)"
                        r"(?:[_\s-]?(s|sec|ms|us|ns))?$")
_TIME_SCALE = {None: 1.0, "s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_GYRO_NAME = re.compile(r"(gyr|omega|angvel|ang_vel|dtheta|^w[_\s]?[xyz123]$|^g[_\s]?[xyz123]$|rate_?[xyz]$)")
_ACCEL_NAME = re.compile(r"(acc|specific|^a[_\s]?[xyz123]$|^f[_\s]?[xyz123]$|^dv[_\s]?[xyz123]?$)")


def _bare(name: str) -> str:
    """A column name lower-cased, without a unit in brackets ("Time (s)" -> "time"; "t[ms]" -> "t_ms")."""
    low = name.strip().lower()
    m = re.match(r"^(.*?)\s*[\(\[]\s*([a-zµ]+)\s*[\)\]]\s*$", low)
    if m:
        unit = m.group(2).replace("µ", "u")
        return f"{m.group(1)}_{unit}" if unit in _TIME_SCALE else m.group(1)
    return low


def column_kind(name: str) -> str | None:
    """"time", "gyro" or "accel" when a column's name says so (t_s, Time (s), gyro_x, wx, acc_y, ax ...), else None.

    Parameters
    ----------
    name : str
        A column name.

    Returns
    -------
    str or None
        The kind, or None when the name does not say.
    """
    bare = _bare(name)
    if _TIME_NAME.match(bare):
        return "time"
    if _ACCEL_NAME.search(bare):
        return "accel"
    if _GYRO_NAME.search(bare):
        return "gyro"
    return None


def time_scale(name: str) -> float:
    """Seconds per unit of a time column, from its name: 1e-3 for "t_ms" or "Time (ms)", else 1.

    Parameters
    ----------
    name : str
        The time column's name.

    Returns
    -------
    float
        Seconds per unit.
    """
    return _time_scale(name)


def _time_scale(name: str) -> float:
    m = _TIME_NAME.match(_bare(name))
    return _TIME_SCALE.get(m.group(2) if m else None, 1.0)


def _looks_like_time(values: np.ndarray) -> bool:
    """Increasing at >= 99 % of the steps with regular steps (robust spread < 10 %): a time column."""
    if values.size < 10:
        return False
    d = np.diff(values)
    if np.mean(d > 0) < 0.99:
        return False
    med = float(np.median(d))
    return med > 0 and 1.4826 * float(np.median(np.abs(d - med))) < 0.1 * med


def time_column(names: Sequence[str], time="auto", first_values: np.ndarray | None = None) -> int | None:
    """Index of the time column: ``time`` a name or index; "auto" the first column named like a time
    (t, t_s, time, timestamp, Time (ms) ...), else column 0 when ``first_values`` increase regularly and its
    name is not a sensor's; None for none (``time=None``).

    Parameters
    ----------
    names : sequence of str
        The column names.
    time : str, int or None, optional
        "auto" (default), a column name or index, or None.
    first_values : numpy.ndarray, optional
        The first rows of the table, for the "regularly increasing" test.

    Returns
    -------
    int or None
        The column index, or None.
    """
    if time is None:
        return None
    if time != "auto":
        return _select(tuple(names), [time])[0]
    for k, nm in enumerate(names):
        if column_kind(nm) == "time":
            return k
    if first_values is not None and column_kind(names[0]) is None and _looks_like_time(first_values):
        return 0
    return None


def resolve_units(names: Sequence[str], data_idx: Sequence[int], unit=None, units=None) -> list[str | None]:
    """The declared unit (fogbook.units spelling) of each data column ``data_idx`` of a table.

    ``unit`` one unit for every data column; ``units`` a mapping of column name or kind ("gyro", "accel")
    to a unit, or a sequence of one unit per data column; per-name entries win over per-kind ones, and
    both over ``unit``. Spellings such as "dps", "deg/sec", "°/s", "mg" are accepted. A gyro unit on a
    column named like an accelerometer (or the reverse) is a ``ValueError`` naming the columns.

    Parameters
    ----------
    names : sequence of str
        The table's column names.
    data_idx : sequence of int
        Indices of the data columns.
    unit : str, optional
        One unit for every data column.
    units : mapping or sequence, optional
        Units per name or kind, or one per data column.

    Returns
    -------
    list of str or None
        The unit of each data column (None where none is declared).

    Raises
    ------
    ValueError
        For a mapping key that is no column or kind, a sequence of the wrong length, a kind's unit for a
        column whose name gives no kind, or a unit that does not fit its column's kind.
    """
    names = tuple(names)
    data_idx = list(data_idx)
    per: list[str | None] = [None if unit is None else canonical_unit(unit, "unit")] * len(data_idx)
    if units is not None:
        if isinstance(units, str):
            units = {"*": units}
        if isinstance(units, Mapping):
            keys = dict(units)
            for key in keys:
                if key not in ("gyro", "accel", "*") and key not in names:
                    raise ValueError(f"units: {key!r} is neither a column of the file {list(names)} nor a kind "
                                     "('gyro', 'accel')")
            for j, k in enumerate(data_idx):
                nm = names[k]
                kind = column_kind(nm)
                if nm in keys:
                    per[j] = canonical_unit(keys[nm], f"units[{nm!r}]")
                elif kind in ("gyro", "accel") and kind in keys:
                    per[j] = canonical_unit(keys[kind], f"units[{kind!r}]")
                elif "*" in keys:
                    per[j] = canonical_unit(keys["*"], "units")
                elif ("gyro" in keys or "accel" in keys) and per[j] is None:
                    raise ValueError(f"units: column {nm!r} is neither a gyro nor an accelerometer by its name; "
                                     f"give its unit by name, e.g. units={{{nm!r}: 'deg/s'}} "
                                     f"(--units {nm}=deg/s)")
        else:
            seq = [u for u in units]
            if len(seq) == 1:
                seq = seq * len(data_idx)
            if len(seq) != len(data_idx):
                raise ValueError(f"units gives {len(seq)} units for {len(data_idx)} columns (the data columns: "
                                 f"{', '.join(names[k] for k in data_idx)})")
            per = [canonical_unit(u, "units") for u in seq]
    wrong = {}
    for j, k in enumerate(data_idx):
        if per[j] is None:
            continue
        si = si_unit_of(per[j])
        kind = column_kind(names[k])
        if (kind == "accel" and si == "rad/s") or (kind == "gyro" and si == "m/s^2"):
            wrong.setdefault((per[j], kind), []).append(names[k])
    if wrong:
        (u, kind), cols = next(iter(wrong.items()))
        what = "a rate-of-turn" if si_unit_of(u) == "rad/s" else "a specific-force"
        raise ValueError(f"units: {u!r} is {what} unit, but column(s) {', '.join(cols)} are "
                         f"{'accelerometers' if kind == 'accel' else 'gyros'} by their names: give each kind its "
                         "unit, e.g. units={'gyro': 'deg/s', 'accel': 'g'} (--units gyro=deg/s,accel=g)")
    return per


def table_header(path: str | os.PathLike, delimiter: str | None = "auto",
                 decimal: str = ".") -> tuple[tuple[str, ...], str | None, list[str]]:
    """(column names, separator, cells of the first data row) of a text table, as :func:`read_imu_csv` sees it.

    Parameters
    ----------
    path : str or os.PathLike
        The text table.
    delimiter : str or None, optional
        "auto" (default), a separator, or None for whitespace.
    decimal : str, optional
        "." (default) or ",".

    Returns
    -------
    tuple
        ``(names, separator, first_row_cells)``.
    """
    blocks = _iter_blocks(Path(path), delimiter, 1, decimal)
    names, delim, first = next(blocks)
    blocks.close()
    return names, delim, _split(first, delim) if first else []


def read_imu_csv(path: str | os.PathLike, fs: float | None = None, kind: str = "rate", *, unit: str | None = None,
                 scale: float = 1.0, columns=None, delimiter: str | None = "auto", decimal: str = ".",
                 units=None, time="auto") -> CsvRecord:
    """Read a CSV (or ';'-, tab- or whitespace-separated) file of sensor samples, one row per sample.

    Parameters
    ----------
    path : file with an optional single header row of column names; blank lines and lines
        starting with ``#`` are skipped.
    fs : sampling rate in Hz; None takes it from the time column (the mean of its regular intervals).
    kind : "rate" (values are rates) or "increment" (values are increments per sample,
        converted to rates by multiplying by fs).
    unit : unit of the rate every data column describes (for increments: increment unit per second),
        e.g. "deg/h", "rad/s", "ug", "m/s^2" (or "dps", "deg/sec", "°/s", "mg" ...); the record is then
        in SI and knows its unit.
    units : units per column or per kind instead: ``{"gyro": "deg/s", "accel": "g"}`` (kinds by column
        name: gyro_x, gx, wx ... / acc_x, ax, fx ...), ``{"gx": "deg/s", "ax": "g", ...}``, or a sequence of
        one unit per data column. A gyro unit on an accelerometer-named column (or the reverse) is an error.
    scale : extra factor applied to every value (legacy; with no ``unit`` the record's
        unit stays unknown).
    columns : optional sequence of column indices or names to keep (other columns, also text ones such
        as ISO time strings, are not read).
    delimiter : "auto" (default: tab, ';', ',' or whitespace, from the first data line), a separator, or
        None for whitespace.
    decimal : "." or "," (a decimal comma, with a separator other than ",").
    time : "auto" (a column named t, t_s, time, timestamp, Time (ms) ..., else a regularly increasing
        first column), a column name or index, or None. The time column is never a data column unless
        ``columns`` names it; the record's ``t`` holds it in seconds (ms, us, ns by its name or, later,
        by :func:`check_record` against ``fs``).

    Returns
    -------
    CsvRecord
        The data columns as rates (SI when ``unit`` or ``units`` is given), with the time column in ``t``.

    Raises
    ------
    ValueError
        For a malformed line (naming its line number, with a hint when the line looks like another
        separator, a decimal comma or a text column), an unknown unit or column, or a unit that does not
        fit its column's kind.

    Examples
    --------
    >>> rec = read_imu_csv("bench.csv", units={"gyro": "deg/s", "accel": "g"})   # doctest: +SKIP
    >>> rec.names, rec.fs, rec.units          # time column used for fs, not analysed  # doctest: +SKIP
    """
    fs = None if fs is None else check_positive(fs, "fs")
    scale = check_positive(scale, "scale")
    check_choice(kind, "kind", ("rate", "increment"))
    p = Path(path)
    blocks = _iter_blocks(p, delimiter, 1 << 16, decimal)
    names, delim, first_row = next(blocks)
    idx = _select(names, columns)
    t_named = time_column(names, time)
    cells = _split(first_row, delim)
    probe = time == "auto" and t_named is None and bool(cells) and _number(cells[0], decimal)
    want = sorted(set(idx) | ({t_named} if t_named is not None else set()) | ({0} if probe else set()))
    blocks.close()   # rows by numpy's C parser (fogbook._textread); line by line, naming a bad line, where needed
    table = _textread.read_rows(p, first_row, len(names), delim, want, decimal, lambda lines, linenos: _parse_rows(
        lines, linenos, len(names), delim, f"CSV file {p.name}", want, decimal, names))
    if table.shape[0] < 2:
        raise ValueError(f"CSV file {p.name}: needs at least 2 data rows, got {table.shape[0]}")
    col = {k: table[:, j] for j, k in enumerate(want)}
    t_idx = t_named if t_named is not None else time_column(names, time, col.get(0))
    return columns_record(names, col, idx, t_idx, fs=fs, kind=kind, unit=unit, units=units, scale=scale,
                          columns=columns, source=f"CSV file {p.name}")


def _fs_from_time(t: np.ndarray, name: str) -> float:
    """Sampling rate from a time column (s): the mean of the regular steps (gaps and repeats left out)."""
    d = np.diff(t)
    med = float(np.median(d[d > 0])) if np.any(d > 0) else 0.0
    normal = (d > 0) & (d <= 1.5 * med)
    if not np.any(normal):
        raise ValueError(f"fs: the time column {name!r} does not increase; give fs")
    return 1.0 / float(np.mean(d[normal]))


def columns_record(names: Sequence[str], col: dict[int, np.ndarray], idx: Sequence[int], t_idx: int | None, *,
                   fs: float | None, kind: str, unit: str | None, units, scale: float, columns, source: str,
                   fs_declared: float | None = None) -> CsvRecord:
    """The record of parsed columns ``col`` (index -> samples) of a table named ``names``: the time column
    ``t_idx`` (in s) gives ``fs`` when it is None, each sensor column is converted to SI by its declared
    unit (per column or per kind, :func:`resolve_units`) times ``scale`` (and ``fs`` for increments).
    Shared by :func:`read_imu_csv` and the readers of :mod:`fogbook.formats`, so one table gives one record
    whatever file holds it. ``fs_declared``: a rate the file itself declares, kept for the record check."""
    t = None
    if t_idx is not None:
        t = col[t_idx] * _time_scale(names[t_idx])
        fs_used = _fs_from_time(t, names[t_idx]) if fs is None else fs
    elif fs is None:
        raise ValueError(f"fs: give the sampling rate (Hz); {source} has no time column to take it from "
                         f"(columns {list(names)})")
    else:
        fs_used = fs
    data_idx = [k for k in idx if k != t_idx] if columns is None else list(idx)
    sensor_idx = [k for k in data_idx if k != t_idx]
    dec_of = dict(zip(sensor_idx, resolve_units(names, sensor_idx, unit, units)))
    factor = scale * (fs_used if kind == "increment" else 1.0)
    n = len(next(iter(col.values())))
    out = np.empty((n, len(data_idx)))
    si_units, kinds, dec_units = [], [], []
    for j, k in enumerate(data_idx):
        if k == t_idx:
            out[:, j] = t
            si_units.append("s")
            kinds.append("time")
            dec_units.append("s")
            continue
        u = dec_of[k]
        si = None if u is None else si_unit_of(u)
        out[:, j] = col[k] * (factor * (UNITS[u] if u is not None else 1.0))
        si_units.append(si)
        kinds.append(None if si is None else ("gyro" if si == "rad/s" else "accel"))
        dec_units.append(u)
    sensor_si = {u for u, kd in zip(si_units, kinds) if kd != "time"}
    common = sensor_si.pop() if len(sensor_si) == 1 else None
    return CsvRecord(rates=out, fs=fs_used, names=tuple(names[k] for k in data_idx), unit=common, t=t,
                     units=tuple(si_units), kinds=tuple(kinds), declared_units=tuple(dec_units),
                     time_name=None if t_idx is None else names[t_idx],
                     fs_declared=fs if fs is not None else fs_declared)


# ----------------------------------------------------------------------------- long records on disk
@dataclass(frozen=True)
class ColumnFile:
    """A table of samples on disk, (n_rows, n_cols), read one column at a time.

    ``offset`` is the byte offset of the first value, ``dtype`` the stored type, ``fortran``
    True when columns are contiguous. :meth:`column` returns one column as a contiguous
    float64 array read in blocks of rows: memory is that array plus one small buffer,
    however long the record (24 h at 1 kHz is 8.64e7 samples, 0.69 GB per column).

    Attributes
    ----------
    path : pathlib.Path
        The file.
    offset : int
        Byte offset of the first value.
    dtype : numpy.dtype
        The stored type.
    n_rows, n_cols : int
        The table's shape.
    fortran : bool
        True when columns are contiguous.
    names : tuple of str
        Column names (empty when the file has none).
    """

    path: Path
    offset: int
    dtype: np.dtype
    n_rows: int
    n_cols: int
    fortran: bool = False
    names: tuple[str, ...] = ()

    def column(self, i: int, *, progress=None, block_rows: int = 1 << 18) -> np.ndarray:
        """Column ``i`` as float64; ``progress(fraction)`` is called after each block.

        Parameters
        ----------
        i : int
            The column index, 0 <= i < ``n_cols``.
        progress : callable, optional
            Called with the fraction read after each block.
        block_rows : int, optional
            Rows per block read.

        Returns
        -------
        numpy.ndarray
            The column, (n_rows,), float64.

        Raises
        ------
        ValueError
            If ``i`` is not a column of the table, or the column holds NaN or inf (naming the row).
        """
        i = check_int(i, "i", minimum=0)
        if i >= self.n_cols:
            raise ValueError(f"column {i} out of range: the file has {self.n_cols} columns")
        item = self.dtype.itemsize
        out = np.empty(self.n_rows)
        with open(self.path, "rb") as fh:
            if self.fortran or self.n_cols == 1:
                fh.seek(self.offset + i * self.n_rows * item)
                for start in range(0, self.n_rows, block_rows):
                    stop = min(start + block_rows, self.n_rows)
                    out[start:stop] = np.fromfile(fh, dtype=self.dtype, count=stop - start)
                    if progress:
                        progress(stop / self.n_rows)
            else:
                fh.seek(self.offset)
                for start in range(0, self.n_rows, block_rows):
                    stop = min(start + block_rows, self.n_rows)
                    buf = np.fromfile(fh, dtype=self.dtype, count=(stop - start) * self.n_cols)
                    out[start:stop] = buf.reshape(-1, self.n_cols)[:, i]
                    if progress:
                        progress(stop / self.n_rows)
        if not np.all(np.isfinite(out)):
            bad = int(np.argmax(~np.isfinite(out)))
            raise ValueError(f"{self.path.name}: NaN or inf in column {i} at row {bad}")
        return out


def open_npy(path: str | os.PathLike) -> ColumnFile:
    """Open a ``.npy`` file of shape (n,) or (n, k) for column-wise reading (no data loaded).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npy`` file.

    Returns
    -------
    ColumnFile
        The table, no data loaded.

    Raises
    ------
    ValueError
        If the file is not a valid ``.npy`` file of a 1-D or 2-D numeric array.
    """
    p = Path(path)
    with open(p, "rb") as fh:
        try:
            version = np.lib.format.read_magic(fh)
            read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                           else np.lib.format.read_array_header_2_0)
            shape, fortran, dtype = read_header(fh)
        except ValueError as exc:
            raise ValueError(f"{p.name}: not a valid .npy file ({exc})") from None
        offset = fh.tell()
    if dtype.kind not in "fiu" or len(shape) not in (1, 2):
        raise ValueError(f"{p.name}: needs a 1-D or 2-D numeric array, got {dtype} of shape {shape}")
    n_cols = 1 if len(shape) == 1 else shape[1]
    return ColumnFile(path=p, offset=offset, dtype=dtype, n_rows=shape[0], n_cols=n_cols, fortran=bool(fortran),
                      names=tuple(f"col{k}" for k in range(n_cols)))


def open_raw(path: str | os.PathLike, n_cols: int, dtype="float64") -> ColumnFile:
    """Open a headerless binary file of row-major (n, n_cols) samples of ``dtype``.

    Parameters
    ----------
    path : str or os.PathLike
        The binary file.
    n_cols : int
        Values per row.
    dtype : str or numpy.dtype, optional
        The stored type (default float64).

    Returns
    -------
    ColumnFile
        The table, no data loaded.

    Raises
    ------
    ValueError
        If the file size is not a whole number of rows of ``n_cols`` values of ``dtype``.
    """
    p = Path(path)
    n_cols = check_int(n_cols, "n_cols", minimum=1)
    dt = np.dtype(dtype)
    size = p.stat().st_size
    if size % (dt.itemsize * n_cols):
        raise ValueError(f"{p.name}: {size} bytes is not a whole number of rows of {n_cols} x {dt} values")
    return ColumnFile(path=p, offset=0, dtype=dt, n_rows=size // (dt.itemsize * n_cols), n_cols=n_cols,
                      names=tuple(f"col{k}" for k in range(n_cols)))


def text_to_columns(path: str | os.PathLike, out: str | os.PathLike, *, delimiter: str | None = ",",
                    columns=None, progress=None, decimal: str = ".") -> ColumnFile:
    """Stream a text table into a raw float64 file ``out`` (one pass, small buffers) and open it.

    Header, comments, blank lines, separators (``delimiter="auto"``), ``decimal`` and errors as in
    :func:`read_imu_csv`; columns not in ``columns`` (text ones too) are not read;
    ``progress(fraction)`` gets the fraction of the input bytes read.

    Parameters
    ----------
    path : str or os.PathLike
        The text table.
    out : str or os.PathLike
        The raw float64 file written.
    delimiter : str or None, optional
        "," (default), "auto", another separator, or None for whitespace.
    columns : sequence of int or str, optional
        The columns to keep (default all).
    progress : callable, optional
        Called with the fraction of the input bytes read.
    decimal : str, optional
        "." (default) or ",".

    Returns
    -------
    ColumnFile
        The written table, opened for column-wise reading.

    Raises
    ------
    ValueError
        For a malformed line (naming it), an unknown column, or fewer than 2 data rows.
    """
    p = Path(path)
    total = max(p.stat().st_size, 1)
    done = 0
    blocks = _iter_blocks(p, delimiter, 1 << 16, decimal)
    names, delimiter, first_row = next(blocks)
    blocks.close()   # rows by numpy's C parser in blocks (fogbook._textread); line by line where needed
    idx = _select(names, columns)
    rows = 0
    with open(out, "wb") as fh:
        for data, n_chars in _textread.iter_rows(p, first_row, len(names), delimiter, idx, decimal,
                                                 lambda lines, linenos: _parse_rows(
                                                     lines, linenos, len(names), delimiter, f"{p.name}", idx,
                                                     decimal, names)):
            np.ascontiguousarray(data).tofile(fh)
            rows += data.shape[0]
            done += n_chars
            if progress:
                progress(min(done / total, 1.0))
    if rows < 2:
        raise ValueError(f"{p.name}: needs at least 2 data rows, got {rows}")
    return ColumnFile(path=Path(out), offset=0, dtype=np.dtype(float), n_rows=rows, n_cols=len(idx),
                      names=tuple(names[k] for k in idx))


def sniff_format(path: str | os.PathLike) -> str:
    """"npy", "psins", "mat", "rosbag" or "text" from the file's name and first bytes ("raw" binary must be
    asked for). A ROS 2 bag is a folder (with ``metadata.yaml``) or a ``.db3`` / ``.mcap`` file; MATLAB and
    ROS 1 files are known by their extension or their header (:mod:`fogbook.formats` reads both).

    Parameters
    ----------
    path : str or os.PathLike
        The file (or a ROS 2 bag folder).

    Returns
    -------
    str
        The format's name.

    Raises
    ------
    ValueError
        For a folder that is not a ROS 2 bag, or a binary file that is not ``.npy`` (a raw layout must be
        asked for).
    """
    p = Path(path)
    if p.is_dir():
        if (p / "metadata.yaml").is_file():
            return "rosbag"
        raise ValueError(f"{p.name}: a folder, and not a ROS 2 bag (no metadata.yaml in it)")
    if p.suffix.lower() in (".bag", ".db3", ".mcap"):
        return "rosbag"
    if p.suffix.lower() == ".mat":
        return "mat"
    with open(p, "rb") as fh:
        head = fh.read(4096)
    if head.startswith(b"\x93NUMPY"):
        return "npy"
    if head.startswith(b"#ROSBAG V"):
        return "rosbag"
    if head.startswith(b"MATLAB "):
        return "mat"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{p.name}: binary file that is not .npy; give its layout (raw format, columns, dtype)") from None
    if p.suffix.lower() == ".imu" or any(ln.lstrip().startswith("%") for ln in text.splitlines()[:3]):
        return "psins"
    return "text"
