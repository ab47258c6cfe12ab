"""The course plan ``notebooks/COURSE.md`` against the notebooks' own opening cells.

Each notebook states its length ("**Time.** Two 90-minute sessions …") and what it builds on
("**Prerequisites.** … notebook 06 …"). The plan's table has one row per lesson with its length in
sessions; these tests check that a notebook's rows add up to its stated time, that each week holds its two
sessions, that every chapter notebook is in the plan, and that every lesson comes after the notebooks its
Prerequisites line names (a prerequisite named "for §x.y" only before the lesson that teaches §x.y); that the
weeks the plan's heading names hold exactly the sessions the notebooks state; and that the grading paragraph's
counts of autograded and written points are those of the exercise notebooks (fogbook.book.exercises).
"""
from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PLAN = NOTEBOOKS / "COURSE.md"
SESSIONS_PER_WEEK = 2.0
_WORDS = {"one": 1.0, "two": 2.0, "three": 3.0, "four": 4.0}


def _key(name: str) -> str:
    """'06b-INS-Error-Model-and-GNSS.ipynb' -> '06b'; 'Appendix-B-Your-Own-Gyro-Data.ipynb' -> 'Appendix-B'."""
    parts = name.split("-")
    return "-".join(parts[:2]) if parts[0] == "Appendix" else parts[0]


def _opening(path: Path) -> str:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return "".join(nb["cells"][0]["source"])


def _paragraph(text: str, label: str) -> str:
    for para in text.split("\n\n"):
        if re.match(rf"\**{label}", para.strip()):
            return para.replace("\n", " ")
    raise AssertionError(f"no {label} paragraph")


def stated_sessions(text: str) -> float:
    """The length a notebook's Time line states, in 90-minute sessions."""
    para = _paragraph(text, "Time")
    m = re.search(r"(\d+(?:\.\d+)?|one|two|three|four)\s*(?:×\s*)?(?:90-minute sessions?|sessions? of 90)",
                  para, re.IGNORECASE)
    assert m, para
    word = m.group(1).lower()
    return _WORDS[word] if word in _WORDS else float(word)


def _numbers(spec: str) -> list[str]:
    """'01–02' -> ['01', '02']; '06 and 06b' -> ['06', '06b']; '00 / 06' -> ['00', '06']."""
    out: list[str] = []
    for a, b in re.findall(r"(\d\d[a-z]?)(?:\s*[–-]\s*(\d\d))?", spec):
        out.append(a)
        if b:
            out += [f"{i:02d}" for i in range(int(a[:2]) + 1, int(b) + 1)]
    return out


def prerequisites(text: str) -> tuple[set[str], dict[str, set[str]]]:
    """The notebooks a Prerequisites line names: (for the whole notebook, {book section: for that section})."""
    para = _paragraph(text, "Prerequisites")
    whole: set[str] = set()
    scoped: dict[str, set[str]] = defaultdict(set)
    # a sentence pointing ahead ("notebook 02 teaches it") names no prerequisite
    para = " ".join(s for s in re.split(r"(?<=\.)\s+", para) if "teaches" not in s)
    for clause in re.split(r";", para):
        names = set()
        for m in re.finditer(r"(?:[Nn]otebooks?)\s+((?:\d\d[a-z]?(?:\s*(?:[–\-,/]|and)\s*)?)+)", clause):
            names |= set(_numbers(m.group(1)))
        sec = re.match(r"\s*for §(\d+(?:\.\d+)*)", clause)
        (scoped[sec.group(1)] if sec else whole).update(names)
    return whole, dict(scoped)


def plan_weeks() -> int:
    """The number of weeks the plan's heading names ("## The 15 weeks")."""
    m = re.search(r"^## The (\d+) weeks", PLAN.read_text(encoding="utf-8"), re.MULTILINE)
    assert m, "COURSE.md has no '## The N weeks' heading"
    return int(m.group(1))


