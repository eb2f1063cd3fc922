"""The bend program: the machine-neutral contract between pipelines and machines.

An ordered list of operations in mm and degrees (format in DESIGN.md):
feed a length, bend by a signed angle, rotate the wire about its own axis,
advance along an arc, cut.  Every producer writes it, every exporter, the
simulator and the instruction writer read it, and ``replay`` turns it back
into the wire it describes, which is the check every producer's tests run.
"""
import math
from dataclasses import dataclass, field, asdict

import numpy as np

from .. import limits
from ..errors import WireWBError
from ..fileio import read_json
from ..geometry.vectors import rotation_matrix

FORMAT = "wirewb-bend-program"
VERSION = 1
OPS = ("feed", "bend", "rotate", "arc", "cut")
ARC_METHODS = ("interpolated", "strike")


@dataclass
class Step:
    op: str
    length: float = 0.0   # mm, for feed and arc
    angle: float = 0.0    # degrees, for bend, rotate and arc
    method: str = "interpolated"  # arcs only

    @property
    def radius(self):
        """Radius (mm) of an arc step; infinite when it does not turn."""
        return self.length / abs(math.radians(self.angle)) if self.angle else math.inf

    def to_json(self):
        if self.op == "feed":
            return {"op": "feed", "length": self.length}
        if self.op in ("bend", "rotate"):
            return {"op": self.op, "angle": self.angle}
        if self.op == "arc":
            return {"op": "arc", "length": self.length, "angle": self.angle, "method": self.method}
        return {"op": "cut"}


def strike_count(length, increment):
    """Strikes of a strike-bent arc: one per L_in of its length (Tune-It 3.1)."""
    return int(math.ceil(length / increment - 1e-9))


@dataclass
class Tuned:
    step: int              # index into steps of the bend made at machine_angle
    machine_angle: float
    target_angle: float


@dataclass
class BendProgram:
    steps: list
    material: str = "steel-3mm"
    diameter: float = 3.0
    machine: str = ""
    tuned: list = field(default_factory=list)
    name: str = ""

    def to_json(self):
        data = {"format": FORMAT, "version": VERSION,
                "units": {"length": "mm", "angle": "deg"},
                "wire": {"material": self.material, "diameter": self.diameter},
                "machine": self.machine,
                "steps": [s.to_json() for s in self.steps],
                "tuned": [asdict(t) for t in self.tuned]}
        if self.name:
            data["name"] = self.name
        return data

    def total_length(self):
        return sum(s.length for s in self.steps if s.op in ("feed", "arc"))


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise WireWBError("%s must be a finite number, got %r" % (where, value))
    return float(value)


