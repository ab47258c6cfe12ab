"""Exercise checkers (fogbook.book.exercises) and the exercise notebooks they serve.

Each checker is tried with the right answer (in SI and in a datasheet unit), a wrong one, a
number that is right only in another unit, and a unit of the wrong quantity. The expected values
are computed by the library; the independent references here are closed forms written out in
the test (Sagnac 2πLD/(λc), σ = N/√τ, 0.664 B, σ_w/√(1−φ²), 2/3, ε/(Ω cos L), ∇/g); the other
answer keys are worked out by hand in test_exercise_keys.py.

Then each case of the reading and judging rules (fogbook.book.answers) one by one: right, sign only,
modulo 360°, the unit spellings the project prints, fractions, array shapes, None; that the hidden
test of a graded course (fogbook.book.coursedir) agrees with the open checker and trusts nothing a
notebook can rebind; and that every answer cell runs with a number, a unit string and an array.
"""
import json
import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from fogbook import earth, units
from fogbook.book import answers, coursedir
from fogbook.book import exercises as ex

ROOT = Path(__file__).resolve().parent.parent
EXERCISE_NOTEBOOKS = sorted((ROOT / "notebooks" / "exercises").glob("*.ipynb"))
IDS = sorted(ex.EXERCISES)


def closed_forms():
    lat45 = units.to_si(45.0, "deg")
    lat = units.to_si(34.246, "deg")
    return {
        "ch1.sagnac-scale-factor": 2 * math.pi * 1000.0 * 0.08 / (1550e-9 * 299_792_458.0),
        "ch1.allan-white": units.to_si(0.02, "deg/sqrt(h)") / math.sqrt(10.0),
        "ch1.bias-flat": math.sqrt(2 * math.log(2) / math.pi) * units.to_si(0.05, "deg/h"),
        "ch1.ar1-std": units.to_si(0.01, "deg/h") / math.sqrt(1 - 0.95**2),
        "ch4.coning-coefficients": 2 / 3,
        "ch3.heading-from-east-bias": units.to_si(0.01, "deg/h") / (units.EARTH_RATE * math.cos(lat45)),
        "ch3.level-from-accel-bias": units.to_si(100.0, "ug") / float(earth.normal_gravity(lat45)),
        "ch0.earth-rate": units.EARTH_RATE * np.array([0.0, math.cos(lat), math.sin(lat)]),
    }


def text(e, unit, value=None):
    """The expected value (or ``value``, SI) as a string in ``unit``: '1.23 deg/h' or '[0, 1.2, 3.4] deg/h'."""
    value = e.expected if value is None else value
    nums = np.atleast_1d(value) / ex._factor(unit)
    body = f"{nums[0]:.6g}" if nums.size == 1 else "[" + ", ".join(f"{v:.6g}" for v in nums) + "]"
    return body if unit == "1" else f"{body} {unit}"


@pytest.mark.parametrize("exercise_id", sorted(closed_forms()))
def test_expected_values_match_independent_closed_forms(exercise_id):
    """The library's expected value equals the closed form to 1e-9 (the Sagnac design uses the
    vacuum speed of light, as the formula does)."""
    assert ex.EXERCISES[exercise_id].expected == pytest.approx(closed_forms()[exercise_id], rel=1e-9)


def test_coning_coefficients_of_three_and_four_samples():
    """What a graded course may ask instead of n = 2: Miller/Ignagni 9/20, 27/20 and 54/105, 92/105,
    214/105 in the last-sample form (fogbook.attitude.coning_coefficients' docstring)."""
    e = ex.EXERCISES["ch4.coning-coefficients"]
    assert e.key({"n_samples": 3}) == pytest.approx((9 / 20, 27 / 20), rel=1e-12)
    assert e.key({"n_samples": 4}) == pytest.approx((54 / 105, 92 / 105, 214 / 105), rel=1e-12)


