"""BROAD bench: imuq Q16 and float beside VQF, Fusion and Madgwick on the real recordings in bench/data/broad.

Every filter gets the same samples (the trial's IMU CSV: rad/s, m/s^2, dt 3500 us) in its own units, with one
parameter set for all trials; the estimates are scored by imuq.eval.broad_score, the dataset's own definitions
(inclination RMS, and total RMS after removing the circular-mean heading offset, over the samples with
movement = 1 and a finite truth). Peers, as the data README measured them:
- VQF (`vqf`, 2.1.x): VQF(Ts).updateBatch(gyr, acc)["quat6D"], default parameters (body -> ENU-like earth, z up;
  heading arbitrary, which the total's heading offset removes);
- Fusion (`imufusion`, 1.3.x): gain 0.5, gyroscope range 2000 deg/s, acceleration rejection 10 deg, recovery
  trigger 5 s, gyro through its run-time bias estimator (bench/competitors.run_fusion, ENU);
- Madgwick (`ahrs`, 0.4.x): ahrs.filters.Madgwick(gyr, acc, frequency), default gain.

Start recipes (--start), for a filter that must hold without a rest to learn from (a device that boots while it
moves): `recorded` (the file as it is: every trial begins with >= 20 s at rest), `crop` (the initial rest cut
away: the run starts at the first movement sample), `splice` (every rest cut out: only the movement samples,
re-timed at the recorded 3.5 ms, so the run never pauses). Every recipe is scored on the movement samples from
5 s after the run's first sample (the as-recorded figures are unchanged by that: their first 20 s are rest).
Decimation (--decimate K) comes after the recipe.

Prints the table and writes it as markdown (--out). Nothing is hard-coded: the figures are what the filters
compute on these files."""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "host"))
sys.path.insert(0, str(ROOT / "bench"))

from imuq import csvio  # noqa: E402
from imuq.eval import Truth, broad_score, read_truth  # noqa: E402

DATA = ROOT / "bench" / "data" / "broad"
# all fourteen development trials (the nine above and five magnetically disturbed ones), beside the checkout
SHARED_DATA = ROOT.parent / "shared" / "data" / "broad-dev"
STARTS = ("recorded", "crop", "splice")
SCORE_AFTER_US = 5_000_000  # every recipe is scored from 5 s after its first sample
GYRO_RANGE_DPS, ACCEL_RANGE_G = 2000, 16


@dataclass
class Trial:
    name: str
    t_us: np.ndarray    # (N,) int64
    gyro: np.ndarray    # (N, 3) rad/s
    accel: np.ndarray   # (N, 3) m/s^2
    truth: Truth
    movement: Optional[np.ndarray] = None  # (N,) bool: the truth file's movement column (None: not given)

    @property
    def dt_us(self) -> np.ndarray:
        """Per-sample dt (the first sample: 0, as a replay of the file gives it)."""
        dt = np.zeros(len(self.t_us), dtype=np.int64)
        dt[1:] = np.diff(self.t_us)
        return dt

    @property
    def rate_hz(self) -> float:
        return 1e6 / float(np.median(np.diff(self.t_us)))

    def __len__(self) -> int:
        return len(self.t_us)


def trial_names(data: Path = DATA) -> List[str]:
    return sorted(p.name[: -len(".imu.csv.gz")] for p in data.glob("*.imu.csv.gz"))


def load(name: str, data: Path = DATA) -> Trial:
    imu = csvio.read_imu_csv(data / f"{name}.imu.csv.gz")
    truth = read_truth(data / f"{name}.truth.csv.gz")
    if len(truth) != len(imu) or not np.allclose(truth.t, imu.t, atol=1e-6):
        raise ValueError(f"{name}: truth and IMU samples do not match one for one")
    t_us = np.round(imu.t * 1e6).astype(np.int64)
    cols, _ = csvio.read_columns(data / f"{name}.truth.csv.gz", ("t",), exact=False, optional=("movement",))
    mv = cols.get("movement")
    movement = None if mv is None else np.asarray(mv) == 1
    return Trial(name, t_us, imu.gyro, imu.accel, truth, movement)


