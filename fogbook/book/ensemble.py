"""Ensembles of random runs for the claim ledger: per-seed values, mean, standard error, interval.

A claim computed from random simulation runs is never judged on one run. The notebook runs the
experiment once per seed of a stated seed set and wraps the per-seed results in an :class:`Ensemble`;
the criteria of :mod:`fogbook.book.criteria` judge the ensemble's confidence interval of the mean
(Student t, two-sided, 95 % unless stated), not a single number:

- ``holds`` when the whole interval lies strictly inside the criterion's accepted region,
- ``does-not-hold`` when it lies strictly outside,
- ``undecided`` when it straddles a boundary, together with the number of runs that would shrink the
  interval enough to decide it (``runs_to_decide``).

Comparisons "A is better than B" are paired across seeds: :meth:`Ensemble.paired` forms the per-seed
difference, whose interval is far narrower than the two separate ones when the runs share their noise.

Seeds come from :func:`seed_set`, which adds the offset named by ``FOGBOOK_SEED_BASE`` (default 0):
the robustness test re-runs every notebook with ensemble claims on a disjoint seed set this way and
fails if a verdict changes between ``holds`` and ``does-not-hold``.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..validate import check_int

__all__ = ["SEED_BASE_ENV", "Ensemble", "seed_set", "seed_base", "describe_seeds"]

#: environment variable holding the offset added to every seed set (the disjoint-seed re-run sets it)
SEED_BASE_ENV = "FOGBOOK_SEED_BASE"
#: default two-sided confidence of an ensemble's interval of the mean
DEFAULT_CONFIDENCE = 0.95


def seed_base() -> int:
    """The seed offset from ``FOGBOOK_SEED_BASE`` (0 when unset).

    Returns
    -------
    int
        The offset.

    Raises
    ------
    ValueError
        If the variable is not a whole number >= 0.
    """
    text = os.environ.get(SEED_BASE_ENV, "").strip()
    if not text:
        return 0
    try:
        base = int(text)
    except ValueError:
        raise ValueError(f"{SEED_BASE_ENV} must be a whole number >= 0, got {text!r}") from None
    if base < 0:
        raise ValueError(f"{SEED_BASE_ENV} must be a whole number >= 0, got {base}")
    return base


def seed_set(n: int, start: int = 0) -> tuple[int, ...]:
    """``n`` consecutive seeds ``base + start, ..., base + start + n - 1`` (base from ``FOGBOOK_SEED_BASE``).

    A notebook takes every ensemble's seeds from here, so that the disjoint-seed re-run moves all of them
    together.

    Parameters
    ----------
    n : int
        Number of seeds.
    start : int
        Offset that keeps two ensembles of one notebook apart when they must not share seeds.

    Returns
    -------
    tuple of int
        The seeds.
    """
    n = check_int(n, "n", minimum=2)
    start = check_int(start, "start", minimum=0)
    base = seed_base() + start
    return tuple(range(base, base + n))


def describe_seeds(seeds: Sequence[int]) -> str:
    """``"0-39"`` for consecutive seeds, else the list.

    Parameters
    ----------
    seeds : sequence of int
        The seeds.

    Returns
    -------
    str
        The description.
    """
    seeds = [int(s) for s in seeds]
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


@dataclass(frozen=True)
class Ensemble:
    """Per-seed values of one random quantity, judged by the interval of their mean.

    Parameters
    ----------
    values : sequence of float
        One finite value per run.
    seeds : sequence of int
        The seed of each run (distinct), same length as ``values``.
    confidence : float
        Two-sided confidence of :attr:`interval` (default 0.95), in (0, 1).

    Attributes
    ----------
    n, mean, se : number of runs, mean, standard error ``std(ddof=1)/sqrt(n)``.
    half_width : ``t_{(1+confidence)/2, n-1} * se`` (Student t).
    interval : ``(mean - half_width, mean + half_width)``.

    Raises
    ------
    TypeError
        If a value is not a number.
    ValueError
        If the values are not a 1-D sequence of two or more finite runs, the seeds are not one distinct seed
        per value, or ``confidence`` is outside (0, 1).
    """

    values: tuple[float, ...]
    seeds: tuple[int, ...]
    confidence: float = DEFAULT_CONFIDENCE

    def __post_init__(self) -> None:
        try:
            vals = np.asarray(self.values, dtype=float)
        except (TypeError, ValueError):
            raise TypeError("Ensemble values must be numbers") from None
        if vals.ndim != 1 or vals.size < 2:
            raise ValueError(f"Ensemble values must be a 1-D sequence of two or more runs, got shape {vals.shape}")
        if not np.all(np.isfinite(vals)):
            raise ValueError("Ensemble values must be finite")
        seeds = tuple(int(check_int(s, "seed", minimum=0)) for s in np.asarray(self.seeds).ravel().tolist())
        if len(seeds) != vals.size:
            raise ValueError(f"Ensemble needs one seed per value: {vals.size} values, {len(seeds)} seeds")
        if len(set(seeds)) != len(seeds):
            raise ValueError("Ensemble seeds must be distinct")
        conf = float(self.confidence)
        if not 0.0 < conf < 1.0:
            raise ValueError(f"confidence must lie in (0, 1), got {self.confidence}")
        object.__setattr__(self, "values", tuple(float(v) for v in vals))
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "confidence", conf)

    @classmethod
    def paired(cls, a: "Ensemble", b: "Ensemble") -> "Ensemble":
        """The per-seed difference ``a - b`` of two ensembles run on the same seeds.

        Parameters
        ----------
        a, b : Ensemble
            Ensembles on the same seeds in the same order.

        Returns
        -------
        Ensemble
            The differences, on those seeds.

        Raises
        ------
        TypeError
            If ``a`` or ``b`` is not an Ensemble.
        ValueError
            If their seeds differ.
        """
        if not isinstance(a, Ensemble) or not isinstance(b, Ensemble):
            raise TypeError("paired() needs two Ensembles")
        if a.seeds != b.seeds:
            raise ValueError("paired() needs the same seeds in the same order on both sides")
        return cls(tuple(x - y for x, y in zip(a.values, b.values)), a.seeds, a.confidence)

    @property
    def n(self) -> int:
        """Number of runs."""
        return len(self.values)

    @property
    def mean(self) -> float:
        """Mean of the values."""
        return float(np.mean(self.values))

    @property
    def se(self) -> float:
        """Standard error of the mean, ``std(ddof=1) / sqrt(n)``."""
        return float(np.std(self.values, ddof=1) / math.sqrt(self.n))

    @property
    def t_factor(self) -> float:
        """Student-t quantile for the interval at ``n - 1`` degrees of freedom."""
        from scipy.special import stdtrit  # lazy: 0.2-0.8 s import; claims (and `fogbook --help`) load without it
        return float(stdtrit(self.n - 1, 0.5 + self.confidence / 2.0))

    @property
    def half_width(self) -> float:
        """Half-width of :attr:`interval`, ``t_{(1+confidence)/2, n-1} * se`` (Student t)."""
        return self.t_factor * self.se

    @property
    def interval(self) -> tuple[float, float]:
        """The confidence interval of the mean, ``(mean - half_width, mean + half_width)``."""
        return self.mean - self.half_width, self.mean + self.half_width

    def runs_to_decide(self, boundary: float) -> int | None:
        """Runs after which the interval would just clear ``boundary`` at today's spread.

        From ``half_width ∝ 1/sqrt(n)``: ``n' = ceil(n (half_width / |mean - boundary|)^2)``.

        Parameters
        ----------
        boundary : float
            The criterion's boundary.

        Returns
        -------
        int or None
            The number of runs; None for a tie (mean on the boundary).
        """
        distance = abs(self.mean - float(boundary))
        if distance == 0.0 or self.se == 0.0:
            return None
        return int(math.ceil(self.n * (self.half_width / distance) ** 2))

    def text(self, digits: int = 3) -> str:
        """``"0.221 ± 0.011"``: mean at ``digits`` significant digits ± standard error at two.

        Parameters
        ----------
        digits : int
            Significant digits of the mean.

        Returns
        -------
        str
            The text.
        """
        mean = f"{self.mean:.{digits}g}"
        mean = "0" if float(mean) == 0.0 else mean
        return f"{mean} ± {self.se:.2g}"

    def summary(self) -> dict[str, Any]:
        """n, mean, standard error, interval, confidence and seeds, for the ledger record.

        Returns
        -------
        dict
            Plain JSON values by name.
        """
        lo, hi = self.interval
        return {"n": self.n, "mean": self.mean, "se": self.se, "interval": [lo, hi],
                "confidence": self.confidence, "seeds": list(self.seeds)}

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form that :meth:`from_json` reads back exactly.

        Returns
        -------
        dict
            ``{"ensemble": {"values": ..., "seeds": ..., "confidence": ...}}``.
        """
        return {"ensemble": {"values": list(self.values), "seeds": list(self.seeds),
                             "confidence": self.confidence}}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Ensemble":
        """The ensemble of a :meth:`to_json` record.

        Parameters
        ----------
        data : dict
            ``{"ensemble": {...}}`` as :meth:`to_json` wrote it.

        Returns
        -------
        Ensemble
            Equal to the one written.
        """
        body = data["ensemble"]
        return cls(tuple(body["values"]), tuple(body["seeds"]), body.get("confidence", DEFAULT_CONFIDENCE))

    @staticmethod
    def is_json(data: Any) -> bool:
        """Whether ``data`` is an ensemble's JSON record (:meth:`to_json`).

        Parameters
        ----------
        data : object
            A stored value.

        Returns
        -------
        bool
            True for a dict with the single key "ensemble".
        """
        return isinstance(data, dict) and set(data) == {"ensemble"} and isinstance(data["ensemble"], dict)
