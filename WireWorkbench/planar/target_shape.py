"""Target shape of one wire in its plane (Miguel et al. 2016, section 4.3, eqs (3) to (5)).

    minimize  E(p) = E_d(p, p_bar) + w_r E_r(p)                       (3)
    subject to c_f(p) >= 0 (fabrication), c_c(p) >= 0 (contact)

- p_bar: the input contour projected into the plane's frame (u, v); p: the
  optimized polyline.  Initialization as the paper says: the crossing points
  kept, the stretches between them resampled uniformly at the point spacing.
- E_d (4): implicit moving least squares distance to p_bar,
  sum_i w_i sum_k (n_k.(p_i - p_bar_k))^2 phi_k(p_i) / sum_k phi_k(p_i), with
  phi_k = max(0, 1 - |p_i - p_bar_k|^2 / h^2)^4, n_k the target normals and
  w_i the two incident edge lengths; written as sum over edges |e| (D_a + D_b).
  h is twice the average sampling distance of p (the optimized polyline's,
  so that every point keeps target points inside its kernel when the
  constraints pull it a few millimetres away).
- E_r (5): sum_i |u_i - (u_{i-1} + u_{i+1}) / 2|^2 of the displacements u
  from the initial guess (the paper's Laplacian, squared so it is a norm),
  taken at the free points (u = 0 at the fixed crossing points).
- c_f: every edge at least l_min, every bend (turning angle) at most alpha_max
  (written cos(theta) >= cos(alpha_max), the same set, smooth).
- c_c: the points of active crossings are not variables (fixed exactly); each
  edge incident to one lies within the desired half contact angle of the
  desired bisector h*, friction included as the paper writes:
  angle(p_{r+-1} - p_r, h*) + alpha(mu) <= alpha*/2 (as cosines, smooth).
  Null crossings are not fixed: the wires must not touch there.

Solved with nlopt's SLSQP and analytic gradients (the paper: Knitro).  With
the crossing points fixed, energy and constraints split into the stretches
between crossings except for the bend at a crossing point, which joins two
stretches.  So the free points are solved in blocks of at most BLOCK_POINTS
consecutive points, the others held (SLSQP's work grows with the cube of its
variables), sweeping over the blocks (cut half a block further on odd
sweeps) until a sweep lowers E by less than SWEEP_TOLERANCE with every
constraint met, or leaves the largest violation where it was (within
STALL_SHARE: on the bench models a violated contact angle stays to three
digits through all MAX_SWEEPS sweeps, so the eleven more sweeps only cost time
before the crossing is made inactive).  On circles of 33 to 132 points this ends within 0.1 % of the
energy of one joint solve, 1.1 s instead of 8.1 s at 132 points (session 4, blocks of 16).  The MLS
kernel's neighbours come from a k-d tree (phi vanishes beyond h).

Each block is solved in preconditioned variables (``_preconditioner``: SLSQP
starts from the identity as its Hessian, and E is some hundred times flatter
along the wire than across it), which takes about 2.2 times fewer evaluations
and, with blocks of 24, fewer sweeps.  A block whose last solve still stands
(``_still_solved``: nothing it reads moved, or only held points of strictly
inactive constraints) is not solved again; and a wire solved again after a
crossing is made inactive starts from its last solve where its stretches are
unchanged (``optimize``'s memory).  On the Duck of bench/planar.py (3 of 8
solves infeasible) the evaluations went from 1,257 to 375 per run.

When two active crossings are closer along the wire than 2 l_min, no free
point fits between them and the shape cannot change there (the paper's
section 4.3 and 7).  ``blocked_crossings`` finds such pairs before solving;
the caller then tries one of them inactive, as the paper does, and otherwise
tells the user the scale that frees a point (``scale_to_free``).
"""
import copy
import itertools
import math
from dataclasses import dataclass, field

import nlopt
import numpy as np
import scipy.linalg
from scipy.spatial import cKDTree

from ..errors import WireWBError
from ..geometry.polyline import arc_lengths
from .contact import friction_widening

DEFAULT_SPACING_FACTOR = 1.25   # initial point spacing, in l_min
CONSTRAINT_TOLERANCE = 1e-9
LENGTH_SLACK_MM = 1e-7          # edges are asked for l_min + this, so l_min holds after rounding
MAX_SWEEPS = 12                 # passes over the blocks (neighbouring blocks and crossings couple them)
BLOCK_POINTS = 24               # free points solved together (16 before the preconditioner: fewer sweeps now pay)
SWEEP_TOLERANCE = 1e-3          # a sweep lowering E by less than this share ends the solve
STALL_SHARE = 1e-3              # a sweep lowering the largest violation by less than this share ends it too
ACTIVE_TOLERANCE_DEG = 0.1      # a bend or contact angle this close to its bound is reported active
XTOL_MM = 1e-4                  # SLSQP stops when no point moves more (a hundredth of the wire's tolerance)
FTOL_REL = 1e-8                 # or when E changes by less than this share
INACTIVE_MARGIN = 1e-4          # a held point moved: its constraints this far inside (mm, cosine) keep a block solved
PRECONDITION_RIDGE = 0.05       # share of the mean curvature added in every direction (``_preconditioner``)
CANDIDATE_MARGIN = 0.5          # in h: how far a block's point moves before its kernel's targets are gathered again


class InfeasibleShape(WireWBError):
    """No shape meets the constraints; `crossing` is the active crossing that blocks most."""

    def __init__(self, message, crossing=None):
        super().__init__(message)
        self.crossing = crossing


@dataclass
class Frame:
    """The plane's 2D frame: x = origin + a u + b v."""
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray

    @classmethod
    def of_plane(cls, plane):
        normal = plane.normal
        helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
        u = np.cross(normal, helper)
        u /= np.linalg.norm(u)
        return cls(np.asarray(plane.origin, dtype=float), u, np.cross(normal, u))

    def to_2d(self, points):
        relative = np.asarray(points, dtype=float) - self.origin
        return np.stack([relative @ self.u, relative @ self.v], axis=-1)

    def direction_2d(self, vector):
        return np.array([np.dot(vector, self.u), np.dot(vector, self.v)])

    def to_3d(self, points):
        points = np.asarray(points, dtype=float)
        return self.origin + points[..., :1] * self.u + points[..., 1:2] * self.v


