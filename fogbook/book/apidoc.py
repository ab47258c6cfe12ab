"""The API reference: one Sphinx page per module, grouped by the layers of ``ARCHITECTURE.md``.

:func:`build_api` writes the reStructuredText sources into a temporary folder — nothing per module is kept by
hand — and runs Sphinx (autodoc + numpydoc) into ``build/api/``:

* the grouping comes from ``ARCHITECTURE.md`` (the layer order ``core → algorithms → …`` and the core row of its
  table; every other top-level module is an algorithm, a sub-package is its own layer — the rule
  ``tests/test_architecture.py`` enforces);
* every "Book §x.y" a module names is linked to the notebook page that teaches it (``build/html/<notebook>.html``),
  found through the glossary's ``book_section`` → ``notebook`` columns (the longest section prefix that has a
  notebook; else the chapter's notebooks from :data:`fogbook.book.gallery.CHAPTERS`);
* maths is rendered by the MathJax copy ``fogbook reproduce`` already ships in ``build/mathjax/``, so the pages
  load no script or stylesheet from the network.

``fogbook reproduce`` calls it after the notebooks; Sphinx and numpydoc are in the ``notebooks`` extra.
"""
from __future__ import annotations

import importlib
import inspect
import io
import os
import pkgutil
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import fogbook

from . import gallery as _gallery
from .glossary import load_glossary
from .paths import repo_root
from .slideassets import MATHJAX_CONFIG      # the configuration the notebook pages and slides load too
from .._extras import require_modules

require_modules("notebooks", "the API reference of fogbook reproduce", "sphinx", "numpydoc")

__all__ = ["ApiBuild", "public_modules", "public_objects", "module_layers", "section_notebooks", "notebooks_for",
           "book_sections", "write_sources", "build_api"]

_SECTION = re.compile(r"§\s?(\d+(?:\.\d+)*)")
_LAYER_LINE = re.compile(r"^\s*core\s+→.*$", re.MULTILINE)
_SUBPACKAGE_LAYERS = ("sim", "studies", "viz", "book")


@dataclass(frozen=True)
class ApiBuild:
    """What :func:`build_api` wrote.

    Attributes
    ----------
    index : Path
        The reference's front page, ``<outdir>/index.html``.
    modules : tuple of str
        Every documented module, dotted, in page order.
    warnings : tuple of str
        Sphinx's warnings, one entry each (empty for a clean build).
    """

    index: Path
    modules: tuple[str, ...]
    warnings: tuple[str, ...]


def _architecture_text() -> str:
    path = repo_root() / "ARCHITECTURE.md"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: the API reference groups modules by its layers "
                                f"(build it from a checkout: git clone the fogbook repository)")
    return path.read_text(encoding="utf-8")


def _layer_order(text: str) -> list[str]:
    match = _LAYER_LINE.search(text)
    if match is None:
        raise ValueError("ARCHITECTURE.md has no layer line 'core → algorithms → …'")
    return [name.strip() for name in match.group(0).split("→")]


def _core_modules(text: str) -> set[str]:
    row = next((line for line in text.splitlines() if line.startswith("| core |")), None)
    if row is None:
        raise ValueError("ARCHITECTURE.md's layer table has no '| core |' row")
    where = row.split("|")[2]
    return set(re.findall(r"`(\w+)`", where)) | {"__init__"}


