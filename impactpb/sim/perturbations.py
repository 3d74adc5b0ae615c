"""Plant perturbations: a world that differs from what the controller and the reference assume.

The reference is designed, and the controller tuned, on the nominal model (the ``impact``
and ``robot`` sections). :class:`PlantPerturbations` says how the simulated plant differs;
the simulator alone applies it, the controller and the reference never see it:

* **restitution** — the plant's impact law (6) uses its own e: the plant's
  :class:`~impactpb.sim.plant.Plant` is built with it, or, for a per-impact distribution
  ``U(lo, hi)``, :class:`SampledRestitutionLaw` draws a fresh e at every impact;
* **torque limit** — the torque the plant receives is ``clip(τ, −τ_max, τ_max)`` per joint
  (actuator saturation; the log records the applied torque);
* **delay** — at tick k the controller reads the measured state of tick ``k − d`` (whole
  control ticks; during the first d ticks, the first measurement). The phase
  ``s = t − t_s(i−1)`` is not delayed: the impact instant is assumed known (a contact
  switch);
* **noise** — each measurement adds independent Gaussian noise of standard deviations
  σ_q [rad] and σ_q̇ [rad/s] to every joint, drawn from one seeded stream per run; the
  pre-/post-impact velocities handed to an adaptive reference are measured the same way;
* **Coulomb friction** — ``τ_f = −F_c tanh(q̇ / v_s)`` per joint (smoothed sign, ``v_s``
  [rad/s] the smoothing speed), evaluated at the start of every integration step and held
  over it like the control torque (first order in the step length h). Viscous friction and
  changed link masses are part of the plant's robot (built by the config, exact in the
  integrator).

:func:`start_run` returns no measurement/actuation object for an unperturbed plant, and the
loop then runs exactly its unperturbed code: results are bit for bit those without it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impactpb.errors import ConfigError
from impactpb.impact import ImpactLaw, ImpactResult, validate_restitution
from impactpb.sim.settings import number

__all__ = ["PerturbedIO", "PlantPerturbations", "SampledRestitutionLaw", "start_run"]

FloatArray = NDArray[np.float64]


def _joint_vector(value: ArrayLike | None, field: str, unit: str, positive: bool
                  ) -> FloatArray | None:
    """None, or a read-only vector of finite values >= 0 (> 0 with ``positive``)."""
    if value is None:
        return None
    arr = np.array(value, dtype=np.float64).reshape(-1)
    bad = ~np.isfinite(arr) | ((arr <= 0.0) if positive else (arr < 0.0))
    if arr.size == 0 or bad.any():
        want = "> 0" if positive else ">= 0"
        raise ConfigError(field, f"expected finite values {want} {unit}, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class PlantPerturbations:
    """How the simulated plant differs from the nominal model (see the module docstring).

    Attributes:
        restitution_range: ``(lo, hi)``: e drawn from ``U(lo, hi)`` at every impact [-], or
            None (the plant's fixed e, :attr:`Plant.restitution`, is used).
        torque_limit: Symmetric saturation ``|τ_j| ≤ τ_max,j`` per joint (n,) or one value
            (1,) for all [N·m], or None.
        delay: Measurement delay in whole control ticks (>= 0).
        noise_q: Standard deviation of the position measurement noise [rad].
        noise_v: Standard deviation of the velocity measurement noise [rad/s].
        coulomb: Coulomb friction torque per joint (n,) or one value (1,) [N·m], or None.
        coulomb_speed: Smoothing speed ``v_s`` of ``tanh(q̇ / v_s)`` [rad/s].
        seed: Seed of the run's random draws (restitution, noise).
    """

    restitution_range: tuple[float, float] | None = None
    torque_limit: FloatArray | None = None
    delay: int = 0
    noise_q: float = 0.0
    noise_v: float = 0.0
    coulomb: FloatArray | None = None
    coulomb_speed: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        if self.restitution_range is not None:
            lo, hi = (validate_restitution(x, "plant.restitution.uniform")
                      for x in self.restitution_range)
            if not lo <= hi:
                raise ConfigError("plant.restitution.uniform",
                                  f"expected lo <= hi, got [{lo}, {hi}]")
            object.__setattr__(self, "restitution_range", (lo, hi))
        set_ = object.__setattr__
        set_(self, "torque_limit", _joint_vector(self.torque_limit, "plant.torque_limit",
                                                 "[N·m]", positive=True))
        set_(self, "coulomb", _joint_vector(self.coulomb, "plant.friction.coulomb", "[N·m]",
                                            positive=False))
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise ConfigError("plant.delay", f"expected an integer >= 0 [ticks], got "
                                             f"{self.delay!r}")
        set_(self, "noise_q", number(self.noise_q, "plant.noise.q", positive=False, unit=" [rad]"))
        set_(self, "noise_v", number(self.noise_v, "plant.noise.v", positive=False,
                                     unit=" [rad/s]"))
        number(self.coulomb_speed, "plant.friction.coulomb_speed", positive=True, unit=" [rad/s]")

    @property
    def distorts_io(self) -> bool:
        """Whether the measurements are delayed or noisy, or Coulomb friction acts."""
        return (self.delay > 0 or self.noise_q > 0.0 or self.noise_v > 0.0
                or self.coulomb is not None)

    @property
    def io_active(self) -> bool:
        """Whether the loop must change what it measures or applies (not the law alone)."""
        return self.torque_limit is not None or self.distorts_io

    @property
    def active(self) -> bool:
        """Whether anything differs from the unperturbed plant."""
        return self.io_active or self.restitution_range is not None

    def check_joints(self, n: int) -> None:
        """Check the per-joint vectors against an ``n``-joint robot.

        Raises:
            ConfigError: A vector has neither 1 nor n values.
        """
        for name, vec in (("plant.torque_limit", self.torque_limit),
                          ("plant.friction.coulomb", self.coulomb)):
            if vec is not None and vec.size not in (1, n):
                raise ConfigError(name, f"expected 1 or {n} values for a {n}-joint robot, "
                                        f"got {vec.size}")


class SampledRestitutionLaw:
    """The impact law (6) with a restitution drawn from ``U(lo, hi)`` at every impact.

    Args:
        law: The plant's law (its robot, surface and contact tolerance are reused).
        low: Lower bound of e [-].
        high: Upper bound of e [-].
        rng: The run's random generator.

    Attributes:
        draws: The restitutions of the impacts applied so far, in order [-] (a call that
            raised drew its e but applied none).
    """

    def __init__(self, law: ImpactLaw, low: float, high: float,
                 rng: np.random.Generator) -> None:
        self.base, self.low, self.high, self.rng = law, low, high, rng
        self.draws: list[float] = []

    @property
    def restitution(self) -> float:
        """The mean restitution ``(lo + hi) / 2`` [-]."""
        return 0.5 * (self.low + self.high)

    def apply(self, q: ArrayLike, v_pre: ArrayLike) -> ImpactResult:
        """:meth:`ImpactLaw.apply` at ``q`` (n,) or (B, n), a freshly drawn e per impact."""
        single = np.ndim(q) == 1
        e = self.rng.uniform(self.low, self.high, 1 if single else np.shape(q)[0])
        result = self.base.apply(q, v_pre, restitution=e[0] if single else e)
        self.draws.extend(e.tolist())  # only impacts applied (a failed call is retried)
        return result


class PerturbedIO:
    """What one run measures and applies under :class:`PlantPerturbations`.

    Args:
        pert: The perturbations.
        batch_size: Robots B.
        n: Joints.
        rng: The run's random generator (shared with the restitution draws).
    """

    def __init__(self, pert: PlantPerturbations, batch_size: int, n: int,
                 rng: np.random.Generator) -> None:
        self.pert, self.rng = pert, rng
        self.shape = (batch_size, n)
        self._buffer: list[tuple[FloatArray, FloatArray]] = []  # oldest first

    def _noisy(self, x: FloatArray, sigma: float) -> FloatArray:
        if sigma == 0.0:
            return np.array(x)
        return x + sigma * self.rng.standard_normal(x.shape)

    def measure(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The state the controller reads at this tick: noisy and ``delay`` ticks old.

        Args:
            q: True positions (B, n) [rad].
            v: True velocities (B, n) [rad/s].

        Returns:
            Measured ``(q, q̇)`` (B, n), read-only.
        """
        p = self.pert
        sample = (self._noisy(q, p.noise_q), self._noisy(v, p.noise_v))
        for a in sample:
            a.setflags(write=False)
        if not self._buffer:
            self._buffer = [sample] * p.delay
        self._buffer.append(sample)
        return self._buffer.pop(0)

    def measure_impact(self, q: FloatArray, v_pre: FloatArray, v_post: FloatArray
                       ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Measured impact posture [rad], pre- and post-impact velocities (n,) [rad/s].

        With the measurement noise, without the delay (they are used between cycles).
        """
        p = self.pert
        return (self._noisy(q, p.noise_q), self._noisy(v_pre, p.noise_v),
                self._noisy(v_post, p.noise_v))

    def actuate(self, tau: FloatArray) -> FloatArray:
        """The torque the plant receives for the commanded ``tau`` (B, n) [N·m]."""
        lim = self.pert.torque_limit
        return np.asarray(tau) if lim is None else np.clip(tau, -lim, lim)

    def plant_torque(self, tau: FloatArray, v: FloatArray) -> FloatArray:
        """Applied torque plus Coulomb friction at the step start state (B, n) [N·m]."""
        fc = self.pert.coulomb
        if fc is None:
            return tau
        return tau - fc * np.tanh(v / self.pert.coulomb_speed)


def start_run(pert: PlantPerturbations | None, law: ImpactLaw, batch_size: int, n: int
              ) -> tuple[PerturbedIO | None, ImpactLaw | SampledRestitutionLaw]:
    """The perturbed parts of one run: its measurement/actuation and its impact law.

    One random stream per run, seeded by ``pert.seed`` (a run repeated is the same run).

    Args:
        pert: The plant's perturbations, or None.
        law: The plant's impact law (fixed restitution).
        batch_size: Robots B.
        n: Joints.

    Returns:
        ``(io, law)``: io is None when nothing is measured or applied differently (the
        loop then runs its unperturbed code); law draws e per impact for a distribution.
    """
    if pert is None or not pert.active:
        return None, law
    rng = np.random.default_rng(pert.seed)
    io = PerturbedIO(pert, batch_size, n, rng) if pert.io_active else None
    if pert.restitution_range is None:
        return io, law
    return io, SampledRestitutionLaw(law, *pert.restitution_range, rng)
