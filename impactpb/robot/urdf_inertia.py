"""Physical validity of a URDF link's ``<inertial>``.

Neither Pinocchio nor yourdfpy rejects a negative mass or an impossible inertia. A link's
``<inertial>`` must have mass > 0, or mass = 0 together with a zero inertia tensor (a
massless marker link such as UR's ``tool0``). The rotational inertia must be positive
semi-definite and satisfy the triangle inequality of principal moments (I1 + I2 ≥ I3).
Singular but valid inertias (point masses, thin rods) are accepted: some shipped arms use
them, and a truly degenerate arm is caught later by the mass-matrix check of
:class:`impactpb.robot.Robot`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from impactpb.errors import URDFError
from impactpb.robot.urdf_xml import float_attr, floats

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_INERTIA_REL_TOL = 1e-6  # relative slack on PSD and triangle checks (rounded CAD exports)


def check_inertial(path: Path, link: str, inertial: ET.Element) -> None:
    """Mass > 0 (or a massless link), PSD rotational inertia obeying the triangle inequality.

    Args:
        path: The URDF, for the error messages.
        link: Name of the link.
        inertial: Its ``<inertial>`` element.

    Raises:
        URDFError: Missing ``<mass>``/``<inertia>``, a bad number, a negative mass, a
            massless link with an inertia, or a physically impossible inertia tensor.
    """
    where = f"link {link!r} <inertial>"
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise URDFError(path, f"{where} has no <mass value=...>")
    mass = float_attr(path, f"{where} <mass>", mass_el, "value")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise URDFError(path, f"{where} has no <inertia>")
    ixx, ixy, ixz, iyy, iyz, izz = (
        float_attr(path, f"{where} <inertia>", inertia_el, key) for key in _INERTIA_KEYS
    )
    origin = inertial.find("origin")
    if origin is not None:
        floats(path, f"{where} <origin xyz>", origin.get("xyz"), 3, "0 0 0")
        floats(path, f"{where} <origin rpy>", origin.get("rpy"), 3, "0 0 0")
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if mass < 0:
        raise URDFError(path, f"link {link!r} has a negative mass {mass} kg (expected > 0)")
    if mass == 0:
        if np.any(inertia != 0):
            raise URDFError(
                path,
                f"link {link!r} has zero mass but a non-zero inertia: a link with <inertial> "
                "needs mass > 0 (a massless marker link needs a zero inertia or no <inertial>)",
            )
        return
    _check_principal_moments(path, link, inertia)


def _check_principal_moments(path: Path, link: str, inertia: np.ndarray) -> None:
    """The principal moments are >= 0 and obey I1 + I2 >= I3 (with a relative slack)."""
    moments = np.linalg.eigvalsh(inertia)
    tol = _INERTIA_REL_TOL * max(float(np.max(np.abs(moments))), 1e-300)
    principal = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        raise URDFError(
            path,
            f"link {link!r} has a rotational inertia that is not positive definite: "
            f"principal moments ({principal}) kg·m²",
        )
    if moments[0] + moments[1] < moments[2] - tol:
        raise URDFError(
            path,
            f"link {link!r} has a physically impossible inertia: principal moments "
            f"({principal}) kg·m² violate the triangle inequality I1 + I2 >= I3",
        )
