"""The original DIWire serial protocol (Pensa, 2013).

Based on the DIWire Processing sender and Arduino firmware (diwire/DIWire-Bender,
2D-Processing.txt and Arduino.txt): 9600 baud; every command is a marker byte
followed by one signed byte, 126 = feed (mm), 125 = bend (deg), 124 = rotate
the bending head (deg); the byte 127 ends the program.  The firmware stores
the bytes (at most 300) and runs them only after the end marker, then feeds
50 mm to eject the part.  It scans every stored byte for markers, so a value
of 124 to 127 would be read as a marker: values are kept within
+-``max_value`` (123) and a longer feed or larger bend is split into several
commands of the same kind, which the firmware makes one after the other.
Values are whole mm and degrees.  The firmware confirms no single command, so
the sender paces the bytes as the reference sender does (100 ms apart); it
prints "END" when it has the whole program, which confirms receipt, but nothing
when it is done, so completion is timed and cannot be confirmed.  A program can only be cut at its end:
the firmware cannot pause in the middle.  The reference sender negates its
screen-space angles; set ``bend_sign`` to -1 if a machine bends the wrong way.
Profile block ``exporters.diwire-binary``.
"""
from dataclasses import replace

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

DEFAULTS = {
    "bend_sign": 1, "rotate_sign": 1, "max_value": 123, "memory_bytes": 300,
    "arc_segment_deg": 5.0, "byte_interval_s": 0.1,
    "feed_seconds_per_mm": 0.018,      # 25.1 steps/mm at 0.72 ms a step
    "bend_seconds_per_deg": 0.024,     # 16.7 steps/deg out and back at 0.72 ms
    "rotate_seconds_per_deg": 0.0112,  # 5.56 steps/deg at 2.02 ms
    "eject_mm": 50.0,
}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "bend_sign": common.sign, "rotate_sign": common.sign, "arc_segment_deg": common.positive,
        "byte_interval_s": common.non_negative,
        "max_value": lambda v: None if v == int(v) and 1 <= v <= 123 else "must be a whole number 1 to 123",
        "memory_bytes": lambda v: None if v == int(v) and v >= 3 else "must be a whole number of at least 3",
    })


def _chunks(value, limit):
    """Split a whole value into pieces of at most ``limit`` with the same sign."""
    pieces, rest = [], abs(value)
    while rest > 0:
        pieces.append(min(rest, limit))
        rest -= pieces[-1]
    return [piece if value > 0 else -piece for piece in pieces]


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    limit = int(cfg["max_value"])
    per_unit = {"feed": cfg["feed_seconds_per_mm"], "bend": cfg["bend_seconds_per_deg"],
                "rotate": cfg["rotate_seconds_per_deg"]}
    sense = {"feed": 1, "bend": cfg["bend_sign"], "rotate": cfg["rotate_sign"]}
    ops = common.machine_ops(program, machine, cfg["arc_segment_deg"])
    body, units = [], common.WholeUnits()
    for position, op in enumerate(ops):
        if op.op == "cut":
            if position + 1 < len(ops):
                raise WireWBError("step %d (cut): the original DIWire firmware runs a whole program after its "
                                  "end marker and cannot stop to cut; export each wire separately" % op.step)
            continue
        value = units.take(op.op, op.value * sense[op.op])
        for piece in _chunks(value, limit):
            body.append(Line("%s %d" % (op.op, piece), op.step, bytes([MARKERS[op.op], piece & 0xFF]),
                             seconds=abs(piece) * per_unit[op.op] + 0.1))
    job = [line for line in body if line.step >= start_step]
    # Nothing moves until the end marker, which the firmware answers with "END"; then it
    # waits 1 s, makes the whole program and feeds the eject length.
    run = 1.0 + sum(line.seconds for line in job) + cfg["eject_mm"] * cfg["feed_seconds_per_mm"]
    job = [replace(line, seconds=0.0) for line in job]
    job.append(Line("end", SETUP, bytes([END]), ack=r"^END", seconds=run))
    size = sum(len(line.data) for line in job)
    if size > cfg["memory_bytes"]:
        raise WireWBError("the program needs %d bytes; the original DIWire firmware stores at most %d "
                          "(fewer arc pieces: raise arc_segment_deg, or split the wire)"
                          % (size, cfg["memory_bytes"]))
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
        value = data[index + 1] - 256 if data[index + 1] > 127 else data[index + 1]
        ops.append((names[marker], float(value) * sense[names[marker]]))
        index += 2
    raise WireWBError("the stream has no end marker 127")
