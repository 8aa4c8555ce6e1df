"""PX4 flight logs (ULog) in: the IMU samples for a replay and the autopilot's own attitude (vehicle_attitude) as
the reference of eval and plot.

PX4's frames are body FRD (x forward, y right, z down) and earth NED; the library's are FLU / ENU. A body vector goes
FRD -> FLU by the library's own conversion (imuq_body_to_convention_f32: (x, -y, -z), its own inverse), the
attitude NED/FRD -> ENU/FLU by imuq_quat_to_convention_f32 with the NED convention, which is its own inverse too
(q_ned = A q B with A = ENU->NED and B = FRD->FLU, both half turns: A A = B B = -1, so A (A q B) B = q).

The log is read with pyulog for the needed topics only (its message filter), so memory follows the IMU topic, not
the log's size. Timestamps are the log's own (us since boot): no sample is invented or dropped; gaps (the logger's
dropouts, and intervals longer than GAP_FACTOR times the typical one) are reported. The IMU comes from
sensor_combined (the gyro at `timestamp`, the accelerometer at timestamp + accelerometer_timestamp_relative: the
pair PX4's own estimator takes); a log without it but with sensor_gyro and sensor_accel at the same rate gives those
(the accelerometer sample at or just before each gyro sample). The magnetometer is reported but not used: imuq's
filter is 6-axis (a 9-axis filter does not exist yet).
"""
from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
from numpy.typing import NDArray

PathLike = Union[str, Path]
MAGIC = b"ULog\x01\x12\x35"
EXTRA = "robotics"
MIN_RATE_HZ = 20.0   # an IMU logged slower than this (a 1 Hz status topic) is refused
GAP_FACTOR = 2.5     # an interval longer than this many typical intervals is a gap (reported)
REF_GAP_S = 0.5      # the reference is not interpolated across a gap longer than this: those samples are not scored
IMU_TOPIC = "sensor_combined"
GYRO_TOPIC, ACCEL_TOPIC = "sensor_gyro", "sensor_accel"
ATTITUDE_TOPIC = "vehicle_attitude"


class UlogError(ValueError):
    """A ULog that cannot be used (the message says why, in one line)."""


def is_ulog(path: PathLike) -> bool:
    """True when the file starts with the ULog magic bytes (whatever its name); a pipe is read once (csvio)."""
    from . import csvio
    try:
        with csvio.open_once(path) as fh:
            return fh.read(len(MAGIC)) == MAGIC
    except OSError:
        return False


def _pyulog() -> Any:
    try:
        import pyulog
    except ImportError:
        raise UlogError(f"reading a PX4 ULog needs pyulog: pip install 'imuq[{EXTRA}]'") from None
    return pyulog


def open_ulog(path: PathLike, topics: List[str]) -> Any:
    """pyulog.ULog of `path` with only `topics` parsed; UlogError (one line) for a file pyulog cannot read."""
    pyulog = _pyulog()
    if not is_ulog(path):
        raise UlogError(f"{path}: not a ULog file (no ULog header)")
    noise = io.StringIO()
    try:
        with contextlib.redirect_stdout(noise):  # pyulog prints its warnings on stdout
            return pyulog.ULog(str(path), message_name_filter_list=topics)
    except Exception as exc:  # pyulog raises plain Exceptions, struct.error, IndexError, ... on a corrupt file
        raise UlogError(f"{path}: not a readable ULog ({type(exc).__name__}: {exc})") from None


def _data(ulog: Any, topic: str) -> Optional[Dict[str, NDArray[Any]]]:
    """The first instance (multi_id 0 if present) of a topic's data, or None."""
    ds = [d for d in ulog.data_list if d.name == topic]
    if not ds:
        return None
    ds.sort(key=lambda d: d.multi_id)
    return ds[0].data


def _vec(d: Dict[str, NDArray[Any]], name: str) -> NDArray[np.float32]:
    """Fields name[0..2] as one (N, 3) array in the log's own float32 (a copy: pyulog's columns can go)."""
    n = len(d[f"{name}[0]"])
    out = np.empty((n, 3), np.float32)
    for k in range(3):
        out[:, k] = d[f"{name}[{k}]"]
    return out


