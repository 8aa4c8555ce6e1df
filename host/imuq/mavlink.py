"""MAVLink out (pymavlink, MAVLink 2, common dialect): HEARTBEAT once a second of device time, and ATTITUDE +
ATTITUDE_QUATERNION for every orientation, in the frames MAVLink defines (common.xml: "the attitude in the
aeronautical frame (right-handed, Z-down, Y-right, X-front, ZYX, intrinsic)"): earth NED, body FRD.

imuq's quaternions rotate body FLU (x forward, y left, z up: the sensor's axes) to earth ENU; enu_flu_to_ned_frd
converts. Angular rates are the mean body rate between consecutive orientations (from the quaternions: the
rotation vector of q_prev^-1 q / dt), in FRD; 0 for the first orientation after a start or a device reset.

Heading: ATTITUDE's yaw and ATTITUDE_QUATERNION's q carry the estimate's heading. A 9-axis estimate (a
magnetometer) has a real one, from magnetic north; with declination_deg (magnetic north east of true north) the
attitude is turned about the vertical by it, so the yaw a ground station shows is the true heading, MAVLink's
north. A 6-axis estimate's heading is relative to where the filter started (no declination makes it real)."""
from __future__ import annotations

import errno
import math
import socket
import sys
import time
from typing import Any, Optional, Sequence, Tuple

from .errors import CliError
from .telemetry import euler_deg

Quat = Tuple[float, float, float, float]
DEFAULT_OUT = "udpout:127.0.0.1:14550"  # where QGroundControl and MAVProxy listen by default
ROLES = ("vehicle", "imu")

_H = math.sqrt(0.5)


