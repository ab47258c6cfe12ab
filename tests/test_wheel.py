"""The built package on its own (issue 26, items 1-2): the sdist, the wheel, and the wheel installed.

A module fixture runs ``python -m build`` on the checkout into a temporary folder, unpacks the sdist and
makes a fresh virtual environment holding the wheel, with no checkout on ``sys.path`` (every command runs
from an empty temporary folder). Its dependencies are not downloaded again: the fresh environment sees
(through one ``.pth`` line) a folder of links to this environment's copies of exactly the distributions the
wheel's own metadata requires — the core dependencies and the ``test`` extra, less nbval and the notebook
stack it brings, plus :data:`ALSO` (nbformat and nbconvert for ``fogbook course release``, ipywidgets for the
sliders) — so a dependency the wheel forgot to declare fails here. In it, the library tests of the unpacked
sdist run (:data:`NEEDS_MORE` lists the tests left out, each with what it needs), then ``fogbook analyse`` on a
packaged example, ``fogbook course release``, ``fogbook claims`` and the glossary. The expectations are the
checkout's own files, read here directly.

Marked ``wheel``: ``tools/run.py test`` runs it as its third stage, alone; select it with
``pytest -p no:xdist -m wheel tests/test_wheel.py``. Its cost is the build and one more run of the library
tests on two workers (environment.md, "From the wheel").
"""
from __future__ import annotations

import csv
import importlib.metadata
import importlib.util
import json
import os
import subprocess
import sys
import tarfile
import venv
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from wheel_scope import NEEDS_MORE, STAGE_OPTION

ROOT = Path(__file__).resolve().parents[1]

#: distributions of the `test` extra left out of the fresh environment: nbval runs notebooks (and brings
#: ipykernel, jupyter_client ...), the notebook tests are not library tests
LEFT_OUT = {"nbval"}
#: from the `notebooks` extra: nbformat and nbconvert for `fogbook course release`, ipywidgets for the sliders
#: the viz tests build; and pytest-xdist, to run the library tests on two workers
ALSO = ("nbformat", "nbconvert", "ipywidgets", "pytest-xdist")


def _checkout_files(*patterns: str) -> list[str]:
    names = sorted({p.relative_to(ROOT).as_posix() for pat in patterns for p in ROOT.glob(pat) if p.is_file()})
    assert names, patterns
    return names


#: what the sdist must hold, by repository path: the tests, the notebooks, the data, the build backend
SDIST_HOLDS = ("tests/*.py", "tests/browser/*.py", "notebooks/*.ipynb", "notebooks/*.md", "notebooks/exercises/*.ipynb",
               "data/*", "data/*/*", "tools/packaging/*.py", "benchmarks/*.py")
#: what the installed package must carry, by repository path (the issue's list)
CARRIED = ("data/glossary.csv", "data/examples/*.csv", "data/psins/*", "notebooks/exercises/*.ipynb")


