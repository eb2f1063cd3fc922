"""Springback of arcs (fabrication/arc_springback.py): interpolated and strike bending, each its own model.

Known answers from profiles with known calibrations (the exact pin angles in the G-code), the
hook's figure before and after, replays through the tests' own pin-and-wire model
(firmware_models.PinBender, which inverts the calibrations by bisection on their raw numbers),
the parser and dry run, `wirewb calibrate interpolated / strike`, and bad calibration data refused.
"""
import dataclasses
import json
import math
import os
import re

import pytest
from conftest import shared_path
from firmware_models import AsciiDiwire, FabmoDiwire, GrblBender, PinBender

from WireWorkbench.cli import main
from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication import arc_springback, bend_program, exporters, serial_link
from WireWorkbench.fabrication.bend_program import BendProgram, Step
from WireWorkbench.fabrication import single_bend
from WireWorkbench.fabrication.exporters import common
from WireWorkbench.geometry import wire_io
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.fitting import fit_wire

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = bend_program.load(os.path.join(ROOT, "examples", "programs", "hook.json"))
BRACKET = bend_program.load(os.path.join(ROOT, "examples", "programs", "bracket.json"))
INTERPOLATED = {"pin_deg": [8.0, 12.0, 16.0], "radius_mm": [60.0, 20.0, 10.0]}
# steady radii at L_in = 2 mm; 7.5 deg a strike (the bracket's) is measured: R = 1 / tan(3.75 deg)
STRIKE = {"pin_deg": [12.0, 16.0, 20.0, 25.0], "radius_mm": [40.0, 22.0, 1.0 / math.tan(math.radians(3.75)), 12.0]}


def calibrated(name="grbl-bender", **arcs):
    machine = load_machine(name)
    return dataclasses.replace(machine, extra=dict(machine.extra, arc_springback=arcs))


def pins_of(gcode):
    """Every pin position the G-code moves out to (relative mode: the X words going out)."""
    values = [float(v) for v in re.findall(r"^G1 X(-?[\d.]+) F", gcode, re.M)]
    return values


def made(program, machine):
    """(end, heading) of the wire the grbl job makes, and the designed replay."""
    model = GrblBender()
    model.run(exporters.export_program(program, "grbl", machine))
    return PinBender(machine).make(model.moves), bend_program.replay(program)


def assert_same_wire(made_wire, want, tolerance_mm, heading_deg):
    (end, heading) = made_wire
    assert math.dist(end, want.points[-1]) <= tolerance_mm
    assert math.degrees(math.acos(min(1.0, heading @ want.frames[-1][0]))) <= heading_deg


# -- the figure: the hook's 180 deg arc on grbl-bender ---------------------------------------

def test_hook_arc_pin_turn_before_and_after():
    machine = load_machine("grbl-bender")                 # single bend: 1.08 x angle + 1.5 deg
    arc = HOOK.steps[1]
    # before: 36 chord pieces of 5 deg, each compensated as a single bend
    pieces = [value for op, value in common.arc_pieces(arc.length, arc.angle, 36) if op == "bend"]
    assert sum(single_bend.compensate(piece, machine) for piece in pieces) == pytest.approx(248.4)
    assert single_bend.compensate(arc.angle, machine) == pytest.approx(195.9)
    # after: the pin is set once and 62.832 mm are fed past it (Tune-It 3.1); the derived pin
    # angle for R = 20 mm with the pin 7 mm out: atan(kappa d (1/2 + (s - 1)/3) + 2c/3)
    want = math.degrees(math.atan(7.0 / 20.0 * (0.5 + 0.08 / 3) + 2 * math.radians(1.5) / 3))
    gcode = exporters.export_program(HOOK, "grbl", machine, header=False).splitlines()
    held = gcode.index("G1 Y62.832 F600")
    assert gcode[held - 1] == "G1 X%.3f F3000" % want == "G1 X11.408 F3000" and gcode[held + 1] == "G1 X-11.408"
    assert pins_of("\n".join(gcode)) == [pytest.approx(11.408), pytest.approx(-66.3)]   # the arc, the -60 bend
    header = exporters.export_program(HOOK, "grbl", machine)
    assert "(interpolated arcs: pin angle derived from the single-bend line  uncalibrated)" in header
    assert "157.8 mm of wire designed, 157.8 mm fed" in header


