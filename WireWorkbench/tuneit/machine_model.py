"""The bending machine as geometry (Tune-It section 3.1, Fig. 4): what the simulator moves.

A machine profile carries, beside its limits, a ``"simulation"`` object:

    "simulation": {
      "wire_diameter_mm": 1.5,                   # used when a program gives none
      "pin": {"distance_mm": 7.0, "radius_mm": 2.0, "z_min_mm": -8.0, "z_max_mm": 4.0},
      "body": [{"name": "feeder", "type": "box", "min": [x, y, z], "max": [x, y, z]},
               {"name": "nozzle", "type": "cylinder", "from": [x, y, z], "to": [x, y, z],
                "radius": r}]
    }

All in the *machine frame*: the wire outlet at the origin, the wire leaving
along +x (the made part lies in front of the outlet, the unfed wire behind it
along -x), the bending pin turning about the z axis through the outlet (its
rotation centre is aligned with the outlet, Fig. 4), so bends happen in the
xy plane.  A 2D bender keeps the whole wire in that plane (the table); a 3D
bender also rotates the wire about x between bends.

The pin pushes the wire ``distance_mm`` from the outlet (Tune-It defines
L_min as that distance) and is a vertical cylinder from z_min to z_max.  It
changes sides of the wire below the bend plane (it retracts, as the DIWire's
and the Tune-It desktop machine's pins do), so only its sweeps about the
outlet can hit the made wire.  The body solids are the parts of the machine
that stay put: straighteners, feeder, nozzle, bending head, pedestal.  The
model keeps its profile (``MachineModel.profile``): the simulator asks the
profile's springback model how far the pin takes the wire past each bend.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError


@dataclass(frozen=True)
class Box:
    name: str
    low: np.ndarray
    high: np.ndarray

    def bounding_box(self):
        return self.low, self.high

    def distance(self, points):
        """Signed distance (negative inside) of points (n, 3) to the box."""
        centre, half = (self.low + self.high) / 2.0, (self.high - self.low) / 2.0
        q = np.abs(points - centre) - half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        return outside + np.minimum(q.max(axis=-1), 0.0)


@dataclass(frozen=True)
class Cylinder:
    name: str
    start: np.ndarray
    end: np.ndarray
    radius: float

    def bounding_box(self):
        axis = self.end - self.start
        spread = self.radius * np.sqrt(np.maximum(0.0, 1.0 - (axis / np.linalg.norm(axis)) ** 2))
        return np.minimum(self.start, self.end) - spread, np.maximum(self.start, self.end) + spread

    def distance(self, points):
        """Signed distance (negative inside) of points (n, 3) to the solid cylinder."""
        axis = self.end - self.start
        length = float(np.linalg.norm(axis))
        unit = axis / length
        rel = points - self.start
        along = rel @ unit
        radial = np.linalg.norm(rel - along[..., None] * unit, axis=-1) - self.radius
        axial = np.abs(along - length / 2.0) - length / 2.0
        q = np.stack([radial, axial], axis=-1)
        return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


SLAB_CACHE = 10000   # slabs remembered by within_z


def wrap_angle(angle):
    """Angles (rad) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class SolidSet:
    """Boxes and cylinders evaluated together: distances (n, solids) in one pass."""

    def __init__(self, solids):
        self.solids = tuple(solids)
        self.names = [solid.name for solid in self.solids]
        boxes = [(i, s) for i, s in enumerate(self.solids) if isinstance(s, Box)]
        cylinders = [(i, s) for i, s in enumerate(self.solids) if isinstance(s, Cylinder)]
        self.box_columns = [i for i, _ in boxes]
        self.cylinder_columns = [i for i, _ in cylinders]
        self.box_centre = np.array([(s.low + s.high) / 2.0 for _, s in boxes]).reshape(-1, 3)
        self.box_half = np.array([(s.high - s.low) / 2.0 for _, s in boxes]).reshape(-1, 3)
        self.cyl_start = np.array([s.start for _, s in cylinders]).reshape(-1, 3)
        axes = np.array([s.end - s.start for _, s in cylinders]).reshape(-1, 3)
        self.cyl_half = np.linalg.norm(axes, axis=1) / 2.0
        self.cyl_unit = axes / np.maximum(2.0 * self.cyl_half, 1e-300)[:, None]
        self.cyl_radius = np.array([s.radius for _, s in cylinders])
        boxes = [s.bounding_box() for s in self.solids]
        self.box_low = np.array([low for low, _ in boxes]).reshape(-1, 3)
        self.box_high = np.array([high for _, high in boxes]).reshape(-1, 3)
        self._subsets, self._slabs, self._polar = {}, {}, {}

    def within_z(self, low, high):
        """The solids reaching into the slab low <= z <= high (cached): a motion that keeps
        every point's z, such as a bend in the bend plane, can only meet those."""
        slab = self._slabs.get((low, high))
        if slab is None:
            mask = tuple(bool(m) for m in (self.box_high[:, 2] >= low) & (self.box_low[:, 2] <= high))
            if mask not in self._subsets:
                self._subsets[mask] = SolidSet([s for s, m in zip(self.solids, mask) if m])
            if len(self._slabs) > SLAB_CACHE:
                self._slabs.clear()
            slab = self._slabs[low, high] = self._subsets[mask]
        return slab

    def polar_bounds(self, centre):
        """Per solid, bounds seen from the vertical axis through ``centre`` (x, y): distance
        to the axis [rho_low, rho_high] and polar angle (centre, half width; half pi for a
        solid around the axis), from the solids' bounding boxes (cached per centre).  A
        convex region not around the axis spans the angles of its corners."""
        key = (float(centre[0]), float(centre[1]))
        if key not in self._polar:
            low, high = self.box_low[:, :2] - key, self.box_high[:, :2] - key
            nearest = np.clip(0.0, low, high)
            rho_low = np.hypot(nearest[:, 0], nearest[:, 1])
            corners = np.stack([np.column_stack([low[:, 0], low[:, 1]]), np.column_stack([low[:, 0], high[:, 1]]),
                                np.column_stack([high[:, 0], low[:, 1]]), np.column_stack([high[:, 0], high[:, 1]])])
            rho_high = np.hypot(corners[..., 0], corners[..., 1]).max(axis=0)
            middle = (low + high) / 2.0
            towards = np.arctan2(middle[:, 1], middle[:, 0])
            offsets = wrap_angle(np.arctan2(corners[..., 1], corners[..., 0]) - towards)
            lo, hi = offsets.min(axis=0), offsets.max(axis=0)
            half = np.where(rho_low > 0.0, (hi - lo) / 2.0, math.pi)
            self._polar[key] = (rho_low, rho_high, towards + (lo + hi) / 2.0, half)
        return self._polar[key]

    def distances(self, points):
        """Signed distances (n, solids) of points (n, 3) to each solid (negative inside)."""
        out = np.empty((len(points), len(self.solids)))
        if not self.solids:
            return np.full((len(points), 1), np.inf)
        if self.box_columns:
            q = np.abs(points[:, None, :] - self.box_centre) - self.box_half
            out[:, self.box_columns] = np.sqrt((np.maximum(q, 0.0) ** 2).sum(-1)) + \
                np.minimum(q.max(-1), 0.0)
        if self.cylinder_columns:
            rel = points[:, None, :] - self.cyl_start
            along = np.einsum("nck,ck->nc", rel, self.cyl_unit)
            off = rel - along[..., None] * self.cyl_unit
            radial = np.sqrt(np.einsum("nck,nck->nc", off, off)) - self.cyl_radius
            axial = np.abs(along - self.cyl_half) - self.cyl_half
            out[:, self.cylinder_columns] = np.sqrt(np.maximum(radial, 0.0) ** 2 +
                                                    np.maximum(axial, 0.0) ** 2) + \
                np.minimum(np.maximum(radial, axial), 0.0)
        return out


