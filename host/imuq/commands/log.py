"""imuq log PORT -o flight.csv: log orientation (and --raw samples) with the device's hello in the header."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .. import protocol as P
from ..convention import add_frame_arg
from ..errors import WRITE_FAILED, CliError, OutputError
from ..log import FlightLog, raw_path_for
from ..session import LinkLost, Reconnected, Session
from ..transport import LinkError
from ._common import add_force, add_link_args, check_outputs, positive, summary_line


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("log", help="log orientation (t,qw,qx,qy,qz,flags,seq) and optionally raw samples to CSV",
                       description="Log a flight: t,qw,qx,qy,qz,flags,seq (t in s, quaternion body->earth), "
                                   "flushed per record; --raw also writes the raw sensor samples to "
                                   "<output>.raw.csv for a bit-exact replay. The header records the hello. The "
                                   "files are opened once the link has delivered its first valid frame (a link "
                                   "that never comes up leaves no file); an existing file is refused unless "
                                   "--force (replace it) or --append (add this session to it).")
    add_link_args(p)
    p.add_argument("-o", "--output", required=True, type=Path, help="orientation CSV to write")
    p.add_argument("--raw", action="store_true", help="also log raw samples to <output stem>.raw.csv")
    p.add_argument("--mcap", type=Path, default=None, metavar="FILE",
                   help="also write the session as ROS 2 / Foxglove MCAP when it ends (--duration or Ctrl-C; after "
                        "a lost link run imuq convert on the log): imuq convert of the log, sensor_msgs/msg/Imu, "
                        "with --raw its rates and accelerations too; robotics extra")
    p.add_argument("--duration", type=positive("--duration"), default=None, metavar="S", help="stop after S seconds")
    p.add_argument("--reconnect", action="store_true", help="reopen the port when the link dies")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    g = p.add_mutually_exclusive_group()
    add_force(g)
    g.add_argument("--append", action="store_true",
                   help="add to existing files (a '# device reset' line starts the new session: readers take its "
                        "time as starting again)")
    add_frame_arg(p)
    p.set_defaults(func=run)


def _summary(sess: Session, flight: FlightLog, t0: float) -> str:
    return summary_line(sess.rx, flight.records, time.monotonic() - t0, sess.reconnects)


def run(args: argparse.Namespace) -> int:
    outputs = [args.output] + ([raw_path_for(args.output)] if args.raw else [])
    check_outputs(outputs, [], args.force or args.append)
    if args.mcap is not None:
        from .. import mcapio
        check_outputs(outputs + [args.mcap], [], args.force or args.append)
        if args.append:
            raise CliError("--mcap with --append: the MCAP is written from the whole log when the session ends; "
                           "run imuq convert on the appended log instead")
        try:
            mcapio.need()
        except mcapio.McapError as exc:
            raise CliError(str(exc)) from None
    flight = FlightLog(args.output, raw=args.raw, append=args.append, frame=args.frame)
    t0 = time.monotonic()
    progress = sys.stderr.isatty() and not args.quiet
    sess = None
    nl = "\n" if progress else ""  # end the progress line first
    try:
        sess = Session(args.port, baud=args.baud, reconnect=args.reconnect)
        sess.wait_hello(timeout=min(2.0 if args.raw else 1.0, args.timeout))
        if sess.rx.stats.frames:  # the link delivered a valid device frame (no echo): now the files may be opened
            flight.start(sess.rx.hello, args.port)
        last = 0.0
        for ev in sess.events(args.duration, idle_timeout=args.timeout):
            if not flight.started and not isinstance(ev, (LinkLost, Reconnected)):
                flight.start(sess.rx.hello, args.port)
            if flight.started:
                flight.add(ev)
            if isinstance(ev, P.DeviceReset):
                print(f"{nl}imuq log: device reset noticed: {ev.hello.describe()}", file=sys.stderr)
            elif isinstance(ev, LinkLost):
                print(f"{nl}imuq log: {ev.message}; reconnecting", file=sys.stderr)
            elif isinstance(ev, Reconnected):
                print(f"{nl}imuq log: link back after {ev.down_s:.1f} s", file=sys.stderr)
            now = time.monotonic()
            if progress and now - last > 0.5:
                last = now
                st = sess.rx.stats
                print(f"\r{flight.records} records  {sess.rate.rate():6.1f} Hz  lost {st.lost}  "
                      f"crc {sess.rx.link.crc_errors}  {now - t0:5.1f} s", end="", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        pass
    except LinkError as exc:
        flight.close()
        if progress:
            print(file=sys.stderr)
        if sess is not None:
            print(f"imuq log: {_summary(sess, flight, t0)}", file=sys.stderr)
        if not flight.started:
            raise LinkError(f"{exc}; no frame was received, so nothing was logged ({args.output} not written)") \
                from None
        raise LinkError(f"{exc}; {args.output} holds the {flight.records} complete records received") from None
    except OutputError as exc:
        flight.close()
        if progress:
            print(file=sys.stderr)
        raise CliError(f"{exc}; {args.output} holds the {flight.records} complete records written before",
                       status=WRITE_FAILED) from None
    finally:
        flight.close()
        if sess is not None:
            sess.close()
    if progress:
        print(file=sys.stderr)
    if not flight.started:
        print(f"imuq log: no frame was received: nothing was logged ({args.output} not written)", file=sys.stderr)
        print(f"imuq log: {_summary(sess, flight, t0)}", file=sys.stderr)
        return 3
    raw = f" and {flight.raw_records} raw samples to {flight.raw_path}" if args.raw else ""
    print(f"imuq log: wrote {flight.records} records to {args.output}{raw}", file=sys.stderr)
    print(f"imuq log: {_summary(sess, flight, t0)}", file=sys.stderr)
    if args.mcap is not None:
        return _write_mcap(args, flight)
    return 0


def _write_mcap(args: argparse.Namespace, flight: FlightLog) -> int:
    """--mcap: the finished log (and its raw samples) converted to MCAP; a failure leaves the CSV log as it is."""
    from .. import mcapio
    from ._common import write_error
    try:
        n, what = mcapio.convert_to_mcap(args.output, args.mcap, imu_path=flight.raw_path if args.raw else None)
    except mcapio.McapError as exc:
        raise CliError(f"{exc}; {args.output} is complete, {args.mcap} not written") from None
    except OutputError as exc:
        raise write_error(exc) from None
    print(f"imuq log: wrote {n} samples to {args.mcap}: {what}", file=sys.stderr)
    return 0
