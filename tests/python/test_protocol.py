"""The Python wire codec (imuq.protocol) against the C codec (through ctypes) and against the spec.

Differential: encoder output byte-identical, decoder frames and error counters identical on any byte string.
Robustness: random streams, bit flips, inserted/deleted bytes, split reads of every size; every intact frame is
recovered; the decoder is total. Sequence tracking: exact drop counts across the 16-bit wraparound; resets."""
from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path
from typing import List, Tuple

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from imuq import protocol as P
from imuq._native import frame as C

ROOT = Path(__file__).resolve().parents[2]

u8 = st.integers(0, 255)
u16 = st.integers(0, 0xFFFF)
u32 = st.integers(0, 0xFFFFFFFF)
i16 = st.integers(-32768, 32767)
i32 = st.integers(-(2 ** 31), 2 ** 31 - 1)


@st.composite
def runs(draw, max_len: int = 700) -> bytes:
    """Bytes built from runs: long zero-free runs (around the 254-byte COBS block), zeros, random bytes."""
    out = bytearray()
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.integers(0, 3))
        if kind == 0:
            n = draw(st.sampled_from([1, 252, 253, 254, 255, 256, 507, 508, 509]))
            out += bytes([draw(st.integers(1, 255))]) * n
        elif kind == 1:
            out += b"\x00" * draw(st.integers(1, 4))
        else:
            out += draw(st.binary(max_size=60))
    return bytes(out[:max_len])


payloads = st.binary(max_size=P.MAX_PAYLOAD) | runs(P.MAX_PAYLOAD)
frames = st.tuples(u8, u16, payloads)


# ---- CRC / COBS / frame encoding: byte-identical -------------------------------------------------------------
def test_crc_check_value() -> None:
    assert P.crc16(b"123456789") == P.CRC_CHECK == 0x29B1
    assert C.crc16(b"123456789") == 0x29B1


@given(st.binary(max_size=400))
def test_crc_matches_c(data: bytes) -> None:
    assert P.crc16(data) == C.crc16(data)


@given(st.binary(max_size=700) | runs())
def test_cobs_encode_matches_c_and_roundtrips(data: bytes) -> None:
    enc = P.cobs_encode(data)
    assert enc == C.cobs_encode(data)
    assert 0 not in enc
    assert len(enc) <= P.cobs_max_encoded(len(data))
    assert P.cobs_decode(enc) == data


@given(st.binary(max_size=300) | runs(300))
def test_cobs_decode_matches_c_on_any_bytes(data: bytes) -> None:
    c = C.cobs_decode(data)
    try:
        p = P.cobs_decode(data)
    except P.CobsError:
        p = None
    assert p == c


@given(frames)
def test_encode_frame_matches_c(fr: Tuple[int, int, bytes]) -> None:
    t, s, p = fr
    wire = P.encode_frame(t, s, p)
    assert wire == C.frame_encode(t, s, p)
    assert wire[-1] == 0 and 0 not in wire[:-1]
    assert len(wire) <= P.MAX_WIRE


def test_encode_frame_rejects_oversize_payload() -> None:
    with pytest.raises(ValueError):
        P.encode_frame(1, 0, bytes(P.MAX_PAYLOAD + 1))
    assert C.frame_encode(1, 0, bytes(P.MAX_PAYLOAD + 1)) is None


def test_known_frame_bytes_from_the_doc() -> None:
    # docs/PROTOCOL.md, "Example": SET_RATE 100 Hz with seq 7
    assert P.encode_message(P.SetRate(100), 7).hex(" ") == "03 81 07 02 64 03 4e 0f 00"


# ---- decoding: the Python decoder is the C decoder -----------------------------------------------------------
def _split(data: bytes, cuts: List[int]) -> List[bytes]:
    pts = sorted({c % (len(data) + 1) for c in cuts})
    out, prev = [], 0
    for c in pts + [len(data)]:
        out.append(data[prev:c])
        prev = c
    return out


@settings(max_examples=500)
@given(st.lists(frames | st.binary(max_size=40), max_size=8), st.lists(st.integers(0, 5000), max_size=10),
       st.sampled_from([P.MAX_ENCODED, 16, 300]))