@dataclass(frozen=True)
class Pin:
    distance: float      # mm from the outlet, along the wire (L_min)
    radius: float
    z_min: float
    z_max: float

    def at_home(self, side, wire_radius):
        """The pin as a solid at home, touching a wire of wire_radius on ``side`` (+1: +y)."""
        y = side * (self.radius + wire_radius)
        return Cylinder("bending pin", np.array([self.distance, y, self.z_min]),
                        np.array([self.distance, y, self.z_max]), self.radius)


@dataclass(frozen=True)
class MachineModel:
    name: str
    dimensions: int
    max_bend_deg: float
    min_feed_mm: float
    strike_increment_mm: float
    wire_diameter: float
    pin: Pin
    body: tuple = field(default_factory=tuple)
    profile: object = field(default=None, compare=False, repr=False)   # its springback (simulation.py)

    def body_distance(self, points):
        """Signed distance of points (n, 3) to the nearest body solid."""
        if not self.body:
            return np.full(len(points), np.inf)
        return np.min([solid.distance(points) for solid in self.body], axis=0)

    def to_json(self):
        def solid(s):
            if isinstance(s, Box):
                return {"name": s.name, "type": "box", "min": s.low.tolist(), "max": s.high.tolist()}
            return {"name": s.name, "type": "cylinder", "from": s.start.tolist(),
                    "to": s.end.tolist(), "radius": s.radius}
        return {"name": self.name, "dimensions": self.dimensions,
                "wire_diameter_mm": self.wire_diameter,
                "pin": {"distance_mm": self.pin.distance, "radius_mm": self.pin.radius,
                        "z_min_mm": self.pin.z_min, "z_max_mm": self.pin.z_max},
                "body": [solid(s) for s in self.body]}


