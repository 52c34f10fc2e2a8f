"""Frames, signs and wheel geometry of CONVENTIONS.md (the contract with users).

Global frame: ISO 8855 vehicle axes, x forward, y left, z up. ``side`` is +1 for the
left wheel and -1 for the right one; hardpoints are given for the left side and the
right side is their mirror ``y -> -y``. All functions here work in SI (m, rad) on
numpy vectors in the global frame.
"""

from __future__ import annotations

import math

import numpy as np

Z = np.array([0.0, 0.0, 1.0])
MIRROR = np.diag([1.0, -1.0, 1.0])

SIDES = {"left": 1, "right": -1}


def rotation_zyx(angles_rad) -> np.ndarray:
    """Rotation matrix from ZYX Euler angles ``[z, y, x]`` [rad]: ``Rz(z) Ry(y) Rx(x)``."""
    z, y, x = angles_rad
    cz, sz, cy, sy, cx, sx = math.cos(z), math.sin(z), math.cos(y), math.sin(y), math.cos(x), math.sin(x)
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ ry @ rx


def mirror_rotation(rotation: np.ndarray) -> np.ndarray:
    """The proper rotation of a frame mirrored through the x-z plane (``S R S``)."""
    return MIRROR @ rotation @ MIRROR


def spin_axis_from_angles(toe_rad: float, camber_rad: float, side: int) -> np.ndarray:
    """Unit spin axis ``a`` (pointing outboard) of a wheel with the given toe and camber.

    toe [rad], positive toe-in; camber [rad], positive when the top leans outboard.
    Inverse of :func:`toe` and :func:`camber`.
    """
    c, t = camber_rad, toe_rad
    return np.array([math.cos(c) * math.sin(t), side * math.cos(c) * math.cos(t), -math.sin(c)])


def toe(a: np.ndarray, side: int) -> float:
    """Toe [rad] ``atan2(a_x, s a_y)``, positive toe-in (front of wheel toward the centreline)."""
    return math.atan2(a[0], side * a[1])


def camber(a: np.ndarray) -> float:
    """Camber [rad] ``-asin(a_z)``, positive when the top of the wheel leans outboard."""
    return -math.asin(max(-1.0, min(1.0, a[2])))


def ground_normal_in_wheel_plane(a: np.ndarray) -> np.ndarray:
    """``normalize(z - (z.a) a)``: the wheel-plane direction from CP up toward WC."""
    g = Z - a[2] * a
    return g / np.linalg.norm(g)


def contact_point(wheel_centre: np.ndarray, a: np.ndarray, radius: float) -> np.ndarray:
    """Contact point ``CP = WC - R normalize(z - (z.a) a)`` [m]: lowest point of the wheel circle."""
    return wheel_centre - radius * ground_normal_in_wheel_plane(a)


def contact_point_jacobian(a: np.ndarray, radius: float) -> np.ndarray:
    """``d CP / d a`` (3x3) at fixed WC, for :func:`contact_point`."""
    g = Z - a[2] * a
    ng = np.linalg.norm(g)
    n = g / ng
    dg_da = -(np.outer(a, Z) + a[2] * np.eye(3))
    dn_dg = (np.eye(3) - np.outer(n, n)) / ng
    return -radius * dn_dg @ dg_da


def heading(a: np.ndarray, side: int) -> np.ndarray:
    """Heading ``f = s normalize(a x z)``: horizontal unit vector in the wheel plane, forward."""
    h = np.cross(a, Z)
    return side * h / np.linalg.norm(h)


def outboard_normal(a: np.ndarray) -> np.ndarray:
    """Outboard ground normal ``n_out = normalize(a - (a.z) z)``."""
    h = a - a[2] * Z
    return h / np.linalg.norm(h)
