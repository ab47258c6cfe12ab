"""``fogbook reproduce``: run every notebook headless and collect what it produced.

Each notebook is executed top to bottom in a fresh Python kernel of the current
interpreter, with its own folder as working directory and with the claim ledger
switched on (``FOGBOOK_CLAIMS_FILE``/``FOGBOOK_NOTEBOOK``, see :mod:`fogbook.book.claims`).
A progress line per notebook shows its name, run time and ok/FAILED. The build
folder then holds::

    build/index.html                  notebooks, run time, slowest cell, pass/fail, links
    build/claims.json, claims.html    every claim of every notebook with its verdict
    build/notebooks/<name>.ipynb      the executed notebook (also when it failed)
    build/html/<name>.html            the executed notebook as a web page (reads offline: MathJax is
                                      served from build/mathjax/, widget cells show their static figure)
    build/figures/<name>/<cell>-<k>.png   every PNG figure (cell = index in the notebook)
    build/claims/<name>.jsonl         that notebook's raw claim records
    build/results/<name>.json         that notebook's run record (time, status, error)
    build/logs/<name>.log             the kernel's own stderr
    build/api/index.html              the API reference (:mod:`fogbook.book.apidoc`; Sphinx's warnings in
                                      build/logs/api.log), rebuilt by every full run of the project's notebooks

Running a subset (``--only``) refreshes those notebooks' entries and keeps the
others' earlier results in the index and the ledger (each row shows when it ran).

Both editions (:func:`reproduce_editions`, ``fogbook reproduce --lang zh|en|all``): the English notebooks
build into ``build/``, the Chinese ones (``notebooks/zh/``, :mod:`fogbook.book.i18n`) into ``build/zh/``
with the same layout; each kernel runs with ``FOGBOOK_LANG`` set to its edition, and every notebook page
and gallery links to the same page of the other edition. A figure that would draw a missing-glyph box
fails its notebook (the kernel turns matplotlib's "Glyph … missing from font" warning into an error).
"""
from __future__ import annotations

import base64
import copy
import html
import json
import math
import multiprocessing
import os
import re
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable, Sequence, TextIO

from . import claims as _claims
from . import gallery as _gallery
from .apidoc import build_api
from .nbtools import execute_notebook
from .paths import CHECKOUT_COMMAND, default_notebooks_dir, repo_root
from .._extras import require_modules
from ..language import ENV_VAR as _LANG_ENV, LANGUAGES, check_language
from ..validate import check_int, check_positive

# nbconvert and MathJax are imported where the build is written; their absence is told here, at once
require_modules("notebooks", "fogbook reproduce", "nbformat", "nbconvert", "jupyter_server_mathjax")

__all__ = [
    "UnknownNotebookError",
    "NotebookResult",
    "ReproduceReport",
    "repo_root",
    "default_notebooks_dir",
    "find_notebooks",
    "select_notebooks",
    "run_notebook",
    "reproduce",
    "reproduce_editions",
    "collect_claims",
    "write_index",
]

#: per-notebook time budget in seconds (the course's speed goal); slower runs are flagged
DEFAULT_BUDGET_S = 20.0
#: where the build's pages load MathJax 2.7 from (copied from jupyter-server-mathjax by install_mathjax)
MATHJAX_URL = "../mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
_WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
#: the kernel's warning filter: a glyph missing from every font of a figure is an error, not a box
GLYPH_WARNINGS_ERROR = "error:Glyph:UserWarning"
_EXTERNAL_SCRIPT = re.compile(r'<script[^>]+src="https?://[^"]*"[^>]*>\s*</script>\s*')


class UnknownNotebookError(ValueError):
    """Raised when ``--only`` names no existing notebook."""