# -- known answers with a calibration --------------------------------------------------------

@pytest.mark.parametrize("radius,pin", [(20.0, 12.0), (30.0, 10.0), (60.0, 8.0)])
def test_interpolated_calibration_gives_the_pin_angle_for_a_radius(radius, pin):
    machine = calibrated(interpolated=INTERPOLATED)
    turn = 120.0
    program = BendProgram(steps=[Step("feed", length=20.0), Step("arc", length=radius * math.radians(turn),
                                                                   angle=turn), Step("feed", length=10.0)])
    gcode = exporters.export_program(program, "grbl", machine)
    assert pins_of(gcode) == [pytest.approx(pin, abs=5e-4)]   # pin linear in curvature between 1/60, 1/20, 1/10
    assert "interpolated arcs: calibrated, 3 radii 10 to 60 mm" in gcode
    back = exporters.parse_program(gcode, "grbl", machine)
    assert [(s.op, round(s.length, 3), round(s.angle, 2)) for s in back.steps if s.op == "arc"] == [
        ("arc", round(radius * math.radians(turn), 3), turn)]
    # negative arcs hold the pin on the other side
    flipped = BendProgram(steps=[dataclasses.replace(s, angle=-s.angle) for s in program.steps])
    assert pins_of(exporters.export_program(flipped, "grbl", machine)) == [pytest.approx(-pin, abs=5e-4)]


def polygon_contact(turns, chord, distance):
    """psi (deg) of strike k, with the kept turns of the strikes before it chord apart, found by
    the tests' model on its own polyline (outlet first, the straight lead last)."""
    points, heading = [(0.0, 0.0, 0.0)], 0.0
    for turn in reversed(turns):
        x, y, _ = points[-1]
        points.append((x + chord * math.cos(heading), y + chord * math.sin(heading), 0.0))
        heading += math.radians(turn)
    x, y, _ = points[-1]
    points.append((x + 100 * math.cos(heading), y + 100 * math.sin(heading), 0.0))
    import numpy as np
    return PinBender(load_machine("grbl-bender")).crossing([np.array(p) for p in points])


@pytest.mark.parametrize("table", [None, STRIKE])
def test_strike_pin_angles_are_contact_plus_the_strikes_own_stroke(table):
    machine = calibrated(**({"strike": table} if table else {}))
    arc = BRACKET.steps[6]                                   # 12 mm, 45 deg, strike: 6 strikes of 7.5
    strikes = bend_program.strike_count(arc.length, machine.strike_increment_mm)
    theta = arc.angle / strikes
    chord = 2 * arc.radius * math.tan(math.radians(theta) / 2)
    stroke = PinBender(machine).strike_stroke(theta)
    if table is None:
        assert stroke == pytest.approx(1.08 * 7.5 + 1.5)    # derived: the single bend's line from contact
    want = [polygon_contact([theta] * k, chord, 7.0) + stroke for k in range(strikes)]
    pins = pins_of(exporters.export_program(BRACKET, "grbl", machine))
    assert pins[:2] == [pytest.approx(98.7), pytest.approx(-50.1)]          # the single bends keep their line
    assert pins[2:] == pytest.approx(want, abs=5e-4)
    assert want[0] == pytest.approx(stroke) and want[-1] > want[0] + 9.0   # later strikes first reach the wire


# -- replays: the wire made equals the program -------------------------------------------------

@pytest.mark.parametrize("arcs", [{}, {"interpolated": INTERPOLATED, "strike": STRIKE}])
@pytest.mark.parametrize("name", ["hook", "bracket"])
def test_grbl_examples_replayed_through_the_pin_model(name, arcs):
    machine = calibrated(**arcs)
    made_wire, want = made({"hook": HOOK, "bracket": BRACKET}[name], machine)
    assert_same_wire(made_wire, want, 0.01, 0.01)       # 3 decimals of mm and degrees


