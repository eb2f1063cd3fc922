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
  by deforming the wires further.  Each case is one LP, kept and solved again
  from its last basis when the caps change (lp.py); only the cases that may be
  worst are solved (``GravityCases.factors``), and the preload is chosen to make
  the smallest of them largest (``GravityCases.most_holding``).
"""
import heapq
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from .forces import normal_rows
from .lp import LP
from .stability import _row_scale, gravity_load, load_basis

MARGIN_LIMIT = 1000.0          # sum(a) / |l| beyond this: a free motion in practice
GRAVITY_THRESHOLD = 1.0        # times the structure's own weight
GRAVITY_DIRECTIONS = 48
MAX_FACTOR = 1e6
MAX_CASE_LPS = 40             # LPs of most_holding (each adds cuts, cases or both)
CASES_PER_ROUND = 3            # cases most_holding's LP takes in per round: the smallest factors (or bounds) not in it
CASES_PER_BATCH = 4           # cases solved between two updates of the cone bounds
SEED_DIRECTIONS = 12           # spread directions solved first: their cones bound the others
CASE_TOLERANCE = 1e-3          # the preload's worst case within this share of the LP's bound
BOUND_SAFETY = 1e-6            # lower bounds given up by this share: the LPs' own tolerance
BALANCE_SHARE = 1e-7           # a force bounds other caps and cases only if it balances its load this closely
ROUNDING = 1e-12               # relative size below which a cone weight is rounding, not a value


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


@dataclass
class HeldLP:
    """The LP that the cases of one held wire share, and whose load is in its column now."""
    lp: LP
    balance_rows: np.ndarray
    cap_rows: np.ndarray
    case: object = None


class GravityCases:
    """The load cases of the gravity factor: every direction with every wire held in turn.

    weights(d) -> the 6P gravity load for direction d; caps_rows (C, n): the normal force of
    each crossing per coefficient (forces.normal_rows)."""

    def __init__(self, matrix, caps_rows, weights, held_wires, directions, checkpoint=None):
        self.n, self.caps_rows = matrix.shape[1], caps_rows
        self.checkpoint = checkpoint or (lambda: None)   # called before every LP: raises to stop
        self.cases = []                  # (direction, held wire, M without its rows, w likewise)
        # per case, variables (y_j (n) in newtons, lambda_j): M y_j + lambda_j w_j = 0 and
        # caps_rows y_j <= caps; the rows of M kept and scaled once per held wire (its
        # balance), each case's load column in those rows
        self.balances, self.load_columns = {}, []
        kept = {}
        for held in held_wires:
            keep = np.ones(matrix.shape[0], dtype=bool)
            keep[6 * held:6 * held + 6] = False
            matrix_kept = matrix[keep]
            scale = _row_scale(matrix_kept)
            kept[held] = (keep, scale, matrix_kept)
            self.balances[held] = sparse.csr_matrix(matrix_kept / scale[:, None])
        for direction in directions:
            load = weights(direction)
            for held in held_wires:
                keep, scale, matrix_kept = kept[held]
                self.cases.append((np.asarray(direction, dtype=float), held, matrix_kept, load[keep]))
                self.load_columns.append(load[keep] / scale)
        self.held_lps = {}               # held wire -> HeldLP
        self.bases = {}                  # case -> where its last LP ended
        self.answers = {}                # preload bytes -> (worst count, factors)
        self.known = []                  # (caps, factors or lower bounds) of every preload asked
        self.forces = ([], [], [])       # per force found: its case, the caps it uses (C,), its lambda
        self.unit_usage = np.full((len(self.cases), len(caps_rows)), np.nan)   # caps per unit of lambda
        self._index_cones(np.asarray(directions, dtype=float), len(held_wires))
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

    def _note_force(self, case, used, factor):
        for kept, value in zip(self.forces, (case, used, factor)):
            kept.append(value)
        if factor > 0:
            self.unit_usage[case] = used / factor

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
        if self.forces[0]:
            cases, used, factors = (np.array(kept) for kept in self.forces)
            loaded = used > 0
            scale = np.where(loaded, caps[None, :] / np.where(loaded, used, 1.0), np.inf).min(axis=1)
            held = np.minimum(np.where(factors > 0, scale, 0.0) * factors, MAX_FACTOR)   # unloaded: held as far as asked
            np.maximum.at(bound, cases, held)
        return bound

    def _solve_cases(self, caps, cases):
        """Exact lambda of the given cases.  The cases of one held wire differ only in their load
        column and the caps, so they share one LP (``held_lp``); each case starts from where its
        last LP ended, a new one from where the last case ended."""
        out = np.zeros(len(cases))
        for k, j in enumerate(cases):
            self.checkpoint()
            held = self.held_lp(self.cases[j][1])
            if held.case != j:
                held.lp.set_column(self.n, held.balance_rows, self.load_columns[j])
                held.case = j
            held.lp.set_row_upper(held.cap_rows, caps)
            held.lp.set_basis(self.bases.get(j))
            x = held.lp.solve()
            self.bases[j] = held.lp.basis()
            self.lps += 1
            out[k] = x[self.n]
            load = x[self.n] * self.load_columns[j]
            miss = np.abs(self.balances[self.cases[j][1]] @ x[:self.n] + load).max(initial=0.0)
            if miss <= BALANCE_SHARE * np.abs(load).max(initial=0.0):
                self._note_force(j, np.maximum(self.caps_rows @ x[:self.n], 0.0), out[k])
        return out

    def equality(self, case):
        """The balance of `case` over (y, lambda): its held wire's scaled rows and its load."""
        return sparse.hstack([self.balances[self.cases[case][1]], self.load_columns[case][:, None]], format="csr")

    def held_lp(self, held):
        """The HeldLP of the cases holding wire `held`: variables (y (n) in newtons, lambda),
        maximize lambda subject to the balance (the load column set per case) and
        caps_rows y <= caps."""
        if held not in self.held_lps:
            lp = LP(np.append(np.zeros(self.n), -1.0), 0.0, np.append(np.full(self.n, np.inf), MAX_FACTOR),
                    "gravity LP")
            self.held_lps[held] = HeldLP(lp, lp.add_rows(self.balances[held], 0.0, equal=True),
                                         lp.add_rows(self.caps_rows, 0.0))
        return self.held_lps[held]

    def factors(self, preload, worst=None):
        """lambda of the cases under the caps of `preload` (a, N).  With `worst` = K only the
        cases that may be among the K smallest are solved: smallest lower bound first (the
        larger of ``lower_bounds`` and ``cone_bounds``; ties: the seed directions first), in
        batches of CASES_PER_BATCH (the cone bounds rise after each), until every other case's
        bound is at least the K-th smallest lambda found.  The K smallest entries are then
        exact (an LP's optimum), the others lower bounds.  Answers are kept: the capacity asks
        again for the preload the forces chose."""
        key = np.asarray(preload, dtype=float).tobytes()
        want = len(self.cases) if worst is None else min(worst, len(self.cases))
        if key in self.answers and self.answers[key][0] >= want:
            return self.answers[key][1]
        caps = self.caps_rows @ preload
        values = np.maximum(self.lower_bounds(caps), self.cone_bounds(caps))
        heap = [(value, self.rank[j], j) for j, value in enumerate(values)]       # ties: seeds first
        heapq.heapify(heap)
        solved, batch, taken = [], [], set()
        while heap or batch:
            if heap and (heap[0][2] in taken or heap[0][0] < values[heap[0][2]]):
                _, rank, j = heapq.heappop(heap)        # stale: solved, or its bound rose since
                if j not in taken:
                    heapq.heappush(heap, (values[j], rank, j))
                continue
            done = len(solved) >= want and (not heap or heap[0][0] >= np.sort(values[solved])[want - 1])
            if batch and (done or len(batch) == CASES_PER_BATCH or not heap):
                values[batch] = self._solve_cases(caps, batch)
                solved += batch
                batch = []
                pending = np.setdiff1d(np.arange(len(values)), list(taken))
                values[pending] = np.maximum(values[pending], self.cone_bounds(caps)[pending])
                continue
            if done:
                break
            j = heapq.heappop(heap)[2]
            batch.append(j)
            taken.add(j)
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
        factors = self.factors(f_ref * start, 1)
        best, best_factor = start, float(factors.min())
        lp = HoldingLP(self, outer, stability, value)
        for _ in range(MAX_CASE_LPS):
            lp.add_cases([int(j) for j in np.argsort(factors) if j not in lp.chosen][:CASES_PER_ROUND])
            x, cuts_hold = outer.solve(lp.lp, rounds=1)
            upper = x[width]
            b = outer.feasible(x[:n])
            reached = float(stability @ b) - outer.assembly(b)
            if reached < -lp.bound:         # G is concave: towards the start, G >= the bound again
                share = (value + lp.bound) / (value - reached)
                b = share * b + (1.0 - share) * start
            factors = self.factors(f_ref * b, 1)
            if factors.min() > best_factor:
                best, best_factor = b, float(factors.min())
            if best_factor >= upper * (1.0 - CASE_TOLERANCE):
                return best, best_factor, True
            if cuts_hold and all(j in lp.chosen for j in np.argsort(factors)[:CASES_PER_ROUND]):
                break                   # nothing left to add: the LP cannot tighten
        return best, best_factor, False


