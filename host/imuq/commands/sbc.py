"""`imuq sbc`: a Linux board as its own attitude sensor -- MPU-6050 on I2C, data-ready on a GPIO, the C filter."""
from __future__ import annotations

import argparse
import json
import sys
from typing import Any, List, Optional, TextIO

from .. import convention, csvio, sim
from ..errors import CliError
from ..telemetry import euler_deg
from ._common import add_force, check_outputs, positive
from .mavlink import add_mavlink_args
from ..mpu6050 import MPU6050, SensorError, import_sbc_dependency
from ..sbc import (Acquisition, FilterUnavailable, SerialOut, SystemClock, open_filter, open_i2c, open_serial,
                   request_data_ready_line)

SIM_FAULTS = ("absent", "wrong-chip", "i2c-error", "gpio-busy")


def _address(text: str) -> int:
    try:
        v = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"address must be a number like 0x68, got {text!r}") from None
    if not 0x03 <= v <= 0x77:
        raise argparse.ArgumentTypeError(f"address must be 0x03..0x77, got {text!r}")
    return v


def register(sub: Any) -> None:
    p = sub.add_parser(
        "sbc", help="read an MPU-6050 on this board's I2C bus and run the filter (or --simulate)",
        description="Reads an MPU-6050 over I2C (smbus2, 14-byte burst reads) with data-ready from a GPIO line "
                    "(gpiod edge events with kernel timestamps) or by polling INT_STATUS, and runs the C library's "
                    "filter at the sensor rate with the true per-sample dt. --simulate runs the same code on a "
                    "simulated chip and GPIO line, on a simulated clock (faster than real time).")
    p.add_argument("--bus", default="1", help="I2C bus number or /dev path (default 1: /dev/i2c-1)")
    p.add_argument("--address", type=_address, default=0x68, help="sensor I2C address (default 0x68; 0x69: AD0 high)")
    p.add_argument("--gpio-chip", default=None, help="GPIO chip of the INT line (default gpiochip0 with --gpio-line)")
    p.add_argument("--gpio-line", type=int, default=None, help="GPIO line offset wired to INT (else: poll INT_STATUS)")
    p.add_argument("--rate", type=positive("rate"), default=500.0, help="sample rate in Hz (default 500; 1000/(1+div))")
    p.add_argument("--dlpf", type=int, choices=range(8), default=None, metavar="0..7",
                   help="DLPF_CFG (default: widest bandwidth below rate/2)")
    p.add_argument("--arith", choices=("q16", "f32"), default="q16", help="filter arithmetic (default q16)")
    p.add_argument("--gyro-range", type=int, choices=sim.GYRO_RANGES_DPS, default=2000, metavar="DPS",
                   help="250, 500, 1000, 2000 (default 2000)")
    p.add_argument("--accel-range", type=int, choices=sim.ACCEL_RANGES_G, default=16, metavar="G",
                   help="2, 4, 8, 16 (default 16)")
    p.add_argument("-o", "--output", help="orientation log CSV (t,qw,qx,qy,qz), written as it goes")
    add_force(p)
    p.add_argument("--imu-log", help="sample log CSV (t,gx,gy,gz,ax,ay,az in SI, from the counts) for replay")
    p.add_argument("--jsonl", action="store_true", help="one JSON object per sample on stdout")
    p.add_argument("--serial-out", metavar="PORT",
                   help="re-emit the imuq wire protocol (HELLO, ORIENTATION, RAW, STATUS) on a serial port or "
                        "pyserial URL, for imuq stream/log/view on the other end")
    p.add_argument("--mavlink", metavar="URL",
                   help="send HEARTBEAT, ATTITUDE and ATTITUDE_QUATERNION (NED/FRD) to a ground station: "
                        "udpout:HOST:PORT, tcp:HOST:PORT, a serial device, ... (as imuq mavlink --out)")
    p.add_argument("--mavlink-rate", type=positive("MAVLink rate"), default=50.0, metavar="HZ",
                   help="attitude messages per second with --mavlink (default 50; every n-th sample, n >= 1)")
    add_mavlink_args(p, "--mavlink")
    p.add_argument("--baud", type=int, default=921600, help="--serial-out baud rate (default 921600)")
    p.add_argument("--duration", type=positive("duration"), default=None, help="stop after S seconds of samples")
    p.add_argument("--no-filter", action="store_true", help="record samples only (no orientation)")
    g = p.add_argument_group("simulation (no hardware needed)")
    g.add_argument("--simulate", action="store_true", help="simulated MPU-6050 and GPIO line, simulated clock")
    g.add_argument("--profile", default="drone", help=f"motion profile ({', '.join(sim.PROFILES)}; default drone)")
    g.add_argument("--seed", type=int, default=0, help="simulation seed (default 0)")
    g.add_argument("--no-noise", action="store_true", help="ideal simulated sensor")
    g.add_argument("--truth", help="write the simulated truth (t,qw,qx,qy,qz) of every sample read")
    g.add_argument("--sim-fault", choices=SIM_FAULTS, default=None,
                   help="inject a fault: absent chip, wrong WHO_AM_I, I2C error after 1 s, GPIO line busy")
    convention.add_frame_arg(p)  # -o, --jsonl, --truth and the progress line; --serial-out stays the wire's ENU
    p.set_defaults(func=run)


