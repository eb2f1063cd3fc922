"""Springback of arcs: interpolated and strike bending, each with its own calibration.

A rotary bender makes an arc in one of two ways (Tune-It 3.1, Fig. 5):

- *Interpolated bending*: the pin is set once at an angle and the wire is fed
  past it (5-7).  What matters is the radius the wire keeps for a pin angle,
  so the calibration is radius against pin angle: the user holds the pin at a
  few angles, feeds a long length at each and measures the radius of the
  steady arc (``wirewb calibrate interpolated``, CSV pin_deg, radius_mm).
  The pin angle for a wanted radius is interpolated linearly in curvature
  1/R, within the measured range only (outside it nothing is known).
- *Strike bending*: a flexion bend every L_in of feed (8).  Earlier strikes
  lie between the outlet and the pin, so the wire there is already curved away
  from the pin: the pin first has to *reach* the wire (its contact angle psi,
  geometry: the polar angle, about the outlet, of the point of the wire the
  pin distance d out) and then bends it by a stroke that the strike's own
  calibration gives for the wanted turn per strike.  The user strikes a long
  series at one pin angle, feeding L_in between strikes, and measures the
  steady radius (``wirewb calibrate strike``, CSV pin_deg, radius_mm): the
  turn per strike is 2 atan(L_in / 2R) (the strikes make a polygon of L_in
  chords) and the stroke is the pin angle less the steady contact angle,
  interpolated linearly in the turn between the measured strikes (only there).

A single bend (a program's own bend, made on straight wire) keeps its line,
``single_bend.springback``.  A bend made with another bend closer than
the machine's L_min (the outlet to pin distance, Tune-It 3.1) on either side
is a strike: exporters and parsers classify by that rule, so a file read
back is inverted with the model it was written with.

Profile key (all optional; what is missing is *derived*, and the headers say so):

    "arc_springback": {
      "interpolated": {"pin_deg": [8, 12, 16], "radius_mm": [60, 22, 12]},
      "strike": {"pin_deg": [10, 14, 18], "radius_mm": [40, 22, 15], "increment_mm": 2.0}
    }

Derived defaults, from the single bend's line commanded = s * a + c and the
pin distance d (``simulation.pin.distance_mm``, else L_min).  They are a
physical estimate, to be replaced by calibration:

- interpolated: the span from the outlet to the pin is a cantilever loaded by
  the pin.  c is the elastic turn of that span when the outlet section yields,
  c = M d / 2EI (tip-loaded cantilever), so the springback curvature is
  M / EI = 2c / d; the single bend's s says the loss grows with the bend, so
  (s - 1) kappa is added to it.  Wire leaving the outlet keeps kappa = 1/R; in
  the span its curvature falls linearly from kappa + (s - 1) kappa + 2c/d at
  the outlet to kappa at the pin, where the moment is 0.  Integrated twice,
  the wire reaches y = kappa d^2 / 2 + ((s - 1) kappa + 2c / d) d^2 / 3 at the
  pin, so pin = atan(kappa d (1/2 + (s - 1)/3) + 2c/3).
- strike: the stroke from contact is the single bend's line, s * turn + c.
"""
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import WireWBError
from .single_bend import springback

CONTACT_STRIKES = 400    # strikes that fill any pin span when finding the steady contact angle
# reading a file back, a pin angle may lie this far outside the calibrated range: a firmware of
# whole degrees rounds an edge-of-range angle by up to half a degree, its error carried
READ_MARGIN_DEG = 1.0


def _extended(x, xs, ys):
    """Linear interpolation in (xs, ys), continued past the ends along the end segments."""
    if x < xs[0]:
        return ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0])
    if x > xs[-1]:
        return ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2])
    return float(np.interp(x, xs, ys))


def pin_distance(machine):
    """d: the pin's distance from the outlet (simulation block), else L_min (Tune-It 3.1 defines it so);
    0 when neither is positive (the pin then never meets a curved wire; arc models refuse it)."""
    simulation = machine.extra.get("simulation")
    pin = simulation.get("pin") if isinstance(simulation, dict) else None
    distance = pin.get("distance_mm", machine.min_feed_mm) if isinstance(pin, dict) else machine.min_feed_mm
    if isinstance(distance, bool) or not isinstance(distance, (int, float)) or not distance > 0:
        return 0.0
    return float(distance)


