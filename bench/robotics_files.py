#!/usr/bin/env python3
"""Long robotics logs through the host tool (make bench-files, after bench/host_files.py): peak resident memory and
time of `imuq replay BAG.mcap`, `imuq replay FLIGHT.ulg` and `imuq eval EST FLIGHT.ulg` on files of two sizes, so
the memory that grows with the file shows as MB per GB.

The bag: what a robot records, a sensor_msgs/msg/Imu topic at 1 kHz (imuq's own writer's encoding) among a camera's
sensor_msgs/msg/CompressedImage at 30 Hz (100 kB of incompressible bytes each), zstd chunks of 1 MB: the replay
reads every chunk and decodes the Imu messages only. The ULog: sensor_combined at 1 kHz, vehicle_attitude at
100 Hz and a 200-byte filler topic at 1 kHz (a real log holds many topics: here the IMU is a fifth of the file);
the replay parses the IMU topic only (pyulog's message filter).
Usage: python bench/robotics_files.py BUILD_DIR [--sizes-mb 100,1000]
"""
from __future__ import annotations

import argparse
import os
import struct
import sys
from pathlib import Path
from typing import List, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "host"))
sys.path.insert(0, str(ROOT / "tests" / "python"))  # ulogfile: the ULog writer of the tests
sys.path.insert(0, str(ROOT / "bench"))

import ulogfile  # noqa: E402
from host_files import run_isolated  # noqa: E402
from imuq import mcapio  # noqa: E402

IMAGE_TYPE = "sensor_msgs/msg/CompressedImage"
IMAGE_MSGDEF = mcapio._msgdef("std_msgs/Header header\nstring format\nuint8[] data\n",
                              [("std_msgs/Header", mcapio._HEADER), ("builtin_interfaces/Time", mcapio._TIME)])
IMAGE_BYTES = 100_000


def _cdr_string(buf: bytearray, s: str) -> None:
    while len(buf) % 4:
        buf.append(0)
    b = s.encode() + b"\0"
    buf += struct.pack("<I", len(b)) + b


