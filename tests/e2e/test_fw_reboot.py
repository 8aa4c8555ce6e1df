"""A reboot in flight (issue 18, item 3): the QEMU firmware flying the drone profile is reset in the middle of the
flight, by the host's RESET command (both boards) or by the watchdog after its main loop hangs (qemu-m3, the
imuq-hang image), and the body keeps moving across the reset.

The simulated MPU-6050 is not part of the microcontroller: it lives in .noinit RAM, which neither Reset_Handler nor
a system reset clears (firmware/boards/common/qemu_sim.c), so its motion and its clock run on; the warm boot says on
QEMU's semihosting console (stderr) at which model millisecond it came up, and the sample the rebooted firmware
stamps t_us is the one of model time that + t_us. The boot calibration after the reset averages a moving gyro and
is refused (`cal end ... result -3 bias unchanged: moved`); the firmware runs on with the fresh filter's zero bias,
the host keeps receiving on the same link, and the attitude converges anyway.

Error after the reset, defined here: the inclination (tilt) error of the ORIENTATION frames against the profile's
truth (imuq.fwprofile) at the same model time; the time after the reset is the rebooted device's clock (it starts
at the warm boot, a few microseconds of emulated time after the reset); "error within T" is the largest error from
T after the reset to the end of the recording, which runs AFTER_S after the reset. The issue's figures are asserted: < 2 deg within
10 s, < 1 deg within 30 s. The same image flown without a reset gives the error at the same flight times: what
the filter makes of the profile's motion itself, when it had its boot calibration at rest.
"""
from __future__ import annotations

import re
import socket
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np
import pytest

import fwcheck
import fwqemu
from conftest import image
from imuq import eval as ev
from imuq import fwprofile
from imuq import protocol as P
from imuq import rotation as rot

PROFILE = "drone"  # the image `imuq` of each QEMU board flies it (make demo)
# When the host sends RESET, in device time: 2 cycles of the 7.44 s drone profile + 1.3 s, so the boot calibration
# after the reset (150 ms .. 1150 ms after it) lies in the flips and rolls, not in the profile's rests.
RESET_AT_US = 2 * 7_440_000 + 1_300_000
AFTER_S = 47      # recorded after the reset (at least 45 s)
MARKS_S = (1, 2, 5, 10, 20, 30)
LIMITS_DEG = {10: 2.0, 30: 1.0}  # the figures: max inclination error from T s after the reset on
WALL_TIMEOUT_S = 600.0
REFUSED = -3  # IMUQ_AHRS_CAL_MOVED (lib/include/imuq/ahrs.h)


@dataclass
class Flight:
    msgs: List[P.Message]
    stats: P.DecoderStats
    stderr: str


def _fly(board: str, name: str, reset_at_us: Optional[int], reboot: bool, until_us: int) -> Flight:
    """Boots the image `name`, sends RESET once the device clock reaches reset_at_us (None: never), and records
    until a frame stamped until_us: after the device's reboot (a second boot HELLO) when reboot, else from power-on.
    Until a reboot the device sends no RAW frames (SET_FRAMES: less to emulate and to parse; the filter and the model
    do not depend on it); the rebooted device streams its defaults, RAW at 1 kHz among them."""
    s = fwqemu.start(image(board, name), board)
    msgs: List[P.Message] = []
    frames_set = reset_sent = False
    boots = 0
    try:
        end = time.monotonic() + WALL_TIMEOUT_S
        while True:
            assert time.monotonic() < end, "the flight did not finish in time"
            s.sock.settimeout(1.0)
            try:
                data = s.sock.recv(1 << 16)
            except socket.timeout:
                continue
            assert data, "the link closed"
            new = [P.parse_frame(f) for f in s.decoder.feed(data)]
            msgs += new
            boots += sum(1 for m in new if isinstance(m, P.Hello) and m.reason == P.HELLO_BOOT)
            if not frames_set and boots:
                s.send(P.FrameType.SET_FRAMES, P.SetFrames(P.SEL_ORIENTATION | P.SEL_STATUS | P.SEL_TEXT).pack())
                frames_set = True
            last = next((m for m in reversed(new) if isinstance(m, (P.RawSample, P.Orientation))), None)
            if last is None:
                continue
            if reset_at_us is not None and not reset_sent and last.t_us >= reset_at_us:
                s.send(P.FrameType.RESET)
                reset_sent = True
            if boots == (2 if reboot else 1) and last.t_us >= until_us:
                break
    finally:
        s.sock.close()
        err = fwqemu.stop(s.proc)
    return Flight(msgs, s.decoder.stats, err)


def _inclination_deg(ori: List[P.Orientation], model_t0_us: int) -> Tuple[np.ndarray, np.ndarray]:
    """(model time in us, inclination error in degrees) of orientation frames stamped from model time model_t0_us."""
    t = np.array([o.t_us for o in ori], dtype=np.int64) + model_t0_us
    q = np.array([[o.w, o.x, o.y, o.z] for o in ori], dtype=np.float64) / 65536.0
    truth = fwprofile.truth(fwprofile.load(PROFILE), t)
    return t, np.degrees(ev.inclination_error(q, truth))