def _frd_to_flu_matrix() -> NDArray[np.float64]:
    """The library's FRD -> FLU (imuq_body_to_convention_f32 with NED, its own inverse) as a 3x3 matrix: it is a
    signed permutation, so its images of the unit axes give it exactly for any value."""
    from ._native.convention import fn
    from ._native.quat import Vec3F32
    f = fn("imuq_body_to_convention_f32")
    cols = []
    for axis in range(3):
        e = [0.0, 0.0, 0.0]
        e[axis] = 1.0
        r = f(Vec3F32(*e), 1)
        cols.append((r.x, r.y, r.z))
    return np.array(cols, np.float64).T  # column k: the image of unit axis k


def frd_to_flu(v: NDArray[Any], inplace: bool = False) -> NDArray[Any]:
    """Body vectors (N, 3) FRD -> FLU by the library's conversion, in v's float dtype; inplace: into v itself
    when the conversion is diagonal (the signs of y and z: it is), without a copy."""
    m = _frd_to_flu_matrix()
    v = np.asarray(v)
    if not np.issubdtype(v.dtype, np.floating):
        v, inplace = v.astype(np.float64), True
    if np.array_equal(m, np.diag(np.diag(m))):
        if not (inplace and v.flags.writeable):
            v = v.copy()
        v *= np.diag(m).astype(v.dtype)
        return v
    return (v @ m.T).astype(v.dtype)


