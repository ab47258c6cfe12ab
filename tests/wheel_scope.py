"""Which tests the installed-wheel stage runs, shared by ``tests/test_wheel.py`` (which runs them against the
wheel in a fresh environment) and ``tests/conftest.py`` (which, given :data:`STAGE_OPTION`, leaves them out of
the checkout's run so that ``tools/run.py test`` runs each library test once — against the installed package,
where a file missing from the wheel is noticed). A plain ``pytest`` runs everything against the checkout.
"""
from __future__ import annotations

#: the option of the checkout's stage of ``tools/run.py test``: the library tests run in the wheel's stage
STAGE_OPTION = "--library-tests-in-wheel"

#: test files that need what the fresh environment leaves out, and why
NEEDS_MORE = {
    "tests/browser": "a real Chromium and Playwright",
    "tests/test_install_layout.py": "an editable install of a checkout",
    "tests/test_startup.py": "`python -m fogbook` run from the checkout, and the notebook stack to hide",
    "tests/test_reproduce.py": "the notebook stack (nbclient, a kernel, MathJax) to execute notebooks",
    "tests/test_claims_robustness.py": "the notebook stack to re-run notebooks",
    "tests/test_notebook_claims.py": "the notebook stack (nbval's cells)",
    "tests/test_notebook_hygiene.py": "the notebook stack",
    "tests/test_notebook_standard.py": "the notebook stack",
    "tests/test_nbgrader_course.py": "nbgrader and a Jupyter kernel",
    "tests/test_classroom.py": "the notebook stack",
    "tests/test_slides.py": "the notebook stack (nbconvert's reveal.js export with a kernel)",
    "tests/test_hubs.py": "the notebook stack",
    "tests/test_apidoc.py": "the notebook stack (it imports every module, fogbook.book.nbtools too)",
    "tests/test_docstrings.py": "the notebook stack (it imports every module, fogbook.book.nbtools too)",
    "tests/test_course.py::test_slides_are_reveal_js": "jupyter-server-mathjax (the slides' offline MathJax)",
    "tests/test_notebook_stability.py": "nbval (it runs pytest with the project's nbval options)",
    "tests/test_i18n_docs.py": "a checkout: it reads README.md and notebooks/COURSE.md beside the package",
    "tests/test_reproduce_editions.py": "the notebook stack (fogbook.book.reproduce runs notebooks)",
    "tests/test_gallery_editions.py": "a checkout: the Chinese claims catalogue notebooks/zh/claims.json",
    "tests/test_package_data.py": "a checkout and setuptools: it tests the build backend and the editable install",
    "tests/test_viz_fonts.py::test_chinese_draws_from_the_packaged_font_with_no_system_font":
        "the source tree: it puts the tree on PYTHONPATH for its subprocess",
}


def runs_in_wheel_stage(nodeid: str) -> bool:
    """Whether the wheel stage runs the test ``nodeid`` (relative to the repository root): a Python test under
    ``tests/`` that is not the wheel test itself and needs nothing :data:`NEEDS_MORE` names."""
    path = nodeid.split("::", 1)[0]
    if not (path.startswith("tests/") and path.endswith(".py")) or path == "tests/test_wheel.py":
        return False
    return not any(nodeid == name or nodeid.startswith(name + "::") or path == name or path.startswith(name + "/")
                   for name in NEEDS_MORE)
