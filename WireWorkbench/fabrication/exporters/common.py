"""What every exporter shares: the job line, machine-level operations, limits, settings.

A bend program (DESIGN.md) says what the wire must end up as.  An exporter
turns it, for one machine profile, into the commands of one firmware.  The
steps in between are the same for every format and live here:

- ``machine_ops`` checks the program against the machine's limits (a feed
  shorter than ``min_feed_mm``, a bend beyond ``max_bend_deg``, an arc tighter
  than ``min_radius_mm``, a rotation on a 2D machine) and raises a WireWBError
  naming the step; nothing is ever clamped.  It expands arcs into the feed and
  bend pieces a rotary bender makes (Tune-It 3.1: strike bending in steps of
  ``strike_increment_mm``, interpolated arcs held at one pin angle where the
  format can, else in strikes of ``arc_segment_deg``) and gives every bend the
  springback compensation of its own model: a single bend the profile's line,
  a strike and a held arc theirs (arc_springback).  The single bend's line is
  single_bend's: the fitter and the tuner use it too.
- ``Line`` is one command on the wire, tagged with the program step it makes,
  so the serial sender can report and resume by step.
- ``format_settings`` reads and validates a format's block of the profile,
  ``"exporters": {"<format>": {...}}``, against the format's defaults.
"""
import math
import re
from dataclasses import dataclass, replace

from ...errors import WireWBError
from .. import arc_springback
from ..bend_program import BendProgram, Step, strike_count
from ..fabricable import largest_kept_bend
from ..single_bend import compensate, uncompensate

SETUP = -1   # step index of lines that prepare the machine rather than make a step


@dataclass(frozen=True)
class Line:
    """One command for the controller.

    ``data`` is what goes on the wire (bytes); ``text`` is its readable form.
    ``step`` is the index of the bend-program step the line helps make
    (SETUP for preamble and postamble).  ``pause`` marks an operator action
    (cut the wire and reload): GRBL and FabMo get an M0 there, firmwares
    without a pause command get nothing and the sender waits for the operator.
    ``ack`` is the regular expression of the reply that acknowledges the line,
    ``ack_done`` whether that reply means the motion finished (otherwise it only
    confirms receipt), ``seconds`` the expected duration of the motion.
    ``refute`` is the regular expression of a reply that proves the firmware
    took something other than what was sent (the sender then resets the board).
    """
    text: str
    step: int
    data: bytes = b""
    pause: bool = False
    ack: str = ""
    ack_done: bool = False
    seconds: float = 0.0
    refute: str = ""


@dataclass(frozen=True)
class MachineOp:
    """A feed, bend, rotate, hold or cut as the machine makes it (springback applied).

    "hold" is an interpolated arc: the pin held at ``value`` degrees while ``length`` mm of
    wire is fed past it (Tune-It 3.1), for formats that can hold the pin."""
    op: str
    value: float     # mm for feed; commanded degrees for bend, rotate and hold; 0 for cut
    step: int        # index of the bend-program step it belongs to
    length: float = 0.0   # mm fed past the held pin (hold only)


def format_settings(machine, format_name, defaults, validators=None):
    """The profile's block for one format merged over ``defaults``, type-checked.

    Unknown keys are refused so that a misspelt key does not silently fall back
    to a default.  ``validators`` maps a key to a function(value) -> message or None.
    """
    block = machine.extra.get("exporters", {})
    if not isinstance(block, dict):
        raise WireWBError("machine profile '%s': 'exporters' must be an object" % machine.name)
    own = block.get(format_name, {})
    if not isinstance(own, dict):
        raise WireWBError("machine profile '%s': exporters.%s must be an object"
                          % (machine.name, format_name))
    unknown = sorted(set(own) - set(defaults))
    if unknown:
        raise WireWBError("machine profile '%s': unknown key(s) %s in exporters.%s; known: %s"
                          % (machine.name, ", ".join(unknown), format_name, ", ".join(sorted(defaults))))
    settings = dict(defaults)
    for key, value in own.items():
        expected = defaults[key]
        if isinstance(expected, bool) or isinstance(expected, (str, list)):
            ok = type(value) is type(expected)
        else:  # numbers: int or float, never bool
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok:
            raise WireWBError("machine profile '%s': exporters.%s.%s must be %s, got %r"
                              % (machine.name, format_name, key, type(expected).__name__, value))
        if type(expected) is int and value == int(value):
            value = int(value)            # JSON writers may spell a count 3.0
        settings[key] = value
    for key, check in (validators or {}).items():
        message = check(settings[key])
        if message:
            raise WireWBError("machine profile '%s': exporters.%s.%s %s"
                              % (machine.name, format_name, key, message))
    return settings


