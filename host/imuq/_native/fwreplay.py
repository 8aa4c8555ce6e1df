"""Binding for replaying a firmware stream through the host build of the filter (libimuq.so), call for call.

The firmware (firmware/app/app.c) runs imuq_ahrs_init_q16 with the default settings and its ranges, then per sample
imuq_ahrs_update_raw_q16 with dt = difference of consecutive timestamps (the first sample: one nominal sample
period), and brackets gyro-bias calibrations with imuq_ahrs_calibrate_start_q16 (right before a sample) and
imuq_ahrs_calibrate_finish_q16 (right after one). `replay_q16` does exactly the same in C through the library's
batch function on an opaque state (imuq._native.ahrs.Filter), so its results are bit-identical to the device's when
the library is the same.
"""
from __future__ import annotations

import ctypes
from ctypes import c_int16, c_int32, c_uint32, c_void_p
from typing import TYPE_CHECKING, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .ahrs import GYRO_RANGES_DPS, ACCEL_RANGES_G, Filter

if TYPE_CHECKING:
    from . import heading


class _RawT(ctypes.Structure):  # imuq_raw_t (imuq/sensor.h)
    _fields_ = [("ax", c_int16), ("ay", c_int16), ("az", c_int16), ("gx", c_int16), ("gy", c_int16),
                ("gz", c_int16)]


class _Vec3T(ctypes.Structure):  # imuq_vec3_q16_t
    _fields_ = [("x", c_int32), ("y", c_int32), ("z", c_int32)]


class _QuatT(ctypes.Structure):  # imuq_quat_q16_t
    _fields_ = [("w", c_int32), ("x", c_int32), ("y", c_int32), ("z", c_int32)]


