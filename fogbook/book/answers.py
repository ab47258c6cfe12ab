"""Reading and judging an exercise answer: the rules both kinds of check share, with no imports at all.

Two checks use these rules. The open checker, :func:`fogbook.book.exercises.check`, calls them for
self-study feedback. A graded course (``fogbook course init``) copies the source text of
:func:`read_answer` and :func:`judge` into every hidden test, with that course's key written in as a
literal, so a graded test trusts nothing a student could import or patch: no fogbook, no numpy, no
module of the standard library. For the same reason :func:`judge` calls no built-in function (a
notebook may rebind ``abs`` or ``len``): it takes the built-in types from literals and uses operators
only. The hidden test reads the answer first and only then defines the judge holding the key.

An answer is

* a number (int, float, numpy scalar) in SI;
* a string ``"<number> <unit>"``: ``"0.01 deg/sqrt(h)"``, ``"0.591 ms"``, ``"590 µs"``, ``"12.4 deg/hr"``,
  ``"2/3"`` (a fraction), ``"84.4 min"``; the unit's spelling is forgiving (°, µ/μ, √, hr, sec, degrees ...);
* for a vector, a list, tuple or numpy array of numbers (SI) or of unit strings, or one string
  ``"[0, 12.4, 8.5] deg/h"``.

A single-value answer may also be a one-element array (what ``fogbook.arw.static_error_sigma(...).heading``
gives for one time).
"""
from __future__ import annotations

__all__ = ["read_answer", "judge", "VERDICTS", "MESSAGES", "feedback_text"]

#: what :func:`judge` returns
VERDICTS = ("right", "sign", "close", "wrong")


