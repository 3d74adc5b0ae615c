"""One contact episode on the MuJoCo plant: its impact time and its velocity jump.

MuJoCo's contact lasts a few milliseconds; impactpb's trajectory records an impact as one
event with ``q̇⁻`` and ``q̇⁺``. :class:`Episode` keeps the latest sign change of the tip's
signed distance f (from > 0 to ≤ 0) between two consecutive states; when MuJoCo reports the
first contact of an episode, the impact time is that crossing, linearly interpolated, and
``q``, ``q̇⁻`` the state before it; when the episode ends, ``q̇⁺`` is the state then. The
impact's energies, normal speeds and effective mass are evaluated as eq. (6)-(7) define them
(the normal speed ``Jn q̇``, the effective mass ``(Jn M⁻¹ Jnᵀ)⁻¹``), so the effective
restitution of the soft contact is ``−Jn q̇⁺ / Jn q̇⁻``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impactpb.impact import ImpactResult
from impactpb.sim.hybrid_outcomes import Impact
from impactpb.sim.plant import Plant

__all__ = ["Episode", "normal_row"]

FloatArray = NDArray[np.float64]


class Episode:
    """The contact episode of one robot (see the module docstring).

    Args:
        plant: Robot and surface.
        f0: The tip's signed distance at the start of the run [m].
    """

    def __init__(self, plant: Plant) -> None:
        self.plant = plant
        self.open = False
        self._last: tuple[float, FloatArray, FloatArray, float] | None = None
        self._crossing: tuple[float, FloatArray, FloatArray] | None = None
        self._impact: tuple[float, FloatArray, FloatArray] | None = None

    def track(self, t: float, q: FloatArray, v: FloatArray, f: float) -> None:
        """The state at ``t`` [s] has the tip at signed distance ``f`` [m] (states in order)."""
        last, self._last = self._last, (t, q, v, f)
        if last is not None and last[3] > 0.0 >= f:
            t0, q0, v0, f0 = last
            self._crossing = (t0 + (t - t0) * min(max(f0 / (f0 - f), 0.0), 1.0), q0, v0)

    def start(self) -> float:
        """The first contact of an episode: returns the impact time [s]."""
        self.open = True
        if self._crossing is None:  # in contact without a crossing seen: the tip started on f = 0
            raise RuntimeError("MuJoCo reported a contact before the tip reached the surface")
        self._impact, self._crossing = self._crossing, None
        return self._impact[0]

    def end(self, q_post: FloatArray, v_post: FloatArray) -> Impact:
        """The episode ends at ``(q, q̇⁺)``: the impact."""
        assert self._impact is not None
        t, q, v_pre = self._impact
        self.open = False
        self._impact = None
        return Impact(t, q, v_pre, self._result(q, v_pre, q_post, v_post), False)

    def _result(self, q: FloatArray, v_pre: FloatArray, q_post: FloatArray,
                v_post: FloatArray) -> ImpactResult:
        robot = self.plant.robot
        mass, mass_post = robot.mass_matrix(q), robot.mass_matrix(q_post)
        jn, jn_post = normal_row(self.plant, q), normal_row(self.plant, q_post)
        m_eff = 1.0 / float(jn @ np.linalg.solve(mass, jn))
        speed_pre, speed_post = float(jn @ v_pre), float(jn_post @ v_post)
        return ImpactResult(
            v_post=np.array(v_post), impulse=m_eff * (speed_post - speed_pre),
            ke_pre=0.5 * float(v_pre @ mass @ v_pre),
            ke_post=0.5 * float(v_post @ mass_post @ v_post),
            normal_speed_pre=speed_pre, normal_speed_post=speed_post, effective_mass=m_eff,
        )


def normal_row(plant: Plant, q: FloatArray) -> FloatArray:
    """``Jn = n(x(q))ᵀ J(q)`` (n,) [m/rad]: the tip's normal speed is ``Jn q̇``."""
    robot = plant.robot
    normal = np.asarray(plant.surface.normal(robot.tip_position(q)))
    return normal @ np.asarray(robot.tip_jacobian(q)).reshape(3, robot.n)
