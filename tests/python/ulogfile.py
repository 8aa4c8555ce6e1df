"""A small ULog writer for tests and benchmarks, written from PX4's ULog file format specification (docs.px4.io,
"ULog File Format"): the 16-byte header (magic, version 1, start time), the flag bits, format, info and parameter
messages of the definitions section, then subscriptions ('A'), data ('D') and dropouts ('O'). Data rows are numpy
structured arrays (packed little-endian fields, as the logger writes them), so large files are written fast."""
from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO, Dict, Iterable, List, Sequence, Tuple, Union

import numpy as np

MAGIC = b"ULog\x01\x12\x35"
_TYPES = {"uint64_t": "<u8", "int64_t": "<i8", "uint32_t": "<u4", "int32_t": "<i4", "uint16_t": "<u2",
          "int16_t": "<i2", "uint8_t": "u1", "int8_t": "i1", "float": "<f4", "double": "<f8", "bool": "u1"}
Fields = Sequence[Tuple[str, str]]   # (type as in the format, e.g. "float[3]", name)

SENSOR_COMBINED: Fields = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("uint32_t", "gyro_integral_dt"),
                           ("int32_t", "accelerometer_timestamp_relative"), ("float[3]", "accelerometer_m_s2"),
                           ("uint32_t", "accelerometer_integral_dt")]
VEHICLE_ATTITUDE: Fields = [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float[4]", "q")]


def _msg(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def field_dtype(fields: Fields) -> List[Tuple[str, object]]:
    out: List[Tuple[str, object]] = []
    for typ, name in fields:
        if "[" in typ:
            base, n = typ[:-1].split("[")
            out.append((name, (_TYPES[base], (int(n),))))
        else:
            out.append((name, _TYPES[typ]))
    return out


class UlogWriter:
    """write(topic, rows) appends data messages of a topic (rows: a structured array of rows(topic, n))."""

    def __init__(self, fh: BinaryIO, formats: Dict[str, Fields], info: Dict[str, str] = None,
                 params: Dict[str, int] = None, start_us: int = 0) -> None:
        self.fh, self.formats = fh, formats
        self.ids = {name: i for i, name in enumerate(formats)}
        fh.write(MAGIC + bytes([1]) + struct.pack("<Q", start_us))
        fh.write(_msg(b"B", bytes(16) + bytes(24)))
        for name, fields in formats.items():
            fh.write(_msg(b"F", (name + ":" + "".join(f"{t} {n};" for t, n in fields)).encode()))
        for k, v in (info or {"sys_name": "PX4"}).items():
            key = f"char[{len(v)}] {k}".encode()
            fh.write(_msg(b"I", bytes([len(key)]) + key + v.encode()))
        for k, v in (params or {}).items():
            key = f"int32_t {k}".encode()
            fh.write(_msg(b"P", bytes([len(key)]) + key + struct.pack("<i", v)))
        for name, i in self.ids.items():
            fh.write(_msg(b"A", struct.pack("<BH", 0, i) + name.encode()))

    def rows(self, topic: str, n: int) -> np.ndarray:
        """n zeroed rows of a topic, with their message header filled."""
        dt = np.dtype([("_size", "<u2"), ("_type", "u1"), ("_id", "<u2")] + field_dtype(self.formats[topic]))
        r = np.zeros(n, dt)
        r["_size"] = dt.itemsize - 3
        r["_type"] = ord("D")
        r["_id"] = self.ids[topic]
        return r

    def write(self, rows: np.ndarray) -> None:
        self.fh.write(rows.tobytes())

    def dropout(self, ms: int) -> None:
        self.fh.write(_msg(b"O", struct.pack("<H", ms)))


def vec_rows(w: UlogWriter, topic: str, t_us: np.ndarray, **vectors: np.ndarray) -> np.ndarray:
    r = w.rows(topic, len(t_us))
    r["timestamp"] = t_us
    for k, v in vectors.items():
        r[k] = v
    return r


def write_flight(path: Union[str, Path], t_us: np.ndarray, gyro_frd: np.ndarray, accel_frd: np.ndarray,
                 att_t_us: np.ndarray = None, att_q_ned: np.ndarray = None, extra: Iterable[bytes] = ()) -> None:
    """A ULog with sensor_combined (and vehicle_attitude when given): PX4's FRD / NED values."""
    formats: Dict[str, Fields] = {"sensor_combined": SENSOR_COMBINED}
    if att_t_us is not None:
        formats["vehicle_attitude"] = VEHICLE_ATTITUDE
    with open(path, "wb") as fh:
        w = UlogWriter(fh, formats, params={"IMU_INTEG_RATE": 250})
        w.write(vec_rows(w, "sensor_combined", t_us, gyro_rad=gyro_frd, accelerometer_m_s2=accel_frd))
        if att_t_us is not None:
            r = vec_rows(w, "vehicle_attitude", att_t_us, q=att_q_ned)
            r["timestamp_sample"] = att_t_us
            w.write(r)
        for b in extra:
            fh.write(b)
