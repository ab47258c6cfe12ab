"""Releases (issue 26, item 4): one version source, ``fogbook --version``, the changelog and the citation file.

The version has one source, ``fogbook.__version__``: pyproject reads it (``[tool.setuptools.dynamic]``), the
installed metadata carries it, ``fogbook --version`` prints it, and the top entry of ``CHANGELOG.md`` and
``CITATION.cff`` must name the same version and date. ``CITATION.cff`` is validated against the Citation File
Format 1.2.0 JSON schema (vendored, unmodified, in ``tests/fixtures``; its license in the ``.LICENSE.md``
beside it).
"""
from __future__ import annotations

import copy
import hashlib
import json
import os
import re
import subprocess
import sys
from importlib.metadata import version as installed_version
from pathlib import Path

import jsonschema
import pytest
import yaml

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: tomli, which pytest itself requires there
    import tomli as tomllib

import fogbook
from fogbook._deprecation import release_tuple
from fogbook.book.cli import main

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures"
SCHEMA = FIXTURES / "cff-schema-1.2.0.json"
#: the published file's sha256, as its license note records it: the vendored copy is unmodified
SCHEMA_SHA256 = "0b8d22140da702d766df318dcff3a91af2f39521298dcf36d76315fd99cc169b"
#: a release heading of Keep a Changelog: ``## [0.2.0] - 2026-12-24``
RELEASE_HEADING = re.compile(r"^## \[(?P<version>[^\]]+)\] - (?P<date>\d{4}-\d{2}-\d{2})$")


def changelog_entries() -> list[tuple[str, str]]:
    """``(version, date)`` of every ``## `` entry of CHANGELOG.md, top first; any other ``## `` heading fails
    (an "Unreleased" entry is not kept: changes go into the entry of the version being prepared)."""
    entries = []
    for line in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            match = RELEASE_HEADING.match(line)
            assert match, f"CHANGELOG.md: {line!r} is not '## [X.Y.Z] - YYYY-MM-DD'"
            entries.append((match["version"], match["date"]))
    return entries


def citation() -> dict:
    return yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))


def cff_validator() -> jsonschema.Draft7Validator:
    schema = json.loads(SCHEMA.read_text(encoding="utf-8"))
    return jsonschema.Draft7Validator(schema, format_checker=jsonschema.Draft7Validator.FORMAT_CHECKER)


def test_version_command_prints_the_top_changelog_version():
    top_version, _ = changelog_entries()[0]
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    out = subprocess.run([sys.executable, "-m", "fogbook", "--version"], capture_output=True, text=True,
                         cwd=ROOT, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"fogbook {top_version}"
    assert fogbook.__version__ == top_version


def test_version_option_exits_cleanly_in_process(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"fogbook {fogbook.__version__}"


def test_pyproject_reads_the_version_from_the_package():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in project["project"], "a second version in [project]: keep fogbook.__version__ only"
    assert "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "fogbook.__version__"}


def test_installed_metadata_carries_the_version():
    # the installed distribution (editable or wheel) was built from the one source; a mismatch means the
    # environment predates a version change: reinstall (tools/run.py does when pyproject.toml changes)
    assert installed_version("fogbook") == fogbook.__version__


def test_changelog_entries_are_releases_newest_first():
    entries = changelog_entries()
    assert len(entries) >= 2
    versions = [release_tuple(v) for v, _ in entries]
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    dates = [d for _, d in entries]
    assert dates == sorted(dates, reverse=True)


def test_vendored_schema_is_the_published_file():
    assert hashlib.sha256(SCHEMA.read_bytes()).hexdigest() == SCHEMA_SHA256
    assert (FIXTURES / "cff-schema-1.2.0.LICENSE.md").is_file()


def test_citation_file_validates_against_the_cff_schema():
    errors = sorted(cff_validator().iter_errors(citation()), key=lambda e: list(e.path))
    assert not errors, "\n".join(f"{'/'.join(map(str, e.path))}: {e.message}" for e in errors)


@pytest.mark.parametrize("break_it", [
    lambda c: c.pop("authors"),                                   # required
    lambda c: c.update({"date-released": "24.12.2026"}),          # not YYYY-MM-DD
    lambda c: c["references"][0].update({"isbn": "ISBN 978-7"}),  # not an ISBN
    lambda c: c.update({"licence": "MIT"}),                       # misspelt key: additional properties refused
])
def test_schema_check_rejects_a_broken_citation(break_it):
    broken = copy.deepcopy(citation())
    break_it(broken)
    assert list(cff_validator().iter_errors(broken))


def test_citation_names_this_release_and_the_book():
    cff = citation()
    top_version, top_date = changelog_entries()[0]
    assert (cff["version"], cff["date-released"]) == (top_version, top_date)
    books = [r for r in cff["references"] if r["type"] == "book"]
    assert [b["title"] for b in books] == ["光纤惯导技术"]
    assert [a["alias"] for a in books[0]["authors"]] == ["王立冬", "王品"]     # the front matter's "王立冬 王品 著"


def test_book_isbn_check_digit():
    # ISBN-13: the weighted digit sum (weights 1, 3, 1, 3, ...) of all 13 digits is a multiple of 10
    isbn = next(r for r in citation()["references"] if r["type"] == "book")["isbn"]
    digits = [int(ch) for ch in isbn if ch.isdigit()]
    assert len(digits) == 13
    assert sum(d * (3 if i % 2 else 1) for i, d in enumerate(digits)) % 10 == 0
