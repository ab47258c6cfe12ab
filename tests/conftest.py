"""Shared pytest set-up: a non-interactive matplotlib backend, no figure leaks, and the pytest configuration's
``--dist loadscope`` accepted when pytest-xdist is off."""
import contextlib
import os

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from wheel_scope import STAGE_OPTION, runs_in_wheel_stage  # noqa: E402

# A figure that draws a missing-glyph box fails: the notebooks' kernels (nbval starts them with this
# environment) turn matplotlib's "Glyph ... missing from font(s)" warning into an error; the unit tests do
# the same through pyproject's filterwarnings. The packaged CJK font (fogbook.viz.style) must cover it.
os.environ["PYTHONWARNINGS"] = ",".join(w for w in (os.environ.get("PYTHONWARNINGS", ""), "error:Glyph:UserWarning") if w)


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every pyplot figure a test left open."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def pytest_addoption(parser, pluginmanager):
    """Accept the ``--dist`` that the configuration's addopts passes to pytest-xdist when xdist is switched off
    (``-p no:xdist``) or not installed (``notebooks/conftest.py`` does the same when only notebooks are named)."""
    parser.addoption(STAGE_OPTION, action="store_true", default=False,
                     help="leave out the library tests that tests/test_wheel.py runs against the installed wheel "
                          "(tools/run.py test uses it, so each runs once, against the package)")
    if not pluginmanager.has_plugin("xdist"):
        with contextlib.suppress(ValueError):          # the notebooks' conftest registered it already
            parser.addoption("--dist", default="no", help="pytest-xdist's distribution mode (unused: xdist is off)")


def pytest_collection_modifyitems(config, items):
    """With :data:`wheel_scope.STAGE_OPTION`, deselect the library tests the wheel stage runs (and say so)."""
    if not config.getoption(STAGE_OPTION):
        return
    kept = [item for item in items if not runs_in_wheel_stage(item.nodeid)]
    left = [item for item in items if runs_in_wheel_stage(item.nodeid)]
    if left:
        config.hook.pytest_deselected(items=left)
        items[:] = kept
        print(f"\n{len(left)} library tests left to the installed-wheel stage (tests/test_wheel.py)")