@dataclass
class NotebookResult:
    """Outcome of executing one notebook.

    Attributes
    ----------
    name : str
        The notebook's file stem.
    ok : bool
        Whether every cell ran.
    seconds : float
        Run time, kernel start included (s).
    error : str
        The failing cell's error ("" when ok).
    figures : int
        PNG figures written.
    claims : int
        Claims the notebook evaluated.
    slowest_cell : int or None
        Index of its slowest cell.
    slowest_seconds : float or None
        That cell's run time (s).
    finished : str
        When the run finished (ISO time, UTC).
    """

    name: str
    ok: bool
    seconds: float
    error: str = ""
    figures: int = 0
    claims: int = 0
    slowest_cell: int | None = None
    slowest_seconds: float | None = None
    finished: str = ""

    @property
    def status(self) -> str:
        """"ok" or "FAILED"."""
        return "ok" if self.ok else "FAILED"


@dataclass
class ReproduceReport:
    """What one ``reproduce`` call did.

    Attributes
    ----------
    build : Path
        The build folder.
    results : list of NotebookResult
        One per notebook run, in the order asked.
    seconds : float
        Wall time of the notebook runs (s).
    recheck_problems : list of str
        Stored verdicts that ``claims --recheck`` did not reproduce (empty: all did).
    edition : str
        The edition run, "en" or "zh".
    """

    build: Path
    results: list[NotebookResult]
    seconds: float
    recheck_problems: list[str] = field(default_factory=list)
    edition: str = "en"

    @property
    def ok(self) -> bool:
        """True when every notebook ran and every stored verdict was reproduced."""
        return all(r.ok for r in self.results) and not self.recheck_problems

    @property
    def failed(self) -> list[str]:
        """Names of the notebooks that failed (and ``claims --recheck`` when a stored verdict disagrees)."""
        return [r.name for r in self.results if not r.ok] + (["claims --recheck"] if self.recheck_problems else [])


def find_notebooks(folder: str | Path) -> list[Path]:
    """All ``*.ipynb`` files directly in ``folder``, sorted by name (checkpoints ignored).

    Parameters
    ----------
    folder : path
        The notebook folder.

    Returns
    -------
    list of Path
        The notebooks.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"notebook folder {folder} does not exist; fogbook reproduce runs the notebooks of a "
                                f"source checkout, which the installed package does not carry: {CHECKOUT_COMMAND}")
    return sorted(p for p in folder.glob("*.ipynb") if not p.name.startswith("."))


def select_notebooks(notebooks: Sequence[Path], only: Iterable[str] | None) -> list[Path]:
    """Notebooks whose file stem contains any of ``only`` (case-insensitive substring).

    Parameters
    ----------
    notebooks : sequence of Path
        The notebooks to choose from.
    only : iterable of str or None
        Parts of names; None or empty keeps all.

    Returns
    -------
    list of Path
        The chosen notebooks, in their order.

    Raises
    ------
    UnknownNotebookError
        If a name matches nothing (the message lists the available notebooks).
    """
    patterns = [p for p in (only or []) if p is not None]
    if not patterns:
        return list(notebooks)
    chosen: set[Path] = set()
    for pattern in patterns:
        if not isinstance(pattern, str) or not pattern.strip():
            raise UnknownNotebookError("--only needs a non-empty notebook name or part of one")
        hits = [nb for nb in notebooks if pattern.strip().lower() in nb.stem.lower()]
        if not hits:
            names = ", ".join(nb.stem for nb in notebooks) or "(none)"
            raise UnknownNotebookError(f"no notebook matches {pattern!r}; available: {names}")
        chosen.update(hits)
    return [nb for nb in notebooks if nb in chosen]


# --------------------------------------------------------------------------- one notebook

class _Build:
    """Paths inside the build folder."""

    def __init__(self, root: Path):
        self.root = root
        self.notebooks = root / "notebooks"
        self.html = root / "html"
        self.figures = root / "figures"
        self.claims = root / "claims"
        self.results = root / "results"
        self.logs = root / "logs"

    def create(self) -> None:
        for d in (self.notebooks, self.html, self.figures, self.claims, self.results, self.logs):
            d.mkdir(parents=True, exist_ok=True)


def _error_summary(nb, exc: BaseException) -> str:
    """One line naming the failing cell and the exception.

    A cell error leaves an error output, which names the exception; a timeout or a
    dead kernel does not, so the last cell that started is named instead. Cells
    tagged ``raises-exception`` (allowed errors) are passed over.
    """
    for i, cell in enumerate(nb.cells):
        if "raises-exception" in cell.get("metadata", {}).get("tags", []):
            continue
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return f"cell {i}: {out.get('ename', 'Error')}: {out.get('evalue', '')}".strip()
    started = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and c.get("execution_count")]
    where = f"cell {started[-1]}: " if started else ""
    text = [line for line in str(exc).strip().splitlines() if line.strip()]
    return f"{where}{type(exc).__name__}: {text[0] if text else ''}".strip()


def _parse_time(stamp: str) -> datetime:
    return datetime.fromisoformat(stamp.replace("Z", "+00:00"))


def _slowest_cell(nb) -> tuple[int | None, float | None]:
    """Index and duration of the slowest cell, from nbclient's timing metadata."""
    best: tuple[int | None, float | None] = (None, None)
    for i, cell in enumerate(nb.cells):
        timing = cell.get("metadata", {}).get("execution", {})
        start, end = timing.get("iopub.execute_input"), timing.get("shell.execute_reply")
        if not (start and end):
            continue
        try:
            dt = (_parse_time(end) - _parse_time(start)).total_seconds()
        except ValueError:
            continue
        if best[1] is None or dt > best[1]:
            best = (i, dt)
    return best


