"""Section 5 search: known answers, Fig. 16-like failure, greedy vs beam vs exact, seeding."""
import math

import numpy as np
import pytest

from WireWorkbench.fabrication.fabricable import contact_after_arc, fabricable
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.machine_model import machine_model
from WireWorkbench.tuneit.plan import plan_machine_bending
from WireWorkbench.tuneit.simulation import Simulator
from WireWorkbench.tuneit.tuning import MIN_TUNE_DEG, Tuner, Untunable, exact_minimum
from wirewb_tune_support import brute_force_collisions, program_of, square_spiral, trapped_arc, zigzag

MACHINE = "tuneit-desktop"


def check_tuned(program, result):
    """The tuned angles respect the machine and the 10 deg minimum, only tuned points
    differ from the design, and the machine makes the tuned wire without collision."""
    sim = Simulator(program, MACHINE)
    assert sim.run(result.angles) is None
    changed = np.nonzero(np.abs(result.angles - result.target) > 1e-9)[0].tolist()
    assert changed == result.tuned
    for bend in result.tuned:
        assert abs(result.angles[bend] - result.target[bend]) >= MIN_TUNE_DEG - 1e-9
        assert MIN_TUNE_DEG - 1e-9 <= abs(result.angles[bend]) <= sim.model.max_bend_deg


def test_spiral_must_collide_and_gets_tuned_points():
    program = square_spiral(6)
    assert Simulator(program, MACHINE).run() is not None
    greedy = Tuner(program, MACHINE, seed=1).greedy()
    beam = Tuner(program, MACHINE, seed=1).beam()
    for result in (greedy, beam):
        assert len(result.tuned) >= 1
        check_tuned(program, result)
    assert len(beam.tuned) <= len(greedy.tuned)


def test_a_wire_that_needs_no_tuning_gets_none():
    program = zigzag(6)
    plan = plan_machine_bending(program, MACHINE, seed=0, exact_if_under=10)
    assert plan.tuned_points == [] and plan.collision_free and plan.optimal == 0
    assert plan.search["greedy_tuned"] == 0 and plan.program.tuned == []
    assert plan.human_bending == []


def test_fig16_like_failure_names_the_bend():
    program = trapped_arc()
    with pytest.raises(Untunable) as caught:
        Tuner(program, MACHINE, seed=0).beam()
    message = str(caught.value)
    assert caught.value.bend == 1
    assert message.startswith("bend 1 (step 1, 30.0 mm from the wire start, 20.0 deg) cannot be "
                              "made collision-free")
    assert "arc at step 3" in message and "feeder" in message and "split the wire" in message
    with pytest.raises(Untunable):
        Tuner(program, MACHINE, seed=0).greedy()
    assert exact_minimum(program, MACHINE) == (None, None)


def test_collision_before_the_first_bend_is_untunable():
    program = program_of(("feed", 20.0), ("arc", 3.1416 * 30.0 * 330 / 180, 330.0),
                         ("bend", 30.0), ("feed", 10.0))
    with pytest.raises(Untunable, match="before its first bend"):
        Tuner(program, MACHINE).greedy()


@pytest.mark.parametrize("program", [square_spiral(4, first=120.0), square_spiral(5, 60.0, 12.0),
                                     program_of(("feed", 60.0), ("bend", 100.0), ("feed", 60.0),
                                                ("bend", 100.0), ("feed", 40.0), ("bend", -60.0),
                                                ("feed", 30.0))])
def test_beam_never_worse_than_greedy_and_exact_is_a_lower_bound(program):
    greedy = Tuner(program, MACHINE, seed=2).greedy()
    beam = Tuner(program, MACHINE, seed=2).beam()
    count, angles = exact_minimum(program, MACHINE, max_checks=6000)
    assert len(beam.tuned) <= len(greedy.tuned)
    assert count is not None and count <= len(beam.tuned)
    assert Simulator(program, MACHINE).run(angles) is None
    check_tuned(program, beam)


def test_same_seed_same_answer():
    program = square_spiral(6)
    first = Tuner(program, MACHINE, seed=7).beam()
    second = Tuner(program, MACHINE, seed=7).beam()
    assert first.tuned == second.tuned and np.array_equal(first.angles, second.angles)


