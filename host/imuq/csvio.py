"""CSV files of the project: IMU samples `t,gx,gy,gz,ax,ay,az` and orientations `t,qw,qx,qy,qz`.

Format: optional `#` comment lines and blank lines anywhere, one header line (the column names), then one record
per line of comma-separated numbers; t in seconds, rates in rad/s, accelerations in m/s^2, quaternions w,x,y,z
body->earth. A UTF-8 byte-order mark before the first line is ignored; a file whose name ends in `.gz` (or that
starts with the gzip magic bytes) is decompressed on the fly.

Reading is in chunks (TableReader: blocks of about 16 MB, parsed by pyarrow's CSV parser when it is installed,
else by numpy), so memory does not grow with the file; the readers that return whole arrays (read_imu_csv, ...)
are built on it. Readers fail on the first malformed line with its number (CsvFormatError): a wrong number of
values, a value that is not a number, a time that is not finite or that does not increase (duplicated or going
backwards; `allow_time_resets` names the comment after which the time may start again, as after a device reset).

Writers write to a temporary file in the target's folder and rename it into place when complete (OutputFile), so
a failed write leaves no partial output and an existing file is replaced only by a complete one.
"""
from __future__ import annotations

import gzip
import io
import math
import os
import queue
import re
import stat
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import (Callable, Dict, Generator, Iterable, Iterator, List, Optional, Sequence, Tuple, Union)

import numpy as np
from numpy.typing import NDArray

from .devtext import clean
from .errors import WRITE_ERRNOS, OutputError

# pyarrow: the fast CSV parser and float formatter, imported on first use (start-up time of the commands that do
# not read files); numpy does the same work, slower, where pyarrow is not installed (no wheel for the platform).
# USE_ARROW = False forces numpy (tests).
USE_ARROW: Optional[bool] = None
_pa = None
_pacsv = None


def _use_arrow() -> bool:
    global USE_ARROW, _pa, _pacsv
    if USE_ARROW is None or (USE_ARROW and _pa is None):
        try:
            import pyarrow
            import pyarrow.csv
            _pa, _pacsv, USE_ARROW = pyarrow, pyarrow.csv, True
        except ImportError:
            USE_ARROW = False
    return bool(USE_ARROW)

IMU_COLUMNS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
QUAT_COLUMNS = ("t", "qw", "qx", "qy", "qz")
RAW_COLUMNS = ("t_us", "gx", "gy", "gz", "ax", "ay", "az")

PathLike = Union[str, "os.PathLike[str]"]
F64 = NDArray[np.float64]

BLOCK_BYTES = 4 << 20           # read size; a chunk of rows never spans more than one block
MAX_LINE_BYTES = 1 << 20        # a "line" longer than this is not a CSV record (binary file)
GZIP_MAGIC = b"\x1f\x8b"
BOM = b"\xef\xbb\xbf"


class CsvFormatError(ValueError):
    """A file that is not the expected CSV; the message names the file and line."""


@dataclass
class ImuData:
    t: F64      # (N,) s
    gyro: F64   # (N,3) rad/s
    accel: F64  # (N,3) m/s^2
    comments: List[str]

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass
class QuatData:
    t: F64   # (N,) s
    q: F64   # (N,4) w,x,y,z
    comments: List[str]

    def __len__(self) -> int:
        return int(self.t.shape[0])


# ---- reading ---------------------------------------------------------------------------------------------------
@dataclass
class Comment:
    """A '#' line (text without the '#' and surrounding blanks) at line number lineno."""
    lineno: int
    text: str


@dataclass
class Rows:
    """Consecutive records starting at line number lineno (no comment or blank line between them)."""
    lineno: int
    cols: Dict[str, np.ndarray]   # column name -> (n,) float64 (int64 for int_columns)

    def __len__(self) -> int:
        return len(next(iter(self.cols.values()))) if self.cols else 0


def open_binary(path: PathLike) -> Tuple[io.BufferedIOBase, Callable[[], int], int]:
    """(a binary reader of the file's content -- gunzipped if it is gzip --, a function giving the bytes of the file
    consumed so far, the file's size). CsvFormatError if it cannot be opened."""
    name = os.fspath(path)
    try:
        raw = _open_once(name)
    except IsADirectoryError:
        raise CsvFormatError(f"{name}: is a directory, not a file") from None
    except OSError as exc:
        raise CsvFormatError(f"{name}: cannot read: {exc.strerror or exc}") from None
    try:
        size = os.fstat(raw.fileno()).st_size
        magic = raw.peek(2)[:2] if hasattr(raw, "peek") else b""
    except OSError as exc:
        raw.close()
        raise CsvFormatError(f"{name}: cannot read: {exc.strerror or exc}") from None
    if magic == GZIP_MAGIC:
        return gzip.GzipFile(fileobj=raw, mode="rb"), raw.tell, size  # type: ignore[return-value]
    return raw, raw.tell, size


