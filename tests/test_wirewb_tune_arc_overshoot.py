"""Arcs sweep their springback overshoot (fabrication.arc_springback feeding the simulator):
known answers worked by hand on a wire whose tip passes the feeder's face, and an independent
sampled replay of the same motions."""
import dataclasses
import math

import numpy as np
import pytest

from WireWorkbench.fabrication import arc_springback
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.machine_model import machine_model
from WireWorkbench.tuneit.simulation import Simulator
from wirewb_tune_support import _machine_frame, _points_and_frames, program_of

RADIUS, ARC_MM = 100.0, 10.0
# Before the arc, the made part runs from the outlet 20 mm along +x, then 20 mm at 120 deg to
# it, then bend 2 (95 deg) swings it round the outlet: the tip is 20 sqrt(3) = 34.64 mm out at
# polar angle -30 - 95 = -125 deg, 4.38 mm clear of the feeder's face x = -25 (wire radius 0.75).
TIP_MM = 20.0 * math.sqrt(3.0)
TIP_DEG = -125.0


def hooked(method):
    return program_of(("feed", 20.0), ("bend", 60.0), ("feed", 20.0), ("bend", 95.0),
                      ("arc", ARC_MM, math.degrees(ARC_MM / RADIUS), method), ("feed", 5.0))


def turn_to_face(radius_mm, polar_deg):
    """How much further round the outlet (deg) a point at radius_mm, polar_deg must turn
    (clockwise, as the made part does) before the wire there touches the face x = -25."""
    return math.degrees(math.acos((-25.0 + 0.75) / radius_mm)) + polar_deg


def desktop_with(arc_springback_block):
    machine = load_machine("tuneit-desktop")
    extra = dict(machine.extra, arc_springback=arc_springback_block)
    return machine_model(dataclasses.replace(machine, extra=extra))


def held_pin(extra_deg):
    """A calibration whose pin angle for R 100 mm is the kept arc's polar angle at the pin
    (asin(d / 2R), d = 7 mm) plus extra_deg."""
    kept = math.degrees(math.asin(7.0 / (2.0 * RADIUS)))
    return desktop_with({"interpolated": {"pin_deg": [kept + extra_deg, 25.0], "radius_mm": [RADIUS, 30.0]}})


def struck(stroke_deg):
    """A strike calibration whose stroke from contact for R 100 mm (2 mm strikes) is stroke_deg."""
    contact = [arc_springback.steady_contact(arc_springback.strike_turn_of_radius(r, 2.0), 2.0, 7.0)
               for r in (RADIUS, 30.0)]
    return desktop_with({"strike": {"pin_deg": [contact[0] + stroke_deg, contact[1] + stroke_deg + 10.0],
                                    "radius_mm": [RADIUS, 30.0], "increment_mm": 2.0}})


def test_held_arc_overshoot_hits_the_feeder_where_the_kept_arc_does_not():
    """By hand: setting the pin turns the made part round the outlet by the pin's extra angle,
    so the tip meets the face from 104.43 - 95 = 9.43 deg on."""
    threshold = turn_to_face(TIP_MM, TIP_DEG)
    assert threshold == pytest.approx(9.43, abs=0.01)
    program = hooked("interpolated")
    assert Simulator(program, machine_model("tuneit-desktop")).run() is None    # derived: no overshoot
    clear = Simulator(program, held_pin(threshold - 0.15))
    assert clear.held_overshoot(program.steps[4]) == pytest.approx(threshold - 0.15, abs=1e-9)
    assert clear.run() is None
    hit = Simulator(program, held_pin(threshold + 0.15)).run()
    assert hit is not None and (hit.step, hit.kind) == (4, "body")
    assert hit.what.startswith("feeder and straighteners") and "pin held 9.6 deg" in hit.what
    assert hit.s < 1.0                                  # the tip


def test_strike_overshoot_hits_the_feeder_where_the_kept_strikes_do_not():
    """By hand: before the first strike the arc's half chord R tan(theta / 2) = 1 mm is fed, so
    the tip sits at (x + 1, y); the strike then turns it round the outlet by its stroke."""
    theta = math.degrees(ARC_MM / RADIUS) / 5                       # 5 strikes of 2 mm
    x = TIP_MM * math.cos(math.radians(TIP_DEG)) + RADIUS * math.tan(math.radians(theta) / 2.0)
    y = TIP_MM * math.sin(math.radians(TIP_DEG))
    threshold = turn_to_face(math.hypot(x, y), math.degrees(math.atan2(y, x)))
    assert threshold == pytest.approx(11.75, abs=0.05)
    program = hooked("strike")
    assert Simulator(program, machine_model("tuneit-desktop")).run() is None
    clear = Simulator(program, struck(threshold - 0.3))
    assert clear.strike_push(theta) == pytest.approx(threshold - 0.3, abs=1e-3)   # calibrated at 2 atan(1 / R)
    assert clear.run() is None
    hit = Simulator(program, struck(threshold + 0.3)).run()
    assert hit is not None and (hit.step, hit.kind) == (4, "body") and "strike 1 of 5" in hit.what


@pytest.mark.parametrize("extra, inside", [(9.0, False), (10.0, True)])
def test_held_overshoot_agrees_with_a_sampled_replay(extra, inside):
    """Second computation (bend_program.replay, not the simulator's chords): the replayed
    wire made before the arc, in the machine frame of the arc's start, turned round the outlet
    every 0.05 deg up to the pin's extra angle, against every body solid's own distance."""
    program = hooked("interpolated")
    model = held_pin(extra)
    points, owners, frames = _points_and_frames(program, 0.25)
    made = _machine_frame(points[owners < 4], frames[4])
    worst = min(min(solid.distance(made @ np.array([[math.cos(t), -math.sin(t), 0.0],
                                                   [math.sin(t), math.cos(t), 0.0],
                                                   [0.0, 0.0, 1.0]]).T).min() for solid in model.body)
                for t in np.radians(-np.arange(0.0, extra + 1e-9, 0.05)))
    assert (worst < program.diameter / 2.0) == inside
    assert (Simulator(program, model).run() is not None) == inside