def positive(value):
    return None if value > 0 else "must be positive"


def sign(value):
    return None if value in (1, -1) else "must be 1 or -1"


def non_negative(value):
    return None if value >= 0 else "must not be negative"


def decimal_places(value):
    return None if value in range(7) else "must be a whole number from 0 to 6"


def encode(text):
    """A command line as the bytes a firmware reads."""
    return (text + "\n").encode("ascii")


def axis_letter(value):
    return None if value in ("", "A", "B", "C", "X", "Y", "Z") else "must be one of X Y Z A B C"


def arc_pieces(length, angle, pieces):
    """Feeds and bends whose polyline starts and ends on the arc, tangent to it.

    ``pieces`` equal bends of angle/pieces, with straight feeds of
    2 R tan(theta/2) between them and half of that at both ends: the end point
    and end heading equal the arc's exactly (the polygon circumscribes it).
    """
    if angle == 0:
        return [("feed", length)]
    theta = angle / pieces
    radius = length / abs(math.radians(angle))
    chord = 2.0 * radius * math.tan(abs(math.radians(theta)) / 2.0)
    ops = [("feed", chord / 2.0)]
    for index in range(pieces):
        ops.append(("bend", theta))
        ops.append(("feed", chord if index < pieces - 1 else chord / 2.0))
    return ops


def arc_piece_count(step, machine, arc_segment_deg):
    if step.method == "strike":
        return max(1, strike_count(step.length, machine.strike_increment_mm))
    return max(1, int(math.ceil(abs(step.angle) / arc_segment_deg - 1e-9)))


def machine_ops(program, machine, arc_segment_deg=5.0, rotation=True, holds_pin=False, whole_feeds=False,
                feed_made=None):
    """Validate the program against the machine and expand it into MachineOps.

    With ``holds_pin`` (the format can feed with the pin out) interpolated arcs are
    made as Tune-It 3.1 makes them, one "hold"; otherwise, and for strike arcs, as
    pieces (arc_pieces).  Then every bend and hold gets its own model's pin angle
    (``commanded_values``), from the feeds the machine makes: with ``whole_feeds``
    (firmwares that take whole mm) the feeds rounded first, their error carried, and
    ``feed_made`` (a function) gives what the firmware feeds for a commanded feed."""
    wire = []    # (op, value in wire terms, step index, length)
    for index, step in enumerate(program.steps):
        where = "step %d (%s)" % (index, step.op)
        if step.op == "feed":
            if step.length < machine.min_feed_mm - 1e-9:
                raise WireWBError("%s: feed %g mm is shorter than the minimum feed %g mm of machine "
                                  "'%s'; lengthen the segment or merge the bends around it"
                                  % (where, step.length, machine.min_feed_mm, machine.name))
            wire.append(("feed", step.length, index, 0.0))
        elif step.op in ("bend", "rotate"):
            if step.op == "rotate" and (machine.dimensions < 3 or not rotation):
                raise WireWBError("%s: machine '%s' cannot rotate the wire (2D bender or no rotation "
                                  "axis in this format); use a 3D machine profile"
                                  % (where, machine.name))
            if step.angle != 0:
                wire.append((step.op, step.angle, index, 0.0))
        elif step.op == "arc":
            if step.method == "interpolated" and step.radius < machine.min_radius_mm - 1e-9:
                raise WireWBError("%s: arc radius %.3g mm is tighter than the minimum interpolated "
                                  "radius %g mm of machine '%s'; use method \"strike\""
                                  % (where, step.radius, machine.min_radius_mm, machine.name))
            if holds_pin and step.method == "interpolated" and step.angle != 0:
                wire.append(("hold", step.angle, index, step.length))
                continue
            pieces = arc_piece_count(step, machine, arc_segment_deg)
            wire += [(op, value, index, 0.0) for op, value in arc_pieces(step.length, step.angle, pieces)]
        else:
            wire.append(("cut", 0.0, index, 0.0))
    if whole_feeds:
        units = WholeUnits()
        wire = [(op, units.take(op, value) if op == "feed" else value, index, length)
                for op, value, index, length in wire]
    commanded = commanded_values([(op, value, length) for op, value, _, length in wire], machine, feed_made)
    ops = []
    for (op, value, index, length), command in zip(wire, commanded):
        if op in ("bend", "hold"):
            _check_pin(op, value, length, command, machine, "step %d (%s)" % (index, program.steps[index].op))
        ops.append(MachineOp(op, command, index, length))
    return ops


