"""Every command honours the bearing's cavitation model or refuses it: never a substitution.

Before issue 10, ``solve``, ``simulate``, ``modes --support film`` and every study
accepted ``cavitation: jfo`` and ran the Reynolds film instead: a wrong answer
without a word.  The harmonic balance (``solve``, studies) now runs the
mass-conserving film; time integration and the linearised equilibrium, which have
the Reynolds film only, refuse it naming the key.
"""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from texstab.cli.main import main
from texstab.config import load_config
from texstab.studies.runner import study_settings

JFO_B = "bearings[1].cavitation=jfo"
FAST = ("--harmonics", "3", "--samples", "16", "--set", "solver.floquet_modes=8")


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.mark.parametrize(
    ("args", "computation"),
    [
        (("simulate", "--speed", "2500", "--unbalance", "1g*mm", "--revolutions", "1"),
         "time integration"),
        (("modes", "--support", "film", "--speeds", "100,2500"), "linearised equilibrium"),
    ],
    ids=["simulate", "modes-film"],
)
def test_commands_without_the_jfo_film_refuse_it_naming_the_key(args, computation):
    result = run(*args, "--set", JFO_B)
    assert result.exit_code == 2, result.output
    assert "bearings[1].cavitation" in result.output
    assert computation in result.output
    assert "Traceback" not in result.output


def test_solve_runs_the_mass_conserving_film_and_says_so():
    result = run("solve", "--speed", "2500", "--unbalance", "1g*mm", "--cavitation", "jfo",
                 "--json", *FAST)
    assert result.exit_code == 0, result.output
    d = json.loads(result.output)
    assert d["cavitation"] == {"A": "jfo", "B": "jfo"}
    assert d["converged"] and d["stable"] is not None
    rey = json.loads(run("solve", "--speed", "2500", "--unbalance", "1g*mm", "--json",
                         *FAST).output)
    assert rey["cavitation"] == {"A": "reynolds", "B": "reynolds"}
    assert d["spectral_radius"] != pytest.approx(rey["spectral_radius"], rel=1e-3)


def test_study_settings_record_the_cavitation_model():
    cfg = load_config("studies/quick-grid.yaml", [JFO_B])
    assert study_settings(cfg)["cavitation"] == {"A": "reynolds", "B": "jfo"}


def test_steady_bearing_command_honours_jfo():
    result = run("bearing", "--cavitation", "jfo", "--eccentricity", "0.3", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["cavitation"] == "jfo"
