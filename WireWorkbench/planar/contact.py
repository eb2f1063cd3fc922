"""Contact model of a planar-rod structure (Miguel et al. 2016, section 4.1).

At a crossing c of polylines i and j (point r of i, point s of j, both at x_c):

- edges e_{r-1}, e_r of i (and e_{s-1}, e_s of j) meet at x_c;
- bisector h_c = (e^_r - e^_{r-1}) / |e^_r - e^_{r-1}|, contact angle
  alpha_c = atan(|e_r x (-e_{r-1})| / (e_r . (-e_{r-1})));
- in-plane edge normals n_{c,k} = e_k x n / |e_k x n|;
- the contact pyramid of the force on i is spanned by
  B_c = {-b^(i)_{r-1}, -b^(i)_r, b^(j)_{s-1}, b^(j)_s}: each b is an edge
  normal oriented toward the other wire and turned away from its neighbour
  by alpha(mu) = atan(mu) (Coulomb friction widens the pyramid);
- M has one column per pyramid vector: the force b and torque (x_c - x_0) x b
  it applies to wire i and minus both on wire j (6 rows per wire).

Choices this module makes, which the paper leaves open:

- Edges at a crossing.  Slicing inserts x_c as a vertex on an edge, so the
  two immediate edges are collinear and carry no bisector.  The V at the
  crossing is read instead between x_c and the points one `window` of arc
  length before and after it (default 5 wire diameters, capped at half way to
  the next crossing of that contour, since crossing points never move, and
  at a quarter of a closed contour's length).
  The same window is what layering.py rotates to realize a pyramid.
  With window None the V is the paper's own: the two edges incident to x_c
  (``incident_model``), which is what a wire's real shape offers at the contact.
- Which wire is on top.  The wires touch along the planes' intersection line;
  its direction t is oriented away from the structure's centroid, and the
  wire on top is the one on the +t side (the outer wire).  Configuration
  "b-over-a" puts contour b outside contour a, "a-over-b" the opposite, and
  "null" makes the crossing inactive (no columns).
- Torque reference x_0: the centroid of all contour points.  Inside, lengths
  are metres (units.mm_to_m); forces are per unit coefficient a (newtons).
- Realized pyramids.  Each configuration asks for bisectors along the
  intersection line (eq. (2)'s optimum): the lower wire's V opens toward the
  upper wire (h = +t) and the upper wire's toward the lower one (h = -t),
  keeping each wire's contact angle.  The pyramid of that realized geometry
  is what the stability tests use; the pyramid of "a-over-b" is the
  negative of "b-over-a".
"""
from dataclasses import dataclass

import functools
import math

import numpy as np

from ..errors import WireWBError
from ..geometry import polyline
from ..geometry.vectors import cross
from ..units import mm_to_m

CONFIGURATIONS = ("null", "a-over-b", "b-over-a")
SIGN_OF_CONFIGURATION = {"null": 0, "a-over-b": -1, "b-over-a": 1}
CONFIGURATION_OF_SIGN = {sign: name for name, sign in SIGN_OF_CONFIGURATION.items()}
WINDOW_DIAMETERS = 5.0      # default V window, in wire diameters
STRAIGHT_TOLERANCE = 1e-9   # |e^_r - e^_{r-1}| below this: no bisector, the wire is straight


def friction_widening(mu):
    """alpha(mu): how far Coulomb friction f_t <= mu f_n turns a pyramid vector (rad)."""
    if not (math.isfinite(mu) and mu >= 0):
        raise WireWBError("the friction coefficient must be a non-negative number, got %g" % mu)
    return float(np.arctan(mu))


def _unit(vector):
    return vector / np.linalg.norm(vector)


def rotate_in_plane(vector, normal, angle):
    """Turn an in-plane vector about the plane normal by angle (right hand)."""
    return vector * np.cos(angle) + cross(normal, vector) * np.sin(angle)


