"""imuq wire protocol in pure Python: COBS frames with CRC-16/CCITT-FALSE, typed messages, incremental decoding.

Bit-compatible with the C codec (lib/include/imuq/frame.h); docs/PROTOCOL.md is the specification. Two layers:

* FrameDecoder: bytes -> Frame(type, seq, payload), counting the same errors as the C decoder, byte for byte.
* Receiver: bytes -> typed messages (Hello, Orientation, ...), plus sequence tracking (exact drop counts across the
  16-bit wraparound) and device-reset detection (a boot HELLO).
"""
from __future__ import annotations

import binascii
import math
import struct
from dataclasses import dataclass, field, fields
from enum import IntEnum
from typing import ClassVar, Dict, Iterable, List, Optional, Sequence, Tuple, Type, Union

from .devtext import clean

PROTOCOL_VERSION = 3  # 2: STATUS carries the device's loss counters (bytes 32..55); 3: the magnetometer (HELLO,
                      # RAW and STATUS parts at their ends, SET_MAGCAL)
CRC_INIT = 0xFFFF
CRC_POLY = 0x1021
CRC_CHECK = 0x29B1  # CRC-16/CCITT-FALSE of b"123456789"
HEADER_LEN = 3
CRC_LEN = 2
OVERHEAD = 5
MAX_PAYLOAD = 250
MAX_RAW = OVERHEAD + MAX_PAYLOAD  # 255


def cobs_max_encoded(n: int) -> int:
    """Upper bound of the COBS encoding of n bytes (same as IMUQ_COBS_MAX_ENCODED)."""
    return n + n // 254 + 1


MAX_ENCODED = cobs_max_encoded(MAX_RAW)  # 257, without the delimiter
MAX_WIRE = MAX_ENCODED + 1  # 258

BOARD_NAME_MAX = 32


class FrameType(IntEnum):
    HELLO = 0x01
    ORIENTATION = 0x02
    RAW = 0x03
    STATUS = 0x04
    TEXT = 0x05
    ACK = 0x06
    SET_RATE = 0x81
    SET_FRAMES = 0x82
    START = 0x83
    STOP = 0x84
    CALIBRATE = 0x85
    RESET = 0x86
    QUERY = 0x87
    SET_TEXT_MODE = 0x88
    SET_MAGCAL = 0x89


# frame selection mask bits (SET_FRAMES, Hello.frame_mask)
SEL_ORIENTATION = 0x0001
SEL_RAW = 0x0002
SEL_STATUS = 0x0004
SEL_TEXT = 0x0008
SEL_NAMES = {"orientation": SEL_ORIENTATION, "raw": SEL_RAW, "status": SEL_STATUS, "text": SEL_TEXT}

ARITH_Q16 = 0
ARITH_F32 = 1
HELLO_BOOT = 0
HELLO_QUERY = 1
HELLO_REASONS = {HELLO_BOOT: "boot", HELLO_QUERY: "query"}
SENSOR_OK = 0
SENSOR_NO_RESPONSE = 1
SENSOR_WRONG_ID = 2
SENSOR_NO_DATA_READY = 3
SENSOR_NAMES = {SENSOR_OK: "ok", SENSOR_NO_RESPONSE: "no response", SENSOR_WRONG_ID: "wrong WHO_AM_I",
                SENSOR_NO_DATA_READY: "no data-ready interrupt"}
STATE_STREAMING = 0x01
STATE_CALIBRATING = 0x02
STATE_TEXT_MODE = 0x04
ACK_OK = 0
ACK_BAD_ARG = 1
ACK_UNKNOWN = 2
ACK_BUSY = 3
ACK_NAMES = {ACK_OK: "ok", ACK_BAD_ARG: "bad argument", ACK_UNKNOWN: "unknown command", ACK_BUSY: "busy"}

