"""Orientation error of an estimate against truth: inclination, heading-aligned total and final error (degrees).

Per sample, with the earth-frame error rotation e = q_est (x) q_true^-1 = (w, x, y, z):
- inclination: the angle between the estimated and the true direction of gravity (earth z) seen in the body frame,
  i.e. the tilt error, blind to heading: 2 atan2(sqrt(x^2 + y^2), sqrt(w^2 + z^2)).
- total: the rotation angle of e, 2 atan2(|(x, y, z)|, |w|); "heading-aligned" after removing one constant yaw
  offset psi about earth z (a 6-axis filter cannot know absolute heading): the angle of q_z(psi) (x) e.
Two choices of the offset:
- evaluate() / `imuq eval`: the offset that minimises the RMS angle over the samples ("heading-aligned total");
- broad_score() / `imuq eval` with a truth file that has a `movement` column: the BROAD dataset's own definition
  (bench/data/broad/README.md): psi_i = 2 atan2(e_z, e_w) per scored sample, psi_bar = atan2(sum sin psi_i,
  sum cos psi_i), the total angle of q_z(-psi_bar) (x) e ("total, mean heading removed"); RMS over the samples with
  movement = 1 and a finite truth.
unaligned_rms_deg / unaligned_max_deg: the total angle without any heading alignment, 2 acos|e_w|; final_deg: the
total angle error of the last sample, unaligned; final_aligned_deg: heading-aligned. q and -q are the same rotation
everywhere.
- heading: the rotation of e about earth z (its twist about z), 2 atan2(|e_z|, |e_w|), unaligned.
A 9-axis estimate (a magnetometer fixes heading) is scored as the BROAD dataset scores one (bench/data/broad,
/work/shared/data/broad-dev/README.md): no heading alignment of any kind: the unaligned total is the figure,
heading and inclination beside it (nine_axis(): an estimate whose comments say heading=magnetometer, as
`imuq replay` writes them with a magnetometer).

Everything is computed block by block (ErrorStats): the per-sample error is kept as three float64 numbers
(h = |(e_x, e_y)|, e_w, e_z), in memory up to SPILL_SAMPLES and in an unnamed temporary file
beyond, so memory does not grow with the length of the files; the RMS-optimal offset is found by a safeguarded
Newton iteration on the derivative of the summed squared angle, a few passes over the stored errors.
CSV helpers are re-exported from imuq.csvio.
"""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Callable, Dict, Iterator, List, Optional, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import csvio
from . import rotation as rot
from .csvio import (CsvFormatError, ImuData, QuatData, read_imu_csv, read_quat_csv,  # noqa: F401 (re-exports)
                    read_raw_csv, write_imu_csv, write_quat_csv, write_raw_csv)

Z = np.array([0.0, 0.0, 1.0])
SPILL_SAMPLES = 1 << 20       # per-sample errors kept in memory up to this many, then in a temporary file
SEARCH_HALF_WIDTH = math.radians(10.0)   # the RMS-optimal offset is sought within this of the chordal optimum
F64 = NDArray[np.float64]


def inclination_error(est_q: ArrayLike, truth_q: ArrayLike) -> np.ndarray:
    """Per-sample tilt error (rad): angle between R_est^T z and R_truth^T z."""
    ge = rot.rotate_inv(rot.normalize(est_q), Z)
    gt = rot.rotate_inv(rot.normalize(truth_q), Z)
    return np.arctan2(np.linalg.norm(np.cross(ge, gt), axis=-1), np.sum(ge * gt, axis=-1))


def _aligned_angles(h: np.ndarray, w: np.ndarray, z: np.ndarray, psi: float) -> np.ndarray:
    """Angle of q_z(psi) (x) e per sample, from h = |(e_x, e_y)|, e_w, e_z (atan2 form: exact for tiny angles)."""
    c, s = math.cos(0.5 * psi), math.sin(0.5 * psi)
    w2 = c * w - s * z
    z2 = c * z + s * w
    return 2.0 * np.arctan2(np.sqrt(h * h + z2 * z2), np.abs(w2))