def _at_and_after(t: np.ndarray, e: np.ndarray, t_us: int) -> Tuple[float, float]:
    """The error of the first frame at or after t_us, and the largest error from there to the end."""
    i = int(np.searchsorted(t, t_us))
    assert i < len(t), f"no orientation frame at or after {t_us} us"
    return float(e[i]), float(np.max(e[i:]))


# (board, how the reset comes): the host's RESET command on both boards; on qemu-m3 also its watchdog, after the
# imuq-hang image's main loop stops in a bus transfer at model ms HANG_AT_MS
HANG_AT_MS = 14_680  # mk/firmware.mk: imuq-hang
WATCHDOG_MS = 3_000  # HAL_WATCHDOG_MS (firmware/hal.h)
CASES = [("qemu-m3", "command"), ("qemu-m0", "command"), ("qemu-m3", "watchdog")]


UNTIL_US = AFTER_S * 1_000_000 + 500_000  # the rebooted device's clock at the end of a recording
RESET_LATEST_US = RESET_AT_US + 200_000  # every reset here comes before (asserted): one flight without it per board
_PLAIN: Dict[str, Flight] = {}


@pytest.fixture(scope="module", params=CASES, ids=[f"{b}-{h}" for b, h in CASES])
def flights(request) -> Tuple[str, str, Flight, int, Flight]:
    board, how = request.param
    if how == "command":
        flown = _fly(board, "imuq", RESET_AT_US, True, UNTIL_US)
    else:
        flown = _fly(board, "imuq-hang", None, True, UNTIL_US)
    found = re.findall(r"qemu-sim: reset; model ms (\d+)", flown.stderr)
    assert len(found) == 1, f"the warm boot's report is missing: {flown.stderr!r}"
    reset_ms = int(found[0])
    assert reset_ms * 1000 <= RESET_LATEST_US, reset_ms
    # the same flight without the reset, past the same model time
    if board not in _PLAIN:
        _PLAIN[board] = _fly(board, "imuq", None, False, RESET_LATEST_US + UNTIL_US)
    return board, how, flown, reset_ms, _PLAIN[board]


def _after_reset(f: Flight) -> Tuple[List[P.Message], List[P.Message]]:
    boots = [i for i, m in enumerate(f.msgs) if isinstance(m, P.Hello) and m.reason == P.HELLO_BOOT]
    assert len(boots) == 2, f"expected the power-on and one reboot HELLO, got {len(boots)}"
    return f.msgs[:boots[1]], f.msgs[boots[1]:]


def test_reboot_keeps_the_link_and_the_flight(flights) -> None:
    board, how, flown, reset_ms, _ = flights
    assert flown.stats.errors == 0, flown.stats
    before, after = _after_reset(flown)
    acks = [m for m in before if isinstance(m, P.Ack) and m.cmd_type == P.FrameType.RESET]
    last_before = [m.t_us for m in before if isinstance(m, P.Orientation)][-1]
    if how == "command":
        assert len(acks) == 1 and acks[0].result == P.ACK_OK
        # the reset came within a few ms of the command; the model ran on from there (it did not start again at 0)
        assert RESET_AT_US <= last_before < RESET_AT_US + 50_000
        assert last_before // 1000 <= reset_ms <= last_before // 1000 + 15, (last_before, reset_ms)
    else:
        # the loop stopped at the hang; the watchdog, no longer kicked, reset the chip HAL_WATCHDOG_MS of its own
        # clock later, and the model had flown on meanwhile. In model time (SysTick ticks) that is half as long under
        # QEMU's -icount with the core asleep in WFI (measured; docs/FIRMWARE.md): either is accepted here
        assert not acks
        hung = re.findall(r"qemu-sim: bus hangs; model ms (\d+)", flown.stderr)
        assert [int(h) for h in hung] == [HANG_AT_MS], flown.stderr
        assert HANG_AT_MS - 20 <= last_before // 1000 <= HANG_AT_MS
        assert HANG_AT_MS + WATCHDOG_MS // 2 - 20 <= reset_ms <= HANG_AT_MS + WATCHDOG_MS + 20, reset_ms
    hello = after[0]
    assert isinstance(hello, P.Hello) and hello.seq == 0 and hello.board == board
    # the rebooted device streams on the same link: continuous sequence numbers and samples from its own zero
    seq = [m.seq for m in after]
    assert all((b - a) % 65536 == 1 for a, b in zip(seq, seq[1:])), "sequence gap after the reboot"
    raw_t = np.array([m.t_us for m in after if isinstance(m, P.RawSample)], dtype=np.int64)
    assert raw_t[0] < 200_000 and np.all(np.diff(raw_t) == 1000)
    assert raw_t[-1] >= AFTER_S * 1_000_000
    # the sample the rebooted firmware stamps t is the model's sample reset_ms + t: its accelerometer agrees with
    # gravity in the truth's body frame at that model time (within the +-16 g range's 2048 LSB/g and the noise)
    prof = fwprofile.load(PROFILE)
    raws = [m for m in after if isinstance(m, P.RawSample)][::97]
    truth = fwprofile.truth(prof, np.array([r.t_us for r in raws], dtype=np.int64) + reset_ms * 1000)
    g_body = rot.rotate_inv(truth, np.array([0.0, 0.0, 1.0]))
    acc = np.array([[r.ax, r.ay, r.az] for r in raws], dtype=np.float64) / 2048.0
    assert np.max(np.abs(acc - g_body)) < 0.02, np.max(np.abs(acc - g_body))
    st = [m for m in after if isinstance(m, P.Status)]
    assert st and all(x.sensor == P.SENSOR_OK and x.dropped_frames == 0 and x.i2c_errors == 0 for x in st)


