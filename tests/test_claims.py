"""fogbook.book.claims: fixed-format printing, verdict validation, ledger recording and tables."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from fogbook.book import claims as C
from fogbook.book.claims import Claim, format_value

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def _no_ledger(monkeypatch):
    """Tests start with the ledger switched off."""
    monkeypatch.delenv(C.CLAIMS_FILE_ENV, raising=False)
    monkeypatch.delenv(C.NOTEBOOK_ENV, raising=False)


def make(**kw):
    args = dict(section="2.4", statement="Angle error from ARW grows like sqrt(t).", source="fogbook",
                quantity="log-log slope of the angle spread", condition="white rate noise only",
                unit="")
    args.update(kw)
    return Claim(**args)


# ---------------------------------------------------------------- format_value
@pytest.mark.parametrize("value, digits, text", [
    (0.0049812, 3, "0.00498"),
    (123456.0, 3, "1.23e+05"),
    (np.float64(2.0 / 3.0), 2, "0.67"),
    (np.float32(0.25), 3, "0.25"),
    (-0.0, 3, "0"),
    (-1e-20, 3, "-1e-20"),
    (7, 3, "7"),
    (np.int64(-12), 1, "-12"),
    (True, 3, "yes"),
    (np.bool_(False), 3, "no"),
    ("exact", 3, "exact"),
    (None, 3, "n/a"),
    (float("nan"), 3, "nan"),
    (float("-inf"), 3, "-inf"),
    ([1.23456, 2], 2, "[1.2, 2]"),
    (np.array([[0.5, 1.0]]), 3, "[0.5, 1]"),
    (np.array(3.14159), 3, "3.14"),
])
def test_format_value(value, digits, text):
    assert format_value(value, digits) == text


def test_format_value_rounding_hides_last_digit_noise():
    # values that differ beyond the printed digits print identically (stable check cells)
    assert format_value(0.1 + 0.2) == format_value(0.3) == "0.3"
    assert format_value(1.0000000001e-3, 4) == format_value(0.9999999999e-3, 4) == "0.001"


def test_format_value_bad_input():
    with pytest.raises(TypeError, match="claim values"):
        format_value({"a": 1})
    with pytest.raises(ValueError, match="digits must be >= 1"):
        format_value(1.0, 0)
    with pytest.raises(TypeError, match="digits must be an integer"):
        format_value(1.0, 2.0)


# ---------------------------------------------------------------- criteria on exact values
W = "stated for the test"


@pytest.mark.parametrize("criterion, passing, failing", [
    (C.within(0.5, rel=0.02, why=W), 0.505, 0.52),
    (C.within(0.5, abs=0.01, why=W), [0.495, 0.505], [0.495, 0.52]),
    (C.at_most(1.0, why=W), 1.0, 1.0001),
    (C.at_least(2.0, why=W), [2.0, 3.0], [1.99, 3.0]),
    (C.below(0.0, why=W), -1e-12, 0.0),          # strict: a tie fails
    (C.above(0.0, why=W), 1e-12, 0.0),
    (C.between(1.0, 2.0, why=W), 1.5, 2.5),
    (C.ranking("a", "b", "c", why=W), {"a": 1.0, "b": 2.0, "c": 3.0}, {"a": 2.0, "b": 1.0, "c": 3.0}),
    (C.ranking("a", "b", why=W), {"a": 1.0, "b": 2.0}, {"a": 1.0, "b": 1.0}),     # a tie is not a ranking
    (C.ranking("a", "b", smaller_is_better=False, why=W), {"a": 3.0, "b": 1.0}, {"a": 1.0, "b": 3.0}),
    (C.equals("constant", why=W), "constant", "markov"),
    (C.equals([1, 1], why=W), (1, 1), (1, 2)),
    (C.predicate("is even", "v % 2 == 0", why=W), 4, 3),
    (C.predicate("all finite and small", "all(abs(x) < 1 for x in v)", why=W), [0.5, -0.5], [0.5, 2.0]),
])
def test_criterion_passes_and_fails(criterion, passing, failing):
    assert criterion.verdict(passing) == "holds"
    assert criterion.verdict(failing) == "does-not-hold"


@pytest.mark.parametrize("criterion, bad, error", [
    (C.within(0.5, rel=0.02), "half", TypeError),
    (C.within(0.5, rel=0.02), float("nan"), ValueError),
    (C.at_most(1.0), [1.0, np.inf], ValueError),
    (C.at_least(1.0), None, TypeError),
    (C.between(0.0, 1.0), "x", TypeError),
    (C.ranking("a", "b"), [1.0, 2.0], TypeError),
    (C.ranking("a", "b"), {"a": 1.0}, ValueError),
    (C.by_metric(x=C.at_most(1.0), y=C.at_most(1.0)), {"x": 0.5}, ValueError),
    (C.predicate("p", "v > 0"), C.Ensemble([1.0, 2.0], [0, 1]), TypeError),
])
def test_criterion_bad_input(criterion, bad, error):
    with pytest.raises(error):
        criterion.verdict(bad)


def test_criterion_construction_errors():
    with pytest.raises(ValueError, match="needs a tolerance"):
        C.within(1.0)
    with pytest.raises(ValueError, match="lo <= hi"):
        C.between(2.0, 1.0)
    with pytest.raises(ValueError, match="two or more names"):
        C.ranking("a")
    with pytest.raises(TypeError, match="expression must be a string"):
        C.predicate("x", lambda v: True)
    with pytest.raises(ValueError, match="must use its argument v"):
        C.predicate("ignores its argument", "3 > 2")
    with pytest.raises(ValueError, match="not valid Python"):
        C.predicate("x", "v >")
    with pytest.raises(ValueError, match="description must not be empty"):
        C.predicate(" ", "v")
    with pytest.raises(ValueError, match="two or more metric"):
        C.by_metric(x=C.at_most(1.0))
    with pytest.raises(ValueError, match="finite"):
        C.at_most(np.nan)
    with pytest.raises(TypeError, match="compare real numbers with within"):
        C.equals(0.5)
    with pytest.raises(TypeError, match="why must be a string"):
        C.at_most(1.0, why=3)


def test_predicate_sees_no_builtins_beyond_the_listed_ones():
    with pytest.raises(NameError):
        C.predicate("sneaky", "__import__('os') and v").verdict(1)


def test_by_metric_verdicts():
    both = C.by_metric(coning=C.at_most(1.0, why=W), attitude=C.at_most(1.0, why=W))
    assert both.verdict({"coning": 0.5, "attitude": 0.5}) == "holds"
    j = both.judge({"coning": 0.5, "attitude": 5.0})
    assert (j.verdict, j.detail) == ("holds-under-metric", "holds under the coning metric")
    assert both.verdict({"coning": 5.0, "attitude": 5.0}) == "does-not-hold"
    assert both.why == f"coning: {W}; attitude: {W}"


def test_criterion_describes_itself():
    assert str(C.within(0.5, rel=0.02)) == "within 0.02 relative of 0.5"
    assert str(C.between(1, 2)) == "between 1 and 2"
    assert str(C.ranking("a", "b")) == "ranks a > b (smallest first)"
    assert str(C.below(0)) == "below 0" and str(C.equals("x")) == "equals 'x'"


# ---------------------------------------------------------------- ensembles
def ens(values, start=0):
    return C.Ensemble(values, tuple(range(start, start + len(values))))


def test_ensemble_statistics_against_scipy():
    """Mean, standard error and the 95 % Student-t interval against scipy.stats (independent)."""
    from scipy import stats

    vals = np.random.default_rng(5).normal(2.0, 0.3, 25)
    e = ens(vals)
    assert e.n == 25 and e.mean == pytest.approx(vals.mean(), abs=1e-15)
    assert e.se == pytest.approx(stats.sem(vals), rel=1e-12)
    lo, hi = stats.t.interval(0.95, 24, loc=vals.mean(), scale=stats.sem(vals))
    assert e.interval == pytest.approx((lo, hi), rel=1e-12)


def test_ensemble_verdicts_from_the_interval():
    """Inside: holds; outside: does-not-hold; straddling: undecided, with the runs that would decide it."""
    e = ens([0.9, 1.0, 1.1, 1.0, 0.95, 1.05])          # mean 1, interval about +-0.08
    assert C.within(1.0, abs=0.2).verdict(e) == "holds"
    assert C.at_most(0.5).verdict(e) == "does-not-hold"
    j = C.at_most(1.05).judge(e)
    assert j.verdict == "undecided" and "straddles 1.05" in j.detail
    # half-width h at n runs shrinks as 1/sqrt(n): it clears the boundary at distance d after n (h/d)^2 runs
    h, d = e.half_width, 0.05
    assert j.runs_to_decide == int(np.ceil(6 * (h / d) ** 2))


def test_a_tie_is_never_a_pass():
    zero = ens([0.0, 0.0, 0.0])
    for crit in (C.at_most(0.0), C.at_least(0.0), C.below(0.0), C.above(0.0)):
        j = crit.judge(zero)
        assert j.verdict == "undecided" and j.runs_to_decide is None and "tie" in j.detail


def test_paired_comparison_is_far_sharper_than_separate_intervals():
    """Two methods sharing each run's noise: separately their intervals overlap, paired the difference is clear."""
    rng = np.random.default_rng(1)
    common = rng.normal(0.0, 1.0, 30)
    a, b = ens(common + 1.00), ens(common + 1.05 + rng.normal(0, 0.01, 30))
    assert a.interval[1] > b.interval[0]                      # overlapping separately
    diff = C.Ensemble.paired(a, b)
    assert diff.values == pytest.approx(tuple(np.subtract(a.values, b.values)))
    assert C.below(0.0).verdict(diff) == "holds"
    assert C.ranking("a", "b").verdict({"a": a, "b": b}) == "holds"
    assert C.ranking("b", "a").verdict({"a": a, "b": b}) == "does-not-hold"
    with pytest.raises(ValueError, match="same seeds"):
        C.Ensemble.paired(a, ens(list(b.values), start=1))


