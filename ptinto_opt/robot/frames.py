"""Frames and rotations in numpy (PTINTO.md sections 2 and 7).

B's columns are the local axes Lx, Ly, Lz in world coordinates: R = Ol + B r. Rotations
are (..., 3, 3) arrays, quaternions (w, x, y, z) as the trajectory CSV stores them, and
roll, pitch, yaw compose as ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (as
``pinocchio.rpy.rpyToMatrix`` and :func:`ptinto_opt.planners.optimiser.symbolic.rot_rpy`).
"""

from __future__ import annotations

import math

import numpy as np


def _transform(origin, rot, points, inverse: bool) -> np.ndarray:
    """R = Ol + B r, or with ``inverse`` r = B^T (R - Ol), each shape in numpy's fastest
    form: one matrix product where one B serves every point, an einsum over the (B, point)
    pairs for one point per pose, and a matrix product per pose of its points otherwise."""
    rot = np.asarray(rot, dtype=float)
    points = np.asarray(points, dtype=float)
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    if rot.ndim == 2:
        origin = origin.reshape(origin.shape[:-1] + (1,) * (points.ndim - origin.ndim) + (3,))
        return (points - origin) @ rot if inverse else origin + points @ rot.T
    if (points.ndim == 3 and rot.ndim == 3 and origin.ndim == 2
            and len(points) == len(rot) == len(origin)):
        # N poses with k points each (the checker's case): the general path's products,
        # without its shape bookkeeping.
        origin = origin[:, None, :]
        if inverse:
            return (points - origin) @ rot
        return origin + points @ np.swapaxes(rot, -1, -2)
    lead = np.broadcast_shapes(origin.shape[:-1], rot.shape[:-2])
    if points.ndim - 1 <= len(lead):
        if inverse:
            return np.einsum("...ji,...j->...i", rot, points - origin)
        return origin + np.einsum("...ij,...j->...i", rot, points)
    # The points of each pose as the rows of one matrix, times B^T (times B for r).
    lead = np.broadcast_shapes(lead, points.shape[:len(lead)])
    axes = points.shape[len(lead):-1]
    origin = origin.reshape(origin.shape[:-1] + (1,) * len(axes) + (3,))
    rot = np.broadcast_to(rot if inverse else np.swapaxes(rot, -1, -2), lead + (3, 3))
    if inverse:
        points = points - origin
    rows = np.broadcast_to(points, lead + axes + (3,)).reshape(lead + (math.prod(axes), 3))
    out = (rows @ rot).reshape(lead + axes + (3,))
    return out if inverse else origin + out


def to_world(origin, rot, local) -> np.ndarray:
    """World points R = Ol + B r from local points r.

    ``origin`` Ol (..., 3) or None (directions: R = B r), ``rot`` B (..., 3, 3), ``local``
    (..., k..., 3): the leading axes of the pose first, then any axes of points per pose,
    e.g. (N, 3) bodies, (N, 3, 3) B and (N, 6, 3) feet.
    """
    return _transform(origin, rot, local, inverse=False)


def to_local(origin, rot, world) -> np.ndarray:
    """Local points r = B^T (R - Ol) from world points R (shapes as :func:`to_world`)."""
    return _transform(origin, rot, world, inverse=True)


def _rot(c: np.ndarray, s: np.ndarray, axis: int) -> np.ndarray:
    out = np.zeros(c.shape + (3, 3))
    i, j = [k for k in range(3) if k != axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rot_x(angle) -> np.ndarray:
    """Rotation by ``angle`` [rad] about x, (..., 3, 3)."""
    a = np.asarray(angle, dtype=float)
    return _rot(np.cos(a), np.sin(a), 0)


def rot_y(angle) -> np.ndarray:
    """Rotation by ``angle`` [rad] about y, (..., 3, 3)."""
    a = np.asarray(angle, dtype=float)
    return _rot(np.cos(a), -np.sin(a), 1)  # (x, z) entry +sin: x turns towards -z


def rot_z(angle) -> np.ndarray:
    """Rotation by ``angle`` [rad] about z, (..., 3, 3)."""
    a = np.asarray(angle, dtype=float)
    return _rot(np.cos(a), np.sin(a), 2)


def rot_rpy(roll, pitch, yaw=0.0) -> np.ndarray:
    """``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` [rad], (..., 3, 3), the entries spelled out as in
    :func:`ptinto_opt.planners.optimiser.symbolic.rot_rpy`."""
    if isinstance(roll, float) and isinstance(pitch, float) and isinstance(yaw, float):
        # One pose (a Knot's B), in Python floats.
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                         [-sp, cp * sr, cp * cr]])
    roll, pitch, yaw = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                             for a in (roll, pitch, yaw)))
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
                     np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
                     np.stack([-sp, cp * sr, cp * cr], -1)], -2)


