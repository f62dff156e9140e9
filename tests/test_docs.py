"""docs/ stays true to the code."""
from hydrasim.docgen import components_markdown
from tests.conftest import ROOT


def test_component_reference_is_current():
    committed = (ROOT / "docs" / "components.md").read_text()
    assert committed == components_markdown(), \
        "docs/components.md is stale: run  python -m hydrasim.docgen > docs/components.md"


def test_yaml_reference_names_every_top_level_key_and_setting():
    from hydrasim.circuit import Settings
    from hydrasim.fluid import Fluid
    from hydrasim.yaml_io import TOP_KEYS
    text = (ROOT / "docs" / "yaml-reference.md").read_text()
    for key in list(TOP_KEYS) + list(Settings.UNITS) + list(Fluid.UNITS):
        assert f"`{key}`" in text, f"docs/yaml-reference.md does not document {key!r}"
