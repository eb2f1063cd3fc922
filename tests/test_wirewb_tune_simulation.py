"""The machine model (profiles) and the bending simulator: motions, swept contacts, verdicts
checked against an independent brute-force replay."""
import dataclasses
import json
import math
import os

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication.bend_program import replay
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.machine_model import Box, MachineModel, Pin, SolidSet, machine_model
from WireWorkbench.tuneit.simulation import (SWEEP_TOL_MM, Motion, Simulator,
                                             segment_segment_distance, swept_contact, to_machine)
from wirewb_tune_support import (brute_force_collisions, program_of, square_spiral, trapped_arc,
                                 zigzag)


def bare_model(body=(), max_bend=110.0, dimensions=3):
    """A machine with only the given body solids and a pin far below the wire's reach."""
    return MachineModel("test", dimensions, max_bend, 7.0, 2.0, 1.5,
                        Pin(7.0, 0.5, -0.5, 0.5), tuple(body))


def test_builtin_machines_have_body_models():
    desktop, diwire = machine_model("tuneit-desktop"), machine_model("diwire")
    assert (desktop.dimensions, desktop.max_bend_deg, desktop.min_feed_mm) == (3, 110.0, 7.0)
    assert desktop.pin.distance == 7.0            # L_min is the outlet-to-pin distance (3.1)
    assert diwire.dimensions == 2 and {s.name for s in diwire.body} >= {"housing", "nozzle"}
    names = {s.name for s in desktop.body}
    assert {"feeder and straighteners", "bending head", "nozzle"} <= names


def write_profile(folder, simulation):
    os.makedirs(os.path.join(folder, "machines"), exist_ok=True)
    data = {"dimensions": 3, "min_feed_mm": 7, "min_radius_mm": 20, "strike_increment_mm": 2,
            "max_bend_deg": 110}
    if simulation is not None:
        data["simulation"] = simulation
    with open(os.path.join(folder, "machines", "mine.json"), "w") as handle:
        json.dump(data, handle)


GOOD_PIN = {"distance_mm": 7, "radius_mm": 2, "z_min_mm": -3, "z_max_mm": 3}


@pytest.mark.parametrize("simulation, message", [
    (None, "has no \"simulation\" object"),
    ({"pin": GOOD_PIN, "body": [{"type": "sphere"}]}, "\"type\": \"box\" or \"cylinder\""),
    ({"pin": GOOD_PIN, "body": [{"type": "box", "min": [0, 0], "max": [1, 1, 1]}]},
     "list of three numbers"),
    ({"pin": GOOD_PIN, "body": [{"type": "box", "min": [-5, -5, -5], "max": [5, 5, 5]}]},
     "contains the wire outlet"),
    ({"pin": GOOD_PIN, "body": [{"type": "box", "min": [3, -5, -5], "max": [9, 5, 5]}]},
     "blocks the wire leaving"),
    ({"pin": GOOD_PIN, "body": [{"type": "cylinder", "from": [-9, 0, 0], "to": [-9, 0, 0],
                                 "radius": 2}]}, "same point"),
    ({"pin": {"distance_mm": 7, "radius_mm": 2, "z_min_mm": 1, "z_max_mm": 3}},
     "z_min_mm < 0 < z_max_mm"),
    ({"pin": GOOD_PIN, "wire_diameter_mm": -1}, "wire_diameter_mm must be a positive"),
])
def test_user_machine_profiles_are_validated(tmp_path, monkeypatch, simulation, message):
    write_profile(str(tmp_path), simulation)
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    with pytest.raises(WireWBError, match=message.replace("(", r"\(")):
        machine_model("mine")


def test_a_user_machine_loads(tmp_path, monkeypatch):
    write_profile(str(tmp_path), {"pin": GOOD_PIN, "body": [
        {"name": "block", "type": "box", "min": [-50, -20, -20], "max": [-10, 20, 20]}]})
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    model = machine_model("mine")
    assert model.body[0].name == "block" and model.to_json()["body"][0]["type"] == "box"


def test_solid_set_matches_each_solid():
    model = machine_model("tuneit-desktop")
    points = np.random.default_rng(0).uniform(-300, 300, (2000, 3))
    each = np.array([solid.distance(points) for solid in model.body]).T
    assert np.allclose(SolidSet(model.body).distances(points), each)


