"""The ``texstab`` command: a thin layer that parses arguments and calls the library.

The command is an application, so it configures its own process, first thing and
before numpy is imported (BLAS reads its thread variables when it is loaded): one
BLAS thread and glibc heap thresholds (:func:`texstab.process.configure_process`),
and matplotlib's non-interactive backend for ``--plot`` (unless ``MPLBACKEND`` is
set). Study workers inherit the environment and apply the heap setting themselves.
"""

from __future__ import annotations

import os

from texstab.process import configure_process

configure_process()
os.environ.setdefault("MPLBACKEND", "Agg")

import click  # noqa: E402

from texstab import __version__  # noqa: E402

from .bearing import bearing  # noqa: E402
from .check import check  # noqa: E402
from .common import TexstabGroup  # noqa: E402
from .criticality import criticality  # noqa: E402
from .flow_factors import flow_factors_command  # noqa: E402
from .modes import modes  # noqa: E402
from .simulate import simulate  # noqa: E402
from .solve import solve  # noqa: E402
from .study import bisect_unbalance, compare, export, info, plot, sweep  # noqa: E402


@click.group(cls=TexstabGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="texstab")
def main() -> None:
    """Nonlinear stability of small rotors on textured hydrodynamic journal bearings.

    Commands that take a CONFIG file use the built-in reference rotor (paper
    Table 2, reconstructed layout) when none is given.
    """


main.add_command(check)
main.add_command(modes)
main.add_command(solve)
main.add_command(simulate)
main.add_command(sweep)
main.add_command(bisect_unbalance)
main.add_command(info)
main.add_command(plot)
main.add_command(compare)
main.add_command(criticality)
main.add_command(export)
main.add_command(bearing)
main.add_command(flow_factors_command)


if __name__ == "__main__":
    main()
