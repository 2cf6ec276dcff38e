"""Deterministic textures in the configuration: keys, the derived film grid, refusals
naming the key, study labels, and the film model the configuration builds."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import ConfigError, load_config
from texstab.film.characteristics import characteristics
from texstab.system.build import film_bearing


def config(texture: str, *more: str):
    return load_config(None, [f"bearings[*].texture={texture}", *more])


@pytest.mark.parametrize(
    ("texture", "grid", "periods"),
    [
        ("{kind: transverse, amplitude: 0.5, model: deterministic, periods: 32}", (256, 24),
         (32, 1)),
        ("{kind: longitudinal, amplitude: 0.5, model: deterministic, periods: 16}", (48, 128),
         (1, 16)),
        ("{kind: transverse, amplitude: 0.3, model: deterministic, periods: 8, "
         "cells_per_period: 4}", (32, 24), (8, 1)),
        ("{kind: grooves, amplitude: 0.3, groove_direction: longitudinal, model: "
         "deterministic, periods: 10}", (48, 80), (1, 10)),
        ("{kind: dimples, amplitude: 0.3, model: deterministic, periods: 22, axial_periods: 7}",
         (176, 56), (22, 7)),
    ],
)
def test_deterministic_texture_sets_the_grid_along_the_texture(texture, grid, periods) -> None:
    cfg = config(texture)
    b = cfg.bearings[0]
    assert b.grid == grid
    film = film_bearing(cfg, 0)
    assert (film.n_theta, film.n_zeta) == grid
    assert film.texture.kind == "deterministic"
    assert film.texture.resolved.periods == periods
    assert film.texture.amplitude == b.texture.amplitude
    assert "deterministic" in b.texture.label


def test_homogenized_is_the_default_and_keeps_the_mesh() -> None:
    cfg = config("{kind: transverse, amplitude: 0.5}", "bearings[*].mesh.n_theta=64")
    assert cfg.bearings[0].texture.model == "homogenized"
    assert cfg.bearings[0].grid == (64, 24)  # the default n_zeta
    assert film_bearing(cfg, 0).texture.kind == "transverse"


def test_labels_name_deterministic_textures_apart() -> None:
    study = (
        "study={kind: bisect-unbalance, speeds: {start: 2500 rad/s, stop: 2500 rad/s, count: 1},"
        " textures: [{kind: transverse, amplitude: 0.5}, {kind: transverse, amplitude: 0.5, "
        "model: deterministic, periods: 16}, {kind: transverse, amplitude: 0.5, model: "
        "deterministic, periods: 32}]}"
    )
    cfg = load_config(None, [study])
    labels = [t.label for t in cfg.study.textures]
    assert labels == [
        "transverse 0.5",
        "transverse 0.5 deterministic 16",
        "transverse 0.5 deterministic 32",
    ]


@pytest.mark.parametrize(
    ("texture", "path", "fragment"),
    [
        ("{kind: transverse, amplitude: 0.5, periods: 8}", "texture.periods",
         "only to model: deterministic"),
        ("{kind: transverse, amplitude: 0.5, model: deterministic}", "texture.periods",
         "needs its number of periods"),
        ("{kind: smooth, model: deterministic, periods: 8}", "texture.model", "no texture"),
        ("{kind: transverse, amplitude: 0.5, model: deterministic, periods: 8, "
         "cells_per_period: 3}", "texture.cells_per_period", "at least 4"),
        ("{kind: transverse, amplitude: 0.5, model: deterministic, periods: 0}",
         "texture.periods", "at least 1"),
        ("{kind: dimples, amplitude: 0.3, model: deterministic, periods: 8}",
         "texture.axial_periods", "needs its axial periods"),
        ("{kind: transverse, amplitude: 0.3, model: deterministic, periods: 8, axial_periods: 2}",
         "texture.axial_periods", "applies only to texture kind"),
        ("{kind: sinusoid_transverse, amplitude: 0.3, model: deterministic, periods: 8, "
         "cell_resolution: 32}", "texture.cell_resolution", "only to model: homogenized"),
        ("{kind: transverse, amplitude: 0.3, model: exact, periods: 8}", "texture.model",
         "homogenized"),
        ("{kind: longitudinal, amplitude: 0.3, model: deterministic, periods: 4000}",
         "texture.periods", "exceed the limit"),
        ("{kind: transverse, amplitude: 1.0, model: deterministic, periods: 8}",
         "texture.amplitude", "below 1"),
    ],
)
def test_refusals_name_the_key(texture, path, fragment) -> None:
    with pytest.raises(ConfigError) as err:
        config(texture)
    assert f"bearings[0].{path}" in str(err.value)
    assert fragment in str(err.value)


def test_a_two_dimensional_cell_must_be_square() -> None:
    bad = "{kind: dimples, amplitude: 0.3, model: deterministic, periods: 16, axial_periods: 16}"
    with pytest.raises(ConfigError, match=r"texture\.axial_periods .*the dimples cell is 3\.14"):
        config(bad)
    study = ("study={kind: bisect-unbalance, speeds: {start: 2500 rad/s, stop: 2500 rad/s, "
             f"count: 1}}, textures: [{bad}]}}")  # fmt: skip
    with pytest.raises(ConfigError, match=r"study\.textures\[0\]\.axial_periods"):
        load_config(None, [study])
    # the film model refuses it as well (Python API)
    good = config("{kind: dimples, amplitude: 0.3, model: deterministic, periods: 22, "
                  "axial_periods: 7}")  # fmt: skip
    film = film_bearing(good, 0)
    from texstab.film import FilmBearing, Texture
    from texstab.film.deterministic import DeterministicTexture

    tex = Texture.deterministic(DeterministicTexture("dimples", 0.3, (16, 16)))
    with pytest.raises(ValueError, match=r"axial_periods: the dimples cell is 3\.14"):
        FilmBearing(film.radius, film.length, film.clearance, film.viscosity, texture=tex,
                    n_theta=128, n_zeta=128)  # fmt: skip


def test_bearing_solve_through_the_configuration() -> None:
    """The film the configuration builds is the resolved texture: at the same grid its
    force differs from the homogenized one's by the homogenization error, and a
    longitudinal texture resolved along a long axis uses the narrow (theta-fastest) band."""
    det = film_bearing(config("{kind: transverse, amplitude: 0.3, model: deterministic, "
                              "periods: 64}"), 0)  # fmt: skip
    hom = film_bearing(config("{kind: transverse, amplitude: 0.3}",
                              "bearings[*].mesh.n_theta=512"), 0)  # fmt: skip
    q, qd = np.array([4e-6, 1e-6, 0, 0]), np.zeros(4)
    fd, fh = det.force(q, qd, 2500.0), hom.force(q, qd, 2500.0)
    assert 1e-4 < np.hypot(*(fd - fh)[:2]) / np.hypot(*fh[:2]) < 0.1
    # the characteristics (side flow and friction on the local gap) of the resolved film
    cd, ch = (characteristics(b, 0.3, 0.0, 2500.0) for b in (det, hom))
    assert abs(cd.load_magnitude / ch.load_magnitude - 1) < 0.2 and cd.side_flow > 0
    # the resolved film shears the local gap: <1/h> > 1/h0 (Jensen), where the homogenized
    # friction takes the plain film (docs/theory/film.md §5)
    assert cd.friction_torque > 1.05 * ch.friction_torque
    lon = film_bearing(config("{kind: longitudinal, amplitude: 0.3, model: deterministic, "
                              "periods: 16}"), 0)  # fmt: skip
    assert lon.mesh.kd == 48 and lon.max_iter == 50
