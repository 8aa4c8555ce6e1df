"""imuq view as a local server that lets no other web page in (issue 23, rows 1-4 and 9 at the protocol level;
the same rows in a real browser: tests/browser/test_view_security_browser.py): the Host header against DNS
rebinding, the Origin of a WebSocket, the session's token, schema-validated commands with one error back to the
page that sent it, strict JSON, a device thread that fails, and a fuzz of the WebSocket by 20 pages at once."""
from __future__ import annotations

import asyncio
import json
import random
import re
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import aiohttp
import pytest

from devemu import DeviceEmulator
from test_view import Page, counters, session_token, views  # noqa: F401  (views: the fixture)
from imuq import protocol as P
from imuq.errors import INTERNAL_ERROR
from imuq.view.sources import LiveSource


def strict_loads(text: str) -> Any:
    """JSON as a browser's JSON.parse reads it: NaN / Infinity are not JSON."""
    def refuse(name: str) -> Any:
        raise AssertionError(f"{name} in a message: not JSON, a browser cannot parse it")
    return json.loads(text, parse_constant=refuse)


def port_of(url: str) -> int:
    return int(url.rstrip("/").rsplit(":", 1)[1])


def quat_log(tmp_path: Path, rows: int = 50) -> Path:
    p = tmp_path / "q.csv"
    p.write_text("t,qw,qx,qy,qz\n" + "".join(f"{k * 0.01:.2f},1,0,0,0\n" for k in range(rows)))
    return p


async def ws_status(url: str, *, token: Optional[str], headers: Dict[str, str]) -> int:
    """The HTTP status of a WebSocket upgrade (101 when accepted)."""
    async with aiohttp.ClientSession() as http:
        q = f"?token={token}" if token is not None else ""
        try:
            async with http.ws_connect(url + "ws" + q, headers=headers) as ws:
                await ws.close()
                return 101
        except aiohttp.WSServerHandshakeError as exc:
            return exc.status


def test_websocket_from_another_origin_or_without_the_token_is_refused(tmp_path: Path, views) -> None:
    """Row 1: another page (another localhost port) opened the WebSocket and read everything."""
    v = views(str(quat_log(tmp_path)))
    port = port_of(v.url)

    async def main() -> Dict[str, int]:
        async with aiohttp.ClientSession() as http:
            token = await session_token(http, v.url)
        own = {"Origin": f"http://127.0.0.1:{port}"}
        return {
            "own origin + token": await ws_status(v.url, token=token, headers=own),
            "no Origin (not a browser) + token": await ws_status(v.url, token=token, headers={}),
            "own origin, no token": await ws_status(v.url, token=None, headers=own),
            "own origin, wrong token": await ws_status(v.url, token="x" * 32, headers=own),
            "other port + token": await ws_status(v.url, token=token,
                                                  headers={"Origin": f"http://127.0.0.1:{port + 1}"}),
            "other host + token": await ws_status(v.url, token=token, headers={"Origin": "http://evil.example"}),
            "null origin + token": await ws_status(v.url, token=token, headers={"Origin": "null"}),
            "https own + token": await ws_status(v.url, token=token, headers={"Origin": f"https://127.0.0.1:{port}"}),
        }
    got = asyncio.run(main())
    assert got == {"own origin + token": 101, "no Origin (not a browser) + token": 101,
                   "own origin, no token": 403, "own origin, wrong token": 403, "other port + token": 403,
                   "other host + token": 403, "null origin + token": 403, "https own + token": 403}


