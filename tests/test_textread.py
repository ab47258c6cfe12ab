"""The fast text-table path (fogbook._textread) against a plain line-by-line reader.

The reference reads every data line with ``str.split`` and ``float`` and raises at the first bad line,
naming it, as fogbook.data's readers do. The fast path must give the same rows bit for bit (numpy's
parser and Python's ``float`` both round correctly) or the same error, whatever the line endings, comment
and blank lines, block boundaries (blocks of a few characters cut lines everywhere), and whatever numpy
reads differently from Python (``1_000``, non-breaking spaces, NaN): those lines go to the reference.
Every test here runs with each engine, numpy's ``loadtxt`` and (when installed) pandas' C reader.
"""
from __future__ import annotations

import random

import numpy as np
import pytest

from fogbook import _textread as T
from fogbook.data import read_imu_csv, text_to_columns


@pytest.fixture(params=["numpy", "pandas"], autouse=True)
def engine(request, monkeypatch):
    if request.param == "pandas":
        pytest.importorskip("pandas", reason="pandas (the fastcsv extra) is the optional engine")
    monkeypatch.setattr(T, "ENGINE", request.param)
    return request.param


def reference_rows(n_cols, delimiter, want=None):
    want = list(range(n_cols)) if want is None else list(want)

    def parse(lines, linenos):
        rows = []
        for lineno, ln in zip(linenos, lines):
            cells = [c.strip() for c in (ln.split(delimiter) if delimiter else ln.split())]
            if len(cells) != n_cols:
                raise ValueError(f"line {lineno}: expected {n_cols} columns, got {len(cells)}")
            try:
                row = [float(cells[k]) for k in want]
            except ValueError:
                raise ValueError(f"line {lineno}: not a number") from None
            if not np.all(np.isfinite(row)):
                raise ValueError(f"line {lineno}: NaN or inf")
            rows.append(row)
        return np.array(rows, dtype=float).reshape(len(rows), len(want))
    return parse


def _data_lines(text):
    import io
    out = [(k, raw) for k, raw in enumerate(io.StringIO(text, newline=None), 1)
           if raw.strip() and not raw.lstrip().startswith("#")]
    return [k for k, _ in out], [raw for _, raw in out]


def expected(text, n_cols, delimiter, header, want=None):
    linenos, lines = _data_lines(text)
    if header:
        linenos, lines = linenos[1:], lines[1:]
    try:
        return reference_rows(n_cols, delimiter, want)(lines, linenos)
    except ValueError as exc:
        return str(exc)


def fast(path, text, n_cols, delimiter, header, want=None, block=None):
    _, lines = _data_lines(text)
    first_row = lines[1 if header else 0] if len(lines) > (1 if header else 0) else ""
    want = list(range(n_cols)) if want is None else want
    parse = reference_rows(n_cols, delimiter, want)
    try:
        if block is None:
            return T.read_rows(path, first_row, n_cols, delimiter, want, ".", parse)
        parts = [r for r, _ in T.iter_rows(path, first_row, n_cols, delimiter, want, ".", parse, block_chars=block)]
        return np.concatenate(parts) if parts else np.empty((0, len(want)))
    except ValueError as exc:
        return str(exc)


def same(a, b):
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return a.shape == b.shape and a.tobytes() == b.tobytes()


CASES = {
    "plain": ("t,x,y\n0,1.5,-2\n0.01,3e-3,4\n0.02,5,6\n", 3, ",", True),
    "crlf, comments, blanks": ("# a\r\n\r\nt,x\r\n0,1\r\n# mid\r\n\r\n1,2\r\n2,3", 2, ",", True),
    "lone CR": ("1 2\r3 4\r5 6\r", 2, None, False),
    "whitespace runs and tabs": ("  1\t 2   3\n4 5 6 \n\t7 8 9\n", 3, None, False),
    "underscore and nbsp (Python reads them, numpy not)": ("a;b\n1_0;2\n3\xa0;4\n", 2, ";", True),
    "trailing comment is not a number": ("1,2\n3,4 # x\n", 2, ",", False),
    "wrong column count": ("1,2\n3,4\n5,6,7\n8,9\n", 2, ",", False),
    "compensating column counts": ("1,2\n3,4,5\n6\n7,8\n", 2, ",", False),
    "nan": ("1,2\n3,nan\n", 2, ",", False),
    "overflow to inf": ("1,2\n3,1e999\n", 2, ",", False),
    "empty field": ("1,2\n3,\n", 2, ",", False),
    "text": ("1,2\n3,x\n", 2, ",", False),
    "one column": ("g\n1\n2\n3\n", 1, ",", True),
    "header only": ("a,b\n", 2, ",", True),
}


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("block", [None, 1, 5, 64, T.BLOCK_CHARS])
def test_fast_path_equals_the_line_by_line_reader(tmp_path, name, block):
    text, n_cols, delimiter, header = CASES[name]
    path = tmp_path / "t.txt"
    path.write_bytes(text.encode("utf-8"))
    assert same(fast(path, text, n_cols, delimiter, header, block=block), expected(text, n_cols, delimiter, header))


def test_columns_not_read_may_hold_text(tmp_path):
    text = "time,x,y\n2024-01-01T00:00:00,1,2\n2024-01-01T00:00:01,3,4\n"
    path = tmp_path / "t.csv"
    path.write_text(text)
    got = fast(path, text, 3, ",", True, want=[1, 2])
    assert same(got, np.array([[1.0, 2.0], [3.0, 4.0]]))


