"""Command layer: `texstab bearing` and `texstab flow-factors` against the library."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner

from texstab.cli.main import main
from texstab.config import load_config
from texstab.film.characteristics import characteristics_at, equilibrium
from texstab.film.jfo import solve_jfo
from texstab.film.steady import bearing_characteristics
from texstab.plots.bearing import design_chart_figure, flow_factor_figure, pressure_figure
from texstab.system import build

POINT_KEYS = {
    "eccentricity", "position_angle_deg", "attitude_deg", "load_N", "load_vector_N",
    "sommerfeld", "h_min", "h_min_m", "p_max_Pa", "p_max_gauge_Pa", "p_max_theta_deg",
    "p_max_zeta", "cavitated_fraction", "friction_torque_N_m", "petroff_torque_N_m",
    "friction_coefficient", "side_flow_m3_s", "stiffness_N_m", "damping_N_s_m",
    "stiffness_dimensionless", "damping_dimensionless", "coefficients_dimensionless", "sources",
}
SPEED = 2500.0  # the reference rotor's configured speed


@pytest.fixture(autouse=True)
def cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path_factory.getbasetemp() / "ff-cache"))


@pytest.fixture
def run():
    runner = CliRunner()

    def invoke(*args: str):
        return runner.invoke(main, list(args), catch_exceptions=False)

    return invoke


def run_json(run, *args: str) -> dict:
    result = run(*args, "--json")
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def film(*overrides: str):
    return build.film_bearing(load_config(None, overrides), 0)


def journal(data: dict) -> np.ndarray:
    c = film().clearance
    a = np.radians(data["position_angle_deg"])
    return data["eccentricity"] * c * np.array([np.cos(a), np.sin(a), 0.0, 0.0])


def test_eccentricity_point_matches_library(run) -> None:
    data = run_json(run, "bearing", "--eccentricity", "0.5")
    assert set(data) >= POINT_KEYS | {"bearing", "speed_rad_s", "cavitation", "texture"}
    assert (data["bearing"], data["speed_rad_s"], data["cavitation"]) == ("A", SPEED, "reynolds")
    assert data["eccentricity"] == pytest.approx(0.5, rel=1e-12)
    # default placement: the film load is vertical, so the attitude is the angle from -y
    wx, wy = data["load_vector_N"]
    assert abs(wx) < 1e-3 * abs(wy) and wy < 0
    assert data["position_angle_deg"] == pytest.approx(-90 + data["attitude_deg"], abs=0.1)
    ch = characteristics_at(film(), journal(data), SPEED)
    assert data["load_N"] == pytest.approx(ch.load_magnitude, rel=1e-9)
    assert data["sommerfeld"] == pytest.approx(ch.sommerfeld, rel=1e-9)
    assert data["friction_coefficient"] == pytest.approx(ch.friction_coefficient, rel=1e-9)
    assert data["side_flow_m3_s"] == pytest.approx(ch.side_flow, rel=1e-9)
    assert data["p_max_Pa"] == pytest.approx(ch.p_max, rel=1e-9)
    assert data["h_min"] == pytest.approx(0.5) and data["h_min_m"] == pytest.approx(5e-6)
    np.testing.assert_allclose(data["stiffness_N_m"], ch.stiffness, rtol=1e-8)
    np.testing.assert_allclose(data["damping_N_s_m"], ch.damping, rtol=1e-8)
    np.testing.assert_allclose(data["stiffness_dimensionless"], ch.stiffness_dimensionless,
                               rtol=1e-8)
    co = data["coefficients_dimensionless"]
    assert list(co) == ["Kxx", "Kxy", "Kyx", "Kyy", "Cxx", "Cxy", "Cyx", "Cyy"]
    assert co["Kyx"] == pytest.approx(ch.stiffness_dimensionless[1, 0], rel=1e-8)
    assert co["Cyy"] == pytest.approx(ch.damping_dimensionless[1, 1], rel=1e-8)


def test_attitude_places_the_line_of_centres(run) -> None:
    data = run_json(run, "bearing", "--eccentricity", "0.3", "--attitude", "60")
    assert data["position_angle_deg"] == pytest.approx(-30.0)


def test_load_point_is_the_equilibrium(run) -> None:
    data = run_json(run, "bearing", "--load", "5", "--speed", "3000")
    assert data["speed_rad_s"] == 3000.0
    assert data["load_N"] == pytest.approx(5.0, rel=1e-8)
    np.testing.assert_allclose(data["load_vector_N"], [0.0, -5.0], atol=1e-8)
    q = equilibrium(film(), np.array([0.0, -5.0]), 3000.0)
    np.testing.assert_allclose(journal(data)[:2], q[:2], rtol=1e-6, atol=1e-12)


def test_jfo_outputs_and_their_sources(run) -> None:
    data = run_json(run, "bearing", "--eccentricity", "0.6", "--cavitation", "jfo")
    assert data["cavitation"] == "jfo"
    assert data["damping_N_s_m"] is None and data["coefficients_dimensionless"]["Cxx"] is None
    assert "not available with jfo" in data["sources"]["damping"]
    assert "exact" in data["sources"]["stiffness"]
    assert "reynolds" in data["sources"]["friction_torque_N_m, side_flow_m3_s"]
    sol = solve_jfo(film(), journal(data), SPEED)
    assert data["load_N"] == pytest.approx(float(np.hypot(*sol.force[:2])), rel=1e-9)
    wx, _ = data["load_vector_N"]
    assert abs(wx) < 1e-3 * data["load_N"]  # placed where the JFO load is vertical
    # the mass-conserving film differs from Swift-Stieber, but not by much at e = 0.6
    reyn = run_json(run, "bearing", "--eccentricity", "0.6")
    assert data["load_N"] == pytest.approx(reyn["load_N"], rel=0.1)
    np.testing.assert_allclose(data["stiffness_N_m"], reyn["stiffness_N_m"],
                               atol=0.25 * np.abs(reyn["stiffness_N_m"]).max())


def test_jfo_load_equilibrium(run) -> None:
    data = run_json(run, "bearing", "--load", "8", "--cavitation", "jfo")
    np.testing.assert_allclose(data["load_vector_N"], [0.0, -8.0], atol=1e-7)


def test_tilted_journal(run, tmp_path) -> None:
    plot = tmp_path / "tilt.png"
    data = run_json(run, "bearing", "--tilt", "0.4:0.1", "--plot", str(plot))
    assert data["edge_eccentricities"] == [0.4, 0.1]
    assert data["eccentricity"] == pytest.approx(0.25)
    assert data["h_min"] == pytest.approx(0.6)
    assert np.abs(data["moment_N_m"]).max() > 0
    assert np.shape(data["stiffness_full_N_m"]) == (4, 4)
    assert data["friction_coefficient"] is None
    assert "tilted" in data["sources"]["friction_torque_N_m, friction_coefficient, side_flow_m3_s"]
    assert plot.stat().st_size > 20_000


def test_sweep_table_json_and_chart(run, tmp_path) -> None:
    plot = tmp_path / "chart.png"
    data = run_json(run, "bearing", "--sweep-eccentricity", "0.2:0.6:3", "--plot", str(plot))
    points = data["points"]
    assert [p["eccentricity"] for p in points] == pytest.approx([0.2, 0.4, 0.6])
    assert all(set(p) >= POINT_KEYS for p in points)
    s = [p["sommerfeld"] for p in points]
    assert s[0] > s[1] > s[2]  # heavier loads at larger eccentricity
    assert plot.stat().st_size > 20_000
    result = run("bearing", "--sweep-eccentricity", "0.2:0.6:3")
    assert result.exit_code == 0
    for word in ("design chart", "Kxy", "Cyy", "attitude"):
        assert word in result.output


def test_table_output_and_pressure_plot(run, tmp_path) -> None:
    plot = tmp_path / "p.png"
    result = run("bearing", "--eccentricity", "0.5", "--plot", str(plot))
    assert result.exit_code == 0, result.output
    for word in ("Sommerfeld", "attitude angle [deg]", "K [N/m]", "D C Omega/W"):
        assert word in result.output
    assert plot.stat().st_size > 20_000


def test_texture_option(run) -> None:
    smooth = run_json(run, "bearing", "--eccentricity", "0.3")
    trans = run_json(run, "bearing", "--eccentricity", "0.3", "--texture", "transverse:0.5")
    assert trans["texture"] == {"kind": "transverse", "amplitude": 0.5}
    assert trans["load_N"] != pytest.approx(smooth["load_N"], rel=1e-3)
    ch = characteristics_at(film("bearings[0].texture={kind: transverse, amplitude: 0.5}"),
                            journal(trans), SPEED)
    assert trans["load_N"] == pytest.approx(ch.load_magnitude, rel=1e-9)
    dimples = run_json(run, "bearing", "--eccentricity", "0.3", "--texture", "sinusoid_2d:0.3",
                       "--set", "bearings[0].texture.cell_resolution=16")
    assert dimples["texture"]["kind"] == "sinusoid_2d"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        ((), "exactly one of"),
        (("--eccentricity", "0.5", "--load", "3"), "exactly one of"),
        (("--eccentricity", "1.2"), "must lie in (0, 1)"),
        (("--eccentricity", "0.5", "--bearing", "Z"), "no bearing 'Z'; defined: A, B"),
        (("--eccentricity", "0.5", "--texture", "transversal:0.5"), "did you mean 'transverse'"),
        (("--eccentricity", "0.5", "--texture", "transverse:1.5"), "below 1"),
        (("--eccentricity", "0.7", "--texture", "transverse:0.5"), "film contact"),
        (("--load", "1e5"), "--load"),
        (("--load", "-2"), "must be positive"),
        (("--load", "3", "--attitude", "10"), "--attitude"),
        (("--sweep-eccentricity", "0.2:1.2:3"), "every value must lie in (0, 1)"),
        (("--sweep-eccentricity", "a:b"), "START:STOP:COUNT"),
        (("--tilt", "0.4"), "E1:E2"),
        (("--tilt", "0:0"), "the journal is centred"),
        (("--eccentricity", "1e-13"), "carries no load"),
        (("--eccentricity", "0.5", "--speed", "3m/s"), "not an angular speed"),
        (("--eccentricity", "0.5", "--cavitation", "gumbel"), "gumbel"),
        (("--eccentricity", "0.5", "--set", "bearings[0].clearance=-1um"), "must be positive"),
    ],
)
def test_bearing_errors_are_clean(run, args, fragment) -> None:
    result = run("bearing", *args)
    assert result.exit_code == 2, result.output
    assert fragment in result.output
    assert "Traceback" not in result.output


def test_flow_factors_closed_form(run, tmp_path) -> None:
    plot = tmp_path / "ff.png"
    data = run_json(run, "flow-factors", "--texture", "transverse", "--amplitude", "0.5",
                    "--cell-resolution", "32", "--h-range", "0.6:2:8", "--plot", str(plot))
    assert set(data) >= {"texture", "amplitude", "h0", "cell", "table", "closed_form",
                         "relative_error", "contact_gap", "table_range", "table_nodes"}
    h = np.array(data["h0"])
    np.testing.assert_allclose(h, np.linspace(0.6, 2.0, 8))
    assert data["contact_gap"] == pytest.approx(0.5)
    assert data["table_range"] == pytest.approx([0.52, 2.05])  # contact + margin to h_max
    a11 = 2 * (h**2 - 0.25) ** 2.5 / (2 * h**2 + 0.25)  # paper Table 1
    np.testing.assert_allclose(data["closed_form"]["a11"], a11, rtol=1e-12)
    err = data["relative_error"]
    # 1e-6 on a 32 x 32 cell away from contact (it degrades as h0 -> hr: 1e-2 at h0 = 0.52)
    assert max(err["cell_vs_closed_form"].values()) < 1e-5
    assert max(err["table_vs_cell"].values()) < 1e-5
    assert plot.stat().st_size > 20_000


def test_flow_factors_dimples_and_range(run) -> None:
    data = run_json(run, "flow-factors", "--texture", "dimples", "--amplitude", "0.4",
                    "--dimple-radius", "0.25", "--cell-resolution", "16", "--h-range",
                    "0.5:1.5:5")
    assert data["closed_form"] is None and data["relative_error"]["cell_vs_closed_form"] is None
    assert data["params"] == {"radius": 0.25}
    assert data["h0"] == pytest.approx([0.5, 0.75, 1.0, 1.25, 1.5])
    # a centred circular dimple in a square cell is isotropic, and every factor grows with h0
    np.testing.assert_allclose(data["cell"]["a11"], data["cell"]["a22"], rtol=1e-10)
    for name in ("a11", "b1"):
        assert np.all(np.diff(data["cell"][name]) > 0)
    result = run("flow-factors", "--texture", "dimples", "--amplitude", "0.4",
                 "--cell-resolution", "16")
    assert result.exit_code == 0 and "table vs cell" in result.output


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--texture", "grooves"), "needs an amplitude"),
        (("--texture", "grooves", "--amplitude", "0.3", "--dimple-radius", "0.2"),
         "--dimple-radius"),
        (("--texture", "dimples", "--amplitude", "1.0"), "below 1"),
        (("--texture", "transverse", "--amplitude", "0.5", "--h-range", "0.3:1:5"),
         "the table covers"),
        (("--texture", "transverse", "--amplitude", "0.5", "--h-range", "1:2"),
         "START:STOP:COUNT"),
        (("--texture", "chevrons", "--amplitude", "0.5"), "chevrons"),
    ],
)
def test_flow_factor_errors_are_clean(run, args, fragment) -> None:
    result = run("flow-factors", *args)
    assert result.exit_code == 2, result.output
    assert fragment in result.output
    assert "Traceback" not in result.output


def _labelled(fig: matplotlib.figure.Figure) -> None:
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        assert ax.get_xlabel() and ax.get_ylabel(), ax.get_title()
        assert ax.has_data() or ax.texts


def test_figures_have_labelled_axes() -> None:
    th = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    z = np.linspace(-2.5, 2.5, 5)
    p = np.cos(th)[None, :] * np.ones((5, 1))
    _labelled(pressure_figure(th, z, p, p < 0))
    e = np.array([0.2, 0.5])
    k = np.ones((2, 2, 2))
    _labelled(design_chart_figure(e, [1.0, 0.3], [80.0, 60.0], k, k))
    _labelled(design_chart_figure(e, [1.0, 0.3], [80.0, 60.0], k, None))
    h = np.linspace(0.6, 2, 4)
    f = {"a11": h**3, "a22": h**3, "b1": h}
    _labelled(flow_factor_figure(h, f, f, f, h, 0.5))


def test_bearing_choice_and_configured_cavitation(run) -> None:
    b = run_json(run, "bearing", "--eccentricity", "0.4", "--bearing", "B")
    assert b["bearing"] == "B"
    jfo = run_json(run, "bearing", "--eccentricity", "0.4", "--set", "bearings[0].cavitation=jfo")
    assert jfo["cavitation"] == "jfo" and jfo["damping_N_s_m"] is None
    forced = run_json(run, "bearing", "--eccentricity", "0.4", "--cavitation", "reynolds",
                      "--set", "bearings[0].cavitation=jfo")
    assert forced["cavitation"] == "reynolds" and forced["damping_N_s_m"] is not None


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [
        (("--eccentricity", "0.6", "--cavitation", "jfo"),
         {"eccentricity": 0.6, "cavitation": "jfo"}),
        (("--load", "8", "--cavitation", "jfo"), {"load": 8.0, "cavitation": "jfo"}),
        (("--tilt", "0.4:0.1", "--attitude", "30"), {"tilt": (0.4, 0.1), "attitude_deg": 30.0}),
        (("--tilt", "0.4:0.1", "--cavitation", "jfo"), {"tilt": (0.4, 0.1), "cavitation": "jfo"}),
    ],
)
def test_the_command_prints_the_library_characteristics(run, args, kwargs) -> None:
    """Every mode's JSON is texstab.film.bearing_characteristics' result, to the bit."""
    data = run_json(run, "bearing", *args)
    ch = bearing_characteristics(film(), SPEED, **kwargs)
    assert data["load_vector_N"] == ch.load.tolist()
    assert data["position_angle_deg"] == ch.position_angle_deg
    assert (data["sommerfeld"], data["h_min"]) == (ch.sommerfeld, ch.h_min_ratio)
    assert data["p_max_Pa"] == ch.p_max and data["cavitated_fraction"] == ch.cavitated_fraction
    assert data["stiffness_N_m"] == ch.stiffness.tolist()
    assert data["damping_N_s_m"] == (None if ch.damping is None else ch.damping.tolist())
    assert data["friction_torque_N_m"] == ch.friction_torque
    assert data["sources"] == dict(ch.sources)
    if "tilt" in kwargs:
        assert data["moment_N_m"] == ch.moment.tolist()
        assert data["stiffness_full_N_m"] == ch.stiffness_full.tolist()
