"""Fitted programs the machines can make: the fitter keeps the exporters' pin model and springback.

Every check here asks the exporters (their pin model, fabrication/exporters/common._check_pin) or
walks the program's steps, not the fitter's own rule (bending_setting.after_arc_problems)."""
import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import shared_path

from WireWorkbench.cli.fit_cmd import EXAMPLE_CURVE, fit_file
from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication import bend_program, rest_templates
from WireWorkbench.fabrication.arc_springback import pin_distance
from WireWorkbench.fabrication.bend_program import BendProgram, Step
from WireWorkbench.fabrication.calibration import fit_springback
from WireWorkbench.fabrication.exporters import FORMATS, export_program, parse_program
from WireWorkbench.fabrication.fabricable import largest_kept_bend
from WireWorkbench.geometry import wire_io
from WireWorkbench.profiles import load_machine, load_material, profile_data
from WireWorkbench.tuneit.fitting import bending_machine, fit_pieces, fit_wire
from WireWorkbench.tuneit.machine_model import machine_model
from WireWorkbench.tuneit.simulation import Simulator


def machines_for_every_format(tmp_path, name="tuneit-desktop"):
    """{format: the machine} for exporting one program in every format on one machine; the stock
    HTM sketch refuses all bends but 1-9 deg and whole tens (its uninitialised 'sign'), so HTM
    gets the same machine with the sketch initialised."""
    data = profile_data("machines", name)
    data.setdefault("exporters", {})["htm"] = {"sign_initialised": True}
    path = tmp_path / ("%s-htm-initialised.json" % name)
    path.write_text(json.dumps(data))
    machine = load_machine(name)
    return {fmt: load_machine(str(path)) if fmt == "htm" else machine for fmt in FORMATS}


def exports_everywhere(program, tmp_path, name="tuneit-desktop", memory_full=()):
    """Every format's file of the program (raises WireWBError at the first refusal), each read
    back within 1 % of the wire's length of the program's end (the whole-unit firmwares'
    rounding, as in test_wirewb_firmware_replay); the formats in ``memory_full`` may refuse
    only because the program does not fit the firmware's memory."""
    for fmt, machine in machines_for_every_format(tmp_path, name).items():
        if fmt in memory_full:
            with pytest.raises(WireWBError, match="stores at most"):
                export_program(program, fmt, machine)
            continue
        content = export_program(program, fmt, machine)
        gap, _ = bend_program.end_gap(parse_program(content, fmt, machine), program)
        assert gap < 0.01 * program.total_length(), (fmt, gap)


def straight_before_turning_back(program):
    """For each bend that turns back against the arc or bend before it (a planar program: signs
    compare), the mm of straight feed between them."""
    found, last_sign, fed = [], 0.0, 0.0
    for step in program.steps:
        if step.op == "feed":
            fed += step.length
        elif step.op in ("bend", "arc") and step.angle:
            sign = math.copysign(1.0, step.angle)
            if last_sign and sign != last_sign:
                found.append(fed)
            last_sign, fed = sign, 0.0
        elif step.op == "rotate" and step.angle:
            raise AssertionError("planar programs only")
    return found


def arc_then_turn_back(turn_back_deg=-6.0, radius=30.0, sweep_deg=90.0):
    """A 40 mm line, an arc of ``radius`` turning left ``sweep_deg``, then a 60 mm line turned
    ``turn_back_deg`` (right) at the arc's end: sampled every 1 mm and 1 deg."""
    line = np.column_stack([np.arange(0.0, 40.0, 1.0), np.zeros(40)])
    angles = np.radians(np.arange(0.0, sweep_deg, 1.0))
    arc = np.column_stack([40.0 + radius * np.sin(angles), radius - radius * np.cos(angles)])
    end = np.array([40.0 + radius * math.sin(math.radians(sweep_deg)),
                    radius - radius * math.cos(math.radians(sweep_deg))])
    heading = math.radians(sweep_deg + turn_back_deg)
    after = end + np.arange(0.0, 61.0, 1.0)[:, None] * [math.cos(heading), math.sin(heading)]
    return np.vstack([line, arc, after])


def test_the_demo_drawing_fits_to_a_program_every_format_makes(tmp_path):
    """Before: the fitted heart had an arc of +102.2 deg, then a -4.3 deg bend with no feed
    between, which every format refused (the pin would be across the curved wire).  Its 16
    segments (5 arcs in 5 deg pieces) need 301 bytes of the original DIWire's 300."""
    result = fit_file(EXAMPLE_CURVE)
    assert result.feasible and result.max_error <= 0.6
    exports_everywhere(result.program, tmp_path, memory_full=("diwire-binary",))
    distance = pin_distance(load_machine("tuneit-desktop"))
    assert distance == 7.0 and all(fed >= distance for fed in straight_before_turning_back(result.program))