def _extract_figures(nb, folder: Path) -> int:
    """Write every ``image/png`` output as ``<cell>-<k>.png``; return how many."""
    if folder.exists():
        shutil.rmtree(folder)
    count = 0
    for i, cell in enumerate(nb.cells):
        k = 0
        for out in cell.get("outputs", []):
            data = out.get("data", {}) if out.get("output_type") in ("display_data", "execute_result") else {}
            png = data.get("image/png")
            if not png:
                continue
            k += 1
            folder.mkdir(parents=True, exist_ok=True)
            raw = "".join(png) if isinstance(png, list) else png
            (folder / f"{i:02d}-{k}.png").write_bytes(base64.b64decode(raw))
            count += 1
    return count


def install_mathjax(build: Path) -> Path:
    """Copy MathJax (without its translations) into ``build/mathjax`` once; return the folder."""
    import jupyter_server_mathjax  # lazy: notebook tooling, only when a build is written

    target = Path(build) / "mathjax"
    if not (target / "MathJax.js").is_file():
        source = Path(jupyter_server_mathjax.__file__).parent / "static"
        shutil.copytree(source, target, dirs_exist_ok=True, ignore=shutil.ignore_patterns("localization"))
    return target


def offline_copy(nb):
    """A copy of ``nb`` for a static page: widget views become a one-line note (the static figure
    next to each widget carries its content) and the saved widget state is dropped, so no widget
    manager is loaded from the network."""
    import nbformat  # lazy: notebook tooling, only when a build is written

    page = copy.deepcopy(nb)
    page.metadata.pop("widgets", None)
    cells = []
    for cell in page.cells:
        cells.append(cell)
        if cell.cell_type != "code":
            continue
        stdout = "".join(o.get("text", "") for o in cell.get("outputs", []) if o.get("output_type") == "stream")
        anchors = _gallery.claim_anchors_in(stdout)
        if anchors:        # targets for the claim table's links, just above the cell that printed them
            cells.insert(len(cells) - 1, nbformat.v4.new_markdown_cell("".join(f'<a id="{a}"></a>' for a in anchors)))
        outputs = []
        for out in cell.get("outputs", []):
            if _WIDGET_MIME in out.get("data", {}):
                out = nbformat.v4.new_output("display_data", data={
                    "text/plain": "(interactive widget: open the notebook in JupyterLab to move its sliders; "
                                  "the static figure beside it shows the default values)"})
            outputs.append(out)
        cell.outputs = outputs
    page.cells = cells
    return page