def read_answer(answer, units, size=1, names=()):
    """The answer's values in SI and the unit it was written in.

    Parameters
    ----------
    answer : number, str or sequence
        What the student assigned: a number (read as SI), a string "value unit" ("0.01 deg/sqrt(h)",
        "[1, 2] m/s"), or a flat sequence of numbers.
    units : mapping of str to float
        Each accepted unit (its usual spelling, the SI unit first) to its SI factor.
    size : int or None
        Number of values expected; None accepts any number.
    names : sequence of str
        Names of the components, used in messages ("east", "north", "up").

    Returns
    -------
    values : tuple of float
        The answer's values in SI (``size`` of them).
    unit : str or None
        The unit it was written in, spelled as in ``units`` ("deg/hr" gives "deg/h"); None for bare numbers.

    Raises
    ------
    ValueError
        Saying what was expected: for None, a type that is not a number, string or sequence, unreadable text,
        a unit that is not one of ``units`` (the message says "is not a unit of this quantity") or the wrong
        number of values.
    """
    words = {"degree": "deg", "degrees": "deg", "degs": "deg", "hr": "h", "hrs": "h", "hour": "h",
             "hours": "h", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "mins": "min",
             "minute": "min", "minutes": "min", "radian": "rad", "radians": "rad", "rads": "rad",
             "msec": "ms", "usec": "us", "sqrth": "sqrt(h)", "sqrthr": "sqrt(h)", "sqrts": "sqrt(s)",
             "sqrthz": "sqrt(hz)", "arcmins": "arcmin", "arcsecs": "arcsec"}
    hint = "a number (SI) or a string with a unit such as '0.01 deg/sqrt(h)'"

    def spelling(text):
        """The unit with its spelling made uniform: lower case, no spaces, ascii, whole words mapped."""
        for a, b in (("°", "deg"), ("º", "deg"), ("µ", "u"), ("μ", "u"), ("√", "sqrt"), ("²", "^2"),
                     ("**", "^"), (" ", "")):
            text = text.replace(a, b)
        out, word = "", ""
        for ch in text.lower() + "\0":
            if ch.isalpha():
                word += ch
                continue
            if word:
                out += words.get(word, word)
                word = ""
            if ch != "\0":
                out += ch
        return out

    table = {spelling(u): (u, f) for u, f in units.items()}
    listed = ", ".join(units)

    def lead(text):
        """``(number, rest)``: the number (or fraction a/b) text starts with, or None."""
        def numeral(s):
            i, n = 0, len(s)
            if i < n and s[i] in "+-":
                i += 1
            start = i
            while i < n and s[i].isdigit():
                i += 1
            if i < n and s[i] == ".":
                i += 1
                while i < n and s[i].isdigit():
                    i += 1
            if i == start or s[start:i] == ".":
                return None
            if i < n and s[i] in "eE":
                j = i + 1
                if j < n and s[j] in "+-":
                    j += 1
                if j < n and s[j].isdigit():
                    while j < n and s[j].isdigit():
                        j += 1
                    i = j
            return float(s[:i]), s[i:]

        first = numeral(text)
        if first is None:
            return None
        value, rest = first
        tail = rest.lstrip()
        if tail.startswith("/"):
            second = numeral(tail[1:].lstrip())
            if second is not None:
                if second[0] == 0:
                    raise ValueError(f"{text!r} divides by zero")
                value, rest = value / second[0], second[1]
        return value, rest

    def factor(unit, text):
        if not unit:
            return 1.0, None
        key = spelling(unit)
        if key not in table:
            raise ValueError(f"unit {unit!r} in {text!r} is not a unit of this quantity; use one of {listed}")
        return table[key][1], table[key][0]

    def finite(v, text):
        if v - v != 0:                              # nan or inf
            raise ValueError(f"answer must be finite, got {text}")
        return v

    def from_text(text):
        """values (SI) and unit of a string: '<n> <unit>' or '[a, b, c] <unit>'."""
        s = text.strip()
        if s[:1] in ("[", "("):
            close = "]" if s[0] == "[" else ")"
            end = s.find(close)
            if end < 0:
                raise ValueError(f"answer {text!r} opens {s[0]!r} but does not close it")
            nums = []
            for part in s[1:end].replace(",", " ").replace(";", " ").split():
                got = lead(part)
                if got is None or got[1].strip():
                    raise ValueError(f"{part!r} in {text!r} is not a number")
                nums.append(got[0])
            f, unit = factor(s[end + 1:].strip(), text)
            return [finite(v * f, repr(text)) for v in nums], unit
        got = lead(s)
        if got is None:
            raise ValueError(f"answer {text!r} must be a number followed by a unit, e.g. '0.01 deg/sqrt(h)'")
        f, unit = factor(got[1].strip(), text)
        return [finite(got[0] * f, repr(text))], unit

    def one(item, where):
        """values and unit of a scalar item (a number or a string)."""
        if item is None:
            raise ValueError(f"{where} is None: no answer yet — assign {hint}")
        if isinstance(item, bool):
            raise ValueError(f"{where} is {item}, not a number: assign {hint}")
        if isinstance(item, str):
            return from_text(item)
        if isinstance(item, (int, float)) or (hasattr(item, "__float__") and not isinstance(item, complex)):
            return [finite(float(item), repr(item))], None      # also Fraction, Decimal
        raise ValueError(f"{where} is a {type(item).__name__}, which is not a number: assign {hint}")

    shape = None
    if hasattr(answer, "tolist") and hasattr(answer, "shape") and not isinstance(answer, str):
        shape = tuple(answer.shape)
        answer = answer.tolist()                    # numpy scalars and arrays become Python numbers and lists
    want = ("a single value" if size == 1 else
            f"{size} values" + (f" ({', '.join(names)})" if names else "") if size else "values")
    if isinstance(answer, (list, tuple)):
        if shape is None:
            shape = (len(answer),)
        values, unit = [], None
        for i, item in enumerate(answer):
            if isinstance(item, (list, tuple)):
                raise ValueError(f"expected {want}, got a nested sequence of shape {shape}: give a flat "
                                 "list or a 1-D array")
            got, u = one(item, f"element {i}")
            if len(got) != 1:
                raise ValueError(f"element {i} ({item!r}) holds {len(got)} values, not one")
            values += got
            unit = unit or u
    else:
        values, unit = one(answer, "the answer")
    if size is not None and len(values) != size:
        if size == 1:
            raise ValueError(f"expected a single value, got {len(values)} values"
                             + (f" (an array of shape {shape})" if shape is not None else ""))
        raise ValueError(f"expected {want}, got {len(values)}" + (f" (shape {shape})" if shape else "")
                         + f": give a list or array of {size} numbers, or e.g. '[a, b, c] deg/h'")
    return tuple(values), unit


