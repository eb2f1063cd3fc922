"""Target shape (Miguel 2016, 4.3): gradients against finite differences, constraints on the output."""
import math

import numpy as np
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.structure import Plane
from WireWorkbench.planar import target_shape as ts


def circle_problem(radius=100.0, crossings=((0, (1, 0, 0)), (100, (1, 0, 0)), (50, (0, -1, 0))),
                   samples=200, min_edge=15.0, max_bend_deg=135.0):
    angles = np.linspace(0, 2 * np.pi, samples, endpoint=False)
    points = np.stack([radius * np.cos(angles), radius * np.sin(angles), 0 * angles], axis=1)
    plane = Plane((0, 0, 0), (0, 0, 1))
    specs = [ts.CrossingSpec(k, vertex, points[vertex], np.array(h, dtype=float), math.pi)
             for k, (vertex, h) in enumerate(crossings)]
    return ts.WireProblem(1, points, True, ts.Frame.of_plane(plane), specs, min_edge,
                          math.radians(max_bend_deg), 0.32)


def finite_difference(function, points, step=1e-6):
    base = np.asarray(function(points))
    grad = np.zeros(base.shape + points.shape)
    for index in np.ndindex(points.shape):
        shifted = points.copy()
        shifted[index] += step
        plus = np.asarray(function(shifted))
        shifted[index] -= 2 * step
        minus = np.asarray(function(shifted))
        grad[(Ellipsis,) + index] = (plus - minus) / (2 * step)
    return grad


@pytest.mark.parametrize("closed", [True, False])
def test_energy_gradients_match_finite_differences(closed):
    rng = np.random.default_rng(3)
    problem = circle_problem()
    target = problem.frame.to_2d(problem.points)
    initial, _, _ = ts.initial_polyline(problem)
    points = initial + rng.normal(0, 2.0, initial.shape)
    energy = ts.Energy(target, ts.target_normals(target, closed), initial, closed, 40.0, 7.0)
    _, _, grad = energy(points)
    numeric = finite_difference(lambda p: energy(p)[0] + 7.0 * energy(p)[1], points)
    assert np.allclose(grad, numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max())


def test_constraint_jacobian_matches_finite_differences():
    rng = np.random.default_rng(5)
    problem = circle_problem()
    initial, _, vertex_of = ts.initial_polyline(problem)
    constraints = ts.Constraints(problem, vertex_of, True, len(initial))
    points = initial + rng.normal(0, 1.0, initial.shape)
    _, jacobian = constraints(points)
    numeric = finite_difference(lambda p: constraints(p)[0], points)
    assert np.allclose(jacobian, numeric, atol=1e-6)


def test_output_meets_every_constraint():
    problem = circle_problem()
    shape = ts.optimize(problem)
    p = shape.points2d
    edges = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    assert edges.min() >= problem.min_edge - 1e-6
    _, bends = ts.bend_angles(p, True)
    assert bends.max() <= problem.max_bend + 1e-6
    for crossing in problem.active:                       # crossing points exactly where they were
        assert np.array_equal(shape.points[shape.vertex_of_crossing[crossing.index]], crossing.point)
    for (crossing, side), (angle, bound) in ts.arm_angles(shape, problem).items():
        assert angle <= bound + 1e-6                       # within the half contact angle, friction in
    assert shape.max_deviation < 10.0
    # straight wire at the input crossings: the shape now bends there by at least 2 alpha(mu)
    for crossing in problem.active:
        assert math.degrees(bends[shape.vertex_of_crossing[crossing.index]]) >= 2 * math.degrees(math.atan(0.32)) - 1e-3


def test_initialization_keeps_crossings_and_spacing():
    problem = circle_problem()
    initial, fixed, vertex_of = ts.initial_polyline(problem)
    assert fixed.sum() == 3 and set(vertex_of) == {0, 1, 2}
    target = problem.frame.to_2d(problem.points)
    for crossing in problem.active:
        assert np.allclose(initial[vertex_of[crossing.index]], target[crossing.vertex])
    edges = np.linalg.norm(np.roll(initial, -1, axis=0) - initial, axis=1)
    assert edges.max() <= 2.0 * problem.spacing


