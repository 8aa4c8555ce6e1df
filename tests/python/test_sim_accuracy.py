"""imuq against VQF (vqf, default parameters) on the simulator's physically consistent profiles (issue 20): every
profile a trajectory (dashes that brake and hold station, motor vibration on the drone), a magnetic field of
50 uT, dip 60 deg with two disturbance events per minute. 6-axis: inclination RMS; 9-axis: the total angle with no
heading alignment (2 acos|e_w|, imuq.eval's unaligned total). Nothing is hard-coded: both filters run here on the
same samples, seed 1."""
from __future__ import annotations

import functools

import numpy as np
import pytest

from imuq import eval as ev
from imuq import sim
from imuq._native import ahrs as A
from imuq.replay import dt_from_t_us

vqf = pytest.importorskip("vqf")

RUNS = {"static": (1000, 60.0), "slow": (1000, 60.0), "drone": (1000, 60.0), "coning": (1000, 60.0),
        "drift": (100, 600.0)}


@functools.lru_cache(maxsize=None)
def _scores(profile: str) -> dict:
    hz, dur = RUNS[profile]
    field = sim.MagField(events=sim.mag_events(dur, int(dur // 30), 30.0, seed=1))
    r = sim.simulate(profile, hz, dur, seed=1, mag_field=field)
    dt = dt_from_t_us(r.t_us)
    raw = np.hstack([r.raw_accel, r.raw_gyro]).astype(np.int16)
    q6, _ = A.ahrs_q16_run(raw, dt, 2000, 16)
    from imuq._native import heading
    q9, _, _ = heading.Filter9("q16").run_si(r.gyro, r.accel, dt, r.mag)
    ts = float(np.median(np.diff(r.t_us))) / 1e6
    v = vqf.VQF(ts).updateBatch(np.ascontiguousarray(r.gyro), np.ascontiguousarray(r.accel),
                                np.ascontiguousarray(r.mag))
    return {"imuq6": ev.evaluate(q6 / 65536.0, r.truth_q), "imuq9": ev.evaluate(q9 / 65536.0, r.truth_q),
            "vqf6": ev.evaluate(np.asarray(v["quat6D"], np.float64), r.truth_q),
            "vqf9": ev.evaluate(np.asarray(v["quat9D"], np.float64), r.truth_q)}


@pytest.mark.parametrize("profile", list(RUNS))
def test_six_axis_inclination_no_worse_than_vqf(profile: str) -> None:
    s = _scores(profile)
    assert s["imuq6"]["inclination_rms_deg"] <= s["vqf6"]["inclination_rms_deg"], s


NOT_MET_9: dict = {}  # every profile meets VQF 9D (drone 7.95 vs 8.23 deg since the heading learns the vertical bias)


@pytest.mark.parametrize("profile", [pytest.param(p, marks=pytest.mark.xfail(strict=True, reason=NOT_MET_9[p]))
                                     if p in NOT_MET_9 else p for p in RUNS])
def test_nine_axis_total_no_worse_than_vqf(profile: str) -> None:
    s = _scores(profile)
    assert s["imuq9"]["unaligned_rms_deg"] <= s["vqf9"]["unaligned_rms_deg"], s
    assert s["imuq9"]["inclination_rms_deg"] <= s["vqf9"]["inclination_rms_deg"], s
