"""The Chinese edition: translation catalogues beside the English notebooks, their checks, and the build.

Each English notebook ``notebooks/<stem>.ipynb`` (and ``notebooks/exercises/<stem>.ipynb``) has a catalogue
``notebooks/zh/<stem>.json`` (``notebooks/zh/exercises/<stem>.json``) holding, for every markdown cell in
order, the cell id, the first 16 hex digits of the SHA-256 of the English source it translates (``en_sha``),
that English source (``en``, so a reviewer sees what changed) and the Chinese markdown (``zh``). Code cells
exist once: the build copies them, with their metadata, tags and stored outputs.

A translation is *stale* when the English cell's hash no longer matches ``en_sha``; it is *missing* when
``zh`` is empty. ``check`` also compares the parts that must not change between languages: formulas
(``$…$``, ``$$…$$``), code spans, link targets, numbers, equation and section references.

It also checks the terms: where the English cell uses a term of ``data/glossary.csv``, the Chinese
must use the glossary's Chinese form (:func:`glossary_problems` states the matching rule).

The build writes ``notebooks/zh/<stem>.ipynb`` (committed, so JupyterLab opens either edition) and the
marker ``.fogbook-edition`` (``zh``) in every folder of Chinese notebooks: a kernel started there (the
notebook's folder, in JupyterLab, nbval and ``fogbook reproduce``) runs in the Chinese edition
(:mod:`fogbook.language`). ``tests/test_i18n.py`` asserts the committed notebooks equal a fresh build.

JupyterLab draws the Chinese prose with the browser's fonts; on a machine without a CJK font,
``python -m fogbook.book.i18n lab-font`` (:func:`install_lab_font`) gives JupyterLab fogbook's packaged
font through its custom CSS (then start ``jupyter lab --custom-css``).

Command line::

    python -m fogbook.book.i18n lab-font [JUPYTER_CONFIG_DIR]
    python -m fogbook.book.i18n skeleton notebooks/02-Allan-Variance.ipynb
    python -m fogbook.book.i18n check notebooks/zh/02-Allan-Variance.json
    python -m fogbook.book.i18n build [NAME ...]        # no NAME: every complete catalogue
"""
from __future__ import annotations

import argparse
import hashlib
import json
import re
import shutil
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from ..language import MARKER
from .glossary import load_glossary
from .paths import repo_root
from ..viz.style import CJK_FONT_FAMILY, CJK_FONT_FILE

__all__ = ["LANGUAGE", "source_sha", "catalogue_path", "skeleton", "load_catalogue", "write_catalogue",
           "Problem", "invariant_tokens", "cell_problems", "GlossaryTerm", "glossary_terms", "glossary_problems",
           "catalogue_problems", "english_notebook", "english_notebooks", "build_notebook", "notebook_text",
           "build", "load_text_catalogue", "text_problems", "install_lab_font", "main"]

LANGUAGE = "zh-CN"
_SHA_DIGITS = 16

_DISPLAY_MATH = re.compile(r"\$\$.+?\$\$", re.S)
_INLINE_MATH = re.compile(r"(?<![\\$])\$(?!\$)(?:\\.|[^$\\])+?\$")
_CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.S)
_LINK_TARGET = re.compile(r"\]\(([^)\s]+)[^)]*\)")
_NUMBER = re.compile(r"\d+(?:\.\d+)?")
_SECTION_REF = re.compile(r"§\s?\d+(?:\.\d+)*")
_EQ_REF = re.compile(r"(?:\beqs?\.|\bequations?|式)\s*\(?\s*(\d+-\d+)", re.I)
_FULLWIDTH_DIGIT = re.compile(r"[\uff10-\uff19]")


def source_sha(source: str | list[str]) -> str:
    """First 16 hex digits of the SHA-256 of a cell's source (a list of lines is joined first).

    Parameters
    ----------
    source : str or list of str
        The cell's source.

    Returns
    -------
    str
        The digest.
    """
    text = "".join(source) if isinstance(source, list) else source
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:_SHA_DIGITS]


