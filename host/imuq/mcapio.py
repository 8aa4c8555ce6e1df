"""ROS 2 / Foxglove MCAP out and in.

Out (McapImuWriter): per sample a ROS 2 sensor_msgs/msg/Imu on IMU_TOPIC (orientation, angular velocity, linear
acceleration in the body frame FLU and the earth frame ENU of REP 103, REP 145's Imu conventions), the same attitude
as Foxglove's foxglove_msgs/msg/PoseInFrame on POSE_TOPIC (Foxglove's 3D panel shows it without setup) and a
tf2_msgs/msg/TFMessage on /tf (world -> frame_id: the board turning in any ROS 2 tool), all CDR-encoded with
mcap-ros2-support's writer, zstd chunks with their indexes and the summary. The file is written to a temporary
name and renamed into place when complete (csvio.OutputFile): nothing or a whole file.

Covariances: the filter keeps no orientation covariance (its state has the gyro bias and scale uncertainties, not
the attitude's), so every covariance is all zeros, "unknown" by the message's definition; a field the input does
not have (an orientation-only CSV has no rates or accelerations) has element 0 set to -1, "not provided", as
sensor_msgs/msg/Imu asks.

In (read_imu_blocks / replay_mcap): the sensor_msgs/msg/Imu messages of one topic, streamed chunk by chunk with
mcap's reader and mcap-ros2-support's decoder (memory does not grow with the bag), their header stamps as the
sample times, angular velocity and linear acceleration as they are (REP 103: FLU body axes).
"""
from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import NDArray

PathLike = Union[str, Path]
MAGIC = b"\x89MCAP0\r\n"
EXTRA = "robotics"
IMU_TYPE = "sensor_msgs/msg/Imu"
POSE_TYPE = "foxglove_msgs/msg/PoseInFrame"
TF_TYPE = "tf2_msgs/msg/TFMessage"
IMU_TOPIC, POSE_TOPIC, TF_TOPIC = "/imu/data", "/imu/pose", "/tf"
DEFAULT_FRAME_ID, WORLD_FRAME_ID = "imu_link", "world"
BLOCK = 1 << 15

_SEP = "=" * 80 + "\n"
_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
_VEC3 = "float64 x\nfloat64 y\nfloat64 z\n"


def _msgdef(main: str, deps: Sequence[Tuple[str, str]]) -> str:
    """A ROS 2 .msg definition with its dependencies, as `ros2 bag record` writes it into MCAP."""
    return main + "".join(f"{_SEP}MSG: {name}\n{text}" for name, text in deps)


