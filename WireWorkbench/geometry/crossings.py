"""Crossings of planar contours (Miguel et al. 2016, section 4.1).

Two contours on different planes can only meet on the line where the planes
meet.  Each contour crosses the other's plane at a few points of that line;
a crossing is a point that both contours reach there (within a tolerance).
The crossing point x_c becomes a vertex of both polylines, so the contact
model of section 4.1 sees it as point r of one and point s of the other.
A point where one contour reaches the line and the other passes near without
meeting it is a touch: reported, not counted.
"""
import math

import numpy as np

from ..errors import WireWBError
from ..limits import MAX_POINTS
from .polyline import MIN_SPACING, distance_to_polyline, length, resample
from .vectors import diagonal
from .structure import Contour, Crossing, Structure


def plane_crossings(contour, plane):
    """Points where a contour passes through a plane: (edge index, fraction, point) arrays."""
    points = contour.points
    d = plane.signed_distance(points, snap_size=diagonal(points))   # placements carry float noise
    n = len(points)
    starts = np.arange(n if contour.closed else n - 1)
    ends = (starts + 1) % n
    da, db = d[starts], d[ends]
    # count a vertex on the plane once, as the start of its outgoing edge
    hit = ((da < 0) & (db > 0)) | ((da > 0) & (db < 0)) | (da == 0)
    idx = starts[hit]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(da[hit] == 0, 0.0, da[hit] / (da[hit] - db[hit]))
    if not contour.closed and d[-1] == 0:   # the last vertex starts no edge
        idx, t = np.append(idx, n - 2), np.append(t, 1.0)
    p = points[idx] + t[:, None] * (points[(idx + 1) % n] - points[idx])
    return idx, t, p


def find_crossings(contours, tolerance, touch_tolerance=None):
    """All crossings between contours on different planes.

    Returns (crossings as (a, b, point, (edge_a, t_a), (edge_b, t_b)), touches
    as dicts).
    """
    touch_tolerance = touch_tolerance if touch_tolerance is not None else 10.0 * tolerance
    found, touches = [], []
    for i, ca in enumerate(contours):
        for cb in contours[i + 1:]:
            if ca.plane.is_parallel(cb.plane):
                continue  # parallel planes: loops of one plane never cross each other
            ia, ta, qa = plane_crossings(ca, cb.plane)
            ib, tb, qb = plane_crossings(cb, ca.plane)
            matched_b = set()
            for k in range(len(qa)):
                gaps = np.linalg.norm(qb - qa[k], axis=1) if len(qb) else np.array([])
                best = int(np.argmin(gaps)) if len(gaps) else -1
                if best >= 0 and gaps[best] <= tolerance and best not in matched_b:
                    matched_b.add(best)
                    found.append((ca.id, cb.id, 0.5 * (qa[k] + qb[best]),
                                  (int(ia[k]), float(ta[k])), (int(ib[best]), float(tb[best]))))
                else:
                    _note_touch(touches, ca, cb, qa[k], touch_tolerance)
            for k in range(len(qb)):
                if k not in matched_b:
                    _note_touch(touches, cb, ca, qb[k], touch_tolerance)
    return found, touches


def _note_touch(touches, reaching, other, point, touch_tolerance):
    gap = float(distance_to_polyline(point[None], other.points, other.closed)[0])
    if gap <= touch_tolerance:
        touches.append({"contours": sorted([reaching.id, other.id]), "point": point.tolist(),
                        "gap": gap})


def _insert_vertices(contour, inserts, snap):
    """Insert crossing points as vertices; inserts: (edge, t, point, key).

    A crossing within `snap` of an existing vertex moves that vertex onto it
    instead of adding a sliver edge.  Returns (new points, key -> vertex index).
    """
    points = contour.points
    n = len(points)
    on_vertex, on_edge = {}, {}
    for edge, t, point, key in inserts:
        following = (edge + 1) % n
        if np.linalg.norm(point - points[edge]) <= snap:
            on_vertex.setdefault(edge, []).append((point, key))
        elif np.linalg.norm(point - points[following]) <= snap:
            on_vertex.setdefault(following, []).append((point, key))
        else:
            on_edge.setdefault(edge, []).append((t, point, key))
    out, index_of = [], {}
    for i in range(n):
        out.append(points[i].copy())
        for point, key in on_vertex.get(i, []):
            out[-1] = point.copy()
            index_of[key] = len(out) - 1
        for t, point, key in sorted(on_edge.get(i, []), key=lambda item: item[0]):
            out.append(point.copy())
            index_of[key] = len(out) - 1
    return np.array(out), index_of


