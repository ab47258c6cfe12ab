"""Give each markdown heading cell of the chapter notebooks a slide type, for `fogbook course slides`.

    python tools/slide_tags.py            # tag notebooks/*.ipynb, except the ones named in --skip
    python tools/slide_tags.py --check    # exit 1 if a heading cell has no slide type (changes nothing)

Only ``metadata.slideshow = {"slide_type": "slide"}`` is added, to markdown cells whose text starts with a
``#`` heading and that have no slide type yet; nothing is executed and no output or other metadata is touched
(the file is written back in nbformat's own JSON layout, so the diff is the added lines only). Cells without
a slide type follow the previous slide, so each heading starts a slide holding its section.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: notebooks to leave alone by default (none: every chapter notebook carries its slide tags)
DEFAULT_SKIP = ""
SLIDE = {"slide_type": "slide"}


def is_heading(cell: dict) -> bool:
    return cell.get("cell_type") == "markdown" and "".join(cell.get("source", "")).lstrip().startswith("#")


def untagged_headings(nb: dict) -> list[int]:
    return [i for i, c in enumerate(nb["cells"]) if is_heading(c) and "slideshow" not in c.get("metadata", {})]


def tag(nb: dict) -> int:
    """Add the slide type to every untagged heading cell of ``nb``; return how many were tagged."""
    todo = untagged_headings(nb)
    for i in todo:
        nb["cells"][i].setdefault("metadata", {})["slideshow"] = dict(SLIDE)
    return len(todo)


def dumps(nb: dict) -> str:
    """nbformat's on-disk layout (indent 1, sorted keys, UTF-8, final newline)."""
    return json.dumps(nb, indent=1, ensure_ascii=False, sort_keys=True) + "\n"


def chapter_notebooks(folder: Path, skip: set[str]) -> list[Path]:
    return [p for p in sorted(folder.glob("[0-9][0-9]*.ipynb")) if p.name.split("-", 1)[0] not in skip]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/slide_tags.py", description=__doc__.splitlines()[0])
    parser.add_argument("--skip", default=DEFAULT_SKIP, help="comma list of notebook numbers to leave alone (default: none)")
    parser.add_argument("--check", action="store_true", help="only report untagged heading cells")
    parser.add_argument("--folder", default=str(ROOT / "notebooks"))
    args = parser.parse_args(argv)
    skip = {s for s in args.skip.split(",") if s}
    missing = 0
    for path in chapter_notebooks(Path(args.folder), skip):
        raw = path.read_text(encoding="utf-8")
        nb = json.loads(raw)
        if dumps(nb) != raw:
            print(f"{path.name}: not in nbformat's layout, left alone", file=sys.stderr)
            continue
        if args.check:
            missing += len(untagged_headings(nb))
            continue
        count = tag(nb)
        if count:
            path.write_text(dumps(nb), encoding="utf-8")
        print(f"{path.name}: {count} heading cell(s) tagged")
    return 1 if args.check and missing else 0


if __name__ == "__main__":
    raise SystemExit(main())
