"""Truth of the firmware's simulated IMU (firmware/sim/profiles.json), in float64.

The QEMU boards' MPU-6050 model (firmware/sim/mpu6050_model.c) takes one physics step per 1 ms board tick: the body
rate of the current segment (millidegrees/s, chip = body axes) held for 1 ms, rotating body->earth by right
multiplication, q_{k} = q_{k-1} * exp(omega dt / 2). Segments repeat after the last. The sample stamped t_us by
the firmware was taken after t_us / 1000 steps (the board's microsecond clock is the tick count x 1000). A reset of
the board does not reset the model (it is kept in .noinit RAM, docs/FIRMWARE.md): after one, the boot prints
`qemu-sim: reset; model ms S` on QEMU's stderr and the sample stamped t_us is the one after S + t_us / 1000 steps,
so its truth is truth(profile, S * 1000 + t_us). The initial
attitude is the profile's q0, normalised and rounded to Q2.30 as the firmware's header has it
(scripts/gen_sim_profile.py). Here each segment is applied in closed form, so the only difference from the model
is the model's own Q2.30 rounding (< 1e-6 rad over minutes).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import rotation as rot

PROFILES_JSON = Path(__file__).resolve().parents[2] / "firmware" / "sim" / "profiles.json"


@dataclass(frozen=True)
class FwProfile:
    name: str
    q0: Tuple[float, float, float, float]
    segments: Tuple[Tuple[int, int, int, int], ...]  # (dur_ms, rate x, y, z in mdps)
    gyro_bias_mdps: Tuple[int, int, int]

    @property
    def period_ms(self) -> int:
        return sum(s[0] for s in self.segments)


def _q30(v: float) -> int:
    s = -1 if v < 0 else 1
    return s * int(math.floor(abs(v) * (1 << 30) + 0.5))


def load(name: str, path: Optional[Path] = None) -> FwProfile:
    """The profile `name` ("test", "drone", ...) of profiles.json."""
    with open(path or PROFILES_JSON, encoding="utf-8") as f:
        profiles = json.load(f)["profiles"]
    if name not in profiles:
        raise KeyError(f"no firmware profile {name!r} (have: {', '.join(profiles)})")
    p = profiles[name]
    n = math.sqrt(sum(c * c for c in p["q0"]))
    q0 = tuple(_q30(c / n) / (1 << 30) for c in p["q0"])
    segs = tuple(tuple(int(v) for v in s) for s in p["segments"])
    return FwProfile(name, q0, segs, tuple(p["gyro_bias_mdps"]))  # type: ignore[arg-type]


def _step_quat(rate_mdps: Sequence[int], ms: int) -> np.ndarray:
    w = np.radians(np.asarray(rate_mdps, dtype=np.float64) / 1000.0)
    return rot.from_rotvec(w * (ms / 1000.0))


def truth(profile: FwProfile, t_us: np.ndarray) -> np.ndarray:
    """(N, 4) body->earth truth w, x, y, z at the firmware timestamps t_us (multiples of 1000)."""
    t_us = np.asarray(t_us, dtype=np.int64)
    if np.any(t_us % 1000 != 0):
        raise ValueError("firmware sample timestamps are whole milliseconds on the QEMU boards")
    steps = t_us // 1000
    order = np.argsort(steps, kind="stable")
    out = np.empty((len(steps), 4))
    q = np.array(profile.q0, dtype=np.float64)
    done = 0          # steps applied to q
    seg = 0
    seg_used = 0      # steps of segment `seg` already applied
    for i in order:
        target = int(steps[i])
        while done < target:
            dur, *rate = profile.segments[seg]
            n = min(dur - seg_used, target - done)
            q = rot.mul(q, _step_quat(rate, n))
            done += n
            seg_used += n
            if seg_used == dur:
                seg = (seg + 1) % len(profile.segments)
                seg_used = 0
        out[i] = q
    return rot.normalize(out)


def segments_at(profile: FwProfile, t_us: np.ndarray) -> List[int]:
    """Index of the segment whose rate the sample stamped t_us reports (the step that ended at t_us)."""
    bounds = np.cumsum([s[0] for s in profile.segments])
    res = []
    for t in np.asarray(t_us, dtype=np.int64):
        k = (int(t) // 1000 - 1) % profile.period_ms
        res.append(int(np.searchsorted(bounds, k, side="right")))
    return res
