"""Error budget of the 6-axis filter on a sim profile: inclination RMS with one error source at a time.

Each row keeps only the named error source: the sensor model's terms (imuq.sim.SensorModel) and the profile's
linear acceleration (the hover sines and the bursts of the drone profile) are switched on selectively; the samples
go through the library's f32 filter with default settings. Usage:
    python bench/filter_budget.py [--profile drone] [--seconds 60] [--seeds 1 2]
"""
from __future__ import annotations

import argparse
import dataclasses
from typing import Dict, List, Sequence

import numpy as np

from imuq import eval as ev
from imuq import replay, sim
from imuq._native import ahrs as A

ALL = [f.name for f in dataclasses.fields(sim.SensorModel)]
CASES: Dict[str, dict] = {
    "none (ideal sensor, no linear acceleration)": dict(sines=False, bursts=False, keep=[]),
    "hover linear acceleration (sines)": dict(bursts=False, keep=[]),
    "linear-acceleration bursts": dict(sines=False, keep=[]),
    "gyro bias": dict(sines=False, bursts=False, keep=["gyro_bias_sigma_dps"]),
    "gyro scale error": dict(sines=False, bursts=False, keep=["gyro_scale_sigma"]),
    "accelerometer bias and scale": dict(sines=False, bursts=False, keep=["accel_bias_sigma_mg", "accel_scale_sigma"]),
    "noise and bias random walks": dict(sines=False, bursts=False, keep=["gyro_noise_density_dps", "accel_noise_density_ug",
                                                                        "gyro_bias_walk_dps", "accel_bias_walk_mg"]),
    "all sensor errors, no linear acceleration": dict(sines=False, bursts=False, keep=ALL),
    "everything": dict(keep=ALL),
}


def inclination(profile: str, seconds: float, seed: int, sines: bool = True, bursts: bool = True,
                keep: Sequence[str] = ()) -> float:
    base = sim.SensorModel()
    model = dataclasses.replace(base.ideal(), **{k: getattr(base, k) for k in keep})
    s = sim.Simulator(profile, 1000, seconds, seed, True, 2000, 16, model)
    if not sines:
        s.motion.accel_sines = []
    if not bursts:
        s.motion.bursts = []
    r = s.next(sim.sample_count(1000, seconds))
    raw = np.hstack([r.raw_accel, r.raw_gyro]).astype(np.int16)
    q, _ = A.ahrs_f32_run(raw, replay.dt_from_t_us(r.t_us), 2000, 16)
    return float(ev.evaluate(q.astype(np.float64), r.truth_q)["inclination_rms_deg"])


def main(argv: List[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--profile", default="drone")
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    a = p.parse_args(argv)
    print(f"| {a.profile}: error source alone | inclination RMS (deg), seeds {' / '.join(map(str, a.seeds))} |")
    print("|---|---|")
    for name, kw in CASES.items():
        vals = [inclination(a.profile, a.seconds, sd, **kw) for sd in a.seeds]
        print(f"| {name} | {' / '.join(f'{v:.3f}' for v in vals)} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