# A pipe or FIFO (`<(zcat imu.csv.gz)`, mkfifo, /dev/stdin from a pipe) can be read only once, and the tools read
# their inputs more than once (the comment and header pre-scans, then the data): its bytes are copied once into an
# unnamed temporary file (on disk: memory does not grow), which every later open of the same pipe reads again. The
# copy refuses a line longer than MAX_LINE_BYTES as it goes (an endless stream without newlines stops there).
_SPOOLED: Dict[Tuple[int, int], int] = {}  # (st_dev, st_ino) of a pipe -> descriptor of its copy (process-wide)


def _open_once(name: str) -> io.BufferedReader:
    st = os.stat(name)
    if not stat.S_ISFIFO(st.st_mode) and not stat.S_ISSOCK(st.st_mode):
        return open(name, "rb")
    key = (st.st_dev, st.st_ino)
    if key not in _SPOOLED:
        copy = tempfile.TemporaryFile(prefix="imuq-pipe-")
        with open(name, "rb", buffering=0) as src:
            since_newline, lineno, first = 0, 1, b""
            while True:
                block = src.read(1 << 20)
                if not block:
                    break
                if len(first) < 2:
                    first += block[:2 - len(first)]
                copy.write(block)
                if first[:2] == GZIP_MAGIC:
                    continue  # compressed: the reader checks its lines after decompression
                k = block.rfind(b"\n")
                since_newline = len(block) - k - 1 if k >= 0 else since_newline + len(block)
                lineno += block.count(b"\n")
                if since_newline > MAX_LINE_BYTES:
                    copy.close()
                    raise CsvFormatError(f"{name}:{lineno}: a line longer than {MAX_LINE_BYTES} bytes: not a CSV "
                                         f"file")
        copy.flush()
        _SPOOLED[key] = os.dup(copy.fileno())
        copy.close()
    fd = os.dup(_SPOOLED[key])
    os.lseek(fd, 0, os.SEEK_SET)
    return os.fdopen(fd, "rb")


def open_once(path: Union[str, "os.PathLike[str]"]) -> io.BufferedReader:
    """An input opened for reading in binary; a pipe or FIFO read once into its copy (above), so that a look at its
    first bytes (a format's magic) does not consume them."""
    return _open_once(os.fspath(path))


