"""Line and arc bending segments and their fitting errors (Tune-It, section 4 and Appendix C).

Every primitive here has its end points on input vertices, so consecutive
segments of a chain share end points exactly (G0 by construction):

- a *line* is the chord p_a -> p_b;
- a *G1 arc* starts at p_a tangent to a given direction (the preceding line's)
  and ends at p_b: start point, start tangent and end point fix the circle
  (also in 3D: its plane is spanned by the tangent and the chord);
- a *free arc* is the circle through p_a, a middle vertex and p_b, used only by
  the paper's unconstrained labeling (the baseline), which ignores G1.

The fitting error E of a segment over the input vertices it traverses is the
paper's "largest distance from the fitted segment to the traversed input",
measured along the input's edges, not only at its vertices:

- for a line, the largest distance of the interior vertices to the chord
  (the distance to a segment is convex, so no point of the input polyline
  between them is farther);
- for an arc, the largest over the input edges of edge_errors: its vertices'
  distances to the circle and, where the edge passes inside the circle, its
  least distance from the centre (the arc bulges farther from the edge there
  than from either end).  Exact for planar wires, at least the true distance
  in 3D.  An arc whose vertices do not advance monotonically along it, by
  less than half a turn per edge, gets an infinite error (it loops, or an
  edge spans half its circle).

All functions are vectorised over many end vertices at once: ``ends`` is an
index array, and the result has one row per end vertex.
"""
import numpy as np

from ..geometry.polyline import fan_distances
from ..geometry.vectors import cross

TINY = 1e-12


def _unit(vectors):
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return vectors / np.maximum(norms, TINY)


def line_errors(points, start, ends):
    """Fitting errors and interior distances of the chords p_start -> p_e for e in ends.

    Returns (errors (J,), distances (J, W)) where W = max(ends) - start - 1 and
    distances[j, m] is the distance of vertex start+1+m to chord j, zero for
    vertices beyond that chord's end.
    """
    width = int(ends.max()) - start - 1
    if width <= 0:
        return np.zeros(len(ends)), np.zeros((len(ends), 0))
    dist = fan_distances(points[start], points[start + 1:start + 1 + width], points[ends])
    inside = np.arange(width)[None, :] < (ends - start - 1)[:, None]
    dist = np.where(inside, dist, 0.0)
    return dist.max(axis=1), dist


class Arcs:
    """A batch of circular arcs: centre, radius, axis w (the arc turns its
    heading counter-clockwise about w), start point, start tangent t, inward
    normal n (t, n, w right-handed), sweep angle in radians."""

    def __init__(self, centre, radius, axis, start, tangent, inward, sweep):
        self.centre, self.radius, self.axis = centre, radius, axis
        self.start, self.tangent, self.inward, self.sweep = start, tangent, inward, sweep

    def _coordinates(self, points):
        """Coordinates (J, M) of points in each arc's frame about its centre:
        along the start radius, along the start tangent, along the axis (one
        matrix product each, no (J, M, 3) temporaries)."""
        def along(direction):
            plane = np.einsum("jk,jk->j", direction, self.centre)[:, None]
            if points.ndim == 3:   # each arc its own points (J, M, 3)
                return np.einsum("jk,jmk->jm", direction, points) - plane
            return direction @ points.T - plane
        return along(-self.inward), along(self.tangent), along(self.axis)

    @staticmethod
    def _angles(first, second):
        return np.mod(np.arctan2(second, first), 2 * np.pi)

    def circle_distance_and_angle(self, points):
        """Distances (J, M) of points (M, 3) to each full circle, and their
        angular positions about each centre from the start, in [0, 2 pi): the
        distance to the arc wherever the angle is within the sweep."""
        first, second, height = self._coordinates(points)
        return np.hypot(height, np.hypot(first, second) - self.radius[:, None]), \
            self._angles(first, second), (first, second, height)

    def distance_and_angle(self, points):
        """Distances (J, M) of points (M, 3) to each arc (not the full circle),
        and their angular positions about each centre from the start, in [0, 2 pi)."""
        on_circle, angles, (first, second, height) = self.circle_distance_and_angle(points)
        radius = self.radius[:, None]
        height2 = height * height
        to_start2 = (first - radius) ** 2 + second ** 2 + height2
        to_end2 = ((first - radius * np.cos(self.sweep)[:, None]) ** 2
                   + (second - radius * np.sin(self.sweep)[:, None]) ** 2 + height2)
        beyond = np.sqrt(np.minimum(to_start2, to_end2))
        return np.where(angles <= self.sweep[:, None], on_circle, beyond), angles

    def distance(self, points):
        return self.distance_and_angle(points)[0]

    def tangent_at(self, angle):
        return np.cos(angle)[:, None] * self.tangent + np.sin(angle)[:, None] * self.inward


