"""How accurate a run's integration was: step doubling on sampled steps, the energy balance.

About every ``SAMPLE_EVERY``-th step of a run (at the next control tick the Python loop
runs; one robot per sample, in turn over the batch) the step from the run's state under the
held torque is probed: integrated once whole and once as two half steps. For a method of
order p (RK4 and ETDRK4: p = 4) the full step's local error is estimated by Richardson's rule

    e ≈ (y_h − y_{h/2,h/2}) · 2ᵖ / (2ᵖ − 1),

and the run's integration error by the accumulated local errors, ``mean(e) × steps``
(``error_q`` [rad]). Where the plant has no joint damping, the same sampled steps also give
the energy balance of the step: with the torque τ held over the step, the work done is
exactly ``τᵀ (q₁ − q₀)``, so the residual ``E(q₁, q̇₁) − E(q₀, q̇₀) − τᵀ (q₁ − q₀)`` (E
kinetic plus potential) is integration error alone; accumulated over the run and divided by
the run's energy scale it is ``energy_error`` [-].

A run whose ``error_q`` exceeds ``ERROR_Q_TOL`` or whose ``energy_error`` exceeds
``ENERGY_TOL`` is *inaccurate*: the CLI warns, and ``sim.accuracy: strict`` makes it a
failure. The cure is a smaller step: raise ``sim.substeps`` or ``sim.control_rate``.
Sampled steps only see free flight; the located event times and the contact phases are
checked by their own tolerances (``sim.event_tol``, the projection's drift).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from impactpb.sim.kernel import RobotKernel

if TYPE_CHECKING:  # pragma: no cover
    from impactpb.robot import Robot

__all__ = ["ENERGY_TOL", "ERROR_Q_TOL", "SAMPLE_EVERY", "AccuracyMonitor", "inaccuracy"]

FloatArray = NDArray[np.float64]

#: Steps between two sampled steps (at least).
SAMPLE_EVERY = 16
#: Largest accepted accumulated integration error of the joint positions [rad].
ERROR_Q_TOL = 1e-4
#: Largest accepted accumulated energy residual, relative to the run's energy scale [-].
ENERGY_TOL = 1e-3
#: Richardson factor 2ᵖ / (2ᵖ − 1) of a 4th-order step.
_RICHARDSON = 16.0 / 15.0


@dataclass
class _Sums:
    """Running sums over the sampled steps."""

    samples: int = 0
    error_q: float = 0.0  # Σ |e_q|∞ [rad]
    error_v: float = 0.0  # Σ |e_v|∞ [rad/s]
    max_error_q: float = 0.0  # max |e_q|∞ [rad]
    energy: float = 0.0  # Σ |energy residual| [J]
    energy_scale: float = 0.0  # max |E| seen [J]


class AccuracyMonitor:
    """Step doubling (and the energy balance) on a sample of a run's steps.

    Args:
        robot: The plant's robot (for the energy balance: mass matrix, potential energy).
        kernel: Its kernel (the same step as the run).
        batch_size: Number of robots B.
    """

    def __init__(self, robot: Robot, kernel: RobotKernel, batch_size: int) -> None:
        n = int(robot.n)
        self._robot = robot
        self._kernel = kernel
        self._batch = batch_size
        self._energy = not bool(np.any(np.asarray(robot.damping) != 0.0))
        self._sums = _Sums()
        self._next_robot = 0
        self._mid = (np.empty((1, n)), np.empty((1, n)))
        self._end = (np.empty((1, n)), np.empty((1, n)))
        self._whole = (np.empty((1, n)), np.empty((1, n)))
        self._tip = np.empty((1, 6))

    def probe(self, q: FloatArray, v: FloatArray, tau: FloatArray, h: float) -> None:
        """Step the next robot (in turn) from the run's state, once whole, once as two halves.

        The probe steps are not part of the run; they estimate the local error of the step
        the run takes from this state (free flight: a probe that crosses the surface only
        integrates the smooth dynamics through it).

        Args:
            q: Positions (B, n) [rad].
            v: Velocities (B, n) [rad/s].
            tau: Held torque (B, n) [N·m].
            h: Step length [s].
        """
        i = self._next_robot
        self._next_robot = (i + 1) % self._batch
        start = (q[i : i + 1], v[i : i + 1], tau[i : i + 1])
        (qm, vm), (q2, v2), (q1, v1) = self._mid, self._end, self._whole
        self._kernel.step(*start, h, q1, v1, self._tip)
        self._kernel.step(*start, 0.5 * h, qm, vm, self._tip)
        self._kernel.step(qm, vm, start[2], 0.5 * h, q2, v2, self._tip)
        e_q = _RICHARDSON * float(np.max(np.abs(q1 - q2)))
        e_v = _RICHARDSON * float(np.max(np.abs(v1 - v2)))
        if not (np.isfinite(e_q) and np.isfinite(e_v)):
            return  # a failed robot (NaN state)
        s = self._sums
        s.samples += 1
        s.error_q += e_q
        s.error_v += e_v
        s.max_error_q = max(s.max_error_q, e_q)
        if self._energy:
            e0 = self._energy_of(q[i], v[i])
            e1 = self._energy_of(q1[0], v1[0])
            work = float(np.dot(tau[i], q1[0] - q[i]))
            s.energy += abs(e1 - e0 - work)
            s.energy_scale = max(s.energy_scale, abs(e0), abs(e1))

    def _energy_of(self, q: FloatArray, v: FloatArray) -> float:
        """Kinetic plus potential energy at ``(q, q̇)`` [J]."""
        mass = np.asarray(self._robot.mass_matrix(q))
        return 0.5 * float(v @ mass @ v) + float(self._robot.potential_energy(q))

    def report(self, steps: int) -> dict[str, Any]:
        """The run's accuracy figures after ``steps`` steps (``Trajectory.meta["accuracy"]``).

        Returns:
            ``sampled_steps``; ``step_error_q`` (largest local error [rad]); ``error_q``
            (accumulated estimate [rad]) and ``error_v`` [rad/s]; ``energy_error``
            (accumulated residual over the energy scale [-], None with damping or without
            samples); the tolerances; and ``ok``.
        """
        s = self._sums
        if s.samples == 0:
            return {"sampled_steps": 0, "ok": True, "error_q_tol": ERROR_Q_TOL,
                    "energy_tol": ENERGY_TOL, "step_error_q": None, "error_q": None,
                    "error_v": None, "energy_error": None}
        scale = steps / s.samples
        error_q = s.error_q * scale
        energy_error = None
        if self._energy and s.energy_scale > 0.0:
            energy_error = s.energy * scale / s.energy_scale
        ok = error_q <= ERROR_Q_TOL and (energy_error is None or energy_error <= ENERGY_TOL)
        return {
            "sampled_steps": s.samples,
            "step_error_q": s.max_error_q,
            "error_q": error_q,
            "error_v": s.error_v * scale,
            "energy_error": energy_error,
            "error_q_tol": ERROR_Q_TOL,
            "energy_tol": ENERGY_TOL,
            "ok": bool(ok),
        }


def inaccuracy(report: dict[str, Any]) -> str:
    """The one-line explanation of an inaccurate run's :meth:`AccuracyMonitor.report`."""
    parts = []
    if report["error_q"] is not None and report["error_q"] > report["error_q_tol"]:
        parts.append(f"estimated integration error {report['error_q']:.3g} rad > "
                     f"{report['error_q_tol']:g} rad")
    if report["energy_error"] is not None and report["energy_error"] > report["energy_tol"]:
        parts.append(f"energy residual {report['energy_error']:.3g} of the energy scale > "
                     f"{report['energy_tol']:g}")
    return ("inaccurate integration: " + "; ".join(parts)
            + ": raise sim.substeps or sim.control_rate")
