"""The gallery pages of a ``fogbook reproduce`` build: chapters with figure thumbnails, a page of
figures per notebook, the course plan and the glossary — all relative links, readable offline from
the file system.

Pages written into the build folder::

    figures/<name>/index.html     every figure of a notebook at full size, each with its cell number
    course.html                   notebooks/COURSE.md rendered
    glossary.html                 data/glossary.csv as a table

and :func:`chapter_sections` gives the chapter cards that head ``index.html``.
"""
from __future__ import annotations

import html
import json
import re
from pathlib import Path

from .._extras import import_optional
from . import glossary as _glossary
from .claims import GROUPS, group_of, tally
from .paths import repo_root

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


def page(title: str, body: str, *, depth: int = 0) -> str:
    """A stand-alone HTML page with the shared style; ``depth`` folders below the build root."""
    up = "../" * depth
    nav = (f'<p><a href="{up}index.html">gallery</a> · <a href="{up}claims.html">claims</a> · '
           f'<a href="{up}course.html">course plan</a> · <a href="{up}glossary.html">glossary</a></p>')
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{PAGE_STYLE}</style></head><body>\n{nav}\n"
            f"<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def chapter_of(name: str) -> str:
    """The gallery section of notebook ``name`` (by its number prefix)."""
    for prefix, chapter in CHAPTERS.items():
        if name.startswith(prefix):
            return chapter
    return "Other notebooks"


def notebook_title(path: Path) -> str:
    """The first Markdown heading of a notebook (its file stem when it has none or cannot be read)."""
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
    """``figures/<name>/index.html``: every figure of the notebook at full size; None when it has none."""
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


def write_course_page(build: Path) -> Path:
    """``course.html`` from ``notebooks/COURSE.md`` (a note when the plan is missing)."""
    source = repo_root() / "notebooks" / "COURSE.md"
    text = source.read_text(encoding="utf-8") if source.is_file() else "The course plan `notebooks/COURSE.md` is missing."
    text = re.sub(r"\(([\w.-]+)\.ipynb\)", r"(html/\1.html)", text)        # notebook links -> executed pages
    target = build / "course.html"
    mistune = import_optional("mistune", "notebooks", "the course page of fogbook reproduce")  # nbconvert's Markdown
    target.write_text(page("Course plan · 课程安排", mistune.html(text)), encoding="utf-8")
    return target


def write_glossary_page(build: Path) -> Path:
    """``glossary.html`` from ``data/glossary.csv``."""
    terms = _glossary.load_glossary()
    body = (f"<p>{len(terms)} terms. Source: <code>data/glossary.csv</code>.</p>"
            + _glossary.html_table(terms, link=lambda nb: f"html/{nb}.html"))
    target = build / "glossary.html"
    target.write_text(page("Glossary · 术语表", body), encoding="utf-8")
    return target


def chapter_sections(build: Path, names: list[str], results: dict) -> str:
    """HTML of the chapter cards: title, status, run time, claims, thumbnails linking to the figure page."""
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
    """The HTML id of a claim's printed block in its notebook page (same on both sides of the link)."""
    slug = re.sub(r"[^a-z0-9]+", "-", f"{section} {statement}".lower()).strip("-")
    return "claim-" + slug[:60]


def claim_anchors_in(text: str) -> list[str]:
    """Anchors of every claim block printed in ``text`` (a cell's stdout)."""
    return [claim_anchor(sec, stmt.strip()) for sec, stmt in _CLAIM_LINE.findall(text)]


def claims_page(records: list[dict]) -> str:
    """``claims.html``: every claim with its source, our value, the book's, the verdict, the criterion and
    its reason; each row links to the claim's printed block in its notebook page. Three groups: verdicts on
    the book, fogbook's own conclusions, model checks, each with its tally."""
    cols = ("notebook", "§", "claim", "source", "book", "ours", "verdict", "criterion, why and note")
    head = "".join(f"<th>{c}</th>" for c in cols)

    def row(rec: dict) -> str:
        nb, section = rec.get("notebook") or "", rec.get("section") or ""
        link = f"html/{html.escape(nb)}.html#{claim_anchor(section, rec.get('statement', ''))}"
        crit = "; ".join(x for x in (rec.get("criterion"), ("why: " + rec["why"]) if rec.get("why") else "",
                                     rec.get("note")) if x)
        book = rec.get("book_text", "")
        if rec.get("book_ref") and rec.get("book_value") is not None:
            book += f" ({rec['book_ref']})"
        source = html.escape(rec.get("source") or "no source")
        if rec.get("location"):
            source += f"<br><small>{html.escape(rec['location'])}</small>"
        if rec.get("reading"):
            source += f"<br><small>read as: {html.escape(rec['reading'])}</small>"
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
    body = [f"<p>{html.escape(summary)}.</p><p>A <em>book</em> value is a number printed in the book, at the place "
            "named; a random result is judged over an ensemble of seeded runs by the confidence interval of its mean "
            "(<em>undecided</em> when the interval straddles the criterion). Every verdict is recomputed from its "
            "stored record by <code>fogbook claims --recheck</code>.</p>"]
    for g, rows in groups.items():
        if rows:
            title, text = _GROUP_HEADINGS[g]
            body.append(f"<h2>{title}</h2><p>{text} {html.escape(tally(rows))}.</p>{table(rows)}")
    extra = (".metric { color: #8a5a00; font-weight: bold; } .undecided { color: #4b4b9a; font-weight: bold; } "
             "td:nth-child(3) { min-width: 12em; } "
             "td:nth-child(2), td:nth-child(7) { white-space: nowrap; } td:nth-child(5), td:nth-child(6) "
             "{ min-width: 4.5em; } td:nth-child(1), td:nth-child(4) { font-size: 0.85em; } "
             "td:nth-child(3), td:nth-child(4), td:nth-child(6), td:nth-child(8) { overflow-wrap: anywhere; }")
    return page("Claim ledger · 结论检验", "".join(body)).replace("</style>", extra + "</style>")
