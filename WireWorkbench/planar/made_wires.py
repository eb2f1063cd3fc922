"""From a layering to wires that hold: target shapes, preload, rest shapes, verdict.

The stages after the layering (Miguel et al. 2016, sections 4.3 and 4.4), in order:

1. Target shape of every wire (target_shape.py) from the input contours, with
   the desired bisector of the chosen configuration at every active crossing
   and the contact angle the layering assumed there.  Two active crossings
   with no room for a bend point between them: one of them is made inactive,
   as the paper does (``inactivated`` says which and why).
2. The contact model of the target shapes from the edges incident to each
   crossing point (contact.incident_model): the pyramids these wires really
   have.
3. Preload (forces.py, eqs (6)-(8)) with t_max = torque fraction x the
   material's plastic limit, walked from each wire's cut (``default_cuts``:
   tied stretches tried); then, among the preloads near eq. (6)'s optimum, the
   one that holds most (``forces.hold_most``; timed apart as "gravity": the
   paper has no such stage).
4. Rest shapes (rest_shape.py, eqs (9)-(12)), each checked forward.  When a
   rest angle exceeds the machine's alpha_max, the target shapes are solved
   again with alpha_max lowered by the excess (section 4.3), at most
   MAX_ANGLE_ROUNDS times.
   A rest shape that runs into itself (rest_shape.self_clearance) from a default
   cut is repaired by moving the cut (``repaired_rest``) before it is refused.
5. Capacity (load_capacity.py): every assembly step re-tested with the
   pyramids of stage 2 (the single LP and the paper's basis test), the rigid
   margin and the gravity factor under the preload; the verdict.
"""
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..geometry.structure import Contour, Crossing, Structure
from ..geometry.vectors import diagonal
from ..fabrication.fabricable import fabricable, largest_kept_bend
from ..geometry import polyline
from ..units import mm_to_m
from . import contact, forces as forces_of, load_capacity, rest_shape, target_shape
from .stability import stable_by_basis, stable_by_single_lp

MAX_ANGLE_ROUNDS = 3
CUT_TIE_SHARE = 0.02     # stretches this close to the longest are all tried for the default cut
MAX_CUT_CANDIDATES = 6   # per wire, the first along it
CUT_PASSES = 3           # over the wires with tied cuts
CUT_GAIN = 1e-3          # a tried cut is kept when it raises the optimum of eq. (6) by this share
ANGLE_MARGIN_DEG = 1.0


@dataclass
class WiresResult:
    stable: bool
    reasons: list                # why not, one line each
    shapes: dict                 # contour id -> TargetShape
    rests: dict                  # contour id -> RestShape
    target_structure: Structure  # the target polylines, active crossings as vertices
    crossing_index: list         # target-structure crossing -> input crossing index
    signs: list                  # per input crossing, after inactivations
    model: object                # incident ContactModel of the target structure
    force: object                # forces.ForceResult (keys: target-structure crossing index)
    capacity: object             # load_capacity.Capacity
    steps: list                  # per assembly step: stable (single LP), stable (basis)
    forward_errors: dict         # contour id -> mm
    inactivated: list = field(default_factory=list)
    max_bend_deg: float = 0.0    # alpha_max the target shapes were solved with
    timings: dict = field(default_factory=dict)
    t_max: float = 0.0
    target_signs: object = None  # per target-structure crossing, in the target model's orientation
    repairs: dict = field(default_factory=dict)  # contour id -> how its self-crossing rest shape was repaired
    given_cuts: frozenset = frozenset()          # contour ids whose cut the user set (never moved)


def _signs(layering_result):
    return [contact.SIGN_OF_CONFIGURATION[d.configuration] for d in layering_result.crossings]


