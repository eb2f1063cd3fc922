"""Issue 12: a drawing scaled to metres (its curves sampled every 2 mm, far more densely than
their curvature needs) is thinned like dense input, so its fit does not grow with the square of
its length; the thinning itself checked against a plain walk written here."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from conftest import shared_path
from test_wirewb_fit_split import EPS, MACHINE, both_ways
from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry import wire_io
from WireWorkbench.tuneit import segmentation
from WireWorkbench.tuneit.fitting import fit_wire, open_in_longest_line, subdivided
from WireWorkbench.tuneit.primitives import line_errors

BREAKS = MACHINE.min_line_mm / 2    # fit_wire's first break spacing


def chord_distances(points, a, b):
    """Distances of points a+1 .. b-1 to the segment from point a to point b, written here."""
    start, direction = points[a], points[b] - points[a]
    t = np.clip((points[a + 1:b] - start) @ direction / max(direction @ direction, 1e-300), 0.0, 1.0)
    return np.linalg.norm(points[a + 1:b] - (start + t[:, None] * direction), axis=1)


def chord_errors(points, a, b):
    """Distances of points a+1 .. b-1 to the chord from point a to point b, as the fitter's
    chord errors measure them (primitives.line_errors)."""
    return line_errors(points, a, np.array([b]))[1][0][:max(b - a - 1, 0)]


def plain_thinning(points, tolerance, spacing, distances=chord_distances):
    """segmentation.thinned's rule walked one end at a time: from each kept vertex the chord
    grows while it stays within ``spacing`` along the wire and THIN_WINDOW vertices and every
    vertex it skips is within ``tolerance`` (``distances``); the kept vertices and the largest
    such distance."""
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    kept, gap, a, n = [0], 0.0, 0, len(points) - 1
    while a < n:
        b = a + 1
        while b + 1 <= n and along[b + 1] - along[a] <= spacing * (1 + 1e-9) and \
                b + 1 - a <= segmentation.THIN_WINDOW and distances(points, a, b + 1).max() <= tolerance:
            b += 1
        gap = max(gap, distances(points, a, b).max(initial=0.0))
        kept.append(b)
        a = b
    return kept, gap


def gentle_curve(count, step, bend):
    """``count`` points ``step`` mm apart along a curve turning ``bend`` rad per point."""
    heading = np.cumsum(np.full(count - 1, bend))
    return np.vstack([np.zeros(3), np.cumsum(step * np.column_stack(
        [np.cos(heading), np.sin(heading), np.zeros(count - 1)]), axis=0)])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10 ** 6), st.sampled_from([1e-12, 1e-9, 1e-3]), st.sampled_from([5.0, math.inf]))
def test_thinning_of_collinear_points_with_repeats_is_the_plain_walk(seed, tolerance, spacing):
    # thinned's batched first check (is the next vertex surely kept?) on its hardest input: points
    # on one line, some repeated, at tolerances just above rounding (at 0 only the rounding of
    # one product or another tells kept from dropped: there thinned falls back to its window walk
    # wherever the batched check is not sure by 1e-12 mm); the walk one end at a time measures
    # with the fitter's chord errors (primitives.line_errors)
    rng = np.random.default_rng(seed)
    steps = np.where(rng.random(60) < 0.2, 0.0, rng.uniform(0.1, 3.0, 60))
    turns = np.where(rng.random(60) < 0.15, rng.normal(0.0, 0.5, 60), 0.0)
    points = np.column_stack([np.cumsum(steps), np.cumsum(turns * steps), np.zeros(60)])
    keep, gap = segmentation.thinned(points, tolerance, spacing)
    kept, plain_gap = plain_thinning(points, tolerance, spacing, chord_errors)
    assert list(keep) == kept
    assert gap == pytest.approx(plain_gap, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(20, 400), st.floats(0.05, 2.0), st.floats(-0.02, 0.02), st.floats(1e-3, 0.3),
       st.sampled_from([5.0, 40.0, math.inf]))
def test_thinning_in_doubling_windows_is_the_plain_walk(count, step, bend, tolerance, spacing):
    points = gentle_curve(count, step, bend)
    keep, gap = segmentation.thinned(points, tolerance, spacing)
    kept, plain_gap = plain_thinning(points, tolerance, spacing)
    assert list(keep) == kept
    assert math.isclose(gap, plain_gap, abs_tol=1e-12)


def test_thinning_chords_grow_past_the_first_window_and_stop_at_the_last():
    arc = gentle_curve(600, 0.5, 1e-4)                # sagitta of 100 points: 3e-3 mm
    keep = segmentation.thinned(arc, 0.01, math.inf)[0]
    assert np.diff(keep).max() > segmentation.FIRST_WINDOW
    assert list(keep) == plain_thinning(arc, 0.01, math.inf)[0]
    line = gentle_curve(600, 0.5, 0.0)
    assert list(segmentation.thinned(line, 0.01, math.inf)[0]) == [0, 256, 512, 599]


def test_a_drawing_scaled_past_the_threshold_is_oversampled_and_the_rows_are_not():
    leaf = shared_path("curves", "2d", "lucide", "leaf.svg")
    assert not segmentation.oversampled(wire_io.read_svg(leaf, scale=20)[0].points, BREAKS)   # keeps 71 %
    assert segmentation.oversampled(wire_io.read_svg(leaf, scale=30)[0].points, BREAKS)       # keeps 48 %
    for name, count, length in (("repulsive_nice_trefoil.obj", 157, 3304.2),      # Table 1's Ma
                                ("fab3dwire_horse_bull_controls_0.obj", 313, 3307.8)):   # and Bull
        curve = wire_io.read_wires(shared_path("curves", "3d", name))[0]
        row = wire_io.resampled(wire_io.scaled(curve, length / curve.length()), count)
        assert not segmentation.oversampled(row.points, BREAKS)


def fitted_vertices(points, closed, fit):
    """The points fit_wire chose among: edges split to its max_edge, a closed wire opened as it does."""
    dense = subdivided(points, closed, fit.max_edge)
    return open_in_longest_line(dense, EPS, fit.max_edge)[0] if closed else dense


def every_vertex_energy(points, closed, fit):
    """The DP on every vertex of the points fit_wire chose among."""
    vertices = fitted_vertices(points, closed, fit)
    return segmentation._refined_dp(vertices, MACHINE, EPS, MACHINE.min_line_mm, None,
                                    segmentation.break_points(vertices, fit.max_edge)).energy


def test_a_scaled_drawing_is_thinned_within_eps_everywhere_and_near_the_dp_on_every_vertex(monkeypatch):
    """lucide's leaf scaled 30 times (1.7 m): thinned with the scaled levels, the input and the
    chain traced from its own geometry within eps of each other both ways, the reported error
    the true one, energy at most 1 % above the DP on every vertex."""
    leaf = wire_io.read_svg(shared_path("curves", "2d", "lucide", "leaf.svg"), scale=30)[0]
    levels = []
    thinned_dp = segmentation._thinned_dp
    monkeypatch.setattr(segmentation, "_thinned_dp", lambda *args: levels.append(args[6]) or thinned_dp(*args))
    fit = fit_wire(leaf.points, leaf.closed, MACHINE, EPS)
    assert levels == [segmentation.SCALED_LEVELS]
    truth = both_ways(leaf.points, leaf.closed, fit.segments)
    assert truth <= EPS + 1e-6 and fit.feasible
    assert fit.max_error == pytest.approx(truth, abs=1e-3)
    monkeypatch.undo()
    assert fit.energy <= every_vertex_energy(leaf.points, leaf.closed, fit) * 1.01


def test_a_level_without_a_chain_leaves_the_best_chain_found_before_it(monkeypatch):
    """The thinned DP's second run finds no chain: the first run's chain, rebuilt on the input,
    is the answer, within eps, scored on the input."""
    leaf = wire_io.read_svg(shared_path("curves", "2d", "lucide", "leaf.svg"), scale=30)[0]
    calls, dp_over = [], segmentation._dp_over

    def failing_second(*args):
        calls.append(len(args[5]))
        if len(calls) == 2:
            raise WireWBError("no chain here")
        return dp_over(*args)
    monkeypatch.setattr(segmentation, "_dp_over", failing_second)
    fit = fit_wire(leaf.points, leaf.closed, MACHINE, EPS)
    assert len(calls) == 2
    assert both_ways(leaf.points, leaf.closed, fit.segments) <= EPS + 1e-6 and fit.feasible
    energy = segmentation.chain_energy(fit.segments, fitted_vertices(leaf.points, leaf.closed, fit),
                                       MACHINE.min_line_mm)
    assert fit.energy == pytest.approx(energy, rel=1e-9)
