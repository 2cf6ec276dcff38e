"""The configured rotor-bearing system: the rotor on its films, solved (texstab.system).

:class:`RotorBearingSystem` glues the Timoshenko rotor and one film model per bearing
into what :mod:`texstab.hbm` solves: static equilibrium, linear modes over speed
(Campbell diagram on rigid supports, springs or the linearised films), the
synchronous orbit with its Floquet multipliers, and time integration (the function
``simulate`` is in the submodule of the same name, and at the top level as
``texstab.simulate``). Names are imported on first use.
"""

from texstab._exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    globals(),
    {
        "AMPLITUDE_SAMPLES": ".operating_point",
        "BearingForces": ".forces",
        "CampbellData": ".linear",
        "Equilibrium": ".equilibrium",
        "EquilibriumError": ".equilibrium",
        "OnsetResult": ".equilibrium",
        "OperatingPoint": ".operating_point",
        "RotorBearingSystem": ".model",
        "RotorSummary": ".build",
        "SUPPORTS": ".linear",
        "Simulation": ".simulate",
        "campbell": ".linear",
        "film_bearing": ".build",
        "film_campbell": ".linear",
        "film_texture": ".build",
        "initial_state": ".simulate",
        "journal_orbits": ".operating_point",
        "linear_modes": ".equilibrium",
        "orbit_amplitudes": ".operating_point",
        "rotor_model": ".build",
        "solve_operating_point": ".operating_point",
        "static_equilibrium": ".equilibrium",
        "summarize": ".build",
        "whirl_onset": ".equilibrium",
    },
)
