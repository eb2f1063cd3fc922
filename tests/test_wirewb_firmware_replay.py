"""Machine files replayed through independent models of their firmwares (tests/firmware_models.py).

For the ASCII DIWire, the original DIWire and the How To Mechatronics sketch:
the exporter's job goes into the model as the firmware would read it, and
the wire the model makes (its feeds from the steps it takes) must equal the
bend program: total feed, every bend (as a plane turn and an unsigned angle,
so that a negative bend made with the head turned 180 deg counts as what it
is) and the end point; and every acknowledgement the sender waits for must be
exactly what the firmware prints for that line.  Then each defect the
firmwares have, and the sender over pseudo-terminals against the models.
"""
import dataclasses
import math
import os
import re
import time

import numpy as np
import pytest
from conftest import shared_path
from firmware_models import (AsciiDiwire, FabmoDiwire, HtmSketch, OriginalDiwire, PinBender,
                             PtyFirmware, c_atol)

from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication import bend_program, exporters, serial_link
from WireWorkbench.fabrication.bend_program import BendProgram, Step
from WireWorkbench.fabrication.exporters import common, diwire_ascii, diwire_binary, grbl, htm
from WireWorkbench.fabrication.serial_link import protocol, transport
from WireWorkbench.geometry import wire_io
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.fitting import fit_wire

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = bend_program.load(os.path.join(ROOT, "examples", "programs", "hook.json"))
BRACKET = bend_program.load(os.path.join(ROOT, "examples", "programs", "bracket.json"))
BRACKET_FLAT = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=-30.0), Step("feed", length=30.0),
                                  Step("bend", angle=60.0), Step("feed", length=15.0)], name="flat bracket")
FORMAT = {"diwire-ascii": "diwire-ascii", "diwire-original": "diwire-binary", "htm-3d-bender": "htm"}


def variant(machine_name, **block):
    machine = load_machine(machine_name)
    format_name = FORMAT[machine_name]
    blocks = dict(machine.extra.get("exporters", {}))
    blocks[format_name] = {**blocks.get(format_name, {}), **block}
    return dataclasses.replace(machine, extra=dict(machine.extra, exporters=blocks))


@pytest.fixture(scope="module")
def fitted():
    """A 2.4 m 3D wire (the Fabricable 3D Wire Art bunny) fitted for each machine, as fitted: the
    fitter keeps the pin distance of straight wire after each arc that a bend turns back against
    (until session 4 these tests put a feed after every arc by hand, else the pin check refused)."""
    wire = wire_io.read_wires(shared_path("curves", "3d", "fab3dwire_bunny_controls.obj"))[0]
    wire = wire_io.resampled(wire_io.scaled(wire, 2500.0 / wire.length()), 150)
    return {name: dataclasses.replace(fit_wire(wire.points, False, name, 2.0, "dp").program, machine=name)
            for name in ("diwire-ascii", "htm-3d-bender")}


def test_a_bend_the_arc_before_it_puts_across_the_pin_is_refused():
    program = BendProgram(steps=[Step("feed", length=20.0), Step("arc", length=40.0, angle=60.0),
                                 Step("bend", angle=-5.0), Step("feed", length=20.0)], machine="diwire-ascii")
    with pytest.raises(WireWBError, match=r"step 2 \(bend\): the wire the pin meets is still curved.*feed at "
                                          r"least 15 mm between them"):
        exporters.job_lines(program, "diwire-ascii", "diwire-ascii")


@pytest.fixture(scope="module")
def fitted_2d():
    """A 1.2 m planar wire (the longest stroke of a Quick, Draw! swan) fitted for the FabMo DIWire."""
    strokes = wire_io.read_quickdraw(shared_path("curves", "2d", "quickdraw", "swan.ndjson"), 0)
    stroke = max(strokes, key=lambda w: w.length())
    stroke = wire_io.scaled(stroke, 1200.0 / stroke.length())
    return dataclasses.replace(fit_wire(stroke.points, False, "fabmo-diwire", 2.0, "dp").program,
                               machine="fabmo-diwire")


# -- what the model made against what was designed ------------------------------------------

def plane_bends(moves):
    """(plane turn since the last bend mod 360, unsigned angle) per bend: a bend the other way
    is the same bend in the plane turned 180 deg."""
    bends, turn = [], 0.0
    for op, value in moves:
        if op == "rotate":
            turn += value
        elif op == "bend":
            if value < 0:
                turn += 180.0
            bends.append((turn % 360.0, abs(value)))
            turn = 180.0 if value < 0 else 0.0
    return bends


