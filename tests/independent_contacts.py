"""An independent rigid-body check of a planar-rod structure, written apart from planar/.

Miguel et al. 2016, section 4.1 as written: at crossing c of wires i and j the
pyramid of the force on i is spanned by the in-plane normals of the two edges
incident to the crossing point on each wire (normals of i turned to push i away
from j, normals of j likewise), each turned away from its partner by atan(mu);
the structure holds when LP (1) balances every load of the basis L (4.2).
"""
import numpy as np
from scipy.optimize import linprog


def _turn(vector, axis, angle):
    return vector * np.cos(angle) + np.cross(axis, vector) * np.sin(angle)


def _normals(points, vertex, closed, plane_normal, push):
    n = len(points)
    before = points[vertex] - points[(vertex - 1) % n if closed else max(vertex - 1, 0)]
    after = points[(vertex + 1) % n if closed else min(vertex + 1, n - 1)] - points[vertex]
    if not np.any(before):
        before = after
    if not np.any(after):
        after = before
    out = []
    for edge in (before, after):
        normal = np.cross(edge, plane_normal)
        normal /= np.linalg.norm(normal)
        out.append(normal if normal @ push >= 0 else -normal)
    return out


def _widen(pair, plane_normal, angle):
    spread = np.cross(pair[0], pair[1]) @ plane_normal
    direction = 1.0 if spread >= 0 else -1.0
    return [_turn(pair[0], plane_normal, -direction * angle), _turn(pair[1], plane_normal, direction * angle)]


def contact_columns(contours, crossings, mu):
    """M (6P x 4C) from contours [(points mm, closed, plane normal)] and crossings
    [(wire i, vertex r, wire j, vertex s, point, direction from j to i)]: the force
    on i from j points along `direction` (its normal part)."""
    centre = np.vstack([c[0] for c in contours]).mean(axis=0) * 1e-3
    columns = []
    for i, r, j, s, point, away in crossings:
        pi, ci, ni = contours[i]
        pj, cj, nj = contours[j]
        own = _widen(_normals(np.asarray(pi), r, ci, ni, -away), ni, np.arctan(mu))
        other = _widen(_normals(np.asarray(pj), s, cj, nj, away), nj, np.arctan(mu))
        for vector in [-own[0], -own[1], other[0], other[1]]:
            column = np.zeros(6 * len(contours))
            torque = np.cross(np.asarray(point) * 1e-3 - centre, vector)
            column[6 * i:6 * i + 3], column[6 * i + 3:6 * i + 6] = vector, torque
            column[6 * j:6 * j + 3], column[6 * j + 3:6 * j + 6] = -vector, -torque
            columns.append(column)
    return np.array(columns).T


def holds_every_load(matrix, p, forces_only=False):
    """LP (1) for each basis load of the p wires of M (and the negative sum), forces only
    at the root (the paper's two-wire node)."""
    k = 3 if forces_only else 6
    rows = np.concatenate([np.arange(6 * w, 6 * w + k) for w in range(p)])
    m = matrix[rows]
    if m.shape[1] == 0:
        return False
    scale = np.abs(m).max(axis=1)
    scale[scale == 0] = 1
    m = m / scale[:, None]
    loads = []
    for c in range(k * (p - 1)):
        load = np.zeros(k * p)
        load[c], load[k * (p - 1) + c % k] = 1, -1
        loads.append(load)
    loads.append(-np.sum(loads, axis=0))
    for load in loads:
        result = linprog(np.ones(m.shape[1]), A_eq=m, b_eq=-load / scale, bounds=(0, None), method="highs")
        if result.status != 0:
            return False
    return True


def sphere_directions(count):
    """`count` unit vectors spread on the sphere (golden-angle spiral)."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    phi = k * np.pi * (1 + np.sqrt(5))
    return np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], axis=1)


def weights(contours, density, diameter_mm, down):
    """Per wire (6P): the weight of a round wire along `down` and its torque about the
    contours' mean point, from the polylines [(points mm, closed, normal)]."""
    centre = np.vstack([c[0] for c in contours]).mean(axis=0) * 1e-3
    area = np.pi * (diameter_mm * 1e-3) ** 2 / 4
    load = np.zeros(6 * len(contours))
    for w, (points, closed, _) in enumerate(contours):
        p = np.asarray(points) * 1e-3
        q = np.vstack([p, p[:1]]) if closed else p
        lengths = np.linalg.norm(np.diff(q, axis=0), axis=1)
        middle = (0.5 * (q[1:] + q[:-1]) * lengths[:, None]).sum(axis=0) / lengths.sum()
        force = density * area * lengths.sum() * 9.81 * down
        load[6 * w:6 * w + 3], load[6 * w + 3:6 * w + 6] = force, np.cross(middle - centre, force)
    return load


def gravity_factor(matrix, normals, preload_normals, contours, density, diameter_mm, directions):
    """min over directions and held wires of the largest lambda with M y = -lambda w, y >= 0,
    and each crossing's normal force (along normals[c]) at most its preload's: one LP each.
    M's columns come four per crossing (contact_columns)."""
    p, n = len(contours), matrix.shape[1]
    caps = np.zeros((len(normals), n + 1))
    for c, t in enumerate(normals):
        first_wire_force = matrix[:, 4 * c:4 * c + 4]
        forces = [first_wire_force[6 * w:6 * w + 3] for w in range(p) if np.any(first_wire_force[6 * w:6 * w + 3])]
        caps[c, 4 * c:4 * c + 4] = np.abs(t @ forces[0])
    worst = np.inf
    for down in directions:
        load = weights(contours, density, diameter_mm, down)
        for held in range(p):
            keep = np.ones(6 * p, dtype=bool)
            keep[6 * held:6 * held + 6] = False
            equality = np.hstack([matrix[keep], load[keep, None]])
            cost = np.zeros(n + 1)
            cost[-1] = -1
            result = linprog(cost, A_ub=caps, b_ub=np.abs(preload_normals), A_eq=equality,
                             b_eq=np.zeros(keep.sum()), bounds=[(0, None)] * n + [(0, 1e6)], method="highs")
            worst = min(worst, result.x[-1] if result.status == 0 else 0.0)
    return worst
