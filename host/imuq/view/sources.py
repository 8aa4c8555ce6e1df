"""What `imuq view` shows: a live device (a Session read in a thread) or a log file played back, both turned into the
same JSON messages for the page (docs/VIEW.md lists them)."""
from __future__ import annotations

import dataclasses
import math
import os
import queue
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import csvio
from .. import protocol as P
from .._native.ahrs import FLAG_NAMES
from ..errors import INTERNAL_ERROR, CliError
from ..eval import NINE_AXIS_COMMENT
from ..live import LiveState
from ..log import ORIENTATION_COLUMNS
from ..session import LinkLost, Reconnected, Session
from ..telemetry import Unwrapper, euler_deg

Message = Dict[str, Any]
Publish = Callable[[Message], None]

# the flags the page shows as indicators: (key, label, filter flag name in imuq._native.ahrs.FLAG_NAMES)
INDICATORS = (("at_rest", "at rest", "AT_REST"), ("accel_rejected", "accel rejected", "ACCEL_REJECTED"),
              ("calibrating", "calibrating", "CALIBRATING"))
STATE_HZ = 30.0  # state messages per second at most (the page draws at the display's rate anyway)
ACK_TIMEOUT_S = 10.0  # then the page says so; an ACK arriving later still shows (QEMU's UART can take seconds)
# STATUS fields that are no counters; every other field of protocol.Status is shown as one (so fields a later
# protocol version adds show up by themselves), labelled from STATUS_LABELS or by its name
STATUS_NOT_COUNTERS = {"t_us", "seq", "bias_x", "bias_y", "bias_z", "filter_flags", "sensor", "state"}
STATUS_LABELS = {"dropped_frames": "device drops (TX full)", "i2c_errors": "I2C errors", "samples": "sensor samples"}


def indicators() -> List[Message]:
    bits = {name: bit for bit, name in FLAG_NAMES.items()}
    return [{"key": key, "label": label, "bit": bits[name]} for key, label, name in INDICATORS]


def flag_names(flags: int) -> List[str]:
    return [name for bit, name in sorted(FLAG_NAMES.items()) if flags & bit]


def _finite(v: float) -> Optional[float]:
    return v if math.isfinite(v) else None


