"""pytest set-up for the notebooks named alone (``pytest -p no:xdist notebooks/NAME.ipynb``): the configuration's
``--dist loadscope`` is accepted when pytest-xdist is off, as ``tests/conftest.py`` does for the tests."""
import contextlib


def pytest_addoption(parser, pluginmanager):
    """Register a stand-in ``--dist`` when pytest-xdist is switched off or not installed."""
    if not pluginmanager.has_plugin("xdist"):
        with contextlib.suppress(ValueError):          # tests/conftest.py registered it already
            parser.addoption("--dist", default="no", help="pytest-xdist's distribution mode (unused: xdist is off)")
