"""Criteria of the claim ledger: a stated rule, with its reason, that turns a value into a verdict.

Every criterion carries ``why``: the reason its limit or tolerance is what it is (the book's printed
precision, a physical bound, the measurement's uncertainty), fixed before the result is seen. A
criterion is plain data (:attr:`Criterion.spec`) and can be rebuilt from its record
(:func:`criterion_from_spec`), so the ledger re-checks every stored verdict (``fogbook claims --recheck``).

Values are judged in the form the ledger stores them (plain JSON: lists for arrays, dicts, strings and
:class:`~fogbook.book.ensemble.Ensemble` records), so the re-check sees exactly what the notebook saw.

Verdicts
--------
``holds``
    the value supports the claim as stated;
``holds-under-metric``
    (``by_metric`` only) it holds under some of the named metrics and fails the others;
``does-not-hold``
    the value contradicts the claim;
``undecided``
    an ensemble's confidence interval straddles the criterion's boundary (a tie is undecided too); the
    judgement says how many runs would decide it.

A deterministic value (a closed form, an exact computation) is judged as a number: inclusive limits for
:func:`within`, :func:`at_most`, :func:`at_least`, :func:`between`, strict ones for :func:`below` and
:func:`above`. An ensemble is judged by its interval, and always strictly: the whole interval must clear
the boundary, so a tie is never a pass.
"""
from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .ensemble import Ensemble

__all__ = [
    "VERDICTS", "Judgement", "Criterion", "within", "at_most", "at_least", "below", "above", "between",
    "ranking", "equals", "predicate", "by_metric", "criterion_from_spec", "decode_value", "encode_value",
]

#: the four verdicts
VERDICTS = ("holds", "holds-under-metric", "does-not-hold", "undecided")


# --------------------------------------------------------------------------- stored form of values

