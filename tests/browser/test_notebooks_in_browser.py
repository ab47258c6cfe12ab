"""Every notebook run in JupyterLab in a real Chromium, every slider moved as a student moves it.

Per notebook: open it, wait for the kernel to be connected and idle, Run All, wait until every code
cell has run; no error or stderr output (warnings included), no widget shown as text, no figure shown
twice (a stray re-display of an explorer's figure), no slider label cut off. Per slider, once the page
has gone idle (as a student reads before pressing): eight arrow-key presses and one drag, each
waiting until the output image has changed and been decoded (before the first slider's presses, one
press and its way back are recorded apart as the page's warm-up: the first touch runs the widget code
paths in the browser for the first time); the latencies (key press → new image decoded) go to ``build/browser/latency.json`` and a screenshot of
each slider's output to ``build/browser/``. Latency is reported, never asserted: the targets
(median < 100 ms, p90 < 150 ms) are read off the JSON and ``benchmarks/bench_browser.py``.
"""
from __future__ import annotations

import json
import statistics
import time
import urllib.request

import pytest

from .conftest import OUT, ROOT, TOKEN

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
RUN_TIMEOUT_S = 240.0
PRESSES = 8          # arrow-key presses per slider (median and p90 of these)

# Resolves once the page's main thread has been idle for five idle periods in a row (about 0.25 s), or
# after 15 s. A student reads before touching a slider: after Run All the page is still typesetting
# maths and painting outputs for a while, and scrolling paints the newly visible ones; measured without
# this wait, that work lands in the first key press.
_PAGE_IDLE = """() => new Promise(resolve => {
  let quiet = 0; const t0 = performance.now();
  const tick = d => { quiet = d.timeRemaining() >= 45 ? quiet + 1 : 0;
    if (quiet >= 5 || performance.now() - t0 > 15000) resolve(performance.now() - t0);
    else requestIdleCallback(tick, { timeout: 1000 }); };
  requestIdleCallback(tick, { timeout: 1000 }); })"""

_KERNEL_READY = """() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
  const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;
  return !!k && k.connectionStatus === 'connected' && k.status === 'idle' && !!w.content; }"""

_RUN_STATE = """() => { const w = window.jupyterapp.shell.currentWidget;
  const cells = w.content.widgets.filter(c => c.model.type === 'code');
  const outputs = cells.map(c => c.model.outputs.toJSON());
  const errors = [];
  outputs.forEach((outs, i) => outs.forEach(o => {
    if (o.output_type === 'error') errors.push(`code cell ${i}: ${o.ename}: ${o.evalue}`);
  }));
  const allowed = cells.map(c => (c.model.getMetadata('tags') || []).includes('raises-exception'));
  const fatal = errors.filter((e, j) => !allowed[parseInt(e.split(' ')[2])]);
  return { done: cells.every(c => c.model.executionCount !== null) && w.sessionContext.session.kernel.status === 'idle',
           errors: fatal, n: cells.length }; }"""

_OUTPUT_PROBLEMS = """() => { const w = window.jupyterapp.shell.currentWidget;
  const cells = w.content.widgets.filter(c => c.model.type === 'code');
  const problems = [];
  cells.forEach((c, i) => {
    const tags = c.model.getMetadata('tags') || [];
    c.model.outputs.toJSON().forEach(o => {
      if (o.output_type === 'stream' && o.name === 'stderr' && !tags.includes('raises-exception'))
        problems.push(`code cell ${i}: stderr: ${String(o.text).slice(0, 200)}`);
    });
  });
  const seen = new Map();
  cells.forEach((c, i) => c.model.outputs.toJSON().forEach(o => {
    const png = o.data && o.data['image/png'];
    if (!png) return;
    const key = Array.isArray(png) ? png.join('') : png;
    if (seen.has(key)) problems.push(`code cell ${i}: the same figure again (first shown in code cell ${seen.get(key)})`);
    else seen.set(key, i);
  }));
  document.querySelectorAll('.widget-slider .widget-label, .widget-slider label').forEach(el => {
    if (el.scrollWidth > el.clientWidth + 1) problems.push(`slider label cut off: ${el.innerText}`);
  });
  document.querySelectorAll('.jp-OutputArea-output').forEach(el => {
    const t = (el.innerText || '').trim();
    if (/^(VBox|HBox|Box|IntSlider|FloatSlider|FloatLogSlider|Image|Output|interactive|Dropdown)\\(/.test(t)
        || t.startsWith('Error displaying widget') || t.includes('Loading widget...'))
      problems.push(`widget shown as text: ${t.slice(0, 80)}`);
  });
  return problems; }"""

# Arm the i-th slider's output area: window.__fogbookWait resolves with the ms from the student's
# action (the keydown or pointerup event, whichever comes first after arming) until an image in the
# area has a new src and is decoded; -1 when nothing changes within 10 s.
_ARM = """(index) => {
  const slider = document.querySelectorAll('.widget-slider')[index];
  const area = slider.closest('.jp-OutputArea') || document.body;
  const before = new Set(Array.from(area.querySelectorAll('img')).map(i => i.src));
  let t0 = null;
  const mark = ev => { if (t0 === null) t0 = ev.timeStamp; };
  document.addEventListener('keydown', mark, { capture: true, once: true });
  document.addEventListener('pointerup', mark, { capture: true, once: true });
  const changed = new Promise(resolve => {
    const obs = new MutationObserver(() => {
      const fresh = Array.from(area.querySelectorAll('img')).filter(i => !before.has(i.src));
      if (fresh.length && t0 !== null) { obs.disconnect();
        Promise.all(fresh.map(i => i.decode().catch(() => null))).then(() => resolve(performance.now() - t0)); }
    });
    obs.observe(area, { attributes: true, childList: true, subtree: true, attributeFilter: ['src'] });
  });
  window.__fogbookWait = Promise.race([changed, new Promise(r => setTimeout(() => r(-1), 10000))]);
  const h = slider.querySelector('.noUi-handle').getBoundingClientRect();
  const track = (slider.querySelector('.noUi-target') || slider).getBoundingClientRect();
  return { x: h.x + h.width / 2, y: h.y + h.height / 2, width: track.width }; }"""


