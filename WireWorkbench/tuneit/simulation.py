"""The machine-bending stage, simulated (Tune-It 3.1 and the collision-free constraint, Fig. 3).

A bend program is played in the machine frame of machine_model (outlet at
the origin, wire leaving along +x, pin turning about z).  The *made part* is
the wire already out of the outlet; each step moves it rigidly:

- feed L: it slides out by L along +x, and a straight piece [0, L] appears;
- bend a (flexion bending): the pin pushes it round the outlet about z (a
  positive program bend turns the next heading toward +y, so the made part
  swings the other way) to the springback-compensated angle the machine
  commands, ``Simulator.pin_turn(a)``, past a; the wire springs back to a as
  the pin returns, then the pin returns home alone.  The made part sweeps
  [0, pin_turn(a)] against the body; the pin, seen from the made part, only
  [0, a] (it moves with the wire until the wire rests at a);
- rotate b (3D benders): it turns about the x axis by +b;
- arc (interpolated or strike bending): it turns about the arc's centre
  (0, -sign R, 0) by -angle while the new arc forms on that circle; where the
  profile's arc springback models (fabrication.arc_springback) take the wire
  further, the made part also sweeps that overshoot (``Simulator.arc_overshoot``:
  each strike's stroke, ``strike_push``; the held pin's angle, ``held_overshoot``).

The wire is a chain of chords: one per line, and arcs cut into chords at
most CHORD_SAGITTA_MM off the arc (strike-bent arcs also carry the sagitta
of their L_in strikes), each chord a capsule of the wire's radius plus that
margin, so the chords cover the real wire.

What is checked, and why that is the whole motion, not only its end:

- *Machine body* (the profile's boxes and cylinders, plus the unfed wire on
  the -x axis) during every motion: an *element* is a piece [u0, u1] of a
  chord over a time interval [t0, t1].  Every point of it stays within
  ``reach`` of the piece's midpoint at the interval's midpoint: half the
  piece's length plus the largest displacement over half the interval
  (2 (rho + half piece) sin(phi / 4) for a turn phi about an axis at
  distance rho, half the slide for a feed).  Distance is 1-Lipschitz, so an
  element whose midpoint clearance exceeds its reach is clear throughout.
  Undecided elements are cut in SPLIT, in space or in time, whichever dominates,
  until their reach is below SWEEP_TOL_MM.  Hence the bound stated by
  ``Simulator``: *no contact is ever missed*, and a contact is reported only
  where the true clearance is below SWEEP_TOL_MM (0.05 mm): the verdict
  "collision-free" is conservative by at most that.  Far parts of the wire
  are cleared by one evaluation of a whole chord over the whole motion.
- *The pin*: during the push the pin turns with the made part; on its way
  back home it sweeps, seen from the made part, the angles [0, a] round the
  outlet on its pushing side.  It is tested as a solid in that same sweep,
  against the made part less the segment it pushes.  A strike-bent arc is
  many small such bends: the pin's return after each strike is swept the
  same way (``Simulator.strike_returns``).
- *The wire itself*: non-adjacent pieces (arc-length gap at least
  ``adjacency_window``: two pieces meeting at the sharpest bend the machine
  makes, alpha_max, are farther than a diameter beyond it) must stay a wire
  diameter apart.  Once formed, wire never moves relative to the rest of the
  made part, so the made part's shape only grows: two pieces that touch at
  any moment still touch at the end of the step.  Testing each step's new
  chords against all earlier ones at the end of the step (exact
  segment-segment distances) is therefore exact for the motion.

Vectorized with numpy over all elements; the search (tuning.py) calls
``Simulator.check_unit`` for one bend at a time, or ``check_units`` for the
same unit under several angle sets at once (their made parts swept in one
pass, one verdict each: ``swept_contact``'s groups, each chord turning by its
own wire's angle), asking about the same wire under many angle sets, so what
depends on part of the wire only is
remembered: the verdicts of the blocks nearest the outlet under the bends
after them, a bend's first contact there, the new wire against the body
(tests compare each with a plain sweep of the whole made part).  The wire in the program
frame is rebuilt from the bend angles by one pass over the steps' frames.
"""
import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import strike_count
from ..fabrication.arc_springback import ArcModels
from ..fabrication.fabricable import circle_contact, kept_bend
from ..fabrication.single_bend import compensate
from .machine_model import Cylinder, SolidSet, machine_model, wrap_angle

SWEEP_TOL_MM = 0.05      # motions are refined until every point moves less than this
CHORD_SAGITTA_MM = 0.02  # arcs become chords no farther than this from the arc
SPLIT = 4                # an undecided element is cut into this many
FLIP = np.array([-1.0, -1.0, 1.0])   # program frame (heading, left, normal) -> machine axes
UNFED_WIRE_MM = 1000.0   # length of the unfed wire modelled behind the outlet
NEAR_BLOCKS = 4          # verdicts remembered for this many blocks nearest the outlet
BLOCK_CACHE = 200000
CULL_MM = 2.0 * SWEEP_TOL_MM   # beyond a capsule, where no element can be undecided (may_meet)


@dataclass
class Collision:
    step: int          # index of the program step during which it happens
    unit: int          # search unit: 0 before the first bend, k from bend k on
    kind: str          # "body", "pin" or "self"
    what: str          # the solid hit, or the other piece of wire
    s: float           # arc length (mm) from the wire start of the made-wire point that hits
    fraction: float    # how far through the motion (0 start, 1 end)

    def describe(self, program=None):
        op = program.steps[self.step].op if program is not None else "step"
        place = "%s at step %d" % (op, self.step)
        if self.kind == "self":
            return "%s: the wire at %.1f mm from its start hits %s" % (place, self.s, self.what)
        return "%s: the wire at %.1f mm from its start hits the %s (%.0f%% through the motion)" \
            % (place, self.s, self.what, 100.0 * self.fraction)

    def to_json(self):
        return {"step": self.step, "unit": self.unit, "kind": self.kind, "what": self.what,
                "s": self.s, "fraction": self.fraction}


def _rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _arc_local(radius, turn, phis):
    """Points of an arc in its step frame (heading x, left y) at turned angles phis >= 0."""
    sign = math.copysign(1.0, turn)
    return np.column_stack([radius * np.sin(phis), sign * radius * (1.0 - np.cos(phis)),
                            np.zeros(len(phis))])


