"""How much load a structure holds: the rigid test's margin and the gravity factor under preload.

Two figures a user can act on (Miguel et al. 2016, sections 4.1, 4.4 and 6):

- Margin of the rigid test.  LP (1) for every load of the paper's basis L
  (section 4.2) and their negative sum, each scaled to 1 N (torques to 1 N
  times the structure's size): the margin is the largest sum(a) / |l| among
  them, how many times the load the contact forces must be.  A free motion
  makes it infinite; near one it is huge (the LP then balances the load with
  forces the wires cannot give).  Above MARGIN_LIMIT the structure counts as
  not stable.
- Gravity factor.  The rigid test lets contact forces grow without bound;
  real wires press on each other only as hard as their elastic preload (the
  forces of eq. (6)) makes them, which is why, as the paper notes in section
  6, rigid-stable contours do not resist gravity without it.  So under load
  each crossing may redistribute its force within its pyramid but its normal
  force (along the contact normal t) may not exceed the preload's.  For a
  direction d the factor is the largest lambda with a >= 0, M a = -lambda w(d)
  (w: the wires' weight from the material's density and diameter, one wire
  held: rows dropped) and those caps: one LP.  The figure is the smallest
  over GRAVITY_DIRECTIONS directions spread on the sphere (a Fibonacci set)
  and over which wire is held (each in turn): the worst orientation.  A
  structure with a factor below GRAVITY_THRESHOLD (its own weight) is not
  stable.  This bound is conservative: a contact can in fact press harder
  by deforming the wires further.
"""
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from .forces import normal_rows
from .stability import _row_scale, gravity_load, load_basis, stable_under_load

MARGIN_LIMIT = 1000.0          # sum(a) / |l| beyond this: a free motion in practice
GRAVITY_THRESHOLD = 1.0        # times the structure's own weight
GRAVITY_DIRECTIONS = 48


@dataclass
class Capacity:
    margin: float
    gravity_factor: float
    worst_direction: list
    worst_held_wire: object
    lps: int


def fibonacci_directions(count):
    index = np.arange(count) + 0.5
    z = 1.0 - 2.0 * index / count
    angle = np.pi * (1.0 + 5.0 ** 0.5) * index
    radius = np.sqrt(1.0 - z ** 2)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), z], axis=1)


def rigid_margin(matrix, wire_count, size_m):
    """max over the load basis of min sum(a) / |l| (LP (1)); inf when some load is not held."""
    loads = load_basis(wire_count)
    per_row = np.tile(np.array([1.0, 1.0, 1.0, size_m, size_m, size_m]), wire_count)
    worst, lps = 0.0, 0
    for column in loads.T:
        load = column * per_row
        magnitude = float(np.linalg.norm(column))     # newtons, torques counted per size
        answer = stable_under_load(matrix, load)
        lps += 1
        if not answer.stable:
            return float("inf"), lps
        worst = max(worst, answer.total / magnitude)
    return worst, lps


def gravity_factor(matrix, preload, caps_rows, weights, held_wires, directions):
    """(factor, direction, held wire, LPs): the smallest lambda over directions and held wires.

    weights(d) -> the 6P gravity load for direction d."""
    caps = caps_rows @ preload
    n = matrix.shape[1]
    worst = (float("inf"), None, None)
    lps = 0
    for direction in directions:
        load = weights(direction)
        for held in held_wires:
            keep = np.ones(matrix.shape[0], dtype=bool)
            keep[6 * held:6 * held + 6] = False
            scale = _row_scale(np.hstack([matrix[keep], load[keep, None]]))
            equality = np.hstack([matrix[keep], load[keep, None]]) / scale[:, None]
            upper = np.hstack([caps_rows, np.zeros((len(caps_rows), 1))])
            cost = np.zeros(n + 1)
            cost[-1] = -1.0
            result = linprog(cost, A_ub=upper, b_ub=caps, A_eq=equality, b_eq=np.zeros(len(equality)),
                             bounds=[(0, None)] * n + [(0, 1e6)], method="highs")
            lps += 1
            factor = float(result.x[-1]) if result.status == 0 else 0.0
            if factor < worst[0]:
                worst = (factor, direction.tolist(), held)
    return worst + (lps,)


def capacity(matrix, preload, crossing_of_column, normals, wire_of_crossing, structure, material,
             reference_m, size_m, directions=GRAVITY_DIRECTIONS):
    """Capacity of a structure: rigid margin and gravity factor (see the module doc)."""
    wire_count = len(structure.contours)
    margin, lps = rigid_margin(matrix, wire_count, size_m)
    caps_rows = normal_rows(matrix, crossing_of_column, normals, wire_of_crossing)
    factor, direction, held, more = gravity_factor(
        matrix, preload, caps_rows, lambda d: gravity_load(structure, material, reference_m, d),
        range(wire_count), fibonacci_directions(directions))
    return Capacity(margin, factor, direction, held, lps + more)
