"""Layering and assembly order by the branch and bound of Miguel 4.2."""
import itertools

import numpy as np
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.crossings import build_structure
from WireWorkbench.geometry.structure import Contour, Plane
from WireWorkbench.planar import contact, layering
from WireWorkbench.planar.generate import TABLE2_SIZES, ellipse_section, ellipsoid_structure, table2_structure
from WireWorkbench.planar.stability import matrix_rank, stable_by_basis, stable_by_single_lp

SPHERE = (100.0, 100.0, 100.0)
MU, WINDOW = 0.32, 15.0
AXES = [(0, 0, 1), (1, 0, 0), (0, 1, 0)]


def great_circles(normals):
    return ellipsoid_structure(SPHERE, [Plane((0, 0, 0), n) for n in normals], 64)


def recheck_every_step(result, friction=MU, window=WINDOW):
    """The paper's own test on each step of the order, on the modified wires' own geometry."""
    model = contact.contact_model(result.structure, friction, window)
    signs = [contact.SIGN_OF_CONFIGURATION[d.configuration] for d in result.crossings]
    position = {cid: k for k, cid in enumerate(model.contour_ids)}
    for count in range(2, len(result.assembly_order) + 1):
        wires = [position[cid] for cid in result.assembly_order[:count]]
        forces_only = count == 2
        matrix = model.matrix(signs, wires, forces_only, realized=False)
        assert stable_by_basis(matrix, count, forces_only).stable, result.assembly_order[:count]


def test_two_rings_stand_as_the_root_pair_with_one_ring_outside_both_crossings():
    result = layering.solve_layering(great_circles(AXES[:2]), MU, WINDOW)
    assert result.stable and sorted(result.assembly_order) == [1, 2]
    tops = {d.top for d in result.crossings}
    assert len(tops) == 1                       # the same ring outside at both: a squeeze
    recheck_every_step(result)


def test_three_great_circles_of_a_sphere():
    result = layering.solve_layering(great_circles(AXES), MU, WINDOW)
    assert result.stable and sorted(result.assembly_order) == [1, 2, 3]
    assert result.search["optimal"]
    # on a convex shape one wire of every crossing is inside and must hook outward:
    # the optimum of eq. (2) inverts exactly one bisector per crossing, cost 2
    assert result.metric["max"] == pytest.approx(2.0)
    for decision in result.crossings:
        assert decision.active and decision.deviation == pytest.approx(2.0)
        inner = decision.contours[0] if decision.top == decision.contours[1] else decision.contours[1]
        assert decision.modification == "invert bisector of contour %d" % inner
    recheck_every_step(result)


def test_modifications_realize_the_chosen_pyramids_and_keep_crossing_points():
    structure = table2_structure(*TABLE2_SIZES["Teddy"])
    result = layering.solve_layering(structure, MU, WINDOW)
    assert result.stable and result.modified_contours
    after = contact.contact_model(result.structure, MU, WINDOW)
    for decision, crossing in zip(result.crossings, after.crossings):
        if not decision.active:
            continue
        desired = crossing.desired_bisectors(decision.configuration)
        for side, wanted in zip(crossing.sides, desired):
            # Fig. 6: the V now opens along the planes' line (turns under the tolerance left alone)
            turn = np.degrees(np.arccos(np.clip(side.bisector @ wanted, -1, 1)))
            assert turn <= layering.MODIFICATION_TOLERANCE_DEG + 1e-6
        for side in crossing.sides:
            moved = result.structure.contours[side.wire].points[side.vertex]
            assert np.allclose(moved, structure.contours[side.wire].points[side.vertex])
    texts = {d.modification.split(" ")[0] for d in result.crossings}
    assert texts <= {"none", "realign", "invert"}
    recheck_every_step(result)


