"""Input validation shared by every public fogbook function.

Each helper returns the cleaned value and raises ``TypeError`` (wrong kind of
object) or ``ValueError`` (right kind, wrong value) with a message that names the
argument and says what was expected, so a bad call never yields a silent wrong
number.
"""
from __future__ import annotations

import numbers
from typing import Sequence

import numpy as np

__all__ = [
    "as_array",
    "as_vectors",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_int",
    "check_in_range",
    "check_choice",
    "sample_interval",
]


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Check that an array holds no NaN or inf.

    Parameters
    ----------
    arr : numpy.ndarray
        The array to check.
    name : str
        Argument name used in the error message.

    Returns
    -------
    numpy.ndarray
        ``arr`` unchanged.

    Raises
    ------
    ValueError
        If ``arr`` holds NaN or inf (the message counts them).
    """
    if not np.isfinite(arr).all():
        bad = np.size(arr) - np.count_nonzero(np.isfinite(arr))
        raise ValueError(f"{name} must be finite; it holds {bad} NaN or inf value(s)")
    return arr


def as_array(
    x,
    name: str,
    *,
    ndim: int | Sequence[int] | None = None,
    shape: Sequence[int | None] | None = None,
    min_len: int | None = None,
    finite: bool = True,
    dtype=float,
) -> np.ndarray:
    """Convert ``x`` to a numpy array of ``dtype`` and check it.

    Parameters
    ----------
    x : array_like
        The value given by the caller.
    name : str
        Argument name used in error messages.
    ndim : int or sequence of int, optional
        Allowed number(s) of dimensions.
    shape : sequence of int or None, optional
        Required trailing shape; ``None`` entries match any length. ``(None, 3)``
        means "an (n, 3) array"; a leading ``...`` is implied if ``ndim`` is None.
    min_len : int, optional
        Minimum length of the first axis.
    finite : bool
        Reject NaN and inf (default).
    dtype : numpy dtype, optional
        The array's dtype (default float); complex input is refused unless ``dtype`` is complex.

    Returns
    -------
    numpy.ndarray
        The checked array (no copy when ``x`` already is one of ``dtype``).

    Raises
    ------
    TypeError
        If ``x`` is None, text, complex for a real ``dtype``, or not numeric.
    ValueError
        If its dimensions, trailing shape or length are not the ones asked for, or it holds NaN/inf.
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be numeric array-like, got {type(x).__name__}")
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric array-like ({exc})") from None
    # text would be parsed ("1.5" -> 1.5) and complex values silently lose their imaginary part
    if raw.dtype.kind in "USV" or (raw.dtype.kind == "c" and np.dtype(dtype).kind != "c"):
        raise TypeError(f"{name} must be real numeric array-like, got {raw.dtype.name} values")
    try:
        arr = raw.astype(dtype, copy=False)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric array-like ({exc})") from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, numbers.Integral) else tuple(ndim)
        if arr.ndim not in allowed:
            want = " or ".join(f"{d}-D" for d in allowed)
            raise ValueError(f"{name} must be {want}, got shape {arr.shape}")
    if shape is not None:
        shape = tuple(shape)
        tail = arr.shape[arr.ndim - len(shape):] if arr.ndim >= len(shape) else None
        ok = tail is not None and all(s is None or s == t for s, t in zip(shape, tail))
        if not ok:
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            prefix = "" if ndim is not None else "(..., ) "
            raise ValueError(f"{name} must have shape {prefix}{want}, got {arr.shape}")
    if min_len is not None:
        n = arr.shape[0] if arr.ndim else 0
        if n < min_len:
            raise ValueError(f"{name} needs at least {min_len} samples, got {n}")
    if finite and arr.dtype.kind in "fc":
        check_finite(arr, name)
    return arr


def as_vectors(x, name: str, size: int = 3) -> np.ndarray:
    """Return ``x`` as a finite float array of shape ``(..., size)``.

    Parameters
    ----------
    x : array_like
        One vector or a stack of vectors.
    name : str
        Argument name used in error messages.
    size : int, optional
        The length of each vector (default 3).

    Returns
    -------
    numpy.ndarray
        Shape ``(..., size)``, float.
    """
    return as_array(x, name, shape=(size,))


def _scalar(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 0:
        raise TypeError(f"{name} must be a scalar, got shape {arr.shape}")
    v = float(arr)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def check_positive(value, name: str) -> float:
    """Return ``value`` as a float after checking it is a finite real number > 0.

    Parameters
    ----------
    value : float
        The number given by the caller (a real scalar, not a bool).
    name : str
        Argument name used in error messages.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not a real scalar.
    ValueError
        If it is NaN, inf or not > 0.
    """
    v = _scalar(value, name)
    if v <= 0:
        raise ValueError(f"{name} must be > 0, got {v}")
    return v


def check_nonnegative(value, name: str) -> float:
    """Return ``value`` as a float after checking it is a finite real number >= 0.

    Parameters
    ----------
    value : float
        The number given by the caller (a real scalar, not a bool).
    name : str
        Argument name used in error messages.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not a real scalar.
    ValueError
        If it is NaN, inf or not >= 0.
    """
    v = _scalar(value, name)
    if v < 0:
        raise ValueError(f"{name} must be >= 0, got {v}")
    return v


def check_in_range(value, name: str, lo: float, hi: float, *, inclusive: bool = True) -> float:
    """Return ``value`` as a float after checking ``lo <= value <= hi`` (or strict).

    Parameters
    ----------
    value : float
        The number given by the caller.
    name : str
        Argument name used in error messages.
    lo, hi : float
        The bounds.
    inclusive : bool, optional
        Whether the bounds themselves are allowed (default True).

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not a real scalar.
    ValueError
        If it is not finite or outside the range.
    """
    v = _scalar(value, name)
    ok = lo <= v <= hi if inclusive else lo < v < hi
    if not ok:
        br = "[]" if inclusive else "()"
        raise ValueError(f"{name} must be in {br[0]}{lo}, {hi}{br[1]}, got {v}")
    return v


def check_int(value, name: str, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int after checking it is an integer (>= ``minimum``).

    Parameters
    ----------
    value : int
        The number given by the caller (an integral type, not a bool).
    name : str
        Argument name used in error messages.
    minimum : int, optional
        The smallest value allowed.

    Returns
    -------
    int
        ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not an integer.
    ValueError
        If it is below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {v}")
    return v


def check_choice(value, name: str, choices: Sequence[str]) -> str:
    """Check that ``value`` is one of ``choices``.

    Parameters
    ----------
    value : str
        The value given by the caller.
    name : str
        Argument name used in the error message.
    choices : sequence of str
        The allowed values.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ValueError
        If ``value`` is not among ``choices`` (the message lists them).
    """
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}; got {value!r}")
    return value


def sample_interval(fs=None, dt=None, *, name_fs: str = "fs", name_dt: str = "dt") -> float:
    """Return the sample interval in seconds from exactly one of ``fs`` (Hz) or ``dt`` (s).

    Parameters
    ----------
    fs : float, optional
        Sampling rate, Hz.
    dt : float, optional
        Sample interval, s.
    name_fs, name_dt : str, optional
        The caller's names of the two arguments, for the error messages.

    Returns
    -------
    float
        The sample interval, s.

    Raises
    ------
    ValueError
        If both or neither are given, or the given one is not > 0.
    """
    if (fs is None) == (dt is None):
        raise ValueError(f"give exactly one of {name_fs} (sampling rate, Hz) or {name_dt} (sample interval, s)")
    if fs is not None:
        return 1.0 / check_positive(fs, name_fs)
    return check_positive(dt, name_dt)
