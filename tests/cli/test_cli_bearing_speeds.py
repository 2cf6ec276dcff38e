"""``texstab bearing --speeds A:B:N``: the coefficient table, its JSON and CSV forms."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from click.testing import CliRunner

from texstab.cli.main import main
from texstab.config import load_config
from texstab.film.coefficients import coefficients_over_speed
from texstab.system.build import film_bearing

COLUMNS = ["speed_rad_s", "eccentricity", "attitude_deg", "load_N", "kxx_N_m", "kxy_N_m",
           "kyx_N_m", "kyy_N_m", "cxx_N_s_m", "cxy_N_s_m", "cyx_N_s_m", "cyy_N_s_m"]


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_json_and_csv_carry_the_library_table():
    args = ("bearing", "--load", "0.5", "--speeds", "1000:3000:3")
    d = json.loads(run(*args, "--json").output)
    assert d["at"] == {"load_N": 0.5} and d["cavitation"] == "reynolds"
    table = coefficients_over_speed(film_bearing(load_config(), 0), [1000, 2000, 3000], load=0.5)
    np.testing.assert_array_equal(d["speed_rad_s"], [1000.0, 2000.0, 3000.0])
    np.testing.assert_array_equal(d["kxy_N_m"], table.stiffness[:, 0, 1])
    np.testing.assert_array_equal(d["cyx_N_s_m"], table.damping[:, 1, 0])
    rows = list(csv.reader(io.StringIO(run(*args, "--csv").output)))
    assert rows[0] == COLUMNS and len(rows) == 4
    for name, column in zip(COLUMNS, zip(*rows[1:], strict=True), strict=True):
        np.testing.assert_allclose([float(v) for v in column], d[name], rtol=1e-9)
    text = run(*args).output
    assert "stiffness [N/m]" in text and "damping [N s/m]" in text and "Cyy" in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--tilt", "0.3:0.4"), "goes with --load or --eccentricity"),
        (("--load", "0.5", "--cavitation", "jfo"), "jfo has no damping"),
        (("--load", "0.5", "--plot", "x.png"), "not with --plot"),
        (("--load", "0.5", "--speed", "2000"), "not with --speed"),
        (("--eccentricity", "0.5", "--json", "--csv"), "one of --json and --csv"),
    ],
)
def test_refusals_name_the_option(extra, message):
    result = CliRunner().invoke(main, ["bearing", "--speeds", "1000:2000:2", *extra])
    assert result.exit_code == 2 and message in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_bad_speeds_and_csv_alone():
    bad = CliRunner().invoke(main, ["bearing", "--load", "0.5", "--speeds", "0:100:2"])
    assert bad.exit_code == 2 and "--speeds" in bad.output
    alone = CliRunner().invoke(main, ["bearing", "--load", "0.5", "--csv"])
    assert alone.exit_code == 2 and "--csv goes with --speeds" in alone.output
