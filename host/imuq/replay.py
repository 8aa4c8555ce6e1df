"""Replay an IMU recording through the C library: CSV in (t,gx,gy,gz,ax,ay,az; s, rad/s, m/s^2), orientation out.

Conventions (docs/FILTER.md): the first sample sets the start time and the initial attitude (from its
accelerometer in ahrs mode; identity in gyro mode); each later sample's rate holds over the interval since the
previous sample. The Q16 path takes the SI samples at full precision (rate25 = rad/s x 2^25 and Q16 g, rounded to
nearest: the library's sensor-agnostic entry); with quantize, they are first rounded to the counts an MPU-6050 at
the given full-scale ranges would have reported (saturating at -32768..32767) and run through the raw-counts path
as the firmware does. The float path takes the SI values as they are.

With a magnetometer (mx,my,mz uT columns in the IMU CSV, or a separate t,mx,my,mz file matched causally:
imuq.magnetometer) the estimate is the 9-axis one: the 6-axis filter and the heading module of the C library
(imuq._native.heading.Filter9), each magnetometer sample at the first IMU sample at or after its time.
"""
from __future__ import annotations

import math
import re
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import NDArray

from . import convention, csvio
from . import magnetometer as magin
from ._native import ahrs as native

PathLike = Union[str, Path]
GRAVITY = 9.80665


class ReplayError(ValueError):
    """A malformed input (the message names the line or sample)."""


def quantise(gyro: np.ndarray, accel: np.ndarray, gyro_range_dps: int = 2000, accel_range_g: int = 16
             ) -> np.ndarray:
    """SI samples -> MPU-6050 counts (N,6) int16 ax,ay,az,gx,gy,gz: round to nearest, saturate at 16 bits."""
    g_lsb = native.gyro_lsb_per_dps(gyro_range_dps) * 180.0 / math.pi  # counts per rad/s
    a_lsb = native.accel_lsb_per_g(accel_range_g) / GRAVITY           # counts per m/s^2
    counts = np.hstack([np.asarray(accel, np.float64) * a_lsb, np.asarray(gyro, np.float64) * g_lsb])
    return np.clip(np.rint(counts), -32768, 32767).astype(np.int16)


def dt_from_t_us(t_us: np.ndarray) -> np.ndarray:
    """Per-sample dt (uint32 us): 0 for the first sample, then the difference to the previous timestamp."""
    t = np.asarray(t_us, np.int64)
    dt = np.zeros(len(t), np.int64)
    dt[1:] = np.diff(t)
    if np.any(dt < 0):
        i = int(np.argmax(dt < 0))
        raise ReplayError(f"sample {i + 1}: time goes backwards")
    return np.minimum(dt, 0xFFFFFFFF).astype(np.uint32)


def rate25_from_counts(gyro_counts: np.ndarray, gyro_range_dps: int) -> np.ndarray:
    """counts -> rad/s x 2^25 exactly as imuq_gyro_to_rate25 (round(c*scale/2^15), ties away from zero)."""
    c = np.asarray(gyro_counts, np.int64)
    m = np.abs(c) * native.gyro_scale(gyro_range_dps)
    r = (m + (1 << 14)) >> 15
    return np.where(c < 0, -r, r).astype(np.int32)


def replay_raw(raw_counts: np.ndarray, t_us: Sequence[int], gyro_range_dps: int = 2000, accel_range_g: int = 16,
               settings: Optional[native.Settings] = None) -> np.ndarray:
    """Run the Q16 filter over raw counts (N,6) ax,ay,az,gx,gy,gz with timestamps t_us (N,): the Q16 quaternions
    (N,4) int32 w,x,y,z after each sample -- what firmware calling imuq_ahrs_update_raw_q16 with the same samples
    (dt 0 for the first) produces bit for bit."""
    q, _ = native.ahrs_q16_run(np.asarray(raw_counts), dt_from_t_us(np.asarray(t_us)), gyro_range_dps,
                               accel_range_g, settings)
    return q


def estimate(t: np.ndarray, gyro: np.ndarray, accel: np.ndarray, arith: str = "q16", mode: str = "ahrs",
             gyro_range_dps: int = 2000, accel_range_g: int = 16, quantize: bool = False) -> np.ndarray:
    """Orientation (N,4) float64 w,x,y,z body->earth for SI samples, by the C library. The Q16 path takes the
    samples at full precision (rate25 and Q16 g: the library's sensor-agnostic entry); quantize=True first rounds
    them to the counts an MPU-6050 at the given ranges would report (and saturates), then runs the raw-counts
    path as the firmware does. The ranges also set the gyro saturation threshold."""
    t_us = np.rint(np.asarray(t, np.float64) * 1e6).astype(np.int64)
    q = EstimateStream(arith, mode, gyro_range_dps, accel_range_g, quantize).run(t_us, gyro, accel)
    return q.astype(np.float64) / 65536.0 if arith == "q16" else q.astype(np.float64)


