"""`flapsim explore` in a real browser: the system's headless Chromium, driven by Selenium,
against `flapsim explore --no-browser --port 0` started as a user starts it.

The page is driven as a person drives it: the frequency slider by its arrow keys, the thorax
stiffness slider by dragging its handle, the NAME=VALUE box by typing, the buttons by
clicking.  The numbers the page shows are checked against `flapsim steady --json` to the
digits shown, the plots against their own pixels, the downloads against flapsim's readers.
The time from a slider's move to the redrawn page is measured in the page itself
(``performance.now()`` at the slider model's change, at the headline's DOM mutation, and
after the next animation frame, in which BokehJS paints the plots) and printed with the server's own times.

Skipped only when Chromium, its driver or selenium is missing and FLAPSIM_REQUIRE_BROWSER is
unset (CI sets it, so there a missing browser fails).  Screenshots go to pytest's tmp
directory and are copied to /tmp/explore_shots.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from flapsim.explore.shown import DIGITS
from flapsim.parameters import Parameters
from processes import wait_for

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
REQUIRED = bool(os.environ.get("FLAPSIM_REQUIRE_BROWSER"))
SHOTS = Path("/tmp/explore_shots")
PREFIX = {"f": -15, "p": -12, "n": -9, "µ": -6, "m": -3, "": 0, "k": 3, "M": 6, "G": 9}
# the page's models by name, and what the headline shows (see flapsim/explore/app.py)
JS = """
const doc = Bokeh.documents[0];
const model = (name) => doc.get_model_by_name(name);
const view = (name) => Bokeh.index.find_one(model(name));
"""


def _missing() -> list[str]:
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("the selenium package (pip install -e '.[test]')")
    return missing


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    where = tmp_path_factory.mktemp("explore_shots")
    yield where
    SHOTS.mkdir(exist_ok=True)
    for png in where.glob("*.png"):
        shutil.copy(png, SHOTS / png.name)


@pytest.fixture(scope="module")
def server():
    """`flapsim explore --no-browser --port 0`; its URL from what it prints."""
    missing = _missing()
    if missing:
        if REQUIRED:
            pytest.fail(f"FLAPSIM_REQUIRE_BROWSER is set but {', '.join(missing)} is missing: "
                        f"apt-get install chromium chromium-driver")
        pytest.skip(f"no browser to test with: {', '.join(missing)} missing")
    proc = subprocess.Popen([sys.executable, "-m", "flapsim.cli", "explore", "--no-browser",
                             "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, encoding="utf-8")
    lines, found = [], threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line)
            if "serving" in line:
                found.set()

    threading.Thread(target=read, daemon=True).start()
    if not found.wait(90):
        proc.kill()
        pytest.fail(f"flapsim explore did not say where it serves: {lines} "
                    f"{proc.stderr.read()}")
    url = re.search(r"http://127\.0\.0\.1:(\d+)/", lines[-1])
    assert url and "bound to 127.0.0.1 only" in lines[-1], lines
    yield url.group(0), proc, lines
    if proc.poll() is None:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="module")
def browser(server, tmp_path_factory):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    downloads = tmp_path_factory.mktemp("downloads")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1300,1700"):
        options.add_argument(flag)
    options.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                              "download.prompt_for_download": False})
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow",
                                                           "downloadPath": str(downloads)})
    driver.downloads = downloads
    yield driver
    driver.quit()


def wait(predicate, timeout=20.0, what="the page"):
    """Poll ``predicate`` until it returns something true; fail after ``timeout`` s."""
    return wait_for(predicate, timeout, what)


def open_page(browser, url):
    """A fresh session: the page loaded and its numbers shown."""
    browser.get(url)
    wait(lambda: browser.execute_script(
        "return !!(window.Bokeh && Bokeh.documents.length && Bokeh.documents[0]"
        ".get_model_by_name('headline') && Bokeh.index.find_one(Bokeh.documents[0]"
        ".get_model_by_name('headline')))"), 30, "the page to load")
    wait(lambda: numbers(browser), what="the headline numbers")


def numbers(browser) -> dict:
    """The headline as the page shows it: {(key, system): text}."""
    cells = browser.execute_script(JS + """
        const v = view('headline');
        if (!v) { return []; }
        return [...v.shadow_el.querySelectorAll('[data-key]')].map(
            e => [e.dataset.key, e.dataset.system || null, e.textContent]);""")
    return {(key, system): text for key, system, text in cells}


def shown_params(browser) -> dict:
    """The parameters (SI) the headline's numbers are of."""
    text = browser.execute_script(JS + "const t = view('headline').shadow_el.querySelector("
                                       "'table'); return t ? t.dataset.params : null;")
    return json.loads(text) if text else {}


