#!/usr/bin/env python3
"""BROAD 9-axis: imuq (Q16, float) against VQF 9D, offline VQF, x-io Fusion 9D and Madgwick MARG on the fourteen
development trials of ../shared/data/broad-dev (make bench-broad), scored as the data's README does: total angle
with no heading alignment of any kind, heading and inclination beside it (RMS over the movement samples)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import broad  # noqa: E402  (also puts host/ on the path)
from imuq import csvio, rotation as rot  # noqa: E402

DISTURBED = ("28", "30", "32", "34", "36")


def load_mag(name: str, data: Path) -> np.ndarray:
    cols, _ = csvio.read_columns(data / f"{name}.mag.csv.gz", ("t", "mx", "my", "mz"))
    return np.stack([cols["mx"], cols["my"], cols["mz"]], axis=1).astype(np.float64)


def score9(q: np.ndarray, tq: np.ndarray, scored: np.ndarray) -> Tuple[float, float, float]:
    """(total, heading, inclination) RMS in degrees: e = q_est (x) q_true^-1, no alignment."""
    ok = scored & np.all(np.isfinite(tq), axis=1)
    e = np.asarray(q[ok], np.float64)
    t = np.asarray(tq[ok], np.float64)
    d = rot.mul(e / np.linalg.norm(e, axis=1)[:, None], rot.conj(t / np.linalg.norm(t, axis=1)[:, None]))
    w, x, y, z = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
    total = 2 * np.arctan2(np.sqrt(x * x + y * y + z * z), np.abs(w))
    incl = 2 * np.arctan2(np.hypot(x, y), np.hypot(w, z))
    head = 2 * np.arctan2(z, w)
    head = (head + np.pi) % (2 * np.pi) - np.pi
    r = lambda a: float(np.degrees(np.sqrt(np.mean(a * a))))  # noqa: E731
    return r(total), r(head), r(incl)


def run_imuq(arith: str) -> Callable[[broad.Trial, np.ndarray], np.ndarray]:
    def f(tr: broad.Trial, mag: np.ndarray) -> np.ndarray:
        from imuq._native import heading
        q, _, _ = heading.Filter9(arith).run_si(tr.gyro, tr.accel, tr.dt_us, mag)
        return q.astype(np.float64) / (65536.0 if arith == "q16" else 1.0)
    return f


def run_vqf9(tr: broad.Trial, mag: np.ndarray) -> np.ndarray:
    import vqf
    v = vqf.VQF(float(np.median(np.diff(tr.t_us))) * 1e-6)
    out = v.updateBatch(np.ascontiguousarray(tr.gyro), np.ascontiguousarray(tr.accel), np.ascontiguousarray(mag))
    return np.asarray(out["quat9D"], np.float64)


def run_vqf_offline(tr: broad.Trial, mag: np.ndarray) -> np.ndarray:
    import vqf
    out = vqf.offlineVQF(np.ascontiguousarray(tr.gyro), np.ascontiguousarray(tr.accel), np.ascontiguousarray(mag),
                         float(np.median(np.diff(tr.t_us))) * 1e-6, None)
    return np.asarray(out["quat9D"], np.float64)


def fusion9(timeout_s: float, timeout_in_samples: bool) -> Callable[[broad.Trial, np.ndarray], np.ndarray]:
    """Fusion 1.3.3 9D as the data README ran it (NWU, gain 0.5, gyro range 2000, acceleration and magnetic
    rejection 10 deg, its Bias stage); rejection_timeout set to timeout_s, or to timeout_s x rate when
    timeout_in_samples (the two readings of the setting's unit). Measured: imufusion 1.3.3 takes seconds (a
    constant 27 deg accelerometer disturbance at 100 Hz is ignored for exactly 5.0 s with 5.0, 50.0 s with 50.0),
    as the data README says; the bench's earlier 6-axis runs passed 5 x rate (1429 "s": recovery never came)."""
    def f(tr: broad.Trial, mag: np.ndarray) -> np.ndarray:
        import imufusion
        import competitors
        rate = tr.rate_hz
        s = imufusion.AhrsSettings()
        s.sample_rate = float(rate)
        s.convention = imufusion.CONVENTION_NWU
        s.gain, s.gyroscope_range = 0.5, 2000.0
        s.acceleration_rejection, s.magnetic_rejection = 10.0, 10.0
        s.rejection_timeout = float(round(timeout_s * rate)) if timeout_in_samples else float(timeout_s)
        a = imufusion.Ahrs()
        a.set_settings(s)
        bs = imufusion.BiasSettings()
        bs.sample_rate = float(rate)
        b = imufusion.Bias()
        b.set_settings(bs)
        gyro, accel = competitors.fusion_units(tr.gyro, tr.accel)
        dt = competitors.dt_seconds(tr.t_us)
        out = np.empty((len(tr), 4))
        for k in range(len(tr)):
            a.set_sample_period(float(dt[k]) if k else 1.0 / rate)
            a.update(b.update(gyro[k]), accel[k], mag[k])
            out[k] = a.get_quaternion()
        return competitors.to_enu(out, "nwu")
    return f