IMU_MSGDEF = _msgdef(
    "std_msgs/Header header\n"
    "geometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
    "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
    "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
    [("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME), ("geometry_msgs/Quaternion", _QUAT),
     ("geometry_msgs/Vector3", _VEC3)])
POSE_MSGDEF = _msgdef(
    "builtin_interfaces/Time timestamp\nstring frame_id\ngeometry_msgs/Pose pose\n",
    [("builtin_interfaces/Time", _TIME), ("geometry_msgs/Pose", "geometry_msgs/Point position\n"
                                                                  "geometry_msgs/Quaternion orientation\n"),
     ("geometry_msgs/Point", _VEC3), ("geometry_msgs/Quaternion", _QUAT)])
TF_MSGDEF = _msgdef(
    "geometry_msgs/TransformStamped[] transforms\n",
    [("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\n"
                                        "geometry_msgs/Transform transform\n"),
     ("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME),
     ("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"),
     ("geometry_msgs/Vector3", _VEC3), ("geometry_msgs/Quaternion", _QUAT)])


class McapError(ValueError):
    """An MCAP that cannot be used (the message says why, in one line)."""


def is_mcap(path: PathLike) -> bool:
    """True when the file starts with the MCAP magic bytes (whatever its name); a pipe is read once (csvio)."""
    from . import csvio
    try:
        with csvio.open_once(path) as fh:
            return fh.read(len(MAGIC)) == MAGIC
    except OSError:
        return False


def need() -> None:
    try:
        import mcap  # noqa: F401
        import mcap_ros2  # noqa: F401
    except ImportError:
        raise McapError(f"ROS 2 MCAP needs mcap and mcap-ros2-support: pip install 'imuq[{EXTRA}]'") from None


def _stamp(t_ns: int) -> Dict[str, int]:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


_UNKNOWN = [0.0] * 9
_NOT_PROVIDED = [-1.0] + [0.0] * 8


class McapImuWriter:
    """sensor_msgs/msg/Imu + foxglove_msgs/msg/PoseInFrame + /tf per sample into an MCAP file (a temporary name
    renamed into place by commit; close without commit removes it). Times: ns since the log's zero (t >= 0)."""

    def __init__(self, path: PathLike, frame_id: str = DEFAULT_FRAME_ID, world_frame_id: str = WORLD_FRAME_ID,
                 metadata: Optional[Dict[str, str]] = None) -> None:
        need()
        from mcap_ros2.writer import Writer

        from .csvio import OutputFile
        self.frame_id, self.world = frame_id, world_frame_id
        self.out = OutputFile(path)
        self.fh = open(self.out.fd, "wb", closefd=False)
        self.messages = 0
        try:
            self.w = Writer(self.fh)
            self.imu = self.w.register_msgdef(IMU_TYPE, IMU_MSGDEF)
            self.pose = self.w.register_msgdef(POSE_TYPE, POSE_MSGDEF)
            self.tf = self.w.register_msgdef(TF_TYPE, TF_MSGDEF)
            if metadata:
                self.w.add_metadata("imuq", metadata)
        except BaseException:
            self.close()
            raise

    def write(self, t_ns: int, q: Optional[Sequence[float]], gyro: Optional[Sequence[float]] = None,
              accel: Optional[Sequence[float]] = None) -> None:
        """One sample: q w,x,y,z body FLU -> earth ENU (None: orientation not provided), gyro rad/s and accel m/s^2
        in FLU (None: not provided)."""
        st = _stamp(t_ns)
        if q is not None:
            w, x, y, z = (float(v) for v in q)
            quat = {"x": x, "y": y, "z": z, "w": w}
        else:
            quat = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}
        g = [float(v) for v in gyro] if gyro is not None else [0.0, 0.0, 0.0]
        a = [float(v) for v in accel] if accel is not None else [0.0, 0.0, 0.0]
        msg = {"header": {"stamp": st, "frame_id": self.frame_id},
               "orientation": quat, "orientation_covariance": _UNKNOWN if q is not None else _NOT_PROVIDED,
               "angular_velocity": dict(zip("xyz", g)),
               "angular_velocity_covariance": _UNKNOWN if gyro is not None else _NOT_PROVIDED,
               "linear_acceleration": dict(zip("xyz", a)),
               "linear_acceleration_covariance": _UNKNOWN if accel is not None else _NOT_PROVIDED}
        self.w.write_message(IMU_TOPIC, self.imu, msg, log_time=t_ns, publish_time=t_ns, sequence=self.messages)
        if q is not None:
            zero = {"x": 0.0, "y": 0.0, "z": 0.0}
            self.w.write_message(POSE_TOPIC, self.pose,
                                 {"timestamp": st, "frame_id": self.world,
                                  "pose": {"position": zero, "orientation": quat}},
                                 log_time=t_ns, publish_time=t_ns, sequence=self.messages)
            self.w.write_message(TF_TOPIC, self.tf,
                                 {"transforms": [{"header": {"stamp": st, "frame_id": self.world},
                                                  "child_frame_id": self.frame_id,
                                                  "transform": {"translation": zero, "rotation": quat}}]},
                                 log_time=t_ns, publish_time=t_ns, sequence=self.messages)
        self.messages += 1

    def write_block(self, t_us: NDArray[np.int64], q: Optional[NDArray[np.float64]],
                    gyro: Optional[NDArray[np.float64]] = None, accel: Optional[NDArray[np.float64]] = None) -> None:
        ql = q.tolist() if q is not None else None
        gl = gyro.tolist() if gyro is not None else None
        al = accel.tolist() if accel is not None else None
        for i, t in enumerate(np.asarray(t_us, np.int64).tolist()):
            self.write(t * 1000, ql[i] if ql is not None else None, gl[i] if gl is not None else None,
                       al[i] if al is not None else None)

    def commit(self) -> None:
        self.w.finish()
        self.fh.flush()
        self.fh.close()
        self.out.commit()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.fh.close()
        self.out.close()

    def __enter__(self) -> "McapImuWriter":
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        try:
            if exc_type is None:
                self.commit()
        finally:
            self.close()


# ---- in ------------------------------------------------------------------------------------------------------
def _reader(fh: Any) -> Any:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    return make_reader(fh, decoder_factories=[DecoderFactory()])


def imu_topics(path: PathLike) -> List[str]:
    """The topics of sensor_msgs/msg/Imu in an MCAP's summary."""
    need()
    with open(path, "rb") as fh:
        fh.seek(0, 2)
        if fh.tell() < 2 * len(MAGIC):
            raise McapError(f"{path}: too short for an MCAP")
        fh.seek(-len(MAGIC), 2)
        if fh.read(len(MAGIC)) != MAGIC:
            raise McapError(f"{path}: truncated MCAP: it does not end with the format's closing magic (a recording "
                            f"cut short? the mcap CLI's 'mcap recover' rebuilds what is left)")
        fh.seek(0)
        try:
            summary = _reader(fh).get_summary()
        except Exception as exc:
            raise McapError(f"{path}: not a readable MCAP ({type(exc).__name__}: {exc})") from None
    if summary is None:
        raise McapError(f"{path}: the MCAP has no summary (truncated, or written without one): cannot list its "
                        f"topics")
    return sorted({c.topic for c in summary.channels.values()
                   if c.schema_id in summary.schemas and summary.schemas[c.schema_id].name == IMU_TYPE})


def choose_topic(path: PathLike, topic: Optional[str]) -> str:
    topics = imu_topics(path)
    if topic is not None:
        if topic not in topics:
            raise McapError(f"{path}: no {IMU_TYPE} topic {topic!r}"
                            + (f" (its Imu topics: {', '.join(topics)})" if topics else " (it has no Imu topic)"))
        return topic
    if not topics:
        raise McapError(f"{path}: no {IMU_TYPE} topic in this MCAP")
    if len(topics) > 1:
        raise McapError(f"{path}: {len(topics)} {IMU_TYPE} topics ({', '.join(topics)}): choose one with --topic")
    return topics[0]


def read_imu_blocks(path: PathLike, topic: str, block: int = BLOCK
                    ) -> Iterator[Tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]]:
    """(t_us from header.stamp, gyro (n,3) rad/s, accel (n,3) m/s^2) per block of messages, in the file's order,
    streamed; McapError for a message without an accelerometer or a rate, a non-finite value, or a damaged file."""
    need()
    t: List[int] = []
    g: List[Tuple[float, float, float]] = []
    a: List[Tuple[float, float, float]] = []
    n = 0
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory
    with open(path, "rb") as fh:
        # in the file's order, one chunk at a time: mcap's other modes hold the whole bag (the seeking reader's
        # insertion order queues every chunk's messages before it yields the first; log-time order sorts them all)
        it = NonSeekingReader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=[topic], log_time_order=False)
        while True:
            try:
                item = next(it, None)
            except Exception as exc:  # mcap's EndOfFile, CRC and record errors; a CDR that does not decode
                raise McapError(f"{path}: damaged MCAP after {n} {topic} messages "
                                f"({type(exc).__name__}: {exc}); nothing written") from None
            if item is None:
                break
            m = item.decoded_message
            n += 1
            if m.angular_velocity_covariance[0] == -1.0 or m.linear_acceleration_covariance[0] == -1.0:
                raise McapError(f"{path}: {topic} message {n} has no "
                                f"{'angular velocity' if m.angular_velocity_covariance[0] == -1.0 else 'linear acceleration'} "
                                f"(its covariance[0] is -1): the filter needs both")
            s = m.header.stamp
            t.append(int(s.sec) * 1_000_000_000 + int(s.nanosec))
            v, la = m.angular_velocity, m.linear_acceleration
            g.append((v.x, v.y, v.z))
            a.append((la.x, la.y, la.z))
            if len(t) >= block:
                yield _block(t, g, a)
                t, g, a = [], [], []
    if t:
        yield _block(t, g, a)
    elif n == 0:
        raise McapError(f"{path}: {topic} holds no message")


