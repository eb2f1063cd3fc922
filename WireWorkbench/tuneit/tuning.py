"""Bilevel tuned-wire optimization (Tune-It section 5): the fewest tuned points.

The upper level picks which bend points are *tuned* (made by the machine at
another angle, bent back by a person); the lower level picks their angles so
that the simulated machine bending (simulation.Simulator) is collision-free.
Search units follow the bend order: unit i is bend i and the feeds, arcs and
rotations up to the next bend (simulation.WireLayout.units).

Section 5 as written, and what we designed where the paper defers to its
appendices (not in the text we have):

- *Feasible Angle Operator* (5.1, Appendix D): the bend sweeps the made part
  round the outlet, and the returning pin sweeps [0, a] round it as seen from
  the made part, so the angles the bend itself can reach without contact are
  one interval per direction.  ``feasible_range`` sweeps to +-alpha_max and
  takes the first contact on each side (the swept test of simulation.py), so
  the range is [-a_minus, a_plus] (the paper's [0, a_max] on each side).
  With springback the pin takes the wire past the angle it keeps
  (Simulator.pin_turn): the sweep is of the pin's turn and the reach is the
  bend kept from its first contact, and alpha_max is the largest bend kept.
- *Angle range of the operator*: tuned angles are searched on a grid of
  ANGLE_STEP_DEG (5 deg) around the target, inside the feasible range and
  machine_bounds: [-alpha_max, alpha_max], or right after an arc only the
  arc's own direction, up to bend_after_arc_deg (the pin's reach).  The 10 deg minimum of section 3.2 (a person
  cannot place smaller bends) is applied twice: the machine angle of a tuned
  point is at least MIN_TUNE_DEG (so the person can find the point on the
  wire) and so is the bend the person makes there (machine to target).
  Candidates are tried nearest the target first, so the person's bends stay
  small.  The exact search (exact_minimum) uses the same grid without the
  feasible-range filter, so its minimum is a true lower bound for the beam
  search's answer.
- *Collision Resolving Operator* (5.1, Fig. 7): tune one tuned point (in a
  random order), then two, then three, until units j..i are all clear; the
  newly tuned point, when there is one, is always among those tuned.  At most
  CRO_MAX_CHECKS unit checks per call (a call that runs out reports failure:
  the search then treats that node as the paper treats an unresolved one).
- *Greedy* (5.1) and *beam search* (5.2): width 5, omega 0.3, candidates
  ranked by the number of constant points, then by the summed priority of
  their tuned points.  The random draws use numpy's default_rng(seed).
- *Priority L(p)* (Appendix H): the width of p's feasible range on the
  untuned wire W', over 2 alpha_max (the score stage, Table 2's Sc).  A
  tuned point with room to turn is more likely to resolve later collisions
  through CRO, so among nodes with as many constant points the one whose
  tuned points have the most room ranks first.
- *All nodes abandoned* (Appendix G): the level is retried from the previous
  beam with a wider CRO that may also tune the FALLBACK_NEIGHBOURS constant
  points nearest before the collision (the case of Fig. 8b, a collision-free
  point that must be tuned for a later one to be resolvable).  If that fails
  too, the search stops with ``Untunable``, naming the bend, the piece it hits
  for every angle tried, and what to change (Fig. 16).
"""
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .bending_setting import BendingMachine
from .simulation import Simulator

MIN_TUNE_DEG = 10.0
ANGLE_STEP_DEG = 5.0
FAO_COST = 4               # a feasible range costs about four unit checks
FAO_RESOLUTION_DEG = 0.25   # the feasible range's end, found to within this (reported early)
PREFILL_FIRST = 1         # trials whose verdicts are gathered together first (then doubling)
CRO_MAX_SUBSET = 3
CRO_MAX_CHECKS = 300
FALLBACK_NEIGHBOURS = 4
BEAM_WIDTH = 5
CONFIG_CACHE = 256
OMEGA = 0.3


class Untunable(Exception):
    """No tuning frees the wire: the message names the bend and what to change."""

    def __init__(self, message, bend=None, collision=None):
        super().__init__(message)
        self.bend = bend
        self.collision = collision


@dataclass
class Node:
    angles: np.ndarray
    tuned: tuple = ()           # bend indices (0-based) that are tuned
    score: float = 0.0          # summed priority of the tuned points

    @property
    def key(self):
        return tuple(np.round(self.angles, 6))


