r"""Allan variance of gyro output and identification of its noise terms (Book §1.2).

The Allan variance of a rate signal Omega(t) at cluster time tau is (eq. 1-1)

.. math::

    \sigma^2(\tau) = \tfrac{1}{2} \langle (\bar\Omega_{k+1}(\tau) - \bar\Omega_k(\tau))^2 \rangle

where Omega_bar_k is the mean rate over the k-th cluster of length tau. With the
integrated angle x_j = sum_{i<j} Omega_i / fs (x_0 = 0) and tau = m / fs this is

    sigma^2(tau) = sum_j (x_{j+2m} - 2 x_{j+m} + x_j)^2 / (2 tau^2 n)

summed over every start j (overlapping estimator, n = N + 1 - 2m terms) or over
j = 0, m, 2m, ... (non-overlapping estimator), which is what :func:`allan_deviation`
computes with no Python loop over samples, no big temporaries and no
multi-threaded BLAS call in the hot loop (dot products go row by row, see
``_ROW``): for octave taus from cluster sums doubled level by level (in place, one
working copy of the record, for the overlapping estimator; halving arrays for the
non-overlapping one), otherwise from one cumulative sum with a cache-sized chunked
loop per tau.

Its link to the two-sided rate PSD S(f) is eq. 1-2,

.. math::

    \sigma^2(\tau) = 4 \int_0^\infty S(f) \frac{\sin^4(\pi f \tau)}{(\pi f \tau)^2} \, df,

which gives the closed forms of the seven FOG noise terms (§1.2.2) implemented
here (all in rate units, SI inside)::

    quantisation   3 Q^2 / tau^2                                  (eq. 1-12)
    angle RW       N^2 / tau                                      (eq. 1-4)
    bias instab.   (2 B^2/pi) [ln2 - sin^3 x (sin x + 4x cos x)/(2x^2)
                               + Ci(2x) - Ci(4x)],  x = pi f0 tau (eq. 1-6)
                   -> (2 ln2 / pi) B^2 = (0.664 B)^2 on its flat part
    rate RW        K^2 tau / 3                                    (eq. 1-8)
    rate ramp      R^2 tau^2 / 2                                  (eq. 1-10)
    Markov         (q Tc)^2/tau [1 - Tc/(2tau)(3 - 4e^{-tau/Tc} + e^{-2tau/Tc})]
                                                                  (eq. 1-14)
    sinusoid       A^2 sin^4(pi f tau) / (pi f tau)^2

Confidence of an estimate (§1.2.3): the book's relative error of sigma,
delta = 1/sqrt(2 (N/n - 1)) with n samples per cluster, and a chi-square interval
with the equivalent degrees of freedom of the overlapping estimator for the noise
type (the simple formulas of NIST SP 1065 Table 5, due to Howe, Allan & Barnes
1981 / Stein 1985), the type identified per tau as the frequency-stability programs do: by the lag-1
autocorrelation of the cluster means where at least 30 clusters remain (Riley &
Greenhall 2004; NIST SP 1065 §5.6), by the B1 bias function (ratio of the standard to
the Allan variance of the cluster means, Barnes 1969; NIST SP 1065 §5.5) where fewer do;
for the non-overlapping estimator the edf follows exactly from the correlation of
neighbouring differences (:func:`edf_nonoverlapping`).

Units travel with the result: ``allan_deviation(..., unit="deg/h")`` stores the unit of
the rate (a rate of turn such as "rad/s", "deg/h", or a specific force such as "m/s^2",
"ug"), and the fit reports gyro terms in gyro units and accelerometer terms in
accelerometer units (velocity random walk in m/s/sqrt(h) and ug/sqrt(Hz), bias
instability in ug ...). The factors come from :mod:`fogbook.units`.

:func:`fit_noise_terms` identifies Q, N, B, K, R (and optionally a Markov and a
sinusoid term) by a non-negative generalised least-squares fit of
sigma^2(tau) = sum_k C_k tau^k (§1.2.4) in log(avar), where the weights follow the exact
spread of a chi-square variance estimate and the correlation of neighbouring overlapping
estimates is whitened away; it chooses the terms and the tau range the data support,
reports the reduced chi-square and per-tau residuals, and warns (or with ``strict=True``
raises) when the model does not describe the curve. :func:`slope_readoff` is the classical
graphical method (N at tau = 1 s, K at 3 s, R at sqrt(2) s, Q at sqrt(3) s,
B = flat minimum / 0.664).

:func:`allan_variance_reference` is eq. 1-1 written out as the book states it (cluster
means, their differences), the readable twin of the fast estimator; :func:`bias_stability`
is the GJB 2426A bias stability (零偏稳定性) quoted by Chinese datasheets;
:func:`imu_noise_report` runs the whole analysis on every axis of an IMU record.
"""
from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.integrate import quad
from scipy.optimize import minimize, nnls
from scipy.special import digamma, gammaincinv, ndtri, polygamma, sici

from .recordcheck import RecordCheck, RecordError, check_columns, declared_fs, record_channels, stretches
from .units import UG_PER_H, UG_PER_SQRT_H, UNITS
from .validate import as_array, check_choice, check_in_range, check_int, check_nonnegative, check_positive

__all__ = [
    "AllanResult", "allan_deviation", "averaging_factors",
    "book_relative_error", "edf_overlapping", "edf_nonoverlapping", "noise_alpha_from_slope", "noise_alpha_lag1",
    "avar_quantization", "avar_arw", "avar_bias_instability", "avar_bias_instability_flat",
    "avar_rrw", "avar_ramp", "avar_markov", "avar_sinusoid", "avar_from_psd",
    "BIAS_INSTABILITY_FACTOR", "TermEstimate", "NoiseFit", "fit_noise_terms", "FitWarning", "FitError",
    "SlopeReadoff", "slope_readoff", "allan_variance_reference", "bias_function_b1", "noise_alpha_b1",
    "bias_stability", "GYRO_UNITS", "ACCEL_UNITS", "quantity_of_unit", "AxisNoise", "ImuNoiseReport",
    "imu_noise_report", "analyse_axis", "RecordError",
]

#: rate-of-turn units an Allan curve may carry (keys of fogbook.units.UNITS)
GYRO_UNITS = ("rad/s", "deg/s", "deg/h")
#: specific-force units an Allan curve may carry
ACCEL_UNITS = ("m/s^2", "g", "mg", "ug")

#: sigma_B(flat) / B = sqrt(2 ln 2 / pi) ~= 0.664 (flat part of eq. 1-6)
BIAS_INSTABILITY_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)

_CHUNK = 1 << 16  # elements per chunk: the slices and the buffer stay in L2 cache
#: elements per BLAS dot call. OpenBLAS splits a ddot over threads above 10000 elements, and a
#: threaded call between other numpy work stalls whenever the second core is busy (measured
#: 0.2 s -> 2 s for one 1e7-sample Allan curve); rows of 4096 keep each call single-threaded.
_ROW = 4096
_ALPHA_BY_NAME = {"quantization": 2, "arw": 0, "bias_instability": -1, "rrw": -2}


# ----------------------------------------------------------------------------- estimator
@dataclass(frozen=True)
class AllanResult:
    """Allan deviation of one record (Book §1.2.1, §1.2.3).

    Attributes
    ----------
    taus : (k,) cluster times tau = m / fs in s.
    adev, avar : Allan deviation (input rate unit) and variance.
    m : averaging factors (samples per cluster).
    n_clusters : whole clusters in the record, floor(N/m) (the "N/n" of the book).
    n_terms : number of second differences summed.
    edf : equivalent degrees of freedom of avar for the noise exponent ``alpha``.
    alpha : noise exponent used per tau (S_Omega ~ f^alpha: 2 quantisation,
        0 ARW, -1 bias instability, -2 RRW).
    ci_low, ci_high : chi-square confidence bounds on adev at ``confidence``.
    book_delta : the book's relative error of adev, 1/sqrt(2(N/m - 1)).
    fs, n_samples, overlapping, confidence : the inputs.
    unit : unit of the rate (and of adev), e.g. "rad/s", "deg/h", "m/s^2"; None when
        the caller did not say (the fit then needs ``rate_unit``).
    """

    taus: np.ndarray
    adev: np.ndarray
    avar: np.ndarray
    m: np.ndarray
    n_clusters: np.ndarray
    n_terms: np.ndarray
    edf: np.ndarray
    alpha: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    book_delta: np.ndarray
    fs: float
    n_samples: int
    overlapping: bool
    confidence: float
    unit: str | None = None

    @property
    def quantity(self) -> str | None:
        """"rate of turn" (gyro), "specific force" (accelerometer) or None (unit unknown)."""
        return None if self.unit is None else quantity_of_unit(self.unit)

    def summary(self) -> str:
        """Fixed-format table: tau, adev and its interval, clusters, noise exponent.

        Returns
        -------
        str
            The table.
        """
        unit = self.unit or "input unit"
        lines = [f"Allan deviation ({'overlapping' if self.overlapping else 'non-overlapping'}), "
                 f"{self.n_samples} samples at {self.fs:g} Hz, {100 * self.confidence:.1f}% intervals, {unit}",
                 "   tau (s)        adev      low       high   clusters alpha"]
        for t, a, lo, hi, k, al in zip(self.taus, self.adev, self.ci_low, self.ci_high, self.n_clusters, self.alpha):
            lines.append(f"{t:10.4g} {a:11.4g} {lo:9.4g} {hi:9.4g} {k:8d} {al:4d}")
        return "\n".join(lines)

    def book_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Book §1.2.3 bounds adev * (1 -/+ delta), delta = 1/sqrt(2(N/m - 1)).

        Returns
        -------
        low, high : numpy.ndarray
            The bounds at each tau.
        """
        return self.adev * (1.0 - self.book_delta), self.adev * (1.0 + self.book_delta)


def averaging_factors(n_samples: int, taus="octave", fs: float = 1.0, *, overlapping: bool = True) -> np.ndarray:
    """Averaging factors m (samples per cluster) for a record of ``n_samples`` rate samples.

    Only m leaving at least 2 second differences are kept (overlapping: N + 1 - 2m >= 2; non-overlapping:
    floor(N/m) - 1 >= 2).

    Parameters
    ----------
    n_samples : int
        Rate samples N in the record.
    taus : str, int or array_like
        "octave" (m = 1, 2, 4, ...), "decade" (1, 2, 4, 10, 20, 40, ...), "all" (every m), an int k (k
        log-spaced values, rounded and de-duplicated) or an array of tau in seconds (rounded to whole samples
        m = round(tau fs), duplicates removed).
    fs : float
        Sampling rate (Hz).
    overlapping : bool
        For the overlapping estimator.

    Returns
    -------
    numpy.ndarray
        The factors m, increasing.

    Raises
    ------
    ValueError
        For too few samples, or a tau shorter than one sample or too long for the record.
    """
    n = check_int(n_samples, "n_samples", minimum=1)
    fs = check_positive(fs, "fs")
    m_max = (n - 1) // 2 if overlapping else n // 3
    if m_max < 1:
        raise ValueError(f"rate needs at least {3 if overlapping else 3} samples for an Allan variance, got {n}")
    if isinstance(taus, str):
        check_choice(taus, "taus", ("octave", "decade", "all"))
        if taus == "all":
            return np.arange(1, m_max + 1, dtype=np.int64)
        if taus == "octave":
            return 2 ** np.arange(0, int(math.floor(math.log2(m_max))) + 1, dtype=np.int64)
        dec = np.array([1, 2, 4], dtype=np.int64)
        ms = np.concatenate([dec * 10**k for k in range(int(math.floor(math.log10(m_max))) + 1)])
        return ms[ms <= m_max]
    if isinstance(taus, (int, np.integer)) and not isinstance(taus, bool):
        k = check_int(taus, "taus", minimum=1)
        ms = np.unique(np.round(np.logspace(0.0, math.log10(m_max), k)).astype(np.int64))
        return ms
    tau_arr = as_array(taus, "taus", ndim=1, min_len=1)
    ms = np.round(tau_arr * fs).astype(np.int64)
    if np.any(ms < 1):
        raise ValueError(f"taus must be >= one sample interval 1/fs = {1.0 / fs:g} s; got min {tau_arr.min():g} s")
    if np.any(ms > m_max):
        raise ValueError(
            f"taus up to {m_max / fs:g} s are supported by {n} samples at fs = {fs:g} Hz; "
            f"got {tau_arr.max():g} s (record too short for that tau)")
    return np.unique(ms)


def _phase_from_input(data: np.ndarray, fs: float, kind: str) -> np.ndarray:
    """Integrated signal x (length N+1) in units of rate * sample, mean rate removed.

    Removing the mean rate before the cumulative sum (which the second difference
    cancels anyway) keeps x small and the differences accurate; allantools does the
    same, so both give the same floating-point differences.
    """
    if kind == "angle":
        return data * fs  # angle / (1/fs): rate * samples (allantools' phase route, no mean removal)
    x = np.empty(data.size + 1)
    x[0] = 0.0
    r = x[1:]
    np.multiply(data, fs if kind == "increment" else 1.0, out=r)
    r -= np.mean(r)
    np.cumsum(r, out=r)
    return x


def _sum_sq_second_diff(x: np.ndarray, m: int, stride: int, buf: np.ndarray) -> tuple[float, int]:
    """Sum of (x[j+2m] - 2 x[j+m] + x[j])^2 over j = 0, stride, 2 stride, ...; and the count."""
    if stride != 1:  # non-overlapping: the same kernel on the strided view (no copy)
        x, m = x[::stride], 1
    n = x.size - 2 * m
    total = 0.0
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        b = buf[: stop - start]
        np.multiply(x[start + m: stop + m], 2.0, out=b)
        np.subtract(x[start + 2 * m: stop + 2 * m], b, out=b)
        np.add(b, x[start:stop], out=b)
        total += _dot(b, b)
    return total, n


_MAX_ERR = 1000.0  # largest error bound (in rounding units) accepted from the fast octave identity


def _dot(u: np.ndarray, v: np.ndarray) -> float:
    """sum(u * v) for contiguous 1-D u, v: one ``np.vecdot`` over rows of ``_ROW`` elements
    (single-threaded BLAS per row, no temporaries beyond one value per row) plus the remainder."""
    k = u.size // _ROW * _ROW
    total = float(np.vecdot(u[:k].reshape(-1, _ROW), v[:k].reshape(-1, _ROW)).sum()) if k else 0.0
    if k < u.size:
        total += float(np.vecdot(u[k:], v[k:]))  # fewer than _ROW elements: single-threaded
    return total


def _chunked_sq_diff(u: np.ndarray, v: np.ndarray, buf: np.ndarray) -> float:
    """sum((u - v)^2) in chunks."""
    total = 0.0
    for start in range(0, u.size, _CHUNK):
        stop = min(start + _CHUNK, u.size)
        b = buf[: stop - start]
        np.subtract(u[start:stop], v[start:stop], out=b)
        total += _dot(b, b)
    return total


def _chunked_add_inplace(here: np.ndarray, later: np.ndarray) -> None:
    """here += later, forward in chunks; safe for the overlapping shifted views used here
    (each chunk reads ``later`` before any later chunk overwrites it)."""
    for start in range(0, here.size, _CHUNK):
        np.add(here[start: start + _CHUNK], later[start: start + _CHUNK], out=here[start: start + _CHUNK])


def _octave_sums(rate: np.ndarray, levels: int, scale: float = 1.0, *, overwrite: bool = False
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping sums for m = 1, 2, 4, ..., 2^(levels-1) by in-place cluster-sum doubling.

    D holds the cluster sums D_m[j] = rate[j] + ... + rate[j+m-1] (rate = scale * input,
    mean removed). With a = D_m[m:], c = D_m[:-m] the second differences are a - c
    and the next level is D_2m = a + c; with the running S_m = sum D_m^2 and
    X = sum a c,

        sum (a - c)^2 = (S_m - head) + (S_m - tail) - 2 X,
        S_2m = (S_m - head) + (S_m - tail) + 2 X,

    head and tail being the first and last m squares. Each level then costs one
    sweep over one working copy of the record: per cache-sized chunk, the dot product
    of a and c and then the in-place add (fused, so the chunk is read from memory
    once). A bound on the rounding error, propagated through both identities in
    units of the rounding unit, guards them: when the bound on S passes 1000 (it
    grows by the cancellation factor each level, e.g. 2 for quantisation noise) S is
    recomputed directly; when the bound on a level's sum passes 1000 (~1e-13
    relative, e.g. a random-walk-dominated record at short tau, where the first
    identity cancels) that sum must be recomputed directly as sum (a - c)^2 from
    D_m, which the fused sweep has already overwritten, so the whole computation
    restarts in the unfused order (dot product, check, then add). The sums are
    therefore ~1e-13-accurate for any record.

    With ``overwrite`` the record itself is the working array and only the unfused order
    is used (a failed fused sweep could not restart from the overwritten record).
    """
    if overwrite:
        return _octave_levels(rate, levels, scale, fused=False, overwrite=True)
    sums = _octave_levels(rate, levels, scale, fused=True)
    return sums if sums is not None else _octave_levels(rate, levels, scale, fused=False)