def test_crossings_without_a_free_point_between_them_are_named():
    # two crossings 3 degrees apart on a 100 mm circle: 5.2 mm, less than two 15 mm feeds
    problem = circle_problem(crossings=((0, (1, 0, 0)), (2, (1, 0, 0)), (100, (1, 0, 0))))
    blocked = ts.blocked_crossings(problem)
    assert [(a, b) for a, b, _ in blocked] == [(0, 1)]
    assert ts.scale_to_free(blocked, 15.0) == pytest.approx(2 * 15 * 1.05 / blocked[0][2])
    with pytest.raises(WireWBError, match="no bend point fits between them"):
        ts.optimize(problem)


def test_slsqp_starts_from_about_the_objectives_curvature():
    """objective_scale makes E's curvature along a free point's normal about 1 (SLSQP's start
    Hessian is the identity), which is what keeps its evaluations few."""
    problem = circle_problem()
    initial, fixed, vertex_of = ts.initial_polyline(problem)
    target = problem.frame.to_2d(problem.points)
    average = float(np.mean(np.linalg.norm(np.roll(initial, -1, axis=0) - initial, axis=1)))
    energy = ts.Energy(target, ts.target_normals(target, True), initial, True, 2.0 * average,
                       problem.regularization, fixed)
    scale, normals, step = ts.objective_scale(average, problem.regularization), ts.target_normals(initial, True), 1e-4
    curvatures = []
    for i in np.flatnonzero(~fixed):
        plus, minus = initial.copy(), initial.copy()
        plus[i] += step * normals[i]
        minus[i] -= step * normals[i]
        curvatures.append(scale * (energy(plus)[2][i] - energy(minus)[2][i]) @ normals[i] / (2 * step))
    assert 0.3 <= np.median(curvatures) <= 3.0
    shape = ts.optimize(problem)
    assert shape.iterations <= 4 * int((~shape.fixed).sum())     # 8 per free point when E was scaled to 1


@pytest.mark.parametrize("closed", [True, False])
def test_block_energy_is_the_whole_energy_of_its_points(closed):
    """BlockEnergy (a path of consecutive points, a block wrapping a closed wire's vertex 0,
    a whole wire) changes as E does when its points move, with E's gradient there."""
    rng = np.random.default_rng(11)
    problem = circle_problem()
    target = problem.frame.to_2d(problem.points)
    initial, fixed, _ = ts.initial_polyline(problem)
    energy = ts.Energy(target, ts.target_normals(target, closed), initial, closed, 40.0, 7.0, fixed)
    points = initial + rng.normal(0, 1.0, initial.shape)
    m = len(points)
    for group in (np.arange(3, 12), np.arange(0, 5), np.array([m - 2, m - 1, 0, 1]), np.arange(m)):
        if not closed and group[0] > group[-1]:
            continue
        block = ts.BlockEnergy(energy, points, group)
        assert (block.path is None) == (len(group) == m)       # the path's shortcut where it applies
        moved = points.copy()
        moved[group] += rng.normal(0, 0.5, (len(group), 2))
        e_d, e_r, grad = block(moved[group])
        f_d, f_r, full_grad = energy(moved)
        g_d, g_r, _ = energy(points)
        b_d, b_r, _ = block(points[group])
        assert e_r == pytest.approx(f_r, rel=1e-12)
        assert e_d - b_d == pytest.approx(f_d - g_d, rel=1e-9, abs=1e-9 * f_d)
        assert np.allclose(grad, full_grad[group], rtol=1e-9, atol=1e-9 * np.abs(full_grad).max())


def test_energy_total_is_the_energy():
    rng = np.random.default_rng(13)
    problem = circle_problem()
    target = problem.frame.to_2d(problem.points)
    initial, fixed, _ = ts.initial_polyline(problem)
    for closed in (True, False):
        energy = ts.Energy(target, ts.target_normals(target, closed), initial, closed, 40.0, 7.0, fixed)
        points = initial + rng.normal(0, 2.0, initial.shape)
        e_d, e_r, _ = energy(points)
        assert energy.total(points) == pytest.approx((e_d, e_r), rel=1e-12)