def wire_problems(structure, window_model, signs, machine, friction, max_bend_deg, spacing=None):
    """Per contour id, the WireProblem of eq. (3)."""
    specs = {c.id: [] for c in structure.contours}
    for index, (crossing, sign) in enumerate(zip(window_model.crossings, signs)):
        desired = crossing.desired_bisectors(contact.CONFIGURATION_OF_SIGN[int(sign)]) if sign else (None, None)
        for side, contour_id, h in zip(crossing.sides, crossing.contours, desired):
            specs[contour_id].append(target_shape.CrossingSpec(
                index, side.vertex, np.asarray(structure.crossings[index].point, dtype=float),
                h, side.contact_angle))
    return {c.id: target_shape.WireProblem(
        c.id, np.asarray(c.points, dtype=float), c.closed, target_shape.Frame.of_plane(c.plane),
        specs[c.id], fabricable(machine).min_line_mm, math.radians(max_bend_deg), friction, spacing or 0.0)
        for c in structure.contours}


def _inactivate_blocked(problems, signs, window_model):
    """Make one crossing of every blocked pair inactive; [(crossing, reason)]."""
    changes = []
    while True:
        blocked = [(cid, pair) for cid, problem in problems.items()
                   for pair in target_shape.blocked_crossings(problem)]
        if not blocked:
            return changes
        contour_id, (a, b, length) = blocked[0]
        # the one the layering liked less (larger e_c) goes
        drop = max((a, b), key=lambda k: window_model.crossings[k].deviation(
            contact.CONFIGURATION_OF_SIGN[int(signs[k])]))
        problem = problems[contour_id]
        _drop_crossing(problems, signs, drop, "crossings %d and %d are %.1f mm apart on contour %d, less "
                       "than two %.1f mm feeds: no bend point fits between them; made %d inactive (scale "
                       "the model by %.2f to keep both)"
                       % (a, b, length, contour_id, problem.min_edge, drop,
                          target_shape.scale_to_free([(a, b, length)], problem.min_edge)), changes)


def _report(progress, fraction, message):
    if progress is not None and not progress(fraction, message):
        raise WireWBError("making the wires was cancelled; nothing was changed")


def _preload_checkpoint(progress):
    """Called before every LP of the preload and the gravity cases: reports progress (the LP
    count, which has no known end; the fraction creeps from 0.85 towards 0.9) and raises when
    the user stops."""
    count = [0]

    def checkpoint():
        count[0] += 1
        _report(progress, 0.9 - 0.05 / (1.0 + 0.02 * count[0]),
                "preload of the contacts (LP %d)" % count[0])
    return checkpoint


def _drop_crossing(problems, signs, crossing, reason, inactivated):
    signs[crossing] = 0
    inactivated.append({"crossing": int(crossing), "reason": reason})
    for problem in problems.values():
        for spec in problem.crossings:
            if spec.index == crossing:
                spec.bisector = None


def crowded_first(problems):
    """Contour ids, the wires with the most active crossings per millimetre first: those are
    the ones whose contact constraints fail, and a crossing made inactive re-solves the wires
    through it that are already solved, so solving the likely failures first solves the
    others once (the same drops where no two failing wires share a crossing)."""
    def crowding(cid):
        problem = problems[cid]
        return -len(problem.active) / max(polyline.length(problem.points, problem.closed), 1e-9)
    return sorted(problems, key=crowding)


def _target_shapes(problems, signs, inactivated, progress):
    """TargetShape per contour; a wire with no feasible shape has its most blocking crossing
    made inactive and every wire is solved again (the paper: try inactive crossings).
    Solved in ``crowded_first`` order; returned in the problems' order.  A wire solved again
    starts from its last solve's stretches that the dropped crossing does not end
    (``target_shape.optimize``'s memory)."""
    shapes, fraction = {}, 0.0
    memories = {cid: {} for cid in problems}
    while True:
        try:
            for cid in crowded_first(problems):
                if cid in shapes:
                    continue
                fraction = max(fraction, 0.8 * len(shapes) / max(len(problems), 1))   # never goes back
                _report(progress, fraction, "target shape of contour %d" % cid)
                shapes[cid] = target_shape.optimize(problems[cid], memory=memories[cid])
            return {cid: shapes[cid] for cid in problems}
        except target_shape.InfeasibleShape as exc:
            if exc.crossing is None:
                raise
            _drop_crossing(problems, signs, exc.crossing, "%s: made crossing %d inactive"
                           % (exc, exc.crossing), inactivated)
            for cid, problem in problems.items():     # only the wires through it change
                if any(spec.index == exc.crossing for spec in problem.crossings):
                    shapes.pop(cid, None)