class TableReader:
    """Chunked reader of one CSV file: iterate it for Comment and Rows items, in file order.

    columns: the columns to return, in this order. exact=True: the header must be exactly these names (the
    project's own formats); exact=False: the header must contain them (other columns are skipped), and `optional`
    columns are returned too when present (("*",): every column of the header). int_columns are parsed as integers. time_column ("t", or None): its
    values must be finite and strictly increasing (CsvFormatError names the line), except right after a comment
    that starts with allow_time_resets (e.g. "device reset"). parse_data=False: only the header and the comments
    (a fast scan). empty_nan: columns whose empty fields read as nan (a sensor that has no sample on that row,
    e.g. a slower magnetometer's mx,my,mz). progress(done_bytes, total_bytes) is called per block.
    """

    def __init__(self, path: PathLike, columns: Sequence[str], *, exact: bool = True,
                 optional: Sequence[str] = (), int_columns: Sequence[str] = (), time_column: Optional[str] = "t",
                 allow_time_resets: Optional[str] = None, strict_time: bool = True, parse_data: bool = True,
                 progress: Optional[Callable[[int, int], None]] = None, empty_nan: Sequence[str] = ()) -> None:
        self.path = path
        self.empty_nan = set(empty_nan)
        self.name = os.fspath(path)
        self.want = tuple(columns)
        self.exact = exact
        self.optional = tuple(optional)
        self.int_columns = set(int_columns)
        self.time_column = time_column
        self.allow_time_resets = allow_time_resets
        self.strict_time = strict_time
        self.progress = progress
        self.parse_data = parse_data
        self.header: Optional[List[str]] = None
        self.columns: Tuple[str, ...] = ()     # what each Rows holds (want + optional present), set by the header
        self.comments: List[str] = []
        self.rows = 0
        self._last_t: Optional[float] = None
        self._last_t_line = 0

    # -- the public iteration --
    def __iter__(self) -> Iterator[Union[Comment, Rows]]:
        """The items in file order. With PREFETCH, a thread reads and parses the next blocks (pyarrow and the file
        reads release the GIL) while the caller works on this one; at most PREFETCH items wait."""
        if not PREFETCH:
            yield from self._iter_direct()
            return
        q: "queue.Queue[object]" = queue.Queue(maxsize=PREFETCH)
        stop = threading.Event()

        def work() -> None:
            try:
                for item in self._iter_direct():
                    while not stop.is_set():
                        try:
                            q.put(item, timeout=0.1)
                            break
                        except queue.Full:
                            continue
                    if stop.is_set():
                        return
                q.put(_END)
            except BaseException as exc:  # handed to the caller's thread
                q.put(_Raised(exc))

        th = threading.Thread(target=work, name="imuq-csv-reader", daemon=True)
        th.start()
        try:
            while True:
                item = q.get()
                if item is _END:
                    break
                if isinstance(item, _Raised):
                    raise item.exc
                yield item  # type: ignore[misc]
        finally:
            stop.set()
            while th.is_alive():
                try:
                    q.get(timeout=0.05)
                except queue.Empty:
                    pass
            th.join()

    def _iter_direct(self) -> Iterator[Union[Comment, Rows]]:
        fh, done, total = open_binary(self.path)
        with fh:
            try:
                for item in self._items(fh, done, total):
                    if isinstance(item, Comment):
                        self.comments.append(item.text)
                        if self.allow_time_resets and item.text.startswith(self.allow_time_resets):
                            self._last_t = None
                    yield item
            except (OSError, EOFError, gzip.BadGzipFile) as exc:
                raise CsvFormatError(f"{self.name}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
        if self.header is None:
            raise CsvFormatError(f"{self.name}: no header line '{','.join(self.want)}' (empty file?)")

    def rows_only(self) -> Iterator[Rows]:
        with self.items() as items:
            for item in items:
                if isinstance(item, Rows):
                    yield item

    @contextmanager
    def items(self) -> Iterator[Iterator[Union[Comment, Rows]]]:
        """iter(self), closed when the block ends (its reading thread stops at once, also when an error leaves the
        loop early)."""
        it = iter(self)
        try:
            yield it
        finally:
            it.close()  # type: ignore[attr-defined]

    # -- internals --
    def _items(self, fh: io.BufferedIOBase, done: Callable[[], int], total: int
               ) -> Iterator[Union[Comment, Rows]]:
        lineno = 1
        carry = b""
        first = True
        while True:
            block = fh.read(BLOCK_BYTES)
            eof = not block
            buf = carry + block if carry else block
            del block
            if first and buf:
                first = False
                if buf.startswith(BOM):
                    buf = buf[len(BOM):]
            if not eof:
                end = buf.rfind(b"\n") + 1
                if end == 0:
                    if len(buf) > MAX_LINE_BYTES:
                        raise CsvFormatError(f"{self.name}:{lineno}: a line longer than {MAX_LINE_BYTES} bytes: "
                                             f"not a CSV file")
                    carry = buf
                    continue
            else:
                if buf and not buf.endswith(b"\n"):
                    buf += b"\n"
                end = len(buf)
            if b"\r" in buf:
                buf = buf[:end].replace(b"\r\n", b"\n").replace(b"\r", b"\n") + buf[end:]
                end = buf.rfind(b"\n") + 1 if not eof else len(buf)
            lineno = yield from self._split(buf, 0, end, lineno)
            carry = buf[end:]
            del buf
            if self.progress is not None:
                self.progress(done(), total)
            if eof:
                break

    def _split(self, buf: bytes, pos: int, n: int, lineno: int) -> Generator[Union[Comment, Rows], None, int]:
        """buf[pos:n]: whole lines. Yields the comments and the runs of data lines between them (blank lines,
        indented comments and whitespace-only lines inside a run are left to the careful parser: see _data);
        returns the line number after them."""
        while pos < n:
            if buf[pos] in (0x23, 0x0A):  # a comment or a blank line starts here
                e = buf.index(b"\n", pos) + 1
                line = buf[pos:e].strip()
                if line:
                    yield Comment(lineno, _text(line[1:]).strip())
                lineno += 1
                pos = e
                continue
            j = buf.find(b"#", pos, n)  # '#' is never part of a number: memchr is the fast scan
            while j > 0 and buf[j - 1] != 0x0A:
                j = buf.find(b"#", j + 1, n)  # not at a line start: a malformed line, the parser will say so
            if j < 0:
                j = n
            lineno += yield from self._data(memoryview(buf)[pos:j], lineno)
            pos = j
        return lineno

    def _data(self, run: memoryview, lineno: int) -> Generator[Union[Comment, Rows], None, int]:
        """A run of lines without a comment line start: the header (first), then records. Returns its line count
        (the fast parser takes every line as a record -- an empty line is an error for it -- so its row count is
        the line count; the careful parser counts)."""
        lines = 0
        if self.header is None:
            e = bytes(run[:MAX_LINE_BYTES]).index(b"\n") + 1
            self._set_header(_text(bytes(run[:e])).strip(), lineno)
            run, lineno, lines = run[e:], lineno + 1, 1
            if not len(run):
                return lines
        if not self.parse_data:
            return lines + bytes(run).count(b"\n")
        cols = self._parse_fast(run)
        if cols is None:  # refused: the careful parser names the bad line, or takes what only it accepts
            return lines + (yield from self._parse_careful(bytes(run), lineno))
        rows = Rows(lineno, cols)
        self._check_time(rows)
        self.rows += len(rows)
        yield rows
        return lines + len(rows)

    def _set_header(self, line: str, lineno: int) -> None:
        names = [c.strip() for c in line.split(",")]
        want = ",".join(self.want)
        if self.exact:
            if names != list(self.want):
                raise CsvFormatError(f"{self.name}:{lineno}: expected the header line '{want}', got '{line[:60]}'")
        else:
            missing = [c for c in self.want if c not in names]
            if missing:
                raise CsvFormatError(f"{self.name}:{lineno}: the header line '{line[:60]}' has no column "
                                     f"{', '.join(repr(m) for m in missing)} (expected {want})")
        if len(set(names)) != len(names):
            raise CsvFormatError(f"{self.name}:{lineno}: the header line names a column twice: '{line[:60]}'")
        self.header = names
        optional = [c for c in names if c] if self.optional == ("*",) else self.optional
        self.columns = self.want + tuple(c for c in optional if c in names and c not in self.want)
        self._index = [names.index(c) for c in self.columns]

    def _parse_fast(self, run: memoryview) -> Optional[Dict[str, np.ndarray]]:
        """The columns of a run of plain data lines, or None if the fast parser refuses it (then the careful one
        finds the line and says what is wrong, or accepts what only it accepts, e.g. blank-only lines)."""
        assert self.header is not None
        if _use_arrow():
            types = {c: (_pa.int64() if c in self.int_columns else _pa.float64()) for c in self.columns}
            try:
                tb = _pacsv.read_csv(
                    _pa.BufferReader(_pa.py_buffer(run)),
                    # single-threaded: the prefetch thread already overlaps parsing with the caller's work, and
                    # a task of Arrow's thread pool still running at interpreter exit aborts the process
                    # ("terminate called without an active exception", apache/arrow#34314): seen once in CI on a
                    # refused file
                    read_options=_pacsv.ReadOptions(column_names=self.header, block_size=1 << 22,
                                                    use_threads=False),
                    parse_options=_pacsv.ParseOptions(quote_char=False, double_quote=False, escape_char=False,
                                                      ignore_empty_lines=False),
                    convert_options=_pacsv.ConvertOptions(column_types=types, include_columns=list(self.columns),
                                                          null_values=[], strings_can_be_null=False,
                                                          quoted_strings_can_be_null=False))
            except (_pa.ArrowInvalid, _pa.ArrowTypeError, ValueError):
                return None
            return {c: np.ascontiguousarray(tb.column(c).to_numpy()) for c in self.columns}
        try:
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                a = np.loadtxt(io.BytesIO(bytes(run)), delimiter=",", dtype=np.float64, ndmin=2, comments=None,
                               encoding="utf-8")
        except (ValueError, UserWarning):
            return None
        if a.shape[1] != len(self.header) or a.shape[0] != bytes(run).count(b"\n"):  # blank lines: careful
            return None
        out: Dict[str, np.ndarray] = {}
        for c, i in zip(self.columns, self._index):
            v = np.ascontiguousarray(a[:, i])
            if c in self.int_columns:
                if not np.all(np.isfinite(v) & (v == np.round(v))):
                    return None
                v = v.astype(np.int64)
            out[c] = v
        return out

    def _parse_careful(self, run: bytes, lineno: int) -> Generator[Union[Comment, Rows], None, int]:
        """Line by line (the rules of the format, exactly): names the first bad line. Returns the line count."""
        assert self.header is not None
        width = len(self.header)
        vals: List[List[float]] = []
        start = lineno

        def flush() -> Iterator[Rows]:
            if vals:
                a = np.array(vals, dtype=object).reshape(len(vals), len(self.columns))
                cols = {c: (a[:, k].astype(np.int64) if c in self.int_columns else a[:, k].astype(np.float64))
                        for k, c in enumerate(self.columns)}
                rows = Rows(start, cols)
                self._check_time(rows)
                self.rows += len(rows)
                vals.clear()
                yield rows

        split = run.split(b"\n")[:-1]
        for k, raw in enumerate(split):
            ln = lineno + k
            s = _text(raw).strip()
            if not s or s.startswith("#"):
                yield from flush()
                start = ln + 1
                if s:
                    yield Comment(ln, s[1:].strip())
                continue
            parts = s.split(",")
            if len(parts) != width:
                raise CsvFormatError(f"{self.name}:{ln}: expected {width} values ({','.join(self.header)}), "
                                     f"got {len(parts)}")
            row: List[float] = []
            for c, i in zip(self.columns, self._index):
                p = parts[i].strip()
                if not p and c in self.empty_nan:
                    row.append(math.nan)
                    continue
                try:
                    row.append(parse_int(p) if c in self.int_columns else parse_float(p))
                except ValueError:
                    what = "an integer" if c in self.int_columns else "a number"
                    raise CsvFormatError(f"{self.name}:{ln}: not {what}: {c}='{p[:30]}' in '{s[:60]}'") from None
            vals.append(row)
        yield from flush()
        return len(split)

    def _check_time(self, rows: Rows) -> None:
        c = self.time_column
        if c is None or c not in rows.cols:
            return
        t = rows.cols[c]
        if len(t) == 0:
            return
        bad = ~np.isfinite(t) if t.dtype.kind == "f" else np.zeros(len(t), bool)
        if bad.any():
            i = int(np.argmax(bad))
            raise CsvFormatError(f"{self.name}:{rows.lineno + i}: time {c}={t[i]} is not finite")
        limit = MAX_TIME_US if t.dtype.kind == "i" or c.endswith("_us") else MAX_TIME_S
        far = np.abs(t) > limit
        if far.any():
            i = int(np.argmax(far))
            unit = "us" if limit == MAX_TIME_US else "s"
            raise CsvFormatError(f"{self.name}:{rows.lineno + i}: time {c}={t[i]:g} is outside the range of "
                                 f"times (at most {limit:g} {unit} from 0)")
        if not self.strict_time:
            return
        step = np.diff(t)
        if self._last_t is not None:
            step = np.concatenate([[t[0] - self._last_t], step])
            off = 0
        else:
            off = 1
        nonpos = step <= 0
        if nonpos.any():
            i = int(np.argmax(nonpos)) + off
            ln = rows.lineno + i
            prev = t[i - 1] if i > 0 else self._last_t
            how = "repeats" if t[i] == prev else "goes backwards from"
            prev_line = rows.lineno + i - 1 if i > 0 else self._last_t_line
            raise CsvFormatError(f"{self.name}:{ln}: time {c}={_num(t[i])} {how} {_num(prev)} (line {prev_line}): "
                                 f"the time column must increase")
        self._last_t = t[-1]
        self._last_t_line = rows.lineno + len(t) - 1


# The one number rule of every file the host reads: ASCII decimal (sign, digits, point, exponent) or nan/inf
# words (the time column must be finite), as pyarrow's parser takes them; no '1_000', no other scripts' digits, no
# hex (Python's float()/int() take all three). Times are within MAX_TIME_S of 0 (285 years, so Unix-epoch times
# such as a PX4 SITL log's pass; microseconds stay exact in a float64 below 2^53 us), microsecond columns within
# MAX_TIME_US.
_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf|infinity)",
                    re.IGNORECASE | re.ASCII)