def d_last_structure():
    """Three orthogonal great circles and a fourth wire D meeting each of them once.

    By hand: D cannot be in the root pair (a pair needs two crossings to push
    both ways along its common line) nor third (two crossings leave it free to
    turn about the line through them); so D comes last in every stable order.
    """
    circles = [Contour(k + 1, Plane((0, 0, 0), n), ellipse_section(SPHERE, Plane((0, 0, 0), n), 64), True)
               for k, n in enumerate(AXES)]
    meets = [0.5 * (c.points[i] + c.points[i + 1]) for c, i in zip(circles, (5, 3, 20))]
    normal = np.cross(meets[1] - meets[0], meets[2] - meets[0])
    centre = np.mean(meets, axis=0)
    points = []
    for k in range(3):
        start, end = meets[k], meets[(k + 1) % 3]
        for t in np.linspace(0, 1, 12, endpoint=False):
            p = (1 - t) * start + t * end
            points.append(p + np.sin(np.pi * t) * 50.0 * (p - centre) / np.linalg.norm(p - centre))
    wire_d = Contour(4, Plane(centre, normal), np.array(points), True)
    return build_structure(circles + [wire_d], tolerance=1e-6)


def test_a_wire_that_meets_each_other_wire_once_goes_last():
    structure = d_last_structure()
    assert sorted(tuple(c.contours) for c in structure.crossings if 4 in c.contours) == [(1, 4), (2, 4), (3, 4)]
    result = layering.solve_layering(structure, MU, WINDOW)
    assert result.stable and result.assembly_order[-1] == 4
    # exhaustive check of the hand argument, whatever the orientations: D with one other
    # wire has a single pyramid, which cannot cancel itself; D with two others has two
    # crossings, and M's rank (blind to signs) falls short
    model = contact.contact_model(structure, MU, WINDOW)
    for other in range(3):
        for sign in (-1, 1):
            pair = model.matrix(np.full(len(model.crossings), sign), [other, 3], forces_only=True)
            assert not stable_by_basis(pair, 2, forces_only=True).stable
    for others in itertools.combinations(range(3), 2):
        assert matrix_rank(model.matrix(np.ones(len(model.crossings)), list(others) + [3])) < 12
    recheck_every_step(result)


@pytest.mark.parametrize("name", sorted(TABLE2_SIZES))
def test_structures_of_the_papers_sizes_are_layered_fast(name):
    wires, crossings = TABLE2_SIZES[name]
    structure = table2_structure(wires, crossings)
    result = layering.solve_layering(structure, MU, WINDOW)
    assert result.stable and len(result.assembly_order) == wires and result.search["optimal"]
    assert result.timings["layering"] < 5.0           # the paper: 0.09 s to 22.22 s; bench: < 1 s
    recheck_every_step(result)


def test_each_distinct_node_is_tested_once_over_all_bound_levels():
    """The bisection revisits nodes at every bound level; their stability is kept, so the
    search with the kept answers finds what a search testing every visit finds."""
    structure = table2_structure(*TABLE2_SIZES["Car"])
    tested = []

    def counting_test(matrix, wire_count, forces_only=False, rank_known=False):
        tested.append(matrix.tobytes())
        return stable_by_single_lp(matrix, wire_count, forces_only, rank_known)

    result = layering.solve_layering(structure, MU, WINDOW, stability_test=counting_test)
    assert len(result.search["bounds_tried"]) > 1 and result.stable and result.search["optimal"]
    # symmetric plane groups can give two states one matrix, so count visits against tests
    assert len(tested) < 0.6 * result.search["nodes"]     # Car: 35 tests for 63 visits
    recheck_every_step(result)


def test_a_wire_with_two_crossings_blocks_the_structure_with_a_clear_answer():
    # three great circles and a small ring about a point of the equator, 45 degrees from
    # both meridians: it crosses the equator twice and nothing else, so it turns freely
    cap = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    planes = [Plane((0, 0, 0), n) for n in AXES] + [Plane(cap * 100 * np.cos(np.radians(20)), cap)]
    structure = ellipsoid_structure(SPHERE, planes, 64)
    assert [c.contours for c in structure.crossings if 4 in c.contours] == [(1, 4), (1, 4)]
    result = layering.solve_layering(structure, MU, WINDOW)
    assert not result.stable and result.assembly_order == []
    assert sorted(result.partial_order) == [1, 2, 3]        # the largest stable partial sequence
    assert result.blocking_wires == [4]
    assert [result.crossings[k].contours for k in result.blocking_crossings] == [(1, 4), (1, 4)]
    assert any("contour 4 cannot be held" in line for line in result.advice)
    assert any("another plane" in line for line in result.advice)


