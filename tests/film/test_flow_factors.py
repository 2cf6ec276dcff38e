"""Flow factors against independent numerical cell averages and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import Texture, flow_factors


def cell_averages(h0: float, r: float, n: int = 4096) -> dict[str, float]:
    """Averages over one period of h = h0 + r sin(2 pi y) (periodic trapezoid, spectral)."""
    y = np.arange(n) / n
    h = h0 + r * np.sin(2 * np.pi * y)
    return {k: float(np.mean(h**p)) for k, p in (("h3", 3), ("hm2", -2), ("hm3", -3), ("h", 1))}


@pytest.mark.parametrize("h0", [0.35, 0.6, 1.0, 1.7])
@pytest.mark.parametrize("r", [0.05, 0.3])
def test_closed_forms_match_cell_averages(h0: float, r: float) -> None:
    av = cell_averages(h0, r)
    tr = flow_factors(np.array([h0]), Texture("transverse", r))
    lo = flow_factors(np.array([h0]), Texture("longitudinal", r))
    # transverse: series resistances along theta, parallel along z
    assert tr.a11[0] == pytest.approx(1 / av["hm3"], rel=1e-12)
    assert tr.a22[0] == pytest.approx(av["h3"], rel=1e-12)
    assert tr.b1[0] == pytest.approx(av["hm2"] / av["hm3"], rel=1e-12)
    # longitudinal: the converse, Couette term unchanged
    assert lo.a11[0] == pytest.approx(av["h3"], rel=1e-12)
    assert lo.a22[0] == pytest.approx(1 / av["hm3"], rel=1e-12)
    assert lo.b1[0] == pytest.approx(av["h"], rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from(["smooth", "transverse", "longitudinal"]),
    r=st.floats(0.0, 0.8),
    margin=st.floats(0.02, 1.5),
)
def test_derivatives_match_central_differences(kind: str, r: float, margin: float) -> None:
    if kind == "smooth":
        r = 0.0
    tex = Texture(kind, r)
    h = np.array([r + margin])
    step = 1e-6 * h
    ff = flow_factors(h, tex)
    fp = flow_factors(h + step, tex)
    fm = flow_factors(h - step, tex)
    for name, dname in (("a11", "da11"), ("a22", "da22"), ("b1", "db1")):
        fd = (getattr(fp, name) - getattr(fm, name)) / (2 * step)
        assert getattr(ff, dname) == pytest.approx(fd, rel=2e-6, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(r=st.floats(0.01, 0.9), margin=st.floats(0.01, 2.0))
def test_wiener_bounds(r: float, margin: float) -> None:
    h0 = r + margin
    av = cell_averages(h0, r)
    for kind in ("transverse", "longitudinal"):
        ff = flow_factors(np.array([h0]), Texture(kind, r))
        for a in (ff.a11[0], ff.a22[0]):
            assert 1 / av["hm3"] * (1 - 1e-10) <= a <= av["h3"] * (1 + 1e-10)


def test_zero_amplitude_is_smooth() -> None:
    h = np.linspace(0.2, 2.0, 7)
    s = flow_factors(h, Texture())
    for kind in ("transverse", "longitudinal"):
        t = flow_factors(h, Texture(kind, 0.0))
        for a, b in zip(s, t, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-14)


def test_contact_raises_with_values() -> None:
    with pytest.raises(FilmContactError, match=r"h0_min = 0\.3.*hr/C = 0\.4"):
        flow_factors(np.array([0.3, 1.0]), Texture("transverse", 0.4))
    with pytest.raises(FilmContactError):
        flow_factors(np.array([0.0, 1.0]), Texture())
    assert issubclass(FilmContactError, ValueError)


def test_texture_validation() -> None:
    with pytest.raises(ValueError):
        Texture("dimples", 0.1)
    with pytest.raises(ValueError):
        Texture("transverse", 1.2)
    with pytest.raises(ValueError):
        Texture("smooth", 0.1)
