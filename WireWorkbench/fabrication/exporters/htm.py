"""Manual mode of the How To Mechatronics Arduino 3D wire bender, as the sketch runs it.

Based on the sketch published with "Arduino 3D Wire Bending Machine"
(howtomechatronics.com, projects/arduino-3d-wire-bending-machine; line
numbers below are those of the copy in ArduinoMinas/3DWireBendingMachine,
src/3dwirebendingmachine.ino).  9600 baud (:21); the line ``manual`` enters
manual mode (:44-47; it prints "// MANUAL MODE //", :429), then ``f<mm>``
feeds, ``b<deg>`` bends and returns the pin, ``z<deg>`` / ``z-<deg>`` rotates
the bending head, and ``end`` leaves (:430).  Values go through
String.toInt(): whole mm and degrees.  Each command is read with
Serial.readString() (:433), which returns only after 1 s without input; the
sketch prints "Feed Nmm wire.", "Bend N degrees." or "Move Z-Axis N degrees."
*before* it moves and nothing after, so the sender matches that echo (the
value included) as receipt and times the motion from the sketch's rates:
48 steps/mm at 1200 steps/s and 100 ms (:440-446), 16 steps/deg out at 700
and back at 1200 steps/s with 600 ms of servo and delays, 500 steps/s for z.

What the sketch does wrong, and what this exporter does about it:

- Feeds: ``dist = dist * 48`` is a 16-bit ``int`` (:19, :440): above 682 mm it
  overflows, the target becomes negative and the feeder never stops (:441).
  Feeds are split into commands of at most ``MAX_FEED_MM``; feeds add up
  exactly (each starts from position 0, :444).
- Bends: after either bend branch the code goes on to move the pin to
  ``sign * angle * 16`` and back, with ``int sign`` never initialised (:425,
  :510-524) and ``angle`` read from the text after the command's *second*
  character: undefined behaviour that can leave the pin running, for every
  negative bend ("b-30" reads 30 there) and every positive one whose digits
  after the first are not all 0 ("b45" reads 5).  So, unless the profile says
  the sketch was fixed (``sign_initialised``: ``int sign = 0;``), negative
  bends are made as positive ones with the bending head turned 180 degrees
  (``z180`` before, ``z-180`` when the side changes back: exact, as the bend
  plane turns with the head), which a 2D machine cannot do (refused), and a
  bend the sketch would read a non-zero value from is refused with the
  reason: it makes 1 to 9 degrees and whole tens safely.
- A bend cannot be split: the pin returns to its start after each bend.
- ``manual`` twice: ``dataIn`` keeps "end" after manual mode ends (:16,
  :430), so a second ``manual`` on the same connection prints its banner and
  returns at once, and every command after it is ignored.  A job sends
  ``manual`` once; the sender resets the board through DTR (which reruns
  setup() and its homing, :20-42) before every job, waiting ``boot_s`` for
  the bootloader and ``homing_s`` for the "MANUAL MODE" banner.

Profile block ``exporters.htm``.
"""
from ...errors import WireWBError
from . import common
from .common import SETUP

NAME = "htm"
DESCRIPTION = "How To Mechatronics 3D bender manual mode (f, b, z, end)"
EXTENSION = ".txt"
BINARY = False
COMPENSATED = True
PROTOCOL = "line"
STEPS_PER_MM, STEPS_PER_DEG = 48, 16
MAX_FEED_MM = 32767 // STEPS_PER_MM     # 682: dist * 48 still fits a 16-bit int
MAX_TURN_DEG = 32767 // STEPS_PER_DEG   # angle * 16 likewise
FLIP = 180

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "arc_segment_deg": 5.0,
    "read_timeout_s": 1.0,       # Serial.readString's default timeout
    "boot_s": 2.0,               # the bootloader, after the DTR reset
    "homing_s": 8.0,             # setup()'s homing: up to a turn of the bender, then 1400 steps
    "sign_initialised": False,   # the sketch was fixed with int sign = 0
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "arc_segment_deg": common.positive,
        "read_timeout_s": common.non_negative, "boot_s": common.non_negative, "homing_s": common.non_negative})


def boot(machine):
    """Reset through DTR and wait for the bootloader; the sketch prints nothing at boot."""
    return {"reset": True, "boot_seconds": settings(machine)["boot_s"]}


