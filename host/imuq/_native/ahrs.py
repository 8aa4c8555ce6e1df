"""Binding of the filter modules (sensor, integrate_{q16,f32}, ahrs_{q16,f32}) of libimuq.so.

Filter states are opaque buffers sized by the library itself (imuq_ahrs_state_size_*); Python never hardcodes
their layout. The settings struct (imuq_ahrs_settings_t, integer units, shared by both arithmetics) is mirrored and
its size checked against imuq_ahrs_settings_size at load. Every batch function runs the whole loop in C over numpy
arrays; `Filter` is one filter fed sample by sample (the Linux-board path and the firmware replay).
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_float, c_int, c_int32, c_size_t, c_uint32, c_void_p
from typing import Optional, Tuple

import numpy as np
from numpy.ctypeslib import ndpointer

from . import Signatures, declared

GYRO_RANGES_DPS = (250, 500, 1000, 2000)   # index = FS_SEL = imuq_gyro_range_t
ACCEL_RANGES_G = (2, 4, 8, 16)             # index = AFS_SEL = imuq_accel_range_t
G = 9.80665                                # m/s^2 per g (sensor.h IMUQ_GRAVITY_MS2)
RATE25_ONE = 1 << 25                       # rate25: rad/s x 2^25

FLAG_NAMES = {
    0x0001: "INITIALISED", 0x0002: "STARTUP", 0x0004: "RECOVERING", 0x0008: "AT_REST", 0x0010: "CALIBRATING",
    0x0020: "ACCEL_REJECTED", 0x0040: "ACCEL_ZERO", 0x0080: "GYRO_SATURATED", 0x0100: "DT_ZERO",
    0x0200: "DT_CLAMPED", 0x0400: "BAD_INPUT", 0x0800: "ACCEL_MOVING", 0x1000: "BIAS_LIMIT",
}
FLAG = {name: bit for bit, name in FLAG_NAMES.items()}
CAL_RESULTS = {-1: "not started", -2: "too few samples", -3: "moved"}

SETTINGS_FIELDS = ("tau_acc_us", "tau_rest_us", "bias_sigma_init_mdps", "bias_sigma_motion_mdps",
                   "bias_sigma_rest_mdps", "bias_walk_mdps", "bias_max_mdps", "motion_clip_mdps",
                   "scale_sigma_init_ppm", "scale_walk_ppm", "scale_max_ppm", "rest_gyro_mdps", "rest_accel_mg",
                   "rest_time_us", "rest_filter_us", "recovery_us", "inclination_period_us",
                   "estimator_period_us", "dt_max_us")


class QuatQ16(ctypes.Structure):
    _fields_ = [("w", c_int32), ("x", c_int32), ("y", c_int32), ("z", c_int32)]


class QuatF32(ctypes.Structure):
    _fields_ = [("w", c_float), ("x", c_float), ("y", c_float), ("z", c_float)]


class Vec3Q16(ctypes.Structure):
    _fields_ = [("x", c_int32), ("y", c_int32), ("z", c_int32)]


class Vec3F32(ctypes.Structure):
    _fields_ = [("x", c_float), ("y", c_float), ("z", c_float)]


class Settings(ctypes.Structure):
    """Mirror of imuq_ahrs_settings_t (lib/include/imuq/ahrs.h): the ranges, then integer-unit settings."""
    _fields_ = [("gyro_range", c_int), ("accel_range", c_int)] + [(n, c_uint32) for n in SETTINGS_FIELDS]


def _signatures() -> Signatures:
    i16 = ndpointer(np.int16, flags="C_CONTIGUOUS")
    i32 = ndpointer(np.int32, flags="C_CONTIGUOUS")
    u32 = ndpointer(np.uint32, flags="C_CONTIGUOUS")
    f32 = ndpointer(np.float32, flags="C_CONTIGUOUS")
    sigs = {
        "imuq_gyro_range_dps": ([c_int], c_uint32),
        "imuq_gyro_lsb_per_dps_x10": ([c_int], c_uint32),
        "imuq_accel_lsb_per_g": ([c_int], c_uint32),
        "imuq_gyro_scale": ([c_int], c_int32),
        "imuq_gyro_to_rate25": ([ctypes.c_int16, c_int], c_int32),
        "imuq_integrate_state_size_q16": ([], c_size_t),
        "imuq_integrate_state_size_f32": ([], c_size_t),
        "imuq_integrate_init_q16": ([c_void_p, QuatQ16], None),
        "imuq_integrate_run_q16": ([c_void_p, i32, u32, c_size_t, i32], c_size_t),
        "imuq_integrate_init_f32": ([c_void_p, QuatF32], None),
        "imuq_integrate_run_f32": ([c_void_p, f32, u32, c_size_t, f32], c_size_t),
        "imuq_ahrs_settings_size": ([], c_size_t),
        "imuq_ahrs_settings_default": ([POINTER(Settings)], None),
    }
    for arith, real in (("q16", i32), ("f32", f32)):
        sigs.update({
            f"imuq_ahrs_state_size_{arith}": ([], c_size_t),
            f"imuq_ahrs_init_{arith}": ([c_void_p, POINTER(Settings)], None),
            f"imuq_ahrs_run_{arith}": ([c_void_p, real, u32, c_size_t, real, u32], c_size_t),
            f"imuq_ahrs_run_raw_{arith}": ([c_void_p, i16, u32, c_size_t, real, u32], c_size_t),
            f"imuq_ahrs_calibrate_start_{arith}": ([c_void_p], None),
            f"imuq_ahrs_calibrate_finish_{arith}": ([c_void_p], c_int32),
            f"imuq_ahrs_get_flags_{arith}": ([c_void_p], c_uint32),
        })
    sigs.update({
        "imuq_ahrs_get_bias_q16": ([c_void_p], Vec3Q16), "imuq_ahrs_set_bias_q16": ([c_void_p, Vec3Q16], None),
        "imuq_ahrs_get_scale_q16": ([c_void_p], Vec3Q16),
        "imuq_ahrs_get_bias_f32": ([c_void_p], Vec3F32), "imuq_ahrs_set_bias_f32": ([c_void_p, Vec3F32], None),
        "imuq_ahrs_get_scale_f32": ([c_void_p], Vec3F32),
    })
    return sigs


def _c() -> ctypes.CDLL:
    return declared("ahrs", _signatures, "imuq_ahrs_settings_size", Settings)


def gyro_range_index(dps: int) -> int:
    if dps not in GYRO_RANGES_DPS:
        raise ValueError(f"gyro range must be one of {GYRO_RANGES_DPS} dps, not {dps}")
    return GYRO_RANGES_DPS.index(dps)


def accel_range_index(g: int) -> int:
    if g not in ACCEL_RANGES_G:
        raise ValueError(f"accel range must be one of {ACCEL_RANGES_G} g, not {g}")
    return ACCEL_RANGES_G.index(g)


def gyro_lsb_per_dps(dps: int) -> float:
    """Counts per deg/s of the range: the datasheet sensitivity the library uses (131 .. 16.4, as imuq.sim)."""
    return _c().imuq_gyro_lsb_per_dps_x10(gyro_range_index(dps)) / 10.0


def accel_lsb_per_g(g: int) -> int:
    return int(_c().imuq_accel_lsb_per_g(accel_range_index(g)))


def gyro_scale(dps: int) -> int:
    """rad/s per count x 2^40 (the integer path's conversion scale)."""
    return int(_c().imuq_gyro_scale(gyro_range_index(dps)))


def gyro_to_rate25(counts: int, dps: int) -> int:
    return int(_c().imuq_gyro_to_rate25(counts, gyro_range_index(dps)))


def default_settings(gyro_range_dps: int = 2000, accel_range_g: int = 16, **overrides: int) -> Settings:
    """The library's defaults (imuq_ahrs_settings_default) with the ranges and any named field overridden."""
    s = Settings()
    _c().imuq_ahrs_settings_default(ctypes.byref(s))
    s.gyro_range = gyro_range_index(gyro_range_dps)
    s.accel_range = accel_range_index(accel_range_g)
    for k, v in overrides.items():
        if k not in SETTINGS_FIELDS:
            raise ValueError(f"unknown filter setting {k!r} (known: {', '.join(SETTINGS_FIELDS)})")
        setattr(s, k, int(v))
    return s


def _arr(a: np.ndarray, dtype: type, cols: Optional[int] = None) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=dtype)
    if cols is not None and (out.ndim != 2 or out.shape[1] != cols):
        raise ValueError(f"expected an (N, {cols}) array, got shape {out.shape}")
    return out