def target_structure(structure, shapes, signs):
    """Structure of the target polylines; only active crossings, as vertices of both."""
    contours = [Contour(c.id, c.plane, shapes[c.id].points, c.closed, c.name) for c in structure.contours]
    crossings, index = [], []
    for k, (crossing, sign) in enumerate(zip(structure.crossings, signs)):
        if sign:
            a, b = crossing.contours
            crossings.append(Crossing(crossing.contours, np.asarray(crossing.point, dtype=float),
                                      (shapes[a].vertex_of_crossing[k], shapes[b].vertex_of_crossing[k])))
            index.append(k)
    return Structure(contours, crossings, list(structure.touches)), index


def _target_signs(model, window_model, index, signs):
    """The input signs in the target model's orientation of each crossing line."""
    return np.array([signs[k] * (1 if np.dot(model.crossings[t].line, window_model.crossings[k].line) > 0
                                 else -1) for t, k in enumerate(index)], dtype=int)


def step_answers(model, signs, order_positions):
    """Per assembly step: (stable by the single LP, stable by the paper's basis test)."""
    steps = []
    for count in range(2, len(order_positions) + 1):
        wires = order_positions[:count]
        forces_only = count == 2
        matrix = model.matrix(signs, wires, forces_only, realized=False)
        steps.append({"wires": [model.contour_ids[w] for w in wires], "forces_only": forces_only,
                      "single_lp": bool(stable_by_single_lp(matrix, count, forces_only).stable),
                      "basis": bool(stable_by_basis(matrix, count, forces_only).stable)})
    return steps


def _crossing_vertices(structure, contour_id):
    """{target crossing index: vertex} of one contour."""
    return {t: int(crossing.vertices[side]) for t, crossing in enumerate(structure.crossings)
            for side in (0, 1) if crossing.contours[side] == contour_id}


def walks_and_cuts(structure, cuts):
    """Per contour: (cut vertex, walked 3D points, {target crossing index: walk index},
    {target crossing index: vertex}, walked vertices)."""
    out = {}
    for contour in structure.contours:
        vertices = _crossing_vertices(structure, contour.id)
        points = np.asarray(contour.points, dtype=float)
        cut = cuts.get(contour.id) if contour.closed else None
        if contour.closed and cut is None:
            frame = target_shape.Frame.of_plane(contour.plane)
            cut = rest_shape.default_cut(frame.to_2d(points), True, set(vertices.values()))
        if cut is not None and cut in vertices.values():
            raise WireWBError("contour %d: the cut may not be at a crossing" % contour.id)
        order = rest_shape.walk(points, contour.closed, cut)
        position = {int(v): i for i, v in enumerate(order[:-1] if contour.closed else order)}
        out[contour.id] = (cut, points[order], {t: position[v] for t, v in vertices.items()}, vertices, order)
    return out


def _preload_problem(model, target_signs, targets, cuts, order, t_max, size):
    """(walks, ForceProblem) for the given cuts."""
    walks = walks_and_cuts(targets, cuts)
    return walks, forces_of.problem_from(model, target_signs, [walks[cid][1:3] for cid in model.contour_ids],
                                         order, t_max, size, [walks[cid][4] for cid in model.contour_ids])


