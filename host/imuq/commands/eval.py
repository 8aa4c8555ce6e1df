"""`imuq eval`: orientation error of an estimate CSV against a truth CSV, in degrees."""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ..errors import CliError
from ._common import number


def register(sub: Any) -> None:
    p = sub.add_parser("eval", help="error of an orientation estimate against truth (degrees)",
                       description="Both files are t,qw,qx,qy,qz CSV (plain or .csv.gz; other columns are "
                                   "ignored); samples are matched by timestamp (to the microsecond), files read "
                                   "in blocks. Inclination = tilt error; heading-aligned total = angle error "
                                   "after removing the constant heading offset that minimises its RMS; final = "
                                   "last sample, unaligned. Truth rows that are nan are not scored. A truth file "
                                   "with a movement column (the BROAD dataset's, bench/data/broad) also gives "
                                   "the dataset's metrics: RMS over the samples with movement = 1 and a finite "
                                   "truth, the total after removing the circular-mean heading offset. A PX4 ULog "
                                   "(.ulg) as the truth compares with the autopilot's own estimate, its "
                                   "vehicle_attitude (interpolated at the estimate's times; not across a gap of "
                                   "the log), and adds the heading difference after removing its circular mean. A 9-axis estimate "
                                   "(its comments say heading=magnetometer, as imuq replay writes them with a "
                                   "magnetometer; or --nine-axis) is scored with no heading alignment: total = "
                                   "2 acos|e_w| of e = q_est q_true^-1, heading (the rotation of e about earth z) "
                                   "and inclination beside it.")
    p.add_argument("estimate", type=Path, help="estimated orientation CSV (t,qw,qx,qy,qz)")
    p.add_argument("truth", type=Path, help="truth CSV (t,qw,qx,qy,qz[,movement]) or a PX4 ULog (.ulg)")
    p.add_argument("--skip", type=number("--skip", lo=0.0), default=0.0, metavar="S",
                   help="ignore samples before this time in seconds (e.g. filter convergence)")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--nine-axis", action="store_true",
                   help="score as a 9-axis estimate (no heading alignment) whatever its comments say")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import convention, csvio, progress
    from ..eval import evaluate_files
    for path in (args.estimate, args.truth):
        if path.is_dir():
            raise CliError(f"{path} is a directory, not a CSV file")
    from .. import ulog
    if ulog.is_ulog(args.truth):
        return _run_ulog(args)
    from ..eval import nine_axis
    try:
        ce = csvio.leading_comments(args.estimate)
        args.nine = args.nine_axis or nine_axis(ce)
        fe, ft = convention.frame_of(ce), convention.frame_of(csvio.leading_comments(args.truth))
        if fe != ft:
            raise CliError(f"{args.estimate} is in frame {fe} and {args.truth} in frame {ft}: "
                           f"write both with the same --frame")
        with progress.bar(f"eval {args.estimate.name}") as update:
            r = evaluate_files(args.estimate, args.truth, args.skip, progress=update)
    except (csvio.CsvFormatError, ValueError) as exc:
        raise CliError(str(exc)) from None
    return _report(args, r)


def _run_ulog(args: argparse.Namespace) -> int:
    """The estimate against a ULog's vehicle_attitude: its reference written on the estimate's times into a
    temporary CSV, then the usual evaluation, and the heading difference."""
    import tempfile

    from .. import csvio, progress, ulog
    from ..eval import evaluate_files
    from ..eval import nine_axis
    try:
        args.nine = args.nine_axis or nine_axis(csvio.leading_comments(args.estimate))
    except (csvio.CsvFormatError, ValueError) as exc:
        raise CliError(str(exc)) from None
    with tempfile.TemporaryDirectory(prefix="imuq-eval-") as tmp:
        ref_csv = Path(tmp) / "reference.csv"
        try:
            with progress.bar(f"eval {args.estimate.name}") as update:
                ref = ulog.write_reference_on(args.estimate, args.truth, ref_csv, args.skip, progress=update)
                r = evaluate_files(args.estimate, ref_csv, args.skip)
        except (ulog.UlogError, csvio.CsvFormatError, ValueError) as exc:
            raise CliError(str(exc)) from None
    heading = {"heading_diff_rms_deg": ref.heading_rms_deg, "heading_diff_max_deg": ref.heading_max_deg,
               "heading_diff_offset_deg": ref.heading_offset_deg}
    if not args.json:
        print(f"reference          {args.truth.name}: vehicle_attitude ({ref.time_field}), the autopilot's estimate: "
              f"differences are agreement, not error")
    _report(args, r, heading)
    return 0


