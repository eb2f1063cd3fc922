"""Rest shape of one wire (Miguel et al. 2016, section 4.4, eqs (9) to (12)).

The wire is an inextensible discrete elastic rod in its plane, walked from
its cut.  With T = tan(alpha_v / 2) of the signed turning angle alpha_v at
vertex v (positive turning left about the plane normal n = u x v), rest angle
alpha_bar_v and l_bar_v = (|e_{v-1}| + |e_v|) / 2:

    E_bend = sum_v (4 k_b / l_bar_v) (T_v - T_bar_v)^2                     (9)
    dE/dalpha_v = (4 k_b / l_bar_v) (T_v - T_bar_v) (1 + T_v^2) = -t_int   (10)
    t_v = n . sum_{k after v} (p_v - p_k) x g_k                            (11)

g_k the in-plane part of the contact force at crossing k.  Turning the part
of the wire after v by d(alpha_v) about p_v makes the forces there work
-t_v d(alpha_v), so equilibrium is dE/dalpha_v = -t_v and

    T_bar_v = T_v + t_v / ((4 k_b / l_bar_v) (1 + T_v^2))                  (12)

(the paper's eq. (12) with its minus sign: its t^ext is ours with the
opposite orientation).  ``forward_check`` solves the direct problem: the rest
shape loaded with the same forces, first edge held, the angles solving
dE/dalpha_v + t_v(alpha) = 0 by Newton's method (scipy), compared with the
target.

The cut of a closed wire (section 4.4): by default at the vertex nearest the
middle of its longest sub-polyline between two active crossings; the user
may move it to any vertex that is not a crossing.  The rest shape of a cut
wire need not close: ``cut_gap`` is the distance between its two ends when
it lies free.
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import WireWBError
from ..geometry.polyline import arc_lengths, segment_distances
from ..units import mm_to_m

FORWARD_TOLERANCE_MM = 1e-3     # the forward check's bound on |deformed - target|


def cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def signed_turns(points):
    """Signed turning angle (rad) at the interior vertices of an open 2D polyline."""
    e1 = points[1:-1] - points[:-2]
    e2 = points[2:] - points[1:-1]
    return np.arctan2(cross2(e1, e2), np.einsum("ij,ij->i", e1, e2))


def chain(first, heading, lengths, turns):
    """Points of an open 2D polyline from its first point, first heading (rad), edge
    lengths (n,) and turning angles (n-1,)."""
    headings = heading + np.concatenate([[0.0], np.cumsum(turns)])
    steps = lengths[:, None] * np.stack([np.cos(headings), np.sin(headings)], axis=1)
    return np.vstack([first, first + np.cumsum(steps, axis=0)])


def cut_candidates(points2d, closed, crossing_vertices, share=0.0):
    """Vertices nearest the middle of the stretches between active crossings whose length is
    within `share` of the longest, in order along the wire (share 0: the longest alone, so
    that a choice among near ties never rests on their order); [] for an open wire."""
    m = len(points2d)
    if not closed:
        return []
    if not crossing_vertices:
        return [0]
    lengths = np.linalg.norm(np.roll(points2d, -1, axis=0) - points2d, axis=1)
    anchors = sorted(crossing_vertices)
    stretches = []
    for start, stop in zip(anchors, anchors[1:] + [anchors[0] + m]):
        if stop - start < 2:
            continue                                 # no vertex between: no cut there
        indices = np.arange(start, stop) % m
        arc = np.concatenate([[0.0], np.cumsum(lengths[indices])])
        middle = np.argmin(np.abs(arc[1:-1] - 0.5 * arc[-1])) + 1
        stretches.append((-arc[-1], int((start + middle) % m)))
    if not stretches:
        raise WireWBError("every vertex of the wire is a crossing: there is no place to cut it")
    stretches.sort()
    if share <= 0:
        return [stretches[0][1]]
    longest = -stretches[0][0]
    return sorted(vertex for length, vertex in stretches if -length >= (1.0 - share) * longest)


def default_cut(points2d, closed, crossing_vertices):
    """The vertex nearest the middle of the longest stretch between active crossings."""
    candidates = cut_candidates(points2d, closed, crossing_vertices)
    return candidates[0] if candidates else None


def cut_at_arclength(points2d, closed, crossing_vertices, arclength):
    """The vertex (not a crossing) nearest arc length `arclength` mm from vertex 0."""
    if not closed:
        raise WireWBError("only closed wires are cut; this wire is open")
    lengths = np.linalg.norm(np.roll(points2d, -1, axis=0) - points2d, axis=1)
    total = float(lengths.sum())
    if not (0 <= arclength <= total):
        raise WireWBError("the cut at %g mm is off the wire, which is %.1f mm long" % (arclength, total))
    arc = arc_lengths(points2d)
    distance = np.abs(arc - arclength)
    distance = np.minimum(distance, total - distance)
    distance[list(crossing_vertices)] = np.inf
    return int(np.argmin(distance))


def walk(points, closed, cut):
    """Vertex indices walked from the cut (a closed wire ends where it starts)."""
    m = len(points)
    if not closed:
        return np.arange(m)
    return np.concatenate([np.arange(cut, m), np.arange(0, cut), [cut]])


def external_torques(points_m, forces):
    """t_v of eq. (11) (N.m) at each walked point; forces: {walk index: g (2,) N}."""
    torques = np.zeros(len(points_m))
    for index, force in forces.items():
        torques[:index] += cross2(points_m[:index] - points_m[index], np.asarray(force)[None, :])
    return torques


def _stiffness(lengths_m, stiffness):
    """4 k_b / l_bar_v at the interior vertices."""
    return 4.0 * stiffness / (0.5 * (lengths_m[:-1] + lengths_m[1:]))


def rest_angles(points_m, forces, stiffness):
    """alpha_bar_v of eq. (12) at the interior walked vertices (rad)."""
    lengths = np.linalg.norm(np.diff(points_m, axis=0), axis=1)
    half = np.tan(0.5 * signed_turns(points_m))
    torques = external_torques(points_m, forces)[1:-1]
    rest_half = half + torques / (_stiffness(lengths, stiffness) * (1.0 + half ** 2))
    return 2.0 * np.arctan(rest_half)


def equilibrium_residual(turns, rest, lengths, first, heading, forces, stiffness):
    """dE/dalpha_v + t_v at each interior vertex, for the shape with these turning angles."""
    points = chain(first, heading, lengths, turns)
    half = np.tan(0.5 * turns)
    elastic = _stiffness(lengths, stiffness) * (half - np.tan(0.5 * rest)) * (1.0 + half ** 2)
    return elastic + external_torques(points, forces)[1:-1]


def equilibrium_jacobian(turns, rest, lengths, first, heading, forces, stiffness):
    """d(equilibrium_residual)/d(turns), analytic.  Turning the chain at vertex u rotates every
    point after u about p_u (dp_k = J (p_k - p_u), J the quarter turn), so the moment at v of
    the forces after it changes by S(max(u, v)), S(w) = sum_{k after w} (p_k - p_w) . g_k;
    the bending term depends on its own turn only."""
    points = chain(first, heading, lengths, turns)
    lever = np.zeros(len(points))                       # S(w) at every walked point
    for index, force in forces.items():
        lever[:index] += (points[index] - points[:index]) @ np.asarray(force)
    interior = np.arange(1, len(points) - 1)
    jacobian = lever[np.maximum.outer(interior, interior)]
    half = np.tan(0.5 * turns)
    bending = _stiffness(lengths, stiffness) * 0.5 * (1.0 + half ** 2) * (
        (1.0 + half ** 2) + 2.0 * half * (half - np.tan(0.5 * rest)))
    jacobian[np.arange(len(turns)), np.arange(len(turns))] += bending
    return jacobian


@dataclass
class RestShape:
    contour_id: int
    cut: object                 # vertex of the target polyline where a closed wire is cut
    walk: np.ndarray            # target vertex of each rest point
    target: np.ndarray          # (V, 2) mm: the target walked from the cut
    rest: np.ndarray            # (V, 2) mm: the rest shape, first edge on the target's
    lengths: np.ndarray         # (V-1,) mm
    rest_turns: np.ndarray      # (V-2,) rad, signed
    target_turns: np.ndarray
    torques: np.ndarray         # t_v at every walked point, N.m
    cut_gap: float              # mm between the free rest shape's ends (0 for an open wire)
    crossing_walk: dict         # crossing index -> walk index

    @property
    def max_rest_angle_deg(self):
        return float(np.degrees(np.abs(self.rest_turns)).max(initial=0.0))


def rest_shape(contour_id, points2d, closed, cut, crossing_vertices, forces2d, stiffness):
    """RestShape of one target polyline; forces2d: {crossing index: in-plane force (2,) N}."""
    order = walk(points2d, closed, cut)
    position = {int(v): i for i, v in enumerate(order[:-1] if closed else order)}
    crossing_walk = {k: position[v] for k, v in crossing_vertices.items()}
    target = points2d[order]
    points_m = mm_to_m(target)
    forces = {crossing_walk[k]: np.asarray(f, dtype=float) for k, f in forces2d.items()
              if k in crossing_walk}
    lengths = np.linalg.norm(np.diff(target, axis=0), axis=1)
    turns = signed_turns(target)
    rest = rest_angles(points_m, forces, stiffness)
    heading = math.atan2(*(target[1] - target[0])[::-1])
    rest_points = chain(target[0], heading, lengths, rest)
    gap = float(np.linalg.norm(rest_points[-1] - rest_points[0])) if closed else 0.0
    return RestShape(contour_id, cut, order, target, rest_points, lengths, rest, turns,
                     external_torques(points_m, forces), gap, crossing_walk)


SELF_WINDOW_DIAMETERS = 4.0     # pieces of wire nearer along it than this (in diameters) are neighbours


def _segment_distances(starts, ends):
    """(E, E) exact distance between every two 2D segments (0 where they cross or touch): the
    nearest of the four end-to-segment distances (polyline.segment_distances) unless they cross."""
    a, b = starts[:, None, :], ends[:, None, :]
    c, d = starts[None, :, :], ends[None, :, :]
    sides = [cross2(b - a, c - a), cross2(b - a, d - a), cross2(d - c, a - c), cross2(d - c, b - c)]
    crossing = (sides[0] * sides[1] <= 0) & (sides[2] * sides[3] <= 0)
    from_starts = segment_distances(starts, starts, ends)       # [i, j]: start j to segment i
    from_ends = segment_distances(ends, starts, ends)
    nearest = np.minimum.reduce([from_starts, from_starts.T, from_ends, from_ends.T])
    return np.where(crossing, 0.0, nearest)


def self_clearance(shape, diameter):
    """(clearance mm, (s_a, s_b) mm from the cut): the smallest distance between two pieces of the
    rest polyline more than SELF_WINDOW_DIAMETERS diameters apart along the wire (around the
    loop for a closed wire, whose ends are to be joined), minus the wire's diameter.  Below 0
    the wire runs into itself (-diameter: the polyline crosses itself), and no bender makes
    that in one plane: the wire being fed would have to pass through the wire already made."""
    points = shape.rest
    arc = np.concatenate([[0.0], np.cumsum(shape.lengths)])
    separation = np.maximum(arc[None, :-1] - arc[1:, None], arc[:-1, None] - arc[None, 1:])
    if shape.walk[0] == shape.walk[-1]:      # closed: the other way round, through the cut
        separation = np.minimum(separation, arc[-1] - (np.maximum(arc[1:, None], arc[None, 1:])
                                                       - np.minimum(arc[:-1, None], arc[None, :-1])))
    distances = _segment_distances(points[:-1], points[1:])
    distances[separation < SELF_WINDOW_DIAMETERS * diameter] = np.inf
    i, j = np.unravel_index(np.argmin(distances), distances.shape)
    if not np.isfinite(distances[i, j]):
        return float("inf"), None
    return float(distances[i, j] - diameter), (float(arc[min(i, j)]), float(arc[max(i, j)]))


def forward_check(shape, forces2d, stiffness):
    """Max distance (mm) between the target and the rest shape loaded with the forces.

    The direct problem (eqs (9)-(11)): from the rest angles, Levenberg-Marquardt iterations on
    the turning angles (Levenberg-Marquardt with the analytic Jacobian,
    ``equilibrium_jacobian``) until the bending torques balance the forces'
    moments, first edge held where the target's is.
    """
    forces = {shape.crossing_walk[k]: np.asarray(f, dtype=float) for k, f in forces2d.items()
              if k in shape.crossing_walk}
    lengths_m = mm_to_m(shape.lengths)
    first = mm_to_m(shape.target[0])
    heading = math.atan2(*(shape.target[1] - shape.target[0])[::-1])
    solution = least_squares(equilibrium_residual, shape.rest_turns.copy(), jac=equilibrium_jacobian, method="lm",
                             args=(shape.rest_turns, lengths_m, first, heading, forces, stiffness),
                             xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200 * len(lengths_m))
    deformed = chain(shape.target[0], heading, shape.lengths, solution.x)
    return float(np.linalg.norm(deformed - shape.target, axis=1).max())
