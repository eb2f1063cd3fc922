"""How much load a structure holds: the rigid test's margin and the gravity factor under preload.

Two figures a user can act on (Miguel et al. 2016, sections 4.1, 4.4 and 6):

- Margin of the rigid test.  LP (1) for every load of the paper's basis L
  (section 4.2) and their negative sum, each scaled to 1 N (torques to 1 N
  times the structure's size): the margin is the largest sum(a) / |l| among
  them, how many times the load the contact forces must be.  A free motion
  makes it infinite; near one it is huge (the LP then balances the load with
  forces the wires cannot give).  Above MARGIN_LIMIT the structure counts as
  not stable.
- Gravity factor.  The rigid test lets contact forces grow without bound;
  real wires press on each other only as hard as their elastic preload (the
  forces of eq. (6)) makes them, which is why, as the paper notes in section
  6, rigid-stable contours do not resist gravity without it.  So under load
  each crossing may redistribute its force within its pyramid but its normal
  force (along the contact normal t) may not exceed the preload's.  For a
  direction d the factor is the largest lambda with a >= 0, M a = -lambda w(d)
  (w: the wires' weight from the material's density and diameter, one wire
  held: rows dropped) and those caps: one LP.  The figure is the smallest
  over GRAVITY_DIRECTIONS directions spread on the sphere (a Fibonacci set)
  and over which wire is held (each in turn): the worst orientation.  A
  structure with a factor below GRAVITY_THRESHOLD (its own weight) is not
  stable.  This bound is conservative: a contact can in fact press harder
  by deforming the wires further.  The cases are solved as block-diagonal
  LPs (``GravityCases.factors``); the preload is chosen to make the smallest of
  them largest (``GravityCases.most_holding``).  A case solved before for other
  caps is first re-solved on the vertex its last LP ended at
  (``GravityCases.resolved``): when that point is still feasible and reaches the
  bound of one of the case's earlier dual solutions (the dual's feasible set does
  not depend on the caps), it is the optimum, certified, with no LP.
"""
import heapq
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.linalg import lstsq
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from ..errors import WireWBError
from .forces import normal_rows
from .stability import _row_scale, gravity_load, load_basis

MARGIN_LIMIT = 1000.0          # sum(a) / |l| beyond this: a free motion in practice
GRAVITY_THRESHOLD = 1.0        # times the structure's own weight
GRAVITY_DIRECTIONS = 48
MAX_FACTOR = 1e6
MAX_CASE_LPS = 40             # LPs of most_holding (each adds cuts, cases or both)
CASES_PER_ROUND = 3
CASES_PER_LP = 24
SEED_DIRECTIONS = 12           # spread directions solved first: their cones bound the others
CASE_TOLERANCE = 1e-3          # the preload's worst case within this share of the LP's bound
BOUND_SAFETY = 1e-6            # lower bounds given up by this share: the LPs' own tolerance
ROUNDING = 1e-12               # relative size below which a cone weight or a force is rounding, not a value
REUSE_CERTIFICATE = 1e-9       # a re-solved vertex within this share of a dual bound is the optimum
REUSE_FEASIBILITY = 1e-9       # share of the balance a re-solved vertex may miss (and of a cap it is scaled back from)


@dataclass
class Capacity:
    margin: float
    gravity_factor: float
    worst_direction: list
    worst_held_wire: object


def fibonacci_directions(count):
    index = np.arange(count) + 0.5
    z = 1.0 - 2.0 * index / count
    angle = np.pi * (1.0 + 5.0 ** 0.5) * index
    radius = np.sqrt(1.0 - z ** 2)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), z], axis=1)


def rigid_margin(matrix, wire_count, size_m):
    """max over the load basis of min sum(a) / |l| (LP (1)); inf when some load is not held.
    One block-diagonal LP for all the loads: its blocks share nothing, so each sum(a) is its
    own minimum (the same answers as stability.stable_under_load per load, one call)."""
    loads = load_basis(wire_count)
    per_row = np.tile(np.array([1.0, 1.0, 1.0, size_m, size_m, size_m]), wire_count)
    scale = _row_scale(matrix)
    scaled = sparse.csr_matrix(matrix / scale[:, None])
    count, n = loads.shape[1], matrix.shape[1]
    if n == 0:
        return float("inf")
    right = np.concatenate([-(column * per_row) / scale for column in loads.T])
    result = linprog(np.ones(count * n), A_eq=block_diagonal([scaled] * count),
                     b_eq=right, bounds=(0, None), method="highs")
    if result.status != 0:
        return float("inf")
    totals = result.x.reshape(count, n).sum(axis=1)
    return float(np.max(totals / np.linalg.norm(loads, axis=0)))