def test_by_metric_with_an_undecided_metric_is_undecided():
    crit = C.by_metric(x=C.at_most(2.0), y=C.at_most(1.02))
    j = crit.judge({"x": ens([1.0, 1.1, 0.9]), "y": ens([1.0, 1.1, 0.9])})
    assert j.verdict == "undecided" and j.detail.startswith("y: ")


@pytest.mark.parametrize("values, seeds, error, match", [
    ([1.0], [0], ValueError, "two or more runs"),
    ([1.0, np.nan], [0, 1], ValueError, "finite"),
    ([1.0, 2.0], [0], ValueError, "one seed per value"),
    ([1.0, 2.0], [3, 3], ValueError, "distinct"),
    ([[1.0, 2.0]], [0], ValueError, "1-D"),
    (["a", "b"], [0, 1], ValueError, "could not convert|numbers"),
])
def test_ensemble_bad_input(values, seeds, error, match):
    with pytest.raises((error, TypeError), match=match):
        C.Ensemble(values, seeds)


def test_seed_set_moves_with_the_seed_base(monkeypatch):
    assert C.seed_set(3) == (0, 1, 2) and C.seed_set(2, start=10) == (10, 11)
    monkeypatch.setenv(C.SEED_BASE_ENV, "1000")
    assert C.seed_set(3) == (1000, 1001, 1002)
    monkeypatch.setenv(C.SEED_BASE_ENV, "-1")
    with pytest.raises(ValueError, match="FOGBOOK_SEED_BASE"):
        C.seed_set(3)


