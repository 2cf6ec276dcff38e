"""The configuration reference in docs/ is the one generated from the schema."""

from pathlib import Path

from texstab.config.reference import markdown_reference

ROOT = Path(__file__).resolve().parents[2]


def test_configuration_reference_is_current():
    text = (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    assert markdown_reference() in text, (
        "docs/configuration.md is stale: regenerate its key reference with "
        "python -m texstab.config.reference"
    )


def test_reference_example_is_the_shipped_rotor():
    shipped = (ROOT / "texstab" / "config" / "paper-rotor.yaml").read_text(encoding="utf-8")
    assert shipped in (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    assert shipped == (ROOT / "studies" / "paper-rotor.yaml").read_text(encoding="utf-8")


def test_the_python_example_runs():
    text = (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    section = text[text.index("## From Python") :]
    code = section[section.index("```python") + len("```python") : section.index("```\n")]
    namespace: dict = {}
    exec(compile(code, "docs/configuration.md", "exec"), namespace)
    cfg, solver = namespace["cfg"], namespace["solver"]
    assert cfg.speed == 3000.0 and cfg.solver.harmonics == 7
    assert [b.clearance for b in cfg.bearings] == [12e-6, 12e-6]
    assert solver.samples == 32
