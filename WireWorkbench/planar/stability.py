"""Stability of rigid planar rods held by contact pyramids (Miguel et al. 2016, 4.1 and 4.2).

Three tests on the matrix M of contact.py (columns: force and torque of each
pyramid vector on the two wires it joins; 6 rows per wire, or 3 for forces
only):

- ``stable_under_load``: LP (1), minimize sum(a) subject to M a = -l, a >= 0,
  for one load l (for instance the wires' weight, ``gravity_load``).
- ``stable_by_basis``: the paper's test of section 4.2, LP (1) for every column
  of the load basis L (6P x 6(P-1)) and for the negative sum of those columns.
- ``stable_by_single_lp``: every column of M is an internal force, so cone(M)
  lies in the equilibrium subspace S (dimension 6(P-1)).  cone(M) contains S
  exactly when rank(M) = dim S and some a >= 1 has M a = 0 (a cone is a
  linear subspace iff a strictly positive combination of its generators
  vanishes).  One rank and one LP instead of 6(P-1) + 1 LPs.

Forces only (the paper's root node, two wires): the torque rows are left out
and S has dimension 3(P-1).

Rows are equilibrated (each divided by its largest entry) before solving: a
non-singular row scaling changes neither feasibility nor rank, and keeps
newtons and newton-metres of very different sizes from fooling the solver's
tolerances.

The two tests are the same mathematics, and agree on generic structures
(tests: 1,000 random ones).  Near a free motion (``conditioning``, the ratio
of M's dim-S-th singular value to its largest, around 1e-5) they part:
balancing a load along the near-free motion takes huge coefficients in LP (1)
and HiGHS gives up ("unknown" or "infeasible") on some basis load, while the
single LP (a >= 1, minimal sum) keeps its coefficients small and answers
stable.  Measured on the shared torus cut as in the paper's section 6
(conditioning about 1e-5): a basis load needing sum(a) = 1.2e8, the next one
status "unknown"; the single LP's largest coefficient 33.  Reports carry the
conditioning with the answer.
"""
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ..errors import WireWBError
from ..geometry import polyline
from ..units import mm_to_m

GRAVITY = 9.81              # m/s^2
RANK_TOLERANCE = 1e-9       # relative to the largest singular value


@dataclass
class StabilityAnswer:
    stable: bool
    rank: int
    dimension: int             # of the equilibrium subspace S
    lps: int                   # linear programs solved
    failed_load: object = None  # basis test: index of the first load LP (1) cannot balance
    # sigma_dim / sigma_1 of the equilibrated M: 0 at a free motion, small near one (the
    # loads along it need huge coefficients, where LP solvers lose their footing)
    conditioning: float = 0.0


def equilibrium_dimension(wire_count, forces_only=False):
    return (3 if forces_only else 6) * (wire_count - 1)


def load_basis(wire_count, forces_only=False):
    """L of section 4.2 and its negative column sum: (kP, k(P-1) + 1), k = 6 (3 forces only).

    L_ij = 1 if i = j; -1 if i mod k = j mod k and i >= k(P-1); 0 otherwise:
    a unit load on one component of one wire, balanced by the last wire.
    """
    k = 3 if forces_only else 6
    rows, cols = k * wire_count, k * (wire_count - 1)
    basis = np.zeros((rows, cols))
    basis[np.arange(cols), np.arange(cols)] = 1.0
    basis[k * (wire_count - 1) + np.arange(cols) % k, np.arange(cols)] = -1.0
    return np.hstack([basis, -basis.sum(axis=1, keepdims=True)])


def _row_scale(matrix):
    scale = np.abs(matrix).max(axis=1) if matrix.shape[1] else np.ones(matrix.shape[0])
    scale[scale == 0] = 1.0
    return scale


def equilibrated(matrix):
    """M with each row divided by its largest entry (same rank, same feasible a)."""
    return matrix / _row_scale(matrix)[:, None]


def matrix_rank(matrix):
    return _rank(_singular_values(matrix))


def spans_equilibrium(matrix, wire_count, forces_only=False):
    """rank(M) reaches dim S: necessary for stability, whatever the LP says."""
    return matrix_rank(equilibrated(matrix)) >= equilibrium_dimension(wire_count, forces_only)


def _singular_values(matrix):
    return np.linalg.svd(matrix, compute_uv=False) if matrix.size else np.zeros(0)


def _rank(singular):
    return int(np.sum(singular > RANK_TOLERANCE * singular[0])) if len(singular) and singular[0] > 0 else 0


def _conditioning(singular, dimension):
    if dimension == 0 or len(singular) < dimension or singular[0] == 0:
        return 0.0
    return float(singular[dimension - 1] / singular[0])


def _check_shape(matrix, wire_count, forces_only):
    expected = (3 if forces_only else 6) * wire_count
    if matrix.shape[0] != expected:
        raise ValueError("M has %d rows, %d wires need %d" % (matrix.shape[0], wire_count, expected))