@dataclass
class Stats:
    nodes: int = 0
    cro_calls: int = 0
    unit_checks: int = 0
    cro_seconds: float = 0.0


@dataclass
class TuningResult:
    angles: np.ndarray               # machine angle of every bend
    target: np.ndarray               # design angle of every bend
    tuned: list                      # bend indices (0-based), ascending
    method: str
    stats: Stats = field(default_factory=Stats)

    def tuned_points(self, layout):
        """[{bend, step, s, machine_angle, target_angle}] in wire order."""
        return [{"bend": int(b) + 1, "step": int(layout.bend_steps[b]),
                 "s": float(layout.step_start_s[layout.bend_steps[b]]),
                 "machine_angle": float(self.angles[b]), "target_angle": float(self.target[b])}
                for b in self.tuned]


def machine_bounds(layout, profile, max_bend):
    """[low, high] (deg) of every bend the machine can make: +-alpha_max as the wire keeps it,
    and right after an arc only the arc's way, within what the pin can still turn from its
    contact with the curved wire (fabrication.fabricable: the rule the fitter keeps and the
    exporters check), so a tuned angle never turns back against an arc."""
    machine = BendingMachine.from_profile(profile) if profile is not None else None
    bounds = []
    for k in layout.bend_steps:
        before = layout.steps[k - 1] if k > 0 else None
        if machine is None or before is None or before.op != "arc" or not before.angle:
            bounds.append((-max_bend, max_bend))
            continue
        reach = min(max_bend, float(machine.bend_after_arc_deg(before.radius)))
        bounds.append((0.0, reach) if before.angle > 0 else (-reach, 0.0))
    return bounds