class Integrator:
    """One imuq_integrate_<arith> integrator (from q0), fed by batches of any length: each run() continues where
    the previous batch ended, so batches give exactly what one call over their concatenation gives."""

    def __init__(self, arith: str = "q16", q0: Optional[Tuple[float, float, float, float]] = None) -> None:
        if arith not in ("q16", "f32"):
            raise ValueError(f"arith must be q16 or f32, not {arith!r}")
        self.arith = arith
        self.L = _c()
        self._dtype = np.int32 if arith == "q16" else np.float32
        start = q0 if q0 is not None else ((65536, 0, 0, 0) if arith == "q16" else (1.0, 0.0, 0.0, 0.0))
        self.state = ctypes.create_string_buffer(getattr(self.L, f"imuq_integrate_state_size_{arith}")())
        getattr(self.L, f"imuq_integrate_init_{arith}")(self.state, (QuatQ16 if arith == "q16" else QuatF32)(*start))

    def run(self, rate: np.ndarray, dt_us: np.ndarray) -> np.ndarray:
        """rates (N,3): rad/s x 2^25 int32 (q16) or rad/s float32 (f32); (N,4) quaternions, Q16 int32 / float32."""
        r = _arr(rate, self._dtype, 3)
        d = _arr(dt_us, np.uint32)
        if len(d) != len(r):
            raise ValueError(f"{len(r)} samples but {len(d)} dt values")
        out = np.zeros((len(r), 4), self._dtype)
        getattr(self.L, f"imuq_integrate_run_{self.arith}")(self.state, r, d, len(r), out)
        return out