@pytest.fixture(scope="module")
def fitted_grbl():
    """The 2.4 m bunny wire fitted for grbl-bender, arcs and strikes, as fitted (the fitter keeps
    the pin distance of straight wire between an arc and a turn back against it)."""
    wire = wire_io.read_wires(shared_path("curves", "3d", "fab3dwire_bunny_controls.obj"))[0]
    wire = wire_io.resampled(wire_io.scaled(wire, 2500.0 / wire.length()), 150)
    return dataclasses.replace(fit_wire(wire.points, False, "grbl-bender", 2.0, "dp").program, machine="grbl-bender")


def test_grbl_long_fitted_wire_replayed_through_the_pin_model(fitted_grbl):
    program = fitted_grbl
    holds = sum(1 for s in program.steps if s.op == "arc" and s.method == "interpolated")
    assert program.total_length() > 2000 and holds >= 5
    made_wire, want = made(program, load_machine("grbl-bender"))
    assert_same_wire(made_wire, want, 0.2, 0.05)
    report = serial_link.dry_run(program, "grbl-bender")[1]           # the parser inverts the same models
    assert report["end_point_error_mm"] < 0.2 and report["end_heading_error_deg"] < 0.05


# steady strikes 2 mm apart on a DIWire, its pin 15 mm out: contact angle + 1.1 x turn + 2 deg
DIWIRE_STRIKE = {"pin_deg": [10.4, 18.8, 27.5, 46.3], "radius_mm": [60.0, 30.0, 20.0, 12.0]}


def test_whole_unit_firmware_with_a_strike_calibration_replayed():
    machine = calibrated("diwire-ascii", strike=DIWIRE_STRIKE)
    program = dataclasses.replace(HOOK, machine="diwire-ascii")
    model = AsciiDiwire()
    model.boot()
    for line in exporters.job_lines(program, "diwire-ascii", machine):
        for byte in line.data:
            model.serial_byte(byte)
    made_wire = PinBender(machine).make(model.moves)
    assert_same_wire(made_wire, bend_program.replay(program), 1.5, 2.0)      # whole mm and degrees
    back = exporters.parse_program(exporters.export_program(program, "diwire-ascii", machine), "diwire-ascii",
                                   machine)
    assert math.dist(bend_program.replay(back).points[-1], bend_program.replay(program).points[-1]) < 1.5


def test_fabmo_strikes_replayed_with_a_strike_calibration():
    machine = calibrated("fabmo-diwire", strike=DIWIRE_STRIKE)
    program = dataclasses.replace(HOOK, machine="fabmo-diwire")
    model = FabmoDiwire("in")
    model.run(exporters.export_program(program, "fabmo", machine))
    assert model.faults == []
    assert_same_wire(PinBender(machine).make(model.moves), bend_program.replay(program), 0.05, 0.05)


# -- what cannot be made ----------------------------------------------------------------------

def test_hook_strikes_on_the_stock_htm_sketch_are_refused():
    with pytest.raises(WireWBError, match=r"step 1 \(bend\): 'b\d+' would make the sketch go on"):
        exporters.export_program(HOOK, "htm", "htm-3d-bender")


def test_a_bend_the_pin_cannot_reach_is_refused():
    program = BendProgram(steps=[Step("feed", length=20.0), Step("arc", length=12.0, angle=45.0, method="strike"),
                                 Step("rotate", angle=180.0), Step("bend", angle=3.0), Step("feed", length=20.0)])
    with pytest.raises(WireWBError, match=r"step 3 \(bend\): the wire the pin meets is still curved.*feed at least "
                                          r"7 mm between them"):
        exporters.export_program(program, "grbl", "grbl-bender")


