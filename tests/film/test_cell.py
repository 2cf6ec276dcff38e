"""Numerical cell problems against the closed forms, bounds and the film solver."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.cell import (
    CellGrid,
    solve_cell,
    tabulate,
    tabulated_texture,
    texture_shape,
)
from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import Texture, flow_factors
from texstab.testing import record_validation

from .test_flow_factors import cell_averages


@pytest.mark.parametrize("h0", [0.45, 0.7, 1.0, 1.9])
@pytest.mark.parametrize(
    ("shape", "kind"),
    [("sinusoid_transverse", "transverse"), ("sinusoid_longitudinal", "longitudinal")],
)
def test_cell_reproduces_table_1(shape: str, kind: str, h0: float) -> None:
    r = 0.4
    f = solve_cell(CellGrid.build(texture_shape(shape, r), 64), h0)
    ref = flow_factors(np.array([h0]), Texture(kind, r))
    assert f["a11"] == pytest.approx(ref.a11[0], rel=1e-6)
    assert f["a22"] == pytest.approx(ref.a22[0], rel=1e-6)
    assert f["b1"] == pytest.approx(ref.b1[0], rel=1e-6)
    assert max(abs(f["a12"]), abs(f["a21"]), abs(f["b2"])) < 1e-12
    record_validation(
        max(abs(f[k] / getattr(ref, k)[0] - 1) for k in ("a11", "a22", "b1"))
    )


@pytest.mark.parametrize(
    ("shape", "params"),
    [("sinusoid_2d", {}), ("dimples", {"radius": 0.3}), ("grooves", {"width": 0.4})],
)
@pytest.mark.parametrize("h0", [0.8, 1.3])
def test_bounds_and_symmetry_for_2d_textures(shape: str, params: dict, h0: float) -> None:
    amp = 0.5
    grid = CellGrid.build(texture_shape(shape, amp, **params), 64)
    f = solve_cell(grid, h0)
    # Wiener bounds on the discrete face samples of each direction
    for a, t in ((f["a11"], grid.t1), (f["a22"], grid.t2)):
        h = h0 + t
        assert 1 / np.mean(h**-3) * (1 - 1e-12) <= a <= np.mean(h**3) * (1 + 1e-12)
    assert max(abs(f["a12"]), abs(f["a21"]), abs(f["b2"])) < 1e-10 * f["a11"]
    if shape != "grooves":  # invariant under y1 <-> y2
        assert f["a11"] == pytest.approx(f["a22"], rel=1e-10)


def test_2d_sinusoid_between_its_1d_relatives() -> None:
    """A 2-D sinusoid of amplitude r is less resistive than the transverse 1-D sinusoid."""
    r, h0 = 0.4, 0.9
    f = solve_cell(CellGrid.build(texture_shape("sinusoid_2d", r), 64), h0)
    tr = flow_factors(np.array([h0]), Texture("transverse", r))
    av = cell_averages(h0, 0.0)
    assert tr.a11[0] < f["a11"] < av["h3"]


def test_contact_in_cell() -> None:
    grid = CellGrid.build(texture_shape("sinusoid_2d", 0.5), 16)
    with pytest.raises(FilmContactError):
        solve_cell(grid, 0.4)


def test_asymmetric_cell_is_rejected() -> None:
    def oblique(y1, y2):
        return 0.4 * np.sin(2 * np.pi * (y1 + y2))

    with pytest.raises(ValueError, match="not symmetric"):
        tabulate(oblique, n_cell=16, count=8)


def test_table_interpolates_closed_form() -> None:
    tex = tabulated_texture("sinusoid_transverse", 0.4, n_cell=64, count=48)
    h = np.linspace(0.5, 2.0, 301)
    a = flow_factors(h, tex)
    r = flow_factors(h, Texture("transverse", 0.4))
    for x, y in zip(a[:3], r[:3], strict=True):
        np.testing.assert_allclose(x, y, rtol=5e-6)
    for x, y in zip(a[3:], r[3:], strict=True):
        np.testing.assert_allclose(x, y, rtol=5e-5)
    with pytest.raises(FilmContactError):
        flow_factors(np.array([0.41]), tex)


def test_tabulated_texture_in_bearing(tmp_path) -> None:
    R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0
    tex = tabulated_texture("sinusoid_longitudinal", 0.3, cache_dir=tmp_path, n_cell=32)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    again = tabulated_texture("sinusoid_longitudinal", 0.3, cache_dir=tmp_path, n_cell=32)
    np.testing.assert_array_equal(again.table.a22, tex.table.a22)
    b_tab = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=tex)
    b_ref = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=Texture("longitudinal", 0.3))
    q = np.array([4e-6, 2e-6, 1e-4, 0.0])
    qd = np.array([1e-3, 0, 0, 0.1])
    F1, J1, _, act = b_tab.force_and_jacobian(q, qd, OM)
    F2 = b_ref.force(q, qd, OM)
    np.testing.assert_allclose(F1, F2, rtol=1e-5, atol=1e-6 * np.abs(F2).max())
    h = 1e-6 * C
    for k in (0, 1):
        d = np.zeros(4)
        d[k] = h
        fd = (b_tab.solve(q + d, qd, OM, act).force - b_tab.solve(q - d, qd, OM, act).force) / (
            2 * h
        )
        np.testing.assert_allclose(J1[:, k], fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
