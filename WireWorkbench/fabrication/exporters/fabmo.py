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
this module's, in millimetres.  The FabMo DIWire has no rotation axis.
Profile block ``exporters.fabmo``: see DEFAULTS.
"""
from ...errors import WireWBError
from . import common
from .common import SETUP, Line
from .grbl import render_gcode, words

NAME = "fabmo"
DESCRIPTION = "FabMo DIWire G-code (absolute bend pin, clearance moves, duck on side change)"
EXTENSION = ".g"
BINARY = False
COMPENSATED = True
PROTOCOL = ""   # FabMo takes jobs through its dashboard, not a serial stream

DEFAULTS = {
    "feed_axis": "Y", "pin_axis": "X", "duck_axis": "Z",
    "feed_rate": 9144.0, "bend_rate": 6000.0,
    "positive_clearance_deg": -82.0, "negative_clearance_deg": -122.0,
    "duck_position": 180.0, "unduck_position": 0.0,
    "positive_pin_offset_deg": 0.0, "negative_pin_offset_deg": 0.0,
    "bend_sign": 1, "decimals": 3, "arc_segment_deg": 5.0, "pause": "M0",
}


def settings(machine):
    values = common.format_settings(machine, NAME, DEFAULTS, {
        "feed_axis": common.axis_letter, "pin_axis": common.axis_letter, "duck_axis": common.axis_letter,
        "feed_rate": common.positive, "bend_rate": common.positive, "arc_segment_deg": common.positive,
        "bend_sign": common.sign,
        "decimals": common.decimal_places,
        "positive_pin_offset_deg": common.non_negative,
        "negative_pin_offset_deg": common.non_negative,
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


def lines(program, machine, start_step=0):
    cfg = settings(machine)
    fmt = lambda value: common.number(value, cfg["decimals"])
    clearance = {True: cfg["positive_clearance_deg"], False: cfg["negative_clearance_deg"]}
    body, pin = [], 0.0   # pin position; like the app, start on the negative side
    for op in common.machine_ops(program, machine, cfg["arc_segment_deg"], rotation=False):
        if op.op == "feed":
            texts = ["G0 %s%s" % (cfg["pin_axis"], fmt(clearance[pin > 0])), "G91",
                     "G1 %s%s F%s" % (cfg["feed_axis"], fmt(op.value), "%g" % cfg["feed_rate"]), "G90"]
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
    preamble = [Line(text, SETUP, common.encode(text)) for text in ("G90", "G21")]
    return preamble + [line for line in body if line.step >= start_step]


def render(program, machine, header=True, timestamp=None):
    return render_gcode(NAME, lines(program, machine), program, machine, header, timestamp)


def parse(text, machine):
    cfg = settings(machine)
    absolute, feed_position, ops = True, 0.0, []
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
            elif letter == "M" and value in (0, 1):
                ops.append(("cut", 0.0))
        for letter, value in found:
            if letter == cfg["feed_axis"]:
                delta = value - feed_position if absolute else value
                feed_position += delta
                ops.append(("feed", delta))
            elif letter == cfg["pin_axis"] and motion == 1:
                ops.append(("bend", _commanded(value, cfg)))
    return ops