# protocol 3: the magnetometer
MAG_NONE = 0
MAG_QMC5883L = 1
MAG_AK8963 = 2
MAG_CHIPS = {MAG_NONE: "none", MAG_QMC5883L: "qmc5883l", MAG_AK8963: "ak8963"}
RAW_MAG_NEW = 0x01       # a new reading, given to the heading filter
RAW_MAG_OVERFLOW = 0x02  # a new reading the chip flagged out of range: not given to the filter
RAW_MAG_SKIPPED = 0x04   # the chip overwrote a reading unread before this one
HELLO_MAG_LEN = 56
RAW_LEN = 16
RAW_MAG_LEN = 23
MAGCAL_PARTS = 4  # SET_MAGCAL: 0 the offset, 1..3 the matrix rows
MAGCAL_IDENTITY = (0, 0, 0, 65536, 0, 0, 0, 65536, 0, 0, 0, 65536)  # offset uT, matrix row-major; Q16.16

GYRO_RANGES_DPS = (250, 500, 1000, 2000)  # index = FS_SEL
ACCEL_RANGES_G = (2, 4, 8, 16)  # index = AFS_SEL


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding."""


class PayloadError(ValueError):
    """A frame passed its CRC but its payload does not fit its type (too short, bad length field)."""


# ---- CRC and COBS -------------------------------------------------------------------------------------------
def crc16(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, not reflected, xorout 0); binascii.crc_hqx is this CRC."""
    return binascii.crc_hqx(data, crc)


