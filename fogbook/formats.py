"""Readers for the other formats labs record IMUs in: MATLAB ``.mat`` files and ROS bags (Book §1.2.4).

Beside :mod:`fogbook.data`'s readers (PSINS text, CSV / whitespace text, ``.npy``, raw binary), and
returning the same record type as :func:`fogbook.data.read_imu_csv` (:class:`~fogbook.data.CsvRecord`:
rates in SI with the unit, the kind and the declared unit of every column, the time stamps ``t`` and the
sampling rate), so that ``check_record``, ``imu_noise_report`` and ``fogbook analyse`` take them as they
take a CSV file:

* :func:`read_mat_imu`: a MATLAB ``.mat`` file through ``scipy.io.loadmat`` (formats v4 to v7), or a v7.3
  file (HDF5) through ``h5py`` when it is installed (the optional ``hdf5`` extra; HDF5 keeps the variables
  in alphabetical order, so a v7.3 file's columns come in that order). The record is a table
  whose columns are the file's numeric variables with one dimension equal to the number of samples (a
  vector is one column named after the variable; a matrix of three columns ``gyro`` gives ``gyro_x``,
  ``gyro_y``, ``gyro_z``; a struct's fields are ``imu.gyro_x`` ...; 3 x n matrices are turned round), so
  the time column, the kinds (``t``, ``gyro_*``, ``acc_*`` ...) and the units work as in
  :func:`~fogbook.data.read_imu_csv`. A scalar variable ``fs`` (or ``dt``) gives the sampling rate when
  none is passed and there is no time column.
* :func:`read_rosbag_imu`: the ``sensor_msgs/Imu`` messages of a ROS 1 bag (``.bag``) or a ROS 2 bag (its
  folder, or the ``.db3`` / ``.mcap`` file in it), read by the pure-Python ``rosbags`` package (the
  optional ``rosbag`` extra). Angular velocity is rad/s and linear acceleration m/s^2, as ROS fixes them
  (REP 103); ``t`` is the messages' header stamps (or, when a driver leaves them empty, the times the
  bag recorded them).

An optional package that is missing raises :class:`fogbook._extras.MissingExtraError`, naming the extra
(``pip install 'fogbook[rosbag]'``); nothing optional is imported until a reader needs it.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ._extras import import_optional
from .data import CsvRecord, _select, columns_record, time_column
from .validate import check_choice, check_positive

__all__ = ["FORMATS", "read_mat_imu", "mat_variables", "read_rosbag_imu", "rosbag_imu_topics", "table_record",
           "ROS_IMU_NAMES"]

#: every format ``fogbook analyse --format`` reads (the first four by fogbook.data, the last two here)
FORMATS = ("psins", "text", "npy", "raw", "mat", "rosbag")

#: the columns of a record read from sensor_msgs/Imu messages
ROS_IMU_NAMES = ("gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z")

_ROS_IMU_TYPE = "sensor_msgs/msg/Imu"
_FS_NAMES = ("fs", "Fs", "FS", "fs_hz", "sample_rate", "sampling_rate", "sample_rate_hz")
_DT_NAMES = ("dt", "Ts", "ts", "sample_time")


# ----------------------------------------------------------------------------- a table as a record
def table_record(names: Sequence[str], table: np.ndarray, *, fs: float | None = None, kind: str = "rate",
                 unit: str | None = None, units=None, scale: float = 1.0, columns=None, time="auto",
                 source: str = "table", fs_declared: float | None = None) -> CsvRecord:
    """A record from a table of samples held in memory, column ``k`` of ``table`` (n, k) named ``names[k]``.

    The arguments and what they do are those of :func:`fogbook.data.read_imu_csv` (its time column, the
    sampling rate from it when ``fs`` is None, units per column or per kind, ``columns``, ``kind``,
    ``scale``); ``fs_declared`` is a rate the file itself declares (a ``fs`` variable), kept for the check.
    ``tests/test_formats.py`` checks that a table read here and the same table read from CSV give the same
    record.

    Parameters
    ----------
    names : sequence of str
        Column names, one per column of ``table``.
    table : array_like
        The samples, shape (n, k), n >= 2, all finite; k = len(names).
    fs : float, optional
        Sampling rate (Hz), > 0; None (default) takes it from the time column.
    kind : {"rate", "increment"}, optional
        Whether the values are rates (default) or increments per sample (multiplied by fs into rates).
    unit : str, optional
        Unit of every data column ("deg/h", "rad/s", "g" ...); the record is then in SI and knows its unit.
    units : mapping or sequence of str, optional
        Units per column or per kind instead (``{"gyro": "deg/s", "accel": "g"}``), as in ``read_imu_csv``.
    scale : float, optional
        Extra factor applied to every value, > 0; default 1.
    columns : sequence of int or str, optional
        The columns to keep, by index or name; default every non-time column.
    time : str, int or None, optional
        "auto" (default: a column named t, time ... or a regularly increasing first column), a column name
        or index, or None (no time column).
    source : str, optional
        What the table came from, for the error messages; default "table".
    fs_declared : float, optional
        A rate the file itself declares (Hz), kept on the record for :func:`~fogbook.data.check_record`.

    Returns
    -------
    fogbook.data.CsvRecord
        Rates in SI with each column's unit, kind and declared unit, the time stamps ``t`` (s) and ``fs``.

    Raises
    ------
    ValueError
        If ``table`` is not 2-D with one column per name, has fewer than 2 rows or holds NaN/inf (naming the
        column and sample), ``fs`` or ``scale`` is not > 0, ``kind`` is not "rate" or "increment", or a
        column, time column or unit cannot be resolved.
    """
    names = tuple(str(n) for n in names)
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(names):
        raise ValueError(f"{source}: table of shape {table.shape} for {len(names)} column names")
    fs = None if fs is None else check_positive(fs, "fs")
    scale = check_positive(scale, "scale")
    check_choice(kind, "kind", ("rate", "increment"))
    if table.shape[0] < 2:
        raise ValueError(f"{source}: needs at least 2 samples, got {table.shape[0]}")
    if not np.all(np.isfinite(table)):
        row, col = np.argwhere(~np.isfinite(table))[0]
        raise ValueError(f"{source}: NaN or inf in column {names[col]!r} at sample {row}")
    idx = _select(names, columns)
    t_idx = time_column(names, time, table[:, 0] if time == "auto" else None)
    col = {k: table[:, k] for k in range(table.shape[1])}
    return columns_record(names, col, idx, t_idx, fs=fs, kind=kind, unit=unit, units=units, scale=scale,
                          columns=columns, source=source, fs_declared=fs_declared)


# ----------------------------------------------------------------------------- MATLAB .mat
def _numeric(value) -> np.ndarray | None:
    arr = np.asarray(value) if isinstance(value, (np.ndarray, int, float, np.number)) else None
    if arr is None or arr.dtype.kind not in "iuf" or arr.size == 0:
        return None
    return np.squeeze(arr)


def _flatten(tree: Mapping, prefix: str = "") -> dict[str, np.ndarray]:
    """Numeric arrays of a loaded .mat file by name; a struct's fields as ``struct.field``."""
    out: dict[str, np.ndarray] = {}
    for key, value in tree.items():
        if key.startswith("__"):                         # __header__, __version__, __globals__
            continue
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{prefix}{key}."))
            continue
        arr = _numeric(value)
        if arr is not None and arr.ndim <= 2:
            out[prefix + key] = arr
    return out


