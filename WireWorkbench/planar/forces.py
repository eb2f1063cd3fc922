"""Internal contact forces: the preload of the assembled wires (Miguel et al. 2016, 4.4, eqs (6)-(8)).

    maximize   G(a) = G_stb(a) + G_asm(a)                                  (6)
    subject to M a = 0,  |t_v| <= t_max at every point of every wire,  a >= 0

- M: the contact model's columns of the active crossings, built from the
  edges incident to each crossing point of the target shapes (contact.py,
  ``incident_model``): the pyramid the wire really has there.
- G_stb (7) = sum over wires and their crossings of |f_k . n_k|, n_k the
  contact normal (the planes' common line t at the crossing, along which the
  two wires press on each other); the two wires see opposite forces, so each
  crossing counts twice.  Every pyramid vector of a crossing points to the
  same side of t, so the absolute value is a fixed sign and G_stb is linear.
- G_asm (8) = -sum_s |M_s a_s|^2 over the intermediate assembly steps s (the
  wires placed so far and the crossings among them), torque rows divided by
  the structure's size so the residual is in newtons; weighted by 1/f_ref,
  f_ref = t_max / size (the force that makes t_max over the structure's
  size), so that both terms are newtons.  Our choice: the paper adds them
  without saying how it weighs them.
- t_v (section 4.4) = sum_{k after v} (x_v - x_k) x f_k^(i), walking each wire
  from its cut (``order`` gives the vertex order): the bending moment the
  contact forces put on the wire at v.  The constraint bounds its full 3D
  norm, as the paper writes (the in-plane part is what the rest shape
  absorbs; the rest is stricter than needed).
- M a = 0 is imposed on an orthonormal basis of M's row space (the rows of
  M are dependent: the forces of all wires add up to zero).

Eq. (6) is convex (a linear term minus a convex quadratic, norm bounds, linear
equalities), so it is solved as such: a sequence of LPs on its outer
approximation by cutting planes (``OuterApproximation``), which converges to
the global optimum and bounds it from above, so the gap is known
(``optimality_gap``, N); each LP is the last one with its new cuts added,
started from the last one's basis (lp.py).  SLSQP, used before, stopped at points of the
boundary that were not optimal and left a crossing without preload on the
400 mm test sphere.  G_stb is linear, so the optimum is rarely unique, and
which crossings share the preload decides what load the structure holds:
given the gravity cases, among the preloads within PRELOAD_TOLERANCE
(1 %) of the optimum the one that holds the most weight in the worst
orientation is taken (``hold_most``, load_capacity.GravityCases.most_holding), a figure
with one optimal value.  t_max = fraction x the material's plastic limit
(Table 1's maximum torque; the paper's 30 %, 60 %, 100 %).
"""
import math
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import WireWBError
from ..units import mm_to_m
from .lp import LP
from .stability import equilibrated

DEFAULT_TORQUE_FRACTION = 0.6
PRELOAD_TOLERANCE = 0.01    # the preload may give up this share of G to hold more weight
CUT_TOLERANCE = 1e-6       # share of t_max (and of G_asm) an LP point may pass its constraint by
MAX_CUT_ROUNDS = 300
TORQUE_STRIDE = 4          # walked points whose moments are boxed before any cut
UPPER_FORCE = 1e3          # bound on every coefficient, in f_ref


@dataclass
class ForceProblem:
    matrix: np.ndarray           # (6P, n) M of the active columns (SI: N, N.m)
    crossing_of_column: np.ndarray  # (n,) crossing index of each column
    normals: dict                # crossing index -> contact normal t (3,)
    points_m: dict               # crossing index -> x_c (3,) m
    wire_of_crossing: dict       # crossing index -> (wire position a, wire position b)
    vertex_points_m: list        # per wire position: (V, 3) m, in walking order from the cut
    crossings_in_order: list     # per wire position: [(walk index, crossing index)], walking order
    steps: list                  # per intermediate assembly step: wire positions placed
    t_max: float                 # N.m
    size_m: float                # structure size (bounding-box diagonal), m
    walked_vertices: list = None  # per wire position: the polyline vertex of each walked point


