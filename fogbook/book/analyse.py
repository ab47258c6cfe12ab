"""``fogbook analyse FILE``: the IMU noise report of a recorded file, from the shell (Book §1.2).

Input: a PSINS text IMU file (gyros and accelerometers), a text table (CSV, ';'-, tab- or
whitespace-separated, optional header row, decimal point or comma) of rates, a ``.npy`` array
(n,) or (n, k), or a headerless raw binary file of row-major (n, k) samples. Tables need the
unit of their columns -- one for all, per kind (``gyro=deg/s,accel=g``, kinds from the column
names) or per column (``gx=deg/s,ax=g``) -- and the sampling rate, unless a time column (named
t, t_s, time, timestamp ..., or a regularly increasing first column) gives it; a time column is
used (its rate against ``--fs``, its gaps), never analysed. Before the analysis the record is
checked (:func:`fogbook.data.check_record`): what is found (gaps, knocks, saturation, spikes,
steps, dead channels, a unit or kind that looks wrong) is printed with what was done about it,
and ``--strict`` refuses such a record. Long records are never held whole:
text is streamed once into a raw float64 file, binary files are read one column at a
time (memory: one column's float64 array, which the Allan computation then works in, plus
small buffers). MATLAB ``.mat`` files and ROS bags (``sensor_msgs/Imu``; a ``.bag`` file, a ROS 2 bag's
folder or its ``.db3`` / ``.mcap`` file) are read whole by :mod:`fogbook.formats` (units per column or kind as
for tables; a bag's are ROS's rad/s and m/s^2, ``--topic`` picks one of several IMU topics). Output: the
printed table, ``noise_report.json`` (terms with intervals,
curves, bias stabilities) and ``allan.png`` / ``allan.pdf`` in the output folder.
"""
from __future__ import annotations

import os
import sys
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..allan import FitWarning, ImuNoiseReport, analyse_axis, imu_noise_report
from ..formats import read_mat_imu, read_rosbag_imu
from ..data import (Channel, ColumnFile, RecordError, check_columns, column_kind, open_npy, open_raw,
                    read_psins_imu, resolve_units, si_unit_of, sniff_format, table_header, text_to_columns,
                    time_column, time_scale)
from ..units import UNITS
from ..validate import check_choice, check_positive
from ..viz.allan import plot_noise_report

__all__ = ["AnalyseOptions", "analyse_file", "Progress"]

_FORMATS = ("auto", "psins", "text", "npy", "raw", "mat", "rosbag")


@dataclass(frozen=True)
class AnalyseOptions:
    """What ``fogbook analyse`` was asked (see :func:`analyse_file`); each field is the option of the same name.

    Attributes
    ----------
    fmt : str
        Input format: "auto" (detect), "psins", "text", "npy", "raw", "mat" or "rosbag" (``--format``).
    fs : float or None
        Sampling rate (Hz) of a table of samples; None takes it from the time column.
    units : tuple of str
        Units of the data columns: one for all, one per column, per kind ("gyro=deg/s") or per column name.
    columns : tuple of str or None
        Columns to analyse (names or numbers); None analyses every data column.
    delimiter : str or None
        Column separator of a text table; "auto" or None detects it from the first data line.
    overlapping : bool
        Overlapping Allan estimator (False: non-overlapping).
    raw_columns : int or None
        Number of columns of a raw binary file.
    raw_dtype : str
        Value type of a raw binary file (numpy dtype name).
    figures : bool
        Write the figures beside the JSON.
    decimal : str
        Decimal mark of a text table, "." or ",".
    time : str or None
        The time column: "auto" (a named or regularly increasing first column), a column, or "none".
    strict : bool
        Refuse a record the record check finds a problem in, instead of analysing around it.
    check : bool
        Run the record check (gaps, knocks, saturation, steps) before the analysis.
    ranges : tuple of str
        Output ranges of the sensors in their units ("gyro=300"); samples at them are saturation.
    topic : str or None
        The ``sensor_msgs/Imu`` topic of a ROS bag; None takes its only IMU topic.
    """

    fmt: str = "auto"
    fs: float | None = None
    units: tuple[str, ...] = ()
    columns: tuple[str, ...] | None = None
    delimiter: str | None = "auto"
    overlapping: bool = True
    raw_columns: int | None = None
    raw_dtype: str = "float64"
    figures: bool = True
    decimal: str = "."
    time: str | None = "auto"
    strict: bool = False
    check: bool = True
    ranges: tuple[str, ...] = ()
    topic: str | None = None