def from_json(data, source="bend program"):
    """Validate a parsed JSON object and build a BendProgram; raise WireWBError naming the step."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise WireWBError("%s is not a bend program (expected \"format\": \"%s\")" % (source, FORMAT))
    if data.get("version") != VERSION:
        raise WireWBError("%s has version %r; this WireWorkbench reads version %d"
                          % (source, data.get("version"), VERSION))
    units = data.get("units", {"length": "mm", "angle": "deg"})
    if units != {"length": "mm", "angle": "deg"}:
        raise WireWBError("%s: units must be mm and deg, got %r" % (source, units))
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise WireWBError("%s has no steps" % source)
    limits.check_count(len(raw_steps), limits.MAX_STEPS, "steps", source)
    steps = []
    for index, raw in enumerate(raw_steps):
        where = "%s step %d" % (source, index)
        if not isinstance(raw, dict) or raw.get("op") not in OPS:
            raise WireWBError("%s: op must be one of %s" % (where, ", ".join(OPS)))
        op = raw["op"]
        step = Step(op)
        if op in ("feed", "arc"):
            step.length = _number(raw.get("length"), where + " length")
            if step.length <= 0:
                raise WireWBError("%s: length must be positive, got %g mm" % (where, step.length))
        if op in ("bend", "rotate", "arc"):
            step.angle = _number(raw.get("angle"), where + " angle")
        if op == "arc":
            step.method = raw.get("method", "interpolated")
            if step.method not in ARC_METHODS:
                raise WireWBError("%s: arc method must be interpolated or strike" % where)
        _check_step_bounds(step, where)
        steps.append(step)
    limits.check_length(sum(s.length for s in steps), source)
    wire = data.get("wire", {})
    if not isinstance(wire, dict):
        raise WireWBError("%s: \"wire\" must be an object with material and diameter" % source)
    diameter = _number(wire.get("diameter", 0.0), "%s wire diameter" % source)
    if diameter < 0:
        raise WireWBError("%s: the wire diameter must not be negative, got %g mm" % (source, diameter))
    for key, value in (("wire material", wire.get("material", "")), ("machine", data.get("machine", "")),
                       ("name", data.get("name", ""))):
        if not isinstance(value, str):
            raise WireWBError("%s: %s must be text, got %r" % (source, key, value))
    if not isinstance(data.get("tuned", []), list):
        raise WireWBError("%s: \"tuned\" must be a list" % source)
    tuned = []
    for raw in data.get("tuned", []):
        step_number = raw.get("step") if isinstance(raw, dict) else None
        if isinstance(step_number, bool) or not isinstance(step_number, int):
            raise WireWBError("%s: a tuned entry's \"step\" must be a whole step number, got %r"
                              % (source, step_number))
        try:
            item = Tuned(step_number, _number(raw["machine_angle"], "tuned machine_angle"),
                         _number(raw["target_angle"], "tuned target_angle"))
        except (KeyError, TypeError, ValueError):
            raise WireWBError("%s: malformed tuned entry %r" % (source, raw)) from None
        if not 0 <= item.step < len(steps) or steps[item.step].op != "bend":
            raise WireWBError("%s: tuned entry points at step %d, which is not a bend"
                              % (source, item.step))
        tuned.append(item)
    return BendProgram(steps=steps, material=wire.get("material", ""), diameter=diameter,
                       machine=data.get("machine", ""), tuned=tuned, name=data.get("name", ""))


def _check_step_bounds(step, where):
    """Lengths and turns a real machine makes (limits): a bend or rotation within a full
    turn, an arc within limits.MAX_TURN_DEG, so that replaying a program stays small."""
    limits.check_length(step.length, where)
    bound = limits.MAX_TURN_DEG if step.op == "arc" else 360.0
    if abs(step.angle) > bound:
        raise WireWBError("%s: %s angle %g deg is beyond the %g deg a machine can turn"
                          % (where, step.op, step.angle, bound))


def load(path):
    return from_json(read_json(path), source=path)


@dataclass
class Replay:
    points: np.ndarray     # (n, 3) polyline of the wire's centre line, arcs sampled
    vertices: list         # index into points of each step's end
    frames: list           # (heading, bend-plane normal) after each step


def replay(program_or_steps, arc_step_deg=2.0):
    """Trace the wire a program describes.

    The wire starts at the origin heading +x with bend-plane normal +z.  A
    positive bend turns the heading toward +y; rotate turns the frame about
    the heading (right-hand rule); an arc turns the heading uniformly.
    """
    steps = program_or_steps.steps if isinstance(program_or_steps, BendProgram) else program_or_steps
    position = np.zeros(3)
    heading = np.array([1.0, 0.0, 0.0])
    normal = np.array([0.0, 0.0, 1.0])   # bend-plane normal (binormal)
    points, vertices, frames = [position.copy()], [], []
    for step in steps:
        if step.op == "feed":
            position = position + step.length * heading
            points.append(position.copy())
        elif step.op == "bend":
            heading = rotation_matrix(normal, math.radians(step.angle)) @ heading
        elif step.op == "rotate":
            normal = rotation_matrix(heading, math.radians(step.angle)) @ normal
        elif step.op == "arc":
            turn = math.radians(step.angle)
            pieces = max(1, int(math.ceil(abs(step.angle) / arc_step_deg)))
            if abs(turn) < 1e-12:
                position = position + step.length * heading
                points.append(position.copy())
            else:
                radius = step.radius
                side = np.cross(normal, heading) * math.copysign(1.0, turn)
                centre = position + radius * side
                start = position - centre
                for k in range(1, pieces + 1):
                    rot = rotation_matrix(normal, turn * k / pieces)
                    points.append(centre + rot @ start)
                position = points[-1].copy()
                heading = rotation_matrix(normal, turn) @ heading
        vertices.append(len(points) - 1)
        frames.append((heading.copy(), normal.copy()))
    return Replay(np.array(points), vertices, frames)


def end_gap(made, designed):
    """(distance mm, heading angle deg) between the ends of two programs' wires (a machine file
    read back against its program: what the firmware's rounding leaves)."""
    made, designed = replay(made), replay(designed)
    distance = float(np.linalg.norm(made.points[-1] - designed.points[-1]))
    cosine = np.clip(np.dot(made.frames[-1][0], designed.frames[-1][0]), -1, 1)
    return distance, math.degrees(math.acos(cosine))
