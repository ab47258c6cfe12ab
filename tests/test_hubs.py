"""Hubs and students with no local Python: environment.yml (conda, Binder), the Colab install cell, the
per-notebook links of notebooks/README.md, and environment.md's hub instructions."""
import importlib.util
import re
import shlex
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

yaml = pytest.importorskip("yaml")
ROOT = Path(__file__).resolve().parent.parent


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


hub = _load("hub_links")


def _name(req: str) -> str:
    return re.split(r"[<>=!~ \[]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _listed(env: dict) -> tuple[set[str], list[str]]:
    conda, pip = set(), []
    for dep in env["dependencies"]:
        if isinstance(dep, dict):
            pip += dep["pip"]
        else:
            conda.add(_name(dep))
    return conda | {_name(p) for p in pip if not p.startswith("-")}, pip


@pytest.mark.parametrize("path", ["environment.yml", ".binder/environment.yml"])
def test_environment_yml_parses_and_lists_the_extras(path):
    env = yaml.safe_load((ROOT / path).read_text(encoding="utf-8"))
    assert env["name"] == "fogbook" and "conda-forge" in env["channels"]
    names, _ = _listed(env)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    optional = project["optional-dependencies"]
    for req in project["dependencies"] + optional["notebooks"] + optional["test"] + optional["course"]:
        assert _name(req) in names, f"{req} missing from {path}"


def test_binder_environment_is_the_conda_one_without_the_local_install():
    conda = yaml.safe_load((ROOT / "environment.yml").read_text(encoding="utf-8"))
    binder = yaml.safe_load((ROOT / ".binder/environment.yml").read_text(encoding="utf-8"))
    c_names, c_pip = _listed(conda)
    b_names, b_pip = _listed(binder)
    assert "-e ." in c_pip and "-e ." not in b_pip       # repo2docker installs the file before the checkout
    assert [d for d in conda["dependencies"] if not isinstance(d, dict)] == \
        [d for d in binder["dependencies"] if not isinstance(d, dict)]
    assert [p for p in c_pip if p != "-e ."] == b_pip
    post = (ROOT / ".binder/postBuild").read_text()
    assert "pip install --no-deps -e ." in post


def test_colab_cell_is_a_valid_clone_and_pip_command():
    pytest.importorskip("pip")
    from packaging.requirements import Requirement
    from pip._internal.commands import create_command

    lines = hub.colab_cell("https://github.com/you/fogbook").splitlines()
    clone = shlex.split(lines[0].removeprefix("!"))
    assert clone[:2] == ["git", "clone"] and "https://github.com/you/fogbook" in clone
    target = clone[-1]
    words = shlex.split(lines[1].removeprefix("%"))
    assert words[:2] == ["pip", "install"]
    options, args = create_command("install").parse_args(words[2:])
    assert options.editables == [f"{target}[notebooks]"] and args == []
    path, extras = options.editables[0].split("[")
    assert Requirement("fogbook[" + extras).extras == {"notebooks"} and path == target
    compile(lines[2], "colab-cell", "exec")                 # the sys.path line is Python
    assert target in lines[2]


def test_notebooks_readme_has_a_binder_colab_and_hub_link_per_notebook():
    text = (ROOT / "notebooks" / "README.md").read_text(encoding="utf-8")
    assert text == hub.readme(), "notebooks/README.md is stale: python tools/hub_links.py > notebooks/README.md"
    for nb in hub.notebooks():
        row = next((l for l in text.splitlines() if l.startswith(f"| [{nb[:-6]}](")), None)
        assert row, nb
        assert f"labpath=notebooks/{nb}" in row and f"blob/main/notebooks/{nb}" in row and "git-pull?" in row


def test_nbgitpuller_link_clones_into_targetpath_and_opens_the_notebook():
    url = hub.nbgitpuller_url("https://hub.uni.edu/", "https://github.com/you/fogbook-ch1-release", "ch1.ipynb",
                              targetpath="fogbook-exercises", folder="student")
    q = parse_qs(urlparse(url).query)
    assert urlparse(url).path == "/hub/user-redirect/git-pull"
    assert q["targetpath"] == ["fogbook-exercises"] and q["urlpath"] == ["lab/tree/fogbook-exercises/student/ch1.ipynb"]
    with pytest.raises(ValueError):
        hub.binder_url("https://gitlab.com/you/fogbook", "00.ipynb")


def test_environment_md_covers_hubs_binder_colab_and_jupyterlab_4():
    text = (ROOT / "environment.md").read_text(encoding="utf-8")
    for needle in ("targetpath", "fogbook course release", "formgrader", "exchange", "tools/wheelhouse.py",
                   "Binder", "Colab", "tools/hub_links.py", "Property Inspector"):
        assert needle in text, needle
    assert "View → Cell Toolbar" not in text                # the classic Notebook's menu, not JupyterLab 4's
