"""Classroom deployment: the cross-platform entry point, the offline wheelhouse list, conda's environment.yml.

``tools/run.py`` is what Windows runs (``python tools/run.py test``) and what ``tools/run.sh`` calls on
Linux/macOS, so both quick-start jobs are exercised here through that same Python code path.
"""
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent


def load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


run = load("run")
wheelhouse = load("wheelhouse")


def test_venv_python_per_platform(tmp_path):
    assert run.venv_python(tmp_path, windows=True) == tmp_path / "Scripts/python.exe"
    assert run.venv_python(tmp_path, windows=False) == tmp_path / "bin/python"


def test_commands_of_both_jobs(tmp_path):
    py = tmp_path / "python"
    assert run.command("test", ["-k", "x"], py) == [str(py), "-m", "pytest", "-n", "2", "-k", "x"]
    assert run.command("reproduce", ["--only", "02"], py) == [str(py), "-m", "fogbook", "reproduce", "--only", "02"]
    # no selection: everything but the browser and wheel tests on two workers, the browser tests alone,
    # then the built wheel on its own (it runs the library tests on two workers of its own)
    assert run.commands("test", [], py) == [
        [str(py), "-m", "pytest", "-n", "2", "-m", "not browser and not wheel", "--library-tests-in-wheel"],
        [str(py), "-m", "pytest", "-p", "no:xdist", "-m", "browser", "tests/browser"],
        [str(py), "-m", "pytest", "-p", "no:xdist", "-m", "wheel", "tests/test_wheel.py"]]
    assert run.commands("test", ["-k", "x"], py) == [run.command("test", ["-k", "x"], py)]
    assert run.commands("reproduce", [], py) == [run.command("reproduce", [], py)]
    with pytest.raises(ValueError, match="job must be"):
        run.command("build", [], py)


def test_unknown_job_prints_usage_and_exits_2(capsys):
    assert run.main([]) == 2 and run.main(["deploy"]) == 2
    assert "usage: python tools/run.py" in capsys.readouterr().err


def test_install_stamp_logic(tmp_path):
    pyproject = tmp_path / "pyproject.toml"
    pyproject.write_text("[project]\n")
    assert run.needs_install(tmp_path, pyproject, "notebooks,test")
    run.record_install(tmp_path, "notebooks,test")
    os.utime(pyproject, (1, 1))
    assert not run.needs_install(tmp_path, pyproject, "notebooks,test")
    assert not run.needs_install(tmp_path, pyproject, "test")          # fewer extras: nothing to do
    os.utime(pyproject, None)                                          # pyproject.toml edited since
    os.utime(tmp_path / run.STAMP_NAME, (1, 1))
    assert run.needs_install(tmp_path, pyproject, "notebooks,test")


def test_a_stamp_without_extras_means_reinstall(tmp_path):
    """A stamp from before the extras were recorded (an empty file) records none: install once more."""
    pyproject = tmp_path / "pyproject.toml"
    pyproject.write_text("[project]\n")
    os.utime(pyproject, (1, 1))
    (tmp_path / run.STAMP_NAME).touch()
    assert run.installed_extras(tmp_path) == set()
    assert run.needs_install(tmp_path, pyproject, "notebooks,test")


def test_extras_from_environment(monkeypatch):
    monkeypatch.setenv("FOGBOOK_EXTRAS", "course, test")
    assert run.extras() == "notebooks,test,course"
    monkeypatch.delenv("FOGBOOK_EXTRAS")
    assert run.extras() == "notebooks,test"


def test_extras_asked_for_later_are_installed_into_an_existing_venv(tmp_path, monkeypatch):
    """FOGBOOK_EXTRAS=course once .venv exists: the new extra is installed (it used to be ignored), the
    extras installed before are kept, and the stamp then records them all; asking again does nothing."""
    pyproject = tmp_path / "pyproject.toml"
    pyproject.write_text("[project]\n")
    os.utime(pyproject, (1, 1))
    venv = tmp_path / "venv"
    python = run.venv_python(venv)
    python.parent.mkdir(parents=True)
    python.touch()                                                     # an existing environment
    run.record_install(venv, "notebooks,test,browser")
    calls = []
    monkeypatch.setattr(run.subprocess, "run", lambda cmd, **kw: calls.append(cmd))
    monkeypatch.setenv("FOGBOOK_EXTRAS", "course")
    run.ensure_environment(venv, pyproject)
    (pip,) = calls
    assert pip[-1] == ".[notebooks,test,course,browser]"
    assert run.installed_extras(venv) == {"notebooks", "test", "course", "browser"}
    run.ensure_environment(venv, pyproject)
    assert len(calls) == 1                                             # recorded: no second install


def test_the_shell_wrapper_only_calls_run_py():
    text = (ROOT / "tools" / "run.sh").read_text()
    commands = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    assert commands[-1].strip() == 'exec "${PYTHON:-python3}" tools/run.py "$@"'


def test_run_py_test_job_end_to_end():
    """The Windows code path, really run: run.py reuses .venv and runs pytest (a tiny selection)."""
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "run.py"), "test", "tests/test_units.py", "-q",
                          "-p", "no:cacheprovider", "-k", "round_trip"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert re.search(r"\d+ passed", out.stdout)


def test_run_py_reproduce_job_end_to_end(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "run.py"), "reproduce", "--only", "00",
                          "--build", str(tmp_path / "build")], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert (tmp_path / "build" / "index.html").is_file()


# ---------------------------------------------------------------- offline wheelhouse
def test_wheelhouse_list_is_pyprojects():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = wheelhouse.requirements(("test",))
    assert set(reqs) == set(project["dependencies"]) | set(project["optional-dependencies"]["test"])
    optional = project["optional-dependencies"]
    assert set(wheelhouse.requirements()) == set(project["dependencies"]) | set(optional["notebooks"]) | set(
        optional["test"])                                   # the default: what tools/run.py installs
    assert "nbgrader>=0.9" in wheelhouse.requirements(("test", "course"))
    with pytest.raises(ValueError, match="not defined"):
        wheelhouse.requirements(("gpu",))


def test_wheelhouse_download_command(tmp_path):
    cmd = wheelhouse.download_command(tmp_path / "wh", ["numpy>=1.24"])
    assert cmd[1:4] == ["-m", "pip", "download"] and "--only-binary=:all:" in cmd and cmd[-1] == "numpy>=1.24"
    assert cmd[cmd.index("-d") + 1] == str(tmp_path / "wh")


def test_environment_md_documents_the_offline_install():
    text = (ROOT / "environment.md").read_text(encoding="utf-8")
    assert "tools/wheelhouse.py download" in text and "--no-index --find-links" in text


# ---------------------------------------------------------------- conda
def _name(req):
    return re.split(r"[<>=!~ ]", req, maxsplit=1)[0].lower()


def test_environment_yml_holds_every_dependency():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    text = (ROOT / "environment.yml").read_text()
    listed = {_name(m) for m in re.findall(r"^\s*-\s+([A-Za-z][\w.-]*[^\n]*)$", text, re.M)}
    optional = project["optional-dependencies"]
    for req in project["dependencies"] + optional["notebooks"] + optional["test"]:
        assert _name(req) in listed, f"{req} missing from environment.yml"
    assert "- -e ." in text
