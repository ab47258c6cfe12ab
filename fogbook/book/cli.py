"""The ``fogbook`` command line (also ``python -m fogbook``).

Sub-commands::

    fogbook reproduce [--lang zh|en|all] [--only NAME ...] [--build DIR] [--notebooks DIR] [--timeout S] [--jobs N]
    fogbook claims [--build DIR | --ledger FILE] [--notebook NAME ...] [--verdict V ...] [--group G ...]
                   [--markdown] [--width N] [--recheck]
    fogbook analyse FILE [--fs HZ] [--units U[,U...] | gyro=U,accel=U | COL=U,...] [--columns C[,C...]]
                         [--delimiter D] [--decimal .|,] [--time COL|none] [--range KIND=R,...]
                         [--strict | --no-check] [--format auto|psins|text|npy|raw|mat|rosbag] [--topic T]
                         [--raw-columns K] [--raw-dtype T] [--overlapping | --non-overlapping] [--out DIR] [--no-figures] [--quiet]
    fogbook course release OUTDIR [--source DIR] [--plain]
    fogbook course init DIR [--seed N] [--source DIR] [--force]
    fogbook course slides NOTEBOOK OUTDIR

``reproduce`` executes the notebooks headless into the build folder (see
:mod:`fogbook.book.reproduce`) and exits 1 if any notebook failed, 2 on a usage error
(for example ``--only`` naming no notebook). ``claims`` prints the claim ledger
collected by the last ``reproduce``, wrapped, with source, quantity, condition, criterion and its
reason, in three groups (verdicts on the book, fogbook's own conclusions, model checks), filtered by
notebook, verdict or group, or as Markdown; ``--recheck`` recomputes every verdict from the stored
records and exits 1 on any disagreement. ``analyse`` prints the IMU noise report of a
recorded file and writes its JSON and figures (:mod:`fogbook.book.analyse`), after checking the
record (gaps, knocks, saturation, steps, units; ``--strict`` refuses a flawed record); it exits 2
when the file is malformed (the message names the line), an option is missing or ``--strict`` refuses.
``course`` is the lecturer's tooling (:mod:`fogbook.book.course`): student and solution versions of
the exercise notebooks, a graded nbgrader course with its own inputs and hidden tests
(:mod:`fogbook.book.coursedir`), and reveal.js slides.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from .. import __version__
from .._extras import MissingExtraError
from .claims import GROUPS, VERDICTS

# Start-up: only the parser's needs are imported above (claims is numpy and the standard library), so
# `fogbook --help` and `fogbook analyse --help` answer at once. Each sub-command imports its module after
# its arguments are parsed (`# lazy:` below; tests/test_startup.py keeps scipy, matplotlib and the
# notebook stack out of the start-up). `fogbook analyse` needs the core install only; `reproduce` and
# `course` need the `notebooks` extra and say so when it is missing.

__all__ = ["build_parser", "main"]


def _default_jobs() -> int:
    return 2 if (os.cpu_count() or 1) >= 2 else 1


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``fogbook`` command.

    Returns
    -------
    argparse.ArgumentParser
        With one sub-command per tool (``fogbook --help`` lists them).
    """
    parser = argparse.ArgumentParser(
        prog="fogbook",
        description="Companion to 'Fiber-Optic Gyro Inertial Navigation Technology': "
        "reproduce the notebooks and their claims.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{reproduce,claims,analyse,course}")

    rep = sub.add_parser("reproduce", help="execute every notebook headless into the build folder")
    rep.add_argument("--only", action="extend", nargs="+", metavar="NAME", default=[],
                     help="run only notebooks whose name contains NAME (e.g. 02 or Allan); repeatable")
    rep.add_argument("--build", type=Path, default=None, metavar="DIR",
                     help="output folder (default: build/ next to the notebooks folder)")
    rep.add_argument("--notebooks", type=Path, default=None, metavar="DIR",
                     help="notebook folder (default: the repository's notebooks/, else ./notebooks)")
    rep.add_argument("--timeout", type=float, default=600.0, metavar="S",
                     help="per-cell timeout in seconds (default 600)")
    rep.add_argument("--jobs", type=int, default=_default_jobs(), metavar="N",
                     help="notebooks run at the same time (default: 2 on a machine with 2+ cores)")
    rep.add_argument("--budget", type=float, default=None, metavar="S",
                     help="per-notebook time budget in seconds; slower runs are flagged (default 20)")
    rep.add_argument("--lang", choices=("all", "en", "zh"), default="all",
                     help="edition(s) to build: English into the build folder, Chinese (notebooks/zh) into its "
                          "zh/ (default: all)")

    cl = sub.add_parser("claims", help="print the claim ledger of the last reproduce run")
    cl.add_argument("--build", type=Path, default=None, metavar="DIR",
                    help="build folder to read (default: build/ next to the notebooks folder)")
    cl.add_argument("--notebooks", type=Path, default=None, metavar="DIR", help=argparse.SUPPRESS)
    cl.add_argument("--notebook", action="extend", nargs="+", default=[], metavar="NAME",
                    help="only claims of notebooks whose name contains NAME (e.g. 08); repeatable")
    cl.add_argument("--verdict", action="extend", nargs="+", default=[], choices=VERDICTS, metavar="V",
                    help=f"only claims with verdict V ({', '.join(VERDICTS)}); repeatable")
    cl.add_argument("--group", action="extend", nargs="+", default=[], choices=GROUPS, metavar="G",
                    help="only claims of group G: book (verdicts on the book), fogbook (our own conclusions), "
                         "model-check; repeatable")
    cl.add_argument("--ledger", type=Path, default=None, metavar="FILE",
                    help="read this ledger (claims.json or a .jsonl file) instead of the build folder's")
    cl.add_argument("--recheck", action="store_true",
                    help="recompute every verdict from its stored record (criterion and measured values); "
                         "exit 1 on any disagreement")
    cl.add_argument("--markdown", action="store_true", help="print a Markdown table for pasting")
    cl.add_argument("--width", type=int, default=None, metavar="N",
                    help="wrap at N columns (default: the terminal width)")

    an = sub.add_parser("analyse", help="IMU noise report (Allan curves, fitted terms) of a recorded file")
    an.add_argument("file", type=Path, help="PSINS .imu, CSV / whitespace text, .npy, raw binary, MATLAB .mat, "
                                            "or a ROS bag (.bag; a ROS 2 bag's folder or .db3 / .mcap file)")
    an.add_argument("--format", dest="fmt", default="auto",
                    choices=("auto", "psins", "text", "npy", "raw", "mat", "rosbag"),
                    help="input format (default: detect; raw binary must be named)")
    an.add_argument("--topic", default=None, metavar="T",
                    help="the sensor_msgs/Imu topic of a ROS bag (default: its only IMU topic)")
    an.add_argument("--fs", type=float, default=None, metavar="HZ",
                    help="sampling rate of a table of samples (checked against its time column; without --fs "
                         "the time column gives it)")
    an.add_argument("--units", default="", metavar="U[,U...]",
                    help="unit of the data columns: one for all, one per column, per kind (gyro=deg/s,accel=g; "
                         "kinds from the column names) or per column name (gx=deg/s,ax=g): deg/h, deg/s, rad/s, "
                         "m/s^2, g, mg, ug (also dps, deg/sec, °/s ...); a time column needs none")
    an.add_argument("--columns", default=None, metavar="C[,C...]",
                    help="columns to analyse (names or numbers); others, text ones too, are not read "
                         "(a time column listed here is used as the time, never analysed)")
    an.add_argument("--delimiter", default=None, metavar="D",
                    help="column separator of a text table (default: tab, ';', ',' or whitespace, from the first "
                         "data line)")
    an.add_argument("--decimal", default=".", choices=(".", ","), help="decimal mark of a text table (default '.')")
    an.add_argument("--time", default="auto", metavar="COL",
                    help="the time column (default: one named t, t_s, time, timestamp ..., or a regularly "
                         "increasing first column; 'none' for none)")
    an.add_argument("--range", dest="ranges", default=None, metavar="KIND=R[,...]",
                    help="output range of the sensors in their units (gyro=300,accel=16 or per column): samples "
                         "at it are saturation")
    chk = an.add_mutually_exclusive_group()
    chk.add_argument("--strict", action="store_true",
                     help="refuse a record the check finds a problem in (exit 2) instead of analysing around it")
    chk.add_argument("--no-check", dest="check", action="store_false", default=True,
                     help="analyse the record as it is, without the record check")
    an.add_argument("--raw-columns", type=int, default=None, metavar="K", help="columns of a raw binary file")
    an.add_argument("--raw-dtype", default="float64", metavar="T", help="value type of a raw binary file")
    ov = an.add_mutually_exclusive_group()
    ov.add_argument("--overlapping", dest="overlapping", action="store_true", default=True,
                    help="overlapping Allan estimator (default)")
    ov.add_argument("--non-overlapping", dest="overlapping", action="store_false",
                    help="non-overlapping Allan estimator")
    an.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="output folder for noise_report.json, allan.png, allan.pdf (default: FILE stem + '_noise')")
    an.add_argument("--no-figures", action="store_true", help="write the JSON only")
    an.add_argument("--quiet", action="store_true", help="no progress bar")

    # listed for --help; main() hands `fogbook course ...` to fogbook.book.course.main
    sub.add_parser("course", help="lecturers: release exercise notebooks (student/solutions), make a graded "
                                  "nbgrader course, make slides")
    return parser