@dataclass
class ForceResult:
    coefficients: np.ndarray     # a (n,)
    forces: dict                 # crossing index -> force on wire a (3,), N (on b: minus it)
    max_torque: list             # per wire position: max |t_v|, N.m
    stability_term: float        # G_stb, N
    assembly_residual: float     # sum_s |M_s a_s|^2, N^2
    status: str
    evaluations: int             # LPs solved
    optimality_gap: float = 0.0  # N: the LPs' upper bound on G minus the G reached
    holding_factor: object = None  # the gravity factor the preload was chosen for (None: not asked)
    objective: float = 0.0       # N: G of eq. (6) at its optimum (before the choice for gravity)
    cuts: object = None          # CutSet: the outer approximation's cutting planes
    optimum: object = None       # Optimum: eq. (6)'s, for hold_most (None in hold_most's result)


def force_rows(problem, wire):
    """(3, n) force on `wire` per unit coefficient of each column."""
    return problem.matrix[6 * wire:6 * wire + 3]


def torque_operator(problem, wire):
    """(V, 3, n): t_v = T[v] @ a, the moment at each walked vertex of `wire` (section 4.4)."""
    points = problem.vertex_points_m[wire]
    rows = force_rows(problem, wire)
    operator = np.zeros((len(points), 3, problem.matrix.shape[1]))
    for walk_index, crossing in problem.crossings_in_order[wire]:
        columns = problem.crossing_of_column == crossing
        lever = points[:walk_index] - problem.points_m[crossing]        # vertices before k
        force = rows[:, columns]                                        # (3, 4)
        operator[:walk_index][:, :, columns] += np.cross(lever[:, :, None], force[None, :, :], axis=1)
    return operator


def normal_rows(matrix, crossing_of_column, normals, wire_of_crossing):
    """(C, n): each crossing's normal force |f_k . n_k| per coefficient (crossings sorted).
    Every pyramid vector of a crossing points to the same side of t: a fixed sign."""
    crossings = sorted(normals)
    rows = np.zeros((len(crossings), matrix.shape[1]))
    for row, crossing in enumerate(crossings):
        columns = crossing_of_column == crossing
        wire = wire_of_crossing[crossing][0]
        along = normals[crossing] @ matrix[6 * wire:6 * wire + 3][:, columns]
        rows[row, columns] = np.sign(along.sum()) * along
    return rows


def stability_vector(problem):
    """c with G_stb = c . a (eq. (7)), both wires of each crossing counted."""
    return 2.0 * normal_rows(problem.matrix, problem.crossing_of_column, problem.normals,
                             problem.wire_of_crossing).sum(axis=0)


