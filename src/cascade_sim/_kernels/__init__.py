"""Compiled kernels of the time march, built with the system C compiler at first use.

The C sources next to this file are compiled once per source version into a shared
library in the user cache directory (``$CASCADE_SIM_CACHE``, else
``$XDG_CACHE_HOME/cascade_sim``, else ``~/.cache/cascade_sim``), named by a hash of
the sources, the compiler and the flags, and loaded with :mod:`ctypes`.  The build
writes a temporary file and renames it, so concurrent first uses are safe.

The modal kernel has one clone per vector width (GCC ``target_clones``, an ifunc resolved at
load); where the toolchain or the loader cannot do that (an old GCC, musl), the library is
built again once without them (``-DCS_NO_CLONES``: one version, the same numbers) before the
numpy fallback is taken.

When no compiler is found, the build fails, or ``CASCADE_SIM_NO_KERNELS=1`` is set,
:func:`library` returns None and the callers use their pure-numpy paths (same
algorithm, same results to rounding; tested).  :func:`status` says which and why.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

from ..io_utils import atomic_path

_SOURCES = ("march_kernels.c", "rub_kernels.c")
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra")
#: the retry's extra flag: no per-width clones of the modal kernel (module docstring)
NO_CLONES = ("-DCS_NO_CLONES",)
_state: dict = {"lib": None, "tried": False, "reason": "not built yet", "disabled": False}


def cache_dir() -> Path:
    """Directory holding the built libraries."""
    env = os.environ.get("CASCADE_SIM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cascade_sim"


def c_compiler() -> str | None:
    """The system C compiler: ``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH (None if none).

    Shared by these kernels and :func:`cascade_sim.fmu.compile_binary`."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def _build(cc: str, flags: tuple = CFLAGS) -> Path:
    here = Path(__file__).parent
    srcs = [here / s for s in _SOURCES if (here / s).exists()]
    h = hashlib.sha256()
    for s in srcs:
        h.update(s.name.encode() + b"\0" + s.read_bytes())
    h.update(" ".join((cc, *flags, sys.platform)).encode())
    ext = ".dylib" if sys.platform == "darwin" else ".so"
    out = cache_dir() / f"cascade_kernels-{h.hexdigest()[:20]}{ext}"
    if out.exists():
        return out
    with atomic_path(out, suffix=ext) as tmp:
        res = subprocess.run([cc, *flags, "-o", str(tmp), *map(str, srcs), "-lm"], capture_output=True,
                             text=True, timeout=120)
        if res.returncode != 0:
            raise OSError(f"{cc} failed: {(res.stderr or res.stdout).strip()[:400]}")
    return out


def _declare(lib: ctypes.CDLL) -> None:
    P = ctypes.c_void_p
    I = ctypes.c_int
    lib.cs_scan.restype = None
    lib.cs_scan.argtypes = [I, I, P, P, P, I, P, P, I, P, P]
    if hasattr(lib, "cs_scan_modal"):
        lib.cs_scan_modal.restype = None
        lib.cs_scan_modal.argtypes = [I, I, P, I, P, P, I, P, P, I, P]
    if hasattr(lib, "cs_rub_run"):
        lib.cs_rub_run.restype = ctypes.c_int
        lib.cs_rub_run.argtypes = [P] * 25
    if hasattr(lib, "cs_rub_law"):
        lib.cs_rub_law.restype = ctypes.c_int
        lib.cs_rub_law.argtypes = [P] * 12


def library() -> ctypes.CDLL | None:
    """The loaded kernel library, or None (no compiler, failed build, or disabled)."""
    if _state["disabled"] or os.environ.get("CASCADE_SIM_NO_KERNELS", "") not in ("", "0"):
        return None
    if not _state["tried"]:
        _state["tried"] = True
        cc = c_compiler()
        if cc is None or sys.platform.startswith("win"):
            _state["reason"] = "no C compiler found (set CC)"
            return None
        for flags in (CFLAGS, CFLAGS + NO_CLONES):       # the retry: no ifunc clones
            try:
                lib = ctypes.CDLL(str(_build(cc, flags)))
                _declare(lib)
                _state["lib"], _state["reason"] = lib, "compiled" + (" (no clones)" if flags != CFLAGS else "")
                break
            except (OSError, subprocess.SubprocessError) as exc:
                _state["reason"] = f"build failed: {exc}"
    return _state["lib"]


def status() -> str:
    """'compiled', or why the numpy fallback is used."""
    if _state["disabled"] or os.environ.get("CASCADE_SIM_NO_KERNELS", "") not in ("", "0"):
        return "disabled"
    library()
    return _state["reason"]


@contextmanager
def disabled():
    """Within this block every caller takes its numpy fallback (tests compare the two)."""
    old = _state["disabled"]
    _state["disabled"] = True
    try:
        yield
    finally:
        _state["disabled"] = old


def ptr(a) -> int:
    """Data pointer of a C-contiguous numpy array (None -> NULL)."""
    return None if a is None else a.ctypes.data