def catalogue_path(notebook: str | Path) -> Path:
    """``notebooks/zh/<stem>.json`` for ``notebooks/<stem>.ipynb`` (sub-folders such as ``exercises/`` kept).

    Parameters
    ----------
    notebook : path
        The English notebook.

    Returns
    -------
    Path
        The catalogue's path.

    Raises
    ------
    ValueError
        If the notebook does not lie under a ``notebooks`` folder.
    """
    notebook = Path(notebook)
    parts = notebook.parts
    if "notebooks" not in parts:
        raise ValueError(f"notebook must lie under a 'notebooks' folder, got {notebook}")
    root = Path(*parts[:parts.index("notebooks") + 1])
    return root / "zh" / notebook.relative_to(root).with_suffix(".json")


def _read_notebook(notebook: Path) -> dict:
    return json.loads(notebook.read_text(encoding="utf-8"))


def _markdown_cells(nb: dict) -> list[dict]:
    return [c for c in nb["cells"] if c["cell_type"] == "markdown"]


def load_catalogue(path: str | Path) -> dict:
    """Read a catalogue.

    Parameters
    ----------
    path : path
        The JSON file.

    Returns
    -------
    dict
        The catalogue.

    Raises
    ------
    ValueError
        For a malformed catalogue, naming the file: not JSON, no "cells" list, or a cell entry without its
        fields.
    """
    path = Path(path)
    try:
        cat = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(cat, dict) or not isinstance(cat.get("cells"), list):
        raise ValueError(f"{path}: expected an object with a 'cells' list")
    for i, entry in enumerate(cat["cells"]):
        missing = {"id", "en_sha", "en", "zh"} - set(entry)
        if missing:
            raise ValueError(f"{path}: cell entry {i} lacks {sorted(missing)}")
    return cat


def write_catalogue(path: str | Path, catalogue: dict) -> None:
    """Write a catalogue as UTF-8 JSON (indent 1, Chinese kept readable).

    Parameters
    ----------
    path : path
        The JSON file.
    catalogue : dict
        A translation catalogue (:func:`load_catalogue`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(catalogue, ensure_ascii=False, indent=1) + "\n", encoding="utf-8")


def skeleton(notebook: str | Path, existing: dict | None = None) -> dict:
    """A catalogue for ``notebook``: one entry per markdown cell.

    The Chinese of ``existing`` is kept for cells whose id is known; an entry whose English changed keeps its
    Chinese and is marked ``stale``.

    Parameters
    ----------
    notebook : path
        The English notebook.
    existing : dict, optional
        The catalogue so far.

    Returns
    -------
    dict
        The catalogue ("notebook", "language", "cells").
    """
    notebook = Path(notebook)
    nb = _read_notebook(notebook)
    old = {e["id"]: e for e in (existing or {}).get("cells", [])}
    cells = []
    for cell in _markdown_cells(nb):
        en = "".join(cell["source"])
        entry = {"id": cell["id"], "en_sha": source_sha(en), "en": en, "zh": ""}
        prev = old.get(cell["id"])
        if prev is not None:
            entry["zh"] = prev["zh"]
            if prev["en_sha"] != entry["en_sha"] and prev["zh"]:
                entry["stale"] = True
                entry["en_before"] = prev["en"]
        cells.append(entry)
    catalogue_path(notebook)  # raises ValueError unless the notebook lies under a 'notebooks' folder
    rel = notebook.relative_to(Path(*notebook.parts[:notebook.parts.index("notebooks") + 1])).as_posix()
    return {"notebook": rel, "language": LANGUAGE, "cells": cells}


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a translation.

    Attributes
    ----------
    cell : str
        The cell id.
    kind : str
        What kind: missing, stale, orphan, formula, code, link, number, equation, section, digits (or a glossary
        term).
    message : str
        What is wrong.
    """

    cell: str
    kind: str
    message: str

    def __str__(self) -> str:
        return f"cell {self.cell}: {self.kind}: {self.message}"


def _strip(pattern: re.Pattern, text: str) -> tuple[list[str], str]:
    found = [m.group(0) for m in pattern.finditer(text)]
    return found, pattern.sub(" ", text)


def invariant_tokens(text: str) -> dict[str, Counter]:
    """The parts of a markdown cell that must be identical in both languages, each as a multiset.

    ``formula``, ``code``, ``link``, ``number`` (digit sequences outside formulas, code and link targets),
    ``equation`` (the ``1-6`` of "eq. 1-6" / "式 (1-6)") and ``section`` (``§4.9``).

    Parameters
    ----------
    text : str
        The cell's markdown.

    Returns
    -------
    dict of str to collections.Counter
        Kind → its tokens.
    """
    display, text = _strip(_DISPLAY_MATH, text)
    inline, text = _strip(_INLINE_MATH, text)
    code, text = _strip(_CODE_SPAN, text)
    links = _LINK_TARGET.findall(text)
    text = _LINK_TARGET.sub("] ", text)
    return {
        "formula": Counter(display + inline),
        "code": Counter(code),
        "link": Counter(links),
        "equation": Counter(_EQ_REF.findall(text)),
        "section": Counter(s.replace(" ", "") for s in _SECTION_REF.findall(text)),
        "number": Counter(_NUMBER.findall(text)),
    }


