"""Polyline helpers: lengths, distances, resampling that keeps chosen vertices."""
import math

import numpy as np

MIN_SPACING = 1e-3   # mm: the finest resampling; finer would make millions of points


def edges_of(points, closed):
    """Edge vectors, including the closing edge of a loop."""
    points = np.asarray(points, dtype=float)
    following = np.roll(points, -1, axis=0) if closed else points[1:]
    return following - (points if closed else points[:-1])


def length(points, closed):
    return float(np.linalg.norm(edges_of(points, closed), axis=1).sum())


def arc_lengths(points):
    """Length along the polyline from its first vertex to each vertex (0 first)."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def segment_distances(points, starts, ends):
    """Distances (S, Q) of points (Q, d) to each segment starts (S, d) -> ends (S, d), d = 2 or 3."""
    direction = ends - starts
    length2 = np.maximum(np.einsum("ij,ij->i", direction, direction), 1e-12)   # a point-like segment
    rel = points[None, :, :] - starts[:, None, :]
    along = np.clip(np.einsum("sqk,sk->sq", rel, direction) / length2[:, None], 0.0, 1.0)
    foot = starts[:, None, :] + along[..., None] * direction[:, None, :]
    return np.linalg.norm(points[None, :, :] - foot, axis=-1)


def fan_distances(apex, points, ends):
    """Distances (..., S, Q) of points (..., Q, 3) to each segment apex (..., 3) -> ends (..., S, 3),
    batched over any leading axes (one fan per apex).

    The segments share their start, so products of the points' offsets
    from it and the segment vectors give every projection and cross product:
    no (S, Q, 3) temporaries.  The distance is the hypotenuse of the part
    normal to the segment (|d x o| / |d|) and the part beyond its ends, each
    computed without squaring away small differences, so a point on the
    segment is at distance ~1e-16 of the offsets, not its square root.
    The (..., S, Q) arrays are updated in place where that keeps the same values in the same
    order (5 to 10 % faster on the Table 1 rows' chords than a fresh array per step)."""
    apex = np.asarray(apex, dtype=float)[..., None, :]   # float: the arrays below are divided in place
    offsets = np.asarray(points, dtype=float) - apex
    vectors = np.asarray(ends, dtype=float) - apex
    size = np.maximum(np.linalg.norm(vectors, axis=-1), 1e-12)[..., None]   # a point-like segment
    along = np.matmul(vectors, np.swapaxes(offsets, -1, -2))
    along /= size
    normal2 = term = None   # |d x o|^2: the sum of the cross products' squared components
    for i, j in ((1, 2), (2, 0), (0, 1)):
        product = np.multiply(vectors[..., :, i, None], offsets[..., None, :, j], out=term)
        product -= vectors[..., :, j, None] * offsets[..., None, :, i]
        product *= product
        if normal2 is None:
            normal2, term = product, np.empty_like(product)
        else:
            normal2 += product
    beyond = np.maximum(np.negative(along), 0.0)   # before the start, plus past the end
    along -= size
    beyond += np.maximum(along, 0.0, out=along)
    normal2 /= size * size
    beyond *= beyond
    normal2 += beyond
    return np.sqrt(normal2, out=normal2)   # np.hypot costs 13 times as much


def point_segment_distance(queries, starts, ends):
    """Distance from each query (q, 3) to the nearest of the segments (s, 3)-(s, 3)."""
    return segment_distances(np.atleast_2d(queries), starts, ends).min(axis=0)


def distance_to_polyline(queries, points, closed):
    points = np.asarray(points, dtype=float)
    ends = np.roll(points, -1, axis=0) if closed else points[1:]
    starts = points if closed else points[:-1]
    return point_segment_distance(np.asarray(queries, dtype=float), starts, ends)


def resample(points, closed, spacing, keep=()):
    """Resample to about `spacing` mm between points, keeping the vertices in `keep` exactly.

    Each stretch between two kept vertices is split into equal arc-length
    parts, so crossing points stay vertices.  Returns (new points, new index
    of each kept vertex, in the order given).
    """
    points = np.asarray(points, dtype=float)
    n = len(points)
    anchors = sorted(set(int(k) for k in keep))
    if not anchors or (not closed and anchors[0] != 0):
        anchors = [0] + anchors
    if not closed and anchors[-1] != n - 1:
        anchors.append(n - 1)
    cyclic = np.vstack([points, points[:1]]) if closed else points
    arc = arc_lengths(cyclic)
    total = arc[-1]
    stops = anchors + ([anchors[0] + n] if closed else [])
    out, new_index = [], {}
    for start, stop in zip(stops[:-1], stops[1:]):
        a0 = arc[start] if start <= n else arc[start - n] + total
        a1 = arc[stop] if stop <= n else arc[stop - n] + total
        pieces = max(1, int(math.ceil((a1 - a0) / spacing - 1e-9)))
        new_index[start % n] = len(out)
        for k in range(pieces):
            out.append(_at_arclength(cyclic, arc, total, closed, a0 + (a1 - a0) * k / pieces))
    if not closed:
        new_index[n - 1] = len(out)
        out.append(points[-1])
    # kept vertices are copied, not interpolated, so they stay bit-exact
    out = np.array(out)
    for old, new in new_index.items():
        out[new] = points[old]
    return out, [new_index[int(k)] for k in keep]


def _at_arclength(cyclic, arc, total, closed, s):
    if closed:
        s = s % total if total > 0 else 0.0
    i = int(np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(arc) - 2))
    span = arc[i + 1] - arc[i]
    t = (s - arc[i]) / span if span > 0 else 0.0
    return cyclic[i] + t * (cyclic[i + 1] - cyclic[i])


def clean(points, closed, tolerance):
    """Drop consecutive points closer than `tolerance` (and a repeated first point of a loop)."""
    points = np.asarray(points, dtype=float)
    kept = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - kept[-1]) > tolerance:
            kept.append(p)
    if closed and len(kept) > 1 and np.linalg.norm(kept[-1] - kept[0]) <= tolerance:
        kept.pop()
    return np.array(kept)
