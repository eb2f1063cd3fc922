"""Fit any wire with fabricable lines and arcs: the entry point of Tune-It section 4.

``fit_wire(points, closed, machine, eps, method)`` checks the input, splits
long edges (more break points), opens a closed wire in the middle of its
longest straight stretch (the wire is bent as one open piece whose ends meet
there, so that joint is never a machine bend), selects the chain
(segmentation.dp_chain, or the paper's two-step baseline; input with far
more vertices than its shape needs, such as a drawing scaled to metres, is
thinned there), measures the
fitting errors against every input point and writes the bend program
(bending_setting.bend_program).  The features, the GUI and the CLI call this.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import replay
from ..geometry.polyline import point_segment_distance
from ..progress import progress_part
from . import segmentation
from .bending_setting import (TANGENT_TOLERANCE_DEG, BendingMachine, Placement, bend_angles,
                              bend_program, violations)

METHODS = ("dp", "baseline")
CUSP_DEG = 179.0   # a turn sharper than this doubles the wire back on itself


@dataclass
class FitResult:
    segments: list                  # bending_setting.Segment, in wire order
    program: object                 # fabrication.bend_program.BendProgram
    placement: Placement            # program frame -> input frame
    max_error: float                # mm, both ways: input and edge-splitting points to the chain, and
                                    # each segment's E along the input edges it traverses (a strike-
                                    # bent arc's plus its polygon's gap: segmentation._arc_segments)
    mean_error: float               # mm, over the same points (Table 1's E_fit)
    energy: float                   # eq. (1)-style energy of the chain
    method: str
    eps: float
    machine: str
    max_edge: float                 # mm: input edges were split to at most this
    problems: list = field(default_factory=list)   # constraints broken (the baseline's)
    timings: dict = field(default_factory=dict)

    @property
    def counts(self):
        lines = sum(1 for s in self.segments if s.kind == "line")
        return {"segments": len(self.segments), "lines": lines, "arcs": len(self.segments) - lines}

    @property
    def feasible(self):
        return not self.problems

    @property
    def constrained_energy(self):
        """The energy with the fabrication constraints and epsilon as infinite
        costs, as inside the DP's recursion: what the DP minimizes exactly."""
        return self.energy if self.feasible else math.inf

    def bend_angles(self):
        return bend_angles(self.segments)

    def bend_points(self):
        """(position, unsigned bend angle in deg) of every joint the machine
        bends (the G1 joints from a line into its arc are not bends)."""
        return [(after.start, angle) for after, angle in zip(self.segments[1:], self.bend_angles())
                if angle > TANGENT_TOLERANCE_DEG]

    def summary(self):
        """One line with the statistics of Tune-It's Table 1, for reports."""
        counts = self.counts
        return ("%s fit on %s, epsilon %.3g mm: %d segments (%d lines, %d arcs, %d strike-bent), "
                "mean error %.3f mm, max %.3f mm, energy %.1f%s"
                % (self.method, self.machine, self.eps, counts["segments"], counts["lines"],
                   counts["arcs"], sum(1 for s in self.segments if s.method == "strike"),
                   self.mean_error, self.max_error, self.energy,
                   "" if self.feasible else "; NOT fabricable: %d problems" % len(self.problems)))

    def replay_deviation(self):
        """Largest distance (mm) between the segment end points of the chain and
        the step ends of its bend program replayed (bend_program.replay)."""
        traced = replay(self.program)
        ends = [traced.points[v] for v, step in zip(traced.vertices, self.program.steps)
                if step.op in ("feed", "arc")]
        chain_ends = np.array([s.end for s in self.segments])
        if len(ends) != len(chain_ends):
            return math.inf
        return float(np.abs(self.placement.to_world(np.array(ends)) - chain_ends).max())

    def to_json(self):
        """The JSON of the CLI contract (plus fit diagnostics)."""
        return {"segments": [s.to_json() for s in self.segments],
                "program": self.program.to_json(),
                "max_error": self.max_error, "mean_error": self.mean_error,
                "counts": self.counts,
                "method": self.method, "eps": self.eps, "machine": self.machine,
                "energy": self.energy, "fabricable": self.feasible, "problems": self.problems,
                "max_edge": self.max_edge,
                "placement": {"origin": [float(v) for v in self.placement.origin],
                              "rotation": self.placement.rotation.tolist()},
                "timings_s": self.timings}


def as_points(points):
    """(n, 3) float array from 2D or 3D points; WireWBError if malformed."""
    try:
        array = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise WireWBError("wire points must be numbers (x, y) or (x, y, z)") from None
    if array.ndim != 2 or array.shape[1] not in (2, 3):
        raise WireWBError("wire points must be a list of (x, y) or (x, y, z), got shape %s"
                          % (array.shape,))
    if not np.all(np.isfinite(array)):
        raise WireWBError("wire points contain NaN or infinite coordinates")
    if array.shape[1] == 2:
        array = np.column_stack([array, np.zeros(len(array))])
    return array


