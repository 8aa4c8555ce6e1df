#!/usr/bin/env python3
"""Deepest stack of a function in a linked Cortex-M image, from its machine code: each function's frame from its
prologue (push/stmdb, vpush, sub sp) and the call graph from its direct calls (bl) and tail calls (b to another
function's start); the deepest path below an entry is the largest sum of frames along a call chain (no recursion
in lib/; an indirect call is reported). The Unicorn run (bench/armcount.py) measures what one input reaches; this
bounds every path of the code. Usage: python bench/stack_usage.py ELF [ENTRY ...]
"""
from __future__ import annotations

import re
import subprocess
import sys
from typing import Dict, List, Set, Tuple

FUNC = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
INSN = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
TARGET = re.compile(r"^([0-9a-f]+) <([^>+]+)>")


def _regs(lst: str) -> int:
    n = 0
    for part in lst.strip("{} ").split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b[1:]) - int(a[1:]) + 1
        elif part:
            n += 1
    return n


def parse(elf: str) -> Tuple[Dict[str, int], Dict[str, Set[str]], Dict[str, bool]]:
    """frames (bytes), callees and 'has an indirect call' per function; a tail call (b to a function's start, after the
    epilogue) is named "callee@tail": it runs in the caller's place, not below its frame. Functions are told apart by
    address: a static name that two files both define (the twins' phase_step, incl_lowpass, ...) is named
    "name:address" (hex) wherever it occurs, so neither twin's path goes through the other's function."""
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", elf], capture_output=True,
                         text=True, check=True).stdout
    count: Dict[str, int] = {}
    for line in dis.splitlines():
        m = FUNC.match(line)
        if m:
            count[m.group(2)] = count.get(m.group(2), 0) + 1

    def label(addr: int, name: str) -> str:
        return f"{name}:{addr:x}" if count.get(name, 0) > 1 else name

    frames: Dict[str, int] = {}
    calls: Dict[str, Set[str]] = {}
    indirect: Dict[str, bool] = {}
    starts: Set[int] = set()
    cur = None
    for line in dis.splitlines():
        m = FUNC.match(line)
        if m:
            addr = int(m.group(1), 16)
            cur = label(addr, m.group(2))
            starts.add(addr)
            frames[cur], calls[cur], indirect[cur] = 0, set(), False
            continue
        m = INSN.match(line)
        if not m or cur is None:
            continue
        op, args = m.group(2), m.group(3).split("@")[0].strip()
        if op in ("push", "push.w") or (op.startswith("stmdb") and args.startswith("sp!")):
            frames[cur] += 4 * _regs(args[args.index("{"):])
        elif op.startswith("vpush"):
            lst = args[args.index("{"):]
            frames[cur] += (8 if "d" in lst else 4) * _regs(lst.replace("d", "r").replace("s", "r"))
        elif op.startswith("sub") and re.match(r"sp, (sp, )?#\d+", args):
            frames[cur] += int(args.split("#")[1], 0)
        elif op in ("bl", "b", "b.w", "b.n") or op.startswith("b") and len(op) <= 5 and op not in ("bic", "bics", "bkpt"):
            t = TARGET.match(args)
            if t is None:
                continue
            addr = int(t.group(1), 16)
            if addr not in starts and op != "bl":
                continue  # a branch inside a function (or to a label after one)
            callee = label(addr, t.group(2))
            if op == "bl":
                calls[cur].add(callee)
            elif callee != cur:
                calls[cur].add(callee + "@tail")
        elif op.startswith("blx"):
            indirect[cur] = True
    for f in calls:
        calls[f] = {c for c in calls[f] if c.split("@")[0] in frames and c.split("@")[0] != f}
    return frames, calls, indirect


def deepest(f: str, frames: Dict[str, int], calls: Dict[str, Set[str]], memo: Dict[str, Tuple[int, List[str]]],
            onpath: Tuple[str, ...] = ()) -> Tuple[int, List[str]]:
    if f in memo:
        return memo[f]
    if f in onpath:
        raise RuntimeError("recursion: " + " -> ".join(onpath + (f,)))
    best: Tuple[int, List[str]] = (frames.get(f, 0), [f])
    for c in calls.get(f, ()):
        tail = c.endswith("@tail")
        d, p = deepest(c.split("@")[0], frames, calls, memo, onpath + (f,))
        d, p = (d, [f, "(tail)"] + p) if tail else (frames.get(f, 0) + d, [f] + p)
        if d > best[0]:
            best = (d, p)
    memo[f] = best
    return memo[f]


def report(elf: str, entries: List[str]) -> List[Tuple[str, int, List[str], bool]]:
    frames, calls, indirect = parse(elf)
    memo: Dict[str, Tuple[int, List[str]]] = {}
    out = []
    for e in entries:
        if e not in frames:
            continue
        d, p = deepest(e, frames, calls, memo)
        out.append((e, d, [x if x == "(tail)" else f"{x} ({frames[x]})" for x in p],
                    any(indirect.get(x, False) for x in p)))
    return out


def main() -> int:
    elf, entries = sys.argv[1], sys.argv[2:]
    if not entries:
        frames, _, _ = parse(elf)
        entries = sorted(f for f in frames if f.startswith("imuq_"))
    for e, d, p, ind in report(elf, entries):
        print(f"{e:40} {d:5d} B  {' -> '.join(p)}{'  (indirect call)' if ind else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
