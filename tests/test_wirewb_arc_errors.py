"""The fitting error E of a G1 arc (primitives.arc_errors) against a second computation: the
arc traced at many angles, each point's distance to the input edge under it and to the whole
input polyline, and the input edges traced the same way against the arc.  E is measured along
the input's edges, where the arc bulges away from an edge passing inside its circle, not only
at the input's vertices (before, the Leaf row of Tune-It Table 1 was 0.648 mm from its input
with eps 0.6)."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from WireWorkbench.geometry.polyline import point_segment_distance
from WireWorkbench.tuneit.primitives import arc_errors, g1_arcs

TRACE = 4000   # arc points per input edge


def noisy_arc(seed, count, radius, sweep_deg, noise, lift):
    """Vertices along a circle arc of ``radius``, off it by up to ``noise`` mm in its plane and
    ``lift`` mm out of it, the first and last on it; and the start tangent, tilted by the lift."""
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0.0, math.radians(sweep_deg), count))
    angles[0], angles[-1] = 0.0, math.radians(sweep_deg)
    radial = radius + rng.uniform(-noise, noise, count)
    heights = rng.uniform(-lift, lift, count)
    radial[[0, -1]], heights[[0, -1]] = radius, 0.0
    points = np.column_stack([radial * np.cos(angles), radial * np.sin(angles), heights])
    tangent = np.array([0.0, 1.0, lift / radius])
    return points, tangent / np.linalg.norm(tangent)


def traced_errors(points, arcs):
    """(largest distance of the arc from each traversed input edge over that edge's angles, from
    the whole input polyline, and of the input edges from the arc, each edge traced TRACE times;
    the angles the edges span about the arc's centre)."""
    centre, start = arcs.centre[0], arcs.start[0]
    first_axis = (start - centre) / arcs.radius[0]
    second_axis = arcs.tangent[0]
    relative = points - centre
    angles = np.mod(np.arctan2(relative @ second_axis, relative @ first_axis), 2 * math.pi)
    angles[0], angles[-1] = 0.0, arcs.sweep[0]
    own = whole = 0.0
    fraction = np.linspace(0.0, 1.0, TRACE)[:, None]
    for a, b, angle_a, angle_b in zip(points[:-1], points[1:], angles[:-1], angles[1:]):
        theta = angle_a + fraction * (angle_b - angle_a)
        on_arc = centre + arcs.radius[0] * (np.cos(theta) * first_axis + np.sin(theta) * second_axis)
        own = max(own, point_segment_distance(on_arc, a[None], b[None]).max())
        whole = max(whole, point_segment_distance(on_arc, points[:-1], points[1:]).max())
    on_edges = (points[:-1, None, :] + fraction[None] * (points[1:] - points[:-1])[:, None, :]).reshape(-1, 3)
    to_arc = arcs.distance(on_edges).max()
    return own, whole, to_arc, np.diff(angles)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10 ** 6), st.integers(3, 14), st.floats(4.0, 60.0), st.floats(20.0, 300.0),
       st.floats(0.0, 0.6), st.sampled_from([0.0, 0.0, 0.2, 0.5]))
def test_arc_error_bounds_the_arc_and_its_input_edges_both_ways(seed, count, radius, sweep_deg, noise, lift):
    points, tangent = noisy_arc(seed, count, radius, sweep_deg, noise, lift)
    arcs, valid = g1_arcs(points[0], tangent, points[-1:])
    assert valid[0]
    error = arc_errors(points, 0, np.array([count - 1]), arcs)[0][0]
    own, whole, to_arc, steps = traced_errors(points, arcs)
    if steps.min() <= 1e-9 or steps.max() >= math.pi - 1e-9:
        assert error == np.inf   # vertices going back, or an edge spanning half the circle: no fit
        return
    assert np.isfinite(error)
    tolerance = 1e-9 + 2.0 * arcs.radius[0] * arcs.sweep[0] / (TRACE * (count - 1))   # the tracing's step
    assert error >= max(whole, to_arc) - 1e-9   # the arc within E of its input, and the input of it
    if lift == 0.0:
        assert error <= max(own, to_arc) + tolerance   # planar: exactly the distance to the edge under it


def test_an_edge_dipping_inside_the_circle_counts_its_middle():
    # two vertices 0.5 mm inside a 10 mm circle, 3.5 mm apart: the arc between them is
    # 10 - 9.5 cos(half their angle) from the edge, more than 0.5 mm at either vertex
    half = math.asin(1.75 / 9.5)
    angles = np.array([0.0, 0.4, 0.4 + 2 * half, 0.4 + 2 * half + 0.4])
    radial = np.array([10.0, 9.5, 9.5, 10.0])
    points = np.column_stack([radial * np.cos(angles), radial * np.sin(angles), np.zeros(4)])
    arcs, _ = g1_arcs(points[0], np.array([0.0, 1.0, 0.0]), points[-1:])
    error = arc_errors(points, 0, np.array([3]), arcs)[0][0]
    assert abs(error - (10.0 - 9.5 * math.cos(half))) < 1e-9
    assert error > 0.66