def test_a_radius_outside_the_calibration_is_refused():
    machine = calibrated(interpolated=INTERPOLATED)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("arc", length=100.0, angle=60.0)])  # R 95 mm
    with pytest.raises(WireWBError, match=r"arc radius 95.49 mm is outside the interpolated calibration of "
                                          r"machine 'grbl-bender' \(10 to 60 mm\): add measurements"):
        exporters.export_program(program, "grbl", machine)
    strike = calibrated(strike=STRIKE)
    tight = BendProgram(steps=[Step("feed", length=20.0), Step("arc", length=10.0, angle=90.0, method="strike")])
    with pytest.raises(WireWBError, match=r"a strike of 18 deg is outside the strike calibration"):
        exporters.export_program(tight, "grbl", strike)


@pytest.mark.parametrize("arcs,message", [
    ({"interpolated": {"pin_deg": [8, 12], "radius_mm": [20, 60]}}, "the radius must fall as the pin angle grows"),
    ({"interpolated": {"pin_deg": [8], "radius_mm": [20]}}, r"pin_deg must be a list of at least two positive"),
    ({"interpolated": {"pin_deg": [8, 12, 14], "radius_mm": [60, 20]}}, "must have the same length"),
    ({"interpolated": {"pin_deg": [8, "12"], "radius_mm": [60, 20]}}, "pin_deg must be a list"),
    ({"interpolated": {"pin_deg": [8, 12], "radius_mm": [60, 20], "slope": 1}}, r"unknown key\(s\) slope"),
    ({"strike": {"pin_deg": [1, 2], "radius_mm": [40, 20]}}, "do not reach past the wire"),
    ({"strike": {"pin_deg": [12, 16], "radius_mm": [40, 22], "increment_mm": 0}}, "increment_mm must be a positive number"),
    ({"bends": {}}, r"unknown key\(s\) bends in arc_springback"),
])
def test_bad_calibration_data_is_refused_with_the_reason(arcs, message):
    with pytest.raises(WireWBError, match=message):
        exporters.export_program(HOOK if "interpolated" in arcs else BRACKET, "grbl", calibrated(**arcs))


def test_arc_springback_must_be_an_object():
    machine = load_machine("grbl-bender")
    machine = dataclasses.replace(machine, extra=dict(machine.extra, arc_springback=[1, 2]))
    with pytest.raises(WireWBError, match="arc_springback must be an object"):
        arc_springback.interpolated(machine, (1.0, 0.0))


# -- wirewb calibrate interpolated / strike -------------------------------------------------

@pytest.fixture
def profiles(tmp_path, monkeypatch):
    folder = tmp_path / "profiles"
    monkeypatch.setenv("WIREWB_PROFILES", str(folder))
    return folder


def write_table(path, rows):
    path.write_text("pin_deg,radius_mm\n" + "".join("%r,%r\n" % row for row in rows))
    return str(path)


def test_calibrate_both_arc_models_into_one_profile(tmp_path, profiles, capsys):
    table = write_table(tmp_path / "held.csv", zip(INTERPOLATED["pin_deg"], INTERPOLATED["radius_mm"]))
    assert main(["calibrate", "interpolated", table, "--machine", "grbl-bender", "--material", "steel-3mm"]) == 0
    assert "interpolated arcs: calibrated, 3 radii 10 to 60 mm" in capsys.readouterr().out
    strikes = write_table(tmp_path / "strikes.csv", zip(STRIKE["pin_deg"], STRIKE["radius_mm"]))
    assert main(["calibrate", "strike", strikes, "--machine", "grbl-bender-steel-3mm", "--material", "steel-3mm",
                 "--increment", "2"]) == 0
    machine = load_machine("grbl-bender-steel-3mm")
    assert machine.extra["arc_springback"]["interpolated"] == INTERPOLATED
    strike = machine.extra["arc_springback"]["strike"]
    assert strike["pin_deg"] == STRIKE["pin_deg"] and strike["increment_mm"] == 2.0
    assert strike["radius_mm"] == pytest.approx(STRIKE["radius_mm"], rel=1e-8)
    assert machine.springback == {"scale": 1.08, "offset_deg": 1.5}            # the single bend's line kept
    # the exporter now uses both: R = 20 -> 12 deg held, strikes from the table
    assert pins_of(exporters.export_program(HOOK, "grbl", machine))[0] == pytest.approx(12.0)
    assert pins_of(exporters.export_program(BRACKET, "grbl", machine))[2] == pytest.approx(
        PinBender(machine).strike_stroke(7.5), abs=5e-4)


