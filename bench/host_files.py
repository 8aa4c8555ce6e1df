#!/usr/bin/env python3
"""Long files through the host tool (make bench-files): `imuq replay`, `imuq eval` and `imuq plot` of a 10-million-row
recording, today's code beside the code of BASELINE (the host tool before it read files in blocks), in one run on
the same files: wall-clock time and peak resident memory (ru_maxrss of each command's process); then `imuq view`
playing the replay's 10 M orientations back (today's code: its peak against a 300 MB budget, seeks, play).

The recording: `imuq sim --profile drone --rate 1000 --duration 10000` (10 M rows, 1.3 GB) with its truth. The
baseline is the package and C library of commit BASELINE taken from git (git archive), its library built with the
host C compiler, run with the same Python. Outputs of both are compared (replay: the same rows and times; their
quaternions differ, the baseline's filter being the one before issue 10, so eval and plot of both read today's
estimates; eval: the same inclination and final error to 1e-6 deg; the heading-aligned total may differ where the
old search returned an offset worse than none). Timings on a shared machine are what they are: the ratios are the result.
Usage: python bench/host_files.py BUILD_DIR [--rows N] [--no-baseline]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

BASELINE = "e63b18a"  # main before issue 13's host work: whole files in memory, Python line parsing
ROOT = Path(__file__).resolve().parents[1]


def run_isolated(cmd: List[str], env: Dict[str, str], cwd: Path
                 ) -> Tuple[float, float, subprocess.CompletedProcess, float]:
    """(wall seconds, peak RSS in MB, result, CPU seconds user + system) of one command, run by a fresh Python
    that reports its child's rusage (RUSAGE_CHILDREN keeps the maximum over every child so far: each measurement
    gets a parent of its own). CPU time hardly depends on what else the shared machine runs; wall time does."""
    probe = ("import json,os,resource,subprocess,sys,time;c=json.loads(sys.argv[1]);t=time.perf_counter();"
             "p=subprocess.run(c,capture_output=True,text=True);s=time.perf_counter()-t;"
             "u=resource.getrusage(resource.RUSAGE_CHILDREN);r=u.ru_maxrss/1024;"
             "print(json.dumps([s,r,p.returncode,p.stdout,p.stderr,u.ru_utime+u.ru_stime]))")
    p = subprocess.run([sys.executable, "-c", probe, json.dumps(cmd)], env=env, cwd=cwd, capture_output=True,
                       text=True)
    if p.returncode != 0:
        raise RuntimeError(p.stderr)
    s, r, rc, out, err, cpu = json.loads(p.stdout)
    return s, r, subprocess.CompletedProcess(cmd, rc, out, err), cpu


def baseline_tree(build: Path) -> Optional[Path]:
    """BASELINE's host/ and lib/ under build/bench/files/baseline, its libimuq.so built; None without git."""
    base = build / "bench" / "files" / "baseline"
    lib = base / "build" / "libimuq.so"
    if lib.exists():
        return base
    if shutil.which("git") is None or subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", BASELINE],
                                                     capture_output=True).returncode != 0:
        return None
    shutil.rmtree(base, ignore_errors=True)
    base.mkdir(parents=True)
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE, "host/imuq", "lib"], capture_output=True,
                          check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(base)], input=arch, check=True)
    srcs = sorted(str(p) for p in (base / "lib" / "src").glob("*.c"))
    lib.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([os.environ.get("CC", "cc"), "-std=c99", "-O2", "-fPIC", "-shared", f"-I{base / 'lib' / 'include'}",
                    *srcs, "-lm", "-o", str(lib)], check=True)
    return base


