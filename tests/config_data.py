"""Paths of the test configs and the valid test config, shared by the config/CLI tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from impactpb.config import Experiment
from impactpb.errors import ConfigError
from impactpb.shipped import config_path, robot_path

REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data" / "configs"
VALID = DATA / "valid_2link.yaml"
# the shipped files, where they are (impactpb/configs, impactpb/robots: config paths are
# resolved through the repository-root links configs/ and robots/ to these)
PASSIVE = config_path("passive_2link")
URDF = robot_path("uemura_2link")


def raw_valid() -> dict[str, Any]:
    """The valid test config with an absolute URDF path (so it can be written anywhere)."""
    raw: dict[str, Any] = yaml.safe_load(VALID.read_text())
    raw["robot"]["urdf"] = str(URDF)
    return raw


def write(tmp_path: Path, raw: dict[str, Any], name: str = "exp.yaml") -> Path:
    """Write ``raw`` as the YAML file ``tmp_path / name``."""
    p = tmp_path / name
    p.write_text(yaml.safe_dump(raw, sort_keys=False))
    return p


def config_error(raw: dict[str, Any]) -> ConfigError:
    """The ConfigError that validating ``raw`` raises."""
    with pytest.raises(ConfigError) as info:
        Experiment.from_dict(raw)
    return info.value
