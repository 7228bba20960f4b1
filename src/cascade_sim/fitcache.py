"""Cache of aerodynamic fits, keyed by a content hash of what goes into them.

A rational fit of a rotor's aerodynamics (:func:`cascade_sim.statespace.fit_rotor_aero`, any
method family) depends only on the rotor (structure, flow, mistuning), the aerodynamic source
(its parameters or its table) and the fit options.  :func:`cached` wraps the one function that
every fit goes through, so that a second ``run``, ``export-fmu`` or API call on the same inputs
loads the stored fit instead of fitting again.

Key: SHA-256 of

* the fitting code: the bytes of every module of the installed ``cascade_sim`` package (a
  changed line anywhere invalidates every stored fit; no stale result after an upgrade),
* the rotor and the source: their pickled attributes, sorted by name, less the evaluation
  caches an operator fills as it is used (``_geom_cache``, ``error_estimate``, ``last_upwash``),
  with the source's class; a table source carries its data, so an edited table is a new key,
* the fit function's arguments (name, value) after the rotor and source.

Store: one ``.npz`` per key in ``fits/`` under :func:`cascade_sim._kernels.cache_dir` (beside
the compiled kernels), no pickle (docs/design.md: nothing is unpickled, even our own output):
the arrays of the fit as ``.npy`` members, read with ``allow_pickle=False``, and its structure
(the fit's dataclasses, dicts, lists, tuples, numbers, strings) as one JSON member that names
each array by its index.  Only classes of ``cascade_sim`` are rebuilt from it (fields restored
as stored, no ``__init__`` run), and only warning classes (of ``cascade_sim``, ``builtins``,
numpy or scipy); anything else in a stored file makes it a miss.  An array the fit holds twice is stored
once and comes back as one object.  Written through :func:`cascade_sim.io_utils.atomic_path`
(temporary file and rename: concurrent runs are safe).  The warnings the fit raised are stored
with it and raised again on every load, so a cached fit warns as the fit did.  The result is the
same object, bit for bit (docs/fit_cache.md).

Size: at most ``CASCADE_SIM_CACHE_MAX_MB`` (default 256 MB) of fits; after each store the
least recently used go first (:mod:`cascade_sim.cachelimit`; a hit counts as a use).

Off switch: ``CASCADE_SIM_NO_FIT_CACHE=1`` in the environment, ``cache=False`` to the wrapped
function, or the :func:`disabled` context.  Inputs that cannot be pickled (to hash them; a
hash, nothing is loaded from it) are fitted uncached, and so is a result holding something
the JSON structure cannot hold (a function, an object of another package).  A corrupt or
unreadable entry is ignored (and overwritten).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import json
import os
import pickle
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import cachelimit
from ._kernels import cache_dir
from .io_utils import atomic_path

__all__ = ["cached", "cache_key", "fit_cache_dir", "enabled", "disabled", "clear", "ENV_OFF"]

#: environment variable that turns the cache off ("1", "true", "yes")
ENV_OFF = "CASCADE_SIM_NO_FIT_CACHE"
_VOLATILE = frozenset({"_geom_cache", "error_estimate", "last_upwash"})
_state = {"disabled": False, "code": None}
_FORMAT = b"cascade_sim fit cache 2\0"  # in the key; 2: npz + JSON (1 was a pickle)
_SUFFIX = ".npz"
#: where a stored warning class may come from (an object class: cascade_sim only)
_WARNING_MODULES = ("cascade_sim", "builtins", "numpy", "scipy")


def fit_cache_dir() -> Path:
    """``fits/`` in the kernels' cache folder (``$CASCADE_SIM_CACHE``, else the user cache), or
    ``$CASCADE_SIM_FIT_CACHE_DIR`` if set (the test suite keeps its fits apart)."""
    env = os.environ.get("CASCADE_SIM_FIT_CACHE_DIR")
    if env:
        return Path(env)
    return cache_dir() / "fits"


def enabled() -> bool:
    """False when the environment variable or :func:`disabled` turns the cache off."""
    if _state["disabled"]:
        return False
    return os.environ.get(ENV_OFF, "").strip().lower() not in ("1", "true", "yes", "on")


@contextmanager
def disabled():
    """Within this block every fit is computed (nothing read or written)."""
    old = _state["disabled"]
    _state["disabled"] = True
    try:
        yield
    finally:
        _state["disabled"] = old


def clear() -> int:
    """Delete every stored fit; returns how many were removed."""
    n = 0
    d = fit_cache_dir()
    if d.is_dir():
        for p in d.glob(f"*{_SUFFIX}"):
            try:
                p.unlink()
                n += 1
            except OSError:
                pass
    return n


def _code_digest() -> bytes:
    if _state["code"] is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes())
        _state["code"] = h.digest()
    return _state["code"]


def _content(obj: Any) -> bytes:
    """Pickled attributes of ``obj`` (sorted, volatile caches left out), with its class."""
    attrs = getattr(obj, "__dict__", None)
    cls = f"{type(obj).__module__}.{type(obj).__qualname__}".encode()
    if attrs is None:
        return cls + b"\0" + pickle.dumps(obj, protocol=4)
    items = sorted((k, v) for k, v in attrs.items() if k not in _VOLATILE)
    return cls + b"\0" + pickle.dumps(items, protocol=4)


def cache_key(rotor: Any, source: Any, args: tuple, kwargs: dict) -> str | None:
    """Hex SHA-256 of the fit's inputs (module docstring), or None if they cannot be pickled."""
    h = hashlib.sha256(_FORMAT + _code_digest())
    try:
        h.update(_content(rotor))
        h.update(_content(source))
        h.update(pickle.dumps((args, sorted(kwargs.items())), protocol=4))
    except (pickle.PicklingError, TypeError, AttributeError, ValueError):
        return None
    return h.hexdigest()