def _octave_levels(rate: np.ndarray, levels: int, scale: float, fused: bool, overwrite: bool = False):
    """The level loop of :func:`_octave_sums`; None when a fused level fails its error check."""
    D = np.multiply(rate, scale, out=rate if overwrite else None)  # the one working copy
    D -= np.mean(D)
    buf = np.empty(min(_CHUNK, D.size))
    sums = np.empty(levels)
    counts = np.empty(levels, dtype=np.int64)
    S, err = _dot(D, D), 1.0
    m, valid = 1, D.size  # D[:valid] holds D_m, valid = N + 1 - m
    for level in range(levels):
        n = valid - m
        a, c = D[m:valid], D[:n]
        sa = S - _dot(D[:m], D[:m])
        sc = S - _dot(D[n:valid], D[n:valid])
        more = level < levels - 1
        if fused and more:
            X = 0.0
            for start in range(0, n, _CHUNK):  # forward: each chunk reads `a` before a later chunk overwrites it
                ak, ck = a[start: start + _CHUNK], c[start: start + _CHUNK]
                X += _dot(ak, ck)
                np.add(ck, ak, out=ck)
        else:
            X = _dot(a, c)
        bound = err * (sa + sc) + sa + sc + 2.0 * abs(X)
        total = sa + sc - 2.0 * X
        if not total * _MAX_ERR > bound:
            if fused and more:
                return None
            total = _chunked_sq_diff(a, c, buf)
        sums[level], counts[level] = total, n
        if more:
            if not fused:
                _chunked_add_inplace(c, a)
            S = sa + sc + 2.0 * X
            err = bound / S if S > 0 else math.inf
            if not err < _MAX_ERR:
                S, err = _dot(c, c), 1.0
        valid, m = n, 2 * m
    return sums, counts


def _octave_sums_nonoverlapping(rate: np.ndarray, levels: int, scale: float = 1.0, *, overwrite: bool = False):
    """Non-overlapping sums for m = 1, 2, 4, ...: cluster sums halve in length each level.

    With C_m the sums of consecutive whole clusters of m samples (mean removed), the
    non-overlapping second differences are C_m[k+1] - C_m[k] and C_2m pairs up C_m;
    the work is about 2N in total and the sums are exact cluster sums.
    """
    work = np.multiply(rate, scale, out=rate if overwrite else None)  # the one working copy, halved level by level
    work -= np.mean(work)
    sums = np.empty(levels)
    counts = np.empty(levels, dtype=np.int64)
    buf = np.empty(min(_CHUNK, work.size))
    size = work.size
    for level in range(levels):
        C = work[:size]
        sums[level] = _chunked_sq_diff(C[1:], C[:-1], buf)
        counts[level] = size - 1
        if level < levels - 1:
            half = size // 2
            for start in range(0, half, _CHUNK):  # forward: inputs 2j, 2j+1 >= j are still unread
                stop = min(start + _CHUNK, half)
                np.add(C[2 * start: 2 * stop: 2], C[2 * start + 1: 2 * stop: 2], out=work[start:stop])
            size = half
    return sums, counts


def _all_sums(data: np.ndarray, fs: float, kind: str, ms: np.ndarray, overlapping: bool, *, overwrite: bool = False):
    """Sums of squared second differences and their counts for every m."""
    if kind != "angle" and np.array_equal(ms, 2 ** np.arange(ms.size)):
        octave = _octave_sums if overlapping else _octave_sums_nonoverlapping
        return octave(data, ms.size, fs if kind == "increment" else 1.0, overwrite=overwrite)
    x = _phase_from_input(data, fs, kind)
    buf = np.empty(min(_CHUNK, x.size))
    sums = np.empty(ms.size)
    counts = np.empty(ms.size, dtype=np.int64)
    for i, m in enumerate(ms):
        sums[i], counts[i] = _sum_sq_second_diff(x, int(m), 1 if overlapping else int(m), buf)
    return sums, counts


def book_relative_error(n_samples: int, m) -> np.ndarray:
    """Book §1.2.3 relative error of the Allan deviation, 1/sqrt(2 (N/m - 1)).

    Parameters
    ----------
    n_samples : int
        Samples N in the record.
    m : array_like
        Samples per cluster.

    Returns
    -------
    numpy.ndarray
        delta at each m.
    """
    m = np.asarray(m, dtype=float)
    return 1.0 / np.sqrt(2.0 * (n_samples / m - 1.0))


def edf_overlapping(n_phase: int, m, alpha) -> np.ndarray:
    """Equivalent degrees of freedom of the overlapping Allan variance.

    Simple formulas of NIST SP 1065 Table 5 (Howe, Allan & Barnes 1981; Stein
    1985), with ``n_phase`` = N + 1 integrated-signal points, averaging factor m
    and rate-noise exponent alpha (S ~ f^alpha) in {2, 0, -1, -2} (2 is
    quantisation / white angle noise, 0 ARW, -1 bias instability, -2 RRW).
    Flicker rate at m = 1 is 2 (N-2)^2 / (2.3 N - 4.9) (some transcriptions, e.g.
    allantools' ``edf_simple``, drop the square and give edf < 1 for any N; Greenhall's
    exact edf agrees with the squared form to 3 %).

    Parameters
    ----------
    n_phase : int
        Integrated-signal points, N + 1.
    m : array_like
        Averaging factors.
    alpha : array_like
        Rate-noise exponents, each 2, 0, -1 or -2.

    Returns
    -------
    numpy.ndarray
        The equivalent degrees of freedom at each m.

    Raises
    ------
    ValueError
        For an exponent other than 2, 0, -1, -2.
    """
    N = float(n_phase)
    m = np.asarray(m, dtype=float)
    alpha = np.broadcast_to(np.asarray(alpha), m.shape)
    if not np.all(np.isin(alpha, (2, 0, -1, -2))):
        raise ValueError(f"alpha must be 2, 0, -1 or -2, got {np.unique(alpha)}")
    wp = (N + 1) * (N - 2 * m) / (2 * (N - m))
    wf = (3 * (N - 1) / (2 * m) - 2 * (N - 2) / N) * (4 * m**2 / (4 * m**2 + 5))
    ff = np.where(m == 1, 2 * (N - 2) ** 2 / (2.3 * N - 4.9), 5 * N**2 / (4 * m * (N + 3 * m)))
    rf = (N - 2) / (m * (N - 3) ** 2) * ((N - 1) ** 2 - 3 * m * (N - 1) + 4 * m**2)
    return np.select([alpha == 2, alpha == 0, alpha == -1], [wp, wf, ff], rf)


def _flicker_d(j: np.ndarray) -> np.ndarray:
    """D(j) = E[(y_{k+j} - y_k)^2]/2 / h for flicker rate noise (cluster means j clusters apart):
    ((j+1)^2 ln(j+1) + (j-1)^2 ln|j-1| - 2 j^2 ln j) / 4 (eq. 1-2 with S ~ 1/f, D(1) = ln 2)."""
    j = np.asarray(j, dtype=float)

    def xlnx2(v):
        return np.where(v > 0, v**2 * np.log(np.where(v > 0, v, 1.0)), 0.0)

    return (xlnx2(j + 1) + xlnx2(np.abs(j - 1)) - 2 * xlnx2(j)) / 4.0


def edf_nonoverlapping(n_terms, alpha, m=None) -> np.ndarray:
    """Equivalent degrees of freedom of the non-overlapping Allan variance with M = ``n_terms`` differences.

    The differences d_k of neighbouring cluster means are Gaussian but correlated
    (coefficient rho_l at lag l), so edf = 2 E[S]^2 / Var[S] for S = sum d_k^2 is
    M^2 / (M + 2 sum_l (M - l) rho_l^2). rho: white angle (alpha 2) -2/3, 1/6;
    white rate (0) -1/2; rate random walk (-2) (m^2 - 1)/(2(2m^2 + 1)) for m samples
    per cluster (triangular windows overlapping by one cluster; 1/4 for large m,
    the default when ``m`` is None); flicker rate (-1) from the closed-form
    structure function of continuous 1/f noise, rho_l = (D(l+1) - 2 D(l) + D(l-1))
    / (2 D(1)). For white rate noise this is 2M^2/(3M - 1), fewer than the M the
    book's delta assumes.

    Parameters
    ----------
    n_terms : array_like
        Differences M of neighbouring cluster means.
    alpha : array_like
        Rate-noise exponents, each 2, 0, -1 or -2.
    m : array_like, optional
        Samples per cluster (for rate random walk); None takes the large-m limit.

    Returns
    -------
    numpy.ndarray
        The equivalent degrees of freedom.

    Raises
    ------
    ValueError
        For an exponent other than 2, 0, -1, -2.
    """
    M = np.atleast_1d(np.asarray(n_terms, dtype=float))
    alpha = np.broadcast_to(np.asarray(alpha), M.shape)
    ms = np.broadcast_to(np.asarray(np.inf if m is None else m, dtype=float), M.shape)
    out = np.empty(M.shape)
    for i, (m_i, a, mm) in enumerate(zip(M, alpha, ms)):
        a = int(a)
        rho_rrw = 0.25 if not np.isfinite(mm) else (mm**2 - 1) / (2 * (2 * mm**2 + 1))
        rho_fixed = {2: np.array([-2 / 3, 1 / 6]), 0: np.array([-0.5]), -2: np.array([rho_rrw])}
        if a == -1:
            lags = np.arange(1, int(min(m_i - 1, 2000)) + 1)
            rho = (_flicker_d(lags + 1) - 2 * _flicker_d(lags) + _flicker_d(lags - 1)) / (2 * math.log(2.0))
        elif a in rho_fixed:
            rho = rho_fixed[a]
        else:
            raise ValueError(f"alpha must be 2, 0, -1 or -2, got {a}")
        lags = np.arange(1, rho.size + 1)
        keep = lags < m_i
        out[i] = m_i**2 / (m_i + 2.0 * np.sum((m_i - lags[keep]) * rho[keep] ** 2))
    return out


def noise_alpha_from_slope(taus, avar) -> np.ndarray:
    """Noise exponent per tau from the local log-log slope mu of avar (avar ~ tau^mu).

    mu <= -1.5 -> 2 (quantisation), <= -0.5 -> 0 (ARW), <= 0.5 -> -1 (bias
    instability), else -2 (RRW / ramp). A single point is taken as ARW.

    Parameters
    ----------
    taus : array_like
        Cluster times (s).
    avar : array_like
        Allan variances at ``taus``.

    Returns
    -------
    numpy.ndarray
        The exponent at each tau.
    """
    taus = np.asarray(taus, dtype=float)
    avar = np.asarray(avar, dtype=float)
    if taus.size < 2:
        return np.zeros(taus.size, dtype=int)
    mu = np.gradient(np.log(np.maximum(avar, np.finfo(float).tiny)), np.log(taus))
    return np.select([mu <= -1.5, mu <= -0.5, mu <= 0.5], [2, 0, -1], -2).astype(int)


_ID_MIN_CLUSTERS = 30  # fewer cluster means than this cannot identify the noise (NIST SP 1065 §5.6)
_ID_MAX_CLUSTERS = 2048  # enough for the lag-1 autocorrelation (std ~ 0.02); bounds the cost


def _lag1_alpha(y: np.ndarray) -> int:
    """Riley & Greenhall lag-1 autocorrelation noise identification of cluster-mean rates ``y``.

    Difference y (d = 0, 1, 2 times) until delta = r1/(1 + r1) < 0.25, r1 being the
    lag-1 autocorrelation; then alpha = round(-2 (delta + d)) for rate (frequency) data.
    White angle noise gives r1 = -1/2 -> 2, white rate 0 -> 0, flicker rate -> -1, a
    rate random walk -> -2. Flicker angle noise (1) is mapped to 0, the smaller-edf
    neighbour, and anything below -2 to -2. Averages of continuous flicker rate noise
    sit near the -1/-2 border (delta ~ -0.28 after one difference), so either may come
    out there; their edf differ by some 20 %.
    """
    z = y
    for d in range(3):
        z = z - z.mean()
        zz = float(z @ z)
        r1 = float(z[:-1] @ z[1:]) / zz if zz > 0 else 0.0
        delta = r1 / (1.0 + r1) if r1 > -1.0 else -1.0
        if delta < 0.25 or d == 2:
            break
        z = np.diff(z)
    alpha = int(round(-2.0 * (delta + d)))
    return {1: 0}.get(alpha, min(max(alpha, -2), 2))


