"""Segment-bendable wire generation (Tune-It section 4): each DP exact over its candidates.

Input: the vertices p_0 .. p_n of a wire (a closed wire is opened at one
vertex, so p_n = p_0).  Output: a chain of line and arc bending segments
meeting every manufacturing constraint of section 3.1, each within epsilon
of the input it traverses.

How the chain stays G1 where it must.  Break points are input vertices, so
consecutive segments share end points exactly.  A line is the chord between
its end vertices; an arc is built *from the line before it*: it starts at
that line's end, tangent to it, and ends at a vertex (primitives.g1_arcs).
So "every arc preceded by a G1 line" holds by construction, and the other
constraints are filters and transition tests in the recursion:

- candidates (section 4, "Candidate fabricable segments"): chords between
  break points (every vertex, or on dense or oversampled input the vertices dp_chain picks
  from thinned polylines) grown forward from every break and backward from every break
  until E, measured on every vertex between (of the DP's polyline: on dense or
  oversampled input a thinned one, dp_chain), exceeds epsilon; from the end
  of usable lines (at least L_min), G1 arcs grown forward the same way (an
  arc's start tangent is its line's, so arcs grow from lines, not
  backward), from at most MAX_TANGENTS line directions per break, picked by
  chain energy while the DP runs (start_tangents), and inside a straight
  run of the input at least LONG_RUN L_min long (a long input edge split
  into points) from the lines along it only (_arc_leads).  Growth is vectorised
  and exact (every end up to the first with E > eps, as one at a time):
  chords from all breaks in step; arcs from every line into ARC_BREAKS
  breaks at once (but lines known unreached), before the DP knows which of
  them start_tangents will pick: an arc becomes a state of the DP only once
  its line is picked, so the DP is the same as growing the picked ones only
  (79 to 99 % of the lines whose arcs grow are picked on the Table 1 rows;
  lines into one break along one direction, such as the chords from the
  points splitting one long input edge, of which start_tangents picks one
  at most, grow their arcs once: 22 % fewer distances on Ma);
  a break with more lines than CROWDED (along straight
  stretches) waits until its lines' values are final and grows the picked
  ones only; one numpy evaluation per window of ends (grow_arcs: its
  sampled check at most CAP values, the rest in blocks of BLOCK).  Arcs are
  measured in each start's tangent frame, the vertices' offsets in it
  computed once and kept from window to window (_FrameOffsets, _arc_window),
  and a window's arcs are first checked by the circle distances of a sample
  of ends and vertices: only the (start, end) pairs up to a start's first
  sure failure are measured in full, in blocks of pairs of about the same
  reach, which changes no result (the growth stops there anyway); their
  monotony comes from the cross products of consecutive vertices about the
  centre, not from the vertices' angles, and their E from a bound on how far
  an input edge passes inside the circle (_swept_errors), measured edge by
  edge only for the few arcs where the bound leaves a decision open
  (_measured_errors: the decisions of primitives.arc_errors' E, which counts
  the input along its edges, not only at its points).  Where numba is
  installed, compiled_candidates grows each start's chords and arcs instead,
  end after end up to its first failure: the same candidates;
- dynamic programming over break points instead of the graph cut of eq. (1):
  the labels of eq. (1) are intervals of one chain, so the minimum over the
  candidates is found exactly by a recursion over the last segment.  States are "chain ends with
  line (a, b)" and "chain ends with the arc grown from line l"; a line may
  follow a line or an arc only if the bend between them is within alpha_max
  as the wire keeps it after springback, and after an arc only turning the
  same way, within what the pin can still turn from its contact with the
  curved wire (_bendable; fabrication.fabricable: a turn back needs the pin
  distance of straight wire first, so it must wait for the next joint);
  an arc follows exactly its own line (bend 0).  Strike-bending arcs (radius
  below R_min) are allowed down to L_in / alpha_max.  One step of the
  recursion takes as many consecutive breaks as the shortest line spans
  (_step_breaks: 3 on the Table 1 rows): every state ending at them starts
  before the first, so this is the same recursion in fewer numpy calls.
- energy of the kind of eq. (1), summed per segment: lambda_1 * (data term:
  the sum over the traversed input edges of their distance to the segment,
  an edge's distance being the mean of its end vertices') + 1 per change of
  segment + lambda_2 per segment (label term); lambda_1 = 30, lambda_2 = 50
  as in 6.1.  Each edge counts in proportion to its length over a reference
  length ``spacing`` (fitting.fit_wire uses the machine's L_min, 7 mm for
  Tune-It's machine, about the sampling of the paper's wires), so the energy
  does not depend on how densely the input is sampled or how its edges are
  split: it is lambda_1 times the integral of the distance along the wire
  per L_min, where eq. (2) sums per input edge.

The paper's two-step method is kept as a baseline (``baseline_chain``):
candidates grown forward and backward from each input edge (a chord and a
free three-point arc, the longer kept), the labeling of eq. (1) without the
constraints (solved exactly here too, by a recursion over runs of labels),
then its refitting: short lines merged into a neighbour, each arc replaced
by the better of a single line and a (line, G1 arc) pair.  Its result is
realised with the same primitives and scored with the same energy, so the
two can be compared; it may break constraints, which are reported.
"""
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..progress import progress_part
from ..fabrication.bend_program import strike_count
from ..geometry.polyline import arc_lengths, fan_distances, segment_distances
from ..geometry.vectors import cross
from . import compiled_candidates
from .bending_setting import SIN_TANGENT, Segment, after_arc_problems
from .primitives import TINY, arc_errors, edge_errors, g1_arcs, line_errors, three_point_arcs

LAMBDA_DATA = 30.0     # lambda_1 of eq. (2)
LAMBDA_LABEL = 50.0    # lambda_2 of the label term
FIRST_WINDOW = 16      # ends evaluated per numpy call; doubled while every end still fits
CHORD_WINDOW = 4       # chords' first window of ends, then at least half the ends so far (forward_chords)
THIN_WINDOW = 256      # ends one chord of a thinning reaches at most (thinned)
LINE_SHARE = 0.3       # about the part of a DP's time its line candidates take (progress)
CAP = 1 << 16          # values per numpy evaluation (512 kB of float64): chord windows, arcs' sampled checks
BLOCK = 1 << 14        # values per temporary array of a window's arcs (fastest of 4096 to 65536 on the
                       # Table 1 rows: the arrays stay in cache)
SAMPLE = 4             # arcs' first check of a window: every 4th end at every 4th vertex (_arc_window)
MAX_TANGENTS = 12      # start tangents of the arcs at one break (dp_chain; 8 cost Dolphin +2.1 %)
ARC_BREAKS = 256       # arcs grow from the lines into this many breaks per grow_arcs call (_dp_over)
CROWDED = 24           # a break with more lines than this (and MAX_TANGENTS) grows the picked ones only
GRAM_BREAKS = 256      # breaks per batched Gram matrix of _apart (each at most CROWDED^2 values: < 1.2 MB)
MERGE_DEG = 0.1        # lines closer in direction than this share their arcs' tangent
SAME_DIRECTION = 1e-11   # lines into a break whose unit directions round alike at this share their arcs
THIN_MM = 0.01         # dropped vertices stay this close to the thinned polyline (dp_chain)
AROUND = 1.5           # joints move up to this many spacings of the coarser level per DP
THIN_LEVELS = (1 / 64, 1 / 16, 0.25, 1)  # longest edges of the thinned polylines, in break spacings (dp_chain)
FIRST_MM, FIRST_SPACING = 0.04, 2   # the first DP's breaks: a coarser thinning of the polyline
OVERSAMPLED = 0.6      # input whose thinning keeps at most this share of its vertices is thinned (dp_chain)
DENSE = 0.8            # input whose breaks are at most this share of its vertices is dense (dp_chain)
SCALED_LEVELS, SCALED_FIRST = THIN_LEVELS + (3,), 6   # THIN_LEVELS, FIRST_SPACING for it: its arcs reach farther
STUCK_REACH = 4          # break spacings around a vertex no chain gets past: all vertices breaks
STUCK_RETRIES = 2        # DPs stuck at one more place before the denser breaks are taken everywhere
REFINE = 2               # _refined_dp: every vertex this many coarse breaks either side of a joint is a break
REPEATS = 2              # more DPs on every input vertex around the joints, while they move
FROM_STUCK = True        # dp_chain after a coarser DP got stuck: start from its breaks (bench: False)
ALONG_RUNS = True        # inside straight runs of the input arcs start along them only (_arc_leads; bench: False)
LONG_RUN = 2.0           # runs at least this many L_min long: no chord cutting the corner before them starts arcs


@dataclass
class Selection:
    chain: list
    energy: float
    timings: dict = field(default_factory=dict)   # seconds per stage


def edge_weights(points, spacing=None):
    """Weight of each input edge in the data term: its length over ``spacing``
    (default: the mean edge length)."""
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return lengths / (spacing or lengths.mean())


def vertex_weights(points, spacing=None):
    """Weight of each vertex's distance: half of each edge it ends (the data
    term of an edge is the mean of its two end vertices' distances)."""
    edges = edge_weights(points, spacing)
    return (np.r_[0.0, edges] + np.r_[edges, 0.0]) / 2.0


def chain_energy(chain, points, spacing=None):
    """Energy of any chain of vertex-to-vertex segments (changes = segments - 1)."""
    weights = vertex_weights(points, spacing)
    data = sum(float(_interior_distances(seg, points) @ weights[seg.first + 1:seg.last])
               for seg in chain)
    return LAMBDA_DATA * data + (LAMBDA_LABEL + 1.0) * len(chain) - 1.0


def _interior_distances(seg, points):
    if seg.last - seg.first < 2:
        return np.zeros(0)
    if seg.kind == "line":
        return line_errors(points, seg.first, np.array([seg.last]))[1][0]
    arcs, _ = g1_arcs(seg.start, seg.tangent_in, seg.end[None])
    return arc_errors(points, seg.first, np.array([seg.last]), arcs)[1][0][:seg.last - seg.first - 1]


# ---------------------------------------------------------------- break points