def _block(t: List[int], g: List[Tuple[float, float, float]], a: List[Tuple[float, float, float]]
           ) -> Tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    t_ns = np.asarray(t, np.int64)
    return (t_ns + 500) // 1000, np.asarray(g, np.float64), np.asarray(a, np.float64)


def replay_mcap(src: PathLike, dst: PathLike, arith: str = "q16", mode: str = "ahrs", gyro_range_dps: int = 2000,
                accel_range_g: int = 16, frame: str = "enu", quantize: bool = False, topic: Optional[str] = None,
                progress: Optional[Callable[[int, int], None]] = None) -> Tuple[int, List[str]]:
    """BAG.mcap -> est.csv: the Imu messages of `topic` (or the only Imu topic) through the filter, in blocks; t in
    the output = header.stamp in s. Returns (rows, notes)."""
    from . import convention, csvio
    from .replay import EstimateStream, write_estimates
    topic = choose_topic(src, topic)
    est = EstimateStream(arith, mode, gyro_range_dps, accel_range_g, quantize)
    comments = [f"imuq replay: ROS 2 MCAP {Path(src).name}, {IMU_TYPE} on {topic} (REP 103: FLU body axes)",
                f"imuq replay: arith={arith} mode={mode} gyro_range={gyro_range_dps}dps accel_range={accel_range_g}g"
                + (" quantized" if quantize and arith == "q16" else ""), convention.comment(frame)]
    n = 0
    last: Optional[int] = None
    with csvio.CsvWriter(dst, csvio.QUAT_COLUMNS, comments, kind="q16" if arith == "q16" else "float") as out:
        for t_us, gyro, accel in read_imu_blocks(src, topic):
            d = np.diff(t_us, prepend=t_us[0] - 1 if last is None else last)
            if np.any(d <= 0):
                i = int(np.argmax(d <= 0))
                raise McapError(f"{src}: {topic} message {n + i + 1}: header.stamp {t_us[i] / 1e6:.6f} s does not "
                                f"come after the previous message's ({'the same microsecond' if d[i] == 0 else 'earlier'}"
                                f"): the IMU's time must increase; nothing written")
            bad = ~(np.all(np.isfinite(gyro), axis=1) & np.all(np.isfinite(accel), axis=1))
            if bad.any():
                raise McapError(f"{src}: {topic} message {n + int(np.argmax(bad)) + 1}: non-finite value; nothing "
                                f"written")
            last = int(t_us[-1])
            q = est.run(t_us, gyro, accel)
            write_estimates(out, t_us, q, arith, frame)
            n += len(t_us)
    return n, [f"IMU from {topic}: {n} messages"]


