"""`cavitation: jfo` is refused, never silently replaced, by every dynamic command.

The mass-conserving film exists for steady films only (``texstab bearing
--cavitation jfo``).  Before this test existed, ``solve``, ``simulate``, ``modes
--support film`` and every study accepted ``cavitation: jfo`` and ran the Reynolds
film instead: a wrong answer without a word (issue 10).
"""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from texstab.cli.main import main

JFO_B = "bearings[1].cavitation=jfo"


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.mark.parametrize(
    "args",
    [
        ("solve", "--speed", "2500", "--unbalance", "1g*mm"),
        ("simulate", "--speed", "2500", "--unbalance", "1g*mm", "--revolutions", "1"),
        ("modes", "--support", "film", "--speeds", "100,2500"),
    ],
    ids=["solve", "simulate", "modes-film"],
)
def test_dynamic_commands_refuse_jfo_naming_the_key(args):
    result = run(*args, "--set", JFO_B)
    assert result.exit_code == 2, result.output
    assert "bearings[1].cavitation" in result.output
    assert "steady films only" in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize("study", ["quick-grid", "quick-fig5", "quick-fig4", "quick-fig6"])
def test_studies_refuse_jfo_before_creating_a_store(study, tmp_path):
    out = tmp_path / "x.h5"
    result = run("sweep", f"studies/{study}.yaml", "-o", str(out), "--quiet", "--set", JFO_B)
    assert result.exit_code == 2, result.output
    assert "bearings[1].cavitation" in result.output
    assert not out.exists()


def test_bisect_unbalance_refuses_jfo(tmp_path):
    out = tmp_path / "x.h5"
    result = run("bisect-unbalance", "--speeds", "2500:3000:2", "-o", str(out), "--quiet",
                 "--set", JFO_B)
    assert result.exit_code == 2, result.output
    assert "bearings[1].cavitation" in result.output
    assert not out.exists()


def test_steady_bearing_command_still_honours_jfo():
    """The steady JFO film is implemented: `bearing` runs it and says so."""
    result = run("bearing", "--cavitation", "jfo", "--eccentricity", "0.3", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["cavitation"] == "jfo"
