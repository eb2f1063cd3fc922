"""Fitting with known answers: a stadium, a square, their bend programs."""
import math

import numpy as np
import pytest

from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.bending_setting import BendingMachine
from WireWorkbench.tuneit.fitting import fit_wire


def stadium(radius, side=100.0, spacing=2.0):
    """An open stadium path starting at the start of its lower straight side,
    counter-clockwise, ending back where it started."""
    straight = np.linspace(0.0, side, int(side / spacing) + 1)[:-1]
    turn = int(math.ceil(math.pi * radius / spacing))
    lower = np.column_stack([straight, np.zeros_like(straight)])
    angles = -math.pi / 2 + math.pi * np.arange(turn) / turn
    right = np.column_stack([side + radius * np.cos(angles), radius + radius * np.sin(angles)])
    upper = np.column_stack([side - straight, np.full_like(straight, 2 * radius)])
    angles = math.pi / 2 + math.pi * np.arange(turn + 1) / turn
    left = np.column_stack([radius * np.cos(angles), radius + radius * np.sin(angles)])
    return np.vstack([lower, right, upper, left])


def square(side=100.0, per_side=10):
    t = np.linspace(0.0, side, per_side + 1)
    return np.vstack([np.column_stack([t, 0 * t]), np.column_stack([side + 0 * t, t])[1:],
                      np.column_stack([t[::-1], side + 0 * t])[1:], np.column_stack([0 * t, t[::-1]])[1:]])


@pytest.mark.parametrize("radius, method", [(30.0, "interpolated"), (45.0, "interpolated"),
                                            (10.0, "strike"), (6.0, "strike")])
def test_stadium_is_two_lines_and_two_arcs(radius, method):
    machine = load_machine("tuneit-desktop")
    result = fit_wire(stadium(radius, spacing=1.0 if radius < 10 else 2.0), False, machine, 0.6)
    assert [s.kind for s in result.segments] == ["line", "arc", "line", "arc"]
    lines, arcs = result.segments[0::2], result.segments[1::2]
    for line in lines:
        assert line.length == pytest.approx(100.0, abs=1e-9)
    for arc in arcs:
        assert arc.radius == pytest.approx(radius, rel=1e-9)
        assert arc.sweep_deg == pytest.approx(180.0, abs=1e-6)
        assert arc.method == method
        assert (arc.radius < machine.min_radius_mm) == (method == "strike")
        if method == "strike":   # strikes every L_in at most
            assert arc.strikes == math.ceil(math.pi * radius / machine.strike_increment_mm - 1e-9)
    # the points lie on the arc; between them their chords are the sagitta inside it, and the
    # strikes' polygon (which the error measures, not the circle) stands its gap outside it
    turn = int(math.ceil(math.pi * radius / (1.0 if radius < 10 else 2.0)))
    sagitta = radius * (1.0 - math.cos(math.pi / turn / 2.0))
    gap = BendingMachine.from_profile(machine).strike_gap(radius, math.pi) if method == "strike" else 0.0
    assert result.mean_error <= gap + 1e-9
    assert result.max_error == pytest.approx(sagitta + gap, abs=1e-9)
    steps = [(s.op, round(s.length, 6), round(s.angle, 6), s.method if s.op == "arc" else "")
             for s in result.program.steps]
    assert steps == [("feed", 100.0, 0.0, ""),
                     ("arc", round(math.pi * radius, 6), 180.0, method),
                     ("feed", 100.0, 0.0, ""),
                     ("arc", round(math.pi * radius, 6), 180.0, method),
                     ("cut", 0.0, 0.0, "")]
    assert result.replay_deviation() < 1e-9


