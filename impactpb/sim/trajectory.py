"""The simulation log: :class:`Trajectory`, its file layout and per-robot slices.

Layout of a **single** run (``is_batch == False``); ``N`` rows, ``K`` impacts,
``C`` contact intervals, ``n`` joints:

=====================  ===========  ==========================================================
array                  shape        meaning
=====================  ===========  ==========================================================
``t``                  (N,)         time of the row [s]
``q, v``               (N, n)       joint positions [rad] / velocities [rad/s]
``tau``                (N, n)       torque held from this row on (zero-order hold) [N·m]
``q_d, v_d``           (N, n)       desired motion q_r(s), q̇_r(s) at the row's phase (eq. 8);
                                    NaN for a passive run without reference
``sdf``                (N,)         signed distance f of the tip [m]
``phase``              (N,)         phase s = t − t_s(i−1) (eq. 8) [s]
``in_contact``         (N,)         the robot is in sustained contact (constrained dynamics)
``force``              (N,)         normal contact force λ ≥ 0 while in contact, else 0 [N]
``kind``               (N,)         row kind: 0 control tick, 1 impact (pre), 2 impact (post),
                                    3 release (contact end), 4 landing (contact without impact)
``impact_t``           (K,)         impact times t_si [s]
``impact_q``           (K, n)       configuration at impact [rad]
``impact_v_pre/post``  (K, n)       q̇(t_si⁻), q̇(t_si⁺) = Φ q̇(t_si⁻) (eq. 6) [rad/s]
``impact_ke_pre/post`` (K,)         kinetic energy before / after (eq. 7) [J]
``impact_impulse``     (K,)         normal impulse ≥ 0 [N·s]
``impact_speed_pre``   (K,)         normal speed before, −ḟ⁻ ≥ 0 [m/s]
``impact_speed_post``  (K,)         normal speed after, ḟ⁺ ≥ 0 [m/s]
``cycle_times``        (K,)         T_i = t_si − t_s(i−1), t_s0 = 0 [s]
``impact_count``       ()           K
``contact_start/end``  (C,)         sustained-contact intervals [s]; an interval still open at
                                    the end of the run ends at the final time with
                                    ``contact_released`` False
``contact_robot``      (C,)         robot index of the interval (0 for a single run)
``contact_max_gap``    (C,)         max |f| at sub-step ends in the interval, before the
                                    projection back onto f = 0 [m]
``fail_time``          ()           time of a failure [s], NaN if none
``fail_cause``         ()           cause of the failure, "" if none
=====================  ===========  ==========================================================

Rows are written at every control tick (the state at the tick, the torque the
controller computed from it) and at every event (impact pre/post, release,
landing), so ``t`` is non-decreasing with repeated values at events; event rows carry
the torque held at that time and ``q_d = q_r(s)`` at their phase (the pre row at
``s = T_i``, the post row at ``s = 0``). When an impact leads into sustained contact, the
post row holds ``Φ q̇⁻`` and the contact then removes the residual normal speed (below
``contact_speed``) by the projection of :mod:`~impactpb.sim.contact`. A tick at which the
new torque would make the contact force tensile first releases the contact (a release
row), then logs the tick as free. Rows of a robot after a failure do not exist in a
single run (the log ends there).

A **batch** run (``is_batch == True``, ``B`` robots) shares ``t (N,)`` and
``kind (N,)`` (all ticks: a batch log has no event rows, since robots hit at
different times; the exact event data are in the impact and contact arrays) and
adds a leading robot axis: ``q (B, N, n)``, ``sdf (B, N)``, ``impact_t (B, K)``,
``impact_q (B, K, n)``, ``cycle_times (B, K)``, ``impact_count (B,)``,
``fail_time (B,)``, ``fail_cause (B,)`` ... where ``K`` is the largest impact count and
rows beyond ``impact_count[i]`` are NaN. Contact intervals stay flat ``(C,)`` with
``contact_robot`` naming the robot. Rows of a robot after its failure are NaN.

``save(dir)`` writes ``dir/trajectory.npz`` (these arrays plus ``meta``, a JSON
string: settings, number of steps, wall time, ...); :meth:`Trajectory.load` reads
it back exactly. All arrays are read-only.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "IMPACT_SCALARS",
    "IMPACT_VECTORS",
    "ROW_IMPACT_POST",
    "ROW_IMPACT_PRE",
    "ROW_LANDING",
    "ROW_RELEASE",
    "ROW_TICK",
    "Trajectory",
]

ROW_TICK = 0
ROW_IMPACT_PRE = 1
ROW_IMPACT_POST = 2
ROW_RELEASE = 3
ROW_LANDING = 4

FILE_NAME = "trajectory.npz"
FORMAT_VERSION = 1
#: :meth:`Trajectory.save` compresses payloads up to this size [bytes] by default.
COMPRESS_MAX_BYTES = 64e6

_ROW_VECTORS = ("q", "v", "tau", "q_d", "v_d")
_ROW_SCALARS = ("sdf", "phase", "in_contact", "force")
IMPACT_VECTORS = ("impact_q", "impact_v_pre", "impact_v_post")
IMPACT_SCALARS = (
    "impact_t",
    "impact_ke_pre",
    "impact_ke_post",
    "impact_impulse",
    "impact_speed_pre",
    "impact_speed_post",
    "cycle_times",
)
_CONTACT = ("contact_start", "contact_end", "contact_robot", "contact_released", "contact_max_gap")


def _freeze(a: NDArray[Any]) -> NDArray[Any]:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Logged result of :func:`impactpb.sim.simulate` (layout in the module docstring).

    Construct it through :func:`impactpb.sim.simulate` or :meth:`load`; the
    constructor validates the shapes and freezes the arrays in place (it does not copy).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    tau: NDArray[np.float64]
    q_d: NDArray[np.float64]
    v_d: NDArray[np.float64]
    sdf: NDArray[np.float64]
    phase: NDArray[np.float64]
    in_contact: NDArray[np.bool_]
    force: NDArray[np.float64]
    kind: NDArray[np.int8]
    impact_t: NDArray[np.float64]
    impact_q: NDArray[np.float64]
    impact_v_pre: NDArray[np.float64]
    impact_v_post: NDArray[np.float64]
    impact_ke_pre: NDArray[np.float64]
    impact_ke_post: NDArray[np.float64]
    impact_impulse: NDArray[np.float64]
    impact_speed_pre: NDArray[np.float64]
    impact_speed_post: NDArray[np.float64]
    cycle_times: NDArray[np.float64]
    impact_count: NDArray[np.int64]
    contact_start: NDArray[np.float64]
    contact_end: NDArray[np.float64]
    contact_robot: NDArray[np.int64]
    contact_released: NDArray[np.bool_]
    contact_max_gap: NDArray[np.float64]
    fail_time: NDArray[np.float64]
    fail_cause: NDArray[np.str_]
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "meta"}
        for name, value in arrays.items():
            if not isinstance(value, np.ndarray):
                raise TypeError(f"Trajectory.{name}: expected a numpy array, got {type(value)}")
        t = self.t
        if t.ndim != 1:
            raise ValueError(f"Trajectory.t: expected shape (N,), got {t.shape}")
        n_rows = t.shape[0]
        batch = self.q.ndim == 3
        lead: tuple[int, ...] = (self.q.shape[0],) if batch else ()
        if self.q.ndim not in (2, 3):
            raise ValueError(f"Trajectory.q: expected (N, n) or (B, N, n), got {self.q.shape}")
        n = self.q.shape[-1]
        expect: dict[str, tuple[int, ...]] = {"kind": (n_rows,)}
        for name in _ROW_VECTORS:
            expect[name] = (*lead, n_rows, n)
        for name in _ROW_SCALARS:
            expect[name] = (*lead, n_rows)
        k = self.impact_t.shape[-1] if self.impact_t.ndim >= 1 else -1
        for name in IMPACT_SCALARS:
            expect[name] = (*lead, k)
        for name in IMPACT_VECTORS:
            expect[name] = (*lead, k, n)
        expect["impact_count"] = lead
        expect["fail_time"] = lead
        expect["fail_cause"] = lead
        c = self.contact_start.shape[0] if self.contact_start.ndim == 1 else -1
        for name in _CONTACT:
            expect[name] = (c,)
        for name, shape in expect.items():
            if arrays[name].shape != shape:
                raise ValueError(
                    f"Trajectory.{name}: expected shape {shape}, got {arrays[name].shape}"
                )
        for value in arrays.values():
            _freeze(value)
        object.__setattr__(self, "meta", dict(self.meta))

    # ----------------------------------------------------------------------------- properties

    @property
    def is_batch(self) -> bool:
        """Whether the log has a leading robot axis."""
        return self.q.ndim == 3

    @property
    def n_robots(self) -> int:
        """Number of robots (1 for a single run)."""
        return int(self.q.shape[0]) if self.is_batch else 1

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[-1])

    @property
    def n_impacts(self) -> int:
        """Total number of impacts over all robots."""
        return int(np.sum(self.impact_count))

    @property
    def failure(self) -> str | None:
        """``None`` if the run finished, else the cause (batch: every failed robot)."""
        if not self.is_batch:
            cause = str(self.fail_cause[()])
            return cause if cause else None
        parts = [
            f"robot {i} at t = {float(self.fail_time[i]):.6f} s: {str(self.fail_cause[i])}"
            for i in range(self.n_robots)
            if str(self.fail_cause[i])
        ]
        return "; ".join(parts) if parts else None

    # ----------------------------------------------------------------------------- slicing

    def robot(self, i: int) -> Trajectory:
        """The single-robot trajectory of robot ``i``.

        Args:
            i: Robot index, ``0 <= i < n_robots`` (negative indices count from the end).

        Returns:
            A single-run :class:`Trajectory` (``self`` for a single run and ``i == 0``).

        Raises:
            IndexError: If ``i`` is out of range.
        """
        if not -self.n_robots <= i < self.n_robots:
            raise IndexError(f"Trajectory.robot: index {i} out of range for {self.n_robots}")
        i = i % self.n_robots
        if not self.is_batch:
            return self
        k = int(self.impact_count[i])
        sel = self.contact_robot == i
        rows: dict[str, Any] = {"t": self.t.copy(), "kind": self.kind.copy()}
        for name in (*_ROW_VECTORS, *_ROW_SCALARS):
            rows[name] = getattr(self, name)[i].copy()
        for name in (*IMPACT_VECTORS, *IMPACT_SCALARS):
            rows[name] = getattr(self, name)[i, :k].copy()
        rows["impact_count"] = np.array(k, dtype=np.int64)
        for name in _CONTACT:
            rows[name] = getattr(self, name)[sel].copy()
        rows["contact_robot"] = np.zeros(int(sel.sum()), dtype=np.int64)
        rows["fail_time"] = np.array(self.fail_time[i])
        rows["fail_cause"] = np.array(str(self.fail_cause[i]))
        meta = dict(self.meta)
        meta["robot_index"] = i
        meta["batch_size"] = 1
        return Trajectory(**rows, meta=meta)

    # ----------------------------------------------------------------------------- files

    def arrays(self) -> dict[str, NDArray[Any]]:
        """All arrays by name (the npz content without ``meta``)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "meta"}

    def save(self, directory: str | Path, compress: bool | None = None) -> Path:
        """Write ``directory/trajectory.npz`` (created with its parents if needed).

        Args:
            directory: Output directory.
            compress: zlib-compress the arrays (``np.savez_compressed``). None: when they
                total at most :data:`COMPRESS_MAX_BYTES`. Logged floats compress poorly
                (a 256-robot, 20 s batch: 539 MB stored, 455 MB compressed, 11× slower
                to write), so large batches are stored; :meth:`load` reads both.

        Returns:
            The path of the written file.
        """
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        path = out / FILE_NAME
        meta = dict(self.meta)
        meta["format_version"] = FORMAT_VERSION
        payload = dict(self.arrays())
        payload["meta"] = np.array(json.dumps(meta, default=_json_default, allow_nan=True))
        if compress is None:
            compress = sum(int(np.asarray(a).nbytes) for a in payload.values()) <= (
                COMPRESS_MAX_BYTES
            )
        writer = np.savez_compressed if compress else np.savez
        with open(path, "wb") as fh:
            writer(fh, **payload)  # type: ignore[arg-type]
        return path

    @classmethod
    def load(cls, directory: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save`.

        Args:
            directory: The directory holding ``trajectory.npz`` (or the file itself).

        Returns:
            The trajectory, identical to the saved one.

        Raises:
            FileNotFoundError: If the file does not exist.
            ValueError: If the file is not a trajectory of this format.
        """
        path = Path(directory)
        if path.is_dir():
            path = path / FILE_NAME
        with np.load(path, allow_pickle=False) as npz:
            names = [f.name for f in fields(cls) if f.name != "meta"]
            missing = [n for n in (*names, "meta") if n not in npz.files]
            if missing:
                raise ValueError(f"{path}: not an impactpb trajectory (missing {missing})")
            data = {name: np.array(npz[name]) for name in names}
            meta = json.loads(str(npz["meta"][()]))
        if meta.pop("format_version", None) != FORMAT_VERSION:
            raise ValueError(f"{path}: unsupported trajectory format")
        return cls(**data, meta=meta)

    def __repr__(self) -> str:
        who = f"{self.n_robots} robots" if self.is_batch else "1 robot"
        end = float(self.t[-1]) if self.t.size else math.nan
        return (
            f"Trajectory({who}, n={self.n}, rows={self.t.shape[0]}, t_end={end:.6g} s, "
            f"impacts={self.n_impacts}, failure={self.failure!r})"
        )


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"meta value of type {type(obj).__name__} is not JSON serialisable")