def _write_html(nb, target: Path, error: str, edition: str = "en", linked: bool = False) -> None:
    """Export the executed notebook to HTML that reads offline; a failure banner heads a failed notebook."""
    import nbformat  # lazy: notebook tooling, only when a build is written
    from nbconvert import HTMLExporter  # lazy: 0.6 s import, only when a build is written

    page = offline_copy(nb)
    if linked:              # the same page in the other edition
        page.cells.insert(0, nbformat.v4.new_markdown_cell(_gallery.edition_link_markdown(edition, target.stem)))
    if error:
        banner = nbformat.v4.new_markdown_cell(
            f"**This notebook FAILED in `fogbook reproduce`:** `{error}`\n\n"
            "The cells below show the outputs up to the failure."
        )
        page.cells.insert(0, banner)
    try:
        body, _ = HTMLExporter(mathjax_url=MATHJAX_URL).from_notebook_node(page)
        body = _EXTERNAL_SCRIPT.sub("", body)           # require.js is only needed by widgets, dropped above
        body = body.replace("</head>", _gallery.cjk_font_css(body) + "</head>", 1)   # Chinese without a system font
    except Exception as exc:  # an exporter problem must not hide the run's result
        body = (f"<html><body><h1>{html.escape(target.stem)}</h1><p>HTML export failed: "
                f"{html.escape(f'{type(exc).__name__}: {exc}')}</p><p>Run error: {html.escape(error)}</p>"
                "</body></html>")
    target.write_text(body, encoding="utf-8")


def _counterpart(path: Path, edition: str) -> Path:
    """The same notebook in the other edition: ``notebooks/zh/X.ipynb`` for ``notebooks/X.ipynb`` and back."""
    return path.parent / "zh" / path.name if edition == "en" else path.parent.parent / path.name


def run_notebook(path: str | Path, build: str | Path, *, timeout: float = 600.0, edition: str = "en") -> NotebookResult:
    """Execute one notebook in a fresh kernel of ``edition`` and write its outputs into ``build``.

    Never raises for a failing notebook: its error is recorded, and its partial outputs are still written.

    Parameters
    ----------
    path : path
        The notebook.
    build : path
        The build folder.
    timeout : float
        Per-cell timeout in seconds.
    edition : {"en", "zh"}
        The edition (the kernel's ``FOGBOOK_LANG``).

    Returns
    -------
    NotebookResult
        How the run went.
    """
    import nbformat  # lazy: notebook tooling, only when a build is written

    path = Path(path).resolve()
    b = _Build(Path(build))
    b.create()
    name = path.stem
    claims_file = b.claims / f"{name}.jsonl"
    claims_file.unlink(missing_ok=True)
    env = dict(os.environ)
    env.pop("MPLBACKEND", None)  # let the kernel use the inline backend, so figures become outputs
    env[_claims.CLAIMS_FILE_ENV] = str(claims_file.resolve())
    env[_claims.NOTEBOOK_ENV] = name
    env[_LANG_ENV] = edition
    env["PYTHONWARNINGS"] = ",".join(w for w in (env.get("PYTHONWARNINGS", ""), GLYPH_WARNINGS_ERROR) if w)

    nb = nbformat.read(path, as_version=4)
    error = ""
    start = time.perf_counter()
    with (b.logs / f"{name}.log").open("w", encoding="utf-8") as log:
        try:
            execute_notebook(path, timeout=max(1, math.ceil(timeout)), env=env, nb=nb, stderr=log)
        except Exception as exc:  # any failure (cell error, timeout, dead kernel) is the notebook's result
            error = _error_summary(nb, exc)
    seconds = time.perf_counter() - start

    nbformat.write(nb, b.notebooks / path.name)
    figures = _extract_figures(nb, b.figures / name)
    _write_html(nb, b.html / f"{name}.html", error, edition, _counterpart(path, edition).is_file())
    n_claims = len(_claims.latest_records(_claims.load_records(claims_file))) if claims_file.exists() else 0
    slow_i, slow_s = _slowest_cell(nb)
    result = NotebookResult(
        name=name, ok=not error, seconds=round(seconds, 3), error=error, figures=figures, claims=n_claims,
        slowest_cell=slow_i, slowest_seconds=None if slow_s is None else round(slow_s, 3),
        finished=datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
    )
    (b.results / f"{name}.json").write_text(json.dumps(asdict(result), indent=1), encoding="utf-8")
    return result