def _report(args: argparse.Namespace, r: Any, heading: Any = None) -> int:
    m, b = r.metrics, r.broad
    if args.json:
        out = dict(m)
        out["unmatched_estimate_samples"] = float(r.unmatched)
        out["truth_not_finite_samples"] = float(r.truth_not_finite)
        out["nine_axis"] = 1.0 if args.nine else 0.0
        if b is not None:
            out.update({f"broad_{k}": v for k, v in b.items()})
        if heading is not None:
            out.update(heading)
        print(json.dumps(out, sort_keys=True))
        return 0
    extra = []
    if r.unmatched:
        extra.append(f"{r.unmatched} estimate rows without truth")
    if r.truth_not_finite:
        extra.append(f"{r.truth_not_finite} with a nan truth, not scored" if heading is None else
                     f"{r.truth_not_finite} outside the reference's samples or in a gap of it, not scored")
    print(f"samples            {int(m['samples'])}" + (f" ({'; '.join(extra)})" if extra else ""))
    if args.nine:
        print("9-axis estimate    scored with no heading alignment (e = q_est q_true^-1)")
        print(f"total RMS          {m['unaligned_rms_deg']:.4f} deg  (2 acos|e_w|)")
        print(f"total max          {m['unaligned_max_deg']:.4f} deg")
        print(f"heading RMS        {m['heading_rms_deg']:.4f} deg  (rotation of e about earth z)")
        print(f"heading max        {m['heading_max_deg']:.4f} deg")
        print(f"inclination RMS    {m['inclination_rms_deg']:.4f} deg")
        print(f"inclination max    {m['inclination_max_deg']:.4f} deg")
        print(f"final              {m['final_deg']:.4f} deg")
        if b is not None:
            print(f"dataset metrics    over {int(b['samples'])} scored samples (movement = 1, finite truth):")
            print(f"  total RMS        {b['unaligned_total_rms_deg']:.4f} deg  (no heading alignment)")
            print(f"  heading RMS      {b['heading_rms_deg']:.4f} deg")
            print(f"  inclination RMS  {b['inclination_rms_deg']:.4f} deg")
        return 0
    print(f"inclination RMS    {m['inclination_rms_deg']:.4f} deg")
    print(f"inclination max    {m['inclination_max_deg']:.4f} deg")
    print(f"total RMS          {m['total_rms_deg']:.4f} deg  (heading-aligned: RMS-optimal offset "
          f"{m['heading_offset_deg']:.3f} deg)")
    print(f"total max          {m['total_max_deg']:.4f} deg  (heading-aligned)")
    print(f"unaligned RMS      {m['unaligned_rms_deg']:.4f} deg  (total, no heading alignment)")
    print(f"final              {m['final_deg']:.4f} deg  (unaligned; {m['final_aligned_deg']:.4f} deg "
          f"heading-aligned)")
    if heading is not None:
        print(f"heading diff RMS   {heading['heading_diff_rms_deg']:.4f} deg  (estimate - reference about the "
              f"vertical, circular mean {heading['heading_diff_offset_deg']:.3f} deg removed)")
        print(f"heading diff max   {heading['heading_diff_max_deg']:.4f} deg")
    if b is not None:
        print(f"dataset metrics    over {int(b['samples'])} scored samples (movement = 1, finite truth):")
        print(f"  inclination RMS  {b['inclination_rms_deg']:.4f} deg")
        print(f"  total RMS        {b['total_rms_deg']:.4f} deg  (mean heading removed: offset "
              f"{b['heading_offset_deg']:.3f} deg)")
    return 0
