"""Internal contact forces: the preload of the assembled wires (Miguel et al. 2016, 4.4, eqs (6)-(8)).

    maximize   G(a) = G_stb(a) + G_asm(a)                                  (6)
    subject to M a = 0,  |t_v| <= t_max at every point of every wire,  a >= 0

- M: the contact model's columns of the active crossings, built from the
  edges incident to each crossing point of the target shapes (contact.py,
  ``incident_model``): the pyramid the wire really has there.
- G_stb (7) = sum over wires and their crossings of |f_k . n_k|, n_k the
  contact normal (the planes' common line t at the crossing, along which the
  two wires press on each other); the two wires see opposite forces, so each
  crossing counts twice.  Every pyramid vector of a crossing points to the
  same side of t, so the absolute value is a fixed sign and G_stb is linear.
- G_asm (8) = -sum_s |M_s a_s|^2 over the intermediate assembly steps s (the
  wires placed so far and the crossings among them), torque rows divided by
  the structure's size so the residual is in newtons; weighted by 1/f_ref,
  f_ref = t_max / size (the force that makes t_max over the structure's
  size), so that both terms are newtons.  Our choice: the paper adds them
  without saying how it weighs them.
- t_v (section 4.4) = sum_{k after v} (x_v - x_k) x f_k^(i), walking each wire
  from its cut (``order`` gives the vertex order): the bending moment the
  contact forces put on the wire at v.  The constraint bounds its full 3D
  norm, as the paper writes (the in-plane part is what the rest shape
  absorbs; the rest is stricter than needed).
- M a = 0 is imposed on an orthonormal basis of M's row space (the rows of
  M are dependent: the forces of all wires add up to zero).

Solved with nlopt's SLSQP and analytic gradients; then, among the preloads within
1 % of that optimum, the one whose weakest crossing presses hardest (``_spread``).  t_max = fraction x the
material's plastic limit (Table 1's maximum torque; the paper's 30 %, 60 %,
100 %).
"""
import math
from dataclasses import dataclass

import nlopt
import numpy as np

from ..errors import WireWBError
from ..units import mm_to_m
from .stability import equilibrated

DEFAULT_TORQUE_FRACTION = 0.6
SPREAD_TOLERANCE = 0.01     # the preload may give up this share of G for its weakest crossing


@dataclass
class ForceProblem:
    matrix: np.ndarray           # (6P, n) M of the active columns (SI: N, N.m)
    crossing_of_column: np.ndarray  # (n,) crossing index of each column
    normals: dict                # crossing index -> contact normal t (3,)
    points_m: dict               # crossing index -> x_c (3,) m
    wire_of_crossing: dict       # crossing index -> (wire position a, wire position b)
    vertex_points_m: list        # per wire position: (V, 3) m, in walking order from the cut
    crossings_in_order: list     # per wire position: [(walk index, crossing index)], walking order
    steps: list                  # per intermediate assembly step: wire positions placed
    t_max: float                 # N.m
    size_m: float                # structure size (bounding-box diagonal), m


@dataclass
class ForceResult:
    coefficients: np.ndarray     # a (n,)
    forces: dict                 # crossing index -> force on wire a (3,), N (on b: minus it)
    max_torque: list             # per wire position: max |t_v|, N.m
    stability_term: float        # G_stb, N
    assembly_residual: float     # sum_s |M_s a_s|^2, N^2
    status: str
    evaluations: int


def force_rows(problem, wire):
    """(3, n) force on `wire` per unit coefficient of each column."""
    return problem.matrix[6 * wire:6 * wire + 3]


def torque_operator(problem, wire):
    """(V, 3, n): t_v = T[v] @ a, the moment at each walked vertex of `wire` (section 4.4)."""
    points = problem.vertex_points_m[wire]
    rows = force_rows(problem, wire)
    operator = np.zeros((len(points), 3, problem.matrix.shape[1]))
    for walk_index, crossing in problem.crossings_in_order[wire]:
        columns = problem.crossing_of_column == crossing
        lever = points[:walk_index] - problem.points_m[crossing]        # vertices before k
        force = rows[:, columns]                                        # (3, 4)
        operator[:walk_index][:, :, columns] += np.cross(lever[:, :, None], force[None, :, :], axis=1)
    return operator


def normal_rows(matrix, crossing_of_column, normals, wire_of_crossing):
    """(C, n): each crossing's normal force |f_k . n_k| per coefficient (crossings sorted).
    Every pyramid vector of a crossing points to the same side of t: a fixed sign."""
    crossings = sorted(normals)
    rows = np.zeros((len(crossings), matrix.shape[1]))
    for row, crossing in enumerate(crossings):
        columns = crossing_of_column == crossing
        wire = wire_of_crossing[crossing][0]
        along = normals[crossing] @ matrix[6 * wire:6 * wire + 3][:, columns]
        rows[row, columns] = np.sign(along.sum()) * along
    return rows