@dataclass
class CrossingSpec:
    """What one wire must do at one crossing."""
    index: int                    # crossing index in the structure
    vertex: int                   # its vertex in the input contour
    point: np.ndarray             # x_c (3,), mm
    bisector: object = None       # desired h* (3,), in the plane; None: null crossing (free)
    contact_angle: float = math.pi  # desired alpha*, rad


@dataclass
class WireProblem:
    contour_id: int
    points: np.ndarray            # input contour (n, 3) mm
    closed: bool
    frame: Frame
    crossings: list               # CrossingSpec
    min_edge: float               # l_min, mm
    max_bend: float               # alpha_max, rad
    friction: float
    spacing: float = 0.0          # initial point spacing, mm (0: DEFAULT_SPACING_FACTOR * l_min)
    regularization: float = 0.0   # w_r (0: the spacing, so E_d (mm^3) and w_r E_r are alike)

    def __post_init__(self):
        if not self.spacing:
            self.spacing = DEFAULT_SPACING_FACTOR * self.min_edge
        if self.spacing < self.min_edge:
            raise WireWBError("the point spacing %.3g mm is below the machine's minimum feed %.3g mm"
                              % (self.spacing, self.min_edge))
        if not self.regularization:
            self.regularization = self.spacing

    @property
    def active(self):
        return [c for c in self.crossings if c.bisector is not None]

    def half_cone(self, crossing):
        """alpha*/2 - alpha(mu), kept where a bend of at most alpha_max can reach it."""
        lowest = 0.5 * (math.pi - self.max_bend) + math.radians(0.5)
        return max(0.5 * crossing.contact_angle - friction_widening(self.friction), lowest)


@dataclass
class TargetShape:
    contour_id: int
    closed: bool
    frame: Frame
    points2d: np.ndarray          # (m, 2) mm
    points: np.ndarray            # (m, 3) mm; active crossing points are x_c exactly
    vertex_of_crossing: dict      # crossing index -> vertex of this polyline (active ones)
    fixed: np.ndarray             # (m,) bool
    initial2d: np.ndarray
    min_edge: float
    max_bend_deg: float
    active_bends: list            # vertices whose bend is at alpha_max
    active_contacts: list         # (crossing index, "before"|"after") at their bound
    max_deviation: float          # mm, farthest point of p from the input contour
    energy: dict = field(default_factory=dict)
    iterations: int = 0
    status: str = ""


def _arc(points, closed):
    cyclic = np.vstack([points, points[:1]]) if closed else points
    return cyclic, arc_lengths(cyclic)


def _at(cyclic, arc, s):
    return np.stack([np.interp(s, arc, cyclic[:, k]) for k in range(cyclic.shape[1])], axis=-1)


def _stretches(problem):
    """[(start vertex, stop vertex, arc length)] between consecutive anchors of the input."""
    n = len(problem.points)
    _, arc = _arc(problem.points, problem.closed)
    anchors = sorted({c.vertex for c in problem.active})
    if not problem.closed:
        anchors = sorted(set(anchors) | {0, n - 1})
    if not anchors:
        anchors = [0]
    stops = anchors + ([anchors[0] + n] if problem.closed else [])
    total = arc[-1]
    out = []
    for start, stop in zip(stops[:-1], stops[1:]):
        a0 = arc[start]
        a1 = arc[stop] if stop < len(arc) else arc[stop - n] + total
        out.append((start, stop % n, a1 - a0))
    return out, arc


def blocked_crossings(problem):
    """Pairs (crossing a, crossing b, arc length mm) of active crossings with no room
    for a free point between them (closer than 2 l_min along the wire)."""
    by_vertex = {c.vertex: c.index for c in problem.active}
    stretches, _ = _stretches(problem)
    return [(by_vertex[a], by_vertex[b], length) for a, b, length in stretches
            if a in by_vertex and b in by_vertex and a != b and length < 2.0 * problem.min_edge]


def scale_to_free(blocked, min_edge):
    """The factor by which to scale the model so every blocked stretch frees a point."""
    return max((2.0 * min_edge * 1.05 / length for _, _, length in blocked), default=1.0)


def initial_polyline(problem):
    """The paper's initialization: crossing points kept, each stretch between them resampled
    uniformly at about `spacing` (never more finely than leaves edges of l_min)."""
    points2d = problem.frame.to_2d(problem.points)
    cyclic, arc = _arc(points2d, problem.closed)
    stretches, _ = _stretches(problem)
    out, fixed, vertex_of = [], [], {}
    crossing_at = {c.vertex: c.index for c in problem.active}
    for start, stop, length in stretches:
        pieces = max(1, int(math.floor(length / problem.spacing)))
        if pieces < 2 and length >= 2.0 * problem.min_edge * 1.02:
            pieces = 2
        a0 = arc[start]
        if start in crossing_at:
            vertex_of[crossing_at[start]] = len(out)
        samples = _at(cyclic, arc, (a0 + length * np.arange(pieces) / pieces) % arc[-1]
                      if problem.closed else a0 + length * np.arange(pieces) / pieces)
        samples[0] = points2d[start]
        out.extend(samples)
        fixed.extend([start in crossing_at] + [False] * (pieces - 1))
    if not problem.closed:
        out.append(points2d[-1])
        fixed.append(len(points2d) - 1 in crossing_at)
        if len(points2d) - 1 in crossing_at:
            vertex_of[crossing_at[len(points2d) - 1]] = len(out) - 1
    return np.array(out), np.array(fixed, dtype=bool), vertex_of


def target_normals(points2d, closed):
    """Unit normals of the target polyline at its points (central differences)."""
    if closed:
        tangent = np.roll(points2d, -1, axis=0) - np.roll(points2d, 1, axis=0)
    else:
        tangent = np.gradient(points2d, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-300)
    return np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)