# ---------------------------------------------------------------- stored form and re-check
SPEC_CASES = [
    (C.within(0.5, rel=0.02, why=W), 0.505),
    (C.within([0.5, 1.5], abs=0.1, why=W), np.array([0.45, 1.52])),
    (C.at_most(1.0, why=W), ens([0.5, 0.7, 0.6])),
    (C.at_least(2.0, why=W), 1.0),
    (C.below(0.0, why=W), ens([-0.1, 0.05, -0.02])),
    (C.above(0.0, why=W), 1e-9),
    (C.between(1.0, 2.0, why=W), [1.2, 1.9]),
    (C.ranking("a", "b", why=W), {"a": ens([1.0, 1.1, 1.2]), "b": ens([1.5, 1.7, 1.6])}),
    (C.equals("constant", why=W), "constant"),
    (C.predicate("model and order", "v[0] == 'arma' and v[1] <= 4", why=W), ("arma", 3)),
    (C.by_metric(x=C.at_most(1.0, why=W), y=C.within(2.0, rel=0.1, why=W), why="w"), {"x": 0.5, "y": 2.5}),
]


@pytest.mark.parametrize("crit, value", SPEC_CASES, ids=[c.spec["type"] for c, _ in SPEC_CASES])
def test_criterion_rebuilt_from_its_spec_judges_the_stored_value_alike(crit, value):
    stored = json.loads(json.dumps(C.encode_value(value)))            # what the ledger file holds
    again = C.criterion_from_spec(json.loads(json.dumps(crit.spec)))
    assert again.judge(C.decode_value(stored)) == crit.judge(value)
    assert str(again) == str(crit) and again.why == crit.why


