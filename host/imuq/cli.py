# PYTHON_ARGCOMPLETE_OK
"""Command-line entry point: argument parsing only; each command lives in imuq.commands.<name>. Shell completion
through argcomplete (`eval "$(register-python-argcomplete imuq)"`)."""
from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import signal
import sys
from typing import NoReturn, Optional, Sequence

from . import __version__, commands
from .devtext import clean
from .errors import INTERNAL_ERROR, WRITE_ERRNOS, WRITE_FAILED, CliError, OutputError, Terminated


class Parser(argparse.ArgumentParser):
    """argparse with a bad argument reported in one line (and where to read more), exit status 2."""

    def error(self, message: str) -> "NoReturn":  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see: {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="imuq", description="imuq host tools: orientation from an IMU.")
    parser.add_argument("--version", action="version", version=f"imuq {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    # Every module in imuq.commands with a register(subparsers) function adds one command.
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def _stdout_to_devnull() -> None:
    """As the Python docs' "Note on SIGPIPE" says: point stdout at devnull so that the interpreter's last flush
    cannot fail again (no "Exception ignored" at exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _complete(parser: argparse.ArgumentParser) -> None:
    """Answers a shell's completion request (argcomplete sets _ARGCOMPLETE) and exits; a no-op otherwise."""
    if "_ARGCOMPLETE" in os.environ:
        import argcomplete
        argcomplete.autocomplete(parser)


def _terminate_as_interrupt() -> None:
    """SIGTERM and SIGHUP raise Terminated in the main thread, so they unwind as SIGINT does: every `with` closes
    its output (no temporary file stays behind) and a log is closed whole. A signal already ignored (nohup) stays
    ignored."""
    def handler(signum: int, _frame: object) -> None:
        raise Terminated(signum)
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None and signal.getsignal(sig) == signal.SIG_DFL:
            try:
                signal.signal(sig, handler)
            except (ValueError, OSError):  # not the main thread (imuq.cli.main called from a thread)
                pass


def main(argv: Optional[Sequence[str]] = None) -> int:
    _terminate_as_interrupt()
    try:
        status = _run(argv)
        sys.stdout.flush()  # inside the try: output still buffered can meet a closed pipe too
        return status
    except BrokenPipeError:
        # The reader of our output went away (`imuq eval ... | head -1`): stop quietly.
        _stdout_to_devnull()
        return 1
    except OSError as exc:  # standard output itself failed (`imuq eval ... > /dev/full`)
        _stdout_to_devnull()
        print(f"imuq: error: cannot write to standard output: {exc.strerror or exc}", file=sys.stderr)
        return WRITE_FAILED


def _run(argv: Optional[Sequence[str]]) -> int:
    parser = build_parser()
    _complete(parser)
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        finish = getattr(args, "finish_args", None)  # e.g. PORT absent or 'auto' (commands/_common.resolve_port)
        if finish is not None:
            finish(args)
        return int(func(args) or 0)
    except CliError as exc:  # (its text may quote a file or a device: controls escaped, one line)
        print(f"imuq {args.command}: error: {clean(str(exc), limit=2000)}", file=sys.stderr)
        return exc.status
    except Terminated as exc:
        return 128 + exc.signum
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        raise
    except OutputError as exc:  # a file output that could not be written (the command left no partial file)
        print(f"imuq {args.command}: error: {exc}", file=sys.stderr)
        return WRITE_FAILED if exc.errno in WRITE_ERRNOS else 2
    except OSError as exc:
        if exc.errno in WRITE_ERRNOS and exc.filename is None:  # standard output (print) failed
            _stdout_to_devnull()
            print(f"imuq {args.command}: error: cannot write to standard output: {exc.strerror}", file=sys.stderr)
            return WRITE_FAILED
        if os.environ.get("IMUQ_DEBUG"):
            raise
        print(f"imuq {args.command}: error: {exc.strerror or exc}"
              + (f": {exc.filename}" if exc.filename else ""), file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: still one line (IMUQ_DEBUG=1 shows the traceback)
        if os.environ.get("IMUQ_DEBUG"):
            raise
        print(f"imuq {args.command}: internal error: {type(exc).__name__}: {exc} (IMUQ_DEBUG=1 shows where; "
              f"please report it)", file=sys.stderr)
        return INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