class EstimateStream:
    """estimate() block by block: each block continues the filter where the previous one ended (the first sample
    of the whole run has dt 0). t in s, gyro rad/s, accel m/s^2 (N,3)."""

    def __init__(self, arith: str = "q16", mode: str = "ahrs", gyro_range_dps: int = 2000,
                 accel_range_g: int = 16, quantize: bool = False) -> None:
        if arith not in ("q16", "f32"):
            raise ValueError(f"arith must be q16 or f32, not {arith!r}")
        if mode not in ("ahrs", "gyro"):
            raise ValueError(f"mode must be ahrs or gyro, not {mode!r}")
        self.arith, self.mode, self.quantize = arith, mode, quantize and arith == "q16"
        self.gyro_range_dps, self.accel_range_g = gyro_range_dps, accel_range_g
        self.filter: Optional[native.Filter] = None
        self.integrator: Optional[native.Integrator] = None
        if mode == "ahrs":
            self.filter = native.Filter(arith, gyro_range_dps, accel_range_g)
        else:
            self.integrator = native.Integrator(arith)
        self.last_t_us: Optional[int] = None

    def run(self, t_us: np.ndarray, gyro: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """Quaternions of the block: Q16 int32 (arith q16) or float32 (f32), (N, 4)."""
        t_us = np.asarray(t_us, np.int64)
        if len(t_us) == 0:
            return np.zeros((0, 4), np.int32 if self.arith == "q16" else np.float32)
        prev = t_us[0] if self.last_t_us is None else self.last_t_us
        dt = np.diff(t_us, prepend=prev)
        if np.any(dt < 0):
            i = int(np.argmax(dt < 0))
            raise ReplayError(f"sample {i + 1}: time goes backwards")
        self.last_t_us = int(t_us[-1])
        dt = np.minimum(dt, 0xFFFFFFFF).astype(np.uint32)
        if self.filter is not None:
            if self.quantize:
                q, _ = self.filter.run_raw(quantise(gyro, accel, self.gyro_range_dps, self.accel_range_g), dt)
            else:
                q, _ = self.filter.run_si(gyro, accel, dt)
            return q
        assert self.integrator is not None
        if self.arith == "f32":
            return self.integrator.run(np.asarray(gyro, np.float32), dt)
        if self.quantize:
            r25 = rate25_from_counts(quantise(gyro, accel, self.gyro_range_dps, self.accel_range_g)[:, 3:6],
                                     self.gyro_range_dps)
        else:
            lim = float(2**31 - 1)
            r25 = np.clip(np.rint(np.asarray(gyro, np.float64) * native.RATE25_ONE), -lim, lim).astype(np.int32)
        return self.integrator.run(r25, dt)


class EstimateStream9:
    """The 9-axis estimate block by block (imuq._native.heading.Filter9: the 6-axis filter, then the heading
    module on the same instant): run(t_us, gyro, accel, mag_ut, mag_ok) as EstimateStream.run, plus the
    heading flags of the last block (hflags)."""

    def __init__(self, arith: str = "q16", gyro_range_dps: int = 2000, accel_range_g: int = 16) -> None:
        from ._native import heading
        if arith not in ("q16", "f32"):
            raise ValueError(f"arith must be q16 or f32, not {arith!r}")
        self.arith = arith
        self.filter = heading.Filter9(arith=arith, gyro_range_dps=gyro_range_dps, accel_range_g=accel_range_g)
        self.last_t_us: Optional[int] = None
        self.hflags = np.zeros(0, np.uint32)

    def run(self, t_us: np.ndarray, gyro: np.ndarray, accel: np.ndarray, mag_ut: np.ndarray,
            mag_ok: np.ndarray) -> np.ndarray:
        t_us = np.asarray(t_us, np.int64)
        if len(t_us) == 0:
            return np.zeros((0, 4), np.int32 if self.arith == "q16" else np.float32)
        prev = t_us[0] if self.last_t_us is None else self.last_t_us
        dt = np.diff(t_us, prepend=prev)
        if np.any(dt < 0):
            i = int(np.argmax(dt < 0))
            raise ReplayError(f"sample {i + 1}: time goes backwards")
        self.last_t_us = int(t_us[-1])
        dt = np.minimum(dt, 0xFFFFFFFF).astype(np.uint32)
        q, _, hflags = self.filter.run_si(gyro, accel, dt, np.asarray(mag_ut, np.float64).reshape(-1, 3),
                                          np.asarray(mag_ok, bool).reshape(-1))
        self.hflags = np.asarray(hflags)
        return q


def replay_file(src: PathLike, dst: PathLike, arith: str = "q16", mode: str = "ahrs", gyro_range_dps: int = 2000,
                accel_range_g: int = 16, progress: Optional[Callable[[int, int], None]] = None,
                frame: str = "enu", quantize: bool = False, mag: Optional[PathLike] = None,
                mag_counts: Optional[magin.MagCounts] = None, use_mag: bool = True,
                magcal: Optional[PathLike] = None) -> int:
    """imu.csv (or .csv.gz) -> est.csv (quaternions in the frame convention `frame`, imuq.convention), in blocks
    (memory does not grow with the file); returns the number of rows. Raises ReplayError (no output written) on
    bad input: the message names the line. An 'imuq log --raw' file gives its SI columns, with a fresh filter after
    each device reset. A magnetometer -- mx,my,mz columns of the IMU CSV (header t,gx,gy,gz,ax,ay,az,mx,my,mz; an
    empty field: no sample on that row) or the file `mag` (t,mx,my,mz) -- gives the 9-axis estimate (mode ahrs, not
    quantize; use_mag=False ignores the columns, not the file); what became of its samples is added to
    mag_counts. magcal: an `imuq magcal` JSON applied to every magnetometer sample first, m = M (m_raw - offset)
    (in float64 here: the SI path; the firmware applies the same in C, imuq_magcal_apply_*)."""
    raw_log = is_raw_log(src)
    try:
        has_cols = not raw_log and magin.header_has_mag(csvio.leading_lines(src, max_lines=10000)[1])
    except csvio.CsvFormatError as exc:
        raise ReplayError(str(exc)) from None
    use_cols = has_cols and use_mag and mode == "ahrs"  # the gyro integrator reads the gyro alone
    nine = use_cols or mag is not None
    if nine and mode != "ahrs":
        raise ReplayError("a magnetometer file needs --mode ahrs (the gyro integrator has no heading correction)")
    if nine and quantize and arith == "q16":
        raise ReplayError("--quantize with a magnetometer is not supported (the 9-axis replay takes the SI "
                          "samples): add --no-mag for the 6-axis quantized replay")
    if use_cols and mag is not None:
        raise ReplayError(f"{src} has mx,my,mz columns and a magnetometer file is given too: add --no-mag to "
                          f"fuse the file's instead of the columns")
    counts = mag_counts if mag_counts is not None else magin.MagCounts()
    cal = None
    if magcal is not None:
        from .magcal import MagcalError, load
        if not nine:
            raise ReplayError("--magcal needs a magnetometer (mx,my,mz columns or --mag FILE)")
        try:
            cal = load(magcal)
        except MagcalError as exc:
            raise ReplayError(str(exc)) from None
    cols = csvio.IMU_COLUMNS + (magin.MAG_COLUMNS if has_cols else ())
    reader = csvio.TableReader(src, cols, exact=not raw_log, progress=progress,
                               allow_time_resets=_RESET if raw_log else None,
                               empty_nan=magin.MAG_COLUMNS if has_cols else ())
    comments = [f"imuq replay: arith={arith} mode={mode} gyro_range={gyro_range_dps}dps "
                f"accel_range={accel_range_g}g" + (" quantized" if quantize and arith == "q16" else "")
                + (f" {_nine_comment(src, mag)}" if nine else "")
                + (f" magcal={Path(magcal).name}" if magcal is not None else ""),
                convention.comment(frame)]
    est: Union[EstimateStream, EstimateStream9]
    est = EstimateStream9(arith, gyro_range_dps, accel_range_g) if nine else \
        EstimateStream(arith, mode, gyro_range_dps, accel_range_g, quantize)
    matcher = magin.MagMatcher(magin.file_blocks(mag), counts) if (nine and mag is not None) else None
    n = 0
    try:
        with csvio.CsvWriter(dst, csvio.QUAT_COLUMNS, comments, kind="q16" if arith == "q16" else "float") as out, \
                reader.items() as items:
            for item in items:
                if isinstance(item, csvio.Comment):
                    if raw_log and item.text.startswith(_RESET):
                        est = EstimateStream9(arith, gyro_range_dps, accel_range_g) if nine else \
                            EstimateStream(arith, mode, gyro_range_dps, accel_range_g, quantize)
                        out.out.write(f"# {item.text}\n")
                    continue
                c = item.cols
                gyro = np.column_stack([c["gx"], c["gy"], c["gz"]])
                accel = np.column_stack([c["ax"], c["ay"], c["az"]])
                bad = ~(np.isfinite(gyro).all(axis=1) & np.isfinite(accel).all(axis=1))
                if bad.any():
                    raise ReplayError(f"{src}:{item.lineno + int(np.argmax(bad))}: non-finite value")
                t_us = np.rint(c["t"] * 1e6).astype(np.int64)
                _check_us(src, item.lineno, t_us, est.last_t_us)
                if isinstance(est, EstimateStream9):
                    if matcher is not None:
                        m, ok = matcher.match(t_us)
                    else:
                        m, ok = magin.in_row(np.column_stack([c[k] for k in magin.MAG_COLUMNS]), counts)
                    if cal is not None:
                        m = np.where(ok[:, None], cal.apply(m), 0.0)
                    q = est.run(t_us, gyro, accel, m, ok)
                else:
                    q = est.run(t_us, gyro, accel)
                write_estimates(out, t_us, q, arith, frame)
                n += len(t_us)
            if n == 0:
                raise ReplayError(f"{src}: no samples")
            if matcher is not None:
                matcher.finish()
            if nine:
                out.out.write(csvio.comment_lines([f"magnetometer: {counts.describe()}"]))
    except csvio.CsvFormatError as exc:
        raise ReplayError(str(exc)) from None
    return n


def _nine_comment(src: PathLike, mag: Optional[PathLike]) -> str:
    """The estimate's mark of a 9-axis estimate (imuq.eval.nine_axis reads it) and where its magnetometer came
    from."""
    from .eval import NINE_AXIS_COMMENT
    where = f"mag={Path(mag).name}" if mag is not None else "mag=columns"
    return f"{NINE_AXIS_COMMENT} {where}"


def write_estimates(out: csvio.CsvWriter, t_us: np.ndarray, q: np.ndarray, arith: str, frame: str) -> None:
    """A block of EstimateStream's quaternions (Q16 int32 or float32, ENU) into the output in `frame`."""
    if arith == "q16":
        out.write_block(t_us, _q16_in_frame(q, frame))
    else:
        out.write_block(t_us / 1e6, convention.convert(q.astype(np.float64), frame, q16=False))


def _q16_in_frame(q: np.ndarray, frame: str) -> np.ndarray:
    """Q16 quaternions (N, 4) int32 (ENU, the library's) in `frame`, exactly as the library converts them."""
    if frame == "enu":
        return q
    from ._native.convention import to_convention_q16
    return to_convention_q16(np.ascontiguousarray(q, dtype=np.int32), frame)


def _check_us(src: PathLike, lineno: int, t_us: np.ndarray, last: Optional[int]) -> None:
    """Times that differ by less than half a microsecond are the same sample time for the filter (integer us)."""
    d = np.diff(t_us, prepend=t_us[0] - 1 if last is None else last)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise ReplayError(f"{src}:{lineno + i}: time {t_us[i] / 1e6:.6f} s repeats the previous sample's time to "
                          f"the microsecond (the filter's time step is an integer number of microseconds)")


# ---- device replay of an `imuq log --raw` file -------------------------------------------------------------
RAW_LOG_COUNTS = ("t_us", "raw_ax", "raw_ay", "raw_az", "raw_gx", "raw_gy", "raw_gz")
# a raw log of a device with a magnetometer (protocol 3, imuq.log.RAW_MAG_COLUMNS): its counts and the RAW flags
RAW_LOG_MAG = ("raw_mx", "raw_my", "raw_mz", "mag_flags")
RAW_MAG_NEW = 0x01  # imuq.protocol.RAW_MAG_NEW: the device gave this reading to its heading filter
_RESET = "device reset"
_RESET_HELLO = "device reset: hello:"
T_US_MAX = 1 << 53  # the log's times are unwrapped 32-bit device clocks; beyond this they are not integers in a double


@dataclass
class DeviceSegment:
    """The samples of one boot of the device, as a raw flight log holds them."""
    hello: Dict[str, str]                 # the hello's fields (board, gyro, accel, sample, arith, ...)
    from_boot: bool = False               # starts with a device reset line
    t_us: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    raw: NDArray[np.int16] = field(default_factory=lambda: np.zeros((0, 6), np.int16))  # ax, ay, az, gx, gy, gz
    mag: NDArray[np.int16] = field(default_factory=lambda: np.zeros((0, 4), np.int16))  # mx, my, mz, mag_flags
    texts: List[str] = field(default_factory=list)  # the device's text lines, in order
    link_losses: int = 0                  # '# link ... lost' lines
    frames_lost: int = 0                  # frames the receiver counted as lost ('# lost N frames')
    hello_text: str = ""                  # the hello line as logged


def is_raw_log(path: PathLike) -> bool:
    """True for an `imuq log --raw` file (its header names the raw count columns); plain or gzip. Reads at most
    10,000 lines of at most csvio.MAX_LINE_BYTES (a file without newlines is not read whole)."""
    try:
        _, header = csvio.leading_lines(path, max_lines=10000)
    except csvio.CsvFormatError:
        return False  # the reader that follows says what is wrong
    return header is not None and all(c in [x.strip() for x in header.split(",")] for c in RAW_LOG_COUNTS)


def raw_log_has_mag(path: PathLike) -> bool:
    """True for a raw log with the magnetometer columns (a protocol 3 device with a magnetometer)."""
    try:
        _, header = csvio.leading_lines(path, max_lines=10000)
    except csvio.CsvFormatError:
        return False
    return header is not None and all(c in [x.strip() for x in header.split(",")] for c in RAW_LOG_MAG)


def _hello_fields(text: str) -> Dict[str, str]:
    return dict(kv.split("=", 1) for kv in text.split() if "=" in kv)


def scan_raw_log(path: PathLike) -> List[DeviceSegment]:
    """The structure of a raw log from its comment lines alone (no sample is parsed): one DeviceSegment per boot
    (the file's start, then each '# device reset' line), with its hello, device text lines, link losses and frames
    lost; t_us and raw stay empty."""
    segs = [DeviceSegment({})]
    reader = csvio.TableReader(path, RAW_LOG_COUNTS, exact=False, parse_data=False)
    try:
        items = list(_comments(reader))
    except csvio.CsvFormatError as exc:
        raise ReplayError(str(exc)) from None
    for item in items:
        text = item.text
        if text.startswith("hello:") and len(segs) == 1 and not segs[0].hello_text:
            segs[0].hello, segs[0].hello_text = _hello_fields(text[len("hello:"):]), text
        elif text.startswith(_RESET_HELLO):
            segs.append(DeviceSegment(_hello_fields(text[len(_RESET_HELLO):]), from_boot=True, hello_text=text))
        elif text.startswith("device:"):
            segs[-1].texts.append(text[len("device:"):].strip())
        elif text.startswith("link") and "lost" in text:
            segs[-1].link_losses += 1
        elif m := re.match(r"lost ([0-9]+) frames", text):
            segs[-1].frames_lost += int(m.group(1))
    return segs


def _comments(reader: csvio.TableReader) -> Iterator[csvio.Comment]:
    for item in reader:
        if isinstance(item, csvio.Comment):
            yield item


def _calibration_windows(texts: Sequence[str]) -> List[Tuple[int, Optional[int]]]:
    """(t_us of the first sample, t_us of the last sample or None if the log ends before it) per
    'cal start <t_us> ...' / 'cal end <t_us> ...' pair of the device's text lines."""
    wins: List[Tuple[int, Optional[int]]] = []
    start: Optional[int] = None
    for text in texts:
        m = re.match(r"cal (start|end) ([0-9]+)", text)
        if not m:
            continue
        t = int(m.group(2))
        if m.group(1) == "start":
            start = t
        elif start is not None and t >= start:
            wins.append((start, t))
            start = None
    if start is not None:
        wins.append((start, None))
    return wins


class BootReplay:
    """The device's Q16 filter over one boot, call for call as firmware/app/app.c runs it (imuq._native.fwreplay):
    fed block by block (feed); notes collects what keeps the result from being bit-exact."""

    def __init__(self, number: int, seg: DeviceSegment, notes: List[str]) -> None:
        from ._native import fwreplay
        h = seg.hello
        self.k, self.seg, self.notes = number, seg, notes
        try:
            gyro = native.gyro_range_index(csvio.parse_int(h["gyro"].strip("+-dps")))  # the one number rule
            accel = native.accel_range_index(csvio.parse_int(h["accel"].strip("+-g")))
            rate = csvio.parse_int(h["sample"].rstrip("Hz"))
        except (KeyError, ValueError):
            raise ReplayError(f"boot {number}: the log's hello has no usable gyro/accel/sample fields: {h}") from None
        if h.get("arith", "q16") != "q16":
            raise ReplayError(f"boot {number}: the device ran arith={h.get('arith')}; the device replay is the Q16 "
                              f"filter's (replay the SI columns with --arith f32 instead)")
        self.period = 1_000_000 // max(1, rate)
        self.mag = h.get("mag", "none") not in ("none", "n/a")
        self.filter: Union[fwreplay.DeviceFilter, "_Device9"] = (
            _Device9(number, gyro, accel, h) if self.mag else fwreplay.DeviceFilter(gyro, accel))
        self.wins = _calibration_windows(seg.texts)
        self.w = 0
        self.last: Optional[int] = None
        self.samples = 0
        self.cal_results: List[int] = []

    def feed(self, t_us: np.ndarray, raw: np.ndarray, mag: Optional[np.ndarray] = None) -> np.ndarray:
        """Q16 quaternions (N, 4) int32 after each sample of the block (t_us strictly increasing); mag (N, 4)
        mx, my, mz, mag_flags: the magnetometer columns (a device with a magnetometer: its 9-axis attitude)."""
        t = np.asarray(t_us, np.int64)
        n = len(t)
        if n == 0:
            return np.zeros((0, 4), np.int32)
        if self.last is None:
            self._first(int(t[0]))
        before = self.last  # the time of the sample before this block
        dt = np.diff(t, prepend=t[0] - self.period if before is None else before).astype(np.uint32)
        self.last = int(t[-1])
        self.samples += n
        out = np.empty((n, 4), np.int32)
        f = self.filter
        i = 0
        while True:
            # the next calibration call inside this block: a start right before sample j, a finish right before
            # sample j (= right after the window's last sample)
            event, j = None, n
            if self.w < len(self.wins):
                ts, te = self.wins[self.w]
                if not f.calibrating:
                    j = i + int(np.searchsorted(t[i:], ts))
                    if j < n and t[j] != ts:
                        self.notes.append(f"boot {self.k}: the sample of 'cal start {ts}' is not in the log: that "
                                          f"calibration is skipped")
                        self.w += 1
                        continue
                    event = "start" if j < n else None
                elif te is not None:
                    j = i + int(np.searchsorted(t[i:], te, side="right"))
                    event = "finish" if j < n else None
            if j > i:
                if isinstance(f, _Device9):
                    if mag is None:
                        raise ReplayError(f"boot {self.k}: the hello names a magnetometer but the log has no "
                                          f"magnetometer columns")
                    out[i:j] = f.run(raw[i:j], dt[i:j], t[i:j], mag[i:j])
                else:
                    out[i:j] = f.run(raw[i:j], dt[i:j])[0]
            i = j
            if event is None:
                break
            if event == "start":
                f.calibrate_start()
                continue
            prev = t[j - 1] if j > 0 else before
            if prev != te:
                self.notes.append(f"boot {self.k}: the sample of 'cal end {te}' is not in the log: that "
                                  f"calibration ends before the next sample instead")
            self.cal_results.append(f.calibrate_finish())
            self.w += 1
        return out

    def _first(self, t0: int) -> None:
        h, seg = self.seg.hello, self.seg
        # from the boot: a device reset line, or a log whose hello was the boot's (hello reason=boot; logs before
        # the reason was logged: the firmware's first sample is at 2 periods)
        if not (seg.from_boot or h.get("reason") == "boot" or ("reason" not in h and t0 <= 2 * self.period)):
            self.notes.append(f"boot {self.k}: the log starts at t={t0 / 1e6:.6f} s, not at the device's boot: the "
                              f"replay starts from a fresh filter, so it converges to the device's but is not "
                              f"bit-exact")

    def finish(self) -> None:
        seg = self.seg
        # a longer interval alone is no loss: the device itself integrates over it when it skipped a sample; frames
        # lost on the link are (sequence numbers)
        if seg.frames_lost or seg.link_losses:
            self.notes.append(f"boot {self.k}: {seg.frames_lost} frames lost on the link, {seg.link_losses} link "
                              f"losses: not bit-exact after the first loss")
        if self.w < len(self.wins):
            ts, te = self.wins[self.w]
            if not self.filter.calibrating:
                self.notes.append(f"boot {self.k}: the sample of 'cal start {ts}' is not in the log: that "
                                  f"calibration is skipped")
            elif te is not None:
                self.notes.append(f"boot {self.k}: the log ends before the sample of 'cal end {te}'")


class _Device9:
    """The firmware's 9-axis Q16 filter for one boot (imuq._native.fwreplay.DeviceFilter9), set up from the log's
    hello: the magnetometer's scale (mag_scale) and the calibration in use (magcal, Q16.16); a reading is used where
    the device's RAW flags say it gave it to its heading filter."""

    def __init__(self, number: int, gyro_fs: int, accel_fs: int, h: Dict[str, str]) -> None:
        from ._native import fwreplay, heading
        try:
            num, den = (csvio.parse_int(x) for x in h["mag_scale"].split("/"))
            cal = [csvio.parse_int(x) for x in h["magcal"].split(",")]
        except (KeyError, ValueError):
            raise ReplayError(f"boot {number}: the log's hello names a magnetometer without a usable mag_scale / "
                              f"magcal: {h}") from None
        if len(cal) != 12 or den <= 0 or num < 0:
            raise ReplayError(f"boot {number}: the log's hello has a bad magnetometer scale or calibration: {h}")
        q16 = np.asarray(cal, np.float64) / 65536.0  # exact: MagCal rounds them back to the same Q16.16 integers
        mc = heading.MagCal(offset_ut=q16[:3].tolist(), matrix=q16[3:].reshape(3, 3).tolist())
        self.dev = fwreplay.DeviceFilter9(gyro_fs, accel_fs, (num, den), mc)

    @property
    def calibrating(self) -> bool:
        return self.dev.calibrating

    def run(self, raw: np.ndarray, dt_us: np.ndarray, t_us: np.ndarray, mag: np.ndarray) -> np.ndarray:
        m = np.asarray(mag, np.int64)
        q, _hflags = self.dev.run(raw, dt_us, t_us, m[:, :3], (m[:, 3] & RAW_MAG_NEW) != 0)
        return q

    def calibrate_start(self) -> None:
        self.dev.calibrate_start()

    def calibrate_finish(self) -> int:
        return self.dev.calibrate_finish()


def read_raw_log(path: PathLike) -> List[DeviceSegment]:
    """An `imuq log --raw` file in memory: its boots (scan_raw_log) with their samples (t_us, raw counts). The rows
    are checked as replay_raw_log checks them (ReplayError names the line)."""
    segs = scan_raw_log(path)
    parts: List[List[Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]]] = [[] for _ in segs]
    with closing(_raw_blocks(path, segs)) as blocks:
        for k, t_us, raw, mag in blocks:
            parts[k].append((t_us, raw, mag))
    for seg, ps in zip(segs, parts):
        if ps:
            seg.t_us = np.concatenate([p[0] for p in ps])
            seg.raw = np.concatenate([p[1] for p in ps]).astype(np.int16)
            if ps[0][2] is not None:
                seg.mag = np.concatenate([p[2] for p in ps]).astype(np.int16)
    return [seg for seg in segs if len(seg.t_us)]