class DeviceFilter:
    """The firmware's Q16 filter for one boot, fed block by block (a raw log read in blocks): run() continues
    where the last block ended; calibrate_start() right before a sample, calibrate_finish() right after one (the
    library refuses a window in which the sensor moved and keeps the bias)."""

    def __init__(self, gyro_fs: int, accel_fs: int) -> None:
        self.filter = Filter("q16", GYRO_RANGES_DPS[gyro_fs], ACCEL_RANGES_G[accel_fs])
        self.calibrating = False

    def run(self, raw: np.ndarray, dt_us: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        raw = np.ascontiguousarray(raw, dtype=np.int16).reshape(-1, 6)
        dt = np.ascontiguousarray(dt_us, dtype=np.uint32)
        if len(dt) != len(raw):
            raise ValueError("raw and dt_us differ in length")
        return self.filter.run_raw(raw, dt)

    def calibrate_start(self) -> None:
        self.filter.calibrate_start()
        self.calibrating = True

    def calibrate_finish(self) -> int:
        self.calibrating = False
        return self.filter.calibrate_finish()


def replay_q16(raw: np.ndarray, dt_us: np.ndarray, gyro_fs: int, accel_fs: int,
               calibrations: Sequence[Tuple[int, int]] = ()) -> Tuple[np.ndarray, np.ndarray, List[int]]:
    """Runs the Q16 filter over raw (N, 6) int16 counts ax, ay, az, gx, gy, gz with dt_us (N,); gyro_fs/accel_fs:
    the FS_SEL / AFS_SEL fields of the device's HELLO.

    calibrations: (first, last) per calibration window: start before sample `first`, finish after sample `last`
    (in order, not overlapping; the library refuses a window in which the sensor moved and keeps the bias). Returns
    (Q16 quaternions (N, 4) int32, flags (N,) uint32, the calibrate_finish results)."""
    raw = np.ascontiguousarray(raw, dtype=np.int16).reshape(-1, 6)
    dt = np.ascontiguousarray(dt_us, dtype=np.uint32)
    n = len(raw)
    if len(dt) != n:
        raise ValueError("raw and dt_us differ in length")
    filt = Filter("q16", GYRO_RANGES_DPS[gyro_fs], ACCEL_RANGES_G[accel_fs])
    q = np.zeros((n, 4), dtype=np.int32)
    flags = np.zeros(n, dtype=np.uint32)
    events: Dict[int, List[str]] = {}
    for first, last in calibrations:
        events.setdefault(first, []).append("start")
        events.setdefault(last + 1, []).append("finish")
    cuts = sorted(set(k for k in events if 0 <= k <= n) | {0, n})
    results: List[int] = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        for ev in sorted(events.get(a, []), key=lambda e: e != "finish"):  # a finish before a start at one index
            if ev == "finish":
                results.append(filt.calibrate_finish())
            else:
                filt.calibrate_start()
        if b > a:
            q[a:b], flags[a:b] = filt.run_raw(raw[a:b], dt[a:b])
    if "finish" in events.get(n, []):
        results.append(filt.calibrate_finish())
    return q, flags, results


_PER_SAMPLE: Dict[str, ctypes.CDLL] = {}


def _per_sample_lib(L: ctypes.CDLL) -> ctypes.CDLL:
    """Our own handle on the library (its function objects, and so their argtypes, apart from the other bindings')."""
    name = str(L._name)
    if name not in _PER_SAMPLE:
        _PER_SAMPLE[name] = ctypes.CDLL(name)
    return _PER_SAMPLE[name]


class DeviceFilter9:
    """The firmware's 9-axis Q16 filter for one boot (firmware/app/app.c with a magnetometer), call for call: per
    sample imuq_ahrs_update_raw_q16; where the device gave the heading filter a reading (RAW mag_flags NEW), the
    counts converted and calibrated as the device does (imuq_mag_counts_to_ut_q16, imuq_magcal_apply_q16) and
    imuq_heading_update_q16 with dt = the time since the previous reading it was given (0 on the first); the
    9-axis attitude imuq_heading_get_quat_q16 after each sample. Fed block by block (run continues where the last
    block ended); calibrate_start / calibrate_finish as DeviceFilter."""

    def __init__(self, gyro_fs: int, accel_fs: int, mag_scale: Tuple[int, int], cal: "heading.MagCal") -> None:
        from . import heading
        self.f9 = heading.Filter9("q16", GYRO_RANGES_DPS[gyro_fs], ACCEL_RANGES_G[accel_fs])
        self.scale = (int(mag_scale[0]), int(mag_scale[1]))
        self.cal = cal
        self.calibrating = False
        self.last_mag_t: Optional[int] = None  # time of the last reading given to the heading filter
        self.t = 0  # time of the last sample run (the block's times continue from it)
        L = _per_sample_lib(self.f9.L)
        if not getattr(L, "_imuq_fwreplay9", False):
            L.imuq_ahrs_update_raw_q16.argtypes = [c_void_p, _RawT, c_uint32]
            L.imuq_ahrs_update_raw_q16.restype = c_uint32
            L.imuq_heading_update_q16.argtypes = [c_void_p, c_void_p, _Vec3T, c_uint32]
            L.imuq_heading_update_q16.restype = c_uint32
            L.imuq_heading_get_quat_q16.argtypes = [c_void_p, c_void_p]
            L.imuq_heading_get_quat_q16.restype = _QuatT
            setattr(L, "_imuq_fwreplay9", True)
        self.L = L

    def run(self, raw: np.ndarray, dt_us: np.ndarray, t_us: np.ndarray, mag_counts: np.ndarray,
            mag_new: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(9-axis Q16 quaternions (N, 4) int32, heading flags after each sample (N,) uint32)."""
        from . import heading
        raw = np.ascontiguousarray(raw, dtype=np.int16).reshape(-1, 6)
        n = len(raw)
        ut = heading.mag_counts_to_ut(np.asarray(mag_counts, np.int16).reshape(n, 3), self.scale, self.cal, "q16")
        out = np.zeros((n, 4), np.int32)
        hflags = np.zeros(n, np.uint32)
        L, f, h = self.L, self.f9.six.state, self.f9.state
        hf = 0
        for i in range(n):
            r = raw[i]
            L.imuq_ahrs_update_raw_q16(f, _RawT(*(int(v) for v in r)), int(dt_us[i]))
            if mag_new[i]:
                t = int(t_us[i])
                dt = 0 if self.last_mag_t is None else (t - self.last_mag_t) & 0xFFFFFFFF
                self.last_mag_t = t
                hf = L.imuq_heading_update_q16(h, f, _Vec3T(*(int(v) for v in ut[i])), dt)
            q = L.imuq_heading_get_quat_q16(h, f)
            out[i] = (q.w, q.x, q.y, q.z)
            hflags[i] = hf
        return out, hflags

    def calibrate_start(self) -> None:
        self.f9.six.calibrate_start()
        self.calibrating = True

    def calibrate_finish(self) -> int:
        self.calibrating = False
        return int(self.f9.six.calibrate_finish())