def _newton_rows(problem):
    """Per-row scale turning torque rows into newtons (divided by the structure's size)."""
    scale = np.ones(problem.matrix.shape[0])
    for wire in range(problem.matrix.shape[0] // 6):
        scale[6 * wire + 3:6 * wire + 6] = 1.0 / problem.size_m
    return scale


def assembly_operators(problem):
    """M_s of each intermediate step (rows of its wires, columns of its crossings; newtons)."""
    scaled = problem.matrix * _newton_rows(problem)[:, None]
    operators = []
    for wires in problem.steps:
        inside = set(wires)
        rows = np.concatenate([np.arange(6 * w, 6 * w + 6) for w in wires])
        columns = np.array([all(w in inside for w in problem.wire_of_crossing[c])
                            for c in problem.crossing_of_column])
        operator = np.zeros((len(rows), problem.matrix.shape[1]))
        operator[:, columns] = scaled[np.ix_(rows, columns)]
        operators.append(operator)
    return operators


@dataclass
class CutSet:
    """Cutting planes of an OuterApproximation in a form another walk of the same wires can use.
    The parabola cuts of G_asm do not depend on where the wires are cut (rows, bounds over b, s);
    a moment cut is a unit direction d at one vertex of one wire, d . t_v <= t_max, valid
    whatever the walk (|d| = 1), so it is kept as (wire position, vertex, d) and turned into a
    row with the torque operator of the walk at hand."""
    parabola_rows: list
    parabola_bounds: list
    moment_keys: list            # (wire position, polyline vertex) per moment cut
    moment_directions: list      # (3,) per moment cut


class OuterApproximation:
    """Kelley's cutting planes for the convex part of eq. (6), in b = a / f_ref.

    Variables x = (b (n), s (r), extra columns given per solve).  |t_v| <= t_max becomes
    d . (T_v b) <= t_max / f_ref for unit directions d (the box's six at every
    TORQUE_STRIDE-th walked point to begin with, then the direction of every violated
    moment); G_asm / f_ref = |R b|^2 (R: the steps' operators stacked, times sqrt f_ref) is sum_i s_i with
    s_i >= (R_i b)^2 cut by tangents, one parabola per row, which converges in a few
    rounds where one cut of the whole quadratic takes hundreds.  Every LP (HiGHS) is
    an outer approximation, so its optimum bounds the true one from above; cuts are
    added until no moment passes t_max and no s_i its parabola by more than CUT_TOLERANCE."""

    def __init__(self, problem, torque, assembly, equality, null_basis, checkpoint=None):
        self.n = problem.matrix.shape[1]
        self.keys = [(wire, int(v)) for wire, vertices in enumerate(problem.walked_vertices or [])
                     for v in vertices]        # of each torque row, when the walks are known
        self.checkpoint = checkpoint or (lambda: None)   # called before every LP: raises to stop
        self.null_basis = null_basis
        self.f_ref = problem.t_max / problem.size_m
        self.torque = torque * (self.f_ref / problem.t_max)          # (V, 3, n), moments in t_max
        rows = np.vstack(assembly) if assembly else np.zeros((0, self.n))
        self.factor = np.sqrt(self.f_ref) * rows[np.abs(rows).max(axis=1, initial=0.0) > 0]   # R (r, n)
        self.r = len(self.factor)
        self.width = self.n + self.r
        self.equality = equality
        sampled = self.torque[::TORQUE_STRIDE].reshape(-1, self.n)
        box = np.hstack([np.vstack([sampled, -sampled]), np.zeros((2 * len(sampled), self.r))])
        self.rows, self.bounds = [box], [np.ones(len(box))]
        self.parabola_rows, self.parabola_bounds, self.moment_rows, self.moment_directions = [], [], [], []
        self.lps = 0
        self.pushed = weakref.WeakKeyDictionary()   # LP -> how many blocks of self.rows it holds

    def cut_set(self):
        rows = np.concatenate(self.moment_rows) if self.moment_rows else np.zeros(0, dtype=int)
        return CutSet(list(self.parabola_rows), list(self.parabola_bounds),
                      [self.keys[i] for i in rows] if self.keys else [], list(self.moment_directions))

    def adopt(self, cuts):
        """Start from the cutting planes of `cuts` (a CutSet of the same wires and crossings)."""
        self.rows += cuts.parabola_rows
        self.bounds += cuts.parabola_bounds
        self.parabola_rows += cuts.parabola_rows
        self.parabola_bounds += cuts.parabola_bounds
        row_of = {key: i for i, key in reversed(list(enumerate(self.keys)))}
        pairs = [(row_of[key], d) for key, d in zip(cuts.moment_keys, cuts.moment_directions) if key in row_of]
        if pairs:
            self._add_moment_cuts(np.array([i for i, _ in pairs]), np.array([d for _, d in pairs]))

    def _add_moment_cuts(self, over, directions):
        """d . (T_v b) <= 1 (t_max) at the torque rows `over`."""
        cuts = np.zeros((len(over), self.width))
        cuts[:, :self.n] = np.einsum("vk,vkn->vn", directions, self.torque[over])
        self.rows.append(cuts)
        self.bounds.append(np.ones(len(over)))
        self.moment_rows.append(over)
        self.moment_directions += list(directions)

    def moments(self, b):
        return self.torque @ b if len(self.torque) else np.zeros((0, 3))

    def assembly(self, b):
        """G_asm / f_ref at b."""
        return float(np.sum((self.factor @ b) ** 2))

    def new_lp(self, cost, lower=(), upper=()):
        """An LP over (b, s) and extra columns (bounds `lower`, `upper`) with M a = 0 in it;
        ``solve`` brings it the cutting planes."""
        lp = LP(cost, np.concatenate([np.zeros(self.width), lower]),
                np.concatenate([np.full(self.n, UPPER_FORCE), np.full(self.r, np.inf), upper]), "preload LP")
        if len(self.equality):
            lp.add_rows(self.equality, 0.0, equal=True)
        self.pushed[lp] = 0
        return lp

    def solve(self, lp, rounds=MAX_CUT_ROUNDS):
        """min over `lp` (``new_lp``) with the cuts, at most `rounds` LPs, each adding the cuts
        its point violates; (x, converged).  HiGHS starts each from the last one's basis."""
        for _ in range(rounds):
            self.checkpoint()
            for rows, bounds in zip(self.rows[self.pushed[lp]:], self.bounds[self.pushed[lp]:]):
                lp.add_rows(rows, bounds)
            self.pushed[lp] = len(self.rows)
            x = lp.solve()
            self.lps += 1
            if not self._cut(x[:self.n], x[self.n:self.width]):
                return x, True
        return x, False

    def _cut(self, b, s):
        """Add the cuts b violates; False when it violates none (within CUT_TOLERANCE)."""
        moments = self.moments(b)
        sizes = np.linalg.norm(moments, axis=1)
        over = np.flatnonzero(sizes > 1.0 + CUT_TOLERANCE)
        if len(over):
            self._add_moment_cuts(over, moments[over] / sizes[over, None])
        values = self.factor @ b
        short = np.flatnonzero(values ** 2 > s + CUT_TOLERANCE * max(1.0, float(values @ values)))
        if len(short):                             # s_i >= 2 v_i (R_i b) - v_i^2
            cuts = np.zeros((len(short), self.width))
            cuts[:, :self.n] = 2.0 * values[short, None] * self.factor[short]
            cuts[np.arange(len(short)), self.n + short] = -1.0
            self.rows.append(cuts)
            self.bounds.append(values[short] ** 2)
            self.parabola_rows.append(cuts)
            self.parabola_bounds.append(values[short] ** 2)
        return bool(len(over) or len(short))

    def feasible(self, b):
        """b projected on M a = 0, a >= 0 (what the LP leaves of M a within its tolerance), then
        scaled down until no moment passes t_max (a uniform scale keeps both)."""
        b = _project_feasible(b, self.equality, self.null_basis)
        largest = float(np.linalg.norm(self.moments(b), axis=1).max(initial=0.0))
        return b / largest if largest > 1.0 else b

    def near_optimum_row(self, stability, value):
        """(row over (b, s), bound): G_stb - G_asm >= (1 - PRELOAD_TOLERANCE) value, in f_ref."""
        return np.concatenate([-stability, np.ones(self.r)]), -(1.0 - PRELOAD_TOLERANCE) * value


@dataclass
class Optimum:
    """What eq. (6)'s optimum leaves for the choice among near-optimal preloads (``hold_most``)."""
    outer: OuterApproximation
    stability: np.ndarray        # c of G_stb, per coefficient
    b: np.ndarray                # the optimal preload, in f_ref
    value: float                 # G at b, in f_ref
    upper: float                 # the last LP's bound on G, in f_ref
    converged: bool
    operators: list              # per wire position: torque_operator


def optimize_forces(problem, checkpoint=None, known_cuts=None):
    """The ForceResult of eq. (6)'s optimum, as a sequence of LPs (``OuterApproximation``).
    `checkpoint()` is called before every LP (it raises to stop: the GUI's Stop); `known_cuts`
    (a ForceResult.cuts of the same wires and crossings, walked from these cuts or others) are
    the cutting planes to start from."""
    n = problem.matrix.shape[1]
    if n == 0:
        raise WireWBError("no active crossing: the wires do not press on each other anywhere")
    if not (problem.t_max > 0 and math.isfinite(problem.t_max)):
        raise WireWBError("the torque limit must be positive, got %g N.m" % problem.t_max)
    stability = stability_vector(problem)
    asm = assembly_operators(problem)
    scaled = equilibrated(problem.matrix)
    u, singular, vt = np.linalg.svd(scaled, full_matrices=False)
    rank = int(np.sum(singular > 1e-9 * singular[0])) if singular.size and singular[0] > 0 else 0
    equality = vt[:rank]                                  # orthonormal rows, same null space as M
    operators = [torque_operator(problem, w) for w in range(len(problem.vertex_points_m))]
    torque = np.concatenate(operators, axis=0) if operators else np.zeros((0, 3, n))
    outer = OuterApproximation(problem, torque, asm, equality, vt[rank:], checkpoint)
    if known_cuts is not None:
        outer.adopt(known_cuts)
    x, converged = outer.solve(outer.new_lp(np.concatenate([-stability, np.ones(outer.r)])))
    upper = float(stability @ x[:n] - x[n:outer.width].sum())
    b = outer.feasible(x[:n])
    optimum = Optimum(outer, stability, b, float(stability @ b) - outer.assembly(b), upper, converged, operators)
    return _force_result(problem, optimum, b, None, converged)


def hold_most(problem, result, gravity):
    """The ForceResult of the preload within PRELOAD_TOLERANCE of eq. (6)'s optimum (`result`,
    ``optimize_forces``'s) that holds the most weight in the worst orientation
    (load_capacity.GravityCases.most_holding); eq. (6)'s optimum itself when it has no preload."""
    optimum = result.optimum
    if optimum.value <= 0:
        chosen = _force_result(problem, optimum, optimum.b, None, optimum.converged)
    else:
        b, holding, converged = gravity.most_holding(optimum.outer, optimum.stability, optimum.b, optimum.value)
        chosen = _force_result(problem, optimum, b, holding, optimum.converged and converged)
    chosen.optimum = None          # its LPs are done with: what the result keeps stays small
    return chosen


def _force_result(problem, optimum, b, holding, converged):
    outer = optimum.outer
    a = outer.f_ref * b
    maxima = [float(np.linalg.norm(op @ a, axis=1).max(initial=0.0)) for op in optimum.operators]
    forces = {}
    for crossing, (wire_a, _) in problem.wire_of_crossing.items():
        columns = problem.crossing_of_column == crossing
        forces[crossing] = force_rows(problem, wire_a)[:, columns] @ a[columns]
    return ForceResult(a, forces, maxima, float(optimum.stability @ a), outer.assembly(b) * outer.f_ref,
                       "converged" if converged else "cut rounds limit", outer.lps,
                       outer.f_ref * max(optimum.upper - optimum.value, 0.0), holding,
                       outer.f_ref * optimum.value, outer.cut_set(), optimum)


def _project_feasible(a, equality, null_basis):
    """The nearest a' >= 0 in the null space of M to a (a few alternating projections)."""
    if not len(equality) or not np.any(a):
        return a
    for _ in range(50):
        if np.linalg.norm(equality @ a) <= 1e-12 * np.linalg.norm(a) * np.abs(equality).max():
            break
        a = null_basis.T @ (null_basis @ a)
        a = np.clip(a, 0.0, None)
    return a


def problem_from(model, signs, walks, order, t_max, structure_size_mm, walked_vertices=None):
    """The ForceProblem of a contact model and the wires' walking orders.

    walks: per wire position, (points (V, 3) mm in walking order, {crossing index: walk index}).
    order: assembly order as wire positions.  walked_vertices: per wire position, the polyline
    vertex of each walked point (lets the cutting planes carry over to another cut).
    """
    signs = np.asarray(signs)
    active = np.flatnonzero(signs != 0)
    columns = np.concatenate([np.arange(4 * k, 4 * k + 4) for k in active]) if len(active) else \
        np.zeros(0, dtype=int)
    matrix = model.matrix(signs, realized=False)
    crossing_of_column = np.repeat(active, 4)
    assert matrix.shape[1] == len(columns)
    normals = {int(k): model.crossings[k].line for k in active}
    points = {int(k): mm_to_m(np.asarray(model.crossings[k].point, dtype=float)) for k in active}
    pairs = {int(k): (int(model.pairs[k][0]), int(model.pairs[k][1])) for k in active}
    vertex_points, crossings_in_order = [], []
    for points_mm, walk_of_crossing in walks:
        vertex_points.append(mm_to_m(np.asarray(points_mm, dtype=float)))
        crossings_in_order.append(sorted((w, int(k)) for k, w in walk_of_crossing.items() if k in normals))
    steps = [list(order[:count]) for count in range(2, len(order))]
    return ForceProblem(matrix, crossing_of_column, normals, points, pairs, vertex_points,
                        crossings_in_order, steps, t_max, mm_to_m(structure_size_mm), walked_vertices)
