"""Candidate fabricable segments of Tune-It section 4 grown by compiled loops, where numba is installed.

segmentation grows the chords and the G1 arcs of many starts at once in numpy: every window
of ends is evaluated in full arrays (for the arcs about 30 array passes per (arc, vertex)),
and a start's ends past its first failure are measured before the failure is known (for the
arcs 1.8 times the distances the usable ones need on Tune-It's Table 1 rows).  These loops
measure each candidate once, end after end, and stop a start at its first failure, with the
same candidates: a chord's E is the largest distance of the vertices it spans
(polyline.fan_distances, one vertex at a time); an arc's E is measured edge by edge along the
whole input (primitives.edge_errors: exact in the plane, an upper bound in 3D) where the numpy
kernel decides by a bound and measures only the open cases.  tests/test_wirewb_fit_batched.py
sets both against primitives one start or one arc at a time.

Without numba (FreeCAD bundles that do not ship it) ``available()`` is False and segmentation
runs its numpy kernels.  numba is imported at the first fit, not with the workbench (loading it
takes about 0.4 s), and the compiled code is cached beside this file (or in the user's cache
where that is not writable): only the first fit on a machine pays the compilation (about 2 s;
the fit panel loads it in a thread while FreeCAD keeps painting: ``available()``).
"""
import collections
import functools
import importlib.util
import math
import threading
import warnings

import numpy as np

from .primitives import TINY

ENABLED = True   # False: segmentation runs its numpy kernels (the tests and bench/fitting.py compare both)
ROW_ARCS = 32    # room for this many arcs per start in the first buffers (about 15 on Table 1's rows)
ROW_CHORDS = 16  # the same for chords (about 4 forward per start)
_LOADING = threading.Lock()
_KERNELS = []    # [Kernels or None] once _compiled has tried
Kernels = collections.namedtuple("Kernels", "arcs chords")


def available():
    """True where the compiled loops run: numba installed and loading, and ENABLED."""
    return ENABLED and _compiled() is not None


def grow_arcs(points, weights, breaks, starts, frames, eps):
    """The G1 arcs from break ``starts[r]`` in its tangent frame ``frames[r]`` (t, e1, e2; rows
    of (R, 3, 3)) to the breaks after it, up to each start's first end with E > eps (an end on
    the tangent line has no arc and does not stop it): flat arrays (rows, end breaks, E, radius,
    sweep, exit tangents (P, 3), weighted interior distance sums) of the arcs with E <= eps, by
    row and then end."""
    points, weights, frames = (np.ascontiguousarray(a, dtype=float) for a in (points, weights, frames))
    breaks, starts = (np.ascontiguousarray(a, dtype=np.int64) for a in (breaks, starts))
    offsets = np.empty((len(points) + 1, 3))   # scratch: one row's vertex offsets in its frame
    ends, columns = _in_buffers(_compiled().arcs, len(starts), ROW_ARCS, 7,
                                points, weights, breaks, starts, frames, float(eps), offsets)
    return ends[0], ends[1], columns[0], columns[1], columns[2], columns[3:6].T, columns[6]


def grow_chords(points, weights, breaks, eps, min_length, starts):
    """segmentation.forward_chords of breaks 0 .. starts - 1: (first, last break, lengths,
    errors, weighted interior sums) of the chords up to each start's first with E > eps, those
    at least ``min_length`` long, by start and then end."""
    points, weights = (np.ascontiguousarray(a, dtype=float) for a in (points, weights))
    ends, columns = _in_buffers(_compiled().chords, starts, ROW_CHORDS, 3, points, weights,
                                np.ascontiguousarray(breaks, dtype=np.int64), float(eps), float(min_length),
                                int(starts))
    return ends[0], ends[1], columns[0], columns[1], columns[2]


def _in_buffers(kernel, rows, per_row, floats, *args):
    """(2, N) integers and (floats, N) values a kernel writes for rows 0 .. rows - 1, into buffers
    made here (numpy's, so tracemalloc counts them): as many rows at a time as they hold, doubled
    when one row's candidates do not fit (the kernel returns its count and the first row it did
    not write)."""
    capacity, row, parts = max(1, per_row * rows), 0, []
    while row < rows:
        ends, columns = np.empty((2, capacity), np.int64), np.empty((floats, capacity))
        count, after = kernel(*args, row, ends, columns)
        if after == row:
            capacity *= 2
            continue
        parts.append((ends[:, :count], columns[:, :count]))
        row = after
    if not parts:
        return np.zeros((2, 0), np.int64), np.zeros((floats, 0))
    return tuple(np.concatenate(c, axis=1) for c in zip(*parts))


