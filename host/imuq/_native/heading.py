"""Binding of the 9-axis modules (heading_{q16,f32}, magcal) of libimuq.so.

A `Filter9` is a 6-axis filter (imuq._native.ahrs.Filter) with its heading state beside it, fed by batches in C:
`run_si` (gyro, accelerometer and magnetometer in SI units and uT) and `run_raw` (sensor counts, the magnetometer
converted and calibrated in C exactly as the firmware does). The heading settings struct (imuq_heading_settings_t)
is mirrored and its size checked at load; the states are opaque buffers sized by the library.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_float, c_int32, c_size_t, c_uint32, c_void_p
from dataclasses import dataclass, field
from typing import Optional, Sequence, Tuple

import numpy as np
from numpy.ctypeslib import ndpointer

from . import Signatures, ahrs, declared

FLAG_NAMES = {0x0001: "VALID", 0x0002: "DISTURBED", 0x0004: "NEW_FIELD", 0x0008: "REJECTED", 0x0010: "DT_CLAMPED"}
FLAG = {name: bit for bit, name in FLAG_NAMES.items()}
MAG_MAX_UT = 4096  # IMUQ_HEADING_MAG_MAX_UT

SETTINGS_FIELDS = ("tau_mag_us", "current_tau_us", "ref_tau_us", "norm_tol_pct", "dip_tol_mdeg", "undisturbed_us",
                   "new_field_us", "new_field_first_us", "new_field_rate_mdps", "heading_tol_mdeg")


class HeadingSettings(ctypes.Structure):
    """Mirror of imuq_heading_settings_t (lib/include/imuq/heading.h)."""
    _fields_ = [(n, c_uint32) for n in SETTINGS_FIELDS]


class MagCalQ16(ctypes.Structure):
    _fields_ = [("offset", c_int32 * 3), ("matrix", c_int32 * 9)]


class MagCalF32(ctypes.Structure):
    _fields_ = [("offset", c_float * 3), ("matrix", c_float * 9)]


@dataclass
class MagCal:
    """Hard iron (offset, uT) and soft iron (3x3 matrix): m = matrix (m_raw - offset)."""
    offset_ut: Sequence[float] = (0.0, 0.0, 0.0)
    matrix: Sequence[Sequence[float]] = field(default_factory=lambda: np.eye(3).tolist())

    def q16(self) -> MagCalQ16:
        """The Q16.16 form the firmware holds (rounded to nearest)."""
        c = MagCalQ16()
        off = np.rint(np.asarray(self.offset_ut, np.float64) * 65536.0).astype(np.int64)
        mat = np.rint(np.asarray(self.matrix, np.float64).reshape(9) * 65536.0).astype(np.int64)
        lim = 2**31 - 1
        if np.abs(off).max() > lim or np.abs(mat).max() > lim:
            raise ValueError("magnetometer calibration out of the Q16.16 range")
        for i in range(3):
            c.offset[i] = int(off[i])
        for i in range(9):
            c.matrix[i] = int(mat[i])
        return c

    def f32(self) -> MagCalF32:
        c = MagCalF32()
        for i, v in enumerate(np.asarray(self.offset_ut, np.float32)):
            c.offset[i] = float(v)
        for i, v in enumerate(np.asarray(self.matrix, np.float32).reshape(9)):
            c.matrix[i] = float(v)
        return c


def _signatures() -> Signatures:
    i16 = ndpointer(np.int16, flags="C_CONTIGUOUS")
    i32 = ndpointer(np.int32, flags="C_CONTIGUOUS")
    u32 = ndpointer(np.uint32, flags="C_CONTIGUOUS")
    f32 = ndpointer(np.float32, flags="C_CONTIGUOUS")
    sigs: Signatures = {
        "imuq_heading_settings_size": ([], c_size_t),
        "imuq_heading_settings_default": ([POINTER(HeadingSettings)], None),
        "imuq_magcal_run_q16": ([c_void_p, i16, c_size_t, c_uint32, c_uint32, i32], c_size_t),
        "imuq_magcal_run_f32": ([c_void_p, i16, c_size_t, c_uint32, c_uint32, f32], c_size_t),
    }
    for arith, real in (("q16", i32), ("f32", f32)):
        sigs.update({
            f"imuq_heading_state_size_{arith}": ([], c_size_t),
            f"imuq_heading_init_{arith}": ([c_void_p, POINTER(HeadingSettings)], None),
            f"imuq_heading_run_{arith}": ([c_void_p, c_void_p, real, u32, real, c_void_p, c_size_t, real, u32, u32],
                                          c_size_t),
            f"imuq_heading_run_raw_{arith}": ([c_void_p, c_void_p, i16, u32, real, c_void_p, c_size_t, real, u32,
                                               u32], c_size_t),
            f"imuq_heading_get_flags_{arith}": ([c_void_p], c_uint32),
        })
    sigs["imuq_heading_get_offset_q16"] = ([c_void_p], c_int32)
    sigs["imuq_heading_get_offset_f32"] = ([c_void_p], c_float)
    return sigs


def _c() -> ctypes.CDLL:
    return declared("heading", _signatures, "imuq_heading_settings_size", HeadingSettings)


def default_heading_settings(**overrides: int) -> HeadingSettings:
    s = HeadingSettings()
    _c().imuq_heading_settings_default(ctypes.byref(s))
    for k, v in overrides.items():
        if k not in SETTINGS_FIELDS:
            raise ValueError(f"unknown heading setting {k!r}")
        setattr(s, k, int(v))
    return s


def mag_counts_to_ut(counts: np.ndarray, mag_scale: Tuple[int, int], cal: Optional[MagCal] = None,
                     arith: str = "q16") -> np.ndarray:
    """Counts (N,3) -> uT through the library (Q16 int32 or float32), calibrated when cal is given."""
    L = _c()
    x = np.ascontiguousarray(np.asarray(counts, np.int16).reshape(-1, 3))
    num, den = int(mag_scale[0]), int(mag_scale[1])
    if arith == "q16":
        out = np.zeros((len(x), 3), np.int32)
        c = None if cal is None else ctypes.byref(cal.q16())
        L.imuq_magcal_run_q16(c, x, len(x), num, den, out)
    else:
        out = np.zeros((len(x), 3), np.float32)
        c = None if cal is None else ctypes.byref(cal.f32())
        L.imuq_magcal_run_f32(c, x, len(x), num, den, out)
    return out


class Filter9:
    """A 6-axis filter and its heading state (both fresh), fed by batches of any length."""

    def __init__(self, arith: str = "q16", gyro_range_dps: int = 2000, accel_range_g: int = 16,
                 settings: Optional[ahrs.Settings] = None,
                 heading_settings: Optional[HeadingSettings] = None) -> None:
        self.six = ahrs.Filter(arith, gyro_range_dps, accel_range_g, settings)
        self.arith = arith
        self.L = _c()
        hs = heading_settings if heading_settings is not None else default_heading_settings()
        self.state = ctypes.create_string_buffer(getattr(self.L, f"imuq_heading_state_size_{arith}")())
        getattr(self.L, f"imuq_heading_init_{arith}")(self.state, ctypes.byref(hs))
        self._real = np.int32 if arith == "q16" else np.float32

    def _run(self, name: str, x: np.ndarray, dt_us: np.ndarray, mag: np.ndarray,
             mag_ok: Optional[np.ndarray]) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(x)
        d = np.ascontiguousarray(np.asarray(dt_us, np.uint32).reshape(n))
        m = np.ascontiguousarray(np.asarray(mag).reshape(n, 3).astype(self._real, copy=False))
        ok = None if mag_ok is None else np.ascontiguousarray(np.asarray(mag_ok).reshape(n).astype(np.uint8))
        out = np.zeros((n, 4), self._real)
        flags = np.zeros(n, np.uint32)
        hflags = np.zeros(n, np.uint32)
        okp = None if ok is None else ok.ctypes.data_as(c_void_p)
        getattr(self.L, f"imuq_heading_{name}_{self.arith}")(self.six.state, self.state, x, d, m, okp, n, out,
                                                                flags, hflags)
        return out, flags, hflags

    def run_si(self, gyro: np.ndarray, accel: np.ndarray, dt_us: np.ndarray, mag_ut: np.ndarray,
               mag_ok: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """gyro (N,3) rad/s, accel (N,3) m/s^2, mag (N,3) uT (used where mag_ok, None: every row; NaN rows are
        rejected by the filter): (9-axis quaternions (N,4) Q16 int32 or float32, 6-axis flags, heading flags)."""
        g = np.asarray(gyro, np.float64).reshape(-1, 3)
        a = np.asarray(accel, np.float64).reshape(-1, 3) / ahrs.G
        m = np.asarray(mag_ut, np.float64).reshape(-1, 3)
        if self.arith == "q16":
            lim = float(2**31 - 1)
            x = np.hstack([np.clip(np.rint(g * ahrs.RATE25_ONE), -lim, lim), np.clip(np.rint(a * 65536.0), -lim, lim)])
            x = np.ascontiguousarray(x.astype(np.int32))
            # NaN / out-of-range -> a saturated value the filter rejects (never a wrapped integer)
            bad = ~np.isfinite(m)
            mq = np.clip(np.rint(np.where(bad, MAG_MAX_UT, m) * 65536.0), -lim, lim).astype(np.int32)
            mq[bad] = MAG_MAX_UT * 65536
            m = mq
        else:
            x = np.ascontiguousarray(np.hstack([g, a]).astype(np.float32))
        return self._run("run", x, dt_us, m, mag_ok)

    def run_raw(self, raw: np.ndarray, dt_us: np.ndarray, mag_counts: np.ndarray, mag_ok: Optional[np.ndarray],
                mag_scale: Tuple[int, int], cal: Optional[MagCal] = None
                ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """raw (N,6) int16 ax,ay,az,gx,gy,gz counts, mag_counts (N,3) int16 converted (mag_scale = (num, den):
        uT per count) and calibrated in C as the firmware does: (quaternions, 6-axis flags, heading flags)."""
        x = np.ascontiguousarray(np.asarray(raw, np.int16).reshape(-1, 6))
        m = mag_counts_to_ut(mag_counts, mag_scale, cal, self.arith)
        return self._run("run_raw", x, dt_us, m, mag_ok)

    @property
    def flags(self) -> int:
        """Heading flags of the last update."""
        return int(getattr(self.L, f"imuq_heading_get_flags_{self.arith}")(self.state))

    def offset(self) -> float:
        """The heading offset, rad."""
        v = getattr(self.L, f"imuq_heading_get_offset_{self.arith}")(self.state)
        return float(v) / 65536.0 if self.arith == "q16" else float(v)


def flag_names(flags: int) -> str:
    return "|".join(n for b, n in FLAG_NAMES.items() if flags & b) or "-"