# --------------------------------------------------------------------------- collection

def _load_results(build: _Build, names: Sequence[str]) -> dict[str, NotebookResult]:
    out = {}
    for name in names:
        f = build.results / f"{name}.json"
        if f.exists():
            try:
                out[name] = NotebookResult(**json.loads(f.read_text(encoding="utf-8")))
            except (TypeError, ValueError):
                continue  # a record from an incompatible older version: treat as not run
    return out


def collect_claims(build: str | Path, names: Sequence[str], edition: str = "en") -> list[dict]:
    """Ledger of the given notebooks (in that order) from their ``claims/<name>.jsonl`` files.

    It is written to ``claims.json`` and ``claims.html`` in ``build``.

    Parameters
    ----------
    build : path
        The build folder.
    names : sequence of str
        Notebook stems.
    edition : {"en", "zh"}
        The edition of the page (the Chinese one shows the claims' translated texts).

    Returns
    -------
    list of dict
        The claim records.
    """
    b = _Build(Path(build))
    b.create()
    records: list[dict] = []
    for name in names:
        f = b.claims / f"{name}.jsonl"
        if f.exists():
            for rec in _claims.latest_records(_claims.load_records(f)):
                rec["notebook"] = rec.get("notebook") or name
                records.append(rec)
    (b.root / "claims.json").write_text(json.dumps(records, indent=1, ensure_ascii=False), encoding="utf-8")
    (b.root / "claims.html").write_text(_gallery.claims_page(records, edition), encoding="utf-8")
    return records


def write_index(build: str | Path, names: Sequence[str], *, budget: float = DEFAULT_BUDGET_S,
                wall_seconds: float | None = None, edition: str | None = None) -> Path:
    """Write the gallery ``index.html`` and its pages (figures per notebook, course plan, glossary).

    The index shows each chapter with its notebooks' titles, status, run time, claims and figure
    thumbnails (click: that notebook's figure page), then the run table (status, run time, slowest
    cell, links). Every link is relative, so the build reads offline from the file system.

    Parameters
    ----------
    build : path
        The build folder.
    names : sequence of str
        Every notebook stem, in gallery order.
    budget : float
        Per-notebook time budget (s); slower runs are flagged.
    wall_seconds : float, optional
        The last run's elapsed time, shown when given.
    edition : {"en", "zh"}, optional
        With it the page links to the other edition's gallery.

    Returns
    -------
    Path
        The ``index.html`` written.
    """
    b = _Build(Path(build))
    b.create()
    names = list(names)
    results = _load_results(b, names)
    rows = []
    for name in names:
        r = results.get(name)
        esc = html.escape(name)
        if r is None:
            rows.append(f'<tr class="notrun"><td>{esc}</td><td>not run</td>' + "<td></td>" * 6 + "</tr>")
            continue
        figure_page = _gallery.write_figure_page(b.root, name)
        slow = "" if r.slowest_cell is None else f"cell {r.slowest_cell}: {r.slowest_seconds:.1f} s"
        over = " over-budget" if r.seconds > budget else ""
        status = "ok" if r.ok else f"FAILED<br><small>{html.escape(r.error)}</small>"
        links = (f'<a href="html/{esc}.html">page</a> · <a href="notebooks/{esc}.ipynb">ipynb</a>'
                 + (f' · <a href="figures/{esc}/index.html">figures</a>' if figure_page else ""))
        rows.append(
            f'<tr class="{"ok" if r.ok else "failed"}{over}"><td>{esc}</td><td>{status}</td>'
            f'<td class="num">{r.seconds:.1f} s</td><td>{slow}</td><td class="num">{r.figures}</td>'
            f'<td class="num">{r.claims}</td><td>{links}</td><td>{html.escape(r.finished)}</td></tr>'
        )
    _gallery.write_course_page(b.root, edition or "en")
    _gallery.write_glossary_page(b.root, edition or "en")
    done = [results[n] for n in names if n in results]
    total = sum(r.seconds for r in done)
    n_fail = sum(not r.ok for r in done)
    wall = "" if wall_seconds is None else f" (last run took {wall_seconds:.1f} s)"
    extra = """
tr.ok td:nth-child(2) { color: #176317; font-weight: bold; }
tr.failed td:nth-child(2) { color: #a31515; font-weight: bold; }
tr.over-budget td:nth-child(3) { color: #a31515; }
tr.notrun { color: #888; }"""
    body = ("" if edition is None else _gallery.edition_link_html(edition)) + f"""<p>{len(done)} of {len(names)} notebooks run, {n_fail} failed; run times add up to {total:.1f} s{wall}
(budget {budget:g} s per notebook; slower ones in red). The book's claims and our verdicts:
<a href="claims.html">claim ledger</a>. For lecturers: <a href="course.html">course plan</a>,
<a href="glossary.html">glossary</a>.</p>
{_gallery.chapter_sections(b.root, names, results)}
<h2>Runs</h2>
<table><thead><tr><th>notebook</th><th>status</th><th>run time</th><th>slowest cell</th>
<th>figures</th><th>claims</th><th>links</th><th>run at</th></tr></thead><tbody>
{chr(10).join(rows)}
</tbody></table>"""
    text = _gallery.page("fogbook reproduce — gallery", body, edition=edition or "en").replace("</style>", extra + "</style>")
    target = b.root / "index.html"
    target.write_text(text, encoding="utf-8")
    return target


