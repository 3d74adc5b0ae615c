"""Validation of a URDF tree: names, joint types, joint geometry and limits, one tree.

Checked before Pinocchio sees the file, so every problem surfaces as a
:class:`~impactpb.errors.URDFError` naming the link or joint at fault:

- links and joints have unique names, every link's ``<inertial>`` is physically valid
  (:mod:`impactpb.robot.urdf_inertia`);
- joint types are known; ``floating`` and ``planar`` joints are rejected: impactpb handles
  fixed-base arms whose configuration and velocity have the same size (``nq == nv``);
- every joint has a defined parent and child link, finite ``<origin>`` numbers and, when
  it moves, a non-zero axis; revolute/prismatic joints have a ``<limit>`` with
  ``lower <= upper`` and non-negative effort and velocity;
- the links form one tree with a single root.

A revolute/prismatic joint with ``lower == upper`` (the URDF default ``0 0`` that many
exporters leave in place) is reported as a placeholder, to be made unlimited.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from impactpb.errors import URDFError
from impactpb.robot.urdf_inertia import check_inertial
from impactpb.robot.urdf_xml import float_attr, floats

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")
"""URDF joint types impactpb can simulate (one degree of freedom, nq == nv after loading)."""

_KNOWN_JOINT_TYPES = (*MOVABLE_JOINT_TYPES, "fixed", "floating", "planar")


def validate(path: Path, root: ET.Element) -> tuple[str, list[str]]:
    """Check the URDF tree and the link inertias.

    Args:
        path: The URDF, for the error messages.
        root: Its ``<robot>`` element.

    Returns:
        The robot name and the names of movable joints whose limits are ``lower == upper``
        placeholders (to be made unlimited).

    Raises:
        URDFError: The first problem found (see the module docstring).
    """
    robot_name = root.get("name", "").strip()
    if not robot_name:
        raise URDFError(path, "<robot> has no name attribute (urdfdom requires one)")
    links = _check_links(path, root)
    link_set = set(links)
    joint_names: set[str] = set()
    parent_of: dict[str, str] = {}  # child link -> the joint it hangs from
    children: dict[str, list[str]] = {}
    placeholders: list[str] = []
    for joint in root.findall("joint"):
        name = _joint_name(path, joint, joint_names)
        jtype = joint.get("type", "")
        _check_joint_type(path, name, jtype)
        parent, child = _joint_ends(path, name, joint, link_set)
        if child in parent_of:
            raise URDFError(
                path,
                f"link {child!r} is the child of two joints "
                f"({parent_of[child]!r} and {name!r}); a URDF must be a tree",
            )
        parent_of[child] = name
        children.setdefault(parent, []).append(child)
        _check_geometry(path, name, jtype, joint)
        if _has_placeholder_limits(path, name, jtype, joint):
            placeholders.append(name)
    _check_single_tree(path, links, parent_of, children)
    return robot_name, placeholders


def _check_links(path: Path, root: ET.Element) -> list[str]:
    """Unique link names, valid inertias, at least one link; the names in file order."""
    links: list[str] = []
    for link in root.findall("link"):
        name = link.get("name", "").strip()
        if not name:
            raise URDFError(path, "a <link> has no name")
        if name in links:
            raise URDFError(path, f"link {name!r} is defined twice")
        links.append(name)
        inertial = link.find("inertial")
        if inertial is not None:
            check_inertial(path, name, inertial)
    if not links:
        raise URDFError(path, "no <link> elements")
    return links


def _joint_name(path: Path, joint: ET.Element, seen: set[str]) -> str:
    """The joint's name, non-empty and not seen before (added to ``seen``)."""
    name = joint.get("name", "").strip()
    if not name:
        raise URDFError(path, "a <joint> has no name")
    if name in seen:
        raise URDFError(path, f"joint {name!r} is defined twice")
    seen.add(name)
    return name


def _check_joint_type(path: Path, name: str, jtype: str) -> None:
    """A known URDF joint type, and not a floating or planar one."""
    if jtype not in _KNOWN_JOINT_TYPES:
        raise URDFError(
            path,
            f"joint {name!r} has type {jtype!r}; expected one of "
            + ", ".join(_KNOWN_JOINT_TYPES),
        )
    if jtype in ("floating", "planar"):
        raise URDFError(
            path,
            f"joint {name!r} is {jtype}: impactpb simulates fixed-base arms whose joints are "
            "revolute, continuous or prismatic (nq == nv); a free-floating or planar base "
            "is not supported",
        )


def _joint_ends(path: Path, name: str, joint: ET.Element, links: set[str]) -> tuple[str, str]:
    """The joint's parent and child links, both given and defined."""
    ends: dict[str, str] = {}
    for tag in ("parent", "child"):
        element = joint.find(tag)
        link_name = None if element is None else element.get("link")
        if not link_name:
            raise URDFError(path, f"joint {name!r} has no <{tag} link=...>")
        if link_name not in links:
            raise URDFError(path, f"joint {name!r}: {tag} link {link_name!r} is not defined")
        ends[tag] = link_name
    return ends["parent"], ends["child"]


def _check_geometry(path: Path, name: str, jtype: str, joint: ET.Element) -> None:
    """Finite ``<origin>`` numbers and, for a movable joint, a non-zero axis."""
    origin = joint.find("origin")
    if origin is not None:
        floats(path, f"joint {name!r} <origin xyz>", origin.get("xyz"), 3, "0 0 0")
        floats(path, f"joint {name!r} <origin rpy>", origin.get("rpy"), 3, "0 0 0")
    if jtype in MOVABLE_JOINT_TYPES:
        axis_el = joint.find("axis")
        axis = floats(
            path,
            f"joint {name!r} <axis xyz>",
            None if axis_el is None else axis_el.get("xyz"),
            3,
            "1 0 0",
        )
        if math.hypot(*axis) < 1e-12:
            raise URDFError(path, f"joint {name!r} has a zero axis")


def _has_placeholder_limits(path: Path, name: str, jtype: str, joint: ET.Element) -> bool:
    """Check a revolute/prismatic joint's ``<limit>``; True when ``lower == upper``."""
    if jtype not in ("revolute", "prismatic"):
        return False
    limit = joint.find("limit")
    if limit is None:
        raise URDFError(path, f"joint {name!r} is {jtype} but has no <limit> (URDF requires one)")
    where = f"joint {name!r} <limit>"
    lower = float_attr(path, where, limit, "lower") if "lower" in limit.attrib else 0.0
    upper = float_attr(path, where, limit, "upper") if "upper" in limit.attrib else 0.0
    for key in ("effort", "velocity"):
        if float_attr(path, where, limit, key) < 0:
            raise URDFError(path, f"{where}: {key} must be >= 0")
    if lower > upper:
        raise URDFError(path, f"{where}: lower = {lower} > upper = {upper}")
    return lower == upper


def _check_single_tree(
    path: Path, links: list[str], parent_of: dict[str, str], children: dict[str, list[str]]
) -> None:
    """The links form one tree: a single root from which every link is reached."""
    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        what = "no root link (the joints form a loop)" if not roots else f"roots {roots}"
        raise URDFError(path, f"the links must form one tree with a single root; found {what}")
    reached = {roots[0]}
    stack = [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in reached:
                reached.add(child)
                stack.append(child)
    if len(reached) != len(links):
        loose = sorted(set(links) - reached)
        raise URDFError(path, f"links {loose} are not connected to the root (a joint loop?)")
