"""The direction an assembly step is drawn from, and the orthographic projection.

A step page must show the new wire well: among directions on the upper half of a
Fibonacci sphere (the person looks at the sculpture on the bench, from above) we pick
the one that maximizes

    score(d) = A_new(d) / max A_new  *  (1 - overlap_new(d))  *  sqrt(min_i A_i(d) / max A_i)

A(d) is the area of the convex hull of a wire's projection (a planar wire seen edge-on
has none); overlap_new is the fraction of the new wire's points that fall within 2 % of
the drawing's size of another wire's projection (hidden or confusable); the last factor
keeps every wire already placed readable: none of them edge-on.  The cover uses the same
score with every wire as "new".
"""
import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..geometry import polyline

CANDIDATES = 160
OVERLAP_FRACTION = 0.02


def view_basis(direction):
    """(right, up, toward_viewer) for an eye on the side of `direction`, z kept upright."""
    toward = np.asarray(direction, dtype=float)
    toward = toward / np.linalg.norm(toward)
    reference = np.array([0.0, 0.0, 1.0]) if abs(toward[2]) < 0.95 else np.array([0.0, 1.0, 0.0])
    up = reference - (reference @ toward) * toward
    up /= np.linalg.norm(up)
    right = np.cross(up, toward)
    return right, up, toward


def project(points, direction):
    right, up, _ = view_basis(direction)
    points = np.asarray(points, dtype=float)
    return np.column_stack([points @ right, points @ up])


def candidate_directions(count=CANDIDATES):
    """Upper-hemisphere Fibonacci directions (z >= 0), quasi-uniform."""
    k = np.arange(count) + 0.5
    z = k / count
    phi = k * math.pi * (3 - math.sqrt(5))
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def hull_area(points2d):
    try:
        return float(ConvexHull(points2d).volume)
    except (QhullError, ValueError):
        return 0.0


def _overlap(new2d, others2d, closed_flags, tolerance):
    if not others2d:
        return 0.0
    near = np.zeros(len(new2d), dtype=bool)
    for points, closed in zip(others2d, closed_flags):
        near |= polyline.distance_to_polyline(new2d, points, closed) < tolerance
    return float(near.mean())


def best_direction(new_wires, other_wires):
    """The candidate direction of the best score (see the module docstring).

    new_wires, other_wires: lists of (points (n, 3), closed).
    """
    directions = candidate_directions()
    new_areas = np.array([[hull_area(project(p, d)) for p, _ in new_wires] for d in directions])
    other_areas = (np.array([[hull_area(project(p, d)) for p, _ in other_wires] for d in directions])
                   if other_wires else np.ones((len(directions), 1)))
    new_ratio = new_areas.sum(axis=1) / max(new_areas.sum(axis=1).max(), 1e-12)
    other_ratio = (other_areas / np.maximum(other_areas.max(axis=0), 1e-12)).min(axis=1)
    everything = np.vstack([p for p, _ in new_wires + other_wires])
    scores = new_ratio * np.sqrt(other_ratio)
    best, best_score = directions[int(np.argmax(scores))], -1.0
    for index in np.argsort(-scores)[:12]:   # the overlap test only for the best few by area
        d = directions[index]
        tolerance = OVERLAP_FRACTION * np.ptp(project(everything, d), axis=0).max()
        overlaps = []
        for k, (points, _) in enumerate(new_wires):
            rest = [w for j, w in enumerate(new_wires) if j != k] + other_wires
            overlaps.append(_overlap(project(points, d), [project(p, d) for p, _ in rest],
                                     [c for _, c in rest], tolerance))
        score = scores[index] * (1 - float(np.mean(overlaps)))
        if score > best_score:
            best, best_score = d, score
    return best