class Energy:
    """E = E_d + w_r E_r of eqs (3) to (5) and its gradient, over all points p (m, 2)."""

    def __init__(self, target, normals, initial, closed, support, regularization, fixed=None):
        self.target, self.normals = target, normals
        self.initial, self.closed = initial, closed
        self.support, self.h2 = support, support ** 2
        self.tree = cKDTree(target)
        self.regularization = regularization
        m = len(initial)
        self.edges = np.array([(i, (i + 1) % m) for i in range(m if closed else m - 1)])
        laplacian = np.eye(m)
        for i in range(m):
            for j in (i - 1, i + 1):
                if closed or 0 <= j < m:
                    laplacian[i, j % m] -= 0.5
        if not closed:             # the ends have one neighbour: no Laplacian there
            laplacian[[0, m - 1]] = 0.0
        if fixed is not None:      # nor at the fixed crossing points: the stretches stay apart
            laplacian[np.asarray(fixed, dtype=bool)] = 0.0
        self.laplacian = laplacian
        self.fixed = np.zeros(m, dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool)
        self.fixed_values = {}

    def held_values(self, points, indices):
        """D_i of eq. (4) at the points `indices` of `points`; a fixed point's (crossing points
        never move) is computed once."""
        out = np.empty(len(indices))
        known = [k for k, i in enumerate(indices) if i in self.fixed_values and
                 self.fixed_values[i][0] == tuple(points[i])]
        for k in known:
            out[k] = self.fixed_values[indices[k]][1]
        moving = [k for k in range(len(indices)) if k not in known]
        if moving:
            where = [indices[k] for k in moving]
            out[moving] = _Kernel(self, points[where], self.support).distances(points[where], gradient=False)
            for k, i in zip(moving, where):
                if self.fixed[i]:
                    self.fixed_values[i] = (tuple(points[i]), out[k])
        return out

    def total(self, points):
        """(E_d, E_r) alone, no gradient: what a sweep ends with."""
        values = _Kernel(self, points, self.support).distances(points, gradient=False)
        vectors = points[self.edges[:, 1]] - points[self.edges[:, 0]]
        lap = self.laplacian @ (points - self.initial)
        return (float(np.sqrt(np.add.reduce(vectors * vectors, axis=1)) @ (values[self.edges[:, 0]] + values[self.edges[:, 1]])),
                float(np.add.reduce(lap * lap, axis=None)))

    def __call__(self, points):
        """(E_d, E_r, dE/dp (m, 2)): the sums of a block holding every point (one implementation)."""
        return BlockEnergy(self, points, np.arange(len(points)))(points)


class _Kernel:
    """The MLS kernel's target points near some points, in coordinates centred on them (so the
    expansion |p - t|^2 = |p|^2 - 2 p.t + |t|^2 loses little to cancellation): each point's
    sums over them are then matrix products, a few whole-array operations, which is what
    costs on a block of 16 points."""

    def __init__(self, energy, points, reach):
        lists = energy.tree.query_ball_point(points, reach)
        candidates = np.unique(np.fromiter(itertools.chain([0], *lists), dtype=np.intp))
        self.origin = np.add.reduce(points, axis=0) / len(points)
        self.target = energy.target[candidates] - self.origin
        self.normals = energy.normals[candidates]
        self.offsets = (self.normals * self.target).sum(axis=1)        # n_k . t_k
        self.h2 = energy.h2
        count = len(self.target)
        # q = 1 - |p - t|^2 / h^2 = (1 - |t|^2 / h^2) - |p|^2 / h^2 + p . (2 t / h^2), and
        # d = p . n - n . t: both from one product with [2 t / h^2 | n]
        self.products = np.hstack([(2.0 / self.h2) * self.target.T, self.normals.T])
        self.q0 = 1.0 - (self.target * self.target).sum(axis=1) / self.h2
        self.count = count

    def distances(self, points, gradient=True):
        """D_i (and dD_i/dp_i) of eq. (4) at the points: sum_k d_k^2 phi_k / sum_k phi_k,
        d_k = n_k . (p - t_k), phi_k = max(0, 1 - |p - t_k|^2 / h^2)^4."""
        relative = points - self.origin
        product = relative @ self.products
        q = self.q0 - (np.add.reduce(relative * relative, axis=1) / self.h2)[:, None] + product[:, :self.count]
        np.maximum(q, 0.0, out=q)
        q2 = q * q
        q3 = q2 * q
        phi = q2 * q2
        d = product[:, self.count:] - self.offsets
        d_phi = d * phi
        total = np.add.reduce(phi, axis=1) + 1e-300
        value = np.add.reduce(d * d_phi, axis=1) / total
        if not gradient:
            return value
        weight = (d * d - value[:, None]) * q3          # dphi_k = -8 q^3 / h^2 (p - t_k)
        pulled = relative * np.add.reduce(weight, axis=1)[:, None] - weight @ self.target
        grad = 2.0 * (d_phi @ self.normals) - (8.0 / self.h2) * pulled
        return value, grad / total[:, None]


