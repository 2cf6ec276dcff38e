"""Configuration: YAML schema, units, validation and the built-in reference rotor."""

from .build import build_config, load_config, load_source, loads_config, reference_rotor_text
from .schema import (
    BearingConfig,
    Config,
    CouplingConfig,
    DiskConfig,
    FilmMeshConfig,
    MaterialConfig,
    ShaftConfig,
    ShaftSectionConfig,
    SolverConfig,
    TextureConfig,
    UnbalanceConfig,
)
from .source import ConfigError
from .units import UnitError, parse_quantity

__all__ = [
    "BearingConfig",
    "Config",
    "ConfigError",
    "CouplingConfig",
    "DiskConfig",
    "FilmMeshConfig",
    "MaterialConfig",
    "ShaftConfig",
    "ShaftSectionConfig",
    "SolverConfig",
    "TextureConfig",
    "UnbalanceConfig",
    "UnitError",
    "build_config",
    "load_config",
    "load_source",
    "loads_config",
    "parse_quantity",
    "reference_rotor_text",
]