def wire_of(moves):
    steps = [Step("feed", length=v) if op == "feed" else Step(op, angle=v) for op, v in moves]
    return bend_program.replay(BendProgram(steps=steps))


def assert_wire_made(moves, program, machine, tolerance_mm, heading_deg=1.0):
    """The wire the pin moves make (PinBender: the arc models inverted independently) ends where
    the program's does, heading the same way; returns the end point's error."""
    end, heading = PinBender(machine).make(moves)
    want = bend_program.replay(program)
    error = float(np.linalg.norm(end - want.points[-1]))
    turn = math.degrees(math.acos(np.clip(heading @ want.frames[-1][0], -1.0, 1.0)))
    assert error <= tolerance_mm and turn <= heading_deg, (error, turn)
    return error


def assert_made_as_designed(moves, program, machine, arc_segment_deg, step_mm, rotate_step=0.0, feed_made=None):
    """Whole-unit firmwares: every feed, stroke and rotation the model made against the exporter's
    (strokes from the feeds the firmware makes), then the wire those moves make against the program."""
    designed = [(op.op, op.value) for op in common.machine_ops(program, machine, arc_segment_deg, whole_feeds=True,
                                                               feed_made=feed_made) if op.op != "cut"]
    fed = [v for op, v in moves if op == "feed"]
    # whole mm, rounding carried: the total is within half a mm, plus at most a step per command
    assert abs(sum(fed) - sum(v for op, v in designed if op == "feed")) <= 0.5 + len(fed) * step_mm
    made_bends, want_bends = plane_bends(moves), plane_bends(designed)
    assert len(made_bends) == len(want_bends)
    for (turn, angle), (want_turn, want_angle) in zip(made_bends, want_bends):
        assert abs(angle - want_angle) <= 1.0 + 1e-9                  # whole degrees, carried
        assert abs((turn - want_turn + 180.0) % 360.0 - 180.0) <= 1.0 + rotate_step
    # whole mm and degrees, carried: each stroke is within a degree (checked above), and those
    # degrees move the end of a long wire by up to about 1 % of its length (11.4 mm on the
    # fitted 2.4 m wire); 1.5 mm on the 100 mm examples
    # the heading: within 2 deg on the examples; on the fitted 2.4 m wire (213 strokes, 83
    # rotations) carrying keeps each axis's sum within a unit, but in 3D rounded rotations tilt
    # what follows and do not cancel exactly: 3.0 to 3.2 deg measured over fitter versions, 4 allowed
    return assert_wire_made(moves, program, machine, max(1.5, 0.01 * program.total_length()),
                            2.0 if program.total_length() < 1000 else 4.0)


def re_search(pattern, text):
    return re.search(pattern, text, re.M) is not None


# -- ASCII DIWire ---------------------------------------------------------------------------

def replay_ascii(program, machine, start_step=0):
    """The job into the model after its boot, each line's acknowledgement checked."""
    model = AsciiDiwire()
    model.boot()
    for line in exporters.job_lines(program, "diwire-ascii", machine, start_step):
        before = len(model.printed)
        for byte in line.data:
            model.serial_byte(byte)
        printed = model.printed[before:]
        if line.ack:
            assert re_search(line.ack, "\n".join(printed)), (line.text, printed)
        assert not any(text.startswith("Unknown Command") for text in printed)
    assert not model.split_bend
    return model


@pytest.mark.parametrize("name", ["hook", "bracket"])
def test_ascii_examples_replayed_through_the_firmware(name):
    machine = load_machine("diwire-ascii")
    program = dataclasses.replace({"hook": HOOK, "bracket": BRACKET}[name], machine="diwire-ascii")
    model = replay_ascii(program, machine)
    # the boot feed is one of the model's moves: the wire starts at its start, all the same
    assert model.moves[0] == pytest.approx(("feed", 10.0), abs=0.04)
    assert_made_as_designed(model.moves, program, machine, 5.0, AsciiDiwire.ROLLER_MM / 2000,
                            rotate_step=0.18, feed_made=diwire_ascii.feed_made)


def test_ascii_long_fitted_wire_replayed(fitted):
    machine = load_machine("diwire-ascii")
    program = fitted["diwire-ascii"]
    assert program.total_length() > 2000 and sum(1 for s in program.steps if s.op == "bend") > 50
    model = replay_ascii(program, machine)
    assert_made_as_designed(model.moves, program, machine, 5.0, AsciiDiwire.ROLLER_MM / 2000,
                            rotate_step=0.18, feed_made=diwire_ascii.feed_made)