def _cost_derivs(h: np.ndarray, w: np.ndarray, z: np.ndarray, psi: float) -> Tuple[float, float, float, float]:
    """(C, C', C'', max a) at psi of C = sum a^2, a = aligned angle. With w', z' the rotated e_w, e_z, N =
    sqrt(h^2 + z'^2), D = |w'| (|e| = 1): a' = sgn(w') z' / N and a'' = D h^2 / (2 N^3); a / N -> 2 / D as N -> 0,
    and a a'' = (a / N) D h^2 / (2 N^2) stays bounded (h <= N)."""
    c, s = math.cos(0.5 * psi), math.sin(0.5 * psi)
    w2 = c * w - s * z
    z2 = c * z + s * w
    N = np.hypot(h, z2)
    D = np.abs(w2)
    a = np.arctan2(N, D)
    a *= 2.0
    if (N < 1e-150).any():
        small = N < 1e-150
        Ns = np.where(small, 1.0, N)
        a_over_n = np.where(small, 2.0 / np.where(D > 0, D, 1.0), a / Ns)
        hn = np.where(small, 0.0, h / Ns)
    else:
        Ns, a_over_n, hn = N, a / N, h / N
    d1 = z2 * np.sign(w2)
    d1 /= Ns  # a' = sgn(w2) z2 / N
    hn *= hn
    hn *= D
    aa2 = float(np.dot(a_over_n, hn)) * 0.5
    return (float(np.dot(a, a)), float(2.0 * np.dot(a, d1)), float(2.0 * (np.dot(d1, d1) + aa2)),
            float(np.max(a)) if len(a) else 0.0)


