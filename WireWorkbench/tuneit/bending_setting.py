"""The wire bending setting of Tune-It section 3.1: segments, constraints, bend program.

A machine makes two kinds of bending segments: line segments (feed, then a
flexion bend at the pin) and circular segments (interpolated bending: bend,
hold the pin and keep feeding; below the radius R_min the machine cannot
hold an arc and makes it by *strike bending*, small flexion bends every L_in
of feed).  The three manufacturing constraints of 3.1:

- minimal length: every line segment is at least L_min long;
- bending angle range: every bend between consecutive segments is within
  [-alpha_max, alpha_max];
- G1 line segment: every circular segment is preceded by a line segment
  tangent to it (the arc starts where the pin already holds the wire).

Strike bending also needs each strike, of angle L_in / r, within alpha_max,
which bounds the tightest arc at L_in / alpha_max.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import BendProgram, Step
from ..fabrication.fabricable import contact_after_arc, fabricable
from ..geometry.vectors import cross

TANGENT_TOLERANCE_DEG = 1e-6   # a joint turning less than this is G1 (no bend)
SIN_TANGENT = math.sin(math.radians(TANGENT_TOLERANCE_DEG))


@dataclass(frozen=True)
class BendingMachine:
    """The machine parameters the fitting needs (Tune-It 6.1 names)."""
    name: str
    dimensions: int
    min_line_mm: float        # L_min
    min_radius_mm: float      # R_min: tighter arcs are strike-bent
    strike_increment_mm: float  # L_in
    max_bend_deg: float       # alpha_max: the largest bend the wire keeps
    pin_distance_mm: float = 0.0   # d: straight wire between an arc and a turn back against it
    kept_per_pin_deg: float = 1.0  # kept bend lost per degree of pin contact (springback)

    @classmethod
    def from_profile(cls, machine):
        """The limits of a profiles.Machine as the wire keeps them (fabrication.fabricable):
        alpha_max after springback, every line at least the pin distance too."""
        limits = fabricable(machine)
        return cls(machine.name, machine.dimensions, limits.min_line_mm,
                   machine.min_radius_mm, machine.strike_increment_mm, limits.max_bend_deg,
                   limits.pin_distance_mm, limits.kept_per_pin_deg)

    def bend_after_arc_deg(self, radius):
        """The largest bend (deg) right after an arc of ``radius`` mm (array), the same way as
        the arc: alpha_max less what the pin's contact with the curved wire costs."""
        contact = contact_after_arc(radius, self.pin_distance_mm)
        return np.maximum(0.0, self.max_bend_deg - self.kept_per_pin_deg * contact)

    @property
    def min_strike_radius_mm(self):
        return self.strike_increment_mm / math.radians(self.max_bend_deg)

    def strike_gap(self, radius, sweep):
        """Largest distance (mm) between arcs of these radii and sweeps (rad)
        and the polygons strike bending makes of them: strike_count pieces,
        each a bend between tangent chords (exporters.common.arc_pieces), so
        the polygon's corners stand r (1 / cos(theta / 2) - 1) outside the arc."""
        pieces = np.maximum(1.0, np.ceil(radius * sweep / self.strike_increment_mm - 1e-9))
        return radius * (1.0 / np.cos(sweep / pieces / 2.0) - 1.0)

    def arc_method(self, radius_mm):
        return "strike" if radius_mm < self.min_radius_mm else "interpolated"


@dataclass
class Segment:
    """One bending segment of a fitted chain, between input vertices."""
    kind: str                  # "line" or "arc"
    first: int                 # index of the input vertex it starts at
    last: int                  # index of the input vertex it ends at
    start: np.ndarray
    end: np.ndarray
    tangent_in: np.ndarray     # unit heading at the start
    tangent_out: np.ndarray    # unit heading at the end
    length: float
    error: float               # fitting error E over the traversed input (mm)
    radius: float = 0.0        # arcs only
    centre: np.ndarray = None
    axis: np.ndarray = None    # the arc turns counter-clockwise about it
    sweep_deg: float = 0.0
    method: str = ""           # arcs: interpolated or strike
    strikes: int = 0           # strike-bent arcs: number of L_in strikes

    def midpoint(self):
        """The point halfway along the segment (on the arc for an arc)."""
        if self.kind == "line":
            return 0.5 * (self.start + self.end)
        half = math.radians(self.sweep_deg) / 2.0
        inward = (self.centre - self.start) / self.radius
        return self.centre + self.radius * (-math.cos(half) * inward + math.sin(half) * self.tangent_in)

    def to_json(self):
        data = {"type": self.kind, "start": _list(self.start), "end": _list(self.end),
                "length": self.length, "radius": None, "center": None, "error": self.error}
        if self.kind == "arc":
            data.update(radius=self.radius, center=_list(self.centre), angle=self.sweep_deg,
                        method=self.method)
            if self.method == "strike":
                data["strikes"] = self.strikes
        return data


def _list(vector):
    return [float(v) for v in vector]


def _angle_deg(u, v):
    return math.degrees(math.atan2(np.linalg.norm(cross(u, v)), float(np.dot(u, v))))


def bend_angles(chain):
    """Unsigned bend angle (deg) at each joint between consecutive segments."""
    return [_angle_deg(a.tangent_out, b.tangent_in) for a, b in zip(chain, chain[1:])]