def ned_frd_to_enu_flu(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Attitude quaternions (N, 4) w,x,y,z body FRD -> earth NED as body FLU -> earth ENU (the library's float
    conversion, imuq_quat_to_convention_f32 with NED: its own inverse up to sign)."""
    from ._native.convention import to_convention_f32
    return to_convention_f32(np.asarray(q, np.float64), "ned").astype(np.float64)


@dataclass
class ImuLog:
    """The IMU of a ULog in the library's body frame (FLU), with what the log says about it."""
    source: str                          # which topic(s) it came from
    t_us: NDArray[np.int64]              # the log's timestamps (us since boot), strictly increasing
    gyro: NDArray[np.float32]            # (N, 3) rad/s FLU, the log's float32
    accel: NDArray[np.float32]           # (N, 3) m/s^2 FLU
    notes: List[str] = field(default_factory=list)

    @property
    def period_us(self) -> float:
        return float(np.median(np.diff(self.t_us))) if len(self.t_us) > 1 else 0.0


def _gaps(t_us: NDArray[np.int64]) -> Tuple[int, float, float]:
    """(number of intervals longer than GAP_FACTOR typical ones, their summed length s, the longest s)."""
    if len(t_us) < 3:
        return 0, 0.0, 0.0
    d = np.diff(t_us)
    big = d > GAP_FACTOR * float(np.median(d))
    if not big.any():
        return 0, 0.0, 0.0
    return int(np.count_nonzero(big)), float(d[big].sum()) / 1e6, float(d[big].max()) / 1e6


def _check_time(path: PathLike, topic: str, t: NDArray[np.int64]) -> None:
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        what = "repeats" if d[i - 1] == 0 else "goes back from"
        raise UlogError(f"{path}: {topic} sample {i + 1}: timestamp {int(t[i])} us {what} the previous one "
                        f"({int(t[i - 1])} us): the IMU's time must increase")


def _check_finite(path: PathLike, topic: str, *arrays: NDArray[np.float64]) -> None:
    for a in arrays:
        bad = ~np.all(np.isfinite(a), axis=1)
        if bad.any():
            raise UlogError(f"{path}: {topic} sample {int(np.argmax(bad)) + 1}: non-finite IMU value")


def read_imu(path: PathLike) -> ImuLog:
    """The IMU samples of a ULog (sensor_combined, else sensor_gyro + sensor_accel), FRD -> FLU, checked: UlogError
    naming what is missing or wrong."""
    ulog = open_ulog(path, [IMU_TOPIC, GYRO_TOPIC, ACCEL_TOPIC])
    notes: List[str] = []
    dropouts = [d.duration for d in ulog.dropouts]
    rate_param = ulog.initial_parameters.get("IMU_INTEG_RATE")
    sc = _data(ulog, IMU_TOPIC)
    if sc is not None and "gyro_rad[0]" in sc and "accelerometer_m_s2[0]" in sc:
        t = np.asarray(sc["timestamp"], np.int64)
        gyro, accel = _vec(sc, "gyro_rad"), _vec(sc, "accelerometer_m_s2")
        source = IMU_TOPIC
        if "magnetometer_ga[0]" in sc:
            notes.append("the log's magnetometer (sensor_combined.magnetometer_ga) is not used: imuq's filter is "
                         "6-axis (no 9-axis filter yet)")
        for k, what in (("gyro_clipping", "gyro"), ("accelerometer_clipping", "accelerometer")):
            if k in sc:
                c = int(np.count_nonzero(np.asarray(sc[k]) != 0))
                if c:
                    notes.append(f"{c} samples with the {what} clipping (sensor_combined.{k})")
    else:
        g, a = _data(ulog, GYRO_TOPIC), _data(ulog, ACCEL_TOPIC)
        if g is None or a is None or len(g["timestamp"]) < 2 or len(a["timestamp"]) < 2:
            defined = [x for x in (IMU_TOPIC, GYRO_TOPIC, ACCEL_TOPIC) if x in ulog.message_formats]
            if defined:
                raise UlogError(f"{path}: no IMU samples: {', '.join(defined)} defined but without data (a log "
                                f"cut short, or damaged)" + ("; pyulog found the file corrupt"
                                                             if ulog.file_corruption else ""))
            raise UlogError(f"{path}: no IMU topic: the log has neither {IMU_TOPIC} nor both {GYRO_TOPIC} and "
                            f"{ACCEL_TOPIC} (log them: SDLOG_PROFILE, or logger topics)")
        tg = np.asarray(g.get("timestamp_sample", g["timestamp"]), np.int64)
        ta = np.asarray(a.get("timestamp_sample", a["timestamp"]), np.int64)
        _check_time(path, GYRO_TOPIC, tg)
        _check_time(path, ACCEL_TOPIC, ta)
        # the accelerometer sample at or before each gyro sample (the first gyro samples before any: dropped)
        j = np.searchsorted(ta, tg, side="right") - 1
        keep = j >= 0
        if not keep.any():
            raise UlogError(f"{path}: {ACCEL_TOPIC} starts after the last {GYRO_TOPIC} sample")
        t = tg[keep]
        gyro = np.column_stack([np.asarray(g[c], np.float32) for c in "xyz"])[keep]
        accel = np.column_stack([np.asarray(a[c], np.float32) for c in "xyz"])[j[keep]]
        source = f"{GYRO_TOPIC} + {ACCEL_TOPIC}"
        if np.count_nonzero(~keep):
            notes.append(f"{int(np.count_nonzero(~keep))} {GYRO_TOPIC} samples before the first {ACCEL_TOPIC} "
                         f"sample are not used")
    del ulog, sc  # pyulog's columns (what is needed is copied out) can go
    g = a = None
    if len(t) < 2:
        raise UlogError(f"{path}: {source} holds {len(t)} sample(s): nothing to replay")
    _check_time(path, source, t)
    _check_finite(path, source, gyro, accel)
    imu = ImuLog(source, t, frd_to_flu(gyro, inplace=True), frd_to_flu(accel, inplace=True), notes)
    n_gaps, gap_s, longest = _gaps(t)
    rate = 1e6 / imu.period_us
    if rate < MIN_RATE_HZ:
        raise UlogError(f"{path}: {source} is logged at {rate:.1f} Hz (median interval): too slow to follow an "
                        f"attitude (at least {MIN_RATE_HZ:g} Hz; PX4 logs the IMU at full rate in sensor_combined)")
    notes.insert(0, f"IMU from {source}: {len(t)} samples at {rate:.1f} Hz (median interval), "
                    f"{(t[-1] - t[0]) / 1e6:.1f} s, FRD -> FLU")
    if n_gaps:
        notes.append(f"{n_gaps} gaps in the IMU's time ({gap_s:.3f} s in all, longest {longest:.3f} s): replayed "
                     f"as they are (the filter integrates over the longer interval)")
    if dropouts:
        notes.append(f"the logger reported {len(dropouts)} dropouts ({sum(dropouts) / 1e3:.3f} s in all)")
    if rate_param:
        notes.append(f"IMU_INTEG_RATE = {rate_param} Hz")
    return imu


@dataclass
class Reference:
    """The autopilot's attitude (vehicle_attitude) in the library's ENU/FLU (or another frame convention)."""
    t_us: NDArray[np.int64]
    q: NDArray[np.float64]   # (N, 4) w,x,y,z body -> earth
    time_field: str          # timestamp_sample (the IMU sample the estimate is for) or timestamp (publication)


def read_reference(path: PathLike, frame: str = "enu") -> Reference:
    """vehicle_attitude of a ULog in `frame` (enu, ned: PX4's own, nwu)."""
    ulog = open_ulog(path, [ATTITUDE_TOPIC])
    d = _data(ulog, ATTITUDE_TOPIC)
    if d is None or "q[0]" not in d:
        raise UlogError(f"{path}: no {ATTITUDE_TOPIC} topic: the log has no autopilot attitude to compare with")
    field_name = "timestamp_sample" if "timestamp_sample" in d else "timestamp"
    t = np.asarray(d[field_name], np.int64)
    q = np.column_stack([np.asarray(d[f"q[{k}]"], np.float64) for k in range(4)])
    ok = np.all(np.isfinite(q), axis=1) & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0.5)
    t, q = t[ok], q[ok]
    if len(t) == 0:
        raise UlogError(f"{path}: {ATTITUDE_TOPIC} holds no valid quaternion")
    order = np.argsort(t, kind="stable")
    t, q = t[order], q[order]
    keep = np.concatenate([[True], np.diff(t) > 0])  # one attitude per time
    t, q = t[keep], q[keep]
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    if frame != "ned":
        q = ned_frd_to_enu_flu(q)
        if frame != "enu":
            from .convention import convert
            q = convert(q, frame, q16=False)
    return Reference(t, q, field_name)


