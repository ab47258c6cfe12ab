"""Exercise checkers: tell a student right, wrong, or close-but-check-your-units.

Each exercise of ``notebooks/exercises/`` has an id such as ``"ch1.read-arw"``; a student calls
:func:`check` with an answer and gets :class:`Feedback` without the answer being revealed::

    >>> from fogbook.book.exercises import check
    >>> check("ch1.allan-white", "0.19 deg/h")          # doctest: +SKIP
    Feedback(status='right', ...)

An answer is a number in SI (rad, s, m, m/s², rad/√s …), a string ``"<number> <unit>"``
(``"0.01 deg/sqrt(h)"``, ``"12.4 deg/hr"``, ``"590 us"``, ``"2/3"``) or, for a vector, a list or array
(``"[0, 12.4, 8.5] deg/h"``); :mod:`fogbook.book.answers` holds the reading rules. :func:`show` prints
any of these in a chosen unit and never fails, so answer cells can print whatever a student assigned.

Inputs and keys
---------------
Every exercise sheet (one notebook, e.g. ``"ch1"``) states its inputs in locked *given* cells: a
:class:`Sheet` holds the self-study values (:attr:`Sheet.defaults`), draws a graded course's own
values (:meth:`Sheet.draw`) and writes the given cells for either (:meth:`Sheet.given_source`). The
expected value of an exercise is computed by the library from the inputs (never typed in), so it stays
right when an algorithm is corrected. :attr:`Exercise.expected` is the key of the *self-study* inputs
only: it is formative feedback, readable by anyone. A graded course (``fogbook course init``) draws
other inputs, and its hidden tests hold their own keys, which this package cannot give.

Verdicts
--------
``right``
    within the exercise's tolerance of the expected value (an angle modulo 360° where the exercise is a
    direction; either sign where the sign is a convention, as for a coning drift);
``sign``
    right in size, wrong in sign (the message names the sign convention);
``check-units``
    wrong as given, but the number would be right read in another unit of the same quantity
    (a bare number typed in °/h where SI was meant, say), or the unit is not one of this
    quantity's units;
``close``
    within three times the tolerance: a rounding or read-off slip, worth a second look;
``unreadable``
    not an answer this exercise can read: None, a type that is not a number, text without a number,
    or the wrong number of values (the message says what is expected);
``wrong``
    anything else.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import brentq

from .. import arw, attitude, earth, fault, filters, ins_errors, northfinder, rotation, timeseries, units
from ..allan import avar_arw, avar_bias_instability_flat, avar_rrw
from ..allan import AllanResult, allan_deviation
from ..sim.errors import FogSpec, simulate_gyro_error
from ..sim.fog import FogDesign
from ..language import language
from .answers import feedback_text, judge, read_answer

__all__ = ["Exercise", "Feedback", "Sheet", "EXERCISES", "SHEETS", "READOFF_GYRO", "STATUSES", "QUANTITY_UNITS",
           "check", "describe", "show", "format_answer", "parse_answer", "exercise", "readoff_curve",
           "nf_readings_deg_h", "unit_factors"]

STATUSES = ("right", "sign", "close", "check-units", "unreadable", "wrong")

#: units of each kind of quantity an exercise can ask for (the first is SI)
QUANTITY_UNITS: dict[str, tuple[str, ...]] = {
    "angle": ("rad", "mrad", "urad", "deg", "arcmin", "arcsec"),
    "rate": ("rad/s", "deg/s", "deg/h"),
    "arw": ("rad/sqrt(s)", "deg/sqrt(h)", "deg/h/sqrt(Hz)"),
    "time": ("s", "ms", "us", "min", "h"),
    "acceleration": ("m/s^2", "g", "mg", "ug"),
    "dimensionless": ("1",),
}
#: SI names fogbook.units does not list: identities and SI prefixes of the SI unit, not conversions
#: (every conversion factor lives in fogbook.units)
_SI_NAMES = {"rad/sqrt(s)": 1.0, "1": 1.0, "mrad": 1e-3, "urad": 1e-6, "ms": 1e-3, "us": 1e-6}


def _factor(unit: str) -> float:
    return _SI_NAMES[unit] if unit in _SI_NAMES else units.UNITS[unit]


def unit_factors(quantity: str) -> dict[str, float]:
    """``{unit: SI factor}`` of ``quantity``'s units, SI first (what :func:`read_answer` accepts).

    Parameters
    ----------
    quantity : str
        A key of :data:`QUANTITY_UNITS`.

    Returns
    -------
    dict of str to float
        The factors.
    """
    return {u: _factor(u) for u in QUANTITY_UNITS[quantity]}


def _quantity_of(unit: str) -> str | None:
    for quantity, names in QUANTITY_UNITS.items():
        if unit in names:
            return quantity
    return None


@dataclass(frozen=True)
class Feedback:
    """What :func:`check` tells the student (``bool(feedback)`` is True only when right).

    Attributes
    ----------
    exercise : str
        The exercise id.
    status : str
        "right", "sign", "close", "wrong" or "unreadable".
    message : str
        The text shown.
    """

    exercise: str
    status: str
    message: str

    def __bool__(self) -> bool:
        return self.status == "right"

    def __str__(self) -> str:
        return f"[{self.status}] {self.message}"


@dataclass(frozen=True)
class Exercise:
    """One checked exercise.

    Attributes
    ----------
    id : str
        "ch1.read-arw"-style identifier.
    notebook : str
        The chapter notebook the exercise belongs to.
    question : str
        The question as the student reads it.
    quantity : str
        A key of :data:`QUANTITY_UNITS` (which units an answer may use).
    compute : callable
        ``compute(inputs)`` returns the expected value in SI (a number, or a vector) from its sheet's inputs.
    rel_tol : float
        Accepted relative error, in (0, 1) (read-off exercises get 10–15 %, computed ones 1–2 %).
    hint : str
        A hint shown with a wrong answer.
    sheet : str
        The exercise notebook (:data:`SHEETS`).
    answer : str
        The variable the answer cell assigns.
    size : int or callable
        Number of values of a vector answer, or ``size(inputs)``.
    abs_tol : float
        An absolute tolerance (SI), used instead of ``rel_tol`` when nonzero.
    period : float
        Nonzero: compare modulo it (2π for a heading).
    sign : {"signed", "either"}
        "either" when the sign is a convention (both accepted).
    sign_note : str
        States that convention.
    mode : {"norm", "each"}
        A vector is compared by its norm or component by component.
    names : tuple of str
        Names of a vector's components.
    derivation : str
        Non-empty for a *derivation item*: the result the student derives by hand in the notebook's written
        cell before computing the number; its model solution works from that result, not from the library
        function that makes the key.

    Raises
    ------
    ValueError
        For a malformed id, an unknown quantity, ``rel_tol`` outside (0, 1), or an unknown sign or mode.
    """

    id: str
    notebook: str
    question: str
    quantity: str
    compute: Callable[[Mapping], object] = field(repr=False, compare=False)
    rel_tol: float = 0.02
    hint: str = ""
    sheet: str = ""
    answer: str = ""
    size: Callable[[Mapping], int] | int = field(default=1, repr=False, compare=False)
    abs_tol: float = 0.0
    period: float = 0.0
    sign: str = "signed"
    sign_note: str = ""
    mode: str = "norm"
    names: tuple[str, ...] = ()
    derivation: str = ""

    def __post_init__(self) -> None:
        if not re.fullmatch(r"ch\d+[a-z]?\.[a-z0-9-]+", self.id):
            raise ValueError(f"exercise id must look like 'ch1.read-arw', got {self.id!r}")
        if self.quantity not in QUANTITY_UNITS:
            raise ValueError(f"quantity must be one of {sorted(QUANTITY_UNITS)}, got {self.quantity!r}")
        if not 0 < self.rel_tol < 1:
            raise ValueError(f"rel_tol must be in (0, 1), got {self.rel_tol}")
        if self.sign not in ("signed", "either") or self.mode not in ("norm", "each"):
            raise ValueError(f"sign must be 'signed' or 'either' and mode 'norm' or 'each', got {self.sign!r}, "
                             f"{self.mode!r}")

    def inputs(self, inputs: Mapping | None = None) -> Mapping:
        """``inputs``, or the self-study inputs of this exercise's sheet.

        Parameters
        ----------
        inputs : mapping, optional
            The sheet's inputs; default the self-study inputs.

        Returns
        -------
        mapping
            The inputs used.
        """
        return SHEETS[self.sheet].defaults if inputs is None else inputs

    def n_values(self, inputs: Mapping | None = None) -> int:
        """How many values the answer has for ``inputs`` (1: a single value).

        Parameters
        ----------
        inputs : mapping, optional
            The sheet's inputs; default the self-study inputs.

        Returns
        -------
        int
            The number of values.
        """
        return self.size(self.inputs(inputs)) if callable(self.size) else self.size

    def key(self, inputs: Mapping | None = None) -> tuple[float, ...]:
        """The expected answer for ``inputs``, SI.

        Parameters
        ----------
        inputs : mapping, optional
            The sheet's inputs; default the self-study inputs.

        Returns
        -------
        tuple of float
            The key.
        """
        inputs = self.inputs(inputs)
        value = np.atleast_1d(np.asarray(self.compute(inputs), dtype=float)).ravel()
        if value.size != self.n_values(inputs) or not np.all(np.isfinite(value)) or not np.any(value):
            raise RuntimeError(f"exercise {self.id}: expected value {value} is not usable")
        return tuple(float(v) for v in value)

    @cached_property
    def expected(self):
        """The expected answer of the self-study inputs in SI (a float, or an array for a vector)."""
        key = self.key()
        return key[0] if len(key) == 1 else np.array(key)

    @property
    def units(self) -> tuple[str, ...]:
        """The units an answer may be written in (:data:`QUANTITY_UNITS` of the quantity), SI first."""
        return QUANTITY_UNITS[self.quantity]

    @property
    def unit_factors(self) -> dict[str, float]:
        """``{unit: SI factor}`` of the accepted units (:func:`unit_factors`)."""
        return unit_factors(self.quantity)

    def tolerance_text(self, lang: str = "en") -> str:
        """"within 2 %" or, for an absolute tolerance, "within 0.2 deg".

        Parameters
        ----------
        lang : {"en", "zh"}
            Language of the text.

        Returns
        -------
        str
            The text.
        """
        if self.abs_tol:
            unit = "deg" if self.quantity == "angle" else self.units[0]
            return feedback_text("within-abs", lang, value=self.abs_tol / _factor(unit), unit=unit)
        return feedback_text("within-rel", lang, value=100 * self.rel_tol)

    def verdict(self, values: tuple[float, ...], inputs: Mapping | None = None) -> str:
        """:func:`fogbook.book.answers.judge` of SI ``values`` against the key of ``inputs``.

        Parameters
        ----------
        values : tuple of float
            The answer in SI.
        inputs : mapping, optional
            The sheet's inputs; default the self-study inputs.

        Returns
        -------
        str
            "right", "sign", "close" or "wrong".
        """
        return judge(tuple(float(v) for v in values), self.key(inputs), self.rel_tol, self.abs_tol, self.period,
                     self.sign, self.mode)


def parse_answer(answer, quantity: str, size: int | None = 1):
    """``(value_SI, unit)`` of an answer.

    Parameters
    ----------
    answer : number, str or sequence
        A number (SI, unit None), ``"<number> <unit>"``, or for ``size`` > 1 a sequence.
    quantity : str
        A key of :data:`QUANTITY_UNITS`.
    size : int or None
        Number of values (None: any).

    Returns
    -------
    value : float or numpy.ndarray
        The answer in SI (an array for ``size`` > 1).
    unit : str or None
        The unit it was written in.

    Raises
    ------
    ValueError
        For an answer that cannot be read (None, a type that is not a number, text without a number, the
        wrong number of values) or a unit that is not a unit of ``quantity``.
    """
    values, unit = read_answer(answer, unit_factors(quantity), size)
    return (values[0] if size == 1 else np.array(values)), unit


def _given_text(answer, values, unit, si: str) -> str:
    if unit or isinstance(answer, str):
        return f"{answer}"
    shown = f"{values[0]:g}" if len(values) == 1 else "[" + ", ".join(f"{v:g}" for v in values) + "]"
    return shown if si == "1" else f"{shown} (read as SI, {si})"


def check(exercise_id: str, answer) -> Feedback:
    """Check ``answer`` to exercise ``exercise_id`` against its self-study inputs; never reveals the expected value.

    An answer that cannot be read gives ``unreadable`` feedback saying why.

    Parameters
    ----------
    exercise_id : str
        The exercise.
    answer : number, str or sequence
        The student's answer (SI number, or "value unit").

    Returns
    -------
    Feedback
        The verdict and its message.

    Raises
    ------
    ValueError
        For an unknown ``exercise_id``.
    """
    ex = exercise(exercise_id)
    lang = language()      # the feedback's language: the edition's (fogbook.language)
    size = ex.n_values()
    try:
        values, unit = read_answer(answer, ex.unit_factors, size, ex.names)
    except ValueError as err:
        status = "check-units" if "is not a unit of this quantity" in str(err) else "unreadable"
        return Feedback(ex.id, status, feedback_text("unreadable", lang, detail=err))
    given = _given_text(answer, values, unit, ex.units[0])
    verdict = ex.verdict(values)
    hint = feedback_text("hint", lang, hint=ex.hint) if ex.hint else ""
    if verdict == "right":
        note = feedback_text("sign-note", lang, sign_note=ex.sign_note) if ex.sign == "either" and ex.sign_note else ""
        return Feedback(ex.id, "right", feedback_text("right", lang, given=given, tolerance=ex.tolerance_text(lang),
                                                      note=note))
    if verdict == "sign":
        return Feedback(ex.id, "sign", feedback_text("sign", lang, given=given, sign_note=ex.sign_note
                                                     or feedback_text("sign-default", lang)))
    raw = [v / _factor(unit or ex.units[0]) for v in values]       # the numbers as typed
    for other in ex.units:
        if other != (unit or ex.units[0]) and ex.verdict(tuple(r * _factor(other) for r in raw)) in ("right", "sign"):
            typed = f"{raw[0]:g}" if len(raw) == 1 else "[" + ", ".join(f"{r:g}" for r in raw) + "]"
            return Feedback(ex.id, "check-units", feedback_text("check-units", lang, given=given, typed=typed))
    if verdict == "close":
        return Feedback(ex.id, "close", feedback_text("close", lang, given=given, tolerance=ex.tolerance_text(lang),
                                                      hint=hint))
    return Feedback(ex.id, "wrong", feedback_text("wrong", lang, given=given, hint=hint))


def describe(exercise_id: str, answer, size: int | None = None) -> str:
    """How ``answer`` is read for exercise ``exercise_id`` (its value in SI, its unit), without judging it.

    The visible part of a graded test cell, whose points come from hidden tests.

    Parameters
    ----------
    exercise_id : str
        The exercise.
    answer : number, str or sequence
        The student's answer.
    size : int, optional
        Number of values the answer must have (default: as in the self-study inputs).

    Returns
    -------
    str
        The reading, or why it cannot be read.
    """
    ex = exercise(exercise_id)
    try:
        values, unit = read_answer(answer, ex.unit_factors, ex.n_values() if size is None else size, ex.names)
    except ValueError as err:
        return f"cannot read this answer: {err}"
    si = "" if ex.units[0] == "1" else f" {ex.units[0]}"
    shown = f"{values[0]:.6g}" if len(values) == 1 else "[" + ", ".join(f"{v:.6g}" for v in values) + "]"
    written = f" (written {answer!r})" if unit else ("" if not si else " (a bare number is read as SI)")
    return f"your answer is read as {shown}{si}{written}; it is graded when you submit."


def format_answer(value, unit: str | None = None, digits: int = 4) -> str:
    """``value`` (a number in SI, a unit string, a vector) as text in ``unit``; never raises.

    Parameters
    ----------
    value : number, str, sequence or array
        The value.
    unit : str, optional
        Unit to write it in; default SI.
    digits : int
        Significant digits.

    Returns
    -------
    str
        The text.
    """
    quantity = _quantity_of(unit) if unit else None
    try:
        if quantity is None and isinstance(value, str):
            return value
        if quantity is None:
            vals = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
        else:
            vals = np.array(read_answer(value, unit_factors(quantity), None)[0]) / _factor(unit)
    except (ValueError, TypeError) as err:
        return f"{value!r} ({err})"
    vector = value.strip()[:1] in ("[", "(") if isinstance(value, str) else np.ndim(value) > 0
    body = "[" + ", ".join(f"{v:.{digits}g}" for v in vals) + "]" if vector else f"{vals[0]:.{digits}g}"
    return body if not unit or unit == "1" else f"{body} {unit}"


def show(value, unit: str | None = None, digits: int = 4) -> None:
    """Print ``value`` in ``unit`` (e.g. ``show(T_max, "ms")``, ``show("590 us", "ms")``).

    It never raises: what it cannot read it prints as it is, with the reason.

    Parameters
    ----------
    value : number, str, sequence or array
        A number in SI, a string with a unit, a list or array.
    unit : str, optional
        Unit to print in; default SI.
    digits : int
        Significant digits.
    """
    print(format_answer(value, unit, digits))


# ------------------------------------------------------------------------------ helpers of the sheets

def _sig(x: float, digits: int = 2) -> float:
    """``x`` rounded to ``digits`` significant digits."""
    return float(f"{x:.{digits - 1}e}")


def _log_uniform(rng: np.random.Generator, low: float, high: float, digits: int = 2) -> float:
    return _sig(math.exp(rng.uniform(math.log(low), math.log(high))), digits)


def _step(rng: np.random.Generator, low: float, high: float, step: float) -> float:
    n = int(round((high - low) / step))
    return round(low + step * int(rng.integers(0, n + 1)), 10)


def _lit(x) -> str:
    """A Python literal of a given value (floats as their shortest repr)."""
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(_lit(v) for v in x) + ("," if len(x) == 1 else "") + ")"
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return f"{x:.1f}"
    return repr(x)


@dataclass(frozen=True)
class Sheet:
    """The inputs of one exercise notebook.

    Attributes
    ----------
    id : str
        The sheet's name (:data:`SHEETS`).
    notebook : str
        The exercise notebook.
    defaults : mapping
        The self-study inputs.
    draw : callable
        ``draw(rng)`` returns a graded course's inputs (every key of the sheet then differs from its
        self-study key by more than three times its tolerance, which :func:`fogbook.book.coursedir.variant`
        checks).
    cells : mapping
        Each locked *given* cell (by its nbgrader ``grade_id``) → a function ``(inputs, course) -> source``:
        the cell's code, stating the inputs (``course`` True: the wording of a graded course).
    """

    id: str
    notebook: str
    defaults: Mapping
    draw: Callable[[np.random.Generator], dict] = field(repr=False)
    cells: Mapping[str, Callable[[Mapping, bool], str]] = field(repr=False)

    def given_source(self, grade_id: str, inputs: Mapping | None = None, *, course: bool = False) -> str:
        """Source of given cell ``grade_id`` for ``inputs``.

        Parameters
        ----------
        grade_id : str
            The cell's nbgrader id.
        inputs : mapping, optional
            The sheet's inputs; default the self-study inputs.
        course : bool
            Word it for a graded course.

        Returns
        -------
        str
            The cell's code.
        """
        return self.cells[grade_id](self.defaults if inputs is None else inputs, course)


_GIVEN = "# given · 已知"
_GIVEN_COURSE = "# given · 已知 (this course's numbers)"


def _head(course: bool, extra: str = "") -> str:
    return (_GIVEN_COURSE if course else _GIVEN) + (f": {extra}" if extra else "")


# ------------------------------------------------------------------------------ ch0: foundations

def _ch0_draw(rng: np.random.Generator) -> dict:
    body, (radius, gravity) = list(_BODIES.items())[int(rng.integers(0, len(_BODIES)))]
    return {"lat_deg": _step(rng, 20.0, 65.0, 0.001), "body": body, "R_m": radius, "g_ms2": gravity,
            "lat_b_deg": _step(rng, 20.0, 65.0, 1.0), "eps_b": _log_uniform(rng, 0.002, 0.05),
            "t_b_h": float(rng.choice([0.5, 0.75, 1.0]))}


#: bodies whose Schuler period a graded course may ask for: mean radius (m), surface gravity (m/s²)
_BODIES = {"the Moon": (1737400.0, 1.625), "Mars": (3389500.0, 3.721), "Titan": (2574700.0, 1.352),
           "Ganymede": (2634100.0, 1.428), "Europa": (1560800.0, 1.315)}


def _ch0_given1(p: Mapping, course: bool) -> str:
    site = "latitude of the site, deg N" + ("" if course else " (the PSINS record's)")
    return f"{_head(course)}\nlat_deg = {_lit(p['lat_deg'])}        # {site}"


def _ch0_given2(p: Mapping, course: bool) -> str:
    if p["body"] == "Earth":
        where = f"Earth at {p['lat_schuler_deg']:g}° N"
        return (f"{_head(course, where)} — the Gaussian mean radius √(R_M R_N) "
                f"and the normal gravity there\n"
                f"lat_s = units.to_si({_lit(p['lat_schuler_deg'])}, 'deg')\n"
                "R_m = float(np.sqrt(np.prod(earth.radii(lat_s))))    # m\n"
                "g_ms2 = float(earth.normal_gravity(lat_s))             # m/s²")
    return (f"{_head(course, p['body'])} — its mean radius and surface gravity\n"
            f"R_m = {_lit(p['R_m'])}        # m\ng_ms2 = {_lit(p['g_ms2'])}        # m/s²")


def _ch0_given3(p: Mapping, course: bool) -> str:
    return (f"{_head(course, 'a static INS, vertical channel held, no error but the east gyro bias')}\n"
            f"lat_b_deg = {_lit(p['lat_b_deg'])}        # latitude, deg N\n"
            f"eps_b = {_lit(p['eps_b'])}        # 1σ of the east gyro's random turn-on bias, deg/h\n"
            f"t_b_h = {_lit(p['t_b_h'])}        # time since the start of navigation, h\n"
            "lat_b = units.to_si(lat_b_deg, 'deg')\n"
            "RM_b = float(earth.radii(lat_b)[0])          # meridian radius of curvature R_M, m\n"
            "g_b = float(earth.normal_gravity(lat_b))     # normal gravity, m/s²")


def _ch0_earth_rate(p: Mapping) -> np.ndarray:
    return earth.earth_rate_n(units.to_si(p["lat_deg"], "deg"))


def _ch0_schuler(p: Mapping) -> float:
    if p["body"] == "Earth":
        return ins_errors.named_periods(units.to_si(p["lat_schuler_deg"], "deg")).schuler
    return 2 * math.pi * math.sqrt(p["R_m"] / p["g_ms2"])


def _ch0_bias_latitude(p: Mapping) -> float:
    """1σ latitude error after t_b_h of a static INS (vertical channel held) whose only error is a random
    constant east gyro bias of 1σ eps_b: the bias state carried through the 15-state φ-angle model with
    Earth rate, x(t) = e^{Ft} x(0), linear in the bias (Book §4.1; the covariance model of notebook 06b)."""
    lat = units.to_si(p["lat_b_deg"], "deg")
    F = ins_errors.error_dynamics(lat, vertical="fixed")
    x0 = np.zeros(ins_errors.STATE.size)
    x0[ins_errors.STATE.index("eps_x")] = units.to_si(p["eps_b"], "deg/h")     # body x points east (C_bn = I)
    x = ins_errors.expm_small(F * 3600.0 * p["t_b_h"]) @ x0
    return abs(float(x[ins_errors.STATE.index("dlat")]))


# ------------------------------------------------------------------------------ ch1: FOG random error

#: the gyro whose Allan curve the self-study read-off exercise shows (its N and B are the answers)
READOFF_GYRO = FogSpec(arw_deg_sqrt_h=0.002, bias_instability_deg_h=0.02, bi_tau_max_s=5000.0)
_READOFF_FS, _READOFF_SECONDS, _READOFF_SEED = 10.0, 40_000.0, 2024


def readoff_curve(arw_deg_sqrt_h: float | None = None, bias_instability_deg_h: float | None = None,
                  seed: int = _READOFF_SEED) -> AllanResult:
    """The Allan deviation a student reads N and B off (exercise ``ch1.read-arw`` / ``ch1.read-bias``).

    A simulated static record of the gyro, 40,000 s at 10 Hz.

    Parameters
    ----------
    arw_deg_sqrt_h : float, optional
        Angle random walk (deg/sqrt(h)); default :data:`READOFF_GYRO`'s.
    bias_instability_deg_h : float, optional
        Bias instability (deg/h); default :data:`READOFF_GYRO`'s.
    seed : int
        Seed of the record.

    Returns
    -------
    fogbook.allan.AllanResult
        The Allan curve.
    """
    gyro = READOFF_GYRO if arw_deg_sqrt_h is None and bias_instability_deg_h is None else FogSpec(
        arw_deg_sqrt_h=READOFF_GYRO.arw_deg_sqrt_h if arw_deg_sqrt_h is None else arw_deg_sqrt_h,
        bias_instability_deg_h=(READOFF_GYRO.bias_instability_deg_h if bias_instability_deg_h is None
                                else bias_instability_deg_h), bi_tau_max_s=5000.0)
    n = int(_READOFF_SECONDS * _READOFF_FS)
    rate = simulate_gyro_error(gyro, n, _READOFF_FS, rng=seed)
    return allan_deviation(rate, _READOFF_FS)


def read_off(taus, adev) -> tuple[float, float]:
    """N (deg/√h) and B (deg/h) read off an Allan curve the way the model solution does: the deviation
    at τ ≈ 1 s times √τ, and the flat bottom beyond 100 s divided by 0.664."""
    taus, adev = np.asarray(taus, dtype=float), np.asarray(adev, dtype=float)
    i = int(np.argmin(abs(np.log(taus))))
    n_read = units.from_si(adev[i] * math.sqrt(taus[i]), "deg/sqrt(h)")
    b_read = units.from_si(float(np.min(adev[taus > 100])) / 0.664, "deg/h")
    return float(n_read), float(b_read)


def _ch1_draw(rng: np.random.Generator) -> dict:
    scale = rng.uniform(0.25, 0.4) if rng.uniform() < 0.5 else rng.uniform(2.2, 4.0)
    n_read = _sig(READOFF_GYRO.arw_deg_sqrt_h * scale)
    b_read = _sig(READOFF_GYRO.bias_instability_deg_h * scale * rng.uniform(0.8, 1.25))
    for _ in range(20):                        # a record whose curve reads right by the model solution's method
        seed = int(rng.integers(1, 2**31 - 1))
        curve = readoff_curve(n_read, b_read, seed)
        taus, adev = [_sig(t, 6) for t in curve.taus], [_sig(a, 4) for a in curve.adev]
        got = read_off(taus, adev)
        if abs(got[0] / n_read - 1) < 0.06 and abs(got[1] / b_read - 1) < 0.06:
            break
    else:
        raise RuntimeError("no simulated record of the read-off gyro reads within 6 % (raise the attempts)")
    return {"L_m": _step(rng, 200.0, 3000.0, 50.0), "D_m": _step(rng, 0.03, 0.15, 0.005),
            "wavelength_nm": float(rng.choice([850.0, 1310.0, 1550.0])),
            "arw_read": n_read, "bias_read": b_read, "seed_read": seed, "taus": taus, "adev": adev,
            "N_white": _log_uniform(rng, 0.002, 0.2), "tau_white": float(rng.choice([1.0, 2.0, 5.0, 20.0, 50.0, 100.0])),
            "B_flat": _log_uniform(rng, 0.005, 0.5), "phi_ar": _step(rng, 0.5, 0.99, 0.01),
            "sigma_w": _log_uniform(rng, 0.002, 0.05)}


def _ch1_given1(p, course):
    return (f"{_head(course)}\nL_m = {_lit(p['L_m'])}              # fibre length, m\n"
            f"D_m = {_lit(p['D_m'])}              # coil diameter, m\n"
            f"wavelength_m = {p['wavelength_nm']:g}e-9     # source wavelength, m")


def _ch1_figure(p, course):
    plot = ("fig, ax = plt.subplots(figsize=(7, 4.5))\n"
            "ax.loglog(taus, units.from_si(adev, 'deg/h'), 'o-', ms=3)\n"
            "ax.set(xlabel='cluster time τ (s)', ylabel='Allan deviation (deg/h)')\n"
            "ax.grid(True, which='both', alpha=0.3)\nplt.show()")
    if "taus" not in p:
        return (f"{_head(course, 'the Allan deviation of a static gyro record (a simulated one)')}\n"
                f"curve = readoff_curve()\ntaus, adev = curve.taus, curve.adev      # s, rad/s\n{plot}")
    fmt = lambda xs: "np.array([" + ", ".join(f"{x:.6g}" for x in xs) + "])"   # noqa: E731
    return (f"{_head(course, 'the Allan deviation of a static gyro record')}\n"
            f"taus = {fmt(p['taus'])}     # cluster time, s\n"
            f"adev = {fmt(p['adev'])}     # Allan deviation, rad/s\n{plot}")


def _ch1_given3(p, course):
    return (f"{_head(course)}\nN_white = {_lit(p['N_white'])}        # white rate noise (angle random walk), deg/√h\n"
            f"tau_s = {_lit(p['tau_white'])}          # cluster time, s")


def _ch1_given4(p, course):
    return f"{_head(course)}\nB_flat = {_lit(p['B_flat'])}        # bias instability, deg/h"


def _ch1_given5(p, course):
    return (f"{_head(course)}\nphi_ar = {_lit(p['phi_ar'])}        # AR(1) coefficient φ\n"
            f"sigma_w_deg_h = {_lit(p['sigma_w'])}    # σ of the driving white noise w, deg/h")


def _ch1_sagnac(p) -> float:
    return FogDesign(fiber_length_m=p["L_m"], coil_diameter_m=p["D_m"], wavelength_m=p["wavelength_nm"] * 1e-9).scale_factor


def _ch1_allan_white(p) -> float:
    return math.sqrt(float(avar_arw(p["tau_white"], units.to_si(p["N_white"], "deg/sqrt(h)"))))


def _ch1_bias_flat(p) -> float:
    return math.sqrt(avar_bias_instability_flat(units.to_si(p["B_flat"], "deg/h")))


def _ch1_ar1_std(p) -> float:
    sigma_w = units.to_si(p["sigma_w"], "deg/h")
    return math.sqrt(float(timeseries.arma_acf([p["phi_ar"]], [], sigma_w**2, 0)[0]))


# ------------------------------------------------------------------------------ ch2: angle random walk

def _ch2_draw(rng):
    return {"N_walk": _log_uniform(rng, 0.002, 0.1), "t_walk_h": float(rng.choice([0.25, 0.5, 2.0, 4.0, 8.0])),
            **_ch2_crossing(rng),
            "lat_ins_deg": _step(rng, 20.0, 65.0, 1.0), "N_ins": _log_uniform(rng, 0.002, 0.05),
            "t_ins_h": float(rng.choice([0.5, 1.0, 2.0])), "radial_m": float(rng.choice([926.0, 3704.0, 5556.0]))}


def _ch2_crossing(rng):
    while True:                                # a crossover between a minute and a day
        n, eps = _log_uniform(rng, 0.001, 0.05), _log_uniform(rng, 0.002, 0.1)
        if 60.0 <= (units.to_si(n, "deg/sqrt(h)") / units.to_si(eps, "deg/h")) ** 2 <= 86400.0:
            return {"N_cross": n, "eps_cross": eps}


def _ch2_given1(p, course):
    return (f"{_head(course)}\nN_walk = {_lit(p['N_walk'])}       # angle random walk, deg/√h\n"
            f"t_walk_h = {_lit(p['t_walk_h'])}       # integration time, h")


def _ch2_given2(p, course):
    return (f"{_head(course)}\nN_cross = {_lit(p['N_cross'])}      # angle random walk, deg/√h\n"
            f"eps_cross = {_lit(p['eps_cross'])}     # constant bias, deg/h")


def _ch2_given3(p, course):
    return (f"{_head(course)}\nlat_ins_deg = {_lit(p['lat_ins_deg'])}    # latitude of the static INS, deg N\n"
            f"N_ins = {_lit(p['N_ins'])}          # angle random walk of every gyro, deg/√h\n"
            f"t_ins_h = {_lit(p['t_ins_h'])}          # time since alignment, h\n"
            "lat_ins = units.to_si(lat_ins_deg, 'deg')\n"
            "R_M, R_N = (float(r) for r in earth.radii(lat_ins))    # meridian, prime-vertical radius, m\n"
            "g_ins = float(earth.normal_gravity(lat_ins))            # normal gravity, m/s²")


def _ch2_given4(p, course):
    return (f"{_head(course, 'with lat_ins_deg and t_ins_h of exercise 2.3')}\n"
            f"radial_m = {_lit(p['radial_m'])}      # allowed 1σ radial (DRMS) horizontal error √(σ_E² + σ_N²), m"
            + ("  (1 nmi)" if p["radial_m"] == 1852.0 else ""))


def _ch2_angle_walk(p) -> float:
    return float(arw.angle_walk_sigma(units.to_si(p["N_walk"], "deg/sqrt(h)"), [3600.0 * p["t_walk_h"]])[0])


def _ch2_crossover(p) -> float:
    return arw.arw_bias_crossover(units.to_si(p["N_cross"], "deg/sqrt(h)"), units.to_si(p["eps_cross"], "deg/h"))


def _ch2_heading(p) -> float:
    return float(arw.static_error_sigma(units.to_si(p["N_ins"], "deg/sqrt(h)"), [3600.0 * p["t_ins_h"]],
                                        units.to_si(p["lat_ins_deg"], "deg")).heading[0])


def _ch2_required(p) -> float:
    return arw.required_arw(p["radial_m"], 3600.0 * p["t_ins_h"], units.to_si(p["lat_ins_deg"], "deg"),
                            quantity="position")


# ------------------------------------------------------------------------------ ch3: alignment

def _ch3_draw(rng):
    return {"lat_align_deg": _step(rng, 20.0, 65.0, 1.0), "eps_east": _log_uniform(rng, 0.002, 0.05),
            "accel_bias_ug": _log_uniform(rng, 20.0, 500.0)}


def _ch3_given1(p, course):
    return (f"{_head(course)}\nlat_align_deg = {_lit(p['lat_align_deg'])}    # latitude, deg N\n"
            f"eps_east = {_lit(p['eps_east'])}        # east gyro bias, deg/h")


def _ch3_given2(p, course):
    return (f"{_head(course, 'with lat_align_deg of exercise 3.1')}\n"
            f"accel_bias_ug = {_lit(p['accel_bias_ug'])}    # horizontal accelerometer bias, µg")


def _ch3_heading(p) -> float:
    return units.to_si(p["eps_east"], "deg/h") / (units.EARTH_RATE * math.cos(units.to_si(p["lat_align_deg"], "deg")))


def _ch3_level(p) -> float:
    return units.to_si(p["accel_bias_ug"], "ug") / float(earth.normal_gravity(units.to_si(p["lat_align_deg"], "deg")))


# ------------------------------------------------------------------------------ ch4: rotation vector

def _ch4_draw(rng):
    while True:
        alpha, psi, dt = _step(rng, 0.3, 3.0, 0.1), _step(rng, 1.0, 15.0, 0.5), float(rng.choice([0.002, 0.005, 0.01]))
        if 2 * math.pi * psi * dt <= 0.5:
            break
    while True:
        p4 = {"alpha4_deg": _step(rng, 0.2, 1.5, 0.1), "psi4_hz": _step(rng, 5.0, 50.0, 1.0),
              "limit_deg_h": float(rng.choice([0.0005, 0.001, 0.002, 0.005, 0.01]))}
        try:
            if 2e-4 <= _ch4_longest_period(p4) <= 5e-3:
                break
        except ValueError:                     # no root in the bracket
            continue
    return {"n_samples": int(rng.choice([3, 4])), "alpha_deg": alpha, "psi_hz": psi, "dt_s": dt, **p4}


def _ch4_given1(p, course):
    return f"{_head(course)}\nn_samples = {p['n_samples']}         # gyro samples per attitude update"


def _ch4_given2(p, course):
    return (f"{_head(course, 'classic coning, for exercises 4.2 and 4.3')}\n"
            f"alpha_deg = {_lit(p['alpha_deg'])}        # half-cone angle α, deg\n"
            f"psi_hz = {_lit(p['psi_hz'])}           # coning frequency Ψ, Hz (Ω = 2πΨ)\n"
            f"dt_s = {_lit(p['dt_s'])}            # gyro sampling period T, s")


def _ch4_given4(p, course):
    return (f"{_head(course)}\nalpha4_deg = {_lit(p['alpha4_deg'])}       # half-cone angle α, deg\n"
            f"psi4_hz = {_lit(p['psi4_hz'])}         # coning frequency Ψ, Hz\n"
            f"limit_deg_h = {_lit(p['limit_deg_h'])}     # allowed coning drift, deg/h")


def _ch4_coefficients(p) -> list[float]:
    return [float(c) for c in attitude.coning_coefficients(int(p["n_samples"]))]


def _ch4_motion(p):
    return units.to_si(p["alpha_deg"], "deg"), 2 * math.pi * p["psi_hz"], p["dt_s"]


def _ch4_uncompensated(p) -> float:
    return abs(float(attitude.coning_drift("inc-1", *_ch4_motion(p), "coning", compensate=False)))


def _ch4_residual(p) -> float:
    return abs(float(attitude.coning_drift("inc-2-opt", *_ch4_motion(p), "coning")))


def _ch4_longest_period(p) -> float:
    """Longest sampling period T for which the 2-sample optimal coning drift stays below the limit (the
    drift rises monotonically with T over (0.1 ms, 10 ms))."""
    alpha, om = units.to_si(p["alpha4_deg"], "deg"), 2 * math.pi * p["psi4_hz"]
    limit = units.to_si(p["limit_deg_h"], "deg/h")

    def excess(dt: float) -> float:
        return abs(float(attitude.coning_drift("inc-2-opt", alpha, om, dt, "coning"))) - limit

    return brentq(excess, 1e-4, 1e-2, xtol=1e-9)


# ------------------------------------------------------------------------------ ch5: dynamic self-alignment

def _ch5_draw(rng):
    return {"lat5_deg": _step(rng, 20.0, 65.0, 1.0), "dt_g_s": float(rng.choice([60.0, 120.0, 900.0, 1800.0, 3600.0])),
            "eps5_east": _log_uniform(rng, 0.002, 0.05), "grad5_east_ug": _log_uniform(rng, 20.0, 500.0),
            "roll_amp_deg": _step(rng, 2.0, 20.0, 0.5), "roll_period_s": _step(rng, 4.0, 16.0, 0.5),
            "lever_m": _step(rng, 1.0, 30.0, 0.5)}


def _ch5_given1(p, course):
    return (f"{_head(course, 'for exercises 5.1 and 5.2')}\nlat5_deg = {_lit(p['lat5_deg'])}        # latitude, deg N\n"
            f"dt_g_s = {_lit(p['dt_g_s'])}        # t2 - t1 between the two gravity vectors, s")


def _ch5_given2(p, course):
    return (f"{_head(course, 'with lat5_deg of exercise 5.1')}\neps5_east = {_lit(p['eps5_east'])}        # east gyro bias "
            f"ε_E, deg/h\ngrad5_east_ug = {_lit(p['grad5_east_ug'])}    # east accelerometer bias ∇_E, µg")


def _ch5_given3(p, course):
    return (f"{_head(course, 'a ship rolling as θ(t) = θ_m sin(2πt/T_r)')}\n"
            f"roll_amp_deg = {_lit(p['roll_amp_deg'])}     # roll amplitude θ_m, deg\n"
            f"roll_period_s = {_lit(p['roll_period_s'])}    # roll period T_r, s\n"
            f"lever_m = {_lit(p['lever_m'])}          # IMU height above the roll axis, m")


def _ch5_cone_angle(p) -> float:
    """Angle between the gravity directions at t1 and t1 + dt_g_s in the inertial frame frozen at t1: the
    up vector carried round the Earth-rate axis by Ω dt (fogbook.rotation's Rodrigues)."""
    lat = units.to_si(p["lat5_deg"], "deg")
    up = np.array([0.0, 0.0, 1.0])
    up2 = rotation.dcm_from_rotvec(earth.earth_rate_n(lat) * p["dt_g_s"]) @ up
    return float(math.atan2(np.linalg.norm(np.cross(up, up2)), float(up @ up2)))


def _ch5_heading_limit(p) -> float:
    """Steady-state heading error φ_U of a static fine alignment with an east gyro bias and an east
    accelerometer bias (ENU φ-angle equations, φ' = φ × ω_ie − ε, δv' = f × φ + ∇, velocity held at zero)."""
    lat = units.to_si(p["lat5_deg"], "deg")
    g = float(earth.normal_gravity(lat))
    eps, grad = units.to_si(p["eps5_east"], "deg/h"), units.to_si(p["grad5_east_ug"], "ug")
    return grad * math.tan(lat) / g - eps / (units.EARTH_RATE * math.cos(lat))


def _ch5_lever(p) -> float:
    """Peak |ω × (ω × r)| of the rolling ship: ω = θ_m 2π/T_r about the roll (x) axis, r up (z)."""
    w = np.array([units.to_si(p["roll_amp_deg"], "deg") * 2 * math.pi / p["roll_period_s"], 0.0, 0.0])
    r = np.array([0.0, 0.0, p["lever_m"]])
    return float(np.linalg.norm(np.cross(w, np.cross(w, r))))


# ------------------------------------------------------------------------------ ch6: fault prediction

#: the degradation series of the self-study GM(1,1) exercises (Liu Sifeng's textbook example)
GREY_SERIES = (2.874, 3.278, 3.337, 3.390, 3.679)


def _ch6_draw(rng):
    c, r = rng.uniform(1.0, 10.0), rng.uniform(0.03, 0.15)
    series = tuple(round(float(c * math.exp(r * k) * (1 + 0.02 * rng.standard_normal())), 3) for k in range(5))
    while True:
        v = {"P": float(rng.choice([0.5, 1.0, 2.0])), "R": float(rng.choice([0.5, 1.0, 2.0])),
             "Q": float(rng.choice([0.01, 0.05, 0.2, 0.5])), "V": _step(rng, 3.0, 20.0, 0.5)}
        if (v["V"] - v["Q"] - v["R"]) / v["P"] > 1.5:
            break
    return {"series": series, "F": 1.0, "H": 1.0, **v, "sigma1_deg": _log_uniform(rng, 0.01, 0.2),
            "sigma2_deg": _log_uniform(rng, 0.01, 0.2), "nis_dim": int(rng.choice([1, 3, 4, 6])),
            "nis_window": int(rng.choice([10, 20, 100, 200]))}


def _ch6_given1(p, course):
    return f"{_head(course)}\nseries = {_lit(tuple(p['series']))}    # the degradation series x⁽⁰⁾"


def _ch6_given3(p, course):
    return (f"{_head(course, 'a scalar strong tracking filter after a fault')}\n"
            f"F, H, P, R = {_lit(p['F'])}, {_lit(p['H'])}, {_lit(p['P'])}, {_lit(p['R'])}\n"
            f"Q = {_lit(p['Q'])}\nV = {_lit(p['V'])}        # innovation-variance estimate\nbeta = 1.0")


def _ch6_given5(p, course):
    return (f"{_head(course, 'two independent heading estimates of the same vehicle')}\n"
            f"sigma1_deg = {_lit(p['sigma1_deg'])}      # 1σ of estimate 1 (the north finder), deg\n"
            f"sigma2_deg = {_lit(p['sigma2_deg'])}      # 1σ of estimate 2 (a dual-antenna GNSS), deg")


def _ch6_given6(p, course):
    return (f"{_head(course, 'a consistent Kalman filter')}\nnis_dim = {p['nis_dim']}          # dimension m of the "
            f"innovation ν\nnis_window = {p['nis_window']}      # K steps averaged in the NIS test")


def _ch6_fusion_weight(p) -> float:
    """Weight of estimate 1 in the minimum-variance (inverse-variance) fusion of two independent estimates."""
    inv = 1.0 / np.array([p["sigma1_deg"], p["sigma2_deg"]]) ** 2
    return float(inv[0] / inv.sum())


def _ch6_nis_std(p) -> float:
    """Standard deviation of the K-step mean of the NIS νᵀS⁻¹ν of a consistent filter: χ²_m / K."""
    from scipy.stats import chi2  # lazy: scipy.stats imports in about a second

    return float(chi2(int(p["nis_dim"])).std() / math.sqrt(int(p["nis_window"])))


def _ch6_grey_a(p) -> float:
    return fault.gm11(tuple(p["series"])).a


def _ch6_grey_next(p) -> float:
    return float(fault.gm11(tuple(p["series"])).predict(1)[0])


def _ch6_fading(p) -> float:
    m = lambda x: [[float(x)]]                 # noqa: E731  (scalar filter: 1x1 matrices)
    return filters.fading_factor(m(p["V"]), m(p["F"]), m(p["P"]), m(p["H"]), m(p["Q"]), m(p["R"]))


# ------------------------------------------------------------------------------ ch7: north finder

#: the self-study north-finder exercises: four positions, two gyros, at the PSINS site
NF_LATITUDE_DEG, NF_POSITIONS_DEG = 34.246, (0.0, 90.0, 180.0, 270.0)
#: the heading (deg) the self-study readings of nf_readings_deg_h() come from, and the gyro's bias (deg/h)
NF_HEADING_DEG, NF_BIAS_DEG_H = 37.0, 0.5


def nf_readings_deg_h(latitude_deg: float = NF_LATITUDE_DEG, heading_deg: float = NF_HEADING_DEG,
                      bias_deg_h: float = NF_BIAS_DEG_H) -> tuple[float, ...]:
    """Mean readings m_j = Omega_N sin(psi + phi_j + 90 deg) + bias of the forward gyro (deg/h) at four positions.

    The north finder's model (fogbook.northfinder) with no other error, rounded to 1e-4 deg/h.

    Parameters
    ----------
    latitude_deg : float
        Latitude (deg).
    heading_deg : float
        Heading psi (deg).
    bias_deg_h : float
        Gyro bias (deg/h).

    Returns
    -------
    tuple of float
        The four readings (deg/h).
    """
    om_n = units.EARTH_RATE * math.cos(units.to_si(latitude_deg, "deg"))
    psi = units.to_si(heading_deg, "deg")
    return tuple(round(units.from_si(om_n * math.sin(psi + units.to_si(p, "deg") + math.pi / 2), "deg/h")
                       + bias_deg_h, 4) for p in NF_POSITIONS_DEG)


def _ch7_draw(rng):
    lat, heading, bias = _step(rng, 20.0, 60.0, 0.001), _step(rng, 0.0, 359.9, 0.1), _step(rng, -1.0, 1.0, 0.01)
    while True:
        n_d, k_d = _log_uniform(rng, 0.002, 0.02), _log_uniform(rng, 0.05, 1.0)
        if 5.0 <= math.sqrt(3) * units.to_si(n_d, "deg/sqrt(h)") / units.to_si(k_d, "deg/h/sqrt(h)") <= 3000.0:
            break
    return {"lat_nf_deg": lat, "heading_deg": heading, "bias_nf": bias,
            "readings": nf_readings_deg_h(lat, heading, bias), "N_nf": _log_uniform(rng, 0.002, 0.05),
            "dwell_s": float(rng.choice([30.0, 120.0, 300.0])), "N_dwell": n_d, "K_dwell": k_d,
            "P_idx": int(rng.choice([3, 5, 8, 12])), "sigma_idx_arcsec": _log_uniform(rng, 2.0, 60.0)}


def _ch7_given1(p, course):
    site = "latitude of the site, deg N" + ("" if course else " (the PSINS site)")
    return (f"{_head(course, 'for exercises 7.1 and 7.2')}\nlat_nf_deg = {_lit(p['lat_nf_deg'])}      # {site}\n"
            f"positions_deg = {_lit(NF_POSITIONS_DEG)}   # table positions, counter-clockwise\n"
            f"m_deg_h = {_lit(tuple(p['readings']))}   # forward gyro's mean readings, deg/h")


def _ch7_given2(p, course):
    return (f"{_head(course, 'with lat_nf_deg and positions_deg above')}\nN_nf = {_lit(p['N_nf'])}        # white noise of "
            f"each gyro (angle random walk), deg/√h\ndwell_s = {_lit(p['dwell_s'])}       # dwell at each position, s")


def _ch7_given3(p, course):
    return (f"{_head(course)}\nN_dwell = {_lit(p['N_dwell'])}      # angle random walk, deg/√h\n"
            f"K_dwell = {_lit(p['K_dwell'])}        # rate random walk, deg/h/√h")


def _ch7_given4(p, course):
    return (f"{_head(course, 'with lat_nf_deg above; two orthogonal gyros')}\n"
            f"P_idx = {int(p['P_idx'])}        # table positions, equally spaced 360°/P apart\n"
            f"sigma_idx_arcsec = {_lit(p['sigma_idx_arcsec'])}    # 1σ random index error of each stop, "
            "independent, arcsec")


def _ch7_index_noise(p) -> float:
    """The ``index_noise`` term of the north-finder budget (σ √Σ c_j², c_j of index_weights) for P equally
    spaced positions, two gyros (Book §7.2)."""
    pos = 2 * math.pi * np.arange(int(p["P_idx"])) / int(p["P_idx"])
    errors = northfinder.NorthFinderErrors(index_noise=units.to_si(p["sigma_idx_arcsec"], "arcsec"))
    return northfinder.error_budget(pos, units.to_si(p["heading_deg"], "deg"), units.to_si(p["lat_nf_deg"], "deg"),
                                    60.0, errors).index_noise


def _ch7_heading(p) -> float:
    rates = units.to_si(np.asarray(p["readings"]), "deg/h").reshape(-1, 1)
    return northfinder.heading_from_positions(rates, units.to_si(np.asarray(NF_POSITIONS_DEG), "deg"),
                                              units.to_si(p["lat_nf_deg"], "deg"))


def _ch7_arw_error(p) -> float:
    errors = northfinder.NorthFinderErrors(arw=units.to_si(p["N_nf"], "deg/sqrt(h)"))
    return northfinder.error_budget(units.to_si(np.asarray(NF_POSITIONS_DEG), "deg"), 0.3,
                                    units.to_si(p["lat_nf_deg"], "deg"), p["dwell_s"], errors).total


def _ch7_dwell(p) -> float:
    """The Allan-curve argument (§7.3): the tau of the smallest Allan deviation of ARW + RRW."""
    taus = np.geomspace(1.0, 1e4, 4001)
    adev = np.sqrt(avar_arw(taus, units.to_si(p["N_dwell"], "deg/sqrt(h)"))
                   + avar_rrw(taus, units.to_si(p["K_dwell"], "deg/h/sqrt(h)")))
    return northfinder.allan_optimal_dwell(taus, adev)


# ------------------------------------------------------------------------------ the sheets and exercises

SHEETS: dict[str, Sheet] = {s.id: s for s in [
    Sheet("ch0", "ch0-Foundations-and-Navigation-Exercises",
          {"lat_deg": 34.246, "body": "Earth", "lat_schuler_deg": 34.0, "lat_b_deg": 34.0, "eps_b": 0.01,
           "t_b_h": 1.0}, _ch0_draw, {"given1": _ch0_given1, "given2": _ch0_given2, "given3": _ch0_given3}),
    Sheet("ch1", "ch1-FOG-Random-Error-Exercises",
          {"L_m": 1000.0, "D_m": 0.08, "wavelength_nm": 1550.0, "arw_read": READOFF_GYRO.arw_deg_sqrt_h,
           "bias_read": READOFF_GYRO.bias_instability_deg_h, "seed_read": _READOFF_SEED, "N_white": 0.02,
           "tau_white": 10.0, "B_flat": 0.05, "phi_ar": 0.95, "sigma_w": 0.01}, _ch1_draw,
          {"given1": _ch1_given1, "fig2": _ch1_figure, "given3": _ch1_given3, "given4": _ch1_given4,
           "given5": _ch1_given5}),
    Sheet("ch2", "ch2-Angle-Random-Walk-Exercises",
          {"N_walk": 0.01, "t_walk_h": 1.0, "N_cross": 0.005, "eps_cross": 0.01, "lat_ins_deg": 45.0,
           "N_ins": 0.01, "t_ins_h": 1.0, "radial_m": 1852.0}, _ch2_draw,
          {"given1": _ch2_given1, "given2": _ch2_given2, "given3": _ch2_given3, "given4": _ch2_given4}),
    Sheet("ch3", "ch3-Alignment-Exercises", {"lat_align_deg": 45.0, "eps_east": 0.01, "accel_bias_ug": 100.0},
          _ch3_draw, {"given1": _ch3_given1, "given2": _ch3_given2}),
    Sheet("ch4", "ch4-Rotation-Vector-Exercises",
          {"n_samples": 2, "alpha_deg": 1.0, "psi_hz": 5.0, "dt_s": 0.01, "alpha4_deg": 0.5, "psi4_hz": 20.0,
           "limit_deg_h": 0.001}, _ch4_draw, {"given1": _ch4_given1, "given2": _ch4_given2, "given4": _ch4_given4}),
    Sheet("ch5", "ch5-Dynamic-Self-Alignment-Exercises",
          {"lat5_deg": 34.0, "dt_g_s": 600.0, "eps5_east": 0.01, "grad5_east_ug": 200.0, "roll_amp_deg": 10.0,
           "roll_period_s": 8.0, "lever_m": 5.0}, _ch5_draw,
          {"given1": _ch5_given1, "given2": _ch5_given2, "given3": _ch5_given3}),
    Sheet("ch6", "ch6-Fault-Prediction-Exercises",
          {"series": GREY_SERIES, "F": 1.0, "H": 1.0, "P": 1.0, "R": 1.0, "Q": 0.1, "V": 6.0, "sigma1_deg": 0.02,
           "sigma2_deg": 0.05, "nis_dim": 2, "nis_window": 50}, _ch6_draw,
          {"given1": _ch6_given1, "given3": _ch6_given3, "given5": _ch6_given5, "given6": _ch6_given6}),
    Sheet("ch7", "ch7-North-Finder-Exercises",
          {"lat_nf_deg": NF_LATITUDE_DEG, "heading_deg": NF_HEADING_DEG, "bias_nf": NF_BIAS_DEG_H,
           "readings": nf_readings_deg_h(), "N_nf": 0.01, "dwell_s": 60.0, "N_dwell": 0.005, "K_dwell": 0.3,
           "P_idx": 6, "sigma_idx_arcsec": 10.0},
          _ch7_draw, {"given1": _ch7_given1, "given2": _ch7_given2, "given3": _ch7_given3, "given4": _ch7_given4}),
]}

_CONING_SIGN = ("coning_drift returns the drift about the cone axis with its sign (positive = over-rotation; this "
                "algorithm under-rotates, so it is negative); its size alone is accepted too")


def _exercises() -> dict[str, Exercise]:
    E = Exercise
    items = [
        E("ch0.earth-rate", "00-Getting-Started",
          "Earth-rate vector ω_ie^n (east, north, up) seen by a level ENU triad at latitude lat_deg.",
          "rate", _ch0_earth_rate, 0.01, "ω_ie (0, cos L, sin L).", sheet="ch0", answer="w_enu", size=3,
          names=("east", "north", "up"), derivation="ω_ie^n = Ω (0, cos L, sin L): the axis has no east part"),
        E("ch4.schuler-period", "06-Strapdown-Navigation",
          "Schuler period 2π√(R/g) for the radius R_m and gravity g_ms2 given (self-study: Earth at 34° N).",
          "time", _ch0_schuler, 0.01, "2π√(R/g).", sheet="ch0", answer="T_s", sign_note="a period is positive",
          derivation="δv' = −g φ, φ' = δv/R: δv'' = −(g/R) δv, ω_s = √(g/R), T = 2π√(R/g)"),
        E("ch0.bias-latitude-error", "06b-INS-Error-Model-and-GNSS",
          "1σ latitude error δL after t_b_h of a static INS at lat_b_deg whose only error is a random turn-on bias "
          "of 1σ eps_b on the east gyro (self-study: 34° N, 0.01 °/h, 1 h) — derive it first; the Earth-rate terms "
          "may be dropped (over an hour they move it by under 2 %).", "angle", _ch0_bias_latitude, 0.03,
          "with Ω = 0 the north channel is φ_E' = −δv_N/R_M − ε_E, δv_N' = g φ_E, δL' = δv_N/R_M: "
          "what does (φ_E + δL)' equal?", sheet="ch0", answer="sigma_lat",
          sign_note="a standard deviation is positive",
          derivation="(φ_E + δL)' = −ε_E, φ_E = −(ε_E/ω_s) sin ω_s t: δL = −ε_E (t − sin(ω_s t)/ω_s), "
                     "σ_δL = σ_ε (t − sin(ω_s t)/ω_s), ω_s = √(g/R_M)"),
        E("ch1.sagnac-scale-factor", "01-FOG-Error-Sources",
          "Sagnac scale factor 2πLD/(λc) of the coil given (self-study: 1000 m, 8 cm, 1550 nm), in s.",
          "time", _ch1_sagnac, 0.01, "the phase per unit rate: radians of phase per rad/s.", sheet="ch1",
          answer="scale_factor"),
        E("ch1.read-arw", "02-Allan-Variance",
          "Read the angle random walk N off the Allan curve given.",
          "arw", lambda p: units.to_si(p["arw_read"], "deg/sqrt(h)"), 0.15,
          "on the -1/2 slope, N is the deviation at τ = 1 s (extend the line if needed).", sheet="ch1",
          answer="N_read"),
        E("ch1.read-bias", "02-Allan-Variance",
          "Read the bias instability B off the same curve.",
          "rate", lambda p: units.to_si(p["bias_read"], "deg/h"), 0.15,
          "the flat bottom of the curve is 0.664 B, not B.", sheet="ch1", answer="B_read"),
        E("ch1.allan-white", "02-Allan-Variance",
          "Allan deviation at τ = tau_s of white rate noise N_white (self-study: 10 s, 0.02 °/√h).",
          "rate", _ch1_allan_white, 0.02, "σ(τ) = N/√τ with N in SI (rad/√s).", sheet="ch1", answer="sigma_tau",
          derivation="a τ-mean of white noise has variance N²/τ; σ²(τ) = ½ E(ȳ₂ − ȳ₁)² = N²/τ"),
        E("ch1.bias-flat", "02-Allan-Variance",
          "Height of the flat part of the Allan deviation for bias instability B_flat (self-study: 0.05 °/h).",
          "rate", _ch1_bias_flat, 0.02, "the flat part sits at √(2 ln 2/π) B.", sheet="ch1", answer="floor"),
        E("ch1.ar1-std", "03-ARMA-Models",
          "Standard deviation of an AR(1) gyro drift x_k = φ x_(k-1) + w_k (self-study: φ = 0.95, σ_w = 0.01 °/h).",
          "rate", _ch1_ar1_std, 0.02, "the stationary variance is σ_w² / (1 − φ²).", sheet="ch1", answer="sigma_x",
          sign_note="a standard deviation is positive", derivation="Var x = φ² Var x + σ_w²: σ_x = σ_w/√(1 − φ²)"),
        E("ch4.coning-coefficients", "08-Rotation-Vector-Algorithms",
          "The coning-optimised coefficients k_i of the n-sample algorithm φ = Σ Δθ_j + Σ k_i Δθ_i × Δθ_n "
          "(self-study: n = 2, φ = Δθ₁ + Δθ₂ + k Δθ₁ × Δθ₂).",
          "dimensionless", _ch4_coefficients, 0.01, "match the series of the exact coning correction.",
          sheet="ch4", answer="k", size=lambda p: int(p["n_samples"]) - 1, mode="each"),
        E("ch4.longest-period", "08b-Coning-Error-Analysis",
          "Longest gyro sampling period keeping the 2-sample optimal coning drift below limit_deg_h "
          "(self-study: 0.001 °/h at Ψ = 20 Hz, α = 0.5°).", "time", _ch4_longest_period, 0.05,
          "the residual drift scales as T⁴: one evaluation and a power law get you close.", sheet="ch4",
          answer="T_max", derivation="T ≈ (60 D / (Ω sin²α))^(1/4) / Ω, refined on exercise 4.3's drift"),
        E("ch2.angle-walk-1h", "05-Angle-Random-Walk",
          "1σ angle error after t_walk_h of integrating a gyro with ARW N_walk (self-study: 1 h, 0.01 °/√h).",
          "angle", _ch2_angle_walk, 0.02, "σ_θ(t) = N √t; mind the hours inside °/√h.", sheet="ch2",
          answer="sigma_theta", sign_note="a standard deviation is positive",
          derivation="θ = ∫ n dt with E n(t)n(s) = N² δ(t − s): Var θ = N² t"),
        E("ch2.crossover-time", "05-Angle-Random-Walk",
          "After how long does the bias drift eps_cross overtake the angle random walk N_cross "
          "(self-study: 0.01 °/h, 0.005 °/√h)?", "time", _ch2_crossover, 0.02, "equate N √t and ε t.",
          sheet="ch2", answer="t_star", derivation="N √t = ε t: t* = (N/ε)²"),
        E("ch2.static-heading-1h", "05-Angle-Random-Walk",
          "1σ heading error of a static INS at lat_ins_deg after t_ins_h, ARW N_ins on all gyros "
          "(self-study: 45° N, 1 h, 0.01 °/√h) — derive it first; the Earth-rate terms of the error equations may be "
          "dropped (over two hours they move it by under 0.5 %).", "angle", _ch2_heading,
          0.03, "not just N √t: with Ω = 0, φ_U' = tan L δv_E / R_N − w_U = tan L p_E' / R_N − w_U, and the east "
          "position p_E is the Schuler loop's response to the north gyro's noise, independent of w_U.",
          sheet="ch2", answer="sigma_psi", sign_note="a standard deviation is positive",
          derivation="σ_ψ² = N² [t + tan²L I(t)], I(t) = ∫₀ᵗ (1 − cos ω_s u)² du = 3t/2 − 2 sin(ω_s t)/ω_s + "
                     "sin(2ω_s t)/(4ω_s), ω_s = √(g/R_N)"),
        E("ch2.required-arw-1nmi", "05-Angle-Random-Walk",
          "ARW the gyros may have (white noise only) for a static INS at lat_ins_deg to keep its 1σ radial "
          "horizontal position error √(σ_E² + σ_N²) (both axes together, not one axis) within radial_m after "
          "t_ins_h (self-study: 45° N, 1 nmi, 1 h) — derive it first, Earth-rate terms dropped as in 2.3.",
          "arw", _ch2_required, 0.03,
          "each level channel's position is R (1 − cos ω_s u) times the gyro noise u seconds ago; radial means "
          "√(σ_E² + σ_N²), both axes together, not one axis.", sheet="ch2", answer="N_max",
          sign_note="an ARW coefficient is positive",
          derivation="σ_E² = N² R_N² I_N(t), σ_N² = N² R_M² I_M(t) (I of exercise 2.3 with ω = √(g/R)): "
                     "N_max = r / √(R_N² I_N + R_M² I_M)"),
        E("ch7.heading-four-positions", "12-North-Finder",
          "Heading from the four mean readings m_deg_h of one forward gyro at 0/90/180/270°.",
          "angle", _ch7_heading, 0.005, "differences of readings 180° apart cancel the bias; atan2 picks the quadrant.",
          sheet="ch7", answer="psi", abs_tol=units.to_si(0.2, "deg"), period=2 * math.pi,
          sign_note="the library's yaw is counter-clockwise from north (ENU); a clockwise azimuth has the other sign"),
        E("ch7.arw-heading-error", "12-North-Finder",
          "1σ north-finding error of two gyros in four positions at lat_nf_deg, dwell dwell_s each, white noise "
          "N_nf only (self-study: 34.246° N, 60 s, 0.01 °/√h).", "angle", _ch7_arw_error, 0.03,
          "each dwell mean has σ = N/√T; least squares over 8 readings.", sheet="ch7", answer="sigma_psi",
          sign_note="a standard deviation is positive", derivation="σ_ψ = N / (2 Ω cos L √T)"),
        E("ch7.optimal-dwell", "12-North-Finder",
          "By the Allan-curve argument, the best dwell for gyros with ARW N_dwell and rate random walk K_dwell "
          "(self-study: 0.005 °/√h, 0.3 °/h/√h).", "time", _ch7_dwell, 0.05,
          "minimise σ²(τ) = N²/τ + K²τ/3 (eqs. 1-4 and 1-8).", sheet="ch7", answer="T_best",
          derivation="d/dτ (N²/τ + K²τ/3) = 0: τ* = √3 N/K"),
        E("ch7.index-noise", "12-North-Finder",
          "1σ heading error of two orthogonal gyros in P_idx equally spaced positions from independent random index "
          "errors of 1σ sigma_idx_arcsec, one per stop (self-study: 6 positions, 10″) — derive the weights first.",
          "angle", _ch7_index_noise, 0.02,
          "an index error δφ_j makes the two readings at stop j those of the heading ψ + δφ_j; a common δφ at every "
          "stop is a heading change δφ.", sheet="ch7", answer="sigma_idx_psi",
          sign_note="a standard deviation is positive",
          derivation="δψ = Σ c_j δφ_j, Σ c_j = 1 and by symmetry c_j = 1/P: |c|² = 1/P, σ_ψ = σ_idx/√P"),
        E("ch5.gravity-cone-angle", "09-Dynamic-Self-Alignment",
          "Angle between the gravity vectors g(t1) and g(t2) in the inertial frame frozen at t1, dt_g_s apart, at "
          "lat5_deg (self-study: 34° N, 600 s) — derive it first.", "angle", _ch5_cone_angle, 0.01,
          "g turns on a cone about the Earth's axis; its half-angle is 90° − L, so the chord is 2g cos L sin(ΩΔt/2).",
          sheet="ch5", answer="theta_g", sign_note="an angle between two vectors is positive",
          derivation="θ = 2 arcsin(cos L sin(Ω Δt / 2))"),
        E("ch5.fine-heading-limit", "09-Dynamic-Self-Alignment",
          "Steady-state heading error φ_U of a fine alignment with east gyro bias eps5_east and east accelerometer "
          "bias grad5_east_ug at lat5_deg (self-study: 34° N, 0.01 °/h, 200 µg), signed in the equations' "
          "convention — derive it first.", "angle", _ch5_heading_limit, 0.02,
          "set every derivative and δv to zero: δv_E' = 0 gives φ_N, then φ_E' = 0 gives φ_U.", sheet="ch5",
          answer="phi_u", sign_note="in φ' = φ × ω_ie − ε an east gyro bias alone gives a negative φ_U",
          derivation="φ_U = ∇_E tan L / g − ε_E / (Ω cos L)"),
        E("ch5.lever-arm-acceleration", "09-Dynamic-Self-Alignment",
          "Peak centripetal (lever-arm) acceleration |ω × (ω × r)| of an IMU lever_m above the roll axis of a ship "
          "rolling with amplitude roll_amp_deg and period roll_period_s (self-study: 5 m, 10°, 8 s).",
          "acceleration", _ch5_lever, 0.02, "|ω × (ω × r)| = ω² r for ω ⊥ r; ω peaks at θ_m 2π/T_r.", sheet="ch5",
          answer="a_lever", sign_note="a magnitude is positive"),
        E("ch6.grey-development-coefficient", "10-Fault-Prediction-Data-and-Grey-Models",
          "Development coefficient a of GM(1,1) fitted to the series given (self-study: Liu Sifeng's example).",
          "dimensionless", _ch6_grey_a, 0.01,
          "least squares of x0(k) = -a z1(k) + b with z1 the mean of consecutive accumulated values.",
          sheet="ch6", answer="a",
          sign_note="a is the coefficient of x⁰(k) = −a z¹(k) + b, so a growing series has a < 0"),
        E("ch6.grey-forecast", "10-Fault-Prediction-Data-and-Grey-Models",
          "The GM(1,1) forecast of the sixth value of the same series.", "dimensionless",
          _ch6_grey_next, 0.01, "restore x1 by the exponential response, then difference it.", sheet="ch6",
          answer="x6"),
        E("ch6.fading-factor", "11-Fault-Prediction-Filters",
          "Fading factor λ of a scalar strong tracking filter with the F, H, P, R, Q and innovation variance "
          "estimate V given (self-study: F = H = P = R = 1, Q = 0.1, V = 6; β = 1).", "dimensionless",
          _ch6_fading, 0.01, "λ = max(1, tr N / tr M), N = V − HQHᵀ − βR, M = HFPFᵀHᵀ.", sheet="ch6",
          answer="lam"),
        E("ch6.fusion-weight", "11-Fault-Prediction-Filters",
          "Weight of estimate 1 in the minimum-variance fusion x = w x₁ + (1 − w) x₂ of two independent estimates "
          "with 1σ sigma1_deg and sigma2_deg (self-study: 0.02°, 0.05°) — derive it first.", "dimensionless",
          _ch6_fusion_weight, 0.01, "minimise w²σ₁² + (1 − w)²σ₂² over w.", sheet="ch6", answer="w1",
          sign_note="a weight of a minimum-variance fusion is between 0 and 1",
          derivation="w₁ = (1/σ₁²) / (1/σ₁² + 1/σ₂²)"),
        E("ch6.nis-mean-std", "11-Fault-Prediction-Filters",
          "Standard deviation of the K-step mean NIS of a consistent filter with m-dimensional innovations "
          "(self-study: m = 2, K = 50) — derive it first.", "dimensionless", _ch6_nis_std, 0.01,
          "whiten ν: the NIS is a sum of m squared independent unit normals; E z⁴ = 3.", sheet="ch6",
          answer="sd_nis", sign_note="a standard deviation is positive", derivation="E NIS = m, Var NIS = 2m, "
          "σ of the K-step mean = √(2m/K)"),
        E("ch4.uncompensated-coning", "08b-Coning-Error-Analysis",
          "Coning drift without compensation, one increment per update (self-study: α = 1°, Ψ = 5 Hz, T = 10 ms).",
          "rate", _ch4_uncompensated, 0.05, "½ Ω sin²α (1 − sin ΩT/(ΩT)) for one increment per update.",
          sheet="ch4", answer="drift_unc", sign="either", sign_note=_CONING_SIGN),
        E("ch4.two-sample-residual", "08b-Coning-Error-Analysis",
          "Residual coning drift of the 2-sample optimal algorithm, same motion and T.",
          "rate", _ch4_residual, 0.05, "the residual grows as (ΩT)⁴ for two samples.", sheet="ch4",
          answer="drift_2", sign="either", sign_note=_CONING_SIGN,
          derivation="drift = Ω sin²α [x − ½ sin 2x − (8/3) sin x sin²(x/2)] / (2x) ≈ α² Ω (Ωh)⁴/960, x = ΩT"),
        E("ch3.heading-from-east-bias", "07-Vehicle-Alignment",
          "Heading error of a static alignment at lat_align_deg from an east gyro bias eps_east "
          "(self-study: 45° N, 0.01 °/h).", "angle", _ch3_heading, 0.02, "ε_E / (ω_ie cos L).", sheet="ch3",
          answer="dpsi", derivation="φ_E' = 0 with φ_N = 0: Ω cos L φ_U = ε_E"),
        E("ch3.level-from-accel-bias", "07-Vehicle-Alignment",
          "Level (tilt) error at lat_align_deg from a horizontal accelerometer bias accel_bias_ug "
          "(self-study: 45° N, 100 µg).", "angle", _ch3_level, 0.02, "∇ / g.", sheet="ch3", answer="dtilt",
          derivation="δv' = g φ + ∇ = 0 at steady state: φ = ∇/g"),
    ]
    return {ex.id: ex for ex in items}


#: every exercise by id
EXERCISES: dict[str, Exercise] = _exercises()


def exercise(exercise_id: str) -> Exercise:
    """The :class:`Exercise` ``exercise_id`` (its question, quantity and accepted units).

    Parameters
    ----------
    exercise_id : str
        The exercise.

    Returns
    -------
    Exercise
        The exercise.

    Raises
    ------
    ValueError
        For an unknown ``exercise_id``.
    """
    if exercise_id not in EXERCISES:
        raise ValueError(f"unknown exercise {exercise_id!r}; known: {', '.join(sorted(EXERCISES))}")
    return EXERCISES[exercise_id]
