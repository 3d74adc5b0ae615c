"""``impactpb sweep-report DIR``: the region-of-convergence maps of a sweep directory.

Reads ``DIR/summary.parquet`` and the axes of ``DIR/manifest.json`` and writes into
``DIR/figures/``: ``map_<x>__<y>.png`` (:func:`impactpb.viz.plots.sweep_maps.convergence_map`:
the final error, max |Δq| over the last second [rad], on a log colour scale, over the two
axes, with the convergence boundary; a point that failed or diverged counts as failed) and
``curves_<x>.png`` (the error against x, one curve per value of y). The axes default to
the first two numeric axes with more than one value.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from impactpb.errors import InputError
from impactpb.sweep.manifest import read_manifest
from impactpb.sweep.summary import read_summary

__all__ = ["ERROR_COLUMN", "write_report"]

ERROR_COLUMN = "max_abs_dq_last_second"
"""The final error the maps show [rad]."""


def _numeric_axes(rows: list[dict[str, Any]], names: list[str]) -> list[str]:
    """The axes whose values are numbers and take more than one value."""
    out = []
    for name in names:
        values = [r.get(name) for r in rows]
        if all(isinstance(v, (int, float)) for v in values) and len(set(values)) > 1:
            out.append(name)
    return out


def _file_part(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def write_report(out: str | Path, x: str | None = None, y: str | None = None) -> list[Path]:
    """Draw the maps of a sweep directory into ``DIR/figures``.

    Args:
        out: The sweep directory.
        x: The horizontal axis (default: the first numeric axis).
        y: The vertical axis (default: the second one; none: curves only).

    Returns:
        The files written.

    Raises:
        InputError: No summary or manifest, or ``x`` / ``y`` is not a numeric axis.
    """
    from impactpb.viz.plots.sweep_maps import convergence_map, error_curves

    out = Path(out)
    rows = read_summary(out)
    manifest = read_manifest(out)
    if manifest is None:
        raise InputError(f"{out}: no manifest.json (not a sweep directory)")
    tolerance = manifest.get("tolerance")
    numeric = _numeric_axes(rows, [a["name"] for a in manifest.get("axes", [])])
    for given, flag in ((x, "--x"), (y, "--y")):
        if given is not None and given not in numeric:
            raise InputError(f"{flag} {given}: not a numeric axis with several values "
                             f"(axes: {', '.join(numeric) or 'none'})")
    x = x or (numeric[0] if numeric else None)
    if x is None:
        raise InputError(f"{out}: no numeric axis with several values to draw")
    y = y or next((a for a in numeric if a != x), None)
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    err = [r.get(ERROR_COLUMN) if r.get("status") == "ok" else None for r in rows]
    written = []
    if y is not None:
        fig = convergence_map([r[x] for r in rows], [r[y] for r in rows], err,
                              [bool(r["converged"]) for r in rows], x, y,
                              "max |Δq| over the last second [rad]")
        path = figures / f"map_{_file_part(x)}__{_file_part(y)}.png"
        fig.savefig(path, dpi=110)
        written.append(path)
    fig = error_curves([r[x] for r in rows], err, x,
                       None if y is None else [r[y] for r in rows], y or "",
                       tolerance, "max |Δq| over the last second [rad]")
    path = figures / f"curves_{_file_part(x)}.png"
    fig.savefig(path, dpi=110)
    written.append(path)
    return written