def bias_function_b1(n, mu) -> np.ndarray:
    """Barnes' bias function B1(n, mu): expected ratio of the standard variance of n
    cluster means to their (non-overlapping) Allan variance, for power-law noise with
    avar ~ tau^mu (NIST SP 1065 §5.5):

        B1(n, mu) = n (1 - n^mu) / (2 (n - 1) (1 - 2^mu)),   B1(n, 0) = n ln n / (2 (n - 1) ln 2).

    mu = -2 white angle noise (B1 -> 2/3), -1 white rate / ARW (B1 = 1), 0 flicker rate
    / bias instability, +1 rate random walk (B1 = n/2). These hold for cluster means of
    continuous-time noise (many samples per cluster).

    Parameters
    ----------
    n : int or array_like
        Number of cluster means, >= 2.
    mu : float or array_like
        Exponent of avar ~ tau^mu.

    Returns
    -------
    numpy.ndarray
        B1(n, mu).

    Raises
    ------
    ValueError
        If n < 2.
    """
    n = np.asarray(n, dtype=float)
    mu = np.asarray(mu, dtype=float)
    if np.any(n < 2):
        raise ValueError("bias_function_b1 needs n >= 2 cluster means")
    flat = np.isclose(mu, 0.0)
    mu_safe = np.where(flat, 1.0, mu)
    general = n * (1.0 - n**mu_safe) / (2.0 * (n - 1.0) * (1.0 - 2.0**mu_safe))
    return np.where(flat, n * np.log(n) / (2.0 * (n - 1.0) * math.log(2.0)), general)


#: rate-noise exponent alpha -> exponent mu of avar ~ tau^mu
_MU_OF_ALPHA = {2: -2, 0: -1, -1: 0, -2: 1}


def noise_alpha_b1(cluster_sums: np.ndarray) -> int:
    """Noise exponent from the B1 ratio of a few cluster means (NIST SP 1065 §5.5).

    The observed ratio (standard variance / non-overlapping Allan variance of the cluster
    means) is compared with B1(n, mu) of each candidate noise; the nearest one in log
    ratio (boundaries at the geometric means of neighbouring candidates) wins.

    Parameters
    ----------
    cluster_sums : (n,) numpy.ndarray
        Sums (or means) of n >= 3 consecutive clusters.

    Returns
    -------
    int
        The rate-noise exponent alpha (2, 0, -1 or -2).

    Raises
    ------
    ValueError
        For fewer than 3 clusters.
    """
    y = np.asarray(cluster_sums, dtype=float)
    n = y.size
    if n < 3:
        raise ValueError(f"noise_alpha_b1 needs at least 3 cluster means, got {n}")
    avar = 0.5 * float(np.mean(np.diff(y) ** 2))
    if avar <= 0:
        return 0
    ratio = float(np.var(y, ddof=1)) / avar
    alphas = np.array([2, 0, -1, -2])
    expected = bias_function_b1(n, np.array([_MU_OF_ALPHA[a] for a in alphas]))
    return int(alphas[int(np.argmin(np.abs(np.log(ratio) - np.log(expected))))])


def noise_alpha_lag1(rate, ms) -> np.ndarray:
    """Noise exponent per averaging factor m: lag-1 autocorrelation, or B1 with few clusters.

    At each m the non-overlapping cluster means of ``rate`` (at most 2048 of them, from
    the start of the record) are identified by :func:`_lag1_alpha` (NIST SP 1065 §5.6)
    when at least 30 clusters remain; with 3 to 29 clusters by the B1 bias function
    (:func:`noise_alpha_b1`, as Stable32 does), and with fewer the last exponent is
    carried over (0, ARW, if none). A B1 result whiter than the exponent identified at the
    longest well-resolved tau is not accepted (the longer tau keeps that one): in a sum
    of power-law noises the dominant exponent can only redden as tau grows, and a
    handful of clusters read as white angle noise would give a wildly optimistic interval.

    Parameters
    ----------
    rate : (N,) array_like
        The rate record.
    ms : array_like
        Averaging factors.

    Returns
    -------
    numpy.ndarray
        The exponent at each m (2, 0, -1 or -2).
    """
    rate = np.asarray(rate, dtype=float)
    ms = np.asarray(ms, dtype=np.int64)
    n = rate.size
    out = np.empty(ms.size, dtype=int)
    last, full = 0, None  # full = (m, cluster sums over the whole record) for re-use by multiples
    for i, m in enumerate(int(v) for v in ms):
        M = n // m
        if M < _ID_MIN_CLUSTERS:
            out[i] = last if M < 3 else min(noise_alpha_b1(rate[: M * m].reshape(M, m).sum(axis=1)), last)
            continue
        k = min(M, _ID_MAX_CLUSTERS)
        if k == M and full is not None and m % full[0] == 0:  # floor(floor(N/m0)/r) = floor(N/m)
            r = m // full[0]
            sums = full[1][: M * r].reshape(M, r).sum(axis=1)
        else:
            sums = rate[: k * m].reshape(k, m).sum(axis=1)
        if k == M:
            full = (m, sums)
        out[i] = last = _lag1_alpha(sums)
    return out


def _resolve_alpha(noise, taus: np.ndarray, rate_for_id: np.ndarray, ms: np.ndarray) -> np.ndarray:
    if isinstance(noise, str):
        if noise == "auto":
            return noise_alpha_lag1(rate_for_id, ms)
        check_choice(noise, "noise", ("auto",) + tuple(_ALPHA_BY_NAME))
        return np.full(taus.size, _ALPHA_BY_NAME[noise], dtype=int)
    alpha = np.broadcast_to(np.asarray(noise), taus.shape).astype(int)
    if not np.all(np.isin(alpha, (2, 0, -1, -2))):
        raise ValueError("noise must be 'auto', a noise name or exponent(s) in {2, 0, -1, -2}")
    return alpha


def quantity_of_unit(unit: str) -> str:
    """The quantity a unit measures.

    Parameters
    ----------
    unit : str
        A unit string.

    Returns
    -------
    str
        "rate of turn" for a gyro unit (:data:`GYRO_UNITS`), "specific force" for an accelerometer unit
        (:data:`ACCEL_UNITS`).

    Raises
    ------
    TypeError
        If ``unit`` is not a string.
    ValueError
        For any other unit.
    """
    if not isinstance(unit, str):
        raise TypeError(f"unit must be a string such as 'deg/h' or 'm/s^2', got {type(unit).__name__}")
    if unit in GYRO_UNITS:
        return "rate of turn"
    if unit in ACCEL_UNITS:
        return "specific force"
    raise ValueError(f"unit must be a rate of turn {GYRO_UNITS} or a specific force {ACCEL_UNITS}, got {unit!r}")


def allan_deviation(
    rate,
    fs: float,
    taus="octave",
    overlapping: bool = True,
    input: str = "rate",
    *,
    confidence: float = 0.683,
    noise="auto",
    unit: str | None = None,
    overwrite: bool = False,
    valid=None,
    breaks: Sequence[int] = (),
):
    """Allan deviation of a gyro or accelerometer record (Book §1.2.1, eq. 1-1; confidence §1.2.3).

    Parameters
    ----------
    rate : (N,) or (N, k) array
        Rate samples (``adev`` has the same unit). With ``input="increment"`` angle
        (or velocity) increments per sample, with ``input="angle"`` the integrated angle
        at the N+1 sample nodes (adev in angle unit / s). An (N, k) array gives one
        result per column, on the same tau grid, as a tuple.
    fs : float
        Sampling rate in Hz.
    taus : "octave" | "decade" | "all" | int | array of s
        Cluster times, see :func:`averaging_factors`.
    overlapping : bool
        Overlapping (default, better confidence) or non-overlapping estimator.
    input : {"rate", "increment", "angle"}
        What ``rate`` holds (see ``rate``).
    confidence : float
        Two-sided probability of the chi-square interval (default 0.683, 1 sigma).
    noise : "auto" | "quantization" | "arw" | "bias_instability" | "rrw" | int | array
        Noise type behind the EDF. "auto" identifies it at each tau by the lag-1
        autocorrelation of the cluster means, or the B1 bias function where fewer than
        30 clusters remain (:func:`noise_alpha_lag1`; NIST SP 1065 §5.5-5.6), not by
        the local slope of the curve: at long tau the curve's own scatter can fake a
        steep slope, which would be read as white angle noise and give an interval of a
        fraction of a percent from a handful of clusters.
    unit : str, optional
        Unit of the rate (of ``adev``): a rate of turn (:data:`GYRO_UNITS`) or a specific
        force (:data:`ACCEL_UNITS`). Stored in the result and used by the fit; any other
        string is an error.
    overwrite : bool
        Let the octave-tau path use a 1-D float64 ``rate`` as its working array (its
        content is destroyed): one record in memory instead of two, for long records.
    valid : (N,) bool array, optional
        Samples to use (False: a knock, a spike, a saturated run found by
        :func:`fogbook.data.check_record`). The Allan variance is then computed around the
        left-out samples, see :func:`_allan_masked`.
    breaks : sequence of int
        Sample indices where a new stretch of the record begins (after a gap in the time
        stamps, a step in the mean): no cluster pair straddles a break; the stretches'
        sums are pooled.

    Returns
    -------
    AllanResult, or a tuple of them for (N, k) input.

    Raises
    ------
    TypeError
        If ``overlapping`` is not a bool.
    ValueError
        For a record with no column or too few samples, bad taus, an unknown unit, or ``valid``/``breaks``
        with ``input="angle"``.
    """
    check_choice(input, "input", ("rate", "angle", "increment"))
    if unit is not None:
        quantity_of_unit(unit)
    raw = as_array(rate, "rate", ndim=(1, 2), finite=False)
    if raw.ndim == 2:
        if raw.shape[1] < 1:
            raise ValueError(f"rate must have at least one column, got shape {raw.shape}")
        return tuple(allan_deviation(raw[:, c], fs, taus, overlapping, input, confidence=confidence,
                                     noise=noise, unit=unit) for c in range(raw.shape[1]))
    data = as_array(raw, "rate", ndim=1, min_len=4 if input == "angle" else 3)
    fs = check_positive(fs, "fs")
    confidence = check_in_range(confidence, "confidence", 0.0, 1.0, inclusive=False)
    if not isinstance(overlapping, (bool, np.bool_)):
        raise TypeError(f"overlapping must be a bool, got {type(overlapping).__name__}")
    if valid is not None or len(breaks):
        if input == "angle":
            raise ValueError("valid and breaks need rate or increment input, not input='angle'")
        return _allan_masked(data, fs, taus, bool(overlapping), input, confidence, noise, unit, valid, breaks)
    n = data.size - 1 if input == "angle" else data.size
    ms = averaging_factors(n, taus, fs, overlapping=bool(overlapping))
    # identify the noise before the sums, which may overwrite the data
    alpha = _resolve_alpha(noise, ms / fs, np.diff(data) if input == "angle" and isinstance(noise, str) and noise == "auto" else data, ms)
    sums, n_terms = _all_sums(data, fs, input, ms, bool(overlapping), overwrite=overwrite and data is rate)
    avar = sums / (2.0 * n_terms * ms.astype(float) ** 2)
    taus_s = ms / fs
    if overlapping:
        edf = edf_overlapping(n + 1, ms, alpha)
    else:
        edf = edf_nonoverlapping(n_terms, alpha, ms)
    lo, hi = _chi2_bounds(avar, edf, confidence)
    return AllanResult(
        taus=taus_s, adev=np.sqrt(avar), avar=avar, m=ms, n_clusters=n // ms, n_terms=n_terms,
        edf=edf, alpha=alpha, ci_low=lo, ci_high=hi, book_delta=book_relative_error(n, ms),
        fs=fs, n_samples=n, overlapping=bool(overlapping), confidence=confidence, unit=unit,
    )


#: a cluster with fewer than this fraction of its samples valid is not used by the masked estimator
_MIN_VALID_FRACTION = 0.9


