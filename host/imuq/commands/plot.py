"""imuq plot flight.csv -o flight.png: roll/pitch/yaw, quaternion, rate/drops; --truth overlays the error."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import CliError, OutputError
from ._common import add_force, check_outputs, integer, write_error


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot a flight log to an image (roll/pitch/yaw, quaternion, rate/drops)",
                       description="Plot a t,qw,qx,qy,qz[,flags,seq] CSV (a flight log or a replay output; plain "
                                   "or .csv.gz) headless to an image (the format from the name: .png, .svg, .pdf, "
                                   "...); --truth t,qw,qx,qy,qz adds the orientation error: inclination, "
                                   "heading-aligned total and unaligned total. Files are read in blocks; the "
                                   "statistics use every sample, the curves are decimated for drawing (the "
                                   "minimum and maximum of each bucket of samples). --mag adds a magnetometer "
                                   "panel: the field's strength and its dip below the estimated horizontal (a "
                                   "disturbance changes both); a 9-axis estimate (heading=magnetometer in its "
                                   "comments) has its error titled without heading alignment.")
    p.add_argument("csv", type=Path, help="orientation CSV (t,qw,qx,qy,qz, optional flags,seq)")
    p.add_argument("-o", "--output", type=Path, required=True, help="image to write (.png, .svg, .pdf, ...)")
    p.add_argument("--truth", type=Path, default=None,
                   help="truth CSV t,qw,qx,qy,qz to compare with, or a PX4 ULog (.ulg): its vehicle_attitude, the "
                        "autopilot's own estimate, as the reference")
    p.add_argument("--mag", type=Path, default=None, metavar="FILE",
                   help="magnetometer CSV (t,mx,my,mz uT, or an IMU CSV with those columns) to plot beside")
    p.add_argument("--magcal", type=Path, default=None, metavar="JSON",
                   help="an imuq magcal calibration applied to --mag's samples first")
    p.add_argument("--dpi", type=integer("--dpi", 20, 400), default=100, help="resolution (20..400, default 100)")
    add_force(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import progress
    from ..plot import check_image_path, save_plot
    check_image_path(args.output)
    check_outputs([args.output], [args.csv, args.truth, args.mag, args.magcal], args.force)
    if args.magcal is not None and args.mag is None:
        raise CliError("--magcal goes with --mag FILE")
    for path in (args.csv, args.truth, args.mag):
        if path is not None and path.is_dir():
            raise CliError(f"{path} is a directory, not a CSV file")
    from .. import ulog
    try:
        if args.truth is not None and ulog.is_ulog(args.truth):
            _plot_ulog(args)
        else:
            with progress.bar(f"plot {args.csv.name}") as update:
                save_plot(args.csv, args.output, args.truth, dpi=args.dpi, progress=update, mag_path=args.mag,
                          magcal=args.magcal)
    except OutputError as exc:
        raise write_error(exc) from None
    print(f"imuq plot: wrote {args.output}")
    return 0


def _plot_ulog(args: argparse.Namespace) -> None:
    """The estimate over a ULog's vehicle_attitude (written on the estimate's times into a temporary CSV)."""
    import tempfile

    from .. import csvio, progress, ulog
    from ..plot import save_plot
    with tempfile.TemporaryDirectory(prefix="imuq-plot-") as tmp:
        ref_csv = Path(tmp) / "reference.csv"
        try:
            with progress.bar(f"plot {args.csv.name}") as update:
                # a 6-axis estimate's heading starts anywhere: the reference turned by the circular-mean heading
                # difference, so that the curves overlay (the legend says by how much)
                off = ulog.write_reference_on(args.csv, args.truth, ref_csv, progress=update).heading_offset_deg
                off = 0.0 if off != off else off
                ulog.write_reference_on(args.csv, args.truth, ref_csv, turn_deg=off)
                save_plot(args.csv, args.output, ref_csv, dpi=args.dpi,
                          truth_label=f"PX4 EKF2, heading {off:+.1f} deg",
                          title=f"imuq: {args.csv.name} against the autopilot's vehicle_attitude of "
                                f"{args.truth.name}")
        except (ulog.UlogError, csvio.CsvFormatError) as exc:
            raise CliError(str(exc)) from None
