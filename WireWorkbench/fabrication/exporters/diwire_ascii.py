"""Line commands of the ASCII DIWire firmware, as that firmware runs them.

Based on the DIWire firmware modified by Doug Kimber and Shane Snipe for ASCII
commands (FoxDotBuild/DIWirebender, ArduinoAscii/ArduinoAscii.ino; line
numbers below are that file's), 115200 baud, one command a line: ``F<mm>``
feed, ``R<mm>`` retract, ``B<deg>`` bend (the pin returns; the firmware ducks
the pin by itself when the bend side changes, :314-318), ``Z<deg>`` rotate,
``HS`` set home.  Values are parsed with atoi (:261): whole millimetres and
degrees, which is this format's resolution.

What the firmware does with the bytes, and the rules it imposes here:

- Boot: opening the port resets the board (DTR); what arrives while the
  bootloader runs is lost.  The first pass of loop() then feeds 10 mm by
  itself (:409) and prints "feeding" and "10.00".  The sender resets the board,
  waits for exactly that boot message and for the boot feed to end, flushes
  the input and only then sends: otherwise the boot-time "feeding" would
  acknowledge the first feed.  The boot feed is part of the wire: the first
  feed of every job is shortened by ``boot_feed_mm``, or the job starts with
  ``R<boot_feed_mm>`` (retract) when it does not begin with a long enough feed.
- Line ends: serialEvent() ends a line at LF *and* at CR (:385) and keeps the
  previous command in its buffer, so the empty line after a CR runs the last
  command again (a CRLF file feeds and bends everything twice).  Every line
  is sent with LF only, never CR; the file is written with LF only too.
- Reading: serialEvent() takes one byte per pass of loop(), which waits
  100 ms each pass (:380, :405): a line takes ``byte_s`` per byte to arrive.
- Replies, matched with the values echoed (so a reply to another command
  cannot acknowledge this one): ``F`` prints "feeding" and the value as a
  float ("60.00") before it moves and nothing after (:213-214), so its
  completion is timed; ``B`` prints "bending", the value, and after the motion
  "Current Angle: N", the sum of the bends since ``HS`` (:127-128, :320-323);
  ``Z`` prints "Z bending V" and "Current Z: N" (:191-192, :346-349);
  ``HS`` prints nothing.  The job starts with ``HS`` so the sums start at 0.
  Every job (a resumed one too) starts from the firmware's reset state: pin
  side cw (:83), sums 0.  A job resumed after a bend that ducked the pin to
  the other side needs the pin put back first: the firmware cannot know.
- Limits: bends are clamped to +-120 degrees without a word (:310-313): this
  exporter refuses them instead (``max_bend_deg``).  A bend cannot be split:
  the pin swings out from rest and back (:152-163).
- Timing: 2 ms a step (:77-78); feeds of floor(2000 mm / (0.75 in pi)) + 1
  steps (:216-220), bends calibrated as the original firmware's (:136-148),
  out and back with 100 ms between, ducks of 100 ms and 751 steps (:247-253),
  rotations of 3 ms steps (:199-206).

Profile block ``exporters.diwire-ascii``.
"""
import math

from ...errors import WireWBError
from . import common
from .common import SETUP
from .diwire_binary import DUCK_DEG, bend_steps, z_steps

NAME = "diwire-ascii"
DESCRIPTION = "ASCII DIWire firmware line commands (F, B, Z, R, H)"
EXTENSION = ".txt"
BINARY = False
COMPENSATED = True
PROTOCOL = "line"
ROLLER_MM = 25.4 * .75 * math.pi   # feedCalib (:216)

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "max_bend_deg": 120.0, "arc_segment_deg": 5.0,
    "boot_feed_mm": 10.0, "boot_timeout_s": 5.0,
    "step_s": 0.002,        # pulseWidth + pulseDelay, 1000 us each
    "z_step_s": 0.003,      # pulseWidth + 2000 us
    "byte_s": 0.1,          # one byte per pass of loop(), which waits 100 ms
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "arc_segment_deg": common.positive,
        "max_bend_deg": lambda v: None if 0 < v <= 120 else "must be above 0 and at most 120 (the firmware "
                                                             "clamps larger bends)",
        "boot_feed_mm": common.non_negative, "boot_timeout_s": common.positive,
        "step_s": common.positive, "z_step_s": common.positive, "byte_s": common.non_negative})


def feed_steps(mm):
    """Steps of a feed: floor(2000 mm / roller) + 1 (:216-220)."""
    return math.floor(2000.0 * mm / ROLLER_MM) + 1


def feed_made(mm):
    """The mm the firmware feeds for F<mm>, in its whole steps."""
    return feed_steps(mm) * ROLLER_MM / 2000.0 if mm > 0 else 0.0


def feed_seconds(mm, cfg):
    return feed_steps(mm) * cfg["step_s"] + 0.01


