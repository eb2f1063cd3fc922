"""Wires that hold (Miguel 2016, 4.3-4.4): preload, rest shapes, capacity, verdict re-checked."""
import math

import numpy as np
import pytest
from scipy.optimize import linprog

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.structure import Plane
from WireWorkbench.geometry.vectors import diagonal
from WireWorkbench.planar import forces as forces_of, layering, rest_shape, target_shape, made_wires as wires
from WireWorkbench.planar.generate import ellipsoid_structure, table2_at_length
from WireWorkbench.profiles import load_machine, load_material
from independent_contacts import contact_columns, gravity_factor, holds_every_load, sphere_directions

STEEL = load_material("steel-3mm")
DIWIRE = load_machine("diwire")


def sphere_structure(radius=200.0, cap_offset=0.3):
    cap = np.array([1.0, 1.0, 1.0]) / np.sqrt(3)
    planes = [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))]
    return ellipsoid_structure((radius,) * 3, planes + [Plane(cap * cap_offset * radius, cap)], 128)


@pytest.fixture(scope="module")
def built():
    structure = sphere_structure()
    result, mu, window = layering.solve_for_material(structure, STEEL)
    assert result.stable
    return structure, result, wires.build_wires(structure, result, STEEL, DIWIRE, mu, window, 0.6)


def independent_structure(result, layered, chosen):
    """(contours, crossings) of the wires `chosen` for independent_contacts, from the target
    polylines and the layering's tops alone."""
    structure = result.target_structure
    points = np.vstack([c.points for c in structure.contours])
    centre = points.mean(axis=0)
    position = {cid: k for k, cid in enumerate(chosen)}
    contours = [(structure.contour(cid).points, structure.contour(cid).closed,
                 structure.contour(cid).plane.normal) for cid in chosen]
    crossings = []
    for t, crossing in enumerate(structure.crossings):
        a, b = crossing.contours
        if a in position and b in position:   # a pair of wires may cross twice, each with its own top
            top = layered.crossings[result.crossing_index[t]].top
            outward = np.cross(structure.contour(a).plane.normal, structure.contour(b).plane.normal)
            outward /= np.linalg.norm(outward)
            outward = outward if (crossing.point - centre) @ outward >= 0 else -outward
            away = -outward if top == b else outward
            crossings.append((position[a], crossing.vertices[0], position[b], crossing.vertices[1],
                              crossing.point, away))
    return contours, crossings


def independent_verdict(result, layered, mu):
    """Every assembly step re-tested with pyramids built here from the incident edges."""
    answers = []
    for count in range(2, len(layered.assembly_order) + 1):
        contours, crossings = independent_structure(result, layered, layered.assembly_order[:count])
        answers.append(holds_every_load(contact_columns(contours, crossings, mu), count, count == 2))
    return answers


def independent_gravity_factor(result, layered, mu, directions=48):
    """The gravity factor under the computed preload, with pyramids, weights and LPs built here."""
    ids = result.model.contour_ids
    contours, crossings = independent_structure(result, layered, ids)
    normals = [np.cross(contours[i][2], contours[j][2]) for i, _, j, _, _, _ in crossings]
    preload = [result.force.forces[t] @ (n / np.linalg.norm(n)) for t, n in enumerate(normals)]
    return gravity_factor(contact_columns(contours, crossings, mu), [n / np.linalg.norm(n) for n in normals],
                          preload, contours, STEEL.density_kg_m3, STEEL.diameter_mm, sphere_directions(directions))


def test_what_is_called_stable_passes_an_independent_check(built):
    structure, layered, result = built
    assert result.stable, result.reasons
    assert all(s["single_lp"] and s["basis"] for s in result.steps)
    assert all(independent_verdict(result, layered, STEEL.friction))
    assert result.capacity.margin < 100 and result.capacity.gravity_factor > 1.0


def cone_start(initial_polyline):
    """The paper's initial polyline with each active crossing's neighbours turned into their
    contact cones: a second start of the target-shape solver."""
    def start(problem):
        points, fixed, vertex_of = initial_polyline(problem)
        points = points.copy()
        for crossing in problem.active:
            r = vertex_of[crossing.index]
            h = problem.frame.direction_2d(crossing.bisector)
            h /= np.linalg.norm(h)
            half = 0.999 * problem.half_cone(crossing)
            for k in (r - 1, (r + 1) % len(points)):
                arm = points[k] - points[r]
                if math.acos(np.clip(arm @ h / np.linalg.norm(arm), -1, 1)) > half:
                    turn = half * (1 if h[0] * arm[1] - h[1] * arm[0] >= 0 else -1)
                    d = np.array([h[0] * math.cos(turn) - h[1] * math.sin(turn),
                                  h[0] * math.sin(turn) + h[1] * math.cos(turn)])
                    points[k] = points[r] + np.linalg.norm(arm) * d
        return points, fixed, vertex_of
    return start