def test_ascii_boot_feed_would_acknowledge_a_naive_first_feed():
    model = AsciiDiwire()
    model.boot()
    assert model.printed == ["feeding", "10.00"]              # before any command
    lines = exporters.job_lines(HOOK, "diwire-ascii", "diwire-ascii")
    first_feed = lines[1]
    assert re_search(r"^feeding", "\n".join(model.printed))  # the old acknowledgement matched it
    assert not re_search(first_feed.ack, "\n".join(model.printed))
    assert first_feed.text == "F50"                           # 60 mm designed, 10 fed at boot
    # and the sender listens only after the boot message, the boot feed's time and a flush
    streamer = protocol.LineStreamer(lines, len(HOOK.steps), **exporters.module_for("diwire-ascii").boot(
        load_machine("diwire-ascii")))
    streamer.start(0.0)
    assert streamer.take_actions() == ["reset"] and streamer.take_output() == b""
    for text in model.printed:
        streamer.receive(text, 1.0)
    streamer.tick(1.5)
    assert streamer.take_output() == b""                      # the boot feed still runs
    streamer.tick(2.0)
    assert streamer.take_actions() == ["flush"] and streamer.take_output() == b"HS\n"


def test_ascii_resume_after_a_bend_retracts_the_boot_feed():
    lines = exporters.job_lines(BRACKET, "diwire-ascii", "diwire-ascii", start_step=1)
    assert [line.text for line in lines[:3]] == ["HS", "R10", "B90"]
    model = replay_ascii(BRACKET, load_machine("diwire-ascii"), start_step=1)
    assert sum(v for op, v in model.moves[:2] if op == "feed") == pytest.approx(0.0, abs=0.04)


def test_ascii_crlf_runs_every_command_twice_so_we_send_lf_only():
    model = AsciiDiwire()
    for byte in b"F60\r\nB30\r\n":
        model.serial_byte(byte)
    assert [op for op, _ in model.moves] == ["feed", "feed", "bend", "bend"]   # the defect
    machine = load_machine("diwire-ascii")
    text = exporters.export_program(HOOK, "diwire-ascii", machine)
    assert "\r" not in text and "LF line ends only" in text
    assert all(b"\r" not in line.data for line in exporters.job_lines(HOOK, "diwire-ascii", machine))
    with pytest.raises(WireWBError, match="CR line ends: this firmware ends a line at CR too"):
        exporters.parse_program(text.replace("\n", "\r\n"), "diwire-ascii", machine)


def test_ascii_bend_beyond_what_the_firmware_clamps_is_refused():
    program = BendProgram(steps=[Step("feed", length=30.0), Step("bend", angle=130.0)])
    machine = dataclasses.replace(load_machine("diwire-ascii"), max_bend_deg=180.0)
    with pytest.raises(WireWBError, match=r"130 deg is beyond the ASCII DIWire firmware's 120 deg.*310-313"):
        exporters.export_program(program, "diwire-ascii", machine)


# -- original DIWire ------------------------------------------------------------------------

def replay_binary(program, machine):
    """Every byte alone in the buffer, as 100 ms apart; acknowledgements checked."""
    model = OriginalDiwire()
    lines = exporters.job_lines(program, "diwire-binary", machine)
    for line in lines:
        before = len(model.printed)
        for byte in line.data:
            model.burst([byte])
        if line.data:
            assert re_search(line.ack, "\n".join(model.printed[before:])), line.text
    return model, lines


@pytest.mark.parametrize("name", ["hook", "bracket"])
def test_binary_examples_replayed_through_the_firmware(name):
    machine = load_machine("diwire-original")
    program = {"hook": HOOK, "bracket": BRACKET}[name]
    model, lines = replay_binary(program, machine)
    assert not [move for move in model.moves if move[0] == "bad bend"]
    eject = model.moves.pop()
    assert eject[0] == "feed" and eject[1] == pytest.approx(50.0, abs=0.04)
    assert_made_as_designed(model.moves, program, machine, 5.0, 25.4 * math.pi / 2000, rotate_step=0.18,
                            feed_made=diwire_binary.feed_made)
    # completion estimated from the firmware's own timing: the model's time, within 1 %
    end = next(line for line in lines if line.text == "end")
    assert end.seconds == pytest.approx(model.seconds, rel=0.01)
    if name == "hook":
        # 18.2 s before: the operator cut too early (40 s while strikes were 5 deg strokes; the
        # strokes now reach past the wire the arc curves away from the pin, up to 25 deg)
        assert 45.0 < end.seconds < 52.0


