"""Studies: many operating points, threshold searches or branches, run in parallel into a store.

:func:`run_study_file` runs the ``study:`` section of a configuration file (what
``texstab sweep`` does) and :func:`run_study` a validated configuration; the rotor-level
searches a study is made of are library functions of :mod:`texstab.system`
(:func:`threshold_search` for the minimum stable unbalance at one speed,
:func:`continue_orbit` for a branch; re-exported here), and
:func:`run_tasks` runs any picklable function of a :class:`Task` on loky or Dask
workers. Names are imported on first use (a worker imports only what its task needs).
"""

from texstab._exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    globals(),
    {
        "BACKENDS": ".dispatch",
        "DEFAULT_BRACKET": ".points",
        "BranchJob": "texstab.system.continuation",
        "OperatingPointJob": ".points",
        "RunStats": ".dispatch",
        "StudyInterrupted": ".study_file",
        "StudyProgress": ".progress",
        "Task": ".dispatch",
        "ThresholdJob": "texstab.system.threshold",
        "continue_orbit": "texstab.system.continuation",
        "run_chains": ".dispatch",
        "run_study": ".runner",
        "run_study_file": ".study_file",
        "run_study_points": ".dispatch",
        "run_tasks": ".dispatch",
        "study_text": ".study_file",
        "texture_variants": ".runner",
        "threshold_search": "texstab.system.threshold",
        "with_texture": ".runner",
    },
)
