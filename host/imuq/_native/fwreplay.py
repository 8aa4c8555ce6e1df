"""Binding for replaying a firmware stream through the host build of the filter (libimuq.so), call for call.

The firmware (firmware/app/app.c) runs ahrs_q16_init with default settings, then per sample ahrs_q16_update_raw
with dt = difference of consecutive timestamps (the first sample: one nominal sample period), and brackets gyro-bias
calibrations with ahrs_q16_calibrate_start (right before a sample) and ahrs_q16_calibrate_finish (right after one).
`replay_q16` does exactly the same in C through the library's batch function ahrs_q16_run on an opaque state buffer
sized by ahrs_q16_state_size, so its results are bit-identical to the device's when the library is the same.
"""
from __future__ import annotations

import ctypes
from ctypes import c_int32, c_void_p
from typing import Dict, List, Sequence, Tuple

import numpy as np

from . import ahrs as ahrs_binding

_bound = False


class Vec3Q16(ctypes.Structure):
    _fields_ = [("x", c_int32), ("y", c_int32), ("z", c_int32)]


def _c() -> ctypes.CDLL:
    """The library with imuq._native.ahrs's declarations (state size, init, batch run: one set of argtypes per
    function for the whole process) plus the calibration and bias calls this module adds."""
    global _bound
    c = ahrs_binding._c()
    if not _bound:
        c.ahrs_q16_calibrate_start.restype = None
        c.ahrs_q16_calibrate_start.argtypes = [c_void_p]
        c.ahrs_q16_calibrate_finish.restype = c_int32
        c.ahrs_q16_calibrate_finish.argtypes = [c_void_p]
        c.ahrs_q16_get_bias.restype = Vec3Q16
        c.ahrs_q16_get_bias.argtypes = [c_void_p]
        c.ahrs_q16_set_bias.restype = None
        c.ahrs_q16_set_bias.argtypes = [c_void_p, Vec3Q16]
        _bound = True
    return c


def replay_q16(raw: np.ndarray, dt_us: np.ndarray, gyro_fs: int, accel_fs: int,
               calibrations: Sequence[Tuple[int, int, bool]] = ()) -> Tuple[np.ndarray, np.ndarray, List[int]]:
    """Runs the Q16 filter over raw (N, 6) int16 counts ax, ay, az, gx, gy, gz with dt_us (N,).

    calibrations: (first, last, restored) per calibration window: start before sample `first`, finish after
    sample `last`; restored: the device found it had moved (accelerometer span) and put back the bias it had read
    before the start (ahrs_q16_get_bias / ahrs_q16_set_bias). In order, not overlapping. Returns (Q16 quaternions (N, 4) int32, flags (N,) uint32, the
    calibrate_finish results)."""
    c = _c()
    raw = np.ascontiguousarray(raw, dtype=np.int16).reshape(-1, 6)
    dt = np.ascontiguousarray(dt_us, dtype=np.uint32)
    n = len(raw)
    if len(dt) != n:
        raise ValueError("raw and dt_us differ in length")
    q = np.zeros((n, 4), dtype=np.int32)
    flags = np.zeros(n, dtype=np.uint32)
    state = ctypes.create_string_buffer(c.ahrs_q16_state_size())
    c.ahrs_q16_init(state, None, gyro_fs, accel_fs)
    events: Dict[int, List[str]] = {}
    restore_at: Dict[int, bool] = {}
    for first, last, restored in calibrations:
        events.setdefault(first, []).append("start")
        events.setdefault(last + 1, []).append("finish")
        restore_at[last + 1] = restored
    saved = Vec3Q16()
    cuts = sorted(set(k for k in events if 0 <= k <= n) | {0, n})
    results: List[int] = []

    def finish(k: int) -> None:
        r = int(c.ahrs_q16_calibrate_finish(state))
        if restore_at[k]:
            c.ahrs_q16_set_bias(state, saved)
            r = -3  # AHRS_CAL_MOVED
        results.append(r)

    def run(a: int, b: int) -> None:
        if b <= a:
            return
        c.ahrs_q16_run(state, raw[a:b], dt[a:b], b - a, q[a:b], flags[a:b])  # row slices: C-contiguous

    for a, b in zip(cuts[:-1], cuts[1:]):
        for ev in sorted(events.get(a, []), key=lambda e: e != "finish"):  # a finish before a start at one index
            if ev == "finish":
                finish(a)
            else:
                saved = c.ahrs_q16_get_bias(state)
                c.ahrs_q16_calibrate_start(state)
        run(a, b)
    if "finish" in events.get(n, []):
        finish(n)
    return q, flags, results