def test_a_rebound_dns_name_gets_neither_the_page_nor_the_websocket(tmp_path: Path, views) -> None:
    """Row 2: `Host: evil.example` got the page (200) and its WebSocket."""
    v = views(str(quat_log(tmp_path)))
    port = port_of(v.url)

    async def main() -> Dict[str, Tuple[int, str]]:
        out = {}
        async with aiohttp.ClientSession() as http:
            token = await session_token(http, v.url)
            for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1.nip.io:{port}", f"127.0.0.1:{port + 1}",
                         f"localhost:{port}", f"127.0.0.1:{port}", f"[::1]:{port}", ""):
                for path in ("", "static/view.js"):
                    async with http.get(v.url + path, headers={"Host": host}) as r:
                        out[f"{host} /{path}"] = (r.status, (await r.text())[:40])
            status = await ws_status(v.url, token=token, headers={"Host": f"evil.example:{port}",
                                                                   "Origin": f"http://evil.example:{port}"})
            out["ws"] = (status, "")
        return out
    got = asyncio.run(main())
    for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1.nip.io:{port}", f"127.0.0.1:{port + 1}", ""):
        for path in ("", "static/view.js"):
            assert got[f"{host} /{path}"][0] == 421, (host, path, got[f"{host} /{path}"])
    for host in (f"localhost:{port}", f"127.0.0.1:{port}", f"[::1]:{port}"):
        assert got[f"{host} /"][0] == 200 and got[f"{host} /static/view.js"][0] == 200
    assert got["ws"][0] == 421


def test_the_page_carries_the_token_and_may_not_be_framed(tmp_path: Path, views) -> None:
    v = views(str(quat_log(tmp_path)))

    async def main() -> Tuple[str, Dict[str, str], str]:
        async with aiohttp.ClientSession() as http:
            async with http.get(v.url) as r:
                html, headers = await r.text(), dict(r.headers)
            token = re.search(r'<meta name="imuq-token" content="([^"]+)">', html).group(1)
        v2 = views(str(quat_log(tmp_path)))
        async with aiohttp.ClientSession() as http:
            other = await session_token(http, v2.url)
        return token, headers, other
    token, headers, other = asyncio.run(main())
    assert len(token) >= 32 and token != other  # per session, unguessable
    assert headers["X-Frame-Options"] == "DENY" and "frame-ancestors 'none'" in headers["Content-Security-Policy"]


async def _connect(http: aiohttp.ClientSession, url: str) -> aiohttp.ClientWebSocketResponse:
    token = await session_token(http, url)
    return await http.ws_connect(url + "ws?token=" + token)


def test_a_malformed_command_is_one_error_to_its_page_only(views) -> None:
    """Row 3: {"cmd":"calibrate","ms":"abc"} raised in the device thread, closed every page, exit status 0."""
    with DeviceEmulator(rate_hz=200, mask=P.SEL_ORIENTATION | P.SEL_STATUS, transport="tcp", close_after=1500,
                        hold_until_host=True) as emu:
        v = views(emu.path, "--timeout", "3")

        async def main() -> Tuple[List[Dict[str, Any]], List[Dict[str, Any]]]:
            async with aiohttp.ClientSession() as http:
                a, b = Page(await _connect(http, v.url)), Page(await _connect(http, v.url))
                await a.until(lambda m: m["type"] == "state" and m["frame"] is not None)
                await b.until(lambda m: m["type"] == "state" and m["frame"] is not None)
                bad = [{"cmd": "calibrate", "ms": "abc"}, {"cmd": "calibrate", "ms": -1},
                       {"cmd": "calibrate", "ms": 70000}, {"cmd": "calibrate", "ms": 1.5},
                       {"cmd": "calibrate", "ms": True}, {"cmd": "calibrate", "extra": 1}, {"cmd": "seek", "t": 1},
                       {"cmd": None}, {}, [], "calibrate", 7]
                errors = []
                for msg in bad:
                    await a.ws.send_str(json.dumps(msg))
                    errors.append(await a.until(lambda m: m["type"] in ("error", "ack")))
                for text in ('{"cmd": "calibrate", "ms": NaN}', "{", '{"cmd":"calibrate","cmd":"calibrate"}'):
                    await a.ws.send_str(text)
                    errors.append(await a.until(lambda m: m["type"] in ("error", "ack")))
                await a.ws.send_bytes(b"\x00\xff")
                errors.append(await a.until(lambda m: m["type"] in ("error", "ack")))
                # the view and the other page go on: a good command from b reaches the device and is acknowledged
                await b.ws.send_json({"cmd": "calibrate", "ms": 1200})
                await b.until(lambda m: m["type"] == "ack" and m["result"] == "ok")
                await a.until(lambda m: m["type"] == "ack" and m["result"] == "ok")  # every page sees ACKs
                await b.until(lambda m: m["type"] == "state" and m["frame"] is not None)
                await a.ws.close()
                await b.ws.close()
                return errors, b.msgs
        errors, b_msgs = asyncio.run(main())
        commands = list(emu.commands)
        v.kill()
    assert [e["type"] for e in errors] == ["error"] * len(errors)
    assert all(e["error"] and "\n" not in e["error"] for e in errors)
    assert "ms" in errors[0]["error"] and "unknown command" in errors[6]["error"]
    assert not any(m["type"] == "error" for m in b_msgs)  # the errors went to the page that sent them only
    assert [c.duration_ms for c in commands if isinstance(c, P.Calibrate)] == [1200]