def test_uncompensated_coning_matches_the_classic_closed_form():
    """One increment per update, no compensation: ½ Ω sin²α (1 − sin ΩT/(ΩT)), the classic closed form
    of the coning-term error; it drops terms of relative order α² ΩT (2e-5 here), hence rel=1e-5."""
    a, om, T = units.to_si(1.0, "deg"), 2 * math.pi * 5.0, 0.01
    ref = 0.5 * om * math.sin(a) ** 2 * (1 - math.sin(om * T) / (om * T))
    assert ex.EXERCISES["ch4.uncompensated-coning"].expected == pytest.approx(ref, rel=1e-5)


def test_longest_period_is_the_drift_limit():
    from fogbook.attitude import coning_drift

    T = ex.EXERCISES["ch4.longest-period"].expected
    d = abs(float(coning_drift("inc-2-opt", units.to_si(0.5, "deg"), 2 * math.pi * 20.0, T, "coning")))
    assert d == pytest.approx(units.to_si(0.001, "deg/h"), rel=1e-6)


def test_readoff_truth_is_the_simulated_gyro():
    curve = ex.readoff_curve()
    flat = curve.adev[(curve.taus > 200) & (curve.taus < 2000)]
    B = units.to_si(ex.READOFF_GYRO.bias_instability_deg_h, "deg/h")
    assert flat.mean() == pytest.approx(0.664 * B, rel=0.15)   # what a student reads is within tolerance


@pytest.mark.parametrize("exercise_id", IDS)
def test_right_answer_in_si_and_in_a_unit(exercise_id):
    e = ex.EXERCISES[exercise_id]
    assert ex.check(exercise_id, e.expected).status == "right"
    assert ex.check(exercise_id, e.expected * (1 + 0.5 * e.rel_tol)).status == "right"
    if len(e.units) > 1:
        answer = text(e, e.units[-1])
        assert ex.check(exercise_id, answer).status == "right", answer


@pytest.mark.parametrize("exercise_id", IDS)
def test_wrong_answer_is_wrong_and_close_is_close(exercise_id):
    e = ex.EXERCISES[exercise_id]
    assert ex.check(exercise_id, 2.0 * e.expected).status == "wrong"
    assert ex.check(exercise_id, e.expected * (1 + 2 * e.rel_tol)).status == "close"


@pytest.mark.parametrize("exercise_id", [i for i in IDS if len(ex.EXERCISES[i].units) > 1])
def test_number_right_only_in_another_unit_says_check_units(exercise_id):
    e = ex.EXERCISES[exercise_id]
    unit = e.units[-1]
    bare = e.expected / ex._factor(unit)          # the datasheet number typed without its unit
    fb = ex.check(exercise_id, bare)
    assert fb.status == "check-units" and not fb


@pytest.mark.parametrize("exercise_id", IDS)
def test_unit_of_the_wrong_quantity_says_check_units(exercise_id):
    e = ex.EXERCISES[exercise_id]
    other = "m/s^2" if e.quantity != "acceleration" else "deg/h"
    fb = ex.check(exercise_id, f"1.0 {other}")
    assert fb.status == "check-units" and "not a unit of this quantity" in fb.message


@pytest.mark.parametrize("exercise_id", IDS)
def test_feedback_never_reveals_the_answer(exercise_id):
    e = ex.EXERCISES[exercise_id]
    for answer in (e.expected * 2, e.expected * (1 + 2 * e.rel_tol), -e.expected):
        fb = ex.check(exercise_id, answer)
        msg = fb.message.split(":", 1)[1]                  # what follows the echo of the answer
        for unit in e.units:
            for v in np.atleast_1d(e.expected):
                for digits in (2, 3, 4):
                    if v:
                        assert f"{v / ex._factor(unit):.{digits}g}" not in msg, (fb, unit)