def bisector_and_angle(edge_before, edge_after):
    """(h_c or None when straight, alpha_c) of section 4.1 for edges e_{r-1}, e_r."""
    before, after = _unit(edge_before), _unit(edge_after)
    turn = after - before
    alpha = float(np.arctan2(np.linalg.norm(cross(after, -before)), np.dot(after, -before)))
    if np.linalg.norm(turn) < STRAIGHT_TOLERANCE:
        return None, alpha
    return turn / np.linalg.norm(turn), alpha


def in_plane_normal(edge, plane_normal):
    """n_{c,k} = e_k x n / |e_k x n|."""
    return _unit(cross(edge, plane_normal))


def pyramid_side(edge_before, edge_after, plane_normal, toward, widening):
    """The two vectors b_{k-1}, b_k one wire contributes: edge normals toward the other wire,
    each turned away from the other one by the friction widening."""
    normals = [in_plane_normal(e, plane_normal) for e in (edge_before, edge_after)]
    normals = [n if np.dot(n, toward) >= 0 else -n for n in normals]
    spread = np.dot(cross(normals[0], normals[1]), plane_normal)
    # turning directions: away from each other; a straight wire fans out symmetrically
    direction = 1.0 if spread >= 0 else -1.0
    return np.array([rotate_in_plane(normals[0], plane_normal, -direction * widening),
                     rotate_in_plane(normals[1], plane_normal, direction * widening)])


def contact_pyramid(edges_i, normal_i, edges_j, normal_j, toward_j, widening):
    """B_c for the force on wire i: {-b^(i)_{r-1}, -b^(i)_r, b^(j)_{s-1}, b^(j)_s} (4, 3).

    edges_*: (e_before, e_after) at the crossing; toward_j: unit direction from
    wire i to wire j at the contact (the contact normal's side).
    """
    b_i = pyramid_side(edges_i[0], edges_i[1], normal_i, toward_j, widening)
    b_j = pyramid_side(edges_j[0], edges_j[1], normal_j, -toward_j, widening)
    return np.vstack([-b_i, b_j])


def realized_edges(bisector, contact_angle, plane_normal):
    """Edges (e_before, e_after) of a V with the given bisector and contact angle."""
    across = cross(plane_normal, bisector)
    half = 0.5 * contact_angle
    after = bisector * np.cos(half) + across * np.sin(half)
    before = -(bisector * np.cos(half) - across * np.sin(half))
    return before, after


def arc_lengths_from(points, closed, start, step):
    """Indices walked from `start` in direction step (+1/-1) and their arc length from it."""
    n = len(points)
    if closed:
        indices = (start + step * np.arange(1, n)) % n
    else:
        indices = np.arange(start + step, n if step > 0 else -1, step)
    previous = np.concatenate([[start], indices[:-1]]).astype(int)
    lengths = np.cumsum(np.linalg.norm(points[indices] - points[previous], axis=1))
    return indices.tolist(), lengths.tolist()


@dataclass
class WireSide:
    """One contour's view of a crossing."""
    wire: int                  # position in structure.contours
    vertex: int                # index of x_c in the contour's points
    normal: np.ndarray         # plane normal n
    edges: tuple               # (e_before, e_after) read across the window, mm
    bisector: object           # h_c (unit) or None when straight at the crossing
    contact_angle: float       # alpha_c, rad
    movable: tuple             # per arm (before, after): indices a modification may move, None past an open end


@dataclass
class CrossingContact:
    contours: tuple            # (a, b) contour ids
    point: np.ndarray          # x_c, mm
    line: np.ndarray           # t: intersection line of the planes, away from the centroid
    sides: tuple               # (WireSide of a, WireSide of b)
    pyramid: np.ndarray        # (4, 3) force on a for "b-over-a" after realization

    def desired_bisectors(self, configuration):
        """(h*_a, h*_b): each V opens toward the other wire along t."""
        sign = SIGN_OF_CONFIGURATION[configuration]
        return sign * self.line, -sign * self.line

    def deviation(self, configuration):
        """e_c of eq. (2), 0 for the null configuration.

        A straight wire has no bisector of its own; it can be bent either way,
        so its h_bar is the in-plane normal on the side of h*.
        """
        if configuration == "null":
            return 0.0
        total = 0.0
        for side, desired in zip(self.sides, self.desired_bisectors(configuration)):
            total += 1.0 - float(np.dot(desired, input_bisector(side, desired)))
        return total