def _differences(kind: str, en: Counter, zh: Counter) -> list[str]:
    lost, added = en - zh, zh - en
    parts = []
    if lost:
        parts.append(f"missing in zh: {sorted(lost.elements())}")
    if added:
        parts.append(f"not in en: {sorted(added.elements())}")
    return [f"{kind}s differ ({'; '.join(parts)})"] if parts else []


def cell_problems(cell_id: str, en: str, zh: str) -> list[Problem]:
    """What differs between an English cell and its translation in the parts both must share.

    Parameters
    ----------
    cell_id : str
        The cell id.
    en, zh : str
        The English cell and its translation.

    Returns
    -------
    list of Problem
        One per difference (empty: none).
    """
    if _FULLWIDTH_DIGIT.search(zh):
        return [Problem(cell_id, "digits", "full-width digits; write Arabic numerals 0-9")]
    en_tok, zh_tok = invariant_tokens(en), invariant_tokens(zh)
    problems = []
    for kind in en_tok:
        problems += [Problem(cell_id, kind, m) for m in _differences(kind, en_tok[kind], zh_tok[kind])]
    return problems


#: shortest single-word English term the glossary check applies to: shorter single words (bias, noise,
#: term, units, pitch, roll, yaw, metric, summary ...) are too general in running text to demand one
#: Chinese word for every use
_MIN_SINGLE_WORD = 8
_PARENTHETICAL = re.compile(r"\s*\((?:[^()]|\([^()]*\))*\)")


@dataclass(frozen=True)
class GlossaryTerm:
    """A glossary phrase the check looks for.

    Attributes
    ----------
    phrase : str
        The English main phrase (lower case, parentheticals removed).
    pattern : re.Pattern
        Its compiled pattern.
    chinese : tuple of str
        Every Chinese form the glossary gives it.
    """

    phrase: str
    pattern: re.Pattern
    chinese: tuple[str, ...]


def glossary_terms(path: str | Path | None = None) -> list[GlossaryTerm]:
    """The glossary rows the check uses (``data/glossary.csv``, or ``path``).

    Matching rule: a row's English *main phrase* is its English with every parenthetical removed
    ("angle random walk (ARW)" → "angle random walk", "outlier (gross error) rejection" → "outlier
    rejection"). It matches an English cell as whole words, case-insensitive, with an optional plural
    ``s``/``es``, outside formulas, code spans and link targets. Single words shorter than
    8 letters are not checked (too general). Rows sharing a main phrase (the glossary lists
    "Shupe effect" as 舒普效应 and 舒佩效应) accept any of their Chinese forms; white space is
    ignored on the Chinese side ("Allan 方差" is "Allan方差").

    Parameters
    ----------
    path : path, optional
        The glossary CSV; default ``data/glossary.csv``.

    Returns
    -------
    list of GlossaryTerm
        The terms checked.
    """
    forms: dict[str, list[str]] = {}
    for term in load_glossary(path):
        phrase = " ".join(_PARENTHETICAL.sub("", term.english).lower().split())
        if not phrase or (" " not in phrase and "-" not in phrase and len(phrase) < _MIN_SINGLE_WORD):
            continue
        forms.setdefault(phrase, []).append(re.sub(r"\s+", "", term.chinese))
    return [GlossaryTerm(phrase, re.compile(r"(?<![\w-])" + re.escape(phrase).replace(r"\ ", r"\s+") + r"(?:e?s)?(?![\w-])",
                                            re.I), tuple(chinese))
            for phrase, chinese in sorted(forms.items())]


def _prose(text: str) -> str:
    """``text`` without its formulas, code spans and link targets (what the glossary check reads)."""
    for pattern in (_DISPLAY_MATH, _INLINE_MATH, _CODE_SPAN):
        text = pattern.sub(" ", text)
    return _LINK_TARGET.sub("] ", text)