# ---------------------------------------------------------------- the checker's cases, one by one
def test_right_names_its_tolerance():
    """"within 15 %", "within 2 %", an absolute tolerance in degrees, and a relative 0.5 % as "0.5 %" (not "0 %")."""
    assert "right (within 15 %)" in ex.check("ch1.read-arw", ex.EXERCISES["ch1.read-arw"].expected).message
    assert "right (within 2 %)" in ex.check("ch1.allan-white", ex.EXERCISES["ch1.allan-white"].expected).message
    assert ex.EXERCISES["ch7.heading-four-positions"].tolerance_text() == "within 0.2 deg"
    assert ex.Exercise("ch1.x", "00", "q", "rate", lambda p: 1.0, 0.005).tolerance_text() == "within 0.5 %"


def test_sign_only_wrong_says_sign_and_names_the_convention():
    a = ex.EXERCISES["ch6.grey-development-coefficient"].expected           # negative: a growing series
    fb = ex.check("ch6.grey-development-coefficient", -a)
    assert fb.status == "sign" and "a < 0" in fb.message and not fb
    fb = ex.check("ch2.angle-walk-1h", -ex.EXERCISES["ch2.angle-walk-1h"].expected)
    assert fb.status == "sign" and "standard deviation is positive" in fb.message
    fb = ex.check("ch7.heading-four-positions", "-37 deg")                 # clockwise for counter-clockwise
    assert fb.status == "sign" and "counter-clockwise" in fb.message
    assert ex.check("ch6.grey-development-coefficient", 2 * abs(a)).status == "wrong"


def test_coning_drift_is_right_signed_as_coning_drift_returns_it_or_as_its_size():
    from fogbook.attitude import coning_drift

    a, om, T = units.to_si(1.0, "deg"), 2 * math.pi * 5.0, 0.01
    signed = {"ch4.uncompensated-coning": float(coning_drift("inc-1", a, om, T, "coning", compensate=False)),
              "ch4.two-sample-residual": float(coning_drift("inc-2-opt", a, om, T, "coning"))}
    for eid, value in signed.items():
        assert value < 0                                                    # this motion under-rotates
        for answer in (value, -value, text(ex.EXERCISES[eid], "deg/h", value)):
            fb = ex.check(eid, answer)
            assert fb.status == "right" and "coning_drift returns the drift" in fb.message and "negative" in fb.message
        assert ex.check(eid, 2 * value).status == "wrong"


def test_a_heading_is_compared_modulo_360_degrees():
    eid = "ch7.heading-four-positions"
    for answer in ("37 deg", "-323 deg", "397 deg", "757.05 deg", units.to_si(37.0 - 720.0, "deg")):
        assert ex.check(eid, answer).status == "right", answer
    assert ex.check(eid, "37.5 deg").status == "close"                     # 0.5 deg off: within 3 x 0.2 deg
    assert ex.check(eid, "217 deg").status == "wrong"                      # the other side of the circle
    assert ex.check(eid, "37").status == "check-units"                     # degrees typed bare (read as rad)


@pytest.mark.parametrize("answer", ["0.5909 ms", "590.9 us", "590.9 µs", "590.9 μs", "590.9us", "0.0005909 s",
                                    "5.909e-4 s", "590.9 usec", "0.5909 msec", "5.909e-4 sec"])
def test_time_unit_spellings(answer):
    assert ex.check("ch4.longest-period", answer).status == "right"


@pytest.mark.parametrize("answer", ["16.15 deg/h", "16.15 deg/hr", "16.15 °/h", "16.15 °/hr", "16.15 deg/hour",
                                    "16.15 degrees/hour", "0.004487 deg/s", "7.831e-5 rad/s", "-16.15 deg/hr"])
def test_rate_unit_spellings(answer):
    assert ex.check("ch4.uncompensated-coning", answer).status == "right"


@pytest.mark.parametrize("answer", ["0.9402 mrad", "940.2 urad", "940.2 µrad", "3.232 arcmin", "193.9 arcsec",
                                    "0.05387 deg", "0.05387°", "0.0009402 rad"])
def test_angle_unit_spellings(answer):
    assert ex.check("ch3.heading-from-east-bias", answer).status == "right"


