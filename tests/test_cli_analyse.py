"""``fogbook analyse`` end to end (real PSINS record, CSV, .npy, raw binary; files checked; malformed
input exits non-zero naming the line) and the readable ``fogbook claims`` (wrapping, fields, filters,
Markdown)."""
import json

import numpy as np
import pytest

from fogbook.book import cli
from fogbook.book.report import filter_records, format_markdown, format_wrapped
from fogbook.data import find_psins_file
from fogbook.units import DEG_PER_H


def test_analyse_real_record_writes_json_and_figures(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["analyse", str(find_psins_file()), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "gyro x" in text and "accel z" in text and "GJB 2426A" in text and "deg/sqrt(h)" in text
    report = json.loads((out / "noise_report.json").read_text())
    names = [a["name"] for a in report["axes"]]
    assert names == ["gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z"]
    assert report["axes"][0]["fit"]["terms"]["N"]["unit"] == "deg/sqrt(h)"
    assert report["axes"][3]["fit"]["terms"]["B"]["unit"] == "ug"
    assert (out / "allan.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "allan.pdf").read_bytes()[:4] == b"%PDF"


def _white_deg_h(n=2**14, cols=2, seed=0):
    return np.random.default_rng(seed).standard_normal((n, cols)) * 30.0  # deg/h per sample at 100 Hz


def test_analyse_csv_matches_library_values(tmp_path, capsys):
    """A CSV in deg/h (header row): the JSON's N equals the library fit on the same data in rad/s."""
    from fogbook import allan as al

    x = _white_deg_h()
    p = tmp_path / "gyro.csv"
    np.savetxt(p, x, delimiter=",", header="gx,gy", comments="", fmt="%.17g")
    out = tmp_path / "o"
    assert cli.main(["analyse", str(p), "--fs", "100", "--units", "deg/h", "--out", str(out), "--no-figures",
                     "--quiet"]) == 0
    rep = json.loads((out / "noise_report.json").read_text())
    assert [a["name"] for a in rep["axes"]] == ["gx", "gy"]
    fit = al.fit_noise_terms(al.allan_deviation(x[:, 1] * DEG_PER_H, 100.0, unit="rad/s"))
    assert rep["axes"][1]["fit"]["terms"]["N"]["value_si"] == pytest.approx(fit["N"].value_si, rel=1e-9)
    assert not (out / "allan.png").exists()


def test_analyse_npy_and_raw_and_whitespace_text(tmp_path, capsys):
    x = _white_deg_h(cols=3)
    np.save(tmp_path / "g.npy", x)
    x.tofile(tmp_path / "g.bin")
    np.savetxt(tmp_path / "g.txt", x, fmt="%.17g")
    outs = {}
    for name, extra in (("g.npy", []), ("g.bin", ["--format", "raw", "--raw-columns", "3"]), ("g.txt", [])):
        out = tmp_path / (name + "_o")
        assert cli.main(["analyse", str(tmp_path / name), "--fs", "100", "--units", "deg/h", "--out", str(out),
                         "--no-figures", "--quiet", *extra]) == 0
        outs[name] = json.loads((out / "noise_report.json").read_text())
    n_values = {k: [a["fit"]["terms"]["N"]["value_si"] for a in v["axes"]] for k, v in outs.items()}
    np.testing.assert_allclose(n_values["g.npy"], n_values["g.bin"], rtol=1e-12)
    np.testing.assert_allclose(n_values["g.npy"], n_values["g.txt"], rtol=1e-9)
    out = tmp_path / "sel"
    assert cli.main(["analyse", str(tmp_path / "g.npy"), "--fs", "100", "--units", "deg/h", "--columns", "2",
                     "--out", str(out), "--no-figures", "--quiet"]) == 0
    assert [a["name"] for a in json.loads((out / "noise_report.json").read_text())["axes"]] == ["col2"]


def test_analyse_malformed_file_exits_nonzero_naming_the_line(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("gx,gy\n1,2\n3,4\n5,oops\n7,8\n")
    assert cli.main(["analyse", str(p), "--fs", "100", "--units", "deg/h", "--out", str(tmp_path / "o")]) == 2
    assert "line 4" in capsys.readouterr().err
    q = tmp_path / "bad.imu"
    text = find_psins_file().read_text().splitlines()
    text[20] = "1 2 3"
    q.write_text("\n".join(text[:200]) + "\n")
    assert cli.main(["analyse", str(q), "--out", str(tmp_path / "o2")]) == 2
    assert "line 21" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    ([], "--fs"), (["--fs", "100"], "--units"), (["--fs", "100", "--units", "furlong"], "unit"),
    (["--fs", "100", "--units", "deg/h,deg/h,deg/h"], "3 units for 2 columns")])
def test_analyse_missing_options_exit_2(tmp_path, capsys, args, message):
    p = tmp_path / "g.csv"
    np.savetxt(p, _white_deg_h(n=512), delimiter=",")
    assert cli.main(["analyse", str(p), "--out", str(tmp_path / "o"), *args]) == 2
    assert message in capsys.readouterr().err


def test_analyse_missing_file_exits_2(tmp_path, capsys):
    assert cli.main(["analyse", str(tmp_path / "nope.csv"), "--fs", "1", "--units", "deg/h"]) == 2
    assert "no such file" in capsys.readouterr().err


RECORDS = [
    {"notebook": "02-Allan-Variance", "section": "1.2.2", "statement": "The flat part of the bias-instability "
     "curve is 0.664 B, which is a long statement that must wrap rather than be cut at sixty characters.",
     "quantity": "sqrt(2 ln2/pi)", "condition": "any B", "book_text": "0.664", "ours_text": "0.6643",
     "verdict": "holds", "note": "coning 100 %, attitude 0 % | with a pipe", "kind": "claim", "criterion": "within 1%",
     "source": "book-text", "location": "§1.2.2, eq. 1-6", "why": "the book prints 3 digits",
     "criterion_spec": {"type": "within", "target": 0.6643, "rel": 0.01, "abs": 0.0, "why": "the book prints 3 digits"},
     "measured": 0.6643},
    {"notebook": "08-Rotation-Vector-Algorithms", "section": "2.4", "statement": "Short.", "quantity": "q",
     "condition": "", "book_text": "stated without a number", "ours_text": "1", "verdict": "does-not-hold",
     "note": "", "kind": "claim", "criterion": "at most 0", "source": "fogbook",
     "criterion_spec": {"type": "at_most", "limit": 0.0, "why": "w"}, "measured": 1.0},
]


def test_claims_wrapped_filtered_and_markdown():
    text = format_wrapped(RECORDS, width=60)
    assert "must wrap rather than be cut at sixty characters." in " ".join(text.split())
    assert all(len(line) <= 60 for line in text.splitlines())
    assert "quantity  : sqrt(2 ln2/pi)" in text and "coning 100 %, attitude 0 %" in text
    assert "(book-text: §1.2.2, eq. 1-6)" in " ".join(text.split()) and "why       : the book prints 3 digits" in text
    assert [r["section"] for r in filter_records(RECORDS, groups=["book"])] == ["1.2.2"]
    with pytest.raises(ValueError, match="group"):
        filter_records(RECORDS, groups=["ours"])
    assert [r["section"] for r in filter_records(RECORDS, notebooks=["08"])] == ["2.4"]
    assert [r["section"] for r in filter_records(RECORDS, verdicts=["holds"])] == ["1.2.2"]
    with pytest.raises(ValueError, match="verdict"):
        filter_records(RECORDS, verdicts=["maybe"])
    md = format_markdown(RECORDS)
    assert md.splitlines()[0].startswith("| notebook |") and "\\|" in md and len(md.splitlines()) == 4


def test_claims_command_options(tmp_path, capsys):
    (tmp_path / "claims.json").write_text(json.dumps(RECORDS))
    assert cli.main(["claims", "--build", str(tmp_path), "--notebook", "02", "--width", "70"]) == 0
    out = capsys.readouterr().out
    assert "0.664 B" in out and "Short." not in out
    assert cli.main(["claims", "--build", str(tmp_path), "--verdict", "does-not-hold", "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "| 08-Rotation-Vector-Algorithms |" in out and "0.664" not in out
    assert cli.main(["claims", "--build", str(tmp_path), "--group", "fogbook", "--width", "70"]) == 0
    out = capsys.readouterr().out
    assert "fogbook's own conclusions" in out and "Short." in out and "0.664 B" not in out


def test_claims_recheck_reproduces_or_fails(tmp_path, capsys):
    ledger = tmp_path / "claims.json"
    ledger.write_text(json.dumps(RECORDS))
    assert cli.main(["claims", "--ledger", str(ledger), "--recheck"]) == 0
    assert "2 of 2 verdicts reproduced" in capsys.readouterr().out
    tampered = [dict(RECORDS[0], verdict="does-not-hold"), RECORDS[1]]
    ledger.write_text(json.dumps(tampered))
    assert cli.main(["claims", "--ledger", str(ledger), "--recheck"]) == 1
    out = capsys.readouterr().out
    assert "stored verdict 'does-not-hold', recomputed 'holds'" in out and "1 of 2 verdicts reproduced" in out


# ----------------------------------------------------------------------------- issue 22: bench records from the shell
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import flawed_records as fr  # noqa: E402
from fogbook.data import DATA_DIR  # noqa: E402

EXAMPLES = DATA_DIR / "examples"
GYRO_NAMES = ["gyro_x", "gyro_y", "gyro_z"]


@pytest.fixture(scope="module")
def bench_csv(tmp_path_factory):
    """A 10-minute MEMS bench record (t_s, gyros deg/s, accelerometers g) as a logger writes it."""
    folder = tmp_path_factory.mktemp("bench")
    b = fr.bench(600.0, seed=2)
    return b, fr.write_csv(folder / "bench.csv", b)


def _run(capsys, *argv):
    code = cli.main(["analyse", *map(str, argv), "--no-figures", "--quiet"])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _doc(out):
    return json.loads((Path(out) / "noise_report.json").read_text())


def _n_covers(doc, names, true):
    for axis in doc["axes"]:
        if axis["name"] in names:
            lo, hi = axis["fit"]["terms"]["N"]["interval"]
            assert lo <= true <= hi, (axis["name"], lo, true, hi)


def test_analyse_bench_csv_with_kind_units_uses_the_time_column(tmp_path, capsys, bench_csv):
    """t_s is recognised and used (fs from it), never analysed; gyros in deg/s and accelerometers in g by kind."""
    _, path = bench_csv
    code, out, err = _run(capsys, path, "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "o")
    assert code == 0, err
    doc = _doc(tmp_path / "o")
    assert [a["name"] for a in doc["axes"]] == list(fr.NAMES) and doc["fs_hz"] == pytest.approx(100.0)
    assert [a["quantity"] for a in doc["axes"]] == ["rate of turn"] * 3 + ["specific force"] * 3
    assert doc["check"]["findings"] == [] and "record check: nothing found" in out
    _n_covers(doc, ("gx", "gy", "gz"), fr.TRUE["rate of turn"]["N"])
    _n_covers(doc, ("ax", "ay", "az"), fr.TRUE["specific force"]["N"])
    # per column, with other spellings of the units
    code, _, err = _run(capsys, path, "--fs", "100", "--units", "gx=dps,gy=deg/sec,gz=°/s,ax=g,ay=g,az=g",
                        "--out", tmp_path / "p")
    assert code == 0, err
    n1 = [a["fit"]["terms"]["N"]["value_si"] for a in _doc(tmp_path / "o")["axes"]]
    n2 = [a["fit"]["terms"]["N"]["value_si"] for a in _doc(tmp_path / "p")["axes"]]
    np.testing.assert_allclose(n1, n2, rtol=1e-12)


def test_analyse_one_gyro_unit_for_gyros_and_accelerometers_is_refused(tmp_path, capsys, bench_csv):
    _, path = bench_csv
    code, _, err = _run(capsys, path, "--fs", "100", "--units", "deg/s", "--out", tmp_path / "o")
    assert code == 2
    assert "ax, ay, az" in err and "gyro=deg/s,accel=g" in err


def test_analyse_wrong_fs_gap_and_strict(tmp_path, capsys, bench_csv):
    b, _ = bench_csv
    gapped, after = fr.with_gap(b, 300.0, 20.0)
    path = fr.write_csv(tmp_path / "gap.csv", gapped)
    code, out, err = _run(capsys, path, "--fs", "10", "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "o")
    assert code == 0, err
    doc = _doc(tmp_path / "o")
    found = {f["kind"]: f for f in doc["check"]["findings"]}
    assert set(found) == {"fs", "gap"} and found["gap"]["start"] == after - 1
    assert doc["fs_hz"] == pytest.approx(100.0) and "declared 10 Hz" in out
    _n_covers(doc, ("gx", "gy", "gz"), fr.TRUE["rate of turn"]["N"])
    code, _, err = _run(capsys, path, "--fs", "10", "--units", "gyro=deg/s,accel=g", "--strict", "--out", tmp_path / "s")
    assert code == 2 and "--strict" in err and "gap" in err


def test_analyse_wrong_unit_is_flagged_not_silent(tmp_path, capsys, bench_csv):
    _, path = bench_csv
    code, out, err = _run(capsys, path, "--units", "gyro=rad/s,accel=g", "--out", tmp_path / "o")
    assert code == 0, err
    assert "look like deg/s, not rad/s" in out and "NOT TRUSTED" in out
    doc = _doc(tmp_path / "o")
    assert [a["trusted"] for a in doc["axes"]] == [False] * 3 + [True] * 3


def test_analyse_decimal_comma_and_semicolons(tmp_path, capsys, bench_csv):
    b, dot = bench_csv
    path = fr.write_csv(tmp_path / "eu.csv", b, delimiter=";", decimal=",")
    code, _, err = _run(capsys, path, "--delimiter", ";", "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "o")
    assert code == 2 and "decimal" in err and "line 2" in err
    code, _, err = _run(capsys, path, "--decimal", ",", "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "o")
    assert code == 0, err
    _run(capsys, dot, "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "d")
    n_eu = [a["fit"]["terms"]["N"]["value_si"] for a in _doc(tmp_path / "o")["axes"]]
    n_dot = [a["fit"]["terms"]["N"]["value_si"] for a in _doc(tmp_path / "d")["axes"]]
    np.testing.assert_allclose(n_eu, n_dot, rtol=1e-12)


def test_analyse_skips_a_text_column(tmp_path, capsys, bench_csv):
    b, _ = bench_csv
    path = fr.write_csv(tmp_path / "iso.csv", fr.Bench(b.t[:20000], b.gyro[:20000], b.accel[:20000]), iso_column=True)
    code, _, err = _run(capsys, path, "--units", "gyro=deg/s,accel=g", "--out", tmp_path / "o")
    assert code == 2 and "'utc'" in err and "--columns" in err and "line 2" in err
    code, _, err = _run(capsys, path, "--units", "gyro=deg/s,accel=g", "--columns", "t_s," + ",".join(fr.NAMES),
                        "--out", tmp_path / "o")
    assert code == 0, err
    assert [a["name"] for a in _doc(tmp_path / "o")["axes"]] == list(fr.NAMES)   # t_s used as time


def test_whitespace_text_read_by_read_imu_csv_or_hinted(tmp_path):
    from fogbook.data import read_imu_csv
    p = tmp_path / "g.txt"
    p.write_text("0.35 -0.3 0.45\n0.36 -0.31 0.44\n0.34 -0.29 0.46\n")
    rec = read_imu_csv(p, 100.0, unit="deg/s")
    assert rec.rates.shape == (3, 3)
    with pytest.raises(ValueError, match="whitespace-separated: read it with delimiter=None"):
        read_imu_csv(p, 100.0, unit="deg/s", delimiter=",")


def _fogbook_command():
    script = Path(sys.executable).with_name("fogbook")
    return [str(script)] if script.exists() else [sys.executable, "-m", "fogbook"]


def test_appendix_b_commands_from_the_shell(tmp_path):
    """The commands Appendix B shows: the static file (with or without --columns: t_s is not analysed) and the
    flawed one, whose knock, saturation and gap are flagged with their sample ranges and whose gyro_x ARW
    holds the generating 0.002 deg/sqrt(h) (0.0269 before the record check: 13 x)."""
    static = subprocess.run(_fogbook_command() + ["analyse", str(EXAMPLES / "fog_static_10hz.csv"), "--fs", "10",
                                                  "--units", "deg/h", "--out", str(tmp_path / "s"), "--quiet",
                                                  "--no-figures"], capture_output=True, text=True, timeout=300)
    assert static.returncode == 0, static.stderr
    doc = _doc(tmp_path / "s")
    assert [a["name"] for a in doc["axes"]] == GYRO_NAMES and doc["check"]["findings"] == []
    _n_covers(doc, GYRO_NAMES, 0.002)
    flawed = subprocess.run(_fogbook_command() + ["analyse", str(EXAMPLES / "fog_flawed_10hz.csv"), "--fs", "10",
                                                  "--units", "deg/h", "--columns", ",".join(GYRO_NAMES),
                                                  "--out", str(tmp_path / "f"), "--quiet", "--no-figures"],
                            capture_output=True, text=True, timeout=300)
    assert flawed.returncode == 0, flawed.stderr
    doc = _doc(tmp_path / "f")
    record_wide = {f["kind"]: f for f in doc["check"]["findings"] if f["channel"] is None}
    gx = {f["kind"]: f for f in doc["axes"][0]["findings"] if f["channel"] == "gyro_x"}
    assert (record_wide["gap"]["start"], record_wide["gap"]["stop"]) == (5999, 6001)   # t = 600.0 / 605.1 s
    assert gx["knock"]["start"] <= 2999 and gx["knock"]["stop"] >= 3014               # t = 300.0-301.5 s
    assert (gx["saturation"]["start"], gx["saturation"]["stop"]) == (3000, 3014)      # 14 samples at +50 deg/h
    assert all(f["channel"] in (None, "gyro_x") for f in doc["check"]["findings"])
    _n_covers(doc, GYRO_NAMES, 0.002)
    assert "knock" in flawed.stdout and "gap" in flawed.stdout