def reference_at(ref: Reference, t_us: NDArray[np.int64]) -> NDArray[np.float64]:
    """The reference interpolated at times t_us (sign-continuous normalised linear interpolation between its two
    neighbouring samples); nan outside its span and inside a gap longer than REF_GAP_S."""
    from .plot import _interp_quat
    t = np.asarray(t_us, np.int64)
    out = _interp_quat(t.astype(np.float64), ref.t_us.astype(np.float64), ref.q)
    i = np.searchsorted(ref.t_us, t, side="right")
    inside = (i > 0) & (i < len(ref.t_us))
    exact = (i > 0) & (ref.t_us[np.maximum(i - 1, 0)] == t)
    gap = np.zeros(len(t), bool)
    gap[inside] = (ref.t_us[i[inside]] - ref.t_us[i[inside] - 1]) > REF_GAP_S * 1e6
    bad = ~(inside | exact) | (gap & ~exact)
    out[bad] = np.nan
    return out


@dataclass
class ReferenceFile:
    """What write_reference_on wrote and found: the rows, those without a reference (nan: not scored), the
    reference's time field, and the heading difference (estimate - reference about the vertical) over the scored
    rows at or after skip: its circular mean (the constant offset: a 6-axis filter's heading starts anywhere) and
    the RMS and maximum of what remains, degrees."""
    rows: int
    missing: int
    time_field: str
    scored: int
    heading_offset_deg: float
    heading_rms_deg: float
    heading_max_deg: float


