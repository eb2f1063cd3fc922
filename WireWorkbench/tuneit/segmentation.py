"""Segment-bendable wire generation (Tune-It section 4), solved exactly.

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

- candidates (section 4, "Candidate fabricable segments"): chords grown
  forward from every vertex and backward from every vertex until E exceeds
  epsilon; from the end of every usable line (at least L_min), G1 arcs grown
  forward the same way (an arc's start tangent is its line's, so arcs grow
  from lines, not backward).  Growth is vectorised: one numpy evaluation per
  window of ends, for all line directions at a vertex at once;
- dynamic programming over break points instead of the graph cut of eq. (1):
  the labels of eq. (1) are intervals of one chain, so the minimum is found
  exactly by a recursion over the last segment.  States are "chain ends with
  line (a, b)" and "chain ends with the arc grown from line l"; a line may
  follow a line or an arc only if the bend between them is within alpha_max,
  an arc follows exactly its own line (bend 0).  Strike-bending arcs (radius
  below R_min) are allowed down to L_in / alpha_max.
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
from ..fabrication.bend_program import strike_count
from ..geometry.polyline import segment_distances
from .bending_setting import Segment
from .primitives import arc_errors, g1_arcs, line_errors, three_point_arcs

LAMBDA_DATA = 30.0     # lambda_1 of eq. (2)
LAMBDA_LABEL = 50.0    # lambda_2 of the label term
FIRST_WINDOW = 16      # ends evaluated per numpy call; doubled while every end still fits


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


# ---------------------------------------------------------------- candidates

def grow(count_limit, evaluate, eps):
    """Evaluate ends 1, 2, ... ahead in growing windows until the first whose
    error exceeds eps (the growth of section 4).  ``evaluate(ends)`` returns
    (errors, payload); returns the (ends, errors, payload, count) batches, the
    ends cut at the first failure and count the number kept."""
    batches, done, window = [], 0, FIRST_WINDOW
    while done < count_limit:
        ahead = np.arange(done + 1, min(done + window, count_limit) + 1)
        errors, payload = evaluate(ahead)
        over = np.nonzero(errors > eps)[0]
        if over.size:
            stop = over[0]
            batches.append((ahead[:stop], errors[:stop], payload, stop))
            break
        batches.append((ahead, errors, payload, len(ahead)))
        done, window = ahead[-1], window * 2
    return batches


@dataclass
class LineCandidates:
    first: np.ndarray
    last: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    error: np.ndarray
    cost: np.ndarray


def line_candidates(points, weights, eps, min_length):
    """The chords grown forward from every vertex and backward from every
    vertex while E <= eps (section 4's traversal both ways), kept when at
    least L_min long.  A chord's error and data term do not depend on its
    direction, so the backward growth is the forward one on the reversed wire."""
    n = len(points) - 1
    forward = _forward_chords(points, weights, eps, min_length)
    backward = _forward_chords(points[::-1], weights[::-1], eps, min_length)
    first = np.concatenate([forward[0], n - backward[1]])
    last = np.concatenate([forward[1], n - backward[0]])
    _, keep = np.unique(first * (n + 1) + last, return_index=True)   # sorted by first, then last
    first, last = first[keep], last[keep]
    length, error, sums = (np.concatenate([f, b])[keep] for f, b in zip(forward[2:], backward[2:]))
    direction = (points[last] - points[first]) / length[:, None]
    return LineCandidates(first, last, direction, length, error, LAMBDA_DATA * sums + LAMBDA_LABEL + 1.0)


def _forward_chords(points, weights, eps, min_length):
    """(firsts, lasts, lengths, errors, weighted interior sums) of the chords
    grown forward from every vertex."""
    n = len(points) - 1
    rows = []
    for a in range(n):
        def evaluate(ahead, a=a):
            errors, dist = line_errors(points, a, a + ahead)
            return errors, dist @ weights[a + 1:a + 1 + dist.shape[1]]
        for ahead, errors, sums, count in grow(n - a, evaluate, eps):
            ends = a + ahead
            length = np.linalg.norm(points[ends] - points[a], axis=1)
            usable = length >= min_length
            rows.append((np.full(usable.sum(), a), ends[usable], length[usable],
                         errors[usable], sums[:count][usable]))
    return tuple(np.concatenate(c) for c in zip(*rows))


@dataclass
class ArcCandidates:
    line: np.ndarray        # index of the line each arc is grown from
    last: np.ndarray
    exit_tangent: np.ndarray
    error: np.ndarray
    cost: np.ndarray


class FitCancelled(WireWBError):
    """The progress callback asked to stop."""


def report(progress, fraction):
    """Tell a progress callback how far a long step is; it returns False to cancel."""
    if progress is not None and progress(fraction) is False:
        raise FitCancelled("fitting cancelled")


def arc_candidates(points, weights, lines, eps, min_radius, progress=None):
    """G1 arcs grown forward from the end of every line candidate while E <= eps.

    The arcs depend only on the line's end vertex and direction: the lines
    ending at one vertex grow theirs together, one numpy evaluation per window
    of ends for all their distinct directions (all the chords ending at a
    vertex of a straight stretch share one).
    """
    n = len(points) - 1
    rows = []
    by_end, bounds = _grouped(lines.last, n)
    for start in range(1, n):
        report(progress, start / n)
        into = by_end[bounds[start]:bounds[start + 1]]
        if not len(into):
            continue
        _, which = np.unique(np.round(lines.direction[into], 12), axis=0,
                                      return_inverse=True)
        which = which.reshape(-1)
        tangents = lines.direction[into][np.unique(which, return_index=True)[1]]
        for group, (last, exit_tangent, error, sums) in _grow_arcs(points, weights, start,
                                                                    tangents, eps, min_radius):
            for line in into[which == group]:
                rows.append((np.full(len(last), line), last, exit_tangent, error, sums))
    if not rows:
        empty = np.zeros(0)
        return ArcCandidates(empty.astype(int), empty.astype(int), np.zeros((0, 3)), empty, empty)
    line, last, exit_tangent, error, sums = (np.concatenate(c) for c in zip(*rows))
    return ArcCandidates(line, last, exit_tangent, error, LAMBDA_DATA * sums + LAMBDA_LABEL + 1.0)


def _grow_arcs(points, weights, start, tangents, eps, min_radius):
    """Grow the G1 arcs from vertex ``start`` along each of ``tangents`` (T, 3)
    together, each until its first end with E > eps.  Yields (tangent index,
    (ends, exit tangents, errors, weighted interior distance sums)) of the usable arcs."""
    limit = len(points) - 1 - start
    active = np.arange(len(tangents))
    found = {t: [] for t in active}
    done, window = 0, FIRST_WINDOW
    while len(active) and done < limit:
        ahead = np.arange(done + 1, min(done + window, limit) + 1)
        ends = np.tile(start + ahead, len(active))
        arcs, valid = g1_arcs(points[start], np.repeat(tangents[active], len(ahead), 0),
                              points[ends])
        errors, dist = arc_errors(points, start, ends, arcs)
        # an end on the tangent line has no arc; it does not stop the growth
        errors = np.where(valid, errors, -1.0).reshape(len(active), len(ahead))
        failed = errors > eps
        keep = np.where(failed.any(axis=1), failed.argmax(axis=1), len(ahead))
        usable = (valid & (arcs.radius >= min_radius)).reshape(len(active), len(ahead))
        usable &= np.arange(len(ahead))[None, :] < keep[:, None]
        exit_tangent = arcs.tangent_at(arcs.sweep).reshape(len(active), len(ahead), 3)
        sums = (dist @ weights[start + 1:start + 1 + dist.shape[1]]).reshape(len(active), len(ahead))
        for row, tangent_index in enumerate(active):
            pick = np.nonzero(usable[row])[0]
            if len(pick):
                found[tangent_index].append((start + ahead[pick], exit_tangent[row, pick],
                                             errors[row, pick], sums[row, pick]))
        active = active[keep == len(ahead)]
        done, window = ahead[-1], window * 2
    for tangent_index, parts in found.items():
        if parts:
            yield tangent_index, tuple(np.concatenate(c) for c in zip(*parts))


# ------------------------------------------------------- exact selection (DP)

def _line_segment(points, first, last, error):
    direction = points[last] - points[first]
    length = float(np.linalg.norm(direction))
    direction = direction / length
    return Segment("line", int(first), int(last), points[first].copy(), points[last].copy(),
                   direction, direction, length, float(error))


def _arc_segment(points, before, last, machine):
    arcs, _ = g1_arcs(before.end, before.tangent_out, points[last][None])
    errors, _ = arc_errors(points, before.last, np.array([last]), arcs)
    radius, sweep = float(arcs.radius[0]), float(arcs.sweep[0])
    length = radius * sweep
    method = machine.arc_method(radius)
    strikes = strike_count(length, machine.strike_increment_mm) if method == "strike" else 0
    return Segment("arc", before.last, int(last), before.end.copy(), points[last].copy(),
                   before.tangent_out.copy(), arcs.tangent_at(arcs.sweep)[0], length,
                   float(errors[0]), radius=radius, centre=arcs.centre[0], axis=arcs.axis[0],
                   sweep_deg=math.degrees(sweep), method=method, strikes=strikes)


def dp_chain(points, machine, eps, spacing=None, progress=None):
    """The minimum-energy fabricable chain (module docstring), or WireWBError
    saying where along the wire no fabricable chain gets past."""
    started = time.perf_counter()
    n = len(points) - 1
    weights = vertex_weights(points, spacing)
    lines = line_candidates(points, weights, eps, machine.min_line_mm)
    arcs = arc_candidates(points, weights, lines, eps, machine.min_strike_radius_mm, progress)
    grown = time.perf_counter()
    cos_max = math.cos(math.radians(machine.max_bend_deg)) - 1e-12
    line_count = len(lines.first)
    line_value = np.full(line_count, np.inf)
    line_back = np.full(line_count, -1)
    line_bounds = np.searchsorted(lines.first, np.arange(n + 1))
    lines_by_end, line_end_bounds = _grouped(lines.last, n)
    arcs_by_end, arc_end_bounds = _grouped(arcs.last, n)

    def ending_at(vertex):
        """(energies, exit tangents, state ids) of the chains ending at a vertex;
        a state id is a line index, or line_count + an arc index.  Every state
        ending there starts earlier, so its energy is final."""
        into = lines_by_end[line_end_bounds[vertex]:line_end_bounds[vertex + 1]]
        arcs_in = arcs_by_end[arc_end_bounds[vertex]:arc_end_bounds[vertex + 1]]
        energy = np.concatenate([line_value[into], line_value[arcs.line[arcs_in]] + arcs.cost[arcs_in]])
        tangent = np.concatenate([lines.direction[into], arcs.exit_tangent[arcs_in]])
        state = np.concatenate([into, line_count + arcs_in])
        reached = np.isfinite(energy)
        return energy[reached], tangent[reached], state[reached]

    for vertex in range(n):
        out = np.arange(line_bounds[vertex], line_bounds[vertex + 1])
        if not len(out):
            continue
        if vertex == 0:
            line_value[out] = lines.cost[out]
            continue
        energy, tangent, state = ending_at(vertex)
        if not len(energy):
            continue
        allowed = tangent @ lines.direction[out].T >= cos_max   # bend within alpha_max
        total = np.where(allowed, energy[:, None], np.inf)
        best = np.argmin(total, axis=0)
        line_value[out] = total[best, np.arange(len(out))] + lines.cost[out]
        line_back[out] = state[best]
    energy, _, state = ending_at(n)
    if not len(energy):
        _raise_unreachable(points, lambda v: len(ending_at(v)[0]) > 0, machine, eps)
    chain = _backtrack(points, lines, arcs, line_back, int(state[np.argmin(energy)]), machine)
    finished = time.perf_counter()
    return Selection(chain, float(energy.min()) - 1.0,
                     {"candidates": grown - started, "selection": finished - grown})


def _grouped(ends, n):
    """Indices sorted by end vertex, and the bounds of each vertex's run."""
    order = np.argsort(ends, kind="stable")
    return order, np.searchsorted(ends[order], np.arange(n + 2))


def _backtrack(points, lines, arcs, line_back, state, machine):
    line_count = len(lines.first)
    picks = []   # (line index, arc end or None), last first
    while state >= 0:
        if state >= line_count:
            arc = state - line_count
            picks.append((int(arcs.line[arc]), int(arcs.last[arc])))
            state = int(line_back[arcs.line[arc]])
        else:
            picks.append((state, None))
            state = int(line_back[state])
    chain = []
    for line, arc_end in reversed(picks):
        chain.append(_line_segment(points, lines.first[line], lines.last[line], lines.error[line]))
        if arc_end is not None:
            chain.append(_arc_segment(points, chain[-1], arc_end, machine))
    return chain


def _raise_unreachable(points, is_reached, machine, eps):
    """Say where along the wire every fabricable chain gets stuck, and why."""
    reached = max([v for v in range(1, len(points)) if is_reached(v)] or [0])
    edges = np.diff(points, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    along = float(lengths[:reached].sum())
    ahead = reached + 1 + int(np.searchsorted(np.cumsum(lengths[reached:]), 2 * machine.min_line_mm))
    heading = edges / lengths[:, None]
    turns = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", heading[:-1], heading[1:]), -1, 1)))
    nearby = turns[max(reached - 1, 0):min(ahead, len(turns))]
    if nearby.size and nearby.max() > machine.max_bend_deg:
        why = ("the wire turns %.1f deg there, more than alpha_max %.3g deg of machine '%s'"
               % (nearby.max(), machine.max_bend_deg, machine.name))
    else:
        why = ("its detail there is too small or too curved for lines of at least L_min %.3g mm "
               "and G1 arcs" % machine.min_line_mm)
    where = points[reached]
    raise WireWBError(
        "no fabricable chain of lines and arcs stays within epsilon %.3g mm of the wire past "
        "%.1f of %.1f mm along it (at %.2f, %.2f, %.2f): %s; raise epsilon, scale the wire up "
        "or smooth it there" % (eps, along, float(lengths.sum()), where[0], where[1], where[2], why))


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
