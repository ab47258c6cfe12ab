"""The gallery pages of a ``fogbook reproduce`` build: chapters with figure thumbnails, a page of
figures per notebook, the course plan and the glossary — all relative links, readable offline from
the file system.

Pages written into the build folder::

    figures/<name>/index.html     every figure of a notebook at full size, each with its cell number
    course.html                   notebooks/COURSE.md rendered
    glossary.html                 data/glossary.csv as a table

and :func:`chapter_sections` gives the chapter cards that head ``index.html``. Every page's navigation links the
API reference, ``api/index.html`` (:mod:`fogbook.book.apidoc`).
"""
from __future__ import annotations

import base64
import html
import io
import json
import re
from pathlib import Path

from fontTools import subset as _subset

from .._extras import import_optional
from . import glossary as _glossary
from .i18n import load_text_catalogue
from .claims import GROUPS, group_of, tally
from .paths import repo_root
from ..viz.style import CJK_FONT_FAMILY, CJK_FONT_FILE

__all__ = ["CHAPTERS", "PAGE_STYLE", "chapter_of", "notebook_title", "write_figure_page", "write_course_page",
           "write_glossary_page", "chapter_sections", "page", "claim_anchor", "claim_anchors_in", "claims_page"]

#: notebook-name prefix -> the part of the book it belongs to (gallery order)
CHAPTERS: dict[str, str] = {
    "00": "Foundations",
    "01": "Chapter 1 · FOG random error · 第1章 光纤陀螺随机误差",
    "02": "Chapter 1 · FOG random error · 第1章 光纤陀螺随机误差",
    "03": "Chapter 1 · FOG random error · 第1章 光纤陀螺随机误差",
    "04": "Chapter 1 · FOG random error · 第1章 光纤陀螺随机误差",
    "05": "Chapter 2 · Angle random walk · 第2章 角随机游走",
    "06": "Strapdown navigation · 捷联惯导",
    "07": "Chapter 3 · Vehicle alignment · 第3章 车载对准",
    "08": "Chapter 4 · Rotation-vector algorithms · 第4章 旋转矢量算法",
    "09": "Chapter 5 · Dynamic self-alignment · 第5章 动基座自对准",
    "10": "Chapter 6 · Fault prediction · 第6章 故障预测",
    "11": "Chapter 6 · Fault prediction · 第6章 故障预测",
    "12": "Chapter 7 · North finder · 第7章 寻北仪",
    "Appendix": "Appendices · 附录",
}

#: one stylesheet for every page: fits an 800 px screen, tables wrap, thumbnails flow
PAGE_STYLE = """
body { font-family: sans-serif; margin: 1em auto; max-width: 1100px; padding: 0 1em; line-height: 1.4; }
table { border-collapse: collapse; width: 100%; table-layout: auto; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.5em; text-align: left; vertical-align: top;
         overflow-wrap: break-word; }
th { background: #eee; }
td.num { text-align: right; white-space: nowrap; }
.cards { display: flex; flex-wrap: wrap; gap: 0.8em; }
.card { border: 1px solid #ccc; border-radius: 6px; padding: 0.6em; flex: 1 1 300px; max-width: 100%; }
.card h3 { margin: 0 0 0.3em 0; font-size: 1.05em; }
.thumbs { display: flex; flex-wrap: wrap; gap: 4px; }
.thumbs img { height: 90px; border: 1px solid #ddd; }
figure { display: inline-block; margin: 0.5em; max-width: 100%; }
figure img { max-width: 100%; border: 1px solid #ddd; }
.ok { color: #176317; font-weight: bold; } .failed { color: #a31515; font-weight: bold; }
@media (max-width: 820px) { th, td { font-size: 0.85em; padding: 0.2em 0.3em; } }
"""


#: the navigation's labels in each edition
_NAV_LABELS = {"en": ("gallery", "claims", "course plan", "glossary", "API reference"),
               "zh": ("图集", "论断台账", "课程安排", "术语表", "API 参考（英文）")}