def boot(machine):
    """Reset, then the firmware's own boot feed ("feeding", "10.00") and its duration."""
    cfg = settings(machine)
    if not cfg["boot_feed_mm"]:
        return {"reset": True, "boot_seconds": cfg["boot_timeout_s"]}
    return {"reset": True, "boot_ack": common.echoed("feeding", "%.2f" % cfg["boot_feed_mm"]),
            "boot_seconds": feed_seconds(cfg["boot_feed_mm"], cfg) + 0.2, "boot_timeout": cfg["boot_timeout_s"]}


def _commands(ops, cfg, start_step):
    """(MachineOp or None, whole value sent) of the job: the op's own value, but the boot feed
    taken out of its first feed (or retracted, with no op)."""
    pairs = [(op, op.value) for op in ops if op.step >= start_step]
    boot_feed = int(round(cfg["boot_feed_mm"]))
    if not boot_feed:
        return pairs
    if pairs and pairs[0][0].op == "feed" and pairs[0][1] >= boot_feed:
        first = (pairs[0][0], pairs[0][1] - boot_feed)
        return ([first] if first[1] else []) + pairs[1:]
    return [(None, -boot_feed)] + pairs


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    return _lines(common.whole_unit_ops(program, machine, cfg, feed_made), cfg, start_step)


def _lines(ops, cfg, start_step):
    body, angle_sum, z_sum, ccw = [], 0, 0, False   # the firmware's state after a reset (:83, :118-121)
    for op, value in _commands(ops, cfg, start_step):
        text = ""
        if op is None:
            text = "R%d" % -value
            body.append(common.text_line(text, SETUP, common.echoed("retracting", "%.2f" % -value), False,
                                         feed_seconds(-value, cfg)))
        elif op.op == "feed":
            text = "F%d" % value
            body.append(common.text_line(text, op.step, common.echoed("feeding", "%.2f" % value), False,
                                         feed_seconds(value, cfg)))
        elif op.op == "bend":
            if abs(value) > cfg["max_bend_deg"]:
                raise WireWBError("step %d (bend): %d deg is beyond the ASCII DIWire firmware's %g deg, which "
                                  "it would clamp silently (ArduinoAscii.ino:310-313); a bend cannot be split "
                                  "(the pin returns to rest after each)" % (op.step, value, cfg["max_bend_deg"]))
            text = "B%d" % value
            seconds = 2 * bend_steps(value) * cfg["step_s"] + 0.1
            if (value < 0 and not ccw) or (value > 0 and ccw):
                seconds += 0.11 + (math.floor(6000 * DUCK_DEG / 360) + 1) * cfg["step_s"]
                ccw = not ccw
            angle_sum += value
            body.append(common.text_line(text, op.step, common.echoed("bending", "%.2f" % value,
                                                                      "Current Angle: %d" % angle_sum),
                                         True, seconds + len(text) * cfg["byte_s"]))
        elif op.op == "rotate":
            text = "Z%d" % value
            z_sum += value
            body.append(common.text_line(text, op.step, common.echoed("Z bending %.2f" % value,
                                                                      "Current Z: %d" % z_sum),
                                         True, z_steps(value) * cfg["z_step_s"] + len(text) * cfg["byte_s"]))
        else:
            body.append(common.Line("", op.step, pause=True))
    # HS zeroes the firmware's sums so its "Current" reports start at 0 (:268-273).
    return [common.text_line("HS", SETUP, seconds=3 * cfg["byte_s"])] + body


def render(program, machine, header=True, timestamp=None):
    cfg = settings(machine)
    ops = common.whole_unit_ops(program, machine, cfg, feed_made)
    head = []
    if header:
        head = common.header_lines(program, machine, NAME, ops, timestamp) + [
            "LF line ends only: the firmware also ends a line at CR and then repeats the last command",
            "the board feeds %g mm by itself at boot: the first feed here is shortened by that"
            % cfg["boot_feed_mm"]]
    return common.render_text(_lines(ops, cfg, 0), head, ";")


def parse(text, machine):
    if "\r" in text:
        raise WireWBError("the file has CR line ends: this firmware ends a line at CR too and repeats the "
                          "last command on the empty line that follows; save it with LF line ends only")
    commands = common.int_commands(text, {"f", "b", "z", "hs", "hg", "r"})
    moves = [(letter, value) for letter, value in commands if letter not in ("hs", "hg")]
    for position, (letter, value) in enumerate(moves):
        if letter == "r" and position > 0:
            raise WireWBError("a retract (R%d) in mid-wire pulls wire back, which a bend program cannot "
                              "express" % value)
    cfg = settings(machine)
    moves = [("f", -value) if letter == "r" else (letter, value) for letter, value in moves]
    ops = common.merge_runs([("feed", cfg["boot_feed_mm"])]
                            + common.feed_bend_rotate_ops(moves, cfg))   # the boot feed comes first
    return [op for op in ops if op != ("feed", 0.0)]
