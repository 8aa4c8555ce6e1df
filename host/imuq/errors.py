"""User-facing errors: one clear line, no traceback."""
from __future__ import annotations

import errno


class CliError(Exception):
    """An error to report to the user in one line (exit status 2 unless given)."""

    def __init__(self, message: str, status: int = 2) -> None:
        super().__init__(message)
        self.status = status


# Exit statuses of imuq: 0 ok, 1 the reader of our output went away, 2 a bad argument or input file (CliError's
# default), 3 the link died, 4 the device speaks another protocol, 5 an output could not be written (disk full,
# I/O error), 130 interrupted (Ctrl-C), 70 an internal error (a bug: IMUQ_DEBUG=1 shows its traceback).
WRITE_FAILED = 5
INTERNAL_ERROR = 70

# errno values of a failed write: disk full, I/O error, file too large (RLIMIT_FSIZE), quota, read-only
WRITE_ERRNOS = (errno.ENOSPC, errno.EIO, errno.EFBIG, errno.EDQUOT, errno.EROFS)


class OutputError(OSError):
    """Writing an output failed (disk full, I/O error, ...): str() is one line naming the file."""

    def __str__(self) -> str:
        return str(self.strerror)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP: unwinds as Ctrl-C does (outputs closed, temporary files removed); status 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
