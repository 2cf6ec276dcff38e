"""The configured rotor-bearing system: the rotor on its films, solved (texstab.system).

:class:`RotorBearingSystem` glues the Timoshenko rotor and one film model per bearing
into what :mod:`texstab.hbm` solves: static equilibrium, linear modes over speed
(Campbell diagram on rigid supports, springs or the linearised films), the
synchronous orbit with its Floquet multipliers, its continuation in a parameter
(:func:`continue_orbit`) and the minimum stable unbalance (:func:`threshold_search`),
and time integration (the function ``simulate`` is in the submodule of the same
name, and at the top level as ``texstab.simulate``). Results share one vocabulary
(``success``, ``status``, ``message``, ``nit``, ``bifurcation``, ``wall_s``:
docs/results.md). Names are imported on first use.
"""

from texstab._exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    globals(),
    {
        "AMPLITUDE_SAMPLES": ".operating_point",
        "BearingAmplitudes": ".operating_point",
        "BearingForces": ".forces",
        "BranchJob": ".continuation",
        "CampbellData": ".linear",
        "DiskAmplitudes": ".operating_point",
        "Equilibrium": ".equilibrium",
        "EquilibriumError": ".equilibrium",
        "OnsetResult": ".equilibrium",
        "OperatingPoint": ".operating_point",
        "OrbitAmplitudes": ".operating_point",
        "RotorBearingSystem": ".model",
        "RotorSummary": ".build",
        "SUPPORTS": ".linear",
        "Simulation": ".simulate",
        "ThresholdJob": ".threshold",
        "campbell": ".linear",
        "continue_orbit": ".continuation",
        "film_bearing": ".build",
        "film_campbell": ".linear",
        "film_texture": ".build",
        "initial_state": ".simulate",
        "journal_orbits": ".operating_point",
        "linear_modes": ".equilibrium",
        "orbit_amplitudes": ".operating_point",
        "orbit_radii": ".continuation",
        "orbit_stability": ".operating_point",
        "period_doublings": ".continuation",
        "rotor_model": ".build",
        "solve_operating_point": ".operating_point",
        "static_equilibrium": ".equilibrium",
        "summarize": ".build",
        "threshold_search": ".threshold",
        "whirl_onset": ".equilibrium",
    },
)
