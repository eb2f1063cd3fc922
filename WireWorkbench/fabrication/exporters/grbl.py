"""G-code for GRBL-based wire benders.

Based on the Grbl v1.1 interface documentation (grbl/grbl, doc/markdown/interface.md
and doc/markdown/commands.md): a line holds at most 80 characters including its
end (LINE_BUFFER_SIZE 80; longer lines are refused with error:11), ``M0`` is a
program pause that holds until cycle start ``~``, ``G4 P0`` waits until every
buffered motion has finished before Grbl answers ``ok``, and ``M2`` ends the
program.  The axis layout follows the common three-stepper builds (one axis
feeds the wire, one turns the bend pin, one rotates the wire about its axis),
all configurable in the profile's ``exporters.grbl`` block:

    feed_axis, bend_axis, rotate_axis      axis letters ("" = no rotation axis)
    feed_units_per_mm, bend_units_per_deg, rotate_units_per_deg
                                           what one mm / degree is in axis units
                                           (Grbl's $100..$102 set steps per unit)
    feed_rate, bend_rate, rotate_rate      F words, axis units per minute
    distance_mode                          "relative" (G91) or "absolute" (G90, G92)
    bend_sign, rotate_sign                 1 or -1: the machine's sense of a
                                           positive bend / rotation
    side_change                            lines inserted when consecutive bends
                                           turn opposite ways (duck the pin)
    pause                                  the line between wires (cut, reload)
    sync_each_step                         ``G4 P0`` after each step, so that the
                                           ``ok`` of a step means the motion is done
                                           and a fault can be resumed at the right step

A bend moves the pin out to the commanded angle and back to its rest at 0.

Controller settings (doc/markdown/settings.md): Grbl silently slows a move to
the axis' maximum rate ($110-$112, 500 mm/min by default), and with soft
limits on ($20=1) a feed axis that moves on without end soon leaves the
travel and raises an alarm.  ``controller_settings`` says what a profile
needs (the file's header lists it) and ``check_controller_settings`` reads a
``$$`` report against it.
"""
import re
import textwrap

from ...errors import WireWBError
from . import common
from .common import SETUP, Line

NAME = "grbl"
DESCRIPTION = "G-code for GRBL-based benders"
EXTENSION = ".gcode"
BINARY = False
COMPENSATED = True
HOLDS_PIN = True   # the feed axis moves with the pin held out: interpolated arcs as Tune-It 3.1 makes them
PROTOCOL = "grbl"
MAX_LINE = 79   # characters before the newline (Grbl's 80-byte line buffer)

DEFAULTS = {
    "feed_axis": "Y", "bend_axis": "X", "rotate_axis": "Z",
    "feed_units_per_mm": 1.0, "bend_units_per_deg": 1.0, "rotate_units_per_deg": 1.0,
    "feed_rate": 600.0, "bend_rate": 3000.0, "rotate_rate": 1800.0,
    "distance_mode": "relative", "decimals": 3,
    "bend_sign": 1, "rotate_sign": 1, "arc_segment_deg": 5.0,
    "side_change": [], "pause": "M0", "sync_each_step": True,
}


def settings(machine):
    values = common.format_settings(machine, NAME, DEFAULTS, {
        "feed_axis": common.axis_letter, "bend_axis": common.axis_letter,
        "rotate_axis": common.axis_letter,
        "feed_units_per_mm": common.positive, "bend_units_per_deg": common.positive,
        "rotate_units_per_deg": common.positive, "feed_rate": common.positive,
        "bend_rate": common.positive, "rotate_rate": common.positive,
        "arc_segment_deg": common.positive,
        "bend_sign": common.sign, "rotate_sign": common.sign,
        "distance_mode": lambda v: None if v in ("relative", "absolute") else "must be relative or absolute",
        "decimals": common.decimal_places,
        "side_change": lambda v: None if all(isinstance(x, str) and len(x) <= MAX_LINE for x in v)
        else "must be a list of G-code lines of at most %d characters" % MAX_LINE,
    })
    axes = [values["feed_axis"], values["bend_axis"]] + ([values["rotate_axis"]] if values["rotate_axis"] else [])
    if "" in axes[:2] or len(set(axes)) != len(axes):
        raise WireWBError("machine profile '%s': exporters.grbl feed, bend and rotate axes must be "
                          "distinct letters (got %s)" % (machine.name, ", ".join(axes)))
    return values


def _ops(program, machine, cfg):
    return common.machine_ops(program, machine, cfg["arc_segment_deg"], rotation=bool(cfg["rotate_axis"]),
                              holds_pin=HOLDS_PIN)


def lines(program, machine, start_step=0):
    """The job as Lines; from ``start_step`` on to resume after a fault."""
    cfg = settings(machine)
    return _lines(_ops(program, machine, cfg), cfg, start_step)


