"""Links for students with no local Python: Binder, Colab and JupyterHub (nbgitpuller), one row per notebook.

    python tools/hub_links.py --repo https://github.com/you/fogbook > notebooks/README.md

Binder (repo2docker) builds from ``.binder/`` (``environment.yml`` plus ``postBuild``, which installs
fogbook from the checkout); Colab opens the notebook straight from GitHub and needs the install cell
:data:`COLAB_CELL` first. The table in ``notebooks/README.md`` is written by this script (standard library
only); run it again with your fork's address, and ``--hub`` for your JupyterHub.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from urllib.parse import quote, urlencode

ROOT = Path(__file__).resolve().parent.parent
#: the address the committed notebooks/README.md uses; replace it with your fork's (--repo)
DEFAULT_REPO = "https://github.com/OWNER/fogbook"
DEFAULT_HUB = "https://hub.example.edu"
BINDER_BADGE = "https://mybinder.org/badge_logo.svg"
COLAB_BADGE = "https://colab.research.google.com/assets/colab-badge.svg"


def colab_cell(repo: str = DEFAULT_REPO, branch: str = "main") -> str:
    """The first cell to run in Colab: clone the repository (for its data/), install fogbook and its
    `notebooks` extra from the clone, and put the clone first on sys.path (an editable install's .pth file is
    read only when Python starts, so this spares a kernel restart)."""
    return (f"!git clone -q --depth 1 --branch {branch} {repo} /content/fogbook\n"
            f'%pip install -q -e "/content/fogbook[notebooks]"\n'
            "import sys; sys.path.insert(0, \"/content/fogbook\")")


COLAB_CELL = colab_cell()


def _github_path(repo: str) -> str:
    """'https://github.com/you/fogbook' -> 'you/fogbook'."""
    path = repo.rstrip("/").removesuffix(".git").split("github.com/", 1)
    if len(path) != 2 or path[1].count("/") != 1:
        raise ValueError(f"not a GitHub repository address: {repo}")
    return path[1]


def binder_url(repo: str, notebook: str, branch: str = "main") -> str:
    return f"https://mybinder.org/v2/gh/{_github_path(repo)}/{branch}?labpath={quote('notebooks/' + notebook)}"


def colab_url(repo: str, notebook: str, branch: str = "main") -> str:
    return f"https://colab.research.google.com/github/{_github_path(repo)}/blob/{branch}/notebooks/{quote(notebook)}"


def nbgitpuller_url(hub: str, repo: str, notebook: str, *, branch: str = "main", targetpath: str = "fogbook",
                    folder: str = "notebooks") -> str:
    """An nbgitpuller link: clone ``repo`` into ``~/targetpath`` on the hub and open ``folder/notebook``."""
    query = urlencode({"repo": repo, "branch": branch, "targetpath": targetpath,
                       "urlpath": f"lab/tree/{targetpath}/{folder}/{notebook}".replace("//", "/")})
    return f"{hub.rstrip('/')}/hub/user-redirect/git-pull?{query}"


def notebooks(folder: Path = ROOT / "notebooks") -> list[str]:
    return sorted(p.name for p in folder.glob("*.ipynb"))


def table(repo: str = DEFAULT_REPO, hub: str = DEFAULT_HUB, branch: str = "main") -> str:
    rows = ["| notebook | Binder | Colab | JupyterHub |", "|---|---|---|---|"]
    for nb in notebooks():
        rows.append(f"| [{nb.removesuffix('.ipynb')}]({quote(nb)}) "
                    f"| [![Binder]({BINDER_BADGE})]({binder_url(repo, nb, branch)}) "
                    f"| [![Open in Colab]({COLAB_BADGE})]({colab_url(repo, nb, branch)}) "
                    f"| [nbgitpuller]({nbgitpuller_url(hub, repo, nb, branch=branch)}) |")
    return "\n".join(rows)


def readme(repo: str = DEFAULT_REPO, hub: str = DEFAULT_HUB, branch: str = "main") -> str:
    return f"""# The notebooks · 笔记本

One notebook per topic, in the book's order; `COURSE.md` is the 15-week plan. To run them with no local
Python, use a badge below (links written by `python tools/hub_links.py --repo {repo} --hub {hub}`; run it
with your fork's address and your hub). Set-up on your own machine, a lab or a hub: `../environment.md`.

- **Binder** builds the environment from `.binder/` (first launch: several minutes) and opens the notebook
  in JupyterLab; nothing is kept when the session ends, so download your work.
- **Colab** opens the notebook from GitHub. Insert a code cell at the top and run it first:

  ```
{chr(10).join('  ' + line for line in colab_cell(repo, branch).splitlines())}
  ```
  Sliders work (Colab renders ipywidgets 8); the figures and the shipped data come from the clone.
- **JupyterHub**: the nbgitpuller link clones the repository into `~/fogbook` on your hub (the chapter
  notebooks, *with the exercise solutions*: for graded exercises see `../environment.md`, *JupyterHub*).

{table(repo, hub, branch)}
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/hub_links.py", description=__doc__.splitlines()[0])
    parser.add_argument("--repo", default=DEFAULT_REPO, help="the GitHub repository address")
    parser.add_argument("--hub", default=DEFAULT_HUB, help="your JupyterHub's address")
    parser.add_argument("--branch", default="main")
    args = parser.parse_args(argv)
    sys.stdout.write(readme(args.repo, args.hub, args.branch))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