def test_binary_150_degrees_is_refused_because_a_split_bend_does_not_add_up():
    program = BendProgram(steps=[Step("feed", length=30.0), Step("bend", angle=150.0),
                                 Step("feed", length=20.0)])
    # what the old split did: 123 + 27, the second part from rest never reaching the wire
    model = OriginalDiwire()
    for byte in [126, 30, 125, 123, 125, 27, 126, 20, 127]:
        model.burst([byte])
    assert [op for op, _ in model.moves[:4]] == ["feed", "bad bend", "bad bend", "feed"]
    with pytest.raises(WireWBError, match="beyond its largest bend 120 deg; a bend cannot be split"):
        exporters.export_program(program, "diwire-binary", "diwire-original")
    roomy = dataclasses.replace(load_machine("diwire-original"), max_bend_deg=180.0)
    with pytest.raises(WireWBError, match=r"150 deg .* dead code \(Arduino.txt:108-114\).*split bend"):
        exporters.export_program(program, "diwire-binary", roomy)


def test_binary_long_fitted_wire_is_refused_for_its_memory(fitted):
    program = dataclasses.replace(fitted["diwire-ascii"], machine="diwire-original")
    with pytest.raises(WireWBError, match=r"the program needs \d+ bytes; the original DIWire firmware "
                                          r"stores at most 300"):
        exporters.job_lines(program, "diwire-binary", "diwire-original")


def test_binary_bytes_arriving_together_lose_the_second():
    model = OriginalDiwire()
    model.burst([126, 40])                  # no pause between marker and value
    model.burst([127])
    assert model.printed[0] == "40" and model.moves == [("feed", pytest.approx(50.0, abs=0.04))]


def test_binary_second_program_without_reset_runs_the_first_again_and_is_stopped():
    machine = load_machine("diwire-original")
    first = BendProgram(steps=[Step("feed", length=30.0), Step("bend", angle=45.0)])
    second = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=-30.0)])
    model = OriginalDiwire()
    for program in (first, second):
        for byte in exporters.export_program(program, "diwire-binary", machine):
            model.burst([byte])
    bends = [value for op, value in model.moves if op == "bend"]
    assert bends == [45.0, 45.0, -30.0]      # the defect: the first program ran twice
    # the sender reads that echo against what it sent and resets the board before it moves
    lines = exporters.job_lines(second, "diwire-binary", machine)
    streamer = protocol.LineStreamer(lines, 2, byte_interval=0.1)
    streamer.start(0.0)
    held = OriginalDiwire()
    for byte in exporters.export_program(first, "diwire-binary", machine):
        held.burst([byte])
    held.run = lambda: None                  # the board would move only after 1 s
    now = 0.0
    while streamer.outcome is None and now < 5.0:
        data = streamer.take_output()
        if data:
            before = len(held.printed)
            held.burst(data)
            for text in held.printed[before:]:
                streamer.receive(text, now)
        now += 0.01
        streamer.tick(now)
    assert streamer.outcome.status == "fault" and "reset through DTR" in streamer.outcome.message
    assert "reset" in streamer.take_actions()


def test_binary_bytes_are_paced_across_commands():
    lines = exporters.job_lines(HOOK, "diwire-binary", "diwire-original")
    streamer = protocol.LineStreamer(lines, len(HOOK.steps), byte_interval=0.1)
    streamer.start(0.0)
    times, now = [], 0.0
    while streamer.outcome is None and now < 60.0:
        data = streamer.take_output()
        times += [now] * len(data)
        for _ in data:
            streamer.receive("-1", now)       # the firmware's answer to a byte stored alone
        if streamer.needs_operator:
            streamer.operator_done(now)
        now += 0.005
        streamer.tick(now)
    assert len(times) == sum(len(line.data) for line in lines)
    assert min(np.diff(times)) >= 0.1 - 1e-9


# -- How To Mechatronics --------------------------------------------------------------------

def replay_htm(program, machine, sign_initialised=False):
    model = HtmSketch(sign_initialised)
    for line in exporters.job_lines(program, "htm", machine):
        if not line.data:
            continue
        before = len(model.printed)
        model.read(line.data.decode())
        if line.ack:
            assert re_search(line.ack, "\n".join(p.strip() for p in model.printed[before:])), line.text
    assert not model.faults and not model.in_manual
    return model