def g1_arcs(start_point, tangent, end_points):
    """Arcs starting at start_point ((3,) or one per end, (J, 3)) along the
    unit tangent ((3,) or one per end) and ending at each end point.  Returns (arcs, valid): end points on
    the tangent line have no such circle (valid False; placeholder fields)."""
    count = len(end_points)
    tangents = np.broadcast_to(tangent, (count, 3)).copy()
    chord = end_points - start_point
    normal = chord - np.einsum("ij,ij->i", chord, tangents)[:, None] * tangents
    offset = np.linalg.norm(normal, axis=1)
    valid = offset > 1e-9 * np.maximum(np.linalg.norm(chord, axis=1), TINY)
    offset = np.where(valid, offset, 1.0)
    inward = normal / offset[:, None]
    radius = np.einsum("ij,ij->i", chord, chord) / (2.0 * offset)
    centre = start_point + radius[:, None] * inward
    axis = cross(tangents, inward)
    arcs = Arcs(centre, radius, axis, np.broadcast_to(start_point, (count, 3)).copy(), tangents,
                inward, np.zeros(count))
    arcs.sweep = _own_angles(arcs, end_points)
    return arcs, valid & (arcs.sweep > 1e-9)


def _own_angles(arcs, end_points):
    """Angle of each arc's own end point (row j: end_points[j])."""
    rel = end_points - arcs.centre
    return np.mod(np.arctan2(np.einsum("ij,ij->i", rel, arcs.tangent),
                             -np.einsum("ij,ij->i", rel, arcs.inward)), 2 * np.pi)


def three_point_arcs(starts, middles, ends):
    """Arcs through start, middle and end (each (J, 3)), travelling start -> middle -> end.
    Returns (arcs, valid); collinear triples are not valid."""
    a, b = middles - starts, ends - starts
    axis_raw = cross(a, b)
    area2 = np.einsum("ij,ij->i", axis_raw, axis_raw)
    valid = area2 > 1e-18 * np.maximum(np.einsum("ij,ij->i", b, b), TINY) ** 2
    area2 = np.where(valid, area2, 1.0)
    # circumcentre relative to start: (|a|^2 b x (a x b) + |b|^2 (a x b) x a) / (2 |a x b|^2)
    centre_rel = (np.einsum("ij,ij->i", a, a)[:, None] * cross(b, axis_raw)
                  + np.einsum("ij,ij->i", b, b)[:, None] * cross(axis_raw, a)) / (2 * area2[:, None])
    centre = starts + centre_rel
    radius = np.linalg.norm(centre_rel, axis=1)
    axis = _unit(axis_raw)
    inward = _unit(centre_rel)
    tangent = cross(axis, -inward)
    arcs = Arcs(centre, radius, axis, starts.copy(), tangent, inward, np.zeros(len(starts)))
    arcs.sweep = _own_angles(arcs, ends)
    return arcs, valid


