"""imuq view without a browser: the vendored three.js is the recorded npm release and the page loads nothing from
elsewhere; the server's HTTP and WebSocket ends, as a page sees them (aiohttp's client), live from the device
emulator (frames, counters, Calibrate, the link's death) and playing back log files (seek, play). The real browser
against the QEMU firmware: tests/browser/test_view_browser.py."""
from __future__ import annotations

import asyncio
import hashlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Dict, List

import aiohttp
import pytest

from devemu import DeviceEmulator
from viewproc import View
from imuq import protocol as P
from imuq.log import FlightLog
from imuq.telemetry import euler_deg

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "host" / "imuq" / "view" / "static"


def test_vendored_three_is_the_recorded_npm_release() -> None:
    lines = (STATIC / "three" / "VENDOR.txt").read_text().splitlines()
    m = re.match(r"three (\d+)\.(\d+)\.(\d+) from the npm registry .* licence MIT", lines[0])
    assert m, lines[0]
    for line in lines[1:]:
        digest, name = line.split()
        assert hashlib.sha256((STATIC / "three" / name).read_bytes()).hexdigest() == digest, name
    assert {ln.split()[1] for ln in lines[1:]} == {"three.module.js", "three.core.js", "addons/OrbitControls.js",
                                                   "LICENSE"}
    assert f"REVISION = '{m.group(2)}'" in (STATIC / "three" / "three.core.js").read_text()
    assert (STATIC / "three" / "LICENSE").read_text().startswith("The MIT License")


def test_the_page_loads_nothing_from_another_host() -> None:
    for name in ("index.html", "view.js", "view.css"):
        text = (STATIC / name).read_text()
        assert not re.search(r"https?://", text), name  # no CDN, no font or script from elsewhere
    html = (STATIC / "index.html").read_text()
    imap = json.loads(re.search(r'<script type="importmap">(.*?)</script>', html, re.S).group(1))
    assert imap["imports"] == {"three": "/static/three/three.module.js", "three/addons/": "/static/three/addons/"}
    js = (STATIC / "view.js").read_text()
    assert set(re.findall(r'^import .* from "([^"]+)";$', js, re.M)) == {"three", "three/addons/OrbitControls.js"}
    assert "ws://${location.host}/ws?token=" in js


@pytest.fixture
def views():
    started: List[View] = []

    def start(*args: str) -> View:
        v = View(*args)
        started.append(v)
        return v
    yield start
    for v in started:
        v.kill()


class Page:
    """What a page does over the WebSocket: collects messages, sends commands."""

    def __init__(self, ws: aiohttp.ClientWebSocketResponse) -> None:
        self.ws = ws
        self.msgs: List[Dict[str, Any]] = []

    async def until(self, pred: Callable[[Dict[str, Any]], bool], timeout: float = 20.0) -> Dict[str, Any]:
        """The first message from now on (or already received, if it is the last one) that satisfies pred."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            assert left > 0, f"no such message within {timeout} s; last: {self.msgs[-1:]}"
            m = await self.ws.receive(timeout=left)
            if m.type != aiohttp.WSMsgType.TEXT:
                raise AssertionError(f"socket closed ({m.type}) while waiting; last: {self.msgs[-1:]}")
            msg = json.loads(m.data)
            self.msgs.append(msg)
            if pred(msg):
                return msg

    async def drain(self) -> None:
        """Every message until the server closes the socket."""
        while True:
            m = await self.ws.receive(timeout=30)
            if m.type != aiohttp.WSMsgType.TEXT:
                return
            self.msgs.append(json.loads(m.data))

    def states(self) -> List[Dict[str, Any]]:
        return [m for m in self.msgs if m["type"] == "state"]


async def session_token(http: aiohttp.ClientSession, url: str) -> str:
    """The session's token, as the page gets it: from the page the server serves."""
    async with http.get(url) as r:
        return re.search(r'<meta name="imuq-token" content="([^"]+)">', await r.text()).group(1)


def page(url: str, body: Callable[[Page], Any]) -> Any:
    async def main() -> Any:
        async with aiohttp.ClientSession() as http:
            token = await session_token(http, url)
            async with http.ws_connect(url + "ws?token=" + token) as ws:
                return await body(Page(ws))
    return asyncio.run(main())


def counters(state: Dict[str, Any]) -> Dict[str, Any]:
    return {c["key"]: c["value"] for c in state["counters"]}


