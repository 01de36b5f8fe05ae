"""The app in a real headless Chromium: it starts on a free loopback port (bound to
127.0.0.1 only), moving the tau slider updates the Bode plot and the closed-loop
response, the saved files appear, and the screenshot shows drawn plots."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time

import pytest

from fj_browser import pixel_stats, wait_for

FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")

#: the view of the model named arguments[0] (Bokeh 3 views nest, in shadow roots)
FIND_VIEW = """
const doc = Bokeh.documents[0];
const m = doc.get_model_by_name(arguments[0]);
function find(v) {
  if (v.model === m) return v;
  for (const c of (v.children ? v.children() : [])) { const r = find(c); if (r) return r; }
  return null;
}
for (const r of Bokeh.index.roots) { const v = find(r); if (v) return RESULT; }
return null;
"""
READY = """return !!(window.Bokeh && Bokeh.documents.length &&
  Bokeh.documents[0].get_model_by_name('bode_src').data.q_db.length > 0 &&
  Bokeh.documents[0].get_model_by_name('dob_src').data.theta_n.length > 0);"""


def _view(driver, name: str, expr: str):
    """Evaluate ``expr`` (a JS expression of ``v``, the view of the model ``name``)."""
    return driver.execute_script(FIND_VIEW.replace("RESULT", expr), name)


def _data(driver, source: str, column: str) -> list:
    return driver.execute_script(
        "return Array.from(Bokeh.documents[0].get_model_by_name(arguments[0]).data[arguments[1]])",
        source,
        column,
    )


def _model(driver, name: str, attr: str):
    return driver.execute_script(
        "return Bokeh.documents[0].get_model_by_name(arguments[0])[arguments[1]]", name, attr
    )


def _listen_address(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on ``port`` (from /proc/net/tcp*)."""
    out = set()
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(name):
            continue
        for line in open(name).read().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if int(p, 16) == port and state == "0A":  # LISTEN
                out.add(addr)
    return out


