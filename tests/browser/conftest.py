"""A real JupyterLab in a real (system) Chromium, for the browser tests.

One JupyterLab server per session on 127.0.0.1 (its own config, data, runtime, settings and
workspace folders under a temporary directory; autosave off; every cell rendered, no windowing),
serving a copy of ``notebooks/`` so nothing a test does can touch the repository. Playwright drives
the system Chromium — found at ``$FOGBOOK_CHROMIUM``, on PATH, or at the usual Debian paths; no
browser is downloaded — and every request that does not go to 127.0.0.1 is aborted and recorded.

When Chromium or Playwright is missing the tests are skipped with a message saying how to get
them (``.ci/run`` installs Chromium from the system package manager, so CI always runs them).
Results go to ``build/browser/``: ``latency.json`` and screenshots.
"""
from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from fogbook.book.i18n import install_lab_font

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "browser"
TOKEN = "fogbook-browser-tests"
CHROMIUM_PATHS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/lib/chromium/chromium",
                  "/usr/bin/google-chrome", "/snap/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-default-apps", "--disable-extensions"]
HOW_TO_GET = ("install Chromium (Debian/Ubuntu: apt-get install chromium; macOS: brew install --cask chromium) "
              "or point FOGBOOK_CHROMIUM at a Chromium/Chrome binary, and pip install playwright "
              '(the "browser" extra: pip install -e ".[notebooks,test,browser]"); no browser download is needed')


def find_chromium() -> str | None:
    """The Chromium binary to use, or None."""
    env = os.environ.get("FOGBOOK_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return next((p for p in CHROMIUM_PATHS if Path(p).is_file()), None)


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        if here in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.browser)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _write_settings(folder: Path) -> None:
    settings = {
        "@jupyterlab/docmanager-extension/plugin": {"autosave": False},
        "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},
        "@jupyterlab/apputils-extension/notification": {"fetchNews": "false", "checkForUpdates": False},
    }
    for plugin, values in settings.items():
        target = folder / f"{plugin}.jupyterlab-settings"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(values), encoding="utf-8")


@pytest.fixture(scope="session")
def chromium() -> str:
    path = find_chromium()
    if path is None:
        pytest.skip(f"browser tests need Chromium: {HOW_TO_GET}")
    try:
        import playwright.sync_api  # noqa: F401  (only to test that it is there)
    except ImportError:
        pytest.skip(f"browser tests need Playwright: {HOW_TO_GET}")
    return path


@pytest.fixture(scope="session")
def lab(chromium, tmp_path_factory):
    """Start JupyterLab over a copy of the notebooks; yield its base URL; stop it."""
    tmp = tmp_path_factory.mktemp("lab")
    served = tmp / "notebooks"
    shutil.copytree(ROOT / "notebooks", served, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    _write_settings(tmp / "settings")
    install_lab_font(tmp / "config")        # the Chinese edition's font, served by --LabApp.custom_css
    port = _free_port()
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(tmp / "config"), JUPYTER_DATA_DIR=str(tmp / "data"),
               JUPYTER_RUNTIME_DIR=str(tmp / "runtime"), JUPYTERLAB_WORKSPACES_DIR=str(tmp / "workspaces"))
    env.pop("MPLBACKEND", None)
    log = (tmp / "server.log").open("w")
    server = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", "--ServerApp.ip=127.0.0.1",
         f"--ServerApp.port={port}", f"--IdentityProvider.token={TOKEN}", f"--ServerApp.root_dir={served}",
         f"--LabApp.user_settings_dir={tmp / 'settings'}", f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
         "--LabApp.expose_app_in_browser=True", "--LabApp.custom_css=True", "--LabApp.news_url=", "--ServerApp.open_browser=False"],
        env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            if server.poll() is not None:
                raise RuntimeError(f"JupyterLab exited: {(tmp / 'server.log').read_text()[-2000:]}")
            try:
                urllib.request.urlopen(f"{base}/api/status?token={TOKEN}", timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError("JupyterLab did not start within 90 s")
                time.sleep(0.3)
        yield base
    finally:
        server.terminate()
        try:
            server.wait(15)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


@pytest.fixture(scope="session")
def playwright_session(chromium):
    """The one Playwright of the session (its sync API allows one per thread): every browser is launched
    from it."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        yield pw


@pytest.fixture(scope="session")
def browser(chromium, playwright_session):
    b = playwright_session.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
    try:
        yield b
    finally:
        b.close()


class Offline:
    """Aborts every request that does not go to 127.0.0.1 (or data:/blob:), and keeps the list."""

    def __init__(self) -> None:
        self.blocked: list[str] = []

    def __call__(self, route) -> None:
        url = route.request.url
        if url.startswith(("http://127.0.0.1:", "data:", "blob:", "file://")):
            route.continue_()
        else:
            self.blocked.append(url)
            route.abort()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1280, "height": 900}, device_scale_factor=1)
    offline = Offline()
    context.route("**/*", offline)
    pg = context.new_page()
    pg.offline = offline
    try:
        yield pg
    finally:
        context.close()


@pytest.fixture(scope="session")
def results():
    """Latency records of the session, written to build/browser/latency.json at the end."""
    OUT.mkdir(parents=True, exist_ok=True)
    records: dict = {}
    yield records
    if records:
        (OUT / "latency.json").write_text(json.dumps(records, indent=1), encoding="utf-8")