def test_every_number_rounds_as_python_float(tmp_path):
    """Shortest-repr and 10-digit numbers over 18 decades read bit for bit as ``float`` reads them: pandas
    before 3.1 rounds some of them an ulp off unless asked for its exact parser (seen with pandas 2.3.3 and
    3.0.0 in the version matrix, ``tools/matrix.py``)."""
    rng = np.random.default_rng(26)
    values = rng.standard_normal((3000, 3)) * 10.0 ** rng.integers(-12, 6, (3000, 3))
    for text in ("\n".join(",".join(repr(float(v)) for v in row) for row in values) + "\n",
                 "\n".join(",".join(f"{v:.9e}" for v in row) for row in values) + "\n"):
        path = tmp_path / "n.csv"
        path.write_text(text)
        want = np.array([[float(c) for c in line.split(",")] for line in text.splitlines()])
        assert same(fast(path, text, 3, ",", False), want)


def test_random_tables(tmp_path, engine):
    """Hundreds of seeded tables mixing every case above, in blocks that cut lines anywhere."""
    rnd = random.Random(22)
    cells_ok = ["1.5", "-2", "3e-3", " 4 ", "+.5", "1_0", "7\xa0", "1E5", "12"]
    cells_bad = ["nan", "inf", "x", "", "1e999", "0x1"]
    path = tmp_path / "r.txt"
    for trial in range(400 if engine == "numpy" else 150):      # pandas costs ~3 ms a call, even on 10 lines
        delimiter = rnd.choice([",", ";", "\t", None])
        sep = delimiter or rnd.choice([" ", "  ", "\t"])
        n_cols = rnd.randint(1, 4)
        header = rnd.random() < 0.5
        lines = ["# comment"] if rnd.random() < 0.3 else []
        if header:
            lines.append(sep.join(f"c{k}" for k in range(n_cols)))
        for _ in range(rnd.randint(1, 30)):
            u = rnd.random()
            if u < 0.05:
                lines.append("")
            elif u < 0.08:
                lines.append("# note")
            else:
                k = n_cols + (rnd.choice([-1, 1]) if rnd.random() < 0.03 else 0)
                lines.append(sep.join(rnd.choice(cells_bad) if rnd.random() < 0.01 else
                                      rnd.choice(cells_ok) if rnd.random() < 0.2 else f"{rnd.uniform(-9, 9):.17g}"
                                      for _ in range(max(k, 1))))
        eol = rnd.choice(["\n", "\r\n", "\r"])
        text = eol.join(lines) + (eol if rnd.random() < 0.8 else "")
        path.write_bytes(text.encode("utf-8"))
        want = expected(text, n_cols, delimiter, header)
        for block in (None, rnd.randint(1, 40), T.BLOCK_CHARS):
            assert same(fast(path, text, n_cols, delimiter, header, block=block), want), (trial, block, text)


def test_first_row_must_be_where_it_was(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("a,b\n1,2\n3,4\n")
    with pytest.raises(ValueError, match="first data row is not where it was"):
        T.read_rows(path, "9,9\n", 2, ",", [0, 1], ".", reference_rows(2, ","))


# ------------------------------------------------------------------ through fogbook.data's readers
@pytest.fixture(scope="module")
def long_csv(tmp_path_factory):
    """120 000 rows (three blocks of the streaming reader), a comment line in the middle."""
    rng = np.random.default_rng(5)
    table = np.column_stack([np.arange(120_000) / 100.0, rng.standard_normal((120_000, 3))])
    path = tmp_path_factory.mktemp("long") / "long.csv"
    lines = ["t,gx,gy,gz"] + [",".join(repr(float(v)) for v in row) for row in table]
    lines.insert(60_001, "# the operator touched the table here")
    path.write_text("\n".join(lines) + "\n")
    return path, table


def test_a_long_record_reads_exactly(long_csv, tmp_path):
    path, table = long_csv
    rec = read_imu_csv(path, fs=100.0, unit="rad/s")
    assert np.array_equal(rec.t, table[:, 0]) and np.array_equal(rec.rates, table[:, 1:])
    cf = text_to_columns(path, tmp_path / "c.f64", delimiter=",")
    assert cf.n_rows == table.shape[0] and np.array_equal(cf.column(2), table[:, 2])


def test_a_malformed_line_deep_in_a_long_record_is_named(long_csv, tmp_path):
    path, _ = long_csv
    lines = path.read_text().splitlines()
    lines[100_000] = lines[100_000].replace(",", ";", 1)          # line 100 001 of the file
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"line 100001: expected 4 columns, got 3"):
        read_imu_csv(bad, fs=100.0, unit="rad/s")
    with pytest.raises(ValueError, match=r"line 100001: expected 4 columns, got 3"):
        text_to_columns(bad, tmp_path / "c.f64", delimiter=",")


@pytest.mark.parametrize("version, option", [("2.2.2", {"float_precision": "round_trip"}),
                                             ("3.0.0", {"float_precision": "round_trip"}),
                                             ("3.1.0rc1", {}), ("3.1.2", {}), ("4.0.0.dev0+12.g1234", {})])
def test_pandas_is_asked_for_its_exact_parser_before_3_1(version, option):
    class FakePandas:
        __version__ = version
    assert T._exact_float_option(FakePandas) == option
