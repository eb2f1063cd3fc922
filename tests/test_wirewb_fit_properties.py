"""Fitting (Tune-It 4) on random smooth and jagged wires, 2D and 3D: every
input point within epsilon of the chain, every constraint of 3.1 met, the
bend program's replay on the chain, the DP never worse than the baseline."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.bending_setting import BendingMachine, bend_angles
from WireWorkbench.tuneit.fitting import chain_distances, fit_wire, open_in_longest_line, subdivided
from WireWorkbench.tuneit.segmentation import chain_energy

MACHINE = BendingMachine.from_profile(load_machine("tuneit-desktop"))
EPS = 0.6


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def smooth_wire(pieces, spacing, planar):
    """A G1 curve of constant-curvature pieces (radius >= 25 mm, so lines of
    L_min always fit within epsilon), sampled every ``spacing`` mm; in 3D the
    bend plane turns about the heading between pieces."""
    position, heading, normal = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    points = [position.copy()]
    for length, radius, sign, twist in pieces:
        if not planar:
            normal = rotation(heading, twist) @ normal
        steps = max(1, int(round(length / spacing)))
        turn = sign * (length / steps) / radius
        for _ in range(steps):
            heading = rotation(normal, turn / 2) @ heading     # midpoint rule: chords of the arc
            position = position + (length / steps) * heading
            heading = rotation(normal, turn / 2) @ heading
            points.append(position.copy())
    return np.array(points)


def jagged_wire(edges, planar):
    """A polyline with edges >= L_min and turns <= 100 deg: fabricable as is."""
    position, heading, normal = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    points = [position.copy()]
    for length, turn, twist in edges:
        if not planar:
            normal = rotation(heading, twist) @ normal
        heading = rotation(normal, turn) @ heading
        position = position + length * heading
        points.append(position.copy())
    return np.array(points)


def assert_fabricable_fit(points, result, closed=False):
    chain = result.segments
    # every input point within epsilon of the chain (checked here from scratch)
    assert chain_distances(points, chain).max() <= EPS + 1e-9
    assert result.max_error <= EPS + 1e-9
    for before, after in zip(chain, chain[1:]):
        assert np.allclose(before.end, after.start, atol=1e-9)          # shared end points
    assert np.allclose(chain[0].start, points[0]) or closed
    for index, seg in enumerate(chain):
        if seg.kind == "line":
            assert seg.length >= MACHINE.min_line_mm - 1e-9
        else:
            before = chain[index - 1]
            assert index > 0 and before.kind == "line"
            assert np.allclose(before.tangent_out, seg.tangent_in, atol=1e-12)   # G1
            assert seg.method == ("strike" if seg.radius < MACHINE.min_radius_mm else "interpolated")
    assert max(bend_angles(chain) or [0.0]) <= MACHINE.max_bend_deg + 1e-9
    assert result.replay_deviation() <= 1e-6
    assert not result.problems
    # the reported energy is the energy of the chain on the points it was selected on
    dense = subdivided(points, closed, result.max_edge)
    opened = open_in_longest_line(dense, EPS)[0] if closed else dense
    assert abs(chain_energy(chain, opened, MACHINE.min_line_mm) - result.energy) < 1e-6


def assert_dp_not_worse(dp, baseline):
    """The DP's minimum is over fabricable chains within epsilon: it is never
    above a fabricable baseline, and an unfabricable baseline counts as
    infinite (its plain energy may be lower because it breaks constraints)."""
    assert dp.constrained_energy <= baseline.constrained_energy + 1e-6
    if baseline.feasible:
        assert dp.energy <= baseline.energy + 1e-6


# integers scaled to mm and radians: small examples, so hypothesis never runs out of buffer
piece = st.tuples(st.integers(20, 90), st.integers(25, 150), st.sampled_from([-1, 1]),
                  st.integers(-20, 20).map(lambda k: k / 10.0))
edge = st.tuples(st.integers(75, 400).map(lambda k: k / 10.0),
                 st.integers(-170, 170).map(lambda k: k / 100.0),
                 st.integers(-20, 20).map(lambda k: k / 10.0))
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.data_too_large, HealthCheck.too_slow])


@settings(max_examples=12, **SETTINGS)
@given(st.lists(piece, min_size=2, max_size=5), st.integers(20, 60).map(lambda k: k / 10.0),
       st.booleans())
def test_smooth_wires_fit_fabricably(pieces, spacing, planar):
    points = smooth_wire(pieces, spacing, planar)
    result = fit_wire(points, False, load_machine("tuneit-desktop"), EPS)
    assert_fabricable_fit(points, result)
    baseline = fit_wire(points, False, load_machine("tuneit-desktop"), EPS, "baseline")
    assert_dp_not_worse(result, baseline)


@settings(max_examples=12, **SETTINGS)
@given(st.lists(edge, min_size=2, max_size=12), st.booleans())
def test_jagged_wires_fit_fabricably(edges, planar):
    points = jagged_wire(edges, planar)
    result = fit_wire(points, False, load_machine("tuneit-desktop"), EPS)
    assert_fabricable_fit(points, result)
    baseline = fit_wire(points, False, load_machine("tuneit-desktop"), EPS, "baseline")
    assert_dp_not_worse(result, baseline)


@settings(max_examples=6, **SETTINGS)
@given(st.integers(30, 120), st.integers(6, 16).map(lambda k: k / 10.0), st.integers(5, 9))
def test_closed_polygons_fit_with_one_line_per_side(radius, stretch, sides):
    """A regular polygon stretched along x: closed, every corner a bend."""
    angles = 2 * np.pi * np.arange(sides) / sides
    points = np.column_stack([stretch * radius * np.cos(angles), radius * np.sin(angles),
                              np.zeros(sides)])
    result = fit_wire(points, True, load_machine("tuneit-desktop"), EPS)
    assert_fabricable_fit(points, result, closed=True)
    # opened in the middle of a side: that side's two halves plus one line per other side
    assert result.counts == {"segments": sides + 1, "lines": sides + 1, "arcs": 0}


def test_an_unfabricable_baseline_may_have_less_energy_but_loses():
    """Found by hypothesis: a 92 deg arc of radius 25 mm sampled every 5 mm.
    The baseline keeps one arc 1.17 mm off the wire (energy 208.6); the DP's
    chain of two line+arc pairs stays within epsilon (energy 240.5)."""
    points = smooth_wire([(20.0, 25.0, -1, 0.0), (20.0, 25.0, -1, 0.0)], 5.0, False)
    dp = fit_wire(points, False, "tuneit-desktop", EPS)
    baseline = fit_wire(points, False, "tuneit-desktop", EPS, "baseline")
    assert baseline.energy < dp.energy
    assert any("exceeds epsilon" in p for p in baseline.problems)
    assert_fabricable_fit(points, dp)
    assert_dp_not_worse(dp, baseline)


def test_energy_does_not_depend_on_the_input_sampling():
    """The data term is an integral along the wire (per L_min), so the same
    curve sampled every 1 mm and every 1.5 mm gets the same chain size and
    nearly the same energy; per-edge sums (eq. (2) as written) would weigh the
    denser input's fit 1.5 times more.  At 1 mm the DP breaks at about one
    vertex per L_min / 2 (segmentation.break_points), which costs it one
    segment here: 1148.0 against 1108.6 for the DP with every vertex a break
    (bench/exact_dp.py), 1093.3 at 1.5 mm where every vertex is a break."""
    pieces = [(90, 30, 1, 0.5), (60, 80, -1, 1.0), (90, 40, 1, -0.7), (70, 120, -1, 0.3), (50, 25, 1, 0)]
    dense, sparse = (fit_wire(smooth_wire(pieces, spacing, False), False, "tuneit-desktop", EPS)
                     for spacing in (1.0, 1.5))
    assert abs(dense.counts["segments"] - sparse.counts["segments"]) <= 1
    assert dense.energy == pytest.approx(sparse.energy, rel=0.06)
