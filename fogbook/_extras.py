"""fogbook's optional dependency groups ("extras") and the error a missing one raises.

``pip install fogbook`` (or ``pip install .`` in a checkout) brings the library and ``fogbook analyse``
only: numpy, scipy, matplotlib, filterpy, control and anyascii. The rest is optional, by extra (the
groups are declared in ``pyproject.toml``; ``environment.md`` says why each package is there):

* ``notebooks``: the notebook stack (JupyterLab, ipywidgets, nbclient, nbformat, nbconvert, ipykernel,
  jupyter-server-mathjax, mistune): the sliders, ``fogbook reproduce``, notebook tools and course tools.
  The README's two quick-start commands install it, with ``test`` (pytest, nbval, the reference libraries).
* ``rosbag``: ``rosbags``, to read IMU topics of ROS 1 / ROS 2 bags (:mod:`fogbook.formats`).
* ``hdf5``: ``h5py``, to read MATLAB v7.3 ``.mat`` files (older ``.mat`` files need scipy only).
* ``fastcsv``: ``pandas``, whose C reader parses large text records several times faster than numpy's
  (``benchmarks/results/data.json``; :mod:`fogbook._textread` uses it when it is there; nothing needs it).

A module or function that needs an extra checks for it and raises :class:`MissingExtraError`, an
``ImportError`` whose message names the extra and the command that installs it.
"""
from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

__all__ = ["EXTRAS", "MissingExtraError", "require_modules", "import_optional"]

#: extra -> what it is for (the packages are listed in pyproject.toml)
EXTRAS = {
    "notebooks": "the notebook stack (sliders, fogbook reproduce, notebook and course tools)",
    "rosbag": "reading ROS bags (rosbags)",
    "hdf5": "reading MATLAB v7.3 .mat files (h5py)",
    "fastcsv": "reading large text records about four times faster (pandas' C reader)",
}


class MissingExtraError(ImportError):
    """An optional package of fogbook is not installed; the message names the extra that brings it.

    Parameters
    ----------
    extra : str
        The extra that brings the missing packages (a key of :data:`EXTRAS`).
    what : str
        What needs them, named in the message.
    missing : sequence of str
        The modules that are not installed.
    """

    def __init__(self, extra: str, what: str, missing: list[str] | tuple[str, ...]) -> None:
        names = ", ".join(missing)
        hint = (" (in a checkout, `bash tools/run.sh test` installs it into .venv/)" if extra == "notebooks"
                else "")
        super().__init__(f"{what} needs {names}, part of fogbook's optional `{extra}` extra: "
                         f"pip install 'fogbook[{extra}]'{hint}", name=missing[0] if missing else None)
        self.extra = extra
        self.missing = tuple(missing)


def _installed(module: str) -> bool:
    """Whether ``module`` can be imported, without importing it.

    Parameters
    ----------
    module : str
        A module's dotted name.

    Returns
    -------
    bool
        False also when a parent package is missing or the module is half-imported.
    """
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):      # a parent package missing, or a module left half-imported
        return False


def require_modules(extra: str, what: str, *modules: str) -> None:
    """Raise :class:`MissingExtraError` unless every one of ``modules`` can be imported (nothing is imported:
    a module-level check costs microseconds, so a module that needs an extra can fail at import with a clear
    message while keeping its heavy imports inside the functions that use them).

    Parameters
    ----------
    extra : str
        The extra that brings the modules (a key of :data:`EXTRAS`).
    what : str
        What needs them, named in the message.
    *modules : str
        Top-level module names.

    Raises
    ------
    ValueError
        If ``extra`` is not a known extra.
    MissingExtraError
        If a module is not installed.
    """
    if extra not in EXTRAS:
        raise ValueError(f"unknown extra {extra!r} (known: {sorted(EXTRAS)})")
    missing = [m for m in modules if not _installed(m)]
    if missing:
        raise MissingExtraError(extra, what, missing)


def import_optional(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module`` from the optional ``extra``; a clear :class:`MissingExtraError` when it is absent.

    Parameters
    ----------
    module : str
        The module's dotted name.
    extra : str
        The extra that brings it.
    what : str
        What needs it, named in the message.

    Returns
    -------
    types.ModuleType
        The imported module.

    Raises
    ------
    MissingExtraError
        If it, or a package it needs, is not installed.
    """
    require_modules(extra, what, module.split(".")[0])
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:     # the package is there but one of its own dependencies is not
        raise MissingExtraError(extra, what, [exc.name or module]) from exc
