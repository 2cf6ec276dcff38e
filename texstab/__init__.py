"""texstab: nonlinear stability of small rotors on textured hydrodynamic journal bearings.

A configured rotor on its film bearings is solved by harmonic balance; Floquet
multipliers say whether the synchronous orbit is stable. One operating point of the
built-in reference rotor (Rebufa et al. 2016), SI units throughout::

    import texstab
    texstab.configure_process()                       # optional: the command's speed settings
    system = texstab.RotorBearingSystem.from_config(texstab.load_config())
    op = texstab.solve_operating_point(system, speed=2500.0, unbalance=1e-6)  # rad/s, kg m
    print(op.success, op.stable, op.spectral_radius, op.amplitudes.orbit_max)

Main entry points (each also in its sub-package; the full list with one line each is
``docs/api.md``):

* configuration: :func:`load_config` (a YAML file, or the reference rotor), ``overrides``
  in the ``--set`` syntax, :class:`Config` and its parts;
* the system: :class:`RotorBearingSystem`, :func:`solve_operating_point`,
  :func:`simulate`, :func:`static_equilibrium`, :func:`film_campbell`;
* stability boundaries: :func:`threshold_search` (minimum unbalance, paper Fig. 5),
  :func:`continue_orbit` (a branch with its bifurcations, Fig. 4);
* bearings: :class:`FilmBearing`, :func:`bearing_characteristics` (Reynolds or JFO,
  aligned or tilted, at an eccentricity or a load), :func:`design_chart`,
  :func:`coefficients_over_speed`, :func:`characteristics_at`, :func:`solve_jfo`, and
  :mod:`texstab.film`;
* studies: :func:`run_study_file` into an HDF5 :class:`ResultStore`, read back with
  :meth:`ResultStore.open_read`;
* figures (from plain arrays or a store; matplotlib figures returned, never shown):
  :func:`orbit_figure`, :func:`campbell_figure`, :func:`design_chart_figure`,
  :func:`threshold_figure`, :func:`plot_store`, ...

Every result has ``success``, ``message`` and ``wall_s`` (and ``status``, ``nit``,
``bifurcation`` where they apply; ``docs/results.md``): check ``success``, read
``message``; a failed point is a result, never an exception.

Importing texstab changes nothing in the process; :func:`configure_process` applies the
single-threaded BLAS and heap settings the ``texstab`` command runs with. Names are
imported on first use, so ``import texstab`` is fast.
"""

from texstab._exports import lazy_exports

_EXPORTS = {
    # configuration
    "BearingConfig": "texstab.config",
    "Config": "texstab.config",
    "ConfigError": "texstab.config",
    "FilmMeshConfig": "texstab.config",
    "SolverConfig": "texstab.config",
    "TextureConfig": "texstab.config",
    "UnbalanceConfig": "texstab.config",
    "UnitError": "texstab.config",
    "build_config": "texstab.config",
    "load_config": "texstab.config",
    "load_source": "texstab.config",
    "loads_config": "texstab.config",
    "parse_quantity": "texstab.config",
    "reference_rotor_text": "texstab.config",
    # the process
    "ProcessSettings": "texstab.process",
    "configure_process": "texstab.process",
    # the rotor-bearing system
    "CampbellData": "texstab.system.linear",
    "Equilibrium": "texstab.system.equilibrium",
    "OperatingPoint": "texstab.system.operating_point",
    "OrbitAmplitudes": "texstab.system.operating_point",
    "RotorBearingSystem": "texstab.system.model",
    "Simulation": "texstab.system.simulate",
    "campbell": "texstab.system.linear",
    "film_bearing": "texstab.system.build",
    "film_campbell": "texstab.system.linear",
    "journal_orbits": "texstab.system.operating_point",
    "simulate": "texstab.system.simulate",
    "solve_operating_point": "texstab.system.operating_point",
    "static_equilibrium": "texstab.system.equilibrium",
    "summarize": "texstab.system.build",
    "whirl_onset": "texstab.system.equilibrium",
    # stability boundaries
    "Branch": "texstab.hbm.continuation",
    "BranchJob": "texstab.system.continuation",
    "ThresholdJob": "texstab.system.threshold",
    "ThresholdResult": "texstab.hbm.threshold",
    "continue_orbit": "texstab.system.continuation",
    "period_doublings": "texstab.system.continuation",
    "threshold_search": "texstab.system.threshold",
    # bearings
    "BearingCharacteristics": "texstab.film",
    "CoefficientTable": "texstab.film",
    "FilmBearing": "texstab.film",
    "FilmMesh": "texstab.film",
    "FlowFactors": "texstab.film",
    "JfoSolution": "texstab.film",
    "Texture": "texstab.film",
    "bearing_characteristics": "texstab.film",
    "characteristics_at": "texstab.film",
    "coefficients_over_speed": "texstab.film",
    "design_chart": "texstab.film",
    "load_equilibrium": "texstab.film",
    "solve_jfo": "texstab.film",
    # studies and their store
    "PointRecord": "texstab.store",
    "ResultStore": "texstab.store",
    "StoreError": "texstab.store",
    "StudyResult": "texstab.store",
    "Task": "texstab.studies.dispatch",
    "compare_stores": "texstab.store.compare",
    "describe": "texstab.store",
    "run_study": "texstab.studies.runner",
    "run_study_file": "texstab.studies.study_file",
    "run_tasks": "texstab.studies.dispatch",
    # figures
    "campbell_figure": "texstab.plots.campbell",
    "continuation_figure": "texstab.plots.studies",
    "design_chart_figure": "texstab.plots.bearing",
    "flow_factor_figure": "texstab.plots.bearing",
    "grid_figure": "texstab.plots.studies",
    "orbit_figure": "texstab.plots.orbit",
    "plot_store": "texstab.plots.studies",
    "pressure_figure": "texstab.plots.bearing",
    "simulation_figure": "texstab.plots.orbit",
    "threshold_figure": "texstab.plots.studies",
}

_SUBPACKAGES = ("config", "film", "hbm", "plots", "process", "rotor", "store", "studies", "system")

_getattr, __dir__, __all__ = lazy_exports(globals(), _EXPORTS, _SUBPACKAGES)


def __getattr__(name: str):
    if name == "__version__":  # read on demand: importlib.metadata costs 30 ms to import
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("texstab")
        except PackageNotFoundError:  # running from a source tree that is not installed
            value = "0.0.0+unknown"
        globals()["__version__"] = value
        return value
    return _getattr(name)
