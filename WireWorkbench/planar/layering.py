"""Layering and assembly order (Miguel et al. 2016, section 4.2).

Each crossing gets one of three contact configurations (contact.CONFIGURATIONS):
null (inactive) or one of the two opposite pyramids, which also says which
wire lies on top.  A configuration costs e_c of eq. (2), the deviation of
the bisectors it needs from the input ones; a structure costs the largest
e_c of its crossings ("smallest maximum deviation").

Assembly tree: the root's children are all pairs of wires (tested for forces
only, since two wires always turn freely about their planes' common line),
every other node adds one remaining wire; every node must be stable.  The
search is the paper's depth-first branch and bound, children ordered by the
metric, pruned against the best complete structure, with exact reductions:

- Bound levels.  The best structure's cost is one of the finitely many e_c
  values, and a structure within bound T exists iff one exists whose every
  crossing with an admissible configuration (e_c <= T, modification
  possible) is active: activating a crossing adds columns to M, which never
  breaks a stable node (the columns are internal forces, inside the
  equilibrium subspace, and stay in every later node).  So for a bound T only
  the orientations of crossings whose two pyramids are both admissible are
  searched, null is left to crossings with none, and the bound is bisected
  over the sorted e_c values: each search either finds a structure within the
  bound, which becomes the best, or proves that none is better.
- Failed states.  Whether a node can be completed depends only on its set of
  wires and its crossings' configurations, not on the order that built it;
  failed states are remembered.
- Ranks, which orientations do not change: a wire whose crossings span fewer
  than six wrench dimensions (fewer than three crossings, or all on one line)
  is never held (``stranded_wires``: the search then runs on the others and
  reports the largest stable partial sequence); a bound level whose whole M
  falls short of dim S is skipped; a child's M is rank-checked once per wire
  set before its LP.
- Completion: an inner node goes on only if the whole structure can balance
  with the orientations chosen so far and the undecided crossings free to
  push either way (one LP, a relaxation of every completion).

Children are ordered by (max e_c, sum e_c) and then by how well the new
wire's pyramid axes balance (small resultant force and torque first), a
heuristic that finds squeezing orientations early.  A budget of LPs per bound
level (``max_lps``) stops hopeless searches, and a wire bringing more than
MAX_FREE_CROSSINGS undecided crossings has the surplus oriented greedily; a
level that fails after either proves nothing.  The result states what is
proven: ``lower_bound``, the smallest level not proven to fail, ``gap``, how
far the structure found is above it, and ``optimal`` when the gap is 0.

Cost per node: a node passes its decided crossings' max and sum of e_c to its
children, which are stored per added wire as changes to the node's signs
(_Children), written into one signs array while visited and undone after;
from four wires on the rank condition is read off the new wire's six rows
(_Search.new_wire_held).

Cancellation: ``progress(fraction, message)`` is called at every node; when it
returns False the search raises Cancelled, whose ``partial`` is the result
built from the best structure found so far (or the largest stable partial
sequence).
"""
import bisect
import collections
import functools
import itertools
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

from ..errors import WireWBError
from ..geometry.structure import Contour, Structure
from ..geometry.vectors import cross, rotation_matrix
from ..units import mm_to_m
from . import contact
from .stability import equilibrated, matrix_rank, spans_equilibrium, stable_by_single_lp

MODIFICATION_TOLERANCE_DEG = 0.5   # bisector turns below this are left alone ("none")
DEFAULT_MAX_LPS = 5000             # per bound level; beyond it the level counts as not found
MAX_FREE_CROSSINGS = 12            # orientations enumerated per child list: 2^12 at most


class Cancelled(Exception):
    """The caller's progress callback asked to stop; `partial` is a LayeringResult."""

    def __init__(self, partial):
        super().__init__("layering search cancelled")
        self.partial = partial


class _BudgetExceeded(Exception):
    pass