def commanded_values(ops, machine, feed_made=None):
    """The commanded value of each (op, wire value, length): a bend's pin angle is its contact
    angle with the wire made so far plus the stroke of its model (a strike's, or the single
    bend's line), a hold's the interpolated calibration's pin angle for its radius."""
    models, wire = arc_springback.ArcModels(machine), arc_springback.OutletWire(arc_springback.pin_distance(machine))
    values = []
    for (op, value, length), is_strike in zip(ops, arc_springback.strike_flags(ops, machine.min_feed_mm)):
        if op == "bend":
            stroke = models.strike.stroke(abs(value)) if is_strike else abs(compensate(value, machine))
            values.append(wire.contact() + math.copysign(stroke, value))
            wire.bend(value)
        elif op == "hold":
            radius = length / abs(math.radians(value))
            values.append(math.copysign(models.interpolated.pin_angle(radius), value))
            wire.hold(radius, length, math.copysign(1.0, value))
        else:
            wire.follow(op, feed_made(value) if feed_made and op == "feed" else value)
            values.append(value)
    return values


def wire_values(ops, machine):
    """Inverse of ``commanded_values`` for parsed (op, value) pairs (a hold's value is
    (length, pin)): bends as the turns the wire keeps, holds as ("arc", (length, angle))."""
    models, wire = arc_springback.ArcModels(machine), arc_springback.OutletWire(arc_springback.pin_distance(machine))
    triples = [(op, value[1], value[0]) if op == "hold" else (op, value, 0.0) for op, value in ops]
    out = []
    for (op, value, length), is_strike in zip(triples, arc_springback.strike_flags(triples, machine.min_feed_mm)):
        if op == "bend":
            stroke = value - wire.contact()
            turn = math.copysign(models.strike.turn(abs(stroke)), stroke) if is_strike else uncompensate(stroke, machine)
            out.append(("bend", turn))
            wire.bend(turn)
        elif op == "hold":
            radius = models.interpolated.radius(value)
            angle = math.copysign(math.degrees(length / radius), value)
            out.append(("arc", (length, angle)))
            wire.hold(radius, length, math.copysign(1.0, value))
        else:
            wire.follow(op, value)
            out.append((op, value))
    return out


def _strikes(ops, machine):
    triples = [(op.op, op.value, op.length) for op in ops]
    return any(arc_springback.strike_flags(triples, machine.min_feed_mm))