def default_cuts(model, target_signs, targets, cuts, order, t_max, size, checkpoint=None):
    """The given cuts plus the default of every other closed wire: the middle of its longest
    stretch.  The cut decides where the bending moments along a wire start, so it bounds the
    preload; where stretches tie within CUT_TIE_SHARE (a symmetric wire) a choice among them
    would be arbitrary, and it changes the gravity factor (1.8 against 3.3 on the 400 mm test
    sphere, from two starts of the target shapes that differ by 2e-4 mm).  So each tied middle
    is tried, wire by wire (passes until none gains), and the one with the largest optimum of
    eq. (6) (the paper's own objective, which has one optimal value) is kept.  Each trial starts
    from the cutting planes of the best cuts so far (forces.CutSet: valid whatever the cut), so
    it takes a few LPs instead of a dozen.  Returns the cuts and the cutting planes of their
    preload LPs (None when nothing was tried), which the preload solved again for those cuts
    starts from."""
    cuts, choices = dict(cuts), {}
    for contour in targets.contours:
        if contour.id in cuts or not contour.closed:
            continue
        frame = target_shape.Frame.of_plane(contour.plane)
        choices[contour.id] = rest_shape.cut_candidates(
            frame.to_2d(contour.points), True, set(_crossing_vertices(targets, contour.id).values()),
            CUT_TIE_SHARE)[:MAX_CUT_CANDIDATES]
        cuts[contour.id] = choices[contour.id][0]
    tied = {cid: vertices for cid, vertices in choices.items() if len(vertices) > 1}
    if not tied:
        return cuts, None
    planes = {}                                # cuts tried -> the cutting planes their LPs found

    def objective(trial, start=None):
        result = forces_of.optimize_forces(_preload_problem(model, target_signs, targets, trial, order,
                                                            t_max, size)[1], checkpoint=checkpoint,
                                           known_cuts=start)
        planes[tuple(sorted(trial.items()))] = result.cuts
        return result.objective
    best = objective(cuts)
    for _ in range(CUT_PASSES):               # coordinate ascent, one wire's cut at a time
        improved = False
        for cid, vertices in tied.items():
            for vertex in vertices:
                if vertex == cuts[cid]:
                    continue
                trial = {**cuts, cid: vertex}
                value = objective(trial, planes[tuple(sorted(cuts.items()))])
                if value > best * (1.0 + CUT_GAIN):
                    best, cuts, improved = value, trial, True
        if not improved:
            break
    return cuts, planes[tuple(sorted(cuts.items()))]


