"""The tuner and the tour's report in a real browser: Debian's Chromium driven by Playwright.

Skipped, with the reason, when Chromium or Playwright is missing; under ``CI=true`` (where ``.ci/run``
installs both) a missing browser is a failure. Start time and update latency are measured and printed, not
asserted (goals: start < 5 s, plot update < 200 ms after a slider move).
"""

import os
import pathlib
import shutil
import socket
import statistics
import subprocess
import sys
import threading
import time
from urllib.parse import urlparse

import pytest

from hoverlab.analysis import step_response
from hoverlab.lectures import Claim, LectureResult, Verdict
from hoverlab.lectures._report import CAPTIONS, write_html
from hoverlab.tune import TuneParams, closed_loop

ROOT = pathlib.Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("HOVERLAB_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
SHOTS = os.environ.get("HOVERLAB_SCREENSHOTS")  # a folder: save the README's screenshots there
TIMINGS = {}


def _missing() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install playwright)"
    if not os.path.exists(CHROMIUM):
        return "Chromium is not installed (apt-get install chromium; or set HOVERLAB_CHROMIUM to a Chromium binary)"
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return 'Bokeh is not installed (pip install "hoverlab[tune]")'
    return None


@pytest.fixture(scope="module")
def browser():
    reason = _missing()
    if reason:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests cannot run under CI: {reason}")
        pytest.skip(f"browser tests skipped: {reason}")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def tuner(browser):
    port = _free_port()
    page = browser.new_page(viewport={"width": 1480, "height": 1000})
    external, errors = [], []
    page.on("request", lambda r: external.append(r.url) if urlparse(r.url).hostname not in
            ("127.0.0.1", "localhost", None) and not r.url.startswith("data:") else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "hoverlab", "tune", "--no-browser", "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    ready = threading.Event()
    lines = []

    def read():
        for line in proc.stdout:
            lines.append(line)
            if "serving at" in line:
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    try:
        if not ready.wait(60):
            pytest.fail(f"hoverlab tune did not start within 60 s: {''.join(lines)}")
        t_listen = time.perf_counter() - t0
        page.goto(f"http://127.0.0.1:{port}/")
        page.locator(".hl-overshoot").wait_for(timeout=60_000)
        TIMINGS["start_s"] = time.perf_counter() - t0
        TIMINGS["listening_s"] = t_listen
        yield page, external, errors
    finally:
        page.close()
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()


def _overshoot(page) -> str:
    return page.locator(".hl-overshoot").get_attribute("data-value")


def _wait_change(page, old: str, timeout: float = 15.0) -> str:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        new = _overshoot(page)
        if new != old:
            return new
        time.sleep(0.005)
    raise AssertionError(f"the overshoot shown stayed at {old} for {timeout} s")


def test_tuner_serves_everything_itself(tuner):
    page, external, errors = tuner
    assert not external, f"the page fetched from outside this machine: {external}"
    assert not errors, errors
    scripts = page.evaluate("() => [...document.scripts].map(s => s.src).filter(Boolean)")
    assert scripts and all(urlparse(s).hostname == "127.0.0.1" for s in scripts)


def test_slider_move_shows_the_overshoot_the_library_computes(tuner, capsys):
    page, _, _ = tuner
    handle = page.locator(".hl-slider-kd .noUi-handle")
    handle.wait_for()
    latencies = []
    page.evaluate("() => { window.__hl = Bokeh.documents[0].get_model_by_name('linear_step');"
                  " window.__hlSim = Bokeh.documents[0].get_model_by_name('sim_step'); }")
    slow = []
    for _ in range(6):
        old = _overshoot(page)
        page.evaluate("() => { window.__hlData = window.__hl.data; window.__hlSimData = window.__hlSim.data; }")
        handle.focus()
        t = time.perf_counter()
        page.keyboard.press("ArrowLeft")  # kd down by one slider step (0.1 1/s)
        page.wait_for_function("() => window.__hl.data !== window.__hlData", polling="raf", timeout=15_000)
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        latencies.append(time.perf_counter() - t)
        shown = float(_wait_change(page, old))
        kd = float(page.locator(".hl-text-kd input").input_value())
        loop = closed_loop(TuneParams(kd=kd))
        expected = step_response(loop.A, loop.Br, input_index=0, output_index=0).metrics.overshoot
        assert shown == pytest.approx(expected, rel=1e-12, abs=1e-12)
        # the slow half (root locus, nonlinear run) follows; wait for it before the next move
        page.wait_for_function("() => window.__hlSim.data !== window.__hlSimData", polling="raf", timeout=30_000)
        slow.append(time.perf_counter() - t)
    assert kd == pytest.approx(3.0 - 0.6)
    assert float(page.locator(".hl-overshoot").get_attribute("data-value")) > 0
    TIMINGS["update_ms"] = [1000 * x for x in latencies]
    TIMINGS["slow_ms"] = [1000 * x for x in slow]
    if SHOTS:
        page.locator(".hl-slider-kd .noUi-handle").focus()
        time.sleep(1.0)
        page.screenshot(path=os.path.join(SHOTS, "tuner.png"))
    with capsys.disabled():
        print(f"\n[browser timings] tuner start {TIMINGS['start_s']:.2f} s (listening after "
              f"{TIMINGS['listening_s']:.2f} s; goal < 5 s); step plot update after a slider move: median "
              f"{statistics.median(TIMINGS['update_ms']):.0f} ms, max {max(TIMINGS['update_ms']):.0f} ms over "
              f"{len(latencies)} moves (goal < 200 ms); nonlinear run + root locus shown after a median "
              f"{statistics.median(TIMINGS['slow_ms']):.0f} ms")


def test_typed_values_are_checked_not_evaluated(tuner):
    page, _, _ = tuner
    before = _overshoot(page)
    box = page.locator(".hl-text-kp input")
    box.fill("__import__('os').getcwd()")
    box.press("Enter")
    text = lambda: page.locator(".hl-error").evaluate("el => (el.shadowRoot || el).textContent")  # noqa: E731
    deadline = time.perf_counter() + 10
    while "kp must be a number" not in text() and time.perf_counter() < deadline:
        time.sleep(0.02)
    assert "kp must be a number in 1/s^2, got \"__import__('os').getcwd()\"" in text()
    assert _overshoot(page) == before
    box.fill("500")
    box.press("Enter")
    deadline = time.perf_counter() + 10
    while "kp must be in" not in text() and time.perf_counter() < deadline:
        time.sleep(0.02)
    assert "kp must be in [0, 400] 1/s^2, got 500.0" in text()


def test_animation_plays(tuner):
    page, _, _ = tuner
    get = "() => Array.from(Bokeh.documents[0].get_model_by_name('body').data.z)"
    page.locator(".bk-btn", has_text="play").click()
    first = page.evaluate(get)
    deadline = time.perf_counter() + 10
    while page.evaluate(get) == first and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert page.evaluate(get) != first
    page.locator(".bk-btn", has_text="pause").click()


def _report_results():
    """The five lectures' committed figures with one claim of each verdict (running the whole tour takes
    a minute and a half; ``tests/test_lectures.py`` does that)."""
    results = []
    verdicts = [Verdict.HOLDS, Verdict.PARTLY, Verdict.FAILS]
    for n in range(1, 6):
        folder = sorted((ROOT / "Lectures").glob(f"Lec{n:02d}_*"))[0]
        figs = sorted((folder / "figures").glob("*.png"))
        claims = [Claim(n, f"câu {n}", f"measured {n}", verdicts[n % 3], "why" if n % 3 else "")]
        results.append(LectureResult(n, f"Bài {n}", {}, claims, figs))
    return results


def test_report_every_figure_loads(browser, tmp_path):
    results = _report_results()
    report = write_html(results, tmp_path)
    page = browser.new_page(viewport={"width": 1200, "height": 1000})
    external = []
    page.on("request", lambda r: external.append(r.url) if not r.url.startswith(("data:", "file:")) else None)
    page.goto(report.as_uri())
    n_figs = sum(len(r.figures) for r in results)
    imgs = page.evaluate("() => [...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
    assert len(imgs) == n_figs >= 12
    assert all(ok and w > 0 and h > 0 for ok, w, h in imgs), imgs
    assert not external
    captions = page.evaluate("() => [...document.querySelectorAll('figcaption')].map(c => c.innerText)")
    assert len(captions) == n_figs and all(".png" not in c for c in captions)
    assert any(CAPTIONS["lec04_damping.png"] in c for c in captions)
    missing = page.evaluate("() => [...document.querySelectorAll('a[href^=\"#\"]')]"
                            ".map(a => a.getAttribute('href').slice(1)).filter(id => !document.getElementById(id))")
    assert not missing
    links = page.evaluate("() => [...document.querySelectorAll('a.lecture-text')].map(a => a.href)")
    assert len(links) == 5 and all(pathlib.Path(urlparse(u).path).exists() for u in links)
    assert page.locator("#seed-claims").inner_text().startswith("What a seed claim is")
    if SHOTS:
        page.screenshot(path=os.path.join(SHOTS, "report.png"))
    page.close()
