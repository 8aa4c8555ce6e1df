"""imuq view [PORT|FILE]: the attitude in a web page -- a 3D body moving with the quaternion, roll/pitch/yaw,
counters, the filter's flags, a Calibrate button -- live from a device, or a log file played back with a slider."""
from __future__ import annotations

import argparse
import os
import stat
import sys
from pathlib import Path

from ..errors import CliError
from ..session import Session
from ._common import add_link_args, resolve_port

DEFAULT_HTTP_PORT = 8750


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="3D attitude live in a web page (or a log file played back)",
                       description="Serves a local web page (data over a WebSocket) with a 3D body that moves with "
                                   "the device's quaternion, roll/pitch/yaw, rate and drop counters, the filter's "
                                   "flags and a Calibrate button; given a log file (imuq log, or any "
                                   "t,qw,qx,qy,qz CSV) it plays it back with a time slider.")
    add_link_args(p, file_help="an existing file is played back")
    p.add_argument("--http-port", type=int, default=DEFAULT_HTTP_PORT, metavar="N",
                   help=f"port of the web page (default {DEFAULT_HTTP_PORT}; 0: any free port)")
    p.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                   help="address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--open", action="store_true", help="open the page in the default web browser")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds (live)")
    p.add_argument("--reconnect", action="store_true", help="reopen the port when the link dies (live)")
    p.set_defaults(func=run, finish_args=_finish_args)


def _is_file_or_pipe(path: str) -> bool:
    """A regular file, or a FIFO / pipe (`<(zcat flight.csv.gz)`: read once, csvio), is played back."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISREG(mode) or stat.S_ISFIFO(mode)


def _finish_args(args: argparse.Namespace) -> None:
    args.file = None
    if args.port is not None and "://" not in args.port and _is_file_or_pipe(args.port):
        args.file = Path(args.port)
        return
    resolve_port(args)


def run(args: argparse.Namespace) -> int:
    if not 0 <= args.http_port <= 65535:
        raise CliError(f"--http-port must be 0..65535, got {args.http_port}")
    import asyncio
    import webbrowser

    from ..view.server import serve  # aiohttp only when serving
    from ..view.sources import LiveSource, Playback

    def announce(url: str) -> None:
        what = f"playing back {args.file}" if args.file else f"live from {args.port}"
        print(f"imuq view: {what}: open {url} (Ctrl-C stops)", flush=True)
        if args.open:
            webbrowser.open(url)

    if args.file is not None:
        playback = Playback(args.file, lambda _m: None)  # a bad file fails here, before serving

        def make(hub):  # type: ignore[no-untyped-def]
            playback.publish = hub.publish
            return playback
        asyncio.run(serve(make, args.bind, args.http_port, announce))
        return 0
    sess = Session(args.port, baud=args.baud, reconnect=args.reconnect)  # a bad port fails before serving
    try:
        error = asyncio.run(serve(lambda hub: LiveSource(sess, hub.publish, args.duration, args.timeout,
                                                         on_done=hub.end),
                                  args.bind, args.http_port, announce))
        n = sess.rx.stats.by_type.get("orientation", 0)
        print(f"imuq view: {n} orientation records from {sess.url}", file=sys.stderr)
    finally:
        sess.close()
    if error is not None:
        raise error
    return 0
