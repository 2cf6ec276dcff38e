"""Command layer: check and modes on the built-in rotor, errors as clean messages."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from texstab.cli.main import main


@pytest.fixture
def run():
    runner = CliRunner()

    def invoke(*args: str):
        return runner.invoke(main, list(args), catch_exceptions=False)

    return invoke


def test_check_builtin_rotor(run):
    result = run("check")
    assert result.exit_code == 0, result.output
    assert "configuration is valid" in result.output
    data = json.loads(run("check", "--json").output)
    assert data["nodes"] == 27 and data["dofs"] == 108
    total = sum(data["bearing_reactions_N"].values()) + sum(data["coupling_reactions_N"].values())
    assert total == pytest.approx(data["weight_N"], rel=1e-10)


def test_check_with_override_and_file(run):
    data = json.loads(run("check", "studies/paper-rotor-overhung.yaml", "--json",
                          "--set", "bearings[0].clearance=12um").output)
    assert data["name"] == "paper-rotor-overhung"
    # the overhung disk loads the outboard bearing B more than A
    assert data["bearing_reactions_N"]["B"] > data["bearing_reactions_N"]["A"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("check", "--set", "bearings[0].clearence=12um"), "did you mean 'clearance'"),
        (("check", "--set", "bearings[0].clearance=-3um"), "must be positive"),
        (("check", "no-such-file.yaml"), "cannot read configuration file"),
        (("modes", "--set", "speed=3 m/s"), "not an angular speed"),
        (("modes", "--speeds", "3000:0:4"), "strictly increasing speeds"),
        (("modes", "--speeds", "0:3000:0"), "write START:STOP:COUNT"),
    ],
)
def test_errors_are_clean(run, args, fragment):
    result = run(*args)
    assert result.exit_code == 2
    assert fragment in result.output
    assert "Traceback" not in result.output


def test_modes_json_keys_and_plot(run, tmp_path):
    plot = tmp_path / "campbell.png"
    result = run("modes", "--speeds", "0:3000:4", "--json", "--plot", str(plot))
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) >= {"speeds", "frequencies_rad_s", "whirl", "log_dec"}
    assert data["speeds"] == [0.0, 1000.0, 2000.0, 3000.0]
    for freqs, whirl in zip(data["frequencies_rad_s"], data["whirl"], strict=True):
        assert freqs == sorted(freqs)
        assert set(whirl) <= {"forward", "backward", "mixed"}
    assert plot.stat().st_size > 10_000


def test_modes_supports(run):
    free = json.loads(run("modes", "--support", "free", "--speeds", "0", "--json").output)
    springs = json.loads(run("modes", "--support", "springs", "--bearing-stiffness", "1e5",
                             "--speeds", "0", "--json").output)
    rigid = json.loads(run("modes", "--speeds", "0", "--json").output)
    f0 = [f[0] for f in (free["frequencies_rad_s"], springs["frequencies_rad_s"],
                         rigid["frequencies_rad_s"])]
    assert f0[0] < f0[1] < f0[2]  # stiffer supports, higher first frequency
    result = run("modes", "--support", "springs")
    assert result.exit_code == 2 and "--bearing-stiffness" in result.output


def test_modes_on_the_film_shows_the_whirl_onset(run):
    """Film support: the least-damped forward mode near half speed changes log-dec sign."""
    data = json.loads(run("modes", "--support", "film", "--speeds", "100,300,2500",
                          "--modes", "3", "--json").output)
    (onset,) = data["critical_speeds_rad_s"]
    assert 100 < onset < 300
    for w, freqs, decs, whirl in zip(data["speeds"], data["frequencies_rad_s"], data["log_dec"],
                                     data["whirl"], strict=True):
        j = int(np.argmin(decs))
        assert whirl[j] == "forward"
        assert freqs[j] == pytest.approx(w / 2, rel=0.05)  # oil whirl at about half speed
        assert (decs[j] < 0) == (w > onset)