def test_criterion_from_spec_rejects_unknown_records():
    with pytest.raises(ValueError, match="not a criterion record"):
        C.criterion_from_spec({"type": "lambda"})


def test_recheck_reproduces_every_verdict_and_finds_tampering(tmp_path, monkeypatch):
    ledger = tmp_path / "c.jsonl"
    monkeypatch.setenv(C.CLAIMS_FILE_ENV, str(ledger))
    for i, (crit, value) in enumerate(SPEC_CASES):
        make(statement=f"claim {i}").evaluate(value if not isinstance(value, dict) else "labelled", crit,
                                              measured=value)
    recs = C.load_records(ledger)
    assert len(recs) == len(SPEC_CASES) and C.recheck(recs) == []
    assert {r["verdict"] for r in recs} >= {"holds", "does-not-hold", "undecided", "holds-under-metric"}
    flipped = [dict(r) for r in recs]
    flipped[0]["verdict"] = "does-not-hold"
    flipped[2]["measured"] = C.encode_value(ens([5.0, 5.1, 5.2]))
    del flipped[3]["criterion_spec"]
    flipped[4]["source"] = None
    problems = C.recheck(flipped)
    assert len(problems) == 4
    assert "stored verdict 'does-not-hold', recomputed 'holds'" in problems[0]
    assert "recomputed 'does-not-hold'" in problems[1] and "no criterion" in problems[2] and "source" in problems[3]


# ---------------------------------------------------------------- verdicts follow the numbers
@pytest.mark.parametrize("criterion, just_inside, just_outside", [
    (C.within(84.4, rel=0.01, why=W), 84.4 * 1.0099, 84.4 * 1.0101),
    (C.at_most(0.05, why=W), 0.0499, 0.0501),
    (C.at_least(0.9, why=W), 0.9001, 0.8999),
])
def test_claim_verdict_flips_when_the_number_crosses_the_criterion(criterion, just_inside, just_outside):
    """A perturbed value on either side of the criterion's edge changes the recorded verdict."""
    assert make().evaluate(just_inside, criterion).verdict == "holds"
    assert make().evaluate(just_outside, criterion).verdict == "does-not-hold"


def test_ranking_claim_flips_when_two_scores_swap():
    labels = "coning < sculling < attitude"
    ok = make().evaluate(labels, C.ranking("a", "b", "c", why=W), measured={"a": 1.0, "b": 2.0, "c": 3.0})
    swapped = make().evaluate(labels, C.ranking("a", "b", "c", why=W), measured={"a": 2.0, "b": 1.0, "c": 3.0})
    assert (ok.verdict, swapped.verdict) == ("holds", "does-not-hold")
    assert ok.ours == labels


