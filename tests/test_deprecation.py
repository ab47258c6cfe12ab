"""The deprecation rule for public names (ARCHITECTURE.md, "Renaming a public name"; issue 26, item 4).

A renamed public name stays importable for one release through ``fogbook._deprecation.deprecated_names``: the
old name gives the same object with a ``DeprecationWarning`` naming the new name and the removal release. The
last tests read every alias from fogbook's source and fail once ``fogbook.__version__`` reaches an alias's
removal release, so an alias cannot outlive the release that was promised to remove it.
"""
from __future__ import annotations

import ast
import importlib
import sys
import types
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

import fogbook
from fogbook._deprecation import DeprecatedNames, deprecated_names, release_tuple

PACKAGE = Path(fogbook.__file__).resolve().parent
MODULE = "fogbook_test_renamed_module"


@dataclass(frozen=True)
class Alias:
    """One old name found in the source: where, the module, the old and new names, the removal release."""

    path: Path
    module: str
    old: str
    new: str
    remove_in: str


def _module_name(path: Path, package: Path) -> str:
    parts = [package.name, *path.relative_to(package).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def aliases_in(package: Path) -> list[Alias]:
    """Every ``deprecated_names(__name__, {...})`` alias in the ``.py`` files under ``package``, read from the
    source (the mapping must be a literal, as the rule says)."""
    found = []
    for path in sorted(package.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            func = node.func if isinstance(node, ast.Call) else None
            name = getattr(func, "id", getattr(func, "attr", None))
            if name != "deprecated_names":
                continue
            assert len(node.args) == 2, f"{path}:{node.lineno}: deprecated_names(__name__, {{...}}) takes 2 arguments"
            renames = ast.literal_eval(node.args[1])     # ValueError here: the mapping is not a literal
            found += [Alias(path, _module_name(path, package), old, new, remove_in)
                      for old, (new, remove_in) in renames.items()]
    return found


def overdue(aliases: list[Alias], version: str) -> list[str]:
    """The aliases whose removal release ``version`` has reached, each as one line saying what to remove."""
    return [f"{a.path}: remove the old name {a.module}.{a.old} (use {a.new}); it was due for removal in "
            f"{a.remove_in} and fogbook is {version}"
            for a in aliases if release_tuple(version) >= release_tuple(a.remove_in)]


def new_function(x):
    """The renamed function of the stand-in module."""
    return 2 * x


class NewClass:
    """The renamed class of the stand-in module."""


@pytest.fixture
def renamed_module(monkeypatch):
    """A module ``MODULE`` in ``sys.modules`` that renamed ``old_function`` and ``OldClass``."""
    module = types.ModuleType(MODULE)
    module.new_function = new_function
    module.NewClass = NewClass
    module.__getattr__ = deprecated_names(MODULE, {"old_function": ("new_function", "0.3.0"),
                                                   "OldClass": ("NewClass", "0.4.0")})
    monkeypatch.setitem(sys.modules, MODULE, module)
    return module


def test_old_name_warns_naming_new_name_and_removal_release(renamed_module):
    with pytest.warns(DeprecationWarning) as record:
        old = renamed_module.old_function
    assert len(record) == 1
    message = str(record[0].message)
    assert f"use {MODULE}.new_function instead" in message
    assert "old_function will be removed in fogbook 0.3.0" in message
    assert record[0].filename == __file__            # stacklevel: the warning points at the code using the name


def test_old_name_is_the_same_object(renamed_module):
    with pytest.warns(DeprecationWarning):
        assert renamed_module.old_function is new_function
    with pytest.warns(DeprecationWarning, match="removed in fogbook 0.4.0"):
        assert renamed_module.OldClass is NewClass


def test_from_import_of_old_name_warns_and_gives_the_object(renamed_module):
    namespace: dict = {}
    with pytest.warns(DeprecationWarning, match="new_function"):
        exec(f"from {MODULE} import old_function", namespace)
    assert namespace["old_function"] is new_function


def test_new_names_and_unknown_names_do_not_warn(renamed_module):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert renamed_module.new_function is new_function
        assert not hasattr(renamed_module, "never_existed")
    with pytest.raises(AttributeError, match="has no attribute 'never_existed'"):
        renamed_module.never_existed


@pytest.mark.parametrize("module, renames, error, match", [
    ("", {}, TypeError, "module"),
    (MODULE, [("old", ("new", "0.3.0"))], TypeError, "renames must be a mapping"),
    (MODULE, {"old": "new"}, ValueError, r"renames\['old'\] must be \(new name, removal version\)"),
    (MODULE, {"old": ("old", "0.3.0")}, ValueError, "itself"),
    (MODULE, {"old": ("new", "next")}, ValueError, "MAJOR.MINOR.PATCH"),
])
def test_bad_renames_are_refused(module, renames, error, match):
    with pytest.raises(error, match=match):
        deprecated_names(module, renames)


def test_release_tuple_compares_numerically():
    # the reference is the integers themselves: 0.10.0 comes after 0.9.0, which a string comparison gets wrong
    assert release_tuple("0.10.0") > release_tuple("0.9.0")
    assert release_tuple("1.0.0") > release_tuple("0.99.99")
    assert release_tuple("0.2.0") == (0, 2, 0)
    for bad in ("0.2", "0.2.0rc1", "v0.2.0", 2):
        with pytest.raises(ValueError, match="MAJOR.MINOR.PATCH"):
            release_tuple(bad)


def test_fogbook_version_is_a_release():
    release_tuple(fogbook.__version__)


def test_scanner_finds_a_planted_alias_and_flags_it_when_due(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "tools.py").write_text(
        "from x import deprecated_names\n"
        "def fresh():\n    pass\n"
        "__getattr__ = deprecated_names(__name__, {'stale': ('fresh', '0.3.0')})\n")
    aliases = aliases_in(package)
    assert [(a.module, a.old, a.new, a.remove_in) for a in aliases] == [("pkg.sub.tools", "stale", "fresh", "0.3.0")]
    assert overdue(aliases, "0.2.0") == []
    assert len(overdue(aliases, "0.3.0")) == 1 and "remove the old name pkg.sub.tools.stale" in overdue(aliases, "0.3.0")[0]


def test_no_alias_outlives_its_removal_release():
    """Fails once ``fogbook.__version__`` reaches an alias's removal release: remove the old name then."""
    problems = overdue(aliases_in(PACKAGE), fogbook.__version__)
    assert not problems, "\n".join(problems)


def test_every_alias_in_fogbook_serves_its_new_object():
    for alias in aliases_in(PACKAGE):
        module = importlib.import_module(alias.module)
        assert isinstance(module.__dict__.get("__getattr__"), DeprecatedNames), alias
        with pytest.warns(DeprecationWarning, match=f"removed in fogbook {alias.remove_in}"):
            assert getattr(module, alias.old) is getattr(module, alias.new)