def input_bisector(side, desired):
    """h_bar of a wire at a crossing; for a straight wire the normal on the side of `desired`."""
    if side.bisector is not None:
        return side.bisector
    normal = in_plane_normal(side.edges[1], side.normal)
    return normal if np.dot(normal, desired) >= 0 else -normal


@dataclass
class ContactModel:
    contour_ids: list          # wire k of M's rows is contour_ids[k]
    crossings: list            # CrossingContact per structure crossing, same order
    reference: np.ndarray      # torque reference x_0, m
    columns: np.ndarray        # (6P, 4C): M with every crossing "b-over-a"
    input_columns: np.ndarray  # (6P, 4C): the same with the input geometry's pyramids

    @property
    def wire_count(self):
        return len(self.contour_ids)

    @functools.cached_property
    def pairs(self):
        """(C, 2) wire positions of each crossing's two wires."""
        return np.array([[c.sides[0].wire, c.sides[1].wire] for c in self.crossings], dtype=int).reshape(-1, 2)

    def matrix(self, signs, wires=None, forces_only=False, realized=True):
        """M for per-crossing signs (+1 "b-over-a", -1 "a-over-b", 0 null) restricted to
        the given wire positions (all by default); forces-only drops the torque rows."""
        signs = np.asarray(signs, dtype=float)
        wires = range(self.wire_count) if wires is None else sorted(wires)
        inside = np.zeros(self.wire_count, dtype=bool)
        inside[list(wires)] = True
        pairs = self.pairs
        active = (signs != 0) & inside[pairs[:, 0]] & inside[pairs[:, 1]] if len(pairs) else signs != 0
        columns = np.repeat(active, 4)
        dof = 3 if forces_only else 6
        rows = (np.array(list(wires))[:, None] * 6 + np.arange(dof)[None, :]).ravel()
        source = self.columns if realized else self.input_columns
        return source[np.ix_(rows, columns)] * np.repeat(signs[active], 4)[None, :]


def _wire_side(structure, wire, vertex, crossing_vertices, window_mm):
    contour = structure.contours[wire]
    points = np.asarray(contour.points, dtype=float)
    # the two arms of a small closed contour must not meet
    if contour.closed and window_mm is not None:
        window_mm = min(window_mm, 0.25 * polyline.length(points, contour.closed))
    ends, movable = [], []
    for step in (-1, 1):
        indices, lengths = arc_lengths_from(points, contour.closed, vertex, step)
        # stop before the next crossing of this contour: half the way to it at most
        limit = 0.0 if window_mm is None else window_mm   # None: the incident edges
        for index, length in zip(indices, lengths):
            if index in crossing_vertices and index != vertex:
                limit = min(limit, 0.5 * length)
                break
        inside = [i for i, length in zip(indices, lengths) if length <= limit
                  and i not in crossing_vertices]
        movable.append(tuple(inside) if indices else None)   # None: an open contour ends here
        if inside:
            ends.append(points[inside[-1]])
        elif indices:
            ends.append(points[indices[0]])
        else:
            ends.append(None)
    x_c = points[vertex]
    before = x_c - ends[0] if ends[0] is not None else None
    after = ends[1] - x_c if ends[1] is not None else None
    if before is None and after is None:
        raise WireWBError("contour %d has a single point; it cannot cross anything" % contour.id)
    # an open contour ending at the crossing continues straight in the model
    before = after if before is None else before
    after = before if after is None else after
    bisector, angle = bisector_and_angle(before, after)
    return WireSide(wire, vertex, contour.plane.normal, (before, after), bisector, angle,
                    tuple(movable))


