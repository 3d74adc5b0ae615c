"""The compiled free-flight step of eq. (3): :class:`RobotKernel` over ``impactpb.sim._kernel``.

One :meth:`RobotKernel.step` advances every row of a ``(B, n)`` batch by ``h`` with the
torque held. With damping D ≠ 0 it is the exponential Runge–Kutta scheme ETDRK4 of Cox &
Matthews (2002) on y = (q, q̇), ``y' = A y + N(y)``: the linear part
``A = [[0, I], [0, −M(q0)⁻¹ D]]`` is frozen at the step's start state and integrated exactly
(its matrix exponential and φ-functions, mode by mode of ``M(q0)⁻¹ D``), the rest
``N(y) = (0, ABA(q, q̇, τ − D q̇) + M(q0)⁻¹ D q̇)`` by the four ABA stages of the scheme.
Why: the step is stable for any ``h·d/M`` (xArm7's URDF damping gives h·d/M ≈ 14 at 1 kHz,
where explicit RK4 diverges) since the stiff linear part is exact; it is exact for constant
forcing, so the quasi-static drift ``q̇ ≈ a/λ`` of a heavily damped joint (forcing
acceleration a, decay rate λ of its mode of ``M⁻¹D``) is right (a Strang splitting of the
damping gets it wrong by ``z / (2 sinh(z/2))``, z = hλ); and it is fourth order for mild
damping. Without damping the step is plain classical RK4 of
``q̈ = ABA(q, q̇, τ)``. The C++ runs with the GIL released, the rows optionally shared by
OpenMP threads (the results do not depend on the thread count).

:meth:`RobotKernel.run_ticks` runs whole control ticks of every robot in C++ (the shipped
PD and repetitive controllers, the cubic reference, a plane or a sphere): the simulation
loop's native ticks (see :mod:`impactpb.sim.loop`).

Every array is a C-contiguous float64 numpy array; the extension checks the shapes
(``ValueError`` naming the argument) and never copies: outputs are written in place.
The extension is built with the package (``pip install .`` or ``make install``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

import numpy as np
import pinocchio  # noqa: F401  (loads libpinocchio before the extension needs it)

try:
    import impactpb.sim._kernel as _kernel
    from impactpb.sim._kernel import TickLog, TickPlan
except ImportError as err:  # pragma: no cover - depends on the installation
    raise ImportError(
        f"impactpb.sim._kernel, impactpb's compiled step (impactpb/sim/_kernel.cpp), cannot "
        f"be imported ({err}). It is built by the package build: run `pip install .` (or "
        f"`pip install -e .`, `make install`) in the impactpb source tree; the build needs a "
        f"C++17 compiler with OpenMP, CMake and the pin==4.1.0 wheel."
    ) from err

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.robot import Robot

__all__ = ["BACKEND", "RobotKernel", "TickLog", "TickPlan"]

#: ``Trajectory.meta["backend"]``: what integrates the free flight.
BACKEND = "impactpb.sim._kernel (RK4; ETDRK4 with joint damping)"

# TickPlan (the extension's): constants of a run of native ticks (RobotKernel.run_ticks),
# TickPlan(n, dt, duration, ticks, log_every, dip_margin, dip_safety, max_speed, phase_min,
# kv, kp, coefficients, ref_duration, surface, a, b) (surface "plane": a = normal, b = point;
# "sphere": a = centre, b = [radius]), plus set_torque_limit(limit) for a controller's
# torque_limit and set_memory(alpha, beta, dt, horizon, *CycleMemory.buffers) for the
# repetitive controller. TickLog: the recorder's row buffers,
# TickLog(n, *Recorder.tick_buffers()).


def _diagnose(err: TypeError, **arrays: object) -> NoReturn:
    """Re-raise ``err`` (the extension rejected an argument) naming the offending array.

    Raises:
        TypeError: Always: the first argument that is not a C-contiguous float64 array
            (writable for an output), or ``err`` itself.
    """
    for name, a in arrays.items():
        output = name in ("q1", "v1", "tip", "out")
        if not isinstance(a, np.ndarray):
            problem = f"got {type(a).__name__}"
        elif a.dtype != np.float64:
            problem = f"got dtype {a.dtype}"
        elif not a.flags.c_contiguous:
            problem = "got a non-C-contiguous array"
        elif output and not a.flags.writeable:
            problem = "got a read-only array"
        else:
            continue
        kind = "writable C-contiguous float64 array" if output else "C-contiguous float64 array"
        raise TypeError(f"{name}: expected a {kind}, {problem}") from err
    raise err


class RobotKernel:
    """The compiled step and tip kinematics of one robot.

    Args:
        robot: The robot: its Pinocchio model (serialised into the extension once), tip
            frame and joint damping D (n,) [N·m·s/rad].

    Raises:
        ValueError: The model has nq != nv, or the damping is not finite and >= 0.
    """

    __slots__ = ("_kernel",)

    def __init__(self, robot: Robot) -> None:
        damping = np.ascontiguousarray(robot.damping, dtype=np.float64)
        self._kernel = _kernel.Kernel(
            robot.model.saveToString().encode(), int(robot.tip_frame_id), damping
        )

    @property
    def n(self) -> int:
        """Number of joints n."""
        return int(self._kernel.n)

    def step(
        self,
        q0: np.ndarray,
        v0: np.ndarray,
        tau: np.ndarray,
        h: float,
        q1: np.ndarray,
        v1: np.ndarray,
        tip: np.ndarray,
        threads: int = 1,
    ) -> float:
        """One step of length ``h`` of every row, with the torque held (eq. (3)).

        ETDRK4 with damping (one CRBA, Cholesky and n × n eigen-decomposition plus four ABA
        calls), else classical RK4 (four ABA calls); see the module docstring.

        Args:
            q0: Start positions (B, n) [rad].
            v0: Start velocities (B, n) [rad/s].
            tau: Joint torques held over the step (B, n) [N·m].
            h: Step length [s].
            q1: Output: end positions (B, n) [rad]; must not share memory with an input.
            v1: Output: end velocities (B, n) [rad/s]; must not share memory with an input.
            tip: Output: the tip ``[x, ẋ]`` (B, 6) [m, m/s] at the end states (world
                position and LOCAL_WORLD_ALIGNED linear velocity of the tip frame).
            threads: OpenMP threads sharing the rows (>= 1; same results for any count).

        Returns:
            max over b, i of ``|v1[b, i]|`` [rad/s]; NaN if any entry of ``v1`` is NaN.

        Raises:
            TypeError: An array is not C-contiguous float64 (or an output is read-only).
            ValueError: A shape does not match, an output aliases an input, ``h`` is not
                finite or ``threads < 1``.
        """
        try:
            return float(self._kernel.step(q0, v0, tau, h, q1, v1, tip, threads))
        except TypeError as err:
            _diagnose(err, q0=q0, v0=v0, tau=tau, q1=q1, v1=v1, tip=tip)

    def tip(self, q: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
        """Tip position and velocity ``out = [x, ẋ]`` of each row, as in :meth:`step`.

        Args:
            q: Positions (B, n) [rad].
            v: Velocities (B, n) [rad/s].
            out: Output (B, 6): world position [m] and LOCAL_WORLD_ALIGNED linear
                velocity [m/s] of the tip frame.

        Raises:
            TypeError: An array is not C-contiguous float64 (or ``out`` is read-only).
            ValueError: A shape does not match or ``out`` aliases an input.
        """
        try:
            self._kernel.tip(q, v, out)
        except TypeError as err:
            _diagnose(err, q=q, v=v, out=out)

    def run_ticks(
        self,
        plan: TickPlan,
        log: TickLog,
        k0: int,
        k_end: int,
        state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        tip: np.ndarray,
        tau: np.ndarray,
        t_last: np.ndarray,
        gaps: tuple[np.ndarray, ...],
        need: np.ndarray,
        armed: np.ndarray,
        row0: int,
        threads: int = 1,
    ) -> tuple[int, int, float, bool, bool]:
        """Control ticks ``k0 <= k < k_end`` of every robot, each as the Python tick runs it.

        Per tick (:mod:`~impactpb.sim.native_ticks` says for which runs) and robot: the
        phase ``s = k·dt − t_last``, ``q_d, q̇_d``, the torque (and the repetitive
        controller's record writes into its :class:`~impactpb.control.cycle_memory.
        CycleMemory`), the tick row at ``row0, row0 + 1, …`` when ``k % log_every == 0``,
        the step, the tip gap, the Hermite test of :mod:`~impactpb.sim.hermite` and the
        divergence test. A tick at which some robot needs the event path (its Hermite bound
        within the step's dip margin, or it is not armed) is left *half done*: its control,
        row and step are written (``q1, v1``, ``f1, ḟ1, third1``, the margins and ``need``)
        and the state is not advanced; Python's event path finishes it. The ticks stop
        *before* a tick whose phase the reference rejects (Python runs it), and *after* a
        tick that diverged.

        Args:
            plan: The run's constants (:data:`TickPlan`).
            log: The recorder's row buffers (:data:`TickLog`), rows reserved.
            k0: First tick (>= 0).
            k_end: End tick (exclusive, <= ``plan.ticks``).
            state: ``(q, v, q1, v1)`` (B, n): the state, updated in place to the state at
                the returned tick; the end state of its step.
            tip: Scratch (B, 6).
            tau: (B, n): receives the torque of the latest tick.
            t_last: Time of each robot's latest impact (B,) [s].
            gaps: ``(f, ḟ, third, f1, ḟ1, third1, margin)`` (B,): at the state [m, m/s] and
                the :func:`~impactpb.sim.hermite.hermite_third` of the step that ended there
                [m/s³] (NaN: none usable), updated in place; the same at the end of the
                latest step and its dip margin [m] (outputs).
            need: Output (B,) bool: the robots whose latest step needs the event path.
            armed: (B,) bool: which robots may have an impact (the others always need it).
            row0: Recorder row of the first logged tick.
            threads: OpenMP threads sharing the robots of a tick.

        Returns:
            ``(k, rows, vmax, partial, diverged)``: the tick to run next (if ``partial``, the
            half-done one), the rows written, max |q̇| at the end of the latest step (NaN if
            none), and whether the latest committed tick diverged.
        """
        q, v, q1, v1 = state
        k, rows, vmax, partial, diverged = self._kernel.run_ticks(
            plan, log, k0, k_end, q, v, q1, v1, tip, tau, t_last, *gaps, need, armed, row0,
            threads,
        )
        return int(k), int(rows), float(vmax), bool(partial), bool(diverged)
