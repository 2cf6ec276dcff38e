"""Configuration objects built and varied from Python (issue 13 item 2).

Defaults come from the dataclasses (the YAML loader uses the same), construction
validates with the YAML path's messages, and ``replace`` varies any nested
parameter with validation.
"""

from __future__ import annotations

import dataclasses

import pytest

from texstab.config import (
    BearingConfig,
    Config,
    ConfigError,
    FilmMeshConfig,
    MaterialConfig,
    ShaftConfig,
    ShaftSectionConfig,
    SolverConfig,
    TextureConfig,
    UnbalanceConfig,
    load_config,
    loads_config,
)
from texstab.config.build import reference_rotor_text
from texstab.config.dump import dump_config
from texstab.config.study import SpeedRangeConfig, StudyConfig


def test_solver_config_has_real_defaults_equal_to_the_yaml_ones():
    s = SolverConfig(harmonics=7)
    assert s.samples == 32 and s.tolerance == 1e-8 and s.floquet_modes == 16
    assert loads_config(reference_rotor_text()).solver == SolverConfig()
    assert BearingConfig(position=0.03, length=5e-3, clearance=1e-5, viscosity=2e-3) == (
        load_config().bearings[0].__class__(
            position=0.03, length=5e-3, clearance=1e-5, viscosity=2e-3
        )
    )
    b = BearingConfig(position=0.03, length=5e-3, clearance=1e-5, viscosity=2e-3)
    assert (b.ambient_pressure, b.cavitation_pressure) == (0.0, -1e5)
    assert b.texture == TextureConfig() and b.mesh == FilmMeshConfig(n_theta=48, n_zeta=24)


def test_solve_operating_point_accepts_a_python_solver_config():
    """The TypeError of issue 13 (SolverConfig(harmonics=7) had None fields)."""
    from texstab.system.model import RotorBearingSystem
    from texstab.system.operating_point import solve_operating_point

    system = RotorBearingSystem.from_config(load_config())
    op = solve_operating_point(system, 2500.0, 5e-7, solver=SolverConfig(harmonics=3, samples=16))
    assert op.success


def _reference_in_python() -> Config:
    steel = MaterialConfig(
        youngs_modulus=211e9, poisson_ratio=0.3, density=7800.0, internal_damping=2e-7
    )
    return Config(
        name="py",
        materials={"steel": steel},
        shaft=ShaftConfig(
            sections=[ShaftSectionConfig(length=0.13, outer_radius="2.5 mm", material="steel")]
        ),
        bearings=[
            BearingConfig(position=p, length=5e-3, clearance="10 um", viscosity=2e-3)
            for p in (0.03, 0.1)
        ],
        unbalance=[UnbalanceConfig(position=0.065, magnitude="0.5 g*mm")],
        speed=2500.0,
    )


def test_python_construction_equals_the_yaml_one():
    cfg = _reference_in_python()
    assert [b.name for b in cfg.bearings] == ["A", "B"]  # default names, as from YAML
    assert cfg.shaft.sections[0].outer_radius == 2.5e-3
    assert isinstance(cfg.bearings, tuple)
    assert loads_config(dump_config(cfg)) == cfg


@pytest.mark.parametrize(
    ("build", "path", "fragment"),
    [
        (lambda: SolverConfig(tolerance=5), "tolerance", "exceeds the limit 0.1"),
        (lambda: SolverConfig(harmonics=10, samples=16), "samples", "aliasing"),
        (lambda: SolverConfig(harmonics="7"), "harmonics", "expected an integer"),
        (lambda: TextureConfig(kind="dimples", groove_width=0.3), "groove_width", "grooves"),
        (lambda: TextureConfig(amplitude=0.3), "amplitude", "smooth bearing"),
        (lambda: TextureConfig(kind="transversal"), "kind", "not one of"),
        (
            lambda: BearingConfig(position=0.03, length=5e-3, clearance=-1e-5, viscosity=2e-3),
            "clearance",
            "must be positive, got -1e-05 m",
        ),
        (
            lambda: BearingConfig(position=0.03, length=5e-3, clearance="10 m/s", viscosity=2e-3),
            "clearance",
            "not a length",
        ),
        (lambda: UnbalanceConfig(position=0.0, magnitude="1e160 g*mm"), "magnitude", "limit"),
        (lambda: FilmMeshConfig(n_theta=4096, n_zeta=4096), "n_zeta", "film cells"),
        (lambda: _reference_in_python().replace(name="../../x"), "name", "path separator"),
        (lambda: _reference_in_python().replace(name=".."), "name", "'..'"),
    ],
)
def test_construction_validates_with_the_yaml_messages(build, path, fragment):
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.path == path, str(info.value)
    assert fragment in str(info.value)