class BlockEnergy:
    """E of eq. (3) as a function of one block's points alone, the others held: what SLSQP
    evaluates thousands of times, so what does not change while the block moves is computed
    once.  E_d keeps only its edges that touch the block (the rest is constant), with the
    held ends' D_i computed once; E_r is whole (its rows that do not see the block are a
    constant sum).  The MLS kernel's target points are those within h + CANDIDATE_MARGIN h
    of the block's points where it started (``_Kernel``); they are gathered again if a point
    moves further than that margin, so every target point within h of a point is always
    among them (phi vanishes beyond h).  Energy is the block of every point."""

    def __init__(self, energy, points, group):
        self.energy, self.group = energy, np.asarray(group)
        m = len(points)
        self.path = self._path_ends(m)
        if self.path is not None:
            left, right = self.path
            self.near = np.array(left + self.group.tolist() + right, dtype=int)
            values = energy.held_values(points, left + right)
            self.path = (len(left), points[left], points[right], values[:len(left)], values[len(left):])
        else:
            self._index_edges(points)
        rows = np.flatnonzero(np.any(energy.laplacian[:, self.group] != 0.0, axis=1))
        u = points - energy.initial
        lap = energy.laplacian @ u
        self.lap_block = energy.laplacian[np.ix_(rows, self.group)]              # (R, g)
        self.lap_held = lap[rows] - self.lap_block @ u[self.group]               # the held points' part
        self.e_r_held = float(np.sum(lap ** 2) - np.sum(lap[rows] ** 2))         # rows not seeing the block
        self.initial = energy.initial[self.group]
        self._gather(points[self.group])

    def _path_ends(self, m):
        """([held point before], [held point after]) when the block's edges are a path held -
        block points - held in order (consecutive points that are not a whole closed wire, nor
        all but one of its points): its edge vectors are then differences along the path, and
        each block point's edges the two next to it (``_path_call``).  None otherwise."""
        g = len(self.group)
        if g >= m - (1 if self.energy.closed else 0) or \
                not np.array_equal((self.group[1:] - self.group[:-1]) % m, np.ones(g - 1, dtype=int)):
            return None
        first, last = int(self.group[0]), int(self.group[-1])
        closed = self.energy.closed
        return ([(first - 1) % m] if closed or first > 0 else [],
                [(last + 1) % m] if closed or last < m - 1 else [])

    def _index_edges(self, points):
        """The general case: the edges touching the block, their ends among the near points."""
        energy = self.energy
        inside = np.zeros(len(points), dtype=bool)
        inside[self.group] = True
        edges = energy.edges[inside[energy.edges[:, 0]] | inside[energy.edges[:, 1]]]
        self.near = np.unique(edges)
        local = np.full(len(points), -1)
        local[self.near] = np.arange(len(self.near))
        self.a, self.b = local[edges[:, 0]], local[edges[:, 1]]
        self.block_in_near = local[self.group]
        self.near_points = points[self.near].copy()
        # each block point's edges: both ends weigh |e| (w_i), and |e| pulls b forward, a back
        position = np.full(len(self.near), -1)
        position[self.block_in_near] = np.arange(len(self.group))
        self.weights = np.zeros((len(self.group), len(edges)))
        self.pull = np.zeros((len(self.group), len(edges)))
        for end, sign in ((self.a, -1.0), (self.b, 1.0)):
            rows = position[end]
            columns = np.flatnonzero(rows >= 0)
            self.weights[rows[columns], columns] += 1.0
            self.pull[rows[columns], columns] += sign
        held = np.flatnonzero(position < 0)
        self.near_values = np.zeros(len(self.near))
        self.near_values[held] = energy.held_values(points, self.near[held].tolist())

    def _gather(self, block_points):
        margin = CANDIDATE_MARGIN * self.energy.support
        self.kernel = _Kernel(self.energy, block_points, self.energy.support + margin)
        self.centres, self.margin2 = block_points.copy(), margin ** 2

    def __call__(self, block_points):
        """(E_d of the block's edges, E_r, dE/dp at the block's points (g, 2))."""
        moved = block_points - self.centres
        if np.add.reduce(moved * moved, axis=1).max() > self.margin2:
            self._gather(block_points)
        value, grad_value = self.kernel.distances(block_points)
        if self.path is not None:
            return self._path_call(block_points, value, grad_value)
        near_points = self.near_points.copy()
        near_points[self.block_in_near] = block_points
        values = self.near_values.copy()
        values[self.block_in_near] = value
        vectors = near_points[self.b] - near_points[self.a]
        lengths = np.sqrt((vectors * vectors).sum(axis=1))
        ends = values[self.a] + values[self.b]
        pulled = (ends / np.maximum(lengths, 1e-300))[:, None] * vectors
        grad = (self.weights @ lengths)[:, None] * grad_value + self.pull @ pulled
        lap = self.lap_held + self.lap_block @ (block_points - self.initial)
        return (float(lengths @ ends), self.e_r_held + float((lap * lap).sum()),
                grad + self.energy.regularization * 2.0 * (self.lap_block.T @ lap))

    def _path_call(self, block_points, value, grad_value):
        """__call__ on a path (``_path_ends``): E_d = sum_e |e| (D_a + D_b) over its edges."""
        left, left_points, right_points, left_values, right_values = self.path
        path = np.concatenate([left_points, block_points, right_points])
        values = np.concatenate([left_values, value, right_values])
        vectors = path[1:] - path[:-1]
        lengths = np.sqrt(np.add.reduce(vectors * vectors, axis=1))
        ends = values[1:] + values[:-1]
        pulled = (ends / np.maximum(lengths, 1e-300))[:, None] * vectors
        g = len(block_points)
        # block point j is path point left + j: edges left + j - 1 (in) and left + j (out)
        both = np.concatenate([[0.0], lengths, [0.0]])
        pulled = np.concatenate([np.zeros((1, 2)), pulled, np.zeros((1, 2))])
        incident = both[left:left + g] + both[left + 1:left + g + 1]
        grad = incident[:, None] * grad_value + pulled[left:left + g] - pulled[left + 1:left + g + 1]
        lap = self.lap_held + self.lap_block @ (block_points - self.initial)
        return (float(lengths @ ends), self.e_r_held + float(np.add.reduce(lap * lap, axis=None)),
                grad + self.energy.regularization * 2.0 * (self.lap_block.T @ lap))


def _angle_cosines(points, closed, vertices=None):
    """(vertices, e1, e2, cos theta) of the bend at each vertex with two neighbours (or those given)."""
    m = len(points)
    if vertices is None:
        vertices = np.arange(m) if closed else np.arange(1, m - 1)
    e1 = points[vertices] - points[vertices - 1]
    e2 = points[(vertices + 1) % m] - points[vertices]
    cosine = np.einsum("ij,ij->i", e1, e2) / (np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1))
    return vertices, e1, e2, cosine


def bend_angles(points, closed):
    """Turning angle (rad, unsigned) at each vertex with two neighbours."""
    vertices, _, _, cosine = _angle_cosines(points, closed)
    return vertices, np.arccos(np.clip(cosine, -1.0, 1.0))


