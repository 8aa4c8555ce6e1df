"""Telemetry helpers shared by the host tools: quaternion -> roll/pitch/yaw, timestamp unwrapping, SI scaling."""
from __future__ import annotations

import math
from typing import Optional, Tuple

# MPU-6050 sensitivities from the datasheet, index = FS_SEL / AFS_SEL: the one table of the host package (imuq.sim
# uses it; the C library has the same values, lib/include/imuq/sensor.h)
GYRO_LSB_PER_DPS = (131.0, 65.5, 32.8, 16.4)
ACCEL_LSB_PER_G = (16384.0, 8192.0, 4096.0, 2048.0)
G0 = 9.80665


def euler_deg(w: float, x: float, y: float, z: float) -> Tuple[float, float, float]:
    """Roll, pitch, yaw in degrees (aerospace Z-Y-X sequence) of a body->earth quaternion; any norm accepted."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0 or not math.isfinite(n):
        return (float("nan"),) * 3  # type: ignore[return-value]
    w, x, y, z = w / n, x / n, y / n, z / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return math.degrees(roll), math.degrees(pitch), math.degrees(yaw)


class Unwrapper:
    """Extends a 32-bit microsecond counter to a monotonic integer (a backwards jump is a device reset)."""

    def __init__(self) -> None:
        self.high = 0
        self.last: Optional[int] = None

    def reset(self) -> None:
        self.high = 0
        self.last = None

    def __call__(self, t_us: int) -> int:
        if self.last is not None and t_us < self.last and self.last - t_us > 0x80000000:
            self.high += 1 << 32
        self.last = t_us
        return self.high + t_us


def gyro_rad_s(counts: int, fs_sel: int) -> float:
    return math.radians(counts / GYRO_LSB_PER_DPS[fs_sel & 3])


def accel_m_s2(counts: int, afs_sel: int) -> float:
    return counts / ACCEL_LSB_PER_G[afs_sel & 3] * G0