def _hdf5_variables(path: Path) -> dict[str, np.ndarray]:
    h5py = import_optional("h5py", "hdf5", f"{path.name}, a MATLAB v7.3 .mat file (HDF5),")
    out: dict[str, np.ndarray] = {}

    def walk(group, prefix: str) -> None:
        for key, obj in group.items():
            if key.startswith("#"):                      # '#refs#', '#subsystem#'
                continue
            if isinstance(obj, h5py.Group):
                walk(obj, f"{prefix}{key}.")
                continue
            cls = obj.attrs.get("MATLAB_class", b"")
            cls = cls.decode() if isinstance(cls, bytes) else str(cls)
            if cls in ("char", "cell", "logical", "struct", "function_handle") or obj.attrs.get("MATLAB_empty", 0):
                continue
            arr = _numeric(np.asarray(obj[()]).T)        # MATLAB stores column-major: h5py sees it transposed
            if arr is not None and arr.ndim <= 2:
                out[prefix + key] = arr

    with h5py.File(path, "r") as fh:
        walk(fh, "")
    return out


def mat_variables(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The numeric variables of a MATLAB ``.mat`` file by name (structs' fields as ``struct.field``),
    squeezed (an n x 1 vector is 1-D, a scalar 0-D). Formats v4-v7 through scipy; v7.3 (HDF5) needs h5py.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.mat`` file.

    Returns
    -------
    dict of str to numpy.ndarray
        Every numeric (integer or float), non-empty variable of at most 2 dimensions; text, cells, logicals
        and empty variables are left out.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    ValueError
        If scipy cannot read the file as a MATLAB file (v4-v7).
    fogbook._extras.MissingExtraError
        If the file is v7.3 (HDF5) and h5py is not installed.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no such file: {p}")
    import scipy.io  # lazy: 0.3 s import, only for .mat files (scipy is a core dependency)
    try:
        tree = scipy.io.loadmat(p, simplify_cells=True)
    except NotImplementedError:                          # "Please use HDF reader for matlab v7.3 files"
        return _hdf5_variables(p)
    except (ValueError, TypeError, OSError) as exc:
        raise ValueError(f"{p.name}: not a MATLAB .mat file scipy can read ({exc})") from None
    return _flatten(tree)


def _axis_names(name: str, k: int) -> list[str]:
    if k == 1:
        return [name]
    if k == 3:
        return [f"{name}_{a}" for a in "xyz"]
    return [f"{name}_{j}" for j in range(k)]


def _samples_first(name: str, arr: np.ndarray, n: int) -> np.ndarray | None:
    """``arr`` as (n,) or (n, k) with samples along the first axis, or None when no axis has n samples."""
    if arr.ndim == 1:
        return arr if arr.shape[0] == n else None
    if arr.shape[0] == n:
        return arr
    if arr.shape[1] == n:
        return arr.T
    return None


def read_mat_imu(path: str | os.PathLike, fs: float | None = None, kind: str = "rate", *,
                 variables: Sequence[str] | None = None, names: Sequence[str] | None = None,
                 unit: str | None = None, units=None, scale: float = 1.0, columns=None,
                 time="auto") -> CsvRecord:
    """Read the IMU samples of a MATLAB ``.mat`` file into a record (SI, units carried).

    Parameters
    ----------
    path : str or os.PathLike
        The .mat file (v4-v7; v7.3 needs h5py, the ``hdf5`` extra).
    variables : sequence of str, optional
        The variables that hold the samples, in column order (default: every numeric variable
        with the most samples); a vector is one column, an (n, k) or (k, n) matrix k columns.
    names : sequence of str, optional
        New names of the table's columns (for a bare matrix such as ``imu``: its columns would
        otherwise be ``imu_0`` ... ``imu_6``).
    fs, kind, unit, units, scale, columns, time : optional
        As :func:`fogbook.data.read_imu_csv` (units per kind by the columns' names: ``gyro_*``, ``acc_*``; a
        time column ``t``, ``time``, ``t_ms`` ...). Without ``fs`` and without a time column, a scalar
        variable ``fs`` (or ``dt``) of the file is used.

    Returns
    -------
    fogbook.data.CsvRecord
        The samples as rates in SI with their units and kinds, the time stamps ``t`` (s) and ``fs``; the
        file's own ``fs``/``dt`` (or the given ``fs``) is kept as ``fs_declared``.

    Raises
    ------
    ValueError
        If a requested variable is not in the file, the file has no numeric array, a chosen variable has no
        axis of the record's n samples, ``names`` does not give one name per column, or the table fails the
        checks of :func:`table_record`.
    FileNotFoundError
        If ``path`` is not a file.

    Examples
    --------
    >>> rec = read_mat_imu("turntable.mat", units={"gyro": "deg/s", "accel": "g"})   # doctest: +SKIP
    """
    p = Path(path)
    found = mat_variables(p)
    arrays = {k: v for k, v in found.items() if v.ndim >= 1 and v.size > 1}
    if variables is not None:
        missing = [v for v in variables if v not in arrays]
        if missing:
            raise ValueError(f"{p.name}: no numeric variable {missing[0]!r}; it has {sorted(arrays)}")
        chosen = list(variables)
        n = max(max(arrays[v].shape) for v in chosen)
    else:
        if not arrays:
            raise ValueError(f"{p.name}: no numeric array in the file (variables: {sorted(found) or 'none'})")
        n = max(max(a.shape) for a in arrays.values())
        chosen = [k for k, a in arrays.items() if _samples_first(k, a, n) is not None]
    cols, col_names = [], []
    for v in chosen:
        arr = _samples_first(v, arrays[v], n)
        if arr is None:
            raise ValueError(f"{p.name}: variable {v!r} of shape {arrays[v].shape} has no axis of {n} samples "
                             f"(the longest of {list(chosen)})")
        arr = arr.reshape(n, -1)
        cols.append(arr.astype(float))
        col_names += _axis_names(v, arr.shape[1])
    table = np.hstack(cols)
    if names is not None:
        if len(names) != table.shape[1]:
            raise ValueError(f"names gives {len(names)} names for {table.shape[1]} columns ({col_names})")
        col_names = list(names)
    fs_file = None
    scalars = {k: float(v) for k, v in found.items() if v.ndim == 0}
    for key in _FS_NAMES:
        if key in scalars and scalars[key] > 0:
            fs_file = scalars[key]
            break
    else:
        for key in _DT_NAMES:
            if key in scalars and scalars[key] > 0:
                fs_file = 1.0 / scalars[key]
                break
    has_time = time is not None and time_column(col_names, time, table[:, 0] if time == "auto" else None) is not None
    use_fs = fs if fs is not None else (None if has_time else fs_file)
    return table_record(col_names, table, fs=use_fs, kind=kind, unit=unit, units=units, scale=scale,
                        columns=columns, time=time, source=f"MAT file {p.name}",
                        fs_declared=fs if fs is not None else fs_file)


# ----------------------------------------------------------------------------- ROS bags
def _bag_path(p: Path) -> Path:
    """What rosbags opens: a ROS 1 .bag file, or a ROS 2 bag's folder (given the folder or a file in it)."""
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise ValueError(f"{p.name}: a folder that is not a ROS 2 bag (no metadata.yaml)")
        return p
    if not p.is_file():
        raise FileNotFoundError(f"no such file: {p}")
    if p.suffix.lower() in (".db3", ".mcap") and (p.parent / "metadata.yaml").is_file():
        return p.parent
    return p


def _reader(p: Path):
    highlevel = import_optional("rosbags.highlevel", "rosbag", f"{p.name}, a ROS bag,")
    typesys = import_optional("rosbags.typesys", "rosbag", f"{p.name}, a ROS bag,")
    # message definitions: a ROS 1 bag carries its own; a ROS 2 bag without them is read with Humble's
    return highlevel.AnyReader([_bag_path(p)], default_typestore=typesys.get_typestore(typesys.Stores.ROS2_HUMBLE))


def rosbag_imu_topics(path: str | os.PathLike) -> dict[str, int]:
    """The ``sensor_msgs/Imu`` topics of a ROS bag and how many messages each holds.

    Parameters
    ----------
    path : str or os.PathLike
        A ROS 1 ``.bag`` file, or a ROS 2 bag (its folder, or the ``.db3`` / ``.mcap`` file in it).

    Returns
    -------
    dict of str to int
        Topic name -> number of ``sensor_msgs/Imu`` messages on it (empty when the bag has none).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If ``path`` is a folder that is not a ROS 2 bag.
    fogbook._extras.MissingExtraError
        If the ``rosbags`` package (the ``rosbag`` extra) is not installed.
    """
    p = Path(path)
    with _reader(p) as reader:
        out: dict[str, int] = {}
        for c in reader.connections:
            if c.msgtype == _ROS_IMU_TYPE:
                out[c.topic] = out.get(c.topic, 0) + int(c.msgcount)
    return out


def read_rosbag_imu(path: str | os.PathLike, topic: str | None = None, *, fs: float | None = None,
                    time: str = "auto", columns=None) -> CsvRecord:
    """Read the ``sensor_msgs/Imu`` messages of one topic of a ROS 1 or ROS 2 bag into a record.

    Parameters
    ----------
    path : str or os.PathLike
        A ROS 1 ``.bag`` file, or a ROS 2 bag (its folder, or the ``.db3`` / ``.mcap`` file in it).
    topic : str, optional
        The IMU topic (default: the bag's only ``sensor_msgs/Imu`` topic).
    fs : float, optional
        Sampling rate in Hz (default: from the time stamps, as for a CSV file's time column).
    time : {"auto", "header", "receive"}, optional
        "header" (the messages' header stamps, the driver's sample times), "receive" (when the bag
        recorded each message), or "auto" (default): the header stamps unless they are empty or do not
        increase.
    columns : sequence of int or str, optional
        The columns to keep, by name or number (default all: :data:`ROS_IMU_NAMES`).

    Returns
    -------
    fogbook.data.CsvRecord
        Gyro columns in rad/s, accelerometer columns in m/s^2 (ROS's units), ``t`` in seconds (the stamps
        as recorded, epoch time for a live system) and ``time_name`` saying which stamps they are.

    Raises
    ------
    ValueError
        If ``time`` is not one of the choices, the bag has no ``sensor_msgs/Imu`` topic, ``topic`` is None
        and the bag has several, ``topic`` is not one of its IMU topics, the topic has fewer than 2
        messages, a folder is not a ROS 2 bag, or the table fails the checks of :func:`table_record`.
    FileNotFoundError
        If ``path`` does not exist.
    fogbook._extras.MissingExtraError
        If the ``rosbags`` package (the ``rosbag`` extra) is not installed.
    """
    p = Path(path)
    check_choice(time, "time", ("auto", "header", "receive"))
    with _reader(p) as reader:
        conns = [c for c in reader.connections if c.msgtype == _ROS_IMU_TYPE]
        topics = sorted({c.topic for c in conns})
        if not topics:
            others = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
            raise ValueError(f"{p.name}: no sensor_msgs/Imu topic in the bag (it has {others or 'no topics'})")
        if topic is None:
            if len(topics) > 1:
                raise ValueError(f"{p.name}: {len(topics)} IMU topics {topics}; name one (topic=..., "
                                 "--topic in fogbook analyse)")
            topic = topics[0]
        elif topic not in topics:
            raise ValueError(f"{p.name}: no IMU topic {topic!r}; its IMU topics are {topics}")
        conns = [c for c in conns if c.topic == topic]
        n = sum(int(c.msgcount) for c in conns)
        stamps, recv, values = np.empty(n), np.empty(n), np.empty((n, 6))
        k = 0
        for conn, recorded, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            stamps[k] = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            recv[k] = 1e-9 * recorded
            w, a = m.angular_velocity, m.linear_acceleration
            values[k] = (w.x, w.y, w.z, a.x, a.y, a.z)
            k += 1
    stamps, recv, values = stamps[:k], recv[:k], values[:k]
    if k < 2:
        raise ValueError(f"{p.name}: topic {topic!r} has {k} IMU message(s); needs at least 2")
    if time == "auto":
        time = "header" if np.all(np.diff(stamps) > 0) else "receive"
    t = stamps if time == "header" else recv
    name = "header.stamp" if time == "header" else "receive time"
    keep = None if columns is None else [ROS_IMU_NAMES[k] for k in _select(ROS_IMU_NAMES, columns)]
    return table_record((name,) + ROS_IMU_NAMES, np.column_stack([t, values]), fs=fs, columns=keep, time=name,
                        units={"gyro": "rad/s", "accel": "m/s^2"}, source=f"ROS bag {p.name}")