class Constraints:
    """c(p) <= 0 (nlopt's sign) for edges, bends and contact arms, with their Jacobian.

    Every constraint names the points it reads (edges: two; bends: a vertex and its
    neighbours; arms: the crossing point and its neighbour), so a block solve evaluates only
    the constraints that see its points, on those points alone (``block``)."""

    def __init__(self, problem, vertex_of, closed, m):
        self.m, self.closed = m, closed
        self.min_edge = problem.min_edge + LENGTH_SLACK_MM
        self.cos_max_bend = math.cos(problem.max_bend)
        self.edges = np.array([(i, (i + 1) % m) for i in range(m if closed else m - 1)])
        self.arms = []       # (crossing, side name, vertex r, neighbour k, h* 2D, cos of half cone)
        for crossing in problem.active:
            r = vertex_of[crossing.index]
            h = problem.frame.direction_2d(crossing.bisector)
            h /= np.linalg.norm(h)
            for name, k in (("before", r - 1), ("after", r + 1)):
                if closed or 0 <= k < m:
                    self.arms.append((crossing.index, name, r, k % m, h,
                                      math.cos(problem.half_cone(crossing))))
        self.vertices = np.arange(m) if closed else np.arange(1, m - 1)
        self.bends = np.stack([(self.vertices - 1) % m, self.vertices, (self.vertices + 1) % m], axis=1)
        self._index_arms()
        self._index_chain()

    def _index_arms(self):
        self.arm_points = np.array([(r, k) for _, _, r, k, _, _ in self.arms], dtype=int).reshape(-1, 2)
        self.arm_bisectors = np.array([h for *_, h, _ in self.arms]).reshape(-1, 2)
        self.arm_cosines = np.array([c for *_, c in self.arms])

    @property
    def count(self):
        return len(self.edges) + len(self.vertices) + len(self.arms)

    def subset(self, group):
        """The constraints that involve the points of `group` (the others are constant)."""
        inside = np.zeros(self.m, dtype=bool)
        inside[group] = True
        part = copy.copy(self)
        part.edges = self.edges[inside[self.edges[:, 0]] | inside[self.edges[:, 1]]]
        seen = inside[self.bends].any(axis=1)
        part.vertices, part.bends = self.vertices[seen], self.bends[seen]
        part.arms = [arm for arm in self.arms if inside[arm[2]] or inside[arm[3]]]
        part._index_arms()
        part._index_chain()
        return part

    def block(self, group):
        """(constraints of `group` on the points they read, those points' indices, the group's
        positions among them): the part's Jacobian columns are those points."""
        part = self.subset(group)
        points = np.unique(np.concatenate([part.edges.ravel(), part.bends.ravel(), part.arm_points.ravel(),
                                           np.asarray(group)]))
        if self.closed and len(points) < self.m:   # in order along the wire across vertex 0 too
            present = np.zeros(self.m, dtype=bool)
            present[points] = True
            starts = points[~present[(points - 1) % self.m]]
            if len(starts) == 1:
                points = (starts[0] + np.arange(len(points))) % self.m
        local = np.full(self.m, -1)
        local[points] = np.arange(len(points))
        part.m, part.edges, part.bends = len(points), local[part.edges], local[part.bends]
        part.edges, part.bends = part.edges[np.argsort(part.edges[:, 0])], part.bends[np.argsort(part.bends[:, 1])]
        part.arm_points = local[part.arm_points]
        part._index_chain()
        part.entries = part._entries()          # what _still_solved reads each sweep
        return part, points, local[np.asarray(group)]

    def _entries(self):
        """(row, point) of every Jacobian entry, in the order ``_terms`` gives them: each row
        names each point once (edges: b, a; bends: before, vertex, after; arms: k, r)."""
        edges, bends = len(self.edges), len(self.bends)
        bend_rows = edges + np.arange(bends)
        arm_rows = edges + bends + np.arange(len(self.arms))
        rows = np.concatenate([np.arange(edges), np.arange(edges), bend_rows, bend_rows, bend_rows,
                               arm_rows, arm_rows])
        points = np.concatenate([self.edges[:, 1], self.edges[:, 0], self.bends[:, 0], self.bends[:, 1],
                                 self.bends[:, 2], self.arm_points[:, 1], self.arm_points[:, 0]])
        return rows, points.astype(int)

    def _index_chain(self):
        """(first edge, first bend vertex) when the edges are p_i p_{i+1} and the bends at
        consecutive vertices, in order (an open wire, a block away from a closed wire's vertex
        0): their vectors are then slices of one difference; None otherwise."""
        edges, bends = len(self.edges), len(self.bends)
        self.chain = None
        if edges and bends:
            e0, b0 = int(self.edges[0, 0]), int(self.bends[0, 1])
            if b0 >= 1 and np.array_equal(self.edges[:, 0], np.arange(e0, e0 + edges)) and \
                    np.array_equal(self.edges[:, 1], self.edges[:, 0] + 1) and \
                    np.array_equal(self.bends, np.arange(b0, b0 + bends)[:, None] + np.array([-1, 0, 1])):
                self.chain = (e0, b0)

    def _terms(self, points):
        """(values (c,), the Jacobian's entries (``_entries`` order, 2))."""
        edges, bends = len(self.edges), len(self.bends)
        if self.chain is not None:
            e0, b0 = self.chain
            vectors = points[1:] - points[:-1]
            lengths = np.sqrt((vectors * vectors).sum(axis=1))
            units = vectors / lengths[:, None]
            l1, l2 = lengths[b0 - 1:b0 - 1 + bends, None], lengths[b0:b0 + bends, None]
            u1, u2 = units[b0 - 1:b0 - 1 + bends], units[b0:b0 + bends]
            lengths, units = lengths[e0:e0 + edges], units[e0:e0 + edges]
        else:
            a, b = self.edges[:, 0], self.edges[:, 1]
            vectors = points[b] - points[a]
            lengths = np.sqrt((vectors * vectors).sum(axis=1))
            units = vectors / lengths[:, None]
            e1 = points[self.bends[:, 1]] - points[self.bends[:, 0]]
            e2 = points[self.bends[:, 2]] - points[self.bends[:, 1]]
            l1 = np.sqrt((e1 * e1).sum(axis=1))[:, None]
            l2 = np.sqrt((e2 * e2).sum(axis=1))[:, None]
            u1, u2 = e1 / l1, e2 / l2
        # c = cos(alpha_max) - cos(theta); e1 = p_v - p_{v-1}, e2 = p_{v+1} - p_v
        cosine = (u1 * u2).sum(axis=1)
        d_e1 = (u2 - cosine[:, None] * u1) / l1
        d_e2 = (u1 - cosine[:, None] * u2) / l2
        values = [self.min_edge - lengths, self.cos_max_bend - cosine]
        terms = [-units, units, d_e1, d_e2 - d_e1, -d_e2]
        if self.arms:
            r, k = self.arm_points[:, 0], self.arm_points[:, 1]
            arm = points[k] - points[r]
            length = np.sqrt((arm * arm).sum(axis=1))[:, None]
            cosine_h = (arm * self.arm_bisectors).sum(axis=1) / length[:, 0]
            gradient = self.arm_bisectors / length - cosine_h[:, None] * arm / length ** 2
            values.append(self.arm_cosines - cosine_h)
            terms += [-gradient, gradient]
        return np.concatenate(values), np.concatenate(terms)

    def values(self, points):
        """The constraint values (c,) alone: no Jacobian built."""
        return self._terms(points)[0]

    def __call__(self, points):
        """(values (c,), jacobian (c, m, 2))."""
        values, terms = self._terms(points)
        rows, columns = self._entries()
        jacobian = np.zeros((self.count, self.m, 2))
        jacobian[rows, columns] = terms
        return values, jacobian

    def on(self, columns):
        """f(points) -> (values, d values / d points[columns] (c, 2 len(columns))): the Jacobian
        of a block's variables alone, filled in one assignment (no (c, m, 2) array)."""
        position = np.full(self.m, -1)
        position[columns] = np.arange(len(columns))
        rows, points = self._entries()
        keep = position[points] >= 0
        width = 2 * len(columns)
        flat = rows[keep] * width + 2 * position[points[keep]]
        size = self.count * width

        def evaluate(current):
            values, terms = self._terms(current)
            gradient = np.zeros(size)
            gradient[flat] = terms[keep, 0]
            gradient[flat + 1] = terms[keep, 1]
            return values, gradient.reshape(self.count, width)
        return evaluate


