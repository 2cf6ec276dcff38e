"""Figures (matplotlib), drawn from plain arrays or a result store; nothing here solves.

Each function returns a :class:`matplotlib.figure.Figure` (shown by a notebook, or
written with :func:`save`); the backend is the user's choice (the ``texstab`` command
uses Agg). :func:`plot_store` draws the figure of a stored study (paper Figs. 4-6 or a
grid) into files. Names are imported on first use (matplotlib is loaded only then).
"""

from texstab._exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    globals(),
    {
        "campbell_figure": ".campbell",
        "continuation_figure": ".studies",
        "design_chart_figure": ".bearing",
        "flow_factor_figure": ".bearing",
        "grid_figure": ".studies",
        "orbit_figure": ".orbit",
        "plot_store": ".studies",
        "pressure_figure": ".bearing",
        "save": ".campbell",
        "simulation_figure": ".orbit",
        "threshold_figure": ".studies",
    },
)