programs = st.lists(st.tuples(st.sampled_from(["feed", "bend", "arc", "rotate"]),
                              st.floats(5.0, 60.0), st.floats(-110.0, 110.0)),
                    min_size=1, max_size=10)


def as_program(raw):
    ops = []
    for op, length, angle in raw:
        ops.append(("feed", length) if op == "feed" else (op, angle) if op in ("bend", "rotate")
                   else ("arc", length, angle if abs(angle) > 1 else 30.0))
    return program_of(("feed", 10.0), *ops)


@settings(max_examples=40, deadline=None)
@given(programs)
def test_layout_replays_like_the_bend_program_and_motions_are_exact(raw):
    """The simulator's frames land where bend_program.replay does, and each step's
    motion takes the made part (machine frame) from its place before to its place after."""
    program = as_program(raw)
    sim = Simulator(program, bare_model())
    config = sim.configuration(sim.angles())
    traced = replay(program)
    assert np.allclose(config.positions[-1], traced.points[-1], atol=1e-9)
    for k, step in enumerate(program.steps[:-1]):
        before = sim.layout.chords_before[k]
        if before == 0 or step.op == "cut":
            continue
        made = config.chord_a[:before]
        start = to_machine(made, config.positions[k], config.frames[k])
        end = to_machine(made, config.positions[k + 1], config.frames[k + 1])
        moved = sim.motion(step).at(start, np.ones(len(start)))
        assert np.abs(moved - end).max() < 1e-9


def test_a_collision_in_mid_motion_is_found_though_both_ends_are_clear():
    """A block at 45 degrees below the made segment: the bend of 90 deg sweeps the segment
    through it; before and after the bend it is clear."""
    block = Box("block", np.array([60.0, -75.0, -5.0]), np.array([75.0, -60.0, 5.0]))
    model = bare_model([block])
    program = program_of(("feed", 150.0), ("bend", 90.0), ("feed", 20.0))
    found = Simulator(program, model).run()
    assert found is not None and found.kind == "body" and found.what == "block"
    assert 0.3 < found.fraction < 0.7 and found.step == 1
    # the end states alone are clear: the made segment along +x, then along -y
    assert block.distance(np.array([[x, 0.0, 0.0] for x in range(151)])).min() > 50
    assert block.distance(np.array([[0.0, -y, 0.0] for y in range(151)])).min() > 50


def test_self_collision_of_a_crossing_wire():
    """The fourth side of this spiral crosses the first at 25 mm from the start: the
    wire-against-wire check finds it.  In the bend plane, though, a loop that closes must
    first swing the wire it closes on through the incoming wire behind the outlet, and the
    machine run reports that earlier collision at the third bend."""
    program = program_of(("feed", 50.0), ("bend", 90.0), ("feed", 30.0), ("bend", 90.0),
                         ("feed", 20.0), ("bend", 90.0), ("feed", 60.0))
    sim = Simulator(program, bare_model())
    crossing = sim._new_wire_check(6, 3, sim.configuration(sim.angles()))
    assert crossing.kind == "self" and crossing.what == "the wire at 25.0 mm from its start"
    assert abs(crossing.s - 130.0) < 1.0
    first = sim.run()
    assert first.step == 5 and first.what == "wire behind the outlet"
    # three sides that do not cross: clear
    assert Simulator(program_of(("feed", 50.0), ("bend", 90.0), ("feed", 30.0), ("bend", 90.0),
                                ("feed", 20.0)), bare_model()).run() is None


def test_rotation_out_of_plane_hits_the_bending_head():
    """On the 3D desktop machine a made hook turned about the wire axis sweeps down into
    the bending head below the bend plane."""
    program = program_of(("feed", 15.0), ("bend", 90.0), ("feed", 10.0), ("rotate", 90.0),
                         ("bend", 30.0), ("feed", 10.0))
    found = Simulator(program, "tuneit-desktop").run()
    assert found is not None and found.what == "bending head" and found.step == 3
    with pytest.raises(WireWBError, match="2D bender"):
        Simulator(program, "diwire")


def test_spiral_collides_and_zigzag_does_not():
    found = Simulator(square_spiral(8), "tuneit-desktop").run()
    assert found is not None and found.kind == "body"
    assert Simulator(zigzag(6), "tuneit-desktop").run() is None


