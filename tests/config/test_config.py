"""Configuration: units, malformed inputs, overrides, round trip, and a mutation fuzz."""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from texstab.config import Config, ConfigError, load_config, loads_config, parse_quantity
from texstab.config.build import build_config, reference_rotor_text
from texstab.config.dump import dump_config
from texstab.config.source import Source, read_yaml
from texstab.config.units import UnitError

REFERENCE = reference_rotor_text()


def test_units_convert_to_si():
    assert parse_quantity("10 um", "length") == 1e-5
    assert parse_quantity("0.014 N*m/deg", "angular_stiffness") == pytest.approx(
        0.014 * 180 / math.pi
    )
    assert parse_quantity("7800 kg/m^3", "density") == 7800.0
    assert parse_quantity("2 mPa*s", "viscosity") == pytest.approx(2e-3)
    assert parse_quantity("2 cP", "viscosity") == pytest.approx(2e-3)
    assert parse_quantity("-1 bar", "pressure") == -1e5
    assert parse_quantity("60000 rpm", "angular_speed") == pytest.approx(2000 * math.pi)
    assert parse_quantity("0.5 g*mm", "unbalance") == pytest.approx(5e-7)
    assert parse_quantity("1e-7 kg*m^2", "inertia") == pytest.approx(1e-7)


@pytest.mark.parametrize(
    ("value", "dimension", "fragment"),
    [
        (10, "length", "unit missing"),
        ("10", "length", "unit missing"),
        ("10 m/s", "length", "not a length"),
        ("ten mm", "length", "cannot read"),
        ("10 parsec", "length", "unknown unit"),
        ("1 N*m", "angular_stiffness", "not an angular stiffness"),
        (True, "length", "expected a length"),
    ],
)
def test_unit_errors(value, dimension, fragment):
    with pytest.raises(UnitError, match=fragment):
        parse_quantity(value, dimension)


def test_reference_rotor_values_from_the_paper():
    cfg = load_config()
    assert cfg.shaft_length == pytest.approx(0.130)
    assert cfg.shaft.sections[0].outer_radius == pytest.approx(2.5e-3)
    steel = cfg.materials["steel"]
    assert (steel.youngs_modulus, steel.poisson_ratio, steel.density) == (211e9, 0.3, 7800.0)
    assert steel.internal_damping == pytest.approx(2e-7)
    assert [b.name for b in cfg.bearings] == ["A", "B"]
    for b in cfg.bearings:
        assert (b.length, b.clearance, b.viscosity) == (5e-3, 1e-5, 0.002)
        assert b.ambient_pressure - b.cavitation_pressure == pytest.approx(1e5)
    assert cfg.couplings[0].radial_stiffness == 8400.0
    assert cfg.couplings[0].angular_stiffness == pytest.approx(0.014 * 180 / math.pi)
    disk = cfg.disks[0]
    assert (disk.outer_radius, disk.length, disk.inner_radius) == (7.5e-3, 5e-3, 2.5e-3)