def test_square_is_four_lines_and_three_right_angles():
    result = fit_wire(square(), False, "tuneit-desktop", 0.6)
    assert result.counts == {"segments": 4, "lines": 4, "arcs": 0}
    assert result.bend_angles() == pytest.approx([90.0, 90.0, 90.0], abs=1e-9)
    assert [s.to_json() for s in result.program.steps] == [
        {"op": "feed", "length": 100.0}, {"op": "bend", "angle": 90.0},
        {"op": "feed", "length": 100.0}, {"op": "bend", "angle": 90.0},
        {"op": "feed", "length": 100.0}, {"op": "bend", "angle": 90.0},
        {"op": "feed", "length": 100.0}, {"op": "cut"}]
    assert result.max_error < 1e-9


def test_square_in_3d_needs_a_rotation_of_the_bend_plane():
    """A square folded over an edge: the third side leaves the first plane,
    so the program rotates the wire 90 deg before the second bend."""
    points = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [100, 100, 100], [0, 100, 100.0]])
    result = fit_wire(points, False, "tuneit-desktop", 0.6)
    ops = [(s.op, round(abs(s.angle), 6)) for s in result.program.steps if s.op != "feed"]
    assert ops == [("bend", 90.0), ("rotate", 90.0), ("bend", 90.0), ("rotate", 90.0),
                   ("bend", 90.0), ("cut", 0.0)]
    assert result.replay_deviation() < 1e-9


def test_a_2d_machine_refuses_a_3d_wire():
    from WireWorkbench.errors import WireWBError
    points = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [100, 100, 100.0]])
    with pytest.raises(WireWBError, match="not planar.*2D bender"):
        fit_wire(points, False, "diwire", 0.6)


def test_closed_square_is_cut_in_the_middle_of_a_side():
    corners = square()[:-1]
    result = fit_wire(corners, True, "tuneit-desktop", 0.6)
    assert [round(s.length, 9) for s in result.segments] == [50.0, 100.0, 100.0, 100.0, 50.0]
    assert result.bend_angles() == pytest.approx([90.0] * 4, abs=1e-9)
    assert np.allclose(result.segments[0].start, result.segments[-1].end)


def test_dp_beats_the_baseline_on_the_stadium():
    points = stadium(30.0)
    dp = fit_wire(points, False, "tuneit-desktop", 0.6, "dp")
    baseline = fit_wire(points, False, "tuneit-desktop", 0.6, "baseline")
    assert dp.energy < baseline.energy
    assert dp.feasible and not baseline.feasible
    assert dp.constrained_energy < baseline.constrained_energy


def test_bend_points_summary_and_cancel():
    result = fit_wire(square(), False, "tuneit-desktop", 0.6)
    assert [(list(p), a) for p, a in result.bend_points()] == [
        ([100, 0, 0], pytest.approx(90.0)), ([100, 100, 0], pytest.approx(90.0)),
        ([0, 100, 0], pytest.approx(90.0))]
    assert result.summary().startswith("dp fit on tuneit-desktop, epsilon 0.6 mm: 4 segments "
                                       "(4 lines, 0 arcs, 0 strike-bent)")
    # a G1 joint into an arc is not a bend point
    assert len(fit_wire(stadium(30.0), False, "tuneit-desktop", 0.6).bend_points()) == 0
    seen = []
    fit_wire(stadium(30.0), False, "tuneit-desktop", 0.6, progress=seen.append)
    assert seen and seen == sorted(seen) and 0 <= seen[0] and seen[-1] < 1
    from WireWorkbench.errors import WireWBError
    with pytest.raises(WireWBError, match="fitting cancelled"):
        fit_wire(stadium(30.0), False, "tuneit-desktop", 0.6, progress=lambda f: f < 0.5)


def test_a_2d_bender_fits_a_planar_wire_without_rotations():
    """DIWire-like profile: L_min 15 mm, no R_min (every arc interpolated)."""
    result = fit_wire(stadium(8.0, spacing=1.0), False, "diwire", 0.6)
    assert [s.kind for s in result.segments] == ["line", "arc", "line", "arc"]
    assert all(s.method == "interpolated" for s in result.segments if s.kind == "arc")
    assert not any(step.op == "rotate" for step in result.program.steps)
    assert result.program.machine == "diwire"
    assert result.replay_deviation() < 1e-9