@pytest.mark.parametrize("make", [lambda: square_spiral(4, first=120.0), lambda: zigzag(5), trapped_arc,
                                  lambda: program_of(("feed", 60.0), ("bend", 100.0),
                                                     ("feed", 60.0), ("bend", 100.0),
                                                     ("feed", 40.0))])
def test_verdicts_agree_with_brute_force(make):
    """No contact missed: where dense sampling finds the wire inside the body (or itself),
    the simulator reports a collision; where the simulator says clear, sampling agrees."""
    program = make()
    model = machine_model("tuneit-desktop")
    found = Simulator(program, model).run()
    body, self_gap = brute_force_collisions(program, model)
    if found is None:
        assert body > -1e-6 and self_gap > -1e-6
    if body < -0.05 or self_gap < -0.05:
        assert found is not None


def test_swept_contact_bound_is_never_optimistic():
    """Random chords turned about z near a box: whenever fine sampling of the motion finds
    the capsule inside the box, swept_contact reports a contact no later than it."""
    rng = np.random.default_rng(3)
    box = Box("b", np.array([20.0, -40.0, -5.0]), np.array([40.0, -20.0, 5.0]))
    solids = SolidSet([box])
    for _ in range(15):
        starts = rng.uniform(0, 60, (3, 3)) * [1, 1, 0]
        ends = starts + rng.uniform(-20, 20, (3, 3)) * [1, 1, 0]
        motion = Motion(np.array([0.0, 0.0, 1.0]), np.zeros(3), -math.radians(rng.uniform(10, 120)))
        margins = np.full(3, 0.75)
        found = swept_contact(starts, ends, margins, motion,
                              lambda p, c, u: solids.distances(p).min(axis=1))
        ts = np.linspace(0, 1, 721)
        us = np.linspace(0, 1, 201)
        first = None
        for t in ts:
            pts = np.concatenate([a + us[:, None] * (b - a) for a, b in zip(starts, ends)])
            gap = box.distance(motion.at(pts, np.full(len(pts), t))) - 0.75
            if gap.min() < 0:
                first = t
                break
        if first is not None:
            assert found is not None and found[0] <= first + 1e-9
        if found is not None and first is None:
            # a reported contact is real to within the sweep tolerance
            pts = np.concatenate([a + us[:, None] * (b - a) for a, b in zip(starts, ends)])
            gaps = [box.distance(motion.at(pts, np.full(len(pts), t))).min() - 0.75 for t in ts]
            assert min(gaps) < SWEEP_TOL_MM + 0.2


def test_segment_distance_against_sampling():
    rng = np.random.default_rng(1)
    a0, a1, b0, b1 = (rng.normal(size=(200, 3)) for _ in range(4))
    exact = segment_segment_distance(a0, a1, b0, b1)
    t = np.linspace(0, 1, 401)
    for i in range(0, 200, 20):
        pa = a0[i] + t[:, None] * (a1[i] - a0[i])
        pb = b0[i] + t[:, None] * (b1[i] - b0[i])
        sampled = np.linalg.norm(pa[:, None] - pb[None], axis=-1).min()
        assert exact[i] <= sampled + 1e-12 and sampled - exact[i] < 0.02


def hooked_tip(arc_method):
    """A wire whose start hooks back beside the outlet, on the pin's pushing side, then a
    90 deg strike arc of radius 6 mm (5 strikes of 18 deg) on the desktop bender."""
    return program_of(("feed", 9.5), ("bend", -110.0), ("feed", 11.0), ("bend", -100.0), ("feed", 15.0),
                      ("arc", 6.0 * math.radians(90.0), 90.0, arc_method), ("feed", 10.0))