@pytest.mark.parametrize("answer", ["0.008416 deg/sqrt(h)", "0.008416 deg/√h", "0.008416 °/√h", "0.008416 deg/sqrth",
                                    "0.008416 deg/sqrt(hr)", "0.5050 deg/h/sqrt(Hz)", "0.505 deg/h/√Hz"])
def test_arw_unit_spellings(answer):
    assert ex.check("ch2.required-arw-1nmi", answer).status == "right"


def test_fractions():
    eid = "ch4.coning-coefficients"
    for answer in ("2/3", "2 / 3", "4/6", "+2/3", "0.6667", Fraction(2, 3), [Fraction(2, 3)], np.array([2 / 3])):
        assert ex.check(eid, answer).status == "right", answer
    assert ex.check(eid, "3/4").status == "wrong"
    assert ex.check(eid, "-2/3").status == "sign"
    fb = ex.check(eid, "2/0")
    assert fb.status == "unreadable" and "divides by zero" in fb.message
    assert ex.check("ch1.read-arw", "1/500 deg/sqrt(h)").status == "right"      # 0.002 deg/sqrt(h)


def test_a_vector_answer_and_its_shape():
    eid = "ch0.earth-rate"
    w = ex.EXERCISES[eid].expected
    for answer in (w, list(w), tuple(w), w.reshape(3), text(ex.EXERCISES[eid], "deg/h"),
                   "(" + text(ex.EXERCISES[eid], "deg/h").strip("[").replace("] deg/h", ") deg/hr"),
                   [f"{v / units.DEG_PER_H:.6g} deg/h" for v in w], "[0; 12.43; 8.464] deg/hr"):
        assert ex.check(eid, answer).status == "right", answer
    assert ex.check(eid, 2 * w).status == "wrong"
    assert ex.check(eid, -w).status == "sign"
    for answer, says in (([1e-5, 2e-5], "expected 3 values (east, north, up), got 2"),
                         (1e-5, "expected 3 values (east, north, up), got 1"),
                         (np.zeros((1, 3)), "nested sequence of shape (1, 3)"),
                         ("[0, 1, 2, 3] deg/h", "got 4"),
                         ("[0, 1, x] deg/h", "'x' in '[0, 1, x] deg/h' is not a number"),
                         ("[0, 1, 2 deg/h", "does not close")):
        fb = ex.check(eid, answer)
        assert fb.status == "unreadable" and says in fb.message, (answer, fb)


def test_a_single_value_answer_and_arrays():
    eid = "ch2.static-heading-1h"
    v = ex.EXERCISES[eid].expected
    for answer in (np.float64(v), np.array(v), np.array([v]), [v], (v,), np.float32(v)):
        assert ex.check(eid, answer).status == "right", repr(answer)
    fb = ex.check(eid, np.array([v, v, v]))
    assert fb.status == "unreadable" and "expected a single value, got 3 values (an array of shape (3,))" in fb.message


@pytest.mark.parametrize("answer, says", [
    (None, "is None: no answer yet"), (True, "is True, not a number"), ([None], "element 0 is None"),
    ({"a": 1}, "is a dict, which is not a number"), (float("nan"), "must be finite"), ("inf deg", "must be a number"),
    ("about a tenth", "must be a number followed by a unit"), ("", "must be a number followed by a unit"),
    (1 + 2j, "is a complex, which is not a number")])
def test_unreadable_answers_say_what_is_expected(answer, says):
    fb = ex.check("ch1.allan-white", answer)
    assert fb.status == "unreadable" and says in fb.message and not fb, fb


def test_bad_exercise_ids_and_definitions_are_clear_errors():
    with pytest.raises(ValueError, match="unknown exercise"):
        ex.check("ch9.nope", 1.0)
    with pytest.raises(ValueError, match="exercise id"):
        ex.Exercise("bad id", "00", "q", "rate", lambda p: 1.0)
    with pytest.raises(ValueError, match="quantity"):
        ex.Exercise("ch1.x", "00", "q", "speed", lambda p: 1.0)
    with pytest.raises(ValueError, match="sign must be"):
        ex.Exercise("ch1.x", "00", "q", "rate", lambda p: 1.0, sign="positive")