@dataclass
class Motion:
    """A rigid motion of the made part in the machine frame over a step (t from 0 to 1)."""
    axis: np.ndarray = None     # unit rotation axis, or None for a slide
    centre: np.ndarray = None
    angle: float = 0.0          # radians at t = 1
    shift: np.ndarray = None    # slide at t = 1

    def __post_init__(self):
        # whether every point keeps its z (a slide in the bend plane, a turn about z)
        self.keeps_z = abs(float(self.shift[2])) == 0.0 if self.axis is None else \
            abs(self.axis[0]) == 0.0 and abs(self.axis[1]) == 0.0

    def at(self, points, t):
        """Positions of points (n, 3) at per-point times t (n,)."""
        if self.axis is None:
            return points + t[:, None] * self.shift
        v = points - self.centre
        k = self.axis
        if self.keeps_z and k[2] == 1.0:     # a turn in the bend plane: Rodrigues' terms that stay
            theta = self.angle * t
            cos, sin = np.cos(theta), np.sin(theta)
            out = np.empty_like(v)
            out[:, 0] = self.centre[0] + v[:, 0] * cos - v[:, 1] * sin
            out[:, 1] = self.centre[1] + v[:, 1] * cos + v[:, 0] * sin
            out[:, 2] = self.centre[2] + (v[:, 2] * cos + v[:, 2] * (1.0 - cos))
            return out
        kv = np.column_stack([k[1] * v[:, 2] - k[2] * v[:, 1], k[2] * v[:, 0] - k[0] * v[:, 2],
                              k[0] * v[:, 1] - k[1] * v[:, 0]])
        theta = self.angle * t
        cos, sin = np.cos(theta)[:, None], np.sin(theta)[:, None]
        return self.centre + v * cos + kv * sin + (v @ k)[:, None] * k * (1.0 - cos)

    def bound(self, points, half, spread):
        """Largest displacement, over half-interval ``half`` (n,), of any point within
        ``spread`` (n,) of ``points`` (n, 3) from where it is at the interval's midpoint."""
        if self.axis is None:
            return half * float(np.sqrt(self.shift @ self.shift))
        v = points - self.centre
        along = v @ self.axis
        rho = np.sqrt(np.maximum((v * v).sum(axis=1) - along * along, 0.0)) + spread
        return 2.0 * rho * np.sin(np.minimum(abs(self.angle) * half, math.pi) / 2.0)


STILL = Motion(shift=np.zeros(3))


def _about_outlet(turn_deg):
    """The made part's motion in a bend the pin turns by turn_deg."""
    return Motion(np.array([0.0, 0.0, 1.0]), np.zeros(3), -math.radians(turn_deg))


def swept_contact(starts, ends, margins, motion, clearance, earliest=True, resolution=0.0, before=None,
                  groups=None, turns=None):
    """First contact of moving chords starts-ends (n, 3) (capsules of radius
    ``margins``) with an obstacle whose signed distance is ``clearance(points,
    chords, along)``: (time in [0, 1], chord, position along it in [0, 1]) or None.

    The space-time split of the module docstring; with earliest=False it
    stops at the first contact found (enough for a yes/no verdict).  With a
    ``resolution``, the earliest time is found to within it (reported early).
    ``before``: a time some other contact already reaches; elements starting
    at or after it are not refined (they cannot come first), and None is
    returned unless a contact earlier than it is found.

    ``groups`` (n,) ints from 0: chords of several wires swept at once, one verdict each:
    {group: the contact its chords alone would give}; with earliest, each group has its
    own earliest contact, and ``before`` may be one time per group (inf: none).  ``turns``
    (n,): each chord's own turn angle (rad) about the motion's axis."""
    count = len(starts)
    if count == 0:
        return None if groups is None else {}
    chord = np.arange(count)
    group_count = None if groups is None else int(groups.max()) + 1 if np.ndim(before) == 0 else len(before)
    found, done = {}, None if groups is None else np.zeros(group_count, dtype=bool)
    u0, u1 = np.zeros(count), np.ones(count)
    t0, t1 = np.zeros(count), np.ones(count)
    lengths = np.sqrt(np.einsum("ij,ij->i", ends - starts, ends - starts))
    best = None if before is None else (before, -1, 0.0)
    if earliest and groups is not None:      # per group: earliest time, its chord and place
        best = [np.broadcast_to(np.inf if before is None else np.asarray(before, dtype=float),
                                done.shape).copy(), np.full(done.shape, -1), np.zeros(done.shape)]
    while chord.size:
        um, tm = (u0 + u1) / 2.0, (t0 + t1) / 2.0
        rest = starts[chord] + um[:, None] * (ends[chord] - starts[chord])
        spread = lengths[chord] * (u1 - u0) / 2.0
        now = motion if turns is None else Motion(motion.axis, motion.centre, turns[chord])
        drift = now.bound(rest, (t1 - t0) / 2.0, spread)
        reach = spread + drift
        gap = clearance(now.at(rest, tm), chord, um) - margins[chord]
        touching = gap <= 0.0
        fine = ((reach <= SWEEP_TOL_MM) & (gap < reach)) | (touching & (t1 - t0 <= resolution))
        if not earliest and (touching | fine).any():
            times = np.where(touching, tm, t0)
            if groups is None:
                first = int(np.argmax(touching | fine))
                return float(times[first]), int(chord[first]), float(um[first])
            rows = np.flatnonzero(touching | fine)
            hit, first = np.unique(groups[chord[rows]], return_index=True)
            for group, row in zip(hit, rows[first]):
                found[int(group)] = (float(times[row]), int(chord[row]), float(um[row]))
            done[hit] = True
        # a touching midpoint bounds the first contact by its time; an undecided fine
        # element is taken as a contact from its start (conservative)
        for hits, times in ((touching, tm), (fine, t0)) if earliest else ():
            if groups is not None:
                _earliest_by_group(best, np.flatnonzero(hits), groups[chord], times, chord, um)
            elif hits.any():
                first = int(np.argmin(np.where(hits, times, np.inf)))
                if best is None or times[first] < best[0]:
                    best = (float(times[first]), int(chord[first]), float(um[first]))
        keep = ~fine & (gap < reach)
        if earliest and groups is not None:
            keep &= t0 < best[0][groups[chord]]
        elif best is not None:
            keep &= t0 < best[0]
        if done is not None:
            keep &= ~done[groups[chord]]
        if not keep.any():
            break
        chord, u0, u1, t0, t1 = chord[keep], u0[keep], u1[keep], t0[keep], t1[keep]
        # quarter each element in space or in time, whichever dominates its reach (piece j
        # of every element, then piece j + 1: rows (SPLIT, n) flattened)
        space = (spread[keep] >= drift[keep])[None, :]
        du, dt = u1 - u0, t1 - t0
        u0, u1, t0, t1 = (np.where(space, u0 + _LOW * du, u0).ravel(), np.where(space, u0 + _HIGH * du, u1).ravel(),
                          np.where(space, t0, t0 + _LOW * dt).ravel(), np.where(space, t1, t0 + _HIGH * dt).ravel())
        chord = np.tile(chord, SPLIT)
    if earliest and groups is not None:
        return {int(group): (float(best[0][group]), int(best[1][group]), float(best[2][group]))
                for group in np.flatnonzero(best[1] >= 0)}
    if groups is not None:
        return found
    return None if best is not None and best[1] < 0 else best


def _earliest_by_group(best, rows, row_groups, times, chord, um):
    """Lower each group's best (times, chords, places) to its earliest of ``rows``, the
    first such row on ties (the single-wire sweep's argmin)."""
    if not rows.size:
        return
    order = rows[np.lexsort((times[rows], row_groups[rows]))]     # stable: row order on ties
    group, first = np.unique(row_groups[order], return_index=True)
    pick = order[first]
    better = times[pick] < best[0][group]
    group, pick = group[better], pick[better]
    best[0][group], best[1][group], best[2][group] = times[pick], chord[pick], um[pick]


_LOW = (np.arange(SPLIT) / SPLIT)[:, None]          # piece j of an element covers [j, j + 1] / SPLIT
_HIGH = (np.arange(1, SPLIT + 1) / SPLIT)[:, None]


