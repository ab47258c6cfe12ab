"""MATLAB .mat files and ROS bags (fogbook.formats), each on a small file made here.

The independent reference is the writer itself: scipy.io.savemat / h5py for .mat, rosbags' own ROS 1 and
ROS 2 writers for bags; what is read back must be what was written (bitwise, or to the float64 rounding of a
unit factor), with the units, kinds and time stamps a CSV file of the same table gives (the parity test).
"""
from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.io

from fogbook import formats as F
from fogbook._extras import MissingExtraError
from fogbook.data import read_imu_csv
from fogbook.units import UNITS

FS = 200.0
N = 1200


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(7)
    t = 12.5 + np.arange(N) / FS
    gyro = rng.standard_normal((N, 3)) * 0.01 + [0.0, 0.0, 0.004]        # deg/s
    acc = rng.standard_normal((N, 3)) * 1e-3 + [0.0, 0.0, 1.0]           # g
    return t, gyro, acc


# ----------------------------------------------------------------------------- .mat
def test_mat_vectors_matrices_structs_and_units(tmp_path, samples):
    t, gyro, acc = samples
    path = tmp_path / "bench.mat"
    scipy.io.savemat(path, {"t": t[:, None], "gyro": gyro, "acc": acc.T,          # 3 x n is turned round
                            "calib": np.eye(3), "fs": FS, "note": "turntable 3",
                            "meta": {"temp": np.full(N, 21.5), "operator": "li"}})
    assert {"t", "gyro", "acc", "calib", "fs", "meta.temp"} == set(F.mat_variables(path))   # a struct's field
    sensors = ["gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z"]
    everything = F.read_mat_imu(path, units={"gyro": "deg/s", "accel": "g", "meta.temp": "deg/h"})
    assert everything.names == tuple(sensors) + ("meta.temp",) and everything.time_name == "t"
    rec = F.read_mat_imu(path, units={"gyro": "deg/s", "accel": "g"}, time="t", columns=sensors)
    assert rec.names == tuple(sensors)
    assert rec.kinds[:6] == ("gyro",) * 3 + ("accel",) * 3
    assert rec.units[:6] == ("rad/s",) * 3 + ("m/s^2",) * 3
    assert rec.declared_units[:6] == ("deg/s",) * 3 + ("g",) * 3
    assert rec.time_name == "t" and np.array_equal(rec.t, t)
    assert rec.fs == pytest.approx(FS, rel=1e-12) and rec.fs_declared == FS     # the file's fs variable
    assert np.array_equal(rec.rates[:, :3], gyro * UNITS["deg/s"])
    assert np.array_equal(rec.rates[:, 3:6], acc * UNITS["g"])


def test_mat_bare_matrix_named_by_the_caller_and_fs_from_the_file(tmp_path, samples):
    _, gyro, acc = samples
    path = tmp_path / "raw.mat"
    scipy.io.savemat(path, {"imu": np.column_stack([gyro, acc]), "dt": 1 / FS}, format="4")   # MATLAB v4 too
    rec = F.read_mat_imu(path, names=["gx", "gy", "gz", "ax", "ay", "az"], units={"gyro": "deg/s", "accel": "g"})
    assert rec.names == ("gx", "gy", "gz", "ax", "ay", "az") and rec.t is None
    assert rec.fs == pytest.approx(FS) and rec.fs_declared == pytest.approx(FS)   # from dt
    assert np.array_equal(rec.rates[:, 3:], acc * UNITS["g"])
    with pytest.raises(ValueError, match="names gives 2 names for 6 columns"):
        F.read_mat_imu(path, names=["a", "b"], unit="deg/s")
    plain = F.read_mat_imu(path, fs=100.0, unit="deg/h", variables=["imu"])
    assert plain.names == tuple(f"imu_{k}" for k in range(6)) and plain.fs == 100.0 and plain.unit == "rad/s"


