"""Every public function and class of fogbook documents its parameters, its return value and its errors.

The check is numpydoc's own validator (``numpydoc.validate.validate``) restricted to four rules, plus one rule of
fogbook's:

* GL08 — the object has no docstring;
* PR01 — a parameter of the signature is not documented;
* PR02 — a documented parameter is not in the signature;
* RT01 — a function that returns a value has no Returns section (numpydoc already exempts functions whose every
  ``return`` is bare or ``None``; functions annotated ``-> None``, properties and classes need none either);
* RS01 (fogbook) — a function whose own body raises ``ValueError`` or ``TypeError`` (an ``ast.Raise`` in its
  source, not in a nested function) names that exception in a Raises section. For a class the rule reads its
  ``__init__`` and ``__post_init__``, and the class docstring (or the ``__init__`` docstring) names them.

Public means: in the module's ``__all__``, or when it has none, a name not starting with ``_``; and defined in that
module (``obj.__module__``), so a re-export is checked where it is defined — the same walk that chooses what the
API reference documents (:func:`fogbook.book.apidoc.public_objects`). Private modules (``_textread``,
``sim._noise``) and ``__main__`` are skipped. A public class's public methods and properties defined in its body are
checked too (a class that keeps a third-party base's constructor, a ``Figure`` subclass, is not checked for
that base's parameters), except an undocumented override of a documented base-class method with the same parameters
(an explorer's ``sliders``, ``build``, ...), whose docstring is the base's for ``help()`` and the API reference
alike. A dataclass documents every field in a "Parameters" or an "Attributes" section (numpydoc reads only
"Parameters" against ``__init__``, which would reject the "Attributes" form the project's result classes use); a
documented parameter that is no field is still PR02, and a private field (``_test``) needs no entry.

A docstring numpydoc cannot parse at all is reported as GL00. The failure lists every offender as
``module.name: CODE message``, sorted by module, so what remains is visible at
once.
"""
from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass

from numpydoc.docscrape import NumpyDocString
from numpydoc.validate import validate

from fogbook.book.apidoc import public_modules, public_objects

RULES = ("GL08", "PR01", "PR02", "RT01")
CHECKED_EXCEPTIONS = ("ValueError", "TypeError")


@dataclass(frozen=True)
class Target:
    """One public object to check: its dotted name and the object."""

    name: str
    obj: object


def _written_in(func, cls: type) -> bool:
    """Whether ``func`` is written in the class's own source file (not generated, e.g. matplotlib's ``set``)."""
    return func.__code__.co_filename == inspect.getsourcefile(cls)


def _inherits_its_doc(cls: type, name: str, func) -> bool:
    """An undocumented override of a documented base-class method with the same parameters: ``help()`` and the
    API reference show the base's docstring for it (``inspect.getdoc``), and the base is checked at home."""
    if func.__doc__:
        return False
    for base in cls.__mro__[1:]:
        other = vars(base).get(name)
        if inspect.isfunction(other):
            same = list(inspect.signature(other).parameters) == list(inspect.signature(func).parameters)
            return bool(other.__doc__) and same
    return False


def _members(cls: type, cls_name: str) -> Iterator[Target]:
    """Public methods and properties written in the class body itself (inherited ones are checked at home)."""
    for name, raw in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(raw, (staticmethod, classmethod)):
            raw = raw.__func__
        if isinstance(raw, property) or (inspect.isfunction(raw) and _written_in(raw, cls)
                                         and not _inherits_its_doc(cls, name, raw)):
            yield Target(f"{cls_name}.{name}", raw)


def targets() -> list[Target]:
    """Every public function, class, method and property of fogbook, by dotted name."""
    found = []
    for module_name in public_modules():
        for name, obj in public_objects(module_name):
            dotted = f"{module_name}.{name}"
            found.append(Target(dotted, obj))
            if inspect.isclass(obj):
                found.extend(_members(obj, dotted))
    return found


def _own_raises(func) -> set[str]:
    """Names of ValueError/TypeError raised directly in ``func``'s body (nested functions and classes excluded)."""
    try:
        source = textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return set()
    tree = ast.parse(source)
    body = tree.body[0] if tree.body else None
    raised: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
                continue
            if isinstance(child, ast.Raise) and child.exc is not None:
                exc = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
                if isinstance(exc, ast.Name) and exc.id in CHECKED_EXCEPTIONS:
                    raised.add(exc.id)
            visit(child)

    if body is not None:
        visit(body)
    return raised


def _documented_raises(*docstrings: str | None) -> set[str]:
    """Exception names listed in the Raises sections of the given docstrings."""
    names: set[str] = set()
    for doc in docstrings:
        if not doc:
            continue
        for item in NumpyDocString(doc)["Raises"]:
            text = f"{item.name} {item.type}"
            names.update(word for word in CHECKED_EXCEPTIONS if word in text)
    return names


