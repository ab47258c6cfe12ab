"""fogbook reproduce / fogbook claims end to end on a tiny temporary notebook folder:
one notebook that passes (a figure, a claim, an allowed exception) and one that fails."""
import json
import subprocess
import sys

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from fogbook.book import cli
from fogbook.book import reproduce as R

GOOD = "01-Good-Example"
BAD = "02-Broken"


def write_notebooks(folder):
    folder.mkdir()
    good = new_notebook(cells=[
        new_markdown_cell("# A passing notebook"),
        new_code_cell("%matplotlib inline\nimport os\nimport matplotlib.pyplot as plt\n"
                      "from fogbook.book.claims import Claim, within"),
        new_code_cell("fig, ax = plt.subplots()\n_ = ax.plot([0, 1], [1, 0])"),
        new_code_cell("c = Claim('0.1', 'Two plus two is four.', 'sum', 'integers', source='fogbook')\n"
                      "print(c.evaluate(2 + 2, within(4, abs=0.5, why='integers: any error is at least 1')))"),
        new_code_cell("raise KeyError('allowed')", metadata={"tags": ["raises-exception"]}),
        new_code_cell("print(os.path.basename(os.getcwd()))"),
    ])
    bad = new_notebook(cells=[
        new_code_cell("raise ValueError('allowed, not the failure')", metadata={"tags": ["raises-exception"]}),
        new_code_cell("x = 1"),
        new_code_cell("x / 0"),
        new_code_cell("print('never reached')"),
    ])
    nbformat.write(good, folder / f"{GOOD}.ipynb")
    nbformat.write(bad, folder / f"{BAD}.ipynb")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Run `fogbook reproduce` once for the module; return (exit code, stdout, build, notebooks)."""
    root = tmp_path_factory.mktemp("repro")
    nbs, build = root / "nbs", root / "build"
    write_notebooks(nbs)
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        code = cli.main(["reproduce", "--notebooks", str(nbs), "--build", str(build), "--jobs", "2",
                         "--timeout", "60"])
    return code, buf.getvalue(), build, nbs


def test_exit_status_is_nonzero_when_a_notebook_fails(run):
    code, *_ = run
    assert code == 1


def test_progress_line_per_notebook(run):
    _, out, _, _ = run
    lines = out.splitlines()
    good = [ln for ln in lines if GOOD in ln and ln.startswith("[")]
    bad = [ln for ln in lines if BAD in ln and ln.startswith("[")]
    assert len(good) == 1 and good[0].rstrip().endswith("ok") and " s " in good[0]
    assert len(bad) == 1 and "FAILED" in bad[0]
    assert "cell 2: ZeroDivisionError: division by zero" in out  # the allowed error in cell 0 is skipped
    assert "2 notebook(s) in" in out and "1 ok, 1 failed" in out


def test_executed_notebooks_and_html_pages(run):
    _, _, build, _ = run
    good = nbformat.read(build / "notebooks" / f"{GOOD}.ipynb", as_version=4)
    assert good.cells[-1].outputs[0]["text"].strip() == "nbs"  # kernel cwd = notebook folder
    bad = nbformat.read(build / "notebooks" / f"{BAD}.ipynb", as_version=4)
    assert bad.cells[2].outputs[0]["output_type"] == "error"
    assert bad.cells[3].outputs == []  # execution stopped at the failing cell
    bad_page = (build / "html" / f"{BAD}.html").read_text(encoding="utf-8")
    assert "FAILED" in bad_page and "ZeroDivisionError" in bad_page
    assert "Two plus two is four." in (build / "html" / f"{GOOD}.html").read_text(encoding="utf-8")


def test_figures_extracted_as_png(run):
    _, _, build, _ = run
    pngs = sorted((build / "figures" / GOOD).glob("*.png"))
    assert [p.name for p in pngs] == ["02-1.png"]  # cell 2, first image
    assert pngs[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (build / "figures" / BAD).exists()


def test_index_lists_every_notebook_with_status_and_links(run):
    _, _, build, _ = run
    page = (build / "index.html").read_text(encoding="utf-8")
    assert f'<tr class="ok"><td>{GOOD}</td><td>ok</td>' in page
    assert f'<tr class="failed"><td>{BAD}</td><td>FAILED' in page
    assert f'href="html/{GOOD}.html"' in page and f'href="notebooks/{BAD}.ipynb"' in page
    assert "2 of 2 notebooks run, 1 failed" in page
    result = json.loads((build / "results" / f"{GOOD}.json").read_text())
    assert result["ok"] and result["figures"] == 1 and result["claims"] == 1 and result["seconds"] > 0


def test_claims_collected_and_printed(run, capsys):
    _, out, build, _ = run
    ledger = json.loads((build / "claims.json").read_text(encoding="utf-8"))
    assert len(ledger) == 1
    rec = ledger[0]
    assert rec["notebook"] == GOOD and rec["section"] == "0.1" and rec["verdict"] == "holds"
    assert rec["ours"] == 4 and rec["book_text"] == "stated without a number" and rec["source"] == "fogbook"
    assert "Two plus two is four." in (build / "claims.html").read_text(encoding="utf-8")
    assert "fogbook's own conclusions: 1 claim: 1 holds, 0 holds-under-metric, 0 does-not-hold, 0 undecided" in out
    assert "recheck: 1 of 1 verdicts reproduced from their stored records" in out
    assert cli.main(["claims", "--build", str(build)]) == 0
    printed = capsys.readouterr().out
    assert GOOD in printed and "§0.1" in printed and "holds" in printed


def test_only_selects_by_substring_and_keeps_other_results(run, tmp_path):
    _, _, build, nbs = run
    out_build = tmp_path / "b"
    import io

    report = R.reproduce(nbs, out_build, only=["good"], out=io.StringIO())
    assert report.ok and [r.name for r in report.results] == [GOOD]
    page = (out_build / "index.html").read_text(encoding="utf-8")
    assert f"<td>{BAD}</td><td>not run</td>" in page


def test_only_into_an_existing_build_keeps_the_others_results(run, tmp_path):
    """`python -m fogbook reproduce --only` run from an unrelated working directory refreshes one
    notebook and keeps the other's earlier row, claims and exit status."""
    import shutil

    _, _, build, nbs = run
    kept = tmp_path / "build"
    shutil.copytree(build, kept)
    before = json.loads((kept / "results" / f"{BAD}.json").read_text())
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "fogbook", "reproduce", "--notebooks", str(nbs), "--build", str(kept),
         "--only", "good", "--timeout", "60"],
        capture_output=True, text=True, timeout=120, cwd=elsewhere,
    )
    assert proc.returncode == 0, proc.stderr  # only the passing notebook ran
    assert "1 notebook(s) from" in proc.stdout and f"[1/1] {GOOD}" in proc.stdout
    page = (kept / "index.html").read_text(encoding="utf-8")
    assert f'<tr class="failed"><td>{BAD}</td><td>FAILED' in page  # earlier result still listed
    assert json.loads((kept / "results" / f"{BAD}.json").read_text()) == before
    assert [r["notebook"] for r in json.loads((kept / "claims.json").read_text())] == [GOOD]
    assert not any(elsewhere.iterdir())  # nothing written into the caller's working directory


