"""Slider latency as a student sees it, beside the Python-side update times.

``python benchmarks/run.py --only browser`` times each explorer's Python side (one slider frame:
``update`` + ``render_png``, what a slider move costs in the kernel), in two ways:

* ``slider_frame_x2 <explorer> / <slider>``: one step up and one back, repeated, so after the first
  repeat every value has been drawn before (what the explorers' caches and cached backgrounds serve);
* ``slider_first_value <explorer> / <slider>``: one move per call to a slider value this widget has
  never drawn (cache misses): a fresh widget per explorer, warmed up as a notebook does, walked one
  step at a time from the default to the slider's end and then down from the default, each value
  drawn once (after the slider's positions run out, the midpoints between drawn values, which the
  browser cannot reach: dearer than any real move for explorers that compute every position ahead);
  a slider over a few precomputed options (a selection slider) has none beyond those, and is left out.

The figures go to ``benchmarks/results/browser.json``. Run this file directly to put
those next to the latencies measured in a real browser (key press → new image decoded, from
``tests/browser``; targets: median < 100 ms, p90 < 150 ms)::

    python benchmarks/bench_browser.py            # read build/browser/latency.json (run the browser tests first)
    python benchmarks/bench_browser.py --run      # run the browser suite now (needs Chromium + Playwright)
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LATENCY = ROOT / "build" / "browser" / "latency.json"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from run import time_callable  # noqa: E402  (the benchmark runner beside this file)


def _explorers() -> dict:
    """One instance of every explorer the notebooks show, by notebook (built lazily: each costs a figure)."""
    import numpy as np

    from fogbook import sim
    from fogbook.studies.fault import detection_scenario
    from fogbook.viz.alignment import AlignmentExplorer
    from fogbook.viz.allan import AllanExplorer as RecordAllanExplorer
    from fogbook.viz.arw import ArwExplorer
    from fogbook.viz.attitude import ConingExplorer
    from fogbook.viz.fault import DetectionExplorer
    from fogbook.viz.fog_explorer import AllanExplorer
    from fogbook.viz.frames import FramesExplorer
    from fogbook.viz.northfinder import DwellExplorer

    rate = sim.simulate_gyro_error(sim.FogSpec(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.01), 200_000, 100.0,
                                   rng=np.random.default_rng(0))
    return {
        "00 frames": FramesExplorer, "01 error terms": AllanExplorer,
        "02 Allan of a record": lambda: RecordAllanExplorer(rate, 100.0, unit="rad/s"),
        "05 ARW": ArwExplorer, "07 alignment": AlignmentExplorer, "08b coning": ConingExplorer,
        "11 detection": lambda: DetectionExplorer(detection_scenario(n_seeds=6, duration_s=180.0, rng=0), "step",
                                                  sizes=(3.0, 8.0)),
        "12 dwell": DwellExplorer,
    }


def _step(slider, sign: int) -> None:
    """Move an ipywidgets slider one step (one arrow-key press), as the browser does; this runs the
    widget's ``refresh`` (update, description, PNG into the image)."""
    if hasattr(slider, "options"):        # SelectionSlider: the next option
        slider.index = min(len(slider.options) - 1, max(0, slider.index + sign))
    elif hasattr(slider, "base"):         # FloatLogSlider: the step is in the exponent
        lo, hi = slider.base ** slider.min, slider.base ** slider.max
        slider.value = min(hi, max(lo, slider.value * slider.base ** (sign * slider.step)))
    else:
        slider.value = min(slider.max, max(slider.min, slider.value + sign * slider.step))


def _first_values(slider):
    """The values a slider can take, one step apart, in the order of a walk that never repeats one: up from
    its current value to its end, then down from that value to the other end, then the midpoints between
    neighbouring values drawn so far (values the browser cannot reach), finer and finer."""
    log = hasattr(slider, "base")
    start = math.log(slider.value, slider.base) if log else slider.value
    lo, hi, step = slider.min, slider.max, slider.step
    up = [start + k * step for k in range(1, int((hi - start) / step + 1e-9) + 1)]
    down = [start - k * step for k in range(1, int((start - lo) / step + 1e-9) + 1)]
    seen = sorted([start] + up + down)
    for x in up + down:
        x = min(hi, max(lo, x))
        yield slider.base ** x if log else x
    while True:
        mids = [0.5 * (a + b) for a, b in zip(seen, seen[1:])]
        for x in mids:
            yield slider.base ** x if log else x
        seen = sorted(seen + mids)


#: sliders over a few precomputed options (ipywidgets SelectionSlider): they have only those values, all
#: computed ahead, so no first-value benchmark (their moves are timed by slider_frame_x2)
_SELECTIONS = {("11 detection", "size")}