VIEW_PROBE = r"""
import asyncio, json, os, re, signal, subprocess, sys, time
import aiohttp
cmd, seeks = json.loads(sys.argv[1]), json.loads(sys.argv[2])
t0 = time.perf_counter()
p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
line = p.stdout.readline()
load = time.perf_counter() - t0
m = re.search(r": open (http://\S+) ", line)
if not m:
    p.kill(); print(json.dumps({"error": line + p.stderr.read()})); sys.exit(0)
url = m.group(1)
async def main():
    got = []
    async with aiohttp.ClientSession() as http:
        async with http.get(url) as r:
            token = re.search(r'<meta name="imuq-token" content="([^"]+)">', await r.text()).group(1)
        async with http.ws_connect(url + "ws?token=" + token, max_msg_size=1 << 20) as ws:
            while True:
                hello = json.loads((await ws.receive(timeout=60)).data)
                if hello["type"] == "hello":
                    break
            for t in seeks:
                target = min(max(t, hello["t0"]), hello["t1"])
                s = time.perf_counter()
                await ws.send_json({"cmd": "seek", "t": t})
                while True:
                    msg = json.loads((await ws.receive(timeout=60)).data)
                    if msg["type"] == "state" and abs(msg["playback"]["pos"] - target) < 1e-9:
                        break
                got.append((time.perf_counter() - s, msg["counters"][0]["value"]))
            await ws.send_json({"cmd": "speed", "speed": 100})
            await ws.send_json({"cmd": "play"})
            end = time.perf_counter() + 3
            n = 0
            while time.perf_counter() < end:
                try:
                    m = await ws.receive(timeout=max(0.01, end - time.perf_counter()))
                except asyncio.TimeoutError:
                    break
                n += json.loads(m.data)["type"] == "state"
    return got, n
seek_times, played = asyncio.run(main())
p.send_signal(signal.SIGINT)
p.communicate(timeout=60)
ru = __import__("resource").getrusage(__import__("resource").RUSAGE_CHILDREN)
print(json.dumps({"load_s": load, "rss_mb": ru.ru_maxrss / 1024, "seeks": seek_times, "played_states": played,
                  "rc": p.returncode}))
"""
VIEW_BUDGET_MB = 300  # issue 23: view playback of 10 M rows in at most this


