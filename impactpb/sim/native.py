"""The native RK4 back end of the hot paths: build, load, step.

``impactpb/sim/_native.cpp`` integrates one RK4 step of eq. (3) with Pinocchio's C++
ABA in a single Python call; :class:`NativeRK4` is a drop-in for
:class:`impactpb.sim.integrate.SingleRK4` with bitwise identical results (same element
operation order, compiled without FMA contraction; a test checks it).
:class:`NativeBatchStep` does the same for every robot of a batch in one call (OpenMP
threads over the robots), with the tip gap and the Hermite dip test of each end state,
bitwise the single-robot step of each row.

The extension is compiled against the installed ``pin`` wheel's headers and library (and
``cmeel-eigen``'s headers) by ``python -m impactpb.sim.native`` (``make install`` runs
its ``main``).
When it is not built, the simulator uses the numpy :class:`SingleRK4` (same numbers,
slower) and :func:`backend` says so.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata as metadata
import shlex
import subprocess
import sys
import sysconfig
import time
from pathlib import Path
from time import perf_counter
from types import ModuleType, SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from impactpb.sim.events import HERMITE_H1_MAX, hermite_lower_bound_batch
from impactpb.sim.kinematics import plane_coefficients

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.impact import ImpactLaw, ImpactResult
    from impactpb.robot import Robot
    from impactpb.sim.integrate import StateBuffer
    from impactpb.surfaces import Surface

__all__ = ["NativeBatchStep", "NativeImpact", "NativeRK4", "available", "backend", "build", "load"]

_SOURCE = Path(__file__).with_name("_native.cpp")
_TARGET = Path(__file__).with_name("_native" + str(sysconfig.get_config_var("EXT_SUFFIX")))
# the defines Pinocchio's CMake target exports (pinocchioTargets.cmake)
_DEFINES = [
    "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
]
_module: ModuleType | None = None
_load_error: str | None = None


def _cmeel_prefix() -> Path:
    """The ``cmeel.prefix`` folder of the installed ``pin`` wheel."""
    return Path(str(metadata.distribution("pin").locate_file("cmeel.prefix")))


def compile_command(output: Path = _TARGET) -> list[str]:
    """The compiler command line that builds the extension.

    Args:
        output: Path of the shared object to write.

    Returns:
        The argv of the ``c++`` call.
    """
    prefix = _cmeel_prefix()
    include = prefix / "include"
    return [
        "c++",
        "-O2",
        "-shared",
        "-fPIC",
        "-std=c++17",
        "-ffp-contract=off",  # no FMA: bitwise the numpy operation order
        "-DNDEBUG",
        "-fopenmp",
        *_DEFINES,
        f"-I{sysconfig.get_paths()['include']}",
        f"-I{include}",
        f"-I{include / 'eigen3'}",
        str(_SOURCE),
        "-o",
        str(output),
        f"-L{prefix / 'lib'}",
        "-lpinocchio_default",
        "-lboost_serialization",
        f"-Wl,-rpath,{prefix / 'lib'}",
    ]


def build(force: bool = False, quiet: bool = False) -> Path:
    """Compile the extension next to this module (takes one to three minutes).

    Args:
        force: Rebuild even when the shared object is newer than the source.
        quiet: Print nothing.

    Returns:
        The path of the shared object.

    Raises:
        RuntimeError: The compiler failed (its output is in the message).
    """
    global _module, _load_error
    if not force and _TARGET.exists() and _TARGET.stat().st_mtime >= _SOURCE.stat().st_mtime:
        return _TARGET
    cmd = compile_command(_TARGET.with_suffix(".tmp"))
    if not quiet:
        print(f"building the native RK4 step: {shlex.join(cmd[:2])} ... ({_TARGET.name})")
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"native build failed:\n{proc.stderr[-4000:]}")
    _TARGET.with_suffix(".tmp").replace(_TARGET)
    if not quiet:
        print(f"built {_TARGET} in {time.perf_counter() - start:.0f} s")
    _module, _load_error = None, None
    return _TARGET


def load() -> ModuleType | None:
    """Import the compiled extension, or None when it is not built (or out of date)."""
    global _module, _load_error
    if _module is not None:
        return _module
    if not _TARGET.exists() or _TARGET.stat().st_mtime < _SOURCE.stat().st_mtime:
        _load_error = "not built (run `python -m impactpb.sim.native` or `make install`)"
        return None
    try:
        _module = importlib.import_module("impactpb.sim._native")
    except ImportError as err:  # pragma: no cover - a broken build
        _load_error = f"cannot import: {err}"
        return None
    return _module


def available() -> bool:
    """Whether the native back end can be used."""
    return load() is not None


def backend() -> str:
    """``native`` or ``numpy (<reason>)``: which B = 1 back end the simulator uses."""
    return "native" if available() else f"numpy ({_load_error})"


Plane4 = tuple[float, float, float, float]


def _new_stepper(
    robot: Robot, surface: Surface | None
) -> tuple[ModuleType, object, Plane4 | None]:
    """A stepper of ``robot`` with its damping, and its tip frame when ``surface`` is given.

    A :class:`~impactpb.surfaces.Plane` is also handed over as its coefficients.

    Returns:
        ``(extension module, stepper, plane coefficients or None)``.

    Raises:
        RuntimeError: The extension is not built.
    """
    module = load()
    if module is None:
        raise RuntimeError(f"the native RK4 back end is {_load_error}")
    stepper = module.create(robot.model.saveToString().encode())
    module.set_damping(stepper, tuple(float(d) for d in robot.damping))
    plane = None
    if surface is not None:
        plane = plane_coefficients(surface)
        module.set_tip(stepper, int(robot.tip_frame_id), plane)
    return module, stepper, plane


class NativeRK4:
    """One robot's free RK4 step in C++ (drop-in for ``SingleRK4``), and its tip gap.

    :meth:`step` is bitwise :meth:`SingleRK4.step <impactpb.sim.integrate.SingleRK4.step>`.
    With a ``surface``, :meth:`gap` and :meth:`step_gap` also return the tip's signed
    distance and rate ``(f, ḟ)`` with the calls and the operation order of
    :class:`~impactpb.sim.kinematics.TipGap` (bitwise the same numbers, tested): a
    :class:`~impactpb.surfaces.Plane` is evaluated in C++, another surface in Python from
    the tip position and velocity the extension computed.

    The simulator's hot path calls the extension function itself (:attr:`raw`) with the
    buffer addresses of :meth:`address` (``ndarray.ctypes`` costs ~1 µs a call).

    Args:
        robot: The robot (its model is serialised into the extension once).
        surface: The surface of :meth:`gap` / :meth:`step_gap` (None: step only).

    Raises:
        RuntimeError: The extension is not built.
    """

    __slots__ = (
        "n", "surface", "plane", "raw", "_stepper", "_step", "_gap", "_tau", "_tau_address",
        "_tip", "_tip_address", "_addresses",
    )

    def __init__(self, robot: Robot, surface: Surface | None = None) -> None:
        module, self._stepper, self.plane = _new_stepper(robot, surface)
        self.n = int(robot.n)
        self._step = module.step
        self._gap = module.gap
        self._tau = np.zeros(self.n)
        self._tau_address = int(self._tau.ctypes.data)
        #: tip position (3,) [m] and velocity (3,) [m/s] of the latest gap evaluation
        self._tip = np.zeros(6)
        self._tip_address = int(self._tip.ctypes.data)
        self.surface = surface
        self.raw = SimpleNamespace(
            stepper=self._stepper, step=module.step, step_gap=module.step_gap, gap=module.gap,
            tip=self._tip, tip_address=self._tip_address,
        )
        # buffer id -> (buffer, address of z, address of its scratch part); the buffer is
        # held, so its id cannot be reused while cached
        self._addresses: dict[int, tuple[StateBuffer, int, int]] = {}

    def address(self, buf: StateBuffer) -> tuple[StateBuffer, int, int]:
        """``(buf, address of buf.z, address of buf.a)`` (cached per buffer)."""
        entry = self._addresses.get(id(buf))
        if entry is None:
            if len(self._addresses) >= 64:  # the simulator keeps a handful; stay bounded
                self._addresses.clear()
            entry = (buf, int(buf.z.ctypes.data), int(buf.a.ctypes.data))
            self._addresses[id(buf)] = entry
        return entry

    def step(self, b0: StateBuffer, tau: np.ndarray, h: float, b1: StateBuffer) -> None:
        """One step of length ``h`` [s] from ``b0`` into ``b1`` under the held ``tau`` [N·m].

        Args:
            b0: Start state; its scratch part receives the first-stage acceleration.
            tau: Torque (n,) [N·m] (copied into a contiguous buffer).
            h: Step length [s].
            b1: Output buffer, must not be ``b0``.
        """
        np.copyto(self._tau, tau)
        _, z0, a0 = self.address(b0)
        z1 = self.address(b1)[1]
        self._step(self._stepper, z0, self._tau_address, h, z1, a0)

    @property
    def tau_buffer(self) -> np.ndarray:
        """The contiguous (n,) torque buffer [N·m] the extension calls read."""
        return self._tau

    @property
    def tau_address(self) -> int:
        """Address of :attr:`tau_buffer`."""
        return self._tau_address

    def surface_gap(self) -> tuple[float, float]:
        """``(f, ḟ)`` of the surface at the tip of the latest gap/step_gap call."""
        tip = self._tip
        surface = self.surface
        assert surface is not None
        f, nrm = surface.distance_and_normal(tip[:3])
        return float(f), float(np.dot(np.asarray(nrm, dtype=np.float64), tip[3:]))

    def gap(self, buf: StateBuffer) -> tuple[float, float]:
        """``(f [m], ḟ [m/s])`` at the state of ``buf`` (bitwise ``TipGap``).

        Raises:
            RuntimeError: No surface was given.
        """
        if self.surface is None:
            raise RuntimeError("NativeRK4.gap needs the surface given at construction")
        res = self._gap(self._stepper, self.address(buf)[1], self._tip_address)
        if res is None:
            return self.surface_gap()
        f, fd = res
        return f, fd

    def step_gap(
        self, b0: StateBuffer, tau: np.ndarray, h: float, b1: StateBuffer
    ) -> tuple[float, float]:
        """:meth:`step`, then :meth:`gap` at the end state ``b1``.

        Returns:
            ``(f [m], ḟ [m/s])`` at ``b1``.
        """
        if self.surface is None:
            raise RuntimeError("NativeRK4.step_gap needs the surface given at construction")
        np.copyto(self._tau, tau)
        _, z0, a0 = self.address(b0)
        z1 = self.address(b1)[1]
        f, fd, _ = self.raw.step_gap(self._stepper, z0, self._tau_address, h, z1, a0,
                                     self._tip_address)
        if self.plane is None:
            return self.surface_gap()
        return f, fd


class NativeBatchStep:
    """The free RK4 step of a batch, its tip gaps and dip tests, in one C++ call.

    Every robot ``b`` gets the arithmetic of :meth:`NativeRK4.step_gap` on row ``b`` of
    the ``(B, n)`` buffers (bitwise, whatever the thread count), then, with a
    :class:`~impactpb.surfaces.Plane`, the test of
    :func:`impactpb.sim.events.hermite_lower_bound_batch` ``<= margin`` against the start
    distances. Other surfaces are evaluated in Python from the tips the call wrote, with the
    same numbers as :class:`~impactpb.sim.kinematics.TipGap`.

    Threads: ``threads`` OpenMP threads share the robots in chunks of 16 (dynamic
    schedule, GIL released). With ``threads=None`` the count is
    :func:`impactpb.robot.default_threads` and, when above 1, a
    :class:`~impactpb.sim.integrate.ThreadTuner` switches between 1 thread and that count
    at run time (a shared machine can make every multi-threaded call wait for a
    descheduled thread).

    Args:
        robot: The robot.
        surface: The surface.
        batch_size: Number of robots B.
        threads: Threads (None: adaptive, see above).
        margin: Dip margin [m] of the event test (``SimSettings.dip_margin``).

    Raises:
        RuntimeError: The extension is not built.
    """

    def __init__(
        self,
        robot: Robot,
        surface: Surface,
        batch_size: int,
        threads: int | None,
        margin: float,
    ) -> None:
        from impactpb.robot import resolve_threads
        from impactpb.sim.integrate import ThreadTuner

        module, self._stepper, self.plane = _new_stepper(robot, surface)
        batch = int(batch_size)
        self.n = int(robot.n)
        self.batch_size = batch
        self.threads = resolve_threads(batch, threads)  # 1 in a forked child
        self.tuner = ThreadTuner(self.threads) if threads is None and self.threads > 1 else None
        self.surface = surface
        self._call = module.batch_step_gap
        self._h1 = float(HERMITE_H1_MAX)
        self.margin = float(margin)
        self.need = np.zeros(batch, dtype=bool)
        #: tips (B, 6) ``[x | ẋ]`` [m, m/s] of the latest step (other surfaces than a plane)
        self.tip = None if self.plane is not None else np.zeros((batch, 6))
        self._need_address = int(self.need.ctypes.data)
        self._tip_address = 0 if self.tip is None else int(self.tip.ctypes.data)
        self._addresses: dict[int, tuple[np.ndarray, int]] = {}

    def _address(self, a: np.ndarray) -> int:
        entry = self._addresses.get(id(a))
        if entry is None:
            if not (a.flags.c_contiguous and a.dtype == np.float64):
                raise ValueError("NativeBatchStep needs C-contiguous float64 buffers")
            if len(self._addresses) >= 64:
                self._addresses.clear()
            entry = (a, int(a.ctypes.data))  # the array is held: its id is not reused
            self._addresses[id(a)] = entry
        return entry[1]

    def step(
        self,
        q0: np.ndarray,
        v0: np.ndarray,
        tau: np.ndarray,
        h: float,
        q1: np.ndarray,
        v1: np.ndarray,
        f0: np.ndarray,
        fd0: np.ndarray,
        f1: np.ndarray,
        fd1: np.ndarray,
    ) -> tuple[int, float]:
        """One step of length ``h`` [s] of every robot, then its gap and dip test.

        Args:
            q0: Start positions (B, n) [rad], C-contiguous float64 (all buffers are).
            v0: Start velocities (B, n) [rad/s].
            tau: Torques held over the step (B, n) [N·m].
            h: Step length [s].
            q1: End positions (B, n) [rad] (output; not ``q0``).
            v1: End velocities (B, n) [rad/s] (output; not ``v0``).
            f0: Signed distances at the starts (B,) [m].
            fd0: Their rates (B,) [m/s].
            f1: Output (B,) [m]: the distances at the end states.
            fd1: Output (B,) [m/s]: their rates.

        Returns:
            ``(robots flagged in need, max |q̇| over the end states)``; :attr:`need` (B,)
            holds the Hermite test ``hermite_lower_bound_batch(...) <= margin`` (NaN
            anywhere: False; the divergence test sees the NaN in the max, which a NaN
            anywhere makes NaN).
        """
        a = self._address
        tuner = self.tuner
        threads = self.threads if tuner is None else tuner.current
        start = perf_counter()
        vmax, needed = self._call(
            self._stepper, threads, self.batch_size, a(q0), a(v0), a(tau), h, a(q1), a(v1),
            a(f0), a(fd0), a(f1), a(fd1), self._tip_address, self._h1, self.margin,
            self._need_address,
        )
        if tuner is not None:
            tuner.record(perf_counter() - start)
        if self.tip is not None:
            tip = self.tip
            dist, nrm = self.surface.distance_and_normal(tip[:, :3])
            f1[:] = dist
            np.einsum("bi,bi->b", np.asarray(nrm, dtype=np.float64), tip[:, 3:], out=fd1)
            np.less_equal(hermite_lower_bound_batch(f0, fd0, f1, fd1, h), self.margin,
                          out=self.need)
            needed = int(np.count_nonzero(self.need))
        return int(needed), float(vmax)


class NativeImpact:
    """The impact law ``q̇⁺ = Φ(q) q̇⁻`` (eq. (6)) of one state in C++ (the event path).

    The physics of :meth:`impactpb.impact.ImpactLaw.apply` (same Jn, M, impulse and
    energies, equal to round-off, tested), in one extension call instead of ~30 numpy
    calls. A plane is evaluated in C++; another surface gives its normal at the tip from
    Python. Any anomaly (tip off the surface, singular contact, M not positive definite)
    hands the state to the numpy law, which raises its typed :class:`ImpactError`.

    Args:
        law: The law (robot, surface, restitution, contact tolerance).

    Raises:
        RuntimeError: The extension is not built.
    """

    __slots__ = ("law", "n", "plane", "surface", "_stepper", "_impact", "_gap", "_out",
                 "_out_address", "_normal", "_normal_address", "_tip", "_tip_address", "_e",
                 "_tol", "_singular")

    def __init__(self, law: ImpactLaw) -> None:
        from impactpb.impact import SINGULAR_TOL

        robot = law.robot
        module, self._stepper, self.plane = _new_stepper(robot, law.surface)
        self.law = law
        self.n = int(robot.n)
        self.surface = law.surface
        self._impact = module.impact
        self._gap = module.gap
        self._out = np.zeros(self.n + 9)
        self._out_address = int(self._out.ctypes.data)
        self._normal = np.zeros(3)
        self._normal_address = int(self._normal.ctypes.data)
        self._tip = np.zeros(6)
        self._tip_address = int(self._tip.ctypes.data)
        self._e = float(law.restitution)
        self._tol = float(law.contact_tol)
        self._singular = float(SINGULAR_TOL)

    def apply(self, buf: StateBuffer) -> ImpactResult:
        """The impact at the state ``[q | q̇⁻]`` of ``buf`` (not modified).

        Returns:
            The single-state :class:`~impactpb.impact.ImpactResult`.

        Raises:
            ImpactError: From the numpy law: the tip is off the surface, the contact is
                singular or M is not positive definite.
        """
        from impactpb.impact import ImpactResult

        z = int(buf.z.ctypes.data)
        normal = 0
        if self.plane is None:
            self._gap(self._stepper, z, self._tip_address)
            f, nrm = self.surface.distance_and_normal(self._tip[:3])
            if not abs(float(f)) <= self._tol:
                return self.law.apply(buf.q, buf.v)  # raises the off-surface ImpactError
            self._normal[:] = np.asarray(nrm, dtype=np.float64).reshape(3)
            normal = self._normal_address
        status = self._impact(self._stepper, z, normal, self._e, self._tol, self._singular,
                              self._out_address)
        if status != 0:
            return self.law.apply(buf.q, buf.v)
        n = self.n
        out = self._out
        v_post = out[:n].copy()
        v_post.setflags(write=False)
        lam, ke_pre, ke_post, vn_pre, vn_post, m_eff = out[n : n + 6].tolist()
        return ImpactResult(
            v_post=v_post, impulse=lam, ke_pre=ke_pre, ke_post=ke_post,
            normal_speed_pre=vn_pre, normal_speed_post=vn_post, effective_mass=m_eff,
        )


def main(argv: list[str] | None = None) -> int:
    """Build the extension (``python -m impactpb.sim.native [--force]``)."""
    parser = argparse.ArgumentParser(description="Build impactpb's native RK4 step.")
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    parser.add_argument("--check", action="store_true", help="only report the back end")
    args = parser.parse_args(argv)
    if args.check:
        print(backend())
        return 0 if available() else 1
    try:
        build(force=args.force)
    except (RuntimeError, OSError) as err:
        print(f"warning: {err}\nthe simulator will use the numpy RK4 back end", file=sys.stderr)
        return 1
    print(backend())
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
