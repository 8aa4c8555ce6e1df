"""README.md, sections "With PX4" and "With ROS 2 / Foxglove": their command blocks run as written (from a
directory with ../shared beside it, as in the repository's place; the line that needs a board, `imuq log PORT`,
is tested with the device emulator in test_mcapio.py)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("IMUQ_SHARED", ROOT.parent / "shared"))


def block(title: str) -> str:
    text = (ROOT / "README.md").read_text()
    sec = text[text.index(f"\n## {title}"):]
    sec = sec[:sec.index("\n## ", 1)]
    b = sec[sec.index("```sh\n") + 6:]
    return b[:b.index("```")]


def run_block(title: str, tmp_path: Path) -> subprocess.CompletedProcess:
    lines = [ln for ln in block(title).splitlines() if ln.strip() and "PORT" not in ln]
    work = tmp_path / "repo"
    work.mkdir()
    if SHARED.exists():
        (tmp_path / "shared").symlink_to(SHARED)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(ROOT / "host"))
    return subprocess.run(["bash", "-c", "set -eo pipefail\n" + "\n".join(lines) + "\n"], cwd=work, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.skipif(not (SHARED / "data" / "px4-ulog" / "sample.ulg").exists(),
                    reason="no ../shared/data/px4-ulog beside the repository")
def test_readme_px4_block_runs(tmp_path: Path) -> None:
    r = run_block("With PX4", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "heading diff RMS" in r.stdout and "reference          sample.ulg" in r.stdout
    for f in ("est.csv", "px4.png", "flight.mcap"):
        assert (tmp_path / "repo" / f).stat().st_size > 1000


def test_readme_ros2_block_runs(tmp_path: Path) -> None:
    r = run_block("With ROS 2 / Foxglove", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "imuq convert: 10000 samples -> imu.mcap" in r.stdout
    assert "inclination RMS" in r.stdout


def test_readme_magnetometer_block_runs(tmp_path: Path) -> None:
    """README "Magnetometer: 9-axis and calibration": sim with a hard iron, magcal, 9-axis replay, eval, plot."""
    r = run_block("Magnetometer: 9-axis and calibration (imuq magcal)", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "residual RMS" in r.stdout and "9-axis estimate" in r.stdout
    total = float(r.stdout.split("total RMS")[1].split("deg")[0])
    assert total < 6.0, r.stdout
    for f in ("magcal.json", "est9.csv", "est9.png"):
        assert (tmp_path / "repo" / f).stat().st_size > 500
