"""Line commands of the ASCII DIWire firmware.

Based on the DIWire firmware modified by Doug Kimber and Shane Snipe for ASCII
commands (FoxDotBuild/DIWirebender, ArduinoAscii/ArduinoAscii.ino), 115200 baud,
one command a line: ``F<mm>`` feed, ``R<mm>`` retract, ``B<deg>`` bend (the pin
returns; the firmware ducks the pin by itself when the sign changes),
``Z<deg>`` rotate, ``HS`` set home, ``HG`` go home, ``M<deg>`` and ``S0/1`` to
jog the pin and solenoid.  Values are parsed with atoi: whole millimetres and
degrees, which is this format's resolution.  The firmware clamps bends to
+-120 degrees without a word, so this exporter refuses them instead
(``max_bend_deg``).

Acknowledgements, from the firmware's prints: ``B`` ends with "Current Angle: N"
and ``Z`` with "Current Z: N" once the motion is done; ``F`` prints "feeding"
before it moves and nothing after, so its completion is timed from the step
rate (2000 steps per rev of a 0.75 in roller, 2 ms per step: 0.0668 s/mm);
``HS`` prints nothing.  The exporter starts with ``HS`` so that the firmware's
"Current" reports count from the start of the wire; it never needs ``R``, and
it does not emit ``HG``, which that firmware skips once ``HS`` was given (its
home flag is never cleared).  After power-up the firmware feeds 10 mm by
itself, before any command: trim that end.  Profile block ``exporters.diwire-ascii``.
"""
from ...errors import WireWBError
from . import common
from .common import SETUP

NAME = "diwire-ascii"
DESCRIPTION = "ASCII DIWire firmware line commands (F, B, Z, R, H)"
EXTENSION = ".txt"
BINARY = False
COMPENSATED = True
PROTOCOL = "line"

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "max_bend_deg": 120.0, "arc_segment_deg": 5.0,
    "feed_seconds_per_mm": 0.0668,        # 33.4 steps/mm at 2 ms a step
    "bend_seconds_per_deg": 0.0667,       # 16.7 steps/deg, out and back
    "bend_overhead_s": 0.98,              # 220 extra steps each way plus 100 ms pause
    "rotate_seconds_per_deg": 0.0167,     # 5.56 steps/deg at 3 ms a step
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "max_bend_deg": common.positive,
        "arc_segment_deg": common.positive})


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    body = []
    for op, value in common.whole_unit_ops(program, machine, cfg):
        if op.op == "feed":
            body.append(common.text_line("F%d" % value, op.step, r"^feeding", False,
                                         value * cfg["feed_seconds_per_mm"]))
        elif op.op == "bend":
            if abs(value) > cfg["max_bend_deg"]:
                raise WireWBError("step %d (bend): %d deg is beyond the ASCII DIWire firmware's %g deg, "
                                  "which it would clamp silently" % (op.step, value, cfg["max_bend_deg"]))
            body.append(common.text_line("B%d" % value, op.step, r"^Current Angle:", True,
                                         abs(value) * cfg["bend_seconds_per_deg"] + cfg["bend_overhead_s"]))
        elif op.op == "rotate":
            body.append(common.text_line("Z%d" % value, op.step, r"^Current Z:", True,
                                         abs(value) * cfg["rotate_seconds_per_deg"]))
        else:
            body.append(common.Line("", op.step, pause=True))
    # HS zeroes the firmware's angle counters so its "Current" reports start at 0.
    return [common.text_line("HS", SETUP, seconds=0.05)] + [l for l in body if l.step >= start_step]


def render(program, machine, header=True, timestamp=None):
    head = common.header_lines(program, machine, NAME, timestamp) if header else []
    return common.render_text(lines(program, machine), head, ";")


def parse(text, machine):
    commands = common.int_commands(text, {"f", "b", "z", "hs", "hg", "r"})
    for letter, value in commands:
        if letter == "r":
            raise WireWBError("a retract (R%d) pulls wire back, which a bend program cannot express"
                              % value)
    return common.feed_bend_rotate_ops(commands, settings(machine))