def _check_pin(op, angle, length, commanded, machine, where):
    if op == "bend" and commanded * angle <= 0:
        raise WireWBError("%s: the wire the pin meets is still curved, by a bend or arc less than the pin's "
                          "%g mm from the outlet, across the pin's rest on the side it pushes from, so a %g deg "
                          "bend would need the pin at %.3g deg, on the other side of the wire: feed at least "
                          "%g mm between them" % (where, arc_springback.pin_distance(machine), angle, commanded,
                                                   arc_springback.pin_distance(machine)))
    if abs(commanded) <= machine.max_bend_deg + 1e-9:
        return
    if op == "hold":
        raise WireWBError("%s: an arc of radius %.4g mm needs the pin held at %.4g deg on machine '%s' "
                          "(interpolated calibration), beyond its largest bend %g deg: use a larger radius"
                          % (where, length / abs(math.radians(angle)), commanded, machine.name,
                             machine.max_bend_deg))
    raise WireWBError("%s: bend %g deg needs %g deg on machine '%s' (springback included), beyond "
                      "its largest bend %g deg; a bend cannot be split in place (the pin swings out from rest "
                      "and back, so a second swing only retraces the first): use another machine (this one "
                      "leaves at most %.4g deg in the wire, less right after an arc)"
                      % (where, angle, commanded, machine.name, machine.max_bend_deg, largest_kept_bend(machine)))


def header_lines(program, machine, format_name, ops, timestamp=None):
    """Plain text lines describing the file; a timestamp only when asked (reproducible output).

    ``ops`` are the MachineOps the file commands (None for a format that writes the program's
    own steps): the header gives the length they feed, which for arcs made as feed and bend
    pieces is more than the arc's length (the pieces circumscribe it; a held pin feeds the
    arc's own length), and names the springback model their arcs were made with."""
    lines = ["WireWorkbench %s program" % format_name]
    if program.name:
        lines.append("wire: %s" % program.name)
    lines.append("machine: %s, material: %s, diameter %g mm"
                 % (machine.name, program.material or "unspecified", program.diameter))
    designed = program.total_length()
    fed = designed if ops is None else sum(op.value if op.op == "feed" else op.length for op in ops)
    lines.append("%d steps, %.1f mm of wire designed, %.1f mm fed" % (len(program.steps), designed, fed))
    if ops is not None:
        models = arc_springback.ArcModels(machine)
        if any(op.op == "hold" for op in ops):
            lines.append(models.interpolated.describe())
        if _strikes(ops, machine):
            lines.append(models.strike.describe())
    for tuned in program.tuned:
        lines.append("step %d: machine bends %g deg, then bend by hand to %g deg"
                     % (tuned.step, tuned.machine_angle, tuned.target_angle))
    if timestamp:
        lines.append("generated %s" % timestamp)
    return [_printable(line) for line in lines]


def _printable(text):
    """Keep header text free of characters that end or nest comments."""
    return re.sub(r"[()\r\n;]", " ", text)


def number(value, decimals):
    """Fixed decimals without a negative zero, so golden files do not flicker."""
    text = "%.*f" % (decimals, value)
    return text[1:] if re.fullmatch(r"-0\.?0*", text) else text


class WholeUnits:
    """Rounding to the whole mm and degrees of integer firmwares, error carried forward.

    Each value is rounded so that the running total of its kind stays within
    half a unit of the exact total: 36 arc pieces of 1.746 mm feed 62.8 mm in
    all, not 36 x 2 mm.  A piece can round to 0; the caller then sends nothing.
    """

    def __init__(self):
        self.exact, self.sent = {}, {}

    def take(self, kind, value):
        self.exact[kind] = self.exact.get(kind, 0.0) + value
        target = math.floor(self.exact[kind] + 0.5)
        whole = target - self.sent.get(kind, 0)
        self.sent[kind] = target
        return whole


