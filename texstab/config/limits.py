"""The limits of a configuration: magnitudes and sizes beyond which an input is refused.

Two kinds of limit, both checked when a configuration is read or constructed,
before any work starts, and both listed in ``docs/configuration.md``
(generated from this module by :mod:`texstab.config.reference`):

* **magnitudes**: every dimensional key accepts non-zero values whose magnitude
  lies within the range of its dimension in :data:`MAGNITUDES` (a key may
  narrow it with ``spec(bounds=...)``).  The ranges are generous enough for any
  real rotor, from a dental drill to a turbine-generator set; what they refuse
  is absurd (``1e300 mm``, ``1e160 g*mm``), whose arithmetic would overflow.
* **sizes**: how much work or memory an input may ask for (:data:`SIZES`):
  YAML nodes after alias expansion and nesting depth, shaft elements, film
  cells, study points.  A size beyond its limit is refused with a message
  naming the key and the size, never run into a hang or a MemoryError.
"""

from __future__ import annotations

#: (smallest, largest) magnitude in SI of a non-zero value, per dimension name of
#: :data:`texstab.config.units.DIMENSIONS` (0: no lower limit).  Zero itself passes
#: wherever the key allows it.
MAGNITUDES: dict[str, tuple[float, float]] = {
    "length": (1e-9, 100.0),  # 1 nm .. 100 m
    "mass": (1e-9, 1e6),  # 1 ug .. 1000 t
    "time": (0.0, 10.0),
    "angle": (0.0, 1e4),
    "angular_speed": (1e-3, 1e7),  # ~0.01 rpm .. ~1e8 rpm
    "acceleration": (0.0, 1e5),  # gravity: up to ~10 000 g
    "pressure": (0.0, 1e10),
    "modulus": (1e3, 1e18),  # up to 1e6 x steel: a numerically rigid shaft
    "density": (1e-3, 1e5),
    "viscosity": (1e-7, 1e6),
    "force": (0.0, 1e10),
    "stiffness": (0.0, 1e14),
    "angular_stiffness": (0.0, 1e13),
    "damping": (0.0, 1e12),
    "angular_damping": (0.0, 1e12),
    "unbalance": (1e-15, 1e3),  # 1e-6 g*mm .. 1e9 g*mm
    "inertia": (0.0, 1e7),
}

#: Largest YAML text read, in bytes.
MAX_YAML_BYTES = 10_000_000
#: Largest number of YAML nodes (scalars, lists, mappings), aliases expanded.
MAX_YAML_NODES = 200_000
#: Deepest nesting of YAML lists and mappings.
MAX_YAML_DEPTH = 32
#: Most shaft finite elements (an upper bound: elements per section, plus one per
#: node placed inside a section by a bearing, disk, coupling or unbalance).
MAX_ELEMENTS = 1_000
#: Most film cells n_theta x n_zeta of one bearing.
MAX_FILM_CELLS = 100_000
#: Most points of one study (threshold searches, grid points, or continuation
#: point budget, over all textures).
MAX_STUDY_POINTS = 1_000_000
#: Longest name (configuration, bearing, disk, coupling), in characters.
MAX_NAME_LENGTH = 200

#: The size limits as documented: (name, value, what is counted).
SIZES: tuple[tuple[str, int, str], ...] = (
    ("YAML text", MAX_YAML_BYTES, "bytes of a configuration file or text"),
    ("YAML nodes", MAX_YAML_NODES, "scalars, lists and mappings, with aliases expanded"),
    ("YAML depth", MAX_YAML_DEPTH, "levels of nested lists and mappings"),
    (
        "shaft elements",
        MAX_ELEMENTS,
        "sum over sections of ceil(length / element length), plus one per station "
        "(bearing, disk, coupling, unbalance)",
    ),
    ("film cells", MAX_FILM_CELLS, "n_theta x n_zeta of one bearing"),
    (
        "study points",
        MAX_STUDY_POINTS,
        "textures x speeds or amplitudes (threshold studies), grid points, "
        "textures x max_points (continuation)",
    ),
    ("name length", MAX_NAME_LENGTH, "characters of a name"),
)
