"""ctypes binding of the C wire codec (lib/include/imuq/frame.h), for differential tests against imuq.protocol."""
from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_char, c_int, c_int16, c_int32, c_size_t, c_uint8, c_uint16, c_uint32
from typing import List, Optional, Tuple

from . import lib

COBS_ERROR = ctypes.c_size_t(-1).value
MAX_ENCODED = 257
MAX_WIRE = 258
TEXT_LINE_MAX = 96


class QuatQ16(Structure):
    _fields_ = [("w", c_int32), ("x", c_int32), ("y", c_int32), ("z", c_int32)]


class Vec3Q16(Structure):
    _fields_ = [("x", c_int32), ("y", c_int32), ("z", c_int32)]


class FrameT(Structure):
    _fields_ = [("type", c_uint8), ("seq", c_uint16), ("len", c_uint16), ("payload", POINTER(c_uint8))]


class DecoderStatsT(Structure):
    _fields_ = [("bytes", c_uint32), ("frames", c_uint32), ("crc_errors", c_uint32), ("cobs_errors", c_uint32),
                ("short_frames", c_uint32), ("oversize", c_uint32)]


class DecoderT(Structure):
    _fields_ = [("buf", POINTER(c_uint8)), ("cap", c_uint16), ("n", c_uint16), ("discard", c_uint8),
                ("stats", DecoderStatsT)]


class HelloT(Structure):
    _fields_ = [("protocol_version", c_uint8), ("fw_major", c_uint8), ("fw_minor", c_uint8), ("fw_patch", c_uint8),
                ("sensor_id", c_uint8), ("gyro_range", c_uint8), ("accel_range", c_uint8), ("arith", c_uint8),
                ("sample_rate_hz", c_uint16), ("output_rate_hz", c_uint16), ("frame_mask", c_uint16),
                ("reason", c_uint8), ("board_len", c_uint8), ("board", c_char * 32),
                ("has_mag_info", c_uint8), ("mag_chip", c_uint8), ("mag_id", c_uint8), ("mag_rate_hz", c_uint16),
                ("mag_num", c_uint16), ("mag_den", c_uint16), ("mag_cal", c_int32 * 12)]


class OrientationT(Structure):
    _fields_ = [("t_us", c_uint32), ("q", QuatQ16), ("flags", c_uint16)]


class RawSampleT(Structure):
    _fields_ = [("t_us", c_uint32), ("ax", c_int16), ("ay", c_int16), ("az", c_int16), ("gx", c_int16),
                ("gy", c_int16), ("gz", c_int16), ("mx", c_int16), ("my", c_int16), ("mz", c_int16),
                ("mag_flags", c_uint8), ("has_mag", c_uint8)]


class LossesT(Structure):
    _fields_ = [("rx_overruns", c_uint32), ("cmd_errors", c_uint32), ("cmd_oversize", c_uint32),
                ("cmd_dropped", c_uint32), ("cmd_received", c_uint32), ("missed_samples", c_uint32)]


class StatusT(Structure):
    _fields_ = [("t_us", c_uint32), ("dropped_frames", c_uint32), ("i2c_errors", c_uint32), ("samples", c_uint32),
                ("gyro_bias", Vec3Q16), ("filter_flags", c_uint16), ("sensor", c_uint8), ("state", c_uint8),
                ("has_losses", c_uint8), ("losses", LossesT), ("has_mag", c_uint8), ("mag_sensor", c_uint8),
                ("heading_flags", c_uint16), ("mag_samples", c_uint32), ("mag_overflows", c_uint32),
                ("mag_skipped", c_uint32), ("mag_errors", c_uint32), ("mag_cal", c_int32 * 12)]


class MagcalPartT(Structure):
    _fields_ = [("part", c_uint8), ("v", c_int32 * 3)]


class AckT(Structure):
    _fields_ = [("cmd_type", c_uint8), ("result", c_uint8), ("cmd_seq", c_uint16)]


_u8p = POINTER(c_uint8)
_configured = False


