"""Blade structure: the typical section, the spanwise beam (finite elements), modes given
directly (an FE code's export), and the blade's P-coordinate interface to the rotor.

:func:`blade_from_model` turns the ``[blade]`` (and ``[stations]``) tables of a model
into a :class:`~cascade_sim.structure.blade.BladeStructure`.
"""

from __future__ import annotations

import math

import numpy as np

from .beam import BeamStations, beam_modes, strip_widths
from .coupling import DiskCoupling
from .blade import BladeStructure, Stations, general_blade, modal_blade, section_blade

__all__ = ["DiskCoupling", "BladeStructure", "Stations", "BeamStations", "beam_modes", "blade_from_model",
           "section_blade", "modal_blade", "general_blade", "strip_widths"]


def blade_from_model(model) -> BladeStructure:
    """The blade of a validated :class:`~cascade_sim.config.Model` (section, beam or modes)."""
    bl = model.blade
    kind = getattr(bl, "model", "section")
    if kind == "section":
        f_hz = {"bending": bl.bending_frequency, "torsion": bl.torsion_frequency}
        om = [2.0 * math.pi * f_hz[d] for d in bl.dofs]
        return section_blade(bl.dofs, bl.semi_chord, bl.mass, bl.elastic_axis, bl.static_unbalance,
                             bl.radius_of_gyration, np.asarray(om), np.asarray(bl.structural_damping, dtype=float))
    st = bl.stations
    n_st = st["radius"].size
    one = np.ones(n_st)

    def col(name, default=None):
        v = st.get(name)
        return default if v is None else np.asarray(v, dtype=float)

    rs = bl.reference_station % n_st
    vel, rho = col("velocity", one), col("density", one)
    geo = dict(radius=st["radius"], semi_chord=st["semi_chord"], elastic_axis=st["elastic_axis"],
               width=strip_widths(st["radius"]), velocity_ratio=vel / vel[rs], density_ratio=rho / rho[rs],
               gust_shape=col("gust", one), gap_chord=col("gap_chord"), stagger=col("stagger"),
               mach=col("mach"))
    if kind == "beam":
        beam = BeamStations(radius=st["radius"], semi_chord=st["semi_chord"], elastic_axis=st["elastic_axis"],
                            mass=st["mass"], static_unbalance=col("static_unbalance", 0 * one),
                            torsional_inertia=st["torsional_inertia"], EI=st["EI"], GJ=st["GJ"])
        md = beam_modes(beam, bl.n_modes)
        stations = Stations(h=md.h, alpha=md.alpha, **geo)
        return modal_blade("beam", md.omega, md.modal_mass, np.asarray(bl.structural_damping, dtype=float),
                           stations, mass_per_span=float(st["mass"][rs]), reference_station=rs,
                           reference_mode=bl.reference_mode)
    from .modes import read_modes

    md = read_modes(bl.modes_file, st["radius"])
    g = np.asarray(bl.structural_damping, dtype=float) if bl.structural_damping else md.damping
    stations = Stations(h=md.h, alpha=md.alpha, **geo)
    return modal_blade("modes", md.omega, md.modal_mass, g, stations, mass_per_span=bl.mass,
                       reference_station=rs, reference_mode=bl.reference_mode)