def build_wires(structure, layering_result, material, machine, friction, window_mm,
                torque_fraction=forces_of.DEFAULT_TORQUE_FRACTION, cut_arclengths=None,
                spacing=None, progress=None):
    """The WiresResult of a layered structure (see the module doc).

    structure: the input contours (the layering's input, not its realized wires);
    cut_arclengths: {contour id: arc length mm from the target polyline's vertex 0}.
    """
    if not layering_result.assembly_order:
        raise WireWBError("the layering found no stable assembly order, so no wire can be made; "
                          "follow its advice first")
    if not 0 < torque_fraction <= 1:
        raise WireWBError("--torque-fraction must be in (0, 1], got %g" % torque_fraction)
    timings = {}
    start = time.perf_counter()
    window_model = contact.contact_model(structure, friction, window_mm)
    signs = _signs(layering_result)
    limit = largest_kept_bend(machine)      # section 5.1: springback makes it smaller than the head's
    max_bend = limit
    inactivated = []
    for _ in range(MAX_ANGLE_ROUNDS):
        problems = wire_problems(structure, window_model, signs, machine, friction, max_bend, spacing)
        inactivated += _inactivate_blocked(problems, signs, window_model)
        shapes = _target_shapes(problems, signs, inactivated, progress)
        if not any(signs):
            raise WireWBError("no crossing is left active, so the wires cannot hold each other: %s"
                              % "; ".join(change["reason"] for change in inactivated[:3]))
        timings["shape"] = timings.get("shape", 0.0) + time.perf_counter() - start
        start = time.perf_counter()
        targets, index = target_structure(structure, shapes, signs)
        model = contact.incident_model(targets, friction)
        target_signs = _target_signs(model, window_model, index, signs)
        position = {cid: k for k, cid in enumerate(model.contour_ids)}
        order = [position[c] for c in layering_result.assembly_order]
        cuts = {}
        for cid, length in (cut_arclengths or {}).items():
            if cid not in shapes:
                raise WireWBError("--cut names contour %d, which is not among the wires %s"
                                  % (cid, sorted(shapes)))
            shape = shapes[cid]
            cuts[cid] = rest_shape.cut_at_arclength(shape.points2d, shape.closed,
                                                    set(shape.vertex_of_crossing.values()), length)
        size = diagonal(np.vstack([c.points for c in targets.contours]))
        t_max = torque_fraction * material.max_torque_Nm
        checkpoint = _preload_checkpoint(progress)
        cuts, planes = default_cuts(model, target_signs, targets, cuts, order, t_max, size, checkpoint)
        walks, problem = _preload_problem(model, target_signs, targets, cuts, order, t_max, size)
        optimum = forces_of.optimize_forces(problem, checkpoint, planes)
        timings["forces"] = timings.get("forces", 0.0) + time.perf_counter() - start
        start = time.perf_counter()
        matrix = problem.matrix
        cases = load_capacity.gravity_cases(matrix, problem.crossing_of_column, problem.normals,
                                            problem.wire_of_crossing, targets, material, model.reference,
                                            checkpoint=checkpoint)
        force = forces_of.hold_most(problem, optimum, cases)
        timings["gravity"] = timings.get("gravity", 0.0) + time.perf_counter() - start
        start = time.perf_counter()
        _report(progress, 0.9, "rest shapes")
        rests, forward, repairs = {}, {}, {}
        for position, cid in enumerate(model.contour_ids):
            shape, (cut, _, _, vertices, _) = shapes[cid], walks[cid]
            sign_of_side = {t: (1.0 if targets.crossings[t].contours[0] == cid else -1.0) for t in vertices}
            forces3d = {t: sign_of_side[t] * force.forces[t] for t in vertices if t in force.forces}
            forces2d = {t: shape.frame.direction_2d(f) for t, f in forces3d.items()}
            rests[cid] = rest_shape.rest_shape(cid, shape.points2d, shape.closed, cut, vertices,
                                               forces2d, material.bending_stiffness_Nm2)
            if cid not in (cut_arclengths or {}):       # the user's own cut stays where it was put
                repaired = repaired_rest(shape, rests[cid], vertices, forces3d, material, t_max)
                if repaired is not None:
                    rests[cid], repairs[cid], force.max_torque[position] = repaired
            forward[cid] = rest_shape.forward_check(rests[cid], forces2d, material.bending_stiffness_Nm2)
        timings["rest"] = timings.get("rest", 0.0) + time.perf_counter() - start
        start = time.perf_counter()
        worst = max(r.max_rest_angle_deg for r in rests.values())
        if worst <= limit + 1e-9:
            break
        max_bend -= worst - limit + ANGLE_MARGIN_DEG
        if max_bend <= 2 * math.degrees(math.atan(friction)):
            raise WireWBError("rest angles reach %.1f deg, beyond the machine's %.1f deg, and lowering "
                              "alpha_max leaves no room for the contacts; lower --torque-fraction or "
                              "use a machine that bends further" % (worst, limit))
    else:
        raise WireWBError("rest angles still reach %.1f deg after %d rounds with a lower alpha_max "
                          "(machine: %.1f deg); lower --torque-fraction" % (worst, MAX_ANGLE_ROUNDS, limit))
    _report(progress, 0.95, "gravity factor and margin")
    steps = step_answers(model, target_signs, order)        # the last round's target shapes
    capacity = load_capacity.capacity(matrix, cases, force.coefficients, len(targets.contours),
                                      mm_to_m(size))
    if capacity.worst_held_wire is not None:
        capacity.worst_held_wire = model.contour_ids[capacity.worst_held_wire]
    timings["capacity"] = time.perf_counter() - start
    reasons = verdict_reasons(steps, capacity)
    return WiresResult(not reasons, reasons, shapes, rests, targets, index, list(signs), model, force,
                       capacity, steps, forward, inactivated, max_bend, timings, t_max, target_signs, repairs,
                       frozenset(cut_arclengths or {}))


def _walk_moment(points_mm, cut, vertices, forces3d):
    """max |t_v| (N.m) along a closed wire walked from `cut` under the given crossing forces
    (section 4.4, as forces.torque_operator)."""
    order = rest_shape.walk(points_mm, True, cut)
    walked = mm_to_m(np.asarray(points_mm, dtype=float)[order])
    position = {int(v): i for i, v in enumerate(order[:-1])}
    moments = np.zeros_like(walked)
    for t, f in forces3d.items():
        k = position[vertices[t]]
        moments[:k] += np.cross(walked[:k] - walked[k], f)
    return float(np.linalg.norm(moments, axis=1).max(initial=0.0))


