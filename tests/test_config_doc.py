"""docs/config.md is generated from the schema and kept current."""

from __future__ import annotations

from pathlib import Path

from impactpb.config.config_doc import config_markdown
from impactpb.config.schema import ExperimentConfig
from impactpb.config.schema_control import RepetitiveControllerConfig

DOC = Path(__file__).resolve().parents[1] / "docs" / "config.md"


def test_docs_config_md_is_the_generated_text() -> None:
    assert DOC.read_text() == config_markdown(), (
        "docs/config.md is stale: python -m impactpb.config.config_doc > docs/config.md")


def test_every_key_is_documented_with_its_default() -> None:
    text = config_markdown()
    for name in ExperimentConfig.model_fields:
        assert f"| `{name}` |" in text, name
    for name in RepetitiveControllerConfig.model_fields:
        assert f"| `controller.{name}` |" in text, name
    assert "| `batch.vary.uniform` |" in text  # the batch block is included
    assert "| `reference.period` | float | required | Desired cycle time Td [s]. |" in text
    assert "| `controller.torque_limit` |" in text and "`none`" in text
