"""Textures in the configuration: typed keys, validation and the adapter to the film model
(closed forms, cell-problem tables resolved through the on-disk cache)."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import ConfigError, load_config
from texstab.config.schema import CELL_TEXTURES, TEXTURE_KINDS
from texstab.film.cell import REGISTRY, tabulated_texture
from texstab.film.characteristics import characteristics
from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import flow_factors
from texstab.system import build


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """Every test gets its own flow-factor cache."""
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache" / "flow-factors"


def texture(value: str):
    return load_config(None, [f"bearings[0].texture={value}"]).bearings[0].texture


def test_cell_kinds_are_registered_shapes() -> None:
    assert set(CELL_TEXTURES) <= set(REGISTRY)
    assert set(TEXTURE_KINDS) == {"smooth", "transverse", "longitudinal", *CELL_TEXTURES}


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("{kind: dimples, amplitude: 0.4, dimple_radius: 0.25}", {"dimple_radius": 0.25}),
        ("{kind: dimples, amplitude: 0.4}", {"dimple_radius": None}),
        (
            "{kind: grooves, amplitude: 0.3, groove_width: 0.4, groove_direction: longitudinal}",
            {"groove_width": 0.4, "groove_direction": "longitudinal"},
        ),
        ("{kind: sinusoid_2d, amplitude: 0.5, cell_resolution: 32}", {"cell_resolution": 32}),
        ("{kind: transverse, amplitude: 0.5}", {"cell_resolution": None}),
    ],
)
def test_valid_textures(value: str, expected: dict) -> None:
    t = texture(value)
    for key, v in expected.items():
        assert getattr(t, key) == v


@pytest.mark.parametrize(
    ("value", "path", "fragment"),
    [
        ("{kind: dimple, amplitude: 0.4}", "texture.kind", "did you mean 'dimples'"),
        ("{kind: dimples, amplitude: 1.2}", "texture.amplitude", "below 1"),
        (
            "{kind: dimples, amplitude: 0.4, dimple_radius: 0.5}",
            "texture.dimple_radius",
            "strictly between 0 and 0.5",
        ),
        (
            "{kind: grooves, amplitude: 0.4, groove_width: 1.0}",
            "texture.groove_width",
            "strictly between 0 and 1",
        ),
        (
            "{kind: grooves, amplitude: 0.4, groove_direction: axial}",
            "texture.groove_direction",
            "not one of transverse, longitudinal",
        ),
        (
            "{kind: grooves, amplitude: 0.4, dimple_radius: 0.2}",
            "texture.dimple_radius",
            "applies only to texture kind dimples",
        ),
        (
            "{kind: dimples, amplitude: 0.4, groove_width: 0.2}",
            "texture.groove_width",
            "applies only to texture kind grooves",
        ),
        (
            "{kind: transverse, amplitude: 0.4, cell_resolution: 32}",
            "texture.cell_resolution",
            "applies only to texture kind dimples",
        ),
        (
            "{kind: sinusoid_2d, amplitude: 0.4, cell_resolution: 4}",
            "texture.cell_resolution",
            "at least 8",
        ),
        (
            "{kind: dimples, amplitude: 0.4, dimple_radius: big}",
            "texture.dimple_radius",
            "expected a number",
        ),
        ("{kind: smooth, amplitude: 0.1}", "texture.amplitude", "no texture amplitude"),
        ("{kind: dimples, amplitude: 0.4, radius: 0.2}", "texture.radius", "unknown key"),
    ],
)
def test_malformed_textures(value: str, path: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        texture(value)
    assert f"bearings[0].{path}" in str(err.value)
    assert fragment in str(err.value)


def test_closed_forms_map_directly() -> None:
    cfg = load_config(None, ["bearings[0].texture={kind: longitudinal, amplitude: 0.5}"])
    t = build.film_bearing(cfg, 0).texture
    assert (t.kind, t.amplitude, t.table) == ("longitudinal", 0.5, None)


def test_cell_texture_resolves_through_cached_table(cache) -> None:
    value = (
        "{kind: grooves, amplitude: 0.3, groove_width: 0.4, groove_direction: longitudinal, "
        "cell_resolution: 16}"
    )
    cfg = load_config(None, [f"bearings[0].texture={value}"])
    film = build.film_bearing(cfg, 0)
    assert film.texture.kind == "tabulated"
    files = list(cache.glob("film-factors-*.npz"))
    assert len(files) == 1
    # the same table as the library computes directly from the shape parameters
    direct = tabulated_texture("grooves", 0.3, n_cell=16, width=0.4, direction=2)
    h = np.linspace(0.3, 2.0, 7)
    np.testing.assert_allclose(
        flow_factors(h, film.texture).a22, flow_factors(h, direct).a22, rtol=1e-14
    )
    # a second build reads the file (its modification time is unchanged)
    stamp = files[0].stat().st_mtime_ns
    again = build.film_bearing(cfg, 0)
    assert files[0].stat().st_mtime_ns == stamp
    np.testing.assert_array_equal(again.texture.table.a11, film.texture.table.a11)


def test_sinusoid_cell_texture_matches_closed_form() -> None:
    """The numerical transverse sinusoid in the film gives the closed form's characteristics."""
    cell = load_config(None, ["bearings[0].texture={kind: sinusoid_transverse, amplitude: 0.4}"])
    closed = load_config(None, ["bearings[0].texture={kind: transverse, amplitude: 0.4}"])
    a = characteristics(build.film_bearing(cell, 0), 0.4, -1.0, 2500.0)
    b = characteristics(build.film_bearing(closed, 0), 0.4, -1.0, 2500.0)
    assert a.load_magnitude == pytest.approx(b.load_magnitude, rel=1e-5)
    scale = abs(b.stiffness).max()
    np.testing.assert_allclose(a.stiffness, b.stiffness, rtol=1e-4, atol=1e-4 * scale)


def test_contact_at_run_time_is_an_error() -> None:
    """Dimples of depth 0.6 and radius 0.45 touch at h0 = 0.6 pi 0.45^2 = 0.38."""
    cfg = load_config(
        None,
        [
            "bearings[0].texture={kind: dimples, amplitude: 0.6, dimple_radius: 0.45, "
            "cell_resolution: 16}"
        ],
    )
    film = build.film_bearing(cfg, 0)
    assert 0.38 < film.texture.contact_gap < 0.43
    characteristics(film, 0.5, 0.0, 2500.0)  # h_min = 0.5: lubricated
    with pytest.raises(FilmContactError, match="film contact"):
        characteristics(film, 0.62, 0.0, 2500.0)


def test_unwritable_cache_warns_and_computes(tmp_path, monkeypatch) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(build.CACHE_ENV, str(blocker))
    with pytest.warns(UserWarning, match="TEXSTAB_CACHE"):
        assert build.texture_cache_dir() is None
    cfg = load_config(
        None, ["bearings[0].texture={kind: sinusoid_2d, amplitude: 0.3, cell_resolution: 8}"]
    )
    with pytest.warns(UserWarning):
        assert build.film_bearing(cfg, 0).texture.kind == "tabulated"


def test_default_cache_location(monkeypatch, tmp_path) -> None:
    monkeypatch.delenv(build.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert build.texture_cache_dir() == tmp_path / "xdg" / "texstab" / "flow-factors"
