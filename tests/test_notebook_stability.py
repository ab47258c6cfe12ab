"""Check cells print only what every platform prints (issue 26, item 5).

nbval compares each ``nbval-check-output`` cell's output with the stored one, so a figure that depends on the
last bits of floating-point round-off fails on another CPU, Python or numpy release although nothing is wrong
(notebook 12 printed "scale factor -0.00" for a stored "0.00" on Python 3.13, notebook 05 a round-off
"deviation 2e-11" for "7e-11"). The rule (ledger brief, "Notebook rules"): round-off is printed as a bound
("< 1e-9"), never a signed zero, fixed precision at what the claim needs. The static check here reads the
stored outputs of every check cell and flags

* a signed zero: ``-0``, ``-0.000``, ``-0.00e+00`` (a value that rounds to zero from below prints its sign on
  one platform and not on another: print ``round(x, d) + 0.0`` or ``abs``);
* a number below 1e-9 in scientific notation that is not a bound (``< 1e-12``, "below 1e-10", "within 1e-9")
  and not typed in the cell's source: at that size a computed figure is usually round-off.

:data:`EXACT_TINY` lists the check cells whose tiny computed figures are not round-off, each with the reason.
The last test checks the pytest configuration that keeps a notebook's cells on one ``pytest -n 2`` worker.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: (notebook, cell id) -> why its tiny figures are exact computations, not round-off
EXACT_TINY = {
    ("00-Getting-Started.ipynb", "335b8142"): "unit factors: products of exact constants, correctly rounded",
    ("06-Strapdown-Navigation.ipynb", "0b501278"): "the fourth-order truncation error of the velocity update, "
    "1e-12 to 1e-9 m/s against a round-off of about 1e-17 m/s (eps times the 0.05 m/s increment)",
}
SIGNED_ZERO = re.compile(r"(?<![\w.])-0(?:\.0+)?(?:[eE][-+]?\d+)?(?![\d.])")
SCIENTIFIC = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?[eE][-+]?\d+")
#: what, just before a tiny number, makes it a bound rather than a measured figure
BOUND = re.compile(r"(<|<=|≤|below|under|within|at most|than|to|about|order|of order)\s*$", re.IGNORECASE)


def check_cells(path: Path) -> list[tuple[str, str, str]]:
    """``(cell id, source, output text)`` of each ``nbval-check-output`` cell of the notebook at ``path``."""
    cells = []
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] != "code" or "nbval-check-output" not in cell.get("metadata", {}).get("tags", []):
            continue
        text = []
        for out in cell.get("outputs", []):
            text.append("".join(out.get("text", "")))
            text.append("".join(out.get("data", {}).get("text/plain", "")))
        cells.append((cell.get("id", ""), "".join(cell["source"]), "\n".join(text)))
    return cells


def fragile_figures(source: str, output: str) -> list[str]:
    """The signed zeros and the tiny computed figures in one check cell's ``output`` (see the module text)."""
    found = [f"signed zero {m.group()!r} in {line.strip()!r}"
             for line in output.splitlines() for m in SIGNED_ZERO.finditer(line)]
    for line in output.splitlines():
        for m in SCIENTIFIC.finditer(line):
            value = float(m.group())
            if value == 0.0 or abs(value) >= 1e-9 or m.group() in source or BOUND.search(line[:m.start()]):
                continue
            found.append(f"round-off-sized figure {m.group()!r} in {line.strip()!r}")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_check_cells_print_no_platform_dependent_figures(path):
    problems = [f"cell {cell_id}: {p}" for cell_id, source, output in check_cells(path)
                if (path.name, cell_id) not in EXACT_TINY for p in fragile_figures(source, output)]
    assert not problems, ("print round-off as a bound ('< 1e-9') and zeros without a sign (round(x, d) + 0.0):\n"
                          + "\n".join(problems))


def test_exemptions_name_existing_check_cells():
    ids = {(p.name, cell_id) for p in NOTEBOOKS for cell_id, _, _ in check_cells(p)}
    assert set(EXACT_TINY) <= ids, set(EXACT_TINY) - ids


@pytest.mark.parametrize("output, expected", [
    ("scale factor -0.00, bias 0.00", ["signed zero '-0.00'"]),
    ("D adds across  -0.000, along +0.002", ["signed zero '-0.000'"]),
    ("drift -0.00e+00 deg/h", ["signed zero '-0.00e+00'"]),
    ("largest relative deviation 2e-11", ["round-off-sized figure '2e-11'"]),
    ("|phi - exact| = 1.2e-14 rad", ["round-off-sized figure '1.2e-14'"]),
])
def test_the_check_flags_the_fragile_prints(output, expected):
    found = fragile_figures("print(x)", output)
    assert [f.split(" in ")[0] for f in found] == expected


@pytest.mark.parametrize("output", [
    "largest relative deviation < 1e-9",          # a bound
    "attitude difference below 1e-12 rad: True",  # a bound in words
    "seeds 0-399, 10-0.5 s, x = 0.000",           # ranges and an unsigned zero
    "phase 3.05e-07 rad",                          # above the round-off size
    "criterion: at most 1e-10",                    # typed in the source (below)
])
def test_the_check_passes_stable_prints(output):
    assert fragile_figures("at_most(1e-10, why=...)", output) == []


def test_pytest_configuration_distributes_by_scope_and_tolerates_xdist_off():
    pytest.importorskip("nbval", reason="the configuration's addopts name nbval's options")
    addopts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["pytest"]["ini_options"]["addopts"]
    assert "--dist loadscope" in addopts          # `pytest -n 2` keeps a notebook's cells on one worker
    for target in ("tests/test_units.py", "notebooks/00-Getting-Started.ipynb"):
        out = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:xdist", "--collect-only", "-q", target],
                             capture_output=True, text=True, cwd=ROOT)
        assert out.returncode == 0, out.stdout[-1500:] + out.stderr[-1500:]