_INT = re.compile(r"[+-]?[0-9]+", re.ASCII)
MAX_TIME_S = 9e9
MAX_TIME_US = 9 * 10 ** 15


def parse_float(text: str) -> float:
    """text (no blanks around it) as a number by the rule above; ValueError otherwise."""
    if not _FLOAT.fullmatch(text):
        raise ValueError(f"not a number: {text!r}")
    return float(text)


def parse_int(text: str) -> int:
    """text as a decimal integer in ASCII digits; ValueError otherwise."""
    if not _INT.fullmatch(text):
        raise ValueError(f"not an integer: {text!r}")
    return int(text)


PREFETCH = 2  # parsed items read ahead by a thread (0: none)
_END = object()


class _Raised:
    def __init__(self, exc: BaseException) -> None:
        self.exc = exc


def _text(b: bytes) -> str:
    return b.decode("utf-8", errors="replace")


def is_decimal(s: str) -> bool:
    """s is a non-negative integer in ASCII digits (str.isdigit also takes other scripts' digits and superscripts,
    int() also takes '1_000' and surrounding blanks)."""
    return s.isascii() and s.isdigit()


def _num(v: object) -> str:
    return f"{v:.6f}" if isinstance(v, (float, np.floating)) else str(v)


def leading_lines(path: PathLike, max_lines: int = 1000) -> Tuple[List[str], Optional[str]]:
    """(the '#' comment lines before a file's header -- where the tools write what a file is: its frame, its source
    --, the header line or None), read without reading the rest: at most max_lines lines of at most MAX_LINE_BYTES
    each (a file without newlines is refused at that length, not read whole)."""
    fh, _, _ = open_binary(path)
    out: List[str] = []
    try:
        with fh:
            for i in range(max_lines):
                raw = fh.readline(MAX_LINE_BYTES + 1)
                if not raw:
                    break
                if len(raw) > MAX_LINE_BYTES:
                    raise CsvFormatError(f"{os.fspath(path)}:{i + 1}: a line longer than {MAX_LINE_BYTES} bytes: "
                                         f"not a CSV file")
                s = _text(raw.lstrip(BOM) if i == 0 else raw).strip()
                if s.startswith("#"):
                    out.append(s[1:].strip())
                elif s:
                    return out, s
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise CsvFormatError(f"{os.fspath(path)}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    return out, None


def leading_comments(path: PathLike, max_lines: int = 1000) -> List[str]:
    """The '#' comment lines before a file's header (leading_lines)."""
    return leading_lines(path, max_lines)[0]


def read_columns(path: PathLike, columns: Sequence[str], **kwargs: object) -> Tuple[Dict[str, np.ndarray], List[str]]:
    """Every row of the file in memory: column name -> array, plus the comments (see TableReader for kwargs)."""
    reader = TableReader(path, columns, **kwargs)  # type: ignore[arg-type]
    parts: Dict[str, List[np.ndarray]] = {}
    for rows in reader.rows_only():
        for c, v in rows.cols.items():
            parts.setdefault(c, []).append(v)
    out = {c: (np.concatenate(parts[c]) if parts.get(c) else
               np.zeros(0, np.int64 if c in reader.int_columns else np.float64)) for c in reader.columns}
    return out, reader.comments


def read_table(path: PathLike, columns: Sequence[str], **kwargs: object) -> Tuple[F64, List[str]]:
    """Rows of numbers under the header `columns`, as an (N, len(columns)) float64 array, plus the comments."""
    cols, comments = read_columns(path, columns, **kwargs)
    data = np.column_stack([cols[c].astype(np.float64) for c in columns]) if columns else np.zeros((0, 0))
    return data.reshape(-1, len(columns)), comments


def read_imu_csv(path: PathLike) -> ImuData:
    cols, comments = read_columns(path, IMU_COLUMNS)
    return ImuData(t=cols["t"], gyro=np.column_stack([cols[c] for c in IMU_COLUMNS[1:4]]).reshape(-1, 3),
                   accel=np.column_stack([cols[c] for c in IMU_COLUMNS[4:7]]).reshape(-1, 3), comments=comments)


def read_quat_csv(path: PathLike) -> QuatData:
    cols, comments = read_columns(path, QUAT_COLUMNS)
    return QuatData(t=cols["t"], q=np.column_stack([cols[c] for c in QUAT_COLUMNS[1:]]).reshape(-1, 4),
                    comments=comments)


def read_raw_csv(path: PathLike) -> Tuple[NDArray[np.int64], NDArray[np.int16], NDArray[np.int16]]:
    cols, _ = read_columns(path, RAW_COLUMNS, int_columns=RAW_COLUMNS, time_column="t_us")
    counts = np.column_stack([cols[c] for c in RAW_COLUMNS[1:]]).reshape(-1, 6)
    if np.any(counts > 32767) or np.any(counts < -32768):
        raise CsvFormatError(f"{os.fspath(path)}: raw counts must be integers in the int16 range")
    return cols["t_us"], counts[:, 0:3].astype(np.int16), counts[:, 3:6].astype(np.int16)


# ---- writing ---------------------------------------------------------------------------------------------------
WRITE_ERRORS = WRITE_ERRNOS


class _Committed:
    """`with` commits the output when the block ends normally, and closes (removes an uncommitted) one always."""

    def commit(self) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self):  # type: ignore[no-untyped-def]
        return self

    def __exit__(self, exc_type: object, *rest: object) -> None:
        if exc_type is None:
            self.commit()
        self.close()