def run_madgwick_marg(tr: broad.Trial, mag: np.ndarray) -> np.ndarray:
    """ahrs 0.4 Madgwick MARG, gain 0.12 (the dataset's choice). Its quaternion is body -> NWU for these inputs
    (measured on trial 01: read as NWU it scores 3.5 deg total, as NED or ENU 180 / 93 deg)."""
    import ahrs
    import competitors
    q = ahrs.filters.Madgwick(gyr=tr.gyro, acc=tr.accel, mag=mag, frequency=tr.rate_hz, gain=0.12).Q
    return competitors.to_enu(np.asarray(q, np.float64), "nwu")


FILTERS: Dict[str, Tuple[str, Callable[[broad.Trial, np.ndarray], np.ndarray]]] = {
    "q16": ("imuq Q16 9-axis", run_imuq("q16")),
    "f32": ("imuq float 9-axis", run_imuq("f32")),
    "vqf9": ("VQF 2.1.2 9D", run_vqf9),
    "vqf-offline": ("VQF offline 9D (non-causal)", run_vqf_offline),
    "fusion9": ("Fusion 1.3.3 9D (timeout 5 s)", fusion9(5.0, False)),
    "fusion9-samples": ("Fusion 1.3.3 9D (timeout 5 s x rate)", fusion9(5.0, True)),
    "madgwick-marg": ("Madgwick MARG (ahrs 0.4, 0.12)", run_madgwick_marg),
}


def run(filters: Sequence[str], names: Sequence[str], data: Path, k: int = 1,
        progress: Optional[Callable[[str], None]] = None,
        start: str = "recorded") -> Dict[str, Dict[str, Tuple[float, float, float]]]:
    """{filter: {trial: (total, heading, inclination)}} (every trial started by broad.py's recipe `start`, the
    magnetometer's samples with the IMU's, then decimated by k; scored over all the movement samples)."""
    res: Dict[str, Dict[str, Tuple[float, float, float]]] = {f: {} for f in filters}
    for name in names:
        tr = broad.load(name, data)
        mag = load_mag(name, data)
        if len(mag) != len(tr):
            raise ValueError(f"{name}: magnetometer and IMU samples do not match one for one")
        idx, t_us = broad.start_indices(tr, start)
        if idx is not None:
            tr, mag = broad._take(tr, idx, t_us), mag[idx]
        if k > 1:
            n = len(tr) // k * k
            mag = mag[:n].reshape(-1, k, 3).mean(axis=1)
            tr = broad.decimate(tr, k)
        for f in filters:
            t0 = time.perf_counter()
            res[f][name] = score9(FILTERS[f][1](tr, mag), tr.truth.q, tr.truth.scored)
            if progress:
                progress(f"{name:45s} {FILTERS[f][0]:36s} " + " / ".join(f"{v:5.2f}" for v in res[f][name]) +
                         f"  ({time.perf_counter() - t0:.1f} s)")
    return res