class Tuner:
    """The section 5 search on one bend program and machine model."""

    def __init__(self, program, model, seed=None, progress=None, memory=None):
        """``memory``: another Tuner of the same program and model whose simulator and
        remembered verdicts this one shares (they are facts of the wire, not of a search)."""
        self.sim = Simulator(program, model) if memory is None else memory.sim
        self._first_check = self.sim.checks
        self.layout = self.sim.layout
        self.target = self.layout.target_angles.copy()
        self.count = len(self.target)
        self.max_bend = self.sim.largest_bend     # alpha_max as the wire keeps it (springback)
        self.bounds = machine_bounds(self.layout, self.sim.model.profile, self.max_bend)
        self.rng = np.random.default_rng(seed)
        self.progress = progress
        self.stats = Stats()
        self.priority = None
        self.timings = {}
        self._configs = {} if memory is None else memory._configs
        self._verdicts = {} if memory is None else memory._verdicts
        self._ranges = {} if memory is None else memory._ranges
        self._last_config = None
        self._fao_charge = 0     # feasible ranges computed by CRO, in unit checks
        self._budget_end = 0

    # -- simulation helpers -------------------------------------------------------------
    def _clear(self, angles, units):
        for unit in units:
            if self.collision(angles, unit) is not None:
                return False
        return True

    def configuration(self, angles):
        """The simulator's configuration of these angles, cached: beam nodes that keep their
        angles from one level to the next are not rebuilt."""
        key = np.asarray(angles, dtype=float).tobytes()
        config = self._configs.get(key)
        if config is None:
            if len(self._configs) > CONFIG_CACHE:
                self._configs.clear()
            # trials differ from the last wire built in a few bends: its start is reused
            config = self._configs[key] = self.sim.configuration(angles, self._last_config)
            self._last_config = config
        return config

    def collision(self, angles, unit):
        """The first collision of a unit (check_unit), remembered: a unit's verdict depends
        only on the bends before it, angles[:unit], and CRO tries the same prefixes again
        and again.  A remembered verdict still counts as a unit check, so CRO's budget, and
        so the search and its answer, are those of checking every time."""
        angles = np.asarray(angles, dtype=float)
        key = (unit, angles[:unit].tobytes())
        if key in self._verdicts:
            self.sim.checks += 1
            return self._verdicts[key]
        found = self._verdicts[key] = self.sim.check_unit(unit, self.configuration(angles))
        return found

    def feasible_range(self, angles, bend):
        """[low, high] (deg) the bend can reach with no contact during its own motion
        (remembered: it depends only on the bends before it)."""
        return self.feasible_ranges(angles, [bend])[0]

    def feasible_ranges(self, angles, bends):
        """feasible_range of each of ``bends`` under one angle set, the sweeps of those not
        remembered run together (Simulator.first_contacts)."""
        angles = np.asarray(angles, dtype=float)
        keys = [(bend, angles[:bend].tobytes()) for bend in bends]
        todo = [bend for bend, key in zip(bends, keys) if key not in self._ranges]
        steps = [self.layout.bend_steps[bend] for bend in todo]
        made = [k for k in steps if self.layout.chords_before[k] > 0]
        turn = self.sim.model.max_bend_deg
        # the pin's turn to its first contact on each side; the bend the wire keeps from there
        # (the returning pin sweeps only that kept bend, so this is on the safe side)
        fractions = iter(self.sim.first_contacts(self.configuration(angles),
                                                 [(k, side * turn) for k in made for side in (1.0, -1.0)],
                                                 FAO_RESOLUTION_DEG) if made else ())
        for bend, k in zip(todo, steps):
            reach = [self.max_bend, self.max_bend]
            if self.layout.chords_before[k] > 0:
                reach = [self.max_bend if fraction is None else self.sim.kept_angle(fraction * turn)
                         for fraction in (next(fractions), next(fractions))]
            self._ranges[bend, angles[:bend].tobytes()] = (-reach[1], reach[0])
        return [self._ranges[key] for key in keys]

    def grid(self, bend, low, high):
        """Candidate tuned angles of a bend inside [low, high], nearest the target first."""
        target = self.target[bend]
        top = int(math.floor((2 * self.max_bend) / ANGLE_STEP_DEG))
        offsets = ANGLE_STEP_DEG * np.arange(-top, top + 1)
        values = target + offsets
        ok = (np.abs(offsets) >= MIN_TUNE_DEG - 1e-9) & (np.abs(values) >= MIN_TUNE_DEG - 1e-9) \
            & (values >= max(low, self.bounds[bend][0]) - 1e-9) & (values <= min(high, self.bounds[bend][1]) + 1e-9)
        values = values[ok]
        return values[np.argsort(np.abs(values - target), kind="stable")]

    def compute_priority(self):
        """L(p) of every bend point on the untuned wire (the score stage)."""
        start = time.perf_counter()
        ranges = np.array(self.feasible_ranges(self.target, list(range(self.count)))).reshape(-1, 2)
        self.priority = (ranges[:, 1] - ranges[:, 0]) / (2.0 * self.max_bend)
        self.timings["score"] = time.perf_counter() - start
        return self.priority

    # -- Collision Resolving Operator ---------------------------------------------------
    def cro(self, node, unit, tunable, must=None, max_subset=CRO_MAX_SUBSET):
        """Angles that make units 1..unit clear by changing tuned points of ``tunable``
        (always including ``must`` when given), or None."""
        self.stats.cro_calls += 1
        start = time.perf_counter()
        try:
            return self._cro(node, unit, sorted(tunable), must, max_subset)
        finally:
            self.stats.cro_seconds += time.perf_counter() - start

    def _cro(self, node, unit, tunable, must, max_subset):
        self._budget_end = self.sim.checks + self._fao_charge + CRO_MAX_CHECKS
        others = [b for b in tunable if b != must]
        for size in range(1, max_subset + 1):
            extra = size - (1 if must is not None else 0)
            if extra < 0 or extra > len(others):
                continue
            subsets = [tuple(sorted(c + ((must,) if must is not None else ())))
                       for c in itertools.combinations(others, extra)]
            order = self.rng.permutation(len(subsets))
            for index in order:
                found = self._assign(node.angles.copy(), list(subsets[index]), unit)
                if found is not None:
                    return found
                if self._spent():
                    return None
        return None

    def _candidates(self, angles, bend):
        """Grid angles of a bend, nearest the target first; after the nearest, only those
        in the feasible range (computed lazily: the nearest one mostly succeeds)."""
        values = self.grid(bend, -self.max_bend, self.max_bend)
        if not len(values):
            return
        yield values[0]
        low, high = self.feasible_range(angles, bend)
        self._fao_charge += FAO_COST
        for value in values[1:]:
            if low - 1e-9 <= value <= high + 1e-9:
                yield value

    def _trials(self, angles, bend, units):
        """The angles with the bend at each candidate in turn (_candidates' order and
        laziness).  After the first, the verdicts of ``units`` for the next trials are
        gathered ahead, PREFILL_FIRST of them and then twice as many each time, in one
        batched check per unit (Simulator.check_units) into the remembered verdicts, which
        the loop then reads: facts of the wire, so the search, its unit-check count and
        its answer are those of checking one trial at a time."""
        candidates = self._candidates(angles, bend)
        for value in candidates:
            trial = angles.copy()
            trial[bend] = value
            yield trial
            break
        rest, start, chunk = list(candidates), 0, PREFILL_FIRST
        while start < len(rest):
            trials = []
            for value in rest[start:start + chunk]:
                trial = angles.copy()
                trial[bend] = value
                trials.append(trial)
            self._prefill(trials, units)
            yield from trials
            start, chunk = start + chunk, 2 * chunk

    def _prefill(self, trials, units):
        """Remember the verdicts of ``units`` for every trial, in unit order, until a trial
        collides (as _clear would stop), checking all trials of a unit at once; the unit
        checks are not counted here (the search counts them when it reads them)."""
        counted = self.sim.checks
        alive = list(trials)
        for unit in units:
            keys = {(unit, trial[:unit].tobytes()): trial for trial in alive}
            todo = [key for key in keys if key not in self._verdicts]
            if todo:
                hits = self.sim.check_units(unit, [self.configuration(keys[key]) for key in todo])
                self._verdicts.update(zip(todo, hits))
            alive = [trial for trial in alive if self._verdicts[(unit, trial[:unit].tobytes())] is None]
            if not alive:
                break
        self.sim.checks = counted

    def _spent(self):
        """Whether this CRO call has used its CRO_MAX_CHECKS unit checks (a feasible range
        counts as FAO_COST of them)."""
        return self.sim.checks + self._fao_charge >= self._budget_end

    def _assign(self, angles, subset, unit):
        """Depth-first over the subset's bends in wire order, each on its grid inside
        its feasible range; units from the subset's first bend to ``unit`` must clear."""
        if self._spent():
            return None
        bend, rest = subset[0], subset[1:]
        # the units each trial must clear: up to the next tuned bend, or all up to ``unit``
        units = list(range(bend + 1, rest[0] + 1)) if rest else [unit] + list(range(bend + 1, unit))
        for trial in self._trials(angles, bend, units):
            if self._spent():
                return None
            if rest:
                # the units between this bend and the next tuned one must already clear
                if not self._clear(trial, units):
                    continue
                found = self._assign(trial, rest, unit)
            else:
                found = trial if self._clear(trial, units) else None
            if found is not None:
                return found
        return None

    # -- the searches -------------------------------------------------------------------
    def _child(self, node, bend, angles, tuned):
        tuned = tuple(sorted(set(tuned) | {b for b in range(bend + 1)
                                            if abs(angles[b] - self.target[b]) > 1e-9}))
        self.stats.nodes += 1
        return Node(angles, tuned, float(sum(self.priority[b] for b in tuned)))

    def _first_unit_check(self):
        found = self.collision(self.target, 0)
        if found is not None:
            raise Untunable("the wire collides before its first bend (%s): no bend angle can "
                            "change that; shorten the first segment or pick a machine with "
                            "more room in front of the outlet"
                            % found.describe(self.layout.program), 0, found)

    def greedy(self):
        """Section 5.1: tune a point when its bend collides, resolve with CRO."""
        if self.priority is None:
            self.compute_priority()
        self._first_unit_check()
        node = Node(self.target.copy())
        for bend in range(self.count):
            unit = bend + 1
            if self.collision(node.angles, unit) is None:
                continue
            tunable = set(node.tuned) | {bend}
            angles = self.cro(node, unit, tunable, must=bend)
            if angles is None:
                self._fail(node, bend)
            node = self._child(node, bend, angles, node.tuned + (bend,))
            self._report(unit)
        self.stats.unit_checks = self.sim.checks - self._first_check
        return TuningResult(node.angles, self.target, list(node.tuned), "greedy", self.stats)

    def beam(self, width=BEAM_WIDTH, omega=OMEGA):
        """Section 5.2: beam search over constant/tuned choices, bend by bend."""
        if self.priority is None:
            self.compute_priority()
        self._first_unit_check()
        beam = [Node(self.target.copy())]
        for bend in range(self.count):
            children = self._expand(beam, bend, omega, wide=False)
            if not children:
                children = self._expand(beam, bend, omega, wide=True)
            if not children:
                self._fail(beam[0], bend)
            beam = self._select(children, width)
            self._report(bend + 1)
        best = beam[0]
        self.stats.unit_checks = self.sim.checks - self._first_check
        return TuningResult(best.angles, self.target, list(best.tuned), "beam", self.stats)

    def _expand(self, beam, bend, omega, wide):
        unit = bend + 1
        children = []
        for node in beam:
            hit = self.collision(node.angles, unit) is not None
            tunable = set(node.tuned)
            if wide:
                before = [b for b in range(bend - 1, -1, -1) if b not in tunable]
                tunable |= set(before[:FALLBACK_NEIGHBOURS])
            # constant point: always explored
            if not hit:
                children.append(self._child(node, bend, node.angles.copy(), node.tuned))
            elif tunable:
                angles = self.cro(node, unit, tunable)
                if angles is not None:
                    children.append(self._child(node, bend, angles, node.tuned))
            # tuned point: when it collides, or with probability omega
            if hit or self.rng.random() < omega:
                angles = self.cro(node, unit, tunable | {bend}, must=bend)
                if angles is not None:
                    children.append(self._child(node, bend, angles, node.tuned + (bend,)))
        return children

    @staticmethod
    def _select(children, width):
        unique = {}
        for child in children:
            unique.setdefault(child.key, child)
        ranked = sorted(unique.values(), key=lambda n: (len(n.tuned), -n.score))
        return ranked[:width]

    def _report(self, unit):
        if self.progress is not None and self.progress(unit / max(self.count, 1)) is False:
            raise Untunable("tuning cancelled")

    def _fail(self, node, bend):
        """Fig. 16: the bend no tuning frees, what it hits and what to change."""
        unit = bend + 1
        found = self.collision(node.angles, unit)
        layout = self.layout
        step = layout.bend_steps[bend]
        low, high = self.feasible_range(node.angles, bend)
        what = found.describe(layout.program) if found is not None else "a collision"
        raise Untunable(
            "bend %d (step %d, %.1f mm from the wire start, %.1f deg) cannot be made "
            "collision-free by any tuning of it or of the bends before it: %s; this bend alone "
            "can reach only %.1f to %.1f deg before the made wire touches the machine.  Change "
            "the design here: split the wire at this bend, shorten or reshape the part made "
            "before it, or use a machine with more room around the outlet"
            % (bend + 1, step, layout.step_start_s[step], self.target[bend], what, low, high),
            bend + 1, found)