@dataclass
class CrossingDecision:
    id: str                     # the structure crossing's stable id, "a-b.k"
    contours: tuple
    point: list                 # mm
    configuration: str          # contact.CONFIGURATIONS
    top: object                 # contour id on top, None when null
    deviation: float            # e_c of eq. (2)
    modification: str           # "none", "realign contour 3 by 0.8 mm", "invert bisector of contour 2"

    @property
    def active(self):
        return self.configuration != "null"

    def to_json(self):
        return {"id": self.id, "contours": list(self.contours), "point": list(self.point), "top": self.top,
                "configuration": self.configuration, "active": self.active,
                "deviation": self.deviation, "modification": self.modification}


@dataclass
class LayeringResult:
    stable: bool
    assembly_order: list        # contour ids, insertion order (the first two: the root pair)
    crossings: list             # CrossingDecision per structure crossing
    structure: Structure        # the contours with the chosen pyramids realized
    modified_contours: list     # ids of contours whose points moved
    metric: dict                # {"max": max e_c, "sum": sum e_c} of the chosen configuration
    search: dict                # nodes, lps, bounds_tried, optimal, lower_bound, gap
    timings: dict
    partial_order: list = field(default_factory=list)      # largest stable partial sequence
    blocking_wires: list = field(default_factory=list)
    blocking_crossings: list = field(default_factory=list)  # crossing indices
    advice: list = field(default_factory=list)
    unheld_wires: list = field(default_factory=list)         # ids no orientation can hold


@dataclass
class _Option:
    sign: int                   # +1 "b-over-a", -1 "a-over-b"
    deviation: float


@dataclass
class _Solution:
    order: list                 # wire positions
    signs: np.ndarray


@dataclass
class _Children:
    """The children of one node that add `wires` (the root's: a pair), as changes to the
    node's signs.

    Every child sets the `forced` crossings to `forced_signs` and the `free`
    ones to one row of `choices`; keys are (max e_c, sum e_c, imbalance) per row.
    """
    wires: tuple
    new: np.ndarray             # crossings the wire brings (forced, free and null ones)
    forced: np.ndarray
    forced_signs: np.ndarray
    free: np.ndarray
    choices: np.ndarray         # (rows, len(free)) of +1 / -1
    keys: np.ndarray            # (rows, 3)