def test_an_arc_then_a_turn_back_gets_the_pin_distance_of_straight_wire_between(tmp_path):
    points = arc_then_turn_back()
    # the drawing as drawn: every format refuses the bend at the arc's end
    drawn = BendProgram(steps=[Step("feed", length=40.0), Step("arc", length=30.0 * math.pi / 2, angle=90.0),
                               Step("bend", angle=-6.0), Step("feed", length=60.0), Step("cut")],
                        machine="tuneit-desktop")
    for fmt, machine in machines_for_every_format(tmp_path).items():
        with pytest.raises(WireWBError, match="still curved.*feed at least 7 mm"):
            export_program(drawn, fmt, machine)
    result = fit_wire(points, machine="tuneit-desktop", eps=0.6)
    assert result.feasible and result.max_error <= 0.6 and result.counts["arcs"] >= 1
    # measured: the arc ends at 78 deg and a +6 deg bend the same way takes the wire to the last line
    assert all(fed >= 7.0 for fed in straight_before_turning_back(result.program))
    exports_everywhere(result.program, tmp_path)


@pytest.mark.parametrize("name", ["tuneit-desktop", "grbl-bender", "diwire", "fabmo-diwire"])
def test_fitted_arcs_and_turns_back_on_generated_wires_export(name, tmp_path):
    """Arcs of several radii and sweeps with a turn back of 2 to 20 deg at their ends."""
    machine = bending_machine(name)
    for radius, sweep, back in ((25.0, 60.0, -2.0), (40.0, 120.0, -10.0), (60.0, 45.0, -20.0)):
        points = arc_then_turn_back(back, radius, sweep) * (machine.min_line_mm / 7.0)
        result = fit_wire(points, machine=name, eps=0.6)
        assert result.feasible
        assert all(fed >= machine.pin_distance_mm for fed in straight_before_turning_back(result.program))
        for fmt in FORMATS:
            if fmt != "htm":
                export_program(result.program, fmt, load_machine(name))


def largest_single_bend_exported(machine):
    """Bisection on what the grbl exporter accepts: feed, bend, feed on straight wire."""
    low, high = 1.0, 180.0
    for _ in range(60):
        middle = (low + high) / 2
        program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=middle),
                                     Step("feed", length=20.0), Step("cut")], machine=machine.name)
        try:
            export_program(program, "grbl", machine)
            low = middle
        except WireWBError:
            high = middle
    return low


def test_the_fitters_largest_bend_is_what_the_sprung_machine_leaves_in_the_wire():
    """grbl-bender: the pin turns at most 110 deg, springback 1.08 a + 1.5 deg."""
    grbl = load_machine("grbl-bender")
    kept = (110.0 - 1.5) / 1.08
    assert bending_machine(grbl).max_bend_deg == pytest.approx(kept, abs=1e-9) == largest_kept_bend(grbl)
    assert kept == pytest.approx(100.463, abs=1e-3)
    assert largest_single_bend_exported(grbl) == pytest.approx(kept, abs=1e-6)
    # from a calibration's measurements: the measured line at the pin's 110 deg, by numpy's own fit
    commanded = np.array([20.0, 45.0, 70.0, 95.0, 110.0])
    measured = 0.93 * commanded - 1.2 + np.array([0.1, -0.1, 0.05, -0.05, 0.0])
    line = fit_springback(commanded, measured)
    calibrated = dataclasses.replace(grbl, springback={"scale": line.scale, "offset_deg": line.offset_deg})
    slope, intercept = np.polyfit(commanded, measured, 1)
    assert bending_machine(calibrated).max_bend_deg == pytest.approx(slope * 110.0 + intercept, abs=1e-9)
    assert largest_single_bend_exported(calibrated) == pytest.approx(slope * 110.0 + intercept, abs=1e-6)
    # the tuner and the planar pipeline take the same largest bend
    sprung = machine_model(dataclasses.replace(load_machine("tuneit-desktop"), springback=grbl.springback))
    straight = BendProgram(steps=[Step("feed", length=30.0), Step("cut")])
    assert Simulator(straight, sprung).largest_bend == pytest.approx(kept, abs=1e-9)


def corner(turn_deg, arm=50.0):
    heading = math.radians(turn_deg)
    return np.array([[0.0, 0.0], [arm, 0.0], [arm + arm * math.cos(heading), arm * math.sin(heading)]])