class OutputFile(_Committed):
    """An output written completely or not at all: data goes to a temporary file in the target's folder, renamed
    onto the target by commit() (close() without commit removes it). A target that exists and is not a regular
    file (/dev/null, a FIFO, a terminal) is written directly. New files get the usual permissions (0666 & ~umask),
    a replaced file's permissions are kept."""

    def __init__(self, path: PathLike) -> None:
        self.path = Path(os.fspath(path))
        self.tmp: Optional[str] = None
        self.bytes = 0
        try:
            st = os.stat(self.path)
        except OSError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise OutputError(errno.EISDIR, f"{self.path}: is a directory")
        try:
            if st is not None and not stat.S_ISREG(st.st_mode):
                self.fd = os.open(self.path, os.O_WRONLY)
            else:
                folder = self.path.parent if str(self.path.parent) else Path(".")
                self.fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=folder)
                # a file replaced (--force) keeps its permissions (a 0600 log stays 0600); a new one gets the
                # usual 0666 & ~umask
                os.fchmod(self.fd, stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~_umask())
        except OSError as exc:
            raise OutputError(exc.errno, f"cannot write {self.path}: {exc.strerror or exc}") from None

    def write(self, data: Union[bytes, str]) -> None:
        b = data.encode("utf-8") if isinstance(data, str) else data
        view = memoryview(b)
        try:
            while view:
                n = os.write(self.fd, view)
                view = view[n:]
                self.bytes += n
        except OSError as exc:
            raise OutputError(exc.errno, f"cannot write {self.path}: {exc.strerror or exc}") from None

    def commit(self) -> None:
        try:
            if self.tmp is not None:
                os.fsync(self.fd)
            os.close(self.fd)
            self.fd = -1
            if self.tmp is not None:
                os.replace(self.tmp, self.path)
                self.tmp = None
        except OSError as exc:
            self.close()
            raise OutputError(exc.errno, f"cannot write {self.path}: {exc.strerror or exc}") from None

    def close(self) -> None:
        if self.fd >= 0:
            try:
                os.close(self.fd)
            except OSError:
                pass
            self.fd = -1
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass
            self.tmp = None