def test_tuned_program_replays_clear_by_brute_force_and_bends_back_to_the_design():
    program = square_spiral(4, first=120.0)
    plan = plan_machine_bending(program, MACHINE, seed=0)
    assert plan.collision_free and plan.tuned_points
    body, self_gap = brute_force_collisions(plan.program, Simulator(program, MACHINE).model)
    assert body > -1e-6 and self_gap > -1e-6
    # bending the tuned points back gives the designed wire
    back = plan.program
    for entry in back.tuned:
        assert back.steps[entry.step].angle == entry.machine_angle
    from WireWorkbench.fabrication.bend_program import replay
    import copy
    restored = copy.deepcopy(back)
    for entry in restored.tuned:
        restored.steps[entry.step].angle = entry.target_angle
    assert np.abs(replay(restored).points - replay(program).points).max() < 1e-6
    rows = plan.human_bending
    assert [r["order"] for r in rows] == list(range(1, len(rows) + 1))
    assert all(a["s"] <= b["s"] for a, b in zip(rows, rows[1:]))
    for row in rows:
        assert row["direction"] in ("clockwise", "counter-clockwise")
        assert abs(row["bend_by"] - abs(row["angle_to_bend_to"] - row["machine_angle"])) < 1e-9


# greedy, beam and exact counts of tuned points; greedy finds none on the cat and the fish (its
# only tunings there turned bends right after arcs back against them, which the pin cannot make:
# Tuner.bounds), and the beam stays one above the optimum on the leaf
ICON_COUNTS = {"cat": (None, 1, 1), "fish": (None, 1, 1), "leaf": (2, 2, 1)}


@pytest.mark.parametrize("icon", sorted(ICON_COUNTS))
def test_shared_curves_beam_against_greedy_and_the_exact_minimum(icon):
    """Lucide line icons of the shared data, scaled 6x (about 0.4 m) and fitted: the beam
    needs no more tuned points than greedy where greedy finishes, and its gap to the exact
    minimum is what ICON_COUNTS records."""
    from conftest import shared_path
    from WireWorkbench.geometry import wire_io
    from WireWorkbench.tuneit.fitting import fit_wire
    wires = wire_io.read_wires(shared_path("curves", "2d", "lucide", icon + ".svg"))
    wire = wire_io.scaled(max(wires, key=lambda w: w.length()), 6.0)
    program = fit_wire(wire.points, wire.closed, MACHINE, 0.6, diameter=1.5).program
    try:
        greedy = len(Tuner(program, MACHINE, seed=0).greedy().tuned)
    except Untunable:
        greedy = None
    beam = Tuner(program, MACHINE, seed=0).beam()
    optimum, _ = exact_minimum(program, MACHINE, max_checks=3000)
    check_tuned(program, beam)
    assert (greedy, len(beam.tuned), optimum) == ICON_COUNTS[icon]


def test_tuned_angles_right_after_an_arc_keep_to_what_the_pin_can_turn():
    """A tuned bend right after an arc never turns back against it and stays within the pin's
    reach from its contact (the fitter's and the exporters' rule, fabrication.fabricable)."""
    program = program_of(("feed", 30.0), ("bend", 40.0), ("feed", 20.0),
                         ("arc", 40.0, 50.0, "interpolated"), ("bend", 20.0), ("feed", 20.0),
                         ("arc", 40.0, -50.0, "interpolated"), ("bend", -15.0), ("feed", 20.0))
    machine = load_machine("tuneit-desktop")
    tuner = Tuner(program, machine_model(machine))
    limits = fabricable(machine)
    radius = 40.0 / math.radians(50.0)
    reach = limits.max_bend_deg - limits.kept_per_pin_deg * float(contact_after_arc(radius, limits.pin_distance_mm))
    assert tuner.bounds == [(-tuner.max_bend, tuner.max_bend), (0.0, pytest.approx(reach)),
                            (pytest.approx(-reach), 0.0)]
    after_positive, after_negative = tuner.grid(1, -180.0, 180.0), tuner.grid(2, -180.0, 180.0)
    assert after_positive.size and after_negative.size
    assert after_positive.min() >= 0.0 and after_positive.max() <= reach + 1e-9
    assert after_negative.max() <= 0.0 and after_negative.min() >= -reach - 1e-9
    assert tuner.grid(0, -180.0, 180.0).min() < 0.0 < tuner.grid(0, -180.0, 180.0).max()