def _arc_pin_distance(machine):
    distance = pin_distance(machine)
    if not distance:
        raise WireWBError("machine profile '%s': arcs need the pin's distance from the outlet "
                          "(simulation.pin.distance_mm or a positive min_feed_mm)" % machine.name)
    return distance


def _pairs(machine, kind, block, second):
    """(pin_deg, second) arrays of a calibration block, validated."""
    where = "machine profile '%s': arc_springback.%s" % (machine.name, kind)
    if not isinstance(block, dict):
        raise WireWBError("%s must be an object with lists pin_deg and %s" % (where, second))
    unknown = sorted(set(block) - {"pin_deg", second, "increment_mm"})
    if unknown:
        raise WireWBError("%s: unknown key(s) %s; known: pin_deg, %s%s"
                          % (where, ", ".join(unknown), second, ", increment_mm" if kind == "strike" else ""))
    columns = []
    for key in ("pin_deg", second):
        values = block.get(key)
        if not isinstance(values, list) or len(values) < 2 or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0
                for v in values):
            raise WireWBError("%s.%s must be a list of at least two positive numbers, got %r" % (where, key, values))
        columns.append(np.asarray(values, float))
    if len(columns[0]) != len(columns[1]):
        raise WireWBError("%s: pin_deg and %s must have the same length (%d and %d)"
                          % (where, second, len(columns[0]), len(columns[1])))
    order = np.argsort(columns[0])
    pins, radii = columns[0][order], columns[1][order]
    if np.any(np.diff(pins) <= 0) or np.any(np.diff(radii) >= 0):
        raise WireWBError("%s: the radius must fall as the pin angle grows (a larger pin angle bends tighter); "
                          "got pin_deg %s, %s %s: check the measurements"
                          % (where, _listed(pins), second, _listed(radii)))
    if pins[-1] >= 90:
        raise WireWBError("%s: pin angles must be below 90 deg" % where)
    return pins, radii


def _listed(values):
    return "[%s]" % ", ".join("%g" % v for v in values)


@dataclass(frozen=True)
class Interpolated:
    """Pin angle (deg) against the radius (mm) the wire keeps, fed past the pin held there."""
    machine: str
    derived: bool
    pins: tuple = ()          # calibrated: pin angles, rising
    curvatures: tuple = ()    # and the curvatures 1/R measured at them, rising
    distance: float = 0.0     # derived: pin distance d, single-bend scale and offset (rad)
    scale: float = 1.0
    offset: float = 0.0

    def _slope(self):
        return self.distance * (0.5 + (self.scale - 1.0) / 3.0)

    def pin_angle(self, radius):
        """The pin angle (deg, positive) that makes an arc of ``radius`` mm."""
        curvature = 1.0 / radius
        if self.derived:
            return math.degrees(math.atan(curvature * self._slope() + 2.0 * self.offset / 3.0))
        low, high = self.curvatures[0], self.curvatures[-1]
        if not low - 1e-12 <= curvature <= high + 1e-12:
            raise WireWBError("arc radius %.4g mm is outside the interpolated calibration of machine '%s' "
                              "(%.4g to %.4g mm): add measurements (wirewb calibrate interpolated)"
                              % (radius, self.machine, 1.0 / high, 1.0 / low))
        return float(np.interp(curvature, self.curvatures, self.pins))

    def radius(self, pin):
        """The radius (mm) the wire keeps fed past the pin held at ``pin`` deg (inf: no set)."""
        pin = abs(pin)
        if self.derived:
            curvature = (math.tan(math.radians(pin)) - 2.0 * self.offset / 3.0) / self._slope()
        else:
            if not self.pins[0] - READ_MARGIN_DEG <= pin <= self.pins[-1] + READ_MARGIN_DEG:
                raise WireWBError("pin angle %.4g deg is outside the interpolated calibration of machine '%s' "
                                  "(%.4g to %.4g deg)" % (pin, self.machine, self.pins[0], self.pins[-1]))
            curvature = _extended(pin, self.pins, self.curvatures)
        return 1.0 / curvature if curvature > 0 else math.inf

    def describe(self):
        if self.derived:
            return "interpolated arcs: pin angle derived from the single-bend line (uncalibrated)"
        return "interpolated arcs: calibrated, %d radii %.4g to %.4g mm" % (
            len(self.pins), 1.0 / self.curvatures[-1], 1.0 / self.curvatures[0])