def program_from_ops(ops, machine, template=None, compensated=True, feed_made=None):
    """A BendProgram from parsed (op, value) pairs; springback taken back out if ``compensated``
    (``wire_values``: each bend and held arc by its own model); feeds as ``feed_made`` makes them.

    An "arc" op carries (length, angle), a "hold" (length, pin angle).
    """
    steps = []
    if feed_made:
        ops = [(op, math.copysign(feed_made(abs(value)), value) if op == "feed" else value) for op, value in ops]
    for op, value in wire_values(ops, machine) if compensated else ops:
        if op == "feed":
            steps.append(Step("feed", length=value))
        elif op == "bend":
            steps.append(Step("bend", angle=value))
        elif op == "rotate":
            steps.append(Step("rotate", angle=value))
        elif op == "arc":
            steps.append(Step("arc", length=value[0], angle=value[1]))
        else:
            steps.append(Step("cut"))
    if not steps:
        raise WireWBError("the file holds no feed, bend or rotation")
    program = BendProgram(steps=steps, machine=machine.name)
    if template is not None:
        program.material, program.diameter, program.name = template.material, template.diameter, template.name
    return program


def render_text(job, header, comment_prefix):
    """A line-command file: header as comments the firmware ignores, then the commands."""
    text = ["%s %s" % (comment_prefix, line) for line in header]
    text += [line.text for line in job if line.data]
    return "\n".join(text) + "\n"


def text_line(text, step, ack="", ack_done=False, seconds=0.0):
    return Line(text, step, encode(text), ack=ack, ack_done=ack_done, seconds=seconds)


def echoed(*lines):
    """A regular expression matching exactly these consecutive reply lines."""
    return "^" + "\\n".join(re.escape(line) for line in lines) + "$"


def int_commands(text, letters):
    """(letter, int) pairs of a line-command file such as 'F25', 'b-30'; comments skipped."""
    commands = []
    for number_, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        match = re.fullmatch(r"([A-Za-z]+)(-?\d+)?", line)
        if not match or match.group(1).lower() not in letters:
            raise WireWBError("line %d: %r is not one of the commands %s"
                              % (number_, line, ", ".join(sorted(letters))))
        value = match.group(2)
        commands.append((match.group(1).lower(), int(value) if value is not None else None))
    return commands


def split_whole(value, limit):
    """A whole value as pieces of at most ``limit``, all of its sign (for moves that add up)."""
    pieces, rest = [], abs(value)
    while rest > 0:
        pieces.append(min(rest, limit))
        rest -= pieces[-1]
    return [piece if value > 0 else -piece for piece in pieces]


def whole_unit_ops(program, machine, cfg, feed_made=None):
    """The MachineOps of a firmware that takes integers: values whole, the machine's senses applied.

    Rounding is carried forward (WholeUnits) and moves that round to nothing
    are left out.  Bends left with no feed between them are joined into one:
    every bending firmware here swings its pin out from rest and back, so a
    second bend at the same place would only retrace the first, not add to it.
    ``feed_made``: the mm the firmware feeds for a whole-mm command, where its steps differ.
    """
    units, pairs = WholeUnits(), []
    for op in machine_ops(program, machine, cfg["arc_segment_deg"], whole_feeds=True, feed_made=feed_made):
        sense = {"feed": 1, "bend": cfg["bend_sign"], "rotate": cfg["rotate_sign"]}.get(op.op, 0)
        value = units.take(op.op, op.value * sense)
        if op.op == "bend" and pairs and pairs[-1][0].op == "bend":
            pairs[-1] = (pairs[-1][0], pairs[-1][1] + value)
        elif op.op == "cut" or value != 0:
            pairs.append((op, value))
    return [replace(op, value=value) for op, value in pairs if op.op == "cut" or value != 0]


def feed_bend_rotate_ops(commands, cfg):
    """Operations of (letter, value) commands whose f, b and z mean feed, bend and rotate."""
    kinds = {"f": ("feed", 1.0), "b": ("bend", cfg["bend_sign"]), "z": ("rotate", cfg["rotate_sign"])}
    return [(kinds[letter][0], float(value) * kinds[letter][1]) for letter, value in commands
            if letter in kinds]


def merge_runs(ops):
    """Join consecutive (op, value) pairs of the same kind: feed 20 + feed 5 = feed 25."""
    merged = []
    for op, value in ops:
        if merged and merged[-1][0] == op and op != "cut":
            merged[-1] = (op, merged[-1][1] + value)
        else:
            merged.append((op, value))
    return merged