@dataclass(frozen=True)
class Built:
    """What the fixture made: the two archives, the unpacked sdist and the fresh environment."""

    sdist: Path
    wheel: Path
    source: Path          # the unpacked sdist
    python: Path          # the fresh environment's interpreter
    site: Path            # its site-packages, where the wheel went
    work: Path            # an empty folder every command runs from
    checkout: tuple[str, ...]   # the checkout's files the sdist must hold, listed just before the build

    def run(self, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
        """Run ``args`` (``fogbook`` or ``python`` first) in the fresh environment, from :attr:`work`."""
        exe = self.python if args[0] == "python" else self.python.with_name(args[0])
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FOGBOOK_PSINS", "VIRTUAL_ENV")}
        env.update(MPLBACKEND="Agg", FOGBOOK_WHEEL_SITE=str(self.site))
        return subprocess.run([str(exe), *args[1:]], capture_output=True, text=True, cwd=self.work, env=env,
                              timeout=timeout)


def _build(outdir: Path) -> tuple[Path, Path]:
    if importlib.util.find_spec("build") is None:
        pytest.skip("the `build` package is missing (it is in the test extra: pip install -e '.[test]')")
    out = subprocess.run([sys.executable, "-m", "build", "--outdir", str(outdir), str(ROOT)],
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, f"python -m build failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    (sdist,), (wheel,) = outdir.glob("*.tar.gz"), outdir.glob("*.whl")
    return sdist, wheel


def _wheel_requirements(wheel: Path) -> list[Requirement]:
    """The wheel's own Requires-Dist: the core dependencies and the ``test`` extra, less :data:`LEFT_OUT`."""
    with zipfile.ZipFile(wheel) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode("utf-8").splitlines()
    reqs = [Requirement(line.split(":", 1)[1]) for line in lines if line.startswith("Requires-Dist:")]
    chosen = [r for r in reqs if r.marker is None or r.marker.evaluate({"extra": "test"})]
    return [r for r in chosen if canonicalize_name(r.name) not in LEFT_OUT] + [Requirement(n) for n in ALSO]


def _closure(roots: list[Requirement]) -> dict[str, importlib.metadata.Distribution]:
    """Every installed distribution that ``roots`` need, following each one's requirements (and extras)."""
    found, todo = {}, list(roots)
    while todo:
        req = todo.pop()
        name = canonicalize_name(req.name)
        if name in found:
            continue
        found[name] = dist = importlib.metadata.distribution(req.name)
        for text in dist.requires or []:
            sub = Requirement(text)
            if sub.marker is None or any(sub.marker.evaluate({"extra": e}) for e in (*req.extras, "")):
                todo.append(sub)
    return found


def _link_farm(dists: dict[str, importlib.metadata.Distribution], farm: Path) -> None:
    """A folder of links to the top-level files of ``dists`` (their packages, modules and .dist-info)."""
    farm.mkdir()
    for dist in dists.values():
        tops = {Path(str(f)).parts[0] for f in dist.files or []}
        for top in sorted(t for t in tops if t not in ("..", "__pycache__") and not t.endswith(".pth")):
            link = farm / top
            if not link.exists():
                link.symlink_to(Path(dist.locate_file(top)).resolve())


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Built:
    tmp = tmp_path_factory.mktemp("wheel")
    checkout = _checkout_files(*SDIST_HOLDS)
    sdist, wheel = _build(tmp / "dist")
    with tarfile.open(sdist) as tar:
        tar.extractall(tmp / "src", **({"filter": "data"} if hasattr(tarfile, "data_filter") else {}))
    (source,) = (tmp / "src").iterdir()
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=False, symlinks=os.name != "nt").create(env_dir)
    python = env_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    try:
        _link_farm(_closure(_wheel_requirements(wheel)), tmp / "deps")
    except OSError as exc:                     # e.g. Windows without the right to make symbolic links
        pytest.skip(f"cannot link this environment's packages for the fresh environment: {exc}")
    (site / "_fogbook_test_deps.pth").write_text(f"{tmp / 'deps'}\n", encoding="utf-8")
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet",
                              "--no-deps", "--no-index", "--no-compile", str(wheel)], capture_output=True, text=True)
    assert install.returncode == 0, install.stderr[-3000:]
    (tmp / "work").mkdir()
    return Built(sdist, wheel, source, python, site, tmp / "work", tuple(checkout))