def build_structure(contours, tolerance, touch_tolerance=None):
    """Contours with every crossing inserted as a vertex of both, and the Crossing list."""
    ids = [c.id for c in contours]
    if len(set(ids)) != len(ids):
        raise WireWBError("contour ids must be unique, got %s" % ids)
    found, touches = find_crossings(contours, tolerance, touch_tolerance)
    inserts = {c.id: [] for c in contours}
    for key, (a, b, point, (ea, ta), (eb, tb)) in enumerate(found):
        inserts[a].append((ea, ta, point, key))
        inserts[b].append((eb, tb, point, key))
    vertex = {}
    new_contours = []
    for contour in contours:
        pts, index_of = _insert_vertices(contour, inserts[contour.id], snap=1e-9 * _size(contours))
        for key, idx in index_of.items():
            vertex[(contour.id, key)] = idx
        new_contours.append(Contour(contour.id, contour.plane, pts, contour.closed, contour.name))
    planes = {c.id: c.plane for c in contours}
    index = _ranks_along_common_lines(found, planes)
    crossings = [Crossing((a, b), point, (vertex[(a, key)], vertex[(b, key)]), index[key])
                 for key, (a, b, point, _, _) in enumerate(found)]
    return Structure(new_contours, sorted(crossings, key=lambda c: (c.contours, c.index)), touches)


def _ranks_along_common_lines(found, planes):
    """Each crossing's rank among its pair's crossings along n_a x n_b (Crossing.index)."""
    ranks = {}
    by_pair = {}
    for key, (a, b, point, _, _) in enumerate(found):
        by_pair.setdefault((a, b), []).append((key, point))
    for (a, b), members in by_pair.items():
        direction = np.cross(planes[a].normal, planes[b].normal)
        for rank, (key, _) in enumerate(sorted(members, key=lambda m: float(m[1] @ direction))):
            ranks[key] = rank
    return ranks


def _size(contours):
    return max(diagonal(np.vstack([c.points for c in contours])), 1.0)


def check_spacing(spacing):
    if not math.isfinite(spacing) or spacing < MIN_SPACING:
        raise WireWBError("point spacing must be a number of at least %g mm, got %g mm" % (MIN_SPACING, spacing))


def check_point_count(contours, spacing):
    count = sum(length(c.points, c.closed) for c in contours) / spacing
    if count > MAX_POINTS:
        raise WireWBError("a point every %g mm makes %.3g points, more than the %d allowed; use a "
                          "coarser spacing" % (spacing, count, MAX_POINTS))


def resample_contour(structure, contour_id, spacing):
    """One contour of a structure resampled to `spacing` mm, its crossing points kept as
    exact vertices: (points, {crossing id: new vertex index})."""
    check_spacing(spacing)
    contour = structure.contour(contour_id)
    check_point_count([contour], spacing)
    kept = [(c.id, c.vertices[side]) for c in structure.crossings for side in (0, 1)
            if c.contours[side] == contour_id]
    points, indices = resample(contour.points, contour.closed, spacing, [vertex for _, vertex in kept])
    return points, {crossing: index for (crossing, _), index in zip(kept, indices)}


def resample_structure(structure, spacing):
    """Resample every contour to `spacing` mm, crossing points kept as exact vertices."""
    check_spacing(spacing)
    check_point_count(structure.contours, spacing)
    contours, vertex_of = [], {}
    for contour in structure.contours:
        points, vertices = resample_contour(structure, contour.id, spacing)
        vertex_of[contour.id] = vertices
        contours.append(Contour(contour.id, contour.plane, points, contour.closed, contour.name))
    crossings = [Crossing(c.contours, c.point, (vertex_of[c.contours[0]][c.id], vertex_of[c.contours[1]][c.id]),
                          c.index) for c in structure.crossings]
    return Structure(contours, crossings, structure.touches)
