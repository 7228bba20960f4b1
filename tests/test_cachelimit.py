"""The caches' size limit (cascade_sim.cachelimit): least recently used out first.

Reference: the definition itself, counted by hand on files of known sizes and modification
times (a cache of m entries over its limit loses its oldest until the rest fit; the entry
just written stays), and on the two real caches: the fit cache, where a hit counts as a use
(so the entry NOT hit goes first), and the FMU binary cache.  Every bound here is exact
(sizes in bytes, counts of files).
"""

from __future__ import annotations

import os

import pytest

from cascade_sim import cachelimit, fitcache
from cascade_sim.errors import OptionError
from cascade_sim.statespace import fit_rotor_aero

from conftest import base_dict
from test_fitcache import _rotor


def _files(folder, sizes, pattern="e{}.npz"):
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for i, n in enumerate(sizes):
        p = folder / pattern.format(i)
        p.write_bytes(b"x" * n)
        os.utime(p, (1_000_000 + 10 * i, 1_000_000 + 10 * i))  # e0 oldest
        out.append(p)
    return out


def test_prune_removes_the_oldest_until_the_rest_fit(tmp_path):
    files = _files(tmp_path, [100, 100, 100, 100, 100])
    other = tmp_path / "notes.txt"
    other.write_bytes(b"y" * 10_000)                     # not an entry: neither counted nor removed
    removed = cachelimit.prune(tmp_path, "*.npz", limit=250)
    # 500 bytes > 250: e0, e1, e2 go (500 → 200), e3 and e4 stay
    assert [p.name for p in removed] == ["e0.npz", "e1.npz", "e2.npz"]
    assert sorted(p.name for p in tmp_path.glob("*.npz")) == ["e3.npz", "e4.npz"]
    assert other.exists()
    assert cachelimit.prune(tmp_path, "*.npz", limit=250) == []   # under the limit: nothing


def test_prune_never_removes_the_entry_just_written(tmp_path):
    files = _files(tmp_path, [100, 100, 400])
    removed = cachelimit.prune(tmp_path, "*.npz", keep=files[0], limit=150)
    # e0 is kept though oldest; e1 and e2 go (600 → 100 ≤ 150)
    assert [p.name for p in removed] == ["e1.npz", "e2.npz"]
    big = _files(tmp_path / "b", [500])
    assert cachelimit.prune(tmp_path / "b", "*.npz", keep=big[0], limit=10) == []   # alone over: kept
    assert cachelimit.prune(tmp_path / "missing", "*.npz", limit=10) == []


def test_limit_from_the_environment(monkeypatch):
    monkeypatch.delenv(cachelimit.ENV_MAX, raising=False)
    assert cachelimit.max_bytes() == int(cachelimit.DEFAULT_MAX_MB * 1e6)
    monkeypatch.setenv(cachelimit.ENV_MAX, "0.5")
    assert cachelimit.max_bytes() == 500_000
    for bad in ("abc", "0", "-3", "nan", "inf", "1e400"):
        monkeypatch.setenv(cachelimit.ENV_MAX, bad)
        with pytest.raises(OptionError) as e:
            cachelimit.max_bytes()
        assert cachelimit.ENV_MAX in str(e.value) and repr(bad) in str(e.value) and "positive" in str(e.value)


@pytest.fixture
def fit_cache(tmp_path, monkeypatch):
    d = tmp_path / "fits"
    monkeypatch.setenv("CASCADE_SIM_FIT_CACHE_DIR", str(d))
    monkeypatch.delenv(fitcache.ENV_OFF, raising=False)
    monkeypatch.delenv(cachelimit.ENV_MAX, raising=False)
    return d


def test_fit_cache_keeps_the_recently_used_fits(fit_cache, monkeypatch):
    rotor, src = _rotor(base_dict(dofs=("torsion",), n=5))
    for lags in (2, 3):                                   # two entries, A (2 lags) then B (3)
        fit_rotor_aero(rotor, src, "roger", lags)
    entries = sorted(fit_cache.glob("*.npz"), key=lambda p: p.stat().st_mtime_ns)
    assert len(entries) == 2
    a, b = entries
    os.utime(a, (1_000_000, 1_000_000))                   # A older than B ...
    os.utime(b, (2_000_000, 2_000_000))
    fit_rotor_aero(rotor, src, "roger", 2)                # ... until a hit on A makes it the newest
    assert a.stat().st_mtime > b.stat().st_mtime
    largest = max(a.stat().st_size, b.stat().st_size)
    monkeypatch.setenv(cachelimit.ENV_MAX, str(2.2 * largest / 1e6))   # room for two entries, not three
    fit_rotor_aero(rotor, src, "roger", 4)                # C stored: B, the least recently used, goes
    left = set(fit_cache.glob("*.npz"))
    assert a in left and b not in left and len(left) == 2


def test_fit_cache_refuses_a_bad_limit_before_fitting(fit_cache, monkeypatch):
    rotor, src = _rotor(base_dict(dofs=("torsion",), n=5))
    monkeypatch.setenv(cachelimit.ENV_MAX, "lots")
    with pytest.raises(OptionError, match="CASCADE_SIM_CACHE_MAX_MB"):
        fit_rotor_aero(rotor, src, "roger", 2)
    assert not fit_cache.exists()                          # nothing fitted, nothing written
    fit_rotor_aero(rotor, src, "roger", 2, cache=False)   # the cache off: the limit is not read


def test_command_line_exits_2_naming_the_variable(fit_cache, monkeypatch, capsys):
    from cascade_sim.cli import main

    monkeypatch.setenv(cachelimit.ENV_MAX, "-1")
    model = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "models", "hp1_section.toml")
    assert main(["fit", model, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "CASCADE_SIM_CACHE_MAX_MB" in err and "'-1'" in err and "Traceback" not in err
    assert not fit_cache.exists()


def test_fmu_binary_cache_is_pruned_after_a_store(tmp_path, monkeypatch):
    from cascade_sim.fmu import bincache
    monkeypatch.setenv("CASCADE_SIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv(bincache.ENV_OFF, raising=False)
    old = _files(bincache.binary_cache_dir(), [3000, 3000], pattern="fmu-old{}.bin")
    lib = tmp_path / "lib.so"
    lib.write_bytes(b"\x7fELF" + b"z" * 2000)
    monkeypatch.setenv(cachelimit.ENV_MAX, "0.006")        # 6000 bytes: the new entry and one old one
    key = "ab" * 32
    bincache.store(key, lib)
    left = sorted(p.name for p in bincache.binary_cache_dir().glob("fmu-*.bin"))
    assert left == sorted([f"fmu-{key[:40]}.bin", old[1].name])     # the oldest went
    assert bincache.load(key, tmp_path / "back.so") and (tmp_path / "back.so").read_bytes() == lib.read_bytes()
    monkeypatch.setenv(cachelimit.ENV_MAX, "none")
    with pytest.raises(OptionError):
        bincache.enabled()                                 # refused before anything compiles
    assert bincache.enabled(False) is False                # off: the limit is not read