# ---------------------------------------------------------------- Claim
def test_str_before_and_after_evaluation_is_exact():
    c = make(unit="")
    assert str(c) == (
        "claim §2.4 [not evaluated] (fogbook): Angle error from ARW grows like sqrt(t).\n"
        "  quantity : log-log slope of the angle spread\n"
        "  condition: white rate noise only\n"
        "  book     : stated without a number\n"
        "  ours     : n/a"
    )
    assert c.evaluate(0.50312, C.within(0.5, rel=0.02, why="slope of a closed form: 2 % covers its fit")) is c
    lines = str(c).splitlines()
    assert lines[0] == "claim §2.4 [holds] (fogbook): Angle error from ARW grows like sqrt(t)."
    assert lines[-3:] == ["  ours     : 0.503", "  criterion: within 0.02 relative of 0.5",
                          "  why      : slope of a closed form: 2 % covers its fit"]
    assert c.evaluated and c.verdict == "holds" and c.ours == 0.50312


def test_str_of_a_book_claim_with_a_listed_value_an_ensemble_and_an_undecided_note():
    c = make(section="§4.9", source="book-text", location="preface ¶7 (chapter 4)", book_value=3,
             book_ref="preface ¶7 (chapter 4)", digits=2, condition="")
    c.evaluate(ens([2.9, 3.0, 3.1]), C.within(3.0, abs=0.05, why="the book prints one digit"), note="rate-2")
    lines = str(c).splitlines()
    assert lines[0].startswith("claim §4.9 [undecided] (book-text: preface ¶7 (chapter 4)):")
    assert "  condition:" not in str(c)
    assert lines[2] == "  book     : 3 (preface ¶7 (chapter 4))"
    assert lines[3] == "  ours     : 3 ± 0.058"
    assert lines[4] == "  runs     : n = 3, seeds 0-2 (mean ± standard error; 95% t-interval judged)"
    assert lines[-1].startswith("  note     : undecided: 95% interval [") and lines[-1].endswith("; rate-2")


def test_sources_locations_readings_and_model_checks():
    with pytest.raises(ValueError, match="source must be one of"):
        make(source="the book")
    with pytest.raises(ValueError, match="location must not be empty"):
        make(source="book-text")
    with pytest.raises(ValueError, match="reading must not be empty"):
        make(source="book-heading", location='§2.5.4 "heading"')
    h = make(source="book-heading", location='§2.5.4 "静态误差"', reading="we read: errors stay bounded")
    assert h.group == "book" and "  reading  : we read: errors stay bounded" in str(h)
    assert make().group == "fogbook"
    m = make(kind="model-check").evaluate(1.0, C.at_most(2.0, why=W))
    assert m.group == "model-check" and str(m).startswith("model check §2.4 [holds] (fogbook)")
    assert "  book     : model check (no book value)" in str(m)
    with pytest.raises(ValueError, match="its source is 'fogbook'"):
        make(kind="model-check", source="book-text", location="§1.2")
    with pytest.raises(ValueError, match="kind must be one of"):
        make(kind="book")


def test_book_value_must_be_listed_as_printed_in_the_book():
    ok = make(source="book-text", location="§1.1.1", book_value=-20, book_ref="§1.1.1 item 4 (Y-waveguide noise)")
    assert ok.book_value == -20
    with pytest.raises(ValueError, match="not a number printed in the book"):
        make(source="book-text", location="§1.2.2", book_value=0.6643, book_ref="eq. 1-6 as printed")
    with pytest.raises(ValueError, match="not a number printed in the book"):
        make(source="book-text", location="§1.1.1", book_value=-21, book_ref="§1.1.1 item 4 (Y-waveguide noise)")
    with pytest.raises(ValueError, match="model-check claim has no book_value"):
        make(kind="model-check", book_value=3, book_ref="preface ¶7 (chapter 4)")


def test_every_listed_book_value_is_printed_at_its_place_in_the_book():
    """Each row of book_values.csv: a location naming a section or the preface, and the value printed in
    the book's text we have (../shared/book), so the list cannot hold a number of fogbook's."""
    rows = C.book_values()
    assert rows, "book_values.csv is empty"
    book = ROOT.parent / "shared" / "book" / "toc-and-chapter1.txt"
    text = book.read_text(encoding="utf-8") if book.exists() else None
    for row in rows:
        assert row["location"].startswith(("§", "preface", "eq.", "Table", "Fig.")), row
        if text is not None:
            value = row["value"].strip()
            assert re.search(rf"(?<![\d.]){re.escape(value)}(?![\d.])", text), f"{value} is not printed in the book"