def view_playback(py: List[str], env: Dict[str, str], est: Path, t_end: float, cwd: Path) -> Dict[str, object]:
    """`imuq view EST` (playback) in a process of its own: the time until it serves (the file read once into its
    mapped temporary files), seeks from a page (start, middle, end) with their latency and the record shown, 3 s of
    play at 100x, then Ctrl-C; the peak RSS of the view's process (RUSAGE_CHILDREN of a fresh probe)."""
    cmd = [*py, "-m", "imuq.cli", "view", str(est), "--http-port", "0"]
    seeks = [0.0, t_end / 2, t_end * 0.999, t_end / 3]
    p = subprocess.run([sys.executable, "-c", VIEW_PROBE, json.dumps(cmd), json.dumps(seeks)], env=env, cwd=cwd,
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(p.stderr)
    return json.loads(p.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build", type=Path)
    ap.add_argument("--rows", type=int, default=10_000_000)
    ap.add_argument("--no-baseline", action="store_true")
    args = ap.parse_args()
    work = (args.build / "bench" / "files").resolve()
    work.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    env_new = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    duration = args.rows / 1000.0
    imu, truth = work / f"imu-{args.rows}.csv", work / f"truth-{args.rows}.csv"
    if not (imu.exists() and truth.exists()):
        print(f"bench-files: writing {args.rows} rows of the drone profile (imuq sim, in blocks) ...", flush=True)
        s, rss, r, _ = run_isolated([py, "-m", "imuq.cli", "sim", "--profile", "drone", "--rate", "1000", "--duration",
                                  f"{duration:g}", "-o", str(imu), "--truth", str(truth), "--force"], env_new, work)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            return 1
        print(f"bench-files: imuq sim -o: {s:.1f} s, peak {rss:.0f} MB, {imu.stat().st_size / 1e9:.2f} GB + "
              f"{truth.stat().st_size / 1e9:.2f} GB", flush=True)
    base = None if args.no_baseline else baseline_tree(args.build.resolve())
    if base is None and not args.no_baseline:
        print("bench-files: no git history here: the baseline is skipped", file=sys.stderr)
    rows: List[Tuple[str, str, float, float, float]] = []
    results: Dict[str, Dict[str, subprocess.CompletedProcess]] = {"new": {}, "old": {}}
    variants: List[Tuple[str, Dict[str, str], List[str]]] = [("new", env_new, [py])]
    if base is not None:
        # python -S: no site initialisation, so the editable install's import hook cannot put today's package in
        # front of the baseline's; the venv's site-packages come in through PYTHONPATH, after the baseline
        site_dirs = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
        env_old = dict(os.environ, PYTHONPATH=os.pathsep.join([str(base / "host")] + site_dirs),
                       IMUQ_LIB=str(base / "build" / "libimuq.so"))
        where = subprocess.run([py, "-S", "-c", "import imuq; print(imuq.__file__)"], env=env_old,
                               capture_output=True, text=True).stdout.strip()
        if not where.startswith(str(base)):
            print(f"bench-files: the baseline package does not load (got {where!r})", file=sys.stderr)
            return 1
        variants.append(("old", env_old, [py, "-S"]))
    for name, env, pyv in variants:
        est = work / f"est-{name}-{args.rows}.csv"
        png = work / f"plot-{name}-{args.rows}.png"
        force = ["--force"] if name == "new" else []
        for f in (est, png):
            if f.exists():
                f.unlink()
        # eval and plot of both read today's estimates (the baseline's filter is the one before issue 10, so its
        # replay gives other quaternions): the same input, the same answers expected
        est_in = work / f"est-new-{args.rows}.csv"
        cmds = {"replay": [*pyv, "-m", "imuq.cli", "replay", str(imu), "-o", str(est), *force],
                "eval": [*pyv, "-m", "imuq.cli", "eval", str(est_in), str(truth), "--json"],
                "plot": [*pyv, "-m", "imuq.cli", "plot", str(est_in), "-o", str(png), "--truth", str(truth), *force]}
        for cmd, argv in cmds.items():
            print(f"bench-files: {name} {cmd} ...", flush=True)
            s, rss, r, cpu = run_isolated(argv, env, work)
            if r.returncode != 0:
                print(f"bench-files: {name} {cmd} failed: {r.stderr.strip()}", file=sys.stderr)
                return 1
            rows.append((cmd, name, s, rss, cpu))
            results[name][cmd] = r
            print(f"bench-files: {name} {cmd}: {s:.1f} s ({cpu:.1f} s CPU), peak {rss:.0f} MB "
                  f"(load average {os.getloadavg()[0]:.1f})", flush=True)
    est_new = work / f"est-new-{args.rows}.csv"
    print("bench-files: new view (playback) ...", flush=True)
    v = view_playback([py], env_new, est_new, duration, work)
    if "error" in v:
        print(f"bench-files: imuq view failed: {v['error']}", file=sys.stderr)
        return 1
    seeks = ", ".join(f"{s * 1e3:.0f} ms (record {rec})" for s, rec in v["seeks"])  # type: ignore[union-attr]
    print(f"bench-files: new view: serving after {v['load_s']:.1f} s, peak {v['rss_mb']:.0f} MB (budget "
          f"{VIEW_BUDGET_MB} MB: {'within' if v['rss_mb'] <= VIEW_BUDGET_MB else 'OVER'}); seeks {seeks}; "
          f"{v['played_states']} states in 3 s of play", flush=True)
    if base is not None:  # the same answers
        a, b = (json.loads(results[v]["eval"].stdout) for v in ("new", "old"))
        for k in ("inclination_rms_deg", "inclination_max_deg", "final_deg"):  # total: see PERFORMANCE.md
            assert abs(a[k] - b[k]) < 1e-6, (k, a[k], b[k])
        same = subprocess.run([py, "-c", "import sys,numpy as np;from imuq import csvio;"
                               "a=csvio.read_quat_csv(sys.argv[1]);b=csvio.read_quat_csv(sys.argv[2]);"
                               "print(np.array_equal(a.t,b.t) and a.q.shape==b.q.shape)",
                               str(work / f"est-new-{args.rows}.csv"), str(work / f"est-old-{args.rows}.csv")],
                              env=env_new, capture_output=True, text=True).stdout.strip()
        print(f"bench-files: replay outputs have the same rows and times: {same} (their quaternions differ: the "
              f"baseline runs the filter before issue 10); eval of the same estimates: inclination and final agree "
              f"to 1e-6 deg; heading-aligned total RMS {a['total_rms_deg']:.4f} (now) vs {b['total_rms_deg']:.4f} "
              f"deg (before)")
    lines = [f"| command ({args.rows / 1e6:g} M rows) | before: s (CPU s) | before: peak MB | now: s (CPU s) | "
             f"now: peak MB | faster: wall (CPU) |", "|---|---:|---:|---:|---:|---:|"]
    by = {(c, v): (s, r, u) for c, v, s, r, u in rows}
    for cmd in ("replay", "eval", "plot"):
        ns, nr, nu = by[(cmd, "new")]
        if (cmd, "old") in by:
            os_, or_, ou = by[(cmd, "old")]
            lines.append(f"| imuq {cmd} | {os_:.1f} ({ou:.1f}) | {or_:.0f} | {ns:.1f} ({nu:.1f}) | {nr:.0f} | "
                         f"{os_ / ns:.1f}x ({ou / nu:.1f}x) |")
        else:
            lines.append(f"| imuq {cmd} | - | - | {ns:.1f} ({nu:.1f}) | {nr:.0f} | - |")
    ok = "within" if v["rss_mb"] <= VIEW_BUDGET_MB else "OVER"  # type: ignore[operator]
    lines.append(f"| imuq view (playback; s: until it serves) | - | 1740 (issue 23) | {v['load_s']:.1f} | "
                 f"{v['rss_mb']:.0f} | budget {VIEW_BUDGET_MB} MB: {ok} |")
    table = "\n".join(lines)
    print("\n" + table)
    (work / "files.md").write_text(table + "\n")
    print(f"\nbench-files: table -> {work / 'files.md'} (baseline {BASELINE}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
