"""Hybrid simulation of robot arms with impacts.

``simulate(plant, controller, reference, initial, settings)`` integrates the dynamics (3)
under a digitally sampled controller, locates every impact exactly, applies the impact
map (6), restarts the phase (8), handles sustained contact, and returns a
:class:`Trajectory`. A single run is a batch of one through the same loop.

Modules (one concept each): :mod:`~.plant` (robot + surface + impact law),
:mod:`~.perturbations` (how the plant differs from the nominal model: restitution per
impact, torque limit, measurement delay and noise, Coulomb friction),
:mod:`~.settings` (run settings, initial state), :mod:`~.run_checks` (what a run checks
first), :mod:`~.kernel` (the native RK4 / ETDRK4 step and the tip kinematics,
``_kernel.cpp``), :mod:`~.native_ticks` (whole ticks in the kernel), :mod:`~.kinematics`
(tip signed distance and rate), :mod:`~.hermite` (the interpolant of f over a step and its
dip margin), :mod:`~.roots` (event-time root finding), :mod:`~.events` (the first event of a
step), :mod:`~.contact` (constrained dynamics and projection), :mod:`~.hybrid` (one robot
through one step with its events), :mod:`~.event_recording` (events into the log and the
controller), :mod:`~.accuracy` (the integration-error estimate), :mod:`~.interrupts` (a run's end on
Ctrl-C or SIGTERM), :mod:`~.loop` (the
simulation loop, ``simulate``), :mod:`~.recorder` and :mod:`~.trajectory` (the log and its
file).
"""

from impactpb.sim.loop import simulate
from impactpb.sim.plant import Plant
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import Trajectory

__all__ = ["InitialState", "Plant", "SimSettings", "Trajectory", "simulate"]
