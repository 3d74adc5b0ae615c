"""The sweep's manifest, ``DIR/manifest.json``: what the sweep is, so a re-run can resume it.

It records the definition's digest (:meth:`~impactpb.sweep.spec.SweepSpec.digest`: the hash
of the resolved base config, the axes, the draws), the resolved base config itself, the
number of points, the convergence tolerance, the versions (impactpb, Pinocchio, numpy,
Python, Dask) and the git commit of the impactpb source tree (null outside a checkout).
A re-run into the same directory must have the same digest: it then skips the points
already complete.
"""

from __future__ import annotations

import datetime
import json
import os
import subprocess
from pathlib import Path
from typing import Any

from impactpb.errors import InputError
from impactpb.sweep.spec import SweepSpec

__all__ = ["MANIFEST_FILE", "git_commit", "prepare_manifest", "read_manifest"]

MANIFEST_FILE = "manifest.json"


def git_commit() -> str | None:
    """The commit of the impactpb source tree (``+dirty`` when modified), or None."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty.strip() else "") if head else None


def _versions() -> dict[str, str]:
    """impactpb, Pinocchio, numpy, Python and Dask versions."""
    import dask

    from impactpb.outputs import versions

    return {**versions(), "dask": str(dask.__version__)}


def read_manifest(out: str | Path) -> dict[str, Any] | None:
    """The manifest of a sweep directory, or None when it has none."""
    path = Path(out) / MANIFEST_FILE
    if not path.is_file():
        return None
    try:
        data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError(f"{path}: cannot read the sweep manifest: {err}") from err
    return data


def prepare_manifest(out: str | Path, spec: SweepSpec, n_points: int) -> dict[str, Any]:
    """Check a sweep directory against ``spec`` (resume), or write its manifest (new).

    Raises:
        InputError: DIR holds another sweep (different digest), or cannot be written.
    """
    out = Path(out)
    old = read_manifest(out)
    if old is not None:
        if old.get("digest") != spec.digest():
            raise InputError(f"{out}: holds another sweep (its base config, axes or draws "
                             "differ from this one); choose another --out")
        if old.get("tolerance") != spec.tolerance:  # the criterion only: points stay valid
            old["tolerance"] = spec.tolerance
            _write(out, old)
        return old
    data = {
        "digest": spec.digest(), **spec.describe(), "points": n_points,
        "tolerance": spec.tolerance,
        "source": None if spec.source is None else str(spec.source),
        "base_config": spec.config_text(), "versions": _versions(),
        "git_commit": git_commit(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    _write(out, data)
    return data


def _write(out: Path, data: dict[str, Any]) -> None:
    """Write the manifest atomically (temporary file, then rename)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        tmp = out / f".{MANIFEST_FILE}.{os.getpid()}"
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, out / MANIFEST_FILE)
    except OSError as err:
        raise InputError(f"{out}: cannot write the sweep: {err.strerror or err}") from err
