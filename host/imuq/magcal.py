"""Hard- and soft-iron calibration of a magnetometer: an ellipsoid fitted to a recording (`imuq magcal LOG`).

Model (the library's, lib/include/imuq/magcal.h): m = M (m_raw - offset), offset the hard iron (uT), M a
symmetric 3x3 matrix (soft iron); a calibrated recording lies on a sphere whose radius is the field strength.

Fit (numpy and scipy, no hand-written solver):
1. algebraic: the quadric a x^2 + b y^2 + c z^2 + 2 d xy + 2 e xz + 2 f yz + 2 g x + 2 h y + 2 i z = 1 by linear
   least squares (numpy.linalg.lstsq) on samples centred and scaled for conditioning; it must be an ellipsoid
   (its 3x3 part positive definite, full rank), else the recording does not determine one;
2. geometric: scipy.optimize.least_squares (soft-L1 loss: a few wild samples do not pull the fit) over offset
   and the 6 entries of a symmetric S, residual |S (m_raw - offset)| - 1, from the algebraic solution;
   M = r S with r = det(S)^(-1/3): the sphere's radius is the geometric mean of the ellipsoid's semi-axes, so the
   calibrated field keeps the recording's scale in uT. Then up to OUTLIER_ROUNDS refits without the samples whose
   residual is beyond OUTLIER_SIGMAS robust sigmas (1.4826 MAD): a disturbance during the recording (a magnet or
   steel nearby) is left out and counted.
The residual reported is the RMS of |m_cal| - r (uT). Coverage: the fraction of COVERAGE_BINS equal-area cells on
the sphere (the Voronoi cells of a Fibonacci lattice) that the calibrated directions hit; a recording below the
minimum coverage (default MIN_COVERAGE) is refused: it has not turned the sensor through enough of the sphere for
the fit to be trusted.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
COVERAGE_BINS = 100
MIN_COVERAGE = 0.4      # of the COVERAGE_BINS cells (a turn about one axis covers about 0.15)
MIN_SAMPLES = 30
OUTLIER_ROUNDS = 3      # refits without the samples beyond OUTLIER_SIGMAS robust sigmas of the residual
OUTLIER_SIGMAS = 4.0
Q16_ONE = 65536


class MagcalError(ValueError):
    """A recording that cannot be calibrated (one line: why)."""


@dataclass
class MagCalibration:
    """offset (3,) uT, matrix (3, 3) (m = matrix (m_raw - offset)), field_ut (the sphere's radius), residual_rms_ut,
    coverage (0..1 of COVERAGE_BINS), samples used."""
    offset: F64
    matrix: F64
    field_ut: float
    residual_rms_ut: float
    coverage: float
    samples: int
    outliers: int = 0   # samples left out as off the ellipsoid (a disturbance during the recording)

    def apply(self, m_raw: F64) -> F64:
        """Calibrated samples (n, 3) uT."""
        return (np.asarray(m_raw, np.float64).reshape(-1, 3) - self.offset) @ self.matrix.T

    def q16(self) -> Dict[str, List[int]]:
        """The integer path's parameters (imuq_magcal_q16_t: offset uT and matrix, row-major, Q16.16, rounded to
        nearest, ties away from zero): what the firmware's calibration command carries."""
        def r(v: F64) -> List[int]:
            x = np.asarray(v, np.float64).reshape(-1) * Q16_ONE
            return [int(math.copysign(math.floor(abs(e) + 0.5), e)) for e in x]
        return {"offset": r(self.offset), "matrix": r(self.matrix)}

    def to_json(self, source: str = "", unusable: int = 0) -> str:
        d: Dict[str, Any] = {
            "format": "imuq magcal 1",
            "model": "m = matrix (m_raw - offset), uT, body axes",
            "offset_ut": [float(v) for v in self.offset],
            "matrix": [[float(v) for v in row] for row in self.matrix],
            "field_ut": self.field_ut,
            "residual_rms_ut": self.residual_rms_ut,
            "coverage": self.coverage,
            "samples": self.samples,
            "outlier_samples": self.outliers,
            "unusable_samples": unusable,
            "q16": self.q16(),
        }
        if source:
            d["source"] = source
        return json.dumps(d, indent=2) + "\n"