def move(page, index: int, action: str) -> float:
    """Press ``action`` (a key name) on, or ``"drag"``/``"drag-left"``, the index-th slider, as a real user does;
    return the ms until its new image is decoded (-1: no redraw)."""
    handle = page.locator(".widget-slider").nth(index).locator(".noUi-handle")
    centre = page.evaluate(_ARM, index)
    if action.startswith("drag"):
        sign = -1 if action == "drag-left" else 1
        page.mouse.move(centre["x"], centre["y"])
        page.mouse.down()
        for step in range(1, 11):                 # a drag over 60 % of the track, in ten moves
            page.mouse.move(centre["x"] + sign * 0.06 * step * centre["width"], centre["y"])
        page.mouse.up()
    else:
        handle.focus()
        page.keyboard.press(action)
    return page.evaluate("window.__fogbookWait")


_SLIDER_LABELS = """() => Array.from(document.querySelectorAll('.widget-slider')).map(s => {
  const label = s.querySelector('.widget-label'); return label ? label.innerText.trim() : ''; })"""


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    k = (len(ordered) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def shut_down_kernels(lab: str) -> None:
    """Delete every session (and so its kernel) of the server: each notebook starts alone."""
    req = urllib.request.Request(f"{lab}/api/sessions?token={TOKEN}")
    for session in json.loads(urllib.request.urlopen(req, timeout=10).read()):
        urllib.request.urlopen(urllib.request.Request(f"{lab}/api/sessions/{session['id']}?token={TOKEN}",
                                                      method="DELETE"), timeout=30)


def open_and_run(page, lab: str, name: str) -> None:
    page.set_default_timeout(60_000)
    # ?reset: a fresh workspace, so no tab of an earlier notebook is restored beside this one
    page.goto(f"{lab}/lab/tree/{name}?reset&token={TOKEN}")
    page.wait_for_function(_KERNEL_READY, timeout=90_000)
    page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
    deadline = time.monotonic() + RUN_TIMEOUT_S
    while True:
        state = page.evaluate(_RUN_STATE)
        assert not state["errors"], f"{name}: error output in the browser: {state['errors']}"
        if state["done"]:
            return
        assert time.monotonic() < deadline, f"{name}: Run All did not finish in {RUN_TIMEOUT_S:.0f} s"
        time.sleep(0.5)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_every_slider_redraws(page, lab, results, path):
    shut_down_kernels(lab)
    open_and_run(page, lab, path.name)
    page.wait_for_timeout(500)                       # let the widget views render
    page.evaluate(_PAGE_IDLE)
    problems = page.evaluate(_OUTPUT_PROBLEMS)
    assert not problems, f"{path.name}: {problems}"
    labels = page.evaluate(_SLIDER_LABELS)
    records = []
    for i, label in enumerate(labels):
        page.locator(".widget-slider").nth(i).scroll_into_view_if_needed()
        page.evaluate(_PAGE_IDLE)
        handle = page.locator(".widget-slider").nth(i).locator(".noUi-handle")
        warm_up = []
        if i == 0:
            # the page's first slider touch runs the widget code paths for the first time (in the browser:
            # key handling, comm send, image update); it is recorded apart, as the one-off it is
            for key in ("ArrowRight", "ArrowLeft"):
                ms = move(page, i, key)
                assert ms >= 0, f"{path.name}: slider {i} ({label!r}) did not redraw after {key}"
                warm_up.append(round(ms, 1))
                page.wait_for_timeout(150)
        keys = []
        key = "ArrowRight"
        for _ in range(PRESSES):
            now, lo, hi = (float(handle.get_attribute(a)) for a in ("aria-valuenow", "aria-valuemin", "aria-valuemax"))
            if (key == "ArrowRight" and now >= hi - 1e-9 * abs(hi)) or (key == "ArrowLeft" and now <= lo + 1e-9 * abs(lo)):
                key = "ArrowLeft" if key == "ArrowRight" else "ArrowRight"     # at an end: turn back
            ms = move(page, i, key)
            assert ms >= 0, f"{path.name}: slider {i} ({label!r}) did not redraw after {key}"
            keys.append(round(ms, 1))
            page.wait_for_timeout(150)
        now, lo, hi = (float(handle.get_attribute(a)) for a in ("aria-valuenow", "aria-valuemin", "aria-valuemax"))
        drag = move(page, i, "drag-left" if now - lo > hi - now else "drag")      # towards the far end
        assert drag >= 0, f"{path.name}: slider {i} ({label!r}) did not redraw after a drag"
        records.append({"slider": label, "key_ms": keys, "median_ms": round(statistics.median(keys), 1),
                        "p90_ms": round(percentile(keys, 0.9), 1), "drag_ms": round(drag, 1),
                        **({"warm_up_ms": warm_up} if warm_up else {})})
        area = page.locator(".widget-slider").nth(i).locator("xpath=ancestor::div[contains(@class,'jp-OutputArea')][1]")
        area.screenshot(path=str(OUT / f"{path.stem}-slider{i}.png"))
    page.screenshot(path=str(OUT / f"{path.stem}.png"))
    results[path.stem] = records