# --------------------------------------------------------------------------- driver

def _progress_line(i: int, n: int, r: NotebookResult, width: int, budget: float, tag: str = "") -> str:
    flag = f"  (over the {budget:g} s budget)" if r.seconds > budget else ""
    line = f"[{i:>{len(str(n))}}/{n}] {tag}{r.name:<{width}} {r.seconds:6.1f} s  {r.status}{flag}"
    if not r.ok:
        line += f"\n        {r.error}"
    return line


def _write_api_reference(build: Path, out: TextIO) -> None:
    """Build ``build/api/`` (the notebooks' MathJax copy draws its maths); one line of output, warnings to a log.

    Sphinx runs in a child interpreter: its work is pure Python, and in this process it would hold the lock
    the threads that drive the notebook kernels and write their pages need.
    """
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as child:
        api = child.submit(build_api, build / "api", build / "mathjax").result()
    log = build / "logs" / "api.log"
    log.write_text("".join(entry + "\n" for entry in api.warnings), encoding="utf-8")
    note = f"; {len(api.warnings)} Sphinx warning(s) in {log}" if api.warnings else ""
    print(f"API reference: {len(api.modules)} modules in {time.perf_counter() - t0:.1f} s -> {api.index}{note}",
          file=out, flush=True)


@dataclass
class _Plan:
    """One edition's run: its notebook folder, build folder, all its notebooks and those chosen to run."""

    folder: Path
    build: Path
    edition: str
    notebooks: list[Path]
    chosen: list[Path]
    api: bool                    # whether this run (re)writes the API reference into build/api


def _plan(notebooks_dir: str | Path | None, build: str | Path | None, only: Iterable[str] | None, edition: str,
          out: TextIO) -> _Plan:
    """Check one edition's arguments, create its build folder and say what will run."""
    edition = check_language(edition, "edition")
    folder = Path(notebooks_dir) if notebooks_dir is not None else default_notebooks_dir()
    all_nbs = find_notebooks(folder)
    if not all_nbs:
        raise FileNotFoundError(f"no notebooks (*.ipynb) in {folder}")
    chosen = select_notebooks(all_nbs, only)
    build = Path(build) if build is not None else folder.resolve().parent / "build"
    _Build(build).create()
    install_mathjax(build)
    # the reference documents this package, so it comes with the project's own notebooks (not a lecturer's
    # folder or the tests' scratch notebooks); a partial run makes it only when it is missing
    own_notebooks = folder.resolve() == default_notebooks_dir().resolve()
    api = edition == "en" and own_notebooks and (only is None or not (build / "api" / "index.html").is_file())
    print(f"fogbook reproduce: {len(chosen)} notebook(s) from {folder} -> {build}", file=out, flush=True)
    return _Plan(folder, build, edition, all_nbs, chosen, api)


