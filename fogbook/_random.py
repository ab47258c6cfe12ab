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

    Returns
    -------
    numpy.random.Generator
        The generator.

    Raises
    ------
    TypeError
        If ``seed_or_generator`` is of another type (a bool too).
    ValueError
        If it is a negative int.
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

    Parameters
    ----------
    seeds : sequence of int
        The seeds given by the caller.
    name : str, optional
        Argument name used in error messages (default ``"seeds"``).
    n : int, optional
        The number of seeds required (one per run).

    Returns
    -------
    tuple of int
        The seeds.

    Raises
    ------
    ValueError
        If ``seeds`` is not a 1-D sequence of two or more whole seeds >= 0, not distinct, or not ``n`` long.
    """
    arr = np.asarray(seeds)
    if arr.ndim != 1 or arr.size < 2 or not (arr.dtype.kind in "iu") or np.any(arr < 0):
        raise ValueError(f"{name} must be a 1-D sequence of two or more whole seeds >= 0, got {seeds!r}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must be distinct")
    if n is not None and arr.size != n:
        raise ValueError(f"{name} needs one seed per run: {n} runs, {arr.size} seeds")
    return tuple(int(s) for s in arr)


def run_generators(rng_=None, n_runs: int | None = None, seeds=None, *, what: str = "the study"
                   ) -> tuple[int, list[np.random.Generator], tuple[int, ...] | None]:
    """``(n_runs, generators, seeds)`` for a Monte Carlo study of independent runs.

    With ``seeds`` run k draws from its own generator seeded ``seeds[k]`` (``n_runs``, when given, must equal
    ``len(seeds)``); otherwise ``n_runs`` runs share the one generator ``rng_``, drawing in turn.

    Parameters
    ----------
    rng_ : None, int, numpy.random.SeedSequence or numpy.random.Generator, optional
        The shared generator (or its seed, see :func:`rng`) when no ``seeds`` are given.
    n_runs : int, optional
        The number of runs, >= 2.
    seeds : sequence of int, optional
        One seed per run (see :func:`check_seeds`).
    what : str, optional
        The study's name, for the error when neither ``n_runs`` nor ``seeds`` is given.

    Returns
    -------
    tuple
        ``(n_runs, generators, seeds)``: one generator per run (the same object ``n_runs`` times without
        ``seeds``), and the seeds as a tuple or None.

    Raises
    ------
    ValueError
        If ``n_runs`` is not a whole number >= 2, it disagrees with ``len(seeds)``, or neither is given.
    """
    if seeds is not None:
        if n_runs is not None:
            if isinstance(n_runs, bool) or not isinstance(n_runs, numbers.Integral) or n_runs < 2:
                raise ValueError(f"n_runs must be a whole number >= 2, got {n_runs!r}")
        seeds = check_seeds(seeds, "seeds", None if n_runs is None else int(n_runs))
        return len(seeds), [rng(s) for s in seeds], seeds
    if n_runs is None:
        raise ValueError(f"{what} needs n_runs or seeds")
    if isinstance(n_runs, bool) or not isinstance(n_runs, numbers.Integral) or n_runs < 2:
        raise ValueError(f"n_runs must be a whole number >= 2, got {n_runs!r}")
    return int(n_runs), [rng(rng_)] * int(n_runs), None