def _take(tr: Trial, idx: np.ndarray, t_us: Optional[np.ndarray] = None) -> Trial:
    """The samples idx of a trial (re-timed to t_us when given)."""
    truth = Truth(tr.truth.t[idx], tr.truth.q[idx], tr.truth.scored[idx], tr.truth.has_movement)
    mv = None if tr.movement is None else tr.movement[idx]
    return Trial(tr.name, tr.t_us[idx] if t_us is None else t_us, tr.gyro[idx], tr.accel[idx], truth, mv)


def start_indices(tr: Trial, start: str) -> Tuple[Optional[np.ndarray], Optional[np.ndarray]]:
    """The samples a start recipe keeps and their new times: (None, None) for `recorded` (all, as they are),
    (idx, None) for `crop`, (idx, t_us) for `splice` (re-timed); other per-sample data (a magnetometer) follows idx."""
    if start == "recorded":
        return None, None
    if tr.movement is None or not tr.movement.any():
        raise ValueError(f"{tr.name}: the truth has no movement column: --start {start} needs one")
    if start == "crop":
        return np.arange(int(np.argmax(tr.movement)), len(tr)), None
    if start == "splice":
        idx = np.flatnonzero(tr.movement)
        period = int(np.median(np.diff(tr.t_us)))
        return idx, tr.t_us[idx[0]] + period * np.arange(len(idx), dtype=np.int64)
    raise ValueError(f"unknown start recipe {start!r} (known: {', '.join(STARTS)})")


def start_recipe(tr: Trial, start: str) -> Trial:
    """The trial as the recipe starts it: `recorded` as it is, `crop` from the first movement sample on, `splice`
    the movement samples only, re-timed at the recorded sample period (no rest anywhere)."""
    idx, t_us = start_indices(tr, start)
    return tr if idx is None else _take(tr, idx, t_us)


def score_from(tr: Trial, after_us: int = SCORE_AFTER_US) -> Trial:
    """Scored only from after_us after the run's first sample (the filter's first seconds are its start-up)."""
    scored = tr.truth.scored & (tr.t_us >= tr.t_us[0] + after_us)
    return Trial(tr.name, tr.t_us, tr.gyro, tr.accel,
                 Truth(tr.truth.t, tr.truth.q, scored, tr.truth.has_movement), tr.movement)


# ---- filters: each returns (N, 4) body -> earth (z up) quaternions w, x, y, z -------------------------------
def run_imuq_q16(tr: Trial) -> np.ndarray:
    from imuq._native import ahrs
    q, _ = ahrs.ahrs_q16_run_si(tr.gyro, tr.accel, tr.dt_us, GYRO_RANGE_DPS, ACCEL_RANGE_G)
    return q.astype(np.float64) / 65536.0


def run_imuq_f32(tr: Trial) -> np.ndarray:
    from imuq._native import ahrs
    q, _ = ahrs.ahrs_f32_run_si(tr.gyro, tr.accel, tr.dt_us, GYRO_RANGE_DPS, ACCEL_RANGE_G)
    return q.astype(np.float64)


def run_vqf(tr: Trial) -> np.ndarray:
    import vqf
    v = vqf.VQF(float(np.median(np.diff(tr.t_us))) * 1e-6)
    out = v.updateBatch(np.ascontiguousarray(tr.gyro), np.ascontiguousarray(tr.accel))
    return np.asarray(out["quat6D"], dtype=np.float64)


def run_fusion(tr: Trial) -> np.ndarray:
    import competitors
    rate = tr.rate_hz

    class _Rec:  # the fields competitors.run_fusion reads from a SimResult
        gyro, accel, t_us, rate_hz = tr.gyro, tr.accel, tr.t_us, rate

        def __len__(self) -> int:
            return len(tr)

    settings = {"gain": 0.5, "gyroscope_range": 2000.0, "acceleration_rejection": 10.0,
                "rejection_timeout": 5.0}  # seconds in imufusion 1.3.3 (measured: bench/broad9.py docs)
    return competitors.run_fusion(_Rec(), "enu", settings, bias=True)  # type: ignore[arg-type]