def encode_value(value: Any, *, nonfinite: str = "raise") -> Any:
    """Plain-JSON form of a value a criterion judges (Ensembles as ``{"ensemble": ...}``).

    Parameters
    ----------
    value : object
        Number, string, sequence, array, dict or Ensemble.
    nonfinite : {"raise", "text"}
        A non-finite number raises (for judged values) or is stored as its text "nan"/"inf" (for printed
        values).

    Returns
    -------
    object
        The plain-JSON value.

    Raises
    ------
    ValueError
        For a non-finite number with ``nonfinite="raise"``.
    TypeError
        For a value of another type.
    """
    if isinstance(value, Ensemble):
        return value.to_json()
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isfinite(v):
            return v
        if nonfinite == "text":
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        raise ValueError(f"a judged value must be finite, got {v}")
    if isinstance(value, dict):
        return {str(k): encode_value(v, nonfinite=nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        items = value.tolist() if isinstance(value, np.ndarray) else value
        return [encode_value(v, nonfinite=nonfinite) for v in items]
    raise TypeError(f"a judged value must be a number, string, sequence, dict or Ensemble, "
                    f"got {type(value).__name__}")


def decode_value(data: Any) -> Any:
    """Inverse of :func:`encode_value`: Ensembles back as objects, everything else as stored.

    Parameters
    ----------
    data : object
        A stored (plain JSON) value.

    Returns
    -------
    object
        The value.
    """
    if Ensemble.is_json(data):
        return Ensemble.from_json(data)
    if isinstance(data, dict):
        return {k: decode_value(v) for k, v in data.items()}
    if isinstance(data, list):
        return [decode_value(v) for v in data]
    return data


def _numbers(value: Any, what: str) -> np.ndarray:
    if value is None or isinstance(value, (str, dict, Ensemble)):
        raise TypeError(f"{what} needs a number or array of numbers, got {type(value).__name__}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} needs a number or array of numbers, got {type(value).__name__}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} needs finite numbers, got {value!r}")
    return arr


def _fmt(x: float) -> str:
    text = f"{float(x):.4g}"
    return "0" if float(text) == 0.0 else text


# --------------------------------------------------------------------------- judgement

@dataclass(frozen=True)
class Judgement:
    """A verdict with what decided it.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    detail : str
        Explains an ``undecided`` (interval, runs to decide).
    metrics : dict
        The per-metric verdicts of :func:`by_metric`.
    runs_to_decide : int or None
        Runs after which an undecided ensemble would be decided, at today's spread.
    """

    verdict: str
    detail: str = ""
    metrics: dict = field(default_factory=dict)
    runs_to_decide: int | None = None


def _region_judgement(value: Any, lo: float, hi: float, lo_strict: bool, hi_strict: bool,
                      what: str) -> Judgement:
    """Judge a number, an array (every element) or an Ensemble against the region lo..hi."""
    if isinstance(value, Ensemble):
        a, b = value.interval
        if lo < a and b < hi:
            return Judgement("holds")
        if b < lo or a > hi:
            return Judgement("does-not-hold")
        boundary = lo if abs(value.mean - lo) <= abs(value.mean - hi) else hi
        runs = value.runs_to_decide(boundary)
        conf = f"{value.confidence:.0%}"
        tail = ("a tie: no number of runs decides it" if runs is None
                else f"about {runs} runs (now {value.n}) would decide it")
        return Judgement("undecided", f"{conf} interval [{_fmt(a)}, {_fmt(b)}] straddles {_fmt(boundary)}; {tail}",
                         runs_to_decide=runs)
    arr = _numbers(value, what)
    ok_lo = arr > lo if lo_strict else arr >= lo
    ok_hi = arr < hi if hi_strict else arr <= hi
    return Judgement("holds" if bool(np.all(ok_lo & ok_hi)) else "does-not-hold")


# --------------------------------------------------------------------------- the criterion

@dataclass(frozen=True)
class Criterion:
    """A named, serialisable rule with its reason.

    Build criteria with :func:`within`, :func:`at_most`, :func:`at_least`, :func:`below`, :func:`above`,
    :func:`between`, :func:`ranking`, :func:`equals`, :func:`predicate` and :func:`by_metric`.

    Attributes
    ----------
    description : str
        The rule in words.
    spec : dict
        Its type and parameters (plain JSON), from which :func:`criterion_from_spec` rebuilds it.
    why : str
        The reason for the limit.
    """

    description: str
    spec: dict = field(repr=False)
    why: str = ""
    _test: Callable[[Any], Judgement] = field(default=None, repr=False, compare=False)

    def judge(self, value: Any) -> Judgement:
        """The :class:`Judgement` for ``value`` (judged in its stored JSON form).

        Parameters
        ----------
        value : object
            The value (number, array, dict, Ensemble...).

        Returns
        -------
        Judgement
            The verdict and what decided it.
        """
        return self._test(decode_value(encode_value(value)))

    def verdict(self, value: Any) -> str:
        """One of :data:`VERDICTS` for ``value``.

        Parameters
        ----------
        value : object
            The value.

        Returns
        -------
        str
            The verdict.
        """
        return self.judge(value).verdict

    def __str__(self) -> str:
        return self.description


def _why(why: Any) -> str:
    if not isinstance(why, str):
        raise TypeError(f"why must be a string (the reason for the criterion's limit), got {type(why).__name__}")
    return why.strip()


def _make(kind: str, description: str, params: dict, why: str, test: Callable[[Any], Judgement]) -> Criterion:
    why = _why(why)
    return Criterion(description, {"type": kind, **params, "why": why}, why, test)


def within(target: Any, *, rel: float = 0.0, abs: float = 0.0, why: str = "") -> Criterion:
    """Holds when every element (or an ensemble's whole interval) is within ``abs + rel*|target|`` of ``target``.

    Parameters
    ----------
    target : number, array_like or Ensemble
        The value to be near.
    rel, abs : float
        Relative and absolute tolerance, finite, >= 0, not both zero.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    ValueError
        For a bad or missing tolerance, or an Ensemble as the target.
    """
    t = _numbers(target, "within(target)")
    if rel < 0 or abs < 0 or not (math.isfinite(rel) and math.isfinite(abs)):
        raise ValueError(f"within() needs finite rel, abs >= 0, got rel={rel}, abs={abs}")
    if rel == 0.0 and abs == 0.0:
        raise ValueError("within() needs a tolerance: rel > 0 or abs > 0")
    tol = abs + rel * np.abs(t)
    parts = ([f"{rel:.3g} relative"] if rel else []) + ([f"{abs:.3g} absolute"] if abs else [])

    def test(v):
        if isinstance(v, Ensemble):
            if t.ndim:
                raise ValueError("within() judges an Ensemble against a scalar target")
            return _region_judgement(v, float(t - tol), float(t + tol), False, False, "within")
        arr = _numbers(v, "within")
        return Judgement("holds" if bool(np.all(np.abs(arr - t) <= tol)) else "does-not-hold")

    return _make("within", f"within {' + '.join(parts)} of {_fmt_value(t)}",
                 {"target": t.tolist(), "rel": float(rel), "abs": float(abs)}, why, test)


def _fmt_value(t: np.ndarray) -> str:
    return _fmt(float(t)) if t.ndim == 0 else "[" + ", ".join(_fmt(x) for x in t.ravel()) + "]"


def _limit(x: Any, what: str) -> float:
    arr = _numbers(x, what)
    if arr.ndim:
        raise ValueError(f"{what} must be one number")
    return float(arr)


def at_most(limit: float, *, why: str = "") -> Criterion:
    """Holds when every element is <= ``limit`` (an ensemble: its whole interval below ``limit``).

    Parameters
    ----------
    limit : float
        The boundary.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.
    """
    lim = _limit(limit, "at_most(limit)")
    return _make("at_most", f"at most {_fmt(lim)}", {"limit": lim}, why,
                 lambda v: _region_judgement(v, -math.inf, lim, False, False, "at_most"))


def at_least(limit: float, *, why: str = "") -> Criterion:
    """Holds when every element is >= ``limit`` (an ensemble: its whole interval above ``limit``).

    Parameters
    ----------
    limit : float
        The boundary.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.
    """
    lim = _limit(limit, "at_least(limit)")
    return _make("at_least", f"at least {_fmt(lim)}", {"limit": lim}, why,
                 lambda v: _region_judgement(v, lim, math.inf, False, False, "at_least"))


def below(limit: float, *, why: str = "") -> Criterion:
    """Holds when every element is strictly < ``limit``: "A smaller than B" on a difference (a tie fails).

    Parameters
    ----------
    limit : float
        The boundary.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.
    """
    lim = _limit(limit, "below(limit)")
    return _make("below", f"below {_fmt(lim)}", {"limit": lim}, why,
                 lambda v: _region_judgement(v, -math.inf, lim, False, True, "below"))


def above(limit: float, *, why: str = "") -> Criterion:
    """Holds when every element is strictly > ``limit`` (a tie fails).

    Parameters
    ----------
    limit : float
        The boundary.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.
    """
    lim = _limit(limit, "above(limit)")
    return _make("above", f"above {_fmt(lim)}", {"limit": lim}, why,
                 lambda v: _region_judgement(v, lim, math.inf, True, False, "above"))


def between(lo: float, hi: float, *, why: str = "") -> Criterion:
    """Holds when every element lies in ``[lo, hi]`` (an ensemble: its whole interval inside).

    Parameters
    ----------
    lo, hi : float
        The interval, lo <= hi.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    ValueError
        If lo > hi.
    """
    lo, hi = _limit(lo, "between(lo)"), _limit(hi, "between(hi)")
    if not lo <= hi:
        raise ValueError(f"between() needs lo <= hi, got {lo}, {hi}")
    return _make("between", f"between {_fmt(lo)} and {_fmt(hi)}", {"lo": lo, "hi": hi}, why,
                 lambda v: _region_judgement(v, lo, hi, False, False, "between"))


def _combine(verdicts: dict[str, Judgement]) -> Judgement:
    """All hold → holds; any undecided → undecided; some hold → holds-under-metric; none → does-not-hold."""
    undecided = [m for m, j in verdicts.items() if j.verdict == "undecided"]
    passing = [m for m, j in verdicts.items() if j.verdict in ("holds", "holds-under-metric")]
    if undecided:
        runs = [verdicts[m].runs_to_decide for m in undecided]
        known = [r for r in runs if r is not None]
        detail = "; ".join(f"{m}: {verdicts[m].detail}" for m in undecided)
        return Judgement("undecided", detail, verdicts,
                         None if len(known) < len(runs) else max(known))
    if len(passing) == len(verdicts):
        return Judgement("holds", "", verdicts)
    if passing:
        return Judgement("holds-under-metric", "holds under the " + " and ".join(passing) + " metric", verdicts)
    return Judgement("does-not-hold", "", verdicts)


def ranking(*order: str, smaller_is_better: bool = True, why: str = "") -> Criterion:
    """Holds when a mapping ``name -> score`` ranks ``order`` best first, strictly.

    Scores are numbers, or Ensembles on the same seeds: then each neighbouring pair is compared by its
    paired per-seed difference, and a pair whose interval straddles 0 makes the ranking ``undecided``.
    Names in the mapping but not in ``order`` are ignored.

    Parameters
    ----------
    *order : str
        Two or more names, best first.
    smaller_is_better : bool
        Whether the best has the smallest score.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    ValueError
        For fewer than two names.
    """
    if len(order) < 2 or not all(isinstance(n, str) for n in order):
        raise ValueError("ranking() needs two or more names, best first")
    sign = 1.0 if smaller_is_better else -1.0

    def test(value):
        if not isinstance(value, dict):
            raise TypeError(f"ranking needs a dict name -> score, got {type(value).__name__}")
        missing = [n for n in order if n not in value]
        if missing:
            raise ValueError(f"ranking: the value has no score for {missing}")
        steps = {}
        for a, b in zip(order, order[1:]):
            va, vb = value[a], value[b]
            if isinstance(va, Ensemble) or isinstance(vb, Ensemble):
                diff = Ensemble.paired(vb, va)
                diff = Ensemble(tuple(sign * x for x in diff.values), diff.seeds, diff.confidence)
            else:
                diff = sign * (float(_numbers(vb, "ranking")) - float(_numbers(va, "ranking")))
            steps[f"{a} < {b}" if smaller_is_better else f"{a} > {b}"] = \
                _region_judgement(diff, 0.0, math.inf, True, False, "ranking")
        j = _combine(steps)
        if j.verdict == "holds-under-metric":   # a ranking is all or nothing
            return Judgement("does-not-hold", "out of order: " + ", ".join(
                m for m, s in steps.items() if s.verdict == "does-not-hold"), steps)
        return j

    word = "smallest" if smaller_is_better else "largest"
    return _make("ranking", f"ranks {' > '.join(order)} ({word} first)",
                 {"order": list(order), "smaller_is_better": bool(smaller_is_better)}, why, test)


def equals(expected: Any, *, why: str = "") -> Criterion:
    """Holds when the value equals ``expected`` exactly (a category, a chosen model, an integer count).

    Parameters
    ----------
    expected : str, int, bool or sequence
        The value.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    TypeError
        For a real number (compare those with :func:`within`).
    """
    stored = encode_value(expected)
    if isinstance(stored, float):
        raise TypeError("equals() is for categories and counts; compare real numbers with within()")

    def test(v):
        return Judgement("holds" if v == stored else "does-not-hold")

    return _make("equals", f"equals {stored!r}", {"expected": stored}, why, test)


_SAFE = {"np": np, "abs": abs, "min": min, "max": max, "all": all, "any": any, "len": len, "round": round,
         "sum": sum, "float": float, "int": int, "tuple": tuple, "list": list, "sorted": sorted}


def predicate(description: str, expression: str, *, why: str = "") -> Criterion:
    """A rule written as a Python expression in ``v`` (the stored value), e.g. ``"abs(v) < 0.05"``.

    The expression must use ``v``; it sees ``np`` and a few builtins (abs, min, max, all, any, len, round,
    sum, float, int, tuple, list, sorted), and the value in its stored form (lists for arrays). Being text,
    it is stored with the claim and re-evaluated by the re-check.

    Parameters
    ----------
    description : str
        The rule in words, not empty.
    expression : str
        A Python expression in ``v``.
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    ValueError
        For an empty description, or an expression that is not valid Python or does not use ``v``.
    TypeError
        If ``expression`` is not a string.
    """
    if not isinstance(description, str) or not description.strip():
        raise ValueError("description must not be empty")
    if not isinstance(expression, str):
        raise TypeError(f"expression must be a string in v (e.g. 'abs(v) < 0.05'), got {type(expression).__name__}")
    try:
        tree = ast.parse(expression, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"expression is not valid Python: {expression!r} ({exc.msg})") from None
    if not any(isinstance(n, ast.Name) and n.id == "v" for n in ast.walk(tree)):
        raise ValueError(f"expression must use its argument v, got {expression!r}")
    code = compile(tree, "<criterion>", "eval")

    def test(v):
        if isinstance(v, Ensemble):
            raise TypeError("predicate() does not judge Ensembles: use within, at_most, below, ... on them")
        return Judgement("holds" if bool(eval(code, {"__builtins__": {}, **_SAFE, "v": v})) else "does-not-hold")

    return _make("predicate", description.strip(), {"description": description.strip(), "expression": expression},
                 why, test)


def by_metric(*, why: str = "", **criteria: Criterion) -> Criterion:
    """One criterion per metric, for a value that is a dict ``metric -> value``.

    ``holds`` when every metric's criterion holds; ``holds-under-metric`` (naming the passing metrics) when
    some hold and the others fail; ``undecided`` when any metric is undecided; ``does-not-hold`` when none
    holds. ``why`` defaults to the metrics' own reasons.

    Parameters
    ----------
    why : str
        The reason for the limit or tolerance (required by :meth:`fogbook.book.claims.Claim.evaluate`).
    **criteria : Criterion
        Two or more metric=Criterion arguments.

    Returns
    -------
    Criterion
        The rule.

    Raises
    ------
    ValueError
        For fewer than two metrics.
    """
    if len(criteria) < 2 or not all(isinstance(c, Criterion) for c in criteria.values()):
        raise ValueError("by_metric() needs two or more metric=Criterion arguments")

    def test(value):
        if not isinstance(value, dict) or set(value) != set(criteria):
            raise ValueError(f"by_metric needs a dict with keys {sorted(criteria)}, got {value!r}")
        return _combine({m: c._test(value[m]) for m, c in criteria.items()})

    own = _why(why)
    whys = [f"{m}: {c.why}" for m, c in criteria.items() if c.why]
    if not own and len(whys) == len(criteria):
        own = "; ".join(whys)
    desc = "; ".join(f"{m}: {c.description}" for m, c in criteria.items())
    return _make("by_metric", desc, {"metrics": {m: c.spec for m, c in criteria.items()}}, own, test)


_BUILDERS: dict[str, Callable[[dict], Criterion]] = {
    "within": lambda s: within(s["target"], rel=s["rel"], abs=s["abs"], why=s["why"]),
    "at_most": lambda s: at_most(s["limit"], why=s["why"]),
    "at_least": lambda s: at_least(s["limit"], why=s["why"]),
    "below": lambda s: below(s["limit"], why=s["why"]),
    "above": lambda s: above(s["limit"], why=s["why"]),
    "between": lambda s: between(s["lo"], s["hi"], why=s["why"]),
    "ranking": lambda s: ranking(*s["order"], smaller_is_better=s["smaller_is_better"], why=s["why"]),
    "equals": lambda s: equals(s["expected"], why=s["why"]),
    "predicate": lambda s: predicate(s["description"], s["expression"], why=s["why"]),
    "by_metric": lambda s: by_metric(why=s["why"], **{m: criterion_from_spec(c) for m, c in s["metrics"].items()}),
}


def criterion_from_spec(spec: dict) -> Criterion:
    """Rebuild a criterion from its stored :attr:`Criterion.spec`.

    Parameters
    ----------
    spec : dict
        The stored spec.

    Returns
    -------
    Criterion
        The same rule.

    Raises
    ------
    ValueError
        If ``spec`` is not a criterion record.
    """
    if not isinstance(spec, dict) or spec.get("type") not in _BUILDERS:
        raise ValueError(f"not a criterion record: {spec!r}")
    return _BUILDERS[spec["type"]](spec)