def test_two_starts_hold_the_same_weight_checked_independently(built, monkeypatch):
    # session 3 found 3.7 against 0.3 (then 1.3 against 3.4) for these two starts: the preload
    # solver stopped short and tied default cuts flipped on 2e-4 mm differences
    structure, layered, first = built
    monkeypatch.setattr(target_shape, "initial_polyline", cone_start(target_shape.initial_polyline))
    _, mu, window = layering.solve_for_material(structure, STEEL)
    second = wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6)
    factors = [first.capacity.gravity_factor, second.capacity.gravity_factor]
    assert min(factors) > 1.0 and abs(factors[0] - factors[1]) <= 0.02 * max(factors)
    for result in (first, second):
        assert result.force.optimality_gap <= 1e-3 * result.force.objective
        independent = independent_gravity_factor(result, layered, mu)
        assert independent == pytest.approx(result.capacity.gravity_factor, rel=1e-3)


def test_progress_and_stop_reach_every_lp_of_the_preload_and_gravity_rounds(built):
    structure, layered, first = built
    _, mu, window = layering.solve_for_material(structure, STEEL)
    seen = []
    again = wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6,
                              progress=lambda fraction, message: seen.append((fraction, message)) or True)
    assert again.capacity.gravity_factor == pytest.approx(first.capacity.gravity_factor, rel=1e-9)
    lps = [(f, m) for f, m in seen if m.startswith("preload of the contacts (LP")]
    fractions = [f for f, _ in lps]
    assert len(lps) > 20 and fractions == sorted(fractions) and 0.85 <= fractions[0] and fractions[-1] < 0.9
    # stopped two LPs before the end: inside the gravity cases' rounds, after every cut was tried
    late, calls = len(lps) - 2, []

    def stop_late(fraction, message):
        calls.append(message)
        return message != lps[late - 1][1]
    with pytest.raises(WireWBError, match="cancelled"):
        wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6, progress=stop_late)
    assert calls[-1] == lps[late - 1][1] and not any("rest shapes" in m for m in calls)


def test_gravity_rounds_reach_the_preload_that_holds_most_among_all_cases_at_once(built):
    # the rounds add a few cases and one round of cuts per LP and solve only the cases that may
    # be worst; against one LP with every case in it, cut until it converges (12 directions)
    from WireWorkbench.planar import load_capacity
    structure, layered, result = built
    cuts = {cid: rest.cut for cid, rest in result.rests.items()}
    position = {cid: k for k, cid in enumerate(result.model.contour_ids)}
    _, problem = wires._preload_problem(result.model, result.target_signs, result.target_structure, cuts,
                                        [position[c] for c in layered.assembly_order], result.t_max,
                                        diagonal(np.vstack([c.points for c in result.target_structure.contours])))
    matrix = result.model.matrix(result.target_signs, realized=False)
    cases = load_capacity.gravity_cases(matrix, problem.crossing_of_column, problem.normals,
                                        problem.wire_of_crossing, result.target_structure, STEEL,
                                        result.model.reference, directions=12)
    every = {}

    class AllCasesToo(load_capacity.GravityCases):
        def most_holding(self, outer, stability, start, value):
            lp = load_capacity.HoldingLP(self, outer, stability, value)
            lp.add_cases(range(len(self.cases)))
            x, every["converged"] = outer.solve(lp.lp)
            every["bound"] = x[lp.factor_column]
            return super().most_holding(outer, stability, start, value)
    cases.__class__ = AllCasesToo
    force = forces_of.hold_most(problem, forces_of.optimize_forces(problem), cases)
    assert every["converged"] and force.status == "converged"
    tolerance = load_capacity.CASE_TOLERANCE
    assert every["bound"] * (1 - tolerance) - 1e-9 <= force.holding_factor <= every["bound"] * (1 + 1e-6)
    exact = cases.factors(force.coefficients)            # every case solved: the same worst one
    assert cases.answers[force.coefficients.tobytes()][0] == len(cases.cases)
    assert exact.min() == pytest.approx(force.holding_factor, rel=1e-6)
    assert force.objective == pytest.approx(result.force.objective, rel=1e-6)
    reached = force.stability_term - force.assembly_residual   # the preload chosen gives up at most 1 % of G
    assert reached >= (1 - forces_of.PRELOAD_TOLERANCE) * force.objective * (1 - 1e-5)


