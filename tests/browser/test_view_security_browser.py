"""imuq view against other web pages, in headless Chromium (issue 23, rows 1-3): a page served from a second
local origin (another port of 127.0.0.1) tries to open the view's WebSocket, to read the view's page (for its
token), and to send CALIBRATE -- well-formed and malformed; a DNS name that resolves to 127.0.0.1 (Chromium's
--host-resolver-rules, as a rebinding attacker's name would) loads neither the page nor the WebSocket. All are
refused, the device emulator receives no command from them, and the view keeps serving its own page, whose
Calibrate still reaches the device."""
from __future__ import annotations

import http.server
import json
import shutil
import threading
from pathlib import Path
from typing import Any, Dict, Iterator

import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from conftest import CHROMEDRIVER, CHROMIUM
from devemu import DeviceEmulator
from imuq import protocol as P
from viewproc import View

REBOUND = "rebound.example"  # resolves to 127.0.0.1 in this browser only

ATTACK_JS = """
const target = %(target)s, calibrate = %(calibrate)s;
const out = (window.attack = {ws: {}, done: false});
function tryWs(name, url) {
  return new Promise((resolve) => {
    let opened = false; const got = [];
    let ws;
    try { ws = new WebSocket(url); } catch (e) { resolve({error: String(e)}); return; }
    ws.onopen = () => { opened = true; for (const c of calibrate) ws.send(c); };
    ws.onmessage = (e) => got.push(String(e.data).slice(0, 200));
    ws.onclose = (e) => resolve({opened, code: e.code, got});
    setTimeout(() => { try { ws.close(); } catch (e) {} resolve({opened, got, timeout: true}); }, 4000);
  }).then((r) => { out.ws[name] = r; });
}
async function steal(name, url) {
  try { const r = await fetch(url, {mode: "cors"}); out[name] = "read: " + (await r.text()).slice(0, 200); }
  catch (e) { out[name] = "refused: " + e.name; }
}
(async () => {
  await steal("page", `http://${target}/`);
  await steal("rebound_page", `http://%(rebound)s/`);
  await tryWs("no_token", `ws://${target}/ws`);
  await tryWs("guessed_token", `ws://${target}/ws?token=` + "A".repeat(32));
  await tryWs("rebound", `ws://%(rebound)s/ws`);
  out.done = true;
})();
"""


@pytest.fixture(scope="module")
def driver() -> Iterator[Any]:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for exe in (CHROMIUM, CHROMEDRIVER):
        if not shutil.which(exe):
            pytest.fail(f"{exe} is missing: run 'make test-view' (it installs chromium and chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1280,800",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                f"--host-resolver-rules=MAP {REBOUND} 127.0.0.1"):
        opts.add_argument(arg)
    d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        yield d
    finally:
        d.quit()


class OtherOrigin:
    """A second local web server (another port: another origin) serving one attacking page."""

    def __init__(self, html: str) -> None:
        body = html.encode()

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args: Any) -> None:
                pass
        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.server.server_address[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


def test_pages_of_another_origin_are_refused_and_the_view_keeps_serving(driver) -> None:
    with DeviceEmulator(rate_hz=100, mask=P.SEL_ORIENTATION | P.SEL_STATUS, transport="tcp",
                        hold_until_host=True) as emu:
        view = View(emu.path, "--timeout", "5")
        try:
            port = int(view.url.rstrip("/").rsplit(":", 1)[1])
            target = f"127.0.0.1:{port}"
            calibrate = [json.dumps({"cmd": "calibrate", "ms": 500}), json.dumps({"cmd": "calibrate", "ms": "abc"})]
            script = ATTACK_JS % {"target": json.dumps(target), "calibrate": json.dumps(calibrate),
                                  "rebound": f"{REBOUND}:{port}"}
            other = OtherOrigin(f"<!doctype html><title>another page</title><script>{script}</script>")
            try:
                # the view's own page first: it connects and shows the live attitude
                driver.get(view.url)
                wait = WebDriverWait(driver, 60, poll_frequency=0.05)
                wait.until(lambda d: d.execute_script("return window.imuqView && window.imuqView.state && "
                                                      "window.imuqView.state.frame !== null"))
                driver.get(f"http://127.0.0.1:{other.port}/attack.html")
                wait.until(lambda d: d.execute_script("return window.attack && window.attack.done"))
                attack: Dict[str, Any] = driver.execute_script("return window.attack")
                # a DNS name rebound to 127.0.0.1: the server does not serve it (421), so no page and no token
                driver.get(f"http://{REBOUND}:{port}/")
                rebound_text = driver.find_element(By.TAG_NAME, "body").text
                # the view's own page still works: Calibrate reaches the device and its ACK shows
                driver.get(view.url)
                wait.until(lambda d: d.execute_script("return window.imuqView && window.imuqView.state && "
                                                      "window.imuqView.state.frame !== null"))
                driver.find_element(By.ID, "cal-ms").clear()
                driver.find_element(By.ID, "cal-ms").send_keys("1300")
                driver.find_element(By.ID, "calibrate").click()
                wait.until(lambda d: d.execute_script(
                    "return window.imuqView.acks.some((a) => a.result === 'ok')"))
                still = driver.execute_script("return window.imuqView.state.link.up")
            finally:
                other.close()
            commands = [c for c in emu.commands if isinstance(c, P.Calibrate)]
            alive = view.proc.poll() is None
        finally:
            view.kill()
    assert attack["page"].startswith("refused") and attack["rebound_page"].startswith("refused"), attack
    for name in ("no_token", "guessed_token", "rebound"):
        r = attack["ws"][name]
        assert r.get("opened") is False and r.get("got") == [], (name, r)
    assert "imuq view" not in rebound_text or "does not serve that host name" in rebound_text, rebound_text
    assert "does not serve that host name" in rebound_text
    assert [c.duration_ms for c in commands] == [1300]  # only the view's own page's Calibrate reached the device
    assert still is True and alive