def test_mat_and_csv_of_one_table_give_one_record(tmp_path, samples):
    """Parity with read_imu_csv: same names, time column, fs, units, kinds and (bitwise) values."""
    t, gyro, acc = samples
    names = ["time_s", "gx", "gy", "gz", "ax", "ay", "az"]
    table = np.column_stack([t, gyro, acc])
    np.savetxt(tmp_path / "bench.csv", table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    scipy.io.savemat(tmp_path / "bench.mat", {n: table[:, k] for k, n in enumerate(names)})
    kw = dict(units={"gyro": "deg/s", "accel": "mg"})
    a = read_imu_csv(tmp_path / "bench.csv", **kw)
    b = F.read_mat_imu(tmp_path / "bench.mat", **kw)
    for field in ("names", "units", "kinds", "declared_units", "time_name", "unit", "fs", "fs_declared"):
        assert getattr(a, field) == getattr(b, field), field
    assert np.array_equal(a.rates, b.rates) and np.array_equal(a.t, b.t)


def test_mat_errors_name_the_file_and_the_variable(tmp_path, samples):
    _, gyro, _ = samples
    scipy.io.savemat(tmp_path / "g.mat", {"gyro": gyro, "short": np.arange(10.0)})
    with pytest.raises(ValueError, match="no numeric variable 'acc'; it has"):
        F.read_mat_imu(tmp_path / "g.mat", variables=["acc"], unit="deg/s", fs=FS)
    with pytest.raises(ValueError, match="'short' of shape \\(10,\\) has no axis of 1200 samples"):
        F.read_mat_imu(tmp_path / "g.mat", variables=["gyro", "short"], unit="deg/s", fs=FS)
    with pytest.raises(ValueError, match="fs: give the sampling rate"):
        F.read_mat_imu(tmp_path / "g.mat", unit="deg/s")
    (tmp_path / "not.mat").write_bytes(b"\x01\x02 not a mat file at all" * 10)
    with pytest.raises(ValueError, match="not.mat: not a MATLAB .mat file"):
        F.read_mat_imu(tmp_path / "not.mat", unit="deg/s", fs=FS)
    with pytest.raises(FileNotFoundError):
        F.read_mat_imu(tmp_path / "absent.mat")


def _write_v73(path, datasets: dict, groups: dict | None = None):
    """A MATLAB v7.3 file as MATLAB writes it: HDF5 behind a 512-byte header, arrays column-major."""
    h5py = pytest.importorskip("h5py", reason="h5py (the hdf5 extra) reads MATLAB v7.3 files")
    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, arr in datasets.items():
            ds = fh.create_dataset(name, data=np.atleast_2d(arr).T if np.ndim(arr) == 2 else np.asarray(arr)[None, :])
            ds.attrs["MATLAB_class"] = np.bytes_("double")
        ds = fh.create_dataset("label", data=np.frombuffer(b"bench", dtype=np.uint8)[:, None].astype(np.uint16))
        ds.attrs["MATLAB_class"] = np.bytes_("char")
        for gname, members in (groups or {}).items():
            g = fh.create_group(gname)
            g.attrs["MATLAB_class"] = np.bytes_("struct")
            for name, arr in members.items():
                g.create_dataset(name, data=np.asarray(arr)[None, :]).attrs["MATLAB_class"] = np.bytes_("double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created by: fogbook tests HDF5 schema 1.00 ."
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02" + b"IM")


def test_mat_v73_through_h5py(tmp_path, samples):
    t, gyro, acc = samples
    path = tmp_path / "big.mat"
    _write_v73(path, {"gyro": gyro, "acc": acc}, {"clock": {"t": t}})
    with pytest.raises(NotImplementedError):           # the file is one scipy refuses: v7.3 really
        scipy.io.loadmat(path)
    rec = F.read_mat_imu(path, units={"gyro": "deg/s", "accel": "g"}, time="clock.t")
    assert rec.names == ("acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z")   # HDF5 keeps names sorted
    assert np.array_equal(rec.t, t) and rec.fs == pytest.approx(FS)
    assert np.array_equal(rec.rates[:, 3:], gyro * UNITS["deg/s"])


def test_mat_v73_without_h5py_names_the_extra(tmp_path, samples, monkeypatch):
    _, gyro, _ = samples
    path = tmp_path / "big.mat"
    _write_v73(path, {"gyro": gyro})
    monkeypatch.setitem(sys.modules, "h5py", None)     # as if not installed
    with pytest.raises(MissingExtraError, match=r"big.mat, a MATLAB v7.3 .mat file \(HDF5\), needs h5py, part of "
                                                r"fogbook's optional `hdf5` extra: pip install 'fogbook\[hdf5\]'"):
        F.read_mat_imu(path, unit="deg/s", fs=FS)


# ----------------------------------------------------------------------------- ROS bags
def _imu_messages(store, n, t0=1700000000.25, zero_stamps=False):
    T = store.types
    Imu, Header, Time = T["sensor_msgs/msg/Imu"], T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    Quat, Vec = T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    rng = np.random.default_rng(11)
    w = rng.standard_normal((n, 3)) * 1e-3
    f = rng.standard_normal((n, 3)) * 1e-2 + [0.0, 0.0, 9.81]
    seq = {"seq": 0} if "seq" in Header.__dataclass_fields__ else {}      # ROS 1 headers have one
    stamps_ns = [int(round((t0 + i / FS) * 1e9)) for i in range(n)]
    msgs = []
    for i in range(n):
        ns = 0 if zero_stamps else stamps_ns[i]
        msgs.append(Imu(header=Header(**seq, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="imu"),
                        orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0), orientation_covariance=np.zeros(9),
                        angular_velocity=Vec(x=w[i, 0], y=w[i, 1], z=w[i, 2]), angular_velocity_covariance=np.zeros(9),
                        linear_acceleration=Vec(x=f[i, 0], y=f[i, 1], z=f[i, 2]),
                        linear_acceleration_covariance=np.zeros(9)))
    recorded = [s + 2_000_000 for s in stamps_ns]                          # received 2 ms after the sample
    return msgs, recorded, w, f, np.array(stamps_ns) * 1e-9


@pytest.fixture(scope="module")
def rosbags_api():
    pytest.importorskip("rosbags", reason="rosbags (the rosbag extra) reads ROS bags")
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore
    return Writer1, Writer2, get_typestore(Stores.ROS1_NOETIC), get_typestore(Stores.ROS2_HUMBLE)


def test_ros1_bag(tmp_path, rosbags_api):
    Writer1, _, ros1, _ = rosbags_api
    msgs, recorded, w, f, stamps = _imu_messages(ros1, 400)
    path = tmp_path / "run.bag"
    with Writer1(path) as bag:
        imu = bag.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=ros1)
        for m, r in zip(msgs, recorded):
            bag.write(imu, r, ros1.serialize_ros1(m, "sensor_msgs/msg/Imu"))
    rec = F.read_rosbag_imu(path)
    assert rec.names == F.ROS_IMU_NAMES and rec.time_name == "header.stamp"
    assert rec.units == ("rad/s",) * 3 + ("m/s^2",) * 3 and rec.kinds == ("gyro",) * 3 + ("accel",) * 3
    assert np.array_equal(rec.rates, np.column_stack([w, f]))
    assert np.allclose(rec.t, stamps, rtol=0, atol=1e-6) and rec.fs == pytest.approx(FS, rel=1e-6)
    assert F.rosbag_imu_topics(path) == {"/imu/data": 400}
    gyro_only = F.read_rosbag_imu(path, columns=["gyro_x", "gyro_y", 2], fs=FS)
    assert gyro_only.names == F.ROS_IMU_NAMES[:3] and gyro_only.unit == "rad/s" and gyro_only.fs_declared == FS


