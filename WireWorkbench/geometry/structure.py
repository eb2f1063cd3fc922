"""Plain data of a planar-rod structure: contours on planes and their crossings.

Miguel et al. 2016, section 4.1: P planar polylines Gamma^(i), each on a plane
with normal n^(i); a crossing c joins point r of polyline i and point s of
polyline j at x_c.  Produced by slicing (cad layer), consumed by planar/.
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Plane:
    origin: np.ndarray   # (3,) mm
    normal: np.ndarray   # (3,) unit

    def __post_init__(self):
        self.origin = np.asarray(self.origin, dtype=float)
        normal = np.asarray(self.normal, dtype=float)
        self.normal = normal / np.linalg.norm(normal)

    def signed_distance(self, points):
        return (np.asarray(points, dtype=float) - self.origin) @ self.normal

    def to_json(self):
        return {"origin": self.origin.tolist(), "normal": self.normal.tolist()}


@dataclass
class Contour:
    id: int
    plane: Plane
    points: np.ndarray          # (n, 3); a closed loop does not repeat its first point
    closed: bool = True
    name: str = ""

    def to_json(self):
        return {"id": self.id, "plane": self.plane.to_json(), "closed": bool(self.closed),
                "points": np.asarray(self.points).tolist()}


@dataclass
class Crossing:
    contours: tuple        # (a, b) contour ids, a < b
    point: np.ndarray      # (3,) x_c
    vertices: tuple        # (r, s): index of x_c in contour a's and contour b's points

    def to_json(self):
        return {"contours": list(self.contours), "point": np.asarray(self.point).tolist(),
                "vertices": list(self.vertices)}


@dataclass
class Structure:
    contours: list
    crossings: list
    touches: list = field(default_factory=list)   # near misses reported, not counted

    def contour(self, contour_id):
        for contour in self.contours:
            if contour.id == contour_id:
                return contour
        raise KeyError(contour_id)

    def to_json(self):
        return {"units": "mm",
                "contours": [c.to_json() for c in self.contours],
                "crossings": [c.to_json() for c in self.crossings],
                "touches": self.touches}


def structure_from_json(data):
    contours = [Contour(int(c["id"]), Plane(c["plane"]["origin"], c["plane"]["normal"]),
                        np.asarray(c["points"], dtype=float), bool(c.get("closed", True)))
                for c in data["contours"]]
    crossings = [Crossing(tuple(x["contours"]), np.asarray(x["point"], dtype=float),
                          tuple(x["vertices"])) for x in data["crossings"]]
    return Structure(contours, crossings, data.get("touches", []))
