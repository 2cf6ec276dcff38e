"""Mesh generation: stations and section boundaries are nodes, element sizes bounded."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from texstab.rotor import Material, ShaftSection, build_mesh

STEEL = Material(E=2.11e11, nu=0.3, rho=7800.0)


def _sections() -> list[ShaftSection]:
    return [
        ShaftSection(0.03, 2.5e-3, 0.0, STEEL, 0.004),
        ShaftSection(0.05, 3.0e-3, 1.0e-3, STEEL, 0.007),
        ShaftSection(0.05, 2.5e-3, 0.0, STEEL, 0.01),
    ]


def test_stations_and_boundaries_are_nodes() -> None:
    stations = [0.0, 0.013, 0.065, 0.1, 0.13, 0.0300000000001]
    mesh = build_mesh(_sections(), stations)
    for z in [0.0, 0.03, 0.08, 0.13, 0.013, 0.065, 0.1]:
        assert np.min(np.abs(mesh.nodes - z)) == pytest.approx(0.0, abs=1e-15)
    assert mesh.nodes[0] == 0.0 and mesh.nodes[-1] == pytest.approx(0.13, abs=1e-16)
    assert np.all(np.diff(mesh.nodes) > 0)
    # the near-duplicate station merged into the boundary, not a sliver element
    assert np.min(mesh.element_lengths) > 1e-4


def test_element_lengths_and_sections() -> None:
    secs = _sections()
    mesh = build_mesh(secs, [0.065])
    mids = 0.5 * (mesh.nodes[1:] + mesh.nodes[:-1])
    bounds = np.cumsum([s.length for s in secs])
    for e, k in enumerate(mesh.element_section):
        assert mids[e] < bounds[k] and (k == 0 or mids[e] > bounds[k - 1])
        assert mesh.element_lengths[e] <= secs[k].max_element_length * (1 + 1e-12)
        assert mesh.element_properties[e].r_outer == secs[k].r_outer
    # interval [0, 0.03] split evenly into ceil(0.03/0.004) = 8 elements
    assert np.sum(mesh.element_section == 0) == 8
    np.testing.assert_allclose(mesh.element_lengths[:8], 0.03 / 8, rtol=1e-12)


@pytest.mark.parametrize("bad", [-0.001, 0.1301, float("nan")])
def test_station_outside_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match=r"station at z = .*outside"):
        build_mesh(_sections(), [0.05, bad])


def test_invalid_inputs() -> None:
    with pytest.raises(ValueError):
        build_mesh([], [])
    with pytest.raises(ValueError):
        ShaftSection(0.1, 1e-3, 1e-3, STEEL, 0.01)
    with pytest.raises(ValueError):
        Material(E=2e11, nu=0.6, rho=7800.0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 0.13), max_size=8))
def test_random_stations_are_nodes(stations: list[float]) -> None:
    secs = _sections()
    mesh = build_mesh(secs, stations)
    tol = 1e-9 * 0.13
    for z in stations:
        assert np.min(np.abs(mesh.nodes - z)) <= tol
    lmax = np.array([secs[k].max_element_length for k in mesh.element_section])
    assert np.all(mesh.element_lengths <= lmax * (1 + 1e-12))