class ErrorStats:
    """Error metrics accumulated block by block: add(est_q, truth_q) for each block of matched samples, then
    result() (the evaluate() dictionary) and broad() (the dataset's metrics, for the samples added with
    scored=True)."""

    def __init__(self, spill_samples: int = SPILL_SAMPLES) -> None:
        self.spill_samples = spill_samples
        self._mem: List[F64] = []      # blocks of (5, n), each row contiguous: h, w, z of e, scored (0/1), t
        self._file: Optional[IO[bytes]] = None
        self.n = 0
        self.n_scored = 0
        self._incl_sq = 0.0
        self._incl_max = 0.0
        self._incl_sq_scored = 0.0
        self._raw_sq = 0.0
        self._raw_max = 0.0
        self._raw_sq_scored = 0.0
        self._head_sq = 0.0
        self._head_max = 0.0
        self._head_sq_scored = 0.0
        self._s2a = 0.0   # sum r^2 sin 2 alpha = 2 w z   (the chordal optimum)
        self._c2a = 0.0   # sum r^2 cos 2 alpha = w^2 - z^2
        self._sin_psi = 0.0  # sum sin psi_i, cos psi_i over the scored samples (the dataset's circular mean)
        self._cos_psi = 0.0
        self._last: Optional[F64] = None
        self._best_cache: Optional[Tuple[float, float, float]] = None

    def add(self, est_q: ArrayLike, truth_q: ArrayLike, scored: Optional[ArrayLike] = None,
            times: Optional[ArrayLike] = None) -> Tuple[F64, F64]:
        """A block of matched samples: estimate and truth (n, 4); scored (n,) bool: the samples broad() scores
        (default all); times (n,): their times, given back by aligned_blocks(). Returns the block's inclination
        and unaligned total angle per sample (rad)."""
        e = np.asarray(est_q, dtype=np.float64).reshape(-1, 4)
        t = np.asarray(truth_q, dtype=np.float64).reshape(-1, 4)
        if e.shape != t.shape:
            raise ValueError(f"estimate has {e.shape[0]} samples, truth has {t.shape[0]}")
        if len(e) == 0:
            return np.zeros(0), np.zeros(0)
        en = np.linalg.norm(e, axis=1)
        tn = np.linalg.norm(t, axis=1)
        if not (np.all(np.isfinite(en)) and np.all(np.isfinite(tn)) and np.all(en > 0) and np.all(tn > 0)):
            raise ValueError("quaternions must be finite and non-zero")
        d = rot.mul(e / en[:, None], rot.conj(t / tn[:, None]))
        w, x, y, z = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
        h = np.hypot(x, y)
        r = np.hypot(w, z)
        sc = np.ones(len(d), bool) if scored is None else np.asarray(scored, bool).reshape(-1)
        incl = 2.0 * np.arctan2(h, r)
        self._incl_sq += float(np.sum(incl * incl))
        self._incl_max = max(self._incl_max, float(np.max(incl)))
        self._incl_sq_scored += float(np.sum((incl * incl)[sc]))
        self._s2a += float(np.sum(2.0 * w * z))
        self._c2a += float(np.sum(w * w - z * z))
        raw = _aligned_angles(h, w, z, 0.0)
        self._raw_sq += float(np.sum(raw * raw))
        self._raw_max = max(self._raw_max, float(np.max(raw)))
        self._raw_sq_scored += float(np.sum((raw * raw)[sc]))
        head = 2.0 * np.arctan2(np.abs(z), np.abs(w))
        self._head_sq += float(np.sum(head * head))
        self._head_max = max(self._head_max, float(np.max(head)))
        self._head_sq_scored += float(np.sum((head * head)[sc]))
        psi = 2.0 * np.arctan2(z[sc], w[sc])
        self._sin_psi += float(np.sum(np.sin(psi)))
        self._cos_psi += float(np.sum(np.cos(psi)))
        self._best_cache = None
        self.n += len(d)
        self.n_scored += int(np.count_nonzero(sc))
        tt = np.zeros(len(d)) if times is None else np.asarray(times, np.float64).reshape(-1)
        block = np.vstack([h, w, z, sc.astype(np.float64), tt])
        self._last = block[:, -1].copy()
        self._store(block)
        return incl, raw

    # -- the stored per-sample errors --
    def _store(self, block: F64) -> None:
        if self._file is None and self.n <= self.spill_samples:
            self._mem.append(block)
            return
        if self._file is None:
            self._file = tempfile.TemporaryFile(prefix="imuq-eval-")
            for b in self._mem:
                self._write(b)
            self._mem = []
        self._write(block)

    def _write(self, block: F64) -> None:
        assert self._file is not None
        self._file.write(np.int64(block.shape[1]).tobytes() + np.ascontiguousarray(block).tobytes())

    def _blocks(self) -> Iterator[F64]:
        if self._file is None:
            yield from self._mem
            return
        self._file.flush()
        self._file.seek(0)
        while True:
            head = self._file.read(8)
            if len(head) < 8:
                break
            n = int(np.frombuffer(head, np.int64)[0])
            yield np.frombuffer(self._file.read(40 * n), dtype=np.float64).reshape(5, n)

    def _derivs(self, psi: float, stride: int = 1) -> Tuple[float, float, float, float]:
        c = g = k = m = 0.0
        for b in self._blocks():
            if stride > 1:
                b = np.ascontiguousarray(b[:3, ::stride])
            cc, gg, kk, mm = _cost_derivs(b[0], b[1], b[2], psi)
            c, g, k, m = c + cc, g + gg, k + kk, max(m, mm)
        return c, g, k, m

    def _best(self) -> Tuple[float, float, float]:
        """(offset, sum of squared aligned angles, max aligned angle) of the RMS-optimal offset: the root of the
        slope of the summed squared angle (one pass over the stored errors gives it with its exact smooth
        curvature), sought from the chordal optimum (closed form) within +-SEARCH_HALF_WIDTH of it: Newton's step
        first, then secant steps (the angle's kink at 180 deg makes the smooth curvature too large where errors
        are large), bisection once the root is bracketed, steps of at most 2 deg, until a step is below 1e-9 rad
        (on long series first on every 16th sample); the result is the best of the points visited and no offset
        at all."""
        if self._best_cache is not None:
            return self._best_cache
        cands = [(self._raw_sq, 0.0, self._raw_max)]
        if self.n:
            psi0 = -math.atan2(self._s2a, self._c2a)
            region = (psi0 - SEARCH_HALF_WIDTH, psi0 + SEARCH_HALF_WIDTH)
            psi = psi0
            for stride, tol in ((16, 1e-5), (1, 1e-8)) if self.n > 1 << 16 else ((1, 1e-9),):
                psi = self._root(psi, stride, tol, region, cands if stride == 1 else None)
        c, psi, m = min(cands)
        self._best_cache = (_wrap(psi), c, m)
        return self._best_cache

    def _root(self, psi: float, stride: int, tol: float, region: Tuple[float, float],
              cands: Optional[List[Tuple[float, float, float]]]) -> float:
        max_step = math.radians(2.0)
        lo, hi = region
        have_lo = have_hi = False
        prev: Optional[Tuple[float, float]] = None
        for _ in range(100):
            c, g, k, m = self._derivs(psi, stride)
            if cands is not None:
                cands.append((c, psi, m))
            if g == 0.0:
                return psi
            if g < 0:
                lo, have_lo = psi, True
            else:
                hi, have_hi = psi, True
            if prev is not None and g != prev[1]:
                step = -g * (psi - prev[0]) / (g - prev[1])
            elif k > 0:
                step = -g / k
            else:
                step = -math.copysign(max_step, g)
            nxt = psi + max(-max_step, min(max_step, step))
            if have_lo and have_hi and not lo < nxt < hi:
                nxt = 0.5 * (lo + hi)
            nxt = min(region[1], max(region[0], nxt))
            if abs(nxt - psi) < tol:
                return nxt if cands is None else psi
            prev = (psi, g)
            psi = nxt
        return psi

    def best_offset(self) -> float:
        """The yaw (rad) that, applied to the estimate, minimises the RMS total angle (see _best)."""
        return self._best()[0]

    def _aligned_pass(self, psi: float, scored_only: bool = False) -> Tuple[float, float, int]:
        """(sum of squared aligned angles, max, count) at psi."""
        s, m, n = 0.0, 0.0, 0
        for b in self._blocks():
            if scored_only:
                b = b[:, b[3] > 0]
            if b.shape[1] == 0:
                continue
            a = _aligned_angles(b[0], b[1], b[2], psi)
            s += float(np.sum(a * a))
            m = max(m, float(np.max(a)))
            n += b.shape[1]
        return s, m, n

    def aligned_blocks(self, psi: float) -> Iterator[Tuple[F64, F64]]:
        """(t, aligned angle in rad) per stored block, in the order added."""
        for b in self._blocks():
            yield b[4], _aligned_angles(b[0], b[1], b[2], psi)

    def result(self) -> Dict[str, float]:
        """The metrics in degrees (see the module docstring) over every sample added."""
        if self.n == 0 or self._last is None:
            raise ValueError("no samples to evaluate")
        psi, s, m = self._best()
        n = self.n
        last = np.array([self._last[0]]), np.array([self._last[1]]), np.array([self._last[2]])
        deg = math.degrees
        return {
            "inclination_rms_deg": deg(math.sqrt(self._incl_sq / self.n)),
            "inclination_max_deg": deg(self._incl_max),
            "total_rms_deg": deg(math.sqrt(s / n)),
            "total_max_deg": deg(m),
            "unaligned_rms_deg": deg(math.sqrt(self._raw_sq / self.n)),
            "unaligned_max_deg": deg(self._raw_max),
            "heading_rms_deg": deg(math.sqrt(self._head_sq / self.n)),
            "heading_max_deg": deg(self._head_max),
            "final_deg": deg(float(_aligned_angles(*last, 0.0)[0])),
            "final_aligned_deg": deg(float(_aligned_angles(*last, psi)[0])),
            "heading_offset_deg": deg(psi),
            "samples": float(self.n),
        }

    def broad(self) -> Dict[str, float]:
        """The BROAD dataset's metrics in degrees over the scored samples: inclination_rms_deg, total_rms_deg
        (after removing the circular-mean heading offset), heading_offset_deg (-psi_bar: the yaw applied to the
        estimate), samples (scored); for a 9-axis estimate, unaligned_total_rms_deg (2 acos|e_w|, no alignment)
        and heading_rms_deg (the rotation of e about earth z) over the same samples."""
        if self.n_scored == 0:
            raise ValueError("no scored samples to evaluate")
        psi_bar = math.atan2(self._sin_psi, self._cos_psi)
        s, _, n = self._aligned_pass(-psi_bar, scored_only=True)
        return {
            "inclination_rms_deg": math.degrees(math.sqrt(self._incl_sq_scored / self.n_scored)),
            "total_rms_deg": math.degrees(math.sqrt(s / n)),
            "heading_offset_deg": math.degrees(-psi_bar),
            "unaligned_total_rms_deg": math.degrees(math.sqrt(self._raw_sq_scored / self.n_scored)),
            "heading_rms_deg": math.degrees(math.sqrt(self._head_sq_scored / self.n_scored)),
            "samples": float(self.n_scored),
        }

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def best_heading_offset(est_q: ArrayLike, truth_q: ArrayLike) -> float:
    """The constant yaw (rad, about earth z) that, applied to the estimate, minimises the RMS angle to truth."""
    s = ErrorStats()
    s.add(est_q, truth_q)
    return s.best_offset()


