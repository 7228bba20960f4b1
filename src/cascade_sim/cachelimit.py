"""The size limit of the on-disk caches (fits, FMU binaries): least recently used out first.

The fit cache (:mod:`cascade_sim.fitcache`) keys every fit by the bytes of the installed
package, so each upgrade leaves the fits of the one before behind; the FMU binary cache
(:mod:`cascade_sim.fmu.bincache`) keeps one binary per model and compiler.  Neither would
ever shrink.  After every store, :func:`prune` removes the least recently used entries of
that cache's folder until the folder's entries total at most :func:`max_bytes`; a hit
refreshes its entry's modification time (:func:`touch`), so "least recently used" is the
oldest modification time.  The entry just written is never removed, even when it alone
is over the limit.

Limit: ``CASCADE_SIM_CACHE_MAX_MB`` (megabytes, 10⁶ bytes, per cache folder; default
:data:`DEFAULT_MAX_MB`).  A value that is not a positive finite number is an
:class:`~cascade_sim.errors.OptionError` naming the variable, its value and what is
expected (the command line exits 2); it is read before a fit starts, not after.
Concurrent runs are safe: an entry another process removed first is skipped.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from .errors import OptionError

__all__ = ["ENV_MAX", "DEFAULT_MAX_MB", "max_bytes", "prune", "touch"]

#: environment variable with the limit per cache folder, in megabytes (10⁶ bytes)
ENV_MAX = "CASCADE_SIM_CACHE_MAX_MB"
#: the default limit per folder: about a hundred fan14-sized fits (one is 0.85 MB), or every
#: fit of a few sessions' work on the shipped models
DEFAULT_MAX_MB = 256.0


def max_bytes() -> int:
    """The size limit of one cache folder, in bytes, from :data:`ENV_MAX`.

    Returns
    -------
    int
        ``round(MB × 10⁶)``, MB the variable's value (default :data:`DEFAULT_MAX_MB`).

    Raises
    ------
    OptionError
        The variable is set to something other than a positive finite number.
    """
    text = os.environ.get(ENV_MAX)
    if text is None or not text.strip():
        return int(DEFAULT_MAX_MB * 1e6)
    try:
        mb = float(text)
    except ValueError:
        mb = math.nan
    if not (math.isfinite(mb) and mb > 0):
        raise OptionError(f"environment variable {ENV_MAX} = {text!r}: expected a positive number of "
                          f"megabytes (the size limit of each cache folder; default {DEFAULT_MAX_MB:g}); "
                          f"to turn a cache off use CASCADE_SIM_NO_FIT_CACHE=1 or CASCADE_SIM_NO_FMU_CACHE=1")
    return max(1, int(round(mb * 1e6)))


def touch(path: Path) -> None:
    """Mark ``path`` as just used (its modification time set to now); a file that cannot be
    touched (removed meanwhile, read-only folder) is left as it is.

    Parameters
    ----------
    path : pathlib.Path
        A cache entry that was just read.
    """
    try:
        os.utime(path)
    except OSError:
        pass


def prune(folder: Path, pattern: str, keep: Path | None = None, limit: int | None = None) -> list[Path]:
    """Remove the least recently used entries of ``folder`` until they total at most ``limit``.

    With entries e₁ … e_m matching ``pattern``, sorted by modification time t(e₁) ≤ … ≤ t(e_m),
    removes e₁, e₂, … (skipping ``keep``) while Σ size(e) over those left > ``limit``.

    Parameters
    ----------
    folder : pathlib.Path
        The cache folder (a missing folder holds nothing).
    pattern : str
        Glob of the entries (``"*.npz"``, ``"fmu-*.bin"``): nothing else in the folder is
        counted or removed.
    keep : pathlib.Path, optional
        The entry just stored: never removed.
    limit : int, optional
        Bytes; default :func:`max_bytes`.

    Returns
    -------
    list of pathlib.Path
        The entries removed, oldest first.
    """
    limit = max_bytes() if limit is None else int(limit)
    entries = []
    try:
        for p in folder.glob(pattern):
            try:
                st = p.stat()
            except OSError:
                continue  # removed by another run meanwhile
            entries.append((st.st_mtime, p.name, st.st_size, p))
    except OSError:
        return []
    total = sum(e[2] for e in entries)
    removed: list[Path] = []
    keep_name = None if keep is None else Path(keep).name
    for _, name, size, p in sorted(entries):
        if total <= limit:
            break
        if name == keep_name:
            continue
        try:
            p.unlink()
        except FileNotFoundError:
            pass  # another run removed it first: it is gone either way
        except OSError:
            continue  # cannot remove (permissions): still there, still counted
        total -= size
        removed.append(p)
    return removed