def test_a_wire_solved_again_starts_from_its_last_solve():
    """optimize's memory: with one crossing made inactive, the stretches it does not end start
    where the last solve left them; the shape meets every constraint, its energy is the cold
    solve's (within the sweeps' tolerance) and it takes fewer evaluations."""
    crossings = ((0, (1, 0, 0)), (50, (0, 1, 0)), (100, (-1, 0, 0)), (150, (0, -1, 0)))
    memory = {}
    ts.optimize(circle_problem(crossings=crossings), memory=memory)
    problem = circle_problem(crossings=crossings)
    problem.crossings[1].bisector = None
    again = ts.optimize(problem, memory=memory)
    cold = ts.optimize(circle_problem(crossings=crossings[:1] + crossings[2:]))
    total = lambda shape: shape.energy["distance"] + shape.energy["w_r"] * shape.energy["regularizer"]
    assert total(again) == pytest.approx(total(cold), rel=2e-3)
    assert again.iterations < cold.iterations
    p = again.points2d
    assert np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).min() >= problem.min_edge - 1e-6
    assert ts.bend_angles(p, True)[1].max() <= problem.max_bend + 1e-6
    for (crossing, side), (angle, bound) in ts.arm_angles(again, problem).items():
        assert angle <= bound + 1e-6
    # a memory of another machine is not used
    other = circle_problem(crossings=crossings, min_edge=14.0)
    other.crossings[1].bisector = None
    assert ts.optimize(other, memory=memory).iterations == ts.optimize(
        circle_problem(crossings=crossings[:1] + crossings[2:], min_edge=14.0)).iterations


def test_a_block_is_solved_again_only_when_what_it_reads_moved():
    problem = circle_problem()
    initial, fixed, vertex_of = ts.initial_polyline(problem)
    constraints = ts.Constraints(problem, vertex_of, True, len(initial))
    target = problem.frame.to_2d(problem.points)
    energy = ts.Energy(target, ts.target_normals(target, True), initial, True, 40.0, problem.regularization, fixed)
    group = ts._stretch_groups(fixed, True)[0]
    block = constraints.block(group)
    points, status, _, near = ts._solve_group(initial, group, energy, block, problem.regularization,
                                              ts.objective_scale(20.0, problem.regularization), 400)
    record = ts._Solved(points, group, block[1], near)
    assert ts._still_solved(record, points, *block)
    crossing = group[-1] + 1                   # the fixed point after the stretch; its neighbour beyond:
    beyond = (crossing + 1) % len(points)      # read by the bend at the crossing, not by E
    assert fixed[crossing] and beyond in block[1] and beyond not in near
    moved = points.copy()
    moved[beyond] += 1e-3 * (points[beyond] - points[crossing])      # the bend stays far from alpha_max
    assert ts._still_solved(record, moved, *block)
    moved = points.copy()
    moved[group[0]] += 1e-6                    # its own point moved
    assert not ts._still_solved(record, moved, *block)
    # the bend at the crossing brought to alpha_max: solved again
    moved = points.copy()
    u = points[crossing] - points[group[-1]]
    turn = problem.max_bend
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    moved[beyond] = points[crossing] + rotation @ u
    assert not ts._still_solved(record, moved, *block)


def test_a_blocks_constraints_are_the_wires_across_vertex_0_too():
    rng = np.random.default_rng(17)
    problem = circle_problem(crossings=((5, (1, 0, 0)), (100, (-1, 0, 0))))
    initial, _, vertex_of = ts.initial_polyline(problem)
    constraints = ts.Constraints(problem, vertex_of, True, len(initial))
    points = initial + rng.normal(0, 1.0, initial.shape)
    m = len(points)
    for group in (np.arange(3, 9), np.array([m - 3, m - 2, m - 1, 0, 1, 2])):
        part, columns, group_columns = constraints.block(group)
        assert part.chain is not None                      # edges and bends as slices along the wire
        block_values, block_jacobian = part.on(group_columns)(points[columns])
        full = constraints.subset(group)
        full_values, full_jacobian = full(points)
        assert len(block_values) == len(full_values)
        for row, value in enumerate(block_values):         # rows in another order: matched by value
            same = int(np.argmin(np.abs(full_values - value)))
            assert full_values[same] == pytest.approx(value, abs=1e-12)
            assert np.allclose(block_jacobian[row], full_jacobian[same][group].ravel(), atol=1e-12)
