"""The house test: fogbook's import graph keeps its layers (ARCHITECTURE.md).

Every module under fogbook/ is parsed (ast, nothing is imported) and classified:

    core → algorithms → sim → studies → viz → book

A module may import its own layer and the layers to its left (``__main__``, the ``python -m fogbook``
entry point, may start the CLI); ``sim`` imports the core only;
algorithm modules never import matplotlib, ipywidgets or the simulator. Imports inside
functions are allowed only for third-party packages and only with a ``# lazy: <reason>`` comment on
the line; the one exception is the command line (``book.cli``), which imports a sub-command's module
after parsing its arguments, also marked ``# lazy:`` (those edges are still checked for layers and
cycles). The fogbook-internal import graph must have no cycle. Each failure lists every offender
as ``path:line`` so what remains is visible at once. The checker itself is tested on a planted
package (tests/fixtures/badpkg) with a cycle, upward imports and an unmarked function-level import.
"""
from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "fogbook"
FIXTURE = Path(__file__).resolve().parent / "fixtures" / "badpkg"

LAYERS = ("core", "algorithms", "sim", "studies", "viz", "book")
CORE = {"units", "rotation", "earth", "validate", "records", "recordcheck", "data", "exact_motion", "_random",
        "__init__",
        "__main__", "_extras", "_textread", "formats", "_deprecation", "language"}
#: modules that may import fogbook modules inside a function (marked ``# lazy:``): the command line loads
#: each sub-command's module only once its arguments are parsed, so `fogbook --help` starts at once
ENTRY_POINTS = {"book.cli"}
FORBIDDEN_IN_ALGORITHMS = ("matplotlib", "ipywidgets")


@dataclass(frozen=True)
class Import:
    source: str        # importing module, dotted inside the package ("sim.imu")
    target: str        # imported module: dotted inside the package, or "third-party:<top name>"
    path: str          # file path relative to the repository (or fixture) root
    line: int
    in_function: bool
    lazy_marked: bool

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


def layer_of(module: str) -> str:
    """Layer of a dotted module name inside the package ("strapdown", "sim.imu", "viz.style")."""
    head = module.split(".")[0]
    if head in ("sim", "studies", "viz", "book"):
        return head
    return "core" if head in CORE else "algorithms"


def _module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> list[str]:
    """Package-internal targets of a relative ``from ... import`` (module or module.name candidates)."""
    base = module.split(".") if module != "__init__" else []
    if not is_package:
        base = base[:-1]
    up = node.level - 1
    if up > len(base):
        return []
    base = base[: len(base) - up] if up else base
    prefix = base + (node.module.split(".") if node.module else [])
    return [".".join(prefix + [alias.name]) for alias in node.names] + [".".join(prefix)]


def collect_imports(root: Path, package: str) -> tuple[list[Import], set[str]]:
    """All import statements of the package under ``root`` and the set of its module names."""
    files = sorted(root.rglob("*.py"))
    modules = {_module_name(f, root) for f in files}
    out = []
    for f in files:
        module = _module_name(f, root)
        is_package = f.name == "__init__.py"
        text = f.read_text(encoding="utf-8")
        lines = text.splitlines()
        tree = ast.parse(text, filename=str(f))
        func_lines = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                for sub in ast.walk(node):
                    if isinstance(sub, (ast.Import, ast.ImportFrom)):
                        func_lines.add(sub.lineno)
        rel = f"{root.name}/{f.relative_to(root)}"
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            in_func = node.lineno in func_lines
            marked = "# lazy:" in lines[node.lineno - 1]
            targets = []
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                cands = _resolve(module, is_package, node)
                targets = [c for c in cands[:-1] if c in modules] or ([cands[-1]] if cands[-1] in modules else [])
                if not targets and cands[-1] == "":
                    targets = ["__init__"]
            else:
                names = [node.module] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                for name in names:
                    top = name.split(".")[0]
                    if top == package:
                        inner = name.split(".", 1)[1] if "." in name else "__init__"
                        targets.append(inner if inner in modules else inner.rsplit(".", 1)[0])
                    else:
                        targets.append(f"third-party:{top}")
            for t in targets:
                out.append(Import(module, t, rel, node.lineno, in_func, marked))
    return out, modules


def upward_imports(imports: list[Import]) -> list[str]:
    """Offenders against the layer order (and the sim/algorithm special rules)."""
    bad = []
    for imp in imports:
        src = layer_of(imp.source)
        if imp.target.startswith("third-party:"):
            top = imp.target.split(":", 1)[1]
            if src == "algorithms" and top in FORBIDDEN_IN_ALGORITHMS:
                bad.append(f"{imp.where}: {imp.source} (algorithms) imports {top}")
            continue
        if imp.target == "__init__" or imp.source in ("__init__", "__main__"):
            continue      # __init__ re-exports (adds no edge of its own); __main__ is the entry point (python -m)
        dst = layer_of(imp.target)
        if src == "sim" and dst not in ("core", "sim"):
            bad.append(f"{imp.where}: {imp.source} (sim) imports {imp.target} ({dst}); sim may import the core only")
        elif LAYERS.index(dst) > LAYERS.index(src):
            bad.append(f"{imp.where}: {imp.source} ({src}) imports {imp.target} ({dst}), an upper layer")
    return bad