def test_view_serves_the_page_and_its_static_files(tmp_path: Path, views) -> None:
    log = tmp_path / "q.csv"
    log.write_text("t,qw,qx,qy,qz\n0.0,1,0,0,0\n0.5,0.7071067811865476,0,0,0.7071067811865476\n")
    v = views(str(log))
    assert f"imuq view: playing back {log}: open http://127.0.0.1:" in v.line

    async def fetch() -> Dict[str, Any]:
        out = {}
        async with aiohttp.ClientSession() as http:
            for path in ("", "static/view.js", "static/view.css", "static/three/three.module.js",
                         "static/three/three.core.js", "static/three/addons/OrbitControls.js", "static/nothing.js"):
                async with http.get(v.url + path) as r:
                    out[path] = (r.status, r.content_type, len(await r.read()))
        return out
    got = asyncio.run(fetch())
    assert got[""][:2] == (200, "text/html")
    for path in ("static/view.js", "static/three/three.module.js", "static/three/three.core.js",
                 "static/three/addons/OrbitControls.js"):
        assert got[path][0] == 200 and got[path][1] in ("text/javascript", "application/javascript"), path
        assert got[path][2] == (STATIC / path[len("static/"):]).stat().st_size
    assert got["static/nothing.js"][0] == 404


def write_flight_log(path: Path) -> List[P.Orientation]:
    """A flight log as `imuq log` writes it (FlightLog): 300 orientations at 100 Hz turning about all axes, a gap
    of 3 frames, a device reset (the device's clock starts again)."""
    import math
    log = FlightLog(path)
    hello = P.Hello(fw_major=1, board="emu", sample_rate_hz=1000, output_rate_hz=100)
    log.start(hello, "socket://test")
    rx = P.Receiver()
    oris = []
    seq = 0
    for k in range(300):
        if k == 200:  # reset: a boot hello, then sequence and clock start again
            for ev in rx.feed(P.encode_message(hello, 0)):
                log.add(ev)
            seq = 1
        t_us = (k if k < 200 else k - 200) * 10_000 + 5_000
        a = 0.02 * k
        w, x, y, z = math.cos(a), math.sin(a) * 0.6, math.sin(a) * 0.48, math.sin(a) * 0.64
        o = P.Orientation(t_us, round(w * 65536), round(x * 65536), round(y * 65536), round(z * 65536),
                          flags=0x0001 | (0x0008 if 100 <= k < 150 else 0) | (0x0020 if k % 7 == 0 else 0))
        if k == 50:
            seq += 3  # three frames lost on the link
        for ev in rx.feed(P.encode_message(o, seq)):
            log.add(ev)
        seq += 1
        oris.append(o)
    log.close()
    return oris


def test_view_plays_back_a_flight_log(tmp_path: Path, views) -> None:
    path = tmp_path / "flight.csv"
    oris = write_flight_log(path)
    rows = [ln.split(",") for ln in path.read_text().splitlines() if ln[:1].isdigit()]
    assert len(rows) == 300
    v = views(str(path))

    async def body(pg: Page) -> None:
        hello = await pg.until(lambda m: m["type"] == "hello")
        assert hello["mode"] == "file" and hello["records"] == 300 and hello["commands"] == []
        assert [i["key"] for i in hello["indicators"]] == ["at_rest", "accel_rejected", "calibrating"]
        first = await pg.until(lambda m: m["type"] == "state")
        assert first["frame"]["seq"] == 0 and first["playback"]["playing"] is False
        c = counters(first)
        assert c["records"] == 300 and c["lost"] == 3 and c["resets"] == 1 and c["record"] == 1
        # the time axis runs on across the reset: record 200 one step after record 199
        t0, t1 = hello["t0"], hello["t1"]
        assert t0 == 0.005 and abs(t1 - (0.005 + 299 * 0.01)) < 1e-9
        for k in (0, 1, 57, 123, 199, 200, 201, 299):
            t = 0.005 + k * 0.01
            await pg.ws.send_json({"cmd": "seek", "t": t + 0.004})  # inside record k's interval: shows record k
            st = await pg.until(lambda m: m["type"] == "state" and counters(m)["record"] == k + 1)
            f, o, row = st["frame"], oris[k], rows[k]
            assert f["q"] == [float(v_) for v_ in row[1:5]] == [v_ / 65536 for v_ in (o.w, o.x, o.y, o.z)]
            assert f["flags"] == o.flags and f["seq"] == int(row[6])
            assert f["euler"] == list(euler_deg(*f["q"]))
            names = set(f["flag_names"])
            assert ("AT_REST" in names) == (100 <= k < 150) and ("ACCEL_REJECTED" in names) == (k % 7 == 0)
            assert abs(st["playback"]["t"] - t) < 1e-9
        await pg.ws.send_json({"cmd": "seek", "t": 0.0})
        await pg.until(lambda m: m["type"] == "state" and counters(m)["record"] == 1)
        await pg.ws.send_json({"cmd": "speed", "speed": 4})
        await pg.ws.send_json({"cmd": "play"})
        await pg.until(lambda m: m["type"] == "state" and m["playback"]["playing"] and counters(m)["record"] > 30)
        last = await pg.until(lambda m: m["type"] == "state" and not m["playback"]["playing"], timeout=30)
        assert counters(last)["record"] == 300  # played to the end, then stopped
        played = [counters(m)["record"] for m in pg.states() if m["playback"]["playing"]]
        assert played == sorted(played) and len(set(played)) > 10
    page(v.url, body)


