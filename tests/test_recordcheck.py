"""The record check before a noise analysis (issue 22): ``fogbook.data.check_record`` and what the noise
report does with its findings; limits instead of fake values and graded warnings in the fit.

References: the flawed records of ``tests/flawed_records.py`` are the simulator's (known N and B) with one
flaw each, added at a known sample range; a finding must name that range, and the report's terms on the
rest must hold the generating values in their intervals (the intervals are the fit's own 95 %; the record
is one fixed seed, so each check is a deterministic pass or fail). The "today" values of the shipped
records are the ones the report gave before this change (recorded 2026-12-24); the record check must not
move them out of the new intervals.
"""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import flawed_records as fr
from fogbook import allan as al
from fogbook.data import DATA_DIR, Finding, RecordCheck, RecordError, check_record, read_imu_csv, read_psins_imu
from fogbook.sim import AccelSpec, FogSpec, Imu, static
from fogbook.units import DEG, UNITS


def report_quiet(record, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", al.FitWarning)
        return al.imu_noise_report(record, **kw)


def kinds(check) -> list[str]:
    return [f.kind for f in check]


@pytest.fixture(scope="module")
def clean():
    return fr.bench()


# ----------------------------------------------------------------------------- no false alarms
#: terms (datasheet units) the report gave on the shipped records before the record check existed
TODAY_PSINS = {
    "gyro x": {"N": 0.401145},
    "gyro y": {"Q": 57.0207, "N": 0.567395},
    "gyro z": {"Q": 6.7518, "N": 0.045963},
    "accel x": {"B": 343.3883, "K": 7501.9632},
    "accel y": {"Q": 0.001352, "K": 7789.8392},
    "accel z": {"Q": 0.001543, "K": 91.2967},
}
TODAY_STATIC = {
    "gyro_x": {"N": 0.00199, "B": 0.016871},
    "gyro_y": {"N": 0.002003, "B": 0.024602},
    "gyro_z": {"N": 0.001997, "B": 0.019056},
}


def test_real_record_has_no_finding_and_its_terms_are_unchanged():
    """The parked vehicle's disturbances (rocking bursts, tilt changes) recur through the record: none stands
    out as a knock or step, so the check finds nothing and every term the report gave before stays active
    with today's value inside its new interval. The short-tau hump of the disturbances stays a loud warning
    (a disturbance of the test, which the record check does not explain), as Appendix B B.6 says."""
    real = read_psins_imu()
    check = check_record(real)
    assert isinstance(check, RecordCheck) and len(check) == 0 and check.fs == pytest.approx(100.0)
    rep = report_quiet(real)
    for axis, terms in TODAY_PSINS.items():
        fit = rep[axis].fit
        assert rep[axis].excluded == 0 and rep[axis].breaks == ()
        for k, v in terms.items():
            lo, hi = fit[k].interval_datasheet
            assert fit[k].active and lo <= v <= hi, (axis, k, v, lo, hi)
        assert "no knock, spike, step, gap or saturation" in fit.message


def test_static_example_and_clean_simulations_have_no_finding():
    """fog_static_10hz.csv and a clean simulated MEMS record: nothing found, no warning, no note; the
    static file's terms as before."""
    rec = read_imu_csv(DATA_DIR / "examples" / "fog_static_10hz.csv", fs=10.0, unit="deg/h")
    assert rec.names == ("gyro_x", "gyro_y", "gyro_z") and rec.time_name == "t_s"   # time used, not analysed
    check = check_record(rec)
    assert len(check) == 0
    rep = report_quiet(rec)
    for axis, terms in TODAY_STATIC.items():
        for k, v in terms.items():
            lo, hi = rep[axis].fit[k].interval_datasheet
            assert rep[axis].fit[k].active and lo <= v <= hi, (axis, k)
    sim_check = check_record(fr.record(fr.bench()))
    assert len(sim_check) == 0
    truth = static(600.0, 50.0, 30 * DEG)
    imu = Imu(FogSpec(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.05), AccelSpec(vrw_ug_sqrt_hz=30.0)).measure(
        truth, rng=3)
    assert len(check_record(imu)) == 0   # the simulator's own record type, time nodes and all


def test_clean_mems_report_recovers_its_spec(clean):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rep = al.imu_noise_report(fr.record(clean))
    assert not caught
    assert fr.uncovered(rep) == []
    assert all(not a.fit.message and not a.fit.note for a in rep.axes)


def test_filter_roll_off_is_a_quiet_note_and_n_stays_right(clean):
    """A 10 Hz second-order low-pass on 100 Hz gyros: below ~0.1 s the curve falls under the ARW line. That is
    the sensor's filter, expected: a note (no FitWarning), the fit starts past the roll-off's 1/tau tail, and
    N, B hold the generating values."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rep = al.imu_noise_report(fr.record(fr.filtered(clean)))
    assert not [w for w in caught if issubclass(w.category, al.FitWarning)]
    assert len(rep.check) == 0
    for name in ("gx", "gy", "gz"):
        fit = rep[name].fit
        assert fit.message == "" and "roll-off" in fit.note
        assert [d["kind"] for d in fit.left_out] == ["roll-off"]
        assert fit.tau_range[0] > 0.1
    assert fr.uncovered(rep) == []


# ----------------------------------------------------------------------------- each flaw flagged with its range
def test_time_column_is_read_used_and_never_analysed(tmp_path):
    clean = fr.bench(600.0, seed=2)   # ten minutes: enough for N, quicker to write and read as text
    path = fr.write_csv(tmp_path / "bench.csv", clean)
    rec = read_imu_csv(path, units={"gyro": "deg/s", "accel": "g"})   # fs from the time column
    assert rec.names == fr.NAMES and rec.time_name == "t_s" and rec.fs == pytest.approx(100.0)
    assert rec.fs_declared is None and rec.kinds == ("gyro",) * 3 + ("accel",) * 3
    rep = report_quiet(rec)
    assert [a.name for a in rep.axes] == list(fr.NAMES)
    assert fr.uncovered(rep, terms="N") == []   # the other terms on the 2000 s record, in the tests below
    # found by its values too when its name says nothing
    path2 = fr.write_csv(tmp_path / "anon.csv", clean, names=("clock",) + fr.NAMES)
    assert read_imu_csv(path2, units={"gyro": "deg/s", "accel": "g"}).time_name == "clock"


def test_gap_is_flagged_where_it_is_and_not_fitted_across(clean):
    gapped, after = fr.with_gap(clean, 1000.0, 60.0)
    check = check_record(fr.record(gapped))
    gaps = check.of_kind("gap")
    assert len(gaps) == 1 and gaps[0].start == after - 1 and gaps[0].stop == after + 1
    assert "60 s" in gaps[0].message and gaps[0].channel is None
    assert check.breaks == (after,)
    rep = report_quiet(fr.record(gapped))
    assert all(a.breaks == (after,) for a in rep.axes)
    assert fr.uncovered(rep) == []


def test_wrong_fs_is_caught_by_the_time_stamps(clean):
    """--fs 10 for a 100 Hz record: the time stamps say 100 Hz; the report runs at 100 Hz and says so."""
    rec = fr.record(clean, fs=10.0)
    check = check_record(rec)
    (f,) = check.of_kind("fs")
    assert f.severity == "error" and (f.start, f.stop) == (0, clean.n) and "100 Hz" in f.message
    assert check.fs == pytest.approx(100.0)
    rep = report_quiet(rec)
    assert rep.fs == pytest.approx(100.0) and "declared 10 Hz" in rep.table()
    assert fr.uncovered(rep) == []


@pytest.mark.parametrize("declared, looks", [("rad/s", "deg/s"), ("deg/h", "deg/s")])
def test_deg_s_data_declared_in_another_unit(clean, declared, looks):
    """deg/s declared rad/s: N ~ 17 deg/sqrt(h), impossible for a gyro; declared deg/h: the mean rate 0.1 deg/h is
    far below the Earth rate. Either way "looks like deg/s", an error the report prints above the terms."""
    rec = fr.record(clean, gyro_unit=declared)
    (f,) = check_record(rec).of_kind("unit")
    assert f.severity == "error" and f.channel == "gx,gy,gz" and f"look like {looks}, not {declared}" in f.message
    rep = report_quiet(rec)
    assert not rep["gx"].trusted and rep["ax"].trusted and "NOT TRUSTED" in rep.table()


def test_accelerometers_declared_in_m_s2_look_like_g(clean):
    (f,) = check_record(fr.record(clean, accel_unit="m/s^2")).of_kind("unit")
    assert f.channel == "ax,ay,az" and "look like g, not m/s^2" in f.message


def test_accelerometer_columns_declared_gyros_look_like_accelerometers(clean):
    """Six unnamed columns, all declared deg/s (one --units for gyros and accelerometers): the last three's
    means have a norm of 1.00 -- 1 g, an accelerometer triad at rest."""
    cols = {f"c{i}": clean.gyro[:, i] for i in range(3)} | {f"c{i + 3}": clean.accel[:, i] for i in range(3)}
    check = check_record(cols | {"t": clean.t}, fs=fr.FS, units=dict.fromkeys(cols, "deg/s"))
    (f,) = check.of_kind("kind")
    assert f.channel == "c3,c4,c5" and f.severity == "error" and "accelerometer triad" in f.message
    assert not check.of_kind("unit")


def test_knock_and_clipping_are_flagged_and_left_out(clean):
    rec = fr.record(fr.with_knock(clean))
    check = check_record(rec)
    k0, k1 = np.searchsorted(clean.t, fr.KNOCK_S)
    knocks = {f.channel: f for f in check.of_kind("knock")}
    assert set(knocks) == {"gx", "gy", "gz"}
    for f in knocks.values():
        assert f.start <= k0 and f.stop >= k1 and f.stop - f.start < 5 * fr.FS   # covers the knock, a few s
    sat = check.of_kind("saturation")
    assert {f.channel for f in sat} == {"gx", "gy"}
    for f in sat:
        assert k0 <= f.start < f.stop <= k1 and "flat-topped" in f.message
    rep = report_quiet(rec)
    assert rep["gx"].excluded == knocks["gx"].stop - knocks["gx"].start
    assert fr.uncovered(rep) == []
    with pytest.raises(RecordError, match="knock"):
        al.imu_noise_report(rec, strict=True)


def test_declared_output_range_flags_saturation(clean):
    g = clean.gyro.copy()
    g[5000:5040, 0] = 8.0          # 40 samples stuck at the declared +8 deg/s range
    b = fr.Bench(clean.t, g, clean.accel)
    sat = check_record(fr.record(b), ranges={"gyro": 8.0}).of_kind("saturation")
    assert len(sat) == 1 and (sat[0].start, sat[0].stop) == (5000, 5040) and "declared output range" in sat[0].message


def test_step_in_the_mean_is_found_and_broken_at(clean):
    rec = fr.record(fr.with_step(clean))
    check = check_record(rec)
    (f,) = check.of_kind("step")
    i = int(np.searchsorted(clean.t, fr.STEP_S))
    assert f.channel == "gy" and f.start <= i < f.stop and f.stop - f.start <= 0.02 * clean.n
    (brk,) = check.breaks_for("gy")
    assert abs(brk - i) <= 0.005 * clean.n and check.breaks_for("gx") == ()
    assert "0.05" in f.message
    rep = report_quiet(rec)
    assert fr.uncovered(rep) == []


def test_dead_channel_is_not_analysed(clean):
    rec = fr.record(fr.with_dead(clean))
    (f,) = check_record(rec).of_kind("dead")
    assert f.channel == "gz" and (f.start, f.stop) == (0, clean.n) and f.severity == "error"
    rep = report_quiet(rec)
    assert [a.name for a in rep.axes] == ["gx", "gy", "ax", "ay", "az"]
    assert rep.skipped[0][0] == "gz" and "gz: not analysed" in rep.table()
    assert fr.uncovered(rep) == []


def test_contaminated_record_outliers_are_left_out(clean):
    """5 % of gx's samples beyond 6 sigma: without the check N comes out 2.7 x too large; the check finds them
    (as one "outliers" finding over the record), the report leaves them out, and N, B hold the truth."""
    bad, hit = fr.contaminated(clean)
    rec = fr.record(bad)
    check = check_record(rec)
    (f,) = check.of_kind("outliers")
    assert f.channel == "gx" and f.start <= hit[0] + 1 and f.stop >= hit[-1]
    valid = check.valid("gx")
    assert np.mean(~valid[hit]) > 0.99 and np.mean(~valid) < 0.06   # nearly all the hits and little else
    plain = report_quiet(rec, check=False)["gx"].fit["N"].value_datasheet
    assert plain > 2 * fr.TRUE["rate of turn"]["N"]
    rep = report_quiet(rec)
    assert fr.uncovered(rep) == []


def test_findings_are_dataclasses_with_range_severity_effect_and_action(clean):
    check = check_record(fr.record(fr.with_knock(clean)))
    f = check[0]
    assert isinstance(f, Finding) and f.severity in ("note", "warning", "error")
    assert f.effect and f.action and f.line().startswith(f"[{f.severity}] {f.kind}")
    d = json.loads(json.dumps(check.to_dict()))
    assert d["findings"][0]["kind"] == f.kind and d["n_samples"] == clean.n
    assert "knock" in check.summary()


def test_report_json_carries_the_check(clean):
    rep = report_quiet(fr.record(fr.with_knock(clean)))
    doc = json.loads(rep.to_json())
    assert doc["check"]["fs_hz"] == pytest.approx(100.0)
    gx = doc["axes"][0]
    assert gx["excluded_samples"] > 0 and {f["kind"] for f in gx["findings"]} == {"knock", "saturation"}


def test_check_record_bad_inputs(clean):
    with pytest.raises(ValueError, match="units"):
        check_record({"gx": clean.gyro[:, 0]}, fs=100.0)
    with pytest.raises(ValueError, match="fs"):
        check_record({"gx": clean.gyro[:, 0]}, units={"gx": "deg/s"})
    with pytest.raises(ValueError, match="units\\['gx'\\]"):
        check_record({"gx": clean.gyro[:, 0]}, fs=100.0, units={"gx": "furlong"})
    with pytest.raises(TypeError, match="record"):
        check_record(np.ones(10))


# ----------------------------------------------------------------------------- the fit: limits and grades
def exact(avar, taus, edf=1e4, alpha=0):
    """An AllanResult holding ``avar(tau)`` at ``taus`` with ``edf`` degrees of freedom per point."""
    taus = np.asarray(taus, dtype=float)
    av = np.array([avar(t) for t in taus])
    ms = np.round(taus * 100.0).astype(int)
    return al.AllanResult(taus=taus, adev=np.sqrt(av), avar=av, m=ms, n_clusters=10**7 // ms,
                          n_terms=10**7 - 2 * ms, edf=np.full(taus.size, edf), alpha=np.full(taus.size, alpha),
                          ci_low=np.sqrt(av), ci_high=np.sqrt(av), book_delta=al.book_relative_error(10**7, ms),
                          fs=100.0, n_samples=10**7, overlapping=True, confidence=0.683, unit="rad/s")


TAUS = 0.01 * 2.0 ** np.arange(17)   # 0.01 .. 655 s


def test_floor_undercut_outside_the_fit_is_an_upper_limit():
    """N plus a bias-instability floor that ends at 50 s (the data fall as 1/tau^2 beyond): fitted over
    0.01-41 s, B's floor lies 3 sigma and more above the data at 82-655 s -- B is an upper limit and the
    note names those taus."""
    N, floor = 1e-4, (al.BIAS_INSTABILITY_FACTOR * 5e-5) ** 2

    def avar(t):
        return N**2 / t + (floor if t <= 50 else floor * (50 / t) ** 2)

    fit = al.fit_noise_terms(exact(avar, TAUS), ("N", "B"), tau_range=(0.01, 41.0))
    b = fit["B"]
    assert b.upper_limit and not b.active and b.value == 0.0 and b.interval_si[1] > 0
    assert "81.9-655 s" in b.note and "below its fitted floor" in b.note and "B" in fit.dropped
    assert "(limit)" in fit.table()
    assert fit["N"].active and fit["N"].value_si == pytest.approx(N, rel=0.01)


def test_term_resting_on_fewer_than_three_taus_is_not_a_value():
    """B enters only at the last two fitted taus: it is an upper limit, "rests on 2 tau points"."""
    N, floor = 1e-4, (al.BIAS_INSTABILITY_FACTOR * 7.5e-6) ** 2
    fit = al.fit_noise_terms(exact(lambda t: N**2 / t + floor, TAUS), ("N", "B"), tau_range=(0.01, 655.36 / 2))
    b = fit["B"]
    assert b.upper_limit and "rests on 2 tau points" in b.note
    assert b.interval_si[1] >= 7.5e-6   # the limit holds the truth


def test_knock_without_the_check_is_a_loud_warning_not_a_roll_off(clean):
    """The knock's extra "ARW" line above the sensor's: the data at short tau lie parallel below it. Unchecked,
    that is a disturbance (warning, pointing at check_record), never the quiet roll-off note."""
    x = fr.with_knock(clean).gyro[:, 0] * UNITS["deg/s"]
    res = al.allan_deviation(x, fr.FS, unit="rad/s")
    with pytest.warns(al.FitWarning, match="does not describe"):
        fit = al.fit_noise_terms(res)
    assert fit.note == "" and "check_record" in fit.message
    assert fit["N"].value_datasheet > 10 * fr.TRUE["rate of turn"]["N"]   # the wrong N it would give: loudly
    with pytest.raises(al.FitError):
        al.fit_noise_terms(res, strict=True)
    filt = fr.filtered(fr.with_knock(clean)).gyro[:, 0] * UNITS["deg/s"]
    with pytest.warns(al.FitWarning):
        f2 = al.fit_noise_terms(al.allan_deviation(filt, fr.FS, unit="rad/s"))
    assert f2.note == "" and f2.left_out[0]["kind"] == "disturbance"


def test_masked_allan_equals_the_loop_reference():
    """The estimator around left-out samples and across breaks, against eq. 1-1 written as a loop over the
    used cluster pairs (both clusters >= 90 % valid; the pair's squared mean difference / 2 over the sum of
    h = m (1/C_a + 1/C_b) / 2); with nothing left out it is the ordinary estimator to rounding."""
    rng = np.random.default_rng(4)
    x = rng.standard_normal(400)
    v = np.ones(400, dtype=bool)
    v[[5, 50, 51, 52, 200, 333]] = False
    ms = np.array([1, 2, 3, 5, 10, 20, 40])
    res = al.allan_deviation(x, 1.0, taus=ms.astype(float), valid=v, breaks=[150])
    for m, got in zip(res.m, res.avar):
        num = den = 0.0
        for a, c in ((0, 150), (150, 400)):
            for j in range(a, c - 2 * m + 1):
                A = [x[i] for i in range(j, j + m) if v[i]]
                B = [x[i] for i in range(j + m, j + 2 * m) if v[i]]
                if len(A) >= 0.9 * m and len(B) >= 0.9 * m:
                    num += (np.mean(B) - np.mean(A)) ** 2 / 2
                    den += m * (1 / len(A) + 1 / len(B)) / 2
        assert got == pytest.approx(num / den, rel=1e-12)
    plain = al.allan_deviation(x, 1.0)
    same = al.allan_deviation(x, 1.0, valid=np.ones(400, dtype=bool))
    np.testing.assert_allclose(same.avar, plain.avar, rtol=1e-12)
    np.testing.assert_allclose(same.edf, plain.edf, rtol=1e-12)


def test_masked_allan_is_unbiased_for_white_noise_with_scattered_holes():
    """White noise with 5 % of its samples left out at random: the masked estimator's avar at every tau up to
    T/100 agrees with the full record's within 3 of the full record's standard errors (they share 95 % of the
    data, so the agreement is much closer than independent records would give)."""
    rng = np.random.default_rng(11)
    x = rng.standard_normal(2**18)
    v = rng.random(x.size) > 0.05
    full = al.allan_deviation(x, 100.0)
    holes = al.allan_deviation(x, 100.0, valid=v)
    k = full.m <= x.size // 100
    rel = np.abs(holes.avar[k] / full.avar[k] - 1) / np.sqrt(2 / full.edf[k])
    assert np.all(rel < 3.0), rel
    with pytest.raises(ValueError, match="valid"):
        al.allan_deviation(x, 100.0, valid=v[:-1])
    with pytest.raises(ValueError, match="breaks"):
        al.allan_deviation(x, 100.0, breaks=[-5])