def glossary_problems(cell_id: str, en: str, zh: str, terms: list[GlossaryTerm]) -> list[Problem]:
    """A problem for each glossary term the English cell uses whose Chinese form the translation lacks.

    The rule is :func:`glossary_terms`'s.

    Parameters
    ----------
    cell_id : str
        The cell id.
    en, zh : str
        The English cell and its translation.
    terms : list of GlossaryTerm
        The terms checked.

    Returns
    -------
    list of Problem
        One per difference (empty: none).
    """
    english, chinese = _prose(en), re.sub(r"\s+", "", _prose(zh))
    return [Problem(cell_id, "glossary", f"'{term.phrase}' must be translated as "
                                         f"{' or '.join(term.chinese)} (data/glossary.csv)")
            for term in terms if term.pattern.search(english) and not any(c in chinese for c in term.chinese)]


def catalogue_problems(notebook: str | Path, catalogue: dict, terms: list[GlossaryTerm] | None = None) -> list[Problem]:
    """Every problem of ``catalogue`` against the English ``notebook``.

    Missing, stale and orphan entries, the invariant parts of each translated cell and its glossary terms.

    Parameters
    ----------
    notebook : path
        The English notebook.
    catalogue : dict
        A translation catalogue (:func:`load_catalogue`).
    terms : list of GlossaryTerm, optional
        Default :func:`glossary_terms` of ``data/glossary.csv``.

    Returns
    -------
    list of Problem
        One per difference (empty: none).
    """
    terms = glossary_terms() if terms is None else terms
    nb = _read_notebook(Path(notebook))
    entries = {e["id"]: e for e in catalogue["cells"]}
    problems = []
    for cell in _markdown_cells(nb):
        en = "".join(cell["source"])
        entry = entries.pop(cell["id"], None)
        if entry is None or not entry["zh"].strip():
            problems.append(Problem(cell["id"], "missing", "no Chinese translation"))
            continue
        if entry["en_sha"] != source_sha(en) or entry.get("stale"):
            problems.append(Problem(cell["id"], "stale", "the English cell changed after its translation"))
            continue
        problems += cell_problems(cell["id"], en, entry["zh"]) + glossary_problems(cell["id"], en, entry["zh"], terms)
    problems += [Problem(cid, "orphan", "no such markdown cell in the English notebook") for cid in entries]
    return problems


def english_notebook(catalogue_file: str | Path) -> Path:
    """The English notebook a catalogue translates: ``notebooks/zh/X.json`` → ``notebooks/X.ipynb``.

    Parameters
    ----------
    catalogue_file : path
        The catalogue.

    Returns
    -------
    Path
        The English notebook.

    Raises
    ------
    ValueError
        If the catalogue does not lie under ``notebooks/zh/``.
    """
    catalogue_file = Path(catalogue_file)
    parts = catalogue_file.parts
    if "zh" not in parts:
        raise ValueError(f"catalogue must lie under notebooks/zh/, got {catalogue_file}")
    i = len(parts) - 1 - parts[::-1].index("zh")
    return Path(*parts[:i], *parts[i + 1:]).with_suffix(".ipynb")


def build_notebook(notebook: str | Path, catalogue: dict) -> dict:
    """The Chinese notebook: the English one with each markdown cell's source replaced by its translation.

    Parameters
    ----------
    notebook : path
        The English notebook.
    catalogue : dict
        A translation catalogue (:func:`load_catalogue`).

    Returns
    -------
    dict
        The notebook (nbformat JSON).

    Raises
    ------
    ValueError
        For an untranslated or stale cell: the build never mixes languages silently.
    """
    nb = _read_notebook(Path(notebook))
    problems = [p for p in catalogue_problems(notebook, catalogue) if p.kind in ("missing", "stale")]
    if problems:
        raise ValueError(f"{notebook}: cannot build the Chinese edition: " + "; ".join(map(str, problems[:5])))
    zh = {e["id"]: e["zh"] for e in catalogue["cells"]}
    for cell in _markdown_cells(nb):
        cell["source"] = zh[cell["id"]].splitlines(keepends=True)
    nb.setdefault("metadata", {})["language_edition"] = LANGUAGE
    return nb