def _run_plans(plans: Sequence[_Plan], *, jobs: int, timeout: float, budget: float,
               out: TextIO) -> list[tuple[dict[Path, NotebookResult], float]]:
    """Run every plan's notebooks (and the API reference a plan asks for) in one pool of ``jobs`` workers.

    One pool for all editions keeps every worker busy until the last task: the API reference, the longest
    task, goes in first, then the notebooks edition by edition. Returns, per plan, its results and the time
    from the start until its last notebook finished (s).
    """
    tagged = len(plans) > 1
    width = max((len(p.stem) for plan in plans for p in plan.chosen), default=10)
    total = sum(len(plan.chosen) for plan in plans)
    results: list[dict[Path, NotebookResult]] = [{} for _ in plans]
    elapsed = [0.0 for _ in plans]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        api = [pool.submit(_write_api_reference, plan.build, out) for plan in plans if plan.api]
        futures = {pool.submit(run_notebook, path, plan.build, timeout=timeout, edition=plan.edition): (k, path)
                   for k, plan in enumerate(plans) for path in plan.chosen}
        for done, fut in enumerate(as_completed(futures), start=1):
            k, path = futures[fut]
            r = fut.result()
            results[k][path] = r
            elapsed[k] = time.perf_counter() - t0
            tag = f"{plans[k].edition} " if tagged else ""
            print(_progress_line(done, total, r, width, budget, tag), file=out, flush=True)
        for fut in api:
            fut.result()
    return list(zip(results, elapsed))


def _finish(plan: _Plan, results: dict[Path, NotebookResult], elapsed: float, budget: float,
            out: TextIO) -> ReproduceReport:
    """Write one edition's index and ledger, print its summary and re-check its verdicts."""
    names = [p.stem for p in plan.notebooks]
    write_index(plan.build, names, budget=budget, wall_seconds=elapsed, edition=plan.edition)
    records = collect_claims(plan.build, names, plan.edition)
    ordered = [results[p] for p in plan.chosen]
    n_fail = sum(not r.ok for r in ordered)
    print(f"\n{len(ordered)} notebook(s) in {elapsed:.1f} s ({plan.edition} edition): {len(ordered) - n_fail} ok, "
          f"{n_fail} failed; see {plan.build / 'index.html'}", file=out)
    print(f"\nClaim ledger ({plan.build / 'claims.html'}):", file=out)
    print(_claims.format_table(records), file=out, flush=True)
    problems = _claims.recheck(records)
    for line in problems:
        print(f"recheck FAILED: {line}", file=out)
    print(f"recheck: {len(records) - len(problems)} of {len(records)} verdicts reproduced from their stored records",
          file=out, flush=True)
    return ReproduceReport(build=plan.build, results=ordered, seconds=elapsed, recheck_problems=problems,
                           edition=plan.edition)


def _checked_options(timeout: float, jobs: int, budget: float) -> tuple[float, int, float]:
    return check_positive(timeout, "timeout"), check_int(jobs, "jobs", minimum=1), check_positive(budget, "budget")


def reproduce(
    notebooks_dir: str | Path | None = None,
    build: str | Path | None = None,
    *,
    only: Iterable[str] | None = None,
    timeout: float = 600.0,
    jobs: int = 1,
    budget: float = DEFAULT_BUDGET_S,
    out: TextIO | None = None,
    edition: str = "en",
) -> ReproduceReport:
    """Execute the (selected) notebooks and write the build folder.

    Parameters
    ----------
    notebooks_dir : path, optional
        Folder of notebooks; default :func:`default_notebooks_dir`.
    build : path, optional
        Output folder; default ``build`` next to the notebook folder.
    only : iterable of str, optional
        Run only notebooks whose name contains one of these (case-insensitive).
    timeout : float
        Per-cell timeout in seconds.
    jobs : int
        Notebooks run at the same time (each in its own kernel).
    budget : float
        Per-notebook time budget in seconds; slower notebooks are flagged.
    out : text stream, optional
        Where progress lines go (default ``sys.stdout``).
    edition : {"en", "zh"}
        The edition these notebooks are (the kernels' ``FOGBOOK_LANG``; pages link to the other edition).

    Returns
    -------
    ReproduceReport
        The runs, their time and the re-check's problems.

    Raises
    ------
    ValueError
        If ``timeout``, ``jobs``, ``budget`` or ``edition`` is out of range.
    FileNotFoundError
        If the folder holds no notebook.
    UnknownNotebookError
        If ``only`` names no notebook of the folder.
    """
    out = out or sys.stdout
    timeout, jobs, budget = _checked_options(timeout, jobs, budget)
    plan = _plan(notebooks_dir, build, only, edition, out)
    [(results, elapsed)] = _run_plans([plan], jobs=jobs, timeout=timeout, budget=budget, out=out)
    return _finish(plan, results, elapsed, budget, out)