def _class(name: str, roots: tuple[str, ...], base: type = object) -> type:
    mod, _, qual = name.partition(":")
    if mod.split(".")[0] not in roots:
        raise TypeError(f"class {name} is not from {roots}")
    obj: Any = importlib.import_module(mod)
    for part in qual.split("."):
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and issubclass(obj, base)):
        raise TypeError(f"{name} is not a {base.__name__} class")
    return obj


def _encode(o: Any, memo: dict) -> Any:
    """JSON structure of ``o``: its arrays appended to ``memo["arrays"]``, a container or
    object met before stored as a reference (TypeError: not storable)."""
    t = type(o)
    if o is None or t in (bool, int, float, str):
        return o
    if t is complex:
        return {"@c": [o.real, o.imag]}
    if isinstance(o, (np.ndarray, np.generic)):
        if id(o) not in memo["a"]:
            if o.dtype.hasobject or t not in (np.ndarray, o.dtype.type):
                raise TypeError(f"array of {o.dtype} ({t.__name__})")
            memo["a"][id(o)] = (len(memo["arrays"]), o)
            memo["arrays"].append(o)
        return {"@a" if t is np.ndarray else "@s": memo["a"][id(o)][0]}
    if isinstance(o, type) and issubclass(o, Warning) or isinstance(o, Warning):
        cls = o if isinstance(o, type) else t
        if cls.__module__.split(".")[0] not in _WARNING_MODULES:
            raise TypeError(f"warning class {cls.__module__}.{cls.__qualname__}")  # it could not be loaded
        name = f"{cls.__module__}:{cls.__qualname__}"
        return {"@k": name} if cls is o else {"@w": name, "args": [_encode(x, memo) for x in o.args]}
    if id(o) in memo["n"]:
        return {"@r": memo["n"][id(o)][0]}
    obj = t.__module__.split(".")[0] == "cascade_sim" and hasattr(o, "__dict__")
    if t not in (list, tuple, dict) and not obj:
        raise TypeError(f"cannot store a {t.__module__}.{t.__qualname__}")
    memo["n"][id(o)] = (len(memo["n"]), o)  # numbered in the order the decoder meets them
    if t is list:
        return [_encode(x, memo) for x in o]
    if t is tuple:
        return {"@t": [_encode(x, memo) for x in o]}
    if t is dict:
        return {"@d": [[_encode(k, memo), _encode(v, memo)] for k, v in o.items()]}
    return {"@o": f"{t.__module__}:{t.__qualname__}", "f": _encode(dict(vars(o)), memo)}


def _decode(j: Any, arrays: list, nodes: list) -> Any:
    if isinstance(j, list):
        out: Any = []
        nodes.append(out)
        out.extend(_decode(x, arrays, nodes) for x in j)
        return out
    if not isinstance(j, dict):
        return j
    tag, v = next(iter(j.items()))
    if tag in ("@a", "@s"):
        return arrays[v] if tag == "@a" else arrays[v][()]
    if tag in ("@c", "@r", "@k"):
        return complex(*v) if tag == "@c" else nodes[v] if tag == "@r" else _class(v, _WARNING_MODULES, Warning)
    if tag == "@w":
        return _class(v, _WARNING_MODULES, Warning)(*[_decode(x, arrays, nodes) for x in j["args"]])
    if tag == "@t":
        nodes.append(None)
        k = len(nodes) - 1
        nodes[k] = tuple(_decode(x, arrays, nodes) for x in v)
        return nodes[k]
    if tag == "@d":
        out = {}
        nodes.append(out)
        for key, x in v:
            key = _decode(key, arrays, nodes)
            out[key] = _decode(x, arrays, nodes)
        return out
    if tag != "@o":
        raise ValueError(f"unknown tag {tag!r}")
    cls = _class(v, ("cascade_sim",))
    out = cls.__new__(cls)
    nodes.append(out)
    out.__dict__.update(_decode(j["f"], arrays, nodes))
    return out


