"""Make fogbook's packaged CJK font: a subset of Noto Sans CJK SC Regular (SIL OFL 1.1).

fogbook draws Chinese in figures with ``fogbook/viz/fonts/FogbookNotoSansSC-Regular.otf``, so a
fresh install needs no system CJK font. The subset keeps every character of GB 2312 (the 6763 Hanzi
and its symbols, the characters Chinese technical texts are set in), CJK punctuation, full-width
forms, and every CJK character that appears in fogbook's sources, notebooks and catalogues; the
family is renamed ("Fogbook Noto Sans SC") so that matplotlib never confuses it with a system
Noto Sans CJK (the OFL asks a modified font to carry its own name; Noto has no reserved font name).

    python tools/make_cjk_font.py SOURCE.ttc|SOURCE.otf [--face N]

SOURCE is the full Noto Sans CJK (e.g. Debian's fonts-noto-cjk ``NotoSansCJK-Regular.ttc``, whose
face 2 is SC, or the upstream ``NotoSansCJKsc-Regular.otf``). ``tests/test_viz_fonts.py`` checks that
every CJK character in the repository is in the packaged font.
"""
from __future__ import annotations

import argparse
import re
from pathlib import Path

from fontTools import subset
from fontTools.ttLib import TTFont

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "fogbook" / "viz" / "fonts" / "FogbookNotoSansSC-Regular.otf"
FAMILY = "Fogbook Noto Sans SC"
_CJK = re.compile(r"[\u2000-\u206f\u2100-\u22ff\u3000-\u303f\u3400-\u9fff\uff00-\uffef]")


def gb2312_characters() -> set[str]:
    """Every character GB 2312 encodes (rows 0xA1-0xF7, cells 0xA1-0xFE)."""
    chars = set()
    for row in range(0xA1, 0xF8):
        for cell in range(0xA1, 0xFF):
            try:
                chars.add(bytes((row, cell)).decode("gb2312"))
            except UnicodeDecodeError:
                continue
    return chars


def repository_characters() -> set[str]:
    """CJK characters used anywhere in fogbook's code, notebooks, catalogues and data."""
    chars: set[str] = set()
    for pattern in ("fogbook/**/*.py", "notebooks/**/*.ipynb", "notebooks/**/*.json", "data/*.csv", "*.md"):
        for path in ROOT.glob(pattern):
            chars.update(_CJK.findall(path.read_text(encoding="utf-8", errors="ignore")))
    return chars


def make_font(source: Path, face: int) -> Path:
    font = TTFont(source, fontNumber=face)
    options = subset.Options()
    options.name_IDs = ["*"]
    options.name_languages = ["*"]
    options.layout_features = ["*"]
    options.notdef_outline = True
    keep = gb2312_characters() | repository_characters() | {chr(c) for c in range(0x3000, 0x3040)} \
        | {chr(c) for c in range(0xFF01, 0xFF5F)}
    subsetter = subset.Subsetter(options)
    subsetter.populate(unicodes=[ord(c) for c in keep])
    subsetter.subset(font)
    names = font["name"]
    for record in list(names.names):
        if record.nameID in (1, 16):
            record.string = FAMILY
        elif record.nameID in (4,):
            record.string = f"{FAMILY} Regular"
        elif record.nameID == 6:
            record.string = "FogbookNotoSansSC-Regular"
        elif record.nameID == 3:
            record.string = f"{record.toUnicode()};fogbook subset"
    if "CFF " in font:
        cff = font["CFF "].cff
        cff.fontNames = ["FogbookNotoSansSC-Regular"]
        top = cff.topDictIndex[0]
        top.FullName = f"{FAMILY} Regular"
        top.FamilyName = FAMILY
    TARGET.parent.mkdir(parents=True, exist_ok=True)
    font.save(TARGET)
    return TARGET


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("--face", type=int, default=2, help="face of a collection (2 = SC in Noto Sans CJK)")
    args = parser.parse_args()
    target = make_font(args.source, args.face)
    print(f"wrote {target} ({target.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
