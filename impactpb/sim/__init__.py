"""Hybrid simulation of robot arms with impacts.

``simulate(plant, controller, reference, initial, settings)`` integrates the dynamics (3)
under a digitally sampled controller, locates every impact exactly, applies the impact
map (6), restarts the phase (8), handles sustained contact, and returns a
:class:`Trajectory`. A single run is a batch of one through the same loop.

The modules, one concept each, are listed with what they own in docs/architecture.md
(section 1); the public names are the ones below, the rest of ``impactpb.sim`` is internal.
"""

from impactpb.sim.loop import simulate
from impactpb.sim.plant import Plant
from impactpb.sim.settings import InitialState, SimSettings
from impactpb.sim.trajectory import Trajectory

__all__ = ["InitialState", "Plant", "SimSettings", "Trajectory", "simulate"]