class HoldingLP:
    """most_holding's LP, grown case by case: columns b, s (outer's), lambda, then y_j (N) per
    chosen case; rows: M a = 0 and the cuts (outer's), G within the tolerance of eq. (6)'s
    optimum, and per case its balance and caps_rows y_j <= f_ref caps_rows b."""

    def __init__(self, cases, outer, stability, value):
        self.cases, self.outer, self.chosen = cases, outer, []
        self.lp = outer.new_lp(np.concatenate([np.zeros(outer.width), [-1.0]]), [0.0], [MAX_FACTOR])
        self.factor_column = outer.width
        row, self.bound = outer.near_optimum_row(stability, value)
        self.lp.add_rows(row[None, :], self.bound)
        self.caps = sparse.csr_matrix(np.hstack([-outer.f_ref * cases.caps_rows, cases.caps_rows]))

    def add_cases(self, chosen):
        n = self.outer.n
        for case in chosen:
            columns = self.lp.add_columns(np.zeros(n), 0.0, np.inf)
            self.lp.add_rows(_placed(self.cases.equality(case), np.append(columns, self.factor_column),
                                     self.lp.width), 0.0, equal=True)
            self.lp.add_rows(_placed(self.caps, np.concatenate([np.arange(n), columns]), self.lp.width), 0.0)
            self.chosen.append(case)


def _placed(matrix, columns, width):
    """`matrix` (sparse) with its column k moved to columns[k] of `width` columns."""
    matrix = sparse.coo_matrix(matrix)
    return sparse.csr_matrix((matrix.data, (matrix.row, np.asarray(columns)[matrix.col])),
                             shape=(matrix.shape[0], width))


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
