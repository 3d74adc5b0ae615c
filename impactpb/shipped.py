"""The files shipped with the package: experiment configs and robot URDFs.

They live inside the package (``impactpb/configs/*.yaml``, ``impactpb/robots/*.urdf``) so
that an installed impactpb finds them from any working directory; a checkout also has
the repository-root links ``configs/`` and ``robots/`` to the same folders. A shipped
config refers to its URDF by a path relative to itself (``../robots/uemura_2link.urdf``),
which resolves inside the package as well as in a checkout.

Names are file stems: ``paper_2link`` is ``configs/paper_2link.yaml`` (the suffix may be
given too); the configs of the folders :data:`CONFIG_GROUPS` are named with their folder,
``zoo/ur5`` for ``configs/zoo/ur5.yaml``. The files are located with
:func:`importlib.resources.files`, and returned as filesystem paths: configs refer to
URDFs by relative path, so the package must be installed as files (not zipped), which pip
always does.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from impactpb.errors import UnknownShippedFileError

__all__ = [
    "CONFIG_GROUPS",
    "CONFIG_SUFFIX",
    "ROBOT_SUFFIX",
    "config_path",
    "robot_path",
    "shipped_configs",
    "shipped_robots",
]

CONFIG_SUFFIX = ".yaml"
"""Suffix of a shipped experiment config."""

ROBOT_SUFFIX = ".urdf"
"""Suffix of a shipped robot description."""

CONFIG_GROUPS = ("zoo", "studies")
"""Folders of ``configs/`` whose experiment configs are shipped too, as ``<folder>/<stem>``
(one per catalogue arm; the robustness studies). ``configs/sweeps/`` holds sweep files."""


def _folder(name: str) -> Path:
    return Path(str(files("impactpb") / name))


def _stems(root: Path, suffix: str) -> list[str]:
    if not root.is_dir():  # pragma: no cover - a broken installation
        return []
    return sorted(p.name[: -len(suffix)] for p in root.iterdir()
                  if p.name.endswith(suffix) and p.is_file())


def _names(folder: str, suffix: str, groups: tuple[str, ...] = ()) -> list[str]:
    """The folder's stems, then ``group/stem`` for each of its subfolders ``groups``."""
    root = _folder(folder)
    return _stems(root, suffix) + [f"{group}/{stem}" for group in groups
                                   for stem in _stems(root / group, suffix)]


def _lookup(kind: str, folder: str, suffix: str, name: str,
            groups: tuple[str, ...] = ()) -> Path:
    stem = str(name)
    if stem.endswith(suffix):
        stem = stem[: -len(suffix)]
    available = _names(folder, suffix, groups)
    if stem not in available:  # also rejects any other folder part ("a/b", "..")
        raise UnknownShippedFileError(kind, str(name), available)
    return _folder(folder) / f"{stem}{suffix}"


def shipped_configs(groups: bool = False) -> list[str]:
    """Names of the shipped experiment configs of ``configs/``, sorted (``paper_2link``).

    Args:
        groups: Also those of the folders :data:`CONFIG_GROUPS`, after them (``zoo/ur5``).
    """
    return _names("configs", CONFIG_SUFFIX, CONFIG_GROUPS if groups else ())


def shipped_robots() -> list[str]:
    """Names of the shipped robot URDFs, sorted (e.g. ``uemura_2link``)."""
    return _names("robots", ROBOT_SUFFIX)


def config_path(name: str) -> Path:
    """The file of a shipped experiment config.

    Args:
        name: Config name, with or without ``.yaml`` (``paper_2link``, ``zoo/ur5``).

    Returns:
        The path of ``impactpb/configs/<name>.yaml``.

    Raises:
        UnknownShippedFileError: No shipped config has this name (the message lists them).
    """
    return _lookup("config", "configs", CONFIG_SUFFIX, name, CONFIG_GROUPS)


def robot_path(name: str) -> Path:
    """The file of a shipped robot URDF.

    Args:
        name: Robot name, with or without ``.urdf`` (``uemura_2link``).

    Returns:
        The path of ``impactpb/robots/<name>.urdf``.

    Raises:
        UnknownShippedFileError: No shipped URDF has this name (the message lists them).
    """
    return _lookup("robot", "robots", ROBOT_SUFFIX, name)