def _raw_blocks(path: PathLike, segs: Sequence[DeviceSegment],
                progress: Optional[Callable[[int, int], None]] = None
                ) -> Iterator[Tuple[int, np.ndarray, np.ndarray, Optional[np.ndarray]]]:
    """(boot index into segs, t_us (n,), counts (n, 6) ax..gz int64, magnetometer (n, 4) mx, my, mz, mag_flags
    int64 or None for a 6-axis log) per block of rows, checked: counts in the int16 range, mag_flags 0..255,
    t_us a non-negative integer that increases within a boot by less than 2^32 us (the device's clock is 32 bits),
    the t column equal to t_us."""
    mag_cols = RAW_LOG_MAG if raw_log_has_mag(path) else ()
    reader = csvio.TableReader(path, RAW_LOG_COUNTS + ("t",) + mag_cols, exact=False,
                               int_columns=RAW_LOG_COUNTS + mag_cols,
                               time_column="t_us", allow_time_resets=_RESET_HELLO, progress=progress)
    k = 0
    last: Optional[int] = None
    name = str(path)
    try:
        with reader.items() as items:
            for item in items:
                if isinstance(item, csvio.Comment):
                    if item.text.startswith(_RESET_HELLO):
                        k += 1
                        last = None
                    continue
                c = item.cols
                t_us = c["t_us"]
                counts = np.column_stack([c[x] for x in RAW_LOG_COUNTS[1:] + mag_cols[:3]])
                bad = (counts < -32768) | (counts > 32767)
                if bad.any():
                    r, col = np.argwhere(bad)[0]
                    raise ReplayError(f"{name}:{item.lineno + int(r)}: {(RAW_LOG_COUNTS[1:] + mag_cols)[int(col)]}="
                                      f"{int(counts[r, col])} is not a 16-bit sensor count (-32768..32767)")
                mag: Optional[np.ndarray] = None
                if mag_cols:
                    fl = c["mag_flags"]
                    bad_f = (fl < 0) | (fl > 255)
                    if bad_f.any():
                        r = int(np.argmax(bad_f))
                        raise ReplayError(f"{name}:{item.lineno + r}: mag_flags={int(fl[r])} is not a RAW "
                                          f"frame's magnetometer flags (0..255)")
                    mag = np.column_stack([counts[:, 6:9], fl])
                    counts = counts[:, :6]
                bad_t = (t_us < 0) | (t_us > T_US_MAX)
                if bad_t.any():
                    r = int(np.argmax(bad_t))
                    raise ReplayError(f"{name}:{item.lineno + r}: t_us={int(t_us[r])} is not a device time")
                step = np.diff(t_us, prepend=t_us[0] if last is None else last)
                big = step > 0xFFFFFFFF
                if big.any():
                    r = int(np.argmax(big))
                    raise ReplayError(f"{name}:{item.lineno + r}: t_us jumps by {int(step[r])} us: more than the "
                                      f"device's 32-bit microsecond clock can step between two samples")
                off = np.abs(c["t"] * 1e6 - t_us) > 0.5
                if off.any():
                    r = int(np.argmax(off))
                    raise ReplayError(f"{name}:{item.lineno + r}: t={c['t'][r]:.6f} and t_us={int(t_us[r])} "
                                      f"disagree (the log writes t = t_us / 1e6)")
                last = int(t_us[-1])
                yield min(k, len(segs) - 1), t_us, counts, mag
    except csvio.CsvFormatError as exc:
        raise ReplayError(str(exc)) from None


