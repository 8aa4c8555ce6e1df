"""`imuq convert`: an imuq CSV, raw log or PX4 ULog -> ROS 2 / Foxglove MCAP."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import CliError, OutputError
from ._common import add_force, check_outputs, write_error


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("convert", help="an imuq CSV / raw log / PX4 ULog -> ROS 2 + Foxglove MCAP",
                       description="Write an MCAP for ROS 2 and Foxglove: sensor_msgs/msg/Imu on /imu/data "
                                   "(orientation, angular velocity, linear acceleration; REP 103 body FLU, earth "
                                   "ENU), foxglove_msgs/msg/PoseInFrame on /imu/pose and tf2_msgs/msg/TFMessage "
                                   "on /tf (world -> frame id), CDR-encoded, zstd chunks with indexes and a "
                                   "summary. An orientation CSV (a replay output, an imuq log flight) gives the "
                                   "orientation only; an IMU CSV, an 'imuq log --raw' file or a PX4 ULog runs "
                                   "the filter and gives all three. Times: the file's own (s -> ns). Needs the "
                                   "robotics extra. The output is written to a temporary file and renamed into "
                                   "place when complete.")
    p.add_argument("input", type=Path, help="orientation CSV, IMU CSV, raw log (plain or .csv.gz) or PX4 ULog")
    p.add_argument("-o", "--output", required=True, type=Path, help="MCAP file to write")
    p.add_argument("--imu", type=Path, default=None, metavar="IMU_CSV",
                   help="with an orientation CSV: the IMU CSV or raw log of the same samples, for the rates and "
                        "accelerations (matched by time to the microsecond)")
    p.add_argument("--arith", choices=("q16", "f32"), default="q16", help="filter arithmetic (IMU inputs)")
    p.add_argument("--frame-id", default="imu_link", help="header.frame_id of the Imu messages (default imu_link)")
    p.add_argument("--world-frame-id", default="world", help="the fixed frame of the pose and /tf (default world)")
    add_force(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import mcapio, progress, ulog
    check_outputs([args.output], [args.input, args.imu], args.force)
    if args.input.is_dir():
        raise CliError(f"{args.input} is a directory, not a file to convert")
    for name, v in (("--frame-id", args.frame_id), ("--world-frame-id", args.world_frame_id)):
        if not v or any(ch.isspace() for ch in v):
            raise CliError(f"{name} must be a non-empty name without spaces, got {v!r}")
    try:
        with progress.bar(f"convert {args.input.name}") as update:
            n, what = mcapio.convert_to_mcap(args.input, args.output, args.arith, args.frame_id,
                                             args.world_frame_id, progress=update, imu_path=args.imu)
    except (mcapio.McapError, ulog.UlogError) as exc:
        raise CliError(str(exc)) from None
    except OutputError as exc:
        raise write_error(exc) from None
    print(f"imuq convert: {n} samples -> {args.output}: {what}")
    return 0
