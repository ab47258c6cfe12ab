"""Importing fogbook from the folder that holds a clone named ``fogbook`` (issue 22, item 5).

With the clone in ``~/fogbook`` and Python started in ``~``, the clone folder (which has no
``__init__.py``) is a namespace package ``fogbook`` to Python. setuptools' editable install used to
find the real package through an import hook that runs after Python's own search, so the namespace
won and ``from fogbook.data import read_imu_csv`` failed with "cannot import name ... (unknown
location)" (``fogbook.data`` was then the repository's ``data/`` folder). ``pyproject.toml`` now names
the root as the package directory, so the editable install puts the root on ``sys.path`` and the
regular package beats the namespace; a non-editable install always did.
"""
from __future__ import annotations

import importlib.metadata
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

import fogbook

ROOT = Path(__file__).resolve().parents[1]


def test_the_editable_install_puts_the_root_on_sys_path():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert project["tool"]["setuptools"]["package-dir"] == {"": "."}


def test_the_root_adds_no_module_of_its_own_to_sys_path():
    """The root is on sys.path in an editable install: it must hold no importable module but the package."""
    modules = sorted(p.name for p in ROOT.iterdir() if p.suffix in (".py", ".pyc", ".so", ".pth") and p.is_file())
    assert not modules, f"the repository root would add top-level modules {modules} to every environment"
    assert not (ROOT / "__init__.py").exists()


def _hook_style_editable_install() -> bool:
    site = Path(sysconfig.get_paths()["purelib"])
    return any(site.glob("__editable___fogbook_*_finder.py"))


def test_import_from_the_folder_holding_a_clone_named_fogbook(tmp_path):
    try:
        importlib.metadata.distribution("fogbook")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("fogbook is not installed in this interpreter (pip install -e . first)")
    clone = tmp_path / "fogbook"                      # the checkout's layout, under the package's own name
    for folder in ("fogbook", "data/psins", "data/examples", "notebooks", "tests", "tools", "benchmarks"):
        (clone / folder).mkdir(parents=True)
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, clone / name)
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    code = ("from fogbook.data import read_imu_csv; import fogbook, fogbook.data; "
            "print(fogbook.__file__); print(fogbook.data.__file__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    hint = (" (this environment's editable install is of the older, import-hook kind: install again with "
            "`pip install -e .`, which tools/run.py does when pyproject.toml is newer than its stamp)"
            if _hook_style_editable_install() else "")
    assert out.returncode == 0, out.stderr[-1500:] + hint
    package, data = out.stdout.split()
    assert Path(package) == Path(fogbook.__file__) and Path(data).name == "data.py"
