"""Small vector helpers shared by every pure module."""
import math

import numpy as np


def rotation_matrix(axis, angle_rad):
    """Rotation about a unit axis by an angle (Rodrigues' formula)."""
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle_rad) * k + (1 - math.cos(angle_rad)) * (k @ k)


def diagonal(points):
    """Length of the diagonal of the points' axis-aligned bounding box."""
    points = np.asarray(points, dtype=float)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def format_vector(vector):
    return "(%s)" % ", ".join("%.4g" % v for v in vector)


def cross(a, b):
    """a x b for 3-vectors or stacks of them along the last axis, broadcast as numpy does;
    np.cross's axis handling costs ten times the product on the contact model's small arrays."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape == b.shape == (3,):     # most calls: one pair, where even np.stack is the cost
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)
