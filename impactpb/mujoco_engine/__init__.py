"""MuJoCo as a second plant: the same controller on a compliant contact (optional).

Needs the ``mujoco`` package (the ``mujoco`` extra). :mod:`~.mjcf` writes the MJCF from the
robot's Pinocchio model, :mod:`~.geometry` the surface, :mod:`~.contact` the soft-contact
rule (restitution and contact time → ``solref``), :mod:`~.episode` turns contact episodes
into impacts, :mod:`~.run` is the loop (:func:`simulate_mujoco`).
"""

from impactpb.mujoco_engine.contact import DEFAULT_CONTACT_TIME, damping_ratio, solref
from impactpb.mujoco_engine.run import simulate_mujoco

__all__ = ["DEFAULT_CONTACT_TIME", "damping_ratio", "simulate_mujoco", "solref"]