def test_htm_hook_replayed_on_the_fixed_sketch():
    # the stock sketch cannot make the arc's strikes (see test_wirewb_arc_springback): fixed sketch
    machine = variant("htm-3d-bender", sign_initialised=True)
    model = replay_htm(HOOK, machine, sign_initialised=True)
    assert_made_as_designed(model.moves, HOOK, machine, 5.0, 0.0)


def test_htm_long_fitted_wire_refused_unless_the_sketch_initialises_sign(fitted):
    program = fitted["htm-3d-bender"]
    with pytest.raises(WireWBError, match=r"'b\d+' would make the sketch go on to a second pin move toward "
                                          r"sign\*\d+\*16 steps with 'int sign' never set"):
        exporters.job_lines(program, "htm", "htm-3d-bender")
    machine = variant("htm-3d-bender", sign_initialised=True)
    model = replay_htm(program, machine, sign_initialised=True)
    assert_made_as_designed(model.moves, program, machine, 5.0, 0.0)


def test_htm_negative_bend_reaches_the_uninitialised_sign_and_is_never_sent():
    model = HtmSketch()
    model.read("manual")
    model.read("b-30\n")
    assert model.faults and "sign uninitialised" in model.faults[0]
    assert c_atol("5\n") == 5 and HtmSketch().sign_initialised is False
    flat = dataclasses.replace(load_machine("htm-3d-bender"), dimensions=2)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=-30.0)])
    with pytest.raises(WireWBError, match=r"uninitialised 'int sign' path \(3dwirebendingmachine.ino :425"):
        exporters.job_lines(program, "htm", flat)
    texts = [line.text for line in exporters.job_lines(program, "htm", "htm-3d-bender")]
    assert texts == ["manual", "f20", "z180", "b30", "z-180", "end"]
    assert "made as positive ones with the head turned 180 deg" in exporters.export_program(program, "htm",
                                                                                          "htm-3d-bender")


def test_htm_700_mm_feed_is_split_below_the_16_bit_overflow():
    model = HtmSketch()
    model.read("manual")
    model.read("f700\n")
    assert model.faults == ["feeder runs away: 700 * 48 overflows"]
    program = BendProgram(steps=[Step("feed", length=700.0), Step("bend", angle=30.0), Step("feed", length=20.0)])
    machine = load_machine("htm-3d-bender")
    assert [line.text for line in exporters.job_lines(program, "htm", machine)][1:3] == ["f682", "f18"]
    model = replay_htm(program, machine)
    assert sum(v for op, v in model.moves if op == "feed") == 720.0


def test_htm_second_manual_on_one_connection_is_ignored():
    model = HtmSketch()
    for text in ("manual", "f20\n", "end\n", "manual", "f30\n"):
        model.read(text)
    assert model.moves == [("feed", 20.0)] and model.printed.count("  // MANUAL MODE //") == 2
    assert sum(1 for line in exporters.job_lines(BRACKET_FLAT, "htm", "htm-3d-bender") if line.text == "manual") == 1


# -- FabMo and LRA --------------------------------------------------------------------------

def fabmo_moves(text):
    """Y fed, X pin positions of G1, as g2core runs them: G20 feeds in inches, pin in its own units."""
    scale, moves = 1.0, []
    for raw in text.splitlines():
        if raw.startswith("("):
            continue
        if raw in ("G20", "G21"):
            scale = 25.4 if raw == "G20" else 1.0
        elif raw.startswith("G1 Y"):
            moves.append(("feed", float(raw.split()[1][1:]) * scale))
        elif raw.startswith("G1 X"):
            moves.append(("pin", float(raw.split()[1][1:])))
    return moves


@pytest.mark.parametrize("units", ["in", "mm"])
def test_fabmo_units_are_the_machines_and_only_feeds_are_converted(units):
    machine = variant_fabmo(units=units)
    text = exporters.export_program(HOOK, "fabmo", machine)
    assert ("G20" if units == "in" else "G21") in text.splitlines()
    assert ("G21" if units == "in" else "G20") not in text.splitlines()
    moves = fabmo_moves(text)
    feeds = [v for op, v in moves if op == "feed"]
    want = [op.value for op in common.machine_ops(HOOK, machine, 5.0, rotation=False) if op.op == "feed"]
    assert feeds == pytest.approx(want, abs=5e-4 + 1e-9)     # half a unit of the last decimal
    pins = [v for op, v in moves if op == "pin"]
    strokes = [op.value for op in common.machine_ops(HOOK, machine, 5.0, rotation=False) if op.op == "bend"]
    assert pins == pytest.approx(strokes, abs=5e-4)                 # degrees, never x 25.4
    assert min(pins) == pytest.approx(-60.0) and max(pins) > 20.0  # the strikes reach past the curved wire
    back = exporters.parse_program(text, "fabmo", machine)
    assert back.total_length() == pytest.approx(sum(want), abs=5e-4 * len(want))
    assert "pin offsets are 0, uncalibrated" in text


