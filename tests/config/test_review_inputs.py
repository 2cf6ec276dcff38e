"""Inputs of the issue-12 reliability review, each refused with one line naming the key.

Review items 3 (study textures and duplicate points), 4 (absurd magnitudes), 10
(tracebacks instead of clean errors, configuration side) and 11 (inputs whose
size hangs the run).  Each case failed before this change: it ran as smooth,
passed ``check`` and died later, raised UnicodeDecodeError / RecursionError /
OverflowError / MemoryError, or ran for minutes; the cases are the review's.
"""

from __future__ import annotations

import copy
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from texstab.config import ConfigError, load_config, loads_config
from texstab.config.build import build_config, reference_rotor_text
from texstab.config.limits import MAX_ELEMENTS, MAX_YAML_NODES
from texstab.config.source import Source, read_yaml

REFERENCE = reference_rotor_text()
ROOT = Path(__file__).resolve().parents[2]


def _error(text: str, overrides: tuple[str, ...] = ()) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        loads_config(text, overrides)
    assert "\n" not in str(info.value)
    return info.value


def _study(body: str) -> str:
    return REFERENCE + "study:\n" + "".join(f"  {line}\n" for line in body.strip().splitlines())


FIG5 = """kind: bisect-unbalance
speeds: {start: 2500 rad/s, stop: 3000 rad/s, count: 2}
"""

# ------------------------------------------------------------- review 3: study textures


@pytest.mark.parametrize(
    ("study", "path", "fragment"),
    [
        (FIG5 + "textures: [{amplitude: 0.5}]", "study.textures[0].kind", "needs its kind"),
        (FIG5 + "textures: [{}]", "study.textures[0].kind", "needs its kind"),
        (
            FIG5 + "textures: [{kind: dimples, amplitude: 0.3, groove_width: 0.2}]",
            "study.textures[0].groove_width",
            "applies only to texture kind grooves",
        ),
        (
            FIG5 + "textures: [{kind: smooth, amplitude: 0.3}]",
            "study.textures[0].amplitude",
            "smooth",
        ),
        (
            FIG5
            + "textures: [{kind: transverse, amplitude: 0.5}, {kind: transverse, amplitude: 0.5}]",
            "study.textures[1]",
            "list each texture once",
        ),
        (
            "kind: bisect-unbalance\nspeeds: {start: 2500 rad/s, stop: 2500 rad/s, count: 3}",
            "study.speeds.stop",
            "same point",
        ),
        (
            "kind: texture-sweep\nspeed: 2500 rad/s\namplitudes: [0.1, 0.1, 0.2]\n"
            "textures: [{kind: transverse}]",
            "study.amplitudes[1]",
            "each once",
        ),
        (
            "kind: texture-sweep\nspeed: 2500 rad/s\namplitudes: [0.1, 0.2]\n"
            "textures: [{kind: transverse}, {kind: transverse, amplitude: 0.3}]",
            "study.textures[1]",
            "list each texture once",
        ),
        (
            "kind: texture-sweep\nspeed: 2500 rad/s\namplitudes: [0.1, 0.2]\n"
            "textures: [{kind: smooth}]",
            "study.textures[0].kind",
            "varies the amplitude",
        ),
        (
            "kind: texture-sweep\nspeed: 2500 rad/s\namplitudes: [0.1, 0.2]",
            "study.textures",
            "configured bearings are smooth",
        ),
        (
            "kind: continuation\nparameter: texture_amplitude\nstart: 0.1\nstop: 0.3",
            "study.textures",
            "needs textured bearings",
        ),
        (
            "kind: grid\nparameters: {speed: [2500 rad/s, 2600 rad/s, 2500 rad/s]}",
            "study.parameters.speed",
            "value 2 repeats value 0",
        ),
        (
            "kind: grid\nmode: zip\nparameters:\n  speed: [2500 rad/s, 2500 rad/s]\n"
            "  unbalance[0].magnitude: [1 g*mm, 1 g*mm]",
            "study.parameters",
            "row 1 repeats row 0",
        ),
        (
            "kind: continuation\nparameter: speed\nstart: 2500\nstop: 3000 rad/s",
            "study.start",
            "unit missing",
        ),
        ("kind: grid\nparameters: {speed: [2500 rad/s]}\ntolerance: 0.01", "study.tolerance",
         "not used by a grid"),
    ],
)
def test_study_textures_and_duplicate_points_are_refused_before_any_work(study, path, fragment):
    err = _error(_study(study))
    assert err.path == path, str(err)
    assert fragment in str(err)
    assert err.line is not None


def test_texture_without_kind_on_a_bearing_is_refused():
    err = _error(REFERENCE, ("bearings[0].texture={amplitude: 0.5}",))
    assert err.path == "bearings[0].texture.kind"
    assert "needs its kind" in str(err)