def enu_flu_to_ned_frd(q: Sequence[float]) -> Quat:
    """q_ned_frd = q(ENU->NED) * q * q(FRD->FLU), normalised, with w >= 0.

    ENU->NED swaps x and y and negates z: 180 deg about (1,1,0)/sqrt 2, the quaternion (0, h, h, 0), h = sqrt(1/2);
    FRD->FLU negates y and z: 180 deg about x, (0, 1, 0, 0). Multiplied out: h (w+z, x+y, x-y, w-z) up to sign."""
    w, x, y, z = (float(v) for v in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError(f"not a rotation quaternion: {tuple(q)}")
    r = (w + z, x + y, x - y, w - z)
    k = (_H if r[0] >= 0.0 else -_H) / n
    return (r[0] * k, r[1] * k, r[2] * k, r[3] * k)


def body_rate(q0: Sequence[float], q1: Sequence[float], dt_s: float) -> Tuple[float, float, float]:
    """Mean body rate (rad/s, in q's body axes) that turns q0 into q1 over dt_s: log(q0^-1 q1) * 2 / dt."""
    w0, x0, y0, z0 = q0
    w1, x1, y1, z1 = q1
    # d = conj(q0) * q1 (the rotation in body axes)
    dw = w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1
    dx = w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1
    dy = w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1
    dz = w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1
    if dw < 0.0:
        dw, dx, dy, dz = -dw, -dx, -dy, -dz
    s = math.sqrt(dx * dx + dy * dy + dz * dz)
    if s == 0.0 or dt_s <= 0.0:
        return (0.0, 0.0, 0.0)
    k = 2.0 * math.atan2(s, dw) / s / dt_s
    return (dx * k, dy * k, dz * k)


def _turn_about_up(c: Quat, q: Sequence[float]) -> Quat:
    """c q for c = (cw, 0, 0, cz): the orientation q turned about the earth's vertical."""
    cw, cz = c[0], c[3]
    w, x, y, z = (float(v) for v in q)
    return (cw * w - cz * z, cw * x - cz * y, cw * y + cz * x, cw * z + cz * w)


def compass_heading_deg(q_enu_flu: Sequence[float]) -> float:
    """The heading ATTITUDE's yaw gives for a body->ENU orientation: degrees clockwise from north in [0, 360)
    (the body's nose projected on the horizontal)."""
    w, x, y, z = _normalised(q_enu_flu)
    return math.degrees(math.atan2(1 - 2 * (y * y + z * z), 2 * (x * y + w * z))) % 360.0


def _normalised(q: Sequence[float]) -> Quat:
    w, x, y, z = (float(v) for v in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


class MavlinkOut:
    """One MAVLink output link. attitude(t_us, q) per orientation (body->ENU quaternion, device time in us);
    a HEARTBEAT before the first attitude and then once a second of device time; reset() after a device reset.

    role 'vehicle': MAV_TYPE_GENERIC / MAV_AUTOPILOT_GENERIC, component 1: a ground station shows it as a vehicle.
    role 'imu': MAV_TYPE_ONBOARD_CONTROLLER / MAV_AUTOPILOT_INVALID, component MAV_COMP_ID_IMU (200), as common.xml
    wants a component that is not a flight controller to say (ground stations then show no vehicle for it)."""

    def __init__(self, url: str, sysid: int = 1, compid: Optional[int] = None, role: str = "vehicle",
                 baud: int = 57600, connection: Any = None, reconnect: bool = False,
                 declination_deg: float = 0.0) -> None:
        from pymavlink.dialects.v20 import common as mav2

        if role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}, got {role!r}")
        self.m = mav2
        self.url = url
        if role == "vehicle":
            self.mav_type, self.autopilot = mav2.MAV_TYPE_GENERIC, mav2.MAV_AUTOPILOT_GENERIC
            compid = 1 if compid is None else compid
        else:
            self.mav_type, self.autopilot = mav2.MAV_TYPE_ONBOARD_CONTROLLER, mav2.MAV_AUTOPILOT_INVALID
            compid = mav2.MAV_COMP_ID_IMU if compid is None else compid
        self.baud = baud
        self.reconnect = reconnect
        if not (math.isfinite(declination_deg) and -180.0 <= declination_deg <= 180.0):
            raise ValueError(f"declination must be within -180..180 deg, got {declination_deg}")
        d = math.radians(declination_deg)
        # q_true = q_z(-D) q_mag: a nose at magnetic heading H is at true heading H + D (clockwise from north)
        self._decl = (math.cos(d / 2), 0.0, 0.0, -math.sin(d / 2)) if declination_deg else None
        self.conn = connection if connection is not None else open_link(url, baud)
        self.tcp = url.startswith("tcp:") and connection is None  # a peer that can go away
        self.down_since: Optional[float] = None  # the TCP peer went away (with reconnect: until it is back)
        self.dropped = 0                          # messages not sent while it was away
        self.reconnections = 0
        self._next_try = 0.0
        # MAVLink 2 framing whatever pymavlink's process-wide dialect (mavutil picks v1 unless $MAVLINK20); the
        # bytes go through _write, which notices a TCP peer that went away (pymavlink's own write prints a line per
        # message and carries on)
        self.mav = mav2.MAVLink(_Sink(self), srcSystem=sysid, srcComponent=compid)
        self.calibrating = False
        self.heartbeats = 0
        self.attitudes = 0
        self._next_heartbeat_us: Optional[int] = None
        self._prev: Optional[Tuple[int, Quat]] = None

    def reset(self) -> None:
        """The device restarted: its clock starts again and the next rate has no predecessor."""
        self._next_heartbeat_us = None
        self._prev = None

    def heartbeat(self) -> None:
        m = self.m
        self.mav.heartbeat_send(self.mav_type, self.autopilot, 0, 0,
                                m.MAV_STATE_CALIBRATING if self.calibrating else m.MAV_STATE_ACTIVE)
        self.heartbeats += 1

    def attitude(self, t_us: int, q_enu_flu: Sequence[float]) -> None:
        """ATTITUDE and ATTITUDE_QUATERNION of one orientation (time_boot_ms = t_us // 1000, modulo 2^32)."""
        if self._next_heartbeat_us is None or t_us >= self._next_heartbeat_us:
            self.heartbeat()
            self._next_heartbeat_us = t_us + 1_000_000
        if self._decl is not None:
            q_enu_flu = _turn_about_up(self._decl, q_enu_flu)
        q = enu_flu_to_ned_frd(q_enu_flu)
        rates = (0.0, 0.0, 0.0)
        if self._prev is not None and t_us > self._prev[0]:
            # the rate in FLU from the device's own quaternions, then FLU -> FRD: (x, -y, -z)
            p, qr, r = body_rate(self._prev[1], _normalised(q_enu_flu), (t_us - self._prev[0]) / 1e6)
            rates = (p, -qr, -r)
        self._prev = (t_us, _normalised(q_enu_flu))
        ms = (t_us // 1000) & 0xFFFFFFFF
        roll, pitch, yaw = (math.radians(a) for a in euler_deg(*q))  # Z-Y-X intrinsic, as ATTITUDE wants
        self.mav.attitude_send(ms, roll, pitch, yaw, *rates)
        self.mav.attitude_quaternion_send(ms, q[0], q[1], q[2], q[3], *rates, [1.0, 0.0, 0.0, 0.0])
        self.attitudes += 1

    def _write(self, buf: bytes) -> None:
        if not self.tcp:
            self.conn.write(buf)
            return
        if self.down_since is not None and not self._try_reconnect():
            self.dropped += 1
            return
        sock = self.conn.port
        try:
            if sock.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT) == b"":
                raise ConnectionResetError(errno.ECONNRESET, "closed by the ground station")
        except BlockingIOError:
            pass  # open, nothing to read: the usual case
        except OSError as exc:
            self._gone(exc)
            return
        try:
            sock.sendall(buf)
        except OSError as exc:
            self._gone(exc)

    def _gone(self, exc: OSError) -> None:
        reason = exc.strerror or str(exc) or type(exc).__name__
        self.dropped += 1
        if not self.reconnect:
            raise MavlinkPeerGone(f"MAVLink output {self.url}: the ground station closed the connection "
                                  f"({reason}); {self.attitudes} attitudes sent (--reconnect waits for it)")
        if self.down_since is None:
            self.down_since = time.monotonic()
            self._next_try = self.down_since + 1.0
            print(f"imuq: MAVLink output {self.url}: the ground station went away ({reason}); reconnecting",
                  file=sys.stderr, flush=True)
        try:
            self.conn.close()
        except OSError:
            pass

    def _try_reconnect(self) -> bool:
        now = time.monotonic()
        if now < self._next_try:
            return False
        self._next_try = now + 1.0
        try:
            self.conn = open_link(self.url, self.baud)
        except CliError:
            return False
        assert self.down_since is not None
        self.reconnections += 1
        print(f"imuq: MAVLink output {self.url}: back after {now - self.down_since:.1f} s "
              f"({self.dropped} messages not sent while away)", file=sys.stderr, flush=True)
        self.down_since = None
        self._next_heartbeat_us = None  # a HEARTBEAT first, as at the start
        return True

    def close(self) -> None:
        close = getattr(self.conn, "close", None)
        if close is not None:
            try:
                close()
            except OSError:
                pass


class MavlinkPeerGone(CliError):
    """The TCP ground station closed the connection (status 3, as a dead device link)."""

    def __init__(self, message: str) -> None:
        super().__init__(message, status=3)


class _Sink:
    """The file pymavlink's MAVLink object writes to: MavlinkOut._write."""

    def __init__(self, out: MavlinkOut) -> None:
        self.out = out

    def write(self, buf: bytes) -> None:
        self.out._write(bytes(buf))


def check_url(url: str) -> None:
    """udpout/udpin/udp/udpbcast/tcp/tcpin:HOST:PORT with PORT 1..65535 and a HOST that resolves (CliError, one
    line, before anything is sent); serial devices are left to pyserial."""
    kind, _, rest = url.partition(":")
    if kind not in ("udpout", "udpin", "udp", "udpbcast", "tcp", "tcpin"):
        return
    host, sep, port = rest.rpartition(":")
    if not sep or not host:
        raise CliError(f"MAVLink output {url!r}: give {kind}:HOST:PORT")
    if not (port.isascii() and port.isdigit() and 1 <= int(port) <= 65535):
        raise CliError(f"MAVLink output {url!r}: the port must be a number 1..65535, got {port!r}")
    try:
        socket.getaddrinfo(host, int(port), socket.AF_INET, 0)
    except (socket.gaierror, UnicodeError) as exc:
        raise CliError(f"MAVLink output {url!r}: host {host!r} does not resolve to an IPv4 address "
                       f"({getattr(exc, 'strerror', None) or exc})") from None


def open_link(url: str, baud: int = 57600) -> Any:
    """A pymavlink link (mavutil: udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT, a serial
    device with baud); CliError with one line when it cannot be opened."""
    from pymavlink import mavutil

    kinds = ("udpout:", "udpin:", "udp:", "udpbcast:", "tcp:", "tcpin:")
    if not url.startswith(kinds) and not url.startswith("/dev/") and not url.upper().startswith("COM"):
        raise CliError(f"MAVLink output {url!r}: use udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT, "
                       f"tcpin:HOST:PORT or a serial device (e.g. {DEFAULT_OUT})")
    check_url(url)
    try:
        return mavutil.mavlink_connection(url, baud=baud, autoreconnect=False, retries=0)
    except Exception as exc:  # pymavlink raises socket, serial and plain Exceptions alike: all one line here
        reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise CliError(f"cannot open MAVLink output {url}: {reason}") from None