def break_points(points, spacing):
    """Indices of the vertices a chain may break at: the ends and otherwise
    the vertices the input passes at most ``spacing`` apart (a vertex is
    skipped while the next one is still within ``spacing`` of the last
    kept: ``thinned`` with no tolerance); every vertex when spacing is 0.  Input sampled at or above
    spacing / 2 keeps every vertex; a denser one keeps about one vertex per
    spacing, so the choice of breaks costs the same at any density while the
    errors are still measured on every input point (dp_chain then refines
    the breaks around each joint)."""
    return thinned(points, math.inf, spacing)[0]


# ---------------------------------------------------------------- candidates

@dataclass
class LineCandidates:
    first: np.ndarray        # break indices
    last: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    error: np.ndarray
    cost: np.ndarray


def line_candidates(points, weights, breaks, eps, min_length, progress=None):
    """The chords between break points grown forward from every break and
    backward from every break while E <= eps (section 4's traversal both
    ways), kept when at least L_min long; E and the data term are measured on
    every input vertex between.  A chord's error and data term do not depend
    on its direction, so the backward growth is the forward one on the
    reversed wire."""
    n, m = len(points) - 1, len(breaks) - 1
    forward = forward_chords(points, weights, breaks, eps, min_length,
                              progress_part(progress, 0.0, 0.5))
    backward = forward_chords(points[::-1], weights[::-1], (n - breaks)[::-1], eps, min_length,
                               progress_part(progress, 0.5, 1.0))
    first = np.concatenate([forward[0], m - backward[1]])
    last = np.concatenate([forward[1], m - backward[0]])
    _, keep = np.unique(first * (m + 1) + last, return_index=True)   # sorted by first, then last
    first, last = first[keep], last[keep]
    length, error, sums = (np.concatenate([f, b])[keep] for f, b in zip(forward[2:], backward[2:]))
    direction = (points[breaks[last]] - points[breaks[first]]) / length[:, None]
    return LineCandidates(first, last, direction, length, error, LAMBDA_DATA * sums + LAMBDA_LABEL + 1.0)


