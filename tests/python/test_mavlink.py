"""MAVLink out: the ENU/FLU -> NED/FRD conversion and the body rates against scipy's Rotation, and `imuq mavlink` /
`imuq sbc --mavlink` end to end with pymavlink as the receiving ground station (a UDP socket on 127.0.0.1 parsed
by pymavlink's MAVLink 2 common dialect)."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Dict

import numpy as np
from hypothesis import given, strategies as st
from pymavlink.dialects.v20 import common as mav2
from scipy.spatial.transform import Rotation

from devemu import DeviceEmulator
from mavgcs import GroundStation, angle_between, check_attitudes, expected_ned, scipy_rot
from imuq import csvio, protocol as P
from imuq.mavlink import body_rate, enu_flu_to_ned_frd

ROOT = Path(__file__).resolve().parents[2]
quats = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(lambda q: sum(v * v for v in q) > 1e-3)


@given(quats)
def test_enu_flu_to_ned_frd_is_the_frame_change_scipy_computes(q) -> None:
    got = enu_flu_to_ned_frd(q)
    assert got[0] >= 0.0 and math.isclose(sum(v * v for v in got), 1.0, rel_tol=1e-12)
    assert angle_between(scipy_rot(got), expected_ned(q)) < 1e-12


def test_enu_identity_is_heading_east_in_ned() -> None:
    # the body's x (forward) along east: NED yaw +90 deg, level
    yaw, pitch, roll = scipy_rot(enu_flu_to_ned_frd((1.0, 0.0, 0.0, 0.0))).as_euler("ZYX", degrees=True)
    assert (round(yaw, 9), round(pitch, 9), round(roll, 9)) == (90.0, 0.0, 0.0)


@given(quats, st.tuples(*[st.floats(-20.0, 20.0)] * 3), st.floats(1e-4, 0.1))
def test_body_rate_recovers_a_constant_rate(q, omega, dt) -> None:
    r0 = scipy_rot(np.array(q) / np.linalg.norm(q))
    r1 = r0 * Rotation.from_rotvec(np.array(omega) * dt)  # body-axes rotation: q1 = q0 * exp(omega dt)
    x, y, z, w = r1.as_quat()
    q0 = np.roll(r0.as_quat(), 1)
    got = body_rate(q0, (w, x, y, z), dt)
    if np.linalg.norm(omega) * dt < math.pi - 1e-6:
        assert np.allclose(got, omega, rtol=1e-7, atol=1e-7 / dt)


def imuq(*args: str, env: Dict[str, str] = None, timeout: float = 60.0) -> subprocess.CompletedProcess:
    e = dict(os.environ, PYTHONPATH=str(ROOT / "host"), **(env or {}))
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True, timeout=timeout,
                          env=e)


def test_sbc_mavlink_sends_the_filters_attitude_in_ned(tmp_path: Path) -> None:
    gcs = GroundStation()
    out = tmp_path / "out.csv"
    try:
        r = imuq("sbc", "--simulate", "--profile", "drone", "--duration", "3", "-o", str(out), "--mavlink", gcs.url,
                 "--mavlink-rate", "50")
    finally:
        gcs.close()
    assert r.returncode == 0, r.stderr
    log = csvio.read_quat_csv(out)
    assert len(log) == 1501  # 500 Hz for 3 s
    by_ms = {int(round(t * 1e6)) // 1000: (t, q) for t, q in zip(log.t, log.q)}
    n = check_attitudes(gcs, by_ms)
    assert n == 151 and f"{n} attitudes -> {gcs.url}" in r.stdout  # every 10th of 1501 samples
    # a HEARTBEAT before the first attitude, then before the first attitude a second (of simulated device time) on
    want, due = [], None
    for m in gcs.msgs:
        if m.get_type() == "ATTITUDE" and (due is None or by_ms[m.time_boot_ms][0] >= due):
            want.append(m.time_boot_ms)
            due = by_ms[m.time_boot_ms][0] + 1.0
    got = [gcs.msgs[i + 1].time_boot_ms for i, m in enumerate(gcs.msgs) if m.get_type() == "HEARTBEAT"]
    assert got == want and len(got) == 3
    # the drone profile turns on every axis: the test saw roll, pitch and yaw well away from 0
    eul = np.array([(a.roll, a.pitch, a.yaw) for a in gcs.of("ATTITUDE")])
    assert (np.abs(eul).max(axis=0) > math.radians(20)).all()


def test_mavlink_command_forwards_every_orientation_of_the_device() -> None:
    gcs = GroundStation()
    with DeviceEmulator(rate_hz=200, mask=P.SEL_ORIENTATION | P.SEL_STATUS, transport="tcp",
                        hold_until_host=True) as emu:
        try:
            r = imuq("mavlink", emu.path, "--out", gcs.url, "--duration", "2")
        finally:
            gcs.close()
        sent = list(emu.orientations)
    assert r.returncode == 0, r.stderr
    by_ms = {o.t_us // 1000: (o.t_us / 1e6, np.array(o.quat)) for o in sent}
    n = check_attitudes(gcs, by_ms)
    # every orientation the tool received became one ATTITUDE + ATTITUDE_QUATERNION (at the device's output rate)
    m = __import__("re").search(r"(\d+) orientation records", r.stderr)
    assert m and n == int(m.group(1)) and n >= 100 and f"sent {n} ATTITUDE" in r.stderr
    # the emulator turns at +0.5 rad/s about ENU up: yawspeed -0.5 rad/s in FRD (z down), up to the Q16 steps of
    # its quaternions (1/65536 over 5 ms: 0.006 rad/s)
    speeds = np.array([a.yawspeed for a in gcs.of("ATTITUDE")[1:]])
    assert np.allclose(speeds, -0.5, atol=0.015) and abs(speeds.mean() + 0.5) < 1e-3


def test_mavlink_imu_role_and_bad_output(tmp_path: Path) -> None:
    r = imuq("mavlink", "loop://", "--out", "nowhere:1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "use udpout:HOST:PORT" in r.stderr
    r = imuq("mavlink", "loop://", "--out", "tcp:127.0.0.1:1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "cannot open MAVLink output" in r.stderr
    gcs = GroundStation()
    try:
        r = imuq("sbc", "--simulate", "--duration", "1", "--mavlink", gcs.url, "--role", "imu", "--sysid", "7")
    finally:
        gcs.close()
    assert r.returncode == 0, r.stderr
    hb = gcs.of("HEARTBEAT")
    assert hb and all(h.autopilot == mav2.MAV_AUTOPILOT_INVALID and h.type == mav2.MAV_TYPE_ONBOARD_CONTROLLER
                      for h in hb)
    assert {(m.get_srcSystem(), m.get_srcComponent()) for m in gcs.msgs} == {(7, mav2.MAV_COMP_ID_IMU)}
    r = imuq("sbc", "--simulate", "--duration", "1", "--mavlink", gcs.url, "--no-filter")
    assert r.returncode == 2 and "--mavlink sends orientations" in r.stderr


@given(st.floats(0.0, 359.99), st.floats(-40.0, 40.0), st.floats(-30.0, 30.0))
def test_attitude_yaw_is_the_heading_of_a_nine_axis_estimate(heading: float, tilt: float, decl: float) -> None:
    """Issue 20: the yaw a ground station shows is the estimate's compass heading (from north, clockwise), plus the
    declination when one is given (magnetic -> true north); pitch and roll are not changed by it."""
    from imuq.mavlink import MavlinkOut, compass_heading_deg

    class Sink:
        def __init__(self) -> None:
            self.parser, self.msgs = mav2.MAVLink(None), []

        def write(self, buf: bytes) -> None:
            self.msgs += [m for m in self.parser.parse_buffer(buf) or []]

    yaw_enu = math.radians(90.0 - heading)
    q = Rotation.from_euler("ZX", [yaw_enu, math.radians(tilt)])  # the nose at the heading, rolled
    x, y, z, w = q.as_quat()
    assert abs((compass_heading_deg((w, x, y, z)) - heading + 180) % 360 - 180) < 1e-9
    sent = {}
    for d in (0.0, decl):
        sink = Sink()
        out = MavlinkOut("udpout:127.0.0.1:9", connection=sink, declination_deg=d)
        out.attitude(0, (w, x, y, z))
        att = [m for m in sink.msgs if m.get_type() == "ATTITUDE"][0]
        got = math.degrees(att.yaw) % 360.0
        assert abs((got - (heading + d) + 180) % 360 - 180) < 1e-4, (got, heading, d)
        sent[d] = (att.roll, att.pitch)
    assert np.allclose(sent[0.0], sent[decl], atol=1e-6)
