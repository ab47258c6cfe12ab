"""The CJK font that comes with fogbook (fogbook/viz/fonts/), used whatever fonts the machine has.

This machine may have a system CJK font (CI's does not): the subprocess test hides every font outside
matplotlib's own and fogbook's, then draws Chinese and fails on any "Glyph ... missing" warning; its
control (the same text with the CJK font left out) must warn, so the hiding is known to work.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import matplotlib
import pytest
from fontTools.ttLib import TTFont
from matplotlib import font_manager

from fogbook.viz import style as S

ROOT = Path(__file__).resolve().parents[1]
_CJK = re.compile(r"[\u3000-\u303f\u3400-\u9fff\uff00-\uffef]")


def test_the_font_and_its_license_are_packaged():
    assert S.CJK_FONT_FILE.is_file()
    license_text = (S.CJK_FONT_FILE.parent / "OFL.txt").read_text(encoding="utf-8")
    assert "SIL OPEN FONT LICENSE Version 1.1" in license_text and "Adobe" in license_text
    name = TTFont(S.CJK_FONT_FILE)["name"]
    assert name.getDebugName(1) == S.CJK_FONT_FAMILY
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '"fogbook.viz" = ["fonts/*.otf", "fonts/OFL.txt"]' in pyproject      # shipped in the wheel


def test_matplotlib_finds_the_packaged_file_not_a_system_font():
    assert S.cjk_font() == S.CJK_FONT_FAMILY
    found = font_manager.findfont(font_manager.FontProperties(family=S.CJK_FONT_FAMILY), fallback_to_default=False)
    assert Path(found).resolve() == S.CJK_FONT_FILE.resolve()


def _repository_chinese() -> set[str]:
    """Every CJK character a figure, a slider, a feedback message or a Chinese notebook can show."""
    chars: set[str] = set()
    for path in list((ROOT / "fogbook").rglob("*.py")) + list((ROOT / "notebooks").rglob("*.json")):
        chars.update(_CJK.findall(path.read_text(encoding="utf-8", errors="ignore")))
    for path in (ROOT / "notebooks").rglob("*.ipynb"):
        chars.update(_CJK.findall(path.read_text(encoding="utf-8", errors="ignore")))
    return chars


def test_every_chinese_character_of_the_repository_is_in_the_font():
    cmap = TTFont(S.CJK_FONT_FILE).getBestCmap()
    missing = sorted(c for c in _repository_chinese() if ord(c) not in cmap)
    assert not missing, (f"{len(missing)} characters are not in the packaged font: {''.join(missing[:60])}; "
                         "remake it: python tools/make_cjk_font.py /path/to/NotoSansCJK-Regular.ttc")


_HIDDEN = r"""
import json, sys, warnings
from pathlib import Path
import matplotlib
matplotlib.use("Agg")
from matplotlib import font_manager as fm
own = Path(matplotlib.get_data_path()).resolve()
fm.fontManager.ttflist = [f for f in fm.fontManager.ttflist if own in Path(f.fname).resolve().parents]
fm.fontManager._findfont_cached.cache_clear()
import matplotlib.pyplot as plt
out = {"fonts": sorted({f.name for f in fm.fontManager.ttflist})}
text = "光纤陀螺 · 零偏不稳定性 (°/h)"
with warnings.catch_warnings(record=True) as control:
    warnings.simplefilter("always")
    fig, ax = plt.subplots(); ax.set_title(text); fig.canvas.draw(); plt.close(fig)
# matplotlib 3.9 on: "Glyph N (...) missing from font(s) X."; 3.8: "Glyph N (...) missing from current font."
glyph = lambda w: str(w.message).startswith("Glyph") and " missing from " in str(w.message)
out["control_warnings"] = [str(w.message) for w in control if glyph(w)]
from fogbook.viz import style as S
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    fig, ax = S.new_figure(); ax.set_title(text); ax.set_xlabel("时间 (s)"); fig.canvas.draw()
    fig.savefig(sys.argv[1] + ".png"); fig.savefig(sys.argv[1] + ".pdf"); plt.close(fig)
    S.set_style()
    fig, ax = plt.subplots(); ax.set_title(text); fig.canvas.draw(); plt.close(fig)
out["warnings"] = [str(w.message) for w in caught if glyph(w)]
out["cjk"] = fm.findfont(fm.FontProperties(family=S.cjk_font()), fallback_to_default=False)
print(json.dumps(out))
"""


def test_chinese_draws_from_the_packaged_font_with_no_system_font(tmp_path):
    """A fresh matplotlib (its own font cache) that sees no font but its own DejaVu and fogbook's."""
    env = {"MPLCONFIGDIR": str(tmp_path / "mpl"), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path),
           "FONTCONFIG_FILE": str(tmp_path / "none.conf"), "PYTHONPATH": str(ROOT)}
    (tmp_path / "none.conf").write_text('<?xml version="1.0"?><fontconfig></fontconfig>', encoding="utf-8")
    run = subprocess.run([sys.executable, "-c", _HIDDEN, str(tmp_path / "figure")], env=env, capture_output=True,
                         text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["control_warnings"], f"the control drew Chinese: a system CJK font is still visible ({out['fonts']})"
    assert not any("CJK" in f for f in out["fonts"]), out["fonts"]
    assert out["warnings"] == []
    assert Path(out["cjk"]).resolve() == S.CJK_FONT_FILE.resolve()
    assert (tmp_path / "figure.pdf").read_bytes()[:5] == b"%PDF-"


def test_missing_glyph_warning_fails_a_test():
    """pyproject's filterwarnings turns the warning into an error here (and tests/conftest into one in the
    notebook kernels), so a box in a figure cannot pass unseen."""
    with pytest.raises(UserWarning, match="missing from font"):
        warnings.warn("Glyph 31995 (\\N{CJK UNIFIED IDEOGRAPH-7CFB}) missing from font(s) DejaVu Sans.", UserWarning)
    assert "error:Glyph:UserWarning" in os.environ["PYTHONWARNINGS"]
    assert matplotlib.get_backend().lower() == "agg"


def test_bold_chinese_text_is_drawn_without_a_font_weight_warning(caplog):
    """The packaged font has one weight; it is registered as the bold face too, so a bold title in Chinese
    (or any bold text, the CJK family being in every fallback list) draws without matplotlib's
    "Failed to find font weight bold" warning, which the browser tests read as a failing cell's stderr."""
    S.set_style()
    fig, ax = S.new_figure()
    ax.set_title("阿伦方差 Allan", fontweight="bold")
    ax.set_xlabel("时间 τ (s)")
    with caplog.at_level("WARNING", logger="matplotlib.font_manager"):
        fig.canvas.draw()
    assert not [r for r in caplog.records if "findfont" in r.getMessage()], caplog.text
    weights = {f.weight for f in font_manager.fontManager.ttflist if Path(f.fname) == S.CJK_FONT_FILE}
    numeric = {w if isinstance(w, int) else font_manager.weight_dict[w] for w in weights}   # "bold" -> 700
    assert {400, 700} <= numeric