def test_only_the_pins_return_between_strikes_collides(monkeypatch):
    """Known answer, by hand: before the arc the made part runs from the outlet 15 mm along +x,
    turns to 100 deg for 11 mm, then to 210 deg for 9.5 mm (the tip); strike 1 first feeds
    half a chord, 6 tan(9 deg) mm.  The pin at home, (7, 2.75) in the machine frame
    (radius 2, wire radius 0.75), clears the tip by 0.79 mm; on its return (18 deg round
    the outlet, seen from the made part) it cuts 1.45 mm into it.  Nothing else touches."""
    model = machine_model("tuneit-desktop")
    program = hooked_tip("strike")
    found = Simulator(program, model).run()
    assert found is not None and found.kind == "pin" and found.step == 5
    assert "returning after strike" in found.what and found.s < 9.5
    # the same motions with the returns left out: clear (the pin is met nowhere else)
    monkeypatch.setattr(Simulator, "strike_returns", lambda *args, **kwargs: None)
    assert Simulator(program, model).run() is None
    monkeypatch.undo()
    body, own = brute_force_collisions(program, model, spacing=0.25, turn_step_deg=0.5, slide_step=0.25)
    assert body > 0.0 and own > 0.0
    # the hand computation of strike 1's return
    corners = [np.zeros(2), np.array([15.0, 0.0])]
    for length, heading in ((11.0, 100.0), (9.5, 210.0)):
        corners.append(corners[-1] + length * np.array([math.cos(math.radians(heading)),
                                                        math.sin(math.radians(heading))]))
    corners = np.array(corners) + [6.0 * math.tan(math.radians(9.0)), 0.0]
    wire = np.vstack([np.linspace(corners[i], corners[i + 1], 400) for i in (1, 2)])
    gaps = []
    for turn in np.radians(np.linspace(0.0, 18.0, 181)):
        c, s = math.cos(turn), math.sin(turn)
        gaps.append(np.min(np.linalg.norm(wire @ np.array([[c, -s], [s, c]]) - [7.0, 2.75], axis=1)) - 2.75)
    assert gaps[0] == pytest.approx(0.79, abs=0.01) and min(gaps) == pytest.approx(-1.45, abs=0.01)
    # an interpolated arc has no strikes, so no returns: the same wire is clear
    assert Simulator(hooked_tip("interpolated"), model).run() is None


def test_strike_arcs_far_from_the_pin_stay_clear():
    program = program_of(("feed", 30.0), ("arc", 10.0 * math.radians(60.0), 60.0, "strike"), ("feed", 20.0),
                         ("bend", -40.0), ("feed", 20.0), ("arc", 8.0 * math.radians(-45.0) * -1, -45.0, "strike"),
                         ("feed", 15.0))
    assert Simulator(program, machine_model("tuneit-desktop")).run() is None


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 11), st.sampled_from([-60.0, -25.0, 15.0, 40.0, 75.0])),
                min_size=1, max_size=6))
def test_remembered_verdicts_match_sweeping_everything(changes):
    """The search's fast paths (block verdicts near the outlet, remembered once per angles after
    them; the older wire swept only for a contact before theirs) against the plain sweeps of the
    whole made part, on one simulator tried with many angle sets (so its memory is used)."""
    program = square_spiral(12, first=120.0, step=-8.0)
    model = machine_model("tuneit-desktop")
    sim = Simulator(program, model)
    plain = Simulator(program, model)
    angles = sim.angles()
    for bend, angle in changes:
        angles = angles.copy()
        angles[bend] = angle
        config = sim.configuration(angles)
        for unit in range(1, len(sim.layout.units)):
            remembered = sim.check_unit(unit, config)
            swept = plain.check_unit(unit, plain.configuration(angles), earliest=True)
            assert (remembered is None) == (swept is None)
        for k in sim.layout.bend_steps[1:]:
            for side in (110.0, -110.0):
                fraction = sim.first_contact(config, k, side, 0.25)
                whole = plain.bend_sweep(plain.configuration(angles), k, side, resolution_deg=0.25)
                assert fraction == (None if whole is None else whole.fraction)


def sprung_desktop(offset_deg, scale=1.0):
    """The desktop bender with a calibrated springback: the pin turns scale |a| + offset."""
    return machine_model(dataclasses.replace(load_machine("tuneit-desktop"),
                                             springback={"scale": scale, "offset_deg": offset_deg}))


def overshoot_wire():
    return program_of(("feed", 20.0), ("bend", 60.0), ("feed", 20.0), ("bend", 95.0), ("feed", 10.0))


