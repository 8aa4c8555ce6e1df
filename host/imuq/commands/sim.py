"""`imuq sim`: write a simulated IMU recording (and its exact truth) as CSV."""
from __future__ import annotations

import argparse
import math
from typing import Any, Dict, List

import numpy as np

from .. import convention, csvio, sim
from ..errors import CliError, OutputError
from ._common import add_force, check_outputs, integer, number, positive, write_error


def _param(text: str) -> tuple:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"--param takes NAME=VALUE, got {text!r}")
    try:
        nums = [float(v) for v in value.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param {name}: {value!r} is not a number or a comma list") from None
    if not all(math.isfinite(v) for v in nums):
        raise argparse.ArgumentTypeError(f"--param {name}: values must be finite")
    return name.strip(), (nums[0] if len(nums) == 1 else tuple(nums))


def _vec3(text: str) -> tuple:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z numbers, got {text!r}") from None
    if len(v) != 3 or not all(math.isfinite(x) and abs(x) < 1000 for x in v):
        raise argparse.ArgumentTypeError(f"expected three finite numbers below 1000 in size, got {text!r}")
    return v


def register(sub: Any) -> None:
    profiles = "; ".join(f"{p.name}: {p.description}" for p in sim.PROFILES.values())
    p = sub.add_parser("sim", help="simulate an MPU-6050-like IMU on a motion profile with exact truth",
                       description=f"Profiles -- {profiles}.")
    p.add_argument("--profile", required=True, help=f"motion profile ({', '.join(sim.PROFILES)})")
    p.add_argument("--rate", type=positive("rate"), default=1000.0, help="sample rate in Hz (default 1000)")
    p.add_argument("--duration", type=positive("duration"), required=True, help="seconds of data")
    p.add_argument("-o", "--output", required=True, help="IMU CSV to write (t,gx,gy,gz,ax,ay,az)")
    p.add_argument("--truth", help="truth CSV to write (t,qw,qx,qy,qz)")
    p.add_argument("--raw", help="raw counts CSV to write (t_us,gx,gy,gz,ax,ay,az as int16 counts)")
    p.add_argument("--seed", type=integer("--seed", 0, 2 ** 63 - 1), default=0, help="random seed (default 0)")
    p.add_argument("--gyro-range", type=int, default=2000, choices=sim.GYRO_RANGES_DPS, metavar="DPS",
                   help="gyro full scale, deg/s: 250, 500, 1000, 2000 (default 2000)")
    p.add_argument("--accel-range", type=int, default=16, choices=sim.ACCEL_RANGES_G, metavar="G",
                   help="accelerometer full scale, g: 2, 4, 8, 16 (default 16)")
    p.add_argument("--no-noise", action="store_true",
                   help="ideal sensor: exact rates and specific force, no noise, bias, scale error or rounding")
    add_force(p)
    m = p.add_argument_group("magnetometer", "a field of --field-ut at --inclination / --declination (ENU), with "
                             "--mag-disturbances seeded events; read in uT, body axes, with 0.3 uT noise")
    m.add_argument("--mag", action="store_true",
                   help="add mx,my,mz (uT) columns to the IMU CSV (one magnetometer sample per IMU sample)")
    m.add_argument("--mag-output", default=None, metavar="FILE",
                   help="write the magnetometer to its own CSV t,mx,my,mz at --mag-rate")
    m.add_argument("--mag-rate", type=positive("--mag-rate"), default=100.0, metavar="HZ",
                   help="the --mag-output file's sample rate (default 100)")
    m.add_argument("--field-ut", type=number("--field-ut", lo=0.0, hi=1000.0, lo_open=True), default=50.0,
                   metavar="UT", help="field strength in uT (default 50)")
    m.add_argument("--inclination", type=number("--inclination", lo=-90.0, hi=90.0), default=60.0, metavar="DEG",
                   help="dip, positive down (default 60)")
    m.add_argument("--declination", type=number("--declination", lo=-180.0, hi=180.0), default=0.0,
                   metavar="DEG", help="magnetic north east of true north (default 0; the truth's north is true "
                                       "north, so a 9-axis estimate is off by it)")
    m.add_argument("--mag-disturbances", type=integer("--mag-disturbances", 0, 100000), default=0, metavar="N",
                   help="N seeded disturbance events (2-8 s each, spread over the run; default 0)")
    m.add_argument("--mag-disturbance-ut", type=number("--mag-disturbance-ut", lo=0.0, hi=1000.0), default=30.0,
                   metavar="UT", help="the events' strength, uT (0.5-1 x this; default 30)")
    m.add_argument("--mag-hard-iron", type=_vec3, default=None, metavar="X,Y,Z",
                   help="an uncalibrated part's hard iron, uT, added to every magnetometer sample")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="profile parameter, e.g. --param rate_dps=0.1 --param axis=0,0,1 (constant profile)")
    convention.add_frame_arg(p)
    p.set_defaults(func=run)