class _Search:
    """One structure's branch and bound; counts nodes and LPs over all bound levels.

    The signs of the node being visited live in one array: a child writes its
    changes into it, and they are undone when its subtree is done.  A node
    passes the max and sum of its decided crossings' e_c down, so a child's
    key costs only its own new crossings.
    """

    def __init__(self, model, options, progress, wires, stability_test):
        self.model = model
        self.stability_test = stability_test
        self.wires = list(wires)        # the wire positions this search may place
        self.core = np.zeros(model.wire_count, dtype=bool)
        self.core[self.wires] = True
        self.options = options          # per crossing: list of admissible _Option
        self.progress = progress
        self.nodes = 0
        self.lps = 0
        self.stability_answers = {}     # (wires, signs bytes) -> stable, over all bound levels
        self.deepest = _Solution([], np.zeros(len(model.crossings), dtype=int))
        self.pairs = model.pairs
        self.fraction = 0.0
        # crossings with both wires in the core: the only ones any node of this search decides
        self.inside = self.core[self.pairs[:, 0]] & self.core[self.pairs[:, 1]] if len(self.pairs) \
            else np.zeros(0, dtype=bool)
        # the resultant of each crossing's pyramid per wire, torques per unit length
        lever = max(float(np.sqrt(np.mean(np.sum(
            (np.array([mm_to_m(c.point) for c in model.crossings]) - model.reference) ** 2,
            axis=1)))), 1e-12)
        sums = model.columns.reshape(model.wire_count, 6, len(model.crossings), 4).sum(axis=3)
        sums[:, 3:] /= lever
        self.pyramid_resultants = sums.reshape(6 * model.wire_count, -1)  # (6P, C)

    def crossings_between(self, wire, placed):
        """Indices of the crossings joining `wire` to a wire of the boolean mask `placed`."""
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        return np.flatnonzero(((a == wire) & placed[b]) | ((b == wire) & placed[a]))

    def run(self, bound, budget, fraction):
        """A structure within `bound`, or None; self.level_truncated says whether a None
        is a proof (False) or the search had to cut child lists."""
        self.fraction = fraction
        self.admissible = [[o for o in opts if o.deviation <= bound] for opts in self.options]
        count = len(self.admissible)
        # e_c of each orientation (inf when not admissible at this bound)
        self.deviation = np.full((count, 2), np.inf)      # columns: sign +1, sign -1
        for k, opts in enumerate(self.admissible):
            for option in opts:
                self.deviation[k, 0 if option.sign > 0 else 1] = option.deviation
        admissible_count = np.array([len(a) for a in self.admissible], dtype=int)
        self.two_ways = admissible_count == 2
        self.one_way_sign = np.array([a[0].sign if len(a) == 1 else 0 for a in self.admissible],
                                     dtype=int)
        self.failed = set()
        self.budget = self.lps + budget
        self.level_truncated = False
        self.signs = np.zeros(count, dtype=int)
        self.placed = np.zeros(self.model.wire_count, dtype=bool)
        self.order = []
        if stranded_wires(self.model, self.admissible, self.wires) or not self.spans_all_loads() \
                or not self.completable():
            return None
        return self.explore([self.children_of(pair, 0.0, 0.0)
                             for pair in itertools.combinations(self.wires, 2)])

    def children_of(self, added, decided_max, decided_sum):
        """_Children adding the wires `added` to the placed ones, whose decided crossings'
        e_c have the given max and sum."""
        self.placed[list(added[:-1])] = True
        new = self.crossings_between(added[-1], self.placed)
        self.placed[list(added[:-1])] = False
        forced = new[self.one_way_sign[new] != 0]
        forced_signs = self.one_way_sign[forced]
        free = new[self.two_ways[new]]
        rows = np.concatenate([np.arange(6 * w, 6 * w + 6) for w in added])
        placed_rows = self.pyramid_resultants[rows]
        fixed = placed_rows[:, forced] @ forced_signs.astype(float)
        if len(free) > MAX_FREE_CROSSINGS:
            # too many to enumerate: orient the surplus greedily toward balance (no longer exact)
            self.level_truncated = True
            surplus = []
            for k in free[MAX_FREE_CROSSINGS:]:
                push = placed_rows[:, k]
                sign = 1 if np.linalg.norm(fixed + push) <= np.linalg.norm(fixed - push) else -1
                surplus.append(sign)
                fixed = fixed + sign * push
            forced = np.concatenate([forced, free[MAX_FREE_CROSSINGS:]])
            forced_signs = np.concatenate([forced_signs, np.array(surplus, dtype=int)])
            free = free[:MAX_FREE_CROSSINGS]
        choices = _orientation_choices(len(free))
        forced_dev = self.deviation[forced, np.where(forced_signs > 0, 0, 1)]
        free_dev = np.where(choices > 0, self.deviation[free, 0], self.deviation[free, 1])
        keys = np.empty((len(choices), 3))
        keys[:, 0] = np.maximum(max(decided_max, float(forced_dev.max(initial=0.0))),
                                free_dev.max(axis=1, initial=0.0))
        keys[:, 1] = decided_sum + float(forced_dev.sum()) + free_dev.sum(axis=1)
        moving = choices @ placed_rows[:, free].T if len(free) else np.zeros((1, len(rows)))
        keys[:, 2] = np.sum((fixed[None, :] + moving) ** 2, axis=1)
        return _Children(tuple(added), new, forced, forced_signs, free, choices, keys)

    def explore(self, blocks):
        """Visit the children of the current node (lists `blocks`) in key order."""
        if not blocks:
            return None
        keys = np.vstack([block.keys for block in blocks])
        which = np.repeat(np.arange(len(blocks)), [len(block.keys) for block in blocks])
        row = np.concatenate([np.arange(len(block.keys)) for block in blocks])
        for index in np.lexsort((keys[:, 2], keys[:, 1], keys[:, 0])):
            block = blocks[which[index]]
            self.signs[block.forced] = block.forced_signs
            self.signs[block.free] = block.choices[row[index]]
            self.placed[list(block.wires)] = True
            self.order.extend(block.wires)
            solution = self.visit(keys[index, 0], keys[index, 1])
            del self.order[-len(block.wires):]
            self.placed[list(block.wires)] = False
            self.signs[block.new] = 0
            if solution is not None:
                return solution
        return None

    def visit(self, decided_max, decided_sum):
        """The node of self.order and self.signs: a _Solution below it, or None."""
        signs = self.signs
        wires = frozenset(self.order)
        state = (wires, signs.tobytes())
        if state in self.failed:
            return None
        self.nodes += 1
        if self.progress is not None and not self.progress(
                self.fraction, "%d of %d wires placed, %d LPs" % (len(self.order), self.model.wire_count, self.lps)):
            raise Cancelled(None)
        if not self.stable(wires, signs):
            self.failed.add(state)
            return None
        if len(self.order) > len(self.deepest.order):
            self.deepest = _Solution(list(self.order), signs.copy())
        if len(self.order) == len(self.wires):
            return _Solution(list(self.order), signs.copy())
        if not self.completable():
            self.failed.add(state)
            return None
        blocks = [self.children_of((wire,), decided_max, decided_sum)
                  for wire in self.wires if not self.placed[wire]]
        if len(self.order) >= 3:
            blocks = [block for block in blocks if self.new_wire_held(block)]
        solution = self.explore(blocks)
        if solution is None:
            self.failed.add(state)
        return solution

    def completable(self):
        """Necessary for any completion: the whole structure balanced with the orientations
        chosen so far, the forced ones, and the undecided free crossings pushing either way
        (their pyramids' span, a relaxation of both orientations) -- one LP."""
        if self.lps >= self.budget:
            raise _BudgetExceeded()
        fixed = np.where(self.signs != 0, self.signs, self.one_way_sign)
        undecided = self.inside & (fixed == 0) & self.two_ways
        if not undecided.any():
            return True
        matrix = np.hstack([self.model.matrix(fixed, self.wires),
                            self.model.matrix(undecided.astype(int), self.wires)])
        fixed_count = 4 * int(np.count_nonzero(fixed[self.inside]))
        self.lps += 1
        return balanced_with_free_columns(matrix, fixed_count)

    def spans_all_loads(self):
        """rank(M) = dim S for the whole structure with every admissible crossing active
        (necessary at every bound; a rank does not depend on orientations)."""
        active = np.array([1 if a else 0 for a in self.admissible])
        forces_only = len(self.wires) == 2
        return spans_equilibrium(self.model.matrix(active, self.wires, forces_only), len(self.wires),
                                 forces_only)

    def new_wire_held(self, block):
        """rank(M) = dim S for the children of a stable node of three or more wires.

        A stable parent's columns span its whole equilibrium subspace S(W), and
        every new column is an internal force, so modulo S(W) it is fixed by its
        rows on the new wire w alone: rank(M) = dim S(W) + rank(M_w), M_w the new
        wire's 6 rows of its new active crossings (the same for every child of
        the block: at a bound, every admissible crossing is active).  So
        rank(M) = dim S iff rank(M_w) = 6, a 6-row check instead of an SVD of M.
        """
        active = block.new[(self.one_way_sign[block.new] != 0) | self.two_ways[block.new]]
        wire = block.wires[-1]
        held = self.model.columns[6 * wire:6 * wire + 6][:, (4 * active[:, None] + np.arange(4)).ravel()]
        return len(active) > 0 and matrix_rank(equilibrated(held)) >= 6

    def stable(self, wires, signs):
        """The node's stability test; from four wires on, new_wire_held has shown the rank.

        M depends only on the wires and their crossings' signs, not on the bound, so
        the answers are kept across bound levels (at 20 wires, 482 distinct nodes
        among 2,172 visits)."""
        key = (wires, signs.tobytes())
        if key not in self.stability_answers:
            forces_only = len(wires) == 2
            if self.lps >= self.budget:
                raise _BudgetExceeded()
            answer = self.stability_test(self.model.matrix(signs, wires, forces_only), len(wires),
                                         forces_only, rank_known=len(wires) >= 4)
            self.lps += answer.lps
            self.stability_answers[key] = answer.stable
        return self.stability_answers[key]


