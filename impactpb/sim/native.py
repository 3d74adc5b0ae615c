"""The native RK4 back end of the B = 1 hot path: build, load, step.

``impactpb/sim/_native.cpp`` integrates one RK4 step of eq. (3) with Pinocchio's C++
ABA in a single Python call; :class:`NativeRK4` is a drop-in for
:class:`impactpb.sim.integrate.SingleRK4` with bitwise identical results (same element
operation order, compiled without FMA contraction; a test checks it).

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
from types import ModuleType, SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.robot import Robot
    from impactpb.sim.integrate import StateBuffer
    from impactpb.surfaces import Surface

__all__ = ["NativeRK4", "available", "backend", "build", "load"]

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
        module = load()
        if module is None:
            raise RuntimeError(f"the native RK4 back end is {_load_error}")
        self.n = int(robot.n)
        self._stepper = module.create(robot.model.saveToString().encode())
        module.set_damping(self._stepper, tuple(float(d) for d in robot.damping))
        self._step = module.step
        self._gap = module.gap
        self._tau = np.zeros(self.n)
        self._tau_address = int(self._tau.ctypes.data)
        #: tip position (3,) [m] and velocity (3,) [m/s] of the latest gap evaluation
        self._tip = np.zeros(6)
        self._tip_address = int(self._tip.ctypes.data)
        self.surface = surface
        self.plane: tuple[float, float, float, float] | None = None
        if surface is not None:
            from impactpb.sim.kinematics import plane_coefficients

            self.plane = plane_coefficients(surface)
            module.set_tip(self._stepper, int(robot.tip_frame_id), self.plane)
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

    _address = address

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

    def _surface_gap(self) -> tuple[float, float]:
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
            return self._surface_gap()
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
            return self._surface_gap()
        return f, fd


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