def test_a_zero_or_nan_quaternion_is_strict_json(tmp_path: Path, views) -> None:
    """Row 4: "euler": [NaN, NaN, NaN] is not JSON; the browser never rendered."""
    p = tmp_path / "q.csv"
    p.write_text("t,qw,qx,qy,qz\n0.00,0,0,0,0\n0.01,nan,0,0,0\n0.02,inf,0,0,0\n0.03,1,0,0,0\n")
    v = views(str(p))

    async def main() -> List[Dict[str, Any]]:
        async with aiohttp.ClientSession() as http:
            ws = await _connect(http, v.url)
            frames = []
            for t in (0.0, 0.01, 0.02, 0.03):
                await ws.send_json({"cmd": "seek", "t": t})
                while True:
                    m = await ws.receive(timeout=20)
                    msg = strict_loads(m.data)
                    if msg["type"] == "state" and msg["playback"]["t"] == t:
                        frames.append(msg["frame"])
                        break
            await ws.close()
            return frames
    frames = asyncio.run(main())
    assert [f["valid"] for f in frames] == [False, False, False, True]
    assert frames[0]["q"] == [0.0, 0.0, 0.0, 0.0] and frames[0]["euler"] == [None, None, None]
    assert frames[1]["q"] == [None, 0.0, 0.0, 0.0] and frames[2]["q"] == [None, 0.0, 0.0, 0.0]
    assert frames[3]["euler"] == [0.0, 0.0, 0.0]


class _FailingSession:
    """A Session whose reading fails with a bug (not a link error)."""
    url = "emu://failing"

    class rx:  # noqa: N801
        hello = None
        link = P.Receiver().link
        stats = P.Receiver().stats

    class rate:  # noqa: N801
        @staticmethod
        def rate() -> float:
            return 0.0
    reconnects = 0

    def wait_hello(self, timeout: float) -> None:
        pass

    def events(self, duration: Optional[float], idle_timeout: float) -> Any:
        yield from ()
        raise RuntimeError("a bug in reading")


def test_a_device_thread_that_fails_is_an_error_not_status_0() -> None:
    msgs: List[Dict[str, Any]] = []
    src = LiveSource(_FailingSession(), msgs.append)  # type: ignore[arg-type]
    src.start()
    assert src.done.wait(10)
    assert src.error is not None and src.error.status == INTERNAL_ERROR and "a bug in reading" in str(src.error)
    assert msgs[-1]["final"] is True and msgs[-1]["link"]["up"] is False