def test_select_notebooks(tmp_path):
    paths = [tmp_path / "00-Getting-Started.ipynb", tmp_path / "02-Allan-Variance.ipynb"]
    assert R.select_notebooks(paths, None) == paths
    assert R.select_notebooks(paths, ["02"]) == paths[1:]
    assert R.select_notebooks(paths, ["allan", "00"]) == paths  # case-insensitive, notebook order
    with pytest.raises(R.UnknownNotebookError, match="no notebook matches 'Kalman'; available: 00-Getting"):
        R.select_notebooks(paths, ["Kalman"])
    with pytest.raises(R.UnknownNotebookError, match="non-empty"):
        R.select_notebooks(paths, [" "])


def test_unknown_only_name_exits_2(tmp_path, capsys):
    nbs = tmp_path / "nbs"
    write_notebooks(nbs)
    code = cli.main(["reproduce", "--notebooks", str(nbs), "--build", str(tmp_path / "b"),
                     "--only", "Kalman"])
    assert code == 2
    assert "no notebook matches 'Kalman'" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_missing_notebook_folder_exits_2(tmp_path, capsys):
    assert cli.main(["reproduce", "--notebooks", str(tmp_path / "none")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("args", [["--timeout", "0"], ["--jobs", "0"], ["--budget", "-1"]])
def test_bad_options_exit_2(tmp_path, args):
    assert cli.main(["reproduce", "--notebooks", str(tmp_path), *args]) == 2


def test_reproduce_rejects_bad_parameters(tmp_path):
    with pytest.raises(ValueError, match="timeout must be > 0"):
        R.reproduce(tmp_path, tmp_path / "b", timeout=0)
    with pytest.raises(ValueError, match="jobs must be >= 1"):
        R.reproduce(tmp_path, tmp_path / "b", jobs=0)


def test_claims_without_ledger_exits_1(tmp_path, capsys):
    assert cli.main(["claims", "--build", str(tmp_path)]) == 1
    assert "run 'fogbook reproduce' first" in capsys.readouterr().err


def test_python_dash_m_fogbook(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "fogbook", "claims", "--build", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "no ledger" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "fogbook", "--help"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0 and "reproduce" in proc.stdout


def test_empty_notebook_folder_exits_2(tmp_path, capsys):
    (tmp_path / "nbs").mkdir()
    assert cli.main(["reproduce", "--notebooks", str(tmp_path / "nbs"), "--build", str(tmp_path / "b")]) == 2
    assert "no notebooks" in capsys.readouterr().err


def test_cell_timeout_is_a_failure(tmp_path):
    import io

    nbs = tmp_path / "nbs"
    nbs.mkdir()
    nbformat.write(new_notebook(cells=[new_code_cell("import time\ntime.sleep(30)")]), nbs / "03-Slow.ipynb")
    report = R.reproduce(nbs, tmp_path / "b", timeout=1, out=io.StringIO())
    (result,) = report.results
    assert not report.ok and report.failed == ["03-Slow"]
    assert result.error.startswith("cell 0: CellTimeoutError: A cell timed out") and result.seconds < 20
    assert (tmp_path / "b" / "html" / "03-Slow.html").exists()


def test_default_folders_are_the_repository_ones():
    root = R.repo_root()
    assert (root / "fogbook" / "book" / "reproduce.py").exists()
    assert R.default_notebooks_dir() == root / "notebooks"


# ---------------------------------------------------------------- gallery
def test_gallery_has_chapters_thumbnails_and_figure_pages(run):
    _, _, build, _ = run
    index = (build / "index.html").read_text(encoding="utf-8")
    assert "<h2>Chapter 1 · FOG random error" in index          # 01-Good-Example is filed under chapter 1
    assert f'<a href="figures/{GOOD}/index.html"><img src="figures/{GOOD}/' in index
    figure_page = (build / "figures" / GOOD / "index.html").read_text(encoding="utf-8")
    pngs = sorted(p.name for p in (build / "figures" / GOOD).glob("*.png"))
    assert pngs and all(f'src="{p}"' in figure_page for p in pngs)
    assert 'href="../../index.html"' in figure_page               # back to the gallery
    assert "A passing notebook" in index                          # the notebook's own title


def test_gallery_pages_are_offline_and_linked(run):
    _, _, build, _ = run
    for page in ("index.html", "course.html", "glossary.html", f"figures/{GOOD}/index.html"):
        text = (build / page).read_text(encoding="utf-8")
        assert "http://" not in text and "https://" not in text, f"{page} reaches the network"
    course = (build / "course.html").read_text(encoding="utf-8")
    assert "<h1>Course plan" in course
    glossary = (build / "glossary.html").read_text(encoding="utf-8")
    assert "角随机游走" in glossary and 'href="html/02-Allan-Variance.html"' in glossary


def test_claims_page_keeps_book_verdicts_fogbook_conclusions_and_model_checks_apart_and_escapes():
    from fogbook.book.gallery import claim_anchor, claims_page

    records = [
        {"notebook": "02-A", "section": "1.2", "statement": "s <b>", "quantity": "q", "condition": "",
         "book_text": "0.5", "book_value": 0.5, "book_ref": "eq. 1-4", "ours_text": "0.51", "verdict": "holds",
         "criterion": "within 0.05 relative of 0.5", "why": "printed to 1 digit", "note": "x & y",
         "kind": "claim", "source": "book-text", "location": "§1.2.2, eq. 1-4"},
        {"notebook": "05-C", "section": "2.5", "statement": "ours", "quantity": "q", "book_text": "n/a",
         "ours_text": "1 ± 0.1", "verdict": "undecided", "kind": "claim", "source": "fogbook",
         "ensembles": {"": {"n": 40, "mean": 1.0, "se": 0.1, "seeds": list(range(40))}}},
        {"notebook": "01-B", "section": "1.1", "statement": "read back", "quantity": "q", "book_text": "model check",
         "ours_text": "1", "verdict": "holds", "kind": "model-check", "source": "fogbook"},
    ]
    page = claims_page(records)
    book, rest = page.split("fogbook's own conclusions · ")
    own, model = rest.split("Model checks · ")
    assert "s &lt;b&gt;" in book and "x &amp; y" in book and "(eq. 1-4)" in book and "§1.2.2, eq. 1-4" in book
    assert "why: printed to 1 digit" in book and "read back" in model and "n = 40, seeds 0–39" in own
    assert f'href="html/02-A.html#{claim_anchor("1.2", "s <b>")}"' in book
    assert "verdicts on the book: 1 claim: 1 holds, 0 holds-under-metric, 0 does-not-hold, 0 undecided" in page
    assert 'class="undecided"' in own