@pytest.mark.parametrize("which", ["hook", "fitted"])
def test_fabmo_replayed_on_a_diwire_calibrated_in_inches(which, fitted_2d):
    machine = load_machine("fabmo-diwire")
    program = dataclasses.replace(HOOK, machine="fabmo-diwire") if which == "hook" else fitted_2d
    if which == "fitted":
        assert program.total_length() > 1000 and sum(1 for s in program.steps if s.op == "arc") >= 5
    model = FabmoDiwire("in")
    model.run(exporters.export_program(program, "fabmo", machine))
    assert model.faults == []
    designed = [(op.op, op.value) for op in common.machine_ops(program, machine, 5.0, rotation=False)
                if op.op != "cut"]
    assert [op for op, _ in model.moves] == [op for op, _ in designed]
    for (_, made), (_, want) in zip(model.moves, designed):
        assert made == pytest.approx(want, abs=5e-4 + 1e-9)        # every feed and bend
    assert sum(v for op, v in model.moves if op == "feed") == pytest.approx(
        sum(v for op, v in designed if op == "feed"), abs=5e-4 * len(designed))
    assert_wire_made(model.moves, program, machine, 0.05, 0.05)


def test_fabmo_millimetre_job_on_an_inch_machine_scales_the_pin():
    """The defect: G21 on a DIWire calibrated in inches divides every pin and duck move by 25.4."""
    model = FabmoDiwire("in")
    model.run(exporters.export_program(HOOK, "fabmo", variant_fabmo(units="mm")))
    assert model.faults                                       # the pin is never where the app puts it
    bends = [v for op, v in model.moves if op == "bend"]
    strokes = [op.value for op in common.machine_ops(HOOK, load_machine("fabmo-diwire"), 5.0, rotation=False)
               if op.op == "bend"]
    assert max(bends) == pytest.approx(max(strokes) / 25.4, abs=1e-4)


def variant_fabmo(**block):
    machine = load_machine("fabmo-diwire")
    blocks = {"fabmo": {**machine.extra["exporters"]["fabmo"], **block}}
    return dataclasses.replace(machine, extra=dict(machine.extra, exporters=blocks))


def test_lra_ybc_form_has_unsigned_angles_and_the_same_wire():
    machine = load_machine("grbl-bender")
    machine = dataclasses.replace(machine, extra=dict(machine.extra, exporters={"lra": {"form": "ybc"}}))
    text = exporters.export_program(BRACKET, "lra", machine, header=False)
    rows = [line.split(",") for line in text.splitlines()[1:]]
    assert all(float(a) >= 0 and 0 <= float(r) < 360 for _, r, a, _ in rows)
    assert any(float(r) == 270.0 for _, r, a, _ in rows)      # rotate 90, then -45: 270 and +45
    back = exporters.parse_program(text, "lra", machine)
    made, want = bend_program.replay(back), bend_program.replay(BRACKET)
    assert np.linalg.norm(made.points[-1] - want.points[-1]) < 0.01        # 3 decimals


# -- the sender over pseudo-terminals, against the models ----------------------------------

def send(program, machine, peer, **options):
    options.setdefault("operator", lambda message: True)
    options.setdefault("timeouts", {"ack_timeout": 1.0})
    return serial_link.send(program, machine, peer.port, **options)


FAST_ASCII = {"step_s": 1e-5, "z_step_s": 1e-5, "byte_s": 0.0, "boot_timeout_s": 3.0}


def test_ascii_sender_waits_for_the_boot_and_the_whole_wire_is_made():
    machine = variant("diwire-ascii", **FAST_ASCII)
    program = dataclasses.replace(BRACKET, machine="diwire-ascii")
    peer = PtyFirmware("ascii", AsciiDiwire)
    try:
        outcome = send(program, machine, peer)
    finally:
        peer.close()
    assert outcome.status == "done" and peer.lost == b""        # nothing sent into the bootloader
    model = peer.models[-1]
    assert_made_as_designed(model.moves, program, machine, 5.0, AsciiDiwire.ROLLER_MM / 2000,
                            rotate_step=0.18, feed_made=diwire_ascii.feed_made)