def test_target_shapes_meet_the_machine_and_share_their_crossings(built):
    structure, _, result = built
    size = np.linalg.norm(np.ptp(np.vstack([c.points for c in structure.contours]), axis=0))
    for contour in result.target_structure.contours:
        p = np.asarray(contour.points)
        assert np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).min() >= DIWIRE.min_feed_mm - 1e-6
    for crossing in result.target_structure.crossings:
        a, b = (result.target_structure.contour(c) for c in crossing.contours)
        gap = np.linalg.norm(a.points[crossing.vertices[0]] - b.points[crossing.vertices[1]])
        assert gap <= 1e-9 * size
        for contour, vertex in zip((a, b), crossing.vertices):   # a real bend at the contact
            p = np.asarray(contour.points)
            e1, e2 = p[vertex] - p[vertex - 1], p[(vertex + 1) % len(p)] - p[vertex]
            turn = math.degrees(math.acos(e1 @ e2 / np.linalg.norm(e1) / np.linalg.norm(e2)))
            assert turn >= 2 * math.degrees(math.atan(STEEL.friction)) - 1e-3


def test_preload_balances_and_respects_the_torque_limit(built):
    _, _, result = built
    matrix = result.model.matrix(result.target_signs, realized=False)
    a = result.force.coefficients
    assert np.all(a >= 0) and np.linalg.norm(matrix @ a) <= 1e-6 * np.abs(matrix).max() * np.abs(a).max()
    assert max(result.force.max_torque) <= result.t_max * (1 + 1e-6)
    assert max(result.force.max_torque) >= 0.99 * result.t_max   # the limit is what bounds the preload
    for rest in result.rests.values():                             # the same moments along each wire
        assert np.abs(rest.torques).max() <= result.t_max * (1 + 1e-6)


def test_rest_shapes_come_back_to_the_target_under_the_forces(built):
    _, _, result = built
    for cid, error in result.forward_errors.items():
        assert error <= rest_shape.FORWARD_TOLERANCE_MM
        rest = result.rests[cid]
        assert rest.max_rest_angle_deg <= DIWIRE.max_bend_deg
        assert np.allclose(rest.lengths, np.linalg.norm(np.diff(rest.rest, axis=0), axis=1))
        assert rest.cut_gap >= 0


def test_bending_torque_is_the_energy_gradient():
    # eq. (10) is -dE/dalpha of eq. (9)
    rng = np.random.default_rng(1)
    turns, rest, lengths = rng.normal(0, 0.4, 6), rng.normal(0, 0.4, 6), rng.uniform(0.015, 0.03, 7)
    stiffness = 0.73

    def energy(t):
        return np.sum(4 * stiffness / (0.5 * (lengths[:-1] + lengths[1:])) * (np.tan(t / 2) - np.tan(rest / 2)) ** 2)
    no_forces = rest_shape.equilibrium_residual(turns, rest, lengths, np.zeros(2), 0.0, {}, stiffness)
    numeric = [(energy(turns + h) - energy(turns - h)) / 2e-7 for h in np.eye(6) * 1e-7]
    assert np.allclose(no_forces, numeric, rtol=1e-6)


def test_equilibrium_jacobian_against_finite_differences():
    # the forward check's Newton steps use it: loaded chain, forces at three of its points
    rng = np.random.default_rng(4)
    turns, rest, lengths = rng.normal(0, 0.4, 9), rng.normal(0, 0.4, 9), rng.uniform(0.015, 0.03, 10)
    forces = {3: rng.normal(0, 20, 2), 6: rng.normal(0, 20, 2), 10: rng.normal(0, 20, 2)}
    args = (rest, lengths, np.array([0.01, -0.02]), 0.3, forces, 0.73)
    analytic = rest_shape.equilibrium_jacobian(turns, *args)
    numeric = np.stack([(rest_shape.equilibrium_residual(turns + h, *args)
                         - rest_shape.equilibrium_residual(turns - h, *args)) / 2e-7 for h in np.eye(9) * 1e-7], axis=1)
    assert np.allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())


