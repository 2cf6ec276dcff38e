"""Spring supports, damping ratio / log decrement, argument checks of ``modes``.

Reference: a short thick (practically rigid) shaft on two equal springs k with
dampers c at its ends: translation w_t = sqrt(2k/m), zeta_t = 2c/(2 sqrt(2k m));
conical w_c = sqrt(2k a^2/Id), zeta_c = 2c a^2/(2 sqrt(2k a^2 Id)), a = L/2,
Id about the centre (rigid-body formulas, independent of the FE code).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from texstab.rotor import (
    GroundSpring,
    Material,
    ShaftSection,
    assemble_rotor,
    campbell_data,
    modes,
)

STEEL = Material(E=2.11e11, nu=0.3, rho=7800.0)
L, R, K, C = 0.1, 0.02, 1e4, 2.0


def _model():
    dampers = [GroundSpring(z, 0.0, 0.0, c_radial=C) for z in (0.0, L)]
    return assemble_rotor([ShaftSection(L, R, 0.0, STEEL, L / 6)], springs=dampers)


def test_rigid_rotor_on_damped_springs() -> None:
    model = _model()
    res = modes(model, 0.0, supports="springs", support_positions=[0.0, L],
                support_stiffness=K, n_modes=4)[0]
    m = STEEL.rho * math.pi * R**2 * L
    Id = m * L**2 / 12 + STEEL.rho * math.pi * R**4 / 4 * L
    a = L / 2
    wt, wc = math.sqrt(2 * K / m), math.sqrt(2 * K * a**2 / Id)
    zt, zc = 2 * C / (2 * math.sqrt(2 * K * m)), 2 * C * a**2 / (2 * math.sqrt(2 * K * a**2 * Id))
    order = [(wt, zt), (wc, zc)] if wt < wc else [(wc, zc), (wt, zt)]
    # The shaft's flexibility shifts the FE values by a few (w/w_elastic)^2 ~ 1e-5
    # (it scales as 1/E: checked with a 100x stiffer shaft), hence rel = 1e-4.
    for j, (w0, z0) in enumerate(order):
        wd = w0 * math.sqrt(1 - z0**2)
        for k in (2 * j, 2 * j + 1):  # two planes
            assert res.frequencies[k] == pytest.approx(wd, rel=1e-4)
            assert res.damping_ratios[k] == pytest.approx(z0, rel=1e-4)
            delta = 2 * math.pi * z0 / math.sqrt(1 - z0**2)
            assert res.log_decrements[k] == pytest.approx(delta, rel=1e-4)
            # identity delta = -2 pi Re/Im holds to rounding
            lam = res.eigenvalues[k]
            assert res.log_decrements[k] == pytest.approx(-2 * math.pi * lam.real / lam.imag,
                                                          rel=1e-14)
    assert res.n_rigid == 0 and res.stable


def test_argument_checks() -> None:
    model = _model()
    with pytest.raises(ValueError, match="free"):
        modes(model, 0.0, supports="free", support_positions=[0.0])
    with pytest.raises(ValueError):
        modes(model, 0.0, supports="rigid")
    with pytest.raises(ValueError):
        modes(model, 0.0, supports="springs", support_positions=[0.0], support_stiffness=0.0)
    with pytest.raises(ValueError):
        modes(model, 0.0, supports="bogus", support_positions=[0.0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="no node"):
        modes(model, 0.0, supports="rigid", support_positions=[0.0123])


def test_one_result_per_speed_and_rigid_count() -> None:
    model = _model()
    speeds = np.array([0.0, 10.0, 20.0])
    res = modes(model, speeds, n_modes=3)
    assert [r.speed for r in res] == list(speeds)
    assert all(r.frequencies.size == 3 and r.shapes.shape == (model.n_dof, 3) for r in res)
    # free rotor with dampers only: all 4 rigid motions deflated, rest elastic
    assert all(r.n_rigid == 4 for r in res)
    one = modes(model, 0.0, supports="rigid", support_positions=[0.05])[0]
    assert one.n_rigid == 2  # tilt about the single pin, in both planes


def test_campbell_data_arrays() -> None:
    model = _model()
    res = modes(model, [0.0, 50.0, 100.0], supports="springs", support_positions=[0.0, L],
                support_stiffness=K, n_modes=4)
    cd = campbell_data(res)
    assert cd.frequencies.shape == (3, 4) and cd.whirl.shape == (3, 4)
    np.testing.assert_array_equal(cd.speeds, [0.0, 50.0, 100.0])
    np.testing.assert_array_equal(cd.frequencies[1], res[1].frequencies)
    assert cd.whirl[2, 1] == res[2].whirl[1]
    padded = campbell_data(res, n_modes=6)
    assert np.isnan(padded.frequencies[:, 4:]).all() and padded.whirl[0, 5] == ""