def _chords(points, weights, breaks, eps, min_length, rows, first_row, ends, columns):
    """grow_chords' loop from start ``first_row`` on, into ``ends`` (first, last break) and
    ``columns`` (length, E, sum): (their count, the first start not written for want of room).
    Each vertex's distance to the chord as polyline.fan_distances takes it: the part normal to
    the chord and the part beyond its ends."""
    count, capacity = 0, ends.shape[1]
    for row in range(first_row, rows):
        row_count, apex = count, breaks[row]
        for end in range(row + 1, len(breaks)):
            last = breaks[end]
            d0, d1, d2 = (points[last, 0] - points[apex, 0], points[last, 1] - points[apex, 1],
                          points[last, 2] - points[apex, 2])
            size = max(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), 1e-12)   # a point-like chord
            error, total = 0.0, 0.0
            for vertex in range(apex + 1, last):
                o0, o1, o2 = (points[vertex, 0] - points[apex, 0], points[vertex, 1] - points[apex, 1],
                              points[vertex, 2] - points[apex, 2])
                along = (d0 * o0 + d1 * o1 + d2 * o2) / size
                c0, c1, c2 = d1 * o2 - d2 * o1, d2 * o0 - d0 * o2, d0 * o1 - d1 * o0
                beyond = max(-along, 0.0) + max(along - size, 0.0)
                dist = math.sqrt((c0 * c0 + c1 * c1 + c2 * c2) / (size * size) + beyond * beyond)
                error = max(error, dist)
                if error > eps:
                    break   # failed whatever the rest
                total += dist * weights[vertex]
            if error > eps:
                break   # the start's first failure: its growth stops
            if size >= min_length:
                if count == capacity:
                    return row_count, row   # this start again, into the next buffers
                ends[0, count], ends[1, count] = row, end
                columns[0, count], columns[1, count], columns[2, count] = size, error, total
                count += 1
    return count, rows


def _edge_error(first_a, second_a, height_a, dist_a, first_b, second_b, height_b, dist_b, radius):
    """primitives.edge_errors of one edge (its ends' coordinates about the centre)."""
    run, rise = first_b - first_a, second_b - second_a
    length2 = run * run + rise * rise
    toward = first_a * run + second_a * rise
    if toward < 0.0 < toward + length2:
        cross = first_a * second_b - second_a * first_b
        least2 = cross * cross / max(length2, TINY * TINY)
    else:
        least2 = min(first_a * first_a + second_a * second_a, first_b * first_b + second_b * second_b)
    least = math.sqrt(least2)
    farther = max(dist_a, dist_b)
    if least >= radius:
        return farther
    deepest = math.sqrt((radius - least) ** 2 + max(height_a * height_a, height_b * height_b))
    if least > 0.0:
        deepest = min(deepest, farther + length2 / (8.0 * least))
    return max(farther, deepest)