def _rss_kib(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


FUZZ_CLIENTS = 20
FUZZ_MESSAGES = 10_000


def _fuzz_message(rng: random.Random) -> Tuple[str, Any]:
    """("good", command) | ("bad", text or bytes) | ("huge", text): bad by construction, not by the server's rule."""
    k = rng.random()
    if k < 0.15:
        return "good", json.dumps(rng.choice([{"cmd": "play"}, {"cmd": "pause"}, {"cmd": "seek", "t": rng.uniform(-5, 5)},
                                   {"cmd": "speed", "speed": rng.uniform(0.1, 100)}]))
    if k < 0.30:
        return "bad", bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64)))
    if k < 0.45:  # random text, rarely JSON (then never an object with a known cmd: it has no braces)
        return "bad", "".join(chr(rng.choice([rng.randint(32, 126), rng.randint(0, 0x2FFF)])) for _ in
                              range(rng.randint(0, 40))).replace("{", "").replace("}", "")
    if k < 0.49:
        return "huge", "[" + "1," * 3000 + "1]"
    pick = rng.random()
    junk: Any = rng.choice([None, True, 1e308, -1, "x" * rng.randint(0, 100), [1, 2], {"a": {"b": []}}, 10 ** 40])
    if pick < 0.3:  # a known command with a wrong value or an extra key
        return "bad", json.dumps(rng.choice([{"cmd": "seek", "t": junk if not isinstance(junk, (int, float)) or
                                                                     isinstance(junk, bool) else "1"},
                                             {"cmd": "speed", "speed": rng.choice([0, -1, 101, "2", None, 1e9])},
                                             {"cmd": "play", "x": junk}, {"cmd": "calibrate", "ms": 100},
                                             {"cmd": "seek"}]))
    if pick < 0.6:  # not an object
        return "bad", json.dumps(rng.choice([junk, [junk], "play"]))
    if pick < 0.8:  # an unknown command
        return "bad", json.dumps({"cmd": rng.choice(["PLAY", "seek ", "", "eval", 0, ["play"]])})
    return "bad", "[" * rng.randint(100, 3000)  # nested deeply


async def _fuzz_client(url: str, rng: random.Random, count: int, tally: Dict[str, int]) -> None:
    async with aiohttp.ClientSession() as http:
        ws = await _connect(http, url)
        for _ in range(count):
            kind, msg = _fuzz_message(rng)
            if isinstance(msg, bytes):
                await ws.send_bytes(msg)
            else:
                await ws.send_str(msg)
            while True:  # the answer: an error (bad), a state (good), the socket closed (huge)
                m = await ws.receive(timeout=30)
                if m.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.CLOSING):
                    assert kind == "huge", (kind, msg, m)
                    assert ws.close_code == 1009
                    tally["closed"] += 1
                    ws = await _connect(http, url)
                    break
                assert m.type == aiohttp.WSMsgType.TEXT
                got = strict_loads(m.data)
                if got["type"] == "error":
                    assert kind == "bad", (kind, msg, got)
                    tally["answered"] += 1
                    break
                if kind == "good" and got["type"] == "state":
                    tally["good"] += 1
                    break
        await ws.close()


def test_fuzz_the_websocket_with_20_pages(tmp_path: Path, views) -> None:
    v = views(str(quat_log(tmp_path, rows=5000)))
    rss: List[int] = []

    async def main() -> Dict[str, int]:
        tally = {"answered": 0, "closed": 0, "good": 0}
        per = FUZZ_MESSAGES // FUZZ_CLIENTS
        # a first round warms the server up (its allocator, aiohttp's buffers); then the memory stays flat
        await asyncio.gather(*(_fuzz_client(v.url, random.Random(1000 + k), per // 5, tally)
                               for k in range(FUZZ_CLIENTS)))
        rss.append(_rss_kib(v.proc.pid))
        await asyncio.gather(*(_fuzz_client(v.url, random.Random(k), per - per // 5, tally)
                               for k in range(FUZZ_CLIENTS)))
        rss.append(_rss_kib(v.proc.pid))
        return tally
    t0 = time.monotonic()
    tally = asyncio.run(asyncio.wait_for(main(), timeout=240))
    assert sum(tally.values()) == FUZZ_MESSAGES and tally["answered"] > 5000 and tally["closed"] > 100
    assert v.proc.poll() is None  # the server survived ...

    async def still_serves() -> Dict[str, Any]:  # ... and serves its page and a new page's WebSocket
        async with aiohttp.ClientSession() as http:
            pg = Page(await _connect(http, v.url))
            await pg.ws.send_json({"cmd": "seek", "t": 10.0})
            st = await pg.until(lambda m: m["type"] == "state" and counters(m)["record"] == 1001)
            await pg.ws.close()
            return st
    assert counters(asyncio.run(still_serves()))["records"] == 5000
    assert rss[1] - rss[0] < 16 * 1024, f"memory grew from {rss[0]} to {rss[1]} KiB"
    print(f"fuzz: {tally} in {time.monotonic() - t0:.1f} s, RSS {rss[0]} -> {rss[1]} KiB")
