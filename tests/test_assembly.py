"""Bladed-disk modes (cascade_sim.assembly): frequencies per nodal diameter, aerodynamic
damping per ND, mistuned modes and localisation, SNM and FMM reduced models.

Models: the seed's fan (models/fan14_incompressible.toml, 1 coordinate: torsion; flat-plate cascade), the
2-DOF compressor with the user's aerodynamic table (models/compressor24_table.toml), and
the beam blade on 24 blades with shroud springs (models/bladed_disk24.toml: 4 modes, strip
theory).  Couplings are built in Python (DiskCoupling.springs) or read from [coupling].
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from cascade_sim import assembly as asm
from cascade_sim import mistuning as mt
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.rotor import Rotor
from cascade_sim.structure.coupling import DiskCoupling
from cascade_sim.transforms import aero_matrix_blade, interblade_phases

from conftest import MODELS


@pytest.fixture(scope="module")
def fan():
    return Rotor.from_model(load_model(MODELS / "fan14_incompressible.toml"))


@pytest.fixture(scope="module")
def disk():
    m = load_model(MODELS / "bladed_disk24.toml")
    return Rotor.from_model(m), make_source(m)


def _ring(rotor, kc, mc=None):
    return rotor.with_coupling(DiskCoupling.springs(rotor.n_blades, kc, mc))


# ============================================================================ tuned, per ND
@pytest.mark.parametrize("kc, mc", [(0.01, None), (0.05, 0.02)])
def test_one_dof_ring_matches_the_closed_form(fan, kc, mc):
    # Reference: a 1-coordinate blade (m, k) on neighbour springs k_c and shared masses m_c:
    # Ω²(β) = (k + 2k_c(1 − cos β))/(m + 2m_c(1 − cos β)) for every wave (rounding, 1e-12).
    r = _ring(fan, [kc], None if mc is None else [mc])
    tm = asm.nodal_diameter_modes(r)
    b = interblade_phases(r.n_blades)
    m, k = r.section_mass()[0, 0], r.section_stiffness()[0, 0]
    c = 2 * (1 - np.cos(b))
    ref = np.sqrt((k + kc * c) / (m + (mc or 0.0) * c))
    assert np.allclose(tm.omega[:, 0], ref, rtol=1e-12, atol=0)
    # waves n and N−n are one nodal diameter: equal frequencies (the mirror condition)
    assert np.allclose(tm.omega, tm.omega[(-np.arange(r.n_blades)) % r.n_blades], rtol=1e-13)


def test_modal_beam_blade_families_match_the_closed_form(disk):
    # Reference: the beam blade's modal M̂ = I, K̂ = diag(Ω_p²) with disk springs diagonal in
    # the modes keep the modes uncoupled, so family p is the ring closed form
    # Ω_p²(β) = Ω_p² + 2k̂_p(1 − cos β) (1e-12; sorted per wave, as the families are).
    rotor, _ = disk
    kc = np.array([0.02, 0.3, 0.2, 1.0])
    tm = asm.nodal_diameter_modes(_ring(rotor, kc))
    b = interblade_phases(24)[:, None]
    ref = np.sort(np.sqrt(np.diag(rotor.section_stiffness())[None] + 2 * (1 - np.cos(b)) * kc[None]), axis=1)
    assert np.allclose(tm.omega, ref, rtol=1e-12)
    # the shipped file's shroud (a full P×P matrix: its rank-1 tip spring couples the modes):
    # the rises its comment states, 1F ≈ 9 %, 2F ≈ 4 % from ND 0 to ND 12 (to 0.5 %)
    t2 = asm.nodal_diameter_modes(rotor)
    assert t2.omega[12, :2] / t2.omega[0, :2] - 1 == pytest.approx([0.09, 0.04], abs=5e-3)
    assert np.abs(rotor.coupling.stiffness[12] - np.diag(np.diag(rotor.coupling.stiffness[12]))).max() > 0.1


@pytest.mark.parametrize("which", ["fan", "disk"])
def test_tuned_assembly_eigenvalues_are_the_nd_families(fan, disk, which):
    # Second method: the full N·P assembly (block-circulant coupling in blade coordinates,
    # scipy eigh) of the tuned coupled rotor has exactly the per-wave roots (1e-10), and
    # each tuned assembly mode is mass-normalised and a travelling wave of its own wave.
    r = _ring(fan, [0.02]) if which == "fan" else asm.tuned_copy(disk[0])
    tm = asm.nodal_diameter_modes(r)
    full = asm.mistuned_modes(r).omega
    assert np.allclose(np.sort(tm.omega.ravel()), full, rtol=1e-10)
    Ph, waves, fams = tm.basis()
    M, K = r.mass_matrix(), r.stiffness_matrix(hysteretic=False).real
    # orthonormality to rounding (measured 3e-15 on M, 5e-13 on K whose entries reach Ω² ≈ 162)
    assert np.allclose(Ph.conj().T @ M @ Ph, np.eye(Ph.shape[1]), atol=1e-10)
    assert np.allclose(Ph.conj().T @ K @ Ph, np.diag(tm.omega[waves, fams] ** 2), atol=1e-9)


@pytest.mark.parametrize("model, kc", [("fan14_incompressible", [0.02]), ("compressor24_table", [0.01, 0.02])])
def test_aero_damping_fixed_k_is_the_full_assemblys_root(fan, model, kc):
    # Second method: the tuned coupled assembly in blade coordinates with the aerodynamics
    # of every wave at one k ([A] = E diag(A(β_n)) E⁻¹, eq.17) — eig of the N·P problem
    # K q = Ω²(M + [A]/μ) q — holds the fixed-k root of wave n, family p (taken at that
    # root's own k), to 1e-9 (rounding of an N·P eig).  Built-in flat plate (fan14_incompressible, 1 DOF)
    # and the user's table (2 DOF bending-torsion).
    m = load_model(MODELS / f"{model}.toml")
    r = _ring(Rotor.from_model(m), kc).with_mistuning(np.zeros(m.blades), np.zeros(m.blades))
    src = make_source(m)
    ad = asm.aero_damping(r, src, "fixed-k")
    N, P = ad.omega.shape
    for n, p in [(0, 0), (3, P - 1), (N // 2, 0)]:
        motion, _ = r.aero_k2l(src, ad.k[n, p])
        La = aero_matrix_blade(motion[0] / ad.k[n, p] ** 2) / r.mass_ratio
        lam = sla.eigvals(r.stiffness_matrix(hysteretic=False), r.mass_matrix() + La)
        om = np.sqrt(lam.astype(complex))
        assert np.min(np.abs(om - ad.omega[n, p])) < 1e-9 * abs(ad.omega[n, p])
    assert np.all(np.isfinite(ad.zeta))


def test_pk_root_is_a_fixed_point(fan):
    # p-k: the converged root satisfies k = k_R Re Ω (1e-9, the iteration's tolerance 1e-10
    # times the contraction) and is the fixed-k root at that k (1e-12).
    r = _ring(fan, [0.02])
    src = make_source(load_model(MODELS / "fan14_incompressible.toml"))
    pk = asm.aero_damping(r, src, "pk")
    assert pk.converged.all()
    assert np.allclose(pk.k, r.k_ref * pk.omega.real, rtol=1e-9)
    # the coupling spreads the waves' frequencies, so the p-k k differs from the fixed-k one
    fx = asm.aero_damping(r, src, "fixed-k")
    assert np.max(np.abs(pk.omega - fx.omega)) > 1e-6


# ============================================================================ localisation
@settings(max_examples=15, deadline=None)
@given(n=st.integers(6, 16), seed=st.integers(0, 2**31 - 1), rms=st.floats(0.005, 0.05),
       kind=st.sampled_from(["mass", "stiffness"]))
def test_localisation_grows_as_coupling_weakens_relative_to_mistuning(fan, n, seed, rms, kind):
    # Property (Hodges 1982; Pierre & Dowell 1987): the mistuned modes of a weakly coupled
    # assembly localise.  Coupling strength relative to mistuning: k_c/(m·δ) with δ the
    # frequency² scatter ~ rms; at 1/30 of it the modes' mean energy fraction on the most
    # active blade is larger than at 30× (never smaller), and the tuned limit is 1/N… for
    # a strong coupling the modes are close to the standing waves (≤ 2/N + margin).
    # No aerodynamics (structure only).
    rotor = mt.rotor_with_blades(fan, n)
    x = np.clip(mt.random_pattern(n, rms, seed), -0.5, 0.5)
    m = rotor.section_mass()[0, 0]
    locs = []
    for ratio in (1 / 30, 1, 30):
        r = _ring(rotor, [ratio * rms * m])
        r = r.with_mistuning(mass=x) if kind == "mass" else r.with_mistuning(stiffness=x)
        locs.append(asm.mistuned_modes(r).localisation.mean())
    # Margins measured over 300 random draws of this strategy: each step rises by ≥ 0.063
    # (strictly monotone; 0.02 allows a dip), locs[0] − locs[2] ≥ 0.47, and the strong end is
    # within 2/N + 0.033 (the degenerate pairs' mixing; asserted 2/N + 0.1).
    assert locs[0] > locs[2]
    assert locs[0] >= locs[1] - 0.02 and locs[1] >= locs[2] - 0.02  # monotone up to 2 % noise
    assert locs[2] <= 2.0 / n + 0.1


def test_beam_blade_localisation_and_energy_shares(disk):
    # The 4-mode blade: the shipped disk's mistuned modes (1 % frequency scatter, shroud
    # ≈ 2 % of each mode's stiffness) localise; weakening the shroud 100× localises more.
    # Energy shares are non-negative and sum to 1 (identity, 1e-12).
    rotor, _ = disk
    am = asm.mistuned_modes(rotor)
    assert np.allclose(am.energy.sum(axis=1), 1.0, atol=1e-12) and am.energy.min() > -1e-12
    assert np.allclose(am.nd_content.sum(axis=1), 1.0, atol=1e-12)
    weak = rotor.with_coupling(DiskCoupling(rotor.coupling.stiffness / 100, rotor.coupling.mass))
    # (measured: mean localisation 0.34 shipped, 0.997 weakened; 0.1 is a margin, not a bound)
    assert asm.mistuned_modes(weak).localisation.mean() > am.localisation.mean() + 0.1
    # a tuned assembly: every blade holds 1/N of a travelling/standing wave's energy up to
    # the degenerate pairs' mixing; the mean localisation stays below 2/N (measured 0.078 < 0.083)
    assert asm.mistuned_modes(asm.tuned_copy(rotor)).localisation.mean() < 2.0 / 24 + 1e-9


# ============================================================================ SNM and FMM
def test_snm_with_every_family_is_the_full_model(disk):
    # Identity: Φ of all N·P tuned modes is a basis, so SNM reproduces the full mistuned
    # assembly's frequencies (1e-10) and forced response (1e-8 relative; a 96×96 solve
    # near resonance against the same solve transformed by a unitary-like basis).
    rotor, src = disk
    rom = asm.snm(rotor)
    full = asm.mistuned_modes(rotor)
    assert np.allclose(rom.frequencies(), full.omega, rtol=1e-10)
    ker = mt.ForcedKernel.from_rotor(rotor, src, 8, dof="mode4", omega_range=(12.5, 12.8))
    Om = np.linspace(12.55, 12.75, 9)
    q_full = ker.solve(rotor.mass_matrix(), rotor.stiffness_matrix(), Om)
    q_rom = rom.response(ker, Om)
    assert np.allclose(q_rom, q_full, rtol=1e-8, atol=1e-8 * np.abs(q_full).max())


def test_snm_on_one_family_within_stated_bounds(disk):
    # SNM on the isolated 3F family alone (24 of 96 modes).  The tuned 3F modes carry other
    # blade modes only through the shroud's off-diagonal k̂ (≤ 4·0.059 against a spacing
    # Ω_3² − Ω_2² ≈ 130: ~2e-3 of each); mistuning δ ≤ 3.6 % of K̂_33 = 156 then couples the
    # families by ~0.01, a second-order shift 0.01²/130 in Ω² ≈ 3e-9 relative in Ω
    # (measured 2e-9).  Bound stated: 1e-7.  Peak forced response (EO 8, the 3F resonance,
    # mode4 amplitude): within 1 % of the full model (the left-out families' quasi-static
    # response, measured 6e-4).
    rotor, src = disk
    fam = 3
    rom = asm.snm(rotor, families=[fam])
    full = asm.mistuned_modes(rotor).omega
    sel = full[3 * 24:]  # the 3F family is the top 24 modes
    assert np.allclose(rom.frequencies(), sel, rtol=1e-7)
    ker = mt.ForcedKernel.from_rotor(rotor, src, 8, dof="mode4", omega_range=(12.5, 12.8))
    w = (12.55, 12.75)
    pk_full, _ = asm.peak_of(lambda o: np.abs(ker.solve(rotor.mass_matrix(), rotor.stiffness_matrix(), o)[..., 3]), w)
    pk_rom, _ = asm.peak_of(lambda o: np.abs(rom.response(ker, o)[..., 3]), w)
    assert pk_rom == pytest.approx(pk_full, rel=1e-2)


@settings(max_examples=20, deadline=None)
@given(n=st.integers(4, 16), seed=st.integers(0, 2**31 - 1), rms=st.floats(0.001, 0.05),
       kc=st.floats(1e-4, 0.05))
def test_fmm_error_is_within_weyls_bound(fan, n, seed, rms, kc):
    # 1-coordinate blade, stiffness mistuning, massless springs: the exact reduced matrix is
    # diag(Ω_n²) + Ê diag(Ω_b² δ_i) Êᴴ (the family is the whole model), FMM's is
    # diag(Ω_n²) + 2Ω̄ Ê diag(ΔΩ_i) Êᴴ with ΔΩ_i = Ω_b(√(1+δ_i) − 1).  Their difference is
    # Ê diag(2(Ω_b − Ω̄)ΔΩ_i + ΔΩ_i²) Êᴴ, of norm max_i |2(Ω_b − Ω̄)ΔΩ_i + ΔΩ_i²|; by Weyl's
    # theorem every eigenvalue Ω² moves by at most that (1e-12 for rounding).
    rotor = mt.rotor_with_blades(fan, n)
    x = np.clip(mt.random_pattern(n, rms, seed), -0.3, 0.3)
    r = _ring(rotor, [kc]).with_mistuning(stiffness=x)
    f = asm.fmm(r, 0)
    full = asm.mistuned_modes(r).omega
    Ob = np.sqrt(r.section_stiffness()[0, 0] / r.section_mass()[0, 0])
    dO = Ob * (np.sqrt(1 + x) - 1)
    assert np.allclose(f.deviations, dO, rtol=1e-12, atol=1e-15)
    bound = np.max(np.abs(2 * (Ob - f.mean) * dO + dO**2))
    assert np.max(np.abs(f.omega**2 - full**2)) <= bound * (1 + 1e-9) + 1e-12
    # and FMM beats ignoring the mistuning whenever the mistuning is not negligible
    tuned = np.sort(asm.nodal_diameter_modes(r).omega[:, 0])
    if np.max(np.abs(full - tuned)) > 10 * bound:
        assert np.max(np.abs(f.omega - full)) < np.max(np.abs(tuned - full))


def test_fmm_on_the_beam_blades_isolated_family(disk):
    # The 3F family of the shipped disk (isolated: next family 2.4× lower), blade-alone
    # deviations from the file's whole-blade stiffness mistuning: FMM's frequencies against
    # the full 96-mode model within 2.5e-3 relative — the stated order
    # ΔΩ·max|Ω_n − Ω̄|/Ω̄ + ΔΩ²/Ω̄ ≈ 0.03·0.01 + 0.03² ≈ 1.2e-3 of Ω (max deviation 3 %, family
    # spread ±1 %), times 2 for the max over modes.  And the mistuned frequencies move by
    # more than that from the tuned ones (FMM has something to model).
    rotor, _ = disk
    f = asm.fmm(rotor, 3)
    full = asm.mistuned_modes(rotor).omega[3 * 24:]
    assert np.max(np.abs(f.omega - full) / full) < 2.5e-3
    tuned = np.sort(asm.nodal_diameter_modes(rotor).omega[:, 3])
    assert np.max(np.abs(tuned - full) / full) > 2 * np.max(np.abs(f.omega - full) / full)


@pytest.mark.parametrize("kind", ["stiffness", "mass"])
def test_fmm_identification_recovers_the_blade_frequency_deviations(fan, kind):
    # Inverse FMM on a 1-coordinate ring (massless springs): with stiffness mistuning the
    # full model's modes satisfy (C + diag(Ω_b²δ_i)) u = Ω² u exactly, so the identification
    # returns Ω_b²δ_i/(2Ω̄) (1e-9: rounding of the eigenvectors), i.e. the true blade-alone
    # deviation ΔΩ_i within FMM's own error |2(Ω_b − Ω̄)ΔΩ_i + ΔΩ_i²|/(2Ω̄).  With mass
    # mistuning FMM is not exact: λ(1+ε_i)u_i = (Cu)_i scales the coupling's stiffness too,
    # so to first order the identification returns −ε_i⟨Ω²⟩/(2Ω̄) ≈ ΔΩ_i·Ω̄/Ω_b (4.3 % more
    # than the blade-alone deviation here); after that factor the residual is second order
    # (measured 2–5 % of the RMS at 2 % mistuning): asserted within 10 %.
    x = mt.random_pattern(14, 0.02, 11)
    r = _ring(fan, [0.01])
    r = r.with_mistuning(stiffness=x) if kind == "stiffness" else r.with_mistuning(mass=x)
    tm = asm.nodal_diameter_modes(r)
    am = asm.mistuned_modes(r)
    dO = asm.fmm_identify(tm.omega[:, 0], am.omega, am.shapes[:, :, 0])
    Ob = np.sqrt(r.section_stiffness()[0, 0] / r.section_mass()[0, 0])
    true = r.blade_frequencies()[:, 0] - Ob
    Om_bar = tm.omega[:, 0].mean()
    if kind == "stiffness":
        assert np.allclose(dO, Ob**2 * x / (2 * Om_bar), rtol=1e-9, atol=1e-12)
        assert np.all(np.abs(dO - true) <= np.abs(2 * (Ob - Om_bar) * true + true**2) / (2 * Om_bar) + 1e-12)
    else:
        assert np.max(np.abs(dO - true * Om_bar / Ob)) < 0.1 * np.sqrt(np.mean(true**2))
        assert np.max(np.abs(dO - true)) > 0.05 * np.sqrt(np.mean(true**2))  # the factor is real
    # a round trip: FMM with the identified deviations reproduces the measured frequencies
    # (stiffness: exactly, 1e-10)
    f = asm.fmm(r, 0, deviations=dO)
    if kind == "stiffness":
        assert np.allclose(f.omega, am.omega, rtol=1e-10)
