"""A coupled, mistuned rotor under engine-order wakes: the time march against the frequency domain.

A 6-blade ring (torsion sections, and bending-torsion sections) coupled by neighbour springs
and mistuned, with the flat-plate cascade, is marched through a wake scenario (one harmonic,
engine order E: blade i sees w_i = a cos(ωt + iβ_E), :mod:`cascade_sim.scenario`) until steady;
each blade's steady amplitude (least squares over the last 5 forcing periods) is compared
with the frequency-domain forced response at the forcing frequency
(:class:`cascade_sim.mistuning.forced.ForcedKernel`, exact aerodynamics, the coupling and the
mistuning in blade coordinates) with the same structure (the state space's viscous damping
at ω, Ĉ from :func:`cascade_sim.statespace.structural_matrices`).

The bound, blade by blade, relative to the largest amplitude, is the sum of
- the residual transient: the slowest root of the marched system decays as e^{-σ t}; over the
  fitting window (starting at t_s) it is at most e^{-σ t_s} of the start-up transient, which
  is of the steady amplitude's size (the march starts from rest): 3 e^{-σ t_s};
- the aerodynamic fit's error at the forcing frequency: |q_fit − q| / max|q|, the frequency-
  domain response with the fitted aerodynamics Q_fit(jk_f) (the rational fits the state space
  is built from, evaluated at k_f) against the exact ones, both solved the same way;
- the first-order hold: the march is exact for the piecewise-linear interpolant of the
  sampled wake, whose harmonic at ω has the amplitude sinc²(ωΔt/2) of the sine's (closed
  form: the Fourier coefficient of the hat function); the amplitudes are divided by it, and
  the interpolant's aliases at 2π/Δt ± ω (far off every resonance) are left in: 1e-6.
"""

import copy

import numpy as np
import pytest

from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import model_from_dict
from cascade_sim.mistuning.forced import ForcedKernel, coupled_omegas
from cascade_sim.rotor import Rotor
from cascade_sim.scenario import scenario_from_dict
from cascade_sim.simulation import _fit, _gust_k_max, simulate
from cascade_sim.transforms import aero_matrix_blade

from conftest import compressor_dict

N = 6


def _model(dofs, g=0.06):
    d = compressor_dict(n=N, dofs=dofs, g=g, mist=False)
    d["mistuning"] = {"stiffness": (0.04 * np.sin(1.3 * np.arange(N))).tolist()}  # ±4 %: ~the coupling's spread
    d["coupling"] = {"model": "springs", "stiffness": [2.0e5, 40.0] if len(dofs) == 2 else [40.0],
                     "loss_factor": g}
    return model_from_dict(d)


def _steady(t, y, w, periods, end):
    """Amplitude of the harmonic at ω (least squares with a constant) over ``periods`` periods ending at ``end``."""
    sel = (t > end - periods * 2 * np.pi / w - 1e-12) & (t <= end + 1e-12)
    X = np.column_stack([np.cos(w * t[sel]), np.sin(w * t[sel]), np.ones(sel.sum())])
    c, *_ = np.linalg.lstsq(X, y[:, sel].T, rcond=None)
    return np.hypot(c[0], c[1])


# (blade, family of the forced resonance, engine order, duration): the 2-DOF ring's slowest root
# is its bending family (σ ≈ 36/s against 78/s), so it marches twice as long (~4800 steps)
@pytest.mark.parametrize("dofs, family, engine_order, duration",
                         [(("torsion",), 0, 1, 0.15), (("bending", "torsion"), 1, 2, 0.3)])
