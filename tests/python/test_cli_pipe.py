"""`imuq ... | head -1`: a command whose output pipe closes stops quietly (no BrokenPipeError traceback, no
"Exception ignored" at exit) with status 1, as the Python docs' note on SIGPIPE recommends."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import List

import pytest

from devemu import DeviceEmulator

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "host"))


def run_into_closed_pipe(args: List[str]) -> subprocess.CompletedProcess:
    """Runs imuq with stdout a pipe whose reading end is already closed: the first write fails (EPIPE)."""
    r, w = os.pipe()
    os.close(r)
    try:
        return subprocess.run([sys.executable, "-m", "imuq.cli", *args], stdout=w, stderr=subprocess.PIPE, text=True,
                              env=ENV, timeout=60)
    finally:
        os.close(w)


@pytest.fixture(scope="module")
def est_truth(tmp_path_factory) -> List[str]:
    d = tmp_path_factory.mktemp("pipe")
    imu, truth, est = d / "imu.csv", d / "truth.csv", d / "est.csv"
    for args in (["sim", "--profile", "slow", "--duration", "1", "-o", str(imu), "--truth", str(truth)],
                 ["replay", str(imu), "-o", str(est)]):
        subprocess.run([sys.executable, "-m", "imuq.cli", *args], check=True, capture_output=True, env=ENV)
    return [str(est), str(truth)]


@pytest.mark.parametrize("cmd", ["eval", "eval-json", "sim", "ports"])
def test_closed_stdout_is_no_traceback(cmd: str, est_truth: List[str], tmp_path: Path) -> None:
    args = {"eval": ["eval", *est_truth], "eval-json": ["eval", *est_truth, "--json"],
            "sim": ["sim", "--profile", "static", "--duration", "0.1", "-o", str(tmp_path / "s.csv")],
            "ports": ["ports"]}[cmd]
    r = run_into_closed_pipe(args)
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr and "BrokenPipe" not in r.stderr, \
        r.stderr
    assert r.returncode == 1, r.stderr


def test_eval_into_head(est_truth: List[str]) -> None:
    sh = f"{sys.executable} -m imuq.cli eval {est_truth[0]} {est_truth[1]} | head -1"
    r = subprocess.run(["sh", "-c", sh], capture_output=True, text=True, env=ENV, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("samples") and len(r.stdout.splitlines()) == 1
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr


def test_jsonl_stream_into_head() -> None:
    # a stream that would run for 20 s: head takes one line and goes, the tool notices and stops quietly
    with DeviceEmulator(rate_hz=500) as emu:
        sh = f"{sys.executable} -m imuq.cli stream {emu.path} --jsonl --duration 20 | head -1"
        t0 = time.monotonic()
        r = subprocess.run(["sh", "-c", sh], capture_output=True, text=True, env=ENV, timeout=30)
        seconds = time.monotonic() - t0
    lines = r.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith('{"t": '), r.stdout
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    assert "imuq stream: " in r.stderr and seconds < 10  # its summary, long before --duration
