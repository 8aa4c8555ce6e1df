"""`imuq replay` of an `imuq log --raw` file (the device replay; bit-exactness itself is checked against the QEMU
firmware in tests/e2e/test_fw_hosttools.py): parsing, boots, notes on what keeps it from being exact."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from imuq import csvio, replay
from imuq._native import fwreplay

HELLO = ("board=dev fw=0.1.0 protocol=1 sensor=0x68 gyro=+-2000dps accel=+-16g sample=1000Hz output=100Hz "
         "arith=q16 frames=0x000f")
HEADER = "t,gx,gy,gz,ax,ay,az,t_us,raw_ax,raw_ay,raw_az,raw_gx,raw_gy,raw_gz"


def _row(t_us: int, raw: tuple) -> str:
    return f"{t_us / 1e6:.6f},0,0,0,0,0,9.80665,{t_us}," + ",".join(str(v) for v in raw)


def _write(path: Path, hello: str, t0: int, n: int, reset_at: int = -1) -> np.ndarray:
    raw = np.array([(10 + k % 3, -5, 2048, 3, -2 + k % 2, 1) for k in range(n)], dtype=np.int16)
    lines = ["# imuq flight log, protocol 1, source x", f"# hello: {hello}", HEADER,
             f"# device: cal start {t0} samples 20"]
    for k in range(n):
        if k == reset_at:
            lines.append(f"# device reset: hello: {HELLO} reason=boot")
        lines.append(_row(t0 + 1000 * (k if k < reset_at or reset_at < 0 else k - reset_at), tuple(raw[k])))
        if k == 19:
            lines.append(f"# device: cal end {t0 + 19000} result 20 bias set")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return raw


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True)


def test_boot_log_replays_as_the_firmware_calls_it(tmp_path: Path) -> None:
    src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
    raw = _write(src, HELLO + " reason=boot", 2000, 40)
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode == 0 and "bit for bit" in p.stdout and "note" not in p.stderr, (p.stdout, p.stderr)
    est = csvio.read_quat_csv(dst)
    dt = np.full(40, 1000, np.uint32)
    q, _, res = fwreplay.replay_q16(raw, dt, 3, 3, [(0, 19)])  # the calibration window: samples 0..19
    assert res == [20]
    q_nocal, _, _ = fwreplay.replay_q16(raw, dt, 3, 3, [])
    assert not np.array_equal(q, q_nocal)  # the window matters: the replay must have taken it from the log
    assert np.array_equal(np.rint(est.q * 65536).astype(np.int64), q.astype(np.int64))
    assert np.allclose(est.t, 0.002 + np.arange(40) * 1e-3)


def test_a_log_that_missed_the_boot_says_so_and_resets_start_boots(tmp_path: Path) -> None:
    src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
    _write(src, HELLO + " reason=query", 50_000, 30, reset_at=25)
    segs = replay.read_raw_log(src)
    assert [len(s.t_us) for s in segs] == [25, 5] and segs[1].from_boot
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode == 0, p.stderr
    assert "2 boot(s)" in p.stdout and "not at the device's boot" in p.stderr and "bit for bit" not in p.stdout


def test_f32_and_gyro_modes_use_the_si_columns(tmp_path: Path) -> None:
    src = tmp_path / "flight.raw.csv"
    _write(src, HELLO + " reason=boot", 2000, 10)
    for args in (("--arith", "f32"), ("--mode", "gyro")):
        dst = tmp_path / f"est{args[1]}.csv"
        p = _cli("replay", str(src), "-o", str(dst), *args)
        assert p.returncode == 0, p.stderr
        assert len(csvio.read_quat_csv(dst)) == 10


def test_malformed_raw_log_row_names_its_line(tmp_path: Path) -> None:
    src = tmp_path / "flight.raw.csv"
    _write(src, HELLO, 2000, 5)
    text = src.read_text().replace(",2048,", ",20x8,", 1)
    src.write_text(text)
    p = _cli("replay", str(src), "-o", str(tmp_path / "o.csv"))
    assert p.returncode == 2 and ":5:" in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert not (tmp_path / "o.csv").exists()


def test_frames_lost_on_the_link_are_noted_but_a_longer_interval_is_not(tmp_path: Path) -> None:
    src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
    _write(src, HELLO + " reason=boot", 2000, 30)
    lines = src.read_text().splitlines()
    # a sample the device skipped (its dt doubles: the device integrates over it too): still exact
    lines = [ln for ln in lines if not ln.startswith("0.012000,")]
    src.write_text("\n".join(lines) + "\n")
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode == 0 and "bit for bit" in p.stdout and "note" not in p.stderr, (p.stdout, p.stderr)
    # frames the receiver counted as lost: noted
    lines.insert(10, "# lost 2 frames (expected seq 20, got 22)")
    src.write_text("\n".join(lines) + "\n")
    p = _cli("replay", str(src), "-o", str(dst), "--force")
    assert p.returncode == 0 and "2 frames lost on the link" in p.stderr and "bit for bit" not in p.stdout


# ---- protocol 3: a raw log of a device with a magnetometer ---------------------------------------------------
HELLO9 = (HELLO.replace("protocol=1", "protocol=3") + " reason=boot mag=qmc5883l mag_id=0xff mag_rate=100Hz "
          "mag_scale=1/30 magcal=0,0,0,65536,0,0,0,65536,0,0,0,65536")
HEADER9 = HEADER + ",raw_mx,raw_my,raw_mz,mag_flags"


def _write9(path: Path, n: int, bad_row: int = -1, bad: str = "") -> np.ndarray:
    raw = np.array([(10 + k % 3, -5, 2048, 3, -2 + k % 2, 1) for k in range(n)], dtype=np.int16)
    lines = ["# imuq flight log, protocol 3, source x", f"# hello: {HELLO9}", HEADER9]
    for k in range(n):
        mag = "650,-40,-1300,1" if k % 10 == 3 else "0,0,0,0"
        lines.append(_row(2000 + 1000 * k, tuple(raw[k])) + "," + (bad if k == bad_row else mag))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return raw


def test_nine_axis_log_replays_through_the_heading_filter(tmp_path: Path) -> None:
    """The magnetometer columns go to the device's 9-axis filter (fwreplay.DeviceFilter9: a reading where the
    flags say the device gave it to its heading filter): the attitude is the 6-axis one turned about up only
    (inclination bit-near the 6-axis replay's), turned once the heading has a field."""
    from imuq._native import heading
    src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
    raw = _write9(src, 60)
    assert replay.raw_log_has_mag(src)
    segs = replay.read_raw_log(src)
    assert segs[0].mag.shape == (60, 4) and int(segs[0].mag[3, 3]) == 1 and int(segs[0].mag[3, 0]) == 650
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode == 0 and "bit for bit" in p.stdout and "note" not in p.stderr, (p.stdout, p.stderr)
    assert "9-axis" in dst.read_text().splitlines()[0]
    est = np.rint(csvio.read_quat_csv(dst).q * 65536).astype(np.int64)
    m = segs[0].mag
    dev = fwreplay.DeviceFilter9(3, 3, (1, 30), heading.MagCal())
    q9, hf = dev.run(raw, np.full(60, 1000, np.uint32), segs[0].t_us, m[:, :3], m[:, 3] == 1)
    assert np.array_equal(est, q9.astype(np.int64))
    assert np.all(hf[:3] == 0) and np.all(hf[3:] != 0)  # flags from the first reading on
    q6, _, _ = fwreplay.replay_q16(raw, np.full(60, 1000, np.uint32), 3, 3, [])
    assert np.array_equal(q9[:3], q6[:3])  # no reading yet: the 6-axis attitude, bit for bit

    def up(q: np.ndarray) -> np.ndarray:  # earth up in body axes: what the heading must not change
        w, x, y, z = (q.astype(np.float64) / 65536.0).T
        return np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z], -1)
    assert np.abs(up(q9) - up(q6)).max() < 1e-3
    assert not np.array_equal(q9, q6)  # the heading found the field: turned about up


def test_nine_axis_log_with_bad_magnetometer_columns_says_which(tmp_path: Path) -> None:
    for bad, what in (("650,-40,-1300,300", "mag_flags=300"), ("40000,0,0,1", "raw_mx=40000")):
        src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
        _write9(src, 30, bad_row=7, bad=bad)
        p = _cli("replay", str(src), "-o", str(dst))
        assert p.returncode != 0 and "Traceback" not in p.stderr and what in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and f"{src}:11" in p.stderr, p.stderr
        assert not dst.exists()


def test_nine_axis_hello_without_its_scale_is_refused(tmp_path: Path) -> None:
    src, dst = tmp_path / "flight.raw.csv", tmp_path / "est.csv"
    _write9(src, 20)
    src.write_text(src.read_text().replace(" mag_scale=1/30", ""), encoding="utf-8")
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode != 0 and "Traceback" not in p.stderr and "mag_scale" in p.stderr, p.stderr