def forward_chords(points, weights, breaks, eps, min_length, progress=None, limit=None):
    """(first, last break, lengths, errors, weighted interior sums) of the
    chords grown forward from every break (the first ``limit`` breaks): each
    start's ends up to its first with E > eps, all starts in step, one numpy evaluation per window
    of ends for as many starts as CAP values allow (polyline.fan_distances
    per start, batched).  The windows grow slowly (CHORD_WINDOW ends, then
    half the ends so far): a window costs its ends times the vertices they
    span, and most chords of the Table 1 rows reach 5 to 15 breaks, where
    windows of 16 doubling computed 5 to 11 times the distances needed.  With numba, by
    compiled_candidates.grow_chords (in order of start, then end)."""
    starts = min(limit or len(breaks), len(breaks)) - 1
    if compiled_candidates.available():
        return compiled_candidates.grow_chords(points, weights, breaks, eps, min_length, max(starts, 0))
    rows, active, offset, window = [], np.arange(starts), 1, CHORD_WINDOW
    while len(active):
        report(progress, offset / len(breaks))
        still = []
        widths = breaks[np.minimum(active + offset + window - 1, len(breaks) - 1)] - breaks[active]
        per_start = max(1, CAP // max(1, window * int(widths.max())))
        for part in range(0, len(active), per_start):
            starts = active[part:part + per_start]
            first, last, length, error, sums, going = _chord_window(points, weights, breaks, starts,
                                                                   offset, window, eps)
            usable = length >= min_length
            rows.append((first[usable], last[usable], length[usable], error[usable], sums[usable]))
            still.append(starts[going])
        active, offset = np.concatenate(still), offset + window
        window = max(CHORD_WINDOW, offset // 2)
    return tuple(np.concatenate(c) for c in zip(*rows))


def _chord_window(points, weights, breaks, starts, offset, window, eps):
    """The chords from breaks[j] (j in starts) to breaks[j + k], k in offset ..
    offset + window - 1, those up to each start's first with E > eps:
    (first, last break, lengths, errors, weighted sums) of them, and which
    starts got through the whole window (all within eps, more breaks ahead)."""
    last = starts[:, None] + np.arange(offset, offset + window)[None, :]        # (A, K) end breaks
    exists = last < len(breaks)
    last = np.minimum(last, len(breaks) - 1)
    apex, ends = breaks[starts], breaks[last]
    inner = np.arange(int((ends - apex[:, None]).max()))                       # interior vertex offsets
    index = np.minimum(apex[:, None] + 1 + inner[None, :], len(points) - 1)    # (A, W)
    dist = fan_distances(points[apex], points[index], points[ends])            # (A, K, W)
    dist *= inner[None, None, :] < (ends - apex[:, None] - 1)[:, :, None]   # 0 past each chord's end
    error = dist.max(axis=2, initial=0.0)
    sums = np.matmul(dist, weights[index][:, :, None])[:, :, 0]
    failed = (error > eps) & exists
    stop = np.where(failed.any(axis=1), failed.argmax(axis=1), window)
    keep = exists & (np.arange(window)[None, :] < stop[:, None])
    rows, cols = np.nonzero(keep)
    length = np.linalg.norm(points[ends[rows, cols]] - points[apex[rows]], axis=1)
    return (starts[rows], last[rows, cols], length, error[rows, cols], sums[rows, cols],
            (stop == window) & exists[:, -1])


class FitCancelled(WireWBError):
    """The progress callback asked to stop."""


class Unreachable(WireWBError):
    """No fabricable chain gets past ``vertex`` (an index of the points the DP ran on)."""

    def __init__(self, message, vertex):
        super().__init__(message)
        self.vertex = vertex


def report(progress, fraction):
    """Tell a progress callback how far a long step is; it returns False to cancel."""
    if progress is not None and progress(fraction) is False:
        raise FitCancelled("fitting cancelled")


def grow_arcs(points, weights, breaks, starts, tangents, eps, machine):
    """The G1 arcs from break ``starts[r]`` along ``tangents[r]`` (R, 3) to the
    breaks after it, each grown until its first end with E > eps; an end on
    the tangent line has no arc and does not stop the growth.  All rows (any
    starts, several tangents each) grow in step, one numpy evaluation per
    window of ends (its sampled check, _arc_window, of at most CAP values;
    the vertices' offsets in each start's frame are computed once, kept from
    window to window: _FrameOffsets).  A strike-bent arc (radius below
    R_min) must stay within eps as the polygon the machine makes
    (machine.strike_gap).  Returns flat arrays (rows, end breaks, exit
    tangents, weighted interior distance sums) of the usable arcs, by row
    and then end (their E is measured when a chain takes them: _arc_segments).  With numba, by
    compiled_candidates (_grown_compiled)."""
    frames = _tangent_frames(tangents)
    if compiled_candidates.available():
        return _grown_compiled(points, weights, breaks, starts, frames, eps, machine)
    offsets = _FrameOffsets(points, breaks[starts], frames)
    along = arc_lengths(points)
    found = []
    active, done, window = np.arange(len(tangents)), 0, FIRST_WINDOW
    while len(active):
        apex = breaks[starts[active]]
        size = max(1, min(window, len(breaks) - 1 - done - int(starts[active].min())))   # ends that exist
        while True:
            last = starts[active, None] + 1 + done + np.arange(size)[None, :]   # (A, K) end breaks
            exists = last < len(breaks)
            last = np.minimum(last, len(breaks) - 1)
            width = int((breaks[last[:, -1]] - apex).max())
            # the sampled check (every SAMPLE-th end and vertex) within CAP; below SAMPLE ends, no
            # check and the pairs in blocks of BLOCK
            if size == 1 or width * size * len(active) <= CAP * SAMPLE * SAMPLE:
                break
            size //= 2
        errors, made, sums, circles = _arc_window(points, weights, along, apex, offsets.upto(active, width),
                                                  breaks[last] - apex[:, None], eps, machine)
        failed = (errors > eps) & exists
        keep = np.where(failed.any(axis=1), failed.argmax(axis=1), size)
        usable = (made <= eps) & exists & (np.arange(size)[None, :] < keep[:, None])
        rows, cols = np.nonzero(usable)
        exits = _exit_tangents(frames[active[rows]], *(c[rows, cols] for c in circles[2:]))
        found.append((active[rows], last[rows, cols], exits, sums[rows, cols]))
        active = active[(keep == size) & exists[:, -1]]
        done, window = done + size, size * 2   # double what fitted, not the asked window
    if not found:
        return np.zeros(0, int), np.zeros(0, int), np.zeros((0, 3)), np.zeros(0)
    rows, ends, exits, sums = (np.concatenate(c) for c in zip(*found))
    order = _by_key(rows, len(tangents))   # stable: each row's ends come window by window, in order
    return rows[order], ends[order], exits[order], sums[order]


def _grown_compiled(points, weights, breaks, starts, frames, eps, machine):
    """grow_arcs by compiled_candidates.grow_arcs: of its arcs within eps, those the machine
    makes within eps (as _arc_window: strike-bent ones with their polygon's gap, none below the
    strike radius)."""
    rows, ends, errors, radius, sweep, exits, sums = compiled_candidates.grow_arcs(points, weights, breaks, starts,
                                                                                   frames, eps)
    usable = (errors + _strike_gaps(radius, sweep, machine) <= eps) & (radius >= machine.min_strike_radius_mm)
    return rows[usable], ends[usable], exits[usable], sums[usable]


def _strike_gaps(radius, sweep, machine):
    """What strike bending adds to the E of arcs (radius, sweep): the gap of the polygon the
    machine makes (machine.strike_gap) below R_min, 0 from there on (interpolated)."""
    gaps = np.zeros(radius.shape)
    struck = radius < machine.min_radius_mm
    gaps[struck] = machine.strike_gap(radius[struck], sweep[struck])
    return gaps


class _FrameOffsets:
    """The offsets of the vertices after each start ``apex[r]`` in its frame ``frames[r]`` (t, e1,
    e2) (_tangent_frames), offsets 1 .. W as (3, A, W) (along t, across it on e1, on e2) for the
    A rows still growing: each window of grow_arcs needs them up to its farthest end, and those
    of the windows before it are kept, not computed again (recomputing them from the start was
    a third of the growth on the Table 1 rows).  New offsets are computed two vertices at
    least: numpy's matmul rounds a single column differently, and these are the values of one
    product over the whole width to the last bit."""

    def __init__(self, points, apex, frames):
        self.points, self.apex, self.frames = points, apex, frames
        self.rows, self.values = np.arange(len(apex)), np.zeros((3, len(apex), 0))

    def upto(self, rows, width):
        """(3, len(rows), width), a view not to be written: the offsets 1 .. width of the starts
        ``rows``, sorted, the last call's or a subset of them (rows only shrink as grow_arcs'
        rows stop)."""
        if len(rows) < len(self.rows):
            self.values, self.rows = self.values[:, np.searchsorted(self.rows, rows)], rows
        known = self.values.shape[2]
        if width > known:
            apex = self.apex[rows]
            columns = np.arange(known, max(width, known + 2))   # past the end: the last vertex again
            index = np.minimum(apex[:, None] + 1 + columns[None, :], len(self.points) - 1)
            more = np.matmul(self.frames[rows], (self.points[index] - self.points[apex][:, None, :]).transpose(0, 2, 1))
            self.values = np.concatenate([self.values, more.transpose(1, 0, 2)], axis=2)
        return self.values[:, :, :width]


def _tangent_frames(tangents):
    """(R, 3, 3): each unit tangent t and two unit vectors e1, e2 with (t, e1, e2) orthonormal
    (e1 = t x the axis least along t, normalised; e2 = t x e1)."""
    side = cross(tangents, np.eye(3)[np.argmin(np.abs(tangents), axis=1)])
    side /= np.linalg.norm(side, axis=1)[:, None]
    return np.stack([tangents, side, cross(tangents, side)], axis=1)


def _arc_window(points, weights, along, apex, frame, reach, eps, machine):
    """(errors, errors as made, weighted sums, circles of _end_circles) of the G1 arcs from
    vertex apex[a] to vertex apex[a] + reach[a, k] (A, K), tangent at the start to t of its
    frame (t, e1, e2), the same decisions (errors above eps: the growth stops; errors as made
    at most eps: usable) as primitives.g1_arcs and arc_errors give (errors on the same side of
    eps as E, and errors + strike gap as E + strike gap; E itself only where that is open:
    _swept_errors, _measured_errors), computed in each
    start's frame: ``frame`` (3, A, W) holds the offsets 1 .. W of the vertices after each
    start projected on it (_FrameOffsets), and every arc from that start is the
    circle through the end whose normal is the end's offset across t, so a
    vertex's distance and angle need only products of these projections (no
    (A, K, W, 3) temporaries).  Errors -1 where there is no arc (the end on
    the tangent line), errors as made infinite where it cannot be bent (below
    the strike-bending radius).

    An arc with an interior vertex farther than eps from its circle fails
    whatever its angles (E is at least that distance), and the growth stops
    at a start's first failure: so the circle distances of every SAMPLE-th
    end at every SAMPLE-th vertex are computed first, and the rest only for
    the ends before the first of these sure failures (errors infinite from
    there on).  The result is that of every end computed in full."""
    width = frame.shape[2]
    index = np.minimum(apex[:, None] + 1 + np.arange(width)[None, :], len(points) - 1)   # offsets 1 .. width
    column = np.arange(1, width + 1)
    circles = _end_circles(frame, reach)
    valid, sweep = circles[0], circles[4]
    bound = np.full(len(reach), reach.shape[1])   # per start: its first sure failure
    every = np.arange(SAMPLE - 1, reach.shape[1], SAMPLE)
    if len(every):
        coarse = _circle_distances(frame[:, :, SAMPLE - 1::SAMPLE], [c[:, every] for c in circles])
        inside = column[SAMPLE - 1::SAMPLE] < reach[:, every, None]
        far = valid[:, every] & ((coarse > eps) & inside).any(axis=2)
        bound = np.where(far.any(axis=1), every[far.argmax(axis=1)], bound)
    count = min(reach.shape[1], int(bound.max()) + 1)
    cut = (slice(None), slice(0, count))
    radius = circles[1][cut]
    strike = _strike_gaps(radius, sweep[cut], machine)   # a strike-bent arc must stay within eps as its polygon
    # in full only the (start, end) pairs up to each start's first sure failure, as rows of P
    row, col = np.nonzero(np.arange(count)[None, :] <= bound[:, None])
    by_reach = np.argsort(reach[row, col], kind="stable")   # blocks of pairs of about the same reach
    row, col = row[by_reach], col[by_reach]
    pair_reach = reach[row, col]
    width = int(pair_reach.max())   # the vertices these ends span
    index = index[:, :width]
    edges = np.diff(along)
    longest = edges[np.minimum(index - 1, len(edges) - 1)].max(axis=1)   # per start, over these vertices
    span = along[index[row, pair_reach - 1]] - along[apex[row]]
    near, pair_errors, pair_sums = np.empty(len(row)), np.empty(len(row)), np.empty(len(row))
    pair_strike = strike[row, col]
    open_pairs = []
    for block in _blocks(pair_reach):
        rows, ends = row[block], pair_reach[block, None]
        span_width = int(ends.max())
        columns = np.arange(1, span_width + 1)
        pair_circles = [c[rows, col[block]][:, None] for c in circles]
        dist, coordinates = _circle_distances(frame[:, rows, :span_width], pair_circles, coordinates=True)
        dist, coordinates = dist[:, 0], [c[:, 0] for c in coordinates]   # (B, W)
        dist *= columns < ends
        near[block] = dist.max(axis=1)
        # E of an arc with a vertex beyond eps is more than eps whatever its angles: that distance
        # (the few such pairs of a block are measured with the rest: cheaper than copying the others)
        bounds, undecided = _swept_errors(coordinates, pair_circles[1][:, 0], ends, columns, near[block],
                                          longest[rows], span[block], eps, pair_strike[block])
        pair_errors[block] = np.where(near[block] <= eps, bounds, near[block])
        open_pairs.append(block.start + undecided)
        pair_sums[block] = np.einsum("pw,pw->p", dist, weights[index[rows, :span_width]])
    # measured edge by edge (0.6 to 1.9 % on Table 1's rows), their distances computed again: cheaper
    # than keeping every block's coordinates; an edge whose ends are both nearer the circle than
    # eps - strike less the bound's gap over near stays below eps - strike
    pairs = np.concatenate(open_pairs)
    for block in _blocks(pair_reach[pairs]):
        part = pairs[block]
        hot_from = eps - pair_strike[part] - (pair_errors[part] - near[part])
        pair_errors[part] = _measured_errors(frame, [c[row[part], col[part]][:, None] for c in circles], row[part],
                                             pair_reach[part], near[part], hot_from)
    far = np.full((len(reach), count), count)   # each pair once: no np.minimum.at (slow)
    far[row, col] = np.where(valid[row, col] & (near > eps), col, count)
    bound = np.minimum(bound, far.min(axis=1))
    errors = np.full(reach.shape, np.inf)
    errors[row, col] = pair_errors
    errors = np.where(np.arange(reach.shape[1])[None, :] < bound[:, None], errors, np.inf)
    errors = np.where(valid, errors, -1.0)
    made = np.full(reach.shape, np.inf)
    made[cut] = np.where(valid[cut] & (radius >= machine.min_strike_radius_mm), errors[cut] + strike, np.inf)
    sums = np.zeros(reach.shape)
    sums[row, col] = pair_sums
    return errors, made, sums, circles


def _blocks(reach):
    """Slices of pairs sorted by ``reach`` (vertices spanned) of at most BLOCK values each (one
    pair at least): the block's last pair's reach at most the guess it is cut by."""
    low = 0
    while low < len(reach):
        guess = reach[min(low + BLOCK // reach[low], len(reach)) - 1]
        block = slice(low, low + max(1, BLOCK // guess))
        low = block.stop
        yield block


def _exit_tangents(frames, cos_n, sin_n, sweep):
    """Unit tangents (P, 3) at the ends of G1 arcs from start frames (t, e1, e2) (P, 3, 3), their
    inward normals at the start cos_n e1 + sin_n e2, turned by their sweeps."""
    normal = cos_n[:, None] * frames[:, 1] + sin_n[:, None] * frames[:, 2]
    return np.cos(sweep)[:, None] * frames[:, 0] + np.sin(sweep)[:, None] * normal


def _end_circles(frame, reach):
    """(valid, radius, cos, sin of the inward normal in (e1, e2), sweep) (A, K)
    of the G1 arcs to the vertices at offsets ``reach`` of the start, from
    the start's frame coordinates ``frame`` (3, A, W) of offsets 1 .. W."""
    along, across1, across2 = (np.take_along_axis(c, reach - 1, axis=1) for c in frame)
    offset2 = across1 * across1 + across2 * across2
    offset = np.sqrt(offset2)   # mm-sized: no overflow for np.hypot to guard against
    chord2 = along * along + offset2
    valid = offset > 1e-9 * np.maximum(np.sqrt(chord2), TINY)
    offset = np.where(valid, offset, 1.0)
    radius = chord2 / (2.0 * offset)
    sweep = np.arctan2(along, radius - offset)
    sweep[sweep < 0.0] += 2 * np.pi
    return valid & (sweep > 1e-9), radius, across1 / offset, across2 / offset, sweep


def _circle_distances(frame, circles, coordinates=False):
    """Distances (A, K, W) of the vertices of ``frame`` to the circles of
    _end_circles; with ``coordinates``, also each vertex's coordinates
    about each centre (along the start radius, along t, along the axis; the
    start is at (radius, 0, 0)).  Square roots of sums of squares, not
    np.hypot, which costs 13 times as much here."""
    along, across1, across2 = frame
    _, radius, cos_n, sin_n, _ = (c[:, :, None] for c in circles)
    inward = cos_n * across1[:, None, :] + sin_n * across2[:, None, :]
    height = cos_n * across2[:, None, :] - sin_n * across1[:, None, :]
    first, second = radius - inward, np.broadcast_to(along[:, None, :], inward.shape)
    rho = np.sqrt(first * first + second * second)
    # rho - R as (rho^2 - R^2) / (rho + R): no cancellation of two lengths near R on nearly
    # straight arcs (R of 1e6 mm and more), where rho - R would be off by R's rounding unit
    gap = (inward * (inward - 2.0 * radius) + second * second) / (rho + radius)
    dist = np.sqrt(height * height + gap * gap)
    return (dist, (first, second, height)) if coordinates else dist


def _swept_errors(coordinates, radius, reach, column, near, longest, span, eps, strike):
    """A bound (P,) on E of arcs of ``radius`` whose interior vertices are within ``near`` of
    their circles, and the arcs (indices) whose decisions it leaves open (E above eps with near
    at most eps, E + ``strike`` above eps with near + strike not): from the vertices' coordinates
    about each centre (first, second, height of _circle_distances, (P, W)) at offsets
    ``column`` from the start, the end at ``reach``.  Infinite unless the vertices advance
    about the centre from the start (R, 0) to the end by less than pi per input edge (a
    positive cross product of consecutive vertices) without passing the start again, as
    primitives.arc_errors; ``longest`` is the longest input edge and ``span`` the input's
    length from the start to the end.

    Every vertex is at least R - near from the centre, so no edge (at most ``longest``) passes
    nearer than m = sqrt((R - near)^2 - longest^2 / 4), and E is at most near + longest^2 / (8 m)
    (primitives.edge_errors).  Two vertices at least R - near from the centre whose angles
    differ by a step are at least 2 (R - near) sin(step / 2) apart, and a step is at most
    pi sin(step / 2): the steps add up to at most pi span / (2 (R - near)), less than 2 pi where
    span < 4 (R - near); only where they could reach 2 pi are the passes of the start looked for."""
    first, second, _ = coordinates
    edge_inside = column[1:] <= reach   # the edges from vertex c to c + 1, c = 1 .. W - 1
    before, after = (slice(None), slice(0, -1)), (slice(None), slice(1, None))
    cross = first[before] * second[after] - second[before] * first[after]
    forward = (second[:, 0] > 0) & np.all((cross > 0) | ~edge_inside, axis=1)   # the first edge from (R, 0)
    room = radius - near
    nearest2 = room * room - longest * longest / 4.0
    errors = np.full(len(room), np.inf)
    sure = (room > 0) & (nearest2 > 0)
    errors[sure] = near[sure] + longest[sure] ** 2 / (8.0 * np.sqrt(nearest2[sure]))
    around = np.flatnonzero(forward & ((room <= 0) | (span >= 4.0 * room)))   # the steps could add up to 2 pi
    if len(around):
        second_around = second[around]
        passes = np.any((second_around[before] < 0) & (second_around[after] >= 0) & edge_inside[around], axis=1)
        forward[around[passes]] = False
    # as _arc_window decides: failed where errors > eps, usable where errors + strike <= eps
    undecided = forward & (((errors > eps) & (near <= eps)) | ((errors + strike > eps) & (near + strike <= eps)))
    errors[~forward] = np.inf
    return errors, np.flatnonzero(undecided)


def _measured_errors(frame, circles, rows, reach, near, hot_from):
    """The largest of ``near`` and the errors (primitives.edge_errors) of the input edges with an
    end at least ``hot_from`` from the circle, of the G1 arcs of ``circles`` (_end_circles, one
    per arc) from the starts ``rows`` of ``frame`` (_arc_window) to their ends at ``reach``: E
    where the other edges are below it (an edge is at most its farther end's distance plus the
    gap of _swept_errors' bound from the arc), else at most E."""
    width = int(reach.max())
    dist, coordinates = _circle_distances(frame[:, rows, :width], circles, coordinates=True)
    dist, coordinates = dist[:, 0], [c[:, 0] for c in coordinates]   # (P, W), vertices 1 .. W
    hot = dist >= hot_from[:, None]             # vertex c + 1 at column c; the start's distance is 0
    hot[:, 1:] |= hot[:, :-1]                   # edge c, from vertex c to c + 1: either end
    arc, col = np.nonzero(hot & (np.arange(1, width + 1) <= reach[:, None]))
    radius = circles[1][arc, 0]
    end = arc * width + col                 # flat index of the edge's end vertex
    from_start = col == 0                   # the start vertex: (R, 0, 0) in the circle's plane, on it
    starts, ends = [], []
    for values, at_start in zip(coordinates + [dist], (radius, 0.0, 0.0, 0.0)):
        values = values.ravel()
        starts.append(np.where(from_start, at_start, values.take(end - 1)))
        ends.append(values.take(end))
    along = edge_errors(starts, ends, radius)
    worst = near.copy()
    if len(arc):
        first_of = np.flatnonzero(np.r_[True, arc[1:] != arc[:-1]])   # np.nonzero runs row by row
        worst[arc[first_of]] = np.maximum(worst[arc[first_of]], np.maximum.reduceat(along, first_of))
    return worst


# ------------------------------------------------------- exact selection (DP)

def _line_segment(points, first, last, error):
    direction = points[last] - points[first]
    length = float(np.linalg.norm(direction))
    direction = direction / length
    return Segment("line", int(first), int(last), points[first].copy(), points[last].copy(),
                   direction, direction, length, float(error))


def _arc_segment(points, before, last, machine):
    return _arc_segments(points, [before], [last], machine)[0]


def _arc_segments(points, befores, lasts, machine):
    """The G1 arc segments from the end of each segment of ``befores`` along its exit tangent to
    vertex ``lasts[i]``, their errors measured at once (in calls of at most CAP values)."""
    lasts = np.asarray(lasts, dtype=int)
    firsts = np.array([before.last for before in befores])
    per_call = max(1, CAP // int((lasts - firsts).max(initial=0) + 1))
    segments = []
    for low in range(0, len(befores), per_call):
        part = slice(low, low + per_call)
        arcs, _ = g1_arcs(np.array([b.end for b in befores[part]]), np.array([b.tangent_out for b in befores[part]]),
                          points[lasts[part]])
        errors = arc_errors(points, firsts[part], lasts[part], arcs)[0]
        exits = arcs.tangent_at(arcs.sweep)
        for k, before in enumerate(befores[part]):
            radius, sweep, last = float(arcs.radius[k]), float(arcs.sweep[k]), int(lasts[part][k])
            length = radius * sweep
            method = machine.arc_method(radius)
            strikes = strike_count(length, machine.strike_increment_mm) if method == "strike" else 0
            error = float(errors[k]) + (float(machine.strike_gap(radius, sweep)) if strikes else 0.0)
            segments.append(Segment("arc", before.last, last, before.end.copy(), points[last].copy(),
                                    before.tangent_out.copy(), exits[k], length, error, radius=radius,
                                    centre=arcs.centre[k], axis=arcs.axis[k], sweep_deg=math.degrees(sweep),
                                    method=method, strikes=strikes))
    return segments


def start_tangents(into, value, direction, cos_merge, count, apart=False):
    """The lines (of ``into``, reached) whose directions start the arcs at a
    vertex: the best-valued line, then the best one more than the merge angle
    from every line taken, up to ``count``.  A line within the merge angle of
    a better one is dominated: its arcs would leave almost the same way from
    a worse chain (the one pruning of the DP, see dp_chain).  ``apart``: no
    two of ``into`` are within the merge angle (_apart), so the best ``count``."""
    values = value[into].tolist()   # Python lists and ints: a break has a few dozen lines (a crowded one more)
    remaining = [line for line in sorted(range(len(values)), key=values.__getitem__) if values[line] < math.inf]
    if len(remaining) < 2 or apart:
        return into[remaining[:count]]
    # row i of close as an int, bit j set where line j is within the merge angle of line i
    directions = direction[into]
    close = np.packbits(directions @ directions.T >= cos_merge, axis=1, bitorder="little")
    width, bits = close.shape[1], close.tobytes()
    taken, dropped = [], 0
    for line in remaining:   # in order of value
        if not dropped >> line & 1:
            taken.append(line)
            if len(taken) == count:
                break
            dropped |= int.from_bytes(bits[line * width:(line + 1) * width], "little")
    return into[taken]


def _apart(lines_by_end, bounds, direction, cos_merge, most):
    """Per break (bounds: its run of lines_by_end): True where it has at most ``most`` lines in
    and no two of them are within the merge angle (start_tangents then needs no angles), from
    one batched Gram matrix per GRAM_BREAKS breaks."""
    sizes = np.diff(bounds)
    apart = np.zeros(len(sizes), bool)
    small = np.flatnonzero((sizes >= 2) & (sizes <= most))
    apart[sizes < 2] = True
    for low in range(0, len(small), GRAM_BREAKS):
        group = small[low:low + GRAM_BREAKS]
        width = int(sizes[group].max())
        member = np.arange(width)[None, :] < sizes[group][:, None]                 # (G, K)
        index = lines_by_end[np.minimum(bounds[group][:, None] + np.arange(width), len(lines_by_end) - 1)]
        gram = np.matmul(direction[index], direction[index].transpose(0, 2, 1))    # (G, K, K)
        close = (gram >= cos_merge) & member[:, :, None] & member[:, None, :] & ~np.eye(width, dtype=bool)
        apart[group] = ~close.any(axis=(1, 2))
    return apart


def _parallel(lines_by_end, bounds, direction):
    """Per break (bounds: its run of lines_by_end): True where it has several lines in and their
    unit directions round alike at SAME_DIRECTION (the chords from the points of one long input
    edge): start_tangents then takes the best reached one (they are within the merge angle)."""
    key = np.round(direction[lines_by_end] / SAME_DIRECTION)
    sizes = np.diff(bounds)
    group = np.repeat(np.arange(len(sizes)), sizes)
    other = np.any(key != key[bounds[group]], axis=1)   # unlike its break's first line
    return (sizes >= 2) & (np.bincount(group, weights=other, minlength=len(sizes)) == 0)


def dp_chain(points, machine, eps, spacing=None, progress=None, break_spacing=None, exhaustive=True,
             stuck=None, oversampled=False):
    """The minimum-energy fabricable chain (module docstring), or WireWBError
    saying where along the wire no fabricable chain gets past.

    Without ``break_spacing`` every vertex is a break.  With it, input no
    denser than that (break_points keeps more than 80 % of the vertices, as
    on the Table 1 rows split to L_min / 2) gets the DP on those breaks
    (_refined_dp: one DP when they are every vertex).  ``stuck`` (coarser
    spacing, point) says the DP on the breaks of that spacing got no chain
    past that point (fitting.fit_wire, whose L_min / 4 level follows a stuck
    L_min / 2 one): with FROM_STUCK, the breaks are then first those of the
    coarser spacing, and every vertex within STUCK_REACH of their spacings
    along the wire of the point, refined around the joints (_refined_dp;
    on the Cat and Dolphin rows of Table 1 this costs +0.3 % of energy against
    the DP on every vertex, for a third less time on Cat).  Dense input
    is thinned (``thinned``: each dropped vertex within THIN_MM of the chord
    of the vertices kept around it) into nested polylines at most THIN_LEVELS
    break spacings apart (1, 1/4, 1/16 and 1/64; a level that keeps every
    vertex of the finer one is left out), so the choice of breaks costs about
    the same at any density (issue 12): each level's joints move among a few
    vertices of the next.  So is ``oversampled`` input (fitting.fit_wire asks on
    the input before its edges are split), no denser than the breaks but with
    far more vertices than its shape needs, as a drawing scaled to metres:
    there the arcs reach farther as the drawing grows, and on every vertex a
    DP costs about the square of the length; its levels are SCALED_LEVELS (a
    level of 3 break spacings more) and its first breaks up to SCALED_FIRST
    apart.  (The share is of the whole wire: long straight edges and one
    oversampled curve stay on every vertex; and after a stuck L_min / 2 level
    the L_min / 4 one runs on every vertex.)  Every DP runs on the coarsest
    polyline (plus its breaks), with epsilon less its thinning gap:

    1. the first DP breaks at a coarser thinning of it (FIRST_MM, at most
       FIRST_SPACING break spacings apart: many breaks where the wire bends,
       few along straight stretches);
    2. the DP again, the breaks now only the vertices of the next finer level
       within AROUND spacings of the last level along the wire of each joint
       of the best chain so far, down to every input vertex; then up to REPEATS
       more times around the joints that moved;
    3. each DP's chain rebuilt on every input vertex: its errors, energy and
       G1 arcs are those of the input, not of a thinned polyline; the chain of
       least energy is kept.  (The DPs' own energies are on polylines with
       different vertices, so a later DP may end higher: on the leaf scaled 80
       times, 3,600, 4,536, 3,478 and 4,494 in turn.)  A DP that finds no
       chain ends the refinement with the best chain so far.
    A line within eps less the gap of a thinned polyline is within eps of
    every input point (the distance to a segment is convex along each thinned
    edge, and every input point is within the gap of one).  Arcs are checked
    in stage 3: if every chain then has a segment past eps, or the first DP
    finds no chain, the DP runs on every input vertex instead, breaking first
    at break_points of FIRST_SPACING break spacings, every vertex a break
    around where that gets stuck, then around the joints (_refined_dp).
    What is optimal: each DP's chain is the exact minimum of the energy (data
    term and epsilon on its polyline's vertices, epsilon less the thinning gap
    there) over the chains breaking at its breaks whose arcs start from the
    kept tangents (_dp_over); on the thinned routes the chain kept is the
    least in energy on the input among those chains that stay within eps once
    rebuilt, a minimum over no set defined on the input.  The thinning, or the
    refinement after a stuck level, decides which breaks those are.
    bench/fitting.py measures the energy this costs against the DP on every
    vertex with every line direction a start tangent (under the same machine
    rules): on the Table 1 rows, where the DP runs on every vertex but after
    a stuck level (Cat, Dolphin), +0.00 % to +0.34 %; on the epitrochoid at
    1 mm (thinned), +1.0 % against the old exact DP.  On the leaf scaled 30, 40
    and 80 times (oversampled), -1.7 %, +0.5 % and -5.4 % against the same DP
    run on every vertex of the same points (tests/test_wirewb_fit_scaled.py
    holds 30 to +1 %)."""
    n = len(points) - 1
    if not break_spacing:
        return _dp_over(points, machine, eps, spacing, progress, np.arange(n + 1))
    every = break_points(points, break_spacing)
    dense = len(every) <= DENSE * (n + 1)   # else input no denser than the breaks
    if dense or oversampled and not stuck:
        try:
            return _thinned_dp(points, machine, eps, spacing, progress, break_spacing,
                               *((THIN_LEVELS, FIRST_SPACING) if dense else (SCALED_LEVELS, SCALED_FIRST)))
        except _ThinnedTooCoarse:
            pass
    if not dense:                          # the DP on (almost) every vertex
        coarse = _around_stuck(points, stuck, every) if stuck and FROM_STUCK else every
        return _refined_dp(points, machine, eps, spacing, progress, coarse, exhaustive, every)
    return _refined_dp(points, machine, eps, spacing, progress, break_points(points, FIRST_SPACING * break_spacing),
                       exhaustive, every)


def oversampled(points, break_spacing):
    """Whether a polyline no denser than the breaks has far more vertices than its shape needs:
    its thinning (THIN_MM, edges up to the first breaks' SCALED_FIRST break spacings) keeps at
    most OVERSAMPLED of them, as on a drawing sampled every 2 mm and scaled to metres.  dp_chain
    thins such input as it thins dense input (False for dense input: thinned anyway)."""
    return len(break_points(points, break_spacing)) > DENSE * len(points) and \
        len(thinned(points, THIN_MM, SCALED_FIRST * break_spacing)[0]) <= OVERSAMPLED * len(points)


def _around_stuck(points, stuck, every):
    """The breaks of the coarser spacing of ``stuck`` (spacing, point where its DP got stuck) and
    every vertex within STUCK_REACH of those spacings along the wire of the vertex nearest the point
    (_refined_dp's refinement where a DP gets stuck, found by the coarser DP already); the breaks
    ``every`` if that is no fewer."""
    spacing, point = stuck
    coarse = break_points(points, spacing)
    if len(coarse) >= len(every):
        return every
    nearest = int(np.argmin(np.linalg.norm(points - point, axis=1)))
    return _with_vertices_around(coarse, arc_lengths(points), nearest)


def _with_vertices_around(coarse, along, vertex):
    """The breaks ``coarse`` and every vertex within STUCK_REACH of their mean spacing along the
    wire (``along``: arc_lengths) of ``vertex``."""
    reach = STUCK_REACH * along[-1] / max(len(coarse) - 1, 1)
    return np.union1d(coarse, np.flatnonzero(np.abs(along - along[vertex]) <= reach))


class _ThinnedTooCoarse(Exception):
    """The thinned DP cannot serve: nothing to thin, no chain at its first level, or every
    chain it found leaves eps on the input once rebuilt there (an arc)."""


def thinned(points, tolerance, spacing):
    """(kept vertex indices, gap): the ends and, walking along the polyline, the
    last vertex each time the next one would leave a dropped vertex farther
    than ``tolerance`` from the chord or the chord longer than ``spacing``
    along the wire; gap is the largest distance of a dropped vertex to its chord.
    Each chord is tried on a window of ends doubled while every end fits, up to
    THIN_WINDOW ends (a chord ends there), so a kept vertex costs about the square
    of its reach, not of the polyline, and at most THIN_WINDOW^2 values."""
    along = arc_lengths(points)
    n = len(points) - 1
    if np.all(along[2:] - along[:-2] > spacing * (1 + 1e-9)):   # no chord skips a vertex: all kept
        return np.arange(n + 1), 0.0
    # for every vertex at once: the last vertex within spacing along the wire (at least the next),
    # and whether the chord to the next but one surely leaves the next farther than tolerance (a
    # margin of 1e-9 and 1e-12 mm for the rounding of this batched product), so that the next is kept
    lasts = np.maximum(np.arange(1, n + 2), np.searchsorted(along, along + spacing * (1 + 1e-9), "right") - 1)
    lasts = lasts.tolist()
    sure = (fan_distances(points[:-2], points[1:-1, None], points[2:, None])[:, 0, 0]
            > tolerance * (1 + 1e-9) + 1e-12).tolist() if tolerance < math.inf else []
    kept, gap, a = [0], 0.0, 0
    while a < n:
        b, error = lasts[a], 0.0
        if tolerance < math.inf and b >= a + 2:
            b, error = (a + 1, 0.0) if sure[a] else _chord_end(points, a, b, tolerance)
        kept.append(b)
        gap, a = max(gap, error), b
    return np.array(kept), gap


def _chord_end(points, a, last, tolerance):
    """(b, error) of thinned: the last end up to ``last`` (at least a + 2) of the chords from
    vertex a before the first leaving a vertex farther than tolerance, and that chord's error."""
    window = FIRST_WINDOW
    while True:
        reach = min(last, a + window)
        ends = np.arange(a + 2, reach + 1)
        errors = line_errors(points, a, ends)[0]
        over = np.nonzero(errors > tolerance)[0]
        if over.size or reach == last or window >= THIN_WINDOW:
            b = int(ends[over[0]]) - 1 if over.size else reach
            return b, float(errors[b - a - 2]) if b >= a + 2 else 0.0
        window *= 2


def _thinned_dp(points, machine, eps, spacing, progress, break_spacing, thin_levels=THIN_LEVELS,
                first_spacing=FIRST_SPACING):
    """Stages 1 to 3 of dp_chain; _ThinnedTooCoarse when thinning cannot serve."""
    n = len(points) - 1
    levels, gaps, spacings = [np.arange(n + 1)], [0.0], [0.0]   # nested thinnings, finest first
    for factor in thin_levels:
        keep, gap = thinned(points[levels[-1]], THIN_MM, factor * break_spacing)
        if len(keep) < len(levels[-1]):
            levels.append(levels[-1][keep])
            gaps.append(gaps[-1] + gap)   # within gap of the finer polyline, that within its gap of this
            spacings.append(factor * break_spacing)
    levels, spacings = levels[::-1], [first_spacing * break_spacing] + spacings[:0:-1]
    base, eps = levels[0], eps - gaps[-1]   # every DP's polyline holds base: within its gap of the input
    first = thinned(points[base], FIRST_MM, spacings[0])[0]
    if len(first) > DENSE * (n + 1):
        raise _ThinnedTooCoarse()   # nothing to thin: the breaks of _refined_dp
    along = arc_lengths(points)
    runs = len(levels) + REPEATS   # DPs after the first, at most
    share = lambda run: progress_part(progress, 0.6 + 0.4 * run / runs, 0.6 + 0.4 * (run + 1) / runs)
    best = None                  # (energy on the input, chain rebuilt on it) of the runs' chains
    try:
        selection = _dp_over(points[base], machine, eps, spacing, progress_part(progress, 0.0, 0.6), first)
        polyline, timings, joints = base, dict(selection.timings), None
        best = _better(best, _rebuilt(points, polyline, selection.chain, machine, eps + gaps[-1]), points, spacing)
        for run in range(runs):
            stage = min(run, len(levels) - 1)
            previous = joints      # the joints of the best chain so far, else of the last DP's
            joints = np.array([seg.last for seg in best[1][:-1]], dtype=int) if best else \
                polyline[[seg.last for seg in selection.chain[:-1]]]
            repeat = run >= len(levels)   # on every input vertex again: only joints that moved
            moving = ~np.isin(joints, previous) if repeat else np.ones(len(joints), bool)
            if not moving.any():
                break
            fine, reach = levels[stage], AROUND * spacings[stage]
            around = [fine[np.abs(along[fine] - along[joint]) <= reach] if move else np.array([joint])
                      for joint, move in zip(joints, moving)]
            breaks = np.unique(np.concatenate([[0, n]] + around))
            polyline = np.union1d(base, breaks)
            selection = _dp_over(points[polyline], machine, eps, spacing, share(run),
                                 np.searchsorted(polyline, breaks))
            timings = {key: timings[key] + selection.timings[key] for key in timings}
            best = _better(best, _rebuilt(points, polyline, selection.chain, machine, eps + gaps[-1]),
                           points, spacing)
    except FitCancelled:
        raise
    except WireWBError:
        pass                      # no chain at this level: the best so far, if any
    if best is None:
        raise _ThinnedTooCoarse()   # try every vertex
    return Selection(best[1], best[0], timings)


def _rebuilt(points, polyline, chain, machine, eps):
    """A chain chosen on the vertices ``polyline`` of points, its segments rebuilt on every input
    vertex (errors; G1 arcs from their lines, at once: _arc_segments); None when a segment then
    exceeds eps or a joint after an arc tips."""
    leads, arc_ends = [], []   # each line, and the end of the arc after it (None: a line follows)
    for seg in chain:
        if seg.kind == "line":
            first, last = int(polyline[seg.first]), int(polyline[seg.last])
            leads.append(_line_segment(points, first, last, _chord_error(points, first, last)[0]))
            arc_ends.append(None)
        else:
            arc_ends[-1] = int(polyline[seg.last])
    rebuilt = _lines_and_arcs(points, leads, arc_ends, machine)
    if any(seg.error > eps for seg in rebuilt) or any(
            before.kind == "arc" and after_arc_problems(before, after, machine)
            for before, after in zip(rebuilt[:-1], rebuilt[1:])):
        return None
    return rebuilt


def _better(best, chain, points, spacing):
    """The lower in energy of ``best`` (energy, chain) and ``chain`` (None: not a candidate)."""
    if chain is None:
        return best
    energy = chain_energy(chain, points, spacing)
    return (energy, chain) if best is None or energy < best[0] else best


def _refined_dp(points, machine, eps, spacing, progress, coarse, exhaustive=True, denser=None):
    """The DP breaking at ``coarse``, then again with every vertex between the
    breaks two either side of each joint of that chain also a break (never
    worse: its breaks include the first's).  Where the first DP gets stuck
    (Unreachable), every vertex within STUCK_REACH break spacings along the
    wire of the stuck vertex becomes a break too and the first DP runs again:
    the finer breaks go only where a chain needs them.  After STUCK_RETRIES
    such runs the breaks ``denser`` are added at once.  Stuck where every
    vertex around is a break already, it gives up (Unreachable), or,
    ``exhaustive``, runs the DP on every vertex, so it refuses only what
    that refuses.  What is optimal: the last DP's chain is the exact minimum
    (_dp_over) over the chains breaking at its breaks; the refinement decides
    which breaks those are.  It is one DP when its breaks are every vertex;
    after a stuck coarser level (the Cat and Dolphin rows of Table 1) it starts
    from _around_stuck's breaks (dp_chain)."""
    n = len(points) - 1
    along = arc_lengths(points)
    retries = 0
    while True:
        if len(coarse) == n + 1:
            return _dp_over(points, machine, eps, spacing, progress, coarse)
        try:
            first = _dp_over(points, machine, eps, spacing, progress_part(progress, 0.0, 0.7), coarse)
            break
        except Unreachable as exc:
            more = _with_vertices_around(coarse, along, exc.vertex)
            retries += 1
            if retries > STUCK_RETRIES and denser is not None:
                more, denser = np.union1d(more, denser), None
            if len(more) == len(coarse) and not exhaustive:
                raise
            coarse = more if len(more) > len(coarse) else np.arange(n + 1)
    joints = np.searchsorted(coarse, [seg.last for seg in first.chain[:-1]])
    around = [np.arange(coarse[max(j - REFINE, 0)], coarse[min(j + REFINE, len(coarse) - 1)] + 1) for j in joints]
    fine = np.unique(np.concatenate([coarse] + around))
    second = _dp_over(points, machine, eps, spacing, progress_part(progress, 0.7, 1.0), fine)
    second.timings = {key: first.timings[key] + second.timings[key] for key in second.timings}
    return second


def _dp_over(points, machine, eps, spacing, progress, breaks):
    """The DP of dp_chain over the given break points (vertex indices).

    What is optimal: the chain is the exact minimum of the energy over every
    chain whose break points are among ``breaks`` and whose arcs start from
    the kept tangents: at each break, the arcs grow from the lines
    ``start_tangents`` picks (at most MAX_TANGENTS, directions MERGE_DEG
    apart) among those that may start arcs (_arc_leads: inside a straight
    run of the input at least LONG_RUN L_min long, those along it only; a
    heuristic: of the Table 1 rows only Ma has such runs, its 21 mm input
    edges, where it costs +0.07 % of energy for about 2.4 times less CPU
    time, bench/fitting.py --rows), chosen by their chain energies, which
    are final when the DP reaches that break (the arcs of every line into
    ARC_BREAKS breaks are grown before that, and those of the lines picked
    become states then; lines into one break whose directions agree to
    SAME_DIRECTION, of which at most one is picked, grow them once, along
    the first one's direction).  Errors and energies are measured on every
    vertex.  bench/fitting.py measures the energy this pruning costs against
    the unpruned DP (dp_chain); on stadiums they are equal
    (tests/test_wirewb_fit_batched.py).  Cost: O(breaks x reach x vertices
    per reach) per tangent, in numpy calls of bounded size (CAP, BLOCK)."""
    started = time.perf_counter()
    n = len(points) - 1
    weights = vertex_weights(points, spacing)
    m = len(breaks) - 1
    lines = line_candidates(points, weights, breaks, eps, machine.min_line_mm,
                            progress_part(progress, 0.0, LINE_SHARE))
    grown = time.perf_counter()
    cos_max = math.cos(math.radians(machine.max_bend_deg)) - 1e-12
    cos_merge = math.cos(math.radians(MERGE_DEG))
    line_count = len(lines.first)
    line_value = np.full(line_count, np.inf)
    line_back = np.full(line_count, -1)
    line_bounds = np.searchsorted(lines.first, np.arange(m + 1))
    lines_by_end, line_end_bounds = _grouped(lines.last, m)
    # per line: its exit tangent and what may follow it (_bendable: any turn to alpha_max)
    line_follow = np.column_stack([lines.direction, np.tile([0.0, 0.0, 0.0, cos_max], (line_count, 1))])
    follow_by_end, last_by_end = line_follow[lines_by_end], lines.last[lines_by_end]   # ending_at: slices
    picked = np.zeros(line_count, bool)   # the lines start_tangents took: their arcs are states
    sharer = np.arange(line_count)   # per line: the line along the same direction whose arcs it shares
    owner = np.arange(line_count)    # per line whose arcs grew: the line picked of those sharing them
    arc_reach = np.zeros(line_count, int)   # per line: the last break its arcs end at
    batches = []   # grown arcs (_ArcBatch) that may still end at a break the DP has not reached
    arc_line, arc_last = [], []   # per batch of grown arcs, in arc id order: their lines and end breaks
    arc_count = 0
    arc_time = 0.0

    def ending_at(v, w):
        """(energies, state ids, exit tangents and what may follow: _bendable, end breaks, or
        None when w is v + 1) of the chains ending at breaks v .. w - 1; a state id is a line
        index, or line_count + an arc index.  Every state ending there starts before v (w - v
        is at most the shortest line's span), so its energy is final."""
        run = slice(line_end_bounds[v], line_end_bounds[w])
        into, values = lines_by_end[run], line_value[lines_by_end[run]]
        several = w - v > 1
        part = (values, into, follow_by_end[run]) + ((last_by_end[run],) if several else ())
        reached = values < np.inf   # the lines only: an arc's line was picked, so it is reached
        if not reached.all():
            part = tuple(c[reached] for c in part)
        parts = [part]
        for batch in batches:
            low, high = batch.bounds[v - batch.low], batch.bounds[w - batch.low]
            if low < high:
                lines_of = owner[batch.line[low:high]]
                chosen_ones = picked[lines_of]
                if chosen_ones.all():   # the usual case: slices, no gathers
                    parts.append((line_value[lines_of] + batch.cost[low:high],
                                  np.arange(line_count + batch.first_id + low, line_count + batch.first_id + high),
                                  batch.follow[low:high]) + ((batch.last[low:high],) if several else ()))
                else:
                    taken = low + chosen_ones.nonzero()[0]
                    parts.append((line_value[owner[batch.line[taken]]] + batch.cost[taken],
                                  line_count + batch.first_id + taken, batch.follow[taken])
                                 + ((batch.last[taken],) if several else ()))
        columns = tuple(np.concatenate(c) for c in zip(*parts)) if len(parts) > 1 else parts[0]
        return columns if several else columns + (None,)

    def grow_batch(starts, v):
        """Grow the arcs of the lines ``starts`` (ending at v or later: their arcs at v + 1 or
        later) into a new _ArcBatch."""
        nonlocal arc_count
        if not len(starts):
            return
        members = starts
        if cos_merge < 1.0 and SAME_DIRECTION > 0:
            # lines into one break along one direction (the chords from the points that split one
            # long input edge) have the same arcs, and start_tangents picks at most one of them
            # (they are within the merge angle): their arcs grow once, for the line picked (owner)
            # (np.unique(key, axis=0) of the rows (last, rounded direction), by a stable lexsort)
            key = np.column_stack([lines.last[members], np.round(lines.direction[members] / SAME_DIRECTION)])
            order = np.lexsort(key.T[::-1])
            new = np.r_[True, np.any(key[order[1:]] != key[order[:-1]], axis=1)]
            starts = members[order[new]]   # the first line of each group, groups by key
            group = np.empty(len(members), int)
            group[order] = np.cumsum(new) - 1
        rows, ends, exits, sums = grow_arcs(points, weights, breaks, lines.last[starts],
                                               lines.direction[starts], eps, machine)
        after = _after_arcs(points[breaks[lines.last[starts[rows]]]], points[breaks[ends]], exits, machine)
        by_end = _by_key(ends, m + 1)
        ends_by_end = ends[by_end]
        batches.append(_ArcBatch(starts[rows[by_end]], LAMBDA_DATA * sums[by_end] + LAMBDA_LABEL + 1.0,
                                 np.column_stack([exits, after]).take(by_end, axis=0), ends_by_end, arc_count, v,
                                 np.searchsorted(ends_by_end, np.arange(v, m + 2)).tolist(),
                                 int(ends.max(initial=v))))
        last_of_row = np.r_[rows[1:] != rows[:-1], True] if len(rows) else np.zeros(0, bool)
        arc_reach[starts[rows[last_of_row]]] = ends[last_of_row]   # by row, then end; each line grows once
        if len(starts) < len(members):
            sharer[members] = starts[group]
            arc_reach[members] = arc_reach[sharer[members]]
        arc_line.append(batches[-1].line)
        arc_last.append(ends_by_end)
        arc_count += len(ends)

    waiting = max(MAX_TANGENTS, CROWDED)   # lines at a break above which its arcs wait for the picks
    leads = np.flatnonzero(_arc_leads(points, breaks, lines, machine.min_line_mm)) if ALONG_RUNS \
        else np.arange(line_count)
    order, lead_bounds = _grouped(lines.last[leads], m)
    leads_by_end = leads[order]   # the lines that may start arcs, by end break
    apart = _apart(leads_by_end, lead_bounds, lines.direction, cos_merge, waiting)
    parallel = _parallel(leads_by_end, lead_bounds, lines.direction) if cos_merge < 1.0 and SAME_DIRECTION > 0 \
        else np.zeros(m + 1, bool)
    # start_tangents takes every reached line into these breaks (at most MAX_TANGENTS, no two close)
    takes_every = apart & (np.diff(lead_bounds) <= MAX_TANGENTS)
    takes_every_lead, takes_every = takes_every[lines.last[leads_by_end]], takes_every.tolist()
    final_at = np.full(m + 1, -1)   # per break: the DP step from which its lines' values are final
    np.maximum.at(final_at, lines.last, lines.first)
    pending = np.zeros(0, int)
    chosen = {}   # the start tangents of pending breaks, picked when their arcs grew
    last_reached, grown_until = (1, None), 1
    span = _step_breaks(lines, m)
    out = slice(line_bounds[0], line_bounds[1])
    line_value[out] = lines.cost[out]
    frontier = int(lines.last[out].max(initial=0))
    v = 1
    while v < m:
        report(progress, LINE_SHARE + (1.0 - LINE_SHARE) * v / m)
        if v > frontier:   # no state ends here or later: stuck (every value that could is final)
            break
        w = min(v + span, m)   # this step's breaks: v .. w - 1
        clock = time.perf_counter()
        if w > grown_until:
            # the arcs from every line into the next ARC_BREAKS breaks at once, but those known
            # unreached (their values are final from their first break on): which of them start
            # arcs is picked below, break by break, once the lines' values are final.  Breaks
            # with more lines than CROWDED wait until their values are final (pending)
            first_end, grown_until = grown_until, min(max(w, grown_until + ARC_BREAKS), m)
            starts = leads_by_end[lead_bounds[first_end]:lead_bounds[grown_until]]
            starts = starts[np.isfinite(line_value[starts]) | (lines.first[starts] >= v)]
            crowded = np.bincount(lines.last[starts], minlength=m + 1) > waiting
            pending = np.union1d(pending, np.flatnonzero(crowded))
            grow_batch(starts[~crowded[lines.last[starts]]], v)
        if len(pending) and pending[0] < w:   # the pending breaks whose line values are final now
            ready = pending[final_at[pending] < v]
            pending = np.setdiff1d(pending, ready)
            for u in ready:   # their values are final: the picks are those of step u
                chosen[u] = start_tangents(leads_by_end[lead_bounds[u]:lead_bounds[u + 1]],
                                           line_value, lines.direction, cos_merge, MAX_TANGENTS)
            grow_batch(np.concatenate([chosen[u] for u in ready]), v)
        # the start tangents at v .. w - 1 (the lines into them are final: they start before v)
        into = leads_by_end[lead_bounds[v]:lead_bounds[w]]
        picks = [into[takes_every_lead[lead_bounds[v]:lead_bounds[w]] & (line_value[into] < np.inf)]]
        for u in range(v, w):
            if not takes_every[u]:
                into = leads_by_end[lead_bounds[u]:lead_bounds[u + 1]]
                if u in chosen:
                    picks.append(chosen.pop(u))
                elif parallel[u]:   # all along one direction: start_tangents takes the best reached one
                    top = into[np.argmin(line_value[into])][None]
                    picks.append(top[line_value[top] < np.inf])
                else:
                    picks.append(start_tangents(into, line_value, lines.direction, cos_merge, MAX_TANGENTS,
                                                apart[u]))
        taken = np.concatenate(picks) if len(picks) > 1 else picks[0]
        picked[taken] = True
        owner[sharer[taken]] = taken
        frontier = max(frontier, int(arc_reach[taken].max(initial=0)))
        arc_time += time.perf_counter() - clock
        batches = [batch for batch in batches if batch.high >= v]
        energy, state, follow, end = ending_at(v, w)
        if len(energy):
            last_reached = (w, end)   # the last step any chain reached (_raise_unreachable)
        out = slice(line_bounds[v], line_bounds[w])   # the lines from v .. w - 1, by start and end
        if len(energy) and out.stop > out.start:
            bendable = _bendable(follow, lines.direction[out])
            if end is not None:
                bendable &= end[:, None] == lines.first[out][None, :]
            total = np.full(bendable.shape, np.inf)
            np.copyto(total, energy[:, None], where=bendable)   # faster than np.where here
            best = total.argmin(axis=0)
            values = total[best, np.arange(len(best))] + lines.cost[out]
            line_value[out] = values
            line_back[out] = state[best]
            frontier = max(frontier, int(lines.last[out][values < np.inf].max(initial=frontier)))
        v = w
    energy, state = ending_at(m, m + 1)[:2] if frontier >= m else ((), ())
    if not len(energy):
        w, end = last_reached
        _raise_unreachable(points, int(breaks[w - 1 if end is None else end.max()]), machine, eps)
    chain = _backtrack(points, breaks, lines, owner[np.concatenate([np.zeros(0, int)] + arc_line)],
                       np.concatenate([np.zeros(0, int)] + arc_last), line_back, int(state[np.argmin(energy)]),
                       machine)
    finished = time.perf_counter()
    return Selection(chain, float(energy.min()) - 1.0,
                     {"candidates": grown - started + arc_time,
                      "selection": finished - grown - arc_time})


def _arc_leads(points, breaks, lines, min_line):
    """Which lines may start arcs (section 4's candidates, pruned; see _dp_over):
    at a break inside a straight run of the input at least LONG_RUN L_min long (a vertex whose
    two edges are parallel, as the points splitting a long input edge), only the lines along the
    run (from a vertex of it), not the chords cutting the corner before it, whose arcs would
    leave the straight input at an angle: a line along the run leads an arc in a little further
    on.  Elsewhere every line may."""
    n = len(points) - 1
    edges = np.diff(points, axis=0)
    sizes = np.linalg.norm(edges, axis=1)
    straight_on = (np.linalg.norm(cross(edges[:-1], edges[1:]), axis=1) <= 1e-9 * sizes[:-1] * sizes[1:]) \
        & (np.einsum("ij,ij->i", edges[:-1], edges[1:]) > 0)
    corners = np.flatnonzero(~np.r_[False, straight_on, False])   # the ends of the straight runs
    run_start = corners[np.searchsorted(corners, np.arange(n + 1), side="right") - 1]
    run_end = corners[np.searchsorted(corners, np.arange(n + 1))]
    along_wire = arc_lengths(points)
    inside_long_run = (run_start < run_end) & (along_wire[run_end] - along_wire[run_start] >= LONG_RUN * min_line)
    end = breaks[lines.last]
    return ~inside_long_run[end] | (breaks[lines.first] >= run_start[end])


def _step_breaks(lines, m):
    """How many breaks one step of _dp_over's recursion takes together: the fewest breaks a line
    spans (at least 1).  No line then runs between two breaks of one step, so every state ending
    at one of them (a line from an earlier break, an arc from a line into an earlier one) has its
    energy final before the step, and the lines out of all of them take their values at once: the
    same recursion as break by break, in fewer numpy calls (3 breaks per step on the Table 1 rows
    split to L_min / 2 and their 3 mm spacing, 4 at L_min / 4)."""
    return max(1, int((lines.last - lines.first).min(initial=m)))


@dataclass
class _ArcBatch:
    """The G1 arcs grown at once from the lines into a run of breaks, sorted by end break."""
    line: np.ndarray      # the line each arc grows from (its start tangent)
    cost: np.ndarray      # the arc's energy: its line's value plus this
    follow: np.ndarray    # (k, 7) tangents at the end and what may follow them (_after_arcs)
    last: np.ndarray      # the break each arc ends at
    first_id: int         # arc id of the first (state line_count + id)
    low: int              # no arc ends at this break or before
    bounds: list          # the arcs ending at break v are bounds[v - low] .. bounds[v - low + 1]
    high: int             # the last break an arc ends at


def _after_arcs(start, ends, exits, machine):
    """Per G1 arc from point ``start`` to ``ends`` (k, 3) leaving along ``exits``: its inward
    normal at the end and the cosine of the largest bend after it (bend_after_arc_deg), as rows
    of 4.  The whole circle lies on the inward side of the tangent at the end, so the start's
    offset across that tangent gives the normal, and as the chord's c^2 / 2R the radius."""
    back = start - ends
    across = back - np.einsum("ij,ij->i", back, exits)[:, None] * exits
    height = np.maximum(np.linalg.norm(across, axis=1), 1e-300)
    radius = np.einsum("ij,ij->i", back, back) / (2.0 * height)
    limit = np.cos(np.radians(machine.bend_after_arc_deg(radius))) - 1e-12
    return np.column_stack([across / height[:, None], limit])


def _bendable(follow, directions):
    """Which (state, line) joints the machine bends (bending_setting.after_arc_problems): the
    turn from the state's exit tangent (follow[:, :3]) within its largest bend (follow[:, 6], a
    cosine: alpha_max after a line), and never back against an arc (its inward normal
    follow[:, 3:6], zero after a line), which would need the pin across the curved wire."""
    turn, back = follow[:, :3] @ directions.T, follow[:, 3:6] @ directions.T
    return (turn >= follow[:, 6:]) & (back >= -SIN_TANGENT)


def _grouped(ends, n):
    """Indices sorted by end vertex, and the bounds of each vertex's run."""
    order = _by_key(ends, n + 1)
    return order, np.searchsorted(ends[order], np.arange(n + 2))


def _by_key(keys, bound):
    """np.argsort(keys, kind="stable") of integers in 0 .. bound - 1: as 16-bit keys where they
    fit, which numpy sorts by radix (4 times as fast on 130,000 arcs' end breaks)."""
    return np.argsort(keys.astype(np.uint16) if bound <= 1 << 16 else keys, kind="stable")


def _backtrack(points, breaks, lines, arc_line, arc_last, line_back, state, machine):
    line_count = len(lines.first)
    picks = []   # (line index, arc end or None), last first
    while state >= 0:
        if state >= line_count:
            arc = state - line_count
            picks.append((int(arc_line[arc]), int(breaks[arc_last[arc]])))
            state = int(line_back[arc_line[arc]])
        else:
            picks.append((state, None))
            state = int(line_back[state])
    picks = picks[::-1]
    leads = [_line_segment(points, breaks[lines.first[line]], breaks[lines.last[line]], lines.error[line])
             for line, _ in picks]
    return _lines_and_arcs(points, leads, [end for _, end in picks], machine)


def _lines_and_arcs(points, leads, arc_ends, machine):
    """The chain of the lines ``leads``, each followed by its G1 arc to vertex ``arc_ends[i]``
    where that is not None; the arcs made at once (_arc_segments)."""
    arcs = iter(_arc_segments(points, [lead for lead, end in zip(leads, arc_ends) if end is not None],
                              [end for end in arc_ends if end is not None], machine))
    chain = []
    for lead, arc_end in zip(leads, arc_ends):
        chain.append(lead)
        if arc_end is not None:
            chain.append(next(arcs))
    return chain


def _raise_unreachable(points, reached, machine, eps):
    """Say where along the wire every fabricable chain gets stuck, and why."""
    edges = np.diff(points, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    along = float(lengths[:reached].sum())
    ahead = reached + 1 + int(np.searchsorted(np.cumsum(lengths[reached:]), 2 * machine.min_line_mm))
    heading = edges / lengths[:, None]
    turns = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", heading[:-1], heading[1:]), -1, 1)))
    nearby = turns[max(reached - 1, 0):min(ahead, len(turns))]
    if nearby.size and nearby.max() > machine.max_bend_deg:
        why = ("the wire turns %.1f deg there, more than alpha_max %.4g deg of machine '%s' (after springback)"
               % (nearby.max(), machine.max_bend_deg, machine.name))
    else:
        why = ("its detail there is too small or too curved for lines of at least L_min %.3g mm "
               "and G1 arcs (a turn back against an arc needs %.3g mm of straight wire after it, "
               "the pin's distance)" % (machine.min_line_mm, machine.pin_distance_mm))
    where = points[reached]
    raise Unreachable(
        "no fabricable chain of lines and arcs stays within epsilon %.3g mm of the wire past "
        "%.1f of %.1f mm along it (at %.2f, %.2f, %.2f): %s; raise epsilon, scale the wire up "
        "or smooth it there" % (eps, along, float(lengths.sum()), where[0], where[1], where[2], why), reached)


# ------------------------------------------------------ the paper's baseline

def _chord_error(points, first, last):
    if last - first < 2:
        return 0.0, np.zeros(0)
    errors, dist = line_errors(points, first, np.array([last]))
    return float(errors[0]), dist[0]


def _free_arc(points, first, last):
    middle = (first + last) // 2
    return three_point_arcs(points[first][None], points[middle][None], points[last][None])


def _free_arc_error(points, first, last):
    if last - first < 2:
        return 0.0
    arcs, valid = _free_arc(points, first, last)
    if not valid[0]:
        return math.inf
    return float(arc_errors(points, first, np.array([last]), arcs)[0][0])


def _grow_both_ways(n, edge, fits):
    """Section 4: traverse backward and forward from input edge (edge, edge+1),
    extending each side while the fitted segment stays within epsilon."""
    first, last = edge, edge + 1
    can_back, can_forward = first > 0, last < n
    while can_back or can_forward:
        if can_back:
            if fits(first - 1, last):
                first -= 1
                can_back = first > 0
            else:
                can_back = False
        if can_forward:
            if fits(first, last + 1):
                last += 1
                can_forward = last < n
            else:
                can_forward = False
    return first, last


def _distances_to(points, kind, first, last):
    """Distances of vertices first..last to a candidate's own geometry."""
    span = points[first:last + 1]
    if kind == "line":
        return segment_distances(span, points[first][None], points[last][None])[0]
    arcs, _ = _free_arc(points, first, last)
    return arcs.distance(span)[0]


def _label_eq1(points, candidates, spacing):
    """Exact minimum of eq. (1) over labelings by the candidates (no
    fabrication constraints): each input edge takes one covering candidate,
    runs of equal labels are one segment."""
    n = len(points) - 1
    count = len(candidates)
    prefix = np.full((count, n + 1), np.nan)
    weights = edge_weights(points, spacing)
    lo = np.array([c[1] for c in candidates])
    hi = np.array([c[2] for c in candidates])
    for index, (kind, first, last) in enumerate(candidates):
        dist = _distances_to(points, kind, first, last)
        per_edge = (dist[:-1] + dist[1:]) / 2.0 * weights[first:last]
        prefix[index, first:last + 1] = np.concatenate([[0.0], np.cumsum(per_edge)])
    best = np.full(n + 1, np.inf)
    best[0] = 0.0
    back = np.zeros((n + 1, 2), dtype=int)
    running = np.full(count, np.inf)      # min over x of best[x] - lambda_1 * prefix[c, x]
    running_at = np.zeros(count, dtype=int)
    for y in range(1, n + 1):
        open_at = (lo <= y - 1) & (hi > y - 1)
        offer = np.where(open_at, best[y - 1] - LAMBDA_DATA * np.nan_to_num(prefix[:, y - 1]), np.inf)
        better = offer < running
        running = np.where(better, offer, running)
        running_at = np.where(better, y - 1, running_at)
        covers = (lo < y) & (hi >= y)
        total = np.where(covers, running + LAMBDA_DATA * np.nan_to_num(prefix[:, y]), np.inf)
        pick = int(np.argmin(total))
        best[y] = total[pick] + LAMBDA_LABEL + 1.0
        back[y] = (pick, running_at[pick])
    runs, y = [], n
    while y > 0:
        label, x = back[y]
        runs.append([candidates[label][0], int(x), int(y)])
        y = int(x)
    return runs[::-1]


def _merge_short_lines(points, runs, min_length):
    """Refitting step 1: merge each line shorter than L_min into the neighbour
    whose merged segment fits better."""
    def merged_error(kind, first, last):
        return _chord_error(points, first, last)[0] if kind == "line" \
            else _free_arc_error(points, first, last)

    while len(runs) > 1:
        short = [i for i, (kind, a, b) in enumerate(runs)
                 if kind == "line" and np.linalg.norm(points[b] - points[a]) < min_length]
        if not short:
            break
        i = short[0]
        options = []
        for j in (i - 1, i + 1):
            if 0 <= j < len(runs):
                kind = runs[j][0]
                first, last = min(runs[i][1], runs[j][1]), max(runs[i][2], runs[j][2])
                options.append((merged_error(kind, first, last), j, [kind, first, last]))
        _, j, merged = min(options, key=lambda o: o[0])
        runs[min(i, j)] = merged
        del runs[max(i, j)]
    return runs


def _refit_arc(points, first, last, machine):
    """Refitting step 2: an arc becomes the better (smaller E) of one chord and
    a (chord, G1 arc) pair split at the best vertex, preferring splits whose
    line is at least L_min."""
    line = _line_segment(points, first, last, _chord_error(points, first, last)[0])
    best_pair = None
    for middle in range(first + 1, last):
        lead = _line_segment(points, first, middle, _chord_error(points, first, middle)[0])
        arcs, valid = g1_arcs(lead.end, lead.tangent_out, points[last][None])
        if not valid[0]:
            continue
        arc = _arc_segment(points, lead, last, machine)
        key = (lead.length < machine.min_line_mm, max(lead.error, arc.error))
        if best_pair is None or key < best_pair[0]:
            best_pair = (key, [lead, arc])
    if best_pair is not None and best_pair[0][1] < line.error:
        return best_pair[1]
    return [line]


def baseline_chain(points, machine, eps, spacing=None, progress=None):
    """The paper's two-step segmentation (module docstring)."""
    started = time.perf_counter()
    n = len(points) - 1
    candidates = set()
    for edge in range(n):
        report(progress, edge / n)
        line = _grow_both_ways(n, edge, lambda a, b: _chord_error(points, a, b)[0] <= eps)
        arc = _grow_both_ways(n, edge, lambda a, b: _free_arc_error(points, a, b) <= eps)
        # the longer of the two fitted segments is the candidate of this edge
        if arc[1] - arc[0] > line[1] - line[0]:
            candidates.add(("arc",) + arc)
        else:
            candidates.add(("line",) + line)
    candidates = sorted(candidates, key=lambda c: (c[1], c[2], c[0]))
    grown = time.perf_counter()
    runs = _merge_short_lines(points, _label_eq1(points, candidates, spacing), machine.min_line_mm)
    chain = []
    for kind, first, last in runs:
        if kind == "line":
            chain.append(_line_segment(points, first, last, _chord_error(points, first, last)[0]))
        else:
            chain.extend(_refit_arc(points, first, last, machine))
    finished = time.perf_counter()
    return Selection(chain, chain_energy(chain, points, spacing),
                     {"candidates": grown - started, "selection": finished - grown})
