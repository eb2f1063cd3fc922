"""G-code for the DIWire run by FabMo.

Based on FabMo's bend list compiler for the DIWire (FabMo/fabmo-bendlist-app,
js/bend.js): the bend pin axis X is driven to absolute positions (G90); before
every feed the pin goes to a clearance position on the side of the last bend;
the feed is a relative Y move (G91 ... G90); when a bend turns the other way
the pin ducks (Z to 180), moves to the other side's clearance and unducks
(Z to 0).  That app notes that a pin position is not the wire's angle (there is
an offset per side, and springback): the profile's springback and the
``positive_pin_offset_deg`` / ``negative_pin_offset_deg`` keys supply both.
Its defaults (clearances -82 and -122, feed 360 in/min, bend 6000 deg/min) are
this module's (the feed rate kept in mm/min).  The FabMo DIWire has no rotation axis.

Units: the app writes no G20/G21 unless the bend list asks (``_unit``,
js/bend.js), so its jobs run in the machine's own units, inches by default;
on g2core the pin and duck axes are calibrated in those units too, so a G21
in a job for a machine set up in inches would scale every pin and duck move
by 25.4.  ``units`` ("in" or "mm") is therefore the machine's unit: the job
starts with that G-code, feeds are written in it (inches to 5 decimals when
``decimals`` is 3, as the app does), pin and duck positions stay as they are.
The app's README warns that the pin position is not the wire's angle; while
both pin offsets are 0 the file's header says they are uncalibrated.
Profile block ``exporters.fabmo``: see DEFAULTS.
"""
from ...errors import WireWBError
from . import common
from .common import SETUP, Line
from .grbl import comment_lines, render_gcode, words

MM_PER_INCH = 25.4
UNIT_CODES = {"in": "G20", "mm": "G21"}

NAME = "fabmo"
DESCRIPTION = "FabMo DIWire G-code (absolute bend pin, clearance moves, duck on side change)"
EXTENSION = ".g"
BINARY = False
COMPENSATED = True
HOLDS_PIN = False   # the bend app feeds with the pin at a clearance: arcs are made as strikes
PROTOCOL = ""   # FabMo takes jobs through its dashboard, not a serial stream

DEFAULTS = {
    "feed_axis": "Y", "pin_axis": "X", "duck_axis": "Z",
    "feed_rate": 9144.0, "bend_rate": 6000.0,
    "positive_clearance_deg": -82.0, "negative_clearance_deg": -122.0,
    "duck_position": 180.0, "unduck_position": 0.0,
    "positive_pin_offset_deg": 0.0, "negative_pin_offset_deg": 0.0,
    "bend_sign": 1, "decimals": 3, "arc_segment_deg": 5.0, "pause": "M0", "units": "in",
}


def settings(machine):
    values = common.format_settings(machine, NAME, DEFAULTS, {
        "feed_axis": common.axis_letter, "pin_axis": common.axis_letter, "duck_axis": common.axis_letter,
        "feed_rate": common.positive, "bend_rate": common.positive, "arc_segment_deg": common.positive,
        "bend_sign": common.sign,
        "decimals": common.decimal_places,
        "positive_pin_offset_deg": common.non_negative,
        "negative_pin_offset_deg": common.non_negative,
        "units": lambda v: None if v in UNIT_CODES else "must be \"in\" or \"mm\" (the machine's units)",
    })
    axes = {values["feed_axis"], values["pin_axis"], values["duck_axis"]}
    if len(axes) != 3 or "" in axes:
        raise WireWBError("machine profile '%s': exporters.fabmo feed, pin and duck axes must be "
                          "three distinct letters" % machine.name)
    return values


def _pin_position(commanded, cfg):
    angle = commanded * cfg["bend_sign"]
    offset = cfg["positive_pin_offset_deg"] if angle > 0 else cfg["negative_pin_offset_deg"]
    return angle + (offset if angle > 0 else -offset)


def _commanded(pin, cfg):
    offset = cfg["positive_pin_offset_deg"] if pin > 0 else cfg["negative_pin_offset_deg"]
    return (pin - offset if pin > 0 else pin + offset) * cfg["bend_sign"]


