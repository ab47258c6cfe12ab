"""Where the files the book tooling reads are: inside the installed package, or in a source checkout.

An installed wheel carries what the library and the CLI read at run time (``data/`` and the exercise
notebooks, found with :func:`resource`); only ``fogbook reproduce`` (all the notebooks, the course plan)
needs a checkout, :func:`repo_root`, and says so with :data:`CHECKOUT_COMMAND` when there is none.
"""
from __future__ import annotations

from pathlib import Path

from ..data import CHECKOUT_COMMAND, CHECKOUT_DIR, resource

__all__ = ["repo_root", "resource", "exercise_folder", "default_notebooks_dir", "CHECKOUT_COMMAND"]


def repo_root() -> Path:
    """The folder holding the ``fogbook`` package: the repository root of a source checkout.

    Returns
    -------
    pathlib.Path
        The root; for an installed wheel this is ``site-packages``, which holds no checkout files.
    """
    return CHECKOUT_DIR


def exercise_folder() -> Path:
    """The folder of the self-study exercise notebooks, ``notebooks/exercises`` (``course release`` / ``init``).

    Returns
    -------
    pathlib.Path
        The installed package's copy, else the checkout's folder.

    Raises
    ------
    FileNotFoundError
        If neither holds it (see :func:`fogbook.data.resource`).
    """
    return resource("notebooks/exercises")


def default_notebooks_dir() -> Path:
    """The notebooks ``fogbook reproduce`` runs and whose ``build/`` ``fogbook claims`` reads by default.

    Returns
    -------
    pathlib.Path
        ``<repo>/notebooks`` for a source checkout (editable install), else ``./notebooks``.
    """
    beside = repo_root() / "notebooks"
    return beside if beside.is_dir() else Path.cwd() / "notebooks"