def evaluate(est_q: ArrayLike, truth_q: ArrayLike) -> Dict[str, float]:
    """Error metrics in degrees (see the module docstring); est_q, truth_q: (N,4) w,x,y,z body->earth, N >= 1."""
    e = np.asarray(est_q, dtype=np.float64).reshape(-1, 4)
    t = np.asarray(truth_q, dtype=np.float64).reshape(-1, 4)
    if e.shape != t.shape:
        raise ValueError(f"estimate has {e.shape[0]} samples, truth has {t.shape[0]}")
    if e.shape[0] == 0:
        raise ValueError("no samples to evaluate")
    s = ErrorStats()
    s.add(e, t)
    return s.result()


NINE_AXIS_COMMENT = "heading=magnetometer"


def nine_axis(comments: List[str]) -> bool:
    """True for an estimate whose comment lines say its heading comes from a magnetometer (NINE_AXIS_COMMENT,
    written by `imuq replay` with a magnetometer): it is scored without heading alignment."""
    return any(NINE_AXIS_COMMENT in c.split() for c in comments)


def error_summary(m: Dict[str, float], nine: bool = False) -> str:
    """One line naming each figure of evaluate()'s result: what `imuq plot` titles its error panel with and what
    make demo prints (the same numbers from the same code). nine: a 9-axis estimate (no heading alignment)."""
    if nine:
        return (f"9-axis: total RMS {m['unaligned_rms_deg']:.3f} deg (no heading alignment), heading RMS "
                f"{m['heading_rms_deg']:.3f} deg, inclination RMS {m['inclination_rms_deg']:.3f} deg")
    return (f"inclination RMS {m['inclination_rms_deg']:.3f} deg, heading-aligned total RMS "
            f"{m['total_rms_deg']:.3f} deg (offset {m['heading_offset_deg']:.1f} deg), unaligned total RMS "
            f"{m['unaligned_rms_deg']:.3f} deg")


