"""The summary table: ``DIR/summary.parquet`` (pyarrow) and ``DIR/summary.csv``.

One row per point, in expansion order: ``index``, ``id``, the varied values (one column per
axis, named after it), ``status`` (``ok``, ``failed``, ``diverged``, ``error``),
``exit_class``, ``converged`` (:func:`~impactpb.sweep.row.converged` with the sweep's
tolerance), the result columns of :mod:`impactpb.sweep.row`, ``wall_time`` [s] (the
point's share of its simulation), ``batch_size`` and ``cause``. In the CSV, list values
(per-joint draws, ``max_abs_dq_per_second``) are JSON text. Both files are rebuilt from the
point records and replaced atomically.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from impactpb.errors import InputError
from impactpb.sweep.row import ROW_KEYS, converged

__all__ = ["CSV_FILE", "PARQUET_FILE", "read_summary", "summary_rows", "write_summary"]

PARQUET_FILE = "summary.parquet"
CSV_FILE = "summary.csv"


def summary_rows(records: Sequence[Mapping[str, Any]], axis_names: Sequence[str],
                 tolerance: float) -> list[dict[str, Any]]:
    """The summary's rows from the point records (sorted by index)."""
    rows = []
    for rec in sorted(records, key=lambda r: int(r["index"])):
        results = dict(rec.get("results") or {})
        row: dict[str, Any] = {"index": int(rec["index"]), "id": rec["id"]}
        row.update({name: rec["values"].get(name) for name in axis_names})
        row["status"] = rec["status"]
        row["exit_class"] = rec["exit_class"]
        row["converged"] = converged({**results, "status": rec["status"]}, tolerance)
        row.update({key: results.get(key) for key in ROW_KEYS})
        row["wall_time"] = rec.get("wall_time")
        row["batch_size"] = rec.get("batch_size", 1)
        row["cause"] = rec.get("cause")
        rows.append(row)
    return rows


def _csv_value(x: Any) -> Any:
    return json.dumps(x) if isinstance(x, (list, dict)) else ("" if x is None else x)


def write_summary(out: str | Path, rows: Sequence[Mapping[str, Any]]) -> tuple[Path, Path]:
    """Write ``summary.parquet`` and ``summary.csv`` (each replaced atomically).

    Raises:
        InputError: A file cannot be written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    parquet, csv_path = out / PARQUET_FILE, out / CSV_FILE
    tmp_p, tmp_c = (out / f".{p.name}.{os.getpid()}" for p in (parquet, csv_path))
    columns = list(rows[0]) if rows else ["index", "id"]
    try:
        table = pa.Table.from_pylist([dict(r) for r in rows]) if rows else pa.table(
            {c: pa.array([], pa.string()) for c in columns})
        pq.write_table(table, tmp_p)
        with open(tmp_c, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(columns)
            for r in rows:
                writer.writerow([_csv_value(r.get(c)) for c in columns])
        os.replace(tmp_p, parquet)
        os.replace(tmp_c, csv_path)
    except OSError as err:
        raise InputError(f"{out}: cannot write the summary: {err.strerror or err}") from err
    return parquet, csv_path


def read_summary(out: str | Path) -> list[dict[str, Any]]:
    """The rows of ``DIR/summary.parquet``.

    Raises:
        InputError: DIR has no readable summary.
    """
    import pyarrow.parquet as pq

    path = Path(out) / PARQUET_FILE
    if not path.is_file():
        raise InputError(f"{out}: no {PARQUET_FILE} (not a sweep directory, or the sweep "
                         "has not written its summary yet)")
    try:
        rows: list[dict[str, Any]] = pq.read_table(path).to_pylist()
    except Exception as err:  # pyarrow raises its own types
        raise InputError(f"{path}: cannot read the summary: {err}") from err
    return rows