def _raises_problem(target: Target) -> list[tuple[str, str]]:
    obj = target.obj
    if isinstance(obj, property):
        funcs, docs = [f for f in (obj.fget, obj.fset) if f is not None], [obj.__doc__]
    elif inspect.isclass(obj):
        funcs = [vars(obj)[name] for name in ("__init__", "__post_init__") if inspect.isfunction(vars(obj).get(name))]
        docs = [obj.__doc__] + [f.__doc__ for f in funcs]
    else:
        funcs, docs = [obj], [obj.__doc__]
    raised = set().union(*(_own_raises(f) for f in funcs)) if funcs else set()
    missing = sorted(raised - _documented_raises(*docs))
    if not missing:
        return []
    return [("RS01", f"raises {', '.join(missing)} but its Raises section does not name it")]


def _dataclass_problems(cls: type) -> list[tuple[str, str]]:
    """A dataclass documents each field under Parameters or Attributes; documented parameters are fields."""
    if not cls.__doc__:
        return [("GL08", "The object does not have a docstring")]
    doc = NumpyDocString(inspect.cleandoc(cls.__doc__))
    params = {name.strip().lstrip("*") for item in doc["Parameters"] for name in item.name.split(",")}
    attrs = {name.strip() for item in doc["Attributes"] for name in item.name.split(",")}
    fields = {f.name for f in dataclasses.fields(cls) if not f.name.startswith("_")}     # private: not API
    problems = []
    missing = fields - params - attrs
    if missing:
        problems.append(("PR01", f"Fields {sorted(missing)} not documented (Parameters or Attributes)"))
    unknown = params - fields - set(inspect.signature(cls).parameters)
    if unknown:
        problems.append(("PR02", f"Unknown parameters {sorted(unknown)}"))
    return problems


def _own_init(cls: type) -> bool:
    """Whether fogbook writes the class's constructor (its own ``__init__`` or a fogbook base's); a subclass of
    a third-party class that keeps the base's ``__init__`` (``Figure``) has the base's parameters, documented
    there."""
    init = getattr(cls, "__init__", None)
    return getattr(init, "__module__", "").startswith("fogbook")


def _returns_none(target: Target) -> bool:
    obj = target.obj
    return inspect.isfunction(obj) and inspect.signature(obj).return_annotation in (None, "None")


def problems_of(target: Target) -> list[tuple[str, str]]:
    """The rule violations of one target, as (code, message) pairs."""
    obj = target.obj
    if isinstance(obj, property):
        if not obj.__doc__:
            return [("GL08", "The object does not have a docstring")]
        return _raises_problem(target)
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        found = _dataclass_problems(obj)
    else:
        found = [(code, message) for code, message in validate(target.name)["errors"] if code in RULES]
        if inspect.isclass(obj) and not _own_init(obj):
            found = [(code, message) for code, message in found if code not in ("PR01", "PR02")]
        if _returns_none(target):
            found = [(code, message) for code, message in found if code != "RT01"]
    if obj.__doc__:
        found += _raises_problem(target)
    return found


def _checked(target: Target) -> list[tuple[str, str]]:
    """:func:`problems_of`, with a docstring numpydoc cannot parse (a section twice, ...) reported as GL00."""
    try:
        return problems_of(target)
    except ValueError as exc:
        return [("GL00", f"numpydoc cannot parse the docstring: {str(exc).splitlines()[0]}")]


def offenders() -> list[str]:
    """Every violation as ``module.name: CODE message``, sorted by name."""
    lines = []
    for target in targets():
        for code, message in _checked(target):
            lines.append(f"{target.name}: {code} {message}")
    return sorted(lines)


def test_the_walk_finds_the_public_api() -> None:
    """The walk reaches every layer and skips private names (a check on the checker, not on the docstrings)."""
    names = {t.name for t in targets()}
    for expected in ("fogbook.allan.allan_deviation", "fogbook.sim.imu.Imu", "fogbook.viz.style.new_figure",
                     "fogbook.book.claims.Claim", "fogbook.studies.ins_errors.monte_carlo"):
        assert expected in names
    assert not any(part.startswith("_") for name in names for part in name.split(".")[1:])


def test_the_raise_rule_reads_only_the_function_itself() -> None:
    """RS01 sees a direct ``raise ValueError(...)`` and ignores one in a nested function (a planted example)."""
    def outer(x):
        def inner():
            raise TypeError("nested")
        if x < 0:
            raise ValueError("x must be >= 0")
        return inner

    assert _own_raises(outer) == {"ValueError"}
    assert _documented_raises("Summary.\n\nRaises\n------\nValueError\n    If x < 0.\n") == {"ValueError"}


def test_every_public_object_is_documented() -> None:
    bad = offenders()
    assert not bad, f"{len(bad)} docstring problems:\n" + "\n".join(bad)
