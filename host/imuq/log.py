"""Flight log writer: orientation CSV (t,qw,qx,qy,qz,flags,seq) and optional raw-sample CSV, flushed per record;
'#' lines record the hello, device resets, sequence gaps, the device's text lines and link losses."""
from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Optional, Tuple

from . import convention, csvio
from . import protocol as P
from .errors import CliError, OutputError
from .session import LinkLost, Reconnected
from .telemetry import Unwrapper, accel_m_s2, gyro_rad_s

ORIENTATION_COLUMNS = "t,qw,qx,qy,qz,flags,seq"
RAW_COLUMNS = "t,gx,gy,gz,ax,ay,az,t_us,raw_ax,raw_ay,raw_az,raw_gx,raw_gy,raw_gz"
# a device with a magnetometer (protocol 3): its counts (chip axes) and the RAW frame's mag_flags (protocol.RAW_MAG_*)
# on every row; mag_flags 0 (and counts 0) on the rows without a reading
RAW_MAG_COLUMNS = RAW_COLUMNS + ",raw_mx,raw_my,raw_mz,mag_flags"


def raw_path_for(path: Path) -> Path:
    """flight.csv -> flight.raw.csv"""
    return path.with_name(path.stem + ".raw" + (path.suffix or ".csv"))


def _q(v: int) -> str:
    return repr(v / 65536.0)  # exact: a Q16 value is a dyadic rational, the shortest repr round-trips