def test_only_the_pins_overshoot_collides():
    """Known answer, by hand: before bend 2 the made part runs from the outlet 20 mm along +x,
    then 20 mm at 120 deg to it, so its tip is 20 sqrt(3) = 34.64 mm out at -30 deg.  Turned
    by phi round the outlet it sits at x = 34.64 cos(30 + phi); the feeder's face is x = -25,
    so the wire (radius 0.75) touches it from phi = 104.4 deg on.  Bent to the 95 deg it keeps,
    the tip stays 4.38 mm clear; a pin that overshoots by 10 deg (springback offset) takes it to
    105 deg and into the feeder; by 9 deg, to 104 deg, 0.19 mm clear."""
    program = overshoot_wire()
    r = 20.0 * math.sqrt(3.0)
    contact = math.degrees(math.acos((-25.0 + 0.75) / r)) - 30.0
    assert contact == pytest.approx(104.43, abs=0.01)
    assert r * math.cos(math.radians(30.0 + 95.0)) + 25.0 - 0.75 == pytest.approx(4.38, abs=0.01)
    assert Simulator(program, machine_model("tuneit-desktop")).run() is None
    assert Simulator(program, sprung_desktop(9.0)).run() is None
    model = sprung_desktop(10.0)
    sim = Simulator(program, model)
    assert sim.pin_turn(95.0) == 105.0 and sim.pin_turn(-95.0) == -105.0
    assert sim.largest_bend == 100.0                # alpha_max 110 deg as the wire keeps it
    for found in (sim.run(), sim.check_unit(2, sim.configuration(sim.angles()), earliest=True)):
        assert found is not None and (found.step, found.kind, found.what) == (3, "body", "feeder and straighteners")
        assert found.s < 1.0                        # the tip
    earliest = sim.bend_sweep(sim.configuration(sim.angles()), 3, 95.0, resolution_deg=0.05)
    assert earliest.fraction * 105.0 == pytest.approx(contact, abs=0.2)
    # the independent replay, sampled, agrees: clear as designed and at 9 deg, into it at 10 deg
    for offset, inside in ((0.0, False), (9.0, False), (10.0, True)):
        body, own = brute_force_collisions(program, model, turn_step_deg=0.1, springback=(1.0, offset))
        assert (body < 0.0) == inside and own > 0.0


def test_the_overshoot_is_tuned_away():
    """The search sees the overshoot too: a tuned set whose program replays clear when every
    bend overshoots as the calibration says (sampled), and no machine angle past what the
    pin can make with springback."""
    from WireWorkbench.tuneit.plan import plan_machine_bending
    plan = plan_machine_bending(overshoot_wire(), sprung_desktop(10.0), seed=1)
    assert plan.collision_free
    # by hand: bend 2 on the 5 deg grid at least 10 deg off 95: 105 needs the pin at 115 deg,
    # past alpha_max; 85 takes the tip to 95 deg, the clear pose above
    assert [(p["bend"], p["machine_angle"]) for p in plan.tuned_points] == [(2, 85.0)]
    angles = [st.angle for st in plan.program.steps if st.op == "bend"]
    assert max(abs(a) for a in angles) + 10.0 <= 110.0 + 1e-9
    body, own = brute_force_collisions(plan.program, sprung_desktop(10.0), turn_step_deg=0.1,
                                       springback=(1.0, 10.0))
    assert body > 0.0 and own > 0.0


@pytest.mark.parametrize("model", [machine_model("tuneit-desktop"), sprung_desktop(6.0, 1.05)])
def test_batched_unit_checks_match_one_at_a_time(model):
    """check_units (the made parts of many angle sets swept together, one verdict each) against
    check_unit on a fresh simulator per angle set, on a spiral whose turns meet the body for
    some angles and not others (with and without the pin's overshoot)."""
    program = square_spiral(10, first=120.0, step=-8.0)
    rng = np.random.default_rng(5)
    base = Simulator(program, model).angles()
    trials = []
    for _ in range(24):
        angles = base.copy()
        angles[rng.integers(0, len(base), 2)] = rng.choice([-80.0, -30.0, 20.0, 60.0, 100.0], 2)
        trials.append(angles)
    verdicts = {True: 0, False: 0}
    for unit in range(1, len(base) + 1):
        sim = Simulator(program, model)
        batched = sim.check_units(unit, [sim.configuration(a) for a in trials])
        assert sim.checks == len(trials)
        for angles, hit in zip(trials, batched):
            alone = Simulator(program, model)
            single = alone.check_unit(unit, alone.configuration(angles))
            assert (hit is None) == (single is None)
            verdicts[hit is None] += 1
    assert verdicts[True] and verdicts[False]      # both verdicts occur


def test_a_bad_springback_is_refused_before_simulating():
    with pytest.raises(WireWBError, match="springback scale must be positive"):
        Simulator(overshoot_wire(), sprung_desktop(1.0, scale=-1.0))