@functools.lru_cache(maxsize=None)
def _orientation_choices(count):
    """(2^count, count) rows of +1 / -1: every orientation of `count` free crossings."""
    choices = np.array(list(itertools.product((1, -1), repeat=count)), dtype=int).reshape(2 ** count, count)
    choices.setflags(write=False)
    return choices


def stranded_wires(model, admissible, wires):
    """Wires no orientation can hold, with every admissible crossing active.

    A wire is held (with torques) only if the wrenches its crossings can
    apply span all six dimensions: three or more crossings, not all on one
    line.  Leaving such a wire out can strand others, so repeat until none
    is left.  Orientation does not change a rank, so this is exact.  Two wires
    are the paper's forces-only root and are never stranded here.
    """
    active = [bool(options) for options in admissible]
    remaining = set(wires)
    stranded = []
    while len(remaining) > 2:
        loose = [w for w in sorted(remaining) if _wrench_rank(model, active, w, remaining) < 6]
        if not loose:
            break
        remaining.discard(loose[0])
        stranded.append(loose[0])
    return stranded


def _wrench_rank(model, active, wire, others):
    """Rank of the wrenches on `wire` from its active crossings with wires in `others`."""
    held = np.array([active[k] and wire in (c.sides[0].wire, c.sides[1].wire)
                     and c.sides[0].wire in others and c.sides[1].wire in others
                     for k, c in enumerate(model.crossings)])
    return matrix_rank(equilibrated(model.columns[6 * wire:6 * wire + 6][:, np.repeat(held, 4)]))


