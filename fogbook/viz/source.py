"""Show the source of a fogbook function in a notebook: the readable reference versions of the fast
kernels (``fogbook.strapdown.navigate_reference``, ``fogbook.allan.allan_variance_reference`` …).
"""
from __future__ import annotations

import inspect
import textwrap

__all__ = ["source_text", "show_source"]


def source_text(func) -> str:
    """Source code of ``func`` (a function, method or class), dedented.

    Parameters
    ----------
    func : callable
        A function, method or class written in Python.

    Returns
    -------
    str
        Its source text.

    Raises
    ------
    TypeError
        If ``func`` is not callable.
    ValueError
        If no Python source is available for it (a builtin, or code typed at a prompt).
    """
    if not callable(func):
        raise TypeError(f"func must be a function, method or class, got {type(func).__name__}")
    try:
        return textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError) as exc:
        raise ValueError(f"no Python source is available for {func!r}: {exc}") from None


def show_source(func, *, highlight: bool = True) -> None:
    """Display the source of ``func``: syntax-highlighted HTML in a notebook, plain text elsewhere.

    Uses pygments (installed with JupyterLab) when it is available; without it, or with
    ``highlight=False``, prints the plain source (:func:`source_text` returns it as a string).

    Parameters
    ----------
    func : callable
        A function, method or class written in Python.
    highlight : bool
        Highlight the syntax when pygments is available.
    """
    text = source_text(func)
    if highlight:
        try:
            from IPython.display import HTML, display  # lazy: optional, only inside a notebook
            from pygments import highlight as render  # lazy: optional, JupyterLab's highlighter
            from pygments.formatters import HtmlFormatter  # lazy: optional, JupyterLab's highlighter
            from pygments.lexers import PythonLexer  # lazy: optional, JupyterLab's highlighter
        except ImportError:
            highlight = False
    if highlight:
        display(HTML(render(text, PythonLexer(), HtmlFormatter(noclasses=True, style="default"))))
    else:
        print(text)
