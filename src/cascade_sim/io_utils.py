"""Small shared helpers for writing results: atomic files, strict JSON, result folders,
output-path checks, a progress bar.

Temporary files and folders are created next to their target (same file system, so the
final ``os.replace`` is atomic) with the prefix :data:`TMP_PREFIX` and the writer's process
id; they are removed on every exit path Python sees (exceptions, Ctrl-C), and a SIGKILL's
leftovers are removed by the next writer into the same folder (:func:`clean_stale`).  Files
get the usual mode (0666 masked by the umask, 0644 typically), not ``mkstemp``'s 0600.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from .errors import ModelError, OptionError

#: prefix of every temporary file or folder cascade_sim creates next to its outputs
TMP_PREFIX = ".cascade-tmp-"

#: the extensions of a coefficient table (``cascade-sim aero --out``, :func:`cascade_sim.aero.table.read_table`)
TABLE_SUFFIXES = (".csv", ".json")


def _tmp_prefix(name: str = "") -> str:
    return f"{TMP_PREFIX}{os.getpid()}-{name[:100]}"


def file_mode() -> int:
    """The mode a new file gets from ``open()``: 0666 masked by the process umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(folder: Path | str) -> list[Path]:
    """Remove temporaries (:data:`TMP_PREFIX`) left in ``folder`` by processes that no
    longer run (a SIGKILL cannot be caught); returns what was removed."""
    folder = Path(folder)
    removed = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for p in entries:
        if not p.name.startswith(TMP_PREFIX):
            continue
        pid_text = p.name[len(TMP_PREFIX):].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid() or _pid_alive(int(pid_text)):
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                p.unlink()
        removed.append(p)
    return removed