def test_valid_studies_still_pass():
    both = "textures: [{kind: transverse, amplitude: 0.5}, {kind: smooth}]"
    cfg = loads_config(_study(FIG5 + both))
    assert cfg.study.point_count() == 4
    for name in ("quick-fig4", "quick-fig5", "quick-fig6", "quick-grid", "paper-fig5"):
        assert load_config(ROOT / "studies" / f"{name}.yaml").study is not None


# ------------------------------------------------------------- review 4: absurd magnitudes


@pytest.mark.parametrize(
    ("override", "path"),
    [
        ("shaft.sections[0].length=1e300 mm", "shaft.sections[0].length"),
        ("bearings[0].clearance=1e300 m", "bearings[0].clearance"),
        ("bearings[0].clearance=1e-300 m", "bearings[0].clearance"),
        ("unbalance[0].magnitude=1e160 g*mm", "unbalance[0].magnitude"),
        ("speed=1e30 rad/s", "speed"),
        ("materials.steel.density=1e200 kg/m^3", "materials.steel.density"),
        ("bearings[0].viscosity=1e-200 Pa*s", "bearings[0].viscosity"),
        ("couplings[0].radial_stiffness=1e250 N/m", "couplings[0].radial_stiffness"),
        ("gravity=1e20 m/s^2", "gravity"),
        ("solver.samples=10000000000000000000000000000000000000000", "solver.samples"),
        ("solver.tolerance=5", "solver.tolerance"),
        ("solver.stability_tolerance=3", "solver.stability_tolerance"),
        ("solver.harmonics=100000", "solver.harmonics"),
        ("bearings[0].mesh.n_theta=100000000", "bearings[0].mesh.n_theta"),
    ],
)
def test_absurd_magnitudes_are_refused_naming_the_key(override, path):
    err = _error(REFERENCE, (override,))
    assert err.path == path, str(err)
    assert "limit" in err.message or "smallest" in err.message
    assert "(from --set)" in str(err)


def test_absurd_study_values_are_refused():
    err = _error(_study("kind: bisect-unbalance\nspeeds: {start: 2500 rad/s, stop: 3000 rad/s, "
                        "count: 1000000000}"))
    assert err.path == "study.speeds.count" and "limit" in err.message
    err = _error(_study(FIG5 + "tolerance: 5"))
    assert err.path == "study.tolerance"
    err = _error(_study("kind: continuation\nparameter: unbalance\nstart: 1 g*mm\n"
                        "stop: 1e160 g*mm\nspeed: 2500 rad/s"))
    assert err.path == "study.stop" and "limit" in err.message


def test_generous_real_rotors_pass():
    """A 20 m, 50 t turbine-generator-sized shaft is within the limits."""
    cfg = load_config(None, ["shaft.sections[0].length=20 m", "shaft.max_element_length=50 mm",
                             "bearings[1].position=19 m", "materials.steel.density=7800 kg/m^3",
                             "unbalance[0].magnitude=50 kg*m", "bearings[*].clearance=300 um"])
    assert cfg.shaft_length == 20.0


# ------------------------------------------------------------- review 10: one clean line


def _write(tmp_path: Path, data: bytes) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    ("data", "fragment"),
    [
        (REFERENCE.encode("utf-16"), "UTF-16"),
        (REFERENCE.encode("utf-32"), "UTF-32"),
        (b"name: caf\xe9\n" + REFERENCE.encode(), "not UTF-8 text (byte 0xe9 at offset 9)"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary data, not YAML text"),
        (b"name: a\x00b\n", "NUL byte at offset 7"),
        (b"x: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested deeper than"),
        (b"x: &a [*a]\n", "nested deeper than"),
        (b"x: " + b"9" * 5000 + b"\n", "cannot read a value"),
    ],
)
def test_unreadable_files_give_one_line_naming_the_file(tmp_path, data, fragment):
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(path) in str(info.value)
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_utf8_with_a_byte_order_mark_is_read(tmp_path):
    path = _write(tmp_path, b"\xef\xbb\xbf" + REFERENCE.encode())
    assert load_config(path) == load_config()


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ('name="a\\0b"', "control characters"),
        ("name=../../x", "path separator"),
        ("name=..", "'..'"),
        ("name=a\\b", "path separator"),
        ('bearings[0].name="A\\nB"', "control characters"),
        ("name=" + "x" * 300, "longer than 200"),
    ],
)
def test_names_cannot_escape_the_results_directory(override, fragment):
    err = _error(REFERENCE, (override,))
    assert err.path.endswith("name") and fragment in err.message


