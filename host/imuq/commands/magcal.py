"""`imuq magcal`: hard- and soft-iron calibration of a magnetometer from a recording (an ellipsoid fit)."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CliError, OutputError
from ._common import add_force, check_outputs, number, write_error


def register(sub: Any) -> None:
    from ..magcal import COVERAGE_BINS, MIN_COVERAGE
    p = sub.add_parser("magcal", help="magnetometer hard/soft-iron calibration from a recording (ellipsoid fit)",
                       description="Read the magnetometer of a CSV (an IMU CSV with mx,my,mz columns, or a "
                                   "t,mx,my,mz file; uT, body axes; plain or .csv.gz), fit an ellipsoid (numpy "
                                   "least squares, then scipy's least_squares on the geometric residual), print "
                                   "the fit's residual (uT RMS) and how much of the sphere the calibrated "
                                   f"directions cover ({COVERAGE_BINS} equal-area cells), and write the "
                                   "parameters as JSON: offset_ut and matrix (m = matrix (m_raw - offset), the "
                                   "library's imuq_magcal_apply_*), and q16: the same in Q16.16 integers as the "
                                   "firmware's calibration command takes them. A recording that covers too "
                                   "little of the sphere (turned about one axis only, say) is refused. Unusable "
                                   "samples (nan, empty, all zero) are counted and skipped.")
    p.add_argument("log", type=Path, help="CSV with t,mx,my,mz columns (other columns are ignored)")
    p.add_argument("-o", "--output", required=True, type=Path, help="calibration JSON to write")
    p.add_argument("--min-coverage", type=number("--min-coverage", lo=0.0, hi=100.0), default=100 * MIN_COVERAGE,
                   metavar="PCT", help=f"refuse a recording whose calibrated directions cover less than this "
                                       f"percentage of the sphere (default {100 * MIN_COVERAGE:g})")
    add_force(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import csvio, magcal, magnetometer as magin
    check_outputs([args.output], [args.log], args.force)
    if args.log.is_dir():
        raise CliError(f"{args.log} is a directory, not a CSV file")
    try:
        _, m = magin.read_mag_file(args.log)
    except (csvio.CsvFormatError, ValueError) as exc:
        raise CliError(str(exc)) from None
    ok = magin.usable(m)
    unusable = int(np.count_nonzero(~ok))
    m = m[ok]
    try:
        cal = magcal.fit(m, args.min_coverage / 100.0)
    except magcal.MagcalError as exc:
        raise CliError(f"{args.log}: {exc}") from None
    try:
        with csvio.OutputFile(args.output) as out:
            out.write(cal.to_json(source=args.log.name, unusable=unusable))
    except OutputError as exc:
        raise write_error(exc) from None
    norms = np.linalg.norm(m, axis=1)
    print(f"samples            {cal.samples}" + (f" ({unusable} unusable: nan, empty or zero, skipped)"
                                                 if unusable else ""))
    if cal.outliers:
        print(f"outliers           {cal.outliers} samples off the ellipsoid (a disturbance?), left out of the fit")
    print(f"field              {cal.field_ut:.3f} uT (the calibrated sphere's radius)")
    print(f"residual RMS       {cal.residual_rms_ut:.3f} uT (|m_cal| - field; uncalibrated |m| spread "
          f"{float(np.std(norms)):.3f} uT)")
    print(f"coverage           {100 * cal.coverage:.0f}% of the sphere's directions "
          f"(at least {args.min_coverage:g}% needed)")
    print("offset             " + " ".join(f"{v:.4f}" for v in cal.offset) + " uT")
    for k, row in enumerate(cal.matrix):
        print(("matrix             " if k == 0 else " " * 19) + " ".join(f"{v:.6f}" for v in row))
    print(f"imuq magcal: -> {args.output}")
    return 0
