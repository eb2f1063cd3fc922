"""The original DIWire serial protocol (Pensa, 2013), as its firmware runs it.

Based on the DIWire Arduino firmware and Processing sender (diwire/DIWire-Bender,
Arduino.txt and 2D-Processing.txt; line numbers below are Arduino.txt's).
9600 baud (:72); every command is a marker byte followed by one signed byte,
126 = feed (mm), 125 = bend (deg), 124 = rotate the bending head (deg); the
byte 127 ends the program.  Values are whole mm and degrees.

What the firmware does with the bytes, and the rules it imposes here:

- Storing (loop(), :198-218): each byte read is stored, then
  ``Serial.println(Serial.read())`` (:208) reads the *next* byte and prints
  it: a byte that arrives before the loop comes round is printed and lost.
  With nothing waiting it prints "-1".  The reference sender therefore waits
  100 ms before every byte (sendArd()), and so does ours (``byte_interval_s``,
  across commands too); each "-1" confirms that a byte was stored alone, any
  other number that one was lost (the sender then stops and resets the board).
- Memory: ``int values[300]`` (:69), never cleared, and ``fieldindex`` (:68)
  never reset: a second program sent without a reset is appended to the first
  and both run.  The sender resets the board through DTR and waits for it to
  boot (``boot_s``) before every program; after the end marker the firmware
  prints "END" and every stored value, then -128 (:213-216), which the sender
  matches against what it sent; on a mismatch it resets the board during the
  1 s the firmware waits before moving (:221).
- Markers: motorrun() scans every stored byte for markers (:230-246), so a
  value of 124 to 127 would be read as one: values stay within +-``max_value``
  (123).  A longer feed or rotation is split into several commands, which add
  up exactly (each is relative).
- Bends: bend() (:92-133) swings the pin out from its rest position by the
  calibrated steps plus 220 approach steps (:106, :110) and back, so a bend
  split in two does not add up: the second part starts from rest and never
  reaches the wire bent by the first.  Its calibration above 120 degrees
  (:112) is dead code (``91 <= angle <= 120`` is always true in C, :108), so
  bends are limited to 120 degrees (``BEND_LIMIT``) and never split; a bend the
  springback model makes larger is refused.
- Timing (nothing is reported when the motion ends, so completion is timed
  and never confirmed): 1 s after the echo (:221), then 100 ms for every stored
  index and one more (:230-231), steps of ``step_s`` (20 + 700 us and two
  pin writes, :59-60) for feeds (floor(2000 mm / 25.4 pi) + 1 steps, :177-181),
  bends (out and back plus 100 ms, :119-132) and ducks (100 ms, 751 steps,
  100 ms: :190-194, :239, whenever the bend side changes), ``z_step_s``
  (20 + 2000 us) for rotations (:159-168), and the 50 mm eject (:223).
- The firmware cannot pause in the middle: a cut can only come last.  The
  reference sender negates its screen-space angles; set ``bend_sign`` to -1 if
  a machine bends the wrong way.

Profile block ``exporters.diwire-binary``.
"""
import math

from ...errors import WireWBError
from . import common
from .common import SETUP, Line

NAME = "diwire-binary"
DESCRIPTION = "original DIWire binary protocol (marker byte + signed byte, 127 ends)"
EXTENSION = ".bin"
BINARY = True
COMPENSATED = True
PROTOCOL = "timed"
MARKERS = {"feed": 126, "bend": 125, "rotate": 124}
END = 127
BEND_LIMIT = 120        # the last calibrated range of bend() (Arduino.txt:108)
DUCK_DEG = 45           # rotatePin(curDir, 45) in duck() (:193)
LOST_BYTE = r"^(?!-1$)-?\d+$"   # any number but -1 after a byte: the next byte was read and dropped

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "max_value": 123, "memory_bytes": 300,
    "arc_segment_deg": 5.0, "byte_interval_s": 0.1, "boot_s": 2.0,
    "step_s": 0.000728,       # pulseWidth 20 us + pulseDelay 700 us + two digitalWrite
    "z_step_s": 0.002028,     # 20 us + 2000 us + two digitalWrite
    "eject_mm": 50.0,
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "arc_segment_deg": common.positive,
        "byte_interval_s": common.non_negative, "boot_s": common.non_negative,
        "step_s": common.positive, "z_step_s": common.positive, "eject_mm": common.non_negative,
        "max_value": lambda v: None if v == int(v) and 1 <= v <= 123 else "must be a whole number 1 to 123",
        "memory_bytes": lambda v: None if v == int(v) and v >= 3 else "must be a whole number of at least 3",
    })


def boot(machine):
    """The sender's start: reset through DTR, then the bootloader's time (the firmware prints nothing)."""
    return {"reset": True, "boot_seconds": settings(machine)["boot_s"]}


def feed_steps(mm):
    """Steps of feed(): 2000 per turn of a 1 in roller, loop ``i <= rotations`` (:177-181)."""
    return math.floor(2000.0 * mm / (25.4 * math.pi)) + 1 if mm > 0 else 0