def plan_rows() -> list[dict]:
    """The lesson rows of the plan's table, in order."""
    text = PLAN.read_text(encoding="utf-8")
    body = text[text.index(f"## The {plan_weeks()} weeks"):]
    rows = []
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or not cells[0].isdigit():
            continue
        link = re.search(r"\(([^)]+\.ipynb)\)", cells[1])
        assert link, line
        rows.append({"week": int(cells[0]), "nb": _key(link.group(1)), "file": link.group(1),
                     "sessions": float(cells[2]), "sections": cells[3]})
    return rows


def _chapter_notebooks() -> dict[str, Path]:
    return {_key(p.name): p for p in sorted(NOTEBOOKS.glob("[0-9][0-9]*.ipynb"))}


def _plan_notebooks() -> dict[str, Path]:
    """The notebooks a plan row may teach: the chapter notebooks and the appendices (each states its time)."""
    return {**_chapter_notebooks(), **{_key(p.name): p for p in sorted(NOTEBOOKS.glob("Appendix-*.ipynb"))}}


def test_prerequisite_parser():
    w, s = prerequisites("**Prerequisites.** Allan variance (notebooks 01–02), AR models (notebooks 03–04); "
                         "for §1.5.3, navigation (notebooks 06 and 06b; the Schuler period); notebook 00 / 06. "
                         "Only a picture here; notebook 12 teaches it.")
    assert w == {"00", "01", "02", "03", "04", "06"} and s == {"1.5.3": {"06", "06b"}}
    assert stated_sessions("**Time.** 2 × 90-minute sessions: …") == 2.0
    assert stated_sessions("**Time** — about 1.5 sessions of 90 minutes.") == 1.5
    assert stated_sessions("**Time** — one session of 90 minutes.") == 1.0


def test_plan_links_existing_notebooks_and_holds_every_chapter_notebook():
    rows = plan_rows()
    for r in rows:
        assert (NOTEBOOKS / r["file"]).is_file(), r["file"]
    missing = set(_chapter_notebooks()) - {r["nb"] for r in rows}
    assert not missing, f"chapter notebooks missing from COURSE.md: {sorted(missing)}"


def test_each_week_holds_two_sessions_and_weeks_are_in_order():
    rows = plan_rows()
    weeks = [r["week"] for r in rows]
    assert weeks == sorted(weeks) and set(weeks) == set(range(1, plan_weeks() + 1))
    per_week: dict[int, float] = defaultdict(float)
    for r in rows:
        per_week[r["week"]] += r["sessions"]
    wrong = {w: s for w, s in per_week.items() if abs(s - SESSIONS_PER_WEEK) > 1e-9}
    assert not wrong, f"weeks not holding {SESSIONS_PER_WEEK:g} sessions: {wrong}"


def test_each_notebooks_lessons_add_up_to_its_stated_time():
    given: dict[str, float] = defaultdict(float)
    for r in plan_rows():
        given[r["nb"]] += r["sessions"]
    notebooks = _plan_notebooks()
    wrong = {nb: (s, stated_sessions(_opening(notebooks[nb]))) for nb, s in given.items()
             if abs(s - stated_sessions(_opening(notebooks[nb]))) > 1e-9}
    assert not wrong, f"notebook: (sessions in COURSE.md, stated in the notebook): {wrong}"


def test_the_weeks_add_up_to_the_notebooks_stated_times():
    """The plan's weeks hold, two sessions each, exactly the sessions its notebooks state (every chapter
    notebook and the appendices it schedules), and the sentence giving that total says so."""
    notebooks = _plan_notebooks()
    scheduled = {r["nb"] for r in plan_rows()}
    stated = sum(stated_sessions(_opening(notebooks[nb])) for nb in scheduled)
    assert stated == pytest.approx(SESSIONS_PER_WEEK * plan_weeks(), abs=1e-9)
    chapters = sum(stated_sessions(_opening(p)) for p in _chapter_notebooks().values())
    text = " ".join(PLAN.read_text(encoding="utf-8").split())
    m = re.search(r"holds exactly the (\d+) sessions the notebooks state \((\d+) for the chapter notebooks", text)
    assert m, "COURSE.md's sentence 'holds exactly the N sessions the notebooks state (M for the chapter notebooks'"
    assert (int(m.group(1)), int(m.group(2))) == (round(stated), round(chapters))
    assert re.search(rf"A one-semester course \({plan_weeks()} weeks, two 90-minute sessions a week\)", text)