def _allan_masked(data, fs, taus, overlapping, kind, confidence, noise, unit, valid, breaks) -> AllanResult:
    """Allan variance around left-out samples and across breaks (used by :func:`allan_deviation`).

    In each stretch between breaks, cluster k holds C_k valid samples with mean ybar_k (cumulative
    sums of the values and of the valid flags); a pair of neighbouring clusters is used when both
    have at least 90 % of their m samples valid. For white rate noise of variance s^2 per sample,
    E[(ybar_b - ybar_a)^2 / 2] = (s^2/m) h with h = m (1/C_a + 1/C_b) / 2, so

        sigma^2(tau) = sum (ybar_b - ybar_a)^2 / 2  /  sum h

    over the used pairs of every stretch is unbiased for white noise (and equals the ordinary
    estimator when nothing is left out: h = 1); for correlated noise a cluster missing a few
    samples has nearly the full cluster's mean, so the correction is at most the left-out fraction.
    EDF: each stretch's (:func:`edf_overlapping` of its length, or :func:`edf_nonoverlapping`) times
    the fraction of its pairs used, summed over stretches (independent stretches add). The noise
    is identified on the longest stretch, its left-out samples interpolated.
    """
    n = data.size
    v = np.ones(n, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    if v.shape != (n,):
        raise ValueError(f"valid must be a bool array of shape ({n},) like rate, got shape {v.shape}")
    for b in breaks:
        if isinstance(b, bool) or not isinstance(b, (int, np.integer)) or not 0 <= int(b) <= n:
            raise ValueError(f"breaks must be sample indices in [0, {n}], got {b!r}")
    segs = stretches(n, v, breaks)
    if not segs:
        raise ValueError("valid and breaks leave no stretch of 3 or more samples to analyse")
    scale = fs if kind == "increment" else 1.0
    a0, c0 = max(segs, key=lambda ac: ac[1] - ac[0])
    ms = averaging_factors(c0 - a0, taus, fs, overlapping=overlapping)
    if isinstance(noise, str) and noise == "auto":
        seg_v = v[a0:c0]
        idx = np.flatnonzero(seg_v)
        filled = np.interp(np.arange(c0 - a0), idx, data[a0:c0][idx]) if idx.size < seg_v.size else data[a0:c0]
        alpha = _resolve_alpha(noise, ms / fs, filled, ms)
    else:
        alpha = _resolve_alpha(noise, ms / fs, data, ms)
    sums = np.zeros(ms.size)
    weights = np.zeros(ms.size)
    counts = np.zeros(ms.size, dtype=np.int64)
    edf = np.zeros(ms.size)
    n_valid = 0
    for a, c in segs:
        seg_v = v[a:c]
        length = c - a
        n_valid += int(np.count_nonzero(seg_v))
        y = np.where(seg_v, data[a:c] * scale, 0.0)
        y[seg_v] -= np.mean(y[seg_v])
        cy = np.zeros(length + 1)
        np.cumsum(y, out=cy[1:])
        cv = np.zeros(length + 1)
        np.cumsum(seg_v, out=cv[1:])
        del y
        for i, m in enumerate(int(k) for k in ms):
            if 2 * m > length:
                continue
            step = 1 if overlapping else m
            starts = range(0, length - 2 * m + 1, step)
            used = 0
            for lo in range(0, len(starts), _CHUNK):
                j = starts[lo: lo + _CHUNK]
                sl = slice(j.start, j.stop, step)
                s1, s2, s3 = (slice(sl.start + k * m, sl.stop + k * m, step) for k in (1, 2, 0))
                ca, cb = cv[s1] - cv[s3], cv[s2] - cv[s1]
                ok = (ca >= _MIN_VALID_FRACTION * m) & (cb >= _MIN_VALID_FRACTION * m)
                if not np.any(ok):
                    continue
                ca, cb = ca[ok], cb[ok]
                d = (cy[s2] - cy[s1])[ok] / cb - (cy[s1] - cy[s3])[ok] / ca
                sums[i] += 0.5 * _dot(d, d)
                weights[i] += float(np.sum(m * (1.0 / ca + 1.0 / cb))) * 0.5
                used += int(ok.sum())
            counts[i] += used
            if used:
                full = len(starts)
                e = (edf_overlapping(length + 1, m, alpha[i]) if overlapping
                     else edf_nonoverlapping(full, alpha[i], m))
                edf[i] += float(np.squeeze(e)) * used / full
    keep = (counts >= 2) & (weights > 0) & (sums > 0)
    if not np.any(keep):
        raise ValueError("no cluster time has two usable cluster pairs: the valid stretches are too short")
    ms, alpha, sums, weights, counts, edf = ms[keep], alpha[keep], sums[keep], weights[keep], counts[keep], edf[keep]
    avar = sums / weights
    lo, hi = _chi2_bounds(avar, edf, confidence)
    return AllanResult(
        taus=ms / fs, adev=np.sqrt(avar), avar=avar, m=ms, n_clusters=n_valid // ms, n_terms=counts,
        edf=edf, alpha=alpha, ci_low=lo, ci_high=hi, book_delta=book_relative_error(n_valid, ms),
        fs=fs, n_samples=n_valid, overlapping=overlapping, confidence=confidence, unit=unit,
    )


def _chi2_bounds(avar: np.ndarray, edf: np.ndarray, confidence: float) -> tuple[np.ndarray, np.ndarray]:
    """Chi-square bounds on adev: sqrt(avar edf / chi2_{1-p}(edf)), sqrt(avar edf / chi2_p(edf)).

    chi2.ppf(q, k) = 2 gammaincinv(k/2, q) (lighter than scipy.stats)."""
    p = (1.0 - confidence) / 2.0
    lo = np.sqrt(avar * edf / (2.0 * gammaincinv(edf / 2.0, 1.0 - p)))
    hi = np.sqrt(avar * edf / (2.0 * gammaincinv(edf / 2.0, p)))
    return lo, hi


def allan_variance_reference(rate, fs: float, m: int, *, overlapping: bool = True) -> float:
    """Allan variance at tau = m / fs, eq. 1-1 written out as the book states it (Book §1.2.1).

    Split the record into clusters of m samples, take each cluster's mean rate
    Omega_bar_k, and average half the squared difference of neighbouring clusters:

        sigma^2(tau) = 1/2 < (Omega_bar_{k+1} - Omega_bar_k)^2 >.

    Non-overlapping clusters start at 0, m, 2m, ...; overlapping ones at every sample
    (the difference then pairs the clusters starting at j and j + m). A plain loop over
    clusters: slow, readable, the reference the fast :func:`allan_deviation` is tested against.

    Parameters
    ----------
    rate : (N,) array_like
        Rate samples.
    fs : float
        Sampling rate (Hz).
    m : int
        Samples per cluster (tau = m / fs).
    overlapping : bool
        Overlapping clusters (else non-overlapping).

    Returns
    -------
    float
        The Allan variance (rate unit squared).

    Raises
    ------
    ValueError
        If the record has fewer than 2m samples.
    """
    data = as_array(rate, "rate", ndim=1, min_len=3)
    check_positive(fs, "fs")
    m = check_int(m, "m", minimum=1)
    n = data.size
    if 2 * m > n:
        raise ValueError(f"m = {m} needs at least {2 * m} samples, got {n}")
    step = 1 if overlapping else m
    cluster_mean = {}
    for start in range(0, n - m + 1, step):
        cluster_mean[start] = sum(data[start: start + m]) / m
    squares = []
    for start in range(0, n - 2 * m + 1, step):
        difference = cluster_mean[start + m] - cluster_mean[start]
        squares.append(difference ** 2)
    return 0.5 * sum(squares) / len(squares)


def bias_stability(rate, fs: float, smoothing: float = 10.0, *, valid=None, breaks: Sequence[int] = ()) -> float:
    """Bias stability (零偏稳定性) of GJB 2426A-2004, in the unit of ``rate``.

    The standard's definition for a static record: average the output over consecutive
    windows of ``smoothing`` seconds (10 s or 100 s; "10 s smoothing"), giving F_1 ... F_n,
    and report the sample standard deviation (1 sigma) of those means,

        B_s = sqrt( sum_i (F_i - F_bar)^2 / (n - 1) ).

    (The standard divides raw pulse output by the scale factor first; ``rate`` is already
    a rate here.) Unlike the Allan bias instability B it depends on the record length:
    for n windows of bias-instability (flicker) noise E[B_s^2] = B1(n, 0) (0.664 B)^2,
    for white rate noise B_s = sigma_A(smoothing) (:func:`bias_function_b1`).

    With ``valid`` (bool, per sample) and ``breaks`` (sample indices where a new stretch starts, as in
    :func:`allan_deviation`) the windows are laid out from the start of each stretch, a window's mean
    is that of its valid samples, and windows with fewer than 90 % of them valid are not used.

    Parameters
    ----------
    rate : (N,) array_like
        Static rate record.
    fs : float
        Sampling rate (Hz).
    smoothing : float
        Window length (s).
    valid : (N,) bool array_like, optional
        Samples to use.
    breaks : sequence of int
        Sample indices where a new stretch starts.

    Returns
    -------
    float
        B_s in the unit of ``rate``.

    Raises
    ------
    ValueError
        If ``smoothing`` is shorter than a sample, or fewer than 2 windows fit the (valid) record.
    """
    data = as_array(rate, "rate", ndim=1, min_len=2)
    fs = check_positive(fs, "fs")
    smoothing = check_positive(smoothing, "smoothing")
    m = int(round(smoothing * fs))
    if m < 1:
        raise ValueError(f"smoothing = {smoothing} s is shorter than one sample (1/fs = {1 / fs:g} s)")
    if valid is not None or len(breaks):
        means = []
        v = np.ones(data.size, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
        for a, c in stretches(data.size, v, breaks):
            k = (c - a) // m
            if k < 1:
                continue
            vv = v[a: a + k * m].reshape(k, m)
            cnt = vv.sum(axis=1)
            tot = np.where(vv, data[a: a + k * m].reshape(k, m), 0.0).sum(axis=1)
            ok = cnt >= _MIN_VALID_FRACTION * m
            means.append(tot[ok] / cnt[ok])
        means = np.concatenate(means) if means else np.empty(0)
        if means.size < 2:
            raise ValueError(f"bias_stability needs at least 2 windows of {smoothing:g} s in the valid stretches")
        return float(np.std(means, ddof=1))
    windows = data.size // m
    if windows < 2:
        raise ValueError(f"bias_stability needs at least 2 windows of {smoothing:g} s; the record has "
                         f"{data.size / fs:g} s")
    means = data[: windows * m].reshape(windows, m).mean(axis=1)
    return float(np.std(means, ddof=1))


# ----------------------------------------------------------------------------- closed forms
def _tau(tau) -> np.ndarray:
    t = as_array(tau, "tau")
    if np.any(t <= 0):
        raise ValueError("tau must be > 0")
    return t


def avar_quantization(tau, Q: float) -> np.ndarray:
    """Quantisation noise, eq. 1-12: 3 Q^2 / tau^2.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    Q : float
        Quantisation coefficient (angle units, e.g. rad).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    return 3.0 * check_nonnegative(Q, "Q") ** 2 / _tau(tau) ** 2


def avar_arw(tau, N: float) -> np.ndarray:
    """Angle random walk, eq. 1-4: N^2 / tau.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    N : float
        ARW coefficient (rad/sqrt(s)).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    return check_nonnegative(N, "N") ** 2 / _tau(tau)


def _bias_integral(x: np.ndarray) -> np.ndarray:
    """I(x) = int_0^x sin^4 u / u^3 du in closed form (series for small x)."""
    out = np.empty_like(x)
    small = x < 0.5
    xs = x[small]
    acc = np.zeros_like(xs)
    for k in range(2, 16):  # sin^4 u = sum_k (-1)^k (16^k - 4^(k+1)) u^(2k) / (8 (2k)!)
        acc += (-1) ** k * (16.0**k - 4.0 ** (k + 1)) * xs ** (2 * k - 2) / (8.0 * math.factorial(2 * k) * (2 * k - 2))
    out[small] = acc
    xl = x[~small]
    s, c = np.sin(xl), np.cos(xl)
    out[~small] = (math.log(2.0) - s**3 * (s + 4.0 * xl * c) / (2.0 * xl**2)
                   + sici(2.0 * xl)[1] - sici(4.0 * xl)[1])
    return out


def avar_bias_instability(tau, B: float, f0: float) -> np.ndarray:
    """Bias instability with cut-off f0, exact eq. 1-6 (corrected form).

    sigma^2 = (2 B^2/pi) [ln 2 - sin^3 x (sin x + 4 x cos x) / (2 x^2) + Ci(2x) - Ci(4x)],
    x = pi f0 tau, for the PSD of eq. 1-5 (B^2/(2 pi))/f below f0: the bracket is
    int_0^x sin^4 u / u^3 du (substitute u = pi f tau in eq. 1-2). The book's eq. 1-6
    has these terms but, as printed, lacks the bracket that makes sin^3 x/(2x^2)
    multiply (sin x + 4x cos x); read literally the 4x cos x stands alone. With the
    bracket (the IEEE Std 952 form) it equals the integral, and the book's absolute-value
    bars are redundant since the integrand is non-negative.
    Tends to (2 ln2/pi) B^2 for tau >> 1/f0.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    B : float
        Bias instability coefficient (rad/s).
    f0 : float
        Cut-off frequency (Hz).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    B = check_nonnegative(B, "B")
    f0 = check_positive(f0, "f0")
    x = np.pi * f0 * _tau(tau)
    return 2.0 * B**2 / np.pi * _bias_integral(np.atleast_1d(x)).reshape(x.shape)


def avar_bias_instability_flat(B: float) -> float:
    """Flat part of eq. 1-6: (2 ln 2 / pi) B^2, i.e. sigma = 0.664 B.

    Parameters
    ----------
    B : float
        Bias instability coefficient (rad/s).

    Returns
    -------
    float
        The Allan variance of the flat part ((rad/s)^2).
    """
    return (BIAS_INSTABILITY_FACTOR * check_nonnegative(B, "B")) ** 2


def avar_rrw(tau, K: float) -> np.ndarray:
    """Rate random walk, eq. 1-8: K^2 tau / 3.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    K : float
        RRW coefficient (rad/s/sqrt(s)).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    return check_nonnegative(K, "K") ** 2 * _tau(tau) / 3.0


def avar_ramp(tau, R: float) -> np.ndarray:
    """Rate ramp, eq. 1-10: R^2 tau^2 / 2.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    R : float
        Rate ramp (rad/s^2).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    return check_nonnegative(R, "R") ** 2 * _tau(tau) ** 2 / 2.0


def _markov_shape(x: np.ndarray) -> np.ndarray:
    """g(x) = 1 - (3 - 4 e^-x + e^-2x) / (2x), series for small x (no cancellation)."""
    out = np.empty_like(x)
    small = x < 0.5
    xs = x[small]
    acc = np.zeros_like(xs)
    for k in range(3, 22):  # g = sum_{k>=3} (-1)^k (4 - 2^k) x^(k-1) / (2 k!)
        acc += (-1) ** k * (4.0 - 2.0**k) * xs ** (k - 1) / (2.0 * math.factorial(k))
    out[small] = acc
    xl = x[~small]
    out[~small] = 1.0 - (3.0 - 4.0 * np.exp(-xl) + np.exp(-2.0 * xl)) / (2.0 * xl)
    return out


def avar_markov(tau, sigma: float, tc: float) -> np.ndarray:
    """First-order Gauss-Markov rate noise, eq. 1-14.

    The book's amplitude is q_c = sigma sqrt(2/tc) (autocorrelation q_c^2 Tc/2 e^{-|t|/Tc}), so
    (q_c Tc)^2 = 2 sigma^2 tc and
    sigma^2(tau) = (q_c Tc)^2/tau [1 - Tc/(2 tau)(3 - 4 e^{-tau/Tc} + e^{-2 tau/Tc})].
    Limits: (q_c Tc)^2/tau for tau >> Tc (eq. 1-15), q_c^2 tau/3 for tau << Tc (1-16).

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    sigma : float
        The process standard deviation (rad/s).
    tc : float
        Its correlation time (s).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    sigma = check_nonnegative(sigma, "sigma")
    tc = check_positive(tc, "tc")
    t = _tau(tau)
    x = np.atleast_1d(t / tc)
    return (2.0 * sigma**2 * tc / t) * _markov_shape(x).reshape(t.shape)


def avar_sinusoid(tau, amplitude: float, freq: float) -> np.ndarray:
    """Sinusoidal rate A sin(2 pi f t): A^2 sin^4(pi f tau) / (pi f tau)^2 (Book §1.2.2).

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    amplitude : float
        A (rad/s).
    freq : float
        f (Hz).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    a = check_nonnegative(amplitude, "amplitude")
    f = check_positive(freq, "freq")
    u = np.pi * f * _tau(tau)
    return a**2 * np.sin(u) ** 4 / u**2


def avar_from_psd(tau, psd, f_max: float, *, f_min: float = 0.0) -> np.ndarray:
    """Numerically integrate eq. 1-2 for a two-sided rate PSD ``psd(f)`` over [f_min, f_max].

    Integrates in u = pi f tau, splitting at multiples of pi so every piece is smooth:
    sigma^2(tau) = 4/(pi tau) int S(u/(pi tau)) sin^4 u / u^2 du.

    Parameters
    ----------
    tau : array_like
        Cluster times (s).
    psd : callable
        f (Hz) -> two-sided rate PSD (rate unit squared per Hz).
    f_max : float
        Upper end of the integral (Hz).
    f_min : float
        Lower end (Hz).

    Returns
    -------
    numpy.ndarray
        The Allan variance at ``tau`` (rate unit squared).
    """
    f_max = check_positive(f_max, "f_max")
    f_min = check_nonnegative(f_min, "f_min")
    out = []
    for t in np.atleast_1d(_tau(tau)).ravel():
        u0, u1 = np.pi * f_min * t, np.pi * f_max * t
        edges = np.concatenate([[u0], np.arange(math.floor(u0 / np.pi) + 1, math.ceil(u1 / np.pi)) * np.pi, [u1]])

        def integrand(u, t=t):
            return psd(u / (np.pi * t)) * (np.sin(u) ** 4 / u**2 if u > 0 else 0.0)

        total = sum(quad(integrand, a, b, limit=200, epsabs=0.0, epsrel=1e-11)[0] for a, b in zip(edges[:-1], edges[1:]))
        out.append(4.0 / (np.pi * t) * total)
    return np.asarray(out).reshape(np.shape(tau))


# ----------------------------------------------------------------------------- fitting
#: term -> (power of tau in avar, avar coefficient factor c: C_k = c * param^2)
_TERMS = {
    "Q": (-2, 3.0),
    "N": (-1, 1.0),
    "B": (0, BIAS_INSTABILITY_FACTOR**2),
    "K": (1, 1.0 / 3.0),
    "R": (2, 0.5),
}
_TERM_NAMES = {"Q": "quantization", "N": "angle random walk", "B": "bias instability",
               "K": "rate random walk", "R": "rate ramp", "markov": "Markov", "sine": "sinusoid"}
_ACCEL_NAMES = {"Q": "velocity quantization", "N": "velocity random walk", "B": "bias instability",
                "K": "acceleration random walk", "R": "acceleration ramp", "markov": "Markov", "sine": "sinusoid"}
#: quantity -> term -> (SI unit, datasheet unit); all factors from fogbook.units
_TERM_UNITS = {
    "rate of turn": {"Q": ("rad", "arcsec"), "N": ("rad/sqrt(s)", "deg/sqrt(h)"), "B": ("rad/s", "deg/h"),
                     "K": ("rad/s/sqrt(s)", "deg/h/sqrt(h)"), "R": ("rad/s^2", "deg/h^2"),
                     "markov": ("rad/s", "deg/h"), "sine": ("rad/s", "deg/h")},
    "specific force": {"Q": ("m/s", "m/s"), "N": ("m/s/sqrt(s)", "m/s/sqrt(h)"), "B": ("m/s^2", "ug"),
                       "K": ("m/s^2/sqrt(s)", "ug/sqrt(h)"), "R": ("m/s^3", "ug/h"),
                       "markov": ("m/s^2", "ug"), "sine": ("m/s^2", "ug")},
}


#: datasheet units of accelerometer terms that fogbook.units.UNITS does not list (factors from fogbook.units)
_EXTRA_FACTORS = {"m/s": 1.0, "ug/sqrt(h)": UG_PER_SQRT_H, "ug/h": UG_PER_H}


def _unit_factor(unit: str) -> float:
    """SI per ``unit``: fogbook.units.UNITS, or the accelerometer units of _EXTRA_FACTORS."""
    return UNITS[unit] if unit in UNITS else _EXTRA_FACTORS[unit]


class FitWarning(UserWarning):
    """The fitted noise model does not describe (part of) the Allan curve."""


class FitError(ValueError):
    """Raised by ``fit_noise_terms(..., strict=True)`` when the model does not describe the curve."""


@dataclass(frozen=True)
class TermEstimate:
    """One identified noise term.

    Attributes
    ----------
    name : str
        The term ("quantization", "arw", "bias_instability", ...).
    value, sigma : float
        Estimate and standard error in the input's unit system (rate unit times s^power, e.g. (deg/h)*sqrt(s)
        for N when the input is deg/h).
    value_si, sigma_si : float
        The same in SI (``unit_si``).
    unit_si : str
        The SI unit.
    value_datasheet, sigma_datasheet : float
        The same in ``unit_datasheet``.
    unit_datasheet : str
        Gyro: arcsec, deg/sqrt(h), deg/h, deg/h/sqrt(h), deg/h^2; accelerometer: m/s, m/s/sqrt(h), ug,
        ug/sqrt(h), ug/h.
    tau_range : (float, float) or None
        The (min, max) tau in s where this term is at least half of the fitted model (None if nowhere).
    active : bool
        False for a term the data do not support (``value`` 0, the interval then an upper limit, ``note``
        says why).
    interval_si, interval_datasheet : (float, float)
        The two-sided intervals at the fit's confidence.
    z : float
        The coefficient in units of its standard error.
    note : str
        Why a term is inactive or an upper limit.
    upper_limit : bool
        True for a term the fit found but does not report as a value (its interval (0, high) is then an
        upper limit): it rests on fewer than three taus (where it is a quarter of the model or more), or the
        data outside the fitted range fall significantly below its floor (``note`` says which taus).
    """

    name: str
    value: float
    sigma: float
    value_si: float
    sigma_si: float
    unit_si: str
    value_datasheet: float
    sigma_datasheet: float
    unit_datasheet: str
    tau_range: tuple[float, float] | None
    active: bool
    interval_si: tuple[float, float] = (math.nan, math.nan)
    interval_datasheet: tuple[float, float] = (math.nan, math.nan)
    z: float = math.nan
    note: str = ""
    upper_limit: bool = False

    def in_unit(self, unit: str) -> tuple[float, float, float]:
        """(value, low, high) in another unit of the same dimension (e.g. "ug/sqrt(Hz)" for a VRW).

        Parameters
        ----------
        unit : str
            A :mod:`fogbook.units` unit string.

        Returns
        -------
        (float, float, float)
            Value and interval in ``unit``.
        """
        f = _unit_factor(unit) if unit in _EXTRA_FACTORS else UNITS[check_choice(unit, "unit", tuple(UNITS))]
        lo, hi = self.interval_si
        return self.value_si / f, lo / f, hi / f

    def to_dict(self) -> dict:
        """Plain-JSON description (floats, strings, lists).

        Returns
        -------
        dict
            The fields by name.
        """
        return {"name": self.name, "active": self.active, "value_si": _num(self.value_si),
                "sigma_si": _num(self.sigma_si), "interval_si": [_num(v) for v in self.interval_si],
                "unit_si": self.unit_si, "value": _num(self.value_datasheet),
                "sigma": _num(self.sigma_datasheet), "interval": [_num(v) for v in self.interval_datasheet],
                "unit": self.unit_datasheet, "z": _num(self.z),
                "tau_range_s": None if self.tau_range is None else list(self.tau_range), "note": self.note,
                "upper_limit": self.upper_limit}


def _num(v: float):
    """A float for JSON (None for nan/inf)."""
    return float(v) if np.isfinite(v) else None


@dataclass(frozen=True)
class NoiseFit:
    """Result of :func:`fit_noise_terms` (Book §1.2.4).

    Attributes
    ----------
    terms : dict of str to TermEstimate
        Each candidate term.
    coefficients : dict of str to float
        The avar coefficients C_k (input units) of the model.
    markov_tc, sine_freq : float or None
        Correlation time (s) of a Markov term and frequency (Hz) of a sinusoid, when fitted.
    taus, weights : numpy.ndarray
        The taus fitted and their weights.
    chi2_reduced : float
        Reduced chi-square over ``tau_range``.
    rate_unit : str
        The input's rate unit.
    quantity : str
        "rate of turn" or "specific force".
    tau_range : (float, float)
        The (min, max) tau the model was fitted over and claims to describe.
    residuals : numpy.ndarray or None
        One per tau of the Allan result: the data minus the model in log(avar), in units of the estimator's
        standard deviation.
    all_taus, adev : numpy.ndarray or None
        Every tau of the Allan result and its deviation.
    describes : bool
        Whether the model describes the curve over ``tau_range`` (chi2_reduced <= the limit and no residual or
        term above the data by more than 3 sigma).
    dropped : dict or None
        Why terms were left out or are upper limits.
    message : str
        The warning text ("" when none): a disturbance or non-stationarity outside the fitted range.
    confidence : float
        Confidence of the terms' intervals.
    note : str
        A quiet remark (the sensor's filter roll-off at short tau, expected).
    left_out : tuple of dict
        The tau ranges outside the fit, each with "taus" (low, high) and "kind" ("roll-off", "disturbance" at
        short tau, "non-stationary" at long tau).
    """

    terms: dict[str, TermEstimate]
    coefficients: dict[str, float]
    markov_tc: float | None
    sine_freq: float | None
    taus: np.ndarray
    weights: np.ndarray
    chi2_reduced: float
    rate_unit: str
    quantity: str = "rate of turn"
    tau_range: tuple[float, float] = (math.nan, math.nan)
    residuals: np.ndarray | None = None
    all_taus: np.ndarray | None = None
    adev: np.ndarray | None = None
    describes: bool = True
    dropped: dict | None = None
    message: str = ""
    confidence: float = 0.95
    note: str = ""
    left_out: tuple = ()

    def __getitem__(self, name: str) -> TermEstimate:
        return self.terms[name]

    def term_avar(self, name: str, tau) -> np.ndarray:
        """Allan variance of one fitted term at ``tau`` (input units).

        Parameters
        ----------
        name : str
            The term.
        tau : array_like
            Cluster times (s).

        Returns
        -------
        numpy.ndarray
            Its Allan variance.
        """
        t = _tau(tau)
        c = self.coefficients[name]
        return c * _design_column(name, t, self.markov_tc, self.sine_freq)

    def model_avar(self, tau) -> np.ndarray:
        """Total fitted Allan variance at ``tau``.

        Parameters
        ----------
        tau : array_like
            Cluster times (s).

        Returns
        -------
        numpy.ndarray
            The model's Allan variance (input units squared).
        """
        return sum(self.term_avar(k, tau) for k in self.coefficients)

    def model_adev(self, tau) -> np.ndarray:
        """Total fitted Allan deviation at ``tau``.

        Parameters
        ----------
        tau : array_like
            Cluster times (s).

        Returns
        -------
        numpy.ndarray
            The model's Allan deviation (input units).
        """
        return np.sqrt(self.model_avar(tau))

    def table(self) -> str:
        """Fixed-format table of the terms in datasheet units with their intervals.

        Returns
        -------
        str
            The text.
        """
        lines = [f"term {'value':>11s} {'+/- 1 sigma':>11s}  {100 * self.confidence:.0f}% interval"
                 f"{'':13s} unit           tau range"]
        for t in self.terms.values():
            rng = "-" if t.tau_range is None else f"{t.tau_range[0]:.3g}-{t.tau_range[1]:.3g} s"
            lo, hi = t.interval_datasheet
            val = (f"{t.value_datasheet:11.4g}" if t.active else f"{'(limit)':>11s}" if t.upper_limit
                   else f"{'(none)':>11s}")
            sig = f"{t.sigma_datasheet:11.2g}" if t.active and np.isfinite(t.sigma_datasheet) else f"{'-':>11s}"
            iv = f"[{lo:9.3g}, {hi:9.3g}]" if t.active else f"< {hi:9.3g}{'':11s}" if np.isfinite(hi) else f"{'-':24s}"
            lines.append(f"{t.name:4s} {val} {sig}  {iv:24s} {t.unit_datasheet:14s} {rng}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The terms, the goodness of fit, why terms were dropped, and data against model per tau.

        Returns
        -------
        str
            The text.
        """
        lo, hi = self.tau_range
        head = (f"noise fit ({self.quantity}, data in {self.rate_unit}) over tau {lo:.3g}-{hi:.3g} s: "
                f"reduced chi2 {self.chi2_reduced:.2f}, "
                f"{'describes the curve' if self.describes else 'DOES NOT describe the curve'}")
        parts = [head, self.table()]
        for k, why in (self.dropped or {}).items():
            parts.append(f"  {k} left out: {why}")
        if self.message:
            parts.append(f"  warning: {self.message}")
        if self.note:
            parts.append(f"  note: {self.note}")
        if self.all_taus is not None:
            parts.append("   tau (s)     data adev    model adev   residual (sigma)")
            model = self.model_adev(self.all_taus)
            for t, a, m_, r in zip(self.all_taus, self.adev, model, self.residuals):
                mark = "" if lo <= t <= hi else "  (outside fit)"
                parts.append(f"{t:10.4g} {a:13.4g} {m_:13.4g} {r:10.2f}{mark}")
        return "\n".join(parts)

    def to_dict(self) -> dict:
        """Plain-JSON description of the fit.

        Returns
        -------
        dict
            The fit's fields and its terms' :meth:`TermEstimate.to_dict`.
        """
        return {"quantity": self.quantity, "rate_unit": self.rate_unit,
                "tau_range_s": [_num(v) for v in self.tau_range], "chi2_reduced": _num(self.chi2_reduced),
                "describes": self.describes, "confidence": self.confidence,
                "terms": {k: t.to_dict() for k, t in self.terms.items()},
                "dropped": dict(self.dropped or {}), "message": self.message, "note": self.note,
                "left_out": [{"taus_s": list(d["taus"]), "kind": d["kind"]} for d in self.left_out],
                "markov_tc_s": self.markov_tc, "sine_freq_hz": self.sine_freq}


def _design_column(name: str, t: np.ndarray, tc, f) -> np.ndarray:
    if name in _TERMS:
        return t ** _TERMS[name][0]
    if name == "markov":  # coefficient = 2 sigma^2 tc, column = g(t/tc)/t
        return _markov_shape(np.atleast_1d(t / tc)).reshape(t.shape) / t
    u = np.pi * f * t  # coefficient = A^2
    return np.sin(u) ** 4 / u**2


#: correlation length (in octaves of tau) of neighbouring log-avar estimates, by noise
#: exponent alpha: rho = exp(-|log2(tau_i/tau_j)| / l). Measured by Monte Carlo on
#: overlapping octave curves (white rate: rho 0.5, 0.2, 0.07 at 1, 2, 3 octaves; flicker rate
#: 0.7, 0.3, 0.1; rate random walk 0.87, 0.66, 0.46; white angle about 0.4 at any lag).
_CORRELATION_OCTAVES = {2: 1.5, 0: 1.4, -1: 2.0, -2: 5.0}


def _log_avar_correlation(taus: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Approximate correlation matrix of ln(avar_hat) between taus (see _CORRELATION_OCTAVES)."""
    ell = np.array([_CORRELATION_OCTAVES[int(a)] for a in alpha])
    d = np.abs(np.log2(taus[:, None] / taus[None, :]))
    return np.exp(-d / (0.5 * (ell[:, None] + ell[None, :])))


def _whitener(corr: np.ndarray) -> np.ndarray:
    """W with W R W' = I for a correlation matrix R (eigenvalues clipped at 1e-6)."""
    vals, vecs = np.linalg.eigh(corr)
    vals = np.maximum(vals, 1e-6)
    return (vecs / np.sqrt(vals)) @ vecs.T


def _log_stats(edf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation of ln(avar_hat / avar) for a chi-square estimate with edf nu:
    psi(nu/2) - ln(nu/2) and sqrt(psi'(nu/2)) (exact for avar_hat ~ avar chi2_nu / nu)."""
    half = np.asarray(edf, dtype=float) / 2.0
    return digamma(half) - np.log(half), np.sqrt(polygamma(1, half))


@dataclass(frozen=True)
class _Solution:
    names: tuple
    coef: np.ndarray       # C_k (input units)
    sigma: np.ndarray      # standard error of C_k
    chi2: float            # sum of squared residuals
    dof: int
    excess: float          # largest (model or any single term) - data, in sigma
    tc: float | None
    f: float | None

    @property
    def chi2_reduced(self) -> float:
        return self.chi2 / max(self.dof, 1)


def _solve(t, z, s, names, tc=None, f=None, W=None) -> _Solution:
    """Generalised least squares in log(avar): minimise |W r|^2, r = (z - ln sum_k C_k col_k(t)) / s, C >= 0.

    ``z`` is ln(avar) minus its small-edf bias, ``s`` its standard deviation, ``W`` the
    whitener of the correlation between neighbouring estimates (identity if None).
    Columns are scaled so that each term alone touches the data from below (coefficient
    1), which makes the problem well conditioned and independent of the data's unit.
    """
    W = np.eye(t.size) if W is None else W
    A = np.column_stack([_design_column(k, t, tc, f) for k in names])
    y = np.exp(z)
    scale = np.min(y[:, None] / A, axis=0)
    Bm = A * scale
    w = 1.0 / (y * s)
    p0, _ = nnls(Bm * w[:, None], y * w)
    p0 = np.maximum(p0, 1e-3)
    tiny = np.finfo(float).tiny

    def raw(p):
        return (z - np.log(np.maximum(Bm @ p, tiny))) / s

    def resid(p):
        return W @ raw(p)

    def jac(p):
        return W @ (-(Bm / np.maximum(Bm @ p, tiny)[:, None]) / s[:, None])

    p = _bounded_gauss_newton(resid, jac, p0)
    rw = resid(p)
    chi2 = float(rw @ rw)
    r = raw(p)
    dof = t.size - len(names)
    J = jac(p)
    cov = np.linalg.pinv(J.T @ J) * max(chi2 / max(dof, 1), 1.0)
    sig = np.sqrt(np.maximum(np.diag(cov), 0.0))
    terms_log = np.log(np.maximum(Bm * p, tiny))
    excess = float(max(np.max(-r), np.max((terms_log - z[:, None]) / s[:, None])))
    return _Solution(tuple(names), p * scale, sig * scale, chi2, dof, excess, tc, f)


def _bounded_gauss_newton(resid, jac, p: np.ndarray, iterations: int = 100) -> np.ndarray:
    """Minimise |resid(p)|^2 over p >= 0 by Gauss-Newton steps, each the non-negative least-squares
    solution of the linearised problem (min |J p' - (J p - r)|, p' >= 0), halved until the sum of
    squares decreases. Small problems (a few terms, tens of taus): much cheaper than a general
    trust-region solver, and every iterate stays feasible."""
    r = resid(p)
    f = float(r @ r)
    for _ in range(iterations):
        J = jac(p)
        target, _res = nnls(J, J @ p - r)
        step, t = target - p, 1.0
        while True:
            cand = p + t * step
            rc = resid(cand)
            fc = float(rc @ rc)
            if fc <= f or t < 1e-6:
                break
            t *= 0.5
        if fc > f:
            break
        done = f - fc <= 1e-10 * f + 1e-300 and t == 1.0
        p, r, f = cand, rc, fc
        if done or np.max(np.abs(t * step)) <= 1e-10 * (np.max(np.abs(p)) + 1e-300):
            break
    return p


def _solve_nonlinear(t, z, s, names, markov: bool, sinusoid: bool, W=None) -> _Solution:
    """:func:`_solve` with a Markov time constant and/or sinusoid frequency found by a
    grid search (25 points each) refined by Nelder-Mead."""
    if not (markov or sinusoid):
        return _solve(t, z, s, names, W=W)
    tc_grid = np.geomspace(t[0], t[-1], 25) if markov else [None]
    f_grid = np.geomspace(0.5 / t[-1], 0.5 / t[0], 25) if sinusoid else [None]
    best = min((_solve(t, z, s, names, tc, f, W) for tc in tc_grid for f in f_grid), key=lambda b: b.chi2)

    def unpack(v):
        return (math.exp(v[0]) if markov else None), (math.exp(v[-1]) if sinusoid else None)

    v0 = ([math.log(best.tc)] if markov else []) + ([math.log(best.f)] if sinusoid else [])
    opt = minimize(lambda v: _solve(t, z, s, names, *unpack(v), W).chi2, v0, method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-10 * max(best.chi2, 1e-300), "maxiter": 300})
    refined = _solve(t, z, s, names, *unpack(opt.x), W)
    return refined if refined.chi2 < best.chi2 else best


def _select_terms(t, z, s, names, significance, markov, sinusoid, W=None):
    """Backward elimination: refit without the least significant power-law term until every
    remaining coefficient is at least ``significance`` standard errors from zero.

    Returns the final solution, the dropped terms with their reason and, for each dropped
    term, the solution it was dropped from (for its upper limit)."""
    names = list(names)
    dropped, before = {}, {}
    while True:
        sol = _solve_nonlinear(t, z, s, names, markov, sinusoid, W)
        zs = np.where(sol.sigma > 0, sol.coef / np.where(sol.sigma > 0, sol.sigma, 1.0), np.inf)
        power = [i for i, k in enumerate(names) if k in _TERMS]
        if len(power) <= 1 and len(names) - len(power) == 0:
            return sol, dropped, before
        weakest = min(power, key=lambda i: zs[i]) if power else None
        if weakest is None or zs[weakest] >= significance:
            return sol, dropped, before
        k = names[weakest]
        dropped[k] = ("fitted at zero" if zs[weakest] < 0.05 else
                      f"coefficient {zs[weakest]:.1f} standard errors from zero (< {significance:g})"
                      ) + ": not supported by the data"
        before[k] = (sol, weakest)
        names.pop(weakest)


def _acceptable(sol: _Solution, max_chi2: float) -> bool:
    return sol.chi2_reduced <= max_chi2 and sol.excess <= 3.0


def fit_noise_terms(
    result: AllanResult,
    terms: Sequence[str] = ("Q", "N", "B", "K", "R"),
    *,
    markov: bool = False,
    sinusoid: bool = False,
    tau_range: tuple[float, float] | None = None,
    rate_unit: str | None = None,
    auto_range: bool = True,
    strict: bool = False,
    significance: float = 2.0,
    max_chi2: float = 3.0,
    confidence: float = 0.95,
    min_decades: float = 1.0,
    findings=None,
) -> NoiseFit:
    """Identify the noise terms of an Allan curve (Book §1.2.4).

    Model: sigma^2(tau) = sum_k C_k tau^k (k = -2..2 for Q, N, B, K, R; C_Q = 3Q^2,
    C_N = N^2, C_B = (2 ln2/pi) B^2, C_K = K^2/3, C_R = R^2/2), optionally with a Markov
    (eq. 1-14) and a sinusoid term.

    Fitted in log(avar), where the -1/2, 0, +1/2 slopes weigh alike: each point's residual
    is ln(avar_hat) - psi(nu/2) + ln(nu/2) - ln(model) divided by sqrt(psi'(nu/2)), the
    exact mean and spread of the log of a chi-square variance estimate with the point's
    equivalent degrees of freedom nu (EDF, from the noise identified at that tau), so a
    point from a handful of clusters weighs little and its skewness is accounted for.
    The coefficients are non-negative (Gauss-Newton steps solved by non-negative least squares).

    Which terms: backward elimination drops a power-law term whose coefficient is fewer
    than ``significance`` standard errors from zero (``dropped`` says so; its interval
    is then an upper limit). Which tau range: when the model does not describe the whole
    curve (reduced chi-square above ``max_chi2``, or the model or one of its terms more
    than 3 sigma above the data somewhere) and ``auto_range`` is on, the widest
    contiguous range of at least ``min_decades`` decades that it does describe is used
    and a :class:`FitWarning` names the taus left out; when none exists the fit over the
    whole range is returned with ``describes=False`` and a warning (``strict=True``
    raises :class:`FitError` instead).

    Graded messages: taus left out at the short end where the data lie below the model by a
    deficit that shrinks steadily toward longer tau (at least 10 % per octave, as a sensor's
    anti-alias or output filter makes it) are the expected roll-off, said once in ``note``; any
    other taus left out -- data above the model, a deficit that stays (a knock's extra "ARW"
    line above the sensor's), anything at the long end -- are a disturbance or a non-stationary
    record: a :class:`FitWarning` naming the tau range and, with ``findings`` (those of
    :func:`fogbook.data.check_record` for this channel), what the record check found there.

    Limits, not values: a term that rests on fewer than three fitted taus (where it makes up a
    quarter of the model or more), and a floor (bias instability, Markov) under which the data outside the fitted
    range fall by more than 3 sigma, are reported as upper limits (``upper_limit``, ``dropped``
    says why and which taus).

    Correlation: neighbouring overlapping estimates share data (correlation about 0.5 one
    octave apart for white rate noise, 0.9 for rate random walk); the residuals are whitened
    with an approximate correlation matrix, rho = exp(-octaves / l(alpha)) (generalised
    least squares), so the intervals are not too narrow.

    Intervals: from the Jacobian of the whitened residuals, scaled up by the reduced
    chi-square when it exceeds 1, at ``confidence`` (two-sided, normal in the avar
    coefficient); on 50 simulated records each term's 95 % interval held the truth in at
    least 45 (tests/test_allan_fit.py).

    Parameters
    ----------
    result : AllanResult
    terms : subset of "Q", "N", "B", "K", "R"
    markov, sinusoid : add a Markov / sinusoid term (no automatic tau range then).
    tau_range : (tau_min, tau_max) in s: fit only there (no automatic range).
    rate_unit : unit of the rate, needed when the result carries none
        (``allan_deviation(..., unit=...)``); must agree with it otherwise.
    findings : the record check's findings for this channel (``check_record(...).for_channel(name)``),
        named in the warning when taus are left out; None when the record was not checked.

    auto_range : bool
        Choose the tau range the model describes when it does not describe the whole curve.
    strict : bool
        Raise :class:`FitError` instead of warning when no range is described.
    significance : float
        Standard errors from zero below which a power-law term is dropped.
    max_chi2 : float
        Largest reduced chi-square a described range may have.
    confidence : float
        Two-sided probability of the terms' intervals.
    min_decades : float
        Shortest automatic tau range (decades).

    Returns
    -------
    NoiseFit
        The terms, the model and how well it describes the curve.

    Raises
    ------
    TypeError
        If ``result`` is not an AllanResult.
    ValueError
        For repeated or no terms, an Allan variance that is zero everywhere, too few points for the terms, or
        a ``rate_unit`` that disagrees with the result's.
    FitError
        With ``strict``, when no tau range is described.
    """
    if not isinstance(result, AllanResult):
        raise TypeError(f"result must be an AllanResult, got {type(result).__name__}")
    terms = tuple(terms)
    for t_ in terms:
        check_choice(t_, "terms", tuple(_TERMS))
    if len(set(terms)) != len(terms) or (not terms and not markov and not sinusoid):
        raise ValueError("terms must be distinct, and at least one term must be fitted")
    unit = _fit_unit(result, rate_unit)
    quantity = quantity_of_unit(unit)
    significance = check_positive(significance, "significance")
    max_chi2 = check_positive(max_chi2, "max_chi2")
    confidence = check_in_range(confidence, "confidence", 0.0, 1.0, inclusive=False)
    mask = result.avar > 0
    if not np.any(mask):
        raise ValueError("the Allan variance is zero at every tau (a constant record?): nothing to fit")
    if tau_range is not None:
        lo, hi = (check_positive(v, "tau_range") for v in tau_range)
        mask &= (result.taus >= lo) & (result.taus <= hi)
    names = list(terms) + (["markov"] if markov else []) + (["sine"] if sinusoid else [])
    bias, s_all = _log_stats(result.edf)
    z_all = np.log(np.where(result.avar > 0, result.avar, np.nan)) - bias
    idx = np.flatnonzero(mask)
    if idx.size < len(names) + 1:
        raise ValueError(f"{idx.size} Allan points cannot support {len(names)} terms; widen tau_range or use fewer terms")

    corr = _log_avar_correlation(result.taus, result.alpha)

    def fit_on(sel):
        W = _whitener(corr[np.ix_(sel, sel)])
        return _select_terms(result.taus[sel], z_all[sel], s_all[sel], names, significance, markov, sinusoid, W)

    def screen(sel):
        return _solve(result.taus[sel], z_all[sel], s_all[sel], names, W=_whitener(corr[np.ix_(sel, sel)]))

    chosen, message, note, left_out = idx, "", "", ()
    sol, dropped, before = fit_on(idx)
    if not _acceptable(sol, max_chi2):
        if auto_range and tau_range is None and not (markov or sinusoid):
            window = _best_window(result.taus[idx], lambda i, j: screen(idx[i:j]), lambda i, j: fit_on(idx[i:j]),
                                  len(names), max_chi2, min_decades)
            if window is not None:
                (i, j), (sol, dropped, before) = window
                chosen = idx[i:j]
                rolloff_from = None
                start = _rolloff_start(result, z_all, s_all, sol, chosen, idx, findings)
                if start is not None:  # skip the roll-off's 1/tau tail too, if the rest still supports the fit
                    trimmed = chosen[chosen >= start]
                    if trimmed.size >= max(len(names) + 2, 4) and trimmed.size < chosen.size:
                        refit = fit_on(trimmed)
                        if _acceptable(refit[0], max_chi2):
                            rolloff_from, chosen, (sol, dropped, before) = chosen[0], trimmed, refit
                message, note, left_out = _graded_messages(result, z_all, s_all, sol, chosen, idx, findings,
                                                           rolloff_from)
        if chosen is idx:
            message = (f"the noise model does not describe the Allan curve over tau "
                       f"{result.taus[idx[0]]:.3g}-{result.taus[idx[-1]]:.3g} s (reduced chi2 "
                       f"{sol.chi2_reduced:.1f}, worst residual {sol.excess:.1f} sigma)"
                       + (" nor over any range of a decade or more" if auto_range and tau_range is None
                          and not (markov or sinusoid) else "")
                       + ": the record is not a sum of the model's noise terms there (disturbed or "
                         f"non-stationary?); {_explain(findings)}; do not use these coefficients")
    describes = _acceptable(sol, max_chi2)
    if message:
        if strict:
            raise FitError(message)
        warnings.warn(message, FitWarning, stacklevel=2)
    return _make_fit(result, unit, quantity, names, sol, dropped, before, chosen, z_all, s_all,
                     describes, message, confidence, note=note, left_out=left_out,
                     considered=np.flatnonzero(result.avar > 0))


def _fit_unit(result: AllanResult, rate_unit: str | None) -> str:
    if rate_unit is not None:
        check_choice(rate_unit, "rate_unit", GYRO_UNITS + ACCEL_UNITS)
        if result.unit is not None and result.unit != rate_unit:
            raise ValueError(f"rate_unit {rate_unit!r} contradicts the unit {result.unit!r} stored in the Allan result")
        return rate_unit
    if result.unit is None:
        raise ValueError("the Allan result carries no unit: pass unit= to allan_deviation (e.g. 'rad/s', "
                         "'deg/h', 'm/s^2') or rate_unit= to fit_noise_terms; the coefficients depend on it")
    return result.unit


def _best_window(t, screen, fit, n_names: int, max_chi2: float, min_decades: float):
    """Widest contiguous [i, j) whose fit is acceptable (lowest chi2 among equally wide ones).

    ``screen(i, j)`` is one fit with every term (cheap); the windows it accepts (or nearly:
    fewer terms leave more degrees of freedom) get the full term selection ``fit(i, j)`` in
    order of their screened chi-square, and the first that passes is taken."""
    n = t.size
    for width in range(n - 1, max(n_names + 2, 4) - 1, -1):
        candidates = []
        for i in range(0, n - width + 1):
            j = i + width
            if math.log10(t[j - 1] / t[i]) < min_decades:
                continue
            quick = screen(i, j)
            if quick.chi2 / max(width - 1, 1) <= max_chi2 and quick.excess <= 3.0:
                candidates.append((quick.chi2, i, j))
        for _, i, j in sorted(candidates):
            out = fit(i, j)
            if _acceptable(out[0], max_chi2):
                return (i, j), out
    return None


#: a filter roll-off's deficit below the model shrinks by at least this factor per octave toward longer tau
_ROLLOFF_SHRINK = 0.9
#: without a record check, a roll-off may take the shortest tau down to no less than this fraction of the
#: model (an anti-alias filter at fs/20 or wider); a deeper deficit may be a knock's extra "ARW" line
_ROLLOFF_MIN_RATIO = 0.3


def _is_rolloff(taus, z_all, s_all, model, short, first, min_ratio: float = 0.0) -> bool:
    """True when the left-out short taus look like a filter roll-off: every point below the model (within
    1 sigma), the shortest by more than 3 sigma but not below ``min_ratio`` of it, and the deficit
    ln(model/data) shrinking toward longer tau by at least 10 % per octave (plus noise) from each point
    to the next, up to the first fitted tau."""
    pts = np.concatenate((short, [first]))
    r = (z_all[short] - np.log(model[short])) / s_all[short]
    if not (np.all(r < 1.0) and r[0] < -3.0):
        return False
    if math.exp((z_all[short[0]] - math.log(model[short[0]])) / 2.0) < min_ratio:
        return False
    deficit = -(z_all[pts] - np.log(model[pts])) / 2.0   # log adev deficit, > 0 below the model
    sd = s_all[pts] / 2.0
    for a, b in zip(range(pts.size - 1), range(1, pts.size)):
        octaves = math.log2(taus[pts[b]] / taus[pts[a]])
        if deficit[b] > _ROLLOFF_SHRINK**octaves * max(deficit[a], 0.0) + 2.0 * math.hypot(sd[a], sd[b]):
            return False
    return True


def _explain(findings) -> str:
    """What the record check found that may explain a disturbed Allan curve."""
    if findings is None:
        return ("check the record (fogbook.data.check_record) for knocks, spikes, steps, gaps and saturation "
                "before trusting any term")
    found = [f for f in findings if getattr(f, "severity", "warning") != "note"]
    if not found:
        return ("the record check found no knock, spike, step, gap or saturation that explains it: a disturbance "
                "of the test itself (vibration, motion, temperature)")
    items = [f"{f.kind} at samples {f.start}-{f.stop}" + (f" ({f.action})" if getattr(f, "action", "") else "")
             for f in found[:4]]
    more = f" and {len(found) - 4} more" if len(found) > 4 else ""
    return "the record check found: " + "; ".join(items) + more


def _rolloff_start(result, z_all, s_all, sol, chosen, idx, findings):
    """Where a fit past a filter roll-off should start: the first fitted tau at which the roll-off's tail,
    extrapolated as 1/tau from the last left-out tau, is below half a standard error of the Allan deviation
    (its deficit there pulls N down otherwise); None when the short taus left out are no roll-off."""
    taus = result.taus
    model = _model_from(sol, taus)
    short = idx[idx < chosen[0]]
    if not short.size or not _is_rolloff(taus, z_all, s_all, model, short, chosen[0],
                                         _ROLLOFF_MIN_RATIO if findings is None else 0.0):
        return None
    last = short[-1]
    deficit = max(-(z_all[last] - math.log(model[last])) / 2.0, 0.0)
    tail = deficit * taus[last] / taus[chosen]
    ok = np.flatnonzero(tail < 0.5 * s_all[chosen] / 2.0)
    return int(chosen[ok[0]]) if ok.size else int(chosen[-1])


def _graded_messages(result, z_all, s_all, sol, chosen, idx, findings, rolloff_from=None):
    """(loud message, quiet note, left_out) for the taus a windowed fit left out (see fit_noise_terms);
    ``rolloff_from`` the first tau index of the window before it was trimmed past a roll-off's tail."""
    taus = result.taus
    model = _model_from(sol, taus)
    r = (z_all - np.log(model)) / s_all
    short, long_ = idx[idx < chosen[0]], idx[idx > chosen[-1]]
    lo, hi = taus[chosen[0]], taus[chosen[-1]]
    note, loud, left_out = "", [], []
    if short.size:
        edge = chosen[0] if rolloff_from is None else rolloff_from
        head = short[short < edge]
        if rolloff_from is not None or _is_rolloff(taus, z_all, s_all, model, short, chosen[0],
                                                   _ROLLOFF_MIN_RATIO if findings is None else 0.0):
            k = head[0] if head.size else short[0]
            note = (f"below tau {taus[edge]:.3g} s the Allan curve lies under the model, by less the longer the tau "
                    f"({math.exp((z_all[k] - math.log(model[k])) / 2):.2f} of it at {taus[k]:.3g} s): the sensor's "
                    f"anti-alias/output filter roll-off, expected; the fit starts at {lo:.3g} s"
                    + (", past the roll-off's tail" if rolloff_from is not None else ""))
            left_out.append({"taus": (float(taus[short[0]]), float(taus[short[-1]])), "kind": "roll-off"})
        else:
            loud.append(short)
            left_out.append({"taus": (float(taus[short[0]]), float(taus[short[-1]])), "kind": "disturbance"})
    if long_.size:
        loud.append(long_)
        left_out.append({"taus": (float(taus[long_[0]]), float(taus[long_[-1]])), "kind": "non-stationary"})
    message = ""
    if loud:
        parts = []
        for sel in loud:
            w = sel[int(np.argmax(np.abs(r[sel])))]
            parts.append(f"{taus[sel[0]]:.3g}-{taus[sel[-1]]:.3g} s (residual {r[w]:+.1f} sigma at {taus[w]:.3g} s, "
                         f"data {'above' if r[w] > 0 else 'below'} the model)")
        message = (f"the noise model describes the Allan curve only over tau {lo:.3g}-{hi:.3g} s (reduced chi2 "
                   f"{sol.chi2_reduced:.2f}); it does not describe tau {' and '.join(parts)}: a disturbance or a "
                   f"non-stationary record, not the sensor's noise terms, dominates there; {_explain(findings)}; "
                   f"the coefficients hold for the fitted range only")
    return message, note, tuple(left_out)


def _model_from(sol: _Solution, tau: np.ndarray) -> np.ndarray:
    return sum(c * _design_column(k, tau, sol.tc, sol.f) for k, c in zip(sol.names, sol.coef))


#: fewer fitted taus than this where a term makes up at least _TERM_SHARE of the model: an upper limit
_MIN_TERM_TAUS = 3
_TERM_SHARE = 0.25
#: data this many sigma below a fitted floor outside the fitted range make the floor an upper limit
_UNDERCUT_SIGMA = 3.0


def _limit_reasons(k, c, t, share, result, z_all, s_all, considered, chosen, sol, zq):
    """Why term ``k`` (coefficient c) is an upper limit, and the data's bound on its coefficient."""
    reasons, bound = [], math.inf
    if k in ("B", "markov"):
        unused = np.setdiff1d(considered, chosen)
        if unused.size:
            col = _design_column(k, result.taus[unused], sol.tc, sol.f)
            rf = (z_all[unused] - np.log(c * col)) / s_all[unused]
            under = unused[rf < -_UNDERCUT_SIGMA]
            if under.size:
                col_u = _design_column(k, result.taus[under], sol.tc, sol.f)
                bound = float(np.min(np.exp(z_all[under] + zq * s_all[under]) / col_u))
                reasons.append(f"the data at tau {result.taus[under].min():.3g}-{result.taus[under].max():.3g} s, "
                               f"outside the fitted range, lie up to {-rf.min():.1f} sigma below its fitted "
                               f"{'floor' if k == 'B' else 'plateau'}")
    on = t[share >= _TERM_SHARE]
    if on.size < _MIN_TERM_TAUS:
        where = f" (tau {', '.join(f'{v:.3g}' for v in on)} s)" if on.size else ""
        reasons.append(f"it rests on {on.size} tau point{'s' if on.size != 1 else ''}{where} (where it makes up "
                       f"a quarter of the model or more), fewer than {_MIN_TERM_TAUS}: not a value")
    return reasons, bound


def _make_fit(result, unit, quantity, names, sol, dropped, before, chosen, z_all, s_all, describes,
              message, confidence, *, note="", left_out=(), considered=None) -> NoiseFit:
    t = result.taus[chosen]
    zq = float(ndtri(0.5 + confidence / 2.0))
    factor = UNITS[unit]
    model_t = _model_from(sol, t)
    coef = dict(zip(sol.names, map(float, sol.coef)))
    considered = chosen if considered is None else considered
    dropped = dict(dropped)
    estimates = {}
    for k in names:
        limit = False
        if k in coef:
            i = sol.names.index(k)
            c, sc = float(sol.coef[i]), float(sol.sigma[i])
            share = c * _design_column(k, t, sol.tc, sol.f) / model_t
            dom = t[share >= 0.5]
            rng = (float(dom.min()), float(dom.max())) if dom.size else None
            active, term_note = c > 0, ""
            c_lo, c_hi = max(c - zq * sc, 0.0), c + zq * sc
            if active:
                reasons, bound = _limit_reasons(k, c, t, share, result, z_all, s_all, considered, chosen, sol, zq)
                if reasons:
                    c_hi = min(c_hi, bound)
                    term_note = "upper limit: " + "; ".join(reasons)
                    dropped[k] = term_note
                    limit, active, c, sc, c_lo = True, False, 0.0, math.nan, 0.0
        else:  # dropped: value 0, upper limit from the fit it was dropped from
            prev, i = before[k]
            c, sc, rng, active, term_note = 0.0, math.nan, None, False, dropped[k]
            c_lo, c_hi = 0.0, float(prev.coef[i] + zq * prev.sigma[i])
        cf = _coef_factor(k, sol.tc)
        val = math.sqrt(c / cf)
        sig = sc / (2.0 * math.sqrt(cf * c)) if c > 0 and np.isfinite(sc) else math.nan
        lo_v, hi_v = math.sqrt(c_lo / cf), math.sqrt(c_hi / cf)
        unit_si, unit_ds = _TERM_UNITS[quantity][k]
        to_ds = factor / _unit_factor(unit_ds)
        estimates[k] = TermEstimate(
            name=k, value=val, sigma=sig, value_si=val * factor, sigma_si=sig * factor, unit_si=unit_si,
            value_datasheet=val * to_ds, sigma_datasheet=sig * to_ds, unit_datasheet=unit_ds,
            tau_range=rng, active=bool(active), interval_si=(lo_v * factor, hi_v * factor),
            interval_datasheet=(lo_v * to_ds, hi_v * to_ds), z=(c / sc) if sc > 0 else math.nan, note=term_note,
            upper_limit=limit)
    model_all = _model_from(sol, result.taus)
    residuals = (z_all - np.log(model_all)) / s_all
    weights = np.zeros(result.taus.size)
    weights[chosen] = 1.0 / s_all[chosen]
    return NoiseFit(terms=estimates, coefficients=coef, markov_tc=sol.tc, sine_freq=sol.f, taus=t,
                    weights=weights, chi2_reduced=float(sol.chi2_reduced), rate_unit=unit, quantity=quantity,
                    tau_range=(float(t[0]), float(t[-1])), residuals=residuals, all_taus=result.taus,
                    adev=result.adev, describes=bool(describes), dropped=dropped, message=message,
                    confidence=confidence, note=note, left_out=tuple(left_out))


def _coef_factor(k: str, tc: float | None) -> float:
    """c in C_k = c * param^2 (Markov: the process standard deviation; sinusoid: amplitude)."""
    if k in _TERMS:
        return _TERMS[k][1]
    return 2.0 * tc if k == "markov" else 1.0


@dataclass(frozen=True)
class SlopeReadoff:
    """Graphical read-off of the noise terms (Book §1.2.2).

    Attributes
    ----------
    values : dict of str to float
        Q, N, B, K, R in the input's unit system (like :attr:`TermEstimate.value`); nan for an absent term.
    tau_used : dict of str to (float, float) or None
        The (min, max) tau of the points whose local slope matched each term's (None when no part of the
        curve has that slope: the term is absent).
    """

    values: dict[str, float]
    tau_used: dict[str, tuple[float, float] | None]


#: term -> (slope of adev, tau at which the asymptote equals the coefficient)
_READOFF = {"Q": (-1.0, math.sqrt(3.0)), "N": (-0.5, 1.0), "K": (0.5, 3.0), "R": (1.0, math.sqrt(2.0))}


def slope_readoff(result: AllanResult, *, slope_tol: float = 0.15) -> SlopeReadoff:
    """Read Q, N, K, R, B off the Allan curve by its slopes (Book §1.2.2).

    For each term the points whose local log-log slope is within ``slope_tol`` of
    the term's slope (-1, -1/2, +1/2, +1) define its asymptote
    log adev = s log tau + c (c averaged over those points); the coefficient is the
    asymptote at tau = sqrt(3) (Q), 1 (N), 3 (K), sqrt(2) (R) seconds. B is the
    minimum of the curve divided by 0.664. Terms with no matching points are nan.

    Parameters
    ----------
    result : AllanResult
        The Allan curve.
    slope_tol : float
        Largest difference of a point's local slope from the term's.

    Returns
    -------
    SlopeReadoff
        The read-off values.

    Raises
    ------
    TypeError
        If ``result`` is not an AllanResult.
    """
    if not isinstance(result, AllanResult):
        raise TypeError(f"result must be an AllanResult, got {type(result).__name__}")
    slope_tol = check_positive(slope_tol, "slope_tol")
    lt, ls = np.log(result.taus), np.log(result.adev)
    local = np.gradient(ls, lt) if lt.size > 1 else np.zeros(1)
    values, used = {}, {}
    for k, (s, tstar) in _READOFF.items():
        sel = np.abs(local - s) <= slope_tol
        if not np.any(sel):
            values[k], used[k] = math.nan, None
            continue
        c = float(np.mean(ls[sel] - s * lt[sel]))
        values[k] = math.exp(c + s * math.log(tstar))
        used[k] = (float(result.taus[sel].min()), float(result.taus[sel].max()))
    i = int(np.argmin(result.adev))
    values["B"] = float(result.adev[i] / BIAS_INSTABILITY_FACTOR)
    used["B"] = (float(result.taus[i]), float(result.taus[i]))
    return SlopeReadoff(values=values, tau_used=used)



# ----------------------------------------------------------------------------- IMU noise report
#: datasheet unit of a bias stability per quantity
_STABILITY_UNIT = {"rate of turn": "deg/h", "specific force": "ug"}


@dataclass(frozen=True)
class AxisNoise:
    """Noise analysis of one sensor axis: the Allan curve, the fit, the GJB bias stabilities.

    Attributes
    ----------
    name : str
        The axis ("gyro_x", ...).
    quantity : str
        "rate of turn" or "specific force".
    unit : str
        Unit of the data.
    allan : AllanResult
        The Allan curve.
    fit : NoiseFit
        The fitted noise terms.
    bias_stability_10s, bias_stability_100s : float
        GJB 2426A bias stabilities in ``stability_unit``; nan when the record is shorter than two windows.
    stability_unit : str
        deg/h for a gyro, ug for an accelerometer.
    findings : tuple
        The record check's findings for this axis (:func:`fogbook.data.check_record`).
    excluded : int
        Samples left out.
    breaks : tuple of int
        Sample indices where a new stretch began (gaps, steps).
    """

    name: str
    quantity: str
    unit: str
    allan: AllanResult
    fit: NoiseFit
    bias_stability_10s: float
    bias_stability_100s: float
    stability_unit: str
    findings: tuple = ()
    excluded: int = 0
    breaks: tuple = ()

    @property
    def trusted(self) -> bool:
        """False when a finding of severity "error" (a unit or kind that looks wrong) concerns this axis."""
        return not any(f.severity == "error" and f.kind in ("unit", "kind", "dead") for f in self.findings)

    def to_dict(self) -> dict:
        """Plain-JSON description of the axis (curve, fit, stabilities, findings).

        Returns
        -------
        dict
            The fields by name.
        """
        a = self.allan
        return {"name": self.name, "quantity": self.quantity, "unit": self.unit, "trusted": self.trusted,
                "excluded_samples": int(self.excluded), "breaks": [int(b) for b in self.breaks],
                "findings": [f.to_dict() for f in self.findings],
                "allan": {"tau_s": a.taus.tolist(), "adev": a.adev.tolist(), "ci_low": a.ci_low.tolist(),
                          "ci_high": a.ci_high.tolist(), "edf": a.edf.tolist(), "alpha": a.alpha.tolist(),
                          "confidence": a.confidence, "overlapping": a.overlapping},
                "fit": self.fit.to_dict(),
                "bias_stability": {"unit": self.stability_unit, "10s": _num(self.bias_stability_10s),
                                   "100s": _num(self.bias_stability_100s)}}


@dataclass(frozen=True)
class ImuNoiseReport:
    """Per-axis Allan curves, fitted noise terms with intervals and GJB bias stabilities.

    ``table()`` is fixed-format text, ``to_dict()`` plain Python (no DataFrame), ``to_json()`` the same as
    JSON; the figure is :func:`fogbook.viz.allan.plot_noise_report`.

    Attributes
    ----------
    axes : tuple of AxisNoise
        One per analysed axis.
    fs : float
        The sampling rate analysed (Hz).
    n_samples : int
        Samples in the record.
    source : str
        Where the record came from (a file name).
    check : fogbook.recordcheck.RecordCheck or None
        The record check, when run.
    skipped : tuple of (str, str)
        Channels not analysed, with why.
    """

    axes: tuple[AxisNoise, ...]
    fs: float
    n_samples: int
    source: str = ""
    check: RecordCheck | None = None
    skipped: tuple = ()

    def __getitem__(self, name: str) -> AxisNoise:
        for a in self.axes:
            if a.name == name:
                return a
        raise KeyError(f"no axis {name!r}; axes: {[a.name for a in self.axes]}")

    def table(self) -> str:
        """Fixed-format text: the record, the check's findings and each axis's terms and stabilities.

        Returns
        -------
        str
            The text.
        """
        lines = [f"IMU noise report{' of ' + self.source if self.source else ''}: {self.n_samples} samples at "
                 f"{self.fs:g} Hz ({self.n_samples / self.fs:.0f} s)"]
        if self.check is not None:
            if self.check.fs_declared is not None and abs(self.check.fs_declared / self.fs - 1.0) > 0.005:
                lines[0] += f", analysed at the time stamps' rate (declared {self.check.fs_declared:g} Hz)"
            record_wide = [f for f in self.check if f.channel is None]
            lines.append("record check: " + ("nothing found" if not len(self.check) else
                                             f"{len(self.check)} finding(s)"))
            lines.extend("  " + f.line() for f in record_wide)
        for name, why in self.skipped:
            lines.append(f"\n{name}: not analysed -- {why}")
        for a in self.axes:
            f = a.fit
            lines.append(f"\n{a.name} ({a.quantity}): fit over tau {f.tau_range[0]:.3g}-{f.tau_range[1]:.3g} s, "
                         f"reduced chi2 {f.chi2_reduced:.2f}"
                         f"{'' if f.describes else ' -- the model does NOT describe this curve'}"
                         + (f"; {a.excluded} samples left out" if a.excluded else "")
                         + (f"; {len(a.breaks)} break(s)" if a.breaks else ""))
            if not a.trusted:
                lines.append("  ** NOT TRUSTED: the record check says the unit or kind looks wrong (below); "
                             "these terms are wrong if it is **")
            lines.extend("  check: " + g.line() for g in a.findings if g.channel is not None)
            lines.extend("  " + ln for ln in f.table().splitlines())
            if a.quantity == "specific force" and "N" in f.terms and f["N"].active:
                v, lo, hi = f["N"].in_unit("ug/sqrt(Hz)")
                lines.append(f"  N    {v:11.4g} ug/sqrt(Hz)  [{lo:.3g}, {hi:.3g}]  (velocity random walk)")
            for k, why in (f.dropped or {}).items():
                lines.append(f"  {k} left out: {why}")
            if f.message:
                lines.append(f"  warning: {f.message}")
            if f.note:
                lines.append(f"  note: {f.note}")
            lines.append(f"  bias stability (GJB 2426A, 1 sigma): 10 s {a.bias_stability_10s:.4g}, "
                         f"100 s {a.bias_stability_100s:.4g} {a.stability_unit}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The same as :meth:`table`.

        Returns
        -------
        str
            The text.
        """
        return self.table()

    def to_dict(self) -> dict:
        """Plain Python description of the report (no DataFrame).

        Returns
        -------
        dict
            Source, rate, samples, check, skipped channels and axes.
        """
        return {"source": self.source, "fs_hz": self.fs, "n_samples": self.n_samples,
                "check": None if self.check is None else self.check.to_dict(),
                "skipped": [{"name": n, "why": w} for n, w in self.skipped],
                "axes": [a.to_dict() for a in self.axes]}

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as JSON.

        Parameters
        ----------
        indent : int or None
            JSON indentation.

        Returns
        -------
        str
            The JSON text.
        """
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)


def _record_columns(record):
    """(name, data column, unit) for every axis of an IMU or CSV record (a time column is not an axis)."""
    chans, getters, fs, _t = record_channels(record)
    return [(c.name, g(), c.unit) for c, g in zip(chans, getters)], fs


def analyse_axis(name: str, data, fs: float, unit: str, *, overlapping: bool = True, taus="octave",
                 terms: Sequence[str] = ("Q", "N", "B", "K", "R"), confidence: float = 0.683,
                 overwrite: bool = False, valid=None, breaks: Sequence[int] = (), findings=None) -> AxisNoise:
    """Allan curve, noise fit and GJB bias stabilities of one axis (see :func:`imu_noise_report`).

    Fit warnings are kept in the fit's ``message``, not emitted. With ``overwrite`` the
    (float64, 1-D) ``data`` is used as the working array and destroyed (not with ``valid`` or
    ``breaks``). ``valid`` (bool per sample), ``breaks`` (sample indices where a new stretch begins)
    and ``findings`` come from :func:`fogbook.data.check_record`: the Allan sums and the bias
    stabilities leave the invalid samples out and never straddle a break, and the fit's messages
    name the findings.

    Parameters
    ----------
    name : str
        The axis name.
    data : (N,) array_like
        The axis's samples (rate or specific force).
    fs : float
        Sampling rate (Hz).
    unit : str
        Unit of ``data``.
    overlapping : bool
        Overlapping Allan estimator.
    taus : str, int or array_like
        Cluster times (:func:`averaging_factors`).
    terms : sequence of str
        Candidate power-law terms of the fit.
    confidence : float
        Probability of the Allan intervals.
    overwrite : bool
        Use ``data`` as the working array.
    valid : (N,) bool array_like, optional
        Samples to use.
    breaks : sequence of int
        Sample indices where a new stretch begins.
    findings : sequence, optional
        The record check's findings for this axis.

    Returns
    -------
    AxisNoise
        The axis's analysis.
    """
    quantity = quantity_of_unit(unit)
    n = np.shape(data)[0]
    stab_unit = _STABILITY_UNIT[quantity]
    to_ds = UNITS[unit] / UNITS[stab_unit]
    masked = valid is not None or len(breaks)
    n_used = n if valid is None else int(np.count_nonzero(valid))
    stab = []
    for w in (10.0, 100.0):
        try:
            stab.append(bias_stability(data, fs, w, valid=valid, breaks=breaks) * to_ds
                        if n_used / fs >= 2 * w else math.nan)
        except ValueError:
            stab.append(math.nan)
    res = allan_deviation(data, fs, taus, overlapping, unit=unit, confidence=confidence,
                          overwrite=overwrite and not masked, valid=valid, breaks=tuple(breaks))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        fit = fit_noise_terms(res, terms, findings=None if findings is None else tuple(findings))
    return AxisNoise(name=name, quantity=quantity, unit=unit, allan=res, fit=fit, bias_stability_10s=stab[0],
                     bias_stability_100s=stab[1], stability_unit=stab_unit,
                     findings=() if findings is None else tuple(findings), excluded=n - n_used,
                     breaks=tuple(int(b) for b in breaks))


def _strict_refusal(check: RecordCheck) -> None:
    """Raise RecordError listing the check's warnings and errors (``strict=True``)."""
    problems = check.problems
    if problems:
        raise RecordError("the record check found problems (strict=True refuses to analyse the record):\n"
                          + "\n".join("  " + f.line() for f in problems))


def imu_noise_report(record, *, overlapping: bool = True, taus="octave",
                     terms: Sequence[str] = ("Q", "N", "B", "K", "R"), confidence: float = 0.683,
                     source: str = "", check: bool = True, strict: bool = False, ranges=None) -> ImuNoiseReport:
    """Noise report of every axis of an IMU record (Book §1.2): gyros and accelerometers.

    ``record`` is an IMU record with increments (``fogbook.data.ImuRecord``,
    ``fogbook.sim.ImuData``: gyros in rad/s, accelerometers in m/s^2) or a rate record
    with ``rates`` (n, k), ``fs`` and ``unit`` (``fogbook.data.read_imu_csv``). The record is
    checked first (:func:`fogbook.data.check_record`: time stamps, gaps, saturation, knocks, spikes,
    steps, dead channels, the plausibility of each unit; ``ranges`` the output ranges): the analysis
    runs at the time stamps' sampling rate, leaves out what the check excluded (knocks, saturated
    runs, spikes, the scattered outliers of a contaminated record), never lets a cluster pair straddle
    a gap or a step, and skips dead channels; every finding is in the report with what was done about
    it. ``strict=True`` refuses (:class:`RecordError`) a record with any warning or error instead;
    ``check=False`` analyses the record as it is. Per axis: the Allan deviation with chi-square
    intervals at ``confidence``, the fitted noise terms with intervals (:func:`fit_noise_terms`, terms
    and tau range chosen from the data), and the GJB 2426A bias stability at 10 s and 100 s. A
    :class:`FitWarning` names the axes whose curve the model does not describe over the whole tau
    range (a filter roll-off at short tau is only a note).

    Parameters
    ----------
    record : ImuRecord, ImuData or rate record
        The record (see above).
    overlapping : bool
        Overlapping Allan estimator.
    taus : str, int or array_like
        Cluster times (:func:`averaging_factors`).
    terms : sequence of str
        Candidate power-law terms of the fit.
    confidence : float
        Probability of the Allan intervals.
    source : str
        Where the record came from, for the report.
    check : bool
        Run the record check first.
    strict : bool
        Refuse a record the check finds a problem in.
    ranges : mapping or sequence, optional
        Output ranges of the sensors (samples at them are saturation).

    Returns
    -------
    ImuNoiseReport
        The report.

    Raises
    ------
    ValueError
        If the record has no gyro or accelerometer column, or no channel can be analysed.
    RecordError
        With ``strict``, for a record the check finds a problem in.
    """
    chans, getters, fs, t = record_channels(record)
    if not chans:
        raise ValueError("record has no gyro or accelerometer column to analyse")
    rc = None
    if check:
        fs_decl = declared_fs(record, fs, t)
        rc = check_columns(chans, lambda i: getters[i](), int(np.shape(getters[0]())[0]), fs_decl, t=t,
                           ranges=ranges)
        if strict:
            _strict_refusal(rc)
        fs = rc.fs
    axes, skipped = [], []
    for c, get in zip(chans, getters):
        if rc is not None and c.name in rc.skip:
            skipped.append((c.name, "; ".join(f.message for f in rc.for_channel(c.name) if f.kind == "dead")))
            continue
        kw = {} if rc is None else dict(valid=rc.valid(c.name), breaks=rc.breaks_for(c.name),
                                        findings=rc.for_channel(c.name))
        axes.append(analyse_axis(c.name, get(), fs, c.unit, overlapping=overlapping, taus=taus, terms=terms,
                                 confidence=confidence, **kw))
    if not axes:
        raise ValueError("no channel of the record can be analysed: " + "; ".join(f"{n}: {w}" for n, w in skipped))
    partial = [a.name for a in axes if a.fit.message]
    if partial:
        warnings.warn(f"the noise model describes only part of the Allan curve (or none) for: {', '.join(partial)};"
                      " see each axis's fit message", FitWarning, stacklevel=2)
    return ImuNoiseReport(axes=tuple(axes), fs=fs, n_samples=int(np.shape(getters[0]())[0]), source=source,
                          check=rc, skipped=tuple(skipped))