SIM_BLOCK = 100_000  # samples per block: memory does not grow with the duration


def run(args: argparse.Namespace) -> int:
    from .. import progress
    if args.profile not in sim.PROFILES:
        raise CliError(f"unknown profile {args.profile!r} (known: {', '.join(sim.PROFILES)})")
    n = sim.sample_count(args.rate, args.duration)
    if n > 1_000_000_000:
        raise CliError(f"{n} samples is too many (rate x duration must stay under 1e9)")
    check_outputs([args.output, args.truth, args.raw, args.mag_output], [], args.force)
    params: Dict[str, Any] = dict(args.param)
    try:
        field = sim.MagField(args.field_ut, args.inclination, args.declination,
                             sim.mag_events(args.duration, args.mag_disturbances, args.mag_disturbance_ut,
                                            args.seed))
        model = sim.SensorModel()
        if args.mag_hard_iron is not None:
            model.mag_hard_iron_ut = args.mag_hard_iron
        s = sim.Simulator(args.profile, args.rate, args.duration, seed=args.seed, noise=not args.no_noise,
                          gyro_range_dps=args.gyro_range, accel_range_g=args.accel_range, sensor=model,
                          mag_field=field, **params)
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    with_mag = args.mag or args.mag_output is not None
    mag_comment = (f"magnetometer uT body axes: field_ut={args.field_ut:g} inclination_deg={args.inclination:g} "
                   f"declination_deg={args.declination:g} disturbances={args.mag_disturbances}"
                   + (f" hard_iron_ut={','.join(f'{v:g}' for v in args.mag_hard_iron)}"
                      if args.mag_hard_iron is not None else ""))
    comments: List[str] = [
        f"imuq sim profile={args.profile} rate_hz={args.rate:g} duration_s={args.duration:g} seed={args.seed} "
        f"noise={0 if args.no_noise else 1} gyro_range_dps={args.gyro_range} accel_range_g={args.accel_range}"
        + "".join(f" {k}={v}" for k, v in params.items()),
        "t s, gyro rad/s, accel m/s^2 (specific force, body frame, ENU: level at rest reads +9.80665 on z)",
    ] + ([mag_comment] if with_mag else [])
    writers: List[csvio.CsvWriter] = []
    try:
        from ..magnetometer import MAG_COLUMNS, MAG_FILE_COLUMNS
        imu = csvio.CsvWriter(args.output, csvio.IMU_COLUMNS + (MAG_COLUMNS if args.mag else ()), comments)
        writers.append(imu)
        truth = raw = None
        if args.truth:
            truth = csvio.CsvWriter(args.truth, csvio.QUAT_COLUMNS, comments[:1] + ["truth: body->earth, w,x,y,z",
                                                                                    convention.comment(args.frame)])
            writers.append(truth)
        if args.raw:
            raw = csvio.CsvWriter(args.raw, csvio.RAW_COLUMNS,
                                  comments[:1] + [f"counts: gyro {sim.GYRO_LSB_PER_DPS[args.gyro_range]:g} LSB/(deg/s), "
                                                  f"accel {sim.ACCEL_LSB_PER_G[args.accel_range]:g} LSB/g"], kind="raw")
            writers.append(raw)
        with progress.bar(f"sim {args.profile}", unit="samples") as update:
            done = 0
            while done < n:
                r = s.next(min(SIM_BLOCK, n - done))
                imu.write_block(r.t, np.column_stack([r.gyro, r.accel] + ([r.mag] if args.mag else [])))
                if truth is not None:
                    truth.write_block(r.t, convention.convert(r.truth_q, args.frame, q16=False))
                if raw is not None:
                    raw.write_block(r.t_us, np.column_stack([r.raw_gyro, r.raw_accel]))
                done += len(r)
                update(done, n)
        if args.mag_output is not None:
            mag = csvio.CsvWriter(args.mag_output, MAG_FILE_COLUMNS, comments[:1] + [mag_comment])
            writers.append(mag)
            sensor = sim.MagSensor(field, s.model, args.seed, stream=4)
            nm = sim.sample_count(args.mag_rate, args.duration)
            for k0 in range(0, nm, SIM_BLOCK):
                k = np.arange(k0, min(nm, k0 + SIM_BLOCK), dtype=np.int64)
                tm = np.floor(k * (1e6 / args.mag_rate) + 0.5) / 1e6
                mag.write_block(tm, sensor.sample(tm, s.motion.quat(tm))[1])
        for w in writers:
            w.commit()
    except OutputError as exc:
        raise write_error(exc) from None
    finally:
        for w in writers:
            w.close()
    print(f"imuq sim: {n} samples of '{args.profile}' at {args.rate:g} Hz -> {args.output}"
          + (f", truth -> {args.truth}" if args.truth else "") + (f", raw -> {args.raw}" if args.raw else "")
          + (f", magnetometer at {args.mag_rate:g} Hz -> {args.mag_output}" if args.mag_output else ""))
    return 0