def test_a_corner_the_sprung_machine_cannot_keep_is_split_not_bent():
    """104 deg: the desktop bender (no springback) bends it, grbl-bender keeps at most 100.46."""
    points = corner(104.0)
    desktop = fit_wire(points, machine="tuneit-desktop", eps=0.6)
    assert [round(angle, 6) for _, angle in desktop.bend_points()] == [104.0]
    with pytest.raises(WireWBError, match=r"bend 104 deg needs 113.82 deg on machine 'grbl-bender'.*"
                                          r"leaves at most 100.5 deg in the wire"):
        export_program(desktop.program, "grbl", load_machine("grbl-bender"))
    with pytest.raises(WireWBError, match=r"turns 104\.0 deg .*more than alpha_max 100\.5 deg of machine "
                                          r"'grbl-bender' \(the largest bend it leaves in the wire"):
        fit_wire(points, machine="grbl-bender", eps=0.6)
    pieces, corners = fit_pieces(points, machine="grbl-bender", eps=0.6)
    assert [v for v, _ in corners] == [1] and len(pieces) == 2
    # with room to round the corner, the 104 deg made of bends and arcs the machine keeps
    rounded = fit_wire(points, machine="grbl-bender", eps=5.0)
    turns = [step.angle for step in rounded.program.steps if step.op in ("bend", "arc")]
    assert rounded.feasible and sum(turns) == pytest.approx(104.0, abs=1e-6)
    assert max(angle for _, angle in rounded.bend_points() or [(0, 0.0)]) <= largest_kept_bend(load_machine("grbl-bender"))
    export_program(rounded.program, "grbl", load_machine("grbl-bender"))
    # either side of the 100.46 deg: one bend the machine makes, or a corner refused
    kept = fit_wire(corner(100.4), machine="grbl-bender", eps=0.6)
    assert [round(angle, 6) for _, angle in kept.bend_points()] == [100.4]
    export_program(kept.program, "grbl", load_machine("grbl-bender"))
    with pytest.raises(WireWBError, match=r"turns 100\.6 deg"):
        fit_wire(corner(100.6), machine="grbl-bender", eps=0.6)


def test_a_bend_right_after_an_arc_stays_within_what_the_pin_can_still_turn():
    """After an arc the pin starts from its contact with the curved wire, asin(d / 2R): R 20 mm,
    d 7 mm: 10.08 deg, so the desktop bender keeps at most 110 - 10.08 = 99.92 deg there.  Every
    format accepts just below the fitter's limit; grbl (the held arc) refuses just past it (the
    pieces of fabmo and lra meet the pin's circle up to 0.2 deg nearer rest)."""
    desktop = load_machine("tuneit-desktop")
    machine = bending_machine(desktop)
    for radius in (20.0, 40.0, 120.0):
        limit = float(machine.bend_after_arc_deg(radius))
        assert limit == pytest.approx(110.0 - math.degrees(math.asin(7.0 / (2 * radius))), abs=0.06)
        for bend, accepted in ((limit - 0.01, True), (limit + 0.2, False)):
            program = BendProgram(steps=[Step("feed", length=20.0),
                                         Step("arc", length=radius * math.radians(60.0), angle=60.0),
                                         Step("bend", angle=bend), Step("feed", length=20.0), Step("cut")],
                                  machine=desktop.name)
            for fmt in ("grbl", "fabmo", "lra") if accepted else ("grbl",):
                if accepted:
                    export_program(program, fmt, desktop)
                else:
                    with pytest.raises(WireWBError, match="beyond its largest bend"):
                        export_program(program, fmt, desktop)


def test_a_drawing_no_makeable_chain_fits_is_refused_at_fitting_saying_why():
    """The longest stroke of a Quick, Draw! dolphin at 1 m, epsilon 1 mm: session 3's fitter gave
    a program every format refused at step 14 (a bend turning back right after an arc); now the
    fit says where no chain the machine makes gets past, and why."""
    strokes = wire_io.read_quickdraw(shared_path("curves", "2d", "quickdraw", "dolphin.ndjson"), 0)
    stroke = max(strokes, key=lambda w: w.length())
    stroke = wire_io.scaled(stroke, 1000.0 / stroke.length())
    with pytest.raises(WireWBError, match=r"past 567\.7 of 1000\.0 mm along it .*a turn back against an arc "
                                          r"needs 7 mm of straight wire after it"):
        fit_wire(stroke.points, stroke.closed, "tuneit-desktop", 1.0)
    assert fit_wire(stroke.points, stroke.closed, "tuneit-desktop", 2.0).feasible   # a looser epsilon fits


def test_a_pin_farther_than_l_min_lengthens_every_line_in_fitter_and_planar_programs():
    """A profile whose pin sits 12 mm out but feeds 7 mm: a 9 mm feed between opposite bends
    leaves the wire curved out to the pin, and the exporters refuse the second bend."""
    far = dataclasses.replace(load_machine("tuneit-desktop"),
                              extra=dict(load_machine("tuneit-desktop").extra,
                                         simulation={"pin": {"distance_mm": 12.0}}))
    s_bend = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=30.0), Step("feed", length=9.0),
                                Step("bend", angle=-5.0), Step("feed", length=20.0)], machine=far.name)
    with pytest.raises(WireWBError, match="still curved.*feed at least 12 mm"):
        export_program(s_bend, "grbl", far)
    assert bending_machine(far).min_line_mm == 12.0 and bending_machine("tuneit-desktop").min_line_mm == 7.0
    rest = dataclasses.make_dataclass("Rest", ["lengths", "rest_turns"])([20.0, 9.0, 20.0],
                                                                         [math.radians(30.0), math.radians(-10.0)])
    with pytest.raises(WireWBError, match=r"edge 1 is 9.000 mm, below the 12.0 mm machine 'tuneit-desktop' feeds"):
        rest_templates.bend_program(rest, far, load_material("steel-3mm"))