def exact_minimum(program, model, max_tuned=None, max_checks=20000):
    """The fewest tuned points over the tuned-angle grid (branch and bound), or None
    when the check budget runs out first.  Returns (count, angles) or (None, None).

    Depth first over the bends in order with a budget of k tuned points,
    k = 0, 1, ...: at each bend, the constant choice when its unit clears, then
    every grid angle (if budget remains).  A unit's
    verdict depends only on the bends up to it, so a collision prunes the
    whole subtree; the first k with a solution is the minimum.
    """
    tuner = Tuner(program, model)
    count = tuner.count
    checks = [0]
    limit = count if max_tuned is None else min(count, max_tuned)
    if tuner.collision(tuner.target, 0) is not None:
        return None, None

    class OutOfBudget(Exception):
        pass

    def clear(angles, unit):
        checks[0] += 1
        if checks[0] > max_checks:
            raise OutOfBudget
        return tuner.collision(angles, unit) is None

    def search(angles, bend, left):
        if bend == count:
            return angles
        if clear(angles, bend + 1):
            found = search(angles, bend + 1, left)
            if found is not None:
                return found
        if left == 0:
            return None
        for value in tuner.grid(bend, -tuner.max_bend, tuner.max_bend):
            trial = angles.copy()
            trial[bend] = value
            if clear(trial, bend + 1):
                found = search(trial, bend + 1, left - 1)
                if found is not None:
                    return found
        return None

    try:
        for k in range(limit + 1):
            found = search(tuner.target.copy(), 0, k)
            if found is not None:
                return k, found
    except OutOfBudget:
        return None, None
    return None, None