def test_boot_calibration_in_motion_is_refused(flights) -> None:
    _, _, flown, _, plain = flights
    before, after = _after_reset(flown)

    def cal_ends(msgs: List[P.Message]) -> List[str]:
        return [m.text for m in msgs if isinstance(m, P.Text) and m.text.startswith("cal end")]
    # power-on at rest: the bias is set; the reboot in motion: refused, said so, the filter runs on without it
    assert [re.match(r"cal end \d+ result (-?\d+)", t).group(1) for t in cal_ends(before)] == ["1000"]  # type: ignore[union-attr]
    ends = cal_ends(after)
    assert len(ends) == 1 and re.fullmatch(rf"cal end \d+ result {REFUSED} bias unchanged: moved", ends[0]), ends
    assert [re.match(r"cal end \d+ result (-?\d+)", t).group(1) for t in cal_ends(plain.msgs)] == ["1000"]  # type: ignore[union-attr]
    # and the rebooted firmware's quaternions are what the host library makes of its samples, bit for bit
    hello = after[0]
    assert isinstance(hello, P.Hello)
    raws = [m for m in after if isinstance(m, P.RawSample)]
    raw = np.array([[r.ax, r.ay, r.az, r.gx, r.gy, r.gz] for r in raws], dtype=np.int16)
    rep = fwcheck.replay([r.t_us for r in raws], raw, hello.gyro_range, hello.accel_range, hello.sample_rate_hz,
                         [m.text for m in after if isinstance(m, P.Text)])
    assert rep.results == rep.fw_results == [REFUSED]
    ori = [m for m in after if isinstance(m, P.Orientation)]
    idx = np.array([rep.t_index[o.t_us] for o in ori])
    fw_q = np.array([[o.w, o.x, o.y, o.z] for o in ori], dtype=np.int64)
    assert np.array_equal(fw_q, rep.q[idx].astype(np.int64))


def test_attitude_converges_after_the_reset(flights) -> None:
    board, how, flown, reset_ms, plain = flights
    _, after = _after_reset(flown)
    t0 = reset_ms * 1000
    t, e = _inclination_deg([m for m in after if isinstance(m, P.Orientation)], t0)
    assert t[-1] - t0 >= 45_000_000, "the recording must run at least 45 s after the reset"
    tp, ep = _inclination_deg([m for m in plain.msgs if isinstance(m, P.Orientation)], 0)
    assert tp[-1] >= t[-1] - 20_000
    rows: Dict[int, Tuple[float, float, float, float]] = {}
    for s in MARKS_S:
        rows[s] = _at_and_after(t, e, t0 + s * 1_000_000) + _at_and_after(tp, ep, t0 + s * 1_000_000)
    print(f"\n{board}, reset by {how}: at model time {reset_ms / 1000:.3f} s, recorded to {(t[-1] - t0) / 1e6:.1f} s after it;"
          f" inclination error (deg) of the rebooted firmware and of the same flight without a reset")
    print("| after reset | reboot: at | reboot: max from then on | no reset: at | no reset: max from then on |")
    print("|---|---|---|---|---|")
    for s, (a, m, pa, pm) in rows.items():
        print(f"| {s} s | {a:.3f} | {m:.3f} | {pa:.3f} | {pm:.3f} |")
    def bias_mdps(msgs: List[P.Message]) -> str:
        st = [m for m in msgs if isinstance(m, P.Status)][-1]
        b = np.degrees(np.array([st.bias_x, st.bias_y, st.bias_z]) / 65536.0) * 1000.0
        return f"({b[0]:.0f}, {b[1]:.0f}, {b[2]:.0f})"
    print(f"gyro bias (mdps) at the end: reboot {bias_mdps(after)}, no reset {bias_mdps(plain.msgs)}, "
          f"simulated {tuple(fwprofile.load(PROFILE).gyro_bias_mdps)}")
    for s, limit in LIMITS_DEG.items():
        assert rows[s][1] < limit, f"{board}: inclination error {rows[s][1]:.3f} deg from {s} s after the reset on"