# ---- the BROAD dataset's scoring (bench/data/broad) -------------------------------------------------------------
@dataclass
class Truth:
    """A truth file: t (N,) s, q (N, 4) w,x,y,z body->earth (NaN where the reference lost the body), scored (N,)
    bool: the samples the dataset scores (movement = 1 and a finite quaternion; without a movement column, every
    finite row)."""
    t: F64
    q: F64
    scored: NDArray[np.bool_]
    has_movement: bool

    def __len__(self) -> int:
        return int(self.t.shape[0])


def scored_mask(q: ArrayLike, movement: Optional[ArrayLike] = None) -> NDArray[np.bool_]:
    """movement = 1 (when given) and a finite, non-zero quaternion."""
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    ok = np.all(np.isfinite(q), axis=1) & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0)
    if movement is not None:
        ok &= np.asarray(movement, dtype=np.float64).reshape(-1) == 1
    return ok


def read_truth(path: Union[str, Path]) -> Truth:
    """A truth CSV (t,qw,qx,qy,qz[,movement]; plain or .csv.gz) with its scored mask (scored_mask)."""
    cols, _ = csvio.read_columns(path, csvio.QUAT_COLUMNS, exact=False, optional=("movement",))
    q = np.column_stack([cols[c] for c in csvio.QUAT_COLUMNS[1:]]).reshape(-1, 4)
    mv = cols.get("movement")
    return Truth(t=cols["t"], q=q, scored=scored_mask(q, mv), has_movement=mv is not None)


def broad_score(est_q: ArrayLike, truth_q: ArrayLike, scored: Optional[ArrayLike] = None) -> Dict[str, float]:
    """The BROAD dataset's metrics (its README's definitions) of an estimate (N, 4) against truth (N, 4), sample
    for sample, over the samples where scored is True (default: every sample with a finite truth): a dict of
    inclination_rms_deg, total_rms_deg (after removing the circular-mean heading offset psi_bar),
    heading_offset_deg (-psi_bar, the yaw applied to the estimate) and samples (the count scored). Rows of the
    truth that are not scored may be NaN; scored rows of the estimate must be finite."""
    e = np.asarray(est_q, dtype=np.float64).reshape(-1, 4)
    t = np.asarray(truth_q, dtype=np.float64).reshape(-1, 4)
    if e.shape != t.shape:
        raise ValueError(f"estimate has {e.shape[0]} samples, truth has {t.shape[0]}")
    m = scored_mask(t) if scored is None else (np.asarray(scored, bool).reshape(-1) & scored_mask(t))
    if len(m) != len(t):
        raise ValueError(f"scored has {len(m)} entries for {len(t)} samples")
    if not m.any():
        raise ValueError("no scored samples to evaluate")
    s = ErrorStats()
    s.add(e[m], t[m])
    return s.broad()