def _lines(ops, cfg, start_step):
    absolute = cfg["distance_mode"] == "absolute"
    fmt = lambda value: common.number(value, cfg["decimals"])
    position = {"feed": 0.0, "rotate": 0.0}
    position_at_step = {}
    body, last_side = [], 0
    for index, op in enumerate(ops):
        position_at_step.setdefault(op.step, dict(position))
        step_lines = []
        if op.op == "feed":
            step_lines.append(_move(cfg["feed_axis"], op.value * cfg["feed_units_per_mm"], "feed",
                                    position, absolute, fmt, cfg["feed_rate"]))
        elif op.op == "rotate":
            step_lines.append(_move(cfg["rotate_axis"], op.value * cfg["rotate_units_per_deg"] * cfg["rotate_sign"],
                                    "rotate", position, absolute, fmt, cfg["rotate_rate"]))
        elif op.op in ("bend", "hold"):
            side = 1 if op.value > 0 else -1
            if last_side and side != last_side:
                step_lines.extend(cfg["side_change"])
            last_side = side
            out = op.value * cfg["bend_units_per_deg"] * cfg["bend_sign"]
            step_lines.append("G1 %s%s F%s" % (cfg["bend_axis"], fmt(out), "%g" % cfg["bend_rate"]))
            if op.op == "hold":   # the wire fed past the pin held out: an interpolated arc
                step_lines.append(_move(cfg["feed_axis"], op.length * cfg["feed_units_per_mm"], "feed",
                                        position, absolute, fmt, cfg["feed_rate"]))
            step_lines.append("G1 %s%s" % (cfg["bend_axis"], "0" if absolute else fmt(-out)))
        else:
            # M0 answers ok only after cycle start, so its ok means the operator went on
            body.append(Line(cfg["pause"], op.step, common.encode(cfg["pause"]), pause=True, ack_done=True))
            continue
        body.extend(Line(text, op.step, common.encode(text)) for text in step_lines)
        last_of_step = index + 1 == len(ops) or ops[index + 1].step != op.step
        if cfg["sync_each_step"] and last_of_step:
            body.append(Line("G4 P0", op.step, common.encode("G4 P0"), ack_done=True))
    start = position_at_step.get(start_step, position)
    preamble = ["G21", "G90" if absolute else "G91"]
    if absolute:
        preamble.append("G92 %s0 %s%s%s" % (cfg["bend_axis"], cfg["feed_axis"], fmt(start["feed"]),
                                           " %s%s" % (cfg["rotate_axis"], fmt(start["rotate"]))
                                           if cfg["rotate_axis"] else ""))
    job = [Line(text, SETUP, common.encode(text)) for text in preamble]
    job += [line for line in body if line.step >= start_step]
    job.append(Line("M2", SETUP, common.encode("M2")))
    for line in job:
        if len(line.text) > MAX_LINE:
            raise WireWBError("step %d: G-code line '%s' is longer than Grbl's %d characters"
                              % (line.step, line.text, MAX_LINE))
    return job


def _move(axis, delta, which, position, absolute, fmt, rate):
    position[which] += delta
    return "G1 %s%s F%g" % (axis, fmt(position[which] if absolute else delta), rate)


def comment_lines(header):
    wrapped = []
    for text in header:
        wrapped += textwrap.wrap(text, MAX_LINE - 2) or [""]
    return ["(%s)" % text for text in wrapped]


RATE_SETTINGS = {"X": 110, "Y": 111, "Z": 112}   # Grbl's maximum rate per axis, units/min


def controller_settings(machine):
    """{setting number: (relation, value, why)} of the Grbl settings this profile's jobs need."""
    cfg = settings(machine)
    needed = {20: ("=", 0.0, "soft limits off: the feed axis moves on without end")}
    for axis, rate, what in ((cfg["feed_axis"], cfg["feed_rate"], "feed"), (cfg["bend_axis"], cfg["bend_rate"], "bend"),
                             (cfg["rotate_axis"], cfg["rotate_rate"], "rotation")):
        if axis in RATE_SETTINGS:
            needed[RATE_SETTINGS[axis]] = (">=", rate, "maximum rate of %s, the %s axis, at least the "
                                                       "profile's F%g, which Grbl would slow silently"
                                           % (axis, what, rate))
    return needed


def _setting_problems(report, machine):
    values = {int(number): float(value) for number, value in re.findall(r"^\$(\d+)=(-?[\d.]+)", report, re.M)}
    for number, (relation, value, why) in sorted(controller_settings(machine).items()):
        have = values.get(number)
        if have is None:
            yield number, "$%d is not in the report (%s)" % (number, why)
        elif (have != value) if relation == "=" else (have < value - 1e-9):
            yield number, ("$%d=%g, but machine '%s' needs $%d%s%g: %s"
                           % (number, have, machine.name, number, relation, value, why))