def check_wire(points, closed):
    """Reject what no fitting should paper over: too few points, repeated
    points (zero-length edges), a wire that doubles back (a cusp), a closed
    wire with all points on one line."""
    count = len(points)
    if count < (3 if closed else 2):
        raise WireWBError("a%s wire needs at least %d points, got %d"
                          % (" closed" if closed else "n open", 3 if closed else 2, count))
    ring = np.vstack([points, points[:1]]) if closed else points
    edges = np.diff(ring, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    scale = max(float(np.ptp(points, axis=0).max()), 1e-300)
    zero = np.nonzero(lengths <= 1e-9 * scale)[0]
    if zero.size:
        i = int(zero[0])
        raise WireWBError("points %d and %d repeat the same position (%.4g, %.4g, %.4g): a "
                          "zero-length edge; remove the repeated point"
                          % (i, (i + 1) % count, *points[i]))
    centred = points - points.mean(axis=0)
    if closed and np.linalg.svd(centred, compute_uv=False)[1] <= 1e-9 * scale * math.sqrt(count):
        raise WireWBError("the closed wire has all its points on one straight line: it has no "
                          "area to enclose; give it as an open wire")
    heading = edges / lengths[:, None]
    after = np.roll(heading, -1, axis=0) if closed else heading[1:]
    before = heading if closed else heading[:-1]
    turns = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", before, after), -1.0, 1.0)))
    cusps = np.flatnonzero(turns > CUSP_DEG)
    if cusps.size:
        vertex = (int(cusps[0]) + 1) % count
        raise WireWBError("the wire doubles back on itself at point %d (%.4g, %.4g, %.4g), "
                          "a cusp turning %.1f deg: no bend can make it; split the wire "
                          "there or round the tip" % (vertex, *points[vertex], turns[cusps[0]]))


def unbendable_corners(points, closed, machine, eps):
    """(vertex, turn in deg) of each vertex no chain makes within eps: it turns
    more than alpha_max, and even the shallowest cut of it, two bends with one
    L_min line between placed symmetrically about it, passes farther than eps
    from it: (L_min / 2) / tan(interior angle / 2) > eps (more bends round
    the corner wider).  A cusp's interior angle is 0: never within eps.
    Found from the vertex turns alone, before any fitting."""
    ring = np.vstack([points[-1:], points, points[:1]]) if closed else points
    edges = np.diff(ring, axis=0)
    heading = edges / np.linalg.norm(edges, axis=1)[:, None]
    turn = np.arccos(np.clip(np.einsum("ij,ij->i", heading[:-1], heading[1:]), -1.0, 1.0))
    with np.errstate(divide="ignore"):
        depth = machine.min_line_mm / 2.0 / np.tan((math.pi - turn) / 2.0)
    bad = np.nonzero((np.degrees(turn) > machine.max_bend_deg + 1e-9) & (depth > eps))[0]
    first = 0 if closed else 1
    return [(int(v) + first, float(np.degrees(turn[v]))) for v in bad]


@dataclass
class Piece:
    """A part of a wire between unbendable corners, fitted and bent on its own."""
    points: np.ndarray
    closed: bool
    first: int     # input index of its first point
    last: int      # input index of its last point


def split_at_corners(points, closed, machine, eps):
    """(pieces, corners): the wire cut at its unbendable corners
    (unbendable_corners), each piece ending on a corner; a closed wire with
    corners becomes open pieces from corner to corner around it."""
    machine = bending_machine(machine)
    points = as_points(points)
    corners = unbendable_corners(points, closed, machine, eps)
    count = len(points)
    if not corners:
        return [Piece(points, closed, 0, count - 1)], []
    cuts = [v for v, _ in corners]
    cuts = cuts + [cuts[0] + count] if closed else [0] + cuts + [count - 1]
    ring = np.vstack([points, points]) if closed else points
    return [Piece(ring[a:b + 1], False, a % count, b % count)
            for a, b in zip(cuts, cuts[1:])], corners


def corner_message(points, corners, machine):
    """What the first unbendable corner is and where, for a refusal or a split report."""
    vertex, turn = corners[0]
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return ("the wire turns %.1f deg at point %d (%.4g, %.4g, %.4g), %.1f of %.1f mm along it, "
            "more than alpha_max %.4g deg of machine '%s' (the largest bend it leaves in the wire, "
            "after springback)"
            % (turn, vertex, *points[vertex], float(lengths[:vertex].sum()), float(lengths.sum()),
               machine.max_bend_deg, machine.name))


def open_in_longest_line(points, eps, spacing=None):
    """A closed wire as an open vertex sequence p_0 .. p_n = p_0.

    The wire is bent as one open piece whose two ends meet at p_0, so p_0 is
    the one joint no bend makes.  It is put in the middle of the longest
    stretch that a single line between break points (the vertices
    segmentation.thinned keeps at ``spacing``, the line within eps less the
    thinning gap; every vertex when None) fits within eps: the chain can
    then start and end with a line, and the ends meet straight.  (An exact
    closed optimum would rerun the selection from every start.  Measured on
    the bunny and squiggle curves at 200 points and 2 m: energy within 0.4 %
    of the best of 8 random starts, of which 3 and 3 admitted no fabricable
    chain at all.)  Returns (vertices, start).
    """
    count = len(points)
    ring = np.vstack([points, points, points[:1]])
    keep, gap = segmentation.thinned(ring, segmentation.THIN_MM, spacing) if spacing \
        else (np.arange(len(ring)), 0.0)
    thin = ring[keep]
    starts = np.nonzero(keep < count)[0]
    # every chord within eps from each start, to the first that is not (segmentation.forward_chords)
    first, last = segmentation.forward_chords(thin, np.zeros(len(thin)), np.arange(len(thin)),
                                              eps - gap, 0.0, limit=starts[-1] + 1)[:2]
    first, last = first[keep[last] <= keep[first] + count], last[keep[last] <= keep[first] + count]
    reach = keep[starts] + 1
    np.maximum.at(reach, first, keep[last])
    lengths = np.linalg.norm(ring[reach] - ring[keep[starts]], axis=1)
    best = int(np.argmax(lengths))   # the first of the longest
    start = (int(keep[starts[best]]) + int(reach[best])) // 2 % count
    order = np.r_[np.arange(start, count), np.arange(start + 1)]
    return points[order], start


def subdivided(points, closed, max_edge):
    """The polyline with every edge longer than max_edge split evenly: the new
    points lie on the input, and give the selection break points inside long
    input edges."""
    ring = np.vstack([points, points[:1]]) if closed else points
    edges = np.diff(ring, axis=0)
    pieces = np.maximum(1, np.ceil(np.linalg.norm(edges, axis=1) / max_edge).astype(int))
    edge = np.repeat(np.arange(len(edges)), pieces)                      # the edge of each new point
    step = np.arange(len(edge)) - np.repeat(np.cumsum(pieces) - pieces, pieces)   # its place on the edge
    parts = ring[edge] + edges[edge] * (step / pieces[edge])[:, None]
    return parts if closed else np.vstack([parts, ring[-1:]])


def chain_distances(points, chain, machine=None):
    """Distance of each point to the nearest point of the fitted chain; with
    a machine, strike-bent arcs count as the polygon it makes of them
    (strike_polygon)."""
    best = np.full(len(points), np.inf)
    lines = [s for s in chain if s.kind == "line"]
    if lines:
        starts = np.array([s.start for s in lines])
        ends = np.array([s.end for s in lines])
        best = np.minimum(best, point_segment_distance(points, starts, ends))
    circular = []
    for seg in (s for s in chain if s.kind == "arc"):
        if machine is not None and seg.method == "strike":
            corners = strike_polygon(seg)
            best = np.minimum(best, point_segment_distance(points, corners[:-1], corners[1:]))
        else:
            circular.append(seg)
    per_call = max(1, segmentation.CAP // len(points))   # arcs at once: (arcs, points) matrices of CAP values
    for low in range(0, len(circular), per_call):
        arcs, _ = segmentation.g1_arcs(*(np.array([getattr(s, name) for s in circular[low:low + per_call]])
                                         for name in ("start", "tangent_in", "end")))
        best = np.minimum(best, arcs.distance(points).min(axis=0))
    return best


def strike_polygon(seg):
    """Corners of the polygon strike bending makes of an arc segment: its
    strikes bend between tangent chords (exporters.common.arc_pieces), so
    the polygon starts and ends on the arc, tangent to it."""
    theta = math.radians(seg.sweep_deg) / seg.strikes
    inward = (seg.centre - seg.start) / seg.radius
    chord = 2.0 * seg.radius * math.tan(theta / 2.0)
    corners = [seg.start]
    for k in range(seg.strikes):
        heading = math.cos(k * theta) * seg.tangent_in + math.sin(k * theta) * inward
        corners.append(corners[-1] + heading * (chord / 2.0 if k == 0 else chord))
    return np.vstack(corners + [seg.end])


def bending_machine(machine):
    """A BendingMachine from a profile name, a profiles.Machine or itself."""
    if isinstance(machine, str):
        from ..profiles import load_machine
        machine = load_machine(machine)
    if not isinstance(machine, BendingMachine):
        machine = BendingMachine.from_profile(machine)
    return machine


def fit_pieces(points, closed=False, machine="tuneit-desktop", eps=0.6, split=True, **options):
    """Fit a wire as the pieces between its unbendable corners (split_at_corners),
    each with its own bend program: [(Piece, FitResult)] and the corners.
    ``split`` False fits it whole (fit_wire refuses such corners).  ``options``
    go to fit_wire; the name of each piece gets its number."""
    machine = bending_machine(machine)
    if not split:
        return [(Piece(as_points(points), closed, 0, len(points) - 1),
                 fit_wire(points, closed, machine, eps, **options))], []
    pieces, corners = split_at_corners(points, closed, machine, eps)
    name = options.pop("name", "")
    progress = options.pop("progress", None)
    fitted = []
    for number, piece in enumerate(pieces):
        label = "%s piece %d of %d" % (name, number + 1, len(pieces)) if len(pieces) > 1 else name
        try:
            fitted.append((piece, fit_wire(piece.points, piece.closed, machine, eps, name=label.strip(),
                                           progress=progress_part(progress, number / len(pieces),
                                                                  (number + 1) / len(pieces)),
                                           **options)))
        except segmentation.FitCancelled:
            raise
        except WireWBError as exc:
            if len(pieces) == 1:
                raise
            raise WireWBError("piece %d of %d (points %d to %d): %s"
                              % (number + 1, len(pieces), piece.first, piece.last, exc)) from None
    return fitted, corners


def fit_wire(points, closed=False, machine="tuneit-desktop", eps=0.6, method="dp",
             material="steel-3mm", diameter=3.0, name="", max_edge=None, progress=None):
    """Fit a wire (points in mm) with a fabricable chain; see the module docstring.

    ``machine`` is a profile name, a profiles.Machine or a BendingMachine.
    Break points are input points and points splitting the input edges longer
    than ``max_edge`` mm.  By default edges are split to L_min / 2, and when
    no fabricable chain has its break points there (a tight detail whose
    lines would need lengths between them) the DP runs again on edges split to
    L_min / 4, breaking first where the first DP did, and at every point around
    where it got stuck (segmentation.dp_chain's ``stuck``), then refined around
    the joints.  The errors are measured on all these points, which lie on the
    input wire and include its vertices.
    ``progress(fraction)`` is called as the candidates grow; returning False
    cancels the fit (WireWBError "fitting cancelled").
    Raises WireWBError for bad input or when no fabricable chain meets eps.
    """
    machine = bending_machine(machine)
    if method not in METHODS:
        raise WireWBError("unknown fitting method '%s': use %s" % (method, " or ".join(METHODS)))
    if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps > 0):
        raise WireWBError("epsilon must be a positive number of mm, got %r" % (eps,))
    points = as_points(points)
    check_wire(points, closed)
    corners = unbendable_corners(points, closed, machine, eps)
    if corners:
        raise WireWBError("%s: no bend makes it; split the wire there (wirewb fit and the "
                          "workbench do unless told not to) or round it"
                          % corner_message(points, corners, machine))
    spacing = machine.min_line_mm   # data term per L_min of wire (segmentation docstring)
    levels = [max_edge] if max_edge else [machine.min_line_mm / 2.0, machine.min_line_mm / 4.0]
    select = segmentation.dp_chain if method == "dp" else segmentation.baseline_chain
    attempts = [(limit, breaks) for limit in levels
                for breaks in ((limit, None) if method == "dp" else (None,))]
    stuck = None
    thin = method == "dp" and segmentation.oversampled(points, levels[0])
    for edge_limit, break_spacing in attempts:
        dense = subdivided(points, closed, edge_limit)
        if break_spacing is None and method == "dp" and \
                len(segmentation.break_points(dense, edge_limit)) == len(dense):
            continue   # the attempt with fewer breaks already had every vertex
        vertices = open_in_longest_line(dense, eps, break_spacing)[0] if closed else dense
        # a coarser level may give up where its breaks get stuck: the finer one follows
        options = {"break_spacing": break_spacing, "exhaustive": edge_limit == levels[-1], "stuck": stuck,
                   "oversampled": thin} if method == "dp" else {}
        try:
            selection = select(vertices, machine, float(eps), spacing, progress, **options)
            break
        except segmentation.FitCancelled:
            raise
        except WireWBError as exc:
            failure = exc
            if isinstance(exc, segmentation.Unreachable) and break_spacing:
                stuck = (break_spacing, vertices[exc.vertex])   # the finer level starts from these breaks
    else:
        raise failure
    chain = selection.chain
    errors = chain_distances(dense, chain, machine)
    # an arc may be farther from the input between its points than at them: its E says how far
    largest = max(float(errors.max()), max(seg.error for seg in chain))
    program, placement = bend_program(chain, machine, material, diameter, name)
    return FitResult(chain, program, placement, largest, float(errors.mean()),
                     selection.energy, method, float(eps), machine.name, edge_limit,
                     violations(chain, machine, eps), dict(selection.timings))
