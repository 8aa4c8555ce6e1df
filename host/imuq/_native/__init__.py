"""Binding to libimuq (ctypes): loads the library; the submodules declare the C layouts and signatures.

Where the library is looked up, first match wins:
1. $IMUQ_LIB (a path to the shared library);
2. the library an installed wheel carries, beside this file (imuq/_native/libimuq.so, .dylib, or imuq.dll);
3. the development build of the source tree this package lives in: <tree>/build/libimuq.so, made by `make`
   (an editable install, make's .venv, carries no library of its own).
"""
from __future__ import annotations

import ctypes
import os
import sys
from importlib import resources
from pathlib import Path
from typing import Callable, Dict, List, Optional, Set, Tuple

_lib: Optional[ctypes.CDLL] = None

if sys.platform == "win32":
    LIBRARY_NAME = "imuq.dll"
elif sys.platform == "darwin":
    LIBRARY_NAME = "libimuq.dylib"
else:
    LIBRARY_NAME = "libimuq.so"


def _source_tree() -> Optional[Path]:
    """The top of the source tree when this package is the tree's host/imuq (an editable install), else None."""
    top = Path(__file__).resolve().parents[3]
    return top if (top / "lib" / "include" / "imuq" / "imuq.h").is_file() else None


def candidates() -> List[Path]:
    """Where the library is looked for, in order."""
    env = os.environ.get("IMUQ_LIB")
    if env:
        return [Path(env)]
    found = [Path(str(resources.files(__name__).joinpath(LIBRARY_NAME)))]
    tree = _source_tree()
    if tree is not None:
        found.append(tree / "build" / "libimuq.so")
    return found


def library_path() -> Path:
    """The library that lib() loads (the first candidate that exists, else the first candidate)."""
    paths = candidates()
    return next((p for p in paths if p.is_file()), paths[0])


def lib() -> ctypes.CDLL:
    """The loaded shared library (loaded once); a clear one-line error when there is none."""
    global _lib
    if _lib is None:
        paths = candidates()
        path = next((p for p in paths if p.is_file()), None)
        if path is None:
            if os.environ.get("IMUQ_LIB"):
                hint = "IMUQ_LIB names no file"
            elif _source_tree() is not None:
                hint = "run 'make' at the top of the source tree"
            else:
                hint = "this installation carries no library: reinstall imuq (pip builds it)"
            raise RuntimeError(f"libimuq not found (looked at {', '.join(map(str, paths))}): {hint}")
        _lib = ctypes.CDLL(str(path))
    return _lib


Signatures = Dict[str, Tuple[list, object]]
_declared: Set[str] = set()


def declared(module: str, signatures: Callable[[], Signatures], size_fn: str, layout: type) -> ctypes.CDLL:
    """lib() with a submodule's C signatures set (once per module): signatures() gives {name: (argtypes,
    restype)}; size_fn() must return ctypes.sizeof(layout) (the settings struct's layout, else the library and this
    package disagree: a clear error, never a wrong call)."""
    L = lib()
    if module in _declared:
        return L
    for name, (args, res) in signatures().items():
        fn = getattr(L, name)
        fn.argtypes = args
        fn.restype = res
    if getattr(L, size_fn)() != ctypes.sizeof(layout):
        raise RuntimeError(f"libimuq's {layout.__name__} layout does not match imuq._native.{module}: rebuild (make)")
    _declared.add(module)
    return L