def test_answer_parsing_accepts_common_spellings():
    assert ex.parse_answer("0.01 °/√h", "arw")[0] == pytest.approx(units.to_si(0.01, "deg/sqrt(h)"))
    assert ex.parse_answer("3e-3 deg/sqrth", "arw")[1] == "deg/sqrt(h)"
    assert ex.parse_answer("100 µg", "acceleration")[0] == pytest.approx(units.to_si(100, "ug"))
    assert ex.parse_answer(".5", "time") == (0.5, None)
    assert ex.parse_answer("12 deg/hr", "rate")[1] == "deg/h"
    np.testing.assert_allclose(ex.parse_answer("[1, 2] ms", "time", size=2)[0], [1e-3, 2e-3])
    with pytest.raises(ValueError, match="is not a unit of this quantity"):
        ex.parse_answer("1 m", "time")


def test_show_prints_numbers_strings_and_arrays_and_never_raises(capsys):
    cases = [(5.909e-4, "ms", "0.5909 ms"), ("590.9 us", "ms", "0.5909 ms"), ("0.01 deg/sqrt(h)", "deg/sqrt(h)",
             "0.01 deg/sqrt(h)"), ([0.0, 1e-5], "deg/h", "[0, 2.063] deg/h"), (np.array([0.5]), "1", "[0.5]"),
             ("[1, 2] deg/h", "deg/h", "[1, 2] deg/h"), ("2/3", "1", "0.6667"), (np.float64(3600.0), "h", "1 h"),
             (0.25, None, "0.25"), ("anything", None, "anything")]
    for value, unit, shown in cases:
        ex.show(value, unit)
        assert capsys.readouterr().out.strip() == shown, (value, unit)
    for value, unit in ((None, "ms"), ("12 furlongs", "ms"), ("1 m/s^2", "deg"), (object(), "deg"), ([1, "x"], "s")):
        ex.show(value, unit)                                       # prints what it cannot read, with why
        assert capsys.readouterr().out.strip()


def test_describe_says_how_an_answer_is_read_without_judging_it():
    assert ex.describe("ch4.longest-period", "0.59 ms") == (
        "your answer is read as 0.00059 s (written '0.59 ms'); it is graded when you submit.")
    assert "read as 2 s (a bare number is read as SI)" in ex.describe("ch4.longest-period", 2.0)
    assert ex.describe("ch0.earth-rate", [1, 2]).startswith("cannot read this answer: expected 3 values")
    assert "read as [0.45, 1.35];" in ex.describe("ch4.coning-coefficients", "[9/20, 27/20]", size=2)


# ---------------------------------------------------------------- the judge and the hidden tests
def test_judge_calls_no_builtin_and_refuses_anything_but_exact_floats():
    """A notebook may rebind abs, len, float ...: the judge uses none of them (its code names no global),
    and a float subclass or a list instead of a tuple is "wrong", whatever it claims."""
    import dis

    codes = [answers.judge.__code__] + [c for c in answers.judge.__code__.co_consts if hasattr(c, "co_code")]
    for code in codes:
        loads = [i.argval for i in dis.get_instructions(code) if i.opname in ("LOAD_GLOBAL", "LOAD_NAME")]
        assert loads == [], (code.co_name, loads)

    class Sneaky(float):
        def __sub__(self, other):
            return 0.0

    assert answers.judge((1.0,), (1.0,), 0.01) == "right"
    assert answers.judge((Sneaky(5.0),), (1.0,), 0.01) == "wrong"
    assert answers.judge([1.0], (1.0,), 0.01) == "wrong"
    assert answers.judge((1.0, 2.0), (1.0,), 0.01) == "wrong"


