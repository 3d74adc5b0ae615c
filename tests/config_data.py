"""Paths of the test configs and the valid test config, shared by the config/CLI tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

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
