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
except ImportError as err:  # pragma: no cover - depends on the installation
    raise ImportError(
        f"impactpb.sim._kernel, impactpb's compiled step (impactpb/sim/_kernel.cpp), cannot "
        f"be imported ({err}). It is built by the package build: run `pip install .` (or "
        f"`pip install -e .`, `make install`) in the impactpb source tree; the build needs a "
        f"C++17 compiler with OpenMP, CMake and the pin==4.1.0 wheel."
    ) from err

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.robot import Robot

__all__ = ["RobotKernel"]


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

        With damping, one ETDRK4 step (Cox–Matthews): ``M(q0)⁻¹ D`` frozen at the start state
        and its linear flow integrated exactly, so the step is stable for any ``h·d/M`` and
        exact for constant forcing (right quasi-static drift of stiffly damped joints), and
        fourth order for mild damping; one CRBA, Cholesky and n × n eigen-decomposition plus
        four ABA calls. Without damping, classical RK4 (four ABA calls).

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