def english_notebooks(notebooks_dir: str | Path | None = None) -> list[Path]:
    """Every English notebook that needs a Chinese edition, sorted.

    ``notebooks/*.ipynb`` (chapters and appendices) and ``notebooks/exercises/*.ipynb``.

    Parameters
    ----------
    notebooks_dir : path, optional
        Default the repository's ``notebooks``.

    Returns
    -------
    list of Path
        The notebooks.
    """
    root = Path(notebooks_dir) if notebooks_dir is not None else repo_root() / "notebooks"
    found = sorted(root.glob("*.ipynb")) + sorted((root / "exercises").glob("*.ipynb"))
    return [p for p in found if not p.name.startswith(".")]


def notebook_text(nb: dict) -> str:
    """The file text of a built notebook (JSON, indent 1, Chinese kept readable, final newline).

    Parameters
    ----------
    nb : dict
        The notebook.

    Returns
    -------
    str
        The text.
    """
    return json.dumps(nb, ensure_ascii=False, indent=1) + "\n"


def _complete(notebook: Path) -> bool:
    target = catalogue_path(notebook)
    if not target.exists():
        return False
    problems = catalogue_problems(notebook, load_catalogue(target), terms=[])
    return not any(p.kind in ("missing", "stale") for p in problems)


def build(notebooks: list[Path] | None = None, *, notebooks_dir: str | Path | None = None) -> list[Path]:
    """Write the Chinese notebook beside each catalogue and the edition marker in its folder.

    Parameters
    ----------
    notebooks : list of Path, optional
        English notebooks; default every English notebook whose catalogue is complete (no missing or stale
        cell).
    notebooks_dir : path, optional
        Default the repository's ``notebooks``.

    Returns
    -------
    list of Path
        The written notebooks (``notebooks/zh/<stem>.ipynb``).
    """
    chosen = ([p for p in english_notebooks(notebooks_dir) if _complete(p)] if notebooks is None
              else [Path(p) for p in notebooks])
    written = []
    for english in chosen:
        catalogue = catalogue_path(english)
        target = catalogue.with_suffix(".ipynb")
        target.write_text(notebook_text(build_notebook(english, load_catalogue(catalogue))), encoding="utf-8")
        (target.parent / MARKER).write_text("zh\n", encoding="utf-8")
        written.append(target)
    return written


def _text_entries(path: Path) -> list[dict]:
    """The ``texts`` entries of a text catalogue, each checked for string ``en``, ``en_sha`` and ``zh``."""
    try:
        cat = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(cat, dict) or cat.get("language") != LANGUAGE or not isinstance(cat.get("texts"), list):
        raise ValueError(f"{path}: expected an object with language {LANGUAGE!r} and a 'texts' list")
    for i, entry in enumerate(cat["texts"]):
        if not isinstance(entry, dict) or not all(isinstance(entry.get(k), str) for k in ("en_sha", "en", "zh")):
            raise ValueError(f"{path}: text entry {i} needs the strings 'en_sha', 'en' and 'zh'")
    repeated = [en for en, n in Counter(e["en"] for e in cat["texts"]).items() if n > 1]
    if repeated:
        raise ValueError(f"{path}: English text listed more than once: {repeated[0][:60]!r}")
    return cat["texts"]


def load_text_catalogue(path: str | Path) -> dict[str, str]:
    """English → Chinese of a text catalogue such as ``notebooks/zh/claims.json`` (the claim ledger's
    statements, quantities, conditions, readings, notes and reasons).

    The file is ``{"language": "zh-CN", "texts": [{"en_sha", "en", "zh"}, ...]}``, ``en_sha`` being
    :func:`source_sha` of ``en``. Only entries whose ``en_sha`` matches their ``en`` and whose ``zh`` is
    not empty are returned, so a caller falls back to the English for the rest.

    Parameters
    ----------
    path : str or Path
        The catalogue file.

    Returns
    -------
    dict of str to str
        Each current English text mapped to its Chinese.

    Raises
    ------
    ValueError
        ``path`` is not valid JSON, lacks the language or the ``texts`` list, has an entry without the three
        strings, or lists one English text twice.
    """
    return {e["en"]: e["zh"] for e in _text_entries(Path(path))
            if e["en_sha"] == source_sha(e["en"]) and e["zh"].strip()}