def _cfg() -> ctypes.CDLL:
    global _configured
    L = lib()
    if not _configured:
        L.imuq_crc16.argtypes = [_u8p, c_size_t]
        L.imuq_crc16.restype = c_uint16
        L.imuq_cobs_encode.argtypes = [_u8p, c_size_t, _u8p, c_size_t]
        L.imuq_cobs_encode.restype = c_size_t
        L.imuq_cobs_decode.argtypes = [_u8p, c_size_t, _u8p, c_size_t]
        L.imuq_cobs_decode.restype = c_size_t
        L.imuq_frame_encode.argtypes = [c_uint8, c_uint16, _u8p, c_size_t, _u8p, c_size_t]
        L.imuq_frame_encode.restype = c_size_t
        L.imuq_decoder_init.argtypes = [POINTER(DecoderT), _u8p, c_size_t]
        L.imuq_decoder_init.restype = None
        L.imuq_decoder_feed.argtypes = [POINTER(DecoderT), _u8p, c_size_t, POINTER(FrameT), POINTER(c_int)]
        L.imuq_decoder_feed.restype = c_size_t
        for name, T in (("hello", HelloT), ("orientation", OrientationT), ("raw", RawSampleT),
                        ("status", StatusT), ("ack", AckT), ("magcal_part", MagcalPartT)):
            pack = getattr(L, f"imuq_pack_{name}")
            pack.argtypes = [POINTER(T), _u8p, c_size_t]
            pack.restype = c_size_t
            unpack = getattr(L, f"imuq_unpack_{name}")
            unpack.argtypes = [_u8p, c_size_t, POINTER(T)]
            unpack.restype = c_int
        L.imuq_format_q16.argtypes = [c_int32, ctypes.c_char_p, c_size_t]
        L.imuq_format_q16.restype = c_size_t
        L.imuq_text_orientation.argtypes = [POINTER(OrientationT), ctypes.c_char_p, c_size_t]
        L.imuq_text_orientation.restype = c_size_t
        L.imuq_text_raw.argtypes = [POINTER(RawSampleT), ctypes.c_char_p, c_size_t]
        L.imuq_text_raw.restype = c_size_t
        _configured = True
    return L


def _buf(data: bytes) -> "ctypes.Array[c_uint8]":
    return (c_uint8 * max(1, len(data))).from_buffer_copy(data if data else b"\x00")


def crc16(data: bytes) -> int:
    return int(_cfg().imuq_crc16(_buf(data), len(data)))


def cobs_encode(data: bytes, cap: Optional[int] = None) -> Optional[bytes]:
    cap = len(data) + len(data) // 254 + 1 if cap is None else cap
    out = (c_uint8 * max(1, cap))()
    n = _cfg().imuq_cobs_encode(_buf(data), len(data), out, cap)
    return bytes(out[:n]) if n else None


def cobs_decode(data: bytes) -> Optional[bytes]:
    out = (c_uint8 * max(1, len(data)))()
    n = _cfg().imuq_cobs_decode(_buf(data), len(data), out, len(data))
    return None if n == COBS_ERROR else bytes(out[:n])


def frame_encode(ftype: int, seq: int, payload: bytes, cap: int = MAX_WIRE) -> Optional[bytes]:
    out = (c_uint8 * max(1, cap))()
    n = _cfg().imuq_frame_encode(ftype, seq, _buf(payload), len(payload), out, cap)
    return bytes(out[:n]) if n else None


class Decoder:
    """The C incremental decoder, fed in chunks; yields (type, seq, payload) tuples."""

    def __init__(self, capacity: int = MAX_ENCODED) -> None:
        self._L = _cfg()
        self._store = (c_uint8 * max(1, capacity))()
        self._d = DecoderT()
        self._L.imuq_decoder_init(ctypes.byref(self._d), self._store, capacity)

    @property
    def stats(self) -> dict:
        s = self._d.stats
        return {k: getattr(s, k) for k, _ in DecoderStatsT._fields_}

    def feed(self, data: bytes) -> List[Tuple[int, int, bytes]]:
        buf = _buf(data)
        base = ctypes.addressof(buf)
        out: List[Tuple[int, int, bytes]] = []
        f = FrameT()
        got = c_int(0)
        pos = 0
        while pos < len(data):
            ptr = ctypes.cast(base + pos, _u8p)
            used = self._L.imuq_decoder_feed(ctypes.byref(self._d), ptr, len(data) - pos, ctypes.byref(f),
                                             ctypes.byref(got))
            pos += used
            if got.value:
                out.append((f.type, f.seq, ctypes.string_at(f.payload, f.len)))
        return out


def _pack(name: str, struct_obj: Structure) -> bytes:
    out = (c_uint8 * 256)()
    n = getattr(_cfg(), f"imuq_pack_{name}")(ctypes.byref(struct_obj), out, 256)
    return bytes(out[:n])


def _unpack(name: str, T: type, data: bytes) -> Optional[Structure]:
    s = T()
    rc = getattr(_cfg(), f"imuq_unpack_{name}")(_buf(data), len(data), ctypes.byref(s))
    return None if rc else s