def _arcs(points, weights, breaks, starts, frames, eps, offsets, first_row, ends, columns):
    """grow_arcs' loop from row ``first_row`` on, into ``ends`` (row, end break) and ``columns``
    (E, radius, sweep, the exit tangent, sum) of the arcs: (their count, the first row not
    written for want of room)."""
    count, capacity = 0, ends.shape[1]
    for row in range(first_row, len(starts)):
        row_count = count
        apex = breaks[starts[row]]
        known = 0   # offsets computed for vertices 1 .. known
        for end in range(starts[row] + 1, len(breaks)):
            reach = breaks[end] - apex
            while known < reach:
                known += 1
                vertex = apex + known   # at most the last vertex: breaks[end] is
                for axis in range(3):
                    offsets[known, axis] = (frames[row, axis, 0] * (points[vertex, 0] - points[apex, 0])
                                            + frames[row, axis, 1] * (points[vertex, 1] - points[apex, 1])
                                            + frames[row, axis, 2] * (points[vertex, 2] - points[apex, 2]))
            # the circle through the end, tangent to t at the start (segmentation._end_circles)
            along, across1, across2 = offsets[reach, 0], offsets[reach, 1], offsets[reach, 2]
            offset2 = across1 * across1 + across2 * across2
            offset = math.sqrt(offset2)
            chord2 = along * along + offset2
            if not offset > 1e-9 * max(math.sqrt(chord2), TINY):
                continue   # the end on the tangent line: no arc
            radius = chord2 / (2.0 * offset)
            sweep = math.atan2(along, radius - offset)
            if sweep < 0.0:
                sweep += 2.0 * math.pi
            if not sweep > 1e-9:
                continue
            cos_n, sin_n = across1 / offset, across2 / offset
            # each vertex about the centre (first, second, height) and its distance to the circle;
            # E: infinite unless the vertices advance, by less than pi per edge, without passing
            # the start again (segmentation._swept_errors), else the largest edge error
            error, total = 0.0, 0.0
            first_a, second_a, height_a, dist_a = radius, 0.0, 0.0, 0.0   # the start
            for column in range(1, reach + 1):
                u, v = offsets[column, 1], offsets[column, 2]
                inward = cos_n * u + sin_n * v
                height = cos_n * v - sin_n * u
                first, second = radius - inward, offsets[column, 0]
                rho = math.sqrt(first * first + second * second)
                gap = (inward * (inward - 2.0 * radius) + second * second) / (rho + radius)   # rho - R, as
                dist = math.sqrt(height * height + gap * gap)                               # _circle_distances
                if first_a * second - second_a * first <= 0.0 or (second_a < 0.0 <= second):
                    error = math.inf
                    break
                error = max(error, _edge_error(first_a, second_a, height_a, dist_a,
                                               first, second, height, dist, radius))
                if error > eps:
                    break   # failed whatever the rest
                if column < reach:
                    total += dist * weights[apex + column]
                first_a, second_a, height_a, dist_a = first, second, height, dist
            if error > eps:
                break   # the start's first failure: its growth stops
            if count == capacity:
                return row_count, row   # this row again, into the next buffers
            ends[0, count], ends[1, count] = row, end
            columns[0, count], columns[1, count], columns[2, count] = error, radius, sweep
            # the start tangent turned by the sweep towards the inward normal (segmentation._exit_tangents)
            for axis in range(3):
                columns[3 + axis, count] = (math.cos(sweep) * frames[row, 0, axis] + math.sin(sweep)
                                            * (cos_n * frames[row, 1, axis] + sin_n * frames[row, 2, axis]))
            columns[6, count] = total
            count += 1
    return count, len(starts)


def _compiled():
    """The compiled loops (Kernels), or None without a numba that loads and compiles them
    (segmentation then runs numpy): made at the first call, from the cache after the first time
    on a machine; a call from another thread meanwhile (a recompute while the fit panel loads
    them) waits."""
    with _LOADING:
        if not _KERNELS:
            _KERNELS.append(_compile())
        return _KERNELS[0]


def _compile():
    global _edge_error
    if importlib.util.find_spec("numba") is None:
        return None
    try:
        import numba
        from numba import float64, int64, types
    except Exception as exc:   # installed but not loading here (built for another numpy, a broken llvmlite)
        warnings.warn("WireWorkbench: numba does not load (%s); fitting in numpy" % exc)
        return None
    jit = functools.partial(numba.njit, cache=True, nogil=True)   # nogil: other threads run meanwhile
    found = types.UniTuple(int64, 2)   # (count, the first row not written)
    vectors, values, indices = float64[:, ::1], float64[::1], int64[::1]
    try:
        # _arcs calls _edge_error: compiled before it (from its Python function if compiled already)
        _edge_error = jit(float64(*[float64] * 9))(getattr(_edge_error, "py_func", _edge_error))
        arcs = jit(found(vectors, values, indices, indices, float64[:, :, ::1], float64, vectors, int64,
                         int64[:, ::1], vectors))(_arcs)
        chords = jit(found(vectors, values, indices, float64, float64, int64, int64, int64[:, ::1], vectors))(_chords)
    except Exception as exc:   # a numba release that cannot compile them: the numpy kernels do the same
        warnings.warn("WireWorkbench: numba could not compile the candidate growth (%s); fitting in numpy" % exc)
        return None
    return Kernels(arcs, chords)
