"""The files fogbook reads at run time: one copy in the repository, found inside an installed package first.

``fogbook.data.resource(name)`` returns the installed package's copy (``fogbook/_packaged/<name>``, written by
the build backend ``tools/packaging/fogbook_build.py``) when there is one, else the checkout's file, else raises
naming the command that gets a checkout. Here the installed copy is simulated by pointing ``PACKAGED_DIR`` at a
temporary folder; ``tests/test_wheel.py`` checks the real wheel.
"""
from __future__ import annotations

import ast
import fnmatch
import json
import subprocess
import sys
from pathlib import Path

import pytest

from fogbook import data
from fogbook.book import glossary, paths

ROOT = Path(__file__).resolve().parents[1]


_BACKEND_PROBE = r"""
import importlib.util, json, sys
from pathlib import Path
spec = importlib.util.spec_from_file_location("fogbook_build", sys.argv[1])
backend = importlib.util.module_from_spec(spec)
spec.loader.exec_module(backend)
out = {"shipped": [p.as_posix() for p in backend.shipped_files(Path(sys.argv[2]))], "patterns": list(backend.SHIPPED)}
try:
    backend.shipped_files(Path(sys.argv[3]))
    out["empty_folder"] = ""
except FileNotFoundError as exc:
    out["empty_folder"] = str(exc)
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def backend(tmp_path_factory):
    """What the build backend (tools/packaging/fogbook_build.py) ships from this checkout and from an empty
    folder, asked in a fresh interpreter as pip's isolated build asks it: in this process another test may have
    imported the standard library's distutils, which setuptools' own copy refuses to replace on Python 3.10."""
    empty = tmp_path_factory.mktemp("empty")
    run = subprocess.run([sys.executable, "-c", _BACKEND_PROBE, str(ROOT / "tools" / "packaging" / "fogbook_build.py"),
                          str(ROOT), str(empty)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_a_checkout_reads_its_own_files():
    assert not data.PACKAGED_DIR.exists(), "an editable install must not hold fogbook/_packaged (the build's copy)"
    assert data.resource("data/glossary.csv") == ROOT / "data" / "glossary.csv"
    assert paths.exercise_folder() == ROOT / "notebooks" / "exercises"
    assert data.DATA_DIR == ROOT / "data"


def test_the_installed_copy_comes_first(tmp_path, monkeypatch):
    copy = tmp_path / "data" / "glossary.csv"
    copy.parent.mkdir()
    copy.write_bytes((ROOT / "data" / "glossary.csv").read_bytes())
    monkeypatch.setattr(data, "PACKAGED_DIR", tmp_path)
    assert glossary.glossary_path() == copy
    assert len(glossary.load_glossary()) == len(glossary.load_glossary(ROOT / "data" / "glossary.csv"))
    assert data.resource("notebooks/exercises") == ROOT / "notebooks" / "exercises"   # not in the copy: checkout


def test_a_file_in_neither_place_names_the_checkout_command(tmp_path, monkeypatch):
    monkeypatch.setattr(data, "PACKAGED_DIR", tmp_path / "pkg")
    monkeypatch.setattr(data, "CHECKOUT_DIR", tmp_path / "site-packages")
    with pytest.raises(FileNotFoundError, match="git clone") as info:
        paths.exercise_folder()
    assert "notebooks/exercises" in str(info.value)


@pytest.mark.parametrize("name, error", [(3, TypeError), ("", ValueError), ("/etc/passwd", ValueError),
                                         ("data/../../secret", ValueError)])
def test_resource_rejects_names_outside_the_repository(name, error):
    with pytest.raises(error, match="name must be"):
        data.resource(name)


def test_the_psins_record_missing_says_how_to_point_at_it(tmp_path, monkeypatch):
    monkeypatch.setattr(data, "DATA_DIR", tmp_path)
    monkeypatch.delenv("FOGBOOK_PSINS", raising=False)
    with pytest.raises(FileNotFoundError, match="FOGBOOK_PSINS") as info:
        data.read_psins_imu()
    assert "git clone" in str(info.value)


def _resource_names() -> set[str]:
    """Every literal repository path the package asks :func:`fogbook.data.resource` for."""
    names = set()
    for path in (ROOT / "fogbook").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", None)) == "resource"
                    and node.args and isinstance(node.args[0], ast.Constant)):
                names.add(node.args[0].value)
    return names


def test_the_build_ships_every_file_the_package_asks_for(backend):
    shipped = backend["shipped"]
    asked = _resource_names()
    assert {"data/glossary.csv", "notebooks/exercises", "data"} <= asked
    for name in asked:          # a file itself, or a folder the shipped files lie in
        assert name in shipped or any(s.startswith(name + "/") for s in shipped), f"{name} is not in the wheel"
    for needed in ("data/psins/lasergyro.imu", "data/psins/README.md", "data/examples/fog_static_10hz.csv"):
        assert needed in shipped


def test_the_shipped_globs_each_match_a_file_and_a_lost_one_stops_the_build(backend):
    for pattern in backend["patterns"]:
        assert [p for p in ROOT.glob(pattern) if p.is_file()], pattern
    assert not [p for p in backend["shipped"] if fnmatch.fnmatch(p.rsplit("/", 1)[-1], "*.py[co]")]
    assert "matches no file" in backend["empty_folder"]


def test_wheel_stage_and_checkout_stage_split_the_tests_without_gap():
    """Every library test runs in exactly one stage of ``tools/run.py test``: a test the wheel stage leaves out
    (it needs a checkout, the notebook stack ...) stays in the checkout's stage."""
    from wheel_scope import runs_in_wheel_stage

    assert runs_in_wheel_stage("tests/test_allan.py::test_white_noise_slope")
    assert not runs_in_wheel_stage("tests/test_reproduce.py::test_x")            # needs the notebook stack
    assert not runs_in_wheel_stage("tests/test_course.py::test_slides_are_reveal_js")   # one test of a file
    assert runs_in_wheel_stage("tests/test_course.py::test_release_strips")
    assert not runs_in_wheel_stage("tests/browser/test_lab.py::test_x")
    assert not runs_in_wheel_stage("tests/test_wheel.py::test_library_tests_pass_against_the_installed_wheel")
    assert not runs_in_wheel_stage("notebooks/02-Allan-Variance.ipynb::Cell 3")