def test_ascii_sender_refuses_a_board_that_never_boots():
    machine = variant("diwire-ascii", **dict(FAST_ASCII, boot_timeout_s=0.5))
    program = dataclasses.replace(BRACKET, machine="diwire-ascii")
    peer = PtyFirmware("ascii", AsciiDiwire, boot_s=30.0)
    try:
        with pytest.raises(WireWBError, match=r"no boot message from the firmware within 0.5 s .*'\^feeding"):
            send(program, machine, peer)
    finally:
        peer.close()


def test_binary_sender_resets_paces_and_reads_the_echo():
    machine = variant("diwire-original", byte_interval_s=0.03, boot_s=0.3, step_s=1e-6, z_step_s=1e-6)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=-60.0), Step("feed", length=150.0),
                                 Step("cut")], machine="diwire-original")
    peer = PtyFirmware("binary", OriginalDiwire)
    try:
        outcome = send(program, machine, peer)
    finally:
        peer.close()
    model = peer.models[-1]
    assert outcome.status == "done" and not outcome.confirmed
    assert peer.lost == b"" and model.printed[:2] == ["-1", "-1"]
    assert [op for op, _ in model.moves] == ["feed", "bend", "feed", "feed", "feed"]   # 150 = 123 + 27; eject
    assert min(np.diff(peer.byte_times)) >= 0.025


def test_binary_sender_stops_a_board_that_kept_an_earlier_program(monkeypatch):
    machine = variant("diwire-original", byte_interval_s=0.03, boot_s=0.3, step_s=1e-6, z_step_s=1e-6)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=30.0)], machine="diwire-original")
    peer = PtyFirmware("binary", OriginalDiwire, reset_on_open=False)
    resets = []
    try:
        assert send(program, machine, peer).status == "done"
        peer.models[-1].run = lambda: resets.append("ran") if not resets else None   # would move after 1 s
        monkeypatch.setattr(transport.SerialTransport, "reset_board", lambda self: resets.append("reset") or False)
        outcome = send(program, machine, peer)
    finally:
        peer.close()
    assert outcome.status == "fault" and "holds something else" in outcome.message
    assert resets[:1] == ["reset"] and resets.count("reset") == 2     # before the job, and on the echo


def test_htm_sender_resets_before_every_job_so_manual_works_twice(monkeypatch):
    monkeypatch.setattr(htm, "feed_seconds", lambda mm: 0.01)
    monkeypatch.setattr(htm, "bend_seconds", lambda degrees: 0.01)
    machine = variant("htm-3d-bender", boot_s=0.3, homing_s=0.5, read_timeout_s=0.05)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=30.0), Step("feed", length=15.0)],
                          machine="htm-3d-bender")
    peer = PtyFirmware("htm", HtmSketch)
    try:
        outcomes = [send(program, machine, peer)]
        time.sleep(0.1)                       # the port closed a moment: the peer sees the hang-up
        outcomes.append(send(program, machine, peer))
    finally:
        peer.close()
    assert [outcome.status for outcome in outcomes] == ["done", "done"]
    assert [model.moves for model in peer.models] == [[("feed", 20.0), ("bend", 30.0), ("feed", 15.0)]] * 2


def test_htm_without_a_reset_the_second_job_stops_at_its_first_command(monkeypatch):
    monkeypatch.setattr(htm, "feed_seconds", lambda mm: 0.01)
    monkeypatch.setattr(htm, "bend_seconds", lambda degrees: 0.01)
    machine = variant("htm-3d-bender", boot_s=0.3, homing_s=0.5, read_timeout_s=0.05)
    program = BendProgram(steps=[Step("feed", length=20.0), Step("bend", angle=30.0)], machine="htm-3d-bender")
    peer = PtyFirmware("htm", HtmSketch, reset_on_open=False)
    try:
        first = send(program, machine, peer)
        second = send(program, machine, peer, timeouts={"ack_timeout": 0.5})
    finally:
        peer.close()
    assert first.status == "done" and second.status == "fault"
    assert "no reply from the firmware to line 2 'f20'" in second.message
    assert peer.models[0].moves == [("feed", 20.0), ("bend", 30.0)]   # nothing more was made