def reproduce_editions(
    notebooks_dir: str | Path | None = None,
    build: str | Path | None = None,
    *,
    lang: str = "all",
    only: Iterable[str] | None = None,
    out: TextIO | None = None,
    timeout: float = 600.0,
    jobs: int = 1,
    budget: float = DEFAULT_BUDGET_S,
) -> list[ReproduceReport]:
    """:func:`reproduce` each edition ``lang`` asks for, all of them in one pool of ``jobs`` workers.

    The English notebooks of ``notebooks_dir`` go into ``build``, the Chinese ones of ``notebooks_dir/zh`` into
    ``build/zh``.

    Parameters
    ----------
    notebooks_dir : path, optional
        Folder of the English notebooks; default :func:`default_notebooks_dir`.
    build : path, optional
        Output folder; default ``build`` next to the notebook folder.
    lang : {"en", "zh", "all"}
        The editions to run; "all" runs the Chinese one when ``notebooks_dir/zh`` holds notebooks.
    only : iterable of str, optional
        Run only notebooks whose name contains one of these, in each edition.
    out : text stream, optional
        Where progress lines go (default ``sys.stdout``).
    timeout, jobs, budget
        As for :func:`reproduce`; ``jobs`` workers serve both editions.

    Returns
    -------
    list of ReproduceReport
        One per edition run.

    Raises
    ------
    ValueError
        If ``lang``, ``timeout``, ``jobs`` or ``budget`` is out of range.
    UnknownNotebookError
        If a name of ``only`` matches in neither edition.
    """
    out = out or sys.stdout
    if lang != "all":
        lang = check_language(lang, "lang")
    timeout, jobs, budget = _checked_options(timeout, jobs, budget)
    folder = Path(notebooks_dir) if notebooks_dir is not None else default_notebooks_dir()
    build = Path(build) if build is not None else folder.resolve().parent / "build"
    places = {"en": (folder, build), "zh": (folder / "zh", build / "zh")}
    # "all": a notebook folder without a zh/ of Chinese notebooks (e.g. one's own) builds English only
    chosen = (tuple(e for e in LANGUAGES if e == "en" or places[e][0].is_dir() and find_notebooks(places[e][0]))
              if lang == "all" else (lang,))
    if only:
        # --only may name a notebook one edition lacks (not yet translated): each edition runs what it has
        subsets = {e: _names_in(places[e][0], only) for e in chosen}
        if not any(subsets.values()):
            select_notebooks(find_notebooks(places[chosen[0]][0]), only)       # raises, listing the notebooks
        plans = [_plan(*places[e], subsets[e], e, out) for e in chosen if subsets[e]]
    else:
        plans = [_plan(*places[e], None, e, out) for e in chosen]
    runs = _run_plans(plans, jobs=jobs, timeout=timeout, budget=budget, out=out)
    return [_finish(plan, results, elapsed, budget, out) for plan, (results, elapsed) in zip(plans, runs)]


def _names_in(folder: Path, only: Iterable[str]) -> list[str]:
    """The patterns of ``only`` that name a notebook in ``folder`` (none when it does not exist)."""
    stems = [p.stem.lower() for p in find_notebooks(folder)] if folder.is_dir() else []
    return [o for o in only if isinstance(o, str) and o.strip() and any(o.strip().lower() in s for s in stems)]