def arm_angles(shape, problem):
    """{(crossing, "before"|"after"): angle(p_{r+-1} - p_r, h*) + alpha(mu), half cone} in rad."""
    constraints = Constraints(problem, shape.vertex_of_crossing, shape.closed, len(shape.points2d))
    widening = friction_widening(problem.friction)
    out = {}
    for crossing, name, r, k, h, cos_cone in constraints.arms:
        arm = shape.points2d[k] - shape.points2d[r]
        angle = math.acos(float(np.clip(arm @ h / np.linalg.norm(arm), -1, 1)))
        out[(crossing, name)] = (angle + widening, math.acos(cos_cone) + widening)
    return out


def optimize(problem, max_evaluations=400, memory=None):
    """The TargetShape of one wire: eq. (3) solved with SLSQP from the paper's initial guess.

    memory: a dict kept between solves of the same wire with the same machine (the caller's,
    empty at first), which this solve leaves its stretches' solutions in, infeasible or not.
    A stretch whose initial points, crossing points included, are those of one solved before
    (the paper's initialization resamples each stretch between crossings apart, so making a
    crossing inactive leaves the other stretches' initial points as they were) starts from
    that solution, and its blocks' solves still stand under ``_still_solved``."""
    if problem.closed and len(problem.points) < 3:
        raise WireWBError("contour %d has fewer than 3 points" % problem.contour_id)
    blocked = blocked_crossings(problem)
    if blocked:
        first = blocked[0]
        raise WireWBError("contour %d: crossings %d and %d are %.1f mm apart along the wire, less than "
                          "two minimum feeds (2 x %.1f mm): no bend point fits between them; make "
                          "one inactive or scale the model by %.2f"
                          % (problem.contour_id, first[0], first[1], first[2], problem.min_edge,
                             scale_to_free(blocked, problem.min_edge)))
    initial, fixed, vertex_of = initial_polyline(problem)
    m = len(initial)
    if m < (3 if problem.closed else 2):
        raise WireWBError("contour %d is %.1f mm long: too short for the machine's %.1f mm feeds"
                          % (problem.contour_id, float(np.sum(np.linalg.norm(np.diff(initial, axis=0), axis=1))),
                             problem.min_edge))
    target = problem.frame.to_2d(problem.points)
    average = float(np.mean(np.linalg.norm(np.diff(np.vstack([initial, initial[:1]]) if problem.closed
                                                   else initial, axis=0), axis=1)))
    energy = Energy(target, target_normals(target, problem.closed), initial, problem.closed,
                    2.0 * average, problem.regularization, fixed)
    constraints = Constraints(problem, vertex_of, problem.closed, m)
    scale = objective_scale(average, problem.regularization)
    points = initial.copy()
    statuses, evaluations = [], 0
    previous, previous_violation = math.inf, math.inf
    parts = {}
    solved = _recall(memory, initial, points, fixed, problem, energy, scale, constraints, parts)
    for sweep in range(MAX_SWEEPS):
        for group in _blocks(_stretch_groups(fixed, problem.closed), sweep):
            key = tuple(group.tolist())
            if key not in parts:
                parts[key] = constraints.block(group)
            if _still_solved(solved.get(key), points, *parts[key]):
                continue
            points, status, count, near = _solve_group(points, group, energy, parts[key],
                                                       problem.regularization, scale, max_evaluations)
            statuses.append(status)
            evaluations += count
            if status in ("success", "converged"):
                solved[key] = _Solved(points, group, parts[key][1], near)
            else:
                solved.pop(key, None)
        e_d, e_r = energy.total(points)
        total = e_d + problem.regularization * e_r
        violation = constraints.values(points).max(initial=-np.inf)
        if violation <= 1e-6 and total >= previous * (1 - SWEEP_TOLERANCE):
            break
        if violation > 1e-6 and violation >= previous_violation * (1 - STALL_SHARE):
            break                  # SLSQP cannot reduce it: infeasible as posed (_shape says which)
        previous, previous_violation = total, violation
    if memory is not None:
        memory.update(key=_memory_key(problem), initial=initial, points=points, fixed=fixed, solved=solved,
                      objective=(energy.support, scale))
    status = max(set(statuses), key=statuses.count) if statuses else "no free point"
    points2d = points
    return _shape(problem, points2d, fixed, vertex_of, initial, energy, constraints, status, evaluations)


def objective_scale(average, regularization):
    """What SLSQP's objective is E times.  SLSQP starts from the identity as its Hessian: E
    divided by about its curvature at a point along the normal (4 |e| from E_d, D_i = d^2
    weighed by the point's two edges, plus 1.5 w_r for E_r: half its diagonal 3 w_r, a share
    set on the bench models) makes that start about right.  On the bench models it takes 2.2 times fewer evaluations than E
    scaled to about 1 (a start some 100 times too stiff), at the same energy."""
    return 1.0 / (4.0 * average + 1.5 * regularization)