def table(res: Dict[str, Dict[str, Tuple[float, float, float]]], names: Sequence[str]) -> str:
    filters = list(res)
    rows = ["| trial | " + " | ".join(FILTERS[f][0] for f in filters) + " |", "|---|" + "---|" * len(filters)]
    for n in names:
        rows.append(f"| {n} | " + " | ".join("{:.2f} / {:.2f} / {:.2f}".format(*res[f][n]) for f in filters) + " |")

    def mean(f: str, sel: List[str], i: int) -> float:
        return float(np.mean([res[f][n][i] for n in sel]))
    dis = [n for n in names if n[:2] in DISTURBED]
    rows.append(f"| **mean ({len(names)})** | " + " | ".join(
        f"**{mean(f, list(names), 0):.3f} / {mean(f, list(names), 1):.3f} / {mean(f, list(names), 2):.3f}**"
        for f in filters) + " |")
    if dis:
        rows.append(f"| mean total, the {len(dis)} magnetically disturbed | " +
                    " | ".join(f"{mean(f, dis, 0):.3f}" for f in filters) + " |")
    rows.append("| worst trial (total) | " + " | ".join(
        (lambda w: f"{w[:2]}: {res[f][w][0]:.2f}")(max(names, key=lambda n: res[f][n][0])) for f in filters) + " |")
    if "vqf9" in res:
        cells = []
        for f in filters:
            ex = max(names, key=lambda n: res[f][n][0] - res["vqf9"][n][0])
            cells.append("—" if f == "vqf9" else f"{ex[:2]}: {res[f][ex][0] - res['vqf9'][ex][0]:+.2f}")
        rows.append("| largest excess over VQF 9D (total) | " + " | ".join(cells) + " |")
    if "q16" in res and "f32" in res:
        d = max(abs(res["q16"][n][0] - res["f32"][n][0]) for n in names)
        rows.append(f"| twins: largest per-trial difference of the total | {d:.3f} |" + " |" * (len(filters) - 1))
    return "\n".join(rows)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--filters", default="q16,f32,vqf9,vqf-offline,fusion9,madgwick-marg",
                    help=f"comma-separated, of {','.join(FILTERS)}")
    ap.add_argument("--trials", default="", help="comma-separated name prefixes (default: all fourteen)")
    ap.add_argument("--data", type=Path, default=broad.SHARED_DATA)
    ap.add_argument("--decimate", type=int, default=1, metavar="K", help="run at 1/K of the recorded rate")
    ap.add_argument("--start", choices=broad.STARTS, default="recorded",
                    help="start recipe (bench/broad.py): recorded, crop (from the first movement sample), splice "
                         "(every rest cut out: started and kept in motion)")
    ap.add_argument("--out", type=Path, help="write the markdown table here")
    a = ap.parse_args(argv)
    filters = [f for f in a.filters.split(",") if f]
    bad = [f for f in filters if f not in FILTERS]
    if bad:
        ap.error(f"unknown filter(s) {', '.join(bad)} (known: {', '.join(FILTERS)})")
    if not 1 <= a.decimate <= 100:
        ap.error(f"--decimate must be 1..100, got {a.decimate}")
    if not a.data.is_dir():
        ap.error(f"no BROAD data at {a.data}")
    names = broad.trial_names(a.data)
    if a.trials:
        names = [n for n in names if any(n.startswith(p) for p in a.trials.split(","))]
    if not names:
        ap.error(f"no trials in {a.data}")
    t0 = time.perf_counter()
    res = run(filters, names, a.data, a.decimate, progress=lambda s: print(s, flush=True), start=a.start)
    rate = {"recorded": "as recorded", "crop": "cropped (starting at the first movement sample)",
            "splice": "spliced (movement samples only, re-timed: started in motion)"}[a.start]
    rate += "" if a.decimate == 1 else f", decimated by {a.decimate} (means of {a.decimate} samples)"
    text = (f"BROAD 9-axis ({len(names)} trials, {rate}): total / heading / inclination RMS (deg), no heading "
            f"alignment, one parameter set for all trials; {time.perf_counter() - t0:.0f} s\n\n{table(res, names)}\n")
    print()
    print(text)
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(text, encoding="utf-8")
        print(f"written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