def test_the_command_line_prints_one_line_and_no_traceback(tmp_path):
    path = _write(tmp_path, REFERENCE.encode("utf-16"))
    run = subprocess.run([sys.executable, "-m", "texstab.cli.main", "check", str(path)],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert run.returncode != 0
    assert "Traceback" not in run.stderr
    assert "UTF-16" in run.stderr and str(path) in run.stderr


# ------------------------------------------------------------- review 11: sizes


def _alias_bomb(levels: int) -> str:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_is_refused_while_loading():
    start = time.process_time()
    with pytest.raises(ConfigError, match=f"more than {MAX_YAML_NODES} YAML nodes"):
        loads_config(_alias_bomb(9))
    assert time.process_time() - start < 30  # loose guard against a regression to a hang
    flow = "[&a0 [x, x, x, x, x, x, x, x, x]" + "".join(
        f", &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)
    ) + "]"
    err = _error(REFERENCE, (f"study={flow}",))  # the same bomb as a --set value
    assert err.path == "study" and "YAML nodes" in err.message


@pytest.mark.parametrize(
    ("overrides", "path"),
    [
        (
            ["shaft.sections=["
             + ", ".join(["{length: 1 mm, outer_radius: 2.5 mm, material: steel}"] * 5000)
             + "]"],
            "shaft.sections",
        ),
        (["shaft.max_element_length=1 nm"], "shaft.max_element_length"),
        (["shaft.sections[0].element_length=10 um"], "shaft.sections[0].element_length"),
        (["shaft.sections[0].elements=100000"], "shaft.sections[0].elements"),
        (["bearings[0].mesh={n_theta: 2000, n_zeta: 1000}"], "bearings[0].mesh.n_zeta"),
    ],
)
def test_inputs_too_large_to_run_are_refused_before_meshing(overrides, path):
    err = _error(REFERENCE, tuple(overrides))
    assert err.path == path, str(err)
    assert "limit" in err.message


def test_the_element_bound_holds_on_the_real_mesh():
    """The element count the validation bounds is at least the mesher's (rotor/mesh.py)."""
    from texstab.config.validate import element_count_bound
    from texstab.system.build import rotor_model

    for overrides in ([], ["shaft.max_element_length=0.5 mm"], ["shaft.sections[0].elements=7"]):
        cfg = load_config(None, overrides)
        mesh = rotor_model(cfg).mesh
        assert len(mesh.element_lengths) <= element_count_bound(cfg) <= MAX_ELEMENTS


# ------------------------------------------------------------- studies: mutation fuzz

STUDY_JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True),
    st.text(max_size=8),
    st.lists(st.one_of(st.integers(), st.text(max_size=4)), max_size=3),
    st.dictionaries(st.sampled_from(["kind", "amplitude", "x"]), st.integers(), max_size=2),
    st.sampled_from(["2500 rad/s", "1e300 rad/s", "0.5 g*mm", "transverse", "grid", "speed"]),
)
STUDY_BASES = [
    read_yaml((ROOT / "studies" / f"{name}.yaml").read_text(encoding="utf-8")).data
    for name in ("quick-fig4", "quick-fig5", "quick-fig6", "quick-grid")
]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 3),
    st.lists(st.tuples(st.integers(0, 10**6), STUDY_JUNK), min_size=1, max_size=3),
)
def test_mutated_studies_give_config_errors_only(base, mutations):
    data = copy.deepcopy(STUDY_BASES[base])
    for index, junk in mutations:
        nodes = [(data, "study")]
        stack = [data["study"]] if isinstance(data["study"], dict | list) else []
        while stack:  # every (container, key) inside the study section
            node = stack.pop()
            items = node.items() if isinstance(node, dict) else enumerate(node)
            for k, v in items:
                nodes.append((node, k))
                if isinstance(v, dict | list):
                    stack.append(v)
        parent, key = nodes[index % len(nodes)]
        parent[key] = junk
    try:
        cfg = build_config(Source(data=data))
    except ConfigError as err:
        assert "\n" not in str(err)
    else:
        assert cfg.study is None or cfg.study.point_count() >= 0


def test_set_values_keep_their_yaml_meaning():
    """--set values now go through the size-limited reader: null, scalars, flows unchanged."""
    assert load_config(None, ["solver.floquet_modes=null"]).solver.floquet_modes is None
    assert load_config(None, ["solver.floquet_modes="]).solver.floquet_modes is None
    cfg = load_config(None, ["bearings[0].texture={kind: transverse, amplitude: 0.5}",
                             "solver.harmonics=7", "speed=3000 rad/s"])
    assert (cfg.bearings[0].texture.amplitude, cfg.solver.harmonics, cfg.speed) == (0.5, 7, 3000)
    err = _error(REFERENCE, ("speed=[1, 2",))
    assert err.path == "speed" and "cannot read value" in err.message


def test_material_names_follow_the_name_rules():
    err = _error(REFERENCE.replace("  steel:", "  ../steel:", 1))
    assert err.path == "materials.../steel" and "path separator" in err.message
