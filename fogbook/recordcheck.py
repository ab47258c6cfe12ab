"""Checks of a recorded IMU file before its noise analysis (Book §1.2.4, §1.3.1; Appendix B).

An Allan curve of a broken record still looks like an Allan curve, and a fit through it still
returns numbers: a knock of one second in a ten-hour record, read as white noise, can multiply the
angle random walk twenty times with a perfect reduced chi-square. :func:`check_record` looks at the
record itself first and returns :class:`Finding` s, each with the channel, the sample range
[start, stop), a severity ("note", "warning", "error"), what it does to the Allan curve and what the
noise report (:func:`fogbook.allan.imu_noise_report`, ``fogbook analyse``) does about it:

* **time stamps** (a time column): the sampling rate they give against the declared ``fs`` (a
  factor 1000 is read as milliseconds), gaps (an interval longer than 1.5 median intervals: the
  Allan variance assumes evenly spaced samples), jitter of the intervals, time that does not increase;
* **saturation**: runs of three or more equal samples at a channel's extreme value when that value is
  far outside the noise, or at a declared output range (``ranges``);
* **knocks**: short bursts whose peak exceeds both twelve robust standard deviations of the channel
  and three times the 99th percentile of the peaks of its half-second blocks (recurrent disturbances,
  such as a parked vehicle rocking, set that percentile and are not knocks);
* **spikes**: isolated samples more than 12 robust standard deviations (and three block-peak 99th
  percentiles) from the local level whose neighbours are within 3; a **contaminated record** when 1 %
  or more of the samples are isolated beyond 5.5 (then every sample beyond 4 is left out);
* **steps in the mean**: the difference of the means of neighbouring windows (1.6 % and 3 % of the
  stretch) more than 8 standard deviations of the same difference elsewhere in the record from its
  median, and persisting beyond the windows;
* **dead or stuck channels**: a constant channel, or a run of equal values longer than 200 samples,
  2 s and ten times the channel's 99.9th-percentile run;
* **plausibility of the unit and the kind** (a record at rest): a gyro sees about the Earth rate,
  15.04 deg/h, plus its bias, so a gyro triad's mean rate is at least a quarter of it, its noise
  (from the Allan variance at 1 s) an angle random walk between 1e-5 and 6 deg/sqrt(h), and no mean
  rate passes 50 deg/s; an accelerometer triad's mean specific force has a norm of about 1 g. A
  declared unit that fails while another passes gives "looks like deg/s, not rad/s"; three "gyro"
  channels whose means have a norm within 3 % of 1 g (or 9.81 m/s^2 ...) "look like an accelerometer
  triad".

The level a sample is compared with is the running median (41 half-second blocks) of block medians,
robust to the bursts it looks for; the robust standard deviation is 1.4826 times the median absolute
deviation from it (or, for coarsely quantised outputs, the trimmed standard deviation).

Everything here is numpy and works one channel at a time (:func:`check_columns`, used by
``fogbook analyse`` on long records read column by column).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from .units import EARTH_RATE, G0, UNITS, canonical_unit
from .validate import check_choice, check_int, check_positive

__all__ = ["Finding", "Channel", "RecordCheck", "RecordError", "check_record", "check_columns", "stretches",
           "record_channels", "declared_fs", "SEVERITIES", "GYRO_UNIT_CHOICES", "ACCEL_UNIT_CHOICES"]

#: severities, mildest first
SEVERITIES = ("note", "warning", "error")
#: units a gyro or accelerometer channel may be declared in (fogbook.units spelling)
GYRO_UNIT_CHOICES = ("rad/s", "deg/s", "deg/h")
ACCEL_UNIT_CHOICES = ("m/s^2", "g", "mg", "ug")
_KINDS = ("gyro", "accel", "other")

# thresholds (see the module docstring)
_BLOCK_S = 0.5            # block length of the running level and of the knock peaks (s)
_LEVEL_BLOCKS = 41        # running-median window of the level, in blocks
_KNOCK_SIGMA = 12.0       # a knock's peak: at least this many robust sigma ...
_KNOCK_P99 = 10.0         # ... and this many times the 99th percentile of the block peaks
_OUTLIER_SIGMA = 5.5      # an isolated outlier: beyond this many robust sigma ...
_SPIKE_NEIGHBOUR = 3.0    # ... with both neighbours within this many
_OUTLIER_FRACTION = 0.01  # so many isolated outliers make a contaminated record ...
_CONTAMINATION_SIGMA = 4.0  # ... whose samples beyond this many robust sigma are all left out
_SPIKE_P99 = 3.0          # a lone spike: beyond 12 robust sigma and this many block-peak 99th percentiles
_STEP_SIGMA = 8.0         # a step: beyond this many standard deviations of the rest of the record's differences
_STEP_BLOCKS = 512
_STEP_WINDOWS = (8, 16)   # windows (in blocks of the 512) whose means are compared
_GAP_FACTOR = 1.5         # an interval longer than this many median intervals is a gap
_FS_TOLERANCE = 0.005     # relative disagreement of declared and time-stamp sampling rates
_JITTER = 0.01            # robust spread of the intervals, relative, above which it is noted
_ARW_RANGE = (1e-5, 6.0)  # deg/sqrt(h): angle random walk of any gyro at rest
_MAX_GYRO_DEG_S = 50.0    # largest plausible mean rate (Earth rate plus bias) of a gyro at rest
_MAX_ACCEL_G = 2.0        # largest plausible mean of one accelerometer at rest (g)
_TRIAD_G = (0.85, 1.15)   # norm of an accelerometer triad at rest (g)
_ACCEL_MATCH = 0.03       # a "gyro" triad whose norm is within 3 % of 1 g in some unit looks like accelerometers


class RecordError(ValueError):
    """Raised by the noise report with ``strict=True`` when :func:`check_record` found a problem."""


@dataclass(frozen=True)
class Finding:
    """One thing :func:`check_record` found.

    ``kind``: "time", "gap", "fs", "jitter", "saturation", "knock", "spike", "outliers", "step", "dead",
    "stuck", "unit" or "kind"; ``channel`` the channel's name (several, comma-separated, for a triad;
    None for the whole record); ``start``, ``stop`` the sample range [start, stop) it covers;
    ``severity`` "note", "warning" or "error"; ``message`` what was found; ``effect`` what it does to
    the Allan curve; ``action`` what the noise report does about it.

    Attributes
    ----------
    kind : str
        What was found, one of the kinds above.
    channel : str or None
        The channel's name, several comma-separated for a triad, None for the whole record.
    start, stop : int
        The sample range [start, stop) the finding covers.
    severity : str
        "note", "warning" or "error".
    message : str
        What was found, in words with the values.
    effect : str
        What it does to the Allan curve ("" when nothing to say).
    action : str
        What the noise report does about it ("" when nothing).
    """

    kind: str
    channel: str | None
    start: int
    stop: int
    severity: str
    message: str
    effect: str = ""
    action: str = ""

    def concerns(self, channel: str) -> bool:
        """True when this finding is about ``channel`` (or the whole record).

        Parameters
        ----------
        channel : str
            A channel name as in :attr:`channels` ("gyro x", a CSV column name ...).

        Returns
        -------
        bool
            Whether ``channel`` is one of this finding's channels, or the finding is about the whole record.
        """
        return self.channel is None or channel in self.channel.split(",")

    def line(self) -> str:
        """One line: severity, kind, channel, sample range, message, effect and action.

        Returns
        -------
        str
            ``[severity] kind (channel, samples start-stop): message -- effect -- report: action``.
        """
        where = "record" if self.channel is None else self.channel
        text = f"[{self.severity}] {self.kind} ({where}, samples {self.start}-{self.stop}): {self.message}"
        if self.effect:
            text += f" -- {self.effect}"
        if self.action:
            text += f" -- report: {self.action}"
        return text

    def to_dict(self) -> dict:
        """The finding as a JSON-ready dict.

        Returns
        -------
        dict
            The eight fields by name, ``start`` and ``stop`` as Python ints.
        """
        return {"kind": self.kind, "channel": self.channel, "start": int(self.start), "stop": int(self.stop),
                "severity": self.severity, "message": self.message, "effect": self.effect, "action": self.action}


@dataclass(frozen=True)
class Channel:
    """A channel to check: its ``name``, ``kind`` ("gyro", "accel", "other"), the SI ``unit`` of its
    values ("rad/s", "m/s^2" or None) and the unit it was ``declared`` in ("deg/s", "g" ...; None when
    the values were given in SI or without a unit).

    Attributes
    ----------
    name : str
        The channel's name ("gyro x", a CSV column name ...).
    kind : str
        "gyro", "accel" or "other"; default "other".
    unit : str or None
        SI unit of the values ("rad/s", "m/s^2") or None (unknown).
    declared : str or None
        Unit the values were declared in ("deg/s", "g" ...) or None (SI or no unit).
    """

    name: str
    kind: str = "other"
    unit: str | None = None
    declared: str | None = None


@dataclass(frozen=True)
class RecordCheck:
    """What :func:`check_record` found, and what the analysis should leave out.

    Iterating (or indexing) gives the :class:`Finding` s. ``fs`` is the sampling rate to analyse at
    (the time stamps' when they disagree with the declared ``fs_declared``); ``n`` the number of
    samples; ``breaks`` the sample indices where a new stretch begins for every channel (gaps, time
    that goes back); :meth:`valid` and :meth:`breaks_for` give one channel's usable samples and its
    breaks (with its own steps); :meth:`for_channel` its findings.

    Attributes
    ----------
    findings : tuple of Finding
        Everything found, record-wide findings first, then by severity and start sample.
    n : int
        Number of samples of the record.
    fs : float
        Sampling rate to analyse at (Hz).
    fs_declared : float or None
        The declared sampling rate (Hz), None when the record declared none.
    channels : tuple of str
        The names of the checked channels.
    breaks : tuple of int
        Sample indices where a new stretch begins for every channel; default none.
    excluded : mapping of str to (numpy.ndarray, numpy.ndarray)
        Per channel, the starts and stops of the sample ranges to leave out; default empty.
    channel_breaks : mapping of str to tuple of int
        Per channel, its own breaks (at its steps); default empty.
    skip : tuple of str
        Channels not to analyse at all (dead channels); default none.
    """

    findings: tuple[Finding, ...]
    n: int
    fs: float
    fs_declared: float | None
    channels: tuple[str, ...]
    breaks: tuple[int, ...] = ()
    excluded: Mapping[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    channel_breaks: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    skip: tuple[str, ...] = ()

    def __iter__(self):
        return iter(self.findings)

    def __len__(self) -> int:
        return len(self.findings)

    def __getitem__(self, i: int) -> Finding:
        return self.findings[i]

    @property
    def problems(self) -> tuple[Finding, ...]:
        """The findings of severity "warning" or "error"."""
        return tuple(f for f in self.findings if f.severity != "note")

    def of_kind(self, kind: str) -> tuple[Finding, ...]:
        """The findings of one ``kind`` ("knock", "gap" ...).

        Parameters
        ----------
        kind : str
            A :class:`Finding` kind.

        Returns
        -------
        tuple of Finding
            The findings of that kind, in order (empty when none or the kind is unknown).
        """
        return tuple(f for f in self.findings if f.kind == kind)

    def for_channel(self, channel: str) -> tuple[Finding, ...]:
        """The findings about ``channel`` and about the whole record.

        Parameters
        ----------
        channel : str
            A channel name as in :attr:`channels` ("gyro x", a CSV column name ...).

        Returns
        -------
        tuple of Finding
            The findings that :meth:`Finding.concerns` the channel, in order.
        """
        return tuple(f for f in self.findings if f.concerns(channel))

    def valid(self, channel: str) -> np.ndarray | None:
        """(n,) bool: the samples of ``channel`` to use; None when every sample is.

        Parameters
        ----------
        channel : str
            A channel name as in :attr:`channels` ("gyro x", a CSV column name ...).

        Returns
        -------
        numpy.ndarray or None
            Bool mask of shape (n,), False on the samples left out; None when nothing is left out (also for an
            unknown channel).
        """
        starts, stops = self.excluded.get(channel, (np.empty(0, np.int64), np.empty(0, np.int64)))
        if not len(starts):
            return None
        mark = np.zeros(self.n + 1, dtype=np.int32)
        np.add.at(mark, starts, 1)
        np.add.at(mark, stops, -1)
        return np.cumsum(mark[:-1]) == 0

    def breaks_for(self, channel: str) -> tuple[int, ...]:
        """Sample indices where a new stretch of ``channel`` begins (the record's and the channel's own).

        Parameters
        ----------
        channel : str
            A channel name as in :attr:`channels` ("gyro x", a CSV column name ...).

        Returns
        -------
        tuple of int
            The sorted union of :attr:`breaks` and the channel's own breaks.
        """
        return tuple(sorted(set(self.breaks) | set(self.channel_breaks.get(channel, ()))))

    def n_excluded(self, channel: str) -> int:
        """Number of samples of ``channel`` left out.

        Parameters
        ----------
        channel : str
            A channel name as in :attr:`channels` ("gyro x", a CSV column name ...).

        Returns
        -------
        int
            n minus the number of valid samples (0 when none is left out).
        """
        v = self.valid(channel)
        return 0 if v is None else int(self.n - np.count_nonzero(v))

    def summary(self) -> str:
        """The findings, one per line (or that there are none).

        Returns
        -------
        str
            A head line (samples, fs, declared fs when it differs, channels) and one indented
            :meth:`Finding.line` per finding, or "nothing found".
        """
        head = (f"record check: {self.n} samples at {self.fs:g} Hz"
                + (f" (declared {self.fs_declared:g} Hz)" if self.fs_declared and
                   abs(self.fs_declared / self.fs - 1) > _FS_TOLERANCE else "")
                + f", channels {', '.join(self.channels)}: ")
        if not self.findings:
            return head + "nothing found"
        return head + f"{len(self.findings)} finding(s)\n" + "\n".join("  " + f.line() for f in self.findings)

    def to_dict(self) -> dict:
        """The check as a JSON-ready dict.

        Returns
        -------
        dict
            ``n_samples``, ``fs_hz``, ``fs_declared_hz``, ``channels``, ``breaks`` and ``findings`` (each
            :meth:`Finding.to_dict`); the per-channel exclusions are not included.
        """
        return {"n_samples": self.n, "fs_hz": self.fs, "fs_declared_hz": self.fs_declared,
                "channels": list(self.channels), "breaks": [int(b) for b in self.breaks],
                "findings": [f.to_dict() for f in self.findings]}


# ----------------------------------------------------------------------------- helpers
def stretches(n: int, valid=None, breaks: Sequence[int] = ()) -> list[tuple[int, int]]:
    """The stretches [start, stop) of a record of ``n`` samples between ``breaks``, each trimmed to its
    first and last valid sample (``valid`` None: all valid); stretches of fewer than 3 samples are dropped.

    Parameters
    ----------
    n : int
        Number of samples, >= 1.
    valid : array_like of bool, optional
        Shape (n,), True on the samples to use; None (default) means all.
    breaks : sequence of int, optional
        Sample indices where a new stretch begins; indices outside 1 .. n-1 are ignored. Default none.

    Returns
    -------
    list of (int, int)
        The [start, stop) ranges, in order, each at least 3 samples long.

    Raises
    ------
    ValueError
        If ``valid`` does not have shape (n,), or ``n`` < 1.
    TypeError
        If ``n`` is not an integer.
    """
    n = check_int(n, "n", minimum=1)
    v = None if valid is None else np.asarray(valid, dtype=bool)
    if v is not None and v.shape != (n,):
        raise ValueError(f"valid must be a bool array of shape ({n},), got shape {v.shape}")
    cuts = sorted({int(b) for b in breaks if 0 < int(b) < n})
    out = []
    for a, c in zip([0] + cuts, cuts + [n]):
        if v is not None:
            idx = np.flatnonzero(v[a:c])
            if idx.size == 0:
                continue
            a, c = a + int(idx[0]), a + int(idx[-1]) + 1
        if c - a >= 3:
            out.append((a, c))
    return out


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and stops of the runs of True in a bool array."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.view(np.int8), [0]))))
    return edges[::2], edges[1::2]


def _merge(starts, stops, n: int, gap: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Union of ranges [start, stop) clipped to [0, n], ranges closer than ``gap`` joined."""
    starts = np.clip(np.asarray(starts, dtype=np.int64), 0, n)
    stops = np.clip(np.asarray(stops, dtype=np.int64), 0, n)
    if starts.size == 0:
        return starts, stops
    order = np.argsort(starts, kind="stable")
    starts, stops = starts[order], stops[order]
    reach = np.maximum.accumulate(stops)
    new = np.concatenate(([True], starts[1:] > reach[:-1] + gap))
    idx = np.flatnonzero(new)
    return starts[idx], np.maximum.reduceat(stops, idx)


def _block_reduce(x: np.ndarray, length: int, how) -> np.ndarray:
    """``how`` (np.median, np.max ...) of consecutive blocks of ``length`` samples (the last one partial)."""
    nb = x.size // length
    out = how(x[: nb * length].reshape(nb, length), axis=1) if nb else np.empty(0)
    if x.size > nb * length:
        out = np.append(out, how(x[nb * length:]))
    return out


def _level(x: np.ndarray, block: int) -> np.ndarray:
    """Running level of ``x``: block medians, then their running median over 41 blocks; (n_blocks,)."""
    med = _block_reduce(x, block, np.median)
    w = min(_LEVEL_BLOCKS, med.size if med.size % 2 else med.size - 1)
    if w < 3:
        return np.full(med.size, np.median(med))
    h = w // 2
    padded = np.concatenate((np.full(h, np.median(med[:w])), med, np.full(h, np.median(med[-w:]))))
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, w), axis=1)