def _vector(value, where):
    if not (isinstance(value, list) and len(value) == 3 and
            all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value)):
        raise WireWBError("%s must be a list of three numbers [x, y, z] in mm, got %r"
                          % (where, value))
    return np.array(value, dtype=float)


def _positive(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not \
            (math.isfinite(value) and value > 0):
        raise WireWBError("%s must be a positive number of mm, got %r" % (where, value))
    return float(value)


def _solid(raw, where):
    if not isinstance(raw, dict) or raw.get("type") not in ("box", "cylinder"):
        raise WireWBError("%s must be an object with \"type\": \"box\" or \"cylinder\"" % where)
    name = str(raw.get("name", where))
    if raw["type"] == "box":
        low, high = _vector(raw.get("min"), where + " min"), _vector(raw.get("max"), where + " max")
        if np.any(high <= low):
            raise WireWBError("%s (%s): every coordinate of max must exceed min" % (where, name))
        return Box(name, low, high)
    start, end = _vector(raw.get("from"), where + " from"), _vector(raw.get("to"), where + " to")
    if np.linalg.norm(end - start) <= 0:
        raise WireWBError("%s (%s): from and to are the same point" % (where, name))
    return Cylinder(name, start, end, _positive(raw.get("radius"), where + " radius"))


def machine_model(machine):
    """The MachineModel of a profiles.Machine (or a profile name); WireWBError naming the
    key when its "simulation" object is missing or malformed."""
    if isinstance(machine, str):
        from ..profiles import load_machine
        machine = load_machine(machine)
    where = "machine profile '%s'" % machine.name
    data = machine.extra.get("simulation")
    if data is None:
        raise WireWBError("%s has no \"simulation\" object (pin and body solids), so its "
                          "bending cannot be simulated; add one (see tuneit-desktop.json) or "
                          "pick --machine tuneit-desktop or diwire" % where)
    if not isinstance(data, dict):
        raise WireWBError("%s: \"simulation\" must be an object" % where)
    raw_pin = data.get("pin")
    if not isinstance(raw_pin, dict):
        raise WireWBError("%s: simulation.pin must be an object with distance_mm, radius_mm, "
                          "z_min_mm, z_max_mm" % where)
    z_min, z_max = raw_pin.get("z_min_mm"), raw_pin.get("z_max_mm")
    if any(isinstance(z, bool) or not isinstance(z, (int, float)) for z in (z_min, z_max)) or \
            not z_min < 0 < z_max:
        raise WireWBError("%s: the pin must reach across the bend plane: simulation.pin needs "
                          "z_min_mm < 0 < z_max_mm, got %r and %r" % (where, z_min, z_max))
    pin = Pin(_positive(raw_pin.get("distance_mm"), where + " pin distance_mm"),
              _positive(raw_pin.get("radius_mm"), where + " pin radius_mm"),
              float(z_min), float(z_max))
    raw_body = data.get("body", [])
    if not isinstance(raw_body, list):
        raise WireWBError("%s: simulation.body must be a list of solids" % where)
    body = tuple(_solid(raw, "%s body[%d]" % (where, k)) for k, raw in enumerate(raw_body))
    for solid in body:
        if solid.distance(np.zeros((1, 3)))[0] <= 0:
            raise WireWBError("%s: body solid '%s' contains the wire outlet (the origin); the "
                              "machine frame has the outlet at the origin, the wire leaving "
                              "along +x" % (where, solid.name))
        if solid.distance(np.array([[5.0, 0.0, 0.0]]))[0] <= 0:
            raise WireWBError("%s: body solid '%s' blocks the wire leaving the outlet along +x"
                              % (where, solid.name))
    diameter = _positive(data.get("wire_diameter_mm", 1.5), where + " wire_diameter_mm")
    return MachineModel(machine.name, machine.dimensions, machine.max_bend_deg,
                        machine.min_feed_mm, machine.strike_increment_mm, diameter, pin, body, machine)