@pytest.mark.wheel
def test_sdist_holds_the_tests_the_notebooks_and_the_data(built):
    with tarfile.open(built.sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert not [n for n in built.checkout if n not in names]
    assert not [n for n in names if n.endswith(".pyc") or "__pycache__" in n or ".ipynb_checkpoints" in n]


@pytest.mark.wheel
def test_wheel_carries_the_data_and_the_exercises_unchanged(built):
    with zipfile.ZipFile(built.wheel) as z:
        for name in _checkout_files(*CARRIED):
            assert z.read(f"fogbook/_packaged/{name}") == (ROOT / name).read_bytes(), name
        notice = z.read("fogbook/_packaged/data/psins/README.md").decode("utf-8")
    assert "BSD 2-clause" in notice and "Copyright (c) 2009-2015, Gongmin Yan" in notice   # the record's license


@pytest.mark.wheel
def test_fresh_environment_imports_the_wheel_and_no_checkout(built):
    code = ("import json, sys, fogbook, fogbook.data as d; print(json.dumps([fogbook.__file__, "
            "str(d.resource('data/glossary.csv')), str(d.DATA_DIR), sys.path]))")
    out = built.run("python", "-c", code)
    assert out.returncode == 0, out.stderr[-3000:]
    package, glossary, data_dir, path = json.loads(out.stdout)
    for p in (package, glossary, data_dir):
        assert Path(p).is_relative_to(built.site), p
    for p in filter(None, path):                  # '' is the empty work folder
        where = Path(p).resolve()
        assert where not in (ROOT, built.source) and ROOT not in where.parents, f"{p} on sys.path"


@pytest.mark.wheel
def test_glossary_and_the_real_record_load_from_the_wheel(built):
    with (ROOT / "data" / "glossary.csv").open(encoding="utf-8", newline="") as fh:
        rows = [r for r in list(csv.reader(fh))[1:] if any(c.strip() for c in r)]
    code = ("from fogbook.book.glossary import load_glossary; from fogbook.data import read_psins_imu; "
            "t = load_glossary(); r = read_psins_imu(); print(len(t), t[0].chinese, r.n)")
    out = built.run("python", "-c", code)
    assert out.returncode == 0, out.stderr[-3000:]
    # 184,718 samples: data/psins/README.md, read from the record's header and line count
    assert out.stdout.split() == [str(len(rows)), rows[0][0].strip(), "184718"]


@pytest.mark.wheel
def test_analyse_runs_on_a_packaged_example(built):
    example = built.site / "fogbook" / "_packaged" / "data" / "examples" / "fog_static_10hz.csv"
    out = built.run("fogbook", "analyse", str(example), "--fs", "10", "--units", "deg/h", "--out", "report",
                    "--quiet", "--no-figures")
    assert out.returncode == 0, out.stderr[-3000:]
    doc = json.loads((built.work / "report" / "noise_report.json").read_text(encoding="utf-8"))
    assert [a["name"] for a in doc["axes"]] == ["gyro_x", "gyro_y", "gyro_z"]   # the file's header, t_s not an axis


@pytest.mark.wheel
def test_course_release_writes_the_student_notebooks(built):
    out = built.run("fogbook", "course", "release", "released", "--plain")
    assert out.returncode == 0, out.stderr[-3000:]
    sources = [p.name for p in sorted((ROOT / "notebooks" / "exercises").glob("*.ipynb"))]
    assert sorted(p.name for p in (built.work / "released" / "student").glob("*.ipynb")) == sources
    assert sorted(p.name for p in (built.work / "released" / "solutions").glob("*.ipynb")) == sources


@pytest.mark.wheel
def test_claims_outside_a_checkout_says_how_to_get_a_ledger(built):
    out = built.run("fogbook", "claims")
    assert out.returncode == 1
    assert "git clone" in out.stderr and "--ledger FILE" in out.stderr


@pytest.mark.wheel
def test_library_tests_pass_against_the_installed_wheel(built):
    # node ids are relative to the sdist's root (its pyproject.toml), paths to --ignore are absolute
    ignored = [f"--deselect={name}" if "::" in name else f"--ignore={built.source / name}" for name in NEEDS_MORE]
    report = built.work / "library-tests.xml"
    out = built.run("python", "-m", "pytest", str(built.source / "tests"), *ignored, "-o", "addopts=",
                    "-p", "no:cacheprovider", "-m", "not wheel and not browser", "-n", "2", "-q", "-rs",
                    f"--junitxml={report}", timeout=3600)
    tail = "\n".join(out.stdout.splitlines()[-40:])
    assert out.returncode == 0, tail
    cases = {c.get("name"): c for c in ElementTree.parse(report).iter("testcase")}
    assert len(cases) > 500, tail                      # the library tests ran, not a handful
    check = cases["test_fogbook_is_imported_from_the_wheel"]
    assert not list(check), ElementTree.tostring(check, encoding="unicode")   # no <skipped>/<failure> child


def test_fogbook_is_imported_from_the_wheel():
    """Inside the run of :func:`test_library_tests_pass_against_the_installed_wheel`: fogbook is the wheel's."""
    site = os.environ.get("FOGBOOK_WHEEL_SITE")
    if not site:
        pytest.skip("runs only inside the installed-wheel test run (tests/test_wheel.py, marker wheel)")
    import fogbook

    assert Path(fogbook.__file__).resolve().is_relative_to(Path(site).resolve()), fogbook.__file__