def test_the_same_problem_reads_the_same_from_python_and_yaml():
    text = reference_rotor_text().replace("clearance: 10 um", "clearance: -10 um", 1)
    with pytest.raises(ConfigError) as from_yaml:
        loads_config(text)
    with pytest.raises(ConfigError) as from_python:
        load_config().replace("bearings[0].clearance", -10e-6)
    assert from_yaml.value.path == from_python.value.path == "bearings[0].clearance"
    assert from_yaml.value.message.split(", got")[0] == from_python.value.message.split(", got")[0]


def test_replace_varies_any_nested_parameter():
    cfg = load_config()
    varied = cfg.replace(
        {
            "speed": 3000.0,
            "unbalance[0].magnitude": "1 g*mm",
            "bearings[*].clearance": 12e-6,
            "bearings[1].texture": TextureConfig(kind="transverse", amplitude=0.5),
            "bearings[0].mesh.n_theta": 64,
            "shaft.max_element_length": "4 mm",
            "solver.harmonics": 7,
            "materials.steel.density": 7850.0,
        }
    )
    assert varied.speed == 3000.0 and varied.unbalance[0].magnitude == pytest.approx(1e-6)
    assert [b.clearance for b in varied.bearings] == [12e-6, 12e-6]
    assert varied.bearings[1].texture.kind == "transverse"
    assert varied.bearings[0].mesh.n_theta == 64 and varied.shaft.max_element_length == 4e-3
    assert varied.solver == SolverConfig(harmonics=7)
    assert varied.materials["steel"].density == 7850.0
    assert cfg == load_config()  # the original is unchanged (frozen)
    # the same through --set overrides: the typed path gives the same object
    assert cfg.replace("bearings[0].clearance", "12 um") == load_config(
        None, ["bearings[0].clearance=12 um"]
    )
    assert cfg.replace(speed=3000.0) == dataclasses.replace(cfg, speed=3000.0)


@pytest.mark.parametrize(
    ("path", "value", "where", "fragment"),
    [
        ("bearings[0].clearence", 1e-5, "bearings[0].clearence", "did you mean 'clearance'"),
        ("bearings[5].clearance", 1e-5, "bearings[5]", "no such item"),
        ("bearings[0].position", 0.2, "bearings[0].position", "outside the shaft"),
        ("bearings[0].texture.amplitude", 0.5, "bearings[0].texture.amplitude", "smooth"),
        ("solver.tolerance", 5.0, "solver.tolerance", "limit"),
        ("shaft.sections[0].length", "1e300 mm", "shaft.sections[0].length", "limit"),
        ("materials.titanium.density", 4500.0, "materials.titanium", "no entry"),
        ("speed.x", 1.0, "speed.x", "is a value"),
    ],
)
def test_replace_errors_name_the_full_path(path, value, where, fragment):
    with pytest.raises(ConfigError) as info:
        load_config().replace(path, value)
    assert info.value.path == where, str(info.value)
    assert fragment in str(info.value)


def test_dataclasses_replace_chains_revalidate():
    cfg = load_config()
    bearing = dataclasses.replace(cfg.bearings[0], length=0.2)  # valid alone
    with pytest.raises(ConfigError, match=r"bearings\[0\].position.*outside the shaft"):
        dataclasses.replace(cfg, bearings=(bearing, cfg.bearings[1]))


def test_study_config_stands_alone_and_is_checked():
    study = StudyConfig(
        kind="bisect-unbalance",
        speeds=SpeedRangeConfig(start=2500.0, stop="3000 rad/s", count=3),
        textures=[TextureConfig(kind="transverse", amplitude=0.5), TextureConfig()],
    )
    assert study.point_count() == 6 and study.speeds.stop == 3000.0
    cfg = load_config().replace(study=study)
    assert cfg.study is study
    with pytest.raises(ConfigError, match="'amplitudes' is not used by a bisect-unbalance"):
        dataclasses.replace(study, amplitudes=(0.1,))
    cont = StudyConfig(kind="continuation", parameter="speed", start="2500 rad/s", stop=3000.0)
    assert (cont.start, cont.stop) == (2500.0, 3000.0)