def may_meet(starts, ends, reach, motion, solids, turns=None):
    """Whether each chord starts-ends (n, 3), as a capsule of radius ``reach`` (n,), can
    meet one of the solids' bounding boxes at some time of the motion (``turns``: each
    chord's own angle, as swept_contact's).  False only where it cannot: for a slide, the
    chord's box stretched by the slide; for a turn about a vertical axis, which keeps every
    point's distance to the axis and its z, the chord's distance range to the axis and its
    polar angles widened by the turn, against the solids' (SolidSet.polar_bounds); any
    other motion is not culled."""
    count = len(starts)
    if motion.axis is None:
        low = np.minimum(starts, ends) - reach[:, None] + np.minimum(motion.shift, 0.0)
        high = np.maximum(starts, ends) + reach[:, None] + np.maximum(motion.shift, 0.0)
        return ((low[:, None, :] <= solids.box_high) & (high[:, None, :] >= solids.box_low)).all(axis=2).any(axis=1)
    if not motion.keeps_z:
        return np.ones(count, dtype=bool)
    turn = (motion.angle if turns is None else turns) * motion.axis[2]
    a, b = starts[:, :2] - motion.centre[:2], ends[:, :2] - motion.centre[:2]
    inner, outer = _axis_distances(a, b)
    rho_low, rho_high, towards, solid_half = solids.polar_bounds(motion.centre)
    first = np.arctan2(a[:, 1], a[:, 0])
    span = wrap_angle(np.arctan2(b[:, 1], b[:, 0]) - first)
    # a capsule away from the axis spans its centre line's angles and asin(reach / inner) more
    widen = np.full(count, math.pi)
    away = inner > reach
    widen[away] = np.arcsin(reach[away] / inner[away])
    middle = first + span / 2.0 + turn / 2.0
    half = (np.abs(span) + np.abs(turn)) / 2.0 + widen
    z_low = np.minimum(starts[:, 2], ends[:, 2]) - reach
    z_high = np.maximum(starts[:, 2], ends[:, 2]) + reach
    room = half[:, None] + solid_half[None, :]
    return (((inner - reach)[:, None] <= rho_high) & ((outer + reach)[:, None] >= rho_low) &
            (z_low[:, None] <= solids.box_high[:, 2]) & (z_high[:, None] >= solids.box_low[:, 2]) &
            ((room >= math.pi) | (np.abs(wrap_angle(middle[:, None] - towards)) <= room))).any(axis=1)


def _axis_distances(a, b):
    """Nearest and farthest distances to the origin of 2D segments a-b (n, 2)."""
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    ex, ey = bx - ax, by - ay
    along = np.clip(-(ax * ex + ay * ey) / np.maximum(ex * ex + ey * ey, 1e-300), 0.0, 1.0)
    inner = np.hypot(ax + along * ex, ay + along * ey)
    return inner, np.maximum(np.hypot(ax, ay), np.hypot(bx, by))


def _radial_overlap(starts, ends, centre, reach):
    """Whether each segment's distances to the z axis reach [centre - reach, centre + reach]."""
    inner, outer = _axis_distances(starts[:, :2], ends[:, :2])
    return (inner <= centre + reach) & (outer >= centre - reach)


def segment_segment_distance(a0, a1, b0, b1):
    """Distances between segments a0-a1 (n, 3) and b0-b1 (n, 3), pairwise by row."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * np.maximum(a * e, 1e-300), (b * f - c * e) / denom, 0.0)
        s = np.clip(s, 0.0, 1.0)
        t = np.where(e > 1e-300, (b * s + f) / e, 0.0)
        clamped = np.clip(t, 0.0, 1.0)
        s = np.where(t != clamped, np.clip(np.where(a > 1e-300, (b * clamped - c) / a, 0.0),
                                           0.0, 1.0), s)
    closest = (a0 + s[:, None] * d1) - (b0 + clamped[:, None] * d2)
    return np.sqrt(np.einsum("ij,ij->i", closest, closest))


class WireLayout:
    """The wire of a bend program as chords fixed in each step's own frame; the bend
    angles place them.  Chords are listed in step order, so the made part before
    step k is a prefix."""

    def __init__(self, program, strike_increment=2.0):
        self.program = program
        self.steps = program.steps
        self.bend_steps = [k for k, st in enumerate(self.steps) if st.op == "bend"]
        self.target_angles = np.array([self.steps[k].angle for k in self.bend_steps], float)
        chords = []
        self.step_start_s = np.zeros(len(self.steps) + 1)
        s = 0.0
        for k, step in enumerate(self.steps):
            self.step_start_s[k] = s
            if step.op not in ("feed", "arc"):
                continue
            if step.op == "feed" or not math.isfinite(step.radius):
                ends = np.array([[0.0, 0.0, 0.0], [step.length, 0.0, 0.0]])
                along, margin = np.array([0.0, step.length]), 0.0
            else:
                turn, radius = math.radians(step.angle), step.radius
                # a strike-bent arc is a polygon of L_in strikes: its sagitta off the arc
                strikes = strike_increment ** 2 / (8.0 * radius) if step.method == "strike" else 0.0
                max_piece = 2.0 * math.acos(max(-1.0, 1.0 - CHORD_SAGITTA_MM / radius))
                pieces = max(1, int(math.ceil(abs(turn) / max_piece)))
                phis = np.linspace(0.0, abs(turn), pieces + 1)
                margin = radius * (1.0 - math.cos(abs(turn) / pieces / 2.0)) + strikes
                ends, along = _arc_local(radius, turn, phis), phis * radius
            pieces = len(ends) - 1
            chords.append((ends[:-1], ends[1:], np.full(pieces, k), s + along[:-1], s + along[1:],
                           np.full(pieces, margin)))
            s += step.length
        self.step_start_s[len(self.steps)] = s
        self.length = s
        if not chords:
            raise WireWBError("the bend program makes no wire (no feed or arc steps)")
        (self.chord_a, self.chord_b, self.chord_owner, self.chord_s0, self.chord_s1,
         self.chord_margin) = (np.concatenate(part) for part in zip(*chords))
        steps_count = len(self.steps)
        self.chords_before = np.searchsorted(self.chord_owner, np.arange(steps_count + 1))
        # search units: unit 0 = steps before the first bend; unit u = bend u and what follows
        self.units = list(zip([0] + self.bend_steps, self.bend_steps + [steps_count]))
        self._moves = self._step_moves()
        # a wire with no rotation stays in its bend plane: each step turns its frame about the
        # normal, so the frames follow from the summed turns (frames_in_plane)
        self.in_plane = not any(st.op == "rotate" and st.angle != 0 for st in self.steps)
        self._turns = np.array([math.radians(st.angle) if st.op == "arc" and math.isfinite(st.radius)
                                else 0.0 for st in self.steps])
        self._offsets = np.zeros((steps_count, 3))
        for k, move in enumerate(self._moves):
            if move is not None and move[0] is not None:
                self._offsets[k] = (move[0], 0.0, 0.0) if np.ndim(move[0]) == 0 else move[0]

    def frames(self, angles, base=None):
        """(positions (S+1, 3), frames (S+1, 3, 3)) before each step and at the end, in the
        program frame, with the bend steps at ``angles``; frame columns heading, left, normal.
        With ``base`` (positions, frames, angles of another configuration), the steps before
        the first bend whose angle differs are copied from it: they do not depend on it."""
        if self.in_plane:
            return self.frames_in_plane(angles)
        count = len(self.steps)
        start, bend = 0, 0
        if base is not None:
            differs = np.flatnonzero(np.asarray(base[2]) != np.asarray(angles))
            bend = int(differs[0]) if differs.size else len(self.bend_steps)
            start = self.bend_steps[bend] if bend < len(self.bend_steps) else count
            positions, frames = base[0].copy(), base[1].copy()
        else:
            positions = np.zeros((count + 1, 3))
            frames = np.zeros((count + 1, 3, 3))
            positions[0], frames[0] = np.zeros(3), np.eye(3)
        position, frame = positions[start], frames[start]
        for k in range(start, count):
            positions[k], frames[k] = position, frame
            step, move = self.steps[k], self._moves[k]
            if step.op == "bend":
                frame = frame @ _rz(math.radians(angles[bend]))
                bend += 1
            elif move is not None:
                offset, turn = move
                if offset is not None:
                    position = position + (offset * frame[:, 0] if np.ndim(offset) == 0 else frame @ offset)
                if turn is not None:
                    frame = frame @ turn
        positions[count], frames[count] = position, frame
        return positions, frames

    def frames_in_plane(self, angles):
        """frames() of a wire that never rotates, in one pass: the heading before each step
        is the running sum of the turns before it (bends at ``angles``, arcs), each frame
        that turn about the normal, and each position the running sum of the steps'
        offsets turned by their headings."""
        turns = self._turns.copy()
        turns[self.bend_steps] = np.radians(angles)
        heading = np.concatenate([[0.0], np.cumsum(turns)])
        cos, sin = np.cos(heading), np.sin(heading)
        frames = np.zeros((len(heading), 3, 3))
        frames[:, 0, 0], frames[:, 1, 0], frames[:, 0, 1], frames[:, 1, 1] = cos, sin, -sin, cos
        frames[:, 2, 2] = 1.0
        offsets = self._offsets
        moves = np.column_stack([cos[:-1] * offsets[:, 0] - sin[:-1] * offsets[:, 1],
                                 sin[:-1] * offsets[:, 0] + cos[:-1] * offsets[:, 1], offsets[:, 2]])
        positions = np.concatenate([np.zeros((1, 3)), np.cumsum(moves, axis=0)])
        return positions, frames

    def _step_moves(self):
        """Per step, what it does to the frame whatever the bend angles: (offset, turn) with
        offset a length along the heading or a vector in the step's frame, turn a rotation."""
        moves = []
        for step in self.steps:
            if step.op == "feed" or (step.op == "arc" and not math.isfinite(step.radius)):
                moves.append((step.length, None))
            elif step.op == "rotate":
                moves.append((None, _rx(math.radians(step.angle))))
            elif step.op == "arc":
                turn = math.radians(step.angle)
                moves.append((_arc_local(step.radius, turn, np.array([abs(turn)]))[0], _rz(turn)))
            else:
                moves.append(None)
        return moves

    def placed(self, positions, frames, base=None):
        """Chord ends of the whole wire in the program frame; with ``base`` (a Configuration
        whose frames agree up to some step), the chords before that step are copied."""
        first = 0
        if base is not None:
            same = np.all(base.frames == frames, axis=(1, 2)) & np.all(base.positions == positions, axis=1)
            first = self.chords_before[int(np.argmin(same)) if not same.all() else len(self.steps)]
        owner = self.chord_owner[first:]
        a = positions[owner] + np.einsum("nij,nj->ni", frames[owner], self.chord_a[first:])
        b = positions[owner] + np.einsum("nij,nj->ni", frames[owner], self.chord_b[first:])
        if first:
            a, b = np.concatenate([base.chord_a[:first], a]), np.concatenate([base.chord_b[:first], b])
        return a, b

    def polyline(self, positions, frames):
        """The wire's centre line as points (chord ends in order), program frame."""
        a, b = self.placed(positions, frames)
        return np.vstack([a, b[-1:]])