def test_force_objective_and_torque_constraint_gradients(built):
    _, _, result = built
    walks = wires.walks_and_cuts(result.target_structure, {})
    order = list(range(len(result.model.contour_ids)))
    problem = forces_of.problem_from(result.model, result.target_signs,
                                     [walks[c][1:3] for c in result.model.contour_ids], order, 1.0, 400.0)
    operator = forces_of.torque_operator(problem, 0)
    a = np.random.default_rng(2).uniform(0, 1, problem.matrix.shape[1])
    # t_v is linear in a: the operator applied to a equals the moments summed by hand
    rows = forces_of.force_rows(problem, 0)
    points = problem.vertex_points_m[0]
    by_hand = np.zeros((len(points), 3))
    for walk_index, crossing in problem.crossings_in_order[0]:
        force = rows[:, problem.crossing_of_column == crossing] @ a[problem.crossing_of_column == crossing]
        by_hand[:walk_index] += np.cross(points[:walk_index] - problem.points_m[crossing], force)
    assert np.allclose(operator @ a, by_hand)
    operators = forces_of.assembly_operators(problem)
    assert all(op.shape[1] == len(a) for op in operators)


def test_a_cut_cannot_sit_on_a_crossing_and_must_be_on_the_wire(built):
    _, _, result = built
    shape = next(iter(result.shapes.values()))
    with pytest.raises(WireWBError, match="off the wire"):
        rest_shape.cut_at_arclength(shape.points2d, True, set(shape.vertex_of_crossing.values()), 1e6)
    vertex = next(iter(shape.vertex_of_crossing.values()))
    lengths = np.linalg.norm(np.roll(shape.points2d, -1, axis=0) - shape.points2d, axis=1)
    at = float(np.concatenate([[0], np.cumsum(lengths)])[vertex])
    assert rest_shape.cut_at_arclength(shape.points2d, True, set(shape.vertex_of_crossing.values()), at) != vertex


def test_crossings_too_close_are_made_inactive_with_the_scale_that_keeps_them():
    structure = sphere_structure(150.0, 0.5)       # the cap passes 19 mm from other crossings
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    result = wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6)
    assert result.inactivated and all("scale the model by" in c["reason"] for c in result.inactivated)
    assert not result.stable and result.reasons
    inactive = {c["crossing"] for c in result.inactivated}
    assert all(result.signs[k] == 0 for k in inactive)


def test_a_layering_without_order_is_refused():
    structure = sphere_structure()
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    layered.assembly_order = []
    with pytest.raises(WireWBError, match="no stable assembly order"):
        wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window)
    layered.assembly_order = [1, 2]
    with pytest.raises(WireWBError, match="torque-fraction"):
        wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 1.5)


def test_rest_angles_past_the_machine_lower_alpha_max_and_solve_again(tmp_path, monkeypatch):
    import dataclasses
    structure = sphere_structure()
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    stiff = dataclasses.replace(DIWIRE, name="diwire-60", max_bend_deg=60.0)   # rest angles reach ~69 deg
    result = wires.build_wires(structure, layered, STEEL, stiff, mu, window, 0.6)
    assert result.max_bend_deg < 60.0
    assert max(r.max_rest_angle_deg for r in result.rests.values()) <= 60.0 + 1e-9
    for shape in result.shapes.values():
        from WireWorkbench.planar.target_shape import bend_angles
        assert np.degrees(bend_angles(shape.points2d, shape.closed)[1]).max() <= result.max_bend_deg + 1e-6


def preload_problem(structure, layered, result):
    """(M, ForceProblem) of a built result's wires, walked from the cuts it chose."""
    return result.model.matrix(result.target_signs, realized=False), wires._preload_problem(
        result.model, result.target_signs, result.target_structure, {cid: rest.cut for cid, rest in result.rests.items()},
        [result.model.contour_ids.index(c) for c in layered.assembly_order], result.t_max,
        diagonal(np.vstack([c.points for c in structure.contours])))[1]


def test_preload_and_gravity_rounds_agree_with_and_without_warm_starts(built, monkeypatch):
    # planar/lp.py solves cold with scipy where highspy is missing: the same eq. (6) optimum,
    # the same K worst cases of a given preload, a gravity choice within its tolerance
    from WireWorkbench.planar import load_capacity, lp as lp_module
    structure, layered, result = built
    matrix, problem = preload_problem(structure, layered, result)

    def run():
        cases = load_capacity.gravity_cases(matrix, problem.crossing_of_column, problem.normals,
                                            problem.wire_of_crossing, result.target_structure, STEEL,
                                            result.model.reference, directions=12)
        optimum = forces_of.optimize_forces(problem)
        return optimum, forces_of.hold_most(problem, optimum, cases), cases.factors(result.force.coefficients, 5)
    warm = run()
    monkeypatch.setattr(lp_module, "highspy", None)
    cold = run()
    assert cold[0].objective == pytest.approx(warm[0].objective, rel=1e-6)
    assert np.sort(cold[2])[:5] == pytest.approx(np.sort(warm[2])[:5], rel=1e-7)
    assert cold[1].holding_factor == pytest.approx(warm[1].holding_factor, rel=2 * load_capacity.CASE_TOLERANCE)


