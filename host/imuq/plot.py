"""Flight plots (matplotlib Agg, headless): roll/pitch/yaw, quaternion, output rate and drops; error vs truth.

Files are read block by block (imuq.csvio.TableReader) and every statistic is computed over every sample (rate
and drops per 1 s bin, the error figures of imuq.eval.ErrorStats); only the drawing is decimated: each curve keeps
the minimum and the maximum of every bucket of consecutive samples (Envelope, at most 2 x ENVELOPE_BUCKETS
buckets), so a 10-million-row log draws as fast as a short one and looks the same (spikes stay visible). Yaw is
drawn with a break where it wraps at +-180 deg. The time axis runs on across device resets (marked).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from . import csvio  # noqa: E402
from . import rotation as rot  # noqa: E402
from .errors import CliError  # noqa: E402
from .eval import ErrorStats, error_summary  # noqa: E402

ENVELOPE_BUCKETS = 4000
DEVICE_TOTALS = ("missed_samples", "dropped_frames", "cmd_dropped", "rx_overruns")
QUAT = ("qw", "qx", "qy", "qz")
RESET = "device reset"
PathLike = Union[str, Path]


# ---- decimation for drawing ----------------------------------------------------------------------------------
class Envelope:
    """Min and max of a series per bucket of B consecutive samples, with the position (sample index) of each;
    B doubles when the buckets exceed 2 x target, so memory stays bounded. points() gives the drawing: every
    sample while B = 1, else each bucket's min and max in the order they occur."""

    def __init__(self, target: int = ENVELOPE_BUCKETS) -> None:
        self.target = target
        self.B = 1
        self.n = 0  # samples seen
        self.lo = np.zeros(0)
        self.hi = np.zeros(0)
        self.ilo = np.zeros(0, np.int64)
        self.ihi = np.zeros(0, np.int64)
        self._tail = np.zeros(0)  # samples of the incomplete last bucket

    def add(self, v: np.ndarray) -> None:
        v = np.asarray(v, dtype=np.float64)
        start = self.n - len(self._tail)  # index of the tail's first sample
        self.n += len(v)
        data = np.concatenate([self._tail, v]) if len(self._tail) else v
        full = (len(data) // self.B) * self.B
        if full:
            blocks = data[:full].reshape(-1, self.B)
            if not np.isnan(blocks).any():
                jlo, jhi = blocks.argmin(axis=1), blocks.argmax(axis=1)
                allnan = np.zeros(len(blocks), bool)
            else:  # NaN (no truth there): the extremes of the finite values, NaN for an all-NaN bucket
                allnan = np.all(np.isnan(blocks), axis=1)
                jlo = np.argmin(np.where(np.isnan(blocks), np.inf, blocks), axis=1)
                jhi = np.argmax(np.where(np.isnan(blocks), -np.inf, blocks), axis=1)
            rows = np.arange(len(blocks))
            lo = np.where(allnan, np.nan, blocks[rows, jlo])
            hi = np.where(allnan, np.nan, blocks[rows, jhi])
            base = start + rows * self.B
            self.lo = np.concatenate([self.lo, lo])
            self.hi = np.concatenate([self.hi, hi])
            self.ilo = np.concatenate([self.ilo, base + jlo])
            self.ihi = np.concatenate([self.ihi, base + jhi])
        self._tail = data[full:].copy()
        while len(self.lo) > 2 * self.target:
            self._halve()

    def _halve(self) -> None:
        """Merge the buckets pairwise (B doubles); an odd last bucket stays as it is (a smaller bucket is harmless
        for drawing)."""
        m = len(self.lo) // 2 * 2
        lo, hi = self.lo[:m].reshape(-1, 2), self.hi[:m].reshape(-1, 2)
        ilo, ihi = self.ilo[:m].reshape(-1, 2), self.ihi[:m].reshape(-1, 2)
        with np.errstate(invalid="ignore"):
            klo = np.where(np.isnan(lo[:, 0]) | (lo[:, 1] < lo[:, 0]), 1, 0)
            khi = np.where(np.isnan(hi[:, 0]) | (hi[:, 1] > hi[:, 0]), 1, 0)
        r = np.arange(len(lo))
        self.lo = np.concatenate([lo[r, klo], self.lo[m:]])
        self.hi = np.concatenate([hi[r, khi], self.hi[m:]])
        self.ilo = np.concatenate([ilo[r, klo], self.ilo[m:]])
        self.ihi = np.concatenate([ihi[r, khi], self.ihi[m:]])
        self.B *= 2

    def points(self) -> Tuple[np.ndarray, np.ndarray]:
        """(sample indices, values) to draw, in index order."""
        t0 = self.n - len(self._tail)
        ti = np.arange(t0, self.n)
        if self.B == 1:
            return np.concatenate([self.ilo, ti]), np.concatenate([self.lo, self._tail])
        first_lo = self.ilo <= self.ihi
        i1 = np.where(first_lo, self.ilo, self.ihi)
        i2 = np.where(first_lo, self.ihi, self.ilo)
        v1 = np.where(first_lo, self.lo, self.hi)
        v2 = np.where(first_lo, self.hi, self.lo)
        idx = np.column_stack([i1, i2]).ravel()
        val = np.column_stack([v1, v2]).ravel()
        return np.concatenate([idx, ti]), np.concatenate([val, self._tail])


class TimeAxis:
    """Sample index -> time for drawing: the times of every 2^k-th sample (k grows with the series), linear
    between them."""

    def __init__(self, target: int = 4 * ENVELOPE_BUCKETS) -> None:
        self.target = target
        self.step = 1
        self.idx = np.zeros(0, np.int64)
        self.t = np.zeros(0)
        self.n = 0
        self.last_t = math.nan

    def add(self, t: np.ndarray) -> None:
        k = np.arange(self.n, self.n + len(t))
        keep = k % self.step == 0
        self.idx = np.concatenate([self.idx, k[keep]])
        self.t = np.concatenate([self.t, t[keep]])
        self.n += len(t)
        if len(t):
            self.last_t = float(t[-1])
        while len(self.idx) > 2 * self.target:
            self.step *= 2
            keep = self.idx % self.step == 0
            self.idx, self.t = self.idx[keep], self.t[keep]

    def at(self, i: np.ndarray) -> np.ndarray:
        xp = np.concatenate([self.idx, [self.n - 1]]) if self.n else self.idx
        fp = np.concatenate([self.t, [self.last_t]]) if self.n else self.t
        return np.interp(i, xp, fp)


def broken_at_wraps(x: np.ndarray, y: np.ndarray, period: float = 360.0) -> Tuple[np.ndarray, np.ndarray]:
    """Insert a NaN between consecutive points that are more than half a period apart (an angle that wrapped at
    +-180 deg), so the line breaks there instead of crossing the panel."""
    if len(y) < 2:
        return x, y
    jump = np.abs(np.diff(y)) > period / 2
    if not jump.any():
        return x, y
    at = np.flatnonzero(jump) + 1
    return np.insert(x.astype(float), at, np.nan), np.insert(y.astype(float), at, np.nan)


def wrap_deg(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


# ---- geometry -------------------------------------------------------------------------------------------------


DEVICE_LOSSES = "device: losses "


def _device_counters(text: str) -> Optional[Dict[str, int]]:
    """The counters of a 'device: losses k=v ...' comment (None if malformed)."""
    try:
        kv = dict(item.split("=", 1) for item in text[len(DEVICE_LOSSES):].split())
        return {k: int(v) for k, v in kv.items()}
    except ValueError:
        return None


def read_device_losses(path: Path) -> List[Tuple[int, Dict[str, int]]]:
    """The device's loss counters from the '# device: losses k=v ...' lines of an imuq log: (number of data rows
    before the line, counters). Counters restart at a device reset."""
    out: List[Tuple[int, Dict[str, int]]] = []
    rows = -1  # the header line is not a data row
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror}") from None
    for ln in lines:
        if ln.startswith("# device: losses "):
            try:
                kv = dict(item.split("=", 1) for item in ln[len("# device: losses "):].split())
                out.append((max(rows, 0), {k: int(v) for k, v in kv.items()}))
            except ValueError:
                continue
        elif ln.strip() and not ln.startswith("#"):
            rows += 1
    return out


def device_loss_rows(n_rows: int, losses: List[Tuple[int, Dict[str, int]]], key: str) -> np.ndarray:
    """Per data row, how much the device counter `key` grew just before it (a restart after a reset counts from 0)."""
    out = np.zeros(n_rows)
    last = 0
    for row, kv in losses:
        v = kv.get(key, 0)
        inc = v - last if v >= last else v
        last = v
        if inc > 0 and n_rows:
            out[min(row, n_rows - 1)] += inc
    return out


def euler_deg_array(q: np.ndarray) -> np.ndarray:
    """(N,4) w,x,y,z -> (N,3) roll, pitch, yaw in degrees (Z-Y-X)."""
    n = np.linalg.norm(q, axis=1, keepdims=True)
    n[n == 0] = 1.0
    w, x, y, z = (q / n).T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.degrees(np.stack([roll, pitch, yaw], axis=1))


def angle_error_deg(q: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Rotation angle between two (N,4) quaternion series, degrees."""
    qn = q / np.linalg.norm(q, axis=1, keepdims=True)
    tn = truth / np.linalg.norm(truth, axis=1, keepdims=True)
    d = np.clip(np.abs(np.sum(qn * tn, axis=1)), 0, 1)
    return np.degrees(2 * np.arccos(d))


def _interp_quat(t: np.ndarray, tt: np.ndarray, tq: np.ndarray) -> np.ndarray:
    """Truth quaternions tq at times tt, interpolated at t (sign-continuous, renormalised; clamped at the ends)."""
    tq = tq.copy()
    flip = np.cumsum(np.concatenate([[0], (np.sum(tq[1:] * tq[:-1], axis=1) < 0).astype(np.int64)])) % 2 == 1
    tq[flip] = -tq[flip]
    out = np.stack([np.interp(t, tt, tq[:, k]) for k in range(4)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return out / np.linalg.norm(out, axis=1, keepdims=True)


def truth_at(t: np.ndarray, truth: Dict[str, np.ndarray]) -> np.ndarray:
    """Truth quaternions interpolated at times t (sign-continuous, renormalised)."""
    return _interp_quat(np.asarray(t, float), truth["t"], np.stack([truth[c] for c in QUAT], axis=1))


class TruthCursor:
    """A truth file read block by block, interpolated at increasing times (at(t)); a time before the last one
    asked (a device reset restarts the device's clock) reads the file again from its start."""

    def __init__(self, path: PathLike) -> None:
        self.path = path
        self._open()

    def _open(self) -> None:
        if getattr(self, "_rows", None) is not None:
            self._rows.close()
        self._rows = csvio.TableReader(self.path, ("t",) + QUAT, exact=False).rows_only()
        self.t = np.zeros(0)
        self.q = np.zeros((0, 4))
        self.done = False
        self.asked = -math.inf

    def at(self, t: np.ndarray) -> np.ndarray:
        if len(t) == 0:
            return np.zeros((0, 4))
        if t[0] < self.asked:
            self._open()
        self.asked = float(t[-1])
        while not self.done and (len(self.t) == 0 or self.t[-1] < t[-1]):
            try:
                r = next(self._rows)
            except StopIteration:
                self.done = True
                break
            self.t = np.concatenate([self.t, r.cols["t"]])
            self.q = np.concatenate([self.q, np.column_stack([r.cols[c] for c in QUAT])])
        if len(self.t) == 0:
            raise CliError(f"{self.path}: no truth rows")
        i = np.searchsorted(self.t, t)
        if i[-1] < len(self.t) and np.array_equal(self.t[np.minimum(i, len(self.t) - 1)], t):
            out = self.q[i]  # truth at exactly these times (a replay against its simulation): no interpolation
            out = out / np.linalg.norm(out, axis=1, keepdims=True)
        else:
            out = _interp_quat(t, self.t, self.q)
        keep = max(0, int(np.searchsorted(self.t, t[-1], side="right")) - 1)  # the row before the next block
        self.t, self.q = self.t[keep:], self.q[keep:]
        return out

    def close(self) -> None:
        self._rows.close()


# ---- the statistics of a flight, block by block ----------------------------------------------------------------
@dataclass
class FlightSeries:
    """Everything plot_flight draws, accumulated from blocks of a log (add_block) and, with truth, the errors."""
    bin_s: float = 1.0
    curves: Dict[str, Envelope] = field(default_factory=dict)
    time: TimeAxis = field(default_factory=TimeAxis)
    records: np.ndarray = field(default_factory=lambda: np.zeros(0))  # records in each bin
    counts: np.ndarray = field(default_factory=lambda: np.zeros(0))   # record intervals ending in each bin
    spans: np.ndarray = field(default_factory=lambda: np.zeros(0))    # their summed length, us
    drops: np.ndarray = field(default_factory=lambda: np.zeros(0))
    missed: np.ndarray = field(default_factory=lambda: np.zeros(0))   # samples the device missed, per bin
    device: Dict[str, int] = field(default_factory=dict)  # the device's loss counters' growth over the log
    has_device: bool = False  # the log holds '# device: losses' lines (a protocol 2 device)
    reset_at: List[float] = field(default_factory=list)
    errors: Optional[ErrorStats] = None
    samples: int = 0
    no_truth: int = 0
    _t0_us: Optional[int] = None
    _offset_us: int = 0      # added to device time after resets (joined time)
    _last_us: Optional[int] = None
    _step_us: Optional[int] = None
    _unwrap_last: Dict[str, float] = field(default_factory=dict)
    _pending_lost: float = 0.0
    _pending_missed: float = 0.0
    _device_last: Dict[str, int] = field(default_factory=dict)
    _reset_pending: bool = False
    truth_label: str = "truth"  # what the truth is called in the legend (a ULog's: the autopilot's reference)
    nine: bool = False          # a 9-axis estimate (heading=magnetometer): errors titled without alignment
    mag_norm: Optional[Envelope] = None   # the magnetometer panel (--mag): |m| uT and the dip seen through the
    mag_dip: Optional[Envelope] = None    # estimate's attitude, at the magnetometer's own times
    mag_time: Optional[TimeAxis] = None
    mag_unusable: int = 0

    def add_mag(self, t: np.ndarray, m: np.ndarray, q: np.ndarray) -> None:
        """Magnetometer samples (n, 3) uT at times t (s) with the estimate's attitude q (n, 4) at each: their
        norm and dip (the angle of the field below the estimated horizontal), unusable ones counted."""
        from .magnetometer import usable
        if self.mag_norm is None or self.mag_dip is None or self.mag_time is None:
            self.mag_norm, self.mag_dip, self.mag_time = Envelope(), Envelope(), TimeAxis()
        ok = usable(m)
        self.mag_unusable += int(np.count_nonzero(~ok))
        if not ok.any():
            return
        e = rot.rotate(rot.normalize(q[ok]), m[ok])
        self.mag_norm.add(np.linalg.norm(m[ok], axis=1))
        self.mag_dip.add(np.degrees(np.arctan2(-e[:, 2], np.hypot(e[:, 0], e[:, 1]))))
        self.mag_time.add(np.asarray(t, np.float64)[ok])

    def __post_init__(self) -> None:
        for name in ("roll", "pitch", "yaw") + QUAT + ("err_incl", "err_unaligned"):
            self.curves[name] = Envelope()

    def note_lost(self, frames: int) -> None:
        self._pending_lost += frames

    def note_reset(self) -> None:
        self._reset_pending = True

    def note_device_losses(self, counters: Dict[str, int]) -> None:
        """A '# device: losses k=v ...' line: each counter's growth since the last line (a smaller value: the
        counters restarted, after a device reset) counts; the missed samples go to the next record's bin."""
        self.has_device = True
        for k, v in counters.items():
            if k == "t_us":
                continue
            last = self._device_last.get(k, 0)
            inc = v - last if v >= last else v
            self._device_last[k] = v
            if inc > 0:
                self.device[k] = self.device.get(k, 0) + inc
                if k == "missed_samples":
                    self._pending_missed += inc

    def add_block(self, t_dev: np.ndarray, q: np.ndarray, truth_q: Optional[np.ndarray] = None,
                  lost: Optional[np.ndarray] = None, resets: Optional[np.ndarray] = None,
                  missed: Optional[np.ndarray] = None) -> None:
        """A block of records: device time (s), quaternions (n, 4), optionally the truth at those times, the frames
        lost before each record and the records that start a new boot (else from note_lost/note_reset)."""
        n = len(t_dev)
        if n == 0:
            return
        t_us = np.rint(np.asarray(t_dev, np.float64) * 1e6).astype(np.int64)
        prev_last = self._last_us  # the previous block's last record (joined time)
        if self._step_us is None and n > 1:
            d = np.diff(t_us)
            d = d[d > 0]
            self._step_us = int(np.median(d)) if len(d) else None
        rs = np.zeros(n, bool) if resets is None else np.asarray(resets, bool).copy()
        if self._reset_pending:
            rs[0] = True
            self._reset_pending = False
        # joined time: after a reset the new boot follows the last record one typical interval later
        joined = np.empty(n, np.int64)
        start = 0
        for i in list(np.flatnonzero(rs)) + [n]:
            if i > start:
                joined[start:i] = t_us[start:i] + self._offset_us
                self._last_us = int(joined[i - 1])
            if i < n:
                if self._last_us is not None:
                    self._offset_us = self._last_us + (self._step_us or 0) - int(t_us[i])
                    self.reset_at.append((self._last_us + (self._step_us or 0)) / 1e6)
                start = i
        if self._t0_us is None:
            self._t0_us = int(joined[0])
        self._last_us = int(joined[-1])
        self.time.add(joined / 1e6)
        # rate and drops per bin of joined time (integer microseconds: a record at an edge is in one bin only); each
        # record after the first closes an interval: the partial last bin's rate is its intervals over their summed
        # length (not its records over a width its first record may not start at)
        lost_v = np.zeros(n) if lost is None else np.asarray(lost, np.float64).copy()
        lost_v[0] += self._pending_lost
        self._pending_lost = 0.0
        missed_v = np.zeros(n) if missed is None else np.asarray(missed, np.float64).copy()
        missed_v[0] += self._pending_missed
        self._pending_missed = 0.0
        b = (joined - self._t0_us) // int(round(self.bin_s * 1e6))
        iv = np.diff(joined, prepend=joined[0] if prev_last is None else prev_last).astype(np.float64)
        closes = np.ones(n)
        if prev_last is None:
            closes[0] = 0.0
        m = int(b[-1]) + 1
        if m > len(self.counts):
            grow = np.zeros(m - len(self.counts))
            self.records, self.counts, self.spans, self.drops, self.missed = (
                np.concatenate([a, grow]) for a in (self.records, self.counts, self.spans, self.drops, self.missed))
        self.records += np.bincount(b, minlength=len(self.records))
        self.counts += np.bincount(b, weights=closes, minlength=len(self.counts))
        self.spans += np.bincount(b, weights=iv * closes, minlength=len(self.spans))
        self.drops += np.bincount(b, weights=lost_v, minlength=len(self.drops))
        self.missed += np.bincount(b, weights=missed_v, minlength=len(self.missed))
        eul = euler_deg_array(q)
        yaw = eul[:, 2]
        # roll and yaw unwrapped across blocks (drawn wrapped, with breaks: their envelopes stay true in a bucket
        # that crosses +-180 deg)
        for k, name in ((0, "roll"), (2, "yaw")):
            prev = self._unwrap_last.get(name)
            un = np.degrees(np.unwrap(np.radians(eul[:, k] if prev is None else np.concatenate([[prev], eul[:, k]]))))
            if prev is not None:
                un = un[1:]
            self._unwrap_last[name] = float(un[-1])
            self.curves[name].add(un)
        self.curves["pitch"].add(eul[:, 1])
        for k, name in enumerate(QUAT):
            self.curves[name].add(q[:, k])
        self.samples += n
        if truth_q is not None:
            self._add_truth_angles(np.asarray(truth_q, np.float64))
            if self.errors is None:
                self.errors = ErrorStats()
            ok = np.all(np.isfinite(truth_q), axis=1) & np.all(np.isfinite(q), axis=1) & \
                (np.linalg.norm(np.nan_to_num(q), axis=1) > 0)
            self.no_truth += int(np.count_nonzero(~ok))
            incl = np.full(n, np.nan)
            raw = np.full(n, np.nan)
            if ok.any():
                a_incl, a_raw = self.errors.add(q[ok], truth_q[ok], times=(joined / 1e6)[ok])
                incl[ok] = np.degrees(a_incl)
                raw[ok] = np.degrees(a_raw)
            self.curves["err_incl"].add(incl)
            self.curves["err_unaligned"].add(raw)
            if self.truth_label != "truth":  # a reference (a ULog's, turned to the estimate's mean heading)
                from .ulog import heading_difference
                head = np.full(n, np.nan)
                if ok.any():
                    head[ok] = np.degrees(heading_difference(q[ok], truth_q[ok]))
                self.curves.setdefault("err_heading", Envelope()).add(head)

    def _add_truth_angles(self, truth_q: np.ndarray) -> None:
        """The truth's (or reference's) roll/pitch/yaw, drawn over the estimate's: NaN where it has none; roll and
        yaw unwrapped across its finite samples and blocks, as the estimate's."""
        ok = np.all(np.isfinite(truth_q), axis=1)
        eul = np.full((len(truth_q), 3), np.nan)
        if ok.any():
            eul[ok] = euler_deg_array(truth_q[ok])
        for k, name in ((0, "truth_roll"), (1, "truth_pitch"), (2, "truth_yaw")):
            v = eul[:, k]
            if k != 1 and ok.any():
                prev = self._unwrap_last.get(name)
                f = v[ok] if prev is None else np.concatenate([[prev], v[ok]])
                un = np.degrees(np.unwrap(np.radians(f)))
                v = v.copy()
                v[ok] = un if prev is None else un[1:]
                self._unwrap_last[name] = float(v[ok][-1])
            self.curves.setdefault(name, Envelope()).add(v)

    def _widths(self) -> np.ndarray:
        """The time each bin stands for: bin_s, the last bin the summed length of its record intervals."""
        w = np.full(len(self.records), float(self.bin_s))
        if len(w) and self.spans[-1] > 0:
            w[-1] = self.spans[-1] / 1e6
        return w

    def per_second(self, counts: np.ndarray) -> np.ndarray:
        """Counts per bin as a rate (see rate_and_drops)."""
        return counts / self._widths()

    def rate_and_drops(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bin edges (m+1,) in s of joined time, records per s (m,), frames lost per s (m,)): a full bin's records
        (or frames lost) over bin_s; the partial last bin's record intervals over their summed length (a bin with
        a single record and no interval: NaN); the last edge is the last record."""
        if self._t0_us is None or self._last_us is None:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        m = len(self.records)
        bin_us = int(round(self.bin_s * 1e6))
        edges = (self._t0_us + np.arange(m + 1) * bin_us) / 1e6
        edges[-1] = max(edges[-2], min(edges[-1], self._last_us / 1e6))
        rate = self.records / self.bin_s
        if self.spans[-1] > 0:
            rate[-1] = self.counts[-1] / (self.spans[-1] / 1e6)
        elif m > 1 or self.records[-1] <= 1:
            rate[-1] = np.nan
        return edges, rate, self.per_second(self.drops)


def rate_and_drops(t: np.ndarray, lost_rows: Optional[np.ndarray], bin_s: float = 1.0):
    """Per-bin output rate (records/s) and frames lost per bin (lost_rows: frames lost before each row, as
    counted by the receiver; the seq column alone can't tell, since raw/status frames share the numbering).
    Returns (bin starts, rate, drops per s)."""
    if len(t) == 0:
        return np.array([]), np.array([]), np.array([])
    s = FlightSeries(bin_s=bin_s)
    q = np.tile([1.0, 0, 0, 0], (len(t), 1))
    s.add_block(np.asarray(t, float), q, lost=lost_rows if lost_rows is not None and len(lost_rows) == len(t)
                else None)
    edges, rate, drops = s.rate_and_drops()
    return edges[:-1], rate, drops


# ---- reading ---------------------------------------------------------------------------------------------------
def _lost_frames(text: str) -> int:
    if text.startswith("lost "):
        try:
            return int(text.split()[1])
        except (IndexError, ValueError):
            return 0
    return 0


def read_csv(path: PathLike) -> Dict[str, np.ndarray]:
    """Columns of an orientation CSV (t,qw,qx,qy,qz and whatever else its header names), in memory, plus "_lost":
    frames lost just before each row, from the "# lost N frames" lines that imuq log writes for every sequence
    gap, and "_reset": True for the first row after a "# device reset" line (the device's time starts again)."""
    parts: Dict[str, List[np.ndarray]] = {}
    lost: List[np.ndarray] = []
    resets: List[np.ndarray] = []
    pending, reset = 0, False
    try:
        for item in csvio.TableReader(path, ("t",) + QUAT, exact=False, optional=("*",), allow_time_resets=RESET):
            if isinstance(item, csvio.Comment):
                pending += _lost_frames(item.text)
                reset = reset or item.text.startswith(RESET)
                continue
            for c, v in item.cols.items():
                parts.setdefault(c, []).append(v)
            lo = np.zeros(len(item))
            lo[0] = pending
            rs = np.zeros(len(item), bool)
            rs[0] = reset
            lost.append(lo)
            resets.append(rs)
            pending, reset = 0, False
    except csvio.CsvFormatError as exc:
        raise CliError(str(exc)) from None
    out = {c: np.concatenate(v) for c, v in parts.items()}
    for c in ("t",) + QUAT:
        out.setdefault(c, np.zeros(0))
    out["_lost"] = np.concatenate(lost) if lost else np.zeros(0)
    out["_reset"] = np.concatenate(resets) if resets else np.zeros(0, bool)
    return out


def series_from_file(path: PathLike, truth_path: Optional[PathLike] = None,
                     progress: Optional[Callable[[int, int], None]] = None,
                     truth_label: str = "truth", mag_path: Optional[PathLike] = None,
                     magcal: Optional[PathLike] = None) -> FlightSeries:
    """The FlightSeries of a log or replay output read block by block (and of its truth file; with mag_path, a
    t,mx,my,mz file or an IMU CSV with those columns: each magnetometer sample seen through the estimate at the
    first record at or after its time; magcal: an `imuq magcal` JSON applied to it first)."""
    from .eval import nine_axis
    from .magnetometer import read_mag_file
    s = FlightSeries(truth_label=truth_label)
    truth = TruthCursor(truth_path) if truth_path is not None else None
    try:
        s.nine = nine_axis(csvio.leading_comments(path))
        mt, mm = read_mag_file(mag_path) if mag_path is not None else (None, None)
        if magcal is not None and mm is not None:
            from .magcal import MagcalError, load
            try:
                mm = load(magcal).apply(mm)
            except MagcalError as exc:
                raise CliError(str(exc)) from None
        reader = csvio.TableReader(path, ("t",) + QUAT, exact=False, allow_time_resets=RESET, progress=progress)
        with reader.items() as items:
            for item in items:
                if isinstance(item, csvio.Comment):
                    s.note_lost(_lost_frames(item.text))
                    if item.text.startswith(RESET):
                        s.note_reset()
                    elif item.text.startswith(DEVICE_LOSSES):
                        kv = _device_counters(item.text)
                        if kv is not None:
                            s.note_device_losses(kv)
                    continue
                c = item.cols
                q = np.column_stack([c[k] for k in QUAT])
                s.add_block(c["t"], q, truth.at(c["t"]) if truth is not None else None)
                if mt is not None and mm is not None and len(c["t"]):
                    t_us = np.rint(c["t"] * 1e6).astype(np.int64)
                    k = int(np.searchsorted(mt, t_us[-1], side="right"))
                    if k:
                        idx = np.searchsorted(t_us, mt[:k], side="left")
                        s.add_mag(mt[:k] / 1e6, mm[:k], q[idx])
                        mt, mm = mt[k:], mm[k:]
    except csvio.CsvFormatError as exc:
        raise CliError(str(exc)) from None
    finally:
        if truth is not None:
            truth.close()
    if s.samples == 0:
        raise CliError(f"{path}: no records to plot")
    return s


# ---- drawing ---------------------------------------------------------------------------------------------------
def error_figures(stats: ErrorStats) -> Dict[str, float]:
    """The error figures the plot titles and make demo's summary print (imuq.eval's, the same names)."""
    return stats.result()


def error_title(m: Dict[str, float]) -> str:
    return "error vs truth: " + error_summary(m)


def draw(s: FlightSeries, title: str = "imuq flight") -> Figure:
    n_ax = (4 if s.errors is not None else 3) + (1 if s.mag_time is not None else 0)
    fig, axes = plt.subplots(n_ax, 1, figsize=(11, 2.6 * n_ax + 0.6), sharex=True)
    T = s.time.at

    def curve(ax: plt.Axes, name: str, label: str, wrap: bool = False, **kw: object) -> None:
        i, v = s.curves[name].points()
        x = T(i)
        if wrap:
            v = wrap_deg(v)
            x, v = broken_at_wraps(x, v)
        ax.plot(x, v, label=label, lw=1, **kw)

    ax = axes[0]
    curve(ax, "roll", "roll", wrap=True)
    curve(ax, "pitch", "pitch")
    curve(ax, "yaw", "yaw", wrap=True)
    if "truth_roll" in s.curves:  # the truth (or reference) dashed over the estimate, in the same colours
        for k, name in enumerate(("roll", "pitch", "yaw")):
            curve(ax, f"truth_{name}", f"{name} ({s.truth_label})", wrap=name != "pitch", color=f"C{k}", ls="--",
                  alpha=0.7)
    ax.set_ylabel("angle [deg]")
    ax.set_ylim(-185, 185)
    ax.set_title("roll / pitch / yaw (lines break where roll or yaw wraps at +-180 deg)")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[1]
    for name in QUAT:
        curve(ax, name, name)
    ax.set_ylabel("quaternion")
    ax.set_title("quaternion components")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    edges, rate, drops = s.rate_and_drops()
    if np.any(np.isfinite(rate)):
        ax.stairs(rate, edges, baseline=None, label="output rate", lw=1)
        lo, hi = float(np.nanmin(rate)), float(np.nanmax(rate))
        pad = max(1.0, 0.05 * hi)
        ax.set_ylim(max(0.0, lo - pad), hi + pad)
    ax.set_ylabel("rate [Hz]")
    total_lost = float(np.sum(s.drops))
    ax.set_title("output rate (records per s) and frames lost" +
                 (f": {int(round(total_lost))} in all" if total_lost else ": none"))
    ax2 = ax.twinx()
    if len(rate) and np.any(drops > 0):
        ax2.stairs(drops, edges, fill=True, color="tab:red", alpha=0.5, label="frames lost")
    top = float(np.max(drops)) if len(drops) else 0.0
    if s.has_device and len(rate):  # what the device itself counted: sensor samples it missed, commands dropped
        missed = s.per_second(s.missed)
        if np.any(missed > 0):
            ax2.stairs(missed, edges, fill=True, color="tab:purple", alpha=0.6, label="samples missed (device)")
        top = max(top, float(np.max(missed)))
        d = {k: s.device.get(k, 0) for k in DEVICE_TOTALS}
        ax.set_title(ax.get_title() + f"; device: {d['missed_samples']} samples missed, {d['dropped_frames']} "
                     f"frames dropped, {d['cmd_dropped']} commands dropped, {d['rx_overruns']} rx overruns",
                     fontsize=9)
    if ax2.get_legend_handles_labels()[0]:
        ax2.legend(loc="upper right", fontsize=8)
    ax2.set_ylim(0, max(1.0, top * 1.15))
    ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax2.set_ylabel("frames lost per s")
    if s.errors is not None:
        ax = axes[3]
        if s.errors.n:
            m = error_figures(s.errors)
            curve(ax, "err_incl", "inclination", color="tab:blue")
            if s.nine:  # a 9-axis estimate is scored with no heading alignment: the unaligned total is the figure
                curve(ax, "err_unaligned", "total (9-axis: no heading alignment)", color="tab:red")
            else:
                al, at = Envelope(), TimeAxis()  # the heading-aligned error needs the offset: a pass over the errors
                for tb, a in s.errors.aligned_blocks(math.radians(m["heading_offset_deg"])):
                    al.add(np.degrees(a))
                    at.add(tb)
                i, v = al.points()
                ax.plot(at.at(i), v, lw=1, color="tab:red", label="total, heading-aligned")
                curve(ax, "err_unaligned", "total, unaligned", color="tab:gray", alpha=0.6)
            if "err_heading" in s.curves:
                curve(ax, "err_heading", "heading (signed)", color="tab:green", alpha=0.8)
            ax.set_title(("error vs truth: " + error_summary(m, s.nine)) if s.truth_label == "truth" else
                         "difference to the reference: " + error_summary(m, s.nine), fontsize=9)
            ax.legend(loc="upper right", fontsize=8)
        else:
            ax.set_title("error vs truth: no sample with a finite truth")
        ax.set_ylabel("error [deg]")
    if s.mag_time is not None and s.mag_norm is not None and s.mag_dip is not None:
        ax = axes[-1]
        i, v = s.mag_norm.points()
        ax.plot(s.mag_time.at(i), v, lw=1, color="tab:purple", label="|m|")
        ax.set_ylabel("|m| [uT]")
        ax3 = ax.twinx()
        i, v = s.mag_dip.points()
        ax3.plot(s.mag_time.at(i), v, lw=1, color="tab:olive", label="dip (estimate's horizontal)")
        ax3.set_ylabel("dip [deg]")
        ax.set_title("magnetometer: field strength and dip (a disturbance changes both)"
                     + (f"; {s.mag_unusable} unusable samples (nan, empty, zero) skipped" if s.mag_unusable else ""),
                     fontsize=9)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax3.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=8)
    for ax in axes:
        for x in s.reset_at:
            ax.axvline(x, color="black", ls="--", lw=0.8)
    if s.reset_at:
        axes[0].text(s.reset_at[0], 1.0, " device reset", transform=axes[0].get_xaxis_transform(), va="top",
                     fontsize=8)
    axes[-1].set_xlabel("t [s]" + (" (device time; each boot after a device reset follows the last)"
                                   if s.reset_at else ""))
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_flight(log: Dict[str, np.ndarray], truth: Optional[Dict[str, np.ndarray]] = None,
                title: str = "imuq flight",
                device: Optional[List[Tuple[int, Dict[str, int]]]] = None) -> Figure:
    """The figure of a log held in memory (read_csv's dictionary; truth likewise; device: read_device_losses)."""
    for c in ("t",) + QUAT:
        if c not in log:
            raise CliError(f"the log has no column {c!r} (expected t,qw,qx,qy,qz)")
    s = FlightSeries()
    q = np.stack([log[c] for c in QUAT], axis=1)
    tq = truth_at(log["t"], truth) if truth is not None else None
    missed = None
    if device:
        n = len(log["t"])
        s.has_device = True
        missed = device_loss_rows(n, device, "missed_samples")
        s.device = {k: int(device_loss_rows(n, device, k).sum()) for k in DEVICE_TOTALS}
    s.add_block(log["t"], q, tq, lost=log.get("_lost"), resets=log.get("_reset"), missed=missed)
    return draw(s, title)


IMAGE_FORMATS: Dict[str, str] = {}


def image_formats() -> Dict[str, str]:
    """Extensions matplotlib's Agg backend writes (png, pdf, svg, ...) -> description."""
    if not IMAGE_FORMATS:
        IMAGE_FORMATS.update(plt.figure().canvas.get_supported_filetypes())
        plt.close("all")
    return IMAGE_FORMATS


def check_image_path(path: PathLike) -> str:
    """The image format of an output name (its extension), or CliError before any work."""
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    fmts = image_formats()
    if not ext:
        raise CliError(f"{p}: no image format in the name: end it with one of "
                       f"{', '.join('.' + f for f in sorted(fmts))}")
    if ext not in fmts:
        raise CliError(f"{p}: '.{ext}' is not an image format matplotlib writes (one of "
                       f"{', '.join('.' + f for f in sorted(fmts))})")
    return ext


def save_plot(log_path: PathLike, out_path: PathLike, truth_path: Optional[PathLike] = None, dpi: int = 100,
              progress: Optional[Callable[[int, int], None]] = None, truth_label: str = "truth",
              title: Optional[str] = None, mag_path: Optional[PathLike] = None,
              magcal: Optional[PathLike] = None) -> Figure:
    """log (and truth) read block by block -> image file, written to a temporary file renamed into place."""
    fmt = check_image_path(out_path)
    s = series_from_file(log_path, truth_path, progress, truth_label, mag_path, magcal)
    fig = draw(s, title=title or f"imuq flight: {Path(log_path).name}")
    try:
        Path(out_path).parent.mkdir(parents=True, exist_ok=True)
        with csvio.OutputFile(out_path) as out:
            with open(out.fd, "wb", closefd=False) as fh:
                fig.savefig(fh, dpi=dpi, format=fmt)
    finally:
        plt.close(fig)
    return fig