def balanced_with_free_columns(matrix, fixed_count):
    """Exists a with M a = 0, a >= 1 on the first fixed_count columns, the rest of any sign."""
    scaled = equilibrated(matrix)
    bounds = [(1.0, None)] * fixed_count + [(None, None)] * (matrix.shape[1] - fixed_count)
    cost = np.r_[np.ones(fixed_count), np.zeros(matrix.shape[1] - fixed_count)]
    result = linprog(cost, A_eq=scaled, b_eq=np.zeros(matrix.shape[0]), bounds=bounds,
                     method="highs")
    return result.status == 0


def _side_transform(side, desired):
    """(rotation-reflection R, inverted, turn in rad) taking the wire's V onto bisector `desired`."""
    bisector = contact.input_bisector(side, desired)
    inverted = side.bisector is not None and float(np.dot(bisector, desired)) < 0
    reflection = np.eye(3) - 2.0 * np.outer(bisector, bisector) if inverted else np.eye(3)
    start = -bisector if inverted else bisector
    turn = float(np.arctan2(np.dot(cross(start, desired), side.normal), np.dot(start, desired)))
    return rotation_matrix(side.normal, turn) @ reflection, inverted, turn


def _needs_change(inverted, turn):
    return inverted or abs(np.degrees(turn)) > MODIFICATION_TOLERANCE_DEG


def _admissible_options(crossing):
    """The non-null configurations whose modification the wires' free points can make."""
    options = []
    for configuration in contact.CONFIGURATIONS[1:]:
        feasible = True
        for side, desired in zip(crossing.sides, crossing.desired_bisectors(configuration)):
            _, inverted, turn = _side_transform(side, desired)
            arms_free = all(arm for arm in side.movable if arm is not None)  # None: open end
            if _needs_change(inverted, turn) and not arms_free:
                feasible = False
        if feasible:
            options.append(_Option(contact.SIGN_OF_CONFIGURATION[configuration],
                                   crossing.deviation(configuration)))
    return options