def check_controller_settings(report, machine):
    """The problems of a ``$$`` report (lines such as "$110=500.000") for this profile's jobs."""
    return [text for _, text in _setting_problems(report, machine)]


def settings_verdict(report, machine):
    """(refusals, notes) of a ``$$`` report: a rate below the profile's only slows the job (Grbl
    caps it), anything else (soft limits on) stops it part way, so it is refused."""
    refusals, notes = [], []
    for number, text in _setting_problems(report, machine):
        (notes if number in RATE_SETTINGS.values() else refusals).append(text)
    return refusals, notes


def render(program, machine, header=True, timestamp=None):
    cfg = settings(machine)
    ops = _ops(program, machine, cfg)
    return render_gcode(NAME, _lines(ops, cfg, 0), program, machine, header, timestamp, ops)


def render_gcode(format_name, job, program, machine, header, timestamp, ops):
    """A G-code file: the header (describing ``ops``, the MachineOps of ``job``) as comments,
    then the job's lines."""
    text = []
    if header:
        head = common.header_lines(program, machine, format_name, ops, timestamp)
        if format_name == NAME:
            head.append("Grbl settings needed: " + ", ".join(
                "$%d%s%g" % (number, relation, value) for number, (relation, value, _)
                in sorted(controller_settings(machine).items())))
        text = comment_lines(head)
    text += [line.text for line in job]
    return "\n".join(text) + "\n"


_COMMENT = re.compile(r"\([^)]*\)|;.*")
_WORD = re.compile(r"([A-Z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")


def words(line):
    """(letter, value) pairs of one G-code line, comments removed."""
    code = _COMMENT.sub("", line.upper()).strip()
    found = _WORD.findall(code)
    if _WORD.sub("", code).strip():
        raise WireWBError("not G-code: %r" % line)
    return [(letter, float(value)) for letter, value in found]


def parse(text, machine):
    """Feed / bend / rotate / cut operations of a G-code file made by ``render``."""
    cfg = settings(machine)
    axes = {cfg["feed_axis"]: "feed", cfg["bend_axis"]: "bend"}
    if cfg["rotate_axis"]:
        axes[cfg["rotate_axis"]] = "rotate"
    scale = {"feed": cfg["feed_units_per_mm"], "bend": cfg["bend_units_per_deg"] * cfg["bend_sign"],
             "rotate": cfg["rotate_units_per_deg"] * cfg["rotate_sign"]}
    position = {"feed": 0.0, "bend": 0.0, "rotate": 0.0}
    absolute, ops = True, []
    side_change = set(cfg["side_change"])
    for number_, raw in enumerate(text.splitlines(), 1):
        if raw.strip() in side_change:
            continue
        try:
            found = words(raw)
        except WireWBError as exc:
            raise WireWBError("line %d: %s" % (number_, exc)) from None
        codes = [(letter, value) for letter, value in found if letter in "GM"]
        targets = {axes[letter]: value for letter, value in found if letter in axes}
        for letter, value in codes:
            if (letter, value) == ("G", 90):
                absolute = True
            elif (letter, value) == ("G", 91):
                absolute = False
            elif (letter, value) == ("G", 92):
                position.update(targets)
                targets = {}
            elif (letter, value) == ("M", 0) or (letter, value) == ("M", 1):
                ops.append(("cut", 0.0))
        for which in ("feed", "rotate", "bend"):
            if which not in targets:
                continue
            new = targets[which] if absolute else position[which] + targets[which]
            delta, old = new - position[which], position[which]
            position[which] = new
            if which == "bend":
                if abs(old) < 1e-9 and abs(new) > 1e-9:
                    ops.append(("bend", new / scale["bend"]))
                elif abs(new) > 1e-9:
                    raise WireWBError("line %d: the bend axis moves from %g to %g without returning "
                                      "to its rest at 0" % (number_, old, new))
            elif which == "feed" and abs(position["bend"]) > 1e-9 and abs(delta) > 1e-12:
                # fed with the pin out: an interpolated arc (a hold) at that pin angle
                if not ops or ops[-1][0] not in ("bend", "hold"):
                    raise WireWBError("line %d: wire fed with the pin at %g but no pin move before it"
                                      % (number_, position["bend"]))
                held = ops.pop() if ops[-1][0] == "hold" else ("hold", (0.0, ops.pop()[1]))
                ops.append(("hold", (held[1][0] + delta / scale["feed"], held[1][1])))
            elif abs(delta) > 1e-12:
                ops.append((which, delta / scale[which]))
    return ops