def _default_build(notebooks: Path | None) -> Path:
    from .paths import default_notebooks_dir  # lazy: only when no --build is given (no notebook stack: claims)
    folder = notebooks if notebooks is not None else default_notebooks_dir()
    return folder.resolve().parent / "build"


def _cmd_reproduce(args) -> int:
    from .reproduce import DEFAULT_BUDGET_S, UnknownNotebookError, reproduce_editions  # lazy: the notebook stack
    if args.timeout <= 0:
        print("fogbook reproduce: --timeout must be > 0", file=sys.stderr)
        return 2
    if args.jobs < 1:
        print("fogbook reproduce: --jobs must be >= 1", file=sys.stderr)
        return 2
    budget = DEFAULT_BUDGET_S if args.budget is None else args.budget
    if budget <= 0:
        print("fogbook reproduce: --budget must be > 0", file=sys.stderr)
        return 2
    try:
        reports = reproduce_editions(args.notebooks, args.build or _default_build(args.notebooks), lang=args.lang,
                                     only=args.only, timeout=args.timeout, jobs=args.jobs, budget=budget)
    except (UnknownNotebookError, FileNotFoundError) as exc:
        print(f"fogbook reproduce: {exc}", file=sys.stderr)
        return 2
    failed = [f"{name} ({r.edition})" for r in reports for name in r.failed]
    if failed:
        print(f"fogbook reproduce: FAILED: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_claims(args) -> int:
    from .claims import latest_records, load_records, recheck  # lazy: only for this command
    from .report import filter_records, format_markdown, format_wrapped  # lazy: only for this command
    build = args.build or _default_build(args.notebooks)
    ledger = args.ledger or build / "claims.json"
    if not ledger.exists():
        from ..data import CHECKOUT_COMMAND  # lazy: only for this message
        print(f"fogbook claims: no ledger at {ledger}; the ledger is written by 'fogbook reproduce', which runs "
              f"the notebooks of a source checkout, so run 'fogbook reproduce' first in one (to get one: "
              f"{CHECKOUT_COMMAND}), or name a ledger with --ledger FILE", file=sys.stderr)
        return 1
    try:
        records = load_records(ledger)
    except ValueError as exc:
        print(f"fogbook claims: cannot read {ledger}: {exc}", file=sys.stderr)
        return 1
    records = filter_records(latest_records(records), notebooks=args.notebook, verdicts=args.verdict,
                             groups=args.group)
    if args.recheck:
        problems = recheck(records)
        for line in problems:
            print(f"recheck: {line}")
        print(f"recheck: {len(records) - len(problems)} of {len(records)} verdicts reproduced from their records")
        return 1 if problems else 0
    if args.markdown:
        print(format_markdown(records))
        return 0
    width = args.width or shutil.get_terminal_size((100, 24)).columns
    print(f"Claim ledger from {ledger} (details: {build / 'claims.html'}):\n")
    print(format_wrapped(records, width=width))
    return 0


def _split_list(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    return tuple(c.strip() for c in text.split(",") if c.strip())


def _cmd_analyse(args) -> int:
    from .analyse import AnalyseOptions, Progress, analyse_file  # lazy: scipy and matplotlib, after parsing
    delimiter = "auto" if args.delimiter is None else (None if args.delimiter.strip() == "" else args.delimiter)
    time = None if args.time.lower() == "none" else args.time
    opts = AnalyseOptions(fmt=args.fmt, fs=args.fs, units=_split_list(args.units) or (),
                          columns=_split_list(args.columns), delimiter=delimiter, overlapping=args.overlapping,
                          raw_columns=args.raw_columns, raw_dtype=args.raw_dtype, figures=not args.no_figures,
                          decimal=args.decimal, time=time, strict=args.strict, check=args.check,
                          ranges=_split_list(args.ranges) or (), topic=args.topic)
    out = args.out or args.file.with_name(args.file.stem + "_noise")
    try:
        report = analyse_file(args.file, opts, out_dir=out, progress=Progress(not args.quiet and sys.stderr.isatty()))
    except (ValueError, TypeError, FileNotFoundError, UnicodeDecodeError) as exc:
        print(f"fogbook analyse: {exc}", file=sys.stderr)
        return 2
    print(report.table())
    print(f"\nwritten: {out / 'noise_report.json'}" + ("" if args.no_figures else
                                                        f", {out / 'allan.png'}, {out / 'allan.pdf'}"))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fogbook`` console script.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status (0 on success).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv[:1] == ["course"]:          # its own parser (and its own --help)
            from . import course  # lazy: the notebook stack, only for `fogbook course`
            return course.main(argv[1:])
        args = build_parser().parse_args(argv)
        if args.command == "reproduce":
            return _cmd_reproduce(args)
        if args.command == "analyse":
            return _cmd_analyse(args)
        return _cmd_claims(args)
    except MissingExtraError as exc:        # e.g. `fogbook reproduce` on the core install
        print(f"fogbook {argv[0] if argv else ''}: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