def test_str_is_identical_for_values_equal_at_printed_precision():
    a = make(digits=3).evaluate(0.50312001, C.within(0.5, rel=0.02, why=W))
    b = make(digits=3).evaluate(0.50311999, C.within(0.5, rel=0.02, why=W))
    assert str(a) == str(b)


def test_dict_value_prints_as_pairs():
    c = make().evaluate({"coning": 1.0, "attitude": 0.25},
                        C.by_metric(coning=C.at_most(2.0, why=W), attitude=C.at_most(2.0, why=W)))
    assert c.ours == "coning 1, attitude 0.25" and c.verdict == "holds"


@pytest.mark.parametrize("verdict", C.VERDICTS + ("true",))
def test_literal_verdict_is_rejected(verdict):
    with pytest.raises(TypeError, match="verdicts are computed"):
        make().evaluate(1.0, verdict)


def test_non_criterion_is_type_error():
    with pytest.raises(TypeError, match="criterion must be a Criterion"):
        make().evaluate(1.0, True)


def test_a_criterion_without_its_reason_is_refused():
    with pytest.raises(ValueError, match="needs why="):
        make().evaluate(1.0, C.at_most(2.0))
    with pytest.raises(ValueError, match="needs why="):
        make().evaluate({"a": 1.0, "b": 1.0}, C.by_metric(a=C.at_most(2.0, why=W), b=C.at_most(2.0)))


def test_ours_must_be_given_and_printable():
    with pytest.raises(ValueError, match="ours must be the computed value"):
        make().evaluate(None, C.at_most(1.0, why=W))
    with pytest.raises(TypeError, match="ours must be"):
        make().evaluate(object(), C.equals("x", why=W))


def test_note_must_be_text():
    with pytest.raises(TypeError, match="note must be a string"):
        make().evaluate(1.0, C.at_most(2.0, why=W), note=3)


@pytest.mark.parametrize("field", ["section", "statement", "quantity"])
def test_required_text_fields(field):
    with pytest.raises(ValueError, match=f"{field} must not be empty"):
        make(**{field: "  "})
    with pytest.raises(TypeError, match=f"{field} must be a string"):
        make(**{field: 4.9})


def test_bad_book_value_and_digits():
    with pytest.raises(TypeError, match="book_value must be"):
        make(book_value={"x": 1})
    with pytest.raises(ValueError, match="digits must be >= 1"):
        make(digits=0)