class Progress:
    """A one-line progress bar on a stream (stderr), for long records; silent when ``enabled`` is False.

    Parameters
    ----------
    enabled : bool
        Draw the bar (False: every call does nothing).
    stream : text stream, optional
        Where the bar is drawn; default ``sys.stderr``.
    """

    def __init__(self, enabled: bool, stream=None) -> None:
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.label = ""

    def start(self, label: str) -> Callable[[float], None]:
        """Start a bar labelled ``label``.

        Parameters
        ----------
        label : str
            Text in front of the bar (the step being run).

        Returns
        -------
        callable
            :meth:`update`, to be called with the fraction done.
        """
        self.label = label
        return self.update

    def update(self, fraction: float) -> None:
        """Redraw the bar at ``fraction`` done (a new line once it reaches 1).

        Parameters
        ----------
        fraction : float
            Fraction done, 0 to 1.
        """
        if self.enabled:
            bar = "#" * int(30 * fraction)
            self.stream.write(f"\r{self.label:28s} [{bar:30s}] {100 * fraction:5.1f}%")
            if fraction >= 1.0:
                self.stream.write("\n")
            self.stream.flush()


def _parse_units(units: Sequence[str]):
    """``--units`` items: plain units (one for all, or one per data column) or key=unit pairs (a kind,
    "gyro"/"accel", or a column name) -- not both."""
    keyed = [u for u in units if "=" in u]
    if keyed and len(keyed) != len(units):
        raise ValueError("--units: give either plain units (deg/h, or one per column) or key=unit pairs "
                         "(gyro=deg/s,accel=g or gx=deg/s,...), not both")
    if keyed:
        return {k.strip(): v.strip() for k, v in (u.split("=", 1) for u in keyed)}
    return list(units)


def _declared_units(names, data_idx, units: Sequence[str]) -> list[str]:
    if not units:
        raise ValueError("--units is needed for a table of samples (e.g. --units deg/h; per kind "
                         "--units gyro=deg/s,accel=g; or one per column such as --units deg/h,deg/h,deg/h,ug,ug,ug)")
    try:
        declared = resolve_units(names, data_idx, units=_parse_units(units))
    except ValueError as exc:
        text = str(exc)
        raise ValueError(("--" + text) if text.startswith("units") else text) from None
    return declared


def _ranges(items: Sequence[str]) -> dict:
    """``--range gyro=300,ax=16`` -> {"gyro": 300.0, "ax": 16.0} (in the declared units)."""
    out = {}
    for it in items:
        if "=" not in it:
            raise ValueError(f"--range: expected key=value (a kind or column name, e.g. gyro=300), got {it!r}")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise ValueError(f"--range: {v!r} is not a number (in {it!r})") from None
    return out


def _table_report(cf: ColumnFile, names: Sequence[str], data_cols: Sequence[int], time_col: int | None,
                  t_scale: float, opts: AnalyseOptions, progress: Progress, source: str) -> ImuNoiseReport:
    """Check and analyse columns ``data_cols`` of ``cf`` (its column ``time_col`` the time stamps)."""
    t = None
    if time_col is not None:
        t = cf.column(time_col, progress=progress.start(f"reading {cf.names[time_col]}")) * t_scale
    if opts.fs is None and t is None:
        raise ValueError("--fs (sampling rate in Hz) is needed for a table of samples without a time column")
    fs = None if opts.fs is None else check_positive(opts.fs, "fs")
    declared = _declared_units(names, data_cols, opts.units)
    chans = []
    for k, u in zip(data_cols, declared):
        si = si_unit_of(u)
        chans.append(Channel(cf.names[k], "gyro" if si == "rad/s" else "accel", si, u))

    def column(i: int, label: str = "checking"):
        data = cf.column(data_cols[i], progress=progress.start(f"{label} {chans[i].name}"))
        data *= UNITS[chans[i].declared]
        return data

    rc = None
    if opts.check:
        rc = check_columns(chans, column, cf.n_rows, fs, t=t, ranges=_ranges(opts.ranges))
        if opts.strict and rc.problems:
            raise RecordError("the record check found problems (--strict refuses to analyse the record):\n"
                              + "\n".join("  " + f.line() for f in rc.problems))
        fs = rc.fs
    elif fs is None:
        fs = _fs_from_time(t)
    axes, skipped = [], []
    for i, c in enumerate(chans):
        if rc is not None and c.name in rc.skip:
            skipped.append((c.name, "; ".join(f.message for f in rc.for_channel(c.name) if f.kind == "dead")))
            continue
        data = column(i, "reading")
        kw = {} if rc is None else dict(valid=rc.valid(c.name), breaks=rc.breaks_for(c.name),
                                        findings=rc.for_channel(c.name))
        axes.append(analyse_axis(c.name, data, fs, c.unit, overlapping=opts.overlapping, overwrite=True, **kw))
        del data  # the next column reuses the memory
    if not axes:
        raise ValueError("no column can be analysed: " + "; ".join(f"{n}: {w}" for n, w in skipped))
    return ImuNoiseReport(axes=tuple(axes), fs=fs, n_samples=cf.n_rows, source=source, check=rc,
                          skipped=tuple(skipped))


