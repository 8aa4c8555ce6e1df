"""The host package as a user installs it: a wheel that carries libimuq, built from host/ (scikit-build-core with the
top CMakeLists.txt), installed into a fresh venv outside the tree; and `pip install "git+file://...#subdirectory=host"`
of a git repository of this tree. In each, `imuq sim` and `imuq replay` run, the replay loads the library the
package carries and gives the in-tree build's Q16 quaternions bit for bit; `imuq --version` is version.h's; `imuq sbc`
without the sbc extra, and `imuq replay` of a ULog or MCAP without the robotics extra, say in one line what to
install. (pip fetches the dependencies, from its cache after the
first run: the same wheels make's .venv has.)"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

import pytest

ROOT = Path(__file__).resolve().parents[2]
VERSION = ".".join(re.findall(r"#define IMUQ_VERSION_(?:MAJOR|MINOR|PATCH) +(\d+)",
                              (ROOT / "lib" / "include" / "imuq" / "version.h").read_text()))


def _env() -> Dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "IMUQ_LIB", "VIRTUAL_ENV", "PYTHONHOME")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


def _run(cmd: List[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def _fresh_venv(path: Path) -> Path:
    # the interpreter behind make's .venv (a venv made from a venv gets the base interpreter anyway)
    base = getattr(sys, "_base_executable", sys.executable)
    _run([base, "-m", "venv", str(path)], cwd=path.parent)
    return path / "bin"


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("wheel")


@pytest.fixture(scope="module")
def recording(work: Path) -> Path:
    """An IMU recording and the replay of make's in-tree build (the editable .venv + build/libimuq.so)."""
    d = work / "data"
    d.mkdir()
    tree_imuq = Path(sys.executable).parent / "imuq"
    _run([str(tree_imuq), "sim", "--profile", "slow", "--rate", "200", "--duration", "5", "--seed", "3",
          "-o", "imu.csv", "--truth", "truth.csv"], cwd=d)
    _run([str(tree_imuq), "replay", "imu.csv", "-o", "est-tree.csv"], cwd=d)
    return d


@pytest.fixture(scope="module")
def wheel(work: Path) -> Path:
    dist = work / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(dist), str(ROOT / "host")], cwd=work)
    wheels = list(dist.glob("imuq-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _check_installed(bin_dir: Path, recording: Path, tag: str) -> None:
    imuq = str(bin_dir / "imuq")
    assert _run([imuq, "--version"], cwd=recording).stdout.strip() == f"imuq {VERSION}"
    # the library the package carries, not the tree's build/
    where = _run([str(bin_dir / "python"), "-c", "import imuq._native as n; n.lib(); print(n.library_path())"],
                 cwd=recording).stdout.strip()
    site = _run([str(bin_dir / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['platlib'])"],
                cwd=recording).stdout.strip()
    assert Path(where).is_file() and Path(where).is_relative_to(site), (where, site)
    _run([imuq, "sim", "--profile", "slow", "--rate", "200", "--duration", "5", "--seed", "3",
          "-o", f"imu-{tag}.csv"], cwd=recording)
    assert (recording / f"imu-{tag}.csv").read_bytes() == (recording / "imu.csv").read_bytes()
    out = _run([imuq, "replay", "imu.csv", "-o", f"est-{tag}.csv"], cwd=recording).stdout
    assert "1000 samples" in out, out
    assert (recording / f"est-{tag}.csv").read_bytes() == (recording / "est-tree.csv").read_bytes()
    proc = subprocess.run([imuq, "sbc", "--bus", "1"], cwd=recording, env=_env(), capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode != 0
    assert proc.stderr.strip().count("\n") == 0 and "pip install 'imuq[sbc]'" in proc.stderr, proc.stderr
    # a PX4 ULog or an MCAP without the robotics extra: one line saying what to install, nothing written
    (recording / f"f-{tag}.ulg").write_bytes(b"ULog\x01\x12\x35\x01" + bytes(8))
    (recording / f"b-{tag}.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(8) + b"\x89MCAP0\r\n")
    for src in (f"f-{tag}.ulg", f"b-{tag}.mcap"):
        proc = subprocess.run([imuq, "replay", src, "-o", f"x-{tag}.csv"], cwd=recording, env=_env(),
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0, proc.stderr
        assert "pip install 'imuq[robotics]'" in proc.stderr, proc.stderr
        assert not (recording / f"x-{tag}.csv").exists()


def test_wheel_carries_the_library(wheel: Path) -> None:
    import zipfile
    names = zipfile.ZipFile(wheel).namelist()
    assert "imuq/_native/libimuq.so" in names and "imuq/LICENSE" in names
    assert wheel.name.startswith(f"imuq-{VERSION}-py3-none-"), wheel.name


def test_wheel_in_a_fresh_venv(work: Path, wheel: Path, recording: Path) -> None:
    bin_dir = _fresh_venv(work / "venv-wheel")
    _run([str(bin_dir / "python"), "-m", "pip", "install", "-q", str(wheel)], cwd=work)
    _check_installed(bin_dir, recording, "wheel")


def test_pip_install_git_url_subdirectory(work: Path, recording: Path) -> None:
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    # a git repository of this tree as it is (tracked and new files), as a clone of it would be
    repo = work / "repo"
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.split(b"\0")
    for f in filter(None, files):
        src = ROOT / f.decode()
        if src.is_file():
            (repo / f.decode()).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, repo / f.decode())
    git = ["git", "-c", "user.name=imuq test", "-c", "user.email=test@imuq.invalid"]
    _run(git + ["init", "-q"], cwd=repo)
    _run(git + ["add", "-A"], cwd=repo)
    _run(git + ["commit", "-q", "-m", "snapshot"], cwd=repo)
    bin_dir = _fresh_venv(work / "venv-git")
    _run([str(bin_dir / "python"), "-m", "pip", "install", "-q", f"git+file://{repo}#subdirectory=host"],
         cwd=work)
    _check_installed(bin_dir, recording, "git")