def arc_errors(points, start, ends, arcs):
    """Fitting errors (J,) and interior vertex distances (J, W) of arcs from
    vertex ``start`` (one for all, or one per arc) to each vertex of ``ends``
    (see the module docstring)."""
    width = int((ends - start).max())
    if np.ndim(start) == 0:
        span = points[start:start + width + 1]       # vertices start .. max(end)
    else:                                            # each arc's from its start, (J, W + 1, 3)
        span = points[np.minimum(np.asarray(start)[:, None] + np.arange(width + 1), len(points) - 1)]
    # the interior vertices of an arc that advances monotonically lie within
    # its sweep, where the distance to the arc is the distance to its circle;
    # any other arc's error is infinite
    dist, angles, (first, second, height) = arcs.circle_distance_and_angle(span)
    offsets = np.arange(width + 1)[None, :]
    last = (ends - start)[:, None]
    # the end vertex sits at the sweep exactly (it defines it)
    angles = np.where(offsets == last, arcs.sweep[:, None], angles)
    angles[:, 0] = 0.0
    step = np.diff(angles, axis=1)                   # angle swept over each input edge
    edge_inside = offsets[:, 1:] <= last
    monotone = np.all(((step > 0) & (step < np.pi)) | ~edge_inside, axis=1)
    vertices = (first, second, height, dist)
    along_edges = edge_errors([v[:, :-1] for v in vertices], [v[:, 1:] for v in vertices], arcs.radius[:, None])
    along_edges = np.where(edge_inside, along_edges, 0.0)
    interior = (offsets > 0) & (offsets < last)
    dist = np.where(interior, dist, 0.0)
    errors = np.maximum(dist.max(axis=1), along_edges.max(axis=1))
    errors = np.where(monotone, errors, np.inf)
    return errors, dist[:, 1:]


def edge_errors(starts, ends, radius):
    """The largest distance from an arc of circle ``radius`` to each input edge, over the part of
    the arc between the angles of the edge's ends (less than pi apart), from the coordinates of
    the edges' start and end vertices about the centre: ``starts`` and ``ends`` are each (first,
    second in the circle's plane, height off it, distance to the circle), arrays of one shape.

    The arc point at the angle of an edge point s(t) (t in 0 .. 1) is at most
    f(t) = sqrt((R - g(t))^2 + h(t)^2) from it, with g(t) the in-plane distance of s(t) from the
    centre (convex in t) and h(t) its height (linear).  Where g(t) >= R, f(t) is at most the
    larger end distance ((g - R)_+^2 and h^2 are convex: each at most its linear interpolation,
    and (g - R)_+ at most |g - R| at the ends).  Where g(t) < R
    it is at most sqrt((R - m)^2 + h_max^2), m the least g on the edge (attained in the plane),
    and also at most the larger end distance plus the gap between g and its chord, which is at
    most L^2 / (8 m) for an in-plane edge length L (g'' <= L^2 / m).  The smaller of the two
    bounds beside the end distances: exact for planar wires, at least f in 3D."""
    (first_a, second_a, height_a, dist_a), (first_b, second_b, height_b, dist_b) = starts, ends
    run, rise = first_b - first_a, second_b - second_a
    length2 = run * run + rise * rise
    toward = first_a * run + second_a * rise   # < 0 < toward + length2: the foot inside the edge
    cross = first_a * second_b - second_a * first_b
    least2 = np.where((toward < 0) & (toward + length2 > 0), cross * cross / np.maximum(length2, TINY * TINY),
                      np.minimum(first_a * first_a + second_a * second_a, first_b * first_b + second_b * second_b))
    least = np.sqrt(least2)
    farther = np.maximum(dist_a, dist_b)
    deepest = np.sqrt((radius - least) ** 2 + np.maximum(height_a * height_a, height_b * height_b))
    with np.errstate(divide="ignore", invalid="ignore"):   # least 0: bowed inf or nan, fmin takes deepest
        bowed = farther + length2 / (8.0 * least)
    return np.where(least < radius, np.maximum(farther, np.fmin(deepest, bowed)), farther)