def text_problems(path: str | Path) -> list[Problem]:
    """Every problem of a text catalogue (format: :func:`load_text_catalogue`), each named by the entry's
    ``en_sha``: ``stale`` (the hash does not match the English), ``missing`` (empty Chinese) and the
    invariant parts of each pair (:func:`cell_problems`: numbers, formulas, code spans ...).

    Parameters
    ----------
    path : str or Path
        The catalogue file.

    Returns
    -------
    list of Problem
        Empty when every entry is current, translated and faithful.

    Raises
    ------
    ValueError
        ``path`` is malformed (the cases of :func:`load_text_catalogue`).
    """
    problems = []
    for entry in _text_entries(Path(path)):
        key, en, zh = entry["en_sha"], entry["en"], entry["zh"]
        if key != source_sha(en):
            problems.append(Problem(key, "stale", f"en_sha is not the hash of its English ({en[:60]!r})"))
        elif not zh.strip():
            problems.append(Problem(key, "missing", f"no Chinese translation of {en[:60]!r}"))
        else:
            problems += cell_problems(key, en, zh)
    return problems


def install_lab_font(config_dir: str | Path) -> Path:
    """Give JupyterLab the packaged CJK font.

    Copy it into ``<config_dir>/custom/`` beside a ``custom.css`` that adds it to JupyterLab's font stacks (used
    when JupyterLab runs with ``--custom-css``, which serves that folder). An existing ``custom.css`` is kept and
    the rule appended once.

    Parameters
    ----------
    config_dir : path
        JupyterLab's configuration folder.

    Returns
    -------
    Path
        The CSS file.
    """
    custom = Path(config_dir) / "custom"
    custom.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(CJK_FONT_FILE, custom / CJK_FONT_FILE.name)
    sans = f"system-ui, -apple-system, 'Segoe UI', Roboto, Arial, '{CJK_FONT_FAMILY}', sans-serif"
    rule = (f"/* fogbook: the packaged CJK font for the Chinese edition */\n"
            f"@font-face {{ font-family: '{CJK_FONT_FAMILY}'; src: url('{CJK_FONT_FILE.name}') format('opentype'); }}\n"
            f":root, body, .jp-ThemedContainer {{ --jp-content-font-family: {sans} !important; "    # over the theme's
            f"--jp-ui-font-family: {sans} !important; "
            f"--jp-code-font-family: Menlo, Consolas, 'DejaVu Sans Mono', '{CJK_FONT_FAMILY}', monospace !important; }}\n")
    css = custom / "custom.css"
    existing = css.read_text(encoding="utf-8") if css.exists() else ""
    if rule not in existing:
        css.write_text(existing + ("\n" if existing and not existing.endswith("\n") else "") + rule, encoding="utf-8")
    return css


def _cmd_lab_font(paths: list[str]) -> int:
    from jupyter_core.paths import jupyter_config_dir  # lazy: the notebook stack, only for this command
    css = install_lab_font(paths[0] if paths else jupyter_config_dir())
    print(f"wrote {css}; start JupyterLab with: jupyter lab --custom-css")
    return 0


def _cmd_skeleton(paths: list[str]) -> int:
    for name in paths:
        target = catalogue_path(name)
        existing = load_catalogue(target) if target.exists() else None
        write_catalogue(target, skeleton(name, existing))
        print(f"wrote {target}")
    return 0


def _cmd_check(paths: list[str]) -> int:
    bad = 0
    for name in paths:
        problems = catalogue_problems(english_notebook(name), load_catalogue(name))
        bad += len(problems)
        print(f"{name}: {len(problems)} problem(s)")
        for p in problems:
            print(f"  {p}")
    return 1 if bad else 0


def _cmd_build(paths: list[str]) -> int:
    english = [english_notebook(n) if n.endswith(".json") else Path(n) for n in paths] if paths else None
    for target in build(english):
        print(f"wrote {target}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``skeleton NOTEBOOK…``, ``check CATALOGUE…``, ``build [CATALOGUE|NOTEBOOK…]``, ``lab-font [DIR]``.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status of the command.
    """
    parser = argparse.ArgumentParser(prog="python -m fogbook.book.i18n", description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("skeleton", "check", "build", "lab-font"))
    parser.add_argument("paths", nargs="*", help="notebooks or catalogues (build: default every complete one)")
    args = parser.parse_args(argv)
    if not args.paths and args.command not in ("build", "lab-font"):
        parser.error(f"{args.command} needs at least one path")
    commands = {"skeleton": _cmd_skeleton, "check": _cmd_check, "build": _cmd_build, "lab-font": _cmd_lab_font}
    return commands[args.command](args.paths)


if __name__ == "__main__":
    sys.exit(main())
