"""Configuration: YAML schema, units, validation, limits and the built-in reference rotor.

Build a configuration from YAML (:func:`load_config`, :func:`loads_config`) or
from Python (the dataclasses, with their defaults), vary it with
:meth:`Config.replace` (``cfg.replace("bearings[0].clearance", 12e-6)``);
every object is validated when constructed and errors are :class:`ConfigError`
naming the key.  See ``docs/configuration.md``.
"""

from .build import build_config, load_config, load_source, loads_config, reference_rotor_text
from .dump import dump_config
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
from .study import SpeedRangeConfig, StudyConfig
from .units import UnitError, parse_quantity
from .variation import replace_paths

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
    "SpeedRangeConfig",
    "StudyConfig",
    "TextureConfig",
    "UnbalanceConfig",
    "UnitError",
    "build_config",
    "dump_config",
    "load_config",
    "load_source",
    "loads_config",
    "parse_quantity",
    "reference_rotor_text",
    "replace_paths",
]