# ---- conversion of imuq's files ----------------------------------------------------------------------------------
def header_columns(path: PathLike) -> List[str]:
    """The column names of a CSV (its first line that is not a comment), plain or gzip; [] when there is none."""
    from . import csvio
    try:
        fh, _, _ = csvio.open_binary(path)
    except csvio.CsvFormatError as exc:
        raise McapError(str(exc)) from None
    with fh:
        for line in fh:
            s = line.strip().lstrip(csvio.BOM).decode("utf-8", errors="replace")
            if s and not s.startswith("#"):
                return [c.strip() for c in s.split(",")]
    return []


class _ImuJoin:
    """The rows of an IMU CSV looked up by time (us) for an orientation CSV's blocks, both read forward."""

    def __init__(self, path: PathLike) -> None:
        from . import csvio
        self.path = path
        self.rows = csvio.TableReader(path, csvio.IMU_COLUMNS, exact=False).rows_only()
        self.t = np.zeros(0, np.int64)
        self.v = np.zeros((0, 6))
        self.done = False
        self.matched = 0

    def at(self, t_us: NDArray[np.int64]) -> Tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """(found, (n, 6) gx..az) for the times t_us (increasing)."""
        while not self.done and (len(self.t) == 0 or self.t[-1] < t_us[-1]):
            r = next(self.rows, None)
            if r is None:
                self.done = True
                break
            c = r.cols
            self.t = np.concatenate([self.t, np.rint(c["t"] * 1e6).astype(np.int64)])
            self.v = np.concatenate([self.v, np.column_stack([c[k] for k in ("gx", "gy", "gz", "ax", "ay", "az")])])
        i = np.minimum(np.searchsorted(self.t, t_us), max(0, len(self.t) - 1))
        found = (len(self.t) > 0) & (self.t[i] == t_us) if len(self.t) else np.zeros(len(t_us), bool)
        out = self.v[i] if len(self.t) else np.zeros((len(t_us), 6))
        cut = int(np.searchsorted(self.t, t_us[-1], side="right"))
        self.t, self.v = self.t[cut:], self.v[cut:]
        self.matched += int(np.count_nonzero(found))
        return found, out

    def close(self) -> None:
        self.rows.close()  # type: ignore[attr-defined]


