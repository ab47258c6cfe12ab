"""Tests of fogbook.data: PSINS and CSV readers (the real record is shipped in data/psins/), units carried
by CSV records, the one name .rates, and the column-wise readers of long records (.npy, raw, text)."""
import math

import numpy as np
import pytest

from fogbook import data
from fogbook.units import ARCSEC, DEG, EARTH_RATE, UG, from_si

HEADER = """% PSINS-format SIMU log file.
% comment

0.0 0.0 -90.6 0.0 0.0 0.0
34.0 108.0 380.0 0.0 10.0 9.78
0.1 0.1 0.1 125.0 125.0 125.0

"""


def write(tmp_path, body, header=HEADER):
    p = tmp_path / "x.imu"
    p.write_text(header + body)
    return p


def test_small_file_scaling(tmp_path):
    p = write(tmp_path, "1 2 3 0 0 80\n-7 9 3 0 2 80\n")
    r = data.read_psins_imu(p)
    assert r.n == 2 and r.dt == pytest.approx(0.01) and r.fs == pytest.approx(100.0)
    np.testing.assert_allclose(r.dtheta[0], np.array([1, 2, 3]) * 0.1 * ARCSEC)
    np.testing.assert_allclose(r.dv[1], np.array([0, 2, 80]) * 125e-6 * 9.78)
    assert r.lat == pytest.approx(math.radians(34.0))
    assert r.euler0[2] == pytest.approx(math.radians(-90.6))
    # derived views come from the shared IncrementSeries mixin (same as sim's MotionTruth / ImuData)
    from fogbook.records import IncrementSeries

    assert isinstance(r, IncrementSeries)
    np.testing.assert_array_equal(r.rates, r.dtheta / r.dt)
    np.testing.assert_array_equal(r.specific_force, r.dv / r.dt)


def test_malformed_data_line_names_line(tmp_path):
    p = write(tmp_path, "1 2 3 0 0 80\n1 2 3 0 80\n")
    with pytest.raises(ValueError, match="line 9"):
        data.read_psins_imu(p)
    p = write(tmp_path, "1 2 3 0 0 80\n1 2 x 0 0 80\n")
    with pytest.raises(ValueError, match="line 9"):
        data.read_psins_imu(p)


def test_malformed_header(tmp_path):
    bad = HEADER.replace("34.0 108.0 380.0 0.0 10.0 9.78", "34.0 108.0 380.0 0.0 10.0")
    with pytest.raises(ValueError, match="line 5"):
        data.read_psins_imu(write(tmp_path, "1 2 3 0 0 80\n", bad))
    bad = HEADER.replace("34.0 108.0 380.0 0.0 10.0 9.78", "34.0 108.0 380.0 0.0 -10.0 9.78")
    with pytest.raises(ValueError, match="> 0"):
        data.read_psins_imu(write(tmp_path, "1 2 3 0 0 80\n", bad))
    with pytest.raises(ValueError, match="no data"):
        data.read_psins_imu(write(tmp_path, ""))


def test_find_psins_file(tmp_path, monkeypatch):
    assert data.find_psins_file(tmp_path / "missing.imu") is None
    p = write(tmp_path, "1 2 3 0 0 80\n")
    assert data.find_psins_file(p) == p
    target = tmp_path / "lasergyro.imu"
    target.write_text(p.read_text())
    assert data.find_psins_file(tmp_path) == target
    assert data.find_psins_file() == data.DATA_DIR / "psins" / "lasergyro.imu"   # the shipped copy first
    monkeypatch.setattr(data, "DATA_DIR", tmp_path / "no-data-here")
    monkeypatch.setenv("FOGBOOK_PSINS", str(target))
    assert data.find_psins_file() == target                                       # then the env var


def test_real_record_sanity():
    """README: mean gyro = Earth rate at 34.2 N (horizontal ~12.3 vs 12.43 deg/h, vertical ~8.4 vs 8.46)."""
    path = data.find_psins_file()
    assert path is not None, "data/psins/lasergyro.imu is shipped with the repository"
    r = data.read_psins_imu(path)
    assert r.n == 184718 and r.dt == pytest.approx(0.01)
    w = r.rates.mean(axis=0)
    horiz = from_si(math.hypot(w[0], w[1]), "deg/h")
    vert = from_si(w[2], "deg/h")
    assert horiz == pytest.approx(from_si(EARTH_RATE * math.cos(r.lat), "deg/h"), abs=0.4)
    assert vert == pytest.approx(from_si(EARTH_RATE * math.sin(r.lat), "deg/h"), abs=0.3)
    assert np.linalg.norm(r.specific_force.mean(axis=0)) == pytest.approx(r.g, rel=5e-3)