@dataclass(frozen=True)
class Strike:
    """Stroke from contact (deg) against the turn per strike (deg) the wire keeps."""
    machine: str
    derived: bool
    turns: tuple = ()      # calibrated: turns per strike, rising
    strokes: tuple = ()    # and the strokes from contact that made them, rising
    scale: float = 1.0     # derived: the single bend's line
    offset: float = 0.0

    def stroke(self, turn):
        """The pin's stroke past its contact with the wire for a kept turn of ``turn`` deg (> 0)."""
        if self.derived:
            return self.scale * turn + self.offset
        if not self.turns[0] - 1e-9 <= turn <= self.turns[-1] + 1e-9:
            raise WireWBError("a strike of %.4g deg is outside the strike calibration of machine '%s' (%.4g to "
                              "%.4g deg a strike): add measurements (wirewb calibrate strike)"
                              % (turn, self.machine, self.turns[0], self.turns[-1]))
        return float(np.interp(turn, self.turns, self.strokes))

    def turn(self, stroke):
        """The turn (deg) a stroke of ``stroke`` deg past contact leaves; 0 below the elastic limit."""
        if self.derived:
            return max(0.0, (stroke - self.offset) / self.scale)
        if not self.strokes[0] - READ_MARGIN_DEG <= stroke <= self.strokes[-1] + READ_MARGIN_DEG:
            raise WireWBError("a strike stroke of %.4g deg is outside the strike calibration of machine '%s' "
                              "(%.4g to %.4g deg)" % (stroke, self.machine, self.strokes[0], self.strokes[-1]))
        return max(0.0, _extended(stroke, self.strokes, self.turns))

    def describe(self):
        if self.derived:
            return "strike arcs: strokes derived from the single-bend line (uncalibrated)"
        return "strike arcs: calibrated, %d turns %.3g to %.3g deg a strike" % (
            len(self.turns), self.turns[0], self.turns[-1])


def _block(machine):
    block = machine.extra.get("arc_springback", {})
    if not isinstance(block, dict):
        raise WireWBError("machine profile '%s': arc_springback must be an object with optional "
                          "\"interpolated\" and \"strike\" calibrations" % machine.name)
    unknown = sorted(set(block) - {"interpolated", "strike"})
    if unknown:
        raise WireWBError("machine profile '%s': unknown key(s) %s in arc_springback; known: interpolated, strike"
                          % (machine.name, ", ".join(unknown)))
    return block


def interpolated(machine, single_line):
    """The interpolated-arc model of a machine profile (calibrated, or derived from ``single_line``,
    the single bend's validated (scale, offset_deg))."""
    block = _block(machine)
    if "interpolated" not in block:
        scale, offset = single_line
        return Interpolated(machine.name, True, distance=_arc_pin_distance(machine), scale=scale,
                            offset=math.radians(offset))
    pins, radii = _pairs(machine, "interpolated", block["interpolated"], "radius_mm")
    return Interpolated(machine.name, False, tuple(pins), tuple(1.0 / radii))


def strike_turn_of_radius(radius, increment):
    """The turn per strike (deg) of a polygon of ``increment`` chords circumscribing a circle of ``radius``."""
    return math.degrees(2.0 * math.atan(increment / (2.0 * radius)))


def steady_contact(turn, spacing, distance):
    """psi (deg) of a long series of strikes of ``turn`` deg, ``spacing`` mm apart."""
    wire = OutletWire(distance)
    for _ in range(int(min(CONTACT_STRIKES, math.ceil(distance / spacing) + 2))):
        wire.bend(turn)
        wire.feed(spacing)
    return wire.contact()


def strike(machine, single_line):
    """The strike model of a machine profile (calibrated, or derived from ``single_line``)."""
    block = _block(machine)
    if "strike" not in block:
        scale, offset = single_line
        return Strike(machine.name, True, scale=scale, offset=offset)
    data = block["strike"]
    pins, radii = _pairs(machine, "strike", data, "radius_mm")
    increment = data.get("increment_mm", machine.strike_increment_mm)
    if isinstance(increment, bool) or not isinstance(increment, (int, float)) or not increment > 0:
        raise WireWBError("machine profile '%s': arc_springback.strike.increment_mm must be a positive number "
                          "(the feed between the measured strikes)" % machine.name)
    distance = _arc_pin_distance(machine)
    turns = [strike_turn_of_radius(r, increment) for r in radii]
    strokes = [pin - steady_contact(turn, increment, distance) for pin, turn in zip(pins, turns)]
    if strokes[0] <= 0 or np.any(np.diff(strokes) <= 0):
        raise WireWBError("machine profile '%s': arc_springback.strike: the pin angles %s do not reach past the "
                          "wire their radii %s put in the pin's way (strokes from contact %s deg must be positive "
                          "and rising): check the measurements and increment_mm"
                          % (machine.name, _listed(pins), _listed(radii), _listed(strokes)))
    return Strike(machine.name, False, tuple(turns), tuple(strokes))