def test_grading_paragraph_counts_the_points_of_the_exercise_notebooks():
    """'N of the M points are autograded (one per answer, A answers) and W are written (two per written answer
    or derivation, C cells), so ... about X of the 30 % comes from the hidden tests and Y % from hand marking':
    recounted here. The autograded points are those of each exercise's check cell (one per entry of
    EXERCISES, found by its check("<id>", <answer>) call); the written ones those of the graded markdown cells."""
    from fogbook.book import coursedir
    from fogbook.book import exercises as ex

    auto = written = n_written = 0
    checked = []
    for sheet in ex.SHEETS.values():
        nb = json.loads((NOTEBOOKS / "exercises" / f"{sheet.notebook}.ipynb").read_text(encoding="utf-8"))
        for cell in nb["cells"]:
            meta = cell["metadata"].get("nbgrader", {})
            if not meta.get("grade"):
                continue
            if cell["cell_type"] == "markdown":
                written += meta["points"]
                n_written += 1
                assert meta["points"] == 2, meta["grade_id"]
                continue
            calls = coursedir.CHECK_CALL.findall("".join(cell["source"]))
            assert len(calls) == 1, (sheet.id, meta["grade_id"])
            checked.append(calls[0][0])
            auto += meta["points"]
    assert sorted(checked) == sorted(ex.EXERCISES)                   # one autograded cell per exercise
    text = " ".join(PLAN.read_text(encoding="utf-8").split())
    m = re.search(r"(\d+) of the (\d+) points are autograded \(one per answer, (\d+) answers\) and (\d+) are "
                  r"written \(two per written answer or derivation, (\d+) cells\), so with these points about "
                  r"(\d+) of the 30 % comes from the hidden tests and (\d+) % from hand marking", text)
    assert m, "COURSE.md's grading paragraph"
    share = 30 * auto / (auto + written)
    assert tuple(int(g) for g in m.groups()) == (auto, auto + written, len(ex.EXERCISES), written, n_written,
                                                 round(share), round(30 - share))


def test_every_lesson_comes_after_its_prerequisites():
    rows = plan_rows()
    notebooks = _plan_notebooks()
    first = {}
    last = {}
    for i, r in enumerate(rows):
        first.setdefault(r["nb"], i)
        last[r["nb"]] = i
    problems = []
    for i, r in enumerate(rows):
        whole, scoped = prerequisites(_opening(notebooks[r["nb"]]))
        for p in whole - {r["nb"]}:
            if p not in first or first[p] >= first[r["nb"]]:
                problems.append(f"{r['nb']} (week {r['week']}) needs {p}, which comes later or not at all")
        for sec, names in scoped.items():
            if sec.split(".")[:2] != r["sections"].split("–")[0].split(".")[:2]:
                continue
            for p in names - {r["nb"]}:
                if p not in last or last[p] >= i:
                    problems.append(f"{r['nb']} §{sec} (week {r['week']}) needs all of {p} before it")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("section", ["6.1"])
def test_outlier_exercise_sits_with_notebook_10(section):
    rows = [r for r in plan_rows() if r["nb"] == "10" and r["sections"].startswith(section)]
    assert rows, "notebook 10's §6.1 lesson"
    line = next(l for l in PLAN.read_text(encoding="utf-8").splitlines()
                if "10-Fault-Prediction" in l and f"| {section}" in l)
    assert "6.4" in line.split("|")[-2]