def test_ros2_bag_folder_or_its_file_and_topics(tmp_path, rosbags_api):
    _, Writer2, _, ros2 = rosbags_api
    msgs, recorded, w, f, _ = _imu_messages(ros2, 300)
    zero, _, _, _, _ = _imu_messages(ros2, 300, zero_stamps=True)
    folder = tmp_path / "drive"
    with Writer2(folder, version=8) as bag:
        a = bag.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=ros2)
        b = bag.add_connection("/imu/raw", "sensor_msgs/msg/Imu", typestore=ros2)
        s = bag.add_connection("/note", "std_msgs/msg/String", typestore=ros2)
        bag.write(s, recorded[0], ros2.serialize_cdr(ros2.types["std_msgs/msg/String"](data="start"),
                                                     "std_msgs/msg/String"))
        for m, z, r in zip(msgs, zero, recorded):
            bag.write(a, r, ros2.serialize_cdr(m, "sensor_msgs/msg/Imu"))
            bag.write(b, r, ros2.serialize_cdr(z, "sensor_msgs/msg/Imu"))
    assert F.rosbag_imu_topics(folder) == {"/imu/data": 300, "/imu/raw": 300}
    with pytest.raises(ValueError, match=r"2 IMU topics \['/imu/data', '/imu/raw'\]; name one"):
        F.read_rosbag_imu(folder)
    with pytest.raises(ValueError, match="no IMU topic '/note'"):
        F.read_rosbag_imu(folder, topic="/note")
    db3 = next(folder.glob("*.db3"))
    rec = F.read_rosbag_imu(db3, topic="/imu/data")                 # the .db3 file stands for its folder
    assert np.array_equal(rec.rates, np.column_stack([w, f])) and rec.time_name == "header.stamp"
    raw = F.read_rosbag_imu(folder, topic="/imu/raw")                # empty header stamps: the bag's times
    assert raw.time_name == "receive time" and np.allclose(raw.t, np.array(recorded) * 1e-9, rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="not a ROS 2 bag"):
        F.read_rosbag_imu(tmp_path)


