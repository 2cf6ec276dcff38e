"""Every command honours the bearing's cavitation model or refuses it: never a substitution.

Before issue 10, ``solve``, ``simulate``, ``modes --support film`` and every study
accepted ``cavitation: jfo`` and ran the Reynolds film instead: a wrong answer
without a word.  The harmonic balance (``solve``, studies) and time integration now
run the mass-conserving film; the linearised equilibrium (``modes --support
film``), which has the Reynolds film only, refuses it naming the key.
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


def test_linearised_equilibrium_refuses_jfo_naming_the_key():
    result = run("modes", "--support", "film", "--speeds", "100,2500", "--set", JFO_B)
    assert result.exit_code == 2, result.output
    assert "bearings[1].cavitation" in result.output
    assert "linearised equilibrium" in result.output
    assert "Traceback" not in result.output


def test_simulate_with_jfo_needs_an_orbit_start_and_runs_from_it():
    base = ("simulate", "--speed", "2500", "--unbalance", "1g*mm", "--revolutions", "1",
            "--steps", "32", "--cavitation", "jfo")
    refused = run(*base)
    assert refused.exit_code != 0 and "--from hbm" in refused.output
    assert "Traceback" not in refused.output
    ran = run(*base, "--from", "hbm", "--json", "--set", "solver.harmonics=3",
              "--set", "solver.samples=16", "--set", "solver.floquet_modes=8")
    assert ran.exit_code == 0, ran.output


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


def test_continuation_study_runs_with_jfo_films(tmp_path):
    """A continuation in speed on mass-conserving films: the number of multipliers stays
    that of the rotor model along the branch (the film's own, whose number follows the
    ruptured area, are left out), so the bifurcation tracking runs."""
    from texstab.store import ResultStore

    out = tmp_path / "c.h5"
    result = run(
        "sweep", "studies/quick-fig4.yaml", "-o", str(out), "--quiet", "--backend", "serial",
        "--set", "bearings[*].cavitation=jfo", "--set", "study.period_doubling=false",
        "--set", "study.start=2700 rad/s", "--set", "study.stop=2730 rad/s",
        "--set", "study.textures=[{kind: longitudinal, amplitude: 0.5}]",
    )
    assert result.exit_code == 0, result.output
    with ResultStore.open_read(out) as store:
        (record,) = store.records()
        assert record.ok and record.scalars["n_points"] >= 2
        assert store.settings["cavitation"] == {"A": "jfo", "B": "jfo"}