def element(browser, name, css):
    """An element inside the shadow root of the view of the model ``name``."""
    return browser.execute_script(JS + "return view(arguments[0]).shadow_el.querySelector("
                                       "arguments[1]);", name, css)


def slider_value(browser, name) -> float:
    return browser.execute_script(JS + "return model(arguments[0]).value;", name)


def settled(browser, name, factor=1.0):
    """Wait until the numbers shown are of the slider's current value (SI = value / factor)."""
    def done():
        value = slider_value(browser, name) / factor
        return shown_params(browser).get(name) == pytest.approx(value, rel=1e-12) and value
    return wait(done, what=f"the numbers for {name}")


def status(browser) -> dict:
    """The server's times the status line shows (ms)."""
    cells = browser.execute_script(JS + "return [...view('status').shadow_el.querySelectorAll("
                                        "'[data-key]')].map(e => [e.dataset.key, "
                                        "e.textContent]);")
    return {key: float(text) for key, text in cells if text != "—"}


def agrees(text: str, value: float, unit: str = "") -> bool:
    """Whether ``text`` (``2.71 mJ``, ``0.0247 (stable)``, ``18.72 %``) is ``value`` (SI) to
    the DIGITS significant digits shown: within half a unit of the last of them."""
    match = re.match(r"^(-?[\d.]+(?:e[-+]?\d+)?)\s*(\S*)", text)
    assert match, text
    mantissa, suffix = float(match.group(1)), match.group(2)
    if unit and suffix.endswith(unit):
        mantissa *= 10.0 ** PREFIX[suffix[:-len(unit)]]
    if mantissa == 0:
        return value == 0
    half = 0.5 * 10.0 ** (math.floor(math.log10(abs(mantissa))) - DIGITS + 1)
    return abs(mantissa - value) <= half * (1 + 1e-6)


def steady_json(frequency: float, stiffness: float) -> dict:
    """`flapsim steady --json` for both systems at these parameters (the two run at once)."""
    base = [sys.executable, "-m", "flapsim.cli", "steady", "--json", "--set",
            f"frequency={frequency!r}", "--set", f"thorax_stiffness={stiffness!r}"]
    runs = {"flexible": subprocess.Popen(base, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                         text=True),
            "rigid": subprocess.Popen(base + ["--rigid"], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True)}
    out = {}
    for system, proc in runs.items():
        text, _ = proc.communicate(timeout=120)
        assert proc.returncode == 0
        out[system] = json.loads(text)
    return out


def wingbeat_data(browser) -> dict:
    return browser.execute_script(JS + """
        const out = {};
        for (const s of ['rigid', 'flexible']) {
            const d = model(s + '_wingbeat').data;
            out[s] = Object.fromEntries(Object.keys(d).map(k => [k, Array.from(d[k])]));
        }
        return out;""")


def plot_pixels(browser) -> bytes:
    """The PNG of the flexible wing's thorax-displacement plot, as drawn."""
    el = browser.execute_script(JS + "return view('flexible_thorax_displacement').el;")
    return el.screenshot_as_png