def _ops(program, machine, cfg):
    return common.machine_ops(program, machine, cfg["arc_segment_deg"], rotation=False, holds_pin=HOLDS_PIN)


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    return _lines(_ops(program, machine, cfg), cfg, start_step)


def _lines(ops, cfg, start_step):
    fmt = lambda value: common.number(value, cfg["decimals"])
    inches = cfg["units"] == "in"
    length = lambda mm: common.number(mm / MM_PER_INCH, cfg["decimals"] + 2) if inches else fmt(mm)
    feed_rate = "%g" % round(cfg["feed_rate"] / MM_PER_INCH if inches else cfg["feed_rate"], 3)
    clearance = {True: cfg["positive_clearance_deg"], False: cfg["negative_clearance_deg"]}
    body, pin = [], 0.0   # pin position; like the app, start on the negative side
    for op in ops:
        if op.op == "feed":
            texts = ["G0 %s%s" % (cfg["pin_axis"], fmt(clearance[pin > 0])), "G91",
                     "G1 %s%s F%s" % (cfg["feed_axis"], length(op.value), feed_rate), "G90"]
        elif op.op == "bend":
            target = _pin_position(op.value, cfg)
            texts = []
            if (target > 0) != (pin > 0):
                texts = ["G0 %s%s" % (cfg["duck_axis"], fmt(cfg["duck_position"])),
                         "G0 %s%s" % (cfg["pin_axis"], fmt(clearance[target > 0])),
                         "G0 %s%s" % (cfg["duck_axis"], fmt(cfg["unduck_position"]))]
            texts.append("G1 %s%s F%s" % (cfg["pin_axis"], fmt(target), "%g" % cfg["bend_rate"]))
            pin = target
        else:
            body.append(Line(cfg["pause"], op.step, common.encode(cfg["pause"]), pause=True))
            continue
        body.extend(Line(text, op.step, common.encode(text)) for text in texts)
    preamble = [Line(text, SETUP, common.encode(text)) for text in ("G90", UNIT_CODES[cfg["units"]])]
    return preamble + [line for line in body if line.step >= start_step]


def render(program, machine, header=True, timestamp=None):
    cfg = settings(machine)
    ops = _ops(program, machine, cfg)
    text = render_gcode(NAME, _lines(ops, cfg, 0), program, machine, header, timestamp, ops)
    if header and not (cfg["positive_pin_offset_deg"] or cfg["negative_pin_offset_deg"]):
        warning = ("pin offsets are 0, uncalibrated: a pin position is not the wire's angle, as the FabMo bend "
                   "app README warns: calibrate exporters.fabmo positive_pin_offset_deg and negative_pin_offset_deg")
        text = "\n".join(comment_lines([warning])) + "\n" + text
    return text


def parse(text, machine):
    cfg = settings(machine)
    absolute, feed_position, ops, scale = True, 0.0, [], MM_PER_INCH if cfg["units"] == "in" else 1.0
    for number_, raw in enumerate(text.splitlines(), 1):
        try:
            found = words(raw)
        except WireWBError as exc:
            raise WireWBError("line %d: %s" % (number_, exc)) from None
        codes = [(letter, value) for letter, value in found if letter in "GM"]
        motion = next((value for letter, value in codes if letter == "G" and value in (0, 1)), None)
        for letter, value in codes:
            if (letter, value) in (("G", 90), ("G", 91)):
                absolute = value == 90
            elif (letter, value) in (("G", 20), ("G", 21)):
                scale = MM_PER_INCH if value == 20 else 1.0
            elif letter == "M" and value in (0, 1):
                ops.append(("cut", 0.0))
        for letter, value in found:
            if letter == cfg["feed_axis"]:
                value *= scale
                delta = value - feed_position if absolute else value
                feed_position += delta
                ops.append(("feed", delta))
            elif letter == cfg["pin_axis"] and motion == 1:
                ops.append(("bend", _commanded(value, cfg)))
    return ops
