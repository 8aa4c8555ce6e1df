"""`imuq replay`: run the C filter (or the bare gyro integrator) over an IMU CSV recording."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..convention import add_frame_arg
from ..errors import CliError, OutputError
from ._common import add_force, check_outputs, write_error


def register(subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = subparsers.add_parser(
        "replay", help="estimate orientation from an IMU CSV with the C library",
        description="Read t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2; header, # comments; plain or .csv.gz) and write "
                    "t,qw,qx,qy,qz (body->earth, ENU unless --frame), one row per sample, in blocks (memory does "
                    "not grow with the file). The q16 path takes the samples at full precision (--quantize: first "
                    "rounded to an MPU-6050's counts at the given ranges, as the firmware would see them). An "
                    "'imuq log --raw' file (flight.raw.csv) is replayed as the device ran it: its raw counts "
                    "through the Q16 filter with the device's ranges, boots and calibration windows, giving the "
                    "device's quaternions bit for bit when the log holds every sample since the boot (default; "
                    "--arith f32 / --mode gyro use its SI columns). The output is written to a temporary file and "
                    "renamed into place when complete. A PX4 flight log (ULog, .ulg) gives its IMU (sensor_combined, "
                    "or sensor_gyro + sensor_accel) turned from PX4's FRD to FLU, at the log's own times; a ROS 2 "
                    "bag (MCAP) gives its sensor_msgs/msg/Imu messages (--topic, or the only Imu topic) at their "
                    "header stamps (both need the robotics extra). With a magnetometer -- mx,my,mz columns (uT, body "
                    "axes; an empty field: no sample on that row) after az in the IMU CSV, or --mag FILE "
                    "(t,mx,my,mz at its own rate: each sample used at the first IMU sample at or after its time) "
                    "-- the estimate is 9-axis (the heading module of the C library fixes heading; the output's "
                    "comments say heading=magnetometer, which imuq eval reads); unusable magnetometer values "
                    "(nan, empty, zero) are counted and reported, not fatal.")
    p.add_argument("input", type=Path, help="IMU CSV (or .csv.gz), PX4 ULog (.ulg) or ROS 2 MCAP (.mcap)")
    p.add_argument("-o", "--output", required=True, type=Path, help="orientation CSV to write")
    p.add_argument("--arith", choices=("q16", "f32"), default="q16", help="arithmetic (default q16)")
    p.add_argument("--mode", choices=("ahrs", "gyro"), default="ahrs",
                   help="ahrs: 6-axis filter (default); gyro: gyro integration only, from identity")
    p.add_argument("--gyro-range", type=int, choices=(250, 500, 1000, 2000), default=2000,
                   help="gyro full scale in deg/s (default 2000)")
    p.add_argument("--accel-range", type=int, choices=(2, 4, 8, 16), default=16,
                   help="accelerometer full scale in g (default 16)")
    p.add_argument("--quantize", action="store_true",
                   help="q16: round the samples to the sensor counts of the ranges first (saturating)")
    p.add_argument("--mag", type=Path, default=None, metavar="FILE",
                   help="magnetometer CSV t,mx,my,mz (uT, body axes) to fuse (9-axis)")
    p.add_argument("--magcal", type=Path, default=None, metavar="JSON",
                   help="an imuq magcal calibration applied to the magnetometer first (m = M (m_raw - offset))")
    p.add_argument("--no-mag", action="store_true",
                   help="ignore the IMU CSV's mx,my,mz columns (a 6-axis estimate, or --mag FILE's instead)")
    p.add_argument("--topic", default=None,
                   help="MCAP: the sensor_msgs/msg/Imu topic to replay (default: the only one)")
    add_force(p)
    add_frame_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import progress
    from ..replay import ReplayError, is_raw_log, replay_file, replay_raw_log
    from ..magnetometer import MagCounts
    check_outputs([args.output], [args.input, args.mag, args.magcal], args.force)
    if args.mag is not None and args.mag.is_dir():
        raise CliError(f"{args.mag} is a directory, not a magnetometer CSV")
    if args.input.is_dir():
        raise CliError(f"{args.input} is a directory, not an IMU CSV")
    from .. import mcapio, ulog
    if ulog.is_ulog(args.input) or mcapio.is_mcap(args.input):
        if args.mag is not None:
            raise CliError("--mag goes with an IMU CSV, not a ULog or MCAP")
        return _run_robotics(args)
    counts = MagCounts()
    try:
        with progress.bar(f"replay {args.input.name}") as update:
            if is_raw_log(args.input) and args.arith == "q16" and args.mode == "ahrs" and args.mag is None \
                    and args.magcal is None:
                n, boots, notes = replay_raw_log(args.input, args.output, progress=update,
                                                     frame=args.frame)
            else:
                n, boots, notes = replay_file(args.input, args.output, args.arith, args.mode, args.gyro_range,
                                              args.accel_range, progress=update, frame=args.frame,
                                              quantize=args.quantize, mag=args.mag, mag_counts=counts,
                                              use_mag=not args.no_mag, magcal=args.magcal), 0, None
    except ReplayError as exc:
        raise CliError(str(exc)) from None
    except OutputError as exc:
        raise write_error(exc) from None
    if notes is None:
        if counts.total:
            print(f"imuq replay: 9-axis: {counts.describe()}", file=sys.stderr)
        print(f"imuq replay: {n} samples -> {args.output}")
        return 0
    for note in notes:
        print(f"imuq replay: note: {note}", file=sys.stderr)
    exact = "" if notes else "; the device's Q16 quaternions, bit for bit"
    print(f"imuq replay: device replay of {n} raw samples ({boots} boot(s)) -> {args.output}{exact}")
    return 0


def _run_robotics(args: argparse.Namespace) -> int:
    """A PX4 ULog or a ROS 2 MCAP: its IMU through the filter into the usual CSV."""
    from .. import mcapio, progress, ulog
    try:
        with progress.bar(f"replay {args.input.name}") as update:
            if ulog.is_ulog(args.input):
                n, notes = ulog.replay_ulog(args.input, args.output, args.arith, args.mode, args.gyro_range,
                                            args.accel_range, args.frame, args.quantize, progress=update)
            else:
                n, notes = mcapio.replay_mcap(args.input, args.output, args.arith, args.mode, args.gyro_range,
                                              args.accel_range, args.frame, args.quantize, topic=args.topic,
                                              progress=update)
    except (ulog.UlogError, mcapio.McapError) as exc:
        raise CliError(str(exc)) from None
    except OutputError as exc:
        raise write_error(exc) from None
    for note in notes:
        print(f"imuq replay: {note}", file=sys.stderr)
    print(f"imuq replay: {n} samples -> {args.output}")
    return 0
