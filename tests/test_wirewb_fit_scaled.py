"""Issue 12: a drawing scaled to metres (its curves sampled every 2 mm, far more densely than
their curvature needs) is thinned like dense input, so its fit does not grow with the square of
its length; the thinning itself checked against a plain walk."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from conftest import shared_path
from test_wirewb_fit_split import EPS, MACHINE, traced
from WireWorkbench.geometry.polyline import distance_to_polyline
from WireWorkbench.geometry.wire_io import read_svg
from WireWorkbench.tuneit import segmentation
from WireWorkbench.tuneit.fitting import fit_wire, open_in_longest_line, subdivided

BREAKS = MACHINE.min_line_mm / 2    # fit_wire's first break spacing


def chord_distance(point, a, b):
    """Distance of ``point`` to the segment a-b, written here."""
    t = np.clip(np.dot(point - a, b - a) / max(np.dot(b - a, b - a), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(point - (a + t * (b - a))))


def plain_thinning(points, tolerance):
    """segmentation.thinned's rule (edges of any length) walked one end at a time: the kept
    vertices and the largest distance of a dropped vertex to its chord."""
    kept, gap, a, n = [0], 0.0, 0, len(points) - 1
    while a < n:
        b = a + 1
        while b + 1 <= n and max(chord_distance(points[m], points[a], points[b + 1])
                                 for m in range(a + 1, b + 1)) <= tolerance:
            b += 1
        gap = max([gap] + [chord_distance(points[m], points[a], points[b]) for m in range(a + 1, b)])
        kept.append(b)
        a = b
    return kept, gap


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=3, max_size=60),
       st.floats(0.01, 2.0))
def test_thinning_in_doubling_windows_is_the_plain_walk(steps, tolerance):
    points = np.cumsum(np.column_stack([np.array(steps), np.zeros(len(steps))]) + (5.0, 0.0, 0.0), axis=0)
    keep, gap = segmentation.thinned(points, tolerance)
    kept, plain_gap = plain_thinning(points, tolerance)
    assert list(keep) == kept
    assert math.isclose(gap, plain_gap, abs_tol=1e-12)


def test_a_drawing_scaled_to_metres_is_oversampled_and_a_sparse_curve_is_not():
    leaf = read_svg(shared_path("curves", "2d", "lucide", "leaf.svg"), scale=40)[0]
    assert segmentation.oversampled(leaf.points, BREAKS)              # 2.2 m, a sample every 2 mm
    small = read_svg(shared_path("curves", "2d", "lucide", "leaf.svg"), scale=10)[0]
    assert not segmentation.oversampled(small.points, BREAKS)         # 0.56 m: its samples carry its shape
    corners = np.array([[0, 0, 0], [100, 0, 0], [100, 80, 0], [0, 80, 0.0]])
    assert not segmentation.oversampled(corners, BREAKS)


def test_a_scaled_drawing_is_within_eps_everywhere_and_near_the_dp_on_every_vertex():
    """lucide's leaf scaled 40 times (2.2 m): thinned, every input point within eps of the chain
    traced from its own geometry, energy at most 2 % above the DP on every vertex (+1.8 %
    measured; bench/fitting.py's scale sweep has the others)."""
    leaf = read_svg(shared_path("curves", "2d", "lucide", "leaf.svg"), scale=40)[0]
    fit = fit_wire(leaf.points, leaf.closed, MACHINE, EPS)
    truth = distance_to_polyline(leaf.points, traced(fit.segments), False)
    assert truth.max() <= EPS + 1e-6 and fit.feasible
    dense = subdivided(leaf.points, leaf.closed, fit.max_edge)
    vertices = open_in_longest_line(dense, EPS, MACHINE.min_line_mm)[0] if leaf.closed else dense
    every = segmentation._refined_dp(vertices, MACHINE, EPS, MACHINE.min_line_mm, None,
                                     segmentation.break_points(vertices, MACHINE.min_line_mm / 2))
    assert fit.energy <= every.energy * 1.02