def test_csv_reader(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text("gx,gy\n1.0,2.0\n3.0,4.0\n5.0,6.0\n")
    r = data.read_imu_csv(p, fs=10.0, kind="increment", scale=2.0)
    assert r.names == ("gx", "gy") and r.unit is None
    np.testing.assert_allclose(r.rates[:, 1], np.array([2.0, 4.0, 6.0]) * 2.0 * 10.0)
    q = tmp_path / "h.csv"
    q.write_text("1.0,2.0\n3.0,4.0\n")
    r2 = data.read_imu_csv(q, fs=1.0, columns=[1])
    np.testing.assert_allclose(r2.rates[:, 0], [2.0, 4.0])
    assert r2.n == 2 and r2.dt == 1.0


def test_csv_unit_gives_si_and_carries_it(tmp_path):
    """Values in deg/h are converted through fogbook.units and the record says rad/s; ug -> m/s^2."""
    p = tmp_path / "g.txt"
    p.write_text("# whitespace table\ngx  ax\n\n3600.0  1.0\n7200.0  2.0\n")
    r = data.read_imu_csv(p, fs=1.0, unit="deg/h", delimiter=None, columns=["gx"])
    assert r.unit == "rad/s"
    np.testing.assert_allclose(r.rates[:, 0], np.array([1.0, 2.0]) * DEG)
    a = data.read_imu_csv(p, fs=1.0, unit="ug", delimiter=None, columns=[1])
    assert a.unit == "m/s^2"
    np.testing.assert_allclose(a.rates[:, 0], np.array([1.0, 2.0]) * UG)
    with pytest.raises(ValueError, match="unit"):
        data.read_imu_csv(p, fs=1.0, unit="furlong", delimiter=None)
    with pytest.raises(ValueError, match="no column named"):
        data.read_imu_csv(p, fs=1.0, delimiter=None, columns=["gz"])


def test_old_name_rate_still_works_with_a_deprecation_warning(tmp_path):
    """Issue 10: one name (.rates) across record types; CsvRecord.rate keeps working, deprecated."""
    p = tmp_path / "g.csv"
    p.write_text("1.0,2.0\n3.0,4.0\n")
    r = data.read_imu_csv(p, fs=1.0)
    with pytest.warns(DeprecationWarning, match="rates"):
        old = r.rate
    np.testing.assert_array_equal(old, r.rates)
    imu = data.read_psins_imu(data.find_psins_file())
    assert imu.rates.shape == (imu.n, 3)


def test_csv_bad_inputs(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text("1.0,2.0\nnan,4.0\n3,3\n")
    with pytest.raises(ValueError, match="line 2"):
        data.read_imu_csv(p, fs=1.0)
    q = tmp_path / "h.csv"
    q.write_text("a,b\n1.0,2.0\n\n3.0,x\n")
    with pytest.raises(ValueError, match="line 4"):
        data.read_imu_csv(q, fs=1.0)
    with pytest.raises(ValueError, match="fs"):
        data.read_imu_csv(p, fs=0.0)
    with pytest.raises(ValueError, match="kind"):
        data.read_imu_csv(p, fs=1.0, kind="angle")


# ----------------------------------------------------------------------------- long records on disk
def test_column_files_npy_raw_and_text(tmp_path):
    """Column-wise readers return exactly the stored columns (C and Fortran order, raw, text)."""
    a = np.random.default_rng(0).standard_normal((1000, 3))
    np.save(tmp_path / "c.npy", a)
    np.save(tmp_path / "f.npy", np.asfortranarray(a))
    np.save(tmp_path / "one.npy", a[:, 0].astype(np.float32))
    a.tofile(tmp_path / "r.bin")
    for cf in (data.open_npy(tmp_path / "c.npy"), data.open_npy(tmp_path / "f.npy"),
               data.open_raw(tmp_path / "r.bin", 3)):
        assert (cf.n_rows, cf.n_cols) == (1000, 3)
        for i in range(3):
            np.testing.assert_array_equal(cf.column(i, block_rows=77), a[:, i])
    one = data.open_npy(tmp_path / "one.npy")
    np.testing.assert_array_equal(one.column(0), a[:, 0].astype(np.float32).astype(float))
    txt = tmp_path / "t.csv"
    np.savetxt(txt, a, delimiter=",", header="x,y,z", comments="")
    seen = []
    cf = data.text_to_columns(txt, tmp_path / "t.f64", delimiter=",", columns=["z", "x"], progress=seen.append)
    assert cf.names == ("z", "x") and seen[-1] == pytest.approx(1.0, abs=0.01)
    np.testing.assert_allclose(cf.column(0), a[:, 2], rtol=1e-15)
    with pytest.raises(ValueError, match="out of range"):
        cf.column(2)
    with pytest.raises(ValueError, match="whole number of rows"):
        data.open_raw(tmp_path / "r.bin", 7)
    assert data.sniff_format(tmp_path / "c.npy") == "npy" and data.sniff_format(txt) == "text"
    assert data.sniff_format(data.find_psins_file()) == "psins"


def test_a_surplus_and_a_shortfall_in_one_block_name_the_line(tmp_path):
    """One row with an extra value and another missing one keep the token count right; every row's cell count
    is checked, so the reader names the first bad line instead of shifting the data silently."""
    from fogbook.data import read_imu_csv

    rows = ["t_s,gx,gy,gz"] + [f"{k * 0.1:.1f},1.0,2.0,3.0" for k in range(20)]
    rows[5] = "0.4,1.0,2.0,3.0,9.0"
    rows[9] = "0.8,1.0,2.0"
    path = tmp_path / "shifted.csv"
    path.write_text("\n".join(rows) + "\n")
    with pytest.raises(ValueError, match="line 6: expected 4 columns, got 5"):
        read_imu_csv(path, fs=10.0, unit="deg/h", columns=["gx", "gy", "gz"])
