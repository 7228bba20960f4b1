"""Tests of the compiled-binary cache of the FMU export (cascade_sim.fmu.bincache).

The sources of an exported FMU hold nothing model-specific (the token and the sizes are read
from ``resources/model_config.txt`` when the FMU is instantiated), so two different models
compile to one binary and the second export copies it from the cache.

References:
- the exact ZOH march in NumPy (scipy expm of the augmented matrix, cascade_sim.fmu.zoh_march;
  computed in Python, not by the FMU) for each of two models sharing one cached binary, at the
  1e-10 of tests/test_fmu.py (both sides exact ZOH; they differ by the rounding of e^{AΔ}
  accumulated over the steps: its docstring derives the bound, measured ~1e-11);
- fmpy's validation of each FMU (no errors);
- the FMI rule that an instantiation with a token other than the model description's is
  refused (FMI 2.0 §2.1.5 guid, FMI 3.0 §2.3.1 instantiationToken), and the binary's own
  checks that ``model.bin`` belongs to the same FMU and has the configured sizes;
- compile counts: the compiler is run (a command with ``-shared``) once per cache key, never
  for a hit, again for a partial or corrupted entry, and always with the cache off.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from conftest import validate_fmu  # noqa: E402  (fmpy's, names parsed once a session)

from cascade_sim.fmu import STRICT_CFLAGS, export_fmu, platform_directory, zoh_march  # noqa: E402
from cascade_sim.fmu import bincache  # noqa: E402
from cascade_sim.fmu.examples import oscillator_bank  # noqa: E402

from conftest import instantiate, slave, unzip  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")

VERSIONS = ["2.0", "3.0"]
DT = 1e-3
STEP = DT / 4
RTOL_CS = 1e-10   # tests/test_fmu.py: exact ZOH against exact ZOH, rounding only


def two_mass():
    """4 states, 1 input, 2 outputs: two masses (1, 2 kg) on springs (4e4, 1e4 N/m), ζ ≈ 1 %."""
    m = np.diag([1.0, 2.0])
    k = np.array([[5e4, -1e4], [-1e4, 1e4]])
    c = 1e-4 * k + 0.5 * np.eye(2)
    mi = np.linalg.inv(m)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-mi @ k, -mi @ c]])
    b = np.vstack([np.zeros((2, 1)), mi @ np.array([[1.0], [0.0]])])
    cm = np.hstack([np.eye(2), np.zeros((2, 2))])
    return control.ss(a, b, cm, np.zeros((2, 1)), inputs=["f"], outputs=["x1", "x2"],
                      states=["q1", "q2", "v1", "v2"])


MODELS = {"bank": lambda: oscillator_bank(20, 8, 3, 4, coupling=0.01, seed=1), "twomass": two_mass}


class Compiles:
    """Counts the compiler runs (``subprocess.run`` commands with ``-shared``)."""

    def __init__(self, monkeypatch):
        self.n = 0
        real = subprocess.run

        def run(cmd, *a, **kw):
            if isinstance(cmd, (list, tuple)) and "-shared" in cmd:
                self.n += 1
            return real(cmd, *a, **kw)

        monkeypatch.setattr(subprocess, "run", run)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh, enabled cache folder (``$CASCADE_SIM_CACHE``): its ``fmu/`` entries."""
    monkeypatch.setenv("CASCADE_SIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv(bincache.ENV_OFF, raising=False)
    return tmp_path / "cache" / "fmu"


def library(version, d):
    md = read_model_description(str(d))
    return Path(d) / "binaries" / platform_directory(version) / (md.coSimulation.modelIdentifier + ".so")


def grid_input(nu, nt, seed=5, hold=7):
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-1, 1, (nu, nt // hold + 1)), hold, axis=1)[:, :nt]


def cosim_error(fmu, system, t_end=0.2):
    """Max error of the FMU's co-simulation against the exact ZOH march, relative to max|y|."""
    md = read_model_description(str(fmu))
    nt = int(round(t_end / DT)) + 1
    t = np.arange(nt) * DT
    u = grid_input(system.ninputs, nt)
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    sig = np.zeros(nt, dtype=[("time", float)] + [(n, float) for n in names])
    sig["time"] = t
    for i, n in enumerate(names):
        sig[n] = u[i]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    res = simulate_fmu(str(fmu), stop_time=t_end, output_interval=DT, input=sig, output=outs)
    y = np.array([res[o] for o in outs])
    ref = zoh_march(system, u, DT, fmpy_convention=True)
    return np.abs(y - ref).max() / np.abs(ref).max()


@pytest.mark.parametrize("version", VERSIONS)
def test_two_models_share_one_cached_binary(cache, tmp_path, monkeypatch, version):
    compiles = Compiles(monkeypatch)
    systems = {name: make() for name, make in MODELS.items()}
    fmus = {name: export_fmu(s, tmp_path / f"{name}.fmu", version, step=STEP) for name, s in systems.items()}
    assert compiles.n == 1                                   # the second export is a hit
    assert len(list(cache.glob("*.bin"))) == 1
    dirs = {name: unzip(p, tmp_path / name) for name, p in fmus.items()}
    assert library(version, dirs["bank"]).read_bytes() == library(version, dirs["twomass"]).read_bytes()
    srcs = [sorted((f.name, f.read_bytes()) for f in (d / "sources").glob("*.[ch]")) for d in dirs.values()]
    assert srcs[0] == srcs[1]                                # byte-identical sources
    for name, p in fmus.items():
        assert validate_fmu(str(p)) == [], name
        err = cosim_error(p, systems[name])
        print(f"FMI {version} {name} (shared binary) vs exact ZOH: max rel error {err:.2e}")
        assert err < RTOL_CS, name


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """FMI 2 and 3 exports of both models (the second from the cache), extracted."""
    base = tmp_path_factory.mktemp("pair")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CASCADE_SIM_CACHE", str(base / "cache"))
        mp.delenv(bincache.ENV_OFF, raising=False)
        return {(v, name): unzip(export_fmu(make(), base / f"{name}{v[0]}.fmu", v, step=STEP), base / f"{name}{v[0]}")
                for v in VERSIONS for name, make in MODELS.items()}


def refused(version, d, capsys, token=None):
    """The log text of an instantiation that must fail."""
    logs = []
    _, s = slave(version, d, token=token)
    with pytest.raises(Exception):
        instantiate(version, s, logs)
    return " ".join(logs) + capsys.readouterr().out


@pytest.mark.parametrize("version", VERSIONS)
def test_shared_binary_refuses_wrong_token_and_foreign_resources(pair, tmp_path, capsys, version):
    bank, two = pair[(version, "bank")], pair[(version, "twomass")]
    assert library(version, bank).read_bytes() == library(version, two).read_bytes()
    bank_token = read_model_description(str(bank)).guid
    # the other model's token, given to this model's (identical) binary
    text = refused(version, two, capsys, token=bank_token)
    assert "wrong instantiation token" in text
    d = Path(shutil.copytree(two, tmp_path / "copy"))
    res = d / "resources"
    good_cfg = (res / "model_config.txt").read_bytes()
    good_bin = (res / "model.bin").read_bytes()
    # the other model's data under this model's configuration
    (res / "model.bin").write_bytes((bank / "resources" / "model.bin").read_bytes())
    assert "belongs to another FMU" in refused(version, d, capsys)
    (res / "model.bin").write_bytes(good_bin)
    # configured sizes that are not the data's (nx 4 -> 5)
    (res / "model_config.txt").write_bytes(good_cfg.replace(b"nx 4\n", b"nx 5\n"))
    assert "model data sizes do not match" in refused(version, d, capsys)
    (res / "model_config.txt").write_bytes(b"cascade_sim model config 1\ntoken\n")
    assert "corrupt model configuration" in refused(version, d, capsys)
    (res / "model_config.txt").unlink()
    assert "cannot read the model configuration" in refused(version, d, capsys)
    (res / "model_config.txt").write_bytes(good_cfg)
    _, s = slave(version, d)
    instantiate(version, s)                                  # intact again: works
    s.freeInstance()


def test_partial_or_corrupt_entry_is_rebuilt(pair, cache, tmp_path, monkeypatch):
    lib = library("3.0", pair[("3.0", "twomass")])
    key = "0" * 64
    bincache.store(key, lib)
    entry = next(cache.glob("*.bin"))
    good = entry.read_bytes()
    target = tmp_path / "out.so"
    assert bincache.load(key, target) and target.read_bytes() == lib.read_bytes()
    target.unlink()
    flipped = bytearray(good)
    flipped[-100] ^= 0xFF
    bad_digest = bytearray(good)
    bad_digest[20] ^= 0xFF
    for name, blob in {"empty": b"", "header only": good[:48], "truncated": good[:len(good) // 2],
                       "flipped byte": bytes(flipped), "wrong checksum": bytes(bad_digest),
                       "wrong magic": b"XXXXXXXX" + good[8:], "longer": good + b"\0"}.items():
        entry.write_bytes(blob)
        assert not bincache.load(key, target), name
        assert not target.exists(), name
    # a real key whose entry is partial: the export compiles again, replaces it, and works
    compiles = Compiles(monkeypatch)
    p = export_fmu(two_mass(), tmp_path / "a.fmu", "3.0", step=STEP)
    assert compiles.n == 1
    real = [e for e in cache.glob("*.bin") if e != entry]
    assert len(real) == 1
    real[0].write_bytes(real[0].read_bytes()[:5000])
    p = export_fmu(two_mass(), tmp_path / "b.fmu", "3.0", step=STEP)
    assert compiles.n == 2                                   # rebuilt, not copied
    d = unzip(p, tmp_path / "b")
    assert real[0].read_bytes()[48:] == library("3.0", d).read_bytes()   # entry replaced, whole
    assert validate_fmu(str(p)) == []
    assert cosim_error(p, two_mass()) < RTOL_CS
    export_fmu(two_mass(), tmp_path / "c.fmu", "3.0", step=STEP)
    assert compiles.n == 2                                   # and used again


def test_cache_off_compiles_every_time(cache, tmp_path, monkeypatch):
    compiles = Compiles(monkeypatch)
    export_fmu(two_mass(), tmp_path / "a.fmu", "2.0", step=STEP)
    before = {e: e.read_bytes() for e in cache.glob("*.bin")}
    assert compiles.n == 1 and len(before) == 1
    monkeypatch.setenv(bincache.ENV_OFF, "1")
    p = export_fmu(two_mass(), tmp_path / "b.fmu", "2.0", step=STEP)
    assert compiles.n == 2                                   # compiled although an entry exists
    assert {e: e.read_bytes() for e in cache.glob("*.bin")} == before
    assert validate_fmu(str(p)) == []


def test_key_covers_sources_version_flags_and_platform(pair, tmp_path):
    src_bank = pair[("2.0", "bank")] / "sources"
    src_two = pair[("2.0", "twomass")] / "sources"
    args = ("2.0", CC, STRICT_CFLAGS, "linux64", ".so")
    k = bincache.binary_key(src_bank, *args)
    assert k is not None and len(k) == 64
    assert bincache.binary_key(src_two, *args) == k          # another model: the same binary
    edited = Path(shutil.copytree(src_two, tmp_path / "src"))
    f = edited / "cascade_ss.c"
    f.write_bytes(f.read_bytes() + b"\n")
    others = [bincache.binary_key(edited, *args),
              bincache.binary_key(src_bank, "3.0", *args[1:]),
              bincache.binary_key(src_bank, "2.0", CC, STRICT_CFLAGS + ("-DSS_MODAL_MIN=9",), "linux64", ".so"),
              bincache.binary_key(src_bank, "2.0", CC, STRICT_CFLAGS, "linux32", ".so")]
    assert len({k, *others}) == 5
    assert bincache.binary_key(src_bank, "2.0", str(tmp_path / "no-such-cc"), STRICT_CFLAGS, "linux64",
                               ".so") is None            # an unidentified compiler: not cached
