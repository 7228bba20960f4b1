"""Tuned structural coupling through the disk/shroud (structure/coupling.py).

References: the closed form of a spring-coupled ring of one-coordinate blades,
ω²(β) = ω_b² + 2k_c(1 − cos β)/m (issue 14), and for several coordinates a ring
assembled by hand in blade coordinates (K_ii += 2k_c, K_i,i±1 −= k_c: an independent
construction from the strain energy, not through the DFT the module uses).
"""

import numpy as np
import pytest

from cascade_sim.errors import ModelError
from cascade_sim.rotor import Rotor
from cascade_sim.structure.coupling import DiskCoupling
from cascade_sim.transforms import E_inverse, E_matrix, interblade_phases


def _eig(r: Rotor) -> np.ndarray:
    lam = np.linalg.eigvals(np.linalg.solve(r.mass_matrix(), r.stiffness_matrix(hysteretic=False)))
    return np.sort(lam.real)


@pytest.mark.parametrize("n_blades", [2, 7, 24])
def test_ring_closed_form_every_nodal_diameter(n_blades):
    # 1e-12: the closed form and the eigenvalues of an N×N real matrix of O(1) entries
    # differ by rounding only (eigvals' backward error ~1e-15 × ‖K‖).
    r = Rotor.section(n_blades, ("torsion",), 0.1, 2.0, 0.0, 0.5, [300.0], [0.0], 1.2, 100.0)
    kc = 0.37
    r = r.with_coupling(DiskCoupling.springs(n_blades, [kc]))
    m, kb = r.section_mass()[0, 0], r.section_stiffness()[0, 0]
    ref = np.sort(kb / m + 2.0 * kc * (1.0 - np.cos(interblade_phases(n_blades))) / m)
    assert np.allclose(_eig(r), ref, rtol=1e-12, atol=0)


def test_two_dof_ring_matches_hand_assembly_and_is_block_diagonal_per_nodal_diameter():
    n = 9
    r = Rotor.section(n, ("bending", "torsion"), 0.1, 2.0, 0.2, 0.5, [120.0, 300.0], [0.0, 0.0], 1.2, 100.0,
                      elastic_axis=-0.2)
    kc = np.array([[0.05, 0.01], [0.01, 0.2]])
    r = r.with_coupling(DiskCoupling.springs(n, kc))
    K = r.stiffness_matrix(hysteretic=False)
    hand = np.kron(np.eye(n), r.section_stiffness())
    for i in range(n):
        j = (i + 1) % n
        for a, b in ((i, i), (j, j)):
            hand[2 * a:2 * a + 2, 2 * b:2 * b + 2] += kc
        for a, b in ((i, j), (j, i)):
            hand[2 * a:2 * a + 2, 2 * b:2 * b + 2] -= kc
    assert np.allclose(K, hand, rtol=0, atol=1e-14)  # rounding of the DFT of O(1) blocks
    T = E_inverse(n, 2) @ K @ E_matrix(n, 2)
    off = T.copy()
    for s in range(n):
        off[2 * s:2 * s + 2, 2 * s:2 * s + 2] = 0
    assert np.abs(off).max() < 1e-13  # tuned coupling is block-diagonal in travelling waves


def test_mistuning_stays_on_the_blades_and_loss_factor_on_the_coupling():
    n = 5
    r = Rotor.section(n, ("torsion",), 0.1, 2.0, 0.0, 0.5, [300.0], [0.01], 1.2, 100.0)
    r = r.with_coupling(DiskCoupling.springs(n, [0.2], loss_factor=0.05)).with_mistuning(
        stiffness=[0.01, -0.02, 0.0, 0.03, 0.0])
    K = r.stiffness_matrix(hysteretic=True)
    kb = r.section_stiffness()[0, 0]
    diag = (1 + np.array([0.01, -0.02, 0.0, 0.03, 0.0])) * kb * (1 + 0.01j) + 0.4 * (1 + 0.05j)
    assert np.allclose(np.diag(K), diag, rtol=1e-14)
    assert np.allclose(K[0, 1], -0.2 * (1 + 0.05j), rtol=1e-14)


@pytest.mark.parametrize("bad, match", [
    (dict(stiffness=[-0.1]), "positive semi-definite"),
    (dict(stiffness=[[0.1, 0.2], [0.0, 0.1]]), "symmetric"),
    (dict(stiffness=[np.nan]), "finite"),
    # nondimensional springs are small (k_c ~ 1e-3 of K̂): a negative eigenvalue 1e-7 of the
    # largest entry is a negative spring, not rounding (the check is relative to the matrix,
    # the same one as the model file's, structure.coupling.spring_matrix_problem)
    (dict(stiffness=[1e-6, -1e-13]), "positive semi-definite"),
    (dict(stiffness=[1e-3], mass=[[1e-6, 2e-6], [2e-6, 1e-6]]), "shape|positive semi-definite"),
    (dict(stiffness=[[1e-6, 1e-6], [1e-6, 1e-6]], mass=[[1e-6, 2e-6], [2e-6, 1e-6]]), "mass .* positive semi"),
    (dict(stiffness=[[1e-4, 1e-9], [0.0, 1e-4]]), "symmetric"),
    (dict(stiffness=np.diag([1e-6, 1e-6]), mass=[1e-3, -1e-3]), "mass .* positive semi-definite"),
])
def test_bad_springs_refused(bad, match):
    with pytest.raises(ModelError, match=match):
        DiskCoupling.springs(6, **bad)


def test_links_refuse_a_negative_link_spring():
    with pytest.raises(ModelError, match="link stiffness .* positive semi-definite"):
        DiskCoupling.links(6, [[1e-4, 0.0], [0.0, -1e-4]], np.eye(2), np.eye(2))


def test_non_real_structure_refused():
    k = np.zeros((4, 1, 1), complex)
    k[1] = 1.0  # β_1 without its mirror β_3
    with pytest.raises(ModelError, match="conj"):
        DiskCoupling(stiffness=k, mass=np.zeros_like(k))
    r = Rotor.section(5, ("torsion",), 0.1, 2.0, 0.0, 0.5, [300.0], [0.0], 1.2, 100.0)
    with pytest.raises(ModelError, match="4 blades"):
        r.with_coupling(DiskCoupling(stiffness=np.zeros((4, 1, 1), complex), mass=np.zeros((4, 1, 1), complex)))


def test_modal_mass_unit_is_m_b2_L():
    # BladeStructure.modal_mass_unit = m_R b_R² L_R, the unit of M̂ (blade.py): the section's
    # span is 1 m, so m b²; a modal blade's is m_R b_R² L_R with b_R at its reference station
    # and L_R the strips' total width.  Closed forms, rounding only (1e-14).
    from conftest import MODELS

    from cascade_sim.config import load_model
    from cascade_sim.structure.blade import section_blade

    sec = section_blade(("bending", "torsion"), 0.1, 2.0, 0.0, 0.0, 0.25, np.array([10.0, 30.0]), np.zeros(2))
    assert sec.modal_mass_unit == pytest.approx(2.0 * 0.1**2, rel=1e-14)
    bl = Rotor.from_model(load_model(MODELS / "bladed_disk24.toml")).blade  # a beam blade's modes
    st = bl.stations
    ref = st.semi_chord[bl.reference_station]
    assert bl.modal_mass_unit == pytest.approx(bl.mass_per_span * ref**2 * st.width.sum(), rel=1e-14)