def block_diagonal(blocks):
    """The block-diagonal CSR matrix of CSR blocks (what sparse.block_diag gives), from their
    arrays at once: scipy's goes through a COO matrix per block, which cost more than the
    gravity LPs' own set-up."""
    rows = np.cumsum([0] + [block.shape[0] for block in blocks])
    columns = np.cumsum([0] + [block.shape[1] for block in blocks])
    pointers = np.concatenate([[0]] + [block.indptr[1:] + offset for block, offset in
                                       zip(blocks, np.cumsum([0] + [block.nnz for block in blocks[:-1]]))])
    indices = np.concatenate([block.indices + offset for block, offset in zip(blocks, columns[:-1])])
    data = np.concatenate([block.data for block in blocks])
    return sparse.csr_matrix((data, indices, pointers), shape=(rows[-1], columns[-1]))


def _cone(directions, corners, target):
    """(3 directions among `corners` whose cone holds directions[target], their weights nu >= 0)
    from the corners' convex hull (unit vectors around the origin), or None."""
    if len(corners) < 4:
        return None
    try:
        triangles = np.asarray(corners)[ConvexHull(directions[corners]).simplices]
        weights = np.linalg.solve(np.transpose(directions[triangles], (0, 2, 1)),
                                  np.broadcast_to(directions[target][:, None], (len(triangles), 3, 1)))[..., 0]
    except (QhullError, np.linalg.LinAlgError):
        return None
    inside = np.flatnonzero(weights.min(axis=1) >= -ROUNDING)
    if not len(inside):
        return None
    best = inside[np.argmin(weights[inside].sum(axis=1))]
    return triangles[best], np.maximum(weights[best], 0.0)