def page(title: str, body: str, *, depth: int = 0, edition: str = "en") -> str:
    """A stand-alone HTML page with the shared style and the navigation links.

    Parameters
    ----------
    title : str
        Page title (also its heading).
    body : str
        HTML of the body.
    depth : int
        Folders below the edition's build root (so the navigation's relative links resolve).
    edition : {"en", "zh"}
        The edition's navigation labels and page language; the one API reference (English, at the English
        build root) is linked from both.

    Returns
    -------
    str
        The whole page.

    Raises
    ------
    ValueError
        If ``edition`` is not "en" or "zh".
    """
    if edition not in _NAV_LABELS:
        raise ValueError(f"edition must be one of {sorted(_NAV_LABELS)}, got {edition!r}")
    up = "../" * depth
    api = up + ("../" if edition == "zh" else "")
    gallery, claims, course, glossary, reference = _NAV_LABELS[edition]
    nav = (f'<p><a href="{up}index.html">{gallery}</a> · <a href="{up}claims.html">{claims}</a> · '
           f'<a href="{up}course.html">{course}</a> · <a href="{up}glossary.html">{glossary}</a> · '
           f'<a href="{api}api/index.html">{reference}</a></p>')
    lang = "zh-CN" if edition == "zh" else "en"
    return (f'<!DOCTYPE html>\n<html lang="{lang}"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{PAGE_STYLE}</style>{cjk_font_css(title + body)}"
            f"</head><body>\n{nav}\n"
            f"<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def chapter_of(name: str) -> str:
    """The gallery section of notebook ``name`` (by its number prefix, :data:`CHAPTERS`).

    Parameters
    ----------
    name : str
        Notebook file stem.

    Returns
    -------
    str
        The section title; "Other notebooks" when no prefix matches.
    """
    for prefix, chapter in CHAPTERS.items():
        if name.startswith(prefix):
            return chapter
    return "Other notebooks"


def notebook_title(path: Path) -> str:
    """The first Markdown heading of a notebook (its file stem when it has none or cannot be read).

    Parameters
    ----------
    path : Path
        The notebook file.

    Returns
    -------
    str
        The title.
    """
    try:
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    except (OSError, ValueError, KeyError):
        return path.stem
    for cell in cells:
        if cell.get("cell_type") == "markdown":
            for line in "".join(cell.get("source", "")).splitlines():
                m = re.match(r"#+\s+(.*)", line.strip())
                if m:
                    return m.group(1).strip()
    return path.stem


def _figures(build: Path, name: str) -> list[Path]:
    folder = build / "figures" / name
    return sorted(folder.glob("*.png")) if folder.is_dir() else []


def write_figure_page(build: Path, name: str) -> Path | None:
    """``figures/<name>/index.html``: every figure of the notebook at full size.

    Parameters
    ----------
    build : Path
        The build folder.
    name : str
        Notebook file stem.

    Returns
    -------
    Path or None
        The page written; None when the notebook has no figure.
    """
    figs = _figures(build, name)
    if not figs:
        return None
    items = "\n".join(f'<figure><a href="{f.name}"><img src="{f.name}" alt="{html.escape(name)} {f.stem}"></a>'
                      f"<figcaption>cell {int(f.stem.split('-')[0])}, figure {f.stem.split('-')[1]}</figcaption>"
                      "</figure>" for f in figs)
    body = (f'<p><a href="../../html/{html.escape(name)}.html">the executed notebook</a> · '
            f"{len(figs)} figure(s)</p>\n{items}")
    target = build / "figures" / name / "index.html"
    target.write_text(page(f"Figures of {name}", body, depth=2), encoding="utf-8")
    return target


def write_course_page(build: Path, edition: str = "en") -> Path:
    """``course.html`` from ``notebooks/COURSE.md`` (the Chinese edition: ``notebooks/zh/COURSE.md``; a note
    when the plan is missing).

    Parameters
    ----------
    build : Path
        The edition's build folder.
    edition : {"en", "zh"}
        The edition.

    Returns
    -------
    Path
        The page written.
    """
    source = repo_root() / "notebooks" / ("zh/COURSE.md" if edition == "zh" else "COURSE.md")
    text = source.read_text(encoding="utf-8") if source.is_file() else f"The course plan `{source.name}` is missing."
    text = re.sub(r"\(([\w.-]+)\.ipynb\)", r"(html/\1.html)", text)        # notebook links -> executed pages
    target = build / "course.html"
    mistune = import_optional("mistune", "notebooks", "the course page of fogbook reproduce")  # nbconvert's Markdown
    title = "课程安排" if edition == "zh" else "Course plan · 课程安排"
    target.write_text(page(title, mistune.html(text), edition=edition), encoding="utf-8")
    return target


def write_glossary_page(build: Path, edition: str = "en") -> Path:
    """``glossary.html`` from ``data/glossary.csv`` (one bilingual table for both editions).

    Parameters
    ----------
    build : Path
        The edition's build folder.
    edition : {"en", "zh"}
        The edition (its title and navigation).

    Returns
    -------
    Path
        The page written.
    """
    terms = _glossary.load_glossary()
    intro = (f"<p>共 {len(terms)} 个术语，来源：<code>data/glossary.csv</code>。</p>" if edition == "zh"
             else f"<p>{len(terms)} terms. Source: <code>data/glossary.csv</code>.</p>")
    body = (intro
            + _glossary.html_table(terms, link=lambda nb: f"html/{nb}.html"))
    target = build / "glossary.html"
    target.write_text(page("术语表" if edition == "zh" else "Glossary · 术语表", body, edition=edition),
                      encoding="utf-8")
    return target


def chapter_sections(build: Path, names: list[str], results: dict) -> str:
    """HTML of the chapter cards: title, status, run time, claims, thumbnails linking to the figure page.

    Parameters
    ----------
    build : Path
        The build folder.
    names : list of str
        Every notebook stem, in gallery order.
    results : dict
        Notebook stem → its run record (a notebook without one is shown as not run).

    Returns
    -------
    str
        The cards' HTML.
    """
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(chapter_of(name), []).append(name)
    parts = []
    for chapter, members in groups.items():
        cards = []
        for name in members:
            esc = html.escape(name)
            r = results.get(name)
            title = notebook_title(build / "notebooks" / f"{name}.ipynb")
            status = ("<span>not run</span>" if r is None else
                      f'<span class="{"ok" if r.ok else "failed"}">{r.status}</span> · {r.seconds:.1f} s · '
                      f"{r.claims} claim(s)")
            figs = _figures(build, name)
            thumbs = "".join(f'<a href="figures/{esc}/index.html"><img src="figures/{esc}/{f.name}" '
                             f'alt="{esc} {f.stem}" loading="lazy"></a>' for f in figs[:8])
            more = f' <a href="figures/{esc}/index.html">all {len(figs)} figures</a>' if figs else ""
            cards.append(f'<div class="card"><h3><a href="html/{esc}.html">{html.escape(title)}</a></h3>'
                         f"<p>{esc} · {status} · <a href=\"notebooks/{esc}.ipynb\">ipynb</a>{more}</p>"
                         f'<div class="thumbs">{thumbs}</div></div>')
        parts.append(f"<h2>{html.escape(chapter)}</h2>\n<div class=\"cards\">{''.join(cards)}</div>")
    return "\n".join(parts)


# ------------------------------------------------------------------------------ the two editions
#: the editions' build folders, relative to the English build root: English at the root, Chinese in zh/
EDITION_FOLDERS = {"en": "", "zh": "zh/"}
_EDITION_NAMES = {"en": "English edition", "zh": "中文版"}
_CJK_CHAR = re.compile(r"[\u3000-\u303f\u3400-\u9fff\uff00-\uffef]")


def other_edition(edition: str) -> str:
    """The edition a page links to: ``"zh"`` for ``"en"`` and back."""
    if edition not in EDITION_FOLDERS:
        raise ValueError(f"edition must be one of {sorted(EDITION_FOLDERS)}, got {edition!r}")
    return "zh" if edition == "en" else "en"


def edition_href(edition: str, target: str, *, depth: int = 0) -> str:
    """Relative link from a page ``depth`` folders below ``edition``'s build root to ``target`` (a path
    below the root, e.g. ``html/02-Allan-Variance.html``) in the other edition."""
    up = "../" * (depth + (1 if edition == "zh" else 0))
    return f"{up}{EDITION_FOLDERS[other_edition(edition)]}{target}"


def edition_link_markdown(edition: str, name: str) -> str:
    """The line heading an executed notebook's page: a link to the same notebook in the other edition."""
    other = other_edition(edition)
    return f"[{_EDITION_NAMES[other]}]({edition_href(edition, f'html/{name}.html', depth=1)})"


def edition_link_html(edition: str) -> str:
    """A paragraph linking the gallery of one edition to the other's."""
    other = other_edition(edition)
    return f'<p><a href="{edition_href(edition, "index.html")}">{_EDITION_NAMES[other]}</a></p>'


def cjk_font_css(text: str) -> str:
    """A ``<style>`` giving a page the packaged CJK font, subset to the Chinese characters of ``text`` and
    embedded as a data URL (a page opened from the file system may not load a font file beside it);
    empty when ``text`` has no Chinese. Character references count as the characters they stand for (nbconvert
    7.1 writes a notebook's Chinese headings as ``&#19968;...``)."""
    chars = sorted(set(_CJK_CHAR.findall(html.unescape(text))))
    if not chars:
        return ""
    options = _subset.Options()
    options.flavor = None
    font = _subset.load_font(str(CJK_FONT_FILE), options)
    subsetter = _subset.Subsetter(options)
    subsetter.populate(unicodes=[ord(c) for c in chars])
    subsetter.subset(font)
    data = io.BytesIO()
    font.save(data)
    url = "data:font/otf;base64," + base64.b64encode(data.getvalue()).decode("ascii")
    sans = f"system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, '{CJK_FONT_FAMILY}', sans-serif"
    mono = f"SFMono-Regular, Menlo, Consolas, 'DejaVu Sans Mono', '{CJK_FONT_FAMILY}', monospace"
    return (f"<style>@font-face {{ font-family: '{CJK_FONT_FAMILY}'; src: url({url}) format('opentype'); }}\n"
            f":root {{ --jp-content-font-family: {sans}; --jp-ui-font-family: {sans}; --jp-code-font-family: {mono}; }}\n"
            f"body {{ font-family: {sans}; }}\npre, code {{ font-family: {mono}; }}</style>")


# ------------------------------------------------------------------------------ claims
_CLAIM_LINE = re.compile(r"^(?:claim|model check) §(\S+) \[[^\]]*\](?: \([^)]*(?:\([^)]*\)[^)]*)*\))?: (.*)$", re.M)
_VERDICT_CLASS = {"holds": "ok", "does-not-hold": "failed", "holds-under-metric": "metric", "undecided": "undecided"}
_GROUP_HEADINGS = {
    "book": ("Verdicts on the book · 对书中结论的检验",
             "Claims whose source is the book's text (with its place) or only a section heading (quoted, with what "
             "fogbook reads into it)."),
    "fogbook": ("fogbook's own conclusions · fogbook 自己的结论",
                "Conclusions of this project, not the book's: they judge fogbook's methods and choices."),
    "model-check": ("Model checks · 模型自检",
                    "Checks that hold by construction (the simulator's input read back, a law built into the model): "
                    "they judge fogbook's model, not the book."),
}


def claim_anchor(section: str, statement: str) -> str:
    """The HTML id of a claim's printed block in its notebook page (same on both sides of the link).

    Parameters
    ----------
    section : str
        The claim's book section.
    statement : str
        The claim's statement.

    Returns
    -------
    str
        The id.
    """
    slug = re.sub(r"[^a-z0-9]+", "-", f"{section} {statement}".lower()).strip("-")
    return "claim-" + slug[:60]


def claim_anchors_in(text: str) -> list[str]:
    """Anchors of every claim block printed in ``text`` (a cell's stdout).

    Parameters
    ----------
    text : str
        The printed text.

    Returns
    -------
    list of str
        The ids, in order.
    """
    return [claim_anchor(sec, stmt.strip()) for sec, stmt in _CLAIM_LINE.findall(text)]


#: the Chinese claims page's translations of the claims' texts (English → Chinese)
CLAIMS_CATALOGUE = "notebooks/zh/claims.json"
_CLAIM_TEXT_FIELDS = ("statement", "quantity", "condition", "reading", "note", "why")
_CLAIMS_PAGE_TEXT = {
    "en": {"cols": ("notebook", "§", "claim", "source", "book", "ours", "verdict", "criterion, why and note"),
           "why": "why: ", "read": "read as: ", "title": "Claim ledger · 结论检验",
           "intro": ("A <em>book</em> value is a number printed in the book, at the place named; a random result is "
                     "judged over an ensemble of seeded runs by the confidence interval of its mean (<em>undecided</em> "
                     "when the interval straddles the criterion). Every verdict is recomputed from its stored record "
                     "by <code>fogbook claims --recheck</code>.")},
    "zh": {"cols": ("笔记本", "§", "论断", "来源", "原书", "本项目", "判定", "判据、理由与附注"),
           "why": "理由：", "read": "解读：", "title": "论断台账",
           "intro": ("<em>原书</em>值是书中在所注位置印出的数值；随机结果按一组带种子的运行（集合）的均值置信区间判定"
                     "（区间跨越判据时为 <em>undecided</em>，未定）。每个判定都可由 <code>fogbook claims --recheck</code>"
                     " 从其存储记录重新算出。判定标签（holds、does-not-hold、undecided、holds-under-metric）与判据的"
                     "自动生成短语保留英文；尚未翻译的文字以英文显示。")},
}


def translated_records(records: list[dict], edition: str) -> list[dict]:
    """The claim records with their texts in ``edition``'s language.

    Parameters
    ----------
    records : list of dict
        The ledger's claim records.
    edition : {"en", "zh"}
        The edition; for "zh" each of statement, quantity, condition, reading, note and why is replaced by
        its translation in ``notebooks/zh/claims.json`` where that catalogue has a current one.

    Returns
    -------
    list of dict
        Copies of the records (the English ones unchanged for "en", or when the catalogue is absent).
    """
    source = repo_root() / CLAIMS_CATALOGUE
    if edition != "zh" or not source.is_file():
        return [dict(r) for r in records]
    zh = load_text_catalogue(source)
    return [{**r, **{f: zh.get(r[f], r[f]) for f in _CLAIM_TEXT_FIELDS if r.get(f)}} for r in records]


def claims_page(records: list[dict], edition: str = "en") -> str:
    """``claims.html``: every claim with its source, our value, the book's, the verdict, the criterion and its reason.

    Each row links to the claim's printed block in its notebook page. Three groups: verdicts on the book,
    fogbook's own conclusions, model checks, each with its tally.

    Parameters
    ----------
    records : list of dict
        The ledger's claim records.
    edition : {"en", "zh"}
        The edition: the Chinese page shows the claims' texts from ``notebooks/zh/claims.json``.

    Returns
    -------
    str
        The page.
    """
    words = _CLAIMS_PAGE_TEXT[edition]
    records = translated_records(records, edition)
    cols = words["cols"]
    head = "".join(f"<th>{c}</th>" for c in cols)

    def row(rec: dict) -> str:
        nb, section = rec.get("notebook") or "", rec.get("section") or ""
        link = f"html/{html.escape(nb)}.html#{claim_anchor(section, rec.get('statement', ''))}"
        crit = "; ".join(x for x in (rec.get("criterion"), (words["why"] + rec["why"]) if rec.get("why") else "",
                                     rec.get("note")) if x)
        book = rec.get("book_text", "")
        if rec.get("book_ref") and rec.get("book_value") is not None:
            book += f" ({rec['book_ref']})"
        source = html.escape(rec.get("source") or "no source")
        if rec.get("location"):
            source += f"<br><small>{html.escape(rec['location'])}</small>"
        if rec.get("reading"):
            source += f"<br><small>{words['read']}{html.escape(rec['reading'])}</small>"
        ours = html.escape(rec.get("ours_text", ""))
        for name, e in (rec.get("ensembles") or {}).items():
            ours += (f"<br><small>{html.escape(name + ': ' if name else '')}n = {e['n']}, seeds "
                     f"{e['seeds'][0]}–{e['seeds'][-1]}</small>")
        verdict = rec.get("verdict") or ""
        cells = [f'<a href="{link}">{html.escape(nb)}</a>', f"§{html.escape(section)}",
                 html.escape(rec.get("statement", "")) + f"<br><small>{html.escape(rec.get('quantity', ''))}"
                 + (f"; {html.escape(rec['condition'])}" if rec.get("condition") else "") + "</small>",
                 source, html.escape(book), ours,
                 f'<span class="{_VERDICT_CLASS.get(verdict, "")}">{html.escape(verdict)}</span>',
                 f"<small>{html.escape(crit)}</small>"]
        return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"

    def table(rows: list[dict]) -> str:
        return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(row(r) for r in rows)}</tbody></table>"

    groups = {g: [r for r in records if group_of(r) == g] for g in GROUPS}
    summary = "; ".join(f"{_GROUP_HEADINGS[g][0].split(' · ')[0].lower()}: {tally(rows)}"
                        for g, rows in groups.items())
    body = [f"<p>{html.escape(summary)}.</p><p>{words['intro']}</p>"]
    for g, rows in groups.items():
        if rows:
            title, text = _GROUP_HEADINGS[g]
            body.append(f"<h2>{title}</h2><p>{text} {html.escape(tally(rows))}.</p>{table(rows)}")
    extra = (".metric { color: #8a5a00; font-weight: bold; } .undecided { color: #4b4b9a; font-weight: bold; } "
             "td:nth-child(3) { min-width: 12em; } "
             "td:nth-child(2), td:nth-child(7) { white-space: nowrap; } td:nth-child(5), td:nth-child(6) "
             "{ min-width: 4.5em; } td:nth-child(1), td:nth-child(4) { font-size: 0.85em; } "
             "td:nth-child(3), td:nth-child(4), td:nth-child(6), td:nth-child(8) { overflow-wrap: anywhere; }")
    return page(words["title"], "".join(body), edition=edition).replace("</style>", extra + "</style>")
