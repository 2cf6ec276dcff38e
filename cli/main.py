"""The ``texstab`` command: a thin layer that parses arguments and calls the library."""

from __future__ import annotations

import click

from texstab import __version__

from .bearing import bearing
from .check import check
from .common import TexstabGroup
from .flow_factors import flow_factors_command
from .modes import modes
from .simulate import simulate
from .solve import solve
from .study import bisect_unbalance, compare, export, info, plot, sweep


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
main.add_command(export)
main.add_command(bearing)
main.add_command(flow_factors_command)


if __name__ == "__main__":
    main()