def _load(path: Path):
    try:
        with np.load(path, allow_pickle=False) as z:
            head = json.loads(z["structure"].tobytes().decode())
            if head["format"] != _FORMAT.decode().rstrip("\0"):
                return None
            arrays = [z[f"a{i}"] for i in range(head["arrays"])]
        return _decode(head["value"], arrays, [])
    except (OSError, KeyError, IndexError, ValueError, TypeError, AttributeError, ImportError, RecursionError):
        return None


def _store(path: Path, value) -> bool:
    """Write ``value`` to ``path``; whether it was written."""
    memo: dict = {"arrays": [], "a": {}, "n": {}}
    arrays = memo["arrays"]
    try:
        head = {"format": _FORMAT.decode().rstrip("\0"), "value": _encode(value, memo)}
    except (TypeError, RecursionError):
        return False  # not storable as arrays + JSON: this fit stays uncached
    head["arrays"] = len(arrays)
    members = {f"a{i}": a for i, a in enumerate(arrays)}
    members["structure"] = np.frombuffer(json.dumps(head).encode(), dtype=np.uint8)
    try:
        with atomic_path(path, suffix=_SUFFIX) as tmp:
            np.savez(tmp, **members)
    except OSError:
        return False  # a cache that cannot be written is no cache, not an error
    return True


_SCALARS = (bool, int, float, str)


def _without_defaults(kwargs: dict, defaults: dict, none_default: frozenset = frozenset()) -> dict:
    """``kwargs`` less the keywords given at their default (a scalar of its type equal to it,
    or None for the names in ``none_default``, where None means the default): the same fit
    whatever the caller spelled out."""
    out = {}
    for name, v in kwargs.items():
        if name in defaults:
            d = defaults[name]
            if (v is None and name in none_default) or (isinstance(v, _SCALARS) and type(v) is type(d) and v == d):
                continue
        out[name] = v
    return out


def cached(fit: Callable | None = None, *, defaults: dict | None = None) -> Callable:
    """Wrap ``fit(rotor, source, *args, **kwargs)`` with the content-hash cache (module docstring).

    The wrapper takes one more keyword, ``cache`` (default True); the fit's result and the
    warnings it raised are stored, and on a hit the warnings are raised again and the stored
    result is returned.  A keyword given at its default (``fit``'s signature's scalar
    defaults, and ``defaults`` for options it passes on in ``**kwargs``; None there means the
    default) does not enter the key: ``cutoff_poles=30`` is the unset fit's entry.  Used as
    ``@cached`` or ``@cached(defaults={...})``.
    """
    if fit is None:
        return functools.partial(cached, defaults=defaults)
    known = {n: p.default for n, p in inspect.signature(fit).parameters.items()
             if isinstance(p.default, _SCALARS)}
    known.update(defaults or {})
    none_default = frozenset(defaults or ())

    @functools.wraps(fit)
    def wrapper(rotor, source, *args, cache: bool = True, **kwargs):
        key = cache_key(rotor, source, args, _without_defaults(kwargs, known, none_default)) if (cache and enabled()) else None
        if key is None:
            return fit(rotor, source, *args, **kwargs)
        limit = cachelimit.max_bytes()  # a bad limit is refused before the fit, not after it
        path = fit_cache_dir() / f"{key}{_SUFFIX}"
        hit = _load(path)
        if hit is not None:
            cachelimit.touch(path)  # least recently used goes first (cachelimit.prune)
            result, caught = hit
            for w in caught:
                warnings.warn_explicit(w[0], w[1], w[2], w[3])
            return result
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            result = fit(rotor, source, *args, **kwargs)
        caught = []
        for w in rec:
            caught.append((w.message, w.category, w.filename, w.lineno))
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if _store(path, (result, caught)):
            cachelimit.prune(fit_cache_dir(), f"*{_SUFFIX}", keep=path, limit=limit)
        return result

    wrapper.__wrapped_fit__ = fit
    return wrapper
