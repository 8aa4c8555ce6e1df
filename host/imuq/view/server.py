"""The web server of `imuq view` (aiohttp): the page and its static files (three.js vendored, no CDN), and one
WebSocket per page carrying JSON messages both ways (docs/VIEW.md)."""
from __future__ import annotations

import asyncio
import base64
import hashlib
import hmac
import ipaddress
import json
import math
import re
import secrets
import sys
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Set, Union

from aiohttp import WSMsgType, web

from ..errors import CliError
from .commands import MAX_MESSAGE_BYTES, BadCommand, parse
from .sources import LiveSource, Message, Playback

STATIC = Path(__file__).resolve().parent / "static"
CLIENT_BACKLOG = 200  # messages queued for a slow page before its state messages are skipped


class Hub:
    """Fan-out to the connected pages: every message to each page's queue (in order); the last hello and state go
    to a page that connects later. publish() may be called from any thread."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self.loop = loop
        self.queues: Set["asyncio.Queue[Optional[Message]]"] = set()
        self.senders: Set["asyncio.Future[None]"] = set()
        self.last: Dict[str, Message] = {}
        self.ended = asyncio.Event()

    def publish(self, msg: Message) -> None:
        self._call(self._publish, msg)

    def end(self) -> None:
        """The source has nothing more to say (from any thread; after its last publish, in order)."""
        self._call(self.ended.set)

    def _call(self, fn: Callable[..., None], *args: Any) -> None:
        try:
            self.loop.call_soon_threadsafe(fn, *args)
        except RuntimeError:  # the loop is closed (the server stopped, e.g. Ctrl-C): nobody is listening
            pass

    def _publish(self, msg: Message) -> None:
        if msg.get("type") in ("hello", "state"):
            self.last[msg["type"]] = msg
        for q in self.queues:
            if msg.get("type") == "state" and q.qsize() > CLIENT_BACKLOG:
                continue
            q.put_nowait(msg)

    async def finish(self, timeout_s: float = 5.0) -> None:
        """Ends every page's sender once what is queued is sent (the server is stopping)."""
        for q in self.queues:
            q.put_nowait(None)
        if self.senders:
            await asyncio.wait(self.senders, timeout=timeout_s)


Source = Union[LiveSource, Playback]
TOKEN_PLACEHOLDER = '<meta name="imuq-token" content="">'
SECURITY_HEADERS = {"Cache-Control": "no-store", "X-Frame-Options": "DENY", "X-Content-Type-Options": "nosniff",
                    "Referrer-Policy": "no-referrer"}


def content_security_policy(page: str) -> str:
    """The page's own files only, its inline import map by hash, never inside another page's frame."""
    hashes = " ".join(f"'sha256-{base64.b64encode(hashlib.sha256(m.encode()).digest()).decode()}'"
                      for m in re.findall(r"<script[^>]*>(.*?)</script>", page, re.S) if m.strip())
    return (f"default-src 'self'; script-src 'self' {hashes}; connect-src 'self'; frame-ancestors 'none'; "
            f"object-src 'none'; base-uri 'none'; form-action 'none'")