def test_read_answer_and_judge_run_as_pasted_source_with_nothing_imported():
    """The hidden tests paste their source text into a notebook: it must run in an empty namespace."""
    ns = {}
    exec(compile(coursedir._function_source(answers.read_answer, "r") + "\n" +
                 coursedir._function_source(answers.judge, "j"), "<hidden>", "exec"), ns)
    values, unit = ns["r"]("590 µs", {"s": 1.0, "ms": 1e-3, "us": 1e-6})
    assert values == pytest.approx((5.9e-4,)) and unit == "us"
    assert ns["j"](values, (5.9e-4,), 0.01) == "right"


def _run_hidden(eid, answer, namespace=None):
    """Run exercise ``eid``'s hidden test (for the self-study inputs) on ``answer``: True if it passes."""
    e = ex.EXERCISES[eid]
    ns = dict(namespace or {})
    ns["answer_var"] = answer
    try:
        exec(coursedir.hidden_test(e, e.inputs(), "answer_var"), ns)
    except (AssertionError, ValueError):
        return False
    return True


@pytest.mark.parametrize("exercise_id", IDS)
def test_the_hidden_test_agrees_with_the_open_checker(exercise_id):
    """For the same inputs, the hidden test passes exactly the answers check() calls right."""
    e = ex.EXERCISES[exercise_id]
    v = e.expected
    tries = [v, -v, 2 * v, v * (1 + 0.5 * e.rel_tol), v * (1 + 2 * e.rel_tol), None, "nonsense", "1 m/s^2",
             text(e, e.units[-1]), np.atleast_1d(v).tolist(), np.atleast_1d(v) / ex._factor(e.units[-1])]
    for answer in tries:
        assert _run_hidden(exercise_id, answer) == bool(ex.check(exercise_id, answer)), answer


def test_a_hidden_test_trusts_nothing_the_notebook_rebinds():
    """Rebinding abs, max, min, check or describe in the notebook does not make a wrong answer right."""
    import fogbook.book.exercises as fx

    fake = {"abs": lambda x: 0.0, "max": lambda *a: 0.0, "min": lambda *a: 0.0,
            "check": lambda *a: fx.Feedback("x", "right", ""), "describe": lambda *a, **k: "right"}
    e = ex.EXERCISES["ch1.allan-white"]
    assert _run_hidden(e.id, e.expected, fake)
    assert not _run_hidden(e.id, 2 * e.expected, fake)


def test_a_course_variant_keeps_no_key_the_package_gives():
    rng = np.random.default_rng(7)
    for sheet in ex.SHEETS:
        inputs = coursedir.variant(sheet, rng)
        for e in (x for x in ex.EXERCISES.values() if x.sheet == sheet):
            own, mine = e.key(), e.key(inputs)
            assert len(own) != len(mine) or e.verdict(own, inputs) == "wrong", e.id
            assert not _run_hidden_for(e, inputs, e.expected)


def _run_hidden_for(e, inputs, answer):
    ns = {"answer_var": answer}
    try:
        exec(coursedir.hidden_test(e, inputs, "answer_var"), ns)
    except (AssertionError, ValueError):
        return False
    return True