def test_calibrate_refuses_bad_tables_and_writes_nothing(tmp_path, profiles, capsys):
    bad = write_table(tmp_path / "bad.csv", [(8, 20), (12, 60)])
    assert main(["calibrate", "interpolated", bad, "--machine", "grbl-bender", "--material", "steel-3mm"]) == 2
    assert "the radius must fall as the pin angle grows" in capsys.readouterr().err
    short = write_table(tmp_path / "short.csv", [(12, 40)])
    assert main(["calibrate", "strike", short, "--machine", "grbl-bender", "--material", "steel-3mm"]) == 2
    assert "pin_deg must be a list of at least two positive numbers" in capsys.readouterr().err
    (tmp_path / "cols.csv").write_text("pin,radius\n1,2\n")
    assert main(["calibrate", "strike", str(tmp_path / "cols.csv"), "--machine", "grbl-bender",
                 "--material", "steel-3mm"]) == 2
    assert "lacks the column(s) pin_deg, radius_mm" in capsys.readouterr().err
    assert not (profiles / "machines").exists()
    # a profile already written is left as it was when a later calibration fails
    good = write_table(tmp_path / "good.csv", [(8, 60), (12, 20)])
    assert main(["calibrate", "interpolated", good, "--machine", "grbl-bender", "--material", "steel-3mm"]) == 0
    before = (profiles / "machines" / "grbl-bender-steel-3mm.json").read_text()
    assert main(["calibrate", "interpolated", bad, "--machine", "grbl-bender-steel-3mm", "--material",
                 "steel-3mm"]) == 2
    assert (profiles / "machines" / "grbl-bender-steel-3mm.json").read_text() == before
    assert json.loads(before)["arc_springback"]["interpolated"]["pin_deg"] == [8.0, 12.0]


def test_held_arc_in_absolute_mode_and_resumed_at_the_arc():
    machine = load_machine("grbl-bender")
    block = dict(machine.extra["exporters"]["grbl"], distance_mode="absolute")
    absolute = dataclasses.replace(machine, extra=dict(machine.extra, exporters={"grbl": block}))
    gcode = exporters.export_program(HOOK, "grbl", absolute, header=False).splitlines()
    assert gcode[gcode.index("G1 X11.408 F3000") + 1:][:2] == ["G1 Y122.832 F600", "G1 X0"]
    back = exporters.parse_program("\n".join(gcode), "grbl", absolute)
    assert math.dist(bend_program.replay(back).points[-1], bend_program.replay(HOOK).points[-1]) < 0.01
    resumed = [line.text for line in exporters.job_lines(HOOK, "grbl", machine, start_step=1)]
    assert resumed[2:5] == ["G1 X11.408 F3000", "G1 Y62.832 F600", "G1 X-11.408"]


def test_a_feed_with_the_pin_out_and_no_pin_move_is_refused_by_the_parser():
    with pytest.raises(WireWBError, match="line 2: wire fed with the pin at 5 but no pin move before it"):
        exporters.parse_program("G92 X5\nG1 Y10 F600\n", "grbl", "grbl-bender")


def test_reading_back_tolerates_rounding_at_the_calibrations_edge_only():
    machine = calibrated(interpolated=INTERPOLATED, strike=STRIKE)
    interpolated = arc_springback.interpolated(machine, (1.08, 1.5))
    strike = arc_springback.strike(machine, (1.08, 1.5))
    assert interpolated.radius(16.4) < 10.0 and interpolated.radius(12.0) == pytest.approx(20.0)
    assert strike.turn(strike.strokes[-1] + 0.5) > strike.turns[-1]
    with pytest.raises(WireWBError, match=r"pin angle 17.5 deg is outside the interpolated calibration"):
        interpolated.radius(17.5)
    with pytest.raises(WireWBError, match="a strike stroke of .* is outside the strike calibration"):
        strike.turn(strike.strokes[0] - 2.0)