@contextmanager
def atomic_path(path: Path | str, suffix: str = ".tmp") -> Iterator[Path]:
    """The one atomic writer: a temporary path in the folder of ``path`` to write to; when
    the block ends without error the temporary file gets the usual mode and is renamed over
    ``path`` (:func:`os.replace`), on any error (or interrupt) it is removed and ``path`` is
    left as it was.

    Parameters
    ----------
    path : path-like
        The file to produce; its folder is created if missing.
    suffix : str
        Ending of the temporary file's name (``".npz"`` for :func:`numpy.savez`, which
        appends it otherwise).

    Returns
    -------
    contextmanager of pathlib.Path
        The temporary file (created empty) to write.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=_tmp_prefix(), suffix=suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_atomic(path: Path | str, text: str | bytes) -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_path` (temporary file, fsync, rename),
    so that no reader ever sees a half-written file; the file gets the usual mode.

    Parameters
    ----------
    path : path-like
        The file to write.
    text : str or bytes
        The content (str is written as UTF-8, newlines as given).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    data = text.encode("utf-8") if isinstance(text, str) else text
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def _strict(o: Any, why: list[str], where: str = "") -> Any:
    """Convert to plain JSON types; NaN and ±inf become null (noted in ``why``)."""
    if isinstance(o, dict):
        return {str(k): _strict(v, why, f"{where}.{k}" if where else str(k)) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_strict(v, why, f"{where}[{i}]") for i, v in enumerate(o)]
    if isinstance(o, np.ndarray):
        return _strict(o.tolist(), why, where)
    if isinstance(o, (np.bool_, bool)):
        return bool(o)
    if isinstance(o, (np.integer, int)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        x = float(o)
        if not math.isfinite(x):
            why.append(where)
            return None
        return x
    if isinstance(o, (complex, np.complexfloating)):
        return [_strict(o.real, why, where + ".re"), _strict(o.imag, why, where + ".im")]
    if o is None or isinstance(o, str):
        return o
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def to_strict_json(data: dict) -> str:
    """Indented JSON that every parser reads (RFC 8259: no NaN or Infinity).

    Non-finite numbers are written as ``null``; the keys where that happened are listed
    under ``"null_means_not_finite"`` so that a reader knows a null is "no finite value"
    (e.g. a growth rate of a record with too few peaks), not a missing entry.
    """
    why: list[str] = []
    out = _strict(data, why)
    if why and isinstance(out, dict):
        out["null_means_not_finite"] = why[:1000]
    return json.dumps(out, indent=2, allow_nan=False) + "\n"


def write_json(path: Path | str, data: dict | str, option: str = "path") -> Path:
    """Write ``data`` as strict, indented JSON, atomically: the one JSON result writer
    (``Result.to_json(path)``, the command line's ``--json``).

    The path is checked first as the command line checks its outputs
    (:func:`check_output_file`: a missing parent folder is refused, not created; a folder,
    a special file system, a name too long are refused), then written through
    :func:`atomic_path` (a reader never sees a half-written file; the temporary is removed
    on failure).  Numpy arrays and scalars are allowed; NaN/inf are written as null
    (:func:`to_strict_json`).

    Parameters
    ----------
    path : path-like
        The file to write.
    data : dict or str
        The JSON-ready fields, or their text already made by :func:`to_strict_json`.
    option : str
        How the path is named in an error (``"--json"`` on the command line).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OptionError
        The path cannot be written as a file.
    """
    text = data if isinstance(data, str) else to_strict_json(data)
    return write_atomic(check_output_file(path, option), text)


# ---------------------------------------------------------------------------- text inputs
#: byte-order marks of encodings we refuse (UTF-8's own BOM is accepted and dropped)
_BOMS = ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"), (b"\xff\xfe", "UTF-16"),
         (b"\xfe\xff", "UTF-16"))


def read_text(path: str | os.PathLike, what: str = "file", error: type | None = None,
              key: str | None = None) -> str:
    """The one reader of every text input (model and scenario TOML, CSV tables, modes,
    stations, cyclic modes, measured blade values): UTF-8, with or without a byte-order mark.

    Any other encoding (UTF-16/32 by their BOM, Latin-1 and the like by the first byte that
    is not UTF-8), a NUL byte or an unreadable file raises ``error`` (default
    :class:`~cascade_sim.errors.ModelError`) naming the file, the line and what was expected.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is, for the message ("modes file", "station table"...).
    error : type, optional
        The exception class; built as ``error(message, file=...)`` for ModelError,
        ``error(f"{file}: {message}")`` otherwise.
    key : str, optional
        The model-file key that named this file (a ModelError then reads ``FILE: [KEY] ...``).

    Returns
    -------
    str
        The text, the BOM removed, newlines as in the file.
    """
    error = error or ModelError
    shown = str(path)

    def fail(msg: str):
        if issubclass(error, ModelError):
            return error(msg, file=shown, key=key)
        return error(f"{shown}: {msg}")

    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise fail(f"cannot read {what}: {exc.strerror or exc}") from None
    for bom, name in _BOMS:
        if data.startswith(bom):
            raise fail(f"line 1: the {what} is {name} text; expected UTF-8 (with or without a BOM): "
                       "save it as UTF-8")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise fail(f"line {line}: byte 0x{data[exc.start]:02x} is not UTF-8 (the {what} must be UTF-8 text, "
                   "with or without a BOM; Latin-1/Windows-1252 files must be converted)") from None
    if "\x00" in text:
        line = text[:text.index("\x00")].count("\n") + 1
        raise fail(f"line {line}: a NUL byte (the {what} must be UTF-8 text, not binary)")
    return text


def _input_error(error: type, file: str, key: str | None, message: str, column: str | None = None):
    """``error`` naming the file, the model key (a ModelError) and the column: ModelError reads
    ``FILE: [KEY] line L: column 'C': ...``, another class ``FILE: [C] line L: ...``."""
    if issubclass(error, ModelError):
        if column not in (None, ""):
            line, sep, rest = message.partition(": ")
            message = f"{line}: column {column!r}: {rest}" if sep and line.startswith("line") else \
                f"column {column!r}: {message}"
        return error(message, file=file, key=key)
    col = f"[{column}] " if column not in (None, "") else ""
    return error(f"{file}: {col}{message}")


@dataclass
class CsvTable:
    """A CSV table as read by :func:`read_csv`: metadata, header and numbered rows of cells.

    Attributes
    ----------
    file : str
        The file's name (as given), for messages.
    meta : dict of str to str
        The ``# key = value`` lines above the header (metadata-style files only).
    header : list of str or None
        The column names (None: a metadata-style file without a header line).
    header_line : int
        Its line number (1-based; 0 without a header).
    lines : list of int
        The line number of each row.
    rows : list of list of str
        The cells of each row, stripped, each row as wide as the header.
    """

    file: str
    meta: dict
    header: list | None
    header_line: int
    lines: list
    rows: list
    error: type = field(default=ModelError, repr=False)
    key: str | None = None

    def fail(self, message: str, column: str | None = None) -> Exception:
        """The error (of the reader's class) for ``message`` about this file and ``column``."""
        return _input_error(self.error, self.file, self.key, message, column)

    def values(self, finite: bool = False) -> np.ndarray:
        """The cells as floats, shape (rows, columns); the first cell that is not a decimal
        number (or, with ``finite``, not finite) raises, naming its line, column and value."""
        strs = np.array(self.rows, dtype=str).reshape(len(self.rows), len(self.header or ()))
        try:
            vals = strs.astype(float)
        except ValueError:
            vals = None
        for i, row in enumerate(self.rows if vals is None else ()):  # error path only
            for j, c in enumerate(row):
                try:
                    float(c)
                except ValueError:
                    raise self.fail(f"line {self.lines[i]}: value {c[:40]!r} is not a number; expected a "
                                    "decimal number", self.header[j]) from None
        bad = ~np.isfinite(vals) if finite else np.zeros(vals.shape, bool)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise self.fail(f"line {self.lines[i]}: value {self.rows[i][j]!r} is not finite; expected a finite "
                            "number", self.header[j])
        return vals


def read_csv(path: str | os.PathLike, what: str = "CSV table", error: type | None = None, *,
             key: str | None = None, text: str | None = None, metadata_keys: tuple | None = None,
             rows_expected: str = "one row per entry") -> CsvTable:
    """The one CSV reader of every table input (modes, stations, cyclic and sector modes,
    aerodynamic and modal coefficient tables, measured blade values).

    Two comment styles.  Plain (``metadata_keys`` None): ``#`` starts a comment anywhere (whole
    line or trailing).  Metadata (a tuple of keys): ``# key = value`` lines only above the
    header, each key of ``metadata_keys`` once; any other comment is an error.  Blank lines
    are skipped.  The first other line is the header (column names); every later line is a
    row of exactly as many cells.  Errors (``error``, default
    :class:`~cascade_sim.errors.ModelError`) name the file, the line, the column when there is
    one, the value and what was expected.

    Parameters
    ----------
    path : path-like
        The file (read by :func:`read_text`: UTF-8, with or without a BOM).
    what : str
        What the file is, for messages ("modal table", "CSV table").
    error : type, optional
        The exception class (ModelError: built with ``file`` and ``key``).
    key : str, optional
        The model key that named the file.
    text : str, optional
        The file's text, already read.
    metadata_keys : tuple of str, optional
        The metadata style and its keys.
    rows_expected : str
        What the rows are, for the message of a table without rows.

    Returns
    -------
    CsvTable
        Call :meth:`CsvTable.values` for the numbers.
    """
    error = error or ModelError
    shown = str(path)
    text = read_text(path, what, error, key) if text is None else text

    def fail(msg: str, column: str | None = None):
        return _input_error(error, shown, key, msg, column)

    meta: dict[str, str] = {}
    header: list[str] | None = None
    header_line, lines, rows = 0, [], []
    for num, raw in enumerate(text.splitlines(), start=1):
        line = (raw.split("#", 1)[0] if metadata_keys is None else raw).strip()
        if not line:
            continue
        if line.startswith("#"):
            content = line[1:].strip()
            if header is not None:
                raise fail(f"line {num}: comment after the column header; expected '# key = value' lines "
                           "only at the top of the file")
            if not content:
                continue
            if "=" not in content:
                raise fail(f"line {num}: {raw!r} is not a '# key = value' metadata line; expected one of "
                           f"the keys {metadata_keys}")
            name, value = (c.strip() for c in content.split("=", 1))
            if name not in metadata_keys:
                raise fail(f"line {num}: unknown metadata key {name!r}; expected one of {metadata_keys}", name)
            if name in meta:
                raise fail(f"line {num}: metadata key given twice", name)
            meta[name] = value
        elif header is None:
            header, header_line = [c.strip() for c in line.split(",")], num
        else:
            cells = [c.strip() for c in line.split(",")]
            if len(cells) != len(header):
                raise fail(f"line {num}: {len(cells)} values, expected {len(header)} (one per column of the "
                           f"header, line {header_line})")
            lines.append(num)
            rows.append(cells)
    if header is None and metadata_keys is None:
        raise fail(f"the {what} is empty (no header line and no rows); expected a header line of column "
                   f"names and {rows_expected}")
    if header is not None and not rows:
        raise fail(f"the {what} has a header line but no data rows (header: line {header_line}); expected "
                   f"{rows_expected}")
    return CsvTable(shown, meta, header, header_line, lines, rows, error, key)


# ---------------------------------------------------------------------------- output paths
def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        if p.is_symlink():  # a dangling link
            return p
        p = p.parent
    return p


#: file systems no result is written to: kernel interfaces (their "files" are not storage)
SPECIAL_FILESYSTEMS = frozenset({
    "proc", "sysfs", "devtmpfs", "devpts", "cgroup", "cgroup2", "debugfs", "tracefs", "securityfs",
    "pstore", "bpf", "configfs", "fusectl", "mqueue", "hugetlbfs", "binfmt_misc", "efivarfs", "autofs",
    "rpc_pipefs", "nsfs"})
#: where those are mounted when the mount table cannot be read
_SPECIAL_PREFIXES = ("/proc", "/sys", "/dev")


def filesystem_type(path: str | os.PathLike) -> str | None:
    """The type of the file system holding ``path`` (an existing path), from the mount table
    (``/proc/self/mountinfo``, Linux), or None where there is none."""
    real = os.path.realpath(path)
    best, kind = "", None
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                left, _, right = line.partition(" - ")
                fields = left.split()
                if len(fields) < 5 or not right:
                    continue
                mnt = fields[4].replace("\\040", " ")
                inside = real == mnt or real.startswith(mnt.rstrip("/") + "/")
                if inside and len(mnt) >= len(best):
                    best, kind = mnt, right.split()[0]
    except OSError:
        return None
    return kind


def _check_not_special(base: Path, option: str, shown: str) -> None:
    kind = filesystem_type(base)
    real = os.path.realpath(base)
    special = kind in SPECIAL_FILESYSTEMS if kind is not None else \
        any(real == p or real.startswith(p + "/") for p in _SPECIAL_PREFIXES)
    if special:
        raise OptionError(f"{option}: {shown!r} is on a special file system ({kind or real}: a kernel "
                          "interface, not storage); expected a path on a disk")


def check_output_file(path: str | os.PathLike, option: str) -> Path:
    """Check, before any work, that ``path`` can be written as a file (:class:`OptionError`).

    Refused: a folder, a name over 215 bytes, a parent folder that does not exist (it is not
    created: a typo in a path should not make folders), is a file or cannot be written, and
    special file systems (``/proc``, ``/sys``, ``/dev``: :data:`SPECIAL_FILESYSTEMS`).
    """
    p = Path(path)
    if "\x00" in str(path):
        raise OptionError(f"{option}: the path contains a NUL character")
    if p.is_dir():
        raise OptionError(f"{option}: {str(path)!r} is a folder; expected a file name")
    if len(p.name.encode("utf-8", "surrogateescape")) > 255 - 40:
        raise OptionError(f"{option}: the file name is longer than {255 - 40} bytes")
    _check_parent_folder(p.parent, option, str(path))
    if not p.parent.exists() and not p.parent.is_symlink():
        raise OptionError(f"{option}: the folder {str(p.parent)!r} does not exist (missing folders are not "
                          "created; create it first)")
    return p


def check_suffix(path: str | os.PathLike, option: str, suffixes: tuple[str, ...], what: str) -> str:
    """The extension of ``path`` (lower case) if it is one of ``suffixes``, else an
    :class:`OptionError` naming the option, the value and the extensions accepted.

    Parameters
    ----------
    path : path-like
        The output file asked for.
    option : str
        The option it came from (``"--out"``).
    suffixes : tuple of str
        The extensions accepted, with their dot (``(".csv", ".json")``).
    what : str
        What the extension selects, for the message (``"the table's format"``).

    Returns
    -------
    str
        The extension, lower case: the format to write.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in suffixes:
        got = f"the extension {Path(path).suffix!r}" if Path(path).suffix else "no extension"
        raise OptionError(f"{option}: {str(path)!r} has {got}; expected {' or '.join(suffixes)} ({what})")
    return suffix


def check_output_dir(path: str | os.PathLike, option: str) -> Path:
    """Check, before any work, that ``path`` is or can become a writable folder.

    The folder itself is created when missing (``--out out``), but not its parents: a
    missing parent is refused like a missing folder of a file (:func:`check_output_file`).
    """
    p = Path(path)
    if "\x00" in str(path):
        raise OptionError(f"{option}: the path contains a NUL character")
    if p.exists() and not p.is_dir():
        raise OptionError(f"{option}: {str(path)!r} exists and is not a folder; expected a folder")
    _check_parent_folder(p, option, str(path))
    parent = p.absolute().parent
    if not p.exists() and not parent.exists():
        raise OptionError(f"{option}: the folder {str(parent)!r} does not exist (only the last folder of "
                          "an output path is created; create the others first)")
    return p


def _check_parent_folder(folder: Path, option: str, shown: str) -> None:
    for part in folder.parts:
        if len(part.encode("utf-8", "surrogateescape")) > 255:
            raise OptionError(f"{option}: a folder name in {shown[:60]!r}... is longer than 255 bytes")
    base = _nearest_existing(folder)
    if base.exists() and not base.is_dir():
        raise OptionError(f"{option}: {str(base)!r} (in {shown!r}) is a file, not a folder")
    if base.exists():
        _check_not_special(base, option, shown)
    if base.exists() and not os.access(base, os.W_OK | os.X_OK):
        raise OptionError(f"{option}: cannot write in {str(base)!r} (permission denied)")


# ---------------------------------------------------------------------------- result folders
def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class ResultFolder:
    """One consistent set of result files in a folder, the summary (the manifest) last.

    Files are written into a staging folder ``OUT/.cascade-tmp-<pid>-<random>`` (same file
    system).  :meth:`publish` then (1) replaces the previous run's summary by one saying
    ``"complete": false`` (the folder is being rewritten); (2) renames every new file into
    place; (3) removes the files the previous summary named that this run did not write
    again; (4) writes the new summary, ``"complete": true``, which lists every file with its
    size and SHA-256.  A summary with ``"complete": true`` therefore describes exactly the
    files beside it; a run killed during (2)-(3) leaves ``"complete": false``; a run killed
    before (1) leaves the previous set untouched.  The staging folder is removed on every
    exit path Python sees; a SIGKILL's is removed by the next run into the folder.

    Use as a context manager::

        with ResultFolder(out, f"{stem}_summary.json") as rf:
            write(rf.path(f"{stem}.csv"))
            rf.publish(summary_dict)
    """

    def __init__(self, out: Path | str, summary_name: str):
        self.out = Path(out)
        self.summary_name = summary_name
        self.stage: Path | None = None

    def __enter__(self) -> "ResultFolder":
        self.out.mkdir(parents=True, exist_ok=True)
        clean_stale(self.out)
        self.stage = Path(tempfile.mkdtemp(prefix=_tmp_prefix() + "-", dir=self.out))
        return self

    def __exit__(self, et, ev, tb) -> None:
        if self.stage is not None:
            shutil.rmtree(self.stage, ignore_errors=True)
            self.stage = None

    def _stage(self) -> Path:
        if self.stage is None:
            raise RuntimeError("ResultFolder is used outside its 'with' block")
        return self.stage

    def path(self, name: str) -> Path:
        """Where to write the result file ``name`` (inside the staging folder)."""
        return self._stage() / name

    def _previous_files(self) -> list[str]:
        try:
            old = json.loads((self.out / self.summary_name).read_text(encoding="utf-8"))
            return [str(n) for n in old.get("manifest", {})]
        except (OSError, ValueError, AttributeError):
            return []

    def publish(self, summary: dict) -> list[Path]:
        """Move the staged files into the folder and write ``summary`` (plus its manifest) last."""
        mode = file_mode()
        staged = sorted(p for p in self._stage().iterdir() if p.is_file() and not p.name.startswith(TMP_PREFIX))
        manifest = {}
        for p in staged:
            os.chmod(p, mode)
            manifest[p.name] = {"bytes": p.stat().st_size, "sha256": sha256(p)}
        previous = self._previous_files()
        summary_path = self.out / self.summary_name
        write_atomic(summary_path, to_strict_json({
            "complete": False, "manifest": manifest,
            "note": "a run was replacing the files of this folder when it stopped: they may mix two "
                    "runs; run it again"}))
        final = []
        for p in staged:
            target = self.out / p.name
            os.replace(p, target)
            final.append(target)
        for name in previous:
            if name not in manifest and Path(name).name == name and name != self.summary_name:
                with contextlib.suppress(OSError):
                    (self.out / name).unlink()
        data = {"complete": True, **summary}
        data["manifest"] = manifest
        data["files"] = [str(p) for p in final]
        write_atomic(summary_path, to_strict_json(data))
        return final


def printer(quiet: bool):
    """``print``, or a function that prints nothing when ``quiet`` (the commands' ``--quiet``)."""
    return (lambda *args, **kwargs: None) if quiet else print


#: a step whose estimated duration exceeds this many seconds says so before it starts
ANNOUNCE_SECONDS = 10.0
_EIG_CALIBRATION: list[float] = []


def dense_eig_seconds(n: int) -> float:
    """Estimated time (s) of one dense complex eigenvalue problem of size n on this machine:
    a 192 × 192 problem is timed once per process (best of 3, ~30 ms) and scaled as n³
    (LAPACK's zgeev)."""
    import time

    if not _EIG_CALIBRATION:
        rng = np.random.default_rng(0)
        np.linalg.eig(rng.standard_normal((32, 32)) * (1 + 1j))  # LAPACK's first call pays its set-up
        a = rng.standard_normal((192, 192)) * (1 + 1j)
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            np.linalg.eig(a)
            best = min(best, time.perf_counter() - t0)
        _EIG_CALIBRATION.append(max(best, 1e-4))
    return _EIG_CALIBRATION[0] * (n / 192.0) ** 3


def announce(label: str, seconds: float, quiet: bool = False) -> bool:
    """Print ``label: about N s (estimated)`` on stderr when the estimate exceeds
    :data:`ANNOUNCE_SECONDS` (and not ``quiet``); returns whether it did."""
    if quiet or not seconds > ANNOUNCE_SECONDS:
        return False
    shown = f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"
    sys.stderr.write(f"{label}: about {shown} (estimated)\n")
    sys.stderr.flush()
    return True


def progress_bar(label: str, quiet: bool = False) -> Callable[[int, int], None] | None:
    """A callable ``show(i, n)`` drawing a one-line progress bar on stderr with the time
    left (from the rate so far), or None when ``quiet`` or stderr is not a terminal."""
    if quiet or not sys.stderr.isatty():
        return None
    import time

    t0 = time.perf_counter()

    def show(i: int, n: int) -> None:
        width = 30
        done = int(width * i / max(n, 1))
        elapsed = time.perf_counter() - t0
        left = ""
        if 0 < i < n and elapsed > 1.0:
            left = f"  about {elapsed * (n - i) / i:.0f} s left"
        sys.stderr.write(f"\r{label} [{'#' * done}{'.' * (width - done)}] {100 * i / max(n, 1):5.1f}%{left}   ")
        if i >= n:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