# ---- files -----------------------------------------------------------------------------------------------------
@dataclass
class FileEval:
    """evaluate_files(): the metrics of the matched samples and the dataset's (when the truth has a movement
    column), with the counts of what was matched."""
    metrics: Dict[str, float]
    broad: Optional[Dict[str, float]]
    matched: int          # estimate rows with a truth row at the same time (after --skip)
    unmatched: int        # estimate rows without one
    truth_not_finite: int  # matched rows whose truth is NaN (not scored)


def evaluate_files(est_path: Union[str, Path], truth_path: Union[str, Path], skip_s: float = 0.0,
                   progress: Optional[Callable[[int, int], None]] = None) -> FileEval:
    """Both files read block by block and matched by timestamp (to the microsecond; both times must increase);
    memory does not grow with the files. CsvFormatError / ValueError with the file and line of a bad row."""
    est = csvio.TableReader(est_path, csvio.QUAT_COLUMNS, exact=False, progress=progress)
    tru = csvio.TableReader(truth_path, csvio.QUAT_COLUMNS, exact=False, optional=("movement",))
    truth_rows = tru.rows_only()
    est_rows = est.rows_only()
    try:
        return _join(est_path, truth_path, est_rows, truth_rows, skip_s)
    finally:
        est_rows.close()
        truth_rows.close()


def _join(est_path: Union[str, Path], truth_path: Union[str, Path], est_rows: Iterator[csvio.Rows],
          truth_rows: Iterator[csvio.Rows], skip_s: float) -> FileEval:
    tt = np.zeros(0, np.int64)
    tq = np.zeros((0, 4))
    tm: Optional[np.ndarray] = None
    truth_done = False
    skip_us = int(round(skip_s * 1e6))
    stats = ErrorStats()
    matched = unmatched = not_finite = 0
    has_movement = False
    for rows in est_rows:
        c = rows.cols
        et = np.rint(c["t"] * 1e6).astype(np.int64)
        eq = np.column_stack([c["qw"], c["qx"], c["qy"], c["qz"]])
        while not truth_done and (len(tt) == 0 or tt[-1] < et[-1]):
            try:
                r = next(truth_rows)
            except StopIteration:
                truth_done = True
                break
            has_movement = "movement" in r.cols
            tt = np.concatenate([tt, np.rint(r.cols["t"] * 1e6).astype(np.int64)])
            tq = np.concatenate([tq, np.column_stack([r.cols[k] for k in csvio.QUAT_COLUMNS[1:]])])
            if has_movement:
                tm = r.cols["movement"] if tm is None else np.concatenate([tm, r.cols["movement"]])
        idx = np.searchsorted(tt, et)
        hit = idx < len(tt)
        hit[hit] = tt[idx[hit]] == et[hit]
        keep = hit & (et >= skip_us)
        unmatched += int(np.count_nonzero((~hit) & (et >= skip_us)))
        if keep.any():
            ti = idx[keep]
            q_t = tq[ti]
            fin = scored_mask(q_t)
            not_finite += int(np.count_nonzero(~fin))
            q_e = eq[keep][fin]
            bad = ~(np.all(np.isfinite(q_e), axis=1) & (np.linalg.norm(np.nan_to_num(q_e), axis=1) > 0))
            if bad.any():
                line = rows.lineno + int(np.flatnonzero(keep)[np.flatnonzero(fin)[np.argmax(bad)]])
                raise ValueError(f"{est_path}:{line}: the estimate is not a finite, non-zero quaternion")
            sc = (tm[ti][fin] == 1) if (has_movement and tm is not None) else None
            stats.add(q_e, q_t[fin], sc)
            matched += int(np.count_nonzero(keep))
        # truth rows at or before this block's last time cannot match a later estimate row
        cut = int(np.searchsorted(tt, et[-1], side="right"))
        tt, tq = tt[cut:], tq[cut:]
        if tm is not None:
            tm = tm[cut:]
    for _ in truth_rows:  # the rest of the truth file is read too: its errors are errors
        pass
    try:
        if stats.n == 0:
            raise ValueError(f"no common timestamps between {est_path} and {truth_path}"
                             + (f" after {skip_s:g} s" if skip_s else "")
                             + (" with a finite truth" if matched else ""))
        metrics = stats.result()
        broad = stats.broad() if has_movement and stats.n_scored else None
        if has_movement and not stats.n_scored:
            raise ValueError(f"{truth_path}: no matched sample has movement = 1")
    finally:
        stats.close()
    return FileEval(metrics, broad, matched, unmatched, not_finite)