def test_wake_march_reaches_the_frequency_domain_forced_response(dofs, family, engine_order, duration):
    m = _model(dofs)
    r = Rotor.from_model(m)
    src = make_source(m)
    E = engine_order
    tuned = r.with_mistuning(np.zeros(N), np.zeros(N))
    om = coupled_omegas(tuned, src).reshape(N, r.n_dof)[E % N]
    Om = float(np.sort(om.real)[family])  # at the tuned engine-order resonance of the family
    w = Om * r.omega_ref
    f = w / (2 * np.pi)
    steps_per_period = 50
    dt = 1.0 / (f * steps_per_period)
    a = 1.0  # m/s
    data = {"scenario": {"duration": duration, "time_step": dt}, "fit": {"method": "roger-opt", "lags": 3},
            "disturbance": [{"kind": "wakes", "count": E, "rotor_speed": 60.0 * f / E, "harmonics": [a]}],
            "output": {"signals": ["blade_h[*]", "blade_alpha[*]"] if len(dofs) == 2 else ["blade_alpha[*]"]}}
    scen = scenario_from_dict(copy.deepcopy(data), file="wakes.toml", model=m)
    res = simulate(scen)
    t = scen.time
    # steady amplitudes of every coordinate (nondimensional as the frequency domain: h/b, α)
    names = [f"blade_{ss.DOF_NAME[dof]}" for dof in r.dofs]
    scale = 1.0 / r.si_scale()
    y = np.array([res.output(f"{nm}[{i}]") * scale[p] for i in range(N) for p, nm in enumerate(names)])
    amp = _steady(t, y, w, 5, t[-1]) / np.sinc(w * dt / (2 * np.pi)) ** 2  # FOH: sinc²(ωΔt/2)

    # frequency domain, the same (viscous) structure at ω: K̂ + jΩĈ, Ĉ = C_SI/(m ω_R · row·column scale)
    M, C, K = ss.structural_matrices(r)
    full = (np.tile(r.force_scale()[r.dof_indices], N)[:, None] * np.tile(1.0 / r.si_scale(), N)[None, :])
    Ch = C / (r.mass * r.omega_ref * full)
    Zs = r.stiffness_matrix(False) + 1j * Om * Ch - Om**2 * r.mass_matrix()
    ker = ForcedKernel.from_rotor(r, src, E, omega_range=(0.98 * Om, 1.02 * Om))
    Q, fw = ker.aero([Om])
    q = np.linalg.solve(Zs - Q[0], fw[0]) * a / r.velocity

    # the fitted aerodynamics at k_f, in the kernel's form (Ω²[A]/μ = k²A/(k_R² μ)); gust relative to
    # the exact leading-edge data the fit was made on (the kernel's gust reference differs by a
    # phase common to all blades only)
    fit = _fit(scen, r, src, _gust_k_max(scen, r))
    kf = r.k_ref * Om
    rows = r.dof_indices
    exact = ss.rotor_aero_data(r, src, np.array([kf]))[0][:, rows]  # (N, d, d + 1)
    mfit = fit.motion.evaluate(1j * kf)[0][:, rows]
    gfit = fit.gust.evaluate(1j * kf)[0][:, rows]
    unit = 1.0 / (r.k_ref**2 * r.mass_ratio)
    Qx = aero_matrix_blade(exact[..., :-1]) * unit
    assert np.abs(Qx - Q[0]).max() <= 1e-6 * np.abs(Q[0]).max()  # the kernel's spline: ~1e-7
    Qf = aero_matrix_blade(mfit) * unit
    ratio = gfit[E % N, :, 0] / exact[E % N, :, -1]
    qf = np.linalg.solve(Zs - Qf, fw[0] * np.tile(ratio, N)) * a / r.velocity
    peak = np.abs(q).max()
    fit_err = np.abs(np.abs(qf) - np.abs(q)).max() / peak

    lam = np.linalg.eigvals(ss.rotor_statespace(r, fit).A)
    sigma = float((-lam.real).min())
    t_s = t[-1] - 5 / f
    transient = 3 * np.exp(-sigma * t_s)
    err = np.abs(amp - np.abs(q)) / peak
    print(f"{dofs}: f = {f:.2f} Hz, {t.size} steps, |td − fd|/peak = {err.max():.2e}, fit {fit_err:.2e}, "
          f"transient {transient:.2e}, amplitudes {np.abs(q).reshape(N, -1)[:, -1]}")
    assert err.max() <= fit_err + transient + 1e-6
    # the fit error is what separates them (the march reproduces the fitted model's steady state)
    own = np.abs(amp - np.abs(qf)).max() / peak
    print(f"  |td − fd(fitted aero)|/peak = {own:.2e}, slowest decay σ = {sigma:.1f}/s "
          f"(root {lam[np.argmin(-lam.real)]:.1f})")
    assert own <= transient + 1e-6
    # against the kernel's own hysteretic structure (K̂(1+jg) + ΔK̂(1+jg_c), the frequency-domain
    # model of record): the viscous damping equals the hysteretic one at each assembly mode's own
    # frequency only.  Here g = g_c, so in the mass-normalised assembly modes Φ the two structures
    # differ by the diagonal D = j g Ω_m(Ω_m − Ω) (no cross terms), and q_h − q = Φ W_h⁻¹ D Φᵀ M̂ q
    # with W_h = Φᵀ Z_h Φ: |q_h − q| ≤ ‖Φ‖₂ ‖W_h⁻¹ D‖₂ ‖ΦᵀM̂q‖₂ (a bound in the modes, where a
    # far-off mode's large mismatch meets its large dynamic stiffness)
    import scipy.linalg as sla

    Kh = r.stiffness_matrix(True)
    qh = ker.solve(r.mass_matrix(), Kh, [Om])[0].reshape(-1) * a / r.velocity
    lam2, phi = sla.eigh(r.stiffness_matrix(False), r.mass_matrix())
    Om_m = np.sqrt(lam2)
    Wh = phi.T @ (Kh - Om**2 * r.mass_matrix() - Q[0]) @ phi
    g = float(r.damping[0])
    assert np.all(r.damping == g) and r.coupling.loss_factor == g  # the premise of the diagonal D
    D = np.diag(1j * g * Om_m * (Om_m - Om))
    visc = (np.linalg.norm(phi, 2) * np.linalg.norm(np.linalg.solve(Wh, D), 2)
            * np.linalg.norm(phi.T @ r.mass_matrix() @ q) / peak)
    err_h = np.abs(amp - np.abs(qh)).max() / peak
    print(f"  |td − fd(hysteretic)|/peak = {err_h:.2e}, viscous-vs-hysteretic bound {visc:.2e}")
    assert err_h <= fit_err + transient + visc + 1e-6
    # mistuned: the blades' amplitudes differ (not a tuned travelling wave)
    amps = np.abs(q).reshape(N, -1)
    assert np.ptp(amps[:, -1]) > 0.05 * amps[:, -1].max()