def _solve_lp(matrix, right_side, lower_bound):
    """LP (1): minimize sum(a), M a = right_side, a >= lower_bound. True when feasible."""
    result = linprog(np.ones(matrix.shape[1]), A_eq=matrix, b_eq=right_side,
                     bounds=(lower_bound, None), method="highs")
    return result.status == 0, result


def stable_by_single_lp(matrix, wire_count, forces_only=False, rank_known=False):
    """rank(M) = dim S and exists a >= 1 with M a = 0 (DESIGN.md, single-LP test).

    rank_known: the caller has shown rank(M) = dim S (layering.py does it from the
    previous node); then only the LP is solved, and the answer's conditioning is nan.
    """
    _check_shape(matrix, wire_count, forces_only)
    dimension = equilibrium_dimension(wire_count, forces_only)
    scaled = equilibrated(matrix)
    if rank_known:
        rank, conditioning = dimension, float("nan")
    else:
        singular = _singular_values(scaled)
        rank, conditioning = _rank(singular), _conditioning(singular, dimension)
    if rank < dimension or matrix.shape[1] == 0:
        return StabilityAnswer(False, rank, dimension, 0, conditioning=conditioning)
    feasible, _ = _solve_lp(scaled, np.zeros(matrix.shape[0]), 1.0)
    return StabilityAnswer(feasible, rank, dimension, 1, conditioning=conditioning)


def stable_by_basis(matrix, wire_count, forces_only=False, rank_known=False):
    """The paper's test: LP (1) for each column of L and their negative sum (section 4.2).

    rank_known is accepted for the same calls as stable_by_single_lp; the LPs decide here.
    """
    del rank_known
    _check_shape(matrix, wire_count, forces_only)
    dimension = equilibrium_dimension(wire_count, forces_only)
    loads = load_basis(wire_count, forces_only)
    scale = _row_scale(matrix)
    scaled = matrix / scale[:, None]
    singular = _singular_values(scaled)
    rank, conditioning = _rank(singular), _conditioning(singular, dimension)
    if matrix.shape[1] == 0:
        return StabilityAnswer(False, rank, dimension, 0, conditioning=conditioning)
    for index in range(loads.shape[1]):
        feasible, _ = _solve_lp(scaled, -loads[:, index] / scale, 0.0)
        if not feasible:
            return StabilityAnswer(False, rank, dimension, index + 1, index, conditioning)
    return StabilityAnswer(True, rank, dimension, loads.shape[1], conditioning=conditioning)


@dataclass
class LoadAnswer:
    stable: bool
    coefficients: object       # a of LP (1) when stable, else None
    total: float               # sum(a) (newtons of pyramid vectors), nan when unstable


def stable_under_load(matrix, load, grounded=None):
    """LP (1) for one load l (6P, SI).  `grounded`: wire positions held still (a table, a
    hand); their rows are dropped, so they take up whatever the others need."""
    load = np.asarray(load, dtype=float)
    if load.shape != (matrix.shape[0],):
        raise ValueError("load has %s entries, M has %d rows" % (load.shape, matrix.shape[0]))
    keep = np.ones(matrix.shape[0], dtype=bool)
    for wire in grounded or ():
        keep[6 * wire:6 * wire + 6] = False
    if not grounded:
        resultant = load.reshape(-1, 6).sum(axis=0)
        if np.linalg.norm(resultant) > 1e-9 * max(np.abs(load).max(), 1e-30):
            raise WireWBError("the load does not balance (resultant %s): contact forces alone "
                              "cannot hold it; ground a wire (it stands on the table)"
                              % np.round(resultant, 6).tolist())
    scale = _row_scale(matrix[keep])
    scaled, right = matrix[keep] / scale[:, None], -load[keep] / scale
    if scaled.shape[1] == 0:
        return LoadAnswer(not np.any(right), np.zeros(0), 0.0)
    feasible, result = _solve_lp(scaled, right, 0.0)
    if not feasible:
        return LoadAnswer(False, None, float("nan"))
    return LoadAnswer(True, result.x, float(result.x.sum()))


def gravity_load(structure, material, reference_m, down=(0.0, 0.0, -1.0)):
    """Per-wire weight as a load (6P, SI): force m g along `down`, torque about reference_m.

    Mass from the material's density and diameter and the polyline's length
    (millimetres converted here, the one place this module meets them).
    """
    down = np.asarray(down, dtype=float)
    down = down / np.linalg.norm(down)
    area = np.pi * mm_to_m(material.diameter_mm) ** 2 / 4.0
    load = np.zeros(6 * len(structure.contours))
    for k, contour in enumerate(structure.contours):
        points = mm_to_m(np.asarray(contour.points, dtype=float))
        edges = polyline.edges_of(points, contour.closed)
        lengths = np.linalg.norm(edges, axis=1)
        midpoints = points[:len(edges)] + 0.5 * edges
        mass = material.density_kg_m3 * area * lengths.sum()
        centre = (midpoints * lengths[:, None]).sum(axis=0) / max(lengths.sum(), 1e-30)
        force = mass * GRAVITY * down
        load[6 * k:6 * k + 3] = force
        load[6 * k + 3:6 * k + 6] = np.cross(centre - reference_m, force)
    return load