def test_view_plays_back_a_plain_quaternion_csv(tmp_path: Path, views) -> None:
    path = tmp_path / "est.csv"
    path.write_text("# from imuq replay\nt,qw,qx,qy,qz\n0.000,1,0,0,0\n0.010,0.9,0.1,0.2,0.3\n")
    v = views(str(path))

    async def body(pg: Page) -> None:
        hello = await pg.until(lambda m: m["type"] == "hello")
        assert hello["indicators"] == [] and hello["records"] == 2
        await pg.ws.send_json({"cmd": "seek", "t": 1.0})
        st = await pg.until(lambda m: m["type"] == "state" and counters(m)["record"] == 2)
        assert st["frame"]["q"] == [0.9, 0.1, 0.2, 0.3] and st["frame"]["flags"] is None
    page(v.url, body)


def test_view_errors_are_one_line(tmp_path: Path, views) -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "imuq.cli", "view", *args], capture_output=True, text=True,
                              timeout=30, env=env)
    bad = tmp_path / "bad.csv"
    bad.write_text("hello,world\n1,2\n")
    r = run(str(bad), "--http-port", "0")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "expected the header line 't,qw,qx,qy,qz'" in r.stderr
    empty = tmp_path / "empty.csv"
    empty.write_text("t,qw,qx,qy,qz\n")
    r = run(str(empty), "--http-port", "0")
    assert r.returncode == 2 and "no orientation records" in r.stderr
    r = run(str(tmp_path / "missing.csv"), "--http-port", "0")
    assert r.returncode == 3 and "does not exist" in r.stderr and r.stderr.count("\n") == 1
    good = tmp_path / "q.csv"
    good.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n")
    v = views(str(good))
    busy = v.url.rstrip("/").rsplit(":", 1)[1]
    r = run(str(good), "--http-port", busy)
    assert r.returncode == 2 and f"cannot serve on 127.0.0.1:{busy}" in r.stderr and r.stderr.count("\n") == 1


def test_view_live_from_the_device_emulator(views) -> None:
    with DeviceEmulator(rate_hz=200, mask=P.SEL_ORIENTATION | P.SEL_STATUS, transport="tcp", close_after=600,
                        hold_until_host=True) as emu:
        v = views(emu.path, "--timeout", "3")

        async def body(pg: Page) -> Page:
            hello = await pg.until(lambda m: m["type"] == "hello")
            assert hello["mode"] == "live" and hello["source"] == emu.path and hello["commands"] == ["calibrate"]
            assert hello["device"].startswith("board=emu fw=1.2.3")
            await pg.until(lambda m: m["type"] == "state" and m["frame"] is not None)
            await pg.ws.send_json({"cmd": "calibrate", "ms": 1500})
            await pg.until(lambda m: m["type"] == "ack" and m["result"] == "sent")
            await pg.until(lambda m: m["type"] == "ack" and m["result"] == "ok")
            await pg.drain()  # until the emulator cuts the link (mid-frame, after 600) and the server stops
            return pg
        pg = page(v.url, body)
        r = v.finish()
        sent = {o.seq: o for o in emu.orientations}
        commands = list(emu.commands)
    assert any(isinstance(c, P.Calibrate) and c.duration_ms == 1500 for c in commands)
    states = [m for m in pg.states() if m["frame"] is not None]
    assert len(states) > 20
    for st in states:  # every frame shown is one the device sent, exactly (Q16), with its flags
        f = st["frame"]
        o = sent[f["seq"]]
        assert f["q16"] == [o.w, o.x, o.y, o.z] and f["q"] == list(o.quat) and f["flags"] == o.flags
        assert f["t_us"] == o.t_us and f["euler"] == list(euler_deg(*o.quat))
    seqs = [st["frame"]["seq"] for st in states]
    assert seqs == sorted(seqs)
    final = pg.states()[-1]
    assert final.get("final") is True and final["link"]["up"] is False and "lost" in final["link"]["message"]
    c = counters(final)
    # the last state counts every orientation the emulator wrote whole, and shows the last of them
    assert c["orientations"] == len(sent) == 600 and c["lost"] == 0 and c["crc_errors"] == 0
    assert final["frame"]["seq"] == max(sent) and c["samples"] > 0 and "dropped_frames" in c
    assert r.returncode == 3 and r.stderr.count("imuq view: error:") == 1 and "lost" in r.stderr
    assert "600 orientation records" in r.stderr
