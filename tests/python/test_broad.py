"""The BROAD trials (bench/data/broad) as the host reads them: .csv.gz directly, the truth's nan rows and movement
column, the dataset's own scoring (checked against the peers' table of its README), and the file commands in
blocks giving what the in-memory API gives."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imuq import csvio, replay, rotation as rot
from imuq.eval import ErrorStats, broad_score, evaluate, evaluate_files, read_truth, scored_mask

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "bench" / "data" / "broad"
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
TRIALS = sorted(p.name[:-len(".imu.csv.gz")] for p in DATA.glob("*.imu.csv.gz"))


def imuq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True, env=ENV,
                          timeout=300)


def test_the_nine_trials_are_there_with_their_attribution() -> None:
    assert len(TRIALS) == 9
    for t in TRIALS:
        for kind in ("imu", "truth", "mag"):
            assert (DATA / f"{t}.{kind}.csv.gz").is_file()
    readme = (DATA / "README.md").read_text()
    assert "CC BY 4.0" in readme and "doi:10.3390/data6070072" in readme
    assert sum(p.stat().st_size for p in DATA.iterdir()) < 30e6


def test_truth_reader_gives_nan_rows_and_the_scored_mask() -> None:
    tr = read_truth(DATA / "16_undisturbed_fast_translation_B.truth.csv.gz")
    cols, _ = csvio.read_columns(DATA / "16_undisturbed_fast_translation_B.truth.csv.gz",
                                 ("t", "qw", "qx", "qy", "qz", "movement"), exact=False)
    finite = np.all(np.isfinite(tr.q), axis=1)
    assert tr.has_movement and np.array_equal(tr.scored, finite & (cols["movement"] == 1))
    assert 0 < tr.scored.sum() < len(tr)
    assert np.allclose(np.diff(tr.t), 0.0035)


def test_scored_mask_rules() -> None:
    q = np.array([[1.0, 0, 0, 0], [np.nan] * 4, [0.0, 0, 0, 0], [0, 1.0, 0, 0]])
    assert scored_mask(q).tolist() == [True, False, False, True]
    assert scored_mask(q, [1, 1, 1, 0]).tolist() == [True, False, False, False]


@settings(max_examples=100, deadline=None)
@given(psi=st.floats(-179, 179), tilt=st.floats(0, 30), seed=st.integers(0, 2**31))
def test_broad_score_follows_the_readme_definitions(psi: float, tilt: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    truth = rng.standard_normal((50, 4))
    truth /= np.linalg.norm(truth, axis=1, keepdims=True)
    horiz = np.array([1.0, 0.0, 0.0])
    est = rot.mul(rot.yaw(math.radians(psi)), rot.mul(rot.from_axis_angle(horiz, math.radians(tilt)), truth))
    truth[::7] = np.nan  # the optical system lost the body: not scored
    m = broad_score(est, truth)
    # a constant heading offset is removed exactly, an earth-frame tilt is the inclination and the total
    assert m["samples"] == np.isfinite(truth[:, 0]).sum()
    assert m["inclination_rms_deg"] == pytest.approx(tilt, abs=1e-6)
    assert m["total_rms_deg"] == pytest.approx(tilt, abs=1e-6)
    # the README's formulas, literally: e = q_est (x) q_true^-1, psi_bar circular mean, q_z(-psi_bar) (x) e
    ok = np.isfinite(truth[:, 0])
    e = rot.mul(est[ok], rot.conj(truth[ok]))
    ps = 2 * np.arctan2(e[:, 3], e[:, 0])
    pbar = math.atan2(np.sum(np.sin(ps)), np.sum(np.cos(ps)))
    a = rot.mul(rot.from_axis_angle(np.array([0, 0, 1.0]), -pbar), e)
    tot = 2 * np.arccos(np.clip(np.abs(a[:, 0]), 0, 1))
    inc = 2 * np.arccos(np.clip(np.sqrt(e[:, 0] ** 2 + e[:, 3] ** 2), 0, 1))
    assert m["total_rms_deg"] == pytest.approx(math.degrees(math.sqrt(np.mean(tot ** 2))), abs=1e-5)
    assert m["inclination_rms_deg"] == pytest.approx(math.degrees(math.sqrt(np.mean(inc ** 2))), abs=1e-5)
    assert m["heading_offset_deg"] == pytest.approx(math.degrees(-pbar), abs=1e-9)


def test_madgwick_scores_as_the_readme_table_says() -> None:
    """The peers' figures in the data README come from the same definitions: Madgwick of the ahrs package with
    its default gain on trial 01 is 0.72 / 4.21 there."""
    ahrs = pytest.importorskip("ahrs")  # the bench extra, installed by make test
    trial = "01_undisturbed_slow_rotation_A"
    d = csvio.read_imu_csv(DATA / f"{trial}.imu.csv.gz")
    tr = read_truth(DATA / f"{trial}.truth.csv.gz")
    assert np.array_equal(d.t, tr.t)
    q = ahrs.filters.Madgwick(gyr=d.gyro, acc=d.accel, frequency=1 / 0.0035).Q
    m = broad_score(q, tr.q, tr.scored)
    assert round(m["inclination_rms_deg"], 2) == 0.72 and round(m["total_rms_deg"], 2) == 4.21, m


def test_replay_eval_plot_read_the_gz_trials_directly(tmp_path: Path) -> None:
    trial = "25_disturbed_tapping_B"
    imu, truth = DATA / f"{trial}.imu.csv.gz", DATA / f"{trial}.truth.csv.gz"
    est = tmp_path / "est.csv"
    r = imuq("replay", str(imu), "-o", str(est))
    assert r.returncode == 0, r.stderr
    d = csvio.read_imu_csv(imu)
    q = replay.estimate(d.t, d.gyro, d.accel)
    assert np.array_equal(csvio.read_quat_csv(est).q, q)  # the file replay in blocks = one call in memory
    r = imuq("eval", str(est), str(truth), "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    tr = read_truth(truth)
    b = broad_score(q, tr.q, tr.scored)
    for k in ("inclination_rms_deg", "total_rms_deg", "heading_offset_deg", "samples"):
        assert m[f"broad_{k}"] == pytest.approx(b[k], abs=1e-9), k
    text = imuq("eval", str(est), str(truth)).stdout
    assert "dataset metrics" in text and f"{b['total_rms_deg']:.4f} deg  (mean heading removed" in text
    fin = np.all(np.isfinite(tr.q), axis=1)
    g = evaluate(q[fin], tr.q[fin])
    assert m["total_rms_deg"] == pytest.approx(g["total_rms_deg"], abs=1e-9)
    assert m["truth_not_finite_samples"] == (~fin).sum()
    r = imuq("plot", str(est), "-o", str(tmp_path / "p.png"), "--truth", str(truth))
    assert r.returncode == 0, r.stderr


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 3000), spill=st.integers(1, 4000), block=st.integers(1, 700), seed=st.integers(0, 99))
def test_error_stats_in_blocks_and_spilled_equal_evaluate(n: int, spill: int, block: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    truth = rng.standard_normal((n, 4))
    est = rot.mul(rot.yaw(rng.uniform(-3, 3)), rot.mul(rot.from_rotvec(rng.normal(scale=0.1, size=(n, 3))), truth))
    s = ErrorStats(spill_samples=spill)
    for i in range(0, n, block):
        s.add(est[i:i + block], truth[i:i + block])
    a, b = s.result(), evaluate(est, truth)
    s.close()
    for k in b:  # the offset is found to 1e-9 rad: what depends on it agrees to about 1e-7 deg
        assert a[k] == pytest.approx(b[k], abs=1e-6), k


def test_eval_files_in_small_blocks_equal_evaluate(tmp_path: Path, monkeypatch) -> None:
    rng = np.random.default_rng(1)
    n = 5000
    truth = rng.standard_normal((n, 4))
    est = rot.mul(rot.from_rotvec(rng.normal(scale=0.05, size=(n, 3))), truth)
    t = np.arange(n) * 0.001
    csvio.write_quat_csv(tmp_path / "t.csv", t, truth)
    csvio.write_quat_csv(tmp_path / "e.csv", t[::3], est[::3])  # every third: matched by timestamp
    monkeypatch.setattr(csvio, "BLOCK_BYTES", 2000)
    r = evaluate_files(tmp_path / "e.csv", tmp_path / "t.csv", skip_s=0.5)
    keep = t[::3] >= 0.5
    m = evaluate(est[::3][keep], truth[::3][keep])
    assert r.matched == keep.sum() and r.unmatched == 0
    for k in m:
        assert r.metrics[k] == pytest.approx(m[k], abs=1e-9), k


def test_decimate_gives_block_means_scored_at_each_block_end() -> None:
    """bench/broad.py --decimate K: the sensor at 1/K of the rate (means of K samples), truth at the block's last
    sample; the trailing partial block is dropped."""
    sys.path.insert(0, str(ROOT / "bench"))
    import broad
    tr = broad.load(TRIALS[0])
    d = broad.decimate(tr, 3)
    n = len(tr) // 3
    assert len(d) == n and len(d.truth) == n
    assert np.array_equal(d.t_us, tr.t_us[2:3 * n:3])
    np.testing.assert_allclose(d.gyro[5], tr.gyro[15:18].mean(axis=0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(d.accel[-1], tr.accel[3 * n - 3:3 * n].mean(axis=0), rtol=0, atol=1e-12)
    assert np.array_equal(d.truth.scored, tr.truth.scored[2:3 * n:3])
    assert abs(d.rate_hz - tr.rate_hz / 3) < 0.01


def test_gyro_bias_option_adds_the_bias_and_refuses_bad_values() -> None:
    """bench/broad.py --gyro-bias-dps: an uncalibrated sensor (make bench-broad runs 3,-2,1.5)."""
    sys.path.insert(0, str(ROOT / "bench"))
    import broad
    seen = {}

    def spy(tr: "broad.Trial") -> np.ndarray:
        seen["gyro"] = tr.gyro.copy()
        return np.tile([1.0, 0.0, 0.0, 0.0], (len(tr), 1))

    broad.FILTERS["spy"] = ("spy", spy)
    try:
        broad.run(["spy"], TRIALS[:1], gyro_bias=np.radians([3.0, -2.0, 1.5]))
    finally:
        del broad.FILTERS["spy"]
    plain = broad.load(TRIALS[0]).gyro
    np.testing.assert_allclose(seen["gyro"] - plain, np.tile(np.radians([3.0, -2.0, 1.5]), (len(plain), 1)),
                               rtol=0, atol=1e-12)
    for bad in ("3,x", "1,2", "nan,0,0", "200,0,0"):
        with pytest.raises(SystemExit) as e:
            broad.main(["--gyro-bias-dps", bad, "--filters", "q16"])
        assert e.value.code == 2