def _realize(structure, model, signs):
    """Apply the chosen pyramids' modifications: (new Structure, per-crossing text, moved ids)."""
    points = [np.array(c.points, dtype=float) for c in structure.contours]
    texts = []
    moved = set()
    for crossing, sign in zip(model.crossings, signs):
        if not sign:
            texts.append("none")
            continue
        parts = []
        desired_pair = crossing.desired_bisectors(contact.CONFIGURATION_OF_SIGN[int(sign)])
        for side, desired in zip(crossing.sides, desired_pair):
            transform, inverted, turn = _side_transform(side, desired)
            if not _needs_change(inverted, turn):
                continue
            indices = [i for arm in side.movable if arm for i in arm]
            centre = points[side.wire][side.vertex]
            before = points[side.wire][indices].copy()
            points[side.wire][indices] = centre + (before - centre) @ transform.T
            shift = float(np.max(np.linalg.norm(points[side.wire][indices] - before, axis=1)))
            contour_id = model.contour_ids[side.wire]
            moved.add(contour_id)
            parts.append("invert bisector of contour %d" % contour_id if inverted
                         else "realign contour %d by %.1f mm" % (contour_id, shift))
        texts.append("; ".join(parts) or "none")
    contours = [Contour(c.id, c.plane, p, c.closed, c.name) for c, p in zip(structure.contours, points)]
    return Structure(contours, list(structure.crossings), list(structure.touches)), texts, sorted(moved)


def _advice(model, partial, stranded, options):
    ids = model.contour_ids
    remaining = set(range(model.wire_count))
    lines = []
    for wire in stranded:          # in the order stranded_wires gave up on them
        usable = sum(1 for crossing, opts in zip(model.crossings, options) if opts
                     and wire in (crossing.sides[0].wire, crossing.sides[1].wire)
                     and {crossing.sides[0].wire, crossing.sides[1].wire} <= remaining)
        lines.append("contour %d cannot be held: it has %d usable crossings with the contours "
                     "still standing, fewer than 3 or all on one line, so it turns freely; add a "
                     "plane whose contour crosses it, or leave it out" % (ids[wire], usable))
        remaining.discard(wire)
    if len(partial) < 2:
        lines.append(_no_pair_advice(model, options, remaining))
    lines.append("try another plane, or a contour that crosses more wires; a structure that needs "
                 "several wires inserted at once (the paper's torus example) is beyond this search")
    return lines


def _no_pair_advice(model, options, wires):
    """Why no pair stands, without claiming too few crossings where some pair has two."""
    def some_pair_shares_two(among):
        per_pair = collections.Counter(
            tuple(sorted((c.sides[0].wire, c.sides[1].wire))) for c, opts in zip(model.crossings, options)
            if opts and {c.sides[0].wire, c.sides[1].wire} <= among)
        return max(per_pair.values(), default=0) >= 2
    if not some_pair_shares_two(set(range(model.wire_count))):
        return "no two contours form a stable pair: a pair needs two crossings"
    reason = "" if some_pair_shares_two(wires) else ": no two of them share two usable crossings"
    return ("no two of the contours that can be held (%s) form a stable pair%s"
            % (", ".join(str(model.contour_ids[w]) for w in sorted(wires)), reason))


