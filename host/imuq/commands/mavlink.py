"""imuq mavlink [PORT] --out URL: the device's attitude as MAVLink (HEARTBEAT, ATTITUDE, ATTITUDE_QUATERNION) for a
ground station (QGroundControl, MAVProxy, Mission Planner)."""
from __future__ import annotations

import argparse
import sys
import time

from .. import protocol as P
from ..mavlink import DEFAULT_OUT, ROLES, MavlinkOut
from ..session import LinkLost, Reconnected, Session
from ..telemetry import Unwrapper
from ._common import add_link_args, number, summary_line


def _id(text: str) -> int:
    try:
        v = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a MAVLink id is a number 1..255, got {text!r}") from None
    if not 1 <= v <= 255:
        raise argparse.ArgumentTypeError(f"a MAVLink id is 1..255, got {text!r}")
    return v


def add_mavlink_args(p: argparse.ArgumentParser, out_flag: str) -> None:
    """--sysid, --compid, --role, --mavlink-baud (shared with `imuq sbc --mavlink`)."""
    p.add_argument("--sysid", type=_id, default=1, help="MAVLink system id (default 1)")
    p.add_argument("--compid", type=_id, default=None,
                   help="MAVLink component id (default 1 as a vehicle, 200 = MAV_COMP_ID_IMU with --role imu)")
    p.add_argument("--role", choices=ROLES, default="vehicle",
                   help="vehicle (default): a ground station shows it as a vehicle; imu: a component beside an "
                        "autopilot (MAV_AUTOPILOT_INVALID)")
    p.add_argument("--mavlink-baud", type=int, default=57600, metavar="BAUD",
                   help=f"baud rate when {out_flag} is a serial device (default 57600)")
    p.add_argument("--declination", type=number("--declination", lo=-180.0, hi=180.0), default=0.0, metavar="DEG",
                   help="magnetic north east of true north: a 9-axis estimate's heading (from magnetic north) is "
                        "sent as the true heading (default 0)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mavlink", help="send the attitude to a ground station as MAVLink (NED/FRD)",
                       description="Reads the device and sends HEARTBEAT (1 Hz of device time), ATTITUDE and "
                                   "ATTITUDE_QUATERNION (with body rates) for every orientation, converted to the "
                                   "MAVLink frames (earth NED, body FRD), MAVLink 2, with pymavlink.")
    add_link_args(p)
    p.add_argument("--out", default=DEFAULT_OUT, metavar="URL",
                   help=f"udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or a serial device "
                        f"(default {DEFAULT_OUT}: where QGroundControl listens)")
    add_mavlink_args(p, "--out")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds")
    p.add_argument("--reconnect", action="store_true",
                   help="reopen the port when the link dies, and a tcp: output when the ground station goes away "
                        "(without it, either ends the command: one line, status 3)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    t0 = time.monotonic()
    out = MavlinkOut(args.out, sysid=args.sysid, compid=args.compid, role=args.role, baud=args.mavlink_baud,
                     reconnect=args.reconnect, declination_deg=args.declination)
    try:
        with Session(args.port, baud=args.baud, reconnect=args.reconnect) as sess:
            unwrap = Unwrapper()
            print(f"imuq mavlink: {sess.url} -> {args.out} (system {args.sysid}, {args.role})", file=sys.stderr)
            try:
                sess.wait_hello(timeout=min(1.0, args.timeout))
                for ev in sess.events(args.duration, idle_timeout=args.timeout):
                    if isinstance(ev, P.Orientation):
                        out.attitude(unwrap(ev.t_us), ev.quat)
                    elif isinstance(ev, P.Status):
                        out.calibrating = bool(ev.state & P.STATE_CALIBRATING)
                    elif isinstance(ev, P.DeviceReset):
                        unwrap.reset()
                        out.reset()
                        print(f"imuq mavlink: device reset: {ev.hello.describe()}", file=sys.stderr)
                    elif isinstance(ev, LinkLost):
                        print(f"imuq mavlink: {ev.message}; reconnecting", file=sys.stderr)
                    elif isinstance(ev, Reconnected):
                        print(f"imuq mavlink: link back after {ev.down_s:.1f} s", file=sys.stderr)
            except KeyboardInterrupt:
                pass
            n_ori = sess.rx.stats.by_type.get("orientation", 0)
            print(f"imuq mavlink: {summary_line(sess.rx, n_ori, time.monotonic() - t0, sess.reconnects)}; sent "
                  f"{out.attitudes} ATTITUDE + ATTITUDE_QUATERNION and {out.heartbeats} HEARTBEAT"
                  + (f"; {out.dropped} messages not sent while the ground station was away" if out.dropped else ""),
                  file=sys.stderr)
    finally:
        out.close()
    return 0