def stability_vector(problem):
    """c with G_stb = c . a (eq. (7)), both wires of each crossing counted."""
    return 2.0 * normal_rows(problem.matrix, problem.crossing_of_column, problem.normals,
                             problem.wire_of_crossing).sum(axis=0)


def _newton_rows(problem):
    """Per-row scale turning torque rows into newtons (divided by the structure's size)."""
    scale = np.ones(problem.matrix.shape[0])
    for wire in range(problem.matrix.shape[0] // 6):
        scale[6 * wire + 3:6 * wire + 6] = 1.0 / problem.size_m
    return scale


def assembly_operators(problem):
    """M_s of each intermediate step (rows of its wires, columns of its crossings; newtons)."""
    scaled = problem.matrix * _newton_rows(problem)[:, None]
    operators = []
    for wires in problem.steps:
        inside = set(wires)
        rows = np.concatenate([np.arange(6 * w, 6 * w + 6) for w in wires])
        columns = np.array([all(w in inside for w in problem.wire_of_crossing[c])
                            for c in problem.crossing_of_column])
        operator = np.zeros((len(rows), problem.matrix.shape[1]))
        operator[:, columns] = scaled[np.ix_(rows, columns)]
        operators.append(operator)
    return operators


def optimize_forces(problem, max_evaluations=500):
    """eq. (6) by SLSQP from a = 0 (always feasible: no preload)."""
    n = problem.matrix.shape[1]
    if n == 0:
        raise WireWBError("no active crossing: the wires do not press on each other anywhere")
    if not (problem.t_max > 0 and math.isfinite(problem.t_max)):
        raise WireWBError("the torque limit must be positive, got %g N.m" % problem.t_max)
    stability = stability_vector(problem)
    asm = assembly_operators(problem)
    gram = sum((op.T @ op for op in asm), np.zeros((n, n)))
    f_ref = problem.t_max / problem.size_m
    scaled = equilibrated(problem.matrix)
    u, singular, vt = np.linalg.svd(scaled, full_matrices=False)
    rank = int(np.sum(singular > 1e-9 * singular[0])) if singular.size and singular[0] > 0 else 0
    equality = vt[:rank] * singular[:rank, None]          # same null space as M, full row rank
    operators = [torque_operator(problem, w) for w in range(len(problem.vertex_points_m))]
    torque = np.concatenate([op for op in operators], axis=0) if operators else np.zeros((0, 3, n))
    norm = f_ref                                          # objective in units of f_ref

    def objective(a, grad):
        value = stability @ a - (a @ gram @ a) / f_ref
        if grad.size:
            grad[:] = -(stability - 2.0 * (gram @ a) / f_ref) / norm
        return -value / norm

    def torque_constraint(result, a, grad):
        moments = torque @ a                              # (V, 3)
        result[:] = (np.einsum("vk,vk->v", moments, moments) - problem.t_max ** 2) / problem.t_max ** 2
        if grad.size:
            grad[:] = 2.0 * np.einsum("vk,vkn->vn", moments, torque) / problem.t_max ** 2

    def equilibrium(result, a, grad):
        result[:] = equality @ a
        if grad.size:
            grad[:] = equality

    opt = nlopt.opt(nlopt.LD_SLSQP, n)
    opt.set_min_objective(objective)
    opt.set_lower_bounds(np.zeros(n))
    opt.set_upper_bounds(np.full(n, 1e3 * f_ref))
    if len(torque):
        opt.add_inequality_mconstraint(torque_constraint, [1e-9] * len(torque))
    if rank:
        opt.add_equality_mconstraint(equilibrium, [1e-10] * rank)
    opt.set_ftol_rel(1e-10)
    opt.set_xtol_abs(1e-9 * f_ref)
    opt.set_maxeval(max_evaluations)
    start = np.zeros(n)
    try:
        a = opt.optimize(start)
        status = "converged" if opt.last_optimize_result() > 0 else "stopped"
    except (nlopt.RoundoffLimited, RuntimeError) as exc:
        a, status = start, "solver stopped (%s): no preload" % exc
    a = np.clip(a, 0.0, None)
    a = _spread(problem, a, objective, torque_constraint, equilibrium, rank, len(torque), max_evaluations)
    # remove what SLSQP leaves of M a (within its tolerance) by projecting on the null space
    a = _project_feasible(a, equality, vt[rank:])
    moments = torque @ a if len(torque) else np.zeros((0, 3))
    maxima, offset = [], 0
    for op in operators:
        part = moments[offset:offset + len(op)]
        maxima.append(float(np.linalg.norm(part, axis=1).max(initial=0.0)))
        offset += len(op)
    if maxima and max(maxima) > problem.t_max * (1 + 1e-6):
        a *= problem.t_max / max(maxima)      # a uniform scale keeps M a = 0 and a >= 0
        maxima = [m * problem.t_max / max(maxima) for m in maxima]
    forces = {}
    for crossing, (wire_a, _) in problem.wire_of_crossing.items():
        columns = problem.crossing_of_column == crossing
        forces[crossing] = force_rows(problem, wire_a)[:, columns] @ a[columns]
    return ForceResult(a, forces, maxima, float(stability @ a), float(a @ gram @ a), status,
                       opt.get_numevals())


def _spread(problem, optimum, objective, torque_constraint, equilibrium, rank, torque_rows, max_evaluations):
    """Among the preloads within SPREAD_TOLERANCE of eq. (6)'s optimum, the one whose weakest
    crossing presses hardest.  G_stb is linear, so its optimum is rarely unique, and which
    crossings share the preload decides what load the structure holds (load_capacity.py)."""
    n = len(optimum)
    rows = normal_rows(problem.matrix, problem.crossing_of_column, problem.normals, problem.wire_of_crossing)
    best = -objective(optimum, np.zeros(0))
    if best <= 0:
        return optimum
    f_ref = problem.t_max / problem.size_m
    opt = nlopt.opt(nlopt.LD_SLSQP, n + 1)

    def weakest(z, grad):
        if grad.size:
            grad[:] = 0.0
            grad[-1] = -1.0
        return -z[-1] / f_ref

    def pressing(result, z, grad):
        result[:] = (z[-1] - rows @ z[:-1]) / f_ref
        if grad.size:
            grad[:, :-1] = -rows / f_ref
            grad[:, -1] = 1.0 / f_ref

    def near_optimum(z, grad):
        gradient = np.zeros(n)
        value = objective(z[:-1], gradient)
        if grad.size:
            grad[:-1] = gradient
            grad[-1] = 0.0
        return value + (1.0 - SPREAD_TOLERANCE) * best

    def lifted(function, count):
        def wrapped(result, z, grad):
            inner = np.zeros((count, n)) if grad.size else np.zeros((0, 0))
            function(result, z[:-1], inner)
            if grad.size:
                grad[:, :-1] = inner
                grad[:, -1] = 0.0
        return wrapped

    opt.set_min_objective(weakest)
    opt.set_lower_bounds(np.zeros(n + 1))
    opt.set_upper_bounds(np.full(n + 1, 1e3 * f_ref))
    opt.add_inequality_mconstraint(pressing, [1e-9] * len(rows))
    opt.add_inequality_constraint(near_optimum, 1e-9)
    if torque_rows:
        opt.add_inequality_mconstraint(lifted(torque_constraint, torque_rows), [1e-9] * torque_rows)
    if rank:
        opt.add_equality_mconstraint(lifted(equilibrium, rank), [1e-10] * rank)
    opt.set_ftol_rel(1e-8)
    opt.set_maxeval(max_evaluations)
    start = np.append(optimum, max(float((rows @ optimum).min()), 0.0))
    try:
        z = opt.optimize(start)
    except (nlopt.RoundoffLimited, RuntimeError, ValueError):
        return optimum
    return np.clip(z[:-1], 0.0, None) if z[-1] >= start[-1] else optimum


def _project_feasible(a, equality, null_basis):
    """The nearest a' >= 0 in the null space of M to a (a few alternating projections)."""
    if not len(equality) or not np.any(a):
        return a
    for _ in range(50):
        if np.linalg.norm(equality @ a) <= 1e-12 * np.linalg.norm(a) * np.abs(equality).max():
            break
        a = null_basis.T @ (null_basis @ a)
        a = np.clip(a, 0.0, None)
    return a


def problem_from(model, signs, walks, order, t_max, structure_size_mm):
    """The ForceProblem of a contact model and the wires' walking orders.

    walks: per wire position, (points (V, 3) mm in walking order, {crossing index: walk index}).
    order: assembly order as wire positions.
    """
    signs = np.asarray(signs)
    active = np.flatnonzero(signs != 0)
    columns = np.concatenate([np.arange(4 * k, 4 * k + 4) for k in active]) if len(active) else \
        np.zeros(0, dtype=int)
    matrix = model.matrix(signs, realized=False)
    crossing_of_column = np.repeat(active, 4)
    assert matrix.shape[1] == len(columns)
    normals = {int(k): model.crossings[k].line for k in active}
    points = {int(k): mm_to_m(np.asarray(model.crossings[k].point, dtype=float)) for k in active}
    pairs = {int(k): (int(model.pairs[k][0]), int(model.pairs[k][1])) for k in active}
    vertex_points, crossings_in_order = [], []
    for points_mm, walk_of_crossing in walks:
        vertex_points.append(mm_to_m(np.asarray(points_mm, dtype=float)))
        crossings_in_order.append(sorted((w, int(k)) for k, w in walk_of_crossing.items() if k in normals))
    steps = [list(order[:count]) for count in range(2, len(order))]
    return ForceProblem(matrix, crossing_of_column, normals, points, pairs, vertex_points,
                        crossings_in_order, steps, t_max, mm_to_m(structure_size_mm))