def public_modules() -> list[str]:
    """Dotted names of fogbook's public modules (packages included; no part starting with ``_``).

    Returns
    -------
    list of str
        Sorted module names, ``"fogbook"`` first.
    """
    names = ["fogbook"]
    for info in pkgutil.walk_packages(fogbook.__path__, prefix="fogbook."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            names.append(info.name)
    return sorted(names)


def public_objects(module_name: str) -> list[tuple[str, object]]:
    """The public functions and classes a module defines, as ``(name, object)`` in source order.

    Public is a name in the module's ``__all__`` or, when it has none, one not starting with ``_``; defined here
    means ``obj.__module__`` is the module, so a re-export is documented once, where it is defined.

    Parameters
    ----------
    module_name : str
        Dotted module name.

    Returns
    -------
    list of (str, object)
        Name and object of each public function and class.
    """
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [name for name in vars(module) if not name.startswith("_")]
    found = []
    for name in names:
        obj = getattr(module, name, None)
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and getattr(obj, "__module__", None) == module_name:
            found.append((name, obj))
    return found


def module_layers(modules: list[str] | None = None) -> dict[str, list[str]]:
    """The public modules by layer, in the order of ``ARCHITECTURE.md`` (``{"core": ["fogbook.units", …], …}``).

    Parameters
    ----------
    modules : list of str, optional
        Dotted module names to group; default every public module of fogbook.

    Returns
    -------
    dict of str to list of str
        Layer name → its modules, sorted; layers in the architecture's order.

    Raises
    ------
    ValueError
        If ``ARCHITECTURE.md`` lacks the layer line or the core row, or a module falls in no named layer.
    """
    text = _architecture_text()
    order = _layer_order(text)
    core = _core_modules(text)
    grouped: dict[str, list[str]] = {layer: [] for layer in order}
    for name in modules if modules is not None else public_modules():
        parts = name.split(".")[1:] or ["__init__"]
        head = parts[0]
        layer = head if head in _SUBPACKAGE_LAYERS else ("core" if head in core else "algorithms")
        if layer not in grouped:
            raise ValueError(f"module {name}: layer {layer!r} is not in ARCHITECTURE.md's order {order}")
        grouped[layer].append(name)
    return {layer: sorted(names) for layer, names in grouped.items()}


def section_notebooks() -> dict[str, list[str]]:
    """Book section → the notebooks that teach it, from the glossary (``data/glossary.csv``).

    Returns
    -------
    dict of str to list of str
        ``"1.2.4"`` → ``["02-Allan-Variance"]``; sections as the glossary writes them, notebooks sorted.
    """
    found: dict[str, set[str]] = {}
    for term in load_glossary():
        if term.book_section and term.notebook:
            found.setdefault(term.book_section, set()).add(term.notebook)
    return {section: sorted(nbs) for section, nbs in found.items()}


def _chapter_notebooks(chapter: str, notebooks: list[str]) -> list[str]:
    prefixes = [p for p, title in _gallery.CHAPTERS.items() if re.match(rf"Chapter {chapter}\b", title)]
    return [nb for nb in notebooks if any(nb.startswith(p) for p in prefixes)]


def notebooks_for(section: str, table: dict[str, list[str]], notebooks: list[str]) -> list[str]:
    """The notebooks that teach ``section`` ("4.4.1"): the longest glossary prefix, else the chapter's.

    Parameters
    ----------
    section : str
        A book section, dotted numbers.
    table : dict of str to list of str
        :func:`section_notebooks`.
    notebooks : list of str
        Every notebook name (stem), for the chapter fallback.

    Returns
    -------
    list of str
        Notebook stems; empty when neither the glossary nor the chapter table knows the section.
    """
    parts = section.split(".")
    for n in range(len(parts), 0, -1):
        hit = table.get(".".join(parts[:n]))
        if hit:
            return hit
    return _chapter_notebooks(parts[0], notebooks)


def book_sections(module_name: str) -> list[str]:
    """Every book section ("§x.y") named in a module's source, in book order.

    Parameters
    ----------
    module_name : str
        Dotted module name.

    Returns
    -------
    list of str
        Distinct sections, sorted numerically ("1.2" before "1.10").
    """
    module = importlib.import_module(module_name)
    source = Path(module.__file__).read_text(encoding="utf-8")
    found = {m.group(1).rstrip(".") for m in _SECTION.finditer(source)}
    return sorted(found, key=lambda s: [int(p) for p in s.split(".")])


def _notebook_names() -> list[str]:
    return sorted(p.stem for p in (repo_root() / "notebooks").glob("*.ipynb"))


def _section_links(module_name: str, table: dict[str, list[str]], notebooks: list[str]) -> str:
    items = []
    for section in book_sections(module_name):
        nbs = notebooks_for(section, table, notebooks)
        links = ", ".join(f"`{nb} <../html/{nb}.html>`__" for nb in nbs) or "no notebook yet"
        items.append(f"* Book §{section} — {links}")
    if not items:
        return ""
    return "Book sections and the notebooks that teach them:\n\n" + "\n".join(items) + "\n\n"


def _module_page(module_name: str, table: dict[str, list[str]], notebooks: list[str]) -> str:
    title = f"``{module_name}``"
    body = [f".. automodule:: {module_name}\n   :no-members:\n"]
    for name, obj in public_objects(module_name):
        if inspect.isclass(obj):
            body.append(f".. autoclass:: {module_name}.{name}\n   :members:\n   :show-inheritance:\n")
        else:
            body.append(f".. autofunction:: {module_name}.{name}\n")
    return f"{title}\n{'=' * len(title)}\n\n{_section_links(module_name, table, notebooks)}" + "\n".join(body)


def _index_page(layers: dict[str, list[str]]) -> str:
    head = "fogbook API reference\n=====================\n\n"
    intro = ("One page per module, grouped by the layers of ``ARCHITECTURE.md`` (" + " → ".join(layers)
             + "); imports point left to right. `Back to the gallery <../index.html>`__.\n\n")
    blocks = []
    for layer, modules in layers.items():
        entries = "\n".join(f"   {name}" for name in modules)
        blocks.append(f".. toctree::\n   :caption: {layer}\n   :maxdepth: 1\n\n{entries}\n")
    return head + intro + "\n".join(blocks)


def write_sources(srcdir: str | Path, layers: dict[str, list[str]] | None = None) -> list[str]:
    """Write ``index.rst`` and one ``<module>.rst`` per module into ``srcdir``.

    Parameters
    ----------
    srcdir : path
        The Sphinx source folder (created if missing).
    layers : dict of str to list of str, optional
        :func:`module_layers`; default every public module.

    Returns
    -------
    list of str
        The documented modules, in page order.
    """
    srcdir = Path(srcdir)
    srcdir.mkdir(parents=True, exist_ok=True)
    layers = layers if layers is not None else module_layers()
    table, notebooks = section_notebooks(), _notebook_names()
    (srcdir / "index.rst").write_text(_index_page(layers), encoding="utf-8")
    modules = [name for names in layers.values() for name in names]
    for name in modules:
        (srcdir / f"{name}.rst").write_text(_module_page(name, table, notebooks), encoding="utf-8")
    return modules


def _config(mathjax_url: str) -> dict:
    return {
        "project": "fogbook",
        "extensions": ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc"],
        "mathjax_path": mathjax_url,
        "html_theme": "alabaster",
        "html_theme_options": {"font_family": "sans-serif", "head_font_family": "sans-serif"},
        "html_permalinks": False,
        "html_copy_source": False,
        "html_show_sourcelink": False,
        "autodoc_member_order": "bysource",
        "autodoc_typehints": "none",
        "numpydoc_show_class_members": False,
        "numpydoc_class_members_toctree": False,
    }


def build_api(outdir: str | Path, mathjax_dir: str | Path) -> ApiBuild:
    """Build the API reference into ``outdir`` (``build/api``), quietly.

    Parameters
    ----------
    outdir : path
        Where the HTML pages go.
    mathjax_dir : path
        A folder holding ``MathJax.js`` (``fogbook.book.reproduce.install_mathjax``); the pages load it by a
        relative path, so the reference opens offline.

    Returns
    -------
    ApiBuild
        The front page, the modules documented and Sphinx's warnings.

    Raises
    ------
    FileNotFoundError
        If ``mathjax_dir`` holds no ``MathJax.js``.
    """
    from sphinx.application import Sphinx  # lazy: sphinx is heavy and only the API build needs it

    outdir, mathjax_dir = Path(outdir).resolve(), Path(mathjax_dir).resolve()
    if not (mathjax_dir / "MathJax.js").is_file():
        raise FileNotFoundError(f"mathjax_dir {mathjax_dir} holds no MathJax.js")
    # Sphinx reads a relative mathjax_path from _static/; the URL climbs out of it to the shared copy
    mathjax_url = Path(os.path.relpath(mathjax_dir, outdir / "_static")).as_posix() + "/" + MATHJAX_CONFIG
    warnings = io.StringIO()
    with tempfile.TemporaryDirectory(prefix="fogbook-api-") as tmp:
        srcdir, doctrees = Path(tmp) / "src", Path(tmp) / "doctrees"
        modules = write_sources(srcdir)
        app = Sphinx(str(srcdir), None, str(outdir), str(doctrees), "html", confoverrides=_config(mathjax_url),
                     status=None, warning=warnings, freshenv=True, keep_going=True)
        app.connect("autodoc-skip-member", _skip_foreign_member)
        app.connect("autodoc-process-docstring", _plain_bars)
        app.connect("autodoc-process-docstring", _link_sections)
        app.build(force_all=True)
    return ApiBuild(index=outdir / "index.html", modules=tuple(modules), warnings=_warning_entries(warnings.getvalue()))


def _warning_entries(text: str) -> tuple[str, ...]:
    """Sphinx's warning stream as one entry per warning (a docutils message may quote the text over lines)."""
    plain = re.sub(r"\x1b\[[0-9;]*m", "", text)       # Sphinx colours its warnings
    entries: list[str] = []
    for line in plain.splitlines():
        if re.search(r": (WARNING|ERROR|CRITICAL|SEVERE): ", line) or not entries:
            entries.append(line)
        elif line.strip():
            entries[-1] += "\n" + line
    return tuple(e for e in entries if e.strip())


def _skip_foreign_member(app, what, name, obj, skip, options):
    """Sphinx hook: a class's members that another package wrote into it (matplotlib's generated ``set`` of
    a ``Figure`` subclass) belong to that package's reference, not fogbook's."""
    module = getattr(obj, "__module__", None)
    if what == "class" and inspect.isfunction(obj) and module and not module.startswith("fogbook"):
        return True
    return None


def _escape_bars(line: str) -> str:
    """``|`` outside ````inline literals```` escaped, so docutils does not read ``|x|`` as a substitution."""
    parts = re.split(r"(``.*?``)", line)
    return "".join(part if part.startswith("``") else part.replace("|", r"\|") for part in parts)


def _plain_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Sphinx hook: the docstrings write absolute values as ``|x|`` (plain-text equations, read by ``help()``
    too); show the bars as written instead of as reStructuredText substitutions. Literal blocks (after ``::``)
    and directive bodies (``.. math::``) are left as they are."""
    literal_indent = None
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None and (not line.strip() or indent > literal_indent):
            continue
        literal_indent = None
        stripped = line.strip()
        if stripped.endswith("::") or stripped.startswith(".. "):
            literal_indent = indent
        if not stripped.startswith(".. "):
            lines[i] = _escape_bars(line)


def _link_sections(app, what, name, obj, options, lines: list[str]) -> None:
    """Sphinx hook: turn each "Book §x.y" of a docstring into a link to the notebook that teaches it."""
    table, notebooks = _link_tables(app)

    def link(match: re.Match) -> str:
        section = match.group(1).rstrip(".")
        nbs = notebooks_for(section, table, notebooks)
        return f"`Book §{section} <../html/{nbs[0]}.html>`__" if nbs else match.group(0)

    pattern = re.compile(r"Book §\s?(\d+(?:\.\d+)*)")
    for i, line in enumerate(lines):
        underlined = i + 1 < len(lines) and re.fullmatch(r"\s*([-=~^])\1{2,}\s*", lines[i + 1])
        if not underlined:       # a heading keeps its text, so its underline still fits
            lines[i] = pattern.sub(link, line)


def _link_tables(app) -> tuple[dict[str, list[str]], list[str]]:
    cached = getattr(app, "_fogbook_section_tables", None)
    if cached is None:
        cached = (section_notebooks(), _notebook_names())
        app._fogbook_section_tables = cached
    return cached