def imuq_integrate_run_q16(rate25: np.ndarray, dt_us: np.ndarray, q0: Tuple[int, int, int, int] = (65536, 0, 0, 0)
                           ) -> np.ndarray:
    """Q16 integrator over rates (N,3) in rad/s x 2^25 and dt_us (N,): (N,4) int32 Q16 quaternions."""
    return Integrator("q16", q0).run(rate25, dt_us)


def imuq_integrate_run_f32(rate: np.ndarray, dt_us: np.ndarray, q0: Tuple[float, float, float, float] = (1, 0, 0, 0)
                           ) -> np.ndarray:
    """Float integrator over rates (N,3) rad/s and dt_us (N,): (N,4) float32 quaternions."""
    return Integrator("f32", q0).run(rate, dt_us)


class Filter:
    """One imuq_ahrs_<arith> filter (fresh: identity, not initialised), fed by batches of any length."""

    def __init__(self, arith: str = "q16", gyro_range_dps: int = 2000, accel_range_g: int = 16,
                 settings: Optional[Settings] = None) -> None:
        if arith not in ("q16", "f32"):
            raise ValueError(f"arith must be q16 or f32, not {arith!r}")
        self.arith = arith
        self.L = _c()
        s = settings if settings is not None else default_settings(gyro_range_dps, accel_range_g)
        if settings is not None:
            s.gyro_range, s.accel_range = gyro_range_index(gyro_range_dps), accel_range_index(accel_range_g)
        self.state = ctypes.create_string_buffer(getattr(self.L, f"imuq_ahrs_state_size_{arith}")())
        getattr(self.L, f"imuq_ahrs_init_{arith}")(self.state, ctypes.byref(s))
        self._out = np.int32 if arith == "q16" else np.float32

    def _fn(self, name: str):  # type: ignore[no-untyped-def]
        return getattr(self.L, f"imuq_ahrs_{name}_{self.arith}")

    def run_raw(self, raw: np.ndarray, dt_us: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(N,6) int16 counts ax,ay,az,gx,gy,gz: (quaternions (N,4): Q16 int32 or float32, flags (N,))."""
        x = _arr(raw, np.int16, 6)
        d = _arr(dt_us, np.uint32)
        out = np.zeros((len(x), 4), self._out)
        flags = np.zeros(len(x), np.uint32)
        self._fn("run_raw")(self.state, x, d, len(x), out, flags)
        return out, flags

    def run_si(self, gyro: np.ndarray, accel: np.ndarray, dt_us: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """gyro (N,3) rad/s, accel (N,3) m/s^2 through the sensor-agnostic entry: the Q16 path at full precision
        (rate25 and Q16 g, rounded to nearest and saturated), the float path in float."""
        g = np.asarray(gyro, np.float64).reshape(-1, 3)
        a = np.asarray(accel, np.float64).reshape(-1, 3) / G
        if self.arith == "q16":
            lim = float(2**31 - 1)
            x = np.hstack([np.clip(np.rint(g * RATE25_ONE), -lim, lim), np.clip(np.rint(a * 65536.0), -lim, lim)])
            x = _arr(x, np.int32, 6)
        else:
            x = _arr(np.hstack([g, a]), np.float32, 6)
        d = _arr(dt_us, np.uint32)
        out = np.zeros((len(x), 4), self._out)
        flags = np.zeros(len(x), np.uint32)
        self._fn("run")(self.state, x, d, len(x), out, flags)
        return out, flags

    def calibrate_start(self) -> None:
        self._fn("calibrate_start")(self.state)

    def calibrate_finish(self) -> int:
        return int(self._fn("calibrate_finish")(self.state))

    @property
    def flags(self) -> int:
        return int(self._fn("get_flags")(self.state))

    def bias(self) -> Tuple[float, float, float]:
        """rad/s"""
        b = self._fn("get_bias")(self.state)
        k = 1.0 / 65536.0 if self.arith == "q16" else 1.0
        return (b.x * k, b.y * k, b.z * k)

    def scale(self) -> Tuple[float, float, float]:
        """gyro scale correction (rate x (1 + s))"""
        s = self._fn("get_scale")(self.state)
        k = 1.0 / 65536.0 if self.arith == "q16" else 1.0
        return (s.x * k, s.y * k, s.z * k)


def ahrs_q16_run(raw: np.ndarray, dt_us: np.ndarray, gyro_range_dps: int = 2000, accel_range_g: int = 16,
                 settings: Optional[Settings] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Q16 filter over raw counts (N,6) ax,ay,az,gx,gy,gz: (Q16 quaternions (N,4) int32, flags (N,) uint32)."""
    return Filter("q16", gyro_range_dps, accel_range_g, settings).run_raw(raw, dt_us)


def ahrs_f32_run(raw: np.ndarray, dt_us: np.ndarray, gyro_range_dps: int = 2000, accel_range_g: int = 16,
                 settings: Optional[Settings] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Float filter over raw counts (N,6): (quaternions (N,4) float32, flags (N,))."""
    return Filter("f32", gyro_range_dps, accel_range_g, settings).run_raw(raw, dt_us)


def ahrs_q16_run_si(gyro: np.ndarray, accel: np.ndarray, dt_us: np.ndarray, gyro_range_dps: int = 2000,
                    accel_range_g: int = 16, settings: Optional[Settings] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Q16 filter at full precision over SI samples: gyro (N,3) rad/s, accel (N,3) m/s^2 (the range sets only the
    gyro saturation threshold): (Q16 quaternions (N,4) int32, flags)."""
    return Filter("q16", gyro_range_dps, accel_range_g, settings).run_si(gyro, accel, dt_us)


def ahrs_f32_run_si(gyro: np.ndarray, accel: np.ndarray, dt_us: np.ndarray, gyro_range_dps: int = 2000,
                    accel_range_g: int = 16, settings: Optional[Settings] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Float filter over SI samples: gyro (N,3) rad/s, accel (N,3) m/s^2."""
    return Filter("f32", gyro_range_dps, accel_range_g, settings).run_si(gyro, accel, dt_us)
