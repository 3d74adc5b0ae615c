"""Signed distance of the tip and its rate, ``f(x(q))`` and ``ḟ = n(x)ᵀ J(q) q̇``.

These are the quantities of event detection (DESIGN §4), evaluated after every RK4 step,
so they have their own lean implementations here:

* :class:`TipGap` — one robot: ``pin.forwardKinematics`` on a private ``pin.Data``, the tip
  placement and LOCAL_WORLD_ALIGNED velocity, then the surface; a
  :class:`~impactpb.surfaces.Plane` is evaluated with float arithmetic;
* :class:`BatchTipGap` — a batch of robots: forward kinematics of the chain from the base
  to the tip written with numpy over the batch axis (no Python loop over robots), for
  serial chains of revolute and prismatic joints (any axis). Other joint types fall back to
  a loop of :class:`TipGap` (correct, slower).

Why a separate kinematics call rather than ``data.oMi`` / ``data.v`` of the RK4's own ABA
calls: the ABA at a step's end state is the first stage of the *next* step, which runs
with the next torque, i.e. after the controller has been sampled at that state, and the
event decision for the current step must come first (the controller must never see a state
that the event handling then replaces: ``RepetitiveController.torque`` records what it
sees). ``pin.forwardKinematics`` with velocities costs 0.2 µs on the 2-link arm; the whole
:class:`TipGap` call about 1.5 µs.

They agree with ``Robot.tip_position`` / ``Robot.tip_velocity`` and the surface's
``distance_and_normal`` to round-off (tested); the per-robot event location always uses
:class:`TipGap`, so a robot of a batch and the same robot run alone locate their events with
identical arithmetic.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from impactpb.robot import Robot
from impactpb.surfaces import Plane, Surface

__all__ = ["BatchTipGap", "TipGap"]

FloatArray = NDArray[np.float64]

_LWA = pin.LOCAL_WORLD_ALIGNED


class TipGap:
    """``(f, ḟ)`` of one robot's tip.

    Args:
        robot: The robot (its model, with a private ``pin.Data``).
        surface: The surface.
    """

    __slots__ = ("model", "data", "frame", "surface", "_plane")

    def __init__(self, robot: Robot, surface: Surface) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.frame = int(robot.tip_frame_id)
        self.surface = surface
        self._plane: tuple[float, float, float, float] | None = None
        if isinstance(surface, Plane):
            n = np.asarray(surface.normal_vector, dtype=np.float64)
            c = -float(n @ np.asarray(surface.point, dtype=np.float64))
            self._plane = (float(n[0]), float(n[1]), float(n[2]), c)

    def __call__(self, q: FloatArray, v: FloatArray) -> tuple[float, float]:
        """Signed distance [m] and its rate [m/s] at ``q`` (n,) [rad], ``v`` (n,) [rad/s]."""
        model, data, frame = self.model, self.data, self.frame
        pin.forwardKinematics(model, data, q, v)
        x = pin.updateFramePlacement(model, data, frame).translation
        xd = pin.getFrameVelocity(model, data, frame, _LWA).linear
        plane = self._plane
        if plane is not None:
            x0, x1, x2 = x.tolist()
            y0, y1, y2 = xd.tolist()
            n0, n1, n2, c = plane
            return n0 * x0 + n1 * x1 + n2 * x2 + c, n0 * y0 + n1 * y1 + n2 * y2
        f, nrm = self.surface.distance_and_normal(x)
        return float(f), float(np.dot(np.asarray(nrm, dtype=np.float64), xd))

    def tip(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip position (3,) [m] and velocity (3,) [m/s] (copies)."""
        model, data, frame = self.model, self.data, self.frame
        pin.forwardKinematics(model, data, q, v)
        x = np.array(pin.updateFramePlacement(model, data, frame).translation)
        xd = np.array(pin.getFrameVelocity(model, data, frame, _LWA).linear)
        return x, xd


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class BatchTipGap:
    """``(f, ḟ)`` of the tips of a batch ``(B, n)`` of robots, vectorised over the batch.

    Args:
        robot: The robot.
        surface: The surface.
        batch_size: Number of robots B.
    """

    def __init__(self, robot: Robot, surface: Surface, batch_size: int) -> None:
        self.surface = surface
        self.batch_size = int(batch_size)
        model = robot.model
        frame = model.frames[int(robot.tip_frame_id)]
        self._single = TipGap(robot, surface)
        self._f = np.empty(batch_size)
        self._fd = np.empty(batch_size)
        chain: list[tuple[FloatArray, FloatArray, int, FloatArray, FloatArray, bool]] = []
        vectorised = True
        for j in list(model.supports[frame.parentJoint])[1:]:
            joint = model.joints[j]
            jdata = joint.createData()
            joint.calc(jdata, np.zeros(model.nq))
            s = np.array(jdata.S, dtype=np.float64).reshape(6)
            lin, ang = s[:3], s[3:]
            if np.allclose(lin, 0.0, atol=1e-14) and abs(np.linalg.norm(ang) - 1.0) < 1e-12:
                revolute, axis = True, ang
            elif np.allclose(ang, 0.0, atol=1e-14) and abs(np.linalg.norm(lin) - 1.0) < 1e-12:
                revolute, axis = False, lin
            else:
                vectorised = False
                break
            placement = model.jointPlacements[j]
            chain.append(
                (
                    np.array(placement.rotation),
                    np.array(placement.translation),
                    int(joint.idx_q),
                    np.array(axis),
                    _skew(axis),
                    revolute,
                )
            )
        self.vectorised = vectorised
        self._chain = chain
        self._frame_p = np.array(frame.placement.translation)
        # Per joint, one constant (3, 14) matrix C = [A | A K | A K² | A a | p | A p_f |
        # A K p_f | A K² p_f] (A: placement rotation, K: skew of the axis a, p: placement
        # translation, p_f: tip offset in the last joint's frame), so that the world rotation
        # R of the parent times C gives, in one BLAS product, everything the joint needs:
        # R A R_j(q) = R A + sin q (R A K) + (1 − cos q)(R A K²) (Rodrigues), the joint axis
        # R A a, the placement offset R p and, for the last joint, the tip offset.
        packed = []
        for r_pl, p_pl, _, axis, skew, _ in chain:
            ak = r_pl @ skew
            ak2 = ak @ skew
            pf = self._frame_p
            packed.append(
                np.concatenate(
                    [r_pl, ak, ak2, (r_pl @ axis)[:, None], p_pl[:, None],
                     (r_pl @ pf)[:, None], (ak @ pf)[:, None], (ak2 @ pf)[:, None]],
                    axis=1,
                )
            )
        self._packed = packed
        plane = self._single._plane
        self._plane_n = None if plane is None else np.array(plane[:3])
        self._plane_c = 0.0 if plane is None else plane[3]

    def __call__(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Signed distances (B,) [m] and rates (B,) [m/s] at ``q``, ``v`` (B, n).

        The returned arrays are internal buffers, overwritten by the next call.
        """
        f, fd = self._f, self._fd
        if not self.vectorised:
            single = self._single
            for b in range(q.shape[0]):
                f[b], fd[b] = single(q[b], v[b])
            return f, fd
        x, xd = self.tip(q, v)
        if self._plane_n is not None:
            np.matmul(x, self._plane_n, out=f)
            f += self._plane_c
            np.matmul(xd, self._plane_n, out=fd)
            return f, fd
        dist, nrm = self.surface.distance_and_normal(x)
        f[:] = dist
        np.einsum("bi,bi->b", nrm, xd, out=fd)
        return f, fd

    def tip(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip positions (B, 3) [m] and velocities (B, 3) [m/s] (new arrays)."""
        b = q.shape[0]
        if not self.vectorised:
            xs = np.empty((b, 3))
            xds = np.empty((b, 3))
            for i in range(b):
                xs[i], xds[i] = self._single.tip(q[i], v[i])
            return xs, xds
        # The parent's world rotation R is kept as (B, 3, 3) and multiplied by each joint's
        # packed constant matrix on the (3B, 3) reshape: one BLAS call per joint.
        rot: FloatArray | None = None  # None: identity (the fixed base)
        pos = np.zeros((b, 3))
        vel = np.zeros((b, 3))
        omega: FloatArray | None = None  # None: zero (the base does not move)
        last = len(self._chain) - 1
        tip_offset = np.zeros((b, 3))
        for k, ((_, _, iq, _, _, revolute), packed) in enumerate(
            zip(self._chain, self._packed, strict=True)
        ):
            if rot is None:
                prod = np.broadcast_to(packed, (b, 3, 14))
            else:
                prod = (rot.reshape(3 * b, 3) @ packed).reshape(b, 3, 14)
            base, bk, bk2 = prod[:, :, 0:3], prod[:, :, 3:6], prod[:, :, 6:9]
            axis_w = prod[:, :, 9]
            offset = prod[:, :, 10]
            if omega is not None:
                vel = vel + _cross(omega, offset)
            pos = pos + offset
            qj = q[:, iq]
            vj = v[:, iq]
            if revolute:
                turn = axis_w * vj[:, None]
                omega = turn if omega is None else omega + turn
                sn = np.sin(qj)
                cs = 1.0 - np.cos(qj)
                if k == last:
                    tip_offset = prod[:, :, 11] + sn[:, None] * prod[:, :, 12]
                    tip_offset += cs[:, None] * prod[:, :, 13]
                else:
                    rot = base + sn[:, None, None] * bk
                    rot += cs[:, None, None] * bk2
            else:
                rot = np.ascontiguousarray(base)
                slide = axis_w * qj[:, None]
                if omega is not None:
                    vel = vel + _cross(omega, slide)
                vel = vel + axis_w * vj[:, None]
                pos = pos + slide
                if k == last:
                    tip_offset = np.ascontiguousarray(prod[:, :, 11])
        if not self._chain:  # pragma: no cover - a tip frame on the base is rejected by Robot
            return np.broadcast_to(self._frame_p, (b, 3)).copy(), np.zeros((b, 3))
        if omega is None:
            return pos + tip_offset, vel
        return pos + tip_offset, vel + _cross(omega, tip_offset)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise cross product of (B, 3) arrays (faster than np.cross for small rows)."""
    out = np.empty_like(a)
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    np.subtract(a1 * b2, a2 * b1, out=out[:, 0])
    np.subtract(a2 * b0, a0 * b2, out=out[:, 1])
    np.subtract(a0 * b1, a1 * b0, out=out[:, 2])
    return out
