"""The imuq CLI as a user runs it, for the robotics tests: a fresh process on the tree's package, and the check of
a refusal (the documented status, one line on stderr, no traceback)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def imuq(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def default_signals() -> None:
    """preexec_fn for a CLI child a test will signal: SIGINT, SIGTERM and SIGHUP at their defaults. A test run in
    the background (a shell's `&`, nohup, some CI runners) has SIGINT and SIGHUP ignored, a disposition a child
    inherits and Python keeps (it installs its KeyboardInterrupt handler only where SIGINT is not ignored)."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def one_line_error(r: subprocess.CompletedProcess, status: int = 2) -> str:
    """The one stderr line of a refused command (asserts status, one line, no traceback)."""
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    return lines[0]