def _fs_from_time(t) -> float:
    """Sampling rate from time stamps: 1 / the mean of the intervals within 1.5 median intervals."""
    d = np.diff(t)
    med = float(np.median(d[d > 0])) if np.any(d > 0) else 0.0
    normal = (d > 0) & (d <= 1.5 * med)
    if not np.any(normal):
        raise ValueError("--fs is needed: the time column does not increase")
    return 1.0 / float(np.mean(d[normal]))


def _time_and_data(names: Sequence[str], columns, time_opt, first_values) -> tuple[int | None, list[int]]:
    """The time column (or None) and the data columns: ``columns`` (names or numbers) or all, minus the time."""
    names = tuple(names)
    t_idx = time_column(names, time_opt, first_values)
    if columns is None:
        data = [k for k in range(len(names)) if k != t_idx]
    else:
        data = []
        for c in columns:
            if isinstance(c, str) and not c.lstrip("-").isdigit():
                if c not in names:
                    raise ValueError(f"--columns: no column named {c!r}; the file has {list(names)}")
                k = names.index(c)
            else:
                k = int(c)
                if not 0 <= k < len(names):
                    raise ValueError(f"--columns: column {k} out of range for {len(names)} columns")
            if k == t_idx or column_kind(names[k]) == "time":
                t_idx = k if t_idx is None else t_idx   # a time column is used, never analysed
                continue
            data.append(k)
    if not data:
        raise ValueError(f"--columns: no data column left to analyse (the file has {list(names)}; "
                         f"{names[t_idx]!r} is its time column)" if t_idx is not None else "--columns: no data column")
    return t_idx, data