def test_gravity_cases_pruned_give_the_worst_exactly_and_bound_the_rest(built):
    # factors(preload, K) solves only the cases that may be among the K worst (bounded below by
    # cones of solved directions and by forces found before, each case's LP started from its
    # last basis); against scipy's linprog on every case, cold, under preloads that differ
    # crossing by crossing
    from WireWorkbench.planar import load_capacity
    structure, layered, result = built
    matrix, problem = preload_problem(structure, layered, result)

    def cases():
        return load_capacity.gravity_cases(matrix, problem.crossing_of_column, problem.normals,
                                           problem.wire_of_crossing, result.target_structure, STEEL,
                                           result.model.reference)
    def cold(case, caps):             # max lambda: M y = -lambda w, caps_rows y <= caps, y >= 0
        _, _, kept, load = case
        n = kept.shape[1]
        answer = linprog(np.append(np.zeros(n), -1.0), A_ub=np.hstack([pruned.caps_rows, np.zeros((len(caps), 1))]),
                         b_ub=caps, A_eq=np.hstack([kept, load[:, None]]), b_eq=np.zeros(len(load)),
                         bounds=[(0, None)] * n + [(0, load_capacity.MAX_FACTOR)], method="highs")
        assert answer.status == 0
        return answer.x[-1]
    pruned, rng, worst = cases(), np.random.default_rng(4), 5
    for _ in range(4):
        preload = result.force.coefficients * rng.uniform(0.2, 1.5, result.force.coefficients.shape)
        lps = pruned.lps
        values = pruned.factors(preload, worst)
        caps = pruned.caps_rows @ preload
        exact = np.array([cold(case, caps) for case in pruned.cases])
        assert np.sort(values)[:worst] == pytest.approx(np.sort(exact)[:worst], rel=1e-7)
        assert np.all(values <= exact * (1 + 1e-7) + 1e-12)
        assert np.all(pruned.cone_bounds(caps) <= exact * (1 + 1e-7) + 1e-12)
        assert pruned.lps - lps < len(pruned.cases)


def test_chair_gravity_factor_is_the_worst_case_solved_independently():
    """The Chair of Table 2 (8 wires, 38 crossings): its first gravity round finds no weight held
    (every case's LP ends at lambda = 0 up to rounding), and forces that balance only rounding
    must not bound other cases (in a state of the code that never landed they gave 0.0402
    where the worst case held 0.0175)."""
    structure = table2_at_length(8, 38, 1331.0, samples=192)   # bench/planar.py's Chair
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    result = wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6)
    assert result.capacity.gravity_factor > 0.01
    assert independent_gravity_factor(result, layered, mu) == pytest.approx(result.capacity.gravity_factor, rel=1e-3)


def test_crowded_wires_first_drop_the_same_crossings_with_fewer_solves(monkeypatch):
    """The Duck of Table 2 (bench/planar.py's scale): its contact constraints fail on the two
    wires with the most crossings; solving those first drops the same crossings and solves the
    wires through them once, and every target shape still meets l_min and alpha_max."""
    from WireWorkbench.planar import contact
    structure = table2_at_length(5, 14, 801.0, samples=192)
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    solve = target_shape.optimize
    runs = {}
    for order in ("crowded", "given"):
        if order == "given":
            monkeypatch.setattr(wires, "crowded_first", lambda problems: list(problems))
        calls = []
        monkeypatch.setattr(target_shape, "optimize", lambda problem, **options: calls.append(problem.contour_id)
                            or solve(problem, **options))
        signs = wires._signs(layered)
        problems = wires.wire_problems(structure, contact.contact_model(structure, mu, window), signs, DIWIRE, mu,
                                       wires.largest_kept_bend(DIWIRE))
        inactivated = []
        shapes = wires._target_shapes(problems, signs, inactivated, None)
        runs[order] = (shapes, {c["crossing"] for c in inactivated}, calls)
    (shapes, dropped, calls), (given, dropped_given, calls_given) = runs["crowded"], runs["given"]
    assert dropped == dropped_given and dropped
    assert list(shapes) == list(given) and len(calls) < len(calls_given)
    for cid, shape in shapes.items():
        assert np.array_equal(shape.points2d, given[cid].points2d)
        p = shape.points2d
        assert np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).min() >= DIWIRE.min_feed_mm - 1e-6
        assert max(target_shape.bend_angles(p, True)[1]) <= math.radians(shape.max_bend_deg) + 1e-6