def compass_deg(w: float, x: float, y: float, z: float) -> float:
    """The compass heading of a body->ENU orientation, degrees in [0, 360): 0 north, 90 east (clockwise from
    above), the direction of the body's forward (x) axis projected on the horizontal (ZYX yaw: 90 - yaw_ENU)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (n > 0 and math.isfinite(n)):
        return math.nan
    w, x, y, z = w / n, x / n, y / n, z / n
    east = 1 - 2 * (y * y + z * z)       # R[0][0]: the body x axis' east component
    north = 2 * (x * y + w * z)          # R[1][0]: its north component
    return math.degrees(math.atan2(east, north)) % 360.0


HEADING_SOURCES = ("magnetometer", "relative")


def frame(seq: Optional[int], t_us: int, q: Sequence[float], flags: Optional[int],
          q16: Optional[Sequence[int]] = None, heading_source: str = "relative") -> Message:
    """One orientation as the page gets it: q (w,x,y,z as recorded), roll/pitch/yaw in degrees (telemetry), the
    compass heading (compass_deg) and its source: magnetometer (a 9-axis estimate: heading from north) or relative
    (6-axis: heading from wherever the filter started). Strict JSON: a value that is not finite is null, and
    `valid` is false when q is no rotation (a zero or non-finite quaternion: nothing to draw)."""
    w, x, y, z = (float(v) for v in q)
    roll, pitch, yaw = euler_deg(w, x, y, z)
    valid = all(math.isfinite(v) for v in (roll, pitch, yaw))
    out: Message = {"seq": seq, "t_us": int(t_us), "q": [_finite(v) for v in (w, x, y, z)],
                    "euler": [_finite(v) for v in (roll, pitch, yaw)], "valid": valid,
                    "heading": _finite(compass_deg(w, x, y, z)) if valid else None,
                    "heading_source": heading_source,
                    "flags": flags, "flag_names": flag_names(flags) if flags is not None else []}
    if q16 is not None:
        out["q16"] = [int(v) for v in q16]
    return out


def counter(key: str, label: str, value: Any, unit: str = "") -> Message:
    return {"key": key, "label": label, "value": value, "unit": unit}


def status_counters(s: P.Status) -> List[Message]:
    out = []
    for f in dataclasses.fields(s):
        if f.name not in STATUS_NOT_COUNTERS:
            out.append(counter(f.name, STATUS_LABELS.get(f.name, f.name.replace("_", " ")), getattr(s, f.name)))
    return out


class LiveSource:
    """Reads an open Session in a thread until duration, the link's death (error) or stop(); publishes hello,
    state (at most STATE_HZ a second, and after the last event), text, ack and link messages. Commands from the
    page go through command() (thread-safe); the thread sends them and reports their ACK."""

    def __init__(self, sess: Session, publish: Publish, duration: Optional[float] = None,
                 idle_timeout: float = 5.0, on_done: Optional[Callable[[], None]] = None) -> None:
        self.sess = sess
        self.publish = publish
        self.on_done = on_done
        self.duration = duration
        self.idle_timeout = idle_timeout
        self.state = LiveState()
        self.error: Optional[CliError] = None
        self.done = threading.Event()
        self._stop = threading.Event()
        self._commands: "queue.Queue[Message]" = queue.Queue()
        self._pending: Dict[int, Tuple[str, float]] = {}  # command seq -> (name, deadline)
        self._unwrap = Unwrapper()
        self._last_state = 0.0
        self._thread = threading.Thread(target=self._run, name="imuq-view-device", daemon=True)

    def hello(self) -> Message:
        h = self.sess.rx.hello
        return {"type": "hello", "mode": "live", "source": self.sess.url, "device": h.describe() if h else None,
                "indicators": indicators(), "commands": ["calibrate"]}

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def command(self, msg: Message) -> None:
        self._commands.put(msg)

    # ---- the device thread ----
    def snapshot(self) -> Message:
        st, rx = self.state, self.sess.rx
        o = st.orientation
        lk, stats = rx.link, rx.stats
        counters = [counter("rate", "rate", round(self.sess.rate.rate(), 1), "Hz"),
                    counter("orientations", "orientation frames", stats.by_type.get("orientation", 0)),
                    counter("frames", "frames", stats.frames),
                    counter("lost", "lost (sequence gaps)", stats.lost),
                    counter("gaps", "gaps", stats.gaps),
                    counter("crc_errors", "CRC errors", lk.crc_errors),
                    counter("framing_errors", "framing errors", lk.cobs_errors + lk.short_frames + lk.oversize),
                    counter("resets", "device resets", stats.resets),
                    counter("malformed", "malformed", stats.malformed),
                    counter("reconnections", "reconnections", self.sess.reconnects)]
        if st.status is not None:
            counters += status_counters(st.status)
        s = st.status
        return {"type": "state",
                "frame": frame(o.seq, self._unwrap.high + o.t_us, o.quat, o.flags, (o.w, o.x, o.y, o.z))
                if o is not None else None,
                "counters": counters,
                "status": None if s is None else {"sensor": s.sensor_text, "state": s.state,
                                                  "bias": [s.bias_x / 65536, s.bias_y / 65536, s.bias_z / 65536]},
                "link": {"up": st.link_down is None, "message": st.link_down or ""}}

    def _send_commands(self) -> None:
        while True:
            try:
                msg = self._commands.get_nowait()
            except queue.Empty:
                break
            # commands reach here validated by the server's schema (view/commands.py); a device that cannot take
            # one now is the device's answer, never the end of this thread
            if msg.get("cmd") == "calibrate":
                ms = msg.get("ms", 0)
                if not (isinstance(ms, int) and not isinstance(ms, bool) and 0 <= ms <= 0xFFFF):
                    self.publish({"type": "ack", "cmd": "calibrate", "result": "bad duration (0..65535 ms)"})
                    continue
                seq = self.sess.send(P.Calibrate(ms))
                self._pending[seq] = ("calibrate", time.monotonic() + ACK_TIMEOUT_S)
                self.publish({"type": "ack", "cmd": "calibrate", "result": "sent"})
        now = time.monotonic()
        for seq, (name, deadline) in list(self._pending.items()):
            if now > deadline:
                self._pending[seq] = (name, float("inf"))
                self.publish({"type": "ack", "cmd": name, "result": f"no acknowledgement within {ACK_TIMEOUT_S:g} s"})

    def _event(self, ev: object) -> None:
        self.state.update(ev)
        if isinstance(ev, P.Orientation):
            self._unwrap(ev.t_us)
            now = time.monotonic()
            if now - self._last_state >= 1.0 / STATE_HZ:
                self._last_state = now
                self.publish(self.snapshot())
            return
        if isinstance(ev, P.Ack) and ev.cmd_seq in self._pending and ev.cmd_type == P.FrameType.CALIBRATE:
            name, _ = self._pending.pop(ev.cmd_seq)
            self.publish({"type": "ack", "cmd": name, "result": P.ACK_NAMES.get(ev.result, str(ev.result))})
        elif isinstance(ev, P.Text):
            self.publish({"type": "text", "text": ev.text})
        elif isinstance(ev, P.DeviceReset):
            self._unwrap.reset()
            self.publish(self.hello())
        if isinstance(ev, (LinkLost, Reconnected, P.DeviceReset, P.Status)):
            self.publish(self.snapshot())

    def _run(self) -> None:
        try:
            self.sess.wait_hello(timeout=min(1.0, self.idle_timeout))
            self.publish(self.hello())
            for ev in self.sess.events(self.duration, idle_timeout=self.idle_timeout):
                self._event(ev)
                self._send_commands()
                if self._stop.is_set():
                    break
        except CliError as exc:  # LinkError, ProtocolMismatch: the page and the command say it
            self.error = exc
            self.state.link_down = str(exc)
        except Exception as exc:  # a bug: the page and the command say it, and imuq view exits non-zero
            self.error = CliError(f"internal error in the device thread: {type(exc).__name__}: {exc} "
                                  f"(please report it)", status=INTERNAL_ERROR)
            self.state.link_down = str(self.error)
        finally:
            final = self.snapshot()
            final["final"] = True
            if self.error is None:
                final["link"] = {"up": False, "message": "stopped"}
            self.publish(final)
            self.done.set()
            if self.on_done is not None:
                self.on_done()


# ---- a log file played back ---------------------------------------------------------------------------------
RECORD = np.dtype([("q", "<f8", (4,)), ("flags", "<i8"), ("seq", "<i8")])


class Track:
    """An orientation log read once, block by block (csvio.TableReader), into two unnamed temporary files that are
    mapped read-only: the times (float64, searched by bisection: a seek touches a few pages) and the records (q,
    flags, seq). The process's memory does not grow with the file's length; the files vanish with the process.

    t: (N,) s, continuous across device resets (after a reset the device's clock starts again: the time axis runs
    on, one step later, the step being the median step of the records before it); q: (N, 4) w, x, y, z; flags and
    seq: (N,) or None (a plain t,qw,qx,qy,qz file); lost: frames lost, from the log's "# lost N frames" lines;
    resets: "# device reset" lines."""

    def __init__(self, path: Path) -> None:
        self.full = True
        try:
            self._read(path, ORIENTATION_COLUMNS.split(","))
        except csvio.CsvFormatError as exc:
            if "expected the header line" not in str(exc) and "no header line" not in str(exc):
                raise CliError(str(exc)) from None
            self.full = False
            try:
                self._read(path, list(csvio.QUAT_COLUMNS))
            except csvio.CsvFormatError as exc2:
                raise CliError(f"{exc2} (or '{ORIENTATION_COLUMNS}', an imuq log)") from None
        if self.n == 0:
            raise CliError(f"{path}: no orientation records to play back")
        self._tf.flush()
        self._rf.flush()
        self.t = np.memmap(self._tf, dtype=np.float64, mode="r", shape=(self.n,))
        rec = np.memmap(self._rf, dtype=RECORD, mode="r", shape=(self.n,))
        self.q = rec["q"]
        self.flags: Optional[np.ndarray] = rec["flags"] if self.full else None
        self.seq: Optional[np.ndarray] = rec["seq"] if self.full else None

    def _read(self, path: Path, columns: List[str]) -> None:
        self._tf = tempfile.TemporaryFile(prefix="imuq-view-")
        self._rf = tempfile.TemporaryFile(prefix="imuq-view-")
        self.n, self.lost, self.resets = 0, 0, 0
        self.nine = False  # a 9-axis estimate (its comments say heading=magnetometer: imuq.eval.nine_axis)
        self._offset = 0.0
        self._last_raw: Optional[float] = None
        self._steps: List[np.ndarray] = []  # positive steps before the first reset (up to STEP_SAMPLE of them)
        self._step: Optional[float] = None
        reader = csvio.TableReader(path, columns, allow_time_resets="device reset",
                                   int_columns=[c for c in ("flags", "seq") if c in columns])
        with reader.items() as items:
            for item in items:
                if isinstance(item, csvio.Comment):
                    words = item.text.split()
                    if NINE_AXIS_COMMENT in words:
                        self.nine = True
                    if item.text.startswith("lost ") and len(words) > 1 and csvio.is_decimal(words[1]):
                        self.lost += int(words[1])
                    elif item.text.startswith("device reset"):
                        self.resets += 1
                    continue
                self._add(item, columns)

    STEP_SAMPLE = 1 << 16

    def _add(self, rows: csvio.Rows, columns: List[str]) -> None:
        raw = rows.cols["t"]
        full = np.concatenate(([self._last_raw], raw)) if self._last_raw is not None else raw
        d = np.diff(full)
        if self._step is None and sum(len(s) for s in self._steps) < self.STEP_SAMPLE:
            self._steps.append(d[d > 0][:self.STEP_SAMPLE])
        add = np.zeros(len(raw))
        for i in np.flatnonzero(d < 0):
            if self._step is None:
                steps = np.concatenate(self._steps) if self._steps else np.zeros(0)
                self._step = float(np.median(steps)) if len(steps) else 0.0
            k = int(i) if self._last_raw is not None else int(i) + 1
            add[k:] += float(full[i] - full[i + 1]) + self._step
        t = raw + (self._offset + add)
        self._offset += float(add[-1])
        self._last_raw = float(raw[-1])
        rec = np.zeros(len(raw), RECORD)
        rec["q"] = np.column_stack([rows.cols[c] for c in ("qw", "qx", "qy", "qz")])
        if "flags" in rows.cols:
            rec["flags"] = rows.cols["flags"].astype(np.int64)
            rec["seq"] = rows.cols["seq"].astype(np.int64)
        self._tf.write(np.ascontiguousarray(t, np.float64).tobytes())
        self._rf.write(rec.tobytes())
        self.n += len(raw)


def load_track(path: Path) -> Track:
    """An orientation log of `imuq log` (t,qw,qx,qy,qz,flags,seq) or any t,qw,qx,qy,qz CSV (replay, sim, sbc)."""
    return Track(path)


class Playback:
    """A Track on a playback clock: seek(t), play(), pause(), speed; tick() publishes the record at the clock's time
    (the last one at or before it) whenever that changes."""

    def __init__(self, path: Path, publish: Publish) -> None:
        self.path = path
        self.track = load_track(path)
        self.publish = publish
        self.playing = False
        self.speed = 1.0
        self.pos = float(self.track.t[0])
        self.index = 0
        self._clock: Optional[float] = None
        self._shown = -1

    def hello(self) -> Message:
        tr = self.track
        return {"type": "hello", "mode": "file", "source": os.fspath(self.path), "device": None,
                "indicators": indicators() if tr.flags is not None else [], "commands": [],
                "t0": float(tr.t[0]), "t1": float(tr.t[-1]), "records": int(len(tr.t))}

    def snapshot(self) -> Message:
        tr, i = self.track, self.index
        flags = int(tr.flags[i]) if tr.flags is not None else None
        seq = int(tr.seq[i]) if tr.seq is not None else None
        span = float(tr.t[-1] - tr.t[0])
        counters = [counter("record", "record", i + 1), counter("records", "records", int(len(tr.t))),
                    counter("duration", "duration", round(span, 3), "s"),
                    counter("rate", "mean rate", round((len(tr.t) - 1) / span, 1) if span > 0 else 0.0, "Hz"),
                    counter("lost", "lost (from the log)", tr.lost), counter("resets", "device resets", tr.resets)]
        return {"type": "state", "frame": frame(seq, int(round(tr.t[i] * 1e6)), tr.q[i], flags,
                                                heading_source="magnetometer" if tr.nine else "relative"),
                "counters": counters, "status": None, "link": {"up": True, "message": ""},
                "playback": {"t": float(tr.t[i]), "pos": self.pos, "playing": self.playing, "speed": self.speed}}

    def seek(self, t: float) -> None:
        tr = self.track
        self.pos = min(max(float(t), float(tr.t[0])), float(tr.t[-1])) if math.isfinite(t) else float(tr.t[0])
        self.index = max(0, int(np.searchsorted(tr.t, self.pos, side="right")) - 1)
        self._clock = time.monotonic() if self.playing else None
        self._show(force=True)

    def play(self) -> None:
        if self.index >= len(self.track.t) - 1:
            self.seek(float(self.track.t[0]))
        self.playing, self._clock = True, time.monotonic()
        self._show(force=True)

    def pause(self) -> None:
        self.playing, self._clock = False, None
        self._show(force=True)

    def command(self, msg: Message) -> None:
        cmd = msg.get("cmd")
        if cmd == "seek":
            self.seek(float(msg.get("t", 0.0)))
        elif cmd == "play":
            self.play()
        elif cmd == "pause":
            self.pause()
        elif cmd == "speed":
            v = float(msg.get("speed", 1.0))
            if math.isfinite(v) and 0 < v <= 100:
                self.speed = v
            self._show(force=True)

    def tick(self) -> None:
        if not self.playing or self._clock is None:
            return
        now = time.monotonic()
        self.pos += (now - self._clock) * self.speed
        self._clock = now
        tr = self.track
        if self.pos >= tr.t[-1]:
            self.pos, self.playing, self._clock = float(tr.t[-1]), False, None
        self.index = max(0, int(np.searchsorted(tr.t, self.pos, side="right")) - 1)
        self._show(force=not self.playing)

    def _show(self, force: bool = False) -> None:
        if force or self.index != self._shown:
            self._shown = self.index
            self.publish(self.snapshot())
