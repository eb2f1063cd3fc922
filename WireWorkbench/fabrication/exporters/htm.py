"""Manual mode of the How To Mechatronics Arduino 3D wire bender.

Based on the sketch published with "Arduino 3D Wire Bending Machine"
(howtomechatronics.com, projects/arduino-3d-wire-bending-machine; the same
code circulates in many forks): 9600 baud; the line ``manual`` enters manual
mode (it prints "// MANUAL MODE //"), then ``f<mm>`` feeds, ``b<deg>`` /
``b-<deg>`` bends and returns the pin, ``z<deg>`` / ``z-<deg>`` rotates the
bending head, and ``end`` leaves.  Values go through String.toInt(): whole mm
and degrees.  Each command is read with Serial.readString(), which returns
only after 1 s without input, and the firmware prints "Feed N mm wire.",
"Bend N degrees." or "Move Z-Axis N degrees." *before* it moves and nothing
after: the sender can confirm receipt but not completion, and paces the next
command by the step rates of that sketch (48 steps/mm at 1200 steps/s;
16 steps/deg at 700 then 1200 steps/s for a bend, 500 steps/s for z; a
negative bend first swings the pin 43 deg to the other side and back).
Profile block ``exporters.htm``.
"""
from . import common
from .common import SETUP

NAME = "htm"
DESCRIPTION = "How To Mechatronics 3D bender manual mode (f, b, z, end)"
EXTENSION = ".txt"
BINARY = False
COMPENSATED = True
PROTOCOL = "line"

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "arc_segment_deg": 5.0,
    "read_timeout_s": 1.0,                # Serial.readString's default timeout
    "feed_seconds_per_mm": 0.04,          # 48 steps/mm at 1200 steps/s
    "bend_seconds_per_deg": 0.0362,       # 16 steps/deg out at 700/s, back at 1200/s
    "negative_bend_extra_s": 1.45,        # 2 x 43 deg repositioning plus servo waits
    "rotate_seconds_per_deg": 0.032,      # 16 steps/deg at 500 steps/s
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "arc_segment_deg": common.positive})


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    wait = cfg["read_timeout_s"]
    body = []
    for op, value in common.whole_unit_ops(program, machine, cfg):
        if op.op == "feed":
            body.append(common.text_line("f%d" % value, op.step, r"^Feed -?\d+ ?mm wire",
                                         False, value * cfg["feed_seconds_per_mm"]))
        elif op.op == "bend":
            seconds = abs(value) * cfg["bend_seconds_per_deg"] + (cfg["negative_bend_extra_s"] if value < 0 else 0)
            body.append(common.text_line("b%d" % value, op.step, r"^Bend -?\d+ degrees", False, seconds))
        elif op.op == "rotate":
            body.append(common.text_line("z%d" % value, op.step, r"^Move Z-Axis -?\d+ degrees", False,
                                         abs(value) * cfg["rotate_seconds_per_deg"]))
        else:
            body.append(common.Line("", op.step, pause=True))
    enter = common.text_line("manual", SETUP, r"MANUAL MODE", True, wait)
    leave = common.text_line("end", SETUP, seconds=wait)
    return [enter] + [line for line in body if line.step >= start_step] + [leave]


def render(program, machine, header=True, timestamp=None):
    head = common.header_lines(program, machine, NAME, timestamp) if header else []
    return common.render_text(lines(program, machine), head, ";")


def parse(text, machine):
    commands = common.int_commands(text, {"manual", "f", "b", "z", "end"})
    return common.feed_bend_rotate_ops(commands, settings(machine))
