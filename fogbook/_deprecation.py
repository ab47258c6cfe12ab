"""Old public names kept for one release after a rename (ARCHITECTURE.md, "Renaming a public name").

A module that renames a public function or class keeps the old name importable for one release::

    from ._deprecation import deprecated_names

    __getattr__ = deprecated_names(__name__, {"old_name": ("new_name", "0.3.0")})

``fogbook.<module>.old_name`` (and ``from fogbook.<module> import old_name``) then gives the very object
``new_name`` names, with a :class:`DeprecationWarning` that names the new name and the release that removes the
old one. The mapping is written as a literal so that ``tests/test_deprecation.py`` can read every alias from the
source and fail once ``fogbook.__version__`` reaches an alias's removal version.
"""
from __future__ import annotations

import re
import sys
import warnings
from dataclasses import dataclass
from types import MappingProxyType
from collections.abc import Mapping

_RELEASE = re.compile(r"^(\d+)\.(\d+)\.(\d+)$")


def release_tuple(version: str) -> tuple[int, int, int]:
    """The numbers of a release version ``"MAJOR.MINOR.PATCH"``, for comparing two releases.

    Parameters
    ----------
    version : str
        A release version such as ``"0.3.0"`` (no pre-release or local part).

    Returns
    -------
    tuple of int
        ``(major, minor, patch)``.

    Raises
    ------
    ValueError
        If ``version`` is not three dot-separated whole numbers.
    """
    match = _RELEASE.match(version) if isinstance(version, str) else None
    if match is None:
        raise ValueError(f"version must be 'MAJOR.MINOR.PATCH' (e.g. '0.3.0'), got {version!r}")
    major, minor, patch = (int(part) for part in match.groups())
    return major, minor, patch


@dataclass(frozen=True)
class DeprecatedNames:
    """A module's ``__getattr__`` (PEP 562) that serves old names of renamed objects with a warning.

    Attributes
    ----------
    module : str
        The dotted name of the module the old names belong to (its ``__name__``).
    renames : Mapping[str, tuple[str, str]]
        ``old name -> (new name, removal version)``.
    """

    module: str
    renames: Mapping[str, tuple[str, str]]

    def __call__(self, name: str) -> object:
        """The object ``name``'s new name gives, after a :class:`DeprecationWarning`.

        Parameters
        ----------
        name : str
            The attribute looked up on the module and not found among its names.

        Returns
        -------
        object
            The module's object under the new name (the same object, not a wrapper).

        Raises
        ------
        AttributeError
            If ``name`` is not one of the old names either.
        """
        if name not in self.renames:
            raise AttributeError(f"module {self.module!r} has no attribute {name!r}")
        new, remove_in = self.renames[name]
        warnings.warn(f"{self.module}.{name} is deprecated: use {self.module}.{new} instead; "
                      f"{name} will be removed in fogbook {remove_in}", DeprecationWarning, stacklevel=2)
        return getattr(sys.modules[self.module], new)


def deprecated_names(module: str, renames: Mapping[str, tuple[str, str]]) -> DeprecatedNames:
    """The ``__getattr__`` that keeps the old names of a module's renamed objects for one release.

    Parameters
    ----------
    module : str
        The module's ``__name__``.
    renames : Mapping[str, tuple[str, str]]
        ``old name -> (new name, removal version)``; the removal version is the next release after the one
        that renames (``"MAJOR.MINOR.PATCH"``).

    Returns
    -------
    DeprecatedNames
        Assign it to the module's ``__getattr__``.

    Raises
    ------
    TypeError
        If ``module`` is not a string or ``renames`` is not a mapping.
    ValueError
        If an entry is not ``(new name, removal version)`` with a release version, or renames a name to itself.
    """
    if not isinstance(module, str) or not module:
        raise TypeError(f"module must be the module's __name__ (a non-empty string), got {module!r}")
    if not isinstance(renames, Mapping):
        raise TypeError(f"renames must be a mapping old name -> (new name, removal version), got {renames!r}")
    for old, entry in renames.items():
        if not (isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[0], str)):
            raise ValueError(f"renames[{old!r}] must be (new name, removal version), got {entry!r}")
        if entry[0] == old:
            raise ValueError(f"renames[{old!r}] names {old!r} itself as the new name")
        release_tuple(entry[1])
    return DeprecatedNames(module, MappingProxyType(dict(renames)))