def feed_seconds(mm):
    return mm * STEPS_PER_MM / 1200.0 + 0.1


def bend_seconds(degrees):
    """Out at 700 and back at 1200 steps/s; servo and delays 0.6 s; a negative bend first swings
    43 deg to the other side and back with the servo (1.55 s more)."""
    seconds = abs(degrees) * STEPS_PER_DEG * (1 / 700.0 + 1 / 1200.0) + 0.6
    return seconds + (2 * 43 * STEPS_PER_DEG / 1200.0 + 0.4 if degrees < 0 else 0.0)


def rotate_seconds(degrees):
    return abs(degrees) * STEPS_PER_DEG / 500.0 + 0.1


def _rotate_line(value, step):
    text = "z%d" % value
    return common.text_line(text, step, common.echoed("Move Z-Axis %d degrees." % value), False,
                            rotate_seconds(value))


def _bend_line(value, step, cfg):
    text = "b%d" % value
    if not cfg["sign_initialised"] and int(text[2:] or 0):
        raise WireWBError("step %d (bend): '%s' would make the sketch go on to a second pin move toward "
                          "sign*%s*16 steps with 'int sign' never set (3dwirebendingmachine.ino, manual(), "
                          ":425 and :510-524): undefined behaviour that can leave the pin running; the sketch "
                          "bends safely only 1 to 9 deg and whole tens up to 100; initialise it ('int sign = 0;') and "
                          "set exporters.htm.sign_initialised to true" % (step, text, text[2:]))
    return common.text_line(text, step, common.echoed("Bend %d degrees." % value), False, bend_seconds(value))


def _body(ops, machine, cfg):
    """The job's lines, whether the head ends turned, and how often it was turned for a bend."""
    body, flipped, flips = [], False, 0
    for op in ops:
        value = op.value
        if op.op == "feed":
            body += [common.text_line("f%d" % piece, op.step, common.echoed("Feed %dmm wire." % piece), False,
                                      feed_seconds(piece)) for piece in common.split_whole(value, MAX_FEED_MM)]
        elif op.op == "bend":
            if not cfg["sign_initialised"]:
                if value < 0 and machine.dimensions < 3:
                    raise WireWBError("step %d (bend): a negative bend runs the sketch's uninitialised 'int "
                                      "sign' path (3dwirebendingmachine.ino :425, :510-524), and machine '%s' "
                                      "has no head rotation to make it as a positive one"
                                      % (op.step, machine.name))
                if (value < 0) != flipped:
                    flipped, flips = not flipped, flips + 1
                    body.append(_rotate_line(FLIP if flipped else -FLIP, op.step))
                value = abs(value)
            body.append(_bend_line(value, op.step, cfg))
        elif op.op == "rotate":
            body += [_rotate_line(piece, op.step) for piece in common.split_whole(value, MAX_TURN_DEG)]
        else:
            body.append(common.Line("", op.step, pause=True))
    return body, flipped, flips


def _job(ops, machine, cfg, start_step):
    """The job's lines from ``start_step`` on, and how often the head was turned for a bend."""
    body, flipped, flips = _body(ops, machine, cfg)
    enter = common.text_line("manual", SETUP, common.echoed("// MANUAL MODE //"), True,
                             cfg["homing_s"] + cfg["read_timeout_s"])
    job = [enter] + [line for line in body if line.step >= start_step]
    if flipped:   # leave the head as it was found
        job.insert(len(job) - (1 if not job[-1].data else 0), _rotate_line(-FLIP, SETUP))
    return job + [common.text_line("end", SETUP, seconds=cfg["read_timeout_s"])], flips


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    return _job(common.whole_unit_ops(program, machine, cfg), machine, cfg, start_step)[0]


def render(program, machine, header=True, timestamp=None):
    cfg = settings(machine)
    ops = common.whole_unit_ops(program, machine, cfg)
    job, flips = _job(ops, machine, cfg, 0)
    head = common.header_lines(program, machine, NAME, ops, timestamp) if header else []
    if head and flips:
        head.append("negative bends are made as positive ones with the head turned 180 deg (z180 / z-180): "
                    "the sketch's own negative bend runs its uninitialised sign")
    return common.render_text(job, head, ";")


def parse(text, machine):
    commands = common.int_commands(text, {"manual", "f", "b", "z", "end"})
    return common.feed_bend_rotate_ops(commands, settings(machine))
