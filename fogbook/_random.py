"""Random-number generator handling: every random fogbook function takes ``rng``."""
from __future__ import annotations

import numbers

import numpy as np


def rng(seed_or_generator=None) -> np.random.Generator:
    """Return a ``numpy.random.Generator``.

    Parameters
    ----------
    seed_or_generator : None, int, numpy.random.SeedSequence or numpy.random.Generator
        A Generator is returned as is (so state is shared with the caller); an int
        or SeedSequence seeds a new PCG64 generator; None gives fresh OS entropy.
    """
    if isinstance(seed_or_generator, np.random.Generator):
        return seed_or_generator
    if seed_or_generator is None or isinstance(seed_or_generator, np.random.SeedSequence):
        return np.random.default_rng(seed_or_generator)
    if isinstance(seed_or_generator, bool) or not isinstance(seed_or_generator, numbers.Integral):
        raise TypeError(
            "rng must be None, an int seed, a SeedSequence or a numpy.random.Generator, "
            f"got {type(seed_or_generator).__name__}"
        )
    if seed_or_generator < 0:
        raise ValueError(f"rng seed must be >= 0, got {seed_or_generator}")
    return np.random.default_rng(int(seed_or_generator))


def check_seeds(seeds, name: str = "seeds", n: int | None = None) -> tuple[int, ...]:
    """Distinct whole seeds >= 0, two or more (exactly ``n`` when given), as a tuple of ints.

    For the ``seeds=`` argument of the Monte Carlo studies: one seed per run, so that each run's value
    can enter an ensemble (:func:`fogbook.book.claims.seed_set`) under its own seed.
    """
    arr = np.asarray(seeds)
    if arr.ndim != 1 or arr.size < 2 or not (arr.dtype.kind in "iu") or np.any(arr < 0):
        raise ValueError(f"{name} must be a 1-D sequence of two or more whole seeds >= 0, got {seeds!r}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must be distinct")
    if n is not None and arr.size != n:
        raise ValueError(f"{name} needs one seed per run: {n} runs, {arr.size} seeds")
    return tuple(int(s) for s in arr)
