"""Start-up and the core install (issue 22, item 5).

* ``fogbook --help`` and ``fogbook analyse --help`` import nothing heavy: read from ``python -X importtime``
  (which modules were imported, not how long they took: timings are for ``benchmarks/bench_startup.py``).
* The core install (``pip install fogbook``, no extras) is simulated by hiding the notebook stack from a
  fresh interpreter (``sys.modules[name] = None``, what Python does for a package that is not there):
  ``fogbook analyse`` still works with figures, every module up to viz still imports, and what needs the
  stack raises an ``ImportError`` naming the ``notebooks`` extra.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

#: never imported at start-up: the numerical stack beyond numpy, and the notebook stack
HEAVY = ("scipy", "matplotlib", "filterpy", "control", "ipywidgets", "IPython", "nbformat", "nbclient", "nbconvert",
         "jupyter_client", "ipykernel", "mistune", "fogbook.allan", "fogbook.book.analyse", "fogbook.viz")

#: the notebook stack as a core install lacks it (the `notebooks` extra and what it brings)
NOTEBOOK_STACK = ("ipywidgets", "IPython", "ipykernel", "jupyter_client", "jupyter_core", "jupyterlab",
                  "jupyter_server", "jupyter_server_mathjax", "nbformat", "nbclient", "nbconvert", "nbval",
                  "mistune", "traitlets", "widgetsnbextension", "jupyterlab_widgets")


def _env() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    return env


def imported_at_startup(*args: str) -> list[str]:
    """Module names ``python -m fogbook ARGS`` imports (from ``-X importtime``)."""
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "fogbook", *args], capture_output=True,
                         text=True, cwd=ROOT, env=_env())
    assert out.returncode == 0, out.stderr[-2000:]
    names = []
    for line in out.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            name = line.rsplit("|", 1)[1].strip()
            if name != "imported package":
                names.append(name)
    return names


@pytest.mark.parametrize("args", [("--help",), ("analyse", "--help"), ("claims", "--help"), ("reproduce", "--help")])
def test_help_imports_nothing_heavy(args):
    names = imported_at_startup(*args)
    assert "fogbook.book.cli" in names                       # the parse really went through the CLI
    heavy = sorted({n for n in names if any(n == h or n.startswith(h + ".") for h in HEAVY)})
    assert not heavy, f"`fogbook {' '.join(args)}` imports {heavy} before it parses an argument"


def _run_without_notebook_stack(code: str, tmp_path: Path) -> dict:
    prelude = textwrap.dedent(f"""
        import json, sys
        for name in {NOTEBOOK_STACK!r}:
            sys.modules[name] = None          # as if not installed: import fails, find_spec gives None
    """)
    script = tmp_path / "core_install.py"
    script.write_text(prelude + textwrap.dedent(code), encoding="utf-8")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, env=_env())
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_core_install_runs_fogbook_analyse_and_names_the_missing_extra(tmp_path):
    rate = 1e-3 * np.random.default_rng(3).standard_normal((4000, 3))
    np.savetxt(tmp_path / "gyro.csv", rate, delimiter=",", header="gx,gy,gz", comments="")
    result = _run_without_notebook_stack(f"""
        import importlib, pkgutil
        import fogbook
        from fogbook.book import cli
        code = cli.main(["analyse", "gyro.csv", "--fs", "100", "--units", "deg/h", "--out", "out", "--quiet"])
        needs_stack = {{"fogbook.book.nbtools", "fogbook.book.reproduce", "fogbook.book.course"}}
        imported, refused = [], {{}}
        for mod in pkgutil.walk_packages(fogbook.__path__, "fogbook."):
            if mod.name.endswith("__main__"):
                continue
            try:
                importlib.import_module(mod.name)
                imported.append(mod.name)
            except ImportError as exc:
                refused[mod.name] = str(exc)
        from fogbook.viz.allan import AllanExplorer
        import numpy as np
        explorer = AllanExplorer(np.random.default_rng(0).standard_normal(2000), 100.0)
        explorer.static_figure()                       # the figure needs no widget library
        try:
            explorer.widget()
            slider = "built"
        except ImportError as exc:
            slider = str(exc)
        reproduce = cli.main(["reproduce", "--only", "00"])
        print(json.dumps({{"analyse": code, "refused": refused, "needs_stack": sorted(needs_stack),
                          "imported": imported, "slider": slider, "reproduce": reproduce}}))
    """, tmp_path)
    assert result["analyse"] == 0
    assert {p.name for p in (tmp_path / "out").iterdir()} >= {"noise_report.json", "allan.png", "allan.pdf"}
    assert sorted(result["refused"]) == result["needs_stack"], result["refused"]
    for name, message in result["refused"].items():
        assert "pip install 'fogbook[notebooks]'" in message, (name, message)
    assert "fogbook.viz.allan" in result["imported"] and "fogbook.book.analyse" in result["imported"]
    assert "ipywidgets" in result["slider"] and "fogbook[notebooks]" in result["slider"]
    assert result["reproduce"] == 2


def test_a_missing_extra_is_named(monkeypatch):
    from fogbook import _extras

    with pytest.raises(_extras.MissingExtraError, match=r"needs no_such_module_xyz, part of fogbook's optional "
                                                        r"`rosbag` extra: pip install 'fogbook\[rosbag\]'"):
        _extras.import_optional("no_such_module_xyz", "rosbag", "reading a ROS bag")
    with pytest.raises(ValueError, match="unknown extra"):
        _extras.require_modules("gpu", "x", "numpy")
    assert _extras.import_optional("json", "hdf5", "x") is json