def convert_to_mcap(src: PathLike, dst: PathLike, arith: str = "q16", frame_id: str = DEFAULT_FRAME_ID,
                    world_frame_id: str = WORLD_FRAME_ID,
                    progress: Optional[Callable[[int, int], None]] = None,
                    imu_path: Optional[PathLike] = None) -> Tuple[int, str]:
    """An imuq file -> MCAP (McapImuWriter): an orientation CSV (t,qw,qx,qy,qz: a replay output, an `imuq log`
    flight) gives the orientation only; an IMU CSV (t,gx..az) or an `imuq log --raw` file runs the filter (arith)
    and gives orientation, rates and accelerations; a PX4 ULog its IMU likewise. A '# device reset' (the device's
    clock starting again) continues the time one typical interval after the last sample. Returns (samples, what
    was written). imu_path (an IMU CSV or raw log beside an orientation CSV: `imuq log --raw`'s) gives the
    orientation rows their rates and accelerations, matched by time to the microsecond (a file with a device reset
    is refused then: its times start again)."""
    from . import convention, csvio, ulog
    from .replay import _RESET, EstimateStream
    meta = {"source": Path(src).name, "imuq_arith": arith, "frames": "REP 103: body FLU, earth ENU"}
    if ulog.is_ulog(src):
        imu = ulog.read_imu(src)
        est = EstimateStream(arith)
        with McapImuWriter(dst, frame_id, world_frame_id, meta) as w:
            for i in range(0, len(imu.t_us), BLOCK):
                t = imu.t_us[i:i + BLOCK]
                g, a = imu.gyro[i:i + BLOCK], imu.accel[i:i + BLOCK]
                q = est.run(t, g, a)
                w.write_block(t, q.astype(np.float64) / (65536.0 if arith == "q16" else 1.0), g, a)
        return len(imu.t_us), f"orientation ({arith} filter), angular velocity and linear acceleration of {imu.source}"
    cols = header_columns(src)
    has_imu = all(c in cols for c in csvio.IMU_COLUMNS)
    has_q = all(c in cols for c in csvio.QUAT_COLUMNS)
    if not (has_imu or has_q):
        raise McapError(f"{src}: neither an IMU CSV (t,gx,gy,gz,ax,ay,az) nor an orientation CSV (t,qw,qx,qy,qz)")
    frame = convention.frame_of(csvio.leading_comments(src))
    if has_q and not has_imu and frame != "enu":
        raise McapError(f"{src}: its quaternions are in frame {frame}; MCAP holds REP 103's ENU/FLU: write the file "
                        f"with --frame enu")
    reader = csvio.TableReader(src, csvio.IMU_COLUMNS if has_imu else csvio.QUAT_COLUMNS, exact=False,
                               progress=progress, allow_time_resets=_RESET)
    est = EstimateStream(arith) if has_imu else None
    join = _ImuJoin(imu_path) if imu_path is not None and not has_imu else None
    n = 0
    offset = 0          # us added after a device reset: the new boot follows the last sample
    last: Optional[int] = None
    step = 0
    reset = False
    try:
        with McapImuWriter(dst, frame_id, world_frame_id, meta) as w, reader.items() as items:
            for item in items:
                if isinstance(item, csvio.Comment):
                    if item.text.startswith(_RESET):
                        if join is not None:
                            raise McapError(f"{src}:{item.lineno}: a device reset: the device's time starts "
                                            f"again, so its rows cannot be matched to {imu_path} by time; convert "
                                            f"the orientation alone")
                        reset = True
                    continue
                c = item.cols
                t_us = np.rint(c["t"] * 1e6).astype(np.int64)
                if reset and last is not None:
                    offset = last + max(step, 1) - int(t_us[0])
                    est = EstimateStream(arith) if has_imu else None
                reset = False
                t_us = t_us + offset
                if step == 0 and len(t_us) > 1:
                    step = int(np.median(np.diff(t_us)))
                if has_imu:
                    assert est is not None
                    g = np.column_stack([c["gx"], c["gy"], c["gz"]])
                    a = np.column_stack([c["ax"], c["ay"], c["az"]])
                    bad = ~(np.all(np.isfinite(g), axis=1) & np.all(np.isfinite(a), axis=1))
                    if bad.any():
                        raise McapError(f"{src}:{item.lineno + int(np.argmax(bad))}: non-finite value")
                    q = est.run(t_us, g, a)
                    w.write_block(t_us, q.astype(np.float64) / (65536.0 if arith == "q16" else 1.0), g, a)
                else:
                    q = np.column_stack([c[k] for k in csvio.QUAT_COLUMNS[1:]])
                    ok = np.all(np.isfinite(q), axis=1) & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0)
                    if not ok.all():
                        raise McapError(f"{src}:{item.lineno + int(np.argmax(~ok))}: not a finite, non-zero "
                                        f"quaternion")
                    if join is None:
                        w.write_block(t_us, q)
                    else:
                        found, v = join.at(t_us)
                        for k in range(len(t_us)):
                            w.write(int(t_us[k]) * 1000, q[k].tolist(), v[k, :3].tolist() if found[k] else None,
                                    v[k, 3:].tolist() if found[k] else None)
                last = int(t_us[-1])
                n += len(t_us)
            if n == 0:
                raise McapError(f"{src}: no samples")
    except csvio.CsvFormatError as exc:
        raise McapError(str(exc)) from None
    finally:
        if join is not None:
            join.close()
    if has_imu:
        what = f"orientation ({arith} filter), angular velocity and linear acceleration"
    elif join is not None:
        what = (f"orientation; angular velocity and linear acceleration from {Path(str(imu_path)).name} for "
                f"{join.matched} of them (the others: not provided, covariance[0] = -1)")
    else:
        what = "orientation only (rates and accelerations not provided: covariance[0] = -1)"
    return n, what