class _Rows:
    """A CSV log written as it goes: whole lines only (a failed write leaves the file at its last whole line),
    flushed every `every` rows and at close()."""

    def __init__(self, path: str, columns: List[str], comments: List[str], every: int = 200) -> None:
        from pathlib import Path

        from ..log import _Writer
        self.w = _Writer(Path(path))
        self.w.open()
        self.path, self.every, self.pending = path, every, []  # type: ignore[var-annotated]
        self.rows = 0
        self.w.write_lines("".join(f"# {c}\n" for c in comments) + ",".join(columns) + "\n", len(comments) + 1)

    def add(self, line: str) -> None:
        self.pending.append(line)
        self.rows += 1
        if len(self.pending) >= self.every:
            self.flush()

    def flush(self) -> None:
        if self.pending:
            self.w.write_lines("".join(self.pending), len(self.pending))
            self.pending = []

    def close(self) -> None:
        try:
            self.flush()
        finally:
            self.w.close()


def run(args: argparse.Namespace) -> int:
    if args.gpio_chip is not None and args.gpio_line is None:
        raise CliError("--gpio-chip needs --gpio-line (the line offset wired to INT)")
    if args.gpio_line is not None and args.gpio_line < 0:
        raise CliError(f"--gpio-line must be >= 0, got {args.gpio_line}")
    chip_name = args.gpio_chip or "gpiochip0"
    if not args.simulate:
        for opt in ("truth", "sim_fault"):
            if getattr(args, opt):
                raise CliError(f"--{opt.replace('_', '-')} needs --simulate")
    if args.simulate and args.profile not in sim.PROFILES:
        raise CliError(f"unknown profile {args.profile!r} (known: {', '.join(sim.PROFILES)})")
    if args.output and args.no_filter:
        raise CliError("-o writes orientations: it needs the filter (drop --no-filter, or use --imu-log)")
    check_outputs([args.output, args.imu_log, args.truth], [], args.force)
    if args.mavlink and args.no_filter:
        raise CliError("--mavlink sends orientations: it needs the filter (drop --no-filter)")

    filt = None
    if not args.no_filter:
        try:
            filt = open_filter(args.arith, args.gyro_range, args.accel_range)
        except FilterUnavailable as exc:
            raise CliError(str(exc)) from None

    device = None
    if args.simulate:
        from ..mpu6050_sim import Faults, SimClock, SimGpio, SimMPU6050
        faults = Faults(absent=args.sim_fault == "absent",
                        who_am_i=0x70 if args.sim_fault == "wrong-chip" else 0x68,
                        fail_after_bursts=int(args.rate) if args.sim_fault == "i2c-error" else None,
                        gpio_busy=args.sim_fault == "gpio-busy")
        clock: Any = SimClock()
        device = SimMPU6050(args.profile, seed=args.seed, noise=not args.no_noise, clock=clock, faults=faults)
        bus: Any = device
        request_lines: Any = SimGpio(device, chip_name).request_lines
        line_settings: Any = SimGpio.RISING_EDGE
        where = f"simulated I2C bus {args.bus}"
    else:
        clock = SystemClock()
        request_lines = None
        line_settings = None  # gpiod's, made when the line is requested
        where = f"I2C bus {args.bus}"

    logs: List[_Rows] = []
    header = (f"imuq sbc {'simulated ' if args.simulate else ''}bus={args.bus} address=0x{args.address:02x} "
              f"gyro_range_dps={args.gyro_range} accel_range_g={args.accel_range} arith={args.arith}"
              + (f" profile={args.profile} seed={args.seed}" if args.simulate else ""))
    out = _Rows(args.output, list(csvio.QUAT_COLUMNS), [header, "orientation body->earth, w,x,y,z",
                                                               convention.comment(args.frame)]) \
        if args.output else None
    imu = _Rows(args.imu_log, list(csvio.IMU_COLUMNS), [header, "t s, gyro rad/s, accel m/s^2 (counts x LSB)"]) \
        if args.imu_log else None
    logs = [x for x in (out, imu) if x is not None]
    status: TextIO = sys.stderr if args.jsonl else sys.stdout
    acq: Optional[Acquisition] = None
    link: Optional[SerialOut] = None
    mav: Optional[Any] = None
    mav_every = 1
    error: Optional[str] = None
    interrupted = False
    t_list: List[int] = []
    try:
        try:
            if not args.simulate:
                bus = open_i2c(args.bus)
            sensor = MPU6050(bus, args.address, where=where, sleep=clock.sleep)
            line_req = None
            if args.gpio_line is not None:
                if request_lines is None:
                    request_lines = import_sbc_dependency("gpiod", "the data-ready GPIO line").request_lines
                line_req = request_data_ready_line(request_lines, chip_name, args.gpio_line, line_settings)
            acq = Acquisition(sensor, line_req, clock, where_line=f"{chip_name} line {args.gpio_line}")
            settings = acq.start(args.rate, args.gyro_range, args.accel_range, args.dlpf)
            if args.serial_out:
                link = SerialOut(open_serial(args.serial_out, args.baud), settings.gyro_range_dps,
                                 settings.accel_range_g, args.arith, settings.rate_hz)
            if args.mavlink:
                from ..mavlink import MavlinkOut
                mav = MavlinkOut(args.mavlink, sysid=args.sysid, compid=args.compid, role=args.role,
                                 baud=args.mavlink_baud, declination_deg=args.declination)
                mav_every = max(1, int(round(settings.rate_hz / args.mavlink_rate)))
            glsb, alsb = sim.gyro_lsb(settings.gyro_range_dps), sim.accel_lsb(settings.accel_range_g)
            print(f"imuq sbc: MPU-6050 on {where} at 0x{args.address:02x}: {settings.rate_hz:g} Hz "
                  f"(SMPLRT_DIV {settings.smplrt_div}, DLPF_CFG {settings.dlpf_cfg}), +-{settings.gyro_range_dps} "
                  f"deg/s, +-{settings.accel_range_g} g, data-ready "
                  + (f"on {chip_name} line {args.gpio_line}" if line_req is not None else "by polling INT_STATUS"),
                  file=status)
            next_report = 1_000_000
            for s in acq.samples(args.duration):
                q = filt.update(s.raw, s.dt_us) if filt is not None else None
                qo = q if q is None or args.frame == "enu" else \
                    tuple(map(float, convention.convert(q, args.frame)[0]))
                t = s.t_us / 1e6
                if device is not None:
                    t_list.append(s.t_us)
                if out is not None and q is not None:
                    out.add(f"{t:.6f},{qo[0]!r},{qo[1]!r},{qo[2]!r},{qo[3]!r}\n")
                if imu is not None:
                    r = s.raw
                    imu.add(f"{t:.6f},{r.gx * glsb!r},{r.gy * glsb!r},{r.gz * glsb!r},"
                            f"{r.ax * alsb!r},{r.ay * alsb!r},{r.az * alsb!r}\n")
                if link is not None:
                    link.sample(s, q, filt.flags if filt is not None else 0, acq.stats.samples)
                if mav is not None and q is not None and (acq.stats.samples - 1) % mav_every == 0:
                    mav.attitude(s.t_us, q)
                if args.jsonl:
                    rec = {"t_us": s.t_us, "dt_us": s.dt_us, "raw": list(s.raw.six()), "missed": acq.stats.missed}
                    if qo is not None:
                        rec["q"] = [float(c) for c in qo]
                        rec["frame"] = args.frame
                    sys.stdout.write(json.dumps(rec) + "\n")
                elif s.t_us >= next_report:
                    next_report += 1_000_000
                    view = (f"  {convention.SHORT[args.frame]} roll %7.2f  pitch %7.2f  yaw %7.2f deg" % euler_deg(*qo)
                            if qo is not None else "")
                    print(f"t {t:7.2f} s{view}  {acq.stats.samples} samples  missed {acq.stats.missed}",
                          file=status)
        except SensorError as exc:
            error = str(exc)
        except KeyboardInterrupt:
            interrupted = True
    finally:
        for log in logs:
            log.close()
        if link is not None:
            link.close()
        if mav is not None:
            mav.close()
        if acq is not None:
            acq.close()
    stats = acq.stats if acq is not None else None
    if device is not None and args.truth and stats is not None and stats.samples:
        qt = device.served_truth()
        csvio.write_quat_csv(args.truth, [u / 1e6 for u in t_list],
                             convention.convert(qt[:len(t_list)], args.frame, q16=False),
                             comments=[header, "simulated truth of every sample read, body->earth",
                                       convention.comment(args.frame)])
    if stats is not None and stats.samples:
        print(f"imuq sbc: {stats.samples} samples, {stats.missed} missed, {stats.rate_hz:.2f} Hz"
              + (" (interrupted)" if interrupted else "")
              + "".join(f", {log.rows} rows -> {log.path}" for log in logs)
              + (f", {link.seq} frames -> {args.serial_out} ({link.dropped} dropped)" if link is not None else "")
              + (f", {mav.attitudes} attitudes -> {args.mavlink}" if mav is not None else ""),
              file=status)
    if error is not None:
        kept = f" ({stats.samples} samples read; the logs keep them)" if stats is not None and stats.samples else ""
        raise CliError(error + kept)
    return 130 if interrupted else 0