def cobs_encode(data: bytes) -> bytes:
    """COBS without the delimiter; a full 254-byte block at the very end gets no extra code byte (as in C)."""
    out = bytearray()
    n = len(data)
    start = 0
    while True:
        z = data.find(0, start, start + 254)
        if z >= 0:
            out.append(z - start + 1)
            out += data[start:z]
            start = z + 1
            continue
        block = data[start:start + 254]
        if len(block) == 254:
            out.append(0xFF)
            out += block
            start += 254
            if start >= n:
                return bytes(out)
            continue
        out.append(len(block) + 1)
        out += block
        return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """Inverse of cobs_encode; raises CobsError on a 0x00 byte or a code running past the end."""
    out = bytearray()
    i = 0
    n = len(data)
    while i < n:
        code = data[i]
        if code == 0 or code - 1 > n - i - 1:
            raise CobsError(f"bad COBS code {code} at offset {i}")
        block = data[i + 1:i + code]
        if 0 in block:
            raise CobsError("0x00 inside a COBS frame")
        out += block
        i += code
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def encode_frame(ftype: int, seq: int, payload: bytes = b"") -> bytes:
    """One complete wire frame: COBS(type | seq LE | payload | crc LE) + b'\\x00'."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")
    raw = struct.pack("<BH", ftype & 0xFF, seq & 0xFFFF) + bytes(payload)
    raw += struct.pack("<H", crc16(raw))
    return cobs_encode(raw) + b"\x00"


@dataclass(frozen=True)
class Frame:
    type: int
    seq: int
    payload: bytes


@dataclass
class DecoderStats:
    """Same counters as imuq_decoder_stats_t."""
    bytes: int = 0
    frames: int = 0
    crc_errors: int = 0
    cobs_errors: int = 0
    short_frames: int = 0
    oversize: int = 0

    @property
    def errors(self) -> int:
        return self.crc_errors + self.cobs_errors + self.short_frames + self.oversize


class FrameDecoder:
    """Incremental frame decoder, a mirror of imuq_decoder_t: any byte string is accepted, in pieces of any size.

    capacity is the decoder buffer size in bytes (encoded frames longer than that count as oversize)."""

    def __init__(self, capacity: int = MAX_ENCODED) -> None:
        self.capacity = capacity
        self.stats = DecoderStats()
        self._pending = bytearray()
        self._discard = False

    def reset(self) -> None:
        """Forget a partially received frame (the counters stay)."""
        self._pending.clear()
        self._discard = False

    @property
    def pending(self) -> int:
        """Bytes received since the last delimiter (a frame in progress)."""
        return len(self._pending)

    def feed(self, data: bytes) -> List[Frame]:
        self.stats.bytes += len(data)
        out: List[Frame] = []
        pieces = bytes(data).split(b"\x00")
        # all but the last piece end with a delimiter
        for k, piece in enumerate(pieces):
            last = k == len(pieces) - 1
            if not self._discard:
                room = self.capacity - len(self._pending)
                if len(piece) > room:
                    self._discard = True
                    self._pending.clear()
                else:
                    self._pending += piece
            if last:
                break
            frame = self._finish()
            if frame is not None:
                out.append(frame)
        return out

    def _finish(self) -> Optional[Frame]:
        enc = bytes(self._pending)
        self._pending.clear()
        st = self.stats
        if self._discard:
            self._discard = False
            st.oversize += 1
            return None
        if not enc:
            return None
        try:
            raw = cobs_decode(enc)
        except CobsError:
            st.cobs_errors += 1
            return None
        if len(raw) < OVERHEAD:
            st.short_frames += 1
            return None
        if len(raw) > MAX_RAW:
            st.oversize += 1
            return None
        if crc16(raw[:-2]) != raw[-2] | (raw[-1] << 8):
            st.crc_errors += 1
            return None
        st.frames += 1
        return Frame(raw[0], raw[1] | (raw[2] << 8), raw[3:-2])


# ---- typed messages -----------------------------------------------------------------------------------------
def _q16(v: int) -> float:
    return v / 65536.0


@dataclass
class Hello:
    TYPE: ClassVar[int] = FrameType.HELLO
    protocol_version: int = PROTOCOL_VERSION
    fw_major: int = 0
    fw_minor: int = 0
    fw_patch: int = 0
    sensor_id: int = 0
    gyro_range: int = 3
    accel_range: int = 3
    arith: int = ARITH_Q16
    sample_rate_hz: int = 0
    output_rate_hz: int = 0
    frame_mask: int = SEL_ORIENTATION
    reason: int = HELLO_BOOT
    board: str = ""
    # protocol 3: the magnetometer part after the board name (None: not sent, a protocol 1/2 device)
    mag_chip: Optional[int] = None           # MAG_*: MAG_NONE on a 6-axis board
    mag_id: int = 0                          # the chip id read
    mag_rate_hz: int = 0
    mag_num: int = 0                         # counts -> uT = counts x num / den
    mag_den: int = 0
    mag_cal: Tuple[int, ...] = MAGCAL_IDENTITY  # offset uT x,y,z, matrix row-major; Q16.16
    seq: int = field(default=0, compare=False)

    FMT: ClassVar[str] = "<8BHHHBB"
    MAG_FMT: ClassVar[str] = "<BBHHH12i"

    def pack(self) -> bytes:
        b = self.board.encode("latin-1")[:BOARD_NAME_MAX]
        out = struct.pack(self.FMT, self.protocol_version, self.fw_major, self.fw_minor, self.fw_patch,
                          self.sensor_id, self.gyro_range, self.accel_range, self.arith, self.sample_rate_hz,
                          self.output_rate_hz, self.frame_mask, self.reason, len(b)) + b
        if self.mag_chip is not None:
            out += struct.pack(self.MAG_FMT, self.mag_chip, self.mag_id, self.mag_rate_hz, self.mag_num,
                               self.mag_den, *self.mag_cal)
        return out

    @property
    def has_mag(self) -> bool:
        """The device reads a magnetometer (runs 9-axis)."""
        return self.mag_chip is not None and self.mag_chip != MAG_NONE

    @property
    def mag_text(self) -> str:
        return "n/a" if self.mag_chip is None else MAG_CHIPS.get(self.mag_chip, f"chip{self.mag_chip}")

    @classmethod
    def unpack(cls, p: bytes) -> "Hello":
        if len(p) < 16:
            raise PayloadError(f"HELLO payload of {len(p)} bytes, need 16")
        v = struct.unpack_from(cls.FMT, p)
        blen = v[12]
        if blen > BOARD_NAME_MAX or 16 + blen > len(p):
            raise PayloadError(f"HELLO board name length {blen} does not fit")
        # the board name is data: control characters escaped (devtext), so it cannot forge a log line or a terminal
        h = cls(*v[:12], board=clean(bytes(p[16:16 + blen]).decode("latin-1")))
        if len(p) >= 16 + blen + HELLO_MAG_LEN:
            m = struct.unpack_from(cls.MAG_FMT, p, 16 + blen)
            h.mag_chip, h.mag_id, h.mag_rate_hz, h.mag_num, h.mag_den = m[:5]
            h.mag_cal = tuple(m[5:])
        return h

    @property
    def fw_version(self) -> str:
        return f"{self.fw_major}.{self.fw_minor}.{self.fw_patch}"

    @property
    def gyro_dps(self) -> Optional[int]:
        return GYRO_RANGES_DPS[self.gyro_range] if self.gyro_range < 4 else None

    @property
    def accel_g(self) -> Optional[int]:
        return ACCEL_RANGES_G[self.accel_range] if self.accel_range < 4 else None

    def describe(self) -> str:
        arith = {ARITH_Q16: "q16", ARITH_F32: "f32"}.get(self.arith, f"arith{self.arith}")
        return (f"board={self.board} fw={self.fw_version} protocol={self.protocol_version} "
                f"sensor=0x{self.sensor_id:02x} gyro=+-{self.gyro_dps}dps accel=+-{self.accel_g}g "
                f"sample={self.sample_rate_hz}Hz output={self.output_rate_hz}Hz arith={arith} "
                f"frames=0x{self.frame_mask:04x} reason={HELLO_REASONS.get(self.reason, self.reason)}" +
                ("" if self.mag_chip is None else
                 f" mag={self.mag_text} mag_id=0x{self.mag_id:02x} mag_rate={self.mag_rate_hz}Hz "
                 f"mag_scale={self.mag_num}/{self.mag_den} magcal={','.join(map(str, self.mag_cal))}"))


@dataclass
class Orientation:
    TYPE: ClassVar[int] = FrameType.ORIENTATION
    t_us: int = 0
    w: int = 65536  # Q16.16
    x: int = 0
    y: int = 0
    z: int = 0
    flags: int = 0
    seq: int = field(default=0, compare=False)
    FMT: ClassVar[str] = "<I4iH"

    def pack(self) -> bytes:
        return struct.pack(self.FMT, self.t_us, self.w, self.x, self.y, self.z, self.flags)

    @classmethod
    def unpack(cls, p: bytes) -> "Orientation":
        if len(p) < 22:
            raise PayloadError(f"ORIENTATION payload of {len(p)} bytes, need 22")
        return cls(*struct.unpack_from(cls.FMT, p))

    @property
    def quat(self) -> Tuple[float, float, float, float]:
        return (_q16(self.w), _q16(self.x), _q16(self.y), _q16(self.z))


@dataclass
class RawSample:
    TYPE: ClassVar[int] = FrameType.RAW
    t_us: int = 0
    ax: int = 0
    ay: int = 0
    az: int = 0
    gx: int = 0
    gy: int = 0
    gz: int = 0
    # protocol 3, from a board with a magnetometer (None: the 16-byte payload)
    mx: int = 0
    my: int = 0
    mz: int = 0
    mag_flags: Optional[int] = None  # RAW_MAG_* bits
    seq: int = field(default=0, compare=False)
    FMT: ClassVar[str] = "<I6h"
    MAG_FMT: ClassVar[str] = "<3hB"

    def pack(self) -> bytes:
        out = struct.pack(self.FMT, self.t_us, self.ax, self.ay, self.az, self.gx, self.gy, self.gz)
        if self.mag_flags is not None:
            out += struct.pack(self.MAG_FMT, self.mx, self.my, self.mz, self.mag_flags)
        return out

    @classmethod
    def unpack(cls, p: bytes) -> "RawSample":
        if len(p) < RAW_LEN:
            raise PayloadError(f"RAW payload of {len(p)} bytes, need 16")
        r = cls(*struct.unpack_from(cls.FMT, p))
        if len(p) >= RAW_MAG_LEN:
            r.mx, r.my, r.mz, r.mag_flags = struct.unpack_from(cls.MAG_FMT, p, RAW_LEN)
        return r

    @property
    def mag_new(self) -> bool:
        """This sample carries a magnetometer reading the device gave its heading filter."""
        return self.mag_flags is not None and bool(self.mag_flags & RAW_MAG_NEW)


LOSS_FIELDS = ("rx_overruns", "cmd_errors", "cmd_oversize", "cmd_dropped", "cmd_received", "missed_samples")
STATUS_V1_LEN = 32
STATUS_LEN = 56
STATUS_MAG_LEN = 124
MAG_STATUS_FIELDS = ("mag_sensor", "heading_flags", "mag_samples", "mag_overflows", "mag_skipped", "mag_errors")


@dataclass
class Status:
    """STATUS. The loss counters (protocol 2, bytes 32..55) are None when the device sent the 32-byte payload of
    protocol 1; pack() writes them when any is set."""
    TYPE: ClassVar[int] = FrameType.STATUS
    t_us: int = 0
    dropped_frames: int = 0
    i2c_errors: int = 0
    samples: int = 0
    bias_x: int = 0  # Q16.16 rad/s
    bias_y: int = 0
    bias_z: int = 0
    filter_flags: int = 0
    sensor: int = SENSOR_OK
    state: int = 0
    rx_overruns: Optional[int] = None    # received bytes the UART lost (hardware overrun)
    cmd_errors: Optional[int] = None     # command frames received damaged (CRC, COBS, too short)
    cmd_oversize: Optional[int] = None   # command frames longer than the device's command buffer
    cmd_dropped: Optional[int] = None    # valid commands dropped unanswered (command queue full)
    cmd_received: Optional[int] = None   # valid command frames received (each ACKed or counted as dropped)
    missed_samples: Optional[int] = None  # sensor samples lost (data-ready overrun, failed or empty read)
    # protocol 3, from a board with a magnetometer (None: not sent)
    mag_sensor: Optional[int] = None     # SENSOR_* of the magnetometer
    heading_flags: Optional[int] = None  # the heading module's flags after its last update
    mag_samples: Optional[int] = None    # readings given to the heading filter
    mag_overflows: Optional[int] = None  # readings the chip flagged out of range (not given to the filter)
    mag_skipped: Optional[int] = None    # readings the chip overwrote unread
    mag_errors: Optional[int] = None     # failed I2C transactions with the magnetometer
    mag_cal: Optional[Tuple[int, ...]] = None  # calibration in use (offset, matrix; Q16.16)
    seq: int = field(default=0, compare=False)
    FMT: ClassVar[str] = "<4I3iHBB"
    LOSS_FMT: ClassVar[str] = "<6I"
    MAG_FMT: ClassVar[str] = "<BxH4I12i"

    @property
    def has_mag(self) -> bool:
        return self.mag_sensor is not None

    @property
    def has_losses(self) -> bool:
        return any(getattr(self, k) is not None for k in LOSS_FIELDS)

    def losses(self) -> Optional[Dict[str, int]]:
        """The loss counters, or None for a protocol 1 device."""
        return {k: int(getattr(self, k) or 0) for k in LOSS_FIELDS} if self.has_losses else None

    def pack(self) -> bytes:
        out = struct.pack(self.FMT, self.t_us, self.dropped_frames, self.i2c_errors, self.samples, self.bias_x,
                          self.bias_y, self.bias_z, self.filter_flags, self.sensor, self.state)
        if self.has_losses or self.has_mag:
            out += struct.pack(self.LOSS_FMT, *(int(getattr(self, k) or 0) for k in LOSS_FIELDS))
        if self.has_mag:
            out += struct.pack(self.MAG_FMT, *(int(getattr(self, k) or 0) for k in MAG_STATUS_FIELDS),
                               *(self.mag_cal or MAGCAL_IDENTITY))
        return out

    @classmethod
    def unpack(cls, p: bytes) -> "Status":
        if len(p) < STATUS_V1_LEN:
            raise PayloadError(f"STATUS payload of {len(p)} bytes, need {STATUS_V1_LEN}")
        st = cls(*struct.unpack_from(cls.FMT, p))
        if len(p) >= STATUS_LEN:
            for k, v in zip(LOSS_FIELDS, struct.unpack_from(cls.LOSS_FMT, p, STATUS_V1_LEN)):
                setattr(st, k, v)
        if len(p) >= STATUS_MAG_LEN:
            m = struct.unpack_from(cls.MAG_FMT, p, STATUS_LEN)
            for k, v in zip(MAG_STATUS_FIELDS, m[:6]):
                setattr(st, k, v)
            st.mag_cal = tuple(m[6:])
        return st

    @property
    def sensor_text(self) -> str:
        return SENSOR_NAMES.get(self.sensor, f"code {self.sensor}")

    def losses_kv(self) -> str:
        """'t_us=... dropped_frames=... rx_overruns=... ...' (the '# device: losses' line of imuq log)."""
        lo = self.losses() or {}
        return " ".join([f"t_us={self.t_us}", f"dropped_frames={self.dropped_frames}"] +
                        [f"{k}={v}" for k, v in lo.items()])

    def losses_text(self) -> str:
        """One line of the loss counters ('n/a' from a protocol 1 device)."""
        lo = self.losses()
        if lo is None:
            return "losses n/a (protocol 1 device)"
        return (f"tx dropped {self.dropped_frames}, rx overruns {lo['rx_overruns']}, bad commands "
                f"{lo['cmd_errors']}, oversize commands {lo['cmd_oversize']}, commands dropped {lo['cmd_dropped']} "
                f"of {lo['cmd_received']}, missed samples {lo['missed_samples']}")


@dataclass
class Text:
    TYPE: ClassVar[int] = FrameType.TEXT
    text: str = ""
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return self.text.encode("utf-8")[:MAX_PAYLOAD]

    @classmethod
    def unpack(cls, p: bytes) -> "Text":
        return cls(clean(bytes(p).decode("utf-8", errors="replace")))  # data: controls escaped (devtext)


@dataclass
class Ack:
    TYPE: ClassVar[int] = FrameType.ACK
    cmd_type: int = 0
    result: int = ACK_OK
    cmd_seq: int = 0
    seq: int = field(default=0, compare=False)
    FMT: ClassVar[str] = "<BBH"

    def pack(self) -> bytes:
        return struct.pack(self.FMT, self.cmd_type, self.result, self.cmd_seq)

    @classmethod
    def unpack(cls, p: bytes) -> "Ack":
        if len(p) < 4:
            raise PayloadError(f"ACK payload of {len(p)} bytes, need 4")
        return cls(*struct.unpack_from(cls.FMT, p))


@dataclass
class SetRate:
    TYPE: ClassVar[int] = FrameType.SET_RATE
    rate_hz: int = 100
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return struct.pack("<H", self.rate_hz)

    @classmethod
    def unpack(cls, p: bytes) -> "SetRate":
        if len(p) < 2:
            raise PayloadError("SET_RATE payload too short")
        return cls(struct.unpack_from("<H", p)[0])


@dataclass
class SetFrames:
    TYPE: ClassVar[int] = FrameType.SET_FRAMES
    mask: int = SEL_ORIENTATION
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return struct.pack("<H", self.mask)

    @classmethod
    def unpack(cls, p: bytes) -> "SetFrames":
        if len(p) < 2:
            raise PayloadError("SET_FRAMES payload too short")
        return cls(struct.unpack_from("<H", p)[0])


@dataclass
class Calibrate:
    TYPE: ClassVar[int] = FrameType.CALIBRATE
    duration_ms: int = 0  # 0: the device's default
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return struct.pack("<H", self.duration_ms)

    @classmethod
    def unpack(cls, p: bytes) -> "Calibrate":
        if len(p) < 2:
            raise PayloadError("CALIBRATE payload too short")
        return cls(struct.unpack_from("<H", p)[0])


@dataclass
class SetTextMode:
    TYPE: ClassVar[int] = FrameType.SET_TEXT_MODE
    enabled: bool = False
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return bytes([1 if self.enabled else 0])

    @classmethod
    def unpack(cls, p: bytes) -> "SetTextMode":
        if len(p) < 1:
            raise PayloadError("SET_TEXT_MODE payload too short")
        return cls(bool(p[0]))


@dataclass
class SetMagcal:
    """One part of the magnetometer calibration: part 0 the offset (uT), 1..3 the matrix rows, Q16.16; the device
    applies it when all MAGCAL_PARTS parts have arrived since the last one applied (magcal_commands)."""
    TYPE: ClassVar[int] = FrameType.SET_MAGCAL
    part: int = 0
    v0: int = 0
    v1: int = 0
    v2: int = 0
    seq: int = field(default=0, compare=False)
    FMT: ClassVar[str] = "<B3i"

    def pack(self) -> bytes:
        return struct.pack(self.FMT, self.part, self.v0, self.v1, self.v2)

    @classmethod
    def unpack(cls, p: bytes) -> "SetMagcal":
        if len(p) < 13:
            raise PayloadError(f"SET_MAGCAL payload of {len(p)} bytes, need 13")
        m = cls(*struct.unpack_from(cls.FMT, p))
        if m.part >= MAGCAL_PARTS:
            raise PayloadError(f"SET_MAGCAL part {m.part}, expected 0..{MAGCAL_PARTS - 1}")
        return m


def magcal_commands(offset_ut: Sequence[float], matrix: Sequence[Sequence[float]]) -> List[SetMagcal]:
    """The SET_MAGCAL commands of a calibration m = M (m_raw - offset): the offset (uT) and the 3x3 matrix rounded
    to Q16.16 (to nearest; ValueError beyond the int32 range or not finite)."""
    vals = [float(x) for x in offset_ut] + [float(x) for row in matrix for x in row]
    if len(vals) != 12:
        raise ValueError("a magnetometer calibration is 3 offsets and a 3x3 matrix")
    q = []
    for x in vals:
        if not math.isfinite(x) or not -32768.0 <= x < 32768.0:
            raise ValueError(f"calibration value {x!r} is not finite or beyond the Q16.16 range")
        q.append(int(math.floor(x * 65536.0 + 0.5)))
    return [SetMagcal(k, *q[3 * k:3 * k + 3]) for k in range(MAGCAL_PARTS)]


@dataclass
class _Empty:
    seq: int = field(default=0, compare=False)

    def pack(self) -> bytes:
        return b""

    @classmethod
    def unpack(cls, p: bytes) -> "_Empty":
        return cls()


@dataclass
class Start(_Empty):
    TYPE: ClassVar[int] = FrameType.START


@dataclass
class Stop(_Empty):
    TYPE: ClassVar[int] = FrameType.STOP


@dataclass
class Reset(_Empty):
    TYPE: ClassVar[int] = FrameType.RESET


@dataclass
class Query(_Empty):
    TYPE: ClassVar[int] = FrameType.QUERY


Message = Union[Hello, Orientation, RawSample, Status, Text, Ack, SetRate, SetFrames, Calibrate, SetTextMode,
                SetMagcal, Start, Stop, Reset, Query]
MESSAGE_TYPES: Dict[int, type] = {cls.TYPE: cls for cls in (Hello, Orientation, RawSample, Status, Text, Ack,
                                                               SetRate, SetFrames, Calibrate, SetTextMode, SetMagcal,
                                                               Start, Stop, Reset, Query)}


def encode_message(msg: Message, seq: int) -> bytes:
    return encode_frame(msg.TYPE, seq, msg.pack())


def parse_frame(frame: Frame) -> Message:
    """The typed message of a frame; PayloadError for a bad payload, KeyError for an unknown type."""
    cls = MESSAGE_TYPES[frame.type]
    msg = cls.unpack(frame.payload)
    msg.seq = frame.seq
    return msg


def message_dict(msg: Message) -> dict:
    """A JSON-ready dict of a message (with its type name)."""
    d = {"type": FrameType(msg.TYPE).name.lower()}
    for f in fields(msg):
        d[f.name] = getattr(msg, f.name)
    return d


# ---- receiver: messages, sequence gaps, resets --------------------------------------------------------------
@dataclass(frozen=True)
class SequenceGap:
    """Frames missing between two received frames (dropped by the device, or lost/corrupted on the link)."""
    expected: int
    got: int
    lost: int


@dataclass(frozen=True)
class DeviceReset:
    """A boot HELLO arrived after the device had been talking: it restarted (sequence numbers restart)."""
    hello: Hello


Event = Union[Message, SequenceGap, DeviceReset]


@dataclass
class ReceiverStats:
    frames: int = 0         # valid frames
    lost: int = 0           # sum of sequence gaps
    gaps: int = 0           # number of gap events
    backwards: int = 0      # sequence went backwards or repeated (not a boot HELLO): tracking restarted
    resets: int = 0         # boot HELLOs after the first frame
    malformed: int = 0      # CRC ok but payload too short for its type
    unknown: int = 0        # CRC ok but unknown frame type
    echoes: int = 0         # frames of a host command type (>= 0x80): the host hearing itself (loop://, a loop-back
                            # cable), not counted in frames
    by_type: Dict[str, int] = field(default_factory=dict)


class Receiver:
    """Bytes in, events out: typed messages (with .seq), SequenceGap and DeviceReset.

    Sequence rule (docs/PROTOCOL.md): the device numbers every frame it produces, 0, 1, ... modulo 2^16, also the
    ones it has to drop; a jump of d in [1, 32767] past the expected number counts d lost frames; a jump backwards
    restarts the tracking. A boot HELLO restarts the numbering without counting anything."""

    def __init__(self, capacity: int = MAX_ENCODED) -> None:
        self.decoder = FrameDecoder(capacity)
        self.stats = ReceiverStats()
        self.hello: Optional[Hello] = None
        self.expected: Optional[int] = None
        self._any = False

    @property
    def link(self) -> DecoderStats:
        return self.decoder.stats

    def feed(self, data: bytes) -> List[Event]:
        events: List[Event] = []
        for frame in self.decoder.feed(data):
            self._frame(frame, events)
        return events

    def _frame(self, frame: Frame, events: List[Event]) -> None:
        st = self.stats
        if frame.type >= 0x80:  # a command: what the host sent, heard back; no device sends one
            st.echoes += 1
            return
        st.frames += 1
        try:
            msg = parse_frame(frame)
        except KeyError:
            st.unknown += 1
            self._track(frame.seq, events)
            return
        except PayloadError:
            st.malformed += 1
            self._track(frame.seq, events)
            return
        name = FrameType(msg.TYPE).name.lower()
        st.by_type[name] = st.by_type.get(name, 0) + 1
        if isinstance(msg, Hello):
            if msg.reason == HELLO_BOOT:
                if self._any:
                    st.resets += 1
                    events.append(DeviceReset(msg))
                self.expected = None
            self.hello = msg
        self._track(frame.seq, events)
        events.append(msg)

    def _track(self, seq: int, events: List[Event]) -> None:
        self._any = True
        if self.expected is not None:
            delta = (seq - self.expected) & 0xFFFF
            if 0 < delta < 0x8000:
                self.stats.lost += delta
                self.stats.gaps += 1
                events.append(SequenceGap(self.expected, seq, delta))
            elif delta >= 0x8000:
                self.stats.backwards += 1
        self.expected = (seq + 1) & 0xFFFF


# ---- plain-text mode ----------------------------------------------------------------------------------------
def format_q16(v: int) -> str:
    """Q16.16 -> decimal with 6 fraction digits, rounded half away from zero (as imuq_format_q16)."""
    m = -v if v < 0 else v
    micro = (m * 2_000_000 + 65536) // 131072
    return f"{'-' if v < 0 else ''}{micro // 1_000_000}.{micro % 1_000_000:06d}"


def text_orientation(o: Orientation) -> str:
    return f"Q,{o.t_us},{format_q16(o.w)},{format_q16(o.x)},{format_q16(o.y)},{format_q16(o.z)}\r\n"


def text_raw(r: RawSample) -> str:
    return f"R,{r.t_us},{r.ax},{r.ay},{r.az},{r.gx},{r.gy},{r.gz}\r\n"


@dataclass
class TextOrientation:
    """An orientation line of text mode (floats, 6 decimals)."""
    t_us: int
    w: float
    x: float
    y: float
    z: float


def parse_text_line(line: str) -> Union[TextOrientation, RawSample, Text, None]:
    """Q lines -> TextOrientation, R lines -> RawSample, '#' lines -> Text; None for anything else."""
    line = line.strip()
    if line.startswith("#"):
        return Text(line[1:].strip())
    parts = line.split(",")
    try:
        if parts[0] == "Q" and len(parts) == 6:
            return TextOrientation(int(parts[1]), *(float(p) for p in parts[2:]))
        if parts[0] == "R" and len(parts) == 8:
            return RawSample(*(int(p) for p in parts[1:]))
    except ValueError:
        return None
    return None


def iter_messages(events: Iterable[Event]) -> Iterable[Message]:
    for ev in events:
        if not isinstance(ev, (SequenceGap, DeviceReset)):
            yield ev