def test_decoder_matches_c_on_any_stream(parts, cuts, capacity) -> None:
    stream = b"".join(P.encode_frame(*x) if isinstance(x, tuple) else x for x in parts)
    py, c = P.FrameDecoder(capacity), C.Decoder(capacity)
    got_p, got_c = [], []
    for chunk in _split(stream, cuts):
        got_p += [(f.type, f.seq, f.payload) for f in py.feed(chunk)]
        got_c += c.feed(chunk)
    assert got_p == got_c
    assert vars(py.stats) == c.stats


MUTATIONS = st.lists(st.tuples(st.integers(0, 10 ** 6), st.sampled_from(["flip", "zero", "del", "ins"]),
                               st.integers(0, 255)), max_size=6)


def _mutate(frames_: List[Tuple[int, int, bytes]], muts) -> Tuple[bytes, List[bool]]:
    """Encodes frames, applies mutations; returns the stream and, per frame, whether it is intact (none of its
    bytes hit, nothing inserted into it, and the delimiter before it untouched)."""
    wires = [P.encode_frame(*f) for f in frames_]
    stream = bytearray(b"".join(wires))
    spans, pos = [], 0
    for w in wires:
        spans.append((pos, pos + len(w) - 1))
        pos += len(w)
    damaged = [False] * len(stream)
    ops = {}
    for at, op, val in muts:
        if not stream:
            break
        i = at % len(stream)
        ops[i] = (op, val)
        damaged[i] = True
    out = bytearray()
    for i, b in enumerate(stream):
        op, val = ops.get(i, (None, 0))
        if op is None:
            out.append(b)
        elif op == "flip":
            out.append(b ^ (1 << (val % 8)))
        elif op == "zero":
            out.append(0 if b else 1)
        elif op == "ins":
            out += bytes([val, (val * 7 + 1) & 0xFF])
            out.append(b)
        # "del": dropped
    intact = []
    for k, (s, e) in enumerate(spans):
        ok = not any(damaged[s:e + 1])
        if k > 0 and damaged[s - 1]:
            ok = False
        intact.append(ok)
    return bytes(out), intact


def _is_subsequence(needles, hay) -> bool:
    it = iter(hay)
    return all(any(n == h for h in it) for n in needles)


@settings(max_examples=400)
@given(st.lists(frames, min_size=1, max_size=10), MUTATIONS, st.lists(st.integers(0, 5000), max_size=12))
def test_every_intact_frame_recovered(frames_, muts, cuts) -> None:
    stream, intact = _mutate(frames_, muts)
    want = [f for f, ok in zip(frames_, intact) if ok]
    for dec in (P.FrameDecoder(), C.Decoder()):
        got = []
        for chunk in _split(stream, cuts):
            out = dec.feed(chunk)
            got += [(f.type, f.seq, f.payload) if isinstance(f, P.Frame) else f for f in out]
        assert _is_subsequence(want, got)
        # frames that came out are real frames (a damaged one passing CRC-16 would be a 2^-16 event)
        assert all(g in frames_ for g in got)


def test_split_reads_of_every_size() -> None:
    frames_ = [(P.FrameType.ORIENTATION, i, bytes(range(i * 11 % 200))) for i in range(12)]
    frames_.append((P.FrameType.TEXT, 99, b"\xff" * 250))
    stream = b"\x00" + b"".join(P.encode_frame(*f) for f in frames_)
    for size in range(1, len(stream) + 1):
        dec = P.FrameDecoder()
        got = []
        for i in range(0, len(stream), size):
            got += [(f.type, f.seq, f.payload) for f in dec.feed(stream[i:i + size])]
        assert got == frames_, size
        assert dec.stats.frames == len(frames_) and dec.stats.errors == 0
    # and the C decoder, for a few sizes
    for size in (1, 2, 3, 7, 64, 257, 258, len(stream)):
        c = C.Decoder()
        got = []
        for i in range(0, len(stream), size):
            got += c.feed(stream[i:i + size])
        assert got == frames_


@given(st.binary(max_size=3000), st.lists(st.integers(0, 4000), max_size=8))
def test_decoder_is_total(data: bytes, cuts) -> None:
    rx = P.Receiver()
    for chunk in _split(data, cuts):
        rx.feed(chunk)  # never raises
    assert rx.link.bytes == len(data)
    assert rx.link.frames + rx.link.errors <= data.count(0)