def _clean(v: Any) -> Any:
    """v with every non-finite float replaced by None (strict JSON)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def dumps(msg: Message) -> str:
    """Strict JSON (RFC 8259: no NaN or Infinity, which a browser's JSON.parse refuses): a value that is not
    finite becomes null (the messages say what is missing: frame.valid)."""
    try:
        return json.dumps(msg, allow_nan=False)
    except ValueError:
        return json.dumps(_clean(msg), allow_nan=False)


class Access:
    """Who may talk to the view: requests whose Host header names an address the server is bound to (so a DNS
    name an attacker rebinds to 127.0.0.1 is refused), WebSockets from the view's own origin only (browsers send
    Origin and apply no same-origin policy to WebSockets) that present the session's token (written into the page,
    which another origin cannot read). docs/VIEW.md has the threat model."""

    def __init__(self, bind: str) -> None:
        self.bind = bind
        self.token = secrets.token_urlsafe(24)
        self.port: Optional[int] = None  # set once the server listens
        self.addresses: Set[str] = set()  # the addresses it listens on (--bind localhost: 127.0.0.1, ...)

    def host_ok(self, host: Optional[str]) -> bool:
        if not host or self.port is None:
            return False
        name, sep, port = host.rpartition(":")
        if not sep or "]" in port:  # no port: browsers always send it for a port other than 80
            name, port = host, "80"
        if port != str(self.port):
            return False
        name = name.lower()
        if name.startswith("[") and name.endswith("]"):
            name = name[1:-1]
        if name == self.bind.lower() or name == "localhost":
            return True
        try:
            addr = ipaddress.ip_address(name)
        except ValueError:
            return False  # a DNS name other than the one given to --bind: DNS rebinding
        if any(addr == ipaddress.ip_address(a.split("%")[0]) for a in self.addresses):
            return True
        try:
            bound = ipaddress.ip_address(self.bind)
        except ValueError:
            return False
        if bound.is_unspecified:  # 0.0.0.0 / :: serve every address of the machine: any address literal
            return True
        return addr == bound or (bound.is_loopback and addr.is_loopback)

    def origin_ok(self, origin: Optional[str], host: Optional[str]) -> bool:
        """A browser's Origin must be this server as the page was loaded from it; none (not a browser) passes to
        the token check."""
        if origin is None:
            return True
        return host is not None and self.host_ok(host) and origin == f"http://{host}"

    def token_ok(self, token: Optional[str]) -> bool:
        return token is not None and hmac.compare_digest(token.encode("utf-8", "replace"), self.token.encode())


def make_app(hub: Hub, source: Source, access: Access) -> web.Application:
    page = (STATIC / "index.html").read_text(encoding="utf-8")
    if TOKEN_PLACEHOLDER not in page:
        raise RuntimeError("index.html has no token placeholder")
    mode = "live" if isinstance(source, LiveSource) else "file"
    headers = dict(SECURITY_HEADERS, **{"Content-Security-Policy": content_security_policy(page)})

    @web.middleware
    async def guard(request: web.Request, handler: Callable[[web.Request], Any]) -> web.StreamResponse:
        if not access.host_ok(request.headers.get("Host")):
            return web.Response(status=421, text="imuq view: this server does not serve that host name\n")
        resp = await handler(request)
        if not isinstance(resp, web.WebSocketResponse):
            for k, v in headers.items():
                resp.headers.setdefault(k, v)
        return resp

    async def index(_request: web.Request) -> web.Response:
        html = page.replace(TOKEN_PLACEHOLDER, f'<meta name="imuq-token" content="{access.token}">')
        return web.Response(text=html, content_type="text/html")

    async def websocket(request: web.Request) -> web.StreamResponse:
        if not access.origin_ok(request.headers.get("Origin"), request.headers.get("Host")):
            return web.Response(status=403, text="imuq view: WebSocket from another origin refused\n")
        if not access.token_ok(request.query.get("token")):
            return web.Response(status=403, text="imuq view: WebSocket without this session's token refused\n")
        ws = web.WebSocketResponse(heartbeat=20.0, max_msg_size=MAX_MESSAGE_BYTES)
        await ws.prepare(request)
        q: "asyncio.Queue[Optional[Message]]" = asyncio.Queue()
        for kind in ("hello", "state"):
            if kind in hub.last:
                q.put_nowait(hub.last[kind])
        hub.queues.add(q)

        unsent_errors = [0]  # errors queued for this page and not yet sent

        async def sender() -> None:
            while True:
                msg = await q.get()
                if msg is None or ws.closed:
                    break
                if msg.get("type") == "error":
                    unsent_errors[0] -= 1
                await ws.send_str(dumps(msg))
            await ws.close()

        task = asyncio.ensure_future(sender())
        hub.senders.add(task)
        task.add_done_callback(hub.senders.discard)
        try:
            async for m in ws:  # (aiohttp closes a socket that sends more than MAX_MESSAGE_BYTES: code 1009)
                try:
                    if m.type != WSMsgType.TEXT:
                        raise BadCommand("a command is a JSON text message, not binary")
                    source.command(parse(m.data, mode))
                except BadCommand as exc:
                    if unsent_errors[0] >= CLIENT_BACKLOG:  # a page sending faster than it reads its answers
                        await ws.close(code=1008, message=b"too many bad messages unread")
                        break
                    unsent_errors[0] += 1
                    q.put_nowait({"type": "error", "error": str(exc)})
        finally:
            hub.queues.discard(q)
            q.put_nowait(None)
            await task
        return ws

    app = web.Application(middlewares=[guard], client_max_size=MAX_MESSAGE_BYTES)
    app.router.add_get("/", index)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC)
    return app


async def serve(make_source: Callable[[Hub], Source], host: str, port: int, on_url: Callable[[str], None],
                tick_s: float = 1.0 / 30.0) -> Optional[CliError]:
    """Serves until the source ends (a live source: its duration or the link's death) or Ctrl-C; returns the
    source's error. make_source(hub) builds the source around the hub's publish (and end)."""
    hub = Hub(asyncio.get_running_loop())
    source = make_source(hub)
    if isinstance(source, Playback):  # (a live source says hello from its thread, once it has the device's)
        hub.publish(source.hello())
        source.seek(float(source.track.t[0]))
    access = Access(host)
    runner = web.AppRunner(make_app(hub, source, access), access_log=None, handle_signals=False)
    await runner.setup()
    site = web.TCPSite(runner, host, port)
    try:
        await site.start()
    except OSError as exc:
        await runner.cleanup()
        raise CliError(f"cannot serve on {host}:{port}: {exc.strerror or exc} (another --http-port?)") from None
    addr: Any = runner.addresses[0]
    access.port = int(addr[1])
    access.addresses = {str(a[0]) for a in runner.addresses}
    shown = f"[{addr[0]}]" if ":" in str(addr[0]) else addr[0]
    on_url(f"http://{shown}:{addr[1]}/")
    try:
        if isinstance(source, LiveSource):
            source.start()
            await hub.ended.wait()
        else:
            while True:
                source.tick()
                await asyncio.sleep(tick_s)
    finally:
        if isinstance(source, LiveSource):
            await asyncio.get_running_loop().run_in_executor(None, source.stop)
        await hub.finish()
        await runner.cleanup()
    return source.error if isinstance(source, LiveSource) else None


def print_url(prefix: str) -> Callable[[str], None]:
    def show(url: str) -> None:
        print(f"{prefix}{url}", flush=True)
        sys.stdout.flush()
    return show