def run_madgwick(tr: Trial) -> np.ndarray:
    import ahrs
    return np.asarray(ahrs.filters.Madgwick(gyr=tr.gyro, acc=tr.accel, frequency=tr.rate_hz).Q, dtype=np.float64)


FILTERS: Dict[str, Tuple[str, Callable[[Trial], np.ndarray]]] = {
    "q16": ("imuq Q16", run_imuq_q16),
    "f32": ("imuq float", run_imuq_f32),
    "vqf": ("VQF 2.1 (defaults)", run_vqf),
    "fusion": ("Fusion 1.3", run_fusion),
    "madgwick": ("Madgwick (ahrs 0.4)", run_madgwick),
}


def score(tr: Trial, q: np.ndarray) -> Tuple[float, float]:
    m = broad_score(q, tr.truth.q, tr.truth.scored)
    return m["inclination_rms_deg"], m["total_rms_deg"]


def decimate(tr: Trial, k: int) -> Trial:
    """The trial at 1/k of its rate: gyro and accelerometer as means of k samples (as a sensor's output data rate
    behind its digital low-pass gives them), each mean stamped and scored at its block's last sample."""
    n = len(tr) // k * k
    last = np.arange(k - 1, n, k)
    truth = Truth(tr.truth.t[last], tr.truth.q[last], tr.truth.scored[last], tr.truth.has_movement)
    mv = None if tr.movement is None else tr.movement[last]
    return Trial(tr.name, tr.t_us[last], tr.gyro[:n].reshape(-1, k, 3).mean(axis=1),
                 tr.accel[:n].reshape(-1, k, 3).mean(axis=1), truth, mv)


def run(filters: Sequence[str], trials: Sequence[str], data: Path = DATA,
        progress: Optional[Callable[[str], None]] = None, k: int = 1,
        gyro_bias: Optional[np.ndarray] = None, start: str = "recorded") -> Dict[str, Dict[str, Tuple[float, float]]]:
    """{filter: {trial: (inclination RMS, total RMS)}} in degrees (every trial started by the recipe `start`, then
    decimated by k, a constant gyro bias in rad/s added: an uncalibrated sensor; scored from 5 s on)."""
    res: Dict[str, Dict[str, Tuple[float, float]]] = {f: {} for f in filters}
    for name in trials:
        tr = start_recipe(load(name, data), start)
        if k > 1:
            tr = decimate(tr, k)
        if gyro_bias is not None:
            tr = Trial(tr.name, tr.t_us, tr.gyro + gyro_bias, tr.accel, tr.truth, tr.movement)
        tr = score_from(tr)
        for f in filters:
            t0 = time.perf_counter()
            res[f][name] = score(tr, FILTERS[f][1](tr))
            if progress:
                i, t = res[f][name]
                progress(f"{name:45s} {FILTERS[f][0]:20s} {i:6.2f} / {t:6.2f}  ({time.perf_counter() - t0:.1f} s)")
    return res


