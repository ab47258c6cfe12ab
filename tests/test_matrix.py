"""The version matrix job (``tools/matrix.py``, issue 26 item 5): the oldest leg pins each core dependency, and each
requirement of the extras a user installs (``notebooks``, ``fastcsv``), to the lower bound ``pyproject.toml``
declares. The legs themselves are run by hand (environment.md, "The version
matrix"); here only what decides their versions is checked, against ``packaging``'s reading of the same
requirements (an independent PEP 440 / PEP 508 parser)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def matrix():
    sys.path.insert(0, str(ROOT / "tools"))        # matrix.py imports its siblings run.py and wheelhouse.py
    spec = importlib.util.spec_from_file_location("matrix", ROOT / "tools" / "matrix.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["matrix"] = module                 # its dataclass looks its module up there
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.path.remove(str(ROOT / "tools"))
        sys.modules.pop("matrix", None)


def test_pins_are_the_declared_lower_bounds(matrix):
    declared = matrix.declared_dependencies()
    pins = matrix.lower_bound_pins(declared)
    assert len(pins) == len(declared)
    for requirement, pin in zip(declared, pins):
        req = Requirement(requirement)
        name, version = pin.split("==")
        assert name == req.name
        # the pinned version is allowed, and no allowed version lies below it: it is the lower bound
        assert req.specifier.contains(version)
        lowest = min(Version(s.version) for s in req.specifier if s.operator in (">=", "==", "~="))
        assert Version(version) == lowest


@pytest.mark.parametrize("requirement, pin", [
    ("numpy>=2.0", "numpy==2.0"),
    ("control>=0.10.1,<0.11", "control==0.10.1"),
    ("filterpy==2.0.0", "filterpy==2.0.0"),
    ("rosbags~=0.10", "rosbags==0.10"),
    ("h5py >= 3.0 ; python_version >= '3.10'", "h5py==3.0"),
])
def test_pin_of_one_requirement(matrix, requirement, pin):
    assert matrix.lower_bound_pins([requirement]) == [pin]


def test_a_requirement_without_lower_bound_is_refused(matrix):
    with pytest.raises(ValueError, match="declares no lower bound"):
        matrix.lower_bound_pins(["numpy<3"])


def test_legs_name_the_interpreters_and_version_choices(matrix, monkeypatch, tmp_path):
    monkeypatch.setattr(matrix, "MATRIX_DIR", tmp_path)
    legs = matrix.legs({"oldest": "/py310", "newest": "/py313"})
    assert (legs["oldest"].python, legs["newest"].python) == ("/py310", "/py313")
    constraints = tmp_path / "oldest-constraints.txt"
    assert legs["oldest"].pip_args == ("-c", str(constraints))
    assert constraints.read_text().split() == matrix.lower_bound_pins(matrix.declared_dependencies())
    assert "--upgrade" in legs["newest"].pip_args


def test_the_user_facing_extras_are_pinned_and_the_test_tools_are_not(matrix):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    names = {Requirement(r).name for r in matrix.declared_dependencies()}
    for extra in ("notebooks", "fastcsv"):
        assert {Requirement(r).name for r in project["optional-dependencies"][extra]} <= names
    assert {Requirement(r).name for r in project["dependencies"]} <= names
    assert "pytest" not in names and "statsmodels" not in names
    assert set(matrix.PINNED_EXTRAS) <= set(matrix.INSTALLED_EXTRAS)