class _Writer:
    """A CSV file written one whole line per write() system call, unbuffered: a killed process leaves only
    complete lines behind. Opened by open() (the log opens its files once the link has delivered a frame), created
    or truncated, or appended to. A write that fails (disk full, I/O error, file size limit) cuts the file back to
    its last whole line and raises OutputError."""

    def __init__(self, path: Path, append: bool = False) -> None:
        self.path = path
        self.append = append
        self.fd = -1
        self.size = 0        # bytes of whole lines in the file
        self.regular = True
        self.lines = 0

    def probe(self) -> None:
        """Fails now (CliError) if the file could not be opened later: its folder cannot be made or written."""
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CliError(f"cannot write {self.path}: {exc.strerror}") from None
        target = self.path if self.path.exists() else self.path.parent
        if not os.access(target, os.W_OK):
            raise CliError(f"cannot write {self.path}: Permission denied")

    def open(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            flags = os.O_WRONLY | os.O_CREAT | (os.O_APPEND if self.append else os.O_TRUNC)
            self.fd = os.open(self.path, flags, 0o666)
            st = os.fstat(self.fd)
            self.regular = stat.S_ISREG(st.st_mode)
            self.size = st.st_size if self.regular else 0
            if self.append and self.size and self.regular:
                with open(self.path, "rb") as fh:  # a file that ends inside a line gets its line ended first
                    fh.seek(self.size - 1)
                    if fh.read(1) != b"\n":
                        self.line("")
        except OSError as exc:
            raise CliError(f"cannot write {self.path}: {exc.strerror}") from None

    def line(self, text: str) -> None:
        self.write_lines(text + "\n", 1)

    def comment(self, text: str) -> None:
        """A '# ' line through the one comment writer (csvio.comment_line: one line, controls escaped)."""
        self.write_lines(csvio.comment_line(text), 1)

    def write_lines(self, text: str, count: int) -> None:
        """count whole lines (text ends with a newline) in one write: all of them or none stay in the file."""
        data = text.encode()
        done = 0
        try:
            while done < len(data):  # regular files write everything at once; be correct anyway
                done += os.write(self.fd, data[done:])
        except OSError as exc:
            if done and self.regular:
                try:
                    os.ftruncate(self.fd, self.size)  # no partial line stays behind
                except OSError:
                    pass
            raise OutputError(exc.errno, f"cannot write {self.path}: {exc.strerror}") from None
        self.size += len(data)
        self.lines += count

    def close(self) -> None:
        if self.fd >= 0:
            try:
                os.fsync(self.fd)
            except OSError:
                pass  # not a regular file (e.g. /dev/null)
            os.close(self.fd)
            self.fd = -1


class FlightLog:
    """Create it before opening the link; start(hello) opens the files (once the link has delivered a valid frame:
    a link that never comes up leaves an existing file as it was), then add events. append: add to the files."""

    def __init__(self, path: Path, raw: bool = False, append: bool = False, frame: str = "enu") -> None:
        self.path = Path(path)
        self.frame = frame  # frame convention of the orientation rows (imuq.convention); the device sends ENU
        self.raw_path = raw_path_for(self.path) if raw else None
        self.out = _Writer(self.path, append)
        self.raw = _Writer(self.raw_path, append) if self.raw_path else None
        self.raw_mag: Optional[bool] = None  # the raw log's kind: with the magnetometer columns (set at start)
        for w, cols in ((self.out, ORIENTATION_COLUMNS), (self.raw, RAW_COLUMNS)):
            if w is not None:
                w.probe()  # an unwritable path fails before the link is opened
                if append:
                    self._check_append(w.path, cols)
        self.mag_unlogged = 0  # magnetometer readings a 6-axis raw log had no columns for
        self.records = 0
        self.raw_records = 0
        self.hello: Optional[P.Hello] = None
        self._t = Unwrapper()
        self._t_raw = Unwrapper()
        self._started = False
        self._losses: Optional[Tuple[int, ...]] = None  # the device's loss counters last written

    def _check_append(self, path: Path, cols: str) -> None:
        """--append adds to a log of the same kind only: the same header (an IMU CSV or a raw log would no longer
        read back) and the same frame convention."""
        try:
            st = os.stat(path)
        except OSError:
            return  # a new file
        if not stat.S_ISREG(st.st_mode) or st.st_size == 0:
            return
        try:
            comments, header = csvio.leading_lines(path)
        except csvio.CsvFormatError as exc:
            raise CliError(f"--append: {exc}") from None
        names = [c.strip() for c in header.split(",")] if header is not None else None
        if names is None:
            return  # comments only: a log whose link never delivered a row
        if cols == RAW_COLUMNS and names == RAW_MAG_COLUMNS.split(","):
            self.raw_mag = True  # appending to a raw log with the magnetometer columns: go on with them
            return
        if names != cols.split(","):
            raise CliError(f"--append: {path} is not an imuq flight log of this kind (its header is "
                           f"'{header[:60]}', expected '{cols}'): appending would mix row kinds; choose another file")
        if cols == ORIENTATION_COLUMNS and convention.frame_of(comments) != self.frame:
            raise CliError(f"--append: {path} holds {convention.frame_of(comments).upper()} orientations, this log "
                           f"writes {self.frame.upper()} (--frame {convention.frame_of(comments)})")

    @property
    def started(self) -> bool:
        return self._started

    def start(self, hello: Optional[P.Hello], url: str) -> None:
        self.hello = hello
        self.out.open()
        if self.raw is not None:
            self.raw.open()
        self._started = True
        if self.raw_mag is None:
            self.raw_mag = (not self.raw.size if self.raw is not None else True) and hello is not None and \
                hello.has_mag
        for w, cols in ((self.out, ORIENTATION_COLUMNS),
                        (self.raw, RAW_MAG_COLUMNS if self.raw_mag else RAW_COLUMNS)):
            if w is None:
                continue
            if w.size:  # --append to a log: a new session, whose device time starts again for the readers
                w.comment(f"appended: imuq flight log, protocol {P.PROTOCOL_VERSION}, source {url}")
                w.comment(f"device reset: hello: {hello.describe()}" if hello else "device reset: hello: none")
                continue
            w.comment(f"imuq flight log, protocol {P.PROTOCOL_VERSION}, source {url}")
            w.comment(f"hello: {hello.describe()}" if hello else "hello: none received")
            if w is self.out:
                w.comment(convention.comment(self.frame))
            if w is self.raw:
                w.comment("raw_* are the sensor's int16 counts (bit-exact replay); t,g*,a* in s, rad/s, m/s^2 "
                          "from the datasheet sensitivities")
                if self.raw_mag:
                    w.comment("raw_m* are the magnetometer's int16 counts (chip axes), mag_flags the RAW frame's "
                              "(1 a reading given to the heading filter, 2 out of range, 4 one skipped; 0 none)")
            w.line(cols)

    def comment(self, text: str) -> None:
        """A '# ' line in both files (csvio.comment_line: one line, control characters escaped)."""
        for w in (self.out, self.raw):
            if w is not None:
                w.comment(text)

    def add(self, ev: object) -> None:
        if not self._started:
            self.start(None, "?")
        if isinstance(ev, P.Orientation):
            t = self._t(ev.t_us)
            w, x, y, z = convention.convert_q16((ev.w, ev.x, ev.y, ev.z), self.frame)
            self.out.line(f"{t // 1_000_000}.{t % 1_000_000:06d},{_q(w)},{_q(x)},{_q(y)},{_q(z)},"
                          f"{ev.flags},{ev.seq}")
            self.records += 1
        elif isinstance(ev, P.RawSample) and self.raw is not None:
            t = self._t_raw(ev.t_us)
            g = self.hello.gyro_range if self.hello else 3
            a = self.hello.accel_range if self.hello else 3
            self.raw.line(f"{t // 1_000_000}.{t % 1_000_000:06d},{gyro_rad_s(ev.gx, g)!r},{gyro_rad_s(ev.gy, g)!r},"
                          f"{gyro_rad_s(ev.gz, g)!r},{accel_m_s2(ev.ax, a)!r},{accel_m_s2(ev.ay, a)!r},"
                          f"{accel_m_s2(ev.az, a)!r},{t},{ev.ax},{ev.ay},{ev.az},{ev.gx},{ev.gy},{ev.gz}" +
                          (f",{ev.mx},{ev.my},{ev.mz},{ev.mag_flags or 0}" if self.raw_mag else ""))
            self.raw_records += 1
            if ev.mag_flags and not self.raw_mag:
                self.mag_unlogged += 1
                if self.mag_unlogged == 1:
                    self.raw.comment("the device sends magnetometer readings, but this raw log was started "
                                     "without its columns: they are not logged (counted at the end)")
        elif isinstance(ev, P.SequenceGap):
            self.comment(f"lost {ev.lost} frames (expected seq {ev.expected}, got {ev.got})")  # both files
        elif isinstance(ev, P.DeviceReset):
            self.hello = ev.hello
            self._t.reset()
            self._t_raw.reset()
            self._losses = None
            self.comment(f"device reset: hello: {ev.hello.describe()}")
        elif isinstance(ev, P.Text):
            self.comment(f"device: {ev.text}")  # e.g. the calibration windows a bit-exact replay needs
        elif isinstance(ev, P.Status) and ev.has_losses:  # what the device lost: a line when a counter changes
            key = (ev.dropped_frames,) + tuple(v for k, v in (ev.losses() or {}).items() if k != "cmd_received")
            if key != self._losses:
                self._losses = key
                self.comment(f"device: losses {ev.losses_kv()}")
        elif isinstance(ev, LinkLost):
            self.comment(f"{ev.message}; reconnecting")
        elif isinstance(ev, Reconnected):
            self.comment(f"link back after {ev.down_s:.1f} s (reconnection {ev.count})")

    def close(self) -> None:
        if self.mag_unlogged and self.raw is not None:
            self.raw.comment(f"{self.mag_unlogged} magnetometer readings not logged (a 6-axis raw log)")
        self.out.close()
        if self.raw is not None:
            self.raw.close()
