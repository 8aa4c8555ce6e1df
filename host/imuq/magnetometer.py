"""Magnetometer input of the host tools: `mx,my,mz` (uT, body axes) columns in the IMU CSV, or a separate file
`t,mx,my,mz` at its own rate, matched to the IMU timeline causally.

Matching (MagMatcher): a magnetometer sample is used at the first IMU sample at or after its time (never earlier:
the filter cannot see a sample before it exists). When two or more arrive before the same IMU sample, the latest
is used and the others are counted as superseded; samples after the last IMU sample are counted as after_end.
Unusable values (non-finite: nan, inf, or an empty field; all three components zero) are not fatal: each is
counted and the IMU sample goes on without a magnetometer. MagCounts holds every count, and describe() says it
in one line.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, List, Optional, Tuple, Union

import numpy as np
from numpy.typing import NDArray

from . import csvio

MAG_COLUMNS = ("mx", "my", "mz")
MAG_FILE_COLUMNS = ("t",) + MAG_COLUMNS
F64 = NDArray[np.float64]
PathLike = Union[str, Path]


@dataclass
class MagCounts:
    """What became of the magnetometer samples (each sample lands in exactly one count)."""
    used: int = 0          # given to the filter with an IMU sample
    unusable: int = 0      # non-finite (nan, inf, empty field) or all zero: skipped
    superseded: int = 0    # a later magnetometer sample arrived before the same IMU sample
    after_end: int = 0     # after the last IMU sample

    @property
    def total(self) -> int:
        return self.used + self.unusable + self.superseded + self.after_end

    def describe(self) -> str:
        """One line: e.g. '980 magnetometer samples used, 3 unusable (nan, inf, empty or zero)'."""
        parts = [f"{self.used} magnetometer samples used"]
        if self.unusable:
            parts.append(f"{self.unusable} unusable (nan, inf, empty or zero), skipped")
        if self.superseded:
            parts.append(f"{self.superseded} superseded by a later one before the same IMU sample")
        if self.after_end:
            parts.append(f"{self.after_end} after the last IMU sample")
        return ", ".join(parts)


def usable(mag: F64) -> NDArray[np.bool_]:
    """(n,) True where a magnetometer sample (n, 3) is finite and not all zero."""
    m = np.asarray(mag, np.float64).reshape(-1, 3)
    return np.all(np.isfinite(m), axis=1) & np.any(m != 0.0, axis=1)


def header_has_mag(header: Optional[str]) -> bool:
    """True when a CSV header line names all of mx, my, mz."""
    if header is None:
        return False
    names = [c.strip() for c in header.split(",")]
    return all(c in names for c in MAG_COLUMNS)


def in_row(mag: F64, counts: MagCounts) -> Tuple[F64, NDArray[np.bool_]]:
    """Magnetometer columns on the IMU rows (same times): (mag (n,3), ok (n,)); unusable rows counted. A row
    without a magnetometer value (an empty field: a slower magnetometer) counts as unusable too."""
    m = np.asarray(mag, np.float64).reshape(-1, 3)
    ok = usable(m)
    counts.used += int(np.count_nonzero(ok))
    counts.unusable += int(np.count_nonzero(~ok))
    return np.where(ok[:, None], m, 0.0), ok


class MagMatcher:
    """A separate magnetometer file matched to the IMU timeline block by block (the module docstring's rule).
    match(t_us) for each block of IMU times in order (strictly increasing across blocks), then finish()."""

    def __init__(self, blocks: Iterator[Tuple[NDArray[np.int64], F64]], counts: Optional[MagCounts] = None) -> None:
        self._blocks = blocks
        self.counts = counts if counts is not None else MagCounts()
        self._t = np.zeros(0, np.int64)
        self._m = np.zeros((0, 3))
        self._done = False

    def _pull(self, until_us: int) -> None:
        """Read magnetometer blocks until one is later than until_us (or the file ends)."""
        while not self._done and (len(self._t) == 0 or self._t[-1] <= until_us):
            try:
                t, m = next(self._blocks)
            except StopIteration:
                self._done = True
                break
            ok = usable(m)
            self.counts.unusable += int(np.count_nonzero(~ok))
            self._t = np.concatenate([self._t, np.asarray(t, np.int64)[ok]])
            self._m = np.concatenate([self._m, np.asarray(m, np.float64).reshape(-1, 3)[ok]])

    def match(self, t_us: NDArray[np.int64]) -> Tuple[F64, NDArray[np.bool_]]:
        """(mag (n,3) uT, ok (n,)) for the IMU samples at t_us (n,): ok where a magnetometer sample is used."""
        t_us = np.asarray(t_us, np.int64)
        n = len(t_us)
        out = np.zeros((n, 3))
        ok = np.zeros(n, bool)
        if n == 0:
            return out, ok
        last = int(t_us[-1])
        self._pull(last)
        k = int(np.searchsorted(self._t, last, side="right"))  # pending samples at or before the block's end
        if k:
            idx = np.searchsorted(t_us, self._t[:k], side="left")  # first IMU sample at or after each
            # the latest sample per IMU index wins: the last occurrence of each index in idx (idx is sorted)
            last_of = np.flatnonzero(np.append(idx[1:] != idx[:-1], True))
            out[idx[last_of]] = self._m[:k][last_of]
            ok[idx[last_of]] = True
            self.counts.used += len(last_of)
            self.counts.superseded += k - len(last_of)
            self._t, self._m = self._t[k:], self._m[k:]
        return out, ok

    def finish(self) -> MagCounts:
        """Read the rest of the file (its errors are errors) and count what came after the last IMU sample."""
        while not self._done:
            self._pull(np.iinfo(np.int64).max - 1)
        self.counts.after_end += len(self._t)
        self._t, self._m = self._t[:0], self._m[:0]
        return self.counts


def file_blocks(path: PathLike, progress: Optional[Callable[[int, int], None]] = None
                ) -> Iterator[Tuple[NDArray[np.int64], F64]]:
    """(t_us, mag (n,3) uT) per block of a `t,mx,my,mz` file (plain or .csv.gz; other columns ignored; empty
    fields read as nan and are counted as unusable by the matcher). CsvFormatError names a bad line."""
    reader = csvio.TableReader(path, MAG_FILE_COLUMNS, exact=False, empty_nan=MAG_COLUMNS, progress=progress)
    for rows in reader.rows_only():
        c = rows.cols
        yield np.rint(c["t"] * 1e6).astype(np.int64), np.column_stack([c[k] for k in MAG_COLUMNS]).reshape(-1, 3)


def read_mag_file(path: PathLike) -> Tuple[NDArray[np.int64], F64]:
    """A whole `t,mx,my,mz` file in memory: (t_us (n,), mag (n,3) uT, nan where a field was empty)."""
    ts: List[NDArray[np.int64]] = []
    ms: List[F64] = []
    for t, m in file_blocks(path):
        ts.append(t)
        ms.append(m)
    if not ts:
        return np.zeros(0, np.int64), np.zeros((0, 3))
    return np.concatenate(ts), np.concatenate(ms)