def bend_steps(degrees):
    """Steps of bend() each way, its calibration included (:104-115)."""
    angle = abs(degrees)
    if angle == 0:
        return 0
    if angle <= 90:
        steps = 6000 * (-.0012 * angle * angle + .5959 * angle + .2452) / 360 + 220
    else:            # the 91-120 branch, taken for every angle above 90
        steps = 5960 * (.0044 * angle * angle - .5481 * angle + 57.981) / 360 + 220
    return math.floor(steps) + 1


def feed_made(mm):
    """The mm feed() makes for a command: whole steps, one more than 2000 mm / (25.4 pi) (:177-181)."""
    return feed_steps(mm) * 25.4 * math.pi / 2000.0


def z_steps(degrees):
    return math.floor(2000.0 * abs(degrees) / 360) + 1 if degrees != 0 else 0


def run_seconds(commands, cfg):
    """How long the firmware takes from its echo to the end of the eject, for (op, value) commands."""
    seconds = 1.0 + 0.1 * (2 * len(commands) + 1)   # delay(1000), then delay(100) per stored index
    ccw = False                                      # curDir after a reset: cw
    for op, value in commands:
        if op == "feed":
            seconds += feed_steps(value) * cfg["step_s"]
        elif op == "bend":
            if (value < 0 and not ccw) or (value > 0 and ccw):
                seconds += 0.2 + (math.floor(6000 * DUCK_DEG / 360) + 1) * cfg["step_s"]
                ccw = not ccw
            seconds += 2 * bend_steps(value) * cfg["step_s"] + 0.1
        else:
            seconds += z_steps(value) * cfg["z_step_s"]
    return seconds + feed_steps(cfg["eject_mm"]) * cfg["step_s"]


def _signed(byte):
    return byte - 256 if byte > 127 else byte


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    limit = int(cfg["max_value"])
    pieces, ops = [], common.whole_unit_ops(program, machine, cfg, feed_made)   # pieces: (kind, value, step) stored
    for position, op in enumerate(ops):
        value = op.value
        if op.op == "cut":
            if position + 1 < len(ops):
                raise WireWBError("step %d (cut): the original DIWire firmware runs a whole program after its "
                                  "end marker and cannot stop to cut; export each wire separately" % op.step)
            continue
        if op.op == "bend" and abs(value) > BEND_LIMIT:
            raise WireWBError("step %d (bend): %d deg (springback included) is beyond the %d deg the original "
                              "DIWire firmware can bend: its calibration above 120 deg is dead code "
                              "(Arduino.txt:108-114), and a split bend does not add up (each bend swings the "
                              "pin out from rest and back, :119-132, so a second part never reaches the wire)"
                              % (op.step, value, BEND_LIMIT))
        pieces += [(op.op, piece, op.step) for piece in common.split_whole(value, limit)]
    pieces = [piece for piece in pieces if piece[2] >= start_step]
    job = [Line("%s %d" % (kind, value), step, bytes([MARKERS[kind], value & 0xFF]),
                ack=common.echoed("-1", "-1"), refute=LOST_BYTE) for kind, value, step in pieces]
    stored = b"".join(line.data for line in job)
    if len(stored) + 1 > cfg["memory_bytes"]:
        raise WireWBError("the program needs %d bytes; the original DIWire firmware stores at most %d "
                          "(fewer arc pieces: raise arc_segment_deg, or split the wire)"
                          % (len(stored) + 1, cfg["memory_bytes"]))
    echo = ["END"] + [str(_signed(byte)) for byte in stored] + ["-128"]
    job.append(Line("end", SETUP, bytes([END]), ack=common.echoed(*echo), refute=r"^-128$",
                    seconds=run_seconds([(kind, value) for kind, value, _ in pieces], cfg)))
    last = program.steps[-1]
    if last.op == "cut" and len(program.steps) - 1 >= start_step:
        job.append(Line("", len(program.steps) - 1, pause=True))
    return job


def render(program, machine, header=True, timestamp=None):
    """The bytes to send; a binary stream has no room for a header."""
    return b"".join(line.data for line in lines(program, machine))


def parse(data, machine):
    cfg = settings(machine)
    names = {marker: name for name, marker in MARKERS.items()}
    sense = {"feed": 1, "bend": cfg["bend_sign"], "rotate": cfg["rotate_sign"]}
    ops, index = [], 0
    data = bytes(data)
    while index < len(data):
        marker = data[index]
        if marker == END:
            if index + 1 != len(data):
                raise WireWBError("byte %d: data after the end marker 127" % index)
            return common.merge_runs(ops)  # undo the splitting of long values
        if marker not in names or index + 1 >= len(data):
            raise WireWBError("byte %d: %d is not a DIWire command marker (124, 125, 126)" % (index, marker))
        ops.append((names[marker], float(_signed(data[index + 1])) * sense[names[marker]]))
        index += 2
    raise WireWBError("the stream has no end marker 127")