def solve_layering(structure, friction, window_mm, progress=None, max_lps=DEFAULT_MAX_LPS,
                   stability_test=stable_by_single_lp):
    """Stable layering and assembly order of a Structure (section 4.2); see the module doc.

    stability_test: stability.stable_by_single_lp, or stability.stable_by_basis for the
    paper's 6(P-1) + 1 LPs per node (the benchmark's baseline); both give the same answers.

    When some wires can never be held (stranded_wires), the search runs on the
    others to report the largest stable partial sequence.
    """
    start = time.perf_counter()
    if len(structure.contours) < 2:
        raise WireWBError("layering needs at least two contours, got %d" % len(structure.contours))
    model = contact.contact_model(structure, friction, window_mm)
    options = [_admissible_options(c) for c in model.crossings]
    stranded = stranded_wires(model, options, range(model.wire_count))
    core = [w for w in range(model.wire_count) if w not in stranded]
    search = _Search(model, options, progress, core, stability_test)
    levels = sorted({round(o.deviation, 12) for opts in options for o in opts})
    best, tried = None, []
    proven_below = 0        # every level under levels[proven_below] is proven to fail

    def attempt(index, fraction):
        nonlocal proven_below
        tried.append(levels[index])
        try:
            found = search.run(levels[index] + 1e-12, max_lps, fraction)
        except _BudgetExceeded:
            return None
        if found is None and not search.level_truncated:
            proven_below = max(proven_below, index + 1)
        return found

    try:
        if levels and len(core) >= 2:
            best = attempt(len(levels) - 1, 0.0)
            low, high = -1, len(levels) - 1       # levels[low] fails (or none), levels[high] succeeds
            while best is not None and not stranded:
                # the structure found may cost less than the bound it was searched under
                high = bisect.bisect_left(levels, round(_cost(best, options), 12))
                if high - low <= 1:
                    break
                middle = (low + high) // 2
                found = attempt(middle, 1.0 - (high - low) / len(levels))
                if found is None:
                    low = middle
                else:
                    best = found
    except Cancelled:
        partial = _result(structure, model, best, search, tried, None, start, stranded)
        raise Cancelled(partial) from None
    lower_bound = levels[proven_below] if levels and proven_below < len(levels) else None
    return _result(structure, model, best, search, tried, lower_bound, start, stranded)


def _cost(solution, options):
    """max e_c of a solution's active crossings."""
    return max((o.deviation for opts, sign in zip(options, solution.signs) if sign
                for o in opts if o.sign == sign), default=0.0)


def solve_for_material(structure, material, friction=None, window_mm=None, progress=None,
                       max_lps=DEFAULT_MAX_LPS):
    """solve_layering with the wire material's friction and V window unless given.

    Returns (LayeringResult, friction used, window used in mm).
    """
    friction = material.friction if friction is None else float(friction)
    window_mm = contact.default_window_mm(material) if window_mm is None else window_mm
    return solve_layering(structure, friction, window_mm, progress, max_lps), friction, window_mm


def _result(structure, model, best, search, tried, lower_bound, start, stranded):
    """The LayeringResult; lower_bound: the smallest max e_c not proven impossible."""
    complete = best is not None and not stranded
    chosen = best if best is not None else search.deepest
    signs = chosen.signs
    realized, texts, moved = _realize(structure, model, signs)
    decisions = []
    for source, crossing, sign, text in zip(structure.crossings, model.crossings, signs, texts):
        configuration = contact.CONFIGURATION_OF_SIGN[int(sign)]
        top = None if not sign else crossing.contours[0 if sign < 0 else 1]
        decisions.append(CrossingDecision(source.id, crossing.contours, crossing.point.tolist(),
                                          configuration, top, crossing.deviation(configuration), text))
    deviations = [d.deviation for d in decisions if d.active]
    ids = model.contour_ids
    result = LayeringResult(
        stable=complete,
        assembly_order=[ids[w] for w in best.order] if complete else [],
        crossings=decisions, structure=realized, modified_contours=moved,
        metric={"max": max(deviations, default=0.0), "sum": float(sum(deviations))},
        search={"nodes": search.nodes, "lps": search.lps, "bounds_tried": tried,
                "optimal": False, "lower_bound": lower_bound, "gap": None},
        timings={"layering": time.perf_counter() - start})
    if complete and lower_bound is not None:
        gap = max(0.0, round(result.metric["max"], 12) - lower_bound)
        result.search.update(optimal=gap == 0.0, gap=gap)
    if not complete:
        placed = set(chosen.order)
        result.partial_order = [ids[w] for w in chosen.order]
        result.blocking_wires = [ids[w] for w in range(model.wire_count) if w not in placed]
        result.blocking_crossings = [k for k, (a, b) in enumerate(search.pairs)
                                     if not (a in placed and b in placed)]
        result.advice = _advice(model, chosen.order, stranded, search.options)
        result.unheld_wires = [ids[w] for w in stranded]
    return result