class GravityCases:
    """The load cases of the gravity factor: every direction with every wire held in turn.

    weights(d) -> the 6P gravity load for direction d; caps_rows (C, n): the normal force of
    each crossing per coefficient (forces.normal_rows)."""

    def __init__(self, matrix, caps_rows, weights, held_wires, directions, checkpoint=None):
        self.n, self.caps_rows = matrix.shape[1], caps_rows
        self.checkpoint = checkpoint or (lambda: None)   # called before every LP: raises to stop
        self.cases = []                  # (direction, held wire, M without its rows, w likewise)
        for direction in directions:
            load = weights(direction)
            for held in held_wires:
                keep = np.ones(matrix.shape[0], dtype=bool)
                keep[6 * held:6 * held + 6] = False
                self.cases.append((np.asarray(direction, dtype=float), held, matrix[keep], load[keep]))

        # per case, variables (y_j (n) in newtons, lambda_j): M y_j + lambda_j w_j = 0 and
        # caps_rows y_j <= caps, rows scaled once; the LPs below only change the caps
        self.equalities = []
        for _, _, matrix_kept, load in self.cases:
            block = np.hstack([matrix_kept, load[:, None]])
            self.equalities.append(sparse.csr_matrix(block / _row_scale(block)[:, None]))
        self.cap_block = sparse.csr_matrix(np.hstack([caps_rows, np.zeros((len(caps_rows), 1))]))
        self.case_bounds = np.array([[0.0, np.inf]] * self.n + [[0.0, MAX_FACTOR]])
        self.cap_blocks = {}             # case count -> the cap rows' block diagonal
        self.answers = {}                # preload bytes -> (worst count, factors)
        self.known = []                  # (caps, factors or lower bounds) of every preload asked
        self.solved = []                 # (cases, caps each one's force uses (k, C), its lambdas)
        self.vertices = {}               # case -> (support of y, caps met) where its last LP ended
        self.unit_usage = np.full((len(self.cases), len(caps_rows)), np.nan)   # caps per unit of lambda
        self._index_cones(np.asarray(directions, dtype=float), len(held_wires))
        self.duals = {}                  # case -> [cap duals of its LPs]: lambda <= caps . dual for all caps
        self.lps = 0

    def _index_cones(self, directions, wire_count):
        """Cones of directions (``cone_bounds``).  Every direction d lies in the cone of a
        triangle of other directions, d = sum_i nu_i d_i with nu >= 0; the weight is linear in
        the direction, so forces that hold unit loads along the d_i (the same held wire),
        combined with weights nu, hold a unit load along d.  Two triangles per direction: one
        of the hull of SEED_DIRECTIONS spread directions (farthest first), whose cases are
        solved first (``rank``), and one of the hull of all the other directions (its
        neighbours, a tighter cone once they are solved)."""
        count = len(directions)
        order = [0]
        while len(order) < min(SEED_DIRECTIONS, count):
            nearest = np.max(directions @ directions[order].T, axis=1)
            nearest[order] = np.inf
            order.append(int(np.argmin(nearest)))
        rank = np.full(count, count)
        rank[order] = np.arange(len(order))
        self.rank = np.repeat(rank, wire_count)
        self.cones = []                 # (cases (N, 3), weights (N, 3)) per kind of triangle
        seeds = [(d, order) for d in range(count) if rank[d] >= len(order)]
        for kind in (seeds, [(d, [e for e in range(count) if e != d]) for d in range(count)]):
            cases = np.repeat(np.arange(len(self.cases)), 3).reshape(-1, 3)
            weights = np.tile([1.0, 0.0, 0.0], (len(self.cases), 1))
            for d, corners in kind:
                found = _cone(directions, corners, d)
                if found is not None:
                    for held in range(wire_count):
                        cases[d * wire_count + held] = found[0] * wire_count + held
                        weights[d * wire_count + held] = found[1]
            self.cones.append((cases, weights))

    def cone_bounds(self, caps):
        """Per case, the largest t over its cones with y = t sum_i nu_i y~_i (y~_i: a corner
        case's force per unit of lambda) within every cap: that y holds t times the case's load,
        so lambda >= t (0 where a corner case has no force yet)."""
        bound = np.zeros(len(self.cases))
        for cases, weights in self.cones:
            usage = np.einsum("nt,ntc->nc", weights, self.unit_usage[cases])
            ratio = np.where(usage > 0, caps / np.where(usage > 0, usage, 1.0), np.inf).min(axis=1)
            bound = np.maximum(bound, np.where(np.isnan(usage).any(axis=1), 0.0, np.minimum(ratio, MAX_FACTOR)))
        return bound * (1.0 - BOUND_SAFETY)

    def _note_usage(self, cases, used, factors):
        positive = factors > 0
        self.unit_usage[np.asarray(cases)[positive]] = used[positive] / factors[positive, None]

    def lower_bounds(self, caps):
        """A lower bound on every case's lambda under `caps`, from the preloads asked before.
        lambda is nondecreasing in the caps and scales with them (y and lambda scale together,
        up to MAX_FACTOR), so caps >= t c_k give lambda_j >= min(t lambda_j(c_k), MAX_FACTOR);
        it is concave too, so caps >= sum mu_k c_k (mu >= 0) give lambda_j >= sum mu_k lambda_j(c_k)
        (mu from one small LP for all the cases).  And a force y_j that held case j, scaled by
        t = min over the crossings it loads of caps / (its normal force there), holds t lambda_j
        under `caps` (``used_caps_bound``)."""
        bound = self.used_caps_bound(caps)
        for known_caps, known in self.known:
            positive = known_caps > 0
            if not positive.any():
                continue
            scale = float(np.min(caps[positive] / known_caps[positive]))
            bound = np.maximum(bound, np.minimum(scale * known, MAX_FACTOR))
        if len(self.known) > 1:         # concave and homogeneous: superadditive over the preloads
            known_caps = np.array([c for c, _ in self.known]).T
            known = np.array([f for _, f in self.known])
            mix = linprog(-known.mean(axis=1), A_ub=known_caps, b_ub=caps, bounds=(0, None), method="highs")
            if mix.status == 0:
                bound = np.maximum(bound, np.minimum(mix.x @ known, MAX_FACTOR))
        return bound * (1.0 - BOUND_SAFETY)

    def used_caps_bound(self, caps):
        """Per case, the largest t lambda_j over the forces y_j found for it before, t the largest
        scale with t caps_rows y_j <= caps (y_j scaled by t still balances t lambda_j w_j)."""
        bound = np.zeros(len(self.cases))
        for cases, used, factors in self.solved:
            loaded = used > 0
            ratio = np.where(loaded, caps[None, :] / np.where(loaded, used, 1.0), np.inf)
            scale = ratio.min(axis=1)
            held = np.minimum(np.where(factors > 0, scale, 0.0) * factors, MAX_FACTOR)   # unloaded: held as far as asked
            bound[cases] = np.maximum(bound[cases], held)
        return bound

    def _solve_cases(self, caps, cases):
        """Exact lambda of the given cases: block-diagonal LPs of CASES_PER_LP cases whose sum of
        lambdas is maximized; the blocks share nothing, so each lambda is its own maximum
        (HiGHS takes longer per case on all of them at once, and the call costs more than the
        solve on one)."""
        width, out = self.n + 1, []
        for start in range(0, len(cases), CASES_PER_LP):
            self.checkpoint()
            blocks = [self.equalities[j] for j in cases[start:start + CASES_PER_LP]]
            count = len(blocks)
            cost = np.zeros(width * count)
            cost[self.n::width] = -1.0
            if count not in self.cap_blocks:
                self.cap_blocks[count] = block_diagonal([self.cap_block] * count)
            result = linprog(cost, A_ub=self.cap_blocks[count], b_ub=np.tile(caps, count),
                             A_eq=block_diagonal(blocks), b_eq=np.zeros(sum(block.shape[0] for block in blocks)),
                             bounds=np.tile(self.case_bounds, (count, 1)), method="highs-ds")
            self.lps += 1
            if result.status != 0:
                raise WireWBError("the gravity LP failed (%s)" % result.message)
            solution = result.x.reshape(count, width)
            cap_duals = -result.ineqlin.marginals.reshape(count, -1)       # >= 0: lambda per newton of cap
            at_most = -result.upper.marginals.reshape(count, width)[:, self.n]
            for j, x, dual, top in zip(cases[start:start + CASES_PER_LP], solution, cap_duals, at_most):
                self._keep_vertex(j, x, dual, top, caps)
            out.append(solution[:, self.n])
            self.solved.append((np.asarray(cases[start:start + CASES_PER_LP]),
                                np.maximum(solution[:, :self.n] @ self.caps_rows.T, 0.0), out[-1]))
            self._note_usage(*self.solved[-1])
        return np.concatenate(out)

    def _keep_vertex(self, case, x, dual, top, caps):
        """What ``resolved`` needs of a case's LP answer: where y is positive, which caps it
        meets, and the LP's dual (caps . dual bounds lambda above whatever the caps)."""
        if top > 0 or x[self.n] >= MAX_FACTOR * (1.0 - 1e-9):
            self.vertices.pop(case, None)      # held as far as asked: the dual bounds MAX_FACTOR instead
            return
        y = x[:self.n]
        support = np.flatnonzero(y > ROUNDING * max(float(y.max(initial=0.0)), 1e-300))
        slack = caps - self.caps_rows @ y
        self.vertices[case] = (support, np.flatnonzero(slack <= REUSE_FEASIBILITY * max(float(caps.max(initial=0.0)), 1e-300)))
        self.duals.setdefault(case, []).append(np.maximum(dual, 0.0))

    def resolved(self, case, caps):
        """(lambda, caps used, certified) of `case` under `caps` on the vertex its last LP ended
        at: y on the same support, the same caps met exactly (a linear system, least squares);
        None when that point does not balance, is negative somewhere or passes a cap by more than
        REUSE_FEASIBILITY of it (a point passing by less is scaled down into every cap).  A point
        found holds its lambda (a lower bound); it is the optimum (certified) when it reaches
        min over the case's earlier duals of caps . dual (weak duality, within REUSE_CERTIFICATE)."""
        support, tight = self.vertices[case]
        rows = self.equalities[case].toarray()
        system = np.vstack([np.hstack([rows[:, support], rows[:, self.n:]]),
                            np.hstack([self.caps_rows[np.ix_(tight, support)], np.zeros((len(tight), 1))])])
        right = np.concatenate([np.zeros(len(rows)), caps[tight]])
        try:                          # QR with pivoting; the point is checked below either way
            answer = lstsq(system, right, lapack_driver="gelsy", check_finite=False)[0]
        except np.linalg.LinAlgError:
            return None
        y = np.zeros(self.n)
        y[support] = answer[:-1]
        factor = float(answer[-1])
        largest = max(float(np.abs(y).max(initial=0.0)), 1e-300)
        if y.min(initial=0.0) < -ROUNDING * largest or not 0.0 <= factor <= MAX_FACTOR:
            return None
        y = np.maximum(y, 0.0)
        balance = rows[:, :self.n] @ y + rows[:, self.n] * factor
        if np.abs(balance).max(initial=0.0) > REUSE_FEASIBILITY * largest * np.abs(rows).max():
            return None
        used = self.caps_rows @ y
        loaded = used > 0
        scale = min(1.0, float(np.min(caps[loaded] / used[loaded], initial=np.inf)))
        if scale < 1.0 - REUSE_FEASIBILITY:
            return None
        y, factor, used = scale * y, scale * factor, scale * used   # within every cap, not just nearly
        bound = float(np.min(np.array(self.duals[case]) @ caps))
        return factor, used, factor >= bound * (1.0 - REUSE_CERTIFICATE)

    def factors(self, preload, worst=None):
        """lambda of the cases under the caps of `preload` (a, N).  With `worst` = K only the
        cases that may be among the K smallest are solved: smallest lower bound first (the
        larger of ``lower_bounds`` and ``cone_bounds``; ties: the seed directions first), each
        case first re-solved on its last vertex (``resolved``: certified, or a higher bound),
        the rest in LPs of up to CASES_PER_LP cases, until every other case's bound is at least
        the K-th smallest lambda found.  The K smallest entries are then exact (an LP's answer,
        or certified within REUSE_CERTIFICATE), the others lower bounds.  Answers are kept: the
        capacity asks again for the preload the forces chose."""
        key = np.asarray(preload, dtype=float).tobytes()
        want = len(self.cases) if worst is None else min(worst, len(self.cases))
        if key in self.answers and self.answers[key][0] >= want:
            return self.answers[key][1]
        caps = self.caps_rows @ preload
        values = np.maximum(self.lower_bounds(caps), self.cone_bounds(caps))
        heap = [(value, self.rank[j], j) for j, value in enumerate(values)]       # ties: seeds first
        heapq.heapify(heap)
        solved, batch, tried, taken = [], [], set(), set()
        while heap or batch:
            if heap and (heap[0][2] in taken or heap[0][0] < values[heap[0][2]]):
                _, rank, j = heapq.heappop(heap)        # stale: solved, or its bound rose since
                if j not in taken:
                    heapq.heappush(heap, (values[j], rank, j))
                continue
            done = len(solved) >= want and (not heap or heap[0][0] >= np.sort(values[solved])[want - 1])
            if batch and (done or len(batch) == CASES_PER_LP or not heap):
                values[batch] = self._solve_cases(caps, batch)
                solved += batch
                batch = []
                pending = np.setdiff1d(np.arange(len(values)), list(taken))
                values[pending] = np.maximum(values[pending], self.cone_bounds(caps)[pending])
                continue
            if done:
                break
            _, rank, j = heapq.heappop(heap)
            found = self.resolved(j, caps) if j in self.vertices and j not in tried else None
            tried.add(j)
            if found is None:
                batch.append(j)
                taken.add(j)
                continue
            values[j] = max(values[j], found[0])
            self.solved.append((np.array([j]), found[1][None, :], np.array([found[0]])))
            self._note_usage(*self.solved[-1])
            if found[2]:
                values[j] = found[0]
                solved.append(j)               # certified: the optimum, no LP
                taken.add(j)
            else:
                heapq.heappush(heap, (values[j], rank, j))
        self.known.append((caps, values.copy()))
        self.answers[key] = (want, values)
        return values

    def most_holding(self, outer, stability, start, value):
        """(b, lambda, converged): the preload (b = a / f_ref) within forces.PRELOAD_TOLERANCE of eq. (6)'s
        optimum `value` whose worst case holds the most: max lambda over b and one force y_j (N) per
        case, M y_j = -lambda w_j, caps_rows y_j <= caps_rows f_ref b.  One LP per round, with the
        cutting planes of `outer` (one round of cuts each); the cases enter as they become the
        worst (case generation), so the LP holds a few of them.  Every LP is a relaxation, so its
        lambda bounds the answer from above; a preload the LP gives that meets eq. (6)'s
        constraints (its cuts all hold, or it is within the tolerance once made feasible) is
        checked on every case (``factors``), and the rounds end when the best such preload holds
        within CASE_TOLERANCE of the bound."""
        n, width, f_ref = outer.n, outer.width, outer.f_ref
        factors = self.factors(f_ref * start, CASES_PER_ROUND)
        best, best_factor, chosen = start, float(factors.min()), []
        row, bound = outer.near_optimum_row(stability, value)
        caps_rows = sparse.csr_matrix(self.caps_rows)
        for _ in range(MAX_CASE_LPS):
            added = [int(j) for j in np.argsort(factors) if j not in chosen][:CASES_PER_ROUND]
            if added:
                chosen += added
                lp = self._holding_lp(outer, chosen, caps_rows, row, bound)
            x, cuts_hold = outer.solve(*lp, rounds=1)
            upper = x[width]
            b = outer.feasible(x[:n])
            reached = float(stability @ b) - outer.assembly(b)
            if reached < -bound:            # G is concave: towards the start, G >= the bound again
                share = (value + bound) / (value - reached)
                b = share * b + (1.0 - share) * start
            factors = self.factors(f_ref * b, len(chosen) + CASES_PER_ROUND)
            if factors.min() > best_factor:
                best, best_factor = b, float(factors.min())
            if best_factor >= upper * (1.0 - CASE_TOLERANCE):
                return best, best_factor, True
            if cuts_hold and all(j in chosen for j in np.argsort(factors)[:CASES_PER_ROUND]):
                break                   # nothing left to add: the LP cannot tighten
        return best, best_factor, False

    def _holding_lp(self, outer, chosen, caps_rows, row, bound):
        """(cost, extra bounds, rows, bounds, equality rows) of most_holding's LP on the chosen cases:
        variables b, s (outer), lambda, then y_j (N) per chosen case."""
        n, width, f_ref, k = outer.n, outer.width, outer.f_ref, len(chosen)
        eq = sparse.vstack([sparse.hstack([sparse.csr_matrix((e.shape[0], width)), e[:, n:],
                                           sparse.csr_matrix((e.shape[0], j * n)), e[:, :n],
                                           sparse.csr_matrix((e.shape[0], (k - 1 - j) * n))])
                            for j, e in enumerate(self.equalities[c] for c in chosen)])
        ub = [sparse.hstack([sparse.csr_matrix(row[None, :]), sparse.csr_matrix((1, 1 + k * n))])]
        ub += [sparse.hstack([-f_ref * caps_rows, sparse.csr_matrix((caps_rows.shape[0], outer.r + 1 + j * n)),
                              caps_rows, sparse.csr_matrix((caps_rows.shape[0], (k - 1 - j) * n))])
               for j in range(k)]
        cost = np.zeros(width + 1 + k * n)
        cost[width] = -1.0
        return (cost, [(0, MAX_FACTOR)] + [(0, None)] * (k * n), sparse.vstack(ub),
                np.concatenate([[bound], np.zeros(k * caps_rows.shape[0])]), eq)


def capacity(matrix, cases, preload, wire_count, size_m):
    """Capacity of a structure: rigid margin and gravity factor (see the module doc)."""
    factors = cases.factors(preload, 1)
    worst = int(np.argmin(factors))
    direction, held, _, _ = cases.cases[worst]
    return Capacity(rigid_margin(matrix, wire_count, size_m), float(factors[worst]), direction.tolist(), held)


def gravity_cases(matrix, crossing_of_column, normals, wire_of_crossing, structure, material,
                  reference_m, directions=GRAVITY_DIRECTIONS, checkpoint=None):
    """The GravityCases of a structure: its wires' weight in `directions` Fibonacci directions."""
    return GravityCases(matrix, normal_rows(matrix, crossing_of_column, normals, wire_of_crossing),
                        lambda d: gravity_load(structure, material, reference_m, d),
                        range(len(structure.contours)), fibonacci_directions(directions), checkpoint)
