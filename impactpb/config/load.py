"""Load an experiment from a YAML file, or from the name of a shipped config."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from impactpb.config.experiment import Experiment
from impactpb.config.yaml_io import read_config_file
from impactpb.errors import InputError, UnknownShippedFileError

__all__ = ["load_experiment", "resolve_config"]


def resolve_config(path: str | Path) -> Path:
    """The config file ``path`` names: the file itself, else a shipped config of that name.

    A shipped config (:mod:`impactpb.shipped`, e.g. ``paper_2link`` or ``zoo/ur5``) is used
    only when no file ``path`` exists and ``path`` is a bare name (no folder part but one of
    :data:`~impactpb.shipped.CONFIG_GROUPS`, no suffix or ``.yaml``), so a file in the
    working directory always wins.

    Args:
        path: A config file, or the name of a shipped config.

    Returns:
        The file to read (``path`` unchanged when it is not a shipped name; reading it then
        reports a missing file).

    Raises:
        InputError: ``path`` is a bare name that is neither a file nor a shipped config
            (the message lists the shipped configs).
    """
    from impactpb import shipped

    p = Path(path)
    grouped = len(p.parts) == 2 and p.parts[0] in shipped.CONFIG_GROUPS
    if p.exists() or not (len(p.parts) == 1 or grouped) or p.suffix not in (
            "", shipped.CONFIG_SUFFIX):
        return p
    try:
        return shipped.config_path(p.as_posix())
    except UnknownShippedFileError as err:
        listed = ", ".join(err.available) or "none"
        raise InputError(f"{p}: no such config file, nor a shipped config of that name "
                         f"(shipped configs: {listed})") from err


def load_experiment(
    path: str | Path,
    overrides: Iterable[str] | None = None,
) -> Experiment:
    """Read and validate a YAML experiment config.

    Args:
        path: The config file; relative paths inside it are relative to its folder. A bare
            name that is not a file (``"paper_2link"``) loads the shipped config of that
            name (:func:`resolve_config`).
        overrides: ``key=value`` overrides (``--set``), applied before validation.

    Returns:
        The validated experiment (not yet built).

    Raises:
        InputError: The file is missing or not valid YAML (the message names the file and
            line), or a field is invalid (a :class:`~impactpb.errors.ConfigError` naming it).
    """
    p = resolve_config(path)
    raw, lines = read_config_file(p)
    return Experiment.from_dict(raw, source=p, overrides=overrides, lines=lines)