def _set(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


# Each malformed input gives exactly one ConfigError naming the key (and line where known).
MALFORMED = [
    (
        "typo in a key",
        _set(REFERENCE, "clearance: 10 um", "clearence: 10 um"),
        "bearings[0].clearence",
        "did you mean 'clearance'",
    ),
    (
        "wrong type",
        _set(REFERENCE, "clearance: 10 um", "clearance: [10, um]"),
        "bearings[0].clearance",
        "expected a length",
    ),
    (
        "negative clearance",
        _set(REFERENCE, "clearance: 10 um", "clearance: -10 um"),
        "bearings[0].clearance",
        "must be positive",
    ),
    (
        "missing section",
        REFERENCE[: REFERENCE.index("shaft:")] + REFERENCE[REFERENCE.index("disks:") :],
        "shaft",
        "missing required key 'shaft'",
    ),
    (
        "bearing beyond the shaft end",
        _set(REFERENCE, "position: 100 mm", "position: 129 mm"),
        "bearings[1].position",
        "outside the shaft",
    ),
    (
        "unit missing",
        _set(REFERENCE, "viscosity: 0.002 Pa*s", "viscosity: 0.002"),
        "bearings[0].viscosity",
        "unit missing",
    ),
    (
        "unknown material",
        _set(REFERENCE, "material: steel", "material: stel"),
        "shaft.sections[0].material",
        "did you mean 'steel'",
    ),
    (
        "texture deeper than the film",
        _set(
            REFERENCE,
            "    cavitation_pressure: -1 bar\n",
            "    cavitation_pressure: -1 bar\n    texture: {kind: transverse, amplitude: 1.0}\n",
        ),
        "bearings[1].texture.amplitude",
        "below 1",
    ),
    (
        "unknown texture",
        _set(
            REFERENCE,
            "    cavitation_pressure: -1 bar\n",
            "    cavitation_pressure: -1 bar\n    texture: {kind: transversal}\n",
        ),
        "bearings[1].texture.kind",
        "did you mean 'transverse'",
    ),
    (
        "disk overlapping a bearing",
        _set(REFERENCE, "position: 65 mm", "position: 31 mm"),
        "bearings[0].position",
        "overlaps disks[0]",
    ),
    (
        "disk outside the shaft",
        _set(REFERENCE, "position: 65 mm", "position: 140 mm"),
        "disks[0].position",
        "beyond the shaft end",
    ),
    (
        "cavitation above ambient",
        _set(REFERENCE, "cavitation_pressure: -1 bar", "cavitation_pressure: 2 bar"),
        "bearings[0].cavitation_pressure",
        "below the ambient",
    ),
    (
        "negative length",
        _set(REFERENCE, "length: 130 mm", "length: -130 mm"),
        "shaft.sections[0].length",
        "must be positive",
    ),
    (
        "wrong dimension",
        _set(REFERENCE, "speed: 2500 rad/s", "speed: 2500 m/s"),
        "speed",
        "not an angular speed",
    ),
    (
        "too few samples",
        REFERENCE + "solver: {harmonics: 10, samples: 16}\n",
        "solver.samples",
        "aliasing",
    ),
    (
        "a list where a mapping belongs",
        _set(REFERENCE, "gravity: 9.81 m/s^2", "gravity: [1]"),
        "gravity",
        "expected an acceleration",
    ),
    (
        "duplicate bearing name",
        _set(REFERENCE, "name: B", "name: A"),
        "bearings[1].name",
        "duplicate",
    ),
    ("YAML syntax", REFERENCE + "\nbroken: [1, 2\n", "", "not valid YAML"),
]


@pytest.mark.parametrize(
    ("label", "text", "path", "fragment"), MALFORMED, ids=[m[0] for m in MALFORMED]
)
def test_malformed_inputs_give_one_clear_error(label, text, path, fragment):
    with pytest.raises(ConfigError) as info:
        loads_config(text)
    err = info.value
    assert err.path == path, str(err)
    assert fragment in str(err)
    assert str(err).startswith(path or "<top level>")


def test_errors_carry_the_line_number():
    text = _set(REFERENCE, "clearance: 10 um", "clearance: -10 um")
    line = next(i for i, t in enumerate(text.splitlines(), 1) if "clearance: -10 um" in t)
    with pytest.raises(ConfigError) as info:
        loads_config(text)
    assert info.value.line == line
    assert f"line {line}" in str(info.value)


def test_overrides_are_validated_like_the_file():
    cfg = load_config(None, ["bearings[0].clearance=12um", "speed=3000 rad/s"])
    assert cfg.bearings[0].clearance == pytest.approx(12e-6)
    assert cfg.bearings[1].clearance == pytest.approx(10e-6)
    assert cfg.speed == 3000.0
    cfg = load_config(None, ["bearings[1].texture={kind: longitudinal, amplitude: 0.5}"])
    assert (cfg.bearings[1].texture.kind, cfg.bearings[1].texture.amplitude) == (
        "longitudinal",
        0.5,
    )
    for bad, path in [
        ("bearings[0].clearance=-1 um", "bearings[0].clearance"),
        ("bearings[0].clearence=1 um", "bearings[0].clearence"),
        ("bearings[7].length=1 mm", "bearings[7]"),
        ("speed", "speed"),
        ("bearings[x=1", "bearings[x"),
    ]:
        with pytest.raises(ConfigError) as info:
            load_config(None, [bad])
        assert info.value.path == path
        assert "--set" in str(info.value)


def test_valid_files_round_trip(tmp_path):
    for path in (None, "studies/paper-rotor.yaml", "studies/paper-rotor-overhung.yaml"):
        cfg = load_config(path)
        again = loads_config(dump_config(cfg))
        assert again == cfg
    lumped = (
        "disks[0]={position: 65 mm, mass: 2 g, diametral_inertia: 3e-8 kg*m^2, "
        "polar_inertia: 6e-8 kg*m^2}"
    )
    cfg = load_config(None, [lumped])
    assert cfg.disks[0].mass == pytest.approx(2e-3)
    assert loads_config(dump_config(cfg)) == cfg


def test_shipped_studies_are_valid():
    assert isinstance(load_config("studies/paper-rotor.yaml"), Config)
    overhung = load_config("studies/paper-rotor-overhung.yaml")
    assert overhung.disks[0].position > max(b.position for b in overhung.bearings)


# ----------------------------------------------------------------------------- mutation fuzz

JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True),
    st.text(max_size=12),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from(["-10 um", "1e400 m", "nan mm", "3 bar", "0 mm", "-0.5", "inf rad/s"]),
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _mutate(data, path, action, junk, name):
    if not path:
        return junk if action == "retype" else data
    parent = data
    for step in path[:-1]:
        parent = parent[step]
    key = path[-1]
    if action == "drop":
        del parent[key]
    elif action == "rename" and isinstance(parent, dict):
        parent[name] = parent.pop(key)
    elif action == "retype":
        parent[key] = junk
    elif action == "flip":
        value = parent[key]
        if isinstance(value, str) and value[:1].isdigit():
            parent[key] = "-" + value
        elif isinstance(value, int | float) and not isinstance(value, bool):
            parent[key] = -value
    elif action == "insert" and isinstance(parent[key], dict):
        parent[key][name] = junk
    return data