@pytest.fixture
def app(tmp_path):
    """``flexjoint app --port 0 --no-browser``: (url, out folder); stopped afterwards."""
    out = tmp_path / "saved"
    proc = subprocess.Popen(
        [FLEXJOINT, "app", "--port", "0", "--no-browser", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        line = ""
        while time.monotonic() < deadline and "http://" not in line:
            ready, _, _ = select.select([proc.stdout], [], [], 0.5)
            if ready:
                line = proc.stdout.readline()
                if not line and proc.poll() is not None:
                    break
        assert "http://127.0.0.1:" in line, (
            line,
            proc.poll(),
            proc.stderr.read(2000) if proc.poll() is not None else "",
        )
        url = line.split("serving ", 1)[1].split()[0]
        yield url, out
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


def test_tau_slider_updates_bode_and_response(app, browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    url, out = app
    port = int(url.rsplit(":", 1)[1].strip("/"))
    assert _listen_address(port) == {"0100007F"}  # 127.0.0.1 only
    browser.get(url)
    wait_for(lambda: browser.execute_script(READY), 30, "the first design and run")
    wait_for(lambda: "update 1" in browser.title, 10, "the first update")
    tau0 = _model(browser, "tau", "value")
    f0, q0 = _data(browser, "bode_src", "f"), _data(browser, "bode_src", "q_db")
    th0 = _data(browser, "dob_src", "theta_n")
    info0 = _model(browser, "info", "text")

    # drag the tau slider's handle to the right, as a user does
    handle = _view(browser, "tau", "v.shadow_el.querySelector('.noUi-handle')")
    assert handle is not None
    ActionChains(browser).drag_and_drop_by_offset(handle, 60, 0).perform()
    wait_for(lambda: "update 2" in browser.title, 30, "the update after moving tau")
    tau1 = _model(browser, "tau", "value")
    assert tau1 > tau0 * 1.5
    # the Bode data follow the new tau: the grid starts at 0.01/tau [rad/s]
    f1, q1 = _data(browser, "bode_src", "f"), _data(browser, "bode_src", "q_db")
    assert f1[0] == pytest.approx(0.01 / tau1 / (2 * 3.141592653589793), rel=1e-6)
    assert f1 != f0 and q1 != q0
    th1 = _data(browser, "dob_src", "theta_n")
    assert len(th1) == len(th0) and th1 != th0  # the closed loop ran again
    assert _model(browser, "info", "text") != info0
    status = _model(browser, "status", "text")
    assert "update 2:" in status
    ms = float(status.split("update 2: ")[1].split(" ms")[0])
    assert ms < 2000  # generous on a loaded CI machine; the benchmark holds the 300 ms

    # save buttons: the files appear in the --out folder
    for name, fname in (("save_toml", "scenario.toml"), ("save_json", "design.json")):
        button = _view(browser, name, "v.shadow_el.querySelector('button')")
        button.click()
        wait_for(lambda fname=fname: (out / fname).is_file(), 30, f"{fname} to be saved")
    import json

    from flexjoint.scenarios import load

    dob = load(str(out / "scenario.toml")).raw["variants"][1]["controllers"][0]
    assert dob["kind"] == "motor_dob" and dob["tau"] == pytest.approx(tau1)
    assert json.loads((out / "design.json").read_text())["tau"] == pytest.approx(tau1)

    png = browser.get_screenshot_as_png()
    (tmp_path / "app.png").write_bytes(png)
    if os.environ.get("FLEXJOINT_KEEP_SCREENSHOTS"):
        (tmp_path / "app.png").replace(
            os.path.join(os.environ["FLEXJOINT_KEEP_SCREENSHOTS"], "app.png")
        )
    page = pixel_stats(png)
    # a painted page, not a blank one (about 5 % ink: the clean PD baseline of the
    # testbed draws thinner than the noisy one it had on the wrong base)
    assert page["non_background"] > 0.03 and page["colours"] > 30, page
    for fig in ("bode_mag", "angles", "torques"):
        r = _view(
            browser, fig, "(b => [b.left, b.top, b.right, b.bottom])(v.el.getBoundingClientRect())"
        )
        ratio = browser.execute_script("return window.devicePixelRatio")
        box = [x * ratio for x in r]
        stats = pixel_stats(png, box)
        assert stats["coloured"] > 0.003 and stats["colours"] > 10, (fig, stats)
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def test_upload_of_an_identified_model_and_its_error_beside_the_field(app, browser, tmp_path):
    import json

    from selenium.webdriver.support.ui import Select

    url, _ = app
    browser.get(url)
    wait_for(lambda: browser.execute_script(READY), 30, "the first design and run")
    wait_for(lambda: "update 1" in browser.title, 10, "the first update")

    def line(name: str) -> str:  # the text the page shows under a field
        return _view(browser, f"{name}_error", "v.shadow_el.textContent") or ""

    from flexjoint.app.model import PLANTS

    Select(_view(browser, "plant", "v.input_el")).select_by_visible_text(PLANTS["identified"])
    wait_for(lambda: "no file" in line("identified"), 20, "the line asking for a file")
    upload = _view(browser, "upload", "v.input_el")
    (tmp_path / "bad.json").write_text('{"K": 1}')
    upload.send_keys(str(tmp_path / "bad.json"))
    wait_for(lambda: "'bad.json', expected a JSON object" in line("identified"), 20, "refusal")
    assert str(tmp_path) not in line("identified") and "update 1" in browser.title
    (tmp_path / "stick.json").write_text(json.dumps({"estimates": {"b": 0.1, "a": 5.0}}))
    upload.send_keys(str(tmp_path / "stick.json"))
    wait_for(lambda: "update 2" in browser.title, 30, "the update of the uploaded model")
    assert _model(browser, "q", "value") == "Q20"  # not motor form: the classic DOB
    assert not _model(browser, "identified_error", "visible")
    assert "peak tilt, DOB" in _model(browser, "info", "text")
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def test_unstable_designs_show_red_with_the_reason_and_the_loop_view(app, browser):
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    url, _ = app
    browser.get(url)
    wait_for(lambda: browser.execute_script(READY), 30, "the first design and run")
    wait_for(lambda: "update 1" in browser.title, 10, "the first update")

    def verdict() -> str:  # what the page shows in the verdict box
        text = "(b => b ? b.innerText : '')(v.shadow_el.querySelector('div b'))"
        return _view(browser, "verdict", text) or ""

    def red() -> bool:
        colour = _view(
            browser, "verdict", "getComputedStyle(v.shadow_el.querySelector('div b')).color"
        )
        return colour == "rgb(164, 22, 26)"

    assert verdict().startswith("robust: sampled loop stable") and not red()
    # the loop view's data travel when its tab is shown: none while it is hidden
    assert len(_data(browser, "loop_src", "l_db")) == 0
    browser.execute_script("Bokeh.documents[0].get_model_by_name('views').active = 1")
    wait_for(lambda: len(_data(browser, "loop_src", "l_db")) > 100, 10, "the loop view's data")
    # the loop view: open-loop Bode with margins, z-plane poles, the Nyquist curve
    assert len(_data(browser, "poles_src", "x")) > 3
    assert len(_data(browser, "nyq_src", "re")) > 100
    assert "N = 0 (clockwise around −1)" in _model(browser, "nyquist_title", "text")
    assert "GM" in _model(browser, "loop_title", "text")

    # tau = 2.5 ms typed: the testbed's DOB diverges
    field = _view(browser, "tau_text", "v.input_el")
    field.clear()
    field.send_keys("0.0025", Keys.ENTER)
    wait_for(lambda: "update 2" in browser.title, 60, "the update after typing tau")
    assert _model(browser, "tau", "value") == 0.0025
    text = verdict()
    assert text.startswith("unstable: the DOB run diverged at t = "), text
    assert "unstable at the nominal plant (pole at |z| = 1.64" in text and red()

    # below Ts: refused under the field, in its words
    field.clear()
    field.send_keys("0.001", Keys.ENTER)
    line = lambda: _view(browser, "tau_error", "v.shadow_el.textContent") or ""  # noqa: E731
    wait_for(lambda: "above Ts = 2 ms" in line(), 20, "the refusal under tau")
    assert "update 2" in browser.title

    # an unstable custom plant 0.095/(s^2 - 50)
    from flexjoint.app.model import PLANTS

    Select(_view(browser, "plant", "v.input_el")).select_by_visible_text(PLANTS["custom"])
    wait_for(lambda: "update 3" in browser.title, 60, "the custom plant")
    den = _view(browser, "den", "v.input_el")
    den.clear()
    den.send_keys("1 0 -50", Keys.ENTER)
    wait_for(lambda: "update 4" in browser.title, 60, "the unstable plant")
    text = verdict()
    assert "the DOB run left ±π rad" in text and "unstable at the nominal plant" in text, text
    assert red()
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