def violations(chain, machine, eps=None):
    """What in a chain a machine cannot make (3.1), one message per problem."""
    found = []
    for index, seg in enumerate(chain):
        if seg.kind == "line" and seg.length < machine.min_line_mm - 1e-9:
            found.append("segment %d: line of %.3f mm is shorter than L_min %.3g mm"
                         % (index, seg.length, machine.min_line_mm))
        if seg.kind == "arc":
            before = chain[index - 1] if index else None
            if before is None or before.kind != "line" or \
                    _angle_deg(before.tangent_out, seg.tangent_in) > TANGENT_TOLERANCE_DEG:
                found.append("segment %d: arc has no G1 line before it" % index)
            if seg.radius < machine.min_strike_radius_mm:
                found.append("segment %d: arc radius %.3f mm is below the strike-bending limit "
                             "%.3f mm" % (index, seg.radius, machine.min_strike_radius_mm))
        if eps is not None and seg.error > eps + 1e-9:
            found.append("segment %d: fitting error %.3f mm exceeds epsilon %.3g mm"
                         % (index, seg.error, eps))
    for index, angle in enumerate(bend_angles(chain)):
        if angle > machine.max_bend_deg + 1e-9:
            found.append("bend %d: %.2f deg exceeds alpha_max %.3g deg (the largest bend the wire keeps)"
                         % (index + 1, angle, machine.max_bend_deg))
    for index, (arc, after) in enumerate(zip(chain, chain[1:])):
        if arc.kind == "arc":
            found += ["bend %d: %s" % (index + 1, problem) for problem in after_arc_problems(arc, after, machine)]
    return found


def after_arc_problems(arc, after, machine):
    """What keeps the machine from the joint right after an arc (fabrication.fabricable): a turn
    back against the arc, with no straight wire for the pin between, or a turn the same way
    beyond alpha_max less the pin's contact with the curved wire."""
    inward = (arc.centre - arc.end) / arc.radius
    if float(np.dot(inward, after.tangent_in)) < -SIN_TANGENT:
        return ["turns back against the arc before it with no straight wire between: the pin, "
                "%g mm out, would have to push from across the curved wire" % machine.pin_distance_mm]
    angle, limit = _angle_deg(arc.tangent_out, after.tangent_in), float(machine.bend_after_arc_deg(arc.radius))
    if angle > limit + 1e-9:
        return ["%.2f deg right after an arc of radius %.3g mm exceeds the %.3g deg the pin can still "
                "turn from its contact with the curved wire" % (angle, arc.radius, limit)]
    return []


def _signed_turn(normal, target, heading):
    """Angle (deg) that rotates unit normal onto target about heading (right-hand rule)."""
    return math.degrees(math.atan2(float(np.dot(cross(normal, target), heading)),
                                   float(np.dot(normal, target))))


def _first_plane_normal(chain):
    """The bend-plane normal of the first bend or arc, so the program needs no
    rotation before it; any normal to the heading when the chain is straight."""
    heading = chain[0].tangent_in
    for before, seg in zip([None] + chain, chain):
        if seg.kind == "arc":
            return seg.axis
        if before is not None:
            axis = cross(before.tangent_out, seg.tangent_in)
            if np.linalg.norm(axis) > 1e-9:
                return axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(heading)))]
    axis = cross(heading, helper)
    return axis / np.linalg.norm(axis)


@dataclass
class Placement:
    """Where the program's frame sits in the input's frame: world = origin + rotation @ p."""
    origin: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def to_world(self, points):
        return self.origin + np.asarray(points) @ self.rotation.T


def bend_program(chain, machine, material="steel-3mm", diameter=3.0, name=""):
    """The bend program that makes a chain, and its placement in the input frame.

    The program frame starts at the chain's start, heading along its first
    segment, bend plane normal to the first bend's axis.  Per joint: rotate the
    wire about its axis so the bend plane contains both headings (of the two
    opposite normals, the one needing the smaller rotation), then bend; a G1
    joint (line into arc) has no bend.  An arc is an ``arc`` step after the
    rotation into its plane; method "strike" below R_min.  A 2D machine cannot
    rotate the wire: a chain that would need it raises WireWBError.
    """
    if not chain:
        raise WireWBError("nothing to bend: the fitted chain is empty")
    heading = chain[0].tangent_in
    normal = _first_plane_normal(chain)
    placement = Placement(chain[0].start.copy(),
                          np.column_stack([heading, cross(normal, heading), normal]))
    steps = []

    def turn_plane(axis):
        """Rotate the frame so its normal is +axis or -axis; return the sign used."""
        nonlocal normal
        options = [(_signed_turn(normal, sign * axis, heading), sign) for sign in (1.0, -1.0)]
        rotation, sign = min(options, key=lambda item: abs(item[0]))
        if abs(rotation) > 1e-9:
            if machine.dimensions == 2:
                raise WireWBError("the wire is not planar (it needs a %.1f deg rotation of the "
                                  "bend plane) but machine '%s' is a 2D bender: pick a 3D "
                                  "machine" % (rotation, machine.name))
            steps.append(Step("rotate", angle=rotation))
        normal = sign * axis
        return sign

    for index, seg in enumerate(chain):
        if index:
            axis = cross(heading, seg.tangent_in)
            turn = _angle_deg(heading, seg.tangent_in)
            if turn > TANGENT_TOLERANCE_DEG:
                sign = turn_plane(axis / np.linalg.norm(axis))
                steps.append(Step("bend", angle=sign * turn))
            heading = seg.tangent_in
        if seg.kind == "line":
            steps.append(Step("feed", length=seg.length))
        else:
            sign = turn_plane(seg.axis)
            steps.append(Step("arc", length=seg.length, angle=sign * seg.sweep_deg,
                              method=seg.method))
        heading = seg.tangent_out
    steps.append(Step("cut"))
    program = BendProgram(steps=steps, material=material, diameter=diameter,
                          machine=machine.name, name=name)
    return program, placement
