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
:class:`TipGap` call about 1.5 µs. The single-robot hot path gets the same numbers from the
native back end (:meth:`impactpb.sim.native.NativeRK4.step_gap`: the same Pinocchio calls
and plane arithmetic in C++, right after the step, tested bitwise equal).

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

__all__ = ["BatchTipGap", "TipGap", "plane_coefficients"]

FloatArray = NDArray[np.float64]

_LWA = pin.LOCAL_WORLD_ALIGNED


def plane_coefficients(surface: Surface) -> tuple[float, float, float, float] | None:
    """``(n0, n1, n2, c)`` with ``f(x) = n·x + c`` for a :class:`Plane`, else None.

    Shared by :class:`TipGap` and the native back end, so both evaluate a plane with the
    same numbers in the same order.
    """
    if not isinstance(surface, Plane):
        return None
    n = np.asarray(surface.normal_vector, dtype=np.float64)
    c = -float(n @ np.asarray(surface.point, dtype=np.float64))
    return (float(n[0]), float(n[1]), float(n[2]), c)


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
        self._plane = plane_coefficients(surface)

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
        # Per joint constants: A a (the axis in the parent frame) and A K, A K² (K: skew of
        # the axis, A: placement rotation) for Rodrigues R_j(q) = I + sin q K + (1 − cos q) K²,
        # and for the tip the columns [A p_f | A K p_f | A K² p_f] (p_f: tip offset in the
        # last joint's frame), so the last rotation is never formed.
        consts = []
        for r_pl, _, _, axis, skew, _ in chain:
            ak = r_pl @ skew
            ak2 = ak @ skew
            pf = self._frame_p
            consts.append((r_pl @ axis, ak, ak2, np.stack([r_pl @ pf, ak @ pf, ak2 @ pf], axis=1)))
        self._consts = consts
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
        # The parent's world rotation R is kept as (B, 3, 3); products with a constant matrix
        # on the right are one BLAS call on the (3B, 3) reshape. The first joint (R = I) uses
        # the constants directly and the last one only needs the tip offset.
        rot: FloatArray | None = None  # None: identity (the fixed base)
        pos = np.zeros((b, 3))
        vel = np.zeros((b, 3))
        omega: FloatArray | None = None  # None: zero (the base does not move)
        last = len(self._chain) - 1
        tip_offset: FloatArray = np.broadcast_to(self._frame_p, (b, 3))
        for k, ((r_pl, p_pl, iq, _, skew, revolute), (a_axis, ak, ak2, tip_cols)) in enumerate(
            zip(self._chain, self._consts, strict=True)
        ):
            qj = q[:, iq]
            vj = v[:, iq]
            if rot is None:
                offset: FloatArray = np.broadcast_to(p_pl, (b, 3))
                axis_w: FloatArray = np.broadcast_to(a_axis, (b, 3))
            else:
                flat = rot.reshape(3 * b, 3)
                offset = (flat @ p_pl).reshape(b, 3)
                axis_w = (flat @ a_axis).reshape(b, 3)
            if omega is not None:
                vel = vel + _cross(omega, offset)
            pos = pos + offset
            if not revolute:
                slide = axis_w * qj[:, None]
                if omega is not None:
                    vel = vel + _cross(omega, slide)
                vel = vel + axis_w * vj[:, None]
                pos = pos + slide
                if rot is not None:
                    rot = (rot.reshape(3 * b, 3) @ r_pl).reshape(b, 3, 3)
                else:
                    rot = np.broadcast_to(r_pl, (b, 3, 3))
                if k == last:
                    tip_offset = (rot.reshape(3 * b, 3) @ self._frame_p).reshape(b, 3)
                continue
            turn = axis_w * vj[:, None]
            omega = turn if omega is None else omega + turn
            sn = np.sin(qj)
            cs = 1.0 - np.cos(qj)
            if k == last:
                if rot is None:
                    cols = np.broadcast_to(tip_cols, (b, 3, 3))
                else:
                    cols = (rot.reshape(3 * b, 3) @ tip_cols).reshape(b, 3, 3)
                tip_offset = cols[:, :, 0] + sn[:, None] * cols[:, :, 1]
                tip_offset += cs[:, None] * cols[:, :, 2]
                continue
            if rot is None:
                new_rot = r_pl + sn[:, None, None] * ak
                new_rot += cs[:, None, None] * ak2
            else:
                flat = rot.reshape(3 * b, 3)
                new_rot = (flat @ r_pl).reshape(b, 3, 3)
                new_rot += sn[:, None, None] * (flat @ ak).reshape(b, 3, 3)
                new_rot += cs[:, None, None] * (flat @ ak2).reshape(b, 3, 3)
            rot = new_rot
        if omega is None:
            return pos + tip_offset, vel.copy()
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
