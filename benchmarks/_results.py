"""Where the benchmarks that measure processes write their figures: ``benchmarks/results/<name>.json``.

Each file records what was measured, how (runs, medians of wall and CPU time) and on what machine (CPU
count, load average before and after, Python, numpy), so a figure quoted in the README can be traced to
a run. Run the benchmark again to refresh its file.
"""
from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    import numpy as np

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"python": platform.python_version(), "numpy": np.__version__, "platform": platform.platform(),
            "cpu_count": os.cpu_count(), "load_average_1_5_15_min": load}


def summary(samples: list[float]) -> dict:
    """Median, min and max of a list of seconds, rounded to the millisecond's tenth."""
    return {"median_s": round(statistics.median(samples), 4), "min_s": round(min(samples), 4),
            "max_s": round(max(samples), 4), "runs": len(samples)}


def write(name: str, what: str, results: dict, before: dict) -> Path:
    """Write ``results/<name>.json`` (``before``: :func:`machine` taken before the runs)."""
    RESULTS.mkdir(exist_ok=True)
    after = machine()
    out = {"benchmark": name, "what": what,
           "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
           "machine": before | {"load_average_after": after["load_average_1_5_15_min"]},
           "command": " ".join([Path(sys.executable).name, *sys.argv]), "results": results}
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


def cpu_seconds() -> float:
    """This process's user + system time (what parsing costs, whatever else the machine is doing)."""
    return time.process_time()
