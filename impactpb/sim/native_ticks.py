"""Native ticks: when the compiled kernel may run whole control ticks of a run.

Eligible runs (``SimSettings.native_ticks``, on by default), single or batch: one step per
tick, exactly the shipped :class:`~impactpb.control.PassivityPD` or
:class:`~impactpb.control.RepetitiveController` with diagonal gains (a scalar or per-joint
β; a ``torque_limit`` or none), a :class:`~impactpb.reference.CubicImpactReference`, a
:class:`~impactpb.surfaces.Plane` or :class:`~impactpb.surfaces.Sphere` and a plant whose
measurements are exact and whose torque is at most saturated (its restitution may be drawn
per impact), as :func:`native_refusal` checks: what
:meth:`~impactpb.sim.kernel.RobotKernel.run_ticks` reproduces with the same float operations.
While no robot has failed or is in sustained contact, the simulation loop hands the ticks up
to the next progress report to one ``run_ticks`` call, which runs them for every robot and
stops at the first tick at which some robot's step may hold an event (or the robot is not
armed); Python's event path then finishes that tick for those robots. The first tick always
runs in Python (the output shape checks); other runs take the Python tick throughout.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from impactpb.control import Controller, PassivityPD, RepetitiveController
from impactpb.reference import PHASE_TOL, CubicImpactReference, Reference
from impactpb.sim.hermite import DIP_SAFETY
from impactpb.sim.kernel import TickPlan
from impactpb.sim.plant import Plant
from impactpb.sim.settings import SimSettings
from impactpb.surfaces import Plane, Sphere, Surface

__all__ = ["NATIVE_TICKS_MAX", "native_plan", "native_refusal", "native_ticks_end"]

#: Most robot-ticks (ticks × robots) of one native-ticks kernel call (about 30 ms of 2-link
#: arms): the GIL-free call delays signal handlers (Ctrl-C) at most that long.
NATIVE_TICKS_MAX = 10_000


def native_refusal(
    settings: SimSettings,
    controller: Controller,
    reference: Reference | None,
    plant: Plant,
) -> str | None:
    """Why the compiled ticks cannot run this run (see the module), or None when they can.

    Of the plant's perturbations, a restitution drawn per impact leaves the ticks as they
    are (the event path, in Python, applies its law); a delay, noise or Coulomb friction
    only the Python tick applies (``distorts_io``); a torque limit alone the ticks apply
    with the controller's own ``torque_limit``: the tighter of the two, as the two clips in
    turn.
    """
    ctrl = controller
    if not settings.native_ticks:
        return "SimSettings.native_ticks is off"
    if settings.substeps != 1:
        return "sim.substeps > 1"
    pert = plant.perturbations
    if pert is not None and pert.distorts_io:
        return "the plant's measurement delay, noise or Coulomb friction"
    if reference is None:
        return "no reference"
    if type(reference) is not CubicImpactReference:
        return f"the reference {type(reference).__name__} (they take CubicImpactReference)"
    if _surface_args(plant.surface) is None:
        return f"the surface {type(plant.surface).__name__} (they take a Plane or a Sphere)"
    if type(ctrl) is not PassivityPD and type(ctrl) is not RepetitiveController:
        return (f"the controller {type(ctrl).__name__} (they take PassivityPD or "
                f"RepetitiveController)")
    if ctrl.kv.diagonal is None or ctrl.kp.diagonal is None:
        return "gains K_v, K_p that are not diagonal"
    if isinstance(ctrl, RepetitiveController) and ctrl.learning_gain.diagonal is None:
        return "a learning gain β that is not diagonal"
    return None


def native_plan(
    settings: SimSettings,
    controller: Controller,
    reference: Reference | None,
    plant: Plant,
    n: int,
) -> TickPlan | None:
    """The kernel's plan when the compiled ticks can run this run, else None.

    See :func:`native_refusal` for when they can.
    """
    if native_refusal(settings, controller, reference, plant) is not None:
        return None
    st = settings
    ctrl = cast(PassivityPD | RepetitiveController, controller)
    ref = cast(CubicImpactReference, reference)
    surface_args = cast(tuple[str, np.ndarray, np.ndarray], _surface_args(plant.surface))
    kv, kp = ctrl.kv.diagonal, ctrl.kp.diagonal
    assert kv is not None and kp is not None  # native_refusal's condition
    plan = TickPlan(
        n, st.dt, st.duration, st.n_ticks, st.log_every, st.dip_margin, DIP_SAFETY,
        st.max_speed, -PHASE_TOL, np.ascontiguousarray(kv, dtype=np.float64),
        np.ascontiguousarray(kp, dtype=np.float64),
        np.ascontiguousarray(ref.coefficients, dtype=np.float64), ref.duration,
        *surface_args,
    )
    pert = plant.perturbations
    plant_limit = None if pert is None else pert.torque_limit
    limits = [np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))
              for x in (ctrl.torque_limit, plant_limit) if x is not None]
    if limits:
        plan.set_torque_limit(np.ascontiguousarray(np.min(limits, axis=0)))
    if isinstance(ctrl, RepetitiveController):
        mem = ctrl.cycle_memory
        beta = np.ascontiguousarray(ctrl.learning_gain.diagonal, dtype=np.float64)
        plan.set_memory(ctrl.alpha, beta, mem.dt, mem.horizon, *mem.buffers)
    return plan


def _surface_args(surface: Surface) -> tuple[str, np.ndarray, np.ndarray] | None:
    """The ``(surface, a, b)`` of a :data:`TickPlan`, or None for a surface it cannot take.

    A plane's normal and point, or a sphere's centre and ``[radius]`` (exactly these types:
    a subclass may redefine the distance).
    """
    if type(surface) is Sphere:
        return "sphere", np.ascontiguousarray(surface.center), np.array([surface.radius])
    if type(surface) is Plane:
        return ("plane", np.ascontiguousarray(surface.normal_vector),
                np.ascontiguousarray(surface.point))
    return None


def native_ticks_end(
    k: int, ticks: int, dt: float, report_due: float | None, batch_size: int = 1
) -> int:
    """The end tick (exclusive) of a native-ticks call from tick ``k``.

    At most ``NATIVE_TICKS_MAX // batch_size`` ticks but at least one (Python sees signals
    between calls) and, with a progress report due at ``report_due`` [s], the first tick
    after ``k`` at or past it.

    Args:
        k: First tick of the call.
        ticks: Ticks of the run.
        dt: Control period [s].
        report_due: Simulated time of the next progress report [s], or None.
        batch_size: Robots of the run.
    """
    limit = min(ticks, k + max(1, NATIVE_TICKS_MAX // batch_size))
    if report_due is None:
        return limit
    k_end = min(limit, max(k + 1, math.ceil(report_due / dt)))
    while k_end > k + 1 and (k_end - 1) * dt >= report_due:
        k_end -= 1
    while k_end < limit and k_end * dt < report_due:
        k_end += 1
    return k_end