def test_corrupt_byte_costs_one_frame() -> None:
    frames_ = [(P.FrameType.RAW, i, bytes([i + 1]) * 16) for i in range(20)]
    stream = bytearray(b"".join(P.encode_frame(*f) for f in frames_))
    stream[5 * 24 + 7] ^= 0x04  # a payload byte of frame 5 (each wire frame is 24 bytes)
    dec = P.FrameDecoder()
    got = [f.seq for f in dec.feed(bytes(stream))]
    assert got == [i for i in range(20) if i != 5]
    assert dec.stats.crc_errors == 1


def test_oversize_and_short_frames_counted() -> None:
    dec = P.FrameDecoder()
    frames_ = dec.feed(b"\x55" * 1000 + b"\x00" + b"\x03\x01\x02\x00" + P.encode_frame(3, 1, b"ok"))
    assert [(f.type, f.seq, f.payload) for f in frames_] == [(3, 1, b"ok")]
    assert dec.stats.oversize == 1 and dec.stats.short_frames == 1


# ---- payloads: Python and C agree ----------------------------------------------------------------------------
@given(u32, i32, i32, i32, i32, u16)
def test_orientation_payload_matches_c(t, w, x, y, z, fl) -> None:
    o = P.Orientation(t, w, x, y, z, fl)
    b = o.pack()
    assert b == C.pack_orientation(t, w, x, y, z, fl)
    assert P.Orientation.unpack(b) == o
    c = C.unpack_orientation(b)
    assert (c.t_us, c.q.w, c.q.x, c.q.y, c.q.z, c.flags) == (t, w, x, y, z, fl)


@given(u32, st.tuples(*([i16] * 6)))
def test_raw_payload_matches_c(t, counts) -> None:
    r = P.RawSample(t, *counts)
    b = r.pack()
    assert b == C.pack_raw(t, *counts)
    assert P.RawSample.unpack(b) == r


@given(st.tuples(u32, u32, u32, u32, i32, i32, i32, u16, u8, u8), st.none() | st.tuples(*([u32] * 6)))
def test_status_payload_matches_c(v, losses) -> None:
    s = P.Status(*v, *(losses or ()))
    b = s.pack()
    assert b == C.pack_status(*v, losses=losses)
    assert len(b) == (P.STATUS_LEN if losses else P.STATUS_V1_LEN)
    assert P.Status.unpack(b) == s
    c = C.unpack_status(b)
    assert c.has_losses == (losses is not None)
    if losses:
        assert tuple(getattr(c.losses, k) for k in P.LOSS_FIELDS) == losses == tuple(s.losses().values())
    # a protocol 1 receiver reads the first 32 bytes as before; any receiver ignores what follows the 56
    assert P.Status.unpack(b[:P.STATUS_V1_LEN]) == P.Status(*v)
    assert P.Status.unpack(b + b"\x99" * 7) == s


def test_status_of_a_protocol_1_device() -> None:
    old = P.Status(t_us=5, dropped_frames=1, samples=9).pack()
    assert len(old) == 32
    st = P.Status.unpack(old)
    assert st.losses() is None and st.cmd_dropped is None and "n/a" in st.losses_text()
    assert C.unpack_status(old).has_losses == 0


@given(st.tuples(*([u8] * 8), u16, u16, u16, u8), st.text(st.characters(min_codepoint=32, max_codepoint=126),
                                                             max_size=32))
def test_hello_payload_matches_c(v, board) -> None:
    names = ["protocol_version", "fw_major", "fw_minor", "fw_patch", "sensor_id", "gyro_range", "accel_range",
             "arith", "sample_rate_hz", "output_rate_hz", "frame_mask", "reason"]
    h = P.Hello(*v, board=board)
    b = h.pack()
    assert b == C.pack_hello(dict(zip(names, v), board=board))
    assert P.Hello.unpack(b) == h


# ---- protocol 3: the magnetometer parts ---------------------------------------------------------------------
@given(u32, st.tuples(*([i16] * 6)), st.tuples(i16, i16, i16, u8))
def test_raw_with_magnetometer_matches_c(t, counts, mag) -> None:
    r = P.RawSample(t, *counts, *mag)
    b = r.pack()
    assert len(b) == P.RAW_MAG_LEN and b == C.pack_raw(t, *counts, mag=mag)
    assert P.RawSample.unpack(b) == r
    c = C.unpack_raw(b)
    assert c.has_mag == 1 and (c.mx, c.my, c.mz, c.mag_flags) == mag
    assert r.mag_new == bool(mag[3] & P.RAW_MAG_NEW)
    # a receiver of version 2 reads the first 16 bytes as before; a 16-byte RAW has no magnetometer part
    assert P.RawSample.unpack(b[:16]) == P.RawSample(t, *counts)
    assert P.RawSample.unpack(b[:16]).mag_flags is None and C.unpack_raw(b[:16]).has_mag == 0
    assert C.unpack_raw(b[:P.RAW_MAG_LEN - 1]).has_mag == 0
    assert P.RawSample.unpack(b[:P.RAW_MAG_LEN - 1]).mag_flags is None