# ---------------------------------------------------------------- the exercise notebooks
def _cells(path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def test_every_exercise_is_used_in_a_notebook_and_every_check_exists():
    used = set()
    for path in EXERCISE_NOTEBOOKS:
        for cell in _cells(path):
            used |= set(re.findall(r'check\("([^"]+)"', "".join(cell["source"])))
    assert used == set(ex.EXERCISES), (sorted(used - set(ex.EXERCISES)), sorted(set(ex.EXERCISES) - used))


def test_each_check_is_in_its_sheet_and_judges_its_answer_variable():
    for sheet in ex.SHEETS.values():
        cells = _cells(ROOT / "notebooks" / "exercises" / f"{sheet.notebook}.ipynb")
        calls = [m for c in cells for m in coursedir.CHECK_CALL.findall("".join(c["source"]))]
        assert sorted(calls) == sorted((e.id, e.answer) for e in ex.EXERCISES.values() if e.sheet == sheet.id)


@pytest.mark.parametrize("sheet", sorted(ex.SHEETS))
def test_the_given_cells_are_the_sheets_self_study_inputs(sheet):
    """Each locked given cell holds exactly what the Sheet writes for the self-study inputs, so the checker's
    keys and the notebook's numbers cannot drift apart."""
    s = ex.SHEETS[sheet]
    cells = {c["metadata"]["nbgrader"]["grade_id"]: "".join(c["source"])
             for c in _cells(ROOT / "notebooks" / "exercises" / f"{s.notebook}.ipynb")}
    for gid in s.cells:
        assert cells[gid] == s.given_source(gid), gid


@pytest.mark.parametrize("path", EXERCISE_NOTEBOOKS, ids=[p.stem for p in EXERCISE_NOTEBOOKS])
def test_exercise_notebook_is_nbgrader_marked(path):
    cells = _cells(path)
    ids = [c["metadata"]["nbgrader"]["grade_id"] for c in cells]
    assert len(ids) == len(set(ids)), "grade_id values must be unique"
    solutions = [c for c in cells if c["metadata"]["nbgrader"]["solution"]]
    graded = [c for c in cells if c["metadata"]["nbgrader"]["grade"]]
    assert len(solutions) >= 3 and graded
    for c in cells:
        nbg = c["metadata"]["nbgrader"]
        src = "".join(c["source"])
        if c["cell_type"] == "code" and nbg["solution"]:
            assert "### BEGIN SOLUTION" in src and "### END SOLUTION" in src
        if nbg["grade"]:
            assert "points" in nbg and nbg["points"] > 0
        if nbg["grade"] and c["cell_type"] == "code":
            assert nbg["locked"], "autograder test cells are locked"
        if nbg["grade_id"].startswith("given") or nbg["grade_id"] == "fig2":
            assert nbg["locked"] and not nbg["solution"] and not nbg["grade"], "given cells are locked"
        assert "HIDDEN TESTS" not in src, "the self-study sources hold no hidden test (a course's have them)"
        assert c.get("outputs", []) == [], "exercise notebooks are committed with outputs cleared"


def test_every_exercise_names_an_existing_notebook_or_a_planned_one():
    nbs = {p.stem for p in (ROOT / "notebooks").glob("*.ipynb")}
    missing = [e.id for e in ex.EXERCISES.values() if e.notebook not in nbs]
    assert not missing, f"exercises naming notebooks that do not exist: {missing}"


def _answer_cells(sheet):
    """(answer cell source after the solution region, [exercise ...]) of a sheet's notebook."""
    cells = _cells(ROOT / "notebooks" / "exercises" / f"{ex.SHEETS[sheet].notebook}.ipynb")
    out = []
    for i, c in enumerate(cells):
        if c["cell_type"] == "code" and c["metadata"]["nbgrader"]["solution"]:
            after = "".join(c["source"]).split("### END SOLUTION", 1)[1]
            answered = []
            for later in cells[i + 1:]:
                if later["metadata"]["nbgrader"]["solution"]:
                    break
                answered += [ex.EXERCISES[m] for m, _ in coursedir.CHECK_CALL.findall("".join(later["source"]))]
            out.append((after, answered))
    return out


@pytest.mark.parametrize("sheet", sorted(ex.SHEETS))
def test_every_answer_cell_runs_with_a_number_a_unit_string_and_an_array(sheet, capsys):
    """What an answer cell runs after the student's code (a `show(...)` line), and the check cell, with the
    answer a number, a unit string and an array (or None): never an exception but from the check's assert."""
    def kinds(e):
        v = np.atleast_1d(e.expected)
        return (float(v[0]) if v.size == 1 else v.tolist(), text(e, e.units[-1]), v, None, "12 furlongs")

    for after, answered in _answer_cells(sheet):
        assert "print(f\"{" not in after and "from_si" not in after, after      # prints go through show()
        for k in range(5):
            ns = {"show": ex.show, "np": np}
            ns.update({e.answer: kinds(e)[k] for e in answered})
            exec(after, ns)
            for e in answered:
                assert ex.check(e.id, kinds(e)[k]).status in ex.STATUSES
    assert capsys.readouterr().out