def judge(values, key, rel_tol, abs_tol=0.0, period=0.0, sign="signed", mode="norm"):
    """The verdict on ``values`` against ``key``.

    ``"right"`` within the tolerance, ``"sign"`` right but for the sign, ``"close"`` within three times
    the tolerance, else ``"wrong"``. A vector is compared by the norm of its error against the key's norm
    (``mode="norm"``) or component by component (``mode="each"``, for lists of coefficients). Anything that is
    not a tuple of exact floats of the key's length is "wrong".

    Parameters
    ----------
    values : tuple of float
        The answer in SI (from :func:`read_answer`).
    key : tuple of float
        The right answer in SI.
    rel_tol : float
        Tolerance relative to ``|key|``, used when ``abs_tol`` is zero.
    abs_tol : float
        Absolute tolerance (SI); used when nonzero.
    period : float
        Nonzero: a single value is compared modulo ``period`` (an angle modulo 2π).
    sign : {"signed", "either"}
        ``"either"`` accepts ``-values`` as well (a drift whose sign depends on the convention); ``"signed"``
        calls a value right only with the key's sign, and says "sign" when only the sign is wrong.
    mode : {"norm", "each"}
        How a vector is compared (see above).

    Returns
    -------
    str
        ``"right"``, ``"sign"``, ``"close"`` or ``"wrong"``.
    """
    FLOAT, TUPLE, TYPE = (0.0).__class__, ().__class__, (0).__class__.__class__
    if TYPE(values) is not TUPLE or TYPE(key) is not TUPLE:
        return "wrong"
    n = 0
    for v in values:
        if TYPE(v) is not FLOAT:
            return "wrong"
        n += 1
    m = 0
    for k in key:
        m += 1
    if n != m or n == 0:
        return "wrong"

    def ratio(d, scale):
        """d / scale, with a zero scale (a zero key component) read as: exact or infinitely far"""
        return d / scale if scale else (0.0 if d == 0 else 1e300)

    def score(flip):
        """error of flip * values in units of the tolerance"""
        if period and n == 1:
            d = (flip * values[0] - key[0]) % period
            if d > period / 2:
                d = d - period
            d = d if d >= 0 else -d
            k0 = key[0] if key[0] >= 0 else -key[0]
            return ratio(d, abs_tol if abs_tol else rel_tol * k0)
        if mode == "each":
            worst, i = 0.0, 0
            for v in values:
                d, k = flip * v - key[i], key[i]
                d, k = (d if d >= 0 else -d), (k if k >= 0 else -k)
                e = ratio(d, abs_tol if abs_tol else rel_tol * k)
                worst = e if e > worst else worst
                i += 1
            return worst
        dd, kk, i = 0.0, 0.0, 0
        for v in values:
            dd, kk, i = dd + (flip * v - key[i]) ** 2, kk + key[i] ** 2, i + 1
        return ratio(dd ** 0.5, abs_tol if abs_tol else rel_tol * kk ** 0.5)

    s = score(1.0)
    if sign == "either":
        flipped = score(-1.0)
        s = flipped if flipped < s else s
    if s <= 1:
        return "right"
    if sign == "signed" and score(-1.0) <= 1:
        return "sign"
    return "close" if s <= 3 else "wrong"


#: the exercise checker's feedback, by language ("en", "zh"; ``fogbook.language``): ``str.format``
#: templates that :func:`fogbook.book.exercises.check` fills (the numbers and units stay as given)
MESSAGES = {
    "right": {"en": "{given}: right ({tolerance}).{note}", "zh": "{given}：正确（{tolerance}）。{note}"},
    "sign-note": {"en": " Sign: {sign_note}.", "zh": " 符号约定：{sign_note}。"},
    "sign": {"en": "{given}: the size is right but the sign is not — {sign_note}.",
             "zh": "{given}：大小正确，但符号不对——{sign_note}。"},
    "sign-default": {"en": "check the sign convention", "zh": "请检查符号约定"},
    "check-units": {"en": "{given}: the number looks right but the unit does not — which unit did you compute "
                          "in? Give it, e.g. '{typed} <unit>'.",
                    "zh": "{given}：数值看来正确，但单位不对——你是用哪个单位算的？请写明单位，例如 '{typed} <unit>'。"},
    "close": {"en": "{given}: close, but outside the tolerance ({tolerance}) — check your read-off or rounding.{hint}",
              "zh": "{given}：接近，但超出容差（{tolerance}）——请检查读数或舍入。{hint}"},
    "wrong": {"en": "{given}: not right.{hint}", "zh": "{given}：不正确。{hint}"},
    "hint": {"en": " Hint: {hint}", "zh": " 提示：{hint}"},
    "within-rel": {"en": "within {value:g} %", "zh": "相对误差 {value:g} % 以内"},
    "within-abs": {"en": "within {value:g} {unit}", "zh": "误差 {value:g} {unit} 以内"},
    "unreadable": {"en": "{detail}", "zh": "无法读取这个答案：{detail}"},
}


def feedback_text(key, lang="en", **fields):
    """The feedback message ``key`` of :data:`MESSAGES` in ``lang``, filled with ``fields``.

    Parameters
    ----------
    key : str
        A key of :data:`MESSAGES`.
    lang : {"en", "zh"}
        Language of the message.
    **fields
        Values for the message's ``{placeholders}``.

    Returns
    -------
    str
        The filled message.

    Raises
    ------
    ValueError
        If ``key`` is not a message key or ``lang`` is neither "en" nor "zh".
    """
    if key not in MESSAGES:
        raise ValueError(f"key must be one of {sorted(MESSAGES)}, got {key!r}")
    if lang not in MESSAGES[key]:
        raise ValueError(f"lang must be 'en' or 'zh', got {lang!r}")
    return MESSAGES[key][lang].format(**fields)
