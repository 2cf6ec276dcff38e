"""From the typed configuration to the physical models: rotor and bearing films.

The only place where configuration objects are translated into the model
objects of :mod:`texstab.rotor`; the numerics below never see a YAML key.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from texstab.config import Config, TextureConfig
from texstab.config.schema import CELL_TEXTURES
from texstab.film.bearing import FilmBearing
from texstab.film.cell import tabulated_texture
from texstab.film.deterministic import DeterministicTexture
from texstab.film.flow_factors import Texture
from texstab.rotor.assembly import RotorModel, assemble_rotor
from texstab.rotor.disk import RigidDisk, disk_from_geometry
from texstab.rotor.materials import Material, ShaftSection
from texstab.rotor.springs import GroundSpring
from texstab.rotor.static import StaticResult, static_reactions


def _material(cfg: Config, name: str) -> Material:
    m = cfg.materials[name]
    return Material(E=m.youngs_modulus, nu=m.poisson_ratio, rho=m.density, eta=m.internal_damping)


def shaft_sections(cfg: Config) -> list[ShaftSection]:
    """Rotor shaft sections with their maximum element length resolved."""
    out = []
    for s in cfg.shaft.sections:
        if s.elements is not None:
            h = s.length / s.elements
        else:
            h = s.element_length if s.element_length is not None else cfg.shaft.max_element_length
        out.append(
            ShaftSection(
                length=s.length,
                r_outer=s.outer_radius,
                r_inner=s.inner_radius,
                material=_material(cfg, s.material),
                max_element_length=h,
            )
        )
    return out


def rigid_disks(cfg: Config) -> list[RigidDisk]:
    """Rigid disks from geometric or lumped disk definitions."""
    out = []
    for d in cfg.disks:
        if d.mass is not None:
            out.append(
                RigidDisk(
                    position=d.position, mass=d.mass, Id=d.diametral_inertia, Ip=d.polar_inertia
                )
            )
        else:
            rho = cfg.materials[d.material].density
            out.append(
                disk_from_geometry(d.position, d.outer_radius, d.inner_radius, d.length, rho)
            )
    return out


def ground_springs(cfg: Config) -> list[GroundSpring]:
    """Couplings and springs to ground."""
    return [
        GroundSpring(
            position=c.position,
            k_radial=c.radial_stiffness,
            k_angular=c.angular_stiffness,
            c_radial=c.radial_damping,
            c_angular=c.angular_damping,
        )
        for c in cfg.couplings
    ]


def rotor_model(cfg: Config) -> RotorModel:
    """Assemble the rotor; bearing centres and unbalance positions become nodes."""
    stations = [b.position for b in cfg.bearings] + [u.position for u in cfg.unbalance]
    return assemble_rotor(
        shaft_sections(cfg),
        rigid_disks(cfg),
        ground_springs(cfg),
        stations=stations,
        gravity=cfg.gravity,
    )


@dataclass(frozen=True)
class RotorSummary:
    """What ``texstab check`` reports: mesh size, masses and rigid-support statics."""

    n_nodes: int
    n_dofs: int
    n_elements: int
    shaft_mass: float
    disk_masses: dict[str, float]
    total_mass: float
    center_of_gravity: float
    polar_inertia: float
    diametral_inertia: float
    bearing_nodes: dict[str, int]
    bearing_reactions: dict[str, float]
    coupling_reactions: dict[str, float]
    weight: float
    static: StaticResult


def summarize(cfg: Config, model: RotorModel | None = None) -> RotorSummary:
    """Summary of a configuration's rotor with the bearings as rigid (pinned) supports.

    Reactions are the vertical forces (N, positive upwards) that the bearings and
    the couplings exert on the rotor under gravity; they balance the weight.
    """
    model = rotor_model(cfg) if model is None else model
    disks = rigid_disks(cfg)
    disk_masses = {d.name: r.mass for d, r in zip(cfg.disks, disks, strict=True)}
    positions = [b.position for b in cfg.bearings]
    static = static_reactions(model, positions)
    coupling = {}
    for c in cfg.couplings:
        node = model.node_at(c.position)
        coupling[c.name] = float(-c.radial_stiffness * static.displacement[model.dof(node, "uy")])
    return RotorSummary(
        n_nodes=model.n_nodes,
        n_dofs=model.n_dof,
        n_elements=model.n_nodes - 1,
        shaft_mass=model.total_mass - sum(disk_masses.values()),
        disk_masses=disk_masses,
        total_mass=model.total_mass,
        center_of_gravity=model.center_of_gravity,
        polar_inertia=model.polar_inertia,
        diametral_inertia=model.diametral_inertia,
        bearing_nodes={b.name: model.node_at(b.position) for b in cfg.bearings},
        bearing_reactions={
            b.name: float(r) for b, r in zip(cfg.bearings, static.reactions[:, 1], strict=True)
        },
        coupling_reactions=coupling,
        weight=float(model.total_mass * cfg.gravity),
        static=static,
    )


def check_balance(summary: RotorSummary) -> float:
    """Relative imbalance of weight against the sum of reactions (should be ~1e-12)."""
    total = sum(summary.bearing_reactions.values()) + sum(summary.coupling_reactions.values())
    return abs(total - summary.weight) / max(summary.weight, np.finfo(float).tiny)


#: Environment variable naming the directory of cached flow-factor tables.
CACHE_ENV = "TEXSTAB_CACHE"


def texture_cache_dir() -> Path | None:
    """Directory of the cached flow-factor tables of cell-problem textures.

    ``$TEXSTAB_CACHE`` if set, else ``$XDG_CACHE_HOME/texstab`` (``~/.cache/texstab``
    by default); tables go to its ``flow-factors`` subdirectory. Returns ``None`` (no
    caching, with a warning) when the directory cannot be created.
    """
    root = os.environ.get(CACHE_ENV)
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(xdg, "texstab")
    path = Path(root) / "flow-factors"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        warnings.warn(
            f"flow-factor cache {path} unusable ({exc.strerror}); tables are recomputed "
            f"(set {CACHE_ENV} to a writable directory)",
            stacklevel=2,
        )
        return None
    return path


def cell_texture_params(t: TextureConfig) -> dict[str, Any]:
    """Keyword parameters of :func:`texstab.film.cell.texture_shape` for a cell texture."""
    if t.kind == "dimples":
        return {} if t.dimple_radius is None else {"radius": t.dimple_radius}
    if t.kind == "grooves":
        params: dict[str, Any] = {}
        if t.groove_width is not None:
            params["width"] = t.groove_width
        if t.groove_direction is not None:
            params["direction"] = 1 if t.groove_direction == "transverse" else 2
        return params
    return {}


def deterministic_texture(t: TextureConfig) -> DeterministicTexture:
    """The texture of a ``model: deterministic`` configuration, drawn on the film grid."""
    assert t.periods is not None
    shape = {"transverse": "sinusoid_transverse", "longitudinal": "sinusoid_longitudinal"}
    if t.axial:
        periods = (1, t.periods)
    else:
        periods = (t.periods, 1 if t.axial_periods is None else t.axial_periods)
    return DeterministicTexture(
        shape.get(t.kind, t.kind), t.amplitude, periods, tuple(cell_texture_params(t).items())
    )


def film_texture(t: TextureConfig, cache_dir: str | Path | None = None) -> Texture:
    """The film model's :class:`Texture` of a texture configuration.

    Closed-form kinds map directly; cell-problem kinds are tabulated by
    :func:`texstab.film.cell.tabulated_texture`, cached in ``cache_dir`` (default
    :func:`texture_cache_dir`).
    """
    if t.model == "deterministic":
        return Texture.deterministic(deterministic_texture(t))
    if t.kind not in CELL_TEXTURES:
        return Texture(kind=t.kind, amplitude=t.amplitude)
    cache = texture_cache_dir() if cache_dir is None else cache_dir
    n_cell = 64 if t.cell_resolution is None else t.cell_resolution
    return tabulated_texture(
        t.kind, t.amplitude, cache_dir=cache, n_cell=n_cell, **cell_texture_params(t)
    )


def film_bearing(cfg: Config, index: int) -> FilmBearing:
    """The film model of ``cfg.bearings[index]``; the journal radius is the shaft's there.

    Cell-problem textures are tabulated on first use and cached (see
    :func:`texture_cache_dir`).
    """
    b = cfg.bearings[index]
    n_theta, n_zeta = b.grid
    return FilmBearing(
        radius=cfg.shaft_radius_at(b.position),
        length=b.length,
        clearance=b.clearance,
        viscosity=b.viscosity,
        p_ambient=b.ambient_pressure,
        p_cavitation=b.cavitation_pressure,
        texture=film_texture(b.texture),
        n_theta=n_theta,
        n_zeta=n_zeta,
    )