def replay_device_log(segments: Sequence[DeviceSegment]) -> Tuple[NDArray[np.int64], NDArray[np.int32], List[str]]:
    """The device's Q16 filter, call for call (BootReplay), over every boot held in memory (read_raw_log): a fresh
    filter per boot, dt of the first sample one nominal period, the device's calibration windows from its
    'cal start' / 'cal end' lines. Returns (t_us, Q16 quaternions (N, 4), notes on what keeps the result from being
    bit-exact: a log that did not see the boot, samples missing, an unknown calibration sample)."""
    t_all: List[NDArray[np.int64]] = []
    q_all: List[NDArray[np.int32]] = []
    notes: List[str] = []
    for k, seg in enumerate(segments):
        b = BootReplay(k + 1, seg, notes)
        q_all.append(b.feed(seg.t_us, seg.raw, seg.mag if len(seg.mag) == len(seg.t_us) else None))
        t_all.append(seg.t_us)
        b.finish()
    if not t_all:
        raise ReplayError("the log holds no raw samples")
    return np.concatenate(t_all), np.concatenate(q_all), notes


def replay_raw_log(src: PathLike, dst: PathLike, progress: Optional[Callable[[int, int], None]] = None,
                   frame: str = "enu") -> Tuple[int, int, List[str]]:
    """flight.raw.csv -> est.csv (t,qw,qx,qy,qz: the device's Q16 values exactly, in the frame convention
    `frame`), in blocks: two passes over the file (its comment lines first: boots, calibration windows, losses;
    then the samples). A '# device reset' line goes into the output too, and the notes go at its end. Returns
    (samples, boots, notes)."""
    segs = scan_raw_log(src)
    notes: List[str] = []
    n = 0
    head = (f"imuq replay: device replay (Q16, the firmware's calls"
            f"{', 9-axis: the magnetometer columns' if raw_log_has_mag(src) else ''}) of {Path(src).name}")
    current: Optional[Tuple[int, BootReplay]] = None
    nboots = 0
    with csvio.CsvWriter(dst, csvio.QUAT_COLUMNS, [head, convention.comment(frame)], kind="q16") as out, \
            closing(_raw_blocks(src, segs, progress)) as blocks:
        for k, t_us, counts, mag in blocks:
            if current is None or current[0] != k:
                if current is not None:
                    current[1].finish()
                    out.out.write(f"# {segs[k].hello_text or _RESET_HELLO}\n")
                nboots += 1
                current = (k, BootReplay(nboots, segs[k], notes))
            out.write_block(t_us, _q16_in_frame(current[1].feed(t_us, counts.astype(np.int16), mag), frame))
            n += len(t_us)
        if current is not None:
            current[1].finish()
        if n == 0:
            raise ReplayError(f"{src}: the log holds no raw samples")
        out.out.write(csvio.comment_lines([f"note: {x}" for x in notes] + [f"{n} samples, {nboots} boot(s)"]))
    return n, nboots, notes