class OutletWire:
    """The made wire near the outlet, in the machine frame (outlet at 0, wire leaving along +x,
    bends about z, rotations about x), for the pin's contact angle: what the pin meets.

    Only the few points out to the pin's circle are kept, as plain tuples: for that many a
    numpy array costs more than it saves (every exported bend asks for the contact)."""

    def __init__(self, distance):
        self.distance = distance
        self.points = [(0.0, 0.0, 0.0)]       # from the outlet outward

    def feed(self, length):
        if length <= 0:
            return
        kept = [(0.0, 0.0, 0.0)]
        for x, y, z in self.points:
            kept.append((x + length, y, z))
            if math.hypot(x + length, y) > self.distance:
                break                         # the rest lies beyond the pin
        self.points = kept

    def bend(self, angle):
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        self.points = [(c * x - s * y, s * x + c * y, z) for x, y, z in self.points]

    def rotate(self, angle):
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        self.points = [(x, c * y - s * z, s * y + c * z) for x, y, z in self.points]

    def hold(self, radius, length, angle_sign):
        """Fed past a held pin: an arc of ``radius``, as chords of at most 0.5 deg with their ends on it."""
        if not math.isfinite(radius):
            self.feed(length)
            return
        pieces = max(1, int(math.ceil(math.degrees(length / radius) / 0.5)))
        piece = angle_sign * math.degrees(length / pieces / radius)
        for _ in range(pieces):
            self.bend(piece / 2)
            self.feed(2.0 * radius * math.sin(math.radians(abs(piece)) / 2))
            self.bend(piece / 2)

    def follow(self, op, value):
        """A feed, rotation or cut of the wire (other ops leave the wire near the outlet as it is)."""
        if op == "feed":
            self.feed(value)
        elif op == "rotate":
            self.rotate(value)
        elif op == "cut":
            self.points = [(0.0, 0.0, 0.0)]    # the made wire is gone

    def contact(self):
        """psi (deg): polar angle about the outlet of the wire where it crosses the pin's circle
        (the pin sweeps the bend plane); 0 while the wire out to the pin is straight (or shorter)."""
        if not self.distance:
            return 0.0
        for (ax, ay, _), (bx, by, _) in zip(self.points, self.points[1:]):
            if math.hypot(bx, by) >= self.distance:
                dx, dy = bx - ax, by - ay        # |a + t (b - a)| = d, t in [0, 1]
                qa, qb, qc = dx * dx + dy * dy, 2 * (ax * dx + ay * dy), ax * ax + ay * ay - self.distance ** 2
                t = (-qb + math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
                return math.degrees(math.atan2(ay + t * dy, ax + t * dx))
        return 0.0


def strike_flags(ops, min_feed):
    """Which (op, value, length) ops are strikes: bends with another bend fewer than ``min_feed``
    mm of feed away on either side (a single bend needs L_min of straight wire; closer is strike
    bending).  Held arcs and cuts part runs; rotations do not."""
    flags, last_bend, fed = [False] * len(ops), None, 0.0
    for index, (op, value, _) in enumerate(ops):
        if op == "feed":
            fed += value
        elif op == "bend":
            if last_bend is not None and 0 < fed < min_feed - 1e-9:
                flags[index] = flags[last_bend] = True
            last_bend, fed = index, 0.0
        elif op in ("hold", "cut"):
            last_bend, fed = None, 0.0
    return flags


class ArcModels:
    """A machine's arc models (interpolated and strike, with its single-bend springback), each
    built (and its calibration validated) when first needed."""

    def __init__(self, machine):
        self.machine = machine

    @cached_property
    def interpolated(self):
        return interpolated(self.machine, springback(self.machine))

    @cached_property
    def strike(self):
        return strike(self.machine, springback(self.machine))