def _stretch_groups(fixed, closed):
    """The free points between consecutive fixed ones (crossing points), one group each."""
    m = len(fixed)
    if not fixed.any():
        return [np.arange(m)]
    first = int(np.flatnonzero(fixed)[0])
    order = np.roll(np.arange(m), -first) if closed else np.arange(m)
    groups, current = [], []
    for index in order:
        if fixed[index]:
            if current:
                groups.append(np.array(current))
            current = []
        else:
            current.append(index)
    if current:
        groups.append(np.array(current))
    return groups


def _blocks(groups, sweep):
    """Stretches cut into blocks of at most BLOCK_POINTS points (SLSQP's work grows with the
    cube of its variables), the cuts shifted by half a block on odd sweeps so that blocks
    overlap from one sweep to the next."""
    out = []
    for group in groups:
        if len(group) <= BLOCK_POINTS:
            out.append(group)
            continue
        shift = (BLOCK_POINTS // 2) if sweep % 2 else 0
        starts = [0] + list(range(shift or BLOCK_POINTS, len(group), BLOCK_POINTS))
        out.extend(group[a:b] for a, b in zip(starts, starts[1:] + [len(group)]) if b > a)
    return out


class _Solved:
    """A block's last converged solve: the points it reads (its own, the held points of its
    energy, those its constraints read) as that solve left them."""

    def __init__(self, points, group, constraint_points, near):
        self.reads = np.union1d(constraint_points, near)
        self.after = points[self.reads]
        self.free = np.isin(self.reads, group) | np.isin(self.reads, near)   # E reads these

    def moved_to(self, mapping, reads, free):
        """This record for a new polyline whose point i was point mapping[i] here (-1: new);
        `reads`, `free` as in __init__ on the new indices.  A new point reads as moved."""
        record = copy.copy(self)
        record.reads, record.free = reads, free
        record.after = np.full((len(reads), 2), np.nan)
        old = mapping[reads]
        where = np.minimum(np.searchsorted(self.reads, old), len(self.reads) - 1)
        known = (old >= 0) & (self.reads[where] == old)
        record.after[known] = self.after[where[known]]
        return record


def _memory_key(problem):
    return (problem.contour_id, problem.closed, problem.min_edge, problem.max_bend, problem.friction,
            problem.spacing, problem.regularization)


def _stretch_spans(fixed, closed):
    """Per stretch (``_stretch_groups``), its free points with the fixed points that end it."""
    m = len(fixed)
    out = []
    for group in _stretch_groups(fixed, closed):
        before, after = group[0] - 1, group[-1] + 1
        out.append(np.array(([before % m] if closed or before >= 0 else []) + list(group) +
                            ([after % m] if closed or after < m else []), dtype=int))
    return out


def _recall(memory, initial, points, fixed, problem, energy, scale, constraints, parts):
    """The block records that an earlier solve in `memory` left for the stretches whose
    initial points are the same as now, those stretches started (in `points`) where that
    solve left them; {} when none.  The records stand only for the same objective: the MLS
    support (twice the mean initial edge) and the scale change when a dropped crossing
    resamples a stretch, and then only the starting points are kept."""
    if not memory or memory.get("key") != _memory_key(problem):
        return {}
    same_objective = memory.get("objective") == (energy.support, scale)
    before = {memory["initial"][span].tobytes(): span for span in _stretch_spans(memory["fixed"], problem.closed)}
    mapping = np.full(len(initial), -1)
    for span in _stretch_spans(fixed, problem.closed):
        old = before.get(initial[span].tobytes())
        if old is not None:
            mapping[span] = old
            points[span] = memory["points"][old]
    inverse = np.full(len(memory["initial"]), -1)
    inverse[mapping[mapping >= 0]] = np.flatnonzero(mapping >= 0)
    solved = {}
    for key, record in memory["solved"].items() if same_objective else ():
        group = inverse[np.asarray(key)]
        if (group < 0).any():
            continue
        key = tuple(group.tolist())
        if key not in parts:
            parts[key] = constraints.block(group)
        near = np.unique(energy.edges[np.isin(energy.edges, group).any(axis=1)])
        reads = np.union1d(parts[key][1], near)
        solved[key] = record.moved_to(mapping, reads, np.isin(reads, near))
    return solved


def _still_solved(record, points, part, constraint_points, group_columns):
    """Whether a block's last converged solve still stands, so solving it again is skipped:
    nothing it reads has moved since, or only held points that its energy does not read
    and whose every constraint is strictly inactive now (INACTIVE_MARGIN).  The objective is
    then the same and the constraints active at its solution are the same functions, so the
    solution is still a KKT point of the block's problem (a re-solve from it stops within
    XTOL_MM)."""
    if record is None:
        return False
    moved = np.any(points[record.reads] != record.after, axis=1)
    if not moved.any():
        return True
    if moved[record.free].any():
        return False
    local = np.flatnonzero(np.isin(constraint_points, record.reads[moved]))
    rows, columns = part.entries
    touched = np.unique(rows[np.isin(columns, local)])
    return bool(np.all(part.values(points[constraint_points])[touched] <= -INACTIVE_MARGIN))


def _preconditioner(block_energy, points, group, scale, regularization):
    """R^-1, R^T R about the Hessian of SLSQP's objective in the block's points: SLSQP then
    solves for y with x = x_0 + R^-1 y, whose Hessian is about the identity it starts from
    (the scalar ``objective_scale`` only matches a point's curvature along its normal; along
    the wire E is some hundred times flatter).  E_d: 2 (|e_in| + |e_out|) n n^T at a point,
    n the normal of the target point nearest to it; w_r E_r: 2 w_r L^T L (L the Laplacian's
    columns of the block); plus PRECONDITION_RIDGE of the mean diagonal, so that a direction
    that neither sees stays about as stiff as the others.  On the bench models this takes
    2.2 times fewer evaluations than ``objective_scale`` alone, at the same energy."""
    energy = block_energy.energy
    g = len(group)
    _, nearest = energy.tree.query(points[group])
    normals = energy.normals[nearest]
    lengths = np.linalg.norm(np.diff(np.vstack([points, points[:1]]) if energy.closed else points, axis=0), axis=1)
    if energy.closed:
        incident = lengths[group] + lengths[group - 1]
    else:
        padded = np.concatenate([[0.0], lengths, [0.0]])
        incident = padded[group] + padded[group + 1]
    hessian = np.zeros((2 * g, 2 * g))
    hessian[0::2, 0::2] = hessian[1::2, 1::2] = 2.0 * regularization * (block_energy.lap_block.T @ block_energy.lap_block)
    x, y = 2 * np.arange(g), 2 * np.arange(g) + 1
    weight = 2.0 * incident
    hessian[x, x] += weight * normals[:, 0] ** 2
    hessian[y, y] += weight * normals[:, 1] ** 2
    hessian[x, y] += weight * normals[:, 0] * normals[:, 1]
    hessian[y, x] = hessian[x, y]
    every = np.arange(2 * g)
    hessian[every, every] += PRECONDITION_RIDGE * max(float(np.trace(hessian)) / (2 * g), 1e-12)
    try:
        inverse, info = scipy.linalg.lapack.dtrtri(np.linalg.cholesky(scale * hessian).T)
        if info == 0:
            return inverse
    except np.linalg.LinAlgError:
        pass
    return np.eye(2 * g)


def _solve_group(points, group, energy, block, regularization, scale, max_evaluations):
    """SLSQP on one stretch's points, the others held: with the crossing points fixed and the
    Laplacian taken at free points, E and the constraints split by stretch except for the bend
    at a crossing point, which the next sweep sees with both sides updated.  `block`: the
    constraints' ``block(group)``.  (points, status, evaluations, the points E reads)."""
    base = points.copy()

    def points_of(x):
        current = base.copy()
        current[group] = x.reshape(-1, 2)
        return current

    constraints, constraint_points, group_columns = block
    block_energy = BlockEnergy(energy, base, group)

    start = base[group].ravel()
    inverse = _preconditioner(block_energy, base, group, scale, regularization)   # x = start + inverse y

    def objective(y, grad):
        e_d, e_r, gradient = block_energy((start + inverse @ y).reshape(-1, 2))
        if grad.size:
            grad[:] = scale * (gradient.ravel() @ inverse)
        return scale * (e_d + regularization * e_r)

    held = base[constraint_points]
    evaluate = constraints.on(group_columns)

    def constraint(result, y, grad):
        current = held.copy()
        current[group_columns] = (start + inverse @ y).reshape(-1, 2)
        values, jac = evaluate(current)
        result[:] = values
        if grad.size:
            grad[:] = jac @ inverse

    opt = nlopt.opt(nlopt.LD_SLSQP, 2 * len(group))
    opt.set_min_objective(objective)
    opt.add_inequality_mconstraint(constraint, [CONSTRAINT_TOLERANCE] * constraints.count)
    opt.set_xtol_abs(XTOL_MM / np.abs(inverse).sum(axis=1).max())    # no point moves more than XTOL_MM
    opt.set_ftol_rel(FTOL_REL)
    opt.set_maxeval(max_evaluations)
    try:
        x = start + inverse @ opt.optimize(np.zeros(len(start)))
        status = {nlopt.SUCCESS: "success", nlopt.FTOL_REACHED: "converged",
                  nlopt.XTOL_REACHED: "converged", nlopt.MAXEVAL_REACHED: "evaluation limit"}.get(
            opt.last_optimize_result(), "stopped (%d)" % opt.last_optimize_result())
    except (nlopt.RoundoffLimited, RuntimeError) as exc:   # nlopt's SLSQP gives up: keep the start
        x, status = base[group].ravel(), "solver stopped (%s)" % exc
    return points_of(np.asarray(x)), status, opt.get_numevals(), block_energy.near


def _infeasible(problem, constraints, values, worst, points2d, vertex_of, status):
    """InfeasibleShape naming the violated constraint and the crossing nearest to it."""
    edges, bends = len(constraints.edges), constraints.count - len(constraints.edges) - len(constraints.arms)
    if worst >= edges + bends:
        crossing, name = constraints.arms[worst - edges - bends][:2]
        what = "the contact angle at crossing %d (%s edge)" % (crossing, name)
    else:
        vertex = int(constraints.edges[worst][0]) if worst < edges else \
            (worst - edges + (0 if constraints.closed else 1))
        what = ("an edge shorter than %.1f mm" % problem.min_edge if worst < edges
                else "a bend beyond %.0f deg" % math.degrees(problem.max_bend))
        crossing = None
        if vertex_of:
            m = len(points2d)
            crossing = min(vertex_of, key=lambda k: min((vertex_of[k] - vertex) % m, (vertex - vertex_of[k]) % m))
    return InfeasibleShape("contour %d: no target shape meets the constraints (%s, after %s); scale the "
                           "model up, space the planes further apart or choose a machine with a larger "
                           "bend angle" % (problem.contour_id, what, status), crossing)


def _shape(problem, points2d, fixed, vertex_of, initial, energy, constraints, status, evaluations):
    values = constraints.values(points2d)
    worst = int(np.argmax(values)) if len(values) else 0
    if len(values) and values[worst] > 1e-6:
        raise _infeasible(problem, constraints, values, worst, points2d, vertex_of, status)
    points = problem.frame.to_3d(points2d)
    for crossing in problem.active:
        points[vertex_of[crossing.index]] = crossing.point     # exactly x_c
    vertices, angles = bend_angles(points2d, problem.closed)
    tolerance = math.radians(ACTIVE_TOLERANCE_DEG)
    shape = TargetShape(
        problem.contour_id, problem.closed, problem.frame, points2d, points, dict(vertex_of), fixed,
        initial, problem.min_edge, math.degrees(problem.max_bend),
        active_bends=[int(v) for v, a in zip(vertices, angles) if a >= problem.max_bend - tolerance],
        active_contacts=[], max_deviation=0.0, iterations=evaluations, status=status)
    shape.active_contacts = [list(key) for key, (angle, bound) in arm_angles(shape, problem).items()
                             if angle >= bound - tolerance]
    from ..geometry.polyline import distance_to_polyline
    shape.max_deviation = float(distance_to_polyline(points, problem.points, problem.closed).max())
    e_d, e_r = energy.total(points2d)
    shape.energy = {"distance": e_d, "regularizer": e_r, "w_r": problem.regularization}
    return shape