def unmarked_function_imports(imports: list[Import], entry_points: set[str] = frozenset()) -> list[str]:
    """Imports inside functions: package modules never (but in ``entry_points``, with a ``# lazy:`` comment);
    third-party only with a ``# lazy:`` comment."""
    bad = []
    for imp in imports:
        if not imp.in_function:
            continue
        if not imp.target.startswith("third-party:") and imp.source in entry_points and not imp.lazy_marked:
            bad.append(f"{imp.where}: {imp.source} imports fogbook module {imp.target} inside a function "
                       "without a '# lazy: <reason>' comment")
        elif not imp.target.startswith("third-party:") and imp.source not in entry_points:
            bad.append(f"{imp.where}: {imp.source} imports fogbook module {imp.target} inside a function")
        elif not imp.lazy_marked:
            bad.append(f"{imp.where}: {imp.source} imports {imp.target.split(':', 1)[1]} inside a function "
                       "without a '# lazy: <reason>' comment")
    return bad


def cycles(imports: list[Import]) -> list[str]:
    """Cycles of the package-internal import graph, each as 'a -> b -> a' with the first edge's place."""
    graph: dict[str, dict[str, str]] = {}
    for imp in imports:
        if imp.target.startswith("third-party:") or imp.target == "__init__" or imp.source == "__init__":
            continue
        if imp.target.startswith(imp.source + ".") or imp.source == imp.target:
            continue
        graph.setdefault(imp.source, {}).setdefault(imp.target, imp.where)
    found, seen = [], set()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, {})):
            if state.get(nxt) == 1:
                cyc = stack[stack.index(nxt):] + [nxt]
                key = frozenset(cyc)
                if key not in seen:
                    seen.add(key)
                    found.append(" -> ".join(cyc) + f" ({graph[cyc[0]][cyc[1]]})")
            elif state.get(nxt) is None:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if state.get(node) is None:
            visit(node)
    return found


def _report(title: str, offenders: list[str]) -> str:
    return f"{len(offenders)} {title}:\n  " + "\n  ".join(offenders)


# ------------------------------------------------------------------ the checker on the planted package
@pytest.fixture(scope="module")
def planted():
    return collect_imports(FIXTURE, "badpkg")[0]


def test_checker_finds_the_planted_cycle(planted):
    found = cycles(planted)
    assert any("strapdown" in c and "ins_errors" in c for c in found), found


def test_checker_finds_the_planted_upward_imports(planted):
    bad = upward_imports(planted)
    text = "\n".join(bad)
    assert "badpkg/units.py:2: units (core) imports strapdown (algorithms)" in text
    assert "badpkg/sim/imu.py:2: sim.imu (sim) imports strapdown (algorithms); sim may import the core only" in text
    assert "badpkg/strapdown.py:2: strapdown (algorithms) imports matplotlib" in text
    assert "badpkg/strapdown.py:5: strapdown (algorithms) imports sim.imu (sim), an upper layer" in text
    assert not any("viz/plots.py" in b for b in bad)      # viz may import everything below it
    assert not any("sim/imu.py:3" in b for b in bad)      # sim may import the core


def test_checker_finds_the_unmarked_function_import(planted):
    bad = unmarked_function_imports(planted)
    assert bad == ["badpkg/ins_errors.py:6: ins_errors imports fogbook module sim.imu inside a function"]


def test_checker_lets_only_an_entry_point_import_lazily():
    """A marked function-level import of a fogbook module passes in an entry point only; unmarked, never."""
    marked = Import("book.cli", "book.analyse", "fogbook/book/cli.py", 9, in_function=True, lazy_marked=True)
    unmarked = Import("book.cli", "book.analyse", "fogbook/book/cli.py", 10, in_function=True, lazy_marked=False)
    elsewhere = Import("viz.allan", "allan", "fogbook/viz/allan.py", 11, in_function=True, lazy_marked=True)
    assert unmarked_function_imports([marked], ENTRY_POINTS) == []
    assert unmarked_function_imports([marked]) != []                       # not an entry point
    assert "without a '# lazy: <reason>' comment" in unmarked_function_imports([unmarked], ENTRY_POINTS)[0]
    assert "inside a function" in unmarked_function_imports([elsewhere], ENTRY_POINTS)[0]
    # the lazy edge still counts for the layer check: an entry point below the book layer would be caught
    assert upward_imports([Import("data", "book.cli", "fogbook/data.py", 3, True, True)])


# ------------------------------------------------------------------ the house itself
@pytest.fixture(scope="module")
def house():
    return collect_imports(PACKAGE, "fogbook")


def test_every_module_is_classified(house):
    imports, modules = house
    assert {layer_of(m) for m in modules} <= set(LAYERS)
    assert layer_of("strapdown") == "algorithms" and layer_of("exact_motion") == "core"
    assert layer_of("sim.imu") == "sim" and layer_of("viz.strapdown") == "viz"


def test_no_import_cycles(house):
    found = cycles(house[0])
    assert not found, _report("import cycle(s)", found)


def test_no_upward_imports(house):
    bad = upward_imports(house[0])
    assert not bad, _report("upward import(s)", bad)


def test_no_unmarked_function_level_imports(house):
    bad = unmarked_function_imports(house[0], ENTRY_POINTS)
    assert not bad, _report("function-level import(s)", bad)