BASE = read_yaml(REFERENCE).data


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.integers(0, 10**6),
            st.sampled_from(["drop", "rename", "retype", "flip", "insert"]),
            JUNK,
            st.text(min_size=1, max_size=8),
        ),
        min_size=1,
        max_size=3,
    )
)
def test_mutated_configurations_never_crash(mutations):
    data = copy.deepcopy(BASE)
    for index, action, junk, name in mutations:
        paths = list(_paths(data))
        data = _mutate(data, paths[index % len(paths)], action, junk, name)
    try:
        cfg = build_config(Source(data=data))
    except ConfigError as err:
        assert str(err)
    else:
        assert isinstance(cfg, Config)
        assert loads_config(yaml.safe_dump(yaml.safe_load(dump_config(cfg)))) == cfg


def test_wildcard_override_sets_every_item():
    cfg = load_config(None, ["bearings[*].texture={kind: longitudinal, amplitude: 0.3}",
                             "bearings[*].clearance=12 um"])
    assert all(b.texture.kind == "longitudinal" and b.texture.amplitude == 0.3
               for b in cfg.bearings)
    assert all(b.clearance == pytest.approx(12e-6) for b in cfg.bearings)
    with pytest.raises(ConfigError, match=r"\[\*\] needs a list"):
        load_config(None, ["shaft[*].x=1"])
