"""Notebook tooling: execute a notebook in a fresh kernel, strip it for committing,
and check a committed notebook's hygiene.

Committed notebooks keep outputs only in cells tagged ``nbval-check-output`` (the
key reproduced numbers nbval compares); every other cell is stored cleared. A
notebook "was run top to bottom" when its kept execution counts equal the position
of their cell among the code cells (1, 2, 3, ... with no gaps or reordering).

Command line::

    python -m fogbook.book.nbtools run-and-strip notebooks/02-Allan-Variance.ipynb
    python -m fogbook.book.nbtools check notebooks/*.ipynb
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .._extras import require_modules

# the notebook stack is imported inside the functions (seconds of imports); its absence is told here, at once
require_modules("notebooks", "fogbook.book.nbtools (running notebooks)", "nbformat", "nbclient", "jupyter_client",
                "ipykernel")

CHECK_TAG = "nbval-check-output"
SKIP_TAG = "skip-execution"
CURRENT_ENV_KERNEL = "fogbook-current-env"

__all__ = ["current_env_kernel_manager", "execute_notebook", "strip_outputs", "hygiene_problems", "main"]


def current_env_kernel_manager():
    """Kernel manager for a Python kernel of *this* interpreter (``sys.executable``).

    Whatever ``python3`` kernelspec is installed for the user, notebooks then run with
    the environment that runs the tool (like nbval's ``--nbval-current-env``).

    Returns
    -------
    jupyter_client.KernelManager
        A manager whose kernel command runs ``sys.executable -m ipykernel_launcher``.
    """
    import ipykernel.kernelspec  # lazy: notebook tooling, only for running notebooks
    from jupyter_client import AsyncKernelManager  # lazy: notebook tooling, only for running notebooks
    from jupyter_client.kernelspec import KernelSpecManager  # lazy: notebook tooling, only for running notebooks

    class _CurrentEnvSpecs(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            return self.kernel_spec_class(resource_dir=ipykernel.kernelspec.RESOURCES,
                                          **ipykernel.kernelspec.get_kernel_dict())

    return AsyncKernelManager(kernel_name=CURRENT_ENV_KERNEL, kernel_spec_manager=_CurrentEnvSpecs())


def execute_notebook(path: str | Path, *, timeout: int = 600, kernel_name: str | None = None,
                     env: dict[str, str] | None = None, nb=None, stderr=None):
    """Execute the notebook at ``path`` top to bottom in a fresh kernel; return the executed node.

    The kernel's working directory is the notebook's folder.

    Parameters
    ----------
    path : path
        The notebook file.
    timeout : int
        Per-cell timeout in seconds.
    kernel_name : str, optional
        A kernelspec to use; None runs a Python kernel of the current interpreter
        (:func:`current_env_kernel_manager`).
    env : dict of str to str, optional
        Replaces the kernel's environment (default: this process's).
    nb : nbformat.NotebookNode, optional
        An already-read notebook node, executed in place (so a caller keeps the partly executed cells when
        a cell raises ``nbclient.exceptions.CellExecutionError``).
    stderr : file, optional
        Receives the kernel process's own stderr (start-up warnings, crashes).

    Returns
    -------
    nbformat.NotebookNode
        The executed notebook.
    """
    import nbformat  # lazy: notebook tooling, only for running notebooks
    from nbclient import NotebookClient  # lazy: notebook tooling, only for running notebooks

    path = Path(path)
    if nb is None:
        nb = nbformat.read(path, as_version=4)
    kwargs = {"timeout": timeout, "resources": {"metadata": {"path": str(path.parent.resolve())}}}
    if kernel_name:
        kwargs["kernel_name"] = kernel_name
    else:
        kwargs["km"] = current_env_kernel_manager()
    start = {} if env is None else {"env": dict(env)}
    if stderr is not None:
        start["stderr"] = stderr
    NotebookClient(nb, **kwargs).execute(**start)
    return nb


def strip_outputs(nb):
    """Clear outputs and counts of every cell except the ``nbval-check-output`` cells.

    Check cells keep their outputs and execution counts so that nbval can compare them.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook, modified in place.

    Returns
    -------
    nbformat.NotebookNode
        The same node.
    """
    for cell in nb.cells:
        if cell.cell_type != "code":
            cell.pop("outputs", None)
            cell.pop("execution_count", None)
            continue
        tags = set(cell.get("metadata", {}).get("tags", []))
        if CHECK_TAG not in tags:
            cell.outputs = []
            cell.execution_count = None
        cell.get("metadata", {}).pop("execution", None)
    nb.metadata.pop("widgets", None)
    return nb


def _is_executed(cell) -> bool:
    """Whether nbclient runs this cell (it skips empty cells and ``skip-execution`` ones)."""
    tags = set(cell.get("metadata", {}).get("tags", []))
    return bool(cell.get("source", "").strip()) and SKIP_TAG not in tags


def hygiene_problems(path: str | Path) -> list[str]:
    """The hygiene problems of the committed notebook at ``path``.

    Checks: valid JSON notebook; no error outputs; outputs and execution counts only
    in check cells; no stored widget state; at least one check cell; check cells
    carry outputs (not stderr) and execution counts equal to their position among
    the executed code cells (so the notebook was run top to bottom in one fresh
    kernel; empty and ``skip-execution`` cells are not counted, as nbclient does
    not run them).

    Parameters
    ----------
    path : path
        The notebook file.

    Returns
    -------
    list of str
        One line per problem; empty when the notebook is clean.
    """
    import nbformat  # lazy: notebook tooling, only for running notebooks

    path = Path(path)
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:  # malformed file: report, don't crash the checker
        return [f"{path}: not a readable notebook ({exc})"]
    problems = []
    if "widgets" in nb.metadata:
        problems.append(f"{path.name}: notebook metadata keeps widget state (strip it)")
    code_index = 0
    n_check = 0
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        if _is_executed(cell):
            code_index += 1
        outs = cell.get("outputs", [])
        tags = set(cell.get("metadata", {}).get("tags", []))
        if any(o.get("output_type") == "error" for o in outs):
            problems.append(f"{path.name}: cell {i} holds an error output")
        if CHECK_TAG in tags:
            n_check += 1
            if not outs:
                problems.append(f"{path.name}: check cell {i} has no stored output")
            if cell.get("execution_count") != code_index:
                problems.append(
                    f"{path.name}: check cell {i} has execution count {cell.get('execution_count')}, "
                    f"expected {code_index} (notebook not run top to bottom in a fresh kernel)"
                )
            if any(o.get("output_type") == "stream" and o.get("name") == "stderr" for o in outs):
                problems.append(f"{path.name}: check cell {i} stores stderr output")
        else:
            if outs:
                problems.append(f"{path.name}: cell {i} keeps outputs but is not a check cell")
            if cell.get("execution_count") is not None:
                problems.append(f"{path.name}: cell {i} keeps an execution count but is not a check cell")
    if n_check == 0:
        problems.append(f"{path.name}: no cell is tagged {CHECK_TAG}, so nbval compares no numbers")
    return problems


def main(argv: list[str] | None = None) -> int:
    """``python -m fogbook.book.nbtools run-and-strip|check NOTEBOOK...``: run and strip notebooks, or check them.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 1 when ``check`` found a problem, else 0 (a notebook that fails to run raises).
    """
    parser = argparse.ArgumentParser(prog="python -m fogbook.book.nbtools")
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run-and-strip", help="execute in a fresh kernel, then strip for committing")
    run.add_argument("notebooks", nargs="+")
    chk = sub.add_parser("check", help="report hygiene problems of committed notebooks")
    chk.add_argument("notebooks", nargs="+")
    args = parser.parse_args(argv)
    import nbformat  # lazy: notebook tooling, only for running notebooks

    status = 0
    for name in args.notebooks:
        if args.cmd == "run-and-strip":
            start = time.perf_counter()
            nb = execute_notebook(name)
            seconds = time.perf_counter() - start
            nbformat.write(strip_outputs(nb), name)
            print(f"executed and stripped {name} (run time {seconds:.1f} s, kernel start included)")
        else:
            for p in hygiene_problems(name):
                print(p)
                status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