def pack_orientation(t_us: int, w: int, x: int, y: int, z: int, flags: int) -> bytes:
    return _pack("orientation", OrientationT(t_us, QuatQ16(w, x, y, z), flags))


def unpack_orientation(data: bytes) -> Optional[OrientationT]:
    return _unpack("orientation", OrientationT, data)


def pack_raw(t_us: int, ax: int, ay: int, az: int, gx: int, gy: int, gz: int,
             mag: Optional[Tuple[int, int, int, int]] = None) -> bytes:
    """mag: (mx, my, mz, mag_flags) for the protocol 3 payload with the magnetometer, None for 16 bytes."""
    m = mag if mag is not None else (0, 0, 0, 0)
    return _pack("raw", RawSampleT(t_us, ax, ay, az, gx, gy, gz, *m, 1 if mag is not None else 0))


def unpack_raw(data: bytes) -> Optional[RawSampleT]:
    return _unpack("raw", RawSampleT, data)


def pack_status(t_us: int, dropped: int, i2c: int, samples: int, bx: int, by: int, bz: int, filter_flags: int,
                sensor: int, state: int, losses: Optional[Tuple[int, ...]] = None,
                mag: Optional[Tuple[int, ...]] = None, mag_cal: Optional[Tuple[int, ...]] = None) -> bytes:
    """losses: (rx_overruns, cmd_errors, cmd_oversize, cmd_dropped, cmd_received, missed_samples), or None for
    the 32-byte payload of protocol 1; mag: (mag_sensor, heading_flags, mag_samples, mag_overflows, mag_skipped,
    mag_errors) and mag_cal (12 Q16.16) for the protocol 3 magnetometer part (needs losses)."""
    lo = LossesT(*losses) if losses is not None else LossesT()
    st = StatusT(t_us, dropped, i2c, samples, Vec3Q16(bx, by, bz), filter_flags, sensor, state,
                 1 if losses is not None else 0, lo)
    if mag is not None:
        st.has_mag = 1
        st.mag_sensor, st.heading_flags, st.mag_samples, st.mag_overflows, st.mag_skipped, st.mag_errors = mag
        st.mag_cal[:] = list(mag_cal or (0,) * 12)
    return _pack("status", st)


def pack_magcal_part(part: int, v0: int, v1: int, v2: int) -> bytes:
    t = MagcalPartT(part)
    t.v[:] = [v0, v1, v2]
    return _pack("magcal_part", t)


def unpack_magcal_part(data: bytes) -> Optional[MagcalPartT]:
    return _unpack("magcal_part", MagcalPartT, data)


def unpack_status(data: bytes) -> Optional[StatusT]:
    return _unpack("status", StatusT, data)


def pack_hello(fields: dict) -> bytes:
    h = HelloT()
    for k, v in fields.items():
        if k == "board":
            b = v.encode("latin-1")
            h.board = b
            h.board_len = len(b)
        elif k == "mag_cal":
            h.mag_cal[:] = list(v)
        else:
            setattr(h, k, v)
    return _pack("hello", h)


def unpack_hello(data: bytes) -> Optional[HelloT]:
    return _unpack("hello", HelloT, data)


def pack_ack(cmd_type: int, result: int, cmd_seq: int) -> bytes:
    return _pack("ack", AckT(cmd_type, result, cmd_seq))


def unpack_ack(data: bytes) -> Optional[AckT]:
    return _unpack("ack", AckT, data)


def format_q16(v: int) -> str:
    out = ctypes.create_string_buffer(32)
    n = _cfg().imuq_format_q16(v, out, 32)
    return out.raw[:n].decode()


def text_orientation(t_us: int, w: int, x: int, y: int, z: int) -> str:
    out = ctypes.create_string_buffer(TEXT_LINE_MAX)
    o = OrientationT(t_us, QuatQ16(w, x, y, z), 0)
    n = _cfg().imuq_text_orientation(ctypes.byref(o), out, TEXT_LINE_MAX)
    return out.raw[:n].decode()


def text_raw(t_us: int, ax: int, ay: int, az: int, gx: int, gy: int, gz: int) -> str:
    out = ctypes.create_string_buffer(TEXT_LINE_MAX)
    r = RawSampleT(t_us, ax, ay, az, gx, gy, gz)
    n = _cfg().imuq_text_raw(ctypes.byref(r), out, TEXT_LINE_MAX)
    return out.raw[:n].decode()