def test_a_bag_without_rosbags_names_the_extra(tmp_path, monkeypatch):
    (tmp_path / "run.bag").write_bytes(b"#ROSBAG V2.0\n")
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(MissingExtraError, match=r"run.bag, a ROS bag, needs rosbags, part of fogbook's optional "
                                                r"`rosbag` extra: pip install 'fogbook\[rosbag\]'"):
        F.read_rosbag_imu(tmp_path / "run.bag")


# ----------------------------------------------------------------------------- sniffing, fogbook analyse
def test_sniff_format_knows_mat_files_and_bags(tmp_path, samples):
    from fogbook.data import sniff_format

    _, gyro, _ = samples
    scipy.io.savemat(tmp_path / "a.mat", {"gyro": gyro})
    (tmp_path / "a.mat").rename(tmp_path / "a.dat")              # known by its header too
    (tmp_path / "b.bag").write_bytes(b"#ROSBAG V2.0\n")
    (tmp_path / "c.bin").write_bytes(b"#ROSBAG V2.0\n")
    (tmp_path / "bag2").mkdir()
    (tmp_path / "bag2" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (tmp_path / "folder").mkdir()
    assert sniff_format(tmp_path / "a.dat") == "mat"
    assert sniff_format(tmp_path / "b.bag") == sniff_format(tmp_path / "c.bin") == "rosbag"
    assert sniff_format(tmp_path / "bag2") == "rosbag"
    with pytest.raises(ValueError, match="not a ROS 2 bag"):
        sniff_format(tmp_path / "folder")


def test_fogbook_analyse_reads_a_mat_file_and_a_bag(tmp_path, samples, rosbags_api):
    from fogbook.book import cli

    t, gyro, acc = samples
    scipy.io.savemat(tmp_path / "bench.mat", {"t": t, "gyro": gyro, "acc": acc})
    out = tmp_path / "mat_out"
    assert cli.main(["analyse", str(tmp_path / "bench.mat"), "--units", "gyro=deg/s,accel=g", "--out", str(out),
                     "--no-figures", "--quiet"]) == 0
    report = (out / "noise_report.json").read_text()
    assert "gyro_x" in report and "acc_z" in report
    assert cli.main(["analyse", str(tmp_path / "bench.mat"), "--out", str(out), "--quiet"]) == 2   # no --units

    _, Writer2, _, ros2 = rosbags_api
    msgs, recorded, *_ = _imu_messages(ros2, 1000)
    folder = tmp_path / "drive"
    with Writer2(folder, version=8) as bag:
        imu = bag.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=ros2)
        for m, r in zip(msgs, recorded):
            bag.write(imu, r, ros2.serialize_cdr(m, "sensor_msgs/msg/Imu"))
    out = tmp_path / "bag_out"
    assert cli.main(["analyse", str(folder), "--topic", "/imu/data", "--out", str(out), "--no-figures",
                     "--quiet"]) == 0
    assert "accel_z" in (out / "noise_report.json").read_text()
    assert cli.main(["analyse", str(folder), "--topic", "/nope", "--out", str(out), "--quiet"]) == 2