def repaired_rest(shape, rest, vertices, forces3d, material, t_max):
    """(RestShape, note, max |t_v|) of a closed wire whose rest shape runs into itself, its cut
    moved to the nearest vertex from which the rest shape clears itself; None when it does not
    run into itself or no cut helps (it is then refused).

    First the other vertices of the same stretch between two crossings: walked from any of
    them, every vertex has the same crossings after it (the wire's contact forces add up to
    zero), so the moments t_v, eq. (6) and its preload are exactly those solved, and only the
    rest shape's ends move.  Then the vertices of the other stretches where the preload keeps
    every |t_v| within t_max: the same forces, still feasible for eq. (6) walked from there
    (not re-optimized), so the gravity factor and margin stand as computed."""
    clearance, _ = rest_shape.self_clearance(rest, material.diameter_mm)
    if clearance >= 0 or not shape.closed:
        return None
    points = shape.points2d
    m = len(points)
    lengths = np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)
    arc = polyline.arc_lengths(points)
    along = np.abs(arc - arc[rest.cut])
    along = np.minimum(along, lengths.sum() - along)
    anchors = np.array(sorted(vertices.values()))
    stretch = np.searchsorted(anchors, np.arange(m)) % max(len(anchors), 1)   # vertices after the same crossing
    free = [v for v in np.argsort(along, kind="stable") if v not in set(anchors.tolist()) and v != rest.cut]
    same = [v for v in free if stretch[v] == stretch[rest.cut]]
    others = [v for v in free if stretch[v] != stretch[rest.cut]]
    base_moment = _walk_moment(shape.points, rest.cut, vertices, forces3d)
    tried = 0
    for candidates, kind in ((same, "same stretch"), (others, "another stretch")):
        for cut in candidates:
            moment = base_moment if kind == "same stretch" else _walk_moment(shape.points, cut, vertices, forces3d)
            if moment > t_max * (1.0 + forces_of.CUT_TOLERANCE):
                continue
            tried += 1
            forces2d = {t: shape.frame.direction_2d(f) for t, f in forces3d.items()}
            moved = rest_shape.rest_shape(rest.contour_id, points, True, int(cut), vertices, forces2d,
                                          material.bending_stiffness_Nm2)
            now, _ = rest_shape.self_clearance(moved, material.diameter_mm)
            if now >= 0:
                return moved, ("contour %d: its rest shape ran into itself from the cut at %.1f mm (%.1f mm "
                               "closer than a wire diameter); cut moved to %.1f mm (%s, %d cut(s) tried), "
                               "where it clears itself by %.1f mm" % (
                                   rest.contour_id, arc[rest.cut], -clearance, arc[cut], kind, tried, now)), moment
    return None


def verdict_reasons(steps, capacity):
    reasons = []
    for step in steps:
        if not (step["single_lp"] and step["basis"]):
            reasons.append("assembly step with contours %s is not held by the contact pyramids of the "
                           "target shapes (edges incident to the crossings)" % step["wires"])
    if not capacity.margin <= load_capacity.MARGIN_LIMIT:
        reasons.append("rigid margin %.3g: the contact forces must be more than %g times the load "
                       "(a free motion in practice)" % (capacity.margin, load_capacity.MARGIN_LIMIT))
    if capacity.gravity_factor < load_capacity.GRAVITY_THRESHOLD:
        reasons.append("gravity factor %.2f: with the preload the structure holds less than its own "
                       "weight in its worst orientation (held by contour %s); raise --torque-fraction "
                       "or choose other planes" % (max(0.0, capacity.gravity_factor), capacity.worst_held_wire))
    return reasons


def _finite_or_none(value):
    return float(value) if math.isfinite(value) else None