def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _atomic_write(path: PathLike, parts: Iterable[Union[str, bytes]]) -> None:
    with OutputFile(path) as out:
        for part in parts:
            out.write(part)


# Exact text of integer-scaled columns, built with numpy (no per-value Python): "int" = an integer, "us" = an
# integer of microseconds written as seconds with 6 decimals, "q16" = a Q16.16 integer written exactly as
# value / 65536 with 16 decimals (2^-16 = 5^16 / 10^16) and a sign place (' ' or '-'), so that Q16 columns have a
# fixed width. Rows are assembled in a byte matrix; NUL bytes (padding of variable-width fields) are dropped.
def _digit_table(count: int, width: int, strip_leading: bool) -> np.ndarray:
    """(count, width) uint8: the decimal digits of 0..count-1 (leading zeros as NUL when strip_leading)."""
    k = np.arange(count, dtype=np.int64)
    tab = np.empty((count, width), np.uint8)
    for j in range(width):
        tab[:, width - 1 - j] = 0x30 + (k // 10 ** j) % 10
    if strip_leading:
        nd = np.searchsorted(_POW10, k, side="right")
        tab[np.arange(width)[None, :] < (width - nd)[:, None]] = 0
    return tab


_POW10 = np.array([0] + [10 ** k for k in range(1, 19)], dtype=np.int64)
_TABLES: Dict[str, np.ndarray] = {}
Q16_TABLE_MAX = 1 << 17   # |value| up to 2.0 through the table


def _table(name: str) -> np.ndarray:
    tab = _TABLES.get(name)
    if tab is None:
        if name == "d4":
            tab = _digit_table(10000, 4, False)
        elif name == "us6":   # '.' and six digits
            tab = np.hstack([np.full((1000000, 1), 0x2E, np.uint8), _digit_table(1000000, 6, False)])
        elif name == "q16":   # value + Q16_TABLE_MAX -> sign (' ' or '-'), integer digit, '.', 16 digits
            v = np.arange(-Q16_TABLE_MAX, Q16_TABLE_MAX + 1, dtype=np.int64)
            a = np.abs(v)
            tab = np.zeros((len(v), 19), np.uint8)
            tab[:, 0] = np.where(v < 0, 0x2D, 0x20)
            tab[:, 1] = 0x30 + (a >> 16)
            tab[:, 2] = 0x2E
            frac = (a & 0xFFFF) * 5 ** 16
            for j in range(16):
                tab[:, 18 - j] = 0x30 + (frac // 10 ** j) % 10
        else:
            raise KeyError(name)
        _TABLES[name] = tab
    return tab


def _int_matrix(ip: np.ndarray, neg: np.ndarray) -> np.ndarray:
    """(n, W) uint8: decimal digits of ip >= 0 with '-' where neg, right-aligned, NUL-padded on the left (no
    padding when every number has the same digit count and sign)."""
    n = len(ip)
    if n == 0:
        return np.zeros((0, 1), np.uint8)
    nd = np.searchsorted(_POW10, ip, side="right")  # digits of each number (0 has one)
    top = int(nd.max())
    groups = (top + 3) // 4
    W = 4 * groups + 1
    M = np.empty((n, W), np.uint8)
    M[:, 0] = 0
    x = ip.copy()
    d4 = _table("d4")
    for g in range(groups):
        M[:, W - 4 * (g + 1):W - 4 * g] = np.take(d4, x % 10000, axis=0)
        x //= 10000
    first = W - nd  # column of the first digit
    if neg.any():
        r = np.flatnonzero(neg)
        M[r, first[r] - 1] = 0x2D
        first[r] -= 1
    lo = int(first.min())
    if lo == int(first.max()):
        return M[:, lo:]  # every row the same width: no padding
    M[np.arange(W)[None, :] < first[:, None]] = 0
    return M[:, lo:]


def _column_matrix(kind: str, v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.int64)
    if kind == "int":
        return _int_matrix(np.abs(v), v < 0)
    if kind == "us":
        neg = v < 0
        ip, fp = np.divmod(np.abs(v), 1_000_000)
        return np.hstack([_int_matrix(ip, neg), np.take(_table("us6"), fp, axis=0)])
    if kind == "q16":
        if len(v) == 0 or int(np.abs(v).max()) <= Q16_TABLE_MAX:
            return np.take(_table("q16"), v + Q16_TABLE_MAX, axis=0)
        a = np.abs(v)
        frac = np.take(_table("q16"), (a & 0xFFFF) + Q16_TABLE_MAX, axis=0)[:, 2:]
        ip = _int_matrix(a >> 16, np.zeros(len(v), bool))
        sign = np.where(v < 0, 0x2D, 0x20).astype(np.uint8)[:, None]
        return np.hstack([sign, ip, frac])
    raise ValueError(f"unknown column kind {kind!r}")


def format_fixed_rows(columns: Sequence[Tuple[str, np.ndarray]]) -> bytes:
    """Lines of comma-separated exact decimals, columns of (kind, int64 values): see _column_matrix."""
    if not columns or len(columns[0][1]) == 0:
        return b""
    n = len(columns[0][1])
    mats = [_column_matrix(kind, v) for kind, v in columns]
    M = np.empty((n, sum(m.shape[1] for m in mats) + len(mats)), np.uint8)
    c = 0
    for k, m in enumerate(mats):
        M[:, c:c + m.shape[1]] = m
        c += m.shape[1]
        M[:, c] = 0x2C if k < len(mats) - 1 else 0x0A
        c += 1
    flat = M.ravel()
    if flat.all():
        return flat.tobytes()
    return np.compress(flat != 0, flat).tobytes()


def format_float_rows(t: np.ndarray, values: np.ndarray) -> bytes:
    """Lines of t (to the microsecond) and float64 values, each written losslessly (shortest round-trip repr)."""
    t = np.asarray(t, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64).reshape(len(t), -1)
    if len(t) == 0:
        return b""
    if _use_arrow():
        cols = {"t": _pa.array(np.round(t * 1e6) / 1e6)}
        for k in range(values.shape[1]):
            cols[f"c{k}"] = _pa.array(np.ascontiguousarray(values[:, k]))
        sink = io.BytesIO()
        _pacsv.write_csv(_pa.table(cols), sink,
                         write_options=_pacsv.WriteOptions(include_header=False, quoting_style="none"))
        return sink.getvalue()
    row_fmt = ",".join(["%.6f"] + ["%r"] * values.shape[1]) + "\n"
    return "".join(row_fmt % tuple(r) for r in np.column_stack([t, values]).tolist()).encode()


def comment_line(text: str) -> str:
    """The one writer of a '#' comment line: one line whatever text holds (line breaks become spaces, other
    control characters are escaped: devtext.clean), so a comment can never forge a data row or a header."""
    return "# " + clean(" ".join(str(text).splitlines()), limit=MAX_COMMENT_CHARS) + "\n"


MAX_COMMENT_CHARS = 4096


def comment_lines(comments: Optional[Sequence[str]]) -> str:
    """Comment lines: one per line of each comment (comment_line)."""
    return "".join(comment_line(cl) for c in comments or () for cl in (str(c).splitlines() or [""]))


def _check(name: str, a: np.ndarray, width: int, n: int) -> None:
    if a.ndim != 2 or a.shape[1] != width or a.shape[0] != n:
        raise ValueError(f"{name} must have shape ({n}, {width}), got {a.shape}")


CHUNK_ROWS = 65536


def _lines(columns: Sequence[str], t: np.ndarray, values: np.ndarray, comments: Optional[Sequence[str]],
           kind: str = "float") -> Iterable[Union[str, bytes]]:
    """The file's text in parts: comments, header, then blocks of rows. kind "float": t in s and float64 values;
    "raw": t_us and counts as integers; "q16": t in s and Q16 integers (written exactly, value / 65536)."""
    yield comment_lines(comments) + ",".join(columns) + "\n"
    for i in range(0, t.shape[0], CHUNK_ROWS):
        yield format_block(t[i:i + CHUNK_ROWS], values[i:i + CHUNK_ROWS], kind)


def format_block(t: np.ndarray, values: np.ndarray, kind: str) -> bytes:
    if kind == "raw":  # t_us and counts, integers
        return format_fixed_rows([("int", t)] + [("int", values[:, k]) for k in range(values.shape[1])])
    if kind == "q16":  # t in s (or int64 us), values Q16 integers
        t_us = t if np.asarray(t).dtype.kind == "i" else np.rint(np.asarray(t, np.float64) * 1e6).astype(np.int64)
        return format_fixed_rows([("us", t_us)] + [("q16", values[:, k]) for k in range(values.shape[1])])
    return format_float_rows(t, values)


class CsvWriter(_Committed):
    """A CSV output written in blocks (write_block), complete or not at all (commit; see OutputFile)."""

    def __init__(self, path: PathLike, columns: Sequence[str], comments: Optional[Sequence[str]] = None,
                 kind: str = "float") -> None:
        self.out = OutputFile(path)
        self.kind = kind
        self.rows = 0
        try:
            self.out.write(comment_lines(comments) + ",".join(columns) + "\n")
        except BaseException:
            self.out.close()
            raise

    def write_block(self, t: np.ndarray, values: np.ndarray) -> None:
        if len(t):
            self.out.write(format_block(t, values, self.kind))
            self.rows += len(t)

    def commit(self) -> None:
        self.out.commit()

    def close(self) -> None:
        self.out.close()



def write_imu_csv(path: PathLike, t: np.ndarray, gyro: np.ndarray, accel: np.ndarray,
                  comments: Optional[Sequence[str]] = None) -> None:
    """t in s (written to the microsecond), gyro rad/s, accel m/s^2 (shortest round-trip repr: lossless)."""
    t = np.asarray(t, dtype=np.float64)
    gyro, accel = np.asarray(gyro, dtype=np.float64), np.asarray(accel, dtype=np.float64)
    _check("gyro", gyro, 3, t.shape[0])
    _check("accel", accel, 3, t.shape[0])
    _atomic_write(path, _lines(IMU_COLUMNS, t, np.column_stack([gyro, accel]), comments))


def write_quat_csv(path: PathLike, t: np.ndarray, q: np.ndarray, comments: Optional[Sequence[str]] = None) -> None:
    t, q = np.asarray(t, dtype=np.float64), np.asarray(q, dtype=np.float64)
    _check("q", q, 4, t.shape[0])
    _atomic_write(path, _lines(QUAT_COLUMNS, t, q, comments))


def write_raw_csv(path: PathLike, t_us: np.ndarray, raw_gyro: np.ndarray, raw_accel: np.ndarray,
                  comments: Optional[Sequence[str]] = None) -> None:
    """Raw sensor counts: `t_us,gx,gy,gz,ax,ay,az` as integers (chip axes, int16)."""
    t_us = np.asarray(t_us).astype(np.int64)
    _check("raw_gyro", np.asarray(raw_gyro), 3, t_us.shape[0])
    _check("raw_accel", np.asarray(raw_accel), 3, t_us.shape[0])
    values = np.column_stack([np.asarray(raw_gyro), np.asarray(raw_accel)]).astype(np.int64)
    _atomic_write(path, _lines(RAW_COLUMNS, t_us, values, comments, kind="raw"))