@given(st.tuples(u32, u32, u32, u32, i32, i32, i32, u16, u8, u8), st.tuples(*([u32] * 6)),
       st.tuples(u8, u16, u32, u32, u32, u32), st.tuples(*([i32] * 12)))
def test_status_with_magnetometer_matches_c(v, losses, mag, cal) -> None:
    s = P.Status(*v, *losses, *mag, mag_cal=cal)
    b = s.pack()
    assert len(b) == P.STATUS_MAG_LEN and b == C.pack_status(*v, losses=losses, mag=mag, mag_cal=cal)
    assert P.Status.unpack(b) == s and s.has_mag
    c = C.unpack_status(b)
    assert c.has_mag == 1 and c.has_losses == 1
    assert (c.mag_sensor, c.heading_flags, c.mag_samples, c.mag_overflows, c.mag_skipped, c.mag_errors) == mag
    assert tuple(c.mag_cal) == cal
    # a receiver of version 2 reads the 56 bytes it knows
    old = P.Status.unpack(b[:P.STATUS_LEN])
    assert old == P.Status(*v, *losses) and not old.has_mag and C.unpack_status(b[:P.STATUS_LEN]).has_mag == 0
    assert C.unpack_status(b[:P.STATUS_MAG_LEN - 1]).has_mag == 0


@given(st.tuples(*([u8] * 8), u16, u16, u16, u8), st.text(st.characters(min_codepoint=32, max_codepoint=126),
                                                             max_size=32),
       st.tuples(u8, u8, u16, u16, u16), st.tuples(*([i32] * 12)))
def test_hello_with_magnetometer_matches_c(v, board, mag, cal) -> None:
    names = ["protocol_version", "fw_major", "fw_minor", "fw_patch", "sensor_id", "gyro_range", "accel_range",
             "arith", "sample_rate_hz", "output_rate_hz", "frame_mask", "reason"]
    mnames = ["mag_chip", "mag_id", "mag_rate_hz", "mag_num", "mag_den"]
    h = P.Hello(*v, board=board, **dict(zip(mnames, mag)), mag_cal=cal)
    b = h.pack()
    assert len(b) == 16 + len(board) + P.HELLO_MAG_LEN
    assert b == C.pack_hello(dict(zip(names, v), board=board, has_mag_info=1, **dict(zip(mnames, mag)),
                                  mag_cal=cal))
    assert P.Hello.unpack(b) == h
    c = C.unpack_hello(b)
    assert c.has_mag_info == 1 and (c.mag_chip, c.mag_id, c.mag_rate_hz, c.mag_num, c.mag_den) == mag
    assert tuple(c.mag_cal) == cal
    # a version 2 device's HELLO (no magnetometer part): n/a, not "none"
    old = P.Hello.unpack(b[:16 + len(board)])
    assert old.mag_chip is None and not old.has_mag and old.mag_text == "n/a"
    assert C.unpack_hello(b[:16 + len(board)]).has_mag_info == 0
    assert "mag=" in h.describe() and "mag=" not in old.describe()


def test_hello_says_six_axis_without_a_magnetometer() -> None:
    h = P.Hello.unpack(P.Hello(board="qemu-m0", mag_chip=P.MAG_NONE).pack())
    assert h.mag_chip == P.MAG_NONE and not h.has_mag and " mag=none " in h.describe()