def wire_entries(result, material):
    """report.json "wires": one entry per wire, rest and target walked from the cut."""
    entries = []
    for cid in result.model.contour_ids:
        shape, rest = result.shapes[cid], result.rests[cid]
        position = result.model.contour_ids.index(cid)
        target3d = shape.frame.to_3d(rest.target)
        for t, walk_index in rest.crossing_walk.items():      # crossing points exactly x_c
            target3d[walk_index] = result.target_structure.crossings[t].point
        if shape.closed:
            target3d[-1] = target3d[0]
        arc = polyline.arc_lengths(shape.points2d)
        clearance, where = rest_shape.self_clearance(rest, material.diameter_mm)
        entries.append({
            "id": cid, "closed": bool(shape.closed), "length": float(rest.lengths.sum()),
            "bends": int(np.count_nonzero(np.abs(rest.rest_turns) > 1e-9)),
            "max_deviation": shape.max_deviation, "max_rest_angle": rest.max_rest_angle_deg,
            "max_torque_ratio": result.force.max_torque[position] / material.max_torque_Nm,
            "cut_gap": rest.cut_gap,
            "cut": None if rest.cut is None else {"vertex": int(rest.cut), "arclength": float(arc[rest.cut]),
                                                  "given": cid in result.given_cuts},
            "forward_error": result.forward_errors[cid],
            "active_bends": [int(np.flatnonzero(rest.walk == v)[0]) for v in shape.active_bends],
            "active_contacts": [{"crossing": k, "edge": side}
                                for k, side in shape.active_contacts],
            "target": target3d.tolist(), "rest": rest.rest.tolist(),
            "self_clearance": _finite_or_none(clearance), "refused": self_crossing_refusal(cid, clearance, where),
            "repaired": result.repairs.get(cid)})
    return entries


def self_crossing_refusal(contour_id, clearance, where):
    """Why a wire whose rest shape runs into itself (rest_shape.self_clearance below 0) is not
    made, or None.  Its bend program would make the wire pass through itself."""
    if clearance >= 0:
        return None
    return ("contour %d: its rest shape runs into itself (at %.1f mm and %.1f mm from the cut, %.1f mm "
            "closer than a wire diameter), so no bender makes it in its plane and no bend program is "
            "written; move its cut (--cut %d:S, S its arc length in mm) or choose another plane "
            "for it (on sphere.ply a lower --torque-fraction did not help)"
            % (contour_id, where[0], where[1], -clearance, contour_id))


def contact_entries(result, layering_result):
    """report.json "contacts": per crossing, the pyramid and preload on its bottom wire."""
    entries = []
    target_of = {k: t for t, k in enumerate(result.crossing_index)}
    for k, decision in enumerate(layering_result.crossings):
        if k not in target_of:
            entries.append({"crossing": k, "active": False, "point": list(decision.point),
                            "contours": list(decision.contours),
                            "note": "inactive: the two wires must not touch here (leave a gap)"})
            continue
        t = target_of[k]
        crossing = result.target_structure.crossings[t]
        a, b = crossing.contours
        sign = int(result.target_signs[t])
        top = b if sign > 0 else a
        bottom = a if top == b else b
        row = 6 * result.model.contour_ids.index(a)
        on_a = result.model.input_columns[row:row + 3, 4 * t:4 * t + 4] * sign
        pyramid = on_a if bottom == a else -on_a
        force = result.force.forces[t] * (1.0 if bottom == a else -1.0)
        normal = result.model.crossings[t].line * (1.0 if pyramid.sum(axis=1) @ result.model.crossings[t].line > 0
                                                   else -1.0)
        entries.append({"crossing": k, "active": True, "contours": [a, b], "top": top, "bottom": bottom,
                        "point": np.asarray(crossing.point).tolist(), "normal_bottom": normal.tolist(),
                        "pyramid": pyramid.T.tolist(), "force": force.tolist()})
    return entries


def report_entries(result, layering_result, material):
    """The keys the wires stage adds to report.json."""
    return {"wires": wire_entries(result, material),
            "contacts": contact_entries(result, layering_result),
            "gravity_factor": max(0.0, result.capacity.gravity_factor),
            "gravity_worst_case": {"worst_direction": result.capacity.worst_direction,
                                   "held_wire": result.capacity.worst_held_wire,
                                   "threshold": load_capacity.GRAVITY_THRESHOLD},
            "margin": _finite_or_none(result.capacity.margin),
            "margin_limit": load_capacity.MARGIN_LIMIT,
            "holds": {"stable": result.stable, "reasons": result.reasons, "steps": result.steps,
                      "inactivated": result.inactivated, "t_max_Nm": result.t_max,
                      "max_bend_deg_used": result.max_bend_deg}}
