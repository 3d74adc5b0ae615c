"""The soft contact of the MuJoCo plant, chosen from a restitution and a contact time.

MuJoCo's contact is a spring-damper on the penetration r: with ``solref = (−k, −b)``
(MuJoCo's direct stiffness and damping form) the constraint's reference acceleration is
``−b ṙ − k r``, so a contact of the tip obeys ``r̈ + b ṙ + k r = 0`` while the impedance is
at its maximum (``SOLIMP``: from the first 0.1 mm). For a damping ratio ζ < 1 such a contact
lasts half a damped period and releases the tip with the fraction

    e = exp(−ζ π / √(1 − ζ²))

of its approach speed. The rule, for the plant's restitution e and contact time t_c
(``plant.contact_time``, the duration of one contact):

    ζ = −ln e / √(π² + ln² e),   ω = π / (t_c √(1 − ζ²)),   k = ω²,   b = 2 ζ ω

(e = 0 gives ζ = 1, critical damping, no bounce; then ω = π / t_c). The effective restitution
of a real impact differs (the arm's effective mass changes during the contact, gravity and
the controller act, the impedance ramps in): the study measures it per impact. MuJoCo
integrates the contact explicitly in time, so a contact must span several steps:
``t_c ≥ MIN_STEPS_PER_CONTACT · timestep``.
"""

from __future__ import annotations

import math

__all__ = ["DEFAULT_CONTACT_TIME", "MIN_STEPS_PER_CONTACT", "SOLIMP", "damping_ratio",
           "solref"]

#: Contact duration when the config gives none [s] (or ``MIN_STEPS_PER_CONTACT`` steps if
#: that is longer).
DEFAULT_CONTACT_TIME = 2e-3
#: Fewest MuJoCo steps one contact may last (ω·h ≤ π/4 with ω = π / t_c).
MIN_STEPS_PER_CONTACT = 4
#: MuJoCo ``solimp`` of the tip contact: impedance 0.99 from the first 0.1 mm of penetration.
SOLIMP = (0.99, 0.99, 1e-4, 0.5, 2.0)


def damping_ratio(restitution: float) -> float:
    """ζ of the spring-damper whose free release keeps ``restitution`` of the speed [-].

    Args:
        restitution: e in [0, 1].

    Returns:
        ζ in [0, 1]: 1 for e = 0, 0 for e = 1.

    Raises:
        ValueError: e outside [0, 1].
    """
    if not 0.0 <= restitution <= 1.0:
        raise ValueError(f"restitution: expected a value in [0, 1], got {restitution!r}")
    if restitution == 0.0:
        return 1.0
    log_e = math.log(restitution)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)


def solref(restitution: float, contact_time: float, timestep: float) -> tuple[float, float]:
    """MuJoCo's direct ``solref = (−k [1/s²], −b [1/s])`` of the rule in the module doc.

    Args:
        restitution: e in [0, 1].
        contact_time: Duration of one contact t_c [s].
        timestep: The MuJoCo step [s].

    Raises:
        ValueError: ``contact_time`` shorter than ``MIN_STEPS_PER_CONTACT`` steps.
    """
    if not contact_time >= MIN_STEPS_PER_CONTACT * timestep * (1.0 - 1e-9):
        raise ValueError(
            f"expected at least {MIN_STEPS_PER_CONTACT} MuJoCo steps "
            f"({MIN_STEPS_PER_CONTACT} × {timestep:g} s), got {contact_time!r} s; raise "
            "sim.substeps or the contact time"
        )
    zeta = damping_ratio(restitution)
    damped = math.sqrt(1.0 - zeta * zeta)  # 0 at critical damping: then ω = π / t_c
    omega = math.pi / contact_time / (damped if damped > 0.0 else 1.0)
    return -(omega * omega), -(2.0 * zeta * omega)