def rpy_from_rot(rot) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of rotations, (..., 3): pitch in [-pi/2, pi/2], as
    ``pinocchio.rpy.matrixToRpy``; at pitch +-pi/2 the roll is 0."""
    r = np.asarray(rot, dtype=float)
    cos_p = np.hypot(r[..., 0, 0], r[..., 1, 0])
    pitch = np.arctan2(-r[..., 2, 0], cos_p)
    locked = cos_p < 1e-12
    roll = np.where(locked, 0.0, np.arctan2(r[..., 2, 1], r[..., 2, 2]))
    yaw = np.where(locked, np.arctan2(-r[..., 0, 1], r[..., 1, 1]),
                   np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    return np.stack([roll, pitch, yaw], axis=-1)


def heading(rot) -> np.ndarray:
    """Heading psi [rad] in (-pi, pi]: the angle of Lx's horizontal projection from +X,
    counter-clockwise positive (PTINTO.md section 7), (...,)."""
    r = np.asarray(rot, dtype=float)
    psi = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.where(psi <= -np.pi, np.pi, psi)


def quat_from_rot(rot) -> np.ndarray:
    """Unit quaternions (w, x, y, z) with w >= 0 from rotation matrices, (..., 4).

    Per matrix the largest of 4w^2, 4x^2, 4y^2, 4z^2 (w when trace > 0, else the largest
    diagonal entry) gives the first component, the others follow from B's off-diagonal sums
    and differences.
    """
    r = np.asarray(rot, dtype=float)
    m = r.reshape(-1, 3, 3)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    q = np.empty((len(m), 4))
    use_w = tr > 0
    if use_w.any():
        a = m[use_w]
        s = 2.0 * np.sqrt(tr[use_w] + 1.0)
        q[use_w] = np.stack([0.25 * s, (a[:, 2, 1] - a[:, 1, 2]) / s,
                             (a[:, 0, 2] - a[:, 2, 0]) / s, (a[:, 1, 0] - a[:, 0, 1]) / s], -1)
    diag = np.argmax(np.diagonal(m, axis1=1, axis2=2), axis=1)
    for i in range(3):
        sel = ~use_w & (diag == i)
        if not sel.any():
            continue
        j, k = (i + 1) % 3, (i + 2) % 3
        a = m[sel]
        s = 2.0 * np.sqrt(1.0 + a[:, i, i] - a[:, j, j] - a[:, k, k])
        part = np.empty((len(a), 4))
        part[:, 0] = (a[:, k, j] - a[:, j, k]) / s
        part[:, 1 + i] = 0.25 * s
        part[:, 1 + j] = (a[:, j, i] + a[:, i, j]) / s
        part[:, 1 + k] = (a[:, k, i] + a[:, i, k]) / s
        q[sel] = part
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    return q.reshape(r.shape[:-2] + (4,))


def rot_from_quat(q) -> np.ndarray:
    """Rotation matrices from quaternions (w, x, y, z), (..., 3, 3); normalises q."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ], axis=-1)
    return r.reshape(q.shape[:-1] + (3, 3))


def axis_angle_rot(axis, angle) -> np.ndarray:
    """Rodrigues: the rotation by ``angle`` [rad] about the unit ``axis`` (3,), (3, 3); for
    an array of angles, one rotation each, (..., 3, 3)."""
    k = np.asarray(axis, dtype=float)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * (kx @ kx)


def rotation_angle(a, b=None) -> np.ndarray:
    """Angle [rad] of the rotations ``a`` (..., 3, 3), or with ``b`` of the rotations from
    ``a`` to ``b`` (of a^T b, whose trace is the sum of the products a_ij b_ij), (...,)."""
    a = np.asarray(a, dtype=float)
    if b is None:
        tr = np.trace(a, axis1=-2, axis2=-1)
    else:
        tr = np.einsum("...ij,...ij->...", a, np.asarray(b, dtype=float))
    return np.arccos(np.minimum(np.maximum((tr - 1.0) / 2.0, -1.0), 1.0))  # not np.clip: slower


FRONT_BACK = np.array([-1.0, 1.0, 1.0])  # the diagonal of M, the mirror x -> -x


def mirror_x(points, length: float) -> np.ndarray:
    """Points (..., 3) mirrored front to back about x = length / 2: x -> length - x."""
    out = np.array(points, dtype=float)
    out[..., 0] = length - out[..., 0]
    return out


def mirror_rot_x(rot) -> np.ndarray:
    """The rotation of a body mirrored front to back, M B M with M = diag(-1, 1, 1), (..., 3,
    3): world and local x both flip, so the result is again a rotation (det +1)."""
    return np.asarray(rot, dtype=float) * FRONT_BACK[:, None] * FRONT_BACK[None, :]