def _residual(x: np.ndarray, level_blocks: np.ndarray, block: int) -> np.ndarray:
    """x minus the level of its block."""
    return x - np.repeat(level_blocks, block)[: x.size]


def _quantum(x: np.ndarray) -> float:
    """Smallest step between distinct values of a subsample (0 for a continuous-looking channel)."""
    sub = x[:: max(1, x.size // 100_000)]
    u = np.unique(sub)
    if u.size < 2 or u.size > 0.5 * sub.size:
        return 0.0
    return float(np.min(np.diff(u)))


def _robust_sigma(r: np.ndarray, quantum: float) -> float:
    """1.4826 x the median absolute deviation of ``r`` (a subsample); for a coarsely quantised channel
    (MAD below two quanta) the standard deviation of its central 99.8 %."""
    sub = r[:: max(1, r.size // 200_000)]
    med = float(np.median(sub))
    mad = 1.4826 * float(np.median(np.abs(sub - med)))
    if mad >= 2.0 * quantum and mad > 0:
        return mad
    lo, hi = np.percentile(sub, [0.1, 99.9])
    core = sub[(sub >= lo) & (sub <= hi)]
    return max(float(np.std(core)) if core.size > 1 else 0.0, mad, quantum / math.sqrt(12.0))


def _seconds(i: int, t0: float, fs: float, t: np.ndarray | None) -> float:
    if t is not None and 0 <= i < t.size:
        return float(t[i])
    return t0 + i / fs


def _when(a: int, b: int, fs: float, t: np.ndarray | None, t0: float = 0.0) -> str:
    return f"t = {_seconds(a, t0, fs, t):.4g}-{_seconds(max(b - 1, a), t0, fs, t):.4g} s"


def _at(i: int, fs: float, t: np.ndarray | None, t0: float = 0.0) -> str:
    return f"t = {_seconds(i, t0, fs, t):.6g} s"


def _fmt(v: float) -> str:
    return f"{v:.4g}"


# ----------------------------------------------------------------------------- time stamps
def _check_time(t: np.ndarray, fs_declared: float | None):
    """Findings, breaks, the sampling rate and the time in seconds from a time column."""
    t = np.asarray(t, dtype=float)
    n = t.size
    findings, breaks = [], []
    if n < 3:
        raise ValueError(f"t: needs at least 3 time stamps, got {n}")
    dt = np.diff(t)
    pos = dt[dt > 0]
    if pos.size == 0:
        raise ValueError("t: the time stamps never increase")
    med = float(np.median(pos))
    scale, unit_note = 1.0, ""
    if fs_declared:
        for factor, name in ((1e-3, "milliseconds"), (1e-6, "microseconds"), (1e-9, "nanoseconds")):
            if abs(fs_declared * med * factor - 1.0) < 0.02:
                scale, unit_note = factor, name
                break
    if unit_note:
        t, dt, med = t * scale, dt * scale, med * scale
        findings.append(Finding("time", None, 0, n, "note",
                                f"the time stamps are in {unit_note} (their median interval is {med / scale:g}, "
                                f"fs = {fs_declared:g} Hz)", "none", "read as seconds x " + f"{scale:g}"))
    back = np.flatnonzero(dt <= 0)
    if back.size:
        first = int(back[0])
        findings.append(Finding(
            "time", None, first, first + 2, "error",
            f"the time stamps do not increase at {back.size} place(s), first at sample {first + 1} "
            f"(t = {t[first]:.6g} then {t[first + 1]:.6g} s): repeated or out-of-order rows, or a logger restart",
            "a cluster pair across it mixes samples of different times",
            "a new stretch begins after each (no cluster pair straddles it)"))
        breaks.extend(int(i) + 1 for i in back)
    gap = np.flatnonzero(dt > _GAP_FACTOR * med)
    normal = (dt > 0) & (dt <= _GAP_FACTOR * med)
    mean_dt = float(np.mean(dt[normal])) if np.any(normal) else med
    for i in gap[:20]:
        missing = int(round(dt[i] / mean_dt)) - 1
        findings.append(Finding(
            "gap", None, int(i), int(i) + 2, "warning",
            f"{dt[i] - mean_dt:.4g} s of samples missing between t = {t[i]:.6g} and {t[i + 1]:.6g} s "
            f"(about {missing} samples, between samples {i} and {i + 1})",
            "the Allan variance assumes evenly spaced samples: clusters across the gap join two stretches of "
            "the record as if they were adjacent",
            "a new stretch begins after it: no cluster pair straddles the gap, the stretches' sums are pooled"))
    if gap.size > 20:
        findings.append(Finding("gap", None, int(gap[20]), int(gap[-1]) + 2, "warning",
                                f"{gap.size - 20} more gaps in the time stamps", "as above", "as above"))
    breaks.extend(int(i) + 1 for i in gap)
    fs_t = 1.0 / mean_dt
    fs = fs_t
    if fs_declared is not None and abs(fs_declared / fs_t - 1.0) > _FS_TOLERANCE:
        ratio = fs_t / fs_declared
        findings.append(Finding(
            "fs", None, 0, n, "error",
            f"the time stamps give fs = {fs_t:.6g} Hz (mean interval {mean_dt:.6g} s), but fs = {fs_declared:g} Hz "
            f"was declared ({ratio:.3g} x)",
            f"at the declared rate every tau would be {ratio:.3g} x too long, N {math.sqrt(ratio):.3g} x too "
            f"small and K {1 / math.sqrt(ratio):.3g} x too large",
            f"analysed at the time stamps' {fs_t:.6g} Hz"))
    elif fs_declared is not None:
        fs = fs_declared
    spread = 1.4826 * float(np.median(np.abs(dt[normal] - np.median(dt[normal])))) if np.any(normal) else 0.0
    if spread > _JITTER * mean_dt:
        findings.append(Finding(
            "jitter", None, 0, n, "note",
            f"the sampling intervals scatter by {100 * spread / mean_dt:.2g} % (robust standard deviation "
            f"{spread:.3g} s of {mean_dt:.3g} s)",
            "harmless when the samples are evenly spaced and only the logger's time stamps jitter; if the "
            "sampling itself is uneven, the shortest taus are smeared", "none"))
    return findings, sorted(set(breaks)), fs, t


# ----------------------------------------------------------------------------- one channel
@dataclass
class _Stats:
    mean: float = math.nan     # in the channel's SI unit, over the valid samples
    arw: float = math.nan      # sigma_A(1 s) * sqrt(1 s) in SI unit * sqrt(s) (white-noise density)
    sd_mean: float = math.nan  # standard error of the mean (from sigma_A at a tenth of the record)
    dead: bool = False


def _extend(mask_big: np.ndarray, a: int, b: int, limit: int) -> tuple[int, int]:
    """Grow [a, b) while the samples just outside are in ``mask_big`` (at most ``limit`` each way)."""
    lo = a
    while lo > 0 and a - lo < limit and mask_big[lo - 1]:
        lo -= 1
    hi = b
    n = mask_big.size
    while hi < n and hi - b < limit and mask_big[hi]:
        hi += 1
    return lo, hi


def _check_channel(x: np.ndarray, ch: Channel, fs: float, breaks: Sequence[int], t: np.ndarray | None,
                   value_range: tuple[float, float] | None, unit_scale: float):
    """Findings, excluded ranges, own breaks and statistics of one channel (values in its SI unit)."""
    n = x.size
    name = ch.name
    findings = []
    ex_a, ex_b = [], []
    stats = _Stats()
    shown = ch.declared or ch.unit or ""

    def show(v):  # a value in the declared unit, for messages
        return f"{v / unit_scale:.4g}{' ' + shown if shown else ''}"

    if not np.all(np.isfinite(x)):
        bad = np.flatnonzero(~np.isfinite(x))
        findings.append(Finding("dead", name, int(bad[0]), int(bad[-1]) + 1, "error",
                                f"{bad.size} NaN or inf values", "every Allan variance they touch is NaN",
                                "left out"))
        ex_a.extend(bad.tolist())
        ex_b.extend((bad + 1).tolist())
        x = np.where(np.isfinite(x), x, 0.0)
    lo_v, hi_v = float(np.min(x)), float(np.max(x))
    if lo_v == hi_v:
        stats.dead = True
        findings.append(Finding("dead", name, 0, n, "error", f"the channel is constant ({show(lo_v)} throughout)",
                                "its Allan variance is zero at every tau: nothing to fit",
                                "not analysed"))
        return findings, (np.array([0]), np.array([n])), (), stats
    block = max(1, int(round(_BLOCK_S * fs)))
    level_b = _level(x, block)
    r = _residual(x, level_b, block)
    q = _quantum(x)
    sigma = _robust_sigma(r, q)
    absr = np.abs(r)
    # knocks: blocks whose peak stands far above the record's usual peaks
    peaks = _block_reduce(absr, block, np.max)
    p99 = float(np.percentile(peaks, 99.0)) if peaks.size >= 10 else float(np.max(peaks))
    thr_knock = max(_KNOCK_SIGMA * sigma, _KNOCK_P99 * p99)
    hot = np.flatnonzero(peaks > thr_knock)
    knock_a, knock_b = [], []
    if hot.size:
        big = absr > max(p99, 5.0 * sigma)
        limit = max(int(round(5.0 * fs)), 5 * block)
        ka, kb = _merge(hot * block, np.minimum((hot + 1) * block, n), n, gap=int(round(2.0 * fs)))
        for a, b in zip(ka, kb):
            idx = np.flatnonzero(absr[a:b] > thr_knock)
            a2, b2 = (a + int(idx[0]), a + int(idx[-1]) + 1) if idx.size else (a, b)
            a2, b2 = _extend(big, a2, b2, limit)
            pad = max(int(round(1.0 * fs)), 2, (b2 - a2) // 2)
            knock_a.append(max(a2 - pad, 0))
            knock_b.append(min(b2 + pad, n))
        knock_a, knock_b = _merge(knock_a, knock_b, n)
        for a, b in zip(knock_a, knock_b):
            seg = r[a:b]
            k = int(np.argmax(np.abs(seg)))
            findings.append(Finding(
                "knock", name, int(a), int(b), "warning",
                f"a burst of {b - a} samples ({_when(a, b, fs, t)}) peaking at {show(seg[k])} from the local "
                f"level, {abs(seg[k]) / sigma:.0f} x the channel's robust standard deviation ({show(sigma)})",
                "a short burst adds about (its integral)^2 / (tau T) to the Allan variance: a slope of -1/2, read "
                "as angle random walk, far above the sensor's", "left out of the Allan sums and the bias stabilities"))
        ex_a.extend(knock_a.tolist())
        ex_b.extend(knock_b.tolist())
    # saturation: equal samples at an extreme far from the noise, or at the declared range
    for value in (hi_v, lo_v):
        eq = x == value
        sa, sb = _runs(eq)
        keep = (sb - sa) >= 3
        if not np.any(keep):
            continue
        at_range = value_range is not None and (value >= value_range[1] or value <= value_range[0])
        far = abs(value - float(np.median(level_b))) > max(p99, 6.0 * sigma) + 0.0
        if not (at_range or far):
            continue
        sa, sb = sa[keep], sb[keep]
        pad = max(int(round(1.0 * fs)), 2)
        for a, b in list(zip(sa, sb))[:10]:
            findings.append(Finding(
                "saturation", name, int(a), int(b), "warning",
                f"{b - a} equal samples at {show(value)} ({_when(a, b, fs, t)}): a flat-topped run at the channel's "
                + ("declared output range" if at_range else "extreme value") + " (the sensor or logger saturated)",
                "the true rate is lost there: the clipped stretch is not noise and biases every cluster it falls in",
                "left out (with the knock around it)"))
        if sa.size > 10:
            findings.append(Finding("saturation", name, int(sa[10]), int(sb[-1]), "warning",
                                    f"{sa.size - 10} more flat-topped runs at {show(value)}", "as above", "left out"))
        ex_a.extend((sa - pad).tolist())
        ex_b.extend((sb + pad).tolist())
    if value_range is not None:
        at = (x >= value_range[1]) | (x <= value_range[0])
        if np.any(at) and not any(f.kind == "saturation" for f in findings):
            sa, sb = _runs(at)
            findings.append(Finding("saturation", name, int(sa[0]), int(sb[-1]), "warning",
                                    f"{int(at.sum())} samples at the declared range {value_range}",
                                    "clipped values are not noise", "left out"))
            ex_a.extend(sa.tolist())
            ex_b.extend(sb.tolist())
    # isolated outliers, outside the knocks: many (a contaminated record) or a few large spikes
    inside = np.zeros(n, dtype=bool)
    for a, b in zip(*_merge(ex_a, ex_b, n)):
        inside[a:b] = True
    big = (absr > _OUTLIER_SIGMA * sigma) & ~inside
    if np.any(big):
        quiet = absr < _SPIKE_NEIGHBOUR * sigma
        prev_ok = np.concatenate(([True], quiet[:-1]))
        next_ok = np.concatenate((quiet[1:], [True]))
        prev2 = np.concatenate(([True, True], quiet[:-2]))
        next2 = np.concatenate((quiet[2:], [True, True]))
        single = big & prev_ok & next_ok
        pair = big & ((prev_ok & np.concatenate((big[1:], [False])) & next2)
                      | (next_ok & np.concatenate(([False], big[:-1])) & prev2))
        isolated = np.flatnonzero(single | pair)
        frac = isolated.size / n
        if frac >= _OUTLIER_FRACTION:
            spikes = np.flatnonzero((absr > _CONTAMINATION_SIGMA * sigma) & ~inside)
            findings.append(Finding(
                "outliers", name, int(isolated[0]), int(isolated[-1]) + 1, "warning",
                f"{isolated.size} isolated outliers ({100 * frac:.3g} % of the samples) beyond "
                f"{_OUTLIER_SIGMA:g} robust standard deviations ({show(_OUTLIER_SIGMA * sigma)}) from the local "
                f"level, scattered over {_when(int(isolated[0]), int(isolated[-1]) + 1, fs, t)}: a contaminated record",
                "scattered outliers add white noise: N too large, and the bias-instability floor raised",
                f"the {spikes.size} samples beyond {_CONTAMINATION_SIGMA:g} robust standard deviations are each left "
                "out of the Allan sums (the clusters they fall in are averaged over their remaining samples, "
                "unbiased for white noise)"))
        else:
            spikes = isolated[absr[isolated] > max(_KNOCK_SIGMA * sigma, _SPIKE_P99 * p99)]
            for i in spikes[:10]:
                findings.append(Finding(
                    "spike", name, int(i), int(i) + 1, "warning",
                    f"an isolated sample {show(r[i])} from the local level ({abs(r[i]) / sigma:.0f} robust "
                    f"standard deviations) at {_at(int(i), fs, t)}",
                    "a spike adds white noise: it raises the Allan curve at short tau", "left out of the Allan sums"))
            if spikes.size > 10:
                findings.append(Finding("spike", name, int(spikes[10]), int(spikes[-1]) + 1, "warning",
                                        f"{spikes.size - 10} more spikes", "as above", "left out of the Allan sums"))
        ex_a.extend(spikes.tolist())
        ex_b.extend((spikes + 1).tolist())
    del big, absr
    # stuck runs of equal values
    change = np.flatnonzero(np.diff(x) != 0)
    rs = np.concatenate(([0], change + 1))
    re_ = np.concatenate((change + 1, [n]))
    lengths = re_ - rs
    p999 = float(np.percentile(lengths, 99.9)) if lengths.size >= 10 else 1.0
    stuck = np.flatnonzero(lengths >= max(200, 2.0 * fs, 10.0 * p999))
    for k in stuck[:10]:
        a, b = int(rs[k]), int(re_[k])
        findings.append(Finding(
            "stuck", name, a, b, "warning",
            f"{b - a} equal samples ({show(x[a])}, {_when(a, b, fs, t)}): the sensor or logger stopped updating",
            "a frozen output is no noise: it lowers the Allan curve at the taus it covers", "left out"))
        ex_a.append(a)
        ex_b.append(b)
    starts, stops = _merge(ex_a, ex_b, n)
    valid = np.ones(n, dtype=bool)
    for a, b in zip(starts, stops):
        valid[a:b] = False
    # steps in the mean, per stretch, on the valid samples
    own_breaks = []
    for a, b in stretches(n, valid, breaks):
        own_breaks += _steps(x, valid, a, b, fs, t, name, show, findings)
    # statistics for the plausibility checks
    if np.any(valid):
        stats.mean = float(np.mean(x[valid]))
        filled = np.where(valid, x, np.repeat(level_b, block)[:n])
        m1 = max(1, int(round(fs)))
        k1 = n // m1
        if k1 >= 8:
            y = filled[: k1 * m1].reshape(k1, m1).mean(axis=1)
            d2 = np.diff(y) ** 2
            avar1 = float(np.median(d2)) / (2.0 * 0.4549)
            stats.arw = math.sqrt(avar1 * m1 / fs)
        k10 = 10
        m10 = n // k10
        if m10 >= 1:
            y = filled[: k10 * m10].reshape(k10, m10).mean(axis=1)
            stats.sd_mean = math.sqrt(0.5 * float(np.mean(np.diff(y) ** 2)))
    return findings, (starts, stops), tuple(own_breaks), stats


def _window_differences(means: np.ndarray, K: int) -> np.ndarray:
    """D[k] = mean(means[k:k+K]) - mean(means[k-K:k]) for k = 0 .. nb (NaN where a window lacks data)."""
    nb = means.size
    c = np.concatenate(([0.0], np.cumsum(np.nan_to_num(means))))
    cn = np.concatenate(([0], np.cumsum(np.isfinite(means))))
    D = np.full(nb + 1, np.nan)
    k = np.arange(K, nb - K + 1)
    nl, nr = cn[k] - cn[k - K], cn[k + K] - cn[k]
    ok = (nl >= 0.5 * K) & (nr >= 0.5 * K)
    with np.errstate(invalid="ignore", divide="ignore"):
        D[k] = np.where(ok, (c[k + K] - c[k]) / nr - (c[k] - c[k - K]) / nl, np.nan)
    return D


def _steps(x, valid, a, b, fs, t, name, show, findings) -> list[int]:
    """Steps in the mean of x[a:b] (valid samples only): findings appended, break indices returned.

    Block means of 512 blocks; D_K, the difference of the means of K blocks after and before each block
    boundary (K = 8, 16: windows of 1.6 % and 3 % of the stretch). A step stands out from the rest of the record: |D_K - median| exceeds 8
    standard deviations of D_K computed away from it (outside +-2K blocks, so a record with many level
    changes -- a vehicle that settles now and then -- has none that stands out), and it persists: the
    means over 3K blocks beyond either window differ by at least half as much, in the same direction
    (a transient that comes back is not a step). Its sample is where the cumulative sum of the
    deviations from the mean of the surrounding 4K blocks peaks."""
    length = b - a
    nb = min(_STEP_BLOCKS, length // 4)
    if nb < 64:
        return []
    block = length // nb
    xs = x[a: a + nb * block].reshape(nb, block)
    vs = valid[a: a + nb * block].reshape(nb, block)
    cnt = vs.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(cnt >= 0.5 * block, np.where(vs, xs, 0.0).sum(axis=1) / cnt, np.nan)
    out = []
    found = np.zeros(nb + 1, dtype=bool)
    for _ in range(3):
        best = None
        for K in _STEP_WINDOWS:
            if nb < 16 * K:
                continue
            D = _window_differences(means, K)
            good = np.isfinite(D) & ~found
            if good.sum() < 32:
                continue
            med = float(np.median(D[good]))
            dev = np.where(good, np.abs(D - med), 0.0)
            j = int(np.argmax(dev))
            rest = good.copy()
            rest[max(j - 2 * K, 0): j + 2 * K + 1] = False
            if rest.sum() < 16:
                continue
            spread = float(np.std(D[rest] - med))
            if not spread > 0:
                continue
            z = dev[j] / spread
            if z <= _STEP_SIGMA:
                continue
            far = _window_differences(means, 3 * K) if nb >= 6 * K + 2 else D
            lo_w, hi_w = max(j - 4 * K, 0), min(j + 4 * K, nb)
            before = np.nanmean(means[lo_w: max(j - K, lo_w + 1)]) if j - K > lo_w else np.nan
            after = np.nanmean(means[min(j + K, hi_w - 1): hi_w]) if hi_w > j + K else np.nan
            shift = after - before
            del far
            if not (np.isfinite(shift) and shift * (D[j] - med) > 0 and abs(shift) >= 0.5 * abs(D[j] - med)):
                continue
            if best is None or z > best[0]:
                best = (z, j, K, float(D[j] - med))
        if best is None:
            break
        z, kb, K, size = best
        lo_b, hi_b = max(kb - 2 * K, 0), min(kb + 2 * K, nb)
        seg = slice(a + lo_b * block, a + hi_b * block)
        idx = np.flatnonzero(valid[seg])
        y = x[seg][idx] - np.mean(x[seg][idx])
        cs = np.cumsum(y)[:-1]
        m = np.arange(1, idx.size)
        stat = np.abs(cs) / np.sqrt(m * (idx.size - m) / idx.size)
        split = a + lo_b * block + int(idx[int(np.argmax(stat)) + 1])
        lo_s, hi_s = max(split - block, a), min(split + block, b)
        findings.append(Finding(
            "step", name, int(lo_s), int(hi_s), "warning",
            f"a step of {show(size)} in the mean at {_at(split, fs, t)} (sample {split}): {z:.0f} x the spread "
            f"of the differences of neighbouring {K * block / fs:.3g} s window means elsewhere in the record",
            "a step adds a rise at long tau that reads as rate random walk or rate ramp",
            "a new stretch begins at the step (no cluster pair straddles it; the stretches' sums are pooled)"))
        out.append(split)
        found[max(kb - 4 * K, 0): min(kb + 4 * K + 1, nb + 1)] = True
    return out


# ----------------------------------------------------------------------------- plausibility
def _alternatives(kind: str) -> tuple[str, ...]:
    return GYRO_UNIT_CHOICES if kind == "gyro" else ACCEL_UNIT_CHOICES


def _gyro_ok(mean_dh: np.ndarray, arw_dsh: np.ndarray, sd_dh: np.ndarray, triad: bool) -> bool:
    """Plausible for gyros at rest: ARW in range, means below 50 deg/s, a triad's norm >= Earth rate / 4."""
    if np.any(np.isfinite(arw_dsh) & ((arw_dsh < _ARW_RANGE[0]) | (arw_dsh > _ARW_RANGE[1]))):
        return False
    if np.any(np.abs(mean_dh) > _MAX_GYRO_DEG_S * 3600.0):
        return False
    if triad:
        earth = EARTH_RATE * 180.0 / math.pi * 3600.0
        norm = float(np.linalg.norm(mean_dh))
        sd = float(np.sqrt(np.nansum(sd_dh**2)))
        if norm + 3.0 * sd < earth / 4.0:
            return False
    return True


def _accel_ok(mean_g: np.ndarray, triad: bool) -> bool:
    if np.any(np.abs(mean_g) > _MAX_ACCEL_G):
        return False
    if triad:
        norm = float(np.linalg.norm(mean_g))
        if not _TRIAD_G[0] <= norm <= _TRIAD_G[1]:
            return False
    return True


def _describe(kind: str, raw_mean: np.ndarray, raw_arw: np.ndarray, unit: str, triad: bool) -> str:
    f = UNITS[unit]
    if kind == "gyro":
        mean_dh = raw_mean * f / UNITS["deg/h"]
        arw = raw_arw * f / UNITS["deg/sqrt(h)"]
        text = f"noise N ~ {', '.join(_fmt(v) for v in arw)} deg/sqrt(h)"
        if triad:
            text += f", |mean rate| {np.linalg.norm(mean_dh):.4g} deg/h"
        else:
            text += f", mean {', '.join(_fmt(v) for v in mean_dh)} deg/h"
        return text
    mean_g = raw_mean * f / G0
    if triad:
        return f"|mean| {np.linalg.norm(mean_g):.4g} g"
    return f"mean {', '.join(_fmt(v) for v in mean_g)} g"


def _plausibility(groups: list[list[tuple[Channel, _Stats]]], n: int) -> list[Finding]:
    """Unit and kind checks of each group (a triad or a single channel) against a sensor at rest."""
    findings = []
    earth = EARTH_RATE * 180.0 / math.pi * 3600.0
    for group in groups:
        chans = [c for c, _ in group]
        kind = chans[0].kind
        declared = chans[0].declared or chans[0].unit
        if kind not in ("gyro", "accel") or declared is None:
            continue
        triad = len(group) == 3
        si = UNITS[chans[0].unit]
        dec = UNITS[declared]
        raw_mean = np.array([s.mean for _, s in group]) * si / dec   # the numbers as written in the file
        raw_arw = np.array([s.arw for _, s in group]) * si / dec
        raw_sd = np.array([s.sd_mean for _, s in group]) * si / dec
        names = ",".join(c.name for c in chans)
        if not np.all(np.isfinite(raw_mean)):
            continue

        def ok(unit):
            f = UNITS[unit]
            if kind == "gyro":
                return _gyro_ok(raw_mean * f / UNITS["deg/h"], raw_arw * f / UNITS["deg/sqrt(h)"],
                                raw_sd * f / UNITS["deg/h"], triad)
            return _accel_ok(raw_mean * f / G0, triad)

        if kind == "gyro" and triad:
            norm = float(np.linalg.norm(raw_mean))
            for unit in ACCEL_UNIT_CHOICES:
                g_units = norm * UNITS[unit] / G0
                if abs(g_units - 1.0) < _ACCEL_MATCH and np.all(np.abs(raw_sd) < 0.05 * norm):
                    findings.append(Finding(
                        "kind", names, 0, n, "error",
                        f"declared gyros ({declared}), but the means of {names} have a norm of {norm:.4g}: "
                        f"{g_units:.4f} g if the values are {unit} -- they look like an accelerometer triad at rest "
                        f"in {unit}, not gyros", "the report would give accelerometer noise as rates of turn",
                        "analysed as declared; do not use these terms until the kind and unit are right"))
                    break
            else:
                unit = None
            if any(f.kind == "kind" and f.channel == names for f in findings):
                continue
        if ok(declared):
            continue
        good = [u for u in _alternatives(kind) if u != declared and ok(u)]
        what = _describe(kind, raw_mean, raw_arw, declared, triad)
        rest = "a gyro at rest sees the Earth rate (15.04 deg/h) plus its bias, with N between 1e-5 and 6 deg/sqrt(h)" \
            if kind == "gyro" else "an accelerometer triad at rest measures about 1 g"
        if good:
            alt = " or ".join(good)
            findings.append(Finding(
                "unit", names, 0, n, "error",
                f"{names} look like {alt}, not {declared}: read as {declared}, {what}; {rest}; read as {good[0]}, "
                f"{_describe(kind, raw_mean, raw_arw, good[0], triad)}",
                f"every term would be off by the factor between {declared} and {good[0]} "
                f"({UNITS[declared] / UNITS[good[0]]:.4g})",
                "analysed as declared; the terms are wrong if the unit is -- check it and read the file again"))
        else:
            if kind == "gyro" and triad and np.linalg.norm(raw_mean * dec / UNITS["deg/h"]) < earth / 4:
                msg = (f"{names}: read as {declared}, {what}, far below the Earth rate that gyros at rest see "
                       f"(15.04 deg/h): the bias and Earth rate removed by the logger, or not a record at rest?")
            else:
                msg = (f"{names}: read as {declared}, {what}, which no {kind} at rest gives ({rest}); no other "
                       f"{kind} unit makes it plausible: a moving record, or not a {kind}?")
            findings.append(Finding("unit", names, 0, n, "warning", msg,
                                    "the terms may describe motion rather than sensor noise", "analysed as declared"))
    return findings


def _groups(channels: Sequence[Channel], stats: Sequence[_Stats]) -> list[list[tuple[Channel, _Stats]]]:
    """Triads (three consecutive channels of one kind and unit) and single channels, dead ones left out."""
    out = []
    by_kind: dict[tuple, list] = {}
    for c, s in zip(channels, stats):
        if s.dead or c.kind not in ("gyro", "accel"):
            continue
        by_kind.setdefault((c.kind, c.declared or c.unit), []).append((c, s))
    for members in by_kind.values():
        if len(members) % 3 == 0:
            out += [members[i: i + 3] for i in range(0, len(members), 3)]
        else:
            out += [[m] for m in members]
    return out


# ----------------------------------------------------------------------------- entry points
def check_columns(channels: Sequence[Channel], column: Callable[[int], np.ndarray], n: int, fs: float | None, *,
                  t=None, ranges: Mapping[str, tuple[float, float]] | None = None) -> RecordCheck:
    """:func:`check_record` on channels read one at a time: ``column(i)`` returns channel i's (n,) values
    in its SI unit (``channels[i].unit``); ``t`` the (n,) time stamps (s, or ms/us/ns, recognised against
    ``fs``) or None; ``fs`` the declared sampling rate (None: from ``t``). Memory: one column and a few
    arrays of its length at a time.

    Parameters
    ----------
    channels : sequence of Channel
        The channels, in column order.
    column : callable
        ``column(i)`` returns channel i's values in its SI unit, shape (n,).
    n : int
        Number of samples, >= 3.
    fs : float or None
        Declared sampling rate (Hz), > 0; None takes it from ``t``.
    t : array_like, optional
        Time stamps, shape (n,) (one per sample) or (n + 1,) (interval ends), in s, ms, us or ns; default None.
    ranges : mapping of str to float or (float, float), optional
        Output range per channel name or kind, in the declared unit: a number (symmetric) or (low, high);
        samples at it are saturation. Default none.

    Returns
    -------
    RecordCheck
        The findings, the sampling rate to use, and per channel the samples to leave out and the breaks.

    Raises
    ------
    TypeError
        If a channel is not a :class:`Channel`, or ``n`` is not an integer.
    ValueError
        If a channel's kind is not "gyro", "accel" or "other", ``n`` < 3, ``fs`` is not > 0, ``t`` has neither n
        nor n + 1 values, both ``fs`` and ``t`` are None, or a column does not have shape (n,).
    """
    n = check_int(n, "n", minimum=3)
    channels = tuple(channels)
    for c in channels:
        if not isinstance(c, Channel):
            raise TypeError(f"channels must be Channel objects, got {type(c).__name__}")
        check_choice(c.kind, "kind", _KINDS)
    fs_declared = None if fs is None else check_positive(fs, "fs")
    findings, breaks = [], []
    t_s = None
    if t is not None:
        t = np.asarray(t, dtype=float)
        if t.shape not in ((n,), (n + 1,)):
            raise ValueError(f"t must have {n} time stamps (one per sample) or {n + 1} (interval ends), got {t.shape}")
        tf, breaks, fs_used, t_s = _check_time(t, fs_declared)
        findings += tf
        if t_s.size == n + 1:
            t_s = t_s[1:]
    elif fs_declared is None:
        raise ValueError("fs: give the sampling rate (Hz); the record has no time stamps to take it from")
    else:
        fs_used = fs_declared
    excluded, own, stats, skip = {}, {}, [], []
    ranges = dict(ranges or {})
    for i, c in enumerate(channels):
        x = np.asarray(column(i), dtype=float)
        if x.shape != (n,):
            raise ValueError(f"channel {c.name!r} has shape {x.shape}, expected ({n},)")
        scale = UNITS[c.declared] / UNITS[c.unit] if c.declared and c.unit else 1.0  # SI per declared unit
        rng_ = ranges.get(c.name, ranges.get(c.kind))
        if rng_ is not None:
            lo, hi = (-abs(float(rng_)), abs(float(rng_))) if np.ndim(rng_) == 0 else (float(rng_[0]), float(rng_[1]))
            rng_ = (lo * scale, hi * scale)
        f, ex, ob, st = _check_channel(x, c, fs_used, breaks, t_s, rng_, scale)
        del x
        findings += f
        excluded[c.name] = ex
        own[c.name] = ob
        stats.append(st)
        if st.dead:
            skip.append(c.name)
    findings += _plausibility(_groups(channels, stats), n)
    order = {"error": 0, "warning": 1, "note": 2}
    findings.sort(key=lambda f: (f.channel is not None, order[f.severity], f.start))
    return RecordCheck(findings=tuple(findings), n=n, fs=float(fs_used), fs_declared=fs_declared,
                       channels=tuple(c.name for c in channels), breaks=tuple(breaks), excluded=excluded,
                       channel_breaks=own, skip=tuple(skip))


def record_channels(record) -> tuple[list[Channel], list[Callable[[], np.ndarray]], float, np.ndarray | None]:
    """Channels of an IMU or rate record, a getter of each one's values (SI), its fs and time stamps.

    IMU records with increments (``fogbook.data.ImuRecord``, ``fogbook.sim.ImuData``) give "gyro x/y/z"
    (rad/s) and "accel x/y/z" (m/s^2); rate records (``fogbook.data.CsvRecord``) their columns with their
    kinds and units (a time column is not a channel). Raises ``TypeError`` for anything else and
    ``ValueError`` for a rate record without a unit.

    Parameters
    ----------
    record : object
        An IMU record (attributes ``dtheta``, ``dv``, ``dt``) or a rate record (``rates``, ``fs``, a unit).

    Returns
    -------
    channels : list of Channel
        The channels to check.
    getters : list of callable
        One per channel: called without arguments, returns its (n,) values in SI.
    fs : float
        The record's sampling rate (Hz).
    t : numpy.ndarray or None
        The record's time stamps, or None.

    Raises
    ------
    TypeError
        If ``record`` is neither an IMU record nor a rate record.
    ValueError
        If a rate record carries no unit for a non-time column.
    """
    t = getattr(record, "t", None)
    if all(hasattr(record, a) for a in ("dtheta", "dv", "dt")):
        rates, force = record.rates, record.specific_force
        chans = ([Channel(f"gyro {a}", "gyro", "rad/s") for a in "xyz"]
                 + [Channel(f"accel {a}", "accel", "m/s^2") for a in "xyz"])
        getters = ([lambda i=i: rates[:, i] for i in range(3)] + [lambda i=i: force[:, i] for i in range(3)])
        return chans, getters, float(record.fs), None if t is None else np.asarray(t, dtype=float)
    if hasattr(record, "rates") and hasattr(record, "fs"):
        data = np.asarray(record.rates)
        data = data[:, None] if data.ndim == 1 else data
        k = data.shape[1]
        names = tuple(getattr(record, "names", ())) or tuple(f"col{i}" for i in range(k))
        units = tuple(getattr(record, "units", ()) or ())
        unit = getattr(record, "unit", None)
        if not units:
            units = (unit,) * k
        kinds = tuple(getattr(record, "kinds", ()) or ())
        declared = tuple(getattr(record, "declared_units", ()) or ()) or (None,) * k
        chans, getters = [], []
        for i in range(k):
            kind = kinds[i] if kinds else _kind_of_si(units[i])
            if kind == "time":
                continue
            if units[i] is None:
                raise ValueError("the record carries no unit: read it with a unit (e.g. "
                                 "read_imu_csv(..., unit='deg/h'))")
            chans.append(Channel(names[i], kind if kind in _KINDS else "other", units[i], declared[i]))
            getters.append(lambda i=i: data[:, i])
        return chans, getters, float(record.fs), None if t is None else np.asarray(t, dtype=float)
    raise TypeError(f"record must be an IMU record (dtheta, dv, dt) or a rate record (rates, fs, unit), "
                    f"got {type(record).__name__}")


def declared_fs(record, fs: float, t) -> float | None:
    """The sampling rate a record was declared at: its ``fs_declared`` when set, else its ``fs`` -- unless
    it has time stamps and no declared rate (``read_imu_csv(..., fs=None)``: fs came from them).

    Parameters
    ----------
    record : object
        The record; its attribute ``fs_declared`` is read when it has one.
    fs : float
        The record's sampling rate (Hz).
    t : numpy.ndarray or None
        The record's time stamps, or None.

    Returns
    -------
    float or None
        The declared rate (Hz), or None when the rate came from the time stamps.
    """
    dec = getattr(record, "fs_declared", None)
    if dec is not None:
        return float(dec)
    return None if (t is not None and hasattr(record, "fs_declared")) else float(fs)


def _kind_of_si(unit: str | None) -> str:
    if unit in ("rad/s",) + GYRO_UNIT_CHOICES:
        return "gyro"
    if unit in ("m/s^2",) + ACCEL_UNIT_CHOICES:
        return "accel"
    return "other"


def check_record(record, *, fs: float | None = None, ranges: Mapping[str, object] | None = None,
                 units: Mapping[str, str] | None = None) -> RecordCheck:
    """Check a recorded IMU file before its noise analysis (Book §1.2.4; what is checked: module docstring).

    Parameters
    ----------
    record : object or mapping
        An IMU record (``read_psins_imu``, ``sim.Imu(...).measure``), a rate record (``read_imu_csv``, with
        its time column, kinds and units), or a mapping of channel name to (n,) values -- then ``fs`` and
        ``units`` are needed, and a key "t" is the time column.
    fs : float, optional
        Sampling rate (Hz) to check the time stamps against; default the record's.
    ranges : mapping, optional
        Output range per channel name or kind ("gyro", "accel"), in the declared unit: a number
        (symmetric) or (low, high); samples at it are saturation.
    units : mapping of str to str, optional
        For a mapping record only: channel name -> declared unit of its values, a gyro or accelerometer
        unit (e.g. ``{"gx": "deg/s", "ax": "g"}``); every channel needs one.

    Returns
    -------
    RecordCheck
        Iterable over the :class:`Finding` s (empty for a clean record), with the sampling rate to use and,
        per channel, the samples to leave out and the breaks (:meth:`RecordCheck.valid`,
        :meth:`RecordCheck.breaks_for`).

    Raises
    ------
    ValueError
        If the record has no gyro or accelerometer channel; for a mapping, if it has no channel besides "t",
        a channel has no unit in ``units`` or its unit is not a gyro or accelerometer unit; or a check of
        :func:`check_columns` fails (fs not > 0, wrong lengths, no fs and no time stamps).
    TypeError
        If ``record`` is not a record or a mapping.

    Examples
    --------
    >>> check = check_record(read_imu_csv("bench.csv", fs=100, units={"gyro": "deg/s", "accel": "g"}))
    >>> for f in check: print(f.line())           # doctest: +SKIP
    """
    if isinstance(record, Mapping):
        return _check_mapping(record, fs, ranges, units)
    chans, getters, fs_rec, t = record_channels(record)
    if not chans:
        raise ValueError("record has no gyro or accelerometer channel to check")
    fs_decl = fs if fs is not None else declared_fs(record, fs_rec, t)
    n = int(np.asarray(getters[0]()).shape[0])
    return check_columns(chans, lambda i: getters[i](), n, fs_decl, t=t, ranges=ranges)


def _check_mapping(record, fs, ranges, units) -> RecordCheck:
    units = dict(units or {})
    t = record.get("t")
    names = [k for k in record if k != "t"]
    if not names:
        raise ValueError("record: the mapping has no channels besides 't'")
    chans, cols = [], []
    for k in names:
        if k not in units:
            raise ValueError(f"units: no unit for channel {k!r}; give units={{{k!r}: 'deg/s', ...}}")
        u = canonical_unit(units[k], f"units[{k!r}]")
        kind = _kind_of_si(u)
        si = "rad/s" if kind == "gyro" else "m/s^2" if kind == "accel" else None
        if si is None:
            raise ValueError(f"units[{k!r}] must be a gyro {GYRO_UNIT_CHOICES} or accelerometer "
                             f"{ACCEL_UNIT_CHOICES} unit, got {units[k]!r}")
        chans.append(Channel(k, kind, si, u))
        cols.append(np.asarray(record[k], dtype=float) * UNITS[u])
    n = cols[0].shape[0]
    return check_columns(chans, lambda i: cols[i], n, fs, t=t, ranges=ranges)