def write_reference_on(est_path: PathLike, ulog_path: PathLike, dst: PathLike, skip_s: float = 0.0,
                       progress: Optional[Callable[[int, int], None]] = None,
                       turn_deg: float = 0.0) -> ReferenceFile:
    """A truth CSV (t,qw,qx,qy,qz) of the ULog's vehicle_attitude at every time of the estimate `est_path`, in the
    estimate's frame convention (its '# frame:' line): eval and plot then match it row for row; with the heading
    difference of the estimate to it (ReferenceFile). turn_deg turns the reference about the earth's vertical
    first (the plot: a 6-axis estimate's heading offset removed, so the curves overlay)."""
    from . import convention, csvio
    from . import rotation as rot
    frame = convention.frame_of(csvio.leading_comments(est_path))
    ref = read_reference(ulog_path, frame)
    if turn_deg:  # about the frame's own z, the axis heading_difference measures about (down in NED)
        ref.q = rot.mul(rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(turn_deg)), ref.q)
    rows = missing = 0
    heading: List[NDArray[np.float32]] = []
    reader = csvio.TableReader(est_path, csvio.QUAT_COLUMNS, exact=False, progress=progress)
    comments = [f"reference: {ATTITUDE_TOPIC} ({ref.time_field}) of {Path(ulog_path).name}, interpolated at the "
                f"times of {Path(est_path).name}" + (f", turned {turn_deg:.3f} deg about the vertical"
                                                     if turn_deg else ""), convention.comment(frame)]
    skip_us = int(round(skip_s * 1e6))
    blocks = reader.rows_only()
    with csvio.CsvWriter(dst, csvio.QUAT_COLUMNS, comments) as out, contextlib.closing(blocks):
        for r in blocks:
            c = r.cols
            t_us = np.rint(c["t"] * 1e6).astype(np.int64)
            q = reference_at(ref, t_us)
            ok = np.isfinite(q[:, 0])
            missing += int(np.count_nonzero(~ok))
            out.write_block(t_us / 1e6, q)
            rows += len(t_us)
            eq = np.column_stack([c[k] for k in csvio.QUAT_COLUMNS[1:]])
            use = ok & (t_us >= skip_us) & np.all(np.isfinite(eq), axis=1) & \
                (np.linalg.norm(np.nan_to_num(eq), axis=1) > 0)
            if use.any():
                heading.append(heading_difference(eq[use], q[use]).astype(np.float32))
    h = np.concatenate(heading).astype(np.float64) if heading else np.zeros(0)
    if len(h):
        off = float(np.angle(np.mean(np.exp(1j * h))))
        d = np.angle(np.exp(1j * (h - off)))
        rms, mx = float(np.degrees(np.sqrt(np.mean(d * d)))), float(np.degrees(np.max(np.abs(d))))
    else:
        off = rms = mx = float("nan")
    return ReferenceFile(rows, missing, ref.time_field, len(h), float(np.degrees(off)), rms, mx)


def heading_difference(est_q: NDArray[np.float64], ref_q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per sample, the heading of the estimate minus the reference's (rad, wrapped to (-pi, pi]): the rotation
    about the earth's vertical of q_est q_ref^-1 (its twist about z)."""
    from . import rotation as rot
    d = rot.mul(rot.normalize(est_q), rot.conj(rot.normalize(ref_q)))
    return np.angle(np.exp(2j * np.arctan2(d[:, 3], d[:, 0])))


BLOCK = 1 << 16  # samples per block through the filter and into the output


def replay_imu(imu: ImuLog, dst: PathLike, arith: str, mode: str, gyro_range_dps: int, accel_range_g: int,
               frame: str, quantize: bool, head: List[str],
               progress: Optional[Callable[[int, int], None]] = None) -> int:
    """IMU samples in the library's FLU -> the usual orientation CSV (replay.replay_file's output), written to a
    temporary file renamed into place when complete. Returns the rows written."""
    from . import convention, csvio
    from .replay import EstimateStream, write_estimates
    est = EstimateStream(arith, mode, gyro_range_dps, accel_range_g, quantize)
    comments = head + [f"imuq replay: arith={arith} mode={mode} gyro_range={gyro_range_dps}dps "
                       f"accel_range={accel_range_g}g" + (" quantized" if quantize and arith == "q16" else ""),
                       convention.comment(frame)]
    n = len(imu.t_us)
    with csvio.CsvWriter(dst, csvio.QUAT_COLUMNS, comments, kind="q16" if arith == "q16" else "float") as out:
        for i in range(0, n, BLOCK):
            t = imu.t_us[i:i + BLOCK]
            q = est.run(t, imu.gyro[i:i + BLOCK], imu.accel[i:i + BLOCK])
            write_estimates(out, t, q, arith, frame)
            if progress is not None:
                progress(min(n, i + BLOCK), n)
    return n


def replay_ulog(src: PathLike, dst: PathLike, arith: str = "q16", mode: str = "ahrs", gyro_range_dps: int = 2000,
                accel_range_g: int = 16, frame: str = "enu", quantize: bool = False,
                progress: Optional[Callable[[int, int], None]] = None) -> Tuple[int, List[str]]:
    """FLIGHT.ulg -> est.csv (t = the log's time in s since boot): (rows, notes on what was read and found)."""
    imu = read_imu(src)
    head = [f"imuq replay: PX4 ULog {Path(src).name}"] + imu.notes
    return replay_imu(imu, dst, arith, mode, gyro_range_dps, accel_range_g, frame, quantize, head, progress), \
        imu.notes