def test_htm_sketch_that_never_answers_manual():
    class Mute(HtmSketch):
        def read(self, text):
            pass
    machine = variant("htm-3d-bender", boot_s=0.2, homing_s=0.2, read_timeout_s=0.05)
    peer = PtyFirmware("htm", Mute)
    try:
        outcome = send(dataclasses.replace(BRACKET_FLAT, machine="htm-3d-bender"), machine, peer,
                       timeouts={"ack_timeout": 0.3})
    finally:
        peer.close()
    assert outcome.status == "fault" and "no reply from the firmware to line 1 'manual'" in outcome.message


# -- Grbl settings and the header's lengths ----------------------------------------------

GRBL_DEFAULTS = "\n".join("$%d=%s" % item for item in
                          [(0, "10"), (20, "0"), (21, "0"), (22, "0"), (110, "500.000"), (111, "500.000"),
                           (112, "500.000"), (130, "200.000")])


def test_grbl_settings_the_profile_needs_against_grbls_defaults():
    machine = load_machine("grbl-bender")
    problems = grbl.check_controller_settings(GRBL_DEFAULTS, machine)
    assert problems == [
        "$110=500, but machine 'grbl-bender' needs $110>=3000: maximum rate of X, the bend axis, at least "
        "the profile's F3000, which Grbl would slow silently",
        "$111=500, but machine 'grbl-bender' needs $111>=600: maximum rate of Y, the feed axis, at least "
        "the profile's F600, which Grbl would slow silently",
        "$112=500, but machine 'grbl-bender' needs $112>=1800: maximum rate of Z, the rotation axis, at least "
        "the profile's F1800, which Grbl would slow silently"]
    tuned = GRBL_DEFAULTS.replace("$110=500", "$110=4000").replace("$111=500", "$111=800").replace(
        "$112=500", "$112=2000").replace("$20=0", "$20=1")
    assert grbl.check_controller_settings(tuned, machine) == [
        "$20=1, but machine 'grbl-bender' needs $20=0: soft limits off: the feed axis moves on without end"]
    text = exporters.export_program(HOOK, "grbl", machine)
    assert "(Grbl settings needed: $20=0, $110>=3000, $111>=600, $112>=1800)" in text


def test_header_gives_the_length_fed_as_well_as_designed():
    text = exporters.export_program(HOOK, "grbl", "grbl-bender")
    assert "(6 steps, 157.8 mm of wire designed, 157.8 mm fed)" in text    # fed past the held pin
    strikes = exporters.export_program(HOOK, "diwire-ascii", "diwire-ascii")
    assert "; 6 steps, 157.8 mm of wire designed, 158.0 mm fed" in strikes  # strikes circumscribe it, whole mm
    assert "157.8 mm of wire designed, 157.8 mm fed" in exporters.export_program(HOOK, "lra", "grbl-bender")


@pytest.mark.parametrize("machine,boot_feed", [(variant("htm-3d-bender", sign_initialised=True, arc_segment_deg=20.0), 0),
                                               (load_machine("diwire-ascii"), 10)])
def test_header_of_a_whole_mm_firmware_gives_what_its_commands_feed(machine, boot_feed):
    # the header used to expand the program again without the whole-mm rounding: 158.5 mm
    # (htm) and 157.9 mm (diwire-ascii) "fed" over commands that feed 158 mm
    text = exporters.export_program(HOOK, FORMAT[machine.name], machine)
    commands = common.int_commands(text, {"manual", "end", "hs", "f", "b", "z", "r"})
    fed = sum(value for letter, value in commands if letter == "f") + boot_feed - sum(
        value for letter, value in commands if letter == "r")
    assert fed == 158 and "157.8 mm of wire designed, 158.0 mm fed" in text


def test_transport_reset_and_flush_on_a_pseudo_terminal():
    master, slave = os.openpty()
    try:
        link = transport.SerialTransport(os.ttyname(slave), 9600)
        try:
            assert link.reset_board() is False          # a pty has no DTR line: said, not raised
            os.write(master, b"feeding\r\n10.00\r\npartial")
            time.sleep(0.05)
            link.flush_input()
            os.write(master, b"Current Z: 0\r\n")
            deadline, lines = time.monotonic() + 1.0, []
            while not lines and time.monotonic() < deadline:
                lines = link.read_lines()
            assert lines == ["Current Z: 0"]             # the boot output and the partial line are gone
        finally:
            link.close()
    finally:
        os.close(master)
        os.close(slave)
