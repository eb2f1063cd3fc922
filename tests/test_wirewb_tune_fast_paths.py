"""The simulator's fast paths against the computation they replace, on the same inputs: the
chord culling (may_meet) against sweeping every chord, in-plane frames from summed turns
against the step-by-step product, and feasible ranges swept together against one at a time.
Verdicts, contact places and first-contact fractions must agree on shared curves and on
generated wires (spirals, a zigzag, a strike arc that traps the pin)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.tuneit import simulation
from WireWorkbench.tuneit.machine_model import Box, Cylinder, SolidSet, machine_model
from WireWorkbench.tuneit.simulation import Motion, Simulator, may_meet
from WireWorkbench.tuneit.tuning import Tuner
from wirewb_tune_support import square_spiral, trapped_arc, zigzag

MACHINE = "tuneit-desktop"


def shared_icon(name):
    from conftest import shared_path
    from WireWorkbench.geometry import wire_io
    from WireWorkbench.tuneit.fitting import fit_wire
    wires = wire_io.read_wires(shared_path("curves", "2d", "lucide", name + ".svg"))
    wire = wire_io.scaled(max(wires, key=lambda w: w.length()), 6.0)
    return fit_wire(wire.points, wire.closed, MACHINE, 0.6, diameter=1.5).program


WIRES = {"leaf icon": lambda: shared_icon("leaf"), "fish icon": lambda: shared_icon("fish"),
         "spiral": lambda: square_spiral(10, first=120.0, step=-8.0), "zigzag": lambda: zigzag(6),
         "trapped arc": trapped_arc}


def plain_simulator(program):
    """A simulator building frames step by step (its sweeps are run with every chord)."""
    sim = Simulator(program, MACHINE)
    sim.layout.in_plane = False
    return sim


def angle_sets(sim, count, seed):
    rng = np.random.default_rng(seed)
    base = sim.angles()
    sets = [base]
    for _ in range(count):
        angles = base.copy()
        picks = rng.integers(0, len(base), 2)
        angles[picks] = rng.choice([-100.0, -60.0, -25.0, 15.0, 45.0, 80.0, 105.0], 2)
        sets.append(angles)
    return sets


def same_collision(a, b):
    if a is None or b is None:
        return a is None and b is None
    return (a.step, a.kind, a.what) == (b.step, b.kind, b.what) and \
        a.s == pytest.approx(b.s, abs=1e-6) and a.fraction == pytest.approx(b.fraction, abs=1e-6)


@pytest.mark.parametrize("name", sorted(WIRES))
def test_fast_paths_give_the_plain_verdicts(name, monkeypatch):
    program = WIRES[name]()
    fast = Simulator(program, MACHINE)
    plain = plain_simulator(program)
    assert fast.layout.in_plane
    outcomes = set()
    for angles in angle_sets(fast, 8, seed=len(name)):
        positions, frames = fast.layout.frames(angles)
        loop_positions, loop_frames = plain.layout.frames(angles)
        assert np.abs(positions - loop_positions).max() < 1e-9
        assert np.abs(frames - loop_frames).max() < 1e-12
        config = fast.configuration(angles)
        with monkeypatch.context() as patch:
            patch.setattr(simulation, "may_meet", lambda starts, *rest, **named: np.ones(len(starts), bool))
            plain_config = plain.configuration(angles)
            reference = [(plain.check_unit(unit, plain_config, earliest=True),
                          plain.check_unit(unit, plain_config)) for unit in range(len(plain.layout.units))]
            reference_fractions = [plain.first_contact(plain_config, k, side, 0.25)
                                   for k in plain.layout.bend_steps[1:] for side in (110.0, -110.0)]
        for unit, (earliest, yes_no) in enumerate(reference):
            assert same_collision(fast.check_unit(unit, config, earliest=True), earliest)
            assert (fast.check_unit(unit, config) is None) == (yes_no is None)
            outcomes.add(earliest is None)
        turns = [(k, side) for k in fast.layout.bend_steps[1:] for side in (110.0, -110.0)]
        together = fast.first_contacts(config, turns, 0.25)
        for fraction, reference_fraction in zip(together, reference_fractions):
            assert (fraction is None) == (reference_fraction is None)
            if fraction is not None:
                assert fraction == pytest.approx(reference_fraction, abs=1e-9)
    assert outcomes == ({True} if name == "zigzag" else {True, False})   # the zigzag always clears


def test_feasible_ranges_together_match_one_at_a_time():
    program = square_spiral(12, first=120.0, step=-8.0)
    together = Tuner(program, MACHINE)
    together.compute_priority()
    for bend in range(together.count):
        alone = Tuner(program, MACHINE)
        assert alone.feasible_range(alone.target, bend) == together.feasible_range(together.target, bend)


SOLIDS = SolidSet(machine_model(MACHINE).body + (
    Cylinder("unfed wire", np.array([-3.0, 0.0, 0.0]), np.array([-400.0, 0.0, 0.0]), 0.75),
    Box("block", np.array([30.0, 40.0, -5.0]), np.array([60.0, 90.0, 5.0]))))
coordinate = st.floats(-150.0, 150.0)


@settings(max_examples=200, deadline=None)
@given(st.tuples(coordinate, coordinate, st.floats(-3.0, 3.0)), st.tuples(coordinate, coordinate, st.floats(-3.0, 3.0)),
       st.floats(0.1, 3.0), st.sampled_from(["slide", "outlet", "arc"]), st.floats(-2.5, 2.5))
def test_culled_chords_stay_clear_of_every_solid(a, b, reach, kind, amount):
    """Where may_meet says a chord cannot meet the solids, the chord's points sampled over the
    motion (every 0.25 deg of turn or 0.25 mm of slide, points every 0.5 mm) are farther than
    ``reach`` from every solid (their true distances, not the bounds the cull uses)."""
    starts, ends = np.array([a]), np.array([b])
    if kind == "slide":
        motion = Motion(shift=np.array([40.0 * amount, 0.0, 0.0]))
        count = int(abs(40.0 * amount) / 0.25) + 2
    else:
        centre = np.zeros(3) if kind == "outlet" else np.array([0.0, 25.0 * math.copysign(1.0, amount), 0.0])
        motion = Motion(np.array([0.0, 0.0, 1.0]), centre, amount)
        count = int(math.degrees(abs(amount)) / 0.25) + 2
    if may_meet(starts, ends, np.array([reach]), motion, SOLIDS)[0]:
        return
    pieces = int(np.linalg.norm(ends - starts) / 0.5) + 2
    points = starts + np.linspace(0.0, 1.0, pieces)[:, None] * (ends - starts)
    for t in np.linspace(0.0, 1.0, count):
        moved = motion.at(points, np.full(len(points), t))
        assert SOLIDS.distances(moved).min() > reach
