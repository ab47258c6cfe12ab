"""Which edition of the companion is running: English (``"en"``) or Chinese (``"zh"``).

The Chinese notebooks live in ``notebooks/zh/`` (and ``notebooks/zh/exercises/``) beside a marker file
``.fogbook-edition`` holding ``zh``. JupyterLab, nbval and ``fogbook reproduce`` all start a notebook's
kernel in the notebook's own folder, so a kernel finds the marker in its working directory and
fogbook's figures (``viz.labels``), sliders and the exercise checkers' feedback (``book.answers``) speak
that language. The environment variable ``FOGBOOK_LANG`` (``en`` or ``zh``) overrides the marker, for
a script or a test. The language is looked up at every call (never cached), so a test may set it.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["LANGUAGES", "ENV_VAR", "MARKER", "language", "check_language"]

#: the editions: English and (Simplified) Chinese
LANGUAGES = ("en", "zh")
#: environment variable that sets the language (overrides the marker file)
ENV_VAR = "FOGBOOK_LANG"
#: file in a notebook folder naming the edition of the notebooks in it
MARKER = ".fogbook-edition"


def check_language(lang: str, name: str = "lang") -> str:
    """A language code checked against :data:`LANGUAGES`.

    Parameters
    ----------
    lang : str
        The code, e.g. ``"zh"`` (case and surrounding space ignored).
    name : str, optional
        What the value is called in an error message (an argument, a variable or a file).

    Returns
    -------
    str
        The code in lower case, one of :data:`LANGUAGES`.

    Raises
    ------
    TypeError
        If ``lang`` is not a string.
    ValueError
        If it is not one of :data:`LANGUAGES`.
    """
    if not isinstance(lang, str):
        raise TypeError(f"{name} must be a string, one of {LANGUAGES}, got {type(lang).__name__}")
    value = lang.strip().lower()
    if value not in LANGUAGES:
        raise ValueError(f"{name} must be one of {LANGUAGES}, got {lang!r}")
    return value


def language(folder: str | Path | None = None) -> str:
    """The edition in force.

    Parameters
    ----------
    folder : str or Path, optional
        Where to look for the marker file (default: the current working directory, which is the
        notebook's folder in a kernel).

    Returns
    -------
    str
        ``$FOGBOOK_LANG`` if set, else the language the marker file names, else ``"en"``.

    Raises
    ------
    ValueError
        If ``$FOGBOOK_LANG`` or the marker names a language not in :data:`LANGUAGES`.
    """
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return check_language(env, ENV_VAR)
    marker = Path(folder if folder is not None else Path.cwd()) / MARKER
    try:
        text = marker.read_text(encoding="utf-8").strip()
    except OSError:
        return "en"
    return check_language(text.split()[0] if text else "", str(marker))