# ---------------------------------------------------------------- recording
def test_nothing_written_without_env(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make().evaluate(0.5, C.at_most(1.0, why=W))
    assert list(tmp_path.iterdir()) == []


def test_evaluation_appends_json_lines_with_everything_the_recheck_needs(tmp_path, monkeypatch):
    ledger = tmp_path / "sub" / "claims.jsonl"
    monkeypatch.setenv(C.CLAIMS_FILE_ENV, str(ledger))
    monkeypatch.setenv(C.NOTEBOOK_ENV, "05-Angle-Random-Walk")
    make().evaluate(np.float64(0.4987), C.within(0.5, rel=0.01, why=W))
    make(statement="Second claim.", unit="deg/h").evaluate(ens([1.0, 1.2, 1.1], start=7),
                                                          C.at_most(2.0, why=W), note="three runs")
    lines = ledger.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 2
    first, second = (json.loads(line) for line in lines)
    assert first["notebook"] == "05-Angle-Random-Walk" and first["source"] == "fogbook"
    assert first["section"] == "2.4" and first["verdict"] == "holds" and first["group"] == "fogbook"
    assert first["ours"] == 0.4987 and first["ours_text"] == "0.499" and first["measured"] == 0.4987
    assert first["criterion_spec"] == {"type": "within", "target": 0.5, "rel": 0.01, "abs": 0.0, "why": W}
    assert second["ours_text"] == "1.1 ± 0.058 deg/h" and second["note"] == "three runs"
    summary = second["ensembles"][""]
    assert summary["n"] == 3 and summary["seeds"] == [7, 8, 9] and summary["mean"] == pytest.approx(1.1)
    assert C.recheck([first, second]) == []


def test_notebook_is_null_without_notebook_env(tmp_path, monkeypatch):
    ledger = tmp_path / "c.jsonl"
    monkeypatch.setenv(C.CLAIMS_FILE_ENV, str(ledger))
    make().evaluate(0.5, C.at_most(1.0, why=W))
    rec = json.loads(ledger.read_text())
    assert rec["notebook"] is None and rec["criterion"] == "at most 1"


def test_failed_evaluation_writes_nothing(tmp_path, monkeypatch):
    ledger = tmp_path / "c.jsonl"
    monkeypatch.setenv(C.CLAIMS_FILE_ENV, str(ledger))
    with pytest.raises(TypeError):
        make().evaluate(0.5, "holds")
    with pytest.raises(ValueError):
        make().evaluate(np.nan, C.at_most(1.0, why=W))
    assert not ledger.exists()


# ---------------------------------------------------------------- ledger files and tables
def records():
    return [
        {"notebook": "a", "section": "1.1", "statement": "s1", "book_text": "1", "ours_text": "1.1",
         "verdict": "holds", "source": "book-text", "kind": "claim"},
        {"notebook": "a", "section": "1.2", "statement": "s2 <b>", "book_text": "n/a", "ours_text": "2",
         "verdict": "does-not-hold", "note": "x & y", "source": "fogbook", "kind": "model-check"},
        {"notebook": "a", "section": "1.1", "statement": "s1", "book_text": "1", "ours_text": "1.0",
         "verdict": "holds-under-metric", "source": "book-text", "kind": "claim"},
    ]


def test_latest_records_keeps_last_evaluation_in_first_position():
    out = C.latest_records(records())
    assert [r["statement"] for r in out] == ["s1", "s2 <b>"]
    assert out[0]["verdict"] == "holds-under-metric"


def test_load_records_reads_json_lines_and_json_list(tmp_path):
    jl = tmp_path / "a.jsonl"
    jl.write_text("\n".join(json.dumps(r) for r in records()) + "\n\n")
    js = tmp_path / "a.json"
    js.write_text(json.dumps(records()))
    assert C.load_records(jl) == C.load_records(js) == records()
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(ValueError, match="not a claims ledger"):
        C.load_records(bad)


def test_format_table_rows_and_tally_by_group():
    text = C.format_table(C.latest_records(records()))
    lines = text.splitlines()
    assert lines[0].split() == ["notebook", "§", "claim", "source", "book", "ours", "verdict"]
    assert lines[2].split() == ["a", "§1.1", "s1", "book-text", "1", "1.0", "holds-under-metric"]
    assert lines[-3:] == [
        "verdicts on the book: 1 claim: 0 holds, 1 holds-under-metric, 0 does-not-hold, 0 undecided",
        "fogbook's own conclusions: 0 claims: 0 holds, 0 holds-under-metric, 0 does-not-hold, 0 undecided",
        "model checks: 1 claim: 0 holds, 0 holds-under-metric, 1 does-not-hold, 0 undecided"]
    assert C.format_table([]) == "no claims recorded"


def test_group_of_keeps_book_verdicts_apart():
    assert [C.group_of(r) for r in records()] == ["book", "model-check", "book"]
    assert C.group_of({"source": "book-heading", "kind": "claim"}) == "book"
    assert C.group_of({"source": "fogbook", "kind": "claim"}) == "fogbook"


def test_format_table_shortens_long_statements():
    rec = dict(records()[0], statement="x" * 100)
    row = C.format_table([rec], max_statement=20).splitlines()[2]
    assert "x" * 17 + "..." in row and "x" * 18 not in row


def test_agrees():
    assert C.agrees(1.01, 1.0, rtol=0.02)
    assert not C.agrees(1.03, 1.0, rtol=0.02)
    assert C.agrees([0.0, 1e-13], [0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="rtol and atol"):
        C.agrees(1.0, 1.0, rtol=-1.0)
    with pytest.raises(ValueError, match="finite"):
        C.agrees(np.nan, 1.0, rtol=0.1)