def test_set_magcal_matches_c() -> None:
    cmds = P.magcal_commands((1.5, -2.25, 40.0), ((1.0, 0.01, 0.0), (0.01, 0.98, -0.002), (0.0, -0.002, 1.03)))
    assert [c.part for c in cmds] == [0, 1, 2, 3]
    assert (cmds[0].v0, cmds[0].v1, cmds[0].v2) == (98304, -147456, 2621440)
    assert (cmds[1].v0, cmds[1].v1) == (65536, round(0.01 * 65536))
    for c in cmds:
        b = c.pack()
        assert len(b) == 13 and b == C.pack_magcal_part(c.part, c.v0, c.v1, c.v2)
        (fr,) = P.FrameDecoder().feed(P.encode_message(c, 9))
        assert P.parse_frame(fr) == c
        r = C.unpack_magcal_part(b)
        assert (r.part, tuple(r.v)) == (c.part, (c.v0, c.v1, c.v2))
    bad = P.SetMagcal(4, 1, 2, 3).pack()
    assert C.unpack_magcal_part(bad) is None
    with pytest.raises(P.PayloadError):
        P.SetMagcal.unpack(bad)
    with pytest.raises(ValueError):
        P.magcal_commands((float("nan"), 0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(ValueError):
        P.magcal_commands((0, 0, 0), ((1, 0, 0), (0, 1, 0)))


@given(u8, u8, u16)
def test_ack_payload_matches_c(t, r, s) -> None:
    a = P.Ack(t, r, s)
    assert a.pack() == C.pack_ack(t, r, s)
    assert P.Ack.unpack(a.pack()) == a


@given(st.binary(max_size=130))
def test_unpack_accepts_or_rejects_like_c(data: bytes) -> None:
    for cls, cun in ((P.Hello, C.unpack_hello), (P.Orientation, C.unpack_orientation), (P.RawSample, C.unpack_raw),
                     (P.Status, C.unpack_status), (P.Ack, C.unpack_ack),
                     (P.SetMagcal, C.unpack_magcal_part)):
        try:
            cls.unpack(data)
            ok = True
        except P.PayloadError:
            ok = False
        assert ok == (cun(data) is not None)


def test_command_payloads() -> None:
    assert P.SetRate(500).pack() == b"\xf4\x01"
    assert P.SetFrames(P.SEL_ORIENTATION | P.SEL_RAW).pack() == b"\x03\x00"
    assert P.Calibrate(2000).pack() == b"\xd0\x07"
    assert P.SetTextMode(True).pack() == b"\x01"
    for cls in (P.Start, P.Stop, P.Reset, P.Query):
        assert cls().pack() == b""
    for msg in (P.SetRate(7), P.SetFrames(5), P.Calibrate(9), P.SetTextMode(True), P.Start(), P.Query()):
        (fr,) = P.FrameDecoder().feed(P.encode_message(msg, 3))
        assert P.parse_frame(fr) == msg


# ---- text mode ---------------------------------------------------------------------------------------------
def _exact_6(v: int) -> str:
    q = Fraction(abs(v), 65536) * 10 ** 6
    micro = int(q) + (1 if q - int(q) >= Fraction(1, 2) else 0)  # half away from zero on the magnitude
    return f"{'-' if v < 0 else ''}{micro // 10 ** 6}.{micro % 10 ** 6:06d}"


@given(i32)
def test_format_q16_exact_and_matches_c(v: int) -> None:
    assert P.format_q16(v) == _exact_6(v) == C.format_q16(v)


@given(u32, i32, i32, i32, i32, st.tuples(*([i16] * 6)))
def test_text_lines_match_c(t, w, x, y, z, counts) -> None:
    line = P.text_orientation(P.Orientation(t, w, x, y, z))
    assert line == C.text_orientation(t, w, x, y, z)
    parsed = P.parse_text_line(line)
    assert isinstance(parsed, P.TextOrientation) and parsed.t_us == t
    assert abs(parsed.w - w / 65536) <= 5e-7 + 1e-12  # 6 decimals, round half away: exactly 5e-7 at a tie
    raw = P.text_raw(P.RawSample(t, *counts))
    assert raw == C.text_raw(t, *counts)
    assert P.parse_text_line(raw) == P.RawSample(t, *counts)


# ---- receiver: sequence gaps and resets --------------------------------------------------------------------
@given(u16, st.lists(st.integers(1, 3000), min_size=1, max_size=40))
def test_sequence_gaps_counted_exactly_across_wraparound(start: int, steps: List[int]) -> None:
    rx = P.Receiver()
    seq = start
    stream = P.encode_message(P.Orientation(), seq)
    want_lost = 0
    for s in steps:
        want_lost += s - 1
        seq = (seq + s) & 0xFFFF
        stream += P.encode_message(P.Orientation(), seq)
    events = rx.feed(stream)
    gaps = [e for e in events if isinstance(e, P.SequenceGap)]
    assert rx.stats.lost == want_lost == sum(g.lost for g in gaps)
    assert rx.stats.gaps == sum(1 for s in steps if s > 1)
    assert rx.stats.backwards == 0


def test_corrupted_frame_is_counted_as_crc_error_and_as_lost() -> None:
    wires = [bytearray(P.encode_message(P.Orientation(t_us=i), i)) for i in range(65530, 65546)]
    wires[3][4] ^= 0xFF  # seq 65533 corrupted
    rx = P.Receiver()
    ev = rx.feed(b"".join(bytes(w) for w in wires))
    assert rx.link.crc_errors == 1
    assert [e for e in ev if isinstance(e, P.SequenceGap)] == [P.SequenceGap(65533, 65534, 1)]
    assert rx.stats.lost == 1


def test_device_reset_noticed() -> None:
    rx = P.Receiver()
    s = P.encode_message(P.Hello(board="b"), 0) + b"".join(P.encode_message(P.Orientation(), i) for i in (1, 2, 3))
    s += P.encode_message(P.Hello(board="b", reason=P.HELLO_QUERY), 4)  # a query answer is no reset
    s += P.encode_message(P.Hello(board="b2"), 0) + P.encode_message(P.Orientation(), 1)
    ev = rx.feed(s)
    resets = [e for e in ev if isinstance(e, P.DeviceReset)]
    assert len(resets) == 1 and resets[0].hello.board == "b2"
    assert rx.stats.resets == 1 and rx.stats.lost == 0 and rx.stats.backwards == 0
    assert rx.hello is not None and rx.hello.board == "b2"


# ---- the document matches the code -------------------------------------------------------------------------
def test_protocol_doc_matches_code() -> None:
    doc = (ROOT / "docs" / "PROTOCOL.md").read_text()
    header = (ROOT / "lib" / "include" / "imuq" / "frame.h").read_text()
    rows = dict(re.findall(r"^\|\s*`?(0x[0-9A-Fa-f]{2})`?\s*\|\s*`?([A-Z_]+)`?\s*\|", doc, re.M))
    assert {int(k, 16): v for k, v in rows.items()} == {int(t): t.name for t in P.FrameType}
    enum = dict((name, int(v, 16)) for name, v in re.findall(r"IMUQ_FT_([A-Z_]+) = (0x[0-9A-F]{2})", header))
    assert enum == {t.name: int(t) for t in P.FrameType}
    assert "0x29B1" in doc and "0x1021" in doc and "0xFFFF" in doc
    for name, value in (("FRAME_MAX_PAYLOAD", P.MAX_PAYLOAD), ("HELLO_LEN", 16), ("ORIENTATION_LEN", 22),
                        ("RAW_LEN", 16), ("STATUS_LEN", 56), ("STATUS_V1_LEN", 32), ("ACK_LEN", 4),
                        ("PROTOCOL_VERSION", P.PROTOCOL_VERSION)):
        m = re.search(rf"#define IMUQ_{name} (\d+)u", header)
        assert m and int(m.group(1)) == value, name
    # each payload size stated in the doc ("HELLO payload: 16 bytes ...") matches the packers
    sizes = dict(re.findall(r"^### ([A-Z_]+) .*?\((\d+) bytes", doc, re.M))
    assert int(sizes["ORIENTATION"]) == len(P.Orientation().pack()) == 22
    assert int(sizes["RAW"]) == len(P.RawSample().pack()) == 16
    assert int(sizes["STATUS"]) == len(P.Status(rx_overruns=0).pack()) == 56
    assert "32 in protocol 1" in doc
    # the loss counters' table rows name the Python fields in order
    rows = re.findall(r"^\|\s*(\d+)\s*\|\s*uint32\s*\|\s*`([a-z_]+)`", doc, re.M)
    assert [(int(o), n) for o, n in rows] == [(32 + 4 * i, k) for i, k in enumerate(P.LOSS_FIELDS)]
    assert f"(version {P.PROTOCOL_VERSION})" in doc
    assert int(sizes["ACK"]) == len(P.Ack().pack()) == 4
    assert int(sizes["HELLO"]) == len(P.Hello().pack()) == 16