def table(res: Dict[str, Dict[str, Tuple[float, float]]], trials: Sequence[str]) -> str:
    filters = list(res)
    head = "| trial | " + " | ".join(FILTERS[f][0] for f in filters) + " |"
    rows = [head, "|---|" + "---|" * len(filters)]
    for name in trials:
        rows.append(f"| {name} | " + " | ".join(f"{res[f][name][0]:.2f} / {res[f][name][1]:.2f}" for f in filters)
                    + " |")
    means = {f: (float(np.mean([res[f][n][0] for n in trials])), float(np.mean([res[f][n][1] for n in trials])))
             for f in filters}
    rows.append("| **mean** | " + " | ".join(f"**{means[f][0]:.3f} / {means[f][1]:.3f}**" for f in filters) + " |")
    worst = {f: max(trials, key=lambda n: res[f][n][0]) for f in filters}
    rows.append("| worst inclination | " + " | ".join(f"{worst[f][:2]}: {res[f][worst[f]][0]:.2f}" for f in filters)
                + " |")
    if "vqf" in res:  # beside VQF on the same samples: on how many trials it is better, the largest excess
        cells = []
        for f in filters:
            if f == "vqf":
                cells.append("—")
                continue
            better = sum(res["vqf"][n][0] < res[f][n][0] for n in trials)
            ex = max(trials, key=lambda n: res[f][n][0] - res["vqf"][n][0])
            cells.append(f"{better} of {len(trials)}; {ex[:2]}: {res[f][ex][0] - res['vqf'][ex][0]:+.2f}")
        rows.append("| VQF better on; largest excess over VQF | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--filters", default=",".join(FILTERS), help=f"comma-separated, of {','.join(FILTERS)}")
    ap.add_argument("--trials", default="", help="comma-separated name prefixes (default: all)")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--out", type=Path, help="write the markdown table here")
    ap.add_argument("--decimate", type=int, default=1, metavar="K",
                    help="run at 1/K of the recorded rate (means of K samples; default 1: as recorded)")
    ap.add_argument("--start", choices=STARTS, default="recorded",
                    help="recorded (as is), crop (from the first movement sample), splice (movement samples only)")
    ap.add_argument("--all14", action="store_true",
                    help="the fourteen trials of ../shared/data/broad-dev (beside the checkout) instead of --data")
    ap.add_argument("--gyro-bias-dps", default="", metavar="X,Y,Z",
                    help="add this constant gyro bias (deg/s, body axes) to every trial: an uncalibrated sensor")
    a = ap.parse_args(argv)
    if not 1 <= a.decimate <= 100:
        ap.error(f"--decimate must be 1..100, got {a.decimate}")
    bias = None
    if a.gyro_bias_dps:
        try:
            bias = np.radians(np.array([float(v) for v in a.gyro_bias_dps.split(",")], dtype=np.float64))
        except ValueError:
            bias = None
        if bias is None or bias.shape != (3,) or not np.all(np.isfinite(bias)) or np.any(np.abs(bias) > np.radians(100)):
            ap.error(f"--gyro-bias-dps takes three finite numbers within +-100, got {a.gyro_bias_dps!r}")
    filters = [f for f in a.filters.split(",") if f]
    bad = [f for f in filters if f not in FILTERS]
    if bad:
        ap.error(f"unknown filter(s) {', '.join(bad)} (known: {', '.join(FILTERS)})")
    if a.all14:
        if not SHARED_DATA.is_dir():
            ap.error(f"--all14: no {SHARED_DATA.relative_to(ROOT.parent)} beside the checkout")
        a.data = SHARED_DATA
    names = trial_names(a.data)
    if a.trials:
        pre = a.trials.split(",")
        names = [n for n in names if any(n.startswith(p) for p in pre)]
    if not names:
        ap.error(f"no trials in {a.data}")
    t0 = time.perf_counter()
    res = run(filters, names, a.data, progress=lambda s: print(s, flush=True), k=a.decimate, gyro_bias=bias,
              start=a.start)
    md = table(res, names)
    rate = {"recorded": ", as recorded", "crop": ", cropped (starting at the first movement sample)",
            "splice": ", spliced (movement samples only, re-timed)"}[a.start]
    rate += "" if a.decimate == 1 else (f", decimated to {load(names[0], a.data).rate_hz / a.decimate:.1f} Hz "
                                       f"(means of {a.decimate} samples)")
    if bias is not None:
        rate += f", gyro bias ({a.gyro_bias_dps}) deg/s added"
    text = (f"BROAD dev trials ({len(names)}){rate}, inclination RMS / total RMS after removing the mean heading "
            f"offset (deg), scored from 5 s after the start, one parameter set for all trials; {time.perf_counter() - t0:.0f} s\n\n{md}\n")
    print()
    print(text)
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(text, encoding="utf-8")
        print(f"written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