def analyse_file(path: str | os.PathLike, opts: AnalyseOptions = AnalyseOptions(), *,
                 out_dir: str | os.PathLike | None = None, progress: Progress | None = None) -> ImuNoiseReport:
    """Noise report of a recorded file; with ``out_dir``, write JSON and figures there.

    Parameters
    ----------
    path : path
        The record (PSINS .imu, text table, .npy, raw binary, MATLAB .mat or ROS bag).
    opts : AnalyseOptions
        What was asked (format, rate, units, columns, estimator, check).
    out_dir : path, optional
        Folder for ``noise_report.json`` and the figures; None writes nothing.
    progress : Progress, optional
        Progress bar for long records.

    Returns
    -------
    fogbook.allan.ImuNoiseReport
        Allan curves and fitted noise terms per axis, with the record check's findings.

    Raises
    ------
    ValueError
        For a malformed file (naming the line) or missing options (units of a .mat file, columns of a raw
        file, no data column).
    FileNotFoundError
        When the file does not exist.
    """
    p = Path(path)
    if not p.is_file() and not (p / "metadata.yaml").is_file():      # a ROS 2 bag is a folder
        raise FileNotFoundError(f"no such file: {p}")
    check_choice(opts.fmt, "format", _FORMATS)
    progress = progress or Progress(False)
    fmt = sniff_format(p) if opts.fmt == "auto" else opts.fmt
    if fmt == "psins":
        with warnings.catch_warnings():  # the report's table carries each axis's fit message
            warnings.simplefilter("ignore", FitWarning)
            report = imu_noise_report(read_psins_imu(p), overlapping=opts.overlapping, source=p.name,
                                      check=opts.check, strict=opts.strict, ranges=_ranges(opts.ranges) or None)
    elif fmt in ("mat", "rosbag"):          # fogbook.formats: read whole, units carried
        if fmt == "mat" and not opts.units:
            raise ValueError("--units is needed for a .mat file (e.g. --units deg/h, or per kind "
                             "--units gyro=deg/s,accel=g)")
        record = (read_mat_imu(p, fs=opts.fs, units=_parse_units(opts.units), columns=opts.columns, time=opts.time)
                  if fmt == "mat" else
                  read_rosbag_imu(p, opts.topic, fs=opts.fs, columns=opts.columns,
                                  time=opts.time if opts.time in ("header", "receive") else "auto"))
        with warnings.catch_warnings():  # the report's table carries each axis's fit message
            warnings.simplefilter("ignore", FitWarning)
            report = imu_noise_report(record, overlapping=opts.overlapping, source=p.name, check=opts.check,
                                      strict=opts.strict, ranges=_ranges(opts.ranges) or None)
    elif fmt in ("npy", "raw"):
        if fmt == "raw" and opts.raw_columns is None:
            raise ValueError("--raw-columns is needed for a raw binary file")
        cf = open_npy(p) if fmt == "npy" else open_raw(p, opts.raw_columns, opts.raw_dtype)
        idx = _binary_indices(cf, opts.columns)
        probe = cf.column(0) if opts.time == "auto" and cf.n_cols > 1 else None
        t_idx, data = _time_and_data(cf.names, None if idx is None else [str(i) for i in idx], opts.time, probe)
        report = _table_report(cf, cf.names, data, t_idx, 1.0, opts, progress, p.name)
    else:
        if out_dir is not None:
            Path(out_dir).mkdir(parents=True, exist_ok=True)
        names, delim, first = table_header(p, opts.delimiter, opts.decimal)
        t_named = time_column(names, opts.time)
        probe_col = opts.time == "auto" and t_named is None and bool(first) and _is_number(first[0], opts.decimal)
        with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
            t_idx, data = _time_and_data(names, opts.columns, opts.time, None)
            read = sorted(set(data) | ({t_idx} if t_idx is not None else set()) | ({0} if probe_col else set()))
            cf = text_to_columns(p, Path(tmp) / "columns.f64", delimiter=delim, columns=read, decimal=opts.decimal,
                                 progress=progress.start("parsing text"))
            pos = {k: j for j, k in enumerate(read)}
            if t_idx is None and probe_col:
                t_idx = time_column(names, "auto", cf.column(pos[0]))
                data = [k for k in data if k != t_idx]
            if not data:
                raise ValueError(f"no data column to analyse: the file has {list(names)}")
            report = _table_report(cf, names=[names[k] for k in read], data_cols=[pos[k] for k in data],
                                   time_col=None if t_idx is None else pos[t_idx],
                                   t_scale=1.0 if t_idx is None else time_scale(names[t_idx]), opts=opts,
                                   progress=progress, source=p.name)
    if out_dir is not None:
        write_outputs(report, out_dir, figures=opts.figures)
    return report


def _binary_indices(cf: ColumnFile, columns) -> list[int] | None:
    if columns is None:
        return None
    try:
        idx = [int(c) for c in columns]
    except ValueError:
        raise ValueError("--columns of a binary file are column numbers (0, 1, ...)") from None
    bad = [i for i in idx if not 0 <= i < cf.n_cols]
    if bad:
        raise ValueError(f"--columns {bad} out of range for {cf.n_cols} columns")
    return idx


def _is_number(cell: str, decimal: str) -> bool:
    try:
        float(cell.replace(decimal, ".") if decimal != "." else cell)
        return True
    except ValueError:
        return False


def write_outputs(report: ImuNoiseReport, out_dir: str | os.PathLike, *, figures: bool = True) -> list[Path]:
    """Write ``noise_report.json`` and (with ``figures``) ``allan.png`` and ``allan.pdf``; return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "noise_report.json"]
    written[0].write_text(report.to_json(), encoding="utf-8")
    if figures:
        fig = plot_noise_report(report)
        for ext in ("png", "pdf"):
            target = out / f"allan.{ext}"
            fig.savefig(target)
            written.append(target)
        plt.close(fig)
    return written