def _crossing_line(normal_a, normal_b, point, centroid):
    line = cross(normal_a, normal_b)
    if np.linalg.norm(line) < 1e-9:   # as Plane.is_parallel
        raise WireWBError("a crossing joins two contours on parallel planes; "
                          "check the structure's crossings")
    line = _unit(line)
    # outward from the centroid; a line through the centroid keeps n_a x n_b
    return -line if np.dot(point - centroid, line) < -1e-9 * np.linalg.norm(point - centroid) else line


def _column_block(pyramid, point_m, reference, wire_a, wire_b, wire_count):
    block = np.zeros((6 * wire_count, 4))
    torques = cross(point_m - reference, pyramid)
    block[6 * wire_a:6 * wire_a + 3] = pyramid.T
    block[6 * wire_a + 3:6 * wire_a + 6] = torques.T
    block[6 * wire_b:6 * wire_b + 3] = -pyramid.T
    block[6 * wire_b + 3:6 * wire_b + 6] = -torques.T
    return block


def contact_model(structure, friction, window_mm):
    """The ContactModel of a Structure for friction mu and a V window in mm (None: the
    edges incident to each crossing point, section 4.1 as written)."""
    if not structure.crossings:
        raise WireWBError("the structure has no crossings: its wires cannot hold each other; "
                          "add planes whose contours cross")
    if window_mm is not None and window_mm <= 0:
        raise WireWBError("the contact window must be positive, got %g mm" % window_mm)
    widening = friction_widening(friction)
    ids = [c.id for c in structure.contours]
    position = {cid: k for k, cid in enumerate(ids)}
    all_points = np.vstack([np.asarray(c.points, dtype=float) for c in structure.contours])
    centroid = all_points.mean(axis=0)
    reference = mm_to_m(centroid)
    crossing_vertices = {cid: set() for cid in ids}
    for crossing in structure.crossings:
        for side in (0, 1):
            crossing_vertices[crossing.contours[side]].add(int(crossing.vertices[side]))
    crossings, blocks, input_blocks = [], [], []
    for index, crossing in enumerate(structure.crossings):
        a, b = crossing.contours
        if a not in position or b not in position:
            raise WireWBError("crossing %d names contour %s, which is not in the structure"
                              % (index, a if a not in position else b))
        sides = tuple(_wire_side(structure, position[cid], int(vertex), crossing_vertices[cid], window_mm)
                      for cid, vertex in zip((a, b), crossing.vertices))
        point = np.asarray(crossing.point, dtype=float)
        line = _crossing_line(sides[0].normal, sides[1].normal, point, centroid)
        realized = [realized_edges(h, side.contact_angle, side.normal)
                    for h, side in zip((line, -line), sides)]
        pyramid = contact_pyramid(realized[0], sides[0].normal, realized[1], sides[1].normal,
                                  line, widening)
        input_pyramid = contact_pyramid(sides[0].edges, sides[0].normal, sides[1].edges,
                                        sides[1].normal, line, widening)
        contact = CrossingContact((a, b), point, line, sides, pyramid)
        crossings.append(contact)
        point_m = mm_to_m(point)
        blocks.append(_column_block(pyramid, point_m, reference, sides[0].wire, sides[1].wire, len(ids)))
        input_blocks.append(_column_block(input_pyramid, point_m, reference, sides[0].wire,
                                          sides[1].wire, len(ids)))
    return ContactModel(ids, crossings, reference, np.hstack(blocks), np.hstack(input_blocks))


def default_window_mm(material):
    return WINDOW_DIAMETERS * material.diameter_mm


def incident_model(structure, friction):
    """The ContactModel whose input pyramids (``realized=False``) are the paper's: built
    from the two edges incident to each crossing point, widened by atan(mu)."""
    return contact_model(structure, friction, None)


def straight_at_crossing(side, tolerance_deg=0.5):
    """True when a wire's V at a crossing turns by less than tolerance_deg: its pyramid
    is then the flat one of a straight wire."""
    return abs(math.pi - side.contact_angle) < math.radians(tolerance_deg)