def _benchmarks() -> dict:
    """Two benchmarks per slider of every explorer: two moves (one step up, one back) of the live widget,
    and one move to a value never drawn before (see the module docstring)."""
    made: dict = {}
    fresh: dict = {}
    walks: dict = {}

    def box(name, cache):
        if name not in cache:
            cache[name] = _explorers()[name]().widget()     # warmed up, captions as the HTML text
        return cache[name]

    def bench(name, slider):
        def run():
            s = box(name, made).sliders[slider]
            _step(s, 1)
            _step(s, -1)
        return run

    def first(name, slider):
        def run():
            s = box(name, fresh).sliders[slider]
            if (name, slider) not in walks:
                walks[name, slider] = _first_values(s)
            s.value = next(walks[name, slider])     # observed: refresh = update + description + PNG
        return run

    slider_names = {"00 frames": ("pitch", "roll", "yaw"),
                    "01 error terms": ("arw_deg_sqrt_h", "bias_instability_deg_h", "dt_s"),
                    "02 Allan of a record": ("sample_time", "length_fraction"),
                    "05 ARW": ("arw_deg_sqrt_h", "latitude_deg"), "07 alignment": ("amplitude_deg", "align_time_s"),
                    "08b coning": ("cone_freq_hz", "dt_ms", "half_angle_deg"), "11 detection": ("threshold", "size"),
                    "12 dwell": ("dwell_s", "arw_deg_sqrt_h")}
    out = {f"slider_frame_x2 {name} / {slider}": bench(name, slider)
           for name, sliders in slider_names.items() for slider in sliders}
    out.update({f"slider_first_value {name} / {slider}": first(name, slider)
                for name, sliders in slider_names.items() for slider in sliders
                if (name, slider) not in _SELECTIONS})
    return out


BENCHMARKS = _benchmarks()
#: a first-value move must not be looped: one call per repeat (after one warm-up move)
FIXED_NUMBER = {name: 1 for name in BENCHMARKS if name.startswith("slider_first_value")}
DESCRIPTIONS = {name: ("two slider moves (one step up, one back) of the live widget; values drawn before"
                       if name.startswith("slider_frame_x2") else
                       "one slider move (update + description + PNG) to a value this widget never drew")
                for name in BENCHMARKS}


def python_side(repeat: int = 5) -> dict[str, float]:
    """Median ms of one slider move (update + description + PNG) per explorer and slider, to values drawn
    before, timed by the benchmark runner's own loop."""
    return {name.split(" ", 1)[1]: time_callable(fn, repeat, 0.2).median / 2 * 1e3 for name, fn in BENCHMARKS.items()
            if name.startswith("slider_frame_x2")}


def first_value_side(repeat: int = 5) -> dict[str, tuple[float, float]]:
    """Median and largest ms of ``repeat`` slider moves to values never drawn before (one per call), per
    explorer and slider."""
    out = {}
    for name, fn in BENCHMARKS.items():
        if name.startswith("slider_first_value"):
            t = time_callable(fn, repeat, 0.0, number=1)
            out[name.split(" ", 1)[1]] = (t.median * 1e3, max(t.samples) * 1e3)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run tests/browser first (a few minutes)")
    args = parser.parse_args(argv)
    if args.run:
        subprocess.run([sys.executable, "-m", "pytest", "tests/browser/test_notebooks_in_browser.py", "-q",
                        "-p", "no:cacheprovider"], cwd=ROOT)
    print("Python side: one slider move in the live widget (update + description + PNG), median of 5")
    for name, ms in python_side().items():
        print(f"  {name:46s} {ms:7.1f} ms")
    print("\nPython side, first-time values (a value the widget never drew), median / largest of 5 moves")
    for name, (med, top) in first_value_side().items():
        print(f"  {name:46s} {med:7.1f} {top:7.1f} ms")
    if not LATENCY.is_file():
        print(f"\nno browser latencies: {LATENCY} is missing (run with --run, or the browser tests first)")
        return 0
    latency = json.loads(LATENCY.read_text(encoding="utf-8"))
    print("\nBrowser: key press -> new image decoded (median / p90 of the presses; one drag), target < 100 / 150 ms")
    for nb, sliders in latency.items():
        for s in sliders:
            flag = "" if s["median_ms"] < 100 and s["p90_ms"] < 150 else "   <- over target"
            print(f"  {nb:34s} {s['slider'][:24]:24s} {s['median_ms']:7.1f} {s['p90_ms']:7.1f}"
                  f"  drag {s['drag_ms']:7.1f}{flag}")
    warm = {nb: s[0]["warm_up_ms"] for nb, s in latency.items() if s and "warm_up_ms" in s[0]}
    if warm:
        print("\nFirst touch of a freshly run page (one press and back, not in the figures above):")
        for nb, ms in warm.items():
            print(f"  {nb:34s} {' '.join(f'{v:7.1f}' for v in ms)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
