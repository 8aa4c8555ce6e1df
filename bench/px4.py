#!/usr/bin/env python3
"""imuq on real PX4 flight logs against the autopilot's own estimate (make bench-px4): the IMU of each ULog of
../shared/data/px4-ulog (sensor_combined, FRD -> FLU) through imuq Q16 and float (as `imuq replay FLIGHT.ulg`) and,
for scale, VQF (`vqf` 2.1 defaults: 6D on the same samples, and 9D with the log's magnetometer where it has one),
each compared with EKF2's vehicle_attitude interpolated at the sample times (as `imuq eval EST FLIGHT.ulg`):
inclination difference RMS / max, heading difference RMS / max after removing its circular mean (a 6-axis heading
starts anywhere), that mean, and the heading-aligned total RMS (imuq.eval), degrees. EKF2 is an estimate, not truth:
these are agreements. Needs the bench extra (vqf) and the robotics extra (pyulog).
Usage: python bench/px4.py [--data DIR] [--out FILE.md]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "host"))

from imuq import eval as ev  # noqa: E402
from imuq import ulog  # noqa: E402
from imuq.replay import EstimateStream  # noqa: E402

DATA = Path(os.environ.get("IMUQ_SHARED", ROOT.parent / "shared")) / "data" / "px4-ulog"
LOGS = ("sample.ulg", "sample_px4_events.ulg")


def run_imuq(imu: ulog.ImuLog, arith: str) -> np.ndarray:
    q = EstimateStream(arith).run(imu.t_us, imu.gyro, imu.accel)
    return q.astype(np.float64) / 65536.0 if arith == "q16" else q.astype(np.float64)


def magnetometer(path: Path) -> Optional[np.ndarray]:
    """sensor_combined.magnetometer_ga (N, 3) in FLU, or None."""
    u = ulog.open_ulog(path, [ulog.IMU_TOPIC])
    d = ulog._data(u, ulog.IMU_TOPIC)
    if d is None or "magnetometer_ga[0]" not in d:
        return None
    return ulog.frd_to_flu(ulog._vec(d, "magnetometer_ga"))


def run_vqf(imu: ulog.ImuLog, mag: Optional[np.ndarray] = None) -> np.ndarray:
    """VQF with its defaults at the median sample period (it takes a constant period: the log's gaps are not seen).
    Its earth frame is ENU (z up; 9D: x east... as its documentation gives it), quaternions w, x, y, z."""
    import vqf
    ts = imu.period_us / 1e6
    f = vqf.VQF(ts)
    g = np.ascontiguousarray(imu.gyro, np.float64)
    a = np.ascontiguousarray(imu.accel, np.float64)
    if mag is None:
        return np.asarray(f.updateBatch(g, a)["quat6D"], np.float64)
    return np.asarray(f.updateBatch(g, a, np.ascontiguousarray(mag, np.float64))["quat9D"], np.float64)


def compare(est: np.ndarray, ref: np.ndarray) -> Dict[str, float]:
    ok = np.isfinite(ref[:, 0])
    e, r = est[ok], ref[ok]
    incl = np.degrees(ev.inclination_error(e, r))
    h = ulog.heading_difference(e, r)
    off = float(np.angle(np.mean(np.exp(1j * h))))
    dh = np.degrees(np.angle(np.exp(1j * (h - off))))
    m = ev.evaluate(e, r)
    return {"incl_rms": float(np.sqrt(np.mean(incl ** 2))), "incl_max": float(np.max(incl)),
            "head_rms": float(np.sqrt(np.mean(dh ** 2))), "head_max": float(np.max(np.abs(dh))),
            "head_off": float(np.degrees(off)), "total_rms": m["total_rms_deg"], "n": float(len(e))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    logs = [args.data / n for n in LOGS if (args.data / n).exists()]
    if not logs:
        print(f"bench-px4: no PX4 logs in {args.data} (../shared/data/px4-ulog beside the repository): skipped")
        return 0
    try:
        import vqf  # noqa: F401
        have_vqf = True
    except ImportError:
        have_vqf = False
        print("bench-px4: vqf is not installed (the bench extra): its rows are left out", file=sys.stderr)
    lines = ["| log | filter | samples | inclination RMS / max | heading RMS / max (mean removed) | heading mean | "
             "total RMS (heading-aligned) |", "|---|---|---:|---:|---:|---:|---:|"]
    for path in logs:
        imu = ulog.read_imu(path)
        ref_t = ulog.read_reference(path)
        ref = ulog.reference_at(ref_t, imu.t_us)
        runs: List[Tuple[str, np.ndarray]] = [("imuq Q16", run_imuq(imu, "q16")), ("imuq float", run_imuq(imu, "f32"))]
        if have_vqf:
            runs.append(("VQF 6D", run_vqf(imu)))
            mag = magnetometer(path)
            if mag is not None:
                runs.append(("VQF 9D (magnetometer)", run_vqf(imu, mag)))
        print(f"bench-px4: {path.name}: {imu.notes[0]}; reference vehicle_attitude ({ref_t.time_field}), "
              f"{len(ref_t.t_us)} samples")
        for name, q in runs:
            m = compare(q, ref)
            lines.append(f"| {path.name} | {name} | {int(m['n'])} | {m['incl_rms']:.3f} / {m['incl_max']:.2f} | "
                         f"{m['head_rms']:.3f} / {m['head_max']:.2f} | {m['head_off']:+.1f} | {m['total_rms']:.3f} |")
    table = "\n".join(lines)
    print(table)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(table + "\n")
        print(f"bench-px4: table -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