def test_the_sliders_give_the_numbers_of_flapsim_steady(server, browser, shots):
    """Arrow keys on the frequency slider and a drag of the thorax-stiffness slider: the
    numbers shown are `flapsim steady --json`'s for the two values the sliders show, to the
    digits shown, and the plots are redrawn from new data."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    url, _, _ = server
    open_page(browser, url)
    browser.save_screenshot(str(shots / "1_start.png"))
    before, pixels = wingbeat_data(browser), plot_pixels(browser)
    handle = element(browser, "frequency", ".noUi-handle")
    for _ in range(7):
        handle.send_keys(Keys.ARROW_RIGHT)
    frequency = settled(browser, "frequency")
    assert frequency == pytest.approx(25.7, abs=1e-9)  # seven steps of 0.1 Hz
    grip = element(browser, "thorax_stiffness", ".noUi-handle")
    ActionChains(browser).click_and_hold(grip).move_by_offset(23, 0).release().perform()
    stiffness = settled(browser, "thorax_stiffness")
    assert stiffness != 2850.0 and stiffness % 10 == pytest.approx(0, abs=1e-9)
    time.sleep(0.3)  # the last frame painted
    browser.save_screenshot(str(shots / "2_moved.png"))
    expected = steady_json(frequency, stiffness)
    shown = numbers(browser)
    assert shown_params(browser)["frequency"] == frequency
    for system, out in expected.items():
        assert out["parameters"]["thorax_stiffness"] == stiffness
        for key, unit in (("energy_input", "J"), ("peak_aero_force", "N"),
                          ("thorax_amplitude", "m")):
            assert agrees(shown[key, system], out[key], unit), (key, system, shown[key, system],
                                                                 out[key])
        assert agrees(shown["largest_multiplier", system], out["largest_multiplier"])
        assert shown["largest_multiplier", system].endswith(
            "(stable)" if out["stable"] else "(unstable)")
    assert agrees(shown["wingtip_amplitude", "flexible"],
                  expected["flexible"]["wingtip_amplitude"], "m")
    saving = 1 - expected["flexible"]["energy_input"] / expected["rigid"]["energy_input"]
    assert agrees(shown["saving", None], 100 * saving)
    after = wingbeat_data(browser)
    for system in ("rigid", "flexible"):
        assert len(after[system]["time"]) == len(before[system]["time"]) > 0
        assert after[system]["thorax_displacement"] != before[system]["thorax_displacement"]
        assert after[system]["time"][-1] < before[system]["time"][-1]  # a shorter period
    assert plot_pixels(browser) != pixels


def test_an_impossible_setting_shows_the_message(server, browser, shots):
    """Γ = 1e300 typed in the NAME=VALUE box: flapsim's message in the page, the numbers
    blank and no plot; an input out of range likewise; reset brings the wingbeat back."""
    from selenium.webdriver.common.keys import Keys

    url, _, _ = server
    open_page(browser, url)
    start = numbers(browser)
    box = element(browser, "set", "input")
    box.send_keys("transmission_ratio=1e300" + Keys.ENTER)
    message = wait(lambda: browser.execute_script(
        JS + "return model('message').visible && view('message').shadow_el.textContent;"),
        what="the message")
    assert "No wingbeat to show for this setting." in message
    assert "FWS: no periodic orbit found for 'paper' with 1 mode(s)" in message
    assert set(numbers(browser).values()) == {"—"}
    assert slider_value(browser, "transmission_ratio") == 0.8  # mm/rad: left where it was
    plot = browser.execute_script(JS + "return view('flexible_thorax_displacement').el;")
    assert not plot.is_displayed()
    browser.save_screenshot(str(shots / "3_no_orbit.png"))
    box.clear()
    box.send_keys("thorax_stiffness=-1" + Keys.ENTER)
    wait(lambda: "thorax_stiffness = -1.0 is out of range" in browser.execute_script(
        JS + "return view('message').shadow_el.textContent;"), what="the second message")
    element(browser, "reset", "button").click()
    wait(lambda: numbers(browser) == start, what="the numbers after reset")
    assert not browser.execute_script(JS + "return model('message').visible;")
    assert plot_pixels(browser)  # drawn again
    assert element(browser, "set", "input").get_attribute("value") == "thorax_stiffness=-1"


def test_the_time_from_a_move_to_the_redrawn_page(server, browser, shots):
    """Ten single steps of the frequency slider, each timed in the page: from the slider
    model's change to the headline's DOM update, and to the end of the next animation frame
    (the plots painted).  Printed with the server's times; the target is 100 ms for a warm orbit,
    asserted with room for a shared CI machine."""
    from selenium.webdriver.common.keys import Keys

    url, _, _ = server
    open_page(browser, url)
    browser.execute_script(JS + """
        window.fx = {t0: null, dom: null, paint: null};
        model('frequency').properties.value.change.connect(() => {
            if (fx.t0 === null) { fx.t0 = performance.now(); } });
        new MutationObserver(() => {
            if (fx.t0 !== null && fx.dom === null) {
                fx.dom = performance.now();
                // BokehJS paints its canvases in the next animation frame's callbacks,
                // queued before this one; the timeout runs once that frame is out
                requestAnimationFrame(() => setTimeout(() => { fx.paint = performance.now(); }));
            }
        }).observe(view('headline').shadow_el, {subtree: true, childList: true,
                                                characterData: true});""")
    handle = element(browser, "frequency", ".noUi-handle")
    dom, paint, server_ms, solve_ms = [], [], [], []
    for _ in range(10):
        browser.execute_script("window.fx.t0 = null; window.fx.dom = null; "
                               "window.fx.paint = null;")
        handle.send_keys(Keys.ARROW_RIGHT)
        times = wait(lambda: browser.execute_script(
            "return window.fx.paint !== null && window.fx;"), what="the redrawn page")
        settled(browser, "frequency")
        dom.append(times["dom"] - times["t0"])
        paint.append(times["paint"] - times["t0"])
        server_side = status(browser)
        server_ms.append(server_side["server_ms"])
        solve_ms.append(server_side["solve_ms"])
    report = {"dom_ms": dom, "painted_ms": paint, "server_ms": server_ms, "solve_ms": solve_ms}
    summary = {k: (statistics.median(v), max(v)) for k, v in report.items()}
    print("\nslider move to page (ms, median / max over 10): " + ", ".join(
        f"{k} {m:.1f} / {x:.1f}" for k, (m, x) in summary.items()))
    SHOTS.mkdir(exist_ok=True)
    (SHOTS / "latency.json").write_text(json.dumps({"moves": report, "median_max": summary},
                                                   indent=1), encoding="utf-8")
    assert all(d <= p for d, p in zip(dom, paint))
    assert summary["painted_ms"][0] < 300  # the target is 100 ms; see the printout


def test_downloads_and_the_frequency_response(server, browser, shots):
    """The TOML download is read by Parameters.load to the parameters shown; the CSV has the
    waveform writer's columns and a wingbeat of both systems; the frequency sweep fills its
    plot, a point at a time, with an orbit at every point."""
    url, _, _ = server
    open_page(browser, url)
    element(browser, "download_toml", "button").click()
    toml = wait(lambda: next(browser.downloads.glob("flapsim-parameters*.toml"), None),
                what="the TOML download")
    wait(lambda: toml.stat().st_size > 0 and not list(browser.downloads.glob("*.crdownload")))
    assert Parameters.load(toml) == Parameters.from_dict(shown_params(browser))
    element(browser, "download_csv", "button").click()
    csv = wait(lambda: next(browser.downloads.glob("flapsim-wingbeat*.csv"), None),
               what="the CSV download")
    wait(lambda: not list(browser.downloads.glob("*.crdownload")) and csv.stat().st_size > 0)
    lines = csv.read_text(encoding="utf-8").splitlines()
    assert lines[0].split(",")[:4] == ["system", "time", "muscle_force", "thorax_displacement"]
    assert "modal_coordinate_1" in lines[0] and "wingtip_deflection" in lines[0]
    rows = [line for line in lines[1:] if not line.startswith("#")]
    assert [r.split(",")[0] for r in rows].count("rigid") == 400 == \
        [r.split(",")[0] for r in rows].count("flexible")
    element(browser, "sweep", "button").click()
    done = wait(lambda: "41 points from" in (browser.execute_script(
        JS + "return view('sweep_progress').shadow_el.textContent;") or ""), 60,
        "the frequency response")
    assert done
    data = browser.execute_script(JS + "const d = model('response').data; return "
                                       "[Array.from(d.rigid), Array.from(d.flexible)];")
    assert all(len(v) == 41 and all(x is not None and x > 0 for x in v) for v in data)
    time.sleep(0.3)
    browser.save_screenshot(str(shots / "4_response.png"))
    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not severe, severe


def test_ctrl_c_stops_the_server(server):
    """SIGINT (Ctrl-C) ends the server with a line saying so."""
    import signal

    _, proc, lines = server
    proc.send_signal(signal.SIGINT)
    assert proc.wait(30) == 130
    time.sleep(0.1)
    assert any("flapsim explore: stopped" in line for line in lines), lines