def fibonacci_sphere(n: int = COVERAGE_BINS) -> F64:
    """n nearly uniform unit vectors (the Fibonacci lattice): centres of nearly equal-area cells."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = math.pi * (3.0 - math.sqrt(5.0)) * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def coverage(directions: F64, bins: int = COVERAGE_BINS) -> float:
    """Fraction of the `bins` equal-area cells (nearest lattice point) hit by the directions (n, 3)."""
    d = np.asarray(directions, np.float64).reshape(-1, 3)
    n = np.linalg.norm(d, axis=1)
    d = d[n > 0] / n[n > 0, None]
    if len(d) == 0:
        return 0.0
    c = fibonacci_sphere(bins)
    hit = np.zeros(bins, bool)
    for i in range(0, len(d), 65536):
        hit[np.argmax(d[i:i + 65536] @ c.T, axis=1)] = True
    return float(np.count_nonzero(hit)) / bins


def _sym(p: F64) -> F64:
    return np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])


def _algebraic(m: F64) -> Optional[tuple]:
    """(offset, S) with |S (m - offset)| = 1 on the fitted ellipsoid, or None if the quadric is no ellipsoid."""
    c0 = np.mean(m, axis=0)
    s0 = float(np.sqrt(np.mean(np.sum((m - c0) ** 2, axis=1))))
    if not s0 > 0:
        return None
    x, y, z = ((m - c0) / s0).T
    design = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z])
    sol, _, rank, sv = np.linalg.lstsq(design, np.ones(len(m)), rcond=None)
    if rank < 9 or sv[-1] < 1e-9 * sv[0]:
        return None
    a = _sym(sol[[0, 1, 2, 3, 4, 5]])
    v = sol[6:9]
    try:
        centre = -np.linalg.solve(a, v)
    except np.linalg.LinAlgError:
        return None
    k = 1.0 + float(centre @ a @ centre)   # (u - c)^T A (u - c) = k on the quadric
    if not (k > 0 and np.all(np.linalg.eigvalsh(a) > 0)):
        return None
    w, vec = np.linalg.eigh(a / k)
    s = (vec * np.sqrt(w)) @ vec.T / s0    # symmetric square root, back in uT
    return c0 + s0 * centre, s


def fit(m_raw: F64, min_coverage: float = MIN_COVERAGE) -> MagCalibration:
    """The calibration of a recording (n, 3) uT of finite samples (module docstring). MagcalError (one line) for
    too few samples, a recording that does not determine an ellipsoid, or one below min_coverage."""
    from scipy.optimize import least_squares
    m = np.asarray(m_raw, np.float64).reshape(-1, 3)
    if len(m) < MIN_SAMPLES:
        raise MagcalError(f"{len(m)} usable magnetometer samples: at least {MIN_SAMPLES} are needed")
    alg = _algebraic(m)
    if alg is None:
        cov = coverage(m - np.mean(m, axis=0))
        raise MagcalError(f"the recording does not determine an ellipsoid: it covers {100 * cov:.0f}% of the "
                          f"sphere's directions (at least {100 * min_coverage:.0f}% needed); turn the sensor "
                          f"through all orientations")
    off0, s_alg = alg
    p0 = np.concatenate([off0, s_alg[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]])
    scale = 1.0 / float(np.mean(np.linalg.norm((m - off0) @ s_alg.T, axis=1)))

    def resid(p: F64) -> F64:
        return np.linalg.norm((m - p[:3]) @ _sym(p[3:]).T, axis=1) - 1.0

    f_scale = 0.05  # residuals beyond 5% of the radius count less (soft L1)
    x = p0 * np.concatenate([np.ones(3), np.full(6, scale)])
    keep = np.ones(len(m), bool)
    for _ in range(OUTLIER_ROUNDS + 1):
        mk = m[keep]
        r = least_squares(lambda p: np.linalg.norm((mk - p[:3]) @ _sym(p[3:]).T, axis=1) - 1.0, x,
                          loss="soft_l1", f_scale=f_scale, method="trf", x_scale="jac", max_nfev=200)
        x = r.x
        res_all = resid(x)
        mad = 1.4826 * float(np.median(np.abs(res_all[keep] - np.median(res_all[keep]))))
        new = np.abs(res_all) <= max(OUTLIER_SIGMAS * mad, 0.005)  # a disturbance: far off the ellipsoid
        if np.array_equal(new, keep) or np.count_nonzero(new) < MIN_SAMPLES:
            break
        keep = new
    off, s = x[:3], _sym(x[3:])
    ev = np.linalg.eigvalsh(s)
    if not np.all(ev > 0):
        raise MagcalError("the fit did not converge to an ellipsoid: turn the sensor through all orientations")
    radius = float(np.prod(ev)) ** (-1.0 / 3.0)
    matrix = radius * s
    cal = (m - off) @ matrix.T
    res = float(np.sqrt(np.mean((np.linalg.norm(cal[keep], axis=1) - radius) ** 2)))
    cov = coverage(cal[keep])
    out = MagCalibration(off, matrix, radius, res, cov, int(np.count_nonzero(keep)),
                         outliers=int(np.count_nonzero(~keep)))
    if cov < min_coverage:
        raise MagcalError(f"the recording covers {100 * cov:.0f}% of the sphere's directions (at least "
                          f"{100 * min_coverage:.0f}% needed): turn the sensor through more orientations")
    return out


def load(path: "os.PathLike[str] | str") -> MagCalibration:
    """A calibration JSON written by `imuq magcal` (offset_ut, matrix); MagcalError (one line) if it is not one."""
    import os
    name = os.fspath(path)
    try:
        with open(name, encoding="utf-8") as f:
            d = json.load(f)
    except OSError as exc:
        raise MagcalError(f"{name}: cannot read: {exc.strerror or exc}") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise MagcalError(f"{name}: not a JSON file: {exc}") from None
    try:
        off = np.asarray(d["offset_ut"], np.float64)
        mat = np.asarray(d["matrix"], np.float64)
    except (KeyError, TypeError, ValueError):
        raise MagcalError(f"{name}: not an imuq magcal file (it needs offset_ut [3] and matrix [3][3])") from None
    if off.shape != (3,) or mat.shape != (3, 3) or not (np.all(np.isfinite(off)) and np.all(np.isfinite(mat))):
        raise MagcalError(f"{name}: offset_ut must be 3 finite numbers and matrix 3x3 finite numbers")
    if abs(float(np.linalg.det(mat))) < 1e-9:
        raise MagcalError(f"{name}: the matrix is singular: no calibration")
    return MagCalibration(off, mat, float(d.get("field_ut", 0.0)), float(d.get("residual_rms_ut", 0.0)),
                          float(d.get("coverage", 0.0)), int(d.get("samples", 0)))