def image_cdr(t_ns: int, data: bytes) -> bytes:
    """A CompressedImage in CDR (little endian), by hand: the bench's bulk, not imuq's output."""
    body = bytearray(struct.pack("<iI", t_ns // 1_000_000_000, t_ns % 1_000_000_000))
    _cdr_string(body, "camera")
    _cdr_string(body, "jpeg")
    while len(body) % 4:
        body.append(0)
    body += struct.pack("<I", len(data)) + data
    return b"\x00\x01\x00\x00" + bytes(body)


def write_bag(path: Path, size_mb: int) -> int:
    """The bag (see the module docstring) of about size_mb; returns the Imu messages written."""
    from mcap.writer import Writer
    from mcap_ros2._dynamic import serialize_dynamic
    enc = serialize_dynamic(mcapio.IMU_TYPE, mcapio.IMU_MSGDEF)[mcapio.IMU_TYPE]
    rng = np.random.default_rng(1)
    n_imu = 0
    tmp = path.with_suffix(".part")
    with open(tmp, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="imuq bench")
        imu_ch = w.register_channel(mcapio.IMU_TOPIC, "cdr", w.register_schema(mcapio.IMU_TYPE, "ros2msg",
                                                                               mcapio.IMU_MSGDEF.encode()))
        img_ch = w.register_channel("/camera/image/compressed", "cdr",
                                    w.register_schema(IMAGE_TYPE, "ros2msg", IMAGE_MSGDEF.encode()))
        blob = rng.integers(0, 256, IMAGE_BYTES * 4, dtype=np.uint8).tobytes()
        k = 0
        while fh.tell() < size_mb * 1_000_000:
            for i in range(1000):  # one second
                t_ns = (k * 1000 + i) * 1_000_000
                s = {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}
                ph = 0.001 * (k * 1000 + i)
                msg = {"header": {"stamp": s, "frame_id": "imu_link"},
                       "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}, "orientation_covariance": [-1.0] + [0.0] * 8,
                       "angular_velocity": {"x": 0.5 * np.sin(ph), "y": 0.3 * np.cos(0.7 * ph), "z": 0.1},
                       "angular_velocity_covariance": [0.0] * 9,
                       "linear_acceleration": {"x": 0.1, "y": -0.2, "z": 9.80665},
                       "linear_acceleration_covariance": [0.0] * 9}
                w.add_message(imu_ch, t_ns, enc(msg), t_ns, sequence=n_imu)
                n_imu += 1
                if i % 33 == 0:
                    off = (k * 1000 + i) % (3 * IMAGE_BYTES)
                    w.add_message(img_ch, t_ns, image_cdr(t_ns, blob[off:off + IMAGE_BYTES]), t_ns)
            k += 1
        w.finish()
    os.replace(tmp, path)
    return n_imu


def write_ulog(path: Path, size_mb: int) -> int:
    filler = [("uint64_t", "timestamp"), ("float[48]", "values")]
    tmp = path.with_suffix(".part")
    n = 0
    with open(tmp, "wb") as fh:
        w = ulogfile.UlogWriter(fh, {"sensor_combined": ulogfile.SENSOR_COMBINED,
                                     "vehicle_attitude": ulogfile.VEHICLE_ATTITUDE, "filler": filler})
        k = 0
        while fh.tell() < size_mb * 1_000_000:
            t = (k * 10_000 + np.arange(10_000, dtype=np.int64)) * 1000 + 1_000_000  # 10 s at 1 kHz
            ph = t / 1e6
            g = np.column_stack([0.5 * np.sin(ph), 0.3 * np.cos(0.7 * ph), np.full(len(t), 0.1)])
            a = np.tile([0.1, 0.2, -9.80665], (len(t), 1))
            w.write(ulogfile.vec_rows(w, "sensor_combined", t, gyro_rad=g, accelerometer_m_s2=a))
            att = ulogfile.vec_rows(w, "vehicle_attitude", t[::10], q=np.tile([1.0, 0, 0, 0], (len(t) // 10, 1)))
            att["timestamp_sample"] = t[::10]
            w.write(att)
            w.write(ulogfile.vec_rows(w, "filler", t, values=np.ones((len(t), 48))))
            n += len(t)
            k += 1
    os.replace(tmp, path)
    return n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build", type=Path)
    ap.add_argument("--sizes-mb", default="100,1000")
    args = ap.parse_args()
    work = (args.build / "bench" / "files").resolve()
    work.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    sizes = [int(s) for s in args.sizes_mb.split(",")]
    rows: List[Tuple[str, float, int, float, float, float]] = []
    for mb in sizes:
        bag, ulg = work / f"bag-{mb}MB.mcap", work / f"flight-{mb}MB.ulg"
        if not bag.exists():
            print(f"bench-files: writing a {mb} MB bag ...", flush=True)
            write_bag(bag, mb)
        if not ulg.exists():
            print(f"bench-files: writing a {mb} MB ULog ...", flush=True)
            write_ulog(ulg, mb)
        est_b, est_u = work / f"est-bag-{mb}.csv", work / f"est-ulg-{mb}.csv"
        cmds = [("imuq replay BAG.mcap", bag, [py, "-m", "imuq.cli", "replay", str(bag), "-o", str(est_b), "--force"]),
                ("imuq replay FLIGHT.ulg", ulg, [py, "-m", "imuq.cli", "replay", str(ulg), "-o", str(est_u),
                                                 "--force"]),
                ("imuq eval EST FLIGHT.ulg", ulg, [py, "-m", "imuq.cli", "eval", str(est_u), str(ulg), "--json"])]
        for name, src, argv in cmds:
            s, rss, r, cpu = run_isolated(argv, env, work)
            if r.returncode != 0:
                print(f"bench-files: {name} failed: {r.stderr.strip()}", file=sys.stderr)
                return 1
            with open(est_b if "mcap" in name else est_u) as fh:
                samples = sum(1 for ln in fh if not ln.startswith("#")) - 1  # the data rows
            rows.append((name, src.stat().st_size / 1e9, samples, s, cpu, rss))
            print(f"bench-files: {name} ({src.stat().st_size / 1e9:.2f} GB): {s:.1f} s ({cpu:.1f} s CPU), peak "
                  f"{rss:.0f} MB", flush=True)
    lines = ["| command | file GB | IMU samples | s (CPU s) | peak MB |", "|---|---:|---:|---:|---:|"]
    for name, gb, n, s, cpu, rss in rows:
        lines.append(f"| {name} | {gb:.2f} | {n} | {s:.1f} ({cpu:.1f}) | {rss:.0f} |")
    by = {}
    for name, gb, _, _, _, rss in rows:
        by.setdefault(name, []).append((gb, rss))
    lines.append("")
    for name, pts in by.items():
        if len(pts) >= 2:
            (g0, r0), (g1, r1) = pts[0], pts[-1]
            slope = (r1 - r0) / (g1 - g0)
            lines.append(f"- {name}: {0.0 if abs(slope) < 0.5 else slope:.0f} MB of peak memory per GB of file "
                         f"({r0:.0f} MB at {g0:.2f} GB, {r1:.0f} MB at {g1:.2f} GB)")
    table = "\n".join(lines)
    print("\n" + table)
    (work / "robotics.md").write_text(table + "\n")
    print(f"\nbench-files: table -> {work / 'robotics.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
