"""Cache of compiled FMU binaries, keyed by a hash of everything the compiler sees.

Every export compiles the same sources (``cascade_ss.c``, ``ss_modal.c``, ``ss_wrapper.c``,
``fmu2.c`` / ``fmu3.c`` and the FMI headers): nothing model-specific is compiled in, the model's
token, sizes and matrices are read at instantiation from ``resources/model_config.txt`` and
``resources/model.bin``.  So one binary serves every model of a given FMI version, compiler and
flags, and :func:`cascade_sim.fmu.compile_binary` compiles it once and copies it afterwards.

Key: SHA-256 of

* this cache's format tag,
* the name and bytes of every ``.c`` and ``.h`` file in the FMU's ``sources/`` (a changed line, or a
  source FMU edited by hand, is a new key),
* the FMI version, the compiler's path, the output of ``<cc> --version`` (a compiler upgraded in
  place is a new key), the flags and the platform (``sys.platform``, machine, ``binaries/``
  directory, library extension).

Store: one file per key in ``fmu/`` under :func:`cascade_sim._kernels.cache_dir` (beside the
compiled kernels and the fits): an entry header (magic, payload length, SHA-256 of the payload)
and the shared library.  An entry whose header, length or checksum does not match (a partial or
corrupted file) is a miss: the binary is compiled again and the entry replaced.  Entries are
written through :func:`cascade_sim.io_utils.atomic_path` (temporary file and rename), so two
processes (pytest-xdist workers) building the same key at once each write a whole entry and the
last rename wins.

Size: at most ``CASCADE_SIM_CACHE_MAX_MB`` (default 256 MB) of binaries; after each store the
least recently used go first (:mod:`cascade_sim.cachelimit`; a hit counts as a use).

Off switch: ``CASCADE_SIM_NO_FMU_CACHE=1`` in the environment, or ``cache=False`` to
:func:`cascade_sim.fmu.compile_binary`: every export then compiles (as before the cache).
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import struct
import subprocess
import sys
from pathlib import Path

from .. import cachelimit
from .._kernels import cache_dir
from ..io_utils import atomic_path, file_mode

__all__ = ["ENV_OFF", "enabled", "binary_cache_dir", "binary_key", "load", "store"]

#: environment variable that turns the cache off ("1", "true", "yes", "on")
ENV_OFF = "CASCADE_SIM_NO_FMU_CACHE"
_FORMAT = b"cascade_sim fmu binary cache 1\0"
_ENTRY_MAGIC = b"CSFMUBIN"
_HEADER = struct.Struct("<8sQ32s")  # magic, payload length, sha256(payload)
_VERSIONS: dict[tuple[str, int], bytes | None] = {}


def enabled(cache: bool | None = None) -> bool:
    """Whether compiled binaries are cached.

    Parameters
    ----------
    cache : bool, optional
        An explicit choice (``compile_binary(cache=...)``); None: on unless
        ``$CASCADE_SIM_NO_FMU_CACHE`` is ``1``, ``true``, ``yes`` or ``on``.

    Returns
    -------
    bool

    Raises
    ------
    OptionError
        The cache is on and ``$CASCADE_SIM_CACHE_MAX_MB`` is not a positive number
        (:func:`cascade_sim.cachelimit.max_bytes`): refused before anything is compiled.
    """
    on = bool(cache) if cache is not None else (
        os.environ.get(ENV_OFF, "").strip().lower() not in ("1", "true", "yes", "on"))
    if on:
        cachelimit.max_bytes()
    return on


def binary_cache_dir() -> Path:
    """``fmu/`` in the kernels' cache folder (``$CASCADE_SIM_CACHE``, else the user cache).

    Returns
    -------
    pathlib.Path
    """
    return cache_dir() / "fmu"


def _compiler_version(compiler: str) -> bytes | None:
    """``<compiler> --version`` (stdout and stderr), memoised per resolved path and mtime; None
    if it cannot be run (then nothing is cached: the compiler is not identified)."""
    exe = shutil.which(compiler) or compiler
    try:
        stamp = os.stat(exe).st_mtime_ns
    except OSError:
        return None
    key = (os.path.realpath(exe), stamp)
    if key not in _VERSIONS:
        try:
            res = subprocess.run([compiler, "--version"], capture_output=True, timeout=60)
            _VERSIONS[key] = res.stdout + b"\0" + res.stderr if res.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            _VERSIONS[key] = None
    return _VERSIONS[key]


def binary_key(sources: Path, fmi_version: str, compiler: str, cflags, platform_dir: str,
               extension: str) -> str | None:
    """The cache key of the binary compiled from ``sources``.

    Parameters
    ----------
    sources : pathlib.Path
        The FMU's ``sources/`` folder (its ``.c`` and ``.h`` files are hashed, sorted by name).
    fmi_version : {"2.0", "3.0"}
    compiler : str
        The compiler command (hashed with its ``--version`` output).
    cflags : sequence of str
    platform_dir, extension : str
        The ``binaries/`` subdirectory and the shared library's extension.

    Returns
    -------
    str or None
        64 hex digits, or None when the compiler's version cannot be read (not cached).
    """
    version = _compiler_version(compiler)
    if version is None:
        return None
    h = hashlib.sha256(_FORMAT)
    for f in sorted(p for p in Path(sources).iterdir() if p.is_file() and p.suffix in (".c", ".h")):
        data = f.read_bytes()
        h.update(f.name.encode() + b"\0" + struct.pack("<Q", len(data)) + data)
    for part in (fmi_version, compiler, *map(str, cflags), sys.platform, platform.machine(), platform_dir,
                 extension):
        h.update(part.encode() + b"\0")
    h.update(version)
    return h.hexdigest()


def _entry(key: str) -> Path:
    return binary_cache_dir() / f"fmu-{key[:40]}.bin"


def load(key: str, target: Path) -> bool:
    """Write the cached binary of ``key`` to ``target``; False (nothing written) on a miss.

    A missing entry, or one whose magic, length or SHA-256 does not match its payload (partial
    or corrupted), is a miss.

    Parameters
    ----------
    key : str
        From :func:`binary_key`.
    target : pathlib.Path
        The shared library to write.

    Returns
    -------
    bool
    """
    try:
        blob = _entry(key).read_bytes()
    except OSError:
        return False
    if len(blob) < _HEADER.size:
        return False
    magic, n, digest = _HEADER.unpack_from(blob)
    payload = blob[_HEADER.size:]
    if magic != _ENTRY_MAGIC or n != len(payload) or n == 0 or hashlib.sha256(payload).digest() != digest:
        return False
    with atomic_path(target, suffix=target.suffix) as tmp:
        tmp.write_bytes(payload)
    cachelimit.touch(_entry(key))  # least recently used goes first (cachelimit.prune)
    mode = file_mode()
    os.chmod(target, mode | (mode & 0o444) >> 2)  # executable where readable, as the linker writes it
    return True


def store(key: str, library: Path) -> None:
    """Store the compiled ``library`` under ``key`` (temporary file and rename).  A cache folder
    that cannot be written is not an error: the export has its binary either way.

    Parameters
    ----------
    key : str
        From :func:`binary_key`.
    library : pathlib.Path
        The shared library just compiled.
    """
    payload = library.read_bytes()
    try:
        with atomic_path(_entry(key), suffix=".part") as tmp:
            tmp.write_bytes(_HEADER.pack(_ENTRY_MAGIC, len(payload), hashlib.sha256(payload).digest()) + payload)
    except OSError:
        return
    cachelimit.prune(binary_cache_dir(), "fmu-*.bin", keep=_entry(key))