def test_impossible_inputs_say_what_to_fix():
    single = ellipsoid_structure(SPHERE, [Plane((0, 0, 0), (0, 0, 1))], 32)
    with pytest.raises(WireWBError, match="at least two contours"):
        layering.solve_layering(single, MU, WINDOW)
    apart = ellipsoid_structure(SPHERE, [Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 40), (0, 0, 1))], 32)
    with pytest.raises(WireWBError, match="no crossings"):
        layering.solve_layering(apart, MU, WINDOW)
    with pytest.raises(WireWBError, match="window"):
        layering.solve_layering(great_circles(AXES), MU, 0.0)


def test_progress_reports_and_cancels_with_a_partial_result():
    structure = table2_structure(*TABLE2_SIZES["Chair"])
    seen = []

    def progress(fraction, message):
        seen.append((fraction, message))
        return len(seen) < 5

    with pytest.raises(layering.Cancelled) as cancelled:
        layering.solve_layering(structure, MU, WINDOW, progress=progress)
    assert len(seen) == 5 and all(0.0 <= f <= 1.0 for f, _ in seen)
    assert "wires placed" in seen[0][1]
    partial = cancelled.value.partial
    assert not partial.stable and partial.search["nodes"] == 5
    assert len(partial.crossings) == len(structure.crossings)


def test_a_search_budget_stops_without_claiming_an_optimum():
    structure = table2_structure(*TABLE2_SIZES["Chair"])
    result = layering.solve_layering(structure, MU, WINDOW, max_lps=3)
    assert not result.search["optimal"] and result.search["lps"] <= 3 * len(result.search["bounds_tried"]) + 1


def brute_force_optimum(structure):
    """min over all 3^C configurations of max e_c, among those stable whole and with some
    stable (forces-only) root pair: the optimum of 4.2 for three wires, by enumeration."""
    model = contact.contact_model(structure, MU, WINDOW)
    options = [[(0, 0.0)] + [(o.sign, o.deviation) for o in layering._admissible_options(c)]
               for c in model.crossings]
    best = None
    for choice in itertools.product(*options):
        signs = np.array([sign for sign, _ in choice])
        cost = max(e for _, e in choice)
        if best is not None and cost >= best:
            continue
        if not stable_by_basis(model.matrix(signs), 3).stable:
            continue
        if any(stable_by_basis(model.matrix(signs, pair, forces_only=True), 2, True).stable
               for pair in itertools.combinations(range(3), 2)):
            best = cost
    return best


@pytest.mark.parametrize("seed", range(6))
def test_branch_and_bound_finds_the_enumerated_optimum(seed):
    rng = np.random.default_rng(seed)
    planes = [Plane(rng.normal(scale=15.0, size=3), rng.normal(size=3)) for _ in range(3)]
    structure = ellipsoid_structure((120.0, 90.0, 150.0), planes, 64)
    assert len(structure.crossings) >= 4         # 3^C configurations enumerated
    expected = brute_force_optimum(structure)
    result = layering.solve_layering(structure, MU, WINDOW)
    assert result.stable == (expected is not None)
    if expected is not None:
        assert result.metric["max"] == pytest.approx(expected, abs=1e-9)
        assert result.search["optimal"]
        recheck_every_step(result)


@pytest.mark.parametrize("size,free", [("Duck", 2), ("Chair", 1), ("Chair", 3)])
def test_greedy_orientation_claims_only_a_proven_bound(monkeypatch, size, free):
    """Child lists cut to `free` enumerated crossings: a failed bound level proves nothing
    then, so the lower bound and 'optimal' must still hold against the exact search."""
    structure = table2_structure(*TABLE2_SIZES[size])
    exact = layering.solve_layering(structure, MU, WINDOW)
    assert exact.search["optimal"] and exact.search["gap"] == 0.0
    monkeypatch.setattr(layering, "MAX_FREE_CROSSINGS", free)
    result = layering.solve_layering(structure, MU, WINDOW)
    search = result.search
    assert search["lower_bound"] <= exact.metric["max"] + 1e-12
    if result.stable:
        assert search["gap"] == pytest.approx(result.metric["max"] - search["lower_bound"], abs=1e-9)
        assert search["optimal"] == (search["gap"] == 0.0)
        if search["optimal"]:
            assert result.metric["max"] == pytest.approx(exact.metric["max"], abs=1e-9)
        recheck_every_step(result)