def to_machine(points, position, frame):
    """Program-frame points seen from the machine when the outlet is at ``position``, ``frame``."""
    return ((points - position) @ frame) * FLIP


def overshoot_pose(sim, made, angle_deg):
    """(made part, pin solid) at the pin's furthest position in a bend of angle_deg: ``made``
    (points, machine frame, before the bend) and the pin from its home on the pushing side,
    turned together round the outlet by sim.pin_turn(angle_deg)."""
    turn = _about_outlet(sim.pin_turn(angle_deg))
    pin = sim.model.pin.at_home(1.0 if angle_deg > 0 else -1.0, sim.radius)
    ends = turn.at(np.array([pin.start, pin.end]), np.ones(2))
    return turn.at(made, np.ones(len(made))), Cylinder(pin.name, ends[0], ends[1], pin.radius)


@dataclass
class Configuration:
    """The wire with one set of bend angles: step frames and chords (program frame)."""
    angles: np.ndarray
    positions: np.ndarray
    frames: np.ndarray
    chord_a: np.ndarray
    chord_b: np.ndarray


class Simulator:
    """Plays a bend program on a machine model and finds the first collision.

    Guarantee (module docstring): a motion reported clear has true clearance
    >= 0 everywhere; a contact is reported only where the clearance is below
    SWEEP_TOL_MM.
    """

    def __init__(self, program, model):
        if isinstance(model, str):
            model = machine_model(model)
        self.model = model
        self.layout = WireLayout(program, model.strike_increment_mm)
        self.diameter = program.diameter if program.diameter > 0 else model.wire_diameter
        self.radius = self.diameter / 2.0
        sharpest = math.radians(180.0 - min(model.max_bend_deg, 179.0)) / 2.0
        self.adjacency_window = self.diameter / max(math.sin(sharpest), 0.25)
        unfed = Cylinder("wire behind the outlet", np.array([-self.adjacency_window, 0.0, 0.0]),
                         np.array([-UNFED_WIRE_MM, 0.0, 0.0]), self.radius)
        self.solids = SolidSet(tuple(model.body) + (unfed,))
        self.with_pin = {side: SolidSet(self.solids.solids + (model.pin.at_home(side, self.radius),))
                         for side in (1.0, -1.0)}
        self.pin_alone = {side: SolidSet((model.pin.at_home(side, self.radius),)) for side in (1.0, -1.0)}
        has_rotation = any(st.op == "rotate" and abs(st.angle) > 1e-9 for st in program.steps)
        if model.dimensions == 2 and has_rotation:
            raise WireWBError("the program rotates the wire about its axis but machine '%s' is a "
                              "2D bender: pick a 3D machine" % model.name)
        self._arc_models = None if model.profile is None else ArcModels(model.profile)
        # the largest bend the wire keeps: the pin's largest turn, sprung back
        self.largest_bend = self.kept_angle(model.max_bend_deg)
        self.checks = 0   # unit checks run (for reports)
        self._new_wire_body, self._pairs, self._blocks, self._first_near = {}, {}, {}, {}
        self._block_ids = {}   # chords swept at step k when these near blocks are not known
        self._motions, self._pin_turns = {}, {}
        layout = self.layout
        self._bends_before = np.searchsorted(layout.bend_steps, np.arange(len(layout.steps) + 1))
        # block i: the chords between bend i - 1 and bend i
        self._block_start = [0] + [int(layout.chords_before[k]) for k in layout.bend_steps]
        lengths = self.layout.chord_b - self.layout.chord_a
        self._half_length = np.sqrt(np.einsum("ij,ij->i", lengths, lengths)) / 2.0

    def configuration(self, angles, base=None):
        """The wire at these bend angles; with ``base`` (a Configuration), the part before the
        first bend that differs is copied from it instead of placed again."""
        angles = np.asarray(angles, dtype=float)
        if base is None:
            positions, frames = self.layout.frames(angles)
            chord_a, chord_b = self.layout.placed(positions, frames)
        else:
            positions, frames = self.layout.frames(angles, (base.positions, base.frames, base.angles))
            chord_a, chord_b = self.layout.placed(positions, frames, base)
        return Configuration(angles, positions, frames, chord_a, chord_b)

    def pin_turn(self, angle_deg):
        """How far (deg, signed) the pin takes the made part round the outlet for a bend the
        wire keeps at angle_deg: the machine profile's springback model, the one place the
        simulator asks it (today the single-bend line of single_bend.compensate; a
        model that springs forward is taken as reaching angle_deg, never less)."""
        if self.model.profile is None or angle_deg == 0:
            return angle_deg
        if angle_deg not in self._pin_turns:
            self._pin_turns[angle_deg] = math.copysign(max(abs(compensate(angle_deg, self.model.profile)),
                                                           abs(angle_deg)), angle_deg)
        return self._pin_turns[angle_deg]

    def kept_angle(self, turn_deg):
        """The largest bend (deg, >= 0) whose pin_turn is at most turn_deg >= 0 (its inverse)."""
        if self.model.profile is None:
            return turn_deg
        return kept_bend(turn_deg, self.model.profile)

    def step_motion(self, k):
        """motion(step k), remembered (feeds, arcs and rotations move the same every time)."""
        if k not in self._motions:
            self._motions[k] = self.motion(self.layout.steps[k])
        return self._motions[k]

    @staticmethod
    def motion(step, angle=None):
        """The made part's motion in the machine frame during a step (bends at ``angle``)."""
        if step.op == "feed" or (step.op == "arc" and not math.isfinite(step.radius)):
            return Motion(shift=np.array([step.length, 0.0, 0.0]))
        if step.op == "bend":
            return Motion(np.array([0.0, 0.0, 1.0]), np.zeros(3),
                          -math.radians(step.angle if angle is None else angle))
        if step.op == "rotate":
            return Motion(np.array([1.0, 0.0, 0.0]), np.zeros(3), math.radians(step.angle))
        if step.op == "arc":
            centre = np.array([0.0, -math.copysign(step.radius, step.angle), 0.0])
            return Motion(np.array([0.0, 0.0, 1.0]), centre, -math.radians(step.angle))
        return None

    def made_part(self, config, step, first=0):
        """Chords first.. of the made part just before a step, in the machine frame."""
        before = self.layout.chords_before[step]
        position, frame = config.positions[step], config.frames[step]
        return (to_machine(config.chord_a[first:before], position, frame),
                to_machine(config.chord_b[first:before], position, frame))

    def _sweep(self, k, unit, starts, ends, motion, solids, pin_before_s=None, earliest=False, resolution=0.0,
               ids=None):
        """Sweep the layout's chords ``ids`` (default: 0.., the made part from the wire's start) at
        starts-ends through a motion of step k against solids (and a pin, which only the chords
        ending before pin_before_s can meet): (Collision, the row that meets it) or None."""
        ids = np.arange(len(starts)) if ids is None else ids
        found = self._contact(starts, ends, ids, motion, solids, pin_before_s, earliest, resolution)
        if found is None:
            return None
        fraction, row, s, what, kind = found
        return Collision(k, unit, kind, what, s, fraction), row

    def _contact(self, starts, ends, ids, motion, solids, pin_before_s, earliest, resolution, before=None,
                 groups=None, turns=None, near=None):
        """(fraction, row, s, solid name, kind) of the first contact of chords starts-ends (the
        layout's chords ``ids``) moving through ``motion`` against solids, or None.  With a pin
        (the last solid), only rows whose wire lies before pin_before_s (a number, or one per
        row) can meet it: the rest is the wire the pin pushes.  With ``groups`` and ``turns``
        (swept_contact's), {group: that tuple} for the groups that meet the solids; ``near``:
        the solids the chords can meet, when the caller has found them (_near_solids)."""
        layout = self.layout
        pin = solids.solids[-1] if pin_before_s is not None else None
        solids = self._near_solids(solids, starts, ends, ids, motion) if near is None else near
        if not solids.solids:
            return None if groups is None else {}
        pin_index = len(solids.solids) - 1 if pin is not None and solids.solids[-1] is pin else None
        if pin_index is not None:
            pin_limit = np.broadcast_to(np.asarray(pin_before_s, dtype=float), (len(starts),))
        # chords whose whole sweep stays CULL_MM beyond their capsule from every solid's bounds
        # can give no contact (nor an undecided element): swept_contact never sees them
        rows = np.flatnonzero(may_meet(starts, ends, layout.chord_margin[ids] + self.radius + CULL_MM,
                                       motion, solids, turns))
        if rows.size == 0:
            return None if groups is None else {}
        if rows.size < len(starts):
            starts, ends, ids = starts[rows], ends[rows], ids[rows]
            groups = None if groups is None else groups[rows]
            turns = None if turns is None else turns[rows]
            if pin_index is not None:
                pin_limit = pin_limit[rows]
        margins = layout.chord_margin[ids] + self.radius
        s0, s1 = layout.chord_s0[ids], layout.chord_s1[ids]

        def distances(points, chords, along):
            gaps = solids.distances(points)
            if pin_index is not None:
                s = s0[chords] + along * (s1[chords] - s0[chords])
                gaps[:, pin_index] = np.where(s < pin_limit[chords], gaps[:, pin_index], np.inf)
            return gaps

        def described(found):
            fraction, chord, along = found
            point = starts[chord] + along * (ends[chord] - starts[chord])
            now = motion if turns is None else Motion(motion.axis, motion.centre, turns[chord:chord + 1])
            gaps = distances(now.at(point[None], np.array([fraction])), np.array([chord]),
                             np.array([along]))[0]
            nearest = int(np.argmin(gaps))
            kind = "pin" if pin_index is not None and nearest == pin_index else "body"
            return (fraction, int(rows[chord]), float(s0[chord] + along * (s1[chord] - s0[chord])),
                    solids.names[nearest], kind)

        found = swept_contact(starts, ends, margins, motion, lambda *where: distances(*where).min(axis=1),
                              earliest, resolution, before, groups, turns)
        if groups is not None:
            return {group: described(hit) for group, hit in found.items()}
        return None if found is None else described(found)

    def _near_solids(self, solids, starts, ends, ids, motion, reach=None):
        """The solids the chords can meet in a motion: for one that keeps every point's z,
        those reaching the chords' slab (widened by their margins, at most ``reach``: the
        largest chord margin and the wire radius, when the caller knows it)."""
        if not motion.keeps_z:
            return solids
        if reach is None:
            reach = float(self.layout.chord_margin[ids].max()) + self.radius
        if self.layout.in_plane:     # the whole wire lies in the bend plane, z = 0
            return solids.within_z(-reach, reach)
        z = np.concatenate([starts[:, 2], ends[:, 2]])
        return solids.within_z(float(z.min()) - reach, float(z.max()) + reach)

    def strike_push(self, theta_deg):
        """How far (deg, signed) the pin takes the made part round the outlet in a strike whose
        wire keeps theta_deg: the profile's strike model's stroke from contact (arc_springback),
        never less than theta_deg."""
        if self.model.profile is None or theta_deg == 0:
            return theta_deg
        return math.copysign(max(self._arc_models.strike.stroke(abs(theta_deg)), abs(theta_deg)), theta_deg)

    def held_overshoot(self, step):
        """How much further (deg, >= 0) than the arc it keeps the made part is turned round the
        outlet while the pin is held for interpolated arc ``step``: the profile's pin angle for
        its radius (arc_springback.Interpolated) less the polar angle, about the outlet, at
        which the kept arc crosses the pin's circle (asin(d / 2R), d the pin distance)."""
        if self.model.profile is None or not math.isfinite(step.radius):
            return 0.0
        pin = self._arc_models.interpolated.pin_angle(step.radius)
        return max(0.0, pin - float(circle_contact(step.radius, self.model.pin.distance)))

    def arc_overshoot(self, config, k, unit=0, earliest=False):
        """The made part's sweeps past the arc it keeps in arc step k, against the body (the
        pin moves with the wire while it pushes, so only the body can be met): a Collision or
        None.  Nothing to sweep where the profile's arc model takes the wire no further.

        - Strike arcs: before strike j the made part sits as strike_returns says; the pin
          takes it round the outlet by strike_push(theta), not only the theta it keeps.
        - Interpolated arcs: the pin is set to its angle, turning the made part held_overshoot
          further round the outlet than the kept arc does; the arc is fed in that pose (the
          arc motion turned with it: about the turned centre); the pin's return swings the made
          part, new arc included, back by as much."""
        step = self.layout.steps[k]
        turning = 1.0 if step.angle > 0 else -1.0
        if step.method == "strike":
            strikes, theta = self._strikes(step)
            push = self.strike_push(theta)
            if abs(push) <= abs(theta):
                return None
            strike, ids, starts, ends = self._before_strikes(config, k)
            found = self._sweep(k, unit, starts, ends, _about_outlet(push), self.solids, earliest=earliest, ids=ids)
            if found is None:
                return None
            hit, row = found
            hit.what += " (strike %d of %d, %.1f deg past the %.1f it keeps)" % (
                int(strike[row]) + 1, strikes, abs(push) - abs(theta), abs(theta))
            return hit
        extra = self.held_overshoot(step)
        if extra <= 0.0:
            return None
        held = _about_outlet(turning * extra)
        starts, ends = self.made_part(config, k)
        arc = self.motion(step)
        turned_arc = Motion(arc.axis, held.at(arc.centre[None], np.ones(1))[0], arc.angle)
        end_starts, end_ends = self.made_part(config, k + 1)
        for rows, motion in (((starts, ends), held),
                             ((held.at(starts, np.ones(len(starts))), held.at(ends, np.ones(len(ends)))), turned_arc),
                             ((end_starts, end_ends), held)):
            found = self._sweep(k, unit, rows[0], rows[1], motion, self.solids, earliest=earliest)
            if found is not None:
                found[0].what += " (the pin held %.1f deg past the arc it keeps)" % extra
                return found[0]
        return None

    def _strikes(self, step):
        """(n, theta): the strikes of a strike-bent arc step and the turn each keeps (deg)."""
        strikes = max(1, strike_count(step.length, self.model.strike_increment_mm))
        return strikes, step.angle / strikes

    def _before_strikes(self, config, k, near=None):
        """(strike j, chord id, starts, ends) of every chord made before each strike of strike-
        bent arc step k, where it sits just before strike j pushes (strike_returns); ``near``
        (machine-frame chord ends at the step's end -> mask) keeps only some chords."""
        layout, step = self.layout, self.layout.steps[k]
        strikes, theta = self._strikes(step)
        half_chord = step.radius * math.tan(abs(math.radians(theta)) / 2.0)
        hi = layout.chords_before[k + 1]
        position, frame = config.positions[k + 1], config.frames[k + 1]
        end_a = to_machine(config.chord_a[:hi], position, frame)
        end_b = to_machine(config.chord_b[:hi], position, frame)
        made = layout.chord_s0[:hi] < (layout.step_start_s[k] + step.length * np.arange(strikes) / strikes)[:, None]
        if near is not None:
            made &= near(end_a, end_b)[None, :]
        strike, ids = np.nonzero(made)
        back = strike / strikes - 1.0
        arc_motion, slide = self.motion(step), np.array([half_chord, 0.0, 0.0])
        return (strike, ids, arc_motion.at(end_a[ids], back) + slide, arc_motion.at(end_b[ids], back) + slide)

    def strike_returns(self, config, k, unit=0, earliest=False):
        """The pin's returns between the strikes of strike-bent arc step k, swept: a Collision
        or None.

        The machine makes the arc as exporters.common.arc_pieces says: a feed of half the
        polygon's chord c = 2 R tan(theta / 2), then n = strike_count strikes, each a flexion
        bend of theta = angle / n followed by a feed of c.  Just before strike j pushes, the
        wire made before the arc sits where the smooth arc motion puts it at t = j / n, slid
        by c / 2 along +x (the polygon's tangent points are the arc's); the arc formed so far
        is the arc's own chords (the polygon lies within their margins).  The made part
        moves with the pin while it pushes (the arc motion covers that against the body); on
        the way back the pin sweeps, seen from the made part, theta round the outlet on its
        pushing side: the same relative sweep as bend_sweep's, here for every strike at once
        (the chords of all strikes stacked, one motion).  The wire the pin pushes, within
        arc length E = 2 R asin(d / 2R) (d: the pin's far edge from the outlet; pi R + d when
        the arc curls inside it) plus the adjacency window of the outlet, cannot meet it."""
        layout, step, pin = self.layout, self.layout.steps[k], self.model.pin
        strikes, theta = self._strikes(step)
        radius = step.radius
        half_chord = radius * math.tan(abs(math.radians(theta)) / 2.0)
        hi = layout.chords_before[k + 1]
        pin_far = pin.distance + pin.radius
        pushed = (2.0 * radius * math.asin(pin_far / (2.0 * radius)) if pin_far <= 2.0 * radius
                  else math.pi * radius + pin_far) + self.adjacency_window
        outlet_s = layout.step_start_s[k] + step.length * np.arange(strikes) / strikes
        pin_centre = math.hypot(pin.distance, pin.radius + self.radius)
        # the arc turns the made part about the vertical axis through its centre c, so a
        # chord's distance to that axis stays, and to the outlet's stays within |c| (and the
        # slide) of it: chords that never come near the pin's circle are dropped first
        centre = self.motion(step).centre
        swing = float(np.linalg.norm(centre)) + half_chord
        strike, ids, starts, ends = self._before_strikes(config, k, lambda end_a, end_b: _radial_overlap(
            end_a - centre, end_b - centre, pin_centre, swing + pin.radius + self.radius + layout.chord_margin[:hi]))
        # the return turns about z: only chords whose distance to that axis meets the pin's can
        near = _radial_overlap(starts, ends, pin_centre, pin.radius + self.radius + layout.chord_margin[ids])
        if not near.any():
            return None
        strike, ids, starts, ends = strike[near], ids[near], starts[near], ends[near]
        ret = Motion(np.array([0.0, 0.0, 1.0]), np.zeros(3), -math.radians(theta))
        found = self._contact(starts, ends, ids, ret, self.pin_alone[1.0 if theta > 0 else -1.0],
                              outlet_s[strike] - pushed, earliest, 0.0)
        if found is None:
            return None
        fraction, row, s, _, _ = found
        j = int(strike[row])
        return Collision(k, unit, "pin", "bending pin returning after strike %d of %d" % (j + 1, strikes),
                         s, (j + 1.0) / strikes)

    def bend_sweep(self, config, k, angle_deg, unit=0, earliest=True, resolution_deg=0.0):
        """First contact of bend step k at angle_deg (the made part round the outlet to the
        pin's overshoot, and the returning pin) as a Collision, or None; its fraction (of
        the overshoot, or of the pin's return when the pin is hit) is found to within
        resolution_deg of the turn (reported early)."""
        starts, ends = self.made_part(config, k)
        for turn, solids, pin_before_s in self._bend_phases(k, angle_deg):
            found = self._sweep(k, unit, starts, ends, _about_outlet(turn), solids, pin_before_s,
                                earliest, resolution_deg / max(abs(turn), 1e-9))
            if found is not None:
                return found[0]
        return None

    def _bend_phases(self, k, angle_deg):
        """A bend's sweeps, (turn, solids, pin_before_s) in order: one when the pin takes the
        wire no further than it keeps, else the body to the overshoot, then the pin's return."""
        side, turn = (1.0 if angle_deg > 0 else -1.0), self.pin_turn(angle_deg)
        if turn == angle_deg:
            return [(angle_deg, self.with_pin[side], self._pin_limit(k))]
        return [(turn, self.solids, None), (angle_deg, self.pin_alone[side], self._pin_limit(k))]

    def first_contact(self, config, k, angle_deg, resolution_deg):
        """The fraction of bend step k's turn to angle_deg at which the made part first meets
        the machine or the returning pin (bend_sweep's, to within resolution_deg), or None."""
        return self.first_contacts(config, [(k, angle_deg)], resolution_deg)[0]

    def first_contacts(self, config, turns, resolution_deg):
        """first_contact of each (k, angle_deg) of ``turns``, all of one configuration, swept
        together (swept_contact's groups: each its own earliest contact, the same fractions).

        The NEAR_BLOCKS blocks nearest the outlet, where the contact mostly is and the
        refinement costs, are swept once per angles after them (their pose does not depend
        on the others); the older wire is then swept only for a contact before theirs."""
        keys, splits = [], []
        for k, angle_deg in turns:
            bends = self._bends_before[k]
            nearest = max(0, bends - NEAR_BLOCKS)
            splits.append(self._block_start[nearest])
            keys.append((k, angle_deg, resolution_deg, config.angles[nearest:bends].tobytes()))
        known = {key: self._first_near[key] for key in keys if key in self._first_near}
        todo = {key: (k, angle_deg, split, None, None)
                for key, (k, angle_deg), split in zip(keys, turns, splits) if key not in known}
        known.update(zip(todo, self._turn_contacts(config, list(todo.values()), resolution_deg)))
        if len(self._first_near) > BLOCK_CACHE:
            self._first_near.clear()
        self._first_near.update((key, known[key]) for key in todo)
        near = [known[key] for key in keys]
        older = [i for i, split in enumerate(splits) if split]
        far = self._turn_contacts(config, [turns[i] + (0, splits[i], near[i]) for i in older], resolution_deg)
        for i, fraction in zip(older, far):
            if fraction is not None:
                near[i] = fraction
        return near

    def _turn_contacts(self, config, items, resolution_deg):
        """First contact fractions (or None) of (k, angle_deg, first, last, before) items:
        chords first..last (None: to the outlet) of the made part in bend step k's turn to
        angle_deg, each only before ``before`` when given.  Items of one pin side, turn size
        and solids near their wire are swept in one call."""
        found, batches = [None] * len(items), {}
        for index, (k, angle_deg, first, last, before) in enumerate(items):
            last = self.layout.chords_before[k] if last is None else last
            if last <= first:
                continue
            position, frame = config.positions[k], config.frames[k]
            ids = np.arange(first, last)
            starts = to_machine(config.chord_a[first:last], position, frame)
            ends = to_machine(config.chord_b[first:last], position, frame)
            motion, solids = _about_outlet(angle_deg), self.with_pin[1.0 if angle_deg > 0 else -1.0]
            near = self._near_solids(solids, starts, ends, ids, motion)
            batches.setdefault((id(solids), id(near), abs(angle_deg)), []).append(
                (index, (starts, ends, ids, motion, self._pin_limit(k)), solids, near, before))
        for (_, _, size_deg), members in batches.items():
            _, _, solids, near, _ = members[0]
            hits = self._grouped_contacts([m[1] for m in members], solids, near, True,
                                          resolution_deg / max(size_deg, 1e-9),
                                          [np.inf if m[4] is None else m[4] for m in members])
            for group, hit in hits.items():
                found[members[group][0]] = hit[0]
        return found

    def _grouped_contacts(self, wires, solids, near, earliest=False, resolution=0.0, before=None):
        """_contact of several wires in one call (swept_contact's groups), each (starts, ends,
        ids, motion, pin_before_s) and all of one motion kind, pin or none, against the same
        solids and near solids, each turning by its own angle: {wire index: (fraction, its own
        row, s, solid name, kind)} of the wires that meet them."""
        sizes = [len(ids) for _, _, ids, _, _ in wires]
        motion, pin_before_s = wires[0][3], wires[0][4]
        turns = None if motion.axis is None else np.repeat([wire[3].angle for wire in wires], sizes)
        pin_rows = None if pin_before_s is None else np.repeat([wire[4] for wire in wires], sizes)
        hits = self._contact(np.concatenate([wire[0] for wire in wires]), np.concatenate([wire[1] for wire in wires]),
                             np.concatenate([wire[2] for wire in wires]), motion, solids, pin_rows, earliest,
                             resolution, before, np.repeat(np.arange(len(wires)), sizes), turns, near)
        if not hits:
            return hits
        offsets = [0] + list(itertools.accumulate(sizes))
        return {group: (fraction, row - offsets[group], s, what, kind)
                for group, (fraction, row, s, what, kind) in hits.items()}

    def check_unit(self, unit, config, earliest=False):
        """First collision during the steps of a search unit, or None."""
        return self.check_units(unit, [config], earliest)[0]

    def check_units(self, unit, configs, earliest=False):
        """check_unit for one unit under several angle sets: one verdict each.  Without
        ``earliest``, the made part's sweeps of all the wires run together, one motion at a
        time (_made_part_sweeps): fewer, larger numpy passes, the same verdicts."""
        self.checks += len(configs)
        layout = self.layout
        found = [None] * len(configs)
        start, end = layout.units[unit]
        for k in range(start, end):
            step = layout.steps[k]
            made = layout.chords_before[k] > 0
            alive = [i for i, hit in enumerate(found) if hit is None]
            if step.op == "bend":
                if made:
                    angles = {i: float(configs[i].angles[unit - 1]) for i in alive}
                    self._sweep_made_parts(found, k, unit, configs, earliest, {
                        i: [(_about_outlet(turn), solids, pin_before_s, (turn, len(solids.solids)))
                            for turn, solids, pin_before_s in self._bend_phases(k, angle)]
                        for i, angle in angles.items() if abs(angle) > 1e-9})
            elif step.op in ("feed", "arc", "rotate"):
                if made:
                    self._sweep_made_parts(found, k, unit, configs, earliest,
                                           {i: [(self.step_motion(k), self.solids, None, None)] for i in alive})
                for i in [i for i in alive if found[i] is None]:
                    if step.op == "arc":
                        found[i] = self.arc_overshoot(configs[i], k, unit, earliest)
                    if step.op == "arc" and step.method == "strike" and math.isfinite(step.radius) and \
                            found[i] is None:
                        found[i] = self.strike_returns(configs[i], k, unit, earliest)
                    if step.op != "rotate" and found[i] is None:
                        found[i] = self._new_wire_check(k, unit, configs[i])
            if all(hit is not None for hit in found):
                break
        return found

    def _sweep_made_parts(self, found, k, unit, configs, earliest, phases):
        """Sweep the made part before step k of configs[i] through phases[i], a list of
        (motion, solids, pin_before_s, tag) taken in turn until one collides; found[i] gets
        that Collision.  Earliest: each wire alone (_sweep); else a phase of all at once."""
        for phase in range(max((len(p) for p in phases.values()), default=0)):
            rows = [i for i, p in phases.items() if phase < len(p) and found[i] is None]
            if earliest:
                for i in rows:
                    motion, solids, pin_before_s, _ = phases[i][phase]
                    starts, ends = self.made_part(configs[i], k)
                    hit = self._sweep(k, unit, starts, ends, motion, solids, pin_before_s, True)
                    found[i] = None if hit is None else hit[0]
                continue
            hits = self._made_part_sweeps(k, unit, [(configs[i],) + phases[i][phase] for i in rows])
            for i, hit in zip(rows, hits):
                found[i] = hit

    def _pin_limit(self, k):
        """The arc length before which the made part can meet the pin at bend step k: the wire
        from the last feed or arc on is the piece it pushes, and the adjacency window."""
        return self.layout.step_start_s[self.last_geometric_step(k)] - self.adjacency_window

    def _made_part_sweeps(self, k, unit, items):
        """The made part before step k of each (config, motion, solids, pin_before_s, tag)
        through its motion (yes/no: the first contact found, not the earliest), block by
        block: a Collision or None each.

        A block is the wire between two bends.  Seen from the outlet, block i sits where
        the bends after it put it, angles[i:], whatever the bends before it: so the
        verdicts of the NEAR_BLOCKS blocks nearest the outlet are remembered under those
        angles (and the step and ``tag``, naming the motion and solids), and a block known to
        collide answers at once.  The rest (older blocks, blocks not yet known) of every
        item is swept in one call, one verdict per item (swept_contact's groups): items of
        one motion kind and the same solids near their wire, each turning by its own angle."""
        layout = self.layout
        bends = self._bends_before[k]
        nearest = max(0, bends - NEAR_BLOCKS)
        bounds = [self._block_start[block] for block in range(bends + 1)] + [layout.chords_before[k]]
        found, batches = [None] * len(items), {}
        if len(self._blocks) > BLOCK_CACHE:
            self._blocks.clear()
        for index, (config, motion, solids, pin_before_s, tag) in enumerate(items):
            pending = []
            for block in range(bends, nearest - 1, -1):
                key = (k, tag, block, config.angles[block:bends].tobytes())
                known = self._blocks.get(key, False)
                if known is False:
                    pending.append((block, key))
                elif known is not None:
                    found[index] = Collision(k, unit, known.kind, known.what, known.s, known.fraction)
                    break
            if found[index] is not None:
                continue
            which = (k, tuple(block for block, _ in pending))
            if which not in self._block_ids:
                ids = np.concatenate([np.arange(0, bounds[nearest])] +
                                     [np.arange(bounds[block], bounds[block + 1]) for block in which[1]])
                self._block_ids[which] = ids, float(layout.chord_margin[ids].max()) + self.radius if ids.size else 0.0
            ids, reach = self._block_ids[which]
            if ids.size == 0:
                continue
            position, frame = config.positions[k], config.frames[k]
            starts = to_machine(config.chord_a[ids], position, frame)
            ends = to_machine(config.chord_b[ids], position, frame)
            near = self._near_solids(solids, starts, ends, ids, motion, reach)
            if not near.solids:
                self._blocks.update((key, None) for _, key in pending)
                continue
            batch = (id(solids), id(near), motion.axis is None, pin_before_s is None)
            batches.setdefault(batch, []).append((index, pending, (starts, ends, ids, motion, pin_before_s), near))
        for members in batches.values():
            hits = self._grouped_contacts([m[2] for m in members], items[members[0][0]][2], members[0][3])
            for group, (index, pending, wire, _) in enumerate(members):
                if group not in hits:
                    self._blocks.update((key, None) for _, key in pending)
                    continue
                fraction, row, s, what, kind = hits[group]
                found[index] = hit = Collision(k, unit, kind, what, s, fraction)
                block = int(np.searchsorted(bounds, wire[2][row], side="right")) - 1
                for pending_block, key in pending:
                    if pending_block == block:
                        self._blocks[key] = hit
        return found

    def last_geometric_step(self, k):
        """The feed or arc step that made the wire at the outlet before step k."""
        for j in range(k - 1, -1, -1):
            if self.layout.steps[j].op in ("feed", "arc"):
                return j
        return 0

    def _new_wire_check(self, k, unit, config):
        """The wire step k makes, at the end of the step: against the body and the made wire.

        Against the body the new wire sits where it left the outlet, whatever the bend
        angles, so that verdict is found once per step.  Against the made wire, pairs of
        chords whose midpoints are farther apart than their half lengths and the contact
        distance cannot touch (triangle inequality) and are not measured."""
        layout = self.layout
        lo, hi = layout.chords_before[k], layout.chords_before[k + 1]
        if k not in self._new_wire_body:
            position, frame = config.positions[k + 1], config.frames[k + 1]
            starts = to_machine(config.chord_a[lo:hi], position, frame)
            ends = to_machine(config.chord_b[lo:hi], position, frame)
            hit = self._sweep(k, unit, starts, ends, STILL, self.solids, ids=np.arange(lo, hi))
            if hit is not None:
                hit[0].fraction = 1.0
            self._new_wire_body[k] = None if hit is None else hit[0]
        found = self._new_wire_body[k]
        if found is not None:
            return Collision(k, unit, found.kind, found.what, found.s, found.fraction)
        ii, jj = self._far_pairs(k)
        if ii.size == 0:
            return None
        a, b = config.chord_a, config.chord_b
        middle = (a[ii] + b[ii] - a[jj] - b[jj]) / 2.0
        contact = self.diameter + layout.chord_margin[ii] + layout.chord_margin[jj]
        near = np.sqrt(np.einsum("ij,ij->i", middle, middle)) <= contact + self._half_length[ii] + \
            self._half_length[jj]
        ii, jj, contact = ii[near], jj[near], contact[near]
        if ii.size == 0:
            return None
        gap = segment_segment_distance(a[ii], b[ii], a[jj], b[jj]) - contact
        if gap.min() > 0.0:
            return None
        which = int(np.argmin(gap))
        other = float((layout.chord_s0[jj[which]] + layout.chord_s1[jj[which]]) / 2.0)
        return Collision(k, unit, "self", "the wire at %.1f mm from its start" % other,
                         float((layout.chord_s0[ii[which]] + layout.chord_s1[ii[which]]) / 2.0),
                         1.0)

    def _far_pairs(self, k):
        """(new, old) chord pairs of step k farther apart along the wire than the adjacency
        window (the pairs that must not touch), found once per step."""
        if k not in self._pairs:
            layout = self.layout
            lo, hi = layout.chords_before[k], layout.chords_before[k + 1]
            ii, jj = np.meshgrid(np.arange(lo, hi), np.arange(0, hi), indexing="ij")
            ii, jj = ii.ravel(), jj.ravel()
            gap_s = np.maximum(layout.chord_s0[ii] - layout.chord_s1[jj],
                               layout.chord_s0[jj] - layout.chord_s1[ii])
            far = gap_s >= self.adjacency_window
            self._pairs[k] = (ii[far], jj[far])
        return self._pairs[k]

    def angles(self):
        return self.layout.target_angles.copy()

    def run(self, angles=None):
        """First collision playing the whole program with the bend angles given
        (default: the program's own), or None."""
        config = self.configuration(self.angles() if angles is None else angles)
        for unit in range(len(self.layout.units)):
            found = self.check_unit(unit, config)
            if found is not None:
                return found
        return None
