"""Offline slides: the scripts nbconvert's reveal.js template loads, copied beside the slides.

nbconvert's slides template loads reveal.js, jQuery and require.js from CDNs, and MathJax from another; with
no network the page is unstyled, one long column. :func:`install` fills ``OUTDIR/slides-assets/`` instead:

- reveal.js 4.0.2 (the version the template is written for), require.js and jQuery from the npm registry,
  fetched with the ordinary client (``npm pack``) once into a cache (``FOGBOOK_CACHE``, default
  ``~/.cache/fogbook``) and unpacked at build time with each package's license file — nothing third-party is
  committed to the repository;
- MathJax 2.7 from the installed ``jupyter-server-mathjax`` (the same copy the HTML pages of
  ``fogbook reproduce`` use).

:func:`urls` gives the exporter's settings for the copied files (relative paths, so the folder can be moved
or copied to a USB stick as a whole).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

__all__ = ["NPM_PACKAGES", "ASSETS", "cache_dir", "install", "urls"]

#: folder beside the slides that holds the copies
ASSETS = "slides-assets"
#: npm package spec -> (folder under ASSETS, files and folders to copy out of the package, relative to package/)
NPM_PACKAGES = {
    "reveal.js@4.0.2": ("reveal.js", ["dist", "plugin", "LICENSE", "package.json"]),
    "requirejs@2.3.6": ("requirejs", ["require.js", "package.json", "README.md"]),
    "jquery@3.5.1": ("jquery", ["dist/jquery.min.js", "LICENSE.txt", "package.json"]),
}
MATHJAX_CONFIG = "MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
MERMAID_STUB = "data:text/javascript,export default {initialize() {}};"


def cache_dir() -> Path:
    """Where fetched npm packages are kept: ``$FOGBOOK_CACHE/npm``, default ``~/.cache/fogbook/npm``.

    Returns
    -------
    Path
        The cache folder (not created here).
    """
    return Path(os.environ.get("FOGBOOK_CACHE") or Path.home() / ".cache" / "fogbook") / "npm"


def _tarball(spec: str, cache: Path) -> Path:
    """The npm tarball of ``spec`` ('reveal.js@4.0.2' -> reveal.js-4.0.2.tgz), fetched by ``npm pack`` once."""
    name, version = spec.rsplit("@", 1)
    path = cache / f"{name.replace('/', '-').lstrip('@')}-{version}.tgz"
    if path.is_file():
        return path
    npm = shutil.which("npm")
    if npm is None:
        raise RuntimeError(f"npm is not installed: cannot fetch {spec} (install Node.js/npm once, or put "
                           f"{path.name} into {cache})")
    cache.mkdir(parents=True, exist_ok=True)
    try:
        done = subprocess.run([npm, "pack", spec, "--silent", "--pack-destination", str(cache)],
                              capture_output=True, text=True, timeout=120)
    except (subprocess.TimeoutExpired, OSError) as err:     # offline: npm waits for the registry
        raise RuntimeError(f"npm pack {spec} failed ({err})") from None
    if done.returncode != 0 or not path.is_file():
        raise RuntimeError(f"npm pack {spec} failed: {done.stderr.strip() or done.stdout.strip()}")
    return path


def _unpack(tgz: Path, target: Path, members: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp, tarfile.open(tgz) as tar:
        try:
            tar.extractall(tmp, filter="data")
        except TypeError:  # Python before 3.10.12 / 3.11.4: no extraction filters (npm tarballs are plain)
            tar.extractall(tmp)
        root = Path(tmp) / "package"
        for member in members:
            src = root / member
            dest = target / Path(member).name if "/" in member and src.is_file() else target / member
            if src.is_dir():
                shutil.copytree(src, dest, dirs_exist_ok=True)
            elif src.is_file():
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest)


def install(outdir: str | Path) -> Path:
    """Fill ``outdir/slides-assets/`` (once) with reveal.js, require.js, jQuery and MathJax.

    Parameters
    ----------
    outdir : path
        The folder the slides are written to.

    Returns
    -------
    Path
        The ``slides-assets`` folder.

    Raises
    ------
    RuntimeError
        When a package can be neither found in the cache nor fetched.
    """
    import jupyter_server_mathjax  # lazy: the `notebooks` extra

    assets = Path(outdir) / ASSETS
    for spec, (folder, members) in NPM_PACKAGES.items():
        target = assets / folder
        if not (target / "package.json").is_file():
            target.mkdir(parents=True, exist_ok=True)
            _unpack(_tarball(spec, cache_dir()), target, members)
    mathjax = assets / "mathjax"
    if not (mathjax / "MathJax.js").is_file():
        shutil.copytree(Path(jupyter_server_mathjax.__file__).parent / "static", mathjax, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("localization"))
    return assets


def urls(prefix: str = ASSETS) -> dict[str, str]:
    """nbconvert SlidesExporter settings that load everything from ``prefix`` (relative to the slides).

    Parameters
    ----------
    prefix : str
        Folder of the local copies, relative to the slides' HTML file.

    Returns
    -------
    dict of str to str
        Exporter trait name → URL (reveal.js, jQuery, require.js, MathJax, a Mermaid stub).
    """
    return {"reveal_url_prefix": f"{prefix}/reveal.js",
            "reveal_theme": "white",          # its font ships with reveal.js; "simple" imports Google Fonts
            "jquery_url": f"{prefix}/jquery/jquery.min.js",
            "require_js_url": f"{prefix}/requirejs/require.js",
            "mathjax_url": f"{prefix}/mathjax/{MATHJAX_CONFIG}",
            # the template imports Mermaid (diagrams, which no fogbook notebook has) from a CDN: a stub instead
            "mermaid_js_url": MERMAID_STUB}
